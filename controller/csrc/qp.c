/* The exact MIQP of one MPC sample (see qp.h). The arithmetic is that of the numba kernels it replaced,
 * operation for operation, so the enumeration gives the same bits. */
#include "qp.h"
#include "num.h"

#include <math.h>
#include <string.h>

#define QP_MAX_N 64          /* horizon */
#define QP_MAX_NU 16         /* inputs per step */
#define QP_MAX_LEAVES 1048576 /* n_pat^N for the branch and bound */
#define QP_MAX_ITER 200

typedef struct {
    int nu, N, n, n_pat, n_seq_max, depth; /* depth: of the branch-and-bound tree (0: none; N: the full set) */
    long n_leaves;
    signed char *pat;          /* n_pat x nu */
    double *Ha, *L, *ga, *za, *lba, *uba, *wv, *rhs, *zf, *z_try, *e;
    int *ia, *ifx, *widx, *state;
    double *lower, *costs;     /* n_seq_max */
    int *order, *order_tmp;    /* n_seq_max */
    double *Hi, *Zs, *Js;      /* (N + 1) x n x n, (N + 1) x n, N + 1 */
    double *Hs, *zs;           /* a scratch node state: n x n, n */
    long *st_code;
    int *st_depth;
    double *st_lb;             /* the DFS stack */
    double *leaf;              /* n_leaves */
} QpWork;

/* ---- sizes and layout ---------------------------------------------------------------------------- */

static long ipow(int b, int e) {
    long r = 1;
    int i;
    for (i = 0; i < e; i++) {
        r *= b;
        if (r > QP_MAX_LEAVES) return -1;
    }
    return r;
}

static int stack_cap(int N, int n_pat) { return N * (n_pat - 1) + 2; }

/* Lay the arrays out after the header; with base == NULL only count the bytes. */
static size_t layout(QpWork *w, char *base, int nu, int N, int n_pat, int n_seq_max, int depth) {
    size_t off = num_round8(sizeof(QpWork));
    int n = nu * N;
    long nl = depth > 0 ? ipow(n_pat, depth) : 0;
    int sc = stack_cap(depth, n_pat);
#define TAKE(ptr, type, count)                                           \
    do {                                                                 \
        if (base) w->ptr = (type *)(void *)(base + off);                 \
        off += num_round8(sizeof(type) * (size_t)(count));                   \
    } while (0)
    TAKE(pat, signed char, n_pat * nu);
    TAKE(Ha, double, n * n);
    TAKE(L, double, n * n);
    TAKE(ga, double, n);
    TAKE(za, double, n);
    TAKE(lba, double, n);
    TAKE(uba, double, n);
    TAKE(wv, double, n);
    TAKE(rhs, double, n);
    TAKE(zf, double, n);
    TAKE(z_try, double, n);
    TAKE(e, double, n);
    TAKE(ia, int, n);
    TAKE(ifx, int, n);
    TAKE(widx, int, n);
    TAKE(state, int, n);
    TAKE(lower, double, n_seq_max);
    TAKE(costs, double, n_seq_max);
    TAKE(order, int, n_seq_max);
    TAKE(order_tmp, int, n_seq_max);
    if (depth > 0) {
        TAKE(Hi, double, (size_t)(depth + 1) * (size_t)n * (size_t)n);
        TAKE(Zs, double, (depth + 1) * n);
        TAKE(Js, double, depth + 1);
        TAKE(Hs, double, n * n);
        TAKE(zs, double, n);
        TAKE(st_code, long, sc);
        TAKE(st_depth, int, sc);
        TAKE(st_lb, double, sc);
        TAKE(leaf, double, nl);
    }
#undef TAKE
    return off;
}

size_t qp_size(int nu, int N, int n_pat, int n_seq_max, int depth) {
    if (nu < 1 || nu > QP_MAX_NU || N < 1 || N > QP_MAX_N || n_pat < 1 || n_seq_max < 0) return 0;
    if (depth < 0 || depth > N || (depth > 0 && ipow(n_pat, depth) < 0)) return 0;
    return layout(NULL, NULL, nu, N, n_pat, n_seq_max, depth);
}

