/* fmi2_api.h: the FMI 2.0 types and functions this FMU implements, declared here from the
 * specification (FMI 2.0.5, chapters 2.1 and 4.2), not copied from the standard's headers.
 * The 44 functions of the standard's list are exported; those of Model Exchange and the
 * asynchronous Co-Simulation calls return fmi2Error. */
#ifndef LUGRI_FMI2_API_H
#define LUGRI_FMI2_API_H

#include <stddef.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;

#define fmi2True  1
#define fmi2False 0

typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum {
    fmi2DoStepStatus,
    fmi2PendingStatus,
    fmi2LastSuccessfulTime,
    fmi2Terminated
} fmi2StatusKind;

/* The logger's message is a printf format for the arguments after it. */
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment env, fmi2String instanceName,
                                   fmi2Status status, fmi2String category, fmi2String message, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t nobj, size_t size);
typedef void (*fmi2CallbackFreeMemory)(void *obj);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment env, fmi2Status status);

typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef struct {
    fmi2Boolean newDiscreteStatesNeeded;
    fmi2Boolean terminateSimulation;
    fmi2Boolean nominalsOfContinuousStatesChanged;
    fmi2Boolean valuesOfContinuousStatesChanged;
    fmi2Boolean nextEventTimeDefined;
    fmi2Real nextEventTime;
} fmi2EventInfo;

#define LUGRI_FMI2 __attribute__((visibility("default")))
#define LUGRI_VRS2 const fmi2ValueReference vr[], size_t nvr

/* ---- common ---- */
LUGRI_FMI2 const char *fmi2GetTypesPlatform(void);
LUGRI_FMI2 const char *fmi2GetVersion(void);
LUGRI_FMI2 fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn,
                                          size_t nCategories, const fmi2String categories[]);
LUGRI_FMI2 fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                         fmi2String fmuGUID, fmi2String fmuResourceLocation,
                                         const fmi2CallbackFunctions *functions,
                                         fmi2Boolean visible, fmi2Boolean loggingOn);
LUGRI_FMI2 void fmi2FreeInstance(fmi2Component c);
LUGRI_FMI2 fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                                          fmi2Real tolerance, fmi2Real startTime,
                                          fmi2Boolean stopTimeDefined, fmi2Real stopTime);
LUGRI_FMI2 fmi2Status fmi2EnterInitializationMode(fmi2Component c);
LUGRI_FMI2 fmi2Status fmi2ExitInitializationMode(fmi2Component c);
LUGRI_FMI2 fmi2Status fmi2Terminate(fmi2Component c);
LUGRI_FMI2 fmi2Status fmi2Reset(fmi2Component c);

LUGRI_FMI2 fmi2Status fmi2GetReal(fmi2Component c, LUGRI_VRS2, fmi2Real value[]);
LUGRI_FMI2 fmi2Status fmi2GetInteger(fmi2Component c, LUGRI_VRS2, fmi2Integer value[]);
LUGRI_FMI2 fmi2Status fmi2GetBoolean(fmi2Component c, LUGRI_VRS2, fmi2Boolean value[]);
LUGRI_FMI2 fmi2Status fmi2GetString(fmi2Component c, LUGRI_VRS2, fmi2String value[]);
LUGRI_FMI2 fmi2Status fmi2SetReal(fmi2Component c, LUGRI_VRS2, const fmi2Real value[]);
LUGRI_FMI2 fmi2Status fmi2SetInteger(fmi2Component c, LUGRI_VRS2, const fmi2Integer value[]);
LUGRI_FMI2 fmi2Status fmi2SetBoolean(fmi2Component c, LUGRI_VRS2, const fmi2Boolean value[]);
LUGRI_FMI2 fmi2Status fmi2SetString(fmi2Component c, LUGRI_VRS2, const fmi2String value[]);

LUGRI_FMI2 fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state);
LUGRI_FMI2 fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state);
LUGRI_FMI2 fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state);
LUGRI_FMI2 fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size);
LUGRI_FMI2 fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state,
                                            fmi2Byte serialized[], size_t size);
LUGRI_FMI2 fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serialized[],
                                              size_t size, fmi2FMUstate *state);
LUGRI_FMI2 fmi2Status fmi2GetDirectionalDerivative(fmi2Component c,
                                                   const fmi2ValueReference unknowns[],
                                                   size_t nUnknown,
                                                   const fmi2ValueReference knowns[], size_t nKnown,
                                                   const fmi2Real dvKnown[], fmi2Real dvUnknown[]);

/* ---- Model Exchange ---- */
LUGRI_FMI2 fmi2Status fmi2EnterEventMode(fmi2Component c);
LUGRI_FMI2 fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info);
LUGRI_FMI2 fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c);
LUGRI_FMI2 fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetPrior,
                                                  fmi2Boolean *enterEventMode,
                                                  fmi2Boolean *terminate);
LUGRI_FMI2 fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time);
LUGRI_FMI2 fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx);
LUGRI_FMI2 fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx);
LUGRI_FMI2 fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real g[], size_t ni);
LUGRI_FMI2 fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx);
LUGRI_FMI2 fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real nominal[],
                                                        size_t nx);

/* ---- Co-Simulation ---- */
LUGRI_FMI2 fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, LUGRI_VRS2,
                                                  const fmi2Integer order[],
                                                  const fmi2Real value[]);
LUGRI_FMI2 fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, LUGRI_VRS2,
                                                   const fmi2Integer order[], fmi2Real value[]);
LUGRI_FMI2 fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                 fmi2Real communicationStepSize, fmi2Boolean noSetPrior);
LUGRI_FMI2 fmi2Status fmi2CancelStep(fmi2Component c);
LUGRI_FMI2 fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value);
LUGRI_FMI2 fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value);
LUGRI_FMI2 fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s,
                                           fmi2Integer *value);
LUGRI_FMI2 fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s,
                                           fmi2Boolean *value);
LUGRI_FMI2 fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s,
                                          fmi2String *value);

#endif
