/* service.c: see service.h. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "checkpoint.h"
#include "config.h"
#include "service.h"

/* The session's scheduling part (session.h), which the timer work and registry.c write. */
static lugri_session_sched *s_q(lugri_session *s)
{
    return lugri_session_sched_of(s);
}

/* The memory budget from cfg (auto: budget.h's default), with the daemon's own share taken:
 * the retry cache at its ceiling. svc->cfg gets the limits as resolved (Hello, Stats). */
static int s_budget_new(lugri_service *svc, char *err, size_t errlen)
{
    lugre_server_config *c = &svc->cfg;
    const char *src = "--memory-limit";
    if (c->memory_limit == LUGRE_MEMORY_AUTO)
        c->memory_limit = lugri_budget_default_limit("/proc", "/sys/fs/cgroup", &src);
    if (c->memory_limit_per_client == LUGRE_MEMORY_AUTO)
        c->memory_limit_per_client = c->memory_limit / 2;
    if (c->memory_limit && c->memory_limit_per_client > c->memory_limit)
        c->memory_limit_per_client = c->memory_limit;
    int rc = lugri_budget_new(&svc->budget, c->memory_limit, c->memory_limit_per_client);
    if (rc != LUGRE_OK) {
        snprintf(err, errlen, "memory budget: %s", lugre_strerror(rc));
        return rc;
    }
    char total[32], per[32], why[256];
    lugri_budget_format(total, sizeof total, c->memory_limit);
    lugri_budget_format(per, sizeof per, c->memory_limit_per_client);
    if (!c->memory_limit)
        LOG_INFO(svc->log, "memory budget: no limit (--memory-limit 0%s)",
                 src[0] == '-' ? "" : ": neither memory.max nor MemTotal could be read");
    else
        LOG_INFO(svc->log, "memory budget: %s in all (%s), %s per client", total,
                 src[0] == '-' ? "--memory-limit" : src,
                 c->memory_limit_per_client ? per : "no limit");
    /* the daemon's own buffers, at their ceilings: the retry cache and BatchStep's outputs */
    uint64_t own = lugri_retry_cache_ceiling(svc->retry) + LUGRI_SERVICE_BATCH_OUTS_BYTES;
    if (lugri_budget_reserve_daemon(svc->budget, own,
                                    "the retry cache (--retry-cache-kib) and BatchStep's buffer",
                                    why, sizeof why) != LUGRE_OK) {
        snprintf(err, errlen, "--memory-limit %s leaves no room for the daemon's own buffers: %s",
                 total, why);
        return LUGRE_EINVAL;
    }
    lugri_stream_admit_init(&svc->subscribers, svc->budget, &svc->stats.conn,
                            c->stream_queue_bytes);
    return LUGRE_OK;
}

