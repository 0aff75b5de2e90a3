/* test_registry.c: session ids (monotonic, never reused), O(1) lookup under heavy churn,
 * quotas in all and per client, the active list and idle expiry (server/registry.c). The
 * sessions here are bare structs: the registry never looks inside beyond id, client, label,
 * timeouts and its own links. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "registry.h"
#include "session_impl.h" /* white-box: sets fields directly */

#define ERRLEN 256

static lugri_session *bare(uint32_t id)
{
    lugri_session *s = calloc(1, sizeof *s);
    s->id = id;
    s->label = strdup("");
    return s;
}

static uint32_t add(lugri_registry *r, const char *client)
{
    char err[ERRLEN];
    uint32_t id = lugri_registry_take_id(r);
    lugri_session *s = bare(id);
    int rc = lugri_registry_add(r, s, client, err, sizeof err);
    if (rc != LUGRE_OK) {
        lugri_session_destroy(&s);
        return 0;
    }
    return id;
}

static void drop(lugri_registry *r, uint32_t id)
{
    lugri_session *s = lugri_registry_remove(r, id);
    assert_non_null(s);
    lugri_session_destroy(&s);
}

static void test_ids_never_reused(void **state)
{
    (void)state;
    lugri_registry *r;
    assert_int_equal(lugri_registry_new(&r, 100, 100, 1), LUGRE_OK);
    uint32_t a = add(r, "c"), b = add(r, "c");
    assert_int_equal(a, 1);
    assert_int_equal(b, 2);
    drop(r, a);
    drop(r, b);
    assert_int_equal(add(r, "c"), 3);
    assert_null(lugri_registry_get(r, 0));
    assert_null(lugri_registry_remove(r, 0));
    assert_null(lugri_registry_remove(r, 1));
    lugri_registry_destroy(&r);
    assert_null(r);
    lugri_registry_destroy(&r); /* NULL is fine */
    /* the id space ends without wrapping to ids already handed out */
    assert_int_equal(lugri_registry_new(&r, 100, 100, UINT32_MAX - 1), LUGRE_OK);
    assert_int_equal(lugri_registry_take_id(r), UINT32_MAX - 1);
    assert_int_equal(lugri_registry_take_id(r), UINT32_MAX);
    assert_int_equal(lugri_registry_take_id(r), 0);
    assert_int_equal(lugri_registry_peek_id(r), 0);
    lugri_registry_destroy(&r);
}

/* Random adds and removes against a reference set: backward-shift deletion must keep every
 * remaining id reachable. */
static void test_churn(void **state)
{
    (void)state;
    enum { N = 30000 };
    lugri_registry *r;
    assert_int_equal(lugri_registry_new(&r, N, N, 1), LUGRE_OK);
    uint32_t *live = calloc(N, sizeof *live);
    size_t nlive = 0;
    uint64_t x = 88172645463325252ull;
    for (int op = 0; op < 200000; op++) {
        x ^= x << 13, x ^= x >> 7, x ^= x << 17;
        if (nlive < N / 2 || (x % 3 != 0 && nlive < N)) {
            uint32_t id = add(r, (x & 1) ? "a" : "b");
            assert_true(id > 0);
            live[nlive++] = id;
        } else {
            size_t i = (size_t)((x >> 8) % nlive);
            drop(r, live[i]);
            assert_null(lugri_registry_get(r, live[i]));
            live[i] = live[--nlive];
        }
    }
    assert_int_equal(lugri_registry_count(r), nlive);
    for (size_t i = 0; i < nlive; i++) {
        lugri_session *s = lugri_registry_get(r, live[i]);
        assert_non_null(s);
        assert_int_equal(lugri_session_id(s), live[i]);
    }
    assert_int_equal(lugri_registry_client_count(r, "a") + lugri_registry_client_count(r, "b"),
                     nlive);
    /* iteration visits each once */
    size_t cursor = 0, seen = 0;
    while (lugri_registry_next(r, &cursor))
        seen++;
    assert_int_equal(seen, nlive);
    free(live);
    lugri_registry_destroy(&r);
}

