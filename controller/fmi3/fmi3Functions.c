/*
 * FMI 3.0 Co-Simulation glue of the exported controller: maps the functions it serves onto ctrl.h (the others
 * are in the generated fmi3Unsupported.c). Variables and behaviour as in the FMI 2.0 glue: Float64 1-2 u1,
 * u2 [V], 3-4 theta_m1, theta_m2 [rad]; Int32 10-11 count1, count2, 12 served, 13 status; Boolean 20
 * use_angles, 21 past_end; Float64 100 + i the exported settings, 30-33 the UKF's noise levels (tunable).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ctrl.h"
#include "fmi3Functions.h"
#include "fmi3Glue.h"

#define MAX_MOTORS 2

typedef struct {
    Ctrl *ctrl;
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
    int logging_on, use_angles, stepping;
    int counts[MAX_MOTORS];
    double angles[MAX_MOTORS];
    double time;
} Comp;

#define C ((Comp *)instance)
#define CHECK()                              \
    do {                                     \
        if (!instance) return fmi3Error;     \
    } while (0)

static fmi3Status fail(fmi3Instance instance, const char *msg) {
    if (instance && C->log) C->log(C->env, fmi3Error, "logStatusError", msg);
    return fmi3Error;
}

fmi3Status fmi3_unsupported(fmi3Instance instance, const char *fn) {
    char msg[128];
    snprintf(msg, sizeof(msg), "%s is not supported by this FMU", fn);
    return fail(instance, msg);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    (void)nCategories;
    (void)categories;
    CHECK();
    C->logging_on = loggingOn ? 1 : 0;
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
    Comp *c;
    char path[4096], err[512];
    size_t n;
    (void)instanceName; (void)instantiationToken; (void)visible; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    if (eventModeUsed || !resourcePath) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError", "event mode is not supported; resources needed");
        return NULL;
    }
    snprintf(path, sizeof(path) - 32, "%s", resourcePath); /* FMI 3.0: a native path, ending in a separator */
    n = strlen(path);
    if (n > 0 && path[n - 1] != '/' && path[n - 1] != '\\') strcat(path, "/");
    strcat(path, "controller.bin");
    c = (Comp *)calloc(1, sizeof(Comp));
    if (!c) return NULL;
    c->log = logMessage;
    c->env = instanceEnvironment;
    c->logging_on = loggingOn ? 1 : 0;
    c->ctrl = ctrl_open(path, err, sizeof(err));
    if (!c->ctrl) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", err);
        free(c);
        return NULL;
    }
    return c;
}

void fmi3FreeInstance(fmi3Instance instance) {
    if (!instance) return;
    ctrl_close(C->ctrl);
    free(instance);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    CHECK();
    if (startTime != 0.0) return fail(instance, "the controller starts at t = 0 (its reference does)");
    C->time = startTime;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    CHECK();
    C->stepping = 1;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    CHECK();
    C->stepping = 0;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    CHECK();
    ctrl_reset(C->ctrl);
    memset(C->counts, 0, sizeof(C->counts));
    memset(C->angles, 0, sizeof(C->angles));
    C->use_angles = C->stepping = 0;
    C->time = 0.0;
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    size_t i;
    CHECK();
    if (nValues < nvr) return fail(instance, "fmi3GetFloat64: too few values");
    for (i = 0; i < nvr; i++) {
        if (vr[i] == 0) {
            values[i] = C->time;
        } else if (vr[i] == 1 || vr[i] == 2) {
            values[i] = ctrl_command(C->ctrl)[vr[i] - 1];
        } else if (vr[i] == 3 || vr[i] == 4) {
            values[i] = C->angles[vr[i] - 3];
        } else if (vr[i] >= 30 && vr[i] <= 33) {
            values[i] = ctrl_noise(C->ctrl, (int)vr[i] - 30);
        } else if (vr[i] >= 100) {
            char key[32];
            snprintf(key, sizeof(key), "info%u", (unsigned)(vr[i] - 100));
            values[i] = ctrl_scalar(C->ctrl, key, 0.0);
        } else {
            return fail(instance, "fmi3GetFloat64: unknown value reference");
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues) {
    size_t i;
    CHECK();
    if (nValues < nvr) return fail(instance, "fmi3SetFloat64: too few values");
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= 30 && vr[i] <= 33) {
            if (ctrl_set_noise(C->ctrl, (int)vr[i] - 30, values[i]) != 0)
                return fail(instance, "fmi3SetFloat64: a noise level out of range (> 0; r_scale 1 with interval codes)");
            continue;
        }
        if (vr[i] != 3 && vr[i] != 4)
            return fail(instance, "fmi3SetFloat64: only theta_m1, theta_m2 and the noise levels can be set");
        C->angles[vr[i] - 3] = values[i];
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[],
                        size_t nValues) {
    size_t i;
    CHECK();
    if (nValues < nvr) return fail(instance, "fmi3GetInt32: too few values");
    for (i = 0; i < nvr; i++) {
        if (vr[i] == 10 || vr[i] == 11) {
            values[i] = C->counts[vr[i] - 10];
        } else if (vr[i] == 12) {
            values[i] = ctrl_pattern(C->ctrl);
        } else if (vr[i] == 13) {
            values[i] = ctrl_status(C->ctrl);
        } else {
            return fail(instance, "fmi3GetInt32: unknown value reference");
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues) {
    size_t i;
    CHECK();
    if (nValues < nvr) return fail(instance, "fmi3SetInt32: too few values");
    for (i = 0; i < nvr; i++) {
        if (vr[i] != 10 && vr[i] != 11) return fail(instance, "fmi3SetInt32: only count1, count2 can be set");
        C->counts[vr[i] - 10] = values[i];
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues) {
    size_t i;
    CHECK();
    if (nValues < nvr) return fail(instance, "fmi3GetBoolean: too few values");
    for (i = 0; i < nvr; i++) {
        if (vr[i] == 20) {
            values[i] = C->use_angles ? fmi3True : fmi3False;
        } else if (vr[i] == 21) {
            values[i] = ctrl_past_end(C->ctrl) ? fmi3True : fmi3False;
        } else {
            return fail(instance, "fmi3GetBoolean: unknown value reference");
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues) {
    size_t i;
    CHECK();
    if (nValues < nvr) return fail(instance, "fmi3SetBoolean: too few values");
    for (i = 0; i < nvr; i++) {
        if (vr[i] != 20) return fail(instance, "fmi3SetBoolean: only use_angles can be set");
        if (C->stepping) return fail(instance, "use_angles is fixed after initialisation");
        C->use_angles = values[i] ? 1 : 0;
    }
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    char msg[512];
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK();
    if (!C->stepping) return fail(instance, "fmi3DoStep outside step mode");
    /* as in FMI 2.0: a step of another size or from another time is refused, the state unchanged */
    if (ctrl_check_step(C->ctrl, currentCommunicationPoint, communicationStepSize, msg, sizeof(msg)) != 0)
        return fail(instance, msg);
    ctrl_step(C->ctrl, C->counts, C->use_angles ? C->angles : NULL);
    C->time = (double)ctrl_ticks(C->ctrl) * ctrl_plant_step(C->ctrl);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = C->time;
    return fmi3OK;
}
