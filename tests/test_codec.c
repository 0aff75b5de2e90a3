/* test_codec.c: bytes <-> messages with limits, the error-reply builder and code mapping
 * (server/requests/codec.c), and the reply arena (server/requests/arena.c). The conversions
 * between messages and the core's structs are tests/test_wire.c's. */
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
        cmocka_unit_test(test_arena),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
