/* test_batch_step.c: BatchStep through dispatch with no socket (server/requests/handlers_batch.c):
 * per-item errors (unknown session, wrong expected_step, no session id, count 0, bad inputs,
 * a real-time session) while the other items step; typed errors for a malformed batch (no
 * items, a session twice, too many steps in all) with nothing applied; a resent batch
 * without client_id replays each applied item from its session's Step cache; the same
 * batches on one batch thread and on four change no bit of any reply or trace; one time
 * budget for the batch, with the items after it not applied.
 * Under dropped replies: test_batch_faults.c. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dispatch.h"
#include "support/requests.h"
#include "support/replies.h"

#define ERRLEN 256

/* ---- through dispatch ------------------------------------------------------------------- */

typedef struct world {
    lugri_service *svc; /* first: req_world_teardown finds it there */
    lugri_log log;
    uint64_t next_id;
} world;

static int setup(void **state)
{
    world *w = calloc(1, sizeof *w);
    lugre_server_config c;
    req_config(&c);
    c.max_steps_per_request = 50;
    if (req_service_new(&w->svc, &c, &w->log) != LUGRE_OK)
        return -1;
    *state = w;
    return 0;
}

static Lugre__V1__Reply *rq(world *w, Lugre__V1__Request *q)
{
    if (!q->request_id)
        q->request_id = ++w->next_id;
    Lugre__V1__Reply *r = req_dispatch(w->svc, q, "t", NULL, NULL, NULL);
    assert_non_null(r);
    return r;
}

/* Sends c as a Create that must succeed; the new session's id. */
static uint32_t s_create_with(world *w, Lugre__V1__Create *c)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = c;
    Lugre__V1__Reply *r = rq(w, &q);
    assert_int_equal(reply_code(r), 0);
    uint32_t id = r->create->info->id;
    lugre__v1__reply__free_unpacked(r, NULL);
    return id;
}

static uint32_t s_create(world *w, int realtime)
{
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    c.mode = realtime ? LUGRE__V1__MODE__REALTIME : LUGRE__V1__MODE__LOCKSTEP;
    c.realtime_factor = 1e-3; /* real time, but hardly moving */
    return s_create_with(w, &c);
}

static uint64_t s_steps_of(world *w, uint32_t sid, uint64_t *counted)
{
    lugri_session *s = lugri_registry_get(w->svc->reg, sid);
    assert_non_null(s);
    if (counted)
        *counted = lugri_session_steps(s);
    return lugre_sim_step_index(lugri_session_sim(s));
}

typedef struct item {
    uint32_t sid;
    uint64_t expected;
    uint32_t count;
    int with_inputs;
    double vp;
} item;

static Lugre__V1__Reply *s_batch(world *w, const item *it, size_t n, uint64_t rid)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__BatchStep b = LUGRE__V1__BATCH_STEP__INIT;
    Lugre__V1__Step st[16], *sp[16];
    Lugre__V1__Inputs in[16];
    assert_true(n <= 16);
    for (size_t i = 0; i < n; i++) {
        lugre__v1__step__init(&st[i]);
        lugre__v1__inputs__init(&in[i]);
        st[i].session_id = it[i].sid;
        st[i].expected_step = it[i].expected;
        st[i].count = it[i].count;
        st[i].set_inputs = it[i].with_inputs;
        in[i].vp = it[i].vp;
        st[i].inputs = it[i].with_inputs ? &in[i] : NULL;
        sp[i] = &st[i];
    }
    b.n_steps = n;
    b.steps = n ? sp : NULL;
    q.request_id = rid;
    q.body_case = LUGRE__V1__REQUEST__BODY_BATCH_STEP;
    q.batch_step = &b;
    return rq(w, &q);
}

static int s_item_code(const Lugre__V1__BatchStepResult *r)
{
    return r->error ? (int)r->error->code : 0;
}

