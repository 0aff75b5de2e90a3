/* wire_fit.c: fit jobs (lugre/client.h): the Fit request from lugre_fit_opts, and the status
 * with its result to and from FitStatusReply (wire.h). The daemon's checked reading of a Fit
 * is wire_fit_spec.c. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "wire.h"

/* The measured columns, in lugre_fit_opts.col's order. */
static const char *const s_cols[LUGRE_FIT_NCOL] = {"x", "v", "l", "F", "z"};

/* ---- Fit -------------------------------------------------------------------------------- */

static size_t s_columns(const lugre_fit_opts *o, lugri_wire_fit_msg *buf)
{
    static const char *const names[3 + LUGRE_FIT_NCOL] = {"t", "x", "v", "l", "F", "z", "vp", "u"};
    const double *data[3 + LUGRE_FIT_NCOL] = {o->t,      o->col[0], o->col[1], o->col[2],
                                              o->col[3], o->col[4], o->vp,     o->u};
    size_t nc = 0;
    for (size_t k = 0; k < 3 + LUGRE_FIT_NCOL; k++) {
        if (!data[k])
            continue;
        Lugre__V1__FitColumn *c = &buf->col[nc];
        lugre__v1__fit_column__init(c);
        c->name = (char *)names[k];
        c->n_values = o->n;
        c->values = (double *)data[k]; /* the caller's: nothing is copied before packing */
        buf->col_ptr[nc++] = c;
    }
    return nc;
}

static size_t s_bounds(const lugre_fit_opts *o, lugri_wire_fit_msg *buf)
{
    size_t nb = 0;
    for (size_t j = 0; o->lo && o->hi && j < o->n_free && j < LUGRE_FIT_MAXP; j++) {
        Lugre__V1__FitBound *b = &buf->bound[nb];
        lugre__v1__fit_bound__init(b);
        b->name = (char *)o->free_names[j];
        b->lo = o->lo[j];
        b->hi = o->hi[j];
        buf->bound_ptr[nb++] = b;
    }
    return nb;
}

static size_t s_weights(const lugre_fit_opts *o, lugri_wire_fit_msg *buf)
{
    size_t nw = 0;
    for (int k = 0; k < LUGRE_FIT_NCOL; k++) {
        if (!(o->weight[k] >= 0)) /* < 0 or NaN: the default, 1 / the noise */
            continue;
        Lugre__V1__FitWeight *w = &buf->weight[nw];
        lugre__v1__fit_weight__init(w);
        w->column = (char *)s_cols[k];
        w->weight = o->weight[k];
        buf->weight_ptr[nw++] = w;
    }
    return nw;
}

Lugre__V1__Fit *lugri_wire_fit_to_msg(const lugre_fit_opts *o, const lugri_wire_params *params,
                                      lugri_wire_fit_msg *buf)
{
    Lugre__V1__Fit *f = &buf->fit;
    lugre__v1__fit__init(f);
    f->preset = (char *)(o->preset ? o->preset : "");
    f->n_params = params->n;
    f->params = params->ptrs;
    f->n_columns = s_columns(o, buf);
    f->columns = buf->col_ptr;
    f->n_free = o->n_free;
    f->free = (char **)o->free_names;
    f->n_bounds = s_bounds(o, buf);
    f->bounds = buf->bound_ptr;
    f->n_weights = s_weights(o, buf);
    f->weights = buf->weight_ptr;
    f->starts = o->starts;
    f->stages = o->stages;
    f->max_iterations = o->max_iterations;
    f->max_seconds = o->max_seconds;
    return f;
}

/* ---- FitStatusReply --------------------------------------------------------------------- */

static void s_params_to_msg(const lugre_fit_result *r, lugri_wire_fit_status_msg *buf)
{
    size_t np = r->np < LUGRE_FIT_MAXP ? r->np : LUGRE_FIT_MAXP;
    for (size_t j = 0; j < np; j++) {
        const lugre_fit_param *q = &r->param[j];
        Lugre__V1__FitParameter *p = &buf->param[j];
        lugre__v1__fit_parameter__init(p);
        p->name = (char *)q->name;
        p->value = q->value;
        p->std_error = q->std_error;
        p->start = q->start;
        p->determined = q->determined != 0;
        p->bound = q->bound;
        p->partner =
            (char *)(q->partner >= 0 && (size_t)q->partner < np ? r->param[q->partner].name : "");
        p->lo = q->lo;
        p->hi = q->hi;
        buf->param_ptr[j] = p;
        for (size_t i = 0; i < np; i++)
            buf->corr[j * np + i] = r->corr[j][i];
    }
    buf->result.n_parameters = np;
    buf->result.parameters = buf->param_ptr;
    buf->result.n_correlation = np * np;
    buf->result.correlation = buf->corr;
}

