/*
 * FMI 2.0 Co-Simulation glue for every FMU of this project: the standard's 34 functions (common and
 * co-simulation) mapped onto the model interface (model.h). Nothing model-specific here.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmu_build.h" /* this build's defines (a test variant's), generated */
#include "model.h"

typedef struct {
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
} Fmi2Log;

static void fmi2_log_bridge(void *env, const char *name, Status status, const char *category, const char *msg) {
    Fmi2Log *l = (Fmi2Log *)env;
    if (l && l->logger) l->logger(l->env, name, (fmi2Status)status, category, msg);
}

typedef struct {
    Model *m;
    Fmi2Log log;
} Fmi2Component;

#define M (((Fmi2Component *)c)->m)
#define CHECK_C()                        \
    do {                                 \
        if (!c) return fmi2Error;        \
    } while (0)

static fmi2Status unsupported(fmi2Component c, const char *fn) {
    if (c) model_log(M, ST_ERROR, "%s is not supported by this FMU", fn);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    CHECK_C();
    model_set_logging(M, loggingOn ? 1 : 0);
    return fmi2OK;
}

/* file:///a/b%20c -> /a/b c (FMI 2.0 gives the resources as a URI, the model takes a native path) */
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
            char hex[3];
            hex[0] = p[1];
            hex[1] = p[2];
            hex[2] = 0;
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
    Fmi2Component *comp;
    char path[4096];
    const char *token = model_token();
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    if (!instanceName || !instanceName[0]) instanceName = model_default_name();
    if (fmuType != fmi2CoSimulation) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "this FMU supports Co-Simulation only");
        return NULL;
    }
    if (token && (!fmuGUID || strcmp(fmuGUID, token) != 0)) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "GUID mismatch: the modelDescription.xml does not belong to this binary");
        return NULL;
    }
    comp = (Fmi2Component *)calloc(1, sizeof(Fmi2Component));
    if (!comp) return NULL;
    comp->log.logger = functions->logger;
    comp->log.env = functions->componentEnvironment;
    if (fmuResourceLocation) uri_to_path(fmuResourceLocation, path, sizeof(path));
    comp->m = model_new(instanceName, fmuResourceLocation ? path : NULL, fmi2_log_bridge, &comp->log,
                        loggingOn ? 1 : 0);
    if (!comp->m) {
        free(comp);
        return NULL;
    }
    return comp;
}

void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    model_free(M);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    CHECK_C();
    return (fmi2Status)model_setup(M, startTime);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { CHECK_C(); return (fmi2Status)model_enter_init(M); }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { CHECK_C(); return (fmi2Status)model_exit_init(M); }
fmi2Status fmi2Terminate(fmi2Component c) { CHECK_C(); return (fmi2Status)model_terminate(M); }
fmi2Status fmi2Reset(fmi2Component c) { CHECK_C(); model_reset(M); return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    CHECK_C();
    return (fmi2Status)model_get_float64(M, vr, nvr, value);
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    CHECK_C();
    return (fmi2Status)model_get_int(M, vr, nvr, value);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    CHECK_C();
    return (fmi2Status)model_get_bool(M, vr, nvr, value);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)vr;
    (void)value;
    CHECK_C();
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2GetString (no String variables)");
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    CHECK_C();
    return (fmi2Status)model_set_float64(M, vr, nvr, value);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    CHECK_C();
    return (fmi2Status)model_set_int(M, vr, nvr, value);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    CHECK_C();
    return (fmi2Status)model_set_bool(M, vr, nvr, value);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)vr;
    (void)value;
    CHECK_C();
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2SetString (no String variables)");
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK_C();
    return (fmi2Status)model_save_state(M, FMUstate);
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    CHECK_C();
    return (fmi2Status)model_restore_state(M, FMUstate);
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK_C();
    model_free_state(FMUstate);
    return fmi2OK;
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate;
    CHECK_C();
    *size = model_state_size(M);
    return fmi2OK;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    CHECK_C();
    return (fmi2Status)model_serialize_state(M, FMUstate, (unsigned char *)serializedState, size);
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    CHECK_C();
    return (fmi2Status)model_deserialize_state(M, (const unsigned char *)serializedState, size, FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_C();
    return (fmi2Status)model_do_step(M, currentCommunicationPoint, communicationStepSize);
}
fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep (doStep is synchronous)"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetStatus");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK_C();
    if (s == fmi2LastSuccessfulTime) {
        *value = model_time(M);
        return fmi2OK;
    }
    return unsupported(c, "fmi2GetRealStatus for this status kind");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetIntegerStatus");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetBooleanStatus");
}
#ifndef SCARA_OMIT_EXPORT
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetStringStatus");
}
#endif
