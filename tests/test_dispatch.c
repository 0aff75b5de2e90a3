/* test_dispatch.c: the dispatch table and the handlers behind it, driven through
 * lugri_dispatch() with no socket at all (server/requests/dispatch.c, handlers_*.c, service.c):
 * common validation, every request's happy path and its typed errors, exactly-once Step,
 * a solver failure mid-batch, quotas, Run and real time through the timer, idle expiry. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dispatch.h"
#include "session_impl.h" /* white-box: sets fields directly */
#include "handlers.h"
#include "support/clock.h"
#include "support/requests.h"
#include "support/replies.h"

typedef struct world {
    lugri_service *svc;
    lugri_log log;
    uint64_t next_id;
    int published; /* TraceBatch messages the sink saw */
} world;

static int s_sink(void *ud, const void *topic, size_t tlen, const void *data, size_t len)
{
    (void)topic, (void)tlen, (void)data, (void)len;
    ((world *)ud)->published++;
    return 0;
}

static int setup_with(void **state, void (*tweak)(lugre_server_config *))
{
    world *w = calloc(1, sizeof *w);
    lugre_server_config c;
    req_config(&c);
    if (tweak)
        tweak(&c);
    if (req_service_new(&w->svc, &c, &w->log) != LUGRE_OK)
        return -1;
    lugri_service_set_sink(w->svc, s_sink, w);
    *state = w;
    return 0;
}

static int setup(void **state)
{
    return setup_with(state, NULL);
}

static int teardown(void **state)
{
    world *w = *state;
    lugri_service_destroy(&w->svc);
    assert_null(w->svc);
    free(w);
    return 0;
}

/* ---- helpers ---------------------------------------------------------------------------- */

static Lugre__V1__Reply *rq_bytes(world *w, const uint8_t *in, size_t len, const char *client,
                                  uint8_t **raw, size_t *rawlen)
{
    Lugre__V1__Reply *r = req_dispatch_bytes(w->svc, in, len, client, raw, rawlen);
    assert_non_null(r);
    return r;
}

static Lugre__V1__Reply *rq_as(world *w, Lugre__V1__Request *q, const char *client, uint8_t **raw,
                               size_t *rawlen)
{
    if (!q->request_id)
        q->request_id = ++w->next_id;
    Lugre__V1__Reply *r = req_dispatch(w->svc, q, client, NULL, raw, rawlen);
    assert_non_null(r);
    assert_int_equal(r->request_id, q->request_id);
    return r;
}

static Lugre__V1__Reply *rq(world *w, Lugre__V1__Request *q)
{
    return rq_as(w, q, "t", NULL, NULL);
}

static void done(Lugre__V1__Reply *r)
{
    lugre__v1__reply__free_unpacked(r, NULL);
}
enum {
    E_INVAL = LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT,
    E_NOTFOUND = LUGRE__V1__ERROR_CODE__NOT_FOUND,
    E_PRECOND = LUGRE__V1__ERROR_CODE__FAILED_PRECONDITION,
    E_EXHAUSTED = LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED,
    E_SOLVER = LUGRE__V1__ERROR_CODE__SOLVER_FAILED,
    E_UNIMPL = LUGRE__V1__ERROR_CODE__UNIMPLEMENTED
};

typedef struct create_args {
    const char *preset;
    int method;
    double dt;
    int realtime;
    double factor;
    int stream;
    uint32_t batch, ring, idle;
    const char *client;
} create_args;

static Lugre__V1__Reply *do_create(world *w, create_args a)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    Lugre__V1__SolverSettings so = LUGRE__V1__SOLVER_SETTINGS__INIT;
    Lugre__V1__StreamSettings st = LUGRE__V1__STREAM_SETTINGS__INIT;
    so.method = (Lugre__V1__Method)a.method;
    so.dt = a.dt;
    st.enabled = a.stream;
    st.batch_samples = a.batch;
    c.preset = (char *)(a.preset ? a.preset : "");
    c.solver = &so;
    c.stream = &st;
    c.mode = a.realtime ? LUGRE__V1__MODE__REALTIME : LUGRE__V1__MODE__LOCKSTEP;
    c.realtime_factor = a.factor;
    c.ring_capacity = a.ring;
    c.idle_timeout_s = a.idle;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &c;
    return rq_as(w, &q, a.client ? a.client : "t", NULL, NULL);
}

static uint32_t create(world *w, create_args a)
{
    Lugre__V1__Reply *r = do_create(w, a);
    assert_ok(r);
    uint32_t id = r->create->info->id;
    done(r);
    return id;
}

static Lugre__V1__Reply *do_ref(world *w, int body, uint32_t sid)
{
    Lugre__V1__Request q;
    Lugre__V1__SessionRef ref;
    req_ref(&q, &ref, (Lugre__V1__Request__BodyCase)body, sid);
    return rq(w, &q);
}

static Lugre__V1__Reply *do_step(world *w, uint32_t sid, uint64_t rid, uint64_t expected,
                                 uint32_t count, uint8_t **raw, size_t *rawlen)
{
    Lugre__V1__Request q;
    Lugre__V1__Step s;
    req_step(&q, &s, sid, expected, count);
    q.request_id = rid;
    return rq_as(w, &q, "t", raw, rawlen);
}

static Lugre__V1__Reply *do_run(world *w, uint32_t sid, double until, int stop)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Run run = LUGRE__V1__RUN__INIT;
    run.session_id = sid, run.until = until, run.stop = stop;
    q.body_case = LUGRE__V1__REQUEST__BODY_RUN;
    q.run = &run;
    return rq(w, &q);
}

static Lugre__V1__Reply *do_configure(world *w, uint32_t sid, const char *name, double v)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Configure c = LUGRE__V1__CONFIGURE__INIT;
    Lugre__V1__Param p = LUGRE__V1__PARAM__INIT, *pp = &p;
    p.name = (char *)name;
    p.value = v;
    c.session_id = sid;
    c.n_params = name ? 1 : 0;
    c.params = name ? &pp : NULL;
    q.body_case = LUGRE__V1__REQUEST__BODY_CONFIGURE;
    q.configure = &c;
    return rq(w, &q);
}

static Lugre__V1__GetReply *get(world *w, uint32_t sid, Lugre__V1__Reply **keep)
{
    *keep = do_ref(w, LUGRE__V1__REQUEST__BODY_GET, sid);
    assert_ok(*keep);
    return (*keep)->get;
}

/* ---- tests ------------------------------------------------------------------------------ */

