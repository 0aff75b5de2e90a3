/* handlers.h: one h_<request>() per lugre.v1 request, all of the lugre_handler_fn shape.
 * Handlers see the service and the call, never a socket. Split by theme:
 *   handlers_session.c  Hello, Create, Destroy, List, Get, Stats
 *   handlers_sim.c      Configure, SetInputs, Step, Run, Reset
 *   handlers_data.c     Snapshot, Restore, ReadTrace, Linearize
 *   handlers_batch.c    BatchStep */
#ifndef LUGRE_SERVER_HANDLERS_H
#define LUGRE_SERVER_HANDLERS_H

#include "dispatch.h"

int h_hello(lugre_service *svc, lugre_call *call);
int h_create(lugre_service *svc, lugre_call *call);
int h_destroy(lugre_service *svc, lugre_call *call);
int h_list(lugre_service *svc, lugre_call *call);
int h_get(lugre_service *svc, lugre_call *call);
int h_stats(lugre_service *svc, lugre_call *call);
int h_configure(lugre_service *svc, lugre_call *call);
int h_set_inputs(lugre_service *svc, lugre_call *call);
int h_step(lugre_service *svc, lugre_call *call);
int h_run(lugre_service *svc, lugre_call *call);
int h_reset(lugre_service *svc, lugre_call *call);
int h_snapshot(lugre_service *svc, lugre_call *call);
int h_restore(lugre_service *svc, lugre_call *call);
int h_read_trace(lugre_service *svc, lugre_call *call);
int h_linearize(lugre_service *svc, lugre_call *call);
int h_batch_step(lugre_service *svc, lugre_call *call);

/* Shared by several handlers: SessionInfo of s (strings copied into the arena). */
Lugre__V1__SessionInfo *lugre_h_session_info(lugre_arena *a, const lugre_session *s);
/* Sets a SessionReply body (Create, Destroy, Reset, Restore) describing s. */
int lugre_h_session_reply(lugre_call *call, const lugre_session *s, int body_case);
/* Builds a session from a model, solver settings and session options (Create), and for a
 * Restore into a new session brings its simulator to the saved state sv (NULL: none). */
int lugre_h_new_session(lugre_service *svc, lugre_call *call, const lugre_model *model,
                        const lugre_solver_opts *opts, const lugre_session_opts *so,
                        const lugre_sim_saved *sv, lugre_session **out);

/* Step st on call->session (resolved and checked): the exactly-once cache, expected_step,
 * count, inputs, the steps until `deadline` (monotonic ms, --max-step-ms). Step and each
 * item of a BatchStep go through here. */
int lugre_h_step(lugre_service *svc, lugre_call *call, const Lugre__V1__Step *st,
                 double deadline);

#endif
