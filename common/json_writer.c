/* json_writer.c: see json_writer.h. */
#include <math.h>

#include "json_writer.h"
#include "numfmt.h"

void json_put_num(FILE *f, double v)
{
    if (isfinite(v))
        num_put(f, v);
    else
        fputs("null", f);
}

void json_put_str(FILE *f, const char *s)
{
    fputc('"', f);
    for (const unsigned char *p = (const unsigned char *)(s ? s : ""); *p; p++) {
        switch (*p) {
        case '"':
            fputs("\\\"", f);
            break;
        case '\\':
            fputs("\\\\", f);
            break;
        case '\n':
            fputs("\\n", f);
            break;
        case '\r':
            fputs("\\r", f);
            break;
        case '\t':
            fputs("\\t", f);
            break;
        default:
            if (*p < 0x20)
                fprintf(f, "\\u%04x", *p);
            else
                fputc(*p, f);
        }
    }
    fputc('"', f);
}

void jw_init(jw *w, FILE *f)
{
    w->f = f;
    w->depth = 0;
    w->count[0] = 0;
    w->digits = 0;
}

/* The comma and the key in front of every member. */
static void s_member(jw *w, const char *key)
{
    if (w->count[w->depth]++ > 0)
        fputc(',', w->f);
    if (key) {
        json_put_str(w->f, key);
        fputc(':', w->f);
    }
}

static void s_open(jw *w, const char *key, char c)
{
    if (w->depth > 0 || w->count[0] > 0)
        s_member(w, key);
    fputc(c, w->f);
    if (w->depth + 1 < JW_DEPTH)
        w->depth++;
    w->count[w->depth] = 0;
}

void jw_obj(jw *w, const char *key)
{
    s_open(w, key, '{');
}

void jw_arr(jw *w, const char *key)
{
    s_open(w, key, '[');
}

void jw_end(jw *w, char close)
{
    fputc(close, w->f);
    if (w->depth > 0)
        w->depth--;
    if (w->depth == 0)
        fputc('\n', w->f);
}

void jw_num(jw *w, const char *key, double v)
{
    s_member(w, key);
    if (!isfinite(v))
        fputs("null", w->f);
    else if (w->digits > 0)
        fprintf(w->f, "%.*g", w->digits, v);
    else
        num_put(w->f, v);
}

void jw_u64(jw *w, const char *key, uint64_t v)
{
    s_member(w, key);
    fprintf(w->f, "%llu", (unsigned long long)v);
}

void jw_i64(jw *w, const char *key, int64_t v)
{
    s_member(w, key);
    fprintf(w->f, "%lld", (long long)v);
}

void jw_bool(jw *w, const char *key, int v)
{
    s_member(w, key);
    fputs(v ? "true" : "false", w->f);
}

void jw_str(jw *w, const char *key, const char *s)
{
    s_member(w, key);
    if (s)
        json_put_str(w->f, s);
    else
        fputs("null", w->f);
}

void jw_null(jw *w, const char *key)
{
    s_member(w, key);
    fputs("null", w->f);
}
