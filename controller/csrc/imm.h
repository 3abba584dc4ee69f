/* An interacting multiple model (IMM) filter over the motors' friction modes: per motor "held" (stuck by
 * stiction: its rate zero, its angle fixed, in every sigma point) or "free" (the Karnopp law decided per sigma
 * point, as the plain filter does), so 2^K mode-matched UKFs (K = 2: four). At each latched encoder sample:
 * the modes' estimates mixed by the transition probabilities (per motor and sample, free to held with
 * p_stick, held to free with p_release, the motors independently),
 * each mode's UKF predicted one plant step and updated with both codes as intervals, each mode weighted by
 * the probability it gave the codes, and the estimate handed on the weighted mixture. Blom & Bar-Shalom
 * (1988); the mixture's covariance with the spread of the means.
 *
 * Two-axis arm, encoder-rate interval updates only. The workspace (imm_size bytes) holds the modes'
 * models, states and covariances; plain C99, no allocation, no global state.
 */
#ifndef SCARA_IMM_H
#define SCARA_IMM_H

#include <stddef.h>

#include "ukf_model.h"

#define IMM_MODES 4 /* held or free, for each of the two motors: bit i of a mode's index holds motor i */

size_t imm_size(int nz);

/* model: the process model (friction KARNOPP); p_stick, p_release in [0, 1]: the probabilities per encoder
 * sample that a free motor becomes held and a held one free. Returns 0, or -1 for a dimension or probability
 * out of range. */
int imm_init(void *work, int nz, const UkfModel *model, double p_stick, double p_release);

/* Every mode at (x, P), the mode probabilities equal. */
void imm_reset(void *work, const double *x, const double *P);

/* One IMM step per latched sample, as ukf_encoder_steps (ukf.h) with interval updates: the UKF workspace
 * ukf (ukf_init, nz) runs each mode in turn; (x, P) receive the mixture's moments after the last sample.
 * Returns 0, or UKF_NOT_PD. */
int imm_encoder_steps(void *work, void *ukf, double *x, double *P, const double *Q, const double *xs,
                      const double *thm, const double *u, double h, const double *ys, int n_samples, double q);

/* The mode probabilities (IMM_MODES), for reading. */
const double *imm_mu(const void *work);

#endif
