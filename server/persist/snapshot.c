/* snapshot.c: see snapshot.h. One visitor (s_visit_*) lists the fields once and serves both
 * directions, so writer and reader cannot disagree on the order. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frame.h"
#include "snapshot.h"

/* The core bumps LUGRE_SAVED_LAYOUT when lugre_sim_saved changes: then update s_visit_sim
 * (and LUGRI_SNAPSHOT_FORMAT). */
_Static_assert(LUGRE_SAVED_LAYOUT == 2u, "lugre_sim_saved changed: update snapshot.c");

static const char s_magic[8] = {'L', 'U', 'G', 'R', 'S', 'N', 'A', 'P'};

typedef struct s_io {
    uint8_t *buf;
    size_t cap, pos;
    int writing, bad;
} s_io;

static void s_bytes(s_io *io, void *p, size_t n)
{
    if (io->bad || n > io->cap - io->pos) {
        io->bad = 1;
        return;
    }
    if (io->writing)
        memcpy(io->buf + io->pos, p, n);
    else
        memcpy(p, io->buf + io->pos, n);
    io->pos += n;
}

static void s_u64(s_io *io, uint64_t *v)
{
    unsigned char b[8] = {0}; /* read back only when s_bytes filled it; gcc -O3 cannot see that */
    if (io->writing)
        for (int i = 0; i < 8; i++)
            b[i] = (unsigned char)(*v >> (8 * i));
    s_bytes(io, b, 8);
    if (!io->writing && !io->bad) {
        *v = 0;
        for (int i = 0; i < 8; i++)
            *v |= (uint64_t)b[i] << (8 * i);
    }
}

static void s_u32(s_io *io, uint32_t *v)
{
    uint64_t w = *v;
    s_u64(io, &w); /* 8 bytes on the wire keeps the visitor to one primitive */
    if (!io->writing) {
        if (w > UINT32_MAX)
            io->bad = 1;
        *v = (uint32_t)w;
    }
}

static void s_i64(s_io *io, int64_t *v)
{
    uint64_t w = (uint64_t)*v;
    s_u64(io, &w);
    if (!io->writing)
        memcpy(v, &w, sizeof w);
}

static void s_int(s_io *io, int *v)
{
    int64_t w = *v;
    s_i64(io, &w);
    if (!io->writing) {
        if (w < -2147483647 - 1 || w > 2147483647)
            io->bad = 1;
        *v = (int)w;
    }
}

static void s_long(s_io *io, long *v)
{
    int64_t w = *v;
    s_i64(io, &w);
    if (!io->writing)
        *v = (long)w;
}

static void s_f64(s_io *io, double *v)
{
    uint64_t w;
    memcpy(&w, v, sizeof w);
    s_u64(io, &w);
    if (!io->writing)
        memcpy(v, &w, sizeof w);
}

static void s_str(s_io *io, char *s, size_t size)
{
    uint32_t n = io->writing ? (uint32_t)strnlen(s, size - 1) : 0;
    s_u32(io, &n);
    if (!io->writing && n >= size) {
        io->bad = 1;
        return;
    }
    s_bytes(io, s, n);
    if (!io->writing && !io->bad) {
        s[n] = '\0';
        if (strlen(s) != n) /* an embedded NUL */
            io->bad = 1;
    }
}

/* The list below must name every parameter: a field added to lugre_params without a place in
 * the snapshot format (and a format version) fails here, not in a restored session. */
#define S_PARAM_DOUBLES 12
_Static_assert(sizeof(lugre_params) == offsetof(lugre_params, m) + S_PARAM_DOUBLES * sizeof(double),
               "lugre_params changed: add the parameter to s_visit_params and the format version");
_Static_assert(offsetof(lugre_params, v_reg) ==
                   offsetof(lugre_params, m) + (S_PARAM_DOUBLES - 1) * sizeof(double),
               "lugre_params' doubles are not m..v_reg in a row: update s_visit_params");

