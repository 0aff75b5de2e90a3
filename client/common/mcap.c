/* mcap.c: the MCAP writer of mcap.h. Records are built in a growable buffer, then written;
 * the summary repeats the Schema and Channel records, kept as their bytes. */
#include "mcap.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum {
    S_OP_HEADER = 0x01,
    S_OP_FOOTER = 0x02,
    S_OP_SCHEMA = 0x03,
    S_OP_CHANNEL = 0x04,
    S_OP_MESSAGE = 0x05,
    S_OP_STATISTICS = 0x0B,
    S_OP_SUMMARY_OFFSET = 0x0E,
    S_OP_DATA_END = 0x0F
};

static const unsigned char s_magic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

#define S_MAX_CHANNELS 1024

typedef struct s_buf {
    unsigned char *p;
    size_t n, cap;
    int failed;
} s_buf;

struct mcap_writer {
    FILE *f;
    uint64_t pos; /* bytes written */
    int failed;
    char why[128];
    s_buf rec;      /* the record being built */
    s_buf schemas;  /* Schema records, for the summary */
    s_buf channels; /* Channel records, for the summary */
    uint16_t n_schemas, n_channels;
    uint64_t messages, first_time, last_time;
    uint64_t per_channel[S_MAX_CHANNELS + 1];
};

static void s_put(s_buf *b, const void *p, size_t n)
{
    if (b->failed)
        return;
    if (b->n + n > b->cap) {
        size_t cap = b->cap ? b->cap : 256;
        while (cap < b->n + n)
            cap *= 2;
        unsigned char *q = realloc(b->p, cap);
        if (!q) {
            b->failed = 1;
            return;
        }
        b->p = q;
        b->cap = cap;
    }
    memcpy(b->p + b->n, p, n);
    b->n += n;
}

static void s_le(s_buf *b, uint64_t v, int bytes)
{
    unsigned char x[8];
    for (int i = 0; i < bytes; i++)
        x[i] = (unsigned char)(v >> (8 * i));
    s_put(b, x, (size_t)bytes);
}

static void s_u8(s_buf *b, unsigned v)
{
    s_le(b, v, 1);
}
static void s_u16(s_buf *b, unsigned v)
{
    s_le(b, v, 2);
}
static void s_u32(s_buf *b, uint64_t v)
{
    s_le(b, v, 4);
}
static void s_u64(s_buf *b, uint64_t v)
{
    s_le(b, v, 8);
}

static void s_str(s_buf *b, const char *s)
{
    size_t n = s ? strlen(s) : 0;
    s_u32(b, n);
    s_put(b, s, n);
}

/* Starts a record: opcode and a length filled in by s_end. */
static size_t s_begin(s_buf *b, unsigned op)
{
    s_u8(b, op);
    size_t at = b->n;
    s_u64(b, 0);
    return at;
}

static void s_end(s_buf *b, size_t at)
{
    if (b->failed)
        return;
    uint64_t len = b->n - at - 8;
    for (int i = 0; i < 8; i++)
        b->p[at + (size_t)i] = (unsigned char)(len >> (8 * i));
}

static void s_write(mcap_writer *w, const void *p, size_t n)
{
    if (w->failed || n == 0)
        return;
    if (fwrite(p, 1, n, w->f) != n) {
        w->failed = 1;
        snprintf(w->why, sizeof w->why, "write: %s", strerror(errno));
        return;
    }
    w->pos += n;
}

/* Writes the record buffer out (and empties it). */
static int s_flush(mcap_writer *w)
{
    if (w->rec.failed) {
        w->failed = 1;
        snprintf(w->why, sizeof w->why, "out of memory");
    }
    s_write(w, w->rec.p, w->rec.n);
    w->rec.n = 0;
    return w->failed ? -1 : 0;
}

mcap_writer *mcap_writer_new(const char *path, const char *library, char *err, size_t errlen)
{
    mcap_writer *w = calloc(1, sizeof *w);
    if (!w) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    w->f = fopen(path, "wb");
    if (!w->f) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        free(w);
        return NULL;
    }
    setvbuf(w->f, NULL, _IOFBF, 1 << 16);
    s_write(w, s_magic, sizeof s_magic);
    size_t at = s_begin(&w->rec, S_OP_HEADER);
    s_str(&w->rec, "");
    s_str(&w->rec, library);
    s_end(&w->rec, at);
    if (s_flush(w) != 0) {
        snprintf(err, errlen, "%s: %s", path, w->why);
        fclose(w->f);
        free(w->rec.p);
        free(w);
        return NULL;
    }
    return w;
}

int mcap_writer_schema(mcap_writer *self, const char *name, const char *encoding, const void *data,
                       size_t len, uint16_t *id)
{
    if (self->n_schemas == UINT16_MAX || len > UINT32_MAX)
        return -1;
    uint16_t sid = (uint16_t)(self->n_schemas + 1);
    size_t at = s_begin(&self->rec, S_OP_SCHEMA);
    s_u16(&self->rec, sid);
    s_str(&self->rec, name);
    s_str(&self->rec, encoding);
    s_u32(&self->rec, len);
    s_put(&self->rec, data, len);
    s_end(&self->rec, at);
    s_put(&self->schemas, self->rec.p, self->rec.n);
    if (self->schemas.failed)
        self->rec.failed = 1;
    if (s_flush(self) != 0)
        return -1;
    self->n_schemas = sid;
    *id = sid;
    return 0;
}

