/*
 * The two-axis SCARA's dynamics, written once (docs/model.md, Equations of motion): the mass matrix, the
 * velocity terms, the transmission and the friction law. The plant FMU's right-hand side (scara.c), the
 * UKF's process model (controller/csrc/ukf_model.c), the reference's inverse dynamics and the LTV model's
 * Jacobian (through the controller's C library, from Python) are all built from these functions.
 *
 * Plain C99, no FMI, no allocation, no global state. State order:
 *   x = [theta1, theta2, theta_m1, theta_m2, dtheta1, dtheta2, dtheta_m1, dtheta_m2].
 */
#ifndef SCARA_DYN_H
#define SCARA_DYN_H

#define SCARA_DYN_NX 8

#include <math.h>

/* Everything the equations read: the lumped inertias and, per joint, the transmission and the motor. */
typedef struct {
    double a1, a2, b, s, j; /* lumped inertia constants (docs/model.md) */
    double n[2];            /* reductions */
    double k[2], d[2];      /* transmission stiffness and damping (arm side) */
    double Jm[2], bm[2];    /* motor inertia and viscous friction */
    double K[2];            /* torque per amplifier volt */
} ScaraDyn;

/* The lumped inertias from the physical parameters (m3p = m3 + M_L + m_w). */
void scara_dyn_inertia(double L, double E, double m1, double c1, double J1, double m_e, double m2, double c2,
                       double J2, double m_w, double m3, double c3, double J3, double M_L, double J_L, ScaraDyn *dy);

/* The hot path (every RK4 stage of the plant and of the UKF's sigma points) is defined here, so that it inlines
 * into its callers; the rest is in scara_dyn.c. */

/* cos, sin of D/2 and, by the double-angle identities, of D: one sincos per evaluation instead of two. */
static inline void scara_dyn_trig(double D, double *cH, double *sH, double *cD, double *sD) {
    *cH = cos(0.5 * D);
    *sH = sin(0.5 * D);
    *cD = 2.0 * *cH * *cH - 1.0;
    *sD = 2.0 * *sH * *cH;
}

/* M(D), D = theta1 - theta2: M11, M12 (= M21), M22, from cos(D/2) and cos D. */
static inline void scara_dyn_mass_of(const ScaraDyn *dy, double cH, double cD, double M[3]) {
    M[0] = dy->a1 + dy->s * cH + dy->j;
    M[1] = dy->b * cD + dy->s * cH + dy->j;
    M[2] = dy->a2 + dy->s * cH + dy->j;
}

/* The velocity (Coriolis and centrifugal) torques h at the arm rates w1, w2, from sin(D/2) and sin D. */
static inline void scara_dyn_velocity_of(const ScaraDyn *dy, double sH, double sD, double w1, double w2, double h[2]) {
    const double pc = -0.5 * dy->s * sH;
    const double qc = -dy->b * sD - 0.5 * dy->s * sH;
    h[0] = 0.5 * pc * w1 * w1 - pc * w1 * w2 - 0.5 * pc * w2 * w2 - qc * w2 * w2;
    h[1] = qc * w1 * w1 + 0.5 * pc * w1 * w1 + pc * w1 * w2 - 0.5 * pc * w2 * w2;
}

static inline void scara_mass(const ScaraDyn *dy, double D, double M[3]) {
    double cH, sH, cD, sD;
    scara_dyn_trig(D, &cH, &sH, &cD, &sD);
    scara_dyn_mass_of(dy, cH, cD, M);
}

/* Arm-side transmission torques tau_i = k_i (theta_mi / n_i - theta_i) + d_i (dtheta_mi / n_i - dtheta_i). */
static inline void scara_transmission(const ScaraDyn *dy, const double x[SCARA_DYN_NX], double tau[2]) {
    int i;
    for (i = 0; i < 2; i++) tau[i] = dy->k[i] * (x[2 + i] / dy->n[i] - x[i]) + dy->d[i] * (x[6 + i] / dy->n[i] - x[4 + i]);
}

