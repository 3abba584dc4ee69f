/* One sample of the offset-free LTV MPC (see mpc.h). */
#include "mpc.h"
#include "num.h"

#include <math.h>
#include <string.h>

#include "qp.h"

#define MPC_MAX_SET_ROWS 65536 /* rows of a switching set S(N, Ns), Ns < N */
#define MPC_TREE_MIN_ROWS 64   /* from this many rows on a set is searched by branch and bound */

typedef struct {
    MpcSetup s;
    int n, nv, nc, n_seq_max;   /* inputs over the horizon, features, cost outputs over the horizon */
    void *qp;                   /* the QP workspace, inside this one */
    double *xt, *xt_prev, *ut_prev, *v, *c, *f, *zfix, *z, *plan, *e;
    int *plan_seq;
    int *sets;                  /* the switching sets: per previous pattern (Ns = 0) or one (Ns > 0) */
    int n_sets;
    long set_rows;              /* rows of each set */
    int has_prev, has_plan, last_pattern, inject;
    long last_row;              /* the previous branch-and-bound optimum (the warm start), or -1 */
    long inst_k;                /* the last solved instance */
    double inst_c;
    int inst_prev;
    double dither_sign[MPC_MAX_NU]; /* the sign of each motor's next dither step */
} MpcWork;

/* Rows of S(N, Ns), and how many sets there are: one per previous pattern at Ns = 0, else one. */
static long set_rows(const MpcSetup *s) {
    return s->full ? 1 : topo_set_rows(&s->topo, s->N, s->Ns, MPC_MAX_SET_ROWS);
}
static int n_sets(const MpcSetup *s) { return s->full ? 0 : (s->Ns == 0 ? s->topo.n_pat : 1); }

/* The branch and bound's depth: every step for the full set, the Ns free steps for a set large enough that
 * the tree's pruning beats enumerating it (the same answer either way, bit for bit), else none. */
static int tree_depth(const MpcSetup *s) {
    if (s->full) return s->N;
    return (s->Ns > 0 && set_rows(s) >= MPC_TREE_MIN_ROWS) ? s->Ns : 0;
}

static int valid(const MpcSetup *s) {
    if (s->nx < 1 || s->nx > MPC_MAX_NX || s->nu < 1 || s->nu > MPC_MAX_NU || s->ny < 1 || s->ny > MPC_MAX_NY)
        return 0;
    if (s->N < 1 || s->N > MPC_MAX_N || s->n_samples < 1 || topo_check(&s->topo) != 0 || s->topo.K != s->nu)
        return 0;
    if (s->first_pattern < 0 || s->first_pattern >= s->topo.n_pat || s->Ns < 0 || s->Ns > s->N) return 0;
    if (s->full != (s->Ns == s->N && s->topo.n_pat > 1)) return 0;
    return set_rows(s) > 0;
}

static size_t qp_bytes(const MpcSetup *s) {
    return qp_size(s->nu, s->N, s->topo.n_pat, (int)set_rows(s), tree_depth(s));
}

size_t mpc_size(const MpcSetup *s) {
    int n, nv;
    if (!valid(s) || qp_bytes(s) == 0) return 0;
    n = s->nu * s->N;
    nv = s->velocity ? 2 * s->nx + s->nu + s->ny : s->nx;
    return num_round8(sizeof(MpcWork)) + num_round8(qp_bytes(s)) +
           sizeof(double) * (size_t)(3 * s->nx + s->nu + nv + s->N * s->ny + 5 * n + s->ny) +
           sizeof(int) * (size_t)s->N + sizeof(int) * (size_t)(n_sets(s) * set_rows(s) * s->N);
}

