/* The UKF's process model on the four-axis SCARA (see ukf_model4.h). */
#include "ukf_model4.h"

#include <math.h>

static void deriv(const Ukf4Model *m, const double *x, const double *u, const double *d, double *out) {
    double F[4], tau[4], Fz;
    int i;
    for (i = 0; i < 4; i++) F[i] = m->F_c[i] * tanh(x[12 + i] / m->v_s);
    scara4_transmission(&m->dyn, x, tau);
    Fz = (m->F_cz + (1.0 - m->eta_s) * fabs(tau[2] / m->dyn.p)) * tanh(x[10] * m->dyn.n[2] / (m->dyn.p * m->v_s));
    if (scara4_rhs(&m->dyn, x, u, F, Fz, d, 0, out) != 0)
        for (i = 0; i < UKF4_NX; i++) out[i] = NAN; /* a singular mass matrix: the point is lost, and says so */
}

static void rk4(const Ukf4Model *m, double *x, const double *u, const double *d, double h) {
    double xt[UKF4_NX], k1[UKF4_NX], k2[UKF4_NX], k3[UKF4_NX], k4[UKF4_NX];
    int i;
    deriv(m, x, u, d, k1);
    for (i = 0; i < UKF4_NX; i++) xt[i] = x[i] + 0.5 * h * k1[i];
    deriv(m, xt, u, d, k2);
    for (i = 0; i < UKF4_NX; i++) xt[i] = x[i] + 0.5 * h * k2[i];
    deriv(m, xt, u, d, k3);
    for (i = 0; i < UKF4_NX; i++) xt[i] = x[i] + h * k3[i];
    deriv(m, xt, u, d, k4);
    for (i = 0; i < UKF4_NX; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

void ukf4_propagate_batch(const void *model, const double *Z, int rows, int nz, const double *xs0, const double *xs1,
                          const double *u, double h, int n_sub, double *out) {
    const Ukf4Model *m = (const Ukf4Model *)model;
    double x[UKF4_NX];
    int r, i, s;
    for (r = 0; r < rows; r++) {
        const double *z = Z + r * nz;
        double *o = out + r * nz;
        for (i = 0; i < UKF4_NX; i++) x[i] = xs0[i] + z[i];
        for (s = 0; s < n_sub; s++) rk4(m, x, u, z + UKF4_NX, h);
        for (i = 0; i < UKF4_NX; i++) o[i] = x[i] - xs1[i];
        for (i = UKF4_NX; i < nz; i++) o[i] = z[i];
    }
}
