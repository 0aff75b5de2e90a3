/* test_sched.c: the order of the daemon's work (server/service.c, registry.c,
 * handlers_batch.c; docs/scheduling.md): real time first, then requests, then batch work (Runs
 * in short slices, round robin over clients and then over each client's Runs; BatchStep's
 * passes). The service runs on a fake clock
 * that moves a little at every read, so every figure here follows from the code and none
 * from the speed of the machine. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdlib.h>
#include <string.h>

#include "dispatch.h"
#include "support/requests.h"

#define READ_MS  0.002 /* the fake clock moves this much at every read */
#define MAX_EVTS 200000

typedef struct world {
    lugri_service *svc; /* first: req_world_teardown finds it there */
    lugri_log log;
    uint64_t next_id;
    double now_ms; /* the fake clock */
    int pending;   /* what the pending hook answers */
    unsigned pending_asked;
    lugri_sched_event ev[MAX_EVTS];
    uint32_t ev_sid[MAX_EVTS];
    size_t nev;
    uint64_t published; /* samples the sink saw */
} world;

static int s_sink(void *ud, const void *topic, size_t tlen, const void *data, size_t len)
{
    (void)topic, (void)tlen;
    world *w = ud;
    Lugre__V1__TraceBatch *tb = lugre__v1__trace_batch__unpack(NULL, len, data);
    if (tb) {
        w->published += tb->n_t;
        lugre__v1__trace_batch__free_unpacked(tb, NULL);
    }
    return 0;
}

static double s_clock(void *ud)
{
    world *w = ud;
    return w->now_ms += READ_MS;
}

static int s_pending(void *ud)
{
    world *w = ud;
    w->pending_asked++;
    return w->pending;
}

static void s_record(void *ud, lugri_sched_event ev, const lugri_session *s)
{
    world *w = ud;
    if (w->nev < MAX_EVTS) {
        w->ev[w->nev] = ev;
        w->ev_sid[w->nev++] = s ? lugri_session_id(s) : 0;
    }
}

static int setup(void **state)
{
    world *w = calloc(1, sizeof *w);
    lugre_server_config c;
    req_config(&c);
    c.max_sessions_per_client = 1000;
    if (req_service_new(&w->svc, &c, &w->log) != LUGRE_OK)
        return -1;
    lugri_service_set_sink(w->svc, s_sink, w);
    w->now_ms = lugri_mono_ms();
    lugri_sched_hooks h = {.pending = s_pending, .now_ms = s_clock, .event = s_record, .ud = w};
    lugri_service_set_sched_hooks(w->svc, &h);
    *state = w;
    return 0;
}

static void rq(world *w, Lugre__V1__Request *q, const char *client, uint32_t *id)
{
    q->request_id = ++w->next_id;
    Lugre__V1__Reply *r = req_dispatch(w->svc, q, client, NULL, NULL, NULL);
    assert_non_null(r);
    if (r->error && r->error->code)
        print_error("error %d: %s\n", (int)r->error->code, r->error->message);
    assert_true(!r->error || r->error->code == 0);
    if (id)
        *id = r->create->info->id;
    lugre__v1__reply__free_unpacked(r, NULL);
}

/* A session of client: real time at factor 1, or lockstep with a Run to t = 1e6 s. */
static uint32_t s_session(world *w, const char *client, int realtime, double dt)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    Lugre__V1__SolverSettings so = LUGRE__V1__SOLVER_SETTINGS__INIT;
    so.method = LUGRE__V1__METHOD__RK4;
    so.dt = dt;
    c.preset = (char *)"canudas1995";
    c.solver = &so;
    if (realtime) {
        c.mode = LUGRE__V1__MODE__REALTIME;
        c.realtime_factor = 1.0;
    }
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &c;
    uint32_t id = 0;
    rq(w, &q, client, &id);
    if (!realtime) {
        Lugre__V1__Request r = LUGRE__V1__REQUEST__INIT;
        Lugre__V1__Run run = LUGRE__V1__RUN__INIT;
        run.session_id = id;
        run.until = 1e6;
        r.body_case = LUGRE__V1__REQUEST__BODY_RUN;
        r.run = &run;
        rq(w, &r, client, NULL);
    }
    return id;
}

