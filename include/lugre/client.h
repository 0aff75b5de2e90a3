/* lugre/client.h: the client library of lugred.
 *
 * lugre_client    one REQ connection to a daemon's request endpoint, every lugre.v1 request
 *                 as a function. Retries the Lazy Pirate way: when no reply comes within the
 *                 timeout the REQ socket is closed, reopened and the SAME request (same
 *                 request_id) is sent again, up to `retries` times, then LUGRE_ETIMEOUT. With
 *                 Step's expected_step this makes a retried Step apply exactly once.
 * lugre_subscriber  one SUB connection to a daemon's stream endpoint: TraceBatch messages per
 *                 session, in order, gaps detected by sequence number and filled with
 *                 ReadTrace through a lugre_client; samples no longer in the ring are counted
 *                 as lost.
 *
 * Plain C structs from lugre/sim.h carry the common path; lugre_client_call() takes and
 * returns the protobuf-c messages for everything else. Every function returns a lugre_err
 * (error.h); after a failure lugre_client_error() tells the server's message and field.
 * Neither object is thread-safe: use one per thread (they may share a ZeroMQ context).
 */
#ifndef LUGRE_CLIENT_H
#define LUGRE_CLIENT_H

#include <stddef.h>
#include <stdint.h>

#include "lugre/error.h"
#include "lugre/sim.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The protobuf-c messages of lugre.v1 (lugre/v1/lugre.pb-c.h) for lugre_client_call(). */
struct Lugre__V1__Request;
struct Lugre__V1__Reply;

/* ---- connection ------------------------------------------------------------------------- */

typedef struct lugre_client_opts {
    int timeout_ms;         /* wait for one reply, default 5000 */
    int retries;            /* resends after the first attempt, default 3 */
    int connect_timeout_ms; /* ZMQ_CONNECT_TIMEOUT (tcp), default timeout_ms */
    void *zmq_ctx;          /* shared context (needed for inproc://); NULL: the client owns one */
    const char *name;       /* Hello.client, copied; NULL: "liblugre-client" */
    /* CURVE: the server's public key and the client's key pair, Z85 (40 characters) each,
     * copied; all NULL for a plain connection. */
    const char *server_key;
    const char *public_key;
    const char *secret_key;
    /* The first request (normally Hello) waits at most first_timeout_ms per attempt and is
     * resent at most first_retries times, never more than timeout_ms and retries allow: then
     * nothing answering is said within a few seconds while later calls keep the patience
     * asked for. 0: as timeout_ms, as retries. */
    int first_timeout_ms;
    int first_retries;
} lugre_client_opts;

/* The first call's caps the lugre programs use: a daemon that is not there is said within
 * about 2 s (4 attempts of 500 ms). */
#define LUGRE_CLIENT_FAST_FIRST_TIMEOUT_MS 500
#define LUGRE_CLIENT_FAST_FIRST_RETRIES    3

void lugre_client_opts_default(lugre_client_opts *o);

/* A daemon that goes away is noticed within a few seconds: every connection sends ZMTP
 * heartbeats (answered by the daemon's I/O thread, so a busy daemon is never taken for
 * gone), a killed daemon's connection closes at once and a frozen or cut-off one misses its
 * heartbeats for 1.5 s. A connection that was up and has been down for
 * LUGRE_CLIENT_DEAD_AFTER_MS ends the call waiting on it (and the next ones, after a short
 * chance to reconnect) with LUGRE_ETIMEOUT and the message LUGRE_STOPPED_ANSWERING; a daemon
 * back within that time answers the resent request. */
#define LUGRE_CLIENT_DEAD_AFTER_MS 1500
/* The words every program uses for it, with the endpoint for %s. */
#define LUGRE_STOPPED_ANSWERING "lugred at %s stopped answering"

/* CURVE keys from czmq certificate files (lugre/cert.h, `lugre keygen`), for the opts. */
typedef struct lugre_client_keys {
    char server_key[41], public_key[41], secret_key[41]; /* Z85 */
    int loaded;                                          /* 1: all three set */
} lugre_client_keys;

