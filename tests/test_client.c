/* test_client.c: the client library against a fake lugred (a ROUTER peer on a thread):
 * request ids, Lazy Pirate retries with the same id, exactly-once Step over a dropped reply,
 * the timeout after N retries, the fast first call (first_timeout_ms, first_retries), server
 * errors mapped with message and field, replies that do not decode or do not answer, and the
 * conversions of the typed calls. */
#include <math.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>
#include <zmq.h>

#include "support/clock.h"
#include "support/fake_peer.h"
#include "lugre/client.h"

#define MAX_SEEN 256

typedef struct peer_state {
    pthread_mutex_t mu;
    /* every request received, retries included */
    uint64_t ids[MAX_SEEN];
    uint64_t client_ids[MAX_SEEN];
    int cases[MAX_SEEN];
    int n;
    /* behaviour */
    int drop_next; /* drop this many replies (after doing the work) */
    int drop_all;
    int wrong_id_next; /* reply once with another request id */
    int garbage_next;  /* reply once with bytes that do not decode */
    int mismatch_next; /* reply once with a body of another request */
    int err_code;      /* reply with this error (when != 0) */
    int delay_ms;      /* hold every reply this long (the peer's thread sleeps) */
    char err_msg[128];
    char err_field[64];
    uint64_t err_step;
    /* exactly-once Step, as the daemon does it */
    uint64_t step_index;
    int applied;
    int has_last;
    uint64_t last_id, last_expected;
    /* what Configure / Create carried */
    char param_name[32], param_text[32];
    double param_value;
    size_t n_params;
    /* storage of the replies */
    Lugre__V1__HelloReply hello;
    Lugre__V1__Limits limits;
    Lugre__V1__SessionReply sr;
    Lugre__V1__SessionInfo info;
    Lugre__V1__StepReply step;
    Lugre__V1__State state;
    Lugre__V1__Metrics metrics;
    Lugre__V1__Error error;
    Lugre__V1__GetReply get;
    Lugre__V1__Param params[2];
    Lugre__V1__Param *pparams[2];
    Lugre__V1__Counters counters;
    Lugre__V1__ConfigureReply conf;
    Lugre__V1__StatsReply stats;
    Lugre__V1__LinearizeReply lin;
    double jac[16];
    Lugre__V1__Complex ev[4];
    Lugre__V1__Complex *pev[4];
    double cp[4];
    Lugre__V1__ReadTraceReply rt;
    Lugre__V1__TraceBatch tb;
    double cols[8][5];
} peer_state;

typedef struct fixture {
    void *ctx;
    char ep[64];
    fake_peer *peer;
    peer_state st;
    lugre_client *c;
} fixture;

static void s_record(peer_state *st, const Lugre__V1__Request *req)
{
    if (st->n < MAX_SEEN) {
        st->ids[st->n] = req->request_id;
        st->client_ids[st->n] = req->client_id;
        st->cases[st->n] = (int)req->body_case;
        st->n++;
    }
}

static void s_fill_step(peer_state *st, Lugre__V1__Reply *rep)
{
    lugre__v1__step_reply__init(&st->step);
    lugre__v1__state__init(&st->state);
    lugre__v1__metrics__init(&st->metrics);
    st->state.x = (double)st->step_index;
    st->state.v = 0.5;
    st->metrics.cycles = 3;
    st->metrics.period = NAN;
    st->step.step_index = st->step_index;
    st->step.t = 0.01 * (double)st->step_index;
    st->step.state = &st->state;
    st->step.metrics = &st->metrics;
    rep->body_case = LUGRE__V1__REPLY__BODY_STEP;
    rep->step = &st->step;
}

static void s_do_step(peer_state *st, const Lugre__V1__Request *req, Lugre__V1__Reply *rep)
{
    const Lugre__V1__Step *s = req->step;
    if (st->has_last && req->request_id == st->last_id && s->expected_step == st->last_expected) {
        s_fill_step(st, rep); /* the same reply again, no second step */
        return;
    }
    if (s->expected_step != st->step_index) {
        lugre__v1__error__init(&st->error);
        st->error.code = LUGRE__V1__ERROR_CODE__FAILED_PRECONDITION;
        st->error.message = "session is at another step";
        st->error.field = "expected_step";
        st->error.current_step = st->step_index;
        rep->error = &st->error;
        return;
    }
    st->step_index += s->count;
    st->applied++;
    st->has_last = 1;
    st->last_id = req->request_id;
    st->last_expected = s->expected_step;
    s_fill_step(st, rep);
}

static void s_do_hello(peer_state *st, Lugre__V1__Reply *rep)
{
    lugre__v1__hello_reply__init(&st->hello);
    lugre__v1__limits__init(&st->limits);
    st->limits.max_steps_per_request = 1000;
    st->limits.max_samples_per_batch = 64;
    st->hello.major = 1;
    st->hello.server = "fake 0";
    st->hello.stream_endpoint = "tcp://*:5556";
    st->hello.limits = &st->limits;
    rep->body_case = LUGRE__V1__REPLY__BODY_HELLO;
    rep->hello = &st->hello;
}

