/*
 * FMI 3.0 Co-Simulation glue for every FMU of this project: the functions they serve, mapped onto the model
 * interface (model.h); the others of the standard are in the generated fmi3Unsupported.c. Value reference 0 is
 * the independent time. Nothing model-specific here.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmi3Glue.h"
#include "fmu_build.h" /* this build's defines (a test variant's), generated */
#include "model.h"

typedef struct {
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
} Fmi3Log;

typedef struct {
    Model *m;
    Fmi3Log log;
} Fmi3Component;

#define M (((Fmi3Component *)instance)->m)
#define CHECK()                                \
    do {                                       \
        if (!instance) return fmi3Error;       \
    } while (0)
#define SAME_LENGTH(fn)                                                            \
    do {                                                                           \
        if (nValues != nValueReferences) return fmi3_unsupported(instance, fn " with arrays"); \
    } while (0)

static void fmi3_log_bridge(void *env, const char *name, Status status, const char *category, const char *msg) {
    Fmi3Log *l = (Fmi3Log *)env;
    (void)name;
    if (l && l->log) l->log(l->env, (fmi3Status)status, category, msg);
}

fmi3Status fmi3_unsupported(fmi3Instance instance, const char *fn) {
    if (instance) model_log(M, ST_ERROR, "%s is not supported by this FMU", fn);
    return fmi3Error;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    (void)nCategories;
    (void)categories;
    CHECK();
    model_set_logging(M, loggingOn ? 1 : 0);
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
    const char *token = model_token();
    (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    if (!instanceName || !instanceName[0]) instanceName = model_default_name();
    if (eventModeUsed) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "event mode is not supported");
        return NULL;
    }
    if (token && (!instantiationToken || strcmp(instantiationToken, token) != 0)) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "instantiation token mismatch: the modelDescription.xml does not belong to this binary");
        return NULL;
    }
    comp = (Fmi3Component *)calloc(1, sizeof(Fmi3Component));
    if (!comp) return NULL;
    comp->log.log = logMessage;
    comp->log.env = instanceEnvironment;
    /* FMI 3.0 gives the resources as a native path (ending in a separator) */
    comp->m = model_new(instanceName, resourcePath, fmi3_log_bridge, &comp->log, loggingOn ? 1 : 0);
    if (!comp->m) {
        free(comp);
        return NULL;
    }
    return comp;
}

void fmi3FreeInstance(fmi3Instance instance) {
    if (!instance) return;
    model_free(M);
    free(instance);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Status st;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    CHECK();
    st = model_setup(M, startTime);
    return st != ST_OK ? (fmi3Status)st : (fmi3Status)model_enter_init(M);
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) { CHECK(); return (fmi3Status)model_exit_init(M); }
fmi3Status fmi3Terminate(fmi3Instance instance) { CHECK(); return (fmi3Status)model_terminate(M); }
fmi3Status fmi3Reset(fmi3Instance instance) { CHECK(); model_reset(M); return fmi3OK; }

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
    size_t i;
    CHECK();
    SAME_LENGTH("fmi3GetFloat64");
    for (i = 0; i < nValueReferences; i++) {
        Status st;
        if (valueReferences[i] == 0) {
            values[i] = model_time(M);
            continue;
        }
        st = model_get_float64(M, &valueReferences[i], 1, &values[i]);
        if (st != ST_OK) return (fmi3Status)st;
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues) {
    CHECK();
    SAME_LENGTH("fmi3SetFloat64");
    return (fmi3Status)model_set_float64(M, valueReferences, nValueReferences, values);
}

/* Int32, Int64 (enumerations) and Boolean: one value at a time through the model's int accessors. */
#define GET_AS_INT(NAME, TYPE, GETTER)                                                                       \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, \
                    TYPE values[], size_t nValues) {                                                         \
        size_t i;                                                                                            \
        CHECK();                                                                                             \
        SAME_LENGTH(#NAME);                                                                                  \
        for (i = 0; i < nValueReferences; i++) {                                                             \
            int v;                                                                                           \
            Status st = GETTER(M, &valueReferences[i], 1, &v);                                               \
            if (st != ST_OK) return (fmi3Status)st;                                                          \
            values[i] = (TYPE)v;                                                                             \
        }                                                                                                    \
        return fmi3OK;                                                                                       \
    }
#define SET_AS_INT(NAME, TYPE, SETTER)                                                                       \
    fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences, \
                    const TYPE values[], size_t nValues) {                                                   \
        size_t i;                                                                                            \
        CHECK();                                                                                             \
        SAME_LENGTH(#NAME);                                                                                  \
        for (i = 0; i < nValueReferences; i++) {                                                             \
            int v = (int)values[i];                                                                          \
            Status st = SETTER(M, &valueReferences[i], 1, &v);                                               \
            if (st != ST_OK) return (fmi3Status)st;                                                          \
        }                                                                                                    \
        return fmi3OK;                                                                                       \
    }

GET_AS_INT(fmi3GetInt32, fmi3Int32, model_get_int)
SET_AS_INT(fmi3SetInt32, fmi3Int32, model_set_int)
GET_AS_INT(fmi3GetInt64, fmi3Int64, model_get_int)
SET_AS_INT(fmi3SetInt64, fmi3Int64, model_set_int)
GET_AS_INT(fmi3GetBoolean, fmi3Boolean, model_get_bool)
SET_AS_INT(fmi3SetBoolean, fmi3Boolean, model_set_bool)

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Status st;
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK();
    st = model_do_step(M, currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = model_time(M);
    return (fmi3Status)st;
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK();
    return (fmi3Status)model_save_state(M, FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    CHECK();
    return (fmi3Status)model_restore_state(M, FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    CHECK();
    model_free_state(FMUState);
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    (void)FMUState;
    CHECK();
    *size = model_state_size(M);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    CHECK();
    return (fmi3Status)model_serialize_state(M, FMUState, (unsigned char *)serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    CHECK();
    return (fmi3Status)model_deserialize_state(M, (const unsigned char *)serializedState, size, FMUState);
}