/* server: the daemon's public key, a certificate file or 40 characters of Z85; key: the NAME
 * of the client's key pair, read from NAME_secret (and checked against NAME when that file
 * exists). NULL or "" falls back to the environment, LUGRE_SERVER_KEY and LUGRE_KEY. Neither
 * given anywhere: LUGRE_OK with k->loaded 0 (a plain connection). Only one of them, or a file
 * that does not parse: LUGRE_EINVAL (LUGRE_EIO: unreadable) with err saying which. */
int lugre_client_keys_load(lugre_client_keys *k, const char *server, const char *key, char *err,
                           size_t errlen);
/* Points o's server_key, public_key and secret_key at k's when k->loaded (lugre_client_new
 * copies them); leaves o alone otherwise. */
void lugre_client_keys_apply(const lugre_client_keys *k, lugre_client_opts *o);
/* Wipes the secret key. */
void lugre_client_keys_clear(lugre_client_keys *k);

typedef struct lugre_client lugre_client;

/* How long (ms) the client's connection has been down (events read without waiting): 0 while
 * it is up or before it was ever up. An event read late counts from when it was read. */
int64_t lugre_client_down_ms(lugre_client *c);

/* Creates a client connected (asynchronously, as ZeroMQ does) to endpoint; o may be NULL for
 * the defaults. No traffic until the first request: call lugre_client_hello() to check that a
 * server answers. */
int lugre_client_new(lugre_client **out, const char *endpoint, const lugre_client_opts *o);
/* Destroys *cp (NULL allowed), closes the socket, sets *cp to NULL. */
void lugre_client_destroy(lugre_client **cp);

const char *lugre_client_endpoint(const lugre_client *c);
/* Changes the reply timeout and the resends of the calls from now on (connect_timeout_ms
 * stays). Before the first request, first_timeout_ms and first_retries still cap that one
 * (by the new values when those are smaller). LUGRE_EINVAL for timeout_ms <= 0 or
 * retries < 0. */
int lugre_client_set_timeout(lugre_client *c, int timeout_ms, int retries);

/* What the last failed call said. `code` is a lugre_err; `wire_code` the lugre.v1.ErrorCode
 * when the server sent the error (0 when it was found locally: timeout, bad argument). */
typedef struct lugre_client_error {
    int code;
    int wire_code;
    uint64_t current_step; /* Step refused with FAILED_PRECONDITION: the session's step index */
    char message[256];     /* one line; never empty after a failure */
    char field[96];        /* the offending field, "" when none */
} lugre_client_error;

/* Valid until the next call on c; after a success code is LUGRE_OK and message "". */
const lugre_client_error *lugre_client_last_error(const lugre_client *c);

/* Counters of the connection (for tests and diagnostics). */
typedef struct lugre_client_counters {
    uint64_t requests;   /* calls that sent a request */
    uint64_t attempts;   /* sends, retries included */
    uint64_t retries;    /* resends after a timeout */
    uint64_t reconnects; /* REQ sockets closed and reopened */
    uint64_t timeouts;   /* calls that ended in LUGRE_ETIMEOUT */
} lugre_client_counters;

void lugre_client_counters_get(const lugre_client *c, lugre_client_counters *out);

/* The request id the next call will use (a per-client counter from 1). */
uint64_t lugre_client_next_request_id(const lugre_client *c);
/* The random id this client sends in every request (Request.client_id): with it the daemon
 * answers a retried Create, Destroy, Step, ... with the first attempt's reply, once. */
uint64_t lugre_client_id(const lugre_client *c);

/* ---- generic request -------------------------------------------------------------------- */

/* Sends req (its request_id is overwritten with the client's next id) and waits for the
 * reply with retries. *reply receives the unpacked reply whenever one arrived, also when it
 * carries an error; free it with lugre_client_reply_free(). Returns LUGRE_OK, the server's
 * error mapped to a lugre_err, LUGRE_ETIMEOUT, or LUGRE_EPROTO for a reply that does not
 * decode or whose body does not answer the request. */
