/* test_subscriber.c: the stream subscriber against a fake PUB (in the test) and a fake
 * ReadTrace peer (a thread): in-order delivery, gap detection and filling, lost samples
 * counted, duplicates skipped, malformed batches, topic isolation, catching up, events once. */
#include <math.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <zmq.h>

#include "support/fake_peer.h"
#include "lugre/client.h"

#define SID         1u
#define MAX_SAMPLES 4096

/* The samples of the fake session: seq k has t = 0.01 (k + 1), x = k, and so on. */
static double s_col(int c, uint64_t k)
{
    return c == 0 ? 0.01 * (double)(k + 1) : 1000.0 * c + (double)k;
}

typedef struct ring_state {
    pthread_mutex_t mu;
    uint64_t oldest, next; /* what the fake ring holds: [oldest, next) */
    int reads;             /* ReadTrace requests served */
    uint64_t last_from;
    int fail; /* answer ReadTrace with NOT_FOUND */
    Lugre__V1__ReadTraceReply rt;
    Lugre__V1__TraceBatch tb;
    Lugre__V1__Error err;
    double cols[8][MAX_SAMPLES];
} ring_state;

static fake_action s_ring_handle(void *arg, const Lugre__V1__Request *req, Lugre__V1__Reply *rep,
                                 fake_raw *raw)
{
    (void)raw;
    ring_state *st = arg;
    pthread_mutex_lock(&st->mu);
    if (req->body_case != LUGRE__V1__REQUEST__BODY_READ_TRACE || st->fail) {
        lugre__v1__error__init(&st->err);
        st->err.code = LUGRE__V1__ERROR_CODE__NOT_FOUND;
        st->err.message = "no such session";
        rep->error = &st->err;
        pthread_mutex_unlock(&st->mu);
        return FAKE_REPLY;
    }
    st->reads++;
    const Lugre__V1__ReadTrace *r = req->read_trace;
    st->last_from = r->from_seq;
    uint64_t from = r->from_seq < st->oldest ? st->oldest : r->from_seq;
    uint64_t n = from < st->next ? st->next - from : 0;
    uint64_t max = r->max_samples ? r->max_samples : 64;
    if (max > 64)
        max = 64;
    if (n > max)
        n = max;
    lugre__v1__read_trace_reply__init(&st->rt);
    lugre__v1__trace_batch__init(&st->tb);
    for (int c = 0; c < 8; c++)
        for (uint64_t i = 0; i < n; i++)
            st->cols[c][i] = s_col(c, from + i);
    st->tb.session_id = r->session_id;
    st->tb.first_seq = from;
    st->tb.lost = from - r->from_seq;
    FAKE_BATCH_COLUMNS(&st->tb, st->cols, (size_t)n);
    st->rt.batch = &st->tb;
    st->rt.oldest_seq = st->oldest;
    st->rt.next_seq = st->next;
    rep->body_case = LUGRE__V1__REPLY__BODY_READ_TRACE;
    rep->read_trace = &st->rt;
    pthread_mutex_unlock(&st->mu);
    return FAKE_REPLY;
}

/* What the subscriber delivered. */
typedef struct got {
    uint64_t seq[MAX_SAMPLES];
    size_t n;
    int out_of_order;
    int bad_value;
    int gaps;
    uint64_t gap_from, gap_to, gap_lost;
    int events;
    double event_t[64];
} got;

static void s_on_samples(void *arg, uint32_t id, const lugre_sample *s, size_t n)
{
    got *g = arg;
    for (size_t i = 0; i < n; i++) {
        if (id != SID || s[i].t != s_col(0, s[i].seq) || s[i].x != s_col(1, s[i].seq) ||
            s[i].u != s_col(7, s[i].seq))
            g->bad_value = 1;
        if (i > 0 && s[i].seq != s[i - 1].seq + 1)
            g->out_of_order = 1;
        if (g->n > 0 && s[i].seq <= g->seq[g->n - 1])
            g->out_of_order = 1;
        if (g->n < MAX_SAMPLES)
            g->seq[g->n++] = s[i].seq;
    }
}

static void s_on_gap(void *arg, uint32_t id, uint64_t from, uint64_t to, uint64_t lost)
{
    (void)id;
    got *g = arg;
    g->gaps++;
    g->gap_from = from;
    g->gap_to = to;
    g->gap_lost = lost;
}

static void s_on_events(void *arg, uint32_t id, const lugre_step_event *e, size_t n)
{
    (void)id;
    got *g = arg;
    for (size_t i = 0; i < n; i++)
        if (g->events < 64)
            g->event_t[g->events++] = e[i].ev.t;
}

