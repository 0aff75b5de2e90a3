/* opt.h: the one option parser of the programs (lugre and its commands, the controllers, the
 * benchmarks). A program declares its options in one table of rows; parsing, defaults, the
 * environment, bounds, --help, the man page and the bash completion all come from that table,
 * so they cannot disagree. Rows bind to the caller's variables (dest); after parsing, look a
 * row up by name (opt_given) rather than by its position. */
#ifndef LUGRI_COMMON_OPT_H
#define LUGRI_COMMON_OPT_H

#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>

typedef enum opt_type {
    OPT_END = 0, /* terminates a table (name NULL) */
    OPT_FLAG,    /* int: set to 1 */
    OPT_INT,     /* int */
    OPT_UINT,    /* uint64_t */
    OPT_DOUBLE,  /* double, finite */
    OPT_STRING,  /* const char *, not empty */
    OPT_ENUM,    /* int: index into choices */
    OPT_LIST,    /* opt_list: repeatable */
    OPT_ACTION,  /* int: set to 1, parsing stops (--version, --help-man) */
    OPT_HEADING  /* not an option: a heading in --help ("common options:") */
} opt_type;

/* Row flags. */
enum {
    OPT_BOUNDED = 1 << 0,   /* min and max apply */
    OPT_MIN_OPEN = 1 << 1,  /* the value must be > min, not >= */
    OPT_HIDDEN = 1 << 2,    /* parsed, but left out of --help, the man page and completion */
    OPT_SHOW_DEF = 1 << 3,  /* --help appends " (default DEF)" */
    OPT_PATH = 1 << 4,      /* the value is a file name (for completion) */
    OPT_MAX_OPEN = 1 << 5,  /* the value must be < max, not <= */
    OPT_SHOW_RANGE = 1 << 6 /* with OPT_SHOW_DEF: " (default DEF, range [MIN, MAX])" */
};

/* A repeatable option's values, in order; they point into argv. */
typedef struct opt_list {
    const char **v;
    size_t n, cap;
} opt_list;

enum { OPT_FROM_ENV = 1, OPT_FROM_ARGV = 2 }; /* where a row's value came from (seen) */

typedef struct opt_row {
    const char *name; /* long name without the dashes; NULL ends the table */
    opt_type type;
    void *dest;
    const char *def; /* default, parsed as a value before env and argv; NULL: dest untouched */
    double min, max; /* with OPT_BOUNDED */
    unsigned flags;
    const char *env; /* environment variable read before argv, NULL: none */
    const char *metavar;
    const char *help;
    const char *const *choices; /* OPT_ENUM: names, NULL-terminated */
    const char *alias_of;       /* an old name: the row it stands for (a deprecation note) */
    int required;               /* "--NAME METAVAR is required" when not given */
    int seen;                   /* set by the parser: 0, OPT_FROM_ENV or OPT_FROM_ARGV */
    /* Offset rows: a const table over a struct (lugred's configuration, server/config.c),
     * whose program stores each value itself at .offset in the struct, .size bytes wide, as
     * its own .kind says; dest stays NULL. --help, the man page and completion use these rows
     * as any others; opt_parse() does not take them. */
    size_t offset, size;
    int kind;
} opt_row;

/* Shorthands for table rows: {ROW_DBL("dt", &dt, "S", "step"), ROW_POSITIVE}. The modifiers
 * that set .flags (ROW_RANGE, ROW_POSITIVE, ROW_ABOVE, ROW_FLAGS) go one to a row. */
#define ROW_FLAG(n, d, h) .name = (n), .type = OPT_FLAG, .dest = (d), .help = (h)
#define ROW_STR(n, d, mv, h)                                                                       \
    .name = (n), .type = OPT_STRING, .dest = (d), .metavar = (mv), .help = (h)
#define ROW_DBL(n, d, mv, h)                                                                       \
    .name = (n), .type = OPT_DOUBLE, .dest = (d), .metavar = (mv), .help = (h)
#define ROW_UINT(n, d, mv, h)                                                                      \
    .name = (n), .type = OPT_UINT, .dest = (d), .metavar = (mv), .help = (h)
#define ROW_INT(n, d, mv, h) .name = (n), .type = OPT_INT, .dest = (d), .metavar = (mv), .help = (h)
#define ROW_LIST(n, d, mv, h)                                                                      \
    .name = (n), .type = OPT_LIST, .dest = (d), .metavar = (mv), .help = (h)
#define ROW_ENUM(n, d, ch, mv, h)                                                                  \
    .name = (n), .type = OPT_ENUM, .dest = (d), .choices = (ch), .metavar = (mv), .help = (h)
