/* dispatch.c: see dispatch.h. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dispatch.h"
#include "handlers.h"

#define SID(type) offsetof(type, session_id)
#define NOSID     0
#define READ      LUGRE_ACCESS_READ
#define USE       LUGRE_ACCESS_USE
#define OWNER     LUGRE_ACCESS_OWNER

/* Indexed by the body's field number: lookup is one bounds check and one load. */
static const lugre_dispatch_entry s_table[] = {
    [LUGRE__V1__REQUEST__BODY_HELLO] = {"hello", h_hello, LUGRE_NEEDS_NONE, NOSID, 0, READ},
    [LUGRE__V1__REQUEST__BODY_CREATE] = {"create", h_create, LUGRE_NEEDS_NONE, NOSID, 1, OWNER},
    [LUGRE__V1__REQUEST__BODY_DESTROY] = {"destroy", h_destroy, LUGRE_NEEDS_SESSION,
                                          SID(Lugre__V1__SessionRef), 1, OWNER},
    [LUGRE__V1__REQUEST__BODY_LIST] = {"list", h_list, LUGRE_NEEDS_NONE, NOSID, 0, READ},
    [LUGRE__V1__REQUEST__BODY_GET] = {"get", h_get, LUGRE_NEEDS_SESSION, SID(Lugre__V1__SessionRef),
                                      0, READ},
    [LUGRE__V1__REQUEST__BODY_CONFIGURE] = {"configure", h_configure, LUGRE_NEEDS_SESSION,
                                            SID(Lugre__V1__Configure), 1, OWNER},
    [LUGRE__V1__REQUEST__BODY_SET_INPUTS] = {"set_inputs", h_set_inputs, LUGRE_NEEDS_SESSION,
                                             SID(Lugre__V1__SetInputs), 1, OWNER},
    [LUGRE__V1__REQUEST__BODY_STEP] = {"step", h_step, LUGRE_NEEDS_SESSION, SID(Lugre__V1__Step), 1,
                                       OWNER},
    [LUGRE__V1__REQUEST__BODY_RUN] = {"run", h_run, LUGRE_NEEDS_SESSION, SID(Lugre__V1__Run), 1,
                                      OWNER},
    [LUGRE__V1__REQUEST__BODY_RESET] = {"reset", h_reset, LUGRE_NEEDS_SESSION,
                                        SID(Lugre__V1__SessionRef), 1, OWNER},
    [LUGRE__V1__REQUEST__BODY_SNAPSHOT] = {"snapshot", h_snapshot, LUGRE_NEEDS_SESSION,
                                           SID(Lugre__V1__SessionRef), 0, OWNER},
    [LUGRE__V1__REQUEST__BODY_RESTORE] = {"restore", h_restore, LUGRE_NEEDS_SESSION_OPT,
                                          SID(Lugre__V1__Restore), 1, OWNER},
    [LUGRE__V1__REQUEST__BODY_READ_TRACE] = {"read_trace", h_read_trace, LUGRE_NEEDS_SESSION,
                                             SID(Lugre__V1__ReadTrace), 0, READ},
    [LUGRE__V1__REQUEST__BODY_LINEARIZE] = {"linearize", h_linearize, LUGRE_NEEDS_SESSION_OPT,
                                            SID(Lugre__V1__Linearize), 0, USE},
    [LUGRE__V1__REQUEST__BODY_STATS] = {"stats", h_stats, LUGRE_NEEDS_NONE, NOSID, 0, READ},
    /* sessions resolved and checked per item by the handler */
    [LUGRE__V1__REQUEST__BODY_BATCH_STEP] = {"batch_step", h_batch_step, LUGRE_NEEDS_NONE, NOSID,
                                             1, OWNER},
};

#define NTABLE (sizeof s_table / sizeof s_table[0])

const lugre_dispatch_entry *lugre_dispatch_lookup(int body_case)
{
    if (body_case <= 0 || (size_t)body_case >= NTABLE || !s_table[body_case].handler)
        return NULL;
    return &s_table[body_case];
}

/* A body field number this server does not know arrives as an unknown field with body
 * unset: that is UNIMPLEMENTED, not a malformed request. Returns its number or 0. */
static uint32_t s_unknown_body_field(const Lugre__V1__Request *req)
{
    for (unsigned i = 0; i < req->base.n_unknown_fields; i++)
        if (req->base.unknown_fields[i].tag >= LUGRE__V1__REQUEST__BODY_HELLO)
            return req->base.unknown_fields[i].tag;
    return 0;
}