/* The first of the params a Create or Configure carried, kept for the test to check. */
static void s_keep_param(peer_state *st, size_t n, Lugre__V1__Param *const *params)
{
    st->n_params = n;
    if (n > 0) {
        snprintf(st->param_name, sizeof st->param_name, "%s", params[0]->name);
        snprintf(st->param_text, sizeof st->param_text, "%s", params[0]->text);
        st->param_value = params[0]->value;
    }
}

static void s_do_create(peer_state *st, const Lugre__V1__Request *req, Lugre__V1__Reply *rep)
{
    s_keep_param(st, req->create->n_params, req->create->params);
    lugre__v1__session_reply__init(&st->sr);
    lugre__v1__session_info__init(&st->info);
    st->info.id = 7;
    st->info.label = req->create->label;
    st->info.label = "lbl";
    st->info.dt = 0.01;
    st->sr.info = &st->info;
    rep->body_case = LUGRE__V1__REPLY__BODY_CREATE;
    rep->create = &st->sr;
}

static void s_do_get(peer_state *st, const Lugre__V1__Request *req, Lugre__V1__Reply *rep)
{
    lugre__v1__get_reply__init(&st->get);
    lugre__v1__session_info__init(&st->info);
    lugre__v1__counters__init(&st->counters);
    lugre__v1__param__init(&st->params[0]);
    lugre__v1__param__init(&st->params[1]);
    st->params[0].name = "sigma2";
    st->params[0].value = 0.25;
    st->params[1].name = "law";
    st->params[1].text = "dahl";
    st->pparams[0] = &st->params[0];
    st->pparams[1] = &st->params[1];
    st->info.id = req->get->session_id;
    st->info.step_index = st->step_index;
    st->counters.next_seq = 42;
    st->get.info = &st->info;
    st->get.n_params = 2;
    st->get.params = st->pparams;
    st->get.counters = &st->counters;
    rep->body_case = LUGRE__V1__REPLY__BODY_GET;
    rep->get = &st->get;
}

static void s_do_configure(peer_state *st, const Lugre__V1__Request *req, Lugre__V1__Reply *rep)
{
    s_keep_param(st, req->configure->n_params, req->configure->params);
    lugre__v1__configure_reply__init(&st->conf);
    st->conf.config_version = 2;
    st->conf.effective_step = st->step_index;
    rep->body_case = LUGRE__V1__REPLY__BODY_CONFIGURE;
    rep->configure = &st->conf;
}

static void s_do_stats(peer_state *st, Lugre__V1__Reply *rep)
{
    lugre__v1__stats_reply__init(&st->stats);
    st->stats.sessions = 1;
    st->stats.steps = st->step_index;
    rep->body_case = LUGRE__V1__REPLY__BODY_STATS;
    rep->stats = &st->stats;
}

static void s_do_linearize(peer_state *st, Lugre__V1__Reply *rep)
{
    lugre__v1__linearize_reply__init(&st->lin);
    for (int i = 0; i < 16; i++)
        st->jac[i] = i;
    for (int i = 0; i < 4; i++) {
        lugre__v1__complex__init(&st->ev[i]);
        st->ev[i].re = -i;
        st->ev[i].im = i == 2 ? 1.5 : 0;
        st->pev[i] = &st->ev[i];
        st->cp[i] = 1 + i;
    }
    st->lin.n_jacobian = 16;
    st->lin.jacobian = st->jac;
    st->lin.n_eigenvalues = 4;
    st->lin.eigenvalues = st->pev;
    st->lin.n_characteristic_polynomial = 4;
    st->lin.characteristic_polynomial = st->cp;
    st->lin.critical_damping = 2.8;
    rep->body_case = LUGRE__V1__REPLY__BODY_LINEARIZE;
    rep->linearize = &st->lin;
}

/* At most five samples from from_seq; column c of sample i is 100 c + its seq. */
static void s_do_read_trace(peer_state *st, const Lugre__V1__Request *req, Lugre__V1__Reply *rep)
{
    lugre__v1__read_trace_reply__init(&st->rt);
    lugre__v1__trace_batch__init(&st->tb);
    size_t n = req->read_trace->max_samples < 5 ? req->read_trace->max_samples : 5;
    for (int c = 0; c < 8; c++)
        for (size_t i = 0; i < n; i++)
            st->cols[c][i] = 100.0 * c + (double)(req->read_trace->from_seq + i);
    st->tb.first_seq = req->read_trace->from_seq;
    FAKE_BATCH_COLUMNS(&st->tb, st->cols, n);
    st->rt.batch = &st->tb;
    st->rt.next_seq = req->read_trace->from_seq + n;
    rep->body_case = LUGRE__V1__REPLY__BODY_READ_TRACE;
    rep->read_trace = &st->rt;
}

