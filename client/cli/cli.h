/* cli.h: what the files of the `lugre` command line share: the connection context, the
 * table-driven option parser, output helpers and the command entry points. */
#ifndef LUGRI_CLI_H
#define LUGRI_CLI_H

#include <stdint.h>
#include <stdio.h>

#include "lugre/client.h"
#include "json_writer.h"
#include "numfmt.h"
#include "opt.h"
#include "opt_model.h"
#include "opt_solver.h"
#include "trace_csv.h"

/* Exit codes of every command. */
enum { CLI_EXIT_OK = 0, CLI_EXIT_FAIL = 1, CLI_EXIT_USAGE = 2 };

/* ---- connection (cli_conn.c) ------------------------------------------------------------ */

typedef struct cli_embed cli_embed;

typedef struct lugri_cli {
    const char *server;     /* --server or LUGRE_SERVER, NULL: embedded server over inproc:// */
    const char *stream;     /* --stream, NULL: from Hello (or the embedded server) */
    int timeout_ms;         /* --timeout */
    int retries;            /* --retries */
    const char *server_key; /* --server-key FILE|Z85, NULL: LUGRE_SERVER_KEY (CURVE) */
    const char *key;        /* --key NAME (NAME, NAME_secret), NULL: LUGRE_KEY */
    lugre_client_keys keys; /* loaded by cli_connect for a --server */
    void *ctx;              /* ZeroMQ context shared with the embedded server */
    cli_embed *embed;
    lugre_client *client;
    lugre_hello_info hello;
    char stream_ep[256];
} lugri_cli;

/* Connects and says Hello: to --server (or LUGRE_SERVER), or for the commands that may
 * (cli_embedded_ok: simulate, sweep, linearize, paper) to an embedded server when neither is
 * given. The first Hello fails fast (within 3 s) when nothing answers. On failure prints one
 * line for `cmd` and returns CLI_EXIT_FAIL, or CLI_EXIT_USAGE when no daemon was named. */
int cli_connect(lugri_cli *cli, const char *cmd);
int cli_embedded_ok(const char *cmd);
/* -1 when there is a --server, else prints why one is needed and returns CLI_EXIT_USAGE. */
int cli_need_server(const lugri_cli *cli, const char *cmd);
/* The stream endpoint to subscribe to: --stream, else the server's, with a wildcard host
 * replaced by the request endpoint's host. */
const char *cli_stream_endpoint(lugri_cli *cli);
void cli_close(lugri_cli *cli);
/* Prints "lugre CMD: <server's message> (--flag)" for rc (with "<what>: " before it when the
 * failing request is not the command's own), in the CLI's words, and returns CLI_EXIT_FAIL. */
int cli_fail(lugri_cli *cli, const char *cmd, const char *what, int rc);

/* The embedded server (cli_embed.c, or cli_embed_none.c in a build without lugre_server). */
int cli_embed_start(cli_embed **out, void *ctx, char *rpc_ep, size_t rpc_len, char *pub_ep,
                    size_t pub_len, char *err, size_t errlen);
void cli_embed_stop(cli_embed **ep);

/* ---- options (opt_row.c) ---------------------------------------------------------------- */

/* The option parser is common/opt.h; the commands use its names (opt_row, opt_spec, opt_list). */
#define CLI_SPEC(p, a, s, mn, mx)                                                                  \
    {                                                                                              \
        .prog = (p), .args = (a), .summary = (s), .min_pos = (mn), .max_pos = (mx)                 \
    }

/* opt_parse() for a command with at most CLI_MAXPOS arguments: -1 to go on, else the exit
 * code (CLI_EXIT_OK after --help, CLI_EXIT_USAGE after an error line). */
#define CLI_MAXPOS 64
int cli_parse_cmd(const opt_spec *spec, opt_row *opts, int argc, char **argv, char **pos,
                  int *npos);
/* A positional session id: -1 when good, else the usage exit code. */
int cli_session_arg(const opt_spec *spec, const char *arg, uint32_t *id);
/* cli_parse_cmd() then cli_session_arg() of the first argument, for a command whose one
 * argument is a session id (min_pos = max_pos = 1): -1 to go on, else the exit code. */
int cli_parse_session_cmd(const opt_spec *spec, opt_row *opts, int argc, char **argv, uint32_t *id);
/* The opening of a command that has no checks of its own between parsing and connecting:
 * cli_parse_cmd() (positional arguments are dropped) or cli_parse_session_cmd(), then
 * cli_connect() for the command of spec->prog ("lugre get": "get"). -1 when connected, else
 * the exit code. (cli_conn.c) */
int cli_begin(lugri_cli *cli, const opt_spec *spec, opt_row *opts, int argc, char **argv);
int cli_begin_session(lugri_cli *cli, const opt_spec *spec, opt_row *opts, int argc, char **argv,
                      uint32_t *id);
int cli_parse_session(const char *s, uint32_t *out);

/* ---- model and solver arguments ------------------------------------------------------- */

