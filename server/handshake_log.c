/* handshake_log.c: see handshake_log.h. */
#define _GNU_SOURCE /* struct ucred (SO_PEERCRED) for ipc:// peers */
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>

#include <zmq.h>

#include "handshake_log.h"

#define WATCHED_EVENTS                                                                             \
    (ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_DISCONNECTED | ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL |          \
     ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL | ZMQ_EVENT_HANDSHAKE_FAILED_AUTH)
#define MAX_FDS    65536  /* connections above this fd number get no address */
#define EVENT_HWM  100000 /* events queued for the loop before libzmq's I/O thread waits */
#define PENDING_MS 500.0  /* a failure whose DISCONNECTED does not follow: logged without peer */
#define PEER_LEN   64

/* What the table knows of the connection on an fd. */
enum { CONN_NONE = 0, CONN_SEEN };

typedef struct s_conn {
    uint8_t state;
    uint64_t epoch; /* the watch's epoch when getpeername() ran */
    char peer[PEER_LEN];
} s_conn;

/* A handshake failure waiting for the DISCONNECTED (with the fd) that follows it. */
typedef struct s_failure {
    int set;
    uint16_t event;
    uint32_t value;
    double at_ms;
    char endpoint[128];
} s_failure;

typedef struct s_watch {
    void *sock;     /* the watched socket (the daemon's) */
    void *pair;     /* ours: reads its events */
    char name[16];  /* "ROUTER", "PUB" */
    uint64_t epoch; /* times the event queue was seen empty */
    s_conn *conn;   /* indexed by fd */
    size_t nconn;
    s_failure pending;
} s_watch;

struct lugre_handshake_log {
    const lugre_log *log;
    void *ctx;
    int correlate; /* one I/O thread: a failure is followed by its own DISCONNECTED */
    s_watch w[HANDSHAKE_WATCH_MAX];
    int n;
    uint64_t refused;
    time_t second; /* rate limit: the second counted, its lines, what it did not log */
    unsigned lines;
    uint64_t unlogged;
};

static double s_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec * 1e-6;
}

/* The rate limit's second: the clock of the log lines' time stamps. */
static time_t s_second(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return ts.tv_sec;
}

/* ---- names ------------------------------------------------------------------------------ */

static const char *s_protocol_error(uint32_t v, const char **hint)
{
    *hint = "";
    switch (v) {
    case ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH:
        *hint = " (the client does not speak CURVE: a plaintext client, or another mechanism)";
        return "ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH";
    case ZMQ_PROTOCOL_ERROR_ZMTP_CRYPTOGRAPHIC:
        *hint = " (the client's HELLO does not open with this daemon's key: a wrong server key?)";
        return "ZMQ_PROTOCOL_ERROR_ZMTP_CRYPTOGRAPHIC";
    case ZMQ_PROTOCOL_ERROR_ZMTP_UNSPECIFIED:
        return "ZMQ_PROTOCOL_ERROR_ZMTP_UNSPECIFIED";
    case ZMQ_PROTOCOL_ERROR_ZMTP_UNEXPECTED_COMMAND:
        return "ZMQ_PROTOCOL_ERROR_ZMTP_UNEXPECTED_COMMAND";
    case ZMQ_PROTOCOL_ERROR_ZMTP_INVALID_SEQUENCE:
        return "ZMQ_PROTOCOL_ERROR_ZMTP_INVALID_SEQUENCE";
    case ZMQ_PROTOCOL_ERROR_ZMTP_KEY_EXCHANGE:
        return "ZMQ_PROTOCOL_ERROR_ZMTP_KEY_EXCHANGE";
    case ZMQ_PROTOCOL_ERROR_ZMTP_MALFORMED_COMMAND_UNSPECIFIED:
        return "ZMQ_PROTOCOL_ERROR_ZMTP_MALFORMED_COMMAND_UNSPECIFIED";
    case ZMQ_PROTOCOL_ERROR_ZMTP_MALFORMED_COMMAND_MESSAGE:
        return "ZMQ_PROTOCOL_ERROR_ZMTP_MALFORMED_COMMAND_MESSAGE";
    case ZMQ_PROTOCOL_ERROR_ZMTP_MALFORMED_COMMAND_HELLO:
        return "ZMQ_PROTOCOL_ERROR_ZMTP_MALFORMED_COMMAND_HELLO";
    case ZMQ_PROTOCOL_ERROR_ZMTP_MALFORMED_COMMAND_INITIATE:
        return "ZMQ_PROTOCOL_ERROR_ZMTP_MALFORMED_COMMAND_INITIATE";
    case ZMQ_PROTOCOL_ERROR_ZMTP_MALFORMED_COMMAND_ERROR:
        return "ZMQ_PROTOCOL_ERROR_ZMTP_MALFORMED_COMMAND_ERROR";
    case ZMQ_PROTOCOL_ERROR_ZMTP_MALFORMED_COMMAND_READY:
        return "ZMQ_PROTOCOL_ERROR_ZMTP_MALFORMED_COMMAND_READY";
    case ZMQ_PROTOCOL_ERROR_ZMTP_MALFORMED_COMMAND_WELCOME:
        return "ZMQ_PROTOCOL_ERROR_ZMTP_MALFORMED_COMMAND_WELCOME";
    case ZMQ_PROTOCOL_ERROR_ZMTP_INVALID_METADATA:
        return "ZMQ_PROTOCOL_ERROR_ZMTP_INVALID_METADATA";
    case ZMQ_PROTOCOL_ERROR_ZAP_UNSPECIFIED:
        return "ZMQ_PROTOCOL_ERROR_ZAP_UNSPECIFIED";
    case ZMQ_PROTOCOL_ERROR_ZAP_MALFORMED_REPLY:
        return "ZMQ_PROTOCOL_ERROR_ZAP_MALFORMED_REPLY";
    case ZMQ_PROTOCOL_ERROR_ZAP_BAD_REQUEST_ID:
        return "ZMQ_PROTOCOL_ERROR_ZAP_BAD_REQUEST_ID";
    case ZMQ_PROTOCOL_ERROR_ZAP_BAD_VERSION:
        return "ZMQ_PROTOCOL_ERROR_ZAP_BAD_VERSION";
    case ZMQ_PROTOCOL_ERROR_ZAP_INVALID_STATUS_CODE:
        return "ZMQ_PROTOCOL_ERROR_ZAP_INVALID_STATUS_CODE";
    case ZMQ_PROTOCOL_ERROR_ZAP_INVALID_METADATA:
        return "ZMQ_PROTOCOL_ERROR_ZAP_INVALID_METADATA";
    default:
        return NULL;
    }
}