static void test_table(void **state)
{
    (void)state;
    static const struct {
        int body;
        const char *name;
        int needs;
        int mutates;
    } want[] = {
        {LUGRE__V1__REQUEST__BODY_HELLO, "hello", LUGRI_NEEDS_NONE, 0},
        {LUGRE__V1__REQUEST__BODY_CREATE, "create", LUGRI_NEEDS_NONE, 1},
        {LUGRE__V1__REQUEST__BODY_DESTROY, "destroy", LUGRI_NEEDS_SESSION, 1},
        {LUGRE__V1__REQUEST__BODY_LIST, "list", LUGRI_NEEDS_NONE, 0},
        {LUGRE__V1__REQUEST__BODY_GET, "get", LUGRI_NEEDS_SESSION, 0},
        {LUGRE__V1__REQUEST__BODY_CONFIGURE, "configure", LUGRI_NEEDS_SESSION, 1},
        {LUGRE__V1__REQUEST__BODY_SET_INPUTS, "set_inputs", LUGRI_NEEDS_SESSION, 1},
        {LUGRE__V1__REQUEST__BODY_STEP, "step", LUGRI_NEEDS_SESSION, 1},
        {LUGRE__V1__REQUEST__BODY_RUN, "run", LUGRI_NEEDS_SESSION, 1},
        {LUGRE__V1__REQUEST__BODY_RESET, "reset", LUGRI_NEEDS_SESSION, 1},
        {LUGRE__V1__REQUEST__BODY_SNAPSHOT, "snapshot", LUGRI_NEEDS_SESSION, 0},
        {LUGRE__V1__REQUEST__BODY_RESTORE, "restore", LUGRI_NEEDS_SESSION_OPT, 1},
        {LUGRE__V1__REQUEST__BODY_READ_TRACE, "read_trace", LUGRI_NEEDS_SESSION, 0},
        {LUGRE__V1__REQUEST__BODY_LINEARIZE, "linearize", LUGRI_NEEDS_SESSION_OPT, 0},
        {LUGRE__V1__REQUEST__BODY_STATS, "stats", LUGRI_NEEDS_NONE, 0},
        {LUGRE__V1__REQUEST__BODY_BATCH_STEP, "batch_step", LUGRI_NEEDS_NONE, 1},
        {LUGRE__V1__REQUEST__BODY_FIT, "fit", LUGRI_NEEDS_NONE, 1},
        {LUGRE__V1__REQUEST__BODY_FIT_STATUS, "fit_status", LUGRI_NEEDS_NONE, 0},
        {LUGRE__V1__REQUEST__BODY_FIT_CANCEL, "fit_cancel", LUGRI_NEEDS_NONE, 1},
    };
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++) {
        const lugri_dispatch_entry *e = lugri_dispatch_lookup(want[i].body);
        assert_non_null(e);
        assert_string_equal(lugri_dispatch_name(want[i].body), want[i].name);
        assert_int_equal(e->needs, want[i].needs);
        assert_int_equal(e->mutates, want[i].mutates);
        assert_non_null(e->handler);
    }
    /* Every case of Request has a row, and the derived column holds for each: a row that needs
     * a session has a session_id in its body, at the offset the generated struct has it. */
    const ProtobufCMessageDescriptor *rd = &lugre__v1__request__descriptor;
    size_t cases = 0;
    for (unsigned i = 0; i < rd->n_fields; i++) {
        const ProtobufCFieldDescriptor *f = &rd->fields[i];
        if (f->id < LUGRE__V1__REQUEST__BODY_HELLO)
            continue; /* request_id, client_id */
        cases++;
        const lugri_dispatch_entry *e = lugri_dispatch_lookup((int)f->id);
        if (!e)
            fail_msg("Request.%s (%u) has no dispatch row", f->name, f->id);
        assert_string_equal(lugri_dispatch_name((int)f->id), f->name);
        size_t off = 0;
        int has = lugri_dispatch_sid_offset((int)f->id, &off) == 0;
        if (e->needs != LUGRI_NEEDS_NONE && !has)
            fail_msg("%s needs a session but its body has no session_id", f->name);
    }
    assert_int_equal(cases, sizeof want / sizeof want[0]);
    static const struct {
        int body;
        size_t off;
    } sid[] = {
        {LUGRE__V1__REQUEST__BODY_DESTROY, offsetof(Lugre__V1__SessionRef, session_id)},
        {LUGRE__V1__REQUEST__BODY_CONFIGURE, offsetof(Lugre__V1__Configure, session_id)},
        {LUGRE__V1__REQUEST__BODY_SET_INPUTS, offsetof(Lugre__V1__SetInputs, session_id)},
        {LUGRE__V1__REQUEST__BODY_STEP, offsetof(Lugre__V1__Step, session_id)},
        {LUGRE__V1__REQUEST__BODY_RUN, offsetof(Lugre__V1__Run, session_id)},
        {LUGRE__V1__REQUEST__BODY_RESTORE, offsetof(Lugre__V1__Restore, session_id)},
        {LUGRE__V1__REQUEST__BODY_READ_TRACE, offsetof(Lugre__V1__ReadTrace, session_id)},
        {LUGRE__V1__REQUEST__BODY_LINEARIZE, offsetof(Lugre__V1__Linearize, session_id)},
    };
    for (size_t i = 0; i < sizeof sid / sizeof sid[0]; i++) {
        size_t off = 0;
        assert_int_equal(lugri_dispatch_sid_offset(sid[i].body, &off), 0);
        assert_int_equal(off, sid[i].off);
    }
    size_t off;
    assert_int_equal(lugri_dispatch_sid_offset(LUGRE__V1__REQUEST__BODY_HELLO, &off), -1);
    assert_int_equal(lugri_dispatch_sid_offset(LUGRE__V1__REQUEST__BODY_BATCH_STEP, &off), -1);
    assert_string_equal(lugri_dispatch_name(9), "?");
    assert_null(lugri_dispatch_lookup(0));
    assert_null(lugri_dispatch_lookup(9));
    assert_null(lugri_dispatch_lookup(25));
    assert_null(lugri_dispatch_lookup(-1));
    assert_null(lugri_dispatch_lookup(1 << 20));
}

