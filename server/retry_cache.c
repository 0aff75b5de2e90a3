/* retry_cache.c: see retry_cache.h. One entry per client in a fixed array, threaded on a
 * least-recently-used list; an open-addressing index (linear probing, backward-shift
 * deletion) finds a client's entry. Each entry keeps its reply buffer for the next reply, so
 * a client whose replies are about the same size allocates nothing after its first. */
#include <stdlib.h>
#include <string.h>

#include "lugre/error.h"
#include "hash.h"
#include "retry_cache.h"

#define NONE UINT32_MAX

typedef struct s_entry {
    uint64_t caller, client_id, request_id;
    uint64_t hash; /* of the request's bytes */
    uint8_t *buf;
    size_t len, cap;
    uint32_t prev, next; /* LRU list when used, free list (next) when not */
} s_entry;

struct lugri_retry_cache {
    s_entry *ent;
    uint32_t cap, count;
    uint32_t newest, oldest, free_head;
    uint32_t fresh;  /* entries [fresh, cap) never used: untouched, so not resident */
    uint32_t *index; /* entry + 1, 0 = empty */
    size_t index_mask;
    size_t max_bytes, held; /* held: the capacity of every reply buffer */
    size_t bytes;
    uint64_t replays, stale, evictions, not_cached;
    uint64_t generation; /* changes of what is held */
};

uint64_t lugri_retry_hash(const void *bytes, size_t len)
{
    return lugri_fnv1a(bytes, len); /* a client bug detector, not a MAC */
}

static size_t s_home(const lugri_retry_cache *c, uint64_t caller, uint64_t cid)
{
    uint64_t h = caller ^ (cid * 0x9e3779b97f4a7c15ull);
    h ^= h >> 29;
    h *= 0xbf58476d1ce4e5b9ull;
    h ^= h >> 32;
    return (size_t)h & c->index_mask;
}

int lugri_retry_cache_new(lugri_retry_cache **out, uint32_t max_clients, size_t max_bytes)
{
    *out = NULL;
    if (max_clients == 0 || max_clients > (1u << 24) || max_bytes < 64)
        return LUGRE_EINVAL;
    lugri_retry_cache *c = calloc(1, sizeof *c);
    if (!c)
        return LUGRE_ENOMEM;
    size_t n = 16;
    while (n < (size_t)max_clients * 2)
        n *= 2;
    c->cap = max_clients;
    c->ent = calloc(max_clients, sizeof *c->ent);
    c->index = calloc(n, sizeof *c->index);
    c->index_mask = n - 1;
    c->max_bytes = max_bytes;
    if (!c->ent || !c->index) {
        lugri_retry_cache_destroy(&c);
        return LUGRE_ENOMEM;
    }
    c->free_head = c->newest = c->oldest = NONE;
    *out = c;
    return LUGRE_OK;
}

void lugri_retry_cache_destroy(lugri_retry_cache **cp)
{
    if (!cp || !*cp)
        return;
    lugri_retry_cache *c = *cp;
    if (c->ent)
        for (uint32_t i = 0; i < c->cap; i++)
            free(c->ent[i].buf);
    free(c->ent);
    free(c->index);
    free(c);
    *cp = NULL;
}

/* The index position of the client, or the empty position where it would go. */
static size_t s_find(const lugri_retry_cache *c, uint64_t caller, uint64_t cid)
{
    size_t i = s_home(c, caller, cid);
    for (; c->index[i]; i = (i + 1) & c->index_mask) {
        const s_entry *e = &c->ent[c->index[i] - 1];
        if (e->caller == caller && e->client_id == cid)
            break;
    }
    return i;
}

static void s_index_remove(lugri_retry_cache *c, size_t i)
{
    c->index[i] = 0;
    for (size_t j = (i + 1) & c->index_mask; c->index[j]; j = (j + 1) & c->index_mask) {
        const s_entry *e = &c->ent[c->index[j] - 1];
        size_t home = s_home(c, e->caller, e->client_id);
        /* j's entry may move back to i when its home is not in (i, j] (cyclically) */
        if (((j - home) & c->index_mask) >= ((j - i) & c->index_mask)) {
            c->index[i] = c->index[j];
            c->index[j] = 0;
            i = j;
        }
    }
}

