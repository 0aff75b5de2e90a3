/* test_client_server.c: the client library and the CLI against the real server: lugred as a
 * separate process on loopback with free ports (argv[1] is lugred, argv[2] the lugre CLI),
 * and the server library embedded over inproc://. A session's life through every typed call;
 * errors the server finds (unknown session, NaN, huge counts, bad bytes); a dropped reply with
 * the retried Step applied once; a late subscriber filling its gap with ReadTrace; two
 * clients on two sessions at once. */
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
#include <unistd.h>

#include <cmocka.h>
#include <zmq.h>

#include "lugre/client.h"
#include "fault.h" /* server/: the test-only hook */
#include "lugre/server.h"
#include "lugre/v1/lugre.pb-c.h"
#include "support/proc.h"
#include "support/clock.h"

static const char *s_lugred; /* argv[1] */
static const char *s_lugre;  /* argv[2] */

/* ---- the two kinds of server ------------------------------------------------------------ */

typedef struct target {
    int embedded;
    void *ctx; /* the client's context (shared with an embedded server) */
    proc_daemon daemon;
    lugre_server *srv;
    pthread_t thread;
    char rpc[256], pub[256];
    /* what a test opened, closed by the teardown even when an assertion ends the test */
    lugre_client *clients[8];
    int n_clients;
    lugre_subscriber *sub;
    void *raw;
} target;

static void *s_serve(void *arg)
{
    lugre_server_run(arg);
    return NULL;
}

/* lugred with free ports and extra flags (NULL-terminated). */
static void s_start_daemon(target *t, const char *const *extra)
{
    memset(t, 0, sizeof *t);
    char *argv[24] = {(char *)s_lugred, "--rpc", "tcp://127.0.0.1:*", "--pub", "tcp://127.0.0.1:*",
                      "--log-level",    "warn"};
    size_t n = 7;
    for (size_t i = 0; extra && extra[i] && n < 22; i++)
        argv[n++] = (char *)extra[i];
    argv[n] = NULL;
    assert_int_equal(proc_daemon_start(&t->daemon, argv, 30), 0);
    snprintf(t->rpc, sizeof t->rpc, "%s", t->daemon.rpc);
    snprintf(t->pub, sizeof t->pub, "%s", t->daemon.pub);
    assert_non_null(strstr(t->rpc, "tcp://127.0.0.1:"));
    t->ctx = zmq_ctx_new();
}

static void s_start_embedded(target *t, double drop)
{
    static unsigned counter;
    memset(t, 0, sizeof *t);
    t->embedded = 1;
    t->ctx = zmq_ctx_new();
    lugre_server_config cfg;
    lugre_server_config_default(&cfg);
    snprintf(cfg.rpc_endpoint, sizeof cfg.rpc_endpoint, "inproc://it-rpc-%u", counter);
    snprintf(cfg.pub_endpoint, sizeof cfg.pub_endpoint, "inproc://it-pub-%u", counter++);
    cfg.log_level = LUGRE_LOG_ERROR;
    char err[256];
    assert_int_equal(lugre_server_new(&t->srv, &cfg, t->ctx, err, sizeof err), LUGRE_OK);
    lugri_fault_config fault = {.drop_replies = drop, .seed = 11}; /* the test-only hook */
    assert_int_equal(lugri_server_set_faults(t->srv, &fault), LUGRE_OK);
    snprintf(t->rpc, sizeof t->rpc, "%s", lugre_server_rpc_endpoint(t->srv));
    snprintf(t->pub, sizeof t->pub, "%s", lugre_server_pub_endpoint(t->srv));
    assert_int_equal(pthread_create(&t->thread, NULL, s_serve, t->srv), 0);
}

static void s_stop(target *t)
{
    for (int i = 0; i < t->n_clients; i++)
        lugre_client_destroy(&t->clients[i]);
    lugre_subscriber_destroy(&t->sub);
    if (t->raw)
        zmq_close(t->raw);
    t->raw = NULL;
    if (t->embedded) {
        lugre_server_stop(t->srv);
        pthread_join(t->thread, NULL);
        lugre_server_destroy(&t->srv);
    } else {
        assert_int_equal(proc_daemon_stop(&t->daemon), 0); /* a clean SIGTERM exit */
    }
    zmq_ctx_term(t->ctx);
}

