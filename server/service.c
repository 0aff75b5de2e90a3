/* service.c: see service.h. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "checkpoint.h"
#include "config.h"
#include "service.h"

double lugre_mono_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

uint64_t lugre_wall_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (uint64_t)ts.tv_sec * 1000u + (uint64_t)ts.tv_nsec / 1000000u;
}

int lugre_service_new(lugre_service **out, const lugre_server_config *cfg, const lugre_log *log,
                      char *err, size_t errlen)
{
    *out = NULL;
    int rc = lugre_config_validate(cfg, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    lugre_service *svc = calloc(1, sizeof *svc);
    if (!svc)
        return LUGRE_ENOMEM;
    svc->cfg = *cfg;
    svc->log = log;
    uint32_t first_id = 1;
    if (cfg->state_dir[0] &&
        (rc = lugre_checkpoint_open(&svc->ckpt, cfg, log, &first_id, err, errlen)) != LUGRE_OK) {
        free(svc);
        return rc;
    }
    rc = lugre_registry_new(&svc->reg, cfg->max_sessions, cfg->max_sessions_per_client, first_id);
    if (rc == LUGRE_OK)
        rc = lugre_retry_cache_new(&svc->retry, cfg->retry_cache_clients,
                                   (size_t)cfg->retry_cache_kib * 1024);
    if (rc != LUGRE_OK) {
        lugre_registry_destroy(&svc->reg);
        lugre_checkpoint_close(&svc->ckpt, NULL);
        free(svc);
        snprintf(err, errlen, "registry or retry cache: %s", lugre_strerror(rc));
        return rc;
    }
    if (svc->ckpt) {
        lugre_persist_load_stats st;
        double t0 = lugre_mono_ms();
        lugre_checkpoint_load(svc->ckpt, svc, &st);
        LOG_INFO(log,
                 "state: %u sessions restored from %s in %.0f ms (%u corrupt moved aside, %u "
                 "left in place); next session id %u",
                 st.loaded, cfg->state_dir, lugre_mono_ms() - t0, st.corrupt, st.skipped,
                 first_id);
    }
    /* a reply is at most a List of every session or a ReadTrace of the largest batch */
    lugre_arena_init(&svc->arena, 0);
    snprintf(svc->pub_endpoint, sizeof svc->pub_endpoint, "%s", cfg->pub_endpoint);
    svc->start_mono_ms = svc->last_expire_mono_ms = lugre_mono_ms();
    *out = svc;
    return LUGRE_OK;
}

void lugre_service_destroy(lugre_service **sp)
{
    if (!sp || !*sp)
        return;
    lugre_service *svc = *sp;
    lugre_checkpoint_close(&svc->ckpt, svc); /* every changed session to disk first */
    lugre_registry_destroy(&svc->reg);
    lugre_retry_cache_destroy(&svc->retry);
    lugre_arena_free(&svc->arena);
    free(svc->sink.buf);
    free(svc);
    *sp = NULL;
}

void lugre_service_set_sink(lugre_service *svc,
                            int (*send)(void *ud, const void *topic, size_t topic_len,
                                        const void *data, size_t len),
                            void *ud)
{
    svc->sink.send = send;
    svc->sink.ud = ud;
}

void lugre_service_touch(lugre_service *svc, lugre_session *s)
{
    if (svc->ckpt)
        lugre_checkpoint_touch(svc->ckpt, s);
}

void lugre_service_drop_session(lugre_service *svc, lugre_session *s)
{
    lugre_session *x = lugre_registry_remove(svc->reg, s->id);
    if (x && x->stream)
        svc->stats.samples_published_gone += x->stream->published;
    lugre_session_destroy(&x);
}

void lugre_service_set_running(lugre_service *svc, lugre_session *s, lugre_run_kind run,
                               uint64_t target)
{
    s->run = run;
    s->run_target = target;
    s->rt_lagging = 0;
    if (run == LUGRE_RUN_REALTIME) {
        s->rt_wall0_ms = lugre_mono_ms();
        s->rt_step0 = lugre_sim_step_index(s->sim);
    }
    lugre_registry_set_active(svc->reg, s, run != LUGRE_RUN_NONE);
}

