/* handlers_batch.c: BatchStep, many sessions stepped in one request. Each item is a Step of
 * its own (lugri_h_step_apply: the exactly-once cache, expected_step, count, inputs), checked and
 * applied alone, with its own result or error in one reply.
 *
 * Exactly once per session: the whole reply goes into the retry cache like any
 * state-changing reply (clients with a client_id); besides, every applied item leaves in its
 * session the bytes of the Reply a Step would have got (with the batch's request_id), so a
 * retried batch whose reply was lost (no client_id, the entry pushed out, a restart) replays
 * that item instead of stepping it again, as a retried Step does. The batch's shape is
 * checked first: no items, a session named twice, or more steps in all than
 * max_steps_per_request refuse the whole batch; an item's own error (unknown session, another
 * owner's, wrong expected_step, a solver failure, the time budget spent) is its result alone. */
#include <stdlib.h>
#include <string.h>

#include "handlers.h"

static void *s_arena_alloc(void *a, size_t size)
{
    return lugri_arena_alloc(a, size);
}

static void s_arena_free(void *a, void *p)
{
    (void)a, (void)p; /* freed with the arena */
}

static int s_by_id(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

static int s_check_shape(lugri_service *svc, lugri_call *call, const Lugre__V1__BatchStep *b)
{
    uint32_t max = svc->cfg.max_steps_per_request;
    if (b->n_steps == 0)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "steps",
                                "a BatchStep needs at least one item");
    if (b->n_steps > max)
        return lugri_reply_fail(call->rb, LUGRE_ELIMIT, "steps",
                                "%zu items exceed max_steps_per_request %u", b->n_steps, max);
    uint32_t *ids = lugri_arena_calloc(call->arena, b->n_steps, sizeof *ids);
    if (!ids)
        return lugri_reply_fail(call->rb, LUGRE_ENOMEM, NULL, "out of memory");
    uint64_t total = 0;
    for (size_t i = 0; i < b->n_steps; i++) {
        total += b->steps[i]->count;
        ids[i] = b->steps[i]->session_id;
    }
    if (total > max)
        return lugri_reply_fail(call->rb, LUGRE_ELIMIT, "steps",
                                "the items ask for %llu steps in all; max_steps_per_request is %u",
                                (unsigned long long)total, max);
    qsort(ids, b->n_steps, sizeof *ids, s_by_id);
    for (size_t i = 1; i < b->n_steps; i++)
        if (ids[i] == ids[i - 1] && ids[i] != 0)
            return lugri_reply_fail(call->rb, LUGRE_EINVAL, "steps",
                                    "session %u appears more than once (one item per session)",
                                    ids[i]);
    return LUGRE_OK;
}

/* What dispatch checks for a Step, for one item: the session exists and the caller may drive
 * it. Counts the item as a request to the session. */
static int s_resolve(lugri_service *svc, lugri_call *sub, uint32_t sid)
{
    if (sid == 0)
        return lugri_reply_fail(sub->rb, LUGRE_EINVAL, "session_id",
                                "batch_step: session_id is required (ids start at 1)");
    lugri_session *s = lugri_registry_get(svc->reg, sid);
    if (!s)
        return lugri_reply_fail(sub->rb, LUGRE_ENOTFOUND, "session_id",
                                "batch_step: no session %u (destroyed, expired or never created)",
                                sid);
    if (sub->owner[0] && !s->shared && s->owner[0] && strcmp(s->owner, sub->owner) != 0)
        return lugri_reply_fail(sub->rb, LUGRE_EPERM, "session_id",
                                "batch_step: session %u belongs to key %.8s... and was not "
                                "created shared",
                                s->id, s->owner);
    s->requests++;
    s->last_used_ms = lugri_wall_ms();
    sub->session = s;
    return LUGRE_OK;
}

