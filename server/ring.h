/* ring.h: the trace ring buffer of one session. Samples are stored as columns (t, x, v, z, l,
 * F, vp, u, step, config version) so a TraceBatch can point straight into them. Every sample
 * pushed gets the next sequence number; sequence numbers never repeat and have no gaps. A cut
 * (a Restore into the session) drops the newest run of samples from the ring: their numbers
 * stay used, and a read of them finds them gone, as if they had been overwritten. */
#ifndef LUGRI_SERVER_RING_H
#define LUGRI_SERVER_RING_H

#include <stddef.h>
#include <stdint.h>

enum {
    LUGRI_COL_T,
    LUGRI_COL_X,
    LUGRI_COL_V,
    LUGRI_COL_Z,
    LUGRI_COL_L,
    LUGRI_COL_F,
    LUGRI_COL_VP,
    LUGRI_COL_U,
    LUGRI_NCOLS
};

typedef struct lugri_ring_sample {
    double col[LUGRI_NCOLS];
    uint64_t step;    /* step index after the step that produced it */
    uint32_t version; /* configuration version the step ran with */
} lugri_ring_sample;

typedef struct lugri_ring {
    uint32_t cap;
    uint64_t next_seq;  /* sequence number of the next sample */
    uint64_t start_seq; /* the first sequence number this ring ever held (restored
                           sessions continue their numbering: nothing before it) */
    uint64_t cut_from;  /* [cut_from, cut_to): samples a cut dropped (none: equal) */
    uint64_t cut_to;
    double *col[LUGRI_NCOLS]; /* cap entries each, one allocation (col[0]) owns all */
    uint64_t *step;
    uint32_t *version;
} lugri_ring;

/* Bytes a ring of cap samples takes (what Stats reports apart from session memory). */
size_t lugri_ring_bytes_for(uint32_t cap);

int lugri_ring_new(lugri_ring **out, uint32_t cap);
void lugri_ring_destroy(lugri_ring **rp);

void lugri_ring_push(lugri_ring *r, const lugri_ring_sample *s);
/* An empty ring whose next sample gets sequence number seq (a session restored from disk). */
void lugri_ring_start_at(lugri_ring *r, uint64_t seq);
/* The oldest sequence number still held. */
uint64_t lugri_ring_oldest(const lugri_ring *r);
/* The first sequence number >= from still held (next_seq when none is). */
uint64_t lugri_ring_first_held(const lugri_ring *r, uint64_t from);
/* Samples from seq `from` (>= oldest, <= next) stored contiguously, at most max; *index gets
 * the storage index of the first. 0 when `from` is not held (before oldest, or cut). */
size_t lugri_ring_span(const lugri_ring *r, uint64_t from, size_t max, size_t *index);
/* Drops the newest samples whose t is after t (the branch a Restore to time t abandons), so
 * that t reads monotone across the restore point; the next sample still gets next_seq. An
 * older cut still held is merged, or, when samples lie between the two, everything up to its
 * end is dropped as well (one cut at a time). Returns the number of samples dropped. */
uint64_t lugri_ring_cut_after(lugri_ring *r, double t);

#endif
