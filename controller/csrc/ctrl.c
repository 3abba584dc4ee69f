/* A controller as a drive runs it (see ctrl.h). The only allocations are in ctrl_open. */
#include "ctrl.h"
#include "num.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "est.h"
#include "lti.h"
#include "mpc.h"
#include "ukf.h"
#include "ukf_model.h"
#include "ukf_model4.h"

#define CTRL_MAX_MOTORS 16
#define CTRL_MAX_LATCH 64

typedef struct {
    const char *name;
    int type;
    int64_t count;
    const void *data;
} Rec;

struct Ctrl {
    char *blob;
    size_t size;
    int kind, n_motors, ratio;
    double q[CTRL_MAX_MOTORS], zero_offset[CTRL_MAX_MOTORS], plant_step; /* each encoder's code and offset */
    MpcSetup ms;
    EstSetup es;
    void *mpc, *est, *lti;
    const double *lti_theta_m, *lti_u_star;
    long n_ref; /* controller samples with a reference */
    long tick;  /* plant steps so far */
    double ys[CTRL_MAX_LATCH * CTRL_MAX_MOTORS], y[CTRL_MAX_MOTORS];
    int n_latched;
    long tick0;
    double u[CTRL_MAX_MOTORS], u_prev[CTRL_MAX_MOTORS], xhat[UKF4_NX];
    int pattern, status, past_end;
    Topology topo;
    double noise[4];   /* process_std, arm_process_std (< 0: process_std / n), disturbance_std, r_scale */
    double *Q, *Q_fine, R[CTRL_MAX_MOTORS * CTRL_MAX_MOTORS]; /* the filter's noise, in the (writable) data */
    double gear[CTRL_MAX_MOTORS], side[CTRL_MAX_MOTORS]; /* reductions; each joint per joint-side radian */
    UkfModel model;   /* the estimator's process model, read by field name */
    Ukf4Model model4; /* the four-axis machine's, instead */
};

static const size_t type_size[4] = {8, 4, 1, 1};

/* The record called name, or one with data NULL. */
static Rec find(const Ctrl *c, const char *name) {
    Rec r = {NULL, -1, 0, NULL};
    size_t off = 8;
    while (off + 48 <= c->size) {
        const char *nm = c->blob + off;
        int32_t type;
        int64_t count;
        size_t bytes;
        memcpy(&type, c->blob + off + 32, 4);
        memcpy(&count, c->blob + off + 40, 8);
        if (type < 0 || type > 3 || count < 0 || (uint64_t)count > (uint64_t)(c->size / type_size[type])) break;
        bytes = num_round8(type_size[type] * (size_t)count); /* cannot wrap: count fits in the file */
        if (off + 48 + bytes > c->size) break;
        if (strncmp(nm, name, 32) == 0) {
            r.name = nm;
            r.type = type;
            r.count = count;
            r.data = c->blob + off + 48;
            return r;
        }
        off += 48 + bytes;
    }
    return r;
}

static const double *f64(const Ctrl *c, const char *name, int64_t need, char *err, size_t n) {
    Rec r = find(c, name);
    if (!r.data || r.type != 0 || (need >= 0 && r.count < need)) {
        if (err && !err[0]) snprintf(err, n, "controller data: %s missing or too short", name);
        return NULL;
    }
    return (const double *)r.data;
}

static const int32_t *i32(const Ctrl *c, const char *name, int64_t need, char *err, size_t n) {
    Rec r = find(c, name);
    if (!r.data || r.type != 1 || r.count < need) {
        if (err && !err[0]) snprintf(err, n, "controller data: %s missing or too short", name);
        return NULL;
    }
    return (const int32_t *)r.data;
}

double ctrl_scalar(const Ctrl *c, const char *name, double def) {
    Rec r = find(c, name);
    if (!r.data || r.count < 1) return def;
    if (r.type == 0) return ((const double *)r.data)[0];
    if (r.type == 1) return ((const int32_t *)r.data)[0];
    return ((const unsigned char *)r.data)[0];
}

