/* dispatch.c: see dispatch.h. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dispatch.h"
#include "handlers.h"

#define READ  LUGRI_ACCESS_READ
#define USE   LUGRI_ACCESS_USE
#define OWNER LUGRI_ACCESS_OWNER

/* Indexed by the body's field number: lookup is one bounds check and one load. */
static const lugri_dispatch_entry s_table[] = {
    [LUGRE__V1__REQUEST__BODY_HELLO] = {lugri_h_hello, LUGRI_NEEDS_NONE, 0, READ},
    [LUGRE__V1__REQUEST__BODY_CREATE] = {lugri_h_create, LUGRI_NEEDS_NONE, 1, OWNER},
    [LUGRE__V1__REQUEST__BODY_DESTROY] = {lugri_h_destroy, LUGRI_NEEDS_SESSION, 1, OWNER},
    [LUGRE__V1__REQUEST__BODY_LIST] = {lugri_h_list, LUGRI_NEEDS_NONE, 0, READ},
    [LUGRE__V1__REQUEST__BODY_GET] = {lugri_h_get, LUGRI_NEEDS_SESSION, 0, READ},
    [LUGRE__V1__REQUEST__BODY_CONFIGURE] = {lugri_h_configure, LUGRI_NEEDS_SESSION, 1, OWNER},
    [LUGRE__V1__REQUEST__BODY_SET_INPUTS] = {lugri_h_set_inputs, LUGRI_NEEDS_SESSION, 1, OWNER},
    [LUGRE__V1__REQUEST__BODY_STEP] = {lugri_h_step, LUGRI_NEEDS_SESSION, 1, OWNER},
    [LUGRE__V1__REQUEST__BODY_RUN] = {lugri_h_run, LUGRI_NEEDS_SESSION, 1, OWNER},
    [LUGRE__V1__REQUEST__BODY_RESET] = {lugri_h_reset, LUGRI_NEEDS_SESSION, 1, OWNER},
    [LUGRE__V1__REQUEST__BODY_SNAPSHOT] = {lugri_h_snapshot, LUGRI_NEEDS_SESSION, 0, OWNER},
    [LUGRE__V1__REQUEST__BODY_RESTORE] = {lugri_h_restore, LUGRI_NEEDS_SESSION_OPT, 1, OWNER},
    [LUGRE__V1__REQUEST__BODY_READ_TRACE] = {lugri_h_read_trace, LUGRI_NEEDS_SESSION, 0, READ},
    [LUGRE__V1__REQUEST__BODY_LINEARIZE] = {lugri_h_linearize, LUGRI_NEEDS_SESSION_OPT, 0, USE},
    [LUGRE__V1__REQUEST__BODY_STATS] = {lugri_h_stats, LUGRI_NEEDS_NONE, 0, READ},
    /* sessions resolved and checked per item by the handler */
    [LUGRE__V1__REQUEST__BODY_BATCH_STEP] = {lugri_h_batch_step, LUGRI_NEEDS_NONE, 1, OWNER},
    /* fit jobs: no session; mutates for the retry cache (a retried Fit starts one job) */
    [LUGRE__V1__REQUEST__BODY_FIT] = {lugri_h_fit, LUGRI_NEEDS_NONE, 1, USE},
    [LUGRE__V1__REQUEST__BODY_FIT_STATUS] = {lugri_h_fit_status, LUGRI_NEEDS_NONE, 0, USE},
    [LUGRE__V1__REQUEST__BODY_FIT_CANCEL] = {lugri_h_fit_cancel, LUGRI_NEEDS_NONE, 1, USE},
};

#define NTABLE (sizeof s_table / sizeof s_table[0])

const lugri_dispatch_entry *lugri_dispatch_lookup(int body_case)
{
    if (body_case <= 0 || (size_t)body_case >= NTABLE || !s_table[body_case].handler)
        return NULL;
    return &s_table[body_case];
}

static const ProtobufCFieldDescriptor *s_body_field(int body_case)
{
    if (body_case <= 0)
        return NULL;
    return protobuf_c_message_descriptor_get_field(&lugre__v1__request__descriptor,
                                                   (unsigned)body_case);
}

