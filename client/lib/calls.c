/* calls.c: the typed requests of the client library: plain structs in, one lugre.v1 Request
 * through lugre_client_call(), plain structs out. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "client_internal.h"

/* The reply's body, or LUGRE_EPROTO when a successful reply has none. */
#define S_BODY(c, r, member)                                                                       \
    do {                                                                                           \
        if (!(r)->member) {                                                                        \
            lugre_client_reply_free(&(r));                                                         \
            return lugri_client_fail((c), LUGRE_EPROTO, NULL, "reply without a body");             \
        }                                                                                          \
    } while (0)

static int s_call(lugre_client *c, Lugre__V1__Request *req, Lugre__V1__Reply **r)
{
    int rc = lugre_client_call(c, req, r);
    if (rc != LUGRE_OK)
        lugre_client_reply_free(r);
    return rc;
}

static int s_params(lugre_client *c, lugri_param_list *pl, const char *const *set, size_t n)
{
    char err[200];
    int rc = lugri_param_list_init(pl, set, n, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_client_fail(c, rc, "params", "%s", err);
    return LUGRE_OK;
}

static int s_session_reply(lugre_client *c, Lugre__V1__Reply *r, Lugre__V1__SessionReply *sr,
                           lugre_session_info *out)
{
    (void)c;
    if (out)
        lugri_info_from_wire(sr ? sr->info : NULL, out);
    lugre_client_reply_free(&r);
    return LUGRE_OK;
}

int lugre_client_hello(lugre_client *c, lugre_hello_info *out)
{
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Hello h = LUGRE__V1__HELLO__INIT;
    h.major = LUGRI_WIRE_MAJOR;
    h.minor = LUGRI_WIRE_MINOR;
    h.client = (char *)lugri_client_name(c);
    req.body_case = LUGRE__V1__REQUEST__BODY_HELLO;
    req.hello = &h;
    Lugre__V1__Reply *r = NULL;
    int rc = s_call(c, &req, &r);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, hello);
    const Lugre__V1__HelloReply *hr = r->hello;
    if (hr->major != LUGRI_WIRE_MAJOR) {
        unsigned major = hr->major;
        lugre_client_reply_free(&r);
        return lugri_client_fail(c, LUGRE_EPROTO, "major",
                                 "server speaks protocol %u, this client %u", major,
                                 LUGRI_WIRE_MAJOR);
    }
    lugre_hello_info info;
    memset(&info, 0, sizeof info);
    info.major = hr->major;
    info.minor = hr->minor;
    snprintf(info.server, sizeof info.server, "%s", hr->server ? hr->server : "");
    snprintf(info.stream_endpoint, sizeof info.stream_endpoint, "%s",
             hr->stream_endpoint ? hr->stream_endpoint : "");
    if (hr->limits) {
        const Lugre__V1__Limits *l = hr->limits;
        info.limits.max_message_bytes = l->max_message_bytes;
        info.limits.max_sessions = l->max_sessions;
        info.limits.max_sessions_per_client = l->max_sessions_per_client;
        info.limits.max_steps_per_request = l->max_steps_per_request;
        info.limits.max_samples_per_batch = l->max_samples_per_batch;
        info.limits.default_ring_capacity = l->default_ring_capacity;
        info.limits.max_ring_capacity = l->max_ring_capacity;
    }
    lugri_client_set_limits(c, &info.limits);
    lugre_client_reply_free(&r);
    if (out)
        *out = info;
    return LUGRE_OK;
}

void lugre_create_opts_init(lugre_create_opts *o)
{
    memset(o, 0, sizeof *o);
}

