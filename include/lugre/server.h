/* lugre/server.h: the lugred daemon as an embeddable library.
 *
 * One single-threaded poll loop serves a ROUTER socket (REQ clients) and a PUB socket (trace
 * stream) with the lugre.v1 protocol (proto/lugre/v1/lugre.proto). `lugred` is a thin main
 * around it; the `lugre` CLI embeds it over inproc:// when no --server is given.
 * The server object is not thread-safe, except lugre_server_stop(), which any thread or a
 * signal handler may call.
 */
#ifndef LUGRE_SERVER_H
#define LUGRE_SERVER_H

#include <stddef.h>
#include <stdint.h>

#include "lugre/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum lugre_log_level {
    LUGRE_LOG_ERROR = 0,
    LUGRE_LOG_WARN = 1,
    LUGRE_LOG_INFO = 2,
    LUGRE_LOG_DEBUG = 3
} lugre_log_level;

typedef struct lugre_server_config {
    char rpc_endpoint[256];     /* ROUTER bind, default tcp://127.0.0.1:5555 */
    char pub_endpoint[256];     /* PUB bind, default tcp://127.0.0.1:5556 */
    uint32_t max_message_bytes; /* largest request, default 1 MiB: above it RESOURCE_EXHAUSTED;
                                   ZMQ_MAXMSGSIZE on the ROUTER is twice this */
    uint32_t max_sessions;      /* default 100000 */
    uint32_t max_sessions_per_client; /* default 20000 (per peer key, or per connection) */
    uint32_t max_steps_per_request;   /* Step.count bound, default 100000 */
    uint32_t max_samples_per_batch;   /* TraceBatch / ReadTrace bound, default 4096 */
    uint32_t default_batch_samples;   /* default 256 */
    uint32_t default_ring_capacity;   /* samples kept per streaming session, default 65536 */
    uint32_t max_ring_capacity;       /* default 1 << 22 */
    uint32_t default_idle_timeout_s;  /* 0: sessions never expire; default 0 */
    double run_slice_ms;              /* work per loop turn for Run and real-time sessions, 5 ms */
    uint32_t pub_hwm;                 /* ZMQ_SNDHWM of the PUB socket (messages), default 10000 */
    lugre_log_level log_level;        /* default INFO; logs go to stderr */
    /* Security (docs/security.md). CURVE is on when secret_key_file is set: both sockets are
     * CURVE servers and the daemon's ZAP handler admits the keys of keys_dir. */
    char secret_key_file[256]; /* the daemon's secret certificate (lugre keygen: NAME_secret) */
    char keys_dir[256];        /* the allowlist: controllers/ *.key and monitors/ *.key */
    int insecure;              /* 1: allow binding non-loopback endpoints without CURVE */
    /* Persistence (server/README.md): with state_dir set every session is kept as a file
     * DIR/sessions/<id>.snap, written every checkpoint_interval_s (the changed ones) and at
     * a clean stop, and restored at start; "" keeps nothing. */
    char state_dir[256];
    double checkpoint_interval_s; /* default 10 */
    /* The work one request may make the loop do (robust stepping): a Step stops after
     * max_step_ms (RESOURCE_EXHAUSTED, the steps done are kept), and no session may ask for
     * more than max_internal_steps solver steps per communication step. */
    double max_step_ms;          /* default 1000 */
    uint32_t max_internal_steps; /* default 1000000 */
    /* Retries (server/retry_cache.h): the reply of the latest state-changing request of
     * each of retry_cache_clients clients that set client_id, in retry_cache_kib at most. */
    uint32_t retry_cache_clients; /* default 16384 */
    uint32_t retry_cache_kib;     /* default 8192 (a reply above an eighth is not kept) */
    /* Real time (server/README.md): lugre_server_new() puts the calling thread (it should be
     * the one that runs the loop) and the ZeroMQ I/O threads it starts under SCHED_FIFO at
     * this priority and locks memory (mlockall), logging what the system refuses; 0: off. */
    uint32_t realtime_priority;
    /* BatchStep: its sessions are stepped on this many threads, the loop's included; 0: the
     * CPUs the daemon may run on (at most 64); 1: the loop's thread alone. Default 0. */
    uint32_t batch_threads;
    /* The hybrid wait (server/README.md): the loop's timer wakes it spin_us microseconds
     * before the earliest real-time deadline and it busy-waits the rest (still answering
     * requests), trading that much CPU per step for the timer's wake-up latency; 0: off. */
    uint32_t spin_us;
    /* A second endpoint the PUB socket binds besides pub_endpoint, for monitors in other
     * processes when pub_endpoint is inproc:// (a controller's --pub with --embed); "": none.
     * It is checked as the others are (loopback, or CURVE, or insecure); Hello names
     * pub_endpoint, except to a client that came over tcp:// or ipc:// while pub_endpoint
     * is inproc:// (which it cannot reach): that one is told pub_extra_endpoint (as bound). */
    char pub_extra_endpoint[256];
    /* A second endpoint the ROUTER socket binds besides rpc_endpoint, so that a monitor in
     * another process can make requests too (List, ReadTrace: `lugre monitor --server EP` on
     * a controller's --embed --rpc EP --pub EP2); "": none. Checked as pub_extra_endpoint. */
    char rpc_extra_endpoint[256];
    /* Floods (docs/security.md): a connection that has not finished its ZMTP (or CURVE)
     * greeting this long after it was accepted is closed (ZMQ_HANDSHAKE_IVL), default 5000;
     * and both sockets ping their peers every heartbeat_ms and close those silent for three
     * times that (ZMQ_HEARTBEAT_IVL, _TIMEOUT, _TTL), default 10000, 0: no heartbeats. */
    uint32_t handshake_timeout_ms;
    uint32_t heartbeat_ms;
    /* The memory budget (docs/tenancy.md): the bytes the daemon's sessions, trace rings and
     * buffers may take in all, and per client (a client is its CURVE key, or its ROUTER
     * routing id); a request past either gets RESOURCE_EXHAUSTED. 0: no limit.
     * LUGRE_MEMORY_AUTO: memory_limit is half of the smaller of the cgroup's memory.max and
     * MemTotal, memory_limit_per_client half of memory_limit (the defaults, also for an
     * embedded server: it shares its process's memory the same way). */
    uint64_t memory_limit;
    uint64_t memory_limit_per_client;
    /* Fit jobs (docs/fit.md, "In the daemon"): each runs on a thread of its own; at most
     * fit_jobs at once in all and fit_jobs_per_client per client (0 fit_jobs: Fit refused),
     * each for fit_max_seconds at most; a finished job's result is kept fit_keep_seconds; a
     * running job nobody asked about for fit_orphan_seconds is cancelled (its client is gone). */
    uint32_t fit_jobs;            /* default 2 */
    uint32_t fit_jobs_per_client; /* default 1 */
    double fit_max_seconds;       /* default 3600 */
    double fit_keep_seconds;      /* default 600 */
    double fit_orphan_seconds;    /* default 60 */
    /* The bytes of trace messages libzmq may queue for one subscriber (docs/tenancy.md): the
     * PUB socket's ZMQ_SNDHWM is max(1, stream_queue_bytes / the largest TraceBatch the daemon
     * publishes), and pub_hwm caps it further. Default 4 MiB. */
    uint64_t stream_queue_bytes;
} lugre_server_config;

