/* session.h: one simulation session: the simulator, its mode (lockstep or real time), the
 * trace ring and stream state (only when asked for), counters and the cached reply of the
 * last applied Step (exactly-once retries). A session knows no socket: published batches go
 * to a lugri_sink. The registry owns sessions. */
#ifndef LUGRI_SERVER_SESSION_H
#define LUGRI_SERVER_SESSION_H

#include <stddef.h>
#include <stdint.h>

#include <protobuf-c/protobuf-c.h>

#include "budget.h"
#include "deadline_heap.h"
#include "lugre/sim.h"
#include "persist_record.h"
#include "retry_cache.h"
#include "ring.h"
#include "stream.h"

typedef enum lugri_session_mode {
    LUGRI_SESSION_LOCKSTEP = 0,
    LUGRI_SESSION_REALTIME = 1
} lugri_session_mode;

typedef enum lugri_run_kind {
    LUGRI_RUN_NONE = 0,    /* advances only on Step */
    LUGRI_RUN_UNTIL = 1,   /* a Run: as fast as the solver goes, up to run_target */
    LUGRI_RUN_REALTIME = 2 /* on the daemon's clock at rt_factor, up to run_target */
} lugri_run_kind;

/* Room for an owner key: the Z85 of a CURVE key and its NUL, with some to spare. */
#define LUGRI_SESSION_OWNER_LEN 48

typedef struct lugri_quota lugri_quota; /* the registry's per-client quota entry */

/* What Create (or a Restore into a new session) asks for, resolved against the limits. */
typedef struct lugri_session_opts {
    const char *label;
    const char *preset;
    lugri_session_mode mode;
    double rt_factor; /* > 0 */
    int shared;
    uint32_t idle_timeout_s; /* 0: never expires */
    int stream_enabled;
    uint32_t decimation;    /* >= 1 */
    uint32_t batch;         /* >= 1 */
    uint32_t ring_capacity; /* 0: no ring (no ReadTrace, no stream) */
} lugri_session_opts;

/* The session is opaque outside session.c (its layout: session_impl.h, for session.c and
 * white-box tests). Its parts each have one writer:
 *   - what Create made it (id, simulator, ring, stream, label, options), the counters, the
 *     exactly-once replies and the memory budget's hold: session.c, through its verbs;
 *   - the scheduling (lugri_session_sched): registry.c and service.c's timer work;
 *   - the persistence marks (lugri_session_marks): checkpoint.c.
 * Everyone else reads through the accessors below. */
typedef struct lugri_session lugri_session;

/* The scheduler's part: Runs, real time, the registry's lists and the client's quota entry. */
typedef struct lugri_session_sched {
    lugri_quota *client; /* the registry's, counts this session against its quota */
    lugri_run_kind run;
    uint64_t run_target; /* stop at this step index (UINT64_MAX: never) */
    double rt_wall0_ms;  /* real time: monotonic clock at rt_step0 */
    uint64_t rt_step0;
    int rt_lagging;               /* 1 once a lag was logged, until it catches up */
    lugri_deadline rt_deadline;   /* the next step's, in the registry's heap while it runs */
    lugri_session *rt_visit_next; /* the timer turn's list of due sessions (service.c) */
    /* the registry's list of sessions that advance outside requests */
    lugri_session *act_prev, *act_next;
    int in_active;
    /* the registry's ring of its client's Runs (batch work, served round robin) */
    lugri_session *bat_prev, *bat_next;
    int in_batch;
    double bat_flush_ms; /* when its Run last published a partial batch (service.c) */
} lugri_session_sched;

/* checkpoint.c's marks: dirty, 1 while it has changes not yet handed to the writer; saved, 1
 * once a file of it was handed to the writer (a new session is written at once). */
typedef struct lugri_session_marks {
    /* 1 while it has changes not yet handed to the writer; saved: 1 once a file of it was
     * handed to the writer (a new session is written at once) */
    int dirty, saved;
    /* what the state dir holds of it (from the writer's outcomes): on_disk 1 once a file of
     * it is there, at step disk_step; disk_err the errno of its last write that failed, 0
     * after one that worked */
    int on_disk, disk_err;
    uint64_t disk_step;
} lugri_session_marks;

