/* bridge_ws.c: the WebSocket side: one libwebsockets service loop on the --listen port that
 * speaks the Foxglove WebSocket protocol under both of its subprotocol names and serves the
 * page over HTTP on the same port. Events from the hub arrive through lws_cancel_service();
 * every connection has its own queue of frames, written as the socket takes them. A client
 * too slow to take its frames loses the excess (counted, and told in a status message), never
 * the others' data. A new subscription asks the lugred side for the session's ring and
 * holds the live samples back until it came (they are in it): the backfill, then live. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <libwebsockets.h>

#include "bridge_internal.h"
#include "clock.h"
#include "fd_limit.h"

#define S_MAX_CHANNELS    1024
#define S_MAX_QUEUE       50000 /* frames waiting per connection, then drops */
#define S_WRITES_PER_TURN 512
/* Floods: connections served at once (HTTP and WebSocket), the descriptors libwebsockets
 * keeps for itself (the listener, its wake-up pipe) and the time a connection has to send
 * its request headers (libwebsockets' timeout_secs and timeout_secs_ah_idle). */
#define BRIDGE_MAX_CONNECTIONS  1024
#define BRIDGE_LWS_OWN_FDS      4
#define BRIDGE_HEADER_TIMEOUT_S 5
#define S_RX_MAX                65536 /* largest client text message */
#define S_DRAIN                 1024
#define S_BACKFILL_WAIT_S       10.0 /* a backfill not come by then: live from there on */

typedef struct s_frame {
    struct s_frame *next;
    size_t len;
    int binary;
    unsigned char buf[]; /* LWS_PRE + len */
} s_frame;

typedef struct s_conn {
    struct lws *wsi;
    struct s_conn *next;
    s_frame *head, *tail;
    size_t queued;
    bridge_subs subs;
    uint64_t dropped, dropped_told;
    double last_drop_note;
    char *rx;
    size_t rx_len;
} s_conn;

typedef struct s_channel {
    uint32_t id;
    char topic[HUB_DATA_MAX + 1];
} s_channel;

struct bridge_ws {
    bridge_opts o;
    bridge_hub *hub, *reqs;
    uint32_t next_req;
    double min_dt; /* simulated seconds between samples, from --max-rate (0: all) */
    struct lws_context *ctx;
    int port;
    s_conn *conns;
    s_channel ch[S_MAX_CHANNELS];
    size_t n_ch;
    char session_id[32];
    char name[64];
    hub_event drain[S_DRAIN];
    bridge_ws_stats st;
};

/* Queues a frame (copied); drops it when the connection's queue is full. */
static int s_queue(bridge_ws *w, s_conn *c, const void *p, size_t len, int binary)
{
    if (c->queued >= S_MAX_QUEUE) {
        c->dropped++;
        w->st.frames_dropped++;
        return -1;
    }
    s_frame *f = malloc(sizeof *f + LWS_PRE + len);
    if (!f) {
        c->dropped++;
        w->st.frames_dropped++;
        return -1;
    }
    f->next = NULL;
    f->len = len;
    f->binary = binary;
    memcpy(f->buf + LWS_PRE, p, len);
    if (c->tail)
        c->tail->next = f;
    else
        c->head = f;
    c->tail = f;
    c->queued++;
    return 0;
}

/* Queues a malloc'd JSON text and frees it. */
static void s_queue_text(bridge_ws *w, s_conn *c, char *text)
{
    if (!text)
        return;
    s_queue(w, c, text, strlen(text), 0);
    free(text);
}

static void s_free_queue(s_conn *c)
{
    for (s_frame *f = c->head, *n; f; f = n) {
        n = f->next;
        free(f);
    }
    c->head = c->tail = NULL;
    c->queued = 0;
    free(c->rx);
    c->rx = NULL;
}

static s_channel *s_channel_find(bridge_ws *w, uint32_t id)
{
    for (size_t i = 0; i < w->n_ch; i++)
        if (w->ch[i].id == id)
            return &w->ch[i];
    return NULL;
}

/* ---- client operations ----------------------------------------------------------------- */

