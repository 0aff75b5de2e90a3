/* test_netfaults.c: lugred (argv[1]) under real network faults, in a network namespace of the
 * test's own (it runs itself again inside `unshare -n`, brings loopback up and puts nftables
 * rules on the daemon's two TCP ports; tests/support/netfault.c). Each scenario has 20
 * clients, each with its own lugre_client (Lazy Pirate retries) and session, stepping it by
 * Steps of 1 to 7 steps and then creating and destroying a few more sessions, while one more
 * session streams to a subscriber (gaps filled by ReadTrace) with a ring that holds the whole
 * run:
 *   drop       5 % of the packets dropped at random, both ways, the whole run;
 *   partition  every packet to or from the daemon's ports dropped for 10 s while the clients
 *              are a quarter of the way (each waits there until it is in place), then healed;
 *   reset      2 % of the packets answered with a TCP reset, both ways, the whole run.
 * Must hold, each time: every session at exactly the steps its client asked for and each of
 * those steps applied once (Get's step_index and steps), every Create and Destroy applied
 * once (Stats), no client stuck (each finishes; none runs out of retries), and the subscriber
 * delivered every sample in order exactly once: gaps filled from the ring, nothing lost.
 * Without root, `unshare`, iproute2 or nftables it exits 77 (SKIPPED in ctest), or fails with
 * LUGRE_TESTS_NO_SKIP set (CI). */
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
#include <time.h>
#include <unistd.h>

#include "lugre/client.h"
#include "support/client.h"
#include "support/clock.h"
#include "support/proc.h"
#include "support/netfault.h"

#define CLIENTS     20
#define CHURN       3          /* sessions each client creates and destroys after stepping */
#define TIMEOUT_MS  250        /* one attempt; a retry after it */
#define RETRIES     240        /* a minute of attempts: more than any fault here lasts */
#define RING        (1u << 18) /* the streaming session's ring: the whole run */
#define BATCH       64u
#define PARTITION_S 10.0

static const char *s_lugred;

static lugre_client *s_client(const char *rpc, const char *name)
{
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.timeout_ms = TIMEOUT_MS;
    o.retries = RETRIES;
    o.name = name;
    lugre_client *c = NULL;
    return lugre_client_new(&c, rpc, &o) == LUGRE_OK ? c : NULL;
}

/* ---- the clients ---------------------------------------------------------------------- */

typedef struct worker {
    const char *rpc;
    int requests;  /* Step requests */
    double pace_s; /* between two of them */
    unsigned seed;
    uint32_t sid;
    uint64_t asked; /* steps requested and acknowledged */
    int progress;   /* Steps done (atomic) */
    int done;       /* atomic */
    const int *go;  /* when set: after gate_at Steps, wait there until *go (atomic) */
    int gate_at;
    int waiting; /* atomic: at the gate */
    lugre_client_counters k;
    int rc;
    char msg[256];
} worker;

static void *s_worker(void *arg)
{
    worker *w = arg;
    lugre_client *c = s_client(w->rpc, "test_netfaults");
    w->rc = c ? LUGRE_OK : LUGRE_EIO;
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.label = "netfaults";
    lugre_session_info info;
    if (w->rc == LUGRE_OK && (w->rc = lugre_client_create(c, &co, &info)) == LUGRE_OK)
        w->sid = info.id;
    for (int n = 0; n < w->requests && w->rc == LUGRE_OK; n++) {
        if (w->go && n == w->gate_at) {
            __atomic_store_n(&w->waiting, 1, __ATOMIC_RELEASE);
            while (!__atomic_load_n(w->go, __ATOMIC_ACQUIRE))
                sleep_s(0.001);
        }
        uint32_t count = 1 + rand_r(&w->seed) % 7;
        lugre_step_result r;
        memset(&r, 0, sizeof r);
        w->rc = lugre_client_step(c, w->sid, w->asked, count, NULL, &r);
        if (w->rc == LUGRE_OK && r.step_index != w->asked + count) {
            snprintf(w->msg, sizeof w->msg, "session %u at %llu after asking %llu", w->sid,
                     (unsigned long long)r.step_index, (unsigned long long)(w->asked + count));
            w->rc = LUGRE_EINTERNAL;
        }
        w->asked += count;
        __atomic_store_n(&w->progress, n + 1, __ATOMIC_RELAXED);
        if (w->pace_s > 0)
            sleep_s(w->pace_s);
    }
    /* a retried Destroy answers OK: NOT_FOUND would be a Destroy applied twice */
    for (int n = 0; n < CHURN && w->rc == LUGRE_OK; n++)
        if ((w->rc = lugre_client_create(c, &co, &info)) == LUGRE_OK)
            w->rc = lugre_client_destroy_session(c, info.id);
    client_worker_end(&c, w->rc, w->msg, sizeof w->msg, &w->k);
    __atomic_store_n(&w->done, 1, __ATOMIC_RELEASE);
    return NULL;
}

