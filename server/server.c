/* server.c: the poll loop. One thread owns both sockets: ROUTER for requests (REQ clients;
 * DEALER clients too), PUB for the trace stream. Each turn handles the requests that are
 * waiting (at most a few dozen, so timers are never starved), then the timer work: real-time
 * sessions that are due, then Runs in short slices (run_slice_ms in all), which end the turn
 * early when a request waits (service.h, docs/scheduling.md), and sleeps in zmq_poll until
 * the next request
 * or timer, never longer than 100 ms so a stop is noticed promptly (with --spin-us the timer
 * wakes it that much before a real-time deadline and it busy-waits the rest, polling the
 * sockets without blocking, so a request in that window is answered). With CURVE the same loop
 * answers the ZAP requests of both sockets' handshakes first (security.c), and rereads the
 * allowlist when lugre_server_reload_keys() (SIGHUP) asked for it. Socket monitors read in
 * this loop count the connections and log failed handshakes and accepts (handshake_log.c);
 * --handshake-timeout and --heartbeat close the peers that hold a socket without using it.
 *
 * Frames: a REQ request arrives as [routing id][empty][Request]; a DEALER may omit the empty
 * delimiter. Anything else (no request frame, several) gets an INVALID_ARGUMENT reply on the
 * same envelope. ZMQ_MAXMSGSIZE is set to twice max_message_bytes: a request above the limit
 * but below that still gets a typed RESOURCE_EXHAUSTED reply; a larger one makes libzmq drop
 * the connection before the daemon reads it (no reply is possible then). */
#include <errno.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <sodium.h>
#include <zmq.h>

#include "clock.h"
#include "codec.h"
#include "config.h"
#include "dispatch.h"
#include "fault.h"
#include "handshake_log.h"
#include "log.h"
#include "lugre/server.h"
#include "rt_priority.h"
#include "security.h"
#include "service.h"
#include "stream.h"

#define MAX_PARTS    8    /* frames kept of one message; more are drained and counted */
#define MAX_PER_TURN 64   /* requests handled per loop turn before timers run */
#define MAX_WAIT_MS  100  /* longest sleep in zmq_poll: bounds the reaction to a stop */
#define LINGER_MS    1000 /* how long close waits for replies still queued */
/* connections the kernel holds for accept (libzmq's default: 100): a burst of a flood then
 * does not fill the queue and make a new client's connect wait for a SYN retry (1 s, 3 s) */
#define LISTEN_BACKLOG 1024

struct lugre_server {
    lugre_server_config cfg;
    lugri_log log;
    void *ctx;
    int own_ctx;
    void *router, *pub;
    char rpc_ep[256], pub_ep[256];
    char rpc_extra_ep[256]; /* rpc_extra_endpoint as bound; "": none */
    lugri_service *svc;
    lugri_security *sec; /* CURVE's, or without CURVE the PUB socket's ZAP handler alone (NULL
                            when another handler holds the context's ZAP endpoint) */
    atomic_int stop;     /* set by lugre_server_stop(), from any thread or a signal */
    atomic_int reload;   /* set by lugre_server_reload_keys() (SIGHUP) */
    int next_wait;       /* what the timers asked for after the last turn */
    lugri_fault *fault;  /* test-only fault injection (fault.h); NULL: replies go at once */
    /* the listening sockets' monitor: connections counted, failed handshakes logged */
    lugri_handshake_log *hlog;
    /* the real-time deadlines: a timerfd armed at the earliest one wakes zmq_poll with
     * sub-millisecond resolution (-1 when the kernel refused one: whole ms then) */
    int tfd;
    int64_t armed_ns; /* what tfd is armed at, -1: disarmed */
};

static void s_free(void *data, void *hint)
{
    (void)hint;
    free(data);
}

/* ---- sending ---------------------------------------------------------------------------- */

