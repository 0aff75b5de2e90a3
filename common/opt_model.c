/* opt_model.c: see opt_model.h. */
#include <stdio.h>
#include <string.h>

#include "opt_model.h"
#include "suggest.h"

int opt_model_set(lugre_model *m, const char *flag, const char *assignment, char *err,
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

int opt_model_check(const char *preset, const opt_list *set, lugre_model *out, char *err,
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
        rc = opt_model_set(&m, "--set", set->v[i], err, errlen);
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