int mpc_init(void *work, const MpcSetup *s) {
    MpcWork *w = (MpcWork *)work;
    double *d;
    if (mpc_size(s) == 0) return -1;
    memset(w, 0, sizeof(MpcWork));
    w->s = *s;
    w->n = s->nu * s->N;
    w->nv = s->velocity ? 2 * s->nx + s->nu + s->ny : s->nx;
    w->nc = s->N * s->ny;
    w->set_rows = set_rows(s);
    w->n_sets = n_sets(s);
    w->n_seq_max = (int)w->set_rows;
    w->qp = (char *)work + num_round8(sizeof(MpcWork));
    if (qp_init(w->qp, s->nu, s->N, s->topo.n_pat, s->topo.served, w->n_seq_max, tree_depth(s)) != 0) return -1;
    d = (double *)(void *)((char *)w->qp + num_round8(qp_bytes(s)));
    w->xt = d;
    d += s->nx;
    w->xt_prev = d;
    d += s->nx;
    w->ut_prev = d;
    d += s->nu;
    w->v = d;
    d += w->nv;
    w->c = d;
    d += w->nc;
    w->f = d;
    d += w->n;
    w->zfix = d;
    d += w->n;
    w->z = d;
    d += w->n;
    w->plan = d;
    d += w->n;
    w->e = d;
    d += s->ny;
    d += s->nx + w->n; /* spare: keeps the byte count of mpc_size */
    w->plan_seq = (int *)(void *)d;
    w->sets = w->plan_seq + s->N;
    {
        int p;
        for (p = 0; p < w->n_sets; p++) /* at Ns > 0 one set serves every previous pattern */
            if (topo_switching_set(&s->topo, s->N, s->Ns, p, w->set_rows, w->sets + (size_t)p * w->set_rows * s->N) !=
                w->set_rows)
                return -1;
    }
    mpc_reset(work);
    return 0;
}

void mpc_reset(void *work) {
    MpcWork *w = (MpcWork *)work;
    w->has_prev = 0;
    w->has_plan = 0;
    w->last_pattern = w->s.first_pattern;
    w->last_row = -1;
    w->inst_k = -1;
    memset(w->ut_prev, 0, sizeof(double) * (size_t)w->s.nu);
    memset(w->plan, 0, sizeof(double) * (size_t)w->n);
    {
        int m;
        for (m = 0; m < w->s.nu; m++) w->dither_sign[m] = 1.0;
    }
}

/* The previous branch-and-bound optimum shifted by one sample, as a row of the tree of depth D: its free steps
 * after the first, then the successor of its last (-1: none yet). */
static long shifted_hint(const MpcWork *w, int D) {
    long top = 1;
    int i, n_pat = w->s.topo.n_pat;
    if (w->last_row < 0) return -1;
    for (i = 0; i < D - 1; i++) top *= n_pat;
    return (w->last_row % top) * n_pat + w->s.topo.successor[w->last_row % n_pat];
}

/* The linear term and constant of sample k from the feature vector v (see mpc.h). */
static double linear_term(MpcWork *w, long k) {
    const MpcSetup *s = &w->s;
    const double *G = s->G + (size_t)k * (size_t)w->nc * (size_t)w->nv;
    const double *SzQ = s->SzQ + (size_t)k * (size_t)w->n * (size_t)w->nc;
    int i, j, nc = w->nc, n = w->n, nu = s->nu, ny = s->ny;
    double acc, q1 = 0.0, q2 = 0.0, q3 = 0.0;
    for (i = 0; i < nc; i++) {
        acc = 0.0;
        for (j = 0; j < w->nv; j++) acc += G[i * w->nv + j] * w->v[j];
        w->c[i] = acc;
    }
    for (i = 0; i < n; i++) {
        double du = 0.0;
        acc = 0.0;
        for (j = 0; j < nc; j++) acc += SzQ[i * nc + j] * w->c[j];
        for (j = 0; j < nu; j++) du += s->DRE[i * nu + j] * w->ut_prev[j];
        w->f[i] = acc - du;
    }
    for (j = 0; j < nc; j++) {
        acc = 0.0;
        for (i = 0; i < nc; i++) acc += w->c[i] * s->Qbar[i * nc + j];
        q1 += acc * w->c[j];
    }
    for (j = 0; j < nu; j++) {
        acc = 0.0;
        for (i = 0; i < nu; i++) acc += w->ut_prev[i] * s->R0[i * nu + j];
        q2 += acc * w->ut_prev[j];
    }
    for (j = 0; j < ny; j++) {
        acc = 0.0;
        for (i = 0; i < ny; i++) acc += w->e[i] * s->Q0[i * ny + j];
        q3 += acc * w->e[j];
    }
    return q1 + q2 + q3;
}