static void s_send_now(lugre_server *s, const void *id, size_t id_len, int delim, uint8_t *data,
                       size_t len)
{
    zmq_msg_t m;
    if (zmq_send(s->router, id, id_len, ZMQ_SNDMORE) < 0 ||
        (delim && zmq_send(s->router, "", 0, ZMQ_SNDMORE) < 0)) {
        free(data);
        return;
    }
    if (zmq_msg_init_data(&m, data, len, s_free, NULL) != 0) {
        free(data);
        zmq_send(s->router, "", 0, 0); /* close the multipart message */
        return;
    }
    if (zmq_msg_send(&m, s->router, 0) < 0)
        zmq_msg_close(&m); /* peer gone: ROUTER drops it; this frees data */
}

/* The send of fault.h's callbacks. */
static void s_send_cb(void *ud, const void *id, size_t id_len, int delim, uint8_t *data, size_t len)
{
    s_send_now(ud, id, id_len, delim, data, len);
}

/* Sends a reply, through the test-only faults when they are on. Takes data. */
static void s_reply(lugre_server *s, const void *id, size_t id_len, int delim, uint8_t *data,
                    size_t len)
{
    if (s->fault)
        lugri_fault_reply(s->fault, id, id_len, delim, data, len, s_send_cb, s);
    else
        s_send_now(s, id, id_len, delim, data, len);
}

static void s_flush_held(lugre_server *s)
{
    if (s->fault)
        (void)lugri_fault_flush(s->fault, 1, MAX_WAIT_MS, s_send_cb, s);
}

int lugri_server_set_faults(lugre_server *s, const lugri_fault_config *c)
{
    s_flush_held(s);
    lugri_fault_destroy(&s->fault);
    return lugri_fault_new(&s->fault, c, &s->log);
}

/* ---- the PUB sink ----------------------------------------------------------------------- */

static int s_publish(void *ud, const void *topic, size_t topic_len, const void *data, size_t len)
{
    lugre_server *s = ud;
    /* never blocks: at the high-water mark PUB drops, and subscribers see the gap */
    if (zmq_send(s->pub, topic, topic_len, ZMQ_SNDMORE | ZMQ_DONTWAIT) < 0)
        return LUGRE_EIO;
    if (zmq_send(s->pub, data, len, ZMQ_DONTWAIT) < 0)
        return LUGRE_EIO;
    return LUGRE_OK;
}

/* ---- receiving -------------------------------------------------------------------------- */

/* The timer work's question between batch slices (service.h: requests before batch work):
 * does a request or a CURVE handshake wait? ZMQ_EVENTS takes in what libzmq's I/O threads
 * delivered, without blocking. */
static int s_pending(void *ud)
{
    lugre_server *s = ud;
    int ev = 0;
    size_t len = sizeof ev;
    if (zmq_getsockopt(s->router, ZMQ_EVENTS, &ev, &len) == 0 && (ev & ZMQ_POLLIN))
        return 1;
    void *zap = lugri_security_zap_socket(s->sec);
    len = sizeof ev;
    ev = 0;
    return zap && zmq_getsockopt(zap, ZMQ_EVENTS, &ev, &len) == 0 && (ev & ZMQ_POLLIN);
}

static void s_frame_error(lugre_server *s, const zmq_msg_t *id, int delim, const char *fmt,
                          size_t nframes)
{
    lugri_reply_buf rb;
    lugri_reply_init(&rb, 0);
    lugri_reply_fail(&rb, LUGRE_EPROTO, "frames", fmt, nframes);
    uint8_t *out;
    size_t len;
    s->svc->stats.requests++;
    s->svc->stats.errors++;
    if (lugri_codec_pack(&rb.reply.base, &out, &len) == LUGRE_OK)
        s_reply(s, zmq_msg_data((zmq_msg_t *)id), zmq_msg_size((zmq_msg_t *)id), delim, out, len);
    LOG_DEBUG(&s->log, "malformed message: %zu frames", nframes);
}