/* The service topology, as controller.topology.Topology.to_c filled it at export. */
static int read_topology(Ctrl *c, char *err, size_t n) {
    Topology *t = &c->topo;
    const int32_t *d = i32(c, "topo.dims", 3, err, n), *amp, *size, *succ;
    Rec served;
    int i;
    if (!d) return -1;
    memset(t, 0, sizeof(*t));
    t->K = d[0];
    t->n_amp = d[1];
    t->n_pat = d[2];
    if (t->K != c->n_motors || t->n_amp < 1 || t->n_amp > TOPO_MAX_MOTORS || t->n_pat < 1 || t->n_pat > TOPO_MAX_PAT) {
        snprintf(err, n, "controller data: bad service topology");
        return -1;
    }
    amp = i32(c, "topo.amp_of", t->K, err, n);
    size = i32(c, "topo.size", t->n_amp, err, n);
    succ = i32(c, "topo.successor", t->n_pat, err, n);
    served = find(c, "topo.served");
    if (!amp || !size || !succ || served.type != 2 || served.count < (int64_t)t->n_pat * t->K) {
        if (!err[0]) snprintf(err, n, "controller data: topo.served missing or too short");
        return -1;
    }
    for (i = 0; i < t->K; i++) t->amp_of[i] = amp[i];
    for (i = 0; i < t->n_amp; i++) t->size[i] = size[i];
    for (i = 0; i < t->n_pat; i++) t->successor[i] = succ[i];
    memcpy(t->served, served.data, (size_t)(t->n_pat * t->K));
    if (topo_check(t) != 0) {
        snprintf(err, n, "controller data: inconsistent service topology");
        return -1;
    }
    return 0;
}

/* count doubles from the record called name into dst; 0, or -1 (the message in err) if it is missing or short. */
static int read_doubles(const Ctrl *c, const char *name, double *dst, int count, char *err, size_t n) {
    const double *v = f64(c, name, count, err, n);
    int i;
    if (!v) return -1;
    for (i = 0; i < count; i++) dst[i] = v[i];
    return 0;
}