/* The reply a well-behaved peer would give (an error for what it does not fake). */
static void s_answer(peer_state *st, const Lugre__V1__Request *req, Lugre__V1__Reply *rep)
{
    switch (req->body_case) {
    case LUGRE__V1__REQUEST__BODY_HELLO:
        s_do_hello(st, rep);
        break;
    case LUGRE__V1__REQUEST__BODY_CREATE:
        s_do_create(st, req, rep);
        break;
    case LUGRE__V1__REQUEST__BODY_GET:
        s_do_get(st, req, rep);
        break;
    case LUGRE__V1__REQUEST__BODY_CONFIGURE:
        s_do_configure(st, req, rep);
        break;
    case LUGRE__V1__REQUEST__BODY_STEP:
        s_do_step(st, req, rep);
        break;
    case LUGRE__V1__REQUEST__BODY_STATS:
        s_do_stats(st, rep);
        break;
    case LUGRE__V1__REQUEST__BODY_LINEARIZE:
        s_do_linearize(st, rep);
        break;
    case LUGRE__V1__REQUEST__BODY_READ_TRACE:
        s_do_read_trace(st, req, rep);
        break;
    default:
        lugre__v1__error__init(&st->error);
        st->error.code = LUGRE__V1__ERROR_CODE__UNIMPLEMENTED;
        st->error.message = "fake peer: not implemented";
        rep->error = &st->error;
        break;
    }
    if (st->mismatch_next) {
        st->mismatch_next = 0;
        lugre__v1__hello_reply__init(&st->hello);
        st->hello.major = 1;
        rep->body_case = LUGRE__V1__REPLY__BODY_HELLO;
        rep->hello = &st->hello;
    }
}

/* What the test asked the peer to do wrong with the next reply (or all of them). */
static fake_action s_misbehave(peer_state *st, Lugre__V1__Reply *rep, fake_raw *raw)
{
    if (st->drop_all)
        return FAKE_DROP;
    if (st->drop_next > 0) {
        st->drop_next--;
        return FAKE_DROP;
    }
    if (st->wrong_id_next) {
        st->wrong_id_next = 0;
        rep->request_id += 1000;
    } else if (st->garbage_next) {
        st->garbage_next = 0;
        static const unsigned char junk[] = {0xff, 0xff, 0xff, 0xff, 0x0f, 0x08};
        raw->data = junk;
        raw->len = sizeof junk;
        return FAKE_RAW;
    }
    return FAKE_REPLY;
}

static fake_action s_handle(void *arg, const Lugre__V1__Request *req, Lugre__V1__Reply *rep,
                            fake_raw *raw)
{
    peer_state *st = arg;
    pthread_mutex_lock(&st->mu);
    int delay_ms = st->delay_ms;
    pthread_mutex_unlock(&st->mu);
    if (delay_ms > 0)
        sleep_s(delay_ms / 1000.0);
    pthread_mutex_lock(&st->mu);
    s_record(st, req);
    if (st->err_code) {
        lugre__v1__error__init(&st->error);
        st->error.code = (Lugre__V1__ErrorCode)st->err_code;
        st->error.message = st->err_msg;
        st->error.field = st->err_field;
        st->error.current_step = st->err_step;
        rep->error = &st->error;
    } else {
        s_answer(st, req, rep);
    }
    fake_action a = s_misbehave(st, rep, raw);
    pthread_mutex_unlock(&st->mu);
    return a;
}

/* A client of the fixture's peer with these timeouts. */
static lugre_client *s_client(fixture *f, int timeout_ms, int retries, int first_timeout_ms,
                              int first_retries)
{
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.timeout_ms = timeout_ms;
    o.retries = retries;
    o.first_timeout_ms = first_timeout_ms;
    o.first_retries = first_retries;
    o.zmq_ctx = f->ctx;
    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, f->ep, &o), LUGRE_OK);
    return c;
}

static int s_setup_opts(void **state, int timeout_ms, int retries, int first_timeout_ms,
                        int first_retries)
{
    static unsigned counter;
    fixture *f = calloc(1, sizeof *f);
    if (!f)
        return -1;
    pthread_mutex_init(&f->st.mu, NULL);
    f->ctx = zmq_ctx_new();
    snprintf(f->ep, sizeof f->ep, "inproc://fake-%u", counter++);
    if (fake_peer_start(&f->peer, f->ctx, f->ep, s_handle, &f->st) != 0)
        return -1;
    f->c = s_client(f, timeout_ms, retries, first_timeout_ms, first_retries);
    *state = f;
    return 0;
}

