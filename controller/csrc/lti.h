/* The periodically switched LTI baseline: second-order sections per motor, plus the feed-forward.
 *
 * Plain C99, no allocation and no global state: the caller gives the workspace (lti_size bytes) and
 * keeps one per controller instance. The number of motors and of sections per motor are data.
 * Arithmetic follows the Python reference (controller/lti.py) operation for operation, so with
 * -ffp-contract=off both give the same bits.
 */
#ifndef SCARA_LTI_H
#define SCARA_LTI_H

#include <stddef.h>

#include "topology.h"

/* Bytes of workspace for n_motors loops of n_sections sections each. */
size_t lti_size(int n_motors, int n_sections);

/* Set up the workspace. b and a: n_motors x n_sections x 3 coefficients (a[.][.][0] == 1, unused),
 * sections in the order they are applied. topo: who is served (copied; topo->K == n_motors): every sample the
 * service moves on by the default successor, starting with pattern 0. Returns 0, or -1 for dimensions out
 * of range. */
int lti_init(void *work, int n_motors, int n_sections, const double *b, const double *a, double u_lo, double u_hi,
             const Topology *topo);

/* Zero every section's state; the schedule starts again at pattern 0. */
void lti_reset(void *work);

/* One controller sample (the next after the last, or the first after lti_reset): the motor angle references
 * theta_m_ref, the feed-forward u_star and the measured motor angles y (n_motors each) give the commands u
 * (n_motors). Every loop runs every sample; a served motor gets its amplifier's size times its command (the
 * amplifier is its for that share of the time), an unserved one exactly 0 V. *pattern: the pattern applied. */
void lti_step(void *work, const double *theta_m_ref, const double *u_star, const double *y, double *u, int *pattern);

/* Whether pattern p of the LTI's topology serves motor m (0-based). */
int lti_serves(const void *work, int p, int m);

#endif
