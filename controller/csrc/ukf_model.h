/* The UKF's process model: the SCARA's 8 states plus the motor disturbance torques, and optionally the
 * friction levels' and the payload's deviations from the model.
 *
 * States are deviations from the reference, z = [x - x*, d, ...]. Propagation from sample k to k + 1:
 * RK4 on the absolute state x*_k + z with the input held, then subtract x*_{k+1}. The dynamics are the
 * plant's own (scara_dyn.h); friction is the sigmoid F_c tanh(v / v_s) or the plant's Karnopp stick-slip
 * with the mode decided once per sub-step. Plain C99, no allocation, no global state.
 */
#ifndef SCARA_UKF_MODEL_H
#define SCARA_UKF_MODEL_H

#include "scara_dyn.h"

#define UKF_NX SCARA_DYN_NX /* plant states */
#define UKF_NZ0 10          /* plant states and the two disturbance torques */

#define UKF_FRICTION_SIGMOID 0
#define UKF_FRICTION_KARNOPP 1

/* The process model's numbers, filled by controller.ukf_model.process_model. */
typedef struct {
    ScaraDyn dyn;          /* the nominal model's equations */
    double F_c[2];         /* Coulomb friction levels [N m] */
    double v_s;            /* the sigmoid's velocity scale [rad/s] */
    double stiction_ratio; /* F_s / F_c (Karnopp) */
    double L, E;           /* link length and wrist to load centre [m]: the payload state moves the inertias */
    double M_L;            /* the model's payload [kg] */
    int friction;          /* UKF_FRICTION_SIGMOID or UKF_FRICTION_KARNOPP */
    int friction_index;    /* where the state holds the friction levels' deviations (-1: not estimated) */
    int payload_index;     /* where it holds the payload's deviation (-1: not estimated) */
    int held;              /* Karnopp: bit i set starts motor i at rest in every point, stuck while stiction holds
                            * it (an IMM mode, imm.h); 0: each point's own rate decides */
} UkfModel;

/* Every field of UkfModel as X(name, count) (the scalars and arrays of its dyn first), so that a reader of
 * the exported data file can fill it by name. */
#define UKF_MODEL_DOUBLES(X)                                                                                    \
    X(dyn.a1, 1) X(dyn.a2, 1) X(dyn.b, 1) X(dyn.s, 1) X(dyn.j, 1) X(dyn.n, 2) X(dyn.k, 2) X(dyn.d, 2) X(dyn.Jm, 2) \
    X(dyn.bm, 2) X(dyn.K, 2) X(F_c, 2) X(v_s, 1) X(stiction_ratio, 1) X(L, 1) X(E, 1) X(M_L, 1)
#define UKF_MODEL_INTS(X) X(friction) X(friction_index) X(payload_index) X(held)

/* One point: out = [RK4(x*_k + z[:8]) - x*_{k+1}, z[8:nz]], with n_sub sub-steps of h [s]. */
void ukf_propagate(const UkfModel *m, const double *z, int nz, const double *xs0, const double *xs1, const double *u,
                   double h, int n_sub, double *out);

/* Every row of Z (rows x nz, the sigma points) into the rows of out. */
void ukf_propagate_batch(const UkfModel *m, const double *Z, int rows, int nz, const double *xs0, const double *xs1,
                         const double *u, double h, int n_sub, double *out);

#endif
