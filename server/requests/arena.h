/* arena.h: a bump allocator for building one reply. The protobuf-c messages of a reply point
 * into it; lugri_arena_reset() frees them all at once after the reply is packed. */
#ifndef LUGRI_SERVER_ARENA_H
#define LUGRI_SERVER_ARENA_H

#include <stddef.h>

typedef struct lugri_arena_chunk lugri_arena_chunk;

typedef struct lugri_arena {
    lugri_arena_chunk *head; /* owned; the first chunk is kept across resets */
    size_t limit;            /* total bytes it may hold, 0: unlimited */
    size_t used;             /* bytes handed out since the last reset */
} lugri_arena;

void lugri_arena_init(lugri_arena *a, size_t limit);
/* Zeroed, 16-byte aligned memory; NULL when out of memory or past the limit. */
void *lugri_arena_alloc(lugri_arena *a, size_t size);
/* n elements of size bytes, checking the multiplication; NULL as above. */
void *lugri_arena_calloc(lugri_arena *a, size_t n, size_t size);
char *lugri_arena_strdup(lugri_arena *a, const char *s);
/* Frees every allocation; keeps the first chunk for the next reply. */
void lugri_arena_reset(lugri_arena *a);
void lugri_arena_free(lugri_arena *a);

#define LUGRI_ARENA_NEW(a, type) ((type *)lugri_arena_alloc((a), sizeof(type)))

#endif
