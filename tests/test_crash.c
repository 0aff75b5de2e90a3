/* test_crash.c: the crash test. lugred (argv[1]) runs as a process with --state-dir and a
 * 50 ms checkpoint interval; client threads step sessions; the daemon is killed with SIGKILL
 * at a random moment, restarted, and every session must come back at a checkpoint: a step
 * index at or above what was on disk just before the kill, at most what the client saw
 * acknowledged (plus the one Step in flight), with bit for bit the state the client saw at
 * that step, and stepping on from there must work. Destroyed sessions never come back, new
 * ids are above every id handed out before, nothing is ever moved aside as corrupt. The
 * last round stops cleanly (SIGTERM): then every session comes back exactly as acknowledged. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <dirent.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "lugre/client.h"
#include "persist.h"
#include "support/clock.h"
#include "support/fs.h"
#include "support/proc.h"
#include "snapshot.h"

static const char *s_lugred;

/* ---- the crash test ------------------------------------------------------------------- */

#define CRASH_ROUNDS  20
#define CRASH_WORKERS 3
#define PER_WORKER    2

typedef struct hist {
    uint64_t step;
    lugre_state st;
} hist;

typedef struct tracked {
    uint32_t id;
    int alive;            /* 0 once a Destroy of it was acknowledged */
    uint64_t acked;       /* step index of the last acknowledged Step (or what came back) */
    int inflight;         /* a Step was sent and no reply came */
    uint64_t inflight_to; /* its target step index */
    uint64_t floor;       /* step index on disk read just before the kill */
    int on_disk;          /* its file was there then: it must come back */
    hist *h;              /* every acknowledged (step, state) pair since the last restart: */
    size_t nh, cap;       /* all of them, however many Steps a round gets done */
} tracked;

typedef struct crash_ctx {
    proc_daemon d;
    char dir[256];
    tracked t[64];
    int nt;
    uint32_t max_id;
    volatile int stop;
    unsigned seed;
    /* what happened, for the summary line */
    uint64_t checks, at_acked, behind_acked, inflight_applied, steps_lost, floors_nonzero;
    uint64_t never_saved; /* created after the last checkpoint before a kill: gone */
} crash_ctx;

typedef struct worker {
    crash_ctx *c;
    int first; /* its tracked entries: first .. first + PER_WORKER - 1 */
    unsigned seed;
} worker;

/* Appends to t's history (on the thread that steps t); out of memory ends the test. */
static void s_hist_add(tracked *t, uint64_t step, const lugre_state *st)
{
    if (t->nh == t->cap) {
        size_t cap = t->cap ? 2 * t->cap : 4096;
        hist *h = realloc(t->h, cap * sizeof *h);
        if (!h) {
            fprintf(stderr, "crash test: out of memory for the step history\n");
            abort();
        }
        t->h = h;
        t->cap = cap;
    }
    t->h[t->nh++] = (hist){step, *st};
}

static void *s_stepper(void *arg)
{
    worker *wk = arg;
    crash_ctx *c = wk->c;
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.timeout_ms = 300;
    o.retries = 0;
    lugre_client *cl = NULL;
    if (lugre_client_new(&cl, c->d.rpc, &o) != LUGRE_OK)
        return NULL;
    while (!c->stop) {
        tracked *t = &c->t[wk->first + (int)(rand_r(&wk->seed) % PER_WORKER)];
        if (!t->alive || t->inflight)
            continue;
        uint32_t count = 1 + rand_r(&wk->seed) % 20;
        t->inflight_to = t->acked + count;
        t->inflight = 1;
        lugre_step_result r;
        memset(&r, 0, sizeof r);
        int rc = lugre_client_step(cl, t->id, t->acked, count, NULL, &r);
        if (rc != LUGRE_OK)
            break; /* the daemon is gone: this Step may or may not have been applied */
        t->inflight = 0;
        t->acked = r.step_index;
        s_hist_add(t, r.step_index, &r.state);
    }
    lugre_client_destroy(&cl);
    return NULL;
}

/* The step index of session id on disk, or -1 when it has no (readable) file. */
static long long s_disk_step(const char *dir, uint32_t id)
{
    char path[512];
    snprintf(path, sizeof path, "%s/sessions/%u.snap", dir, id);
    size_t n;
    uint8_t *f = fs_read_file(path, &n);
    if (!f)
        return -1;
    lugri_persist_record r;
    lugre_sim_saved sv;
    lugri_snapshot_meta m;
    char err[256];
    long long step = -1;
    if (lugri_persist_decode(f, n, &r, err, sizeof err) == LUGRE_OK &&
        lugri_snapshot_decode(r.snapshot, r.snapshot_len, &sv, &m, err, sizeof err) == LUGRE_OK)
        step = (long long)sv.step_index;
    free(f);
    return step;
}

