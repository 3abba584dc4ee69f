/*
 * The exported controller behind the model interface (fmu_plant/common/model.h), so that the project's generic
 * FMI glue serves it as it serves the plant. The controller itself is ctrl.h; the value references are the
 * ranges of the generated ctrl_vars.h (controller/fmi_table.py). The communication step is the plant's: every
 * step latches the encoders, the controller computes at its own rate and holds the command between.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctrl.h"
#include "ctrl_vars.h"
#include "model.h"

typedef enum { M_INSTANTIATED, M_INIT, M_STEP, M_TERMINATED } Mode;

struct Model {
    Ctrl *ctrl;
    LogFn log;
    void *log_env;
    char name[128];
    int logging_on, use_angles;
    int counts[CTRL_MOTORS];
    double angles[CTRL_MOTORS];
    Mode mode;
};

const char *model_token(void) { return NULL; } /* the data file is the controller's identity: no GUID in the binary */
const char *model_default_name(void) { return "controller"; }

void model_log(Model *m, Status status, const char *fmt, ...) {
    char buf[512], *c;
    va_list ap;
    if (!m || !m->log || (!m->logging_on && status < ST_WARNING)) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    for (c = buf; *c; c++) /* the importer may format the message again */
        if (*c == '%') *c = ' ';
    m->log(m->log_env, m->name, status, status >= ST_ERROR ? "logStatusError" : "logAll", buf);
}

static Status fail(Model *m, const char *msg) {
    model_log(m, ST_ERROR, "%s", msg);
    return ST_ERROR;
}

Model *model_new(const char *name, const char *resources, LogFn log, void *log_env, int logging_on) {
    Model *m;
    char path[4096], err[512];
    size_t n;
    if (!resources) {
        if (log) log(log_env, name, ST_ERROR, "logStatusError", "this FMU needs its resources (controller.bin)");
        return NULL;
    }
    snprintf(path, sizeof(path) - 32, "%s", resources);
    n = strlen(path);
    if (n > 0 && path[n - 1] != '/' && path[n - 1] != '\\') strcat(path, "/");
    strcat(path, "controller.bin");
    m = (Model *)calloc(1, sizeof(Model));
    if (!m) return NULL;
    m->log = log;
    m->log_env = log_env;
    m->logging_on = logging_on;
    snprintf(m->name, sizeof(m->name), "%s", name ? name : "controller");
    m->ctrl = ctrl_open(path, err, sizeof(err));
    if (!m->ctrl || ctrl_motors(m->ctrl) != CTRL_MOTORS) {
        if (log) log(log_env, m->name, ST_ERROR, "logStatusError", m->ctrl ? "controller data: wrong motor count" : err);
        ctrl_close(m->ctrl);
        free(m);
        return NULL;
    }
    m->mode = M_INSTANTIATED;
    return m;
}

void model_free(Model *m) {
    if (!m) return;
    ctrl_close(m->ctrl);
    free(m);
}

void model_set_logging(Model *m, int on) { m->logging_on = on; }

double model_time(const Model *m) { return (double)ctrl_ticks(m->ctrl) * ctrl_plant_step(m->ctrl); }

Status model_setup(Model *m, double start_time) {
    return start_time != 0.0 ? fail(m, "the controller starts at t = 0 (its reference does)") : ST_OK;
}

Status model_enter_init(Model *m) {
    m->mode = M_INIT;
    return ST_OK;
}

Status model_exit_init(Model *m) {
    m->mode = M_STEP;
    return ST_OK;
}

Status model_terminate(Model *m) {
    m->mode = M_TERMINATED;
    return ST_OK;
}

void model_reset(Model *m) {
    ctrl_reset(m->ctrl);
    memset(m->counts, 0, sizeof(m->counts));
    memset(m->angles, 0, sizeof(m->angles));
    m->use_angles = 0;
    m->mode = M_INSTANTIATED;
}

/* vr in [base, base + count): its index, else -1 */
static int in_range(unsigned vr, unsigned base, int count) {
    return (vr >= base && vr < base + (unsigned)count) ? (int)(vr - base) : -1;
}

