/* cli_model.c: checks of model and solver arguments before anything is sent, with the same
 * parameter table the server uses. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"

int cli_model_check(const char *preset, const cli_list *set, lugre_model *out, char *err,
                    size_t errlen)
{
    lugre_model m;
    int rc = lugre_model_preset(&m, preset ? preset : "paper-fig4", err, errlen);
    if (rc != LUGRE_OK) {
        size_t n = 0;
        const lugre_preset *p = lugre_presets(&n);
        size_t used = strlen(err);
        used += (size_t)snprintf(err + used, used < errlen ? errlen - used : 0, " (one of");
        for (size_t i = 0; i < n && used < errlen; i++)
            used += (size_t)snprintf(err + used, errlen - used, " %s", p[i].name);
        if (used < errlen)
            snprintf(err + used, errlen - used, ")");
        return rc;
    }
    for (size_t i = 0; set && i < set->n; i++) {
        rc = lugre_model_set(&m, set->v[i], err, errlen);
        if (rc != LUGRE_OK)
            return rc;
    }
    rc = lugre_model_validate(&m, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    if (out)
        *out = m;
    return LUGRE_OK;
}

int cli_solver_from_args(const cli_solver_args *a, lugre_solver_opts *o, char *err, size_t errlen)
{
    memset(o, 0, sizeof *o);
    if (a->method) {
        lugre_method m;
        if (lugre_method_from_name(a->method, &m) != LUGRE_OK) {
            snprintf(err, errlen, "--method: '%s' is not one of", a->method);
            for (int i = 0; i < LUGRE_METHOD_COUNT; i++) {
                size_t used = strlen(err);
                snprintf(err + used, errlen - used, " %s", lugre_method_name((lugre_method)i));
            }
            return LUGRE_EINVAL;
        }
        o->method = m;
    }
    struct {
        const char *name;
        double v;
    } pos[] = {{"dt", a->dt},
               {"rtol", a->rtol},
               {"atol", a->atol},
               {"max-step", a->max_step},
               {"fixed-step", a->fixed_step}};
    for (size_t i = 0; i < sizeof pos / sizeof pos[0]; i++)
        if (pos[i].v < 0) {
            snprintf(err, errlen, "--%s: must be positive", pos[i].name);
            return LUGRE_EINVAL;
        }
    o->dt = a->dt;
    o->rtol = a->rtol;
    o->atol = a->atol;
    o->max_step = a->max_step;
    o->fixed_step = a->fixed_step;
    return LUGRE_OK;
}

uint64_t cli_steps_to(double until, double dt)
{
    if (!(until > 0) || !(dt > 0))
        return 0;
    double r = until / dt;
    double n = nearbyint(r);
    if (fabs(r - n) <= 1e-9 * (r > 1 ? r : 1))
        return (uint64_t)n;
    return (uint64_t)ceil(r);
}
