/* lugred_doc.c: lugred's man page (lugred.8) and bash completion, written at build time from
 * the daemon's own option table (config.c), so they cannot disagree with what lugred parses.
 * A build tool, not installed: usage: lugred_doc man|completion VERSION */
#include <stdio.h>
#include <string.h>

#include "config.h"
#include "opt.h"

#define S_MAX 128

/* config.c's rows as the common parser's rows: the same names, values, defaults, bounds,
 * environment and help; the test-only ones in a section of their own. */
static size_t s_rows(opt_row *out, int test_only)
{
    size_t n = 0, k = 0;
    const lugri_option *t = lugri_options(&n);
    for (size_t i = 0; i < n && k + 1 < S_MAX; i++) {
        const lugri_option *o = &t[i];
        if (o->test_only != test_only)
            continue;
        opt_type type = o->type == LUGRI_OPT_FLAG     ? OPT_FLAG
                        : o->type == LUGRI_OPT_ACTION ? OPT_ACTION
                        : o->type == LUGRI_OPT_U32    ? OPT_UINT
                        : o->type == LUGRI_OPT_F64    ? OPT_DOUBLE
                                                      : OPT_STRING;
        int numeric = type == OPT_UINT || type == OPT_DOUBLE;
        out[k++] = (opt_row){.name = o->name,
                             .type = type,
                             .flags = numeric ? OPT_BOUNDED : 0,
                             .min = o->min,
                             .max = o->max,
                             .def = o->type == LUGRI_OPT_FLAG ? NULL : o->def,
                             .env = o->env,
                             .metavar = o->metavar,
                             .help = o->doc};
    }
    out[k] = (opt_row){.name = NULL};
    return k;
}

int main(int argc, char **argv)
{
    if (argc != 3 || (strcmp(argv[1], "man") != 0 && strcmp(argv[1], "completion") != 0)) {
        fprintf(stderr, "usage: lugred_doc man|completion VERSION\n");
        return 2;
    }
    opt_row rows[S_MAX], test[S_MAX];
    s_rows(rows, 0);
    s_rows(test, 1);
    if (strcmp(argv[1], "completion") == 0) {
        opt_completion_begin(stdout, "lugred", rows, NULL, 0);
        opt_completion_end(stdout, "lugred");
        return fflush(stdout) == 0 ? 0 : 1;
    }
    opt_man m = {.name = "lugred",
                 .section = 8,
                 .title = "the LuGre stick-slip simulation daemon",
                 .version = argv[2]};
    opt_man_header(stdout, &m, "[OPTION]...",
                   "The LuGre stick-slip simulation daemon: lugre.v1 requests on a ZeroMQ ROUTER "
                   "socket, trace batches on a PUB socket. Flags override environment variables, "
                   "which override defaults. Once both sockets are bound, lugred prints one line "
                   "on stdout, rpc=ENDPOINT pub=ENDPOINT, with the ports actually bound.");
    opt_man_options(stdout, "OPTIONS", 0, rows);
    opt_man_options(stdout, "TEST-ONLY OPTIONS", 0, test);
    opt_man_section(stdout, "SIGNALS",
                    "SIGINT and SIGTERM stop it cleanly (exit status 0); SIGHUP rereads the "
                    "CURVE allowlist (--keys-dir).");
    opt_man_section(stdout, "SEE ALSO", "lugre(1), lugre-dwell(1), lugre-position(1)");
    return fflush(stdout) == 0 ? 0 : 1;
}
