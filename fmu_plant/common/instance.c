#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "instance.h"
#include "plant_vars.h"

#if defined(SCARA_CRASH_KIND) || defined(SCARA_CRASH_INSTANTIATE)
/* Test variants that stand for vendor binaries that crash or hang (cosim's isolation tests).
   The NULL is read through a volatile pointer so that the compiler emits a real store
   (SIGSEGV) rather than a trap instruction. */
static void crash_now(int kind) {
    volatile int *volatile p = NULL;
    volatile unsigned long spin = 0;
    switch (kind) {
    case 1: *p = 1; break;
    case 2: abort();
    case 3: for (;;) spin++;
    case 4: exit(3);
    default: break;
    }
}
#endif

const char *model_token(void) { return PLANT_GUID; }
const char *model_default_name(void) { return PLANT_NAME; }

void model_set_logging(Model *inst, int on) { inst->logging_on = on; }
double model_time(const Model *inst) { return inst->d.time; }

Status model_setup(Model *inst, double start_time) {
    inst->d.time = start_time;
    return ST_OK;
}

void model_log(Model *inst, Status status, const char *fmt, ...) {
    char buf[512];
    va_list ap;
    if (!inst->log) return;
    if (!inst->logging_on && status == ST_OK) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    /* The importer may treat the message as a printf format: no '%' in it. */
    {
        char *c;
        for (c = buf; *c; c++)
            if (*c == '%') *c = ' ';
    }
    inst->log(inst->log_env, inst->name, status,
              status >= ST_ERROR ? "logStatusError" : (status == ST_WARNING ? "logStatusWarning" : "logAll"),
              buf);
}

static void set_defaults(PlantData *d) {
    memset(d, 0, sizeof *d);
    plant_default_params(&d->p);
    plant_vars_default_state(d->st.x);
    d->mode = MODE_INSTANTIATED;
}

Model *model_new(const char *name, const char *resources, LogFn log, void *log_env, int logging_on) {
    Model *inst;
    (void)resources;
#ifdef SCARA_CRASH_INSTANTIATE
    crash_now(1);
#endif
    inst = (Model *)calloc(1, sizeof(Model));
    if (!inst) return NULL;
    strncpy(inst->name, name ? name : PLANT_NAME, sizeof inst->name - 1);
    inst->log = log;
    inst->log_env = log_env;
    inst->logging_on = logging_on;
    set_defaults(&inst->d);
    return inst;
}

void model_free(Model *inst) { free(inst); }

void model_reset(Model *inst) { set_defaults(&inst->d); }

static void update_outputs(PlantData *d) { plant_outputs(&d->p, &d->st, d->out); }

Status model_enter_init(Model *inst) {
    if (inst->d.mode != MODE_INSTANTIATED) {
        model_log(inst, ST_ERROR, "enterInitializationMode: called in the wrong state");
        return ST_ERROR;
    }
    inst->d.mode = MODE_INIT;
    return ST_OK;
}

/* Parameters that would make the equations meaningless are refused here, once, rather than producing NaN
 * somewhere in the first step. */
Status model_exit_init(Model *inst) {
    const char *err;
    if (inst->d.mode != MODE_INIT) {
        model_log(inst, ST_ERROR, "exitInitializationMode: called in the wrong state");
        return ST_ERROR;
    }
    err = plant_check(&inst->d.p);
    if (!err) err = plant_prepare(&inst->d.p, &inst->d.in);
    if (err) {
        model_log(inst, ST_ERROR, "invalid parameters: %s", err);
        inst->d.mode = MODE_FAILED;
        return ST_ERROR;
    }
    plant_init_modes(&inst->d.p, &inst->d.st);
    plant_saturate(&inst->d.p, inst->d.u_in, inst->d.u);
    update_outputs(&inst->d);
    inst->d.mode = MODE_STEP;
    return ST_OK;
}

Status model_terminate(Model *inst) {
    inst->d.mode = MODE_TERMINATED;
    return ST_OK;
}

static int settable(const PlantData *d, VarKind kind) {
    switch (kind) {
    case VK_INPUT: return d->mode != MODE_TERMINATED && d->mode != MODE_FAILED;
    case VK_PARAMETER:
    case VK_STATE: return d->mode == MODE_INSTANTIATED || d->mode == MODE_INIT;
    default: return 0;
    }
}

Status model_set_float64(Model *inst, const unsigned *vr, size_t n, const double *value) {
    size_t i;
    int input_set = 0;
    for (i = 0; i < n; i++) {
        VarKind kind = plant_vars_kind(vr[i]);
        if (!settable(&inst->d, kind)) {
            model_log(inst, ST_ERROR, "setReal: value reference %u is not a settable Real here", vr[i]);
            return ST_ERROR;
        }
        if (!isfinite(value[i])) {
            model_log(inst, ST_ERROR, "setReal: non-finite value for value reference %u", vr[i]);
            return ST_ERROR;
        }
        if (plant_vars_set_real(&inst->d, vr[i], value[i]) != 0) {
            model_log(inst, ST_ERROR, "setReal: value reference %u is not a Real", vr[i]);
            return ST_ERROR;
        }
        if (kind == VK_INPUT) input_set = 1;
        if (kind == VK_STATE) update_outputs(&inst->d);
    }
    if (input_set && plant_saturate(&inst->d.p, inst->d.u_in, inst->d.u) && !inst->d.saturation_logged) {
        char which[256];
        size_t n = 0;
        int k;
        which[0] = 0;
        for (k = 0; k < PLANT_NU && n + 48 < sizeof which; k++)
            if (inst->d.u[k] != inst->d.u_in[k])
                n += (size_t)snprintf(which + n, sizeof which - n, "%su%d = %g V", n ? ", " : "", k + 1, inst->d.u_in[k]);
        model_log(inst, ST_WARNING, "input %s saturated to the amplifier limits [%g, %g] V (reported once)", which,
                  inst->d.p.u_m, inst->d.p.u_M);
        inst->d.saturation_logged = 1;
    }
    return ST_OK;
}

