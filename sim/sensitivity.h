/* sensitivity.h: the plant with forward sensitivities (CVODES): the state y(t) and
 * S_j(t) = dy/d log p_j for the chosen parameters, for fitting parameters to measured traces.
 * Internal to the core (the fitting library in fit/ uses it). All memory is taken in
 * lugri_sens_new(); starting and advancing allocate nothing. */
#ifndef LUGRI_SENSITIVITY_H
#define LUGRI_SENSITIVITY_H

#include "plant_sens.h"

#define LUGRI_SENS_MAXP 8

typedef struct lugri_sens_opts {
    double rtol, atol;    /* the states' tolerances (0: 1e-8, 1e-10) */
    double rtol_s;        /* the sensitivities' relative tolerance (0: 1e-6) */
    long max_steps;       /* solver steps per advance (0: 200000) */
    int no_sensitivities; /* 1: the state only (a model run for finite differences) */
} lugri_sens_opts;

typedef struct lugri_sens lugri_sens;

/* np parameters (0..LUGRI_SENS_MAXP) named in which[]. */
int lugri_sens_new(lugri_sens **out, int np, const lugri_sens_param *which,
                   const lugri_sens_opts *o, char *err, size_t errlen);
void lugri_sens_destroy(lugri_sens **sp);

/* Starts afresh at (t0, x0) with these parameters and inputs; the sensitivities start at 0
 * (the initial state does not depend on the parameters). */
int lugri_sens_start(lugri_sens *s, const lugre_params *p, const lugre_inputs *in, double t0,
                     const double y0[LUGRE_NSTATE], char *err, size_t errlen);
/* New inputs from the current time on (held): a restart there when they changed. */
int lugri_sens_set_inputs(lugri_sens *s, const lugre_inputs *in, char *err, size_t errlen);
/* Integrates to tout; y receives the state, S (np rows of LUGRE_NSTATE, NULL allowed) the
 * sensitivities, and F / dF (NULL allowed) the friction force and its sensitivities. */
int lugri_sens_advance(lugri_sens *s, double tout, double y[LUGRE_NSTATE], double *S, double *F,
                       double *dF, char *err, size_t errlen);
/* Solver steps since lugri_sens_new(). */
long lugri_sens_steps(const lugri_sens *s);

#endif
