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
    p->sub_step = 1.0e-5;
    p->friction_model = SCARA_FRICTION_KARNOPP;
}

void scara_inertia(const ScaraParams *p, ScaraInertia *in) {
    const double m3p = p->m3 + p->M_L + p->m_w;
    const double s3 = p->m3 * p->c3 + p->M_L * p->E;
    const double J3W = p->J3 + p->m3 * p->c3 * p->c3 + p->J_L + p->M_L * p->E * p->E;
    const double L2 = p->L * p->L;
    in->a1 = p->J1 + p->m1 * p->c1 * p->c1 + (p->m_e + p->m2 + m3p) * L2;
    in->a2 = p->J2 + p->m2 * p->c2 * p->c2 + m3p * L2;
    in->b = p->m2 * p->c2 * p->L + m3p * L2;
    in->s = s3 * p->L;
    in->j = J3W / 4.0;
}

/* Arm-side transmission torques tau_i = k_i delta_i + d_i ddelta_i. */
static void transmission(const ScaraParams *p, const double x[SCARA_NX], double tau[2]) {
    const double del1 = x[2] / p->n1 - x[0], del2 = x[3] / p->n2 - x[1];
    const double ddel1 = x[6] / p->n1 - x[4], ddel2 = x[7] / p->n2 - x[5];
    tau[0] = p->k1 * del1 + p->d1 * ddel1;
    tau[1] = p->k2 * del2 + p->d2 * ddel2;
}

void scara_deriv(const ScaraParams *p, const ScaraInertia *in, const double x[SCARA_NX],
                 const double u[2], const double F[2], const int stuck[2], double dx[SCARA_NX]) {
    const double D = x[0] - x[1];
    const double cH = cos(0.5 * D), sH = sin(0.5 * D);
    /* double-angle identities: one sincos per evaluation instead of two */
    const double cD = 2.0 * cH * cH - 1.0, sD = 2.0 * sH * cH;
    const double M11 = in->a1 + in->s * cH + in->j;
    const double M22 = in->a2 + in->s * cH + in->j;
    const double M12 = in->b * cD + in->s * cH + in->j;
    const double pc = -0.5 * in->s * sH;
    const double qc = -in->b * sD - 0.5 * in->s * sH;
    const double w1 = x[4], w2 = x[5];
    const double h1 = 0.5 * pc * w1 * w1 - pc * w1 * w2 - 0.5 * pc * w2 * w2 - qc * w2 * w2;
    const double h2 = qc * w1 * w1 + 0.5 * pc * w1 * w1 + pc * w1 * w2 - 0.5 * pc * w2 * w2;
    double tau[2];
    transmission(p, x, tau);
    {
        const double r1 = tau[0] - h1, r2 = tau[1] - h2;
        const double det = M11 * M22 - M12 * M12;
        dx[0] = w1;
        dx[1] = w2;
        dx[4] = (M22 * r1 - M12 * r2) / det;
        dx[5] = (M11 * r2 - M12 * r1) / det;
    }
    dx[2] = x[6];
    dx[3] = x[7];
    dx[6] = (p->K1 * u[0] - tau[0] / p->n1 - p->bm1 * x[6] - F[0]) / p->Jm1;
    dx[7] = (p->K2 * u[1] - tau[1] / p->n2 - p->bm2 * x[7] - F[1]) / p->Jm2;
    if (stuck[0]) { dx[2] = 0.0; dx[6] = 0.0; }
    if (stuck[1]) { dx[3] = 0.0; dx[7] = 0.0; }
}

/* Net motor torque without Coulomb friction: what stiction has to hold. */
static double net_motor_torque(const ScaraParams *p, const double x[SCARA_NX], const double u[2], int i) {
    double tau[2];
    transmission(p, x, tau);
    if (i == 0) return p->K1 * u[0] - tau[0] / p->n1 - p->bm1 * x[6];
    return p->K2 * u[1] - tau[1] / p->n2 - p->bm2 * x[7];
}