/* Advances one running session until its target, or until slice_end. Returns the wait (ms)
 * it needs before more work: 0 when it is behind, large when it is done. */
static double s_advance(lugre_service *svc, lugre_session *s, double slice_end)
{
    double now = lugre_mono_ms();
    uint64_t target = s->run_target;
    if (s->run == LUGRE_RUN_REALTIME) {
        uint64_t due = lugre_session_rt_due(s, now);
        if (due < target)
            target = due;
    }
    uint64_t k = 0;
    char err[256];
    while (lugre_sim_step_index(s->sim) < target) {
        lugre_step_out out;
        int rc = lugre_session_step(s, &out, &svc->sink, err, sizeof err);
        if (rc != LUGRE_OK) {
            LOG_WARN(svc->log, "session %u: %s stopped at step %llu: %s", s->id,
                     s->run == LUGRE_RUN_UNTIL ? "run" : "real-time advance",
                     (unsigned long long)lugre_sim_step_index(s->sim), err);
            s->errors++;
            lugre_service_set_running(svc, s, LUGRE_RUN_NONE, UINT64_MAX);
            break;
        }
        if ((++k & 15) == 0 && lugre_mono_ms() >= slice_end)
            break;
    }
    svc->stats.steps += k;
    lugre_service_touch(svc, s);
    lugre_session_flush(s, &svc->sink);
    uint64_t step = lugre_sim_step_index(s->sim);
    if (s->run == LUGRE_RUN_NONE)
        return INFINITY;
    if (step >= s->run_target) {
        LOG_DEBUG(svc->log, "session %u reached step %llu", s->id, (unsigned long long)step);
        lugre_service_set_running(svc, s, LUGRE_RUN_NONE, UINT64_MAX);
        return INFINITY;
    }
    if (s->run == LUGRE_RUN_UNTIL)
        return 0;
    double dt = lugre_sim_opts(s->sim)->dt;
    if (step < target) { /* behind the clock: more than a wall second is worth a warning */
        if (!s->rt_lagging && target - step > (uint64_t)(s->rt_factor / dt) + 1) {
            LOG_WARN(svc->log, "session %u lags real time by %llu steps", s->id,
                     (unsigned long long)(target - step));
            s->rt_lagging = 1;
        }
        return 0;
    }
    now = lugre_mono_ms();
    s->rt_lagging = 0;
    double next_ms = s->rt_wall0_ms + (double)(step + 1 - s->rt_step0) * dt / s->rt_factor * 1e3;
    return next_ms > now ? next_ms - now : 0;
}

int lugre_service_tick(lugre_service *svc, double budget_ms, int max_wait_ms)
{
    double now = lugre_mono_ms();
    if (now - svc->last_expire_mono_ms >= 1000.0) {
        svc->last_expire_mono_ms = now;
        svc->stats.sessions_expired += lugre_registry_expire(svc->reg, lugre_wall_ms(), svc->log);
    }
    double wait = max_wait_ms;
    uint32_t n = lugre_registry_active_count(svc->reg);
    if (n > 0) {
        double per = budget_ms / n;
        for (lugre_session *s = lugre_registry_active(svc->reg), *next; s; s = next) {
            next = s->act_next; /* s may leave the list */
            double w = s_advance(svc, s, lugre_mono_ms() + per);
            if (w < wait)
                wait = w;
        }
    }
    if (svc->ckpt) { /* what time is left of the turn, and at least a little */
        double ck_budget = budget_ms - (lugre_mono_ms() - now);
        int w = lugre_checkpoint_tick(svc->ckpt, svc, ck_budget > 1.0 ? ck_budget : 1.0);
        if (w < wait)
            wait = w;
    }
    if (wait <= 0)
        return 0;
    return (int)ceil(wait);
}