int lugre_client_create(lugre_client *c, const lugre_create_opts *o, lugre_session_info *out)
{
    lugre_create_opts def;
    if (!o) {
        lugre_create_opts_init(&def);
        o = &def;
    }
    lugri_param_list pl;
    int rc = s_params(c, &pl, o->set, o->n_set);
    if (rc != LUGRE_OK)
        return rc;
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create cr = LUGRE__V1__CREATE__INIT;
    Lugre__V1__SolverSettings solver;
    Lugre__V1__StreamSettings stream = LUGRE__V1__STREAM_SETTINGS__INIT;
    lugri_solver_to_wire(&o->solver, &solver);
    cr.preset = (char *)(o->preset ? o->preset : "");
    cr.n_params = pl.n;
    cr.params = pl.ptrs;
    cr.solver = &solver;
    cr.mode =
        o->mode == LUGRE_MODE_REALTIME ? LUGRE__V1__MODE__REALTIME : LUGRE__V1__MODE__LOCKSTEP;
    cr.realtime_factor = o->realtime_factor;
    stream.enabled = o->stream ? 1 : 0;
    stream.decimation = o->decimation;
    stream.batch_samples = o->batch_samples;
    cr.stream = &stream;
    cr.label = (char *)(o->label ? o->label : "");
    cr.shared = o->shared ? 1 : 0;
    cr.idle_timeout_s = o->idle_timeout_s;
    cr.ring_capacity = o->ring_capacity;
    req.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    req.create = &cr;
    Lugre__V1__Reply *r = NULL;
    rc = s_call(c, &req, &r);
    lugri_param_list_clear(&pl);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, create);
    return s_session_reply(c, r, r->create, out);
}

static int s_ref_call(lugre_client *c, Lugre__V1__Request__BodyCase which, uint32_t id,
                      Lugre__V1__Reply **r)
{
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__SessionRef ref = LUGRE__V1__SESSION_REF__INIT;
    ref.session_id = id;
    req.body_case = which;
    switch (which) {
    case LUGRE__V1__REQUEST__BODY_DESTROY:
        req.destroy = &ref;
        break;
    case LUGRE__V1__REQUEST__BODY_GET:
        req.get = &ref;
        break;
    case LUGRE__V1__REQUEST__BODY_RESET:
        req.reset = &ref;
        break;
    case LUGRE__V1__REQUEST__BODY_SNAPSHOT:
        req.snapshot = &ref;
        break;
    default:
        return lugri_client_fail(c, LUGRE_EINTERNAL, NULL, "not a session request");
    }
    return s_call(c, &req, r);
}

int lugre_client_destroy_session(lugre_client *c, uint32_t session_id)
{
    Lugre__V1__Reply *r = NULL;
    int rc = s_ref_call(c, LUGRE__V1__REQUEST__BODY_DESTROY, session_id, &r);
    lugre_client_reply_free(&r);
    return rc;
}

int lugre_client_list(lugre_client *c, lugre_session_info **out, size_t *n)
{
    *out = NULL;
    *n = 0;
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__List l = LUGRE__V1__LIST__INIT;
    req.body_case = LUGRE__V1__REQUEST__BODY_LIST;
    req.list = &l;
    Lugre__V1__Reply *r = NULL;
    int rc = s_call(c, &req, &r);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, list);
    size_t count = r->list->n_sessions;
    if (count > 0) {
        lugre_session_info *v = calloc(count, sizeof *v);
        if (!v) {
            lugre_client_reply_free(&r);
            return lugri_client_fail(c, LUGRE_ENOMEM, NULL, "out of memory");
        }
        for (size_t i = 0; i < count; i++)
            lugri_info_from_wire(r->list->sessions[i], &v[i]);
        *out = v;
        *n = count;
    }
    lugre_client_reply_free(&r);
    return LUGRE_OK;
}