static lugre_client *s_client(target *t, int timeout_ms, int retries)
{
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.zmq_ctx = t->ctx;
    o.timeout_ms = timeout_ms;
    o.retries = retries;
    o.name = "test_client_server";
    lugre_client *c = NULL;
    assert_true(t->n_clients < 8);
    assert_int_equal(lugre_client_new(&c, t->rpc, &o), LUGRE_OK);
    t->clients[t->n_clients++] = c;
    lugre_hello_info h;
    assert_int_equal(lugre_client_hello(c, &h), LUGRE_OK);
    assert_int_equal(h.major, 1);
    assert_true(h.limits.max_steps_per_request > 0);
    return c;
}

static int s_setup_daemon(void **state)
{
    target *t = calloc(1, sizeof *t);
    s_start_daemon(t, NULL);
    *state = t;
    return 0;
}

static int s_setup_embedded(void **state)
{
    target *t = calloc(1, sizeof *t);
    s_start_embedded(t, 0);
    *state = t;
    return 0;
}

static int s_teardown(void **state)
{
    target *t = *state;
    s_stop(t);
    free(t);
    return 0;
}

/* ---- a session's life ------------------------------------------------------------------- */

/* A session of paper-fig4 with two parameters set and a label, read back; its id. */
static uint32_t s_life_create(lugre_client *c)
{
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.preset = "paper-fig4";
    const char *set[] = {"sigma2=0.2", "k=3"};
    co.set = set;
    co.n_set = 2;
    co.label = "life";
    co.ring_capacity = 1000;
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_OK);
    assert_true(info.id > 0);
    assert_string_equal(info.label, "life");
    uint32_t id = info.id;

    lugre_session_detail d;
    assert_int_equal(lugre_client_get(c, id, &d), LUGRE_OK);
    assert_int_equal(d.info.step_index, 0);
    assert_true(d.model.p.sigma2 == 0.2);
    assert_true(d.model.p.k == 3.0);
    assert_true(d.inputs.vp == 2.0);
    return id;
}

/* 300 steps with their events, every one's sample in the ring; then a Configure and inputs
 * that the next 10 steps take. */
static void s_life_steps(lugre_client *c, uint32_t id)
{
    lugre_step_event ev[32];
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    r.events = ev;
    r.events_cap = 32;
    assert_int_equal(lugre_client_step(c, id, 0, 300, NULL, &r), LUGRE_OK);
    assert_int_equal(r.step_index, 300);
    assert_true(fabs(r.t - 3.0) < 1e-9);
    assert_true(r.n_events >= 1); /* the first breakaway */
    assert_int_equal(r.events[0].ev.kind, LUGRE_EV_SLIP);
    assert_true(r.metrics.first_breakaway > 0);

    /* the ring has every step's sample */
    lugre_sample smp[400];
    lugre_trace tr;
    memset(&tr, 0, sizeof tr);
    tr.samples = smp;
    tr.cap = 400;
    assert_int_equal(lugre_client_read_trace(c, id, 0, 0, &tr), LUGRE_OK);
    assert_int_equal(tr.first_seq, 0);
    assert_int_equal(tr.n, 300);
    assert_int_equal(tr.next_seq, 300);
    assert_true(fabs(smp[299].t - 3.0) < 1e-9);
    assert_true(smp[299].x == r.state.x);

    uint32_t version = 0;
    uint64_t eff = 0;
    const char *patch[] = {"sigma2=0.5"};
    assert_int_equal(lugre_client_configure(c, id, patch, 1, &version, &eff), LUGRE_OK);
    assert_true(version >= 2);
    lugre_inputs in = {1.0, 0.0};
    assert_int_equal(lugre_client_set_inputs(c, id, &in, &eff), LUGRE_OK);
    memset(&r, 0, sizeof r);
    assert_int_equal(lugre_client_step(c, id, 300, 10, NULL, &r), LUGRE_OK);
    assert_int_equal(r.config_version, version);
    assert_true(r.inputs.vp == 1.0);
}

