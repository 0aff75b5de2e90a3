/* test_retry_cache.c: each client's latest reply kept for its retries (server/retry_cache.c):
 * a retry finds the exact bytes of its first reply; other clients and other keys never do;
 * the same id with other bytes is a conflict and an older id is stale; the bounds on clients
 * and bytes hold under churn, the least recently heard-from client going first. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdlib.h>
#include <string.h>

#include "lugre/error.h"
#include "retry_cache.h"

static lugri_retry_key key(uint64_t caller, uint64_t cid, uint64_t rid)
{
    lugri_retry_key k = {.caller = caller, .client_id = cid, .request_id = rid};
    return k;
}

static lugri_retry_hit get(lugri_retry_cache *c, lugri_retry_key k, uint64_t hash,
                           const uint8_t **got, size_t *n)
{
    uint64_t latest;
    return lugri_retry_cache_get(c, &k, hash, got, n, &latest);
}

/* Checks for lugri_retry_cache_decode: one refuses the entry kept for request 11. */
static int s_not_request_11(const uint8_t *reply, size_t len, uint64_t request_id)
{
    (void)reply, (void)len;
    return request_id != 11;
}

static int s_any_reply(const uint8_t *reply, size_t len, uint64_t request_id)
{
    (void)reply, (void)len, (void)request_id;
    return 1;
}

static void test_retry_replays_exact_bytes(void **state)
{
    (void)state;
    lugri_retry_cache *c;
    assert_int_equal(lugri_retry_cache_new(&c, 16, 4096), LUGRE_OK);
    const uint8_t reply[] = {1, 2, 3, 4, 5};
    lugri_retry_key k = key(7, 0x1234, 5);
    const uint8_t *got;
    size_t n;
    assert_int_equal(get(c, k, 99, &got, &n), LUGRI_RETRY_MISS);
    assert_null(got);
    assert_int_equal(lugri_retry_cache_put(c, &k, 99, reply, sizeof reply), 0);
    assert_int_equal(get(c, k, 99, &got, &n), LUGRI_RETRY_REPLAY);
    assert_int_equal(n, sizeof reply);
    assert_memory_equal(got, reply, sizeof reply);
    /* the same ids with other request bytes */
    assert_int_equal(get(c, k, 98, &got, &n), LUGRI_RETRY_CONFLICT);
    /* an older id of that client, and its next one */
    uint64_t latest = 0;
    lugri_retry_key old = key(7, 0x1234, 4);
    assert_int_equal(lugri_retry_cache_get(c, &old, 99, &got, &n, &latest), LUGRI_RETRY_STALE);
    assert_int_equal(latest, 5);
    assert_int_equal(get(c, key(7, 0x1234, 6), 99, &got, &n), LUGRI_RETRY_MISS);
    /* another client with the same request id, another caller key */
    assert_int_equal(get(c, key(7, 0x1235, 5), 99, &got, &n), LUGRI_RETRY_MISS);
    assert_int_equal(get(c, key(8, 0x1234, 5), 99, &got, &n), LUGRI_RETRY_MISS);
    lugri_retry_stats st;
    lugri_retry_cache_stats(c, &st);
    assert_int_equal(st.clients, 1);
    assert_int_equal(st.bytes, sizeof reply);
    assert_int_equal(st.replays, 1);
    assert_int_equal(st.stale, 1);
    lugri_retry_cache_destroy(&c);
    assert_null(c);
}

/* An entry offered from elsewhere (a session file's Create) goes in only over an older one of
 * its client, never over the same or a later request's. */
static void test_retry_offer_only_newer(void **state)
{
    (void)state;
    lugri_retry_cache *c;
    assert_int_equal(lugri_retry_cache_new(&c, 16, 4096), LUGRE_OK);
    const uint8_t a[] = {1}, b[] = {2, 2}, d[] = {3, 3, 3};
    const uint8_t *got;
    size_t n;
    lugri_retry_key k5 = key(7, 0x1234, 5), k6 = key(7, 0x1234, 6), k4 = key(7, 0x1234, 4);
    assert_int_equal(lugri_retry_cache_offer(c, &k5, 50, a, sizeof a), 1); /* none: put */
    assert_int_equal(get(c, k5, 50, &got, &n), LUGRI_RETRY_REPLAY);
    uint64_t g = lugri_retry_cache_generation(c);
    assert_int_equal(lugri_retry_cache_offer(c, &k5, 50, b, sizeof b), 0); /* the same id */
    assert_int_equal(lugri_retry_cache_offer(c, &k4, 40, b, sizeof b), 0); /* an older one */
    assert_true(lugri_retry_cache_generation(c) == g);
    assert_int_equal(get(c, k5, 50, &got, &n), LUGRI_RETRY_REPLAY);
    assert_memory_equal(got, a, sizeof a);
    assert_int_equal(lugri_retry_cache_offer(c, &k6, 60, d, sizeof d), 1); /* a later one */
    assert_int_equal(get(c, k6, 60, &got, &n), LUGRI_RETRY_REPLAY);
    assert_int_equal(n, sizeof d);
    assert_int_equal(lugri_retry_cache_offer(c, &k4, 40, a, 0), 0); /* older, even empty */
    lugri_retry_cache_destroy(&c);
}

