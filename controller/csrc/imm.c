/* The IMM over the motors' friction modes (see imm.h). */
#include "imm.h"

#include <math.h>
#include <string.h>

#include "num.h"
#include "ukf.h"

typedef struct {
    int nz;
    double mu[IMM_MODES], Pi[IMM_MODES * IMM_MODES]; /* Pi[i * M + j]: from mode i to mode j */
    UkfModel model[IMM_MODES];
    double *x, *P, *x0, *P0; /* the modes' states and covariances, and their mixed priors */
} Imm;

static size_t block(int nz) { return sizeof(double) * (size_t)IMM_MODES * (size_t)(nz + nz * nz); }

size_t imm_size(int nz) {
    if (nz < 1 || nz > UKF_MAX_NZ) return 0;
    return num_round8(sizeof(Imm)) + 2 * block(nz);
}

int imm_init(void *work, int nz, const UkfModel *model, double p_stick, double p_release) {
    Imm *w = (Imm *)work;
    int i, j, b;
    double p, leave;
    if (imm_size(nz) == 0 || !(p_stick >= 0.0 && p_stick <= 1.0) || !(p_release >= 0.0 && p_release <= 1.0) ||
        model->friction != UKF_FRICTION_KARNOPP)
        return -1;
    memset(w, 0, sizeof(Imm));
    w->nz = nz;
    w->x = (double *)(void *)((char *)work + num_round8(sizeof(Imm)));
    w->P = w->x + IMM_MODES * nz;
    w->x0 = w->P + IMM_MODES * nz * nz;
    w->P0 = w->x0 + IMM_MODES * nz;
    for (i = 0; i < IMM_MODES; i++) {
        w->model[i] = *model;
        w->model[i].held = i;
        for (j = 0; j < IMM_MODES; j++) { /* the motors change mode independently */
            p = 1.0;
            for (b = 0; b < 2; b++) {
                leave = (i >> b) & 1 ? p_release : p_stick;
                p *= ((i >> b) & 1) == ((j >> b) & 1) ? 1.0 - leave : leave;
            }
            w->Pi[i * IMM_MODES + j] = p;
        }
    }
    return 0;
}

void imm_reset(void *work, const double *x, const double *P) {
    Imm *w = (Imm *)work;
    int r, n = w->nz;
    for (r = 0; r < IMM_MODES; r++) {
        memcpy(w->x + r * n, x, sizeof(double) * (size_t)n);
        memcpy(w->P + r * n * n, P, sizeof(double) * (size_t)(n * n));
        w->mu[r] = 1.0 / IMM_MODES;
    }
}

/* The moments of the mixture sum_r c[r] N(xs[r], Ps[r]) (the weights c summing to one) into (x, P). */
static void mixture(int n, const double *c, const double *xs, const double *Ps, double *x, double *P) {
    int r, k, l;
    double d[UKF_MAX_NZ];
    memset(x, 0, sizeof(double) * (size_t)n);
    memset(P, 0, sizeof(double) * (size_t)(n * n));
    for (r = 0; r < IMM_MODES; r++)
        for (k = 0; k < n; k++) x[k] += c[r] * xs[r * n + k];
    for (r = 0; r < IMM_MODES; r++) {
        if (c[r] == 0.0) continue;
        for (k = 0; k < n; k++) d[k] = xs[r * n + k] - x[k];
        for (k = 0; k < n; k++)
            for (l = 0; l < n; l++) P[k * n + l] += c[r] * (Ps[r * n * n + k * n + l] + d[k] * d[l]);
    }
}

int imm_encoder_steps(void *work, void *ukf, double *x, double *P, const double *Q, const double *xs,
                      const double *thm, const double *u, double h, const double *ys, int n_samples, double q) {
    Imm *w = (Imm *)work;
    const int M = IMM_MODES, n = w->nz;
    double cbar[IMM_MODES], mix[IMM_MODES], ll[IMM_MODES], z[2], top, sum;
    int m, i, j, st;
    for (m = 0; m < n_samples; m++) {
        for (j = 0; j < M; j++) { /* mixing: each mode's prior from every mode's last estimate */
            cbar[j] = 0.0;
            for (i = 0; i < M; i++) cbar[j] += w->Pi[i * M + j] * w->mu[i];
            for (i = 0; i < M; i++) mix[i] = cbar[j] > 0.0 ? w->Pi[i * M + j] * w->mu[i] / cbar[j] : 0.0;
            mixture(n, mix, w->x, w->P, w->x0 + j * n, w->P0 + j * n * n);
        }
        z[0] = ys[m * 2] - thm[m * 2];
        z[1] = ys[m * 2 + 1] - thm[m * 2 + 1];
        for (j = 0; j < M; j++) { /* each mode's filter on its prior */
            double *xj = w->x + j * n, *Pj = w->P + j * n * n;
            memcpy(xj, w->x0 + j * n, sizeof(double) * (size_t)n);
            memcpy(Pj, w->P0 + j * n * n, sizeof(double) * (size_t)(n * n));
            st = ukf_predict(ukf, xj, Pj, Q, &w->model[j], xs + m * UKF_NX, xs + (m + 1) * UKF_NX, u, h, 1);
            if (st) return st;
            ll[j] = ukf_interval_pair_ll(xj, Pj, n, z, q);
            ukf_symmetrise(Pj, n);
        }
        top = ll[0];
        for (j = 1; j < M; j++) top = ll[j] > top ? ll[j] : top;
        sum = 0.0;
        for (j = 0; j < M; j++) sum += (w->mu[j] = cbar[j] * exp(ll[j] - top));
        for (j = 0; j < M; j++) w->mu[j] /= sum;
    }
    mixture(n, w->mu, w->x, w->P, x, P);
    ukf_symmetrise(P, n);
    return 0;
}

const double *imm_mu(const void *work) { return ((const Imm *)work)->mu; }
