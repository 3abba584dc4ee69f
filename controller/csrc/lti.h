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

/* Bytes of workspace for n_motors loops of n_sections sections each. */
size_t lti_size(int n_motors, int n_sections);

/* Set up the workspace. b and a: n_motors x n_sections x 3 coefficients (a[.][.][0] == 1, unused),
 * sections in the order they are applied. sharing: one amplifier for all motors, served in turn.
 * Returns 0, or -1 for dimensions out of range. */
int lti_init(void *work, int n_motors, int n_sections, const double *b, const double *a, double u_lo, double u_hi,
             int sharing);

/* Zero every section's state. */
void lti_reset(void *work);

/* One controller sample j: the motor angle references theta_m_ref, the feed-forward u_star and the
 * measured motor angles y (n_motors each) give the commands u (n_motors). With sharing, *served is the
 * index of the motor the amplifier serves (the others get exactly 0 V); without, -1. */
void lti_step(void *work, long j, const double *theta_m_ref, const double *u_star, const double *y, double *u,
              int *served);

#endif