int qp_init(void *work, int nu, int N, int n_pat, const signed char *patterns, int n_seq_max, int depth) {
    QpWork *w = (QpWork *)work;
    if (qp_size(nu, N, n_pat, n_seq_max, depth) == 0) return -1;
    memset(w, 0, sizeof(QpWork));
    layout(w, (char *)work, nu, N, n_pat, n_seq_max, depth);
    w->nu = nu;
    w->N = N;
    w->n = nu * N;
    w->n_pat = n_pat;
    w->n_seq_max = n_seq_max;
    w->depth = depth;
    w->n_leaves = depth > 0 ? ipow(n_pat, depth) : 0;
    memcpy(w->pat, patterns, (size_t)(n_pat * nu));
    return 0;
}

/* ---- dense kernels (ld: the leading dimension of every matrix) ---------------------------------- */

static double tie_band(double best) { return best + QP_TIE_REL * fabs(best) + QP_TIE_ABS; }

/* Lower Cholesky factor of H[idx, idx] (first nf entries of idx) into L; 0 if not positive definite. */
static int chol_factor(const double *H, int ldh, const int *idx, int nf, double *L, int ldl) {
    int i, j, k;
    double s;
    for (i = 0; i < nf; i++) {
        for (j = 0; j <= i; j++) {
            s = H[idx[i] * ldh + idx[j]];
            for (k = 0; k < j; k++) s -= L[i * ldl + k] * L[j * ldl + k];
            if (i == j) {
                if (s <= 0.0) return 0;
                L[i * ldl + i] = sqrt(s);
            } else {
                L[i * ldl + j] = s / L[j * ldl + j];
            }
        }
    }
    return 1;
}

/* out = (L L')^-1 rhs. */
static void chol_substitute(const double *L, int ldl, int nf, const double *rhs, double *out) {
    int i, k;
    double s;
    for (i = 0; i < nf; i++) {
        s = rhs[i];
        for (k = 0; k < i; k++) s -= L[i * ldl + k] * out[k];
        out[i] = s / L[i * ldl + i];
    }
    for (i = nf - 1; i >= 0; i--) {
        s = out[i];
        for (k = i + 1; k < nf; k++) s -= L[k * ldl + i] * out[k];
        out[i] = s / L[i * ldl + i];
    }
}

static int chol_solve(const double *H, int ldh, const int *idx, int nf, const double *rhs, double *out, double *L,
                      int ldl) {
    if (!chol_factor(H, ldh, idx, nf, L, ldl)) return 0;
    chol_substitute(L, ldl, nf, rhs, out);
    return 1;
}

/* min z'Hz + 2g'z on lb <= z <= ub (n variables, H with leading dimension ldh): primal active set from
 * the clipped unconstrained optimum. z: the solution. Returns QP_OPTIMAL, QP_ITER_LIMIT or QP_FAILED. */
