/* The four-axis SCARA plant: stick-slip and integration (see scara4.h). */
#include "scara4.h"

#include <math.h>

void scara4_default_params(Scara4Params *p) {
    p->L = 0.30; p->E = 0.25;
    p->m1 = 2.5; p->c1 = 0.15; p->J1 = 0.01875;
    p->m_e = 0.8;
    p->m2 = 1.5; p->c2 = 0.15; p->J2 = 0.01125;
    p->m_w = 0.7; p->J_w = 4.0e-4;
    p->m3 = 0.6; p->c3 = 0.12; p->J3 = 5.0e-3;
    p->M_L = 0.15; p->J_L = 1.7e-3;
    p->n1 = 80.0; p->n2 = 80.0; p->Jm1 = 5.0e-5; p->Jm2 = 5.0e-5;
    p->k1 = 2.0e4; p->k2 = 1.2e4; p->d1 = 3.0; p->d2 = 2.0;
    p->bm1 = 2.0e-5; p->bm2 = 2.0e-5; p->F_c1 = 0.003; p->F_c2 = 0.003; p->K1 = 0.18; p->K2 = 0.18;
    p->m_c = 6.0; p->lead = 0.010; p->J_s = 2.0e-5;
    p->n3 = 2.0; p->Jm3 = 1.4e-5; p->k3 = 200.0; p->d3 = 0.02; p->bm3 = 1.0e-5; p->F_c3 = 0.005; p->K3 = 0.18;
    p->F_cz = 5.0; p->eta_s = 0.9; p->g = 9.81;
    p->n4 = 50.0; p->Jm4 = 2.5e-6; p->k4 = 800.0; p->d4 = 0.1; p->bm4 = 1.0e-6; p->F_c4 = 0.001; p->K4 = 0.032;
    p->stiction_ratio = 1.2; p->u_m = -10.0; p->u_M = 10.0; p->tau_amp = 0.0;
    p->sub_step = 1.0e-5;
    p->friction_model = SCARA4_FRICTION_KARNOPP;
}

const char *scara4_check_params(const Scara4Params *p) {
    if (!(p->L > 0.0 && p->lead > 0.0)) return "L and lead must be > 0";
    if (!(p->n1 > 0.0 && p->n2 > 0.0 && p->n3 > 0.0 && p->n4 > 0.0)) return "n1 .. n4 must be > 0";
    if (!(p->Jm1 > 0.0 && p->Jm2 > 0.0 && p->Jm3 > 0.0 && p->Jm4 > 0.0)) return "Jm1 .. Jm4 must be > 0";
    if (!(p->k1 >= 0.0 && p->k2 >= 0.0 && p->k3 >= 0.0 && p->k4 >= 0.0)) return "k1 .. k4 must be >= 0";
    if (!(p->d1 >= 0.0 && p->d2 >= 0.0 && p->d3 >= 0.0 && p->d4 >= 0.0)) return "d1 .. d4 must be >= 0";
    if (!(p->F_c1 >= 0.0 && p->F_c2 >= 0.0 && p->F_c3 >= 0.0 && p->F_c4 >= 0.0 && p->F_cz >= 0.0))
        return "the friction levels must be >= 0";
    if (!(p->eta_s >= 0.0 && p->eta_s <= 1.0)) return "eta_s must be in [0, 1]";
    if (!(p->stiction_ratio >= 1.0)) return "stiction_ratio must be >= 1";
    if (!(p->u_m < p->u_M)) return "u_m must be < u_M";
    if (!(p->tau_amp >= 0.0 && p->tau_amp <= 1.0)) return "tau_amp must be in [0, 1] s";
    if (!(p->sub_step > 0.0 && p->sub_step <= 1e-3)) return "sub_step must be in (0, 1e-3] s";
    if (p->friction_model != SCARA4_FRICTION_NONE && p->friction_model != SCARA4_FRICTION_KARNOPP)
        return "friction_model must be 0 (none) or 1 (karnopp)";
    return 0;
}

void scara4_dynamics(const Scara4Params *p, Scara4Dyn *dy) {
    scara4_inertia(p->L, p->E, p->m1, p->c1, p->J1, p->m_e, p->m2, p->c2, p->J2, p->m_w, p->J_w, p->m3, p->c3, p->J3,
                   p->M_L, p->J_L, p->m_c, dy);
    dy->n[0] = p->n1; dy->n[1] = p->n2; dy->n[2] = p->n3; dy->n[3] = p->n4;
    dy->k[0] = p->k1; dy->k[1] = p->k2; dy->k[2] = p->k3; dy->k[3] = p->k4;
    dy->d[0] = p->d1; dy->d[1] = p->d2; dy->d[2] = p->d3; dy->d[3] = p->d4;
    dy->Jm[0] = p->Jm1; dy->Jm[1] = p->Jm2; dy->Jm[2] = p->Jm3; dy->Jm[3] = p->Jm4;
    dy->bm[0] = p->bm1; dy->bm[1] = p->bm2; dy->bm[2] = p->bm3; dy->bm[3] = p->bm4;
    dy->K[0] = p->K1; dy->K[1] = p->K2; dy->K[2] = p->K3; dy->K[3] = p->K4;
    dy->J_s = p->J_s;
    dy->p = p->lead / (2.0 * 3.14159265358979323846);
    dy->g = p->g;
}

