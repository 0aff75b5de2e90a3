/* handlers_fit.c: Fit, FitStatus, FitCancel (docs/fit.md, "In the daemon"). Fit checks the
 * whole request here, on the loop, so that a bad trace or spec is INVALID_ARGUMENT with the
 * field at once (the same checks as `lugre fit`), then hands the job to fit_jobs.c. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fit_jobs.h"
#include "handlers.h"

#define S_COLS "t, x, v, l, F, z, vp, u"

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

/* The columns into *tr (malloc'd), with the checks of lugri_trace_parse: LUGRE_OK, or the
 * error reply. */
static int s_trace(lugri_call *call, const Lugre__V1__Fit *q, lugri_trace *tr)
{
    lugri_reply_buf *rb = call->rb;
    memset(tr, 0, sizeof *tr);
    const Lugre__V1__FitColumn *tcol = NULL;
    for (size_t k = 0; k < q->n_columns; k++)
        if (q->columns[k]->name && strcmp(q->columns[k]->name, "t") == 0)
            tcol = q->columns[k];
    if (!tcol)
        return lugri_reply_fail(rb, LUGRE_EINVAL, "columns", "fit: no column t (the sample times)");
    size_t n = tcol->n_values;
    if (n < 3)
        return lugri_reply_fail(rb, LUGRE_EINVAL, "columns.t",
                                "fit: %zu samples, at least 3 needed", n);
    tr->n = n;
    int measured = 0;
    for (size_t k = 0; k < q->n_columns; k++) {
        const Lugre__V1__FitColumn *c = q->columns[k];
        const char *name = c->name ? c->name : "";
        char field[64];
        snprintf(field, sizeof field, "columns.%.40s", name);
        double **slot = s_slot(tr, name);
        if (!slot)
            return lugri_reply_fail(rb, LUGRE_EINVAL, "columns",
                                    "fit: unknown column '%.40s' (columns: " S_COLS ")", name);
        if (*slot)
            return lugri_reply_fail(rb, LUGRE_EINVAL, field, "fit: column %s given twice", name);
        if (c->n_values != n)
            return lugri_reply_fail(rb, LUGRE_EINVAL, field,
                                    "fit: column %s has %zu values where t has %zu", name,
                                    c->n_values, n);
        for (size_t i = 0; i < n; i++)
            if (!isfinite(c->values[i]))
                return lugri_reply_fail(rb, LUGRE_EINVAL, field,
                                        "fit: column %s, sample %zu: %g is not a finite number",
                                        name, i, c->values[i]);
        if (!(*slot = malloc(n * sizeof **slot)))
            return lugri_reply_nomem(rb);
        memcpy(*slot, c->values, n * sizeof **slot);
        measured += slot >= &tr->col[0] && slot < &tr->col[LUGRI_FIT_NCOL];
    }
    for (size_t i = 1; i < n; i++)
        if (!(tr->t[i] > tr->t[i - 1]))
            return lugri_reply_fail(rb, LUGRE_EINVAL, "columns.t",
                                    "fit: t = %.17g at sample %zu does not increase (previous "
                                    "%.17g)",
                                    tr->t[i], i, tr->t[i - 1]);
    if (!measured)
        return lugri_reply_fail(rb, LUGRE_EINVAL, "columns",
                                "fit: no measured column (any of x, v, l, F, z)");
    return LUGRE_OK;
}

static int s_free_index(const lugri_fit_spec *fs, int id)
{
    for (int j = 0; j < fs->np; j++)
        if (fs->free[j] == id)
            return j;
    return -1;
}