/* The first input of the plan z applied at sample k under pattern p, clipped to the amplifier. */
static void command(MpcWork *w, long k, const double *z, int p, double *u) {
    const MpcSetup *s = &w->s;
    int m;
    for (m = 0; m < s->nu; m++) {
        u[m] = s->u_star[k * s->nu + m] + z[m];
        if (!topo_serves(&s->topo, p, m)) u[m] = 0.0; /* unserved: exactly 0 V */
        u[m] = num_clip(u[m], s->u_min, s->u_max);
    }
}

/* The MPC's own bookkeeping of sample k's command u, then the standstill dither on it: while the reference is
 * still, each served motor's command gets +-a, the sign turning each time its amplifier serves it (a square
 * wave at up to half the sample rate, far above the arm's modes), to keep a standing motor out of stiction.
 * It stays out of u~_{k-1}; the estimator is handed the command applied, dither included. The MPC still sees
 * each step's motion a sample late and answers it, building the dither up into a chatter on one motor: an
 * experiment, not a drive's setting (docs: The controllers). */
static void finish(MpcWork *w, long k, int p, double *u) {
    const MpcSetup *s = &w->s;
    int m;
    memcpy(w->xt_prev, w->xt, sizeof(double) * (size_t)s->nx);
    for (m = 0; m < s->nu; m++) w->ut_prev[m] = u[m] - s->u_star[k * s->nu + m];
    if (!s->dither || !s->still || !s->still[k]) return;
    for (m = 0; m < s->nu; m++) {
        if (!topo_serves(&s->topo, p, m) || !(s->dither[m] > 0.0)) continue;
        u[m] = num_clip(u[m] + w->dither_sign[m] * s->dither[m], s->u_min, s->u_max);
        w->dither_sign[m] = -w->dither_sign[m];
    }
}

