/* session.c: see session.h. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "session_impl.h"
#include "snapshot.h"

int lugri_session_new(lugri_session **out, uint32_t id, lugre_sim **sim,
                      const lugri_session_opts *o, uint64_t now_ms, char *err, size_t errlen)
{
    *out = NULL;
    lugri_session *s = calloc(1, sizeof *s);
    if (!s)
        return LUGRE_ENOMEM;
    s->id = id;
    s->label = strdup(o->label ? o->label : "");
    int rc = s->label ? LUGRE_OK : LUGRE_ENOMEM;
    if (rc == LUGRE_OK && o->ring_capacity > 0)
        rc = lugri_ring_new(&s->ring, o->ring_capacity);
    if (rc == LUGRE_OK && o->stream_enabled)
        rc = s->ring ? lugri_stream_new(&s->stream, o->batch, 0) : LUGRE_EINVAL;
    if (rc != LUGRE_OK) {
        snprintf(err, errlen, "session: %s", lugre_strerror(rc));
        lugri_session_destroy(&s);
        return rc;
    }
    snprintf(s->preset, sizeof s->preset, "%s", o->preset ? o->preset : "");
    s->created_ms = s->last_used_ms = now_ms;
    s->idle_timeout_s = o->idle_timeout_s;
    s->mode = o->mode;
    s->rt_factor = o->rt_factor > 0 ? o->rt_factor : 1.0;
    s->shared = o->shared;
    s->decimation = o->decimation ? o->decimation : 1;
    s->batch = o->batch ? o->batch : 1;
    s->q.run_target = UINT64_MAX;
    lugri_deadline_init(&s->q.rt_deadline);
    s->sim = *sim;
    *sim = NULL;
    *out = s;
    return LUGRE_OK;
}

int lugri_session_make_sim(lugre_sim **out, const lugre_model *m, const lugre_solver_opts *o,
                           const lugre_sim_saved *sv, char *err, size_t errlen)
{
    int rc = lugre_sim_new(out, m, o, err, errlen);
    if (rc != LUGRE_OK || !sv)
        return rc;
    char why[256];
    rc = lugre_sim_restore(*out, sv, why, sizeof why);
    if (rc == LUGRE_OK)
        return LUGRE_OK;
    lugre_sim_destroy(out);
    snprintf(err, errlen, LUGRI_SESSION_RESTORE_ERR "%s", why);
    return rc == LUGRE_ENOMEM ? LUGRE_ENOMEM : LUGRE_EINVAL;
}

void lugri_session_destroy(lugri_session **sp)
{
    if (!sp || !*sp)
        return;
    lugri_session *s = *sp;
    lugri_budget_release(s->budget, &s->budget_acct, s->budget_bytes);
    lugre_sim_destroy(&s->sim);
    lugri_ring_destroy(&s->ring);
    lugri_stream_destroy(&s->stream);
    free(s->label);
    free(s->last_reply);
    free(s->made_reply);
    free(s);
    *sp = NULL;
}

static void s_record(lugri_session *s, const lugre_step_out *out)
{
    if (s->stream)
        for (unsigned i = 0; i < out->n_events; i++)
            lugri_stream_event(s->stream, &out->events[i], out->step_index);
    if (++s->dec_phase < s->decimation)
        return;
    s->dec_phase = 0;
    const lugre_inputs *in = lugre_sim_inputs(s->sim);
    lugri_ring_sample smp = {
        .col = {out->t, out->s.x, out->s.v, out->s.z, out->s.l, out->y.F, in->vp, in->u},
        .step = out->step_index,
        .version = out->config_version};
    lugri_ring_push(s->ring, &smp);
}

int lugri_session_step(lugri_session *s, lugre_step_out *out, lugri_sink *sink, char *err,
                       size_t errlen)
{
    int rc = lugre_sim_step(s->sim, out, err, errlen);
    if (rc == LUGRE_OK)
        lugri_session_record(s, out, sink);
    return rc;
}

void lugri_session_record(lugri_session *s, const lugre_step_out *out, lugri_sink *sink)
{
    s->steps++;
    if (s->ring) {
        s_record(s, out);
        if (s->stream && lugri_stream_pending(s->stream, s->ring) >= s->stream->batch)
            lugri_session_flush(s, sink);
    }
}

void lugri_session_flush(lugri_session *s, lugri_sink *sink)
{
    if (s->stream)
        s->stream->deadline_misses = s->deadline_misses;
    if (s->stream && s->ring && sink)
        (void)lugri_stream_flush(s->stream, s->ring, s->id, lugre_sim_config_version(s->sim), sink);
}

void lugri_session_set_owner(lugri_session *s, const char *key)
{
    snprintf(s->owner, sizeof s->owner, "%s", key);
}

void lugri_session_count_request(lugri_session *s, uint64_t now_ms)
{
    s->requests++;
    s->last_used_ms = now_ms;
}

void lugri_session_count_error(lugri_session *s)
{
    s->errors++;
}

void lugri_session_count_miss(lugri_session *s)
{
    s->deadline_misses++;
}

void lugri_session_reset(lugri_session *s, double now_mono_ms)
{
    lugre_sim_reset(s->sim);
    lugri_session_forget_reply(s);
    s->dec_phase = 0;
    if (s->q.run == LUGRI_RUN_UNTIL)
        s->q.run = LUGRI_RUN_NONE;
    s->q.rt_step0 = 0;
    s->q.rt_wall0_ms = now_mono_ms;
}

void lugri_session_replace_sim(lugri_session *s, lugre_sim **sim)
{
    lugre_sim_destroy(&s->sim);
    s->sim = *sim;
    *sim = NULL;
    lugri_session_forget_reply(s);
    s->dec_phase = 0;
}

/* Room for len bytes in the cache's buffer (kept between Steps: no allocation once grown). */
static int s_cache_room(lugri_session *s, size_t len)
{
    if (len > s->last_cap) {
        uint8_t *nb = realloc(s->last_reply, len);
        if (!nb) {
            s->has_last = 0;
            return LUGRE_ENOMEM;
        }
        s->last_reply = nb;
        s->last_cap = len;
    }
    return LUGRE_OK;
}

