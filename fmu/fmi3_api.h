/* fmi3_api.h: the FMI 3.0 types and functions this FMU implements, declared here from the
 * specification (FMI 3.0.2, "Application Programming Interface"), not copied from the
 * standard's headers. The 75 functions of the standard's list are exported; those that a
 * Co-Simulation FMU without event mode does not support return fmi3Error. */
#ifndef LUGRI_FMI3_API_H
#define LUGRI_FMI3_API_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef void *fmi3Instance;
typedef void *fmi3InstanceEnvironment;
typedef void *fmi3FMUState;
typedef uint32_t fmi3ValueReference;
typedef float fmi3Float32;
typedef double fmi3Float64;
typedef int8_t fmi3Int8;
typedef uint8_t fmi3UInt8;
typedef int16_t fmi3Int16;
typedef uint16_t fmi3UInt16;
typedef int32_t fmi3Int32;
typedef uint32_t fmi3UInt32;
typedef int64_t fmi3Int64;
typedef uint64_t fmi3UInt64;
typedef bool fmi3Boolean;
typedef char fmi3Char;
typedef const fmi3Char *fmi3String;
typedef uint8_t fmi3Byte;
typedef const fmi3Byte *fmi3Binary;
typedef bool fmi3Clock;

typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;
typedef enum {
    fmi3Independent,
    fmi3Constant,
    fmi3Fixed,
    fmi3Tunable,
    fmi3Discrete,
    fmi3Dependent
} fmi3DependencyKind;
typedef enum {
    fmi3IntervalNotYetKnown,
    fmi3IntervalUnchanged,
    fmi3IntervalChanged
} fmi3IntervalQualifier;

typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment env, fmi3Status status,
                                       fmi3String category, fmi3String message);
typedef void (*fmi3ClockUpdateCallback)(fmi3InstanceEnvironment env);
typedef void (*fmi3IntermediateUpdateCallback)(fmi3InstanceEnvironment env, fmi3Float64 time,
                                               fmi3Boolean setRequested, fmi3Boolean getAllowed,
                                               fmi3Boolean stepFinished, fmi3Boolean canReturnEarly,
                                               fmi3Boolean *earlyReturnRequested,
                                               fmi3Float64 *earlyReturnTime);
typedef void (*fmi3LockPreemptionCallback)(void);
typedef void (*fmi3UnlockPreemptionCallback)(void);

#define LUGRI_FMI3 __attribute__((visibility("default")))
#define LUGRI_VRS  const fmi3ValueReference vrs[], size_t nvr

/* ---- common ---- */
LUGRI_FMI3 const char *fmi3GetVersion(void);
LUGRI_FMI3 fmi3Status fmi3SetDebugLogging(fmi3Instance inst, fmi3Boolean loggingOn,
                                          size_t nCategories, const fmi3String categories[]);
LUGRI_FMI3 fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token,
                                                     fmi3String resources, fmi3Boolean visible,
                                                     fmi3Boolean loggingOn,
                                                     fmi3InstanceEnvironment env,
                                                     fmi3LogMessageCallback log);
LUGRI_FMI3 fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference requiredIntermediateVariables[], size_t nRequired,
    fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
    fmi3IntermediateUpdateCallback intermediateUpdate);
LUGRI_FMI3 fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
    fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lock,
    fmi3UnlockPreemptionCallback unlock);
LUGRI_FMI3 void fmi3FreeInstance(fmi3Instance inst);
LUGRI_FMI3 fmi3Status fmi3EnterInitializationMode(fmi3Instance inst, fmi3Boolean toleranceDefined,
                                                  fmi3Float64 tolerance, fmi3Float64 startTime,
                                                  fmi3Boolean stopTimeDefined,
                                                  fmi3Float64 stopTime);
LUGRI_FMI3 fmi3Status fmi3ExitInitializationMode(fmi3Instance inst);
LUGRI_FMI3 fmi3Status fmi3EnterEventMode(fmi3Instance inst);
LUGRI_FMI3 fmi3Status fmi3Terminate(fmi3Instance inst);
LUGRI_FMI3 fmi3Status fmi3Reset(fmi3Instance inst);