/* A client's next request replaces its reply: one entry per client, whatever its rate. */
static void test_retry_one_entry_per_client(void **state)
{
    (void)state;
    lugri_retry_cache *c;
    assert_int_equal(lugri_retry_cache_new(&c, 4, 4096), LUGRE_OK);
    uint8_t r[8];
    for (uint64_t rid = 1; rid <= 1000; rid++) {
        memcpy(r, &rid, sizeof r);
        lugri_retry_key k = key(0, 42, rid);
        assert_int_equal(lugri_retry_cache_put(c, &k, rid, r, sizeof r), 0);
        const uint8_t *got;
        size_t n;
        assert_int_equal(get(c, k, rid, &got, &n), LUGRI_RETRY_REPLAY);
        assert_memory_equal(got, r, sizeof r);
    }
    lugri_retry_stats st;
    lugri_retry_cache_stats(c, &st);
    assert_int_equal(st.clients, 1);
    assert_int_equal(st.bytes, 8);
    assert_int_equal(st.evictions, 0);
    lugri_retry_cache_destroy(&c);
}

static void test_retry_hash_tells_bytes_apart(void **state)
{
    (void)state;
    const uint8_t a[] = {0x08, 0x01, 0x10, 0x02}, b[] = {0x08, 0x01, 0x10, 0x03};
    assert_int_not_equal(lugri_retry_hash(a, sizeof a), lugri_retry_hash(b, sizeof b));
    assert_int_equal(lugri_retry_hash(a, sizeof a), lugri_retry_hash(a, sizeof a));
    assert_int_not_equal(lugri_retry_hash(a, 3), lugri_retry_hash(a, 4));
}

static void test_retry_bad_sizes(void **state)
{
    (void)state;
    lugri_retry_cache *c;
    assert_int_equal(lugri_retry_cache_new(&c, 0, 4096), LUGRE_EINVAL);
    assert_int_equal(lugri_retry_cache_new(&c, 4, 63), LUGRE_EINVAL);
    assert_int_equal(lugri_retry_cache_new(&c, 4, 800), LUGRE_OK);
    uint8_t big[101] = {0};
    lugri_retry_key k = key(1, 1, 1);
    assert_int_equal(lugri_retry_cache_put(c, &k, 1, big, 100), 0);
    /* more than an eighth of the bytes, and empty replies, are not kept; the client's
     * older reply goes too (it answers no retry of the newer request) */
    k.request_id = 2;
    assert_int_equal(lugri_retry_cache_put(c, &k, 1, big, sizeof big), -1);
    const uint8_t *got;
    size_t n;
    assert_int_equal(get(c, key(1, 1, 1), 1, &got, &n), LUGRI_RETRY_MISS);
    assert_int_equal(lugri_retry_cache_put(c, &k, 1, big, 0), -1);
    lugri_retry_stats st;
    lugri_retry_cache_stats(c, &st);
    assert_int_equal(st.not_cached, 2);
    assert_int_equal(st.clients, 0);
    assert_int_equal(st.bytes, 0);
    lugri_retry_cache_destroy(&c);
}

static void test_retry_least_recent_client_goes(void **state)
{
    (void)state;
    lugri_retry_cache *c;
    assert_int_equal(lugri_retry_cache_new(&c, 3, 1 << 16), LUGRE_OK);
    const uint8_t r[] = {9};
    for (uint64_t cid = 1; cid <= 3; cid++) {
        lugri_retry_key k = key(0, cid, 1);
        assert_int_equal(lugri_retry_cache_put(c, &k, 1, r, 1), 0);
    }
    /* client 1 is heard from again, so client 2 is now the least recent */
    lugri_retry_key k1 = key(0, 1, 2);
    assert_int_equal(lugri_retry_cache_put(c, &k1, 2, r, 1), 0);
    lugri_retry_key k4 = key(0, 4, 1);
    assert_int_equal(lugri_retry_cache_put(c, &k4, 1, r, 1), 0);
    const uint8_t *got;
    size_t n;
    assert_int_equal(get(c, key(0, 2, 1), 1, &got, &n), LUGRI_RETRY_MISS);
    assert_int_equal(get(c, key(0, 1, 2), 2, &got, &n), LUGRI_RETRY_REPLAY);
    assert_int_equal(get(c, key(0, 3, 1), 1, &got, &n), LUGRI_RETRY_REPLAY);
    assert_int_equal(get(c, key(0, 4, 1), 1, &got, &n), LUGRI_RETRY_REPLAY);
    lugri_retry_stats st;
    lugri_retry_cache_stats(c, &st);
    assert_int_equal(st.clients, 3);
    assert_int_equal(st.evictions, 1);
    lugri_retry_cache_destroy(&c);
}

