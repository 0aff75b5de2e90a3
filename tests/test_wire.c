/* test_wire.c: proto/wire, the lugre.v1 wire defined once: the version comes from the .proto,
 * the error map is one table both ways (checked for every value of both enums), and every
 * conversion between a core type and its message: a fully populated core value sets every
 * field of its message (walked through the message's descriptor, so a field added to the
 * .proto without its conversion fails here), and core -> msg -> bytes -> msg -> core gives
 * the same value bit for bit, NaN and infinities included. The daemon's checked readers keep
 * their refusals and field names. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugre/error.h"
#include "wire.h"
#include "wire_fit_spec.h"

#define ERRLEN 256

static void test_version_from_the_proto(void **state)
{
    (void)state;
    const ProtobufCEnumValue *major = protobuf_c_enum_descriptor_get_value_by_name(
        &lugre__v1__protocol__descriptor, "PROTOCOL_MAJOR");
    assert_non_null(major);
    assert_int_equal(LUGRI_WIRE_MAJOR, (uint32_t)major->value);
    assert_int_equal(LUGRI_WIRE_MAJOR, 1);
}

/* Every wire code comes back as a core code that maps to the same wire code. */
static void test_every_wire_code_round_trips(void **state)
{
    (void)state;
    const ProtobufCEnumDescriptor *d = &lugre__v1__error_code__descriptor;
    assert_true(d->n_values >= 10);
    for (unsigned i = 0; i < d->n_values; i++) {
        int code = d->values[i].value;
        int err = lugri_wire_err_from_code(code);
        assert_true(code == LUGRE__V1__ERROR_CODE__OK ? err == LUGRE_OK : err < 0);
        assert_int_equal(lugri_wire_code_from_err(err), code);
    }
    assert_int_equal(lugri_wire_err_from_code(1000), LUGRE_EPROTO); /* a newer daemon's */
}

/* Every core code has a wire code; the client-side ones (no answer, local I/O) and unknown
 * codes are INTERNAL if a daemon ever sent them. */
static void test_every_core_code_has_a_wire_code(void **state)
{
    (void)state;
    for (int err = LUGRE_OK; err >= LUGRE_EINTERNAL; err--) {
        Lugre__V1__ErrorCode code = lugri_wire_code_from_err(err);
        if (err == LUGRE_ETIMEOUT || err == LUGRE_EIO)
            assert_int_equal(code, LUGRE__V1__ERROR_CODE__INTERNAL);
        else
            assert_int_equal(lugri_wire_code_from_err(lugri_wire_err_from_code((int)code)), code);
    }
    assert_int_equal(lugri_wire_code_from_err(-999), LUGRE__V1__ERROR_CODE__INTERNAL);
}

static void test_inputs_and_state(void **state)
{
    (void)state;
    char err[ERRLEN], field[96];
    lugre_inputs in = {0};
    Lugre__V1__Inputs pb = LUGRE__V1__INPUTS__INIT;
    pb.vp = 0.5, pb.u = -1;
    assert_int_equal(lugri_wire_inputs_from_msg_checked(&pb, &in, "inputs.", field, sizeof field,
                                                        err, sizeof err),
                     LUGRE_OK);
    assert_true(in.vp == 0.5 && in.u == -1);
    double bad[] = {NAN, INFINITY, -INFINITY, 1e7};
    for (size_t i = 0; i < 4; i++) {
        pb.vp = bad[i];
        assert_int_equal(lugri_wire_inputs_from_msg_checked(&pb, &in, "inputs.", field,
                                                            sizeof field, err, sizeof err),
                         LUGRE_EINVAL);
        assert_string_equal(field, "inputs.vp");
    }
    pb.vp = 0, pb.u = NAN;
    assert_int_equal(
        lugri_wire_inputs_from_msg_checked(&pb, &in, "", field, sizeof field, err, sizeof err),
        LUGRE_EINVAL);
    assert_string_equal(field, "u");
    Lugre__V1__State s = LUGRE__V1__STATE__INIT;
    lugre_state st;
    s.x = 1, s.l = 2, s.v = 3, s.z = NAN;
    assert_int_equal(
        lugri_wire_state_from_msg_checked(&s, &st, "state.", field, sizeof field, err, sizeof err),
        LUGRE_EINVAL);
    assert_string_equal(field, "state.z");
    s.z = 4;
    assert_int_equal(
        lugri_wire_state_from_msg_checked(&s, &st, "state.", field, sizeof field, err, sizeof err),
        LUGRE_OK);
    assert_true(st.x == 1 && st.l == 2 && st.v == 3 && st.z == 4);
}

static void test_solver(void **state)
{
    (void)state;
    char err[ERRLEN], field[96];
    lugre_solver_opts o, def;
    lugre_solver_opts_default(&def);
    assert_int_equal(
        lugri_wire_solver_from_msg_checked(NULL, &o, field, sizeof field, err, sizeof err),
        LUGRE_OK);
    assert_memory_equal(&o, &def, sizeof o);
    Lugre__V1__SolverSettings pb = LUGRE__V1__SOLVER_SETTINGS__INIT;
    assert_int_equal(
        lugri_wire_solver_from_msg_checked(&pb, &o, field, sizeof field, err, sizeof err),
        LUGRE_OK);
    assert_true(o.dt == def.dt && o.rtol == def.rtol && o.atol == def.atol);
    pb.method = LUGRE__V1__METHOD__RK4, pb.dt = 0.001, pb.fixed_step = 1e-4;
    assert_int_equal(
        lugri_wire_solver_from_msg_checked(&pb, &o, field, sizeof field, err, sizeof err),
        LUGRE_OK);
    assert_int_equal(o.method, LUGRE_METHOD_RK4);
    assert_true(o.dt == 0.001 && o.fixed_step == 1e-4);
    pb.fixed_step = 0.01; /* above dt */
    assert_int_equal(
        lugri_wire_solver_from_msg_checked(&pb, &o, field, sizeof field, err, sizeof err),
        LUGRE_EINVAL);
    assert_string_equal(field, "solver.fixed_step");
    pb.fixed_step = 0, pb.dt = -1;
    assert_int_equal(
        lugri_wire_solver_from_msg_checked(&pb, &o, field, sizeof field, err, sizeof err),
        LUGRE_EINVAL);
    assert_string_equal(field, "solver.dt");
    pb.dt = INFINITY;
    assert_int_equal(
        lugri_wire_solver_from_msg_checked(&pb, &o, field, sizeof field, err, sizeof err),
        LUGRE_EINVAL);
    assert_string_equal(field, "solver.dt");
    pb.dt = 0, pb.method = (Lugre__V1__Method)9;
    assert_int_equal(
        lugri_wire_solver_from_msg_checked(&pb, &o, field, sizeof field, err, sizeof err),
        LUGRE_EINVAL);
    assert_string_equal(field, "solver.method");
    pb.method = 0, pb.max_internal_steps = -5;
    assert_int_equal(
        lugri_wire_solver_from_msg_checked(&pb, &o, field, sizeof field, err, sizeof err),
        LUGRE_EINVAL);
    assert_string_equal(field, "solver.max_internal_steps");
}

