/* calls_fit.c: Fit, FitStatus, FitCancel (lugre/client.h, "fit jobs"). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "client_internal.h"

static const char *const s_cols[LUGRE_FIT_NCOL] = {"x", "v", "l", "F", "z"};

void lugre_fit_opts_init(lugre_fit_opts *o)
{
    memset(o, 0, sizeof *o);
    for (int c = 0; c < LUGRE_FIT_NCOL; c++)
        o->weight[c] = -1;
}

int lugre_client_fit(lugre_client *c, const lugre_fit_opts *o, uint64_t *job_id)
{
    if (o->n_free > LUGRE_FIT_MAXP)
        return lugri_client_fail(c, LUGRE_EINVAL, "free", "at most %d free parameters",
                                 LUGRE_FIT_MAXP);
    char err[200];
    lugri_param_list pl;
    int rc = lugri_param_list_init(&pl, o->set, o->n_set, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_client_fail(c, rc, "params", "%s", err);
    /* the trace's columns point at the caller's arrays: nothing is copied before packing */
    Lugre__V1__FitColumn cols[3 + LUGRE_FIT_NCOL];
    Lugre__V1__FitColumn *colp[3 + LUGRE_FIT_NCOL];
    size_t nc = 0;
    const char *names[3 + LUGRE_FIT_NCOL] = {"t", "x", "v", "l", "F", "z", "vp", "u"};
    const double *data[3 + LUGRE_FIT_NCOL] = {o->t,      o->col[0], o->col[1], o->col[2],
                                              o->col[3], o->col[4], o->vp,     o->u};
    for (size_t k = 0; k < 3 + LUGRE_FIT_NCOL; k++) {
        if (!data[k])
            continue;
        lugre__v1__fit_column__init(&cols[nc]);
        cols[nc].name = (char *)names[k];
        cols[nc].n_values = o->n;
        cols[nc].values = (double *)data[k];
        colp[nc] = &cols[nc];
        nc++;
    }
    Lugre__V1__FitBound bnd[LUGRE_FIT_MAXP], *bndp[LUGRE_FIT_MAXP];
    size_t nb = 0;
    for (size_t j = 0; o->lo && o->hi && j < o->n_free; j++) {
        lugre__v1__fit_bound__init(&bnd[nb]);
        bnd[nb].name = (char *)o->free_names[j];
        bnd[nb].lo = o->lo[j];
        bnd[nb].hi = o->hi[j];
        bndp[nb] = &bnd[nb];
        nb++;
    }
    Lugre__V1__FitWeight w[LUGRE_FIT_NCOL], *wp[LUGRE_FIT_NCOL];
    size_t nw = 0;
    for (int k = 0; k < LUGRE_FIT_NCOL; k++) {
        if (!(o->weight[k] >= 0))
            continue;
        lugre__v1__fit_weight__init(&w[nw]);
        w[nw].column = (char *)s_cols[k];
        w[nw].weight = o->weight[k];
        wp[nw] = &w[nw];
        nw++;
    }
    Lugre__V1__Fit f = LUGRE__V1__FIT__INIT;
    f.preset = (char *)(o->preset ? o->preset : "");
    f.n_params = pl.n;
    f.params = pl.ptrs;
    f.n_columns = nc;
    f.columns = colp;
    f.n_free = o->n_free;
    f.free = (char **)o->free_names;
    f.n_bounds = nb;
    f.bounds = bndp;
    f.n_weights = nw;
    f.weights = wp;
    f.starts = o->starts;
    f.stages = o->stages;
    f.max_iterations = o->max_iterations;
    f.max_seconds = o->max_seconds;
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    req.body_case = LUGRE__V1__REQUEST__BODY_FIT;
    req.fit = &f;
    /* a request above the daemon's limit is refused, and above twice that the daemon drops
     * the connection (no reply, only timeouts): say so here */
    const lugre_limits *lim = lugre_client_limits(c);
    size_t bytes = lugre__v1__request__get_packed_size(&req);
    if (lim && lim->max_message_bytes && bytes > lim->max_message_bytes) {
        lugri_param_list_clear(&pl);
        return lugri_client_fail(c, LUGRE_ELIMIT, "columns",
                                 "the trace makes a request of %zu bytes, above the daemon's "
                                 "limit of %u (lugred --max-message-bytes)",
                                 bytes, lim->max_message_bytes);
    }
    Lugre__V1__Reply *r = NULL;
    rc = lugre_client_call(c, &req, &r);
    lugri_param_list_clear(&pl);
    if (rc == LUGRE_OK && !r->fit)
        rc = lugri_client_fail(c, LUGRE_EPROTO, NULL, "reply without a body");
    if (rc == LUGRE_OK && job_id)
        *job_id = r->fit->job_id;
    lugre_client_reply_free(&r);
    return rc;
}

