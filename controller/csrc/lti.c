/* The periodically switched LTI baseline (see lti.h). */
#include "lti.h"
#include "num.h"

#define LTI_MAX 64 /* motors, and sections per motor */

typedef struct {
    int n_motors, n_sections, pattern; /* pattern: the last applied */
    double u_lo, u_hi;
    Topology topo;
    /* then n_motors * n_sections of: b[3], a[3], z[2] */
} LtiHead;

typedef struct {
    double b[3], a[3], z[2];
} Section;

static Section *sections(LtiHead *h) { return (Section *)(void *)(h + 1); }

size_t lti_size(int n_motors, int n_sections) {
    if (n_motors < 1 || n_sections < 1 || n_motors > LTI_MAX || n_sections > LTI_MAX) return 0;
    return sizeof(LtiHead) + (size_t)n_motors * (size_t)n_sections * sizeof(Section);
}

int lti_init(void *work, int n_motors, int n_sections, const double *b, const double *a, double u_lo, double u_hi,
             const Topology *topo) {
    LtiHead *h = (LtiHead *)work;
    Section *s;
    int k, c;
    if (lti_size(n_motors, n_sections) == 0 || topo_check(topo) != 0 || topo->K != n_motors) return -1;
    h->n_motors = n_motors;
    h->n_sections = n_sections;
    h->topo = *topo;
    h->u_lo = u_lo;
    h->u_hi = u_hi;
    s = sections(h);
    for (k = 0; k < n_motors * n_sections; k++) {
        for (c = 0; c < 3; c++) {
            s[k].b[c] = b[3 * k + c];
            s[k].a[c] = a[3 * k + c];
        }
    }
    lti_reset(work);
    return 0;
}

/* The pattern before pattern 0, from which the schedule starts. */
static int first_pattern(const Topology *t) {
    int p;
    for (p = 0; p < t->n_pat; p++)
        if (t->successor[p] == 0) return p;
    return 0;
}

void lti_reset(void *work) {
    LtiHead *h = (LtiHead *)work;
    Section *s = sections(h);
    int k;
    h->pattern = first_pattern(&h->topo);
    for (k = 0; k < h->n_motors * h->n_sections; k++) s[k].z[0] = s[k].z[1] = 0.0;
}

/* Transposed direct form II, section after section (the Python reference's order of operations). */
static double cascade(Section *s, int n, double e) {
    double x = e, y;
    int k;
    for (k = 0; k < n; k++) {
        y = s[k].b[0] * x + s[k].z[0];
        s[k].z[0] = s[k].b[1] * x - s[k].a[1] * y + s[k].z[1];
        s[k].z[1] = s[k].b[2] * x - s[k].a[2] * y;
        x = y;
    }
    return x;
}

void lti_step(void *work, const double *theta_m_ref, const double *u_star, const double *y, double *u, int *pattern) {
    LtiHead *h = (LtiHead *)work;
    Section *s = sections(h);
    const Topology *t = &h->topo;
    int i, n = h->n_motors, p = t->successor[h->pattern];
    /* every loop runs every sample, served or not */
    for (i = 0; i < n; i++) u[i] = u_star[i] + cascade(s + i * h->n_sections, h->n_sections, theta_m_ref[i] - y[i]);
    /* the served motor gets its amplifier's size times its command, the others exactly 0 V */
    for (i = 0; i < n; i++)
        u[i] = topo_serves(t, p, i) ? num_clip((double)t->size[t->amp_of[i]] * u[i], h->u_lo, h->u_hi) : 0.0;
    h->pattern = p;
    *pattern = p;
}

int lti_serves(const void *work, int p, int m) { return topo_serves(&((const LtiHead *)work)->topo, p, m); }
