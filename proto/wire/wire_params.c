/* wire_params.c: the model's parameter table (lugre_model) to and from repeated Param, and
 * "name=value" assignments as Param messages (wire.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wire.h"

size_t lugri_wire_params_count(void)
{
    size_t nf;
    lugre_fields(&nf);
    return nf;
}

void lugri_wire_params_to_msg(const lugre_model *model, Lugre__V1__Param *p, Lugre__V1__Param **v)
{
    size_t nf;
    const lugre_field *f = lugre_fields(&nf);
    for (size_t i = 0; i < nf; i++) {
        lugre__v1__param__init(&p[i]);
        p[i].name = (char *)f[i].name; /* static strings of the table: never freed */
        p[i].value = lugre_field_get(model, &f[i]);
        if (f[i].is_law) {
            const char *nm = lugre_law_name((lugre_law_id)(int)p[i].value);
            p[i].text = (char *)(nm ? nm : "");
        }
        v[i] = &p[i];
    }
}

void lugri_wire_params_from_msg(Lugre__V1__Param *const *params, size_t n, lugre_model *out)
{
    lugre_model_default(out);
    for (size_t i = 0; i < n; i++) {
        const Lugre__V1__Param *p = params[i];
        const lugre_field *f = p ? lugre_field_find(p->name) : NULL;
        if (!f)
            continue;
        if (f->is_law && p->text && *p->text) {
            lugre_law_id id;
            if (lugre_law_from_name(p->text, &id) == LUGRE_OK)
                lugre_field_set(out, f, (double)id);
        } else if (isfinite(p->value) &&
                   (!f->is_law || (p->value >= 0 && p->value < LUGRE_LAW_COUNT))) {
            lugre_field_set(out, f, p->value);
        }
    }
}

/* ---- the daemon's checked patch --------------------------------------------------------- */

static int s_kind_allowed(const lugre_field *f, int kinds)
{
    int bit = f->kind == LUGRE_FIELD_PARAM   ? LUGRI_WIRE_PATCH_PARAMS
              : f->kind == LUGRE_FIELD_INPUT ? LUGRI_WIRE_PATCH_INPUTS
                                             : LUGRI_WIRE_PATCH_INIT;
    return (kinds & bit) != 0;
}

/* Param p as the core's "name=value" (the core checks the range); LUGRE_EINVAL otherwise. */
static int s_assignment(const lugre_field *f, const Lugre__V1__Param *p, char *assign, size_t len,
                        char *err, size_t errlen)
{
    if (f->is_law && p->text && p->text[0]) {
        snprintf(assign, len, "%s=%.64s", f->name, p->text);
        return LUGRE_OK;
    }
    if (!isfinite(p->value)) {
        snprintf(err, errlen, "%s = %g: must be a finite number", f->name, p->value);
        return LUGRE_EINVAL;
    }
    if (f->is_law) {
        const char *ln = lugre_law_name((lugre_law_id)(int)p->value);
        if (!ln || p->value != floor(p->value)) {
            snprintf(err, errlen, "law = %g: unknown law (lugre, dahl, static)", p->value);
            return LUGRE_EINVAL;
        }
        snprintf(assign, len, "%s=%s", f->name, ln);
    } else {
        snprintf(assign, len, "%s=%.17g", f->name, p->value); /* %.17g round-trips a double */
    }
    return LUGRE_OK;
}

