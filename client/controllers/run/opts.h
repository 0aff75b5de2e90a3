/* opts.h: the controller programs' command lines, on the one option parser (client/common/
 * opt.h): the program's own rows, then the rows every controller takes; one table drives
 * parsing, bounds, --help, the man page and the completion. */
#ifndef LUGRI_CTL_OPTS_H
#define LUGRI_CTL_OPTS_H

#include <stddef.h>

#include "loop.h"
#include "opt.h"

enum { CTL_EXIT_OK = 0, CTL_EXIT_FAIL = 1, CTL_EXIT_USAGE = 2 };

/* A program: its own options, bound to its own variables. */
typedef struct ctl_prog {
    const char *name;  /* "lugre-dwell" */
    const char *title; /* one line for the man page */
    const char *usage; /* the synopsis after the name */
    const char *about; /* a paragraph for --help */
    opt_row *opts;     /* terminated by OPT_ROW_END */
} ctl_prog;

/* Everything every controller takes. */
typedef struct ctl_common {
    ctl_loop_opts loop;
    int json; /* print the summary as one JSON object */
    int help; /* --help was given (printed already), or a document (--help-man) */
} ctl_common;

/* Fills c with the defaults (the program may change them before parsing). */
void ctl_common_defaults(ctl_common *c, const char *prog);
/* Parses argv. CTL_EXIT_OK, or CTL_EXIT_USAGE after printing "prog: reason" and a hint. */
int ctl_parse(const ctl_prog *p, ctl_common *c, int argc, char **argv);

#endif
