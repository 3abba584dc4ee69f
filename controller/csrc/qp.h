/* The exact MIQP of one MPC sample: a small dense QP per switching sequence, by enumeration with pruning
 * over a set of sequences, or by branch and bound over every sequence.
 *
 * For a fixed sequence the problem is a QP in the served inputs only, with box bounds,
 *     min_z  z' H z + 2 f' z + c   s.t.  lb <= z <= ub,   unserved inputs fixed at zfix,
 * solved by a primal active-set method (finite, exact up to round-off).
 *
 * Dimensions are data: nu inputs (motors) per step, a horizon of N steps, and n_pat service patterns,
 * each a row of nu flags (1: the amplifiers serve that motor in that step; 0: it is held at zfix, 0 V).
 * A sequence is N pattern indices, one per step. The input vector z is step-major: z[i * nu + m].
 * Two motors on one amplifier: the patterns are {1, 0} (sigma = 1, motor 1 served) and {0, 1}.
 *
 * Plain C99, no allocation and no global state: the caller gives the workspace (qp_size bytes, aligned
 * for doubles) and keeps one per controller instance. Ties (costs within QP_TIE_REL of the minimum) go to
 * the first sequence: the lowest row of the set, or for the full set the lowest pattern number
 * (sum of p_i n_pat^(N-1-i)), which is the first row of the full switching set.
 */
#ifndef SCARA_QP_H
#define SCARA_QP_H

#include <stddef.h>

#define QP_TIE_REL 1e-9
#define QP_TIE_ABS 1e-300

/* Status codes, as controller.status.SolverStatus. */
#define QP_OPTIMAL 0
#define QP_FAILED 3
#define QP_ITER_LIMIT 4

typedef struct {
    long index;   /* row of the set (enumeration) or pattern number (branch and bound); -1 if none */
    double cost;  /* the optimal cost, or +inf */
    int n_qp;     /* box QPs solved */
    int n_nodes;  /* branch-and-bound nodes visited */
    int status;   /* QP_OPTIMAL or QP_FAILED */
} QpResult;

/* Bytes of workspace for nu inputs per step, horizon N, n_pat patterns and sets of up to n_seq_max
 * sequences; with depth > 0 also a branch and bound over the first depth steps' patterns (depth = N: over
 * all n_pat^N sequences, qp_solve_full; 0 < depth < N: over a set S(N, depth), qp_solve_set). 0 if out of
 * range. */
size_t qp_size(int nu, int N, int n_pat, int n_seq_max, int depth);
/* Set up the workspace; patterns: n_pat x nu flags. Returns 0, or -1 for dimensions out of range. */
int qp_init(void *work, int nu, int N, int n_pat, const signed char *patterns, int n_seq_max, int depth);
/* Exact minimum over the sequences seqs (n_seq x N pattern indices, in the set's order), visited by
 * increasing lower bound (each candidate's unconstrained optimum) and pruned once the bound leaves the
 * tie band of the best cost. H: n x n (n = nu N, row-major), f, lb, ub, zfix: n. z_out: the plan. */
void qp_solve_sequences(void *work, const double *H, const double *f, double c, const double *lb,
                        const double *ub, const double *zfix, const int *seqs, int n_seq, double *z_out,
                        QpResult *res);

/* Exact minimum over all n_pat^N sequences by depth-first branch and bound: a node fixes the first steps'
 * patterns, the later steps serve every input and the box is dropped (a lower bound); children follow
 * from the parent by rank-one downdates of its inverse Hessian. hint: a pattern number solved first
 * (the previous plan shifted), or -1. res->index is the pattern number of the optimum. */
void qp_solve_full(void *work, const double *H, const double *f, double c, const double *lb, const double *ub,
                   const double *zfix, long hint, double *z_out, QpResult *res);
/* The same branch and bound over a set whose first depth steps are free and whose later steps follow
 * from them (S(N, Ns) at Ns = depth: n_seq = n_pat^depth rows, row r the pattern number of its first
 * depth steps): the answer of qp_solve_sequences on the same rows, bit for bit, with fewer QPs once the
 * set is large. hint: a row solved first, or -1. res->index is the row. */
void qp_solve_set(void *work, const double *H, const double *f, double c, const double *lb, const double *ub,
                  const double *zfix, const int *seqs, int n_seq, long hint, double *z_out, QpResult *res);

/* The reduced problem of one sequence (for reference solvers): the served inputs' indices (idx, *na),
 * their Hessian block Ha (na x na, row-major, leading dimension na) and linear term ga; returns the
 * constant with the unserved inputs fixed at zfix. */
double qp_reduce(void *work, const double *H, const double *f, double c, const double *zfix, const int *seq,
                 double *Ha, double *ga, int *idx, int *na);

#endif
