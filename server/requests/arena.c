/* arena.c: chunks of at least 16 KiB, linked newest first. A typical reply fits in the first
 * chunk, so building replies allocates nothing once the server is warm. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "arena.h"

#define CHUNK_MIN (16u * 1024u)
#define ALIGN     16u

struct lugri_arena_chunk {
    lugri_arena_chunk *next;
    size_t size, used;
    _Alignas(16) unsigned char data[];
};

void lugri_arena_init(lugri_arena *a, size_t limit)
{
    a->head = NULL;
    a->limit = limit;
    a->used = 0;
}

void *lugri_arena_alloc(lugri_arena *a, size_t size)
{
    size_t need = (size + ALIGN - 1) & ~(size_t)(ALIGN - 1);
    if (need < size || (a->limit && a->used + need > a->limit))
        return NULL;
    lugri_arena_chunk *c = a->head;
    if (!c || c->size - c->used < need) {
        size_t sz = need > CHUNK_MIN ? need : CHUNK_MIN;
        c = malloc(sizeof *c + sz);
        if (!c)
            return NULL;
        c->size = sz;
        c->used = 0;
        c->next = a->head;
        a->head = c;
    }
    void *p = c->data + c->used;
    c->used += need;
    a->used += need;
    memset(p, 0, size);
    return p;
}

void *lugri_arena_calloc(lugri_arena *a, size_t n, size_t size)
{
    if (size && n > SIZE_MAX / size)
        return NULL;
    size_t total = n * size;
    return lugri_arena_alloc(a, total ? total : 1);
}

char *lugri_arena_strdup(lugri_arena *a, const char *s)
{
    if (!s)
        s = "";
    size_t n = strlen(s) + 1;
    char *d = lugri_arena_alloc(a, n);
    if (d)
        memcpy(d, s, n);
    return d;
}

void lugri_arena_reset(lugri_arena *a)
{
    /* keep the oldest chunk (the tail): it has the base size */
    lugri_arena_chunk *c = a->head, *keep = NULL;
    while (c) {
        lugri_arena_chunk *next = c->next;
        if (!next && c->size == CHUNK_MIN) {
            keep = c;
        } else {
            free(c);
        }
        c = next;
    }
    if (keep) {
        keep->used = 0;
        keep->next = NULL;
    }
    a->head = keep;
    a->used = 0;
}

void lugri_arena_free(lugri_arena *a)
{
    lugri_arena_chunk *c = a->head;
    while (c) {
        lugri_arena_chunk *next = c->next;
        free(c);
        c = next;
    }
    a->head = NULL;
    a->used = 0;
}