int lugre_client_get(lugre_client *c, uint32_t session_id, lugre_session_detail *out)
{
    Lugre__V1__Reply *r = NULL;
    int rc = s_ref_call(c, LUGRE__V1__REQUEST__BODY_GET, session_id, &r);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, get);
    const Lugre__V1__GetReply *g = r->get;
    memset(out, 0, sizeof *out);
    lugri_info_from_wire(g->info, &out->info);
    lugri_model_from_wire(g->params, g->n_params, &out->model);
    out->n_params = g->n_params;
    lugri_inputs_from_wire(g->inputs, &out->inputs);
    lugri_state_from_wire(g->state, &out->state);
    lugri_outputs_from_wire(g->outputs, &out->outputs);
    lugri_metrics_from_wire(g->metrics, &out->metrics);
    lugri_solver_from_wire(g->solver, &out->solver);
    if (g->counters) {
        const Lugre__V1__Counters *k = g->counters;
        out->counters.steps = k->steps;
        out->counters.requests = k->requests;
        out->counters.errors = k->errors;
        out->counters.solver_steps = k->solver_steps;
        out->counters.rhs_evals = k->rhs_evals;
        out->counters.jac_evals = k->jac_evals;
        out->counters.samples_published = k->samples_published;
        out->counters.next_seq = k->next_seq;
        out->counters.deadline_misses = k->deadline_misses;
    }
    lugre_client_reply_free(&r);
    return LUGRE_OK;
}

int lugre_client_configure(lugre_client *c, uint32_t session_id, const char *const *set,
                           size_t n_set, uint32_t *config_version, uint64_t *effective_step)
{
    lugri_param_list pl;
    int rc = s_params(c, &pl, set, n_set);
    if (rc != LUGRE_OK)
        return rc;
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Configure cf = LUGRE__V1__CONFIGURE__INIT;
    cf.session_id = session_id;
    cf.n_params = pl.n;
    cf.params = pl.ptrs;
    req.body_case = LUGRE__V1__REQUEST__BODY_CONFIGURE;
    req.configure = &cf;
    Lugre__V1__Reply *r = NULL;
    rc = s_call(c, &req, &r);
    lugri_param_list_clear(&pl);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, configure);
    if (config_version)
        *config_version = r->configure->config_version;
    if (effective_step)
        *effective_step = r->configure->effective_step;
    lugre_client_reply_free(&r);
    return LUGRE_OK;
}

/* SetInputs with si's inputs filled in by the caller. */
static int s_set_inputs(lugre_client *c, Lugre__V1__SetInputs *si, uint64_t *effective_step)
{
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    req.body_case = LUGRE__V1__REQUEST__BODY_SET_INPUTS;
    req.set_inputs = si;
    Lugre__V1__Reply *r = NULL;
    int rc = s_call(c, &req, &r);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, set_inputs);
    if (effective_step)
        *effective_step = r->set_inputs->effective_step;
    lugre_client_reply_free(&r);
    return LUGRE_OK;
}

int lugre_client_update_inputs(lugre_client *c, uint32_t session_id, const double *vp,
                               const double *u, uint64_t *effective_step)
{
    if (!vp && !u)
        return lugri_client_fail(c, LUGRE_EINVAL, NULL, "give vp and/or u");
    Lugre__V1__SetInputs si = LUGRE__V1__SET_INPUTS__INIT;
    Lugre__V1__DoubleValue wvp = LUGRE__V1__DOUBLE_VALUE__INIT, wu = LUGRE__V1__DOUBLE_VALUE__INIT;
    si.session_id = session_id;
    if (vp) {
        wvp.value = *vp;
        si.vp = &wvp;
    }
    if (u) {
        wu.value = *u;
        si.u = &wu;
    }
    return s_set_inputs(c, &si, effective_step);
}

int lugre_client_set_inputs(lugre_client *c, uint32_t session_id, const lugre_inputs *in,
                            uint64_t *effective_step)
{
    Lugre__V1__SetInputs si = LUGRE__V1__SET_INPUTS__INIT;
    Lugre__V1__Inputs wi = LUGRE__V1__INPUTS__INIT;
    wi.vp = in->vp;
    wi.u = in->u;
    si.session_id = session_id;
    si.inputs = &wi;
    return s_set_inputs(c, &si, effective_step);
}

