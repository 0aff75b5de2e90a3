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

struct lugre_quota {
    lugre_quota *next; /* hash chain */
    uint32_t sessions;
    char key[];
};

struct lugre_registry {
    lugre_session **slots;
    size_t cap; /* power of two */
    uint32_t count;
    uint32_t next_id;
    int exhausted;
    uint32_t max_sessions, max_per_client;
    lugre_quota **buckets;
    size_t nbuckets, nclients;
    lugre_session *active;
    uint32_t nactive;
    lugre_deadline_heap due; /* real-time sessions by their next step's deadline */
    lugre_registry_hooks hooks;
};

static size_t s_hash_id(uint32_t id, size_t cap)
{
    return (size_t)((id * 2654435761u) ^ (id >> 16)) & (cap - 1);
}

static size_t s_hash_str(const char *s)
{
    return (size_t)lugre_fnv1a(s, strlen(s));
}

int lugre_registry_new(lugre_registry **out, uint32_t max_sessions, uint32_t max_per_client,
                       uint32_t first_id)
{
    *out = NULL;
    lugre_registry *r = calloc(1, sizeof *r);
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

void lugre_registry_destroy(lugre_registry **rp)
{
    if (!rp || !*rp)
        return;
    lugre_registry *r = *rp;
    lugre_deadline_heap_free(&r->due); /* it points into the sessions: first */
    for (size_t i = 0; i < r->cap; i++)
        lugre_session_destroy(&r->slots[i]);
    for (size_t b = 0; b < r->nbuckets; b++)
        for (lugre_quota *c = r->buckets[b], *n; c; c = n) {
            n = c->next;
            free(c);
        }
    free(r->slots);
    free(r->buckets);
    free(r);
    *rp = NULL;
}

/* ---- clients ------------------------------------------------------------------------------ */

static lugre_quota *s_client_find(const lugre_registry *r, const char *key)
{
    for (lugre_quota *c = r->buckets[s_hash_str(key) & (r->nbuckets - 1)]; c; c = c->next)
        if (strcmp(c->key, key) == 0)
            return c;
    return NULL;
}

static void s_client_rehash(lugre_registry *r)
{
    size_t nb = r->nbuckets * 2;
    lugre_quota **b = calloc(nb, sizeof *b);
    if (!b)
        return; /* chains just grow longer */
    for (size_t i = 0; i < r->nbuckets; i++)
        for (lugre_quota *c = r->buckets[i], *n; c; c = n) {
            n = c->next;
            size_t h = s_hash_str(c->key) & (nb - 1);
            c->next = b[h];
            b[h] = c;
        }
    free(r->buckets);
    r->buckets = b;
    r->nbuckets = nb;
}

static lugre_quota *s_client_get(lugre_registry *r, const char *key)
{
    lugre_quota *c = s_client_find(r, key);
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

static void s_client_release(lugre_registry *r, lugre_quota *c)
{
    if (!c || --c->sessions > 0)
        return;
    lugre_quota **pp = &r->buckets[s_hash_str(c->key) & (r->nbuckets - 1)];
    for (; *pp; pp = &(*pp)->next)
        if (*pp == c) {
            *pp = c->next;
            free(c);
            r->nclients--;
            return;
        }
}

/* ---- sessions ----------------------------------------------------------------------------- */

int lugre_registry_check_quota(const lugre_registry *r, const char *client_key, char *err,
                               size_t errlen)
{
    if (r->count >= r->max_sessions) {
        snprintf(err, errlen, "the daemon holds %u sessions, its limit (max_sessions)", r->count);
        return LUGRE_ELIMIT;
    }
    const lugre_quota *c = s_client_find(r, client_key ? client_key : "");
    if (c && c->sessions >= r->max_per_client) {
        snprintf(err, errlen, "this client holds %u sessions, its limit (max_sessions_per_client)",
                 c->sessions);
        return LUGRE_ELIMIT;
    }
    return LUGRE_OK;
}

void lugre_registry_set_hooks(lugre_registry *r, const lugre_registry_hooks *h)
{
    if (h)
        r->hooks = *h;
    else
        memset(&r->hooks, 0, sizeof r->hooks);
}

uint32_t lugre_registry_take_id(lugre_registry *r)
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

uint32_t lugre_registry_peek_id(const lugre_registry *r)
{
    return r->exhausted ? 0 : r->next_id;
}

static int s_grow(lugre_registry *r)
{
    size_t nc = r->cap * 2;
    lugre_session **ns = calloc(nc, sizeof *ns);
    if (!ns)
        return LUGRE_ENOMEM;
    for (size_t i = 0; i < r->cap; i++) {
        lugre_session *s = r->slots[i];
        if (!s)
            continue;
        size_t h = s_hash_id(s->id, nc);
        while (ns[h])
            h = (h + 1) & (nc - 1);
        ns[h] = s;
    }
    free(r->slots);
    r->slots = ns;
    r->cap = nc;
    return LUGRE_OK;
}

int lugre_registry_add(lugre_registry *r, lugre_session *s, const char *client_key, char *err,
                       size_t errlen)
{
    const char *key = client_key ? client_key : "";
    int rc = lugre_registry_check_quota(r, key, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    if (s->id == 0 || lugre_registry_get(r, s->id)) {
        snprintf(err, errlen, "session id %u is not free", s->id);
        return LUGRE_EINTERNAL;
    }
    if (((size_t)(r->count + 1) * 2 > r->cap && s_grow(r) != LUGRE_OK) ||
        lugre_deadline_heap_reserve(&r->due, (size_t)r->count + 1) != LUGRE_OK) {
        snprintf(err, errlen, "out of memory");
        return LUGRE_ENOMEM; /* with room reserved here, scheduling never fails */
    }
    lugre_quota *c = s_client_get(r, key);
    if (!c) {
        snprintf(err, errlen, "out of memory");
        return LUGRE_ENOMEM;
    }
    c->sessions++;
    s->client = c;
    size_t h = s_hash_id(s->id, r->cap);
    while (r->slots[h])
        h = (h + 1) & (r->cap - 1);
    r->slots[h] = s;
    r->count++;
    return LUGRE_OK;
}

lugre_session *lugre_registry_get(const lugre_registry *r, uint32_t id)
{
    if (id == 0)
        return NULL;
    for (size_t h = s_hash_id(id, r->cap);; h = (h + 1) & (r->cap - 1)) {
        lugre_session *s = r->slots[h];
        if (!s)
            return NULL;
        if (s->id == id)
            return s;
    }
}

lugre_session *lugre_registry_remove(lugre_registry *r, uint32_t id)
{
    if (id == 0)
        return NULL;
    size_t h = s_hash_id(id, r->cap);
    while (r->slots[h] && r->slots[h]->id != id)
        h = (h + 1) & (r->cap - 1);
    lugre_session *s = r->slots[h];
    if (!s)
        return NULL;
    /* backward shift: move later members of the probe run into the hole when that keeps
     * them reachable from their home slot */
    size_t hole = h;
    for (size_t j = (h + 1) & (r->cap - 1); r->slots[j]; j = (j + 1) & (r->cap - 1)) {
        size_t home = s_hash_id(r->slots[j]->id, r->cap);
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
    lugre_registry_set_active(r, s, 0);
    s_client_release(r, s->client);
    s->client = NULL;
    return s;
}

uint32_t lugre_registry_count(const lugre_registry *r)
{
    return r->count;
}

const char *lugre_registry_client_key(const lugre_session *s)
{
    return s->client ? s->client->key : "";
}

uint32_t lugre_registry_client_count(const lugre_registry *r, const char *client_key)
{
    const lugre_quota *c = s_client_find(r, client_key ? client_key : "");
    return c ? c->sessions : 0;
}

lugre_session *lugre_registry_next(const lugre_registry *r, size_t *cursor)
{
    while (*cursor < r->cap) {
        lugre_session *s = r->slots[(*cursor)++];
        if (s)
            return s;
    }
    return NULL;
}

/* ---- active list -------------------------------------------------------------------------- */

void lugre_registry_set_active(lugre_registry *r, lugre_session *s, int active)
{
    if (active && !s->in_active) {
        s->act_prev = NULL;
        s->act_next = r->active;
        if (r->active)
            r->active->act_prev = s;
        r->active = s;
        s->in_active = 1;
        r->nactive++;
    } else if (!active && s->in_active) {
        lugre_deadline_heap_remove(&r->due, &s->rt_deadline);
        if (s->act_prev)
            s->act_prev->act_next = s->act_next;
        else
            r->active = s->act_next;
        if (s->act_next)
            s->act_next->act_prev = s->act_prev;
        s->act_prev = s->act_next = NULL;
        s->in_active = 0;
        r->nactive--;
    }
}

lugre_session *lugre_registry_active(const lugre_registry *r)
{
    return r->active;
}
uint32_t lugre_registry_active_count(const lugre_registry *r)
{
    return r->nactive;
}

/* ---- real-time deadlines ------------------------------------------------------------------ */

void lugre_registry_schedule(lugre_registry *r, lugre_session *s, int64_t due_ns)
{
    lugre_registry_set_active(r, s, 1);
    (void)lugre_deadline_heap_set(&r->due, &s->rt_deadline, due_ns); /* room: registry_add */
}

void lugre_registry_unschedule(lugre_registry *r, lugre_session *s)
{
    lugre_deadline_heap_remove(&r->due, &s->rt_deadline);
}

lugre_session *lugre_registry_next_due(const lugre_registry *r, int64_t *due_ns)
{
    lugre_deadline *d = lugre_deadline_heap_top(&r->due);
    if (!d)
        return NULL;
    if (due_ns)
        *due_ns = d->due_ns;
    return (lugre_session *)(void *)((char *)d - offsetof(lugre_session, rt_deadline));
}

uint32_t lugre_registry_scheduled_count(const lugre_registry *r)
{
    return (uint32_t)r->due.n;
}

/* ---- idle expiry -------------------------------------------------------------------------- */

uint32_t lugre_registry_expire(lugre_registry *r, uint64_t now_ms, const lugre_log *log)
{
    uint32_t expired = 0;
    for (;;) {
        uint32_t ids[256];
        size_t n = 0, cursor = 0;
        lugre_session *s;
        while (n < 256 && (s = lugre_registry_next(r, &cursor))) {
            uint64_t limit = (uint64_t)s->idle_timeout_s * 1000u;
            if (limit && now_ms >= s->last_used_ms && now_ms - s->last_used_ms >= limit)
                ids[n++] = s->id;
        }
        for (size_t i = 0; i < n; i++) {
            lugre_session *x = lugre_registry_remove(r, ids[i]);
            if (!x)
                continue;
            LOG_INFO(log, "session %u (%s) expired after %u s idle", x->id,
                     x->label[0] ? x->label : "no label", x->idle_timeout_s);
            lugre_session_destroy(&x);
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

void lugre_registry_set_running(lugre_registry *r, lugre_session *s, lugre_run_kind run,
                                uint64_t target)
{
    s->run = run;
    s->run_target = target;
    s->rt_lagging = 0;
    if (run == LUGRE_RUN_REALTIME) {
        s->rt_wall0_ms = lugre_mono_ms();
        s->rt_step0 = lugre_sim_step_index(s->sim);
        lugre_registry_schedule(r, s, s_ns(lugre_session_rt_deadline_ms(s, s->rt_step0 + 1)));
    } else {
        lugre_registry_unschedule(r, s);
        lugre_registry_set_active(r, s, run != LUGRE_RUN_NONE);
    }
}