/* Snapshot at step 310; restore it into a fork and over the original: both go on alike. The
 * fork's id. */
static uint32_t s_life_fork(lugre_client *c, uint32_t id)
{
    lugre_step_result a, b;
    void *blob = NULL;
    size_t len = 0;
    uint64_t at = 0;
    assert_int_equal(lugre_client_snapshot(c, id, &blob, &len, &at), LUGRE_OK);
    assert_int_equal(at, 310);
    lugre_session_info fork, back;
    assert_int_equal(lugre_client_restore(c, blob, len, 0, "fork", &fork), LUGRE_OK);
    assert_true(fork.id != id);
    assert_int_equal(fork.step_index, 310);
    memset(&a, 0, sizeof a);
    assert_int_equal(lugre_client_step(c, id, 310, 7, NULL, &a), LUGRE_OK);
    assert_int_equal(lugre_client_restore(c, blob, len, id, NULL, &back), LUGRE_OK);
    free(blob);
    assert_int_equal(back.id, id);
    assert_int_equal(back.step_index, 310);
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    assert_int_equal(lugre_client_step(c, id, 310, 50, NULL, &a), LUGRE_OK);
    assert_int_equal(lugre_client_step(c, fork.id, 310, 50, NULL, &b), LUGRE_OK);
    assert_true(a.state.x == b.state.x && a.state.v == b.state.v && a.state.z == b.state.z);
    return fork.id;
}

static void test_session_life(void **state)
{
    target *t = *state;
    lugre_client *c = s_client(t, 5000, 3);
    uint32_t id = s_life_create(c);
    s_life_steps(c, id);
    uint32_t fork = s_life_fork(c, id);

    lugre_session_info *v = NULL;
    size_t n = 0;
    assert_int_equal(lugre_client_list(c, &v, &n), LUGRE_OK);
    assert_int_equal(n, 2);
    free(v);

    lugre_session_info info;
    assert_int_equal(lugre_client_reset(c, id, &info), LUGRE_OK);
    assert_int_equal(info.step_index, 0);

    lugre_linearize_opts lo;
    memset(&lo, 0, sizeof lo);
    lo.session_id = id;
    lugre_linearization L;
    assert_int_equal(lugre_client_linearize(c, &lo, &L), LUGRE_OK);
    assert_true(L.J[LUGRE_IX][LUGRE_IV] == 1.0);
    assert_true(fabs(L.critical_damping - 2.0 * sqrt(3.0)) < 1e-12);

    /* a Run advances in the background */
    uint64_t target_step = 0;
    assert_int_equal(lugre_client_run(c, fork, 10.0, &target_step, NULL), LUGRE_OK);
    assert_int_equal(target_step, 1000);
    lugre_session_detail d;
    for (int i = 0; i < 500; i++) {
        assert_int_equal(lugre_client_get(c, fork, &d), LUGRE_OK);
        if (!d.info.running)
            break;
        sleep_ms(10);
    }
    assert_int_equal(d.info.step_index, 1000);

    lugre_stats st;
    assert_int_equal(lugre_client_stats(c, &st), LUGRE_OK);
    assert_int_equal(st.sessions, 2);
    assert_true(st.steps >= 1000);

    assert_int_equal(lugre_client_destroy_session(c, id), LUGRE_OK);
    assert_int_equal(lugre_client_destroy_session(c, fork), LUGRE_OK);
    assert_int_equal(lugre_client_get(c, id, &d), LUGRE_ENOTFOUND);
}

/* ---- errors ----------------------------------------------------------------------------- */

/* Raw bytes on a REQ socket of the test's own: garbage, a truncated message, an unset body
 * (each an INVALID_ARGUMENT reply), and a Hello with an unknown field (answered). */
