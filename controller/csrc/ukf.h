/* The unscented Kalman filter's steps: filterpy 2.0's UnscentedKalmanFilter with MerweScaledSigmaPoints,
 * in its order (sigma points x +- columns of chol((lambda + n) P), propagation, unscented transform plus
 * Q, sigma points redrawn from the prior, the measurement transform, the gain Pxz S^-1, P - K S K'),
 * and the interval measurement of an encoder code (moment matching of the truncated Gaussian).
 *
 * The measurement is the motor angles, state entries 2 and 3. The caller owns the state x (nz) and
 * covariance P (nz x nz, row-major); the workspace (ukf_size bytes) holds the weights, Q, R and the
 * sigma points. Plain C99, no allocation, no global state. Functions return 0, or UKF_NOT_PD when a
 * covariance lost positive definiteness.
 */
#ifndef SCARA_UKF_H
#define SCARA_UKF_H

#include <stddef.h>

#include "ukf_model.h"

#define UKF_MAX_NZ 32
#define UKF_MAX_NM 4 /* measured motor angles */
#define UKF_NOT_PD 1

/* Propagate every row of Z (rows x nz) from the reference xs0 to xs1 with the input u, n_sub sub-steps of h,
 * into out: a process model's hook (ukf_model.h, ukf_model4.h). */
typedef void (*UkfPropagate)(const void *model, const double *Z, int rows, int nz, const double *xs0,
                             const double *xs1, const double *u, double h, int n_sub, double *out);

size_t ukf_size(int nz);

/* Wm, Wc: the 2 nz + 1 weights; scale: lambda + nz; R: 2 x 2 measurement covariance. The measurement is state
 * entries 2 and 3 (the two-axis arm's motor angles). */
int ukf_init(void *work, int nz, const double *Wm, const double *Wc, double scale, const double *R);

/* The same for nm measured entries from state entry moff on (a machine's motor angles), R nm x nm. */
int ukf_init_meas(void *work, int nz, int nm, int moff, const double *Wm, const double *Wc, double scale,
                  const double *R);

/* Replace R (nm x nm). */
void ukf_set_R(void *work, const double *R);

/* Predict over one sample: sigma points of (x, P), each propagated (ukf_propagate with the parameters p,
 * the reference before and after xs0, xs1, the input u, n_sub sub-steps of h), the transform plus Q,
 * and the sigma points redrawn from the prior for the update. */
int ukf_predict(void *work, double *x, double *P, const double *Q, const UkfModel *p, const double *xs0,
                const double *xs1, const double *u, double h, int n_sub);

/* ukf_predict with another process model: fn(model, ...) propagates the sigma points. */
int ukf_predict_with(void *work, double *x, double *P, const double *Q, UkfPropagate fn, const void *model,
                     const double *xs0, const double *xs1, const double *u, double h, int n_sub);

/* The sigma points of (x, P), for an update without a predict before it. */
int ukf_prime(void *work, const double *x, const double *P);

/* The point update with the measured motor-angle deviations z (nm: 2 unless set by ukf_init_meas). */
int ukf_update(void *work, double *x, double *P, const double *z);

/* Both motors' codes as intervals [z_m - q/2, z_m + q/2], one after the other; then each measured angle
 * is kept inside its code. */
void ukf_interval_pair(double *x, double *P, int nz, const double *z, double q);

/* ukf_interval_pair, returning the log-likelihood of the two codes under the prior (an IMM's mode weight). */
double ukf_interval_pair_ll(double *x, double *P, int nz, const double *z, double q);

/* Each code as an interval [z_m - q_m/2, z_m + q_m/2] for the nm angles from state entry moff on, one after
 * the other, then each measured angle kept inside its code (ukf_interval_pair: nm = 2, moff = 2, one q). */
void ukf_interval_codes(double *x, double *P, int nz, const double *z, const double *q, int moff, int nm);

/* 0.5 (P + P'): symmetric by construction, kept so against round-off. */
void ukf_symmetrise(double *P, int n);

/* One predict (one sub-step of h, the covariance Q) and update per latched encoder sample m < n_samples:
 * xs holds the reference before and at each sample ((n_samples + 1) x 8), thm the motor angle reference
 * at each (n_samples x 2), ys the measured angles (n_samples x 2); interval: the code update, else the
 * point update. P is symmetrised after every update. */
int ukf_encoder_steps(void *work, double *x, double *P, const double *Q, const UkfModel *p, const double *xs,
                      const double *thm, const double *u, double h, const double *ys, int n_samples, double q,
                      int interval);

#endif