typedef struct fixture {
    void *ctx;
    void *pub;
    fake_peer *peer;
    ring_state ring;
    lugre_client *rpc;
    lugre_subscriber *sub;
    got g;
} fixture;

static int s_setup(void **state)
{
    static unsigned counter;
    fixture *f = calloc(1, sizeof *f);
    if (!f)
        return -1;
    pthread_mutex_init(&f->ring.mu, NULL);
    f->ring.next = 1000;
    f->ctx = zmq_ctx_new();
    char rpc_ep[64], pub_ep[64];
    snprintf(rpc_ep, sizeof rpc_ep, "inproc://ring-%u", counter);
    snprintf(pub_ep, sizeof pub_ep, "inproc://pub-%u", counter++);
    if (fake_peer_start(&f->peer, f->ctx, rpc_ep, s_ring_handle, &f->ring) != 0)
        return -1;
    f->pub = zmq_socket(f->ctx, ZMQ_PUB);
    int linger = 0;
    zmq_setsockopt(f->pub, ZMQ_LINGER, &linger, sizeof linger);
    if (zmq_bind(f->pub, pub_ep) != 0)
        return -1;
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.zmq_ctx = f->ctx;
    o.timeout_ms = 1000;
    if (lugre_client_new(&f->rpc, rpc_ep, &o) != LUGRE_OK)
        return -1;
    lugre_subscriber_handler h = {
        .samples = s_on_samples, .events = s_on_events, .gap = s_on_gap, .arg = &f->g};
    if (lugre_subscriber_new(&f->sub, pub_ep, f->rpc, &h, f->ctx) != LUGRE_OK)
        return -1;
    if (lugre_subscriber_add(f->sub, SID, 0) != LUGRE_OK)
        return -1;
    *state = f;
    return 0;
}

static int s_teardown(void **state)
{
    fixture *f = *state;
    lugre_subscriber_destroy(&f->sub);
    assert_null(f->sub);
    lugre_client_destroy(&f->rpc);
    fake_peer_stop(&f->peer);
    zmq_close(f->pub);
    zmq_ctx_term(f->ctx);
    pthread_mutex_destroy(&f->ring.mu);
    free(f);
    return 0;
}

/* Publishes samples [first, first + n) of session sid, with events at the given times; bad
 * makes the columns differ in length. */
static void s_publish(fixture *f, uint32_t sid, uint64_t first, size_t n, const double *ev_t,
                      size_t n_ev, int bad)
{
    static double cols[8][256];
    Lugre__V1__TraceBatch tb = LUGRE__V1__TRACE_BATCH__INIT;
    for (int c = 0; c < 8; c++)
        for (size_t i = 0; i < n; i++)
            cols[c][i] = s_col(c, first + i);
    tb.session_id = sid;
    tb.first_seq = first;
    tb.step_index = first + n;
    FAKE_BATCH_COLUMNS(&tb, cols, n);
    if (bad)
        tb.n_u = n - 1;
    Lugre__V1__Event evs[8];
    Lugre__V1__Event *pev[8];
    for (size_t i = 0; i < n_ev && i < 8; i++) {
        lugre__v1__event__init(&evs[i]);
        evs[i].t = ev_t[i];
        evs[i].kind = LUGRE__V1__EVENT_KIND__SLIP;
        pev[i] = &evs[i];
    }
    tb.n_events = n_ev;
    tb.events = pev;
    size_t len = lugre__v1__trace_batch__get_packed_size(&tb);
    uint8_t *buf = malloc(len);
    assert_non_null(buf);
    lugre__v1__trace_batch__pack(&tb, buf);
    char topic[32];
    int tl = snprintf(topic, sizeof topic, "s/%u/", (unsigned)sid);
    zmq_send(f->pub, topic, (size_t)tl, ZMQ_SNDMORE);
    zmq_send(f->pub, buf, len, 0);
    free(buf);
}

/* Polls until the subscriber's next expected seq reaches `upto` (or 5 s pass). */
static void s_poll_until(fixture *f, uint64_t upto)
{
    for (int i = 0; i < 500; i++) {
        lugre_subscriber_stats st;
        assert_int_equal(lugre_subscriber_stats_get(f->sub, SID, &st), LUGRE_OK);
        if (st.next_seq >= upto)
            return;
        assert_true(lugre_subscriber_poll(f->sub, 10) >= 0);
    }
    fail_msg("subscriber did not reach seq %llu", (unsigned long long)upto);
}

/* The subscription takes a moment to reach the PUB socket: publish the first batch until it
 * arrives (repeats are duplicates the subscriber skips). */
