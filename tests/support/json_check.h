/* json_check.h: the programs' --json output read strictly (RFC 8259) for the tests. cJSON
 * parses it; the members and elements are then read with cJSON's own API
 * (cJSON_GetObjectItemCaseSensitive, cJSON_GetArrayItem, cJSON_IsNumber, ...). The assertions
 * at the end need cmocka: include this header after <cmocka.h> to use them. */
#ifndef LUGRI_TEST_JSON_CHECK_H
#define LUGRI_TEST_JSON_CHECK_H

#include <stddef.h>

#include <cjson/cJSON.h>

/* s[0..len) as exactly one JSON value (whitespace around it allowed): its tree, which the
 * caller frees with cJSON_Delete; or NULL, with what is wrong, at which byte, and the text
 * there in why[0..whylen) (when why is not NULL). */
cJSON *json_parse(const char *s, size_t len, char *why, size_t whylen);
/* 1 when s[0..len) is exactly one JSON value; else 0, with what is wrong on stderr. */
int json_valid(const char *s, size_t len);

#ifdef cmocka_unit_test
/* The tree of s[0..len) (the caller frees it with cJSON_Delete), or the test fails at the
 * caller's line saying what is wrong and where. */
#define json_must_parse(s, len) json_must_parse_at((s), (len), __FILE__, __LINE__)
/* Member key of object o, or the test fails naming the key and printing o. */
#define json_must_member(o, key) json_must_member_at((o), (key), __FILE__, __LINE__)
/* Fails the test unless s[0..len) is exactly one JSON value, saying what is wrong. */
#define assert_json_valid(s, len) cJSON_Delete(json_must_parse(s, len))

static inline cJSON *json_must_parse_at(const char *s, size_t len, const char *file, int line)
{
    char why[256];
    cJSON *j = json_parse(s, len, why, sizeof why);
    if (!j) {
        print_error("not JSON: %s\n", why);
        _fail(file, line);
    }
    return j;
}

static inline const cJSON *json_must_member_at(const cJSON *o, const char *key, const char *file,
                                               int line)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!v) {
        char *text = o ? cJSON_PrintUnformatted(o) : NULL;
        print_error("no member \"%s\" in %s\n", key, text ? text : "(nothing)");
        cJSON_free(text);
        _fail(file, line);
    }
    return v;
}
#endif

#endif
