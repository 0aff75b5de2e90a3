/* opt.c: see opt.h. Precedence: a row's default, then its environment variable, then argv. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "opt.h"
#include "suggest.h"

int opt_parse_double(const char *s, double *out)
{
    if (!s || !*s)
        return -1;
    char *end = NULL;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || errno == ERANGE || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}

int opt_parse_u64(const char *s, uint64_t *out)
{
    if (!s || !*s)
        return -1;
    for (const char *p = s; *p; p++)
        if (*p < '0' || *p > '9')
            return -1;
    char *end = NULL;
    errno = 0;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno == ERANGE || *end != '\0')
        return -1;
    *out = (uint64_t)v;
    return 0;
}

static int s_parse_int(const char *s, long long *out)
{
    if (!s || !*s)
        return -1;
    const char *p = s + (*s == '-' || *s == '+');
    if (!*p)
        return -1;
    for (; *p; p++)
        if (*p < '0' || *p > '9')
            return -1;
    char *end = NULL;
    errno = 0;
    long long v = strtoll(s, &end, 10);
    if (errno == ERANGE || *end != '\0')
        return -1;
    *out = v;
    return 0;
}

void opt_list_free(opt_list *l)
{
    free(l->v);
    memset(l, 0, sizeof *l);
}

static int s_list_push(opt_list *l, const char *s)
{
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 8;
        const char **v = realloc(l->v, cap * sizeof *v);
        if (!v)
            return -1;
        l->v = v;
        l->cap = cap;
    }
    l->v[l->n++] = s;
    return 0;
}

static void s_vusage(const opt_spec *spec, const char *fmt, va_list ap)
{
    char msg[768];
    vsnprintf(msg, sizeof msg, fmt, ap);
    size_t n = strlen(msg);
    int has_pointer = n > 0 && msg[n - 1] == ')' && strstr(msg, "(see '");
    if (has_pointer) /* one pointer is enough: the message names where to look */
        fprintf(stderr, "%s: %s\n", spec->prog, msg);
    else
        fprintf(stderr, "%s: %s (see '%s --help')\n", spec->prog, msg, spec->prog);
}

int opt_usage(const opt_spec *spec, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    s_vusage(spec, fmt, ap);
    va_end(ap);
    return OPT_USAGE;
}

/* ---- help ------------------------------------------------------------------------------- */

/* Prints text word-wrapped at `width` columns, each line after `indent` spaces. */
static void s_wrap(FILE *f, const char *text, int indent, int width, int first_col)
{
    int col = first_col;
    const char *p = text;
    while (*p) {
        while (*p == ' ')
            p++;
        size_t w = strcspn(p, " ");
        if (w == 0)
            break;
        if (col > indent && col + 1 + (int)w > width) {
            fprintf(f, "\n%*s", indent, "");
            col = indent;
        } else if (col > indent) {
            fputc(' ', f);
            col++;
        } else if (col < indent) {
            fprintf(f, "%*s", indent - col, "");
            col = indent;
        }
        fprintf(f, "%.*s", (int)w, p);
        col += (int)w;
        p += w;
    }
    fputc('\n', f);
}

static void s_help_row(FILE *f, const opt_row *o, int indent, int width)
{
    char left[96];
    if (o->type == OPT_FLAG || o->type == OPT_ACTION || !o->metavar)
        snprintf(left, sizeof left, "  --%s", o->name);
    else
        snprintf(left, sizeof left, "  --%s %s", o->name, o->metavar);
    char help[1024];
    int n = snprintf(help, sizeof help, "%s", o->help ? o->help : "");
    if (o->type == OPT_LIST && n < (int)sizeof help)
        n += snprintf(help + n, sizeof help - (size_t)n, " (repeatable)");
    if ((o->flags & OPT_SHOW_DEF) && o->def && n < (int)sizeof help) {
        if ((o->flags & OPT_SHOW_RANGE) && (o->flags & OPT_BOUNDED))
            n += snprintf(help + n, sizeof help - (size_t)n, " (default %s, range [%.10g, %.10g])",
                          o->def, o->min, o->max);
        else
            n += snprintf(help + n, sizeof help - (size_t)n, " (default %s)", o->def);
    }
    if (o->env && n < (int)sizeof help)
        n += snprintf(help + n, sizeof help - (size_t)n, " (env %s)", o->env);
    if (o->alias_of && n < (int)sizeof help)
        snprintf(help + n, sizeof help - (size_t)n, "%sdeprecated: the same as --%s", n ? "; " : "",
                 o->alias_of);
    fputs(left, f);
    int col = (int)strlen(left);
    if (col > indent - 1) {
        fputc('\n', f);
        col = 0;
    }
    s_wrap(f, help, indent, width, col);
}

