/* bench_service.c: lugred's service figures, each printed as one JSON line, every baseline
 * run in the same invocation:
 *   1. step_round_trip   one Step of one dt (reply with the state) over TCP loopback against a
 *                        bare libzmq REQ/REP echo with the same request and reply sizes
 *                        (target: median at most 1.3 times the bare median)
 *   2. stream_throughput one free-running session (Run) to one SUB: samples/s delivered and
 *                        gaps (target: >= 1e6 samples/s, no gaps)
 *   3. sessions_10k      10,000 sessions without streaming in one daemon: resident-set growth
 *                        per session (target <= 16 KiB), ring memory counted apart, and Step
 *                        latency to a random one of them against the same with one session
 *   4. session_memory_parts  where a session's bytes go: the SUNDIALS pieces one simulator
 *                        holds, measured in this process
 *   5. batch_step, step_round_trip_gapped, step_round_trip_transport  (service_latency.c)
 *   6. tenancy           real time, lockstep Steps and batch work of different clients on one
 *                        daemon, and the fair share between clients (bench_tenancy.c)
 * The daemon is the built lugred binary, started as a separate process on free loopback
 * ports; the echo baseline is a separate process too. Usage: bench_service [--quick]
 * [--lugred PATH]. */
#define _GNU_SOURCE /* sched_getaffinity */
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <zmq.h>

#include "bench_proc.h"
#include "bench_tenancy.h"
#include "support/clock.h"
#include "support/fs.h"
#include "service_latency.h"
#include "lugre/sim.h"
#include "opt.h"
#include "lugre/v1/lugre.pb-c.h"

#ifndef LUGRED_PATH
#define LUGRED_PATH "lugred"
#endif

static double now_us(void)
{
    return 1e6 * now_s();
}

/* The q-quantile of v, sorting v first. */
static double sorted_q(double *v, size_t n, double q)
{
    qsort(v, n, sizeof *v, cmp_dbl);
    return quantile(v, n, q);
}

/* ---- processes -------------------------------------------------------------------------- */

/* lugred with room for the 10,000 sessions of sessions_10k, logging warnings only, its
 * BatchStep on batch_threads threads ("0": one per CPU, its default). */
static void start_service_lugred(daemon_proc *d, const char *path, const char *batch_threads)
{
    const char *const extra[] = {"--log-level",
                                 "warn",
                                 "--max-sessions",
                                 "30000",
                                 "--max-sessions-per-client",
                                 "30000",
                                 "--batch-threads",
                                 batch_threads,
                                 NULL};
    start_lugred(d, path, extra);
}

/* What --batch-threads 0 resolves to in a daemon started from here (it inherits our mask). */
static unsigned s_cpus(void)
{
    cpu_set_t set;
    unsigned n = sched_getaffinity(0, sizeof set, &set) == 0 ? (unsigned)CPU_COUNT(&set) : 1;
    return n < 1 ? 1 : n > 64 ? 64 : n;
}

/* batch_step at dt 1 ms and 10 ms, against a daemon with one batch thread (the baseline of
 * what the threads add) and against the default one at rpc. */
static void s_batch_steps(const char *path, const char *rpc, unsigned rounds)
{
    daemon_proc one;
    start_service_lugred(&one, path, "1");
    for (int k = 0; k < 2; k++) {
        double dt = k ? 1e-2 : 1e-3;
        bench_batch_step(one.rpc, 1000, rounds, dt, 1);
        bench_batch_step(rpc, 1000, rounds, dt, s_cpus());
    }
    stop_lugred(&one, 0);
}

static void stop_proc(pid_t pid)
{
    kill(pid, SIGTERM);
    int st;
    waitpid(pid, &st, 0);
}

static long self_rss(void)
{
    long pages = 0, res = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (f) {
        if (fscanf(f, "%ld %ld", &pages, &res) != 2)
            res = 0;
        fclose(f);
    }
    return res * sysconf(_SC_PAGESIZE);
}

