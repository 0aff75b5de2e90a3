/* client.c: the lugre_client object: one REQ socket, request ids, the Lazy Pirate retry loop
 * and the mapping of the server's errors. The typed requests are in calls.c. */
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <sodium.h>
#include <zmq.h>

#include "client_internal.h"
#include "clock.h"

struct lugre_client {
    void *ctx; /* shared or owned (own_ctx) */
    int own_ctx;
    void *sock; /* REQ, NULL between a timeout and the next attempt */
    char endpoint[256];
    int timeout_ms, retries, connect_timeout_ms;
    int first_timeout_ms, first_retries; /* caps of the first request, 0: none */
    char name[64];
    char server_key[41], public_key[41], secret_key[41];
    int curve;
    uint64_t next_id;
    uint64_t client_id; /* random, never 0: the daemon answers our retries once */
    lugre_client_error err;
    lugre_client_counters counters;
    lugre_limits limits;
    int have_limits;
    lugri_link link;        /* is the daemon there (link.c) */
    int64_t sock_opened_ms; /* when sock was opened: it has tried to connect since */
};

void lugre_client_opts_default(lugre_client_opts *o)
{
    memset(o, 0, sizeof *o);
    o->timeout_ms = 5000;
    o->retries = 3;
}

/* A client_id no other client will draw: 64 random bits (0 means "none" on the wire). */
static uint64_t s_client_id(void)
{
    uint64_t id = 0;
    while (id == 0)
        randombytes_buf(&id, sizeof id);
    return id;
}

static void s_copy(char *dst, size_t len, const char *src)
{
    snprintf(dst, len, "%s", src ? src : "");
}

int lugre_client_new(lugre_client **out, const char *endpoint, const lugre_client_opts *o)
{
    if (!out)
        return LUGRE_EINVAL;
    *out = NULL;
    lugre_client_opts def;
    if (!o) {
        lugre_client_opts_default(&def);
        o = &def;
    }
    if (!endpoint || !*endpoint || strlen(endpoint) >= sizeof((lugre_client *)0)->endpoint)
        return LUGRE_EINVAL;
    if (o->timeout_ms <= 0 || o->retries < 0 || o->connect_timeout_ms < 0 ||
        o->first_timeout_ms < 0 || o->first_retries < 0)
        return LUGRE_EINVAL;
    int keys = (o->server_key != NULL) + (o->public_key != NULL) + (o->secret_key != NULL);
    if (keys != 0 && keys != 3)
        return LUGRE_EINVAL;
    if (keys == 3 &&
        (strlen(o->server_key) != 40 || strlen(o->public_key) != 40 || strlen(o->secret_key) != 40))
        return LUGRE_EINVAL;

    if (sodium_init() < 0) /* randombytes_buf needs it, from any thread */
        return LUGRE_EIO;
    lugre_client *c = calloc(1, sizeof *c);
    if (!c)
        return LUGRE_ENOMEM;
    s_copy(c->endpoint, sizeof c->endpoint, endpoint);
    c->timeout_ms = o->timeout_ms;
    c->retries = o->retries;
    c->connect_timeout_ms = o->connect_timeout_ms ? o->connect_timeout_ms : o->timeout_ms;
    c->first_timeout_ms = o->first_timeout_ms;
    c->first_retries = o->first_retries;
    s_copy(c->name, sizeof c->name, o->name ? o->name : "liblugre-client");
    if (keys == 3) {
        c->curve = 1;
        s_copy(c->server_key, sizeof c->server_key, o->server_key);
        s_copy(c->public_key, sizeof c->public_key, o->public_key);
        s_copy(c->secret_key, sizeof c->secret_key, o->secret_key);
    }
    c->next_id = 1;
    c->client_id = s_client_id();
    if (o->zmq_ctx) {
        c->ctx = o->zmq_ctx;
    } else {
        c->ctx = zmq_ctx_new();
        if (!c->ctx) {
            free(c);
            return LUGRE_EIO;
        }
        c->own_ctx = 1;
    }
    int rc = lugri_client_reopen(c);
    if (rc != LUGRE_OK) {
        lugre_client_destroy(&c);
        return rc;
    }
    c->counters.reconnects = 0;
    *out = c;
    return LUGRE_OK;
}

