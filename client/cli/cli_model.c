/* cli_model.c: checks of model and solver arguments before anything is sent, with the same
 * parameter table the server uses. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "suggest.h"

int cli_model_set(lugre_model *m, const char *flag, const char *assignment, char *err,
                  size_t errlen)
{
    if (strchr(assignment, '=') && suggest_param_unknown(flag, assignment, err, errlen))
        return LUGRE_ENOTFOUND;
    int rc = lugre_model_set(m, assignment, err, errlen);
    if (rc != LUGRE_OK && flag) {
        char why[512];
        snprintf(why, sizeof why, "%s", err);
        snprintf(err, errlen, "%s %s", flag, why);
    }
    return rc;
}

int cli_model_check(const char *preset, const cli_list *set, lugre_model *out, char *err,
                    size_t errlen)
{
    lugre_model m;
    int rc = lugre_model_preset(&m, preset ? preset : "paper-fig4", err, errlen);
    if (rc != LUGRE_OK) {
        size_t n = 0;
        const lugre_preset *p = lugre_presets(&n);
        const char *near = suggest_best_in(preset, p, n, sizeof *p);
        snprintf(err, errlen, "--preset %s: unknown preset%s%s%s (see 'lugre params')", preset,
                 near ? "; did you mean '" : "", near ? near : "", near ? "'?" : "");
        return rc;
    }
    for (size_t i = 0; set && i < set->n; i++) {
        rc = cli_model_set(&m, "--set", set->v[i], err, errlen);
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
            const char *names[LUGRE_METHOD_COUNT];
            for (int i = 0; i < LUGRE_METHOD_COUNT; i++)
                names[i] = lugre_method_name((lugre_method)i);
            const char *near = suggest_best(a->method, names, LUGRE_METHOD_COUNT);
            snprintf(err, errlen, "--method %s: want", a->method);
            for (int i = 0; i < LUGRE_METHOD_COUNT; i++) {
                size_t used = strlen(err);
                snprintf(err + used, errlen - used, "%s %s",
                         i == 0                        ? ""
                         : i + 1 == LUGRE_METHOD_COUNT ? " or"
                                                       : ",",
                         names[i]);
            }
            if (near) {
                size_t used = strlen(err);
                snprintf(err + used, errlen - used, "; did you mean '%s'?", near);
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
    o->max_internal_steps = (long)a->max_internal_steps;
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
