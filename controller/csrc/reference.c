/* The reference's deflection filter (see reference.h). */
#include "reference.h"

void ref_first_order(double b0, double b1, double phi, const double *x, long n, double z0, double *y) {
    double z = z0;
    long k;
    for (k = 0; k < n; k++) {
        y[k] = b0 * x[k] + z;
        z = b1 * x[k] - (-phi) * y[k];
    }
}
