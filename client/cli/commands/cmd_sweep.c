/* cmd_sweep.c: `lugre sweep`: a parameter study over the cartesian product of --vary grids,
 * one lockstep session per point, one metrics row per point (CSV or JSON lines), progress on
 * stderr. Points are numbered in a fixed order (the last --vary varies fastest); shard i of n
 * (from --shard or an engine's variables: shard_env.h) runs the points whose index % n == i, so
 * the shards' rows together are the whole sweep. --out-dir writes the shard's file atomically
 * (sweep_files.h); --gather joins such files (cmd_sweep_gather.c). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "clock.h"
#include "suggest.h"
#include "shard_env.h"
#include "sweep_files.h"

#define S_MAX_VARY   16
#define S_MAX_POINTS 1000000000ull

typedef struct s_vary {
    char name[64];
    double start, stop;
    uint64_t count;
} s_vary;

typedef struct s_sweep {
    const char *preset;
    opt_list *set;
    lugre_solver_opts solver;
    double until;
    s_vary vary[S_MAX_VARY];
    size_t n_vary;
    uint64_t points;
    uint64_t shard, shards;
    int json;
    int quiet;
    FILE *out; /* stdout, or the shard file being written */
    /* progress */
    uint64_t mine, done, failed;
    double t0, last_print;
} s_sweep;

static int s_parse_vary(const char *arg, s_vary *v, char *err, size_t errlen)
{
    const char *eq = strchr(arg, '=');
    if (!eq || eq == arg || (size_t)(eq - arg) >= sizeof v->name) {
        snprintf(err, errlen, "--vary '%s': expected name=start:stop:count", arg);
        return -1;
    }
    memcpy(v->name, arg, (size_t)(eq - arg));
    v->name[eq - arg] = '\0';
    const lugre_field *f = lugre_field_find(v->name);
    if (!f) {
        suggest_param_unknown("--vary", arg, err, errlen);
        return -1;
    }
    if (f->is_law) {
        snprintf(err, errlen, "--vary: %s is not numeric; run one sweep per law", v->name);
        return -1;
    }
    char buf[256];
    snprintf(buf, sizeof buf, "%s", eq + 1);
    char *a = buf;
    char *b = strchr(a, ':');
    char *c = b ? strchr(b + 1, ':') : NULL;
    if (!b || !c || strchr(c + 1, ':')) {
        snprintf(err, errlen, "--vary '%s': expected name=start:stop:count", arg);
        return -1;
    }
    *b++ = '\0';
    *c++ = '\0';
    if (opt_parse_double(a, &v->start) != 0 || opt_parse_double(b, &v->stop) != 0) {
        snprintf(err, errlen, "--vary '%s': start and stop must be finite numbers", arg);
        return -1;
    }
    if (opt_parse_u64(c, &v->count) != 0 || v->count == 0 || v->count > 10000000) {
        snprintf(err, errlen, "--vary '%s': count must be 1..10000000", arg);
        return -1;
    }
    /* Both ends must be in the parameter's range. */
    lugre_model m;
    lugre_model_default(&m);
    char as[128];
    snprintf(as, sizeof as, "%s=%s", v->name, NUM_STR(v->start));
    if (lugre_model_set(&m, as, err, errlen) != LUGRE_OK)
        return -1;
    snprintf(as, sizeof as, "%s=%s", v->name, NUM_STR(v->stop));
    if (lugre_model_set(&m, as, err, errlen) != LUGRE_OK)
        return -1;
    return 0;
}

static const char *s_getenv(void *arg, const char *name)
{
    (void)arg;
    return getenv(name);
}

/* The identity line of a shard file (sweep_files.h): everything that decides the rows, the
 * solver options among them (those left to the daemon's defaults are left out). */
