/* arena.c: chunks of at least 16 KiB, linked newest first. A typical reply fits in the first
 * chunk, so building replies allocates nothing once the server is warm. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "arena.h"

#define CHUNK_MIN (16u * 1024u)
#define ALIGN     16u

struct lugre_arena_chunk {
    lugre_arena_chunk *next;
    size_t size, used;
    _Alignas(16) unsigned char data[];
};

void lugre_arena_init(lugre_arena *a, size_t limit)
{
    a->head = NULL;
    a->limit = limit;
    a->used = 0;
}

void *lugre_arena_alloc(lugre_arena *a, size_t size)
{
    size_t need = (size + ALIGN - 1) & ~(size_t)(ALIGN - 1);
    if (need < size || (a->limit && a->used + need > a->limit))
        return NULL;
    lugre_arena_chunk *c = a->head;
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

void *lugre_arena_calloc(lugre_arena *a, size_t n, size_t size)
{
    if (size && n > SIZE_MAX / size)
        return NULL;
    size_t total = n * size;
    return lugre_arena_alloc(a, total ? total : 1);
}

char *lugre_arena_strdup(lugre_arena *a, const char *s)
{
    if (!s)
        s = "";
    size_t n = strlen(s) + 1;
    char *d = lugre_arena_alloc(a, n);
    if (d)
        memcpy(d, s, n);
    return d;
}

void lugre_arena_reset(lugre_arena *a)
{
    /* keep the oldest chunk (the tail): it has the base size */
    lugre_arena_chunk *c = a->head, *keep = NULL;
    while (c) {
        lugre_arena_chunk *next = c->next;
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

void lugre_arena_free(lugre_arena *a)
{
    lugre_arena_chunk *c = a->head;
    while (c) {
        lugre_arena_chunk *next = c->next;
        free(c);
        c = next;
    }
    a->head = NULL;
    a->used = 0;
}
