/* json_out.c: see json_out.h. */
#include <math.h>

#include "json_out.h"

void jw_init(jw *w, FILE *f)
{
    w->f = f;
    w->depth = 0;
    w->count[0] = 0;
}

static void s_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(f, "\\%c", c);
        else if (c < 0x20)
            fprintf(f, "\\u%04x", c);
        else
            fputc(c, f);
    }
    fputc('"', f);
}

/* The comma and the key in front of every member. */
static void s_member(jw *w, const char *key)
{
    if (w->count[w->depth]++ > 0)
        fputc(',', w->f);
    if (key) {
        s_string(w->f, key);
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
    if (isfinite(v))
        fprintf(w->f, "%.10g", v);
    else
        fputs("null", w->f);
}

void jw_u64(jw *w, const char *key, uint64_t v)
{
    s_member(w, key);
    fprintf(w->f, "%llu", (unsigned long long)v);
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
        s_string(w->f, s);
    else
        fputs("null", w->f);
}

void jw_null(jw *w, const char *key)
{
    s_member(w, key);
    fputs("null", w->f);
}
