/* wire_step.c: step results, Step requests, trace samples and linearizations (lugre/client.h)
 * to and from their lugre.v1 messages (wire.h). */
#include <math.h>
#include <string.h>

#include "wire.h"

/* ---- steps ------------------------------------------------------------------------------ */

Lugre__V1__StepReply *lugri_wire_step_to_msg(const lugre_step_result *r, lugri_wire_step_msg *buf,
                                             Lugre__V1__Event *ev, Lugre__V1__State *ev_state,
                                             Lugre__V1__Event **ev_ptr)
{
    Lugre__V1__StepReply *m = &buf->reply;
    lugre__v1__step_reply__init(m);
    m->step_index = r->step_index;
    m->t = r->t;
    lugri_wire_state_to_msg(&r->state, &buf->state);
    lugri_wire_outputs_to_msg(&r->outputs, &buf->outputs);
    lugri_wire_inputs_to_msg(&r->inputs, &buf->inputs);
    lugri_wire_metrics_to_msg(&r->metrics, &buf->metrics);
    m->state = &buf->state;
    m->outputs = &buf->outputs;
    m->inputs = &buf->inputs;
    m->metrics = &buf->metrics;
    for (size_t i = 0; i < r->n_events; i++) {
        lugri_wire_event_to_msg(&r->events[i].ev, r->events[i].step_index, &ev[i], &ev_state[i]);
        ev_ptr[i] = &ev[i];
    }
    m->n_events = r->n_events;
    m->events = r->n_events ? ev_ptr : NULL;
    m->events_dropped = (uint32_t)r->events_dropped;
    m->config_version = r->config_version;
    return m;
}

void lugri_wire_step_from_msg(const Lugre__V1__StepReply *m, lugre_step_result *out)
{
    out->step_index = m->step_index;
    out->t = m->t;
    lugri_wire_state_from_msg(m->state, &out->state);
    lugri_wire_outputs_from_msg(m->outputs, &out->outputs);
    lugri_wire_inputs_from_msg(m->inputs, &out->inputs);
    lugri_wire_metrics_from_msg(m->metrics, &out->metrics);
    out->config_version = m->config_version;
    size_t keep = m->n_events;
    if (!out->events || keep > out->events_cap)
        keep = out->events ? out->events_cap : 0;
    for (size_t i = 0; i < keep; i++)
        lugri_wire_event_from_msg(m->events[i], &out->events[i]);
    out->n_events = keep;
    out->events_dropped = (uint64_t)m->events_dropped + (m->n_events - keep);
}

void lugri_wire_step_request_to_msg(const lugre_batch_item *it, Lugre__V1__Step *m,
                                    Lugre__V1__Inputs *inputs)
{
    lugre__v1__step__init(m);
    m->session_id = it->session_id;
    m->expected_step = it->expected_step;
    m->count = it->count;
    if (it->inputs) {
        lugri_wire_inputs_to_msg(it->inputs, inputs);
        m->set_inputs = 1;
        m->inputs = inputs;
    }
}

/* ---- trace samples ---------------------------------------------------------------------- */

long lugri_wire_batch_length(const Lugre__V1__TraceBatch *b)
{
    size_t n = b->n_t;
    if (b->n_x != n || b->n_v != n || b->n_z != n || b->n_l != n || b->n_friction != n ||
        b->n_vp != n || b->n_u != n)
        return -1;
    return (long)n;
}

void lugri_wire_samples_from_msg(const Lugre__V1__TraceBatch *b, size_t from, size_t n,
                                 lugre_sample *out)
{
    for (size_t i = 0; i < n; i++) {
        size_t k = from + i;
        lugre_sample *s = &out[i];
        s->seq = b->first_seq + k;
        s->t = b->t[k];
        s->x = b->x[k];
        s->v = b->v[k];
        s->z = b->z[k];
        s->l = b->l[k];
        s->F = b->friction[k];
        s->vp = b->vp[k];
        s->u = b->u[k];
    }
}

void lugri_wire_samples_to_msg(const lugre_sample *s, size_t n, double *cols,
                               Lugre__V1__TraceBatch *b)
{
    double **col[8] = {&b->t, &b->x, &b->v, &b->z, &b->l, &b->friction, &b->vp, &b->u};
    size_t *len[8] = {&b->n_t, &b->n_x,        &b->n_v,  &b->n_z,
                      &b->n_l, &b->n_friction, &b->n_vp, &b->n_u};
    for (size_t c = 0; c < 8; c++) {
        *col[c] = cols + c * n;
        *len[c] = n;
    }
    for (size_t i = 0; i < n; i++) {
        b->t[i] = s[i].t, b->x[i] = s[i].x, b->v[i] = s[i].v, b->z[i] = s[i].z;
        b->l[i] = s[i].l, b->friction[i] = s[i].F, b->vp[i] = s[i].vp, b->u[i] = s[i].u;
    }
    b->first_seq = n ? s[0].seq : 0;
}