static int box_qp(QpWork *w, const double *H, int ldh, const double *g, const double *lb, const double *ub, int n,
                  double *z) {
    int *state = w->state, *idx = w->widx;
    double *rhs = w->rhs, *zf = w->zf, *L = w->L;
    int ldl = w->n;
    int i, j, a, nf, it = 0, block, block_side, release;
    double alpha, t, p, s, worst, grad, viol;
    for (i = 0; i < n; i++) {
        state[i] = 0;
        idx[i] = i;
        w->wv[i] = -g[i];
    }
    if (!chol_solve(H, ldh, idx, n, w->wv, z, L, ldl)) return QP_FAILED;
    for (i = 0; i < n; i++) {
        if (z[i] <= lb[i]) {
            z[i] = lb[i];
            state[i] = -1;
        } else if (z[i] >= ub[i]) {
            z[i] = ub[i];
            state[i] = 1;
        }
    }
    while (it < QP_MAX_ITER) {
        it++;
        nf = 0;
        for (i = 0; i < n; i++)
            if (state[i] == 0) idx[nf++] = i;
        /* the equality-constrained optimum on the free set */
        for (a = 0; a < nf; a++) {
            i = idx[a];
            s = -g[i];
            for (j = 0; j < n; j++)
                if (state[j] != 0) s -= H[i * ldh + j] * z[j];
            rhs[a] = s;
        }
        if (nf > 0 && !chol_solve(H, ldh, idx, nf, rhs, zf, L, ldl)) return QP_FAILED;
        /* step towards it, stopping at the first bound that blocks */
        alpha = 1.0;
        block = -1;
        block_side = 0;
        for (a = 0; a < nf; a++) {
            i = idx[a];
            p = zf[a] - z[i];
            if (p < 0.0 && zf[a] < lb[i]) {
                t = (lb[i] - z[i]) / p;
                if (t < alpha) {
                    alpha = t;
                    block = i;
                    block_side = -1;
                }
            } else if (p > 0.0 && zf[a] > ub[i]) {
                t = (ub[i] - z[i]) / p;
                if (t < alpha) {
                    alpha = t;
                    block = i;
                    block_side = 1;
                }
            }
        }
        for (a = 0; a < nf; a++) {
            i = idx[a];
            z[i] += alpha * (zf[a] - z[i]);
        }
        if (block >= 0) {
            /* pin the blocking variable exactly on its bound (no drift from round-off) */
            z[block] = block_side < 0 ? lb[block] : ub[block];
            state[block] = block_side;
            continue;
        }
        /* at the free-set optimum: release the bound with the most negative multiplier */
        worst = 0.0;
        release = -1;
        for (i = 0; i < n; i++) {
            if (state[i] == 0) continue;
            grad = g[i];
            for (j = 0; j < n; j++) grad += H[i * ldh + j] * z[j];
            viol = state[i] == -1 ? -grad : grad; /* at a lower bound optimality needs grad >= 0 */
            if (viol > 1e-14 * (1.0 + fabs(grad)) && viol > worst) {
                worst = viol;
                release = i;
            }
        }
        if (release < 0) return QP_OPTIMAL;
        state[release] = 0;
    }
    return QP_ITER_LIMIT;
}

/* Ha, ga (leading dimension n) for the free inputs ia with ifx fixed at zfix; returns the constant. */
static double gather(const QpWork *w, const double *H, const double *f, double c, const double *zfix, int na,
                     int nfx) {
    const int *ia = w->ia, *ifx = w->ifx;
    int n = w->n, a, b, i;
    double s;
    for (a = 0; a < nfx; a++) {
        i = ifx[a];
        c += 2.0 * f[i] * zfix[i];
        for (b = 0; b < nfx; b++) c += zfix[i] * H[i * n + ifx[b]] * zfix[ifx[b]];
    }
    for (a = 0; a < na; a++) {
        i = ia[a];
        s = f[i];
        for (b = 0; b < nfx; b++) s += H[i * n + ifx[b]] * zfix[ifx[b]];
        w->ga[a] = s;
        for (b = 0; b < na; b++) w->Ha[a * n + b] = H[i * n + ia[b]];
    }
    return c;
}

/* Split the inputs by the patterns of steps 0..depth-1 (later steps: every input free); fill Ha, ga. */
static double reduce(QpWork *w, const double *H, const double *f, double c, const double *zfix, const int *seq,
                     int depth, int *na_out) {
    int i, m, na = 0, nfx = 0, nu = w->nu;
    const signed char *p;
    for (i = 0; i < w->N; i++) {
        p = i < depth ? w->pat + seq[i] * nu : NULL;
        for (m = 0; m < nu; m++) {
            if (p == NULL || p[m])
                w->ia[na++] = i * nu + m;
            else
                w->ifx[nfx++] = i * nu + m;
        }
    }
    *na_out = na;
    return gather(w, H, f, c, zfix, na, nfx);
}

/* The unconstrained optimum of the reduced problem into za; its cost (a lower bound), or +inf. */
static double unconstrained(QpWork *w, double cs, int na) {
    int a;
    double v = cs;
    for (a = 0; a < na; a++) {
        w->widx[a] = a;
        w->wv[a] = -w->ga[a];
    }
    if (!chol_solve(w->Ha, w->n, w->widx, na, w->wv, w->za, w->L, w->n)) return INFINITY;
    for (a = 0; a < na; a++) v += w->ga[a] * w->za[a];
    return v;
}

