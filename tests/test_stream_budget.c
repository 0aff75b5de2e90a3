/* test_stream_budget.c: the stream's slow subscribers against the memory budget (docs/tenancy.md,
 * "the stream's subscribers"). lugred --memory-limit 128M --stream-queue 8M, one session
 * streaming with batch_samples 4096; a reading subscriber (the client library's, gap filling
 * by seq) and then SUB sockets that subscribe and never read, one at a time, until the ZAP
 * handler refuses one (HANDSHAKE_FAILED_AUTH on its monitor) because its reservation does
 * not fit; a Create that needs more than what is left is refused too. After a fixed number of
 * steps lugred's peak RSS (VmHWM) is within the budget plus SLACK, the reader got every
 * sample, and once the slow SUBs close their reservations are back (Stats
 * memory_stream_bytes).
 *
 * argv[1]: the lugred binary. Prints the figures: VmHWM, and what each slow subscriber's queue
 * costs (the RSS growth over the queues' bytes). */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zmq.h>

#include "lugre/client.h"
#include "support/clock.h"
#include "support/proc.h"

#define MIB        (1024.0 * 1024.0)
#define QUEUE      (8u << 20)   /* --stream-queue */
#define MAX_SLOW   32           /* slow SUBs tried at most: the budget refuses one well before */
#define STEP_N     16384u       /* steps per Step: less than the ring, so a gap can be filled */
#define STEP_CALLS 96u          /* 1.5 M samples in all: every slow queue fills many times over */
#define SLACK      (24.0 * MIB) /* lugred beside the budget: the program, libzmq, the allocator */

#if defined(__SANITIZE_ADDRESS__) /* ASan's shadow memory is not lugred's */
#define CHECK_RSS 0
#else
#define CHECK_RSS 1
#endif

static const char *s_lugred;

static lugre_client *s_client(const char *ep)
{
    lugre_client_opts o;
    memset(&o, 0, sizeof o);
    o.timeout_ms = 30000;
    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, ep, &o), LUGRE_OK);
    lugre_hello_info h;
    assert_int_equal(lugre_client_hello(c, &h), LUGRE_OK);
    return c;
}

typedef struct slow_sub {
    void *sub, *mon;
} slow_sub;

/* A SUB that subscribes to everything and never reads (its own queue one message, its
 * kernel buffer small: the daemon's queue is what fills), no reconnection; waits for its
 * handshake's outcome. 1: admitted, 0: refused by the ZAP handler. */
static int s_slow_connect(void *ctx, const char *pub, int i, slow_sub *out)
{
    char ep[64];
    snprintf(ep, sizeof ep, "inproc://slow-mon-%d", i);
    out->sub = zmq_socket(ctx, ZMQ_SUB);
    assert_non_null(out->sub);
    int one = 1, small = 4096, never = -1, zero = 0;
    zmq_setsockopt(out->sub, ZMQ_RCVHWM, &one, sizeof one);
    zmq_setsockopt(out->sub, ZMQ_RCVBUF, &small, sizeof small);
    zmq_setsockopt(out->sub, ZMQ_RECONNECT_IVL, &never, sizeof never);
    zmq_setsockopt(out->sub, ZMQ_LINGER, &zero, sizeof zero);
    zmq_setsockopt(out->sub, ZMQ_SUBSCRIBE, "", 0);
    assert_int_equal(zmq_socket_monitor(out->sub, ep, ZMQ_EVENT_ALL), 0);
    out->mon = zmq_socket(ctx, ZMQ_PAIR);
    assert_int_equal(zmq_connect(out->mon, ep), 0);
    assert_int_equal(zmq_connect(out->sub, pub), 0);
    zmq_setsockopt(out->mon, ZMQ_RCVTIMEO, &(int){30000}, sizeof(int));
    for (;;) {
        zmq_msg_t m;
        zmq_msg_init(&m);
        assert_true(zmq_msg_recv(&m, out->mon, 0) >= 0); /* a deadline of 30 s each */
        uint16_t ev;
        memcpy(&ev, zmq_msg_data(&m), sizeof ev);
        zmq_msg_close(&m);
        zmq_msg_init(&m);
        assert_true(zmq_msg_recv(&m, out->mon, 0) >= 0); /* the endpoint frame */
        zmq_msg_close(&m);
        if (ev == ZMQ_EVENT_HANDSHAKE_SUCCEEDED)
            return 1;
        if (ev == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH)
            return 0;
        assert_true(ev != ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL &&
                    ev != ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL);
    }
}

static void s_slow_close(slow_sub *s)
{
    zmq_socket_monitor(s->sub, NULL, 0);
    zmq_close(s->mon);
    zmq_close(s->sub);
}

typedef struct reader {
    uint64_t next, bad;
} reader;

static void s_samples(void *arg, uint32_t id, const lugre_sample *s, size_t n)
{
    (void)id;
    reader *r = arg;
    for (size_t i = 0; i < n; i++)
        r->bad += s[i].seq != r->next++;
}

static uint64_t s_stream_bytes(lugre_client *c)
{
    lugre_stats st;
    assert_int_equal(lugre_client_stats(c, &st), LUGRE_OK);
    return st.memory_stream_bytes;
}