/* The reason of a failure event, for the line. */
static void s_reason(const s_failure *f, char *out, size_t len)
{
    const char *hint = "", *name;
    switch (f->event) {
    case ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL:
        name = s_protocol_error(f->value, &hint);
        if (name)
            snprintf(out, len, "ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL %s%s", name, hint);
        else
            snprintf(out, len, "ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL 0x%08x", (unsigned)f->value);
        break;
    case ZMQ_EVENT_HANDSHAKE_FAILED_AUTH:
        snprintf(out, len,
                 "ZMQ_EVENT_HANDSHAKE_FAILED_AUTH, ZAP status %u (the ZAP handler refused the key "
                 "and logged it)",
                 (unsigned)f->value);
        break;
    default:
        snprintf(out, len,
                 "ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL, errno %u: %s (the peer dropped the "
                 "connection or did not finish the handshake)",
                 (unsigned)f->value, f->value ? strerror((int)f->value) : "none");
        break;
    }
}

/* ---- the log lines ---------------------------------------------------------------------- */

/* The summary of what the limiter held back, once its second is over. */
static void s_summary(lugre_handshake_log *h, time_t now)
{
    if (now == h->second)
        return;
    if (h->unlogged)
        LOG_WARN(h->log, "CURVE handshake refusals: %llu more not logged; %llu refused so far",
                 (unsigned long long)h->unlogged, (unsigned long long)h->refused);
    h->second = now;
    h->lines = 0;
    h->unlogged = 0;
}

static void s_refusal(lugre_handshake_log *h, s_watch *w, const s_failure *f, const char *peer)
{
    h->refused++;
    lugre_log_level level =
        f->event == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH ? LUGRE_LOG_DEBUG : LUGRE_LOG_WARN;
    if (!h->log || level > h->log->level)
        return; /* not written: takes nothing from the limit */
    s_summary(h, s_second());
    if (h->lines >= HANDSHAKE_LINES_PER_S) {
        h->unlogged++;
        return;
    }
    h->lines++;
    char reason[256];
    s_reason(f, reason, sizeof reason);
    lugre_log_write(h->log, level,
                    "CURVE handshake refused on the %s %s from %s: %s; %llu refused "
                    "so far",
                    w->name, f->endpoint[0] ? f->endpoint : "?", peer ? peer : "an unknown peer",
                    reason, (unsigned long long)h->refused);
}

/* ---- peers ------------------------------------------------------------------------------ */