/* The exact cost of the reduced problem under the box (plan in za), or +inf. */
static double boxed_cost(QpWork *w, double cs, int na, const double *lb, const double *ub) {
    int a, b, n = w->n;
    double cost, hz;
    for (a = 0; a < na; a++) {
        w->lba[a] = lb[w->ia[a]];
        w->uba[a] = ub[w->ia[a]];
    }
    if (box_qp(w, w->Ha, n, w->ga, w->lba, w->uba, na, w->za) != QP_OPTIMAL) return INFINITY;
    cost = cs;
    for (a = 0; a < na; a++) {
        hz = 0.0;
        for (b = 0; b < na; b++) hz += w->Ha[a * n + b] * w->za[b];
        cost += w->za[a] * hz + 2.0 * w->ga[a] * w->za[a];
    }
    return cost;
}

static void store(const QpWork *w, const double *zfix, int na, double *z_out) {
    int i;
    for (i = 0; i < w->n; i++) z_out[i] = zfix[i];
    for (i = 0; i < na; i++) z_out[w->ia[i]] = w->za[i];
}

static double solve_one(QpWork *w, const double *H, const double *f, double c, const double *lb, const double *ub,
                        const double *zfix, const int *seq, int *na) {
    double cs = reduce(w, H, f, c, zfix, seq, w->N, na);
    return boxed_cost(w, cs, *na, lb, ub);
}

double qp_reduce(void *work, const double *H, const double *f, double c, const double *zfix, const int *seq,
                 double *Ha, double *ga, int *idx, int *na) {
    QpWork *w = (QpWork *)work;
    int a, b;
    double cs = reduce(w, H, f, c, zfix, seq, w->N, na);
    for (a = 0; a < *na; a++) {
        idx[a] = w->ia[a];
        ga[a] = w->ga[a];
        for (b = 0; b < *na; b++) Ha[a * *na + b] = w->Ha[a * w->n + b];
    }
    return cs;
}

/* ---- enumeration -------------------------------------------------------------------------------- */

/* Stable merge sort of order[0..n) by key (numpy's argsort, kind="mergesort"). */
static void sort_by(int *order, int *tmp, const double *key, int n) {
    int width, lo, mid, hi, i, j, k;
    for (i = 0; i < n; i++) order[i] = i;
    for (width = 1; width < n; width *= 2) {
        for (lo = 0; lo < n; lo += 2 * width) {
            mid = lo + width < n ? lo + width : n;
            hi = lo + 2 * width < n ? lo + 2 * width : n;
            i = lo;
            j = mid;
            k = lo;
            while (i < mid && j < hi) tmp[k++] = (key[order[j]] < key[order[i]]) ? order[j++] : order[i++];
            while (i < mid) tmp[k++] = order[i++];
            while (j < hi) tmp[k++] = order[j++];
        }
        memcpy(order, tmp, sizeof(int) * (size_t)n);
    }
}