static void s_sync(fixture *f, size_t n)
{
    const double ev[1] = {0.005};
    for (int i = 0; i < 500; i++) {
        s_publish(f, SID, 0, n, ev, 1, 0);
        lugre_subscriber_stats st;
        lugre_subscriber_poll(f->sub, 10);
        assert_int_equal(lugre_subscriber_stats_get(f->sub, SID, &st), LUGRE_OK);
        if (st.next_seq >= n)
            return;
    }
    fail_msg("no stream message arrived");
}

static void s_assert_consecutive(const got *g, uint64_t first, uint64_t n)
{
    assert_false(g->out_of_order);
    assert_false(g->bad_value);
    assert_int_equal(g->n, n);
    for (uint64_t i = 0; i < n; i++)
        assert_int_equal(g->seq[i], first + i);
}

static void test_in_order_delivery(void **state)
{
    fixture *f = *state;
    s_sync(f, 10);
    s_publish(f, SID, 10, 10, NULL, 0, 0);
    s_publish(f, SID, 20, 5, NULL, 0, 0);
    s_poll_until(f, 25);
    s_assert_consecutive(&f->g, 0, 25);
    lugre_subscriber_stats st;
    lugre_subscriber_stats_get(f->sub, SID, &st);
    assert_int_equal(st.gaps, 0);
    assert_int_equal(st.lost, 0);
    assert_int_equal(st.delivered, 25);
    assert_int_equal(f->ring.reads, 0);
    assert_int_equal(f->g.gaps, 0);
    /* the event of the first batch, once, however often the batch came */
    assert_int_equal(f->g.events, 1);
}

static void test_gap_filled_with_read_trace(void **state)
{
    fixture *f = *state;
    s_sync(f, 10);
    s_publish(f, SID, 20, 10, NULL, 0, 0); /* [10, 20) never arrives */
    s_poll_until(f, 30);
    s_assert_consecutive(&f->g, 0, 30);
    lugre_subscriber_stats st;
    lugre_subscriber_stats_get(f->sub, SID, &st);
    assert_int_equal(st.gaps, 1);
    assert_int_equal(st.filled, 10);
    assert_int_equal(st.lost, 0);
    assert_int_equal(f->g.gaps, 1);
    assert_int_equal(f->g.gap_from, 10);
    assert_int_equal(f->g.gap_to, 20);
    assert_int_equal(f->g.gap_lost, 0);
    pthread_mutex_lock(&f->ring.mu);
    assert_int_equal(f->ring.reads, 1);
    assert_int_equal(f->ring.last_from, 10);
    pthread_mutex_unlock(&f->ring.mu);
}

static void test_big_gap_filled_in_chunks(void **state)
{
    fixture *f = *state;
    lugre_subscriber_set_fill_chunk(f->sub, 16);
    s_sync(f, 10);
    s_publish(f, SID, 210, 10, NULL, 0, 0);
    s_poll_until(f, 220);
    s_assert_consecutive(&f->g, 0, 220);
    lugre_subscriber_stats st;
    lugre_subscriber_stats_get(f->sub, SID, &st);
    assert_int_equal(st.filled, 200);
    assert_true(f->ring.reads >= 200 / 16);
}

static void test_lost_samples_counted(void **state)
{
    fixture *f = *state;
    s_sync(f, 10);
    pthread_mutex_lock(&f->ring.mu);
    f->ring.oldest = 15; /* [10, 15) fell out of the ring */
    pthread_mutex_unlock(&f->ring.mu);
    s_publish(f, SID, 30, 10, NULL, 0, 0);
    s_poll_until(f, 40);
    assert_false(f->g.out_of_order);
    assert_false(f->g.bad_value);
    assert_int_equal(f->g.n, 35);
    assert_int_equal(f->g.seq[9], 9);
    assert_int_equal(f->g.seq[10], 15);
    assert_int_equal(f->g.seq[34], 39);
    lugre_subscriber_stats st;
    lugre_subscriber_stats_get(f->sub, SID, &st);
    assert_int_equal(st.lost, 5);
    assert_int_equal(st.filled, 15);
    assert_int_equal(st.gaps, 1);
    assert_int_equal(f->g.gap_lost, 5);
}

static void test_fill_failure_counts_lost(void **state)
{
    fixture *f = *state;
    s_sync(f, 10);
    pthread_mutex_lock(&f->ring.mu);
    f->ring.fail = 1;
    pthread_mutex_unlock(&f->ring.mu);
    s_publish(f, SID, 20, 10, NULL, 0, 0);
    s_poll_until(f, 30);
    assert_int_equal(f->g.n, 20);
    assert_int_equal(f->g.seq[10], 20);
    lugre_subscriber_stats st;
    lugre_subscriber_stats_get(f->sub, SID, &st);
    assert_int_equal(st.lost, 10);
    assert_int_equal(st.fill_errors, 1);
}