static lugri_session *s_get(world *w, uint32_t id)
{
    lugri_session *s = lugri_registry_get(w->svc->reg, id);
    assert_non_null(s);
    return s;
}

/* The rings alone: a client with one Run and a client with 200 get the same number of slices
 * (+-1) however many rounds, and stopping, restarting and destroying Runs in the middle keeps
 * that. */
static void test_fair_share_rings(void **state)
{
    world *w = *state;
    lugri_registry *r = w->svc->reg;
    uint32_t one = s_session(w, "one", 0, 1e-3), many[200];
    for (int i = 0; i < 200; i++)
        many[i] = s_session(w, "many", 0, 1e-3);
    assert_int_equal(lugri_registry_batch_count(r), 201);
    assert_int_equal(lugri_registry_batch_clients(r), 2);
    unsigned got[200] = {0};
    for (int n = 1; n <= 4001; n++) {
        lugri_session *s = lugri_registry_batch_next(r);
        assert_non_null(s);
        if (strcmp(lugri_registry_client_key(s), "many") == 0)
            got[lugri_session_id(s) - many[0]]++;
        int64_t a = (int64_t)lugri_registry_client_slices(r, "one"),
                b = (int64_t)lugri_registry_client_slices(r, "many");
        assert_true(a - b <= 1 && b - a <= 1);
        assert_int_equal(a + b, n);
    }
    /* and within "many", round robin too: 2000 slices over 200 Runs, 10 each */
    for (int i = 0; i < 200; i++)
        assert_int_equal(got[i], 10);
    /* stop half of many's Runs, the one Run too, then start it again */
    for (int i = 0; i < 200; i += 2)
        lugri_service_set_running(w->svc, s_get(w, many[i]), LUGRI_RUN_NONE, UINT64_MAX);
    lugri_service_set_running(w->svc, s_get(w, one), LUGRI_RUN_NONE, UINT64_MAX);
    assert_int_equal(lugri_registry_batch_clients(r), 1);
    for (int n = 0; n < 100; n++)
        assert_string_equal(lugri_registry_client_key(lugri_registry_batch_next(r)), "many");
    lugri_service_set_running(w->svc, s_get(w, one), LUGRI_RUN_UNTIL, UINT64_MAX);
    assert_int_equal(lugri_registry_batch_count(r), 101);
    uint64_t a0 = lugri_registry_client_slices(r, "one"),
             b0 = lugri_registry_client_slices(r, "many");
    for (int n = 0; n < 1000; n++) {
        lugri_session *s = lugri_registry_batch_next(r);
        if (n % 7 == 3 && strcmp(lugri_registry_client_key(s), "many") == 0)
            lugri_service_drop_session(w->svc, s); /* the current one leaves */
    }
    int64_t da = (int64_t)(lugri_registry_client_slices(r, "one") - a0),
            db = (int64_t)(lugri_registry_client_slices(r, "many") - b0);
    assert_true(da - db <= 1 && db - da <= 1);
    uint32_t left = lugri_registry_batch_count(r);
    assert_int_equal(left, 1 + lugri_registry_client_count(r, "many") - 100);
    /* the last of a client's Runs leaves: the other client has the rings to itself */
    lugri_service_drop_session(w->svc, s_get(w, one));
    for (int n = 0; n < 50; n++)
        assert_string_equal(lugri_registry_client_key(lugri_registry_batch_next(r)), "many");
}

/* Batch work from one client (50 Runs) beside a real-time session of another at 1 kHz: the
 * heap is looked at before every slice, so the real-time session takes every step at its
 * deadline (no miss) through 40 ms of batch work, and the slices go round robin. */