void qp_solve_sequences(void *work, const double *H, const double *f, double c, const double *lb,
                        const double *ub, const double *zfix, const int *seqs, int n_seq, double *z_out,
                        QpResult *res) {
    QpWork *w = (QpWork *)work;
    int N = w->N, s, r, na, held = -1, best_idx = -1;
    double best = INFINITY, cost, cs, band;
    res->n_qp = 0;
    res->n_nodes = 0;
    if (n_seq > w->n_seq_max || n_seq < 1) {
        res->index = -1;
        res->cost = INFINITY;
        res->status = QP_FAILED;
        return;
    }
    /* pass 1: the unconstrained optimum of each candidate, a lower bound on its cost */
    for (s = 0; s < n_seq; s++) {
        cs = reduce(w, H, f, c, zfix, seqs + s * N, N, &na);
        w->lower[s] = unconstrained(w, cs, na);
        w->costs[s] = INFINITY;
    }
    sort_by(w->order, w->order_tmp, w->lower, n_seq);
    for (r = 0; r < n_seq; r++) {
        s = w->order[r];
        if (w->lower[s] > tie_band(best)) break; /* every later bound is above the tie band of the best */
        cost = solve_one(w, H, f, c, lb, ub, zfix, seqs + s * N, &na);
        res->n_qp++;
        w->costs[s] = cost;
        if (cost < best) best = cost;
        if (held < 0 || cost < w->costs[held] - QP_TIE_REL * fabs(w->costs[held]) ||
            (cost <= tie_band(w->costs[held]) && s < held)) {
            held = s;
            store(w, zfix, na, z_out);
        }
    }
    if (best == INFINITY) {
        res->index = -1;
        res->cost = best;
        res->status = QP_FAILED;
        return;
    }
    /* the lowest index among the costs tied with the minimum: the rule every solver path follows */
    band = tie_band(best);
    for (s = 0; s < n_seq; s++) {
        if (w->costs[s] <= band) {
            best_idx = s;
            break;
        }
    }
    if (best_idx != held) { /* rare: re-solve the chosen one for its plan */
        w->costs[best_idx] = solve_one(w, H, f, c, lb, ub, zfix, seqs + best_idx * N, &na);
        res->n_qp++;
        store(w, zfix, na, z_out);
    }
    res->index = best_idx;
    res->cost = w->costs[best_idx];
    res->status = QP_OPTIMAL;
}

/* ---- branch and bound over every sequence ------------------------------------------------------- */

/* Digits of pattern number code (base n_pat, step 0 the most significant) into seq. */
static void digits(const QpWork *w, long code, int *seq) {
    int i;
    for (i = w->N - 1; i >= 0; i--) {
        seq[i] = (int)(code % w->n_pat);
        code /= w->n_pat;
    }
}

/* The child state: the parent's problem with input j fixed at v; returns its bound.
 * J = Jmin + (z - z*)' H (z - z*): fixing z_j = v and minimising over the rest gives
 * z* + Hinv[:, j] (v - z*_j) / Hinv[j, j] and adds (v - z*_j)^2 / Hinv[j, j] to the minimum; the inverse
 * of the remaining block is the rank-one downdate of Hinv. O(n^2), no factorisation. */
static double fix_input(const double *restrict Hp, const double *restrict zp, double Jp, double *restrict Hc,
                        double *restrict zc, int j, double v, int n) {
    double hjj = Hp[j * n + j], dv = v - zp[j], t;
    const double *restrict row_j = Hp + j * n;
    int a, b;
    for (a = 0; a < n; a++) {
        /* one division per row, not per entry: the bounds differ from the per-entry form in the last bit
         * only, and a leaf's cost is its own QP's, not the bound */
        t = Hp[a * n + j] / hjj;
        zc[a] = zp[a] + t * dv;
        for (b = 0; b < n; b++) Hc[a * n + b] = Hp[a * n + b] - t * row_j[b];
    }
    for (a = 0; a < n; a++) {
        Hc[a * n + j] = 0.0;
        Hc[j * n + a] = 0.0;
    }
    zc[j] = v;
    return Jp + dv * dv / hjj;
}

/* The state of a node whose step d - 1 has pattern p, from its parent's (slot d - 1) into slot d; with
 * more than one unserved input the downdates follow one another. */
static double child_state(QpWork *w, int d, int p, const double *zfix, double *Hc, double *zc) {
    int n = w->n, nu = w->nu, m, j, first = 1;
    const signed char *pt = w->pat + p * nu;
    const double *Hp = w->Hi + (size_t)(d - 1) * (size_t)n * (size_t)n, *zp = w->Zs + (d - 1) * n;
    double J = w->Js[d - 1];
    for (m = 0; m < nu; m++) {
        if (pt[m]) continue;
        j = (d - 1) * nu + m;
        if (!first) { /* chain through the scratch state */
            memcpy(w->Hs, Hc, sizeof(double) * (size_t)(n * n));
            memcpy(w->zs, zc, sizeof(double) * (size_t)n);
            Hp = w->Hs;
            zp = w->zs;
        }
        J = fix_input(Hp, zp, J, Hc, zc, j, zfix[j], n);
        first = 0;
    }
    if (first) { /* a pattern serving every input fixes nothing */
        memcpy(Hc, Hp, sizeof(double) * (size_t)(n * n));
        memcpy(zc, zp, sizeof(double) * (size_t)n);
    }
    return J;
}

