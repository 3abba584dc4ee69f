/* The two-axis SCARA's dynamics, written once (see scara_dyn.h). Operation order matters: the plant and the
 * UKF's process model give the same bits as before they shared this file (-ffp-contract=off). */
#include "scara_dyn.h"

#include <math.h>

void scara_dyn_inertia(double L, double E, double m1, double c1, double J1, double m_e, double m2, double c2,
                       double J2, double m_w, double m3, double c3, double J3, double M_L, double J_L, ScaraDyn *dy) {
    const double m3p = m3 + M_L + m_w;
    const double s3 = m3 * c3 + M_L * E;
    const double J3W = J3 + m3 * c3 * c3 + J_L + M_L * E * E;
    const double L2 = L * L;
    dy->a1 = J1 + m1 * c1 * c1 + (m_e + m2 + m3p) * L2;
    dy->a2 = J2 + m2 * c2 * c2 + m3p * L2;
    dy->b = m2 * c2 * L + m3p * L2;
    dy->s = s3 * L;
    dy->j = J3W / 4.0;
}

/* dM/dD = [[p, q], [q, p]] and the derivatives of the velocity terms' coefficients. */
typedef struct {
    double p, q, dp, dq;
} Coeffs;

static Coeffs coeffs(const ScaraDyn *dy, double cH, double sH, double cD, double sD) {
    Coeffs c;
    c.p = -0.5 * dy->s * sH;
    c.q = -dy->b * sD - 0.5 * dy->s * sH;
    c.dp = -0.25 * dy->s * cH;
    c.dq = -dy->b * cD - 0.25 * dy->s * cH;
    return c;
}

/* dh/dD at the rates w */
static void dh_dD(const Coeffs *c, double w1, double w2, double out[2]) {
    out[0] = 0.5 * c->dp * w1 * w1 - c->dp * w1 * w2 - 0.5 * c->dp * w2 * w2 - c->dq * w2 * w2;
    out[1] = c->dq * w1 * w1 + 0.5 * c->dp * w1 * w1 + c->dp * w1 * w2 - 0.5 * c->dp * w2 * w2;
}

/* dh/dw, row-major 2 x 2 */
static void dh_dw(const Coeffs *c, double w1, double w2, double out[4]) {
    out[0] = c->p * w1 - c->p * w2;
    out[1] = -c->p * w1 - c->p * w2 - 2.0 * c->q * w2;
    out[2] = 2.0 * c->q * w1 + c->p * w1 + c->p * w2;
    out[3] = c->p * w1 - c->p * w2;
}

void scara_inverse_dynamics(const ScaraDyn *dy, const double th[2], const double w[2], const double a[2],
                            const double jerk[2], double tau[2], double dtau[2]) {
    double cH, sH, cD, sD, M[3], h[2], hD[2], hw[4], dD;
    Coeffs c;
    scara_dyn_trig(th[0] - th[1], &cH, &sH, &cD, &sD);
    scara_dyn_mass_of(dy, cH, cD, M);
    scara_dyn_velocity_of(dy, sH, sD, w[0], w[1], h);
    tau[0] = M[0] * a[0] + M[1] * a[1] + h[0];
    tau[1] = M[1] * a[0] + M[2] * a[1] + h[1];
    if (!dtau) return;
    c = coeffs(dy, cH, sH, cD, sD);
    dD = w[0] - w[1];
    dh_dD(&c, w[0], w[1], hD);
    dh_dw(&c, w[0], w[1], hw);
    /* d/dt (M a) = M' dD a + M jerk; d/dt h = (dh/dD) dD + (dh/dw) a */
    dtau[0] = (c.p * a[0] + c.q * a[1]) * dD + (M[0] * jerk[0] + M[1] * jerk[1]) + (hD[0] * dD + hw[0] * a[0] + hw[1] * a[1]);
    dtau[1] = (c.q * a[0] + c.p * a[1]) * dD + (M[1] * jerk[0] + M[2] * jerk[1]) + (hD[1] * dD + hw[2] * a[0] + hw[3] * a[1]);
}