static void s_raw_requests(target *t)
{
    void *req = t->raw = zmq_socket(t->ctx, ZMQ_REQ);
    int linger = 0, to = 5000;
    zmq_setsockopt(req, ZMQ_LINGER, &linger, sizeof linger);
    zmq_setsockopt(req, ZMQ_RCVTIMEO, &to, sizeof to);
    assert_int_equal(zmq_connect(req, t->rpc), 0);
    Lugre__V1__Request rq = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Hello h = LUGRE__V1__HELLO__INIT;
    h.major = 1;
    h.client = "a client name long enough to truncate";
    rq.request_id = 5;
    rq.body_case = LUGRE__V1__REQUEST__BODY_HELLO;
    rq.hello = &h;
    uint8_t good[256];
    size_t glen = lugre__v1__request__pack(&rq, good);
    uint8_t unknown_field[300];
    memcpy(unknown_field, good, glen);
    unknown_field[glen] = 0x98; /* field 99 (tag varint 792), wire type varint, value 1 */
    unknown_field[glen + 1] = 0x06;
    unknown_field[glen + 2] = 1;
    struct {
        const void *data;
        size_t len;
        int ok;
    } cases[] = {
        {"\xff\xff\xff\xff", 4, 0},
        {good, glen - 5, 0},
        {"\x08\x07", 2, 0}, /* request_id 7, no body */
        {unknown_field, glen + 3, 1},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        assert_true(zmq_send(req, cases[i].data, cases[i].len, 0) >= 0);
        uint8_t buf[4096];
        int n = zmq_recv(req, buf, sizeof buf, 0);
        assert_true(n > 0);
        Lugre__V1__Reply *rep = lugre__v1__reply__unpack(NULL, (size_t)n, buf);
        assert_non_null(rep);
        if (cases[i].ok) {
            assert_true(!rep->error || rep->error->code == LUGRE__V1__ERROR_CODE__OK);
            assert_int_equal(rep->body_case, LUGRE__V1__REPLY__BODY_HELLO);
            assert_int_equal(rep->request_id, 5);
        } else {
            assert_non_null(rep->error);
            assert_int_equal(rep->error->code, LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT);
        }
        lugre__v1__reply__free_unpacked(rep, NULL);
    }
    zmq_close(req);
    t->raw = NULL;
}

static void test_server_errors(void **state)
{
    target *t = *state;
    lugre_client *c = s_client(t, 5000, 0);
    const lugre_client_error *e = lugre_client_last_error(c);
    lugre_session_detail d;
    assert_int_equal(lugre_client_get(c, 999999, &d), LUGRE_ENOTFOUND);
    assert_true(*e->message);

    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.preset = "no-such-preset";
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_ENOTFOUND);

    const char *nan_set[] = {"sigma2=nan"};
    co.preset = "paper-fig4";
    co.set = nan_set;
    co.n_set = 1;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_EINVAL);
    assert_non_null(strstr(e->field, "sigma2"));
    const char *inf_set[] = {"m=inf"};
    co.set = inf_set;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_EINVAL);
    const char *unknown[] = {"zeta=1"};
    co.set = unknown;
    int rc = lugre_client_create(c, &co, &info);
    assert_true(rc == LUGRE_EINVAL || rc == LUGRE_ENOTFOUND);
    assert_int_equal(e->code, rc);
    assert_int_equal(lugre_err_from_wire(e->wire_code), rc);

    co.set = NULL;
    co.n_set = 0;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_OK);
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    assert_int_equal(lugre_client_step(c, info.id, 0, 4000000000u, NULL, &r), LUGRE_ELIMIT);
    assert_string_equal(e->field, "count");
    assert_int_equal(lugre_client_step(c, info.id, 0, 0, NULL, &r), LUGRE_EINVAL);
    assert_int_equal(lugre_client_step(c, info.id, 5, 1, NULL, &r), LUGRE_ESTATE);
    assert_int_equal(e->current_step, 0);
    lugre_inputs bad = {NAN, 0};
    assert_int_equal(lugre_client_set_inputs(c, info.id, &bad, NULL), LUGRE_EINVAL);
    assert_int_equal(lugre_client_restore(c, "junk", 4, 0, NULL, &info), LUGRE_EINVAL);

    s_raw_requests(t);
    /* and the server still serves */
    lugre_stats st;
    assert_int_equal(lugre_client_stats(c, &st), LUGRE_OK);
    assert_true(st.errors >= 8);
}

/* ---- dropped replies -------------------------------------------------------------------- */