static void test_common_validation(void **state)
{
    world *w = *state;
    /* garbage, no body, an unknown case */
    Lugre__V1__Reply *r = rq_bytes(w, (const uint8_t *)"\xff\xff\xff", 3, "t", NULL, NULL);
    assert_error(r, E_INVAL, NULL);
    done(r);
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    r = rq(w, &q);
    assert_error(r, E_INVAL, "body");
    done(r);
    static const uint8_t case_40[] = {0x08, 0x05, 0xC2, 0x02, 0x00}; /* field 40, empty */
    r = rq_bytes(w, case_40, sizeof case_40, "t", NULL, NULL);
    assert_int_equal(r->request_id, 5);
    assert_error(r, E_UNIMPL, "body");
    done(r);
    /* sessions that must exist */
    r = do_ref(w, LUGRE__V1__REQUEST__BODY_GET, 0);
    assert_error(r, E_INVAL, "session_id");
    done(r);
    r = do_ref(w, LUGRE__V1__REQUEST__BODY_RESET, 12345);
    assert_error(r, E_NOTFOUND, "session_id");
    done(r);
    assert_int_equal(w->svc->stats.errors, 5);
    assert_int_equal(w->svc->stats.requests, 5);
    /* a known case (Stats, 24) with an unknown one (40) as well, in either order: a newer
     * server would run the newer case, so this one refuses rather than run Stats */
    static const uint8_t both[] = {0x08, 0x06, 0xC2, 0x01, 0x00, 0xC2, 0x02, 0x00};
    static const uint8_t both_rev[] = {0x08, 0x07, 0xC2, 0x02, 0x00, 0xC2, 0x01, 0x00};
    r = rq_bytes(w, both, sizeof both, "t", NULL, NULL);
    assert_int_equal(r->request_id, 6);
    assert_error(r, E_UNIMPL, "body");
    assert_int_equal(r->body_case, LUGRE__V1__REPLY__BODY__NOT_SET);
    done(r);
    r = rq_bytes(w, both_rev, sizeof both_rev, "t", NULL, NULL);
    assert_int_equal(r->request_id, 7);
    assert_error(r, E_UNIMPL, "body");
    done(r);
    /* an unknown field below 10, or a scalar above, is no request case: ignored (proto3) */
    static const uint8_t stats_f9[] = {0x08, 0x08, 0x48, 0x01, 0xC2, 0x01, 0x00};
    static const uint8_t stats_f40v[] = {0x08, 0x09, 0xC0, 0x02, 0x01, 0xC2, 0x01, 0x00};
    r = rq_bytes(w, stats_f9, sizeof stats_f9, "t", NULL, NULL);
    assert_ok(r);
    assert_int_equal(r->body_case, LUGRE__V1__REPLY__BODY_STATS);
    done(r);
    r = rq_bytes(w, stats_f40v, sizeof stats_f40v, "t", NULL, NULL);
    assert_ok(r);
    assert_int_equal(r->body_case, LUGRE__V1__REPLY__BODY_STATS);
    done(r);
}

static void test_hello_and_stats(void **state)
{
    world *w = *state;
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Hello h = LUGRE__V1__HELLO__INIT;
    h.major = 1;
    q.body_case = LUGRE__V1__REQUEST__BODY_HELLO;
    q.hello = &h;
    Lugre__V1__Reply *r = rq(w, &q);
    assert_ok(r);
    assert_int_equal(r->hello->limits->max_sessions, w->svc->cfg.max_sessions);
    assert_int_equal(r->hello->limits->max_samples_per_batch, 4096);
    assert_string_equal(r->hello->stream_endpoint, "tcp://127.0.0.1:5556");
    assert_non_null(strstr(r->hello->server, "lugred"));
    done(r);
    h.major = 0;
    q.request_id = 0;
    r = rq(w, &q);
    assert_error(r, E_PRECOND, "major");
    done(r);
    uint32_t id = create(w, (create_args){0});
    done(do_step(w, id, 0, 0, 25, NULL, NULL));
    Lugre__V1__Request s = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Stats st = LUGRE__V1__STATS__INIT;
    s.body_case = LUGRE__V1__REQUEST__BODY_STATS;
    s.stats = &st;
    r = rq(w, &s);
    assert_ok(r);
    assert_int_equal(r->stats->sessions, 1);
    assert_int_equal(r->stats->steps, 25);
    assert_int_equal(r->stats->sessions_created, 1);
    assert_int_equal(r->stats->errors, 1);
    assert_int_equal(r->stats->requests, 5);
    assert_int_equal(r->stats->ring_bytes, 0);
    assert_true(r->stats->bytes_in > 0 && r->stats->bytes_out > 0);
    done(r);
}

static void test_create_get_list_destroy(void **state)
{
    world *w = *state;
    uint32_t a = create(w, (create_args){.preset = "paper-k-8", .dt = 0.005});
    uint32_t b = create(w, (create_args){.stream = 1, .batch = 32});
    assert_true(b > a);
    Lugre__V1__Reply *keep;
    Lugre__V1__GetReply *g = get(w, a, &keep);
    assert_string_equal(g->info->preset, "paper-k-8");
    assert_true(g->info->dt == 0.005);
    assert_true(g->solver->dt == 0.005);
    int found = 0;
    for (size_t i = 0; i < g->n_params; i++)
        if (strcmp(g->params[i]->name, "k") == 0) {
            assert_true(g->params[i]->value == 8);
            found = 1;
        }
    assert_true(found);
    assert_true(g->inputs->vp == 2.0);
    assert_int_equal(g->counters->next_seq, 0);
    assert_true(isnan(g->metrics->period));
    done(keep);
    /* bad Create fields, each named */
    Lugre__V1__Reply *r = do_create(w, (create_args){.preset = "no-such"});
    assert_error(r, E_NOTFOUND, "preset");
    done(r);
    r = do_create(w, (create_args){.method = 11});
    assert_error(r, E_INVAL, "solver.method");
    done(r);
    r = do_create(w, (create_args){.realtime = 1, .factor = NAN});
    assert_error(r, E_INVAL, "realtime_factor");
    done(r);
    r = do_create(w, (create_args){.stream = 1, .batch = 100000});
    assert_error(r, E_EXHAUSTED, "stream.batch_samples");
    done(r);
    r = do_create(w, (create_args){.ring = 1u << 30});
    assert_error(r, E_EXHAUSTED, "ring_capacity");
    done(r);
    /* List: sorted by id */
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__List l = LUGRE__V1__LIST__INIT;
    q.body_case = LUGRE__V1__REQUEST__BODY_LIST;
    q.list = &l;
    r = rq(w, &q);
    assert_ok(r);
    assert_int_equal(r->list->n_sessions, 2);
    assert_int_equal(r->list->sessions[0]->id, a);
    assert_int_equal(r->list->sessions[1]->id, b);
    done(r);
    r = do_ref(w, LUGRE__V1__REQUEST__BODY_DESTROY, a);
    assert_ok(r);
    assert_int_equal(r->destroy->info->id, a);
    done(r);
    r = do_ref(w, LUGRE__V1__REQUEST__BODY_DESTROY, a);
    assert_error(r, E_NOTFOUND, "session_id");
    done(r);
}

