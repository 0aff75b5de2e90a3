/* handshake_log.c: see handshake_log.h. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <zmq.h>

#include "clock.h"
#include "fd_limit.h"
#include "handshake_log.h"

#define HANDSHAKE_FAILED_EVENTS                                                                    \
    (ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL | ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |                  \
     ZMQ_EVENT_HANDSHAKE_FAILED_AUTH)
/* not ZMQ_EVENT_ACCEPT_FAILED: at the descriptor limit libzmq 4.3's listener retries accept()
 * at once, for ever, and an event for each try (some 200000 a second) would make this loop
 * spin with it; the limit is watched with one probe a second instead (s_fd_check) */
#define WATCHED_EVENTS (HANDSHAKE_FAILED_EVENTS | ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_DISCONNECTED)
/* events queued for the loop before libzmq's I/O thread waits: the monitor's send blocks when
 * this is full, so it is large, and the loop reads them every turn */
#define EVENT_HWM 100000

typedef struct s_watch {
    void *sock;    /* the watched socket (the daemon's) */
    void *pair;    /* ours: reads its events */
    char name[16]; /* "ROUTER", "PUB" */
    int pub;       /* the PUB socket: its connections are counted apart too */
} s_watch;

struct lugri_handshake_log {
    const lugri_log *log;
    void *ctx;
    s_watch w[HANDSHAKE_WATCH_MAX];
    int n;
    int curve; /* CURVE servers: a refusal line each (HANDSHAKE_LINES_PER_S at most) */
    lugri_conn_counts *counts;
    lugri_log_limit fd_lim, plain_lim; /* the descriptor limit; plaintext handshake failures */
    double next_fd_check_ms;
    uint64_t refused;
    time_t second; /* rate limit: the second counted, its lines, what it did not log */
    unsigned lines;
    uint64_t unlogged;
};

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
static void s_reason(uint16_t event, uint32_t value, char *out, size_t len)
{
    const char *hint = "", *name;
    switch (event) {
    case ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL:
        name = s_protocol_error(value, &hint);
        if (name)
            snprintf(out, len, "ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL %s%s", name, hint);
        else
            snprintf(out, len, "ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL 0x%08x", (unsigned)value);
        break;
    case ZMQ_EVENT_HANDSHAKE_FAILED_AUTH:
        snprintf(out, len,
                 "ZMQ_EVENT_HANDSHAKE_FAILED_AUTH, ZAP status %u (the ZAP handler refused the key "
                 "and logged it)",
                 (unsigned)value);
        break;
    default:
        snprintf(out, len,
                 "ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL, errno %u: %s (the peer dropped the "
                 "connection or did not finish the handshake)",
                 (unsigned)value, value ? strerror((int)value) : "none");
        break;
    }
}

/* ---- the log lines ---------------------------------------------------------------------- */

/* The summary of what the limiter held back, once its second is over. */
static void s_summary(lugri_handshake_log *h, time_t now)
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

static void s_refusal(lugri_handshake_log *h, const s_watch *w, uint16_t event, uint32_t value,
                      const char *endpoint)
{
    h->refused++;
    lugre_log_level level =
        event == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH ? LUGRE_LOG_DEBUG : LUGRE_LOG_WARN;
    if (!h->log || level > h->log->level)
        return; /* not written: takes nothing from the limit */
    s_summary(h, s_second());
    if (h->lines >= HANDSHAKE_LINES_PER_S) {
        h->unlogged++;
        return;
    }
    h->lines++;
    char reason[256];
    s_reason(event, value, reason, sizeof reason);
    lugri_log_write(h->log, level, "CURVE handshake refused on the %s %s: %s; %llu refused so far",
                    w->name, endpoint[0] ? endpoint : "?", reason, (unsigned long long)h->refused);
}

/* Without CURVE a failed greeting is a peer that is not a ZMTP client (a scanner, a flood, a
 * browser) or one that stopped half-way: one line per HANDSHAKE_LOG_EVERY_MS at most. */
static void s_plain_failure(lugri_handshake_log *h, const s_watch *w, uint16_t event,
                            uint32_t value, const char *endpoint)
{
    uint64_t unlogged;
    if (!lugri_log_limit_fail(&h->plain_lim, lugri_mono_ms(), &unlogged))
        return;
    char reason[256];
    s_reason(event, value, reason, sizeof reason);
    LOG_WARN(h->log,
             "handshake failed on the %s %s: %s; %llu more not logged since the last line, "
             "%llu in all",
             w->name, endpoint[0] ? endpoint : "?", reason, (unsigned long long)unlogged,
             (unsigned long long)h->counts->handshake_failures);
}

/* Once a second: are the descriptors (nearly) all taken? Then accept() fails with EMFILE and
 * nobody new gets in until some close (a flood's, after --handshake-timeout). */
