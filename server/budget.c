/* budget.c: see budget.h. Clients: a chained hash of string keys, each with the bytes it holds
 * and the reservations that hold its account (an account goes when the last one is released). */
#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "budget.h"
#include "hash.h"
#include "lugre/error.h"

struct lugri_budget_acct {
    lugri_budget_acct *next; /* hash chain */
    uint64_t bytes;
    uint64_t refs; /* reservations held */
    char key[];
};

struct lugri_budget {
    uint64_t limit, per_client;
    uint64_t used, daemon;
    lugri_budget_acct **buckets;
    size_t nbuckets, nclients;
};

int lugri_budget_new(lugri_budget **out, uint64_t limit, uint64_t per_client)
{
    *out = NULL;
    lugri_budget *b = calloc(1, sizeof *b);
    if (!b)
        return LUGRE_ENOMEM;
    b->nbuckets = 64;
    if (!(b->buckets = calloc(b->nbuckets, sizeof *b->buckets))) {
        free(b);
        return LUGRE_ENOMEM;
    }
    b->limit = limit;
    b->per_client = per_client;
    *out = b;
    return LUGRE_OK;
}

void lugri_budget_destroy(lugri_budget **bp)
{
    if (!bp || !*bp)
        return;
    lugri_budget *b = *bp;
    for (size_t i = 0; i < b->nbuckets; i++)
        for (lugri_budget_acct *a = b->buckets[i], *n; a; a = n) {
            n = a->next;
            free(a);
        }
    free(b->buckets);
    free(b);
    *bp = NULL;
}

static size_t s_bucket(const lugri_budget *b, const char *key)
{
    return (size_t)lugri_fnv1a(key, strlen(key)) & (b->nbuckets - 1);
}

static lugri_budget_acct *s_find(const lugri_budget *b, const char *key)
{
    for (lugri_budget_acct *a = b->buckets[s_bucket(b, key)]; a; a = a->next)
        if (strcmp(a->key, key) == 0)
            return a;
    return NULL;
}

static void s_rehash(lugri_budget *b)
{
    size_t nb = b->nbuckets * 2;
    lugri_budget_acct **nbk = calloc(nb, sizeof *nbk);
    if (!nbk)
        return; /* chains just grow longer */
    for (size_t i = 0; i < b->nbuckets; i++)
        for (lugri_budget_acct *a = b->buckets[i], *n; a; a = n) {
            n = a->next;
            size_t h = (size_t)lugri_fnv1a(a->key, strlen(a->key)) & (nb - 1);
            a->next = nbk[h];
            nbk[h] = a;
        }
    free(b->buckets);
    b->buckets = nbk;
    b->nbuckets = nb;
}

void lugri_budget_format(char *buf, size_t len, uint64_t bytes)
{
    static const char *const units[] = {"bytes", "KiB", "MiB", "GiB", "TiB"};
    double v = (double)bytes;
    int u = 0;
    while (v >= 1024.0 && u < 4)
        v /= 1024.0, u++;
    if (u == 0)
        snprintf(buf, len, "%llu bytes", (unsigned long long)bytes);
    else
        snprintf(buf, len, "%.1f %s", v, units[u]);
}

/* The refusal: which budget, what it holds, the flag that raises it, what was asked. */
static int s_refuse(char *err, size_t errlen, const char *who, uint64_t held, uint64_t limit,
                    const char *flag, const char *what, uint64_t bytes)
{
    char h[32], l[32], a[32];
    lugri_budget_format(h, sizeof h, held);
    lugri_budget_format(l, sizeof l, limit);
    lugri_budget_format(a, sizeof a, bytes);
    snprintf(err, errlen, "memory budget: %s holds %s of its %s (%s); %s asked for %s", who, h, l,
             flag, what && what[0] ? what : "the request", a);
    return LUGRE_ELIMIT;
}

/* Whether bytes more fit: the client's share (client_held, or no client) and the total. */
static int s_check(const lugri_budget *b, const uint64_t *client_held, uint64_t bytes,
                   const char *what, char *err, size_t errlen)
{
    if (client_held && b->per_client &&
        (bytes > b->per_client || *client_held > b->per_client - bytes))
        return s_refuse(err, errlen, "this client", *client_held, b->per_client,
                        "--memory-limit-per-client", what, bytes);
    if (b->limit && (bytes > b->limit || b->used > b->limit - bytes))
        return s_refuse(err, errlen, "the daemon", b->used, b->limit, "--memory-limit", what,
                        bytes);
    return LUGRE_OK;
}