/* A field f of the model m from its record MODEL_RECORD "f", as the process models' field lists name them. */
#define READ_DOUBLES(f, count)                                                                   \
    if (read_doubles(c, MODEL_RECORD #f, (double *)(void *)&m->f, count, err, n) != 0) return -1;

/* An int field f of the model m from its record MODEL_RECORD "f". */
#define READ_INT(f)                                                                              \
    {                                                                                            \
        const int32_t *v = i32(c, MODEL_RECORD #f, 1, err, n);                                   \
        if (!v) return -1;                                                                       \
        m->f = v[0];                                                                             \
    }

/* The process model's fields, each from its record est.model.<field> (ukf_model.h's list of them). */
static int read_model(const Ctrl *c, UkfModel *m, char *err, size_t n) {
    memset(m, 0, sizeof(*m));
#define MODEL_RECORD "est.model."
    UKF_MODEL_DOUBLES(READ_DOUBLES)
    UKF_MODEL_INTS(READ_INT)
#undef MODEL_RECORD
    return 0;
}

/* The four-axis process model's fields, each from its record est.model4.<field> (ukf_model4.h's list). */
static int read_model4(const Ctrl *c, Ukf4Model *m, char *err, size_t n) {
    memset(m, 0, sizeof(*m));
#define MODEL_RECORD "est.model4."
    UKF4_MODEL_DOUBLES(READ_DOUBLES)
    UKF4_MODEL_INTS(READ_INT)
#undef MODEL_RECORD
    return 0;
}
#undef READ_INT
#undef READ_DOUBLES

static int setup_mpc(Ctrl *c, char *err, size_t n) {
    MpcSetup *s = &c->ms;
    EstSetup *e = &c->es;
    const int32_t *d = i32(c, "mpc.dims", 8, err, n), *ed = i32(c, "est.dims", 4, err, n);
    const double *sc = f64(c, "est.scalars", 4, err, n), *ur = f64(c, "mpc.u_range", 2, err, n);
    Rec quiet = find(c, "mpc.quiet"), still = find(c, "mpc.still");
    size_t bytes;
    double n_samples = ctrl_scalar(c, "mpc.n_samples", 0);
    int64_t nS, nn, nc, nv, nx_est;
    if (!d || !ed || !sc || !ur) return -1;
    memset(s, 0, sizeof(*s));
    s->nx = d[0];
    s->nu = d[1];
    s->ny = d[2];
    s->N = d[3];
    s->Ns = d[4];
    s->velocity = d[5];
    s->full = d[6];
    s->first_pattern = d[7];
    s->topo = c->topo;
    if (s->nu != c->n_motors) {
        snprintf(err, n, "controller data: the MPC's inputs are not the controller's motors");
        return -1;
    }
    /* every array below is read at samples 0..n_samples-1 with strides from these: each length is checked
     * against them, so a damaged file is refused here rather than read past its end */
    if (s->nx < 1 || s->nx > MPC_MAX_NX || s->ny < 1 || s->ny > MPC_MAX_NY || s->N < 1 || s->N > MPC_MAX_N ||
        !(n_samples >= 1.0 && n_samples <= 1e9)) {
        snprintf(err, n, "controller data: dimensions out of range");
        return -1;
    }
    s->n_samples = (long)n_samples;
    nS = s->n_samples;
    nn = (int64_t)s->nu * s->N;
    nc = (int64_t)s->ny * s->N;
    nv = s->velocity ? 2 * s->nx + s->nu + s->ny : s->nx;
    s->u_min = ur[0];
    s->u_max = ur[1];
    s->G = f64(c, "mpc.G", nS * nc * nv, err, n);
    s->SzQ = f64(c, "mpc.SzQ", nS * nn * nc, err, n);
    s->H = f64(c, "mpc.H", nS * nn * nn, err, n);
    s->DRE = f64(c, "mpc.DRE", nn * s->nu, err, n);
    s->Qbar = f64(c, "mpc.Qbar", nc * nc, err, n);
    s->R0 = f64(c, "mpc.R0", (int64_t)s->nu * s->nu, err, n);
    s->Q0 = f64(c, "mpc.Q0", (int64_t)s->ny * s->ny, err, n);
    s->C = f64(c, "mpc.C", (int64_t)s->ny * s->nx, err, n);
    s->lb = f64(c, "mpc.lb", nS * nn, err, n);
    s->ub = f64(c, "mpc.ub", nS * nn, err, n);
    s->u_star_stack = f64(c, "mpc.u_star_stack", nS * nn, err, n);
    s->x_star = f64(c, "mpc.x_star", nS * s->nx, err, n);
    s->u_star = f64(c, "mpc.u_star", nS * s->nu, err, n);
    s->quiet = quiet.data ? (const unsigned char *)quiet.data : NULL;
    if (quiet.data && (quiet.type != 3 || quiet.count < nS) && !err[0])
        snprintf(err, n, "controller data: mpc.quiet missing or too short");
    if (still.data) { /* the standstill dither: its amplitudes and where it acts, or neither */
        s->dither = f64(c, "mpc.dither", s->nu, err, n);
        s->still = (const unsigned char *)still.data;
        if ((still.type != 3 || still.count < nS) && !err[0])
            snprintf(err, n, "controller data: mpc.still missing or too short");
    }
    if (err[0]) return -1;
    memset(e, 0, sizeof(*e));
    e->nz = ed[0];
    if (e->nz < 1 || e->nz > UKF_MAX_NZ) {
        snprintf(err, n, "controller data: dimensions out of range");
        return -1;
    }
    e->n_sub = ed[1];
    e->encoder_rate = ed[2];
    e->interval = ed[3];
    e->scale = sc[0];
    e->Ts = sc[1];
    e->dt_fine = sc[2];
    e->q = sc[3];
    e->Wm = f64(c, "est.Wm", 2 * e->nz + 1, err, n);
    e->Wc = f64(c, "est.Wc", 2 * e->nz + 1, err, n);
    e->Q = f64(c, "est.Q", (int64_t)e->nz * e->nz, err, n);
    e->R = f64(c, "est.R", (int64_t)c->n_motors * c->n_motors, err, n);
    e->P0 = f64(c, "est.P0", (int64_t)e->nz * e->nz, err, n);
    if (find(c, "est.model4.F_c").data) { /* the four-axis machine: 16 states, an encoder per motor */
        if (read_model4(c, &c->model4, err, n) != 0) return -1;
        e->model4 = &c->model4;
        e->nx = UKF4_NX;
        e->nm = c->n_motors;
        e->q_motor = f64(c, "est.q_motor", c->n_motors, err, n);
    } else {
        if (read_model(c, &c->model, err, n) != 0) return -1;
        e->model = &c->model;
    }
    nx_est = e->nx ? e->nx : UKF_NX;
    e->theta_m = f64(c, "est.theta_m", -1, err, n);
    e->n_ref = (long)(find(c, "est.theta_m").count / (e->nm ? e->nm : 2));
    e->x_star = f64(c, "est.x_star", (int64_t)e->n_ref * nx_est, err, n);
    if (find(c, "est.imm").data) { /* the IMM over the motors' held and free modes (imm.h) */
        const double *p = f64(c, "est.imm", 2, err, n);
        e->imm = p != NULL;
        e->imm_stick = p ? p[0] : 0.0;
        e->imm_release = p ? p[1] : 0.0;
    }
    if (e->encoder_rate) {
        e->Q_fine = f64(c, "est.Q_fine", (int64_t)e->nz * e->nz, err, n);
        e->theta_m_fine = f64(c, "est.theta_m_fine", -1, err, n);
        e->n_fine = (long)(find(c, "est.theta_m_fine").count / 2);
        e->x_star_fine = f64(c, "est.x_star_fine", (int64_t)e->n_fine * UKF_NX, err, n);
    }
    if (err[0]) return -1;
    bytes = mpc_size(s);
    if (bytes == 0 || est_size(e) == 0) {
        snprintf(err, n, "controller data: dimensions out of range");
        return -1;
    }
    c->mpc = malloc(bytes);
    c->est = malloc(est_size(e));
    if (!c->mpc || !c->est || mpc_init(c->mpc, s) != 0 || est_init(c->est, e) != 0) {
        snprintf(err, n, "controller: could not set up the MPC and its estimator");
        return -1;
    }
    c->n_ref = s->n_samples;
    {
        const double *nz = f64(c, "est.noise", 4, err, n), *g = f64(c, "est.gear", c->n_motors, err, n);
        const double *sd = find(c, "est.side").data ? f64(c, "est.side", c->n_motors, err, n) : NULL;
        int i;
        if (!nz || !g || err[0]) return -1;
        memcpy(c->noise, nz, sizeof(c->noise));
        memcpy(c->gear, g, sizeof(double) * (size_t)c->n_motors);
        for (i = 0; i < c->n_motors; i++) c->side[i] = sd ? sd[i] : 1.0;
        c->Q = (double *)e->Q; /* the blob is this instance's own copy: tuning writes into it */
        c->Q_fine = (double *)e->Q_fine;
        memcpy(c->R, e->R, sizeof(double) * (size_t)(c->n_motors * c->n_motors));
    }
    return 0;
}

/* The process noise over a step of T (controller.ukf.noise_matrices): white acceleration of density
 * process_std on each motor and arm_process_std (or process_std / n) on each arm, with the exact discrete
 * position-rate covariance s^2 [[T^3/3, T^2/2], [T^2/2, T]], and a random walk of disturbance_std on each
 * disturbance torque; the friction-level and payload entries are left as exported. The state of K motors:
 * arm angles, motor angles, arm rates, motor rates (K each), then the K disturbance torques. */
static void process_noise(const Ctrl *c, double *Q, double T) {
    int nz = c->es.nz, K = c->n_motors, i, a, b;
    double block[4], dens;
    block[0] = pow(T, 3) / 3;
    block[1] = block[2] = pow(T, 2) / 2;
    block[3] = T;
    for (i = 0; i < K; i++) {
        int idx[2][2] = {{i, 2 * K + i}, {K + i, 3 * K + i}};
        int k;
        for (k = 0; k < 2; k++) {
            dens = k == 0 ? (c->noise[1] >= 0.0 ? c->noise[1] : c->noise[0] / c->gear[i]) : c->noise[0];
            if (k == 0 && c->side[i] != 1.0) dens = dens * c->side[i]; /* the lift's joint is in metres */
            for (a = 0; a < 2; a++)
                for (b = 0; b < 2; b++) Q[idx[k][a] * nz + idx[k][b]] = pow(dens, 2) * block[a * 2 + b];
        }
    }
    for (i = 0; i < K; i++) Q[(4 * K + i) * nz + 4 * K + i] = pow(c->noise[2], 2) * T;
}

int ctrl_set_noise(Ctrl *c, int which, double value) {
    if (c->kind != CTRL_MPC || which < 0 || which > 3) return -1;
    if (which == 1 ? !(value < 0.0 || value > 0.0) : !(value > 0.0)) return -1;
    if (c->es.interval && which == 3 && value != 1.0) return -1; /* the interval update reads no R */
    c->noise[which] = value;
    process_noise(c, c->Q, c->es.Ts);
    if (c->Q_fine) process_noise(c, c->Q_fine, c->es.dt_fine);
    {
        int K = c->n_motors, i, j;
        for (i = 0; i < K; i++)
            for (j = 0; j < K; j++) {
                double q = c->es.q_motor ? c->es.q_motor[i] : c->es.q;
                c->R[i * K + j] = i == j ? c->noise[3] * pow(q, 2) / 12.0 : 0.0;
            }
    }
    est_set_R(c->est, c->R);
    return 0;
}

double ctrl_noise(const Ctrl *c, int which) { return (which >= 0 && which < 4) ? c->noise[which] : 0.0; }

static int setup_lti(Ctrl *c, char *err, size_t n) {
    const int32_t *d = i32(c, "lti.dims", 2, err, n);
    const double *ur = f64(c, "lti.u_range", 2, err, n);
    const double *b, *a;
    size_t bytes;
    if (!d || !ur) return -1;
    if (d[0] != c->n_motors || (bytes = lti_size(d[0], d[1])) == 0) { /* before any length is taken from them */
        snprintf(err, n, "controller data: LTI dimensions out of range");
        return -1;
    }
    b = f64(c, "lti.b", (int64_t)d[0] * d[1] * 3, err, n);
    a = f64(c, "lti.a", (int64_t)d[0] * d[1] * 3, err, n);
    c->lti_theta_m = f64(c, "lti.theta_m", c->n_motors, err, n);
    c->lti_u_star = f64(c, "lti.u_star", find(c, "lti.theta_m").count, err, n); /* one per reference value */
    if (err[0]) return -1;
    c->lti = malloc(bytes);
    if (!c->lti || lti_init(c->lti, d[0], d[1], b, a, ur[0], ur[1], &c->topo) != 0) {
        snprintf(err, n, "controller: could not set up the LTI");
        return -1;
    }
    c->n_ref = (long)(find(c, "lti.theta_m").count / c->n_motors);
    return 0;
}

/* Each encoder's resolution and zero offset: one record value for all motors, or one per motor. 0, or -1 if a
 * resolution is not positive or a count is neither. */
static int read_encoders(Ctrl *c) {
    Rec q = find(c, "encoder.q"), z = find(c, "encoder.zero_offset");
    int m;
    if (!q.data || q.type != 0 || (q.count != 1 && q.count != c->n_motors)) return -1;
    if (z.data && (z.type != 0 || (z.count != 1 && z.count != c->n_motors))) return -1;
    for (m = 0; m < c->n_motors; m++) {
        memcpy(&c->q[m], (const double *)q.data + (q.count == 1 ? 0 : m), sizeof(double));
        c->zero_offset[m] = 0.0;
        if (z.data) memcpy(&c->zero_offset[m], (const double *)z.data + (z.count == 1 ? 0 : m), sizeof(double));
        if (!(c->q[m] > 0.0)) return -1;
    }
    return 0;
}

Ctrl *ctrl_open(const char *path, char *err, size_t err_size) {
    Ctrl *c;
    FILE *f;
    long size;
    err[0] = 0;
    c = (Ctrl *)calloc(1, sizeof(Ctrl));
    f = fopen(path, "rb");
    if (!c || !f) {
        snprintf(err, err_size, "controller data: cannot open %s", path);
        if (f) fclose(f);
        free(c);
        return NULL;
    }
    fseek(f, 0, SEEK_END);
    size = ftell(f);
    fseek(f, 0, SEEK_SET);
    c->blob = size > 8 ? (char *)malloc((size_t)size) : NULL;
    if (!c->blob || fread(c->blob, 1, (size_t)size, f) != (size_t)size || memcmp(c->blob, "SCTRL001", 8) != 0) {
        snprintf(err, err_size, "controller data: %s is not a controller data file", path);
        fclose(f);
        ctrl_close(c);
        return NULL;
    }
    fclose(f);
    c->size = (size_t)size;
    c->kind = (int)ctrl_scalar(c, "kind", -1);
    c->n_motors = (int)ctrl_scalar(c, "n_motors", 0);
    c->ratio = (int)ctrl_scalar(c, "ratio", 0);
    c->plant_step = ctrl_scalar(c, "plant_step", 0.0);
    if (c->n_motors < 1 || c->n_motors > CTRL_MAX_MOTORS || c->ratio < 1 || c->ratio > CTRL_MAX_LATCH ||
        read_encoders(c) != 0 || !(c->plant_step > 0.0)) {
        snprintf(err, err_size, "controller data: bad motors, rate ratio, encoder resolution or plant step");
        ctrl_close(c);
        return NULL;
    }
    if (read_topology(c, err, err_size) != 0 ||
        (c->kind == CTRL_MPC ? setup_mpc(c, err, err_size) : c->kind == CTRL_LTI ? setup_lti(c, err, err_size) : -1)) {
        if (!err[0]) snprintf(err, err_size, "controller data: unknown kind %d", c->kind);
        ctrl_close(c);
        return NULL;
    }
    ctrl_reset(c);
    return c;
}

void ctrl_close(Ctrl *c) {
    if (!c) return;
    free(c->mpc);
    free(c->est);
    free(c->lti);
    free(c->blob);
    free(c);
}

void ctrl_reset(Ctrl *c) {
    if (c->mpc) mpc_reset(c->mpc);
    if (c->est) est_reset(c->est);
    if (c->lti) lti_reset(c->lti);
    c->tick = 0;
    c->n_latched = 0;
    c->tick0 = 0;
    memset(c->u, 0, sizeof(c->u));
    memset(c->u_prev, 0, sizeof(c->u_prev));
    c->pattern = 0;
    c->status = 0;
    c->past_end = 0;
}

/* The encoder of motor m: y = q round((theta_m - z) / q) + z, as the master's (round half to even). */
static double quantise(const Ctrl *c, int m, double theta) {
    return c->q[m] * nearbyint((theta - c->zero_offset[m]) / c->q[m]) + c->zero_offset[m];
}

int ctrl_step(Ctrl *c, const int *counts, const double *angles) {
    int m, nm = c->n_motors;
    long i = c->tick, j;
    double *y = c->ys + c->n_latched * nm;
    if (c->n_latched == 0) c->tick0 = i;
    for (m = 0; m < nm; m++) y[m] = angles ? quantise(c, m, angles[m]) : c->q[m] * (double)counts[m] + c->zero_offset[m];
    c->n_latched++;
    c->tick++;
    if (i % c->ratio != 0) return c->status;
    j = i / c->ratio;
    memcpy(c->y, y, sizeof(double) * (size_t)nm);
    c->past_end = j >= c->n_ref;
    if (c->kind == CTRL_MPC) {
        MpcInfo info;
        if (est_update(c->est, j, c->y, c->u_prev, c->ys, c->n_latched, c->tick0, c->xhat) != 0) {
            c->status = -1; /* the estimator failed: hold the command */
        } else {
            mpc_step(c->mpc, j, c->xhat, c->u, &info);
            c->status = info.status;
            c->pattern = info.pattern;
            memcpy(c->u_prev, c->u, sizeof(double) * (size_t)nm);
        }
    } else {
        long r = j < c->n_ref ? j : c->n_ref - 1;
        lti_step(c->lti, c->lti_theta_m + r * nm, c->lti_u_star + r * nm, c->y, c->u, &c->pattern);
        c->status = 0;
    }
    c->n_latched = 0;
    return c->status;
}

const double *ctrl_command(const Ctrl *c) { return c->u; }
int ctrl_pattern(const Ctrl *c) { return c->pattern; }
int ctrl_past_end(const Ctrl *c) { return c->past_end; }
int ctrl_status(const Ctrl *c) { return c->status; }
int ctrl_motors(const Ctrl *c) { return c->n_motors; }
int ctrl_kind(const Ctrl *c) { return c->kind; }
long ctrl_ticks(const Ctrl *c) { return c->tick; }
double ctrl_plant_step(const Ctrl *c) { return c->plant_step; }

/* The shortest of %.15g, %.16g, %.17g that reads back as x: 0.0002, not 0.00020000000000000001. */
static void shortest(double x, char *out, size_t n) {
    int p;
    for (p = 15; p <= 17; p++) {
        snprintf(out, n, "%.*g", p, x);
        if (strtod(out, NULL) == x) return;
    }
}

int ctrl_check_step(const Ctrl *c, double t, double h, char *msg, size_t msg_size) {
    double want = (double)c->tick * c->plant_step, tol = 1e-3 * c->plant_step;
    char a[32], b[32], d[32];
    shortest(c->plant_step, d, sizeof(d));
    if (!(fabs(h - c->plant_step) <= tol)) {
        shortest(h, a, sizeof(a));
        snprintf(msg, msg_size,
                 "communication step %s s refused: this controller was exported for steps of %s s (the plant's); "
                 "step it at that rate or export it again",
                 a, d);
        return -1;
    }
    if (!(fabs(t - want) <= tol)) {
        shortest(t, a, sizeof(a));
        shortest(want, b, sizeof(b));
        snprintf(msg, msg_size,
                 "communication point %s s refused: the controller is at %s s (%ld x %s s); a master must "
                 "not skip, repeat or rewind steps",
                 a, b, c->tick, d);
        return -1;
    }
    return 0;
}
