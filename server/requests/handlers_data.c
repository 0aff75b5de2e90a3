/* handlers_data.c: Snapshot, Restore (into the same session or a new one: fork), ReadTrace,
 * Linearize. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "handlers.h"
#include "snapshot.h"

/* ---- Snapshot, Restore ------------------------------------------------------------------ */

int lugri_h_snapshot(lugri_service *svc, lugri_call *call)
{
    (void)svc;
    const lugri_session *s = call->session;
    uint8_t *blob = NULL;
    size_t len = 0;
    int rc = lugri_session_snapshot(s, &blob, &len);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc, NULL, "snapshot: %s", lugre_strerror(rc));
    Lugre__V1__SnapshotReply *r = LUGRI_ARENA_NEW(call->arena, Lugre__V1__SnapshotReply);
    uint8_t *copy = lugri_arena_alloc(call->arena, len);
    if (!r || !copy) {
        free(blob);
        return lugri_reply_nomem(call->rb);
    }
    memcpy(copy, blob, len);
    free(blob);
    lugre__v1__snapshot_reply__init(r);
    r->snapshot.data = copy;
    r->snapshot.len = len;
    r->format_version = LUGRI_SNAPSHOT_FORMAT;
    r->step_index = lugre_sim_step_index(lugri_session_sim(s));
    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_SNAPSHOT;
    call->rb->reply.snapshot = r;
    return LUGRE_OK;
}

/* Session options of a fork from the snapshot's metadata, held to this daemon's limits. */
static int s_fork_opts(lugri_service *svc, lugri_call *call, const lugri_snapshot_meta *m,
                       const char *label, lugri_session_opts *so)
{
    const lugre_server_config *c = &svc->cfg;
    memset(so, 0, sizeof *so);
    so->label = label && label[0] ? label : m->label;
    if (strlen(so->label) > LUGRI_SNAPSHOT_MAX_LABEL)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "label", "label longer than %u bytes",
                                LUGRI_SNAPSHOT_MAX_LABEL);
    so->preset = m->preset;
    so->mode = m->mode ? LUGRI_SESSION_REALTIME : LUGRI_SESSION_LOCKSTEP;
    so->rt_factor = m->rt_factor;
    so->shared = (int)m->shared;
    so->idle_timeout_s = m->idle_timeout_s;
    so->stream_enabled = (int)m->stream_enabled;
    so->decimation = m->decimation;
    so->batch = m->batch < c->max_samples_per_batch ? m->batch : c->max_samples_per_batch;
    if (m->ring_capacity > c->max_ring_capacity)
        return lugri_reply_fail(call->rb, LUGRE_ELIMIT, "snapshot",
                                "the snapshot's ring_capacity %u exceeds max_ring_capacity %u",
                                m->ring_capacity, c->max_ring_capacity);
    so->ring_capacity = m->ring_capacity;
    if (so->stream_enabled && so->ring_capacity < so->batch)
        so->ring_capacity = so->batch;
    return LUGRE_OK;
}

int lugri_h_restore(lugri_service *svc, lugri_call *call)
{
    const Lugre__V1__Restore *r = call->req->restore;
    char err[256];
    lugre_sim_saved sv;
    lugri_snapshot_meta m;
    int rc = lugri_snapshot_decode(r->snapshot.data, r->snapshot.len, &sv, &m, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc, "snapshot", "%s", err);
    lugri_session *s = call->session;
    if (!s) { /* fork: a new session */
        lugri_session_opts so;
        if ((rc = s_fork_opts(svc, call, &m, r->label, &so)) != LUGRE_OK)
            return rc;
        if ((rc = lugri_h_new_session(svc, call, &sv.model, &sv.opts, &so, &sv, &s)) != LUGRE_OK)
            return rc;
        LOG_DEBUG(svc->log, "session %u restored from a snapshot of session %u at step %llu",
                  lugri_session_id(s), m.source_id, (unsigned long long)sv.step_index);
        call->session = s;
        return lugri_h_session_reply(call, s, LUGRE__V1__REPLY__BODY_RESTORE);
    }
    /* in place: build the new simulator apart, swap only when everything checked out */
    if (sv.opts.max_internal_steps > (long)svc->cfg.max_internal_steps)
        return lugri_reply_fail(call->rb, LUGRE_ELIMIT, "snapshot",
                                "the snapshot's max_internal_steps %ld exceeds this daemon's "
                                "limit %u (lugred --max-internal-steps)",
                                sv.opts.max_internal_steps, svc->cfg.max_internal_steps);
    lugre_sim *sim = NULL;
    if (lugri_session_make_sim(&sim, &sv.model, &sv.opts, &sv, err, sizeof err) != LUGRE_OK)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "snapshot", "%s", err);
    if (!lugre_sim_exact(sim))
        LOG_WARN(svc->log,
                 "session %u: a snapshot restored not bit for bit: %s; it continues from its "
                 "state (docs/state.md)",
                 lugri_session_id(s), lugre_inexact_text(lugre_sim_inexact(sim)));
    lugri_session_flush(s, &svc->sink);
    if (lugri_session_sched_get(s)->run == LUGRI_RUN_UNTIL)
        lugri_service_set_running(svc, s, LUGRI_RUN_NONE, UINT64_MAX);
    lugri_session_replace_sim(s, &sim);
    /* the branch left behind leaves the trace (flushed above, so the stream has sent it):
     * read from the ring, t goes on from the restored time and never back. Half a step of
     * slack keeps the sample of the restored step itself whatever the rounding of its t. */
    const lugre_sim *now = lugri_session_sim(s);
    lugri_ring *ring = lugri_session_ring(s);
    uint64_t cut =
        ring ? lugri_ring_cut_after(ring, lugre_sim_time(now) + 0.5 * lugre_sim_opts(now)->dt) : 0;
    if (lugri_session_sched_get(s)->run ==
        LUGRI_RUN_REALTIME) /* the clock restarts from the restored step */
        lugri_service_set_running(svc, s, LUGRI_RUN_REALTIME,
                                  lugri_session_sched_get(s)->run_target);
    LOG_DEBUG(svc->log,
              "session %u restored in place to step %llu; %llu samples after it cut from its "
              "trace",
              lugri_session_id(s), (unsigned long long)sv.step_index, (unsigned long long)cut);
    return lugri_h_session_reply(call, s, LUGRE__V1__REPLY__BODY_RESTORE);
}

