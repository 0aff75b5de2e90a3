/* step_apply.c: what Step and BatchStep's items share (step_apply.h). The exactly-once rule:
 * once the inputs are set, the request counts as applied and its reply is cached, error or
 * not; everything before that changes nothing. */
#include <stdio.h>

#include "handlers.h"
#include "step_apply.h"

int lugri_step_check(lugri_service *svc, lugri_call *call, const Lugre__V1__Step *st,
                     lugri_step_plan *plan)
{
    lugri_session *s = call->session;
    uint64_t rid = call->req->request_id;
    /* a retry of the last applied Step: the same bytes again, no stepping. The daemon's
     * retry cache (dispatch.c) answers most retries of clients with a client_id before this;
     * this one also serves clients without, and retries that cross a restart. */
    size_t len;
    const uint8_t *cached =
        lugri_session_cached_reply(s, call->req->client_id, rid, st->expected_step, &len);
    if (cached) {
        LOG_DEBUG(svc->log, "session %u: request %llu is a retry, replaying its reply",
                  lugri_session_id(s), (unsigned long long)rid);
        call->raw = cached;
        call->raw_len = len;
        svc->stats.step_replays++;
        return LUGRE_OK;
    }
    uint32_t max = svc->cfg.max_steps_per_request;
    if (st->count == 0)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "count", "count must be at least 1");
    if (st->count > max)
        return lugri_reply_fail(call->rb, LUGRE_ELIMIT, "count",
                                "count %u exceeds max_steps_per_request %u (use Run for long "
                                "spans)",
                                st->count, max);
    uint64_t now = lugre_sim_step_index(lugri_session_sim(s));
    if (lugri_session_sched_get(s)->run != LUGRI_RUN_NONE) {
        lugri_reply_fail(call->rb, LUGRE_ESTATE, "session_id",
                         "session %u is advancing on its own (Run or real time); stop it "
                         "with Run{stop} first",
                         lugri_session_id(s));
        call->rb->error.current_step = now;
        return LUGRE_ESTATE;
    }
    if (st->expected_step != now) {
        lugri_reply_fail(call->rb, LUGRE_ESTATE, "expected_step",
                         "expected_step %llu but session %u is at step %llu",
                         (unsigned long long)st->expected_step, lugri_session_id(s),
                         (unsigned long long)now);
        call->rb->error.current_step = now;
        return LUGRE_ESTATE;
    }
    plan->count = st->count;
    plan->expected = st->expected_step;
    plan->has_inputs = st->set_inputs;
    return st->set_inputs ? lugri_step_inputs_from_pb(call, st->inputs, &plan->in) : LUGRE_OK;
}

int lugri_step_inputs_from_pb(lugri_call *call, const Lugre__V1__Inputs *pb, lugre_inputs *in)
{
    char err[256], field[96] = "";
    if (!pb)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "inputs", "inputs are not set");
    int rc =
        lugri_wire_inputs_from_msg_checked(pb, in, "inputs.", field, sizeof field, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc, field[0] ? field : "inputs", "%s", err);
    return LUGRE_OK;
}

/* The simulator checks the ranges again: a refusal names the inputs as a whole. */
static int s_give_inputs(lugri_call *call, const lugre_inputs *in)
{
    char err[256];
    int rc = lugre_sim_set_inputs(lugri_session_sim(call->session), in, err, sizeof err);
    return rc == LUGRE_OK ? rc : lugri_reply_fail(call->rb, rc, "inputs", "%s", err);
}

int lugri_step_set_inputs(lugri_call *call, const lugri_step_plan *plan)
{
    return plan->has_inputs ? s_give_inputs(call, &plan->in) : LUGRE_OK;
}

int lugri_step_set_inputs_pb(lugri_call *call, const Lugre__V1__Inputs *pb)
{
    lugre_inputs in;
    int rc = lugri_step_inputs_from_pb(call, pb, &in);
    return rc == LUGRE_OK ? s_give_inputs(call, &in) : rc;
}

