/* service_latency.c: see service_latency.h. Requests are packed and sent with libzmq and
 * protobuf-c directly (no client library), the same way as bench_service's step_round_trip,
 * so the figures compare the daemon with a bare echo and nothing else. Steps and echoes
 * alternate in rounds, so that load from elsewhere on the machine hits both alike. */
#include <errno.h>
#include <pthread.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <zmq.h>

#include "bench_proc.h"
#include "lugre/server.h"
#include "lugre/v1/lugre.pb-c.h"
#include "service_latency.h"

#define ROUNDS 10

static double s_us(void)
{
    return now_s() * 1e6;
}

static double s_q(double *v, size_t n, double q)
{
    qsort(v, n, sizeof *v, cmp_dbl);
    return quantile(v, n, q);
}

/* ---- a REQ connection ------------------------------------------------------------------- */

typedef struct s_conn {
    void *ctx, *req;
    int own_ctx;
    int spin; /* wait for replies by polling with ZMQ_DONTWAIT instead of sleeping */
    uint64_t next_id;
    uint8_t *buf;
    size_t cap;
} s_conn;

static void s_conn_open(s_conn *c, void *ctx, const char *ep)
{
    memset(c, 0, sizeof *c);
    c->own_ctx = ctx == NULL;
    c->ctx = ctx ? ctx : zmq_ctx_new();
    c->req = zmq_socket(c->ctx, ZMQ_REQ);
    int to = 30000, linger = 0;
    zmq_setsockopt(c->req, ZMQ_RCVTIMEO, &to, sizeof to);
    zmq_setsockopt(c->req, ZMQ_LINGER, &linger, sizeof linger);
    if (zmq_connect(c->req, ep) != 0)
        die("connect");
    c->cap = 1 << 20;
    c->buf = malloc(c->cap);
}

static void s_conn_close(s_conn *c)
{
    zmq_close(c->req);
    if (c->own_ctx)
        zmq_ctx_term(c->ctx);
    free(c->buf);
}

static int s_recv(s_conn *c, zmq_msg_t *m)
{
    if (!c->spin)
        return zmq_msg_recv(m, c->req, 0);
    double give_up = s_us() + 30e6;
    int rc;
    while ((rc = zmq_msg_recv(m, c->req, ZMQ_DONTWAIT)) < 0 && zmq_errno() == EAGAIN &&
           s_us() < give_up)
        ;
    return rc;
}

/* Sends q, returns the reply (dies on a transport failure); *us the round trip. */
static Lugre__V1__Reply *s_call(s_conn *c, Lugre__V1__Request *q, double *us)
{
    q->request_id = ++c->next_id;
    size_t n = lugre__v1__request__get_packed_size(q);
    if (n > c->cap)
        die("request too large");
    lugre__v1__request__pack(q, c->buf);
    zmq_msg_t m;
    zmq_msg_init(&m);
    double t0 = s_us();
    if (zmq_send(c->req, c->buf, n, 0) < 0 || s_recv(c, &m) < 0)
        die("no reply from lugred");
    if (us)
        *us = s_us() - t0;
    Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, zmq_msg_size(&m), zmq_msg_data(&m));
    zmq_msg_close(&m);
    if (!r)
        die("bad reply");
    if (r->error && r->error->code) {
        fprintf(stderr, "error %d: %s\n", r->error->code, r->error->message);
        die("request failed");
    }
    return r;
}

static uint32_t s_create_dt(s_conn *c, double dt)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create cr = LUGRE__V1__CREATE__INIT;
    Lugre__V1__SolverSettings so = LUGRE__V1__SOLVER_SETTINGS__INIT;
    so.dt = dt; /* 0: the server's default */
    cr.solver = &so;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &cr;
    Lugre__V1__Reply *r = s_call(c, &q, NULL);
    uint32_t id = r->create->info->id;
    lugre__v1__reply__free_unpacked(r, NULL);
    return id;
}

static uint32_t s_create(s_conn *c)
{
    return s_create_dt(c, 0);
}

static void s_destroy(s_conn *c, uint32_t sid)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__SessionRef ref = LUGRE__V1__SESSION_REF__INIT;
    ref.session_id = sid;
    q.body_case = LUGRE__V1__REQUEST__BODY_DESTROY;
    q.destroy = &ref;
    lugre__v1__reply__free_unpacked(s_call(c, &q, NULL), NULL);
}

/* One Step of one dt; returns its round trip [us] and the sizes on the wire. */
static double s_step(s_conn *c, uint32_t sid, uint64_t *step, size_t *req_len, size_t *rep_len)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Step st = LUGRE__V1__STEP__INIT;
    st.session_id = sid;
    st.expected_step = *step;
    st.count = 1;
    q.body_case = LUGRE__V1__REQUEST__BODY_STEP;
    q.step = &st;
    double us;
    Lugre__V1__Reply *r = s_call(c, &q, &us);
    *step = r->step->step_index;
    if (req_len)
        *req_len = lugre__v1__request__get_packed_size(&q);
    if (rep_len)
        *rep_len = lugre__v1__reply__get_packed_size(r);
    lugre__v1__reply__free_unpacked(r, NULL);
    return us;
}

