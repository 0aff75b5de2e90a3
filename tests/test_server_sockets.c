/* test_server_sockets.c: lugred end to end over real sockets. Group "process": the built
 * lugred binary (LUGRED_PATH from CMake) runs as a separate process on loopback with ports
 * it picks itself ("tcp://127.0.0.1:*") and reports on its stdout readiness line; the test
 * talks raw ZeroMQ + protobuf-c to it. Group "inproc": the same checks against
 * lugre_server_* running in a thread of this process over inproc://. Group "--spin-us": the
 * loop busy-waiting before real-time deadlines still answers, steps on the clock and counts
 * misses. Group "dropped replies": a lugred that drops replies on purpose, retried by hand. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <errno.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <zmq.h>

#include "lugre/server.h"
#include "lugre/v1/lugre.pb-c.h"
#include "support/clock.h"
#include "support/proc.h"
#include "support/replies.h"

#ifndef LUGRED_PATH
#error "LUGRED_PATH must name the built lugred binary"
#endif

#define TIMEOUT_MS 5000
#define MAX_MSG    65536 /* the daemon's --max-message-bytes in these tests */

typedef struct fixture {
    void *ctx;
    void *req; /* REQ socket to the daemon */
    char rpc[256], pub[256];
    pid_t pid; /* process group: the daemon; inproc group: 0 */
    lugre_server *srv;
    pthread_t thread;
    uint64_t next_id;
    /* the sockets open on ctx: a failed assertion skips a test's zmq_close, and zmq_ctx_term
     * in the teardown would wait for them for ever */
    void *open[16];
    int n_open;
} fixture;

/* A socket of f's context, closed by close_sock() or else by the group's teardown. */
static void *open_sock(fixture *f, int type)
{
    void *s = zmq_socket(f->ctx, type);
    assert_non_null(s);
    assert_true(f->n_open < (int)(sizeof f->open / sizeof f->open[0]));
    f->open[f->n_open++] = s;
    return s;
}

static void close_sock(fixture *f, void *s)
{
    for (int i = 0; i < f->n_open; i++)
        if (f->open[i] == s) {
            f->open[i] = f->open[--f->n_open];
            break;
        }
    zmq_close(s);
}

static void close_all_socks(fixture *f)
{
    while (f->n_open > 0)
        zmq_close(f->open[--f->n_open]);
}

static void *open_req(fixture *f, int timeout_ms)
{
    void *s = open_sock(f, ZMQ_REQ);
    int linger = 0;
    zmq_setsockopt(s, ZMQ_LINGER, &linger, sizeof linger);
    zmq_setsockopt(s, ZMQ_RCVTIMEO, &timeout_ms, sizeof timeout_ms);
    zmq_setsockopt(s, ZMQ_SNDTIMEO, &timeout_ms, sizeof timeout_ms);
    assert_int_equal(zmq_connect(s, f->rpc), 0);
    return s;
}

/* Receives one frame and parses it as a Reply; NULL on timeout. */
static Lugre__V1__Reply *recv_reply(void *sock)
{
    zmq_msg_t m;
    zmq_msg_init(&m);
    if (zmq_msg_recv(&m, sock, 0) < 0) {
        zmq_msg_close(&m);
        return NULL;
    }
    Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, zmq_msg_size(&m), zmq_msg_data(&m));
    zmq_msg_close(&m);
    assert_non_null(r);
    return r;
}

/* Sends bytes on a REQ socket and parses the reply; NULL on timeout. */
static Lugre__V1__Reply *raw_call(void *sock, const void *data, size_t len)
{
    if (zmq_send(sock, data, len, 0) < 0)
        return NULL;
    return recv_reply(sock);
}

/* raw_call where a reply must come: the server answers even bytes it cannot parse. */
static Lugre__V1__Reply *raw_reply(void *sock, const void *data, size_t len)
{
    Lugre__V1__Reply *r = raw_call(sock, data, len);
    assert_non_null(r);
    return r;
}

/* Packs req into one frame and sends it without waiting for the reply; zmq_send's result. */
static int send_request(void *sock, const Lugre__V1__Request *req)
{
    size_t n = lugre__v1__request__get_packed_size(req);
    uint8_t *buf = malloc(n + 1); /* an empty Request packs to 0 bytes; malloc(0) may be NULL */
    lugre__v1__request__pack(req, buf);
    int rc = zmq_send(sock, buf, n, 0);
    free(buf);
    return rc;
}

static Lugre__V1__Reply *call_on(fixture *f, void *sock, Lugre__V1__Request *req)
{
    if (!req->request_id)
        req->request_id = ++f->next_id;
    Lugre__V1__Reply *r = send_request(sock, req) < 0 ? NULL : recv_reply(sock);
    assert_non_null(r);
    assert_int_equal(r->request_id, req->request_id);
    return r;
}

static Lugre__V1__Reply *call(fixture *f, Lugre__V1__Request *req)
{
    return call_on(f, f->req, req);
}

/* call_on keeps an id already set (a Step retry needs that): a reused request gets a new one. */
static Lugre__V1__Reply *call_new(fixture *f, Lugre__V1__Request *req)
{
    req->request_id = 0;
    return call(f, req);
}

static void done(Lugre__V1__Reply *r)
{
    lugre__v1__reply__free_unpacked(r, NULL);
}