int lugri_service_new(lugri_service **out, const lugre_server_config *cfg, const lugri_log *log,
                      char *err, size_t errlen)
{
    *out = NULL;
    int rc = lugri_config_validate(cfg, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    lugri_service *svc = calloc(1, sizeof *svc);
    if (!svc)
        return LUGRE_ENOMEM;
    svc->cfg = *cfg;
    svc->log = log;
    uint32_t first_id = 1;
    if (cfg->state_dir[0] &&
        (rc = lugri_checkpoint_open(&svc->ckpt, cfg, log, &first_id, err, errlen)) != LUGRE_OK) {
        free(svc);
        return rc;
    }
    rc = lugri_registry_new(&svc->reg, cfg->max_sessions, cfg->max_sessions_per_client, first_id);
    if (rc == LUGRE_OK)
        rc = lugri_retry_cache_new(&svc->retry, cfg->retry_cache_clients,
                                   (size_t)cfg->retry_cache_kib * 1024);
    if (rc != LUGRE_OK)
        snprintf(err, errlen, "registry or retry cache: %s", lugre_strerror(rc));
    else if ((rc = lugri_workers_new(&svc->workers, cfg->batch_threads, err, errlen)) == LUGRE_OK &&
             err[0])
        LOG_WARN(log, "--batch-threads: %s", err);
    if (rc == LUGRE_OK)
        rc = s_budget_new(svc, err, errlen);
    if (rc != LUGRE_OK) {
        lugri_budget_destroy(&svc->budget);
        lugri_retry_cache_destroy(&svc->retry);
        lugri_registry_destroy(&svc->reg);
        lugri_checkpoint_close(&svc->ckpt, NULL);
        free(svc);
        return rc;
    }
    svc->scope = (lugri_checkpoint_scope){
        .cfg = &svc->cfg, .reg = svc->reg, .retry = svc->retry, .log = log, .budget = svc->budget};
    if (svc->ckpt) {
        lugri_persist_load_stats st;
        double t0 = lugri_mono_ms();
        lugri_checkpoint_load(svc->ckpt, &svc->scope, &st);
        LOG_INFO(log,
                 "state: %u sessions restored from %s in %.0f ms (%u corrupt moved aside, %u "
                 "left in place); next session id %u",
                 st.loaded, cfg->state_dir, lugri_mono_ms() - t0, st.corrupt, st.skipped, first_id);
    }
    /* a reply is at most a List of every session or a ReadTrace of the largest batch */
    lugri_arena_init(&svc->arena, 0);
    snprintf(svc->pub_endpoint, sizeof svc->pub_endpoint, "%s", cfg->pub_endpoint);
    svc->start_mono_ms = svc->last_expire_mono_ms = lugri_mono_ms();
    svc->batch_outs_bytes = LUGRI_SERVICE_BATCH_OUTS_BYTES;
    if (lugri_fit_jobs_new(&svc->fit_jobs, cfg->fit_jobs, cfg->fit_jobs_per_client,
                           cfg->fit_keep_seconds, cfg->fit_orphan_seconds) != LUGRE_OK)
        LOG_WARN(log, "fit jobs: out of memory; Fit requests are refused");
    *out = svc;
    return LUGRE_OK;
}

int lugri_service_close_state(lugri_service *svc)
{
    return svc ? lugri_checkpoint_close(&svc->ckpt, &svc->scope) : LUGRE_OK;
}

void lugri_service_destroy(lugri_service **sp)
{
    if (!sp || !*sp)
        return;
    lugri_service *svc = *sp;
    lugri_checkpoint_close(&svc->ckpt, &svc->scope); /* every changed session to disk first */
    lugri_registry_destroy(&svc->reg); /* the sessions give their bytes back to the budget */
    lugri_retry_cache_destroy(&svc->retry);
    lugri_fit_jobs_destroy(&svc->fit_jobs); /* cancels and joins the fit threads */
    lugri_workers_destroy(&svc->workers);
    free(svc->batch_outs);
    lugri_budget_destroy(&svc->budget);
    lugri_arena_free(&svc->arena);
    free(svc->sink.buf);
    free(svc);
    *sp = NULL;
}

void lugri_service_set_sink(lugri_service *svc,
                            int (*send)(void *ud, const void *topic, size_t topic_len,
                                        const void *data, size_t len),
                            void *ud)
{
    svc->sink.send = send;
    svc->sink.ud = ud;
}

void lugri_service_touch(lugri_service *svc, lugri_session *s)
{
    if (svc->ckpt)
        lugri_checkpoint_touch(svc->ckpt, s);
}

void lugri_service_drop_session(lugri_service *svc, lugri_session *s)
{
    if (s_q(s)->run == LUGRI_RUN_UNTIL)
        lugri_session_flush(s, &svc->sink); /* what its last slices recorded */
    lugri_session *x = lugri_registry_remove(svc->reg, lugri_session_id(s));
    if (x && lugri_session_stream(x))
        svc->stats.samples_published_gone += lugri_session_stream(x)->published;
    lugri_session_destroy(&x);
}

static int64_t s_ns(double ms)
{
    return (int64_t)llround(ms * 1e6);
}

void lugri_service_set_sched_hooks(lugri_service *svc, const lugri_sched_hooks *h)
{
    if (h)
        svc->sched = *h;
    else
        memset(&svc->sched, 0, sizeof svc->sched);
}

static double s_now(const lugri_service *svc)
{
    return svc->sched.now_ms ? svc->sched.now_ms(svc->sched.ud) : lugri_mono_ms();
}

static void s_event(const lugri_service *svc, lugri_sched_event ev, const lugri_session *s)
{
    if (svc->sched.event)
        svc->sched.event(svc->sched.ud, ev, s);
}

void lugri_service_set_running(lugri_service *svc, lugri_session *s, lugri_run_kind run,
                               uint64_t target)
{
    if (s_q(s)->run == LUGRI_RUN_UNTIL && run != LUGRI_RUN_UNTIL)
        lugri_session_flush(s, &svc->sink); /* its slices publish every run_slice_ms */
    lugri_registry_set_running(svc->reg, s, run, target);
}

/* A session that stopped stepping on its own: logged and counted, then it is stopped. */
static void s_step_failed(lugri_service *svc, lugri_session *s, const char *err)
{
    LOG_WARN(svc->log, "session %u: %s stopped at step %llu: %s", lugri_session_id(s),
             s_q(s)->run == LUGRI_RUN_UNTIL ? "run" : "real-time advance",
             (unsigned long long)lugre_sim_step_index(lugri_session_sim(s)), err);
    lugri_session_count_error(s);
    lugri_service_set_running(svc, s, LUGRI_RUN_NONE, UINT64_MAX);
}

/* One slice of a Run: steps until its target, or until slice_end (at least one step; the
 * clock is read after every step, a step being far longer than a clock read). What it
 * recorded is published when the Run ends, or when the session last published run_slice_ms
 * ago: a lone Run publishes full batches, as it did with one slice per turn. Returns the wait
 * (ms) it needs before more work: 0 when work is left, INFINITY when it is done. */
static double s_advance(lugri_service *svc, lugri_session *s, double slice_end)
{
    uint64_t k = 0;
    char err[256];
    double now = 0;
    while (lugre_sim_step_index(lugri_session_sim(s)) < s_q(s)->run_target) {
        lugre_step_out out;
        if (lugri_session_step(s, &out, &svc->sink, err, sizeof err) != LUGRE_OK) {
            s_step_failed(svc, s, err);
            break;
        }
        k++;
        if ((now = s_now(svc)) >= slice_end)
            break;
    }
    svc->stats.steps += k;
    svc->stats.batch_slices++;
    lugri_service_touch(svc, s);
    int done = s_q(s)->run == LUGRI_RUN_NONE ||
               lugre_sim_step_index(lugri_session_sim(s)) >= s_q(s)->run_target;
    if (done || now - s_q(s)->bat_flush_ms >= svc->cfg.run_slice_ms || now < s_q(s)->bat_flush_ms) {
        lugri_session_flush(s, &svc->sink);
        s_q(s)->bat_flush_ms = now;
    }
    if (s_q(s)->run == LUGRI_RUN_NONE)
        return INFINITY;
    if (done) {
        LOG_DEBUG(svc->log, "session %u reached step %llu", lugri_session_id(s),
                  (unsigned long long)lugre_sim_step_index(lugri_session_sim(s)));
        lugri_service_set_running(svc, s, LUGRI_RUN_NONE, UINT64_MAX);
        return INFINITY;
    }
    return 0;
}

/* One visit of a real-time session whose next step is due: the steps the clock asks for, at
 * least one and then until share_end, published together at the end of the visit (on time
 * that is one step, published as soon as it is taken). A step finished after its successor
 * was due is a deadline miss: counted, never hidden by slowing the session's clock. Then the
 * session goes back into the heap at its next step's deadline. */
static void s_rt_visit(lugri_service *svc, lugri_session *s, double share_end)
{
    uint64_t k = 0, step = lugre_sim_step_index(lugri_session_sim(s));
    char err[256];
    s_event(svc, LUGRI_SCHED_RT_VISIT, s);
    while (step < s_q(s)->run_target) {
        double now = s_now(svc);
        if (lugri_session_rt_deadline_ms(s, step + 1) > now || (k > 0 && now >= share_end))
            break;
        lugre_step_out out;
        if (lugri_session_step(s, &out, &svc->sink, err, sizeof err) != LUGRE_OK) {
            s_step_failed(svc, s, err);
            break;
        }
        k++;
        step = lugre_sim_step_index(lugri_session_sim(s));
        if (s_now(svc) > lugri_session_rt_deadline_ms(s, step + 1)) {
            lugri_session_count_miss(s);
            svc->stats.deadline_misses++;
        }
    }
    svc->stats.steps += k;
    lugri_session_flush(s, &svc->sink);
    if (k)
        lugri_service_touch(svc, s);
    if (s_q(s)->run != LUGRI_RUN_REALTIME)
        return; /* it failed */
    if (step >= s_q(s)->run_target) {
        LOG_DEBUG(svc->log, "session %u reached step %llu", lugri_session_id(s),
                  (unsigned long long)step);
        lugri_service_set_running(svc, s, LUGRI_RUN_NONE, UINT64_MAX);
        return;
    }
    double now = s_now(svc);
    uint64_t due = lugri_session_rt_due(s, now);
    double per_s = lugre_sim_opts(lugri_session_sim(s))->dt / lugri_session_rt_factor(s);
    if (due > step + 1 && (double)(due - step) * per_s > 1.0) {
        if (!s_q(s)->rt_lagging)
            LOG_WARN(svc->log,
                     "session %u lags real time by %llu steps (%llu deadline misses so far)",
                     lugri_session_id(s), (unsigned long long)(due - step),
                     (unsigned long long)lugri_session_deadline_misses(s));
        s_q(s)->rt_lagging = 1;
    } else if (due <= step) {
        s_q(s)->rt_lagging = 0;
    }
    lugri_registry_schedule(svc->reg, s, s_ns(lugri_session_rt_deadline_ms(s, step + 1)));
}

/* Every real-time session due at the start of the turn gets one visit, in deadline order,
 * with an equal share of the budget: a session that cannot keep up still takes a step per
 * turn but never starves the others. */
static void s_rt_turn(lugri_service *svc, double budget_ms)
{
    double now = s_now(svc);
    int64_t now_ns = s_ns(now), due;
    lugri_session *batch = NULL, **tail = &batch, *s;
    uint32_t n = 0;
    while ((s = lugri_registry_next_due(svc->reg, &due)) && due <= now_ns) {
        lugri_registry_unschedule(svc->reg, s);
        s_q(s)->rt_visit_next = NULL;
        *tail = s;
        tail = &s_q(s)->rt_visit_next;
        n++;
    }
    double share = n ? budget_ms / n : 0;
    for (lugri_session *next; batch; batch = next) {
        next = s_q(batch)->rt_visit_next;
        s_q(batch)->rt_visit_next = NULL;
        s_rt_visit(svc, batch, s_now(svc) + share);
    }
}

int64_t lugri_service_next_deadline_ns(const lugri_service *svc)
{
    int64_t due;
    return lugri_registry_next_due(svc->reg, &due) ? due : -1;
}

/* Real time first: before every batch slice, the real-time sessions due by now get their
 * visit. */
static void s_rt_check(lugri_service *svc, double budget_ms)
{
    s_event(svc, LUGRI_SCHED_RT_CHECK, NULL);
    int64_t due = lugri_service_next_deadline_ns(svc);
    if (due >= 0 && (double)due / 1e6 <= s_now(svc))
        s_rt_turn(svc, budget_ms);
}

void lugri_service_realtime_due(lugri_service *svc)
{
    s_rt_check(svc, svc->cfg.run_slice_ms);
}

int lugri_service_tick(lugri_service *svc, double budget_ms, int max_wait_ms)
{
    double now = lugri_mono_ms();
    if (now - svc->last_expire_mono_ms >= 1000.0) {
        svc->last_expire_mono_ms = now;
        svc->stats.sessions_expired += lugri_registry_expire(svc->reg, lugri_wall_ms(), svc->log);
    }
    double wait = max_wait_ms;
    s_rt_turn(svc, budget_ms);
    /* then batch work: Runs in short slices, round robin over the clients, for up to
     * budget_ms; a waiting request ends the turn (the loop answers it and comes back), but
     * not before one slice, so that batch work moves however busy the sockets are */
    double end = s_now(svc) + budget_ms;
    for (uint32_t k = 0; lugri_registry_batch_count(svc->reg) > 0; k++) {
        if (k > 0 && s_now(svc) >= end)
            break;
        if (k > 0 && svc->sched.pending && svc->sched.pending(svc->sched.ud)) {
            svc->stats.batch_yields++;
            s_event(svc, LUGRI_SCHED_YIELD, NULL);
            break;
        }
        s_rt_check(svc, budget_ms);
        lugri_session *s = lugri_registry_batch_next(svc->reg);
        if (!s)
            break; /* the real-time visits ended the last Run (a solver failure's stop) */
        /* a slice also yields at the next real-time deadline */
        double slice_end = s_now(svc) + LUGRI_BATCH_SLICE_MS;
        int64_t rt_next = lugri_service_next_deadline_ns(svc);
        if (rt_next >= 0 && (double)rt_next / 1e6 < slice_end)
            slice_end = (double)rt_next / 1e6;
        s_event(svc, LUGRI_SCHED_SLICE, s);
        (void)s_advance(svc, s, slice_end);
    }
    if (lugri_registry_batch_count(svc->reg) > 0)
        wait = 0;
    if (svc->ckpt) { /* what time is left of the turn, and at least a little */
        double ck_budget = budget_ms - (lugri_mono_ms() - now);
        int w = lugri_checkpoint_tick(svc->ckpt, &svc->scope, ck_budget > 1.0 ? ck_budget : 1.0);
        if (w < wait)
            wait = w;
    }
    int64_t due = lugri_service_next_deadline_ns(svc);
    if (due >= 0) {
        double w = (double)due / 1e6 - s_now(svc);
        if (w < wait)
            wait = w;
    }
    if (wait <= 0)
        return 0;
    return (int)ceil(wait);
}