/* The parts, for their writers (and readers). */
lugri_session_sched *lugri_session_sched_of(lugri_session *s);
const lugri_session_sched *lugri_session_sched_get(const lugri_session *s);
lugri_session_marks *lugri_session_marks_of(lugri_session *s);
const lugri_session_marks *lugri_session_marks_get(const lugri_session *s);
/* The session whose sched.rt_deadline d is (the registry's heap holds deadlines). */
lugri_session *lugri_session_of_deadline(lugri_deadline *d);

/* Read accessors. The simulator, ring and stream are objects of their own, used through their
 * own verbs (a handler steps and configures the simulator). */
uint32_t lugri_session_id(const lugri_session *s);
lugre_sim *lugri_session_sim(const lugri_session *s);
lugri_ring *lugri_session_ring(const lugri_session *s);     /* NULL: none */
lugri_stream *lugri_session_stream(const lugri_session *s); /* NULL: not streaming */
const char *lugri_session_label(const lugri_session *s);
const char *lugri_session_preset(const lugri_session *s);
const char *lugri_session_owner(const lugri_session *s); /* "" without CURVE */
int lugri_session_shared(const lugri_session *s);
lugri_session_mode lugri_session_mode_of(const lugri_session *s);
double lugri_session_rt_factor(const lugri_session *s);
uint64_t lugri_session_created_ms(const lugri_session *s);
uint64_t lugri_session_last_used_ms(const lugri_session *s);
uint32_t lugri_session_idle_timeout_s(const lugri_session *s);
uint64_t lugri_session_steps(const lugri_session *s);
uint64_t lugri_session_requests(const lugri_session *s);
uint64_t lugri_session_errors(const lugri_session *s);
uint64_t lugri_session_deadline_misses(const lugri_session *s);
int lugri_session_has_made(const lugri_session *s); /* a Create reply kept (keep_made) */

/* What the budget counts for a session of these options: the simulator (LUGRI_SESSION_SIM_BYTES,
 * measured: lugre_sim_new of every method and its first steps took 12.6 to 18.5 KB,
 * tests/test_budget.c checks it), the session and stream structures, room for its label and
 * cached replies, and the trace ring at its full capacity (ring.h). */
#define LUGRI_SESSION_SIM_BYTES   32768u
#define LUGRI_SESSION_EXTRA_BYTES 4096u
uint64_t lugri_session_cost(const lugri_session_opts *o);
/* Hands s a reservation of b (lugri_budget_reserve, made before anything was allocated),
 * given back when s is destroyed; *acct is set to NULL. b NULL: none. */
void lugri_session_hold(lugri_session *s, lugri_budget *b, lugri_budget_acct **acct,
                        uint64_t bytes);

/* The simulator a Create or a saved state describes: lugre_sim_new(m, o), then, when sv is not
 * NULL, lugre_sim_restore(sv) (its replay budget: the session's own max_internal_steps, one
 * step's worth). LUGRE_OK with *out (lugre_sim_exact() says whether bit for bit); otherwise
 * *out is NULL and err says why. A failed restore returns LUGRE_EINVAL (LUGRE_ENOMEM when out
 * of memory) with err starting LUGRI_SESSION_RESTORE_ERR; a failed simulator its own code
 * (LUGRE_EINVAL, LUGRE_ESOLVER, LUGRE_ENOMEM) and err as lugre_sim_new() wrote it. */
int lugri_session_make_sim(lugre_sim **out, const lugre_model *m, const lugre_solver_opts *o,
                           const lugre_sim_saved *sv, char *err, size_t errlen);
/* What err of a failed restore starts with: the snapshot is at fault, not the model. */
#define LUGRI_SESSION_RESTORE_ERR "snapshot: "

/* Takes ownership of *sim (set to NULL) on success. */
int lugri_session_new(lugri_session **out, uint32_t id, lugre_sim **sim,
                      const lugri_session_opts *o, uint64_t now_ms, char *err, size_t errlen);
void lugri_session_destroy(lugri_session **sp);

/* One communication step; records the sample (decimated) and events, and publishes a batch
 * when one is full. On failure the simulator is as before and err says why. */