/* ---- the stream: a session stepped while the clients run, and its subscriber ---------- */

typedef struct stream {
    const char *rpc, *pub;
    uint32_t sid;
    uint64_t total; /* samples produced, set when the streamer stops (atomic) */
    int stop;       /* atomic: the clients are done */
    int stream_rc, sub_rc;
    char msg[256];
    /* the subscriber's view */
    uint64_t next, bad;
    lugre_subscriber_stats ss;
} stream;

static void *s_streamer(void *arg)
{
    stream *st = arg;
    lugre_client *c = s_client(st->rpc, "test_netfaults-stream");
    uint64_t at = 0;
    st->stream_rc = c ? LUGRE_OK : LUGRE_EIO;
    while (st->stream_rc == LUGRE_OK && !__atomic_load_n(&st->stop, __ATOMIC_RELAXED)) {
        lugre_step_result r;
        memset(&r, 0, sizeof r);
        st->stream_rc = lugre_client_step(c, st->sid, at, BATCH, NULL, &r);
        if (st->stream_rc == LUGRE_OK)
            at = r.step_index;
        else
            snprintf(st->msg, sizeof st->msg, "stream step: %.200s",
                     lugre_client_last_error(c)->message);
        sleep_s(0.02);
    }
    lugre_client_destroy(&c);
    __atomic_store_n(&st->total, at, __ATOMIC_RELEASE); /* one sample per step */
    return NULL;
}

static void s_on_samples(void *arg, uint32_t id, const lugre_sample *s, size_t n)
{
    (void)id;
    stream *st = arg;
    for (size_t i = 0; i < n; i++) {
        st->bad += s[i].seq != st->next; /* out of order, repeated or skipped */
        st->next = s[i].seq + 1;
    }
}

/* Follows the session until it has every sample the streamer produced (or 30 s after the
 * streamer stopped), then reads what the stream did not bring from the ring. */
static void *s_subscriber(void *arg)
{
    stream *st = arg;
    lugre_client *c = s_client(st->rpc, "test_netfaults-sub");
    lugre_subscriber *sub = NULL;
    lugre_subscriber_handler h = {.samples = s_on_samples, .arg = st};
    st->sub_rc = c ? lugre_subscriber_new(&sub, st->pub, c, &h, NULL) : LUGRE_EIO;
    if (st->sub_rc == LUGRE_OK)
        st->sub_rc = lugre_subscriber_add(sub, st->sid, 0);
    double deadline = 0;
    while (st->sub_rc == LUGRE_OK) {
        int rc = lugre_subscriber_poll(sub, 20);
        if (rc < 0)
            st->sub_rc = rc;
        uint64_t total = __atomic_load_n(&st->total, __ATOMIC_ACQUIRE);
        if (total && !deadline)
            deadline = now_s() + 30;
        if (total && (st->next >= total || now_s() > deadline))
            break;
    }
    if (st->sub_rc == LUGRE_OK)
        st->sub_rc = lugre_subscriber_catch_up(sub, st->sid);
    if (sub)
        lugre_subscriber_stats_get(sub, st->sid, &st->ss);
    lugre_subscriber_destroy(&sub);
    lugre_client_destroy(&c);
    return NULL;
}