/* For a reply looked at no further: the check, then the free. rep is evaluated once. */
#define expect_ok(rep)                                                                             \
    do {                                                                                           \
        Lugre__V1__Reply *expect_r_ = (rep);                                                       \
        assert_ok(expect_r_);                                                                      \
        done(expect_r_);                                                                           \
    } while (0)

#define expect_error(rep, c, fld)                                                                  \
    do {                                                                                           \
        Lugre__V1__Reply *expect_r_ = (rep);                                                       \
        assert_error(expect_r_, c, fld);                                                           \
        done(expect_r_);                                                                           \
    } while (0)

/* ---- request builders ------------------------------------------------------------------- */

static Lugre__V1__Reply *do_hello(fixture *f, uint32_t major)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Hello h = LUGRE__V1__HELLO__INIT;
    h.major = major;
    h.client = (char *)"test_server_sockets";
    q.body_case = LUGRE__V1__REQUEST__BODY_HELLO;
    q.hello = &h;
    return call(f, &q);
}

static uint32_t create_on(fixture *f, void *sock, int stream, uint32_t batch, double dt)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    Lugre__V1__StreamSettings st = LUGRE__V1__STREAM_SETTINGS__INIT;
    Lugre__V1__SolverSettings so = LUGRE__V1__SOLVER_SETTINGS__INIT;
    st.enabled = stream;
    st.batch_samples = batch;
    so.dt = dt;
    c.stream = &st;
    c.solver = &so;
    c.label = (char *)"test";
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &c;
    Lugre__V1__Reply *r = call_on(f, sock, &q);
    assert_ok(r);
    assert_int_equal(r->body_case, LUGRE__V1__REPLY__BODY_CREATE);
    uint32_t id = r->create->info->id;
    assert_true(id > 0);
    done(r);
    return id;
}

static uint32_t create(fixture *f, int stream)
{
    return create_on(f, f->req, stream, 16, 0);
}

static Lugre__V1__Reply *do_ref(fixture *f, int body, uint32_t sid)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__SessionRef ref = LUGRE__V1__SESSION_REF__INIT;
    ref.session_id = sid;
    q.body_case = (Lugre__V1__Request__BodyCase)body;
    q.get = &ref; /* every SessionRef case shares the union slot */
    return call(f, &q);
}

/* Fills q with a Step body kept in s; both are the caller's, so several can be in flight. */
static void step_request(Lugre__V1__Request *q, Lugre__V1__Step *s, uint32_t sid, uint64_t rid,
                         uint64_t expected, uint32_t count)
{
    lugre__v1__request__init(q);
    lugre__v1__step__init(s);
    s->session_id = sid;
    s->expected_step = expected;
    s->count = count;
    q->request_id = rid;
    q->body_case = LUGRE__V1__REQUEST__BODY_STEP;
    q->step = s;
}

static Lugre__V1__Reply *do_step_on(fixture *f, void *sock, uint32_t sid, uint64_t rid,
                                    uint64_t expected, uint32_t count)
{
    Lugre__V1__Request q;
    Lugre__V1__Step s;
    step_request(&q, &s, sid, rid, expected, count);
    return call_on(f, sock, &q);
}

static Lugre__V1__Reply *do_step(fixture *f, uint32_t sid, uint64_t rid, uint64_t expected,
                                 uint32_t count)
{
    return do_step_on(f, f->req, sid, rid, expected, count);
}

/* A Step that must succeed; the step index it reached. */
static uint64_t step_ok(fixture *f, void *sock, uint32_t sid, uint64_t expected, uint32_t count)
{
    Lugre__V1__Reply *r = do_step_on(f, sock, sid, 0, expected, count);
    assert_ok(r);
    uint64_t k = r->step->step_index;
    done(r);
    return k;
}

static Lugre__V1__Reply *do_run(fixture *f, void *sock, uint32_t sid, double until, int stop)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Run run = LUGRE__V1__RUN__INIT;
    run.session_id = sid;
    run.until = until;
    run.stop = stop;
    q.body_case = LUGRE__V1__REQUEST__BODY_RUN;
    q.run = &run;
    return call_on(f, sock, &q);
}

/* A Run that must be accepted; the step it aims for. */
static uint64_t run_ok(fixture *f, uint32_t sid, double until)
{
    Lugre__V1__Reply *r = do_run(f, f->req, sid, until, 0);
    assert_ok(r);
    uint64_t target = r->run->target_step;
    done(r);
    return target;
}

static uint64_t session_step(fixture *f, uint32_t sid)
{
    Lugre__V1__Reply *r = do_ref(f, LUGRE__V1__REQUEST__BODY_GET, sid);
    assert_ok(r);
    uint64_t k = r->get->info->step_index;
    done(r);
    return k;
}

static void destroy(fixture *f, uint32_t sid)
{
    expect_ok(do_ref(f, LUGRE__V1__REQUEST__BODY_DESTROY, sid));
}

/* The reply a DEALER gets: after the empty delimiter when its request had one. */
static Lugre__V1__Reply *dealer_reply(void *d, int delimited)
{
    char buf[512];
    if (delimited)
        assert_int_equal(zmq_recv(d, buf, sizeof buf, 0), 0); /* the delimiter comes back */
    int n = zmq_recv(d, buf, sizeof buf, 0);
    assert_true(n > 0);
    Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, (size_t)n, (uint8_t *)buf);
    assert_non_null(r);
    return r;
}

/* ---- fixtures: a separate process, or a thread over inproc ------------------------------- */