static void s_steps_through_drops(target *t)
{
    lugre_client *c = s_client(t, 150, 20);
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.preset = "paper-fig4";
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_OK);
    uint64_t step = 0;
    lugre_step_result r;
    for (int i = 0; i < 60; i++) {
        memset(&r, 0, sizeof r);
        assert_int_equal(lugre_client_step(c, info.id, step, 3, NULL, &r), LUGRE_OK);
        assert_int_equal(r.step_index, step + 3);
        step = r.step_index;
    }
    lugre_client_counters k;
    lugre_client_counters_get(c, &k);
    assert_true(k.retries >= 5); /* replies were dropped... */
    lugre_session_detail d;
    assert_int_equal(lugre_client_get(c, info.id, &d), LUGRE_OK);
    assert_int_equal(d.info.step_index, 180); /* ...and no Step was applied twice */
    assert_int_equal(d.counters.steps, 180);
}

static int s_setup_daemon_drop(void **state)
{
    target *t = calloc(1, sizeof *t);
    const char *const flags[] = {"--fault-drop-replies", "0.3", "--fault-seed", "7", NULL};
    s_start_daemon(t, flags);
    *state = t;
    return 0;
}

static int s_setup_embedded_drop(void **state)
{
    target *t = calloc(1, sizeof *t);
    s_start_embedded(t, 0.3);
    *state = t;
    return 0;
}

static void test_dropped_replies(void **state)
{
    s_steps_through_drops(*state);
}

/* ---- a late subscriber ------------------------------------------------------------------ */

typedef struct got {
    uint64_t next, n;
    int bad;
    double dt;
} got;

static void s_on_samples(void *arg, uint32_t id, const lugre_sample *s, size_t n)
{
    (void)id;
    got *g = arg;
    for (size_t i = 0; i < n; i++) {
        if (s[i].seq != g->next || fabs(s[i].t - g->dt * (double)(s[i].seq + 1)) > 1e-9)
            g->bad = 1;
        g->next = s[i].seq + 1;
        g->n++;
    }
}

static void test_late_subscriber_fills_gap(void **state)
{
    target *t = *state;
    lugre_client *c = s_client(t, 5000, 3);
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.preset = "paper-fig4";
    co.stream = 1;
    co.batch_samples = 64;
    co.ring_capacity = 8192;
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_OK);
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    /* 1000 steps published before anyone listens */
    assert_int_equal(lugre_client_step(c, info.id, 0, 1000, NULL, &r), LUGRE_OK);

    got g = {0, 0, 0, info.dt > 0 ? info.dt : 0.01};
    lugre_subscriber_handler h = {.samples = s_on_samples, .arg = &g};
    assert_int_equal(lugre_subscriber_new(&t->sub, t->pub, c, &h, t->ctx), LUGRE_OK);
    lugre_subscriber *sub = t->sub;
    assert_int_equal(lugre_subscriber_add(sub, info.id, 0), LUGRE_OK);
    /* the subscription settles while the session goes on: the first batch that arrives shows
     * the gap, which ReadTrace fills */
    uint64_t step = 1000;
    lugre_subscriber_stats st;
    for (int i = 0; i < 1000; i++) {
        assert_int_equal(lugre_subscriber_stats_get(sub, info.id, &st), LUGRE_OK);
        if (i >= 50 && st.batches > 0 && g.next >= step)
            break;
        if (i < 50 || st.batches == 0) { /* go on until the stream has brought something */
            memset(&r, 0, sizeof r);
            assert_int_equal(lugre_client_step(c, info.id, step, 20, NULL, &r), LUGRE_OK);
            step = r.step_index;
        }
        assert_true(lugre_subscriber_poll(sub, 20) >= 0);
    }
    assert_int_equal(lugre_subscriber_catch_up(sub, info.id), LUGRE_OK);
    assert_false(g.bad);
    assert_int_equal(g.next, step);
    assert_int_equal(g.n, step);
    assert_int_equal(lugre_subscriber_stats_get(sub, info.id, &st), LUGRE_OK);
    assert_true(st.gaps >= 1);
    assert_true(st.filled >= 1000);
    assert_int_equal(st.lost, 0);
    assert_true(st.batches >= 1);
}

/* ---- two clients at once ---------------------------------------------------------------- */

