/* The commissioning loop simulated on the controller's process model: what identification fits.
 *
 * A drive runs the switched LTI (lti.h) on its quantised motor encoders, an excitation rides on the
 * served motor's command, and the plant is the UKF's process model (ukf_model.h) with a candidate
 * parameters (UkfModel). The order of one plant step is the master's: read the encoders, compute the command,
 * apply it over the step. Plain C99, no allocation: the caller gives the LTI workspace and the arrays.
 */
#ifndef SCARA_IDENT_H
#define SCARA_IDENT_H

#include "ukf_model.h"

/* n_steps plant steps of h [s], each n_sub RK4 sub-steps, from the absolute state x0 (8). The LTI (its
 * workspace set up and reset by the caller) reads theta_m_ref and u_star (n_steps x 2). exc (n_steps x 2 or
 * NULL) is added to the served motor's command before the amplifier's clip to [u_lo, u_hi]. Encoders:
 * y = q round((theta_m - z) / q) + z, or the angle itself with quantise == 0 (the loop's expected
 * value, smooth in the parameters). Writes y_out and u_out (n_steps x 2: what the drive saw and
 * commanded at each step). Returns the number of steps done: fewer when the state left the finite numbers. */
long ident_simulate(void *lti_work, const UkfModel *p, const double *x0, long n_steps, double h, int n_sub,
                    const double *theta_m_ref, const double *u_star, double q, double z, int quantise,
                    const double *exc, double u_lo, double u_hi, double *y_out, double *u_out);

#endif
