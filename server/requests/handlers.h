/* handlers.h: one lugri_h_<request>() per lugre.v1 request, all of the lugri_handler_fn shape.
 * Handlers see the service and the call, never a socket. Split by theme:
 *   handlers_session.c  Hello, Create, Destroy, List, Get, Stats
 *   handlers_sim.c      Configure, SetInputs, Step, Run, Reset
 *   handlers_data.c     Snapshot, Restore, ReadTrace, Linearize
 *   handlers_batch.c    BatchStep
 *   handlers_fit.c      Fit, FitStatus, FitCancel (the jobs: fit_jobs.c) */
#ifndef LUGRI_SERVER_HANDLERS_H
#define LUGRI_SERVER_HANDLERS_H

#include "dispatch.h"

int lugri_h_hello(lugri_service *svc, lugri_call *call);
int lugri_h_create(lugri_service *svc, lugri_call *call);
int lugri_h_destroy(lugri_service *svc, lugri_call *call);
int lugri_h_list(lugri_service *svc, lugri_call *call);
int lugri_h_get(lugri_service *svc, lugri_call *call);
int lugri_h_stats(lugri_service *svc, lugri_call *call);
int lugri_h_configure(lugri_service *svc, lugri_call *call);
int lugri_h_set_inputs(lugri_service *svc, lugri_call *call);
int lugri_h_step(lugri_service *svc, lugri_call *call);
int lugri_h_run(lugri_service *svc, lugri_call *call);
int lugri_h_reset(lugri_service *svc, lugri_call *call);
int lugri_h_snapshot(lugri_service *svc, lugri_call *call);
int lugri_h_restore(lugri_service *svc, lugri_call *call);
int lugri_h_read_trace(lugri_service *svc, lugri_call *call);
int lugri_h_linearize(lugri_service *svc, lugri_call *call);
int lugri_h_batch_step(lugri_service *svc, lugri_call *call);

/* Shared by several handlers: SessionInfo of s (strings copied into the arena). */
Lugre__V1__SessionInfo *lugri_h_session_info(lugri_arena *a, const lugri_session *s);
/* Sets a SessionReply body (Create, Destroy, Reset, Restore) describing s. */
int lugri_h_session_reply(lugri_call *call, const lugri_session *s, int body_case);
/* Builds a session from a model, solver settings and session options (Create), and for a
 * Restore into a new session brings its simulator to the saved state sv (NULL: none). */
int lugri_h_new_session(lugri_service *svc, lugri_call *call, const lugre_model *model,
                        const lugre_solver_opts *opts, const lugri_session_opts *so,
                        const lugre_sim_saved *sv, lugri_session **out);

int lugri_h_fit(lugri_service *svc, lugri_call *call);
int lugri_h_fit_status(lugri_service *svc, lugri_call *call);
int lugri_h_fit_cancel(lugri_service *svc, lugri_call *call);

#endif
