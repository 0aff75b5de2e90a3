/* dispatch.h: request case -> {name, handler, needs, mutates}, one const table. One place
 * (lugri_dispatch) parses, checks what every request needs (a body, an existing session,
 * the caller's role and, for a session, ownership) before any handler runs, and packs the
 * reply. */
#ifndef LUGRI_SERVER_DISPATCH_H
#define LUGRI_SERVER_DISPATCH_H

#include <stddef.h>
#include <stdint.h>

#include "codec.h"
#include "service.h"

/* What a key may do (the allowlist's directory it is in). */
typedef enum lugri_role {
    LUGRI_ROLE_NONE = 0,       /* not (or no longer) in the allowlist: UNAUTHENTICATED */
    LUGRI_ROLE_CONTROLLER = 1, /* everything (and everything without CURVE) */
    LUGRI_ROLE_MONITOR = 2     /* Hello, List, Get, ReadTrace, Stats, and subscribe */
} lugri_role;

/* Who sent a request, as the poll loop found out (server/security/security.c). */
typedef struct lugri_caller {
    const char *quota_key; /* what quotas count by: the Z85 key with CURVE, else "peer:<id>" */
    const char *key;       /* the Z85 public key with CURVE, "" without */
    lugri_role role;
    int curve;     /* 1: authenticated with CURVE, so sessions have owners to check */
    int networked; /* 1: over tcp:// or ipc://, 0: inproc:// (Hello names a reachable stream) */
} lugri_caller;

/* Which callers an entry admits; checked in lugri_dispatch before the handler runs. */
typedef enum lugri_access {
    LUGRI_ACCESS_READ = 0, /* any role, any session */
    LUGRI_ACCESS_USE = 1,  /* controllers, any session (Linearize reads but computes) */
    LUGRI_ACCESS_OWNER = 2 /* controllers; a session only its owner's unless created shared */
} lugri_access;

/* One request on its way through a handler. */
typedef struct lugri_call {
    const Lugre__V1__Request *req;
    lugri_reply_buf *rb;    /* the reply to fill */
    lugri_arena *arena;     /* for reply sub-messages */
    const char *client;     /* quota key of the caller (CURVE key, or ROUTER routing id) */
    const char *owner;      /* the caller's CURVE key (Z85) for sessions it creates; "" */
    int networked;          /* 1: came over tcp:// or ipc:// (lugri_caller.networked) */
    lugri_session *session; /* resolved by dispatch when the entry needs one; a handler that
                               destroys it sets this to NULL */
    /* set by a handler: */
    const uint8_t *raw; /* send these bytes as the reply (a cached Step reply) */
    size_t raw_len;
    int cache_step; /* cache the packed reply in session for (request_id, expected) */
    uint64_t cache_expected;
    int made; /* session is new: the retry cache's entry for this request is kept in it too */
    /* set by dispatch: keep the packed reply for retries (retry_cache.h) */
    int retry_put;
    lugri_retry_key retry_key;
    uint64_t retry_hash;
} lugri_call;

/* Every handler: LUGRE_OK with the reply body set, or the lugri_reply_fail() code. */
typedef int (*lugri_handler_fn)(lugri_service *svc, lugri_call *call);

typedef enum lugri_needs {
    LUGRI_NEEDS_NONE = 0,
    LUGRI_NEEDS_SESSION = 1,    /* session_id must name an existing session */
    LUGRI_NEEDS_SESSION_OPT = 2 /* 0: none; otherwise it must exist */
} lugri_needs;

/* A row holds policy only: the request's name and where its session_id is come from the
 * protobuf-c descriptors (lugri_dispatch_name, lugri_dispatch_sid_offset), so they cannot
 * drift from lugre.proto. */
typedef struct lugri_dispatch_entry {
    lugri_handler_fn handler;
    lugri_needs needs;
    int mutates;         /* changes a session */
    lugri_access access; /* who may send it */
} lugri_dispatch_entry;

/* The entry for a body case, NULL when this server does not know it. */
const lugri_dispatch_entry *lugri_dispatch_lookup(int body_case);
/* The body case's field name in lugre.v1's Request ("set_inputs"), "?" when there is none. */
const char *lugri_dispatch_name(int body_case);
/* 0 with the offset of the body message's uint32 session_id in *off, -1 when it has none. */
int lugri_dispatch_sid_offset(int body_case, size_t *off);

/* call->session := session sid, for request `name` (in the error messages): it must exist
 * and, when owner_only, belong to call->owner or have been created shared (a session without
 * an owner, or a caller without a key, passes). Counts the request as the session's use.
 * LUGRE_OK, or the error reply. Dispatch resolves every request's session so; BatchStep each
 * item's. */
int lugri_dispatch_resolve(lugri_service *svc, lugri_call *call, const char *name, uint32_t sid,
                           int owner_only);

/* Handles one request: bytes in, a malloc'd reply out (the caller frees *out). Never fails
 * to produce a reply except when out of memory (then LUGRE_ENOMEM and *out NULL). */
int lugri_dispatch(lugri_service *svc, const uint8_t *in, size_t len, const char *client,
                   uint8_t **out, size_t *outlen);
/* lugri_dispatch() for a caller the security layer identified: roles, session owners and
 * per-key quotas apply. lugri_dispatch() is this with a controller that has no key. */
int lugri_dispatch_as(lugri_service *svc, const uint8_t *in, size_t len, const lugri_caller *who,
                      uint8_t **out, size_t *outlen);

#endif