static double sgn(double v) { return (v > 0.0) - (v < 0.0); }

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

static void rk4(const ScaraParams *p, const ScaraInertia *in, double x[SCARA_NX], const double u[2],
                const double F[2], const int stuck[2], double h) {
    double k1[SCARA_NX], k2[SCARA_NX], k3[SCARA_NX], k4[SCARA_NX], xt[SCARA_NX];
    int i;
    scara_deriv(p, in, x, u, F, stuck, k1);
    for (i = 0; i < SCARA_NX; i++) xt[i] = x[i] + 0.5 * h * k1[i];
    scara_deriv(p, in, xt, u, F, stuck, k2);
    for (i = 0; i < SCARA_NX; i++) xt[i] = x[i] + 0.5 * h * k2[i];
    scara_deriv(p, in, xt, u, F, stuck, k3);
    for (i = 0; i < SCARA_NX; i++) xt[i] = x[i] + h * k3[i];
    scara_deriv(p, in, xt, u, F, stuck, k4);
    for (i = 0; i < SCARA_NX; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

int scara_advance(const ScaraParams *p, const ScaraInertia *in, ScaraState *st,
                  const double u[2], long n_sub) {
    const int karnopp = p->friction_model == SCARA_FRICTION_KARNOPP;
    const double Fc[2] = {p->F_c1, p->F_c2};
    long s;
    int i;
    for (s = 0; s < n_sub; s++) {
        double F[2] = {0.0, 0.0}, dir[2] = {0.0, 0.0};
        if (karnopp) {
            /* Stick-slip logic once per sub-step: the friction direction is
             * frozen over the sub-step so RK4 sees smooth dynamics. */
            for (i = 0; i < 2; i++) {
                const double Tn = net_motor_torque(p, st->x, u, i);
                if (st->stuck[i]) {
                    if (fabs(Tn) > p->stiction_ratio * Fc[i]) {
                        st->stuck[i] = 0;
                        dir[i] = sgn(Tn);
                    }
                } else {
                    dir[i] = st->x[6 + i] != 0.0 ? sgn(st->x[6 + i]) : sgn(Tn);
                }
                F[i] = st->stuck[i] ? 0.0 : Fc[i] * dir[i];
            }
        }
        rk4(p, in, st->x, u, F, st->stuck, p->sub_step);
        if (karnopp) {
            for (i = 0; i < 2; i++) {
                /* Velocity reached or crossed zero against the friction
                 * direction: stick if stiction can hold the motor. */
                if (!st->stuck[i] && dir[i] != 0.0 && st->x[6 + i] * dir[i] <= 0.0) {
                    double xz[SCARA_NX];
                    int j;
                    for (j = 0; j < SCARA_NX; j++) xz[j] = st->x[j];
                    xz[6 + i] = 0.0;
                    if (fabs(net_motor_torque(p, xz, u, i)) <= p->stiction_ratio * Fc[i]) {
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
    const double R = 2.0 * p->L * cos(0.5 * (x[0] - x[1])) + p->E;
    const double phi = 0.5 * (x[0] + x[1]);
    *x_load = R * cos(phi);
    *y_load = R * sin(phi);
}

double scara_energy(const ScaraParams *p, const ScaraInertia *in, const double x[SCARA_NX]) {
    const double D = x[0] - x[1];
    const double cH = cos(0.5 * D);
    const double M11 = in->a1 + in->s * cH + in->j;
    const double M22 = in->a2 + in->s * cH + in->j;
    const double M12 = in->b * cos(D) + in->s * cH + in->j;
    const double w1 = x[4], w2 = x[5];
    const double del1 = x[2] / p->n1 - x[0], del2 = x[3] / p->n2 - x[1];
    return 0.5 * (M11 * w1 * w1 + 2.0 * M12 * w1 * w2 + M22 * w2 * w2)
         + 0.5 * (p->Jm1 * x[6] * x[6] + p->Jm2 * x[7] * x[7])
         + 0.5 * (p->k1 * del1 * del1 + p->k2 * del2 * del2);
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
