/* The UKF's process model: the SCARA's 8 states plus the motor disturbance torques, and optionally the
 * friction levels' and the payload's deviations from the model.
 *
 * States are deviations from the reference, z = [x - x*, d, ...]. Propagation from sample k to k + 1:
 * RK4 on the absolute state x*_k + z with the input held, then subtract x*_{k+1}. Friction is the
 * sigmoid F_c tanh(v / v_s) or the plant's Karnopp stick-slip with the mode decided once per sub-step.
 *
 * The parameter vector (UKF_NP entries, packed by controller.ukf_model.pack_params):
 *   0-4 the lumped inertias a1, a2, b, s, j;  5-6 n1, n2;  7-8 k1, k2;  9-10 d1, d2;  11-12 Jm1, Jm2;
 *   13-14 bm1, bm2;  15-16 F_c1, F_c2;  17-18 K1, K2;  19 v_s;  20 the stiction ratio;
 *   21 the friction mode (0 sigmoid, 1 Karnopp);  22-23 L, E;  24 where the state holds the friction
 *   levels (-1: not estimated);  25 where it holds the payload (-1: not);  26 the model's payload M_L.
 * Plain C99, no allocation, no global state.
 */
#ifndef SCARA_UKF_MODEL_H
#define SCARA_UKF_MODEL_H

#define UKF_NX 8   /* plant states */
#define UKF_NZ0 10 /* plant states and the two disturbance torques */
#define UKF_NP 27  /* entries of the parameter vector */

/* One point: out = [RK4(x*_k + z[:8]) - x*_{k+1}, z[8:nz]], with n_sub sub-steps of h [s]. */
void ukf_propagate(const double *p, const double *z, int nz, const double *xs0, const double *xs1, const double *u,
                   double h, int n_sub, double *out);

/* Every row of Z (rows x nz, the sigma points) into the rows of out. */
void ukf_propagate_batch(const double *p, const double *Z, int rows, int nz, const double *xs0, const double *xs1,
                         const double *u, double h, int n_sub, double *out);

#endif