static void s_identity(FILE *f, const s_sweep *w)
{
    fprintf(f, SWEEP_ID_PREFIX "shard=%llu/%llu points=%llu grid=lugre %s --preset ",
            (unsigned long long)w->shard, (unsigned long long)w->shards,
            (unsigned long long)w->points, LUGRE_VERSION);
    for (const char *p = w->preset; *p; p++)
        fputc(*p == '\n' || *p == '\r' ? ' ' : *p, f);
    for (size_t i = 0; i < w->set->n; i++) {
        fputs(" --set ", f);
        for (const char *p = w->set->v[i]; *p; p++)
            fputc(*p == '\n' || *p == '\r' ? ' ' : *p, f);
    }
    for (size_t k = 0; k < w->n_vary; k++)
        fprintf(f, " --vary %s=%s:%s:%llu", w->vary[k].name, NUM_STR(w->vary[k].start),
                NUM_STR(w->vary[k].stop), (unsigned long long)w->vary[k].count);
    fprintf(f, " --until %s", NUM_STR(w->until));
    const lugre_solver_opts *o = &w->solver;
    if (o->dt > 0)
        fprintf(f, " --dt %s", NUM_STR(o->dt));
    if (o->method != LUGRE_METHOD_BDF)
        fprintf(f, " --method %s", lugre_method_name(o->method));
    const struct {
        const char *flag;
        double v;
    } num[] = {{"rtol", o->rtol},
               {"atol", o->atol},
               {"max-step", o->max_step},
               {"fixed-step", o->fixed_step},
               {"max-internal-steps", (double)o->max_internal_steps}};
    for (size_t i = 0; i < sizeof num / sizeof num[0]; i++)
        if (num[i].v > 0)
            fprintf(f, " --%s %s", num[i].flag, NUM_STR(num[i].v));
    fputc('\n', f);
}

/* `lugre sweep --gather D ...` is `lugre sweep-gather D ...`. -1 when argv has no --gather. */
static int s_gather_alias(lugri_cli *cli, int argc, char **argv)
{
    int at = -1;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--") == 0)
            break;
        if (strcmp(argv[i], "--gather") == 0 || strncmp(argv[i], "--gather=", 9) == 0) {
            at = i;
            break;
        }
    }
    if (at < 0)
        return -1;
    char **v = calloc((size_t)argc + 2, sizeof *v);
    if (!v) {
        fprintf(stderr, "lugre sweep: out of memory\n");
        return CLI_EXIT_FAIL;
    }
    int n = 0;
    static char name[] = "sweep-gather";
    v[n++] = name;
    char *dir = NULL;
    for (int i = 1; i < argc; i++) {
        if (i == at) {
            if (argv[i][8] == '=')
                dir = argv[i] + 9;
            else if (i + 1 < argc)
                dir = argv[++i];
            continue;
        }
        v[n++] = argv[i];
    }
    if (!dir) {
        free(v);
        fprintf(stderr, "lugre sweep: --gather needs a value (see 'lugre sweep --help')\n");
        return CLI_EXIT_USAGE;
    }
    v[n++] = dir;
    int rc = cmd_sweep_gather(cli, n, v);
    free(v);
    return rc;
}

static double s_grid(const s_vary *v, uint64_t j)
{
    if (v->count == 1)
        return v->start;
    if (j == v->count - 1)
        return v->stop;
    return v->start + (v->stop - v->start) * ((double)j / (double)(v->count - 1));
}

/* The values of point `index`; the last --vary varies fastest. */
static void s_point(const s_sweep *w, uint64_t index, double *values)
{
    for (size_t k = w->n_vary; k-- > 0;) {
        values[k] = s_grid(&w->vary[k], index % w->vary[k].count);
        index /= w->vary[k].count;
    }
}

static void s_csv_text(FILE *f, const char *s)
{
    if (!strpbrk(s, ",\"\n\r")) {
        fputs(s, f);
        return;
    }
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"')
            fputc('"', f);
        fputc(*s == '\n' || *s == '\r' ? ' ' : *s, f);
    }
    fputc('"', f);
}

static void s_header(const s_sweep *w)
{
    if (w->json)
        return;
    fprintf(w->out, "index");
    for (size_t k = 0; k < w->n_vary; k++)
        fprintf(w->out, ",%s", w->vary[k].name);
    for (int i = 0; i < CLI_N_METRICS; i++)
        fprintf(w->out, ",%s", cli_metric_names()[i]);
    fprintf(w->out, ",error\n");
}

