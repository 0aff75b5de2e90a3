/* test_trace_cut.c: cutting a session's trace ring where a Restore into it goes back in time
 * (server/ring.c lugri_ring_cut_after, read through server/stream.c): the samples after the
 * restored t leave the ring, their sequence numbers stay used (a read of them reports them
 * lost), the next sample takes the next number, t read from the oldest is monotone; with the
 * ring wrapped, a second cut inside the first, a second cut after samples kept since, and a
 * stream whose unpublished samples were cut (counted as skipped, never sent, no endless loop). */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdlib.h>

#include "stream.h"

/* One sample at time t (step index = t * 10, as for dt 0.1). */
static void push_t(lugri_ring *r, double t)
{
    lugri_ring_sample s = {.step = (uint64_t)(t * 10 + 0.5), .version = 1};
    for (int c = 0; c < LUGRI_NCOLS; c++)
        s.col[c] = t;
    lugri_ring_push(r, &s);
}

/* Samples at t = from, from + 0.1, ... (n of them). */
static void push_run(lugri_ring *r, double from, int n)
{
    for (int k = 0; k < n; k++)
        push_t(r, from + 0.1 * k);
}

typedef struct readback {
    uint64_t n, lost, first_seq[64];
    double t[256];
    int batches;
} readback;

/* Everything held from seq from on, ReadTrace's way (batches of at most max). */
static void read_all(const lugri_ring *r, uint64_t from, size_t max, readback *out)
{
    *out = (readback){0};
    for (;;) {
        lugri_arena a;
        lugri_arena_init(&a, 0);
        Lugre__V1__TraceBatch tb;
        assert_int_equal(lugri_stream_read(r, 1, from, max, &tb, &a), LUGRE_OK);
        out->lost += tb.lost;
        assert_true(out->batches < 64);
        out->first_seq[out->batches++] = tb.first_seq;
        for (size_t i = 0; i < tb.n_t; i++) {
            assert_true(out->n < 256);
            out->t[out->n++] = tb.t[i];
        }
        size_t n = tb.n_t;
        from = tb.first_seq + n;
        lugri_arena_free(&a);
        if (n == 0)
            break;
    }
}

static void assert_monotone(const readback *b)
{
    for (uint64_t i = 1; i < b->n; i++)
        if (!(b->t[i] > b->t[i - 1]))
            fail_msg("t goes back at sample %llu: %g after %g", (unsigned long long)i, b->t[i],
                     b->t[i - 1]);
}

static void test_cut_drops_the_abandoned_branch(void **state)
{
    (void)state;
    lugri_ring *r;
    assert_int_equal(lugri_ring_new(&r, 100), LUGRE_OK);
    push_run(r, 0.1, 20);                                      /* t 0.1 .. 2.0, seq 0..19 */
    assert_int_equal(lugri_ring_cut_after(r, 1.0 + 1e-9), 10); /* back to t = 1.0 */
    assert_int_equal(r->next_seq, 20);                         /* numbers stay used */
    assert_int_equal(lugri_ring_oldest(r), 0);
    size_t idx;
    assert_int_equal(lugri_ring_span(r, 0, 100, &idx), 10); /* up to the cut */
    assert_int_equal(lugri_ring_span(r, 10, 100, &idx), 0); /* cut */
    assert_int_equal(lugri_ring_first_held(r, 10), 20);
    push_run(r, 1.1, 5); /* the new branch: seq 20..24 */
    assert_int_equal(lugri_ring_first_held(r, 10), 20);
    readback b;
    read_all(r, 0, 1000, &b);
    assert_int_equal(b.n, 15);
    assert_int_equal(b.lost, 10); /* the cut, said as lost */
    assert_monotone(&b);
    assert_true(b.t[9] == 1.0 && b.t[10] == 1.1);
    /* read from inside the cut: lost up to the new branch, which comes whole */
    read_all(r, 15, 1000, &b);
    assert_int_equal(b.lost, 5);
    assert_int_equal(b.first_seq[0], 20);
    assert_int_equal(b.n, 5);
    /* nothing after t: nothing cut */
    assert_int_equal(lugri_ring_cut_after(r, 1.5), 0);
    assert_int_equal(lugri_ring_cut_after(r, 99), 0);
    /* everything after: all of it goes, the ring reads empty */
    assert_int_equal(lugri_ring_cut_after(r, 0.0), 15);
    read_all(r, 0, 1000, &b);
    assert_int_equal(b.n, 0);
    assert_int_equal(lugri_ring_oldest(r), 25);
    lugri_ring_destroy(&r);
}

