/* json_check.c: see json_check.h. A recursive-descent reader of RFC 8259 JSON. */
#include <string.h>

#include "json_check.h"

typedef struct s_rd {
    const char *p, *end;
    int depth;
} s_rd;

static void s_ws(s_rd *r)
{
    while (r->p < r->end && (*r->p == ' ' || *r->p == '\t' || *r->p == '\n' || *r->p == '\r'))
        r->p++;
}

static int s_lit(s_rd *r, const char *w)
{
    size_t n = strlen(w);
    if ((size_t)(r->end - r->p) < n || memcmp(r->p, w, n) != 0)
        return 0;
    r->p += n;
    return 1;
}

static int s_digits(s_rd *r)
{
    const char *s = r->p;
    while (r->p < r->end && *r->p >= '0' && *r->p <= '9')
        r->p++;
    return r->p > s;
}

static int s_number(s_rd *r)
{
    if (r->p < r->end && *r->p == '-')
        r->p++;
    if (r->p < r->end && *r->p == '0')
        r->p++;
    else if (!s_digits(r))
        return 0;
    if (r->p < r->end && *r->p == '.') {
        r->p++;
        if (!s_digits(r))
            return 0;
    }
    if (r->p < r->end && (*r->p == 'e' || *r->p == 'E')) {
        r->p++;
        if (r->p < r->end && (*r->p == '+' || *r->p == '-'))
            r->p++;
        if (!s_digits(r))
            return 0;
    }
    return 1;
}

static int s_string(s_rd *r)
{
    if (r->p >= r->end || *r->p != '"')
        return 0;
    r->p++;
    while (r->p < r->end && *r->p != '"') {
        unsigned char c = (unsigned char)*r->p;
        if (c < 0x20)
            return 0;
        if (c == '\\') {
            r->p++;
            if (r->p >= r->end)
                return 0;
            if (*r->p == 'u') {
                for (int i = 0; i < 4; i++) {
                    r->p++;
                    if (r->p >= r->end || !strchr("0123456789abcdefABCDEF", *r->p))
                        return 0;
                }
            } else if (!strchr("\"\\/bfnrt", *r->p)) {
                return 0;
            }
        }
        r->p++;
    }
    if (r->p >= r->end)
        return 0;
    r->p++;
    return 1;
}

static int s_value(s_rd *r);

static int s_array(s_rd *r)
{
    r->p++;
    s_ws(r);
    if (r->p < r->end && *r->p == ']') {
        r->p++;
        return 1;
    }
    for (;;) {
        if (!s_value(r))
            return 0;
        s_ws(r);
        if (r->p < r->end && *r->p == ',') {
            r->p++;
            continue;
        }
        if (r->p < r->end && *r->p == ']') {
            r->p++;
            return 1;
        }
        return 0;
    }
}

static int s_object(s_rd *r)
{
    r->p++;
    s_ws(r);
    if (r->p < r->end && *r->p == '}') {
        r->p++;
        return 1;
    }
    for (;;) {
        s_ws(r);
        if (!s_string(r))
            return 0;
        s_ws(r);
        if (r->p >= r->end || *r->p != ':')
            return 0;
        r->p++;
        if (!s_value(r))
            return 0;
        s_ws(r);
        if (r->p < r->end && *r->p == ',') {
            r->p++;
            continue;
        }
        if (r->p < r->end && *r->p == '}') {
            r->p++;
            return 1;
        }
        return 0;
    }
}

static int s_value(s_rd *r)
{
    if (++r->depth > 64)
        return 0;
    s_ws(r);
    int ok = 0;
    if (r->p < r->end) {
        switch (*r->p) {
        case '{':
            ok = s_object(r);
            break;
        case '[':
            ok = s_array(r);
            break;
        case '"':
            ok = s_string(r);
            break;
        case 't':
            ok = s_lit(r, "true");
            break;
        case 'f':
            ok = s_lit(r, "false");
            break;
        case 'n':
            ok = s_lit(r, "null");
            break;
        default:
            ok = s_number(r);
            break;
        }
    }
    r->depth--;
    return ok;
}

int json_valid(const char *s, size_t len)
{
    s_rd r = {s, s + len, 0};
    if (!s_value(&r))
        return 0;
    s_ws(&r);
    return r.p == r.end;
}

/* Walks the members (object) or elements (array) of s, calling back with each span. */
static int s_walk(const char *s, size_t len, int object, const char *key, size_t index,
                  const char **val, size_t *vlen)
{
    s_rd r = {s, s + len, 0};
    s_ws(&r);
    if (r.p >= r.end || *r.p != (object ? '{' : '['))
        return -1;
    r.p++;
    s_ws(&r);
    int count = 0;
    if (r.p < r.end && *r.p == (object ? '}' : ']'))
        return 0;
    for (;;) {
        const char *k = NULL;
        size_t klen = 0;
        s_ws(&r);
        if (object) {
            k = r.p + 1;
            if (!s_string(&r))
                return -1;
            klen = (size_t)(r.p - k - 1);
            s_ws(&r);
            if (r.p >= r.end || *r.p != ':')
                return -1;
            r.p++;
        }
        s_ws(&r);
        const char *v = r.p;
        if (!s_value(&r))
            return -1;
        size_t n = (size_t)(r.p - v);
        if (val && ((object && key && strlen(key) == klen && memcmp(key, k, klen) == 0) ||
                    (!object && (size_t)count == index))) {
            *val = v;
            *vlen = n;
            return 1;
        }
        count++;
        s_ws(&r);
        if (r.p < r.end && *r.p == ',') {
            r.p++;
            continue;
        }
        break;
    }
    return val ? 0 : count;
}

int json_member(const char *s, size_t len, const char *key, const char **val, size_t *vlen)
{
    return s_walk(s, len, 1, key, 0, val, vlen) == 1;
}

int json_object_size(const char *s, size_t len)
{
    return s_walk(s, len, 1, NULL, 0, NULL, NULL);
}

int json_array_at(const char *s, size_t len, size_t i, const char **val, size_t *vlen)
{
    return s_walk(s, len, 0, NULL, i, val, vlen) == 1;
}

int json_array_len(const char *s, size_t len)
{
    return s_walk(s, len, 0, NULL, 0, NULL, NULL);
}

int json_is_number(const char *s, size_t len)
{
    s_rd r = {s, s + len, 0};
    return s_number(&r) && r.p == r.end;
}

int json_is_null(const char *s, size_t len)
{
    return len == 4 && memcmp(s, "null", 4) == 0;
}