/* ---- a scenario ----------------------------------------------------------------------- */

typedef struct scenario {
    const char *name;
    netfault_kind kind; /* in force the whole run (DROP, RESET), or PARTITION at the gate */
    unsigned per_mille;
    int requests;
    double pace_s;
} scenario;

static int s_count_fds(pid_t pid)
{
    char path[64];
    snprintf(path, sizeof path, "/proc/%d/fd", (int)pid);
    DIR *d = opendir(path);
    int n = 0;
    while (d && readdir(d))
        n++;
    if (d)
        closedir(d);
    return n - 2;
}

/* Waits until every client waits at its gate (1) or has ended (0: one failed before it). */
static int s_all_at_gate(worker *w)
{
    for (;;) {
        int waiting = 0, ended = 0;
        for (int i = 0; i < CLIENTS; i++) {
            waiting += __atomic_load_n(&w[i].waiting, __ATOMIC_ACQUIRE);
            ended += __atomic_load_n(&w[i].done, __ATOMIC_ACQUIRE);
        }
        if (waiting + ended == CLIENTS)
            return ended == 0;
        sleep_s(0.005);
    }
}

/* The streaming session (st->sid) and the checking client it was made with. */
static lugre_client *s_stream_session(const proc_daemon *d, stream *st)
{
    memset(st, 0, sizeof *st);
    st->rpc = d->rpc;
    st->pub = d->pub;
    lugre_client *c = s_client(d->rpc, "test_netfaults-check");
    assert_non_null(c);
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.stream = 1;
    co.batch_samples = BATCH;
    co.ring_capacity = RING;
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_OK);
    st->sid = info.id;
    return c;
}

/* The clients, each on its thread; under a partition each waits at its gate (a quarter of its
 * Steps) until *go. */
static void s_start_workers(const scenario *sc, const char *rpc, const int *go, worker *w,
                            pthread_t *th)
{
    for (int i = 0; i < CLIENTS; i++) {
        memset(&w[i], 0, sizeof w[i]);
        w[i].rpc = rpc;
        w[i].requests = sc->requests;
        w[i].pace_s = sc->pace_s;
        w[i].seed = 1000u + (unsigned)i;
        w[i].go = sc->kind == NETFAULT_PARTITION ? go : NULL;
        w[i].gate_at = sc->requests / 4;
        assert_int_equal(pthread_create(&th[i], NULL, s_worker, &w[i]), 0);
    }
}

/* The partition: in place once every client waits at its gate, then the clients go on under it
 * for PARTITION_S; none may get through while it lasts. How many were held at their gate. */
static int s_partition(const scenario *sc, worker *w, const unsigned *ports, int *go)
{
    int partitioned = 0;
    int gated = s_all_at_gate(w);
    if (gated)
        assert_int_equal(netfault_apply(NETFAULT_PARTITION, 0, ports, 2), 0);
    else
        print_error("%s: a client ended before Step %d\n", sc->name, sc->requests / 4);
    __atomic_store_n(go, 1, __ATOMIC_RELEASE);
    if (gated) {
        sleep_s(PARTITION_S);
        for (int i = 0; i < CLIENTS; i++) /* held at its gate: not one Step through */
            partitioned += !__atomic_load_n(&w[i].done, __ATOMIC_ACQUIRE) &&
                           __atomic_load_n(&w[i].progress, __ATOMIC_RELAXED) == w[i].gate_at;
        assert_int_equal(netfault_apply(NETFAULT_NONE, 0, ports, 2), 0);
    }
    return partitioned;
}

/* No client stuck: each finishes long before its retries would run out. */
static void s_join_workers(const scenario *sc, worker *w, pthread_t *th)
{
    double deadline = now_s() + 120;
    for (int i = 0; i < CLIENTS; i++) {
        while (!__atomic_load_n(&w[i].done, __ATOMIC_ACQUIRE) && now_s() < deadline)
            sleep_s(0.01);
        if (!__atomic_load_n(&w[i].done, __ATOMIC_ACQUIRE)) {
            print_error("%s: client %d stuck at Step %d of %d\n", sc->name, i,
                        __atomic_load_n(&w[i].progress, __ATOMIC_RELAXED), sc->requests);
            _exit(1); /* its thread cannot be joined */
        }
        pthread_join(th[i], NULL);
    }
}

