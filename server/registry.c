/* registry.c: see registry.h. Sessions: open addressing with linear probing on a power-of-two
 * table kept at most half full, deletion by backward shift (no tombstones). Clients: a small
 * chained hash of string keys with a session count each. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "clock.h"
#include "hash.h"
#include "registry.h"

/* The session's scheduling part (session.h), which this module and service.c write. */
static lugri_session_sched *s_q(lugri_session *s)
{
    return lugri_session_sched_of(s);
}

struct lugri_quota {
    lugri_quota *next; /* hash chain */
    uint32_t sessions;
    /* batch work: the ring of this client's Runs (bat_cur: the next to get a slice), and
     * this client's place in the ring of clients with Runs */
    lugri_session *bat_cur;
    uint32_t nbatch;
    lugri_quota *bq_prev, *bq_next;
    uint64_t slices; /* batch slices given to this client's Runs */
    char key[];
};

struct lugri_registry {
    lugri_session **slots;
    size_t cap; /* power of two */
    uint32_t count;
    uint32_t next_id;
    int exhausted;
    uint32_t max_sessions, max_per_client;
    lugri_quota **buckets;
    size_t nbuckets, nclients;
    lugri_session *active;
    uint32_t nactive;
    lugri_deadline_heap due; /* real-time sessions by their next step's deadline */
    lugri_quota *bq_cur;     /* the client whose Run gets the next batch slice */
    uint32_t nbatch, nbatch_clients;
    lugri_registry_hooks hooks;
};

static size_t s_hash_id(uint32_t id, size_t cap)
{
    return (size_t)((id * 2654435761u) ^ (id >> 16)) & (cap - 1);
}

static size_t s_hash_str(const char *s)
{
    return (size_t)lugri_fnv1a(s, strlen(s));
}

int lugri_registry_new(lugri_registry **out, uint32_t max_sessions, uint32_t max_per_client,
                       uint32_t first_id)
{
    *out = NULL;
    lugri_registry *r = calloc(1, sizeof *r);
    if (!r)
        return LUGRE_ENOMEM;
    r->cap = 64;
    r->nbuckets = 64;
    r->slots = calloc(r->cap, sizeof *r->slots);
    r->buckets = calloc(r->nbuckets, sizeof *r->buckets);
    if (!r->slots || !r->buckets) {
        free(r->slots);
        free(r->buckets);
        free(r);
        return LUGRE_ENOMEM;
    }
    r->next_id = first_id ? first_id : 1;
    r->max_sessions = max_sessions;
    r->max_per_client = max_per_client;
    *out = r;
    return LUGRE_OK;
}

void lugri_registry_destroy(lugri_registry **rp)
{
    if (!rp || !*rp)
        return;
    lugri_registry *r = *rp;
    lugri_deadline_heap_free(&r->due); /* it points into the sessions: first */
    for (size_t i = 0; i < r->cap; i++)
        lugri_session_destroy(&r->slots[i]);
    for (size_t b = 0; b < r->nbuckets; b++)
        for (lugri_quota *c = r->buckets[b], *n; c; c = n) {
            n = c->next;
            free(c);
        }
    free(r->slots);
    free(r->buckets);
    free(r);
    *rp = NULL;
}

/* ---- clients ------------------------------------------------------------------------------ */

static lugri_quota *s_client_find(const lugri_registry *r, const char *key)
{
    for (lugri_quota *c = r->buckets[s_hash_str(key) & (r->nbuckets - 1)]; c; c = c->next)
        if (strcmp(c->key, key) == 0)
            return c;
    return NULL;
}

static void s_client_rehash(lugri_registry *r)
{
    size_t nb = r->nbuckets * 2;
    lugri_quota **b = calloc(nb, sizeof *b);
    if (!b)
        return; /* chains just grow longer */
    for (size_t i = 0; i < r->nbuckets; i++)
        for (lugri_quota *c = r->buckets[i], *n; c; c = n) {
            n = c->next;
            size_t h = s_hash_str(c->key) & (nb - 1);
            c->next = b[h];
            b[h] = c;
        }
    free(r->buckets);
    r->buckets = b;
    r->nbuckets = nb;
}

static lugri_quota *s_client_get(lugri_registry *r, const char *key)
{
    lugri_quota *c = s_client_find(r, key);
    if (c)
        return c;
    size_t n = strlen(key);
    c = calloc(1, sizeof *c + n + 1);
    if (!c)
        return NULL;
    memcpy(c->key, key, n + 1);
    size_t h = s_hash_str(key) & (r->nbuckets - 1);
    c->next = r->buckets[h];
    r->buckets[h] = c;
    if (++r->nclients > r->nbuckets)
        s_client_rehash(r);
    return c;
}

