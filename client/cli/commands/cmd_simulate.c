/* cmd_simulate.c: `lugre simulate`: one run of a preset to --until, through a lockstep session
 * of the server. Every step's sample is read back from the session's ring buffer right after
 * its chunk of steps (the ring holds a whole chunk), so nothing is lost; the CSV has the
 * initial state at t = 0 and then one row per step, numbers that read back to the same double. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"

#define S_RING 32768u /* samples per chunk when writing CSV */

typedef struct s_csv {
    FILE *f;
    uint64_t rows;
    double last_t;
    int quiet;
    double t0, last_print; /* progress on stderr for long runs */
} s_csv;

static double s_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* A line on stderr about every 2 s once a run has taken more than 2 s. */
static void s_on_progress(void *arg, uint64_t done, uint64_t steps)
{
    s_csv *c = arg;
    double now = s_now();
    if (c->quiet || done >= steps || now - c->t0 < 2.0 || now - c->last_print < 2.0)
        return;
    c->last_print = now;
    fprintf(stderr, "lugre simulate: %llu/%llu steps (%.0f%%), %.1f s\n", (unsigned long long)done,
            (unsigned long long)steps, 100.0 * (double)done / (double)steps, now - c->t0);
}

static void s_on_sample(void *arg, const lugre_sample *s)
{
    s_csv *c = arg;
    if (c->rows > 0 && !(s->t > c->last_t))
        return; /* never two rows for one time */
    cli_csv_trace_row(c->f, s);
    c->rows++;
    c->last_t = s->t;
}

static void s_print_metrics_text(const lugre_metrics *m)
{
    double v[CLI_N_METRICS];
    cli_metric_values(m, v);
    printf("%-24s %llu\n", cli_metric_names()[0], (unsigned long long)m->cycles);
    for (int i = 1; i < CLI_N_METRICS; i++) {
        if (isfinite(v[i]))
            printf("%-24s %s\n", cli_metric_names()[i], NUM_STR(v[i]));
        else
            printf("%-24s undefined\n", cli_metric_names()[i]);
    }
}