void lugre_client_destroy(lugre_client **cp)
{
    if (!cp || !*cp)
        return;
    lugre_client *c = *cp;
    if (c->sock) {
        lugri_link_detach(&c->link, c->sock);
        zmq_close(c->sock);
    }
    if (c->own_ctx)
        zmq_ctx_term(c->ctx);
    sodium_memzero(c->secret_key, sizeof c->secret_key); /* not left in freed memory */
    free(c);
    *cp = NULL;
}

const char *lugre_client_endpoint(const lugre_client *c)
{
    return c ? c->endpoint : "";
}

int lugre_client_set_timeout(lugre_client *c, int timeout_ms, int retries)
{
    if (!c || timeout_ms <= 0 || retries < 0)
        return LUGRE_EINVAL;
    c->timeout_ms = timeout_ms;
    c->retries = retries;
    return LUGRE_OK;
}

const lugre_client_error *lugre_client_last_error(const lugre_client *c)
{
    return &c->err;
}

void lugre_client_counters_get(const lugre_client *c, lugre_client_counters *out)
{
    *out = c->counters;
}

uint64_t lugre_client_next_request_id(const lugre_client *c)
{
    return c->next_id;
}

uint64_t lugre_client_id(const lugre_client *c)
{
    return c->client_id;
}

int64_t lugre_client_down_ms(lugre_client *c)
{
    return c ? lugri_link_down_ms(&c->link) : 0;
}

const lugre_limits *lugre_client_limits(const lugre_client *c)
{
    return c->have_limits ? &c->limits : NULL;
}

void lugri_client_set_limits(lugre_client *c, const lugre_limits *l)
{
    c->limits = *l;
    c->have_limits = 1;
}

int lugri_client_fail(lugre_client *c, int code, const char *field, const char *fmt, ...)
{
    c->err.code = code;
    c->err.wire_code = 0;
    c->err.current_step = 0;
    s_copy(c->err.field, sizeof c->err.field, field);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c->err.message, sizeof c->err.message, fmt, ap);
    va_end(ap);
    return code;
}

static void s_ok(lugre_client *c)
{
    memset(&c->err, 0, sizeof c->err);
}

int lugre_err_from_wire(int wire_code)
{
    return lugri_wire_err_from_code(wire_code);
}

/* Opens a fresh REQ socket (closing the old one): the Lazy Pirate "reconnect". */
int lugri_client_reopen(lugre_client *c)
{
    if (c->sock) {
        lugri_link_detach(&c->link, c->sock);
        zmq_close(c->sock);
        c->sock = NULL;
        c->counters.reconnects++;
    }
    void *s = zmq_socket(c->ctx, ZMQ_REQ);
    if (!s)
        return lugri_client_fail(c, LUGRE_EIO, NULL, "zmq_socket: %s", zmq_strerror(errno));
    int linger = 0;
    int ivl = 100;
    int ivl_max = 1000;
    int ok = zmq_setsockopt(s, ZMQ_LINGER, &linger, sizeof linger) == 0 &&
             zmq_setsockopt(s, ZMQ_RECONNECT_IVL, &ivl, sizeof ivl) == 0 &&
             zmq_setsockopt(s, ZMQ_RECONNECT_IVL_MAX, &ivl_max, sizeof ivl_max) == 0 &&
             zmq_setsockopt(s, ZMQ_CONNECT_TIMEOUT, &c->connect_timeout_ms,
                            sizeof c->connect_timeout_ms) == 0 &&
             lugri_link_heartbeats(s) == 0;
    if (ok && c->curve)
        ok = zmq_setsockopt(s, ZMQ_CURVE_SERVERKEY, c->server_key, 40) == 0 &&
             zmq_setsockopt(s, ZMQ_CURVE_PUBLICKEY, c->public_key, 40) == 0 &&
             zmq_setsockopt(s, ZMQ_CURVE_SECRETKEY, c->secret_key, 40) == 0;
    if (ok && lugri_link_attach(&c->link, c->ctx, s) != 0)
        ok = 0;
    if (!ok || zmq_connect(s, c->endpoint) != 0) {
        int e = errno;
        lugri_link_detach(&c->link, s);
        zmq_close(s);
        return lugri_client_fail(c, e == EINVAL || e == EPROTONOSUPPORT ? LUGRE_EINVAL : LUGRE_EIO,
                                 "endpoint", "%s: %s", c->endpoint, zmq_strerror(e));
    }
    c->sock = s;
    c->sock_opened_ms = lugri_now_ms();
    return LUGRE_OK;
}