static void s_start_lugred(crash_ctx *c)
{
    const char *extra[] = {"--state-dir", c->dir, "--checkpoint-interval", "0.05", NULL};
    assert_int_equal(proc_lugred_start(&c->d, s_lugred, "warn", extra, NULL, 30), 0);
}

static void s_kill9(crash_ctx *c)
{
    kill(c->d.pid, SIGKILL);
    int st;
    waitpid(c->d.pid, &st, 0);
    close(c->d.out_fd);
    c->d.pid = 0;
}

/* After a restart: every live session is back at a step it really reached, at or after what
 * was on disk before the kill, with the state the client saw there; none of the destroyed. */
static void s_check_restored(crash_ctx *c, lugre_client *cl, int exact)
{
    for (int i = 0; i < c->nt; i++) {
        tracked *t = &c->t[i];
        lugre_session_detail d;
        int rc = lugre_client_get(cl, t->id, &d);
        if (!t->alive) {
            assert_int_equal(rc, LUGRE_ENOTFOUND);
            continue;
        }
        if (rc == LUGRE_ENOTFOUND && !t->on_disk) {
            /* created just before the kill, its first file not yet on disk: gone with the
             * crash, like any change since the last checkpoint; with no file it can never
             * come back (checked from now on) */
            t->alive = 0;
            c->never_saved++;
            continue;
        }
        if (rc != LUGRE_OK)
            print_error("session %u: %s\n", t->id, lugre_client_last_error(cl)->message);
        assert_int_equal(rc, LUGRE_OK);
        uint64_t k = d.info.step_index;
        uint64_t top = t->inflight ? t->inflight_to : t->acked;
        if (k < (uint64_t)t->floor || k > top || (exact && k != t->acked))
            print_error("session %u back at step %llu: disk said %llu, acked %llu%s\n", t->id,
                        (unsigned long long)k, (unsigned long long)t->floor,
                        (unsigned long long)t->acked, t->inflight ? " + one in flight" : "");
        assert_true(k >= (uint64_t)t->floor);
        assert_true(k <= top);
        if (exact)
            assert_int_equal(k, t->acked);
        /* a step the client saw: the state is the one it saw there, to the bit */
        int found = k == 0 || (t->inflight && k == t->inflight_to);
        for (size_t j = 0; j < t->nh && !found; j++)
            if (t->h[j].step == k) {
                assert_memory_equal(&t->h[j].st, &d.state, sizeof d.state);
                found = 1;
            }
        assert_true(found);
        c->checks++;
        if (t->inflight && k == t->inflight_to && k != t->acked)
            c->inflight_applied++;
        else if (k == t->acked)
            c->at_acked++;
        else {
            c->behind_acked++;
            c->steps_lost += t->acked - k;
        }
        c->floors_nonzero += t->floor > 0;
        t->on_disk = 1; /* it was loaded from its file */
        t->acked = k;
        t->inflight = 0;
        t->nh = 0;
        s_hist_add(t, k, &d.state);
    }
}

/* Whatever a failed assertion leaves behind: the daemon, the state dir, the memory. */
static int s_teardown(void **state)
{
    crash_ctx *c = *state;
    if (!c)
        return 0;
    if (c->d.pid > 0)
        s_kill9(c);
    if (c->dir[0])
        fs_rm_rf(c->dir);
    for (int i = 0; i < c->nt; i++)
        free(c->t[i].h);
    free(c);
    *state = NULL;
    return 0;
}

/* The workers' slots: a Destroy now and then (round % 5 == 4), and a new session in every
 * slot whose session is gone; new ids are above every id ever handed out. */
static void s_churn(crash_ctx *c, lugre_client *cl, int round)
{
    if (round % 5 == 4) {
        int i = (int)(rand_r(&c->seed) % (unsigned)(CRASH_WORKERS * PER_WORKER));
        if (i < c->nt && c->t[i].alive) {
            assert_int_equal(lugre_client_destroy_session(cl, c->t[i].id), LUGRE_OK);
            c->t[i].alive = 0;
        }
    }
    for (int i = 0; i < CRASH_WORKERS * PER_WORKER; i++) {
        if (i < c->nt && c->t[i].alive)
            continue;
        if (i < c->nt) { /* the gone one stays tracked: it must never come back */
            assert_true(c->nt < 64);
            c->t[c->nt++] = c->t[i]; /* its history goes with it */
        } else {
            c->nt = i + 1;
        }
        lugre_create_opts co;
        lugre_create_opts_init(&co);
        lugre_session_info info;
        assert_int_equal(lugre_client_create(cl, &co, &info), LUGRE_OK);
        assert_true(info.id > c->max_id);
        c->max_id = info.id;
        memset(&c->t[i], 0, sizeof c->t[i]);
        c->t[i].id = info.id;
        c->t[i].alive = 1;
    }
}

