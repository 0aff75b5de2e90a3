/* dwell.c: lugre-dwell, the dwell controller: takes the capsule through a list of stations,
 * holds it at rest at each for its dwell time, by the pulling velocity vp alone (u = 0). The
 * law is in dwell_law.c; this file is the program around it: options, loop, summary. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "dwell_law.h"
#include "json_writer.h"
#include "loop.h"
#include "opts.h"
#include "stations.h"
#include "summary.h"

/* The program's own settings; NAN gains mean "the model's default". */
typedef struct s_dwell {
    const char *stations_text;
    dwell_gains over;
} s_dwell;

/* The model's defaults, then whatever the command line set. */
static void s_gains(const s_dwell *d, const lugre_params *p, double dt, dwell_gains *g)
{
    dwell_gains_default(g, p, dt);
    const dwell_gains *o = &d->over;
    double *dst[] = {&g->kx, &g->a_brake, &g->v_max, &g->kv,
                     &g->kl, &g->vp_max,  &g->tol,   &g->settle};
    const double src[] = {o->kx, o->a_brake, o->v_max, o->kv, o->kl, o->vp_max, o->tol, o->settle};
    for (size_t i = 0; i < sizeof src / sizeof src[0]; i++)
        if (!isnan(src[i]))
            *dst[i] = src[i];
    /* a kv or kl given alone still drives the loops outside it */
    if (isnan(o->kv) && !isnan(o->kl))
        g->kv = g->kl / 5.0;
    if (isnan(o->kx) && (!isnan(o->kv) || !isnan(o->kl)))
        g->kx = g->kv / 2.0;
    if (isnan(o->tol) && !isnan(o->v_max))
        g->tol = fmax(g->v_max * dt, 4.0 * p->Fs / p->sigma0);
}

static int s_decide(void *law, const ctl_meas *m, lugre_inputs *out)
{
    return dwell_plan_step(law, m, out);
}

typedef struct s_totals {
    size_t reached;
    double max_error; /* over the stations reached */
} s_totals;

static s_totals s_total(const dwell_result *res, size_t n)
{
    s_totals t = {0, 0};
    for (size_t i = 0; i < n; i++)
        if (res[i].reached) {
            t.reached++;
            t.max_error = fmax(t.max_error, fabs(res[i].error));
        }
    if (t.reached == 0)
        t.max_error = NAN;
    return t;
}

static void s_print_text(FILE *out, const ctl_common *c, const lugre_session_detail *sd,
                         const ctl_loop_result *r, const dwell_gains *g, const dwell_station *st,
                         const dwell_result *res, size_t n)
{
    s_totals t = s_total(res, n);
    fprintf(out, "lugre-dwell: %zu of %zu stations reached, max |error| %.3g m (band %.3g m)\n",
            t.reached, n, t.max_error, g->tol);
    fprintf(out, "  #  target [m]  dwell [s]  error [m]    after [m]    travel [s]  at rest [s]"
                 "         breakaways\n");
    for (size_t i = 0; i < n; i++) {
        const dwell_result *q = &res[i];
        double frac = st[i].dwell > 0 ? 100.0 * q->rest_time / st[i].dwell : 100.0;
        fprintf(out,
                "%3zu  %-10.6g  %-9.6g  %-+11.3e  %-+11.3e  %-10.4g  %-7.4g (%5.1f %%)  %u%s\n",
                i + 1, st[i].x, st[i].dwell, q->error, q->error_end, q->travel_time, q->rest_time,
                frac, q->breakaways, q->reached ? "" : "  not reached");
    }
    fprintf(out,
            "gains     kx %.4g /s, kv %.4g /s, kl %.4g /s, v_max %.4g m/s, a_brake %.4g m/s2, "
            "vp_max %.4g m/s, settle %.4g s\n",
            g->kx, g->kv, g->kl, g->v_max, g->a_brake, g->vp_max, g->settle);
    ctl_summary_text(out, &c->loop, sd, r);
}

