/* fit_trace.c: reading a measured trace (t and any of x, v, l, F, z, vp, u) and a Stribeck
 * curve (v, F) from CSV text, refusing every malformed input with the line and column. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fit.h"

const char *const lugri_fit_col_names[LUGRI_FIT_NCOL] = {"x", "v", "l", "F", "z"};

#define S_MAXCOLS 16

typedef struct s_table {
    int ncols;
    char names[S_MAXCOLS][32];
    size_t n, cap;
    double *cell; /* n rows of ncols */
} s_table;

/* The next line of text (without its end of line); NULL at the end. */
static const char *s_line(const char **pos, const char *end, size_t *len)
{
    if (*pos >= end)
        return NULL;
    const char *s = *pos;
    const char *nl = memchr(s, '\n', (size_t)(end - s));
    const char *e = nl ? nl : end;
    *pos = nl ? nl + 1 : end;
    *len = (size_t)(e - s);
    if (*len > 0 && s[*len - 1] == '\r')
        (*len)--;
    return s;
}

static void s_trim(const char **s, size_t *len)
{
    while (*len > 0 && (**s == ' ' || **s == '\t')) {
        (*s)++;
        (*len)--;
    }
    while (*len > 0 && ((*s)[*len - 1] == ' ' || (*s)[*len - 1] == '\t'))
        (*len)--;
}

static int s_header(s_table *tb, const char *s, size_t len, const char *what, char *err,
                    size_t errlen)
{
    tb->ncols = 0;
    size_t i = 0;
    for (;;) {
        size_t j = i;
        while (j < len && s[j] != ',')
            j++;
        const char *f = s + i;
        size_t fl = j - i;
        s_trim(&f, &fl);
        const char *br = memchr(f, '[', fl); /* "x[m]": the unit is not the name */
        if (br)
            fl = (size_t)(br - f);
        if (fl == 0 || fl >= sizeof tb->names[0]) {
            snprintf(err, errlen, "%s line 1: an empty or overlong column name", what);
            return -1;
        }
        if (tb->ncols == S_MAXCOLS) {
            snprintf(err, errlen, "%s line 1: more than %d columns", what, S_MAXCOLS);
            return -1;
        }
        memcpy(tb->names[tb->ncols], f, fl);
        tb->names[tb->ncols][fl] = '\0';
        for (int k = 0; k < tb->ncols; k++)
            if (strcmp(tb->names[k], tb->names[tb->ncols]) == 0) {
                snprintf(err, errlen, "%s line 1: column '%s' appears twice", what, tb->names[k]);
                return -1;
            }
        tb->ncols++;
        if (j >= len)
            return 0;
        i = j + 1;
    }
}

static int s_row(s_table *tb, const char *s, size_t len, size_t lineno, const char *what, char *err,
                 size_t errlen)
{
    if (tb->n == tb->cap) {
        size_t cap = tb->cap ? tb->cap * 2 : 1024;
        double *c = realloc(tb->cell, cap * (size_t)tb->ncols * sizeof *c);
        if (!c) {
            snprintf(err, errlen, "%s: out of memory at line %zu", what, lineno);
            return -1;
        }
        tb->cell = c;
        tb->cap = cap;
    }
    double *row = tb->cell + tb->n * (size_t)tb->ncols;
    size_t i = 0;
    int k = 0;
    for (;;) {
        size_t j = i;
        while (j < len && s[j] != ',')
            j++;
        if (k == tb->ncols) {
            snprintf(err, errlen, "%s line %zu: more cells than the %d columns of the header", what,
                     lineno, tb->ncols);
            return -1;
        }
        const char *f = s + i;
        size_t fl = j - i;
        s_trim(&f, &fl);
        char buf[64];
        if (fl == 0) {
            snprintf(err, errlen, "%s line %zu, column %s: empty cell", what, lineno, tb->names[k]);
            return -1;
        }
        if (fl >= sizeof buf) {
            snprintf(err, errlen, "%s line %zu, column %s: not a number", what, lineno,
                     tb->names[k]);
            return -1;
        }
        memcpy(buf, f, fl);
        buf[fl] = '\0';
        char *endp;
        errno = 0;
        double v = strtod(buf, &endp);
        if (*endp != '\0' || endp == buf) {
            snprintf(err, errlen, "%s line %zu, column %s: '%s' is not a number", what, lineno,
                     tb->names[k], buf);
            return -1;
        }
        if (!isfinite(v)) {
            snprintf(err, errlen, "%s line %zu, column %s: '%s' is not finite", what, lineno,
                     tb->names[k], buf);
            return -1;
        }
        row[k++] = v;
        if (j >= len)
            break;
        i = j + 1;
    }
    if (k != tb->ncols) {
        snprintf(err, errlen, "%s line %zu: %d cells, the header has %d columns", what, lineno, k,
                 tb->ncols);
        return -1;
    }
    tb->n++;
    return 0;
}

static int s_read_table(const char *text, size_t len, s_table *tb, const char *what, char *err,
                        size_t errlen)
{
    memset(tb, 0, sizeof *tb);
    const char *pos = text, *end = text + len;
    size_t l, lineno = 0;
    const char *s;
    int have_header = 0;
    while ((s = s_line(&pos, end, &l)) != NULL) {
        lineno++;
        s_trim(&s, &l);
        if (l == 0 || s[0] == '#')
            continue; /* blank lines and comments */
        int rc = have_header ? s_row(tb, s, l, lineno, what, err, errlen)
                             : s_header(tb, s, l, what, err, errlen);
        if (rc != 0) {
            free(tb->cell);
            tb->cell = NULL;
            return -1;
        }
        have_header = 1;
    }
    if (!have_header) {
        snprintf(err, errlen, "%s: empty (no header line)", what);
        return -1;
    }
    return 0;
}

