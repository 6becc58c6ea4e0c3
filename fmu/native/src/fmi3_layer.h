/* The FMI 3.0 co-simulation layer on an FMI 2.0 implementation whose entry points were renamed fa2_* by
   fmi3_rename.h (fmi2_flexarm.c: FlexArmHorizontalNative3, fmi2_flexarm3d.c: FlexArm3DNative3). It needs from
   that implementation: its Instance (with the current time), bad_vr(), FA_ERRLEN, and the generated
   flexarm_model.h (FA_N_VARS, FA_MODEL_IDENTIFIER, FA_T_*). Every status, message (translated to FMI 3.0's
   function and type names), step and FMU state is the FMI 2.0 implementation's. Included once, at the end of
   the FMI 3.0 translation unit; not a separate translation unit. */
#ifndef FMI3_LAYER_H
#define FMI3_LAYER_H

#include "fmi3Functions.h"

/* The independent variable (FMI 3.0 requires it in the model description): its value reference. */
#define FA3_VR_time FA_N_VARS

typedef struct {
    Instance *c; /* the FMI 2.0 implementation's instance */
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    char *name;
} Instance3;

/* ------------------------------------------------------------------ logging: FMI 2.0 names -> FMI 3.0 names */

static const char *const FA3_RENAME[][2] = {
    {"fmi3SetReal", "fmi3SetFloat64"}, {"fmi3GetReal", "fmi3GetFloat64"}, {"fmi3SetInteger", "fmi3SetInt32"},
    {"fmi3GetInteger", "fmi3GetInt32"}, {"FMUstate", "FMUState"}, {"is a Real", "is a Float64"},
    {"is a Integer", "is an Int32"}, {"not a Real", "not a Float64"}, {"not a Integer", "not an Int32"},
    {"fmuGUID", "instantiationToken"}, {"fmuType", "interface type"},
};

/* Copy src into out (size n) with "fmi2" -> "fmi3" and then the FMI 3.0 names of functions and types. */
static void fa3_translate(const char *src, char *out, size_t n)
{
    char a[2 * FA_ERRLEN + 64], b[2 * FA_ERRLEN + 64];
    size_t k, j, i;
    snprintf(a, sizeof(a), "%s", src);
    for (i = 0; a[i]; i++)
        if (strncmp(a + i, "fmi2", 4) == 0) a[i + 3] = '3';
    for (k = 0; k < sizeof(FA3_RENAME) / sizeof(FA3_RENAME[0]); k++) {
        const char *from = FA3_RENAME[k][0], *to = FA3_RENAME[k][1];
        size_t lf = strlen(from), lt = strlen(to);
        for (i = 0, j = 0; a[i] && j + 1 < sizeof(b);) {
            if (strncmp(a + i, from, lf) == 0 && j + lt + 1 < sizeof(b)) {
                memcpy(b + j, to, lt);
                j += lt;
                i += lf;
            } else {
                b[j++] = a[i++];
            }
        }
        b[j] = '\0';
        memcpy(a, b, j + 1);
    }
    snprintf(out, n, "%s", a);
}

static void fa3_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                       fmi2String fmt, ...)
{
    Instance3 *w = (Instance3 *)env;
    char buf[2 * FA_ERRLEN], msg[2 * FA_ERRLEN + 64];
    va_list ap;
    (void)name;
    if (!w || !w->log) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    fa3_translate(buf, msg, sizeof(msg));
    w->log(w->env, (fmi3Status)status, category, msg);
}

static void fa3_log(Instance3 *w, fmi3Status status, const char *fmt, ...)
{
    char buf[2 * FA_ERRLEN];
    va_list ap;
    if (!w || !w->log) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    w->log(w->env, status, status == fmi3Error ? "logStatusError" : "logAll", buf);
}

static fmi3Status fa3_status(fmi2Status s) { return s == fmi2Pending ? fmi3Error : (fmi3Status)s; }

