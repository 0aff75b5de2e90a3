/* lugre.c: the `lugre` command line: global options, then one command from the table below.
 * With no --server it starts an embedded server in-process (inproc://) and talks to it through
 * the same client library as to a remote daemon. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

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
    {"destroy", cmd_destroy, "destroy a session"},
    {"trace", cmd_trace, "read samples from a session's trace ring buffer as CSV"},
    {"watch", cmd_watch, "follow a session's stream as CSV (gaps filled from the ring)"},
    {"stats", cmd_stats, "server counters"},
    {"keygen", cmd_keygen, "write a CURVE key pair: NAME (public) and NAME_secret (mode 0600)"},
    {"monitor", cmd_monitor, "live view of sessions: state, stick/slip, plots; --record CSV"},
    {"plot", cmd_plot, "draw a trace CSV with gnuplot: four panels or the l-v phase portrait"},
    {"paper", cmd_paper, "rerun the paper's studies: traces, figures and a claims report"},
};

#define S_NCOMMANDS (sizeof s_commands / sizeof s_commands[0])

static void s_help(FILE *f)
{
    fprintf(f, "usage: lugre [--server EP] [--stream EP] [--timeout MS] [--retries N] COMMAND "
               "[options]\n\n"
               "Client of lugred, the LuGre stick-slip simulation service. Without --server an\n"
               "embedded server runs in-process, so every command works without a daemon.\n\n"
               "global options:\n"
               "  --server EP                request endpoint of a lugred (tcp://host:5555)\n"
               "  --stream EP                its stream endpoint (default: as the server says)\n"
               "  --timeout MS               wait this long for a reply before retrying (5000)\n"
               "  --retries N                resend a request this often before giving up (3)\n"
               "  --server-key FILE|Z85      the daemon's public key: CURVE (env LUGRE_SERVER_KEY)\n"
               "  --key NAME                 this client's key pair, NAME and NAME_secret from\n"
               "                             lugre keygen (env LUGRE_KEY; docs/security.md)\n"
               "  --version                  print the version\n"
               "  -h, --help                 show this help\n\ncommands:\n");
    for (size_t i = 0; i < S_NCOMMANDS; i++)
        fprintf(f, "  %-12s %s\n", s_commands[i].name, s_commands[i].summary);
    fprintf(f, "\n'lugre COMMAND --help' describes a command. Exit status: 0 ok, 1 failed, "
               "2 usage error.\n");
}

static int s_bad(const char *fmt, const char *arg)
{
    fprintf(stderr, "lugre: ");
    fprintf(stderr, fmt, arg);
    fprintf(stderr, " (see 'lugre --help')\n");
    return CLI_EXIT_USAGE;
}

/* "--name value" or "--name=value": the value, or NULL when a is not --name. */
static const char *s_value(int argc, char **argv, int *i, const char *name, int *missing)
{
    const char *a = argv[*i];
    size_t n = strlen(name);
    if (strncmp(a, name, n) != 0)
        return NULL;
    if (a[n] == '=')
        return a + n + 1;
    if (a[n] != '\0')
        return NULL;
    if (*i + 1 >= argc) {
        *missing = 1;
        return NULL;
    }
    return argv[++*i];
}

int main(int argc, char **argv)
{
    lugre_cli cli;
    memset(&cli, 0, sizeof cli);
    cli.timeout_ms = 5000;
    cli.retries = 3;
    int i = 1;
    for (; i < argc && argv[i][0] == '-'; i++) {
        const char *a = argv[i];
        int missing = 0;
        const char *v;
        uint64_t n;
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            s_help(stdout);
            return CLI_EXIT_OK;
        } else if (strcmp(a, "--version") == 0) {
            printf("lugre %s\n", LUGRE_VERSION);
            return CLI_EXIT_OK;
        } else if ((v = s_value(argc, argv, &i, "--server", &missing)) != NULL) {
            if (!*v)
                return s_bad("--server: empty endpoint%s", "");
            cli.server = v;
        } else if ((v = s_value(argc, argv, &i, "--stream", &missing)) != NULL) {
            if (!*v)
                return s_bad("--stream: empty endpoint%s", "");
            cli.stream = v;
        } else if ((v = s_value(argc, argv, &i, "--timeout", &missing)) != NULL) {
            if (cli_parse_u64(v, &n) != 0 || n == 0 || n > 3600000)
                return s_bad("--timeout: '%s' is not a number of milliseconds (1..3600000)", v);
            cli.timeout_ms = (int)n;
        } else if ((v = s_value(argc, argv, &i, "--server-key", &missing)) != NULL) {
            cli.server_key = v;
        } else if ((v = s_value(argc, argv, &i, "--key", &missing)) != NULL) {
            cli.key = v;
        } else if ((v = s_value(argc, argv, &i, "--retries", &missing)) != NULL) {
            if (cli_parse_u64(v, &n) != 0 || n > 100)
                return s_bad("--retries: '%s' is not a count (0..100)", v);
            cli.retries = (int)n;
        } else if (missing) {
            return s_bad("%s needs a value", a);
        } else {
            return s_bad("unknown option '%s'", a);
        }
    }
    if (i >= argc) {
        fprintf(stderr, "lugre: no command given (see 'lugre --help')\n");
        return CLI_EXIT_USAGE;
    }
    const s_command *cmd = NULL;
    for (size_t k = 0; k < S_NCOMMANDS; k++)
        if (strcmp(argv[i], s_commands[k].name) == 0)
            cmd = &s_commands[k];
    if (!cmd)
        return s_bad("unknown command '%s'", argv[i]);
    int rc = cmd->fn(&cli, argc - i, argv + i);
    cli_close(&cli);
    return rc;
}
