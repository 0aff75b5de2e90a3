/* wire_fit_spec.c: see wire_fit_spec.h. Every message names the offending field and starts
 * with "fit: ", as `lugre fit` says it. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wire_fit_spec.h"

#define S_COLS "t, x, v, l, F, z, vp, u"

typedef struct s_out {
    char *field, *err;
    size_t fieldlen, errlen;
} s_out;

static int s_fail(const s_out *o, int rc, const char *field, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static int s_fail(const s_out *o, int rc, const char *field, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(o->err, o->errlen, fmt, ap);
    va_end(ap);
    snprintf(o->field, o->fieldlen, "%s", field);
    return rc;
}

/* ---- the spec --------------------------------------------------------------------------- */

static int s_free_index(const lugri_fit_spec *fs, int id)
{
    for (int j = 0; j < fs->np; j++)
        if (fs->free[j] == id)
            return j;
    return -1;
}

static int s_free(const s_out *o, const Lugre__V1__Fit *q, lugri_fit_spec *fs)
{
    if (q->n_free == 0)
        return s_fail(o, LUGRE_EINVAL, "free", "fit: no parameter to estimate");
    if (q->n_free > LUGRI_FIT_MAXP)
        return s_fail(o, LUGRE_EINVAL, "free", "fit: %zu free parameters, at most %d", q->n_free,
                      LUGRI_FIT_MAXP);
    for (size_t i = 0; i < q->n_free; i++) {
        const char *name = q->free[i] ? q->free[i] : "";
        int id = lugri_fit_param_find(name);
        if (id < 0)
            return s_fail(o, LUGRE_EINVAL, "free",
                          "fit: free %.40s: unknown parameter, or one that cannot be "
                          "fitted (" LUGRI_FIT_PARAMS ")",
                          name);
        if (s_free_index(fs, id) >= 0)
            return s_fail(o, LUGRE_EINVAL, "free", "fit: free %s named twice", name);
        fs->free[fs->np] = id;
        lugri_fit_default_bounds(id, lugri_fit_param_get(&fs->model.p, id), &fs->lo[fs->np],
                                 &fs->hi[fs->np]);
        fs->np++;
    }
    return LUGRE_OK;
}

static int s_bounds(const s_out *o, const Lugre__V1__Fit *q, lugri_fit_spec *fs)
{
    for (size_t i = 0; i < q->n_bounds; i++) {
        const Lugre__V1__FitBound *b = q->bounds[i];
        const char *name = b->name ? b->name : "";
        int id = lugri_fit_param_find(name);
        int j = id >= 0 ? s_free_index(fs, id) : -1;
        if (j < 0)
            return s_fail(o, LUGRE_EINVAL, "bounds",
                          "fit: bounds %.40s: not among the free parameters", name);
        if (!(b->lo > 0) || !(b->hi > b->lo) || !isfinite(b->hi))
            return s_fail(o, LUGRE_EINVAL, "bounds",
                          "fit: bounds %s=%g:%g: need 0 < LO < HI (the search is in "
                          "log scale)",
                          name, b->lo, b->hi);
        double p0 = lugri_fit_param_get(&fs->model.p, id);
        if (!(p0 > b->lo && p0 < b->hi))
            return s_fail(o, LUGRE_EINVAL, "bounds", "fit: bounds %s=%g:%g exclude the start %s=%g",
                          name, b->lo, b->hi, name, p0);
        fs->lo[j] = b->lo;
        fs->hi[j] = b->hi;
    }
    return LUGRE_OK;
}

static int s_weights(const s_out *o, const Lugre__V1__Fit *q, lugri_fit_spec *fs)
{
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        fs->weight[c] = -1;
    for (size_t i = 0; i < q->n_weights; i++) {
        const Lugre__V1__FitWeight *w = q->weights[i];
        const char *name = w->column ? w->column : "";
        int c = -1;
        for (int k = 0; k < LUGRI_FIT_NCOL; k++)
            if (strcmp(name, lugri_fit_col_names[k]) == 0)
                c = k;
        if (c < 0)
            return s_fail(o, LUGRE_EINVAL, "weights",
                          "fit: weights: unknown column '%.40s' (x, v, l, F, z)", name);
        if (!isfinite(w->weight) || w->weight < 0)
            return s_fail(o, LUGRE_EINVAL, "weights",
                          "fit: weights %s=%g: a weight is a number >= 0", name, w->weight);
        fs->weight[c] = w->weight;
    }
    return LUGRE_OK;
}

static int s_search(const s_out *o, const Lugre__V1__Fit *q, double limit, lugri_fit_spec *fs)
{
    if (q->starts > 64)
        return s_fail(o, LUGRE_EINVAL, "starts", "fit: starts %u: at most 64", q->starts);
    if (q->stages > 10)
        return s_fail(o, LUGRE_EINVAL, "stages", "fit: stages %u: at most 10", q->stages);
    if (q->max_iterations > 100000)
        return s_fail(o, LUGRE_EINVAL, "max_iterations", "fit: max_iterations %u: at most 100000",
                      q->max_iterations);
    if (!isfinite(q->max_seconds) || q->max_seconds < 0)
        return s_fail(o, LUGRE_EINVAL, "max_seconds",
                      "fit: max_seconds %g: a number of seconds >= 0 (0: the "
                      "daemon's limit)",
                      q->max_seconds);
    if (q->max_seconds > limit)
        return s_fail(o, LUGRE_ELIMIT, "max_seconds",
                      "fit: max_seconds %g is above the daemon's limit of %g s "
                      "(--fit-max-seconds)",
                      q->max_seconds, limit);
    fs->starts = (int)q->starts;
    fs->stages = (int)q->stages;
    fs->max_iterations = (int)q->max_iterations;
    fs->max_seconds = q->max_seconds > 0 ? q->max_seconds : limit;
    return LUGRE_OK;
}