static void test_realtime_between_slices(void **state)
{
    world *w = *state;
    uint32_t first = 0;
    for (int i = 0; i < 50; i++) {
        uint32_t id = s_session(w, "batch", 0, 1e-4);
        if (i == 0)
            first = id;
    }
    uint32_t one = s_session(w, "one", 0, 1e-4);
    uint32_t rt = s_session(w, "rt", 1, 1e-3);
    lugri_session *s = s_get(w, rt);
    w->now_ms =
        lugri_session_sched_of(s)->rt_wall0_ms; /* the fake clock from the session's start */
    w->nev = 0;
    for (int turn = 0; turn < 8; turn++) /* 8 turns of 5 ms: the default --run-slice-ms */
        assert_int_equal(lugri_service_tick(w->svc, 5.0, 100), 0);
    double elapsed = w->now_ms - lugri_session_sched_of(s)->rt_wall0_ms;
    uint64_t due = (uint64_t)(elapsed / 1.0);
    assert_true(elapsed >= 40.0);
    assert_int_equal(lugri_session_deadline_misses(s), 0);
    uint64_t step = lugre_sim_step_index(lugri_session_sim(s));
    assert_true(step + 1 >= due && step <= due);
    /* every slice follows a look at the heap; visits happen only between slices */
    size_t slices = 0, visits = 0;
    int checked = 0;
    for (size_t i = 0; i < w->nev; i++) {
        if (w->ev[i] == LUGRI_SCHED_RT_CHECK) {
            checked = 1;
        } else if (w->ev[i] == LUGRI_SCHED_SLICE) {
            assert_true(checked);
            checked = 0;
            slices++;
        } else if (w->ev[i] == LUGRI_SCHED_RT_VISIT) {
            assert_int_equal(w->ev_sid[i], rt);
            visits++;
        }
    }
    assert_true(slices >= 8 * 40); /* 5 ms of 0.1 ms slices, less the visits */
    assert_true(visits >= due);
    /* the fair share: client one's lone Run got as many slices as client batch's 50 */
    int64_t a = (int64_t)lugri_registry_client_slices(w->svc->reg, "one"),
            b = (int64_t)lugri_registry_client_slices(w->svc->reg, "batch");
    assert_true(a - b <= 1 && b - a <= 1);
    assert_true(lugre_sim_step_index(lugri_session_sim(s_get(w, one))) >
                20 * lugre_sim_step_index(lugri_session_sim(s_get(w, first))));
}

/* Requests before batch: with a request waiting, a turn gives one slice and ends, asking
 * for more work at once (wait 0); with none, the turn goes on for its budget. */
static void test_request_ends_turn(void **state)
{
    world *w = *state;
    for (int i = 0; i < 3; i++)
        (void)s_session(w, "batch", 0, 1e-4);
    w->pending = 1;
    w->nev = 0;
    uint64_t y0 = w->svc->stats.batch_yields, s0 = w->svc->stats.batch_slices;
    assert_int_equal(lugri_service_tick(w->svc, 5.0, 100), 0);
    assert_int_equal(w->svc->stats.batch_slices - s0, 1);
    assert_int_equal(w->svc->stats.batch_yields - y0, 1);
    assert_int_equal(w->ev[w->nev - 1], LUGRI_SCHED_YIELD);
    w->pending = 0;
    s0 = w->svc->stats.batch_slices;
    assert_int_equal(lugri_service_tick(w->svc, 5.0, 100), 0);
    assert_true(w->svc->stats.batch_slices - s0 >= 40);
    assert_int_equal(w->svc->stats.batch_yields - y0, 1);
}

/* A Run publishes partial batches at most every --run-slice-ms, so its last samples wait in
 * the ring between slices: stopping the Run publishes them, as destroying it does. */
static void test_run_stop_publishes_the_rest(void **state)
{
    world *w = *state;
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    Lugre__V1__SolverSettings so = LUGRE__V1__SOLVER_SETTINGS__INIT;
    Lugre__V1__StreamSettings st = LUGRE__V1__STREAM_SETTINGS__INIT;
    so.method = LUGRE__V1__METHOD__RK4;
    so.dt = 1e-4;
    st.enabled = 1;
    st.batch_samples = 4096; /* not full here */
    c.ring_capacity = 8192;
    c.preset = (char *)"canudas1995";
    c.solver = &so;
    c.stream = &st;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &c;
    uint32_t ids[2];
    for (int k = 0; k < 2; k++) {
        rq(w, &q, "batch", &ids[k]);
        Lugre__V1__Request r = LUGRE__V1__REQUEST__INIT;
        Lugre__V1__Run run = LUGRE__V1__RUN__INIT;
        run.session_id = ids[k];
        run.until = 1e6;
        r.body_case = LUGRE__V1__REQUEST__BODY_RUN;
        r.run = &run;
        rq(w, &r, "batch", NULL);
    }
    (void)lugri_service_tick(w->svc, 2.0, 100); /* 2 ms: within one publishing interval */
    uint64_t taken = lugre_sim_step_index(lugri_session_sim(s_get(w, ids[0]))) +
                     lugre_sim_step_index(lugri_session_sim(s_get(w, ids[1])));
    assert_true(w->published < taken); /* the slices after each Run's first kept theirs */
    Lugre__V1__Request r = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Run run = LUGRE__V1__RUN__INIT;
    run.session_id = ids[0];
    run.stop = 1;
    r.body_case = LUGRE__V1__REQUEST__BODY_RUN;
    r.run = &run;
    rq(w, &r, "batch", NULL);
    lugri_service_drop_session(w->svc, s_get(w, ids[1]));
    assert_int_equal(w->published, taken);
}