static void s_cache_key(lugri_session *s, uint64_t client_id, uint64_t request_id,
                        uint64_t expected, size_t len)
{
    s->last_len = len;
    s->last_request_id = request_id;
    s->last_expected = expected;
    s->last_client_id = client_id;
    s->has_last = 1;
}

int lugri_session_cache_reply(lugri_session *s, uint64_t client_id, uint64_t request_id,
                              uint64_t expected, const uint8_t *bytes, size_t len)
{
    if (s_cache_room(s, len) != LUGRE_OK)
        return LUGRE_ENOMEM;
    if (len)
        memcpy(s->last_reply, bytes, len);
    s_cache_key(s, client_id, request_id, expected, len);
    return LUGRE_OK;
}

int lugri_session_cache_message(lugri_session *s, uint64_t client_id, uint64_t request_id,
                                uint64_t expected, const ProtobufCMessage *reply)
{
    size_t len = protobuf_c_message_get_packed_size(reply);
    if (s_cache_room(s, len) != LUGRE_OK)
        return LUGRE_ENOMEM;
    if (len)
        len = protobuf_c_message_pack(reply, s->last_reply);
    s_cache_key(s, client_id, request_id, expected, len);
    return LUGRE_OK;
}

const uint8_t *lugri_session_cached_reply(const lugri_session *s, uint64_t client_id,
                                          uint64_t request_id, uint64_t expected, size_t *len)
{
    if (!s->has_last || s->last_client_id != client_id || s->last_request_id != request_id ||
        s->last_expected != expected)
        return NULL;
    *len = s->last_len;
    return s->last_reply ? s->last_reply : (const uint8_t *)"";
}

void lugri_session_forget_reply(lugri_session *s)
{
    s->has_last = 0;
}

