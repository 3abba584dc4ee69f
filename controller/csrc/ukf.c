/* The unscented Kalman filter's steps (see ukf.h). */
#include "ukf.h"
#include "num.h"

#include <math.h>
#include <string.h>

#include "ukf_model.h"

typedef struct {
    int nz, m;
    int nm, moff; /* the measured state entries: nm from moff on */
    double scale;
    double R[UKF_MAX_NM * UKF_MAX_NM];
    double *Wm, *Wc; /* m */
    double *sig, *sig_f; /* m x nz */
    double *L;       /* nz x nz */
} UkfWork;

size_t ukf_size(int nz) {
    size_t m;
    if (nz < UKF_NZ0 || nz > UKF_MAX_NZ) return 0;
    m = (size_t)(2 * nz + 1);
    return num_round8(sizeof(UkfWork)) + sizeof(double) * (2 * m + 2 * m * (size_t)nz + (size_t)(nz * nz));
}

int ukf_init(void *work, int nz, const double *Wm, const double *Wc, double scale, const double *R) {
    return ukf_init_meas(work, nz, 2, 2, Wm, Wc, scale, R);
}

int ukf_init_meas(void *work, int nz, int nm, int moff, const double *Wm, const double *Wc, double scale,
                  const double *R) {
    UkfWork *w = (UkfWork *)work;
    double *base;
    int m = 2 * nz + 1;
    if (ukf_size(nz) == 0 || nm < 1 || nm > UKF_MAX_NM || moff < 0 || moff + nm > nz) return -1;
    w->nz = nz;
    w->m = m;
    w->nm = nm;
    w->moff = moff;
    w->scale = scale;
    memcpy(w->R, R, sizeof(double) * (size_t)(nm * nm));
    base = (double *)(void *)((char *)work + num_round8(sizeof(UkfWork)));
    w->Wm = base;
    w->Wc = w->Wm + m;
    w->sig = w->Wc + m;
    w->sig_f = w->sig + m * nz;
    w->L = w->sig_f + m * nz;
    memcpy(w->Wm, Wm, sizeof(double) * (size_t)m);
    memcpy(w->Wc, Wc, sizeof(double) * (size_t)m);
    return 0;
}

void ukf_set_R(void *work, const double *R) {
    UkfWork *w = (UkfWork *)work;
    memcpy(w->R, R, sizeof(double) * (size_t)(w->nm * w->nm));
}

/* Lower Cholesky factor of scale * P into L (n x n); 0 if not positive definite. */
static int cholesky(const double *P, double scale, int n, double *L) {
    int i, j, k;
    double s;
    for (i = 0; i < n; i++) {
        for (j = 0; j <= i; j++) {
            s = scale * P[i * n + j];
            for (k = 0; k < j; k++) s -= L[i * n + k] * L[j * n + k];
            if (i == j) {
                if (!(s > 0.0)) return 0;
                L[i * n + i] = sqrt(s);
            } else {
                L[i * n + j] = s / L[j * n + j];
            }
        }
        for (j = i + 1; j < n; j++) L[i * n + j] = 0.0;
    }
    return 1;
}

/* out (2n + 1 rows): x, then x + column k of L, then x - column k (scipy's upper factor's rows). */
static int sigma_points(UkfWork *w, const double *x, const double *P, double *out) {
    int n = w->nz, i, k;
    if (!cholesky(P, w->scale, n, w->L)) return UKF_NOT_PD;
    for (i = 0; i < n; i++) out[i] = x[i];
    for (k = 0; k < n; k++) {
        for (i = 0; i < n; i++) {
            out[(k + 1) * n + i] = x[i] + w->L[i * n + k];
            out[(n + k + 1) * n + i] = x[i] - w->L[i * n + k];
        }
    }
    return 0;
}

/* The unscented transform of rows (m x n, leading dimension ld, columns col0..col0+n): mean, and the
 * covariance plus noise (n x n). */