static void test_exactly_once(void **state)
{
    world *w = *state;
    uint32_t id = create(w, (create_args){0});
    uint8_t *b1, *b2;
    size_t n1, n2;
    Lugre__V1__Reply *r1 = do_step(w, id, 500, 0, 3, &b1, &n1);
    Lugre__V1__Reply *r2 = do_step(w, id, 500, 0, 3, &b2, &n2);
    assert_ok(r1);
    assert_int_equal(r1->step->step_index, 3);
    /* the retry gets the very same bytes and does not step */
    assert_int_equal(n1, n2);
    assert_memory_equal(b1, b2, n1);
    free(b1);
    free(b2);
    done(r1);
    done(r2);
    /* and Stats.retries_replayed counts it, though it came without a client_id */
    assert_int_equal(w->svc->stats.step_replays, 1);
    Lugre__V1__Reply *keep;
    assert_int_equal(get(w, id, &keep)->info->step_index, 3);
    assert_int_equal(keep->get->counters->steps, 3);
    done(keep);
    /* same id, other expected index: not a retry, a stale request */
    Lugre__V1__Reply *r = do_step(w, id, 500, 1, 3, NULL, NULL);
    assert_error(r, E_PRECOND, "expected_step");
    assert_int_equal(r->error->current_step, 3);
    done(r);
    /* after a Reset the cache is gone: the same (id, expected 0) steps again */
    done(do_ref(w, LUGRE__V1__REQUEST__BODY_RESET, id));
    r = do_step(w, id, 500, 0, 2, NULL, NULL);
    assert_ok(r);
    assert_int_equal(r->step->step_index, 2);
    done(r);
    /* validation errors are not cached and do not step */
    r = do_step(w, id, 501, 2, 0, NULL, NULL);
    assert_error(r, E_INVAL, "count");
    done(r);
    r = do_step(w, id, 502, 2, 100001, NULL, NULL);
    assert_error(r, E_EXHAUSTED, "count");
    done(r);
    assert_int_equal(get(w, id, &keep)->info->step_index, 2);
    done(keep);
}

/* Clients that set client_id: every state-changing request is answered once. A retried
 * Create makes no second session, a retried Destroy is not NOT_FOUND, two clients that
 * number their requests alike on a shared session never get each other's replies, and the
 * same ids with other bytes are refused. Reads are always answered afresh. */
static Lugre__V1__Reply *send_as(world *w, Lugre__V1__Request *q, uint64_t cid, uint64_t rid,
                                 uint8_t **raw, size_t *rawlen)
{
    q->client_id = cid;
    q->request_id = rid;
    return rq_as(w, q, "t", raw, rawlen);
}

/* Sends q as client cid's request rid: want_code 0 and the session's step index after it
 * (from the Step or Get reply), or the error code with field request_id. */
static void expect_as(world *w, Lugre__V1__Request *q, uint64_t cid, uint64_t rid, int want_code,
                      uint64_t want_index)
{
    Lugre__V1__Reply *r = send_as(w, q, cid, rid, NULL, NULL);
    if (want_code) {
        assert_error(r, want_code, "request_id");
    } else {
        assert_ok(r);
        uint64_t at = r->body_case == LUGRE__V1__REPLY__BODY_STEP ? r->step->step_index
                                                                  : r->get->info->step_index;
        assert_int_equal(at, want_index);
    }
    done(r);
}

static void test_retries_with_client_id(void **state)
{
    world *w = *state;
    const uint64_t A = 0x1111222233334444ull, B = 0x5555666677778888ull;
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    c.preset = "paper-fig4";
    c.shared = 1;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &c;
    uint8_t *b1, *b2;
    size_t n1, n2;
    Lugre__V1__Reply *r1 = send_as(w, &q, A, 1, &b1, &n1);
    Lugre__V1__Reply *r2 = send_as(w, &q, A, 1, &b2, &n2); /* the retry */
    assert_ok(r1);
    assert_int_equal(n1, n2);
    assert_memory_equal(b1, b2, n1);
    uint32_t sid = r1->create->info->id;
    free(b1), free(b2), done(r1), done(r2);
    /* the same request from another client is a new Create */
    r1 = send_as(w, &q, B, 1, NULL, NULL);
    assert_ok(r1);
    uint32_t other = r1->create->info->id;
    assert_int_not_equal(other, sid);
    done(r1);
    Lugre__V1__Request lq = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__List l = LUGRE__V1__LIST__INIT;
    lq.body_case = LUGRE__V1__REQUEST__BODY_LIST;
    lq.list = &l;
    r1 = rq(w, &lq);
    assert_int_equal(r1->list->n_sessions, 2);
    done(r1);

    /* a shared session stepped by both, each numbering from 1 */
    Lugre__V1__Request sq = LUGRE__V1__REQUEST__INIT, gq = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Step st = LUGRE__V1__STEP__INIT;
    Lugre__V1__SessionRef ref = LUGRE__V1__SESSION_REF__INIT;
    st.session_id = ref.session_id = sid;
    sq.body_case = LUGRE__V1__REQUEST__BODY_STEP;
    sq.step = &st;
    gq.body_case = LUGRE__V1__REQUEST__BODY_GET;
    gq.get = &ref;
    st.expected_step = 0, st.count = 2;
    expect_as(w, &sq, A, 2, 0, 2);
    st.expected_step = 2, st.count = 3;
    expect_as(w, &sq, B, 2, 0, 5);         /* B's request 2 is not A's */
    expect_as(w, &sq, B, 2, 0, 5);         /* B's retry: its own reply, no stepping */
    expect_as(w, &sq, A, 2, E_PRECOND, 0); /* A reusing its id 2 for another request */
    expect_as(w, &gq, 0, 90, 0, 5);
    /* reads are not cached: Get with one id twice sees the step between */
    expect_as(w, &gq, A, 3, 0, 5);
    st.expected_step = 5, st.count = 1;
    expect_as(w, &sq, A, 4, 0, 6);
    expect_as(w, &gq, A, 3, 0, 6);
    /* A's request 2 arriving late, after its request 4: a stale duplicate, not applied */
    st.expected_step = 6, st.count = 1;
    expect_as(w, &sq, A, 2, E_PRECOND, 0);
    expect_as(w, &gq, 0, 91, 0, 6);

    /* Destroy retried: the second attempt gets the first's OK, not NOT_FOUND */
    Lugre__V1__Request dq;
    Lugre__V1__SessionRef dref;
    req_ref(&dq, &dref, LUGRE__V1__REQUEST__BODY_DESTROY, other);
    for (int attempt = 0; attempt < 2; attempt++) {
        r1 = send_as(w, &dq, B, 3, NULL, NULL);
        assert_ok(r1);
        done(r1);
    }
    /* without a client_id there is no such memory: NOT_FOUND */
    r1 = send_as(w, &dq, 0, 3, NULL, NULL);
    assert_error(r1, E_NOTFOUND, "session_id");
    done(r1);

    Lugre__V1__Request tq = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Stats ts = LUGRE__V1__STATS__INIT;
    tq.body_case = LUGRE__V1__REQUEST__BODY_STATS;
    tq.stats = &ts;
    r1 = rq(w, &tq);
    assert_int_equal(r1->stats->retries_replayed, 3);
    assert_int_equal(r1->stats->retry_cache_clients, 2); /* A and B, not the one without id */
    assert_true(r1->stats->retry_cache_bytes > 0);
    done(r1);
}

