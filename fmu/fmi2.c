/* fmi2.c: the FMI 2.0 Co-Simulation interface over instance.c, the same plant as fmi3.c.
 * Synchronous steps (no fmi2Pending), FMU state get/set and serialization; Model Exchange and
 * the input/output derivatives return fmi2Error with a log message. */
#include <stdlib.h>
#include <string.h>

#include "fmi2_api.h"
#include "instance.h"
#include "states.h"

#define S_MAGIC 0x4c464d32u /* "LFM2" */

typedef struct s_inst {
    uint32_t magic;
    lugri_fmu core;
    char name[128];
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    int logging_on;
    int tolerance_defined;
    double tolerance, start_time;
} s_inst;

static void s_log(void *ctx, int error, const char *msg)
{
    s_inst *in = ctx;
    if (!in->logger || (!error && !in->logging_on))
        return;
    /* the message is a format: never pass text from elsewhere as one */
    in->logger(in->env, in->name, error ? fmi2Error : fmi2Warning,
               error ? "logStatusError" : "logStatusWarning", "%s", msg);
}

static s_inst *s_get(fmi2Component c)
{
    s_inst *in = c;
    return in && in->magic == S_MAGIC ? in : NULL;
}

static fmi2Status s_rc(int rc)
{
    return rc == 0 ? fmi2OK : fmi2Error;
}

static fmi2Status s_unsupported(fmi2Component c, const char *fn)
{
    s_inst *in = s_get(c);
    if (in)
        lugri_fmu_fail(&in->core, "%s is not supported by this FMU (Co-Simulation only)", fn);
    return fmi2Error;
}

#define S_UNSUPPORTED(c) s_unsupported(c, __func__)

/* ---- common ------------------------------------------------------------------------------ */

const char *fmi2GetTypesPlatform(void)
{
    return "default";
}

const char *fmi2GetVersion(void)
{
    return "2.0";
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    s_inst *in = s_get(c);
    if (!in)
        return fmi2Error;
    if (lugri_fmu_check_categories(&in->core, __func__, nCategories, categories) != 0)
        return fmi2Error;
    in->logging_on = loggingOn != fmi2False;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    (void)fmuResourceLocation, (void)visible;
    fmi2CallbackLogger logger = functions ? functions->logger : NULL;
    fmi2ComponentEnvironment env = functions ? functions->componentEnvironment : NULL;
    const char *name = instanceName ? instanceName : "";
    char want[48];
    lugri_fmu_token(want, sizeof want);
    const char *why = NULL;
    if (fmuType != fmi2CoSimulation)
        why = "this FMU supports Co-Simulation only";
    else if (!fmuGUID || strcmp(fmuGUID, want) != 0)
        why = "GUID differs from this binary's: the modelDescription.xml is of another build";
    if (why) {
        if (logger)
            logger(env, name, fmi2Error, "logStatusError", "%s", why);
        return NULL;
    }
    s_inst *in = calloc(1, sizeof *in);
    if (!in) {
        if (logger)
            logger(env, name, fmi2Error, "logStatusError", "%s", "out of memory");
        return NULL;
    }
    in->magic = S_MAGIC;
    strncpy(in->name, name, sizeof in->name - 1);
    in->logger = logger;
    in->env = env;
    in->logging_on = loggingOn != fmi2False;
    lugri_fmu_init(&in->core, 2, s_log, in);
    return in;
}

void fmi2FreeInstance(fmi2Component c)
{
    s_inst *in = s_get(c);
    if (!in)
        return;
    lugri_fmu_free(&in->core); /* and the FMU states the importer did not free */
    in->magic = 0;
    free(in);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)stopTimeDefined, (void)stopTime;
    s_inst *in = s_get(c);
    if (!in)
        return fmi2Error;
    if (in->core.mode != LUGRI_MODE_INSTANTIATED) {
        lugri_fmu_fail(&in->core, "fmi2SetupExperiment is only allowed before initialization");
        return fmi2Error;
    }
    in->tolerance_defined = toleranceDefined != fmi2False;
    in->tolerance = tolerance;
    in->start_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    s_inst *in = s_get(c);
    if (!in)
        return fmi2Error;
    return s_rc(
        lugri_fmu_enter_init(&in->core, in->tolerance_defined, in->tolerance, in->start_time));
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    s_inst *in = s_get(c);
    return in ? s_rc(lugri_fmu_exit_init(&in->core)) : fmi2Error;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    s_inst *in = s_get(c);
    return in ? s_rc(lugri_fmu_terminate(&in->core)) : fmi2Error;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    s_inst *in = s_get(c);
    if (!in)
        return fmi2Error;
    lugri_fmu_reset(&in->core);
    in->tolerance_defined = 0;
    in->start_time = 0;
    return fmi2OK;
}

/* ---- values ------------------------------------------------------------------------------ */

static s_inst *s_check(fmi2Component c, const void *vr, size_t nvr, const void *value)
{
    s_inst *in = s_get(c);
    return in && lugri_fmu_check_values(&in->core, vr, nvr, value) == 0 ? in : NULL;
}

fmi2Status fmi2GetReal(fmi2Component c, LUGRI_VRS2, fmi2Real value[])
{
    s_inst *in = s_check(c, vr, nvr, value);
    if (!in)
        return fmi2Error;
    return s_rc(lugri_fmu_get_reals(&in->core, vr, nvr, value));
}

