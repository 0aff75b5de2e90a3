/* cli_model.c: checks of model arguments before anything is sent, with the same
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