static Lugre__V1__Param *param(const char *name, double v, const char *text)
{
    Lugre__V1__Param *p = malloc(sizeof *p);
    lugre__v1__param__init(p);
    p->name = (char *)name;
    p->value = v;
    if (text)
        p->text = (char *)text;
    return p;
}

static int apply(lugre_model *m, int kinds, char *field, int n, ...)
{
    Lugre__V1__Param *v[8];
    va_list ap;
    va_start(ap, n);
    for (int i = 0; i < n; i++)
        v[i] = va_arg(ap, Lugre__V1__Param *);
    va_end(ap);
    char err[ERRLEN];
    int rc = lugri_wire_params_from_msg_checked(v, (size_t)n, kinds, m, field, 96, err, sizeof err);
    for (int i = 0; i < n; i++)
        free(v[i]);
    return rc;
}

static void test_params(void **state)
{
    (void)state;
    char field[96];
    lugre_model m, orig;
    lugre_model_default(&m);
    orig = m;
    assert_int_equal(apply(&m, LUGRI_WIRE_PATCH_ALL, field, 3, param("sigma2", 0.5, NULL),
                           param("law", 0, "dahl"), param("vp", 0.25, NULL)),
                     LUGRE_OK);
    assert_true(m.p.sigma2 == 0.5 && m.p.law == LUGRE_LAW_DAHL && m.in.vp == 0.25);
    assert_int_equal(apply(&m, LUGRI_WIRE_PATCH_ALL, field, 1, param("law", 2, NULL)), LUGRE_OK);
    assert_int_equal(m.p.law, LUGRE_LAW_STATIC);
    /* all or nothing: a bad entry after good ones changes nothing */
    m = orig;
    assert_int_equal(apply(&m, LUGRI_WIRE_PATCH_ALL, field, 2, param("sigma2", 0.5, NULL),
                           param("bogus", 1, NULL)),
                     LUGRE_ENOTFOUND);
    assert_string_equal(field, "params.bogus");
    assert_memory_equal(&m, &orig, sizeof m);
    assert_int_equal(apply(&m, LUGRI_WIRE_PATCH_ALL, field, 1, param("law", 0, "bogus")),
                     LUGRE_EINVAL);
    assert_string_equal(field, "params.law");
    assert_int_equal(apply(&m, LUGRI_WIRE_PATCH_ALL, field, 1, param("law", 7, NULL)),
                     LUGRE_EINVAL);
    assert_int_equal(apply(&m, LUGRI_WIRE_PATCH_ALL, field, 1, param("m", 0, NULL)), LUGRE_EINVAL);
    assert_string_equal(field, "params.m");
    assert_int_equal(apply(&m, LUGRI_WIRE_PATCH_ALL, field, 1, param("k", NAN, NULL)),
                     LUGRE_EINVAL);
    assert_string_equal(field, "params.k");
    /* relations between fields name the field the core names */
    assert_int_equal(apply(&m, LUGRI_WIRE_PATCH_ALL, field, 1, param("Fs", 1.0, NULL)),
                     LUGRE_EINVAL);
    assert_string_equal(field, "params.Fs");
    /* Configure may touch parameters only */
    assert_int_equal(apply(&m, LUGRI_WIRE_PATCH_PARAMS, field, 1, param("vp", 1, NULL)),
                     LUGRE_EINVAL);
    assert_string_equal(field, "params.vp");
    assert_int_equal(apply(&m, LUGRI_WIRE_PATCH_PARAMS, field, 1, param("x0", 1, NULL)),
                     LUGRE_EINVAL);
    assert_memory_equal(&m, &orig, sizeof m);
    /* a huge patch is refused before it is read */
    Lugre__V1__Param **many = calloc(300, sizeof *many);
    char err[ERRLEN];
    assert_int_equal(lugri_wire_params_from_msg_checked(many, 300, LUGRI_WIRE_PATCH_ALL, &m, field,
                                                        sizeof field, err, sizeof err),
                     LUGRE_EINVAL);
    assert_string_equal(field, "params");
    free(many);
}

static void test_core_to_wire(void **state)
{
    (void)state;
    lugre_model m;
    lugre_model_default(&m);
    m.p.law = LUGRE_LAW_DAHL;
    size_t nf;
    lugre_fields(&nf);
    size_t n = lugri_wire_params_count();
    assert_int_equal(n, nf);
    Lugre__V1__Param *pv = calloc(n, sizeof *pv), **p = calloc(n, sizeof *p);
    lugri_wire_params_to_msg(&m, pv, p);
    assert_string_equal(p[0]->name, "law");
    assert_string_equal(p[0]->text, "dahl");
    /* what Get sends, Create accepts: the round trip is the identity */
    lugre_model back;
    lugre_model_default(&back);
    char field[96], err[ERRLEN];
    assert_int_equal(lugri_wire_params_from_msg_checked(p, n, LUGRI_WIRE_PATCH_ALL, &back, field,
                                                        sizeof field, err, sizeof err),
                     LUGRE_OK);
    assert_memory_equal(&back, &m, sizeof m);
    /* and what the client reads of it */
    lugri_wire_params_from_msg(p, n, &back);
    assert_memory_equal(&back, &m, sizeof m);
    free(pv), free(p);
    lugre_event e = {.t = 1.5, .kind = LUGRE_EV_STICK, .direction = -1, .s = {1, 2, 3, 4}};
    Lugre__V1__Event pe;
    Lugre__V1__State ps;
    lugri_wire_event_to_msg(&e, 77, &pe, &ps);
    assert_int_equal(pe.kind, LUGRE__V1__EVENT_KIND__STICK);
    assert_int_equal(pe.step_index, 77);
    assert_true(pe.state->v == 3 && pe.t == 1.5 && pe.direction == -1);
    lugre_metrics mt = {.cycles = 3, .period = NAN, .sticking = 1};
    Lugre__V1__Metrics pm;
    lugri_wire_metrics_to_msg(&mt, &pm);
    assert_int_equal(pm.cycles, 3);
    assert_true(isnan(pm.period));
    assert_true(pm.sticking);
}