int lugri_session_keep_made(lugri_session *s, const lugri_retry_key *k, uint64_t request_hash,
                            const uint8_t *reply, size_t len)
{
    uint8_t *b = malloc(len ? len : 1);
    if (!b)
        return LUGRE_ENOMEM;
    if (len)
        memcpy(b, reply, len);
    free(s->made_reply);
    s->made_reply = b;
    s->made_len = len;
    s->made_key = *k;
    s->made_hash = request_hash;
    s->has_made = 1;
    return LUGRE_OK;
}

uint64_t lugri_session_cost(const lugri_session_opts *o)
{
    uint64_t b = LUGRI_SESSION_SIM_BYTES + sizeof(lugri_session) + LUGRI_SESSION_EXTRA_BYTES;
    if (o->stream_enabled)
        b += sizeof(lugri_stream);
    if (o->ring_capacity > 0)
        b += lugri_ring_bytes_for(o->ring_capacity);
    return b;
}

void lugri_session_hold(lugri_session *s, lugri_budget *b, lugri_budget_acct **acct, uint64_t bytes)
{
    s->budget = b;
    s->budget_acct = *acct;
    s->budget_bytes = bytes;
    *acct = NULL;
}

void lugri_session_to_record(const lugri_session *s, const char *client, lugri_persist_record *r)
{
    memset(r, 0, sizeof *r);
    r->id = s->id;
    r->created_ms = s->created_ms;
    r->last_used_ms = s->last_used_ms;
    r->requests = s->requests;
    r->errors = s->errors;
    r->next_seq = lugri_session_next_seq(s);
    r->dec_phase = s->dec_phase;
    r->run = (uint32_t)s->q.run;
    r->run_target = s->q.run_target;
    snprintf(r->client, sizeof r->client, "%s", client);
    snprintf(r->owner, sizeof r->owner, "%s", s->owner);
    if (s->has_last && s->last_len <= LUGRI_PERSIST_MAX_REPLY) {
        r->has_last = 1;
        r->last_request_id = s->last_request_id;
        r->last_expected = s->last_expected;
        r->last_client_id = s->last_client_id;
        r->last_reply = s->last_reply;
        r->last_len = s->last_len;
    }
    if (s->has_made && s->made_len <= LUGRI_PERSIST_MAX_REPLY) {
        r->has_made = 1;
        r->made_key = s->made_key;
        r->made_hash = s->made_hash;
        r->made_reply = s->made_reply;
        r->made_len = s->made_len;
    }
}

int lugri_session_from_record(lugri_session *s, const lugri_persist_record *r, uint64_t steps,
                              uint64_t now_ms)
{
    s->last_used_ms = now_ms;
    s->steps = steps;
    s->requests = r->requests;
    s->errors = r->errors;
    s->dec_phase = r->dec_phase;
    memcpy(s->owner, r->owner, strlen(r->owner) + 1); /* its length checked by the caller */
    if (s->ring)
        lugri_ring_start_at(s->ring, r->next_seq);
    if (s->stream)
        s->stream->unpublished = r->next_seq;
    if (r->has_last &&
        lugri_session_cache_reply(s, r->last_client_id, r->last_request_id, r->last_expected,
                                  r->last_reply, r->last_len) != LUGRE_OK)
        return LUGRE_ENOMEM;
    if (r->has_made && lugri_session_keep_made(s, &r->made_key, r->made_hash, r->made_reply,
                                               r->made_len) != LUGRE_OK)
        return LUGRE_ENOMEM;
    return LUGRE_OK;
}

uint64_t lugri_session_next_seq(const lugri_session *s)
{
    return s->ring ? s->ring->next_seq : 0;
}

size_t lugri_session_ring_bytes(const lugri_session *s)
{
    return s->ring ? lugri_ring_bytes_for(s->ring->cap) : 0;
}

