/* The four-axis SCARA's dynamics (see scara4_dyn.h and docs/scara4.md). */
#include "scara4_dyn.h"

#include <math.h>

void scara4_inertia(double L, double E, double m1, double c1, double J1, double m_e, double m2, double c2, double J2,
                    double m_w, double J_w, double m3, double c3, double J3, double M_L, double J_L, double m_c,
                    Scara4Dyn *dy) {
    /* every mass beyond the elbow rides at the tip: the wrist housing, the hand and the payload */
    const double m3p = m3 + M_L + m_w, L2 = L * L;
    dy->a1 = J1 + m1 * c1 * c1 + (m_e + m2 + m3p) * L2;
    dy->a2 = J2 + m2 * c2 * c2 + m3p * L2;
    dy->b = m2 * c2 * L + m3p * L2;
    dy->sh = (m3 * c3 + M_L * E) * L;
    dy->JhT = J3 + m3 * c3 * c3 + J_L + M_L * E * E;
    dy->Jw = J_w;
    dy->m_z = m_c + m1 + m_e + m2 + m_w + m3 + M_L;
}

void scara4_mass(const Scara4Dyn *dy, double alpha, double psi, double M[16]) {
    const double c1 = cos(alpha - psi), c2 = cos(alpha + psi), cD = cos(2.0 * alpha);
    const double j4 = (dy->JhT + dy->Jw + dy->Jm[3]) / 4.0;
    M[0] = dy->a1 + dy->sh * c1 + j4;
    M[5] = dy->a2 + dy->sh * c2 + j4;
    M[1] = M[4] = dy->b * cD + 0.5 * dy->sh * (c1 + c2) + j4;
    M[2] = M[8] = dy->sh * c1 + 0.5 * dy->JhT;
    M[6] = M[9] = dy->sh * c2 + 0.5 * dy->JhT;
    M[10] = dy->JhT;
    M[3] = M[12] = M[7] = M[13] = 0.5 * dy->Jm[3];
    M[11] = M[14] = 0.0;
    M[15] = dy->Jm[3];
}

void scara4_mass_partials(const Scara4Dyn *dy, double alpha, double psi, double dA[16], double dP[16]) {
    const double s1 = sin(alpha - psi), s2 = sin(alpha + psi), sD = sin(2.0 * alpha);
    int i;
    for (i = 0; i < 16; i++) dA[i] = dP[i] = 0.0;
    dA[0] = -dy->sh * s1;
    dA[5] = -dy->sh * s2;
    dA[1] = dA[4] = -2.0 * dy->b * sD - 0.5 * dy->sh * (s1 + s2);
    dA[2] = dA[8] = -dy->sh * s1;
    dA[6] = dA[9] = -dy->sh * s2;
    dP[0] = dy->sh * s1;
    dP[5] = -dy->sh * s2;
    dP[1] = dP[4] = 0.5 * dy->sh * (s1 - s2);
    dP[2] = dP[8] = dy->sh * s1;
    dP[6] = dP[9] = -dy->sh * s2;
}

void scara4_transmission(const Scara4Dyn *dy, const double x[SCARA4_NX], double tau[4]) {
    const double *q = x, *w = x + SCARA4_NQ;
    int i;
    for (i = 0; i < 4; i++) {
        /* the joint-side angle each transmission drives: the arm angles, the screw angle z/p, the hand's psi */
        const double side = i == 2 ? q[2] / dy->p : q[i], rate = i == 2 ? w[2] / dy->p : w[i];
        tau[i] = dy->k[i] * (q[4 + i] / dy->n[i] - side) + dy->d[i] * (w[4 + i] / dy->n[i] - rate);
    }
}

