/* ring.h: the trace ring buffer of one session. Samples are stored as columns (t, x, v, z, l,
 * F, vp, u, step, config version) so a TraceBatch can point straight into them. Every sample
 * pushed gets the next sequence number; sequence numbers never repeat and have no gaps. */
#ifndef LUGRE_SERVER_RING_H
#define LUGRE_SERVER_RING_H

#include <stddef.h>
#include <stdint.h>

enum {
    LUGRE_COL_T,
    LUGRE_COL_X,
    LUGRE_COL_V,
    LUGRE_COL_Z,
    LUGRE_COL_L,
    LUGRE_COL_F,
    LUGRE_COL_VP,
    LUGRE_COL_U,
    LUGRE_NCOLS
};

typedef struct lugre_ring_sample {
    double col[LUGRE_NCOLS];
    uint64_t step;    /* step index after the step that produced it */
    uint32_t version; /* configuration version the step ran with */
} lugre_ring_sample;

typedef struct lugre_ring {
    uint32_t cap;
    uint64_t next_seq;        /* sequence number of the next sample */
    uint64_t start_seq;       /* the first sequence number this ring ever held (restored
                                 sessions continue their numbering: nothing before it) */
    double *col[LUGRE_NCOLS]; /* cap entries each, one allocation (col[0]) owns all */
    uint64_t *step;
    uint32_t *version;
} lugre_ring;

/* Bytes a ring of cap samples takes (what Stats reports apart from session memory). */
size_t lugre_ring_bytes_for(uint32_t cap);

int lugre_ring_new(lugre_ring **out, uint32_t cap);
void lugre_ring_destroy(lugre_ring **rp);

void lugre_ring_push(lugre_ring *r, const lugre_ring_sample *s);
/* An empty ring whose next sample gets sequence number seq (a session restored from disk). */
void lugre_ring_start_at(lugre_ring *r, uint64_t seq);
/* The oldest sequence number still held. */
uint64_t lugre_ring_oldest(const lugre_ring *r);
/* Samples from seq `from` (>= oldest, <= next) stored contiguously, at most max; *index gets
 * the storage index of the first. */
size_t lugre_ring_span(const lugre_ring *r, uint64_t from, size_t max, size_t *index);

#endif