static Lugre__V1__Error *s_error_copy(lugri_arena *a, const lugri_reply_buf *rb)
{
    Lugre__V1__Error *e = LUGRI_ARENA_NEW(a, Lugre__V1__Error);
    if (!e)
        return NULL;
    *e = rb->error;
    e->message = lugri_arena_strdup(a, rb->message);
    e->field = lugri_arena_strdup(a, rb->field);
    return e->message && e->field ? e : NULL;
}

/* One item; NULL when out of memory. */
static Lugre__V1__BatchStepResult *s_item(lugri_service *svc, lugri_call *call,
                                          const Lugre__V1__Step *st, double deadline)
{
    lugri_reply_buf rb;
    lugri_reply_init(&rb, call->req->request_id);
    lugri_call sub = {.req = call->req,
                      .rb = &rb,
                      .arena = call->arena,
                      .client = call->client,
                      .owner = call->owner};
    int rc = s_resolve(svc, &sub, st->session_id);
    if (rc == LUGRE_OK && lugri_mono_ms() > deadline)
        rc = lugri_reply_fail(&rb, LUGRE_ELIMIT, NULL,
                              "the request's time budget of %g ms ran out before this item "
                              "(--max-step-ms); not applied",
                              svc->cfg.max_step_ms);
    else if (rc == LUGRE_OK)
        rc = lugri_h_step_apply(svc, &sub, st, deadline);
    lugri_session *s = sub.session;
    if (s) {
        lugri_service_touch(svc, s);
        if (rc != LUGRE_OK)
            s->errors++;
    }
    if (rc != LUGRE_OK)
        svc->stats.errors++; /* dispatch counts only the batch's own code, which is OK */
    Lugre__V1__BatchStepResult *r = LUGRI_ARENA_NEW(call->arena, Lugre__V1__BatchStepResult);
    if (!r)
        return NULL;
    lugre__v1__batch_step_result__init(r);
    r->session_id = st->session_id;
    if (sub.raw) { /* a retry of an applied item: its first reply, decoded into the arena */
        ProtobufCAllocator al = {s_arena_alloc, s_arena_free, call->arena};
        Lugre__V1__Reply *old = lugre__v1__reply__unpack(&al, sub.raw_len, sub.raw);
        if (!old)
            return NULL;
        if (old->error && old->error->code != LUGRE__V1__ERROR_CODE__OK)
            r->error = old->error;
        else
            r->step = old->step;
        return r;
    }
    if (sub.cache_step && s) /* applied: what a Step would have got, for retries */
        (void)lugri_session_cache_message(s, call->req->client_id, call->req->request_id,
                                          sub.cache_expected, &rb.reply.base);
    if (rc != LUGRE_OK)
        r->error = s_error_copy(call->arena, &rb);
    else
        r->step = rb.reply.step;
    return r->error || r->step ? r : NULL;
}

int lugri_h_batch_step(lugri_service *svc, lugri_call *call)
{
    const Lugre__V1__BatchStep *b = call->req->batch_step;
    int rc = s_check_shape(svc, call, b);
    if (rc != LUGRE_OK)
        return rc;
    Lugre__V1__BatchStepReply *r = LUGRI_ARENA_NEW(call->arena, Lugre__V1__BatchStepReply);
    Lugre__V1__BatchStepResult **v = lugri_arena_calloc(call->arena, b->n_steps, sizeof *v);
    if (!r || !v)
        return lugri_reply_fail(call->rb, LUGRE_ENOMEM, NULL, "out of memory building the reply");
    lugre__v1__batch_step_reply__init(r);
    double deadline = lugri_mono_ms() + svc->cfg.max_step_ms; /* one budget for the batch */
    for (size_t i = 0; i < b->n_steps; i++) {
        if (!(v[i] = s_item(svc, call, b->steps[i], deadline)))
            return lugri_reply_fail(call->rb, LUGRE_ENOMEM, NULL,
                                    "out of memory building the reply (the items before %zu "
                                    "were applied; a retry replays them)",
                                    i);
        if (v[i]->error)
            r->failed++;
    }
    r->n_results = b->n_steps;
    r->results = v;
    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_BATCH_STEP;
    call->rb->reply.batch_step = r;
    return LUGRE_OK;
}
