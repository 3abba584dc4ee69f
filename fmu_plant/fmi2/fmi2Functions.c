/*
 * FMI 2.0 Co-Simulation glue: maps the standard's 34 functions (common +
 * co-simulation) onto the version-neutral instance. Nothing model-specific
 * here except through instance.h and the generated scara_vars.h.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "instance.h"
#include "scara_vars.h"

typedef struct {
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
} Fmi2Log;

static void fmi2_log_bridge(void *env, const char *name, Status status, const char *category, const char *msg) {
    Fmi2Log *l = (Fmi2Log *)env;
    if (l && l->logger) l->logger(l->env, name, (fmi2Status)status, category, msg);
}

typedef struct {
    ScaraInstance *inst;
    Fmi2Log log;
} Fmi2Component;

#define COMP ((Fmi2Component *)c)
#define INST (COMP->inst)
#define CHECK_C() do { if (!c) return fmi2Error; } while (0)

static fmi2Status unsupported(fmi2Component c, const char *fn) {
    if (c) instance_log(INST, ST_ERROR, "%s is not supported by this FMU", fn);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    CHECK_C();
    INST->logging_on = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Fmi2Component *comp;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions || !functions->logger) return NULL;
    if (!instanceName || !instanceName[0]) instanceName = "SCARA";
    if (fmuType != fmi2CoSimulation) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "this FMU supports Co-Simulation only");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, SCARA_GUID) != 0) {
        functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                          "GUID mismatch: the modelDescription.xml does not belong to this binary");
        return NULL;
    }
    comp = (Fmi2Component *)calloc(1, sizeof(Fmi2Component));
    if (!comp) return NULL;
    comp->log.logger = functions->logger;
    comp->log.env = functions->componentEnvironment;
    comp->inst = instance_new(instanceName, fmi2_log_bridge, &comp->log, loggingOn ? 1 : 0);
    if (!comp->inst) {
        free(comp);
        return NULL;
    }
    return comp;
}

void fmi2FreeInstance(fmi2Component c) {
    if (!c) return;
    instance_free(INST);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    CHECK_C();
    INST->d.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { CHECK_C(); return (fmi2Status)instance_enter_init(INST); }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { CHECK_C(); return (fmi2Status)instance_exit_init(INST); }
fmi2Status fmi2Terminate(fmi2Component c) { CHECK_C(); return (fmi2Status)instance_terminate(INST); }
fmi2Status fmi2Reset(fmi2Component c) { CHECK_C(); instance_reset(INST); return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    CHECK_C();
    return (fmi2Status)instance_get_real(INST, vr, nvr, value);
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    CHECK_C();
    return (fmi2Status)instance_get_int(INST, vr, nvr, value);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    (void)vr; (void)value;
    CHECK_C();
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2GetBoolean (no Boolean variables)");
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)vr; (void)value;
    CHECK_C();
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2GetString (no String variables)");
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    CHECK_C();
    return (fmi2Status)instance_set_real(INST, vr, nvr, value);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    CHECK_C();
    return (fmi2Status)instance_set_int(INST, vr, nvr, value);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    (void)vr; (void)value;
    CHECK_C();
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2SetBoolean (no Boolean variables)");
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)vr; (void)value;
    CHECK_C();
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2SetString (no String variables)");
}

/* FMU state: see instance_save_state (an exact copy of the instance data). */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK_C();
    return (fmi2Status)instance_save_state(INST, FMUstate);
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    CHECK_C();
    return (fmi2Status)instance_restore_state(INST, FMUstate);
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK_C();
    instance_free_state(FMUstate);
    return fmi2OK;
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate;
    CHECK_C();
    *size = instance_state_size();
    return fmi2OK;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    CHECK_C();
    return (fmi2Status)instance_serialize_state(FMUstate, (unsigned char *)serializedState, size);
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    CHECK_C();
    return (fmi2Status)instance_deserialize_state(INST, (const unsigned char *)serializedState, size, FMUstate);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_C();
    return (fmi2Status)instance_do_step(INST, currentCommunicationPoint, communicationStepSize);
}
fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep (doStep is synchronous)"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s; (void)value;
    return unsupported(c, "fmi2GetStatus");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK_C();
    if (s == fmi2LastSuccessfulTime) {
        *value = INST->d.time;
        return fmi2OK;
    }
    return unsupported(c, "fmi2GetRealStatus for this status kind");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s; (void)value;
    return unsupported(c, "fmi2GetIntegerStatus");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)s; (void)value;
    return unsupported(c, "fmi2GetBooleanStatus");
}
#ifndef SCARA_OMIT_EXPORT
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s; (void)value;
    return unsupported(c, "fmi2GetStringStatus");
}
#endif
