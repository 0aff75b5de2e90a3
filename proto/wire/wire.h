/* wire.h: the lugre.v1 wire in C, defined once for the daemon and the client library. The
 * library lugre_wire owns:
 *   - the protocol version (from the .proto's Protocol enum);
 *   - the one map between the core's error codes (lugre/error.h) and the wire's ErrorCode,
 *     both ways (wire_errors.c);
 *   - every conversion between a core type (lugre/sim.h, lugre/client.h) and its lugre.v1
 *     message, both ways, named lugri_wire_<thing>_to_msg and lugri_wire_<thing>_from_msg
 *     (wire_sim.c, wire_params.c, wire_session.c, wire_step.c, wire_fit.c; the Fit request's
 *     checked reading into the fit engine's types is wire_fit_spec.h, library lugre_wire_fit).
 *
 * The scheme:
 *   _to_msg(core, msg, ...)   fills a message the caller owns (stack, the daemon's reply
 *                             arena); sub-messages and arrays are the caller's storage too,
 *                             passed in or held by a lugri_wire_<thing>_msg struct; strings
 *                             point into the core value (or static tables; FitStatusReply's
 *                             into the copy its struct holds).
 *   _from_msg(msg, core)      copies what a peer sent, as it is: a NULL sub-message gives
 *                             zeros (metrics: NaN for the undefined ones); the client reads
 *                             the daemon's replies so.
 *   _from_msg_checked(...)    the daemon's reading of outside input: every value is checked
 *                             (finite, in range, known enum, the core's validators); on
 *                             failure a negative lugre_err, `field` names the offending field
 *                             (prefix prepended) and `err` says why in one line.
 * Nothing here allocates except lugri_wire_assignments_to_msg (freed by
 * lugri_wire_params_free). tests/test_wire.c round-trips every conversion through bytes
 * (core -> msg -> core bit for bit; the Fit request into the daemon's spec and trace) and
 * checks that a fully populated core value sets every field of its message, the requests
 * the daemon reads field by field (Create, Step, Linearize) included: a field added to the
 * .proto without its conversion fails it, unless the test names it as one the core type
 * has no member for. */
#ifndef LUGRI_WIRE_H
#define LUGRI_WIRE_H

#include <stddef.h>
#include <stdint.h>

#include "lugre/client.h"
#include "lugre/sim.h"
#include "lugre/v1/lugre.pb-c.h"

#define LUGRI_WIRE_MAJOR ((uint32_t)LUGRE__V1__PROTOCOL__PROTOCOL_MAJOR)
#define LUGRI_WIRE_MINOR ((uint32_t)LUGRE__V1__PROTOCOL__PROTOCOL_MINOR)

/* ---- errors (wire_errors.c) ------------------------------------------------------------- */

/* The wire code of a core code (lugre_err); INTERNAL for one the map does not know. */
Lugre__V1__ErrorCode lugri_wire_code_from_err(int err);
/* The core code of a wire code; LUGRE_EPROTO for a code this build does not know (a newer
 * daemon's). */
int lugri_wire_err_from_code(int code);

/* An error (code from e->code) as the Error message. */
void lugri_wire_error_to_msg(const lugre_client_error *e, Lugre__V1__Error *m);
/* The Error into *e (an empty message: lugre_strerror's); returns e->code. */
int lugri_wire_error_from_msg(const Lugre__V1__Error *m, lugre_client_error *e);

/* ---- state, inputs, outputs, metrics, events, solver (wire_sim.c) ----------------------- */

void lugri_wire_state_to_msg(const lugre_state *s, Lugre__V1__State *m);
void lugri_wire_state_from_msg(const Lugre__V1__State *m, lugre_state *s);
int lugri_wire_state_from_msg_checked(const Lugre__V1__State *m, lugre_state *s, const char *prefix,
                                      char *field, size_t fieldlen, char *err, size_t errlen);