/* ---- 1. batch_step ---------------------------------------------------------------------- */

/* One Step request per session, each waited for; the seconds it took. */
static double s_singles(s_conn *c, const uint32_t *sid, uint64_t *step, unsigned n)
{
    double t0 = now_s();
    for (unsigned i = 0; i < n; i++)
        s_step(c, sid[i], &step[i], NULL, NULL);
    return now_s() - t0;
}

/* One BatchStep of a step for every session; the seconds its round trip took. */
static double s_batch(s_conn *c, const uint32_t *sid, uint64_t *step, Lugre__V1__Step *st,
                      Lugre__V1__Step **sp, unsigned n)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__BatchStep b = LUGRE__V1__BATCH_STEP__INIT;
    for (unsigned i = 0; i < n; i++) {
        lugre__v1__step__init(&st[i]);
        st[i].session_id = sid[i];
        st[i].expected_step = step[i];
        st[i].count = 1;
        sp[i] = &st[i];
    }
    b.n_steps = n;
    b.steps = sp;
    q.body_case = LUGRE__V1__REQUEST__BODY_BATCH_STEP;
    q.batch_step = &b;
    double t0 = now_s();
    Lugre__V1__Reply *rep = s_call(c, &q, NULL);
    double t1 = now_s();
    if (!rep->batch_step || rep->batch_step->n_results != n || rep->batch_step->failed)
        die("batch step failed");
    for (unsigned i = 0; i < n; i++)
        step[i] = rep->batch_step->results[i]->step->step_index;
    lugre__v1__reply__free_unpacked(rep, NULL);
    return t1 - t0;
}

void bench_batch_step(const char *rpc, unsigned sessions, unsigned rounds, double dt,
                      unsigned batch_threads)
{
    s_conn c;
    s_conn_open(&c, NULL, rpc);
    uint32_t *sid = calloc(sessions, sizeof *sid);
    uint64_t *step = calloc(sessions, sizeof *step);
    Lugre__V1__Step *st = calloc(sessions, sizeof *st);
    Lugre__V1__Step **sp = calloc(sessions, sizeof *sp);
    if (!sid || !step || !st || !sp)
        die("out of memory");
    for (unsigned i = 0; i < sessions; i++)
        sid[i] = s_create_dt(&c, dt);
    double single_s = 0, batch_s = 0;
    uint64_t single_steps = 0, batch_steps = 0;
    /* Each round takes every session two steps, one each way, and the way that goes first
     * alternates: the integrator's cost per step alternates too (at dt 1 ms CVODE's internal
     * step spans about two output steps, so every other one is an interpolation), and a fixed
     * order would hand one way all the cheap steps. */
    for (unsigned r = 0; r < 2 * rounds + 2; r++) { /* rounds 0 and 1 warm up */
        int batch_first = r & 1;
        double ts = 0, tb = 0;
        for (int way = 0; way < 2; way++) {
            if (way == batch_first)
                ts = s_singles(&c, sid, step, sessions);
            else
                tb = s_batch(&c, sid, step, st, sp, sessions);
        }
        if (r < 2)
            continue;
        single_s += ts;
        single_steps += sessions;
        batch_s += tb;
        batch_steps += sessions;
    }
    for (unsigned i = 0; i < sessions; i++)
        s_destroy(&c, sid[i]);
    double bps = (double)batch_steps / batch_s, sps = (double)single_steps / single_s;
    printf("{\"bench\":\"batch_step\",\"sessions\":%u,\"batch_threads\":%u,"
           "\"preset\":\"paper-fig4\",\"dt\":%g,"
           "\"rounds\":%u,\"session_steps_per_s\":%.0f,\"single_step_session_steps_per_s\":%.0f,"
           "\"ratio\":%.2f,\"batch_ms\":%.3f,\"target_ratio\":20,\"pass\":%s}\n",
           sessions, batch_threads, dt, 2 * rounds, bps, sps, bps / sps,
           1e3 * batch_s / (2 * rounds), bps / sps >= 20 ? "true" : "false");
    fflush(stdout);
    free(sid), free(step), free(st), free(sp);
    s_conn_close(&c);
}

/* ---- 2. gaps and transports ------------------------------------------------------------- */

/* A bare REP echo: replies reply_len bytes to every request; in a child process for tcp and
 * ipc, in a thread of this process (same context) for inproc. */