fmi2Status fmi2SetReal(fmi2Component c, LUGRI_VRS2, const fmi2Real value[])
{
    s_inst *in = s_check(c, vr, nvr, value);
    if (!in)
        return fmi2Error;
    return s_rc(lugri_fmu_set_reals(&in->core, vr, nvr, value));
}

/* Enumerations are read and written as Integer. */
fmi2Status fmi2GetInteger(fmi2Component c, LUGRI_VRS2, fmi2Integer value[])
{
    s_inst *in = s_check(c, vr, nvr, value);
    if (!in)
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        int64_t x;
        if (lugri_fmu_get_int(&in->core, vr[i], &x) != 0)
            return fmi2Error;
        value[i] = (fmi2Integer)x;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, LUGRI_VRS2, const fmi2Integer value[])
{
    s_inst *in = s_check(c, vr, nvr, value);
    if (!in)
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++)
        if (lugri_fmu_set_int(&in->core, vr[i], value[i]) != 0)
            return fmi2Error;
    return fmi2OK;
}

static fmi2Status s_no_type(fmi2Component c, size_t nvr, const char *type)
{
    s_inst *in = s_get(c);
    return in ? s_rc(lugri_fmu_no_type(&in->core, nvr, type)) : fmi2Error;
}

fmi2Status fmi2GetBoolean(fmi2Component c, LUGRI_VRS2, fmi2Boolean value[])
{
    (void)vr, (void)value;
    return s_no_type(c, nvr, "Boolean");
}

fmi2Status fmi2GetString(fmi2Component c, LUGRI_VRS2, fmi2String value[])
{
    (void)vr, (void)value;
    return s_no_type(c, nvr, "String");
}

fmi2Status fmi2SetBoolean(fmi2Component c, LUGRI_VRS2, const fmi2Boolean value[])
{
    (void)vr, (void)value;
    return s_no_type(c, nvr, "Boolean");
}

fmi2Status fmi2SetString(fmi2Component c, LUGRI_VRS2, const fmi2String value[])
{
    (void)vr, (void)value;
    return s_no_type(c, nvr, "String");
}

/* ---- FMU state --------------------------------------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    s_inst *in = s_get(c);
    return in && state ? s_rc(lugri_fmu_states_save(&in->core, state)) : fmi2Error;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    s_inst *in = s_get(c);
    return in ? s_rc(lugri_fmu_states_restore(&in->core, state)) : fmi2Error;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    s_inst *in = s_get(c);
    return in && state ? s_rc(lugri_fmu_states_release(&in->core, state)) : fmi2Error;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    s_inst *in = s_get(c);
    return in && size ? s_rc(lugri_fmu_states_size(&in->core, state, size)) : fmi2Error;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte serialized[],
                                 size_t size)
{
    s_inst *in = s_get(c);
    return in ? s_rc(lugri_fmu_states_serialize(&in->core, state, serialized, size)) : fmi2Error;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serialized[], size_t size,
                                   fmi2FMUstate *state)
{
    s_inst *in = s_get(c);
    return in && state ? s_rc(lugri_fmu_states_deserialize(&in->core, serialized, size, state))
                       : fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknowns[],
                                        size_t nUnknown, const fmi2ValueReference knowns[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    (void)unknowns, (void)nUnknown, (void)knowns, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    return S_UNSUPPORTED(c);
}

/* ---- Model Exchange (not provided) ------------------------------------------------------- */

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    return S_UNSUPPORTED(c);
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info)
{
    (void)info;
    return S_UNSUPPORTED(c);
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    return S_UNSUPPORTED(c);
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetPrior,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminate)
{
    (void)noSetPrior, (void)enterEventMode, (void)terminate;
    return S_UNSUPPORTED(c);
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    (void)time;
    return S_UNSUPPORTED(c);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    (void)x, (void)nx;
    return S_UNSUPPORTED(c);
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx)
{
    (void)dx, (void)nx;
    return S_UNSUPPORTED(c);
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real g[], size_t ni)
{
    (void)g, (void)ni;
    return S_UNSUPPORTED(c);
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    (void)x, (void)nx;
    return S_UNSUPPORTED(c);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real nominal[], size_t nx)
{
    (void)nominal, (void)nx;
    return S_UNSUPPORTED(c);
}

/* ---- Co-Simulation ----------------------------------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, LUGRI_VRS2, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    return S_UNSUPPORTED(c); /* canInterpolateInputs="false" */
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, LUGRI_VRS2, const fmi2Integer order[],
                                        fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    return S_UNSUPPORTED(c); /* maxOutputDerivativeOrder="0" */
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetPrior)
{
    (void)noSetPrior;
    s_inst *in = s_get(c);
    if (!in)
        return fmi2Error;
    double t_end;
    return s_rc(
        lugri_fmu_do_step(&in->core, currentCommunicationPoint, communicationStepSize, &t_end));
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    return S_UNSUPPORTED(c); /* steps are synchronous: there is never one to cancel */
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s, (void)value;
    return s_get(c) ? fmi2Discard : fmi2Error;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    s_inst *in = s_get(c);
    if (!in || !value)
        return fmi2Error;
    if (s != fmi2LastSuccessfulTime)
        return fmi2Discard;
    *value = lugri_fmu_time(&in->core);
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s, (void)value;
    return s_get(c) ? fmi2Discard : fmi2Error;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    s_inst *in = s_get(c);
    if (!in || !value)
        return fmi2Error;
    if (s != fmi2Terminated)
        return fmi2Discard;
    *value = fmi2False; /* the FMU never asks to end the simulation */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s, (void)value;
    return s_get(c) ? fmi2Discard : fmi2Error;
}
