/* registry.h: the sessions of one daemon by id. Ids are uint32, handed out by a monotonic
 * counter and never reused (0 is never an id). Lookup is an open-addressing hash: O(1) with
 * any number of sessions. Quotas: sessions in all and per client, where a client is a
 * string key (today the ROUTER peer's routing id, later its CURVE key). The registry also
 * keeps the list of sessions that advance outside requests (Run, real time) so the timer
 * never scans idle ones. */
#ifndef LUGRI_SERVER_REGISTRY_H
#define LUGRI_SERVER_REGISTRY_H

#include <stddef.h>
#include <stdint.h>

#include "log.h"
#include "session.h"

typedef struct lugri_registry lugri_registry;

/* first_id: the first id to hand out (1 for a fresh daemon; a later --state-dir restores
 * the counter). */
int lugri_registry_new(lugri_registry **out, uint32_t max_sessions, uint32_t max_per_client,
                       uint32_t first_id);
/* Destroys every session it holds. */
void lugri_registry_destroy(lugri_registry **rp);

/* LUGRE_ELIMIT when one more session for this client would break a quota. */
int lugri_registry_check_quota(const lugri_registry *r, const char *client_key, char *err,
                               size_t errlen);
/* The next id (consumed even if the session is then not created); 0 when the id space is
 * exhausted. */
uint32_t lugri_registry_take_id(lugri_registry *r);
uint32_t lugri_registry_peek_id(const lugri_registry *r);
/* Inserts s (s->id from take_id) for client_key; checks the quotas again. The registry owns
 * s on success. */
int lugri_registry_add(lugri_registry *r, lugri_session *s, const char *client_key, char *err,
                       size_t errlen);
lugri_session *lugri_registry_get(const lugri_registry *r, uint32_t id);
/* Removes and returns the session (the caller destroys it), NULL when unknown. */
lugri_session *lugri_registry_remove(lugri_registry *r, uint32_t id);
uint32_t lugri_registry_count(const lugri_registry *r);
/* The client key a session counts against ("" when it is in no registry). */
const char *lugri_registry_client_key(const lugri_session *s);
/* Sessions held by a client key. */
uint32_t lugri_registry_client_count(const lugri_registry *r, const char *client_key);

/* Visits every session in no particular order: start with *cursor = 0; NULL at the end.
 * Do not add or remove while iterating. */
lugri_session *lugri_registry_next(const lugri_registry *r, size_t *cursor);

/* Sessions advancing outside requests. */
void lugri_registry_set_active(lugri_registry *r, lugri_session *s, int active);
lugri_session *lugri_registry_active(const lugri_registry *r);
uint32_t lugri_registry_active_count(const lugri_registry *r);

/* Real-time sessions by the deadline of their next step (deadline_heap.h): schedule puts s
 * (active from then on) at due_ns on CLOCK_MONOTONIC or moves it there, never failing (room
 * is reserved when a session is added); leaving the active list unschedules too. */
void lugri_registry_schedule(lugri_registry *r, lugri_session *s, int64_t due_ns);
void lugri_registry_unschedule(lugri_registry *r, lugri_session *s);
/* Starts or stops s advancing on its own: a Run to step `target`, real time (scheduled at its
 * next step's deadline), or LUGRI_RUN_NONE; in the active list or the deadline heap. */
void lugri_registry_set_running(lugri_registry *r, lugri_session *s, lugri_run_kind run,
                                uint64_t target);
/* Batch work: the Runs (LUGRI_RUN_UNTIL), in a ring per client and a ring of the clients
 * that have Runs (the client as the quota counts it). batch_next gives the next slice: to the
 * next client in turn, and of that client to its next Run, so that a client with one Run gets
 * as many slices as a client with 200; NULL when no Run is left. Starting, stopping or
 * removing a Run keeps both rings in order. */
lugri_session *lugri_registry_batch_next(lugri_registry *r);
uint32_t lugri_registry_batch_count(const lugri_registry *r);   /* Runs */
uint32_t lugri_registry_batch_clients(const lugri_registry *r); /* clients with a Run */
/* The slices batch_next gave to a client key's Runs so far (0 when it holds no session). */
uint64_t lugri_registry_client_slices(const lugri_registry *r, const char *client_key);
/* The session whose deadline comes first (*due_ns when not NULL), NULL when none. */
lugri_session *lugri_registry_next_due(const lugri_registry *r, int64_t *due_ns);
uint32_t lugri_registry_scheduled_count(const lugri_registry *r);

/* Persistence hooks (checkpoint.c); without them the registry keeps nothing on disk.
 * removed: called by lugri_registry_remove() for every session that leaves (Destroy, idle
 * expiry), before the caller destroys it; not called by lugri_registry_destroy().
 * reserve: called by take_id before it hands out an id >= limit; it must make the ids below
 * a new, higher *limit durable and return LUGRE_OK, or fail (take_id then returns 0). */
typedef struct lugri_registry_hooks {
    void (*removed)(void *ud, lugri_session *s);
    int (*reserve)(void *ud, uint32_t next_id, uint64_t *limit);
    void *ud;
    uint64_t limit; /* no id at or above it has been reserved yet */
} lugri_registry_hooks;

void lugri_registry_set_hooks(lugri_registry *r, const lugri_registry_hooks *h);

/* Removes sessions idle past their timeout at now_ms (Unix ms), logs one line each and
 * destroys them. Returns how many expired. */
uint32_t lugri_registry_expire(lugri_registry *r, uint64_t now_ms, const lugri_log *log);

#endif
