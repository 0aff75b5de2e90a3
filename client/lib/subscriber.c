/* subscriber.c: the stream subscriber: a SUB socket on "s/<id>/" topics, TraceBatch decoding,
 * the next expected sequence number per session, gaps filled with ReadTrace, samples handed
 * to the caller in order. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <zmq.h>

#include "client_internal.h"

#define S_BUF_SAMPLES 1024u
#define S_BUF_EVENTS  256u

typedef struct s_track {
    uint32_t id;
    int have_event;
    double last_event_t;
    int last_event_kind;
    lugre_subscriber_stats st;
} s_track;

struct lugre_subscriber {
    void *ctx;
    int own_ctx;
    void *sock;
    lugre_client *rpc; /* borrowed; NULL: gaps are only counted */
    lugre_subscriber_handler h;
    s_track *tracks;
    size_t n_tracks, cap_tracks;
    lugre_sample buf[S_BUF_SAMPLES];
    lugre_step_event ev[S_BUF_EVENTS];  /* events handed to the caller */
    lugre_step_event rev[S_BUF_EVENTS]; /* events as received */
    uint32_t fill_chunk;
    lugri_link link; /* is the daemon there (link.c) */
    char endpoint[256];
};

int lugre_subscriber_new(lugre_subscriber **out, const char *endpoint, lugre_client *rpc,
                         const lugre_subscriber_handler *h, void *zmq_ctx)
{
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.zmq_ctx = zmq_ctx;
    return lugre_subscriber_new_opts(out, endpoint, rpc, h, &o);
}

/* CURVE client options on the SUB socket: the keys of o, else those of rpc, else none. */
static int s_curve(void *sock, const lugre_client_opts *o, const lugre_client *rpc)
{
    const char *sk = o ? o->server_key : NULL, *pk = o ? o->public_key : NULL,
               *xk = o ? o->secret_key : NULL;
    if (!sk && !pk && !xk && rpc)
        lugri_client_curve_keys(rpc, &sk, &pk, &xk);
    if (!sk && !pk && !xk)
        return 0;
    if (!sk || !pk || !xk || strlen(sk) != 40 || strlen(pk) != 40 || strlen(xk) != 40)
        return -1;
    return zmq_setsockopt(sock, ZMQ_CURVE_SERVERKEY, sk, 40) == 0 &&
                   zmq_setsockopt(sock, ZMQ_CURVE_PUBLICKEY, pk, 40) == 0 &&
                   zmq_setsockopt(sock, ZMQ_CURVE_SECRETKEY, xk, 40) == 0
               ? 0
               : -1;
}

int lugre_subscriber_new_opts(lugre_subscriber **out, const char *endpoint, lugre_client *rpc,
                              const lugre_subscriber_handler *h, const lugre_client_opts *o)
{
    if (!out)
        return LUGRE_EINVAL;
    *out = NULL;
    if (!endpoint || !*endpoint)
        return LUGRE_EINVAL;
    void *zmq_ctx = o ? o->zmq_ctx : NULL;
    lugre_subscriber *s = calloc(1, sizeof *s);
    if (!s)
        return LUGRE_ENOMEM;
    s->rpc = rpc;
    if (h)
        s->h = *h;
    if (zmq_ctx) {
        s->ctx = zmq_ctx;
    } else {
        s->ctx = zmq_ctx_new();
        if (!s->ctx) {
            free(s);
            return LUGRE_EIO;
        }
        s->own_ctx = 1;
    }
    s->sock = zmq_socket(s->ctx, ZMQ_SUB);
    int linger = 0;
    int hwm = 100000;
    /* A SUB never sends after its subscriptions: when the daemon's end of the connection is
     * gone (reset, or a partition it gave up on), only heartbeats find that out; then the
     * socket reconnects and the next batch shows the gap. */
    snprintf(s->endpoint, sizeof s->endpoint, "%s", endpoint);
    if (!s->sock || zmq_setsockopt(s->sock, ZMQ_LINGER, &linger, sizeof linger) != 0 ||
        zmq_setsockopt(s->sock, ZMQ_RCVHWM, &hwm, sizeof hwm) != 0 ||
        lugri_link_heartbeats(s->sock) != 0 || s_curve(s->sock, o, rpc) != 0 ||
        lugri_link_attach(&s->link, s->ctx, s->sock) != 0 || zmq_connect(s->sock, endpoint) != 0) {
        int e = errno;
        lugre_subscriber_destroy(&s);
        return e == EINVAL || e == EPROTONOSUPPORT ? LUGRE_EINVAL : LUGRE_EIO;
    }
    *out = s;
    return LUGRE_OK;
}