static void test_cut_in_a_wrapped_ring(void **state)
{
    (void)state;
    lugri_ring *r;
    assert_int_equal(lugri_ring_new(&r, 10), LUGRE_OK);
    push_run(r, 0.1, 15); /* seq 0..14, t 0.1..1.5; held 5..14 */
    assert_int_equal(lugri_ring_oldest(r), 5);
    assert_int_equal(lugri_ring_cut_after(r, 1.0 + 1e-9), 5); /* seq 10..14 */
    readback b;
    read_all(r, 0, 3, &b); /* small batches: none crosses the cut */
    assert_int_equal(b.n, 5);
    assert_int_equal(b.lost, 5 + 5);
    push_run(r, 1.1, 8); /* seq 15..22 overwrite 5..12: the oldest still stored is cut */
    assert_int_equal(lugri_ring_oldest(r), 15);
    read_all(r, 0, 1000, &b);
    assert_int_equal(b.n, 8);
    assert_int_equal(b.lost, 15);
    assert_monotone(&b);
    lugri_ring_destroy(&r);
}

static void test_second_cut(void **state)
{
    (void)state;
    lugri_ring *r;
    assert_int_equal(lugri_ring_new(&r, 100), LUGRE_OK);
    /* inside the first: back to 1.0, on to 1.5, then back to 0.5 */
    push_run(r, 0.1, 20);
    assert_int_equal(lugri_ring_cut_after(r, 1.0 + 1e-9), 10);
    push_run(r, 1.1, 5);
    assert_int_equal(lugri_ring_cut_after(r, 0.5 + 1e-9), 5 + 5);
    push_run(r, 0.6, 3);
    readback b;
    read_all(r, 0, 1000, &b);
    assert_int_equal(b.n, 5 + 3);
    assert_monotone(&b);
    assert_true(b.t[4] == 0.5 && b.t[5] == 0.6);
    lugri_ring_destroy(&r);
    /* after samples kept since the first: what came before the first cut's end goes too */
    assert_int_equal(lugri_ring_new(&r, 100), LUGRE_OK);
    push_run(r, 0.1, 20);                                      /* seq 0..19 */
    assert_int_equal(lugri_ring_cut_after(r, 1.0 + 1e-9), 10); /* cut 10..19 */
    push_run(r, 1.1, 10);                                      /* seq 20..29, t 1.1..2.0 */
    assert_int_equal(lugri_ring_cut_after(r, 1.5 + 1e-9), 5);  /* cut 25..29 */
    push_run(r, 1.6, 2);
    read_all(r, 0, 1000, &b);
    assert_int_equal(b.n, 5 + 2); /* t 1.1..1.5, 1.6, 1.7: one cut at a time */
    assert_monotone(&b);
    assert_int_equal(lugri_ring_oldest(r), 20);
    lugri_ring_destroy(&r);
}

static int s_count(void *ud, const void *topic, size_t tlen, const void *data, size_t len)
{
    (void)topic, (void)tlen;
    Lugre__V1__TraceBatch *tb = lugre__v1__trace_batch__unpack(NULL, len, data);
    assert_non_null(tb);
    *(uint64_t *)ud += tb->n_t;
    lugre__v1__trace_batch__free_unpacked(tb, NULL);
    return 0;
}

static void test_stream_skips_what_was_cut(void **state)
{
    (void)state;
    lugri_ring *r;
    assert_int_equal(lugri_ring_new(&r, 100), LUGRE_OK);
    lugri_stream *st;
    assert_int_equal(lugri_stream_new(&st, 4, 0), LUGRE_OK);
    uint64_t sent = 0;
    lugri_sink sink = {.send = s_count, .ud = &sent};
    push_run(r, 0.1, 10);
    assert_true(lugri_stream_flush(st, r, 1, 1, &sink) >= 0);
    assert_int_equal(sent, 10);
    push_run(r, 1.1, 6); /* not published (a failed flush, say) when the cut comes */
    assert_int_equal(lugri_ring_cut_after(r, 1.3 + 1e-9), 3);
    push_run(r, 1.4, 2);
    assert_true(lugri_stream_flush(st, r, 1, 1, &sink) >= 0);
    assert_int_equal(sent, 10 + 3 + 2);
    assert_int_equal(st->skipped, 3);
    assert_int_equal(st->unpublished, r->next_seq);
    lugri_stream_destroy(&st);
    free(sink.buf); /* the sink's owner owns its scratch buffer */
    lugri_ring_destroy(&r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cut_drops_the_abandoned_branch),
        cmocka_unit_test(test_cut_in_a_wrapped_ring),
        cmocka_unit_test(test_second_cut),
        cmocka_unit_test(test_stream_skips_what_was_cut),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
