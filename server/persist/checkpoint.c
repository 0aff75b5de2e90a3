/* checkpoint.c: see checkpoint.h. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "checkpoint.h"
#include "clock.h"
#include "codec.h"
#include "log_limit.h"
#include "snapshot.h"

#define TIME_CHECK_EVERY 8 /* sessions encoded between two looks at the clock */

struct lugri_checkpoint {
    lugri_persist *persist; /* owned */
    const lugri_log *log;
    double interval_ms;
    double next_due_ms;
    /* DIR/ids refused (a Create on a full disk asks again each time): one line per interval */
    lugri_log_limit ids_log;
    uint32_t *dirty; /* ids marked since they were last encoded, oldest first */
    size_t ndirty, capdirty;
    /* the pass under way */
    int in_pass;     /* 1: encoding; 2: waiting for the writer */
    size_t pass_end; /* entries of dirty[] this pass covers */
    size_t pass_pos;
    uint32_t pass_sessions, pass_turns;
    double pass_start_ms, pass_encode_ms, pass_max_turn_ms;
    uint64_t retry_gen; /* the retry cache's generation last handed to the writer */
    lugri_checkpoint_stats st;
};

/* The retry cache to DIR/retry when it changed (or its last write failed), after the session
 * files queued so far: so a Create, Destroy or Step retried after a restart is answered from
 * it, not applied again. */
static void s_save_retry(lugri_checkpoint *ck, const lugri_checkpoint_scope *sc)
{
    if (!sc->retry)
        return;
    uint64_t gen = lugri_retry_cache_generation(sc->retry);
    if (gen == ck->retry_gen && !lugri_persist_retry_failed(ck->persist))
        return;
    uint8_t *payload;
    size_t len;
    int rc = lugri_retry_cache_encode(sc->retry, &payload, &len);
    if (rc == LUGRE_OK) {
        rc = lugri_persist_put_retry(ck->persist, payload, len);
        free(payload);
    }
    if (rc != LUGRE_OK) {
        LOG_ERROR(ck->log, "state: the retry cache not saved: %s", lugre_strerror(rc));
        return;
    }
    ck->retry_gen = gen;
}

static void s_load_retry(lugri_checkpoint *ck, const lugri_checkpoint_scope *sc)
{
    uint8_t *file;
    const uint8_t *payload;
    size_t len;
    if (!sc->retry || lugri_persist_read_retry(ck->persist, &file, &payload, &len) != 1)
        return;
    if (lugri_retry_cache_decode(sc->retry, payload, len, lugri_codec_reply_names) != LUGRE_OK)
        lugri_persist_reject_retry(ck->persist, "malformed payload");
    free(file);
    lugri_retry_stats rs;
    lugri_retry_cache_stats(sc->retry, &rs);
    LOG_INFO(ck->log, "state: the latest replies of %u clients restored for their retries",
             rs.clients);
    ck->retry_gen = lugri_retry_cache_generation(sc->retry);
}

/* ---- sessions to files ---------------------------------------------------------------- */

int lugri_checkpoint_encode(const lugri_session *s, uint8_t **out, size_t *len)
{
    uint8_t *blob = NULL;
    size_t blen = 0;
    int rc = lugri_session_snapshot(s, &blob, &blen);
    if (rc != LUGRE_OK)
        return rc;
    lugri_persist_record r;
    lugri_session_to_record(s, lugri_registry_client_key(s), &r);
    r.snapshot = blob;
    r.snapshot_len = blen;
    rc = lugri_persist_encode(&r, out, len);
    free(blob);
    return rc;
}

/* ---- files to sessions ---------------------------------------------------------------- */

#define FAIL(...)                                                                                  \
    do {                                                                                           \
        snprintf(err, errlen, __VA_ARGS__);                                                        \
        return LUGRE_EINVAL;                                                                       \
    } while (0)

/* The record and the snapshot inside it decoded and checked against each other and against
 * what is loaded (id: the session the file is named for, 0 for any). */