/* Asks the lugred side for the ring of sub's session (with --backfill); live samples for sub
 * wait until it came. A connection has BRIDGE_MAX_PENDING backfills under way at most: one
 * that subscribes faster gets the live samples only (and is told), so no client keeps lugred
 * and the hub busy with reads for it. */
static void s_backfill_ask(bridge_ws *w, s_conn *c, bridge_sub *sub)
{
    if (!w->o.backfill)
        return;
    size_t pending = bridge_subs_pending(&c->subs);
    if (++w->next_req == 0)
        w->next_req = 1;
    hub_event e = {.kind = HUB_BACKFILL_REQ, .channel = sub->channel, .req = w->next_req};
    if (pending < BRIDGE_MAX_PENDING && bridge_hub_push(w->reqs, &e) == 0) {
        sub->req = w->next_req;
        sub->since = lugri_mono_s();
        return;
    }
    char msg[128];
    snprintf(msg, sizeof msg, "channel %u: no recent trace (too many at once); live samples",
             (unsigned)sub->channel);
    s_queue_text(w, c, fox_status(1, msg));
}

/* The subscription that waits for backfill req, or NULL (closed, unsubscribed, given up). */
static bridge_sub *s_backfill_sub(bridge_ws *w, uint32_t req, s_conn **conn)
{
    for (s_conn *c = w->conns; c; c = c->next) {
        bridge_sub *b = bridge_subs_by_req(&c->subs, req);
        if (b) {
            *conn = c;
            return b;
        }
    }
    return NULL;
}

/* Backfills not come in S_BACKFILL_WAIT_S (the request or its end was dropped on a full hub):
 * the subscription goes live, and its client is told. */
static void s_backfill_give_up(bridge_ws *w, double now)
{
    for (s_conn *c = w->conns; c; c = c->next)
        for (size_t k = 0; k < c->subs.n; k++) {
            bridge_sub *b = &c->subs.v[k];
            if (b->req && now - b->since >= S_BACKFILL_WAIT_S) {
                char msg[128];
                snprintf(msg, sizeof msg,
                         "channel %u: its recent trace did not come; live samples from here",
                         (unsigned)b->channel);
                b->req = 0;
                s_queue_text(w, c, fox_status(1, msg));
            }
        }
}

static void s_subscribe(bridge_ws *w, s_conn *c, const fox_op *op)
{
    for (size_t i = 0; i < op->n; i++) {
        const fox_sub *s = &op->subs[i];
        char msg[160];
        if (bridge_subs_find(&c->subs, s->id)) {
            snprintf(msg, sizeof msg, "subscription id %u is already in use", (unsigned)s->id);
        } else if (!s_channel_find(w, s->channel)) {
            snprintf(msg, sizeof msg, "no channel %u (advertised channels only)",
                     (unsigned)s->channel);
        } else if (c->subs.n == BRIDGE_MAX_SUBS) {
            snprintf(msg, sizeof msg, "at most %d subscriptions per connection", BRIDGE_MAX_SUBS);
        } else {
            s_backfill_ask(w, c, bridge_subs_add(&c->subs, s->id, s->channel));
            continue;
        }
        s_queue_text(w, c, fox_status(2, msg));
    }
}

static void s_unsubscribe(s_conn *c, const fox_op *op)
{
    for (size_t i = 0; i < op->n; i++)
        bridge_subs_remove(&c->subs, op->subs[i].id);
}

static void s_handle_text(bridge_ws *w, s_conn *c, const char *text, size_t len)
{
    fox_op op;
    fox_parse(text, len, &op);
    if (op.kind == FOX_SUBSCRIBE || (op.kind == FOX_BAD && op.n && !strcmp(op.name, "subscribe")))
        s_subscribe(w, c, &op);
    else if (op.kind == FOX_UNSUBSCRIBE)
        s_unsubscribe(c, &op);
    if (op.kind == FOX_BAD) {
        s_queue_text(w, c, fox_status(2, op.err));
    } else if (op.kind == FOX_IGNORED) {
        char msg[96];
        snprintf(msg, sizeof msg, "op \"%.40s\" is not supported by this server", op.name);
        s_queue_text(w, c, fox_status(1, msg));
    }
}

/* ---- hub events -------------------------------------------------------------------------- */

