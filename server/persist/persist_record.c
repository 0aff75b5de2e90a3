/* persist_record.c: the state directory's file formats (persist_record.h), each in the frame
 * of frame.h: a session file, the id counter, the retry cache. Bytes only: no files here. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frame.h"
#include "lugre/error.h"
#include "persist_record.h"

static const char s_magic_sess[8] = {'L', 'U', 'G', 'R', 'S', 'E', 'S', 'S'};
static const char s_magic_ids[8] = {'L', 'U', 'G', 'R', 'N', 'X', 'I', 'D'};
static const char s_magic_retry[8] = {'L', 'U', 'G', 'R', 'R', 'T', 'R', 'Y'};

typedef struct s_buf {
    uint8_t *p;
    size_t cap, pos;
    int bad;
} s_buf;

static void s_put(s_buf *b, const void *v, size_t n)
{
    if (b->bad || n > b->cap - b->pos) {
        b->bad = 1;
        return;
    }
    if (n)
        memcpy(b->p + b->pos, v, n);
    b->pos += n;
}

static void s_put_u64(s_buf *b, uint64_t v)
{
    uint8_t x[8];
    for (int i = 0; i < 8; i++)
        x[i] = (uint8_t)(v >> (8 * i));
    s_put(b, x, 8);
}

static void s_put_u32(s_buf *b, uint32_t v)
{
    uint8_t x[4];
    for (int i = 0; i < 4; i++)
        x[i] = (uint8_t)(v >> (8 * i));
    s_put(b, x, 4);
}

static void s_put_bytes(s_buf *b, const void *v, size_t n)
{
    if (n > UINT32_MAX) {
        b->bad = 1;
        return;
    }
    s_put_u32(b, (uint32_t)n);
    s_put(b, v, n);
}

static const uint8_t *s_get(s_buf *b, size_t n)
{
    if (b->bad || n > b->cap - b->pos) {
        b->bad = 1;
        return NULL;
    }
    const uint8_t *p = b->p + b->pos;
    b->pos += n;
    return p;
}

static uint64_t s_get_u64(s_buf *b)
{
    const uint8_t *x = s_get(b, 8);
    uint64_t v = 0;
    for (int i = 0; x && i < 8; i++)
        v |= (uint64_t)x[i] << (8 * i);
    return v;
}

static uint32_t s_get_u32(s_buf *b)
{
    const uint8_t *x = s_get(b, 4);
    uint32_t v = 0;
    for (int i = 0; x && i < 4; i++)
        v |= (uint32_t)x[i] << (8 * i);
    return v;
}

/* Length-prefixed bytes of at most max. */
static const uint8_t *s_get_bytes(s_buf *b, size_t max, size_t *n)
{
    uint32_t len = s_get_u32(b);
    *n = 0;
    if (b->bad || len > max) {
        b->bad = 1;
        return NULL;
    }
    *n = len;
    return s_get(b, len);
}

#define FAIL(...)                                                                                  \
    do {                                                                                           \
        snprintf(err, errlen, __VA_ARGS__);                                                        \
        return LUGRE_EINVAL;                                                                       \
    } while (0)

/* The frame of one of the files, its payload as a reader. */
static int s_open(const uint8_t *buf, size_t len, const char magic[8], const char *what,
                  s_buf *payload, uint32_t *version, char *err, size_t errlen)
{
    const uint8_t *p;
    size_t n;
    if (lugri_frame_open(buf, len, magic, LUGRI_PERSIST_FORMAT, what, NULL, &p, &n, version, err,
                         errlen) != LUGRE_OK)
        return LUGRE_EINVAL;
    *payload = (s_buf){.p = (uint8_t *)p, .cap = n};
    return LUGRE_OK;
}