static void test_quotas(void **state)
{
    (void)state;
    lugri_registry *r;
    char err[ERRLEN];
    assert_int_equal(lugri_registry_new(&r, 5, 2, 1), LUGRE_OK);
    assert_true(add(r, "alice") && add(r, "alice"));
    assert_int_equal(lugri_registry_check_quota(r, "alice", err, sizeof err), LUGRE_ELIMIT);
    assert_non_null(strstr(err, "max_sessions_per_client"));
    assert_int_equal(add(r, "alice"), 0);
    uint32_t b1 = add(r, "bob");
    assert_true(b1 && add(r, "bob") && add(r, "carol"));
    assert_int_equal(lugri_registry_check_quota(r, "dave", err, sizeof err), LUGRE_ELIMIT);
    assert_non_null(strstr(err, "max_sessions"));
    assert_int_equal(lugri_registry_count(r), 5);
    /* freeing one frees the quota; a client with none left is forgotten */
    drop(r, b1);
    assert_int_equal(lugri_registry_client_count(r, "bob"), 1);
    assert_int_equal(lugri_registry_check_quota(r, "dave", err, sizeof err), LUGRE_OK);
    assert_int_equal(lugri_registry_client_count(r, "carol"), 1);
    assert_int_equal(lugri_registry_client_count(r, "nobody"), 0);
    lugri_registry_destroy(&r);
}

static void test_many_clients(void **state)
{
    (void)state;
    lugri_registry *r;
    assert_int_equal(lugri_registry_new(&r, 5000, 1, 1), LUGRE_OK);
    char key[32];
    for (int i = 0; i < 3000; i++) {
        snprintf(key, sizeof key, "peer:%08x", i);
        assert_true(add(r, key) > 0);
        assert_int_equal(add(r, key), 0); /* one each */
    }
    for (int i = 0; i < 3000; i++) {
        snprintf(key, sizeof key, "peer:%08x", i);
        assert_int_equal(lugri_registry_client_count(r, key), 1);
    }
    lugri_registry_destroy(&r);
}

static void test_active_list(void **state)
{
    (void)state;
    lugri_registry *r;
    assert_int_equal(lugri_registry_new(&r, 10, 10, 1), LUGRE_OK);
    uint32_t a = add(r, ""), b = add(r, ""), c = add(r, "");
    lugri_session *sa = lugri_registry_get(r, a), *sb = lugri_registry_get(r, b),
                  *sc = lugri_registry_get(r, c);
    lugri_registry_set_active(r, sa, 1);
    lugri_registry_set_active(r, sb, 1);
    lugri_registry_set_active(r, sc, 1);
    lugri_registry_set_active(r, sb, 1); /* idempotent */
    assert_int_equal(lugri_registry_active_count(r), 3);
    lugri_registry_set_active(r, sb, 0);
    assert_int_equal(lugri_registry_active_count(r), 2);
    int n = 0;
    for (lugri_session *s = lugri_registry_active(r); s; s = lugri_session_sched_of(s)->act_next) {
        assert_true(s == sa || s == sc);
        n++;
    }
    assert_int_equal(n, 2);
    /* removing a session takes it off the list */
    drop(r, a);
    assert_int_equal(lugri_registry_active_count(r), 1);
    assert_ptr_equal(lugri_registry_active(r), sc);
    lugri_registry_destroy(&r);
}

static void test_idle_expiry(void **state)
{
    (void)state;
    lugri_registry *r;
    assert_int_equal(lugri_registry_new(&r, 1000, 1000, 1), LUGRE_OK);
    lugri_log quiet = {.level = LUGRE_LOG_ERROR};
    uint32_t ids[600];
    for (int i = 0; i < 600; i++) {
        ids[i] = add(r, "c");
        lugri_session *s = lugri_registry_get(r, ids[i]);
        s->last_used_ms = 1000000;
        s->idle_timeout_s = i % 2 ? 10 : 0; /* odd ones expire after 10 s, even ones never */
    }
    assert_int_equal(lugri_registry_expire(r, 1000000 + 9999, &quiet), 0);
    assert_int_equal(lugri_registry_expire(r, 1000000 + 10000, &quiet), 300);
    assert_int_equal(lugri_registry_count(r), 300);
    for (int i = 0; i < 600; i++)
        assert_true((lugri_registry_get(r, ids[i]) != NULL) == (i % 2 == 0));
    /* a clock that went backwards expires nothing */
    assert_int_equal(lugri_registry_expire(r, 0, &quiet), 0);
    lugri_registry_destroy(&r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ids_never_reused), cmocka_unit_test(test_churn),
        cmocka_unit_test(test_quotas),           cmocka_unit_test(test_many_clients),
        cmocka_unit_test(test_active_list),      cmocka_unit_test(test_idle_expiry),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