/* ---- every field of a message is set by its conversion ---------------------------------- */

/* 1 when field f of m holds a value: proto3 cannot tell a zero, an empty string or list from
 * unset, so a fully populated core value must give none of them. */
static int s_field_set(const ProtobufCMessage *m, const ProtobufCFieldDescriptor *f)
{
    const char *v = (const char *)m + f->offset;
    if (f->label == PROTOBUF_C_LABEL_REPEATED)
        return *(const size_t *)((const char *)m + f->quantifier_offset) > 0;
    switch (f->type) {
    case PROTOBUF_C_TYPE_DOUBLE: {
        double d;
        memcpy(&d, v, sizeof d);
        return d != 0 || isnan(d);
    }
    case PROTOBUF_C_TYPE_INT64:
    case PROTOBUF_C_TYPE_UINT64:
    case PROTOBUF_C_TYPE_SINT64:
    case PROTOBUF_C_TYPE_FIXED64:
    case PROTOBUF_C_TYPE_SFIXED64:
        return *(const uint64_t *)v != 0;
    case PROTOBUF_C_TYPE_STRING:
        return *(char *const *)v && (*(char *const *)v)[0];
    case PROTOBUF_C_TYPE_BYTES:
        return ((const ProtobufCBinaryData *)v)->len > 0;
    case PROTOBUF_C_TYPE_MESSAGE:
        return *(void *const *)v != NULL;
    case PROTOBUF_C_TYPE_BOOL:
        return *(const protobuf_c_boolean *)v != 0;
    default: /* 32-bit integers, enums */
        return *(const uint32_t *)v != 0;
    }
}

static int s_skipped(const char *msg, const char *field, const char *const *skip)
{
    char name[128];
    snprintf(name, sizeof name, "%s.%s", msg, field);
    for (size_t i = 0; skip && skip[i]; i++)
        if (strcmp(skip[i], name) == 0)
            return 1;
    return 0;
}

/* Every field of the n messages ms (one type) and of their sub-messages is set in at least
 * one of them (a repeated field's elements together: a Param carries a value or a text), but
 * those in skip ("Message.field": what the core type has no member for, said here so that it
 * is a decision). */
static void s_all_set_n(const ProtobufCMessage *const *ms, size_t n, const char *const *skip)
{
    assert_true(n > 0);
    const ProtobufCMessageDescriptor *d = ms[0]->descriptor;
    for (unsigned i = 0; i < d->n_fields; i++) {
        const ProtobufCFieldDescriptor *f = &d->fields[i];
        if (s_skipped(d->short_name, f->name, skip))
            continue;
        size_t set = 0, nsub = 0;
        for (size_t k = 0; k < n; k++)
            set += s_field_set(ms[k], f);
        if (!set)
            fail_msg("%s.%s is not set by its conversion", d->short_name, f->name);
        if (f->type != PROTOBUF_C_TYPE_MESSAGE)
            continue;
        const ProtobufCMessage *sub[64];
        for (size_t k = 0; k < n; k++) {
            const char *v = (const char *)ms[k] + f->offset;
            if (f->label != PROTOBUF_C_LABEL_REPEATED) {
                if (*(void *const *)v && nsub < 64)
                    sub[nsub++] = *(const ProtobufCMessage *const *)v;
                continue;
            }
            size_t c = *(const size_t *)((const char *)ms[k] + f->quantifier_offset);
            ProtobufCMessage *const *e = *(ProtobufCMessage *const *const *)v;
            for (size_t j = 0; j < c && nsub < 64; j++)
                sub[nsub++] = e[j];
        }
        s_all_set_n(sub, nsub, skip);
    }
}

static void s_all_set(const ProtobufCMessage *m, const char *const *skip)
{
    s_all_set_n(&m, 1, skip);
}

/* m packed and parsed back: what the peer reads. Free with protobuf_c_message_free_unpacked. */
static ProtobufCMessage *s_repack(const ProtobufCMessage *m)
{
    size_t n = protobuf_c_message_get_packed_size(m);
    uint8_t *buf = malloc(n ? n : 1);
    assert_non_null(buf);
    assert_int_equal(protobuf_c_message_pack(m, buf), n);
    ProtobufCMessage *back = protobuf_c_message_unpack(m->descriptor, NULL, n, buf);
    free(buf);
    assert_non_null(back);
    return back;
}

#define S_REPACK(type, m) ((type *)s_repack(&(m)->base))
#define S_FREE(m)         protobuf_c_message_free_unpacked(&(m)->base, NULL)

/* ---- fully populated core values (no zero anywhere; NaN and infinities where the wire
 * carries them) ------------------------------------------------------------------------- */

static lugre_state s_state(double k)
{
    return (lugre_state){.x = k + 0.5, .l = -k - 0.25, .v = INFINITY, .z = NAN};
}

