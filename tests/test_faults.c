/* test_faults.c: lugred (argv[1]) as a process under faults.
 *   exactly-once  four client threads, each with its own lugre_client and two sessions, step
 *                 while the daemon drops 20 % of its replies (--fault-drop-replies 0.2): the
 *                 client library's Lazy Pirate retries plus Step's expected index must apply
 *                 every Step exactly once, so every session ends at exactly the steps asked;
 *                 and every Create and Destroy once (the daemon's retry cache, by the
 *                 client's client_id): each worker then creates and destroys sessions, every
 *                 Destroy answers OK and the daemon ends holding exactly the sessions kept.
 *   stalled subscriber  a subscriber in a child process is stopped with SIGSTOP while its
 *                 session streams far more than the PUB queue, the TCP buffers and the ring
 *                 hold, then resumed with SIGCONT: it must deliver every sample in order,
 *                 recover by ReadTrace everything the ring still held, and count the rest as
 *                 lost, with delivered + lost equal to the samples the session produced.
 *   work limits   a Step of slow steps stops at --max-step-ms with RESOURCE_EXHAUSTED and
 *                 keeps the steps done; a session may not ask for more solver steps per step
 *                 than --max-internal-steps. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <errno.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "lugre/client.h"
#include "support/client.h"
#include "support/clock.h"
#include "support/fs.h"
#include "support/proc.h"

static const char *s_lugred;

static void s_start(proc_daemon *d, const char *const *extra)
{
    assert_int_equal(proc_lugred_start(d, s_lugred, "error", extra, NULL, 30), 0);
}

/* ---- exactly once under dropped replies ----------------------------------------------- */

#define DROP_WORKERS  4
#define DROP_SESSIONS 2
#define DROP_REQUESTS 100 /* Step requests per session */
#define DROP_CHURN    25  /* sessions each worker creates and destroys after stepping */

typedef struct dropper {
    const char *rpc;
    unsigned seed;
    uint32_t sid[DROP_SESSIONS];
    uint64_t asked[DROP_SESSIONS]; /* steps requested and acknowledged */
    lugre_client_counters k;
    int rc;
    char msg[256];
} dropper;

static void *s_drop_worker(void *arg)
{
    dropper *w = arg;
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.timeout_ms = 100; /* a reply slower than this is retried too: harmless, by design */
    o.retries = 100;    /* 0.2^101: a lost call would be a bug, not bad luck; and 10 s of
                         * patience for a daemon starved of CPU (seen: 41 attempts timed out
                         * at a load average near 20, none of them dropped) */
    lugre_client *c = NULL;
    w->rc = lugre_client_new(&c, w->rpc, &o);
    for (int i = 0; i < DROP_SESSIONS && w->rc == LUGRE_OK; i++) {
        lugre_create_opts co;
        lugre_create_opts_init(&co);
        co.label = "exactly-once";
        lugre_session_info info;
        w->rc = lugre_client_create(c, &co, &info);
        w->sid[i] = info.id;
    }
    for (int n = 0; n < DROP_REQUESTS * DROP_SESSIONS && w->rc == LUGRE_OK; n++) {
        int i = n % DROP_SESSIONS;
        uint32_t count = 1 + rand_r(&w->seed) % 7;
        lugre_step_result r;
        memset(&r, 0, sizeof r);
        w->rc = lugre_client_step(c, w->sid[i], w->asked[i], count, NULL, &r);
        if (w->rc == LUGRE_OK && r.step_index != w->asked[i] + count) {
            snprintf(w->msg, sizeof w->msg, "session %u: step_index %llu after asking %llu",
                     w->sid[i], (unsigned long long)r.step_index,
                     (unsigned long long)(w->asked[i] + count));
            w->rc = LUGRE_EINTERNAL;
        }
        w->asked[i] += count;
    }
    for (int n = 0; n < DROP_CHURN && w->rc == LUGRE_OK; n++) {
        lugre_create_opts co;
        lugre_create_opts_init(&co);
        co.label = "churn";
        lugre_session_info info;
        if ((w->rc = lugre_client_create(c, &co, &info)) != LUGRE_OK)
            break;
        /* a retried Destroy answers OK: NOT_FOUND here would be a retry applied twice */
        w->rc = lugre_client_destroy_session(c, info.id);
    }
    client_worker_end(&c, w->rc, w->msg, sizeof w->msg, &w->k);
    return NULL;
}

