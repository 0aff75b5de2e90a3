/* cmd_simulate.c: `lugre simulate`: one run of a preset to --until, through a lockstep session
 * of the server. Every step's sample is read back from the session's ring buffer right after
 * its chunk of steps (the ring holds a whole chunk), so nothing is lost; the CSV has the
 * initial state at t = 0 and then one row per step, numbers that read back to the same double. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "clock.h"
#include "trace_sink.h"

#define S_RING 32768u /* samples per chunk when writing CSV */

typedef struct s_csv {
    trace_sink *sink; /* --csv FILE: CSV, or MCAP for FILE.mcap; whole or not at all */
    uint64_t rows;
    double last_t;
    uint32_t session;
    int quiet;
    double t0, last_print; /* progress on stderr for long runs */
} s_csv;

/* A line on stderr about every 2 s once a run has taken more than 2 s. */
static void s_on_progress(void *arg, uint64_t done, uint64_t steps)
{
    s_csv *c = arg;
    double now = lugri_mono_s();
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
        return;                                    /* never two rows for one time */
    trace_sink_samples(c->sink, c->session, s, 1); /* a failed write: the close says so */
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

/* The command line: what the options table fills in and the create options built from it. */
typedef struct s_args {
    const char *preset, *csv;
    opt_list set; /* owned: freed once the session is created */
    opt_solver sa;
    double until;
    int metrics, json, quiet, units;
    int csv_stdout; /* --csv - */
    lugre_create_opts co;
} s_args;

/* Options, --help and every check that needs no server; -1 to go on, else the exit code. */
static int s_parse(s_args *a, int argc, char **argv)
{
    *a = (s_args){0};
    opt_row opts[] = {
        OPT_MODEL_ROWS(&a->preset, &a->set, NULL),
        {ROW_DBL("until", &a->until, "T", "simulated time to reach [s]"), ROW_POSITIVE,
         ROW_REQUIRED},
        OPT_SOLVER_ROWS(&a->sa, OPT_SOLVER_DT_DEFAULT),
        {ROW_STR("csv", &a->csv, "FILE",
                 "write the trace: header t,x,v,z,l,F,vp,u, a row at t = 0, then one row per step "
                 "('-': stdout; FILE.mcap: an MCAP recording)")},
        {ROW_FLAG("units", &a->units,
                  "--csv's header with units: t[s],x[m],v[m/s],z[m],l[m],F[N],vp[m/s],u[N]")},
        {ROW_FLAG("metrics", &a->metrics, "print the cycle metrics")},
        {ROW_FLAG("json", &a->json,
                  "print JSON: with --metrics one object with the metrics (null where undefined), "
                  "else the final state")},
        {ROW_FLAG("quiet", &a->quiet, "no progress on stderr for long runs")},
        OPT_ROW_END};
    opt_spec spec =
        CLI_SPEC("lugre simulate", "",
                 "Runs a preset (with overrides) from t = 0 to --until on the server and "
                 "prints its final state or cycle metrics, and writes its trace as CSV."
                 " Without --server (or LUGRE_SERVER) it runs on an embedded in-process server.",
                 0, 0);
    char *pos[CLI_MAXPOS];
    int npos;
    char err[512];
    lugre_create_opts_init(&a->co);
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    if (rc < 0 && !a->preset)
        rc = opt_usage(&spec, "--preset NAME is required (see 'lugre params')");
    if (rc < 0 && opt_model_check(a->preset, &a->set, NULL, err, sizeof err) != LUGRE_OK)
        rc = opt_usage(&spec, "%s", err);
    opt_solver_to(&a->sa, &a->co.solver);
    a->csv_stdout = a->csv && strcmp(a->csv, "-") == 0;
    if (rc < 0 && a->csv_stdout && (a->metrics || a->json))
        rc = opt_usage(&spec, "--csv - writes to stdout: give --csv FILE with --metrics/--json");
    if (rc < 0 && a->sa.dt > 0 && a->until / a->sa.dt > 1e12)
        rc = opt_usage(&spec, "--until / --dt: more than 1e12 steps");
    return rc;
}

/* The lockstep session, with a ring that holds a whole chunk when the trace is written; frees
 * the --set list. */
static int s_create(lugri_cli *cli, s_args *a, uint32_t ring, lugre_session_info *info)
{
    a->co.preset = a->preset;
    a->co.set = a->set.v;
    a->co.n_set = a->set.n;
    a->co.label = "lugre simulate";
    a->co.ring_capacity = a->csv ? ring : 0;
    int e = lugre_client_create(cli->client, &a->co, info);
    opt_list_free(&a->set);
    return e;
}

/* --csv: opens the file (or takes stdout), writes the header and the row at t = 0 from the
 * session's state before the first step. */
static int s_csv_open(const s_args *a, const lugre_session_detail *d, s_csv *out)
{
    char err[600];
    trace_sink_opts so = {.flag = "--csv", .units = a->units};
    out->sink = trace_sink_open(a->csv, &so, err, sizeof err);
    if (!out->sink) {
        fprintf(stderr, "lugre simulate: %s\n", err);
        return CLI_EXIT_FAIL;
    }
    out->session = d->info.id;
    trace_sink_session(out->sink, d);
    lugre_sample s0 = {0,          d->info.t,    d->state.x,   d->state.v, d->state.z,
                       d->state.l, d->outputs.F, d->inputs.vp, d->inputs.u};
    s_on_sample(out, &s0);
    return CLI_EXIT_OK;
}

/* What stdout gets after the run: the metrics, JSON or one line (nothing more with --csv). */
static void s_print_result(const s_args *a, const cli_advance *adv)
{
    if (a->metrics && a->json) {
        cli_json_metrics(stdout, &adv->last.metrics);
    } else if (a->metrics) {
        s_print_metrics_text(&adv->last.metrics);
    } else if (a->json) {
        jw w;
        jw_init(&w, stdout);
        jw_obj(&w, NULL);
        jw_u64(&w, "steps", adv->last.step_index);
        jw_num(&w, "t", adv->last.t);
        cli_jw_state(&w, "state", &adv->last.state);
        jw_num(&w, "F", adv->last.outputs.F);
        jw_end(&w, '}');
    } else if (!a->csv) {
        printf("steps %llu t %s x %s l %s v %s z %s F %s\n",
               (unsigned long long)adv->last.step_index, NUM_STR(adv->last.t),
               NUM_STR(adv->last.state.x), NUM_STR(adv->last.state.l), NUM_STR(adv->last.state.v),
               NUM_STR(adv->last.state.z), NUM_STR(adv->last.outputs.F));
    }
}

/* The run on the created session: its start (Get), the CSV's first row, the steps in chunks,
 * the checks that no sample went missing, the result; returns the exit code. */
static int s_run(lugri_cli *cli, const s_args *a, const lugre_session_info *info, uint32_t ring,
                 s_csv *out)
{
    cli_advance adv;
    memset(&adv, 0, sizeof adv);
    lugre_session_detail d;
    int e = lugre_client_get(cli->client, info->id, &d);
    if (e != LUGRE_OK)
        return cli_fail(cli, "simulate", "get", e);
    double dt = a->sa.dt > 0 ? a->sa.dt : (info->dt > 0 ? info->dt : d.solver.dt);
    if (!(dt > 0)) {
        fprintf(stderr, "lugre simulate: the server reported no dt; give --dt\n");
        return CLI_EXIT_FAIL;
    }
    if (a->csv && s_csv_open(a, &d, out) != CLI_EXIT_OK)
        return CLI_EXIT_FAIL;
    adv.id = info->id;
    adv.step0 = d.info.step_index;
    adv.steps = cli_steps_to(a->until, dt);
    adv.read_trace = a->csv != NULL;
    adv.max_chunk = a->csv ? ring : 0;
    adv.seq = d.counters.next_seq;
    adv.on_sample = a->csv ? s_on_sample : NULL;
    adv.on_progress = s_on_progress;
    adv.arg = out;
    e = cli_advance_run(cli, &adv);
    if (adv.interrupted) {
        fprintf(stderr, "lugre simulate: interrupted at step %llu of %llu\n",
                (unsigned long long)adv.done, (unsigned long long)adv.steps);
        return cli_interrupt_exit();
    }
    if (e == LUGRE_ELIMIT && adv.lost) {
        fprintf(stderr, "lugre simulate: %llu samples were no longer in the ring\n",
                (unsigned long long)adv.lost);
        return CLI_EXIT_FAIL;
    }
    if (e != LUGRE_OK)
        return cli_fail(cli, "simulate", adv.what ? adv.what : "step", e);
    if (a->csv && out->rows != adv.steps + 1) {
        fprintf(stderr, "lugre simulate: %llu rows for %llu steps\n", (unsigned long long)out->rows,
                (unsigned long long)adv.steps);
        return CLI_EXIT_FAIL;
    }
    s_print_result(a, &adv);
    return CLI_EXIT_OK;
}

int cmd_simulate(lugri_cli *cli, int argc, char **argv)
{
    s_args a;
    int rc = s_parse(&a, argc, argv);
    if (rc >= 0 || (rc = cli_connect(cli, "simulate")) != CLI_EXIT_OK) {
        opt_list_free(&a.set);
        return rc;
    }
    cli_interrupt_on(); /* Ctrl-C: the session destroyed and no file cut mid-row */
    uint32_t ring = S_RING;
    const lugre_limits *lim = &cli->hello.limits;
    if (lim->max_ring_capacity && lim->max_ring_capacity < ring)
        ring = lim->max_ring_capacity;
    lugre_session_info info;
    int e = s_create(cli, &a, ring, &info);
    if (e != LUGRE_OK)
        return cli_fail(cli, "simulate", "create", e);

    s_csv out = {.quiet = a.quiet, .t0 = lugri_mono_s()};
    rc = s_run(cli, &a, &info, ring, &out);
    if (out.sink) { /* any write that failed: a full disk loses no row quietly */
        char werr[600];
        int atomic = trace_sink_atomic(out.sink);
        if (trace_sink_close(&out.sink, rc == CLI_EXIT_OK, werr, sizeof werr) != 0 &&
            rc == CLI_EXIT_OK) {
            fprintf(stderr, "lugre simulate: %s\n", werr);
            rc = CLI_EXIT_FAIL;
        }
        if (atomic && rc != CLI_EXIT_OK)
            fprintf(stderr, "lugre simulate: --csv %s not written\n", a.csv);
    }
    if (lugre_client_down_ms(cli->client) == 0) /* a daemon that is gone keeps nothing */
        lugre_client_destroy_session(cli->client, info.id);
    if (cli_interrupted())
        fprintf(stderr, "lugre simulate: session %u destroyed\n", (unsigned)info.id);
    return rc;
}