void lugri_wire_inputs_to_msg(const lugre_inputs *in, Lugre__V1__Inputs *m);
void lugri_wire_inputs_from_msg(const Lugre__V1__Inputs *m, lugre_inputs *in);
/* Finite, then lugre_inputs_validate(). */
int lugri_wire_inputs_from_msg_checked(const Lugre__V1__Inputs *m, lugre_inputs *in,
                                       const char *prefix, char *field, size_t fieldlen, char *err,
                                       size_t errlen);
void lugri_wire_outputs_to_msg(const lugre_outputs *y, Lugre__V1__Outputs *m);
void lugri_wire_outputs_from_msg(const Lugre__V1__Outputs *m, lugre_outputs *y);
void lugri_wire_metrics_to_msg(const lugre_metrics *x, Lugre__V1__Metrics *m);
void lugri_wire_metrics_from_msg(const Lugre__V1__Metrics *m, lugre_metrics *x);
/* The event's state goes into *state, which m points at. */
void lugri_wire_event_to_msg(const lugre_event *e, uint64_t step_index, Lugre__V1__Event *m,
                             Lugre__V1__State *state);
/* An unknown kind reads as a reversal. */
void lugri_wire_event_from_msg(const Lugre__V1__Event *m, lugre_step_event *out);
void lugri_wire_solver_to_msg(const lugre_solver_opts *o, Lugre__V1__SolverSettings *m);
/* An unknown method reads as BDF; zeros stay zeros (the daemon's defaults). */
void lugri_wire_solver_from_msg(const Lugre__V1__SolverSettings *m, lugre_solver_opts *o);
/* m NULL or zero fields: the defaults; then lugre_solver_opts_validate(). */
int lugri_wire_solver_from_msg_checked(const Lugre__V1__SolverSettings *m, lugre_solver_opts *o,
                                       char *field, size_t fieldlen, char *err, size_t errlen);
/* The core's messages start with the offending name ("vp = ...", "dt = ..."): field :=
 * prefix + that name. */
void lugri_wire_field_from_message(const char *prefix, const char *msg, char *field,
                                   size_t fieldlen);

/* ---- the parameter table (wire_params.c) ------------------------------------------------ */

/* Entries of the table: what lugri_wire_params_to_msg() fills. */
size_t lugri_wire_params_count(void);
/* Every field of the table (laws with their name as text), in table order: p and v have
 * lugri_wire_params_count() entries. */
void lugri_wire_params_to_msg(const lugre_model *m, Lugre__V1__Param *p, Lugre__V1__Param **v);
/* The parameters sent, over the defaults; unknown names and bad values are skipped. */
void lugri_wire_params_from_msg(Lugre__V1__Param *const *params, size_t n, lugre_model *out);

/* Which kinds of table fields a patch may touch. */
enum {
    LUGRI_WIRE_PATCH_PARAMS = 1,
    LUGRI_WIRE_PATCH_INPUTS = 2,
    LUGRI_WIRE_PATCH_INIT = 4,
    LUGRI_WIRE_PATCH_ALL = 7
};
#define LUGRI_WIRE_MAX_PARAMS 256 /* per request */
/* Applies params in order onto *m (name/value, or name/text for the law), then validates the
 * relations between fields; *m is changed only on success. Unknown names: LUGRE_ENOTFOUND;
 * anything else: LUGRE_EINVAL. */
int lugri_wire_params_from_msg_checked(Lugre__V1__Param *const *params, size_t n, int kinds,
                                       lugre_model *m, char *field, size_t fieldlen, char *err,
                                       size_t errlen);

/* "name=value" assignments as Param messages; storage owned by the list. */
typedef struct lugri_wire_params {
    Lugre__V1__Param *items;
    Lugre__V1__Param **ptrs;
    char *text; /* copies of the assignments, split in place */
    size_t n;
} lugri_wire_params;
/* Syntax only: "name=value", value a number or, for text-valued fields (law), a word.
 * LUGRE_EINVAL (or LUGRE_ENOMEM) with the reason in err; free with lugri_wire_params_free. */
int lugri_wire_assignments_to_msg(const char *const *set, size_t n, lugri_wire_params *pl,
                                  char *err, size_t errlen);
