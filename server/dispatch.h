/* dispatch.h: request case -> {name, handler, needs, mutates}, one const table. One place
 * (lugre_dispatch) parses, checks what every request needs (a body, an existing session,
 * later the caller's key) before any handler runs, and packs the reply. */
#ifndef LUGRE_SERVER_DISPATCH_H
#define LUGRE_SERVER_DISPATCH_H

#include <stddef.h>
#include <stdint.h>

#include "codec.h"
#include "service.h"

/* One request on its way through a handler. */
typedef struct lugre_call {
    const Lugre__V1__Request *req;
    lugre_reply_buf *rb;    /* the reply to fill */
    lugre_arena *arena;     /* for reply sub-messages */
    const char *client;     /* quota key of the caller (ROUTER routing id, later CURVE key) */
    lugre_session *session; /* resolved by dispatch when the entry needs one; a handler that
                               destroys it sets this to NULL */
    /* set by a handler: */
    const uint8_t *raw; /* send these bytes as the reply (a cached Step reply) */
    size_t raw_len;
    int cache_step; /* cache the packed reply in session for (request_id, expected) */
    uint64_t cache_expected;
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
    size_t sid_offset; /* of session_id in the body message */
    int mutates;       /* changes a session (monitor keys may not: later, with CURVE) */
} lugre_dispatch_entry;

/* The entry for a body case, NULL when this server does not know it. */
const lugre_dispatch_entry *lugre_dispatch_lookup(int body_case);

/* Handles one request: bytes in, a malloc'd reply out (the caller frees *out). Never fails
 * to produce a reply except when out of memory (then LUGRE_ENOMEM and *out NULL). */
int lugre_dispatch(lugre_service *svc, const uint8_t *in, size_t len, const char *client,
                   uint8_t **out, size_t *outlen);

#endif
