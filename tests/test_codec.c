/* test_codec.c: bytes <-> messages with limits, the error-reply builder and code mapping,
 * and the wire <-> core conversions with their field naming (server/requests/codec.c), plus the
 * reply arena (server/requests/arena.c) they allocate from. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "arena.h"
#include "codec.h"

#define ERRLEN 256

static void test_decode_limits(void **state)
{
    (void)state;
    char err[ERRLEN];
    Lugre__V1__Request *r = NULL;
    static const uint8_t garbage[] = {0xff, 0xff, 0xff, 0xff, 0xff, 0xff};
    assert_int_equal(lugri_codec_decode_request(garbage, sizeof garbage, 0, &r, err, sizeof err),
                     LUGRE_EPROTO);
    assert_null(r);
    assert_non_null(strstr(err, "parse"));
    uint8_t big[300] = {0};
    assert_int_equal(lugri_codec_decode_request(big, sizeof big, 256, &r, err, sizeof err),
                     LUGRE_ELIMIT);
    assert_non_null(strstr(err, "max_message_bytes"));
    /* zero bytes are a valid, empty Request */
    assert_int_equal(lugri_codec_decode_request(NULL, 0, 256, &r, err, sizeof err), LUGRE_OK);
    assert_int_equal(r->body_case, LUGRE__V1__REQUEST__BODY__NOT_SET);
    lugri_codec_free_request(r);
    /* a round trip */
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Step st = LUGRE__V1__STEP__INIT;
    st.session_id = 3, st.expected_step = 12, st.count = 4;
    q.request_id = 99, q.body_case = LUGRE__V1__REQUEST__BODY_STEP, q.step = &st;
    uint8_t *buf;
    size_t len;
    assert_int_equal(lugri_codec_pack(&q.base, &buf, &len), LUGRE_OK);
    assert_int_equal(lugri_codec_decode_request(buf, len, 1024, &r, err, sizeof err), LUGRE_OK);
    assert_int_equal(r->request_id, 99);
    assert_int_equal(r->step->expected_step, 12);
    lugri_codec_free_request(r);
    /* every truncation of it is refused or parses to a prefix, never crashes */
    for (size_t n = 0; n < len; n++) {
        int rc = lugri_codec_decode_request(buf, n, 1024, &r, err, sizeof err);
        assert_true(rc == LUGRE_OK || rc == LUGRE_EPROTO);
        lugri_codec_free_request(r);
        r = NULL;
    }
    free(buf);
}

static void test_errors(void **state)
{
    (void)state;
    static const struct {
        int err;
        int code;
    } map[] = {
        {LUGRE_EINVAL, LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT},
        {LUGRE_EPROTO, LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT},
        {LUGRE_ENOTFOUND, LUGRE__V1__ERROR_CODE__NOT_FOUND},
        {LUGRE_ESTATE, LUGRE__V1__ERROR_CODE__FAILED_PRECONDITION},
        {LUGRE_ELIMIT, LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED},
        {LUGRE_ENOMEM, LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED},
        {LUGRE_EPERM, LUGRE__V1__ERROR_CODE__PERMISSION_DENIED},
        {LUGRE_EAUTH, LUGRE__V1__ERROR_CODE__UNAUTHENTICATED},
        {LUGRE_ESOLVER, LUGRE__V1__ERROR_CODE__SOLVER_FAILED},
        {LUGRE_EUNSTABLE, LUGRE__V1__ERROR_CODE__SOLVER_FAILED},
        {LUGRE_EUNIMPL, LUGRE__V1__ERROR_CODE__UNIMPLEMENTED},
        {LUGRE_EINTERNAL, LUGRE__V1__ERROR_CODE__INTERNAL},
        {LUGRE_OK, LUGRE__V1__ERROR_CODE__OK},
    };
    for (size_t i = 0; i < sizeof map / sizeof map[0]; i++)
        assert_int_equal(lugri_wire_code_from_err(map[i].err), map[i].code);
    lugri_reply_buf rb;
    lugri_reply_init(&rb, 17);
    rb.reply.body_case = LUGRE__V1__REPLY__BODY_STATS; /* a half-built body is dropped */
    assert_int_equal(lugri_reply_fail(&rb, LUGRE_ELIMIT, "count", "count %u too big", 7u),
                     LUGRE_ELIMIT);
    uint8_t *buf;
    size_t len;
    assert_int_equal(lugri_codec_pack(&rb.reply.base, &buf, &len), LUGRE_OK);
    Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, len, buf);
    assert_non_null(r);
    assert_int_equal(r->request_id, 17);
    assert_int_equal(r->body_case, LUGRE__V1__REPLY__BODY__NOT_SET);
    assert_int_equal(r->error->code, LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED);
    assert_string_equal(r->error->field, "count");
    assert_string_equal(r->error->message, "count 7 too big");
    lugre__v1__reply__free_unpacked(r, NULL);
    free(buf);
    /* long messages are cut, not overrun */
    char longmsg[1000];
    memset(longmsg, 'x', sizeof longmsg - 1);
    longmsg[sizeof longmsg - 1] = '\0';
    lugri_reply_fail(&rb, LUGRE_EINVAL, longmsg, "%s", longmsg);
    assert_true(strlen(rb.message) < sizeof rb.message);
    assert_true(strlen(rb.field) < sizeof rb.field);
}