/* Reads one multipart message; returns 0 when none was waiting, 1 when one was handled. */
static int s_handle_one(lugre_server *s)
{
    zmq_msg_t parts[MAX_PARTS];
    size_t n = 0, total = 0;
    int more = 1;
    while (more) {
        zmq_msg_t m;
        zmq_msg_init(&m);
        if (zmq_msg_recv(&m, s->router, n == 0 && total == 0 ? ZMQ_DONTWAIT : 0) < 0) {
            zmq_msg_close(&m);
            break;
        }
        more = zmq_msg_more(&m);
        total++;
        if (n < MAX_PARTS)
            parts[n++] = m;
        else
            zmq_msg_close(&m);
    }
    if (total == 0)
        return 0;
    /* parts[0] is the routing id; then an optional empty delimiter; then one request */
    int delim = n >= 2 && zmq_msg_size(&parts[1]) == 0;
    size_t first = delim ? 2 : 1;
    size_t body_frames = total - first;
    if (n < 1) {
        /* nothing to answer to */
    } else if (body_frames != 1) {
        s_frame_error(s, &parts[0], delim,
                      body_frames == 0 ? "no request frame after the envelope (%zu frames)"
                                       : "expected one request frame after the envelope, got "
                                         "%zu frames in all",
                      total);
    } else {
        /* who: with CURVE the key the ZAP handler gave the connection (libzmq's "User-Id"),
         * else the routing id (per connection unless the client sets ZMQ_ROUTING_ID) */
        char key[96];
        lugri_caller who;
        lugri_security_caller(
            s->sec, lugri_security_curve(s->sec) ? zmq_msg_gets(&parts[first], "User-Id") : NULL,
            zmq_msg_data(&parts[0]), zmq_msg_size(&parts[0]), &who, key, sizeof key);
        /* libzmq puts the peer's address on what a tcp:// or ipc:// connection brings, never
         * on inproc:// (no kernel socket) */
        who.networked = zmq_msg_gets(&parts[first], "Peer-Address") != NULL;
        uint8_t *out = NULL;
        size_t len = 0;
        if (lugri_dispatch_as(s->svc, zmq_msg_data(&parts[first]), zmq_msg_size(&parts[first]),
                              &who, &out, &len) == LUGRE_OK)
            s_reply(s, zmq_msg_data(&parts[0]), zmq_msg_size(&parts[0]), delim, out, len);
        else
            LOG_ERROR(&s->log, "out of memory: a request from %s went unanswered", key);
    }
    for (size_t i = 0; i < n; i++)
        zmq_msg_close(&parts[i]);
    return 1;
}

/* ---- life cycle ------------------------------------------------------------------------- */

/* libzmq's last error on what (an endpoint ep), in err; LUGRE_EIO. */
static int s_zmq_fail(char *err, size_t errlen, const char *what, const char *ep)
{
    snprintf(err, errlen, "%s %s: %s", what, ep, zmq_strerror(zmq_errno()));
    return LUGRE_EIO;
}

static void s_endpoint(void *sock, char *buf, size_t len, const char *fallback)
{
    size_t n = len;
    if (zmq_getsockopt(sock, ZMQ_LAST_ENDPOINT, buf, &n) != 0 || !buf[0])
        snprintf(buf, len, "%s", fallback);
}

/* What keeps peers without keys from holding the sockets (docs/security.md): a connection
 * that has not finished its greeting in handshake_timeout_ms is closed, and established peers
 * that stop answering pings are closed after three heartbeats. Before bind: a listener's
 * connections take the options it had then. */
static void s_flood_options(void *sock, const lugre_server_config *c)
{
    int hs = (int)c->handshake_timeout_ms, ivl = (int)c->heartbeat_ms, dead = 3 * ivl;
    int backlog = LISTEN_BACKLOG;
    zmq_setsockopt(sock, ZMQ_HANDSHAKE_IVL, &hs, sizeof hs);
    zmq_setsockopt(sock, ZMQ_BACKLOG, &backlog, sizeof backlog);
    if (ivl > 0) {
        zmq_setsockopt(sock, ZMQ_HEARTBEAT_IVL, &ivl, sizeof ivl);
        zmq_setsockopt(sock, ZMQ_HEARTBEAT_TIMEOUT, &dead, sizeof dead);
        zmq_setsockopt(sock, ZMQ_HEARTBEAT_TTL, &dead, sizeof dead);
    }
}

