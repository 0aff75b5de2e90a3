/* observer.h: the LuGre friction observer of Canudas de Wit, Olsson, Astrom and Lischinsky
 * (1995), section 4, fed only with what a controller measures (x, v) and the model's
 * parameters:
 *
 *   z_hat' = v - sigma0 |v| / g(v) z_hat - L e        e = x - x_target (the paper's sign)
 *   F_hat  = sigma0 z_hat + sigma1 z_hat' + sigma2 v
 *
 * The -L e term is the paper's correction: it makes the loop from e to the estimation error
 * passive, which is what the convergence proof needs; with L = 0 the observer is the friction
 * model run open loop on the measured velocity.
 */
#ifndef LUGRI_OBSERVER_H
#define LUGRI_OBSERVER_H

#include "control.h"

typedef struct lugri_observer {
    lugre_params p;
    double L;      /* correction gain [1/s] */
    double z_hat;  /* estimated bristle deflection [m] */
    double x_prev; /* position at the previous update, NAN before the first */
} lugri_observer;

/* z_hat starts at z0 (0 for a capsule that starts relaxed, as every preset does). */
void lugri_observer_init(lugri_observer *o, const lugre_params *p, double L, double z0);

/* Advances z_hat over the h seconds that ended at the sample (x, v), with the position error
 * e at that sample, and returns F_hat there. */
double lugri_observer_update(lugri_observer *o, double x, double v, double e, double h);

/* F_hat at (v, e) for the current z_hat, without advancing it. */
double lugri_observer_force(const lugri_observer *o, double v, double e);

#endif
