/* fmi3.c: the FMI 3.0 Co-Simulation interface over instance.c. Co-Simulation without event
 * mode, intermediate update or early return; FMU state get/set and serialization; the other
 * functions of the standard's list return fmi3Error with a log message. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3_api.h"
#include "instance.h"
#include "states.h"

#define S_MAGIC 0x4c464d33u /* "LFM3": an instance of this FMU */

typedef struct s_inst {
    uint32_t magic;
    lugri_fmu core;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    int logging_on;
} s_inst;

static void s_log(void *ctx, int error, const char *msg)
{
    s_inst *in = ctx;
    if (!in->log || (!error && !in->logging_on))
        return;
    in->log(in->env, error ? fmi3Error : fmi3Warning, error ? "logStatusError" : "logStatusWarning",
            msg);
}

static s_inst *s_get(fmi3Instance inst)
{
    s_inst *in = inst;
    return in && in->magic == S_MAGIC ? in : NULL;
}

static fmi3Status s_rc(int rc)
{
    return rc == 0 ? fmi3OK : fmi3Error;
}

static fmi3Status s_unsupported(fmi3Instance inst, const char *fn)
{
    s_inst *in = s_get(inst);
    if (in)
        lugri_fmu_fail(&in->core,
                       "%s is not supported by this FMU (Co-Simulation without event "
                       "mode, clocks or derivatives)",
                       fn);
    return fmi3Error;
}

#define S_UNSUPPORTED(inst) s_unsupported(inst, __func__)

/* ---- common ------------------------------------------------------------------------------ */

const char *fmi3GetVersion(void)
{
    return "3.0";
}

fmi3Status fmi3SetDebugLogging(fmi3Instance inst, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    s_inst *in = s_get(inst);
    if (!in)
        return fmi3Error;
    if (lugri_fmu_check_categories(&in->core, __func__, nCategories, categories) != 0)
        return fmi3Error;
    in->logging_on = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String resources,
                                          fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment env, fmi3LogMessageCallback log)
{
    (void)name, (void)token, (void)resources, (void)visible, (void)loggingOn;
    if (log)
        log(env, fmi3Error, "logStatusError", "this FMU supports Co-Simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token,
                                               fmi3String resources, fmi3Boolean visible,
                                               fmi3Boolean loggingOn, fmi3InstanceEnvironment env,
                                               fmi3LogMessageCallback log,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lock,
                                               fmi3UnlockPreemptionCallback unlock)
{
    (void)clockUpdate, (void)lock, (void)unlock;
    return fmi3InstantiateModelExchange(name, token, resources, visible, loggingOn, env, log);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources,
                                         fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference required[], size_t nRequired,
                                         fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)name, (void)resources, (void)visible, (void)earlyReturnAllowed, (void)required;
    (void)intermediateUpdate;
    char want[48];
    lugri_fmu_token(want, sizeof want);
    const char *why = NULL;
    if (!token || strcmp(token, want) != 0)
        why = "instantiation token differs from this binary's: the modelDescription.xml is "
              "of another build";
    else if (eventModeUsed)
        why = "event mode is not supported (hasEventMode=\"false\")";
    else if (nRequired > 0)
        why = "this FMU has no intermediate variables";
    if (why) {
        if (log)
            log(env, fmi3Error, "logStatusError", why);
        return NULL;
    }
    s_inst *in = calloc(1, sizeof *in);
    if (!in) {
        if (log)
            log(env, fmi3Error, "logStatusError", "out of memory");
        return NULL;
    }
    in->magic = S_MAGIC;
    in->env = env;
    in->log = log;
    in->logging_on = loggingOn;
    lugri_fmu_init(&in->core, 3, s_log, in);
    return in;
}