/* A sample of a backfill to the subscription that waits for it, or its end: live from then. */
static void s_backfill_in(bridge_ws *w, const hub_event *e)
{
    s_conn *c;
    bridge_sub *sub = s_backfill_sub(w, e->req, &c);
    if (!sub)
        return;
    if (e->kind == HUB_BACKFILL_END) {
        sub->req = 0;
        if (e->level) { /* the lugred side skipped it: its hub had no room */
            char msg[128];
            snprintf(msg, sizeof msg,
                     "channel %u: no recent trace (the bridge is busy); live "
                     "samples",
                     (unsigned)sub->channel);
            s_queue_text(w, c, fox_status(1, msg));
        }
        return;
    }
    bridge_sub_backfilled(sub, e->ns, w->min_dt);
    uint8_t frame[FOX_MESSAGE_HEADER + HUB_DATA_MAX];
    size_t n = fox_message_data(frame, sub->id, e->ns, e->data, e->len);
    if (s_queue(w, c, frame, n, 1) == 0)
        w->st.messages_sent++;
}

static void s_fan_out(bridge_ws *w, const hub_event *e)
{
    uint8_t frame[FOX_MESSAGE_HEADER + HUB_DATA_MAX];
    switch (e->kind) {
    case HUB_ADVERTISE: {
        if (s_channel_find(w, e->channel) || w->n_ch == S_MAX_CHANNELS)
            return;
        s_channel *ch = &w->ch[w->n_ch++];
        ch->id = e->channel;
        memcpy(ch->topic, e->data, e->len);
        ch->topic[e->len] = '\0';
        for (s_conn *c = w->conns; c; c = c->next)
            s_queue_text(w, c, fox_advertise(ch->id, ch->topic));
        break;
    }
    case HUB_UNADVERTISE: {
        s_channel *ch = s_channel_find(w, e->channel);
        if (!ch)
            return;
        *ch = w->ch[--w->n_ch];
        for (s_conn *c = w->conns; c; c = c->next) {
            bridge_subs_drop_channel(&c->subs, e->channel);
            s_queue_text(w, c, fox_unadvertise(e->channel));
        }
        break;
    }
    case HUB_MESSAGE: /* not to a subscription waiting for its backfill: it holds them */
        for (s_conn *c = w->conns; c; c = c->next)
            for (size_t k = 0; k < c->subs.n; k++)
                if (c->subs.v[k].channel == e->channel &&
                    bridge_sub_live(&c->subs.v[k], e->ns, w->min_dt)) {
                    size_t n = fox_message_data(frame, c->subs.v[k].id, e->ns, e->data, e->len);
                    if (s_queue(w, c, frame, n, 1) == 0)
                        w->st.messages_sent++;
                }
        break;
    case HUB_BACKFILL:
    case HUB_BACKFILL_END:
        s_backfill_in(w, e);
        break;
    case HUB_TIME: {
        size_t n = fox_time(frame, e->ns);
        for (s_conn *c = w->conns; c; c = c->next)
            s_queue(w, c, frame, n, 1);
        break;
    }
    case HUB_STATUS: {
        char text[HUB_DATA_MAX + 1];
        memcpy(text, e->data, e->len);
        text[e->len] = '\0';
        for (s_conn *c = w->conns; c; c = c->next)
            s_queue_text(w, c, fox_status(e->level, text));
        break;
    }
    default:
        break;
    }
}

/* Tells a client once a second how many of its frames it was too slow to take. */
static void s_drop_notes(bridge_ws *w, double now)
{
    for (s_conn *c = w->conns; c; c = c->next)
        if (c->dropped != c->dropped_told && now - c->last_drop_note >= 1.0) {
            char msg[160];
            snprintf(msg, sizeof msg,
                     "%llu messages dropped: this client read them slower than they came",
                     (unsigned long long)(c->dropped - c->dropped_told));
            c->dropped_told = c->dropped;
            c->last_drop_note = now;
            s_queue_text(w, c, fox_status(1, msg));
        }
}

static void s_drain(bridge_ws *w)
{
    size_t n;
    while ((n = bridge_hub_drain(w->hub, w->drain, S_DRAIN)) > 0)
        for (size_t i = 0; i < n; i++)
            s_fan_out(w, &w->drain[i]);
    s_drop_notes(w, lugri_mono_s());
    s_backfill_give_up(w, lugri_mono_s());
    for (s_conn *c = w->conns; c; c = c->next)
        if (c->head)
            lws_callback_on_writable(c->wsi);
}