/* The bound of the child of slot d with step d served by pattern p, without forming its state when
 * one input is unserved. */
static double child_bound(QpWork *w, int d, int p, const double *zfix) {
    int n = w->n, nu = w->nu, m, j = -1, k = 0;
    const signed char *pt = w->pat + p * nu;
    const double *Hd = w->Hi + (size_t)d * (size_t)n * (size_t)n, *Zd = w->Zs + d * n;
    double dv;
    for (m = 0; m < nu; m++)
        if (!pt[m]) {
            j = d * nu + m;
            k++;
        }
    if (k == 0) return w->Js[d];
    if (k == 1) {
        dv = zfix[j] - Zd[j];
        return w->Js[d] + dv * dv / Hd[j * n + j];
    }
    return child_state(w, d + 1, p, zfix, w->Hi + (size_t)(d + 1) * (size_t)n * (size_t)n, w->Zs + (d + 1) * n);
}

static int inverse(QpWork *w, const double *H, double *out) {
    int n = w->n, i, c;
    for (i = 0; i < n; i++) w->widx[i] = i;
    if (!chol_factor(H, n, w->widx, n, w->L, n)) return 0;
    for (i = 0; i < n; i++) w->e[i] = 0.0;
    for (c = 0; c < n; c++) {
        w->e[c] = 1.0;
        chol_substitute(w->L, n, n, w->e, w->wv);
        w->e[c] = 0.0;
        for (i = 0; i < n; i++) out[i * n + c] = w->wv[i];
    }
    return 1;
}

/* Leaf code of the tree: the pattern number's digits (the full set), or row code of seqs (a set whose first
 * depth steps are free and whose later ones follow from them). */
static double leaf(QpWork *w, const double *H, const double *f, double c, const double *lb, const double *ub,
                   const double *zfix, const int *seqs, long code, double *z_full) {
    int seq[QP_MAX_N], na;
    double cost;
    if (seqs == NULL)
        digits(w, code, seq);
    else
        memcpy(seq, seqs + (size_t)code * (size_t)w->N, sizeof(int) * (size_t)w->N);
    cost = solve_one(w, H, f, c, lb, ub, zfix, seq, &na);
    if (cost == INFINITY) return INFINITY;
    store(w, zfix, na, z_full);
    return cost;
}

static void push(QpWork *w, int *top, long code, int depth, double lb) {
    w->st_code[*top] = code;
    w->st_depth[*top] = depth;
    w->st_lb[*top] = lb;
    (*top)++;
}

/* Depth-first branch and bound over the first D steps' patterns (D = w->depth); the leaves are the rows of
 * seqs (or, with seqs NULL and D = N, the pattern numbers). A node's bound leaves its later steps free and
 * drops the box, so it is below every leaf under it; a leaf's cost is its own QP's (solve_one), bit for bit
 * the enumeration's, and the same tie rule picks among the leaves in the band, so the answer is the
 * enumeration's over the same rows. */
static void set_failed(QpResult *res) {
    res->n_qp = 0;
    res->n_nodes = 0;
    res->index = -1;
    res->cost = INFINITY;
    res->status = QP_FAILED;
}