void opt_help(FILE *f, const opt_spec *spec, const opt_row *rows)
{
    int indent = spec->indent ? spec->indent : 29;
    int width = spec->width ? spec->width : 92;
    if (spec->usage)
        fprintf(f, "usage: %s\n\n", spec->usage);
    else
        fprintf(f, "usage: %s [options]%s%s\n\n", spec->prog, spec->args && *spec->args ? " " : "",
                spec->args ? spec->args : "");
    if (spec->summary_raw)
        fprintf(f, "%s\n", spec->summary);
    else
        s_wrap(f, spec->summary, 0, width, 0);
    fprintf(f, "\n%s\n", spec->options_title ? spec->options_title : "options:");
    for (const opt_row *o = rows; o && o->name; o++) {
        if (o->flags & OPT_HIDDEN)
            continue;
        if (o->type == OPT_HEADING)
            fprintf(f, "\n%s\n", o->help);
        else
            s_help_row(f, o, indent, width);
    }
    if (!spec->no_help_line)
        fprintf(f, "  %-*s %s\n", indent - 3, "-h, --help", "show this help");
    if (spec->epilog)
        fputs(spec->epilog, f);
}

/* ---- parsing ---------------------------------------------------------------------------- */

opt_row *opt_find(opt_row *rows, const char *name)
{
    for (opt_row *o = rows; name && o && o->name; o++)
        if (o->type != OPT_HEADING && strcmp(o->name, name) == 0)
            return o;
    return NULL;
}

int opt_given(const opt_row *rows, const char *name)
{
    const opt_row *o = opt_find((opt_row *)rows, name);
    return o && o->seen;
}

int opt_given_on_argv(const opt_row *rows, const char *name)
{
    const opt_row *o = opt_find((opt_row *)rows, name);
    return o && o->seen == OPT_FROM_ARGV;
}

static opt_row *s_find_n(opt_row *rows, const char *name, size_t len)
{
    for (opt_row *o = rows; o && o->name; o++)
        if (o->type != OPT_HEADING && strlen(o->name) == len && strncmp(o->name, name, len) == 0)
            return o;
    return NULL;
}

/* "must be ..." for a row's bounds. */
static void s_bounds_text(const opt_row *o, char *out, size_t len)
{
    int whole = o->type == OPT_INT || o->type == OPT_UINT;
    if (isinf(o->max) && !whole) {
        if (o->min == 0 && (o->flags & OPT_MIN_OPEN))
            snprintf(out, len, "must be positive");
        else
            snprintf(out, len, "must be %s %.15g", o->flags & OPT_MIN_OPEN ? ">" : ">=", o->min);
    } else if (whole && isinf(o->max)) {
        snprintf(out, len, "must be at least %.15g", o->min + !!(o->flags & OPT_MIN_OPEN));
    } else if (whole && !(o->flags & (OPT_MIN_OPEN | OPT_MAX_OPEN))) {
        snprintf(out, len, "must be %.15g..%.15g", o->min, o->max);
    } else {
        snprintf(out, len, "must be in %c%.15g, %.15g%c", o->flags & OPT_MIN_OPEN ? '(' : '[',
                 o->min, o->max, o->flags & OPT_MAX_OPEN ? ')' : ']');
    }
}

static int s_in_bounds(const opt_row *o, double v)
{
    if (!(o->flags & OPT_BOUNDED))
        return 1;
    if (o->flags & OPT_MIN_OPEN ? !(v > o->min) : !(v >= o->min))
        return 0;
    return o->flags & OPT_MAX_OPEN ? v < o->max : v <= o->max;
}

/* 1 with the message when v is outside o's bounds. */
static int s_out_of_bounds(const opt_row *o, const char *val, double v, char *err, size_t errlen)
{
    if (s_in_bounds(o, v))
        return 0;
    char bounds[96];
    s_bounds_text(o, bounds, sizeof bounds);
    snprintf(err, errlen, "--%s %s: %s", o->name, val, bounds);
    return 1;
}

/* 1 with the message for an empty value of a string or list option. */
static int s_empty(const opt_row *o, const char *val, char *err, size_t errlen)
{
    if (*val)
        return 0;
    snprintf(err, errlen, "--%s: empty value", o->name);
    return 1;
}

