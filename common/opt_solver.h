/* opt_solver.h: the solver options of every program that makes a session (lugre create,
 * simulate and sweep, the controllers), declared once as a fragment of option rows: their
 * names, bounds (the core's, lugre_solver_opts_validate()), help and error texts are the same
 * everywhere because there is one copy. A program splices OPT_SOLVER_ROWS into its table and
 * hands the filled opt_solver to opt_solver_to(). */
#ifndef LUGRI_COMMON_OPT_SOLVER_H
#define LUGRI_COMMON_OPT_SOLVER_H

#include <stdint.h>

#include "lugre/sim.h"
#include "opt.h"

/* What the rows fill in; a zero field (an option not given) is the daemon's default. */
typedef struct opt_solver {
    double dt, rtol, atol, max_step, fixed_step;
    uint64_t max_internal_steps;
    int method; /* index into opt_solver_methods, which is lugre_method's order */
} opt_solver;

/* "bdf", "dopri5", "dirk", "rk4", NULL: the choices of --method. */
extern const char *const opt_solver_methods[];

/* The core's default communication step, as the commands that leave it to the daemon show it
 * (a test checks it against lugre_solver_opts_default()). */
#define OPT_SOLVER_DT_DEFAULT "0.01"

/* The rows, bound to the opt_solver *s; dt_def is the text of the program's default dt
 * (OPT_SOLVER_DT_DEFAULT, or a controller's own), shown in --help. */
#define OPT_SOLVER_ROWS(s, dt_def)                                                                 \
    {ROW_DBL("dt", &(s)->dt, "S",                                                                  \
             "communication step [s]: the inputs are held over it, one sample each"),              \
     ROW_DEF(dt_def), .flags = OPT_BOUNDED | OPT_SHOW_DEF, .min = 1e-9, .max = 1e3},               \
        {ROW_ENUM("method", &(s)->method, opt_solver_methods, "M",                                 \
                  "solver: bdf, dopri5, dirk or rk4 (default bdf)")},                              \
        {ROW_DBL("rtol", &(s)->rtol, "R",                                                          \
                 "relative tolerance of bdf, dopri5 and dirk (default 1e-6)"),                     \
         .flags = OPT_BOUNDED | OPT_MAX_OPEN, .min = 1e-14, .max = 1},                             \
        {ROW_DBL("atol", &(s)->atol, "A",                                                          \
                 "absolute tolerance of bdf, dopri5 and dirk (default 1e-10)"),                    \
         .flags = OPT_BOUNDED | OPT_MIN_OPEN, .min = 0, .max = 1},                                 \
        {ROW_DBL("max-step", &(s)->max_step, "S", "largest internal step [s] (default: none)"),    \
         ROW_POSITIVE},                                                                            \
        {ROW_DBL("fixed-step", &(s)->fixed_step, "S",                                              \
                 "rk4's internal step [s], at most dt (default dt)"),                              \
         ROW_POSITIVE},                                                                            \
    {                                                                                              \
        ROW_UINT("max-internal-steps", &(s)->max_internal_steps, "N",                              \
                 "most solver steps one communication step may take, stick/slip stops "            \
                 "included (default 100000, at most the daemon's --max-internal-steps)"),          \
            ROW_RANGE(1, 1000000000)                                                               \
    }

/* The session's solver options from the rows: zero fields stay zero (the daemon's default). */
void opt_solver_to(const opt_solver *a, lugre_solver_opts *o);

/* The option of a request field the daemon names in an error, into out: "solver.max_step"
 * (or "solver.max_step.x"): "--max-step", from the rows' names; "solver" alone: every row. 0,
 * or -1 for a field that is not one of the solver's. */
int opt_solver_flag(const char *field, char *out, size_t len);

#endif