typedef struct totals {
    uint64_t requests, attempts, retries, reconnects, steps, lost, doubled;
} totals;

/* Every client ended well, and the daemon (healed) holds each one's session at the steps it
 * asked; the clients' counters summed, with the steps lost or applied twice. */
static totals s_check_clients(const scenario *sc, const worker *w, lugre_client *c)
{
    totals k;
    memset(&k, 0, sizeof k);
    for (int i = 0; i < CLIENTS; i++) {
        if (w[i].rc != LUGRE_OK)
            print_error("%s: client %d: %s: %s\n", sc->name, i, lugre_strerror(w[i].rc), w[i].msg);
        assert_int_equal(w[i].rc, LUGRE_OK);
        k.requests += w[i].k.requests;
        k.attempts += w[i].k.attempts;
        k.retries += w[i].k.retries;
        k.reconnects += w[i].k.reconnects;
        lugre_session_detail det;
        assert_int_equal(lugre_client_get(c, w[i].sid, &det), LUGRE_OK);
        uint64_t got = det.counters.steps;
        k.lost += got < w[i].asked ? w[i].asked - got : 0;
        k.doubled += got > w[i].asked ? got - w[i].asked : 0;
        assert_int_equal(det.info.step_index, w[i].asked);
        k.steps += w[i].asked;
    }
    return k;
}

static void s_print(const scenario *sc, double wall, const totals *k, const lugre_stats *s,
                    const netfault_tally *t0, const netfault_tally *t1, int fds, const stream *st)
{
    print_message("%s: %d clients, %.1f s: %llu requests, %llu attempts, %llu retries, %llu "
                  "reconnects, %llu answered from the retry cache; %llu steps, lost %llu, "
                  "doubled %llu; nft: %llu packets dropped, %llu resets, %llu partition(s) "
                  "healed; lugred holds %d fds under the fault\n",
                  sc->name, CLIENTS, wall, (unsigned long long)k->requests,
                  (unsigned long long)k->attempts, (unsigned long long)k->retries,
                  (unsigned long long)k->reconnects, (unsigned long long)s->retries_replayed,
                  (unsigned long long)k->steps, (unsigned long long)k->lost,
                  (unsigned long long)k->doubled, (unsigned long long)(t1->dropped - t0->dropped),
                  (unsigned long long)(t1->resets - t0->resets),
                  (unsigned long long)(t1->partitions - t0->partitions), fds);
    print_message("%s: stream: %llu samples, delivered %llu (%llu recovered by ReadTrace), "
                  "%llu gaps, %llu duplicates, lost %llu, out of order %llu\n",
                  sc->name, (unsigned long long)st->total, (unsigned long long)st->ss.delivered,
                  (unsigned long long)st->ss.filled, (unsigned long long)st->ss.gaps,
                  (unsigned long long)st->ss.duplicates, (unsigned long long)st->ss.lost,
                  (unsigned long long)st->bad);
}

/* The subscriber: every sample once, in order; the ring held them all, so none lost. */
static void s_check_stream(const scenario *sc, const stream *st)
{
    if (st->stream_rc != LUGRE_OK || st->sub_rc != LUGRE_OK)
        print_error("%s: stream %s, subscriber %s: %s\n", sc->name, lugre_strerror(st->stream_rc),
                    lugre_strerror(st->sub_rc), st->msg);
    assert_int_equal(st->stream_rc, LUGRE_OK);
    assert_int_equal(st->sub_rc, LUGRE_OK);
    assert_true(st->total > 0);
    assert_int_equal(st->bad, 0);
    assert_int_equal(st->ss.next_seq, st->total);
    assert_int_equal(st->ss.delivered, st->total);
    assert_int_equal(st->ss.lost, 0);
}

