/* lugre.c: the `lugre` command line: global options, then one command from the table below.
 * simulate, sweep, linearize and paper start an embedded server in-process (inproc://) when
 * no --server (LUGRE_SERVER) is given, and talk to it through the same client library as to a
 * remote daemon; the other commands need a daemon (cli_conn.c). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "suggest.h"

#ifndef LUGRE_VERSION
#define LUGRE_VERSION "0"
#endif

typedef struct s_command {
    const char *name;
    cli_cmd_fn fn;
    const char *summary;
} s_command;

static const s_command s_commands[] = {
    {"simulate", cmd_simulate, "one run of a preset: trace as CSV, cycle metrics"},
    {"sweep", cmd_sweep, "a parameter study: metrics over a grid of parameter values"},
    {"sweep-gather", cmd_sweep_gather, "join the shard files of sweep --out-dir, in grid order"},
    {"fit", cmd_fit, "estimate the model's parameters from a measured trace (docs/fit.md)"},
    {"linearize", cmd_linearize, "Jacobian, eigenvalues and characteristic polynomial"},
    {"params", cmd_params, "the parameter table, presets, laws and methods"},
    {"create", cmd_create, "create a session"},
    {"list", cmd_list, "list the sessions"},
    {"get", cmd_get, "show a session: parameters, state, metrics, counters"},
    {"set", cmd_set, "change parameters of a session (name=value ...), atomically"},
    {"inputs", cmd_inputs, "set the inputs vp and u of a session"},
    {"step", cmd_step, "advance a session by steps of dt"},
    {"step-batch", cmd_step_batch, "step several sessions in one request (BatchStep)"},
    {"run", cmd_run, "advance a session to a time in the background (or stop it)"},
    {"reset", cmd_reset, "put a session back to its initial state"},
    {"snapshot", cmd_snapshot, "save a session to a file"},
    {"restore", cmd_restore, "restore a snapshot file into a new or an existing session"},
    {"fork", cmd_fork, "a new session from another one's current state (snapshot + restore)"},
    {"destroy", cmd_destroy, "destroy a session"},
    {"trace", cmd_trace, "read samples from a session's trace ring buffer as CSV"},
    {"watch", cmd_watch, "follow a session's stream as CSV (gaps filled from the ring)"},
    {"stats", cmd_stats, "server counters"},
    {"keygen", cmd_keygen, "write a CURVE key pair: NAME (public) and NAME_secret (mode 0600)"},
    {"monitor", cmd_monitor, "live view of sessions: state, stick/slip, plots; --record CSV"},
    {"plot", cmd_plot, "draw a trace CSV with gnuplot: four panels or the l-v phase portrait"},
    {"paper", cmd_paper, "rerun the paper's studies: traces, figures and a claims report"},
    {"bridge", cmd_bridge, "serve sessions to Foxglove, a web page and PlotJuggler (viewers)"},
};

#define S_NCOMMANDS (sizeof s_commands / sizeof s_commands[0])

/* The man page (lugre.1) or the bash completion, from the global table and every command's
 * own: each command runs in opt_parse()'s documentation mode, which writes its table. */
static int s_docs(lugri_cli *cli, const opt_spec *spec, const opt_row *rows, int man)
{
    if (man) {
        opt_man m = {.name = "lugre",
                     .section = 1,
                     .title = "client of lugred, the LuGre "
                              "stick-slip simulation service",
                     .version = LUGRE_VERSION};
        opt_man_header(stdout, &m, "[global options] COMMAND [options] [arguments]", spec->summary);
        opt_man_options(stdout, "GLOBAL OPTIONS", 0, rows);
        printf(".SH COMMANDS\n");
    } else {
        const char *words[S_NCOMMANDS];
        for (size_t i = 0; i < S_NCOMMANDS; i++)
            words[i] = s_commands[i].name;
        opt_completion_begin(stdout, "lugre", rows, words, S_NCOMMANDS);
    }
    opt_doc_mode(man ? OPT_DOC_MAN : OPT_DOC_COMPLETION, stdout);
    for (size_t i = 0; i < S_NCOMMANDS; i++) {
        char *argv[] = {(char *)s_commands[i].name, NULL};
        (void)s_commands[i].fn(cli, 1, argv);
    }
    opt_doc_mode(OPT_DOC_NONE, NULL);
    if (man) {
        opt_man_section(stdout, "ENVIRONMENT",
                        "LUGRE_SERVER: the default of --server. LUGRE_SERVER_KEY, LUGRE_KEY: "
                        "the CURVE keys of --server-key and --key. LUGRE_GNUPLOT: the gnuplot of "
                        "lugre plot and lugre paper.");
        opt_man_section(stdout, "EXIT STATUS", "0 ok, 1 failed, 2 usage error.");
        opt_man_section(stdout, "SEE ALSO", "lugred(8), lugre-dwell(1), lugre-position(1)");
    } else {
        opt_completion_end(stdout, "lugre");
    }
    return fflush(stdout) == 0 ? CLI_EXIT_OK : CLI_EXIT_FAIL;
}