static void test_solver_failure_mid_batch(void **state)
{
    world *w = *state;
    /* RK4 at dt = 0.01 is stable at rest and refused once the slip speeds up (t ~ 1.5 s) */
    uint32_t id = create(w, (create_args){.method = LUGRE__V1__METHOD__RK4, .dt = 0.01});
    uint8_t *b1, *b2;
    size_t n1, n2;
    Lugre__V1__Reply *r = do_step(w, id, 900, 0, 1000, &b1, &n1);
    assert_error(r, E_SOLVER, NULL);
    uint64_t at = r->error->current_step;
    assert_true(at > 0 && at < 1000);
    assert_non_null(strstr(r->error->message, "kept"));
    done(r);
    Lugre__V1__Reply *keep;
    assert_int_equal(get(w, id, &keep)->info->step_index, at); /* the good steps stayed */
    done(keep);
    /* its retry is the same reply, with no more stepping */
    r = do_step(w, id, 900, 0, 1000, &b2, &n2);
    assert_int_equal(n1, n2);
    assert_memory_equal(b1, b2, n1);
    free(b1);
    free(b2);
    done(r);
    /* the session is intact: a smaller step on it still works after a Reset */
    done(do_ref(w, LUGRE__V1__REQUEST__BODY_RESET, id));
    r = do_step(w, id, 901, 0, 10, NULL, NULL);
    assert_ok(r);
    done(r);
}

static void test_configure_and_inputs(void **state)
{
    world *w = *state;
    uint32_t id = create(w, (create_args){0});
    Lugre__V1__Reply *r = do_configure(w, id, "sigma2", 0.4);
    assert_ok(r);
    assert_int_equal(r->configure->config_version, 2);
    assert_int_equal(r->configure->effective_step, 1);
    done(r);
    r = do_step(w, id, 0, 0, 1, NULL, NULL);
    assert_ok(r);
    assert_int_equal(r->step->config_version, 2);
    done(r);
    Lugre__V1__Reply *keep;
    Lugre__V1__GetReply *g = get(w, id, &keep);
    for (size_t i = 0; i < g->n_params; i++)
        if (strcmp(g->params[i]->name, "sigma2") == 0)
            assert_true(g->params[i]->value == 0.4);
    done(keep);
    r = do_configure(w, id, "vp", 1);
    assert_error(r, E_INVAL, "params.vp");
    done(r);
    r = do_configure(w, id, "nope", 1);
    assert_error(r, E_NOTFOUND, "params.nope");
    done(r);
    r = do_configure(w, id, "sigma0", -5);
    assert_error(r, E_INVAL, "params.sigma0");
    done(r);
    r = do_configure(w, id, NULL, 0);
    assert_error(r, E_INVAL, "params");
    done(r);
    /* SetInputs names the step it takes effect at */
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__SetInputs si = LUGRE__V1__SET_INPUTS__INIT;
    Lugre__V1__Inputs in = LUGRE__V1__INPUTS__INIT;
    in.vp = 0.5, in.u = 0.1;
    si.session_id = id, si.inputs = &in;
    q.body_case = LUGRE__V1__REQUEST__BODY_SET_INPUTS;
    q.set_inputs = &si;
    r = rq(w, &q);
    assert_ok(r);
    assert_int_equal(r->set_inputs->effective_step, 2);
    done(r);
    r = do_step(w, id, 0, 1, 1, NULL, NULL);
    assert_true(r->step->inputs->vp == 0.5 && r->step->inputs->u == 0.1);
    done(r);
    si.inputs = NULL;
    q.request_id = 0;
    r = rq(w, &q);
    assert_error(r, E_INVAL, "inputs");
    done(r);
    /* vp alone keeps u, and u alone then keeps that vp though no step has taken it yet */
    Lugre__V1__DoubleValue vp = LUGRE__V1__DOUBLE_VALUE__INIT, u = LUGRE__V1__DOUBLE_VALUE__INIT;
    vp.value = 0.25, u.value = -0.2;
    si.vp = &vp;
    r = rq(w, &q);
    assert_ok(r);
    done(r);
    si.vp = NULL, si.u = &u;
    r = rq(w, &q);
    assert_ok(r);
    done(r);
    r = do_step(w, id, 0, 2, 1, NULL, NULL);
    assert_true(r->step->inputs->vp == 0.25 && r->step->inputs->u == -0.2);
    done(r);
    /* a bad value names the field as given; both forms at once are refused */
    vp.value = NAN;
    si.u = NULL, si.vp = &vp;
    r = rq(w, &q);
    assert_error(r, E_INVAL, "vp");
    done(r);
    vp.value = 0.3, si.inputs = &in;
    r = rq(w, &q);
    assert_error(r, E_INVAL, "inputs");
    done(r);
    r = do_step(w, id, 0, 3, 1, NULL, NULL);
    assert_true(r->step->inputs->vp == 0.25 && r->step->inputs->u == -0.2);
    done(r);
}

