/* plot_mcap.c: reading the MCAP recordings lugre writes (mcap.h's unchunked layout: magic,
 * Header, Schema, Channel and Message records, Data End, summary) for `lugre plot`. The
 * records are walked in order up to Data End (or the end of a recording still being written);
 * the messages of channels on the lugre.v1.Sample schema are decoded with protobuf-c into
 * rows like a trace CSV's, the session column from the Sample's session_id. Another tool's MCAP
 * (other schemas only, or chunked, maybe compressed) gets a clear error rather than an empty
 * figure. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "descriptor.h"
#include "lugre/v1/lugre.pb-c.h"
#include "plot.h"

static const unsigned char s_magic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

#define S_MAX_RECORD   (64u << 20) /* a record larger than this is not one of lugre's */
#define S_MAX_DISTINCT 64

enum {
    S_OP_SCHEMA = 0x03,
    S_OP_CHANNEL = 0x04,
    S_OP_MESSAGE = 0x05,
    S_OP_CHUNK = 0x06,
    S_OP_FOOTER = 0x02,
    S_OP_DATA_END = 0x0F
};

/* What the walk has learnt. */
typedef struct s_walk {
    const char *path;
    const plot_filter *flt;
    plot_row_fn fn;
    void *arg;
    plot_csv_info *info;
    unsigned char lugre_schema[65536 / 8];  /* schema ids named lugre.v1.Sample */
    unsigned char lugre_channel[65536 / 8]; /* channel ids on such a schema */
    int have_schema;
    uint32_t seen[S_MAX_DISTINCT];
    size_t n_seen;
} s_walk;

static int s_bit(const unsigned char *set, unsigned id)
{
    return (set[id >> 3] >> (id & 7)) & 1;
}

static void s_set(unsigned char *set, unsigned id)
{
    set[id >> 3] = (unsigned char)(set[id >> 3] | (1u << (id & 7)));
}

static uint64_t s_le(const unsigned char *p, int n)
{
    uint64_t v = 0;
    for (int i = n; i-- > 0;)
        v = v << 8 | p[i];
    return v;
}

int plot_is_mcap(const char *path)
{
    unsigned char m[8];
    FILE *f = fopen(path, "rb");
    if (!f)
        return 0;
    int yes = fread(m, 1, 8, f) == 8 && memcmp(m, s_magic, 8) == 0;
    fclose(f);
    return yes;
}

/* A Schema: id, name, encoding, data. 0 ok, -1 when the body is too short. */
static int s_schema(s_walk *w, const unsigned char *b, uint64_t n)
{
    if (n < 6)
        return -1;
    unsigned id = (unsigned)s_le(b, 2);
    uint64_t nl = s_le(b + 2, 4);
    if (6 + nl > n)
        return -1;
    size_t want = strlen(LUGRE_SAMPLE_SCHEMA);
    if (nl == want && memcmp(b + 6, LUGRE_SAMPLE_SCHEMA, want) == 0) {
        s_set(w->lugre_schema, id);
        w->have_schema = 1;
    }
    return 0;
}

static int s_channel(s_walk *w, const unsigned char *b, uint64_t n)
{
    if (n < 4)
        return -1;
    if (s_bit(w->lugre_schema, (unsigned)s_le(b + 2, 2)))
        s_set(w->lugre_channel, (unsigned)s_le(b, 2));
    return 0;
}

static int s_message(s_walk *w, const unsigned char *b, uint64_t n)
{
    if (n < 22)
        return -1;
    if (!s_bit(w->lugre_channel, (unsigned)s_le(b, 2)))
        return 0;
    Lugre__V1__Sample *m = lugre__v1__sample__unpack(NULL, (size_t)(n - 22), b + 22);
    if (!m)
        return -1;
    double v[PLOT_NCOLS] = {m->timestamp,         m->x, m->v, m->z, m->l, m->friction, m->vp, m->u,
                            (double)m->session_id};
    size_t k = 0;
    while (k < w->n_seen && w->seen[k] != m->session_id)
        k++;
    if (k == w->n_seen && w->n_seen < S_MAX_DISTINCT)
        w->seen[w->n_seen++] = m->session_id;
    lugre__v1__sample__free_unpacked(m, NULL);
    const plot_filter *f = w->flt;
    if (f && ((!isnan(f->from) && !(v[PLOT_COL_T] >= f->from)) ||
              (!isnan(f->to) && !(v[PLOT_COL_T] <= f->to)) ||
              (f->has_session && v[PLOT_COL_SESSION] != (double)f->session)))
        return 0;
    w->info->rows++;
    if (w->fn)
        w->fn(w->arg, v);
    return 0;
}