uint64_t lugri_session_rt_due(const lugri_session *s, double now_mono_ms)
{
    double dt = lugre_sim_opts(s->sim)->dt;
    double elapsed = (now_mono_ms - s->q.rt_wall0_ms) / 1000.0 * s->rt_factor;
    if (!(elapsed > 0))
        return s->q.rt_step0;
    double steps = floor(elapsed / dt + 1e-9);
    if (steps > 9e15)
        steps = 9e15;
    return s->q.rt_step0 + (uint64_t)steps;
}

double lugri_session_rt_deadline_ms(const lugri_session *s, uint64_t step)
{
    double dt = lugre_sim_opts(s->sim)->dt;
    double k =
        step >= s->q.rt_step0 ? (double)(step - s->q.rt_step0) : -(double)(s->q.rt_step0 - step);
    return s->q.rt_wall0_ms + k * dt / s->rt_factor * 1e3;
}

int lugri_session_snapshot(const lugri_session *s, uint8_t **blob, size_t *len)
{
    lugre_sim_saved sv;
    lugre_sim_save(s->sim, &sv);
    lugri_snapshot_meta m;
    memset(&m, 0, sizeof m);
    m.source_id = s->id;
    m.mode = (uint32_t)s->mode;
    m.rt_factor = s->rt_factor;
    m.shared = s->shared != 0;
    m.idle_timeout_s = s->idle_timeout_s;
    m.stream_enabled = s->stream != NULL;
    m.decimation = s->decimation;
    m.batch = s->batch;
    m.ring_capacity = s->ring ? s->ring->cap : 0;
    m.steps = s->steps;
    snprintf(m.label, sizeof m.label, "%s", s->label);
    snprintf(m.preset, sizeof m.preset, "%s", s->preset);
    return lugri_snapshot_encode(&sv, &m, blob, len);
}

lugri_session_sched *lugri_session_sched_of(lugri_session *s)
{
    return &s->q;
}

const lugri_session_sched *lugri_session_sched_get(const lugri_session *s)
{
    return &s->q;
}

lugri_session_marks *lugri_session_marks_of(lugri_session *s)
{
    return &s->marks;
}

const lugri_session_marks *lugri_session_marks_get(const lugri_session *s)
{
    return &s->marks;
}

lugri_session *lugri_session_of_deadline(lugri_deadline *d)
{
    return (lugri_session *)(void *)((char *)d - offsetof(lugri_session, q.rt_deadline));
}

uint32_t lugri_session_id(const lugri_session *s)
{
    return s->id;
}

lugre_sim *lugri_session_sim(const lugri_session *s)
{
    return s->sim;
}

lugri_ring *lugri_session_ring(const lugri_session *s)
{
    return s->ring;
}

lugri_stream *lugri_session_stream(const lugri_session *s)
{
    return s->stream;
}

const char *lugri_session_label(const lugri_session *s)
{
    return s->label;
}

const char *lugri_session_preset(const lugri_session *s)
{
    return s->preset;
}

const char *lugri_session_owner(const lugri_session *s)
{
    return s->owner;
}

int lugri_session_shared(const lugri_session *s)
{
    return s->shared;
}

lugri_session_mode lugri_session_mode_of(const lugri_session *s)
{
    return s->mode;
}

double lugri_session_rt_factor(const lugri_session *s)
{
    return s->rt_factor;
}

uint64_t lugri_session_created_ms(const lugri_session *s)
{
    return s->created_ms;
}

uint64_t lugri_session_last_used_ms(const lugri_session *s)
{
    return s->last_used_ms;
}

uint32_t lugri_session_idle_timeout_s(const lugri_session *s)
{
    return s->idle_timeout_s;
}

uint64_t lugri_session_steps(const lugri_session *s)
{
    return s->steps;
}

uint64_t lugri_session_requests(const lugri_session *s)
{
    return s->requests;
}

uint64_t lugri_session_errors(const lugri_session *s)
{
    return s->errors;
}

uint64_t lugri_session_deadline_misses(const lugri_session *s)
{
    return s->deadline_misses;
}

int lugri_session_has_made(const lugri_session *s)
{
    return s->has_made;
}