static fmi3Status fa3_unsupported(fmi3Instance instance, const char *what)
{
    fa3_log((Instance3 *)instance, fmi3Error, "%s is not supported by %s (a co-simulation FMU without event mode, "
            "clocks, directional derivatives or configuration mode)", what, FA_MODEL_IDENTIFIER);
    return fmi3Error;
}

/* ------------------------------------------------------------------ instantiation and modes */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    Instance3 *w = (Instance3 *)instance;
    if (!w) return fmi3Error;
    return fa3_status(fa2_SetDebugLogging(w->c, loggingOn ? fmi2True : fmi2False, nCategories, categories));
}

static fmi3Instance fa3_refuse_interface(fmi3String instanceName, fmi3InstanceEnvironment env,
                                         fmi3LogMessageCallback log, const char *kind)
{
    char msg[FA_ERRLEN];
    (void)instanceName;
    snprintf(msg, sizeof(msg), "%s is not supported: %s is a co-simulation FMU only", kind, FA_MODEL_IDENTIFIER);
    if (log) log(env, fmi3Error, "logStatusError", msg);
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    return fa3_refuse_interface(instanceName, instanceEnvironment, logMessage, "fmi3InstantiateModelExchange");
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    return fa3_refuse_interface(instanceName, instanceEnvironment, logMessage, "fmi3InstantiateScheduledExecution");
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    Instance3 *w;
    fmi2CallbackFunctions cb;
    const char *name = instanceName ? instanceName : "";
    (void)earlyReturnAllowed; /* this FMU never returns early */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    if (eventModeUsed) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "eventModeUsed = true is not supported: this FMU has no event mode (hasEventMode = false)");
        return NULL;
    }
    if (nRequiredIntermediateVariables) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "requiredIntermediateVariables: this FMU provides no intermediate updates");
        return NULL;
    }
    w = (Instance3 *)calloc(1, sizeof(Instance3));
    if (!w) return NULL;
    w->env = instanceEnvironment;
    w->log = logMessage;
    w->name = (char *)malloc(strlen(name) + 1);
    if (!w->name) {
        free(w);
        return NULL;
    }
    strcpy(w->name, name);
    memset(&cb, 0, sizeof(cb));
    cb.logger = fa3_logger;
    cb.componentEnvironment = w;
    w->c = (Instance *)fa2_Instantiate(name, fmi2CoSimulation, instantiationToken, resourcePath, &cb,
                                       visible ? fmi2True : fmi2False, loggingOn ? fmi2True : fmi2False);
    if (!w->c) {
        free(w->name);
        free(w);
        return NULL;
    }
    return w;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Instance3 *w = (Instance3 *)instance;
    if (!w) return;
    fa2_FreeInstance(w->c);
    free(w->name);
    free(w);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    Instance3 *w = (Instance3 *)instance;
    fmi2Status s;
    if (!w) return fmi3Error;
    s = fa2_SetupExperiment(w->c, toleranceDefined ? fmi2True : fmi2False, tolerance, startTime,
                            stopTimeDefined ? fmi2True : fmi2False, stopTime);
    if (s != fmi2OK) return fa3_status(s);
    return fa3_status(fa2_EnterInitializationMode(w->c));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    Instance3 *w = (Instance3 *)instance;
    return w ? fa3_status(fa2_ExitInitializationMode(w->c)) : fmi3Error;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { return fa3_unsupported(instance, "fmi3EnterEventMode"); }

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    Instance3 *w = (Instance3 *)instance;
    return w ? fa3_status(fa2_Terminate(w->c)) : fmi3Error;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    Instance3 *w = (Instance3 *)instance;
    return w ? fa3_status(fa2_Reset(w->c)) : fmi3Error;
}

/* ------------------------------------------------------------------ get and set */