void lugri_wire_params_free(lugri_wire_params *pl);

/* ---- sessions, limits, counters, stats (wire_session.c) --------------------------------- */

void lugri_wire_session_info_to_msg(const lugre_session_info *s, Lugre__V1__SessionInfo *m);
/* NULL: zeros. */
void lugri_wire_session_info_from_msg(const Lugre__V1__SessionInfo *m, lugre_session_info *s);
void lugri_wire_limits_to_msg(const lugre_limits *l, Lugre__V1__Limits *m);
void lugri_wire_limits_from_msg(const Lugre__V1__Limits *m, lugre_limits *l);
/* The reply's limits go into *limits, which m points at. */
void lugri_wire_hello_to_msg(const lugre_hello_info *h, Lugre__V1__HelloReply *m,
                             Lugre__V1__Limits *limits);
void lugri_wire_hello_from_msg(const Lugre__V1__HelloReply *m, lugre_hello_info *h);
void lugri_wire_counters_to_msg(const lugre_counters *c, Lugre__V1__Counters *m);
void lugri_wire_counters_from_msg(const Lugre__V1__Counters *m, lugre_counters *c);
void lugri_wire_stats_to_msg(const lugre_stats *s, Lugre__V1__StatsReply *m);
void lugri_wire_stats_from_msg(const Lugre__V1__StatsReply *m, lugre_stats *s);

/* A Create request and its parts; params from lugri_wire_assignments_to_msg(). */
typedef struct lugri_wire_create_msg {
    Lugre__V1__Create create;
    Lugre__V1__SolverSettings solver;
    Lugre__V1__StreamSettings stream;
} lugri_wire_create_msg;
Lugre__V1__Create *lugri_wire_create_to_msg(const lugre_create_opts *o,
                                            const lugri_wire_params *params,
                                            lugri_wire_create_msg *buf);

/* ---- steps, traces, linearizations (wire_step.c) ---------------------------------------- */

/* A StepReply and its parts; the events are the caller's arrays of r->n_events entries. */
typedef struct lugri_wire_step_msg {
    Lugre__V1__StepReply reply;
    Lugre__V1__State state;
    Lugre__V1__Outputs outputs;
    Lugre__V1__Inputs inputs;
    Lugre__V1__Metrics metrics;
} lugri_wire_step_msg;
Lugre__V1__StepReply *lugri_wire_step_to_msg(const lugre_step_result *r, lugri_wire_step_msg *buf,
                                             Lugre__V1__Event *ev, Lugre__V1__State *ev_state,
                                             Lugre__V1__Event **ev_ptr);
/* Events into out->events (up to out->events_cap; the rest count as dropped). */
void lugri_wire_step_from_msg(const Lugre__V1__StepReply *m, lugre_step_result *out);
/* The item's session_id, expected_step, count and inputs as a Step request; *inputs is
 * storage. */
void lugri_wire_step_request_to_msg(const lugre_batch_item *it, Lugre__V1__Step *m,
                                    Lugre__V1__Inputs *inputs);

/* The columns of a TraceBatch all have the same length: it, or -1. */
long lugri_wire_batch_length(const Lugre__V1__TraceBatch *b);
/* Samples [from, from + n) of the batch (indices into its columns). */
void lugri_wire_samples_from_msg(const Lugre__V1__TraceBatch *b, size_t from, size_t n,
                                 lugre_sample *out);
/* A ReadTraceReply into out: at most min(want, out->cap) samples and out->events_cap events;
 * first_seq is from_seq when the reply has no batch. LUGRE_EPROTO when its columns differ in
 * length (out's header fields set, no samples). */
int lugri_wire_trace_from_msg(const Lugre__V1__ReadTraceReply *m, uint64_t from_seq, size_t want,
                              lugre_trace *out);
/* n samples into b's columns (cols: 8 n doubles of storage); first_seq from s[0]. */
void lugri_wire_samples_to_msg(const lugre_sample *s, size_t n, double *cols,
                               Lugre__V1__TraceBatch *b);

