/* vars.c: the FMU's variable list, built on the fly from the core's parameter table. */
#include "vars.h"

#include <stdio.h>
#include <string.h>

#ifndef LUGRE_FMU_VERSION
#define LUGRE_FMU_VERSION "0"
#endif

typedef struct s_out {
    const char *name, *unit, *doc;
} s_out;

/* The state and the friction force, as lugre_state and lugre_outputs name them. */
static const s_out s_outputs[LUGRI_NOUT] = {
    [LUGRI_OUT_X] = {"x", "m", "capsule position"},
    [LUGRI_OUT_V] = {"v", "m/s", "capsule velocity"},
    [LUGRI_OUT_F] = {"F", "N", "friction force on the capsule"},
    [LUGRI_OUT_L] = {"l", "m", "pulling-spring elongation"},
    [LUGRI_OUT_Z] = {"z", "m", "bristle deflection (LuGre internal state)"},
};

static const char *const s_method_docs[LUGRE_METHOD_COUNT] = {
    "CVODE variable-order BDF, Newton with the analytic Jacobian",
    "ARKODE explicit Dormand-Prince 5(4), adaptive",
    "ARKODE ESDIRK 4(3), adaptive, implicit",
    "classical RK4 at a fixed step (the communication step)",
};

size_t lugri_fmu_nvars(void)
{
    size_t n;
    lugre_fields(&n);
    return 1 + LUGRI_NOUT + 1 + n;
}

int lugri_fmu_var_at(size_t i, lugri_fmu_var *out)
{
    memset(out, 0, sizeof *out);
    if (i == 0) {
        *out = (lugri_fmu_var){.name = "time",
                               .unit = "s",
                               .doc = "simulation time",
                               .vr = LUGRI_VR_TIME,
                               .role = LUGRI_ROLE_TIME,
                               .causality = LUGRI_CAUS_INDEPENDENT,
                               .variability = LUGRI_VAR_CONTINUOUS};
        return 0;
    }
    i--;
    if (i < LUGRI_NOUT) {
        *out = (lugri_fmu_var){.name = s_outputs[i].name,
                               .unit = s_outputs[i].unit,
                               .doc = s_outputs[i].doc,
                               .vr = LUGRI_VR_OUT0 + (uint32_t)i,
                               .role = LUGRI_ROLE_OUTPUT,
                               .index = i,
                               .causality = LUGRI_CAUS_OUTPUT,
                               .variability = LUGRI_VAR_CONTINUOUS};
        return 0;
    }
    i -= LUGRI_NOUT;
    if (i == 0) {
        lugre_solver_opts o;
        lugre_solver_opts_default(&o);
        *out = (lugri_fmu_var){.name = "method",
                               .doc = "integration method (fixed before initialization)",
                               .vr = LUGRI_VR_METHOD,
                               .role = LUGRI_ROLE_METHOD,
                               .enumeration = LUGRI_ENUM_METHOD,
                               .causality = LUGRI_CAUS_STRUCTURAL,
                               .variability = LUGRI_VAR_FIXED,
                               .has_start = 1,
                               .start = (double)o.method,
                               .has_range = 1,
                               .min = 0,
                               .max = LUGRE_METHOD_COUNT - 1};
        return 0;
    }
    i--;
    size_t n;
    const lugre_field *fields = lugre_fields(&n);
    if (i >= n)
        return -1;
    const lugre_field *f = &fields[i];
    lugri_fmu_var v = {.name = f->name,
                       .unit = strcmp(f->unit, "-") == 0 ? NULL : f->unit,
                       .doc = f->doc,
                       .vr = LUGRI_VR_FIELD0 + (uint32_t)i,
                       .role = LUGRI_ROLE_FIELD,
                       .index = i,
                       .has_start = 1,
                       .start = f->def,
                       .has_range = 1,
                       .min = f->min,
                       .max = f->max,
                       .min_open = f->min_open};
    if (f->is_law) {
        /* the core could switch laws at a step boundary, but z's meaning changes with it:
         * fixed, as the solver method is */
        v.enumeration = LUGRI_ENUM_LAW;
        v.causality = LUGRI_CAUS_STRUCTURAL;
        v.variability = LUGRI_VAR_FIXED;
    } else if (f->kind == LUGRE_FIELD_INPUT) {
        v.causality = LUGRI_CAUS_INPUT;
        v.variability = LUGRI_VAR_CONTINUOUS;
    } else if (f->kind == LUGRE_FIELD_INIT) {
        v.causality = LUGRI_CAUS_PARAMETER; /* the start state: read once, at initialization */
        v.variability = LUGRI_VAR_FIXED;
    } else {
        v.causality = LUGRI_CAUS_PARAMETER; /* lugre_sim_configure: at the next step boundary */
        v.variability = LUGRI_VAR_TUNABLE;
    }
    *out = v;
    return 0;
}

