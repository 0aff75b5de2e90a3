/* test_realtime.c: the deadline-driven loop without sockets (server/rt/deadline_heap.c,
 * registry.c, service.c): the heap's order, real-time sessions scheduled at their next
 * step's deadline, deadline misses counted (Get, Stats and the stream) for a session that
 * cannot keep up, and due sessions sharing a turn so that none starves another. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdlib.h>
#include <string.h>

#include "deadline_heap.h"
#include "dispatch.h"
#include "support/requests.h"

/* ---- the heap --------------------------------------------------------------------------- */

static void test_heap_order(void **state)
{
    (void)state;
    lugri_deadline_heap h;
    lugri_deadline d[64];
    lugri_deadline_heap_init(&h);
    assert_int_equal(lugri_deadline_heap_reserve(&h, 64), LUGRE_OK);
    for (int i = 0; i < 64; i++) {
        lugri_deadline_init(&d[i]);
        assert_int_equal(lugri_deadline_heap_set(&h, &d[i], (i * 37) % 64), LUGRE_OK);
    }
    lugri_deadline_heap_remove(&h, &d[5]);    /* key 57 */
    lugri_deadline_heap_set(&h, &d[1], -1);   /* key 37 moves to the front */
    lugri_deadline_heap_set(&h, &d[0], 1000); /* key 0 moves to the back */
    lugri_deadline_heap_remove(&h, &d[5]);    /* twice: nothing */
    assert_ptr_equal(lugri_deadline_heap_top(&h), &d[1]);
    int64_t last = -2;
    size_t n = 0;
    lugri_deadline *top;
    while ((top = lugri_deadline_heap_top(&h))) {
        assert_true(top->due_ns >= last);
        last = top->due_ns;
        lugri_deadline_heap_remove(&h, top);
        assert_true(top->idx == LUGRI_DEADLINE_NONE);
        n++;
    }
    assert_int_equal(n, 63);
    assert_int_equal(last, 1000);
    lugri_deadline_heap_free(&h);
}

static void test_heap_ties_round_robin(void **state)
{
    (void)state;
    lugri_deadline_heap h;
    lugri_deadline a, b, c;
    lugri_deadline_heap_init(&h);
    lugri_deadline_init(&a), lugri_deadline_init(&b), lugri_deadline_init(&c);
    lugri_deadline_heap_set(&h, &a, 5);
    lugri_deadline_heap_set(&h, &b, 5);
    lugri_deadline_heap_set(&h, &c, 5);
    lugri_deadline_heap_set(&h, &a, 5); /* rescheduled at the same time: behind the others */
    assert_ptr_equal(lugri_deadline_heap_top(&h), &b);
    lugri_deadline_heap_remove(&h, &b);
    assert_ptr_equal(lugri_deadline_heap_top(&h), &c);
    lugri_deadline_heap_remove(&h, &c);
    assert_ptr_equal(lugri_deadline_heap_top(&h), &a);
    lugri_deadline_heap_free(&h);
    assert_true(a.idx == LUGRI_DEADLINE_NONE); /* free takes every node out */
}

/* ---- the service ------------------------------------------------------------------------ */

typedef struct world {
    lugri_service *svc; /* first: req_world_teardown finds it there */
    lugri_log log;
    uint64_t next_id;
    uint64_t stream_misses; /* the largest deadline_misses a TraceBatch carried */
    int batches;
} world;

static int s_sink(void *ud, const void *topic, size_t tlen, const void *data, size_t len)
{
    (void)topic, (void)tlen;
    world *w = ud;
    Lugre__V1__TraceBatch *tb = lugre__v1__trace_batch__unpack(NULL, len, data);
    if (tb) {
        w->batches++;
        if (tb->deadline_misses > w->stream_misses)
            w->stream_misses = tb->deadline_misses;
        lugre__v1__trace_batch__free_unpacked(tb, NULL);
    }
    return 0;
}

static int setup(void **state)
{
    world *w = calloc(1, sizeof *w);
    lugre_server_config c;
    req_config(&c);
    if (req_service_new(&w->svc, &c, &w->log) != LUGRE_OK)
        return -1;
    lugri_service_set_sink(w->svc, s_sink, w);
    *state = w;
    return 0;
}

static Lugre__V1__Reply *rq(world *w, Lugre__V1__Request *q)
{
    q->request_id = ++w->next_id;
    Lugre__V1__Reply *r = req_dispatch(w->svc, q, "t", NULL, NULL, NULL);
    assert_non_null(r);
    if (r->error && r->error->code)
        print_error("error %d: %s\n", (int)r->error->code, r->error->message);
    assert_true(!r->error || r->error->code == 0);
    return r;
}

/* A real-time session with a step of dt at factor (simulated seconds per wall second). */
static uint32_t s_create_rt(world *w, double dt, double factor)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    Lugre__V1__SolverSettings so = LUGRE__V1__SOLVER_SETTINGS__INIT;
    Lugre__V1__StreamSettings st = LUGRE__V1__STREAM_SETTINGS__INIT;
    so.method = LUGRE__V1__METHOD__RK4;
    so.dt = dt;
    st.enabled = 1;
    c.preset = (char *)"paper-fig4";
    c.solver = &so;
    c.stream = &st;
    c.mode = LUGRE__V1__MODE__REALTIME;
    c.realtime_factor = factor;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &c;
    Lugre__V1__Reply *r = rq(w, &q);
    uint32_t id = r->create->info->id;
    lugre__v1__reply__free_unpacked(r, NULL);
    return id;
}

