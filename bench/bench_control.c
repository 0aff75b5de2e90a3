/* bench_control.c: control latency of the controllers' loop against lugred, as JSON lines.
 *
 * 1. lockstep: the controller's own time per cycle (decide + Step round trip + read), as the
 *    programs measure it in their loop (client/controllers/loop_lockstep.c), beside the bare
 *    Step round trip of the same invocation: a second session stepped with the very inputs
 *    the controller chose, recorded and replayed, so the solver does the same work and only
 *    the controller's logic is missing. Rounds alternate controller and bare.
 * 2. real time: a session at factor 1.0 with a 1 ms step, the position controller in the
 *    loop, for a minute: the pacing error, the lag of each sample's arrival behind the
 *    wall-clock time its step was due at (for the lugred started here, on the daemon's own
 *    clock: SessionInfo.realtime_epoch_ms; for --server, the midpoint of the Create round
 *    trip), and how many steps the inputs lagged. Beside it, in the same run, the floor: a
 *    bare timerfd loop (poll, then read) at the same period for up to 3 s, the lateness of
 *    each wake-up behind its expiry (floor_median_ms, floor_p99_ms); and the floor across
 *    processes, which a sample that reaches a controller crosses too: a bare timerfd loop in
 *    a child process (this program's second mode, --pubsub-floor-child) publishing each
 *    deadline over a plain libzmq PUB to a SUB here, on the run's transport, each deadline's
 *    arrival lateness (pubsub_floor_median_ms, pubsub_floor_p99_ms; ratio_median_pubsub and
 *    ratio_p99_pubsub: the pacing over them; target at 1 kHz over TCP loopback: <= 1.3 and
 *    <= 2). The same at 10 kHz
 *    (dt 0.1 ms), and 100 sessions at 1 kHz followed by one subscriber (pacing only: no
 *    controller can answer 100 kHz of samples through one REQ socket), with the daemon's
 *    deadline misses from Stats.
 *
 * lugred is started here (LUGRED_PATH, free loopback ports) unless --server names one;
 * --transport ipc starts it on ipc:// endpoints, --transport inproc runs the server embedded
 * in this process (lugre_server on inproc:// of a shared context, as `lugre` embeds it), the
 * paths for controllers on the daemon's machine. Every line names its transport. */
#include <math.h>
#include <poll.h>
#include <stdint.h>
#include <sys/timerfd.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "dwell_law.h"
#include "loop.h"
#include "opt.h"
#include "lugre/client.h"
#include "lugre/server.h"
#include "position_law.h"
#include "stations.h"
#include "stats.h"
#include "support/clock.h"
#include "support/proc.h"
#include <zmq.h>

#ifndef LUGRED_PATH
#error "LUGRED_PATH must name the built lugred binary"
#endif

/* ---- lugred ----------------------------------------------------------------------------- */

typedef struct s_daemon {
    pid_t pid;
    char rpc[256], pub[256];
} s_daemon;

/* lugred on free loopback ports, or on ipc:// endpoints in /tmp when ipc. */
static int s_daemon_start(s_daemon *d, const char *rt_priority, const char *spin_us, int ipc)
{
    proc_daemon p;
    const char *extra[5] = {NULL}, **e = extra;
    if (rt_priority)
        *e++ = "--realtime-priority", *e++ = rt_priority;
    if (spin_us)
        *e++ = "--spin-us", *e++ = spin_us;
    char rpc[128], pub[128];
    snprintf(rpc, sizeof rpc, "ipc:///tmp/bench_control-%d-rpc", (int)getpid());
    snprintf(pub, sizeof pub, "ipc:///tmp/bench_control-%d-pub", (int)getpid());
    char *argv[16] = {LUGRED_PATH, "--rpc", rpc, "--pub", pub, "--log-level", "warn"};
    for (size_t i = 0; ipc && extra[i]; i++)
        argv[7 + i] = (char *)extra[i];
    if ((ipc ? proc_daemon_start(&p, argv, 10)
             : proc_lugred_start(&p, LUGRED_PATH, "warn", extra, NULL, 10)) != 0)
        return -1;
    close(p.out_fd); /* read only for its readiness line */
    d->pid = p.pid;
    memcpy(d->rpc, p.rpc, sizeof d->rpc);
    memcpy(d->pub, p.pub, sizeof d->pub);
    return 0;
}

static void s_daemon_stop(s_daemon *d)
{
    kill(d->pid, SIGTERM);
    waitpid(d->pid, NULL, 0);
}

/* 1 when this program started lugred: it shares our CLOCK_MONOTONIC, so samples are paced
 * against the daemon's own real-time epoch (SessionInfo.realtime_epoch_ms) */
static int s_same_host;

/* --transport inproc: the context every client here shares with the embedded server */
static void *s_ctx;
static const char *s_transport = "tcp";

/* ---- the embedded server (--transport inproc) ------------------------------------------- */

/* The server thread is lugre_server_thread (lugre/server.h): it makes the server in the thread
 * that runs its loop, so --realtime-priority lands there. */