int lugre_client_call(lugre_client *c, struct Lugre__V1__Request *req,
                      struct Lugre__V1__Reply **reply);
void lugre_client_reply_free(struct Lugre__V1__Reply **reply);

/* Maps a lugre.v1.ErrorCode to a lugre_err (OK -> LUGRE_OK, unknown -> LUGRE_EPROTO). */
int lugre_err_from_wire(int wire_code);

/* ---- typed requests --------------------------------------------------------------------- */

typedef struct lugre_limits {
    uint32_t max_message_bytes;
    uint32_t max_sessions;
    uint32_t max_sessions_per_client;
    uint32_t max_steps_per_request;
    uint32_t max_samples_per_batch;
    uint32_t default_ring_capacity;
    uint32_t max_ring_capacity;
} lugre_limits;

typedef struct lugre_hello_info {
    uint32_t major, minor;
    char server[64];           /* "lugred <version>" */
    char stream_endpoint[256]; /* as the server bound it (may name a wildcard address) */
    lugre_limits limits;
} lugre_hello_info;

/* Exchanges versions (this library speaks 1.0) and reads the server's limits; the client
 * keeps them (lugre_client_limits()). */
int lugre_client_hello(lugre_client *c, lugre_hello_info *out);
/* The limits of the last successful Hello, NULL before one. */
const lugre_limits *lugre_client_limits(const lugre_client *c);

typedef enum lugre_mode { LUGRE_MODE_LOCKSTEP = 0, LUGRE_MODE_REALTIME = 1 } lugre_mode;

typedef struct lugre_session_info {
    uint32_t id;
    char label[64];
    char owner[48];
    char preset[32];
    uint64_t created_ms, last_used_ms;
    uint32_t idle_timeout_s;
    lugre_mode mode;
    double realtime_factor;
    uint64_t step_index;
    double t;
    double dt;
    uint32_t config_version;
    int running;
    int shared;
    /* REALTIME and running: step realtime_epoch_step was due at realtime_epoch_ms of the
     * daemon's CLOCK_MONOTONIC (the same clock as this process's only on the same host) */
    double realtime_epoch_ms;
    uint64_t realtime_epoch_step;
    int state_unsaved; /* --state-dir refused its last write: a restart would bring back less */
} lugre_session_info;

/* Create. Zero everywhere means the server's default; lugre_create_opts_init() zeroes. */
typedef struct lugre_create_opts {
    const char *preset;     /* NULL or "": paper-fig4 */
    const char *const *set; /* "name=value" overrides on the preset, applied in order */
    size_t n_set;
    lugre_solver_opts solver; /* zero fields: the server's defaults */
    lugre_mode mode;
    double realtime_factor;
    int stream; /* 1: publish TraceBatch messages */
    uint32_t decimation;
    uint32_t batch_samples;
    uint32_t ring_capacity; /* samples kept for ReadTrace */
    const char *label;
    int shared;
    uint32_t idle_timeout_s;
} lugre_create_opts;

void lugre_create_opts_init(lugre_create_opts *o);

int lugre_client_create(lugre_client *c, const lugre_create_opts *o, lugre_session_info *out);
int lugre_client_destroy_session(lugre_client *c, uint32_t session_id);
/* *out receives a malloc'd array of *n sessions (NULL when none); free() it. */
int lugre_client_list(lugre_client *c, lugre_session_info **out, size_t *n);

typedef struct lugre_counters {
    uint64_t steps, requests, errors;
    int64_t solver_steps, rhs_evals, jac_evals;
    uint64_t samples_published;
    uint64_t next_seq;        /* sequence number of the session's next trace sample */
    uint64_t deadline_misses; /* real time: steps finished after the next one was due */
} lugre_counters;

typedef struct lugre_session_detail {
    lugre_session_info info;
    lugre_model model;   /* defaults overwritten by every parameter the server sent */
    size_t n_params;     /* parameters the server sent */
    lugre_inputs inputs; /* in force */
    lugre_state state;
    lugre_outputs outputs;
    lugre_metrics metrics;
    lugre_counters counters;
    lugre_solver_opts solver;
} lugre_session_detail;

