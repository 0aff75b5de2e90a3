/* integrator.h: one interface over SUNDIALS (CVODE BDF, ARKODE ERK and DIRK) and fixed-step
 * RK4, for any small ODE given as data. Internal to the core; the simulator and the tests use it.
 */
#ifndef LUGRI_INTEGRATOR_H
#define LUGRI_INTEGRATOR_H

#include "lugre/sim.h"

/* All callbacks return 0 ok, >0 recoverable, <0 fatal. J is row-major, dim x dim.
 * "Recoverable" is honoured where SUNDIALS can honour it: inside the Newton iterations of BDF
 * and DIRK the step is retried smaller. Elsewhere (every explicit stage of DOPRI5 and RK4,
 * ARKODE's full right-hand-side evaluations) SUNDIALS 6 cannot retry, and the advance fails
 * with LUGRE_ESOLVER: never a silently wrong value. */
typedef int (*lugri_ode_rhs_fn)(double t, const double *y, double *ydot, void *ctx);
typedef int (*lugri_ode_jac_fn)(double t, const double *y, double *J, void *ctx);
typedef int (*lugri_ode_roots_fn)(double t, const double *y, double *g, void *ctx);
/* Called after each accepted fixed step (RK4) with its size h: nonzero refuses the step. */
typedef int (*lugri_ode_check_fn)(double t, double h, const double *y, void *ctx);

typedef struct lugri_ode {
    int dim;
    lugri_ode_rhs_fn rhs;
    lugri_ode_jac_fn jac; /* NULL: difference quotients (implicit methods) */
    int nroots;
    lugri_ode_roots_fn roots; /* NULL when nroots = 0 */
    lugri_ode_check_fn check; /* NULL: none */
    void *ctx;
} lugri_ode;

#define LUGRI_INTEG_MAXDIM   8
#define LUGRI_INTEG_MAXROOTS 8

typedef struct lugri_integ lugri_integ;

int lugri_integ_new(lugri_integ **out, const lugri_ode *ode, const lugre_solver_opts *o, double t0,
                    const double *y0, char *err, size_t errlen);
void lugri_integ_destroy(lugri_integ **ip);

/* Restarts from (t0, y0): use after the right-hand side changed (new inputs or parameters). */
int lugri_integ_reinit(lugri_integ *it, double t0, const double *y0, char *err, size_t errlen);

/* Integrates towards tout. Returns 0 with *t = tout, 1 when it stopped at a root (*t the root
 * time, roots[i] = +1/-1 for each function that crossed rising/falling, 0 otherwise), or a
 * negative lugre_err. y receives the state at *t. */
int lugri_integ_advance(lugri_integ *it, double tout, double *t, double *y, int *roots, char *err,
                        size_t errlen);

void lugri_integ_work(const lugri_integ *it, lugre_work *w);
/* Solver steps taken so far, across re-inits (lugri_integ_work's steps, cheaper). */
long lugri_integ_steps(const lugri_integ *it);
/* The most solver steps the next advances may take each, in [1, max_internal_steps]; the
 * solver's own limit counts per advance, and an advance ends at every root. */
void lugri_integ_limit_steps(lugri_integ *it, long n);

#endif