/* Get and set for every scalar type: (instance, references, n, values, nValues). */
#define LUGRI_FMI3_GETSET(T, N)                                                                    \
    LUGRI_FMI3 fmi3Status fmi3Get##N(fmi3Instance inst, LUGRI_VRS, T values[], size_t nValues);    \
    LUGRI_FMI3 fmi3Status fmi3Set##N(fmi3Instance inst, LUGRI_VRS, const T values[],               \
                                     size_t nValues);
LUGRI_FMI3_GETSET(fmi3Float32, Float32)
LUGRI_FMI3_GETSET(fmi3Float64, Float64)
LUGRI_FMI3_GETSET(fmi3Int8, Int8)
LUGRI_FMI3_GETSET(fmi3UInt8, UInt8)
LUGRI_FMI3_GETSET(fmi3Int16, Int16)
LUGRI_FMI3_GETSET(fmi3UInt16, UInt16)
LUGRI_FMI3_GETSET(fmi3Int32, Int32)
LUGRI_FMI3_GETSET(fmi3UInt32, UInt32)
LUGRI_FMI3_GETSET(fmi3Int64, Int64)
LUGRI_FMI3_GETSET(fmi3UInt64, UInt64)
LUGRI_FMI3_GETSET(fmi3Boolean, Boolean)
LUGRI_FMI3_GETSET(fmi3String, String)
#undef LUGRI_FMI3_GETSET
LUGRI_FMI3 fmi3Status fmi3GetBinary(fmi3Instance inst, LUGRI_VRS, size_t valueSizes[],
                                    fmi3Binary values[], size_t nValues);
LUGRI_FMI3 fmi3Status fmi3SetBinary(fmi3Instance inst, LUGRI_VRS, const size_t valueSizes[],
                                    const fmi3Binary values[], size_t nValues);
LUGRI_FMI3 fmi3Status fmi3GetClock(fmi3Instance inst, LUGRI_VRS, fmi3Clock values[]);
LUGRI_FMI3 fmi3Status fmi3SetClock(fmi3Instance inst, LUGRI_VRS, const fmi3Clock values[]);

LUGRI_FMI3 fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance inst, fmi3ValueReference vr,
                                                          size_t *n);
LUGRI_FMI3 fmi3Status fmi3GetVariableDependencies(fmi3Instance inst, fmi3ValueReference dependent,
                                                  size_t elementIndicesOfDependent[],
                                                  fmi3ValueReference independents[],
                                                  size_t elementIndicesOfIndependents[],
                                                  fmi3DependencyKind kinds[], size_t n);

LUGRI_FMI3 fmi3Status fmi3GetFMUState(fmi3Instance inst, fmi3FMUState *state);
LUGRI_FMI3 fmi3Status fmi3SetFMUState(fmi3Instance inst, fmi3FMUState state);
LUGRI_FMI3 fmi3Status fmi3FreeFMUState(fmi3Instance inst, fmi3FMUState *state);
LUGRI_FMI3 fmi3Status fmi3SerializedFMUStateSize(fmi3Instance inst, fmi3FMUState state,
                                                 size_t *size);
LUGRI_FMI3 fmi3Status fmi3SerializeFMUState(fmi3Instance inst, fmi3FMUState state,
                                            fmi3Byte serialized[], size_t size);
LUGRI_FMI3 fmi3Status fmi3DeserializeFMUState(fmi3Instance inst, const fmi3Byte serialized[],
                                              size_t size, fmi3FMUState *state);

/* Directional and adjoint derivatives: (unknowns, knowns, seed, sensitivity). */
#define LUGRI_FMI3_DERIV(N)                                                                        \
    LUGRI_FMI3 fmi3Status N(fmi3Instance inst, const fmi3ValueReference unknowns[],                \
                            size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,   \
                            const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[],     \
                            size_t nSensitivity);
LUGRI_FMI3_DERIV(fmi3GetDirectionalDerivative)
LUGRI_FMI3_DERIV(fmi3GetAdjointDerivative)
#undef LUGRI_FMI3_DERIV

LUGRI_FMI3 fmi3Status fmi3EnterConfigurationMode(fmi3Instance inst);
LUGRI_FMI3 fmi3Status fmi3ExitConfigurationMode(fmi3Instance inst);

