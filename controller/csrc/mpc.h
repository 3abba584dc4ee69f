/* One sample of the offset-free LTV MPC with shared amplifiers: the velocity-form bookkeeping, the linear
 * term of the QP, the exact MIQP (qp.h), the receding-horizon command with the unserved motors at 0 V,
 * the fallbacks, the feed-forward at standstill and the standstill dither.
 *
 * Everything that depends only on the reference is precomputed (controller.mpc_data.MpcData) and handed
 * over by pointer in MpcSetup; the caller keeps those arrays alive and unchanged. For a sample k the QP in
 * the stacked input deviations z (nu N, step-major) is
 *     J = z' H_k z + 2 f' z + const,  c = G_k v,  f = SzQ_k c - DRE u~_{k-1},
 *     const = c' Qbar c + u~_{k-1}' R0 u~_{k-1} + e_k' Q0 e_k,
 * with v = [x~_k - x~_{k-1}, x~_{k-1}, u~_{k-1}, e_k] (velocity form) or v = x~_k (standard form),
 * x~ = x - x*, e_k = C x~_k. Dimensions are data: nx states, nu motors, ny cost outputs per step,
 * the horizon N and the service patterns (qp.h). Plain C99, no allocation, no global state.
 */
#ifndef SCARA_MPC_H
#define SCARA_MPC_H

#include <stddef.h>

#include "topology.h"

/* The largest dimensions a setup may have (mpc_size is 0 beyond them). */
#define MPC_MAX_N 64
#define MPC_MAX_NX 32
#define MPC_MAX_NU 16
#define MPC_MAX_NY 32

/* Status codes, as controller.status.SolverStatus. */
#define MPC_OPTIMAL 0
#define MPC_FALLBACK_SHIFTED 1
#define MPC_FALLBACK_CANDIDATE 2
#define MPC_FAILED 3

typedef struct {
    int nx, nu, ny, N;
    int Ns;          /* the switching horizon: S(N, Ns) of the topology (topology.h) */
    long n_samples;  /* controller samples with data (k = min(j, n_samples - 1)) */
    int velocity;    /* 1: velocity form, 0: standard form */
    int full;        /* Ns = N with patterns to choose: branch and bound over all n_pat^N sequences */
    int first_pattern;           /* the pattern taken to precede sample 0 */
    Topology topo;               /* who is served (topo.K == nu); the switching sets are built from it */
    double u_min, u_max;         /* the amplifier's voltage range [V] */
    const double *G;             /* n_samples x (N ny) x nv */
    const double *SzQ;           /* n_samples x (nu N) x (N ny) */
    const double *H;             /* n_samples x (nu N) x (nu N) */
    const double *DRE;           /* (nu N) x nu */
    const double *Qbar;          /* (N ny) x (N ny) */
    const double *R0;            /* nu x nu */
    const double *Q0;            /* ny x ny */
    const double *C;             /* ny x nx */
    const double *lb, *ub;       /* n_samples x (nu N): the box on z */
    const double *u_star_stack;  /* n_samples x (nu N): u* over each horizon */
    const double *x_star;        /* n_samples x nx (at least) */
    const double *u_star;        /* n_samples x nu (at least) */
    const unsigned char *quiet;  /* n_samples: the feed-forward alone (standstill), or NULL */
    const double *dither;        /* nu: the standstill dither's amplitude per motor [V], or NULL (none) */
    const unsigned char *still;  /* n_samples: the reference still over the horizon (where the dither acts) */
} MpcSetup;

typedef struct {
    double cost;       /* the QP's optimal cost (NaN on a fallback or a quiet sample) */
    int status;        /* MPC_OPTIMAL or a fallback */
    int solver_status; /* what the exact solver returned */
    int n_qp, n_nodes;
    long seq_index;    /* row of the set, or -1 */
    int pattern;       /* the pattern applied (which motors the amplifiers serve; 0 with one pattern) */
    int quiet;         /* 1 on a standstill sample */
} MpcInfo;

/* Bytes of workspace for this setup (its switching sets included); 0 if out of range. */
size_t mpc_size(const MpcSetup *s);

/* Copy the setup (not the arrays it points to) into the workspace; 0, or -1 if out of range. */
int mpc_init(void *work, const MpcSetup *s);

/* Back to before sample 0. */
void mpc_reset(void *work);

/* Sample j with the state estimate xhat (nx): the commands u (nu) and the statistics. */
void mpc_step(void *work, long j, const double *xhat, double *u, MpcInfo *info);

/* The plan of the last sample (nu N input deviations; 0 before any) and its sequence (N pattern indices);
 * returns 1 if there is one. */
int mpc_plan(const void *work, double *z, int *seq);

/* The QP of the last sample that was solved: its sample index, linear term f (nu N), constant and the
 * previous pattern (the set it was solved over). For benchmarks and tests. */
long mpc_last_instance(const void *work, double *f, double *c, int *prev_pattern);

/* Fault injection for tests: the next n solves report QP_FAILED as a crashed solver would. */
void mpc_inject_failures(void *work, int n);

#endif