/* A bare REP echo in its own process: replies reply_len bytes to every request. */
static pid_t start_echo(size_t reply_len, char *endpoint, size_t eplen)
{
    int fds[2];
    if (pipe(fds) != 0)
        die("pipe");
    pid_t pid = fork();
    if (pid == 0) {
        close(fds[0]);
        void *ctx = zmq_ctx_new(), *rep = zmq_socket(ctx, ZMQ_REP);
        if (zmq_bind(rep, "tcp://127.0.0.1:*") != 0)
            _exit(1);
        char ep[256];
        size_t n = sizeof ep;
        zmq_getsockopt(rep, ZMQ_LAST_ENDPOINT, ep, &n);
        dprintf(fds[1], "%s\n", ep);
        close(fds[1]);
        char *reply = calloc(1, reply_len + 1), buf[4096];
        for (;;) {
            if (zmq_recv(rep, buf, sizeof buf, 0) < 0)
                _exit(0);
            zmq_send(rep, reply, reply_len, 0);
        }
    }
    close(fds[1]);
    char line[300];
    if (fs_read_line(fds[0], line, sizeof line, 5.0) != 0)
        die("echo did not start");
    close(fds[0]);
    snprintf(endpoint, eplen, "%.255s", line);
    return pid;
}

/* ---- requests --------------------------------------------------------------------------- */

typedef struct client {
    void *ctx, *req;
    uint64_t next_id;
    uint8_t buf[1 << 16];
} client;

static void client_open(client *c, const char *ep)
{
    c->ctx = zmq_ctx_new();
    c->req = zmq_socket(c->ctx, ZMQ_REQ);
    int to = 30000, linger = 0;
    zmq_setsockopt(c->req, ZMQ_RCVTIMEO, &to, sizeof to);
    zmq_setsockopt(c->req, ZMQ_LINGER, &linger, sizeof linger);
    if (zmq_connect(c->req, ep) != 0)
        die("connect");
}

static void client_close(client *c)
{
    zmq_close(c->req);
    zmq_ctx_term(c->ctx);
}

static Lugre__V1__Reply *call(client *c, Lugre__V1__Request *q)
{
    q->request_id = ++c->next_id;
    size_t n = lugre__v1__request__pack(q, c->buf);
    if (zmq_send(c->req, c->buf, n, 0) < 0)
        die("send");
    zmq_msg_t m;
    zmq_msg_init(&m);
    if (zmq_msg_recv(&m, c->req, 0) < 0)
        die("no reply from lugred");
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

static uint32_t create(client *c, int stream, uint32_t batch, double dt)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create cr = LUGRE__V1__CREATE__INIT;
    Lugre__V1__StreamSettings st = LUGRE__V1__STREAM_SETTINGS__INIT;
    Lugre__V1__SolverSettings so = LUGRE__V1__SOLVER_SETTINGS__INIT;
    st.enabled = stream;
    st.batch_samples = batch;
    so.dt = dt;
    cr.stream = &st;
    cr.solver = &so;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &cr;
    Lugre__V1__Reply *r = call(c, &q);
    uint32_t id = r->create->info->id;
    lugre__v1__reply__free_unpacked(r, NULL);
    return id;
}

static void pack_step(Lugre__V1__Request *q, Lugre__V1__Step *s, uint32_t sid, uint64_t expected)
{
    lugre__v1__request__init(q);
    lugre__v1__step__init(s);
    s->session_id = sid;
    s->expected_step = expected;
    s->count = 1;
    q->body_case = LUGRE__V1__REQUEST__BODY_STEP;
    q->step = s;
}

/* Median and p99 of n Step round trips; sids[i % nsid] picks the session, with its own
 * expected step index in steps[]. */
static size_t s_req_len, s_rep_len; /* sizes seen by the last step_latency_into() */

