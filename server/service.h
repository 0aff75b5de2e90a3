/* service.h: the daemon without its sockets: configuration, the session registry, the stream
 * sink, statistics and the timer work (real-time sessions, Run slices, idle expiry). The
 * poll loop (server.c) feeds it request bytes and takes reply bytes; the tests drive it the
 * same way with no socket at all. Single-threaded. */
#ifndef LUGRI_SERVER_SERVICE_H
#define LUGRI_SERVER_SERVICE_H

#include <stddef.h>
#include <stdint.h>

#include "arena.h"
#include "budget.h"
#include "checkpoint.h"
#include "clock.h"
#include "conn_counts.h"
#include "fit_jobs.h"
#include "log.h"
#include "lugre/server.h"
#include "registry.h"
#include "retry_cache.h"
#include "stream.h"
#include "stream_admit.h"
#include "wire.h"
#include "workers.h"

#define LUGRI_SERVER_VERSION "0.1.0"

/* BatchStep's step outputs between the threads, at most (a pass's worth) */
#define LUGRI_SERVICE_BATCH_OUTS_BYTES ((size_t)4 << 20)

typedef struct lugri_service_stats {
    uint64_t requests, steps, errors;
    uint64_t sessions_created, sessions_expired;
    uint64_t samples_published_gone; /* by sessions destroyed since */
    uint64_t bytes_in, bytes_out;
    uint64_t deadline_misses; /* real-time steps taken after their successor was due */
    uint64_t step_replays;    /* Step retries answered from a session's last Step (no client_id) */
    uint64_t batch_slices;    /* slices of Run work (service.c: the order of work) */
    uint64_t batch_yields;    /* turns of Run work cut short by a waiting request */
    lugri_conn_counts conn;   /* the listening sockets' connections (handshake_log.c) */
} lugri_service_stats;

/* What the timer work asks of the outside, and tells it (lugri_service_set_sched_hooks). */
typedef enum lugri_sched_event {
    LUGRI_SCHED_RT_CHECK, /* the deadline heap was looked at (before every batch slice) */
    LUGRI_SCHED_RT_VISIT, /* a real-time session got its visit */
    LUGRI_SCHED_SLICE,    /* a Run got a slice */
    LUGRI_SCHED_YIELD     /* a request waits: the turn ends */
} lugri_sched_event;

typedef struct lugri_sched_hooks {
    int (*pending)(void *ud);   /* 1 when a request waits on a socket (NULL: never) */
    double (*now_ms)(void *ud); /* the monotonic clock [ms] (NULL: lugri_mono_ms); tests */
    void (*event)(void *ud, lugri_sched_event ev, const lugri_session *s); /* NULL; tests */
    void *ud;
} lugri_sched_hooks;

typedef struct lugri_service {
    lugre_server_config cfg;
    const lugri_log *log;
    lugri_registry *reg;          /* owned */
    lugri_sink sink;              /* send() set by the owner of the PUB socket; buf owned */
    char pub_endpoint[256];       /* as bound, for Hello */
    char pub_extra_endpoint[256]; /* cfg.pub_extra_endpoint as bound ("" none), for Hello */
    lugri_service_stats stats;
    double start_mono_ms;
    double last_expire_mono_ms;
    lugri_arena arena;            /* reply building, reset after every request */
    lugri_checkpoint *ckpt;       /* owned; NULL without --state-dir */
    lugri_retry_cache *retry;     /* owned: replies for retries of clients with a client_id */
    lugri_checkpoint_scope scope; /* cfg, reg and retry, for the checkpoint's calls */
    lugri_workers *workers;       /* owned: BatchStep's threads (NULL: the loop's alone) */
    lugre_step_out *batch_outs;   /* owned: BatchStep's step outputs between threads */
    size_t batch_outs_cap;
    size_t batch_outs_bytes;        /* at most this much of them (a pass's worth): 4 MiB */
    lugri_sched_hooks sched;        /* the timer work's view of the sockets and the clock */
    lugri_budget *budget;           /* owned: the memory budget (cfg.memory_limit* as resolved) */
    lugri_stream_admit subscribers; /* the PUB connections' charge to it (stream_admit.h) */
    /* owned: the Fit jobs, on threads of their own (fit_jobs.h) */
    lugri_fit_jobs *fit_jobs;
} lugri_service;

int lugri_service_new(lugri_service **out, const lugre_server_config *cfg, const lugri_log *log,
                      char *err, size_t errlen);
void lugri_service_destroy(lugri_service **sp);
/* Writes every session to the state dir and closes it, logging what is on disk; LUGRE_EIO
 * when something is not (lugred then exits 1). Without --state-dir, or called again: OK. */
int lugri_service_close_state(lugri_service *svc);

void lugri_service_set_sink(lugri_service *svc,
                            int (*send)(void *ud, const void *topic, size_t topic_len,
                                        const void *data, size_t len),
                            void *ud);

/* A request or the timer changed s: it is written at the next checkpoint (--state-dir). */
void lugri_service_touch(lugri_service *svc, lugri_session *s);
/* Removes a session from the registry and destroys it (counts what it published). */
void lugri_service_drop_session(lugri_service *svc, lugri_session *s);
/* Starts or stops a session's advance outside requests (Run, real time). */
void lugri_service_set_running(lugri_service *svc, lugri_session *s, lugri_run_kind run,
                               uint64_t target);

/* The order of work (docs/scheduling.md): real time first, then requests, then batch. NULL
 * hooks: the defaults (no request ever waits, the real clock, no events). */
void lugri_service_set_sched_hooks(lugri_service *svc, const lugri_sched_hooks *h);

/* A Run's slice [ms]: the longest it steps before the real-time heap and the sockets are
 * looked at again, and the unit of the fair share between clients. */
#define LUGRI_BATCH_SLICE_MS 0.1

/* The timer work of one loop turn: every real-time session whose step is due gets one visit
 * (in deadline order, an equal share of budget_ms each); then Runs take slices of
 * LUGRI_BATCH_SLICE_MS, round robin over clients and then over each client's Runs
 * (lugri_registry_batch_next), for up to budget_ms. Before every slice the due real-time
 * sessions get their visit, and after the first a waiting request (hooks.pending) ends the
 * turn. Batches are published, idle sessions expired once a second. Returns how long the loop
 * may wait for traffic before the next timer work is due (rounded up to whole ms, real-time
 * deadlines included): 0 when work is left, at most max_wait_ms. */
int lugri_service_tick(lugri_service *svc, double budget_ms, int max_wait_ms);
/* The visits of the real-time sessions due by now (as before every batch slice), for work
 * inside a request that takes long: BatchStep between its passes. */
#define LUGRI_BATCH_PASS_MS 0.5 /* the longest BatchStep pass while real time runs */
void lugri_service_realtime_due(lugri_service *svc);
/* When the earliest real-time step is due, CLOCK_MONOTONIC [ns] (lugri_mono_ms() * 1e6);
 * -1 with no real-time session running. The poll loop arms its timerfd at this. */
int64_t lugri_service_next_deadline_ns(const lugri_service *svc);

#endif