static Lugre__V1__Reply *s_get(world *w, uint32_t sid)
{
    Lugre__V1__Request q;
    Lugre__V1__SessionRef ref;
    req_ref(&q, &ref, LUGRE__V1__REQUEST__BODY_GET, sid);
    return rq(w, &q);
}

static void test_scheduled_at_next_deadline(void **state)
{
    world *w = *state;
    assert_true(lugri_service_next_deadline_ns(w->svc) == -1);
    double t0 = lugri_mono_ms();
    /* a step 1000 s away (the largest dt), so no loaded machine reaches it during the test */
    uint32_t id = s_create_rt(w, 1000.0, 1.0);
    double t1 = lugri_mono_ms();
    int64_t due = lugri_service_next_deadline_ns(w->svc);
    assert_true((double)due >= (t0 + 1e6) * 1e6 - 1e3 && (double)due <= (t1 + 1e6) * 1e6 + 1e3);
    /* a tick before the deadline takes no step: the deadline stays where it was */
    (void)lugri_service_tick(w->svc, 5, 100);
    assert_true(lugri_service_next_deadline_ns(w->svc) == due);
    /* paused: out of the heap; Reset of a running one restarts its clock (a new deadline) */
    lugri_session *s = lugri_registry_get(w->svc->reg, id);
    lugri_service_set_running(w->svc, s, LUGRI_RUN_NONE, UINT64_MAX);
    assert_true(lugri_service_next_deadline_ns(w->svc) == -1);
    lugri_service_set_running(w->svc, s, LUGRI_RUN_REALTIME, UINT64_MAX);
    assert_true(lugri_service_next_deadline_ns(w->svc) >= due);
    /* Destroy takes it out of the heap */
    Lugre__V1__Request q;
    Lugre__V1__SessionRef ref;
    req_ref(&q, &ref, LUGRE__V1__REQUEST__BODY_DESTROY, id);
    lugre__v1__reply__free_unpacked(rq(w, &q), NULL);
    assert_true(lugri_service_next_deadline_ns(w->svc) == -1);
}

/* A hundred thousand simulated seconds per wall second at dt 0.1 ms: a step every nanosecond,
 * which no machine keeps up with. The misses are counted, in Get, Stats and the stream. The
 * step is a tenth of RK4's stability limit on paper-fig4 (0.999 ms near t = 2.2 s): at dt 1 ms
 * a fast machine reached that t within the test and the session stopped on its own. */
static void test_deadline_misses_counted(void **state)
{
    world *w = *state;
    uint32_t slow = s_create_rt(w, 1e-4, 1e5);
    for (int i = 0; i < 20; i++)
        assert_int_equal(lugri_service_tick(w->svc, 0.2, 100), 0); /* always behind */
    Lugre__V1__Reply *r = s_get(w, slow);
    uint64_t steps = r->get->info->step_index, misses = r->get->counters->deadline_misses;
    assert_true(steps >= 20);     /* it advances: at least a step per turn */
    assert_true(misses > 0);      /* ... and is reported, not slowed */
    assert_true(misses <= steps); /* at most one per step */
    lugre__v1__reply__free_unpacked(r, NULL);
    assert_true(w->stream_misses > 0 && w->stream_misses <= misses);
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Stats st = LUGRE__V1__STATS__INIT;
    q.body_case = LUGRE__V1__REQUEST__BODY_STATS;
    q.stats = &st;
    r = rq(w, &q);
    assert_true(r->stats->deadline_misses >= misses);
    assert_int_equal(r->stats->sessions_running, 1);
    lugre__v1__reply__free_unpacked(r, NULL);
}

/* Two sessions that can never keep up, and one at a sane rate: every turn visits each due
 * one, so all of them advance. */
static void test_due_sessions_share_the_turn(void **state)
{
    world *w = *state;
    uint32_t a = s_create_rt(w, 1e-4, 1e5), b = s_create_rt(w, 1e-4, 1e5);
    uint32_t c = s_create_rt(w, 1e-4, 1e2); /* a step every microsecond */
    for (int i = 0; i < 30; i++)
        lugri_service_tick(w->svc, 0.3, 100);
    uint32_t ids[3] = {a, b, c};
    for (int i = 0; i < 3; i++) {
        Lugre__V1__Reply *r = s_get(w, ids[i]);
        assert_true(r->get->info->step_index >= 30);
        lugre__v1__reply__free_unpacked(r, NULL);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_heap_order),
        cmocka_unit_test(test_heap_ties_round_robin),
        cmocka_unit_test_setup_teardown(test_scheduled_at_next_deadline, setup, req_world_teardown),
        cmocka_unit_test_setup_teardown(test_deadline_misses_counted, setup, req_world_teardown),
        cmocka_unit_test_setup_teardown(test_due_sessions_share_the_turn, setup,
                                        req_world_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