static lugre_metrics s_metrics(void)
{
    lugre_metrics x;
    memset(&x, 0, sizeof x);
    x = (lugre_metrics){.cycles = 3,
                        .breakaways = 4,
                        .first_breakaway = 0.125,
                        .period = NAN,
                        .stick_time = 1.5,
                        .slip_time = 2.5,
                        .displacement_per_cycle = 1e-3,
                        .peak_velocity = -INFINITY,
                        .mean_velocity = 0.75,
                        .max_friction = 9.5,
                        .max_elongation = 1e-9,
                        .time_in_stick = 11,
                        .sticking = 1};
    return x;
}

static lugre_solver_opts s_solver(void)
{
    lugre_solver_opts o;
    memset(&o, 0, sizeof o);
    o = (lugre_solver_opts){.method = LUGRE_METHOD_RK4,
                            .dt = 1e-3,
                            .rtol = 1e-7,
                            .atol = 1e-11,
                            .max_step = 0.5,
                            .fixed_step = 1e-4,
                            .max_internal_steps = 777};
    return o;
}

static lugre_session_info s_info(void)
{
    lugre_session_info s;
    memset(&s, 0, sizeof s);
    s.id = 7;
    snprintf(s.label, sizeof s.label, "run-a");
    snprintf(s.owner, sizeof s.owner, "Z85key");
    snprintf(s.preset, sizeof s.preset, "paper-fig6");
    s.created_ms = 1000, s.last_used_ms = 2000, s.idle_timeout_s = 30;
    s.mode = LUGRE_MODE_REALTIME, s.realtime_factor = 2.5, s.step_index = 41, s.t = 0.41;
    s.dt = 0.01, s.config_version = 3, s.running = 1, s.shared = 1;
    s.realtime_epoch_ms = 12345.5, s.realtime_epoch_step = 40, s.state_unsaved = 1;
    return s;
}

static void s_stats(lugre_stats *s)
{
    /* every member a distinct value: the struct is all integers and one double */
    memset(s, 0, sizeof *s);
    s->sessions = 1, s->requests = 2, s->steps = 3, s->errors = 4, s->uptime_s = 5.5;
    s->samples_published = 6, s->sessions_created = 7, s->sessions_expired = 8;
    s->bytes_in = 9, s->bytes_out = 10, s->retries_replayed = 11, s->heap_in_use_bytes = 12;
    s->heap_held_bytes = 13, s->state_write_errors = 14, s->deadline_misses = 15;
    s->connections_accepted = 16, s->handshake_failures = 17, s->connections_closed = 18;
    s->fd_limit_reached = 19, s->connections_open = 20, s->fds_open = 21, s->fd_limit = 22;
    s->memory_limit_bytes = 23, s->memory_used_bytes = 24, s->memory_largest_client_bytes = 25;
    s->memory_limit_per_client_bytes = 26, s->memory_daemon_bytes = 27;
    s->state_unsaved_sessions = 28, s->memory_stream_bytes = 29;
}

static lugre_limits s_limits(void)
{
    return (lugre_limits){1 << 20, 64, 8, 10000, 4096, 100000, 1000000};
}

/* ---- round trips ------------------------------------------------------------------------ */

static void test_errors_round_trip(void **state)
{
    (void)state;
    for (int err = LUGRE_EINVAL; err >= LUGRE_EINTERNAL; err--) {
        Lugre__V1__ErrorCode code = lugri_wire_code_from_err(err);
        if (code == LUGRE__V1__ERROR_CODE__INTERNAL && err != LUGRE_EINTERNAL)
            continue; /* client-side codes a daemon never sends */
        lugre_client_error e = {.code = lugri_wire_err_from_code((int)code),
                                .wire_code = (int)code,
                                .current_step = 12};
        snprintf(e.message, sizeof e.message, "dt = -1: out of range");
        snprintf(e.field, sizeof e.field, "solver.dt");
        Lugre__V1__Error m;
        lugri_wire_error_to_msg(&e, &m);
        s_all_set(&m.base, NULL);
        Lugre__V1__Error *b = S_REPACK(Lugre__V1__Error, &m);
        lugre_client_error e2;
        assert_int_equal(lugri_wire_error_from_msg(b, &e2), e.code);
        assert_memory_equal(&e, &e2, sizeof e);
        b->message[0] = '\0'; /* no message: the code's own words */
        lugri_wire_error_from_msg(b, &e2);
        assert_string_equal(e2.message, lugre_strerror(e.code));
        S_FREE(b);
    }
}

static void test_sim_types_round_trip(void **state)
{
    (void)state;
    lugre_state s = s_state(1), s2;
    Lugre__V1__State ms;
    lugri_wire_state_to_msg(&s, &ms);
    s_all_set(&ms.base, NULL);
    Lugre__V1__State *bs = S_REPACK(Lugre__V1__State, &ms);
    lugri_wire_state_from_msg(bs, &s2);
    assert_memory_equal(&s, &s2, sizeof s);
    S_FREE(bs);

    lugre_inputs in = {.vp = -0.5, .u = NAN}, in2;
    Lugre__V1__Inputs mi;
    lugri_wire_inputs_to_msg(&in, &mi);
    s_all_set(&mi.base, NULL);
    Lugre__V1__Inputs *bi = S_REPACK(Lugre__V1__Inputs, &mi);
    lugri_wire_inputs_from_msg(bi, &in2);
    assert_memory_equal(&in, &in2, sizeof in);
    S_FREE(bi);

    lugre_outputs y = {.F = 1.25, .spring = -INFINITY, .zdot = NAN, .accel = 3e-300}, y2;
    Lugre__V1__Outputs my;
    lugri_wire_outputs_to_msg(&y, &my);
    s_all_set(&my.base, NULL);
    Lugre__V1__Outputs *by = S_REPACK(Lugre__V1__Outputs, &my);
    lugri_wire_outputs_from_msg(by, &y2);
    assert_memory_equal(&y, &y2, sizeof y);
    S_FREE(by);

    lugre_metrics x = s_metrics(), x2;
    Lugre__V1__Metrics mx;
    lugri_wire_metrics_to_msg(&x, &mx);
    s_all_set(&mx.base, NULL);
    Lugre__V1__Metrics *bx = S_REPACK(Lugre__V1__Metrics, &mx);
    lugri_wire_metrics_from_msg(bx, &x2);
    assert_memory_equal(&x, &x2, sizeof x);
    S_FREE(bx);
    lugri_wire_metrics_from_msg(NULL, &x2); /* none sent: the undefined ones are NaN */
    assert_true(isnan(x2.period) && isnan(x2.first_breakaway) && x2.cycles == 0);

    lugre_solver_opts o = s_solver(), o2;
    Lugre__V1__SolverSettings mo;
    lugri_wire_solver_to_msg(&o, &mo);
    s_all_set(&mo.base, NULL);
    Lugre__V1__SolverSettings *bo = S_REPACK(Lugre__V1__SolverSettings, &mo);
    lugri_wire_solver_from_msg(bo, &o2);
    assert_memory_equal(&o, &o2, sizeof o);
    S_FREE(bo);
}