static void step_latency_into(client *c, const uint32_t *sids, uint64_t *steps, size_t nsid,
                              size_t n, double *lat)
{
    static uint64_t x = 0x853c49e6748fea9bull;
    for (size_t i = 0; i < n; i++) {
        size_t k = 0;
        if (nsid > 1) {
            x ^= x << 13, x ^= x >> 7, x ^= x << 17;
            k = (size_t)(x % nsid);
        }
        Lugre__V1__Request q;
        Lugre__V1__Step s;
        pack_step(&q, &s, sids[k], steps[k]);
        q.request_id = ++c->next_id;
        size_t len = lugre__v1__request__pack(&q, c->buf);
        double t0 = now_us();
        zmq_send(c->req, c->buf, len, 0);
        zmq_msg_t m;
        zmq_msg_init(&m);
        if (zmq_msg_recv(&m, c->req, 0) < 0)
            die("no reply");
        lat[i] = now_us() - t0;
        Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, zmq_msg_size(&m), zmq_msg_data(&m));
        if (!r || (r->error && r->error->code))
            die("step failed");
        steps[k] = r->step->step_index;
        s_req_len = len;
        s_rep_len = zmq_msg_size(&m);
        lugre__v1__reply__free_unpacked(r, NULL);
        zmq_msg_close(&m);
    }
}

static void step_latency(client *c, const uint32_t *sids, uint64_t *steps, size_t nsid, size_t n,
                         double *median, double *p99, size_t *req_len, size_t *rep_len)
{
    double *lat = malloc(n * sizeof *lat);
    step_latency_into(c, sids, steps, nsid, n, lat);
    if (req_len)
        *req_len = s_req_len;
    if (rep_len)
        *rep_len = s_rep_len;
    *median = sorted_q(lat, n, 0.5);
    *p99 = sorted_q(lat, n, 0.99);
    free(lat);
}

/* ---- 1. step round trip ----------------------------------------------------------------- */

/* Bare echo round trips of req_len bytes, into lat[]. */
static void echo_latency(void *req, size_t req_len, double *lat, size_t n)
{
    uint8_t msg[256] = {0}, rbuf[4096];
    for (size_t i = 0; i < n; i++) {
        double t0 = now_us();
        zmq_send(req, msg, req_len, 0);
        if (zmq_recv(req, rbuf, sizeof rbuf, 0) < 0)
            die("echo");
        lat[i] = now_us() - t0;
    }
}

/* Steps and echoes alternate in rounds, so load from elsewhere on the machine hits both
 * alike. */
static void bench_round_trip(client *c, size_t n)
{
    enum { ROUNDS = 20 };
    uint32_t sid = create(c, 0, 0, 0);
    uint64_t step = 0;
    size_t req_len = 0, rep_len = 0;
    double med, p99;
    step_latency(c, &sid, &step, 1, n / 10, &med, &p99, &req_len, &rep_len); /* warm up */
    char ep[256];
    pid_t echo = start_echo(rep_len, ep, sizeof ep);
    void *ctx = zmq_ctx_new(), *req = zmq_socket(ctx, ZMQ_REQ);
    zmq_connect(req, ep);
    double *bare = malloc(n * sizeof *bare), *lat = malloc(n * sizeof *lat);
    echo_latency(req, req_len, bare, n / 10); /* warm up */
    size_t per = n / ROUNDS;
    for (int r = 0; r < ROUNDS; r++) {
        step_latency_into(c, &sid, &step, 1, per, lat + (size_t)r * per);
        echo_latency(req, req_len, bare + (size_t)r * per, per);
    }
    n = per * ROUNDS;
    med = sorted_q(lat, n, 0.5);
    p99 = sorted_q(lat, n, 0.99);
    double bmed = sorted_q(bare, n, 0.5), bp99 = sorted_q(bare, n, 0.99);
    free(bare);
    free(lat);
    zmq_close(req);
    zmq_ctx_term(ctx);
    stop_proc(echo);
    double ratio = med / bmed;
    printf("{\"bench\":\"step_round_trip\",\"transport\":\"tcp-loopback\",\"n\":%zu,"
           "\"request_bytes\":%zu,\"reply_bytes\":%zu,\"median_us\":%.2f,\"p99_us\":%.2f,"
           "\"bare_median_us\":%.2f,\"bare_p99_us\":%.2f,\"ratio_median\":%.3f,"
           "\"ratio_p99\":%.3f,\"target_ratio_median\":1.3,\"pass\":%s}\n",
           n, req_len, rep_len, med, p99, bmed, bp99, ratio, p99 / bp99,
           ratio <= 1.3 ? "true" : "false");
    fflush(stdout);
}

