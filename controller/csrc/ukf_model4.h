/* The UKF's process model on the four-axis SCARA: its 16 states plus the four motors' disturbance torques, and
 * optionally the payload's deviation from the model.
 *
 * As ukf_model.h for the two-axis arm: states are deviations from the reference, z = [x - x*, d]; propagation
 * from sample k to k + 1 is RK4 on x*_k + z with the input held, then x*_{k+1} subtracted. The dynamics are the
 * plant's own (scara4_dyn.h) with smooth friction: F_c tanh(v / v_s) on each motor, and on the carriage its
 * guides' and the screw's loss, (F_cz + (1 - eta_s) |tau3 / p|) tanh(dz n3 / (p v_s)) (the motor's v_s carried
 * to the carriage); or the plant's Karnopp stick-slip on the same five elements, decided once per sub-step: with no
 * stuck flag in the state, an element counts as stuck when friction alone could stop it within the sub-step and
 * stiction holds what would move it (its disturbance included). Plain C99, no allocation, no global state. */
#ifndef SCARA_UKF_MODEL4_H
#define SCARA_UKF_MODEL4_H

#include "scara4_dyn.h"

#define UKF4_NX SCARA4_NX /* plant states */
#define UKF4_NZ 20        /* plant states and the four disturbance torques */

typedef struct {
    Scara4Dyn dyn;  /* the nominal model's equations */
    double F_c[4];  /* the motors' Coulomb friction levels [N m] */
    double F_cz;    /* the carriage's guides and seals [N] */
    double eta_s;   /* the ball screw's efficiency */
    double v_s;     /* the sigmoid's velocity scale at the motors [rad/s] */
    double stiction_ratio; /* F_s / F_c (Karnopp) */
    double karnopp; /* 1: the plant's stick-slip on the motors and the carriage (UKF_FRICTION_KARNOPP), 0: sigmoid */
    double L, E;    /* link length and wrist axis to load centre [m]: the payload state moves the inertias */
    double M_L;     /* the model's payload [kg] */
    int payload_index; /* where the state holds the payload's deviation (-1: not estimated) */
} Ukf4Model;

/* Every field of Ukf4Model as X(name, count), so that a reader of the exported data file can fill it by name. */
#define UKF4_MODEL_DOUBLES(X)                                                                                    \
    X(dyn.a1, 1) X(dyn.a2, 1) X(dyn.b, 1) X(dyn.sh, 1) X(dyn.JhT, 1) X(dyn.Jw, 1) X(dyn.n, 4) X(dyn.k, 4)          \
    X(dyn.d, 4) X(dyn.Jm, 4) X(dyn.bm, 4) X(dyn.K, 4) X(dyn.m_z, 1) X(dyn.J_s, 1) X(dyn.p, 1) X(dyn.g, 1)         \
    X(F_c, 4) X(F_cz, 1) X(eta_s, 1) X(v_s, 1) X(stiction_ratio, 1) X(karnopp, 1) X(L, 1) X(E, 1) X(M_L, 1)
#define UKF4_MODEL_INTS(X) X(payload_index)

/* Every row of Z (rows x nz, the sigma points) into the rows of out, with n_sub sub-steps of h [s]. model: a
 * Ukf4Model (void, for the UKF's propagation hook). */
void ukf4_propagate_batch(const void *model, const double *Z, int rows, int nz, const double *xs0, const double *xs1,
                          const double *u, double h, int n_sub, double *out);

#endif