static void test_events_round_trip(void **state)
{
    (void)state;
    for (int kind = LUGRE_EV_SLIP; kind <= LUGRE_EV_REVERSAL; kind++) {
        lugre_step_event e, e2;
        memset(&e, 0, sizeof e);
        e.ev = (lugre_event){
            .t = 0.375, .kind = (lugre_event_kind)kind, .direction = -1, .s = s_state(kind)};
        e.step_index = 99;
        Lugre__V1__Event m;
        Lugre__V1__State ms;
        lugri_wire_event_to_msg(&e.ev, e.step_index, &m, &ms);
        s_all_set(&m.base, NULL);
        Lugre__V1__Event *b = S_REPACK(Lugre__V1__Event, &m);
        lugri_wire_event_from_msg(b, &e2);
        assert_memory_equal(&e, &e2, sizeof e);
        S_FREE(b);
    }
}

static void test_params_cover_the_table(void **state)
{
    (void)state;
    lugre_model m, m2;
    size_t np;
    const lugre_preset *pre = lugre_presets(&np);
    assert_true(np > 1);
    assert_int_equal(lugre_model_preset(&m, pre[np - 1].name, NULL, 0), LUGRE_OK);
    m.p.law = LUGRE_LAW_STATIC; /* not 0: the Param of the law carries a value and a text */
    size_t n = lugri_wire_params_count();
    Lugre__V1__Param *p = calloc(n, sizeof *p), **v = calloc(n, sizeof *v);
    lugri_wire_params_to_msg(&m, p, v);
    s_all_set_n((const ProtobufCMessage *const *)v, n, NULL);
    Lugre__V1__GetReply g = LUGRE__V1__GET_REPLY__INIT;
    g.n_params = n, g.params = v;
    Lugre__V1__GetReply *b = S_REPACK(Lugre__V1__GetReply, &g);
    lugri_wire_params_from_msg(b->params, b->n_params, &m2);
    assert_memory_equal(&m, &m2, sizeof m);
    S_FREE(b);
    /* every table field is a Param of that name, in table order */
    size_t nf;
    const lugre_field *f = lugre_fields(&nf);
    for (size_t i = 0; i < nf; i++)
        assert_string_equal(v[i]->name, f[i].name);
    free(p), free(v);
    /* assignments: a number is a value, a word is text */
    const char *set[] = {"sigma2=0.5", "law=dahl"};
    lugri_wire_params pl;
    char err[ERRLEN];
    assert_int_equal(lugri_wire_assignments_to_msg(set, 2, &pl, err, sizeof err), LUGRE_OK);
    assert_int_equal(pl.n, 2);
    assert_string_equal(pl.ptrs[0]->name, "sigma2");
    assert_true(pl.ptrs[0]->value == 0.5);
    assert_string_equal(pl.ptrs[1]->text, "dahl");
    lugri_wire_params_free(&pl);
    const char *bad[] = {"sigma2"};
    assert_int_equal(lugri_wire_assignments_to_msg(bad, 1, &pl, err, sizeof err), LUGRE_EINVAL);
    assert_non_null(strstr(err, "expected name=value"));
}

static void test_sessions_round_trip(void **state)
{
    (void)state;
    lugre_session_info s = s_info(), s2;
    Lugre__V1__SessionInfo ms;
    lugri_wire_session_info_to_msg(&s, &ms);
    s_all_set(&ms.base, NULL);
    Lugre__V1__SessionInfo *bs = S_REPACK(Lugre__V1__SessionInfo, &ms);
    lugri_wire_session_info_from_msg(bs, &s2);
    assert_memory_equal(&s, &s2, sizeof s);
    S_FREE(bs);

    /* lugre_limits has no member for the memory budget (Stats carries it) */
    static const char *const no_memory[] = {"Limits.memory_limit_bytes",
                                            "Limits.memory_limit_per_client_bytes", NULL};
    lugre_hello_info h, h2;
    memset(&h, 0, sizeof h);
    h.major = 1, h.minor = 2, h.limits = s_limits();
    snprintf(h.server, sizeof h.server, "lugred 9.9");
    snprintf(h.stream_endpoint, sizeof h.stream_endpoint, "tcp://127.0.0.1:5556");
    Lugre__V1__HelloReply mh;
    Lugre__V1__Limits ml;
    lugri_wire_hello_to_msg(&h, &mh, &ml);
    s_all_set(&mh.base, no_memory);
    Lugre__V1__HelloReply *bh = S_REPACK(Lugre__V1__HelloReply, &mh);
    lugri_wire_hello_from_msg(bh, &h2);
    assert_memory_equal(&h, &h2, sizeof h);
    S_FREE(bh);

    lugre_counters k = {1, 2, 3, 4, 5, 6, 7, 8, 9}, k2;
    Lugre__V1__Counters mk;
    lugri_wire_counters_to_msg(&k, &mk);
    s_all_set(&mk.base, NULL);
    Lugre__V1__Counters *bk = S_REPACK(Lugre__V1__Counters, &mk);
    lugri_wire_counters_from_msg(bk, &k2);
    assert_memory_equal(&k, &k2, sizeof k);
    S_FREE(bk);

    /* the daemon's internals that lugre_stats does not show */
    static const char *const internal[] = {"StatsReply.ring_bytes", "StatsReply.sessions_running",
                                           "StatsReply.retry_cache_clients",
                                           "StatsReply.retry_cache_bytes", NULL};
    lugre_stats st, st2;
    s_stats(&st);
    Lugre__V1__StatsReply mst;
    lugri_wire_stats_to_msg(&st, &mst);
    s_all_set(&mst.base, internal);
    Lugre__V1__StatsReply *bst = S_REPACK(Lugre__V1__StatsReply, &mst);
    lugri_wire_stats_from_msg(bst, &st2);
    assert_memory_equal(&st, &st2, sizeof st);
    S_FREE(bst);
}