#define LUGRE_MEMORY_AUTO UINT64_MAX

/* Every field from the daemon's option table (server/config.c), the same defaults lugred uses. */
void lugre_server_config_default(lugre_server_config *c);

typedef struct lugre_server lugre_server;

/* Binds both sockets. zmq_ctx may be NULL (the server makes and owns one) or a shared
 * context (needed for inproc:// endpoints used by an embedding program). */
int lugre_server_new(lugre_server **out, const lugre_server_config *c, void *zmq_ctx, char *err,
                     size_t errlen);
void lugre_server_destroy(lugre_server **sp);
/* After the last turn of the loop: writes every session to the state dir (--state-dir) and
 * closes it, logging what is on disk (which sessions are not, or not at their latest step).
 * LUGRE_EIO when some session's latest state or the id counter is not on disk; LUGRE_OK
 * without a state dir. lugre_server_destroy() does it too when this was not called. */
int lugre_server_save_state(lugre_server *s);

/* Serves until lugre_server_stop(); returns LUGRE_OK after a clean stop (replies in flight
 * are sent, sockets closed on destroy). Returns at once when stop was asked for before. */
int lugre_server_run(lugre_server *s);
/* One turn of the loop, waiting at most timeout_ms for traffic (for embedding in a loop). */
int lugre_server_poll_once(lugre_server *s, int timeout_ms);
/* Asks the loop to end; async-signal-safe and thread-safe. */
void lugre_server_stop(lugre_server *s);
/* Asks the loop to reread the CURVE allowlist (keys_dir) at its next turn (lugred: SIGHUP);
 * async-signal-safe and thread-safe. Nothing happens without CURVE. */
void lugre_server_reload_keys(lugre_server *s);

/* The endpoints actually bound (a "tcp://127.0.0.1:*" bind resolves to its port). */
const char *lugre_server_rpc_endpoint(const lugre_server *s);
const char *lugre_server_pub_endpoint(const lugre_server *s);
/* rpc_extra_endpoint and pub_extra_endpoint as bound ("*" resolved); "" when not set. */
const char *lugre_server_rpc_extra_endpoint(const lugre_server *s);
const char *lugre_server_pub_extra_endpoint(const lugre_server *s);

/* ---- the server in a thread of the calling process (server/server_thread.c) -------------
 * What an embedding program runs (the lugre CLI without --server, a controller's --embed, the
 * benchmarks): the server is made (its sockets bound) and served in a thread of its own, so
 * that realtime_priority applies to that thread; the thread has every signal blocked, so the
 * program's handlers run on its own threads. With inproc:// endpoints pass the context the
 * program's clients use. */
typedef struct lugre_server_thread lugre_server_thread;

/* Starts the thread and returns once the server is bound and answering, or has failed: then
 * err says why, *out is NULL and no thread is left. */
int lugre_server_thread_start(lugre_server_thread **out, const lugre_server_config *c,
                              void *zmq_ctx, char *err, size_t errlen);
/* Stops the loop, joins the thread, destroys the server and sets *tp to NULL; returns what
 * lugre_server_run() returned (LUGRE_OK after a clean stop). NULL or *tp NULL: LUGRE_OK. */
int lugre_server_thread_stop(lugre_server_thread **tp);
/* The endpoints the server bound, as lugre_server_rpc_endpoint() and _pub_endpoint(). */
const char *lugre_server_thread_rpc_endpoint(const lugre_server_thread *t);
const char *lugre_server_thread_pub_endpoint(const lugre_server_thread *t);
const char *lugre_server_thread_rpc_extra_endpoint(const lugre_server_thread *t);
const char *lugre_server_thread_pub_extra_endpoint(const lugre_server_thread *t);

#ifdef __cplusplus
}
#endif
#endif