int lugre_client_get(lugre_client *c, uint32_t session_id, lugre_session_detail *out);

/* An atomic patch of "name=value" assignments, in force from the next step. Either out may
 * be NULL. */
int lugre_client_configure(lugre_client *c, uint32_t session_id, const char *const *set,
                           size_t n_set, uint32_t *config_version, uint64_t *effective_step);
int lugre_client_set_inputs(lugre_client *c, uint32_t session_id, const lugre_inputs *in,
                            uint64_t *effective_step);
/* Changes only the inputs given (vp, u: NULL keeps that input's value for the next step), in
 * one request; at least one must be given. */
int lugre_client_update_inputs(lugre_client *c, uint32_t session_id, const double *vp,
                               const double *u, uint64_t *effective_step);

/* An event with the step it happened in. */
typedef struct lugre_step_event {
    lugre_event ev;
    uint64_t step_index;
} lugre_step_event;

typedef struct lugre_step_result {
    /* in: where to put the events (may be NULL with events_cap 0) */
    lugre_step_event *events;
    size_t events_cap;
    /* out */
    size_t n_events;
    uint64_t events_dropped; /* by the server plus those beyond events_cap */
    uint64_t step_index;
    double t;
    lugre_state state;
    lugre_outputs outputs;
    lugre_inputs inputs;
    lugre_metrics metrics;
    uint32_t config_version;
} lugre_step_result;

/* Takes `count` steps from `expected_step`; in non-NULL sets the inputs before the first.
 * A refusal because the session is elsewhere returns LUGRE_ESTATE with
 * lugre_client_last_error()->current_step. */
int lugre_client_step(lugre_client *c, uint32_t session_id, uint64_t expected_step, uint32_t count,
                      const lugre_inputs *in, lugre_step_result *out);

/* One session's part of a BatchStep: what lugre_client_step() takes, and what it gives. */
typedef struct lugre_batch_item {
    /* in */
    uint32_t session_id;
    uint64_t expected_step;
    uint32_t count;
    const lugre_inputs *inputs; /* set before the first step; NULL: keep the session's */
    /* out */
    int rc;                   /* LUGRE_OK, or this item's error (the others may have worked) */
    lugre_client_error error; /* rc != LUGRE_OK: the server's message, field, current_step */
    lugre_step_result result; /* rc == LUGRE_OK; set result.events, events_cap before */
} lugre_batch_item;

/* Steps n sessions in one round trip, each item as lugre_client_step() would (its own
 * expected_step, count and inputs; exactly once per session under retries). Returns LUGRE_OK
 * when the daemon answered, with each item's outcome in items[i].rc and the number that
 * failed in *n_failed (may be NULL); or the error that refused the whole batch (no items, a
 * session twice, too many steps in all, a timeout), with no item applied except by a
 * lost-reply retry the daemon answers from its caches. */
int lugre_client_batch_step(lugre_client *c, lugre_batch_item *items, size_t n, size_t *n_failed);

/* Starts advancing to simulated time `until` (the reply comes at once); either out may be
 * NULL. lugre_client_run_stop() stops a Run or pauses a real-time session. */
int lugre_client_run(lugre_client *c, uint32_t session_id, double until, uint64_t *target_step,
                     double *target_t);
int lugre_client_run_stop(lugre_client *c, uint32_t session_id);

int lugre_client_reset(lugre_client *c, uint32_t session_id, lugre_session_info *out);

/* *blob receives a malloc'd copy of the opaque snapshot; free() it. step_index may be NULL. */
int lugre_client_snapshot(lugre_client *c, uint32_t session_id, void **blob, size_t *len,
                          uint64_t *step_index);
/* into_session 0 forks a new session (labelled `label`, may be NULL). */
int lugre_client_restore(lugre_client *c, const void *blob, size_t len, uint32_t into_session,
                         const char *label, lugre_session_info *out);
/* A new session from session_id's current state: Snapshot, then Restore into a new session
 * (labelled `label`, may be NULL); the source is left as it was. The fork's integrator starts
 * afresh at that state: it follows the source to the solver's tolerance, and forks of the
 * same moment follow each other bit for bit. Two round trips; the snapshot stays in memory. */