static int s_setup(void **state)
{
    return s_setup_opts(state, 1000, 3, 0, 0);
}

static int s_teardown(void **state)
{
    fixture *f = *state;
    lugre_client_destroy(&f->c);
    assert_null(f->c);
    fake_peer_stop(&f->peer);
    zmq_ctx_term(f->ctx);
    pthread_mutex_destroy(&f->st.mu);
    free(f);
    return 0;
}

static int s_seen(fixture *f, uint64_t *ids, int max)
{
    pthread_mutex_lock(&f->st.mu);
    int n = f->st.n < max ? f->st.n : max;
    memcpy(ids, f->st.ids, (size_t)n * sizeof *ids);
    pthread_mutex_unlock(&f->st.mu);
    return n;
}

/* The requests the peer got once it got at least want: after a call that gave up, the peer's
 * thread (it polls every 10 ms) may not have read the last attempt yet. Waits up to 10 s, then
 * 50 ms more so that an attempt too many would show too. */
static int s_seen_at_least(fixture *f, uint64_t *ids, int max, int want)
{
    double end = now_s() + 10.0;
    while (s_seen(f, ids, max) < want && now_s() < end)
        sleep_ms(5);
    sleep_ms(50);
    return s_seen(f, ids, max);
}

/* ---- tests ------------------------------------------------------------------------------ */

static void test_request_ids_count_up(void **state)
{
    fixture *f = *state;
    assert_int_equal(lugre_client_next_request_id(f->c), 1);
    lugre_hello_info h;
    assert_int_equal(lugre_client_hello(f->c, &h), LUGRE_OK);
    assert_string_equal(h.server, "fake 0");
    assert_int_equal(h.limits.max_steps_per_request, 1000);
    assert_non_null(lugre_client_limits(f->c));
    lugre_stats s;
    assert_int_equal(lugre_client_stats(f->c, &s), LUGRE_OK);
    lugre_session_info info;
    assert_int_equal(lugre_client_create(f->c, NULL, &info), LUGRE_OK);
    assert_int_equal(info.id, 7);
    uint64_t ids[8];
    assert_int_equal(s_seen(f, ids, 8), 3);
    assert_int_equal(ids[0], 1);
    assert_int_equal(ids[1], 2);
    assert_int_equal(ids[2], 3);
    assert_int_equal(lugre_client_next_request_id(f->c), 4);
    lugre_client_counters k;
    lugre_client_counters_get(f->c, &k);
    assert_int_equal(k.requests, 3);
    assert_int_equal(k.retries, 0);
}

static void test_dropped_reply_resends_same_id(void **state)
{
    fixture *f = *state;
    assert_int_equal(lugre_client_hello(f->c, NULL), LUGRE_OK);
    pthread_mutex_lock(&f->st.mu);
    f->st.drop_next = 1;
    pthread_mutex_unlock(&f->st.mu);
    lugre_stats s;
    assert_int_equal(lugre_client_stats(f->c, &s), LUGRE_OK);
    uint64_t ids[8];
    assert_int_equal(s_seen(f, ids, 8), 3);
    assert_int_equal(ids[1], 2);
    assert_int_equal(ids[2], 2); /* the retry carries the same id */
    lugre_client_counters k;
    lugre_client_counters_get(f->c, &k);
    assert_int_equal(k.retries, 1);
    assert_true(k.reconnects >= 1);
    /* and the connection goes on with the next id */
    assert_int_equal(lugre_client_stats(f->c, &s), LUGRE_OK);
    assert_int_equal(s_seen(f, ids, 8), 4);
    assert_int_equal(ids[3], 3);
}

/* Every request, retries included, carries the client's random client_id; another client
 * draws another. */
static void test_client_id_on_every_request(void **state)
{
    fixture *f = *state;
    uint64_t cid = lugre_client_id(f->c);
    assert_int_not_equal(cid, 0);
    assert_int_equal(lugre_client_hello(f->c, NULL), LUGRE_OK);
    pthread_mutex_lock(&f->st.mu);
    f->st.drop_next = 1;
    pthread_mutex_unlock(&f->st.mu);
    lugre_stats s;
    assert_int_equal(lugre_client_stats(f->c, &s), LUGRE_OK); /* sent twice */
    pthread_mutex_lock(&f->st.mu);
    assert_int_equal(f->st.n, 3);
    for (int i = 0; i < f->st.n; i++)
        assert_true(f->st.client_ids[i] == cid);
    pthread_mutex_unlock(&f->st.mu);
    lugre_client *other = NULL;
    assert_int_equal(lugre_client_new(&other, f->ep, NULL), LUGRE_OK);
    assert_int_not_equal(lugre_client_id(other), 0);
    assert_true(lugre_client_id(other) != cid);
    lugre_client_destroy(&other);
}

