/* stream.c: see stream.h. A flush points the TraceBatch columns straight into the ring (no
 * copy), packs into the sink's scratch buffer and hands both frames to the sink. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"
#include "stream.h"

uint32_t lugri_stream_hwm(uint64_t queue_bytes, uint32_t pub_hwm)
{
    uint64_t hwm = queue_bytes / LUGRI_STREAM_MSG_MAX;
    if (hwm < 1)
        hwm = 1;
    return hwm < pub_hwm ? (uint32_t)hwm : (pub_hwm ? pub_hwm : 1);
}

int lugri_stream_topic(char *buf, size_t len, uint32_t session_id)
{
    return snprintf(buf, len, "s/%u/", session_id);
}

int lugri_stream_new(lugri_stream **out, uint32_t batch, uint64_t start_seq)
{
    *out = NULL;
    if (batch == 0)
        return LUGRE_EINVAL;
    lugri_stream *st = calloc(1, sizeof *st);
    if (!st)
        return LUGRE_ENOMEM;
    st->batch = batch;
    st->unpublished = start_seq;
    *out = st;
    return LUGRE_OK;
}

void lugri_stream_destroy(lugri_stream **sp)
{
    if (!sp || !*sp)
        return;
    free(*sp);
    *sp = NULL;
}

void lugri_stream_event(lugri_stream *st, const lugre_event *e, uint64_t step)
{
    if (st->n_events < LUGRI_STREAM_EVENTS) {
        st->events[st->n_events].e = *e;
        st->events[st->n_events].step = step;
        st->n_events++;
    } else {
        st->events_dropped++;
    }
}

uint64_t lugri_stream_pending(const lugri_stream *st, const lugri_ring *ring)
{
    return ring->next_seq > st->unpublished ? ring->next_seq - st->unpublished : 0;
}

static void s_point_columns(Lugre__V1__TraceBatch *tb, const lugri_ring *r, size_t idx, size_t n)
{
    double **cols[LUGRI_NCOLS] = {&tb->t, &tb->x,        &tb->v,  &tb->z,
                                  &tb->l, &tb->friction, &tb->vp, &tb->u};
    size_t *counts[LUGRI_NCOLS] = {&tb->n_t, &tb->n_x,        &tb->n_v,  &tb->n_z,
                                   &tb->n_l, &tb->n_friction, &tb->n_vp, &tb->n_u};
    for (int c = 0; c < LUGRI_NCOLS; c++) {
        *cols[c] = n ? r->col[c] + idx : NULL;
        *counts[c] = n;
    }
}

static int s_send(lugri_sink *sink, const char *topic, const Lugre__V1__TraceBatch *tb)
{
    size_t need = lugre__v1__trace_batch__get_packed_size(tb);
    if (need > sink->cap) {
        size_t cap = sink->cap ? sink->cap : 4096;
        while (cap < need)
            cap *= 2;
        uint8_t *nb = realloc(sink->buf, cap);
        if (!nb)
            return LUGRE_ENOMEM;
        sink->buf = nb;
        sink->cap = cap;
    }
    size_t len = lugre__v1__trace_batch__pack(tb, sink->buf);
    if (sink->send)
        (void)sink->send(sink->ud, topic, strlen(topic), sink->buf, len);
    return LUGRE_OK;
}

int lugri_stream_flush(lugri_stream *st, const lugri_ring *ring, uint32_t session_id,
                       uint32_t config_version, lugri_sink *sink)
{
    char topic[24];
    lugri_stream_topic(topic, sizeof topic, session_id);
    int sent = 0;
    /* each event travels once, with the message that holds its step's sample */
    Lugre__V1__Event evs[LUGRI_STREAM_EVENTS], *evp[LUGRI_STREAM_EVENTS];
    Lugre__V1__State evst[LUGRI_STREAM_EVENTS];
    for (uint32_t i = 0; i < st->n_events; i++) {
        const lugri_stream_ev *se = &st->events[i];
        lugre__v1__event__init(&evs[i]);
        lugre__v1__state__init(&evst[i]);
        evst[i].x = se->e.s.x, evst[i].l = se->e.s.l, evst[i].v = se->e.s.v, evst[i].z = se->e.s.z;
        evs[i].t = se->e.t;
        evs[i].kind = (Lugre__V1__EventKind)se->e.kind;
        evs[i].direction = se->e.direction;
        evs[i].state = &evst[i];
        evs[i].step_index = se->step;
        evp[i] = &evs[i];
    }
    uint32_t ev = 0; /* the first event not yet sent */
    uint32_t per_msg = st->batch < LUGRI_STREAM_MAX_SAMPLES ? st->batch : LUGRI_STREAM_MAX_SAMPLES;
    while (st->unpublished < ring->next_seq || ev < st->n_events || st->events_dropped > 0) {
        /* what the ring no longer holds (overwritten, or cut by a Restore) cannot be sent:
         * it cannot happen while cap >= batch and a cut follows a flush; counted if it does */
        uint64_t held = lugri_ring_first_held(ring, st->unpublished);
        st->skipped += held - st->unpublished;
        st->unpublished = held;
        size_t idx = 0;
        size_t n = lugri_ring_span(ring, st->unpublished, per_msg, &idx);
        /* one configuration version per batch */
        for (size_t i = 1; i < n; i++)
            if (ring->version[idx + i] != ring->version[idx]) {
                n = i;
                break;
            }
        Lugre__V1__TraceBatch tb;
        lugre__v1__trace_batch__init(&tb);
        tb.session_id = session_id;
        tb.first_seq = st->unpublished;
        tb.step_index = n ? ring->step[idx + n - 1] : 0;
        tb.config_version = n ? ring->version[idx] : config_version;
        s_point_columns(&tb, ring, idx, n);
        /* the events up to this message's last step; the last message takes the rest */
        uint32_t ev_end = ev;
        if (!n || st->unpublished + n >= ring->next_seq)
            ev_end = st->n_events;
        else
            while (ev_end < st->n_events && st->events[ev_end].step <= tb.step_index)
                ev_end++;
        tb.n_events = ev_end - ev;
        tb.events = tb.n_events ? evp + ev : NULL;
        tb.events_dropped = st->events_dropped;
        tb.deadline_misses = st->deadline_misses;
        if (!n && tb.n_events) /* events alone: name the step of the last one */
            tb.step_index = st->events[ev_end - 1].step;
        int rc = s_send(sink, topic, &tb);
        if (rc != LUGRE_OK) { /* the unsent events stay for the next flush */
            memmove(st->events, st->events + ev, (st->n_events - ev) * sizeof st->events[0]);
            st->n_events -= ev;
            return rc;
        }
        ev = ev_end;
        st->events_dropped = 0;
        st->unpublished += n;
        st->published += n;
        st->batches++;
        sent++;
    }
    st->n_events = 0;
    return sent;
}