void fmi3FreeInstance(fmi3Instance inst)
{
    s_inst *in = s_get(inst);
    if (!in)
        return;
    lugri_fmu_free(&in->core); /* and the FMU states the importer did not free */
    in->magic = 0;
    free(in);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance inst, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    (void)stopTimeDefined, (void)stopTime;
    s_inst *in = s_get(inst);
    if (!in)
        return fmi3Error;
    return s_rc(lugri_fmu_enter_init(&in->core, toleranceDefined, tolerance, startTime));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance inst)
{
    s_inst *in = s_get(inst);
    return in ? s_rc(lugri_fmu_exit_init(&in->core)) : fmi3Error;
}

fmi3Status fmi3EnterEventMode(fmi3Instance inst)
{
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3Terminate(fmi3Instance inst)
{
    s_inst *in = s_get(inst);
    return in ? s_rc(lugri_fmu_terminate(&in->core)) : fmi3Error;
}

fmi3Status fmi3Reset(fmi3Instance inst)
{
    s_inst *in = s_get(inst);
    if (!in)
        return fmi3Error;
    lugri_fmu_reset(&in->core);
    return fmi3OK;
}

/* ---- values ------------------------------------------------------------------------------ */

/* Scalars only: one value per reference. */
static s_inst *s_check_n(fmi3Instance inst, const void *vrs, size_t nvr, const void *values,
                         size_t nValues)
{
    s_inst *in = s_get(inst);
    if (!in)
        return NULL;
    if (nValues != nvr) {
        lugri_fmu_fail(&in->core,
                       "%zu values for %zu value references (all variables are "
                       "scalars)",
                       nValues, nvr);
        return NULL;
    }
    return lugri_fmu_check_values(&in->core, vrs, nvr, values) == 0 ? in : NULL;
}

fmi3Status fmi3GetFloat64(fmi3Instance inst, LUGRI_VRS, fmi3Float64 values[], size_t nValues)
{
    s_inst *in = s_check_n(inst, vrs, nvr, values, nValues);
    if (!in)
        return fmi3Error;
    return s_rc(lugri_fmu_get_reals(&in->core, vrs, nvr, values));
}

fmi3Status fmi3SetFloat64(fmi3Instance inst, LUGRI_VRS, const fmi3Float64 values[], size_t nValues)
{
    s_inst *in = s_check_n(inst, vrs, nvr, values, nValues);
    if (!in)
        return fmi3Error;
    return s_rc(lugri_fmu_set_reals(&in->core, vrs, nvr, values));
}

/* Enumerations are read and written as Int64. */
fmi3Status fmi3GetInt64(fmi3Instance inst, LUGRI_VRS, fmi3Int64 values[], size_t nValues)
{
    s_inst *in = s_check_n(inst, vrs, nvr, values, nValues);
    if (!in)
        return fmi3Error;
    return s_rc(lugri_fmu_get_ints(&in->core, vrs, nvr, values));
}

fmi3Status fmi3SetInt64(fmi3Instance inst, LUGRI_VRS, const fmi3Int64 values[], size_t nValues)
{
    s_inst *in = s_check_n(inst, vrs, nvr, values, nValues);
    if (!in)
        return fmi3Error;
    return s_rc(lugri_fmu_set_ints(&in->core, vrs, nvr, values));
}

/* No variable has any of the other types. */
static fmi3Status s_no_type(fmi3Instance inst, size_t nvr, const char *type)
{
    s_inst *in = s_get(inst);
    return in ? s_rc(lugri_fmu_no_type(&in->core, nvr, type)) : fmi3Error;
}

#define S_NO_TYPE(T, N)                                                                            \
    fmi3Status fmi3Get##N(fmi3Instance inst, LUGRI_VRS, T values[], size_t nValues)                \
    {                                                                                              \
        (void)vrs, (void)values, (void)nValues;                                                    \
        return s_no_type(inst, nvr, #N);                                                           \
    }                                                                                              \
    fmi3Status fmi3Set##N(fmi3Instance inst, LUGRI_VRS, const T values[], size_t nValues)          \
    {                                                                                              \
        (void)vrs, (void)values, (void)nValues;                                                    \
        return s_no_type(inst, nvr, #N);                                                           \
    }
S_NO_TYPE(fmi3Float32, Float32)
S_NO_TYPE(fmi3Int8, Int8)
S_NO_TYPE(fmi3UInt8, UInt8)
S_NO_TYPE(fmi3Int16, Int16)
S_NO_TYPE(fmi3UInt16, UInt16)
S_NO_TYPE(fmi3Int32, Int32)
S_NO_TYPE(fmi3UInt32, UInt32)
S_NO_TYPE(fmi3UInt64, UInt64)
S_NO_TYPE(fmi3Boolean, Boolean)
S_NO_TYPE(fmi3String, String)
#undef S_NO_TYPE

fmi3Status fmi3GetBinary(fmi3Instance inst, LUGRI_VRS, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues)
{
    (void)vrs, (void)valueSizes, (void)values, (void)nValues;
    return s_no_type(inst, nvr, "Binary");
}

fmi3Status fmi3SetBinary(fmi3Instance inst, LUGRI_VRS, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)vrs, (void)valueSizes, (void)values, (void)nValues;
    return s_no_type(inst, nvr, "Binary");
}

fmi3Status fmi3GetClock(fmi3Instance inst, LUGRI_VRS, fmi3Clock values[])
{
    (void)vrs, (void)values;
    return s_no_type(inst, nvr, "Clock");
}

fmi3Status fmi3SetClock(fmi3Instance inst, LUGRI_VRS, const fmi3Clock values[])
{
    (void)vrs, (void)values;
    return s_no_type(inst, nvr, "Clock");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance inst, fmi3ValueReference vr, size_t *n)
{
    (void)vr, (void)n;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance inst, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind kinds[], size_t n)
{
    (void)dependent, (void)elementIndicesOfDependent, (void)independents;
    (void)elementIndicesOfIndependents, (void)kinds, (void)n;
    return S_UNSUPPORTED(inst);
}

/* ---- FMU state --------------------------------------------------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance inst, fmi3FMUState *state)
{
    s_inst *in = s_get(inst);
    return in && state ? s_rc(lugri_fmu_states_save(&in->core, state)) : fmi3Error;
}

fmi3Status fmi3SetFMUState(fmi3Instance inst, fmi3FMUState state)
{
    s_inst *in = s_get(inst);
    return in ? s_rc(lugri_fmu_states_restore(&in->core, state)) : fmi3Error;
}

fmi3Status fmi3FreeFMUState(fmi3Instance inst, fmi3FMUState *state)
{
    s_inst *in = s_get(inst);
    return in && state ? s_rc(lugri_fmu_states_release(&in->core, state)) : fmi3Error;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance inst, fmi3FMUState state, size_t *size)
{
    s_inst *in = s_get(inst);
    return in && size ? s_rc(lugri_fmu_states_size(&in->core, state, size)) : fmi3Error;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance inst, fmi3FMUState state, fmi3Byte serialized[],
                                 size_t size)
{
    s_inst *in = s_get(inst);
    return in ? s_rc(lugri_fmu_states_serialize(&in->core, state, serialized, size)) : fmi3Error;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance inst, const fmi3Byte serialized[], size_t size,
                                   fmi3FMUState *state)
{
    s_inst *in = s_get(inst);
    return in && state ? s_rc(lugri_fmu_states_deserialize(&in->core, serialized, size, state))
                       : fmi3Error;
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance inst, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed;
    (void)sensitivity, (void)nSensitivity;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance inst, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed, (void)nSeed;
    (void)sensitivity, (void)nSensitivity;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance inst)
{
    s_inst *in = s_get(inst);
    return in ? s_rc(lugri_fmu_enter_config(&in->core)) : fmi3Error;
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance inst)
{
    s_inst *in = s_get(inst);
    return in ? s_rc(lugri_fmu_exit_config(&in->core)) : fmi3Error;
}

/* ---- clocks (none) ----------------------------------------------------------------------- */

fmi3Status fmi3GetIntervalDecimal(fmi3Instance inst, LUGRI_VRS, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{
    (void)vrs, (void)nvr, (void)intervals, (void)qualifiers;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance inst, LUGRI_VRS, fmi3UInt64 counters[],
                                   fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    (void)vrs, (void)nvr, (void)counters, (void)resolutions, (void)qualifiers;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance inst, LUGRI_VRS, fmi3Float64 shifts[])
{
    (void)vrs, (void)nvr, (void)shifts;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3GetShiftFraction(fmi3Instance inst, LUGRI_VRS, fmi3UInt64 counters[],
                                fmi3UInt64 resolutions[])
{
    (void)vrs, (void)nvr, (void)counters, (void)resolutions;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance inst, LUGRI_VRS, const fmi3Float64 intervals[])
{
    (void)vrs, (void)nvr, (void)intervals;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance inst, LUGRI_VRS, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[])
{
    (void)vrs, (void)nvr, (void)counters, (void)resolutions;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance inst, LUGRI_VRS, const fmi3Float64 shifts[])
{
    (void)vrs, (void)nvr, (void)shifts;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3SetShiftFraction(fmi3Instance inst, LUGRI_VRS, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[])
{
    (void)vrs, (void)nvr, (void)counters, (void)resolutions;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance inst)
{
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance inst, fmi3Boolean *needUpdate,
                                    fmi3Boolean *terminate, fmi3Boolean *nominalsChanged,
                                    fmi3Boolean *valuesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)needUpdate, (void)terminate, (void)nominalsChanged, (void)valuesChanged;
    (void)nextEventTimeDefined, (void)nextEventTime;
    return S_UNSUPPORTED(inst);
}

/* ---- Model Exchange (not provided) ------------------------------------------------------- */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance inst)
{
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance inst, fmi3Boolean noSetPrior,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminate)
{
    (void)noSetPrior, (void)enterEventMode, (void)terminate;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3SetTime(fmi3Instance inst, fmi3Float64 time)
{
    (void)time;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance inst, const fmi3Float64 x[], size_t n)
{
    (void)x, (void)n;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance inst, fmi3Float64 dx[], size_t n)
{
    (void)dx, (void)n;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3GetEventIndicators(fmi3Instance inst, fmi3Float64 g[], size_t n)
{
    (void)g, (void)n;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3GetContinuousStates(fmi3Instance inst, fmi3Float64 x[], size_t n)
{
    (void)x, (void)n;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance inst, fmi3Float64 nominals[], size_t n)
{
    (void)nominals, (void)n;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance inst, size_t *n)
{
    (void)n;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance inst, size_t *n)
{
    (void)n;
    return S_UNSUPPORTED(inst);
}

/* ---- Co-Simulation ----------------------------------------------------------------------- */

fmi3Status fmi3EnterStepMode(fmi3Instance inst)
{
    return S_UNSUPPORTED(inst); /* step mode follows initialization directly: no event mode */
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance inst, LUGRI_VRS, const fmi3Int32 orders[],
                                    fmi3Float64 values[], size_t nValues)
{
    (void)vrs, (void)nvr, (void)orders, (void)values, (void)nValues;
    return S_UNSUPPORTED(inst);
}

fmi3Status fmi3DoStep(fmi3Instance inst, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetPrior,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminate,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    (void)noSetPrior;
    s_inst *in = s_get(inst);
    if (!in)
        return fmi3Error;
    if (eventHandlingNeeded)
        *eventHandlingNeeded = false;
    if (terminate)
        *terminate = false;
    if (earlyReturn)
        *earlyReturn = false;
    double t_end;
    int rc = lugri_fmu_do_step(&in->core, currentCommunicationPoint, communicationStepSize, &t_end);
    if (lastSuccessfulTime)
        *lastSuccessfulTime = t_end;
    return s_rc(rc);
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance inst, fmi3ValueReference clock,
                                      fmi3Float64 activationTime)
{
    (void)clock, (void)activationTime;
    return S_UNSUPPORTED(inst);
}