/* A number row (OPT_DOUBLE, OPT_UINT, OPT_INT): parsed whole, within its bounds. */
static int s_store_number(opt_row *o, const char *val, char *err, size_t errlen)
{
    double v;
    uint64_t u = 0;
    long long i = 0;
    int bad;
    const char *want;
    if (o->type == OPT_DOUBLE) {
        bad = opt_parse_double(val, &v) != 0;
        want = "a finite number";
    } else if (o->type == OPT_UINT) {
        bad = opt_parse_u64(val, &u) != 0;
        v = (double)u;
        want = "a non-negative integer";
    } else {
        bad = s_parse_int(val, &i) != 0 || i < INT_MIN || i > INT_MAX;
        v = (double)i;
        want = "an integer";
    }
    if (bad) {
        snprintf(err, errlen, "--%s %s: not %s", o->name, val, want);
        return -1;
    }
    if (s_out_of_bounds(o, val, v, err, errlen))
        return -1;
    if (o->type == OPT_DOUBLE)
        *(double *)o->dest = v;
    else if (o->type == OPT_UINT)
        *(uint64_t *)o->dest = u;
    else
        *(int *)o->dest = (int)i;
    return 0;
}

/* An OPT_ENUM row: the index of its choice, else the choices and the nearest one. */
static int s_store_enum(opt_row *o, const char *val, char *err, size_t errlen)
{
    size_t n = 0;
    for (; o->choices && o->choices[n]; n++)
        if (strcmp(o->choices[n], val) == 0) {
            *(int *)o->dest = (int)n;
            return 0;
        }
    char list[256] = "";
    size_t used = 0;
    for (size_t i = 0; i < n && used < sizeof list; i++)
        used += (size_t)snprintf(list + used, sizeof list - used, "%s%s",
                                 i ? (i + 1 == n ? " or " : ", ") : "", o->choices[i]);
    const char *near = suggest_best(val, o->choices, n);
    if (near)
        snprintf(err, errlen, "--%s %s: want %s; did you mean '%s'?", o->name, val, list, near);
    else
        snprintf(err, errlen, "--%s %s: want %s", o->name, val, list);
    return -1;
}

/* Stores val into o's dest; 0, or -1 with the reason in err. */
static int s_store(opt_row *o, const char *val, char *err, size_t errlen)
{
    switch (o->type) {
    case OPT_FLAG:
    case OPT_ACTION:
        if (val && strcmp(val, "1") && strcmp(val, "0")) {
            snprintf(err, errlen, "--%s takes no value", o->name);
            return -1;
        }
        *(int *)o->dest = !val || strcmp(val, "0") != 0;
        return 0;
    case OPT_STRING:
        if (s_empty(o, val, err, errlen))
            return -1;
        *(const char **)o->dest = val;
        return 0;
    case OPT_LIST:
        if (s_empty(o, val, err, errlen))
            return -1;
        if (s_list_push((opt_list *)o->dest, val) != 0) {
            snprintf(err, errlen, "out of memory");
            return -1;
        }
        return 0;
    case OPT_DOUBLE:
    case OPT_UINT:
    case OPT_INT:
        return s_store_number(o, val, err, errlen);
    case OPT_ENUM:
        return s_store_enum(o, val, err, errlen);
    case OPT_END:
    case OPT_HEADING:
        break;
    }
    snprintf(err, errlen, "--%s: not an option", o->name);
    return -1;
}

/* The row an alias stands for. */
static opt_row *s_target(opt_row *rows, opt_row *o)
{
    opt_row *t = o->alias_of ? opt_find(rows, o->alias_of) : NULL;
    return t ? t : o;
}

static int s_defaults_env(const opt_spec *spec, opt_row *rows)
{
    char err[512];
    for (opt_row *o = rows; o && o->name; o++) {
        o->seen = 0;
        if (o->def && o->type != OPT_LIST && o->type != OPT_HEADING &&
            s_store(o, o->def, err, sizeof err) != 0)
            return opt_usage(spec, "default of %s", err);
    }
    for (opt_row *o = rows; o && o->name; o++) {
        const char *v = o->env ? getenv(o->env) : NULL;
        if (!v || !*v || o->alias_of)
            continue;
        if (s_store(o, v, err, sizeof err) != 0)
            return opt_usage(spec, "%s (from %s)", err, o->env);
        o->seen = OPT_FROM_ENV;
    }
    return OPT_OK;
}