/* The peer of fd now, as text; 0 when there is none (closed, not a socket). */
static int s_peer_name(int fd, char *out, size_t len)
{
    struct sockaddr_storage ss;
    socklen_t sl = sizeof ss;
    if (getpeername(fd, (struct sockaddr *)&ss, &sl) != 0)
        return 0;
    char a[INET6_ADDRSTRLEN];
    if (ss.ss_family == AF_INET) {
        const struct sockaddr_in *in = (const struct sockaddr_in *)&ss;
        if (!inet_ntop(AF_INET, &in->sin_addr, a, sizeof a))
            return 0;
        snprintf(out, len, "tcp://%s:%u", a, (unsigned)ntohs(in->sin_port));
        return 1;
    }
    if (ss.ss_family == AF_INET6) {
        const struct sockaddr_in6 *in6 = (const struct sockaddr_in6 *)&ss;
        if (!inet_ntop(AF_INET6, &in6->sin6_addr, a, sizeof a))
            return 0;
        snprintf(out, len, "tcp://[%s]:%u", a, (unsigned)ntohs(in6->sin6_port));
        return 1;
    }
    if (ss.ss_family == AF_UNIX) {
        struct ucred cr;
        socklen_t cl = sizeof cr;
        if (getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cr, &cl) != 0)
            return 0;
        snprintf(out, len, "ipc pid %ld uid %lu", (long)cr.pid, (unsigned long)cr.uid);
        return 1;
    }
    return 0;
}

static s_conn *s_conn_at(s_watch *w, uint32_t fd, int grow)
{
    if (fd >= MAX_FDS)
        return NULL;
    if (fd >= w->nconn) {
        if (!grow)
            return NULL;
        size_t nn = w->nconn ? w->nconn : 64;
        while (nn <= fd)
            nn *= 2;
        s_conn *nc = realloc(w->conn, nn * sizeof *nc);
        if (!nc)
            return NULL;
        memset(nc + w->nconn, 0, (nn - w->nconn) * sizeof *nc);
        w->conn = nc;
        w->nconn = nn;
    }
    return &w->conn[fd];
}

/* ---- events ----------------------------------------------------------------------------- */

static void s_flush_pending(lugre_handshake_log *h, s_watch *w)
{
    if (w->pending.set)
        s_refusal(h, w, &w->pending, NULL);
    w->pending.set = 0;
}

static void s_event(lugre_handshake_log *h, s_watch *w, uint16_t event, uint32_t value,
                    const char *endpoint)
{
    s_conn *c;
    switch (event) {
    case ZMQ_EVENT_ACCEPTED:
        s_flush_pending(h, w);
        c = s_conn_at(w, value, 1);
        if (c) {
            /* certain only if this fd's DISCONNECTED was not yet queued now: see below */
            c->state = s_peer_name((int)value, c->peer, sizeof c->peer) ? CONN_SEEN : CONN_NONE;
            c->epoch = w->epoch;
        }
        break;
    case ZMQ_EVENT_DISCONNECTED: {
        c = s_conn_at(w, value, 0);
        /* The address read at ACCEPTED is this connection's if the fd was still open then.
         * libzmq queues DISCONNECTED before it closes the fd; so if the queue was seen empty
         * after the getpeername() (epoch moved on) and this event came after that, the fd
         * was open at the getpeername(). */
        const char *peer = c && c->state == CONN_SEEN && w->epoch > c->epoch ? c->peer : NULL;
        if (w->pending.set && h->correlate)
            s_refusal(h, w, &w->pending, peer);
        else
            s_flush_pending(h, w);
        w->pending.set = 0;
        if (c)
            c->state = CONN_NONE;
        break;
    }
    case ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL:
    case ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL:
    case ZMQ_EVENT_HANDSHAKE_FAILED_AUTH:
        s_flush_pending(h, w);
        w->pending = (s_failure){.set = 1, .event = event, .value = value, .at_ms = s_now_ms()};
        snprintf(w->pending.endpoint, sizeof w->pending.endpoint, "%s", endpoint);
        if (!h->correlate) /* several I/O threads: the next DISCONNECTED may be another's */
            s_flush_pending(h, w);
        break;
    default:
        s_flush_pending(h, w);
        break;
    }
}

/* Reads one event; 0 when none was waiting. */
static int s_read_one(lugre_handshake_log *h, s_watch *w)
{
    zmq_msg_t a, b;
    zmq_msg_init(&a);
    if (zmq_msg_recv(&a, w->pair, ZMQ_DONTWAIT) < 0) {
        zmq_msg_close(&a);
        w->epoch++; /* the queue was empty at this moment */
        return 0;
    }
    int more = zmq_msg_more(&a);
    zmq_msg_init(&b);
    char endpoint[128] = "";
    if (more && zmq_msg_recv(&b, w->pair, 0) >= 0) {
        size_t n = zmq_msg_size(&b);
        if (n >= sizeof endpoint)
            n = sizeof endpoint - 1;
        memcpy(endpoint, zmq_msg_data(&b), n);
        endpoint[n] = '\0';
        while (zmq_msg_more(&b) && zmq_msg_recv(&b, w->pair, 0) >= 0) /* not v1: drained */
            ;
    }
    if (zmq_msg_size(&a) == 6) {
        uint16_t event;
        uint32_t value;
        memcpy(&event, zmq_msg_data(&a), 2);
        memcpy(&value, (const uint8_t *)zmq_msg_data(&a) + 2, 4);
        s_event(h, w, event, value, endpoint);
    }
    zmq_msg_close(&a);
    zmq_msg_close(&b);
    return 1;
}

