/* plant_sens.h: the plant's derivatives with respect to its parameters, for forward
 * sensitivities (sensitivity.c) and the fitting of parameters to measured traces. Internal to
 * the core.
 *
 * A parameter is named by its lugre_params member (lugri_sens_param). Derivatives are taken
 * with respect to log p, i.e. p df/dp: what a fit over log-scaled parameters needs, and
 * dimensionally the same as f. */
#ifndef LUGRI_PLANT_SENS_H
#define LUGRI_PLANT_SENS_H

#include "lugre/sim.h"

typedef enum lugri_sens_param {
    LUGRI_SP_M = 0,
    LUGRI_SP_K,
    LUGRI_SP_SIGMA0,
    LUGRI_SP_SIGMA1,
    LUGRI_SP_SIGMA2,
    LUGRI_SP_FC,
    LUGRI_SP_FS,
    LUGRI_SP_VS,
    LUGRI_SP_ALPHA,
    LUGRI_SP_VD,
    LUGRI_SP_COUNT
} lugri_sens_param;

/* The parameter of that lugre_params member name ("sigma0"), or -1 when it has no
 * sensitivity here (law, v_stick, v_reg, inputs and initial state). */
int lugri_sens_param_find(const char *name);
const char *lugri_sens_param_name(lugri_sens_param which);
double lugri_sens_param_get(const lugre_params *p, lugri_sens_param which);
void lugri_sens_param_set(lugre_params *p, lugri_sens_param which, double value);

/* p df/dp of the right-hand side at y (the lugre and dahl laws; 0 for the static law). */
void lugri_plant_dfdlogp(const lugre_params *p, const lugre_inputs *in,
                         const double y[LUGRE_NSTATE], lugri_sens_param which,
                         double dfdp[LUGRE_NSTATE]);
/* The friction force at y and p dF/dp there (at fixed state). */
double lugri_plant_force_dlogp(const lugre_params *p, const double y[LUGRE_NSTATE],
                               lugri_sens_param which);

#endif
