/* One controller sample of the MPC's state estimator: the UKF on the deviations from the reference
 * (ukf.h), predicting with the command applied since the last sample and correcting with the encoders,
 * either once per controller sample or once per latched encoder sample (the plant rate).
 *
 * The reference tables are the caller's (kept alive, unchanged): x*, theta_m* at the controller rate and,
 * for updates at the encoder rate, at the plant rate. Plain C99, no allocation, no global state.
 */
#ifndef SCARA_EST_H
#define SCARA_EST_H

#include <stddef.h>

#include "ukf_model.h"

typedef struct {
    int nz;               /* the filter's state dimension (10, 12 with friction levels, 13 with the payload) */
    const double *Wm, *Wc; /* 2 nz + 1 weights */
    double scale;         /* lambda + nz */
    const double *Q;      /* nz x nz: process noise over one controller sample */
    const double *Q_fine; /* nz x nz: over one plant step (encoder rate), or NULL */
    const double *R;      /* 2 x 2 */
    const double *P0;     /* nz x nz: the initial covariance */
    const UkfModel *model; /* the process model (ukf_model.h) */
    long n_ref;           /* rows of the controller-rate tables */
    const double *x_star; /* n_ref x 8 */
    const double *theta_m; /* n_ref x 2 */
    long n_fine;          /* rows of the plant-rate tables (0 without) */
    const double *x_star_fine, *theta_m_fine;
    int n_sub;            /* RK4 sub-steps per controller sample */
    double Ts, dt_fine;   /* controller sample and plant step [s] */
    int encoder_rate;     /* 1: predict and update at every latched encoder sample */
    int interval;         /* 1: the codes as intervals, else point measurements */
    double q;             /* the encoder resolution [rad] */
    /* the four-axis machine (zero, NULL: the two-axis arm's 8 states, 2 encoders, one resolution q) */
    int nx;               /* plant states: 16 */
    int nm;               /* encoders, one per motor: 4 */
    const double *q_motor; /* nm: each encoder's resolution [rad], or NULL for q */
    const void *model4;   /* a Ukf4Model (ukf_model4.h) instead of model; controller-rate updates only */
    int imm;              /* 1: the IMM over the motors' held and free modes (imm.h; encoder-rate intervals) */
    double imm_stick, imm_release; /* its probabilities per encoder sample: a free motor held, a held one free */
} EstSetup;

size_t est_size(const EstSetup *s);
int est_init(void *work, const EstSetup *s);
void est_reset(void *work);

/* Sample j: y (nm), the command applied since the last sample u_prev (nm), and at the encoder rate the
 * latched samples ys (n_samples x 2) of the plant ticks tick0, tick0 + 1, ... Writes the estimate of the
 * plant state (nx) into xhat. Returns 0, or UKF_NOT_PD (ukf.h). */
int est_update(void *work, long j, const double *y, const double *u_prev, const double *ys, int n_samples,
               long tick0, double *xhat);

/* New measurement noise R (nm x nm); the process noise is read from the setup's Q, Q_fine at every sample. */
void est_set_R(void *work, const double *R);

/* The IMM's mode probabilities (imm.h, IMM_MODES), or NULL without it. */
const double *est_mode_p(void *work);

/* The filter's state (nz) and covariance (nz x nz), for reading and for tests. */
double *est_x(void *work);
double *est_P(void *work);

#endif
