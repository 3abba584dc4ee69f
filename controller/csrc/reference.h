/* The reference's deflection filter: y[n] = b0 x[n] + b1 x[n-1] + phi y[n-1] from the state z0, in the
 * operation order of scipy.signal.lfilter([b0, b1], [1, -phi], x, zi=[z0]) (transposed direct form II),
 * so the reference is bit-identical to the scipy version without importing scipy.signal. */
#ifndef SCARA_REFERENCE_H
#define SCARA_REFERENCE_H

void ref_first_order(double b0, double b1, double phi, const double *x, long n, double z0, double *y);

#endif