static void test_exactly_once_under_drops(void **state)
{
    (void)state;
    proc_daemon d;
    const char *const flags[] = {"--fault-drop-replies", "0.2", "--fault-seed", "20240", NULL};
    s_start(&d, flags);
    pthread_t th[DROP_WORKERS];
    dropper w[DROP_WORKERS];
    for (int i = 0; i < DROP_WORKERS; i++) {
        memset(&w[i], 0, sizeof w[i]);
        w[i].rpc = d.rpc;
        w[i].seed = 17u + (unsigned)i;
        assert_int_equal(pthread_create(&th[i], NULL, s_drop_worker, &w[i]), 0);
    }
    uint64_t retries = 0, attempts = 0, requests = 0;
    for (int i = 0; i < DROP_WORKERS; i++) {
        pthread_join(th[i], NULL);
        if (w[i].rc != LUGRE_OK)
            print_error("worker %d: %s: %s\n", i, lugre_strerror(w[i].rc), w[i].msg);
        assert_int_equal(w[i].rc, LUGRE_OK);
        retries += w[i].k.retries;
        attempts += w[i].k.attempts;
        requests += w[i].k.requests;
    }
    /* the daemon's own count, with a client that sees no drops only by retrying */
    lugre_client *c = client_patient(d.rpc);
    uint64_t total = 0;
    for (int i = 0; i < DROP_WORKERS; i++)
        for (int j = 0; j < DROP_SESSIONS; j++) {
            client_assert_steps(c, w[i].sid[j], w[i].asked[j]);
            total += w[i].asked[j];
        }
    /* no spare session from a retried Create, none created twice */
    lugre_stats st;
    assert_int_equal(lugre_client_stats(c, &st), LUGRE_OK);
    assert_int_equal(st.sessions, DROP_WORKERS * DROP_SESSIONS);
    assert_int_equal(st.sessions_created, DROP_WORKERS * (DROP_SESSIONS + DROP_CHURN));
    assert_true(st.retries_replayed > 0);
    lugre_client_destroy(&c);
    print_message("%llu requests, %llu attempts, %llu retries (%.1f %% of attempts lost), "
                  "%llu answered from the retry cache; %llu steps, every session exactly at "
                  "the steps asked; %llu sessions created for %d asked\n",
                  (unsigned long long)requests, (unsigned long long)attempts,
                  (unsigned long long)retries, 100.0 * (double)retries / (double)attempts,
                  (unsigned long long)st.retries_replayed, (unsigned long long)total,
                  (unsigned long long)st.sessions_created,
                  DROP_WORKERS * (DROP_SESSIONS + DROP_CHURN));
    assert_true(retries > requests / 10); /* about a fifth of the replies were dropped */
    assert_int_equal(proc_daemon_stop(&d), 0);
}

/* ---- a stalled subscriber ------------------------------------------------------------- */

#define STALL_RING  4096u
#define STALL_BATCH 64u
#define STALL_STEPS 400000u /* while stopped: far beyond the PUB queue, TCP buffers, ring */
#define STALL_AFTER 640u    /* after the resume, so that the stream shows the gap */

typedef struct sub_state {
    uint64_t next, delivered, bad;
    uint64_t gap_from, gap_to, gap_lost, gaps;
    double dt;
} sub_state;

static void s_on_samples(void *arg, uint32_t id, const lugre_sample *s, size_t n)
{
    (void)id;
    sub_state *st = arg;
    for (size_t i = 0; i < n; i++) {
        if (s[i].seq < st->next)
            st->bad++; /* out of order or repeated */
        st->next = s[i].seq + 1;
        st->delivered++;
    }
}

static void s_on_gap(void *arg, uint32_t id, uint64_t from, uint64_t to, uint64_t lost)
{
    (void)id, (void)to;
    sub_state *st = arg;
    if (lost == 0)
        return;
    if (st->gaps++ == 0)
        st->gap_from = from;
    st->gap_to = from + lost; /* where the samples the ring still held began */
    st->gap_lost += lost;
}

/* The child: follow the session until the parent says how many samples there are, then
 * report. Lines on out: "ready", then "delivered filled lost gaps next bad from to". */
