/* trace_mcap.c: the MCAP recording of trace_mcap.h. */
#include "trace_mcap.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "descriptor.h"
#include "json_writer.h"
#include "mcap.h"
#include "numfmt.h"
#include "sample_msg.h"

#define S_MAX_SESSIONS 1024

typedef struct s_chan {
    uint32_t session;
    uint16_t id;
    sample_ctx ctx;
} s_chan;

struct trace_mcap {
    mcap_writer *w;
    uint16_t schema;
    s_chan ch[S_MAX_SESSIONS];
    size_t n;
};

#ifndef LUGRE_VERSION
#define LUGRE_VERSION "0"
#endif

trace_mcap *trace_mcap_new(const char *path, char *err, size_t errlen)
{
    trace_mcap *t = calloc(1, sizeof *t);
    if (!t) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    t->w = mcap_writer_new(path, "lugre " LUGRE_VERSION, err, errlen);
    if (!t->w) {
        free(t);
        return NULL;
    }
    if (mcap_writer_schema(t->w, LUGRE_SAMPLE_SCHEMA, "protobuf", lugre_descriptor_set,
                           lugre_descriptor_set_len, &t->schema) != 0) {
        mcap_writer_close(&t->w, err, errlen);
        free(t);
        return NULL;
    }
    return t;
}

static s_chan *s_find(trace_mcap *t, uint32_t session)
{
    for (size_t i = 0; i < t->n; i++)
        if (t->ch[i].session == session)
            return &t->ch[i];
    return NULL;
}

/* The parameters (the Configure-able fields) as a JSON object, through the JSON writer onto
 * out (an empty object when it does not fit, rather than a cut one). */
static void s_params_json(const lugre_model *m, char *out, size_t len)
{
    size_t count = 0;
    const lugre_field *f = lugre_fields(&count);
    FILE *mem = fmemopen(out, len, "w");
    if (!mem) {
        snprintf(out, len, "{}");
        return;
    }
    jw w;
    jw_init(&w, mem);
    jw_obj(&w, NULL);
    for (size_t i = 0; i < count; i++) {
        if (f[i].kind != LUGRE_FIELD_PARAM)
            continue;
        double v = lugre_field_get(m, &f[i]);
        if (f[i].is_law)
            jw_str(&w, f[i].name, lugre_law_name((lugre_law_id)v));
        else if (isfinite(v))
            jw_num(&w, f[i].name, v);
    }
    jw_end(&w, '}');
    long n = fflush(mem) == 0 && !ferror(mem) ? ftell(mem) : -1;
    fclose(mem);
    if (n < 1 || (size_t)n >= len) {
        snprintf(out, len, "{}");
        return;
    }
    out[n - 1] = '\0'; /* the writer's newline after the object: a metadata value has none */
}

static s_chan *s_channel(trace_mcap *t, uint32_t session, const lugre_session_detail *d)
{
    if (t->n == S_MAX_SESSIONS)
        return NULL;
    char topic[48], sid[16], cv[16], dt[32], params[4096];
    snprintf(topic, sizeof topic, "/lugre/session/%u", (unsigned)session);
    snprintf(sid, sizeof sid, "%u", (unsigned)session);
    mcap_kv meta[7];
    size_t nm = 0;
    meta[nm++] = (mcap_kv){"session_id", sid};
    if (d) {
        snprintf(cv, sizeof cv, "%u", (unsigned)d->info.config_version);
        num_format(dt, sizeof dt, d->info.dt);
        s_params_json(&d->model, params, sizeof params);
        meta[nm++] = (mcap_kv){"label", d->info.label};
        meta[nm++] = (mcap_kv){"preset", d->info.preset[0] ? d->info.preset : "paper-fig4"};
        meta[nm++] =
            (mcap_kv){"mode", d->info.mode == LUGRE_MODE_REALTIME ? "realtime" : "lockstep"};
        meta[nm++] = (mcap_kv){"dt", dt};
        meta[nm++] = (mcap_kv){"config_version", cv};
        meta[nm++] = (mcap_kv){"params", params};
    }
    s_chan *c = &t->ch[t->n];
    if (mcap_writer_channel(t->w, t->schema, topic, "protobuf", meta, nm, &c->id) != 0)
        return NULL;
    c->session = session;
    c->ctx.session_id = session;
    c->ctx.config_version = d ? d->info.config_version : 0;
    c->ctx.v_stick = d ? sample_v_stick(d) : 0;
    t->n++;
    return c;
}

int trace_mcap_session(trace_mcap *self, const lugre_session_detail *d)
{
    s_chan *c = s_find(self, d->info.id);
    if (c) {
        c->ctx.config_version = d->info.config_version;
        c->ctx.v_stick = sample_v_stick(d);
        return 0;
    }
    return s_channel(self, d->info.id, d) ? 0 : -1;
}

uint64_t trace_mcap_time_ns(double t)
{
    if (!(t > 0))
        return 0;
    double ns = t * 1e9;
    return ns >= 1.8e19 ? UINT64_MAX : (uint64_t)llround(ns);
}

int trace_mcap_samples(trace_mcap *self, uint32_t session, const lugre_sample *s, size_t n)
{
    s_chan *c = s_find(self, session);
    if (!c && !(c = s_channel(self, session, NULL)))
        return -1;
    uint8_t buf[SAMPLE_MSG_MAX];
    for (size_t i = 0; i < n; i++) {
        size_t len = sample_msg_pack(&s[i], &c->ctx, buf);
        uint64_t ns = trace_mcap_time_ns(s[i].t);
        if (mcap_writer_message(self->w, c->id, (uint32_t)s[i].seq, ns, ns, buf, len) != 0)
            return -1;
    }
    return 0;
}

uint64_t trace_mcap_rows(const trace_mcap *self)
{
    return mcap_writer_messages(self->w);
}

int trace_mcap_close(trace_mcap **self_p, char *err, size_t errlen)
{
    if (!self_p || !*self_p)
        return 0;
    int rc = mcap_writer_close(&(*self_p)->w, err, errlen);
    free(*self_p);
    *self_p = NULL;
    return rc;
}
