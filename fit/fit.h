/* fit.h: identification of the model's parameters from measured traces (lugre fit). A pure
 * library: it reads text it is given, never files; it allocates per fit, never per model
 * step. The CLI (client/cli/commands/cmd_fit.c) and the benchmark (bench/bench_fit.c) use it.
 *
 * The dynamic fit: weighted least squares of the model's x, v, l, F, z (those the trace has)
 * at the trace's sample times, the inputs vp and u held between samples; parameters searched
 * in log scale within bounds; Levenberg-Marquardt (MINPACK lmder) with the exact Jacobian from
 * CVODES forward sensitivities; a growing horizon and several starts against the local minima
 * of stick-slip traces. The static fit: Fc, Fs, vs, alpha, sigma2 from a Stribeck curve v,F.
 * docs/fit.md says why each piece is there. */
#ifndef LUGRI_FIT_H
#define LUGRI_FIT_H

#include <stddef.h>

#include "lugre/sim.h"

/* The measured columns, in this order everywhere. */
enum { LUGRI_FC_X = 0, LUGRI_FC_V, LUGRI_FC_L, LUGRI_FC_F, LUGRI_FC_Z, LUGRI_FIT_NCOL };
extern const char *const lugri_fit_col_names[LUGRI_FIT_NCOL];

#define LUGRI_FIT_MAXP 8

/* The parameters a fit can estimate (lugre_params members), by name. */
#define LUGRI_FIT_PARAMS "m, k, sigma0, sigma1, sigma2, Fc, Fs, vs, alpha, vd"
int lugri_fit_param_find(const char *name); /* -1: not one of them */
const char *lugri_fit_param_name(int id);
double lugri_fit_param_get(const lugre_params *p, int id);
void lugri_fit_param_set(lugre_params *p, int id, double value);

/* ---- traces (fit_trace.c) ---------------------------------------------------------------- */

typedef struct lugri_trace {
    size_t n;
    double *t;
    double *col[LUGRI_FIT_NCOL]; /* NULL: not measured */
    double *vp, *u;              /* NULL: from the model */
} lugri_trace;

/* Parses a trace CSV (header of `lugre simulate --csv`, or any subset with t; units in
 * brackets allowed). Refuses: no t, unknown or repeated columns, non-numeric, empty or
 * non-finite cells, rows of the wrong length, times that do not increase, fewer than 3
 * rows, no measured column. err names the line and column. */
int lugri_trace_parse(const char *text, size_t len, lugri_trace *out, char *err, size_t errlen);
void lugri_trace_free(lugri_trace *t);

/* A steady-state friction curve: columns v,F (one row per constant velocity). */
typedef struct lugri_curve {
    size_t n;
    double *v, *F;
} lugri_curve;
int lugri_curve_parse(const char *text, size_t len, lugri_curve *out, char *err, size_t errlen);
void lugri_curve_free(lugri_curve *c);

/* The noise of a sampled signal: the robust spread (1.4826 MAD) of each sample's deviation
 * from the straight line through its neighbours, divided by that deviation's own noise gain
 * sqrt(1 + a^2 + b^2). Slow signals do not count; jumps (breakaway) are outliers the median
 * ignores. 0 for a noise-free signal. (fit_noise.c) */
double lugri_noise_estimate(const double *t, const double *y, size_t n);

/* ---- the fit (fit_run.c) ----------------------------------------------------------------- */

typedef struct lugri_fit_progress {
    int stage, stages; /* growing horizon */
    double horizon;    /* [s] */
    int start;         /* which start of the first stage */
    int iterations, evaluations;
    double cost;
} lugri_fit_progress;

/* Returns nonzero to stop the fit (cancel). */
typedef int (*lugri_fit_progress_fn)(void *arg, const lugri_fit_progress *p);

typedef struct lugri_fit_spec {
    lugre_model model; /* the start: preset with --set */
    int np;
    int free[LUGRI_FIT_MAXP];                      /* lugri_sens_param ids */
    double lo[LUGRI_FIT_MAXP], hi[LUGRI_FIT_MAXP]; /* bounds, 0 < lo < start < hi */
    double weight[LUGRI_FIT_NCOL]; /* > 0: residual multiplier; 0: excluded; < 0: 1/noise */
    int starts;                    /* starts of the first stage (0: 8) */
    int stages;                    /* growing-horizon stages (0: 4; 1: the whole trace at once) */
    int max_iterations;            /* per LM run (0: 200) */
    double max_seconds;            /* 0: no limit */
    int fd_jacobian;               /* 1: lmdif (finite differences) instead of sensitivities */
    double rtol;                   /* model tolerance (0: 1e-8) */
    lugri_fit_progress_fn progress;
    void *progress_arg;
} lugri_fit_spec;