typedef struct worker {
    target *t;
    const char *preset;
    uint64_t final_step;
    lugre_state final_state;
    int rc;
} worker;

static void *s_work(void *arg)
{
    worker *w = arg;
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.zmq_ctx = w->t->ctx;
    lugre_client *c = NULL;
    w->rc = lugre_client_new(&c, w->t->rpc, &o);
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.preset = w->preset;
    lugre_session_info info;
    if (w->rc == LUGRE_OK)
        w->rc = lugre_client_create(c, &co, &info);
    uint64_t step = 0;
    for (int i = 0; w->rc == LUGRE_OK && i < 200; i++) {
        lugre_step_result r;
        memset(&r, 0, sizeof r);
        w->rc = lugre_client_step(c, info.id, step, 5, NULL, &r);
        step = r.step_index;
        w->final_state = r.state;
    }
    w->final_step = step;
    if (w->rc == LUGRE_OK)
        w->rc = lugre_client_destroy_session(c, info.id);
    lugre_client_destroy(&c);
    return NULL;
}

static void test_two_clients_two_sessions(void **state)
{
    target *t = *state;
    worker w[2] = {{t, "paper-fig4", 0, {0, 0, 0, 0}, -1}, {t, "paper-k-8", 0, {0, 0, 0, 0}, -1}};
    pthread_t th[2];
    for (int i = 0; i < 2; i++)
        assert_int_equal(pthread_create(&th[i], NULL, s_work, &w[i]), 0);
    for (int i = 0; i < 2; i++)
        pthread_join(th[i], NULL);
    for (int i = 0; i < 2; i++) {
        assert_int_equal(w[i].rc, LUGRE_OK);
        assert_int_equal(w[i].final_step, 1000);
    }
    /* each matches the same run done alone */
    for (int i = 0; i < 2; i++) {
        worker alone = {t, w[i].preset, 0, {0, 0, 0, 0}, -1};
        s_work(&alone);
        assert_int_equal(alone.rc, LUGRE_OK);
        assert_true(alone.final_state.x == w[i].final_state.x);
        assert_true(alone.final_state.v == w[i].final_state.v);
    }
    assert_true(w[0].final_state.x != w[1].final_state.x);
}

/* ---- the CLI against lugred ------------------------------------------------------------- */

static size_t s_lines(const char *s)
{
    size_t n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

/* `lugre --server rpc ARG...` (NULL-terminated) run to completion within timeout_s (that it
 * ran is asserted); its result in *r. */
static void s_cli(proc_result *r, int timeout_s, const char *rpc, ...)
{
    char *argv[24] = {(char *)s_lugre, "--server", (char *)rpc};
    size_t n = 3;
    va_list ap;
    va_start(ap, rpc);
    for (const char *a = va_arg(ap, const char *); a; a = va_arg(ap, const char *)) {
        assert_true(n < sizeof argv / sizeof argv[0] - 1);
        argv[n++] = (char *)a;
    }
    va_end(ap);
    argv[n] = NULL;
    assert_int_equal(proc_run(argv, r, timeout_s), 0);
}

/* `lugre simulate --csv --metrics --json` on the daemon: the metrics, the header and a row a
 * step. */
static void s_cli_simulate(const target *t)
{
    proc_result r;
    char path[256];
    snprintf(path, sizeof path, "/tmp/lugre-it-%ld.csv", (long)getpid());
    s_cli(&r, 120, t->rpc, "simulate", "--preset", "paper-fig4", "--until", "3", "--csv", path,
          "--metrics", "--json", NULL);
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "\"cycles\":"));
    proc_result_free(&r);
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char line[512];
    size_t rows = 0;
    assert_non_null(fgets(line, sizeof line, f));
    assert_string_equal(line, "t,x,v,z,l,F,vp,u\n");
    while (fgets(line, sizeof line, f))
        rows++;
    fclose(f);
    unlink(path);
    assert_int_equal(rows, 301);
}

