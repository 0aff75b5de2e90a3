/* loop_realtime.c: the session runs on the daemon's clock; the loop follows its stream,
 * lets the law decide on every sample and sends the inputs with SetInputs once per batch of
 * samples that arrived together (deciding on each keeps the law's integrators and phases
 * exact; sending only the newest keeps the requests from piling up behind the clock). --csv
 * rows are kept and written after the send, so formatting them never delays the inputs. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "clock.h"
#include "loop_internal.h"

#define S_SILENCE_S 5.0 /* no sample for this long: the stream is not reaching us */

typedef struct s_rt {
    ctl_loop *L;
    ctl_decide_fn decide;
    void *law;
    ctl_loop_result *res;
    double dt, per_step_s, clock0; /* wall seconds per step, start of the session's clock */
    int have;                      /* inputs decided and not yet sent */
    lugre_inputs in;
    uint64_t base_step; /* the step index of the sample they were decided on */
    int done, over, nomem;
    double last_arrival;
    lugre_subscriber *sub;
    uint64_t filled_seen; /* the subscriber's `filled` count at the last delivery */
    lugre_sample *csv;    /* --csv rows not yet written: they go out after the inputs */
    size_t ncsv, csv_cap;
} s_rt;

/* Keeps a sample for --csv; 0 when out of memory. */
static int s_csv_keep(s_rt *rt, const lugre_sample *s)
{
    if (rt->ncsv == rt->csv_cap) {
        size_t cap = rt->csv_cap ? 2 * rt->csv_cap : 64;
        lugre_sample *nb = realloc(rt->csv, cap * sizeof *nb);
        if (!nb)
            return 0;
        rt->csv = nb;
        rt->csv_cap = cap;
    }
    rt->csv[rt->ncsv++] = *s;
    return 1;
}

static void s_csv_flush(s_rt *rt)
{
    if (rt->ncsv) /* a write that failed: the close says so */
        trace_sink_samples(rt->L->csv, rt->L->sid, rt->csv, rt->ncsv);
    rt->ncsv = 0;
}

static void s_decide(s_rt *rt, const ctl_meas *m, uint64_t step)
{
    lugre_inputs in;
    if (rt->decide(rt->law, m, &in)) {
        rt->done = 1;
        rt->res->law_done = 1;
        return;
    }
    rt->in = in;
    rt->have = 1;
    rt->base_step = step;
}

static void s_on_samples(void *arg, uint32_t sid, const lugre_sample *s, size_t n)
{
    s_rt *rt = arg;
    double now = lugri_mono_s();
    rt->last_arrival = now;
    /* samples read back with ReadTrace (published before the SUB socket joined, or lost on
     * the way) say nothing about the pacing: the subscriber counts them before it delivers */
    lugre_subscriber_stats st;
    int live = 1;
    if (lugre_subscriber_stats_get(rt->sub, sid, &st) == LUGRE_OK && st.filled > rt->filled_seen) {
        rt->filled_seen = st.filled;
        live = 0;
    }
    for (size_t i = 0; i < n && !rt->done && !rt->over; i++) {
        uint64_t step = (uint64_t)llround(s[i].t / rt->dt);
        if (live && ctl_loop_time(rt->L, now - (rt->clock0 + (double)step * rt->per_step_s)) != 0)
            rt->nomem = 1;
        if (rt->L->csv && !s_csv_keep(rt, &s[i]))
            rt->nomem = 1;
        ctl_meas m;
        ctl_meas_from_sample(&s[i], &m);
        rt->res->samples++;
        rt->res->t_end = m.t;
        s_decide(rt, &m, step); /* the last sample too: the law's figures end there */
        if (m.t >= rt->L->o.duration - 1e-9 * rt->dt) {
            rt->over = 1;
            rt->have = 0; /* but nothing is applied after it */
        }
    }
}

static int s_send(s_rt *rt, char *err, size_t errlen)
{
    ctl_loop *L = rt->L;
    uint64_t eff = 0;
    rt->have = 0;
    int rc = lugre_client_set_inputs(L->c, L->sid, &rt->in, &eff);
    if (rc != LUGRE_OK)
        return ctl_loop_fail(L, "set the inputs", rc, err, errlen);
    uint64_t lag = eff > rt->base_step + 1 ? eff - (rt->base_step + 1) : 0;
    ctl_loop_result *res = rt->res;
    res->inputs_sent++;
    res->lag_hist[lag < 3 ? lag : 3]++;
    if (lag > res->lag_max)
        res->lag_max = lag;
    res->lag_mean += (double)lag;
    return LUGRE_OK;
}

/* Where the session's clock started, in our monotonic seconds: the middle of the Create call
 * (the uncertainty half of it), or the daemon's own epoch when it runs on this host. */
static void s_clock(s_rt *rt, const ctl_loop *L, ctl_loop_result *res)
{
    const lugre_session_detail *d = &L->detail;
    double f = d->info.realtime_factor > 0 ? d->info.realtime_factor : 1.0;
    rt->per_step_s = rt->dt / f;
    rt->clock0 = 0.5 * (L->t_create0 + L->t_create1) - (double)d->info.step_index * rt->per_step_s;
    res->pace_uncertainty_s = 0.5 * (L->t_create1 - L->t_create0);
    if (L->o.same_host && d->info.realtime_epoch_ms > 0) { /* the daemon's own clock */
        rt->clock0 =
            d->info.realtime_epoch_ms / 1e3 - (double)d->info.realtime_epoch_step * rt->per_step_s;
        res->pace_uncertainty_s = 0;
    }
}