/* The global options: one table drives parsing, bounds and --help. */
static int s_global(lugri_cli *cli, int argc, char **argv, char **pos, int *npos)
{
    static char epilog[4096];
    size_t n = (size_t)snprintf(epilog, sizeof epilog, "\ncommands:\n");
    for (size_t i = 0; i < S_NCOMMANDS && n < sizeof epilog; i++)
        n += (size_t)snprintf(epilog + n, sizeof epilog - n, "  %-12s %s\n", s_commands[i].name,
                              s_commands[i].summary);
    if (n < sizeof epilog)
        snprintf(epilog + n, sizeof epilog - n,
                 "\n'lugre COMMAND --help' describes a command. Exit status: 0 ok, 1 failed, "
                 "2 usage error.\n");
    int version = 0, man = 0, completion = 0;
    opt_row rows[] = {
        {ROW_STR("server", &cli->server, "EP", "the lugred to use (tcp://host:5555)"),
         ROW_ENV("LUGRE_SERVER")},
        {ROW_STR("stream", &cli->stream, "EP",
                 "its stream endpoint (default: as the server says)")},
        {ROW_INT("timeout", &cli->timeout_ms, "MS",
                 "the reply timeout: wait this long for a reply before retrying"),
         ROW_FLAGS(OPT_BOUNDED | OPT_SHOW_DEF), .min = 1, .max = 3600000, ROW_DEF("5000")},
        {ROW_INT("retries", &cli->retries, "N", "resend a request this often before giving up"),
         ROW_FLAGS(OPT_BOUNDED | OPT_SHOW_DEF), .min = 0, .max = 100, ROW_DEF("3")},
        {ROW_STR("server-key", &cli->server_key, "FILE|Z85",
                 "the daemon's public key: CURVE (env LUGRE_SERVER_KEY)")},
        {ROW_STR("key", &cli->key, "NAME",
                 "this client's key pair, NAME and NAME_secret from lugre keygen (env LUGRE_KEY; "
                 "docs/security.md)")},
        {ROW_ACTION("version", &version, "print the version")},
        /* the build writes lugre.1 and the bash completion with these (s_docs) */
        {ROW_ACTION("help-man", &man, "print the man page"), ROW_FLAGS(OPT_HIDDEN)},
        {ROW_ACTION("help-completion", &completion, "print the bash completion"),
         ROW_FLAGS(OPT_HIDDEN)},
        OPT_ROW_END};
    opt_spec spec = {
        .prog = "lugre",
        .usage = "lugre [--server EP] [--stream EP] [--timeout MS] [--retries N] COMMAND [options]",
        .summary = "Client of lugred, the LuGre stick-slip simulation service. The commands on a "
                   "daemon's sessions need --server EP or LUGRE_SERVER; simulate, sweep, "
                   "linearize and paper run on an embedded in-process server when neither is "
                   "given.",
        .options_title = "global options:",
        .stop_at_pos = 1,
        .max_pos = -1,
        .epilog = epilog};
    int rc = opt_parse(&spec, rows, argc, argv, pos, npos);
    if (rc == OPT_EXIT && version)
        printf("lugre %s\n", LUGRE_VERSION);
    if (rc == OPT_EXIT && (man || completion))
        return s_docs(cli, &spec, rows, man);
    if (rc == OPT_EXIT)
        return CLI_EXIT_OK;
    if (rc != OPT_OK)
        return CLI_EXIT_USAGE;
    if (*npos == 0) {
        fprintf(stderr, "lugre: no command given (see 'lugre --help')\n");
        return CLI_EXIT_USAGE;
    }
    return -1;
}

int main(int argc, char **argv)
{
    lugri_cli cli;
    memset(&cli, 0, sizeof cli);
    char **pos = calloc((size_t)argc + 1, sizeof *pos);
    if (!pos) {
        fprintf(stderr, "lugre: out of memory\n");
        return CLI_EXIT_FAIL;
    }
    int npos = 0;
    int rc = s_global(&cli, argc, argv, pos, &npos);
    if (rc >= 0) {
        free(pos);
        return rc;
    }
    const s_command *cmd = NULL;
    for (size_t k = 0; k < S_NCOMMANDS; k++)
        if (strcmp(pos[0], s_commands[k].name) == 0)
            cmd = &s_commands[k];
    if (!cmd) {
        const char *near = suggest_best_in(pos[0], s_commands, S_NCOMMANDS, sizeof *s_commands);
        if (near)
            fprintf(stderr,
                    "lugre: unknown command '%s'; did you mean '%s'? (see 'lugre --help')\n",
                    pos[0], near);
        else
            fprintf(stderr, "lugre: unknown command '%s' (see 'lugre --help')\n", pos[0]);
        free(pos);
        return CLI_EXIT_USAGE;
    }
    rc = cmd->fn(&cli, npos, pos);
    cli_close(&cli);
    free(pos);
    return rc;
}