static void s_visit_params(s_io *io, lugre_params *p)
{
    int law = (int)p->law;
    s_int(io, &law);
    p->law = (lugre_law_id)law;
    double *d[] = {&p->m,  &p->k,  &p->sigma0, &p->sigma1, &p->sigma2,  &p->Fc,
                   &p->Fs, &p->vs, &p->alpha,  &p->vd,     &p->v_stick, &p->v_reg};
    _Static_assert(sizeof d / sizeof d[0] == S_PARAM_DOUBLES, "s_visit_params lists every double");
    for (size_t i = 0; i < sizeof d / sizeof d[0]; i++)
        s_f64(io, d[i]);
}

static void s_visit_inputs(s_io *io, lugre_inputs *in)
{
    s_f64(io, &in->vp);
    s_f64(io, &in->u);
}

static void s_visit_state(s_io *io, lugre_state *s)
{
    s_f64(io, &s->x);
    s_f64(io, &s->l);
    s_f64(io, &s->v);
    s_f64(io, &s->z);
}

static void s_visit_acc(s_io *io, lugre_metrics_acc *a)
{
    double *d1[] = {&a->t0, &a->x0, &a->t_last, &a->x_last};
    for (size_t i = 0; i < 4; i++)
        s_f64(io, d1[i]);
    s_int(io, &a->sticking);
    s_int(io, &a->have_stick_start);
    double *d2[] = {&a->last_stick_start, &a->last_breakaway, &a->last_stick_x,
                    &a->first_breakaway};
    for (size_t i = 0; i < 4; i++)
        s_f64(io, d2[i]);
    s_u64(io, &a->cycles);
    s_u64(io, &a->breakaways);
    s_u64(io, &a->n_complete);
    double *d3[] = {&a->sum_period,    &a->sum_stick, &a->sum_slip, &a->sum_disp, &a->stick_since,
                    &a->time_in_stick, &a->peak_v,    &a->max_F,    &a->max_l};
    for (size_t i = 0; i < sizeof d3 / sizeof d3[0]; i++)
        s_f64(io, d3[i]);
}

/* format: 1 (before the restart point) or 2 */
static void s_visit_sim(s_io *io, lugre_sim_saved *sv, uint32_t format)
{
    s_u32(io, &sv->layout);
    s_visit_params(io, &sv->model.p);
    s_visit_inputs(io, &sv->model.in);
    s_visit_state(io, &sv->model.x0);
    int method = (int)sv->opts.method;
    s_int(io, &method);
    sv->opts.method = (lugre_method)method;
    s_f64(io, &sv->opts.dt);
    s_f64(io, &sv->opts.rtol);
    s_f64(io, &sv->opts.atol);
    s_f64(io, &sv->opts.max_step);
    s_f64(io, &sv->opts.fixed_step);
    s_long(io, &sv->opts.max_internal_steps);
    s_visit_inputs(io, &sv->in);
    s_int(io, &sv->has_pending);
    s_visit_params(io, &sv->pending);
    s_visit_inputs(io, &sv->pending_in);
    s_int(io, &sv->has_pending_in);
    s_u64(io, &sv->step_index);
    s_u32(io, &sv->config_version);
    s_u32(io, &sv->active_version);
    s_f64(io, &sv->t);
    for (int i = 0; i < LUGRE_NSTATE; i++)
        s_f64(io, &sv->y[i]);
    s_visit_acc(io, &sv->acc);
    if (format >= 2) {
        s_u64(io, &sv->restart_index);
        for (int i = 0; i < LUGRE_NSTATE; i++)
            s_f64(io, &sv->restart_y[i]);
    }
}

static void s_visit_meta(s_io *io, lugri_snapshot_meta *m)
{
    s_u32(io, &m->source_id);
    s_u32(io, &m->mode);
    s_f64(io, &m->rt_factor);
    s_u32(io, &m->shared);
    s_u32(io, &m->idle_timeout_s);
    s_u32(io, &m->stream_enabled);
    s_u32(io, &m->decimation);
    s_u32(io, &m->batch);
    s_u32(io, &m->ring_capacity);
    s_u64(io, &m->steps);
    s_str(io, m->label, sizeof m->label);
    s_str(io, m->preset, sizeof m->preset);
}