static void s_client_release(lugri_registry *r, lugri_quota *c)
{
    if (!c || --c->sessions > 0)
        return;
    lugri_quota **pp = &r->buckets[s_hash_str(c->key) & (r->nbuckets - 1)];
    for (; *pp; pp = &(*pp)->next)
        if (*pp == c) {
            *pp = c->next;
            free(c);
            r->nclients--;
            return;
        }
}

/* ---- sessions ----------------------------------------------------------------------------- */

int lugri_registry_check_quota(const lugri_registry *r, const char *client_key, char *err,
                               size_t errlen)
{
    if (r->count >= r->max_sessions) {
        snprintf(err, errlen, "the daemon holds %u sessions, its limit (max_sessions)", r->count);
        return LUGRE_ELIMIT;
    }
    const lugri_quota *c = s_client_find(r, client_key ? client_key : "");
    if (c && c->sessions >= r->max_per_client) {
        snprintf(err, errlen, "this client holds %u sessions, its limit (max_sessions_per_client)",
                 c->sessions);
        return LUGRE_ELIMIT;
    }
    return LUGRE_OK;
}

void lugri_registry_set_hooks(lugri_registry *r, const lugri_registry_hooks *h)
{
    if (h)
        r->hooks = *h;
    else
        memset(&r->hooks, 0, sizeof r->hooks);
}

uint32_t lugri_registry_take_id(lugri_registry *r)
{
    if (r->exhausted)
        return 0;
    uint32_t id = r->next_id;
    if (r->hooks.reserve && id >= r->hooks.limit &&
        r->hooks.reserve(r->hooks.ud, id, &r->hooks.limit) != LUGRE_OK)
        return 0;
    if (r->next_id == UINT32_MAX)
        r->exhausted = 1;
    else
        r->next_id++;
    return id;
}

uint32_t lugri_registry_peek_id(const lugri_registry *r)
{
    return r->exhausted ? 0 : r->next_id;
}

static int s_grow(lugri_registry *r)
{
    size_t nc = r->cap * 2;
    lugri_session **ns = calloc(nc, sizeof *ns);
    if (!ns)
        return LUGRE_ENOMEM;
    for (size_t i = 0; i < r->cap; i++) {
        lugri_session *s = r->slots[i];
        if (!s)
            continue;
        size_t h = s_hash_id(lugri_session_id(s), nc);
        while (ns[h])
            h = (h + 1) & (nc - 1);
        ns[h] = s;
    }
    free(r->slots);
    r->slots = ns;
    r->cap = nc;
    return LUGRE_OK;
}