/* The requests the client packs from its option structs set every field. */
static void test_requests_set_every_field(void **state)
{
    (void)state;
    const char *set[] = {"sigma2=0.5", "law=dahl"};
    lugri_wire_params pl;
    char err[ERRLEN];
    assert_int_equal(lugri_wire_assignments_to_msg(set, 2, &pl, err, sizeof err), LUGRE_OK);
    lugre_create_opts co = (lugre_create_opts){.preset = "paper-fig6",
                                               .set = set,
                                               .n_set = 2,
                                               .solver = s_solver(),
                                               .mode = LUGRE_MODE_REALTIME,
                                               .realtime_factor = 2,
                                               .stream = 1,
                                               .decimation = 2,
                                               .batch_samples = 64,
                                               .ring_capacity = 1000,
                                               .label = "a",
                                               .shared = 1,
                                               .idle_timeout_s = 60};
    lugri_wire_create_msg cm;
    s_all_set(&lugri_wire_create_to_msg(&co, &pl, &cm)->base, NULL);

    lugre_inputs in = {0.5, 1};
    lugre_batch_item it = {.session_id = 3, .expected_step = 4, .count = 5, .inputs = &in};
    Lugre__V1__Step sm;
    Lugre__V1__Inputs im;
    lugri_wire_step_request_to_msg(&it, &sm, &im);
    s_all_set(&sm.base, NULL);

    lugre_linearize_opts lo = {.session_id = 2,
                               .preset = "paper-fig4",
                               .set = set,
                               .n_set = 2,
                               .at_state = 1,
                               .state = s_state(2)};
    Lugre__V1__Linearize lm;
    Lugre__V1__State ls;
    lugri_wire_linearize_to_msg(&lo, &pl, &lm, &ls);
    s_all_set(&lm.base, NULL);
    lugri_wire_params_free(&pl);
}

static void test_steps_round_trip(void **state)
{
    (void)state;
    lugre_step_event ev[2], ev2[2];
    memset(ev, 0, sizeof ev);
    for (int i = 0; i < 2; i++) {
        ev[i].ev =
            (lugre_event){.t = i + 0.5, .kind = LUGRE_EV_STICK, .direction = 1, .s = s_state(i)};
        ev[i].step_index = 10 + (uint64_t)i;
    }
    lugre_step_result r, r2;
    memset(&r, 0, sizeof r);
    r = (lugre_step_result){.events = ev,
                            .events_cap = 2,
                            .n_events = 2,
                            .events_dropped = 5,
                            .step_index = 12,
                            .t = 0.12,
                            .state = s_state(3),
                            .outputs = {1, 2, NAN, 4},
                            .inputs = {0.5, -1},
                            .metrics = s_metrics(),
                            .config_version = 2};
    lugri_wire_step_msg buf;
    Lugre__V1__Event me[2], *mp[2];
    Lugre__V1__State mes[2];
    Lugre__V1__StepReply *m = lugri_wire_step_to_msg(&r, &buf, me, mes, mp);
    s_all_set(&m->base, NULL);
    Lugre__V1__StepReply *b = S_REPACK(Lugre__V1__StepReply, m);
    memset(&r2, 0, sizeof r2);
    r2.events = ev2, r2.events_cap = 2;
    lugri_wire_step_from_msg(b, &r2);
    r2.events = ev; /* the only member that differs: where the events went */
    assert_memory_equal(&r, &r2, sizeof r);
    assert_memory_equal(ev, ev2, sizeof ev);
    r2.events = NULL, r2.events_cap = 0; /* no room: the events count as dropped */
    lugri_wire_step_from_msg(b, &r2);
    assert_int_equal(r2.n_events, 0);
    assert_int_equal(r2.events_dropped, 7);
    S_FREE(b);
}

static void test_traces_round_trip(void **state)
{
    (void)state;
    lugre_step_event ev[2], ev2[2];
    memset(ev, 0, sizeof ev);
    for (int i = 0; i < 2; i++) {
        ev[i].ev =
            (lugre_event){.t = i + 0.25, .kind = LUGRE_EV_SLIP, .direction = -1, .s = s_state(i)};
        ev[i].step_index = 40 + (uint64_t)i;
    }
    Lugre__V1__Event me[2], *mp[2];
    Lugre__V1__State mes[2];
    lugre_sample smp[3], smp2[3];
    for (int i = 0; i < 3; i++)
        smp[i] = (lugre_sample){.seq = 40 + (uint64_t)i,
                                .t = i + 1.0,
                                .x = NAN,
                                .v = -2.0 * i - 1,
                                .z = INFINITY,
                                .l = 0.5,
                                .F = 1e-300,
                                .vp = 7,
                                .u = -7};
    lugre_trace t, t2;
    memset(&t, 0, sizeof t);
    t = (lugre_trace){.samples = smp,
                      .cap = 3,
                      .events = ev,
                      .events_cap = 2,
                      .n = 3,
                      .n_events = 2,
                      .first_seq = 40,
                      .lost = 6,
                      .oldest_seq = 30,
                      .next_seq = 43,
                      .step_index = 43,
                      .config_version = 4};
    /* the daemon's per-batch fields lugre_trace does not carry */
    static const char *const batch_only[] = {"TraceBatch.session_id", "TraceBatch.events_dropped",
                                             "TraceBatch.deadline_misses", NULL};
    lugri_wire_trace_msg tb;
    double cols[8 * 3];
    Lugre__V1__ReadTraceReply *tm = lugri_wire_trace_to_msg(&t, &tb, cols, me, mes, mp);
    s_all_set(&tm->base, batch_only);
    Lugre__V1__ReadTraceReply *tbk = S_REPACK(Lugre__V1__ReadTraceReply, tm);
    memset(&t2, 0, sizeof t2);
    t2.samples = smp2, t2.cap = 3, t2.events = ev2, t2.events_cap = 2;
    assert_int_equal(lugri_wire_trace_from_msg(tbk, 0, 3, &t2), LUGRE_OK);
    t2.samples = smp, t2.events = ev;
    assert_memory_equal(&t, &t2, sizeof t);
    assert_memory_equal(smp, smp2, sizeof smp);
    tbk->batch->n_u = 2; /* columns of different lengths */
    assert_int_equal(lugri_wire_trace_from_msg(tbk, 0, 3, &t2), LUGRE_EPROTO);
    S_FREE(tbk);
}

