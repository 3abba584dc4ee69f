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

/* M(D), D = theta1 - theta2: M11, M12 (= M21), M22. cos D by the double-angle identity from cos(D/2). */
void scara_mass(const ScaraDyn *dy, double D, double M[3]);

/* The velocity (Coriolis and centrifugal) torques h at D and the arm rates w1, w2. */
void scara_velocity_terms(const ScaraDyn *dy, double D, double w1, double w2, double h[2]);

/* Arm-side transmission torques tau_i = k_i (theta_mi / n_i - theta_i) + d_i (dtheta_mi / n_i - dtheta_i). */
void scara_transmission(const ScaraDyn *dy, const double x[SCARA_DYN_NX], double tau[2]);

/* The motor torque without Coulomb friction, K u - tau / n - bm dtheta_m (+ dist): what stiction must hold. */
double scara_net_motor_torque(const ScaraDyn *dy, const double x[SCARA_DYN_NX], const double u[2],
                              const double *dist, int i);

/* dx = f(x) + B u with the motor friction torques F and, if dist is not NULL, additive motor torques. */
void scara_rhs(const ScaraDyn *dy, const double x[SCARA_DYN_NX], const double u[2], const double F[2],
               const double *dist, double dx[SCARA_DYN_NX]);

/* The friction law. Smooth (the models'): F_c tanh(v / v_s). Stiction (the plant's Karnopp law): a motor at
 * rest stays at rest while |net torque| <= ratio F_c. */
double scara_friction_sigmoid(double F_c, double v, double v_s);
int scara_stiction_holds(double net_torque, double F_c, double ratio);
double scara_sign(double v);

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
