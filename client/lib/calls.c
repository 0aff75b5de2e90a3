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

static int s_params(lugre_client *c, lugri_wire_params *pl, const char *const *set, size_t n)
{
    char err[200];
    int rc = lugri_wire_assignments_to_msg(set, n, pl, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_client_fail(c, rc, "params", "%s", err);
    return LUGRE_OK;
}

static int s_session_reply(lugre_client *c, Lugre__V1__Reply *r, Lugre__V1__SessionReply *sr,
                           lugre_session_info *out)
{
    (void)c;
    if (out)
        lugri_wire_session_info_from_msg(sr ? sr->info : NULL, out);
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
    lugri_wire_hello_from_msg(hr, &info);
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
    lugri_wire_params pl;
    int rc = s_params(c, &pl, o->set, o->n_set);
    if (rc != LUGRE_OK)
        return rc;
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    lugri_wire_create_msg cr;
    req.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    req.create = lugri_wire_create_to_msg(o, &pl, &cr);
    Lugre__V1__Reply *r = NULL;
    rc = s_call(c, &req, &r);
    lugri_wire_params_free(&pl);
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
            lugri_wire_session_info_from_msg(r->list->sessions[i], &v[i]);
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
    lugri_wire_session_info_from_msg(g->info, &out->info);
    lugri_wire_params_from_msg(g->params, g->n_params, &out->model);
    out->n_params = g->n_params;
    lugri_wire_inputs_from_msg(g->inputs, &out->inputs);
    lugri_wire_state_from_msg(g->state, &out->state);
    lugri_wire_outputs_from_msg(g->outputs, &out->outputs);
    lugri_wire_metrics_from_msg(g->metrics, &out->metrics);
    lugri_wire_solver_from_msg(g->solver, &out->solver);
    lugri_wire_counters_from_msg(g->counters, &out->counters);
    lugre_client_reply_free(&r);
    return LUGRE_OK;
}

int lugre_client_configure(lugre_client *c, uint32_t session_id, const char *const *set,
                           size_t n_set, uint32_t *config_version, uint64_t *effective_step)
{
    lugri_wire_params pl;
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
    lugri_wire_params_free(&pl);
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
    Lugre__V1__Inputs wi;
    lugri_wire_inputs_to_msg(in, &wi);
    si.session_id = session_id;
    si.inputs = &wi;
    return s_set_inputs(c, &si, effective_step);
}

int lugre_client_step(lugre_client *c, uint32_t session_id, uint64_t expected_step, uint32_t count,
                      const lugre_inputs *in, lugre_step_result *out)
{
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Step st;
    Lugre__V1__Inputs wi;
    const lugre_batch_item it = {
        .session_id = session_id, .expected_step = expected_step, .count = count, .inputs = in};
    lugri_wire_step_request_to_msg(&it, &st, &wi);
    req.body_case = LUGRE__V1__REQUEST__BODY_STEP;
    req.step = &st;
    Lugre__V1__Reply *r = NULL;
    int rc = s_call(c, &req, &r);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, step);
    if (out)
        lugri_wire_step_from_msg(r->step, out);
    lugre_client_reply_free(&r);
    return LUGRE_OK;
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
    rc = lugri_wire_trace_from_msg(r->read_trace, from_seq, want, out);
    lugre_client_reply_free(&r);
    if (rc != LUGRE_OK)
        return lugri_client_fail(c, rc, "batch", "trace batch columns differ in length");
    return LUGRE_OK;
}

int lugre_client_linearize(lugre_client *c, const lugre_linearize_opts *o, lugre_linearization *out)
{
    lugri_wire_params pl;
    int rc = s_params(c, &pl, o->set, o->n_set);
    if (rc != LUGRE_OK)
        return rc;
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Linearize li;
    Lugre__V1__State ws;
    lugri_wire_linearize_to_msg(o, &pl, &li, &ws);
    req.body_case = LUGRE__V1__REQUEST__BODY_LINEARIZE;
    req.linearize = &li;
    Lugre__V1__Reply *r = NULL;
    rc = s_call(c, &req, &r);
    lugri_wire_params_free(&pl);
    if (rc != LUGRE_OK)
        return rc;
    S_BODY(c, r, linearize);
    rc = lugri_wire_linearization_from_msg(r->linearize, out);
    lugre_client_reply_free(&r);
    if (rc != LUGRE_OK)
        return lugri_client_fail(c, rc, "jacobian", "linearization of unexpected size");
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
    lugri_wire_stats_from_msg(r->stats, out);
    lugre_client_reply_free(&r);
    return LUGRE_OK;
}