/* The default bounds of a parameter with start value p0: the parameter table's range, with a
 * zero lower end replaced by p0 / 1e6 and an upper end beyond p0 * 1e6 by that (a log scale
 * needs finite positive ends; twelve decades around the start are wider than any capsule). */
void lugri_fit_default_bounds(int param, double p0, double *lo, double *hi);

typedef struct lugri_fit_result {
    int np;
    double value[LUGRI_FIT_MAXP], start[LUGRI_FIT_MAXP];
    double stderr_[LUGRI_FIT_MAXP]; /* INFINITY when undetermined with no information */
    int bound[LUGRI_FIT_MAXP];      /* -1 at lo, +1 at hi, 0 inside */
    int determined[LUGRI_FIT_MAXP]; /* 0: the data cannot determine it */
    int partner[LUGRI_FIT_MAXP];    /* index of the most correlated other parameter, -1 none */
    double corr[LUGRI_FIT_MAXP][LUGRI_FIT_MAXP];
    double rms[LUGRI_FIT_NCOL];   /* NaN for columns not fitted */
    double noise[LUGRI_FIT_NCOL]; /* estimated from the data (NaN: column absent) */
    double weight[LUGRI_FIT_NCOL];
    double cost; /* sum of squared weighted residuals / (N - np): 1 at the noise floor */
    size_t n_residuals;
    int converged;
    char reason[256];
    int iterations, evaluations;
    double seconds;
    lugre_params params; /* the fitted parameters in full */
} lugri_fit_result;

/* Validates spec against the trace (names, bounds containing the start, a weighted column)
 * and runs the fit. LUGRE_EINVAL with err for a bad spec (usage); LUGRE_OK otherwise, with
 * res->converged saying whether it converged and res->reason why not. */
int lugri_fit_run(const lugri_trace *tr, const lugri_fit_spec *spec, lugri_fit_result *res,
                  char *err, size_t errlen);
/* The checks lugri_fit_run makes before it starts (LUGRE_EINVAL with err, or LUGRE_OK): for
 * a caller that must refuse a bad spec at once (the daemon's Fit request, fit_jobs.c). */
int lugri_fit_validate(const lugri_trace *tr, const lugri_fit_spec *spec, char *err, size_t errlen);

/* The model with params at the trace's times: out[c] (n values, for every column c the
 * trace measures; NULL entries skipped). For plots and tests. */
int lugri_fit_simulate(const lugri_trace *tr, const lugre_model *m, double *out[LUGRI_FIT_NCOL],
                       char *err, size_t errlen);

/* ---- the static fit (fit_stribeck.c) ----------------------------------------------------- */

#define LUGRI_STRIBECK_NP 5 /* Fc, Fs, vs, alpha, sigma2 */
typedef struct lugri_stribeck_result {
    double value[LUGRI_STRIBECK_NP], stderr_[LUGRI_STRIBECK_NP], start[LUGRI_STRIBECK_NP];
    int free[LUGRI_STRIBECK_NP];
    int determined[LUGRI_STRIBECK_NP];
    double rms, noise, cost;
    int converged, iterations, evaluations;
    char reason[256];
} lugri_stribeck_result;
extern const char *const lugri_stribeck_names[LUGRI_STRIBECK_NP];

/* Fits g(v) sgn v + sigma2 v to the curve; free[i] = 0 holds parameter i at the start (p). */
int lugri_stribeck_fit(const lugri_curve *c, const lugre_params *p,
                       const int is_free[LUGRI_STRIBECK_NP], lugri_stribeck_result *res, char *err,
                       size_t errlen);

/* ---- statistics (fit_stats.c) ------------------------------------------------------------ */

/* From the weighted Jacobian J (m rows, np columns, column-major) at the optimum and
 * s2 = residual sum of squares / (m - np): standard errors of the (log) parameters, the
 * correlation matrix, and which parameters are determined (relative error below 30 %, a
 * column that is neither zero nor a combination of the others). */
void lugri_fit_stats(const double *J, size_t m, int np, double s2, double se[LUGRI_FIT_MAXP],
                     double corr[LUGRI_FIT_MAXP][LUGRI_FIT_MAXP], int determined[LUGRI_FIT_MAXP],
                     int partner[LUGRI_FIT_MAXP]);

#endif