int lugre_client_step(lugre_client *c, uint32_t session_id, uint64_t expected_step, uint32_t count,
                      const lugre_inputs *in, lugre_step_result *out)
{
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Step st = LUGRE__V1__STEP__INIT;
    Lugre__V1__Inputs wi = LUGRE__V1__INPUTS__INIT;
    st.session_id = session_id;
    st.expected_step = expected_step;
    st.count = count;
    if (in) {
        wi.vp = in->vp;
        wi.u = in->u;
        st.set_inputs = 1;
        st.inputs = &wi;
    }
    req.body_case = LUGRE__V1__REQUEST__BODY_STEP;
    req.step = &st;
    Lugre__V1__Reply *r = NULL;
    int rc = s_call(c, &req, &r);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, step);
    if (out)
        lugri_step_from_wire(r->step, out);
    lugre_client_reply_free(&r);
    return LUGRE_OK;
}

void lugri_step_from_wire(const Lugre__V1__StepReply *sr, lugre_step_result *out)
{
    out->step_index = sr->step_index;
    out->t = sr->t;
    lugri_state_from_wire(sr->state, &out->state);
    lugri_outputs_from_wire(sr->outputs, &out->outputs);
    lugri_inputs_from_wire(sr->inputs, &out->inputs);
    lugri_metrics_from_wire(sr->metrics, &out->metrics);
    out->config_version = sr->config_version;
    size_t keep = sr->n_events;
    if (!out->events || keep > out->events_cap)
        keep = out->events ? out->events_cap : 0;
    for (size_t i = 0; i < keep; i++)
        lugri_event_from_wire(sr->events[i], &out->events[i]);
    out->n_events = keep;
    out->events_dropped = (uint64_t)sr->events_dropped + (sr->n_events - keep);
}

static int s_run(lugre_client *c, uint32_t session_id, double until, int stop,
                 uint64_t *target_step, double *target_t)
{
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Run run = LUGRE__V1__RUN__INIT;
    run.session_id = session_id;
    run.until = until;
    run.stop = stop ? 1 : 0;
    req.body_case = LUGRE__V1__REQUEST__BODY_RUN;
    req.run = &run;
    Lugre__V1__Reply *r = NULL;
    int rc = s_call(c, &req, &r);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, run);
    if (target_step)
        *target_step = r->run->target_step;
    if (target_t)
        *target_t = r->run->target_t;
    lugre_client_reply_free(&r);
    return LUGRE_OK;
}

int lugre_client_run(lugre_client *c, uint32_t session_id, double until, uint64_t *target_step,
                     double *target_t)
{
    return s_run(c, session_id, until, 0, target_step, target_t);
}

int lugre_client_run_stop(lugre_client *c, uint32_t session_id)
{
    return s_run(c, session_id, 0.0, 1, NULL, NULL);
}

int lugre_client_reset(lugre_client *c, uint32_t session_id, lugre_session_info *out)
{
    Lugre__V1__Reply *r = NULL;
    int rc = s_ref_call(c, LUGRE__V1__REQUEST__BODY_RESET, session_id, &r);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, reset);
    return s_session_reply(c, r, r->reset, out);
}

int lugre_client_snapshot(lugre_client *c, uint32_t session_id, void **blob, size_t *len,
                          uint64_t *step_index)
{
    *blob = NULL;
    *len = 0;
    Lugre__V1__Reply *r = NULL;
    int rc = s_ref_call(c, LUGRE__V1__REQUEST__BODY_SNAPSHOT, session_id, &r);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, snapshot);
    const ProtobufCBinaryData *d = &r->snapshot->snapshot;
    void *copy = malloc(d->len ? d->len : 1);
    if (!copy) {
        lugre_client_reply_free(&r);
        return lugri_client_fail(c, LUGRE_ENOMEM, NULL, "out of memory");
    }
    if (d->len)
        memcpy(copy, d->data, d->len);
    *blob = copy;
    *len = d->len;
    if (step_index)
        *step_index = r->snapshot->step_index;
    lugre_client_reply_free(&r);
    return LUGRE_OK;
}