/* The motor torque without Coulomb friction, K u - tau / n - bm dtheta_m (+ dist): what stiction must hold. */
static inline double scara_net_motor_torque(const ScaraDyn *dy, const double x[SCARA_DYN_NX], const double u[2],
                                            const double *dist, int i) {
    const double tau = dy->k[i] * (x[2 + i] / dy->n[i] - x[i]) + dy->d[i] * (x[6 + i] / dy->n[i] - x[4 + i]);
    const double t = dy->K[i] * u[i] - tau / dy->n[i] - dy->bm[i] * x[6 + i];
    return dist ? t + dist[i] : t;
}

/* dx = f(x) + B u with the motor friction torques F and, if dist is not NULL, additive motor torques. */
static inline void scara_rhs(const ScaraDyn *dy, const double x[SCARA_DYN_NX], const double u[2], const double F[2],
                             const double *dist, double dx[SCARA_DYN_NX]) {
    double cH, sH, cD, sD, M[3], h[2], tau[2], r1, r2, det;
    int i;
    scara_dyn_trig(x[0] - x[1], &cH, &sH, &cD, &sD);
    scara_dyn_mass_of(dy, cH, cD, M);
    scara_dyn_velocity_of(dy, sH, sD, x[4], x[5], h);
    scara_transmission(dy, x, tau);
    r1 = tau[0] - h[0];
    r2 = tau[1] - h[1];
    det = M[0] * M[2] - M[1] * M[1];
    dx[0] = x[4];
    dx[1] = x[5];
    dx[2] = x[6];
    dx[3] = x[7];
    dx[4] = (M[2] * r1 - M[1] * r2) / det;
    dx[5] = (M[0] * r2 - M[1] * r1) / det;
    for (i = 0; i < 2; i++) {
        double m = dy->K[i] * u[i] - tau[i] / dy->n[i] - dy->bm[i] * x[6 + i] - F[i];
        if (dist) m = m + dist[i];
        dx[6 + i] = m / dy->Jm[i];
    }
}

/* The friction law. Smooth (the models'): F_c tanh(v / v_s). Stiction (the plant's Karnopp law): a motor at
 * rest stays at rest while |net torque| <= ratio F_c. */
static inline double scara_friction_sigmoid(double F_c, double v, double v_s) { return F_c * tanh(v / v_s); }
static inline int scara_stiction_holds(double net, double F_c, double ratio) { return fabs(net) <= ratio * F_c; }
static inline double scara_sign(double v) { return (v > 0.0) - (v < 0.0); }

/* Inverse dynamics: tau = M(D) a + h(D, w) and its time derivative for the jerk j (analytically). */
void scara_inverse_dynamics(const ScaraDyn *dy, const double th[2], const double w[2], const double a[2],
                            const double jerk[2], double tau[2], double dtau[2]);

/* The Jacobian df/dx of the friction-free right-hand side at x, row-major 8 x 8 (B = df/du is constant:
 * K_i / Jm_i at (6 + i, i)). */
void scara_jacobian(const ScaraDyn *dy, const double x[SCARA_DYN_NX], double A[SCARA_DYN_NX * SCARA_DYN_NX]);

/* Kinetic plus elastic energy (conserved without damping and friction). */
double scara_energy(const ScaraDyn *dy, const double x[SCARA_DYN_NX]);

/* Load centre from the arm angles (paper eqs. 1-2). */
void scara_load(double L, double E, double theta1, double theta2, double *x_load, double *y_load);

/* Batches over n rows, for Python (controller.model): states n x 8, inputs n x 2, ... */
void scara_rhs_batch(const ScaraDyn *dy, long n, const double *x, const double *u, const double *F_c, double v_s,
                     const double *dist, double *dx); /* F_c (2) NULL: no friction; else sigmoid with v_s */
void scara_inverse_dynamics_batch(const ScaraDyn *dy, long n, const double *th, const double *w, const double *a,
                                  const double *jerk, double *tau, double *dtau);
void scara_jacobian_batch(const ScaraDyn *dy, long n, const double *x, double *A);
void scara_energy_batch(const ScaraDyn *dy, long n, const double *x, double *E);
void scara_mass_batch(const ScaraDyn *dy, long n, const double *D, double *M);
void scara_load_batch(double L, double E, long n, const double *theta1, const double *theta2, double *x_load,
                      double *y_load);

#endif