static void test_run_through_the_timer(void **state)
{
    world *w = *state;
    uint32_t id = create(w, (create_args){.stream = 1, .batch = 50});
    Lugre__V1__Reply *r = do_run(w, id, 3.0, 0);
    assert_ok(r);
    assert_int_equal(r->run->target_step, 300);
    done(r);
    Lugre__V1__Reply *keep;
    assert_true(get(w, id, &keep)->info->running);
    done(keep);
    r = do_step(w, id, 0, 0, 1, NULL, NULL);
    assert_error(r, E_PRECOND, "session_id");
    done(r);
    for (int i = 0; i < 1000 && lugri_registry_active_count(w->svc->reg); i++)
        lugri_service_tick(w->svc, 0.5, 0);
    Lugre__V1__GetReply *g = get(w, id, &keep);
    assert_int_equal(g->info->step_index, 300);
    assert_false(g->info->running);
    assert_int_equal(g->counters->samples_published, 300);
    assert_int_equal(g->counters->next_seq, 300);
    done(keep);
    assert_true(w->published >= 6);
    /* a time behind the session, and a stop when nothing runs */
    r = do_run(w, id, 1.0, 0);
    assert_error(r, E_PRECOND, "until");
    done(r);
    r = do_run(w, id, 0, 1);
    assert_ok(r);
    assert_int_equal(r->run->target_step, 300);
    done(r);
    r = do_run(w, id, 1e300, 0);
    assert_error(r, E_INVAL, "until");
    done(r);
}

static void test_realtime(void **state)
{
    world *w = *state;
    /* 100 simulated seconds per wall second at dt 0.01: 10 steps per wall millisecond */
    double t_before = lugri_mono_ms();
    uint32_t id = create(w, (create_args){.realtime = 1, .factor = 100});
    double t0 = lugri_mono_ms();
    while (lugri_mono_ms() - t0 < 50) {
        int wait = lugri_service_tick(w->svc, 5, 100);
        assert_true(wait >= 0 && wait <= 100);
        sleep_ms(1);
    }
    /* it catches up with a reference time (the steps due then, less one) however slowly this
     * machine runs, and is never ahead of the clock on the way */
    double t_ref = lugri_mono_ms();
    uint64_t want = (uint64_t)floor((t_ref - t0) * 10) - 1;
    Lugre__V1__Reply *keep;
    uint64_t k;
    for (;;) {
        k = get(w, id, &keep)->info->step_index;
        assert_true(keep->get->info->running);
        assert_int_equal(keep->get->info->mode, LUGRE__V1__MODE__REALTIME);
        done(keep);
        double t_after = lugri_mono_ms();
        if ((double)k > (t_after - t_before) * 10 + 1) {
            print_error("step %llu after %.1f ms: ahead of the clock\n", (unsigned long long)k,
                        t_after - t_before);
            fail();
        }
        if (k >= want || t_after - t_ref > 10000)
            break;
        int wait = lugri_service_tick(w->svc, 5, 100);
        assert_true(wait >= 0 && wait <= 100);
    }
    if (k < want) {
        print_error("step %llu, not %llu, 10 s after the reference time\n", (unsigned long long)k,
                    (unsigned long long)want);
        fail();
    }
    /* and its clock runs at 10 steps per ms: step k + 1 is due 0.1 ms * (k + 1) after the
     * session's start, which lay between t_before and t0 */
    double due = (double)lugri_service_next_deadline_ns(w->svc) / 1e6, per = 0.1 * (double)(k + 1);
    if (!(due >= t_before + per - 0.01 && due <= t0 + per + 0.01)) {
        print_error("step %llu due %.3f ms after the start, not %.3f\n", (unsigned long long)k + 1,
                    due - t_before, per);
        fail();
    }
    /* paused: it stops advancing and takes Steps */
    done(do_run(w, id, 0, 1));
    uint64_t p = get(w, id, &keep)->info->step_index;
    done(keep);
    sleep_ms(20);
    lugri_service_tick(w->svc, 5, 100);
    assert_int_equal(get(w, id, &keep)->info->step_index, p);
    done(keep);
    Lugre__V1__Reply *r = do_step(w, id, 0, p, 2, NULL, NULL);
    assert_ok(r);
    done(r);
    /* resumed up to a time, it stops there */
    r = do_run(w, id, (double)(p + 2) * 0.01 + 0.5, 0);
    assert_ok(r);
    uint64_t target = r->run->target_step;
    assert_true(target >= p + 2 + 50 && target <= p + 2 + 51); /* ceil(until / dt) */
    done(r);
    t0 = lugri_mono_ms();
    while (lugri_registry_active_count(w->svc->reg) && lugri_mono_ms() - t0 < 2000) {
        lugri_service_tick(w->svc, 5, 100);
        sleep_ms(1);
    }
    assert_int_equal(get(w, id, &keep)->info->step_index, target);
    done(keep);
}

static void tweak_quota(lugre_server_config *c)
{
    c->max_sessions = 3;
    c->max_sessions_per_client = 2;
}

static int setup_quota(void **state)
{
    return setup_with(state, tweak_quota);
}

static void test_quotas(void **state)
{
    world *w = *state;
    assert_true(create(w, (create_args){.client = "alice"}) > 0);
    assert_true(create(w, (create_args){.client = "alice"}) > 0);
    Lugre__V1__Reply *r = do_create(w, (create_args){.client = "alice"});
    assert_error(r, E_EXHAUSTED, NULL);
    done(r);
    uint32_t b = create(w, (create_args){.client = "bob"});
    r = do_create(w, (create_args){.client = "carol"});
    assert_error(r, E_EXHAUSTED, NULL);
    assert_non_null(strstr(r->error->message, "max_sessions"));
    done(r);
    done(do_ref(w, LUGRE__V1__REQUEST__BODY_DESTROY, b));
    assert_true(create(w, (create_args){.client = "carol"}) > b);
}

static void test_idle_expiry(void **state)
{
    world *w = *state;
    uint32_t a = create(w, (create_args){.idle = 5}), b = create(w, (create_args){0});
    lugri_session *s = lugri_registry_get(w->svc->reg, a);
    s->last_used_ms -= 6000; /* as if unused for 6 s */
    w->svc->last_expire_mono_ms -= 2000;
    lugri_service_tick(w->svc, 1, 0);
    assert_null(lugri_registry_get(w->svc->reg, a));
    assert_non_null(lugri_registry_get(w->svc->reg, b));
    assert_int_equal(w->svc->stats.sessions_expired, 1);
    Lugre__V1__Reply *r = do_ref(w, LUGRE__V1__REQUEST__BODY_GET, a);
    assert_error(r, E_NOTFOUND, "session_id");
    done(r);
}