/* Starts lugred with free ports and extra flags (NULL-terminated); fills f->pid, rpc, pub. */
static int spawn(fixture *f, const char *const *extra)
{
    char maxmsg[32];
    snprintf(maxmsg, sizeof maxmsg, "%d", MAX_MSG);
    const char *argv[32] = {"--max-message-bytes", maxmsg};
    size_t n = 2;
    for (size_t i = 0; extra && extra[i] && n < 30; i++)
        argv[n++] = extra[i];
    argv[n] = NULL;
    proc_daemon d;
    if (proc_lugred_start(&d, LUGRED_PATH, "warn", argv, NULL, 10) != 0) {
        fprintf(stderr, "no readiness line from lugred\n");
        return -1;
    }
    close(d.out_fd); /* read only for its readiness line */
    f->pid = d.pid;
    memcpy(f->rpc, d.rpc, sizeof f->rpc);
    memcpy(f->pub, d.pub, sizeof f->pub);
    return 0;
}

/* SIGTERM ends lugred cleanly with status 0, promptly; returns 0 when it did. */
static int reap(pid_t pid)
{
    kill(pid, SIGTERM);
    int status = -1;
    double deadline = now_ms() + 20000; /* generous: a loaded machine under ASan is slow */
    pid_t w = 0;
    while ((w = waitpid(pid, &status, WNOHANG)) == 0 && now_ms() < deadline)
        sleep_ms(10);
    if (w == 0) {
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
        fprintf(stderr, "lugred did not stop on SIGTERM\n");
        return -1;
    }
    return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? 0 : -1;
}

static int start_process(void **state)
{
    fixture *f = calloc(1, sizeof *f);
    if (spawn(f, NULL) != 0) {
        free(f);
        return -1;
    }
    f->ctx = zmq_ctx_new();
    f->req = open_req(f, TIMEOUT_MS);
    *state = f;
    return 0;
}

static int stop_process(void **state)
{
    fixture *f = *state;
    close_all_socks(f); /* f->req, and any a failed test left open */
    zmq_ctx_term(f->ctx);
    int rc = reap(f->pid);
    free(f);
    return rc;
}

static void *s_serve(void *arg)
{
    fixture *f = arg;
    int rc = lugre_server_run(f->srv);
    return (void *)(intptr_t)rc;
}

static int s_start_inproc(void **state, uint32_t spin_us)
{
    fixture *f = calloc(1, sizeof *f);
    f->ctx = zmq_ctx_new();
    lugre_server_config c;
    lugre_server_config_default(&c);
    snprintf(c.rpc_endpoint, sizeof c.rpc_endpoint, "inproc://lugred-test-rpc");
    snprintf(c.pub_endpoint, sizeof c.pub_endpoint, "inproc://lugred-test-pub");
    c.max_message_bytes = MAX_MSG;
    c.log_level = LUGRE_LOG_WARN;
    c.spin_us = spin_us;
    char err[256];
    if (lugre_server_new(&f->srv, &c, f->ctx, err, sizeof err) != 0) {
        fprintf(stderr, "lugre_server_new: %s\n", err);
        return -1;
    }
    snprintf(f->rpc, sizeof f->rpc, "%s", lugre_server_rpc_endpoint(f->srv));
    snprintf(f->pub, sizeof f->pub, "%s", lugre_server_pub_endpoint(f->srv));
    if (pthread_create(&f->thread, NULL, s_serve, f) != 0)
        return -1;
    f->req = open_req(f, TIMEOUT_MS);
    *state = f;
    return 0;
}

static int start_inproc(void **state)
{
    return s_start_inproc(state, 0);
}

/* --spin-us at its largest (a millisecond): with a 1 kHz session the loop spins between all
 * of its steps, so every request below arrives while it spins */
static int start_inproc_spin(void **state)
{
    return s_start_inproc(state, 1000);
}

static int stop_inproc(void **state)
{
    fixture *f = *state;
    close_all_socks(f); /* f->req, and any a failed test left open */
    lugre_server_stop(f->srv);
    void *ret = NULL;
    pthread_join(f->thread, &ret);
    lugre_server_destroy(&f->srv);
    assert_null(f->srv);
    zmq_ctx_term(f->ctx);
    free(f);
    return ret == NULL ? 0 : -1;
}

/* ---- tests ------------------------------------------------------------------------------ */

static void test_hello(void **state)
{
    fixture *f = *state;
    Lugre__V1__Reply *r = do_hello(f, 1);
    assert_ok(r);
    assert_int_equal(r->body_case, LUGRE__V1__REPLY__BODY_HELLO);
    assert_int_equal(r->hello->major, 1);
    assert_non_null(r->hello->limits);
    assert_int_equal(r->hello->limits->max_message_bytes, MAX_MSG);
    assert_true(r->hello->limits->max_steps_per_request > 0);
    assert_string_equal(r->hello->stream_endpoint, f->pub);
    done(r);
    expect_error(do_hello(f, 2), LUGRE__V1__ERROR_CODE__FAILED_PRECONDITION, "major");
}