#define s_now_ms lugri_now_ms

/* A new socket gives a daemon that just came back this long to take its connection, even
 * when the link has been down for longer than LUGRE_CLIENT_DEAD_AFTER_MS. */
#define S_DEAD_GRACE_MS 500

/* What s_wait_reply saw besides a reply (1) or a timeout (0). */
enum { S_LOST = 2, S_DEAD = 3, S_REFUSED = 4 };

/* Waits for the reply to request `id` until deadline. 1: *reply set; 0: timeout; S_LOST: the
 * connection dropped under the request (it cannot be answered: resend it); S_DEAD: the link
 * has been down too long; S_REFUSED: the daemon refused the handshake; <0: error. */
static int s_wait_reply(lugre_client *c, uint64_t id, int64_t deadline, Lugre__V1__Reply **reply)
{
    for (;;) {
        int was_up = c->link.up;
        int64_t down = lugri_link_down_ms(&c->link);
        if (c->link.handshake_error)
            return S_REFUSED;
        if (was_up && !c->link.up)
            return S_LOST;
        if (down >= LUGRE_CLIENT_DEAD_AFTER_MS && s_now_ms() - c->sock_opened_ms >= S_DEAD_GRACE_MS)
            return S_DEAD;
        int64_t left = deadline - s_now_ms();
        if (left < 0)
            left = 0;
        if (down && left > 100)
            left = 100; /* judge the absence again soon */
        zmq_pollitem_t item[2] = {{.socket = c->sock, .events = ZMQ_POLLIN},
                                  {.socket = lugri_link_socket(&c->link), .events = ZMQ_POLLIN}};
        int n = zmq_poll(item, item[1].socket ? 2 : 1, (long)left);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            return lugri_client_fail(c, LUGRE_EIO, NULL, "zmq_poll: %s", zmq_strerror(errno));
        }
        if (!(item[0].revents & ZMQ_POLLIN)) {
            if (s_now_ms() < deadline)
                continue; /* a monitor event, or a look at the absence */
            return 0;
        }
        zmq_msg_t msg;
        zmq_msg_init(&msg);
        if (zmq_msg_recv(&msg, c->sock, ZMQ_DONTWAIT) < 0) {
            int e = errno;
            zmq_msg_close(&msg);
            if (e == EAGAIN || e == EINTR)
                continue;
            return lugri_client_fail(c, LUGRE_EIO, NULL, "zmq_msg_recv: %s", zmq_strerror(e));
        }
        Lugre__V1__Reply *r =
            lugre__v1__reply__unpack(NULL, zmq_msg_size(&msg), zmq_msg_data(&msg));
        int more = zmq_msg_more(&msg);
        zmq_msg_close(&msg);
        if (!r || more) {
            if (r)
                lugre__v1__reply__free_unpacked(r, NULL);
            /* The REQ socket is now out of step with the peer; start a fresh one. */
            lugri_client_reopen(c);
            return lugri_client_fail(c, LUGRE_EPROTO, NULL, "reply from %s does not decode",
                                     c->endpoint);
        }
        if (r->request_id != id) {
            /* A stale reply cannot reach a REQ socket; a peer that sends one is confused.
             * Treat it like a lost reply: the retry resends the same id. */
            lugre__v1__reply__free_unpacked(r, NULL);
            return 0;
        }
        *reply = r;
        return 1;
    }
}

