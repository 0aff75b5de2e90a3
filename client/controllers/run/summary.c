/* summary.c: see summary.h. */
#include "summary.h"

#include "numfmt.h"

static const char *s_mode(const ctl_loop_opts *o)
{
    return o->mode == LUGRE_MODE_REALTIME ? "realtime" : "lockstep";
}

void ctl_summary_text(FILE *f, const ctl_loop_opts *o, const lugre_session_detail *d,
                      const ctl_loop_result *r)
{
    const lugre_metrics *m = &r->metrics;
    fprintf(f, "session   %u, preset %s, %s, method %s, dt %s s\n", r->session_id,
            d->info.preset[0] ? d->info.preset : "paper-fig4", s_mode(o),
            lugre_method_name(d->solver.method), NUM_STR(d->info.dt));
    fprintf(f, "run       %llu samples to t = %.6g s in %.3g s wall (%s)\n",
            (unsigned long long)r->samples, r->t_end, r->wall_s,
            r->interrupted ? "interrupted"
            : r->law_done  ? "the controller finished"
                           : "the duration ran out");
    fprintf(f, "friction  %llu breakaways, %llu stick-slip cycles, %.4g s in stick\n",
            (unsigned long long)m->breakaways, (unsigned long long)m->cycles, m->time_in_stick);
    if (o->mode == LUGRE_MODE_LOCKSTEP) {
        fprintf(f, "cycle     decide + step + read: median %.1f us, p99 %.1f us, max %.1f us\n",
                r->cycle_median_s * 1e6, r->cycle_p99_s * 1e6, r->cycle_max_s * 1e6);
        return;
    }
    fprintf(f,
            "inputs    %llu SetInputs at factor %g; lag 0: %llu, 1: %llu, 2: %llu, >=3: %llu "
            "steps (max %llu, mean %.3g)\n",
            (unsigned long long)r->inputs_sent, o->rt_factor, (unsigned long long)r->lag_hist[0],
            (unsigned long long)r->lag_hist[1], (unsigned long long)r->lag_hist[2],
            (unsigned long long)r->lag_hist[3], (unsigned long long)r->lag_max, r->lag_mean);
    fprintf(f,
            "pacing    sample arrival behind its step's wall time: median %.3f ms, p99 %.3f "
            "ms, max %.3f ms (+- %.3f ms)\n",
            r->pace_median_s * 1e3, r->pace_p99_s * 1e3, r->pace_max_s * 1e3,
            r->pace_uncertainty_s * 1e3);
    fprintf(f, "stream    %llu gaps, %llu samples read back, %llu lost\n",
            (unsigned long long)r->gaps, (unsigned long long)r->filled,
            (unsigned long long)r->lost);
}

void ctl_summary_json(jw *w, const ctl_loop_opts *o, const lugre_session_detail *d,
                      const ctl_loop_result *r)
{
    const lugre_metrics *m = &r->metrics;
    jw_u64(w, "session", r->session_id);
    jw_str(w, "preset", d->info.preset[0] ? d->info.preset : "paper-fig4");
    jw_str(w, "mode", s_mode(o));
    jw_str(w, "method", lugre_method_name(d->solver.method));
    jw_num(w, "dt", d->info.dt);
    jw_u64(w, "samples", r->samples);
    jw_num(w, "t_end", r->t_end);
    jw_bool(w, "controller_finished", r->law_done);
    jw_bool(w, "interrupted", r->interrupted);
    jw_num(w, "wall_s", r->wall_s);
    jw_obj(w, "metrics");
    jw_u64(w, "breakaways", m->breakaways);
    jw_u64(w, "cycles", m->cycles);
    jw_num(w, "time_in_stick", m->time_in_stick);
    jw_num(w, "max_elongation", m->max_elongation);
    jw_end(w, '}');
    if (o->mode == LUGRE_MODE_LOCKSTEP) {
        jw_obj(w, "cycle_s");
        jw_num(w, "median", r->cycle_median_s);
        jw_num(w, "p99", r->cycle_p99_s);
        jw_num(w, "max", r->cycle_max_s);
        jw_end(w, '}');
        jw_null(w, "realtime");
        return;
    }
    jw_null(w, "cycle_s");
    jw_obj(w, "realtime");
    jw_num(w, "factor", o->rt_factor);
    jw_u64(w, "inputs_sent", r->inputs_sent);
    jw_arr(w, "lag_hist");
    for (int i = 0; i < 4; i++)
        jw_u64(w, NULL, r->lag_hist[i]);
    jw_end(w, ']');
    jw_u64(w, "lag_max", r->lag_max);
    jw_num(w, "lag_mean", r->lag_mean);
    jw_num(w, "pace_median_s", r->pace_median_s);
    jw_num(w, "pace_p99_s", r->pace_p99_s);
    jw_num(w, "pace_max_s", r->pace_max_s);
    jw_num(w, "pace_uncertainty_s", r->pace_uncertainty_s);
    jw_u64(w, "gaps", r->gaps);
    jw_u64(w, "filled", r->filled);
    jw_u64(w, "lost", r->lost);
    jw_end(w, '}');
}