void scara4_velocity_terms(const Scara4Dyn *dy, double alpha, double psi, const double v[4], double h[4]) {
    double dA[16], dP[16], Mdot_v[4], wa = 0.0, wp = 0.0;
    const double alpha_dot = 0.5 * (v[0] - v[1]);
    int i, j;
    scara4_mass_partials(dy, alpha, psi, dA, dP);
    for (i = 0; i < 4; i++) {
        double acc = 0.0, qa = 0.0, qp = 0.0;
        for (j = 0; j < 4; j++) {
            acc += (dA[4 * i + j] * alpha_dot + dP[4 * i + j] * v[2]) * v[j];
            qa += dA[4 * i + j] * v[j];
            qp += dP[4 * i + j] * v[j];
        }
        Mdot_v[i] = acc;
        wa += v[i] * qa;
        wp += v[i] * qp;
    }
    /* h_i = (dM/dt v)_i - 1/2 v' (dM/dq_i) v, with dM/dtheta1 = dM/dalpha / 2, dM/dtheta2 = -dM/dalpha / 2 */
    h[0] = Mdot_v[0] - 0.25 * wa;
    h[1] = Mdot_v[1] + 0.25 * wa;
    h[2] = Mdot_v[2] - 0.5 * wp;
    h[3] = Mdot_v[3];
}

/* Solve the n x n symmetric positive definite system A y = r (in place, Cholesky); 0, or -1 if not definite. */
static int spd_solve(double *A, int n, double *r) {
    int i, j, k;
    for (j = 0; j < n; j++) {
        double s = A[j * n + j];
        for (k = 0; k < j; k++) s -= A[j * n + k] * A[j * n + k];
        if (!(s > 0.0)) return -1;
        A[j * n + j] = sqrt(s);
        for (i = j + 1; i < n; i++) {
            double t = A[i * n + j];
            for (k = 0; k < j; k++) t -= A[i * n + k] * A[j * n + k];
            A[i * n + j] = t / A[j * n + j];
        }
    }
    for (i = 0; i < n; i++) {
        for (k = 0; k < i; k++) r[i] -= A[i * n + k] * r[k];
        r[i] /= A[i * n + i];
    }
    for (i = n - 1; i >= 0; i--) {
        for (k = i + 1; k < n; k++) r[i] -= A[k * n + i] * r[k];
        r[i] /= A[i * n + i];
    }
    return 0;
}

/* The coupled block's accelerations acc (4) for its generalised forces Q (4); with motor 4 frozen its
 * acceleration is zero and the other three are solved without it. */
static int block_accelerations(const Scara4Dyn *dy, const double x[SCARA4_NX], const double Q[4], int frozen4,
                               double acc[4]) {
    const double *q = x, *w = x + SCARA4_NQ;
    const double alpha = 0.5 * (q[0] - q[1]), psi = q[3];
    const double v[4] = {w[0], w[1], w[3], frozen4 ? 0.0 : w[7]};
    double M[16], h[4], A[16], r[4];
    int n = frozen4 ? 3 : 4, i, j;
    scara4_mass(dy, alpha, psi, M);
    scara4_velocity_terms(dy, alpha, psi, v, h);
    for (i = 0; i < n; i++) {
        r[i] = Q[i] - h[i];
        for (j = 0; j < n; j++) A[i * n + j] = M[4 * i + j];
    }
    if (spd_solve(A, n, r) != 0) return -1;
    for (i = 0; i < 4; i++) acc[i] = i < n ? r[i] : 0.0;
    return 0;
}

int scara4_rhs(const Scara4Dyn *dy, const double x[SCARA4_NX], const double u[4], const double F[4], double Fz,
               const double *dist, const int *frozen, double dx[SCARA4_NX]) {
    const double *w = x + SCARA4_NQ;
    double tau[4], Q[4], acc[4], m[4];
    int i;
    scara4_transmission(dy, x, tau);
    for (i = 0; i < 4; i++) { /* the motors' own torques: input, transmission, viscous, friction, disturbance */
        m[i] = dy->K[i] * u[i] - tau[i] / dy->n[i] - dy->bm[i] * w[4 + i] - F[i];
        if (dist) m[i] = m[i] + dist[i];
    }
    Q[0] = tau[0];
    Q[1] = tau[1];
    Q[2] = tau[3];
    Q[3] = m[3];
    if (block_accelerations(dy, x, Q, frozen && frozen[3], acc) != 0) return -1;
    for (i = 0; i < SCARA4_NQ; i++) dx[i] = w[i];
    dx[8] = acc[0];
    dx[9] = acc[1];
    dx[11] = acc[2];
    dx[15] = acc[3];
    dx[12] = m[0] / dy->Jm[0];
    dx[13] = m[1] / dy->Jm[1];
    dx[14] = m[2] / dy->Jm[2];
    dx[10] = (tau[2] / dy->p - dy->m_z * dy->g - Fz) / (dy->m_z + dy->J_s / (dy->p * dy->p));
    if (frozen) {
        for (i = 0; i < 4; i++)
            if (frozen[i]) dx[4 + i] = dx[12 + i] = 0.0;
        if (frozen[4]) dx[2] = dx[10] = 0.0;
    }
    return 0;
}