static int s_decode(const lugri_checkpoint_scope *sc, uint32_t id, const uint8_t *buf, size_t len,
                    lugri_persist_record *r, lugre_sim_saved *sv, lugri_snapshot_meta *m, char *err,
                    size_t errlen)
{
    if (lugri_persist_decode(buf, len, r, err, errlen) != LUGRE_OK)
        return LUGRE_EINVAL;
    if (id && r->id != id)
        FAIL("the file of session %u holds session %u", id, r->id);
    if (lugri_snapshot_decode(r->snapshot, r->snapshot_len, sv, m, err, errlen) != LUGRE_OK)
        return LUGRE_EINVAL;
    if (m->source_id != r->id)
        FAIL("the snapshot inside is of session %u, not %u", m->source_id, r->id);
    if (r->dec_phase >= m->decimation)
        FAIL("decimation phase %u of %u", r->dec_phase, m->decimation);
    if (lugri_registry_get(sc->reg, r->id))
        FAIL("session %u is already loaded", r->id);
    if (strlen(r->owner) >= LUGRI_SESSION_OWNER_LEN)
        FAIL("an owner key of %zu bytes", strlen(r->owner));
    /* kept replies are sent as they are to a retry: each must answer its request */
    if (r->has_last && !lugri_codec_reply_names(r->last_reply, r->last_len, r->last_request_id))
        FAIL("the reply kept for a retry is not a Reply to request %llu",
             (unsigned long long)r->last_request_id);
    if (r->has_made && !lugri_codec_reply_names(r->made_reply, r->made_len, r->made_key.request_id))
        FAIL("the Create reply kept is not a Reply to request %llu",
             (unsigned long long)r->made_key.request_id);
    return LUGRE_OK;
}

/* The session's options from its snapshot, held to this daemon's limits (they may have changed
 * since). */
static void s_opts(const lugre_server_config *c, const lugri_snapshot_meta *m, lugre_sim_saved *sv,
                   lugri_session_opts *so)
{
    *so = (lugri_session_opts){
        .label = m->label,
        .preset = m->preset,
        .mode = m->mode ? LUGRI_SESSION_REALTIME : LUGRI_SESSION_LOCKSTEP,
        .rt_factor = m->rt_factor,
        .shared = (int)m->shared,
        .idle_timeout_s = m->idle_timeout_s,
        .stream_enabled = (int)m->stream_enabled,
        .decimation = m->decimation,
        .batch = m->batch < c->max_samples_per_batch ? m->batch : c->max_samples_per_batch,
        .ring_capacity =
            m->ring_capacity < c->max_ring_capacity ? m->ring_capacity : c->max_ring_capacity};
    if (so->stream_enabled && so->ring_capacity < so->batch)
        so->ring_capacity = so->batch;
    if (sv->opts.max_internal_steps > (long)c->max_internal_steps)
        sv->opts.max_internal_steps = (long)c->max_internal_steps;
}

/* The session made from the saved simulator, its memory held in the budget (a budget smaller
 * than what the state dir holds: the session stays on disk, unloaded). */
