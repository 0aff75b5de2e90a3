/* test_batch_faults.c: BatchStep exactly once under faults. lugred (argv[1]) drops 30 % of
 * its replies (--fault-drop-replies, as in test_faults.c) and keeps the retry cache of one
 * client only, while two client threads batch-step three sessions each through
 * lugre_client_batch_step() with Lazy Pirate retries: every session must end exactly at the
 * steps asked, with no step applied twice (the sessions' Step caches answer the retries the
 * pushed-out retry cache cannot). */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugre/client.h"
#include "support/client.h"
#include "support/proc.h"

static const char *s_lugred;

#define F_WORKERS  2
#define F_SESSIONS 3
#define F_BATCHES  120

typedef struct worker {
    const char *rpc;
    uint32_t sid[F_SESSIONS];
    uint64_t asked[F_SESSIONS];
    lugre_client_counters k;
    int rc;
    char msg[256];
} worker;

static void *s_worker(void *arg)
{
    worker *w = arg;
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.timeout_ms = 100;
    o.retries = 40; /* 0.3^41: a lost call would be a bug */
    lugre_client *c = NULL;
    w->rc = lugre_client_new(&c, w->rpc, &o);
    for (int i = 0; i < F_SESSIONS && w->rc == LUGRE_OK; i++) {
        lugre_create_opts co;
        lugre_create_opts_init(&co);
        lugre_session_info info;
        w->rc = lugre_client_create(c, &co, &info);
        w->sid[i] = info.id;
    }
    for (int n = 0; n < F_BATCHES && w->rc == LUGRE_OK; n++) {
        lugre_batch_item it[F_SESSIONS];
        memset(it, 0, sizeof it);
        lugre_inputs in = {.vp = 0.01 * n, .u = 0};
        for (int i = 0; i < F_SESSIONS; i++) {
            it[i].session_id = w->sid[i];
            it[i].expected_step = w->asked[i];
            it[i].count = 1 + (uint32_t)((n + i) % 3);
            it[i].inputs = i == 0 ? &in : NULL;
        }
        size_t failed = 0;
        w->rc = lugre_client_batch_step(c, it, F_SESSIONS, &failed);
        for (int i = 0; i < F_SESSIONS && w->rc == LUGRE_OK; i++) {
            if (it[i].rc != LUGRE_OK || it[i].result.step_index != w->asked[i] + it[i].count) {
                snprintf(w->msg, sizeof w->msg, "batch %d session %u: %.200s (step %llu)", n,
                         w->sid[i], it[i].rc ? it[i].error.message : "wrong step",
                         (unsigned long long)it[i].result.step_index);
                w->rc = LUGRE_EINTERNAL;
            }
            w->asked[i] += it[i].count;
        }
    }
    client_worker_end(&c, w->rc, w->msg, sizeof w->msg, &w->k);
    return NULL;
}

static void test_exactly_once_under_drops(void **state)
{
    (void)state;
    proc_daemon d;
    const char *extra[] = {
        "--fault-drop-replies", "0.3", "--fault-seed", "14", "--retry-cache-clients", "1", NULL};
    assert_int_equal(proc_lugred_start(&d, s_lugred, "error", extra, NULL, 30), 0);
    pthread_t th[F_WORKERS];
    worker w[F_WORKERS];
    for (int i = 0; i < F_WORKERS; i++) {
        memset(&w[i], 0, sizeof w[i]);
        w[i].rpc = d.rpc;
        assert_int_equal(pthread_create(&th[i], NULL, s_worker, &w[i]), 0);
    }
    uint64_t retries = 0;
    for (int i = 0; i < F_WORKERS; i++) {
        pthread_join(th[i], NULL);
        if (w[i].rc != LUGRE_OK)
            print_error("worker %d: %s: %s\n", i, lugre_strerror(w[i].rc), w[i].msg);
        assert_int_equal(w[i].rc, LUGRE_OK);
        retries += w[i].k.retries;
    }
    lugre_client *c = client_patient(d.rpc);
    for (int i = 0; i < F_WORKERS; i++)
        for (int j = 0; j < F_SESSIONS; j++)
            client_assert_steps(c, w[i].sid[j], w[i].asked[j]);
    lugre_client_destroy(&c);
    print_message("%llu retries over %d batches; every session exactly at the steps asked\n",
                  (unsigned long long)retries, F_WORKERS * F_BATCHES);
    assert_true(retries > 0);
    assert_int_equal(proc_daemon_stop(&d), 0);
}

int main(int argc, char **argv)
{
    s_lugred = argc > 1 ? argv[1] : "lugred";
    signal(SIGPIPE, SIG_IGN);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exactly_once_under_drops),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
