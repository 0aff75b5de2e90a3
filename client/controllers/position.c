/* position.c: lugre-position, position control of the capsule through the external force u
 * (vp = 0): a PID on x, with or without the LuGre observer's friction compensation. The law
 * is in position_law.c and observer.c; this file is the program around it. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "json_writer.h"
#include "loop.h"
#include "opts.h"
#include "position_law.h"
#include "summary.h"

typedef struct s_position {
    double target; /* NAN until given */
    int compensation;
    double omega;
    position_gains over; /* NAN: the default from omega */
} s_position;

static void s_gains(const s_position *p, const lugre_params *m, position_gains *g)
{
    position_gains_default(g, m, p->omega);
    const position_gains *o = &p->over;
    double *dst[] = {&g->kp, &g->ki, &g->kd, &g->b, &g->L, &g->band};
    const double src[] = {o->kp, o->ki, o->kd, o->b, o->L, o->band};
    for (size_t i = 0; i < sizeof src / sizeof src[0]; i++)
        if (!isnan(src[i]))
            *dst[i] = src[i];
}

/* The law plus what the summary needs that the law does not keep. */
typedef struct s_run {
    position_law law;
    double max_error; /* max |x - target| after the first entry into the band */
    int entered;
} s_run;

static int s_decide(void *self, const ctl_meas *m, lugre_inputs *out)
{
    s_run *r = self;
    position_law_step(&r->law, m, out);
    double e = fabs(r->law.e);
    if (e <= r->law.g.band)
        r->entered = 1;
    if (r->entered && e > r->max_error)
        r->max_error = e;
    return 0;
}

static void s_print_text(FILE *out, const ctl_common *c, const lugre_session_detail *sd,
                         const ctl_loop_result *r, const s_position *p, const s_run *run)
{
    const position_law *law = &run->law;
    const position_gains *g = &law->g;
    double st = position_law_settling_time(law);
    fprintf(out, "lugre-position: target %.6g m, compensation %s: final error %+.3e m, %s\n",
            p->target, p->compensation ? "on" : "off", -law->e,
            isnan(st) ? "not settled" : "settled");
    if (!isnan(st))
        fprintf(out, "settling  into |e| <= %.3g m after %.4g s, and stayed\n", g->band, st);
    else
        fprintf(out, "settling  outside |e| <= %.3g m at the end\n", g->band);
    fprintf(out, "hunting   %llu breakaways (stick -> slip), %llu stick-slip cycles\n",
            (unsigned long long)r->metrics.breakaways, (unsigned long long)r->metrics.cycles);
    fprintf(out,
            "gains     kp %.4g N/m, ki %.4g N/(m s), kd %.4g N s/m, setpoint weight %.3g, "
            "observer L %.4g /s\n",
            g->kp, g->ki, g->kd, g->b, g->L);
    ctl_summary_text(out, &c->loop, sd, r);
}

static void s_print_json(FILE *out, const ctl_common *c, const lugre_session_detail *sd,
                         const ctl_loop_result *r, const s_position *p, const s_run *run)
{
    const position_law *law = &run->law;
    const position_gains *g = &law->g;
    double st = position_law_settling_time(law);
    jw w;
    jw_init(&w, out);
    jw_obj(&w, NULL);
    jw_str(&w, "program", "lugre-position");
    ctl_summary_json(&w, &c->loop, sd, r);
    jw_num(&w, "target", p->target);
    jw_bool(&w, "compensation", p->compensation);
    jw_obj(&w, "gains");
    jw_num(&w, "omega", p->omega);
    jw_num(&w, "kp", g->kp);
    jw_num(&w, "ki", g->ki);
    jw_num(&w, "kd", g->kd);
    jw_num(&w, "setpoint_weight", g->b);
    jw_num(&w, "observer_gain", g->L);
    jw_end(&w, '}');
    jw_num(&w, "band", g->band);
    jw_num(&w, "final_error", -law->e);
    jw_bool(&w, "settled", !isnan(st));
    jw_num(&w, "settling_time", st);
    jw_num(&w, "max_error_after_entry", run->entered ? run->max_error : NAN);
    jw_u64(&w, "breakaways", r->metrics.breakaways);
    jw_u64(&w, "cycles", r->metrics.cycles);
    jw_num(&w, "friction_estimate", p->compensation ? law->f_hat : NAN);
    jw_end(&w, '}');
}

