/* cli_opt.c: the table-driven option parser of the `lugre` commands: one table per command
 * drives parsing, validation and --help. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

int cli_parse_double(const char *s, double *out)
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

int cli_parse_u64(const char *s, uint64_t *out)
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

int cli_parse_session(const char *s, uint32_t *out)
{
    uint64_t v;
    if (cli_parse_u64(s, &v) != 0 || v == 0 || v > UINT32_MAX)
        return -1;
    *out = (uint32_t)v;
    return 0;
}

void cli_list_free(cli_list *l)
{
    free(l->v);
    memset(l, 0, sizeof *l);
}

static int s_list_push(cli_list *l, const char *s)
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

int cli_usage(const cli_spec *spec, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    fprintf(stderr, "%s: %s (see '%s --help')\n", spec->name, msg, spec->name);
    return CLI_EXIT_USAGE;
}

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

void cli_help(FILE *f, const cli_spec *spec, const cli_opt *opts)
{
    fprintf(f, "usage: %s [options]%s%s\n\n", spec->name, spec->args && *spec->args ? " " : "",
            spec->args ? spec->args : "");
    s_wrap(f, spec->summary, 0, 92, 0);
    fprintf(f, "\noptions:\n");
    for (const cli_opt *o = opts; o && o->name; o++) {
        char left[80];
        if (o->kind == CLI_FLAG)
            snprintf(left, sizeof left, "  --%s", o->name);
        else
            snprintf(left, sizeof left, "  --%s %s", o->name, o->metavar ? o->metavar : "X");
        char help[600];
        snprintf(help, sizeof help, "%s%s", o->help, o->kind == CLI_LIST ? " (repeatable)" : "");
        fputs(left, f);
        int col = (int)strlen(left);
        if (col > 28) {
            fputc('\n', f);
            col = 0;
        }
        s_wrap(f, help, 29, 92, col);
    }
    fprintf(f, "  %-26s %s\n", "-h, --help", "show this help");
}

static cli_opt *s_find(cli_opt *opts, const char *name, size_t len)
{
    for (cli_opt *o = opts; o && o->name; o++)
        if (strlen(o->name) == len && strncmp(o->name, name, len) == 0)
            return o;
    return NULL;
}

static int s_store(const cli_spec *spec, cli_opt *o, const char *val)
{
    switch (o->kind) {
    case CLI_FLAG:
        *(int *)o->dest = 1;
        break;
    case CLI_STR:
        if (!*val)
            return cli_usage(spec, "--%s: empty value", o->name);
        *(const char **)o->dest = val;
        break;
    case CLI_DOUBLE:
        if (cli_parse_double(val, (double *)o->dest) != 0)
            return cli_usage(spec, "--%s: '%s' is not a finite number", o->name, val);
        break;
    case CLI_UINT:
        if (cli_parse_u64(val, (uint64_t *)o->dest) != 0)
            return cli_usage(spec, "--%s: '%s' is not a non-negative integer", o->name, val);
        break;
    case CLI_LIST:
        if (!*val)
            return cli_usage(spec, "--%s: empty value", o->name);
        if (s_list_push((cli_list *)o->dest, val) != 0)
            return cli_usage(spec, "out of memory");
        break;
    }
    o->seen = 1;
    return CLI_PARSE_OK;
}

int cli_parse(const cli_spec *spec, cli_opt *opts, int argc, char **argv, char **pos, int *npos)
{
    *npos = 0;
    int only_pos = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (only_pos || a[0] != '-' || a[1] == '\0' || (a[1] != '-' && a[1] != 'h')) {
            /* "-" alone and negative numbers like "-1" are positional */
            pos[(*npos)++] = argv[i];
            continue;
        }
        if (strcmp(a, "--") == 0) {
            only_pos = 1;
            continue;
        }
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            cli_help(stdout, spec, opts);
            return CLI_PARSE_HELP;
        }
        if (a[1] != '-')
            return cli_usage(spec, "unknown option '%s'", a);
        const char *name = a + 2;
        const char *eq = strchr(name, '=');
        size_t len = eq ? (size_t)(eq - name) : strlen(name);
        cli_opt *o = s_find(opts, name, len);
        if (!o)
            return cli_usage(spec, "unknown option '--%.*s'", (int)len, name);
        if (o->kind != CLI_LIST && o->kind != CLI_FLAG && o->seen)
            return cli_usage(spec, "--%s given twice", o->name);
        const char *val = NULL;
        if (o->kind == CLI_FLAG) {
            if (eq)
                return cli_usage(spec, "--%s takes no value", o->name);
        } else if (eq) {
            val = eq + 1;
        } else if (i + 1 < argc) {
            val = argv[++i];
        } else {
            return cli_usage(spec, "--%s needs a value (%s)", o->name,
                             o->metavar ? o->metavar : "X");
        }
        int rc = s_store(spec, o, val);
        if (rc != CLI_PARSE_OK)
            return rc;
    }
    if (*npos < spec->min_pos)
        return cli_usage(spec, "missing argument%s%s", spec->args && *spec->args ? " " : "",
                         spec->args ? spec->args : "");
    if (spec->max_pos >= 0 && *npos > spec->max_pos)
        return cli_usage(spec, "unexpected argument '%s'", pos[spec->max_pos]);
    return CLI_PARSE_OK;
}

int cli_parse_cmd(const cli_spec *spec, cli_opt *opts, int argc, char **argv, char **pos, int *npos)
{
    if (argc - 1 > CLI_MAXPOS)
        return cli_usage(spec, "too many arguments");
    int rc = cli_parse(spec, opts, argc, argv, pos, npos);
    if (rc == CLI_PARSE_HELP)
        return CLI_EXIT_OK;
    if (rc != CLI_PARSE_OK)
        return CLI_EXIT_USAGE;
    return -1;
}

int cli_session_arg(const cli_spec *spec, const char *arg, uint32_t *id)
{
    if (cli_parse_session(arg, id) != 0)
        return cli_usage(spec, "'%s' is not a session id (a positive integer)", arg);
    return -1;
}

int cli_parse_session_cmd(const cli_spec *spec, cli_opt *opts, int argc, char **argv, uint32_t *id)
{
    char *pos[CLI_MAXPOS];
    int npos;
    int rc = cli_parse_cmd(spec, opts, argc, argv, pos, &npos);
    return rc < 0 ? cli_session_arg(spec, pos[0], id) : rc;
}