/* ---- clocks ---- */
LUGRI_FMI3 fmi3Status fmi3GetIntervalDecimal(fmi3Instance inst, LUGRI_VRS, fmi3Float64 intervals[],
                                             fmi3IntervalQualifier qualifiers[]);
LUGRI_FMI3 fmi3Status fmi3GetIntervalFraction(fmi3Instance inst, LUGRI_VRS, fmi3UInt64 counters[],
                                              fmi3UInt64 resolutions[],
                                              fmi3IntervalQualifier qualifiers[]);
LUGRI_FMI3 fmi3Status fmi3GetShiftDecimal(fmi3Instance inst, LUGRI_VRS, fmi3Float64 shifts[]);
LUGRI_FMI3 fmi3Status fmi3GetShiftFraction(fmi3Instance inst, LUGRI_VRS, fmi3UInt64 counters[],
                                           fmi3UInt64 resolutions[]);
LUGRI_FMI3 fmi3Status fmi3SetIntervalDecimal(fmi3Instance inst, LUGRI_VRS,
                                             const fmi3Float64 intervals[]);
LUGRI_FMI3 fmi3Status fmi3SetIntervalFraction(fmi3Instance inst, LUGRI_VRS,
                                              const fmi3UInt64 counters[],
                                              const fmi3UInt64 resolutions[]);
LUGRI_FMI3 fmi3Status fmi3SetShiftDecimal(fmi3Instance inst, LUGRI_VRS, const fmi3Float64 shifts[]);
LUGRI_FMI3 fmi3Status fmi3SetShiftFraction(fmi3Instance inst, LUGRI_VRS,
                                           const fmi3UInt64 counters[],
                                           const fmi3UInt64 resolutions[]);
LUGRI_FMI3 fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance inst);
LUGRI_FMI3 fmi3Status fmi3UpdateDiscreteStates(fmi3Instance inst, fmi3Boolean *needUpdate,
                                               fmi3Boolean *terminate, fmi3Boolean *nominalsChanged,
                                               fmi3Boolean *valuesChanged,
                                               fmi3Boolean *nextEventTimeDefined,
                                               fmi3Float64 *nextEventTime);

/* ---- Model Exchange ---- */
LUGRI_FMI3 fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance inst);
LUGRI_FMI3 fmi3Status fmi3CompletedIntegratorStep(fmi3Instance inst, fmi3Boolean noSetPrior,
                                                  fmi3Boolean *enterEventMode,
                                                  fmi3Boolean *terminate);
LUGRI_FMI3 fmi3Status fmi3SetTime(fmi3Instance inst, fmi3Float64 time);
LUGRI_FMI3 fmi3Status fmi3SetContinuousStates(fmi3Instance inst, const fmi3Float64 x[], size_t n);
LUGRI_FMI3 fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance inst, fmi3Float64 dx[],
                                                        size_t n);
LUGRI_FMI3 fmi3Status fmi3GetEventIndicators(fmi3Instance inst, fmi3Float64 g[], size_t n);
LUGRI_FMI3 fmi3Status fmi3GetContinuousStates(fmi3Instance inst, fmi3Float64 x[], size_t n);
LUGRI_FMI3 fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance inst, fmi3Float64 nominals[],
                                                        size_t n);
LUGRI_FMI3 fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance inst, size_t *n);
LUGRI_FMI3 fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance inst, size_t *n);

/* ---- Co-Simulation ---- */
LUGRI_FMI3 fmi3Status fmi3EnterStepMode(fmi3Instance inst);
LUGRI_FMI3 fmi3Status fmi3GetOutputDerivatives(fmi3Instance inst, LUGRI_VRS,
                                               const fmi3Int32 orders[], fmi3Float64 values[],
                                               size_t nValues);
LUGRI_FMI3 fmi3Status fmi3DoStep(fmi3Instance inst, fmi3Float64 currentCommunicationPoint,
                                 fmi3Float64 communicationStepSize, fmi3Boolean noSetPrior,
                                 fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminate,
                                 fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime);

/* ---- Scheduled Execution ---- */
LUGRI_FMI3 fmi3Status fmi3ActivateModelPartition(fmi3Instance inst, fmi3ValueReference clock,
                                                 fmi3Float64 activationTime);

#endif
