/* json_check.h: a small JSON validator for the CLI tests, with access to an object's members
 * and an array's elements as spans of the text. */
#ifndef LUGRI_TEST_JSON_CHECK_H
#define LUGRI_TEST_JSON_CHECK_H

#include <stddef.h>

/* 1 when s[0..len) is exactly one JSON value (surrounding whitespace allowed). */
int json_valid(const char *s, size_t len);
/* The value of member `key` of the object in s[0..len): 1 and its span, or 0. */
int json_member(const char *s, size_t len, const char *key, const char **val, size_t *vlen);
/* The number of members of an object (or -1 when s is no object). */
int json_object_size(const char *s, size_t len);
/* Element i of the array in s[0..len): 1 and its span, or 0; json_array_len counts them
 * (-1 when s is no array). */
int json_array_at(const char *s, size_t len, size_t i, const char **val, size_t *vlen);
int json_array_len(const char *s, size_t len);
/* 1 when the span is a number / null. */
int json_is_number(const char *s, size_t len);
int json_is_null(const char *s, size_t len);

#endif