int lugre_client_fork(lugre_client *c, uint32_t session_id, const char *label,
                      lugre_session_info *out);

/* One trace sample; seq is its sequence number in the session's stream. */
typedef struct lugre_sample {
    uint64_t seq;
    double t, x, v, z, l, F, vp, u;
} lugre_sample;

typedef struct lugre_trace {
    /* in: buffers (events may be NULL with events_cap 0) */
    lugre_sample *samples;
    size_t cap;
    lugre_step_event *events;
    size_t events_cap;
    /* out */
    size_t n; /* samples stored, seq first_seq .. first_seq + n - 1 */
    size_t n_events;
    uint64_t first_seq;
    uint64_t lost;       /* requested samples no longer in the ring */
    uint64_t oldest_seq; /* oldest sample still in the ring */
    uint64_t next_seq;   /* the sequence number the session's next sample gets */
    uint64_t step_index;
    uint32_t config_version;
} lugre_trace;

/* Reads at most min(max_samples, out->cap) samples from from_seq (max_samples 0: cap). */
int lugre_client_read_trace(lugre_client *c, uint32_t session_id, uint64_t from_seq,
                            uint32_t max_samples, lugre_trace *out);

typedef struct lugre_linearize_opts {
    uint32_t session_id; /* 0: preset + set below */
    const char *preset;
    const char *const *set;
    size_t n_set;
    int at_state; /* 1: at `state` instead of the session's state / the origin */
    lugre_state state;
} lugre_linearize_opts;

typedef struct lugre_linearization {
    double J[LUGRE_NSTATE][LUGRE_NSTATE]; /* row-major, order x, l, v, z */
    size_t n_eigenvalues;
    lugre_complex eigenvalues[LUGRE_NSTATE]; /* sorted by real part, descending */
    size_t n_charpoly;
    double charpoly[LUGRE_NSTATE + 1]; /* highest power first */
    double critical_damping;
    lugre_state state;
} lugre_linearization;

int lugre_client_linearize(lugre_client *c, const lugre_linearize_opts *o,
                           lugre_linearization *out);

typedef struct lugre_stats {
    uint32_t sessions;
    uint64_t requests, steps, errors;
    double uptime_s;
    uint64_t samples_published, sessions_created, sessions_expired, bytes_in, bytes_out;
    uint64_t retries_replayed; /* retried requests the daemon answered from its retry cache */
    uint64_t heap_in_use_bytes, heap_held_bytes; /* the daemon's allocator (0: not known) */
    uint64_t state_write_errors; /* --state-dir files the disk refused (each retried) */
    uint64_t deadline_misses;    /* real-time steps finished after the next one was due */
    /* lugred's listening sockets (docs/security.md, floods): tcp/ipc connections accepted,
     * greetings not finished, closed, open now; seconds its descriptors were (nearly) all
     * taken (new connections refused then); descriptors open */
    uint64_t connections_accepted, handshake_failures, connections_closed, fd_limit_reached;
    uint32_t connections_open, fds_open;
    uint64_t fd_limit; /* the daemon's descriptor limit (0: not known) */
    /* the memory budget (docs/tenancy.md): what it counts, not the daemon's RSS; 0: none */
    uint64_t memory_limit_bytes, memory_used_bytes, memory_largest_client_bytes;
    uint64_t memory_limit_per_client_bytes, memory_daemon_bytes;
    uint64_t memory_stream_bytes;    /* of memory_daemon_bytes: the stream's subscribers' queues */
    uint32_t state_unsaved_sessions; /* sessions whose last --state-dir write was refused */
} lugre_stats;

int lugre_client_stats(lugre_client *c, lugre_stats *out);

/* ---- fit jobs (docs/fit.md, "In the daemon") --------------------------------------------
 * lugre_client_fit() starts a job that estimates parameters from a measured trace on the
 * daemon (what `lugre fit` does); lugre_client_fit_status() reads its progress and, once it
 * is over, its result; lugre_client_fit_cancel() stops it. Jobs belong to the client that
 * started them (its CURVE key, else its connection: a reconnect after a timeout loses sight
 * of the jobs of a client without CURVE). */

