/* One controller sample of the state estimator (see est.h). */
#include "est.h"
#include "num.h"

#include <string.h>

#include "imm.h"
#include "ukf.h"
#include "ukf_model.h"
#include "ukf_model4.h"

#define EST_MAX_LATCH 64 /* encoder samples per controller sample */

typedef struct {
    EstSetup s;
    void *ukf, *imm; /* imm: NULL without the IMM */
    double *x, *P;
    double xs[(EST_MAX_LATCH + 1) * UKF_NX], thm[EST_MAX_LATCH * 2];
    long j; /* the last sample, -1 before any */
} EstWork;

static int n_states(const EstSetup *s) { return s->nx ? s->nx : UKF_NX; }
static int n_meas(const EstSetup *s) { return s->nm ? s->nm : 2; }

size_t est_size(const EstSetup *s) {
    size_t u = ukf_size(s->nz);
    if (u == 0 || s->n_ref < 1 || (s->encoder_rate && (s->n_fine < 1 || s->Q_fine == NULL))) return 0;
    if (s->model4 ? (s->nx != UKF4_NX || s->nm != 4 || s->encoder_rate) : (s->nx || s->nm)) return 0;
    if (s->imm && (s->model4 || !s->encoder_rate || !s->interval || !s->model ||
                   s->model->friction != UKF_FRICTION_KARNOPP || imm_size(s->nz) == 0))
        return 0;
    return num_round8(sizeof(EstWork)) + num_round8(u) + num_round8(sizeof(double) * (size_t)(s->nz + s->nz * s->nz)) +
           (s->imm ? imm_size(s->nz) : 0);
}

int est_init(void *work, const EstSetup *s) {
    EstWork *w = (EstWork *)work;
    if (est_size(s) == 0) return -1;
    memset(w, 0, sizeof(EstWork));
    w->s = *s;
    w->ukf = (char *)work + num_round8(sizeof(EstWork));
    if (ukf_init_meas(w->ukf, s->nz, n_meas(s), n_meas(s), s->Wm, s->Wc, s->scale, s->R) != 0) return -1;
    w->x = (double *)(void *)((char *)w->ukf + num_round8(ukf_size(s->nz)));
    w->P = w->x + s->nz;
    if (s->imm) {
        w->imm = (char *)w->x + num_round8(sizeof(double) * (size_t)(s->nz + s->nz * s->nz));
        if (imm_init(w->imm, s->nz, s->model, s->imm_stick, s->imm_release) != 0) return -1;
    }
    est_reset(work);
    return 0;
}

void est_reset(void *work) {
    EstWork *w = (EstWork *)work;
    int n = w->s.nz;
    memset(w->x, 0, sizeof(double) * (size_t)n);
    memcpy(w->P, w->s.P0, sizeof(double) * (size_t)(n * n));
    if (w->imm) imm_reset(w->imm, w->x, w->P);
    w->j = -1;
}

static int correct(EstWork *w, const double *z) {
    if (w->s.interval && w->s.q_motor) {
        ukf_interval_codes(w->x, w->P, w->s.nz, z, w->s.q_motor, n_meas(&w->s), n_meas(&w->s));
        return 0;
    }
    if (w->s.interval) {
        ukf_interval_pair(w->x, w->P, w->s.nz, z, w->s.q);
        return 0;
    }
    return ukf_update(w->ukf, w->x, w->P, z);
}

static long at_most(long a, long b) { return a < b ? a : b; }

int est_update(void *work, long j, const double *y, const double *u_prev, const double *ys, int n_samples,
               long tick0, double *xhat) {
    EstWork *w = (EstWork *)work;
    const EstSetup *s = &w->s;
    long last = s->n_ref - 1, k = at_most(j, last), t, prev;
    double z[UKF_MAX_NM];
    int i, m, st, nx, nm;
    if (s->encoder_rate && w->j >= 0 && ys != NULL && n_samples > 0) {
        long lastf = s->n_fine - 1;
        if (n_samples > EST_MAX_LATCH) return -1;
        /* the reference before and at each latched sample */
        prev = at_most(tick0, lastf) - 1;
        if (prev < 0) prev = 0;
        memcpy(w->xs, s->x_star_fine + prev * UKF_NX, sizeof(double) * UKF_NX);
        for (m = 0; m < n_samples; m++) {
            t = at_most(tick0 + m, lastf);
            memcpy(w->xs + (m + 1) * UKF_NX, s->x_star_fine + t * UKF_NX, sizeof(double) * UKF_NX);
            w->thm[2 * m] = s->theta_m_fine[2 * t];
            w->thm[2 * m + 1] = s->theta_m_fine[2 * t + 1];
        }
        if (w->imm)
            st = imm_encoder_steps(w->imm, w->ukf, w->x, w->P, s->Q_fine, w->xs, w->thm, u_prev, s->dt_fine, ys,
                                   n_samples, s->q);
        else
            st = ukf_encoder_steps(w->ukf, w->x, w->P, s->Q_fine, s->model, w->xs, w->thm, u_prev, s->dt_fine, ys,
                                   n_samples, s->q, s->interval);
        if (st) return st;
        w->j = j;
        t = at_most(tick0 + n_samples - 1, lastf);
        for (i = 0; i < UKF_NX; i++) xhat[i] = s->x_star_fine[t * UKF_NX + i] + w->x[i];
        return 0;
    }
    nx = n_states(s);
    nm = n_meas(s);
    if (w->j >= 0 && s->model4) {
        st = ukf_predict_with(w->ukf, w->x, w->P, s->Q, ukf4_propagate_batch, s->model4,
                              s->x_star + at_most(w->j, last) * nx, s->x_star + k * nx, u_prev, s->Ts / s->n_sub,
                              s->n_sub);
    } else if (w->j >= 0) {
        st = ukf_predict(w->ukf, w->x, w->P, s->Q, s->model, s->x_star + at_most(w->j, last) * UKF_NX,
                         s->x_star + k * UKF_NX, u_prev, s->Ts / s->n_sub, s->n_sub);
    } else { /* the first sample: correct the initial guess, from sigma points of (x0, P0) */
        st = ukf_prime(w->ukf, w->x, w->P);
    }
    if (st) return st;
    for (m = 0; m < nm; m++) z[m] = y[m] - s->theta_m[nm * k + m];
    if ((st = correct(w, z)) != 0) return st;
    ukf_symmetrise(w->P, s->nz);
    /* the IMM's modes start from the first corrected estimate (a later controller-rate sample, with no
     * latched samples, updates the mixture alone and restarts them from it) */
    if (w->imm) imm_reset(w->imm, w->x, w->P);
    w->j = j;
    for (i = 0; i < nx; i++) xhat[i] = s->x_star[k * nx + i] + w->x[i];
    return 0;
}

double *est_x(void *work) { return ((EstWork *)work)->x; }
const double *est_mode_p(void *work) { EstWork *w = (EstWork *)work; return w->imm ? imm_mu(w->imm) : NULL; }
double *est_P(void *work) { return ((EstWork *)work)->P; }

void est_set_R(void *work, const double *R) { ukf_set_R(((EstWork *)work)->ukf, R); }