static void s_unlink(lugri_retry_cache *c, uint32_t x)
{
    s_entry *e = &c->ent[x];
    if (e->prev != NONE)
        c->ent[e->prev].next = e->next;
    else
        c->newest = e->next;
    if (e->next != NONE)
        c->ent[e->next].prev = e->prev;
    else
        c->oldest = e->prev;
}

static void s_push_newest(lugri_retry_cache *c, uint32_t x)
{
    s_entry *e = &c->ent[x];
    e->prev = NONE;
    e->next = c->newest;
    if (c->newest != NONE)
        c->ent[c->newest].prev = x;
    c->newest = x;
    if (c->oldest == NONE)
        c->oldest = x;
}

static void s_drop(lugri_retry_cache *c, uint32_t x)
{
    s_entry *e = &c->ent[x];
    s_index_remove(c, s_find(c, e->caller, e->client_id));
    s_unlink(c, x);
    c->held -= e->cap;
    c->bytes -= e->len;
    free(e->buf);
    memset(e, 0, sizeof *e);
    e->next = c->free_head;
    c->free_head = x;
    c->count--;
    c->generation++;
}

lugri_retry_hit lugri_retry_cache_get(lugri_retry_cache *c, const lugri_retry_key *k,
                                      uint64_t request_hash, const uint8_t **reply, size_t *len,
                                      uint64_t *latest)
{
    *reply = NULL;
    *len = 0;
    *latest = 0;
    size_t i = s_find(c, k->caller, k->client_id);
    if (!c->index[i])
        return LUGRI_RETRY_MISS;
    const s_entry *e = &c->ent[c->index[i] - 1];
    *latest = e->request_id;
    if (k->request_id > e->request_id)
        return LUGRI_RETRY_MISS;
    if (k->request_id < e->request_id) {
        c->stale++;
        return LUGRI_RETRY_STALE;
    }
    if (e->hash != request_hash)
        return LUGRI_RETRY_CONFLICT;
    c->replays++;
    *reply = e->buf;
    *len = e->len;
    return LUGRI_RETRY_REPLAY;
}

int lugri_retry_cache_put(lugri_retry_cache *c, const lugri_retry_key *k, uint64_t request_hash,
                          const uint8_t *reply, size_t len)
{
    size_t i = s_find(c, k->caller, k->client_id);
    uint32_t x = c->index[i] ? c->index[i] - 1 : NONE;
    if (len == 0 || len > c->max_bytes / 8) {
        if (x != NONE) /* its older reply answers no retry any more */
            s_drop(c, x);
        c->not_cached++;
        return -1;
    }
    if (x == NONE) {
        if (c->count == c->cap) {
            s_drop(c, c->oldest);
            c->evictions++;
        }
        if (c->free_head != NONE) {
            x = c->free_head;
            c->free_head = c->ent[x].next;
        } else {
            x = c->fresh++; /* count < cap, and every used or freed entry is below fresh */
        }
        s_entry *e = &c->ent[x];
        e->caller = k->caller;
        e->client_id = k->client_id;
        c->index[s_find(c, k->caller, k->client_id)] = x + 1;
        c->count++;
    } else {
        s_unlink(c, x);
    }
    s_push_newest(c, x); /* the newest: never pushed out by the loop below */
    s_entry *e = &c->ent[x];
    if (e->cap < len) {
        size_t want = (len + 63) & ~(size_t)63;
        while (c->held - e->cap + want > c->max_bytes && c->oldest != x) {
            s_drop(c, c->oldest);
            c->evictions++;
        }
        uint8_t *nb = realloc(e->buf, want);
        if (!nb) {
            s_drop(c, x);
            c->not_cached++;
            return -1;
        }
        c->held += want - e->cap;
        e->buf = nb;
        e->cap = want;
    }
    c->bytes += len - e->len;
    memcpy(e->buf, reply, len);
    e->len = len;
    e->request_id = k->request_id;
    e->hash = request_hash;
    c->generation++;
    return 0;
}