static void test_duplicates_and_overlap(void **state)
{
    fixture *f = *state;
    s_sync(f, 10);
    s_publish(f, SID, 5, 10, NULL, 0, 0); /* [5, 10) again, [10, 15) new */
    s_publish(f, SID, 0, 10, NULL, 0, 0); /* all old */
    s_publish(f, SID, 15, 1, NULL, 0, 0);
    s_poll_until(f, 16);
    s_assert_consecutive(&f->g, 0, 16);
    lugre_subscriber_stats st;
    lugre_subscriber_stats_get(f->sub, SID, &st);
    assert_true(st.duplicates >= 15);
    assert_int_equal(st.gaps, 0);
}

static void test_malformed_batch_then_fill(void **state)
{
    fixture *f = *state;
    s_sync(f, 10);
    s_publish(f, SID, 10, 10, NULL, 0, 1); /* columns of different lengths */
    zmq_send(f->pub, "s/1/", 4, ZMQ_SNDMORE);
    zmq_send(f->pub, "\xff\xff\xff", 3, 0); /* does not decode */
    s_publish(f, SID, 20, 10, NULL, 0, 0);
    s_poll_until(f, 30);
    s_assert_consecutive(&f->g, 0, 30);
    lugre_subscriber_stats st;
    lugre_subscriber_stats_get(f->sub, SID, &st);
    assert_int_equal(st.malformed, 2);
    assert_int_equal(st.filled, 10);
}

static void test_topic_isolation(void **state)
{
    fixture *f = *state;
    s_sync(f, 10);
    /* session 12's topic "s/12/" does not match "s/1/" */
    s_publish(f, 12, 10, 10, NULL, 0, 0);
    s_publish(f, SID, 10, 5, NULL, 0, 0);
    s_poll_until(f, 15);
    s_assert_consecutive(&f->g, 0, 15);
    assert_int_equal(lugre_subscriber_stats_get(f->sub, 12, &(lugre_subscriber_stats){0}),
                     LUGRE_ENOTFOUND);
}

static void test_catch_up_late_subscriber(void **state)
{
    fixture *f = *state;
    pthread_mutex_lock(&f->ring.mu);
    f->ring.next = 150; /* an idle session that already has 150 samples */
    pthread_mutex_unlock(&f->ring.mu);
    assert_int_equal(lugre_subscriber_catch_up(f->sub, SID), LUGRE_OK);
    s_assert_consecutive(&f->g, 0, 150);
    lugre_subscriber_stats st;
    lugre_subscriber_stats_get(f->sub, SID, &st);
    assert_int_equal(st.next_seq, 150);
    assert_int_equal(st.lost, 0);
    /* nothing new: a second catch up delivers nothing */
    assert_int_equal(lugre_subscriber_catch_up(f->sub, SID), LUGRE_OK);
    assert_int_equal(f->g.n, 150);
    assert_int_equal(lugre_subscriber_catch_up(f->sub, 99), LUGRE_ENOTFOUND);
}

static void test_add_remove(void **state)
{
    fixture *f = *state;
    assert_int_equal(lugre_subscriber_add(f->sub, SID, 0), LUGRE_ESTATE);
    assert_int_equal(lugre_subscriber_add(f->sub, 2, 5), LUGRE_OK);
    lugre_subscriber_stats st;
    assert_int_equal(lugre_subscriber_stats_get(f->sub, 2, &st), LUGRE_OK);
    assert_int_equal(st.next_seq, 5);
    assert_int_equal(lugre_subscriber_remove(f->sub, 2), LUGRE_OK);
    assert_int_equal(lugre_subscriber_remove(f->sub, 2), LUGRE_ENOTFOUND);
    assert_non_null(lugre_subscriber_socket(f->sub));
    lugre_subscriber *s = NULL;
    assert_int_equal(lugre_subscriber_new(&s, "", NULL, NULL, f->ctx), LUGRE_EINVAL);
    assert_int_equal(lugre_subscriber_new(&s, "bogus://x", NULL, NULL, f->ctx), LUGRE_EINVAL);
    assert_null(s);
    lugre_subscriber_destroy(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_in_order_delivery, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_gap_filled_with_read_trace, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_big_gap_filled_in_chunks, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_lost_samples_counted, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_fill_failure_counts_lost, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_duplicates_and_overlap, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_malformed_batch_then_fill, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_topic_isolation, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_catch_up_late_subscriber, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_add_remove, s_setup, s_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