/* One point's JSON line: index, the varied values, the metrics (null when it failed), error. */
static void s_row_json(FILE *f, const s_sweep *w, uint64_t index, const double *values,
                       const lugre_metrics *m, const char *error)
{
    jw j;
    jw_init(&j, f);
    jw_obj(&j, NULL);
    jw_u64(&j, "index", index);
    for (size_t k = 0; k < w->n_vary; k++)
        jw_num(&j, w->vary[k].name, values[k]);
    if (m)
        cli_jw_metrics(&j, m);
    else
        for (int i = 0; i < CLI_N_METRICS; i++)
            jw_null(&j, cli_metric_names()[i]);
    jw_str(&j, "error", error);
    jw_end(&j, '}');
}

static void s_row_csv(FILE *f, const s_sweep *w, uint64_t index, const double *values,
                      const lugre_metrics *m, const char *error)
{
    fprintf(f, "%llu", (unsigned long long)index);
    for (size_t k = 0; k < w->n_vary; k++) {
        fputc(',', f);
        trace_csv_num(f, values[k]);
    }
    double v[CLI_N_METRICS];
    if (m)
        cli_metric_values(m, v);
    for (int i = 0; i < CLI_N_METRICS; i++) {
        fputc(',', f);
        if (m && i == 0)
            fprintf(f, "%llu", (unsigned long long)m->cycles);
        else if (m)
            trace_csv_num(f, v[i]);
    }
    fputc(',', f);
    if (error)
        s_csv_text(f, error);
    fputc('\n', f);
}

static void s_row(const s_sweep *w, uint64_t index, const double *values, const lugre_metrics *m,
                  const char *error)
{
    if (w->json)
        s_row_json(w->out, w, index, values, m, error);
    else
        s_row_csv(w->out, w, index, values, m, error);
    if (w->out == stdout)
        fflush(w->out);
}

static void s_progress(s_sweep *w, int final)
{
    if (w->quiet)
        return;
    double now = lugri_mono_s();
    if (!final && now - w->last_print < 1.0)
        return;
    w->last_print = now;
    double el = now - w->t0;
    fprintf(stderr, "lugre sweep: %llu/%llu points (%.0f%%), %.1f s", (unsigned long long)w->done,
            (unsigned long long)w->mine,
            w->mine ? 100.0 * (double)w->done / (double)w->mine : 100.0, el);
    if (!final && w->done > 0)
        fprintf(stderr, ", about %.1f s left", el / (double)w->done * (double)(w->mine - w->done));
    if (w->failed)
        fprintf(stderr, ", %llu failed", (unsigned long long)w->failed);
    fputc('\n', stderr);
}

/* Errors that belong to one point (the row says why) rather than to the whole sweep. */
static int s_point_error(int rc)
{
    return rc == LUGRE_EINVAL || rc == LUGRE_ENOTFOUND || rc == LUGRE_ESOLVER ||
           rc == LUGRE_EUNSTABLE || rc == LUGRE_ESTATE;
}

/* The point's session: created with the point's assignments, advanced to --until, destroyed.
 * LUGRE_OK with the last step in a, else the error of the request named in *what. */
static int s_point_session(lugri_cli *cli, const s_sweep *w, uint64_t index, const char **set,
                           size_t n, cli_advance *a, const char **what)
{
    memset(a, 0, sizeof *a);
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.preset = w->preset;
    co.set = set;
    co.n_set = n;
    co.solver = w->solver;
    char label[48];
    snprintf(label, sizeof label, "lugre sweep %llu", (unsigned long long)index);
    co.label = label;
    lugre_session_info info;
    *what = "create";
    int rc = lugre_client_create(cli->client, &co, &info);
    if (rc != LUGRE_OK)
        return rc;
    a->id = info.id;
    a->step0 = info.step_index;
    a->steps = cli_steps_to(w->until, w->solver.dt > 0 ? w->solver.dt : info.dt);
    if (a->steps == 0) {
        rc = LUGRE_EPROTO;
        *what = "create (the server reported no dt)";
    } else {
        rc = cli_advance_run(cli, a);
        *what = a->what ? a->what : "step";
    }
    if (lugre_client_down_ms(cli->client) == 0) /* a daemon that is gone keeps nothing */
        lugre_client_destroy_session(cli->client, info.id);
    return rc;
}