static void test_create_step_get_destroy(void **state)
{
    fixture *f = *state;
    uint32_t id = create(f, 0);
    Lugre__V1__Reply *r = do_step(f, id, 0, 0, 10);
    assert_ok(r);
    assert_int_equal(r->step->step_index, 10);
    assert_true(fabs(r->step->t - 0.1) < 1e-12);
    assert_non_null(r->step->state);
    assert_true(r->step->state->x > 0); /* pulled at vp = 2 from rest */
    done(r);
    r = do_ref(f, LUGRE__V1__REQUEST__BODY_GET, id);
    assert_ok(r);
    assert_int_equal(r->get->info->id, id);
    assert_string_equal(r->get->info->label, "test");
    assert_int_equal(r->get->info->step_index, 10);
    assert_true(r->get->n_params >= 13);
    assert_int_equal(r->get->counters->steps, 10);
    done(r);
    destroy(f, id);
    expect_error(do_ref(f, LUGRE__V1__REQUEST__BODY_GET, id), LUGRE__V1__ERROR_CODE__NOT_FOUND,
                 "session_id");
    /* ids are never reused */
    uint32_t id2 = create(f, 0);
    assert_true(id2 > id);
    destroy(f, id2);
}

static void test_malformed(void **state)
{
    fixture *f = *state;
    /* garbage bytes */
    static const uint8_t garbage[] = {0xff, 0xff, 0xff, 0xff, 0x0f, 0x42, 0x13, 0x37};
    expect_error(raw_reply(f->req, garbage, sizeof garbage),
                 LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, NULL);
    /* truncated protobuf: a Create cut short inside its label */
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    c.label = (char *)"a label long enough to cut in the middle";
    q.request_id = 77;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &c;
    uint8_t buf[256];
    size_t n = lugre__v1__request__pack(&q, buf);
    expect_error(raw_reply(f->req, buf, n - 10), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, NULL);
    /* an empty frame: a valid empty Request with no body */
    expect_error(raw_reply(f->req, "", 0), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, "body");
    /* a request id with no body */
    Lugre__V1__Request e = LUGRE__V1__REQUEST__INIT;
    e.request_id = 5;
    expect_error(call(f, &e), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, "body");
}

static void test_unknown_fields_and_cases(void **state)
{
    fixture *f = *state;
    /* Hello{major 1, field 99 = 7} and, at the top, field 5 = "x": both ignored. The bytes are
     * written by hand; a Hello{major 1} alone would pack as "52 02 08 01". */
    uint8_t msg[128];
    size_t k = 0;
    msg[k++] = 0x08; /* request_id = 9001 (varint) */
    msg[k++] = 0xA9;
    msg[k++] = 0x46;
    msg[k++] = 0x2A; /* field 5, length-delimited */
    msg[k++] = 1;
    msg[k++] = 'x';
    msg[k++] = 0x52; /* field 10 (hello), length-delimited */
    msg[k++] = 5;
    msg[k++] = 0x08; /* major = 1 */
    msg[k++] = 1;
    msg[k++] = 0x98; /* field 99, varint: tag (99 << 3) = 792 = 0x98 0x06 */
    msg[k++] = 0x06;
    msg[k++] = 7;
    Lugre__V1__Reply *r = raw_reply(f->req, msg, k);
    assert_ok(r);
    assert_int_equal(r->request_id, 9001);
    assert_int_equal(r->body_case, LUGRE__V1__REPLY__BODY_HELLO);
    done(r);
    /* a body case this server does not know (field 99, an empty message) */
    uint8_t unk[] = {0x08, 0x07, 0x9A, 0x06, 0x00};
    r = raw_reply(f->req, unk, sizeof unk);
    assert_int_equal(r->request_id, 7);
    expect_error(r, LUGRE__V1__ERROR_CODE__UNIMPLEMENTED, "body");
}

static void test_huge_counts_and_bad_values(void **state)
{
    fixture *f = *state;
    uint32_t id = create(f, 0);
    expect_error(do_step(f, id, 0, 0, 1000000000u), LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED,
                 "count");
    expect_error(do_step(f, id, 0, 0, 0), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, "count");
    /* NaN and Inf inputs */
    double bad[] = {NAN, INFINITY, -INFINITY};
    for (size_t i = 0; i < 3; i++) {
        Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
        Lugre__V1__SetInputs si = LUGRE__V1__SET_INPUTS__INIT;
        Lugre__V1__Inputs in = LUGRE__V1__INPUTS__INIT;
        in.vp = bad[i];
        si.session_id = id;
        si.inputs = &in;
        q.body_case = LUGRE__V1__REQUEST__BODY_SET_INPUTS;
        q.set_inputs = &si;
        expect_error(call(f, &q), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, "inputs.vp");
    }
    /* a non-finite parameter at Create, and one out of range */
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    Lugre__V1__Param p = LUGRE__V1__PARAM__INIT, *pp = &p;
    p.name = (char *)"sigma0";
    p.value = INFINITY;
    c.n_params = 1;
    c.params = &pp;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &c;
    expect_error(call(f, &q), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, "params.sigma0");
    p.value = -1;
    expect_error(call_new(f, &q), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, "params.sigma0");
    p.name = (char *)"no_such_param";
    expect_error(call_new(f, &q), LUGRE__V1__ERROR_CODE__NOT_FOUND, "params.no_such_param");
    /* solver settings */
    Lugre__V1__SolverSettings so = LUGRE__V1__SOLVER_SETTINGS__INIT;
    so.dt = NAN;
    c.n_params = 0;
    c.params = NULL;
    c.solver = &so;
    expect_error(call_new(f, &q), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, "solver.dt");
    so.dt = -1;
    expect_error(call_new(f, &q), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, "solver.dt");
    /* Run until NaN */
    expect_error(do_run(f, f->req, id, NAN, 0), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, "until");
    /* the session is untouched by all of it */
    assert_int_equal(session_step(f, id), 0);
    destroy(f, id);
}