/* Many clients with replies of random sizes, colliding in a small index: every hit is the
 * bytes last put for that client, the bounds hold, and the client just put is always there
 * (together with as many of the most recent as the bytes allow). */
static void fill(uint8_t *b, size_t len, uint64_t cid, uint64_t rid)
{
    for (size_t i = 0; i < len; i++)
        b[i] = (uint8_t)(cid * 131u + rid * 31u + i * 7u);
}

static void test_retry_churn_keeps_bounds(void **state)
{
    (void)state;
    enum { CLIENTS = 48, CAP = 32, BYTES = 8192, PUTS = 30000 };
    lugri_retry_cache *c;
    assert_int_equal(lugri_retry_cache_new(&c, CAP, BYTES), LUGRE_OK);
    uint64_t last_rid[CLIENTS] = {0};
    size_t last_len[CLIENTS] = {0};
    uint8_t buf[BYTES / 8], want[BYTES / 8];
    srand(12345);
    for (int p = 0; p < PUTS; p++) {
        uint64_t cid = 1 + (uint64_t)rand() % CLIENTS;
        uint64_t rid = ++last_rid[cid - 1];
        size_t len = 1 + (size_t)rand() % (BYTES / 8);
        last_len[cid - 1] = len;
        fill(buf, len, cid, rid);
        lugri_retry_key k = key(3, cid, rid);
        assert_int_equal(lugri_retry_cache_put(c, &k, rid, buf, len), 0);
        lugri_retry_stats st;
        lugri_retry_cache_stats(c, &st);
        assert_true(st.clients <= CAP);
        assert_true(st.bytes <= BYTES);
        assert_true(st.memory <= BYTES + 64 * 1024);
        const uint8_t *got;
        size_t n;
        assert_int_equal(get(c, k, rid, &got, &n), LUGRI_RETRY_REPLAY);
        assert_int_equal(n, len);
        if (p % 101 != 0)
            continue;
        for (uint64_t q = 1; q <= CLIENTS; q++) { /* whoever is found answers with its own */
            if (!last_rid[q - 1])
                continue;
            lugri_retry_hit h = get(c, key(3, q, last_rid[q - 1]), last_rid[q - 1], &got, &n);
            if (h == LUGRI_RETRY_REPLAY) {
                assert_int_equal(n, last_len[q - 1]);
                fill(want, n, q, last_rid[q - 1]);
                assert_memory_equal(got, want, n);
            } else {
                assert_int_equal(h, LUGRI_RETRY_MISS);
            }
        }
    }
    lugri_retry_cache_destroy(&c);
}

/* Reference: retry_cache.h: encode then decode gives every entry back (a retry finds its
 * exact bytes, an older id is stale) in the same least-recent order, under the new cache's own
 * bounds; a truncated or inconsistent payload is refused. */
