/* codec.c: see codec.h. Request parsing and reply packing are the only places bytes become
 * messages; every check of a value that came off the wire (finite, in range, known enum)
 * happens in the conversions below or in the core's validators they call. */
#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"

/* ---- bytes ------------------------------------------------------------------------------ */

int lugri_codec_decode_request(const void *data, size_t len, size_t max_bytes,
                               Lugre__V1__Request **out, char *err, size_t errlen)
{
    *out = NULL;
    if (max_bytes && len > max_bytes) {
        snprintf(err, errlen,
                 "request of %zu bytes exceeds max_message_bytes %zu (lugred --max-message-bytes)",
                 len, max_bytes);
        return LUGRE_ELIMIT;
    }
    /* protobuf-c reads len bytes and no more: no terminator is needed */
    Lugre__V1__Request *r = lugre__v1__request__unpack(NULL, len, len ? data : (const void *)"");
    if (!r) {
        snprintf(err, errlen, "not a lugre.v1.Request: protobuf parse failed (%zu bytes)", len);
        return LUGRE_EPROTO;
    }
    *out = r;
    return LUGRE_OK;
}

void lugri_codec_free_request(Lugre__V1__Request *r)
{
    if (r)
        lugre__v1__request__free_unpacked(r, NULL);
}

int lugri_codec_reply_names(const uint8_t *bytes, size_t len, uint64_t request_id)
{
    Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, len, bytes);
    int ok = r && r->request_id == request_id;
    if (r)
        lugre__v1__reply__free_unpacked(r, NULL);
    return ok;
}

int lugri_codec_pack(const ProtobufCMessage *m, uint8_t **out, size_t *len)
{
    size_t n = protobuf_c_message_get_packed_size(m);
    uint8_t *buf = malloc(n ? n : 1);
    if (!buf)
        return LUGRE_ENOMEM;
    *len = protobuf_c_message_pack(m, buf);
    *out = buf;
    return LUGRE_OK;
}

/* ---- replies and errors ----------------------------------------------------------------- */

void lugri_reply_init(lugri_reply_buf *rb, uint64_t request_id)
{
    lugre__v1__reply__init(&rb->reply);
    lugre__v1__error__init(&rb->error);
    rb->reply.request_id = request_id;
    rb->message[0] = rb->field[0] = '\0';
}

int lugri_reply_nomem(lugri_reply_buf *rb)
{
    return lugri_reply_fail(rb, LUGRE_ENOMEM, NULL, "out of memory building the reply");
}

int lugri_reply_fail(lugri_reply_buf *rb, int err, const char *field, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(rb->message, sizeof rb->message, fmt, ap);
    va_end(ap);
    snprintf(rb->field, sizeof rb->field, "%s", field ? field : "");
    rb->error.code = lugri_wire_code_from_err(err);
    rb->error.message = rb->message;
    rb->error.field = rb->field;
    rb->reply.error = &rb->error;
    rb->reply.body_case = LUGRE__V1__REPLY__BODY__NOT_SET;
    return err;
}

/* ---- core -> wire ----------------------------------------------------------------------- */

Lugre__V1__State *lugri_pb_state(lugri_arena *a, const lugre_state *s)
{
    Lugre__V1__State *m = LUGRI_ARENA_NEW(a, Lugre__V1__State);
    if (!m)
        return NULL;
    lugre__v1__state__init(m);
    m->x = s->x, m->l = s->l, m->v = s->v, m->z = s->z;
    return m;
}

Lugre__V1__Inputs *lugri_pb_inputs(lugri_arena *a, const lugre_inputs *in)
{
    Lugre__V1__Inputs *m = LUGRI_ARENA_NEW(a, Lugre__V1__Inputs);
    if (!m)
        return NULL;
    lugre__v1__inputs__init(m);
    m->vp = in->vp, m->u = in->u;
    return m;
}

Lugre__V1__Outputs *lugri_pb_outputs(lugri_arena *a, const lugre_outputs *y)
{
    Lugre__V1__Outputs *m = LUGRI_ARENA_NEW(a, Lugre__V1__Outputs);
    if (!m)
        return NULL;
    lugre__v1__outputs__init(m);
    m->friction = y->F, m->spring = y->spring, m->zdot = y->zdot, m->accel = y->accel;
    return m;
}

Lugre__V1__Metrics *lugri_pb_metrics(lugri_arena *a, const lugre_metrics *x)
{
    Lugre__V1__Metrics *m = LUGRI_ARENA_NEW(a, Lugre__V1__Metrics);
    if (!m)
        return NULL;
    lugre__v1__metrics__init(m);
    m->cycles = x->cycles;
    m->breakaways = x->breakaways;
    m->first_breakaway = x->first_breakaway;
    m->period = x->period;
    m->stick_time = x->stick_time;
    m->slip_time = x->slip_time;
    m->displacement_per_cycle = x->displacement_per_cycle;
    m->peak_velocity = x->peak_velocity;
    m->mean_velocity = x->mean_velocity;
    m->max_friction = x->max_friction;
    m->max_elongation = x->max_elongation;
    m->time_in_stick = x->time_in_stick;
    m->sticking = x->sticking != 0;
    return m;
}