int lugri_fmu_var_find(uint32_t vr, lugri_fmu_var *out)
{
    size_t i;
    if (vr == LUGRI_VR_TIME)
        i = 0;
    else if (vr >= LUGRI_VR_OUT0 && vr < LUGRI_VR_OUT0 + LUGRI_NOUT)
        i = 1 + (vr - LUGRI_VR_OUT0);
    else if (vr == LUGRI_VR_METHOD)
        i = 1 + LUGRI_NOUT;
    else if (vr >= LUGRI_VR_FIELD0)
        i = 2 + LUGRI_NOUT + (vr - LUGRI_VR_FIELD0);
    else
        return -1;
    return lugri_fmu_var_at(i, out);
}

int lugri_fmu_enum_count(lugri_enum e)
{
    return e == LUGRI_ENUM_LAW ? LUGRE_LAW_COUNT : e == LUGRI_ENUM_METHOD ? LUGRE_METHOD_COUNT : 0;
}

const char *lugri_fmu_enum_item(lugri_enum e, int k, const char **doc)
{
    if (k < 0 || k >= lugri_fmu_enum_count(e))
        return NULL;
    if (e == LUGRI_ENUM_LAW) {
        if (doc)
            *doc = lugre_law((lugre_law_id)k)->doc;
        return lugre_law_name((lugre_law_id)k);
    }
    if (doc)
        *doc = s_method_docs[k];
    return lugre_method_name((lugre_method)k);
}

/* FNV-1a, 64 bits */
static uint64_t s_hash(uint64_t h, const void *data, size_t n)
{
    const unsigned char *p = data;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h *= 0x100000001b3ull;
    }
    return h;
}

static uint64_t s_hash_str(uint64_t h, const char *s)
{
    return s_hash(h, s ? s : "", s ? strlen(s) + 1 : 1);
}

void lugri_fmu_token(char *buf, size_t len)
{
    uint64_t h[2] = {0xcbf29ce484222325ull, 0x84222325cbf29ce4ull};
    for (int k = 0; k < 2; k++) {
        h[k] = s_hash_str(h[k], "lugre-capsule " LUGRE_FMU_VERSION);
        lugri_fmu_var v;
        for (size_t i = 0; lugri_fmu_var_at(i, &v) == 0; i++) {
            char text[256];
            snprintf(text, sizeof text, "%u %d %d %d %d %.17g %.17g %.17g %d", v.vr, v.role,
                     v.enumeration, v.causality, v.variability, v.start, v.min, v.max, v.min_open);
            h[k] = s_hash_str(h[k], v.name);
            h[k] = s_hash_str(h[k], v.unit);
            h[k] = s_hash_str(h[k], text);
        }
    }
    snprintf(buf, len, "{%08x-%04x-%04x-%04x-%012llx}", (unsigned)(h[0] >> 32),
             (unsigned)(h[0] >> 16) & 0xffffu, (unsigned)h[0] & 0xffffu,
             (unsigned)(h[1] >> 48) & 0xffffu, (unsigned long long)(h[1] & 0xffffffffffffull));
}