/* ---- 2. stream throughput --------------------------------------------------------------- */

static void bench_stream(client *c, const char *pub, uint64_t samples)
{
    const double dt = 1e-4;
    const uint32_t batch = 4096;
    uint32_t sid = create(c, 1, batch, dt);
    void *sub = zmq_socket(c->ctx, ZMQ_SUB);
    char topic[32];
    snprintf(topic, sizeof topic, "s/%u/", sid);
    int hwm = 100000, to = 200;
    zmq_setsockopt(sub, ZMQ_RCVHWM, &hwm, sizeof hwm);
    zmq_setsockopt(sub, ZMQ_SUBSCRIBE, topic, strlen(topic));
    zmq_setsockopt(sub, ZMQ_RCVTIMEO, &to, sizeof to);
    zmq_connect(sub, pub);
    /* until the subscription is live: step a batch at a time and wait for it */
    uint64_t step = 0, expect_seq = 0;
    int live = 0;
    for (int tries = 0; tries < 200 && !live; tries++) {
        Lugre__V1__Request q;
        Lugre__V1__Step s;
        pack_step(&q, &s, sid, step);
        s.count = batch;
        Lugre__V1__Reply *r = call(c, &q);
        step = r->step->step_index;
        lugre__v1__reply__free_unpacked(r, NULL);
        char t[32];
        while (zmq_recv(sub, t, sizeof t, 0) >= 0) {
            zmq_msg_t m;
            zmq_msg_init(&m);
            zmq_msg_recv(&m, sub, 0);
            Lugre__V1__TraceBatch *tb =
                lugre__v1__trace_batch__unpack(NULL, zmq_msg_size(&m), zmq_msg_data(&m));
            zmq_msg_close(&m);
            if (tb) {
                expect_seq = tb->first_seq + tb->n_t;
                live = 1;
                lugre__v1__trace_batch__free_unpacked(tb, NULL);
            }
        }
    }
    if (!live)
        die("the subscription never went live");
    /* free run: Run to `samples` more steps; count what arrives and every gap */
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Run run = LUGRE__V1__RUN__INIT;
    run.session_id = sid;
    run.until = (double)(step + samples) * dt;
    q.body_case = LUGRE__V1__REQUEST__BODY_RUN;
    q.run = &run;
    double t0 = now_us();
    Lugre__V1__Reply *r = call(c, &q);
    uint64_t target_seq = expect_seq + (r->run->target_step - step);
    lugre__v1__reply__free_unpacked(r, NULL);
    uint64_t got = 0, gaps = 0, missing = 0, batches = 0;
    to = 5000;
    zmq_setsockopt(sub, ZMQ_RCVTIMEO, &to, sizeof to);
    double t_last = t0;
    while (expect_seq < target_seq) {
        char t[32];
        if (zmq_recv(sub, t, sizeof t, 0) < 0)
            break;
        zmq_msg_t m;
        zmq_msg_init(&m);
        zmq_msg_recv(&m, sub, 0);
        Lugre__V1__TraceBatch *tb =
            lugre__v1__trace_batch__unpack(NULL, zmq_msg_size(&m), zmq_msg_data(&m));
        zmq_msg_close(&m);
        if (!tb)
            die("bad batch");
        if (tb->first_seq != expect_seq) {
            gaps++;
            missing += tb->first_seq - expect_seq;
        }
        expect_seq = tb->first_seq + tb->n_t;
        got += tb->n_t;
        batches++;
        t_last = now_us();
        lugre__v1__trace_batch__free_unpacked(tb, NULL);
    }
    double secs = (t_last - t0) / 1e6;
    double rate = got / secs;
    printf("{\"bench\":\"stream_throughput\",\"dt\":%g,\"batch_samples\":%u,\"samples\":%llu,"
           "\"batches\":%llu,\"seconds\":%.3f,\"samples_per_s\":%.4g,\"gaps\":%llu,"
           "\"missing\":%llu,\"target_samples_per_s\":1e6,\"pass\":%s}\n",
           dt, batch, (unsigned long long)got, (unsigned long long)batches, secs, rate,
           (unsigned long long)gaps, (unsigned long long)missing,
           rate >= 1e6 && gaps == 0 && expect_seq >= target_seq ? "true" : "false");
    fflush(stdout);
    zmq_close(sub);
}