static int s_subscriber_child(const char *rpc, const char *pub, uint32_t sid, int in, int out)
{
    lugre_client *c = NULL;
    lugre_subscriber *sub = NULL;
    sub_state st = {0};
    lugre_subscriber_handler h = {.samples = s_on_samples, .gap = s_on_gap, .arg = &st};
    if (lugre_client_new(&c, rpc, NULL) != LUGRE_OK ||
        lugre_subscriber_new(&sub, pub, c, &h, NULL) != LUGRE_OK ||
        lugre_subscriber_add(sub, sid, 0) != LUGRE_OK)
        return 1;
    int ready = 0;
    uint64_t total = UINT64_MAX;
    double deadline = now_s() + 60;
    while (now_s() < deadline) {
        if (lugre_subscriber_poll(sub, 20) < 0)
            return 2;
        if (!ready && st.delivered > 0) {
            dprintf(out, "ready\n");
            ready = 1;
        }
        struct pollfd p = {.fd = in, .events = POLLIN};
        if (total == UINT64_MAX && poll(&p, 1, 0) > 0) {
            char line[64];
            ssize_t k = read(in, line, sizeof line - 1);
            if (k <= 0)
                return 3;
            line[k] = '\0';
            total = strtoull(line, NULL, 10);
            deadline = now_s() + 20;
        }
        if (total != UINT64_MAX && st.next >= total)
            break;
    }
    lugre_subscriber_catch_up(sub, sid);
    lugre_subscriber_stats ss;
    lugre_subscriber_stats_get(sub, sid, &ss);
    dprintf(out, "%llu %llu %llu %llu %llu %llu %llu %llu\n", (unsigned long long)ss.delivered,
            (unsigned long long)ss.filled, (unsigned long long)ss.lost, (unsigned long long)ss.gaps,
            (unsigned long long)ss.next_seq, (unsigned long long)st.bad,
            (unsigned long long)st.gap_from, (unsigned long long)st.gap_to);
    lugre_subscriber_destroy(&sub);
    lugre_client_destroy(&c);
    return 0;
}

/* Steps n more. A Step that runs past --max-step-ms on a loaded machine keeps the steps it
 * did (RESOURCE_EXHAUSTED with current_step): go on from there. */
static uint64_t s_step_n(lugre_client *c, uint32_t sid, uint64_t at, uint64_t n)
{
    uint64_t end = at + n;
    while (at < end) {
        uint32_t k = end - at > 50000 ? 50000 : (uint32_t)(end - at);
        lugre_step_result r;
        memset(&r, 0, sizeof r);
        int rc = lugre_client_step(c, sid, at, k, NULL, &r);
        if (rc == LUGRE_ELIMIT && lugre_client_last_error(c)->current_step > at) {
            at = lugre_client_last_error(c)->current_step;
            continue;
        }
        assert_int_equal(rc, LUGRE_OK);
        at = r.step_index;
    }
    return at;
}