/* ---- libwebsockets callbacks ------------------------------------------------------------- */

static void s_write_some(s_conn *c)
{
    for (int i = 0; i < S_WRITES_PER_TURN && c->head && !lws_send_pipe_choked(c->wsi); i++) {
        s_frame *f = c->head;
        int n = lws_write(c->wsi, f->buf + LWS_PRE, f->len,
                          f->binary ? LWS_WRITE_BINARY : LWS_WRITE_TEXT);
        if (n < 0)
            return;
        c->head = f->next;
        if (!c->head)
            c->tail = NULL;
        c->queued--;
        free(f);
    }
    if (c->head)
        lws_callback_on_writable(c->wsi);
}

static int s_fox_cb(struct lws *wsi, enum lws_callback_reasons reason, void *user, void *in,
                    size_t len)
{
    bridge_ws *w = lws_context_user(lws_get_context(wsi));
    s_conn *c = user;
    switch (reason) {
    case LWS_CALLBACK_ESTABLISHED:
        memset(c, 0, sizeof *c);
        c->wsi = wsi;
        c->next = w->conns;
        w->conns = c;
        w->st.connections++;
        s_queue_text(w, c, fox_server_info(w->name, w->o.server, w->session_id));
        for (size_t i = 0; i < w->n_ch; i++)
            s_queue_text(w, c, fox_advertise(w->ch[i].id, w->ch[i].topic));
        lws_callback_on_writable(wsi);
        break;
    case LWS_CALLBACK_RECEIVE:
        if (lws_frame_is_binary(wsi)) {
            if (lws_is_final_fragment(wsi))
                s_queue_text(w, c, fox_status(1, "client binary messages are not supported"));
            break;
        }
        if (lws_is_first_fragment(wsi))
            c->rx_len = 0;
        if (!c->rx && !(c->rx = malloc(S_RX_MAX)))
            return -1;
        if (c->rx_len + len > S_RX_MAX) {
            s_queue_text(w, c, fox_status(2, "message too long"));
            c->rx_len = S_RX_MAX + 1;
        } else if (c->rx_len <= S_RX_MAX) {
            memcpy(c->rx + c->rx_len, in, len);
            c->rx_len += len;
        }
        if (lws_is_final_fragment(wsi) && !lws_remaining_packet_payload(wsi)) {
            if (c->rx_len <= S_RX_MAX)
                s_handle_text(w, c, c->rx, c->rx_len);
            c->rx_len = 0;
        }
        if (c->head)
            lws_callback_on_writable(wsi);
        break;
    case LWS_CALLBACK_SERVER_WRITEABLE:
        s_write_some(c);
        break;
    case LWS_CALLBACK_CLOSED:
        for (s_conn **p = &w->conns; *p; p = &(*p)->next)
            if (*p == c) {
                *p = c->next;
                break;
            }
        s_free_queue(c);
        break;
    default:
        break;
    }
    return 0;
}

static int s_http_cb(struct lws *wsi, enum lws_callback_reasons reason, void *user, void *in,
                     size_t len)
{
    bridge_ws *w = lws_context_user(lws_get_context(wsi));
    switch (reason) {
    case LWS_CALLBACK_HTTP:
        return bridge_http_serve(wsi, w->o.web_root, in);
    case LWS_CALLBACK_HTTP_FILE_COMPLETION:
        return lws_http_transaction_completed(wsi) ? -1 : 0;
    case LWS_CALLBACK_EVENT_WAIT_CANCELLED: /* lws_cancel_service(): the hub has events */
        s_drain(w);
        return 0;
    default:
        return lws_callback_http_dummy(wsi, reason, user, in, len);
    }
}

static const struct lws_protocols s_protocols[] = {
    {"http", s_http_cb, 0, 0, 0, NULL, 0},
    {"foxglove.websocket.v1", s_fox_cb, sizeof(s_conn), 4096, 0, NULL, 0},
    {"foxglove.sdk.v1", s_fox_cb, sizeof(s_conn), 4096, 0, NULL, 0},
    {NULL, NULL, 0, 0, 0, NULL, 0}};