static void s_print_json(FILE *out, const ctl_common *c, const lugre_session_detail *sd,
                         const ctl_loop_result *r, const dwell_gains *g, const dwell_station *st,
                         const dwell_result *res, size_t n)
{
    s_totals t = s_total(res, n);
    jw w;
    jw_init(&w, out);
    jw_obj(&w, NULL);
    jw_str(&w, "program", "lugre-dwell");
    ctl_summary_json(&w, &c->loop, sd, r);
    jw_obj(&w, "gains");
    jw_num(&w, "kx", g->kx);
    jw_num(&w, "kv", g->kv);
    jw_num(&w, "kl", g->kl);
    jw_num(&w, "v_max", g->v_max);
    jw_num(&w, "a_brake", g->a_brake);
    jw_num(&w, "vp_max", g->vp_max);
    jw_num(&w, "tol", g->tol);
    jw_num(&w, "settle", g->settle);
    jw_end(&w, '}');
    jw_num(&w, "v_stick", lugre_stick_threshold(&sd->model.p));
    jw_arr(&w, "stations");
    for (size_t i = 0; i < n; i++) {
        const dwell_result *q = &res[i];
        jw_obj(&w, NULL);
        jw_num(&w, "target", st[i].x);
        jw_num(&w, "dwell", st[i].dwell);
        jw_bool(&w, "reached", q->reached);
        jw_bool(&w, "completed", !isnan(q->t_leave));
        jw_num(&w, "error", q->error);
        jw_num(&w, "error_end", q->error_end);
        jw_num(&w, "travel_time", q->travel_time);
        jw_num(&w, "rest_time", q->rest_time);
        jw_num(&w, "rest_fraction", st[i].dwell > 0 ? q->rest_time / st[i].dwell : 1.0);
        jw_num(&w, "t_arrive", q->t_arrive);
        jw_num(&w, "t_leave", q->t_leave);
        jw_u64(&w, "breakaways", q->breakaways);
        jw_end(&w, '}');
    }
    jw_end(&w, ']');
    jw_u64(&w, "reached", t.reached);
    jw_bool(&w, "all_reached", t.reached == n);
    jw_num(&w, "max_error", t.max_error);
    jw_end(&w, '}');
}

/* The command line into d and c, the stations into st[0..*n); CTL_EXIT_OK to go on (c->help:
 * the help was printed), else the exit status. */
