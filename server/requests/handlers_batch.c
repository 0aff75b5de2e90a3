/* handlers_batch.c: BatchStep, many sessions stepped in one request. Each item is a Step of
 * its own (step_apply.h: the exactly-once cache, expected_step, count, inputs), checked and
 * applied alone, with its own result or error in one reply.
 *
 * The items' steps are taken on the batch threads (workers.h, --batch-threads), each session
 * by one thread, in passes: every item with steps left takes up to its share of a bounded
 * buffer of step outputs, then the loop's thread records them (ring, stream, events) in item
 * order. A session's bits do not depend on the thread that stepped it (sim/ is pure). With
 * real-time sessions running, a pass also ends at the next real-time deadline, and the
 * sessions due get their visits between passes (real time first: docs/scheduling.md); the
 * items are not running sessions, so none of them is stepped by both.
 *
 * Exactly once per session: the whole reply goes into the retry cache like any
 * state-changing reply (clients with a client_id); besides, every applied item leaves in its
 * session the bytes of the Reply a Step would have got (with the batch's request_id), so a
 * retried batch whose reply was lost (no client_id, the entry pushed out, a restart) replays
 * that item instead of stepping it again, as a retried Step does. The batch's shape is
 * checked first: no items, a session named twice, or more steps in all than
 * max_steps_per_request refuse the whole batch; an item's own error (unknown session, another
 * owner's, wrong expected_step, a solver failure, the time budget spent) is its result alone. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "handlers.h"
#include "step_apply.h"
#include "workers.h"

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

typedef enum s_fate {
    S_STEP = 0,     /* checked: to step */
    S_ANSWERED,     /* its result is made (an error of the checks, or a replay) */
    S_NOT_STARTED,  /* the time budget ran out before its turn: nothing applied */
    S_INPUTS_FAILED /* the simulator refused its inputs: nothing applied */
} s_fate;

/* One item on its way through the passes. */
typedef struct s_item {
    const Lugre__V1__Step *st;
    size_t res; /* its result's index in the reply */
    lugri_session *s;
    s_fate fate;
    lugri_step_plan plan;
    int started;         /* inputs set: the item counts as applied */
    int finished;        /* no steps left to take, or stopped */
    int rc;              /* what stopped it */
    uint32_t done;       /* steps taken */
    uint32_t quota, got; /* this pass: steps it may take, steps it took (outs[out0..]) */
    size_t out0;
    lugre_step_out last;
    lugri_step_events ev;
    char err[256];
} s_item;

typedef struct s_batch {
    lugri_service *svc;
    s_item *items; /* the items that passed their checks (the others are answered) */
    size_t n, cap;
    size_t *todo; /* the items with steps left, this pass */
    lugre_step_out *outs;
    double deadline;
    double pass_end; /* real time first: a pass ends by the next real-time deadline */
    unsigned pass;
} s_batch;

/* On a batch thread: one item's steps of this pass. Touches only its session's simulator and
 * its own slots. */
static void s_compute(void *ctx, size_t k)
{
    s_batch *b = ctx;
    s_item *it = &b->items[b->todo[k]];
    lugre_sim *sim = lugri_session_sim(it->s);
    it->got = 0;
    if (k > 0 && lugri_mono_ms() >= b->pass_end)
        return; /* its turn in the next pass, after the real-time sessions due */
    if (!it->started) {
        /* the batch's first item always starts, as a Step always takes its first step: a
         * budget spent on the checks alone would leave a batch that can never progress */
        if ((b->pass > 0 || k > 0) && lugri_mono_ms() > b->deadline) {
            it->fate = S_NOT_STARTED;
            it->finished = 1;
            return;
        }
        if (it->plan.has_inputs && (it->rc = lugre_sim_set_inputs(sim, &it->plan.in, it->err,
                                                                  sizeof it->err)) != LUGRE_OK) {
            it->fate = S_INPUTS_FAILED;
            it->finished = 1;
            return;
        }
        it->started = 1;
    }
    while (it->got < it->quota) {
        if (lugri_step_budget_spent(it->done, b->deadline, b->svc->cfg.max_step_ms, it->err,
                                    sizeof it->err)) {
            it->rc = LUGRE_ELIMIT;
            break;
        }
        it->rc = lugre_sim_step(sim, &b->outs[it->out0 + it->got], it->err, sizeof it->err);
        if (it->rc != LUGRE_OK)
            break;
        it->got++;
        it->done++;
        if (lugri_mono_ms() >= b->pass_end)
            break;
    }
    if (it->rc != LUGRE_OK || it->done == it->plan.count)
        it->finished = 1;
}

