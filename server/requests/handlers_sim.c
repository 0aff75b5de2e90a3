/* handlers_sim.c: Configure, SetInputs, Step (exactly-once), Run, Reset. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "handlers.h"
#include "step_apply.h"

/* ---- Configure, SetInputs --------------------------------------------------------------- */

int lugri_h_configure(lugri_service *svc, lugri_call *call)
{
    (void)svc;
    lugri_session *s = call->session;
    const Lugre__V1__Configure *c = call->req->configure;
    char err[256], field[96];
    if (c->n_params == 0)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "params", "an empty patch changes nothing");
    /* patch on top of what the next step will use: a pending patch replaces the model's */
    lugre_sim_saved sv;
    lugre_sim_save(lugri_session_sim(s), &sv);
    lugre_model m = sv.model;
    if (sv.has_pending)
        m.p = sv.pending;
    int rc = lugri_wire_params_from_msg_checked(c->params, c->n_params, LUGRI_WIRE_PATCH_PARAMS, &m,
                                                field, sizeof field, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc, field, "%s", err);
    uint32_t version = 0;
    rc = lugre_sim_configure(lugri_session_sim(s), &m.p, &version, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc, "params", "%s", err);
    Lugre__V1__ConfigureReply *r = LUGRI_ARENA_NEW(call->arena, Lugre__V1__ConfigureReply);
    if (!r)
        return lugri_reply_nomem(call->rb);
    lugre__v1__configure_reply__init(r);
    r->config_version = version;
    r->effective_step = lugre_sim_step_index(lugri_session_sim(s)) + 1;
    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_CONFIGURE;
    call->rb->reply.configure = r;
    return LUGRE_OK;
}

int lugri_h_set_inputs(lugri_service *svc, lugri_call *call)
{
    (void)svc;
    lugri_session *s = call->session;
    int rc = lugri_step_set_inputs_request(call, call->req->set_inputs);
    if (rc != LUGRE_OK)
        return rc;
    Lugre__V1__SetInputsReply *r = LUGRI_ARENA_NEW(call->arena, Lugre__V1__SetInputsReply);
    if (!r)
        return lugri_reply_nomem(call->rb);
    lugre__v1__set_inputs_reply__init(r);
    r->effective_step = lugre_sim_step_index(lugri_session_sim(s)) + 1;
    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_SET_INPUTS;
    call->rb->reply.set_inputs = r;
    return LUGRE_OK;
}

/* ---- Step ------------------------------------------------------------------------------- */

/* Step on call->session (resolved): step_apply.h's checks, the steps one by one in the loop's
 * thread until the request's budget (--max-step-ms), the reply. */
int lugri_h_step(lugri_service *svc, lugri_call *call)
{
    const Lugre__V1__Step *st = call->req->step;
    double deadline = lugri_mono_ms() + svc->cfg.max_step_ms;
    lugri_step_plan plan;
    int rc = lugri_step_check(svc, call, st, &plan);
    if (rc != LUGRE_OK || call->raw)
        return rc;
    if ((rc = lugri_step_set_inputs(call, &plan)) != LUGRE_OK)
        return rc;
    lugre_step_out out;
    lugri_step_events ev = {0};
    char err[256] = "";
    uint32_t done = 0;
    for (; done < plan.count; done++) { /* no request holds the loop: the deadline */
        if (lugri_step_budget_spent(done, deadline, svc->cfg.max_step_ms, err, sizeof err)) {
            rc = LUGRE_ELIMIT;
            break;
        }
        rc = lugre_sim_step(lugri_session_sim(call->session), &out, err, sizeof err);
        if (rc != LUGRE_OK)
            break;
        lugri_step_record(svc, call, &ev, &out);
    }
    return lugri_step_reply(svc, call, &plan, &ev, done ? &out : NULL, done, rc, err);
}

/* ---- Run, Reset ------------------------------------------------------------------------- */

static int s_run_reply(lugri_call *call, uint64_t target, double dt)
{
    Lugre__V1__RunReply *r = LUGRI_ARENA_NEW(call->arena, Lugre__V1__RunReply);
    if (!r)
        return lugri_reply_nomem(call->rb);
    lugre__v1__run_reply__init(r);
    r->target_step = target;
    r->target_t = (double)target * dt;
    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_RUN;
    call->rb->reply.run = r;
    return LUGRE_OK;
}

int lugri_h_run(lugri_service *svc, lugri_call *call)
{
    lugri_session *s = call->session;
    const Lugre__V1__Run *run = call->req->run;
    uint64_t step = lugre_sim_step_index(lugri_session_sim(s));
    double dt = lugre_sim_opts(lugri_session_sim(s))->dt, t = lugre_sim_time(lugri_session_sim(s));
    if (run->stop) {
        if (lugri_session_sched_get(s)->run != LUGRI_RUN_NONE)
            LOG_DEBUG(svc->log, "session %u stopped at step %llu", lugri_session_id(s),
                      (unsigned long long)step);
        lugri_service_set_running(svc, s, LUGRI_RUN_NONE, UINT64_MAX);
        return s_run_reply(call, step, dt);
    }
    if (!isfinite(run->until) || run->until < 0)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "until",
                                "until = %g must be a finite time >= 0", run->until);
    if (run->until / dt > 9e15)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "until",
                                "until = %g is more than 9e15 steps of dt = %g away", run->until,
                                dt);
    uint64_t target = (uint64_t)ceil(run->until / dt - 1e-9);
    if (lugri_session_mode_of(s) == LUGRI_SESSION_REALTIME) {
        /* real time: (re)start the clock; until 0 means no end */
        uint64_t end = run->until == 0 ? UINT64_MAX : target;
        if (end <= step)
            return lugri_reply_fail(call->rb, LUGRE_ESTATE, "until",
                                    "until = %g is not ahead of the session's t = %g", run->until,
                                    t);
        lugri_service_set_running(svc, s, LUGRI_RUN_REALTIME, end);
        return s_run_reply(call, end == UINT64_MAX ? 0 : end, dt);
    }
    if (target < step)
        return lugri_reply_fail(call->rb, LUGRE_ESTATE, "until",
                                "until = %g is behind the session's t = %g (Reset first)",
                                run->until, t);
    if (target > step)
        lugri_service_set_running(svc, s, LUGRI_RUN_UNTIL, target);
    return s_run_reply(call, target, dt);
}

int lugri_h_reset(lugri_service *svc, lugri_call *call)
{
    lugri_session *s = call->session;
    if (lugri_session_sched_get(s)->run == LUGRI_RUN_UNTIL)
        lugri_service_set_running(svc, s, LUGRI_RUN_NONE, UINT64_MAX);
    lugri_session_flush(s, &svc->sink);
    lugri_session_reset(s, lugri_mono_ms());
    if (lugri_session_sched_get(s)->run ==
        LUGRI_RUN_REALTIME) /* its clock restarts at step 0: a new deadline */
        lugri_service_set_running(svc, s, LUGRI_RUN_REALTIME,
                                  lugri_session_sched_get(s)->run_target);
    Lugre__V1__SessionReply *r = LUGRI_ARENA_NEW(call->arena, Lugre__V1__SessionReply);
    if (!r)
        return lugri_reply_nomem(call->rb);
    lugre__v1__session_reply__init(r);
    if (!(r->info = lugri_h_session_info(call->arena, s)))
        return lugri_reply_nomem(call->rb);
    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_RESET;
    call->rb->reply.reset = r;
    return LUGRE_OK;
}