static void s_fd_check(lugri_handshake_log *h, double now)
{
    if (now < h->next_fd_check_ms || h->n == 0)
        return;
    h->next_fd_check_ms = now + 1000;
    int fd = -1;
    size_t len = sizeof fd;
    if (zmq_getsockopt(h->w[0].pair, ZMQ_FD, &fd, &len) != 0 ||
        !lugri_fd_limit_near(fd, HANDSHAKE_FD_MARGIN))
        return;
    h->counts->fd_limit_reached++;
    uint64_t unlogged;
    if (lugri_log_limit_fail(&h->fd_lim, now, &unlogged))
        LOG_WARN(h->log,
                 "descriptors: fewer than %d of the limit %llu are left; new connections are "
                 "refused (accept() fails with EMFILE, and libzmq retries it at once, which "
                 "costs CPU) until some close (docs/security.md); %llu s like this in all",
                 HANDSHAKE_FD_MARGIN, (unsigned long long)lugri_fd_limit_soft(),
                 (unsigned long long)h->counts->fd_limit_reached);
}

/* The failures counted but not logged, once their interval is over: a flood's end is said. */
static void s_limited_summaries(lugri_handshake_log *h)
{
    uint64_t n;
    double now = lugri_mono_ms();
    s_fd_check(h, now);
    if (lugri_log_limit_due(&h->fd_lim, now, &n))
        LOG_WARN(h->log, "descriptors: still (nearly) all taken, %llu s more; %llu s in all",
                 (unsigned long long)n, (unsigned long long)h->counts->fd_limit_reached);
    if (lugri_log_limit_due(&h->plain_lim, now, &n))
        LOG_WARN(h->log, "handshakes failed %llu more times since the last line, %llu in all",
                 (unsigned long long)n, (unsigned long long)h->counts->handshake_failures);
}

/* ---- events ----------------------------------------------------------------------------- */

static void s_event(lugri_handshake_log *h, const s_watch *w, uint16_t event, uint32_t value,
                    const char *endpoint)
{
    lugri_conn_counts *c = h->counts;
    if (event == ZMQ_EVENT_ACCEPTED) {
        c->accepted++;
        c->pub_accepted += w->pub;
    } else if (event == ZMQ_EVENT_DISCONNECTED) {
        c->disconnected++;
        c->pub_disconnected += w->pub;
    } else if (event & HANDSHAKE_FAILED_EVENTS) {
        c->handshake_failures++;
        if (h->curve)
            s_refusal(h, w, event, value, endpoint);
        else
            s_plain_failure(h, w, event, value, endpoint);
    }
}

/* Reads one event, counts it and logs it when it is a failure; 0 when none was waiting. */
static int s_read_one(lugri_handshake_log *h, s_watch *w)
{
    zmq_msg_t a, b;
    zmq_msg_init(&a);
    if (zmq_msg_recv(&a, w->pair, ZMQ_DONTWAIT) < 0) {
        zmq_msg_close(&a);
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
    if (zmq_msg_size(&a) == 6) { /* v1: event u16, value u32 */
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

int lugri_handshake_log_new(lugri_handshake_log **out, void *ctx, int curve,
                            lugri_conn_counts *counts, const lugri_log *log, char *err,
                            size_t errlen)
{
    (void)err, (void)errlen;
    *out = NULL;
    lugri_handshake_log *h = calloc(1, sizeof *h);
    if (!h)
        return LUGRE_ENOMEM;
    h->log = log;
    h->ctx = ctx;
    h->curve = curve;
    h->counts = counts;
    lugri_log_limit_init(&h->fd_lim, HANDSHAKE_LOG_EVERY_MS);
    lugri_log_limit_init(&h->plain_lim, HANDSHAKE_LOG_EVERY_MS);
    h->second = s_second();
    *out = h;
    return LUGRE_OK;
}

int lugri_handshake_log_watch(lugri_handshake_log *h, void *sock, const char *name, char *err,
                              size_t errlen)
{
    if (h->n == HANDSHAKE_WATCH_MAX) {
        snprintf(err, errlen, "handshake log: more than %d sockets", HANDSHAKE_WATCH_MAX);
        return LUGRE_EINVAL;
    }
    s_watch *w = &h->w[h->n];
    memset(w, 0, sizeof *w);
    snprintf(w->name, sizeof w->name, "%s", name);
    w->pub = strcmp(name, "PUB") == 0;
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

int lugri_handshake_log_poll_items(const lugri_handshake_log *h, zmq_pollitem_t *items, int max)
{
    int k = 0;
    for (int i = 0; h && i < h->n && k < max; i++)
        if (h->w[i].pair)
            items[k++] = (zmq_pollitem_t){.socket = h->w[i].pair, .events = ZMQ_POLLIN};
    return k;
}

void lugri_handshake_log_handle(lugri_handshake_log *h, int max)
{
    if (!h)
        return;
    for (int i = 0; i < h->n; i++)
        for (int k = 0; h->w[i].pair && k < max && s_read_one(h, &h->w[i]); k++)
            ;
    s_summary(h, s_second());
    s_limited_summaries(h);
}

void lugri_handshake_log_destroy(lugri_handshake_log **hp)
{
    if (!hp || !*hp)
        return;
    lugri_handshake_log *h = *hp;
    for (int i = 0; i < h->n; i++) {
        s_watch *w = &h->w[i];
        /* stop libzmq's side first: its I/O thread must never wait on a PAIR nobody reads */
        zmq_socket_monitor(w->sock, NULL, 0);
        if (w->pair) {
            while (s_read_one(h, w))
                ;
            zmq_close(w->pair);
        }
    }
    if (h->unlogged)
        s_summary(h, h->second + 1);
    free(h);
    *hp = NULL;
}