/* A ReadTraceReply of t's samples and events: cols holds 8 t->n doubles, the event arrays
 * t->n_events entries. */
typedef struct lugri_wire_trace_msg {
    Lugre__V1__ReadTraceReply reply;
    Lugre__V1__TraceBatch batch;
} lugri_wire_trace_msg;
Lugre__V1__ReadTraceReply *lugri_wire_trace_to_msg(const lugre_trace *t, lugri_wire_trace_msg *buf,
                                                   double *cols, Lugre__V1__Event *ev,
                                                   Lugre__V1__State *ev_state,
                                                   Lugre__V1__Event **ev_ptr);

typedef struct lugri_wire_linearization_msg {
    Lugre__V1__LinearizeReply reply;
    double jacobian[LUGRE_NSTATE * LUGRE_NSTATE];
    Lugre__V1__Complex eig[LUGRE_NSTATE];
    Lugre__V1__Complex *eig_ptr[LUGRE_NSTATE];
    double charpoly[LUGRE_NSTATE + 1];
    Lugre__V1__State state;
} lugri_wire_linearization_msg;
Lugre__V1__LinearizeReply *lugri_wire_linearization_to_msg(const lugre_linearization *l,
                                                           lugri_wire_linearization_msg *buf);
/* LUGRE_EPROTO when the sizes are not a 4-state linearization's. */
int lugri_wire_linearization_from_msg(const Lugre__V1__LinearizeReply *m, lugre_linearization *l);

/* A Linearize request; params from lugri_wire_assignments_to_msg(), *state is storage. */
void lugri_wire_linearize_to_msg(const lugre_linearize_opts *o, const lugri_wire_params *params,
                                 Lugre__V1__Linearize *m, Lugre__V1__State *state);

/* ---- fit jobs, the client's side (wire_fit.c) ------------------------------------------- */

/* A Fit request and its parts; the trace's columns point at the caller's arrays. */
typedef struct lugri_wire_fit_msg {
    Lugre__V1__Fit fit;
    Lugre__V1__FitColumn col[3 + LUGRE_FIT_NCOL];
    Lugre__V1__FitColumn *col_ptr[3 + LUGRE_FIT_NCOL];
    Lugre__V1__FitBound bound[LUGRE_FIT_MAXP];
    Lugre__V1__FitBound *bound_ptr[LUGRE_FIT_MAXP];
    Lugre__V1__FitWeight weight[LUGRE_FIT_NCOL];
    Lugre__V1__FitWeight *weight_ptr[LUGRE_FIT_NCOL];
} lugri_wire_fit_msg;
/* o->n_free at most LUGRE_FIT_MAXP (the caller checks). */
Lugre__V1__Fit *lugri_wire_fit_to_msg(const lugre_fit_opts *o, const lugri_wire_params *params,
                                      lugri_wire_fit_msg *buf);

/* A FitStatusReply and its parts, with a copy of the status its strings point into. */
typedef struct lugri_wire_fit_status_msg {
    Lugre__V1__FitStatusReply reply;
    Lugre__V1__FitResult result;
    Lugre__V1__FitParameter param[LUGRE_FIT_MAXP];
    Lugre__V1__FitParameter *param_ptr[LUGRE_FIT_MAXP];
    Lugre__V1__FitColumnStat col[LUGRE_FIT_NCOL];
    Lugre__V1__FitColumnStat *col_ptr[LUGRE_FIT_NCOL];
    double corr[LUGRE_FIT_MAXP * LUGRE_FIT_MAXP];
    lugre_fit_status status;
} lugri_wire_fit_status_msg;
/* Columns with a NaN noise (absent from the trace) are left out. */
Lugre__V1__FitStatusReply *lugri_wire_fit_status_to_msg(const lugre_fit_status *s,
                                                        lugri_wire_fit_status_msg *buf);
void lugri_wire_fit_status_from_msg(const Lugre__V1__FitStatusReply *m, lugre_fit_status *s);

#endif
