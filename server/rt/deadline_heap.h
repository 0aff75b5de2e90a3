/* deadline_heap.h: a binary min-heap of deadlines, intrusive: each item embeds a
 * lugri_deadline node (its time and its place in the heap), so moving or removing an item is
 * O(log n) with no search and no allocation. The heap holds pointers it does not own; memory
 * is taken only by lugri_deadline_heap_reserve(), so push never fails after a reserve.
 * The real-time sessions' next step times live here (registry.c). */
#ifndef LUGRI_SERVER_DEADLINE_HEAP_H
#define LUGRI_SERVER_DEADLINE_HEAP_H

#include <stddef.h>
#include <stdint.h>

#define LUGRI_DEADLINE_NONE ((size_t)-1) /* idx of a node that is in no heap */

typedef struct lugri_deadline {
    int64_t due_ns; /* CLOCK_MONOTONIC [ns] */
    uint64_t seq;   /* ties: the one pushed earlier goes first (round robin at equal times) */
    size_t idx;     /* place in the heap, LUGRI_DEADLINE_NONE when out */
} lugri_deadline;

typedef struct lugri_deadline_heap {
    lugri_deadline **v; /* owned array of borrowed nodes */
    size_t n, cap;
    uint64_t next_seq;
} lugri_deadline_heap;

void lugri_deadline_init(lugri_deadline *d);
void lugri_deadline_heap_init(lugri_deadline_heap *h);
void lugri_deadline_heap_free(lugri_deadline_heap *h);
/* Room for at least n nodes; LUGRE_ENOMEM (the heap unchanged) or LUGRE_OK. */
int lugri_deadline_heap_reserve(lugri_deadline_heap *h, size_t n);
/* Inserts d at due_ns, or moves it there when it is in already. LUGRE_ENOMEM only when no
 * room was reserved. */
int lugri_deadline_heap_set(lugri_deadline_heap *h, lugri_deadline *d, int64_t due_ns);
/* Takes d out (nothing when it is in no heap). */
void lugri_deadline_heap_remove(lugri_deadline_heap *h, lugri_deadline *d);
/* The earliest node, NULL when empty. */
lugri_deadline *lugri_deadline_heap_top(const lugri_deadline_heap *h);

#endif
