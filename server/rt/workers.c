/* workers.c: the pool behind lugri_workers_for. A job is published under the mutex with a new
 * generation number; every thread (the caller's too) takes indices from one atomic counter
 * until they run out, and the caller returns once every pool thread has left the job, so
 * nothing of it is touched after the call. */
#define _GNU_SOURCE
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "lugre/error.h"
#include "workers.h"

/* A pool thread's own: its pool and its place in it. */
typedef struct s_slot {
    struct lugri_workers *w;
    unsigned idx;
} s_slot;

struct lugri_workers {
    pthread_mutex_t mu;
    pthread_cond_t start, done;
    pthread_t *th;
    s_slot *slot;
    unsigned nth;      /* pool threads (the caller's not counted) */
    unsigned want;     /* pool threads the current job wakes: the first `want` of them */
    unsigned busy;     /* pool threads still in the current job */
    unsigned long gen; /* job number: a pool thread starts when it changes */
    int stop;
    void (*fn)(void *ctx, size_t i);
    void *ctx;
    size_t n;
    atomic_size_t next;
};

static void s_take(lugri_workers *w)
{
    for (size_t i; (i = atomic_fetch_add_explicit(&w->next, 1, memory_order_relaxed)) < w->n;)
        w->fn(w->ctx, i);
}

static void *s_main(void *arg)
{
    s_slot *me = arg;
    lugri_workers *w = me->w;
    unsigned long seen = 0;
    pthread_mutex_lock(&w->mu);
    for (;;) {
        while (!w->stop && (w->gen == seen || me->idx >= w->want))
            pthread_cond_wait(&w->start, &w->mu);
        if (w->stop)
            break;
        seen = w->gen;
        pthread_mutex_unlock(&w->mu);
        s_take(w);
        pthread_mutex_lock(&w->mu);
        if (--w->busy == 0)
            pthread_cond_signal(&w->done);
    }
    pthread_mutex_unlock(&w->mu);
    return NULL;
}

static unsigned s_cpus(void)
{
    cpu_set_t set;
    if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0)
        return (unsigned)CPU_COUNT(&set);
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (unsigned)n : 1;
}

int lugri_workers_new(lugri_workers **out, unsigned threads, char *err, size_t errlen)
{
    *out = NULL;
    if (errlen)
        err[0] = '\0';
    if (threads == 0)
        threads = s_cpus();
    if (threads > LUGRI_WORKERS_MAX)
        threads = LUGRI_WORKERS_MAX;
    if (threads <= 1)
        return LUGRE_OK;
    lugri_workers *w = calloc(1, sizeof *w);
    if (!w || !(w->th = calloc(threads - 1, sizeof *w->th)) ||
        !(w->slot = calloc(threads - 1, sizeof *w->slot))) {
        if (w)
            free(w->th);
        free(w);
        snprintf(err, errlen, "out of memory for %u batch threads", threads);
        return LUGRE_ENOMEM;
    }
    pthread_mutex_init(&w->mu, NULL);
    pthread_cond_init(&w->start, NULL);
    pthread_cond_init(&w->done, NULL);
    atomic_init(&w->next, 0);
    /* a small stack: a step needs little, and under mlockall (--realtime-priority) every
     * thread's whole stack is locked in memory */
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setstacksize(&attr, LUGRI_WORKERS_STACK);
    /* signals are the loop's (a stop request must reach its poll): the threads inherit a
     * mask with every signal blocked from their first instruction on */
    sigset_t all, old;
    sigfillset(&all);
    pthread_sigmask(SIG_SETMASK, &all, &old);
    for (; w->nth < threads - 1; w->nth++) {
        w->slot[w->nth] = (s_slot){w, w->nth};
        int rc = pthread_create(&w->th[w->nth], &attr, s_main, &w->slot[w->nth]);
        if (rc != 0) { /* fewer threads (a container's limit): the batch still runs on those */
            snprintf(err, errlen, "started %u of %u batch threads: %s", w->nth + 1, threads,
                     strerror(rc));
            break;
        }
    }
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    pthread_attr_destroy(&attr);
    if (w->nth == 0) {
        lugri_workers_destroy(&w);
        return LUGRE_OK;
    }
    *out = w;
    return LUGRE_OK;
}

void lugri_workers_destroy(lugri_workers **wp)
{
    lugri_workers *w = *wp;
    if (!w)
        return;
    pthread_mutex_lock(&w->mu);
    w->stop = 1;
    pthread_cond_broadcast(&w->start);
    pthread_mutex_unlock(&w->mu);
    for (unsigned i = 0; i < w->nth; i++)
        pthread_join(w->th[i], NULL);
    pthread_cond_destroy(&w->done);
    pthread_cond_destroy(&w->start);
    pthread_mutex_destroy(&w->mu);
    free(w->th);
    free(w->slot);
    free(w);
    *wp = NULL;
}

unsigned lugri_workers_threads(const lugri_workers *w)
{
    return w ? w->nth + 1 : 1;
}

void lugri_workers_for(lugri_workers *w, size_t n, void (*fn)(void *ctx, size_t i), void *ctx)
{
    if (!w || n <= 1) { /* one item is not worth a wake-up */
        for (size_t i = 0; i < n; i++)
            fn(ctx, i);
        return;
    }
    pthread_mutex_lock(&w->mu);
    w->fn = fn;
    w->ctx = ctx;
    w->n = n;
    atomic_store_explicit(&w->next, 0, memory_order_relaxed);
    w->want = n - 1 < w->nth ? (unsigned)(n - 1) : w->nth; /* the caller takes one share */
    w->busy = w->want;
    w->gen++;
    pthread_cond_broadcast(&w->start);
    pthread_mutex_unlock(&w->mu);
    s_take(w);
    pthread_mutex_lock(&w->mu);
    while (w->busy > 0)
        pthread_cond_wait(&w->done, &w->mu);
    pthread_mutex_unlock(&w->mu);
}