static void test_linearization_round_trip(void **state)
{
    (void)state;
    lugre_linearization l, l2;
    memset(&l, 0, sizeof l);
    for (int i = 0; i < LUGRE_NSTATE; i++) {
        for (int j = 0; j < LUGRE_NSTATE; j++)
            l.J[i][j] = i * 4 + j + 0.5;
        l.eigenvalues[i] = (lugre_complex){-i - 1.0, i % 2 ? NAN : 0.25};
    }
    l.n_eigenvalues = LUGRE_NSTATE;
    l.n_charpoly = LUGRE_NSTATE;
    for (int i = 0; i < LUGRE_NSTATE; i++)
        l.charpoly[i] = i + 1.0;
    l.critical_damping = 0.75;
    l.state = s_state(4);
    lugri_wire_linearization_msg buf;
    Lugre__V1__LinearizeReply *m = lugri_wire_linearization_to_msg(&l, &buf);
    s_all_set(&m->base, NULL);
    Lugre__V1__LinearizeReply *b = S_REPACK(Lugre__V1__LinearizeReply, m);
    assert_int_equal(lugri_wire_linearization_from_msg(b, &l2), LUGRE_OK);
    assert_memory_equal(&l, &l2, sizeof l);
    b->n_jacobian = 3;
    assert_int_equal(lugri_wire_linearization_from_msg(b, &l2), LUGRE_EPROTO);
    b->n_jacobian = 16;
    S_FREE(b);
}

static lugre_fit_status s_fit_status(void)
{
    lugre_fit_status s;
    memset(&s, 0, sizeof s);
    s.job_id = 5, s.state = LUGRE_FIT_DONE, s.cancel_requested = 1, s.stage = 2, s.stages = 4;
    s.start = 3, s.iterations = 40, s.evaluations = 90, s.horizon = 1.5, s.cost = 1.25;
    s.elapsed_s = 3.5, s.has_result = 1;
    snprintf(s.message, sizeof s.message, "stage 2");
    lugre_fit_result *r = &s.result;
    r->np = 2;
    const char *names[] = {"sigma0", "Fc"};
    for (int j = 0; j < 2; j++) {
        lugre_fit_param *p = &r->param[j];
        snprintf(p->name, sizeof p->name, "%s", names[j]);
        p->value = j + 1.5, p->std_error = j ? NAN : 0.5, p->start = 2, p->lo = 0.1, p->hi = 9;
        p->determined = 1, p->bound = j ? 1 : -1, p->partner = 1 - j;
        for (int i = 0; i < 2; i++)
            r->corr[j][i] = i == j ? 1 : -0.5;
    }
    for (int c = 0; c < LUGRE_FIT_NCOL; c++)
        r->rms[c] = c + 0.5, r->noise[c] = c + 1.0, r->weight[c] = c ? 2 : INFINITY;
    r->cost = 1.125, r->converged = 1, r->iterations = 33, r->evaluations = 77;
    r->seconds = 2.5, r->residuals = 1000;
    snprintf(r->reason, sizeof r->reason, "relative reduction below ftol");
    return s;
}

static void test_fit_status_round_trip(void **state)
{
    (void)state;
    lugre_fit_status s = s_fit_status(), s2;
    lugri_wire_fit_status_msg *buf = malloc(sizeof *buf);
    Lugre__V1__FitStatusReply *m = lugri_wire_fit_status_to_msg(&s, buf);
    s_all_set(&m->base, NULL);
    Lugre__V1__FitStatusReply *b = S_REPACK(Lugre__V1__FitStatusReply, m);
    lugri_wire_fit_status_from_msg(b, &s2);
    assert_memory_equal(&s, &s2, sizeof s);
    S_FREE(b);
    /* a column absent from the trace (NaN noise) is not sent, and reads back as NaN */
    s.result.noise[2] = s.result.rms[2] = s.result.weight[2] = NAN;
    b = S_REPACK(Lugre__V1__FitStatusReply, lugri_wire_fit_status_to_msg(&s, buf));
    assert_int_equal(b->result->n_columns, LUGRE_FIT_NCOL - 1);
    lugri_wire_fit_status_from_msg(b, &s2);
    assert_memory_equal(&s, &s2, sizeof s);
    S_FREE(b);
    free(buf);
}

