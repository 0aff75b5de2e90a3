/* bench_fit_service: what a fit job costs the daemon's other clients. The server runs in a
 * thread of this process over inproc (lugre_server_thread, as `lugre` embeds it); one client
 * times N lockstep Step round trips (count 1) with no fit running (the baseline), then the
 * same N while a long fit job (six parameters, 64 starts) runs on its own thread, then the
 * job is cancelled and the time until it reports FIT_CANCELLED is measured. One JSON line:
 * median and p99 of each run and their ratios (with fit / baseline).
 * usage: bench_fit_service [N] (default 2000) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <zmq.h>

#include "lugre/client.h"
#include "lugre/server.h"

static double s_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int s_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* N Step round trips [us] into us (sorted); -1 on a failure */
static int s_steps(lugre_client *c, uint32_t sid, uint64_t *step, int n, double *us)
{
    lugre_step_result r;
    for (int i = 0; i < n; i++) {
        memset(&r, 0, sizeof r);
        double t0 = s_now();
        if (lugre_client_step(c, sid, *step, 1, NULL, &r) != LUGRE_OK)
            return -1;
        us[i] = 1e6 * (s_now() - t0);
        *step = r.step_index;
    }
    qsort(us, (size_t)n, sizeof *us, s_cmp);
    return 0;
}

int main(int argc, char **argv)
{
    int n = argc > 1 ? atoi(argv[1]) : 2000;
    if (n < 10 || n > 1000000) {
        fprintf(stderr, "usage: bench_fit_service [N >= 10]\n");
        return 2;
    }
    char err[256];
    void *ctx = zmq_ctx_new();
    lugre_server_config cfg;
    lugre_server_config_default(&cfg);
    snprintf(cfg.rpc_endpoint, sizeof cfg.rpc_endpoint, "inproc://bench-fit-rpc");
    snprintf(cfg.pub_endpoint, sizeof cfg.pub_endpoint, "inproc://bench-fit-pub");
    cfg.log_level = LUGRE_LOG_ERROR;
    lugre_server_thread *srv = NULL;
    if (lugre_server_thread_start(&srv, &cfg, ctx, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "bench_fit_service: %s\n", err);
        return 1;
    }
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.zmq_ctx = ctx;
    lugre_client *c = NULL;
    lugre_session_info info;
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.preset = "paper-sigma2-0.2";
    if (lugre_client_new(&c, cfg.rpc_endpoint, &o) != LUGRE_OK ||
        lugre_client_create(c, &co, &info) != LUGRE_OK) {
        fprintf(stderr, "bench_fit_service: no session\n");
        return 1;
    }
    /* the trace of the fit: x, v, l of the same preset, 4 s at 100 Hz */
    lugre_model m;
    lugre_model_preset(&m, "paper-sigma2-0.2", err, sizeof err);
    lugre_solver_opts so;
    lugre_solver_opts_default(&so);
    so.dt = 0.01;
    lugre_sim *sim = NULL;
    if (lugre_sim_new(&sim, &m, &so, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "bench_fit_service: %s\n", err);
        return 1;
    }
    enum { NS = 401 };
    static double t[NS], x[NS], v[NS], l[NS];
    lugre_state st = m.x0;
    for (int i = 0; i < NS; i++) {
        if (i > 0) {
            lugre_step_out out;
            lugre_sim_step(sim, &out, err, sizeof err);
            st = out.s;
        }
        t[i] = 0.01 * i;
        x[i] = st.x;
        v[i] = st.v;
        l[i] = st.l;
    }
    lugre_sim_destroy(&sim);
    double *base = malloc((size_t)n * sizeof *base), *busy = malloc((size_t)n * sizeof *busy);
    uint64_t step = 0;
    (void)s_steps(c, info.id, &step, n / 10 + 1, base); /* warm-up */
    if (s_steps(c, info.id, &step, n, base) != 0) {
        fprintf(stderr, "bench_fit_service: Step failed\n");
        return 1;
    }
    lugre_fit_opts fo;
    lugre_fit_opts_init(&fo);
    const char *set[] = {"sigma1=140"};
    const char *free_names[] = {"sigma0", "sigma1", "Fc", "Fs", "vs", "m"};
    fo.preset = "paper-sigma2-0.2";
    fo.set = set;
    fo.n_set = 1;
    fo.n = NS;
    fo.t = t;
    fo.col[0] = x;
    fo.col[1] = v;
    fo.col[2] = l;
    fo.free_names = free_names;
    fo.n_free = 6;
    fo.starts = 64;
    fo.stages = 1;
    fo.max_iterations = 100000;
    uint64_t job = 0;
    lugre_fit_status fs;
    if (lugre_client_fit(c, &fo, &job) != LUGRE_OK) {
        fprintf(stderr, "bench_fit_service: Fit: %s\n", lugre_client_last_error(c)->message);
        return 1;
    }
    do /* until the job is under way */
        lugre_client_fit_status(c, job, &fs);
    while (fs.state == LUGRE_FIT_RUNNING && fs.iterations < 1);
    int ok = s_steps(c, info.id, &step, n, busy) == 0;
    lugre_client_fit_status(c, job, &fs);
    int running = fs.state == LUGRE_FIT_RUNNING; /* the fit ran beside every step */
    uint32_t iters = fs.iterations;
    double t0 = s_now();
    lugre_client_fit_cancel(c, job, NULL);
    do
        lugre_client_fit_status(c, job, &fs);
    while (fs.state == LUGRE_FIT_RUNNING && s_now() - t0 < 60);
    double cancel_ms = 1e3 * (s_now() - t0);
    if (!ok) {
        fprintf(stderr, "bench_fit_service: Step failed beside the fit\n");
        return 1;
    }
    double b50 = base[n / 2], b99 = base[(size_t)(0.99 * n)];
    double f50 = busy[n / 2], f99 = busy[(size_t)(0.99 * n)];
    printf("{\"bench\":\"fit_service\",\"steps\":%d,\"baseline_us\":{\"p50\":%.1f,\"p99\":%.1f},"
           "\"with_fit_us\":{\"p50\":%.1f,\"p99\":%.1f},\"ratio_p50\":%.3f,\"ratio_p99\":%.3f,"
           "\"fit_ran_throughout\":%s,\"fit_iterations_meanwhile\":%u,\"cancel_ms\":%.1f,"
           "\"cancelled\":%s}\n",
           n, b50, b99, f50, f99, f50 / b50, f99 / b99, running ? "true" : "false", iters,
           cancel_ms, fs.state == LUGRE_FIT_CANCELLED ? "true" : "false");
    free(base);
    free(busy);
    lugre_client_destroy(&c);
    lugre_server_thread_stop(&srv);
    zmq_ctx_term(ctx);
    return 0;
}