static void test_snapshot_restore(void **state)
{
    world *w = *state;
    uint32_t id = create(w, (create_args){.stream = 1, .batch = 8});
    done(do_step(w, id, 0, 0, 40, NULL, NULL));
    Lugre__V1__Reply *snap = do_ref(w, LUGRE__V1__REQUEST__BODY_SNAPSHOT, id);
    assert_ok(snap);
    assert_int_equal(snap->snapshot->format_version, 2);
    done(do_step(w, id, 0, 40, 10, NULL, NULL));
    /* in place: back to step 40 */
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Restore rs = LUGRE__V1__RESTORE__INIT;
    rs.snapshot = snap->snapshot->snapshot;
    rs.session_id = id;
    q.body_case = LUGRE__V1__REQUEST__BODY_RESTORE;
    q.restore = &rs;
    Lugre__V1__Reply *r = rq(w, &q);
    assert_ok(r);
    assert_int_equal(r->restore->info->id, id);
    assert_int_equal(r->restore->info->step_index, 40);
    done(r);
    /* the trace sequence of the session goes on from 50 */
    Lugre__V1__Reply *keep;
    assert_int_equal(get(w, id, &keep)->counters->next_seq, 50);
    done(keep);
    /* a fork keeps the stream settings */
    rs.session_id = 0;
    q.request_id = 0;
    r = rq(w, &q);
    assert_ok(r);
    uint32_t fork = r->restore->info->id;
    done(r);
    lugri_session *fs = lugri_registry_get(w->svc->reg, fork);
    assert_non_null(fs->stream);
    assert_int_equal(fs->batch, 8);
    /* garbage and an empty blob */
    uint8_t junk[64] = {1, 2, 3};
    rs.snapshot.data = junk;
    rs.snapshot.len = sizeof junk;
    q.request_id = 0;
    r = rq(w, &q);
    assert_error(r, E_INVAL, "snapshot");
    done(r);
    rs.snapshot.len = 0;
    q.request_id = 0;
    r = rq(w, &q);
    assert_error(r, E_INVAL, "snapshot");
    done(r);
    rs.snapshot = snap->snapshot->snapshot;
    rs.session_id = 99999;
    q.request_id = 0;
    r = rq(w, &q);
    assert_error(r, E_NOTFOUND, "session_id");
    done(r);
    done(snap);
}

static void test_read_trace(void **state)
{
    world *w = *state;
    uint32_t plain = create(w, (create_args){0});
    uint32_t ringed = create(w, (create_args){.ring = 100});
    done(do_step(w, ringed, 0, 0, 150, NULL, NULL));
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__ReadTrace rt = LUGRE__V1__READ_TRACE__INIT;
    q.body_case = LUGRE__V1__REQUEST__BODY_READ_TRACE;
    q.read_trace = &rt;
    rt.session_id = plain;
    Lugre__V1__Reply *r = rq(w, &q);
    assert_error(r, E_PRECOND, "session_id");
    done(r);
    rt.session_id = ringed;
    rt.from_seq = 0;
    q.request_id = 0;
    r = rq(w, &q);
    assert_ok(r);
    assert_int_equal(r->read_trace->oldest_seq, 50);
    assert_int_equal(r->read_trace->next_seq, 150);
    assert_int_equal(r->read_trace->batch->lost, 50);
    assert_int_equal(r->read_trace->batch->first_seq, 50);
    assert_int_equal(r->read_trace->batch->n_t, 100);
    assert_int_equal(r->read_trace->batch->step_index, 150);
    done(r);
    rt.from_seq = 151;
    q.request_id = 0;
    r = rq(w, &q);
    assert_error(r, E_INVAL, "from_seq");
    done(r);
    /* the stream-less ring did not publish */
    assert_int_equal(w->published, 0);
}

static void test_linearize(void **state)
{
    world *w = *state;
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Linearize li = LUGRE__V1__LINEARIZE__INIT;
    q.body_case = LUGRE__V1__REQUEST__BODY_LINEARIZE;
    q.linearize = &li;
    Lugre__V1__Reply *r = rq(w, &q); /* paper-fig4 at the origin */
    assert_ok(r);
    Lugre__V1__LinearizeReply *l = r->linearize;
    assert_int_equal(l->n_jacobian, 16);
    /* eigenvalues sorted by real part, descending, and the charpoly from s^3 down */
    for (int i = 1; i < 4; i++)
        assert_true(l->eigenvalues[i - 1]->re >= l->eigenvalues[i]->re);
    assert_true(l->characteristic_polynomial[0] == 1.0);
    double c[4];
    lugre_params p;
    lugre_model m;
    lugre_model_default(&m);
    p = m.p;
    lugre_charpoly_origin(&p, c);
    for (int i = 0; i < 4; i++)
        assert_true(l->characteristic_polynomial[i] == c[i]);
    done(r);
    uint32_t id = create(w, (create_args){0});
    li.session_id = id;
    li.preset = (char *)"paper-k-8";
    q.request_id = 0;
    r = rq(w, &q);
    assert_error(r, E_INVAL, "preset");
    done(r);
    li.preset = (char *)"";
    li.at_state = 1;
    q.request_id = 0;
    r = rq(w, &q);
    assert_error(r, E_INVAL, "state");
    done(r);
    Lugre__V1__State st = LUGRE__V1__STATE__INIT;
    st.v = INFINITY;
    li.state = &st;
    q.request_id = 0;
    r = rq(w, &q);
    assert_error(r, E_INVAL, "state.v");
    done(r);
    st.v = 0.3;
    q.request_id = 0;
    r = rq(w, &q);
    assert_ok(r);
    assert_true(r->linearize->state->v == 0.3);
    done(r);
}

static void tweak_fuzz(lugre_server_config *c)
{
    c->max_sessions = 200;
    c->max_sessions_per_client = 200;
    c->max_steps_per_request = 200;
    c->max_ring_capacity = 4096;
    c->default_ring_capacity = 1024;
    c->max_samples_per_batch = 512;
    c->default_batch_samples = 64;
}

static int setup_fuzz(void **state)
{
    return setup_with(state, tweak_fuzz);
}

/* Random bytes and mutated valid requests: every one gets a reply that parses, and nothing
 * crashes or leaks (run under the sanitize preset). */