static void test_per_item_errors(void **state)
{
    world *w = *state;
    uint32_t a = s_create(w, 0), b = s_create(w, 0), c = s_create(w, 0), rt = s_create(w, 1);
    const item it[] = {
        {a, 0, 2, 0, 0},    /* ok */
        {9999, 0, 1, 0, 0}, /* unknown session */
        {b, 5, 1, 0, 0},    /* wrong expected_step */
        {c, 0, 1, 1, 0.25}, /* ok, with inputs */
        {0, 0, 1, 0, 0},    /* no session id */
        {rt, 0, 1, 0, 0},   /* advancing on its own */
    };
    Lugre__V1__Reply *r = s_batch(w, it, 6, 0);
    assert_int_equal(reply_code(r), 0);
    assert_int_equal(r->body_case, LUGRE__V1__REPLY__BODY_BATCH_STEP);
    const Lugre__V1__BatchStepReply *br = r->batch_step;
    assert_int_equal(br->n_results, 6);
    assert_int_equal(br->failed, 4);
    for (size_t i = 0; i < 6; i++)
        assert_int_equal(br->results[i]->session_id, it[i].sid);
    assert_int_equal(s_item_code(br->results[0]), 0);
    assert_int_equal(br->results[0]->step->step_index, 2);
    assert_int_equal(s_item_code(br->results[1]), LUGRE__V1__ERROR_CODE__NOT_FOUND);
    assert_string_equal(br->results[1]->error->field, "session_id");
    assert_int_equal(s_item_code(br->results[2]), LUGRE__V1__ERROR_CODE__FAILED_PRECONDITION);
    assert_string_equal(br->results[2]->error->field, "expected_step");
    assert_int_equal(br->results[2]->error->current_step, 0);
    assert_null(br->results[2]->step);
    assert_int_equal(s_item_code(br->results[3]), 0);
    assert_int_equal(br->results[3]->step->step_index, 1);
    assert_true(br->results[3]->step->inputs->vp == 0.25);
    assert_int_equal(s_item_code(br->results[4]), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT);
    assert_string_equal(br->results[4]->error->field, "session_id");
    assert_int_equal(s_item_code(br->results[5]), LUGRE__V1__ERROR_CODE__FAILED_PRECONDITION);
    lugre__v1__reply__free_unpacked(r, NULL);
    assert_int_equal(s_steps_of(w, a, NULL), 2);
    assert_int_equal(s_steps_of(w, b, NULL), 0);
    assert_int_equal(s_steps_of(w, c, NULL), 1);
    /* item errors from the Step rules: count 0, bad inputs */
    const item bad[] = {{a, 2, 0, 0, 0}, {b, 0, 1, 1, NAN}, {c, 1, 3, 0, 0}};
    r = s_batch(w, bad, 3, 0);
    br = r->batch_step;
    assert_int_equal(br->failed, 2);
    assert_int_equal(s_item_code(br->results[0]), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT);
    assert_string_equal(br->results[0]->error->field, "count");
    assert_int_equal(s_item_code(br->results[1]), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT);
    assert_string_equal(br->results[1]->error->field, "inputs.vp");
    assert_int_equal(br->results[2]->step->step_index, 4);
    lugre__v1__reply__free_unpacked(r, NULL);
    assert_int_equal(s_steps_of(w, b, NULL), 0);
}

static void test_malformed_batch(void **state)
{
    world *w = *state;
    uint32_t a = s_create(w, 0), b = s_create(w, 0);
    Lugre__V1__Reply *r = s_batch(w, NULL, 0, 0);
    assert_int_equal(reply_code(r), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT);
    assert_string_equal(r->error->field, "steps");
    assert_int_equal(r->body_case, LUGRE__V1__REPLY__BODY__NOT_SET);
    lugre__v1__reply__free_unpacked(r, NULL);
    const item twice[] = {{a, 0, 1, 0, 0}, {b, 0, 1, 0, 0}, {a, 1, 1, 0, 0}};
    r = s_batch(w, twice, 3, 0);
    assert_int_equal(reply_code(r), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT);
    assert_string_equal(r->error->field, "steps");
    assert_non_null(strstr(r->error->message, "more than once"));
    lugre__v1__reply__free_unpacked(r, NULL);
    const item many[] = {{a, 0, 30, 0, 0}, {b, 0, 30, 0, 0}}; /* 60 > 50 in all */
    r = s_batch(w, many, 2, 0);
    assert_int_equal(reply_code(r), LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED);
    assert_string_equal(r->error->field, "steps");
    lugre__v1__reply__free_unpacked(r, NULL);
    assert_int_equal(s_steps_of(w, a, NULL), 0); /* nothing applied */
    assert_int_equal(s_steps_of(w, b, NULL), 0);
}

/* A lost reply, resent by a client without client_id (no retry cache): the applied items are
 * answered from their sessions' Step caches, the refused one is refused again. */
