/* monitor.c: following sessions for `lugre monitor`. List finds the sessions (named ones as
 * they appear, or every one, new ones too); each is followed through the subscriber from its
 * first sample (or its current end with from_now), so what the ring still holds is read back
 * with ReadTrace and nothing is lost while the ring holds it. A session that has been quiet
 * for a while has its ring read to the end: the last samples before a pause may have been
 * published before our subscription reached the server, and no later batch would reveal the
 * gap. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "clock.h"
#include "monitor.h"

#define S_SERIES_CAP 2048 /* points per plot window */

static void s_note(mon *m, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void s_note(mon *m, const char *fmt, ...)
{
    if (!m->o.note)
        return;
    char msg[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    m->o.note(m->o.note_arg, msg);
}

static mon_sess *s_find(mon *m, uint32_t id)
{
    for (size_t i = 0; i < m->n; i++)
        if (m->s[i].id == id)
            return &m->s[i];
    return NULL;
}

/* ---- subscriber callbacks ---------------------------------------------------------------- */

static void s_on_samples(void *arg, uint32_t id, const lugre_sample *x, size_t n)
{
    mon *m = arg;
    mon_sess *s = s_find(m, id);
    if (!s || n == 0)
        return;
    if (!s->have) {
        s->first = x[0];
        s->sticking = fabs(x[0].v) < s->v_stick;
        s->phase_since = x[0].t;
    }
    s->have = 1;
    for (size_t i = 0; i < n; i++) {
        if (x[i].t < s->last.t) { /* a Reset or Restore: the phase starts afresh */
            s->sticking = fabs(x[i].v) < s->v_stick;
            s->phase_since = x[i].t;
        }
        s->last.t = x[i].t;
        mon_series_push(&s->series, &x[i]);
        /* stick and slip by the metrics' own threshold, from the samples: the same count
         * whether they came on the stream or were read back from the ring */
        int stick = fabs(x[i].v) < s->v_stick;
        if (stick != s->sticking) {
            if (stick)
                s->sticks++;
            else
                s->slips++;
            s->sticking = stick;
            s->phase_since = x[i].t;
        }
    }
    s->last = x[n - 1];
    s->samples += n;
    m->samples += n;
    s->last_data_wall = m->last_sample_wall = lugri_mono_s();
    if (m->rec)
        mon_record_samples(m->rec, id, x, n);
}

#define S_GAP_NOTES 5 /* gaps told one by one per session; the rest only in the summary */

static void s_on_gap(void *arg, uint32_t id, uint64_t from, uint64_t to, uint64_t lost)
{
    mon *m = arg;
    mon_sess *s = s_find(m, id);
    if (!s || ++s->gap_notes > S_GAP_NOTES + 1)
        return;
    if (s->gap_notes == S_GAP_NOTES + 1) {
        s_note(m, "session %u: more gaps; the summary counts them", (unsigned)id);
        return;
    }
    uint64_t got = to - from >= lost ? to - from - lost : 0;
    if (lost)
        s_note(m,
               "session %u: gap [%llu, %llu): %llu samples read back, %llu no longer in the "
               "ring (lost)",
               (unsigned)id, (unsigned long long)from, (unsigned long long)to,
               (unsigned long long)got, (unsigned long long)lost);
    else
        s_note(m, "session %u: gap [%llu, %llu) filled from the ring", (unsigned)id,
               (unsigned long long)from, (unsigned long long)to);
}

/* ---- following ---------------------------------------------------------------------------- */

static void s_refresh_stats(mon *m, mon_sess *s)
{
    if (s->state != MON_WAITING) /* added to the subscriber */
        lugre_subscriber_stats_get(m->sub, s->id, &s->st);
}

/* Reads the session's ring to its end; classifies a failure. */
static void s_catch_up(mon *m, mon_sess *s)
{
    s->last_catch_up_wall = lugri_mono_s();
    int rc = lugre_subscriber_catch_up(m->sub, s->id);
    if (rc == LUGRE_ESTATE) {
        s->state = MON_NO_TRACE; /* keeps no ring: nothing to read, and nothing streams */
        s_note(m,
               "session %u keeps no trace (created without --stream or --ring): not "
               "followed",
               (unsigned)s->id);
    } else if (rc == LUGRE_ENOTFOUND) {
        s->state = MON_GONE;
        s_note(m, "session %u is gone", (unsigned)s->id);
    }
    s_refresh_stats(m, s);
}

/* The oldest sample the session's ring still holds (0 when it keeps none): what left the
 * ring before the monitor began is not lost to it, only what it misses afterwards. */
static uint64_t s_oldest(mon *m, uint32_t id)
{
    lugre_sample one;
    lugre_trace tr;
    memset(&tr, 0, sizeof tr);
    tr.samples = &one;
    tr.cap = 1;
    return lugre_client_read_trace(m->c, id, 0, 1, &tr) == LUGRE_OK ? tr.oldest_seq : 0;
}

static void s_follow(mon *m, mon_sess *s, const lugre_session_info *info)
{
    lugre_session_detail d;
    int rc = lugre_client_get(m->c, s->id, &d);
    if (rc != LUGRE_OK)
        return; /* destroyed since the List, or no answer: the next List tells */
    s->info = d.info;
    s->info_wall = lugri_mono_s();
    s->v_stick = d.model.p.v_stick > 0 ? d.model.p.v_stick : d.model.p.vs / 2;
    if (m->rec)
        mon_record_session(m->rec, &d);
    uint64_t from = m->o.from_now ? d.counters.next_seq : s_oldest(m, s->id);
    if (lugre_subscriber_add(m->sub, s->id, from) != LUGRE_OK)
        return;
    s->state = MON_FOLLOWING;
    s->last_data_wall = lugri_mono_s();
    s_note(m, "following session %u (%s, %s, %s, step %llu)", (unsigned)s->id,
           info->label[0] ? info->label : "no label", info->preset[0] ? info->preset : "paper-fig4",
           info->mode == LUGRE_MODE_REALTIME ? "realtime" : "lockstep",
           (unsigned long long)info->step_index);
    s_catch_up(m, s);
}

static mon_sess *s_add(mon *m, uint32_t id)
{
    if (m->n == MON_MAX_SESSIONS) {
        if (!m->skipped)
            s_note(m, "more than %d sessions: the others are not followed", MON_MAX_SESSIONS);
        m->skipped = 1;
        return NULL;
    }
    mon_sess *s = &m->s[m->n];
    memset(s, 0, sizeof *s);
    if (mon_series_init(&s->series, S_SERIES_CAP, m->o.window) != LUGRE_OK)
        return NULL;
    s->id = id;
    s->state = MON_WAITING;
    m->n++;
    return s;
}

int mon_init(mon *m, lugre_client *c, void *zmq_ctx, const mon_opts *o, mon_record *rec, char *err,
             size_t errlen)
{
    memset(m, 0, sizeof *m);
    m->o = *o;
    m->c = c;
    m->rec = rec;
    lugre_subscriber_handler h = {.samples = s_on_samples, .gap = s_on_gap, .arg = m};
    int rc = lugre_subscriber_new(&m->sub, o->stream, c, &h, zmq_ctx);
    if (rc != LUGRE_OK) {
        snprintf(err, errlen, "stream %s: %s", o->stream, lugre_strerror(rc));
        return rc;
    }
    for (size_t i = 0; i < o->n_ids; i++)
        if (!s_find(m, o->ids[i]) && !s_add(m, o->ids[i])) {
            snprintf(err, errlen, "out of memory");
            return LUGRE_ENOMEM;
        }
    return LUGRE_OK;
}

int mon_discover(mon *m, char *err, size_t errlen)
{
    lugre_session_info *v = NULL;
    size_t n = 0;
    int rc = lugre_client_list(m->c, &v, &n);
    if (rc != LUGRE_OK) {
        const lugre_client_error *e = lugre_client_last_error(m->c);
        snprintf(err, errlen, "list: %s", *e->message ? e->message : lugre_strerror(rc));
        return rc;
    }
    for (size_t i = 0; i < m->n; i++) {
        mon_sess *s = &m->s[i];
        const lugre_session_info *found = NULL;
        for (size_t k = 0; k < n && !found; k++)
            if (v[k].id == s->id)
                found = &v[k];
        if (found) {
            s->info = *found;
            s->info_wall = lugri_mono_s();
            if (s->state == MON_WAITING)
                s_follow(m, s, found);
        } else if (s->state == MON_FOLLOWING || s->state == MON_NO_TRACE) {
            s->state = MON_GONE;
            s_note(m, "session %u is gone", (unsigned)s->id);
        }
    }
    if (m->o.n_ids == 0)
        for (size_t k = 0; k < n; k++) {
            if (s_find(m, v[k].id))
                continue;
            mon_sess *s = s_add(m, v[k].id);
            if (!s)
                break;
            s->info = v[k];
            s->info_wall = lugri_mono_s();
            s_follow(m, s, &v[k]);
        }
    free(v);
    return LUGRE_OK;
}

int mon_poll(mon *m, int timeout_ms)
{
    int rc = lugre_subscriber_poll(m->sub, timeout_ms);
    if (lugre_subscriber_down_ms(m->sub) > 0)
        return rc < 0 ? rc : LUGRE_OK; /* no ring to read while the daemon is away */
    double now = lugri_mono_s();
    for (size_t i = 0; i < m->n; i++) {
        mon_sess *s = &m->s[i];
        if (s->state != MON_FOLLOWING)
            continue;
        if (now - s->last_data_wall >= m->o.quiet_s && now - s->last_catch_up_wall >= m->o.quiet_s)
            s_catch_up(m, s);
        else
            s_refresh_stats(m, s);
    }
    return rc < 0 ? rc : LUGRE_OK;
}

void mon_finish(mon *m)
{
    if (lugre_subscriber_down_ms(m->sub) > 0)
        return; /* no ring to read */
    for (size_t i = 0; i < m->n; i++)
        if (m->s[i].state == MON_FOLLOWING)
            s_catch_up(m, &m->s[i]);
}

int mon_all_gone(const mon *m)
{
    if (m->o.n_ids == 0 || m->n == 0)
        return 0;
    for (size_t i = 0; i < m->n; i++)
        if (m->s[i].state != MON_GONE)
            return 0;
    return 1;
}

void mon_totals(const mon *m, lugre_subscriber_stats *tot)
{
    memset(tot, 0, sizeof *tot);
    for (size_t i = 0; i < m->n; i++) {
        const lugre_subscriber_stats *st = &m->s[i].st;
        tot->batches += st->batches;
        tot->delivered += st->delivered;
        tot->duplicates += st->duplicates;
        tot->gaps += st->gaps;
        tot->filled += st->filled;
        tot->lost += st->lost;
        tot->malformed += st->malformed;
        tot->fill_errors += st->fill_errors;
    }
}

void mon_fini(mon *m)
{
    lugre_subscriber_destroy(&m->sub);
    for (size_t i = 0; i < m->n; i++)
        mon_series_free(&m->s[i].series);
    m->n = 0;
}