typedef struct s_echo {
    void *ctx, *rep;
    size_t reply_len;
    pthread_t th;
    pid_t pid;
    char ep[256];
} s_echo;

static void s_echo_loop(void *rep, size_t reply_len)
{
    char *reply = calloc(1, reply_len + 1), buf[4096];
    for (;;) { /* an empty request is the last (the thread's stop) */
        int n = zmq_recv(rep, buf, sizeof buf, 0);
        if (n < 0 || zmq_send(rep, reply, reply_len, 0) < 0 || n == 0)
            break;
    }
    free(reply);
}

static void *s_echo_thread(void *arg)
{
    s_echo *e = arg;
    s_echo_loop(e->rep, e->reply_len);
    return NULL;
}

static void s_echo_start(s_echo *e, void *ctx, const char *bind_ep, size_t reply_len)
{
    memset(e, 0, sizeof *e);
    e->reply_len = reply_len;
    if (ctx) { /* inproc: a thread */
        e->ctx = ctx;
        e->rep = zmq_socket(ctx, ZMQ_REP);
        if (zmq_bind(e->rep, bind_ep) != 0)
            die("echo bind");
        snprintf(e->ep, sizeof e->ep, "%s", bind_ep);
        pthread_create(&e->th, NULL, s_echo_thread, e);
        return;
    }
    int fds[2];
    if (pipe(fds) != 0)
        die("pipe");
    e->pid = fork();
    if (e->pid == 0) {
        close(fds[0]);
        void *cx = zmq_ctx_new(), *rep = zmq_socket(cx, ZMQ_REP);
        if (zmq_bind(rep, bind_ep) != 0)
            _exit(1);
        char ep[256];
        size_t n = sizeof ep;
        zmq_getsockopt(rep, ZMQ_LAST_ENDPOINT, ep, &n);
        dprintf(fds[1], "%s\n", ep);
        close(fds[1]);
        s_echo_loop(rep, reply_len);
        _exit(0);
    }
    close(fds[1]);
    ssize_t k = read(fds[0], e->ep, sizeof e->ep - 1);
    close(fds[0]);
    if (k <= 0)
        die("echo did not start");
    e->ep[k] = '\0';
    e->ep[strcspn(e->ep, "\n")] = '\0';
}

static void s_echo_stop(s_echo *e)
{
    if (e->pid > 0) {
        kill(e->pid, SIGTERM);
        waitpid(e->pid, NULL, 0);
    } else if (e->rep) { /* a socket belongs to its thread: ask it to end, then close */
        void *req = zmq_socket(e->ctx, ZMQ_REQ);
        zmq_connect(req, e->ep);
        zmq_send(req, "", 0, 0);
        char b[8];
        zmq_recv(req, b, sizeof b, 0);
        zmq_close(req);
        pthread_join(e->th, NULL);
        zmq_close(e->rep);
    }
}

static double s_echo_rtt(s_conn *c, size_t req_len)
{
    static uint8_t msg[4096];
    zmq_msg_t m;
    zmq_msg_init(&m);
    double t0 = s_us();
    if (zmq_send(c->req, msg, req_len, 0) < 0 || s_recv(c, &m) < 0)
        die("echo");
    double us = s_us() - t0;
    zmq_msg_close(&m);
    return us;
}

static void s_idle(double gap_ms)
{
    if (gap_ms <= 0)
        return;
    sleep_s(gap_ms * 1e-3);
}

/* Step round trips on daemon_ep beside echo round trips on echo_ep, gap_ms of idle time
 * before each; one JSON line. */
static void s_pair(const char *bench, const char *transport, void *ctx, const char *daemon_ep,
                   const char *echo_ep, double gap_ms, int spin, size_t n)
{
    s_conn d, e;
    s_conn_open(&d, ctx, daemon_ep);
    s_conn_open(&e, ctx, echo_ep);
    d.spin = e.spin = spin;
    uint32_t sid = s_create(&d);
    uint64_t step = 0;
    size_t req_len = 0, rep_len = 0;
    for (int i = 0; i < 50; i++) /* warm up */
        s_step(&d, sid, &step, &req_len, &rep_len), s_echo_rtt(&e, req_len);
    size_t per = n / ROUNDS;
    n = per * ROUNDS;
    double *lat = malloc(n * sizeof *lat), *bare = malloc(n * sizeof *bare);
    for (int r = 0; r < ROUNDS; r++) {
        for (size_t i = 0; i < per; i++) {
            s_idle(gap_ms);
            lat[r * per + i] = s_step(&d, sid, &step, NULL, NULL);
        }
        for (size_t i = 0; i < per; i++) {
            s_idle(gap_ms);
            bare[r * per + i] = s_echo_rtt(&e, req_len);
        }
    }
    s_destroy(&d, sid);
    double med = s_q(lat, n, 0.5), p99 = s_q(lat, n, 0.99);
    double bmed = s_q(bare, n, 0.5), bp99 = s_q(bare, n, 0.99);
    printf("{\"bench\":\"%s\",\"transport\":\"%s\",\"gap_ms\":%g,\"client_wait\":\"%s\","
           "\"n\":%zu,\"request_bytes\":%zu,\"reply_bytes\":%zu,\"median_us\":%.2f,"
           "\"p99_us\":%.2f,\"bare_median_us\":%.2f,\"bare_p99_us\":%.2f,\"ratio_median\":%.3f,"
           "\"ratio_p99\":%.3f}\n",
           bench, transport, gap_ms, spin ? "spin" : "block", n, req_len, rep_len, med, p99, bmed,
           bp99, med / bmed, p99 / bp99);
    fflush(stdout);
    free(lat);
    free(bare);
    s_conn_close(&d);
    s_conn_close(&e);
}