/* The caller's role against the entry, before anything else is looked at. */
static int s_check_role(const lugre_dispatch_entry *e, const lugre_caller *who, lugre_call *call)
{
    if (who->role == LUGRE_ROLE_NONE)
        return lugre_reply_fail(call->rb, LUGRE_EAUTH, NULL,
                                "%s: this connection's key is not (or no longer) in the "
                                "daemon's allowlist",
                                e->name);
    if (who->role == LUGRE_ROLE_MONITOR && e->access != LUGRE_ACCESS_READ)
        return lugre_reply_fail(call->rb, LUGRE_EPERM, NULL,
                                "%s: a monitor key may only read (Hello, List, Get, ReadTrace, "
                                "Stats, and subscribe); this needs a controller key",
                                e->name);
    return LUGRE_OK;
}

/* A session of another key: only its owner may change, run, snapshot or destroy it, unless
 * it was created shared. A session without an owner (made without CURVE) is everyone's. */
static int s_check_owner(const lugre_dispatch_entry *e, const lugre_caller *who,
                         const lugre_session *s, lugre_call *call)
{
    if (e->access != LUGRE_ACCESS_OWNER || !who->curve || s->shared || !s->owner[0] ||
        strcmp(s->owner, who->key) == 0)
        return LUGRE_OK;
    return lugre_reply_fail(call->rb, LUGRE_EPERM, "session_id",
                            "%s: session %u belongs to key %.8s... and was not created shared",
                            e->name, s->id, s->owner);
}

/* Checks after the role's; LUGRE_OK with call->session resolved, or the error reply. */
static int s_check(lugre_service *svc, const lugre_dispatch_entry *e, const lugre_caller *who,
                   lugre_call *call)
{
    const Lugre__V1__Request *req = call->req;
    if (e->needs == LUGRE_NEEDS_NONE)
        return LUGRE_OK;
    /* every body case is a pointer in one union: read it through any member */
    const char *body = (const char *)(const void *)req->hello;
    if (!body)
        return lugre_reply_fail(call->rb, LUGRE_EPROTO, "body", "%s: empty body", e->name);
    uint32_t sid;
    memcpy(&sid, body + e->sid_offset, sizeof sid);
    if (sid == 0) {
        if (e->needs == LUGRE_NEEDS_SESSION_OPT)
            return LUGRE_OK;
        return lugre_reply_fail(call->rb, LUGRE_EINVAL, "session_id",
                                "%s: session_id is required (ids start at 1)", e->name);
    }
    lugre_session *s = lugre_registry_get(svc->reg, sid);
    if (!s)
        return lugre_reply_fail(call->rb, LUGRE_ENOTFOUND, "session_id",
                                "%s: no session %u (destroyed, expired or never created)", e->name,
                                sid);
    int rc = s_check_owner(e, who, s, call);
    if (rc != LUGRE_OK)
        return rc; /* refused requests do not count as use (idle expiry) */
    s->requests++;
    s->last_used_ms = lugre_wall_ms();
    call->session = s;
    return LUGRE_OK;
}

static int s_pack(lugre_service *svc, lugre_call *call, uint8_t **out, size_t *outlen)
{
    if (call->raw) {
        uint8_t *b = malloc(call->raw_len ? call->raw_len : 1);
        if (!b)
            return LUGRE_ENOMEM;
        memcpy(b, call->raw, call->raw_len);
        *out = b;
        *outlen = call->raw_len;
        return LUGRE_OK;
    }
    int rc = lugre_codec_pack(&call->rb->reply.base, out, outlen);
    if (rc != LUGRE_OK) {
        /* the error reply is small and lives outside the arena: one more try */
        lugre_reply_fail(call->rb, LUGRE_ENOMEM, NULL, "out of memory building the reply");
        rc = lugre_codec_pack(&call->rb->reply.base, out, outlen);
        if (rc != LUGRE_OK)
            return rc;
    }
    if (call->cache_step && call->session)
        (void)lugre_session_cache_reply(call->session, call->req->client_id, call->req->request_id,
                                        call->cache_expected, *out, *outlen);
    if (call->retry_put)
        (void)lugre_retry_cache_put(svc->retry, &call->retry_key, call->retry_hash, *out, *outlen);
    return LUGRE_OK;
}

/* A state-changing request of a client with a client_id: a retry is answered with the reply
 * its first attempt got (before the session checks: a retried Destroy finds no session).
 * 1 when answered here (call->raw set, or the error reply), 0 to handle it. */