bridge_ws *bridge_ws_new(const bridge_opts *o, bridge_hub *hub, bridge_hub *reqs, char *err,
                         size_t errlen)
{
    char host[256];
    int port;
    if (bridge_parse_listen(o->listen, host, sizeof host, &port) != 0) {
        snprintf(err, errlen, "--listen %s: not HOST:PORT", o->listen);
        return NULL;
    }
    /* as many descriptors as allowed (a flood needs far more connections than the limit of
     * BRIDGE_MAX_CONNECTIONS to reach it); before the context, which sizes its table by it */
    unsigned long long fd_before, fd_now;
    int fd_err = fd_limit_raise(&fd_before, &fd_now);
    if (fd_err)
        fprintf(stderr, "lugre bridge: descriptor limit %llu: raising it failed: %s\n", fd_now,
                strerror(fd_err));
    else
        fprintf(stderr, "lugre bridge: descriptor limit %llu%s, %d connections at once\n", fd_now,
                fd_now > fd_before ? " (raised to the hard limit)" : "", BRIDGE_MAX_CONNECTIONS);
    bridge_ws *w = calloc(1, sizeof *w);
    if (!w) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    w->o = *o;
    w->hub = hub;
    w->reqs = reqs;
    w->min_dt = o->max_rate > 0 ? 1.0 / o->max_rate : 0;
    snprintf(w->name, sizeof w->name, "lugre bridge %s", LUGRE_VERSION);
    snprintf(w->session_id, sizeof w->session_id, "%lld", (long long)time(NULL));
    lws_set_log_level(LLL_ERR | LLL_WARN, NULL);
    struct lws_context_creation_info info;
    memset(&info, 0, sizeof info);
    info.port = port;
    info.iface = strcmp(host, "localhost") == 0 ? "127.0.0.1" : host;
    info.protocols = s_protocols;
    info.user = w;
    info.gid = -1;
    info.uid = -1;
    if (!strchr(info.iface, ':'))
        info.options |= LWS_SERVER_OPTION_DISABLE_IPV6;
    /* floods (docs/security.md): connections past the limit are accepted and closed at once,
     * and one that has not sent its request headers in time is closed */
    info.fd_limit_per_thread = BRIDGE_MAX_CONNECTIONS + BRIDGE_LWS_OWN_FDS;
    info.timeout_secs = BRIDGE_HEADER_TIMEOUT_S;
    info.timeout_secs_ah_idle = BRIDGE_HEADER_TIMEOUT_S;
    if (o->tls_cert) {
        info.options |= LWS_SERVER_OPTION_DO_SSL_GLOBAL_INIT;
        info.ssl_cert_filepath = o->tls_cert;
        info.ssl_private_key_filepath = o->tls_key;
    }
    w->ctx = lws_create_context(&info);
    if (!w->ctx) {
        snprintf(err, errlen, "--listen %s: cannot listen there (in use, or %s)", o->listen,
                 o->tls_cert ? "the TLS certificate or key does not load" : "not an address here");
        free(w);
        return NULL;
    }
    w->port = port;
    struct lws_vhost *vh = lws_get_vhost_by_name(w->ctx, "default");
    if (vh && lws_get_vhost_listen_port(vh) > 0)
        w->port = lws_get_vhost_listen_port(vh);
    return w;
}

int bridge_ws_port(const bridge_ws *self)
{
    return self->port;
}

void bridge_ws_wake(void *self)
{
    bridge_ws *w = self;
    lws_cancel_service(w->ctx);
}

void bridge_ws_run(bridge_ws *self, volatile sig_atomic_t *stop)
{
    while (!*stop)
        if (lws_service(self->ctx, 0) < 0)
            break;
}

void bridge_ws_stats_get(const bridge_ws *self, bridge_ws_stats *out)
{
    *out = self->st;
}

void bridge_ws_destroy(bridge_ws **self_p)
{
    if (!self_p || !*self_p)
        return;
    bridge_ws *w = *self_p;
    lws_context_destroy(w->ctx); /* closes the connections: CLOSED frees their queues */
    free(w);
    *self_p = NULL;
}