int lugri_step_set_inputs_request(lugri_call *call, const Lugre__V1__SetInputs *si)
{
    if (!si->vp && !si->u)
        return lugri_step_set_inputs_pb(call, si->inputs);
    if (si->inputs)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "inputs",
                                "give inputs, or vp and/or u alone, not both");
    const lugre_inputs *next = lugre_sim_next_inputs(lugri_session_sim(call->session));
    Lugre__V1__Inputs pb = LUGRE__V1__INPUTS__INIT;
    pb.vp = si->vp ? si->vp->value : next->vp;
    pb.u = si->u ? si->u->value : next->u;
    char err[256], field[96] = "";
    lugre_inputs in;
    int rc = lugri_wire_inputs_from_msg_checked(&pb, &in, "", field, sizeof field, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc, field[0] ? field : "inputs", "%s", err);
    return s_give_inputs(call, &in);
}

int lugri_step_budget_spent(uint32_t done, double deadline, double max_step_ms, char *err,
                            size_t errlen)
{
    if (!done || (done & 3) != 0 || lugri_mono_ms() <= deadline)
        return 0;
    snprintf(err, errlen, "the request's time budget of %g ms ran out (--max-step-ms)",
             max_step_ms);
    return 1;
}

void lugri_step_record(lugri_service *svc, lugri_call *call, lugri_step_events *ev,
                       const lugre_step_out *out)
{
    lugri_session_record(call->session, out, &svc->sink);
    size_t limit = svc->cfg.max_samples_per_batch;
    ev->dropped += out->events_dropped;
    for (unsigned i = 0; i < out->n_events; i++) {
        if (!ev->v && limit) {
            ev->cap = limit;
            ev->v = lugri_arena_calloc(call->arena, ev->cap, sizeof *ev->v);
        }
        Lugre__V1__Event *e = NULL;
        Lugre__V1__State *es = NULL;
        if (ev->v && ev->n < ev->cap) {
            e = LUGRI_ARENA_NEW(call->arena, Lugre__V1__Event);
            es = LUGRI_ARENA_NEW(call->arena, Lugre__V1__State);
        }
        if (e && es) {
            lugri_wire_event_to_msg(&out->events[i], out->step_index, e, es);
            ev->v[ev->n++] = e;
        } else {
            ev->dropped++;
        }
    }
}

int lugri_step_reply(lugri_service *svc, lugri_call *call, const lugri_step_plan *plan,
                     const lugri_step_events *ev, const lugre_step_out *last, uint32_t done, int rc,
                     const char *err)
{
    lugri_session *s = call->session;
    call->cache_step = 1; /* applied: its reply is what a retry gets, error or not */
    call->cache_expected = plan->expected;
    svc->stats.steps += done;
    lugri_session_flush(s, &svc->sink);
    if (rc != LUGRE_OK) {
        uint64_t at = lugre_sim_step_index(lugri_session_sim(s));
        lugri_reply_fail(
            call->rb, rc, NULL, "step %u of %u failed: %s; %s (session at step %llu, intact)",
            done + 1, plan->count, err,
            done ? "the steps before it were kept" : "no step was applied", (unsigned long long)at);
        call->rb->error.current_step = at;
        return rc;
    }
    lugri_wire_step_msg *buf = LUGRI_ARENA_NEW(call->arena, lugri_wire_step_msg);
    if (!buf || !last)
        return lugri_reply_nomem(call->rb);
    lugre_step_result res = {.step_index = last->step_index,
                             .t = last->t,
                             .state = last->s,
                             .outputs = last->y,
                             .inputs = *lugre_sim_inputs(lugri_session_sim(s)),
                             .events_dropped = ev->dropped,
                             .config_version = last->config_version};
    lugre_sim_metrics(lugri_session_sim(s), &res.metrics);
    Lugre__V1__StepReply *r = lugri_wire_step_to_msg(&res, buf, NULL, NULL, NULL);
    r->n_events = ev->n; /* already messages in the arena (lugri_step_record) */
    r->events = ev->v;
    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_STEP;
    call->rb->reply.step = r;
    return LUGRE_OK;
}