static int s_embed_start(lugre_server_thread **t, unsigned prio, unsigned spin, char *rpc,
                         size_t len)
{
    lugre_server_config cfg;
    lugre_server_config_default(&cfg);
    snprintf(cfg.rpc_endpoint, sizeof cfg.rpc_endpoint, "inproc://bench-control-rpc");
    snprintf(cfg.pub_endpoint, sizeof cfg.pub_endpoint, "inproc://bench-control-pub");
    cfg.log_level = LUGRE_LOG_WARN;
    cfg.realtime_priority = prio;
    cfg.spin_us = spin;
    char err[512];
    if (!(s_ctx = zmq_ctx_new()))
        return -1;
    if (lugre_server_thread_start(t, &cfg, s_ctx, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "bench_control: the embedded server: %s\n", err);
        zmq_ctx_term(s_ctx);
        s_ctx = NULL;
        return -1;
    }
    snprintf(rpc, len, "%s", lugre_server_thread_rpc_endpoint(*t));
    return 0;
}

static void s_embed_stop(lugre_server_thread **t)
{
    (void)lugre_server_thread_stop(t);
    zmq_ctx_term(s_ctx);
    s_ctx = NULL;
}

/* ---- laws wrapped to record what they decide -------------------------------------------- */

typedef struct s_rec {
    int (*decide)(void *law, const ctl_meas *m, lugre_inputs *out);
    void *law;
    lugre_inputs *in; /* every decision, for the bare replay */
    size_t n, cap;
    double *decide_s; /* the law's own time per call */
} s_rec;

static int s_rec_decide(void *self, const ctl_meas *m, lugre_inputs *out)
{
    s_rec *r = self;
    double t0 = now_s();
    int done = r->decide(r->law, m, out);
    double t1 = now_s();
    if (!done && r->n < r->cap) {
        r->decide_s[r->n] = t1 - t0;
        r->in[r->n++] = *out;
    }
    return done;
}

static int s_dwell_decide(void *law, const ctl_meas *m, lugre_inputs *out)
{
    return dwell_plan_step(law, m, out);
}

static int s_position_decide(void *law, const ctl_meas *m, lugre_inputs *out)
{
    position_law_step(law, m, out);
    return 0;
}

/* ---- the controller in the program's loop ---------------------------------------------- */

typedef struct s_case {
    const char *name; /* "dwell" or "position" */
    const char *preset;
    double dt, duration;
    const char *stations; /* dwell */
    double target;        /* position */
    lugre_mode mode;
    double factor;
} s_case;

/* The law of a case, initialised from the session's parameters. */
typedef struct s_law {
    dwell_station st[16];
    dwell_result res[16];
    dwell_plan plan;
    position_law pos;
} s_law;

static void s_law_init(s_law *w, const s_case *c, const lugre_session_detail *sd, s_rec *rec)
{
    char err[256];
    if (!strcmp(c->name, "dwell")) {
        dwell_gains g;
        size_t n = 0;
        dwell_gains_default(&g, &sd->model.p, sd->info.dt);
        if (ctl_stations_parse(c->stations, w->st, 16, &n, err, sizeof err) != 0)
            n = 0;
        dwell_plan_init(&w->plan, &sd->model.p, &g, w->st, w->res, n);
        rec->decide = s_dwell_decide;
        rec->law = &w->plan;
    } else {
        position_gains g;
        position_gains_default(&g, &sd->model.p, 7);
        position_law_init(&w->pos, &sd->model.p, &g, c->target, 1);
        rec->decide = s_position_decide;
        rec->law = &w->pos;
    }
}

/* Runs the case through ctl_loop (what lugre-dwell and lugre-position run); appends the raw
 * per-cycle times (lockstep) or pacing lags (real time) to *times. */
static int s_run_case(const char *server, const s_case *c, s_rec *rec, double *times,
                      size_t *n_times, ctl_loop_result *res)
{
    ctl_loop_opts o;
    memset(&o, 0, sizeof o);
    o.prog = "bench_control";
    o.server = server;
    o.timeout_ms = 5000;
    o.retries = 3;
    o.preset = c->preset;
    o.solver.dt = c->dt;
    o.mode = c->mode;
    o.rt_factor = c->factor;
    o.duration = c->duration;
    o.same_host = s_same_host;
    o.zmq_ctx = s_ctx;
    char err[512];
    ctl_loop *L = NULL;
    if (ctl_loop_open(&L, &o, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "bench_control: %s\n", err);
        return -1;
    }
    s_law law;
    s_law_init(&law, c, ctl_loop_session(L), rec);
    rec->n = 0;
    int rc = ctl_loop_run(L, s_rec_decide, rec, res, err, sizeof err);
    if (rc != LUGRE_OK) {
        fprintf(stderr, "bench_control: %s\n", err);
    } else {
        size_t n = 0;
        const double *t = ctl_loop_times(L, &n);
        memcpy(times + *n_times, t, n * sizeof *t);
        *n_times += n;
    }
    ctl_loop_destroy(&L);
    return rc == LUGRE_OK ? 0 : -1;
}

