/* The UKF's process model (see ukf_model.h), on the plant's dynamics (scara_dyn.c). */
#include "ukf_model.h"

#include <math.h>

static void rhs(const UkfModel *m, const double *x, const double *u, const double *d, double F1, double F2,
                double *out) {
    const double F[2] = {F1, F2};
    scara_rhs(&m->dyn, x, u, F, d, out);
}

static void deriv_sigmoid(const UkfModel *m, const double *x, const double *u, const double *d, double *out) {
    rhs(m, x, u, d, scara_friction_sigmoid(m->F_c[0], x[6], m->v_s), scara_friction_sigmoid(m->F_c[1], x[7], m->v_s),
        out);
}

/* rhs with stuck motors frozen. */
static void deriv_karnopp(const UkfModel *m, const double *x, const double *u, const double *d, double F1, double F2,
                          int stuck1, int stuck2, double *out) {
    rhs(m, x, u, d, F1, F2, out);
    if (stuck1) out[2] = out[6] = 0.0;
    if (stuck2) out[3] = out[7] = 0.0;
}

/* Whether motor i is stuck for the coming sub-step (its velocity then zeroed), and its sliding direction. A
 * point has no stuck flag of its own: a motor counts as stuck when friction alone could stop it within the
 * sub-step and stiction holds the net torque (disturbance included). A held motor (an IMM mode) is at rest,
 * stuck while stiction holds it and breaking away when it cannot. */
static int mode(const UkfModel *m, double *x, const double *u, const double *d, double h, int i, double *dir) {
    double Fc = m->F_c[i], Tn, v;
    int held = (m->held >> i) & 1;
    if (held) x[6 + i] = 0.0;
    Tn = scara_net_motor_torque(&m->dyn, x, u, d, i);
    if ((held || fabs(x[6 + i]) <= Fc * h / m->dyn.Jm[i]) && scara_stiction_holds(Tn, Fc, m->stiction_ratio)) {
        x[6 + i] = 0.0;
        *dir = 0.0;
        return 1;
    }
    v = x[6 + i];
    *dir = v != 0.0 ? scara_sign(v) : scara_sign(Tn);
    return 0;
}

/* A sliding motor whose velocity reached or crossed zero sticks if stiction can hold it. */
static void stick_on_reversal(const UkfModel *m, double *x, const double *u, const double *d, int i, double dir) {
    double v;
    if (dir != 0.0 && x[6 + i] * dir <= 0.0) {
        v = x[6 + i];
        x[6 + i] = 0.0;
        if (!scara_stiction_holds(scara_net_motor_torque(&m->dyn, x, u, d, i), m->F_c[i], m->stiction_ratio))
            x[6 + i] = v;
    }
}

static void rk4_karnopp(const UkfModel *m, double *x, const double *u, const double *d, double h) {
    double xt[UKF_NX], k1[UKF_NX], k2[UKF_NX], k3[UKF_NX], k4[UKF_NX], dir1, dir2, F1, F2;
    int i, s1 = mode(m, x, u, d, h, 0, &dir1), s2 = mode(m, x, u, d, h, 1, &dir2);
    F1 = m->F_c[0] * dir1;
    F2 = m->F_c[1] * dir2;
    deriv_karnopp(m, x, u, d, F1, F2, s1, s2, k1);
    for (i = 0; i < UKF_NX; i++) xt[i] = x[i] + 0.5 * h * k1[i];
    deriv_karnopp(m, xt, u, d, F1, F2, s1, s2, k2);
    for (i = 0; i < UKF_NX; i++) xt[i] = x[i] + 0.5 * h * k2[i];
    deriv_karnopp(m, xt, u, d, F1, F2, s1, s2, k3);
    for (i = 0; i < UKF_NX; i++) xt[i] = x[i] + h * k3[i];
    deriv_karnopp(m, xt, u, d, F1, F2, s1, s2, k4);
    for (i = 0; i < UKF_NX; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    if (!s1) stick_on_reversal(m, x, u, d, 0, dir1);
    if (!s2) stick_on_reversal(m, x, u, d, 1, dir2);
}

static void rk4_sigmoid(const UkfModel *m, double *x, const double *u, const double *d, double h) {
    double xt[UKF_NX], k1[UKF_NX], k2[UKF_NX], k3[UKF_NX], k4[UKF_NX];
    int i;
    deriv_sigmoid(m, x, u, d, k1);
    for (i = 0; i < UKF_NX; i++) xt[i] = x[i] + 0.5 * h * k1[i];
    deriv_sigmoid(m, xt, u, d, k2);
    for (i = 0; i < UKF_NX; i++) xt[i] = x[i] + 0.5 * h * k2[i];
    deriv_sigmoid(m, xt, u, d, k3);
    for (i = 0; i < UKF_NX; i++) xt[i] = x[i] + h * k3[i];
    deriv_sigmoid(m, xt, u, d, k4);
    for (i = 0; i < UKF_NX; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

static double at_least(double v, double lo) { return lo > v ? lo : v; }

void ukf_propagate(const UkfModel *m, const double *z, int nz, const double *xs0, const double *xs1, const double *u,
                   double h, int n_sub, double *out) {
    UkfModel own;
    double x[UKF_NX], dm;
    const UkfModel *q = m;
    int i, s;
    /* with friction-level or payload states the point's own values (kept >= 0) replace the model's */
    if (m->friction_index >= 0 || m->payload_index >= 0) {
        own = *m;
        if (m->friction_index >= 0) {
            i = m->friction_index;
            own.F_c[0] = at_least(m->F_c[0] + z[i], 0.0);
            own.F_c[1] = at_least(m->F_c[1] + z[i + 1], 0.0);
        }
        if (m->payload_index >= 0) {
            /* every lumped inertia is linear in M_L (the payload's own inertia J_L is not estimated) */
            dm = at_least(z[m->payload_index], -m->M_L);
            own.dyn.a1 = m->dyn.a1 + dm * m->L * m->L;
            own.dyn.a2 = m->dyn.a2 + dm * m->L * m->L;
            own.dyn.b = m->dyn.b + dm * m->L * m->L;
            own.dyn.s = m->dyn.s + dm * m->E * m->L;
            own.dyn.j = m->dyn.j + dm * m->E * m->E / 4.0;
        }
        q = &own;
    }
    for (i = 0; i < UKF_NX; i++) x[i] = xs0[i] + z[i];
    if (q->friction == UKF_FRICTION_KARNOPP) {
        for (s = 0; s < n_sub; s++) rk4_karnopp(q, x, u, z + 8, h);
    } else {
        for (s = 0; s < n_sub; s++) rk4_sigmoid(q, x, u, z + 8, h);
    }
    for (i = 0; i < UKF_NX; i++) out[i] = x[i] - xs1[i];
    for (i = UKF_NX; i < nz; i++) out[i] = z[i];
}

void ukf_propagate_batch(const UkfModel *m, const double *Z, int rows, int nz, const double *xs0, const double *xs1,
                         const double *u, double h, int n_sub, double *out) {
    int r;
    for (r = 0; r < rows; r++) ukf_propagate(m, Z + r * nz, nz, xs0, xs1, u, h, n_sub, out + r * nz);
}