static void test_unknown_sessions(void **state)
{
    fixture *f = *state;
    expect_error(do_ref(f, LUGRE__V1__REQUEST__BODY_GET, 999999), LUGRE__V1__ERROR_CODE__NOT_FOUND,
                 "session_id");
    expect_error(do_step(f, 4000000000u, 0, 0, 1), LUGRE__V1__ERROR_CODE__NOT_FOUND, "session_id");
    expect_error(do_ref(f, LUGRE__V1__REQUEST__BODY_DESTROY, 0),
                 LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, "session_id");
}

static void test_exactly_once_step(void **state)
{
    fixture *f = *state;
    uint32_t id = create(f, 0);
    Lugre__V1__Reply *a = do_step(f, id, 4242, 0, 5);
    assert_ok(a);
    assert_int_equal(a->step->step_index, 5);
    /* the retry: same request id, same expected step -> the same reply, no second stepping */
    Lugre__V1__Reply *b = do_step(f, id, 4242, 0, 5);
    assert_ok(b);
    assert_int_equal(b->step->step_index, 5);
    assert_true(a->step->state->x == b->step->state->x);
    done(a);
    done(b);
    assert_int_equal(session_step(f, id), 5);
    /* a new request that believes in a stale index */
    Lugre__V1__Reply *c = do_step(f, id, 4243, 0, 5);
    assert_error(c, LUGRE__V1__ERROR_CODE__FAILED_PRECONDITION, "expected_step");
    assert_int_equal(c->error->current_step, 5);
    done(c);
    Lugre__V1__Reply *d = do_step(f, id, 4244, 5, 1);
    assert_ok(d);
    assert_int_equal(d->step->step_index, 6);
    done(d);
    destroy(f, id);
}

static void test_late_subscriber_fills_gap(void **state)
{
    fixture *f = *state;
    uint32_t id = create(f, 1); /* streaming, 16 samples per batch */
    /* steps nobody hears */
    uint64_t step = step_ok(f, f->req, id, 0, 100);
    void *sub = open_sock(f, ZMQ_SUB);
    char topic[32];
    snprintf(topic, sizeof topic, "s/%u/", id);
    zmq_setsockopt(sub, ZMQ_SUBSCRIBE, topic, strlen(topic));
    int to = 200;
    zmq_setsockopt(sub, ZMQ_RCVTIMEO, &to, sizeof to);
    assert_int_equal(zmq_connect(sub, f->pub), 0);
    /* step until the subscription is live and a batch arrives */
    Lugre__V1__TraceBatch *tb = NULL;
    for (int tries = 0; tries < 100 && !tb; tries++) {
        step = step_ok(f, f->req, id, step, 16);
        char t[32];
        int n = zmq_recv(sub, t, sizeof t, 0);
        if (n < 0)
            continue;
        assert_int_equal(n, (int)strlen(topic));
        assert_memory_equal(t, topic, strlen(topic));
        zmq_msg_t m;
        zmq_msg_init(&m);
        assert_true(zmq_msg_recv(&m, sub, 0) >= 0);
        tb = lugre__v1__trace_batch__unpack(NULL, zmq_msg_size(&m), zmq_msg_data(&m));
        zmq_msg_close(&m);
        assert_non_null(tb);
    }
    assert_non_null(tb);
    assert_int_equal(tb->session_id, id);
    assert_true(tb->first_seq >= 100);
    assert_true(tb->n_t > 0 && tb->n_t == tb->n_x && tb->n_t == tb->n_friction);
    /* fill [0, first_seq) from the ring */
    uint64_t want = tb->first_seq, have = 0;
    double t_prev = 0;
    while (have < want) {
        Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
        Lugre__V1__ReadTrace rt = LUGRE__V1__READ_TRACE__INIT;
        rt.session_id = id;
        rt.from_seq = have;
        rt.max_samples = (uint32_t)(want - have < 50 ? want - have : 50);
        q.body_case = LUGRE__V1__REQUEST__BODY_READ_TRACE;
        q.read_trace = &rt;
        Lugre__V1__Reply *r = call(f, &q);
        assert_ok(r);
        const Lugre__V1__TraceBatch *b = r->read_trace->batch;
        assert_int_equal(b->first_seq, have);
        assert_int_equal(b->lost, 0);
        assert_true(b->n_t > 0);
        for (size_t i = 0; i < b->n_t; i++) {
            assert_true(b->t[i] > t_prev); /* consecutive samples */
            t_prev = b->t[i];
        }
        have += b->n_t;
        done(r);
    }
    /* the gap is exactly closed: the ring's sample before the batch is one dt before it */
    assert_true(fabs(tb->t[0] - t_prev - 0.01) < 1e-9);
    lugre__v1__trace_batch__free_unpacked(tb, NULL);
    close_sock(f, sub);
    destroy(f, id);
}

