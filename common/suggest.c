/* suggest.c: see suggest.h. */
#include <stdio.h>
#include <string.h>

#include "lugre/sim.h"
#include "suggest.h"

/* Optimal string alignment: insertions, deletions, substitutions and swaps of neighbours. */
int suggest_distance(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b);
    if (la > 64 || lb > 64)
        return 255;
    unsigned char d[65][65];
    for (size_t i = 0; i <= la; i++)
        d[i][0] = (unsigned char)i;
    for (size_t j = 0; j <= lb; j++)
        d[0][j] = (unsigned char)j;
    for (size_t i = 1; i <= la; i++)
        for (size_t j = 1; j <= lb; j++) {
            int best = d[i - 1][j - 1] + (a[i - 1] != b[j - 1]);
            if (d[i - 1][j] + 1 < best)
                best = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < best)
                best = d[i][j - 1] + 1;
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] &&
                d[i - 2][j - 2] + 1 < best)
                best = d[i - 2][j - 2] + 1;
            d[i][j] = (unsigned char)best;
        }
    return d[la][lb];
}

const char *suggest_best_in(const char *word, const void *base, size_t n, size_t stride)
{
    if (!word || !*word)
        return NULL;
    size_t wl = strlen(word);
    int limit = wl <= 4 ? 1 : wl <= 12 ? 2 : 3;
    const char *best = NULL;
    int best_d = 256;
    for (size_t i = 0; i < n; i++) {
        const char *c = *(const char *const *)((const char *)base + i * stride);
        if (!c || !*c)
            continue;
        int d = suggest_distance(word, c);
        if (d > limit && !(wl >= 2 && strncmp(c, word, wl) == 0))
            continue;
        if (strncmp(c, word, wl) == 0 && d > limit)
            d = limit; /* a prefix counts as close */
        if (d < best_d) {
            best_d = d;
            best = c;
        }
    }
    return best;
}

const char *suggest_best(const char *word, const char *const *cands, size_t n)
{
    return suggest_best_in(word, cands, n, sizeof *cands);
}

/* The model parameter name (lugre_fields) nearest to name, or NULL. */
static const char *suggest_param(const char *name)
{
    size_t n = 0;
    const lugre_field *f = lugre_fields(&n);
    return suggest_best_in(name, f, n, sizeof *f);
}

int suggest_param_unknown(const char *flag, const char *word, char *err, size_t errlen)
{
    char name[64];
    size_t len = strcspn(word, "=");
    snprintf(name, sizeof name, "%.*s", (int)(len < sizeof name ? len : sizeof name - 1), word);
    if (lugre_field_find(name))
        return 0;
    const char *near = suggest_param(name);
    snprintf(err, errlen, "%s%s%s: unknown parameter '%s'%s%s%s (see 'lugre params')",
             flag ? flag : "", flag ? " " : "", word, name, near ? "; did you mean '" : "",
             near ? near : "", near ? "'?" : "");
    return 1;
}
