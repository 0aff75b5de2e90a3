/* cli_out.c: the JSON objects of the `lugre` commands (session info, state, metrics), written
 * with client/common's JSON writer: numbers read back to the same double, null where a value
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

void cli_json_metrics_fields(FILE *f, const lugre_metrics *m)
{
    double v[CLI_N_METRICS];
    cli_metric_values(m, v);
    fprintf(f, "\"cycles\":%llu", (unsigned long long)m->cycles);
    for (int i = 1; i < CLI_N_METRICS; i++) {
        fprintf(f, ",\"%s\":", s_metric_names[i]);
        cli_json_num(f, v[i]);
    }
}

void cli_json_metrics(FILE *f, const lugre_metrics *m)
{
    fputc('{', f);
    cli_json_metrics_fields(f, m);
    fputs("}\n", f);
}

void cli_json_state(FILE *f, const lugre_state *s)
{
    fputs("{\"x\":", f);
    cli_json_num(f, s->x);
    fputs(",\"l\":", f);
    cli_json_num(f, s->l);
    fputs(",\"v\":", f);
    cli_json_num(f, s->v);
    fputs(",\"z\":", f);
    cli_json_num(f, s->z);
    fputc('}', f);
}

void cli_print_new_session(const lugre_session_info *i, int json)
{
    if (json) {
        cli_json_info(stdout, i);
        fputc('\n', stdout);
    } else {
        printf("%u\n", (unsigned)i->id);
    }
}

void cli_json_info(FILE *f, const lugre_session_info *i)
{
    fprintf(f, "{\"id\":%u,\"label\":", (unsigned)i->id);
    cli_json_str(f, i->label);
    fputs(",\"preset\":", f);
    cli_json_str(f, i->preset);
    fputs(",\"owner\":", f);
    cli_json_str(f, i->owner);
    fprintf(f, ",\"mode\":\"%s\",\"realtime_factor\":",
            i->mode == LUGRE_MODE_REALTIME ? "realtime" : "lockstep");
    cli_json_num(f, i->realtime_factor);
    fprintf(f, ",\"step_index\":%llu,\"t\":", (unsigned long long)i->step_index);
    cli_json_num(f, i->t);
    fputs(",\"dt\":", f);
    cli_json_num(f, i->dt);
    fprintf(f,
            ",\"config_version\":%u,\"running\":%s,\"shared\":%s,\"state_unsaved\":%s,"
            "\"idle_timeout_s\":%u,\"created_ms\":%llu,\"last_used_ms\":%llu}",
            (unsigned)i->config_version, i->running ? "true" : "false",
            i->shared ? "true" : "false", i->state_unsaved ? "true" : "false",
            (unsigned)i->idle_timeout_s, (unsigned long long)i->created_ms,
            (unsigned long long)i->last_used_ms);
}
