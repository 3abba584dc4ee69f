/* The UKF's process model (see ukf_model.h), in the operation order of the numba kernels it replaced. */
#include "ukf_model.h"

#include <math.h>

static double sign(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

/* The dynamics with the motor friction torques f1, f2 given. */
static void deriv_f(const double *p, const double *x, const double *u, const double *d, double f1, double f2,
                    double *out) {
    double a1 = p[0], a2 = p[1], b = p[2], s = p[3], j = p[4];
    double n1 = p[5], n2 = p[6], k1 = p[7], k2 = p[8], d1 = p[9], d2 = p[10];
    double Jm1 = p[11], Jm2 = p[12], bm1 = p[13], bm2 = p[14], K1 = p[17], K2 = p[18];
    double D = x[0] - x[1];
    double cH = cos(0.5 * D), sH = sin(0.5 * D);
    double cD = 2.0 * cH * cH - 1.0, sD = 2.0 * sH * cH;
    double M11 = a1 + s * cH + j, M22 = a2 + s * cH + j, M12 = b * cD + s * cH + j;
    double pc = -0.5 * s * sH, qc = -b * sD - 0.5 * s * sH;
    double w1 = x[4], w2 = x[5];
    double h1 = 0.5 * pc * w1 * w1 - pc * w1 * w2 - 0.5 * pc * w2 * w2 - qc * w2 * w2;
    double h2 = qc * w1 * w1 + 0.5 * pc * w1 * w1 + pc * w1 * w2 - 0.5 * pc * w2 * w2;
    double t1 = k1 * (x[2] / n1 - x[0]) + d1 * (x[6] / n1 - x[4]);
    double t2 = k2 * (x[3] / n2 - x[1]) + d2 * (x[7] / n2 - x[5]);
    double r1 = t1 - h1, r2 = t2 - h2;
    double det = M11 * M22 - M12 * M12;
    out[0] = w1;
    out[1] = w2;
    out[2] = x[6];
    out[3] = x[7];
    out[4] = (M22 * r1 - M12 * r2) / det;
    out[5] = (M11 * r2 - M12 * r1) / det;
    out[6] = (K1 * u[0] - t1 / n1 - bm1 * x[6] - f1 + d[0]) / Jm1;
    out[7] = (K2 * u[1] - t2 / n2 - bm2 * x[7] - f2 + d[1]) / Jm2;
}

static void deriv_sigmoid(const double *p, const double *x, const double *u, const double *d, double *out) {
    deriv_f(p, x, u, d, p[15] * tanh(x[6] / p[19]), p[16] * tanh(x[7] / p[19]), out);
}

/* deriv_f with stuck motors frozen. */
static void deriv_karnopp(const double *p, const double *x, const double *u, const double *d, double F1, double F2,
                          int stuck1, int stuck2, double *out) {
    deriv_f(p, x, u, d, F1, F2, out);
    if (stuck1) out[2] = out[6] = 0.0;
    if (stuck2) out[3] = out[7] = 0.0;
}

/* The motor torque without Coulomb friction: what stiction has to hold. */
static double net_motor_torque(const double *p, const double *x, const double *u, const double *d, int i) {
    double n = p[5 + i], k = p[7 + i], dd = p[9 + i];
    double tau = k * (x[2 + i] / n - x[i]) + dd * (x[6 + i] / n - x[4 + i]);
    return p[17 + i] * u[i] - tau / n - p[13 + i] * x[6 + i] + d[i];
}

/* Whether motor i is stuck for the coming sub-step (its velocity then zeroed), and its sliding direction. */
static int mode(const double *p, double *x, const double *u, const double *d, double h, int i, double *dir) {
    double Fc = p[15 + i], Tn = net_motor_torque(p, x, u, d, i), v;
    if (fabs(x[6 + i]) <= Fc * h / p[11 + i] && fabs(Tn) <= p[20] * Fc) {
        x[6 + i] = 0.0;
        *dir = 0.0;
        return 1;
    }
    v = x[6 + i];
    *dir = v != 0.0 ? sign(v) : sign(Tn);
    return 0;
}

/* A sliding motor whose velocity reached or crossed zero sticks if stiction can hold it. */
static void stick_on_reversal(const double *p, double *x, const double *u, const double *d, int i, double dir) {
    double v;
    if (dir != 0.0 && x[6 + i] * dir <= 0.0) {
        v = x[6 + i];
        x[6 + i] = 0.0;
        if (fabs(net_motor_torque(p, x, u, d, i)) > p[20] * p[15 + i]) x[6 + i] = v;
    }
}

static void rk4_karnopp(const double *p, double *x, const double *u, const double *d, double h) {
    double xt[UKF_NX], k1[UKF_NX], k2[UKF_NX], k3[UKF_NX], k4[UKF_NX], dir1, dir2, F1, F2;
    int i, s1 = mode(p, x, u, d, h, 0, &dir1), s2 = mode(p, x, u, d, h, 1, &dir2);
    F1 = p[15] * dir1;
    F2 = p[16] * dir2;
    deriv_karnopp(p, x, u, d, F1, F2, s1, s2, k1);
    for (i = 0; i < UKF_NX; i++) xt[i] = x[i] + 0.5 * h * k1[i];
    deriv_karnopp(p, xt, u, d, F1, F2, s1, s2, k2);
    for (i = 0; i < UKF_NX; i++) xt[i] = x[i] + 0.5 * h * k2[i];
    deriv_karnopp(p, xt, u, d, F1, F2, s1, s2, k3);
    for (i = 0; i < UKF_NX; i++) xt[i] = x[i] + h * k3[i];
    deriv_karnopp(p, xt, u, d, F1, F2, s1, s2, k4);
    for (i = 0; i < UKF_NX; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    if (!s1) stick_on_reversal(p, x, u, d, 0, dir1);
    if (!s2) stick_on_reversal(p, x, u, d, 1, dir2);
}

static void rk4_sigmoid(const double *p, double *x, const double *u, const double *d, double h) {
    double xt[UKF_NX], k1[UKF_NX], k2[UKF_NX], k3[UKF_NX], k4[UKF_NX];
    int i;
    deriv_sigmoid(p, x, u, d, k1);
    for (i = 0; i < UKF_NX; i++) xt[i] = x[i] + 0.5 * h * k1[i];
    deriv_sigmoid(p, xt, u, d, k2);
    for (i = 0; i < UKF_NX; i++) xt[i] = x[i] + 0.5 * h * k2[i];
    deriv_sigmoid(p, xt, u, d, k3);
    for (i = 0; i < UKF_NX; i++) xt[i] = x[i] + h * k3[i];
    deriv_sigmoid(p, xt, u, d, k4);
    for (i = 0; i < UKF_NX; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

static double at_least(double v, double lo) { return lo > v ? lo : v; }

void ukf_propagate(const double *p, const double *z, int nz, const double *xs0, const double *xs1, const double *u,
                   double h, int n_sub, double *out) {
    double pz[UKF_NP], x[UKF_NX], dm, L, E;
    const double *q = p;
    int i, s;
    /* with friction-level or payload states the point's own values (kept >= 0) replace the model's */
    if (p[24] >= 0.0 || p[25] >= 0.0) {
        for (i = 0; i < UKF_NP; i++) pz[i] = p[i];
        if (p[24] >= 0.0) {
            i = (int)p[24];
            pz[15] = at_least(p[15] + z[i], 0.0);
            pz[16] = at_least(p[16] + z[i + 1], 0.0);
        }
        if (p[25] >= 0.0) {
            /* every lumped inertia is linear in M_L (the payload's own inertia J_L is not estimated) */
            dm = at_least(z[(int)p[25]], -p[26]);
            L = p[22];
            E = p[23];
            pz[0] = p[0] + dm * L * L;
            pz[1] = p[1] + dm * L * L;
            pz[2] = p[2] + dm * L * L;
            pz[3] = p[3] + dm * E * L;
            pz[4] = p[4] + dm * E * E / 4.0;
        }
        q = pz;
    }
    for (i = 0; i < UKF_NX; i++) x[i] = xs0[i] + z[i];
    if (q[21] == 1.0) {
        for (s = 0; s < n_sub; s++) rk4_karnopp(q, x, u, z + 8, h);
    } else {
        for (s = 0; s < n_sub; s++) rk4_sigmoid(q, x, u, z + 8, h);
    }
    for (i = 0; i < UKF_NX; i++) out[i] = x[i] - xs1[i];
    for (i = UKF_NX; i < nz; i++) out[i] = z[i];
}

void ukf_propagate_batch(const double *p, const double *Z, int rows, int nz, const double *xs0, const double *xs1,
                         const double *u, double h, int n_sub, double *out) {
    int r;
    for (r = 0; r < rows; r++) ukf_propagate(p, Z + r * nz, nz, xs0, xs1, u, h, n_sub, out + r * nz);
}