static int s_unknown(const opt_spec *spec, opt_row *rows, const char *a, size_t len)
{
    char word[64];
    snprintf(word, sizeof word, "%.*s", (int)(len < sizeof word ? len : sizeof word - 1), a + 2);
    const char *near = NULL;
    if (a[1] == '-') {
        size_t n = 0;
        while (rows && rows[n].name)
            n++;
        const char *names[256];
        size_t k = 0;
        for (size_t i = 0; i < n && k < 256; i++)
            if (rows[i].type != OPT_HEADING && !(rows[i].flags & OPT_HIDDEN))
                names[k++] = rows[i].name;
        if (k < 256)
            names[k++] = "help";
        near = suggest_best(word, names, k);
    }
    return near ? opt_usage(spec, "unknown option '%.*s'; did you mean '--%s'?", (int)len + 2, a,
                            near)
                : opt_usage(spec, "unknown option '%.*s'", (int)len + 2, a);
}

int opt_doc_emit(const opt_spec *spec, const opt_row *rows); /* opt_doc.c */

/* One "--NAME", "--NAME=VALUE" or "--NAME VALUE" at argv[*i] (*i moves past its value): OPT_OK,
 * OPT_EXIT after an action, OPT_USAGE after an error line. */
static int s_option(const opt_spec *spec, opt_row *rows, int argc, char **argv, int *i)
{
    const char *a = argv[*i];
    const char *name = a + 2;
    const char *eq = strchr(name, '=');
    size_t len = eq ? (size_t)(eq - name) : strlen(name);
    opt_row *o = s_find_n(rows, name, len);
    if (!o || o->type == OPT_HEADING)
        return s_unknown(spec, rows, a, len);
    if (o->alias_of)
        fprintf(stderr, "%s: --%s is deprecated: use --%s\n", spec->prog, o->name, o->alias_of);
    o = s_target(rows, o);
    if (o->type != OPT_LIST && o->type != OPT_FLAG && o->seen == OPT_FROM_ARGV)
        return opt_usage(spec, "--%s given twice", o->name);
    const char *val = NULL;
    if (o->type == OPT_FLAG || o->type == OPT_ACTION) {
        if (eq)
            return opt_usage(spec, "--%s takes no value", o->name);
    } else if (eq) {
        val = eq + 1;
    } else if (*i + 1 < argc) {
        val = argv[++*i];
    } else {
        return opt_usage(spec, "--%s needs an argument (%s)", o->name,
                         o->metavar ? o->metavar : "X");
    }
    char err[768];
    if (s_store(o, val, err, sizeof err) != 0)
        return opt_usage(spec, "%s", err);
    o->seen = OPT_FROM_ARGV;
    return o->type == OPT_ACTION ? OPT_EXIT : OPT_OK;
}

/* What must hold once argv is read: the required rows given, the positional count. */
static int s_check_after(const opt_spec *spec, const opt_row *rows, char **pos, int npos)
{
    for (const opt_row *o = rows; o && o->name; o++)
        if (o->required && !o->seen)
            return opt_usage(spec, "--%s%s%s is required", o->name, o->metavar ? " " : "",
                             o->metavar ? o->metavar : "");
    if (npos < spec->min_pos)
        return opt_usage(spec, "missing argument%s%s", spec->args && *spec->args ? " " : "",
                         spec->args ? spec->args : "");
    if (spec->max_pos >= 0 && npos > spec->max_pos)
        return opt_usage(spec, "unexpected argument '%s'", pos[spec->max_pos]);
    return OPT_OK;
}

int opt_parse(const opt_spec *spec, opt_row *rows, int argc, char **argv, char **pos, int *npos)
{
    *npos = 0;
    if (opt_doc_emit(spec, rows))
        return OPT_EXIT;
    int rc = s_defaults_env(spec, rows);
    if (rc != OPT_OK)
        return rc;
    int only_pos = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (only_pos || a[0] != '-' || a[1] == '\0' || (a[1] != '-' && a[1] != 'h')) {
            /* "-" alone and negative numbers like "-1" are positional */
            pos[(*npos)++] = argv[i];
            if (spec->stop_at_pos)
                only_pos = 1;
            continue;
        }
        if (strcmp(a, "--") == 0) {
            only_pos = 1;
            continue;
        }
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            opt_help(stdout, spec, rows);
            return OPT_EXIT;
        }
        if (a[1] != '-')
            return opt_usage(spec, "unknown option '%s'", a);
        if ((rc = s_option(spec, rows, argc, argv, &i)) != OPT_OK)
            return rc;
    }
    return s_check_after(spec, rows, pos, *npos);
}

int opt_parse_exit(const opt_spec *spec, opt_row *rows, int argc, char **argv)
{
    char **pos = calloc((size_t)argc + 1, sizeof *pos);
    int npos = 0;
    int rc = pos ? opt_parse(spec, rows, argc, argv, pos, &npos) : opt_usage(spec, "out of memory");
    free(pos);
    return rc == OPT_OK ? -1 : rc == OPT_EXIT ? 0 : 2;
}
