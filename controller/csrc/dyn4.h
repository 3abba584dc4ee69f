/* The four-axis SCARA's dynamics over many states at once, for the controller's Python (scara4_dyn.h, the
 * plant's own equations): the friction-free right-hand side, and the coupled block's inverse dynamics that the
 * reference is built from. Plain C99, no allocation, no global state. */
#ifndef SCARA_DYN4_H
#define SCARA_DYN4_H

#include "scara4_dyn.h"

/* dX (n x 16) = f(X) + B(X) U without friction or disturbance, for X (n x 16) and U (n x 4); the rows whose
 * mass matrix is singular are NaN. */
void scara4_rhs_batch(const Scara4Dyn *dy, long n, const double *X, const double *U, double *dX);

/* The coupled block's generalised forces Q = Ma(alpha, psi) a + h(q, v) (n x 4) for its coordinates
 * q = [theta1, theta2, psi, theta_m4], rates v and accelerations a (each n x 4). */
void scara4_inverse_batch(const Scara4Dyn *dy, long n, const double *q, const double *v, const double *a, double *Q);

#endif
