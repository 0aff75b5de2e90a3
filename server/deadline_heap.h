/* deadline_heap.h: a binary min-heap of deadlines, intrusive: each item embeds a
 * lugre_deadline node (its time and its place in the heap), so moving or removing an item is
 * O(log n) with no search and no allocation. The heap holds pointers it does not own; memory
 * is taken only by lugre_deadline_heap_reserve(), so push never fails after a reserve.
 * The real-time sessions' next step times live here (registry.c). */
#ifndef LUGRE_SERVER_DEADLINE_HEAP_H
#define LUGRE_SERVER_DEADLINE_HEAP_H

#include <stddef.h>
#include <stdint.h>

#define LUGRE_DEADLINE_NONE ((size_t)-1) /* idx of a node that is in no heap */

typedef struct lugre_deadline {
    int64_t due_ns; /* CLOCK_MONOTONIC [ns] */
    uint64_t seq;   /* ties: the one pushed earlier goes first (round robin at equal times) */
    size_t idx;     /* place in the heap, LUGRE_DEADLINE_NONE when out */
} lugre_deadline;

typedef struct lugre_deadline_heap {
    lugre_deadline **v; /* owned array of borrowed nodes */
    size_t n, cap;
    uint64_t next_seq;
} lugre_deadline_heap;

void lugre_deadline_init(lugre_deadline *d);
void lugre_deadline_heap_init(lugre_deadline_heap *h);
void lugre_deadline_heap_free(lugre_deadline_heap *h);
/* Room for at least n nodes; LUGRE_ENOMEM (the heap unchanged) or LUGRE_OK. */
int lugre_deadline_heap_reserve(lugre_deadline_heap *h, size_t n);
/* Inserts d at due_ns, or moves it there when it is in already. LUGRE_ENOMEM only when no
 * room was reserved. */
int lugre_deadline_heap_set(lugre_deadline_heap *h, lugre_deadline *d, int64_t due_ns);
/* Takes d out (nothing when it is in no heap). */
void lugre_deadline_heap_remove(lugre_deadline_heap *h, lugre_deadline *d);
/* The earliest node, NULL when empty. */
lugre_deadline *lugre_deadline_heap_top(const lugre_deadline_heap *h);

#endif