static void test_inputs_and_state(void **state)
{
    (void)state;
    char err[ERRLEN], field[96];
    lugre_inputs in = {0};
    Lugre__V1__Inputs pb = LUGRE__V1__INPUTS__INIT;
    pb.vp = 0.5, pb.u = -1;
    assert_int_equal(lugri_pb_to_inputs(&pb, &in, "inputs.", field, sizeof field, err, sizeof err),
                     LUGRE_OK);
    assert_true(in.vp == 0.5 && in.u == -1);
    double bad[] = {NAN, INFINITY, -INFINITY, 1e7};
    for (size_t i = 0; i < 4; i++) {
        pb.vp = bad[i];
        assert_int_equal(
            lugri_pb_to_inputs(&pb, &in, "inputs.", field, sizeof field, err, sizeof err),
            LUGRE_EINVAL);
        assert_string_equal(field, "inputs.vp");
    }
    pb.vp = 0, pb.u = NAN;
    assert_int_equal(lugri_pb_to_inputs(&pb, &in, "", field, sizeof field, err, sizeof err),
                     LUGRE_EINVAL);
    assert_string_equal(field, "u");
    Lugre__V1__State s = LUGRE__V1__STATE__INIT;
    lugre_state st;
    s.x = 1, s.l = 2, s.v = 3, s.z = NAN;
    assert_int_equal(lugri_pb_to_state(&s, &st, "state.", field, sizeof field, err, sizeof err),
                     LUGRE_EINVAL);
    assert_string_equal(field, "state.z");
    s.z = 4;
    assert_int_equal(lugri_pb_to_state(&s, &st, "state.", field, sizeof field, err, sizeof err),
                     LUGRE_OK);
    assert_true(st.x == 1 && st.l == 2 && st.v == 3 && st.z == 4);
}