static int s_parse(s_dwell *d, ctl_common *c, int argc, char **argv, dwell_station *st, size_t *n)
{
    dwell_gains *ov = &d->over;
    opt_row opts[] = {
        {ROW_STR("stations", &d->stations_text, "X:T,...",
                 "stations: positions [m] and dwell times [s], e.g. 1:2,2.5:2,0.5:1 (required)")},
        {ROW_STR("station", &d->stations_text, "X:T,...", NULL), .alias_of = "stations"},
        {ROW_DBL("tol", &ov->tol, "M",
                 "arrival band on |x - target| (default max(v_max dt, 4 Fs/sigma0))"),
         ROW_POSITIVE},
        {ROW_DBL("v-max", &ov->v_max, "M/S", "travel speed (default 10 vs)"), ROW_POSITIVE},
        {ROW_DBL("a-brake", &ov->a_brake, "M/S2",
                 "deceleration the approach plans for (default Fc/m)"),
         ROW_POSITIVE},
        {ROW_DBL("kx", &ov->kx, "1/S", "position loop gain (default kv/2)"), ROW_POSITIVE},
        {ROW_DBL("kv", &ov->kv, "1/S", "velocity loop gain (default kl/5)"), ROW_POSITIVE},
        {ROW_DBL("kl", &ov->kl, "1/S", "spring-elongation loop gain (default min(0.5/dt, 50))"),
         ROW_POSITIVE},
        {ROW_DBL("vp-max", &ov->vp_max, "M/S", "bound on |vp| (default Fs/(k 0.1 s))"),
         ROW_POSITIVE},
        {ROW_DBL("settle", &ov->settle, "S",
                 "time at rest in the band before a dwell starts (default max(5 dt, vs m/Fc))")},
        OPT_ROW_END};
    ctl_prog prog = {
        .name = "lugre-dwell",
        .title = "dwell controller: stations held at rest by the pulling velocity alone",
        .usage = "--stations X:T,... [options]",
        .about = "Moves the capsule to each station, holds it at rest there for the dwell time "
                 "and goes on,\nby the pulling velocity vp alone (u = 0): a cascade of position, "
                 "velocity and\nspring-elongation loops, with the spring relaxed while dwelling. "
                 "Reports per station the\nerror when it came to rest, the time at rest "
                 "(|v| < v_stick) during the dwell and the\ntravel time. Model parameters come "
                 "from the session; the bristle state z is never used.",
        .opts = opts,
    };
    ctl_common_defaults(c, prog.name);
    c->loop.preset = "paper-fig4";
    c->loop.duration = 600;
    int rc = ctl_parse(&prog, c, argc, argv);
    if (rc != CTL_EXIT_OK || c->help)
        return rc;
    char err[512];
    if (!d->stations_text) {
        fprintf(stderr, "lugre-dwell: --stations is required (e.g. --stations 1:2,2.5:2)\n");
        return CTL_EXIT_USAGE;
    }
    if (ctl_stations_parse(d->stations_text, st, CTL_MAX_STATIONS, n, err, sizeof err) != 0) {
        fprintf(stderr, "lugre-dwell: --stations: %s\n", err);
        return CTL_EXIT_USAGE;
    }
    return CTL_EXIT_OK;
}

/* The session, the law's gains checked against its model, the run, the summary. */
static int s_control(const s_dwell *d, ctl_common *c, const dwell_station *st, dwell_result *res,
                     size_t n)
{
    char err[512];
    ctl_loop *L = NULL;
    if (ctl_loop_open(&L, &c->loop, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "lugre-dwell: %s\n", err);
        return CTL_EXIT_FAIL;
    }
    const lugre_session_detail *sd = ctl_loop_session(L);
    dwell_gains g;
    s_gains(d, &sd->model.p, sd->info.dt, &g);
    if (dwell_gains_check(&g, &sd->model.p, sd->info.dt, err, sizeof err) != 0) {
        fprintf(stderr, "lugre-dwell: %s\n", err);
        ctl_loop_destroy(&L);
        return CTL_EXIT_USAGE;
    }
    dwell_plan plan;
    dwell_plan_init(&plan, &sd->model.p, &g, st, res, n);
    ctl_loop_result r;
    if (ctl_loop_run(L, s_decide, &plan, &r, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "lugre-dwell: %s\n", err);
        ctl_loop_destroy(&L);
        return CTL_EXIT_FAIL;
    }
    /* with the trace on stdout the summary goes to stderr */
    FILE *out = c->loop.csv && !strcmp(c->loop.csv, "-") ? stderr : stdout;
    if (c->json)
        s_print_json(out, c, sd, &r, &g, st, res, n);
    else
        s_print_text(out, c, sd, &r, &g, st, res, n);
    ctl_loop_destroy(&L);
    return r.interrupted ? CTL_EXIT_FAIL : CTL_EXIT_OK;
}

int main(int argc, char **argv)
{
    s_dwell d = {.over = {NAN, NAN, NAN, NAN, NAN, NAN, NAN, NAN, NAN}};
    ctl_common c;
    static dwell_station st[CTL_MAX_STATIONS];
    static dwell_result res[CTL_MAX_STATIONS];
    size_t n = 0;
    int rc = s_parse(&d, &c, argc, argv, st, &n);
    if (rc != CTL_EXIT_OK || c.help)
        return rc;
    return s_control(&d, &c, st, res, n);
}
