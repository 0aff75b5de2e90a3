/* bridge_lugred.c: the lugred side of the bridge, one thread: List now and then to find the
 * sessions (advertised as channels) and see them go, Get for each new one (where its stream
 * stands, its stick threshold), the subscriber for the stream with ReadTrace filling gaps.
 * Samples pass the decimator, become lugre.v1.Sample messages and go to the hub (and the ZMQ
 * view). Samples the ring no longer held are counted as lost and told in a status message.
 * Between polls it answers the WebSocket side's backfill requests (bridge_backfill.c). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bridge_internal.h"
#include "clock.h"
#include "sample_msg.h"
#include "trace_mcap.h"

#define S_MAX_SESSIONS 1024
#define S_QUIET_S      0.3  /* a session silent this long has its ring read to the end */
#define S_CATCH_UP_S   0.5  /* at most this often */
#define S_TIME_EVERY_S 0.02 /* time messages at most 50 per second */
#define S_DOWN_AGAIN_S 2.0  /* lugred away: the pages are told again this often */
#define S_HUB_SPARE    4096 /* hub room a backfill leaves for the live samples */

typedef struct s_sess {
    uint32_t id;
    int alive; /* seen in the last List */
    sample_ctx ctx;
    bridge_decimator dec;
    char topic[40];
    double last_data, last_catch_up;
    uint64_t next; /* the seq the subscriber delivers next: a backfill reads up to it */
} s_sess;

struct bridge_lugred {
    lugre_client *c;
    bridge_opts o;
    bridge_hub *hub, *reqs;
    bridge_zmq *view;
    lugre_subscriber *sub;
    s_sess s[S_MAX_SESSIONS];
    size_t n;
    int pushed;    /* events since the last wake */
    double last_t; /* simulation time of the newest sample out */
    int have_t;
    double last_time_msg;
    int down;         /* lugred stopped answering, until it answers again */
    double down_said; /* when the pages were last told (pages that open later hear it too) */
    bridge_lugred_stats st;
};

static s_sess *s_find(bridge_lugred *b, uint32_t id)
{
    for (size_t i = 0; i < b->n; i++)
        if (b->s[i].id == id)
            return &b->s[i];
    return NULL;
}

static void s_push(bridge_lugred *b, const hub_event *e)
{
    if (bridge_hub_push(b->hub, e) != 0)
        b->st.hub_dropped++;
    b->pushed++;
}