static void s_result_to_msg(const lugre_fit_result *r, lugri_wire_fit_status_msg *buf)
{
    Lugre__V1__FitResult *m = &buf->result;
    lugre__v1__fit_result__init(m);
    s_params_to_msg(r, buf);
    size_t nc = 0;
    for (int c = 0; c < LUGRE_FIT_NCOL; c++) {
        if (isnan(r->noise[c])) /* not in the trace */
            continue;
        Lugre__V1__FitColumnStat *cs = &buf->col[nc];
        lugre__v1__fit_column_stat__init(cs);
        cs->name = (char *)s_cols[c];
        cs->rms = r->rms[c];
        cs->noise = r->noise[c];
        cs->weight = r->weight[c];
        buf->col_ptr[nc++] = cs;
    }
    m->n_columns = nc;
    m->columns = buf->col_ptr;
    m->cost = r->cost;
    m->converged = r->converged != 0;
    m->reason = (char *)r->reason;
    m->iterations = r->iterations;
    m->evaluations = r->evaluations;
    m->seconds = r->seconds;
    m->residuals = r->residuals;
}

Lugre__V1__FitStatusReply *lugri_wire_fit_status_to_msg(const lugre_fit_status *s,
                                                        lugri_wire_fit_status_msg *buf)
{
    buf->status = *s; /* the strings below point into this copy */
    s = &buf->status;
    Lugre__V1__FitStatusReply *m = &buf->reply;
    lugre__v1__fit_status_reply__init(m);
    m->job_id = s->job_id;
    m->state = (Lugre__V1__FitState)s->state;
    m->cancel_requested = s->cancel_requested != 0;
    m->stage = s->stage;
    m->stages = s->stages;
    m->start = s->start;
    m->iterations = s->iterations;
    m->evaluations = s->evaluations;
    m->horizon = s->horizon;
    m->cost = s->cost;
    m->elapsed_s = s->elapsed_s;
    m->message = (char *)s->message;
    if (s->has_result) {
        s_result_to_msg(&s->result, buf);
        m->result = &buf->result;
    }
    return m;
}

static int s_col_index(const char *name)
{
    for (int k = 0; k < LUGRE_FIT_NCOL; k++)
        if (name && strcmp(name, s_cols[k]) == 0)
            return k;
    return -1;
}

static void s_params_from_msg(const Lugre__V1__FitResult *m, lugre_fit_result *r)
{
    r->np = m->n_parameters < LUGRE_FIT_MAXP ? m->n_parameters : LUGRE_FIT_MAXP;
    for (size_t j = 0; j < r->np; j++) {
        const Lugre__V1__FitParameter *p = m->parameters[j];
        lugre_fit_param *q = &r->param[j];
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
    for (size_t j = 0; j < r->np; j++) /* partner by name into an index */
        for (size_t k = 0; k < r->np; k++)
            if (m->parameters[j]->partner && m->parameters[j]->partner[0] &&
                strcmp(m->parameters[j]->partner, r->param[k].name) == 0)
                r->param[j].partner = (int)k;
    if (m->n_correlation == r->np * r->np)
        for (size_t i = 0; i < r->np; i++)
            for (size_t j = 0; j < r->np; j++)
                r->corr[i][j] = m->correlation[i * r->np + j];
}

static void s_result_from_msg(const Lugre__V1__FitResult *m, lugre_fit_result *r)
{
    memset(r, 0, sizeof *r);
    s_params_from_msg(m, r);
    for (int k = 0; k < LUGRE_FIT_NCOL; k++)
        r->rms[k] = r->noise[k] = r->weight[k] = NAN;
    for (size_t i = 0; i < m->n_columns; i++) {
        int k = s_col_index(m->columns[i]->name);
        if (k < 0)
            continue;
        r->rms[k] = m->columns[i]->rms;
        r->noise[k] = m->columns[i]->noise;
        r->weight[k] = m->columns[i]->weight;
    }
    r->cost = m->cost;
    r->converged = m->converged;
    snprintf(r->reason, sizeof r->reason, "%s", m->reason ? m->reason : "");
    r->iterations = m->iterations;
    r->evaluations = m->evaluations;
    r->seconds = m->seconds;
    r->residuals = m->residuals;
}

void lugri_wire_fit_status_from_msg(const Lugre__V1__FitStatusReply *m, lugre_fit_status *s)
{
    memset(s, 0, sizeof *s);
    s->job_id = m->job_id;
    s->state = (lugre_fit_state)m->state;
    s->cancel_requested = m->cancel_requested;
    s->stage = m->stage;
    s->stages = m->stages;
    s->start = m->start;
    s->iterations = m->iterations;
    s->evaluations = m->evaluations;
    s->horizon = m->horizon;
    s->cost = m->cost;
    s->elapsed_s = m->elapsed_s;
    snprintf(s->message, sizeof s->message, "%s", m->message ? m->message : "");
    s->has_result = m->result != NULL;
    if (m->result)
        s_result_from_msg(m->result, &s->result);
}