/* A call of one item, for the step_apply.h functions. */
static lugri_call s_sub(lugri_call *call, lugri_reply_buf *rb, lugri_session *s)
{
    return (lugri_call){.req = call->req,
                        .rb = rb,
                        .arena = call->arena,
                        .client = call->client,
                        .owner = call->owner,
                        .session = s};
}

/* The result of an item whose checks failed or that replays its first reply; S_STEP when it
 * is to be stepped; -1 out of memory. */
static int s_check(lugri_service *svc, lugri_call *call, s_item *it, Lugre__V1__BatchStepResult *r)
{
    lugri_reply_buf rb;
    lugri_reply_init(&rb, call->req->request_id);
    lugri_call sub = s_sub(call, &rb, NULL);
    /* what dispatch checks for a Step, for this item */
    int rc = lugri_dispatch_resolve(svc, &sub, "batch_step", it->st->session_id, 1);
    it->s = sub.session;
    if (rc == LUGRE_OK)
        rc = lugri_step_check(svc, &sub, it->st, &it->plan);
    if (rc == LUGRE_OK && !sub.raw)
        return S_STEP;
    if (it->s)
        lugri_service_touch(svc, it->s);
    if (rc != LUGRE_OK) {
        if (it->s)
            lugri_session_count_error(it->s);
        svc->stats.errors++; /* dispatch counts only the batch's own code, which is OK */
        return (r->error = s_error_copy(call->arena, &rb)) ? S_ANSWERED : -1;
    }
    /* a retry of an applied item: its first reply, decoded into the arena */
    ProtobufCAllocator al = {s_arena_alloc, s_arena_free, call->arena};
    Lugre__V1__Reply *old = lugre__v1__reply__unpack(&al, sub.raw_len, sub.raw);
    if (!old)
        return -1;
    if (old->error && old->error->code != LUGRE__V1__ERROR_CODE__OK)
        r->error = old->error;
    else
        r->step = old->step;
    return r->error || r->step ? S_ANSWERED : -1;
}

/* Room for n step outputs in the service's buffer (kept from batch to batch). */
static lugre_step_out *s_outs(lugri_service *svc, size_t n)
{
    if (n > svc->batch_outs_cap) {
        lugre_step_out *o = realloc(svc->batch_outs, n * sizeof *o);
        if (!o)
            return NULL;
        svc->batch_outs = o;
        svc->batch_outs_cap = n;
    }
    return svc->batch_outs;
}

/* An item that passed its checks, kept for the passes; 0, or -1 out of memory. */
static int s_keep(s_batch *b, const s_item *it)
{
    if (b->n == b->cap) {
        size_t nc = b->cap ? 2 * b->cap : 64;
        s_item *ni = realloc(b->items, nc * sizeof *ni);
        if (!ni)
            return -1;
        b->items = ni;
        b->cap = nc;
    }
    b->items[b->n++] = *it;
    return 0;
}

/* The passes: steps on the batch threads, then recorded here. 0, or -1 out of memory before
 * any item started. */