/* The daemon refused the ZMTP handshake: say what it wants instead of waiting for a reply
 * that cannot come. */
static int s_refused(lugre_client *c)
{
    int e = c->link.handshake_error;
    c->link.handshake_error = 0;
    lugri_client_reopen(c);
    if (e == -1)
        return lugri_client_fail(c, LUGRE_EAUTH, NULL,
                                 "lugred at %s refused this client's CURVE key", c->endpoint);
    if (e == ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH && c->curve)
        return lugri_client_fail(c, LUGRE_EAUTH, NULL,
                                 "lugred at %s does not use CURVE: connect without keys",
                                 c->endpoint);
    if (e == ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH)
        return lugri_client_fail(c, LUGRE_EAUTH, NULL,
                                 "lugred at %s wants CURVE keys (--server-key and --key, or "
                                 "LUGRE_SERVER_KEY and LUGRE_KEY)",
                                 c->endpoint);
    return lugri_client_fail(c, LUGRE_EPROTO, NULL,
                             "lugred at %s: the ZMTP handshake failed (0x%x)", c->endpoint,
                             (unsigned)e);
}

/* No reply, and every handshake was cut short by the daemon: it is there, but will not take
 * this client as it is. */
static int s_cut_short(lugre_client *c)
{
    c->counters.timeouts++;
    c->link.handshake_closed = 0;
    lugri_client_reopen(c);
    if (c->curve)
        return lugri_client_fail(c, LUGRE_EAUTH, NULL,
                                 "lugred at %s closed every connection during the handshake: "
                                 "it does not accept this client's key, or the server key is "
                                 "not its own",
                                 c->endpoint);
    return lugri_client_fail(c, LUGRE_EAUTH, NULL,
                             "lugred at %s closed every connection during the handshake: it "
                             "may want CURVE keys (--server-key and --key, or LUGRE_SERVER_KEY "
                             "and LUGRE_KEY), or take no more connections",
                             c->endpoint);
}

/* Numbers req (request and client id) and packs it into a malloc'd *buf; refuses one above
 * the daemon's limit. */
static int s_pack(lugre_client *c, Lugre__V1__Request *req, uint8_t **buf, size_t *len)
{
    req->request_id = c->next_id++;
    req->client_id = c->client_id;
    *len = lugre__v1__request__get_packed_size(req);
    if (c->have_limits && c->limits.max_message_bytes && *len > c->limits.max_message_bytes)
        return lugri_client_fail(c, LUGRE_ELIMIT, NULL,
                                 "request of %zu bytes exceeds the server's limit of %u", *len,
                                 c->limits.max_message_bytes);
    if (!(*buf = malloc(*len ? *len : 1)))
        return lugri_client_fail(c, LUGRE_ENOMEM, NULL, "out of memory");
    lugre__v1__request__pack(req, *buf);
    return LUGRE_OK;
}

/* The first request fails fast when nothing answers; the later ones wait as asked. */
static void s_patience(lugre_client *c, int *timeout_ms, int *retries)
{
    *timeout_ms = c->timeout_ms, *retries = c->retries;
    if (c->counters.requests == 0) {
        if (c->first_timeout_ms && c->first_timeout_ms < *timeout_ms)
            *timeout_ms = c->first_timeout_ms;
        if (c->first_retries && c->first_retries < *retries)
            *retries = c->first_retries;
    }
    c->counters.requests++;
}

