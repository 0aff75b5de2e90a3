/* loop_lockstep.c: decide, Step(count = 1, inputs), read the state, decide again. The inputs
 * decided on the state after step n drive step n + 1: one step of delay, the least a sampled
 * controller can have. */
#include <math.h>

#include "clock.h"
#include "loop_internal.h"

int ctl_loop_lockstep(ctl_loop *L, ctl_decide_fn decide, void *law, ctl_loop_result *res, char *err,
                      size_t errlen)
{
    const lugre_session_detail *d = &L->detail;
    lugre_sample s;
    ctl_sample_from_detail(d, &s);
    ctl_meas m;
    ctl_meas_from_sample(&s, &m);
    uint64_t step = d->info.step_index;
    double eps = 1e-9 * d->info.dt;
    lugre_step_result r = {0};
    int stepped = 0;
    for (;;) {
        if (ctl_loop_interrupted()) {
            res->interrupted = 1;
            break;
        }
        res->samples++;
        res->t_end = m.t;
        /* the law sees every sample, the last one too (its figures end there), but what it
         * decides on the last one is not applied */
        int last = m.t >= L->o.duration - eps;
        /* one cycle: decide, step round trip, read; the trace is written outside it */
        double t0 = lugri_mono_s();
        lugre_inputs in;
        if (decide(law, &m, &in)) {
            res->law_done = 1;
            break;
        }
        if (last)
            break;
        int rc = lugre_client_step(L->c, L->sid, step, 1, &in, &r);
        if (rc != LUGRE_OK && ctl_loop_interrupted()) {
            res->interrupted = 1;
            break;
        }
        if (rc != LUGRE_OK) {
            char what[96];
            snprintf(what, sizeof what, "step %llu of session %u", (unsigned long long)step + 1,
                     L->sid);
            return ctl_loop_fail(L, what, rc, err, errlen);
        }
        ctl_sample_from_step(&r, &s);
        ctl_meas_from_sample(&s, &m); /* the law sees this, never s.z */
        if (ctl_loop_time(L, lugri_mono_s() - t0) != 0)
            return LUGRE_ENOMEM;
        stepped = 1;
        step = r.step_index;
        if (L->csv)
            trace_sink_samples(L->csv, L->sid, &s, 1); /* the close says if it failed */
    }
    res->metrics = stepped ? r.metrics : d->metrics;
    ctl_loop_time_stats(L, &res->cycle_median_s, &res->cycle_p99_s, &res->cycle_max_s);
    return LUGRE_OK;
}