void lugre_subscriber_destroy(lugre_subscriber **sp)
{
    if (!sp || !*sp)
        return;
    lugre_subscriber *s = *sp;
    if (s->sock) {
        lugri_link_detach(&s->link, s->sock);
        zmq_close(s->sock);
    }
    if (s->own_ctx)
        zmq_ctx_term(s->ctx);
    free(s->tracks);
    free(s);
    *sp = NULL;
}

void *lugre_subscriber_socket(lugre_subscriber *s)
{
    return s->sock;
}

int64_t lugre_subscriber_down_ms(lugre_subscriber *s)
{
    return lugri_link_down_ms(&s->link);
}

const char *lugre_subscriber_endpoint(const lugre_subscriber *s)
{
    return s->endpoint;
}

void lugre_subscriber_set_fill_chunk(lugre_subscriber *s, uint32_t max_samples)
{
    s->fill_chunk = max_samples;
}

static s_track *s_find(const lugre_subscriber *s, uint32_t id)
{
    for (size_t i = 0; i < s->n_tracks; i++)
        if (s->tracks[i].id == id)
            return &s->tracks[i];
    return NULL;
}

static int s_topic(char *buf, size_t len, uint32_t id)
{
    return snprintf(buf, len, "s/%u/", (unsigned)id);
}

int lugre_subscriber_add(lugre_subscriber *s, uint32_t session_id, uint64_t next_seq)
{
    if (s_find(s, session_id))
        return LUGRE_ESTATE;
    if (s->n_tracks == s->cap_tracks) {
        size_t cap = s->cap_tracks ? 2 * s->cap_tracks : 4;
        s_track *t = realloc(s->tracks, cap * sizeof *t);
        if (!t)
            return LUGRE_ENOMEM;
        s->tracks = t;
        s->cap_tracks = cap;
    }
    char topic[32];
    int n = s_topic(topic, sizeof topic, session_id);
    if (zmq_setsockopt(s->sock, ZMQ_SUBSCRIBE, topic, (size_t)n) != 0)
        return LUGRE_EIO;
    s_track *t = &s->tracks[s->n_tracks++];
    memset(t, 0, sizeof *t);
    t->id = session_id;
    t->st.next_seq = next_seq;
    return LUGRE_OK;
}

int lugre_subscriber_remove(lugre_subscriber *s, uint32_t session_id)
{
    s_track *t = s_find(s, session_id);
    if (!t)
        return LUGRE_ENOTFOUND;
    char topic[32];
    int n = s_topic(topic, sizeof topic, session_id);
    zmq_setsockopt(s->sock, ZMQ_UNSUBSCRIBE, topic, (size_t)n);
    *t = s->tracks[--s->n_tracks];
    return LUGRE_OK;
}

int lugre_subscriber_stats_get(const lugre_subscriber *s, uint32_t session_id,
                               lugre_subscriber_stats *out)
{
    const s_track *t = s_find(s, session_id);
    if (!t)
        return LUGRE_ENOTFOUND;
    *out = t->st;
    return LUGRE_OK;
}

/* Hands samples (already in order, starting at t->st.next_seq) to the caller. */
static void s_emit(lugre_subscriber *s, s_track *t, const lugre_sample *v, size_t n)
{
    if (n == 0)
        return;
    if (s->h.samples)
        s->h.samples(s->h.arg, t->id, v, n);
    t->st.next_seq += n;
    t->st.delivered += n;
}