void scara_jacobian(const ScaraDyn *dy, const double x[SCARA_DYN_NX], double A[SCARA_DYN_NX * SCARA_DYN_NX]) {
    double cH, sH, cD, sD, M[3], h[2], tau[2], hD[2], hw[4], det, Mi[4], acc[2], dr[2][SCARA_DYN_NX];
    Coeffs c;
    int i, k;
    for (i = 0; i < SCARA_DYN_NX * SCARA_DYN_NX; i++) A[i] = 0.0;
    scara_dyn_trig(x[0] - x[1], &cH, &sH, &cD, &sD);
    scara_dyn_mass_of(dy, cH, cD, M);
    scara_dyn_velocity_of(dy, sH, sD, x[4], x[5], h);
    scara_transmission(dy, x, tau);
    det = M[0] * M[2] - M[1] * M[1];
    Mi[0] = M[2] / det;
    Mi[1] = -M[1] / det;
    Mi[2] = -M[1] / det;
    Mi[3] = M[0] / det;
    acc[0] = Mi[0] * (tau[0] - h[0]) + Mi[1] * (tau[1] - h[1]);
    acc[1] = Mi[2] * (tau[0] - h[0]) + Mi[3] * (tau[1] - h[1]);
    c = coeffs(dy, cH, sH, cD, sD);
    dh_dD(&c, x[4], x[5], hD);
    dh_dw(&c, x[4], x[5], hw);
    for (i = 0; i < 2; i++) { /* d(tau - h - M' acc dD)/dx, row i */
        double col = hD[i] + (i == 0 ? c.p * acc[0] + c.q * acc[1] : c.q * acc[0] + c.p * acc[1]);
        for (k = 0; k < SCARA_DYN_NX; k++) dr[i][k] = 0.0;
        dr[i][i] = -dy->k[i];
        dr[i][2 + i] = dy->k[i] / dy->n[i];
        dr[i][4 + i] = -dy->d[i];
        dr[i][6 + i] = dy->d[i] / dy->n[i];
        dr[i][0] -= col;
        dr[i][1] += col;
        dr[i][4] -= hw[2 * i];
        dr[i][5] -= hw[2 * i + 1];
    }
    A[0 * SCARA_DYN_NX + 4] = A[1 * SCARA_DYN_NX + 5] = A[2 * SCARA_DYN_NX + 6] = A[3 * SCARA_DYN_NX + 7] = 1.0;
    for (k = 0; k < SCARA_DYN_NX; k++) {
        A[4 * SCARA_DYN_NX + k] = Mi[0] * dr[0][k] + Mi[1] * dr[1][k];
        A[5 * SCARA_DYN_NX + k] = Mi[2] * dr[0][k] + Mi[3] * dr[1][k];
    }
    for (i = 0; i < 2; i++) { /* the motors: -(d tau / dx) / n - bm, over Jm */
        double *row = A + (6 + i) * SCARA_DYN_NX;
        row[i] = (dy->k[i] / dy->n[i]) / dy->Jm[i];
        row[2 + i] = (-(dy->k[i] / dy->n[i]) / dy->n[i]) / dy->Jm[i];
        row[4 + i] = (dy->d[i] / dy->n[i]) / dy->Jm[i];
        row[6 + i] = (-(dy->d[i] / dy->n[i]) / dy->n[i] - dy->bm[i]) / dy->Jm[i];
    }
}

double scara_energy(const ScaraDyn *dy, const double x[SCARA_DYN_NX]) {
    double M[3], e = 0.0;
    int i;
    scara_mass(dy, x[0] - x[1], M);
    e += 0.5 * (M[0] * x[4] * x[4] + 2.0 * M[1] * x[4] * x[5] + M[2] * x[5] * x[5]);
    for (i = 0; i < 2; i++) {
        const double del = x[2 + i] / dy->n[i] - x[i];
        e += 0.5 * dy->Jm[i] * x[6 + i] * x[6 + i] + 0.5 * dy->k[i] * del * del;
    }
    return e;
}

void scara_load(double L, double E, double theta1, double theta2, double *x_load, double *y_load) {
    const double R = 2.0 * L * cos(0.5 * (theta1 - theta2)) + E;
    const double phi = 0.5 * (theta1 + theta2);
    *x_load = R * cos(phi);
    *y_load = R * sin(phi);
}

void scara_rhs_batch(const ScaraDyn *dy, long n, const double *x, const double *u, const double *F_c, double v_s,
                     const double *dist, double *dx) {
    long r;
    for (r = 0; r < n; r++) {
        const double *xr = x + SCARA_DYN_NX * r;
        double F[2] = {0.0, 0.0};
        if (F_c) {
            F[0] = scara_friction_sigmoid(F_c[0], xr[6], v_s);
            F[1] = scara_friction_sigmoid(F_c[1], xr[7], v_s);
        }
        scara_rhs(dy, xr, u + 2 * r, F, dist ? dist + 2 * r : 0, dx + SCARA_DYN_NX * r);
    }
}

void scara_inverse_dynamics_batch(const ScaraDyn *dy, long n, const double *th, const double *w, const double *a,
                                  const double *jerk, double *tau, double *dtau) {
    long r;
    for (r = 0; r < n; r++)
        scara_inverse_dynamics(dy, th + 2 * r, w + 2 * r, a + 2 * r, jerk + 2 * r, tau + 2 * r, dtau + 2 * r);
}

void scara_jacobian_batch(const ScaraDyn *dy, long n, const double *x, double *A) {
    long r;
    for (r = 0; r < n; r++) scara_jacobian(dy, x + SCARA_DYN_NX * r, A + SCARA_DYN_NX * SCARA_DYN_NX * r);
}

void scara_energy_batch(const ScaraDyn *dy, long n, const double *x, double *E) {
    long r;
    for (r = 0; r < n; r++) E[r] = scara_energy(dy, x + SCARA_DYN_NX * r);
}

void scara_mass_batch(const ScaraDyn *dy, long n, const double *D, double *M) {
    long r;
    for (r = 0; r < n; r++) scara_mass(dy, D[r], M + 3 * r);
}

void scara_load_batch(double L, double E, long n, const double *theta1, const double *theta2, double *x_load,
                      double *y_load) {
    long r;
    for (r = 0; r < n; r++) scara_load(L, E, theta1[r], theta2[r], x_load + r, y_load + r);
}
