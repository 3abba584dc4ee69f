/*
 * FMI 2.0 Co-Simulation glue of the exported controller: maps the standard's functions onto ctrl.h. The
 * communication step is the plant's: every doStep latches the encoders; the controller computes at its own
 * rate and holds the command between.
 *
 * Value references: Real 1-2 the commands u1, u2 [V] (outputs), 3-4 the motor angles theta_m1, theta_m2
 * [rad] (inputs, read when use_angles); Integer 10-11 the encoder counts count1, count2 (inputs), 12 served
 * (output: the motor the amplifier serves, 1 or 2; 0 without sharing), 13 status (output: 0 optimal, 1 and
 * 2 fallbacks, 3 solver failed, -1 estimator failed); Boolean 20 use_angles (parameter), 21 past_end
 * (output: past the precomputed reference, the final pose held); Real 100 + i the exported settings
 * (calculated parameters, the i-th entry of the data file's info.values); Real 30-33 the UKF's noise levels
 * process_std, arm_process_std, disturbance_std, r_scale (tunable parameters, kind MPC).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctrl.h"
#include "fmi2Functions.h"

#define MAX_MOTORS 2

typedef enum { M_INSTANTIATED, M_INIT, M_STEP, M_TERMINATED, M_ERROR } Mode;

typedef struct {
    Ctrl *ctrl;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    char name[128];
    int logging_on, use_angles;
    int counts[MAX_MOTORS];
    double angles[MAX_MOTORS];
    const double *info;
    int n_info;
    Mode mode;
} Comp;

#define C ((Comp *)c)

static void logf_(Comp *c, fmi2Status st, const char *category, const char *msg) {
    if (c && c->logger && (c->logging_on || st >= fmi2Warning)) c->logger(c->env, c->name, st, category, msg);
}

static fmi2Status fail(fmi2Component c, const char *msg) {
    logf_(C, fmi2Error, "logStatusError", msg);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

/* file:///a/b%20c -> /a/b c */
static void uri_to_path(const char *uri, char *out, size_t n) {
    size_t k = 0;
    const char *p = uri;
    if (strncmp(p, "file://", 7) == 0) {
        p += 7;
        if (strncmp(p, "localhost/", 10) == 0) p += 9;
    } else if (strncmp(p, "file:", 5) == 0) {
        p += 5;
    }
    while (*p && k + 1 < n) {
        if (p[0] == '%' && p[1] && p[2]) {
            char hex[3] = {p[1], p[2], 0};
            out[k++] = (char)strtol(hex, NULL, 16);
            p += 3;
        } else {
            out[k++] = *p++;
        }
    }
    out[k] = 0;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Comp *c;
    char path[4096], err[512];
    (void)fmuGUID;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    if (!instanceName || !instanceName[0]) instanceName = "controller";
    if (fmuType != fmi2CoSimulation || !fmuResourceLocation) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "this FMU supports Co-Simulation only, with its resources");
        return NULL;
    }
    c = (Comp *)calloc(1, sizeof(Comp));
    if (!c) return NULL;
    c->logger = functions->logger;
    c->env = functions->componentEnvironment;
    c->logging_on = loggingOn ? 1 : 0;
    snprintf(c->name, sizeof(c->name), "%s", instanceName);
    uri_to_path(fmuResourceLocation, path, sizeof(path) - 32);
    strcat(path, "/controller.bin");
    c->ctrl = ctrl_open(path, err, sizeof(err));
    if (!c->ctrl) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError", err);
        free(c);
        return NULL;
    }
    c->mode = M_INSTANTIATED;
    return c;
}