/* Sends buf up to retries + 1 times (Lazy Pirate): s_wait_reply's outcome of the last try. */
static int s_attempts(lugre_client *c, uint64_t id, const uint8_t *buf, size_t len, int timeout_ms,
                      int retries, Lugre__V1__Reply **reply)
{
    int rc = 0;
    for (int attempt = 0; attempt <= retries; attempt++) {
        if (attempt > 0)
            c->counters.retries++;
        if (attempt > 0 || !c->sock) {
            rc = lugri_client_reopen(c);
            if (rc != LUGRE_OK)
                return rc;
        }
        c->counters.attempts++;
        int64_t deadline = (lugri_mono_ns() / 1000000) + timeout_ms;
        if (zmq_send(c->sock, buf, len, ZMQ_DONTWAIT) < 0) {
            if (errno == EAGAIN || errno == EINTR) {
                rc = 0; /* could not even queue it: counts as a lost attempt */
                while ((lugri_mono_ns() / 1000000) < deadline)
                    zmq_poll(NULL, 0, (long)(deadline - (lugri_mono_ns() / 1000000)));
                continue;
            }
            return lugri_client_fail(c, LUGRE_EIO, NULL, "zmq_send: %s", zmq_strerror(errno));
        }
        rc = s_wait_reply(c, id, deadline, reply);
        if (rc == S_LOST) {
            rc = 0;
            continue; /* resent at once on a new connection: the daemon answers it once */
        }
        if (rc != 0)
            return rc;
    }
    return rc;
}

/* No reply came (rc: 0, S_DEAD, S_REFUSED): say why. */
static int s_no_reply(lugre_client *c, int rc, int timeout_ms, int retries)
{
    if (rc == S_REFUSED)
        return s_refused(c);
    /* cut short before the link was ever up: the daemon will not take this client; once it was
     * up, handshakes that die are a daemon going away (killed while one was under way) */
    if (rc == 0 && !c->link.up && c->link.handshake_closed > 0 && !c->link.ever_up)
        return s_cut_short(c);
    c->counters.timeouts++;
    /* Leave no request outstanding on the socket. */
    lugri_client_reopen(c);
    if (rc == S_DEAD || (c->link.ever_up && !c->link.up))
        return lugri_client_fail(c, LUGRE_ETIMEOUT, NULL, LUGRE_STOPPED_ANSWERING, c->endpoint);
    return lugri_client_fail(c, LUGRE_ETIMEOUT, NULL,
                             "no reply from %s after %d attempt%s of %d ms", c->endpoint,
                             retries + 1, retries ? "s" : "", timeout_ms);
}

int lugre_client_call(lugre_client *c, Lugre__V1__Request *req, Lugre__V1__Reply **reply)
{
    if (!c || !req || !reply)
        return LUGRE_EINVAL;
    *reply = NULL;
    s_ok(c);
    uint8_t *buf = NULL;
    size_t len = 0;
    int rc = s_pack(c, req, &buf, &len);
    if (rc != LUGRE_OK)
        return rc;
    int timeout_ms, retries;
    s_patience(c, &timeout_ms, &retries);
    rc = s_attempts(c, req->request_id, buf, len, timeout_ms, retries, reply);
    free(buf);
    if (rc < 0)
        return rc;
    if (rc != 1)
        return s_no_reply(c, rc, timeout_ms, retries);
    const Lugre__V1__Reply *r = *reply;
    if (r->error && r->error->code != LUGRE__V1__ERROR_CODE__OK)
        return lugri_wire_error_from_msg(r->error, &c->err);
    if ((int)r->body_case != (int)req->body_case)
        return lugri_client_fail(c, LUGRE_EPROTO, NULL, "reply body %d does not answer request %d",
                                 (int)r->body_case, (int)req->body_case);
    return LUGRE_OK;
}

void lugre_client_reply_free(Lugre__V1__Reply **reply)
{
    if (!reply || !*reply)
        return;
    lugre__v1__reply__free_unpacked(*reply, NULL);
    *reply = NULL;
}

void *lugri_client_zmq_ctx(const lugre_client *c)
{
    return c->ctx;
}

const char *lugri_client_name(const lugre_client *c)
{
    return c->name;
}

int lugri_client_curve_keys(const lugre_client *c, const char **server_key, const char **public_key,
                            const char **secret_key)
{
    int on = c && c->curve;
    *server_key = on ? c->server_key : NULL;
    *public_key = on ? c->public_key : NULL;
    *secret_key = on ? c->secret_key : NULL;
    return on;
}
