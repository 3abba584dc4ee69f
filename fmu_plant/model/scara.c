/*
 * SCARA plant: equations of motion, Karnopp stick-slip friction and a
 * fixed-step RK4 integrator (docs/model.md).
 */
#include <math.h>
#include "scara.h"

void scara_default_params(ScaraParams *p) {
    p->L = 0.30; p->E = 0.25;
    p->m1 = 2.5; p->c1 = 0.15; p->J1 = 0.01875;
    p->m_e = 0.8;
    p->m2 = 1.5; p->c2 = 0.15; p->J2 = 0.01125;
    p->m_w = 0.4;
    p->m3 = 0.6; p->c3 = 0.12; p->J3 = 5.0e-3;
    p->M_L = 0.15; p->J_L = 1.7e-3;
    p->n1 = 80.0; p->n2 = 80.0;
    p->Jm1 = 5.0e-5; p->Jm2 = 5.0e-5;
    p->k1 = 2.0e4; p->k2 = 1.2e4;
    p->d1 = 3.0; p->d2 = 2.0;
    p->bm1 = 2.0e-5; p->bm2 = 2.0e-5;
    p->F_c1 = 0.003; p->F_c2 = 0.003;
    p->stiction_ratio = 1.2;
    p->K1 = 0.18; p->K2 = 0.18;
    p->u_m = -10.0; p->u_M = 10.0;
    p->tau_amp = 0.0;
    p->sub_step = 1.0e-5;
    p->friction_model = SCARA_FRICTION_KARNOPP;
}

void scara_inertia(const ScaraParams *p, ScaraInertia *in) {
    scara_dyn_inertia(p->L, p->E, p->m1, p->c1, p->J1, p->m_e, p->m2, p->c2, p->J2, p->m_w, p->m3, p->c3, p->J3,
                      p->M_L, p->J_L, in);
    in->n[0] = p->n1;
    in->n[1] = p->n2;
    in->k[0] = p->k1;
    in->k[1] = p->k2;
    in->d[0] = p->d1;
    in->d[1] = p->d2;
    in->Jm[0] = p->Jm1;
    in->Jm[1] = p->Jm2;
    in->bm[0] = p->bm1;
    in->bm[1] = p->bm2;
    in->K[0] = p->K1;
    in->K[1] = p->K2;
}

void scara_deriv(const ScaraInertia *in, const double x[SCARA_NX], const double u[2], const double F[2],
                 const int stuck[2], double dx[SCARA_NX]) {
    scara_rhs(in, x, u, F, 0, dx);
    if (stuck[0]) { dx[2] = 0.0; dx[6] = 0.0; }
    if (stuck[1]) { dx[3] = 0.0; dx[7] = 0.0; }
}

const char *scara_check_params(const ScaraParams *p) {
    if (!(p->L > 0.0)) return "L must be > 0";
    if (!(p->n1 > 0.0 && p->n2 > 0.0)) return "n1, n2 must be > 0";
    if (!(p->Jm1 > 0.0 && p->Jm2 > 0.0)) return "Jm1, Jm2 must be > 0";
    if (!(p->k1 >= 0.0 && p->k2 >= 0.0 && p->d1 >= 0.0 && p->d2 >= 0.0)) return "k, d must be >= 0";
    if (!(p->F_c1 >= 0.0 && p->F_c2 >= 0.0)) return "F_c1, F_c2 must be >= 0";
    if (!(p->stiction_ratio >= 1.0)) return "stiction_ratio must be >= 1";
    if (!(p->u_m < p->u_M)) return "u_m must be < u_M";
    if (!(p->tau_amp >= 0.0 && p->tau_amp <= 1.0)) return "tau_amp must be in [0, 1] s";
    if (!(p->sub_step > 0.0 && p->sub_step <= 1e-3)) return "sub_step must be in (0, 1e-3] s";
    if (p->friction_model != SCARA_FRICTION_NONE && p->friction_model != SCARA_FRICTION_KARNOPP)
        return "friction_model must be 0 (none) or 1 (karnopp)";
    return 0;
}

void scara_init_modes(const ScaraParams *p, ScaraState *st) {
    const int karnopp = p->friction_model == SCARA_FRICTION_KARNOPP;
    st->stuck[0] = karnopp && st->x[6] == 0.0;
    st->stuck[1] = karnopp && st->x[7] == 0.0;
}

