/* The commissioning loop on the process model (see ident.h). */
#include "ident.h"

#include <math.h>

#include "lti.h"
#include "num.h"
#include "ukf_model.h"

long ident_simulate(void *lti_work, const UkfModel *p, const double *x0, long n_steps, double h, int n_sub,
                    const double *theta_m_ref, const double *u_star, double q, double z, int quantise,
                    const double *exc, double u_lo, double u_hi, double *y_out, double *u_out) {
    /* ukf_propagate on a point with no reference (x* = 0) and no disturbance advances the absolute state */
    static const double zero[UKF_NZ0] = {0.0};
    double s[UKF_NZ0], next[UKF_NZ0], y[2], u[2];
    long k;
    int i, pattern;
    for (i = 0; i < UKF_NZ0; i++) s[i] = i < UKF_NX ? x0[i] : 0.0;
    for (k = 0; k < n_steps; k++) {
        for (i = 0; i < 2; i++) y[i] = quantise ? q * nearbyint((s[2 + i] - z) / q) + z : s[2 + i];
        lti_step(lti_work, theta_m_ref + 2 * k, u_star + 2 * k, y, u, &pattern);
        if (exc) {
            for (i = 0; i < 2; i++)
                if (lti_serves(lti_work, pattern, i)) u[i] = num_clip(u[i] + exc[2 * k + i], u_lo, u_hi);
        }
        for (i = 0; i < 2; i++) {
            y_out[2 * k + i] = y[i];
            u_out[2 * k + i] = u[i];
        }
        ukf_propagate(p, s, UKF_NZ0, zero, zero, u, h / n_sub, n_sub, next);
        for (i = 0; i < UKF_NX; i++) {
            if (!isfinite(next[i])) return k + 1;
            s[i] = next[i];
        }
    }
    return n_steps;
}