double scara4_holding(const Scara4Dyn *dy, const double x[SCARA4_NX], const double u[4], int i) {
    double xr[SCARA4_NX], tau[4];
    int k;
    for (k = 0; k < SCARA4_NX; k++) xr[k] = x[k];
    xr[i < 4 ? 12 + i : 10] = 0.0; /* the element at rest */
    scara4_transmission(dy, xr, tau);
    if (i == 4) return tau[2] / dy->p - dy->m_z * dy->g;
    if (i < 3) return dy->K[i] * u[i] - tau[i] / dy->n[i] - dy->bm[i] * xr[12 + i];
    {
        /* motor 4 rides on the housing: held at rest relative to it, it must still turn with it, so friction
         * also supplies the coupling with the arm's acceleration (the block solved with motor 4 frozen) */
        double Q[4], acc[4], M[16], h[4];
        const double v[4] = {xr[8], xr[9], xr[11], 0.0};
        Q[0] = tau[0];
        Q[1] = tau[1];
        Q[2] = tau[3];
        Q[3] = 0.0;
        if (block_accelerations(dy, xr, Q, 1, acc) != 0) return 0.0;
        scara4_mass(dy, 0.5 * (xr[0] - xr[1]), xr[3], M);
        scara4_velocity_terms(dy, 0.5 * (xr[0] - xr[1]), xr[3], v, h);
        return dy->K[3] * u[3] - tau[3] / dy->n[3] - h[3] - (M[12] * acc[0] + M[13] * acc[1] + M[14] * acc[2]);
    }
}

double scara4_energy(const Scara4Dyn *dy, const double x[SCARA4_NX]) {
    const double *q = x, *w = x + SCARA4_NQ;
    const double v[4] = {w[0], w[1], w[3], w[7]};
    double M[16], e = 0.0, delta[4];
    int i, j;
    scara4_mass(dy, 0.5 * (q[0] - q[1]), q[3], M);
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) e += 0.5 * v[i] * M[4 * i + j] * v[j];
    e += 0.5 * (dy->Jm[0] * w[4] * w[4] + dy->Jm[1] * w[5] * w[5] + dy->Jm[2] * w[6] * w[6]);
    e += 0.5 * (dy->m_z + dy->J_s / (dy->p * dy->p)) * w[2] * w[2];
    delta[0] = q[4] / dy->n[0] - q[0];
    delta[1] = q[5] / dy->n[1] - q[1];
    delta[2] = q[6] / dy->n[2] - q[2] / dy->p;
    delta[3] = q[7] / dy->n[3] - q[3];
    for (i = 0; i < 4; i++) e += 0.5 * dy->k[i] * delta[i] * delta[i];
    return e + dy->m_z * dy->g * q[2];
}

void scara4_load(double L, double E, const double x[SCARA4_NX], double pose[4]) {
    const double alpha = 0.5 * (x[0] - x[1]), phi = 0.5 * (x[0] + x[1]), hand = phi + x[3];
    const double R = 2.0 * L * cos(alpha);
    pose[0] = R * cos(phi) + E * cos(hand);
    pose[1] = R * sin(phi) + E * sin(hand);
    pose[2] = x[2];
    pose[3] = hand;
}

void scara4_load_batch(double L, double E, long n, const double *x, double *pose) {
    long r;
    for (r = 0; r < n; r++) scara4_load(L, E, x + SCARA4_NX * r, pose + 4 * r);
}