static void solve_tree(QpWork *w, const double *H, const double *f, double c, const double *lb, const double *ub,
                       const double *zfix, const int *seqs, long hint, double *z_out, QpResult *res) {
    int n = w->n, N = w->depth, P = w->n_pat, top, depth, a, b, p, q, rank, nch;
    long code, held = -1, best_code = -1, scale, i;
    double best = INFINITY, cost, Jr, s, node_lb, band;
    double cb[64];
    set_failed(res);
    if (w->depth < 1 || P > 64) return;
    for (i = 0; i < w->n_leaves; i++) w->leaf[i] = INFINITY;
    if (hint >= w->n_leaves) hint = -1;
    if (hint >= 0) {
        cost = leaf(w, H, f, c, lb, ub, zfix, seqs, hint, z_out);
        res->n_qp++;
        w->leaf[hint] = cost;
        if (cost < INFINITY) {
            best = cost;
            held = hint;
        }
    }
    /* the root: every input free, no box */
    if (!inverse(w, H, w->Hi)) return;
    Jr = c;
    for (a = 0; a < n; a++) {
        s = 0.0;
        for (b = 0; b < n; b++) s -= w->Hi[a * n + b] * f[b];
        w->Zs[a] = s;
        Jr += f[a] * s;
    }
    w->Js[0] = Jr;
    top = 0;
    push(w, &top, 0, 0, -INFINITY);
    while (top > 0) {
        top--;
        code = w->st_code[top];
        depth = w->st_depth[top];
        node_lb = w->st_lb[top];
        if (node_lb > tie_band(best)) continue;
        if (depth == N) {
            if (code == hint) continue;
            cost = leaf(w, H, f, c, lb, ub, zfix, seqs, code, w->z_try);
            res->n_qp++;
            w->leaf[code] = cost;
            if (cost < best) best = cost;
            if (held < 0 || cost < w->leaf[held] - QP_TIE_REL * fabs(w->leaf[held]) ||
                (cost <= tie_band(w->leaf[held]) && code < held)) {
                held = code;
                memcpy(z_out, w->z_try, sizeof(double) * (size_t)n);
            }
            continue;
        }
        scale = 1;
        for (a = 0; a < N - 1 - depth; a++) scale *= P;
        if (depth > 0) { /* this node's state from its parent's (slot depth - 1 is still the parent's) */
            p = (int)((code / (scale * P)) % P);
            w->Js[depth] = child_state(w, depth, p, zfix, w->Hi + (size_t)depth * (size_t)n * (size_t)n,
                                       w->Zs + depth * n);
        }
        /* the children fix step depth's pattern; push the worse first so the better is explored first
         * (on equal bounds the lower pattern first) */
        nch = P;
        for (p = 0; p < nch; p++) cb[p] = child_bound(w, depth, p, zfix);
        res->n_nodes += nch;
        for (rank = 0; rank < nch; rank++) {
            /* the rank-th worst: the largest bound, then the largest pattern */
            int pick = -1;
            for (p = nch - 1; p >= 0; p--) {
                int taken = 0; /* the children pushed before p: larger bounds, or equal and larger patterns */
                for (q = 0; q < nch; q++)
                    if (q != p && (cb[q] > cb[p] || (cb[q] == cb[p] && q > p))) taken++;
                if (taken == rank) {
                    pick = p;
                    break;
                }
            }
            if (pick >= 0 && cb[pick] <= tie_band(best)) push(w, &top, code + pick * scale, depth + 1, cb[pick]);
        }
    }
    if (best == INFINITY) return;
    band = tie_band(best);
    for (i = 0; i < w->n_leaves; i++) { /* the lowest pattern number in the band: the first row of the set */
        if (w->leaf[i] <= band) {
            best_code = i;
            break;
        }
    }
    if (best_code != held) { /* rare: re-solve the chosen leaf for its plan */
        w->leaf[best_code] = leaf(w, H, f, c, lb, ub, zfix, seqs, best_code, z_out);
        res->n_qp++;
    }
    res->index = best_code;
    res->cost = w->leaf[best_code];
    res->status = QP_OPTIMAL;
}

void qp_solve_full(void *work, const double *H, const double *f, double c, const double *lb, const double *ub,
                   const double *zfix, long hint, double *z_out, QpResult *res) {
    QpWork *w = (QpWork *)work;
    if (w->depth != w->N)
        set_failed(res);
    else
        solve_tree(w, H, f, c, lb, ub, zfix, NULL, hint, z_out, res);
}

void qp_solve_set(void *work, const double *H, const double *f, double c, const double *lb, const double *ub,
                  const double *zfix, const int *seqs, int n_seq, long hint, double *z_out, QpResult *res) {
    QpWork *w = (QpWork *)work;
    if (w->depth < 1 || n_seq != w->n_leaves)
        set_failed(res);
    else
        solve_tree(w, H, f, c, lb, ub, zfix, seqs, hint, z_out, res);
}