/* ---- 3. ten thousand sessions ----------------------------------------------------------- */

static uint64_t stats_ring_bytes(client *c)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Stats st = LUGRE__V1__STATS__INIT;
    q.body_case = LUGRE__V1__REQUEST__BODY_STATS;
    q.stats = &st;
    Lugre__V1__Reply *r = call(c, &q);
    uint64_t b = r->stats->ring_bytes;
    lugre__v1__reply__free_unpacked(r, NULL);
    return b;
}

static void bench_sessions(const char *path, size_t nsess, size_t nlat)
{
    daemon_proc d;
    start_service_lugred(&d, path, "0");
    client c = {0};
    client_open(&c, d.rpc);
    uint32_t one = create(&c, 0, 0, 0);
    uint64_t one_step = 0;
    double med1, p991, medn, p99n;
    step_latency(&c, &one, &one_step, 1, nlat, &med1, &p991, NULL, NULL); /* warm up */
    step_latency(&c, &one, &one_step, 1, nlat, &med1, &p991, NULL, NULL);
    long rss0 = 1024 * rss_kib(d.pid);
    uint32_t *ids = malloc(nsess * sizeof *ids);
    uint64_t *steps = calloc(nsess, sizeof *steps);
    double t0 = now_us();
    for (size_t i = 0; i < nsess; i++)
        ids[i] = create(&c, 0, 0, 0);
    double create_us = (now_us() - t0) / (double)nsess;
    long rss1 = 1024 * rss_kib(d.pid);
    /* warm every session as the single one was warmed (a simulator's first steps from rest
     * cost the solver many small internal steps), so the comparison is of lookup, not of
     * cold against warm solvers */
    for (size_t i = 0; i < nsess; i++) {
        Lugre__V1__Request q;
        Lugre__V1__Step s;
        pack_step(&q, &s, ids[i], 0);
        s.count = 10;
        Lugre__V1__Reply *r = call(&c, &q);
        steps[i] = r->step->step_index;
        lugre__v1__reply__free_unpacked(r, NULL);
    }
    long rss2 = 1024 * rss_kib(d.pid);
    /* random sessions and the one session alternate in rounds: the same machine load */
    enum { ROUNDS = 10 };
    size_t per_round = nlat / ROUNDS;
    double *lr = malloc(per_round * ROUNDS * sizeof *lr),
           *l1 = malloc(per_round * ROUNDS * sizeof *l1);
    for (int k = 0; k < ROUNDS; k++) {
        step_latency_into(&c, ids, steps, nsess, per_round, lr + (size_t)k * per_round);
        step_latency_into(&c, &one, &one_step, 1, per_round, l1 + (size_t)k * per_round);
    }
    medn = sorted_q(lr, per_round * ROUNDS, 0.5);
    p99n = sorted_q(lr, per_round * ROUNDS, 0.99);
    double med1i = sorted_q(l1, per_round * ROUNDS, 0.5),
           p991i = sorted_q(l1, per_round * ROUNDS, 0.99);
    free(lr);
    free(l1);
    uint64_t ring0 = stats_ring_bytes(&c);
    /* rings apart: ten streaming sessions with the default ring */
    long rss3 = 1024 * rss_kib(d.pid);
    for (int i = 0; i < 10; i++)
        create(&c, 1, 0, 0);
    uint64_t ring1 = stats_ring_bytes(&c);
    long rss4 = 1024 * rss_kib(d.pid);
    double per = (double)(rss1 - rss0) / (double)nsess;
    printf("{\"bench\":\"sessions_10k\",\"sessions\":%zu,\"rss_before_bytes\":%ld,"
           "\"rss_after_bytes\":%ld,\"bytes_per_session\":%.0f,"
           "\"bytes_per_session_after_stepping\":%.0f,\"target_bytes_per_session\":16384,"
           "\"create_us\":%.1f,\"ring_bytes_without_streaming\":%llu,"
           "\"ring_bytes_per_streaming_session\":%llu,\"rss_per_streaming_session_fresh\":%.0f,"
           "\"step_median_us_random_of_n\":%.2f,\"step_p99_us_random_of_n\":%.2f,"
           "\"step_median_us_one_session_alone\":%.2f,\"step_p99_us_one_session_alone\":%.2f,"
           "\"step_median_us_one_session_among_n\":%.2f,"
           "\"step_p99_us_one_session_among_n\":%.2f,\"ratio_median_random_vs_one\":%.3f,"
           "\"pass\":%s}\n",
           nsess, rss0, rss1, per, (double)(rss2 - rss0) / (double)nsess, create_us,
           (unsigned long long)ring0, (unsigned long long)((ring1 - ring0) / 10),
           (double)(rss4 - rss3) / 10.0, medn, p99n, med1, p991, med1i, p991i, medn / med1i,
           per <= 16384 ? "true" : "false");
    fflush(stdout);
    free(ids);
    free(steps);
    client_close(&c);
    stop_lugred(&d, 0);
}