int mcap_writer_channel(mcap_writer *self, uint16_t schema_id, const char *topic,
                        const char *message_encoding, const mcap_kv *meta, size_t n_meta,
                        uint16_t *id)
{
    if (self->n_channels >= S_MAX_CHANNELS)
        return -1;
    uint16_t cid = (uint16_t)(self->n_channels + 1);
    size_t at = s_begin(&self->rec, S_OP_CHANNEL);
    s_u16(&self->rec, cid);
    s_u16(&self->rec, schema_id);
    s_str(&self->rec, topic);
    s_str(&self->rec, message_encoding);
    uint64_t bytes = 0;
    for (size_t i = 0; i < n_meta; i++)
        bytes += 8 + strlen(meta[i].key) + strlen(meta[i].value);
    s_u32(&self->rec, bytes);
    for (size_t i = 0; i < n_meta; i++) {
        s_str(&self->rec, meta[i].key);
        s_str(&self->rec, meta[i].value);
    }
    s_end(&self->rec, at);
    s_put(&self->channels, self->rec.p, self->rec.n);
    if (self->channels.failed)
        self->rec.failed = 1;
    if (s_flush(self) != 0)
        return -1;
    self->n_channels = cid;
    *id = cid;
    return 0;
}

int mcap_writer_message(mcap_writer *self, uint16_t channel_id, uint32_t sequence,
                        uint64_t log_time, uint64_t publish_time, const void *data, size_t len)
{
    if (channel_id == 0 || channel_id > self->n_channels)
        return -1;
    unsigned char h[1 + 8 + 2 + 4 + 8 + 8];
    s_buf b = {h, 0, sizeof h, 0};
    s_u8(&b, S_OP_MESSAGE);
    s_u64(&b, 2 + 4 + 8 + 8 + (uint64_t)len);
    s_u16(&b, channel_id);
    s_u32(&b, sequence);
    s_u64(&b, log_time);
    s_u64(&b, publish_time);
    s_write(self, h, b.n);
    s_write(self, data, len);
    if (self->failed)
        return -1;
    if (self->messages == 0 || log_time < self->first_time)
        self->first_time = log_time;
    if (self->messages == 0 || log_time > self->last_time)
        self->last_time = log_time;
    self->messages++;
    self->per_channel[channel_id]++;
    return 0;
}

uint64_t mcap_writer_messages(const mcap_writer *self)
{
    return self->messages;
}

/* A Summary Offset record for the group of `op` records at [start, end). */
static void s_offset(s_buf *b, unsigned op, uint64_t start, uint64_t end)
{
    size_t at = s_begin(b, S_OP_SUMMARY_OFFSET);
    s_u8(b, op);
    s_u64(b, start);
    s_u64(b, end - start);
    s_end(b, at);
}

static void s_finish(mcap_writer *w)
{
    s_buf *r = &w->rec;
    size_t at = s_begin(r, S_OP_DATA_END);
    s_u32(r, 0);
    s_end(r, at);
    s_flush(w);

    uint64_t summary = w->pos;
    s_write(w, w->schemas.p, w->schemas.n);
    uint64_t channels = w->pos;
    s_write(w, w->channels.p, w->channels.n);
    uint64_t stats = w->pos;
    at = s_begin(r, S_OP_STATISTICS);
    s_u64(r, w->messages);
    s_u16(r, w->n_schemas);
    s_u32(r, w->n_channels);
    s_u32(r, 0); /* attachments */
    s_u32(r, 0); /* metadata */
    s_u32(r, 0); /* chunks */
    s_u64(r, w->first_time);
    s_u64(r, w->last_time);
    uint32_t used = 0;
    for (unsigned c = 1; c <= w->n_channels; c++)
        used += w->per_channel[c] ? 1u : 0u;
    s_u32(r, (uint64_t)used * 10);
    for (unsigned c = 1; c <= w->n_channels; c++)
        if (w->per_channel[c]) {
            s_u16(r, c);
            s_u64(r, w->per_channel[c]);
        }
    s_end(r, at);
    s_flush(w);
    uint64_t offsets = w->pos;
    if (w->schemas.n)
        s_offset(r, S_OP_SCHEMA, summary, channels);
    if (w->channels.n)
        s_offset(r, S_OP_CHANNEL, channels, stats);
    s_offset(r, S_OP_STATISTICS, stats, offsets);
    s_flush(w);
    at = s_begin(r, S_OP_FOOTER);
    s_u64(r, summary);
    s_u64(r, offsets);
    s_u32(r, 0);
    s_end(r, at);
    s_flush(w);
    s_write(w, s_magic, sizeof s_magic);
}

int mcap_writer_close(mcap_writer **self_p, char *err, size_t errlen)
{
    if (!self_p || !*self_p)
        return 0;
    mcap_writer *w = *self_p;
    if (!w->failed)
        s_finish(w);
    if (fclose(w->f) != 0 && !w->failed) {
        w->failed = 1;
        snprintf(w->why, sizeof w->why, "close: %s", strerror(errno));
    }
    int rc = w->failed ? -1 : 0;
    if (rc && err)
        snprintf(err, errlen, "%s", w->why);
    free(w->rec.p);
    free(w->schemas.p);
    free(w->channels.p);
    free(w);
    *self_p = NULL;
    return rc;
}