/* A session made by `lugre create`, stepped, patched, read (step, get, trace, watch). */
static void s_cli_session(const target *t, char *id, size_t idlen)
{
    proc_result r;
    s_cli(&r, 60, t->rpc, "create", "--preset", "paper-fig4", "--stream", NULL);
    assert_int_equal(r.status, 0);
    snprintf(id, idlen, "%ld", strtol(r.out, NULL, 10));
    proc_result_free(&r);
    assert_true(strtol(id, NULL, 10) > 0);
    s_cli(&r, 60, t->rpc, "step", id, "--count", "25", NULL);
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "step 25 "));
    proc_result_free(&r);
    s_cli(&r, 60, t->rpc, "set", id, "sigma2=0.4", NULL);
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "config_version"));
    proc_result_free(&r);
    /* the patch is in force from the next step on */
    s_cli(&r, 60, t->rpc, "step", id, "--json", NULL);
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "\"step_index\":26"));
    proc_result_free(&r);
    s_cli(&r, 60, t->rpc, "get", id, "--json", NULL);
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "\"step_index\":26"));
    assert_non_null(strstr(r.out, "\"sigma2\":0.4"));
    proc_result_free(&r);
    s_cli(&r, 60, t->rpc, "trace", id, NULL);
    assert_int_equal(r.status, 0);
    assert_int_equal(s_lines(r.out), 27);
    proc_result_free(&r);
    s_cli(&r, 60, t->rpc, "watch", id, "--from", "0", "--count", "26", NULL);
    assert_int_equal(r.status, 0);
    assert_int_equal(s_lines(r.out), 27);
    proc_result_free(&r);
}

static void test_cli_against_daemon(void **state)
{
    target *t = *state;
    proc_result r;
    s_cli_simulate(t);
    char id[32];
    s_cli_session(t, id, sizeof id);
    char snap[256];
    snprintf(snap, sizeof snap, "/tmp/lugre-it-%ld.snap", (long)getpid());
    s_cli(&r, 60, t->rpc, "snapshot", id, "--out", snap, NULL);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    s_cli(&r, 60, t->rpc, "restore", snap, NULL);
    assert_int_equal(r.status, 0);
    assert_true(strtol(r.out, NULL, 10) > strtol(id, NULL, 10));
    proc_result_free(&r);
    unlink(snap);
    s_cli(&r, 60, t->rpc, "list", NULL);
    assert_int_equal(r.status, 0);
    assert_int_equal(s_lines(r.out), 3); /* header, the session, its fork */
    proc_result_free(&r);
    s_cli(&r, 60, t->rpc, "destroy", id, NULL);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    s_cli(&r, 60, t->rpc, "destroy", id, NULL);
    assert_int_equal(r.status, 1); /* already gone */
    assert_non_null(strstr(r.err, "lugre destroy"));
    proc_result_free(&r);
    /* nobody there: a timeout after the retries, exit 1 */
    s_cli(&r, 60, "tcp://127.0.0.1:1", "--timeout", "100", "--retries", "1", "stats", NULL);
    assert_int_equal(r.status, 1);
    assert_non_null(strstr(r.err, "no reply"));
    proc_result_free(&r);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_client_server PATH-TO-lugred PATH-TO-lugre\n");
        return 2;
    }
    s_lugred = argv[1];
    s_lugre = argv[2];
#define ON(fn, kind, setup)                                                                        \
    {                                                                                              \
#fn "/" kind, fn, setup, s_teardown, NULL                                                  \
    }
    const struct CMUnitTest tests[] = {
        ON(test_session_life, "lugred", s_setup_daemon),
        ON(test_session_life, "embedded", s_setup_embedded),
        ON(test_server_errors, "lugred", s_setup_daemon),
        ON(test_server_errors, "embedded", s_setup_embedded),
        ON(test_dropped_replies, "lugred", s_setup_daemon_drop),
        ON(test_dropped_replies, "embedded", s_setup_embedded_drop),
        ON(test_late_subscriber_fills_gap, "lugred", s_setup_daemon),
        ON(test_late_subscriber_fills_gap, "embedded", s_setup_embedded),
        ON(test_two_clients_two_sessions, "lugred", s_setup_daemon),
        ON(test_two_clients_two_sessions, "embedded", s_setup_embedded),
        ON(test_cli_against_daemon, "lugred", s_setup_daemon),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