static void transform(const UkfWork *w, const double *sig, int ld, int col0, int n, const double *noise,
                      double *mean, double *cov) {
    int i, j, r;
    double s;
    for (i = 0; i < n; i++) {
        s = 0.0;
        for (r = 0; r < w->m; r++) s += w->Wm[r] * sig[r * ld + col0 + i];
        mean[i] = s;
    }
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++) {
            s = 0.0;
            for (r = 0; r < w->m; r++)
                s += (sig[r * ld + col0 + i] - mean[i]) * w->Wc[r] * (sig[r * ld + col0 + j] - mean[j]);
            cov[i * n + j] = s + noise[i * n + j];
        }
    }
}

static void propagate2(const void *model, const double *Z, int rows, int nz, const double *xs0, const double *xs1,
                       const double *u, double h, int n_sub, double *out) {
    ukf_propagate_batch((const UkfModel *)model, Z, rows, nz, xs0, xs1, u, h, n_sub, out);
}

int ukf_predict_with(void *work, double *x, double *P, const double *Q, UkfPropagate fn, const void *model,
                     const double *xs0, const double *xs1, const double *u, double h, int n_sub) {
    UkfWork *w = (UkfWork *)work;
    if (sigma_points(w, x, P, w->sig)) return UKF_NOT_PD;
    fn(model, w->sig, w->m, w->nz, xs0, xs1, u, h, n_sub, w->sig_f);
    transform(w, w->sig_f, w->nz, 0, w->nz, Q, x, P);
    return sigma_points(w, x, P, w->sig_f); /* filterpy redraws the sigma points from the prior */
}

int ukf_predict(void *work, double *x, double *P, const double *Q, const UkfModel *p, const double *xs0,
                const double *xs1, const double *u, double h, int n_sub) {
    return ukf_predict_with(work, x, P, Q, propagate2, p, xs0, xs1, u, h, n_sub);
}

int ukf_prime(void *work, const double *x, const double *P) {
    UkfWork *w = (UkfWork *)work;
    return sigma_points(w, x, P, w->sig_f);
}

/* The point update for nm measured entries: K = Pxz S^-1 by S's Cholesky factor, P -= K S K'. */
static int update_general(UkfWork *w, double *x, double *P, const double *z) {
    int n = w->nz, nm = w->nm, o = w->moff, r, i, j, c, k;
    double zp[UKF_MAX_NM], S[UKF_MAX_NM * UKF_MAX_NM], L[UKF_MAX_NM * UKF_MAX_NM], y[UKF_MAX_NM], dx, t;
    double Pxz[UKF_MAX_NZ * UKF_MAX_NM], K[UKF_MAX_NZ * UKF_MAX_NM], SK[UKF_MAX_NM * UKF_MAX_NZ];
    transform(w, w->sig_f, n, o, nm, w->R, zp, S);
    if (!cholesky(S, 1.0, nm, L)) return UKF_NOT_PD;
    for (i = 0; i < nm * n; i++) Pxz[i] = 0.0;
    for (r = 0; r < w->m; r++) {
        for (i = 0; i < n; i++) {
            dx = w->sig_f[r * n + i] - x[i];
            for (c = 0; c < nm; c++) Pxz[i * nm + c] += w->Wc[r] * dx * (w->sig_f[r * n + o + c] - zp[c]);
        }
    }
    for (i = 0; i < n; i++) { /* row i of K solves S k = Pxz[i, :] (S symmetric): L L' k = Pxz[i, :] */
        for (c = 0; c < nm; c++) {
            t = Pxz[i * nm + c];
            for (k = 0; k < c; k++) t -= L[c * nm + k] * K[i * nm + k];
            K[i * nm + c] = t / L[c * nm + c];
        }
        for (c = nm - 1; c >= 0; c--) {
            t = K[i * nm + c];
            for (k = c + 1; k < nm; k++) t -= L[k * nm + c] * K[i * nm + k];
            K[i * nm + c] = t / L[c * nm + c];
        }
    }
    for (c = 0; c < nm; c++) y[c] = z[c] - zp[c];
    for (i = 0; i < n; i++)
        for (c = 0; c < nm; c++) x[i] += K[i * nm + c] * y[c];
    for (c = 0; c < nm; c++) /* S K' */
        for (j = 0; j < n; j++) {
            t = 0.0;
            for (k = 0; k < nm; k++) t += S[c * nm + k] * K[j * nm + k];
            SK[c * n + j] = t;
        }
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            for (c = 0; c < nm; c++) P[i * n + j] -= K[i * nm + c] * SK[c * n + j];
    return 0;
}