static int s_retry_lookup(lugre_service *svc, const lugre_caller *who, const uint8_t *in,
                          size_t len, lugre_call *call)
{
    call->retry_key.caller = lugre_retry_hash(who->key, strlen(who->key));
    call->retry_key.client_id = call->req->client_id;
    call->retry_key.request_id = call->req->request_id;
    call->retry_hash = lugre_retry_hash(in, len);
    const uint8_t *bytes;
    size_t n;
    uint64_t latest;
    switch (lugre_retry_cache_get(svc->retry, &call->retry_key, call->retry_hash, &bytes, &n,
                                  &latest)) {
    case LUGRE_RETRY_REPLAY:
        LOG_DEBUG(svc->log, "request %llu of client %016llx is a retry, replaying its reply",
                  (unsigned long long)call->req->request_id,
                  (unsigned long long)call->req->client_id);
        call->raw = bytes;
        call->raw_len = n;
        return 1;
    case LUGRE_RETRY_CONFLICT:
        lugre_reply_fail(call->rb, LUGRE_ESTATE, "request_id",
                         "request_id %llu of client_id %016llx was used for a different request "
                         "(a retry must resend the same bytes; new requests need new ids)",
                         (unsigned long long)call->req->request_id,
                         (unsigned long long)call->req->client_id);
        return 1;
    case LUGRE_RETRY_STALE:
        LOG_INFO(svc->log,
                 "client %016llx: request %llu arrived after its request %llu; not applied",
                 (unsigned long long)call->req->client_id,
                 (unsigned long long)call->req->request_id, (unsigned long long)latest);
        lugre_reply_fail(call->rb, LUGRE_ESTATE, "request_id",
                         "request_id %llu is older than this client's latest request %llu: a "
                         "stale duplicate, not applied (request ids must increase)",
                         (unsigned long long)call->req->request_id, (unsigned long long)latest);
        return 1;
    default:
        call->retry_put = 1; /* whatever the reply, unless it is out of memory */
        return 0;
    }
}

int lugre_dispatch(lugre_service *svc, const uint8_t *in, size_t len, const char *client,
                   uint8_t **out, size_t *outlen)
{
    const lugre_caller who = {
        .quota_key = client ? client : "", .key = "", .role = LUGRE_ROLE_CONTROLLER, .curve = 0};
    return lugre_dispatch_as(svc, in, len, &who, out, outlen);
}

int lugre_dispatch_as(lugre_service *svc, const uint8_t *in, size_t len, const lugre_caller *who,
                      uint8_t **out, size_t *outlen)
{
    *out = NULL;
    *outlen = 0;
    svc->stats.requests++;
    svc->stats.bytes_in += len;
    lugre_reply_buf rb;
    lugre_reply_init(&rb, 0);
    lugre_call call = {.rb = &rb,
                       .arena = &svc->arena,
                       .client = who->quota_key ? who->quota_key : "",
                       .owner = who->curve && who->key ? who->key : ""};
    Lugre__V1__Request *req = NULL;
    char err[256];
    const lugre_dispatch_entry *e = NULL;
    int rc = lugre_codec_decode_request(in, len, svc->cfg.max_message_bytes, &req, err, sizeof err);
    if (rc != LUGRE_OK) {
        lugre_reply_fail(&rb, rc, NULL, "%s", err);
    } else {
        call.req = req;
        rb.reply.request_id = req->request_id;
        uint32_t tag;
        if (req->body_case == LUGRE__V1__REQUEST__BODY__NOT_SET) {
            if ((tag = s_unknown_body_field(req)) != 0)
                rc = lugre_reply_fail(&rb, LUGRE_EUNIMPL, "body",
                                      "request case %u is unknown to this server (lugred %s, "
                                      "lugre.v1.%u)",
                                      tag, LUGRE_SERVER_VERSION, LUGRE_PROTO_MINOR);
            else
                rc = lugre_reply_fail(&rb, LUGRE_EINVAL, "body", "request body is not set");
        } else if (!(e = lugre_dispatch_lookup(req->body_case))) {
            rc = lugre_reply_fail(&rb, LUGRE_EUNIMPL, "body", "request case %d is unknown",
                                  (int)req->body_case);
        } else if ((rc = s_check_role(e, who, &call)) != LUGRE_OK) {
            /* refused before anything else */
        } else if (e->mutates && req->client_id && s_retry_lookup(svc, who, in, len, &call)) {
            rc = call.raw ? LUGRE_OK : LUGRE_ESTATE; /* a replay, or CONFLICT / STALE */
        } else if ((rc = s_check(svc, e, who, &call)) == LUGRE_OK) {
            rc = e->handler(svc, &call);
            if (e->mutates && call.session) /* even when it failed part way (a Step) */
                lugre_service_touch(svc, call.session);
        }
        if (rc == LUGRE_ENOMEM)
            call.retry_put = 0; /* a retry may find memory */
    }
    if (rc != LUGRE_OK) {
        svc->stats.errors++;
        if (call.session)
            call.session->errors++;
    }
    LOG_DEBUG(svc->log, "request %llu %s session %u: %s%s%s",
              (unsigned long long)rb.reply.request_id, e ? e->name : "?",
              call.session ? call.session->id : 0, rc == LUGRE_OK ? "ok" : lugre_strerror(rc),
              rc == LUGRE_OK ? "" : ": ", rc == LUGRE_OK ? "" : rb.message);
    int prc = s_pack(svc, &call, out, outlen);
    lugre_codec_free_request(req);
    lugre_arena_reset(&svc->arena);
    if (prc == LUGRE_OK)
        svc->stats.bytes_out += *outlen;
    return prc;
}