static void test_resent_batch_replays(void **state)
{
    world *w = *state;
    uint32_t a = s_create(w, 0), b = s_create(w, 0);
    const item it[] = {{a, 0, 3, 0, 0}, {b, 0, 2, 1, 0.5}, {b + 100, 0, 1, 0, 0}};
    Lugre__V1__Reply *r1 = s_batch(w, it, 3, 777), *r2 = s_batch(w, it, 3, 777);
    uint64_t ka, kb;
    assert_int_equal(s_steps_of(w, a, &ka), 3);
    assert_int_equal(s_steps_of(w, b, &kb), 2);
    assert_int_equal(ka, 3); /* stepped once */
    assert_int_equal(kb, 2);
    for (int i = 0; i < 2; i++) {
        assert_int_equal(s_item_code(r2->batch_step->results[i]), 0);
        assert_int_equal(r2->batch_step->results[i]->step->step_index,
                         r1->batch_step->results[i]->step->step_index);
        assert_true(r2->batch_step->results[i]->step->state->x ==
                    r1->batch_step->results[i]->step->state->x);
    }
    assert_int_equal(s_item_code(r2->batch_step->results[2]), LUGRE__V1__ERROR_CODE__NOT_FOUND);
    lugre__v1__reply__free_unpacked(r1, NULL);
    lugre__v1__reply__free_unpacked(r2, NULL);
    /* a Step retried with the batch's id and the item's expected step gets the item's reply */
    Lugre__V1__Request q;
    Lugre__V1__Step st;
    req_step(&q, &st, a, 0, 3);
    q.request_id = 777;
    Lugre__V1__Reply *r = rq(w, &q);
    assert_int_equal(reply_code(r), 0);
    assert_int_equal(r->step->step_index, 3);
    lugre__v1__reply__free_unpacked(r, NULL);
    assert_int_equal(s_steps_of(w, a, &ka), 3);
    assert_int_equal(ka, 3);
}

/* ---- on the batch threads --------------------------------------------------------------- */

/* A world stepping BatchStep's sessions on `threads` threads, with room for long items. */
static world *s_world_threads(unsigned threads)
{
    world *w = calloc(1, sizeof *w);
    assert_non_null(w);
    lugre_server_config c;
    lugre_server_config_default(&c);
    c.log_level = LUGRE_LOG_ERROR;
    c.max_steps_per_request = 100000;
    c.batch_threads = threads;
    w->log.level = c.log_level;
    char err[ERRLEN];
    assert_int_equal(lugri_service_new(&w->svc, &c, &w->log, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugri_workers_threads(w->svc->workers), threads);
    return w;
}

/* A streaming session (its ring records every step) with the paper's Figure 4 at dt. */
static uint32_t s_create_streaming(world *w, double dt)
{
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    Lugre__V1__SolverSettings so = LUGRE__V1__SOLVER_SETTINGS__INIT;
    Lugre__V1__StreamSettings st = LUGRE__V1__STREAM_SETTINGS__INIT;
    so.dt = dt;
    st.enabled = 1;
    c.solver = &so;
    c.stream = &st;
    return s_create_with(w, &c);
}

static uint8_t *s_packed(const ProtobufCMessage *m, size_t *len)
{
    *len = protobuf_c_message_get_packed_size(m);
    uint8_t *b = malloc(*len + 1);
    assert_non_null(b);
    protobuf_c_message_pack(m, b);
    return b;
}

/* The ReadTrace reply of session sid from sequence 0, packed. */
static uint8_t *s_trace(world *w, uint32_t sid, size_t *len)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__ReadTrace rt = LUGRE__V1__READ_TRACE__INIT;
    rt.session_id = sid;
    q.body_case = LUGRE__V1__REQUEST__BODY_READ_TRACE;
    q.read_trace = &rt;
    Lugre__V1__Reply *r = rq(w, &q);
    assert_int_equal(reply_code(r), 0);
    uint8_t *b = s_packed(&r->read_trace->base, len);
    lugre__v1__reply__free_unpacked(r, NULL);
    return b;
}

/* The batches of one case: session i's step dt, and item i's count in a round. */
typedef struct s_case {
    double (*dt)(int i);
    uint32_t (*count)(int round, int i);
} s_case;

static void s_world_free(world *w)
{
    lugri_service_destroy(&w->svc);
    free(w);
}

/* The same n sessions in worlds a and b, the same three rounds of batches to each: every
 * reply equal byte for byte, then every session's trace. Frees both worlds. */
static void s_expect_same_bits(world *a, world *b, int n, const s_case *c)
{
    uint32_t sid[16];
    uint64_t at[16] = {0};
    assert_true(n <= 16);
    for (int i = 0; i < n; i++) {
        sid[i] = s_create_streaming(a, c->dt(i));
        assert_int_equal(s_create_streaming(b, c->dt(i)), sid[i]);
    }
    for (int round = 0; round < 3; round++) {
        item it[16];
        for (int i = 0; i < n; i++)
            it[i] = (item){sid[i], at[i], c->count(round, i), i % 2, 0.3 + 0.1 * i};
        Lugre__V1__Reply *ra = s_batch(a, it, (size_t)n, 100 + round);
        Lugre__V1__Reply *rb = s_batch(b, it, (size_t)n, 100 + round);
        assert_int_equal(reply_code(ra), 0);
        assert_int_equal(ra->batch_step->failed, 0);
        size_t la, lb;
        uint8_t *pa = s_packed(&ra->base, &la), *pb = s_packed(&rb->base, &lb);
        assert_int_equal(la, lb);
        assert_memory_equal(pa, pb, la);
        for (int i = 0; i < n; i++)
            at[i] = ra->batch_step->results[i]->step->step_index;
        free(pa), free(pb);
        lugre__v1__reply__free_unpacked(ra, NULL);
        lugre__v1__reply__free_unpacked(rb, NULL);
    }
    for (int i = 0; i < n; i++) {
        size_t la, lb;
        uint8_t *ta = s_trace(a, sid[i], &la), *tb = s_trace(b, sid[i], &lb);
        assert_int_equal(la, lb);
        assert_memory_equal(ta, tb, la);
        free(ta), free(tb);
    }
    for (int i = 0; i < n; i++) /* every step taken: item 5's 12,000 too, where asked */
        assert_int_equal(at[i], c->count(0, i) + c->count(1, i) + c->count(2, i));
    s_world_free(a);
    s_world_free(b);
}