static void test_retried_step_applies_once(void **state)
{
    fixture *f = *state;
    pthread_mutex_lock(&f->st.mu);
    f->st.drop_next = 2; /* the reply and the first retry's reply are lost */
    pthread_mutex_unlock(&f->st.mu);
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    assert_int_equal(lugre_client_step(f->c, 7, 0, 10, NULL, &r), LUGRE_OK);
    assert_int_equal(r.step_index, 10);
    assert_int_equal(r.metrics.cycles, 3);
    assert_true(isnan(r.metrics.period));
    pthread_mutex_lock(&f->st.mu);
    assert_int_equal(f->st.applied, 1);
    assert_int_equal(f->st.step_index, 10);
    assert_int_equal(f->st.n, 3);
    assert_int_equal(f->st.ids[0], f->st.ids[1]);
    assert_int_equal(f->st.ids[1], f->st.ids[2]);
    pthread_mutex_unlock(&f->st.mu);
    /* the next step goes on from 10 */
    assert_int_equal(lugre_client_step(f->c, 7, 10, 5, NULL, &r), LUGRE_OK);
    assert_int_equal(r.step_index, 15);
    /* a step from the wrong index is refused with the current one */
    assert_int_equal(lugre_client_step(f->c, 7, 3, 5, NULL, &r), LUGRE_ESTATE);
    const lugre_client_error *e = lugre_client_last_error(f->c);
    assert_int_equal(e->code, LUGRE_ESTATE);
    assert_int_equal(e->wire_code, LUGRE__V1__ERROR_CODE__FAILED_PRECONDITION);
    assert_int_equal(e->current_step, 15);
    assert_string_equal(e->field, "expected_step");
}

static void test_timeout_after_retries(void **state)
{
    fixture *f = *state;
    pthread_mutex_lock(&f->st.mu);
    f->st.drop_all = 1;
    pthread_mutex_unlock(&f->st.mu);
    double t0 = now_s();
    assert_int_equal(lugre_client_hello(f->c, NULL), LUGRE_ETIMEOUT);
    double el = now_s() - t0;
    assert_true(el >= 0.5 * 3 * 0.9); /* it waited out three attempts of 500 ms */
    const lugre_client_error *e = lugre_client_last_error(f->c);
    assert_int_equal(e->code, LUGRE_ETIMEOUT);
    assert_int_equal(e->wire_code, 0);
    assert_non_null(strstr(e->message, "no reply"));
    uint64_t ids[8];
    assert_int_equal(s_seen_at_least(f, ids, 8, 3), 3);
    assert_int_equal(ids[0], 1);
    assert_int_equal(ids[1], 1);
    assert_int_equal(ids[2], 1);
    lugre_client_counters k;
    lugre_client_counters_get(f->c, &k);
    assert_int_equal(k.timeouts, 1);
    assert_int_equal(k.attempts, 3);
    /* once the server answers again, so does the client */
    pthread_mutex_lock(&f->st.mu);
    f->st.drop_all = 0;
    pthread_mutex_unlock(&f->st.mu);
    assert_int_equal(lugre_client_hello(f->c, NULL), LUGRE_OK);
}

/* Attempts of 500 ms: long enough that the fake peer, a thread polling every 10 ms, has read
 * each before the client closes its socket (closing drops what the peer has not read), even on
 * a loaded machine. */
static int s_setup_short(void **state)
{
    return s_setup_opts(state, 500, 2, 0, 0);
}

static void s_peer_set(fixture *f, int drop_all, int delay_ms)
{
    pthread_mutex_lock(&f->st.mu);
    f->st.drop_all = drop_all;
    f->st.delay_ms = delay_ms;
    pthread_mutex_unlock(&f->st.mu);
}

static lugre_client_counters s_counters(const lugre_client *c)
{
    lugre_client_counters k;
    lugre_client_counters_get(c, &k);
    return k;
}

/* A patient client (10 s per attempt, 3 resends) whose first call may take 300 ms per attempt
 * and 2 resends (long enough for the peer thread to read each attempt, as s_setup_short). */
static int s_setup_first(void **state)
{
    return s_setup_opts(state, 10000, 3, 300, 2);
}

#define HELD_MS 1200 /* a reply held longer than the first call's three attempts in all */

/* Against a silent peer the first call gives up after its own 3 attempts of 300 ms, long
 * before one attempt of timeout_ms; the call after it waits timeout_ms, so a reply held
 * HELD_MS arrives at its first attempt. */