static void test_two_clients_two_sessions(void **state)
{
    fixture *f = *state;
    void *a = open_req(f, TIMEOUT_MS), *b = open_req(f, TIMEOUT_MS);
    uint32_t sa = create_on(f, a, 0, 0, 0.01), sb = create_on(f, b, 0, 0, 0.001);
    uint64_t ka = 0, kb = 0;
    for (int i = 0; i < 20; i++) {
        /* both in flight at once, then both answered */
        Lugre__V1__Request qa, qb;
        Lugre__V1__Step pa, pb;
        step_request(&qa, &pa, sa, 1000 + (uint64_t)i, ka, 3);
        step_request(&qb, &pb, sb, 2000 + (uint64_t)i, kb, 7);
        assert_true(send_request(a, &qa) >= 0);
        assert_true(send_request(b, &qb) >= 0);
        Lugre__V1__Reply *r2 = recv_reply(b);
        assert_non_null(r2);
        Lugre__V1__Reply *r1 = recv_reply(a);
        assert_non_null(r1);
        assert_ok(r1);
        assert_ok(r2);
        assert_int_equal(r1->request_id, 1000 + i);
        assert_int_equal(r2->request_id, 2000 + i);
        ka = r1->step->step_index;
        kb = r2->step->step_index;
        done(r1);
        done(r2);
    }
    assert_int_equal(ka, 60);
    assert_int_equal(kb, 140);
    close_sock(f, a);
    close_sock(f, b);
    destroy(f, sa);
    destroy(f, sb);
}

static void test_run_does_not_block(void **state)
{
    fixture *f = *state;
    uint32_t busy = create(f, 0), other = create(f, 0);
    /* ten million steps: far more than the test waits for */
    assert_int_equal(run_ok(f, busy, 1e5), 10000000u);
    void *b = open_req(f, TIMEOUT_MS);
    double lat[20], worst = 0;
    uint64_t k = 0;
    for (int i = 0; i < 20; i++) {
        double t0 = now_ms();
        k = step_ok(f, b, other, k, 1);
        lat[i] = now_ms() - t0;
        if (lat[i] > worst)
            worst = lat[i];
    }
    /* No timing bound (the machines are shared and noisy): a blocked loop would answer these
     * Steps only after the whole ten-million-step run, so all twenty answered with the run
     * still short of its end (at < 10000000, checked below) is the proof. */
    print_message("steps beside a Run: worst %.1f ms of 20\n", worst);
    /* the Run advances in slices between turns, and a turn answers up to MAX_PER_TURN (64)
     * requests that are waiting: over inproc the twenty Steps can all fall in the turn before
     * the Run's first slice, so its advance is waited for (a deadline, not a speed bound) */
    uint64_t at = session_step(f, busy);
    for (double deadline = now_ms() + 30000; at == 0 && now_ms() < deadline;)
        sleep_ms(2), at = session_step(f, busy);
    assert_true(at > 0);
    assert_true(at < 10000000u);
    expect_error(do_step(f, busy, 0, at, 1), LUGRE__V1__ERROR_CODE__FAILED_PRECONDITION, NULL);
    expect_ok(do_run(f, f->req, busy, 0, 1));
    Lugre__V1__Reply *r = do_ref(f, LUGRE__V1__REQUEST__BODY_GET, busy);
    assert_ok(r);
    assert_false(r->get->info->running);
    assert_true(r->get->info->step_index < 10000000u);
    done(r);
    close_sock(f, b);
    destroy(f, busy);
    destroy(f, other);
}

static void test_run_to_completion(void **state)
{
    fixture *f = *state;
    uint32_t id = create(f, 0);
    assert_int_equal(run_ok(f, id, 2.0), 200);
    double deadline = now_ms() + 30000; /* a deadline, not a speed bound */
    while (session_step(f, id) < 200 && now_ms() < deadline)
        sleep_ms(2);
    Lugre__V1__Reply *r = do_ref(f, LUGRE__V1__REQUEST__BODY_GET, id);
    assert_ok(r);
    assert_int_equal(r->get->info->step_index, 200);
    assert_false(r->get->info->running);
    done(r);
    destroy(f, id);
}

static void test_oversized(void **state)
{
    fixture *f = *state;
    /* above the limit: a typed error */
    size_t n = MAX_MSG + 100;
    uint8_t *big = calloc(1, n);
    expect_error(raw_reply(f->req, big, n), LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED, NULL);
    free(big);
    if (strncmp(f->rpc, "tcp://", 6) == 0) {
        /* far above: libzmq drops the connection, no reply; the daemon is fine */
        void *s = open_req(f, 500);
        n = 3 * MAX_MSG;
        big = calloc(1, n);
        assert_null(raw_call(s, big, n));
        free(big);
        close_sock(f, s);
    }
    expect_ok(do_hello(f, 1));
}

static void test_wrong_frame_count(void **state)
{
    fixture *f = *state;
    void *d = open_sock(f, ZMQ_DEALER);
    int to = TIMEOUT_MS, linger = 0;
    zmq_setsockopt(d, ZMQ_RCVTIMEO, &to, sizeof to);
    zmq_setsockopt(d, ZMQ_LINGER, &linger, sizeof linger);
    assert_int_equal(zmq_connect(d, f->rpc), 0);
    /* [empty][a][b]: two request frames */
    zmq_send(d, "", 0, ZMQ_SNDMORE);
    zmq_send(d, "a", 1, ZMQ_SNDMORE);
    zmq_send(d, "b", 1, 0);
    expect_error(dealer_reply(d, 1), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, "frames");
    /* [empty] alone: no request frame */
    zmq_send(d, "", 0, 0);
    expect_error(dealer_reply(d, 1), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, "frames");
    /* a DEALER that skips the delimiter gets its reply the same way */
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Stats st = LUGRE__V1__STATS__INIT;
    q.request_id = 31;
    q.body_case = LUGRE__V1__REQUEST__BODY_STATS;
    q.stats = &st;
    send_request(d, &q);
    Lugre__V1__Reply *r = dealer_reply(d, 0);
    assert_ok(r);
    assert_int_equal(r->body_case, LUGRE__V1__REPLY__BODY_STATS);
    assert_true(r->stats->requests > 0);
    done(r);
    close_sock(f, d);
}

