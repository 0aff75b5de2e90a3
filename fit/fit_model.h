/* fit_model.h: the model at a trace's sample times, as weighted residuals and their Jacobian
 * in the log parameters (fit_model.c); the fit's driver (fit_run.c) searches over it. */
#ifndef LUGRI_FIT_MODEL_H
#define LUGRI_FIT_MODEL_H

#include "fit.h"
#include "sensitivity.h"

typedef struct lugri_fit_model {
    const lugri_trace *tr;
    lugre_model base;
    int np;
    lugri_sens_param which[LUGRI_FIT_MAXP];
    int ncols;                /* columns fitted */
    int cols[LUGRI_FIT_NCOL]; /* their ids */
    double w[LUGRI_FIT_NCOL]; /* their weights */
    lugri_sens *sens;         /* with sensitivities (NULL when fd) */
    lugri_sens *plain;        /* without */
    long evaluations;         /* model runs */
    long step_budget;         /* solver steps one run may take (0: no limit) */
    long last_steps;          /* steps the last run took */
} lugri_fit_model;

int lugri_fit_model_init(lugri_fit_model *fm, const lugri_trace *tr, const lugre_model *base,
                         int np, const int *which, const double *w, double rtol, char *err,
                         size_t errlen);
void lugri_fit_model_free(lugri_fit_model *fm);

/* The residuals w_c (model - data) of the first nh samples with parameters p (log values q),
 * ordered sample by sample, column by column; with J (nh*ncols rows, np columns,
 * column-major, leading dimension ld) d r / d log p too. */
int lugri_fit_model_eval(lugri_fit_model *fm, const double *q, size_t nh, double *r, double *J,
                         int ld, char *err, size_t errlen);

/* The model's columns at every sample (out[c] for c measured; NaN after a failure). */
int lugri_fit_model_run(lugri_fit_model *fm, const double *q, double *out[LUGRI_FIT_NCOL],
                        char *err, size_t errlen);

#endif