/* Events each once, in time order: those not after the last one delivered are skipped. */
static void s_emit_events(lugre_subscriber *s, s_track *t, const lugre_step_event *in, size_t n)
{
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        const lugre_step_event *e = &in[i];
        if (t->have_event && (e->ev.t < t->last_event_t || (e->ev.t == t->last_event_t &&
                                                            (int)e->ev.kind == t->last_event_kind)))
            continue;
        t->have_event = 1;
        t->last_event_t = e->ev.t;
        t->last_event_kind = (int)e->ev.kind;
        s->ev[k++] = *e;
    }
    if (k && s->h.events)
        s->h.events(s->h.arg, t->id, s->ev, k);
}

/* The events of a stream batch, converted in chunks. */
static void s_emit_wire_events(lugre_subscriber *s, s_track *t, Lugre__V1__Event *const *w,
                               size_t n)
{
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        if (!w[i])
            continue;
        lugri_wire_event_from_msg(w[i], &s->rev[k++]);
        if (k == S_BUF_EVENTS) {
            s_emit_events(s, t, s->rev, k);
            k = 0;
        }
    }
    s_emit_events(s, t, s->rev, k);
}

static void s_mark_lost(s_track *t, uint64_t upto)
{
    if (upto > t->st.next_seq) {
        t->st.lost += upto - t->st.next_seq;
        t->st.next_seq = upto;
    }
}

/* Reads [next_seq, upto) from the session's ring with ReadTrace (to_end: up to the ring's end,
 * upto ignored) and delivers it; what the ring no longer has is counted as lost. */
static int s_read_ring(lugre_subscriber *s, s_track *t, uint64_t upto, int to_end)
{
    int rc = LUGRE_OK;
    for (;;) {
        if (!to_end && t->st.next_seq >= upto)
            break;
        if (!s->rpc) {
            if (!to_end)
                s_mark_lost(t, upto);
            break;
        }
        uint64_t want = S_BUF_SAMPLES;
        if (s->fill_chunk && s->fill_chunk < want)
            want = s->fill_chunk;
        if (!to_end && upto - t->st.next_seq < want)
            want = upto - t->st.next_seq;
        lugre_trace tr;
        memset(&tr, 0, sizeof tr);
        tr.samples = s->buf;
        tr.cap = (size_t)want;
        tr.events = s->rev;
        tr.events_cap = S_BUF_EVENTS;
        uint64_t from = t->st.next_seq;
        rc = lugre_client_read_trace(s->rpc, t->id, from, (uint32_t)want, &tr);
        if (rc != LUGRE_OK) {
            t->st.fill_errors++;
            if (!to_end)
                s_mark_lost(t, upto);
            break;
        }
        if (to_end)
            upto = tr.next_seq;
        /* The ring no longer holds [from, first_seq). */
        if (tr.first_seq > from)
            s_mark_lost(t, tr.first_seq < upto ? tr.first_seq : upto);
        size_t skip = 0;
        while (skip < tr.n && s->buf[skip].seq < t->st.next_seq)
            skip++;
        size_t take = 0;
        while (skip + take < tr.n && s->buf[skip + take].seq < upto &&
               s->buf[skip + take].seq == t->st.next_seq + take)
            take++;
        t->st.filled += take;
        s_emit(s, t, s->buf + skip, take);
        s_emit_events(s, t, s->rev, tr.n_events);
        if (take == 0) {
            /* Nothing more to read: whatever is still missing is gone. */
            if (!to_end)
                s_mark_lost(t, upto);
            break;
        }
    }
    return rc;
}