/* The server's struct, on zmq_ctx or a context of its own. */
static int s_alloc(lugre_server **out, const lugre_server_config *c, void *zmq_ctx, char *err,
                   size_t errlen)
{
    lugre_server *s = calloc(1, sizeof *s);
    if (!s)
        return LUGRE_ENOMEM;
    s->tfd = -1;
    s->armed_ns = -1;
    s->cfg = *c;
    s->log.level = c->log_level;
    atomic_init(&s->stop, 0);
    atomic_init(&s->reload, 0);
    s->ctx = zmq_ctx ? zmq_ctx : zmq_ctx_new();
    s->own_ctx = zmq_ctx == NULL;
    if (!s->ctx) {
        free(s);
        snprintf(err, errlen, "zmq_ctx_new: %s", zmq_strerror(zmq_errno()));
        return LUGRE_EIO;
    }
    *out = s;
    return LUGRE_OK;
}

/* The ZAP handler's question before it admits a connection to the PUB socket: the monitor's
 * events first (the connection's ACCEPTED is among them: it came before its handshake), so
 * that the reservations of closed connections are back, then one more reservation. */
static int s_admit_subscriber(void *ud, char *why, size_t len)
{
    lugre_server *s = ud;
    lugri_handshake_log_handle(s->hlog, 4 * MAX_PER_TURN);
    lugri_stream_admit_sync(&s->svc->subscribers);
    return lugri_stream_admit_one(&s->svc->subscribers, why, len);
}

/* Without CURVE, a ZAP handler for the PUB socket alone. A context that already has one (an
 * embedder's, another server's) keeps it: then subscribers are not charged, as logged. */
static int s_plain_zap(lugre_server *s)
{
    char why[256];
    int rc = lugri_security_new_plain(&s->sec, &s->log);
    if (rc == LUGRE_OK && lugri_security_bind_zap(s->sec, s->ctx, why, sizeof why) != LUGRE_OK) {
        LOG_WARN(&s->log, "the stream's subscribers are not charged to the memory budget: %s", why);
        lugri_security_destroy(&s->sec);
    }
    return rc;
}

/* The service and what the loop needs before any socket: its hooks, the thread's priority,
 * the timer, CURVE and the ZAP handler. */