static int s_find(const s_table *tb, const char *name)
{
    for (int k = 0; k < tb->ncols; k++)
        if (strcmp(tb->names[k], name) == 0)
            return k;
    return -1;
}

static double *s_column(const s_table *tb, int k)
{
    double *c = malloc((tb->n ? tb->n : 1) * sizeof *c);
    for (size_t i = 0; c && i < tb->n; i++)
        c[i] = tb->cell[i * (size_t)tb->ncols + (size_t)k];
    return c;
}

void lugri_trace_free(lugri_trace *t)
{
    free(t->t);
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        free(t->col[c]);
    free(t->vp);
    free(t->u);
    memset(t, 0, sizeof *t);
}

int lugri_trace_parse(const char *text, size_t len, lugri_trace *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    s_table tb;
    if (s_read_table(text, len, &tb, "trace", err, errlen) != 0)
        return LUGRE_EINVAL;
    static const char *const known[] = {"t", "x", "v", "l", "F", "z", "vp", "u"};
    for (int k = 0; k < tb.ncols; k++) {
        int ok = 0;
        for (size_t j = 0; j < sizeof known / sizeof known[0]; j++)
            ok |= strcmp(tb.names[k], known[j]) == 0;
        if (!ok) {
            snprintf(err, errlen,
                     "trace line 1: unknown column '%s' (columns: t, x, v, l, F, z, vp, u)",
                     tb.names[k]);
            free(tb.cell);
            return LUGRE_EINVAL;
        }
    }
    int kt = s_find(&tb, "t");
    int rc = LUGRE_OK;
    if (kt < 0) {
        snprintf(err, errlen, "trace line 1: no column t (the sample times)");
        rc = LUGRE_EINVAL;
    } else if (tb.n < 3) {
        snprintf(err, errlen, "trace: %zu rows of data, at least 3 needed", tb.n);
        rc = LUGRE_EINVAL;
    }
    int measured = 0;
    for (int c = 0; rc == LUGRE_OK && c < LUGRI_FIT_NCOL; c++)
        measured += s_find(&tb, lugri_fit_col_names[c]) >= 0;
    if (rc == LUGRE_OK && measured == 0) {
        snprintf(err, errlen, "trace line 1: no measured column (any of x, v, l, F, z)");
        rc = LUGRE_EINVAL;
    }
    for (size_t i = 1; rc == LUGRE_OK && i < tb.n; i++) {
        double a = tb.cell[(i - 1) * (size_t)tb.ncols + (size_t)kt];
        double b = tb.cell[i * (size_t)tb.ncols + (size_t)kt];
        if (!(b > a)) {
            snprintf(err, errlen,
                     "trace data row %zu: t = %.17g does not increase (previous %.17g)", i + 1, b,
                     a);
            rc = LUGRE_EINVAL;
        }
    }
    if (rc != LUGRE_OK) {
        free(tb.cell);
        return rc;
    }
    out->n = tb.n;
    int oom = !(out->t = s_column(&tb, kt));
    for (int c = 0; c < LUGRI_FIT_NCOL; c++) {
        int k = s_find(&tb, lugri_fit_col_names[c]);
        if (k >= 0)
            oom |= !(out->col[c] = s_column(&tb, k));
    }
    int k = s_find(&tb, "vp");
    if (k >= 0)
        oom |= !(out->vp = s_column(&tb, k));
    k = s_find(&tb, "u");
    if (k >= 0)
        oom |= !(out->u = s_column(&tb, k));
    free(tb.cell);
    if (oom) {
        lugri_trace_free(out);
        snprintf(err, errlen, "trace: out of memory");
        return LUGRE_ENOMEM;
    }
    return LUGRE_OK;
}

void lugri_curve_free(lugri_curve *c)
{
    free(c->v);
    free(c->F);
    memset(c, 0, sizeof *c);
}

int lugri_curve_parse(const char *text, size_t len, lugri_curve *out, char *err, size_t errlen)
{
    memset(out, 0, sizeof *out);
    s_table tb;
    if (s_read_table(text, len, &tb, "curve", err, errlen) != 0)
        return LUGRE_EINVAL;
    int kv = s_find(&tb, "v"), kf = s_find(&tb, "F");
    int rc = LUGRE_OK;
    if (kv < 0 || kf < 0 || tb.ncols != 2) {
        snprintf(err, errlen, "curve line 1: the columns must be v,F");
        rc = LUGRE_EINVAL;
    } else if (tb.n < 6) {
        snprintf(err, errlen, "curve: %zu rows, at least 6 velocities needed for 5 parameters",
                 tb.n);
        rc = LUGRE_EINVAL;
    }
    for (size_t i = 0; rc == LUGRE_OK && i < tb.n; i++)
        if (tb.cell[i * 2 + (size_t)kv] == 0) {
            snprintf(err, errlen, "curve data row %zu: v = 0 (steady sliding needs v != 0)", i + 1);
            rc = LUGRE_EINVAL;
        }
    if (rc == LUGRE_OK) {
        out->n = tb.n;
        out->v = s_column(&tb, kv);
        out->F = s_column(&tb, kf);
        if (!out->v || !out->F) {
            lugri_curve_free(out);
            snprintf(err, errlen, "curve: out of memory");
            rc = LUGRE_ENOMEM;
        }
    }
    free(tb.cell);
    return rc;
}