static void test_slow_subscribers(void **state)
{
    (void)state;
    const char *extra[] = {"--memory-limit", "128M", "--stream-queue", "8M", NULL};
    proc_daemon d;
    assert_int_equal(proc_lugred_start(&d, s_lugred, "info", extra, NULL, 30), 0);
    lugre_client *c = s_client(d.rpc);
    lugre_create_opts o;
    lugre_create_opts_init(&o);
    o.stream = 1;
    o.batch_samples = 4096;
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c, &o, &info), LUGRE_OK);
    /* the reader first: it holds one reservation */
    reader rd = {0};
    lugre_subscriber_handler h = {.samples = s_samples, .arg = &rd};
    lugre_subscriber *sub = NULL;
    assert_int_equal(lugre_subscriber_new(&sub, d.pub, c, &h, NULL), LUGRE_OK);
    assert_int_equal(lugre_subscriber_add(sub, info.id, 0), LUGRE_OK);
    double deadline = now_s() + 60;
    while (s_stream_bytes(c) != QUEUE) { /* its handshake is done */
        assert_true(now_s() < deadline);
        (void)lugre_subscriber_poll(sub, 10);
    }
    lugre_stats st;
    assert_int_equal(lugre_client_stats(c, &st), LUGRE_OK);
    uint64_t room = st.memory_limit_bytes - st.memory_used_bytes;
    /* slow SUBs until one is refused: as many as the budget has room for */
    void *ctx = zmq_ctx_new();
    slow_sub slow[MAX_SLOW];
    int admitted = 0, refused = 0;
    for (int i = 0; i < MAX_SLOW && !refused; i++) {
        if (s_slow_connect(ctx, d.pub, i, &slow[i]))
            admitted++;
        else
            refused = 1;
    }
    assert_true(refused);
    assert_int_equal(admitted, (int)(room / QUEUE));
    assert_int_equal(s_stream_bytes(c), (uint64_t)(admitted + 1) * QUEUE);
    assert_int_equal(lugre_client_stats(c, &st), LUGRE_OK);
    assert_true(st.handshake_failures >= 1); /* the refusal, counted */
    print_message("  %d slow subscribers admitted (%.0f MiB of room), the next refused; the "
                  "subscribers hold %.0f MiB of the %.0f MiB budget\n",
                  admitted, room / MIB, st.memory_stream_bytes / MIB, st.memory_limit_bytes / MIB);
    /* the sessions' creates are refused now: the subscribers hold the memory */
    lugre_create_opts big = o;
    big.ring_capacity = 1u << 18; /* 19 MiB */
    lugre_session_info bi;
    assert_int_equal(lugre_client_create(c, &big, &bi), LUGRE_ELIMIT);
    assert_non_null(strstr(lugre_client_last_error(c)->message, "memory budget"));
    /* steps: every slow queue fills to its high-water mark; the reader keeps up */
    double rss0 = proc_status_bytes(d.pid, "VmRSS");
    uint64_t step = 0;
    for (unsigned k = 0; k < STEP_CALLS; k++) {
        lugre_step_result res = {0}; /* no events wanted */
        assert_int_equal(lugre_client_step(c, info.id, step, STEP_N, NULL, &res), LUGRE_OK);
        step += STEP_N;
        while (lugre_subscriber_poll(sub, 0) > 0)
            ;
        assert_int_equal(lugre_subscriber_catch_up(sub, info.id), LUGRE_OK);
    }
    lugre_subscriber_stats ss;
    assert_int_equal(lugre_subscriber_stats_get(sub, info.id, &ss), LUGRE_OK);
    lugre_session_detail det;
    assert_int_equal(lugre_client_get(c, info.id, &det), LUGRE_OK);
    assert_int_equal(rd.next, det.counters.next_seq); /* every sample, in order */
    assert_true(rd.next >= step);
    assert_int_equal(rd.bad, 0);
    assert_int_equal(ss.lost, 0);
    double hwm = proc_status_bytes(d.pid, "VmHWM");
    double rss = proc_status_bytes(d.pid, "VmRSS");
    print_message("  after %llu steps (%llu samples, %llu batches received, %llu filled by "
                  "ReadTrace): lugred VmHWM %.1f MiB, VmRSS %.1f MiB (%.1f MiB before the "
                  "steps); budget %.0f MiB + slack %.0f MiB; %.2f MiB a slow subscriber "
                  "(its queue: %.0f MiB)\n",
                  (unsigned long long)step, (unsigned long long)rd.next,
                  (unsigned long long)ss.batches, (unsigned long long)ss.filled, hwm / MIB,
                  rss / MIB, rss0 / MIB, st.memory_limit_bytes / MIB, SLACK / MIB,
                  (rss - rss0) / admitted / MIB, QUEUE / MIB);
    if (CHECK_RSS)
        assert_true(hwm <= st.memory_limit_bytes + SLACK);
    /* the slow ones go: their reservations are back */
    for (int i = 0; i < admitted + refused; i++)
        s_slow_close(&slow[i]);
    deadline = now_s() + 60;
    while (s_stream_bytes(c) != QUEUE) {
        assert_true(now_s() < deadline);
        sleep_ms(20);
    }
    assert_int_equal(lugre_client_create(c, &big, &bi), LUGRE_OK); /* room again */
    zmq_ctx_term(ctx);
    lugre_subscriber_destroy(&sub);
    lugre_client_destroy(&c);
    assert_int_equal(proc_daemon_stop(&d), 0);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s LUGRED\n", argv[0]);
        return 2;
    }
    s_lugred = argv[1];
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_slow_subscribers)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