/* free names, bounds, weights and the search's settings into fs (model set) */
static int s_spec(lugri_service *svc, lugri_call *call, const Lugre__V1__Fit *q, lugri_fit_spec *fs)
{
    lugri_reply_buf *rb = call->rb;
    if (q->n_free == 0)
        return lugri_reply_fail(rb, LUGRE_EINVAL, "free", "fit: no parameter to estimate");
    if (q->n_free > LUGRI_FIT_MAXP)
        return lugri_reply_fail(rb, LUGRE_EINVAL, "free", "fit: %zu free parameters, at most %d",
                                q->n_free, LUGRI_FIT_MAXP);
    for (size_t i = 0; i < q->n_free; i++) {
        const char *name = q->free[i] ? q->free[i] : "";
        int id = lugri_fit_param_find(name);
        if (id < 0)
            return lugri_reply_fail(rb, LUGRE_EINVAL, "free",
                                    "fit: free %.40s: unknown parameter, or one that cannot be "
                                    "fitted (" LUGRI_FIT_PARAMS ")",
                                    name);
        if (s_free_index(fs, id) >= 0)
            return lugri_reply_fail(rb, LUGRE_EINVAL, "free", "fit: free %s named twice", name);
        fs->free[fs->np] = id;
        lugri_fit_default_bounds(id, lugri_fit_param_get(&fs->model.p, id), &fs->lo[fs->np],
                                 &fs->hi[fs->np]);
        fs->np++;
    }
    for (size_t i = 0; i < q->n_bounds; i++) {
        const Lugre__V1__FitBound *b = q->bounds[i];
        const char *name = b->name ? b->name : "";
        int id = lugri_fit_param_find(name);
        int j = id >= 0 ? s_free_index(fs, id) : -1;
        if (j < 0)
            return lugri_reply_fail(rb, LUGRE_EINVAL, "bounds",
                                    "fit: bounds %.40s: not among the free parameters", name);
        if (!(b->lo > 0) || !(b->hi > b->lo) || !isfinite(b->hi))
            return lugri_reply_fail(rb, LUGRE_EINVAL, "bounds",
                                    "fit: bounds %s=%g:%g: need 0 < LO < HI (the search is in "
                                    "log scale)",
                                    name, b->lo, b->hi);
        double p0 = lugri_fit_param_get(&fs->model.p, id);
        if (!(p0 > b->lo && p0 < b->hi))
            return lugri_reply_fail(rb, LUGRE_EINVAL, "bounds",
                                    "fit: bounds %s=%g:%g exclude the start %s=%g", name, b->lo,
                                    b->hi, name, p0);
        fs->lo[j] = b->lo;
        fs->hi[j] = b->hi;
    }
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
            return lugri_reply_fail(rb, LUGRE_EINVAL, "weights",
                                    "fit: weights: unknown column '%.40s' (x, v, l, F, z)", name);
        if (!isfinite(w->weight) || w->weight < 0)
            return lugri_reply_fail(rb, LUGRE_EINVAL, "weights",
                                    "fit: weights %s=%g: a weight is a number >= 0", name,
                                    w->weight);
        fs->weight[c] = w->weight;
    }
    if (q->starts > 64)
        return lugri_reply_fail(rb, LUGRE_EINVAL, "starts", "fit: starts %u: at most 64",
                                q->starts);
    if (q->stages > 10)
        return lugri_reply_fail(rb, LUGRE_EINVAL, "stages", "fit: stages %u: at most 10",
                                q->stages);
    if (q->max_iterations > 100000)
        return lugri_reply_fail(rb, LUGRE_EINVAL, "max_iterations",
                                "fit: max_iterations %u: at most 100000", q->max_iterations);
    if (!isfinite(q->max_seconds) || q->max_seconds < 0)
        return lugri_reply_fail(rb, LUGRE_EINVAL, "max_seconds",
                                "fit: max_seconds %g: a number of seconds >= 0 (0: the "
                                "daemon's limit)",
                                q->max_seconds);
    double limit = svc->cfg.fit_max_seconds;
    if (q->max_seconds > limit)
        return lugri_reply_fail(rb, LUGRE_ELIMIT, "max_seconds",
                                "fit: max_seconds %g is above the daemon's limit of %g s "
                                "(--fit-max-seconds)",
                                q->max_seconds, limit);
    fs->starts = (int)q->starts;
    fs->stages = (int)q->stages;
    fs->max_iterations = (int)q->max_iterations;
    fs->max_seconds = q->max_seconds > 0 ? q->max_seconds : limit;
    return LUGRE_OK;
}

