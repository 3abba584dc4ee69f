/* The UKF's process model on the four-axis SCARA (see ukf_model4.h). */
#include "ukf_model4.h"

#include <math.h>

/* The carriage's friction level at x: its guides' and the screw's loss on the load it carries. */
static double carriage_level(const Ukf4Model *m, const double *x) {
    double tau[4];
    scara4_transmission(&m->dyn, x, tau);
    return m->F_cz + (1.0 - m->eta_s) * fabs(tau[2] / m->dyn.p);
}

/* The Karnopp law's levels: the motors' Coulomb friction, and the carriage's (element 4). */
static double level(const Ukf4Model *m, const double *x, int e) { return e < 4 ? m->F_c[e] : carriage_level(m, x); }

/* dx at x: with frozen == NULL the sigmoid friction at x; else the friction forces frozen[5] held over the
 * sub-step (motors, then the carriage) and the elements held by stiction, stuck[5]. */
static void deriv(const Ukf4Model *m, const double *x, const double *u, const double *d, const double *frozen,
                  const int *stuck, double *out) {
    double F[5];
    int i;
    if (frozen) {
        for (i = 0; i < 5; i++) F[i] = frozen[i];
    } else {
        for (i = 0; i < 4; i++) F[i] = m->F_c[i] * tanh(x[12 + i] / m->v_s);
        F[4] = carriage_level(m, x) * tanh(x[10] * m->dyn.n[2] / (m->dyn.p * m->v_s));
    }
    if (scara4_rhs(&m->dyn, x, u, F, F[4], d, stuck, out) != 0)
        for (i = 0; i < UKF4_NX; i++) out[i] = NAN; /* a singular mass matrix: the point is lost, and says so */
}

static void rk4(const Ukf4Model *m, double *x, const double *u, const double *d, const double *frozen,
                const int *stuck, double h) {
    double xt[UKF4_NX], k1[UKF4_NX], k2[UKF4_NX], k3[UKF4_NX], k4[UKF4_NX];
    int i;
    deriv(m, x, u, d, frozen, stuck, k1);
    for (i = 0; i < UKF4_NX; i++) xt[i] = x[i] + 0.5 * h * k1[i];
    deriv(m, xt, u, d, frozen, stuck, k2);
    for (i = 0; i < UKF4_NX; i++) xt[i] = x[i] + 0.5 * h * k2[i];
    deriv(m, xt, u, d, frozen, stuck, k3);
    for (i = 0; i < UKF4_NX; i++) xt[i] = x[i] + h * k3[i];
    deriv(m, xt, u, d, frozen, stuck, k4);
    for (i = 0; i < UKF4_NX; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

static int rate_of(int e) { return e < 4 ? 12 + e : 10; }

static double sign(double v) { return (v > 0.0) - (v < 0.0); }

/* What would move element e at rest: the plant's holding torque (force) plus the motor's disturbance. */
static double holding(const Ukf4Model *m, const double *x, const double *u, const double *d, int e) {
    return scara4_holding(&m->dyn, x, u, e) + (e < 4 ? d[e] : 0.0);
}

/* One sub-step with the plant's stick-slip: each element sticks or slides for the sub-step, its friction held. */
static void rk4_karnopp(const Ukf4Model *m, double *x, const double *u, const double *d, double h) {
    double F[5], dir[5];
    int stuck[5], e;
    for (e = 0; e < 5; e++) {
        const int r = rate_of(e);
        const double Fe = level(m, x, e), Tn = holding(m, x, u, d, e); /* Tn does not read the element's rate */
        const double inertia = e < 4 ? m->dyn.Jm[e] : m->dyn.m_z + m->dyn.J_s / (m->dyn.p * m->dyn.p);
        stuck[e] = fabs(x[r]) <= Fe * h / inertia && fabs(Tn) <= m->stiction_ratio * Fe;
        if (stuck[e]) x[r] = 0.0;
        dir[e] = stuck[e] ? 0.0 : sign(x[r] != 0.0 ? x[r] : Tn);
        F[e] = stuck[e] ? 0.0 : Fe * dir[e];
    }
    rk4(m, x, u, d, F, stuck, h);
    for (e = 0; e < 5; e++) { /* a sliding element whose rate reached or crossed zero sticks if stiction holds */
        const int r = rate_of(e);
        if (!stuck[e] && dir[e] != 0.0 && x[r] * dir[e] <= 0.0) {
            const double v = x[r];
            x[r] = 0.0;
            if (!(fabs(holding(m, x, u, d, e)) <= m->stiction_ratio * level(m, x, e))) x[r] = v;
        }
    }
}

/* The model with the point's payload (kept >= 0): every lumped inertia and the lifted mass are affine in M_L
 * (scara4_inertia; the payload's own inertia J_L is not estimated). */
static const Ukf4Model *with_payload(const Ukf4Model *m, double dm, Ukf4Model *own) {
    const double L2 = m->L * m->L;
    if (dm < -m->M_L) dm = -m->M_L;
    *own = *m;
    own->dyn.a1 += dm * L2;
    own->dyn.a2 += dm * L2;
    own->dyn.b += dm * L2;
    own->dyn.sh += dm * m->E * m->L;
    own->dyn.JhT += dm * m->E * m->E;
    own->dyn.m_z += dm;
    return own;
}

void ukf4_propagate_batch(const void *model, const double *Z, int rows, int nz, const double *xs0, const double *xs1,
                          const double *u, double h, int n_sub, double *out) {
    const Ukf4Model *m0 = (const Ukf4Model *)model;
    Ukf4Model own;
    double x[UKF4_NX];
    int r, i, s;
    for (r = 0; r < rows; r++) {
        const double *z = Z + r * nz;
        double *o = out + r * nz;
        const Ukf4Model *m = m0->payload_index >= 0 ? with_payload(m0, z[m0->payload_index], &own) : m0;
        for (i = 0; i < UKF4_NX; i++) x[i] = xs0[i] + z[i];
        for (s = 0; s < n_sub; s++) {
            if (m->karnopp != 0.0)
                rk4_karnopp(m, x, u, z + UKF4_NX, h);
            else
                rk4(m, x, u, z + UKF4_NX, 0, 0, h);
        }
        for (i = 0; i < UKF4_NX; i++) o[i] = x[i] - xs1[i];
        for (i = UKF4_NX; i < nz; i++) o[i] = z[i];
    }
}