static int s_run(lugri_service *svc, lugri_call *call, s_batch *b)
{
    size_t per_pass = svc->batch_outs_bytes / sizeof(lugre_step_out), ntodo = b->n;
    if (per_pass == 0)
        per_pass = 1;
    uint64_t left = 0;
    for (size_t i = 0; i < b->n; i++) {
        b->todo[i] = i;
        left += b->items[i].plan.count;
    }
    if (!ntodo)
        return 0;
    size_t cap = left < per_pass ? (size_t)left : per_pass;
    if (!(b->outs = s_outs(svc, cap)))
        return -1;
    while (ntodo) {
        size_t share = cap / ntodo, at = 0;
        if (share == 0)
            share = 1, ntodo = cap; /* more items than room: the first cap of them this pass */
        /* a pass ends at the next real-time deadline (at most LUGRI_BATCH_PASS_MS away), and
         * the sessions due then get their visits before the next one; with no real-time
         * session, passes go by the buffer alone */
        int64_t rt_next = lugri_service_next_deadline_ns(svc);
        double now = lugri_mono_ms();
        b->pass_end = INFINITY;
        if (rt_next >= 0)
            b->pass_end = fmin((double)rt_next / 1e6, now + LUGRI_BATCH_PASS_MS);
        for (size_t k = 0; k < ntodo; k++) {
            s_item *it = &b->items[b->todo[k]];
            uint32_t rest = it->plan.count - it->done;
            it->quota = rest < share ? rest : (uint32_t)share;
            it->out0 = at;
            at += it->quota;
        }
        lugri_workers_for(svc->workers, ntodo, s_compute, b);
        for (size_t k = 0; k < ntodo; k++) {
            s_item *it = &b->items[b->todo[k]];
            lugri_call sub = s_sub(call, call->rb, it->s);
            for (uint32_t j = 0; j < it->got; j++)
                lugri_step_record(svc, &sub, &it->ev, &b->outs[it->out0 + j]);
            if (it->got)
                it->last = b->outs[it->out0 + it->got - 1];
        }
        b->pass++;
        lugri_service_realtime_due(svc);
        size_t still = 0;
        for (size_t i = 0; i < b->n; i++)
            if (!b->items[i].finished)
                b->todo[still++] = i;
        ntodo = still;
    }
    return 0;
}

/* An item's result once its steps are taken: 0, or -1 out of memory. */
static int s_finish(lugri_service *svc, lugri_call *call, s_item *it, Lugre__V1__BatchStepResult *r)
{
    lugri_reply_buf rb;
    lugri_reply_init(&rb, call->req->request_id);
    lugri_call sub = s_sub(call, &rb, it->s);
    int rc;
    if (it->fate == S_NOT_STARTED)
        rc = lugri_reply_fail(&rb, LUGRE_ELIMIT, NULL,
                              "the request's time budget of %g ms ran out before this item "
                              "(--max-step-ms); not applied",
                              svc->cfg.max_step_ms);
    else if (it->fate == S_INPUTS_FAILED)
        rc = lugri_reply_fail(&rb, it->rc, "inputs", "%s", it->err);
    else
        rc = lugri_step_reply(svc, &sub, &it->plan, &it->ev, it->done ? &it->last : NULL, it->done,
                              it->rc, it->err);
    lugri_service_touch(svc, it->s);
    if (rc != LUGRE_OK) {
        lugri_session_count_error(it->s);
        svc->stats.errors++;
    }
    if (sub.cache_step) /* applied: what a Step would have got, for retries */
        (void)lugri_session_cache_message(it->s, call->req->client_id, call->req->request_id,
                                          sub.cache_expected, &rb.reply.base);
    if (rc != LUGRE_OK)
        r->error = s_error_copy(call->arena, &rb);
    else
        r->step = rb.reply.step;
    return r->error || r->step ? 0 : -1;
}

/* What a batch takes while it runs, for the memory budget: its items and results, and its
 * share of the step outputs (the buffer itself is the daemon's, counted once at start). */
