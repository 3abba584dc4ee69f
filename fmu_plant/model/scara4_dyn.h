/*
 * The four-axis SCARA's dynamics, written once (docs/scara4.md): today's coaxial-drive arm, a lift that raises
 * the whole arm on a ball screw against gravity, and a wrist motor that turns the hand. No FMI, no allocation,
 * no global state.
 *
 * State (16): q = [theta1, theta2, z, psi, theta_m1, theta_m2, theta_m3, theta_m4] and their rates, in that
 * order. theta1, theta2: absolute arm angles; z: the carriage height [m]; psi: the hand's angle relative to the
 * band-held wrist housing (the hand points at phi + psi, phi = (theta1 + theta2)/2); theta_m4: motor 4's angle
 * relative to the housing it sits in.
 *
 * Equations (Lagrange, docs/scara4.md): the arm, the hand and motor 4 are coupled through one 4 x 4 mass matrix
 * Ma(alpha, psi) over qa = [theta1, theta2, psi, theta_m4], alpha = (theta1 - theta2)/2:
 *     Ma qa'' + h(qa, qa') = [tau1, tau2, tau4, K4 u4 - tau4/n4 - bm4 w_m4 - F4]
 * motors 1 and 2 as in the two-axis arm, and the lift on its own (gravity acts only there):
 *     (m_z + J_s/p^2) z'' = tau3/p - m_z g - F_z,      Jm3 w_m3' = K3 u3 - tau3/n3 - bm3 w_m3 - F3
 * with the transmission torques tau_i = k_i delta_i + d_i delta_i' (delta_1,2 = theta_mi/n_i - theta_i,
 * delta_3 = theta_m3/n3 - z/p on the screw, delta_4 = theta_m4/n4 - psi) and p = lead / (2 pi).
 */
#ifndef SCARA4_DYN_H
#define SCARA4_DYN_H

#define SCARA4_NX 16
#define SCARA4_NQ 8

typedef struct {
    double a1, a2, b;      /* the arm's lumped inertias with every mass at the tip, but not the hand's offset */
    double sh;             /* (m3 c3 + M_L E) L: the hand's first moment times the link length */
    double JhT;            /* the hand's inertia about the wrist axis: J3 + m3 c3^2 + J_L + M_L E^2 */
    double Jw;             /* the wrist housing's (with motor 4's stator) about the wrist axis */
    double n[4], k[4], d[4], Jm[4], bm[4], K[4]; /* per axis: arm 1, arm 2, lift, wrist */
    double m_z;            /* everything the screw lifts [kg] */
    double J_s;            /* the screw's inertia [kg m^2] */
    double p;              /* lead / (2 pi) [m/rad] */
    double g;              /* gravity [m/s^2] */
} Scara4Dyn;

/* The lumped inertias and the lifted mass (a1, a2, b, sh, JhT, Jw, m_z) from the bodies' parameters. */
void scara4_inertia(double L, double E, double m1, double c1, double J1, double m_e, double m2, double c2, double J2,
                    double m_w, double J_w, double m3, double c3, double J3, double M_L, double J_L, double m_c,
                    Scara4Dyn *dy);

/* The coupled block's mass matrix Ma (4 x 4, row-major, symmetric) at alpha, psi, and its derivatives. */
void scara4_mass(const Scara4Dyn *dy, double alpha, double psi, double M[16]);
void scara4_mass_partials(const Scara4Dyn *dy, double alpha, double psi, double dM_alpha[16], double dM_psi[16]);

/* The coupled block's velocity terms h (4) at its coordinates' rates v = [w1, w2, w_psi, w_m4]. */
void scara4_velocity_terms(const Scara4Dyn *dy, double alpha, double psi, const double v[4], double h[4]);

/* The transmission torques tau[4] (arm side, screw side, hand side). */
void scara4_transmission(const Scara4Dyn *dy, const double x[SCARA4_NX], double tau[4]);

/* dx = f(x) + B u with the motor friction torques F[4], the carriage's friction force Fz and additive motor
 * torques dist[4] (or NULL). frozen[5] (or NULL): motors 1-4 and the carriage held at rest by stiction; their
 * rate and acceleration are zero and the coupled block is solved without them. Returns 0, or -1 if the mass
 * matrix is singular. */
int scara4_rhs(const Scara4Dyn *dy, const double x[SCARA4_NX], const double u[4], const double F[4], double Fz,
               const double *dist, const int *frozen, double dx[SCARA4_NX]);

/* The torque (force, for the carriage: index 4) that friction must supply to keep element i at rest, at state
 * x with its rate at zero: what stiction has to hold. */
double scara4_holding(const Scara4Dyn *dy, const double x[SCARA4_NX], const double u[4], int i);

/* Kinetic, elastic and gravitational energy. */
double scara4_energy(const Scara4Dyn *dy, const double x[SCARA4_NX]);

/* The load: x, y [m] of its centre, z [m] and the hand's angle phi + psi [rad]. */
void scara4_load(double L, double E, const double x[SCARA4_NX], double pose[4]);

/* The same over n states (n x 16) into pose (n x 4), for Python. */
void scara4_load_batch(double L, double E, long n, const double *x, double *pose);

#endif
