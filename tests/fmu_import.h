/* fmu_import.h: the project's own FMU importer, for test_fmu and bench_fmu: unpacks an FMU
 * with CMake's archiver, reads the token from its modelDescription.xml and dlopens its binary,
 * with the functions it calls looked up by name as any importer does. */
#ifndef LUGRI_TEST_FMU_IMPORT_H
#define LUGRI_TEST_FMU_IMPORT_H

#include <stddef.h>

#include "fmi2_api.h"
#include "fmi3_api.h"

#define FMU3_FUNCS(X)                                                                              \
    X(GetVersion)                                                                                  \
    X(SetDebugLogging)                                                                             \
    X(InstantiateCoSimulation)                                                                     \
    X(InstantiateModelExchange)                                                                    \
    X(FreeInstance)                                                                                \
    X(EnterInitializationMode)                                                                     \
    X(ExitInitializationMode)                                                                      \
    X(EnterConfigurationMode)                                                                      \
    X(ExitConfigurationMode)                                                                       \
    X(EnterEventMode)                                                                              \
    X(EnterStepMode)                                                                               \
    X(Terminate)                                                                                   \
    X(Reset)                                                                                       \
    X(GetFloat64)                                                                                  \
    X(SetFloat64)                                                                                  \
    X(GetInt64)                                                                                    \
    X(SetInt64)                                                                                    \
    X(SetInt32)                                                                                    \
    X(DoStep)                                                                                      \
    X(GetFMUState)                                                                                 \
    X(SetFMUState)                                                                                 \
    X(FreeFMUState)                                                                                \
    X(SerializedFMUStateSize)                                                                      \
    X(SerializeFMUState)                                                                           \
    X(DeserializeFMUState)                                                                         \
    X(GetContinuousStates)                                                                         \
    X(GetDirectionalDerivative)

#define FMU2_FUNCS(X)                                                                              \
    X(GetVersion)                                                                                  \
    X(Instantiate)                                                                                 \
    X(FreeInstance)                                                                                \
    X(SetupExperiment)                                                                             \
    X(EnterInitializationMode)                                                                     \
    X(ExitInitializationMode)                                                                      \
    X(Terminate)                                                                                   \
    X(Reset)                                                                                       \
    X(GetReal)                                                                                     \
    X(SetReal)                                                                                     \
    X(GetInteger)                                                                                  \
    X(SetInteger)                                                                                  \
    X(DoStep)                                                                                      \
    X(GetFMUstate)                                                                                 \
    X(SetFMUstate)                                                                                 \
    X(FreeFMUstate)                                                                                \
    X(SerializedFMUstateSize)                                                                      \
    X(SerializeFMUstate)                                                                           \
    X(DeSerializeFMUstate)                                                                         \
    X(GetRealStatus)                                                                               \
    X(GetDerivatives)

typedef struct fmu3 {
    void *dl;
    char dir[256];       /* where it was unpacked */
    char token[64];      /* instantiationToken of its modelDescription.xml */
    char resources[300]; /* file URI of dir/resources */
#define X(n) __typeof__(fmi3##n) *n;
    FMU3_FUNCS(X)
#undef X
} fmu3;

typedef struct fmu2 {
    void *dl;
    char dir[256];
    char token[64]; /* guid */
#define X(n) __typeof__(fmi2##n) *n;
    FMU2_FUNCS(X)
#undef X
} fmu2;

/* Unpacks fmu_path into a new temporary directory (cmake_path: CMake, whose `-E tar xf`
 * unpacks ZIPs) and sets dir; 0, or -1 with a reason on stderr. */
int fmu_unpack(const char *cmake_path, const char *fmu_path, char *dir, size_t dirlen);
/* The value of attribute attr in dir/modelDescription.xml, into buf; 0 or -1. */
int fmu_md_attr(const char *dir, const char *attr, char *buf, size_t len);

/* Unpack, read the token, dlopen binaries/PLATFORM/lugre_capsule.so, look every function
 * up; 0, or -1 with a reason on stderr. fmu*_close dlcloses and removes the directory. */
int fmu3_open(fmu3 *f, const char *cmake_path, const char *fmu_path);
void fmu3_close(fmu3 *f);
int fmu2_open(fmu2 *f, const char *cmake_path, const char *fmu_path);
void fmu2_close(fmu2 *f);

#endif