/* A fresh session of the same case stepped with the recorded inputs: the bare round trip. */
static int s_bare_round(lugre_client *c, const s_case *cs, const s_rec *rec, double *bare,
                        size_t *n_bare)
{
    const char *set[] = {"vp=0", "u=0"};
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.preset = cs->preset;
    co.set = set;
    co.n_set = 2;
    co.solver.dt = cs->dt;
    co.stream = 1; /* published, as the controllers' sessions are */
    lugre_session_info info;
    if (lugre_client_create(c, &co, &info) != LUGRE_OK) {
        fprintf(stderr, "bench_control: create: %s\n", lugre_client_last_error(c)->message);
        return -1;
    }
    uint64_t step = 0;
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    int rc = 0;
    for (size_t i = 0; i < rec->n && rc == 0; i++) {
        double t0 = now_s();
        if (lugre_client_step(c, info.id, step, 1, &rec->in[i], &r) != LUGRE_OK) {
            fprintf(stderr, "bench_control: step: %s\n", lugre_client_last_error(c)->message);
            rc = -1;
            break;
        }
        bare[(*n_bare)++] = now_s() - t0;
        step = r.step_index;
    }
    lugre_client_destroy_session(c, info.id);
    return rc;
}

static double s_q(double *x, size_t n, double q)
{
    return ctl_quantile(x, n, q);
}

