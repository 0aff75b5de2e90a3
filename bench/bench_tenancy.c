/* bench_tenancy.c: see bench_tenancy.h. Each client is a REQ socket of its own, so the
 * daemon counts it as a client of its own (the routing id is the quota's key without CURVE).
 * Requests are packed with protobuf-c and sent with libzmq directly, as in the other figures
 * of bench_service. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <zmq.h>

#include "bench_proc.h"
#include "bench_tenancy.h"
#include "lugre/v1/lugre.pb-c.h"

#define BATCH_SESSIONS 200

/* ---- a client --------------------------------------------------------------------------- */

typedef struct s_cl {
    void *ctx, *req;
    uint64_t next_id;
    uint8_t buf[1 << 16];
} s_cl;

static void s_open(s_cl *c, const char *ep)
{
    memset(c, 0, sizeof *c);
    c->ctx = zmq_ctx_new();
    c->req = zmq_socket(c->ctx, ZMQ_REQ);
    int to = 60000, linger = 0;
    zmq_setsockopt(c->req, ZMQ_RCVTIMEO, &to, sizeof to);
    zmq_setsockopt(c->req, ZMQ_LINGER, &linger, sizeof linger);
    if (zmq_connect(c->req, ep) != 0)
        die("tenancy: connect");
}

static void s_close(s_cl *c)
{
    zmq_close(c->req);
    zmq_ctx_term(c->ctx);
}

static Lugre__V1__Reply *s_call(s_cl *c, Lugre__V1__Request *q)
{
    q->request_id = ++c->next_id;
    size_t n = lugre__v1__request__pack(q, c->buf);
    if (zmq_send(c->req, c->buf, n, 0) < 0)
        die("tenancy: send");
    zmq_msg_t m;
    zmq_msg_init(&m);
    if (zmq_msg_recv(&m, c->req, 0) < 0)
        die("tenancy: no reply from lugred");
    Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, zmq_msg_size(&m), zmq_msg_data(&m));
    zmq_msg_close(&m);
    if (!r)
        die("tenancy: bad reply");
    if (r->error && r->error->code) {
        fprintf(stderr, "bench_service: tenancy: error %d: %s\n", r->error->code,
                r->error->message);
        die("tenancy: request failed");
    }
    return r;
}

/* A session: lockstep (rt 0) or real time at factor 1, the default preset and method unless
 * rk4 (then at rest for good), streaming with batches of one sample when stream. */
static uint32_t s_create(s_cl *c, int rt, double dt, int rk4, int stream)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create cr = LUGRE__V1__CREATE__INIT;
    Lugre__V1__SolverSettings so = LUGRE__V1__SOLVER_SETTINGS__INIT;
    Lugre__V1__StreamSettings st = LUGRE__V1__STREAM_SETTINGS__INIT;
    so.dt = dt;
    /* at rest for good (no drive, no input): every step costs the same */
    Lugre__V1__Param p[2] = {LUGRE__V1__PARAM__INIT, LUGRE__V1__PARAM__INIT};
    Lugre__V1__Param *pp[2] = {&p[0], &p[1]};
    p[0].name = (char *)"vp";
    p[1].name = (char *)"u";
    if (rk4) {
        so.method = LUGRE__V1__METHOD__RK4;
        cr.preset = (char *)"canudas1995";
        cr.n_params = 2;
        cr.params = pp;
    }
    st.enabled = stream;
    st.batch_samples = 1;
    cr.solver = &so;
    cr.stream = &st;
    if (rt) {
        cr.mode = LUGRE__V1__MODE__REALTIME;
        cr.realtime_factor = 1.0;
    }
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &cr;
    Lugre__V1__Reply *r = s_call(c, &q);
    uint32_t id = r->create->info->id;
    lugre__v1__reply__free_unpacked(r, NULL);
    return id;
}