static void test_solver(void **state)
{
    (void)state;
    char err[ERRLEN], field[96];
    lugre_solver_opts o, def;
    lugre_solver_opts_default(&def);
    assert_int_equal(lugri_pb_to_solver(NULL, &o, field, sizeof field, err, sizeof err), LUGRE_OK);
    assert_memory_equal(&o, &def, sizeof o);
    Lugre__V1__SolverSettings pb = LUGRE__V1__SOLVER_SETTINGS__INIT;
    assert_int_equal(lugri_pb_to_solver(&pb, &o, field, sizeof field, err, sizeof err), LUGRE_OK);
    assert_true(o.dt == def.dt && o.rtol == def.rtol && o.atol == def.atol);
    pb.method = LUGRE__V1__METHOD__RK4, pb.dt = 0.001, pb.fixed_step = 1e-4;
    assert_int_equal(lugri_pb_to_solver(&pb, &o, field, sizeof field, err, sizeof err), LUGRE_OK);
    assert_int_equal(o.method, LUGRE_METHOD_RK4);
    assert_true(o.dt == 0.001 && o.fixed_step == 1e-4);
    pb.fixed_step = 0.01; /* above dt */
    assert_int_equal(lugri_pb_to_solver(&pb, &o, field, sizeof field, err, sizeof err),
                     LUGRE_EINVAL);
    assert_string_equal(field, "solver.fixed_step");
    pb.fixed_step = 0, pb.dt = -1;
    assert_int_equal(lugri_pb_to_solver(&pb, &o, field, sizeof field, err, sizeof err),
                     LUGRE_EINVAL);
    assert_string_equal(field, "solver.dt");
    pb.dt = INFINITY;
    assert_int_equal(lugri_pb_to_solver(&pb, &o, field, sizeof field, err, sizeof err),
                     LUGRE_EINVAL);
    assert_string_equal(field, "solver.dt");
    pb.dt = 0, pb.method = (Lugre__V1__Method)9;
    assert_int_equal(lugri_pb_to_solver(&pb, &o, field, sizeof field, err, sizeof err),
                     LUGRE_EINVAL);
    assert_string_equal(field, "solver.method");
    pb.method = 0, pb.max_internal_steps = -5;
    assert_int_equal(lugri_pb_to_solver(&pb, &o, field, sizeof field, err, sizeof err),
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
    int rc = lugri_pb_apply_params(m, v, (size_t)n, kinds, field, 96, err, sizeof err);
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
    assert_int_equal(apply(&m, LUGRI_PATCH_ALL, field, 3, param("sigma2", 0.5, NULL),
                           param("law", 0, "dahl"), param("vp", 0.25, NULL)),
                     LUGRE_OK);
    assert_true(m.p.sigma2 == 0.5 && m.p.law == LUGRE_LAW_DAHL && m.in.vp == 0.25);
    assert_int_equal(apply(&m, LUGRI_PATCH_ALL, field, 1, param("law", 2, NULL)), LUGRE_OK);
    assert_int_equal(m.p.law, LUGRE_LAW_STATIC);
    /* all or nothing: a bad entry after good ones changes nothing */
    m = orig;
    assert_int_equal(
        apply(&m, LUGRI_PATCH_ALL, field, 2, param("sigma2", 0.5, NULL), param("bogus", 1, NULL)),
        LUGRE_ENOTFOUND);
    assert_string_equal(field, "params.bogus");
    assert_memory_equal(&m, &orig, sizeof m);
    assert_int_equal(apply(&m, LUGRI_PATCH_ALL, field, 1, param("law", 0, "bogus")), LUGRE_EINVAL);
    assert_string_equal(field, "params.law");
    assert_int_equal(apply(&m, LUGRI_PATCH_ALL, field, 1, param("law", 7, NULL)), LUGRE_EINVAL);
    assert_int_equal(apply(&m, LUGRI_PATCH_ALL, field, 1, param("m", 0, NULL)), LUGRE_EINVAL);
    assert_string_equal(field, "params.m");
    assert_int_equal(apply(&m, LUGRI_PATCH_ALL, field, 1, param("k", NAN, NULL)), LUGRE_EINVAL);
    assert_string_equal(field, "params.k");
    /* relations between fields name the field the core names */
    assert_int_equal(apply(&m, LUGRI_PATCH_ALL, field, 1, param("Fs", 1.0, NULL)), LUGRE_EINVAL);
    assert_string_equal(field, "params.Fs");
    /* Configure may touch parameters only */
    assert_int_equal(apply(&m, LUGRI_PATCH_PARAMS, field, 1, param("vp", 1, NULL)), LUGRE_EINVAL);
    assert_string_equal(field, "params.vp");
    assert_int_equal(apply(&m, LUGRI_PATCH_PARAMS, field, 1, param("x0", 1, NULL)), LUGRE_EINVAL);
    assert_memory_equal(&m, &orig, sizeof m);
    /* a huge patch is refused before it is read */
    Lugre__V1__Param **many = calloc(300, sizeof *many);
    char err[ERRLEN];
    assert_int_equal(
        lugri_pb_apply_params(&m, many, 300, LUGRI_PATCH_ALL, field, sizeof field, err, sizeof err),
        LUGRE_EINVAL);
    assert_string_equal(field, "params");
    free(many);
}

static void test_core_to_wire(void **state)
{
    (void)state;
    lugri_arena a;
    lugri_arena_init(&a, 0);
    lugre_model m;
    lugre_model_default(&m);
    m.p.law = LUGRE_LAW_DAHL;
    size_t n, nf;
    lugre_fields(&nf);
    Lugre__V1__Param **p = lugri_pb_params(&a, &m, &n);
    assert_non_null(p);
    assert_int_equal(n, nf);
    assert_string_equal(p[0]->name, "law");
    assert_string_equal(p[0]->text, "dahl");
    /* what Get sends, Create accepts: the round trip is the identity */
    lugre_model back;
    lugre_model_default(&back);
    char field[96], err[ERRLEN];
    assert_int_equal(
        lugri_pb_apply_params(&back, p, n, LUGRI_PATCH_ALL, field, sizeof field, err, sizeof err),
        LUGRE_OK);
    assert_memory_equal(&back, &m, sizeof m);
    lugre_event e = {.t = 1.5, .kind = LUGRE_EV_STICK, .direction = -1, .s = {1, 2, 3, 4}};
    Lugre__V1__Event *pe = lugri_pb_event(&a, &e, 77);
    assert_int_equal(pe->kind, LUGRE__V1__EVENT_KIND__STICK);
    assert_int_equal(pe->step_index, 77);
    assert_true(pe->state->v == 3 && pe->t == 1.5 && pe->direction == -1);
    lugre_metrics mt = {.cycles = 3, .period = NAN, .sticking = 1};
    Lugre__V1__Metrics *pm = lugri_pb_metrics(&a, &mt);
    assert_int_equal(pm->cycles, 3);
    assert_true(isnan(pm->period));
    assert_true(pm->sticking);
    lugre_solver_opts o;
    lugre_solver_opts_default(&o);
    Lugre__V1__SolverSettings *ps = lugri_pb_solver(&a, &o);
    assert_true(ps->dt == o.dt && ps->max_internal_steps == o.max_internal_steps);
    lugri_arena_free(&a);
}

static void test_arena(void **state)
{
    (void)state;
    lugri_arena a;
    lugri_arena_init(&a, 100000);
    for (int i = 0; i < 100; i++) {
        unsigned char *p = lugri_arena_alloc(&a, (size_t)i + 1);
        assert_non_null(p);
        assert_int_equal((uintptr_t)p % 16, 0);
        for (int k = 0; k <= i; k++)
            assert_int_equal(p[k], 0);
        memset(p, 0xab, (size_t)i + 1);
    }
    char *s = lugri_arena_strdup(&a, "hello");
    assert_string_equal(s, "hello");
    assert_string_equal(lugri_arena_strdup(&a, NULL), "");
    /* bigger than a chunk, and past the limit */
    assert_non_null(lugri_arena_alloc(&a, 40000));
    assert_null(lugri_arena_alloc(&a, 200000));
    assert_null(lugri_arena_calloc(&a, SIZE_MAX / 2, 4));
    lugri_arena_reset(&a);
    assert_int_equal(a.used, 0);
    assert_non_null(lugri_arena_alloc(&a, 64));
    lugri_arena_free(&a);
    lugri_arena_free(&a); /* twice is fine */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_decode_limits),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_inputs_and_state),
        cmocka_unit_test(test_solver),
        cmocka_unit_test(test_params),
        cmocka_unit_test(test_core_to_wire),
        cmocka_unit_test(test_arena),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
