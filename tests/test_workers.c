/* test_workers.c: the batch threads' parallel for (server/rt/workers.c): every index exactly
 * once, whatever the count of items and threads, call after call; one thread or none runs
 * everything in the caller, in order; threads 0 means one per CPU. */
#define _GNU_SOURCE /* sched_getaffinity */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <time.h>

#include "lugre/error.h"
#include "workers.h"

typedef struct hits {
    atomic_int *n;
    pthread_t caller;
    atomic_int off_caller; /* items run on another thread than the caller's */
    atomic_size_t last;    /* in order, for the one-thread case */
    atomic_int in_order;
    int wait_off; /* item 0 waits for the pool to take an item (a pool and items to take) */
} hits;

static void s_hit(void *ctx, size_t i)
{
    hits *h = ctx;
    atomic_fetch_add(&h->n[i], 1);
    if (!pthread_equal(pthread_self(), h->caller))
        atomic_fetch_add(&h->off_caller, 1);
    /* so that the pool certainly takes part, however late its threads wake: bounded (10 s) so
     * that a pool that never does fails the assertion rather than hangs */
    for (int ms = 0; i == 0 && h->wait_off && !atomic_load(&h->off_caller) && ms < 10000; ms++)
        nanosleep(&(struct timespec){0, 1000000}, NULL);
    size_t last = atomic_exchange(&h->last, i);
    if (i != last + 1)
        atomic_store(&h->in_order, 0);
}

static void s_check(lugri_workers *w, size_t n, int *any_off_caller)
{
    hits h = {.n = calloc(n ? n : 1, sizeof(atomic_int)),
              .caller = pthread_self(),
              .last = (size_t)-1,
              .in_order = 1,
              .wait_off = w && n > 1};
    assert_non_null(h.n);
    lugri_workers_for(w, n, s_hit, &h);
    for (size_t i = 0; i < n; i++)
        assert_int_equal(atomic_load(&h.n[i]), 1);
    if (!w)
        assert_true(atomic_load(&h.in_order) && atomic_load(&h.off_caller) == 0);
    if (atomic_load(&h.off_caller) > 0)
        *any_off_caller = 1;
    free(h.n);
}

static void test_every_index_once(void **state)
{
    (void)state;
    const size_t sizes[] = {0, 1, 2, 3, 7, 64, 1000, 100000};
    for (unsigned threads = 1; threads <= 5; threads++) {
        char err[256];
        lugri_workers *w;
        assert_int_equal(lugri_workers_new(&w, threads, err, sizeof err), LUGRE_OK);
        assert_int_equal(lugri_workers_threads(w), threads);
        assert_true((threads == 1) == (w == NULL));
        int off = 0;
        for (int round = 0; round < 20; round++)
            for (size_t k = 0; k < sizeof sizes / sizeof *sizes; k++)
                s_check(w, sizes[k], &off);
        if (threads == 1)
            assert_false(off);
        else /* item 0 waited for it: the pool took some of them */
            assert_true(off);
        lugri_workers_destroy(&w);
        assert_null(w);
        lugri_workers_destroy(&w); /* twice: nothing */
    }
}

static void test_threads_zero_is_one_per_cpu(void **state)
{
    (void)state;
    char err[256];
    lugri_workers *w;
    assert_int_equal(lugri_workers_new(&w, 0, err, sizeof err), LUGRE_OK);
    cpu_set_t set;
    assert_int_equal(sched_getaffinity(0, sizeof set, &set), 0);
    unsigned cpus = (unsigned)CPU_COUNT(&set);
    assert_int_equal(lugri_workers_threads(w), cpus < LUGRI_WORKERS_MAX ? cpus : LUGRI_WORKERS_MAX);
    lugri_workers_destroy(&w);
    assert_int_equal(lugri_workers_new(&w, 1000, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugri_workers_threads(w), LUGRI_WORKERS_MAX); /* capped */
    lugri_workers_destroy(&w);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_index_once),
        cmocka_unit_test(test_threads_zero_is_one_per_cpu),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