static void s_run(s_cl *c, uint32_t id, double until, int stop)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Run run = LUGRE__V1__RUN__INIT;
    run.session_id = id;
    run.until = until;
    run.stop = stop;
    q.body_case = LUGRE__V1__REQUEST__BODY_RUN;
    q.run = &run;
    lugre__v1__reply__free_unpacked(s_call(c, &q), NULL);
}

static void s_destroy(s_cl *c, uint32_t id)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__SessionRef ref = LUGRE__V1__SESSION_REF__INIT;
    ref.session_id = id;
    q.body_case = LUGRE__V1__REQUEST__BODY_DESTROY;
    q.destroy = &ref;
    lugre__v1__reply__free_unpacked(s_call(c, &q), NULL);
}

/* A session's step index and deadline misses. */
static void s_get(s_cl *c, uint32_t id, uint64_t *step, uint64_t *misses)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__SessionRef ref = LUGRE__V1__SESSION_REF__INIT;
    ref.session_id = id;
    q.body_case = LUGRE__V1__REQUEST__BODY_GET;
    q.get = &ref;
    Lugre__V1__Reply *r = s_call(c, &q);
    *step = r->get->info->step_index;
    if (misses)
        *misses = r->get->counters ? r->get->counters->deadline_misses : 0;
    lugre__v1__reply__free_unpacked(r, NULL);
}

static uint64_t s_steps_of(s_cl *c, const uint32_t *ids, size_t n)
{
    uint64_t sum = 0, step;
    for (size_t i = 0; i < n; i++) {
        s_get(c, ids[i], &step, NULL);
        sum += step;
    }
    return sum;
}

/* n lockstep Step round trips of one step each [us] into lat (sorted), one every
 * STEP_PERIOD_S as a controller at 1 kHz sends them (flat out, the client itself would take
 * a core of the two from the daemon and the figure would measure the machine). */
#define STEP_PERIOD_S 1e-3
static void s_steps(s_cl *c, uint32_t id, uint64_t *step, double *lat, size_t n)
{
    double next = now_s();
    for (size_t i = 0; i < n; i++) {
        next += STEP_PERIOD_S;
        Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
        Lugre__V1__Step st = LUGRE__V1__STEP__INIT;
        st.session_id = id;
        st.expected_step = *step;
        st.count = 1;
        q.body_case = LUGRE__V1__REQUEST__BODY_STEP;
        q.step = &st;
        double t0 = now_s();
        Lugre__V1__Reply *r = s_call(c, &q);
        lat[i] = (now_s() - t0) * 1e6;
        *step = r->step->step_index;
        lugre__v1__reply__free_unpacked(r, NULL);
        double left = next - now_s();
        if (left > 0)
            sleep_s(left);
    }
    qsort(lat, n, sizeof *lat, cmp_dbl);
}

/* ---- one phase: the real-time session and the lockstep client, with or without batch ---- */

typedef struct s_phase {
    uint64_t rt_steps, rt_misses;
    double *lat; /* every round's Step round trips [us] */
    size_t n_lat;
} s_phase;

/* A fresh real-time session at 1 kHz of client rt runs for secs; meanwhile client ls steps
 * its own session nsteps times (then waits out the window). Both destroyed at the end. */
static void s_phase_run(s_cl *rt, s_cl *ls, double secs, size_t nsteps, s_phase *out)
{
    uint32_t ls_id = s_create(ls, 0, 1e-3, 0, 0);
    uint64_t ls_step = 0;
    double *warm = malloc((nsteps / 10 + 1) * sizeof *warm);
    s_steps(ls, ls_id, &ls_step, warm, nsteps / 10 + 1); /* out of rest */
    free(warm);
    uint32_t rt_id = s_create(rt, 1, 1e-3, 0, 1);
    double t0 = now_s();
    uint64_t step0, miss0, step1, miss1;
    s_get(rt, rt_id, &step0, &miss0);
    s_steps(ls, ls_id, &ls_step, out->lat + out->n_lat, nsteps);
    out->n_lat += nsteps;
    double left = secs - (now_s() - t0);
    if (left > 0)
        sleep_s(left);
    s_get(rt, rt_id, &step1, &miss1);
    out->rt_steps += step1 - step0;
    out->rt_misses += miss1 - miss0;
    s_destroy(rt, rt_id);
    s_destroy(ls, ls_id);
}