static void test_first_call_fails_fast(void **state)
{
    fixture *f = *state;
    s_peer_set(f, 1, 0);
    /* (that an attempt waits first_timeout_ms, not timeout_ms, test_first_call_held_reply shows) */
    assert_int_equal(lugre_client_hello(f->c, NULL), LUGRE_ETIMEOUT);
    const lugre_client_error *e = lugre_client_last_error(f->c);
    assert_int_equal(e->code, LUGRE_ETIMEOUT);
    assert_non_null(strstr(e->message, "after 3 attempts of 300 ms"));
    uint64_t ids[8];
    assert_int_equal(s_seen_at_least(f, ids, 8, 3), 3); /* the same request three times */
    assert_int_equal(ids[0], 1);
    assert_int_equal(ids[2], 1);
    lugre_client_counters k = s_counters(f->c);
    assert_int_equal(k.attempts, 3);
    assert_int_equal(k.retries, 2);
    assert_int_equal(k.timeouts, 1);

    s_peer_set(f, 0, HELD_MS);
    lugre_stats st;
    assert_int_equal(lugre_client_stats(f->c, &st), LUGRE_OK);
    k = s_counters(f->c);
    assert_int_equal(k.attempts, 4); /* no resend: the held reply came in time */
    assert_int_equal(k.retries, 2);
    assert_int_equal(k.timeouts, 1);
    /* and every later call keeps that patience */
    assert_int_equal(lugre_client_hello(f->c, NULL), LUGRE_OK);
    assert_int_equal(s_counters(f->c).attempts, 5);
}

/* A reply held longer than first_timeout_ms fails the first call and answers the second. */
static void test_first_call_held_reply(void **state)
{
    fixture *f = *state;
    s_peer_set(f, 0, HELD_MS);
    assert_int_equal(lugre_client_hello(f->c, NULL), LUGRE_ETIMEOUT);
    assert_int_equal(s_counters(f->c).attempts, 3);
    lugre_hello_info h;
    assert_int_equal(lugre_client_hello(f->c, &h), LUGRE_OK);
    assert_string_equal(h.server, "fake 0");
    assert_int_equal(s_counters(f->c).attempts, 4);
}

/* The first call's caps never make it wait longer or resend more than timeout_ms and retries
 * (also as lugre_client_set_timeout() changed them before it); a 0 leaves that value alone. */
static void test_first_call_caps(void **state)
{
    fixture *f = *state;
    s_peer_set(f, 1, 0);
    lugre_client *c = s_client(f, 100, 1, 5000, 3);
    assert_int_equal(lugre_client_hello(c, NULL), LUGRE_ETIMEOUT);
    assert_non_null(strstr(lugre_client_last_error(c)->message, "after 2 attempts of 100 ms"));
    lugre_client_destroy(&c);

    c = s_client(f, 10000, 3, 100, 2);
    assert_int_equal(lugre_client_set_timeout(c, 50, 0), LUGRE_OK);
    assert_int_equal(lugre_client_hello(c, NULL), LUGRE_ETIMEOUT);
    assert_non_null(strstr(lugre_client_last_error(c)->message, "after 1 attempt of 50 ms"));
    lugre_client_destroy(&c);

    c = s_client(f, 10000, 3, 100, 2);
    assert_int_equal(lugre_client_set_timeout(c, 10000, 1), LUGRE_OK);
    assert_int_equal(lugre_client_hello(c, NULL), LUGRE_ETIMEOUT);
    assert_non_null(strstr(lugre_client_last_error(c)->message, "after 2 attempts of 100 ms"));
    lugre_client_destroy(&c);

    c = s_client(f, 100, 2, 0, 1); /* first_retries alone: timeout_ms per attempt */
    assert_int_equal(lugre_client_hello(c, NULL), LUGRE_ETIMEOUT);
    assert_non_null(strstr(lugre_client_last_error(c)->message, "after 2 attempts of 100 ms"));
    lugre_client_destroy(&c);

    c = s_client(f, 100, 2, 50, 0); /* first_timeout_ms alone: retries resends */
    assert_int_equal(lugre_client_hello(c, NULL), LUGRE_ETIMEOUT);
    assert_non_null(strstr(lugre_client_last_error(c)->message, "after 3 attempts of 50 ms"));
    /* the second call is no longer capped */
    assert_int_equal(lugre_client_hello(c, NULL), LUGRE_ETIMEOUT);
    assert_non_null(strstr(lugre_client_last_error(c)->message, "after 3 attempts of 100 ms"));
    lugre_client_destroy(&c);
}