/* Walks the records after the magic up to Data End (or the Footer). */
static int s_records(s_walk *w, FILE *f, char *err, size_t errlen)
{
    unsigned char *body = NULL;
    int rc = 0;
    for (;;) {
        unsigned char h[9];
        if (fread(h, 1, 9, f) != 9)
            break; /* a recording still being written (or killed): what is whole is drawn */
        uint64_t n = s_le(h + 1, 8);
        if (h[0] == S_OP_DATA_END || h[0] == S_OP_FOOTER)
            break;
        if (h[0] == S_OP_CHUNK) {
            snprintf(err, errlen,
                     "%s: a chunked MCAP file (another tool's): lugre plot reads the "
                     "recordings lugre writes",
                     w->path);
            rc = -1;
            break;
        }
        unsigned char *nb = n <= S_MAX_RECORD ? realloc(body, n ? (size_t)n : 1) : NULL;
        if (!nb) {
            snprintf(err, errlen, "%s: a record of %llu bytes: not a recording of lugre's", w->path,
                     (unsigned long long)n);
            rc = -1;
            break;
        }
        body = nb;
        if (fread(body, 1, (size_t)n, f) != n)
            break; /* the record being written */
        int bad = h[0] == S_OP_SCHEMA    ? s_schema(w, body, n)
                  : h[0] == S_OP_CHANNEL ? s_channel(w, body, n)
                  : h[0] == S_OP_MESSAGE ? s_message(w, body, n)
                                         : 0;
        if (bad) {
            snprintf(err, errlen, "%s: a malformed MCAP record (opcode 0x%02x)", w->path, h[0]);
            rc = -1;
            break;
        }
    }
    free(body);
    return rc;
}

int plot_mcap_read(const char *path, const plot_filter *flt, plot_row_fn fn, void *arg,
                   plot_csv_info *info, char *err, size_t errlen)
{
    memset(info, 0, sizeof *info);
    s_walk *w = calloc(1, sizeof *w);
    FILE *f = w ? fopen(path, "rb") : NULL;
    if (!f) {
        snprintf(err, errlen, "%s: %s", path, w ? strerror(errno) : "out of memory");
        free(w);
        return -1;
    }
    *w = (s_walk){.path = path, .flt = flt, .fn = fn, .arg = arg, .info = info};
    unsigned char m[8];
    int rc = 0;
    if (fread(m, 1, 8, f) != 8 || memcmp(m, s_magic, 8) != 0) {
        snprintf(err, errlen, "%s: not an MCAP file", path);
        rc = -1;
    }
    if (rc == 0)
        rc = s_records(w, f, err, errlen);
    if (rc == 0 && !w->have_schema) {
        snprintf(err, errlen,
                 "%s: an MCAP file without %s messages: not a recording of lugre's (lugre "
                 "trace --out, watch --out, monitor --record, simulate --csv FILE.mcap)",
                 path, LUGRE_SAMPLE_SCHEMA);
        rc = -1;
    }
    for (int k = 0; k < PLOT_NCOLS; k++)
        info->have[k] = 1;
    info->sessions = w->n_seen;
    for (size_t k = 0; k < w->n_seen && k < PLOT_MAX_TRACES; k++)
        info->session_id[k] = w->seen[k];
    free(w);
    fclose(f);
    return rc;
}

int plot_read(const char *path, const plot_filter *flt, const int *need, size_t n_need,
              plot_row_fn fn, void *arg, plot_csv_info *info, char *err, size_t errlen)
{
    if (plot_is_mcap(path)) /* it has every column */
        return plot_mcap_read(path, flt, fn, arg, info, err, errlen);
    return plot_csv_read(path, flt, need, n_need, fn, arg, info, err, errlen);
}