int lugri_stream_read(const lugri_ring *ring, uint32_t session_id, uint64_t from, size_t max,
                      Lugre__V1__TraceBatch *tb, lugri_arena *a)
{
    lugre__v1__trace_batch__init(tb);
    tb->session_id = session_id;
    uint64_t held = lugri_ring_first_held(ring, from); /* past what was overwritten or cut */
    if (from < held) {
        tb->lost = held - from;
        from = held;
    }
    tb->first_seq = from;
    /* up to the ring's end, or to a cut that follows */
    uint64_t end = from < ring->cut_from ? ring->cut_from : ring->next_seq;
    uint64_t avail = end > from ? end - from : 0;
    size_t n = avail < max ? (size_t)avail : max;
    if (n == 0)
        return LUGRE_OK;
    double *cols = lugri_arena_calloc(a, n * LUGRI_NCOLS, sizeof(double));
    if (!cols)
        return LUGRE_ENOMEM;
    double **dst[LUGRI_NCOLS] = {&tb->t, &tb->x,        &tb->v,  &tb->z,
                                 &tb->l, &tb->friction, &tb->vp, &tb->u};
    size_t *counts[LUGRI_NCOLS] = {&tb->n_t, &tb->n_x,        &tb->n_v,  &tb->n_z,
                                   &tb->n_l, &tb->n_friction, &tb->n_vp, &tb->n_u};
    size_t done = 0;
    while (done < n) {
        size_t idx;
        size_t k = lugri_ring_span(ring, from + done, n - done, &idx);
        for (int c = 0; c < LUGRI_NCOLS; c++)
            memcpy(cols + (size_t)c * n + done, ring->col[c] + idx, k * sizeof(double));
        tb->step_index = ring->step[idx + k - 1];
        tb->config_version = ring->version[idx + k - 1];
        done += k;
    }
    for (int c = 0; c < LUGRI_NCOLS; c++) {
        *dst[c] = cols + (size_t)c * n;
        *counts[c] = n;
    }
    return LUGRE_OK;
}