int ukf_update(void *work, double *x, double *P, const double *z) {
    UkfWork *w = (UkfWork *)work;
    int n = w->nz, r, i, j, c;
    if (w->nm != 2 || w->moff != 2) return update_general(w, x, P, z);
    double zp[2], S[4], SI[4], det, dx, y0, y1;
    double Pxz[UKF_MAX_NZ * 2], K[UKF_MAX_NZ * 2], SK[2 * UKF_MAX_NZ];
    transform(w, w->sig_f, n, 2, 2, w->R, zp, S);
    det = S[0] * S[3] - S[1] * S[2];
    if (!(det > 0.0) || !(S[0] > 0.0)) return UKF_NOT_PD;
    SI[0] = S[3] / det;
    SI[1] = -S[1] / det;
    SI[2] = -S[2] / det;
    SI[3] = S[0] / det;
    for (i = 0; i < 2 * n; i++) Pxz[i] = 0.0;
    for (r = 0; r < w->m; r++) {
        for (i = 0; i < n; i++) {
            dx = w->sig_f[r * n + i] - x[i];
            for (c = 0; c < 2; c++) Pxz[i * 2 + c] += w->Wc[r] * dx * (w->sig_f[r * n + 2 + c] - zp[c]);
        }
    }
    for (i = 0; i < n; i++)
        for (c = 0; c < 2; c++) K[i * 2 + c] = Pxz[i * 2] * SI[c] + Pxz[i * 2 + 1] * SI[2 + c];
    y0 = z[0] - zp[0];
    y1 = z[1] - zp[1];
    for (i = 0; i < n; i++) x[i] += K[i * 2] * y0 + K[i * 2 + 1] * y1;
    for (c = 0; c < 2; c++) /* S K' */
        for (j = 0; j < n; j++) SK[c * n + j] = S[c * 2] * K[j * 2] + S[c * 2 + 1] * K[j * 2 + 1];
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) P[i * n + j] -= K[i * 2] * SK[j] + K[i * 2 + 1] * SK[n + j];
    return 0;
}

/* The motor angle x[i] lies in [lo, hi] (its code): moment matching. The measurement selects a state
 * component, so the predicted measurement moments are x[i] and P[i, i] exactly. The prior's marginal
 * truncated to the code has mean m and variance v; the state follows linearly:
 * x += P[:, i] (m - x[i]) / s2, P -= P[:, i] P[i, :] (s2 - v) / s2^2. Returns log Z, Z the prior's
 * probability of the code (floored at 1e-300): the likelihood of the measurement under this prior. */