const char *lugri_dispatch_name(int body_case)
{
    const ProtobufCFieldDescriptor *f = s_body_field(body_case);
    return f ? f->name : "?";
}

int lugri_dispatch_sid_offset(int body_case, size_t *off)
{
    const ProtobufCFieldDescriptor *f = s_body_field(body_case);
    if (!f || f->type != PROTOBUF_C_TYPE_MESSAGE || !f->descriptor)
        return -1;
    const ProtobufCFieldDescriptor *sid = protobuf_c_message_descriptor_get_field_by_name(
        (const ProtobufCMessageDescriptor *)f->descriptor, "session_id");
    if (!sid || sid->type != PROTOBUF_C_TYPE_UINT32 || sid->label == PROTOBUF_C_LABEL_REPEATED)
        return -1;
    *off = sid->offset;
    return 0;
}

/* A body field number this server does not know arrives as an unknown field: that is
 * UNIMPLEMENTED, not a malformed request, even beside a known case (a newer server would run
 * the newer one: the last body field on the wire wins). Field numbers >= 10 of Request are
 * its body cases (lugre.proto), and a case is a message (length-prefixed); an unknown scalar
 * there is no case and is ignored like any unknown field. Returns its number or 0. */
static uint32_t s_unknown_body_field(const Lugre__V1__Request *req)
{
    for (unsigned i = 0; i < req->base.n_unknown_fields; i++)
        if (req->base.unknown_fields[i].tag >= LUGRE__V1__REQUEST__BODY_HELLO &&
            req->base.unknown_fields[i].wire_type == PROTOBUF_C_WIRE_TYPE_LENGTH_PREFIXED)
            return req->base.unknown_fields[i].tag; /* a message: a body case */
    return 0;
}

/* The caller's role against the entry, before anything else is looked at. */
static int s_check_role(const lugri_dispatch_entry *e, const lugri_caller *who, lugri_call *call)
{
    const char *name = lugri_dispatch_name(call->req->body_case);
    if (who->role == LUGRI_ROLE_NONE)
        return lugri_reply_fail(call->rb, LUGRE_EAUTH, NULL,
                                "%s: this connection's key is not (or no longer) in the "
                                "daemon's allowlist",
                                name);
    if (who->role == LUGRI_ROLE_MONITOR && e->access != LUGRI_ACCESS_READ)
        return lugri_reply_fail(call->rb, LUGRE_EPERM, NULL,
                                "%s: a monitor key may only read (Hello, List, Get, ReadTrace, "
                                "Stats, and subscribe); this needs a controller key",
                                name);
    return LUGRE_OK;
}

/* A session of another key: only its owner may change, run, snapshot or destroy it, unless
 * it was created shared. A session without an owner (made without CURVE) is everyone's. */
int lugri_dispatch_resolve(lugri_service *svc, lugri_call *call, const char *name, uint32_t sid,
                           int owner_only)
{
    const char *key = call->owner;
    if (sid == 0)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "session_id",
                                "%s: session_id is required (ids start at 1)", name);
    lugri_session *s = lugri_registry_get(svc->reg, sid);
    if (!s)
        return lugri_reply_fail(call->rb, LUGRE_ENOTFOUND, "session_id",
                                "%s: no session %u (destroyed, expired or never created)", name,
                                sid);
    if (owner_only && key[0] && !lugri_session_shared(s) && lugri_session_owner(s)[0] &&
        strcmp(lugri_session_owner(s), key) != 0)
        return lugri_reply_fail(call->rb, LUGRE_EPERM, "session_id",
                                "%s: session %u belongs to key %.8s... and was not created shared",
                                name, lugri_session_id(s),
                                lugri_session_owner(s)); /* refused: not counted as use */
    lugri_session_count_request(s, lugri_wall_ms());
    call->session = s;
    return LUGRE_OK;
}

