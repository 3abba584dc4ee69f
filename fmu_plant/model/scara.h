/*
 * SCARA plant: equations of motion only (docs/model.md).
 *
 * No FMI in this file and no global state: every function works on the
 * structures it is given, so any number of instances may coexist.
 * All quantities are SI (rad, m, s, kg, N m, V).
 */
#ifndef SCARA_H
#define SCARA_H

#include "amplifier.h"
#include "scara_dyn.h"

#define SCARA_NX SCARA_DYN_NX

enum { SCARA_FRICTION_NONE = 0, SCARA_FRICTION_KARNOPP = 1 };

typedef struct {
    double L, E;                 /* link length, wrist to load centre */
    double m1, c1, J1;           /* upper arm */
    double m_e;                  /* elbow housing */
    double m2, c2, J2;           /* forearm */
    double m_w;                  /* wrist housing */
    double m3, c3, J3;           /* end effector */
    double M_L, J_L;             /* payload */
    double n1, n2;               /* reductions */
    double Jm1, Jm2;             /* motor inertias */
    double k1, k2;               /* transmission stiffness (arm side) */
    double d1, d2;               /* transmission damping (arm side) */
    double bm1, bm2;             /* motor viscous friction */
    double F_c1, F_c2;           /* Coulomb friction torque (motor side) */
    double stiction_ratio;       /* F_s / F_c */
    double K1, K2;               /* torque per amplifier volt */
    double u_m, u_M;             /* amplifier command limits */
    double tau_amp;              /* the amplifier's current loop: time constant (0: ideal), amplifier.h */
    double sub_step;             /* internal RK4 step */
    int friction_model;          /* SCARA_FRICTION_* */
} ScaraParams;

/* The equations' constants (scara_dyn.h), derived from ScaraParams. */
typedef ScaraDyn ScaraInertia;

/* Continuous state plus the discrete stick/slip mode of each motor. */
typedef struct {
    double x[SCARA_NX];          /* theta1 theta2 theta_m1 theta_m2 and their rates */
    int stuck[2];
    double u_amp[2];             /* the commands the motors' currents correspond to (tau_amp > 0) */
    int amp_ready;
} ScaraState;

void scara_default_params(ScaraParams *p);
/* The equations' constants of a parameter set: lumped inertias, transmissions and motors. */
void scara_inertia(const ScaraParams *p, ScaraInertia *in);

/* dx = f(x) + B u - friction (scara_rhs); motors flagged stuck have zero rate and acceleration. */
void scara_deriv(const ScaraInertia *in, const double x[SCARA_NX], const double u[2], const double F[2],
                 const int stuck[2], double dx[SCARA_NX]);

/* A parameter set that would make the equations meaningless, as a message; NULL if fine. */
const char *scara_check_params(const ScaraParams *p);

/* Start of integration: a Karnopp motor at rest starts stuck. */
void scara_init_modes(const ScaraParams *p, ScaraState *st);

/* Number of whole sub-steps in h, or -1 if h is negative or not a whole
 * number of sub-steps (relative tolerance, since 2e-4/1e-5 is not exact). */
long scara_substeps(const ScaraParams *p, double h);

/* Advance by n_sub RK4 sub-steps with the (already saturated) input held.
 * Returns 0, or -1 if the state became non-finite. */
int scara_advance(const ScaraParams *p, const ScaraInertia *in, ScaraState *st,
                  const double u[2], long n_sub);

/* Load position from the arm angles (paper eqs. 1-2). */
void scara_load_position(const ScaraParams *p, const double x[SCARA_NX], double *x_load, double *y_load);


/* Clamp to the amplifier limits; returns 1 if clamping was needed. */
int scara_saturate(const ScaraParams *p, const double u_in[2], double u_out[2]);

#endif