#define ROW_ACTION(n, d, h) .name = (n), .type = OPT_ACTION, .dest = (d), .help = (h)
#define ROW_HEADING(text)   .name = "", .type = OPT_HEADING, .help = (text)
#define ROW_RANGE(lo, hi)   .flags = OPT_BOUNDED, .min = (lo), .max = (hi)
#define ROW_POSITIVE        .flags = OPT_BOUNDED | OPT_MIN_OPEN, .min = 0, .max = HUGE_VAL
#define ROW_ABOVE(lo)       .flags = OPT_BOUNDED | OPT_MIN_OPEN, .min = (lo), .max = HUGE_VAL
#define ROW_FLAGS(f)        .flags = (f)
#define ROW_DEF(s)          .def = (s)
#define ROW_REQUIRED        .required = 1
#define ROW_ENV(e)          .env = (e)
#define OPT_ROW_END                                                                                \
    {                                                                                              \
        .name = NULL                                                                               \
    }

typedef struct opt_spec {
    const char *prog;     /* "lugre simulate": in every message */
    const char *args;     /* positional synopsis, "" for none */
    const char *summary;  /* one paragraph for --help (word-wrapped unless summary_raw) */
    int min_pos, max_pos; /* max_pos -1: any number */
    /* layout of --help: 0 means the defaults (29, 92) */
    int indent, width;
    const char *usage;         /* the text after "usage: " when not "PROG [options] ARGS" */
    const char *options_title; /* NULL: "options:" */
    int summary_raw;           /* print summary as it is */
    int stop_at_pos;    /* everything from the first positional on is positional (a command) */
    int no_help_line;   /* the table has its own help row */
    const char *epilog; /* printed after the options */
} opt_spec;

enum { OPT_OK = 0, OPT_EXIT = 1, OPT_USAGE = 2 };

/* Applies defaults, then the environment, then argv[1..argc). Positional arguments go to pos
 * (room for argc entries). OPT_OK; OPT_EXIT after --help (printed) or an OPT_ACTION (its dest
 * set); OPT_USAGE after one error line on stderr. */
int opt_parse(const opt_spec *spec, opt_row *rows, int argc, char **argv, char **pos, int *npos);
/* opt_parse() for a program that takes no positional argument (the benchmarks): -1 to go
 * on, else the exit status to return (0 after --help or --version, 2 after a usage error). */
int opt_parse_exit(const opt_spec *spec, opt_row *rows, int argc, char **argv);
/* Prints --help. */
void opt_help(FILE *f, const opt_spec *spec, const opt_row *rows);
/* Prints "PROG: message (see 'PROG --help')" and returns OPT_USAGE (2). */
int opt_usage(const opt_spec *spec, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* The row of that name (NULL: none), and whether it was given. */
opt_row *opt_find(opt_row *rows, const char *name);
int opt_given(const opt_row *rows, const char *name);
/* Whether it was given on the command line (not only in the environment). */
int opt_given_on_argv(const opt_row *rows, const char *name);
void opt_list_free(opt_list *l);

/* Strict number parsing: the whole string. 0 ok, -1 bad. */
int opt_parse_double(const char *s, double *out); /* finite */
int opt_parse_u64(const char *s, uint64_t *out);  /* digits only */

/* Generated documents (opt_doc.c): man pages and bash completion, written at build time by a
 * hidden --help-man / --help-completion of each program from the very tables it parses. */
typedef struct opt_man {
    const char *name;  /* "lugre" */
    int section;       /* 1 or 8 */
    const char *title; /* one line: what it is */
    const char *version;
} opt_man;
/* .TH, NAME, SYNOPSIS and DESCRIPTION. */
void opt_man_header(FILE *f, const opt_man *m, const char *synopsis, const char *description);
/* A heading (".SH title", or ".SS title" when sub; none when title is NULL) and a .TP item
 * per visible row. */
void opt_man_options(FILE *f, const char *title, int sub, const opt_row *rows);
/* Any further section: ".SH title" and its text, as roff. */
void opt_man_section(FILE *f, const char *title, const char *text);

/* A bash completion function _PROG for prog: global holds its options (for a program with
 * commands: the options before the command, whose value-taking ones are skipped to find the
 * command); commands the command words, or NULL. Between begin and end, one case per command
 * (opt_completion_case), then complete(1) is told. */
void opt_completion_begin(FILE *f, const char *prog, const opt_row *global,
                          const char *const *commands, size_t n_commands);
void opt_completion_case(FILE *f, const char *word, const opt_row *rows);
void opt_completion_end(FILE *f, const char *prog);

/* The build's documentation mode: while set, opt_parse() parses nothing; it writes its table
 * to f, as a man page subsection (OPT_DOC_MAN) or a completion case (OPT_DOC_COMPLETION), and
 * returns OPT_EXIT. lugre uses it to document every command from the command's own table. */
typedef enum opt_doc { OPT_DOC_NONE = 0, OPT_DOC_MAN, OPT_DOC_COMPLETION } opt_doc;
void opt_doc_mode(opt_doc mode, FILE *f);

#endif