/* ---- ReadTrace -------------------------------------------------------------------------- */

int lugri_h_read_trace(lugri_service *svc, lugri_call *call)
{
    const lugri_session *s = call->session;
    const Lugre__V1__ReadTrace *rt = call->req->read_trace;
    if (!lugri_session_ring(s))
        return lugri_reply_fail(call->rb, LUGRE_ESTATE, "session_id",
                                "session %u keeps no trace (Create it with stream.enabled or "
                                "ring_capacity)",
                                lugri_session_id(s));
    if (rt->from_seq > lugri_session_ring(s)->next_seq)
        return lugri_reply_fail(
            call->rb, LUGRE_EINVAL, "from_seq", "from_seq %llu is beyond next_seq %llu",
            (unsigned long long)rt->from_seq, (unsigned long long)lugri_session_ring(s)->next_seq);
    size_t max = svc->cfg.max_samples_per_batch;
    if (rt->max_samples && rt->max_samples < max)
        max = rt->max_samples;
    Lugre__V1__ReadTraceReply *r = LUGRI_ARENA_NEW(call->arena, Lugre__V1__ReadTraceReply);
    Lugre__V1__TraceBatch *tb = LUGRI_ARENA_NEW(call->arena, Lugre__V1__TraceBatch);
    if (!r || !tb)
        return lugri_reply_nomem(call->rb);
    lugre__v1__read_trace_reply__init(r);
    if (lugri_stream_read(lugri_session_ring(s), lugri_session_id(s), rt->from_seq, max, tb,
                          call->arena) != LUGRE_OK)
        return lugri_reply_nomem(call->rb);
    if (tb->n_t == 0) {
        tb->step_index = lugre_sim_step_index(lugri_session_sim(s));
        tb->config_version = lugre_sim_config_version(lugri_session_sim(s));
    }
    r->batch = tb;
    r->oldest_seq = lugri_ring_oldest(lugri_session_ring(s));
    r->next_seq = lugri_session_ring(s)->next_seq;
    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_READ_TRACE;
    call->rb->reply.read_trace = r;
    return LUGRE_OK;
}

/* ---- Linearize -------------------------------------------------------------------------- */

int lugri_h_linearize(lugri_service *svc, lugri_call *call)
{
    (void)svc;
    const Lugre__V1__Linearize *q = call->req->linearize;
    const lugri_session *s = call->session;
    char err[256], field[96];
    lugre_params p;
    lugre_inputs in;
    lugre_state st;
    if (s) {
        if ((q->preset && q->preset[0]) || q->n_params)
            return lugri_reply_fail(call->rb, LUGRE_EINVAL, "preset",
                                    "give a session_id or a preset with params, not both");
        p = *lugre_sim_params(lugri_session_sim(s));
        in = *lugre_sim_inputs(lugri_session_sim(s));
        lugre_sim_state(lugri_session_sim(s), &st);
    } else {
        lugre_model m;
        const char *preset = q->preset && q->preset[0] ? q->preset : "paper-fig4";
        int rc = lugre_model_preset(&m, preset, err, sizeof err);
        if (rc != LUGRE_OK)
            return lugri_reply_fail(call->rb, rc, "preset", "%s", err);
        rc = lugri_wire_params_from_msg_checked(q->params, q->n_params, LUGRI_WIRE_PATCH_ALL, &m,
                                                field, sizeof field, err, sizeof err);
        if (rc != LUGRE_OK)
            return lugri_reply_fail(call->rb, rc, field, "%s", err);
        p = m.p;
        in = m.in;
        st = m.x0;
    }
    if (q->at_state) {
        if (!q->state)
            return lugri_reply_fail(call->rb, LUGRE_EINVAL, "state", "at_state without a state");
        int rc = lugri_wire_state_from_msg_checked(q->state, &st, "state.", field, sizeof field,
                                                   err, sizeof err);
        if (rc != LUGRE_OK)
            return lugri_reply_fail(call->rb, rc, field, "%s", err);
    }
    lugre_linearization lin = {.n_eigenvalues = LUGRE_NSTATE, .n_charpoly = 4, .state = st};
    double y[LUGRE_NSTATE];
    lugre_state_to_array(&st, y);
    lugre_plant_jac(&p, &in, y, lin.J);
    int rc = lugre_eigenvalues(&p, &in, &st, lin.eigenvalues);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc, "state", "eigenvalues: %s", lugre_strerror(rc));
    lugre_charpoly_origin(&p, lin.charpoly);
    lin.critical_damping = lugre_critical_damping(&p);
    lugri_wire_linearization_msg *buf = LUGRI_ARENA_NEW(call->arena, lugri_wire_linearization_msg);
    if (!buf)
        return lugri_reply_nomem(call->rb);
    Lugre__V1__LinearizeReply *r = lugri_wire_linearization_to_msg(&lin, buf);
    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_LINEARIZE;
    call->rb->reply.linearize = r;
    return LUGRE_OK;
}
