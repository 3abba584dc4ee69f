/* Small numeric helpers shared by the library's modules. */
#ifndef SCARA_NUM_H
#define SCARA_NUM_H

#include <stddef.h>

/* b rounded up to a multiple of 8 bytes: workspaces lay their arrays out aligned for doubles. */
static inline size_t num_round8(size_t b) { return (b + 7u) & ~(size_t)7u; }

/* Python's min(max(v, lo), hi), as numpy.clip: the references' order of comparisons. */
static inline double num_clip(double v, double lo, double hi) {
    double t = lo > v ? lo : v;
    return hi < t ? hi : t;
}

#endif