int lugri_wire_trace_from_msg(const Lugre__V1__ReadTraceReply *m, uint64_t from_seq, size_t want,
                              lugre_trace *out)
{
    const Lugre__V1__TraceBatch *b = m->batch;
    out->n = 0;
    out->n_events = 0;
    out->oldest_seq = m->oldest_seq;
    out->next_seq = m->next_seq;
    out->first_seq = b ? b->first_seq : from_seq;
    out->lost = b ? b->lost : 0;
    out->step_index = b ? b->step_index : 0;
    out->config_version = b ? b->config_version : 0;
    if (!b)
        return LUGRE_OK;
    long len = lugri_wire_batch_length(b);
    if (len < 0)
        return LUGRE_EPROTO;
    size_t n = (size_t)len < out->cap ? (size_t)len : out->cap;
    if (n > want)
        n = want;
    lugri_wire_samples_from_msg(b, 0, n, out->samples);
    out->n = n;
    size_t ne = b->n_events < out->events_cap ? b->n_events : out->events_cap;
    for (size_t i = 0; out->events && i < ne; i++)
        lugri_wire_event_from_msg(b->events[i], &out->events[i]);
    out->n_events = out->events ? ne : 0;
    return LUGRE_OK;
}

Lugre__V1__ReadTraceReply *lugri_wire_trace_to_msg(const lugre_trace *t, lugri_wire_trace_msg *buf,
                                                   double *cols, Lugre__V1__Event *ev,
                                                   Lugre__V1__State *ev_state,
                                                   Lugre__V1__Event **ev_ptr)
{
    Lugre__V1__ReadTraceReply *m = &buf->reply;
    Lugre__V1__TraceBatch *b = &buf->batch;
    lugre__v1__read_trace_reply__init(m);
    lugre__v1__trace_batch__init(b);
    lugri_wire_samples_to_msg(t->samples, t->n, cols, b);
    b->first_seq = t->first_seq;
    b->lost = t->lost;
    b->step_index = t->step_index;
    b->config_version = t->config_version;
    for (size_t i = 0; i < t->n_events; i++) {
        lugri_wire_event_to_msg(&t->events[i].ev, t->events[i].step_index, &ev[i], &ev_state[i]);
        ev_ptr[i] = &ev[i];
    }
    b->n_events = t->n_events;
    b->events = t->n_events ? ev_ptr : NULL;
    m->batch = b;
    m->oldest_seq = t->oldest_seq;
    m->next_seq = t->next_seq;
    return m;
}

/* ---- linearizations --------------------------------------------------------------------- */

Lugre__V1__LinearizeReply *lugri_wire_linearization_to_msg(const lugre_linearization *l,
                                                           lugri_wire_linearization_msg *buf)
{
    Lugre__V1__LinearizeReply *m = &buf->reply;
    lugre__v1__linearize_reply__init(m);
    memcpy(buf->jacobian, l->J, sizeof buf->jacobian);
    m->n_jacobian = LUGRE_NSTATE * LUGRE_NSTATE;
    m->jacobian = buf->jacobian;
    size_t ne = l->n_eigenvalues < LUGRE_NSTATE ? l->n_eigenvalues : LUGRE_NSTATE;
    for (size_t i = 0; i < ne; i++) {
        lugre__v1__complex__init(&buf->eig[i]);
        buf->eig[i].re = l->eigenvalues[i].re;
        buf->eig[i].im = l->eigenvalues[i].im;
        buf->eig_ptr[i] = &buf->eig[i];
    }
    m->n_eigenvalues = ne;
    m->eigenvalues = buf->eig_ptr;
    size_t nc = l->n_charpoly < LUGRE_NSTATE + 1 ? l->n_charpoly : LUGRE_NSTATE + 1;
    memcpy(buf->charpoly, l->charpoly, nc * sizeof *buf->charpoly);
    m->n_characteristic_polynomial = nc;
    m->characteristic_polynomial = buf->charpoly;
    m->critical_damping = l->critical_damping;
    lugri_wire_state_to_msg(&l->state, &buf->state);
    m->state = &buf->state;
    return m;
}

int lugri_wire_linearization_from_msg(const Lugre__V1__LinearizeReply *m, lugre_linearization *l)
{
    if (m->n_jacobian != LUGRE_NSTATE * LUGRE_NSTATE || m->n_eigenvalues > LUGRE_NSTATE ||
        m->n_characteristic_polynomial > LUGRE_NSTATE + 1)
        return LUGRE_EPROTO;
    memset(l, 0, sizeof *l);
    for (size_t i = 0; i < LUGRE_NSTATE; i++)
        for (size_t j = 0; j < LUGRE_NSTATE; j++)
            l->J[i][j] = m->jacobian[i * LUGRE_NSTATE + j];
    l->n_eigenvalues = m->n_eigenvalues;
    for (size_t i = 0; i < m->n_eigenvalues; i++) {
        l->eigenvalues[i].re = m->eigenvalues[i] ? m->eigenvalues[i]->re : NAN;
        l->eigenvalues[i].im = m->eigenvalues[i] ? m->eigenvalues[i]->im : NAN;
    }
    l->n_charpoly = m->n_characteristic_polynomial;
    for (size_t i = 0; i < l->n_charpoly; i++)
        l->charpoly[i] = m->characteristic_polynomial[i];
    l->critical_damping = m->critical_damping;
    lugri_wire_state_from_msg(m->state, &l->state);
    return LUGRE_OK;
}

void lugri_wire_linearize_to_msg(const lugre_linearize_opts *o, const lugri_wire_params *params,
                                 Lugre__V1__Linearize *m, Lugre__V1__State *state)
{
    lugre__v1__linearize__init(m);
    lugri_wire_state_to_msg(&o->state, state);
    m->session_id = o->session_id;
    m->preset = (char *)(o->preset ? o->preset : "");
    m->n_params = params->n;
    m->params = params->ptrs;
    m->at_state = o->at_state ? 1 : 0;
    m->state = o->at_state ? state : NULL;
}