int lugri_wire_fit_spec_from_msg_checked(const Lugre__V1__Fit *q, double max_seconds_limit,
                                         lugri_fit_spec *fs, char *field, size_t fieldlen,
                                         char *err, size_t errlen)
{
    const s_out o = {field, err, fieldlen, errlen};
    const char *preset = q->preset && q->preset[0] ? q->preset : "paper-fig4";
    int rc = lugre_model_preset(&fs->model, preset, err, errlen);
    if (rc != LUGRE_OK) {
        snprintf(field, fieldlen, "preset");
        return rc;
    }
    rc = lugri_wire_params_from_msg_checked(q->params, q->n_params, LUGRI_WIRE_PATCH_ALL,
                                            &fs->model, field, fieldlen, err, errlen);
    if (rc == LUGRE_OK)
        rc = s_free(&o, q, fs);
    if (rc == LUGRE_OK)
        rc = s_bounds(&o, q, fs);
    if (rc == LUGRE_OK)
        rc = s_weights(&o, q, fs);
    if (rc == LUGRE_OK)
        rc = s_search(&o, q, max_seconds_limit, fs);
    return rc;
}

/* ---- the trace -------------------------------------------------------------------------- */

/* the trace's slot for column name: t, a measured column, vp or u; NULL when unknown */
static double **s_slot(lugri_trace *tr, const char *name)
{
    if (strcmp(name, "t") == 0)
        return &tr->t;
    if (strcmp(name, "vp") == 0)
        return &tr->vp;
    if (strcmp(name, "u") == 0)
        return &tr->u;
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        if (strcmp(name, lugri_fit_col_names[c]) == 0)
            return &tr->col[c];
    return NULL;
}

/* Column c into its slot of tr (n values); 1 when it is a measured column. */
static int s_column(const s_out *o, const Lugre__V1__FitColumn *c, lugri_trace *tr, int *measured)
{
    size_t n = tr->n;
    const char *name = c->name ? c->name : "";
    char field[64];
    snprintf(field, sizeof field, "columns.%.40s", name);
    double **slot = s_slot(tr, name);
    if (!slot)
        return s_fail(o, LUGRE_EINVAL, "columns",
                      "fit: unknown column '%.40s' (columns: " S_COLS ")", name);
    if (*slot)
        return s_fail(o, LUGRE_EINVAL, field, "fit: column %s given twice", name);
    if (c->n_values != n)
        return s_fail(o, LUGRE_EINVAL, field, "fit: column %s has %zu values where t has %zu", name,
                      c->n_values, n);
    for (size_t i = 0; i < n; i++)
        if (!isfinite(c->values[i]))
            return s_fail(o, LUGRE_EINVAL, field,
                          "fit: column %s, sample %zu: %g is not a finite number", name, i,
                          c->values[i]);
    if (!(*slot = malloc(n * sizeof **slot)))
        return s_fail(o, LUGRE_ENOMEM, "", "out of memory");
    memcpy(*slot, c->values, n * sizeof **slot);
    *measured += slot >= &tr->col[0] && slot < &tr->col[LUGRI_FIT_NCOL];
    return LUGRE_OK;
}

int lugri_wire_fit_trace_from_msg_checked(const Lugre__V1__Fit *q, lugri_trace *tr, char *field,
                                          size_t fieldlen, char *err, size_t errlen)
{
    const s_out o = {field, err, fieldlen, errlen};
    memset(tr, 0, sizeof *tr);
    const Lugre__V1__FitColumn *tcol = NULL;
    for (size_t k = 0; k < q->n_columns; k++)
        if (q->columns[k]->name && strcmp(q->columns[k]->name, "t") == 0)
            tcol = q->columns[k];
    if (!tcol)
        return s_fail(&o, LUGRE_EINVAL, "columns", "fit: no column t (the sample times)");
    size_t n = tcol->n_values;
    if (n < 3)
        return s_fail(&o, LUGRE_EINVAL, "columns.t", "fit: %zu samples, at least 3 needed", n);
    tr->n = n;
    int measured = 0;
    for (size_t k = 0; k < q->n_columns; k++) {
        int rc = s_column(&o, q->columns[k], tr, &measured);
        if (rc != LUGRE_OK)
            return rc;
    }
    for (size_t i = 1; i < n; i++)
        if (!(tr->t[i] > tr->t[i - 1]))
            return s_fail(&o, LUGRE_EINVAL, "columns.t",
                          "fit: t = %.17g at sample %zu does not increase (previous "
                          "%.17g)",
                          tr->t[i], i, tr->t[i - 1]);
    if (!measured)
        return s_fail(&o, LUGRE_EINVAL, "columns",
                      "fit: no measured column (any of x, v, l, F, z)");
    return LUGRE_OK;
}
