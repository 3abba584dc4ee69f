/* The service topology (see topology.h). */
#include "topology.h"

int topo_check(const Topology *t) {
    int p, a, n = 1;
    if (t->K < 1 || t->K > TOPO_MAX_MOTORS || t->n_amp < 1 || t->n_amp > t->K) return -1;
    for (a = 0; a < t->n_amp; a++) {
        if (t->size[a] < 1) return -1;
        n *= t->size[a];
        if (n > TOPO_MAX_PAT) return -1;
    }
    if (n != t->n_pat) return -1;
    for (p = 0; p < t->n_pat; p++)
        if (t->successor[p] < 0 || t->successor[p] >= t->n_pat) return -1;
    return 0;
}

int topo_serves(const Topology *t, int p, int m) { return t->served[p * t->K + m] != 0; }

long topo_set_rows(const Topology *t, int N, int Ns, long max_rows) {
    long rows = 1;
    int i;
    if (Ns < 0 || Ns > N || N < 1) return -1;
    for (i = 0; i < Ns; i++) {
        rows *= t->n_pat;
        if (rows > max_rows) return -1;
    }
    return rows;
}

long topo_switching_set(const Topology *t, int N, int Ns, int last, long max_rows, int *rows) {
    long n = topo_set_rows(t, N, Ns, max_rows), r, code;
    int i, prev;
    if (n < 0 || last < 0 || last >= t->n_pat) return -1;
    for (r = 0; r < n; r++) {
        int *row = rows + r * N;
        code = r;
        for (i = Ns - 1; i >= 0; i--) { /* the first step is the most significant digit */
            row[i] = (int)(code % t->n_pat);
            code /= t->n_pat;
        }
        prev = Ns > 0 ? row[Ns - 1] : last;
        for (i = Ns; i < N; i++) {
            prev = t->successor[prev];
            row[i] = prev;
        }
    }
    return n;
}