Status model_get_float64(Model *inst, const unsigned *vr, size_t n, double *value) {
    size_t i;
    for (i = 0; i < n; i++) {
        if (plant_vars_get_real(&inst->d, vr[i], &value[i]) != 0) {
            model_log(inst, ST_ERROR, "getReal: unknown value reference %u", vr[i]);
            return ST_ERROR;
        }
    }
    return ST_OK;
}

Status model_set_int(Model *inst, const unsigned *vr, size_t n, const int *value) {
    size_t i;
    for (i = 0; i < n; i++) {
        int *ref = plant_vars_int(&inst->d, vr[i]);
        if (!ref || !settable(&inst->d, plant_vars_kind(vr[i]))) {
            model_log(inst, ST_ERROR, "setInteger: value reference %u is not a settable Integer here", vr[i]);
            return ST_ERROR;
        }
        *ref = value[i];
    }
    return ST_OK;
}

Status model_get_int(Model *inst, const unsigned *vr, size_t n, int *value) {
    size_t i;
    for (i = 0; i < n; i++) {
        const int *ref = plant_vars_int(&inst->d, vr[i]);
        if (!ref) {
            model_log(inst, ST_ERROR, "getInteger: unknown value reference %u", vr[i]);
            return ST_ERROR;
        }
        value[i] = *ref;
    }
    return ST_OK;
}

Status model_do_step(Model *inst, double t, double h) {
    long n_sub;
    PlantData *d = &inst->d;
    if (d->mode != MODE_STEP) {
        model_log(inst, ST_ERROR, "doStep: called in the wrong state (not initialized, terminated or failed)");
        return ST_ERROR;
    }
    if (!(h >= 0.0) || !isfinite(h) || !isfinite(t)) {
        model_log(inst, ST_ERROR, "doStep: communication step %g s at t = %g s is negative or not finite", h, t);
        return ST_ERROR;
    }
#ifdef SCARA_CRASH_KIND
    if (t + h > SCARA_CRASH_TIME + 1e-12) crash_now(SCARA_CRASH_KIND);
#endif
#ifdef SCARA_FAULT_TIME
#ifndef SCARA_FAULT_STATUS
#define SCARA_FAULT_STATUS ST_ERROR
#endif
    if (t + h > SCARA_FAULT_TIME + 1e-12) {
        model_log(inst, SCARA_FAULT_STATUS, "doStep: injected fault at t = %g s (fault test variant)", t);
        if (SCARA_FAULT_STATUS != ST_DISCARD) d->mode = MODE_FAILED;
        return SCARA_FAULT_STATUS;
    }
#endif
    n_sub = plant_substeps(&d->p, h);
    if (n_sub < 0) {
        model_log(inst, ST_ERROR,
                     "doStep: communication step %g s is not a whole number of sub-steps of %g s", h,
                     d->p.sub_step);
        return ST_ERROR;
    }
    if (plant_advance(&d->p, &d->in, &d->st, d->u, n_sub) != 0) {
        model_log(inst, ST_ERROR, "doStep: state became non-finite at t = %g s", t);
        d->mode = MODE_FAILED;
        return ST_ERROR;
    }
    d->time = t + h;
    update_outputs(d);
    return ST_OK;
}

Status model_save_state(Model *inst, void **state) {
    if (!state) return ST_ERROR;
    if (!*state) {
        *state = malloc(sizeof(PlantData));
        if (!*state) return ST_ERROR;
    }
    memcpy(*state, &inst->d, sizeof(PlantData));
    return ST_OK;
}

Status model_restore_state(Model *inst, const void *state) {
    if (!state) return ST_ERROR;
    memcpy(&inst->d, state, sizeof(PlantData));
    return ST_OK;
}

void model_free_state(void **state) {
    if (state && *state) {
        free(*state);
        *state = NULL;
    }
}

size_t model_state_size(const Model *inst) {
    (void)inst;
    return sizeof(PlantData);
}

Status model_serialize_state(Model *inst, const void *state, unsigned char *bytes, size_t size) {
    (void)inst;
    if (!state || size < sizeof(PlantData)) return ST_ERROR;
    memcpy(bytes, state, sizeof(PlantData));
    return ST_OK;
}

Status model_deserialize_state(Model *inst, const unsigned char *bytes, size_t size, void **state) {
    if (size != sizeof(PlantData)) {
        model_log(inst, ST_ERROR, "deserialize FMU state: %lu bytes, expected %lu", (unsigned long)size,
                     (unsigned long)sizeof(PlantData));
        return ST_ERROR;
    }
    if (!*state) {
        *state = malloc(sizeof(PlantData));
        if (!*state) return ST_ERROR;
    }
    memcpy(*state, bytes, sizeof(PlantData));
    return ST_OK;
}

static Status no_booleans(Model *inst, size_t n, const char *fn) {
    if (n == 0) return ST_OK;
    model_log(inst, ST_ERROR, "%s: this FMU has no Boolean variables", fn);
    return ST_ERROR;
}

Status model_get_bool(Model *inst, const unsigned *vr, size_t n, int *value) {
    (void)vr;
    (void)value;
    return no_booleans(inst, n, "getBoolean");
}

Status model_set_bool(Model *inst, const unsigned *vr, size_t n, const int *value) {
    (void)vr;
    (void)value;
    return no_booleans(inst, n, "setBoolean");
}
