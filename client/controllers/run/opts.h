/* opts.h: the controller programs' command lines. One table per program plus the common one
 * drives getopt_long, the checks and --help, so a flag cannot be parsed and not documented. */
#ifndef LUGRE_CTL_OPTS_H
#define LUGRE_CTL_OPTS_H

#include <stddef.h>

#include "loop.h"

enum { CTL_EXIT_OK = 0, CTL_EXIT_FAIL = 1, CTL_EXIT_USAGE = 2 };

typedef struct ctl_opt {
    const char *name;    /* long option */
    const char *metavar; /* NULL: a flag without argument */
    const char *help;
    int id; /* unique; a program's own from 200 to 999 */
} ctl_opt;

/* A program: its own options and a handler for them. */
typedef struct ctl_prog {
    const char *name;    /* "lugre-dwell" */
    const char *usage;   /* the synopsis after the name */
    const char *about;   /* a paragraph for --help */
    const ctl_opt *opts; /* terminated by {0} */
    /* Takes one of the program's options; 0, or -1 with a reason in err. */
    int (*handle)(void *self, int id, const char *arg, char *err, size_t errlen);
    void *self;
} ctl_prog;

/* Everything every controller takes. */
typedef struct ctl_common {
    ctl_loop_opts loop;
    int json; /* print the summary as one JSON object */
    int help; /* --help was given (printed already) */
} ctl_common;

/* Fills c with the defaults (the program may change them before parsing). */
void ctl_common_defaults(ctl_common *c, const char *prog);
/* Parses argv. CTL_EXIT_OK, or CTL_EXIT_USAGE after printing "prog: reason" and a hint. */
int ctl_parse(const ctl_prog *p, ctl_common *c, int argc, char **argv);
/* Number parsers for handlers: a finite double, and a double > 0. */
int ctl_parse_double(const char *opt, const char *arg, double *out, char *err, size_t errlen);
int ctl_parse_positive(const char *opt, const char *arg, double *out, char *err, size_t errlen);

#endif