static double interval_update(double *x, double *P, int n, int i, double lo, double hi) {
    double col[UKF_MAX_NZ], s2 = P[i * n + i], s, mu = x[i], a, b, Z, g, dm, pa, pb, ratio, m, va, vb, v, c;
    const double rt2 = sqrt(2.0), rt2pi = sqrt(2.0 * 3.141592653589793);
    int k, l;
    for (k = 0; k < n; k++) col[k] = P[k * n + i];
    s = sqrt(s2);
    a = (lo - mu) / s;
    b = (hi - mu) / s;
    Z = 0.5 * (erf(b / rt2) - erf(a / rt2));
    if (Z < 1e-12 || !(s2 > 0.0)) {
        /* the prior puts (almost) nothing in the code: a point update at its centre, variance q^2/12 */
        g = 1.0 / (s2 + (hi - lo) * (hi - lo) / 12.0);
        dm = 0.5 * (lo + hi) - mu;
        for (k = 0; k < n; k++) x[k] += col[k] * g * dm;
        for (k = 0; k < n; k++)
            for (l = 0; l < n; l++) P[k * n + l] -= col[k] * col[l] * g;
        return log(Z > 1e-300 ? Z : 1e-300);
    }
    pa = exp(-0.5 * a * a) / rt2pi;
    pb = exp(-0.5 * b * b) / rt2pi;
    ratio = (pa - pb) / Z;
    m = mu + s * ratio;
    va = isfinite(a) ? a * pa : 0.0;
    vb = isfinite(b) ? b * pb : 0.0;
    v = s2 * (1.0 + (va - vb) / Z - ratio * ratio);
    if (v < 0.0) v = 0.0;
    for (k = 0; k < n; k++) x[k] += col[k] * (m - mu) / s2;
    x[i] = num_clip(x[i], lo, hi); /* round-off only: the truncated mean is inside the code */
    c = (s2 - v) / (s2 * s2);
    for (k = 0; k < n; k++)
        for (l = 0; l < n; l++) P[k * n + l] -= col[k] * col[l] * c;
    return log(Z);
}

double ukf_interval_pair_ll(double *x, double *P, int nz, const double *z, double q) {
    int m;
    /* the chain rule: the second code's probability under the prior the first has updated */
    double ll = interval_update(x, P, nz, 2, z[0] - 0.5 * q, z[0] + 0.5 * q);
    ll += interval_update(x, P, nz, 3, z[1] - 0.5 * q, z[1] + 0.5 * q);
    /* the second update moves the first angle through their correlation; the encoder is right */
    for (m = 0; m < 2; m++) x[2 + m] = num_clip(x[2 + m], z[m] - 0.5 * q, z[m] + 0.5 * q);
    return ll;
}

void ukf_interval_pair(double *x, double *P, int nz, const double *z, double q) {
    (void)ukf_interval_pair_ll(x, P, nz, z, q);
}

void ukf_interval_codes(double *x, double *P, int nz, const double *z, const double *q, int moff, int nm) {
    int m;
    for (m = 0; m < nm; m++) interval_update(x, P, nz, moff + m, z[m] - 0.5 * q[m], z[m] + 0.5 * q[m]);
    /* a later update moves the earlier angles through their correlation; the encoder is right */
    for (m = 0; m < nm; m++) x[moff + m] = num_clip(x[moff + m], z[m] - 0.5 * q[m], z[m] + 0.5 * q[m]);
}

void ukf_symmetrise(double *P, int n) {
    int i, k;
    double s;
    for (i = 0; i < n; i++) {
        for (k = i + 1; k < n; k++) {
            s = 0.5 * (P[i * n + k] + P[k * n + i]);
            P[i * n + k] = s;
            P[k * n + i] = s;
        }
    }
}

int ukf_encoder_steps(void *work, double *x, double *P, const double *Q, const UkfModel *p, const double *xs,
                      const double *thm, const double *u, double h, const double *ys, int n_samples, double q,
                      int interval) {
    UkfWork *w = (UkfWork *)work;
    int m, st;
    double z[2];
    for (m = 0; m < n_samples; m++) {
        st = ukf_predict(work, x, P, Q, p, xs + m * UKF_NX, xs + (m + 1) * UKF_NX, u, h, 1);
        if (st) return st;
        z[0] = ys[m * 2] - thm[m * 2];
        z[1] = ys[m * 2 + 1] - thm[m * 2 + 1];
        if (interval) {
            ukf_interval_pair(x, P, w->nz, z, q);
        } else if ((st = ukf_update(work, x, P, z)) != 0) {
            return st;
        }
        ukf_symmetrise(P, w->nz);
    }
    return 0;
}