#define LUGRE_FIT_MAXP 8 /* free parameters at most */
#define LUGRE_FIT_NCOL 5 /* measured columns: x, v, l, F, z, in this order */

typedef struct lugre_fit_opts {
    const char *preset;     /* the start; NULL or "": paper-fig4 */
    const char *const *set; /* "name=value" overrides on the preset */
    size_t n_set;
    size_t n;                          /* samples */
    const double *t;                   /* n increasing times [s] */
    const double *col[LUGRE_FIT_NCOL]; /* x, v, l, F, z measured (n each); NULL: not */
    const double *vp, *u;              /* inputs sample by sample; NULL: the model's */
    const char *const *free_names;     /* the parameters to estimate */
    size_t n_free;
    const double *lo, *hi; /* n_free bounds each (0 < lo < start < hi); NULL: the defaults */
    /* residual weight per column: > 0 a multiplier, 0 left out, < 0 (the default from
     * lugre_fit_opts_init) 1 / the column's noise estimated from the data */
    double weight[LUGRE_FIT_NCOL];
    uint32_t starts, stages, max_iterations; /* 0: 8, 4, 200 */
    double max_seconds;                      /* 0: the daemon's --fit-max-seconds */
} lugre_fit_opts;

void lugre_fit_opts_init(lugre_fit_opts *o);

/* The same numbers as lugre.v1.FitState. */
typedef enum lugre_fit_state {
    LUGRE_FIT_RUNNING = 1,
    LUGRE_FIT_DONE = 2,      /* result set; result.converged says whether it converged */
    LUGRE_FIT_CANCELLED = 3, /* result set: the estimate when it was stopped */
    LUGRE_FIT_FAILED = 4     /* message says why */
} lugre_fit_state;

typedef struct lugre_fit_param {
    char name[16];
    double value, std_error, start; /* std_error NaN when not determined */
    double lo, hi;                  /* the bounds searched */
    int determined;                 /* 0: the data cannot determine it */
    int bound;                      /* -1 at lo, +1 at hi, 0 inside */
    int partner;                    /* index of the most correlated other parameter, -1 none */
} lugre_fit_param;

typedef struct lugre_fit_result {
    size_t np;
    lugre_fit_param param[LUGRE_FIT_MAXP];
    double corr[LUGRE_FIT_MAXP][LUGRE_FIT_MAXP];
    /* per column x, v, l, F, z: NaN where the trace has no such column */
    double rms[LUGRE_FIT_NCOL], noise[LUGRE_FIT_NCOL], weight[LUGRE_FIT_NCOL];
    double cost; /* weighted sum of squares per degree of freedom: 1 at the noise floor */
    int converged;
    char reason[256];
    uint32_t iterations, evaluations;
    double seconds;
    uint64_t residuals;
} lugre_fit_result;

typedef struct lugre_fit_status {
    uint64_t job_id;
    lugre_fit_state state;
    int cancel_requested;
    /* progress: growing-horizon stage of stages over the first horizon seconds, the start of
     * the first stage, the iterations, model runs and cost so far */
    uint32_t stage, stages, start, iterations, evaluations;
    double horizon, cost, elapsed_s;
    char message[256]; /* LUGRE_FIT_FAILED: why */
    int has_result;    /* DONE, CANCELLED */
    lugre_fit_result result;
} lugre_fit_status;

int lugre_client_fit(lugre_client *c, const lugre_fit_opts *o, uint64_t *job_id);
int lugre_client_fit_status(lugre_client *c, uint64_t job_id, lugre_fit_status *out);
/* Asks the job to stop (it ends at its next iteration); out (may be NULL): its status then. */
int lugre_client_fit_cancel(lugre_client *c, uint64_t job_id, lugre_fit_status *out);

/* ---- stream subscriber ------------------------------------------------------------------ */