/* Runs one point. Returns CLI_EXIT_OK (row written, possibly with an error) or FAIL. */
static int s_run_point(lugri_cli *cli, s_sweep *w, uint64_t index)
{
    double values[S_MAX_VARY];
    s_point(w, index, values);
    char assign[S_MAX_VARY][96];
    size_t n = w->set->n + w->n_vary;
    const char **v = malloc(n * sizeof *v);
    if (!v) {
        fprintf(stderr, "lugre sweep: out of memory\n");
        return CLI_EXIT_FAIL;
    }
    for (size_t i = 0; i < w->set->n; i++)
        v[i] = w->set->v[i];
    for (size_t k = 0; k < w->n_vary; k++) {
        snprintf(assign[k], sizeof assign[k], "%s=%s", w->vary[k].name, NUM_STR(values[k]));
        v[w->set->n + k] = assign[k];
    }
    opt_list all = {v, n, n};
    char err[512];
    if (opt_model_check(w->preset, &all, NULL, err, sizeof err) != LUGRE_OK) {
        free(v);
        w->failed++;
        s_row(w, index, values, NULL, err);
        return CLI_EXIT_OK;
    }
    const char *what = "create";
    cli_advance a;
    int rc = s_point_session(cli, w, index, v, n, &a, &what);
    free(v);
    if (a.interrupted)
        return cli_interrupt_exit(); /* its session destroyed, no row for it */
    if (rc == LUGRE_OK) {
        s_row(w, index, values, &a.last.metrics, NULL);
        return CLI_EXIT_OK;
    }
    if (!s_point_error(rc))
        return cli_fail(cli, "sweep", what, rc);
    const lugre_client_error *e = lugre_client_last_error(cli->client);
    snprintf(err, sizeof err, "%s: %s", what, *e->message ? e->message : lugre_strerror(rc));
    w->failed++;
    s_row(w, index, values, NULL, err);
    return CLI_EXIT_OK;
}

/* The command line as the option table fills it, kept apart from the sweep it describes. */
typedef struct s_args {
    opt_list set, vary;
    opt_solver sa;
    const char *preset, *shard, *out_dir, *gather;
    int json, csv, quiet;
    double until;
} s_args;

/* The --vary grids into w->vary and w->points: the first bad --vary is a usage error. */
static int s_parse_grid(const opt_spec *spec, const opt_list *vary, s_sweep *w, int rc)
{
    char err[512];
    w->points = 1;
    for (size_t k = 0; rc < 0 && k < vary->n; k++) {
        if (s_parse_vary(vary->v[k], &w->vary[k], err, sizeof err) != 0) {
            rc = opt_usage(spec, "%s", err);
            break;
        }
        for (size_t j = 0; j < k; j++)
            if (strcmp(w->vary[j].name, w->vary[k].name) == 0)
                rc = opt_usage(spec, "--vary %s given twice", w->vary[k].name);
        if (w->points > S_MAX_POINTS / w->vary[k].count)
            rc = opt_usage(spec, "more than %llu points", S_MAX_POINTS);
        w->points *= w->vary[k].count;
        w->n_vary = k + 1;
    }
    return rc;
}

/* Every check before connecting, in the order their usage lines are given; -1 to go on. */
static int s_check_args(const opt_spec *spec, s_args *a, s_sweep *w, shard_choice *sc, int rc)
{
    char err[512];
    if (rc < 0 && !a->preset)
        rc = opt_usage(spec, "--preset NAME is required (see 'lugre params')");
    if (rc < 0 && a->vary.n == 0)
        rc = opt_usage(spec, "at least one --vary NAME=START:STOP:COUNT is required");
    if (rc < 0 && a->vary.n > S_MAX_VARY)
        rc = opt_usage(spec, "at most %d --vary", S_MAX_VARY);
    if (rc < 0 && a->json && a->csv)
        rc = opt_usage(spec, "give --json or --csv, not both");
    if (rc < 0 && opt_model_check(a->preset, &a->set, NULL, err, sizeof err) != LUGRE_OK)
        rc = opt_usage(spec, "%s", err);
    opt_solver_to(&a->sa, &w->solver);
    rc = s_parse_grid(spec, &a->vary, w, rc);
    if (rc < 0 && a->out_dir && a->json)
        rc = opt_usage(spec, "--out-dir writes CSV: leave out --json");
    if (rc < 0 && shard_resolve(a->shard, s_getenv, NULL, sc, err, sizeof err) != 0)
        rc = opt_usage(spec, "%s", err);
    return rc;
}