static int s_service(lugre_server *s, const lugre_server_config *c, char *err, size_t errlen)
{
    int rc = lugri_service_new(&s->svc, c, &s->log, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    lugri_service_set_sink(s->svc, s_publish, s);
    lugri_service_set_sched_hooks(s->svc, &(lugri_sched_hooks){.pending = s_pending, .ud = s});
    /* --realtime-priority: this thread (the loop's, in lugred) before the first socket, so
     * that libzmq's I/O threads, started with it, inherit the priority; the --state-dir
     * writer thread, started by lugri_service_new(), keeps the normal scheduler */
    if (c->realtime_priority > 0)
        lugri_rt_priority_apply(c->realtime_priority, &s->log);
    s->tfd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
    if (s->tfd < 0)
        LOG_WARN(&s->log, "timerfd_create: %s; real-time steps wake on whole milliseconds",
                 strerror(errno));
    /* CURVE and the ZAP handler before any socket binds (security.c); without CURVE only
     * loopback endpoints unless --insecure */
    rc = lugri_security_new(&s->sec, c, &s->log, err, errlen);
    if (rc == LUGRE_OK && s->sec)
        rc = lugri_security_bind_zap(s->sec, s->ctx, err, errlen);
    else if (rc == LUGRE_OK) /* no CURVE: the handler still admits subscribers (the budget) */
        rc = s_plain_zap(s);
    if (rc == LUGRE_OK && s->sec)
        lugri_security_set_admit(s->sec, s_admit_subscriber, s);
    return rc;
}

/* The ROUTER and the PUB socket, with CURVE, the handshake log and their options, unbound. */
static int s_sockets(lugre_server *s, const lugre_server_config *c, char *err, size_t errlen)
{
    int rc = LUGRE_OK;
    s->router = zmq_socket(s->ctx, ZMQ_ROUTER);
    s->pub = zmq_socket(s->ctx, ZMQ_PUB);
    if (!s->router || !s->pub)
        return s_zmq_fail(err, errlen, "zmq_socket", "");
    int curve = lugri_security_curve(s->sec);
    if ((curve && (rc = lugri_security_apply(s->sec, s->router, err, errlen)) != LUGRE_OK) ||
        (s->sec && (rc = lugri_security_apply_pub(s->sec, s->pub, err, errlen)) != LUGRE_OK) ||
        (rc = lugri_handshake_log_new(&s->hlog, s->ctx, curve, &s->svc->stats.conn, &s->log, err,
                                      errlen)) != LUGRE_OK ||
        (rc = lugri_handshake_log_watch(s->hlog, s->router, "ROUTER", err, errlen)) != LUGRE_OK ||
        (rc = lugri_handshake_log_watch(s->hlog, s->pub, "PUB", err, errlen)) != LUGRE_OK)
        return rc;
    s_flood_options(s->router, c);
    s_flood_options(s->pub, c);
    int linger = LINGER_MS, hwm = (int)lugri_stream_hwm(c->stream_queue_bytes, c->pub_hwm);
    int64_t maxmsg = (int64_t)c->max_message_bytes * 2;
    zmq_setsockopt(s->router, ZMQ_LINGER, &linger, sizeof linger);
    zmq_setsockopt(s->pub, ZMQ_LINGER, &linger, sizeof linger);
    zmq_setsockopt(s->router, ZMQ_MAXMSGSIZE, &maxmsg, sizeof maxmsg);
    zmq_setsockopt(s->pub, ZMQ_SNDHWM, &hwm, sizeof hwm);
    char q[32];
    lugri_budget_format(q, sizeof q, c->stream_queue_bytes);
    LOG_INFO(&s->log,
             "stream: up to %d trace messages (%u KiB at most each) queued per subscriber "
             "(--stream-queue %s, --pub-hwm %u)",
             hwm, LUGRI_STREAM_MSG_MAX / 1024, q, c->pub_hwm);
    return LUGRE_OK;
}

/* The sockets bound to their endpoints (and the extra ones), the endpoints as bound kept. */
static int s_bind(lugre_server *s, const lugre_server_config *c, char *err, size_t errlen)
{
    if (zmq_bind(s->router, c->rpc_endpoint) != 0)
        return s_zmq_fail(err, errlen, "bind", c->rpc_endpoint);
    if (zmq_bind(s->pub, c->pub_endpoint) != 0)
        return s_zmq_fail(err, errlen, "bind", c->pub_endpoint);
    s_endpoint(s->router, s->rpc_ep, sizeof s->rpc_ep, c->rpc_endpoint);
    s_endpoint(s->pub, s->pub_ep, sizeof s->pub_ep, c->pub_endpoint);
    /* after s_endpoint: ZMQ_LAST_ENDPOINT would name these */
    if (c->pub_extra_endpoint[0]) {
        if (zmq_bind(s->pub, c->pub_extra_endpoint) != 0)
            return s_zmq_fail(err, errlen, "bind", c->pub_extra_endpoint);
        s_endpoint(s->pub, s->svc->pub_extra_endpoint, sizeof s->svc->pub_extra_endpoint,
                   c->pub_extra_endpoint);
    }
    if (c->rpc_extra_endpoint[0]) {
        if (zmq_bind(s->router, c->rpc_extra_endpoint) != 0)
            return s_zmq_fail(err, errlen, "bind", c->rpc_extra_endpoint);
        s_endpoint(s->router, s->rpc_extra_ep, sizeof s->rpc_extra_ep, c->rpc_extra_endpoint);
    }
    snprintf(s->svc->pub_endpoint, sizeof s->svc->pub_endpoint, "%s", s->pub_ep);
    return LUGRE_OK;
}

int lugre_server_new(lugre_server **out, const lugre_server_config *c, void *zmq_ctx, char *err,
                     size_t errlen)
{
    *out = NULL;
    int rc = lugri_config_validate(c, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    if (sodium_init() < 0) {
        snprintf(err, errlen, "libsodium failed to initialise");
        return LUGRE_EINTERNAL;
    }
    lugre_server *s = NULL;
    if ((rc = s_alloc(&s, c, zmq_ctx, err, errlen)) != LUGRE_OK)
        return rc;
    if ((rc = s_service(s, c, err, errlen)) != LUGRE_OK ||
        (rc = s_sockets(s, c, err, errlen)) != LUGRE_OK ||
        (rc = s_bind(s, c, err, errlen)) != LUGRE_OK) {
        lugre_server_destroy(&s);
        return rc;
    }
    LOG_INFO(&s->log, "lugred %s: requests on %s%s%s, stream on %s%s%s", LUGRI_SERVER_VERSION,
             s->rpc_ep, s->rpc_extra_ep[0] ? " and " : "", s->rpc_extra_ep, s->pub_ep,
             c->pub_extra_endpoint[0] ? " and " : "", s->svc->pub_extra_endpoint);
    *out = s;
    return LUGRE_OK;
}

int lugre_server_save_state(lugre_server *s)
{
    return s ? lugri_service_close_state(s->svc) : LUGRE_OK;
}

void lugre_server_destroy(lugre_server **sp)
{
    if (!sp || !*sp)
        return;
    lugre_server *s = *sp;
    if (s->router)
        s_flush_held(s);
    lugri_fault_destroy(&s->fault);
    lugri_handshake_log_destroy(&s->hlog); /* stops the monitors, before the sockets close */
    if (s->router)
        zmq_close(s->router);
    if (s->pub)
        zmq_close(s->pub);
    lugri_security_destroy(&s->sec); /* the ZAP socket, after the sockets it serves */
    lugri_service_destroy(&s->svc);
    if (s->tfd >= 0)
        close(s->tfd);
    if (s->own_ctx && s->ctx)
        zmq_ctx_term(s->ctx);
    free(s);
    *sp = NULL;
}

/* Arms the timerfd at the earliest real-time deadline, --spin-us before it (absolute, so a
 * late arm fires at once), or disarms it; a syscall only when the deadline changed. */
static void s_arm(lugre_server *s)
{
    if (s->tfd < 0)
        return;
    int64_t due = lugri_service_next_deadline_ns(s->svc);
    int64_t spin = (int64_t)s->cfg.spin_us * 1000;
    if (due >= 0 && spin > 0)
        due = due > spin ? due - spin : 0;
    if (due == s->armed_ns)
        return;
    struct itimerspec its = {{0, 0}, {0, 0}};
    if (due >= 0) {
        its.it_value.tv_sec = (time_t)(due / 1000000000);
        its.it_value.tv_nsec = (long)(due % 1000000000);
        if (its.it_value.tv_sec == 0 && its.it_value.tv_nsec == 0)
            its.it_value.tv_nsec = 1; /* zero would disarm */
    }
    if (timerfd_settime(s->tfd, TFD_TIMER_ABSTIME, &its, NULL) == 0)
        s->armed_ns = due;
}

/* --spin-us: the timer woke the loop up to spin_us before the earliest deadline (s_arm);
 * busy-wait the rest of the way on the clock, polling every socket without blocking in
 * between, so that the step starts at its deadline instead of one wake-up latency after it.
 * Returns what the last zmq_poll returned: > 0 when traffic came during the window (it is
 * handled this turn; the timer, re-armed in the past, brings the loop back at once). */
static int s_spin(lugre_server *s, zmq_pollitem_t *items, int n_items)
{
    int64_t due = lugri_service_next_deadline_ns(s->svc);
    if (due < 0 || due - lugri_mono_ns() > (int64_t)s->cfg.spin_us * 1000)
        return 0; /* woken by something else, far from a deadline */
    while (lugri_mono_ns() < due && !atomic_load(&s->stop)) {
        int rc = zmq_poll(items, n_items, 0);
        if (rc != 0)
            return rc;
    }
    return 0;
}

int lugre_server_poll_once(lugre_server *s, int timeout_ms)
{
    int wait = timeout_ms < s->next_wait ? timeout_ms : s->next_wait;
    if (s->fault) {
        int d = lugri_fault_flush(s->fault, 0, MAX_WAIT_MS, s_send_cb, s);
        if (d < wait)
            wait = d;
    }
    if (wait < 0)
        wait = 0;
    if (atomic_exchange(&s->reload, 0))
        (void)lugri_security_reload(s->sec); /* logs what it did; keeps the old list on error */
    s_arm(s);
    zmq_pollitem_t items[3 + HANDSHAKE_WATCH_MAX] = {
        {.socket = s->router, .events = ZMQ_POLLIN},
        {.socket = NULL, .fd = s->tfd, .events = ZMQ_POLLIN},
        {.socket = lugri_security_zap_socket(s->sec), .events = ZMQ_POLLIN}};
    int n_items = s->sec ? 3 : 2;
    if (s->tfd < 0) { /* no timerfd: leave its slot out */
        items[1] = items[2];
        n_items--;
    }
    n_items += lugri_handshake_log_poll_items(s->hlog, items + n_items, HANDSHAKE_WATCH_MAX);
    int rc = zmq_poll(items, n_items, wait);
    int fired = rc > 0 && s->tfd >= 0 && (items[1].revents & ZMQ_POLLIN);
    if (fired) {
        uint64_t expirations;
        if (read(s->tfd, &expirations, sizeof expirations) < 0) {
            /* EAGAIN: re-armed since; nothing to clear */
        }
        s->armed_ns = -1; /* fired: a one-shot timer is disarmed now */
    }
    /* only the timer, or the wait ran out (wait 0: Runs have work, they yield at the
     * deadline themselves; an embedder's poll_once(0) never blocks) */
    if (s->cfg.spin_us > 0 && wait > 0 && rc == fired)
        rc = s_spin(s, items, n_items);
    if (rc < 0 && zmq_errno() != EINTR) {
        LOG_ERROR(&s->log, "zmq_poll: %s", zmq_strerror(zmq_errno()));
        return LUGRE_EIO;
    }
    if (rc > 0 && s->sec) /* handshakes wait on these: answer them first */
        lugri_security_handle_zap(s->sec, MAX_PER_TURN);
    lugri_handshake_log_handle(s->hlog, 4 * MAX_PER_TURN); /* also its summary line, each turn */
    lugri_stream_admit_sync(&s->svc->subscribers);         /* closed subscribers give back */
    if (rc > 0)
        for (int i = 0; i < MAX_PER_TURN && !atomic_load(&s->stop) && s_handle_one(s); i++)
            ;
    if (s->fault)
        (void)lugri_fault_flush(s->fault, 0, MAX_WAIT_MS, s_send_cb, s);
    s->next_wait = lugri_service_tick(s->svc, s->cfg.run_slice_ms, MAX_WAIT_MS);
    return LUGRE_OK;
}

int lugre_server_run(lugre_server *s)
{
    s->next_wait = 0;
    while (!atomic_load(&s->stop)) {
        int rc = lugre_server_poll_once(s, MAX_WAIT_MS);
        if (rc != LUGRE_OK)
            return rc;
    }
    s_flush_held(s);
    LOG_INFO(&s->log, "stopping: %u sessions, %llu requests served",
             lugri_registry_count(s->svc->reg), (unsigned long long)s->svc->stats.requests);
    return LUGRE_OK;
}

void lugre_server_stop(lugre_server *s)
{
    if (s)
        atomic_store(&s->stop, 1);
}

void lugre_server_reload_keys(lugre_server *s)
{
    if (s)
        atomic_store(&s->reload, 1);
}

const char *lugre_server_rpc_endpoint(const lugre_server *s)
{
    return s->rpc_ep;
}
const char *lugre_server_pub_endpoint(const lugre_server *s)
{
    return s->pub_ep;
}

const char *lugre_server_rpc_extra_endpoint(const lugre_server *s)
{
    return s->rpc_extra_ep;
}

const char *lugre_server_pub_extra_endpoint(const lugre_server *s)
{
    return s->svc->pub_extra_endpoint;
}