static void test_server_errors_mapped(void **state)
{
    fixture *f = *state;
    static const struct {
        int wire, code;
    } map[] = {
        {LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, LUGRE_EINVAL},
        {LUGRE__V1__ERROR_CODE__NOT_FOUND, LUGRE_ENOTFOUND},
        {LUGRE__V1__ERROR_CODE__FAILED_PRECONDITION, LUGRE_ESTATE},
        {LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED, LUGRE_ELIMIT},
        {LUGRE__V1__ERROR_CODE__PERMISSION_DENIED, LUGRE_EPERM},
        {LUGRE__V1__ERROR_CODE__UNAUTHENTICATED, LUGRE_EAUTH},
        {LUGRE__V1__ERROR_CODE__SOLVER_FAILED, LUGRE_ESOLVER},
        {LUGRE__V1__ERROR_CODE__UNIMPLEMENTED, LUGRE_EUNIMPL},
        {LUGRE__V1__ERROR_CODE__INTERNAL, LUGRE_EINTERNAL},
        {77, LUGRE_EPROTO},
    };
    for (size_t i = 0; i < sizeof map / sizeof map[0]; i++) {
        pthread_mutex_lock(&f->st.mu);
        f->st.err_code = map[i].wire;
        snprintf(f->st.err_msg, sizeof f->st.err_msg, "message %zu", i);
        snprintf(f->st.err_field, sizeof f->st.err_field, "params.m");
        pthread_mutex_unlock(&f->st.mu);
        lugre_session_info info;
        assert_int_equal(lugre_client_create(f->c, NULL, &info), map[i].code);
        const lugre_client_error *e = lugre_client_last_error(f->c);
        char want[32];
        snprintf(want, sizeof want, "message %zu", i);
        assert_int_equal(e->code, map[i].code);
        assert_int_equal(e->wire_code, map[i].wire);
        assert_string_equal(e->message, want);
        assert_string_equal(e->field, "params.m");
        assert_int_equal(lugre_err_from_wire(map[i].wire), map[i].code);
    }
    /* the generic call hands out the reply together with the error */
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Stats st = LUGRE__V1__STATS__INIT;
    req.body_case = LUGRE__V1__REQUEST__BODY_STATS;
    req.stats = &st;
    Lugre__V1__Reply *r = NULL;
    assert_int_equal(lugre_client_call(f->c, &req, &r), LUGRE_EPROTO);
    assert_non_null(r);
    assert_non_null(r->error);
    assert_int_equal(r->error->code, 77);
    lugre_client_reply_free(&r);
    assert_null(r);
    /* no error: a success clears the last error */
    pthread_mutex_lock(&f->st.mu);
    f->st.err_code = 0;
    pthread_mutex_unlock(&f->st.mu);
    assert_int_equal(lugre_client_call(f->c, &req, &r), LUGRE_OK);
    assert_int_equal(r->body_case, LUGRE__V1__REPLY__BODY_STATS);
    assert_int_equal(r->request_id, req.request_id);
    lugre_client_reply_free(&r);
    assert_int_equal(lugre_client_last_error(f->c)->code, LUGRE_OK);
    assert_string_equal(lugre_client_last_error(f->c)->message, "");
}

static void test_bad_replies(void **state)
{
    fixture *f = *state;
    /* a reply with another request id is taken as lost: the retry gets the right one */
    pthread_mutex_lock(&f->st.mu);
    f->st.wrong_id_next = 1;
    pthread_mutex_unlock(&f->st.mu);
    assert_int_equal(lugre_client_hello(f->c, NULL), LUGRE_OK);
    lugre_client_counters k;
    lugre_client_counters_get(f->c, &k);
    assert_int_equal(k.retries, 1);
    /* bytes that do not decode */
    pthread_mutex_lock(&f->st.mu);
    f->st.garbage_next = 1;
    pthread_mutex_unlock(&f->st.mu);
    assert_int_equal(lugre_client_hello(f->c, NULL), LUGRE_EPROTO);
    assert_int_equal(lugre_client_last_error(f->c)->code, LUGRE_EPROTO);
    /* a body that does not answer the request */
    pthread_mutex_lock(&f->st.mu);
    f->st.mismatch_next = 1;
    pthread_mutex_unlock(&f->st.mu);
    lugre_stats s;
    assert_int_equal(lugre_client_stats(f->c, &s), LUGRE_EPROTO);
    /* and the connection still works */
    assert_int_equal(lugre_client_stats(f->c, &s), LUGRE_OK);
}

