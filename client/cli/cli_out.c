/* cli_out.c: the JSON objects of the `lugre` commands (session info, state, metrics), written
 * with common/'s JSON writer (jw_*): numbers read back to the same double, null where a value
 * is NaN or infinite. */
#include <math.h>
#include <stdio.h>

#include "cli.h"

static const char *const s_metric_names[CLI_N_METRICS] = {
    "cycles",        "period",        "first_breakaway",        "stick_time",   "slip_time",
    "peak_velocity", "mean_velocity", "displacement_per_cycle", "max_friction", "max_elongation"};

const char *const *cli_metric_names(void)
{
    return s_metric_names;
}

void cli_metric_values(const lugre_metrics *m, double v[CLI_N_METRICS])
{
    v[0] = (double)m->cycles;
    v[1] = m->period;
    v[2] = m->first_breakaway;
    v[3] = m->stick_time;
    v[4] = m->slip_time;
    v[5] = m->peak_velocity;
    v[6] = m->mean_velocity;
    v[7] = m->displacement_per_cycle;
    v[8] = m->max_friction;
    v[9] = m->max_elongation;
}

void cli_jw_metrics(jw *w, const lugre_metrics *m)
{
    double v[CLI_N_METRICS];
    cli_metric_values(m, v);
    jw_u64(w, s_metric_names[0], m->cycles);
    for (int i = 1; i < CLI_N_METRICS; i++)
        jw_num(w, s_metric_names[i], v[i]);
}

void cli_json_metrics(FILE *f, const lugre_metrics *m)
{
    jw w;
    jw_init(&w, f);
    jw_obj(&w, NULL);
    cli_jw_metrics(&w, m);
    jw_end(&w, '}');
}

void cli_jw_state(jw *w, const char *key, const lugre_state *s)
{
    jw_obj(w, key);
    jw_num(w, "x", s->x);
    jw_num(w, "l", s->l);
    jw_num(w, "v", s->v);
    jw_num(w, "z", s->z);
    jw_end(w, '}');
}

void cli_print_new_session(const lugre_session_info *i, int json)
{
    if (json) {
        jw w;
        jw_init(&w, stdout);
        cli_jw_info(&w, NULL, i);
    } else {
        printf("%u\n", (unsigned)i->id);
    }
}

void cli_jw_info(jw *w, const char *key, const lugre_session_info *i)
{
    jw_obj(w, key);
    jw_u64(w, "id", i->id);
    jw_str(w, "label", i->label);
    jw_str(w, "preset", i->preset);
    jw_str(w, "owner", i->owner);
    jw_str(w, "mode", i->mode == LUGRE_MODE_REALTIME ? "realtime" : "lockstep");
    jw_num(w, "realtime_factor", i->realtime_factor);
    jw_u64(w, "step_index", i->step_index);
    jw_num(w, "t", i->t);
    jw_num(w, "dt", i->dt);
    jw_u64(w, "config_version", i->config_version);
    jw_bool(w, "running", i->running);
    jw_bool(w, "shared", i->shared);
    jw_bool(w, "state_unsaved", i->state_unsaved);
    jw_u64(w, "idle_timeout_s", i->idle_timeout_s);
    jw_u64(w, "created_ms", i->created_ms);
    jw_u64(w, "last_used_ms", i->last_used_ms);
    jw_end(w, '}');
}