Status model_get_float64(Model *m, const unsigned *vr, size_t n, double *value) {
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        if ((k = in_range(vr[i], CTRL_VR_U, CTRL_MOTORS)) >= 0) {
            value[i] = ctrl_command(m->ctrl)[k];
        } else if ((k = in_range(vr[i], CTRL_VR_THETA_M, CTRL_MOTORS)) >= 0) {
            value[i] = m->angles[k];
        } else if ((k = in_range(vr[i], CTRL_VR_NOISE, CTRL_N_NOISE)) >= 0) {
            value[i] = ctrl_noise(m->ctrl, k);
        } else if (vr[i] >= CTRL_VR_INFO) {
            char key[32];
            snprintf(key, sizeof(key), "info%u", (unsigned)(vr[i] - CTRL_VR_INFO));
            value[i] = ctrl_scalar(m->ctrl, key, 0.0);
        } else {
            model_log(m, ST_ERROR, "getReal: unknown value reference %u", vr[i]);
            return ST_ERROR;
        }
    }
    return ST_OK;
}

Status model_set_float64(Model *m, const unsigned *vr, size_t n, const double *value) {
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        if ((k = in_range(vr[i], CTRL_VR_THETA_M, CTRL_MOTORS)) >= 0) {
            m->angles[k] = value[i];
        } else if ((k = in_range(vr[i], CTRL_VR_NOISE, CTRL_N_NOISE)) >= 0) {
            if (ctrl_set_noise(m->ctrl, k, value[i]) != 0)
                return fail(m, "setReal: a noise level out of range (> 0; r_scale 1 with interval codes)");
        } else {
            return fail(m, "setReal: only the motor angles and the noise levels can be set");
        }
    }
    return ST_OK;
}

Status model_get_int(Model *m, const unsigned *vr, size_t n, int *value) {
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        if ((k = in_range(vr[i], CTRL_VR_COUNT, CTRL_MOTORS)) >= 0) {
            value[i] = m->counts[k];
        } else if (vr[i] == CTRL_VR_PATTERN) {
            value[i] = ctrl_pattern(m->ctrl);
        } else if (vr[i] == CTRL_VR_STATUS) {
            value[i] = ctrl_status(m->ctrl);
        } else {
            model_log(m, ST_ERROR, "getInteger: unknown value reference %u", vr[i]);
            return ST_ERROR;
        }
    }
    return ST_OK;
}

Status model_set_int(Model *m, const unsigned *vr, size_t n, const int *value) {
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        if ((k = in_range(vr[i], CTRL_VR_COUNT, CTRL_MOTORS)) < 0) return fail(m, "setInteger: only the counts can be set");
        m->counts[k] = value[i];
    }
    return ST_OK;
}

Status model_get_bool(Model *m, const unsigned *vr, size_t n, int *value) {
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] == CTRL_VR_USE_ANGLES) {
            value[i] = m->use_angles;
        } else if (vr[i] == CTRL_VR_PAST_END) {
            value[i] = ctrl_past_end(m->ctrl);
        } else {
            model_log(m, ST_ERROR, "getBoolean: unknown value reference %u", vr[i]);
            return ST_ERROR;
        }
    }
    return ST_OK;
}

Status model_set_bool(Model *m, const unsigned *vr, size_t n, const int *value) {
    size_t i;
    for (i = 0; i < n; i++) {
        if (vr[i] != CTRL_VR_USE_ANGLES) return fail(m, "setBoolean: only use_angles can be set");
        if (m->mode == M_STEP) return fail(m, "use_angles is fixed after initialisation");
        m->use_angles = value[i] ? 1 : 0;
    }
    return ST_OK;
}

Status model_do_step(Model *m, double t, double h) {
    char msg[512];
    if (m->mode != M_STEP) return fail(m, "doStep outside step mode");
    /* one call is one plant step of the exported size: any other step would run the controller at a wrong
     * rate, silently; refuse it and leave the state as it was */
    if (ctrl_check_step(m->ctrl, t, h, msg, sizeof(msg)) != 0) return fail(m, msg);
    ctrl_step(m->ctrl, m->counts, m->use_angles ? m->angles : NULL);
    return ST_OK;
}

/* No FMU state: the controller's workspaces hold pointers into its data. */
static Status no_state(Model *m) { return fail(m, "FMU state (get, set, serialise) is not supported by this FMU"); }
Status model_save_state(Model *m, void **state) {
    (void)state;
    return no_state(m);
}
Status model_restore_state(Model *m, const void *state) {
    (void)state;
    return no_state(m);
}
void model_free_state(void **state) { (void)state; }
size_t model_state_size(const Model *m) {
    (void)m;
    return 0;
}
Status model_serialize_state(Model *m, const void *state, unsigned char *bytes, size_t size) {
    (void)state;
    (void)bytes;
    (void)size;
    return no_state(m);
}
Status model_deserialize_state(Model *m, const unsigned char *bytes, size_t size, void **state) {
    (void)bytes;
    (void)size;
    (void)state;
    return no_state(m);
}
