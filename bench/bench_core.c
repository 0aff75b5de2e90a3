/* bench_core.c: the core benchmark of lugred. In one invocation it simulates the paper's
 * Figure 4 case (preset paper-fig4) with
 *   project      lugre_sim_step() at the requested tolerance, one call per dt;
 *   cvode_floor  a minimal CVODE program written directly against SUNDIALS, same settings
 *                (cvode_floor.c): the floor of what the project can cost;
 *   reference    the CVODE floor at a tight tolerance, for accuracy (cross-checked against
 *                the project at the same tight tolerance);
 *   scipy_lsoda, scipy_radau   scipy.integrate.solve_ivp (scipy_baseline.py, run as a
 *                subprocess of /usr/bin/python3) at the same tolerances;
 * and prints one JSON line per contestant plus one summary line with the CPU-time ratios
 * against the baselines measured in this same run. Nothing here asserts a timing.
 */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cvode_floor.h"
#include "lugre/sim.h"
#include "opt.h"

#ifndef BENCH_SOURCE_DIR
#define BENCH_SOURCE_DIR "."
#endif

#define MAX_REPEAT 51
#define SLIP_CAP   65536
#define MAX_SWEEP  8

/* ---- settings ------------------------------------------------------------------------------- */

typedef struct cfg {
    double t_end, dt, rtol, atol;
    double ref_rtol, ref_atol;
    double sample_every;
    double scipy_t_end; /* 0: t_end */
    int repeat;
    int scipy_repeat;
    int json_only;
    int quick;
    int no_scipy;
    int no_ref_check;
    int no_sweep;
    const char *only; /* "project" or "floor": time just that one (for perf / callgrind) */
    const char *python;
    const char *script;
} cfg;

static const char *const s_only[] = {"project", "floor", NULL};

/* The command line: -1 to go on, else the exit status (0 after --help, 2 after an error). */
static int parse_args(int argc, char **argv, cfg *c)
{
    int only = -1;
    opt_row rows[] = {
        {ROW_FLAG("quick", &c->quick, "short smoke run: t_end 20 s, 3 repetitions")},
        {ROW_INT("repeat", &c->repeat, "N",
                 "timed repetitions of project and floor, interleaved; the median is reported"),
         ROW_DEF("5"), ROW_FLAGS(OPT_BOUNDED | OPT_SHOW_DEF), .min = 1, .max = MAX_REPEAT},
        {ROW_FLAG("json-only", &c->json_only,
                  "print only the JSON lines (no '# ' commentary, no progress)")},
        {ROW_DBL("t-end", &c->t_end, "T", "simulated span [s]"), ROW_DEF("1000"),
         ROW_FLAGS(OPT_BOUNDED | OPT_MIN_OPEN | OPT_SHOW_DEF), .max = 1e6},
        {ROW_DBL("dt", &c->dt, "DT", "communication step / output interval [s]"), ROW_DEF("0.01"),
         ROW_FLAGS(OPT_BOUNDED | OPT_MIN_OPEN | OPT_SHOW_DEF), .max = 1e3},
        {ROW_DBL("rtol", &c->rtol, "R", "relative tolerance of every contestant"), ROW_DEF("1e-6"),
         ROW_FLAGS(OPT_BOUNDED | OPT_MAX_OPEN | OPT_SHOW_DEF), .min = 1e-14, .max = 1},
        {ROW_DBL("atol", &c->atol, "A",
                 "absolute tolerance of every contestant (lugre_solver_opts_default's)"),
         ROW_DEF("1e-10"), ROW_FLAGS(OPT_BOUNDED | OPT_MIN_OPEN | OPT_SHOW_DEF), .max = 1},
        {ROW_DBL("ref-rtol", &c->ref_rtol, "R", "reference relative tolerance"), ROW_DEF("1e-11"),
         ROW_FLAGS(OPT_BOUNDED | OPT_MAX_OPEN | OPT_SHOW_DEF), .min = 1e-14, .max = 1},
        {ROW_DBL("ref-atol", &c->ref_atol, "A", "reference absolute tolerance"), ROW_DEF("1e-14"),
         ROW_FLAGS(OPT_BOUNDED | OPT_MIN_OPEN | OPT_SHOW_DEF), .max = 1},
        {ROW_DBL("sample-every", &c->sample_every, "S", "accuracy sample interval [s]"),
         ROW_DEF("1"), ROW_FLAGS(OPT_BOUNDED | OPT_MIN_OPEN | OPT_SHOW_DEF), .max = HUGE_VAL},
        {ROW_FLAG("no-ref-check", &c->no_ref_check,
                  "skip the project at the reference tolerance (cross-check)")},
        {ROW_FLAG("no-sweep", &c->no_sweep,
                  "skip the project at rtol/10 .. rtol/1e4, atol scaled alike (one run each), "
                  "used to compare with scipy at equal accuracy")},
        {ROW_DBL("scipy-t-end", &c->scipy_t_end, "T",
                 "scipy's span [s] (default: t_end); CPU is compared per simulated second"),
         ROW_FLAGS(OPT_BOUNDED | OPT_MIN_OPEN), .max = 1e6},
        {ROW_INT("scipy-repeat", &c->scipy_repeat, "N",
                 "runs of each scipy method, median reported"),
         ROW_DEF("1"), ROW_FLAGS(OPT_BOUNDED | OPT_SHOW_DEF), .min = 1, .max = MAX_REPEAT},
        {ROW_FLAG("no-scipy", &c->no_scipy, "skip the scipy baselines")},
        {ROW_ENUM("only", &only, s_only, "WHO",
                  "run only 'project' or 'floor' (--repeat times, after one warm-up), print its "
                  "line and stop: for perf stat / callgrind")},
        {ROW_STR("python", &c->python, "PATH", "interpreter with scipy"),
         ROW_DEF("/usr/bin/python3"), ROW_FLAGS(OPT_SHOW_DEF)},
        {ROW_STR("scipy-script", &c->script, "P",
                 "scipy_baseline.py (default: found next to this source tree)")},
        OPT_ROW_END};
    opt_spec spec = {
        .prog = "bench_core",
        .args = "",
        .summary = "Simulates the paper's Figure 4 stick-slip case (preset paper-fig4) with the "
                   "project (lugre_sim_step), a minimal CVODE program (the floor), a "
                   "tight-tolerance reference and scipy's solve_ivp (LSODA, Radau), all in this "
                   "one run, and prints one JSON line per contestant and a summary line with the "
                   "CPU-time ratios and accuracies.",
        .max_pos = 0};
    int rc = opt_parse_exit(&spec, rows, argc, argv);
    if (rc >= 0)
        return rc;
    /* --quick shortens what was not given explicitly */
    if (c->quick && !opt_given(rows, "t-end"))
        c->t_end = 20;
    if (c->quick && !opt_given(rows, "repeat"))
        c->repeat = 3;
    c->only = only >= 0 ? s_only[only] : NULL;
    return -1;
}

/* ---- records ----------------------------------------------------------------------------------
 */

typedef struct run_rec {
    double cpu[MAX_REPEAT];
    int nrep;
    long steps, rhs_evals, jac_evals, lin_setups, err_fails, conv_fails, root_evals;
    int work_varied; /* the counters differed between repetitions */
    double t_final, final[4];
    double span; /* simulated span [s] */
    /* samples every sample_every, from t = 0 */
    double *st, *sx, *sv;
    size_t ns, ns_cap;
    double *slip;
    size_t nslip, slip_cap;
    double period_metrics; /* the project's own lugre_metrics period (NAN otherwise) */
} run_rec;

