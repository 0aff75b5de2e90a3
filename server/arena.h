/* arena.h: a bump allocator for building one reply. The protobuf-c messages of a reply point
 * into it; lugre_arena_reset() frees them all at once after the reply is packed. */
#ifndef LUGRE_SERVER_ARENA_H
#define LUGRE_SERVER_ARENA_H

#include <stddef.h>

typedef struct lugre_arena_chunk lugre_arena_chunk;

typedef struct lugre_arena {
    lugre_arena_chunk *head; /* owned; the first chunk is kept across resets */
    size_t limit;            /* total bytes it may hold, 0: unlimited */
    size_t used;             /* bytes handed out since the last reset */
} lugre_arena;

void lugre_arena_init(lugre_arena *a, size_t limit);
/* Zeroed, 16-byte aligned memory; NULL when out of memory or past the limit. */
void *lugre_arena_alloc(lugre_arena *a, size_t size);
/* n elements of size bytes, checking the multiplication; NULL as above. */
void *lugre_arena_calloc(lugre_arena *a, size_t n, size_t size);
char *lugre_arena_strdup(lugre_arena *a, const char *s);
/* Frees every allocation; keeps the first chunk for the next reply. */
void lugre_arena_reset(lugre_arena *a);
void lugre_arena_free(lugre_arena *a);

#define LUGRE_ARENA_NEW(a, type) ((type *)lugre_arena_alloc((a), sizeof(type)))

#endif