/* ---- 4. where a session's memory goes ---------------------------------------------------- */

static int s_rhs(realtype t, N_Vector y, N_Vector yd, void *ud)
{
    (void)t, (void)ud;
    N_VScale(-1.0, y, yd);
    return 0;
}

static int s_g(realtype t, N_Vector y, realtype *g, void *ud)
{
    (void)t, (void)ud;
    for (int i = 0; i < 3; i++)
        g[i] = NV_Ith_S(y, 2);
    return 0;
}

static void bench_memory_parts(size_t n)
{
    SUNContext *ctx = calloc(n, sizeof *ctx);
    N_Vector *y = calloc(n, sizeof *y);
    SUNMatrix *A = calloc(n, sizeof *A);
    SUNLinearSolver *LS = calloc(n, sizeof *LS);
    void **mem = calloc(n, sizeof *mem);
    lugre_sim **sims = calloc(n, sizeof *sims);
    long r0 = self_rss();
    for (size_t i = 0; i < n; i++)
        SUNContext_Create(NULL, &ctx[i]);
    long r1 = self_rss();
    for (size_t i = 0; i < n; i++)
        y[i] = N_VNew_Serial(4, ctx[i]);
    long r2 = self_rss();
    for (size_t i = 0; i < n; i++) {
        A[i] = SUNDenseMatrix(4, 4, ctx[i]);
        LS[i] = SUNLinSol_Dense(y[i], A[i], ctx[i]);
    }
    long r3 = self_rss();
    for (size_t i = 0; i < n; i++) {
        mem[i] = CVodeCreate(CV_BDF, ctx[i]);
        CVodeInit(mem[i], s_rhs, 0.0, y[i]);
        CVodeSStolerances(mem[i], 1e-6, 1e-10);
        CVodeSetLinearSolver(mem[i], LS[i], A[i]);
        CVodeRootInit(mem[i], 3, s_g);
    }
    long r4 = self_rss();
    /* one whole core simulator (BDF) for comparison */
    lugre_model m;
    lugre_solver_opts o;
    lugre_model_default(&m);
    lugre_solver_opts_default(&o);
    char err[256];
    long r5 = self_rss();
    for (size_t i = 0; i < n; i++)
        if (lugre_sim_new(&sims[i], &m, &o, err, sizeof err) != LUGRE_OK)
            die(err);
    long r6 = self_rss();
    double k = (double)n;
    printf("{\"bench\":\"session_memory_parts\",\"n\":%zu,\"sun_context_bytes\":%.0f,"
           "\"nvector_4_bytes\":%.0f,\"dense_matrix_and_linsol_bytes\":%.0f,"
           "\"cvode_mem_with_roots_bytes\":%.0f,\"lugre_sim_bdf_bytes\":%.0f}\n",
           n, (r1 - r0) / k, (r2 - r1) / k, (r3 - r2) / k, (r4 - r3) / k, (r6 - r5) / k);
    fflush(stdout);
    for (size_t i = 0; i < n; i++) {
        CVodeFree(&mem[i]);
        SUNLinSolFree(LS[i]);
        SUNMatDestroy(A[i]);
        N_VDestroy(y[i]);
        SUNContext_Free(&ctx[i]);
        lugre_sim_destroy(&sims[i]);
    }
    free(ctx), free(y), free(A), free(LS), free(mem), free(sims);
}

