/* integrator.h: one interface over SUNDIALS (CVODE BDF, ARKODE ERK and DIRK) and fixed-step
 * RK4, for any small ODE given as data. Internal to the core; the simulator and the tests use it. */
#ifndef LUGRE_INTEGRATOR_H
#define LUGRE_INTEGRATOR_H

#include "lugre/sim.h"

/* All callbacks return 0 ok, >0 recoverable, <0 fatal. J is row-major, dim x dim.
 * "Recoverable" is honoured where SUNDIALS can honour it: inside the Newton iterations of BDF
 * and DIRK the step is retried smaller. Elsewhere (every explicit stage of DOPRI5 and RK4,
 * ARKODE's full right-hand-side evaluations) SUNDIALS 6 cannot retry, and the advance fails
 * with LUGRE_ESOLVER: never a silently wrong value. */
typedef int (*lugre_ode_rhs_fn)(double t, const double *y, double *ydot, void *ctx);
typedef int (*lugre_ode_jac_fn)(double t, const double *y, double *J, void *ctx);
typedef int (*lugre_ode_roots_fn)(double t, const double *y, double *g, void *ctx);
/* Called after each accepted fixed step (RK4) with its size h: nonzero refuses the step. */
typedef int (*lugre_ode_check_fn)(double t, double h, const double *y, void *ctx);

typedef struct lugre_ode {
    int dim;
    lugre_ode_rhs_fn rhs;
    lugre_ode_jac_fn jac;     /* NULL: difference quotients (implicit methods) */
    int nroots;
    lugre_ode_roots_fn roots; /* NULL when nroots = 0 */
    lugre_ode_check_fn check; /* NULL: none */
    void *ctx;
} lugre_ode;

#define LUGRE_INTEG_MAXDIM 8
#define LUGRE_INTEG_MAXROOTS 8

typedef struct lugre_integ lugre_integ;

int lugre_integ_new(lugre_integ **out, const lugre_ode *ode, const lugre_solver_opts *o, double t0,
                    const double *y0, char *err, size_t errlen);
void lugre_integ_destroy(lugre_integ **ip);

/* Restarts from (t0, y0): use after the right-hand side changed (new inputs or parameters). */
int lugre_integ_reinit(lugre_integ *it, double t0, const double *y0, char *err, size_t errlen);

/* Integrates towards tout. Returns 0 with *t = tout, 1 when it stopped at a root (*t the root
 * time, roots[i] = +1/-1 for each function that crossed rising/falling, 0 otherwise), or a
 * negative lugre_err. y receives the state at *t. */
int lugre_integ_advance(lugre_integ *it, double tout, double *t, double *y, int *roots, char *err,
                        size_t errlen);

void lugre_integ_work(const lugre_integ *it, lugre_work *w);

#endif