int cmd_simulate(lugri_cli *cli, int argc, char **argv)
{
    const char *preset = NULL, *csv = NULL;
    cli_list set = {0};
    cli_solver_args sa = {0};
    double until = 0;
    int metrics = 0, json = 0, quiet = 0, units = 0;
    cli_opt opts[] = {
        {ROW_STR("preset", &preset, "NAME", "preset to run (see 'lugre params')")},
        {ROW_LIST("set", &set, "NAME=VALUE", "parameter override on the preset")},
        {ROW_DBL("until", &until, "T", "simulated time to reach [s]"), ROW_POSITIVE, ROW_REQUIRED},
        {ROW_DBL("dt", &sa.dt, "DT", "communication step, one sample each (default 0.01)"),
         ROW_POSITIVE},
        {ROW_STR("method", &sa.method, "M", "bdf (default), dopri5, dirk or rk4")},
        {ROW_DBL("rtol", &sa.rtol, "R", "relative tolerance (default 1e-6)")},
        {ROW_DBL("atol", &sa.atol, "A", "absolute tolerance (default 1e-10)")},
        {ROW_DBL("max-step", &sa.max_step, "S", "largest internal step")},
        {ROW_DBL("fixed-step", &sa.fixed_step, "S", "rk4 internal step (default dt)")},
        {ROW_STR("csv", &csv, "FILE",
                 "write the trace: header t,x,v,z,l,F,vp,u, a row at t = 0, then one row per step "
                 "('-': stdout)")},
        {ROW_FLAG("units", &units,
                  "--csv's header with units: t[s],x[m],v[m/s],z[m],l[m],F[N],vp[m/s],u[N]")},
        {ROW_FLAG("metrics", &metrics, "print the cycle metrics")},
        {ROW_FLAG("json", &json,
                  "print JSON: with --metrics one object with the metrics (null where undefined), "
                  "else the final state")},
        {ROW_FLAG("quiet", &quiet, "no progress on stderr for long runs")},
        OPT_ROW_END};
    cli_spec spec =
        CLI_SPEC("lugre simulate", "",
                 "Runs a preset (with overrides) from t = 0 to --until on the server and "
                 "prints its final state or cycle metrics, and writes its trace as CSV."
                 " Without --server (or LUGRE_SERVER) it runs on an embedded in-process server.",
                 0, 0);
    char *pos[CLI_MAXPOS];
    int npos;
    char err[512];
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    if (rc < 0 && !preset)
        rc = cli_usage(&spec, "--preset NAME is required (see 'lugre params')");
    if (rc < 0 && cli_model_check(preset, &set, NULL, err, sizeof err) != LUGRE_OK)
        rc = cli_usage(&spec, "%s", err);
    if (rc < 0 && cli_solver_from_args(&sa, &co.solver, err, sizeof err) != LUGRE_OK)
        rc = cli_usage(&spec, "%s", err);
    int csv_stdout = csv && strcmp(csv, "-") == 0;
    if (rc < 0 && csv_stdout && (metrics || json))
        rc = cli_usage(&spec, "--csv - writes to stdout: give --csv FILE with --metrics/--json");
    if (rc < 0 && sa.dt > 0 && until / sa.dt > 1e12)
        rc = cli_usage(&spec, "--until / --dt: more than 1e12 steps");
    if (rc >= 0) {
        cli_list_free(&set);
        return rc;
    }
    if ((rc = cli_connect(cli, "simulate")) != CLI_EXIT_OK) {
        cli_list_free(&set);
        return rc;
    }

    uint32_t ring = S_RING;
    const lugre_limits *lim = &cli->hello.limits;
    if (lim->max_ring_capacity && lim->max_ring_capacity < ring)
        ring = lim->max_ring_capacity;
    co.preset = preset;
    co.set = set.v;
    co.n_set = set.n;
    co.label = "lugre simulate";
    co.ring_capacity = csv ? ring : 0;
    lugre_session_info info;
    int e = lugre_client_create(cli->client, &co, &info);
    cli_list_free(&set);
    if (e != LUGRE_OK)
        return cli_fail(cli, "simulate", "create", e);

    FILE *f = NULL;
    s_csv out = {NULL, 0, 0, quiet, s_now(), 0};
    cli_advance a;
    memset(&a, 0, sizeof a);
    lugre_session_detail d;
    e = lugre_client_get(cli->client, info.id, &d);
    if (e != LUGRE_OK) {
        rc = cli_fail(cli, "simulate", "get", e);
        goto done;
    }
    double dt = sa.dt > 0 ? sa.dt : (info.dt > 0 ? info.dt : d.solver.dt);
    if (!(dt > 0)) {
        fprintf(stderr, "lugre simulate: the server reported no dt; give --dt\n");
        rc = CLI_EXIT_FAIL;
        goto done;
    }
    if (csv) {
        f = csv_stdout ? stdout : fopen(csv, "w");
        if (!f) {
            fprintf(stderr, "lugre simulate: --csv %s: %s\n", csv, strerror(errno));
            rc = CLI_EXIT_FAIL;
            goto done;
        }
        setvbuf(f, NULL, _IOFBF, 1 << 16);
        out.f = f;
        cli_csv_trace_header(f, units);
        lugre_sample s0 = {0,         d.info.t,    d.state.x,   d.state.v, d.state.z,
                           d.state.l, d.outputs.F, d.inputs.vp, d.inputs.u};
        s_on_sample(&out, &s0);
    }
    a.id = info.id;
    a.step0 = d.info.step_index;
    a.steps = cli_steps_to(until, dt);
    a.read_trace = csv != NULL;
    a.max_chunk = csv ? ring : 0;
    a.seq = d.counters.next_seq;
    a.on_sample = csv ? s_on_sample : NULL;
    a.on_progress = s_on_progress;
    a.arg = &out;
    e = cli_advance_run(cli, &a);
    if (e == LUGRE_ELIMIT && a.lost) {
        fprintf(stderr, "lugre simulate: %llu samples were no longer in the ring\n",
                (unsigned long long)a.lost);
        rc = CLI_EXIT_FAIL;
        goto done;
    }
    if (e != LUGRE_OK) {
        rc = cli_fail(cli, "simulate", a.what ? a.what : "step", e);
        goto done;
    }
    if (csv && out.rows != a.steps + 1) {
        fprintf(stderr, "lugre simulate: %llu rows for %llu steps\n", (unsigned long long)out.rows,
                (unsigned long long)a.steps);
        rc = CLI_EXIT_FAIL;
        goto done;
    }
    if (metrics && json) {
        cli_json_metrics(stdout, &a.last.metrics);
    } else if (metrics) {
        s_print_metrics_text(&a.last.metrics);
    } else if (json) {
        printf("{\"steps\":%llu,\"t\":", (unsigned long long)a.last.step_index);
        cli_json_num(stdout, a.last.t);
        printf(",\"state\":");
        cli_json_state(stdout, &a.last.state);
        printf(",\"F\":");
        cli_json_num(stdout, a.last.outputs.F);
        printf("}\n");
    } else if (!csv) {
        printf("steps %llu t %s x %s l %s v %s z %s F %s\n", (unsigned long long)a.last.step_index,
               NUM_STR(a.last.t), NUM_STR(a.last.state.x), NUM_STR(a.last.state.l),
               NUM_STR(a.last.state.v), NUM_STR(a.last.state.z), NUM_STR(a.last.outputs.F));
    }
    rc = CLI_EXIT_OK;
done:
    if (f) { /* any write that failed, not only the last flush: a full disk loses no row quietly */
        char werr[320];
        if (trace_csv_close(f, "--csv", csv, werr, sizeof werr) != 0 && rc == CLI_EXIT_OK) {
            fprintf(stderr, "lugre simulate: %s\n", werr);
            rc = CLI_EXIT_FAIL;
        }
    }
    lugre_client_destroy_session(cli->client, info.id);
    return rc;
}