static void test_retry_encode_decode(void **state)
{
    (void)state;
    lugri_retry_cache *c, *d;
    assert_int_equal(lugri_retry_cache_new(&c, 8, 4096), LUGRE_OK);
    uint8_t reply[3][40];
    for (int i = 0; i < 3; i++) {
        memset(reply[i], 'a' + i, sizeof reply[i]);
        lugri_retry_key k = key(1, 100 + (uint64_t)i, 10 + (uint64_t)i);
        assert_int_equal(
            lugri_retry_cache_put(c, &k, 500 + (uint64_t)i, reply[i], 10 + 10 * (size_t)i), 0);
    }
    uint64_t gen = lugri_retry_cache_generation(c);
    uint8_t *buf;
    size_t len;
    assert_int_equal(lugri_retry_cache_encode(c, &buf, &len), LUGRE_OK);
    assert_int_equal(lugri_retry_cache_generation(c), gen); /* encoding changes nothing */
    assert_int_equal(lugri_retry_cache_new(&d, 8, 4096), LUGRE_OK);
    assert_int_equal(lugri_retry_cache_decode(d, buf, len, NULL), LUGRE_OK);
    for (int i = 0; i < 3; i++) {
        const uint8_t *got;
        size_t n;
        assert_int_equal(
            get(d, key(1, 100 + (uint64_t)i, 10 + (uint64_t)i), 500 + (uint64_t)i, &got, &n),
            LUGRI_RETRY_REPLAY);
        assert_int_equal(n, 10 + 10 * (size_t)i);
        assert_memory_equal(got, reply[i], n);
        assert_int_equal(get(d, key(1, 100 + (uint64_t)i, 9), 0, &got, &n), LUGRI_RETRY_STALE);
    }
    /* the order survived: in a cache of 2 clients the oldest (client 100) is pushed out */
    lugri_retry_cache *e;
    assert_int_equal(lugri_retry_cache_new(&e, 2, 4096), LUGRE_OK);
    assert_int_equal(lugri_retry_cache_decode(e, buf, len, NULL), LUGRE_OK);
    const uint8_t *got;
    size_t n;
    assert_int_equal(get(e, key(1, 100, 10), 500, &got, &n), LUGRI_RETRY_MISS);
    assert_int_equal(get(e, key(1, 102, 12), 502, &got, &n), LUGRI_RETRY_REPLAY);
    /* every truncation, a stray byte, and a count larger than what follows */
    for (size_t k = 0; k < len; k++) {
        lugri_retry_cache *f;
        assert_int_equal(lugri_retry_cache_new(&f, 8, 4096), LUGRE_OK);
        assert_int_equal(lugri_retry_cache_decode(f, buf, k, NULL), LUGRE_EINVAL);
        lugri_retry_stats st;
        lugri_retry_cache_stats(f, &st);
        assert_int_equal(st.clients, 0); /* left as it was: nothing before the bad entry */
        lugri_retry_cache_destroy(&f);
    }
    /* an entry whose reply fails the check (the daemon's: it must answer its request) fails
     * the whole payload, and nothing of it is put */
    {
        lugri_retry_cache *f;
        assert_int_equal(lugri_retry_cache_new(&f, 8, 4096), LUGRE_OK);
        assert_int_equal(lugri_retry_cache_decode(f, buf, len, s_not_request_11), LUGRE_EINVAL);
        lugri_retry_stats st;
        lugri_retry_cache_stats(f, &st);
        assert_int_equal(st.clients, 0);
        assert_int_equal(lugri_retry_cache_decode(f, buf, len, s_any_reply), LUGRE_OK);
        lugri_retry_cache_stats(f, &st);
        assert_int_equal(st.clients, 3);
        lugri_retry_cache_destroy(&f);
    }
    uint8_t *longer = malloc(len + 1);
    assert_non_null(longer);
    memcpy(longer, buf, len);
    longer[len] = 0;
    lugri_retry_cache *f;
    assert_int_equal(lugri_retry_cache_new(&f, 8, 4096), LUGRE_OK);
    assert_int_equal(lugri_retry_cache_decode(f, longer, len + 1, NULL), LUGRE_EINVAL);
    lugri_retry_cache_destroy(&f);
    longer[0] = 4; /* four entries announced, three there */
    assert_int_equal(lugri_retry_cache_new(&f, 8, 4096), LUGRE_OK);
    assert_int_equal(lugri_retry_cache_decode(f, longer, len, NULL), LUGRE_EINVAL);
    lugri_retry_cache_destroy(&f);
    free(longer);
    /* an empty cache encodes to a count of 0 */
    free(buf);
    assert_int_equal(lugri_retry_cache_new(&f, 8, 4096), LUGRE_OK);
    assert_int_equal(lugri_retry_cache_encode(f, &buf, &len), LUGRE_OK);
    assert_int_equal(len, 4);
    assert_int_equal(lugri_retry_cache_decode(d, buf, len, NULL), LUGRE_OK);
    lugri_retry_cache_destroy(&f);
    free(buf);
    lugri_retry_cache_destroy(&c);
    lugri_retry_cache_destroy(&d);
    lugri_retry_cache_destroy(&e);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_retry_replays_exact_bytes),
        cmocka_unit_test(test_retry_offer_only_newer),
        cmocka_unit_test(test_retry_one_entry_per_client),
        cmocka_unit_test(test_retry_hash_tells_bytes_apart),
        cmocka_unit_test(test_retry_bad_sizes),
        cmocka_unit_test(test_retry_least_recent_client_goes),
        cmocka_unit_test(test_retry_churn_keeps_bounds),
        cmocka_unit_test(test_retry_encode_decode),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