static int rec_alloc(run_rec *r, size_t ns_cap)
{
    memset(r, 0, sizeof *r);
    r->ns_cap = ns_cap;
    r->slip_cap = SLIP_CAP;
    r->st = calloc(ns_cap, sizeof(double));
    r->sx = calloc(ns_cap, sizeof(double));
    r->sv = calloc(ns_cap, sizeof(double));
    r->slip = calloc(SLIP_CAP, sizeof(double));
    r->period_metrics = NAN;
    return (r->st && r->sx && r->sv && r->slip) ? 0 : -1;
}

static void rec_free(run_rec *r)
{
    free(r->st);
    free(r->sx);
    free(r->sv);
    free(r->slip);
    memset(r, 0, sizeof *r);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(const double *v, int n)
{
    double tmp[MAX_REPEAT];
    memcpy(tmp, v, sizeof(double) * (size_t)n);
    qsort(tmp, (size_t)n, sizeof(double), cmp_double);
    return n % 2 ? tmp[n / 2] : 0.5 * (tmp[n / 2 - 1] + tmp[n / 2]);
}

static double min_of(const double *v, int n)
{
    double m = v[0];
    for (int i = 1; i < n; i++)
        if (v[i] < m)
            m = v[i];
    return m;
}

static double max_of(const double *v, int n)
{
    double m = v[0];
    for (int i = 1; i < n; i++)
        if (v[i] > m)
            m = v[i];
    return m;
}

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Mean slip-to-slip interval over [0, span], leaving out the first interval (the first
 * breakaway is from rest, not on the limit cycle): (s[n-1] - s[1]) / (n - 2). */
static double period_over(const run_rec *r, double span, size_t *nslips)
{
    size_t n = 0;
    size_t lim = r->nslip < r->slip_cap ? r->nslip : r->slip_cap;
    while (n < lim && r->slip[n] <= span + 1e-9)
        n++;
    if (nslips)
        *nslips = n;
    return n >= 3 ? (r->slip[n - 1] - r->slip[1]) / (double)(n - 2) : NAN;
}

typedef struct accuracy {
    double span;
    size_t n;                    /* samples compared */
    double err_x, err_v;         /* max abs error over the samples in [0, span] */
    double err_x_end, err_v_end; /* at the last sample (t = span) */
    double t_worst_v;            /* where the v error peaks */
    double period, period_ref, err_period;
    size_t nslips, nslips_ref;
} accuracy;

static void accuracy_of(const run_rec *r, const run_rec *ref, double span, accuracy *a)
{
    memset(a, 0, sizeof *a);
    a->span = span;
    size_t n = r->ns < ref->ns ? r->ns : ref->ns;
    for (size_t i = 0; i < n; i++) {
        if (r->st[i] > span + 1e-9)
            break;
        if (fabs(r->st[i] - ref->st[i]) > 1e-9) { /* sample grids disagree: report it */
            a->err_x = a->err_v = NAN;
            a->n = 0;
            return;
        }
        double ex = fabs(r->sx[i] - ref->sx[i]), ev = fabs(r->sv[i] - ref->sv[i]);
        if (ex > a->err_x)
            a->err_x = ex;
        if (ev > a->err_v) {
            a->err_v = ev;
            a->t_worst_v = r->st[i];
        }
        a->err_x_end = ex;
        a->err_v_end = ev;
        a->n = i + 1;
    }
    a->period = period_over(r, span, &a->nslips);
    a->period_ref = period_over(ref, span, &a->nslips_ref);
    a->err_period = fabs(a->period - a->period_ref);
}

/* ---- contestants ------------------------------------------------------------------------------
 */

static long stride_of(const cfg *c)
{
    return lround(c->sample_every / c->dt) > 0 ? lround(c->sample_every / c->dt) : 1;
}

static long n_out_of(const cfg *c)
{
    return lround(c->t_end / c->dt);
}

/* The floor re-initialises CVODE on the project's schedule (LUGRE_RESTART_EVERY, the cost
 * of exact state: docs/state.md), except the "plain" floor, which never does. */
static long g_floor_restart_every = LUGRE_RESTART_EVERY;

static void floor_problem(const cfg *c, const lugre_model *m, double rtol, double atol, run_rec *r,
                          cvode_floor_problem *pb)
{
    memset(pb, 0, sizeof *pb);
    pb->restart_every = g_floor_restart_every;
    cvode_floor_params_fig4(&pb->p);
    pb->y0[0] = m->x0.x;
    pb->y0[1] = m->x0.l;
    pb->y0[2] = m->x0.v;
    pb->y0[3] = m->x0.z;
    pb->rtol = rtol;
    pb->atol = atol;
    pb->dt = c->dt;
    pb->n_out = n_out_of(c);
    pb->max_steps = 100000;
    pb->sample_stride = stride_of(c);
    pb->sample_t = r->st;
    pb->sample_x = r->sx;
    pb->sample_v = r->sv;
    pb->n_samples_max = r->ns_cap;
    pb->slip_t = r->slip;
    pb->n_slip_max = r->slip_cap;
}

static void set_work(run_rec *r, long steps, long rhs, long jac, long ls, long ef, long cf, long ge)
{
    if (r->nrep > 0 && (steps != r->steps || rhs != r->rhs_evals || ge != r->root_evals))
        r->work_varied = 1;
    r->steps = steps, r->rhs_evals = rhs, r->jac_evals = jac, r->lin_setups = ls;
    r->err_fails = ef, r->conv_fails = cf, r->root_evals = ge;
}

static int run_floor(const cfg *c, const lugre_model *m, double rtol, double atol, run_rec *r)
{
    cvode_floor_problem pb;
    cvode_floor_result res;
    floor_problem(c, m, rtol, atol, r, &pb);
    if (cvode_floor_run(&pb, &res) != 0) {
        fprintf(stderr, "cvode_floor: CVODE failed with flag %d\n", res.flag);
        return -1;
    }
    set_work(r, res.steps, res.rhs_evals, res.jac_evals, res.lin_setups, res.err_fails,
             res.conv_fails, res.root_evals);
    r->cpu[r->nrep++] = res.cpu_s;
    r->t_final = res.t;
    memcpy(r->final, res.y, sizeof r->final);
    r->ns = res.n_samples;
    r->nslip = res.n_slips;
    r->span = (double)pb.n_out * c->dt;
    return 0;
}

static int run_floor_plain(const cfg *c, const lugre_model *m, run_rec *r)
{
    g_floor_restart_every = 0;
    int rc = run_floor(c, m, c->rtol, c->atol, r);
    g_floor_restart_every = LUGRE_RESTART_EVERY;
    return rc;
}

/* The time a restore takes: lugre_sim_restore of a save taken `gap` (1 .. LUGRE_RESTART_EVERY)
 * steps after a restart point (so it re-integrates gap steps), median over `n` restores into a
 * new simulator. */
static int time_restore(const cfg *c, const lugre_model *m, uint64_t gap, int n, double *us_med,
                        double *us_new)
{
    lugre_step_out out;
    char err[256] = "";
    lugre_solver_opts o;
    lugre_solver_opts_default(&o);
    o.rtol = c->rtol, o.atol = c->atol, o.dt = c->dt;
    lugre_sim *s = NULL;
    if (lugre_sim_new(&s, m, &o, err, sizeof err) != LUGRE_OK)
        return -1;
    /* past the first slips, to a restart point of the schedule, then gap steps on */
    uint64_t to = 2 * LUGRE_RESTART_EVERY + gap;
    while (lugre_sim_step_index(s) < to)
        if (lugre_sim_step(s, &out, err, sizeof err) != LUGRE_OK)
            return -1;
    lugre_sim_saved sv;
    lugre_sim_save(s, &sv);
    lugre_sim_destroy(&s);
    if (sv.step_index - sv.restart_index != gap)
        return -1;
    double t_rest[MAX_REPEAT * 4], t_new[MAX_REPEAT * 4];
    if (n > MAX_REPEAT * 4)
        n = MAX_REPEAT * 4;
    for (int i = 0; i < n; i++) {
        double c0 = cpu_now();
        if (lugre_sim_new(&s, &sv.model, &sv.opts, err, sizeof err) != LUGRE_OK)
            return -1;
        double c1 = cpu_now();
        int rc = lugre_sim_restore(s, &sv, err, sizeof err);
        double c2 = cpu_now();
        int exact = lugre_sim_exact(s);
        lugre_sim_destroy(&s);
        if (rc != LUGRE_OK || !exact)
            return -1;
        t_new[i] = (c1 - c0) * 1e6;
        t_rest[i] = (c2 - c1) * 1e6;
    }
    *us_med = median(t_rest, n);
    *us_new = median(t_new, n);
    return 0;
}

static int run_project(const cfg *c, const lugre_model *m, double rtol, double atol, run_rec *r)
{
    static lugre_step_out out; /* ~1 kB: kept off the stack */
    char err[256] = "";
    lugre_solver_opts o;
    lugre_solver_opts_default(&o);
    o.method = LUGRE_METHOD_BDF;
    o.rtol = rtol;
    o.atol = atol;
    o.dt = c->dt;
    long n_out = n_out_of(c), stride = stride_of(c);
    size_t ns = 0, nslip = 0;

    double c0 = cpu_now();
    lugre_sim *s = NULL;
    if (lugre_sim_new(&s, m, &o, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "project: lugre_sim_new: %s\n", err);
        return -1;
    }
    if (ns < r->ns_cap) {
        r->st[ns] = 0.0, r->sx[ns] = m->x0.x, r->sv[ns] = m->x0.v;
        ns++;
    }
    unsigned dropped = 0;
    for (long k = 1; k <= n_out; k++) {
        if (lugre_sim_step(s, &out, err, sizeof err) != LUGRE_OK) {
            fprintf(stderr, "project: lugre_sim_step %ld: %s\n", k, err);
            lugre_sim_destroy(&s);
            return -1;
        }
        for (unsigned e = 0; e < out.n_events; e++)
            if (out.events[e].kind == LUGRE_EV_SLIP) {
                if (nslip < r->slip_cap)
                    r->slip[nslip] = out.events[e].t;
                nslip++;
            }
        dropped += out.events_dropped;
        if (k % stride == 0 && ns < r->ns_cap) {
            r->st[ns] = out.t, r->sx[ns] = out.s.x, r->sv[ns] = out.s.v;
            ns++;
        }
    }
    lugre_work w;
    lugre_metrics met;
    lugre_sim_work(s, &w);
    lugre_sim_metrics(s, &met);
    lugre_state fin;
    lugre_sim_state(s, &fin);
    double t_fin = lugre_sim_time(s);
    lugre_sim_destroy(&s);
    double cpu = cpu_now() - c0;

    if (dropped)
        fprintf(stderr, "project: %u events dropped (more than %d in one step)\n", dropped,
                LUGRE_STEP_EVENTS_MAX);
    set_work(r, w.steps, w.rhs_evals, w.jac_evals, w.lin_setups, w.err_fails, w.conv_fails,
             w.root_evals);
    r->cpu[r->nrep++] = cpu;
    r->t_final = t_fin;
    r->final[0] = fin.x, r->final[1] = fin.l, r->final[2] = fin.v, r->final[3] = fin.z;
    r->ns = ns;
    r->nslip = nslip;
    r->period_metrics = met.period;
    r->span = (double)n_out * c->dt;
    return 0;
}

/* ---- scipy subprocess -------------------------------------------------------------------------
 */

/* Pointer just past "key": in a flat JSON object, or NULL. */
static const char *json_find(const char *js, const char *key)
{
    char pat[80];
    snprintf(pat, sizeof pat, "\"%s\":", key);
    const char *p = strstr(js, pat);
    if (!p)
        return NULL;
    p += strlen(pat);
    while (*p == ' ')
        p++;
    return p;
}

static double json_num(const char *js, const char *key)
{
    const char *p = json_find(js, key);
    if (!p)
        return NAN;
    char *end = NULL;
    double v = strtod(p, &end);
    return end == p ? NAN : v;
}

static void json_str(const char *js, const char *key, char *buf, size_t len)
{
    buf[0] = '\0';
    const char *p = json_find(js, key);
    if (!p || *p != '"' || len == 0)
        return;
    p++;
    size_t n = 0;
    while (*p && *p != '"' && n + 1 < len) {
        if (*p == '\\' && p[1])
            p++;
        buf[n++] = *p++;
    }
    buf[n] = '\0';
}

/* Reads a flat array of numbers into out[0 .. cap); returns how many there were, -1 if the
 * key is missing. */
static long json_arr(const char *js, const char *key, double *out, size_t cap)
{
    const char *p = json_find(js, key);
    if (!p || *p != '[')
        return -1;
    p++;
    long n = 0;
    for (;;) {
        while (*p == ' ' || *p == ',')
            p++;
        if (*p == ']' || !*p)
            break;
        char *end = NULL;
        double v = strtod(p, &end);
        if (end == p)
            return -1;
        if ((size_t)n < cap)
            out[n] = v;
        n++;
        p = end;
    }
    return n;
}

typedef struct scipy_rec {
    run_rec r;
    char method[16], version[32], message[200];
    double wall[MAX_REPEAT];
    long nlu;
    int ok;
} scipy_rec;

static char *read_all(FILE *f)
{
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    if (!buf)
        return NULL;
    for (;;) {
        if (n + 4096 > cap) {
            char *nb = realloc(buf, cap * 2);
            if (!nb) {
                free(buf);
                return NULL;
            }
            buf = nb, cap *= 2;
        }
        size_t got = fread(buf + n, 1, cap - n - 1, f);
        if (got == 0)
            break;
        n += got;
    }
    buf[n] = '\0';
    return buf;
}

static int run_scipy(const cfg *c, const char *script, const char *method, double span,
                     scipy_rec *sr)
{
    char cmd[4096];
    /* one thread: process_time must not count idle BLAS workers */
    snprintf(cmd, sizeof cmd,
             "OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 '%s' '%s' --method %s "
             "--rtol %.17g --atol %.17g --t-end %.17g --sample-every %.17g",
             c->python, script, method, c->rtol, c->atol, span, c->sample_every);
    fflush(stdout);
    FILE *f = popen(cmd, "r");
    if (!f) {
        fprintf(stderr, "scipy: cannot run: %s\n", cmd);
        return -1;
    }
    char *txt = read_all(f);
    int st = pclose(f);
    if (!txt)
        return -1;
    const char *js = strrchr(txt, '{') ? strstr(txt, "{\"contestant\"") : NULL;
    if (!js) {
        fprintf(stderr, "scipy %s: no JSON on stdout (exit status %d): %s\n", method, st, cmd);
        free(txt);
        return -1;
    }
    run_rec *r = &sr->r;
    double cpu = json_num(js, "cpu_s");
    long steps = (long)json_num(js, "steps"), nfev = (long)json_num(js, "nfev");
    long njev = (long)json_num(js, "njev");
    sr->nlu = (long)json_num(js, "nlu");
    set_work(r, steps, nfev, njev, sr->nlu, 0, 0, 0);
    sr->wall[r->nrep] = json_num(js, "wall_s");
    r->cpu[r->nrep++] = cpu;
    json_str(js, "method", sr->method, sizeof sr->method);
    json_str(js, "scipy", sr->version, sizeof sr->version);
    json_str(js, "message", sr->message, sizeof sr->message);
    sr->ok = json_num(js, "status") == 0;
    r->span = json_num(js, "t_end");
    r->t_final = r->span;
    long nf = json_arr(js, "final", r->final, 4);
    long n1 = json_arr(js, "sample_t", r->st, r->ns_cap);
    long n2 = json_arr(js, "sample_x", r->sx, r->ns_cap);
    long n3 = json_arr(js, "sample_v", r->sv, r->ns_cap);
    long n4 = json_arr(js, "slip_t", r->slip, r->slip_cap);
    free(txt);
    if (nf != 4 || n1 < 0 || n1 != n2 || n1 != n3 || n4 < 0 || !isfinite(cpu)) {
        fprintf(stderr, "scipy %s: malformed JSON\n", method);
        return -1;
    }
    r->ns = (size_t)n1 < r->ns_cap ? (size_t)n1 : r->ns_cap;
    r->nslip = (size_t)n4;
    return 0;
}

static const char *find_script(const cfg *c, const char *argv0, char *buf, size_t len)
{
    if (c->script)
        return c->script;
    snprintf(buf, len, "%s/scipy_baseline.py", BENCH_SOURCE_DIR);
    if (access(buf, R_OK) == 0)
        return buf;
    /* build/<preset>/bench/bench_core -> ../../../bench/scipy_baseline.py */
    const char *slash = strrchr(argv0, '/');
    int dirlen = slash ? (int)(slash - argv0) : 1;
    snprintf(buf, len, "%.*s/../../../bench/scipy_baseline.py", dirlen, slash ? argv0 : ".");
    return buf;
}

/* ---- output -----------------------------------------------------------------------------------
 */

static void jnum(const char *key, double v, int comma)
{
    if (isfinite(v))
        printf("\"%s\":%.10g%s", key, v, comma ? "," : "");
    else
        printf("\"%s\":null%s", key, comma ? "," : "");
}

static void print_accuracy(const char *key, const accuracy *a, int comma)
{
    printf("\"%s\":{", key);
    jnum("span_s", a->span, 1);
    printf("\"samples\":%zu,", a->n);
    jnum("max_err_x", a->err_x, 1);
    jnum("max_err_v", a->err_v, 1);
    jnum("t_max_err_v", a->t_worst_v, 1);
    jnum("err_x_end", a->err_x_end, 1);
    jnum("err_v_end", a->err_v_end, 1);
    printf("\"slips\":%zu,\"slips_ref\":%zu,", a->nslips, a->nslips_ref);
    jnum("period", a->period, 1);
    jnum("period_ref", a->period_ref, 1);
    jnum("err_period", a->err_period, 0);
    printf("}%s", comma ? "," : "");
}

static void print_rec(const char *name, const char *what, const cfg *c, double rtol, double atol,
                      const run_rec *r, const accuracy *acc, const char *extra)
{
    double med = median(r->cpu, r->nrep);
    printf("{\"contestant\":\"%s\",\"what\":\"%s\",", name, what);
    jnum("t_end", r->span, 1);
    jnum("dt", c->dt, 1);
    jnum("rtol", rtol, 1);
    jnum("atol", atol, 1);
    printf("\"steps\":%ld,\"rhs_evals\":%ld,\"jac_evals\":%ld,\"lin_setups\":%ld,"
           "\"err_fails\":%ld,\"conv_fails\":%ld,\"root_evals\":%ld,\"work_varied\":%s,",
           r->steps, r->rhs_evals, r->jac_evals, r->lin_setups, r->err_fails, r->conv_fails,
           r->root_evals, r->work_varied ? "true" : "false");
    printf("\"repetitions\":%d,", r->nrep);
    jnum("cpu_s_median", med, 1);
    jnum("cpu_s_min", min_of(r->cpu, r->nrep), 1);
    printf("\"cpu_s_all\":[");
    for (int i = 0; i < r->nrep; i++)
        printf("%.6g%s", r->cpu[i], i + 1 < r->nrep ? "," : "");
    printf("],");
    jnum("cpu_us_per_sim_s", 1e6 * med / r->span, 1);
    jnum("cpu_ns_per_step", 1e9 * med / (double)r->steps, 1);
    printf("\"final\":{");
    jnum("t", r->t_final, 1);
    jnum("x", r->final[0], 1);
    jnum("l", r->final[1], 1);
    jnum("v", r->final[2], 1);
    jnum("z", r->final[3], 0);
    printf("},");
    size_t nsl;
    double per = period_over(r, r->span, &nsl);
    printf("\"slips\":%zu,", nsl);
    jnum("period", per, acc || extra ? 1 : 0);
    if (acc)
        print_accuracy("accuracy", acc, extra ? 1 : 0);
    if (extra)
        printf("%s", extra);
    printf("}\n");
}

/* ---- main -------------------------------------------------------------------------------------
 */

static int check_preset(const lugre_model *m)
{
    cvode_floor_params fp;
    cvode_floor_params_fig4(&fp);
    const lugre_params *p = &m->p;
    int same = p->law == LUGRE_LAW_LUGRE && p->m == fp.m && p->k == fp.k && m->in.vp == fp.vp &&
               m->in.u == fp.u && p->sigma0 == fp.sigma0 && p->sigma1 == fp.sigma1 &&
               p->sigma2 == fp.sigma2 && p->Fc == fp.Fc && p->Fs == fp.Fs && p->vs == fp.vs &&
               p->alpha == fp.alpha && p->vd == 0 && lugre_stick_threshold(p) == fp.vth &&
               m->x0.x == 0 && m->x0.l == 0 && m->x0.v == 0 && m->x0.z == 0;
    if (!same)
        fprintf(stderr, "preset paper-fig4 differs from the floor's parameters: fix one\n");
    return same ? 0 : -1;
}

/* ---- the run: every contestant measured, then reported ------------------------------------ */

/* What one invocation measures: the settings, the preset and every contestant's record. */
typedef struct bench {
    cfg c;
    FILE *info; /* progress lines (stderr), NULL with --json-only */
    lugre_model model;
    size_t ns_cap;
    run_rec proj, flr, plain, ref, pref, tight;
    scipy_rec sl, sr;
    int have_l, have_r;
    double rs_us, rs_new_us, rs0_us, rs0_new_us; /* restore timings */
    run_rec sweep[MAX_SWEEP];
    double sweep_rtol[MAX_SWEEP], sweep_atol[MAX_SWEEP];
    int nsweep;
    accuracy a_proj, a_flr, a_pref, a_sl, a_sr, a_proj_s, a_ref, a_sw[MAX_SWEEP];
} bench;

/* The ratios of the summary line and of the commentary. */
typedef struct ratios {
    double p_med, f_med, l_ratio, r_ratio;
    double pair[MAX_REPEAT];
    int npair;
    double overhead, ovh_med, ovh_min, ovh_plain, sched_cost, maxdiff;
    /* at equal accuracy with LSODA [0] and Radau [1] */
    double eq_rtol[2], eq_atol[2], eq_ratio[2], eq_interp[2];
    int eq_upper[2];
} ratios;

static void s_info(const bench *b, const char *fmt, ...)
{
    if (!b->info)
        return;
    va_list ap;
    va_start(ap, fmt);
    vfprintf(b->info, fmt, ap);
    va_end(ap);
    fflush(b->info);
}

/* The settings, the preset and the records: -1 to go on, else the exit status. */
static int s_setup(bench *b, int argc, char **argv)
{
    cfg *c = &b->c;
    int prc = parse_args(argc, argv, c);
    if (prc >= 0)
        return prc;
    if (c->scipy_t_end <= 0 || c->scipy_t_end > c->t_end)
        c->scipy_t_end = c->t_end;
    long stride = stride_of(c);
    if (fabs((double)stride * c->dt - c->sample_every) > 1e-9 * c->sample_every ||
        fabs((double)n_out_of(c) * c->dt - c->t_end) > 1e-9 * c->t_end) {
        fprintf(stderr, "t_end and sample_every must be multiples of dt\n");
        return 2;
    }
    b->info = c->json_only ? NULL : stderr;
    char err[256];
    if (lugre_model_preset(&b->model, "paper-fig4", err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "preset paper-fig4: %s\n", err);
        return 1;
    }
    if (check_preset(&b->model) != 0)
        return 1;
    b->ns_cap = (size_t)(n_out_of(c) / stride) + 2;
    size_t cap = b->ns_cap;
    if (rec_alloc(&b->proj, cap) || rec_alloc(&b->flr, cap) || rec_alloc(&b->plain, cap) ||
        rec_alloc(&b->ref, cap) || rec_alloc(&b->pref, cap) || rec_alloc(&b->tight, cap) ||
        rec_alloc(&b->sl.r, cap) || rec_alloc(&b->sr.r, cap)) {
        fprintf(stderr, "out of memory\n");
        return 1;
    }
    return -1;
}

/* Untimed: page faults, lazy symbol binding of the SUNDIALS and libm calls both share,
 * caches; otherwise whichever runs first pays for them. */
static int s_warm_up(const bench *b)
{
    cfg w = b->c;
    w.t_end = b->c.t_end < 10 ? b->c.t_end : 10;
    run_rec tmp;
    if (rec_alloc(&tmp, b->ns_cap) != 0)
        return 1;
    int rc = 0;
    if (!b->c.only || b->c.only[0] == 'p')
        rc = run_project(&w, &b->model, b->c.rtol, b->c.atol, &tmp);
    tmp.nrep = 0;
    if (rc == 0 && (!b->c.only || b->c.only[0] == 'f'))
        rc = run_floor(&w, &b->model, b->c.rtol, b->c.atol, &tmp);
    rec_free(&tmp);
    return rc != 0;
}

/* --only: one contestant, --repeat times, for perf stat / callgrind. */
static int s_run_only(bench *b)
{
    const cfg *c = &b->c;
    int is_p = c->only[0] == 'p';
    run_rec *r = is_p ? &b->proj : &b->flr;
    for (int rep = 0; rep < c->repeat; rep++)
        if ((is_p ? run_project(c, &b->model, c->rtol, c->atol, r)
                  : run_floor(c, &b->model, c->rtol, c->atol, r)) != 0)
            return 1;
    print_rec(is_p ? "project" : "cvode_floor", "--only: no reference, no accuracy", c, c->rtol,
              c->atol, r, NULL, NULL);
    return 0;
}

/* (a) + (b): project and floor, interleaved, alternating which goes first. */
static int s_measure_pairs(bench *b)
{
    const cfg *c = &b->c;
    s_info(b,
           "bench_core: paper-fig4, t_end %g s, dt %g s (%ld steps), rtol %g, atol %g, "
           "%d repetitions\n",
           c->t_end, c->dt, n_out_of(c), c->rtol, c->atol, c->repeat);
    for (int rep = 0; rep < c->repeat; rep++) {
        int fail;
        if (rep % 2 == 0)
            fail = run_project(c, &b->model, c->rtol, c->atol, &b->proj) ||
                   run_floor(c, &b->model, c->rtol, c->atol, &b->flr) ||
                   run_floor_plain(c, &b->model, &b->plain);
        else
            fail = run_floor_plain(c, &b->model, &b->plain) ||
                   run_floor(c, &b->model, c->rtol, c->atol, &b->flr) ||
                   run_project(c, &b->model, c->rtol, c->atol, &b->proj);
        if (fail)
            return 1;
        s_info(b, "  repetition %d: project %.4f s, floor %.4f s, plain floor %.4f s CPU\n",
               rep + 1, b->proj.cpu[b->proj.nrep - 1], b->flr.cpu[b->flr.nrep - 1],
               b->plain.cpu[b->plain.nrep - 1]);
    }
    return 0;
}

/* The time a restore takes: the longest re-integration (LUGRE_RESTART_EVERY steps, a save
 * just before a scheduled restart) and the shortest (1 step, just after one). */
static int s_measure_restore(bench *b)
{
    b->rs_us = b->rs_new_us = b->rs0_us = b->rs0_new_us = NAN;
    int n = 4 * b->c.repeat + 1;
    if (time_restore(&b->c, &b->model, LUGRE_RESTART_EVERY, n, &b->rs_us, &b->rs_new_us) ||
        time_restore(&b->c, &b->model, 1, n, &b->rs0_us, &b->rs0_new_us)) {
        fprintf(stderr, "restore timing failed (not exact?)\n");
        return 1;
    }
    return 0;
}

/* (c): the reference, and the project at the same tight tolerance as a cross-check. */
static int s_measure_reference(bench *b)
{
    const cfg *c = &b->c;
    s_info(b, "reference: cvode_floor at rtol %g atol %g\n", c->ref_rtol, c->ref_atol);
    if (run_floor(c, &b->model, c->ref_rtol, c->ref_atol, &b->ref) != 0)
        return 1;
    if (c->no_ref_check)
        return 0;
    s_info(b, "reference cross-check: project at rtol %g atol %g\n", c->ref_rtol, c->ref_atol);
    if (run_project(c, &b->model, c->ref_rtol, c->ref_atol, &b->pref) != 0)
        return 1;
    s_info(b, "reference error estimate: cvode_floor at rtol %g atol %g\n", c->ref_rtol / 10,
           c->ref_atol / 10);
    return run_floor(c, &b->model, c->ref_rtol / 10, c->ref_atol / 10, &b->tight) != 0;
}

/* The project at tighter tolerances, atol scaled with rtol (z is ~1e-3: a fixed atol would
 * cap its accuracy): what it costs to be as accurate as scipy. */
static int s_measure_sweep(bench *b)
{
    const cfg *c = &b->c;
    if (c->no_sweep)
        return 0;
    for (double rt = c->rtol / 10; b->nsweep < 4 && rt >= 10 * c->ref_rtol * 0.999; rt /= 10) {
        double at = c->atol * (rt / c->rtol);
        s_info(b, "sweep: project at rtol %g atol %g\n", rt, at);
        run_rec *r = &b->sweep[b->nsweep];
        if (rec_alloc(r, b->ns_cap) != 0)
            return 1;
        b->sweep_rtol[b->nsweep] = rt;
        b->sweep_atol[b->nsweep++] = at; /* counted now: freed with the others on failure */
        if (run_project(c, &b->model, rt, at, r) != 0)
            return 1;
    }
    return 0;
}

/* (d): scipy, when it is there. */
static void s_measure_scipy(bench *b, const char *argv0)
{
    const cfg *c = &b->c;
    char sbuf[4096];
    const char *script = find_script(c, argv0, sbuf, sizeof sbuf);
    if (c->no_scipy)
        return;
    for (int rep = 0; rep < c->scipy_repeat; rep++) {
        s_info(b, "scipy LSODA over %g s (%s)\n", c->scipy_t_end, script);
        b->have_l = run_scipy(c, script, "LSODA", c->scipy_t_end, &b->sl) == 0;
        s_info(b, "scipy Radau over %g s\n", c->scipy_t_end);
        b->have_r = run_scipy(c, script, "Radau", c->scipy_t_end, &b->sr) == 0;
        if (!b->have_l || !b->have_r)
            break;
    }
}

static void s_accuracies(bench *b)
{
    accuracy_of(&b->proj, &b->ref, b->proj.span, &b->a_proj);
    accuracy_of(&b->flr, &b->ref, b->flr.span, &b->a_flr);
    accuracy_of(&b->proj, &b->ref, b->c.scipy_t_end, &b->a_proj_s);
    if (!b->c.no_ref_check) {
        accuracy_of(&b->pref, &b->ref, b->pref.span, &b->a_pref);
        accuracy_of(&b->ref, &b->tight, b->ref.span, &b->a_ref); /* the reference's own error */
    }
    if (b->have_l)
        accuracy_of(&b->sl.r, &b->ref, b->sl.r.span, &b->a_sl);
    if (b->have_r)
        accuracy_of(&b->sr.r, &b->ref, b->sr.r.span, &b->a_sr);
    for (int i = 0; i < b->nsweep; i++) /* over scipy's span, for equal accuracy */
        accuracy_of(&b->sweep[i], &b->ref, b->c.scipy_t_end, &b->a_sw[i]);
}

/* One JSON line per contestant. */
static void s_print_records(const bench *b)
{
    const cfg *c = &b->c;
    char extra[512];
    snprintf(extra, sizeof extra, "\"period_lugre_metrics\":%.10g", b->proj.period_metrics);
    if (!isfinite(b->proj.period_metrics))
        snprintf(extra, sizeof extra, "\"period_lugre_metrics\":null");
    print_rec("project", "lugre_sim_new(preset paper-fig4, bdf) + lugre_sim_step per dt", c,
              c->rtol, c->atol, &b->proj, &b->a_proj, extra);
    snprintf(extra, sizeof extra, "\"restart_every\":%u", LUGRE_RESTART_EVERY);
    print_rec("cvode_floor", "minimal CVODE program (bench/cvode_floor.c), same settings", c,
              c->rtol, c->atol, &b->flr, &b->a_flr, extra);
    print_rec("cvode_floor_plain", "the floor without the restart schedule", c, c->rtol, c->atol,
              &b->plain, NULL, "\"restart_every\":0");
    printf("{\"contestant\":\"restore\",\"what\":\"lugre_sim_restore into a new simulator, "
           "median of %d\",",
           4 * c->repeat + 1);
    printf("\"replayed_steps\":%u,", LUGRE_RESTART_EVERY);
    jnum("restore_us", b->rs_us, 1);
    jnum("restore_one_step_us", b->rs0_us, 1);
    jnum("sim_new_us", b->rs_new_us, 0);
    printf("}\n");
    if (!c->no_ref_check) {
        snprintf(extra, sizeof extra,
                 "\"note\":\"accuracy here is the reference against cvode_floor at rtol %g "
                 "atol %g: an estimate of the reference's own error\"",
                 c->ref_rtol / 10, c->ref_atol / 10);
        print_rec("reference", "cvode_floor at the reference tolerance", c, c->ref_rtol,
                  c->ref_atol, &b->ref, &b->a_ref, extra);
        snprintf(extra, sizeof extra,
                 "\"note\":\"project at the reference tolerance; its accuracy is the "
                 "disagreement between two references\"");
        print_rec("reference_check", "project at the reference tolerance", c, c->ref_rtol,
                  c->ref_atol, &b->pref, &b->a_pref, extra);
    } else {
        print_rec("reference", "cvode_floor at the reference tolerance", c, c->ref_rtol,
                  c->ref_atol, &b->ref, NULL, NULL);
    }
    const scipy_rec *sp[2] = {&b->sl, &b->sr};
    const accuracy *as[2] = {&b->a_sl, &b->a_sr};
    const int have[2] = {b->have_l, b->have_r};
    static const char *const name[2] = {"scipy_lsoda", "scipy_radau"};
    static const char *const what[2] = {"scipy.integrate.solve_ivp LSODA, analytic jac, 3 events",
                                        "scipy.integrate.solve_ivp Radau, analytic jac, 3 events"};
    for (int m = 0; m < 2; m++) {
        if (!have[m])
            continue;
        snprintf(extra, sizeof extra, "\"nlu\":%ld,\"scipy\":\"%s\",\"message\":\"%s\"", sp[m]->nlu,
                 sp[m]->version, sp[m]->message);
        print_rec(name[m], what[m], c, c->rtol, c->atol, &sp[m]->r, as[m], extra);
    }
    for (int i = 0; i < b->nsweep; i++) {
        accuracy full;
        accuracy_of(&b->sweep[i], &b->ref, b->sweep[i].span, &full);
        print_rec("project_sweep", "project at a tighter rtol (one run), for equal accuracy", c,
                  b->sweep_rtol[i], b->sweep_atol[i], &b->sweep[i], &full, NULL);
    }
}

static void s_ratios(const bench *b, ratios *r)
{
    const run_rec *proj = &b->proj, *flr = &b->flr, *plain = &b->plain;
    r->maxdiff = 0; /* project vs floor, same settings */
    for (int i = 0; i < 4; i++)
        if (fabs(proj->final[i] - flr->final[i]) > r->maxdiff)
            r->maxdiff = fabs(proj->final[i] - flr->final[i]);
    r->p_med = median(proj->cpu, proj->nrep);
    r->f_med = median(flr->cpu, flr->nrep);
    double p_per_s = r->p_med / proj->span;
    r->l_ratio = b->have_l ? (median(b->sl.r.cpu, b->sl.r.nrep) / b->sl.r.span) / p_per_s : NAN;
    r->r_ratio = b->have_r ? (median(b->sr.r.cpu, b->sr.r.nrep) / b->sr.r.span) / p_per_s : NAN;
    /* The overhead is the median of the per-repetition ratios: the two runs of a pair are
     * adjacent in time and see the same machine load, so drifting load cancels in the ratio.
     * The ratio of the medians and of the minima (noise only ever adds time) are reported
     * beside it. */
    r->npair = proj->nrep < flr->nrep ? proj->nrep : flr->nrep;
    for (int i = 0; i < r->npair; i++)
        r->pair[i] = proj->cpu[i] / flr->cpu[i];
    r->overhead = median(r->pair, r->npair);
    r->ovh_med = r->p_med / r->f_med;
    r->ovh_min = min_of(proj->cpu, proj->nrep) / min_of(flr->cpu, flr->nrep);
    /* the same against the floor without the restart schedule: what exact state costs */
    double pair_plain[MAX_REPEAT], pair_sched[MAX_REPEAT];
    int nplain = proj->nrep < plain->nrep ? proj->nrep : plain->nrep;
    for (int i = 0; i < nplain; i++) {
        pair_plain[i] = proj->cpu[i] / plain->cpu[i];
        pair_sched[i] = flr->cpu[i] / plain->cpu[i];
    }
    r->ovh_plain = median(pair_plain, nplain);
    r->sched_cost = median(pair_sched, nplain);
}

/* The "equal_accuracy" object of the summary: for each scipy method, the loosest project rtol
 * (1e-6 or the sweep's) at least as accurate as the scipy run in both x and v over scipy's
 * span (conservative: that run is more accurate than scipy's), and the ratio interpolated
 * between the two bracketing runs. */
static void s_print_equal_accuracy(const bench *b, ratios *r)
{
    for (int m = 0; m < 2; m++) {
        r->eq_rtol[m] = r->eq_atol[m] = r->eq_ratio[m] = r->eq_interp[m] = NAN;
        r->eq_upper[m] = 0;
    }
    printf("\"equal_accuracy\":{");
    for (int m = 0; m < 2; m++) {
        int have = m == 0 ? b->have_l : b->have_r;
        const accuracy *as = m == 0 ? &b->a_sl : &b->a_sr;
        const scipy_rec *sp = m == 0 ? &b->sl : &b->sr;
        printf("\"%s\":", m == 0 ? "lsoda" : "radau");
        int pick = -2; /* -1: the main run */
        if (have) {
            if (b->a_proj_s.err_x <= as->err_x && b->a_proj_s.err_v <= as->err_v)
                pick = -1;
            for (int i = 0; pick == -2 && i < b->nsweep; i++)
                if (b->a_sw[i].err_x <= as->err_x && b->a_sw[i].err_v <= as->err_v)
                    pick = i;
        }
        /* not reached: the most accurate sweep run gives an upper bound of the ratio */
        int upper = 0;
        if (pick == -2 && have && b->nsweep > 0)
            pick = b->nsweep - 1, upper = 1;
        if (pick == -2) {
            printf("null%s", m == 0 ? "," : "");
            continue;
        }
        r->eq_upper[m] = upper;
        const run_rec *pr = pick == -1 ? &b->proj : &b->sweep[pick];
        const accuracy *ap = pick == -1 ? &b->a_proj_s : &b->a_sw[pick];
        double pc = median(pr->cpu, pr->nrep) / pr->span;
        double sc = median(sp->r.cpu, sp->r.nrep) / sp->r.span;
        r->eq_rtol[m] = pick == -1 ? b->c.rtol : b->sweep_rtol[pick];
        r->eq_atol[m] = pick == -1 ? b->c.atol : b->sweep_atol[pick];
        r->eq_ratio[m] = sc / pc;
        printf("{");
        jnum("project_rtol", r->eq_rtol[m], 1);
        jnum("project_atol", r->eq_atol[m], 1);
        jnum("project_max_err_x", ap->err_x, 1);
        jnum("project_max_err_v", ap->err_v, 1);
        jnum("scipy_max_err_x", as->err_x, 1);
        jnum("scipy_max_err_v", as->err_v, 1);
        jnum("project_cpu_us_per_sim_s", 1e6 * pc, 1);
        jnum("scipy_cpu_us_per_sim_s", 1e6 * sc, 1);
        printf("\"reached\":%s,", upper ? "false" : "true");
        jnum(upper ? "scipy_over_project_upper_bound" : "scipy_over_project", sc / pc, 1);
        /* between the grid points: log CPU interpolated in log q, q = max(err_x / scipy's,
         * err_v / scipy's), at q = 1 */
        double ip = NAN;
        for (int i = -1; !upper && i + 1 < b->nsweep; i++) {
            const accuracy *a0 = i < 0 ? &b->a_proj_s : &b->a_sw[i], *a1 = &b->a_sw[i + 1];
            const run_rec *r0 = i < 0 ? &b->proj : &b->sweep[i], *r1 = &b->sweep[i + 1];
            double q0 = fmax(a0->err_x / as->err_x, a0->err_v / as->err_v);
            double q1 = fmax(a1->err_x / as->err_x, a1->err_v / as->err_v);
            if (q0 > 1 && q1 <= 1 && q1 > 0) {
                double w = log(q0) / (log(q0) - log(q1));
                double l0 = log(median(r0->cpu, r0->nrep) / r0->span);
                double l1 = log(median(r1->cpu, r1->nrep) / r1->span);
                ip = sc / exp(l0 + w * (l1 - l0));
                break;
            }
        }
        if (pick == -1)
            ip = sc / pc;
        r->eq_interp[m] = ip;
        jnum("scipy_over_project_interpolated", ip, 0);
        printf("}%s", m == 0 ? "," : "");
    }
    printf("},");
}

/* The summary line: the ratios against the baselines of this run. */
static void s_print_summary(const bench *b, ratios *r)
{
    const cfg *c = &b->c;
    const run_rec *proj = &b->proj, *flr = &b->flr, *plain = &b->plain;
    printf("{\"summary\":true,\"case\":\"paper-fig4\",");
    jnum("t_end", c->t_end, 1);
    jnum("dt", c->dt, 1);
    jnum("rtol", c->rtol, 1);
    jnum("atol", c->atol, 1);
    printf("\"reference\":\"cvode_floor rtol %g atol %g\",", c->ref_rtol, c->ref_atol);
    printf("\"repetitions\":%d,", c->repeat);
    jnum("project_cpu_s", r->p_med, 1);
    jnum("floor_cpu_s", r->f_med, 1);
    jnum("project_over_floor", r->overhead, 1);
    jnum("project_over_floor_of_medians", r->ovh_med, 1);
    jnum("project_over_floor_of_minima", r->ovh_min, 1);
    jnum("project_over_floor_pair_min", min_of(r->pair, r->npair), 1);
    jnum("project_over_floor_pair_max", max_of(r->pair, r->npair), 1);
    printf("\"project_over_floor_target_max\":1.10,\"overhead_ok\":%s,",
           r->overhead <= 1.10 ? "true" : "false");
    printf("\"same_work_as_floor\":%s,", proj->steps == flr->steps &&
                                                 proj->rhs_evals == flr->rhs_evals &&
                                                 proj->root_evals == flr->root_evals
                                             ? "true"
                                             : "false");
    jnum("project_vs_floor_final_maxdiff", r->maxdiff, 1);
    printf("\"restart_every\":%u,", LUGRE_RESTART_EVERY);
    jnum("floor_plain_cpu_s", median(plain->cpu, plain->nrep), 1);
    jnum("project_over_floor_plain", r->ovh_plain, 1);
    jnum("floor_over_floor_plain", r->sched_cost, 1);
    printf("\"plain_floor_steps\":%ld,\"plain_floor_rhs_evals\":%ld,", plain->steps,
           plain->rhs_evals);
    jnum("restore_us", b->rs_us, 1);
    jnum("scipy_span_s", c->no_scipy ? NAN : c->scipy_t_end, 1);
    printf("\"scipy_compared\":\"%s\",", c->scipy_t_end < c->t_end
                                             ? "CPU per simulated second (scipy ran a shorter span)"
                                             : "CPU over the same span");
    jnum("lsoda_over_project", r->l_ratio, 1);
    jnum("radau_over_project", r->r_ratio, 1);
    printf("\"speedup_target_min\":100,\"lsoda_speedup_ok\":%s,\"radau_speedup_ok\":%s,",
           r->l_ratio >= 100 ? "true" : "false", r->r_ratio >= 100 ? "true" : "false");
    const accuracy *ps = &b->a_proj_s;
    printf("\"accuracy_over_scipy_span\":{");
    jnum("project_max_err_x", ps->err_x, 1);
    jnum("project_max_err_v", ps->err_v, 1);
    jnum("project_err_period", ps->err_period, 1);
    jnum("lsoda_max_err_x", b->have_l ? b->a_sl.err_x : NAN, 1);
    jnum("lsoda_max_err_v", b->have_l ? b->a_sl.err_v : NAN, 1);
    jnum("lsoda_err_period", b->have_l ? b->a_sl.err_period : NAN, 1);
    jnum("radau_max_err_x", b->have_r ? b->a_sr.err_x : NAN, 1);
    jnum("radau_max_err_v", b->have_r ? b->a_sr.err_v : NAN, 1);
    jnum("radau_err_period", b->have_r ? b->a_sr.err_period : NAN, 0);
    printf("},");
    s_print_equal_accuracy(b, r);
    int nr = c->no_ref_check;
    printf("\"accuracy_full_span\":{");
    jnum("project_max_err_x", b->a_proj.err_x, 1);
    jnum("project_max_err_v", b->a_proj.err_v, 1);
    jnum("project_err_period", b->a_proj.err_period, 1);
    jnum("floor_max_err_x", b->a_flr.err_x, 1);
    jnum("floor_max_err_v", b->a_flr.err_v, 1);
    jnum("reference_disagreement_x", nr ? NAN : b->a_pref.err_x, 1);
    jnum("reference_disagreement_v", nr ? NAN : b->a_pref.err_v, 1);
    jnum("reference_error_x", nr ? NAN : b->a_ref.err_x, 1);
    jnum("reference_error_v", nr ? NAN : b->a_ref.err_v, 0);
    printf("}}\n");
    fflush(stdout);
}

/* The '# ' commentary after the JSON, for a person. */
static void s_print_commentary(const bench *b, const ratios *r)
{
    const cfg *c = &b->c;
    const run_rec *proj = &b->proj, *flr = &b->flr, *plain = &b->plain;
    printf("# project/floor CPU = %.3f (target <= 1.10; median of %d paired ratios; ratio "
           "of medians %.3f, of minima %.3f): project %.4f s, floor %.4f s\n",
           r->overhead, r->npair, r->ovh_med, r->ovh_min, r->p_med, r->f_med);
    printf("# work: project %ld steps %ld rhs %ld root, floor %ld steps %ld rhs %ld root "
           "(the project counts its root calls itself, the floor asks CVODE)\n",
           proj->steps, proj->rhs_evals, proj->root_evals, flr->steps, flr->rhs_evals,
           flr->root_evals);
    printf("#   per repetition %.3f .. %.3f; same work as the floor: %s; final states differ "
           "by %.3g\n",
           min_of(r->pair, r->npair), max_of(r->pair, r->npair),
           proj->steps == flr->steps && proj->rhs_evals == flr->rhs_evals &&
                   proj->root_evals == flr->root_evals
               ? "yes"
               : "NO (see the counts above)",
           r->maxdiff);
    printf("# exact state (restart every %u steps): project/plain floor CPU = %.3f, "
           "floor/plain floor = %.3f (plain floor %ld steps %ld rhs); a restore that "
           "re-integrates %u steps takes %.0f us (%.0f us for 1 step; lugre_sim_new "
           "%.0f us)\n",
           LUGRE_RESTART_EVERY, r->ovh_plain, r->sched_cost, plain->steps, plain->rhs_evals,
           LUGRE_RESTART_EVERY, b->rs_us, b->rs0_us, b->rs_new_us);
    printf("# reference: cvode_floor at rtol %g atol %g", c->ref_rtol, c->ref_atol);
    if (!c->no_ref_check)
        printf(" (its own error, vs rtol %g: max|dx| %.3g max|dv| %.3g)", c->ref_rtol / 10,
               b->a_ref.err_x, b->a_ref.err_v);
    printf("\n");
    printf("# accuracy over %g s: project max|dx| %.3g m, max|dv| %.3g m/s, period %.9g s "
           "(error %.3g s)\n",
           b->a_proj.span, b->a_proj.err_x, b->a_proj.err_v, b->a_proj.period,
           b->a_proj.err_period);
    if (!b->have_l && !b->have_r)
        return;
    printf("# scipy span %g s%s\n", c->scipy_t_end,
           c->scipy_t_end < c->t_end ? " (shorter: CPU compared per simulated second)" : "");
    for (int m = 0; m < 2; m++) {
        int have = m == 0 ? b->have_l : b->have_r;
        const accuracy *as = m == 0 ? &b->a_sl : &b->a_sr;
        if (!have)
            continue;
        printf("# %s/project CPU at rtol %g: %.1f (target >= 100); scipy max|dx| %.3g "
               "max|dv| %.3g (project %.3g, %.3g)",
               m == 0 ? "LSODA" : "Radau", c->rtol, m == 0 ? r->l_ratio : r->r_ratio, as->err_x,
               as->err_v, b->a_proj_s.err_x, b->a_proj_s.err_v);
        if (isfinite(r->eq_ratio[m]) && !r->eq_upper[m])
            printf("; at equal accuracy: %.1f interpolated, %.1f against the project "
                   "at rtol %g atol %g\n",
                   r->eq_interp[m], r->eq_ratio[m], r->eq_rtol[m], r->eq_atol[m]);
        else if (isfinite(r->eq_ratio[m]))
            printf("; at equal accuracy: at most %.1f (project rtol %g atol %g is still "
                   "less accurate)\n",
                   r->eq_ratio[m], r->eq_rtol[m], r->eq_atol[m]);
        else
            printf("; at equal accuracy: not measured (no sweep)\n");
    }
}

static void s_free(bench *b)
{
    run_rec *r[] = {&b->proj, &b->flr, &b->plain, &b->ref, &b->pref, &b->tight, &b->sl.r, &b->sr.r};
    for (size_t i = 0; i < sizeof r / sizeof r[0]; i++)
        rec_free(r[i]);
    for (int i = 0; i < b->nsweep; i++)
        rec_free(&b->sweep[i]);
}

static int s_run(bench *b, const char *argv0)
{
    if (s_warm_up(b) != 0)
        return 1;
    if (b->c.only)
        return s_run_only(b);
    if (s_measure_pairs(b) || s_measure_restore(b) || s_measure_reference(b) || s_measure_sweep(b))
        return 1;
    s_measure_scipy(b, argv0);
    s_accuracies(b);
    ratios r;
    s_ratios(b, &r);
    s_print_records(b);
    s_print_summary(b, &r);
    if (!b->c.json_only)
        s_print_commentary(b, &r);
    return 0;
}

int main(int argc, char **argv)
{
    static bench b; /* large (the records' fixed arrays): not on the stack */
    int rc = s_setup(&b, argc, argv);
    if (rc >= 0)
        return rc;
    rc = s_run(&b, argv[0]);
    s_free(&b);
    return rc;
}