/* The workers step the first CRASH_WORKERS * PER_WORKER entries for a random while; what is
 * on disk then is each session's floor; SIGKILL. */
static void s_step_and_kill(crash_ctx *c, int round)
{
    c->stop = 0;
    pthread_t th[CRASH_WORKERS];
    worker wk[CRASH_WORKERS];
    for (int i = 0; i < CRASH_WORKERS; i++) {
        wk[i] = (worker){c, i * PER_WORKER, c->seed + (unsigned)i * 7919u + (unsigned)round};
        assert_int_equal(pthread_create(&th[i], NULL, s_stepper, &wk[i]), 0);
    }
    sleep_ms((int)(50 + rand_r(&c->seed) % 350));
    /* what is on disk now is a floor: the restart must not go below it */
    for (int i = 0; i < c->nt; i++)
        if (c->t[i].alive) {
            long long f = s_disk_step(c->dir, c->t[i].id);
            c->t[i].floor = f > 0 ? (uint64_t)f : 0;
            c->t[i].on_disk = f >= 0;
        }
    s_kill9(c);
    c->stop = 1;
    for (int i = 0; i < CRASH_WORKERS; i++)
        pthread_join(th[i], NULL);
}

/* A clean stop at the end: everything acknowledged comes back exactly. */
static void s_clean_stop(crash_ctx *c, const lugre_client_opts *o)
{
    lugre_client *cl = NULL;
    assert_int_equal(lugre_client_new(&cl, c->d.rpc, o), LUGRE_OK);
    for (int i = 0; i < c->nt; i++) {
        tracked *t = &c->t[i];
        if (!t->alive)
            continue;
        lugre_step_result r;
        memset(&r, 0, sizeof r);
        assert_int_equal(lugre_client_step(cl, t->id, t->acked, 3, NULL, &r), LUGRE_OK);
        t->acked = r.step_index;
        s_hist_add(t, r.step_index, &r.state);
    }
    lugre_client_destroy(&cl);
    assert_int_equal(proc_daemon_stop(&c->d), 0);
    s_start_lugred(c);
    assert_int_equal(lugre_client_new(&cl, c->d.rpc, o), LUGRE_OK);
    s_check_restored(c, cl, 1);
    lugre_client_destroy(&cl);
    assert_int_equal(proc_daemon_stop(&c->d), 0);
    c->d.pid = 0;
}

static void test_crash_loop(void **state)
{
    crash_ctx *c = calloc(1, sizeof *c);
    *state = c;
    assert_non_null(fs_temp_dir(c->dir, sizeof c->dir, "lugre-crash"));
    c->seed = (unsigned)time(NULL);
    print_message("crash test seed %u\n", c->seed);
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.timeout_ms = 3000;
    o.retries = 1;
    for (int round = 0; round <= CRASH_ROUNDS; round++) {
        s_start_lugred(c);
        lugre_client *cl = NULL;
        assert_int_equal(lugre_client_new(&cl, c->d.rpc, &o), LUGRE_OK);
        s_check_restored(c, cl, 0);
        /* none half-loaded: nothing was moved aside */
        char corrupt[512];
        snprintf(corrupt, sizeof corrupt, "%s/corrupt", c->dir);
        assert_int_equal(fs_count_files(corrupt, NULL), 0);
        if (round == CRASH_ROUNDS) {
            lugre_client_destroy(&cl);
            break;
        }
        s_churn(c, cl, round);
        lugre_client_destroy(&cl);
        s_step_and_kill(c, round);
    }
    s_clean_stop(c, &o);
    print_message("%d rounds, %llu restored sessions checked: %llu at the last acknowledged step, "
                  "%llu at the Step in flight, %llu behind it (%llu acknowledged steps after the "
                  "last checkpoint lost), %llu with a checkpoint on disk before the kill, %llu "
                  "created after the last checkpoint and gone\n",
                  CRASH_ROUNDS, (unsigned long long)c->checks, (unsigned long long)c->at_acked,
                  (unsigned long long)c->inflight_applied, (unsigned long long)c->behind_acked,
                  (unsigned long long)c->steps_lost, (unsigned long long)c->floors_nonzero,
                  (unsigned long long)c->never_saved);
}

int main(int argc, char **argv)
{
    s_lugred = argc > 1 ? argv[1] : "lugred";
    signal(SIGPIPE, SIG_IGN);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(test_crash_loop, s_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