int lugri_wire_params_from_msg_checked(Lugre__V1__Param *const *params, size_t n, int kinds,
                                       lugre_model *m, char *field, size_t fieldlen, char *err,
                                       size_t errlen)
{
    if (n > LUGRI_WIRE_MAX_PARAMS) {
        snprintf(field, fieldlen, "params");
        snprintf(err, errlen, "%zu parameters: at most %d per request", n, LUGRI_WIRE_MAX_PARAMS);
        return LUGRE_EINVAL;
    }
    lugre_model work = *m;
    for (size_t i = 0; i < n; i++) {
        const Lugre__V1__Param *p = params[i];
        const char *name = p && p->name ? p->name : "";
        const lugre_field *f = lugre_field_find(name);
        snprintf(field, fieldlen, "params.%.80s", name);
        if (!f) {
            snprintf(err, errlen, "params[%zu]: unknown parameter '%.80s' (lugred --help-params)",
                     i, name);
            return LUGRE_ENOTFOUND;
        }
        if (!s_kind_allowed(f, kinds)) {
            snprintf(err, errlen, "%s: %s cannot be changed here%s", f->name,
                     f->kind == LUGRE_FIELD_INPUT ? "an input" : "an initial value",
                     f->kind == LUGRE_FIELD_INPUT ? " (use SetInputs)" : " (only at Create)");
            return LUGRE_EINVAL;
        }
        char assign[160];
        int rc = s_assignment(f, p, assign, sizeof assign, err, errlen);
        if (rc == LUGRE_OK)
            rc = lugre_model_set(&work, assign, err, errlen);
        if (rc != LUGRE_OK)
            return rc == LUGRE_ENOTFOUND ? LUGRE_EINVAL : rc;
    }
    int rc = lugre_model_validate(&work, err, errlen);
    if (rc != LUGRE_OK) {
        lugri_wire_field_from_message("params.", err, field, fieldlen);
        return rc;
    }
    field[0] = '\0';
    *m = work;
    return LUGRE_OK;
}

/* ---- "name=value" assignments ----------------------------------------------------------- */

/* Splits the copy at p of assignment i into w; LUGRE_EINVAL when it is not name=value. */
static int s_split(char *p, const char *orig, Lugre__V1__Param *w, char *err, size_t errlen)
{
    char *eq = strchr(p, '=');
    if (!eq || eq == p || eq[1] == '\0') {
        snprintf(err, errlen, "'%s': expected name=value", orig);
        return LUGRE_EINVAL;
    }
    *eq = '\0';
    lugre__v1__param__init(w);
    w->name = p;
    char *end = NULL;
    double v = strtod(eq + 1, &end);
    if (end && *end == '\0')
        w->value = v;
    else
        w->text = eq + 1;
    return LUGRE_OK;
}

int lugri_wire_assignments_to_msg(const char *const *set, size_t n, lugri_wire_params *pl,
                                  char *err, size_t errlen)
{
    memset(pl, 0, sizeof *pl);
    if (n == 0)
        return LUGRE_OK;
    if (!set) {
        snprintf(err, errlen, "no assignments given");
        return LUGRE_EINVAL;
    }
    size_t total = 0;
    for (size_t i = 0; i < n; i++) {
        if (!set[i]) {
            snprintf(err, errlen, "assignment %zu is NULL", i);
            return LUGRE_EINVAL;
        }
        total += strlen(set[i]) + 1;
    }
    pl->items = calloc(n, sizeof *pl->items);
    pl->ptrs = calloc(n, sizeof *pl->ptrs);
    pl->text = malloc(total);
    if (!pl->items || !pl->ptrs || !pl->text) {
        lugri_wire_params_free(pl);
        snprintf(err, errlen, "out of memory");
        return LUGRE_ENOMEM;
    }
    char *p = pl->text;
    for (size_t i = 0; i < n; i++) {
        size_t len = strlen(set[i]);
        memcpy(p, set[i], len + 1);
        if (s_split(p, set[i], &pl->items[i], err, errlen) != LUGRE_OK) {
            lugri_wire_params_free(pl);
            return LUGRE_EINVAL;
        }
        pl->ptrs[i] = &pl->items[i];
        p += len + 1;
    }
    pl->n = n;
    return LUGRE_OK;
}

void lugri_wire_params_free(lugri_wire_params *pl)
{
    free(pl->items);
    free(pl->ptrs);
    free(pl->text);
    memset(pl, 0, sizeof *pl);
}