/* The embedded server (what `lugre` runs without --server) in a thread, on inproc://. */
static lugre_server_thread *s_embedded_start(void *ctx)
{
    lugre_server_config cfg;
    lugre_server_config_default(&cfg);
    snprintf(cfg.rpc_endpoint, sizeof cfg.rpc_endpoint, "inproc://bench-rpc");
    snprintf(cfg.pub_endpoint, sizeof cfg.pub_endpoint, "inproc://bench-pub");
    cfg.log_level = LUGRE_LOG_ERROR;
    char err[512];
    lugre_server_thread *t = NULL;
    if (lugre_server_thread_start(&t, &cfg, ctx, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "bench_service: embedded server: %s\n", err);
        die("embedded server");
    }
    return t;
}

void bench_gapped_and_transports(const char *lugred_path, const char *tcp_rpc, size_t n)
{
    /* the reply of a Step, for the echoes */
    s_conn probe;
    s_conn_open(&probe, NULL, tcp_rpc);
    uint32_t sid = s_create(&probe);
    uint64_t step = 0;
    size_t req_len = 0, rep_len = 0;
    s_step(&probe, sid, &step, &req_len, &rep_len);
    s_destroy(&probe, sid);
    s_conn_close(&probe);
    /* tcp loopback: the daemon given, an echo process */
    s_echo tcp;
    s_echo_start(&tcp, NULL, "tcp://127.0.0.1:*", rep_len);
    /* ipc: a second lugred and an echo process on ipc:// */
    char ipc_rpc[128], ipc_pub[128], ipc_echo[128];
    snprintf(ipc_rpc, sizeof ipc_rpc, "ipc:///tmp/bench-lugred-%d.rpc", (int)getpid());
    snprintf(ipc_pub, sizeof ipc_pub, "ipc:///tmp/bench-lugred-%d.pub", (int)getpid());
    snprintf(ipc_echo, sizeof ipc_echo, "ipc:///tmp/bench-echo-%d", (int)getpid());
    const char *const extra[] = {"--log-level", "warn", "--rpc", ipc_rpc, "--pub", ipc_pub, NULL};
    daemon_proc ipcd;
    start_lugred(&ipcd, lugred_path, extra);
    s_echo ipc;
    s_echo_start(&ipc, NULL, ipc_echo, rep_len);
    /* inproc: the embedded server and an echo thread in one context */
    void *ctx = zmq_ctx_new();
    lugre_server_thread *emb = s_embedded_start(ctx);
    s_echo inp;
    s_echo_start(&inp, ctx, "inproc://bench-echo", rep_len);

    s_pair("step_round_trip_gapped", "tcp-loopback", NULL, tcp_rpc, tcp.ep, 1, 0, n / 4);
    s_pair("step_round_trip_gapped", "tcp-loopback", NULL, tcp_rpc, tcp.ep, 1, 1, n / 4);
    s_pair("step_round_trip_gapped", "ipc", NULL, ipcd.rpc, ipc.ep, 1, 0, n / 4);
    s_pair("step_round_trip_gapped", "inproc", ctx, "inproc://bench-rpc", inp.ep, 1, 0, n / 4);
    s_pair("step_round_trip_transport", "tcp-loopback", NULL, tcp_rpc, tcp.ep, 0, 0, n);
    s_pair("step_round_trip_transport", "ipc", NULL, ipcd.rpc, ipc.ep, 0, 0, n);
    s_pair("step_round_trip_transport", "inproc", ctx, "inproc://bench-rpc", inp.ep, 0, 0, n);

    s_echo_stop(&inp);
    (void)lugre_server_thread_stop(&emb);
    zmq_ctx_term(ctx);
    s_echo_stop(&ipc);
    stop_lugred(&ipcd, 0);
    s_echo_stop(&tcp);
    unlink(ipc_rpc + 6);
    unlink(ipc_pub + 6);
    unlink(ipc_echo + 6);
}