static void s_status(bridge_lugred *b, int level, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void s_status(bridge_lugred *b, int level, const char *fmt, ...)
{
    hub_event e = {.kind = HUB_STATUS, .level = (uint8_t)level};
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf((char *)e.data, sizeof e.data, fmt, ap);
    va_end(ap);
    e.len = (uint16_t)(n < 0 ? 0 : n >= (int)sizeof e.data ? (int)sizeof e.data - 1 : n);
    s_push(b, &e);
}

static void s_on_samples(void *arg, uint32_t id, const lugre_sample *x, size_t n)
{
    bridge_lugred *b = arg;
    s_sess *s = s_find(b, id);
    if (!s)
        return;
    s->last_data = lugri_mono_s();
    s->next = x[n - 1].seq + 1;
    b->st.samples_in += n;
    for (size_t i = 0; i < n; i++) {
        if (!bridge_decimator_keep(&s->dec, x[i].t)) {
            b->st.decimated++;
            continue;
        }
        hub_event e = {.kind = HUB_MESSAGE, .channel = id, .ns = trace_mcap_time_ns(x[i].t)};
        e.len = (uint16_t)sample_msg_pack(&x[i], &s->ctx, e.data);
        s_push(b, &e);
        if (b->view)
            bridge_zmq_send(b->view, s->topic, e.data, e.len);
        b->st.samples_out++;
        b->last_t = x[i].t;
        b->have_t = 1;
    }
}

static void s_on_gap(void *arg, uint32_t id, uint64_t from, uint64_t to, uint64_t lost)
{
    bridge_lugred *b = arg;
    b->st.gaps++;
    if (!lost)
        return;
    b->st.lost += lost;
    s_status(
        b, 1, "session %u: %llu samples lost in [%llu, %llu): no longer in lugred's ring buffer",
        (unsigned)id, (unsigned long long)lost, (unsigned long long)from, (unsigned long long)to);
}

bridge_lugred *bridge_lugred_new(lugre_client *c, void *zmq_ctx, const bridge_opts *o,
                                 bridge_hub *hub, bridge_hub *reqs, bridge_zmq *view, char *err,
                                 size_t errlen)
{
    bridge_lugred *b = calloc(1, sizeof *b);
    if (!b) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    b->c = c;
    b->o = *o;
    b->hub = hub;
    b->reqs = reqs;
    b->view = view;
    lugre_subscriber_handler h = {.samples = s_on_samples, .gap = s_on_gap, .arg = b};
    int rc = lugre_subscriber_new(&b->sub, o->stream, c, &h, zmq_ctx);
    if (rc != LUGRE_OK) {
        snprintf(err, errlen, "stream %s: %s", o->stream, lugre_strerror(rc));
        free(b);
        return NULL;
    }
    return b;
}

/* A session seen for the first time: where its stream stands, then advertised. */
static void s_follow(bridge_lugred *b, const lugre_session_info *info)
{
    if (b->n == S_MAX_SESSIONS)
        return;
    lugre_session_detail d;
    if (lugre_client_get(b->c, info->id, &d) != LUGRE_OK)
        return; /* gone since the List: the next one tells */
    if (lugre_subscriber_add(b->sub, info->id, d.counters.next_seq) != LUGRE_OK)
        return;
    s_sess *s = &b->s[b->n++];
    memset(s, 0, sizeof *s);
    s->id = info->id;
    s->alive = 1;
    s->ctx.session_id = info->id;
    s->ctx.config_version = d.info.config_version;
    s->ctx.v_stick = sample_v_stick(&d);
    s->next = d.counters.next_seq;
    bridge_decimator_init(&s->dec, b->o.max_rate);
    snprintf(s->topic, sizeof s->topic, BRIDGE_TOPIC_FMT, (unsigned)info->id);
    s->last_data = s->last_catch_up = lugri_mono_s();
    hub_event e = {.kind = HUB_ADVERTISE, .channel = info->id};
    char desc[HUB_DATA_MAX], label[65], preset[65];
    snprintf(label, sizeof label, "%s", d.info.label);
    snprintf(preset, sizeof preset, "%s", d.info.preset);
    for (char *p = label; *p; p++) /* a label's own line breaks would start lines of ours */
        if ((unsigned char)*p < 0x20)
            *p = ' ';
    for (char *p = preset; *p; p++)
        if ((unsigned char)*p < 0x20)
            *p = ' ';
    int n = snprintf(desc, sizeof desc, "%s\nlabel=%s\npreset=%s", s->topic, label, preset);
    e.len = (uint16_t)(n < 0 ? 0 : n >= (int)sizeof desc ? (int)sizeof desc - 1 : n);
    memcpy(e.data, desc, e.len);
    s_push(b, &e);
    b->st.sessions_seen++;
}

static int s_discover(bridge_lugred *b)
{
    lugre_session_info *v = NULL;
    size_t n = 0;
    int rc = lugre_client_list(b->c, &v, &n);
    if (rc != LUGRE_OK)
        return rc;
    for (size_t i = 0; i < b->n; i++)
        b->s[i].alive = 0;
    for (size_t k = 0; k < n; k++) {
        s_sess *s = s_find(b, v[k].id);
        if (s) {
            s->alive = 1;
            s->ctx.config_version = v[k].config_version;
        } else {
            s_follow(b, &v[k]);
        }
    }
    free(v);
    for (size_t i = 0; i < b->n;) {
        if (b->s[i].alive) {
            i++;
            continue;
        }
        lugre_subscriber_remove(b->sub, b->s[i].id);
        hub_event e = {.kind = HUB_UNADVERTISE, .channel = b->s[i].id};
        s_push(b, &e);
        b->s[i] = b->s[--b->n];
    }
    return LUGRE_OK;
}

/* The ring's tail of quiet sessions: a last batch published before our subscription reached
 * lugred would otherwise stay unseen until the session streams again. */
static void s_catch_up_quiet(bridge_lugred *b, double now)
{
    for (size_t i = 0; i < b->n; i++) {
        s_sess *s = &b->s[i];
        if (now - s->last_data >= S_QUIET_S && now - s->last_catch_up >= S_CATCH_UP_S) {
            s->last_catch_up = now;
            lugre_subscriber_catch_up(b->sub, s->id);
        }
    }
}

/* The backfill requests of the WebSocket side: the last --backfill samples before the
 * subscriber's next seq, then the end (also for a session not followed, or while lugred is
 * away: the client then starts with the live samples). */
static void s_serve_backfills(bridge_lugred *b)
{
    hub_event r[16];
    size_t n;
    while ((n = bridge_hub_drain(b->reqs, r, sizeof r / sizeof r[0])) > 0)
        for (size_t i = 0; i < n; i++) {
            s_sess *s = s_find(b, r[i].channel);
            hub_event end = {.kind = HUB_BACKFILL_END, .channel = r[i].channel, .req = r[i].req};
            /* a backfill the hub has no room for would crowd out the live samples */
            end.level = bridge_hub_room(b->hub) < b->o.backfill + S_HUB_SPARE;
            if (s && b->o.backfill && !b->down && !end.level) {
                uint64_t from = s->next > b->o.backfill ? s->next - b->o.backfill : 0;
                b->st.backfilled +=
                    bridge_backfill_read(b->c, b->hub, &s->ctx, from, s->next, b->o.max_rate,
                                         r[i].req, &b->st.hub_dropped);
            }
            b->st.backfills += !end.level;
            s_push(b, &end);
        }
}

/* lugred gone (a List timed out, or the stream's connection has been down too long) or back
 * (a List answered and the stream is up): told once each way, to the pages as a status and
 * on stderr. The bridge goes on either way: pages keep what they drew and follow again. */
static void s_daemon(bridge_lugred *b, int gone, int answered)
{
    const char *ep = b->o.server ? b->o.server : b->o.stream;
    if (gone && !b->down) {
        b->down = 1;
        b->down_said = lugri_mono_s();
        s_status(b, 2, LUGRE_STOPPED_ANSWERING, ep);
        fprintf(stderr, "lugre bridge: " LUGRE_STOPPED_ANSWERING "; waiting for it\n", ep);
    } else if (b->down && lugri_mono_s() - b->down_said >= S_DOWN_AGAIN_S) {
        b->down_said = lugri_mono_s();
        s_status(b, 2, LUGRE_STOPPED_ANSWERING, ep);
    } else if (answered && b->down && lugre_subscriber_down_ms(b->sub) == 0) {
        b->down = 0;
        s_status(b, 0, "lugred at %s answers again", ep);
        fprintf(stderr, "lugre bridge: lugred at %s answers again\n", ep);
    }
}

int bridge_lugred_run(bridge_lugred *self, volatile sig_atomic_t *stop)
{
    double next_list = 0;
    int rc = LUGRE_OK;
    while (!*stop) {
        double now = lugri_mono_s();
        if (now >= next_list) {
            int e = s_discover(self);
            s_daemon(self, e == LUGRE_ETIMEOUT, e == LUGRE_OK);
            next_list = lugri_mono_s() + self->o.list_every;
        }
        int e = lugre_subscriber_poll(self->sub, 20);
        if (e < 0 && e != LUGRE_ETIMEOUT) {
            fprintf(stderr, "lugre bridge: stream: %s\n", lugre_strerror(e));
            rc = e;
            break;
        }
        s_daemon(self, lugre_subscriber_down_ms(self->sub) >= LUGRE_CLIENT_DEAD_AFTER_MS, 0);
        now = lugri_mono_s();
        if (!self->down)
            s_catch_up_quiet(self, now); /* no ring to read while lugred is away */
        s_serve_backfills(self);
        if (self->have_t && now - self->last_time_msg >= S_TIME_EVERY_S) {
            hub_event t = {.kind = HUB_TIME, .ns = trace_mcap_time_ns(self->last_t)};
            s_push(self, &t);
            self->have_t = 0;
            self->last_time_msg = now;
        }
        if (self->pushed) {
            bridge_hub_wake(self->hub);
            self->pushed = 0;
        }
    }
    *stop = 1;
    bridge_hub_wake(self->hub);
    return rc;
}

void bridge_lugred_stats_get(const bridge_lugred *self, bridge_lugred_stats *out)
{
    *out = self->st;
}

void bridge_lugred_destroy(bridge_lugred **self_p)
{
    if (!self_p || !*self_p)
        return;
    lugre_subscriber_destroy(&(*self_p)->sub);
    free(*self_p);
    *self_p = NULL;
}