Lugre__V1__Event *lugri_pb_event(lugri_arena *a, const lugre_event *e, uint64_t step_index)
{
    Lugre__V1__Event *m = LUGRI_ARENA_NEW(a, Lugre__V1__Event);
    if (!m)
        return NULL;
    lugre__v1__event__init(m);
    m->t = e->t;
    m->kind = (Lugre__V1__EventKind)e->kind; /* the core's kinds are the wire's numbers */
    m->direction = e->direction;
    m->state = lugri_pb_state(a, &e->s);
    m->step_index = step_index;
    return m->state ? m : NULL;
}

Lugre__V1__SolverSettings *lugri_pb_solver(lugri_arena *a, const lugre_solver_opts *o)
{
    Lugre__V1__SolverSettings *m = LUGRI_ARENA_NEW(a, Lugre__V1__SolverSettings);
    if (!m)
        return NULL;
    lugre__v1__solver_settings__init(m);
    m->method = (Lugre__V1__Method)o->method;
    m->dt = o->dt, m->rtol = o->rtol, m->atol = o->atol;
    m->max_step = o->max_step, m->fixed_step = o->fixed_step;
    m->max_internal_steps = o->max_internal_steps;
    return m;
}

Lugre__V1__Param **lugri_pb_params(lugri_arena *a, const lugre_model *model, size_t *n)
{
    size_t nf;
    const lugre_field *f = lugre_fields(&nf);
    Lugre__V1__Param **v = lugri_arena_calloc(a, nf, sizeof *v);
    Lugre__V1__Param *p = lugri_arena_calloc(a, nf, sizeof *p);
    *n = 0;
    if (!v || !p)
        return NULL;
    for (size_t i = 0; i < nf; i++) {
        lugre__v1__param__init(&p[i]);
        p[i].name = (char *)f[i].name; /* static strings of the table: never freed */
        p[i].value = lugre_field_get(model, &f[i]);
        if (f[i].is_law) {
            const char *nm = lugre_law_name((lugre_law_id)(int)p[i].value);
            p[i].text = (char *)(nm ? nm : "");
        }
        v[i] = &p[i];
    }
    *n = nf;
    return v;
}

/* ---- wire -> core ----------------------------------------------------------------------- */

static int s_finite(double v, const char *prefix, const char *name, char *field, size_t fieldlen,
                    char *err, size_t errlen)
{
    if (isfinite(v))
        return LUGRE_OK;
    snprintf(field, fieldlen, "%s%s", prefix, name);
    snprintf(err, errlen, "%s%s = %g: must be a finite number", prefix, name, v);
    return LUGRE_EINVAL;
}

int lugri_pb_to_state(const Lugre__V1__State *in, lugre_state *out, const char *prefix, char *field,
                      size_t fieldlen, char *err, size_t errlen)
{
    int rc = LUGRE_OK;
    if (rc == LUGRE_OK)
        rc = s_finite(in->x, prefix, "x", field, fieldlen, err, errlen);
    if (rc == LUGRE_OK)
        rc = s_finite(in->l, prefix, "l", field, fieldlen, err, errlen);
    if (rc == LUGRE_OK)
        rc = s_finite(in->v, prefix, "v", field, fieldlen, err, errlen);
    if (rc == LUGRE_OK)
        rc = s_finite(in->z, prefix, "z", field, fieldlen, err, errlen);
    if (rc == LUGRE_OK)
        *out = (lugre_state){.x = in->x, .l = in->l, .v = in->v, .z = in->z};
    return rc;
}

/* The core's messages start with the offending name ("vp = ...", "dt = ..."): take it. */
static void s_field_from_message(const char *prefix, const char *msg, char *field, size_t fieldlen)
{
    size_t n = 0;
    while (msg[n] && (isalnum((unsigned char)msg[n]) || msg[n] == '_'))
        n++;
    snprintf(field, fieldlen, "%s%.*s", prefix, (int)n, msg);
}