static int fa3_count(Instance3 *w, size_t nvr, size_t nValues, const char *fn)
{
    if (nvr == nValues) return 0;
    fa3_log(w, fmi3Error, "%s: nValues = %lu differs from nValueReferences = %lu (every variable is a scalar)", fn,
            (unsigned long)nValues, (unsigned long)nvr);
    return 1;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues)
{
    Instance3 *w = (Instance3 *)instance;
    fmi3Status status = fmi3OK;
    size_t k;
    if (!w || fa3_count(w, nvr, nValues, "fmi3GetFloat64")) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        fmi3Status s;
        if (vr[k] == FA3_VR_time) {
            values[k] = w->c->time;
            continue;
        }
        s = fa3_status(fa2_GetReal(w->c, &vr[k], 1, &values[k]));
        if (s > status) status = s;
    }
    return status;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues)
{
    Instance3 *w = (Instance3 *)instance;
    fmi3Status status = fmi3OK;
    size_t k;
    if (!w || fa3_count(w, nvr, nValues, "fmi3SetFloat64")) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        fmi3Status s;
        if (vr[k] == FA3_VR_time) {
            fa3_log(w, fmi3Error, "value reference %u (time) is the independent variable: it cannot be set",
                    (unsigned)vr[k]);
            status = fmi3Error;
            continue;
        }
        s = fa3_status(fa2_SetReal(w->c, &vr[k], 1, &values[k]));
        if (s > status) status = s;
    }
    return status;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[],
                        size_t nValues)
{
    Instance3 *w = (Instance3 *)instance;
    fmi3Status status = fmi3OK;
    size_t k;
    if (!w || fa3_count(w, nvr, nValues, "fmi3GetInt32")) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        fmi2Integer x = 0;
        if (bad_vr(w->c, vr[k], FA_T_INTEGER)) status = fmi3Error;
        else fa2_GetInteger(w->c, &vr[k], 1, &x);
        values[k] = (fmi3Int32)x;
    }
    return status;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues)
{
    Instance3 *w = (Instance3 *)instance;
    fmi3Status status = fmi3OK;
    size_t k;
    if (!w || fa3_count(w, nvr, nValues, "fmi3SetInt32")) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        fmi2Integer x = (fmi2Integer)values[k];
        fmi3Status s = fa3_status(fa2_SetInteger(w->c, &vr[k], 1, &x));
        if (s > status) status = s;
    }
    return status;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues)
{
    Instance3 *w = (Instance3 *)instance;
    fmi3Status status = fmi3OK;
    size_t k;
    if (!w || fa3_count(w, nvr, nValues, "fmi3GetBoolean")) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        fmi2Boolean x = fmi2False;
        if (bad_vr(w->c, vr[k], FA_T_BOOLEAN)) status = fmi3Error;
        else fa2_GetBoolean(w->c, &vr[k], 1, &x);
        values[k] = x ? fmi3True : fmi3False;
    }
    return status;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[],
                          size_t nValues)
{
    Instance3 *w = (Instance3 *)instance;
    fmi3Status status = fmi3OK;
    size_t k;
    if (!w || fa3_count(w, nvr, nValues, "fmi3SetBoolean")) return fmi3Error;
    for (k = 0; k < nvr; k++) {
        fmi2Boolean x = values[k] ? fmi2True : fmi2False;
        fmi3Status s = fa3_status(fa2_SetBoolean(w->c, &vr[k], 1, &x));
        if (s > status) status = s;
    }
    return status;
}

/* Variables of the types this FMU has none of: any value reference is an error. */
static fmi3Status fa3_no_type(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const char *fn,
                              const char *type)
{
    Instance3 *w = (Instance3 *)instance;
    size_t k;
    if (!w) return fmi3Error;
    for (k = 0; k < nvr; k++)
        fa3_log(w, fmi3Error, "%s: value reference %u is not a %s (this FMU has no %s variables)", fn, (unsigned)vr[k],
                type, type);
    return nvr ? fmi3Error : fmi3OK;
}