/* The option table and --help of `lugre sweep`, then s_check_args(); -1 to go on. */
static int s_parse_args(s_args *a, s_sweep *w, shard_choice *sc, int argc, char **argv)
{
    opt_row opts[] = {
        OPT_MODEL_ROWS(&a->preset, &a->set, NULL),
        {ROW_LIST("vary", &a->vary, "NAME=START:STOP:COUNT",
                  "COUNT evenly spaced values from START to STOP; several --vary make a grid")},
        {ROW_DBL("until", &a->until, "T", "simulated time of each run [s]"), ROW_POSITIVE,
         ROW_REQUIRED},
        OPT_SOLVER_ROWS(&a->sa, OPT_SOLVER_DT_DEFAULT),
        {ROW_FLAG("json", &a->json, "one JSON object per point (JSON lines)")},
        {ROW_FLAG("csv", &a->csv, "CSV with a header line (the default)")},
        {ROW_STR("shard", &a->shard, "I/N",
                 "run only the points with index % N == I; without it the shard comes from "
                 "LUGRE_SHARD=I/N, JOB_COMPLETION_INDEX + LUGRE_SHARD_COUNT (Kubernetes), "
                 "SLURM_ARRAY_TASK_ID (Slurm: (ID - MIN) / STEP of SLURM_ARRAY_TASK_COUNT, or ID "
                 "of LUGRE_SHARD_COUNT when that is set), AWS_BATCH_JOB_ARRAY_INDEX + "
                 "AWS_BATCH_JOB_ARRAY_SIZE, in this order; with none of them, the whole sweep")},
        {ROW_STR("out-dir", &a->out_dir, "D",
                 "write the CSV to D/shard-IIII-of-NNNN.csv atomically (a first '# lugre-sweep' "
                 "line names the shard and the grid), so a retried shard rewrites its own file")},
        {ROW_STR("gather", &a->gather, "D",
                 "join the shard files of D instead of sweeping: 'lugre sweep-gather D'")},
        {ROW_FLAG("quiet", &a->quiet, "no progress on stderr")},
        OPT_ROW_END};
    opt_spec spec = CLI_SPEC(
        "lugre sweep", "",
        "A parameter study: runs the preset at every point of the grid of --vary values to "
        "--until and prints one row of cycle metrics per point: index, the varied values, "
        "cycles, period, first_breakaway, stick_time, slip_time, peak_velocity, mean_velocity, "
        "displacement_per_cycle, max_friction, max_elongation, error. The index numbers the "
        "points with the last --vary varying fastest."
        " Without --server (or LUGRE_SERVER) it runs on an embedded in-process server.",
        0, 0);
    char *pos[CLI_MAXPOS];
    int npos;
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    return s_check_args(&spec, a, w, sc, rc);
}

/* --out-dir: creates D and opens the shard's temporary file there; -1 to go on, else FAIL. */
static int s_open_out_dir(const char *out_dir, const shard_choice *sc, sweep_atomic *file,
                          char *path, size_t pathlen)
{
    char err[512];
    char name[96];
    sweep_file_name(name, sizeof name, sc->index, sc->count);
    snprintf(path, pathlen, "%s/%s", out_dir, name);
    if (sweep_mkdirs(out_dir, err, sizeof err) != 0 ||
        sweep_atomic_open(file, path, err, sizeof err) != 0) {
        fprintf(stderr, "lugre sweep: --out-dir: %s\n", err);
        return CLI_EXIT_FAIL;
    }
    return -1;
}

