/* The four-axis SCARA's dynamics over many states at once (see dyn4.h). */
#include "dyn4.h"

#include <math.h>

void scara4_rhs_batch(const Scara4Dyn *dy, long n, const double *X, const double *U, double *dX) {
    static const double F[4] = {0.0, 0.0, 0.0, 0.0};
    long r;
    int i;
    for (r = 0; r < n; r++) {
        double *out = dX + SCARA4_NX * r;
        if (scara4_rhs(dy, X + SCARA4_NX * r, U + 4 * r, F, 0.0, 0, 0, out) != 0)
            for (i = 0; i < SCARA4_NX; i++) out[i] = NAN;
    }
}

void scara4_inverse_batch(const Scara4Dyn *dy, long n, const double *q, const double *v, const double *a, double *Q) {
    long r;
    int i, j;
    for (r = 0; r < n; r++) {
        const double *qr = q + 4 * r, *vr = v + 4 * r, *ar = a + 4 * r;
        const double alpha = 0.5 * (qr[0] - qr[1]), psi = qr[2];
        double M[16], h[4];
        scara4_mass(dy, alpha, psi, M);
        scara4_velocity_terms(dy, alpha, psi, vr, h);
        for (i = 0; i < 4; i++) {
            double s = h[i];
            for (j = 0; j < 4; j++) s += M[4 * i + j] * ar[j];
            Q[4 * r + i] = s;
        }
    }
}