/* After a poll that gave got: LUGRE_OK while the stream is healthy, else why not (in err). */
static int s_health(s_rt *rt, int got, char *err, size_t errlen)
{
    ctl_loop *L = rt->L;
    if (got < 0) {
        snprintf(err, errlen, "stream %s: %s", L->stream_ep, lugre_strerror(got));
        return got;
    }
    if (rt->nomem) {
        snprintf(err, errlen, "out of memory");
        return LUGRE_ENOMEM;
    }
    if (lugre_subscriber_down_ms(rt->sub) >= LUGRE_CLIENT_DEAD_AFTER_MS) {
        L->gone = 1; /* the daemon is gone, not the stream misdirected */
        snprintf(err, errlen, LUGRE_STOPPED_ANSWERING, L->o.server);
        return LUGRE_ETIMEOUT;
    }
    if (lugri_mono_s() - rt->last_arrival > S_SILENCE_S) {
        snprintf(err, errlen, "no sample of session %u on %s for %.0f s (is --stream right?)",
                 L->sid, L->stream_ep, S_SILENCE_S);
        return LUGRE_ETIMEOUT;
    }
    return LUGRE_OK;
}

/* Follows the stream until the law is done, the duration is over, Ctrl-C or a failure,
 * sending the inputs decided on each delivery; rc is the subscription's so far. */
static int s_follow(s_rt *rt, int rc, char *err, size_t errlen)
{
    while (rc == LUGRE_OK && !rt->done && !rt->over) {
        if (ctl_loop_interrupted()) {
            rt->res->interrupted = 1;
            break;
        }
        if (rt->have && (rc = s_send(rt, err, errlen)) != LUGRE_OK) {
            if (ctl_loop_interrupted()) {
                rc = LUGRE_OK;
                continue;
            }
            break;
        }
        s_csv_flush(rt); /* after the inputs went out: formatting rows would delay them */
        int got = lugre_subscriber_poll(rt->sub, 100);
        if (got < 0 && ctl_loop_interrupted())
            continue; /* the loop's head says so */
        rc = s_health(rt, got, err, errlen);
    }
    return rc;
}

/* The session stopped, its metrics and the loop's figures read into res. */
static int s_finish(ctl_loop *L, ctl_loop_result *res, int rc, char *err, size_t errlen)
{
    int rc2 = lugre_client_run_stop(L->c, L->sid);
    if (rc == LUGRE_OK && rc2 != LUGRE_OK)
        rc = ctl_loop_fail(L, "stop the session", rc2, err, errlen);
    lugre_session_detail end;
    if (rc == LUGRE_OK) {
        rc2 = lugre_client_get(L->c, L->sid, &end);
        if (rc2 != LUGRE_OK)
            rc = ctl_loop_fail(L, "read the session's metrics", rc2, err, errlen);
        else
            res->metrics = end.metrics;
        res->deadline_misses = end.counters.deadline_misses;
    }
    if (res->inputs_sent)
        res->lag_mean /= (double)res->inputs_sent;
    else
        res->lag_mean = NAN;
    ctl_loop_time_stats(L, &res->pace_median_s, &res->pace_p99_s, &res->pace_max_s);
    return rc;
}

int ctl_loop_realtime(ctl_loop *L, ctl_decide_fn decide, void *law, ctl_loop_result *res, char *err,
                      size_t errlen)
{
    const lugre_session_detail *d = &L->detail;
    s_rt rt = {.L = L, .decide = decide, .law = law, .res = res, .dt = d->info.dt};
    s_clock(&rt, L, res);
    lugre_subscriber_handler h = {.samples = s_on_samples, .arg = &rt};
    lugre_subscriber *sub = NULL;
    if (errlen)
        err[0] = '\0';
    res->lag_mean = 0;
    int rc = lugre_subscriber_new(&sub, L->stream_ep, L->c, &h, L->ctx);
    if (rc != LUGRE_OK) {
        snprintf(err, errlen, "subscribe to %s: %s", L->stream_ep, lugre_strerror(rc));
        return rc;
    }
    rt.sub = sub;
    /* from the first sample: what went out before the SUB socket joined is read back */
    rc = lugre_subscriber_add(sub, L->sid, 0);
    /* the first decision is on the state the session was created in */
    lugre_sample s0;
    ctl_meas m0;
    ctl_sample_from_detail(d, &s0);
    ctl_meas_from_sample(&s0, &m0);
    s_decide(&rt, &m0, d->info.step_index);
    rt.last_arrival = lugri_mono_s();
    rc = s_follow(&rt, rc, err, errlen);
    s_csv_flush(&rt); /* the rows of the last delivery, and of one cut short */
    free(rt.csv);
    if (rc != LUGRE_OK && !*err)
        ctl_loop_fail(L, "follow the stream", rc, err, errlen);
    lugre_subscriber_stats st;
    if (lugre_subscriber_stats_get(sub, L->sid, &st) == LUGRE_OK) {
        res->gaps = st.gaps;
        res->filled = st.filled;
        res->lost = st.lost;
    }
    lugre_subscriber_destroy(&sub);
    if (rc == LUGRE_ETIMEOUT)
        return rc; /* nobody there to stop the session or report its metrics */
    return s_finish(L, res, rc, err, errlen);
}