static void test_stalled_subscriber_recovers(void **state)
{
    (void)state;
    proc_daemon d;
    const char *const flags[] = {"--pub-hwm", "20", NULL};
    s_start(&d, flags);
    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, d.rpc, NULL), LUGRE_OK);
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.stream = 1;
    co.batch_samples = STALL_BATCH;
    co.ring_capacity = STALL_RING;
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_OK);
    int to_child[2], from_child[2];
    assert_int_equal(pipe(to_child), 0);
    assert_int_equal(pipe(from_child), 0);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        /* if the test fails while this child is stopped, it must not outlive the test (it
         * holds CTest's output pipe): killed when the parent goes */
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        close(to_child[1]);
        close(from_child[0]);
        _exit(s_subscriber_child(d.rpc, d.pub, info.id, to_child[0], from_child[1]));
    }
    close(to_child[0]);
    close(from_child[1]);
    /* stream until the subscriber has its first samples (the SUB socket joins late) */
    uint64_t at = 0;
    char line[256] = "";
    for (int i = 0; i < 500; i++) {
        at = s_step_n(c, info.id, at, STALL_BATCH);
        struct pollfd p = {.fd = from_child[0], .events = POLLIN};
        if (poll(&p, 1, 10) > 0)
            break;
    }
    assert_int_equal(fs_read_line(from_child[0], line, sizeof line, 5), 0);
    assert_string_equal(line, "ready");
    /* stalled for a few seconds while the session streams on */
    double t0 = now_s();
    assert_int_equal(kill(pid, SIGSTOP), 0);
    at = s_step_n(c, info.id, at, STALL_STEPS);
    while (now_s() - t0 < 3.0) {
        sleep_ms(50);
    }
    double stalled = now_s() - t0;
    assert_int_equal(kill(pid, SIGCONT), 0);
    at = s_step_n(c, info.id, at, STALL_AFTER);
    uint64_t total = at; /* one sample per step: decimation 1 */
    dprintf(to_child[1], "%llu\n", (unsigned long long)total);
    assert_int_equal(fs_read_line(from_child[0], line, sizeof line, 40), 0);
    unsigned long long delivered, filled, lost, gaps, next, bad, from, to;
    assert_int_equal(sscanf(line, "%llu %llu %llu %llu %llu %llu %llu %llu", &delivered, &filled,
                            &lost, &gaps, &next, &bad, &from, &to),
                     8);
    int st;
    waitpid(pid, &st, 0);
    assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
    print_message("stalled %.1f s while %u samples streamed (ring %u): delivered %llu (%llu "
                  "recovered by ReadTrace), lost %llu in %llu gap(s) [%llu, %llu), next_seq "
                  "%llu of %llu\n",
                  stalled, STALL_STEPS, STALL_RING, delivered, filled, lost, gaps, from, to, next,
                  (unsigned long long)total);
    assert_int_equal(bad, 0);                  /* in order, never a sample twice */
    assert_int_equal(next, total);             /* followed to the end */
    assert_int_equal(delivered + lost, total); /* every sample delivered or counted lost */
    assert_true(lost > 0);                     /* the stall cost samples... */
    assert_true(filled > 0); /* ...and ReadTrace brought back what the ring held: */
    /* the loss ends where the ring began when the gap was filled (the last STALL_AFTER steps
     * may have moved it on meanwhile), so nothing the ring held was counted lost */
    assert_true(to + STALL_RING >= total - STALL_AFTER);
    assert_true(to + STALL_RING <= total);
    lugre_client_destroy(&c);
    close(to_child[1]);
    close(from_child[0]);
    assert_int_equal(proc_daemon_stop(&d), 0);
}

/* ---- no request holds the loop -------------------------------------------------------- */

static void test_work_limits(void **state)
{
    (void)state;
    proc_daemon d;
    const char *const flags[] = {"--max-step-ms", "50", NULL};
    s_start(&d, flags);
    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, d.rpc, NULL), LUGRE_OK);
    /* a session whose every step takes thousands of solver steps */
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.solver.max_step = 1e-6;
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_OK);
    double t0 = now_s();
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    assert_int_equal(lugre_client_step(c, info.id, 0, 100000, NULL, &r), LUGRE_ELIMIT);
    double took = now_s() - t0;
    uint64_t at = lugre_client_last_error(c)->current_step;
    print_message("a Step of 100000 slow steps stopped after %.0f ms at step %llu\n", took * 1e3,
                  (unsigned long long)at);
    assert_true(at > 0 && at < 100000);
    lugre_session_detail det;
    assert_int_equal(lugre_client_get(c, info.id, &det), LUGRE_OK);
    assert_int_equal(det.info.step_index, at); /* the steps done were kept */
    memset(&r, 0, sizeof r);
    assert_int_equal(lugre_client_step(c, info.id, at, 2, NULL, &r), LUGRE_OK);
    assert_int_equal(r.step_index, at + 2);
    /* nor may one communication step ask for unbounded solver work */
    lugre_create_opts_init(&co);
    co.solver.max_internal_steps = 500000000L;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_ELIMIT);
    assert_string_equal(lugre_client_last_error(c)->field, "solver.max_internal_steps");
    lugre_client_destroy(&c);
    assert_int_equal(proc_daemon_stop(&d), 0);
}

int main(int argc, char **argv)
{
    s_lugred = argc > 1 ? argv[1] : "lugred";
    signal(SIGPIPE, SIG_IGN);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exactly_once_under_drops),
        cmocka_unit_test(test_stalled_subscriber_recovers),
        cmocka_unit_test(test_work_limits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