static void test_snapshot_fork(void **state)
{
    fixture *f = *state;
    uint32_t id = create(f, 0);
    expect_ok(do_step(f, id, 0, 0, 50));
    Lugre__V1__Reply *r = do_ref(f, LUGRE__V1__REQUEST__BODY_SNAPSHOT, id);
    assert_ok(r);
    assert_int_equal(r->snapshot->step_index, 50);
    ProtobufCBinaryData blob = r->snapshot->snapshot;
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Restore rs = LUGRE__V1__RESTORE__INIT;
    rs.snapshot = blob;
    rs.label = (char *)"fork";
    q.body_case = LUGRE__V1__REQUEST__BODY_RESTORE;
    q.restore = &rs;
    Lugre__V1__Reply *rr = call(f, &q);
    assert_ok(rr);
    uint32_t fork = rr->restore->info->id;
    assert_true(fork != id);
    assert_int_equal(rr->restore->info->step_index, 50);
    assert_string_equal(rr->restore->info->label, "fork");
    done(rr);
    /* restored in place too, both restart the solver from the same saved state: from there
     * they continue identically (a session that never restarted differs at solver tolerance) */
    rs.session_id = id;
    rr = call_new(f, &q);
    assert_ok(rr);
    assert_int_equal(rr->restore->info->id, id);
    done(rr);
    rs.session_id = 0;
    Lugre__V1__Reply *a = do_step(f, id, 0, 50, 10), *b = do_step(f, fork, 0, 50, 10);
    assert_ok(a);
    assert_ok(b);
    assert_true(a->step->state->x == b->step->state->x);
    assert_true(a->step->state->v == b->step->state->v);
    done(a);
    done(b);
    /* a corrupted blob is refused */
    blob.data[blob.len / 2] ^= 0x55;
    expect_error(call_new(f, &q), LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT, "snapshot");
    done(r);
    destroy(f, id);
    destroy(f, fork);
}

static void test_linearize_and_list(void **state)
{
    fixture *f = *state;
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Linearize li = LUGRE__V1__LINEARIZE__INIT;
    li.preset = (char *)"paper-fig4";
    q.body_case = LUGRE__V1__REQUEST__BODY_LINEARIZE;
    q.linearize = &li;
    Lugre__V1__Reply *r = call(f, &q);
    assert_ok(r);
    assert_int_equal(r->linearize->n_jacobian, 16);
    assert_int_equal(r->linearize->n_eigenvalues, 4);
    assert_int_equal(r->linearize->n_characteristic_polynomial, 4);
    assert_true(fabs(r->linearize->critical_damping - 2 * sqrt(2.0)) < 1e-12);
    done(r);
    uint32_t a = create(f, 0), b = create(f, 0);
    Lugre__V1__Request l = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__List ls = LUGRE__V1__LIST__INIT;
    l.body_case = LUGRE__V1__REQUEST__BODY_LIST;
    l.list = &ls;
    r = call(f, &l);
    assert_ok(r);
    assert_true(r->list->n_sessions >= 2);
    for (size_t i = 1; i < r->list->n_sessions; i++)
        assert_true(r->list->sessions[i - 1]->id < r->list->sessions[i]->id);
    done(r);
    destroy(f, a);
    destroy(f, b);
}

/* ---- --spin-us (the hybrid wait of real-time deployments) ------------------------------- */

/* A REALTIME session at factor (default preset and method) with a step of dt [s]. */
static uint32_t create_rt(fixture *f, double dt, double factor)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    Lugre__V1__SolverSettings so = LUGRE__V1__SOLVER_SETTINGS__INIT;
    so.dt = dt;
    c.solver = &so;
    c.mode = LUGRE__V1__MODE__REALTIME;
    c.realtime_factor = factor;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &c;
    Lugre__V1__Reply *r = call(f, &q);
    assert_ok(r);
    uint32_t id = r->create->info->id;
    done(r);
    return id;
}

/* The loop spins before each deadline of a 1 kHz session, and meanwhile: every request is
 * answered, the session keeps stepping and never takes a step before its deadline (step
 * index n is due at epoch + (n - epoch_step) * dt on the daemon's clock, this process's
 * CLOCK_MONOTONIC), and a Run beside it still runs to its end. */
static void test_spin_steps_at_deadlines(void **state)
{
    fixture *f = *state;
    uint32_t rt = create_rt(f, 1e-3, 1.0), other = create(f, 0), run = create(f, 0);
    assert_int_equal(run_ok(f, run, 2.0), 200);
    void *b = open_req(f, TIMEOUT_MS);
    uint64_t first = UINT64_MAX, last = 0, k = 0;
    for (int i = 0; i < 200; i++) {
        k = step_ok(f, b, other, k, 1); /* a lockstep session's Step, answered */
        Lugre__V1__Reply *r = do_ref(f, LUGRE__V1__REQUEST__BODY_GET, rt);
        double now = now_ms();
        assert_ok(r);
        Lugre__V1__SessionInfo *in = r->get->info;
        assert_true(in->running);
        assert_true(in->realtime_epoch_ms > 0);
        double due = (double)in->realtime_epoch_step +
                     floor((now - in->realtime_epoch_ms) / 1.0 + 1e-6); /* dt 1 ms */
        if ((double)in->step_index > due)
            print_error("step %llu taken before its deadline (due: %.0f)\n",
                        (unsigned long long)in->step_index, due);
        assert_true((double)in->step_index <= due);
        if (first == UINT64_MAX)
            first = in->step_index;
        last = in->step_index;
        done(r);
    }
    assert_int_equal(k, 200);
    double deadline = now_ms() + 30000; /* a deadline, not a speed bound */
    while ((last == first || session_step(f, run) < 200) && now_ms() < deadline) {
        sleep_ms(2);
        last = session_step(f, rt);
    }
    assert_true(last > first);                   /* it stepped meanwhile */
    assert_int_equal(session_step(f, run), 200); /* and the Run ended */
    close_sock(f, b);
    destroy(f, rt);
    destroy(f, other);
    destroy(f, run);
}