/* ---- the figure ------------------------------------------------------------------------- */

/* The share of Run steps a client with one Run gets beside a client with 200 (fixed-step RK4
 * sessions at rest, so that a step costs the same in every session and steps measure CPU
 * time): 0.5 is a fair share. */
static double s_fair_share(s_cl *one, s_cl *many, double secs)
{
    uint32_t ids[BATCH_SESSIONS], id1;
    for (int i = 0; i < BATCH_SESSIONS; i++)
        ids[i] = s_create(many, 0, 1e-4, 1, 0);
    id1 = s_create(one, 0, 1e-4, 1, 0);
    for (int i = 0; i < BATCH_SESSIONS; i++)
        s_run(many, ids[i], 1e5, 0);
    s_run(one, id1, 1e5, 0);
    sleep_s(secs / 4); /* settle */
    uint64_t a0, a1;
    s_get(one, id1, &a0, NULL);
    uint64_t b0 = s_steps_of(many, ids, BATCH_SESSIONS);
    sleep_s(secs);
    s_get(one, id1, &a1, NULL);
    uint64_t b1 = s_steps_of(many, ids, BATCH_SESSIONS);
    for (int i = 0; i < BATCH_SESSIONS; i++)
        s_destroy(many, ids[i]);
    s_destroy(one, id1);
    double a = (double)(a1 - a0), b = (double)(b1 - b0);
    return a + b > 0 ? a / (a + b) : NAN;
}

