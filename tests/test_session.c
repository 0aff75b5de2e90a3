/* test_session.c: one session (server/session.c): stepping with and without a ring,
 * decimation, batches published as they fill, the exactly-once reply cache, reset, and the
 * real-time clock arithmetic. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "session.h"
#include "session_impl.h" /* white-box: sets fields directly */

#define ERRLEN 256

typedef struct counter {
    int messages;
    uint64_t samples, next_first;
    int gap;
} counter;

static int s_count(void *ud, const void *topic, size_t tlen, const void *data, size_t len)
{
    counter *c = ud;
    (void)topic, (void)tlen;
    Lugre__V1__TraceBatch *tb = lugre__v1__trace_batch__unpack(NULL, len, data);
    assert_non_null(tb);
    if (tb->n_t && tb->first_seq != c->next_first)
        c->gap = 1;
    c->next_first = tb->first_seq + tb->n_t;
    c->samples += tb->n_t;
    c->messages++;
    lugre__v1__trace_batch__free_unpacked(tb, NULL);
    return 0;
}

static lugri_session *new_session(uint32_t ring, int stream, uint32_t batch, uint32_t dec)
{
    lugre_model m;
    lugre_solver_opts o;
    lugre_model_default(&m);
    lugre_solver_opts_default(&o);
    lugre_sim *sim = NULL;
    char err[ERRLEN];
    assert_int_equal(lugre_sim_new(&sim, &m, &o, err, sizeof err), LUGRE_OK);
    lugri_session_opts so = {.label = "lbl",
                             .preset = "paper-fig4",
                             .rt_factor = 1,
                             .stream_enabled = stream,
                             .decimation = dec,
                             .batch = batch,
                             .ring_capacity = ring};
    lugri_session *s = NULL;
    assert_int_equal(lugri_session_new(&s, 5, &sim, &so, 1234, err, sizeof err), LUGRE_OK);
    assert_null(sim); /* the session owns it now */
    return s;
}