int main(int argc, char **argv)
{
    s_position p = {
        .target = NAN, .compensation = 1, .omega = 7.0, .over = {NAN, NAN, NAN, NAN, NAN, NAN}};
    static const char *const onoff[] = {"on", "off", NULL};
    int comp_off = 0;
    position_gains *ov = &p.over;
    opt_row opts[] = {
        {ROW_DBL("target", &p.target, "X", "target position [m] (required)")},
        {ROW_ENUM("compensation", &comp_off, onoff, "on|off",
                  "add the LuGre observer's friction estimate to u (default on)")},
        {ROW_DBL("omega", &p.omega, "W",
                 "PID tuned for a triple pole at -W on the bare mass (default 7 rad/s)"),
         ROW_POSITIVE},
        {ROW_DBL("kp", &ov->kp, "N/M", "proportional gain (default 3 m W^2)")},
        {ROW_DBL("ki", &ov->ki, "N/(M S)", "integral gain (default m W^3)")},
        {ROW_DBL("kd", &ov->kd, "N S/M", "derivative gain, on v (default 3 m W)")},
        {ROW_DBL("setpoint-weight", &ov->b, "B",
                 "proportional term kp (B target - x) (default 0: no overshoot from the loop "
                 "itself)")},
        {ROW_DBL("observer-gain", &ov->L, "L", "the observer's correction -L e (default W/70)")},
        {ROW_DBL("band", &ov->band, "M", "settling band on |x - target| (default 0.001)"),
         ROW_POSITIVE},
        OPT_ROW_END};
    ctl_prog prog = {
        .name = "lugre-position",
        .title = "position controller: a PID on the external force with LuGre friction "
                 "compensation",
        .usage = "--target X [--compensation on|off] [options]",
        .about = "Position control of the capsule through the external force u with the "
                 "pulling end at rest\n(vp = 0): u = PID - k l [+ F_hat], the spring force k l "
                 "read from the state and cancelled,\nF_hat from the LuGre observer of Canudas "
                 "de Wit et al. (1995) fed with x and v only. Without\ncompensation the PID "
                 "hunts (stick-slip around the target); with it it settles. Reports the\nfinal "
                 "error, the settling time and the breakaways the session counted. The default "
                 "preset is\ncanudas1995, the observer's own example.",
        .opts = opts,
    };
    ctl_common c;
    ctl_common_defaults(&c, prog.name);
    c.loop.preset = "canudas1995";
    c.loop.solver.dt = 0.001;
    c.loop.duration = 20;
    int rc = ctl_parse(&prog, &c, argc, argv);
    if (rc != CTL_EXIT_OK || c.help)
        return rc;
    p.compensation = !comp_off;
    if (isnan(p.target)) {
        fprintf(stderr, "lugre-position: --target is required (e.g. --target 0.1)\n");
        return CTL_EXIT_USAGE;
    }
    char err[512];
    ctl_loop *L = NULL;
    if (ctl_loop_open(&L, &c.loop, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "lugre-position: %s\n", err);
        return CTL_EXIT_FAIL;
    }
    const lugre_session_detail *sd = ctl_loop_session(L);
    position_gains g;
    s_gains(&p, &sd->model.p, &g);
    s_run run = {.max_error = 0};
    position_law_init(&run.law, &sd->model.p, &g, p.target, p.compensation);
    ctl_loop_result r;
    if (ctl_loop_run(L, s_decide, &run, &r, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "lugre-position: %s\n", err);
        ctl_loop_destroy(&L);
        return CTL_EXIT_FAIL;
    }
    /* with the trace on stdout the summary goes to stderr */
    FILE *out = c.loop.csv && !strcmp(c.loop.csv, "-") ? stderr : stdout;
    if (c.json)
        s_print_json(out, &c, sd, &r, &p, &run);
    else
        s_print_text(out, &c, sd, &r, &p, &run);
    ctl_loop_destroy(&L);
    return r.interrupted ? CTL_EXIT_FAIL : CTL_EXIT_OK;
}