int lugri_pb_to_inputs(const Lugre__V1__Inputs *in, lugre_inputs *out, const char *prefix,
                       char *field, size_t fieldlen, char *err, size_t errlen)
{
    int rc = s_finite(in->vp, prefix, "vp", field, fieldlen, err, errlen);
    if (rc == LUGRE_OK)
        rc = s_finite(in->u, prefix, "u", field, fieldlen, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    lugre_inputs v = {.vp = in->vp, .u = in->u};
    rc = lugre_inputs_validate(&v, err, errlen);
    if (rc != LUGRE_OK) {
        s_field_from_message(prefix, err, field, fieldlen);
        return rc;
    }
    *out = v;
    return LUGRE_OK;
}

int lugri_pb_to_solver(const Lugre__V1__SolverSettings *in, lugre_solver_opts *out, char *field,
                       size_t fieldlen, char *err, size_t errlen)
{
    lugre_solver_opts o;
    lugre_solver_opts_default(&o);
    if (in) {
        const char *pf = "solver.";
        const struct {
            const char *name;
            double v;
            double *dst;
        } d[] = {{"dt", in->dt, &o.dt},
                 {"rtol", in->rtol, &o.rtol},
                 {"atol", in->atol, &o.atol},
                 {"max_step", in->max_step, &o.max_step},
                 {"fixed_step", in->fixed_step, &o.fixed_step}};
        for (size_t i = 0; i < sizeof d / sizeof d[0]; i++) {
            int rc = s_finite(d[i].v, pf, d[i].name, field, fieldlen, err, errlen);
            if (rc != LUGRE_OK)
                return rc;
            if (d[i].v != 0)
                *d[i].dst = d[i].v;
        }
        if ((int)in->method < 0 || (int)in->method >= LUGRE_METHOD_COUNT) {
            snprintf(field, fieldlen, "solver.method");
            snprintf(err, errlen, "solver.method = %d: unknown (BDF, DOPRI5, DIRK, RK4)",
                     (int)in->method);
            return LUGRE_EINVAL;
        }
        o.method = (lugre_method)in->method;
        if (in->max_internal_steps < 0 || in->max_internal_steps > 1000000000L) {
            snprintf(field, fieldlen, "solver.max_internal_steps");
            snprintf(err, errlen, "solver.max_internal_steps = %lld must be in [0, 1e9]",
                     (long long)in->max_internal_steps);
            return LUGRE_EINVAL;
        }
        if (in->max_internal_steps)
            o.max_internal_steps = (long)in->max_internal_steps;
    }
    int rc = lugre_solver_opts_validate(&o, err, errlen);
    if (rc != LUGRE_OK) {
        s_field_from_message("solver.", err, field, fieldlen);
        return rc;
    }
    *out = o;
    return LUGRE_OK;
}

static int s_kind_allowed(const lugre_field *f, int kinds)
{
    int bit = f->kind == LUGRE_FIELD_PARAM   ? LUGRI_PATCH_PARAMS
              : f->kind == LUGRE_FIELD_INPUT ? LUGRI_PATCH_INPUTS
                                             : LUGRI_PATCH_INIT;
    return (kinds & bit) != 0;
}

int lugri_pb_apply_params(lugre_model *m, Lugre__V1__Param *const *params, size_t n, int kinds,
                          char *field, size_t fieldlen, char *err, size_t errlen)
{
    if (n > LUGRI_MAX_PARAMS_PER_REQUEST) {
        snprintf(field, fieldlen, "params");
        snprintf(err, errlen, "%zu parameters: at most %d per request", n,
                 LUGRI_MAX_PARAMS_PER_REQUEST);
        return LUGRE_EINVAL;
    }
    lugre_model work = *m;
    for (size_t i = 0; i < n; i++) {
        const Lugre__V1__Param *p = params[i];
        const char *name = p && p->name ? p->name : "";
        const lugre_field *f = lugre_field_find(name);
        snprintf(field, fieldlen, "params.%.80s", name);
        if (!f) {
            snprintf(err, errlen, "params[%zu]: unknown parameter '%.80s' (lugred --help-params)",
                     i, name);
            return LUGRE_ENOTFOUND;
        }
        if (!s_kind_allowed(f, kinds)) {
            snprintf(err, errlen, "%s: %s cannot be changed here%s", f->name,
                     f->kind == LUGRE_FIELD_INPUT ? "an input" : "an initial value",
                     f->kind == LUGRE_FIELD_INPUT ? " (use SetInputs)" : " (only at Create)");
            return LUGRE_EINVAL;
        }
        char assign[160];
        if (f->is_law && p->text && p->text[0]) {
            snprintf(assign, sizeof assign, "%s=%.64s", f->name, p->text);
        } else {
            if (!isfinite(p->value)) {
                snprintf(err, errlen, "%s = %g: must be a finite number", f->name, p->value);
                return LUGRE_EINVAL;
            }
            if (f->is_law) {
                const char *ln = lugre_law_name((lugre_law_id)(int)p->value);
                if (!ln || p->value != floor(p->value)) {
                    snprintf(err, errlen, "law = %g: unknown law (lugre, dahl, static)", p->value);
                    return LUGRE_EINVAL;
                }
                snprintf(assign, sizeof assign, "%s=%s", f->name, ln);
            } else {
                /* %.17g round-trips a double exactly; the core checks the range */
                snprintf(assign, sizeof assign, "%s=%.17g", f->name, p->value);
            }
        }
        int rc = lugre_model_set(&work, assign, err, errlen);
        if (rc != LUGRE_OK)
            return rc == LUGRE_ENOTFOUND ? LUGRE_EINVAL : rc;
    }
    int rc = lugre_model_validate(&work, err, errlen);
    if (rc != LUGRE_OK) {
        s_field_from_message("params.", err, field, fieldlen);
        return rc;
    }
    field[0] = '\0';
    *m = work;
    return LUGRE_OK;
}