/* lugre_fit_opts -> Fit -> the daemon's spec and trace: the same numbers. */
static void test_fit_request_round_trip(void **state)
{
    (void)state;
    double t[4] = {0, 0.1, 0.2, 0.3}, col[LUGRE_FIT_NCOL][4], vp[4], u[4];
    for (int i = 0; i < 4; i++) {
        for (int c = 0; c < LUGRE_FIT_NCOL; c++)
            col[c][i] = c * 10 + i + 0.125;
        vp[i] = 0.01 * i, u[i] = -0.5 * i;
    }
    const char *set[] = {"sigma2=0.5", "law=dahl"}, *free_names[] = {"sigma0", "Fc"};
    double lo[] = {1e3, 0.1}, hi[] = {1e7, 10};
    lugre_fit_opts o;
    memset(&o, 0, sizeof o); /* the client library's lugre_fit_opts_init, but every weight */
    o.preset = "paper-fig4", o.set = set, o.n_set = 2, o.n = 4, o.t = t, o.vp = vp, o.u = u;
    for (int c = 0; c < LUGRE_FIT_NCOL; c++)
        o.col[c] = col[c], o.weight[c] = c + 1.0;
    o.free_names = free_names, o.n_free = 2, o.lo = lo, o.hi = hi;
    o.starts = 3, o.stages = 2, o.max_iterations = 50, o.max_seconds = 10;
    lugri_wire_params pl;
    char err[320], field[96];
    assert_int_equal(lugri_wire_assignments_to_msg(set, 2, &pl, err, sizeof err), LUGRE_OK);
    lugri_wire_fit_msg fm;
    Lugre__V1__Fit *f = lugri_wire_fit_to_msg(&o, &pl, &fm);
    s_all_set(&f->base, NULL);
    Lugre__V1__Fit *b = S_REPACK(Lugre__V1__Fit, f);
    lugri_wire_params_free(&pl);
    lugri_fit_spec *fs = calloc(1, sizeof *fs);
    lugri_trace tr;
    assert_int_equal(
        lugri_wire_fit_spec_from_msg_checked(b, 60, fs, field, sizeof field, err, sizeof err),
        LUGRE_OK);
    assert_true(fs->model.p.sigma2 == 0.5 && fs->model.p.law == LUGRE_LAW_DAHL);
    assert_int_equal(fs->np, 2);
    for (int j = 0; j < 2; j++) {
        assert_string_equal(lugri_fit_param_name(fs->free[j]), free_names[j]);
        assert_true(fs->lo[j] == lo[j] && fs->hi[j] == hi[j]);
    }
    for (int c = 0; c < LUGRE_FIT_NCOL; c++) /* both sides name the columns x, v, l, F, z */
        assert_true(fs->weight[c] == c + 1.0);
    assert_true(fs->starts == 3 && fs->stages == 2 && fs->max_iterations == 50);
    assert_true(fs->max_seconds == 10);
    assert_int_equal(
        lugri_wire_fit_trace_from_msg_checked(b, &tr, field, sizeof field, err, sizeof err),
        LUGRE_OK);
    assert_int_equal(tr.n, 4);
    assert_memory_equal(tr.t, t, sizeof t);
    assert_memory_equal(tr.vp, vp, sizeof vp);
    assert_memory_equal(tr.u, u, sizeof u);
    for (int c = 0; c < LUGRE_FIT_NCOL; c++)
        assert_memory_equal(tr.col[c], col[c], sizeof col[c]);
    lugri_trace_free(&tr);
    free(fs);
    S_FREE(b);
}

/* The daemon's refusals of a Fit keep their codes, fields and texts. */
static void test_fit_request_refusals(void **state)
{
    (void)state;
    double t[3] = {0, 0.1, 0.2}, x[3] = {0, 1e-3, 2e-3};
    Lugre__V1__FitColumn ct = LUGRE__V1__FIT_COLUMN__INIT, cx = LUGRE__V1__FIT_COLUMN__INIT;
    ct.name = "t", ct.n_values = 3, ct.values = t;
    cx.name = "x", cx.n_values = 3, cx.values = x;
    Lugre__V1__FitColumn *cols[] = {&ct, &cx};
    char *free_names[] = {"sigma0"};
    Lugre__V1__Fit f = LUGRE__V1__FIT__INIT, *b = &f;
    f.n_columns = 2, f.columns = cols, f.n_free = 1, f.free = free_names;
    char err[320], field[96];
    lugri_fit_spec *fs = calloc(1, sizeof *fs);
    lugri_trace tr;
    assert_int_equal(
        lugri_wire_fit_spec_from_msg_checked(b, 60, fs, field, sizeof field, err, sizeof err),
        LUGRE_OK);
    assert_true(fs->max_seconds == 60); /* 0 asks for the daemon's limit */
    b->max_seconds = 100;
    memset(fs, 0, sizeof *fs);
    assert_int_equal(
        lugri_wire_fit_spec_from_msg_checked(b, 60, fs, field, sizeof field, err, sizeof err),
        LUGRE_ELIMIT);
    assert_string_equal(field, "max_seconds");
    assert_non_null(strstr(err, "--fit-max-seconds"));
    b->n_free = 0;
    assert_int_equal(
        lugri_wire_fit_spec_from_msg_checked(b, 60, fs, field, sizeof field, err, sizeof err),
        LUGRE_EINVAL);
    assert_string_equal(field, "free");
    assert_string_equal(err, "fit: no parameter to estimate");
    x[2] = NAN;
    assert_int_equal(
        lugri_wire_fit_trace_from_msg_checked(b, &tr, field, sizeof field, err, sizeof err),
        LUGRE_EINVAL);
    assert_string_equal(field, "columns.x");
    assert_string_equal(err, "fit: column x, sample 2: nan is not a finite number");
    lugri_trace_free(&tr);
    ct.n_values = 2;
    assert_int_equal(
        lugri_wire_fit_trace_from_msg_checked(b, &tr, field, sizeof field, err, sizeof err),
        LUGRE_EINVAL);
    assert_string_equal(field, "columns.t");
    assert_string_equal(err, "fit: 2 samples, at least 3 needed");
    lugri_trace_free(&tr);
    free(fs);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_version_from_the_proto),
        cmocka_unit_test(test_every_wire_code_round_trips),
        cmocka_unit_test(test_every_core_code_has_a_wire_code),
        cmocka_unit_test(test_inputs_and_state),
        cmocka_unit_test(test_solver),
        cmocka_unit_test(test_params),
        cmocka_unit_test(test_core_to_wire),
        cmocka_unit_test(test_errors_round_trip),
        cmocka_unit_test(test_sim_types_round_trip),
        cmocka_unit_test(test_events_round_trip),
        cmocka_unit_test(test_params_cover_the_table),
        cmocka_unit_test(test_sessions_round_trip),
        cmocka_unit_test(test_requests_set_every_field),
        cmocka_unit_test(test_steps_round_trip),
        cmocka_unit_test(test_traces_round_trip),
        cmocka_unit_test(test_linearization_round_trip),
        cmocka_unit_test(test_fit_status_round_trip),
        cmocka_unit_test(test_fit_request_round_trip),
        cmocka_unit_test(test_fit_request_refusals),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