void bench_tenancy(const char *lugred_path, int quick)
{
    /* rounds of alone, batch alone, beside: load from elsewhere hits all three alike */
    const int rounds = quick ? 1 : 3;
    const double secs = quick ? 3.0 : 4.0;
    const size_t nsteps = quick ? 2500 : 3500; /* at 1 kHz: within the window */
    daemon_proc d;
    const char *const extra[] = {"--log-level", "warn", NULL}; /* the default options */
    start_lugred(&d, lugred_path, extra);
    s_cl rt, ls, batch, one;
    s_open(&rt, d.rpc);
    s_open(&ls, d.rpc);
    s_open(&batch, d.rpc);
    s_open(&one, d.rpc);
    s_phase alone = {0}, beside = {0};
    alone.lat = malloc((size_t)rounds * nsteps * sizeof *alone.lat);
    beside.lat = malloc((size_t)rounds * nsteps * sizeof *beside.lat);
    /* batch work: 200 sessions of one client, Run flat out at dt 1 ms */
    uint32_t ids[BATCH_SESSIONS];
    for (int i = 0; i < BATCH_SESSIONS; i++)
        ids[i] = s_create(&batch, 0, 1e-3, 0, 0);
    uint64_t b_alone = 0, b_beside = 0;
    double s_alone = 0, s_beside = 0;
    for (int k = 0; k < rounds; k++) {
        fprintf(stderr, "bench_service: tenancy: round %d of %d: alone (%.0f s)\n", k + 1, rounds,
                secs);
        s_phase_run(&rt, &ls, secs, nsteps, &alone);
        for (int i = 0; i < BATCH_SESSIONS; i++)
            s_run(&batch, ids[i], 1e6, 0);
        fprintf(stderr, "bench_service: tenancy: round %d of %d: batch alone, beside batch\n",
                k + 1, rounds);
        sleep_s(k ? 0.2 : 0.5); /* out of rest, where a step costs the solver the most */
        uint64_t b0 = s_steps_of(&batch, ids, BATCH_SESSIONS);
        double t0 = now_s();
        sleep_s(secs);
        uint64_t b1 = s_steps_of(&batch, ids, BATCH_SESSIONS);
        double t1 = now_s();
        s_phase_run(&rt, &ls, secs, nsteps, &beside);
        uint64_t b2 = s_steps_of(&batch, ids, BATCH_SESSIONS);
        double t2 = now_s();
        for (int i = 0; i < BATCH_SESSIONS; i++)
            s_run(&batch, ids[i], 0, 1);
        b_alone += b1 - b0, s_alone += t1 - t0;
        b_beside += b2 - b1, s_beside += t2 - t1;
    }
    for (int i = 0; i < BATCH_SESSIONS; i++)
        s_destroy(&batch, ids[i]);
    double fs = quick ? secs / 2 : 2 * secs;
    fprintf(stderr, "bench_service: tenancy: fair share (%.0f s)\n", fs);
    double share = s_fair_share(&one, &batch, fs);
    s_close(&rt), s_close(&ls), s_close(&batch), s_close(&one);
    stop_lugred(&d, 0);
    qsort(alone.lat, alone.n_lat, sizeof *alone.lat, cmp_dbl);
    qsort(beside.lat, beside.n_lat, sizeof *beside.lat, cmp_dbl);
    double am = quantile(alone.lat, alone.n_lat, 0.5), ap = quantile(alone.lat, alone.n_lat, 0.99);
    double bm = quantile(beside.lat, beside.n_lat, 0.5),
           bp = quantile(beside.lat, beside.n_lat, 0.99);
    free(alone.lat);
    free(beside.lat);

    double alone_rate = (double)b_alone / s_alone, beside_rate = (double)b_beside / s_beside;
    double pa = alone.rt_steps ? 100.0 * (double)alone.rt_misses / (double)alone.rt_steps : NAN;
    double pb = beside.rt_steps ? 100.0 * (double)beside.rt_misses / (double)beside.rt_steps : NAN;
    double sr = bm / am, tr = beside_rate / alone_rate;
    int rt_ok = pb <= 1.0 && beside.rt_misses <= 2 * alone.rt_misses + 1;
    int step_ok = bm <= 2 * am + 100.0;
    int tp_ok = tr >= 0.8;
    double load = NAN;
    FILE *lf = fopen("/proc/loadavg", "r");
    if (lf) {
        if (fscanf(lf, "%lf", &load) != 1)
            load = NAN;
        fclose(lf);
    }
    printf("{\"bench\":\"tenancy\",\"batch_sessions\":%d,\"batch_dt\":0.001,\"rt_hz\":1000,"
           "\"rounds\":%d,\"window_s\":%g,\"rt_steps_alone\":%llu,\"rt_misses_alone\":%llu,"
           "\"rt_miss_pct_alone\":%.3f,\"rt_steps_beside_batch\":%llu,"
           "\"rt_misses_beside_batch\":%llu,\"rt_miss_pct_beside_batch\":%.3f,"
           "\"step_median_us_alone\":%.2f,\"step_p99_us_alone\":%.2f,"
           "\"step_median_us_beside_batch\":%.2f,\"step_p99_us_beside_batch\":%.2f,"
           "\"step_median_ratio_beside_batch\":%.3f,\"batch_steps_per_s_alone\":%.0f,"
           "\"batch_steps_per_s_beside\":%.0f,\"batch_throughput_ratio\":%.3f,"
           "\"fair_share_one_session_client\":%.3f,\"fair_share_ratio\":%.3f,"
           "\"rt_pass\":%s,\"step_pass\":%s,\"throughput_pass\":%s,\"loadavg_1min\":%.2f}\n",
           BATCH_SESSIONS, rounds, secs, (unsigned long long)alone.rt_steps,
           (unsigned long long)alone.rt_misses, pa, (unsigned long long)beside.rt_steps,
           (unsigned long long)beside.rt_misses, pb, am, ap, bm, bp, sr, alone_rate, beside_rate,
           tr, share, share / 0.5, rt_ok ? "true" : "false", step_ok ? "true" : "false",
           tp_ok ? "true" : "false", load);
    fflush(stdout);
}