static double s_still(void *ud)
{
    return ((world *)ud)->now_ms; /* a clock that stands still */
}

/* BatchStep beside real time: the real-time session due gets its visit between the batch's
 * passes, inside the request. The clock the real-time work reads stands still just past the
 * session's first deadline: it is due for one step, and that step is taken during the batch
 * (the passes, which read the real clock, end at the deadline: already past). */
static void test_batch_step_yields_to_realtime(void **state)
{
    world *w = *state;
    uint32_t a = s_session(w, "batch", 0, 1e-4), b = s_session(w, "batch", 0, 1e-4);
    for (uint32_t id = a; id <= b; id++) { /* stopped: BatchStep steps sessions not running */
        lugri_session *x = s_get(w, id);
        lugri_service_set_running(w->svc, x, LUGRI_RUN_NONE, UINT64_MAX);
    }
    uint32_t rt = s_session(w, "rt", 1, 1e-3);
    lugri_session *s = s_get(w, rt);
    w->now_ms = lugri_session_sched_of(s)->rt_wall0_ms + 1.5;
    lugri_sched_hooks h = {.now_ms = s_still, .event = s_record, .ud = w};
    lugri_service_set_sched_hooks(w->svc, &h);
    Lugre__V1__Step st[2] = {LUGRE__V1__STEP__INIT, LUGRE__V1__STEP__INIT};
    Lugre__V1__Step *sp[2] = {&st[0], &st[1]};
    st[0].session_id = a, st[1].session_id = b;
    st[0].expected_step = lugre_sim_step_index(lugri_session_sim(s_get(w, a)));
    st[1].expected_step = lugre_sim_step_index(lugri_session_sim(s_get(w, b)));
    st[0].count = st[1].count = 20;
    Lugre__V1__BatchStep bs = LUGRE__V1__BATCH_STEP__INIT;
    bs.n_steps = 2;
    bs.steps = sp;
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    q.body_case = LUGRE__V1__REQUEST__BODY_BATCH_STEP;
    q.batch_step = &bs;
    q.request_id = ++w->next_id;
    w->nev = 0;
    Lugre__V1__Reply *r = req_dispatch(w->svc, &q, "batch", NULL, NULL, NULL);
    assert_non_null(r);
    assert_int_equal(r->body_case, LUGRE__V1__REPLY__BODY_BATCH_STEP);
    for (int i = 0; i < 2; i++) {
        assert_null(r->batch_step->results[i]->error);
        assert_int_equal(r->batch_step->results[i]->step->step_index, st[i].expected_step + 20);
    }
    lugre__v1__reply__free_unpacked(r, NULL);
    size_t visits = 0;
    for (size_t i = 0; i < w->nev; i++)
        visits += w->ev[i] == LUGRI_SCHED_RT_VISIT;
    assert_int_equal(visits, 1);
    assert_int_equal(lugre_sim_step_index(lugri_session_sim(s)), 1);
    assert_int_equal(lugri_session_deadline_misses(s), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_fair_share_rings, setup, req_world_teardown),
        cmocka_unit_test_setup_teardown(test_realtime_between_slices, setup, req_world_teardown),
        cmocka_unit_test_setup_teardown(test_request_ends_turn, setup, req_world_teardown),
        cmocka_unit_test_setup_teardown(test_batch_step_yields_to_realtime, setup,
                                        req_world_teardown),
        cmocka_unit_test_setup_teardown(test_run_stop_publishes_the_rest, setup,
                                        req_world_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