/* Checks after the role's; LUGRE_OK with call->session resolved, or the error reply. */
static int s_check(lugri_service *svc, const lugri_dispatch_entry *e, lugri_call *call)
{
    const Lugre__V1__Request *req = call->req;
    if (e->needs == LUGRI_NEEDS_NONE)
        return LUGRE_OK;
    /* every body case is a pointer in one union: read it through any member */
    const char *name = lugri_dispatch_name(req->body_case);
    const char *body = (const char *)(const void *)req->hello;
    if (!body)
        return lugri_reply_fail(call->rb, LUGRE_EPROTO, "body", "%s: empty body", name);
    size_t off;
    if (lugri_dispatch_sid_offset(req->body_case, &off) != 0) /* test_table: never */
        return lugri_reply_fail(call->rb, LUGRE_EINTERNAL, "body", "%s: no session_id", name);
    uint32_t sid;
    memcpy(&sid, body + off, sizeof sid);
    if (sid == 0 && e->needs == LUGRI_NEEDS_SESSION_OPT)
        return LUGRE_OK;
    return lugri_dispatch_resolve(svc, call, name, sid, e->access == LUGRI_ACCESS_OWNER);
}

static int s_pack(lugri_service *svc, lugri_call *call, uint8_t **out, size_t *outlen)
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
    int rc = lugri_codec_pack(&call->rb->reply.base, out, outlen);
    if (rc != LUGRE_OK) {
        /* the error reply is small and lives outside the arena: one more try */
        lugri_reply_fail(call->rb, LUGRE_ENOMEM, NULL, "out of memory building the reply");
        rc = lugri_codec_pack(&call->rb->reply.base, out, outlen);
        if (rc != LUGRE_OK)
            return rc;
    }
    if (call->cache_step && call->session)
        (void)lugri_session_cache_reply(call->session, call->req->client_id, call->req->request_id,
                                        call->cache_expected, *out, *outlen);
    if (call->retry_put)
        (void)lugri_retry_cache_put(svc->retry, &call->retry_key, call->retry_hash, *out, *outlen);
    if (call->retry_put && call->made && call->session)
        (void)lugri_session_keep_made(call->session, &call->retry_key, call->retry_hash, *out,
                                      *outlen);
    return LUGRE_OK;
}

/* A state-changing request of a client with a client_id: a retry is answered with the reply
 * its first attempt got (before the session checks: a retried Destroy finds no session).
 * 1 when answered here (call->raw set, or the error reply), 0 to handle it. */
static int s_retry_lookup(lugri_service *svc, const lugri_caller *who, const uint8_t *in,
                          size_t len, lugri_call *call)
{
    call->retry_key.caller = lugri_retry_hash(who->key, strlen(who->key));
    call->retry_key.client_id = call->req->client_id;
    call->retry_key.request_id = call->req->request_id;
    call->retry_hash = lugri_retry_hash(in, len);
    const uint8_t *bytes;
    size_t n;
    uint64_t latest;
    switch (lugri_retry_cache_get(svc->retry, &call->retry_key, call->retry_hash, &bytes, &n,
                                  &latest)) {
    case LUGRI_RETRY_REPLAY:
        LOG_DEBUG(svc->log, "request %llu of client %016llx is a retry, replaying its reply",
                  (unsigned long long)call->req->request_id,
                  (unsigned long long)call->req->client_id);
        call->raw = bytes;
        call->raw_len = n;
        return 1;
    case LUGRI_RETRY_CONFLICT:
        lugri_reply_fail(call->rb, LUGRE_ESTATE, "request_id",
                         "request_id %llu of client_id %016llx was used for a different request "
                         "(a retry must resend the same bytes; new requests need new ids)",
                         (unsigned long long)call->req->request_id,
                         (unsigned long long)call->req->client_id);
        return 1;
    case LUGRI_RETRY_STALE:
        LOG_INFO(svc->log,
                 "client %016llx: request %llu arrived after its request %llu; not applied",
                 (unsigned long long)call->req->client_id,
                 (unsigned long long)call->req->request_id, (unsigned long long)latest);
        lugri_reply_fail(call->rb, LUGRE_ESTATE, "request_id",
                         "request_id %llu is older than this client's latest request %llu: a "
                         "stale duplicate, not applied (request ids must increase)",
                         (unsigned long long)call->req->request_id, (unsigned long long)latest);
        return 1;
    default:
        call->retry_put = 1; /* whatever the reply, unless it is out of memory */
        return 0;
    }
}