int lugri_persist_encode(const lugri_persist_record *r, uint8_t **out, size_t *len)
{
    *out = NULL;
    *len = 0;
    size_t klen = strnlen(r->client, sizeof r->client);
    size_t olen = strnlen(r->owner, sizeof r->owner);
    if (klen > LUGRI_PERSIST_MAX_KEY || olen > LUGRI_PERSIST_MAX_KEY ||
        r->last_len > LUGRI_PERSIST_MAX_REPLY || r->snapshot_len > LUGRI_PERSIST_MAX_FILE / 2 ||
        r->made_len > LUGRI_PERSIST_MAX_REPLY)
        return LUGRE_EINVAL;
    size_t cap = LUGRI_PERSIST_HEADER + 192 + klen + olen + r->last_len + r->snapshot_len +
                 (r->has_made ? r->made_len : 0);
    uint8_t *file = calloc(1, cap);
    if (!file)
        return LUGRE_ENOMEM;
    s_buf b = {.p = file + LUGRI_PERSIST_HEADER, .cap = cap - LUGRI_PERSIST_HEADER};
    s_put_u32(&b, r->id);
    s_put_u64(&b, r->created_ms);
    s_put_u64(&b, r->last_used_ms);
    s_put_u64(&b, r->requests);
    s_put_u64(&b, r->errors);
    s_put_u64(&b, r->next_seq);
    s_put_u32(&b, r->dec_phase);
    s_put_u32(&b, r->run);
    s_put_u64(&b, r->run_target);
    s_put_bytes(&b, r->client, klen);
    s_put_bytes(&b, r->owner, olen);
    s_put_u32(&b, r->has_last ? 1u : 0u);
    s_put_u64(&b, r->last_request_id);
    s_put_u64(&b, r->last_expected);
    s_put_u64(&b, r->last_client_id);
    s_put_bytes(&b, r->last_reply, r->has_last ? r->last_len : 0);
    s_put_bytes(&b, r->snapshot, r->snapshot_len);
    s_put_u32(&b, r->has_made ? 1u : 0u);
    s_put_u64(&b, r->made_key.caller);
    s_put_u64(&b, r->made_key.client_id);
    s_put_u64(&b, r->made_key.request_id);
    s_put_u64(&b, r->made_hash);
    s_put_bytes(&b, r->made_reply, r->has_made ? r->made_len : 0);
    if (b.bad) {
        free(file);
        return LUGRE_EINTERNAL;
    }
    if (lugri_frame_seal(file, s_magic_sess, LUGRI_PERSIST_FORMAT, b.pos) != LUGRE_OK) {
        free(file);
        return LUGRE_EINTERNAL;
    }
    *out = file;
    *len = LUGRI_PERSIST_HEADER + b.pos;
    return LUGRE_OK;
}