static int cmp_dbl_asc(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Rounds alternate: controller, bare, controller, bare, ... (the same work each time). */
static int s_lockstep(const char *server, const s_case *c, int rounds)
{
    size_t per = (size_t)(c->duration / c->dt) + 16, cap = per * (size_t)rounds;
    s_rec rec = {.cap = per};
    rec.in = calloc(per, sizeof *rec.in);
    rec.decide_s = calloc(per, sizeof *rec.decide_s);
    double *ctl = calloc(cap, sizeof *ctl), *bare = calloc(cap, sizeof *bare);
    double *dec = calloc(cap, sizeof *dec);
    size_t n_ctl = 0, n_bare = 0, n_dec = 0;
    lugre_client *cl = NULL;
    int rc = rec.in && rec.decide_s && ctl && bare && dec ? 0 : -1;
    lugre_client_opts co;
    lugre_client_opts_default(&co);
    co.zmq_ctx = s_ctx;
    if (rc == 0 && lugre_client_new(&cl, server, &co) != LUGRE_OK)
        rc = -1;
    ctl_loop_result res;
    for (int k = 0; rc == 0 && k < rounds; k++) {
        rc = s_run_case(server, c, &rec, ctl, &n_ctl, &res);
        if (rc != 0)
            break;
        memcpy(dec + n_dec, rec.decide_s, rec.n * sizeof *dec);
        n_dec += rec.n;
        rc = s_bare_round(cl, c, &rec, bare, &n_bare);
    }
    if (rc == 0) {
        double cm = s_q(ctl, n_ctl, 0.5), cp = s_q(ctl, n_ctl, 0.99);
        double bm = s_q(bare, n_bare, 0.5), bp = s_q(bare, n_bare, 0.99);
        double dm = s_q(dec, n_dec, 0.5), dp = s_q(dec, n_dec, 0.99);
        printf("{\"bench\":\"control_lockstep\",\"transport\":\"%s\",\"law\":\"%s\",\"preset\":\"%"
               "s\",\"dt\":%g,"
               "\"rounds\":%d,\"cycles\":%zu,\"controller_cycle_median_us\":%.2f,"
               "\"controller_cycle_p99_us\":%.2f,\"bare_step_median_us\":%.2f,"
               "\"bare_step_p99_us\":%.2f,\"ratio_median\":%.3f,\"ratio_p99\":%.3f,"
               "\"decide_median_us\":%.3f,\"decide_p99_us\":%.3f}\n",
               s_transport, c->name, c->preset, c->dt, rounds, n_ctl, 1e6 * cm, 1e6 * cp, 1e6 * bm,
               1e6 * bp, cm / bm, cp / bp, 1e6 * dm, 1e6 * dp);
        fflush(stdout);
    }
    lugre_client_destroy(&cl);
    free(rec.in);
    free(rec.decide_s);
    free(ctl);
    free(bare);
    free(dec);
    return rc;
}

/* ---- real time -------------------------------------------------------------------------- */

/* The floor: a bare timerfd loop at period dt for duration seconds, each wake-up's lateness
 * behind its expiry [s] into lag (ascending). Returns how many were measured. */
static size_t s_floor(double dt, double duration, double *lag, size_t cap)
{
    int fd = timerfd_create(CLOCK_MONOTONIC, 0);
    if (fd < 0)
        return 0;
    struct timespec t0;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    int64_t start = (int64_t)t0.tv_sec * 1000000000 + t0.tv_nsec + 1000000, per = llround(dt * 1e9);
    struct itimerspec its = {.it_interval = {per / 1000000000, per % 1000000000},
                             .it_value = {start / 1000000000, start % 1000000000}};
    timerfd_settime(fd, TFD_TIMER_ABSTIME, &its, NULL);
    size_t n = 0;
    uint64_t k = 0, total = (uint64_t)(duration / dt);
    while (k < total && n < cap) {
        struct pollfd p = {fd, POLLIN, 0};
        if (poll(&p, 1, 1000) <= 0)
            break;
        uint64_t exp = 0;
        if (read(fd, &exp, sizeof exp) != sizeof exp)
            break;
        struct timespec ts;
        clock_gettime(CLOCK_MONOTONIC, &ts);
        k += exp; /* the latest expiry is the one this wake-up answers */
        int64_t due = start + (int64_t)(k - 1) * per;
        lag[n++] = ((double)((int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec - due)) * 1e-9;
    }
    close(fd);
    qsort(lag, n, sizeof *lag, cmp_dbl_asc);
    return n;
}

static void s_floor_json(double dt, double duration, double *floor_med, double *floor_p99)
{
    size_t cap = (size_t)(duration / dt) + 16;
    double *f = calloc(cap, sizeof *f);
    size_t n = f ? s_floor(dt, duration, f, cap) : 0;
    *floor_med = n ? s_q(f, n, 0.5) : NAN;
    *floor_p99 = n ? s_q(f, n, 0.99) : NAN;
    free(f);
}

/* ---- the cross-process floor: a timerfd loop publishing each deadline over PUB ----------- */

#define PUBSUB_CHILD "--pubsub-floor-child" /* bench_control's second mode: the publisher */

/* The publisher, in a process of its own (bench_control --pubsub-floor-child EP DT SECONDS):
 * a bare timerfd loop at period DT that sends each wake-up's deadline (int64 ns on
 * CLOCK_MONOTONIC) over a plain libzmq PUB connected to EP, then a one-byte end. */
static int s_pubsub_child(int argc, char **argv)
{
    if (argc != 5)
        return 2;
    double dt = atof(argv[3]), duration = atof(argv[4]);
    void *ctx = zmq_ctx_new(), *pub = zmq_socket(ctx, ZMQ_PUB);
    int hwm = 1000000, linger = 2000;
    zmq_setsockopt(pub, ZMQ_SNDHWM, &hwm, sizeof hwm);
    zmq_setsockopt(pub, ZMQ_LINGER, &linger, sizeof linger);
    int fd = timerfd_create(CLOCK_MONOTONIC, 0);
    if (!(dt > 0) || fd < 0 || zmq_connect(pub, argv[2]) != 0)
        return 1;
    struct timespec ts = {0, 300000000};
    nanosleep(&ts, NULL); /* the subscription reaches the PUB side */
    clock_gettime(CLOCK_MONOTONIC, &ts);
    int64_t per = llround(dt * 1e9), start = (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec + per;
    struct itimerspec its = {.it_interval = {per / 1000000000, per % 1000000000},
                             .it_value = {start / 1000000000, start % 1000000000}};
    timerfd_settime(fd, TFD_TIMER_ABSTIME, &its, NULL);
    for (uint64_t k = 0, total = (uint64_t)(duration / dt); k < total;) {
        struct pollfd p = {fd, POLLIN, 0};
        uint64_t exp = 0;
        if (poll(&p, 1, 1000) <= 0 || read(fd, &exp, sizeof exp) != sizeof exp)
            break;
        k += exp; /* the latest expiry is the one this wake-up answers */
        int64_t due = start + (int64_t)(k - 1) * per;
        zmq_send(pub, &due, sizeof due, 0);
    }
    zmq_send(pub, "", 1, 0);
    close(fd);
    zmq_close(pub);
    zmq_ctx_term(ctx);
    return 0;
}

/* The floor of pacing across processes: the publisher above in a child process, a SUB here
 * (bound on the transport of the run: tcp loopback or ipc), each deadline's arrival lateness
 * [s]. NAN for inproc (no second process there) or when nothing arrived. */
static void s_pubsub_floor(double dt, double duration, double *med, double *p99)
{
    *med = *p99 = NAN;
    if (!strcmp(s_transport, "inproc"))
        return;
    size_t cap = (size_t)(duration / dt) + 16, n = 0;
    double *lag = calloc(cap, sizeof *lag);
    void *ctx = zmq_ctx_new(), *sub = zmq_socket(ctx, ZMQ_SUB);
    int hwm = 1000000, to = 3000, linger = 0;
    zmq_setsockopt(sub, ZMQ_RCVHWM, &hwm, sizeof hwm);
    zmq_setsockopt(sub, ZMQ_RCVTIMEO, &to, sizeof to);
    zmq_setsockopt(sub, ZMQ_LINGER, &linger, sizeof linger);
    zmq_setsockopt(sub, ZMQ_SUBSCRIBE, "", 0);
    char ep[256], bind[128];
    size_t eplen = sizeof ep;
    if (!strcmp(s_transport, "ipc"))
        snprintf(bind, sizeof bind, "ipc:///tmp/bench_control-%d-floor", (int)getpid());
    else
        snprintf(bind, sizeof bind, "tcp://127.0.0.1:*");
    pid_t pid = -1;
    if (lag && zmq_bind(sub, bind) == 0 &&
        zmq_getsockopt(sub, ZMQ_LAST_ENDPOINT, ep, &eplen) == 0) {
        char dts[32], durs[32];
        snprintf(dts, sizeof dts, "%.17g", dt);
        snprintf(durs, sizeof durs, "%.17g", duration);
        char *argv[] = {(char *)"bench_control", (char *)PUBSUB_CHILD, ep, dts, durs, NULL};
        pid = fork();
        if (pid == 0) { /* this process has threads and contexts: nothing but exec */
            execv("/proc/self/exe", argv);
            _exit(127);
        }
    }
    while (pid > 0 && n < cap) {
        int64_t due;
        int got = zmq_recv(sub, &due, sizeof due, 0);
        struct timespec ts;
        clock_gettime(CLOCK_MONOTONIC, &ts);
        if (got != (int)sizeof due)
            break; /* the end, or nothing for 3 s */
        lag[n++] = (double)((int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec - due) * 1e-9;
    }
    if (pid > 0) {
        kill(pid, SIGTERM);
        waitpid(pid, NULL, 0);
    }
    zmq_close(sub);
    zmq_ctx_term(ctx);
    if (!strncmp(bind, "ipc://", 6))
        unlink(bind + 6); /* the socket file the bind made */
    if (n) {
        qsort(lag, n, sizeof *lag, cmp_dbl_asc);
        *med = s_q(lag, n, 0.5);
        *p99 = s_q(lag, n, 0.99);
    } else {
        fprintf(stderr, "bench_control: the pub/sub floor: no deadline arrived\n");
    }
    free(lag);
}

/* A JSON number in ms, or null when not measured. */
static const char *s_ms(char *buf, size_t len, double s)
{
    if (isfinite(s))
        snprintf(buf, len, "%.3f", 1e3 * s);
    else
        snprintf(buf, len, "null");
    return buf;
}

static const char *s_ratio(char *buf, size_t len, double x, double floor)
{
    if (isfinite(x / floor) && floor > 0)
        snprintf(buf, len, "%.2f", x / floor);
    else
        snprintf(buf, len, "null");
    return buf;
}

static int s_realtime(const char *server, double duration, double dt)
{
    s_case c = {.name = "position",
                .preset = "canudas1995",
                .dt = dt,
                .duration = duration,
                .target = 0.1,
                .mode = LUGRE_MODE_REALTIME,
                .factor = 1.0};
    double fm, fp, qm, qp;
    s_floor_json(dt, duration < 3 ? duration : 3, &fm, &fp);
    s_pubsub_floor(dt, duration < 3 ? duration : 3, &qm, &qp);
    size_t per = (size_t)(duration / c.dt) + 1024;
    s_rec rec = {.cap = per};
    rec.in = calloc(per, sizeof *rec.in);
    rec.decide_s = calloc(per, sizeof *rec.decide_s);
    double *lag = calloc(per, sizeof *lag);
    size_t n = 0;
    ctl_loop_result r;
    int rc = rec.in && rec.decide_s && lag ? s_run_case(server, &c, &rec, lag, &n, &r) : -1;
    if (rc == 0) {
        /* lag is ascending already */
        double pm = s_q(lag, n, 0.5), pp = s_q(lag, n, 0.99);
        char b[4][32];
        printf("{\"bench\":\"control_realtime_pacing\",\"transport\":\"%s\","
               "\"law\":\"position\",\"preset\":\"%s\","
               "\"sessions\":1,\"factor\":1,\"dt\":%g,\"duration_s\":%g,\"wall_s\":%.3f,"
               "\"samples\":%llu,\"paced_samples\":%zu,\"pace_median_ms\":%.3f,"
               "\"pace_p90_ms\":%.3f,\"pace_p99_ms\":%.3f,\"pace_p999_ms\":%.3f,"
               "\"pace_max_ms\":%.3f,\"pace_min_ms\":%.3f,\"floor_median_ms\":%.3f,"
               "\"floor_p99_ms\":%.3f,\"ratio_median\":%.2f,\"ratio_p99\":%.2f,"
               "\"pace_clock\":\"%s\",\"clock_start_uncertainty_ms\":%.3f,\"inputs_sent\":%llu,"
               "\"input_lag_hist\":[%llu,%llu,%llu,%llu],\"inputs_next_step_pct\":%.3f,"
               "\"input_lag_mean\":%.4f,\"input_lag_max\":%llu,\"deadline_misses\":%llu,"
               "\"gaps\":%llu,\"filled\":%llu,\"lost\":%llu,\"pubsub_floor_median_ms\":%s,"
               "\"pubsub_floor_p99_ms\":%s,\"ratio_median_pubsub\":%s,\"ratio_p99_pubsub\":%s}\n",
               s_transport, c.preset, c.dt, duration, r.wall_s, (unsigned long long)r.samples, n,
               1e3 * pm, 1e3 * s_q(lag, n, 0.9), 1e3 * pp, 1e3 * s_q(lag, n, 0.999),
               1e3 * (n ? lag[n - 1] : NAN), 1e3 * (n ? lag[0] : NAN), 1e3 * fm, 1e3 * fp, pm / fm,
               pp / fp, s_same_host ? "daemon_epoch" : "create_midpoint",
               1e3 * r.pace_uncertainty_s, (unsigned long long)r.inputs_sent,
               (unsigned long long)r.lag_hist[0], (unsigned long long)r.lag_hist[1],
               (unsigned long long)r.lag_hist[2], (unsigned long long)r.lag_hist[3],
               r.inputs_sent ? 100.0 * (double)r.lag_hist[0] / (double)r.inputs_sent : NAN,
               r.lag_mean, (unsigned long long)r.lag_max, (unsigned long long)r.deadline_misses,
               (unsigned long long)r.gaps, (unsigned long long)r.filled, (unsigned long long)r.lost,
               s_ms(b[0], sizeof b[0], qm), s_ms(b[1], sizeof b[1], qp),
               s_ratio(b[2], sizeof b[2], pm, qm), s_ratio(b[3], sizeof b[3], pp, qp));
        fflush(stdout);
    }
    free(rec.in);
    free(rec.decide_s);
    free(lag);
    return rc;
}

/* ---- many real-time sessions ------------------------------------------------------------ */

#define MULTI_MAX 1000

typedef struct s_multi {
    uint32_t first_id, n;
    double clock0[MULTI_MAX]; /* per session: the midpoint of its Create round trip [s] */
    double dt;
    double *lag;
    size_t n_lag, cap;
    lugre_subscriber *sub;
    uint64_t filled_seen[MULTI_MAX];
} s_multi;

static void s_multi_samples(void *arg, uint32_t sid, const lugre_sample *smp, size_t n)
{
    s_multi *m = arg;
    double now = now_s();
    uint32_t k = sid - m->first_id;
    lugre_subscriber_stats st; /* a ReadTrace fill says nothing about pacing */
    if (k < m->n && lugre_subscriber_stats_get(m->sub, sid, &st) == LUGRE_OK &&
        st.filled > m->filled_seen[k]) {
        m->filled_seen[k] = st.filled;
        return;
    }
    for (size_t i = 0; i < n && k < m->n && m->n_lag < m->cap; i++)
        m->lag[m->n_lag++] = now - (m->clock0[k] + smp[i].t);
}

static int s_realtime_multi(const char *server, uint32_t sessions, double duration, double dt)
{
    double fm, fp, qm, qp;
    s_floor_json(dt, duration < 3 ? duration : 3, &fm, &fp);
    s_pubsub_floor(dt, duration < 3 ? duration : 3, &qm, &qp);
    s_multi *m = calloc(1, sizeof *m);
    lugre_client *c = NULL;
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    void *ctx = s_ctx ? s_ctx : zmq_ctx_new();
    o.zmq_ctx = ctx;
    int rc = m && sessions <= MULTI_MAX && lugre_client_new(&c, server, &o) == LUGRE_OK ? 0 : -1;
    lugre_hello_info hi = {0};
    if (rc == 0 && lugre_client_hello(c, &hi) != LUGRE_OK)
        rc = -1;
    if (rc == 0) {
        m->n = sessions;
        m->dt = dt;
        m->cap = (size_t)(sessions * (duration / dt + 64));
        m->lag = calloc(m->cap, sizeof *m->lag);
        rc = m->lag ? 0 : -1;
    }
    lugre_subscriber_handler h = {.samples = s_multi_samples, .arg = m};
    char ep[300];
    snprintf(ep, sizeof ep, "%s", hi.stream_endpoint);
    /* no ReadTrace gap filling (rpc NULL): a subscriber that falls behind counts the samples
     * it missed as lost instead of spending the window reading them back */
    if (rc == 0 && lugre_subscriber_new(&m->sub, ep, NULL, &h, ctx) != LUGRE_OK)
        rc = -1;
    const char *set[] = {"vp=0.01", "u=0"};
    uint32_t created = 0;
    for (uint32_t i = 0; rc == 0 && i < sessions; i++) {
        lugre_create_opts co;
        lugre_create_opts_init(&co);
        co.preset = "canudas1995";
        co.set = set;
        co.n_set = 2;
        co.solver.dt = dt;
        co.mode = LUGRE_MODE_REALTIME;
        co.realtime_factor = 1.0;
        co.stream = 1;
        co.batch_samples = 1;
        lugre_session_info info;
        double t0 = now_s();
        if (lugre_client_create(c, &co, &info) != LUGRE_OK) {
            fprintf(stderr, "bench_control: create: %s\n", lugre_client_last_error(c)->message);
            rc = -1;
            break;
        }
        double t1 = now_s();
        if (i == 0)
            m->first_id = info.id;
        if (info.id != m->first_id + i) {
            fprintf(stderr, "bench_control: session ids not consecutive (%u after %u)\n", info.id,
                    m->first_id);
            rc = -1;
            break;
        }
        m->clock0[i] = 0.5 * (t0 + t1);
        /* paused at once: all start together below, none with a backlog from the others'
         * Creates */
        if (lugre_client_run_stop(c, info.id) != LUGRE_OK)
            rc = -1;
        created++;
    }
    /* followed from where each is, then resumed on the clock (its epoch: a fresh Get) */
    for (uint32_t i = 0; rc == 0 && i < created; i++) {
        lugre_session_detail sd;
        if (lugre_client_get(c, m->first_id + i, &sd) != LUGRE_OK ||
            lugre_subscriber_add(m->sub, m->first_id + i, sd.counters.next_seq) != LUGRE_OK)
            rc = -1;
    }
    for (uint32_t i = 0; rc == 0 && i < created; i++) {
        lugre_session_detail sd;
        double t0 = now_s();
        if (lugre_client_run(c, m->first_id + i, 0, NULL, NULL) != LUGRE_OK) {
            rc = -1;
            break;
        }
        double t1 = now_s();
        if (lugre_client_get(c, m->first_id + i, &sd) != LUGRE_OK)
            rc = -1;
        m->clock0[i] =
            s_same_host && sd.info.realtime_epoch_ms > 0
                ? sd.info.realtime_epoch_ms / 1e3 - (double)sd.info.realtime_epoch_step * dt
                : 0.5 * (t0 + t1) - (double)sd.info.step_index * dt;
        lugre_subscriber_poll(m->sub, 0); /* keep the SUB queue short meanwhile */
    }
    if (rc != 0)
        fprintf(stderr, "bench_control: %u sessions: setting up failed: %s\n", sessions,
                lugre_client_last_error(c)->message);
    lugre_stats st0 = {0}, st1 = {0};
    if (rc == 0)
        lugre_client_stats(c, &st0);
    double t_start = now_s(), t_end = t_start + duration;
    while (rc == 0 && now_s() < t_end)
        if ((rc = lugre_subscriber_poll(m->sub, 100)) > 0)
            rc = 0;
    if (rc != 0)
        fprintf(stderr, "bench_control: %u sessions: %s\n", sessions, lugre_strerror(rc));
    else if (!m->n_lag)
        fprintf(stderr, "bench_control: %u sessions: no sample arrived\n", sessions);
    if (rc == 0)
        lugre_client_stats(c, &st1);
    double window = now_s() - t_start;
    uint64_t lost = 0;
    for (uint32_t i = 0; i < created; i++) {
        lugre_subscriber_stats ss;
        if (lugre_subscriber_stats_get(m->sub, m->first_id + i, &ss) == LUGRE_OK)
            lost += ss.lost;
    }
    for (uint32_t i = 0; i < created; i++)
        lugre_client_destroy_session(c, m->first_id + i);
    if (rc == 0 && m->n_lag) {
        qsort(m->lag, m->n_lag, sizeof *m->lag, cmp_dbl_asc);
        double pm = s_q(m->lag, m->n_lag, 0.5), pp = s_q(m->lag, m->n_lag, 0.99);
        char b[4][32];
        printf("{\"bench\":\"control_realtime_pacing\",\"transport\":\"%s\","
               "\"law\":\"none\",\"preset\":\"canudas1995\","
               "\"sessions\":%u,\"factor\":1,\"dt\":%g,\"duration_s\":%g,\"paced_samples\":%zu,"
               "\"pace_median_ms\":%.3f,\"pace_p90_ms\":%.3f,\"pace_p99_ms\":%.3f,"
               "\"pace_p999_ms\":%.3f,\"pace_max_ms\":%.3f,\"floor_median_ms\":%.3f,"
               "\"floor_p99_ms\":%.3f,\"ratio_median\":%.2f,\"ratio_p99\":%.2f,"
               "\"pace_clock\":\"%s\",\"inputs_sent\":0,\"deadline_misses\":%llu,"
               "\"steps\":%llu,\"window_s\":%.3f,\"lost\":%llu,\"pubsub_floor_median_ms\":%s,"
               "\"pubsub_floor_p99_ms\":%s,\"ratio_median_pubsub\":%s,\"ratio_p99_pubsub\":%s}\n",
               s_transport, sessions, dt, duration, m->n_lag, 1e3 * pm,
               1e3 * s_q(m->lag, m->n_lag, 0.9), 1e3 * pp, 1e3 * s_q(m->lag, m->n_lag, 0.999),
               1e3 * m->lag[m->n_lag - 1], 1e3 * fm, 1e3 * fp, pm / fm, pp / fp,
               s_same_host ? "daemon_epoch" : "create_midpoint",
               (unsigned long long)(st1.deadline_misses - st0.deadline_misses),
               (unsigned long long)(st1.steps - st0.steps), window, (unsigned long long)lost,
               s_ms(b[0], sizeof b[0], qm), s_ms(b[1], sizeof b[1], qp),
               s_ratio(b[2], sizeof b[2], pm, qm), s_ratio(b[3], sizeof b[3], pp, qp));
        fflush(stdout);
    }
    lugre_subscriber_destroy(&m->sub);
    lugre_client_destroy(&c);
    if (ctx && ctx != s_ctx)
        zmq_ctx_term(ctx);
    if (m)
        free(m->lag);
    free(m);
    return rc;
}

/* ---- main ------------------------------------------------------------------------------- */

int main(int argc, char **argv)
{
    static const char *const transports[] = {"tcp", "ipc", "inproc", NULL};
    if (argc >= 2 && !strcmp(argv[1], PUBSUB_CHILD))
        return s_pubsub_child(argc, argv);
    const char *server = NULL;
    int rounds = 3, quick = 0, rt_only = 0, prio = 0, spin = 0, tr = 0;
    double rt = 60;
    opt_row rows[] = {
        {ROW_STR("server", &server, "EP",
                 "use this lugred (default: start one on free loopback ports)")},
        {ROW_INT("rounds", &rounds, "N", "controller/bare rounds per lockstep case (default 3)"),
         ROW_RANGE(1, 1000000)},
        {ROW_DBL("rt-duration", &rt, "S", "length of the real-time run (default 60)"),
         ROW_POSITIVE},
        {ROW_FLAG("realtime-only", &rt_only, "skip the lockstep cases")},
        {ROW_INT("realtime-priority", &prio, "N",
                 "start lugred with --realtime-priority N (SCHED_FIFO)"),
         ROW_RANGE(1, 99)},
        {ROW_INT("spin-us", &spin, "N",
                 "start lugred with --spin-us N (busy-wait the last N us before a deadline)"),
         ROW_RANGE(0, 1000)},
        {ROW_ENUM("transport", &tr, transports, "T",
                  "how the controllers reach the server this program starts: tcp (loopback, "
                  "default), ipc (ipc:// endpoints) or inproc (the server embedded in this "
                  "process)")},
        {ROW_FLAG("quick", &quick, "--rounds 1 --rt-duration 5 (unless given)")},
        OPT_ROW_END};
    opt_spec spec = {
        .prog = "bench_control",
        .args = "",
        .summary = "Control latency of the controllers' loop, as JSON lines: in lockstep the "
                   "controller's own time per cycle (decide + Step round trip + read) beside the "
                   "bare Step round trip with the same inputs; in real time (factor 1, dt 1 ms) "
                   "the pacing error.",
        .max_pos = 0};
    int prc = opt_parse_exit(&spec, rows, argc, argv);
    if (prc >= 0)
        return prc;
    if (quick && !opt_given(rows, "rounds"))
        rounds = 1;
    if (quick && !opt_given(rows, "rt-duration"))
        rt = 5;
    char prio_text[8];
    snprintf(prio_text, sizeof prio_text, "%d", prio);
    const char *rt_priority = prio ? prio_text : NULL; /* for the lugred started here */
    char spin_text[8];
    snprintf(spin_text, sizeof spin_text, "%d", spin);
    s_daemon d = {0};
    lugre_server_thread *emb = NULL;
    char emb_rpc[256];
    const char *transport = transports[tr];
    s_transport = transport;
    if (server && strcmp(transport, "tcp") != 0) {
        fprintf(stderr, "bench_control: --transport is for the server this program starts, "
                        "not with --server\n");
        return 2;
    }
    if (!server && !strcmp(transport, "inproc")) {
        if (s_embed_start(&emb, (unsigned)prio, (unsigned)spin, emb_rpc, sizeof emb_rpc) != 0)
            return 1;
        server = emb_rpc;
        s_same_host = 1;
    } else if (!server) {
        if (s_daemon_start(&d, rt_priority, spin ? spin_text : NULL, !strcmp(transport, "ipc")) !=
            0) {
            fprintf(stderr, "bench_control: cannot start %s\n", LUGRED_PATH);
            return 1;
        }
        server = d.rpc;
        s_same_host = 1;
    }
    double load[3] = {0, 0, 0};
    FILE *lf = fopen("/proc/loadavg", "r");
    if (lf) {
        if (fscanf(lf, "%lf %lf %lf", &load[0], &load[1], &load[2]) != 3)
            load[0] = NAN;
        fclose(lf);
    }
    printf("{\"bench\":\"control_config\",\"transport\":\"%s\",\"server\":\"%s\","
           "\"own_lugred\":%s,\"rounds\":%d,"
           "\"rt_duration_s\":%g,\"cpus\":%ld,\"loadavg_1min\":%.2f,"
           "\"realtime_priority\":%s,\"spin_us\":%d}\n",
           transport, server, d.pid || emb ? "true" : "false", rounds, rt,
           sysconf(_SC_NPROCESSORS_ONLN), load[0], rt_priority ? rt_priority : "0",
           d.pid || emb ? spin : 0);
    fflush(stdout);
    const s_case cases[] = {
        {.name = "position",
         .preset = "canudas1995",
         .dt = 1e-3,
         .duration = 5,
         .target = 0.1,
         .mode = LUGRE_MODE_LOCKSTEP,
         .factor = 1},
        {.name = "dwell",
         .preset = "paper-fig4",
         .dt = 1e-2,
         .duration = 60,
         .stations = "1:1,2.5:1,0.5:1",
         .mode = LUGRE_MODE_LOCKSTEP,
         .factor = 1},
    };
    int rc = 0;
    for (size_t i = 0; rc == 0 && !rt_only && i < sizeof cases / sizeof cases[0]; i++)
        rc = s_lockstep(server, &cases[i], rounds);
    if (rc == 0)
        rc = s_realtime(server, rt, 1e-3);
    if (rc == 0)
        rc = s_realtime(server, rt, 1e-4);
    if (rc == 0)
        rc = s_realtime_multi(server, 100, rt, 1e-3);
    if (d.pid)
        s_daemon_stop(&d);
    if (emb)
        s_embed_stop(&emb);
    return rc == 0 ? 0 : 1;
}