/* The fuzz seeds: one valid request of several kinds on session id (snap: its Snapshot). */
static void s_fuzz_seeds(uint32_t id, const Lugre__V1__Reply *snap, uint8_t **seeds,
                         size_t *seed_len)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Step st = LUGRE__V1__STEP__INIT;
    st.session_id = id, st.expected_step = 20, st.count = 3, st.set_inputs = 1;
    Lugre__V1__Inputs in = LUGRE__V1__INPUTS__INIT;
    in.vp = 1;
    st.inputs = &in;
    q.request_id = 1, q.body_case = LUGRE__V1__REQUEST__BODY_STEP, q.step = &st;
    lugri_codec_pack(&q.base, &seeds[0], &seed_len[0]);
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    Lugre__V1__Param p = LUGRE__V1__PARAM__INIT, *pp = &p;
    p.name = (char *)"sigma2", p.value = 0.3;
    c.params = &pp, c.n_params = 1, c.label = (char *)"fz", c.ring_capacity = 100;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE, q.create = &c;
    lugri_codec_pack(&q.base, &seeds[1], &seed_len[1]);
    Lugre__V1__Restore r = LUGRE__V1__RESTORE__INIT;
    r.snapshot = snap->snapshot->snapshot;
    q.body_case = LUGRE__V1__REQUEST__BODY_RESTORE, q.restore = &r;
    lugri_codec_pack(&q.base, &seeds[2], &seed_len[2]);
    Lugre__V1__ReadTrace rt = LUGRE__V1__READ_TRACE__INIT;
    rt.session_id = id, rt.max_samples = 10;
    q.body_case = LUGRE__V1__REQUEST__BODY_READ_TRACE, q.read_trace = &rt;
    lugri_codec_pack(&q.base, &seeds[3], &seed_len[3]);
    Lugre__V1__Configure cf = LUGRE__V1__CONFIGURE__INIT;
    cf.session_id = id, cf.params = &pp, cf.n_params = 1;
    q.body_case = LUGRE__V1__REQUEST__BODY_CONFIGURE, q.configure = &cf;
    lugri_codec_pack(&q.base, &seeds[4], &seed_len[4]);
    Lugre__V1__Linearize li = LUGRE__V1__LINEARIZE__INIT;
    li.params = &pp, li.n_params = 1;
    q.body_case = LUGRE__V1__REQUEST__BODY_LINEARIZE, q.linearize = &li;
    lugri_codec_pack(&q.base, &seeds[5], &seed_len[5]);
}

/* The next input (xorshift state *x): a quarter pure noise, else a seed with a few bytes
 * changed, cut or grown; its length. */
static size_t s_fuzz_input(uint64_t *x, int iter, uint8_t *const *seeds, const size_t *seed_len,
                           uint8_t *buf, size_t cap)
{
    *x ^= *x << 13, *x ^= *x >> 7, *x ^= *x << 17;
    size_t len;
    if (iter % 4 == 0) { /* pure noise */
        len = (size_t)(*x % 64);
        for (size_t i = 0; i < len; i++) {
            *x ^= *x << 13, *x ^= *x >> 7, *x ^= *x << 17;
            buf[i] = (uint8_t)*x;
        }
        return len;
    }
    int k = (int)((*x >> 8) % 6);
    len = seed_len[k];
    memcpy(buf, seeds[k], len);
    int muts = 1 + (int)((*x >> 16) % 4);
    for (int m = 0; m < muts; m++) {
        *x ^= *x << 13, *x ^= *x >> 7, *x ^= *x << 17;
        size_t at = (size_t)(*x % (len ? len : 1));
        switch ((*x >> 32) % 4) {
        case 0:
            buf[at] = (uint8_t)(*x >> 40);
            break;
        case 1:
            buf[at] ^= (uint8_t)(1u << ((*x >> 40) % 8));
            break;
        case 2:
            len = at;
            break;
        default:
            if (len + 8 < cap) {
                memset(buf + len, (int)(*x >> 48), 8);
                len += 8;
            }
        }
    }
    return len;
}

static void test_fuzz(void **state)
{
    world *w = *state;
    uint32_t id = create(w, (create_args){.stream = 1, .batch = 16});
    done(do_step(w, id, 0, 0, 20, NULL, NULL));
    Lugre__V1__Reply *snap = do_ref(w, LUGRE__V1__REQUEST__BODY_SNAPSHOT, id);
    assert_ok(snap);
    uint8_t *seeds[6];
    size_t seed_len[6];
    s_fuzz_seeds(id, snap, seeds, seed_len);
    uint64_t x = 0x2545F4914F6CDD1Dull;
    uint8_t buf[4096];
    for (int iter = 0; iter < 20000; iter++) {
        size_t len = s_fuzz_input(&x, iter, seeds, seed_len, buf, sizeof buf);
        uint8_t *out = NULL;
        size_t n = 0;
        assert_int_equal(lugri_dispatch(w->svc, buf, len, "fuzz", &out, &n), LUGRE_OK);
        Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, n, out);
        assert_non_null(r);
        /* an error reply always has a code and no body */
        if (r->error && r->error->code)
            assert_int_equal(r->body_case, LUGRE__V1__REPLY__BODY__NOT_SET);
        done(r);
        free(out);
        if (iter % 64 == 0)
            lugri_service_tick(w->svc, 0.2, 0); /* let mutated Runs advance a little */
    }
    for (int k = 0; k < 6; k++)
        free(seeds[k]);
    done(snap);
    /* the daemon still works */
    assert_true(create(w, (create_args){0}) > 0 || lugri_registry_count(w->svc->reg) == 200);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table),
        cmocka_unit_test_setup_teardown(test_common_validation, setup, teardown),
        cmocka_unit_test_setup_teardown(test_hello_and_stats, setup, teardown),
        cmocka_unit_test_setup_teardown(test_create_get_list_destroy, setup, teardown),
        cmocka_unit_test_setup_teardown(test_exactly_once, setup, teardown),
        cmocka_unit_test_setup_teardown(test_retries_with_client_id, setup, teardown),
        cmocka_unit_test_setup_teardown(test_solver_failure_mid_batch, setup, teardown),
        cmocka_unit_test_setup_teardown(test_configure_and_inputs, setup, teardown),
        cmocka_unit_test_setup_teardown(test_run_through_the_timer, setup, teardown),
        cmocka_unit_test_setup_teardown(test_realtime, setup, teardown),
        cmocka_unit_test_setup_teardown(test_idle_expiry, setup, teardown),
        cmocka_unit_test_setup_teardown(test_snapshot_restore, setup, teardown),
        cmocka_unit_test_setup_teardown(test_read_trace, setup, teardown),
        cmocka_unit_test_setup_teardown(test_linearize, setup, teardown),
        cmocka_unit_test_setup_teardown(test_quotas, setup_quota, teardown),
        cmocka_unit_test_setup_teardown(test_fuzz, setup_fuzz, teardown),
    };
    return cmocka_run_group_tests_name("dispatch", tests, NULL, NULL);
}