static uint64_t s_cost(const lugri_service *svc, const Lugre__V1__BatchStep *b)
{
    uint64_t steps = 0, per_pass = svc->batch_outs_bytes / sizeof(lugre_step_out);
    for (size_t i = 0; i < b->n_steps; i++)
        steps += b->steps[i]->count;
    return (uint64_t)b->n_steps * (sizeof(s_item) + sizeof(size_t) +
                                   sizeof(Lugre__V1__BatchStepResult) + sizeof(void *)) +
           (steps < per_pass ? steps : per_pass) * sizeof(lugre_step_out);
}

static int s_batch_step(lugri_service *svc, lugri_call *call);

int lugri_h_batch_step(lugri_service *svc, lugri_call *call)
{
    const Lugre__V1__BatchStep *bs = call->req->batch_step;
    int rc = s_check_shape(svc, call, bs);
    if (rc != LUGRE_OK)
        return rc;
    char err[256];
    uint64_t cost = s_cost(svc, bs);
    lugri_budget_acct *acct = NULL;
    rc = lugri_budget_reserve(svc->budget, call->client, cost, "the batch", &acct, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc, "steps", "%s", err);
    rc = s_batch_step(svc, call);
    lugri_budget_release(svc->budget, &acct, cost);
    return rc;
}

static int s_batch_step(lugri_service *svc, lugri_call *call)
{
    const Lugre__V1__BatchStep *bs = call->req->batch_step;
    int rc;
    size_t n = bs->n_steps;
    Lugre__V1__BatchStepReply *r = LUGRI_ARENA_NEW(call->arena, Lugre__V1__BatchStepReply);
    Lugre__V1__BatchStepResult **v = lugri_arena_calloc(call->arena, n, sizeof *v);
    Lugre__V1__BatchStepResult *res = lugri_arena_calloc(call->arena, n, sizeof *res);
    s_batch b = {.svc = svc, .deadline = lugri_mono_ms() + svc->cfg.max_step_ms}; /* one budget */
    if (!r || !v || !res)
        return lugri_reply_fail(call->rb, LUGRE_ENOMEM, NULL, "out of memory building the reply");
    lugre__v1__batch_step_reply__init(r);
    /* the checks, in order; only the items that pass them take room for the passes */
    rc = 0;
    s_item it;
    for (size_t i = 0; i < n && rc >= 0; i++) {
        lugre__v1__batch_step_result__init(&res[i]);
        res[i].session_id = bs->steps[i]->session_id;
        v[i] = &res[i];
        memset(&it, 0, sizeof it);
        it.st = bs->steps[i];
        it.res = i;
        rc = s_check(svc, call, &it, &res[i]);
        if (rc == S_STEP)
            rc = s_keep(&b, &it);
        else if (rc == S_ANSWERED && res[i].error)
            r->failed++;
    }
    if (rc >= 0 && b.n && !(b.todo = calloc(b.n, sizeof *b.todo)))
        rc = -1;
    if (rc >= 0)
        rc = s_run(svc, call, &b);
    if (rc < 0) { /* nothing applied yet */
        free(b.items), free(b.todo);
        return lugri_reply_fail(call->rb, LUGRE_ENOMEM, NULL, "out of memory for the batch");
    }
    int lost = 0; /* every item is finished (cached, flushed, counted) even when one reply fails */
    for (size_t k = 0; k < b.n; k++) {
        if (s_finish(svc, call, &b.items[k], &res[b.items[k].res]) != 0)
            lost = 1;
        else if (res[b.items[k].res].error)
            r->failed++;
    }
    free(b.items), free(b.todo);
    if (lost)
        return lugri_reply_fail(call->rb, LUGRE_ENOMEM, NULL,
                                "out of memory building the reply (the items were applied; a "
                                "retry replays them)");
    r->n_results = n;
    r->results = v;
    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_BATCH_STEP;
    call->rb->reply.batch_step = r;
    return LUGRE_OK;
}
