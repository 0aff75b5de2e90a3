/* test_stream.c: the trace ring (server/ring.c) and stream batching (server/stream.c): topics,
 * gap-free sequence numbers, batches split at the ring's wrap and at configuration changes,
 * events carried once, ReadTrace copies with `lost`. Published bytes are caught by a sink and
 * decoded as a subscriber would. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "stream.h"

typedef struct catcher {
    int n;
    char topic[8][32];
    Lugre__V1__TraceBatch *tb[8];
    size_t largest; /* bytes of the largest message */
} catcher;

static int s_catch(void *ud, const void *topic, size_t tlen, const void *data, size_t len)
{
    catcher *c = ud;
    if (c->n >= 8)
        return -1;
    snprintf(c->topic[c->n], sizeof c->topic[0], "%.*s", (int)tlen, (const char *)topic);
    c->tb[c->n] = lugre__v1__trace_batch__unpack(NULL, len, data);
    if (len > c->largest)
        c->largest = len;
    assert_non_null(c->tb[c->n]);
    c->n++;
    return 0;
}

static void catcher_clear(catcher *c)
{
    for (int i = 0; i < c->n; i++)
        lugre__v1__trace_batch__free_unpacked(c->tb[i], NULL);
    c->n = 0;
}

static void push(lugri_ring *r, int k, uint32_t version)
{
    lugri_ring_sample s = {.step = (uint64_t)k + 1, .version = version};
    for (int c = 0; c < LUGRI_NCOLS; c++)
        s.col[c] = k * 10.0 + c; /* column c of sample k */
    lugri_ring_push(r, &s);
}

static void test_topic(void **state)
{
    (void)state;
    char a[32], b[32];
    lugri_stream_topic(a, sizeof a, 1);
    lugri_stream_topic(b, sizeof b, 12);
    assert_string_equal(a, "s/1/");
    assert_string_equal(b, "s/12/");
    assert_true(strncmp(b, a, strlen(a)) != 0); /* a SUB on s/1/ does not get session 12 */
}

static void test_ring(void **state)
{
    (void)state;
    lugri_ring *r;
    assert_int_equal(lugri_ring_new(&r, 0), LUGRE_EINVAL);
    assert_int_equal(lugri_ring_new(&r, 10), LUGRE_OK);
    for (int k = 0; k < 25; k++)
        push(r, k, 1);
    assert_int_equal(r->next_seq, 25);
    assert_int_equal(lugri_ring_oldest(r), 15);
    size_t idx;
    assert_int_equal(lugri_ring_span(r, 14, 100, &idx), 0); /* overwritten */
    assert_int_equal(lugri_ring_span(r, 25, 100, &idx), 0); /* not yet */
    assert_int_equal(lugri_ring_span(r, 15, 100, &idx), 5); /* 15..19 then it wraps */
    assert_int_equal(idx, 5);
    assert_true(r->col[LUGRI_COL_X][idx] == 15 * 10.0 + LUGRI_COL_X);
    assert_int_equal(lugri_ring_span(r, 20, 3, &idx), 3);
    assert_int_equal(idx, 0);
    assert_true(lugri_ring_bytes_for(10) > 10 * 8 * sizeof(double));
    lugri_ring_destroy(&r);
    assert_null(r);
}