static int s_make(const lugri_checkpoint_scope *sc, const lugri_persist_record *r,
                  const lugre_sim_saved *sv, const lugri_session_opts *so, lugri_session **out,
                  char *err, size_t errlen)
{
    uint64_t cost = lugri_session_cost(so);
    lugri_budget_acct *acct = NULL;
    int rc = lugri_budget_reserve(sc->budget, r->client, cost, "the session", &acct, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    lugre_sim *sim = NULL;
    char serr[256];
    rc = lugri_session_make_sim(&sim, &sv->model, &sv->opts, sv, serr, sizeof serr);
    if (rc != LUGRE_OK)
        lugri_budget_release(sc->budget, &acct, cost);
    if (rc == LUGRE_ENOMEM)
        return rc;
    if (rc != LUGRE_OK) /* the file's fault either way ("simulator: snapshot: ..." a restore) */
        FAIL("simulator: %s", serr);
    if (!lugre_sim_exact(sim))
        LOG_WARN(sc->log,
                 "session %u: checkpoint restored not bit for bit: %s; it continues from its "
                 "checkpoint (docs/state.md)",
                 r->id, lugre_inexact_text(lugre_sim_inexact(sim)));
    rc = lugri_session_new(out, r->id, &sim, so, r->created_ms, err, errlen);
    if (rc != LUGRE_OK) {
        lugri_budget_release(sc->budget, &acct, cost);
        lugre_sim_destroy(&sim);
        return rc == LUGRE_EINVAL ? LUGRE_EINVAL : rc;
    }
    lugri_session_hold(*out, sc->budget, &acct, cost);
    return LUGRE_OK;
}

/* The session as its file left it (marks, counters, kept replies) in the registry, running
 * again when it was; on failure it is destroyed. */
static int s_register(const lugri_checkpoint_scope *sc, const lugri_persist_record *r,
                      uint64_t steps, lugri_session *s, char *err, size_t errlen)
{
    lugri_session_marks *mk = lugri_session_marks_of(s);
    mk->saved = 1;
    mk->on_disk = 1; /* it was read from its file */
    mk->disk_step = lugre_sim_step_index(lugri_session_sim(s));
    /* a restart counts as a use: clients get to reconnect */
    if (lugri_session_from_record(s, r, steps, lugri_wall_ms()) != LUGRE_OK) {
        lugri_session_destroy(&s);
        return LUGRE_ENOMEM;
    }
    int rc = lugri_registry_add(sc->reg, s, r->client, err, errlen);
    if (rc != LUGRE_OK) {
        lugri_session_destroy(&s);
        return rc == LUGRE_EINVAL ? LUGRE_EINTERNAL : rc;
    }
    /* DIR/retry (loaded first) may predate this file: a retry of the Create is answered */
    if (r->has_made && sc->retry)
        (void)lugri_retry_cache_offer(sc->retry, &r->made_key, r->made_hash, r->made_reply,
                                      r->made_len);
    uint64_t step = lugre_sim_step_index(lugri_session_sim(s));
    if (r->run == LUGRI_RUN_UNTIL && r->run_target > step)
        lugri_registry_set_running(sc->reg, s, LUGRI_RUN_UNTIL, r->run_target);
    else if (r->run == LUGRI_RUN_REALTIME && r->run_target > step)
        lugri_registry_set_running(sc->reg, s, LUGRI_RUN_REALTIME, r->run_target);
    return LUGRE_OK;
}

int lugri_checkpoint_restore(const lugri_checkpoint_scope *sc, uint32_t id, const uint8_t *buf,
                             size_t len, char *err, size_t errlen)
{
    lugri_persist_record r;
    lugre_sim_saved sv;
    lugri_snapshot_meta m;
    int rc = s_decode(sc, id, buf, len, &r, &sv, &m, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    lugri_session_opts so;
    s_opts(sc->cfg, &m, &sv, &so);
    lugri_session *s = NULL;
    if ((rc = s_make(sc, &r, &sv, &so, &s, err, errlen)) != LUGRE_OK)
        return rc;
    return s_register(sc, &r, m.steps, s, err, errlen);
}

/* ---- open, load, close ---------------------------------------------------------------- */

int lugri_checkpoint_open(lugri_checkpoint **out, const lugre_server_config *cfg,
                          const lugri_log *log, uint32_t *first_id, char *err, size_t errlen)
{
    *out = NULL;
    lugri_checkpoint *ck = calloc(1, sizeof *ck);
    if (!ck)
        return LUGRE_ENOMEM;
    ck->log = log;
    ck->interval_ms = cfg->checkpoint_interval_s * 1e3;
    lugri_log_limit_init(&ck->ids_log, LUGRI_PERSIST_LOG_EVERY_MS);
    int rc = lugri_persist_open(&ck->persist, cfg->state_dir, log, err, errlen);
    if (rc != LUGRE_OK) {
        free(ck);
        return rc;
    }
    int status;
    uint64_t ids = lugri_persist_ids(ck->persist, &status);
    uint64_t above = (uint64_t)lugri_persist_max_name_id(ck->persist) + 1;
    uint64_t first = ids > above ? ids : above;
    if (status < 0) { /* what was handed out is unknown: leave a wide berth */
        first += 1u << 20;
        LOG_WARN(log, "state: the id counter was lost; new ids start at %llu",
                 (unsigned long long)(first <= UINT32_MAX ? first : UINT32_MAX));
    }
    *first_id = first <= UINT32_MAX ? (uint32_t)first : UINT32_MAX;
    *out = ck;
    return LUGRE_OK;
}

static void s_removed(void *ud, lugri_session *s)
{
    lugri_checkpoint *ck = ud;
    lugri_session_marks_of(s)->dirty = 0;
    (void)lugri_persist_remove(ck->persist, lugri_session_id(s));
}

static int s_reserve(void *ud, uint32_t next_id, uint64_t *limit)
{
    lugri_checkpoint *ck = ud;
    uint64_t want = (uint64_t)next_id + LUGRI_CHECKPOINT_ID_BLOCK;
    if (want > (uint64_t)UINT32_MAX + 1)
        want = (uint64_t)UINT32_MAX + 1;
    char err[256];
    if (lugri_persist_write_ids(ck->persist, want, err, sizeof err) != LUGRE_OK) {
        uint64_t more = 0;
        if (lugri_log_limit_fail(&ck->ids_log, lugri_mono_ms(), &more))
            LOG_ERROR(ck->log,
                      "%s: DIR/ids not written, so no new block of session ids (Creates "
                      "refused) until it can be; %llu refused since the last report, reported at "
                      "most every %d s",
                      err, (unsigned long long)more, LUGRI_PERSIST_LOG_EVERY_MS / 1000);
        return LUGRE_EIO;
    }
    (void)lugri_log_limit_ok(&ck->ids_log, NULL); /* the writer says "writing again" */
    *limit = want;
    return LUGRE_OK;
}

/* The load's context: the scope, and the ids the memory budget left on disk (for one line). */
typedef struct s_load_ctx {
    const lugri_checkpoint_scope *sc;
    uint32_t over; /* sessions left on disk for the budget */
    char ids[512]; /* their ids, as many as fit */
    size_t ids_len;
} s_load_ctx;

static int s_load_one(void *ud, uint32_t id, const uint8_t *buf, size_t len, char *err,
                      size_t errlen)
{
    s_load_ctx *x = ud;
    int rc = lugri_checkpoint_restore(x->sc, id, buf, len, err, errlen);
    if (rc == LUGRE_ELIMIT && strncmp(err, "memory budget", 13) == 0) {
        x->over++;
        if (x->ids_len + 16 < sizeof x->ids)
            x->ids_len += (size_t)snprintf(x->ids + x->ids_len, sizeof x->ids - x->ids_len, "%s%u",
                                           x->over > 1 ? " " : "", id);
        else if (x->ids_len + 4 < sizeof x->ids && x->ids[x->ids_len - 1] != '.')
            x->ids_len += (size_t)snprintf(x->ids + x->ids_len, 5, " ...");
    }
    return rc;
}

int lugri_checkpoint_load(lugri_checkpoint *ck, const lugri_checkpoint_scope *sc,
                          lugri_persist_load_stats *st)
{
    s_load_retry(ck, sc); /* first: a session file's newer Create entry goes over it */
    s_load_ctx x = {.sc = sc};
    int rc = lugri_persist_load(ck->persist, s_load_one, &x, st);
    if (x.over)
        LOG_WARN(sc->log,
                 "state: %u sessions stay on disk unloaded, past the memory budget "
                 "(--memory-limit, --memory-limit-per-client; loaded in id order, nothing "
                 "deleted): %s",
                 x.over, x.ids);
    lugri_registry_hooks h = {.removed = s_removed,
                              .reserve = s_reserve,
                              .ud = ck,
                              .limit = lugri_registry_peek_id(sc->reg)};
    lugri_registry_set_hooks(sc->reg, &h);
    ck->next_due_ms = lugri_mono_ms() + ck->interval_ms;
    return rc;
}

#define S_REPORT_MAX 8 /* sessions named in the last line; the others are counted */

/* The last lines: what is on disk, session by session where it is not their latest state.
 * Returns the sessions whose latest state is not there. */
static uint32_t s_report(lugri_checkpoint *ck, const lugri_checkpoint_scope *sc, int ids_ok)
{
    char line[2048];
    size_t o = 0;
    uint32_t total = 0, on_disk = 0, behind = 0, named = 0;
    size_t cur = 0;
    for (lugri_session *s; (s = lugri_registry_next(sc->reg, &cur)) != NULL;) {
        const lugri_session_marks *mk = lugri_session_marks_get(s);
        uint32_t id = lugri_session_id(s);
        total++;
        on_disk += mk->on_disk != 0;
        uint64_t step = lugre_sim_step_index(lugri_session_sim(s));
        int whole = mk->on_disk && mk->disk_err == 0 && !mk->dirty && mk->disk_step == step;
        if (whole)
            continue;
        behind++;
        const char *why = mk->disk_err ? strerror(mk->disk_err) : "not written";
        char item[256];
        if (!mk->on_disk)
            snprintf(item, sizeof item, "; session %u not saved: %s", id, why);
        else if (mk->disk_step != step)
            snprintf(item, sizeof item, "; session %u saved at step %llu, not %llu (%s)", id,
                     (unsigned long long)mk->disk_step, (unsigned long long)step, why);
        else
            snprintf(item, sizeof item,
                     "; session %u saved at step %llu without its later changes "
                     "(%s)",
                     id, (unsigned long long)step, why);
        LOG_ERROR(ck->log, "state: %s", item + 2);
        if (named++ < S_REPORT_MAX && o < sizeof line)
            o += (size_t)snprintf(line + o, sizeof line - o, "%s", item);
    }
    if (named > S_REPORT_MAX && o < sizeof line)
        snprintf(line + o, sizeof line - o, "; and %u more", named - S_REPORT_MAX);
    if (o >= sizeof line)
        o = sizeof line - 1;
    line[o] = '\0';
    if (behind == 0 && ids_ok)
        LOG_INFO(ck->log, "state: %u of %u sessions saved in %s", on_disk, total,
                 lugri_persist_dir(ck->persist));
    else
        LOG_ERROR(ck->log, "state: %u of %u sessions saved in %s%s%s", on_disk, total,
                  lugri_persist_dir(ck->persist), line, ids_ok ? "" : "; the id counter not saved");
    return behind;
}

int lugri_checkpoint_close(lugri_checkpoint **ckp, const lugri_checkpoint_scope *sc)
{
    if (!ckp || !*ckp)
        return LUGRE_OK;
    lugri_checkpoint *ck = *ckp;
    int rc = LUGRE_OK;
    if (sc && sc->reg) {
        lugri_checkpoint_flush(ck, sc);
        uint64_t next = lugri_registry_peek_id(sc->reg);
        char err[256];
        if (next == 0)
            next = (uint64_t)UINT32_MAX + 1; /* exhausted */
        int ids_ok = lugri_persist_write_ids(ck->persist, next, err, sizeof err) == LUGRE_OK;
        if (!ids_ok)
            LOG_ERROR(ck->log, "%s", err);
        lugri_registry_set_hooks(sc->reg, NULL);
        if (s_report(ck, sc, ids_ok) > 0 || !ids_ok)
            rc = LUGRE_EIO;
    }
    lugri_persist_close(&ck->persist);
    free(ck->dirty);
    free(ck);
    *ckp = NULL;
    return rc;
}

/* ---- marking and passes --------------------------------------------------------------- */

static void s_write_now(lugri_checkpoint *ck, lugri_session *s)
{
    uint8_t *file;
    size_t len;
    int rc = lugri_checkpoint_encode(s, &file, &len);
    if (rc == LUGRE_OK)
        rc = lugri_persist_put_tagged(ck->persist, lugri_session_id(s),
                                      lugre_sim_step_index(lugri_session_sim(s)), file, len);
    if (rc != LUGRE_OK) {
        LOG_ERROR(ck->log, "state: session %u not saved: %s", lugri_session_id(s),
                  lugre_strerror(rc));
        lugri_session_marks_of(s)->disk_err = rc == LUGRE_ENOMEM ? ENOMEM : EIO;
    }
    lugri_session_marks_of(s)->saved = 1;
}

void lugri_checkpoint_touch(lugri_checkpoint *ck, lugri_session *s)
{
    /* a new session: on disk within the writer's latency, not an interval */
    if (!lugri_session_marks_of(s)->saved) {
        s_write_now(ck, s);
        return;
    }
    if (lugri_session_marks_of(s)->dirty)
        return;
    if (ck->ndirty == ck->capdirty) {
        size_t nc = ck->capdirty ? ck->capdirty * 2 : 256;
        uint32_t *nd = realloc(ck->dirty, nc * sizeof *nd);
        if (!nd)
            return; /* stays unmarked: the next change marks it again */
        ck->dirty = nd;
        ck->capdirty = nc;
    }
    ck->dirty[ck->ndirty++] = lugri_session_id(s);
    lugri_session_marks_of(s)->dirty = 1;
}

/* Encodes and queues dirty[pass_pos..pass_end) until done or past the deadline (<= 0: none).
 * Returns 1 when the pass has no more to encode. */
static int s_encode_some(lugri_checkpoint *ck, const lugri_checkpoint_scope *sc, double deadline)
{
    unsigned k = 0;
    while (ck->pass_pos < ck->pass_end) {
        lugri_session *s = lugri_registry_get(sc->reg, ck->dirty[ck->pass_pos++]);
        if (!s || !lugri_session_marks_of(s)->dirty)
            continue; /* destroyed, or already written */
        uint8_t *file;
        size_t len;
        int rc = lugri_checkpoint_encode(s, &file, &len);
        lugri_session_marks_of(s)->dirty = 0;
        lugri_session_marks_of(s)->saved = 1;
        if (rc != LUGRE_OK) {
            LOG_ERROR(ck->log, "state: session %u not saved: %s", lugri_session_id(s),
                      lugre_strerror(rc));
            continue;
        }
        if (lugri_persist_put_tagged(ck->persist, lugri_session_id(s),
                                     lugre_sim_step_index(lugri_session_sim(s)), file,
                                     len) == LUGRE_OK) {
            ck->pass_sessions++;
        } else { /* out of memory for the queue: said, and tried again at the next pass */
            LOG_ERROR(ck->log, "state: session %u not queued for writing", lugri_session_id(s));
            lugri_session_marks_of(s)->dirty = 1;
        }
        if (deadline > 0 && ++k % TIME_CHECK_EVERY == 0 && lugri_mono_ms() >= deadline)
            break;
    }
    if (ck->pass_pos < ck->pass_end)
        return 0;
    /* the entries this pass covered are done; later marks move to the front */
    if (ck->ndirty > ck->pass_end)
        memmove(ck->dirty, ck->dirty + ck->pass_end,
                (ck->ndirty - ck->pass_end) * sizeof *ck->dirty);
    ck->ndirty -= ck->pass_end;
    ck->pass_end = ck->pass_pos = 0;
    return 1;
}

/* What the writer made of the files handed to it, onto the sessions (those since destroyed
 * are skipped): the state dir's truth that Get, Stats and the last lines tell. */
static void s_take_outcomes(lugri_checkpoint *ck, const lugri_checkpoint_scope *sc)
{
    lugri_persist_outcome o[64];
    size_t n;
    while ((n = lugri_persist_outcomes(ck->persist, o, 64)) > 0)
        for (size_t i = 0; i < n; i++) {
            lugri_session *s = lugri_registry_get(sc->reg, o[i].id);
            if (!s)
                continue;
            lugri_session_marks *mk = lugri_session_marks_of(s);
            mk->disk_err = o[i].err;
            if (o[i].err == 0) {
                mk->on_disk = 1;
                mk->disk_step = o[i].tag;
            }
        }
}

uint32_t lugri_checkpoint_unsaved(lugri_checkpoint *ck, const lugri_checkpoint_scope *sc)
{
    if (!ck || !sc || !sc->reg)
        return 0;
    s_take_outcomes(ck, sc);
    uint32_t n = 0;
    size_t cur = 0;
    for (lugri_session *s; (s = lugri_registry_next(sc->reg, &cur)) != NULL;)
        n += lugri_session_marks_get(s)->disk_err != 0;
    return n;
}

static void s_retry_failed(lugri_checkpoint *ck, const lugri_checkpoint_scope *sc)
{
    s_take_outcomes(ck, sc);
    uint32_t ids[64];
    size_t n;
    while ((n = lugri_persist_failed(ck->persist, ids, 64)) > 0)
        for (size_t i = 0; i < n; i++) {
            lugri_session *s = lugri_registry_get(sc->reg, ids[i]);
            if (s)
                lugri_checkpoint_touch(ck, s);
        }
}

int lugri_checkpoint_tick(lugri_checkpoint *ck, const lugri_checkpoint_scope *sc, double budget_ms)
{
    double now = lugri_mono_ms();
    if (ck->in_pass == 2) { /* the writer has the files */
        if (lugri_persist_busy(ck->persist))
            return 5;
        ck->in_pass = 0;
        ck->st.last_total_ms = now - ck->pass_start_ms;
        lugri_persist_stats ps;
        lugri_persist_stats_get(ck->persist, &ps);
        int big = ck->st.last_total_ms > 1000 || ck->st.last_sessions >= 1000;
        LUGRI_LOG(ck->log, big ? LUGRE_LOG_INFO : LUGRE_LOG_DEBUG,
                  "checkpoint: %u sessions in %.1f ms (loop %.2f ms over %u turns, longest "
                  "%.2f ms)",
                  ck->st.last_sessions, ck->st.last_total_ms, ck->st.last_encode_ms,
                  ck->st.last_turns, ck->st.last_max_turn_ms);
    }
    if (ck->in_pass == 0) {
        if (now < ck->next_due_ms) {
            double w = ck->next_due_ms - now;
            return w > 1e6 ? 1000000 : (int)ceil(w);
        }
        s_retry_failed(ck, sc);
        ck->next_due_ms = now + ck->interval_ms;
        if (ck->ndirty == 0) {
            s_save_retry(ck, sc); /* a Create alone marks no session: written at once */
            return (int)ceil(ck->interval_ms);
        }
        ck->in_pass = 1;
        ck->pass_end = ck->ndirty;
        ck->pass_pos = 0;
        ck->pass_sessions = ck->pass_turns = 0;
        ck->pass_start_ms = now;
        ck->pass_encode_ms = ck->pass_max_turn_ms = 0;
    }
    double t0 = lugri_mono_ms();
    int done = s_encode_some(ck, sc, t0 + budget_ms);
    double took = lugri_mono_ms() - t0;
    ck->pass_turns++;
    ck->pass_encode_ms += took;
    if (took > ck->pass_max_turn_ms)
        ck->pass_max_turn_ms = took;
    if (!done)
        return 0;
    s_save_retry(ck, sc);
    ck->in_pass = 2;
    ck->st.passes++;
    ck->st.sessions_written += ck->pass_sessions;
    ck->st.last_sessions = ck->pass_sessions;
    ck->st.last_encode_ms = ck->pass_encode_ms;
    ck->st.last_max_turn_ms = ck->pass_max_turn_ms;
    ck->st.last_turns = ck->pass_turns;
    return 5;
}

void lugri_checkpoint_flush(lugri_checkpoint *ck, const lugri_checkpoint_scope *sc)
{
    s_retry_failed(ck, sc);
    if (ck->in_pass != 1) {
        ck->pass_pos = 0;
        ck->pass_end = ck->ndirty;
    } else {
        ck->pass_end = ck->ndirty; /* extend the pass under way to every mark */
    }
    ck->pass_sessions = 0;
    s_encode_some(ck, sc, 0);
    s_save_retry(ck, sc);
    ck->in_pass = 0;
    lugri_persist_drain(ck->persist);
    ck->st.sessions_written += ck->pass_sessions;
    s_take_outcomes(ck, sc);
}

void lugri_checkpoint_stats_get(const lugri_checkpoint *ck, lugri_checkpoint_stats *out)
{
    *out = ck->st;
}

uint64_t lugri_checkpoint_write_errors(lugri_checkpoint *ck)
{
    if (!ck)
        return 0;
    lugri_persist_stats ps;
    lugri_persist_stats_get(ck->persist, &ps);
    return ps.write_errors;
}