static void test_local_errors(void **state)
{
    fixture *f = *state;
    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, "", NULL), LUGRE_EINVAL);
    assert_null(c);
    assert_int_equal(lugre_client_new(&c, NULL, NULL), LUGRE_EINVAL);
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.zmq_ctx = f->ctx;
    assert_int_equal(lugre_client_new(&c, "nonsense://x", &o), LUGRE_EINVAL);
    assert_null(c);
    o.timeout_ms = 0;
    assert_int_equal(lugre_client_new(&c, f->ep, &o), LUGRE_EINVAL);
    o.timeout_ms = 100;
    o.first_timeout_ms = -1;
    assert_int_equal(lugre_client_new(&c, f->ep, &o), LUGRE_EINVAL);
    o.first_timeout_ms = 0;
    o.first_retries = -1;
    assert_int_equal(lugre_client_new(&c, f->ep, &o), LUGRE_EINVAL);
    o.first_retries = 0;
    o.server_key = "short";
    assert_int_equal(lugre_client_new(&c, f->ep, &o), LUGRE_EINVAL);
    lugre_client_destroy(&c); /* NULL is fine */
    lugre_client_destroy(NULL);

    /* an assignment without '=' is refused before anything is sent */
    const char *bad[] = {"sigma2"};
    assert_int_equal(lugre_client_configure(f->c, 7, bad, 1, NULL, NULL), LUGRE_EINVAL);
    assert_string_equal(lugre_client_last_error(f->c)->field, "params");
    const char *bad2[] = {"=3"};
    assert_int_equal(lugre_client_configure(f->c, 7, bad2, 1, NULL, NULL), LUGRE_EINVAL);
    lugre_trace tr;
    memset(&tr, 0, sizeof tr);
    assert_int_equal(lugre_client_read_trace(f->c, 7, 0, 10, &tr), LUGRE_EINVAL);
    /* nothing sent: the client's own count (the peer's alone could lag behind a send) */
    assert_int_equal(s_counters(f->c).attempts, 0);
    uint64_t ids[4];
    assert_int_equal(s_seen(f, ids, 4), 0);
}

static void test_typed_conversions(void **state)
{
    fixture *f = *state;
    /* assignments: numbers as value, words as text */
    const char *set[] = {"law=dahl"};
    uint32_t version = 0;
    uint64_t eff = 1;
    assert_int_equal(lugre_client_configure(f->c, 7, set, 1, &version, &eff), LUGRE_OK);
    assert_int_equal(version, 2);
    assert_int_equal(eff, 0);
    pthread_mutex_lock(&f->st.mu);
    assert_string_equal(f->st.param_name, "law");
    assert_string_equal(f->st.param_text, "dahl");
    pthread_mutex_unlock(&f->st.mu);
    const char *set2[] = {"sigma2=0.5", "k=8"};
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.set = set2;
    co.n_set = 2;
    co.label = "lbl";
    lugre_session_info info;
    assert_int_equal(lugre_client_create(f->c, &co, &info), LUGRE_OK);
    assert_string_equal(info.label, "lbl");
    assert_true(info.dt == 0.01);
    pthread_mutex_lock(&f->st.mu);
    assert_int_equal(f->st.n_params, 2);
    assert_string_equal(f->st.param_name, "sigma2");
    assert_true(f->st.param_value == 0.5);
    assert_string_equal(f->st.param_text, "");
    pthread_mutex_unlock(&f->st.mu);

    /* Get: parameters onto the defaults */
    lugre_session_detail d;
    assert_int_equal(lugre_client_get(f->c, 7, &d), LUGRE_OK);
    assert_int_equal(d.info.id, 7);
    assert_int_equal(d.n_params, 2);
    assert_true(d.model.p.sigma2 == 0.25);
    assert_int_equal(d.model.p.law, LUGRE_LAW_DAHL);
    assert_true(d.model.p.m == 1.0); /* a default */
    assert_int_equal(d.counters.next_seq, 42);

    /* Linearize */
    lugre_linearize_opts lo;
    memset(&lo, 0, sizeof lo);
    lo.preset = "paper-fig4";
    lugre_linearization L;
    assert_int_equal(lugre_client_linearize(f->c, &lo, &L), LUGRE_OK);
    assert_true(L.J[1][2] == 6.0);
    assert_int_equal(L.n_eigenvalues, 4);
    assert_true(L.eigenvalues[2].im == 1.5);
    assert_int_equal(L.n_charpoly, 4);
    assert_true(L.charpoly[0] == 1.0);
    assert_true(L.critical_damping == 2.8);

    /* ReadTrace: columns to samples, capped by the buffer */
    lugre_sample buf[3];
    lugre_trace tr;
    memset(&tr, 0, sizeof tr);
    tr.samples = buf;
    tr.cap = 3;
    assert_int_equal(lugre_client_read_trace(f->c, 7, 20, 0, &tr), LUGRE_OK);
    assert_int_equal(tr.n, 3);
    assert_int_equal(tr.first_seq, 20);
    assert_int_equal(buf[2].seq, 22);
    assert_true(buf[2].t == 22.0);
    assert_true(buf[2].F == 522.0);
    assert_true(buf[2].u == 722.0);
    assert_int_equal(tr.next_seq, 23);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_request_ids_count_up, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_dropped_reply_resends_same_id, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_client_id_on_every_request, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_retried_step_applies_once, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_timeout_after_retries, s_setup_short, s_teardown),
        cmocka_unit_test_setup_teardown(test_first_call_fails_fast, s_setup_first, s_teardown),
        cmocka_unit_test_setup_teardown(test_first_call_held_reply, s_setup_first, s_teardown),
        cmocka_unit_test_setup_teardown(test_first_call_caps, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_server_errors_mapped, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_bad_replies, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_local_errors, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_typed_conversions, s_setup, s_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
