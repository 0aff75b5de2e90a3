/* position.c: lugre-position, position control of the capsule through the external force u
 * (vp = 0): a PID on x, with or without the LuGre observer's friction compensation. The law
 * is in position_law.c and observer.c; this file is the program around it. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "json_out.h"
#include "loop.h"
#include "opts.h"
#include "position_law.h"
#include "summary.h"

enum { O_TARGET = 200, O_COMP, O_OMEGA, O_KP, O_KI, O_KD, O_B, O_L, O_BAND };

static const ctl_opt s_opts[] = {
    {"target", "X", "target position [m] (required)", O_TARGET},
    {"compensation", "on|off", "add the LuGre observer's friction estimate to u (default on)",
     O_COMP},
    {"omega", "W", "PID tuned for a triple pole at -W on the bare mass (default 7 rad/s)", O_OMEGA},
    {"kp", "N/M", "proportional gain (default 3 m W^2)", O_KP},
    {"ki", "N/(M S)", "integral gain (default m W^3)", O_KI},
    {"kd", "N S/M", "derivative gain, on v (default 3 m W)", O_KD},
    {"setpoint-weight", "B",
     "proportional term kp (B target - x) (default 0: no overshoot "
     "from the loop itself)",
     O_B},
    {"observer-gain", "L", "the observer's correction -L e (default W/70)", O_L},
    {"band", "M", "settling band on |x - target| (default 0.001)", O_BAND},
    {0},
};

typedef struct s_position {
    double target; /* NAN until given */
    int compensation;
    double omega;
    position_gains over; /* NAN: the default from omega */
} s_position;

static int s_handle(void *self, int id, const char *arg, char *err, size_t errlen)
{
    s_position *p = self;
    position_gains *g = &p->over;
    switch (id) {
    case O_TARGET:
        return ctl_parse_double("target", arg, &p->target, err, errlen);
    case O_COMP:
        if (!strcmp(arg, "on"))
            p->compensation = 1;
        else if (!strcmp(arg, "off"))
            p->compensation = 0;
        else {
            snprintf(err, errlen, "--compensation %s: want on or off", arg);
            return -1;
        }
        return 0;
    case O_OMEGA:
        return ctl_parse_positive("omega", arg, &p->omega, err, errlen);
    case O_KP:
        return ctl_parse_double("kp", arg, &g->kp, err, errlen);
    case O_KI:
        return ctl_parse_double("ki", arg, &g->ki, err, errlen);
    case O_KD:
        return ctl_parse_double("kd", arg, &g->kd, err, errlen);
    case O_B:
        return ctl_parse_double("setpoint-weight", arg, &g->b, err, errlen);
    case O_L:
        return ctl_parse_double("observer-gain", arg, &g->L, err, errlen);
    case O_BAND:
        return ctl_parse_positive("band", arg, &g->band, err, errlen);
    default:
        return -1;
    }
}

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
    ctl_prog prog = {
        .name = "lugre-position",
        .usage = "--target X [--compensation on|off] [options]",
        .about = "Position control of the capsule through the external force u with the "
                 "pulling end at rest\n(vp = 0): u = PID - k l [+ F_hat], the spring force k l "
                 "read from the state and cancelled,\nF_hat from the LuGre observer of Canudas "
                 "de Wit et al. (1995) fed with x and v only. Without\ncompensation the PID "
                 "hunts (stick-slip around the target); with it it settles. Reports the\nfinal "
                 "error, the settling time and the breakaways the session counted. The default "
                 "preset is\ncanudas1995, the observer's own example.",
        .opts = s_opts,
        .handle = s_handle,
        .self = &p,
    };
    ctl_common c;
    ctl_common_defaults(&c, prog.name);
    c.loop.preset = "canudas1995";
    c.loop.dt = 0.001;
    c.loop.duration = 20;
    int rc = ctl_parse(&prog, &c, argc, argv);
    if (rc != CTL_EXIT_OK || c.help)
        return rc;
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
