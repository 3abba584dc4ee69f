/*
 * FMI 3.0 Co-Simulation glue: the functions the plant serves, mapped onto the
 * version-neutral instance. The other functions of the standard are in the
 * generated fmi3Unsupported.c. Value reference 0 is the independent time.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmi3Glue.h"
#include "instance.h"
#include "scara_vars.h"

typedef struct {
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
} Fmi3Log;

typedef struct {
    ScaraInstance *inst;
    Fmi3Log log;
} Fmi3Component;

#define INST (((Fmi3Component *)instance)->inst)
#define CHECK() do { if (!instance) return fmi3Error; } while (0)

static void fmi3_log_bridge(void *env, const char *name, Status status, const char *category, const char *msg) {
    Fmi3Log *l = (Fmi3Log *)env;
    (void)name;
    if (l && l->log) l->log(l->env, (fmi3Status)status, category, msg);
}

fmi3Status fmi3_unsupported(fmi3Instance instance, const char *fn) {
    if (instance) instance_log(INST, ST_ERROR, "%s is not supported by this FMU", fn);
    return fmi3Error;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    (void)nCategories;
    (void)categories;
    CHECK();
    INST->logging_on = loggingOn ? 1 : 0;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "this FMU supports Co-Simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "this FMU supports Co-Simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    Fmi3Component *comp;
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    if (!instanceName || !instanceName[0]) instanceName = "SCARA";
    if (eventModeUsed) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "event mode is not supported");
        return NULL;
    }
    if (!instantiationToken || strcmp(instantiationToken, SCARA_GUID) != 0) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "instantiation token mismatch: the modelDescription.xml does not belong to this binary");
        return NULL;
    }
    comp = (Fmi3Component *)calloc(1, sizeof(Fmi3Component));
    if (!comp) return NULL;
    comp->log.log = logMessage;
    comp->log.env = instanceEnvironment;
    comp->inst = instance_new(instanceName, fmi3_log_bridge, &comp->log, loggingOn ? 1 : 0);
    if (!comp->inst) {
        free(comp);
        return NULL;
    }
    return comp;
}

void fmi3FreeInstance(fmi3Instance instance) {
    if (!instance) return;
    instance_free(INST);
    free(instance);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    CHECK();
    INST->d.time = startTime;
    return (fmi3Status)instance_enter_init(INST);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) { CHECK(); return (fmi3Status)instance_exit_init(INST); }
fmi3Status fmi3Terminate(fmi3Instance instance) { CHECK(); return (fmi3Status)instance_terminate(INST); }
fmi3Status fmi3Reset(fmi3Instance instance) { CHECK(); instance_reset(INST); return fmi3OK; }

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
    size_t i;
    CHECK();
    if (nValues != nValueReferences) return fmi3_unsupported(instance, "fmi3GetFloat64 with arrays");
    for (i = 0; i < nValueReferences; i++) {
        Status st;
        if (valueReferences[i] == 0) {
            values[i] = INST->d.time;
            continue;
        }
        st = instance_get_real(INST, &valueReferences[i], 1, &values[i]);
        if (st != ST_OK) return (fmi3Status)st;
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues) {
    CHECK();
    if (nValues != nValueReferences) return fmi3_unsupported(instance, "fmi3SetFloat64 with arrays");
    return (fmi3Status)instance_set_real(INST, valueReferences, nValueReferences, values);
}

/* Enumerations are Int64 in FMI 3.0. */
fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Int64 values[], size_t nValues) {
    size_t i;
    CHECK();
    if (nValues != nValueReferences) return fmi3_unsupported(instance, "fmi3GetInt64 with arrays");
    for (i = 0; i < nValueReferences; i++) {
        int v;
        Status st = instance_get_int(INST, &valueReferences[i], 1, &v);
        if (st != ST_OK) return (fmi3Status)st;
        values[i] = v;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Int64 values[], size_t nValues) {
    size_t i;
    CHECK();
    if (nValues != nValueReferences) return fmi3_unsupported(instance, "fmi3SetInt64 with arrays");
    for (i = 0; i < nValueReferences; i++) {
        int v = (int)values[i];
        Status st = instance_set_int(INST, &valueReferences[i], 1, &v);
        if (st != ST_OK) return (fmi3Status)st;
    }
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Status st;
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK();
    st = instance_do_step(INST, currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = INST->d.time;
    return (fmi3Status)st;
}

/* FMU state: see instance_save_state (an exact copy of the instance data). */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK();
    return (fmi3Status)instance_save_state(INST, FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    CHECK();
    return (fmi3Status)instance_restore_state(INST, FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK();
    instance_free_state(FMUState);
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    (void)FMUState;
    CHECK();
    *size = instance_state_size();
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    CHECK();
    return (fmi3Status)instance_serialize_state(FMUState, (unsigned char *)serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    CHECK();
    return (fmi3Status)instance_deserialize_state(INST, (const unsigned char *)serializedState, size, FMUState);
}
