/* config_doc.c: lugred's --help, man page (lugred.8) and bash completion, written by the one
 * option parser's writers (common/opt.h) from the very rows config.c parses. Apart from
 * config.c so that the embeddable server (liblugre-server) takes none of the writers: only
 * lugred and the tests link this (lugre_config_doc). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"

#define S_MAX 128 /* rows at most in a slice of the table */

static const opt_spec s_spec = {
    .prog = "lugred",
    .usage = "lugred [OPTION]...",
    .summary = "The LuGre stick-slip simulation daemon: lugre.v1 requests on a ZeroMQ ROUTER "
               "socket, trace batches on a PUB socket (see proto/lugre/v1/lugre.proto).",
    .options_title = "options (flags override environment variables, which override defaults):",
    .indent = 36,
    .width = 100,
    .no_help_line = 1,
    .epilog = "\nOnce both sockets are bound, lugred prints one line on stdout:\n"
              "  rpc=ENDPOINT pub=ENDPOINT\n"
              "with the ports actually bound. SIGINT and SIGTERM stop it cleanly (exit status 0);\n"
              "SIGHUP rereads the CURVE allowlist (--keys-dir).\n",
};

int lugri_config_help(char *buf, size_t len, const char *prog)
{
    opt_spec spec = s_spec;
    char usage[128];
    if (prog) {
        snprintf(usage, sizeof usage, "%s [OPTION]...", prog);
        spec.prog = prog;
        spec.usage = usage;
    }
    char *text = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&text, &n);
    if (!f)
        return -1;
    opt_help(f, &spec, lugri_options(NULL));
    if (fclose(f) != 0) {
        free(text);
        return -1;
    }
    if (buf && len) {
        size_t k = n < len ? n : len - 1;
        memcpy(buf, text, k);
        buf[k] = '\0';
    }
    free(text);
    return (int)n;
}

/* The rows from..to (the test-only ones, or the others) as a table of their own. */
static void s_slice(opt_row *rows, size_t from, size_t to)
{
    const opt_row *all = lugri_options(NULL);
    size_t k = 0;
    for (size_t i = from; i < to && k < S_MAX; i++)
        rows[k++] = all[i];
    rows[k] = (opt_row){.name = NULL};
}

/* The index of the test-only heading: the rows before it are the production options. */
static size_t s_test_heading(void)
{
    size_t n = 0, i = 0;
    const opt_row *all = lugri_options(&n);
    while (i < n && all[i].type != OPT_HEADING)
        i++;
    return i;
}

static void s_man_rows(FILE *f, const char *title, size_t from, size_t to)
{
    opt_row rows[S_MAX + 1];
    s_slice(rows, from, to);
    opt_man_options(f, title, 0, rows);
}

void lugri_config_man(FILE *f, const char *version)
{
    size_t test = s_test_heading();
    opt_man m = {.name = "lugred",
                 .section = 8,
                 .title = "the LuGre stick-slip simulation daemon",
                 .version = version};
    opt_man_header(f, &m, "[OPTION]...",
                   "The LuGre stick-slip simulation daemon: lugre.v1 requests on a ZeroMQ ROUTER "
                   "socket, trace batches on a PUB socket. Flags override environment variables, "
                   "which override defaults. Once both sockets are bound, lugred prints one line "
                   "on stdout, rpc=ENDPOINT pub=ENDPOINT, with the ports actually bound.");
    s_man_rows(f, "OPTIONS", 0, test);
    size_t n = 0;
    (void)lugri_options(&n);
    s_man_rows(f, "TEST-ONLY OPTIONS", test + (test < n), n);
    opt_man_section(f, "SIGNALS",
                    "SIGINT and SIGTERM stop it cleanly (exit status 0); SIGHUP rereads the "
                    "CURVE allowlist (--keys-dir).");
    opt_man_section(f, "SEE ALSO", "lugre(1), lugre-dwell(1), lugre-position(1)");
}

void lugri_config_completion(FILE *f)
{
    opt_row rows[S_MAX + 1]; /* the production options, as the man page lists them */
    s_slice(rows, 0, s_test_heading());
    opt_completion_begin(f, "lugred", rows, NULL, 0);
    opt_completion_end(f, "lugred");
}