/* The model options (--preset, --set) and the solver options of the commands are common/'s
 * row fragments: OPT_MODEL_ROWS with opt_model_check() (opt_model.h), OPT_SOLVER_ROWS with
 * opt_solver_to() (opt_solver.h). */

/* ---- advancing a session (cli_advance.c) ----------------------------------------------- */

typedef struct cli_advance {
    /* in */
    uint32_t id;
    uint64_t step0;     /* the session's step index now */
    uint64_t steps;     /* steps to take */
    uint32_t max_chunk; /* steps per request at most (0: the server's limit); with
                         * read_trace at most the session's ring capacity */
    int read_trace;     /* read every step's sample back from the ring */
    uint64_t seq;       /* sequence number of the next sample (read_trace) */
    void (*on_sample)(void *arg, const lugre_sample *s);
    void (*on_progress)(void *arg, uint64_t done, uint64_t steps);
    void *arg;
    /* out */
    uint64_t done;          /* steps taken */
    uint64_t samples;       /* samples read */
    uint64_t lost;          /* samples the ring no longer had (then LUGRE_ELIMIT) */
    lugre_step_result last; /* the last Step's reply: state, metrics */
    const char *what;       /* the request that failed */
    int interrupted;        /* SIGINT or SIGTERM stopped it between two requests */
} cli_advance;

/* ---- interrupts (cli_interrupt.c) ------------------------------------------------------- */

/* SIGINT and SIGTERM set a flag instead of ending the process. */
void cli_interrupt_on(void);
/* The signal that came (0: none). */
int cli_interrupted(void);
/* 128 + that signal, the exit status of a command it stopped. */
int cli_interrupt_exit(void);

/* Takes the steps; returns LUGRE_OK or the error of the failing request (a->what). */
int cli_advance_run(lugri_cli *cli, cli_advance *a);
/* Number of steps of dt to reach time until. */
uint64_t cli_steps_to(double until, double dt);

/* ---- output (cli_out.c) ----------------------------------------------------------------- */

/* The JSON writer is common/json_writer.h, the trace sinks client/common/trace_sink.h. */
/* The metrics' members in the open object: cycles, period, first_breakaway, stick_time,
 * slip_time, peak_velocity, mean_velocity, displacement_per_cycle, max_friction,
 * max_elongation; and as one object on a line of its own. */
void cli_jw_metrics(jw *w, const lugre_metrics *m);
void cli_json_metrics(FILE *f, const lugre_metrics *m);
/* The state {x, l, v, z} as a member (key) or array element (NULL). */
void cli_jw_state(jw *w, const char *key, const lugre_state *s);
/* The session's info object. */
void cli_jw_info(jw *w, const char *key, const lugre_session_info *i);
/* A session a command made (create, restore, fork): its id, or with json its info line. */
void cli_print_new_session(const lugre_session_info *i, int json);
/* Metric names in output order, and their values (NaN where undefined). */
#define CLI_N_METRICS 10
const char *const *cli_metric_names(void);
void cli_metric_values(const lugre_metrics *m, double v[CLI_N_METRICS]);

/* ---- commands --------------------------------------------------------------------------- */

typedef int (*cli_cmd_fn)(lugri_cli *cli, int argc, char **argv);

int cmd_create(lugri_cli *cli, int argc, char **argv);
int cmd_list(lugri_cli *cli, int argc, char **argv);
int cmd_get(lugri_cli *cli, int argc, char **argv);
int cmd_set(lugri_cli *cli, int argc, char **argv);
int cmd_inputs(lugri_cli *cli, int argc, char **argv);
int cmd_step(lugri_cli *cli, int argc, char **argv);
int cmd_step_batch(lugri_cli *cli, int argc, char **argv);
int cmd_run(lugri_cli *cli, int argc, char **argv);
int cmd_reset(lugri_cli *cli, int argc, char **argv);
int cmd_snapshot(lugri_cli *cli, int argc, char **argv);
int cmd_restore(lugri_cli *cli, int argc, char **argv);
int cmd_fork(lugri_cli *cli, int argc, char **argv);
int cmd_destroy(lugri_cli *cli, int argc, char **argv);
int cmd_stats(lugri_cli *cli, int argc, char **argv);
int cmd_params(lugri_cli *cli, int argc, char **argv);
int cmd_trace(lugri_cli *cli, int argc, char **argv);
int cmd_watch(lugri_cli *cli, int argc, char **argv);
int cmd_simulate(lugri_cli *cli, int argc, char **argv);
int cmd_sweep(lugri_cli *cli, int argc, char **argv);
int cmd_sweep_gather(lugri_cli *cli, int argc, char **argv);
int cmd_linearize(lugri_cli *cli, int argc, char **argv);
int cmd_keygen(lugri_cli *cli, int argc, char **argv);
int cmd_monitor(lugri_cli *cli, int argc, char **argv);
int cmd_plot(lugri_cli *cli, int argc, char **argv);
int cmd_paper(lugri_cli *cli, int argc, char **argv);
int cmd_bridge(lugri_cli *cli, int argc, char **argv);
int cmd_fit(lugri_cli *cli, int argc, char **argv);

#endif