static int s_col_index(const char *name)
{
    for (int k = 0; k < LUGRE_FIT_NCOL; k++)
        if (name && strcmp(name, s_cols[k]) == 0)
            return k;
    return -1;
}

static void s_result(const Lugre__V1__FitResult *w, lugre_fit_result *out)
{
    memset(out, 0, sizeof *out);
    out->np = w->n_parameters < LUGRE_FIT_MAXP ? w->n_parameters : LUGRE_FIT_MAXP;
    for (size_t j = 0; j < out->np; j++) {
        const Lugre__V1__FitParameter *p = w->parameters[j];
        lugre_fit_param *q = &out->param[j];
        snprintf(q->name, sizeof q->name, "%s", p->name ? p->name : "");
        q->value = p->value;
        q->std_error = p->std_error;
        q->start = p->start;
        q->lo = p->lo;
        q->hi = p->hi;
        q->determined = p->determined;
        q->bound = p->bound;
        q->partner = -1;
    }
    for (size_t j = 0; j < out->np; j++) /* partner by name into an index */
        for (size_t k = 0; k < out->np; k++)
            if (w->parameters[j]->partner && w->parameters[j]->partner[0] &&
                strcmp(w->parameters[j]->partner, out->param[k].name) == 0)
                out->param[j].partner = (int)k;
    if (w->n_correlation == out->np * out->np)
        for (size_t i = 0; i < out->np; i++)
            for (size_t j = 0; j < out->np; j++)
                out->corr[i][j] = w->correlation[i * out->np + j];
    for (int k = 0; k < LUGRE_FIT_NCOL; k++)
        out->rms[k] = out->noise[k] = out->weight[k] = NAN;
    for (size_t i = 0; i < w->n_columns; i++) {
        int k = s_col_index(w->columns[i]->name);
        if (k < 0)
            continue;
        out->rms[k] = w->columns[i]->rms;
        out->noise[k] = w->columns[i]->noise;
        out->weight[k] = w->columns[i]->weight;
    }
    out->cost = w->cost;
    out->converged = w->converged;
    snprintf(out->reason, sizeof out->reason, "%s", w->reason ? w->reason : "");
    out->iterations = w->iterations;
    out->evaluations = w->evaluations;
    out->seconds = w->seconds;
    out->residuals = w->residuals;
}

static int s_job_call(lugre_client *c, uint64_t job_id, int cancel, lugre_fit_status *out)
{
    Lugre__V1__FitJobRef ref = LUGRE__V1__FIT_JOB_REF__INIT;
    ref.job_id = job_id;
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    req.body_case =
        cancel ? LUGRE__V1__REQUEST__BODY_FIT_CANCEL : LUGRE__V1__REQUEST__BODY_FIT_STATUS;
    if (cancel)
        req.fit_cancel = &ref;
    else
        req.fit_status = &ref;
    Lugre__V1__Reply *r = NULL;
    int rc = lugre_client_call(c, &req, &r);
    const Lugre__V1__FitStatusReply *s =
        rc == LUGRE_OK ? (cancel ? r->fit_cancel : r->fit_status) : NULL;
    if (rc == LUGRE_OK && !s)
        rc = lugri_client_fail(c, LUGRE_EPROTO, NULL, "reply without a body");
    if (rc == LUGRE_OK && out) {
        memset(out, 0, sizeof *out);
        out->job_id = s->job_id;
        out->state = (lugre_fit_state)s->state;
        out->cancel_requested = s->cancel_requested;
        out->stage = s->stage;
        out->stages = s->stages;
        out->start = s->start;
        out->iterations = s->iterations;
        out->evaluations = s->evaluations;
        out->horizon = s->horizon;
        out->cost = s->cost;
        out->elapsed_s = s->elapsed_s;
        snprintf(out->message, sizeof out->message, "%s", s->message ? s->message : "");
        out->has_result = s->result != NULL;
        if (s->result)
            s_result(s->result, &out->result);
    }
    lugre_client_reply_free(&r);
    return rc;
}

int lugre_client_fit_status(lugre_client *c, uint64_t job_id, lugre_fit_status *out)
{
    return s_job_call(c, job_id, 0, out);
}

int lugre_client_fit_cancel(lugre_client *c, uint64_t job_id, lugre_fit_status *out)
{
    return s_job_call(c, job_id, 1, out);
}
