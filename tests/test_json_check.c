/* test_json_check.c: the tests' JSON checker (support/json_check.c) itself: what it accepts,
 * what it rejects (RFC 8259 strictly, also where cJSON alone is lenient) and that the reason
 * says what is wrong and where. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "support/approx.h" /* EXPECT */
#include "support/json_check.h"

typedef struct s_case {
    const char *text;
    size_t len;      /* 0: strlen(text) */
    const char *why; /* for a text it rejects: a part of the reason */
} s_case;

static size_t s_len(const s_case *c)
{
    return c->len ? c->len : strlen(c->text);
}

static void test_accepts(void **state)
{
    (void)state;
    static const s_case ok[] = {
        {"0", 0, NULL},
        {"-0", 0, NULL},
        {"1.5e-3", 0, NULL},
        {"-12.25E+2", 0, NULL},
        {"1e999", 0, NULL},
        {" \t\r\n{} \n", 0, NULL},
        {"[]", 0, NULL},
        {"\"\"", 0, NULL},
        {"\"a\\u00e9\\n\\\"\\\\\\/\"", 0, NULL},
        {"null", 0, NULL},
        {"true", 0, NULL},
        {"[false,null,\"x\",{\"a\":[1]}]", 0, NULL},
        {"{\"a\":1,\"b\":{\"a\":2}}", 0, NULL}, /* the same key in two objects */
        {"\"caf\xc3\xa9\"", 0, NULL},
    };
    int bad = 0;
    for (size_t i = 0; i < sizeof ok / sizeof ok[0]; i++) {
        char why[256];
        cJSON *j = json_parse(ok[i].text, s_len(&ok[i]), why, sizeof why);
        EXPECT(bad, j != NULL, "rejected %s: %s", ok[i].text, why);
        cJSON_Delete(j);
        EXPECT(bad, json_valid(ok[i].text, s_len(&ok[i])), "json_valid rejected %s", ok[i].text);
    }
    assert_int_equal(bad, 0);
}

static void test_rejects(void **state)
{
    (void)state;
    static const s_case no[] = {
        /* what cJSON rejects by itself */
        {"", 0, "not a JSON value"},
        {"  ", 0, "not a JSON value"},
        {"[1,]", 0, "byte 3: not a JSON value"},
        {"{\"a\":1,}", 0, "not a JSON value"},
        {"{\"a\" 1}", 0, "not a JSON value"},
        {"{1:2}", 0, "not a JSON value"},
        {"nul", 0, "not a JSON value"},
        {"NaN", 0, "not a JSON value"},
        {"Infinity", 0, "not a JSON value"},
        {"-inf", 0, "not a JSON value"},
        {"+1", 0, "not a JSON value"},
        {".5", 0, "not a JSON value"},
        {"\"abc", 0, "not a JSON value"},
        {"\"\\x\"", 0, "not a JSON value"},
        /* trailing text */
        {"1 2", 0, "byte 2: more text after the value"},
        {"{} x", 0, "more text after the value"},
        {"true false", 0, "more text after the value"},
        {"1e", 0, "more text after the value"},
        {"0x10", 0, "more text after the value"},
        {"1\v", 0, "more text after the value"},
        /* numbers cJSON takes and RFC 8259 does not */
        {"01", 0, "byte 0: malformed number '01'"},
        {"[1,-01]", 0, "byte 3: malformed number '-01'"},
        {"1.", 0, "malformed number '1.'"},
        {"-.5", 0, "malformed number '-.5'"},
        {"1.e5", 0, "malformed number '1.e5'"},
        {"{\"a\":00}", 0, "malformed number '00'"},
        /* whitespace beyond space, tab, LF and CR */
        {"\f1", 0, "byte 0: control byte 0x0c outside a string"},
        {"[1,\x01 2]", 0, "control byte 0x01 outside a string"},
        {"[1,\0 2]", 7, "byte 3: control byte 0x00 outside a string"},
        {"\xef\xbb\xbf{}", 0, "byte 0: byte 0xef outside a string"}, /* a byte order mark */
        /* strings */
        {"\"a\tb\"", 0, "byte 2: control byte 0x09 inside a string"},
        {"\"a\0b\"", 5, "control byte 0x00 inside a string"},
        {"\"\\u12g4\"", 0, "byte 1: \\u escape without four hex digits"},
        {"\"\\ud800\"", 0, "not a JSON value"}, /* a lone surrogate (cJSON) */
        /* what the checker adds over the tree */
        {"{\"a\":1,\"b\":2,\"a\":3}", 0, "key \"a\" twice in one object"},
    };
    int bad = 0;
    for (size_t i = 0; i < sizeof no / sizeof no[0]; i++) {
        char why[256] = "";
        cJSON *j = json_parse(no[i].text, s_len(&no[i]), why, sizeof why);
        EXPECT(bad, j == NULL, "accepted case %zu: %s", i, no[i].text);
        cJSON_Delete(j);
        EXPECT(bad, strstr(why, no[i].why) != NULL, "case %zu: reason '%s', expected '%s'", i, why,
               no[i].why);
    }
    assert_int_equal(bad, 0);
}

/* 64 levels of nesting are the bound: [[...[0]...]] with 63 arrays passes, with 64 fails. */
static void test_depth(void **state)
{
    (void)state;
    char text[300];
    for (int arrays = 63; arrays <= 64; arrays++) {
        size_t n = 0;
        for (int i = 0; i < arrays; i++)
            text[n++] = '[';
        text[n++] = '0';
        for (int i = 0; i < arrays; i++)
            text[n++] = ']';
        char why[256] = "";
        cJSON *j = json_parse(text, n, why, sizeof why);
        if (arrays == 63) {
            assert_non_null(j);
        } else {
            assert_null(j);
            assert_non_null(strstr(why, "nested deeper than 64 levels"));
        }
        cJSON_Delete(j);
    }
}

/* The reason shows the text where it goes wrong, escaped, and fits any buffer. */
static void test_reason(void **state)
{
    (void)state;
    char why[256];
    assert_null(json_parse("{\"a\":[1,2,\x02 3]}", 15, why, sizeof why));
    assert_string_equal(why, "byte 10: control byte 0x02 outside a string (JSON whitespace is "
                             "space, tab, LF and CR only), at: \\x02 3]}");
    char small[8];
    assert_null(json_parse("01", 2, small, sizeof small));
    assert_int_equal(strlen(small), sizeof small - 1);
    assert_null(json_parse("01", 2, NULL, 0));
    assert_false(json_valid("01", 2)); /* and says why on stderr */
}

/* The members read through cJSON, and the cmocka helpers on text that is JSON. */
static void test_members(void **state)
{
    (void)state;
    const char *text = "{\"n\":2.5,\"z\":null,\"a\":[1,[2,3]],\"t\":true}";
    cJSON *o = json_must_parse(text, strlen(text));
    assert_true(json_must_member(o, "n")->valuedouble == 2.5);
    assert_true(cJSON_IsNull(json_must_member(o, "z")));
    assert_true(cJSON_IsTrue(json_must_member(o, "t")));
    const cJSON *a = json_must_member(o, "a");
    assert_int_equal(cJSON_GetArraySize(a), 2);
    assert_int_equal(cJSON_GetArraySize(cJSON_GetArrayItem(a, 1)), 2);
    assert_null(cJSON_GetObjectItemCaseSensitive(o, "N")); /* keys are case-sensitive */
    cJSON_Delete(o);
    assert_json_valid(text, strlen(text));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_accepts), cmocka_unit_test(test_rejects),
        cmocka_unit_test(test_depth),   cmocka_unit_test(test_reason),
        cmocka_unit_test(test_members),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
