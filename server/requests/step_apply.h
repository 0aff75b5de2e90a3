/* step_apply.h: the parts of a Step that Step (handlers_sim.c) and every item of a BatchStep
 * (handlers_batch.c) share: the checks before anything changes, the record of each step
 * taken (ring, stream, events), and the reply of an applied Step; SetInputs sets its inputs
 * as a Step does. Step takes its steps one
 * by one in the loop's thread; BatchStep takes them on the batch threads and records them
 * afterwards in the loop's. */
#ifndef LUGRI_SERVER_STEP_APPLY_H
#define LUGRI_SERVER_STEP_APPLY_H

#include "dispatch.h"

/* What a checked Step will do. */
typedef struct lugri_step_plan {
    uint32_t count;
    uint64_t expected; /* the step it starts from */
    int has_inputs;
    lugre_inputs in; /* converted from the request, not yet validated by the simulator */
} lugri_step_plan;

/* The events of the steps taken so far, for the reply (at most max_samples_per_batch). */
typedef struct lugri_step_events {
    Lugre__V1__Event **v;
    size_t n, cap;
    uint32_t dropped;
} lugri_step_events;

/* The checks of Step st on call->session, nothing changed: a retry of the last applied Step
 * (call->raw set to its first reply, LUGRE_OK, plan untouched), count, a session advancing
 * on its own, expected_step, the inputs' fields. LUGRE_OK with *plan, or the code of
 * lugri_reply_fail. */
int lugri_step_check(lugri_service *svc, lugri_call *call, const Lugre__V1__Step *st,
                     lugri_step_plan *plan);
/* plan's inputs given to the simulator (it checks their ranges); the error reply if not. */
int lugri_step_set_inputs(lugri_call *call, const lugri_step_plan *plan);
/* A request's inputs (pb, NULL when not sent) converted into *in: LUGRE_OK, or the error reply
 * naming the field ("inputs.vp", ...). Nothing changed. */
int lugri_step_inputs_from_pb(lugri_call *call, const Lugre__V1__Inputs *pb, lugre_inputs *in);
/* Both of the above for SetInputs: pb converted and given to call->session's simulator. */
int lugri_step_set_inputs_pb(lugri_call *call, const Lugre__V1__Inputs *pb);
/* SetInputs: its whole `inputs`, or its `vp` and/or `u` over the inputs the next step would
 * hold; a refusal names the field as the request gave it (inputs.vp, or vp). */
int lugri_step_set_inputs_request(lugri_call *call, const Lugre__V1__SetInputs *si);
/* One step taken (lugre_sim_step's out) recorded in call->session: counted, into its ring and
 * stream, its events into ev. */
void lugri_step_record(lugri_service *svc, lugri_call *call, lugri_step_events *ev,
                       const lugre_step_out *out);
/* Whether a request's time budget (--max-step-ms) is spent after `done` of its steps: looked
 * at every fourth step, never before the first (a Step always takes one). 1 with the reason
 * in err. Safe on any thread. */
int lugri_step_budget_spent(uint32_t done, double deadline, double max_step_ms, char *err,
                            size_t errlen);
/* The reply of an applied Step (its inputs set): `done` of plan->count steps taken, `last`
 * the latest (NULL when none), rc and err what stopped it (LUGRE_OK: nothing). Publishes what
 * the stream holds, and marks the reply for the session's exactly-once cache. */
int lugri_step_reply(lugri_service *svc, lugri_call *call, const lugri_step_plan *plan,
                     const lugri_step_events *ev, const lugre_step_out *last, uint32_t done, int rc,
                     const char *err);

#endif