int lugri_session_step(lugri_session *s, lugre_step_out *out, lugri_sink *sink, char *err,
                       size_t errlen);
/* What lugri_session_step does after the simulator's step: the step counted, its sample
 * recorded, a full batch published. For steps a request takes itself with lugre_sim_step (Step
 * and BatchStep, through lugri_step_record). */
void lugri_session_record(lugri_session *s, const lugre_step_out *out, lugri_sink *sink);
/* Publishes whatever is pending (end of a request, end of a timer slice). */
void lugri_session_flush(lugri_session *s, lugri_sink *sink);

/* The counters, each written here only: a request the session took (and its use, which
 * postpones idle expiry; now_ms Unix time), a request or step of it that failed, a real-time
 * step taken after its successor was due. */
/* The creator's CURVE key (Z85; "" without CURVE), cut to LUGRI_SESSION_OWNER_LEN - 1. */
void lugri_session_set_owner(lugri_session *s, const char *key);
void lugri_session_count_request(lugri_session *s, uint64_t now_ms);
void lugri_session_count_error(lugri_session *s);
void lugri_session_count_miss(lugri_session *s);

/* Back to t = 0 (lugre_sim_reset); stops a Run; the trace sequence goes on. */
void lugri_session_reset(lugri_session *s, double now_mono_ms);
/* Swaps in another simulator (Restore); the old one is destroyed. */
void lugri_session_replace_sim(lugri_session *s, lugre_sim **sim);

/* The exactly-once cache of Step. It outlives a restart (the session file keeps it), where
 * the daemon's retry cache (retry_cache.h) does not. */
/* The Snapshot blob of s (snapshot.h: its simulator state and metadata), malloc'd in *blob:
 * what Snapshot hands out and what a session file holds. */
int lugri_session_snapshot(const lugri_session *s, uint8_t **blob, size_t *len);
int lugri_session_cache_reply(lugri_session *s, uint64_t client_id, uint64_t request_id,
                              uint64_t expected, const uint8_t *bytes, size_t len);
/* As lugri_session_cache_reply, with reply packed straight into the cache's buffer (BatchStep:
 * an item's Step reply that is never sent on its own). */
int lugri_session_cache_message(lugri_session *s, uint64_t client_id, uint64_t request_id,
                                uint64_t expected, const ProtobufCMessage *reply);
/* The cached reply when (client_id, request_id, expected) is the last applied Step; else
 * NULL. */
const uint8_t *lugri_session_cached_reply(const lugri_session *s, uint64_t client_id,
                                          uint64_t request_id, uint64_t expected, size_t *len);
void lugri_session_forget_reply(lugri_session *s);
/* Keeps a copy of the reply to the request that made s (has_made). LUGRE_ENOMEM: not kept. */
int lugri_session_keep_made(lugri_session *s, const lugri_retry_key *k, uint64_t request_hash,
                            const uint8_t *reply, size_t len);

/* Session <-> its state file's record (persist_record.h), in one place. To: every field of r
 * but the snapshot blob, client the quota key it counts against; a kept reply larger than
 * LUGRI_PERSIST_MAX_REPLY is left out. r's pointers point into s. */
void lugri_session_to_record(const lugri_session *s, const char *client, lugri_persist_record *r);
/* From: what a session restored from r continues with besides its simulator and options:
 * counters (steps from its snapshot), decimation phase, owner (shorter than
 * LUGRI_SESSION_OWNER_LEN, checked by the caller), trace sequence, kept replies; its
 * last_used_ms is now_ms. LUGRE_ENOMEM: a kept reply not copied. */
int lugri_session_from_record(lugri_session *s, const lugri_persist_record *r, uint64_t steps,
                              uint64_t now_ms);

uint64_t lugri_session_next_seq(const lugri_session *s);
size_t lugri_session_ring_bytes(const lugri_session *s);
/* Real time: the step index the clock says the session should be at. */
uint64_t lugri_session_rt_due(const lugri_session *s, double now_mono_ms);
/* Real time: when step index `step` is due, on the monotonic clock [ms]. */
double lugri_session_rt_deadline_ms(const lugri_session *s, uint64_t step);

#endif
