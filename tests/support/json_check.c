/* json_check.c: see json_check.h. cJSON parses; what cJSON lets through but RFC 8259 (and the
 * tools that read the programs' output: Python's json, JavaScript's JSON.parse, jq) rejects is
 * checked on top, so that a test passes only on output those tools accept:
 *   - numbers: cJSON hands any run of [0-9+-.eE] to strtod, so 01, 1., -.5 and 1.e5 pass it;
 *   - whitespace: cJSON skips every byte up to 0x20 (NUL, \f, \v ...), JSON only space, tab,
 *     LF and CR; and cJSON skips a UTF-8 byte order mark, which RFC 8259 forbids;
 *   - strings: cJSON takes raw control bytes (tab, NUL ...) and \u escapes with non-hex digits;
 *   - nesting beyond 64 levels (cJSON allows 1000): kept from the checker this one replaces;
 *     nothing the programs write nests more than a few levels, so deeper output is a bug;
 *   - a key twice in one object: cJSON keeps both and finds the first, Python's json keeps the
 *     last, so a test would read a value other than the one users see. */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "json_check.h"

enum { S_MAX_DEPTH = 64 };

/* "byte OFF: what, at: <up to 24 bytes from there, escaped>" into why. Returns 0. */
static int s_why(char *why, size_t whylen, const char *s, size_t len, size_t off, const char *fmt,
                 ...)
{
    if (!why || whylen == 0)
        return 0;
    int n = snprintf(why, whylen, "byte %zu: ", off);
    va_list ap;
    va_start(ap, fmt);
    if (n >= 0 && (size_t)n < whylen)
        n += vsnprintf(why + n, whylen - (size_t)n, fmt, ap);
    va_end(ap);
    if (n < 0 || (size_t)n >= whylen)
        return 0;
    n += snprintf(why + n, whylen - (size_t)n, off < len ? ", at: " : " (the end of the text)");
    for (size_t i = off; i < len && i < off + 24 && (size_t)n + 5 < whylen; i++) {
        unsigned char c = (unsigned char)s[i];
        n += snprintf(why + n, whylen - (size_t)n, c >= 0x20 && c < 0x7f ? "%c" : "\\x%02x", c);
    }
    return 0;
}

static int s_ws(char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

static int s_digit(char c)
{
    return c >= '0' && c <= '9';
}

/* The length of the RFC 8259 number at s[0..n), or 0 when it is none. */
static size_t s_number(const char *s, size_t n)
{
    size_t i = 0;
    if (i < n && s[i] == '-')
        i++;
    if (i < n && s[i] == '0')
        i++;
    else if (i < n && s_digit(s[i]))
        while (i < n && s_digit(s[i]))
            i++;
    else
        return 0;
    if (i < n && s[i] == '.') {
        if (++i >= n || !s_digit(s[i]))
            return 0;
        while (i < n && s_digit(s[i]))
            i++;
    }
    if (i < n && (s[i] == 'e' || s[i] == 'E')) {
        i++;
        if (i < n && (s[i] == '+' || s[i] == '-'))
            i++;
        if (i >= n || !s_digit(s[i]))
            return 0;
        while (i < n && s_digit(s[i]))
            i++;
    }
    return i;
}

/* The lexical rules cJSON does not check, over text cJSON has parsed (so its strings end). */
static int s_lexical(const char *s, size_t len, char *why, size_t whylen)
{
    for (size_t i = 0; i < len;) {
        unsigned char c = (unsigned char)s[i];
        if (c == '"') {
            for (i++; i < len && s[i] != '"'; i++) {
                c = (unsigned char)s[i];
                if (c < 0x20)
                    return s_why(why, whylen, s, len, i,
                                 "control byte 0x%02x inside a string (it must be escaped)", c);
                if (c != '\\' || ++i >= len || s[i] != 'u')
                    continue;
                for (size_t k = 1; k <= 4; k++)
                    if (i + k >= len || !strchr("0123456789abcdefABCDEF", s[i + k]) ||
                        s[i + k] == '\0')
                        return s_why(why, whylen, s, len, i - 1,
                                     "\\u escape without four hex digits");
                i += 4;
            }
            i++;
        } else if (c == '-' || s_digit((char)c)) {
            size_t run = 0; /* what cJSON took as the number */
            while (i + run < len && strchr("0123456789+-.eE", s[i + run]) && s[i + run] != '\0')
                run++;
            if (s_number(s + i, run) != run)
                return s_why(why, whylen, s, len, i,
                             "malformed number '%.*s' (RFC 8259: no leading zeros, digits on "
                             "both sides of '.', digits after 'e')",
                             (int)run, s + i);
            i += run;
        } else if (c < 0x20 && !s_ws((char)c)) {
            return s_why(why, whylen, s, len, i,
                         "control byte 0x%02x outside a string (JSON whitespace is space, tab, "
                         "LF and CR only)",
                         c);
        } else if (c >= 0x80) {
            return s_why(why, whylen, s, len, i, "byte 0x%02x outside a string", c);
        } else {
            i++;
        }
    }
    return 1;
}

/* Nesting depth and duplicate keys, over the tree (depth 1 is the top value). */
static int s_tree(const cJSON *j, int depth, char *why, size_t whylen)
{
    if (depth > S_MAX_DEPTH) {
        if (why)
            snprintf(why, whylen, "nested deeper than %d levels", S_MAX_DEPTH);
        return 0;
    }
    for (const cJSON *c = j->child; c; c = c->next) {
        if (cJSON_IsObject(j))
            for (const cJSON *d = c->next; d; d = d->next)
                if (!strcmp(c->string, d->string)) {
                    if (why)
                        snprintf(why, whylen, "key \"%s\" twice in one object", c->string);
                    return 0;
                }
        if (!s_tree(c, depth + 1, why, whylen))
            return 0;
    }
    return 1;
}

cJSON *json_parse(const char *s, size_t len, char *why, size_t whylen)
{
    if (why && whylen)
        why[0] = '\0';
    const char *end = NULL;
    cJSON *j = cJSON_ParseWithLengthOpts(s, len, &end, 0);
    size_t off = end ? (size_t)(end - s) : 0;
    if (!j) {
        s_why(why, whylen, s, len, off, "not a JSON value");
        return NULL;
    }
    while (off < len && s_ws(s[off]))
        off++;
    if (off < len) {
        s_why(why, whylen, s, len, off, "more text after the value");
    } else if (s_lexical(s, len, why, whylen) && s_tree(j, 1, why, whylen)) {
        return j;
    }
    cJSON_Delete(j);
    return NULL;
}

int json_valid(const char *s, size_t len)
{
    char why[256];
    cJSON *j = json_parse(s, len, why, sizeof why);
    if (!j)
        fprintf(stderr, "json_valid: %s\n", why);
    cJSON_Delete(j);
    return j != NULL;
}