/* The clients, the streamer and the subscriber under sc's fault; every check. */
static void s_run(const scenario *sc)
{
    proc_daemon d;
    assert_int_equal(proc_lugred_start(&d, s_lugred, "error", NULL, NULL, 30), 0);
    unsigned ports[2] = {netfault_port(d.rpc), netfault_port(d.pub)};
    assert_true(ports[0] && ports[1]);
    netfault_tally t0;
    netfault_tally_get(&t0);
    /* the streaming session, and its subscriber, before the faults */
    stream st;
    lugre_client *c = s_stream_session(&d, &st);
    pthread_t sub_th, stream_th, th[CLIENTS];
    assert_int_equal(pthread_create(&sub_th, NULL, s_subscriber, &st), 0);
    if (sc->kind != NETFAULT_PARTITION)
        assert_int_equal(netfault_apply(sc->kind, sc->per_mille, ports, 2), 0);
    double t_start = now_s();
    assert_int_equal(pthread_create(&stream_th, NULL, s_streamer, &st), 0);
    int go = 0;
    worker w[CLIENTS];
    s_start_workers(sc, d.rpc, &go, w, th);
    int partitioned = sc->kind == NETFAULT_PARTITION ? s_partition(sc, w, ports, &go) : 0;
    assert_int_equal(partitioned, sc->kind == NETFAULT_PARTITION ? CLIENTS : 0);
    s_join_workers(sc, w, th);
    double wall = now_s() - t_start;
    __atomic_store_n(&st.stop, 1, __ATOMIC_RELAXED);
    pthread_join(stream_th, NULL);
    pthread_join(sub_th, NULL);
    netfault_tally t1;
    netfault_tally_get(&t1);
    int fds_faulted = s_count_fds(d.pid);
    assert_int_equal(netfault_apply(NETFAULT_NONE, 0, ports, 2), 0);
    /* the daemon's own view, healed */
    totals k = s_check_clients(sc, w, c);
    lugre_stats s;
    assert_int_equal(lugre_client_stats(c, &s), LUGRE_OK);
    s_print(sc, wall, &k, &s, &t0, &t1, fds_faulted, &st);
    assert_int_equal(k.lost, 0);
    assert_int_equal(k.doubled, 0);
    assert_int_equal(s.sessions, CLIENTS + 1);
    assert_int_equal(s.sessions_created, CLIENTS * (1 + CHURN) + 1);
    /* the fault did happen */
    if (sc->kind == NETFAULT_RESET)
        assert_true(t1.resets > t0.resets);
    else
        assert_true(t1.dropped > t0.dropped);
    assert_true(k.retries > 0);
    if (sc->kind == NETFAULT_PARTITION)
        assert_int_equal(t1.partitions - t0.partitions, 1);
    s_check_stream(sc, &st);
    lugre_client_destroy(&c);
    assert_int_equal(proc_daemon_stop(&d), 0);
}

static void test_random_drop(void **state)
{
    (void)state;
    scenario sc = {"drop 5 %", NETFAULT_DROP, 50, 150, 0};
    s_run(&sc);
}

static void test_partition(void **state)
{
    (void)state;
    scenario sc = {"partition 10 s", NETFAULT_PARTITION, 0, 120, 0.02};
    s_run(&sc);
}

static void test_resets(void **state)
{
    (void)state;
    scenario sc = {"reset 2 %", NETFAULT_RESET, 20, 150, 0};
    s_run(&sc);
}

int main(int argc, char **argv)
{
    char why[256];
    int rc = netfault_reexec(argv, "-n", why, sizeof why);
    if (rc == NETFAULT_INSIDE)
        rc = netfault_setup(why, sizeof why);
    else
        return rc == NETFAULT_SKIP ? netfault_skip(why) : rc;
    if (rc == NETFAULT_SKIP)
        return netfault_skip(why);
    s_lugred = argc > 1 ? argv[1] : "lugred";
    signal(SIGPIPE, SIG_IGN);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_drop),
        cmocka_unit_test(test_partition),
        cmocka_unit_test(test_resets),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
