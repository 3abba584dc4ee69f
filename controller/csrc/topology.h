/* The service topology: K motors on shared amplifiers, mirrored from controller.topology.Topology (which
 * fills it; nothing here derives it again).
 *
 * A pattern serves one motor per amplifier; patterns are numbered lexicographically by each amplifier's
 * served motor, amplifiers in the order listed (pattern 0 serves every amplifier's first motor). The default
 * successor hands every amplifier over to its next motor, round robin. The switching set S(N, Ns): a free
 * pattern at each of the first Ns steps of the horizon, then the default successor (n_pat^Ns rows); Ns = 0
 * continues the default successor from the pattern last applied. Rows in a fixed order: the free prefix
 * counts up in pattern index, the first step most significant. Plain C99, no allocation, no global state.
 */
#ifndef SCARA_TOPOLOGY_H
#define SCARA_TOPOLOGY_H

#define TOPO_MAX_MOTORS 16
#define TOPO_MAX_PAT 64

typedef struct {
    int K;                                          /* motors */
    int n_amp;                                      /* amplifiers */
    int n_pat;                                      /* patterns: the product of the amplifiers' sizes */
    int amp_of[TOPO_MAX_MOTORS];                    /* per motor (0-based): its amplifier */
    int size[TOPO_MAX_MOTORS];                      /* per amplifier: its motors */
    signed char served[TOPO_MAX_PAT * TOPO_MAX_MOTORS]; /* n_pat x K (row stride K): 1 where served */
    int successor[TOPO_MAX_PAT];                    /* per pattern: the default successor */
} Topology;

/* 0 if the fields are consistent (counts in range, every successor a pattern), else -1. */
int topo_check(const Topology *t);

/* Whether pattern p serves motor m (0-based). */
int topo_serves(const Topology *t, int p, int m);

/* n_pat^Ns, the rows of S(N, Ns); -1 if it exceeds max_rows or Ns is out of 0..N. */
long topo_set_rows(const Topology *t, int N, int Ns, long max_rows);

/* S(N, Ns) after the pattern last: topo_set_rows(...) rows of N pattern indices into rows. Returns the row
 * count, or -1 (as topo_set_rows, or last not a pattern). */
long topo_switching_set(const Topology *t, int N, int Ns, int last, long max_rows, int *rows);

#endif