static void test_batches_gap_free(void **state)
{
    (void)state;
    lugri_ring *r;
    lugri_stream *st;
    catcher c = {0};
    lugri_sink sink = {.send = s_catch, .ud = &c};
    assert_int_equal(lugri_ring_new(&r, 10), LUGRE_OK);
    assert_int_equal(lugri_stream_new(&st, 8, 0), LUGRE_OK);
    assert_int_equal(lugri_stream_flush(st, r, 7, 1, &sink), 0); /* nothing pending */
    for (int k = 0; k < 8; k++)
        push(r, k, 1);
    assert_int_equal(lugri_stream_pending(st, r), 8);
    assert_int_equal(lugri_stream_flush(st, r, 7, 1, &sink), 1);
    assert_string_equal(c.topic[0], "s/7/");
    assert_int_equal(c.tb[0]->first_seq, 0);
    assert_int_equal(c.tb[0]->n_t, 8);
    assert_int_equal(c.tb[0]->step_index, 8);
    catcher_clear(&c);
    /* 8 more: storage 8, 9, then 0..5: split where the ring wraps, no gap */
    for (int k = 8; k < 16; k++)
        push(r, k, 1);
    assert_int_equal(lugri_stream_flush(st, r, 7, 1, &sink), 2);
    assert_int_equal(c.tb[0]->first_seq, 8);
    assert_int_equal(c.tb[0]->n_t, 2);
    assert_int_equal(c.tb[1]->first_seq, 10);
    assert_int_equal(c.tb[1]->n_t, 6);
    for (int b = 0; b < 2; b++) {
        const Lugre__V1__TraceBatch *tb = c.tb[b];
        assert_true(tb->n_x == tb->n_t && tb->n_v == tb->n_t && tb->n_z == tb->n_t &&
                    tb->n_l == tb->n_t && tb->n_friction == tb->n_t && tb->n_vp == tb->n_t &&
                    tb->n_u == tb->n_t);
        for (size_t i = 0; i < tb->n_t; i++) {
            double k = (double)(tb->first_seq + i);
            assert_true(tb->t[i] == k * 10 + LUGRI_COL_T);
            assert_true(tb->friction[i] == k * 10 + LUGRI_COL_F);
            assert_true(tb->u[i] == k * 10 + LUGRI_COL_U);
        }
    }
    assert_int_equal(st->published, 16);
    catcher_clear(&c);
    /* a configuration change splits a batch: one version per batch */
    push(r, 16, 1);
    push(r, 17, 2);
    push(r, 18, 2);
    assert_int_equal(lugri_stream_flush(st, r, 7, 2, &sink), 2);
    assert_int_equal(c.tb[0]->config_version, 1);
    assert_int_equal(c.tb[0]->n_t, 1);
    assert_int_equal(c.tb[1]->config_version, 2);
    assert_int_equal(c.tb[1]->first_seq, 17);
    catcher_clear(&c);
    free(sink.buf); /* the sink's owner owns its scratch buffer */
    lugri_stream_destroy(&st);
    lugri_ring_destroy(&r);
}

static void test_events(void **state)
{
    (void)state;
    lugri_ring *r;
    lugri_stream *st;
    catcher c = {0};
    lugri_sink sink = {.send = s_catch, .ud = &c};
    assert_int_equal(lugri_ring_new(&r, 64), LUGRE_OK);
    assert_int_equal(lugri_stream_new(&st, 4, 0), LUGRE_OK);
    lugre_event e = {.t = 0.5, .kind = LUGRE_EV_SLIP, .direction = 1, .s = {1, 2, 3, 4}};
    lugri_stream_event(st, &e, 50);
    /* events alone still travel, in a batch without samples */
    assert_int_equal(lugri_stream_flush(st, r, 3, 1, &sink), 1);
    assert_int_equal(c.tb[0]->n_t, 0);
    assert_int_equal(c.tb[0]->n_events, 1);
    assert_int_equal(c.tb[0]->events[0]->kind, LUGRE__V1__EVENT_KIND__SLIP);
    assert_int_equal(c.tb[0]->events[0]->step_index, 50);
    assert_true(c.tb[0]->events[0]->state->v == 3);
    catcher_clear(&c);
    /* events past every sample's step ride in the last message; too many are counted */
    for (int i = 0; i < LUGRI_STREAM_EVENTS + 5; i++)
        lugri_stream_event(st, &e, 60);
    for (int k = 0; k < 10; k++)
        push(r, k, 1);
    assert_int_equal(lugri_stream_flush(st, r, 3, 1, &sink), 3);
    assert_int_equal(c.tb[0]->n_events, 0);
    assert_int_equal(c.tb[0]->events_dropped, 5);
    assert_int_equal(c.tb[1]->n_events, 0);
    assert_int_equal(c.tb[2]->n_t, 2);
    assert_int_equal(c.tb[2]->n_events, LUGRI_STREAM_EVENTS);
    catcher_clear(&c);
    free(sink.buf); /* the sink's owner owns its scratch buffer */
    lugri_stream_destroy(&st);
    lugri_ring_destroy(&r);
}

/* A batch above LUGRI_STREAM_MAX_SAMPLES goes out as consecutive messages of at most that
 * many samples, each event with the message that holds its step, each under
 * LUGRI_STREAM_MSG_MAX bytes even with every event slot full of wide values. */