int lugri_retry_cache_offer(lugri_retry_cache *c, const lugri_retry_key *k, uint64_t request_hash,
                            const uint8_t *reply, size_t len)
{
    size_t i = s_find(c, k->caller, k->client_id);
    if (c->index[i] && c->ent[c->index[i] - 1].request_id >= k->request_id)
        return 0; /* the client's entry is this request's or a later one's */
    return lugri_retry_cache_put(c, k, request_hash, reply, len) == 0 ? 1 : -1;
}

uint64_t lugri_retry_cache_generation(const lugri_retry_cache *c)
{
    return c->generation;
}

static uint8_t *s_put_le(uint8_t *p, uint64_t v, int n)
{
    for (int i = 0; i < n; i++)
        p[i] = (uint8_t)(v >> (8 * i));
    return p + n;
}

static uint64_t s_get_le(const uint8_t *p, int n)
{
    uint64_t v = 0;
    for (int i = 0; i < n; i++)
        v |= (uint64_t)p[i] << (8 * i);
    return v;
}

#define ENTRY_HEAD 36u /* caller, client_id, request_id, hash (u64 each), reply length (u32) */

int lugri_retry_cache_encode(const lugri_retry_cache *c, uint8_t **out, size_t *len)
{
    size_t n = 4 + (size_t)c->count * ENTRY_HEAD + c->bytes;
    uint8_t *b = malloc(n), *p = b;
    if (!b)
        return LUGRE_ENOMEM;
    p = s_put_le(p, c->count, 4);
    for (uint32_t x = c->oldest; x != NONE; x = c->ent[x].prev) {
        const s_entry *e = &c->ent[x];
        p = s_put_le(p, e->caller, 8);
        p = s_put_le(p, e->client_id, 8);
        p = s_put_le(p, e->request_id, 8);
        p = s_put_le(p, e->hash, 8);
        p = s_put_le(p, e->len, 4);
        memcpy(p, e->buf, e->len);
        p += e->len;
    }
    *out = b;
    *len = n;
    return LUGRE_OK;
}

/* One pass over the payload: checks every entry, and puts them into c when put is 1. */
static int s_decode_pass(lugri_retry_cache *c, const uint8_t *buf, size_t len,
                         lugri_retry_reply_check check, int put)
{
    if (len < 4)
        return LUGRE_EINVAL;
    uint64_t count = s_get_le(buf, 4);
    size_t pos = 4;
    for (uint64_t i = 0; i < count; i++) {
        if (len - pos < ENTRY_HEAD)
            return LUGRE_EINVAL;
        const uint8_t *h = buf + pos;
        lugri_retry_key k = {.caller = s_get_le(h, 8),
                             .client_id = s_get_le(h + 8, 8),
                             .request_id = s_get_le(h + 16, 8)};
        uint64_t hash = s_get_le(h + 24, 8);
        size_t n = (size_t)s_get_le(h + 32, 4);
        pos += ENTRY_HEAD;
        if (k.client_id == 0 || n == 0 || n > len - pos)
            return LUGRE_EINVAL;
        if (!put && check && !check(buf + pos, n, k.request_id))
            return LUGRE_EINVAL;
        if (put)
            (void)lugri_retry_cache_put(c, &k, hash, buf + pos, n); /* c's bounds apply */
        pos += n;
    }
    return pos == len ? LUGRE_OK : LUGRE_EINVAL;
}

int lugri_retry_cache_decode(lugri_retry_cache *c, const uint8_t *buf, size_t len,
                             lugri_retry_reply_check check)
{
    int rc = s_decode_pass(c, buf, len, check, 0);
    return rc == LUGRE_OK ? s_decode_pass(c, buf, len, NULL, 1) : rc;
}

void lugri_retry_cache_stats(const lugri_retry_cache *c, lugri_retry_stats *out)
{
    memset(out, 0, sizeof *out);
    out->clients = c->count;
    out->bytes = c->bytes;
    out->memory = sizeof *c + (size_t)c->cap * sizeof *c->ent +
                  (c->index_mask + 1) * sizeof *c->index + c->held;
    out->replays = c->replays;
    out->stale = c->stale;
    out->evictions = c->evictions;
    out->not_cached = c->not_cached;
}

size_t lugri_retry_cache_ceiling(const lugri_retry_cache *c)
{
    return sizeof *c + (size_t)c->cap * sizeof *c->ent + (c->index_mask + 1) * sizeof *c->index +
           c->max_bytes;
}
