/* ring.c: fixed capacity, taken at creation; a push overwrites the oldest sample. */
#include <stdlib.h>

#include "lugre/error.h"
#include "ring.h"

#define PER_SAMPLE (LUGRI_NCOLS * sizeof(double) + sizeof(uint64_t) + sizeof(uint32_t))

size_t lugri_ring_bytes_for(uint32_t cap)
{
    return sizeof(lugri_ring) + (size_t)cap * PER_SAMPLE;
}

int lugri_ring_new(lugri_ring **out, uint32_t cap)
{
    *out = NULL;
    if (cap == 0)
        return LUGRE_EINVAL;
    lugri_ring *r = calloc(1, sizeof *r);
    unsigned char *mem = malloc((size_t)cap * PER_SAMPLE);
    if (!r || !mem) {
        free(r);
        free(mem);
        return LUGRE_ENOMEM;
    }
    r->cap = cap;
    /* doubles first, then the uint64 column, then the uint32 one: each stays aligned */
    for (int c = 0; c < LUGRI_NCOLS; c++)
        r->col[c] = (double *)(void *)(mem + (size_t)c * cap * sizeof(double));
    r->step = (uint64_t *)(void *)(mem + (size_t)LUGRI_NCOLS * cap * sizeof(double));
    r->version = (uint32_t *)(void *)(r->step + cap);
    *out = r;
    return LUGRE_OK;
}

void lugri_ring_destroy(lugri_ring **rp)
{
    if (!rp || !*rp)
        return;
    free((*rp)->col[0]);
    free(*rp);
    *rp = NULL;
}

void lugri_ring_push(lugri_ring *r, const lugri_ring_sample *s)
{
    size_t i = (size_t)(r->next_seq % r->cap);
    for (int c = 0; c < LUGRI_NCOLS; c++)
        r->col[c][i] = s->col[c];
    r->step[i] = s->step;
    r->version[i] = s->version;
    r->next_seq++;
}

void lugri_ring_start_at(lugri_ring *r, uint64_t seq)
{
    r->next_seq = r->start_seq = seq;
    r->cut_from = r->cut_to = 0;
}

/* The oldest before a cut is taken into account. */
static uint64_t s_oldest_stored(const lugri_ring *r)
{
    uint64_t held = r->next_seq - r->start_seq;
    return held > r->cap ? r->next_seq - r->cap : r->start_seq;
}

static int s_in_cut(const lugri_ring *r, uint64_t seq)
{
    return seq >= r->cut_from && seq < r->cut_to;
}

uint64_t lugri_ring_oldest(const lugri_ring *r)
{
    uint64_t o = s_oldest_stored(r);
    return s_in_cut(r, o) ? r->cut_to : o;
}

uint64_t lugri_ring_first_held(const lugri_ring *r, uint64_t from)
{
    uint64_t o = lugri_ring_oldest(r);
    if (from < o)
        from = o;
    if (s_in_cut(r, from))
        from = r->cut_to;
    return from < r->next_seq ? from : r->next_seq;
}

size_t lugri_ring_span(const lugri_ring *r, uint64_t from, size_t max, size_t *index)
{
    uint64_t oldest = lugri_ring_oldest(r);
    if (from < oldest || from >= r->next_seq || s_in_cut(r, from)) {
        *index = 0;
        return 0;
    }
    size_t i = (size_t)(from % r->cap);
    uint64_t avail = (from < r->cut_from ? r->cut_from : r->next_seq) - from;
    size_t n = avail < (uint64_t)(r->cap - i) ? (size_t)avail : (size_t)(r->cap - i);
    if (n > max)
        n = max;
    *index = i;
    return n;
}

uint64_t lugri_ring_cut_after(lugri_ring *r, double t)
{
    uint64_t oldest = lugri_ring_oldest(r), keep_to = r->next_seq;
    /* newest first: past the samples after t, skipping those an older cut dropped */
    while (keep_to > oldest) {
        uint64_t prev = keep_to - 1;
        if (s_in_cut(r, prev))
            keep_to = r->cut_from;
        else if (r->col[LUGRI_COL_T][prev % r->cap] > t)
            keep_to = prev;
        else
            break;
    }
    if (keep_to < oldest)
        keep_to = oldest;
    if (keep_to == r->next_seq)
        return 0;
    uint64_t dropped = 0;
    for (uint64_t q = keep_to; q < r->next_seq; q++)
        dropped += !s_in_cut(r, q);
    /* one cut at a time: an older one still stored is inside the new one (keep_to <= its
     * start), or samples lie between the two and everything up to its end goes too */
    int older = r->cut_to > r->cut_from && r->cut_to > s_oldest_stored(r);
    if (older && keep_to > r->cut_from)
        r->start_seq = r->cut_to;
    r->cut_from = keep_to;
    r->cut_to = r->next_seq;
    return dropped;
}