int lugri_budget_reserve(lugri_budget *b, const char *key, uint64_t bytes, const char *what,
                         lugri_budget_acct **acct, char *err, size_t errlen)
{
    *acct = NULL;
    if (!b)
        return LUGRE_OK; /* no budget */
    if (!key)
        key = "";
    lugri_budget_acct *a = s_find(b, key);
    uint64_t zero = 0;
    int rc = s_check(b, a ? &a->bytes : &zero, bytes, what, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    if (!a) {
        size_t n = strlen(key);
        if (!(a = calloc(1, sizeof *a + n + 1))) {
            snprintf(err, errlen, "out of memory");
            return LUGRE_ENOMEM;
        }
        memcpy(a->key, key, n + 1);
        size_t h = s_bucket(b, key);
        a->next = b->buckets[h];
        b->buckets[h] = a;
        if (++b->nclients > b->nbuckets)
            s_rehash(b);
    }
    a->bytes += bytes;
    a->refs++;
    b->used += bytes;
    *acct = a;
    return LUGRE_OK;
}

void lugri_budget_release(lugri_budget *b, lugri_budget_acct **acct, uint64_t bytes)
{
    if (!b || !acct || !*acct)
        return;
    lugri_budget_acct *a = *acct;
    *acct = NULL;
    bytes = bytes < a->bytes ? bytes : a->bytes;
    a->bytes -= bytes;
    b->used -= bytes < b->used ? bytes : b->used;
    if (--a->refs > 0)
        return;
    lugri_budget_acct **pp = &b->buckets[s_bucket(b, a->key)];
    for (; *pp; pp = &(*pp)->next)
        if (*pp == a) {
            *pp = a->next;
            free(a);
            b->nclients--;
            return;
        }
}

int lugri_budget_resize(lugri_budget *b, lugri_budget_acct *a, uint64_t from, uint64_t to,
                        const char *what, char *err, size_t errlen)
{
    if (!b || !a)
        return LUGRE_OK;
    if (to > from) {
        int rc = s_check(b, &a->bytes, to - from, what, err, errlen);
        if (rc != LUGRE_OK)
            return rc;
        a->bytes += to - from;
        b->used += to - from;
    } else {
        uint64_t d = from - to < a->bytes ? from - to : a->bytes;
        a->bytes -= d;
        b->used -= d < b->used ? d : b->used;
    }
    return LUGRE_OK;
}

int lugri_budget_reserve_daemon(lugri_budget *b, uint64_t bytes, const char *what, char *err,
                                size_t errlen)
{
    if (!b)
        return LUGRE_OK;
    int rc = s_check(b, NULL, bytes, what, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    b->used += bytes;
    b->daemon += bytes;
    return LUGRE_OK;
}

void lugri_budget_release_daemon(lugri_budget *b, uint64_t bytes)
{
    if (!b)
        return;
    bytes = bytes < b->daemon ? bytes : b->daemon;
    b->daemon -= bytes;
    b->used -= bytes < b->used ? bytes : b->used;
}

void lugri_budget_stats_get(const lugri_budget *b, lugri_budget_stats *out)
{
    memset(out, 0, sizeof *out);
    if (!b)
        return;
    out->limit = b->limit;
    out->per_client = b->per_client;
    out->used = b->used;
    out->daemon = b->daemon;
    out->clients = (uint32_t)b->nclients;
    for (size_t i = 0; i < b->nbuckets; i++) /* at Stats only: O(clients) */
        for (const lugri_budget_acct *a = b->buckets[i]; a; a = a->next)
            if (a->bytes > out->largest_client)
                out->largest_client = a->bytes;
}

uint64_t lugri_budget_client_bytes(const lugri_budget *b, const char *key)
{
    if (!b)
        return 0;
    const lugri_budget_acct *a = s_find(b, key ? key : "");
    return a ? a->bytes : 0;
}

/* ---- the default and sizes ---------------------------------------------------------------- */

int lugri_budget_parse_size(const char *text, uint64_t *out)
{
    if (!text || !isdigit((unsigned char)text[0]))
        return -1;
    errno = 0;
    char *end = NULL;
    unsigned long long v = strtoull(text, &end, 10);
    if (errno == ERANGE)
        return -1;
    uint64_t mul = 1;
    if (*end) {
        switch (toupper((unsigned char)*end)) {
        case 'K':
            mul = 1ull << 10;
            break;
        case 'M':
            mul = 1ull << 20;
            break;
        case 'G':
            mul = 1ull << 30;
            break;
        case 'T':
            mul = 1ull << 40;
            break;
        default:
            return -1;
        }
        end++;
        if (toupper((unsigned char)*end) == 'I')
            end++;
        if (toupper((unsigned char)*end) == 'B')
            end++;
        if (*end)
            return -1;
    }
    if (v > UINT64_MAX / mul)
        return -1;
    *out = (uint64_t)v * mul;
    return 0;
}

/* The first line of a small file, without its newline; 0 when read. */
static int s_read_line(const char *path, char *buf, size_t len)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    int ok = fgets(buf, (int)len, f) != NULL;
    fclose(f);
    if (!ok)
        return -1;
    buf[strcspn(buf, "\n")] = '\0';
    return 0;
}

/* The path of this process's cgroup in /proc/self/cgroup's line that starts with prefix
 * ("0::" for v2, a v1 line "N:memory:" matched from its first colon). 0 when found. */
static int s_cgroup_path(const char *proc_root, const char *prefix, int v1, char *rel, size_t len)
{
    char path[1024], line[512];
    snprintf(path, sizeof path, "%s/self/cgroup", proc_root);
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    int found = -1;
    while (found && fgets(line, sizeof line, f)) {
        const char *p = v1 ? strchr(line, ':') : line;
        if (!p || strncmp(p, prefix, strlen(prefix)) != 0)
            continue;
        p += strlen(prefix);
        size_t n = strcspn(p, "\n");
        if (n < len) {
            memcpy(rel, p, n);
            rel[n] = '\0';
            found = 0;
        }
    }
    fclose(f);
    return found;
}

/* A limit file's value; 0: none ("max", unreadable, or v1's "no limit" near 2^63). */
static uint64_t s_limit_file(const char *root, const char *rel, const char *file)
{
    char path[1024], val[64];
    snprintf(path, sizeof path, "%s%s/%s", root, strcmp(rel, "/") ? rel : "", file);
    uint64_t v;
    if (s_read_line(path, val, sizeof val) != 0 || strcmp(val, "max") == 0 ||
        lugri_budget_parse_size(val, &v) != 0 || v >= (1ull << 62))
        return 0;
    return v;
}

/* memory.max of this process's cgroup v2; on a v1 (hybrid) system, the memory controller's
 * memory.limit_in_bytes. 0: none. */
static uint64_t s_cgroup_max(const char *proc_root, const char *cgroup_root)
{
    char rel[400], root[600];
    if (s_cgroup_path(proc_root, "0::", 0, rel, sizeof rel) == 0) {
        uint64_t v = s_limit_file(cgroup_root, rel, "memory.max");
        if (v)
            return v;
    }
    if (s_cgroup_path(proc_root, ":memory:", 1, rel, sizeof rel) != 0)
        return 0;
    snprintf(root, sizeof root, "%s/memory", cgroup_root);
    return s_limit_file(root, rel, "memory.limit_in_bytes");
}

static uint64_t s_mem_total(const char *proc_root)
{
    char path[512], line[256];
    snprintf(path, sizeof path, "%s/meminfo", proc_root);
    FILE *f = fopen(path, "r");
    if (!f)
        return 0;
    unsigned long long kib = 0;
    while (fgets(line, sizeof line, f))
        if (sscanf(line, "MemTotal: %llu kB", &kib) == 1)
            break;
    fclose(f);
    return (uint64_t)kib * 1024u;
}

uint64_t lugri_budget_default_limit(const char *proc_root, const char *cgroup_root,
                                    const char **source)
{
    uint64_t cg = s_cgroup_max(proc_root, cgroup_root), mem = s_mem_total(proc_root);
    const char *src = "";
    uint64_t m = 0;
    if (mem) {
        m = mem;
        src = "MemTotal";
    }
    if (cg && (!m || cg < m)) {
        m = cg;
        src = "cgroup memory.max";
    }
    if (source)
        *source = src;
    return m / 2;
}