static void test_split(void **state)
{
    (void)state;
    lugri_ring *r;
    lugri_stream *st;
    catcher c = {0};
    lugri_sink sink = {.send = s_catch, .ud = &c};
    assert_int_equal(lugri_ring_new(&r, 4096), LUGRE_OK);
    assert_int_equal(lugri_stream_new(&st, 4096, 0), LUGRE_OK);
    const int n = 2 * LUGRI_STREAM_MAX_SAMPLES + 100;
    for (int k = 0; k < n; k++)
        push(r, k, 1); /* sample k has step k + 1 */
    uint64_t steps[] = {5, LUGRI_STREAM_MAX_SAMPLES + 1, LUGRI_STREAM_MAX_SAMPLES + 16,
                        (uint64_t)n};
    lugre_event e = {.t = 0.1, .kind = LUGRE_EV_STICK, .direction = -1, .s = {1, 2, 3, 4}};
    for (int i = 0; i < 4; i++)
        lugri_stream_event(st, &e, steps[i]);
    assert_int_equal(lugri_stream_flush(st, r, 9, 1, &sink), 3);
    uint64_t next = 0;
    for (int b = 0; b < 3; b++) {
        assert_true(c.tb[b]->n_t <= LUGRI_STREAM_MAX_SAMPLES);
        assert_int_equal(c.tb[b]->first_seq, next); /* contiguous */
        next += c.tb[b]->n_t;
        for (size_t i = 0; i < c.tb[b]->n_events; i++) { /* within the message's steps */
            uint64_t first_step = c.tb[b]->first_seq + 1;
            assert_true(c.tb[b]->events[i]->step_index >= first_step);
            assert_true(c.tb[b]->events[i]->step_index <= c.tb[b]->step_index);
        }
    }
    assert_int_equal(next, n);
    assert_int_equal(c.tb[0]->n_events, 1);
    assert_int_equal(c.tb[1]->n_events, 2);
    assert_int_equal(c.tb[2]->n_events, 1);
    catcher_clear(&c);
    /* the worst case: a full message and every event slot, with values of full width */
    for (int k = 0; k < LUGRI_STREAM_MAX_SAMPLES; k++)
        push(r, k, UINT32_MAX);
    lugre_event w = {.t = 1e300, .kind = LUGRE_EV_SLIP, .direction = -1, .s = {-1, -2, -3, -4}};
    for (int i = 0; i < LUGRI_STREAM_EVENTS + 1; i++)
        lugri_stream_event(st, &w, UINT64_MAX);
    st->deadline_misses = UINT64_MAX;
    c.largest = 0;
    assert_int_equal(lugri_stream_flush(st, r, UINT32_MAX, UINT32_MAX, &sink), 1);
    assert_int_equal(c.tb[0]->n_events, LUGRI_STREAM_EVENTS);
    assert_true(c.largest <= LUGRI_STREAM_MSG_MAX);
    catcher_clear(&c);
    free(sink.buf);
    lugri_stream_destroy(&st);
    lugri_ring_destroy(&r);
}

static void test_read(void **state)
{
    (void)state;
    lugri_ring *r;
    lugri_arena a;
    lugri_arena_init(&a, 0);
    assert_int_equal(lugri_ring_new(&r, 10), LUGRE_OK);
    for (int k = 0; k < 25; k++)
        push(r, k, 3);
    Lugre__V1__TraceBatch tb;
    /* from before the ring: counted as lost, starts at the oldest, copies across the wrap */
    assert_int_equal(lugri_stream_read(r, 9, 5, 100, &tb, &a), LUGRE_OK);
    assert_int_equal(tb.lost, 10);
    assert_int_equal(tb.first_seq, 15);
    assert_int_equal(tb.n_t, 10);
    for (size_t i = 0; i < tb.n_t; i++)
        assert_true(tb.x[i] == (15.0 + i) * 10 + LUGRI_COL_X);
    assert_int_equal(tb.step_index, 25);
    assert_int_equal(tb.config_version, 3);
    assert_int_equal(lugri_stream_read(r, 9, 18, 4, &tb, &a), LUGRE_OK);
    assert_int_equal(tb.lost, 0);
    assert_int_equal(tb.n_t, 4);
    assert_true(tb.vp[3] == 21.0 * 10 + LUGRI_COL_VP);
    assert_int_equal(lugri_stream_read(r, 9, 25, 4, &tb, &a), LUGRE_OK);
    assert_int_equal(tb.n_t, 0);
    lugri_arena_free(&a);
    lugri_ring_destroy(&r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_topic),
        cmocka_unit_test(test_ring),
        cmocka_unit_test(test_batches_gap_free),
        cmocka_unit_test(test_events),
        cmocka_unit_test(test_split),
        cmocka_unit_test(test_read),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