double scara4_carriage_friction(const Scara4Params *p, const Scara4Dyn *dy, const double x[SCARA4_NX]) {
    double tau[4];
    scara4_transmission(dy, x, tau);
    return p->F_cz + (1.0 - p->eta_s) * fabs(tau[2] / dy->p);
}

/* The index of element e's rate in the state: the motors' rates, then the carriage's. */
static int rate_index(int e) { return e < 4 ? 12 + e : 10; }

static double level(const Scara4Params *p, const Scara4Dyn *dy, const double x[SCARA4_NX], int e) {
    const double F_c[4] = {p->F_c1, p->F_c2, p->F_c3, p->F_c4};
    return e < 4 ? F_c[e] : scara4_carriage_friction(p, dy, x);
}

static double sgn(double v) { return (v > 0.0) - (v < 0.0); }

void scara4_init_modes(const Scara4Params *p, Scara4State *st) {
    int e;
    for (e = 0; e < SCARA4_NF; e++)
        st->stuck[e] = p->friction_model == SCARA4_FRICTION_KARNOPP && st->x[rate_index(e)] == 0.0;
}

long scara4_substeps(const Scara4Params *p, double h) {
    double ratio, n;
    if (!(h >= 0.0) || !(p->sub_step > 0.0)) return -1;
    ratio = h / p->sub_step;
    n = floor(ratio + 0.5);
    if (fabs(ratio - n) > 1e-6 * (n > 1.0 ? n : 1.0)) return -1;
    return (long)n;
}

static int rk4(const Scara4Dyn *dy, double x[SCARA4_NX], const double u[4], const double F[4], double Fz,
               const int stuck[SCARA4_NF], double h) {
    double k1[SCARA4_NX], k2[SCARA4_NX], k3[SCARA4_NX], k4[SCARA4_NX], xt[SCARA4_NX];
    int i;
    if (scara4_rhs(dy, x, u, F, Fz, 0, stuck, k1)) return -1;
    for (i = 0; i < SCARA4_NX; i++) xt[i] = x[i] + 0.5 * h * k1[i];
    if (scara4_rhs(dy, xt, u, F, Fz, 0, stuck, k2)) return -1;
    for (i = 0; i < SCARA4_NX; i++) xt[i] = x[i] + 0.5 * h * k2[i];
    if (scara4_rhs(dy, xt, u, F, Fz, 0, stuck, k3)) return -1;
    for (i = 0; i < SCARA4_NX; i++) xt[i] = x[i] + h * k3[i];
    if (scara4_rhs(dy, xt, u, F, Fz, 0, stuck, k4)) return -1;
    for (i = 0; i < SCARA4_NX; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    return 0;
}

int scara4_advance(const Scara4Params *p, const Scara4Dyn *dy, Scara4State *st, const double u_cmd[SCARA4_NU],
                   long n_sub) {
    const int karnopp = p->friction_model == SCARA4_FRICTION_KARNOPP;
    const AmplifierStep amp = amplifier_step(p->tau_amp, p->sub_step); /* once per step, not per sub-step */
    long s;
    int e, i;
    for (s = 0; s < n_sub; s++) {
        double F[5] = {0.0, 0.0, 0.0, 0.0, 0.0}, dir[5] = {0.0, 0.0, 0.0, 0.0, 0.0}, u[SCARA4_NU];
        amplifier_substep(SCARA4_NU, &amp, u_cmd, st->u_amp, &st->amp_ready, u);
        if (karnopp) {
            /* stick or slip once per sub-step, each element's friction direction and level frozen over it */
            for (e = 0; e < SCARA4_NF; e++) {
                const double Tn = scara4_holding(dy, st->x, u, e), Fe = level(p, dy, st->x, e);
                const double v = st->x[rate_index(e)];
                if (st->stuck[e]) {
                    if (!(fabs(Tn) <= p->stiction_ratio * Fe)) {
                        st->stuck[e] = 0;
                        dir[e] = sgn(Tn);
                    }
                } else {
                    dir[e] = v != 0.0 ? sgn(v) : sgn(Tn);
                }
                F[e] = st->stuck[e] ? 0.0 : Fe * dir[e];
            }
        }
        if (rk4(dy, st->x, u, F, F[4], st->stuck, p->sub_step) != 0) return -1;
        if (karnopp) {
            for (e = 0; e < SCARA4_NF; e++) {
                /* velocity reached or crossed zero against the friction: stick if stiction can hold it */
                const int r = rate_index(e);
                if (!st->stuck[e] && dir[e] != 0.0 && st->x[r] * dir[e] <= 0.0) {
                    double xz[SCARA4_NX];
                    for (i = 0; i < SCARA4_NX; i++) xz[i] = st->x[i];
                    xz[r] = 0.0;
                    if (fabs(scara4_holding(dy, xz, u, e)) <= p->stiction_ratio * level(p, dy, xz, e)) {
                        st->stuck[e] = 1;
                        st->x[r] = 0.0;
                    }
                }
            }
        }
        for (i = 0; i < SCARA4_NX; i++)
            if (!isfinite(st->x[i])) return -1;
    }
    return 0;
}

int scara4_saturate(const Scara4Params *p, const double u_in[SCARA4_NU], double u_out[SCARA4_NU]) {
    int i, clamped = 0;
    for (i = 0; i < SCARA4_NU; i++) {
        double v = u_in[i];
        if (v > p->u_M) { v = p->u_M; clamped = 1; }
        if (v < p->u_m) { v = p->u_m; clamped = 1; }
        u_out[i] = v;
    }
    return clamped;
}
