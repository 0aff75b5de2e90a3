/* instance.h: one FMU instance over the core (lugre/sim.h), shared by the FMI 3 and FMI 2
 * front ends: the mode the importer has put it in, the values it set, the simulator, and the
 * FMU state as one plain struct. Every call checks its input and the mode, and on refusal
 * logs a one-line reason through the front end's logger and leaves the instance as it was. */
#ifndef LUGRI_FMU_INSTANCE_H
#define LUGRI_FMU_INSTANCE_H

#include <stdint.h>

#include "lugre/sim.h"
#include "vars.h"

typedef enum {
    LUGRI_MODE_INSTANTIATED,
    LUGRI_MODE_CONFIGURATION,
    LUGRI_MODE_INITIALIZATION,
    LUGRI_MODE_STEP,
    LUGRI_MODE_TERMINATED
} lugri_mode;

/* error: 1 for an error, 0 for a warning. */
typedef void (*lugri_log_fn)(void *ctx, int error, const char *msg);

typedef struct lugri_fmu {
    int fmi_version; /* 2 or 3: structural parameters are set in FMI 2's initialization */
    lugri_mode mode;
    lugre_model model;      /* start values, and the parameters as last set */
    lugre_solver_opts opts; /* dt: the communication step size of the current segment */
    lugre_sim *sim;         /* from exit-initialization on */
    double t_seg;           /* FMU time of the simulator's t = 0 (see instance.c) */
    int params_dirty;       /* model.p changed since the last step */
    lugri_log_fn log;
    void *log_ctx;
    struct lugri_fmu_slot *states; /* FMU states handed out, not freed yet (states.c) */
} lugri_fmu;

/* The FMU state: plain data, serialized as bytes behind a header. */
typedef struct lugri_fmu_state {
    lugri_mode mode;
    lugre_model model;
    lugre_solver_opts opts;
    double t_seg;
    int params_dirty;
    lugre_sim_saved core;
} lugri_fmu_state;

void lugri_fmu_init(lugri_fmu *f, int fmi_version, lugri_log_fn log, void *ctx);
/* Frees the simulator and the FMU states the importer did not free. */
void lugri_fmu_free(lugri_fmu *f);
/* Logs an error through the instance's logger (printf format); returns -1. */
int lugri_fmu_fail(lugri_fmu *f, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Back to the state after instantiation: defaults, no simulator. */
void lugri_fmu_reset(lugri_fmu *f);

/* Values by reference: reals for Float64 variables, integers for the enumerations. 0 or -1. */
int lugri_fmu_get_real(lugri_fmu *f, uint32_t vr, double *out);
int lugri_fmu_set_real(lugri_fmu *f, uint32_t vr, double value);
int lugri_fmu_get_int(lugri_fmu *f, uint32_t vr, int64_t *out);
int lugri_fmu_set_int(lugri_fmu *f, uint32_t vr, int64_t value);
/* The same over arrays, after a check that they are not NULL when nvr > 0. */
int lugri_fmu_check_values(lugri_fmu *f, const void *vr, size_t nvr, const void *values);
int lugri_fmu_get_reals(lugri_fmu *f, const uint32_t vr[], size_t nvr, double out[]);
int lugri_fmu_set_reals(lugri_fmu *f, const uint32_t vr[], size_t nvr, const double values[]);
int lugri_fmu_get_ints(lugri_fmu *f, const uint32_t vr[], size_t nvr, int64_t out[]);
int lugri_fmu_set_ints(lugri_fmu *f, const uint32_t vr[], size_t nvr, const int64_t values[]);
/* A get or set of a type no variable has: fine for no references, else an error. */
int lugri_fmu_no_type(lugri_fmu *f, size_t nvr, const char *type);
/* The categories of SetDebugLogging (fn: the caller's name, for the message). */
int lugri_fmu_check_categories(lugri_fmu *f, const char *fn, size_t n, const char *const cats[]);

int lugri_fmu_enter_config(lugri_fmu *f);
int lugri_fmu_exit_config(lugri_fmu *f);
int lugri_fmu_enter_init(lugri_fmu *f, int tolerance_defined, double tolerance, double start_time);
int lugri_fmu_exit_init(lugri_fmu *f);
/* One communication step [t, t + h]; *t_end: the time reached (t when refused). */
int lugri_fmu_do_step(lugri_fmu *f, double t, double h, double *t_end);
int lugri_fmu_terminate(lugri_fmu *f);
double lugri_fmu_time(const lugri_fmu *f);

int lugri_fmu_get_state(lugri_fmu *f, lugri_fmu_state *out);
int lugri_fmu_set_state(lugri_fmu *f, const lugri_fmu_state *st);
/* Serialized: a header (magic, format, size, token) and the state's bytes. */
size_t lugri_fmu_serialized_size(void);
int lugri_fmu_serialize(lugri_fmu *f, const lugri_fmu_state *st, void *buf, size_t size);
int lugri_fmu_deserialize(lugri_fmu *f, const void *buf, size_t size, lugri_fmu_state *out);

#endif