void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    ctrl_close(C->ctrl);
    free(c);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n, const fmi2String cat[]) {
    (void)n;
    (void)cat;
    if (!c) return fmi2Error;
    C->logging_on = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start, fmi2Boolean stopDef,
                               fmi2Real stop) {
    (void)tolDef;
    (void)tol;
    (void)stopDef;
    (void)stop;
    if (!c) return fmi2Error;
    if (start != 0.0) return fail(c, "the controller starts at t = 0 (its reference does)");
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    if (!c) return fmi2Error;
    C->mode = M_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    if (!c) return fmi2Error;
    C->mode = M_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    if (!c) return fmi2Error;
    C->mode = M_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    if (!c) return fmi2Error;
    ctrl_reset(C->ctrl);
    memset(C->counts, 0, sizeof(C->counts));
    memset(C->angles, 0, sizeof(C->angles));
    C->use_angles = 0;
    C->mode = M_INSTANTIATED;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    size_t i;
    if (!c) return fmi2Error;
    for (i = 0; i < n; i++) {
        unsigned r = vr[i];
        if (r == 1 || r == 2) {
            value[i] = ctrl_command(C->ctrl)[r - 1];
        } else if (r == 3 || r == 4) {
            value[i] = C->angles[r - 3];
        } else if (r >= 30 && r <= 33) {
            value[i] = ctrl_noise(C->ctrl, (int)r - 30);
        } else if (r >= 100) {
            char key[32];
            snprintf(key, sizeof(key), "info%u", r - 100);
            value[i] = ctrl_scalar(C->ctrl, key, 0.0);
        } else {
            return fail(c, "fmi2GetReal: unknown value reference");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    size_t i;
    if (!c) return fmi2Error;
    for (i = 0; i < n; i++) {
        if (vr[i] == 10 || vr[i] == 11) {
            value[i] = C->counts[vr[i] - 10];
        } else if (vr[i] == 12) {
            value[i] = ctrl_pattern(C->ctrl);
        } else if (vr[i] == 13) {
            value[i] = ctrl_status(C->ctrl);
        } else {
            return fail(c, "fmi2GetInteger: unknown value reference");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    size_t i;
    if (!c) return fmi2Error;
    for (i = 0; i < n; i++) {
        if (vr[i] == 20) {
            value[i] = C->use_angles;
        } else if (vr[i] == 21) {
            value[i] = ctrl_past_end(C->ctrl);
        } else {
            return fail(c, "fmi2GetBoolean: unknown value reference");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    (void)vr;
    (void)value;
    return n == 0 ? fmi2OK : fail(c, "fmi2GetString: this FMU has no String variables");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    size_t i;
    if (!c) return fmi2Error;
    for (i = 0; i < n; i++) {
        if (vr[i] == 3 || vr[i] == 4) {
            C->angles[vr[i] - 3] = value[i];
        } else if (vr[i] >= 30 && vr[i] <= 33) {
            if (ctrl_set_noise(C->ctrl, (int)vr[i] - 30, value[i]) != 0)
                return fail(c, "fmi2SetReal: a noise level out of range (> 0; r_scale 1 with interval codes)");
        } else {
            return fail(c, "fmi2SetReal: only theta_m1, theta_m2 and the noise levels can be set");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    size_t i;
    if (!c) return fmi2Error;
    for (i = 0; i < n; i++) {
        if (vr[i] == 10 || vr[i] == 11) {
            C->counts[vr[i] - 10] = value[i];
        } else {
            return fail(c, "fmi2SetInteger: only count1, count2 can be set");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    size_t i;
    if (!c) return fmi2Error;
    for (i = 0; i < n; i++) {
        if (vr[i] != 20) return fail(c, "fmi2SetBoolean: only use_angles can be set");
        if (C->mode == M_STEP) return fail(c, "use_angles is fixed after initialisation");
        C->use_angles = value[i] ? 1 : 0;
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    (void)vr;
    (void)value;
    return n == 0 ? fmi2OK : fail(c, "fmi2SetString: this FMU has no String variables");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    char msg[512];
    (void)noSetPrior;
    if (!c) return fmi2Error;
    if (C->mode != M_STEP) return fail(c, "fmi2DoStep outside step mode");
    /* one call is one plant step of the exported size: any other step would run the controller at a wrong
     * rate, silently; refuse it and leave the state as it was */
    if (ctrl_check_step(C->ctrl, t, h, msg, sizeof(msg)) != 0) return fail(c, msg);
    ctrl_step(C->ctrl, C->counts, C->use_angles ? C->angles : NULL);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return fail(c, "fmi2CancelStep: steps complete at once"); }

static fmi2Status unsupported(fmi2Component c, const char *fn) {
    char msg[128];
    snprintf(msg, sizeof(msg), "%s is not supported by this FMU", fn);
    return fail(c, msg);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)s;
    return unsupported(c, "fmi2GetFMUstate");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) {
    (void)s;
    return unsupported(c, "fmi2SetFMUstate");
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)s;
    return unsupported(c, "fmi2FreeFMUstate");
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)s;
    (void)n;
    return unsupported(c, "fmi2SerializedFMUstateSize");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)s;
    (void)b;
    (void)n;
    return unsupported(c, "fmi2SerializeFMUstate");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    (void)b;
    (void)n;
    (void)s;
    return unsupported(c, "fmi2DeSerializeFMUstate");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) {
    (void)u;
    (void)nu;
    (void)z;
    (void)nz;
    (void)dv;
    (void)dz;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr;
    (void)n;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)n;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) {
    (void)k;
    (void)v;
    return unsupported(c, "fmi2GetStatus");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) {
    (void)k;
    (void)v;
    return unsupported(c, "fmi2GetRealStatus");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) {
    (void)k;
    (void)v;
    return unsupported(c, "fmi2GetIntegerStatus");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) {
    (void)k;
    (void)v;
    return unsupported(c, "fmi2GetBooleanStatus");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) {
    (void)k;
    (void)v;
    return unsupported(c, "fmi2GetStringStatus");
}