static void test_plain(void **state)
{
    (void)state;
    lugri_session *s = new_session(0, 0, 1, 1);
    assert_string_equal(lugri_session_label(s), "lbl");
    assert_int_equal(lugri_session_created_ms(s), 1234);
    assert_null(lugri_session_ring(s));
    assert_null(lugri_session_stream(s));
    lugre_step_out out;
    char err[ERRLEN];
    for (int i = 0; i < 10; i++)
        assert_int_equal(lugri_session_step(s, &out, NULL, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugri_session_steps(s), 10);
    assert_int_equal(out.step_index, 10);
    assert_int_equal(lugri_session_next_seq(s), 0);
    assert_int_equal(lugri_session_ring_bytes(s), 0);
    lugri_session_flush(s, NULL);
    lugri_session_destroy(&s);
    assert_null(s);
    lugri_session_destroy(&s);
}

static void test_ring_and_decimation(void **state)
{
    (void)state;
    lugri_session *s = new_session(8, 0, 1, 2); /* a ring for ReadTrace, no stream */
    lugre_step_out out;
    char err[ERRLEN];
    for (int i = 0; i < 10; i++)
        assert_int_equal(lugri_session_step(s, &out, NULL, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugri_session_next_seq(s), 5); /* every second step */
    size_t idx;
    assert_int_equal(lugri_ring_span(lugri_session_ring(s), 4, 1, &idx), 1);
    assert_int_equal(lugri_session_ring(s)->step[idx], 10);
    assert_true(fabs(lugri_session_ring(s)->col[LUGRI_COL_T][idx] - 0.1) < 1e-12);
    assert_true(lugri_session_ring(s)->col[LUGRI_COL_VP][idx] == 2.0); /* the paper's vp */
    assert_true(lugri_session_ring_bytes(s) > 0);
    lugri_session_destroy(&s);
}

static void test_stream_batches(void **state)
{
    (void)state;
    counter c = {0};
    lugri_sink sink = {.send = s_count, .ud = &c};
    lugri_session *s = new_session(64, 1, 16, 1);
    lugre_step_out out;
    char err[ERRLEN];
    for (int i = 0; i < 100; i++)
        assert_int_equal(lugri_session_step(s, &out, &sink, err, sizeof err), LUGRE_OK);
    /* full batches went out as they filled; the rest waits for the flush */
    assert_int_equal(c.samples, 96);
    lugri_session_flush(s, &sink);
    assert_int_equal(c.samples, 100);
    assert_false(c.gap);
    assert_int_equal(lugri_session_stream(s)->published, 100);
    free(sink.buf);
    lugri_session_destroy(&s);
}

#define CID 0x0123456789abcdefull /* a client's Request.client_id */

static void test_reply_cache(void **state)
{
    (void)state;
    lugri_session *s = new_session(0, 0, 1, 1);
    size_t len;
    assert_null(lugri_session_cached_reply(s, CID, 1, 0, &len));
    uint8_t bytes[3] = {1, 2, 3};
    assert_int_equal(lugri_session_cache_reply(s, CID, 7, 40, bytes, 3), LUGRE_OK);
    const uint8_t *b = lugri_session_cached_reply(s, CID, 7, 40, &len);
    assert_non_null(b);
    assert_int_equal(len, 3);
    assert_memory_equal(b, bytes, 3);
    assert_null(lugri_session_cached_reply(s, CID, 7, 41, &len));     /* other expected index */
    assert_null(lugri_session_cached_reply(s, CID, 8, 40, &len));     /* other request */
    assert_null(lugri_session_cached_reply(s, CID + 1, 7, 40, &len)); /* another client */
    assert_null(lugri_session_cached_reply(s, 0, 7, 40, &len));       /* one without an id */
    uint8_t big[1000] = {9};
    assert_int_equal(lugri_session_cache_reply(s, CID, 8, 41, big, sizeof big), LUGRE_OK);
    assert_null(lugri_session_cached_reply(s, CID, 7, 40, &len)); /* only the last one */
    assert_non_null(lugri_session_cached_reply(s, CID, 8, 41, &len));
    assert_int_equal(len, sizeof big);
    lugri_session_forget_reply(s);
    assert_null(lugri_session_cached_reply(s, CID, 8, 41, &len));
    lugri_session_destroy(&s);
}

static void test_reset(void **state)
{
    (void)state;
    lugri_session *s = new_session(32, 0, 1, 1);
    lugre_step_out out;
    char err[ERRLEN];
    for (int i = 0; i < 5; i++)
        lugri_session_step(s, &out, NULL, err, sizeof err);
    uint8_t b = 1;
    lugri_session_cache_reply(s, CID, 1, 0, &b, 1);
    lugri_session_sched_of(s)->run = LUGRI_RUN_UNTIL;
    lugri_session_reset(s, 100.0);
    assert_int_equal(lugre_sim_step_index(lugri_session_sim(s)), 0);
    assert_int_equal(lugri_session_sched_of(s)->run, LUGRI_RUN_NONE);
    size_t len;
    assert_null(lugri_session_cached_reply(s, CID, 1, 0, &len));
    /* the trace sequence goes on: no number is reused */
    lugri_session_step(s, &out, NULL, err, sizeof err);
    assert_int_equal(lugri_session_next_seq(s), 6);
    lugri_session_destroy(&s);
}

static void test_realtime_clock(void **state)
{
    (void)state;
    lugri_session *s = new_session(0, 0, 1, 1);
    s->rt_factor = 2.0; /* two simulated seconds per wall second; dt = 0.01 */
    lugri_session_sched_of(s)->rt_wall0_ms = 1000.0;
    lugri_session_sched_of(s)->rt_step0 = 7;
    assert_int_equal(lugri_session_rt_due(s, 900.0), 7);
    assert_int_equal(lugri_session_rt_due(s, 1000.0), 7);
    assert_int_equal(lugri_session_rt_due(s, 1100.0), 7 + 20);
    assert_int_equal(lugri_session_rt_due(s, 2000.0), 7 + 200);
    lugri_session_destroy(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plain),          cmocka_unit_test(test_ring_and_decimation),
        cmocka_unit_test(test_stream_batches), cmocka_unit_test(test_reply_cache),
        cmocka_unit_test(test_reset),          cmocka_unit_test(test_realtime_clock),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