#define FA3_NO_TYPE(T, CT)                                                                                            \
    fmi3Status fmi3Get##T(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, CT values[],             \
                          size_t nValues)                                                                             \
    {                                                                                                                 \
        (void)values;                                                                                                 \
        (void)nValues;                                                                                                \
        return fa3_no_type(instance, vr, nvr, "fmi3Get" #T, #T);                                                      \
    }                                                                                                                 \
    fmi3Status fmi3Set##T(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const CT values[],       \
                          size_t nValues)                                                                             \
    {                                                                                                                 \
        (void)values;                                                                                                 \
        (void)nValues;                                                                                                \
        return fa3_no_type(instance, vr, nvr, "fmi3Set" #T, #T);                                                      \
    }

FA3_NO_TYPE(Float32, fmi3Float32)
FA3_NO_TYPE(Int8, fmi3Int8)
FA3_NO_TYPE(UInt8, fmi3UInt8)
FA3_NO_TYPE(Int16, fmi3Int16)
FA3_NO_TYPE(UInt16, fmi3UInt16)
FA3_NO_TYPE(UInt32, fmi3UInt32)
FA3_NO_TYPE(Int64, fmi3Int64)
FA3_NO_TYPE(UInt64, fmi3UInt64)
FA3_NO_TYPE(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues)
{
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return fa3_no_type(instance, vr, nvr, "fmi3GetBinary", "Binary");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return fa3_no_type(instance, vr, nvr, "fmi3SetBinary", "Binary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[])
{
    (void)values;
    return fa3_no_type(instance, vr, nvr, "fmi3GetClock", "Clock");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[])
{
    (void)values;
    return fa3_no_type(instance, vr, nvr, "fmi3SetClock", "Clock");
}

/* ------------------------------------------------------------------ stepping */

fmi3Status fmi3EnterStepMode(fmi3Instance instance) { return instance ? fmi3OK : fmi3Error; }

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    Instance3 *w = (Instance3 *)instance;
    fmi2Status s;
    if (!w) return fmi3Error;
    s = fa2_DoStep(w->c, currentCommunicationPoint, communicationStepSize,
                   noSetFMUStatePriorToCurrentPoint ? fmi2True : fmi2False);
    /* no events and no early return, ever; a discarded or refused step makes no progress, and asks the importer
       to stop as fmi2Terminated does in the FMI 2.0 FMU (a step with valid inputs clears it) */
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (terminateSimulation) *terminateSimulation = (s == fmi2OK || s == fmi2Warning) ? fmi3False : fmi3True;
    if (lastSuccessfulTime)
        *lastSuccessfulTime = (s == fmi2OK || s == fmi2Warning) ? w->c->time : currentCommunicationPoint;
    return fa3_status(s);
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{
    (void)vr;
    (void)nvr;
    (void)orders;
    (void)values;
    (void)nValues;
    fa3_log((Instance3 *)instance, fmi3Error, "fmi3GetOutputDerivatives is not supported (maxOutputDerivativeOrder = 0)");
    return fmi3Error;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference;
    (void)activationTime;
    return fa3_unsupported(instance, "fmi3ActivateModelPartition");
}

/* ------------------------------------------------------------------ FMU state */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    Instance3 *w = (Instance3 *)instance;
    return w ? fa3_status(fa2_GetFMUstate(w->c, (fmi2FMUstate *)FMUState)) : fmi3Error;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    Instance3 *w = (Instance3 *)instance;
    return w ? fa3_status(fa2_SetFMUstate(w->c, (fmi2FMUstate)FMUState)) : fmi3Error;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    Instance3 *w = (Instance3 *)instance;
    return fa3_status(fa2_FreeFMUstate(w ? w->c : NULL, (fmi2FMUstate *)FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    Instance3 *w = (Instance3 *)instance;
    return w && size ? fa3_status(fa2_SerializedFMUstateSize(w->c, (fmi2FMUstate)FMUState, size)) : fmi3Error;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size)
{
    Instance3 *w = (Instance3 *)instance;
    return w ? fa3_status(fa2_SerializeFMUstate(w->c, (fmi2FMUstate)FMUState, (fmi2Byte *)serializedState, size))
             : fmi3Error;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    Instance3 *w = (Instance3 *)instance;
    return w ? fa3_status(fa2_DeSerializeFMUstate(w->c, (const fmi2Byte *)serializedState, size,
                                                  (fmi2FMUstate *)FMUState))
             : fmi3Error;
}

/* ------------------------------------------------------------------ not supported (declared false or absent) */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference;
    (void)nDependencies;
    return fa3_unsupported(instance, "fmi3GetNumberOfVariableDependencies");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    return fa3_unsupported(instance, "fmi3GetVariableDependencies");
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return fa3_unsupported(instance, "fmi3GetDirectionalDerivative");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return fa3_unsupported(instance, "fmi3GetAdjointDerivative");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return fa3_unsupported(instance, "fmi3EnterConfigurationMode");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return fa3_unsupported(instance, "fmi3ExitConfigurationMode");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    (void)intervals;
    (void)qualifiers;
    return fa3_no_type(instance, vr, nvr, "fmi3GetIntervalDecimal", "Clock");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    (void)counters;
    (void)resolutions;
    (void)qualifiers;
    return fa3_no_type(instance, vr, nvr, "fmi3GetIntervalFraction", "Clock");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 shifts[])
{
    (void)shifts;
    return fa3_no_type(instance, vr, nvr, "fmi3GetShiftDecimal", "Clock");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)counters;
    (void)resolutions;
    return fa3_no_type(instance, vr, nvr, "fmi3GetShiftFraction", "Clock");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[])
{
    (void)intervals;
    return fa3_no_type(instance, vr, nvr, "fmi3SetIntervalDecimal", "Clock");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)counters;
    (void)resolutions;
    return fa3_no_type(instance, vr, nvr, "fmi3SetIntervalFraction", "Clock");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[])
{
    (void)shifts;
    return fa3_no_type(instance, vr, nvr, "fmi3SetShiftDecimal", "Clock");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)counters;
    (void)resolutions;
    return fa3_no_type(instance, vr, nvr, "fmi3SetShiftFraction", "Clock");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    return fa3_unsupported(instance, "fmi3EvaluateDiscreteStates");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate;
    (void)terminateSimulation;
    (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged;
    (void)nextEventTimeDefined;
    (void)nextEventTime;
    return fa3_unsupported(instance, "fmi3UpdateDiscreteStates");
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    return fa3_unsupported(instance, "fmi3EnterContinuousTimeMode");
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    (void)enterEventMode;
    (void)terminateSimulation;
    return fa3_unsupported(instance, "fmi3CompletedIntegratorStep");
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    (void)time;
    return fa3_unsupported(instance, "fmi3SetTime");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    (void)continuousStates;
    (void)nContinuousStates;
    return fa3_unsupported(instance, "fmi3SetContinuousStates");
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    (void)derivatives;
    (void)nContinuousStates;
    return fa3_unsupported(instance, "fmi3GetContinuousStateDerivatives");
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators)
{
    (void)eventIndicators;
    (void)nEventIndicators;
    return fa3_unsupported(instance, "fmi3GetEventIndicators");
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates)
{
    (void)continuousStates;
    (void)nContinuousStates;
    return fa3_unsupported(instance, "fmi3GetContinuousStates");
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates)
{
    (void)nominals;
    (void)nContinuousStates;
    return fa3_unsupported(instance, "fmi3GetNominalsOfContinuousStates");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    (void)nEventIndicators;
    return fa3_unsupported(instance, "fmi3GetNumberOfEventIndicators");
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    (void)nContinuousStates;
    return fa3_unsupported(instance, "fmi3GetNumberOfContinuousStates");
}

#endif
