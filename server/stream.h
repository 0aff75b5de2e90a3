/* stream.h: trace batching for the PUB socket. Samples live in the session's ring; the stream
 * remembers the first sequence number not yet published and the events since the last batch,
 * and turns [unpublished, ring.next_seq) into TraceBatch messages of at most `batch` samples
 * (split where the ring wraps and where the configuration version changes). The bytes go to a
 * sink: the stream knows no socket. */
#ifndef LUGRI_SERVER_STREAM_H
#define LUGRI_SERVER_STREAM_H

#include <stddef.h>
#include <stdint.h>

#include "arena.h"
#include "lugre/sim.h"
#include "lugre/v1/lugre.pb-c.h"
#include "ring.h"

/* Where published batches go. send() gets the topic frame and the TraceBatch frame; buf is
 * scratch for packing, owned by whoever owns the sink (grown by the stream as needed). */
typedef struct lugri_sink {
    int (*send)(void *ud, const void *topic, size_t topic_len, const void *data, size_t len);
    void *ud;
    uint8_t *buf;
    size_t cap;
} lugri_sink;

#define LUGRI_STREAM_EVENTS 64 /* events kept between batches; more are counted as dropped */

/* The largest TraceBatch the daemon publishes, so that --stream-queue (bytes a subscriber's
 * queue may hold) turns into a high-water mark in messages: a session's batch goes out as
 * consecutive messages of at most LUGRI_STREAM_MAX_SAMPLES samples (8 doubles, 64 bytes a
 * sample: 24 KiB), with at most LUGRI_STREAM_EVENTS events (under 70 bytes each) and the
 * header: under LUGRI_STREAM_MSG_MAX bytes (test_stream checks it at the worst case). */
#define LUGRI_STREAM_MAX_SAMPLES 384
#define LUGRI_STREAM_MSG_MAX     (32u * 1024u)

typedef struct lugri_stream_ev {
    lugre_event e;
    uint64_t step; /* step index after the step that saw it */
} lugri_stream_ev;

typedef struct lugri_stream {
    uint32_t batch;       /* samples per TraceBatch */
    uint64_t unpublished; /* sequence number of the first sample not yet published */
    uint64_t published;   /* samples published */
    uint64_t batches;     /* messages published */
    uint64_t skipped;     /* samples overwritten in the ring before they were published */
    uint32_t n_events, events_dropped;
    uint64_t deadline_misses; /* the session's, carried in every batch (session.c sets it) */
    lugri_stream_ev events[LUGRI_STREAM_EVENTS];
} lugri_stream;

/* The PUB socket's ZMQ_SNDHWM for --stream-queue queue_bytes and --pub-hwm pub_hwm:
 * max(1, queue_bytes / LUGRI_STREAM_MSG_MAX), at most pub_hwm. */
uint32_t lugri_stream_hwm(uint64_t queue_bytes, uint32_t pub_hwm);

/* The PUB topic of a session: "s/<id>/" (the slash keeps s/1/ from matching s/12/). */
int lugri_stream_topic(char *buf, size_t len, uint32_t session_id);

int lugri_stream_new(lugri_stream **out, uint32_t batch, uint64_t start_seq);
void lugri_stream_destroy(lugri_stream **sp);

void lugri_stream_event(lugri_stream *st, const lugre_event *e, uint64_t step);
/* Samples in the ring not yet published. */
uint64_t lugri_stream_pending(const lugri_stream *st, const lugri_ring *ring);
/* Publishes everything pending (and the pending events, even with no samples), in messages of
 * at most min(batch, LUGRI_STREAM_MAX_SAMPLES) samples with consecutive first_seq; an event
 * goes with the first message whose last sample's step is at or past the event's step (the
 * last message takes the rest). Returns the
 * number of messages sent, or a negative lugre_err (ENOMEM; a send failure counts as sent:
 * PUB drops when a subscriber is slow, as PUB does). */
int lugri_stream_flush(lugri_stream *st, const lugri_ring *ring, uint32_t session_id,
                       uint32_t config_version, lugri_sink *sink);

/* Copies up to max samples from seq `from` into tb (columns taken from the arena), for
 * ReadTrace: samples older than the ring are counted in tb->lost. */
int lugri_stream_read(const lugri_ring *ring, uint32_t session_id, uint64_t from, size_t max,
                      Lugre__V1__TraceBatch *tb, lugri_arena *a);

#endif
