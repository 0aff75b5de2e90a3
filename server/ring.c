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
}

uint64_t lugri_ring_oldest(const lugri_ring *r)
{
    uint64_t held = r->next_seq - r->start_seq;
    return held > r->cap ? r->next_seq - r->cap : r->start_seq;
}

size_t lugri_ring_span(const lugri_ring *r, uint64_t from, size_t max, size_t *index)
{
    uint64_t oldest = lugri_ring_oldest(r);
    if (from < oldest || from >= r->next_seq) {
        *index = 0;
        return 0;
    }
    size_t i = (size_t)(from % r->cap);
    uint64_t avail = r->next_seq - from;
    size_t n = avail < (uint64_t)(r->cap - i) ? (size_t)avail : (size_t)(r->cap - i);
    if (n > max)
        n = max;
    *index = i;
    return n;
}
