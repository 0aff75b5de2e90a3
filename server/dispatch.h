/* dispatch.h: request case -> {name, handler, needs, mutates}, one const table. One place
 * (lugre_dispatch) parses, checks what every request needs (a body, an existing session,
 * the caller's role and, for a session, ownership) before any handler runs, and packs the
 * reply. */
#ifndef LUGRE_SERVER_DISPATCH_H
#define LUGRE_SERVER_DISPATCH_H

#include <stddef.h>
#include <stdint.h>

#include "codec.h"
#include "service.h"

/* What a key may do (the allowlist's directory it is in). */
typedef enum lugre_role {
    LUGRE_ROLE_NONE = 0,       /* not (or no longer) in the allowlist: UNAUTHENTICATED */
    LUGRE_ROLE_CONTROLLER = 1, /* everything (and everything without CURVE) */
    LUGRE_ROLE_MONITOR = 2     /* Hello, List, Get, ReadTrace, Stats, and subscribe */
} lugre_role;

/* Who sent a request, as the poll loop found out (server/security.c). */
typedef struct lugre_caller {
    const char *quota_key; /* what quotas count by: the Z85 key with CURVE, else "peer:<id>" */
    const char *key;       /* the Z85 public key with CURVE, "" without */
    lugre_role role;
    int curve; /* 1: authenticated with CURVE, so sessions have owners to check */
} lugre_caller;

/* Which callers an entry admits; checked in lugre_dispatch before the handler runs. */
typedef enum lugre_access {
    LUGRE_ACCESS_READ = 0, /* any role, any session */
    LUGRE_ACCESS_USE = 1,  /* controllers, any session (Linearize reads but computes) */
    LUGRE_ACCESS_OWNER = 2 /* controllers; a session only its owner's unless created shared */
} lugre_access;

/* One request on its way through a handler. */
typedef struct lugre_call {
    const Lugre__V1__Request *req;
    lugre_reply_buf *rb;    /* the reply to fill */
    lugre_arena *arena;     /* for reply sub-messages */
    const char *client;     /* quota key of the caller (CURVE key, or ROUTER routing id) */
    const char *owner;      /* the caller's CURVE key (Z85) for sessions it creates; "" */
    lugre_session *session; /* resolved by dispatch when the entry needs one; a handler that
                               destroys it sets this to NULL */
    /* set by a handler: */
    const uint8_t *raw; /* send these bytes as the reply (a cached Step reply) */
    size_t raw_len;
    int cache_step; /* cache the packed reply in session for (request_id, expected) */
    uint64_t cache_expected;
    /* set by dispatch: keep the packed reply for retries (retry_cache.h) */
    int retry_put;
    lugre_retry_key retry_key;
    uint64_t retry_hash;
} lugre_call;

/* Every handler: LUGRE_OK with the reply body set, or the lugre_reply_fail() code. */
typedef int (*lugre_handler_fn)(lugre_service *svc, lugre_call *call);

typedef enum lugre_needs {
    LUGRE_NEEDS_NONE = 0,
    LUGRE_NEEDS_SESSION = 1,    /* session_id must name an existing session */
    LUGRE_NEEDS_SESSION_OPT = 2 /* 0: none; otherwise it must exist */
} lugre_needs;

typedef struct lugre_dispatch_entry {
    const char *name;
    lugre_handler_fn handler;
    lugre_needs needs;
    size_t sid_offset;   /* of session_id in the body message */
    int mutates;         /* changes a session */
    lugre_access access; /* who may send it */
} lugre_dispatch_entry;

/* The entry for a body case, NULL when this server does not know it. */
const lugre_dispatch_entry *lugre_dispatch_lookup(int body_case);

/* Handles one request: bytes in, a malloc'd reply out (the caller frees *out). Never fails
 * to produce a reply except when out of memory (then LUGRE_ENOMEM and *out NULL). */
int lugre_dispatch(lugre_service *svc, const uint8_t *in, size_t len, const char *client,
                   uint8_t **out, size_t *outlen);
/* lugre_dispatch() for a caller the security layer identified: roles, session owners and
 * per-key quotas apply. lugre_dispatch() is this with a controller that has no key. */
int lugre_dispatch_as(lugre_service *svc, const uint8_t *in, size_t len, const lugre_caller *who,
                      uint8_t **out, size_t *outlen);

#endif