typedef struct lugre_subscriber_handler {
    /* In order and gap-free for one session except where samples were lost: n >= 1,
     * s[i].seq = s[0].seq + i. */
    void (*samples)(void *arg, uint32_t session_id, const lugre_sample *s, size_t n);
    /* Stick/slip events, in time order, each once (optional). */
    void (*events)(void *arg, uint32_t session_id, const lugre_step_event *e, size_t n);
    /* A gap [from_seq, to_seq) was seen; `lost` of its samples could not be read back
     * (optional). Called after the samples that could be recovered were delivered. */
    void (*gap)(void *arg, uint32_t session_id, uint64_t from_seq, uint64_t to_seq, uint64_t lost);
    void *arg;
} lugre_subscriber_handler;

typedef struct lugre_subscriber_stats {
    uint64_t next_seq;    /* next sequence number expected */
    uint64_t batches;     /* TraceBatch messages received */
    uint64_t delivered;   /* samples handed to the callback */
    uint64_t duplicates;  /* samples received again and skipped */
    uint64_t gaps;        /* gaps detected */
    uint64_t filled;      /* samples recovered with ReadTrace */
    uint64_t lost;        /* samples no longer in the ring (or unreadable) */
    uint64_t malformed;   /* messages that did not decode */
    uint64_t fill_errors; /* ReadTrace calls that failed */
} lugre_subscriber_stats;

typedef struct lugre_subscriber lugre_subscriber;

/* Connects a SUB socket to endpoint. rpc (borrowed, may be NULL: gaps are then only counted
 * as lost) serves ReadTrace for gap filling and must be used from the same thread. When rpc
 * has CURVE keys the SUB socket uses the same ones (a daemon with CURVE on has it on its
 * PUB socket too). */
int lugre_subscriber_new(lugre_subscriber **out, const char *endpoint, lugre_client *rpc,
                         const lugre_subscriber_handler *h, void *zmq_ctx);
/* The same with the CURVE keys and the context of o (o may be NULL; without keys in o, those
 * of rpc apply), for a subscriber without an rpc client or with other keys. */
int lugre_subscriber_new_opts(lugre_subscriber **out, const char *endpoint, lugre_client *rpc,
                              const lugre_subscriber_handler *h, const lugre_client_opts *o);
void lugre_subscriber_destroy(lugre_subscriber **sp);

/* Follows a session from sequence number next_seq (0: from its first sample). Subscribes to
 * "s/<id>/". */
int lugre_subscriber_add(lugre_subscriber *s, uint32_t session_id, uint64_t next_seq);
int lugre_subscriber_remove(lugre_subscriber *s, uint32_t session_id);

/* Waits up to timeout_ms for stream messages and handles all that arrived. Returns the
 * number of batches handled (>= 0) or a lugre_err. */
int lugre_subscriber_poll(lugre_subscriber *s, int timeout_ms);
/* Reads the session's ring up to its current end with ReadTrace and delivers what the stream
 * has not brought yet (for a late subscriber of an idle session, or before a final read). */
int lugre_subscriber_catch_up(lugre_subscriber *s, uint32_t session_id);
/* Samples per ReadTrace call (0: the server's default). */
void lugre_subscriber_set_fill_chunk(lugre_subscriber *s, uint32_t max_samples);

int lugre_subscriber_stats_get(const lugre_subscriber *s, uint32_t session_id,
                               lugre_subscriber_stats *out);
/* The SUB socket, for zmq_poll in a caller's loop; owned by the subscriber. */
void *lugre_subscriber_socket(lugre_subscriber *s);
/* How long (ms) the stream's connection to the daemon has been down: 0 while it is up, and
 * before it was ever up (a wrong endpoint is not a daemon gone). Reads the connection's
 * events without waiting; lugre_subscriber_poll reads them too. A follower that sees
 * LUGRE_CLIENT_DEAD_AFTER_MS or more says LUGRE_STOPPED_ANSWERING. */
int64_t lugre_subscriber_down_ms(lugre_subscriber *s);
/* The endpoint the subscriber connected to. */
const char *lugre_subscriber_endpoint(const lugre_subscriber *s);

#ifdef __cplusplus
}
#endif
#endif
