/* vars.h: the FMU's variables, derived from the core's parameter table (sim/params.c) so that
 * the binary and the generated modelDescription.xml cannot drift apart.
 *
 * Value references: 0 time, 1-5 the outputs x v F l z, 9 the solver method, and 10 + i the
 * parameter table's row i (law, the parameters, the inputs vp and u, the start state). */
#ifndef LUGRI_FMU_VARS_H
#define LUGRI_FMU_VARS_H

#include <stddef.h>
#include <stdint.h>

#include "lugre/sim.h"

typedef enum {
    LUGRI_CAUS_INDEPENDENT,
    LUGRI_CAUS_INPUT,
    LUGRI_CAUS_OUTPUT,
    LUGRI_CAUS_PARAMETER,
    LUGRI_CAUS_STRUCTURAL /* FMI 3 structuralParameter; FMI 2 writes a fixed parameter */
} lugri_causality;

typedef enum { LUGRI_VAR_CONTINUOUS, LUGRI_VAR_TUNABLE, LUGRI_VAR_FIXED } lugri_variability;

typedef enum {
    LUGRI_ROLE_TIME,
    LUGRI_ROLE_OUTPUT, /* index: lugri_output */
    LUGRI_ROLE_METHOD,
    LUGRI_ROLE_FIELD /* index: row of lugre_fields() */
} lugri_role;

typedef enum {
    LUGRI_OUT_X,
    LUGRI_OUT_V,
    LUGRI_OUT_F,
    LUGRI_OUT_L,
    LUGRI_OUT_Z,
    LUGRI_NOUT
} lugri_output;

typedef enum { LUGRI_ENUM_NONE, LUGRI_ENUM_LAW, LUGRI_ENUM_METHOD } lugri_enum;

#define LUGRI_VR_TIME   0u
#define LUGRI_VR_OUT0   1u
#define LUGRI_VR_METHOD 9u
#define LUGRI_VR_FIELD0 10u

typedef struct lugri_fmu_var {
    const char *name, *unit, *doc; /* unit "-" or NULL: none */
    uint32_t vr;
    lugri_role role;
    size_t index;
    lugri_enum enumeration;
    lugri_causality causality;
    lugri_variability variability;
    int has_start;
    double start;    /* paper-fig4 */
    int has_range;   /* min, max below */
    double min, max; /* closed range of the table; min_open: min itself refused */
    int min_open;
} lugri_fmu_var;

/* Number of variables (time included; FMI 2 leaves it out). */
size_t lugri_fmu_nvars(void);
/* Variable i in modelDescription order; 0, or -1 past the end. */
int lugri_fmu_var_at(size_t i, lugri_fmu_var *out);
/* The variable with value reference vr; 0, or -1 when there is none. */
int lugri_fmu_var_find(uint32_t vr, lugri_fmu_var *out);

/* Items of an enumeration: their count, and the name and description of item k (NULL past the
 * end); item k has the value k. */
int lugri_fmu_enum_count(lugri_enum e);
const char *lugri_fmu_enum_item(lugri_enum e, int k, const char **doc);

/* The instantiation token (FMI 3) / GUID (FMI 2): "{8-4-4-4-12 hex}", a hash of every
 * variable's name, reference, kind, unit, start and range and of the FMU's version, so that
 * a modelDescription.xml of another build is refused. buf: at least 39 bytes. */
void lugri_fmu_token(char *buf, size_t len);

#endif