#define PAYLOAD_MAX 4096u /* the fields above take about 1.1 KiB with the longest label */

int lugri_snapshot_encode(const lugre_sim_saved *sv, const lugri_snapshot_meta *m, uint8_t **out,
                          size_t *len)
{
    uint8_t *blob = calloc(1, LUGRI_SNAPSHOT_HEADER + PAYLOAD_MAX);
    if (!blob)
        return LUGRE_ENOMEM;
    lugre_sim_saved svc = *sv;
    lugri_snapshot_meta mc = *m;
    s_io io = {.buf = blob + LUGRI_SNAPSHOT_HEADER, .cap = PAYLOAD_MAX, .writing = 1};
    s_visit_sim(&io, &svc, LUGRI_SNAPSHOT_FORMAT);
    s_visit_meta(&io, &mc);
    if (io.bad || lugri_frame_seal(blob, s_magic, LUGRI_SNAPSHOT_FORMAT, io.pos) != LUGRE_OK) {
        free(blob);
        return LUGRE_EINTERNAL;
    }
    *out = blob;
    *len = LUGRI_SNAPSHOT_HEADER + io.pos;
    return LUGRE_OK;
}

#define FAIL(...)                                                                                  \
    do {                                                                                           \
        snprintf(err, errlen, __VA_ARGS__);                                                        \
        return LUGRE_EINVAL;                                                                       \
    } while (0)

static int s_check_meta(const lugri_snapshot_meta *m, char *err, size_t errlen)
{
    if (m->mode > 1)
        FAIL("snapshot: mode %u is unknown", m->mode);
    if (!isfinite(m->rt_factor) || m->rt_factor <= 0 || m->rt_factor > 1e6)
        FAIL("snapshot: realtime_factor out of range");
    if (m->shared > 1 || m->stream_enabled > 1)
        FAIL("snapshot: a flag is neither 0 nor 1");
    if (m->decimation == 0 || m->batch == 0)
        FAIL("snapshot: decimation and batch must be >= 1");
    if (m->stream_enabled && m->ring_capacity == 0)
        FAIL("snapshot: streaming without a ring");
    return LUGRE_OK;
}

int lugri_snapshot_decode(const uint8_t *buf, size_t len, lugre_sim_saved *sv,
                          lugri_snapshot_meta *m, char *err, size_t errlen)
{
    const uint8_t *payload;
    size_t plen;
    uint32_t version;
    if (lugri_frame_open(buf, len, s_magic, LUGRI_SNAPSHOT_FORMAT, "snapshot",
                         "not a lugred snapshot", &payload, &plen, &version, err,
                         errlen) != LUGRE_OK)
        return LUGRE_EINVAL;
    lugre_sim_saved s;
    lugri_snapshot_meta mm;
    memset(&s, 0, sizeof s);
    memset(&mm, 0, sizeof mm);
    s_io io = {.buf = (uint8_t *)payload, .cap = plen, .writing = 0};
    s_visit_sim(&io, &s, version);
    s_visit_meta(&io, &mm);
    if (io.bad)
        FAIL("snapshot: payload is malformed");
    if (io.pos != plen)
        FAIL("snapshot: %zu stray bytes after the payload", plen - io.pos);
    if (version == 1 && s.layout == 1) {
        /* no restart point: the session restarts at the snapshot (not bit for bit, as
         * before format 2) */
        s.layout = LUGRE_SAVED_LAYOUT;
        s.restart_index = s.step_index;
        memcpy(s.restart_y, s.y, sizeof s.y);
    }
    if (s.layout != LUGRE_SAVED_LAYOUT)
        FAIL("snapshot: simulator layout %u, this daemon reads %u", s.layout, LUGRE_SAVED_LAYOUT);
    if (s_check_meta(&mm, err, errlen) != LUGRE_OK)
        return LUGRE_EINVAL;
    *sv = s;
    *m = mm;
    return LUGRE_OK;
}