int main(int argc, char **argv)
{
    const char *path = LUGRED_PATH, *only = NULL;
    int quick = 0;
    opt_row rows[] = {
        {ROW_FLAG("quick", &quick, "short runs (a tenth of the counts), for a smoke test")},
        {ROW_STR("lugred", &path, "PATH", "the daemon to measure (default: the one built here)")},
        {ROW_STR("only", &only, "PART", "batch_step, latency or tenancy: that part alone")},
        OPT_ROW_END};
    opt_spec spec = {.prog = "bench_service",
                     .args = "",
                     .summary = "lugred over TCP loopback: the Step round trip beside a bare "
                                "REQ/REP echo, stream throughput, 10,000 sessions, where a "
                                "session's memory goes, BatchStep against single Steps, round "
                                "trips with idle gaps beside a bare echo, ipc:// and "
                                "inproc beside tcp, and many clients on one daemon "
                                "(tenancy); one JSON line per figure.",
                     .max_pos = 0};
    int prc = opt_parse_exit(&spec, rows, argc, argv);
    if (prc >= 0)
        return prc;
    if (only && strcmp(only, "batch_step") && strcmp(only, "latency") && strcmp(only, "tenancy")) {
        fprintf(stderr, "bench_service: --only: '%s' is not batch_step, latency or tenancy\n",
                only);
        return 2;
    }
    if (only && !strcmp(only, "tenancy")) {
        signal(SIGPIPE, SIG_IGN);
        bench_tenancy(path, quick);
        return 0;
    }
    if (only) {
        daemon_proc d1;
        start_service_lugred(&d1, path, "0");
        if (!strcmp(only, "batch_step"))
            s_batch_steps(path, d1.rpc, quick ? 3 : 10);
        else
            bench_gapped_and_transports(path, d1.rpc, quick ? 2000 : 10000);
        stop_lugred(&d1, 0);
        return 0;
    }
    signal(SIGPIPE, SIG_IGN);
    daemon_proc d;
    start_service_lugred(&d, path, "0");
    client c = {0};
    client_open(&c, d.rpc);
    bench_round_trip(&c, quick ? 2000 : 20000);
    bench_stream(&c, d.pub, quick ? 500000 : 5000000);
    s_batch_steps(path, d.rpc, quick ? 3 : 10);
    bench_gapped_and_transports(path, d.rpc, quick ? 2000 : 10000);
    client_close(&c);
    stop_lugred(&d, 0);
    bench_sessions(path, quick ? 2000 : 10000, quick ? 1000 : 5000);
    bench_memory_parts(quick ? 1000 : 10000);
    bench_tenancy(path, quick);
    return 0;
}