/* ---- life cycle ------------------------------------------------------------------------- */

int lugre_handshake_log_new(lugre_handshake_log **out, void *ctx, const lugre_log *log, char *err,
                            size_t errlen)
{
    (void)err, (void)errlen;
    *out = NULL;
    lugre_handshake_log *h = calloc(1, sizeof *h);
    if (!h)
        return LUGRE_ENOMEM;
    h->log = log;
    h->ctx = ctx;
    h->correlate = zmq_ctx_get(ctx, ZMQ_IO_THREADS) == 1;
    h->second = s_second();
    *out = h;
    return LUGRE_OK;
}

int lugre_handshake_log_watch(lugre_handshake_log *h, void *sock, const char *name, char *err,
                              size_t errlen)
{
    if (h->n == HANDSHAKE_WATCH_MAX) {
        snprintf(err, errlen, "handshake log: more than %d sockets", HANDSHAKE_WATCH_MAX);
        return LUGRE_EINVAL;
    }
    s_watch *w = &h->w[h->n];
    memset(w, 0, sizeof *w);
    snprintf(w->name, sizeof w->name, "%s", name);
    char ep[96];
    snprintf(ep, sizeof ep, "inproc://lugred-handshakes-%p-%d", (void *)h, h->n);
    if (zmq_socket_monitor(sock, ep, WATCHED_EVENTS) != 0) {
        snprintf(err, errlen, "zmq_socket_monitor (%s): %s", name, zmq_strerror(zmq_errno()));
        return LUGRE_EIO;
    }
    w->sock = sock;
    h->n++; /* from here destroy stops the monitor */
    int linger = 0, hwm = EVENT_HWM;
    w->pair = zmq_socket(h->ctx, ZMQ_PAIR);
    if (!w->pair || zmq_setsockopt(w->pair, ZMQ_LINGER, &linger, sizeof linger) != 0 ||
        zmq_setsockopt(w->pair, ZMQ_RCVHWM, &hwm, sizeof hwm) != 0 ||
        zmq_connect(w->pair, ep) != 0) {
        snprintf(err, errlen, "handshake monitor socket (%s): %s", name, zmq_strerror(zmq_errno()));
        return LUGRE_EIO;
    }
    return LUGRE_OK;
}

int lugre_handshake_log_poll_items(const lugre_handshake_log *h, zmq_pollitem_t *items, int max)
{
    int k = 0;
    for (int i = 0; h && i < h->n && k < max; i++)
        if (h->w[i].pair)
            items[k++] = (zmq_pollitem_t){.socket = h->w[i].pair, .events = ZMQ_POLLIN};
    return k;
}

void lugre_handshake_log_handle(lugre_handshake_log *h, int max)
{
    if (!h)
        return;
    double now = s_now_ms();
    for (int i = 0; i < h->n; i++) {
        s_watch *w = &h->w[i];
        if (!w->pair)
            continue;
        int k = 0, empty = 0;
        while (!empty && k < max)
            if (s_read_one(h, w))
                k++;
            else
                empty = 1;
        /* read to the end and still no DISCONNECTED after a failure: logged without peer */
        if (empty && w->pending.set && now - w->pending.at_ms > PENDING_MS)
            s_flush_pending(h, w);
    }
    s_summary(h, s_second());
}

uint64_t lugre_handshake_log_refused(const lugre_handshake_log *h)
{
    return h ? h->refused : 0;
}

void lugre_handshake_log_destroy(lugre_handshake_log **hp)
{
    if (!hp || !*hp)
        return;
    lugre_handshake_log *h = *hp;
    for (int i = 0; i < h->n; i++) {
        s_watch *w = &h->w[i];
        /* stop libzmq's side first: its I/O thread must never wait on a PAIR nobody reads */
        zmq_socket_monitor(w->sock, NULL, 0);
        if (w->pair) {
            while (s_read_one(h, w))
                ;
            s_flush_pending(h, w);
            zmq_close(w->pair);
        }
        free(w->conn);
    }
    if (h->unlogged)
        s_summary(h, h->second + 1);
    free(h);
    *hp = NULL;
}
