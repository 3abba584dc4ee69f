/*
 * The four-axis SCARA plant (docs/scara4.md): parameters, Karnopp stick-slip on the four motors and on the
 * carriage, and a fixed-step RK4 integrator over the dynamics of scara4_dyn.h. No FMI, no global state.
 */
#ifndef SCARA4_H
#define SCARA4_H

#include "amplifier.h"
#include "scara4_dyn.h"

#define SCARA4_NU 4
#define SCARA4_NF 5 /* friction elements: motors 1-4 and the carriage */

enum { SCARA4_FRICTION_NONE = 0, SCARA4_FRICTION_KARNOPP = 1 };

typedef struct {
    double L, E, m1, c1, J1, m_e, m2, c2, J2, m_w, J_w, m3, c3, J3, M_L, J_L;
    double n1, n2, Jm1, Jm2, k1, k2, d1, d2, bm1, bm2, F_c1, F_c2, K1, K2;
    double m_c, lead, J_s, n3, Jm3, k3, d3, bm3, F_c3, K3, F_cz, eta_s, g;
    double n4, Jm4, k4, d4, bm4, F_c4, K4;
    double stiction_ratio, u_m, u_M;
    double tau_amp;    /* the amplifier's current loop: time constant (0: ideal), amplifier.h */
    double sub_step;   /* internal RK4 step */
    int friction_model; /* SCARA4_FRICTION_* */
} Scara4Params;

typedef struct {
    double x[SCARA4_NX];
    int stuck[SCARA4_NF];
    double u_amp[SCARA4_NU]; /* the commands the motors' currents correspond to (tau_amp > 0) */
    int amp_ready;
} Scara4State;

void scara4_default_params(Scara4Params *p);

/* A parameter set that would make the equations meaningless, as a message; NULL if fine. */
const char *scara4_check_params(const Scara4Params *p);

/* The equations' constants of a parameter set. */
void scara4_dynamics(const Scara4Params *p, Scara4Dyn *dy);

/* The carriage's Coulomb friction at state x: F_cz plus 1 - eta_s of the axial load in the screw, |tau3 / p|. */
double scara4_carriage_friction(const Scara4Params *p, const Scara4Dyn *dy, const double x[SCARA4_NX]);

/* Start of integration: an element at rest starts stuck (Karnopp). */
void scara4_init_modes(const Scara4Params *p, Scara4State *st);

/* Whole sub-steps in h, or -1 (relative tolerance: 2e-4 / 1e-5 is not exact in floating point). */
long scara4_substeps(const Scara4Params *p, double h);

/* n_sub RK4 sub-steps with the (saturated) input held; 0, or -1 if the state became non-finite. */
int scara4_advance(const Scara4Params *p, const Scara4Dyn *dy, Scara4State *st, const double u[SCARA4_NU],
                   long n_sub);

/* Clamp to the amplifier limits; 1 if clamping was needed. */
int scara4_saturate(const Scara4Params *p, const double u_in[SCARA4_NU], double u_out[SCARA4_NU]);

#endif