static double s_dt_mixed(int i)
{
    return i % 3 == 0 ? 1e-3 : 1e-2;
}

static double s_dt_10ms(int i)
{
    (void)i;
    return 1e-2;
}

/* item 5 takes 12,000 steps in round 1: more than a pass's buffer of step outputs */
static uint32_t s_count_one_long(int round, int i)
{
    return round == 1 && i == 5 ? 12000 : (uint32_t)(1 + i % 4);
}

static uint32_t s_count_short(int round, int i)
{
    return (uint32_t)(1 + (i + round) % 5);
}

/* The same batches on one thread and on four leave every session with the same bits: the
 * same replies byte for byte, the same trace, over several passes. */
static void test_threads_change_no_bit(void **state)
{
    (void)state;
    const s_case c = {s_dt_mixed, s_count_one_long};
    s_expect_same_bits(s_world_threads(1), s_world_threads(4), 12, &c);
}

/* A pass's buffer with room for only 3 step outputs, so that 8 items never fit one pass: the
 * items take turns over many passes, with replies and traces the same as with the whole
 * buffer on one thread. */
static void test_more_items_than_room(void **state)
{
    (void)state;
    world *tiny = s_world_threads(2);
    tiny->svc->batch_outs_bytes = 3 * sizeof(lugre_step_out);
    const s_case c = {s_dt_10ms, s_count_short};
    s_expect_same_bits(s_world_threads(1), tiny, 8, &c);
}

/* One time budget for the whole batch (--max-step-ms): an item that started keeps the steps
 * it took (RESOURCE_EXHAUSTED at its current step), one whose turn came after the budget ran
 * out is not applied at all (its inputs untouched), on one thread and on two. A pass holds one
 * step output, so item 0 takes its steps one pass at a time until the budget is spent and the
 * others' turns can only come after: whatever the machine's speed, they are not applied. */
static void test_budget_spent(void **state)
{
    (void)state;
    for (unsigned threads = 1; threads <= 2; threads++) {
        world *w = s_world_threads(threads);
        w->svc->cfg.max_step_ms = 1;
        w->svc->batch_outs_bytes = sizeof(lugre_step_out);
        enum { N = 6 };
        uint32_t sid[N];
        item it[N];
        for (int i = 0; i < N; i++) {
            sid[i] = s_create_streaming(w, 1e-4);
            it[i] = (item){sid[i], 0, 16000, 1, 0.75}; /* far more than 1 ms of work each */
        }
        Lugre__V1__Reply *r = s_batch(w, it, N, 1);
        assert_int_equal(reply_code(r), 0);
        assert_int_equal(r->batch_step->failed, N);
        int started = 0, untouched = 0;
        for (int i = 0; i < N; i++) {
            const Lugre__V1__Error *e = r->batch_step->results[i]->error;
            assert_non_null(e);
            assert_int_equal(e->code, LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED);
            lugri_session *s = lugri_registry_get(w->svc->reg, sid[i]);
            uint64_t at = lugre_sim_step_index(lugri_session_sim(s));
            if (strstr(e->message, "not applied")) {
                untouched++;
                assert_int_equal(at, 0);
                assert_true(lugre_sim_inputs(lugri_session_sim(s))->vp != 0.75);
            } else {
                started++;
                assert_true(at > 0 && at < 16000);
                assert_int_equal(e->current_step, at);
                assert_true(lugre_sim_inputs(lugri_session_sim(s))->vp == 0.75);
            }
        }
        assert_true(started >= 1 && started + untouched == N);
        assert_true(untouched >= 1); /* the budget did stop the items after it */
        lugre__v1__reply__free_unpacked(r, NULL);
        s_world_free(w);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_per_item_errors, setup, req_world_teardown),
        cmocka_unit_test_setup_teardown(test_malformed_batch, setup, req_world_teardown),
        cmocka_unit_test_setup_teardown(test_resent_batch_replays, setup, req_world_teardown),
        cmocka_unit_test(test_threads_change_no_bit),
        cmocka_unit_test(test_budget_spent),
        cmocka_unit_test(test_more_items_than_room),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
