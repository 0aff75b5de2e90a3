/* solver_opts.c: solver settings, their defaults, names and bounds. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "lugre/sim.h"

static const char *const s_method_names[LUGRE_METHOD_COUNT] = {"bdf", "dopri5", "dirk", "rk4"};

const char *lugre_method_name(lugre_method m)
{
    return (m >= 0 && m < LUGRE_METHOD_COUNT) ? s_method_names[m] : NULL;
}

int lugre_method_from_name(const char *name, lugre_method *out)
{
    for (int i = 0; name && i < LUGRE_METHOD_COUNT; i++)
        if (strcmp(name, s_method_names[i]) == 0) {
            *out = (lugre_method)i;
            return LUGRE_OK;
        }
    return LUGRE_ENOTFOUND;
}

void lugre_solver_opts_default(lugre_solver_opts *o)
{
    memset(o, 0, sizeof *o);
    o->method = LUGRE_METHOD_BDF;
    o->dt = 0.01;
    o->rtol = 1e-6;
    o->atol = 1e-10; /* z is of the order Fs/sigma0: 2e-3 in the paper, 1.5e-5 in canudas1995 */
    o->max_step = 0;
    o->fixed_step = 0;
    o->max_internal_steps = 100000;
}

#define CHECK(cond, ...)                                                                           \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            snprintf(err, errlen, __VA_ARGS__);                                                    \
            return LUGRE_EINVAL;                                                                   \
        }                                                                                          \
    } while (0)

int lugre_solver_opts_validate(const lugre_solver_opts *o, char *err, size_t errlen)
{
    CHECK(o->method >= 0 && o->method < LUGRE_METHOD_COUNT,
          "method: unknown (bdf, dopri5, dirk, rk4)");
    /* a floor, since at dt of a few denormals the solvers step to NaN without an error */
    CHECK(isfinite(o->dt) && o->dt >= 1e-9 && o->dt <= 1e3, "dt = %g must be in [1e-9, 1000] s",
          o->dt);
    CHECK(isfinite(o->rtol) && o->rtol >= 1e-14 && o->rtol < 1, "rtol = %g must be in [1e-14, 1)",
          o->rtol);
    CHECK(isfinite(o->atol) && o->atol > 0 && o->atol <= 1, "atol = %g must be in (0, 1]", o->atol);
    CHECK(isfinite(o->max_step) && o->max_step >= 0, "max_step = %g must be >= 0 (0: none)",
          o->max_step);
    /* as for fixed_step: a subnormal max_step made the solvers' time arithmetic degenerate */
    CHECK(o->max_step == 0 || o->dt / o->max_step <= 1e7,
          "max_step = %g: more than 1e7 steps per dt (0: none)", o->max_step);
    CHECK(isfinite(o->fixed_step) && o->fixed_step >= 0 && o->fixed_step <= o->dt,
          "fixed_step = %g must be in [0, dt] (0: dt)", o->fixed_step);
    CHECK(o->fixed_step == 0 || o->dt / o->fixed_step <= 1e7,
          "fixed_step = %g: more than 1e7 steps per dt", o->fixed_step);
    CHECK(o->max_internal_steps >= 0 && o->max_internal_steps <= 1000000000L,
          "max_internal_steps = %ld must be in [0, 1e9] (0: 100000)", o->max_internal_steps);
    return LUGRE_OK;
}