int lugre_client_restore(lugre_client *c, const void *blob, size_t len, uint32_t into_session,
                         const char *label, lugre_session_info *out)
{
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Restore rs = LUGRE__V1__RESTORE__INIT;
    rs.snapshot.data = (uint8_t *)blob;
    rs.snapshot.len = len;
    rs.session_id = into_session;
    rs.label = (char *)(label ? label : "");
    req.body_case = LUGRE__V1__REQUEST__BODY_RESTORE;
    req.restore = &rs;
    Lugre__V1__Reply *r = NULL;
    int rc = s_call(c, &req, &r);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, restore);
    return s_session_reply(c, r, r->restore, out);
}

int lugre_client_fork(lugre_client *c, uint32_t session_id, const char *label,
                      lugre_session_info *out)
{
    void *blob = NULL;
    size_t len = 0;
    int rc = lugre_client_snapshot(c, session_id, &blob, &len, NULL);
    if (rc != LUGRE_OK)
        return rc;
    rc = lugre_client_restore(c, blob, len, 0, label, out);
    free(blob);
    return rc;
}

int lugre_client_read_trace(lugre_client *c, uint32_t session_id, uint64_t from_seq,
                            uint32_t max_samples, lugre_trace *out)
{
    if (!out || !out->samples || out->cap == 0)
        return lugri_client_fail(c, LUGRE_EINVAL, "samples", "no sample buffer");
    uint32_t want = max_samples;
    if (want == 0 || want > out->cap)
        want = out->cap > UINT32_MAX ? UINT32_MAX : (uint32_t)out->cap;
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__ReadTrace rt = LUGRE__V1__READ_TRACE__INIT;
    rt.session_id = session_id;
    rt.from_seq = from_seq;
    rt.max_samples = want;
    req.body_case = LUGRE__V1__REQUEST__BODY_READ_TRACE;
    req.read_trace = &rt;
    Lugre__V1__Reply *r = NULL;
    int rc = s_call(c, &req, &r);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, read_trace);
    const Lugre__V1__ReadTraceReply *tr = r->read_trace;
    const Lugre__V1__TraceBatch *b = tr->batch;
    out->n = 0;
    out->n_events = 0;
    out->oldest_seq = tr->oldest_seq;
    out->next_seq = tr->next_seq;
    out->first_seq = b ? b->first_seq : from_seq;
    out->lost = b ? b->lost : 0;
    out->step_index = b ? b->step_index : 0;
    out->config_version = b ? b->config_version : 0;
    if (b) {
        long len = lugri_batch_length(b);
        if (len < 0) {
            lugre_client_reply_free(&r);
            return lugri_client_fail(c, LUGRE_EPROTO, "batch",
                                     "trace batch columns differ in length");
        }
        size_t n = (size_t)len < out->cap ? (size_t)len : out->cap;
        if (n > want)
            n = want;
        lugri_batch_samples(b, 0, n, out->samples);
        out->n = n;
        size_t ne = b->n_events < out->events_cap ? b->n_events : out->events_cap;
        for (size_t i = 0; out->events && i < ne; i++)
            lugri_event_from_wire(b->events[i], &out->events[i]);
        out->n_events = out->events ? ne : 0;
    }
    lugre_client_reply_free(&r);
    return LUGRE_OK;
}