/* Fills the sweep from the arguments and the shard, and says on stderr which part it runs. */
static void s_start(s_sweep *w, s_args *a, const shard_choice *sc, FILE *out)
{
    w->preset = a->preset;
    w->set = &a->set;
    w->until = a->until;
    w->json = a->json;
    w->quiet = a->quiet;
    w->shard = sc->index;
    w->shards = sc->count;
    w->out = out;
    w->mine = w->points / w->shards + (w->shard < w->points % w->shards ? 1 : 0);
    w->t0 = w->last_print = lugri_mono_s();
    /* The shard and its source: always when an engine's variable chose it (a log line that
     * says which part of the study this task ran), else unless --quiet. */
    if (!a->quiet || sc->from_env)
        fprintf(stderr, "lugre sweep: %llu of %llu points (shard %llu/%llu, from %s)\n",
                (unsigned long long)w->mine, (unsigned long long)w->points,
                (unsigned long long)w->shard, (unsigned long long)w->shards, sc->source);
}

/* The shard's points in index order, with progress; stops at the first whole-sweep failure. */
static int s_run_points(lugri_cli *cli, s_sweep *w)
{
    int rc = CLI_EXIT_OK;
    for (uint64_t i = w->shard; i < w->points; i += w->shards) {
        rc = cli_interrupted() ? cli_interrupt_exit() : s_run_point(cli, w, i);
        if (rc != CLI_EXIT_OK)
            break;
        w->done++;
        s_progress(w, 0);
    }
    s_progress(w, 1);
    if (cli_interrupted())
        fprintf(stderr,
                "lugre sweep: interrupted after %llu of %llu points: their rows are written, "
                "the sessions destroyed%s\n",
                (unsigned long long)w->done, (unsigned long long)w->mine,
                w->out != stdout ? ", the shard file not (a rerun writes it whole)" : "");
    return rc;
}

/* --out-dir: only a shard that ran every point gets its final name (a retry rewrites it). */
static int s_commit_out_dir(sweep_atomic *file, const char *path, const s_sweep *w, int rc)
{
    char err[512];
    /* Rows with a point's own error are part of the result (the same on every retry). */
    if (rc == CLI_EXIT_OK && sweep_atomic_commit(file, err, sizeof err) != 0) {
        fprintf(stderr, "lugre sweep: --out-dir: %s\n", err);
        rc = CLI_EXIT_FAIL;
    } else if (rc == CLI_EXIT_OK && !w->quiet) {
        fprintf(stderr, "lugre sweep: wrote %s (%llu rows)\n", path, (unsigned long long)w->done);
    }
    sweep_atomic_abort(file);
    return rc;
}

int cmd_sweep(lugri_cli *cli, int argc, char **argv)
{
    int grc = s_gather_alias(cli, argc, argv);
    if (grc >= 0)
        return grc;
    s_sweep w;
    memset(&w, 0, sizeof w);
    s_args a;
    memset(&a, 0, sizeof a);
    shard_choice sc;
    int rc = s_parse_args(&a, &w, &sc, argc, argv);
    sweep_atomic file = {0};
    char path[4096];
    if (rc < 0 && a.out_dir)
        rc = s_open_out_dir(a.out_dir, &sc, &file, path, sizeof path);
    if (rc >= 0 || (rc = cli_connect(cli, "sweep")) != CLI_EXIT_OK) {
        sweep_atomic_abort(&file);
        opt_list_free(&a.set);
        opt_list_free(&a.vary);
        return rc;
    }
    s_start(&w, &a, &sc, a.out_dir ? file.f : stdout);
    if (a.out_dir)
        s_identity(w.out, &w);
    s_header(&w);
    cli_interrupt_on(); /* Ctrl-C: the point's session destroyed, the rows so far kept */
    rc = s_run_points(cli, &w);
    if (a.out_dir)
        rc = s_commit_out_dir(&file, path, &w, rc);
    opt_list_free(&a.set);
    opt_list_free(&a.vary);
    if (rc == CLI_EXIT_OK && w.failed)
        rc = CLI_EXIT_FAIL;
    return rc;
}