long scara_substeps(const ScaraParams *p, double h) {
    double ratio, n;
    if (!(h >= 0.0) || !(p->sub_step > 0.0)) return -1;
    ratio = h / p->sub_step;
    n = floor(ratio + 0.5);
    if (fabs(ratio - n) > 1e-6 * (n > 1.0 ? n : 1.0)) return -1;
    return (long)n;
}

static void rk4(const ScaraInertia *in, double x[SCARA_NX], const double u[2], const double F[2],
                const int stuck[2], double h) {
    double k1[SCARA_NX], k2[SCARA_NX], k3[SCARA_NX], k4[SCARA_NX], xt[SCARA_NX];
    int i;
    scara_deriv(in, x, u, F, stuck, k1);
    for (i = 0; i < SCARA_NX; i++) xt[i] = x[i] + 0.5 * h * k1[i];
    scara_deriv(in, xt, u, F, stuck, k2);
    for (i = 0; i < SCARA_NX; i++) xt[i] = x[i] + 0.5 * h * k2[i];
    scara_deriv(in, xt, u, F, stuck, k3);
    for (i = 0; i < SCARA_NX; i++) xt[i] = x[i] + h * k3[i];
    scara_deriv(in, xt, u, F, stuck, k4);
    for (i = 0; i < SCARA_NX; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

int scara_advance(const ScaraParams *p, const ScaraInertia *in, ScaraState *st,
                  const double u_cmd[2], long n_sub) {
    const int karnopp = p->friction_model == SCARA_FRICTION_KARNOPP;
    const double Fc[2] = {p->F_c1, p->F_c2};
    const AmplifierStep amp = amplifier_step(p->tau_amp, p->sub_step); /* once per step, not per sub-step */
    long s;
    int i;
    for (s = 0; s < n_sub; s++) {
        double F[2] = {0.0, 0.0}, dir[2] = {0.0, 0.0}, u[2];
        amplifier_substep(2, &amp, u_cmd, st->u_amp, &st->amp_ready, u);
        if (karnopp) {
            /* Stick-slip logic once per sub-step: the friction direction is
             * frozen over the sub-step so RK4 sees smooth dynamics. */
            for (i = 0; i < 2; i++) {
                const double Tn = scara_net_motor_torque(in, st->x, u, 0, i);
                if (st->stuck[i]) {
                    if (!scara_stiction_holds(Tn, Fc[i], p->stiction_ratio)) {
                        st->stuck[i] = 0;
                        dir[i] = scara_sign(Tn);
                    }
                } else {
                    dir[i] = st->x[6 + i] != 0.0 ? scara_sign(st->x[6 + i]) : scara_sign(Tn);
                }
                F[i] = st->stuck[i] ? 0.0 : Fc[i] * dir[i];
            }
        }
        rk4(in, st->x, u, F, st->stuck, p->sub_step);
        if (karnopp) {
            for (i = 0; i < 2; i++) {
                /* Velocity reached or crossed zero against the friction
                 * direction: stick if stiction can hold the motor. */
                if (!st->stuck[i] && dir[i] != 0.0 && st->x[6 + i] * dir[i] <= 0.0) {
                    double xz[SCARA_NX];
                    int j;
                    for (j = 0; j < SCARA_NX; j++) xz[j] = st->x[j];
                    xz[6 + i] = 0.0;
                    if (scara_stiction_holds(scara_net_motor_torque(in, xz, u, 0, i), Fc[i], p->stiction_ratio)) {
                        st->stuck[i] = 1;
                        st->x[6 + i] = 0.0;
                    }
                }
            }
        }
        for (i = 0; i < SCARA_NX; i++)
            if (!isfinite(st->x[i])) return -1;
    }
    return 0;
}

void scara_load_position(const ScaraParams *p, const double x[SCARA_NX], double *x_load, double *y_load) {
    scara_load(p->L, p->E, x[0], x[1], x_load, y_load);
}

int scara_saturate(const ScaraParams *p, const double u_in[2], double u_out[2]) {
    int i, clamped = 0;
    for (i = 0; i < 2; i++) {
        double v = u_in[i];
        if (v > p->u_M) { v = p->u_M; clamped = 1; }
        if (v < p->u_m) { v = p->u_m; clamped = 1; }
        u_out[i] = v;
    }
    return clamped;
}
