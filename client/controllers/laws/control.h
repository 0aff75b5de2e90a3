/* control.h: what a controller may see of the plant, and small helpers shared by the laws.
 *
 * The measurement has no z on purpose: the bristle deflection is internal to the friction
 * and no sensor gives it. A law that needs it must estimate it (observer.h). */
#ifndef LUGRI_CONTROL_H
#define LUGRI_CONTROL_H

#include "lugre/sim.h"

/* One sample as a controller sees it: the state after a step and the inputs held during it. */
typedef struct ctl_meas {
    double t;  /* [s] */
    double x;  /* capsule position [m] */
    double v;  /* capsule velocity [m/s] */
    double l;  /* spring elongation [m] */
    double vp; /* pulling velocity in force over the step that ended at t [m/s] */
    double u;  /* external force in force over that step [N] */
} ctl_meas;

/* Clamps a to [-lim, lim] (lim >= 0). */
double ctl_sat(double a, double lim);
/* -1, 0 or +1. */
double ctl_sgn(double a);
/* The Stribeck curve g(v) of the law in p: Fc for Dahl, lugre_g() otherwise. */
double ctl_g(const lugre_params *p, double v);
/* The micro damping sigma1(v) of the model: sigma1 exp(-(v/vd)^2) when vd > 0. */
double ctl_sigma1(const lugre_params *p, double v);

#endif