int lugri_h_fit(lugri_service *svc, lugri_call *call)
{
    const Lugre__V1__Fit *q = call->req->fit;
    if (!q)
        return lugri_reply_fail(call->rb, LUGRE_EPROTO, "body", "fit: empty body");
    char err[256], field[96];
    lugri_fit_spec *fs = calloc(1, sizeof *fs);
    if (!fs)
        return lugri_reply_nomem(call->rb);
    const char *preset = q->preset && q->preset[0] ? q->preset : "paper-fig4";
    lugri_trace tr;
    memset(&tr, 0, sizeof tr);
    int rc = lugre_model_preset(&fs->model, preset, err, sizeof err);
    if (rc != LUGRE_OK) {
        rc = lugri_reply_fail(call->rb, rc, "preset", "%s", err);
    } else if ((rc = lugri_pb_apply_params(&fs->model, q->params, q->n_params, LUGRI_PATCH_ALL,
                                           field, sizeof field, err, sizeof err)) != LUGRE_OK) {
        rc = lugri_reply_fail(call->rb, rc, field, "%s", err);
    } else if ((rc = s_spec(svc, call, q, fs)) == LUGRE_OK &&
               (rc = s_trace(call, q, &tr)) == LUGRE_OK) {
        if ((rc = lugri_fit_validate(&tr, fs, err, sizeof err)) != LUGRE_OK) {
            const char *f = strncmp(err, "--bounds", 8) == 0 ? "bounds"
                            : strncmp(err, "--free", 6) == 0 ? "free"
                            : strstr(err, "law")             ? "params"
                                                             : "weights";
            rc = lugri_reply_fail(call->rb, LUGRE_EINVAL, f, "fit: %s", err);
        } else if (!svc->fit_jobs || svc->cfg.fit_jobs == 0) {
            /* after the checks: a daemon without jobs still says what is wrong with a request
             * (and the fuzzer, which runs none, reaches every check) */
            rc = lugri_reply_fail(call->rb, LUGRE_ELIMIT, NULL,
                                  "fit: this daemon runs no fit jobs (--fit-jobs 0)");
        } else {
            uint64_t id = 0;
            size_t n = tr.n;
            rc = lugri_fit_jobs_start(svc->fit_jobs, call->client, &tr, fs, &id, err, sizeof err);
            if (rc != LUGRE_OK) {
                rc = lugri_reply_fail(call->rb, rc, NULL, "%s", err);
            } else {
                Lugre__V1__FitReply *r = LUGRI_ARENA_NEW(call->arena, Lugre__V1__FitReply);
                if (!r) {
                    rc = lugri_reply_nomem(call->rb); /* the job runs; FitStatus finds it */
                } else {
                    lugre__v1__fit_reply__init(r);
                    r->job_id = id;
                    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_FIT;
                    call->rb->reply.fit = r;
                    LOG_INFO(svc->log, "fit job %llu started: %d parameters, %zu samples",
                             (unsigned long long)id, fs->np, n);
                }
            }
        }
    }
    lugri_trace_free(&tr);
    free(fs);
    return rc;
}

/* ---- the status reply ------------------------------------------------------------------ */

static Lugre__V1__FitResult *s_result(lugri_arena *a, const lugri_fit_job_view *v)
{
    const lugri_fit_result *res = &v->res;
    int np = res->np > 0 ? res->np : v->spec.np;
    Lugre__V1__FitResult *r = LUGRI_ARENA_NEW(a, Lugre__V1__FitResult);
    Lugre__V1__FitParameter *ps = lugri_arena_calloc(a, (size_t)np, sizeof *ps);
    Lugre__V1__FitParameter **pp = lugri_arena_calloc(a, (size_t)np, sizeof *pp);
    Lugre__V1__FitColumnStat *cs = lugri_arena_calloc(a, LUGRI_FIT_NCOL, sizeof *cs);
    Lugre__V1__FitColumnStat **cp = lugri_arena_calloc(a, LUGRI_FIT_NCOL, sizeof *cp);
    double *corr = lugri_arena_calloc(a, (size_t)(np * np), sizeof *corr);
    if (!r || !ps || !pp || !cs || !cp || !corr)
        return NULL;
    lugre__v1__fit_result__init(r);
    for (int j = 0; j < np; j++) {
        lugre__v1__fit_parameter__init(&ps[j]);
        ps[j].name = (char *)lugri_fit_param_name(v->spec.free[j]);
        ps[j].value = res->value[j];
        ps[j].std_error = res->determined[j] ? res->stderr_[j] : NAN;
        ps[j].start = res->start[j];
        ps[j].determined = res->determined[j] != 0;
        ps[j].bound = res->bound[j];
        int k = res->partner[j];
        ps[j].partner = (char *)(k >= 0 && k < np ? lugri_fit_param_name(v->spec.free[k]) : "");
        ps[j].lo = v->spec.lo[j];
        ps[j].hi = v->spec.hi[j];
        pp[j] = &ps[j];
        for (int i = 0; i < np; i++)
            corr[j * np + i] = res->corr[j][i];
    }
    size_t nc = 0;
    for (int c = 0; c < LUGRI_FIT_NCOL; c++) {
        if (isnan(res->noise[c]))
            continue;
        lugre__v1__fit_column_stat__init(&cs[nc]);
        cs[nc].name = (char *)lugri_fit_col_names[c];
        cs[nc].rms = res->rms[c];
        cs[nc].noise = res->noise[c];
        cs[nc].weight = res->weight[c];
        cp[nc] = &cs[nc];
        nc++;
    }
    r->n_parameters = (size_t)np;
    r->parameters = pp;
    r->n_columns = nc;
    r->columns = cp;
    r->cost = res->cost;
    r->converged = res->converged != 0;
    r->reason = lugri_arena_strdup(a, res->reason);
    r->iterations = (uint32_t)res->iterations;
    r->evaluations = (uint32_t)res->evaluations;
    r->seconds = res->seconds;
    r->n_correlation = (size_t)(np * np);
    r->correlation = corr;
    r->residuals = res->n_residuals;
    return r->reason ? r : NULL;
}