static void s_handle_batch(lugre_subscriber *s, const Lugre__V1__TraceBatch *b)
{
    s_track *t = s_find(s, b->session_id);
    if (!t)
        return;
    long len = lugri_wire_batch_length(b);
    if (len < 0) {
        t->st.malformed++;
        return;
    }
    t->st.batches++;
    if (b->first_seq > t->st.next_seq) {
        uint64_t from = t->st.next_seq;
        uint64_t lost0 = t->st.lost;
        t->st.gaps++;
        s_read_ring(s, t, b->first_seq, 0);
        if (s->h.gap)
            s->h.gap(s->h.arg, t->id, from, b->first_seq, t->st.lost - lost0);
    }
    size_t start = 0;
    if (t->st.next_seq > b->first_seq) {
        uint64_t d = t->st.next_seq - b->first_seq;
        start = d < (uint64_t)len ? (size_t)d : (size_t)len;
    }
    t->st.duplicates += start;
    for (size_t k = start; k < (size_t)len;) {
        size_t n = (size_t)len - k < S_BUF_SAMPLES ? (size_t)len - k : S_BUF_SAMPLES;
        lugri_wire_samples_from_msg(b, k, n, s->buf);
        s_emit(s, t, s->buf, n);
        k += n;
    }
    s_emit_wire_events(s, t, b->events, b->n_events);
}

/* Receives one two-frame stream message. 1: handled, 0: none waiting, <0: error. */
static int s_recv_one(lugre_subscriber *s)
{
    zmq_msg_t topic, body;
    zmq_msg_init(&topic);
    if (zmq_msg_recv(&topic, s->sock, ZMQ_DONTWAIT) < 0) {
        int e = errno;
        zmq_msg_close(&topic);
        return e == EAGAIN || e == EINTR ? 0 : LUGRE_EIO;
    }
    int more = zmq_msg_more(&topic);
    zmq_msg_close(&topic);
    if (!more)
        return 1; /* a topic without a body: nothing to do */
    zmq_msg_init(&body);
    if (zmq_msg_recv(&body, s->sock, 0) < 0) {
        zmq_msg_close(&body);
        return LUGRE_EIO;
    }
    more = zmq_msg_more(&body);
    Lugre__V1__TraceBatch *b =
        lugre__v1__trace_batch__unpack(NULL, zmq_msg_size(&body), zmq_msg_data(&body));
    zmq_msg_close(&body);
    while (more) { /* extra frames are not ours to interpret */
        zmq_msg_t extra;
        zmq_msg_init(&extra);
        if (zmq_msg_recv(&extra, s->sock, 0) < 0) {
            zmq_msg_close(&extra);
            break;
        }
        more = zmq_msg_more(&extra);
        zmq_msg_close(&extra);
    }
    if (!b) {
        /* Which session it was for is unknown; the gap it leaves is filled later. */
        for (size_t i = 0; i < s->n_tracks; i++)
            s->tracks[i].st.malformed++;
        return 1;
    }
    s_handle_batch(s, b);
    lugre__v1__trace_batch__free_unpacked(b, NULL);
    return 1;
}

int lugre_subscriber_poll(lugre_subscriber *s, int timeout_ms)
{
    /* the monitor's events wake the wait too: a follower hears of a lost daemon at once */
    zmq_pollitem_t item[2] = {{.socket = s->sock, .events = ZMQ_POLLIN},
                              {.socket = lugri_link_socket(&s->link), .events = ZMQ_POLLIN}};
    int n = zmq_poll(item, item[1].socket ? 2 : 1, timeout_ms);
    if (n < 0)
        return errno == EINTR ? 0 : LUGRE_EIO;
    lugri_link_drain(&s->link);
    int handled = 0;
    for (;;) {
        int rc = s_recv_one(s);
        if (rc < 0)
            return rc;
        if (rc == 0)
            break;
        handled++;
    }
    return handled;
}

int lugre_subscriber_catch_up(lugre_subscriber *s, uint32_t session_id)
{
    s_track *t = s_find(s, session_id);
    if (!t)
        return LUGRE_ENOTFOUND;
    if (!s->rpc)
        return LUGRE_ESTATE;
    uint64_t from = t->st.next_seq;
    uint64_t lost0 = t->st.lost;
    int rc = s_read_ring(s, t, 0, 1);
    if (t->st.lost > lost0) {
        t->st.gaps++;
        if (s->h.gap)
            s->h.gap(s->h.arg, t->id, from, from + (t->st.lost - lost0), t->st.lost - lost0);
    }
    return rc;
}