void mpc_step(void *work, long j, const double *xhat, double *u, MpcInfo *info) {
    MpcWork *w = (MpcWork *)work;
    const MpcSetup *s = &w->s;
    long k = j < s->n_samples ? j : s->n_samples - 1;
    int i, r, nx = s->nx, nu = s->nu, n = w->n, N = s->N, p_prev = w->last_pattern, served, n_pat = s->topo.n_pat;
    const int *set = w->n_sets ? w->sets + (size_t)(w->n_sets > 1 ? p_prev : 0) * (size_t)w->set_rows * (size_t)N
                               : NULL;
    const double *lb = s->lb + (size_t)k * (size_t)n, *ub = s->ub + (size_t)k * (size_t)n;
    const double *H = s->H + (size_t)k * (size_t)n * (size_t)n;
    QpResult res;
    double cst;
    for (i = 0; i < nx; i++) w->xt[i] = xhat[i] - s->x_star[k * nx + i];
    if (!w->has_prev) { /* k = 0: x~_{-1} = x~_0, u~_{-1} = 0 */
        memcpy(w->xt_prev, w->xt, sizeof(double) * (size_t)nx);
        w->has_prev = 1;
    }
    for (r = 0; r < s->ny; r++) {
        double acc = 0.0;
        for (i = 0; i < nx; i++) acc += s->C[r * nx + i] * w->xt[i];
        w->e[r] = acc;
    }
    info->n_nodes = 0;
    info->quiet = 0;
    if (s->quiet && s->quiet[k]) {
        /* standstill: the feed-forward alone, the service going on by the default successor, so a loop at
         * rest inside an encoder code does not hunt */
        int p = s->topo.successor[p_prev];
        for (i = 0; i < n; i++) w->z[i] = 0.0;
        command(w, k, w->z, p, u);
        w->last_pattern = p;
        w->has_plan = 0;
        finish(w, k, p, u);
        info->cost = NAN;
        info->status = info->solver_status = MPC_OPTIMAL;
        info->n_qp = 0;
        info->seq_index = -1;
        info->pattern = p;
        info->quiet = 1;
        return;
    }
    if (s->velocity) {
        for (i = 0; i < nx; i++) {
            w->v[i] = w->xt[i] - w->xt_prev[i];
            w->v[nx + i] = w->xt_prev[i];
        }
        for (i = 0; i < nu; i++) w->v[2 * nx + i] = w->ut_prev[i];
        for (i = 0; i < s->ny; i++) w->v[2 * nx + nu + i] = w->e[i];
    } else {
        memcpy(w->v, w->xt, sizeof(double) * (size_t)nx);
    }
    cst = linear_term(w, k);
    for (i = 0; i < n; i++) w->zfix[i] = -s->u_star_stack[k * n + i];
    w->inst_k = k;
    w->inst_c = cst;
    w->inst_prev = p_prev;
    if (w->inject > 0) {
        w->inject--;
        res.index = -1;
        res.cost = INFINITY;
        res.n_qp = res.n_nodes = 0;
        res.status = QP_FAILED;
    } else if (tree_depth(s) > 0) {
        long hint = shifted_hint(w, tree_depth(s));
        if (s->full)
            qp_solve_full(w->qp, H, w->f, cst, lb, ub, w->zfix, hint, w->z, &res);
        else
            qp_solve_set(w->qp, H, w->f, cst, lb, ub, w->zfix, set, (int)w->set_rows, hint, w->z, &res);
        if (res.status == QP_OPTIMAL && res.index >= 0) w->last_row = res.index;
    } else {
        qp_solve_sequences(w->qp, H, w->f, cst, lb, ub, w->zfix, set, (int)w->set_rows, w->z, &res);
    }
    info->solver_status = (res.status == QP_OPTIMAL && res.index >= 0) ? MPC_OPTIMAL : MPC_FAILED;
    info->n_nodes = res.n_nodes;
    if (info->solver_status == MPC_OPTIMAL) {
        if (s->full) { /* the full set's row r is the pattern number r */
            long code = res.index;
            for (i = N - 1; i >= 0; i--) {
                w->plan_seq[i] = (int)(code % n_pat);
                code /= n_pat;
            }
        } else {
            memcpy(w->plan_seq, set + (size_t)res.index * (size_t)N, sizeof(int) * (size_t)N);
        }
        info->status = MPC_OPTIMAL;
        info->cost = res.cost;
        info->n_qp = res.n_qp;
        info->seq_index = res.index;
    } else if (w->has_plan) { /* the previous plan shifted by one sample */
        for (i = 0; i < n; i++) {
            double zi = i + nu < n ? w->plan[i + nu] : w->plan[i];
            w->z[i] = num_clip(zi, lb[i], ub[i]);
        }
        for (i = 0; i < N - 1; i++) w->plan_seq[i] = w->plan_seq[i + 1];
        w->plan_seq[N - 1] = s->topo.successor[w->plan_seq[N - 1]];
        info->status = MPC_FALLBACK_SHIFTED;
        info->cost = NAN;
        info->n_qp = 0;
        info->seq_index = -1;
    } else { /* the feed-forward on the first sequence of the set: feasible by construction */
        for (i = 0; i < n; i++) w->z[i] = num_clip(0.0, lb[i], ub[i]);
        if (s->full) {
            for (i = 0; i < N; i++) w->plan_seq[i] = 0;
        } else {
            memcpy(w->plan_seq, set, sizeof(int) * (size_t)N);
        }
        info->status = MPC_FALLBACK_CANDIDATE;
        info->cost = NAN;
        info->n_qp = 0;
        info->seq_index = 0;
    }
    served = w->plan_seq[0];
    command(w, k, w->z, served, u);
    memcpy(w->plan, w->z, sizeof(double) * (size_t)n);
    w->has_plan = 1;
    w->last_pattern = served;
    info->pattern = served;
    finish(w, k, served, u);
}

int mpc_plan(const void *work, double *z, int *seq) {
    const MpcWork *w = (const MpcWork *)work;
    memcpy(z, w->plan, sizeof(double) * (size_t)w->n);
    if (w->has_plan) memcpy(seq, w->plan_seq, sizeof(int) * (size_t)w->s.N);
    return w->has_plan;
}

long mpc_last_instance(const void *work, double *f, double *c, int *prev_pattern) {
    const MpcWork *w = (const MpcWork *)work;
    if (w->inst_k >= 0) memcpy(f, w->f, sizeof(double) * (size_t)w->n);
    *c = w->inst_c;
    *prev_pattern = w->inst_prev;
    return w->inst_k;
}

void mpc_inject_failures(void *work, int n) { ((MpcWork *)work)->inject = n; }
