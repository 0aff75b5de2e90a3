/* workers.h: a fixed pool of threads for a parallel for over independent items (BatchStep's
 * sessions). The loop's thread takes part, so a pool of n threads runs n - 1 of its own; with
 * one thread (or none) everything runs in the caller, in order. Items must not share
 * anything a thread writes: here, each item is one session's simulator (sim/ is pure). */
#ifndef LUGRI_SERVER_WORKERS_H
#define LUGRI_SERVER_WORKERS_H

#include <stddef.h>

typedef struct lugri_workers lugri_workers;

/* threads in all, the caller's included: 0 means the CPUs this process may run on (at most
 * LUGRI_WORKERS_MAX). *out is NULL for one thread. LUGRE_OK or LUGRE_ENOMEM; when the system
 * starts fewer threads than asked, LUGRE_OK with those, and err says so (else err is ""). */
#define LUGRI_WORKERS_MAX   64
#define LUGRI_WORKERS_STACK (1u << 20) /* bytes of stack per pool thread */
int lugri_workers_new(lugri_workers **out, unsigned threads, char *err, size_t errlen);
void lugri_workers_destroy(lugri_workers **w);
/* Threads in all, the caller's included (1 for NULL). */
unsigned lugri_workers_threads(const lugri_workers *w);
/* fn(ctx, i) for every i in [0, n), on the pool and the calling thread; returns when all are
 * done. Not reentrant: one call at a time, from one thread. */
void lugri_workers_for(lugri_workers *w, size_t n, void (*fn)(void *ctx, size_t i), void *ctx);

#endif