int lugri_persist_decode(const uint8_t *buf, size_t len, lugri_persist_record *r, char *err,
                         size_t errlen)
{
    s_buf b;
    uint32_t version;
    if (s_open(buf, len, s_magic_sess, "session file", &b, &version, err, errlen) != LUGRE_OK)
        return LUGRE_EINVAL;
    lugri_persist_record x;
    memset(&x, 0, sizeof x);
    x.id = s_get_u32(&b);
    x.created_ms = s_get_u64(&b);
    x.last_used_ms = s_get_u64(&b);
    x.requests = s_get_u64(&b);
    x.errors = s_get_u64(&b);
    x.next_seq = s_get_u64(&b);
    x.dec_phase = s_get_u32(&b);
    x.run = s_get_u32(&b);
    x.run_target = s_get_u64(&b);
    size_t klen;
    const uint8_t *key = s_get_bytes(&b, LUGRI_PERSIST_MAX_KEY, &klen);
    size_t olen;
    const uint8_t *owner = s_get_bytes(&b, LUGRI_PERSIST_MAX_KEY, &olen);
    x.has_last = s_get_u32(&b);
    x.last_request_id = s_get_u64(&b);
    x.last_expected = s_get_u64(&b);
    x.last_client_id = version >= 2 ? s_get_u64(&b) : 0;
    x.last_reply = s_get_bytes(&b, LUGRI_PERSIST_MAX_REPLY, &x.last_len);
    x.snapshot = s_get_bytes(&b, LUGRI_PERSIST_MAX_FILE, &x.snapshot_len);
    if (version >= 3) {
        x.has_made = s_get_u32(&b);
        x.made_key.caller = s_get_u64(&b);
        x.made_key.client_id = s_get_u64(&b);
        x.made_key.request_id = s_get_u64(&b);
        x.made_hash = s_get_u64(&b);
        x.made_reply = s_get_bytes(&b, LUGRI_PERSIST_MAX_REPLY, &x.made_len);
    }
    if (b.bad)
        FAIL("session file: payload is malformed");
    if (b.pos != b.cap)
        FAIL("session file: %zu stray bytes after the payload", b.cap - b.pos);
    if (x.id == 0)
        FAIL("session file: session id 0");
    if (x.run > 2)
        FAIL("session file: run kind %u is unknown", x.run);
    if (x.has_last > 1 || (!x.has_last && x.last_len))
        FAIL("session file: a cached reply without its flag");
    if (x.has_made > 1 || (!x.has_made && x.made_len) || (x.has_made && !x.made_key.client_id))
        FAIL("session file: a malformed Create reply");
    if ((klen && memchr(key, '\0', klen)) || (olen && memchr(owner, '\0', olen)))
        FAIL("session file: a NUL inside a key");
    if (klen)
        memcpy(x.client, key, klen);
    x.client[klen] = '\0';
    if (olen)
        memcpy(x.owner, owner, olen);
    x.owner[olen] = '\0';
    *r = x;
    return LUGRE_OK;
}

int lugri_persist_ids_encode(uint64_t next_id, uint8_t file[LUGRI_PERSIST_IDS_FILE])
{
    memset(file, 0, LUGRI_PERSIST_IDS_FILE);
    s_buf b = {.p = file + LUGRI_PERSIST_HEADER, .cap = 8};
    s_put_u64(&b, next_id);
    return lugri_frame_seal(file, s_magic_ids, LUGRI_PERSIST_FORMAT, 8);
}

int lugri_persist_ids_decode(const uint8_t *buf, size_t len, uint64_t *next_id, char *err,
                             size_t errlen)
{
    s_buf pl;
    if (s_open(buf, len, s_magic_ids, "ids file", &pl, NULL, err, errlen) != LUGRE_OK)
        return LUGRE_EINVAL;
    uint64_t v = s_get_u64(&pl);
    if (pl.bad || pl.pos != pl.cap || v == 0 || v > (uint64_t)UINT32_MAX + 1)
        FAIL("ids file: malformed payload");
    *next_id = v;
    return LUGRE_OK;
}

int lugri_persist_retry_encode(const uint8_t *payload, size_t plen, uint8_t **out, size_t *len)
{
    *out = NULL;
    if (plen > LUGRI_PERSIST_MAX_RETRY)
        return LUGRE_ELIMIT;
    uint8_t *file = malloc(LUGRI_PERSIST_HEADER + plen);
    if (!file)
        return LUGRE_ENOMEM;
    if (plen)
        memcpy(file + LUGRI_PERSIST_HEADER, payload, plen);
    if (lugri_frame_seal(file, s_magic_retry, LUGRI_PERSIST_FORMAT, plen) != LUGRE_OK) {
        free(file);
        return LUGRE_EINTERNAL;
    }
    *out = file;
    *len = LUGRI_PERSIST_HEADER + plen;
    return LUGRE_OK;
}

int lugri_persist_retry_decode(const uint8_t *buf, size_t len, const uint8_t **payload,
                               size_t *plen, char *err, size_t errlen)
{
    s_buf pl;
    if (s_open(buf, len, s_magic_retry, "retry file", &pl, NULL, err, errlen) != LUGRE_OK)
        return LUGRE_EINVAL;
    *payload = pl.p;
    *plen = pl.cap;
    return LUGRE_OK;
}