int lugri_registry_add(lugri_registry *r, lugri_session *s, const char *client_key, char *err,
                       size_t errlen)
{
    const char *key = client_key ? client_key : "";
    int rc = lugri_registry_check_quota(r, key, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    if (lugri_session_id(s) == 0 || lugri_registry_get(r, lugri_session_id(s))) {
        snprintf(err, errlen, "session id %u is not free", lugri_session_id(s));
        return LUGRE_EINTERNAL;
    }
    if (((size_t)(r->count + 1) * 2 > r->cap && s_grow(r) != LUGRE_OK) ||
        lugri_deadline_heap_reserve(&r->due, (size_t)r->count + 1) != LUGRE_OK) {
        snprintf(err, errlen, "out of memory");
        return LUGRE_ENOMEM; /* with room reserved here, scheduling never fails */
    }
    lugri_quota *c = s_client_get(r, key);
    if (!c) {
        snprintf(err, errlen, "out of memory");
        return LUGRE_ENOMEM;
    }
    c->sessions++;
    s_q(s)->client = c;
    size_t h = s_hash_id(lugri_session_id(s), r->cap);
    while (r->slots[h])
        h = (h + 1) & (r->cap - 1);
    r->slots[h] = s;
    r->count++;
    return LUGRE_OK;
}

lugri_session *lugri_registry_get(const lugri_registry *r, uint32_t id)
{
    if (id == 0)
        return NULL;
    for (size_t h = s_hash_id(id, r->cap);; h = (h + 1) & (r->cap - 1)) {
        lugri_session *s = r->slots[h];
        if (!s)
            return NULL;
        if (lugri_session_id(s) == id)
            return s;
    }
}

lugri_session *lugri_registry_remove(lugri_registry *r, uint32_t id)
{
    if (id == 0)
        return NULL;
    size_t h = s_hash_id(id, r->cap);
    while (r->slots[h] && lugri_session_id(r->slots[h]) != id)
        h = (h + 1) & (r->cap - 1);
    lugri_session *s = r->slots[h];
    if (!s)
        return NULL;
    /* backward shift: move later members of the probe run into the hole when that keeps
     * them reachable from their home slot */
    size_t hole = h;
    for (size_t j = (h + 1) & (r->cap - 1); r->slots[j]; j = (j + 1) & (r->cap - 1)) {
        size_t home = s_hash_id(lugri_session_id(r->slots[j]), r->cap);
        int movable = hole <= j ? (home <= hole || home > j) : (home <= hole && home > j);
        if (movable) {
            r->slots[hole] = r->slots[j];
            hole = j;
        }
    }
    r->slots[hole] = NULL;
    r->count--;
    if (r->hooks.removed)
        r->hooks.removed(r->hooks.ud, s);
    lugri_registry_set_active(r, s, 0);
    s_client_release(r, s_q(s)->client);
    s_q(s)->client = NULL;
    return s;
}

uint32_t lugri_registry_count(const lugri_registry *r)
{
    return r->count;
}

const char *lugri_registry_client_key(const lugri_session *s)
{
    const lugri_quota *c = lugri_session_sched_get(s)->client;
    return c ? c->key : "";
}

uint32_t lugri_registry_client_count(const lugri_registry *r, const char *client_key)
{
    const lugri_quota *c = s_client_find(r, client_key ? client_key : "");
    return c ? c->sessions : 0;
}

lugri_session *lugri_registry_next(const lugri_registry *r, size_t *cursor)
{
    while (*cursor < r->cap) {
        lugri_session *s = r->slots[(*cursor)++];
        if (s)
            return s;
    }
    return NULL;
}

/* ---- batch work: Runs, round robin over clients, then over each client's Runs ---------- */

/* A new Run or client joins at the end of its ring's round: just before the current one. */
static void s_batch_add(lugri_registry *r, lugri_session *s)
{
    lugri_quota *c = s_q(s)->client;
    if (s_q(s)->in_batch || !c)
        return;
    if (c->bat_cur) {
        s_q(s)->bat_next = c->bat_cur;
        s_q(s)->bat_prev = s_q(c->bat_cur)->bat_prev;
        s_q(s_q(s)->bat_prev)->bat_next = s;
        s_q(c->bat_cur)->bat_prev = s;
    } else {
        s_q(s)->bat_prev = s_q(s)->bat_next = s;
        c->bat_cur = s;
        if (r->bq_cur) {
            c->bq_next = r->bq_cur;
            c->bq_prev = r->bq_cur->bq_prev;
            c->bq_prev->bq_next = c;
            r->bq_cur->bq_prev = c;
        } else {
            c->bq_prev = c->bq_next = c;
            r->bq_cur = c;
        }
        r->nbatch_clients++;
    }
    c->nbatch++;
    s_q(s)->in_batch = 1;
    r->nbatch++;
}

static void s_batch_remove(lugri_registry *r, lugri_session *s)
{
    lugri_quota *c = s_q(s)->client;
    if (!s_q(s)->in_batch)
        return;
    if (--c->nbatch == 0) {
        c->bat_cur = NULL;
        if (c->bq_next == c) {
            r->bq_cur = NULL;
        } else {
            c->bq_prev->bq_next = c->bq_next;
            c->bq_next->bq_prev = c->bq_prev;
            if (r->bq_cur == c)
                r->bq_cur = c->bq_next;
        }
        c->bq_prev = c->bq_next = NULL;
        r->nbatch_clients--;
    } else {
        s_q(s_q(s)->bat_prev)->bat_next = s_q(s)->bat_next;
        s_q(s_q(s)->bat_next)->bat_prev = s_q(s)->bat_prev;
        if (c->bat_cur == s)
            c->bat_cur = s_q(s)->bat_next;
    }
    s_q(s)->bat_prev = s_q(s)->bat_next = NULL;
    s_q(s)->in_batch = 0;
    r->nbatch--;
}

lugri_session *lugri_registry_batch_next(lugri_registry *r)
{
    lugri_quota *c = r->bq_cur;
    if (!c)
        return NULL;
    lugri_session *s = c->bat_cur;
    c->bat_cur = s_q(s)->bat_next;
    c->slices++;
    r->bq_cur = c->bq_next;
    return s;
}

uint32_t lugri_registry_batch_count(const lugri_registry *r)
{
    return r->nbatch;
}

uint32_t lugri_registry_batch_clients(const lugri_registry *r)
{
    return r->nbatch_clients;
}

uint64_t lugri_registry_client_slices(const lugri_registry *r, const char *client_key)
{
    const lugri_quota *c = s_client_find(r, client_key ? client_key : "");
    return c ? c->slices : 0;
}

/* ---- active list -------------------------------------------------------------------------- */

void lugri_registry_set_active(lugri_registry *r, lugri_session *s, int active)
{
    if (active && !s_q(s)->in_active) {
        s_q(s)->act_prev = NULL;
        s_q(s)->act_next = r->active;
        if (r->active)
            s_q(r->active)->act_prev = s;
        r->active = s;
        s_q(s)->in_active = 1;
        r->nactive++;
    } else if (!active && s_q(s)->in_active) {
        lugri_deadline_heap_remove(&r->due, &s_q(s)->rt_deadline);
        s_batch_remove(r, s);
        if (s_q(s)->act_prev)
            s_q(s_q(s)->act_prev)->act_next = s_q(s)->act_next;
        else
            r->active = s_q(s)->act_next;
        if (s_q(s)->act_next)
            s_q(s_q(s)->act_next)->act_prev = s_q(s)->act_prev;
        s_q(s)->act_prev = s_q(s)->act_next = NULL;
        s_q(s)->in_active = 0;
        r->nactive--;
    }
}

lugri_session *lugri_registry_active(const lugri_registry *r)
{
    return r->active;
}
uint32_t lugri_registry_active_count(const lugri_registry *r)
{
    return r->nactive;
}

/* ---- real-time deadlines ------------------------------------------------------------------ */

void lugri_registry_schedule(lugri_registry *r, lugri_session *s, int64_t due_ns)
{
    lugri_registry_set_active(r, s, 1);
    (void)lugri_deadline_heap_set(&r->due, &s_q(s)->rt_deadline, due_ns); /* room: registry_add */
}

void lugri_registry_unschedule(lugri_registry *r, lugri_session *s)
{
    lugri_deadline_heap_remove(&r->due, &s_q(s)->rt_deadline);
}

lugri_session *lugri_registry_next_due(const lugri_registry *r, int64_t *due_ns)
{
    lugri_deadline *d = lugri_deadline_heap_top(&r->due);
    if (!d)
        return NULL;
    if (due_ns)
        *due_ns = d->due_ns;
    return lugri_session_of_deadline(d);
}

uint32_t lugri_registry_scheduled_count(const lugri_registry *r)
{
    return (uint32_t)r->due.n;
}

/* ---- idle expiry -------------------------------------------------------------------------- */

uint32_t lugri_registry_expire(lugri_registry *r, uint64_t now_ms, const lugri_log *log)
{
    uint32_t expired = 0;
    for (;;) {
        uint32_t ids[256];
        size_t n = 0, cursor = 0;
        lugri_session *s;
        while (n < 256 && (s = lugri_registry_next(r, &cursor))) {
            uint64_t limit = (uint64_t)lugri_session_idle_timeout_s(s) * 1000u;
            if (limit && now_ms >= lugri_session_last_used_ms(s) &&
                now_ms - lugri_session_last_used_ms(s) >= limit)
                ids[n++] = lugri_session_id(s);
        }
        for (size_t i = 0; i < n; i++) {
            lugri_session *x = lugri_registry_remove(r, ids[i]);
            if (!x)
                continue;
            LOG_INFO(log, "session %u (%s) expired after %u s idle", lugri_session_id(x),
                     lugri_session_label(x)[0] ? lugri_session_label(x) : "no label",
                     lugri_session_idle_timeout_s(x));
            lugri_session_destroy(&x);
            expired++;
        }
        if (n < 256)
            return expired;
    }
}

static int64_t s_ns(double ms)
{
    return (int64_t)llround(ms * 1e6);
}

void lugri_registry_set_running(lugri_registry *r, lugri_session *s, lugri_run_kind run,
                                uint64_t target)
{
    s_q(s)->run = run;
    s_q(s)->run_target = target;
    s_q(s)->rt_lagging = 0;
    if (run != LUGRI_RUN_UNTIL)
        s_batch_remove(r, s);
    if (run == LUGRI_RUN_REALTIME) {
        s_q(s)->rt_wall0_ms = lugri_mono_ms();
        s_q(s)->rt_step0 = lugre_sim_step_index(lugri_session_sim(s));
        lugri_registry_schedule(r, s, s_ns(lugri_session_rt_deadline_ms(s, s_q(s)->rt_step0 + 1)));
    } else {
        lugri_registry_unschedule(r, s);
        lugri_registry_set_active(r, s, run != LUGRI_RUN_NONE);
        if (run == LUGRI_RUN_UNTIL)
            s_batch_add(r, s);
    }
}