int lugri_dispatch(lugri_service *svc, const uint8_t *in, size_t len, const char *client,
                   uint8_t **out, size_t *outlen)
{
    const lugri_caller who = {
        .quota_key = client ? client : "", .key = "", .role = LUGRI_ROLE_CONTROLLER, .curve = 0};
    return lugri_dispatch_as(svc, in, len, &who, out, outlen);
}

int lugri_dispatch_as(lugri_service *svc, const uint8_t *in, size_t len, const lugri_caller *who,
                      uint8_t **out, size_t *outlen)
{
    *out = NULL;
    *outlen = 0;
    svc->stats.requests++;
    svc->stats.bytes_in += len;
    lugri_reply_buf rb;
    lugri_reply_init(&rb, 0);
    lugri_call call = {.rb = &rb,
                       .arena = &svc->arena,
                       .client = who->quota_key ? who->quota_key : "",
                       .owner = who->curve && who->key ? who->key : "",
                       .networked = who->networked};
    Lugre__V1__Request *req = NULL;
    char err[256];
    const lugri_dispatch_entry *e = NULL;
    int touch = 0;
    int rc = lugri_codec_decode_request(in, len, svc->cfg.max_message_bytes, &req, err, sizeof err);
    if (rc != LUGRE_OK) {
        lugri_reply_fail(&rb, rc, NULL, "%s", err);
    } else {
        call.req = req;
        rb.reply.request_id = req->request_id;
        uint32_t tag = s_unknown_body_field(req);
        if (tag != 0) {
            rc = lugri_reply_fail(&rb, LUGRE_EUNIMPL, "body",
                                  "request case %u is unknown to this server (lugred %s, "
                                  "lugre.v1.%u)",
                                  tag, LUGRI_SERVER_VERSION, LUGRI_WIRE_MINOR);
        } else if (req->body_case == LUGRE__V1__REQUEST__BODY__NOT_SET) {
            rc = lugri_reply_fail(&rb, LUGRE_EINVAL, "body", "request body is not set");
        } else if (!(e = lugri_dispatch_lookup(req->body_case))) {
            rc = lugri_reply_fail(&rb, LUGRE_EUNIMPL, "body", "request case %d is unknown",
                                  (int)req->body_case);
        } else if ((rc = s_check_role(e, who, &call)) != LUGRE_OK) {
            /* refused before anything else */
        } else if (e->mutates && req->client_id && s_retry_lookup(svc, who, in, len, &call)) {
            rc = call.raw ? LUGRE_OK : LUGRE_ESTATE; /* a replay, or CONFLICT / STALE */
        } else if ((rc = s_check(svc, e, &call)) == LUGRE_OK) {
            rc = e->handler(svc, &call);
            touch = e->mutates && call.session; /* even when it failed part way (a Step) */
        }
        if (rc == LUGRE_ENOMEM)
            call.retry_put = 0; /* a retry may find memory */
    }
    if (rc != LUGRE_OK) {
        svc->stats.errors++;
        if (call.session)
            lugri_session_count_error(call.session);
    }
    LOG_DEBUG(svc->log, "request %llu %s session %u: %s%s%s",
              (unsigned long long)rb.reply.request_id,
              e ? lugri_dispatch_name(req->body_case) : "?",
              call.session ? lugri_session_id(call.session) : 0,
              rc == LUGRE_OK ? "ok" : lugre_strerror(rc), rc == LUGRE_OK ? "" : ": ",
              rc == LUGRE_OK ? "" : rb.message);
    int prc = s_pack(svc, &call, out, outlen);
    if (touch) /* after s_pack: a new session's file, written at once, holds its reply */
        lugri_service_touch(svc, call.session);
    lugri_codec_free_request(req);
    lugri_arena_reset(&svc->arena);
    if (prc == LUGRE_OK)
        svc->stats.bytes_out += *outlen;
    return prc;
}