/* A session no machine keeps up with (a step every nanosecond) under the spin: it advances
 * and its misses are still counted, in Get and Stats. */
static void test_spin_misses_counted(void **state)
{
    fixture *f = *state;
    uint32_t slow = create_rt(f, 1e-4, 1e5);
    uint64_t misses = 0, steps = 0;
    double deadline = now_ms() + 30000;
    while ((misses == 0 || steps < 20) && now_ms() < deadline) {
        sleep_ms(5);
        Lugre__V1__Reply *r = do_ref(f, LUGRE__V1__REQUEST__BODY_GET, slow);
        assert_ok(r);
        misses = r->get->counters->deadline_misses;
        steps = r->get->info->step_index;
        done(r);
    }
    assert_true(steps >= 20);
    assert_true(misses > 0 && misses <= steps);
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Stats st = LUGRE__V1__STATS__INIT;
    q.body_case = LUGRE__V1__REQUEST__BODY_STATS;
    q.stats = &st;
    Lugre__V1__Reply *r = call(f, &q);
    assert_ok(r);
    assert_true(r->stats->deadline_misses >= misses);
    done(r);
    destroy(f, slow);
}

/* Lazy Pirate by hand against a daemon that drops half its replies on purpose: on a timeout
 * the REQ socket is closed and reopened and the very same bytes are sent again. Every Step is
 * applied exactly once. */
static void test_dropped_replies_retried_once(void **state)
{
    (void)state;
    fixture f = {0};
    const char *extra[] = {"--fault-drop-replies", "0.5", "--fault-seed", "7", NULL};
    assert_int_equal(spawn(&f, extra), 0);
    f.ctx = zmq_ctx_new();
    int retries = 0;
    uint64_t k = 0;
    uint32_t id = 0;
    for (int i = 0; i < 30; i++) {
        Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
        Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
        Lugre__V1__Step st;
        if (i == 0) {
            q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
            q.create = &c;
        } else {
            step_request(&q, &st, id, 0, k, 1);
        }
        q.request_id = 1000 + (uint64_t)i;
        uint8_t buf[64];
        size_t n = lugre__v1__request__pack(&q, buf);
        Lugre__V1__Reply *r = NULL;
        for (int attempt = 0; attempt < 30 && !r; attempt++) {
            void *s = open_req(&f, 150);
            r = raw_call(s, buf, n);
            close_sock(&f, s);
            if (!r)
                retries++;
        }
        assert_non_null(r);
        assert_ok(r);
        assert_int_equal(r->request_id, q.request_id);
        if (i == 0) {
            id = r->create->info->id;
        } else {
            assert_int_equal(r->step->step_index, k + 1);
            k = r->step->step_index;
        }
        done(r);
    }
    assert_true(retries > 0); /* the faults did happen */
    assert_int_equal(k, 29);
    zmq_ctx_term(f.ctx);
    assert_int_equal(reap(f.pid), 0);
}

#define ALL_TESTS                                                                                  \
    cmocka_unit_test(test_hello), cmocka_unit_test(test_create_step_get_destroy),                  \
        cmocka_unit_test(test_malformed), cmocka_unit_test(test_unknown_fields_and_cases),         \
        cmocka_unit_test(test_huge_counts_and_bad_values),                                         \
        cmocka_unit_test(test_unknown_sessions), cmocka_unit_test(test_exactly_once_step),         \
        cmocka_unit_test(test_late_subscriber_fills_gap),                                          \
        cmocka_unit_test(test_two_clients_two_sessions),                                           \
        cmocka_unit_test(test_run_does_not_block), cmocka_unit_test(test_run_to_completion),       \
        cmocka_unit_test(test_oversized), cmocka_unit_test(test_wrong_frame_count),                \
        cmocka_unit_test(test_snapshot_fork), cmocka_unit_test(test_linearize_and_list)

int main(void)
{
    signal(SIGPIPE, SIG_IGN);
    const struct CMUnitTest tests[] = {ALL_TESTS};
    int failed =
        cmocka_run_group_tests_name("lugred process over tcp", tests, start_process, stop_process);
    failed += cmocka_run_group_tests_name("lugre_server in a thread over inproc", tests,
                                          start_inproc, stop_inproc);
    const struct CMUnitTest spin[] = {cmocka_unit_test(test_spin_steps_at_deadlines),
                                      cmocka_unit_test(test_spin_misses_counted)};
    failed += cmocka_run_group_tests_name("lugre_server in a thread with --spin-us 1000", spin,
                                          start_inproc_spin, stop_inproc);
    const struct CMUnitTest faults[] = {cmocka_unit_test(test_dropped_replies_retried_once)};
    failed += cmocka_run_group_tests_name("lugred with dropped replies", faults, NULL, NULL);
    return failed;
}