static int s_status_reply(lugri_call *call, const lugri_fit_job_view *v, int cancel)
{
    lugri_arena *a = call->arena;
    Lugre__V1__FitStatusReply *r = LUGRI_ARENA_NEW(a, Lugre__V1__FitStatusReply);
    if (!r)
        return lugri_reply_nomem(call->rb);
    lugre__v1__fit_status_reply__init(r);
    r->job_id = v->id;
    r->state = (Lugre__V1__FitState)v->state;
    r->stage = (uint32_t)v->prog.stage;
    r->stages = (uint32_t)v->prog.stages;
    r->horizon = v->prog.horizon;
    r->start = (uint32_t)v->prog.start;
    r->iterations = (uint32_t)v->prog.iterations;
    r->evaluations = (uint32_t)v->prog.evaluations;
    r->cost = v->prog.cost;
    r->elapsed_s = v->elapsed_s;
    r->cancel_requested = v->cancel_requested != 0;
    if (!(r->message = lugri_arena_strdup(a, v->message)))
        return lugri_reply_nomem(call->rb);
    if (v->has_result && !(r->result = s_result(a, v)))
        return lugri_reply_nomem(call->rb);
    call->rb->reply.body_case =
        cancel ? LUGRE__V1__REPLY__BODY_FIT_CANCEL : LUGRE__V1__REPLY__BODY_FIT_STATUS;
    if (cancel)
        call->rb->reply.fit_cancel = r;
    else
        call->rb->reply.fit_status = r;
    return LUGRE_OK;
}

static int s_job_call(lugri_service *svc, lugri_call *call, const Lugre__V1__FitJobRef *q,
                      int cancel)
{
    const char *name = cancel ? "fit_cancel" : "fit_status";
    if (!q)
        return lugri_reply_fail(call->rb, LUGRE_EPROTO, "body", "%s: empty body", name);
    if (q->job_id == 0)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "job_id",
                                "%s: job_id is required (ids start at 1)", name);
    lugri_fit_job_view *v = malloc(sizeof *v);
    if (!v)
        return lugri_reply_nomem(call->rb);
    int rc = !svc->fit_jobs ? LUGRE_ENOTFOUND
             : cancel       ? lugri_fit_jobs_cancel(svc->fit_jobs, call->client, q->job_id, v)
                            : lugri_fit_jobs_view(svc->fit_jobs, call->client, q->job_id, v);
    if (rc == LUGRE_ENOTFOUND)
        rc = lugri_reply_fail(call->rb, rc, "job_id",
                              "%s: no fit job %llu of this client (finished jobs are kept "
                              "--fit-keep-seconds %g)",
                              name, (unsigned long long)q->job_id, svc->cfg.fit_keep_seconds);
    else
        rc = s_status_reply(call, v, cancel);
    if (cancel && rc == LUGRE_OK)
        LOG_INFO(svc->log, "fit job %llu: cancel asked", (unsigned long long)q->job_id);
    free(v);
    return rc;
}

int lugri_h_fit_status(lugri_service *svc, lugri_call *call)
{
    return s_job_call(svc, call, call->req->fit_status, 0);
}

int lugri_h_fit_cancel(lugri_service *svc, lugri_call *call)
{
    return s_job_call(svc, call, call->req->fit_cancel, 1);
}