int lugre_client_linearize(lugre_client *c, const lugre_linearize_opts *o, lugre_linearization *out)
{
    lugri_param_list pl;
    int rc = s_params(c, &pl, o->set, o->n_set);
    if (rc != LUGRE_OK)
        return rc;
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Linearize li = LUGRE__V1__LINEARIZE__INIT;
    Lugre__V1__State ws;
    lugri_state_to_wire(&o->state, &ws);
    li.session_id = o->session_id;
    li.preset = (char *)(o->preset ? o->preset : "");
    li.n_params = pl.n;
    li.params = pl.ptrs;
    li.at_state = o->at_state ? 1 : 0;
    li.state = o->at_state ? &ws : NULL;
    req.body_case = LUGRE__V1__REQUEST__BODY_LINEARIZE;
    req.linearize = &li;
    Lugre__V1__Reply *r = NULL;
    rc = s_call(c, &req, &r);
    lugri_param_list_clear(&pl);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, linearize);
    const Lugre__V1__LinearizeReply *lr = r->linearize;
    if (lr->n_jacobian != LUGRE_NSTATE * LUGRE_NSTATE || lr->n_eigenvalues > LUGRE_NSTATE ||
        lr->n_characteristic_polynomial > LUGRE_NSTATE + 1) {
        lugre_client_reply_free(&r);
        return lugri_client_fail(c, LUGRE_EPROTO, "jacobian", "linearization of unexpected size");
    }
    memset(out, 0, sizeof *out);
    for (size_t i = 0; i < LUGRE_NSTATE; i++)
        for (size_t j = 0; j < LUGRE_NSTATE; j++)
            out->J[i][j] = lr->jacobian[i * LUGRE_NSTATE + j];
    out->n_eigenvalues = lr->n_eigenvalues;
    for (size_t i = 0; i < lr->n_eigenvalues; i++) {
        out->eigenvalues[i].re = lr->eigenvalues[i] ? lr->eigenvalues[i]->re : NAN;
        out->eigenvalues[i].im = lr->eigenvalues[i] ? lr->eigenvalues[i]->im : NAN;
    }
    out->n_charpoly = lr->n_characteristic_polynomial;
    for (size_t i = 0; i < out->n_charpoly; i++)
        out->charpoly[i] = lr->characteristic_polynomial[i];
    out->critical_damping = lr->critical_damping;
    lugri_state_from_wire(lr->state, &out->state);
    lugre_client_reply_free(&r);
    return LUGRE_OK;
}

int lugre_client_stats(lugre_client *c, lugre_stats *out)
{
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Stats st = LUGRE__V1__STATS__INIT;
    req.body_case = LUGRE__V1__REQUEST__BODY_STATS;
    req.stats = &st;
    Lugre__V1__Reply *r = NULL;
    int rc = s_call(c, &req, &r);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, stats);
    const Lugre__V1__StatsReply *s = r->stats;
    memset(out, 0, sizeof *out);
    out->sessions = s->sessions;
    out->requests = s->requests;
    out->steps = s->steps;
    out->errors = s->errors;
    out->uptime_s = s->uptime_s;
    out->samples_published = s->samples_published;
    out->sessions_created = s->sessions_created;
    out->sessions_expired = s->sessions_expired;
    out->bytes_in = s->bytes_in;
    out->bytes_out = s->bytes_out;
    out->retries_replayed = s->retries_replayed;
    out->heap_in_use_bytes = s->heap_in_use_bytes;
    out->heap_held_bytes = s->heap_held_bytes;
    out->state_write_errors = s->state_write_errors;
    out->deadline_misses = s->deadline_misses;
    out->connections_accepted = s->connections_accepted;
    out->fd_limit_reached = s->fd_limit_reached;
    out->handshake_failures = s->handshake_failures;
    out->connections_closed = s->connections_closed;
    out->connections_open = s->connections_open;
    out->fds_open = s->fds_open;
    out->fd_limit = s->fd_limit;
    out->memory_limit_bytes = s->memory_limit_bytes;
    out->memory_used_bytes = s->memory_used_bytes;
    out->memory_largest_client_bytes = s->memory_largest_client_bytes;
    out->memory_limit_per_client_bytes = s->memory_limit_per_client_bytes;
    out->memory_daemon_bytes = s->memory_daemon_bytes;
    out->state_unsaved_sessions = s->state_unsaved_sessions;
    lugre_client_reply_free(&r);
    return LUGRE_OK;
}
