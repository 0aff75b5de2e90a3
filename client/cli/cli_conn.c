/* cli_conn.c: the CLI's connection: a remote daemon (--server) or the embedded server over
 * inproc://, reached through the same client library either way. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <zmq.h>

#include "cli.h"

#ifndef LUGRE_VERSION
#define LUGRE_VERSION "0"
#endif

/* The commands that may run on the embedded server: they need no daemon's sessions. */
static const char *const s_embedded[] = {"simulate", "sweep", "linearize", "paper", "fit"};

int cli_embedded_ok(const char *cmd)
{
    for (size_t i = 0; i < sizeof s_embedded / sizeof s_embedded[0]; i++)
        if (strcmp(cmd, s_embedded[i]) == 0)
            return 1;
    return 0;
}

int cli_need_server(const lugri_cli *cli, const char *cmd)
{
    if (cli->server)
        return -1;
    fprintf(stderr,
            "lugre %s: which lugred? give --server EP or set LUGRE_SERVER (only simulate, "
            "sweep, linearize and paper run on an embedded server)\n",
            cmd);
    return CLI_EXIT_USAGE;
}

int cli_connect(lugri_cli *cli, const char *cmd)
{
    if (cli->client)
        return CLI_EXIT_OK;
    if (!cli_embedded_ok(cmd)) {
        int need = cli_need_server(cli, cmd);
        if (need >= 0)
            return need;
    }
    char err[256] = "";
    char rpc[256] = "";
    char pub[256] = "";
    if (!cli->ctx) {
        cli->ctx = zmq_ctx_new();
        if (!cli->ctx) {
            fprintf(stderr, "lugre %s: cannot create a ZeroMQ context\n", cmd);
            return CLI_EXIT_FAIL;
        }
    }
    const char *ep = cli->server;
    if (!ep) {
        int rc = cli_embed_start(&cli->embed, cli->ctx, rpc, sizeof rpc, pub, sizeof pub, err,
                                 sizeof err);
        if (rc != LUGRE_OK) {
            fprintf(stderr, "lugre %s: cannot start the embedded server: %s\n", cmd,
                    *err ? err : lugre_strerror(rc));
            return CLI_EXIT_FAIL;
        }
        ep = rpc;
        snprintf(cli->stream_ep, sizeof cli->stream_ep, "%s", pub);
    }
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.timeout_ms = cli->timeout_ms;
    o.retries = cli->retries;
    if (cli->server) { /* the first Hello says within about 2 s that nothing answers */
        o.first_timeout_ms = LUGRE_CLIENT_FAST_FIRST_TIMEOUT_MS;
        o.first_retries = LUGRE_CLIENT_FAST_FIRST_RETRIES;
    }
    o.zmq_ctx = cli->ctx;
    o.name = "lugre-cli " LUGRE_VERSION;
    if (cli->server) { /* CURVE: --server-key/--key or LUGRE_SERVER_KEY/LUGRE_KEY */
        int krc = lugre_client_keys_load(&cli->keys, cli->server_key, cli->key, err, sizeof err);
        if (krc != LUGRE_OK) {
            fprintf(stderr, "lugre %s: %s\n", cmd, err);
            return krc == LUGRE_EINVAL && !cli->server_key != !cli->key ? CLI_EXIT_USAGE
                                                                        : CLI_EXIT_FAIL;
        }
        lugre_client_keys_apply(&cli->keys, &o);
    } else if (cli->server_key || cli->key) {
        fprintf(stderr,
                "lugre %s: --server-key and --key need --server (the embedded server "
                "has no CURVE)\n",
                cmd);
        return CLI_EXIT_USAGE;
    }
    int rc = lugre_client_new(&cli->client, ep, &o);
    if (rc != LUGRE_OK) {
        const char *env = getenv("LUGRE_SERVER");
        fprintf(stderr, "lugre %s: %s '%s': %s\n", cmd,
                env && cli->server && strcmp(env, cli->server) == 0 ? "LUGRE_SERVER" : "--server",
                ep,
                rc == LUGRE_EINVAL ? "not a ZeroMQ endpoint (e.g. tcp://127.0.0.1:5555)"
                                   : lugre_strerror(rc));
        return rc == LUGRE_EINVAL ? CLI_EXIT_USAGE : CLI_EXIT_FAIL;
    }
    rc = lugre_client_hello(cli->client, &cli->hello);
    if (rc == LUGRE_ETIMEOUT && cli->server) {
        fprintf(stderr, "lugre %s: no reply from %s: is lugred running there%s?\n", cmd, ep,
                cli->server_key || cli->key || getenv("LUGRE_SERVER_KEY")
                    ? " (and does it accept this client's key)"
                    : "");
        return CLI_EXIT_FAIL;
    }
    if (rc != LUGRE_OK)
        return cli_fail(cli, cmd, "hello", rc);
    return CLI_EXIT_OK;
}

/* Connects after a parse that said go on (rc < 0), naming the command as its messages always
 * have: spec->name without "lugre ". */
static int s_begin(lugri_cli *cli, const opt_spec *spec, int rc)
{
    static const char prefix[] = "lugre ";
    const char *cmd = spec->prog;
    if (strncmp(cmd, prefix, sizeof prefix - 1) == 0)
        cmd += sizeof prefix - 1;
    if (rc < 0 && (rc = cli_connect(cli, cmd)) == CLI_EXIT_OK)
        rc = -1;
    return rc;
}

int cli_begin(lugri_cli *cli, const opt_spec *spec, opt_row *opts, int argc, char **argv)
{
    char *pos[CLI_MAXPOS];
    int npos;
    return s_begin(cli, spec, cli_parse_cmd(spec, opts, argc, argv, pos, &npos));
}

int cli_begin_session(lugri_cli *cli, const opt_spec *spec, opt_row *opts, int argc, char **argv,
                      uint32_t *id)
{
    return s_begin(cli, spec, cli_parse_session_cmd(spec, opts, argc, argv, id));
}

/* Replaces a wildcard host ("*", "0.0.0.0", "[::]") in ep by the host of the request
 * endpoint. */
static void s_fix_host(char *out, size_t len, const char *ep, const char *rpc)
{
    const char *host = strstr(ep, "://");
    const char *rhost = strstr(rpc, "://");
    if (!host || !rhost) {
        snprintf(out, len, "%s", ep);
        return;
    }
    host += 3;
    const char *port = strrchr(host, ':');
    size_t hlen = port ? (size_t)(port - host) : strlen(host);
    int wild = (hlen == 1 && host[0] == '*') || (hlen == 7 && !strncmp(host, "0.0.0.0", 7)) ||
               (hlen == 4 && !strncmp(host, "[::]", 4));
    if (!wild || !port) {
        snprintf(out, len, "%s", ep);
        return;
    }
    rhost += 3;
    const char *rport = strrchr(rhost, ':');
    size_t rlen = rport ? (size_t)(rport - rhost) : strlen(rhost);
    snprintf(out, len, "%.*s%.*s%s", (int)(host - ep), ep, (int)rlen, rhost, port);
}

const char *cli_stream_endpoint(lugri_cli *cli)
{
    if (cli->stream)
        return cli->stream;
    if (!*cli->stream_ep && *cli->hello.stream_endpoint)
        s_fix_host(cli->stream_ep, sizeof cli->stream_ep, cli->hello.stream_endpoint,
                   cli->client ? lugre_client_endpoint(cli->client) : "");
    return *cli->stream_ep ? cli->stream_ep : NULL;
}

void cli_close(lugri_cli *cli)
{
    lugre_client_destroy(&cli->client);
    lugre_client_keys_clear(&cli->keys);
    cli_embed_stop(&cli->embed);
    if (cli->ctx) {
        zmq_ctx_term(cli->ctx);
        cli->ctx = NULL;
    }
}

/* The protocol's words in the server's messages, and the CLI's words for them. */
static const struct {
    const char *proto, *cli;
} s_words[] = {
    {"Run{stop}", "lugre run ID --stop"},
    {"stream.enabled or ring_capacity", "lugre create --stream or --ring"},
    {"stream.enabled", "lugre create --stream"},
    {"from_seq", "--from"},
};

/* The flag a user types for a request field (NULL: none worth naming). */
static const struct {
    const char *field, *flag;
} s_fields[] = {
    {"count", "--count"},
    {"expected_step", "--expect"},
    {"until", "--until"},
    {"preset", "--preset"},
    {"params", "--set"},
    {"label", "--label"},
    {"stream.decimation", "--decimation"},
    {"stream.batch_samples", "--batch"},
    {"ring_capacity", "--ring"},
    {"realtime_factor", "--realtime"},
    {"from_seq", "--from"},
    {"inputs", "--vp/--u"},
    {"state", "--state"},
    {"mode", "--realtime"},
    {"snapshot", "FILE"},
}; /* the solver's fields: opt_solver_flag(), from the rows */

/* The flag a user types for a request field, into out: 0, or -1 for none worth naming. */
static int s_field_flag(const char *field, char *out, size_t len)
{
    if (opt_solver_flag(field, out, len) == 0)
        return 0;
    for (size_t i = 0; i < sizeof s_fields / sizeof s_fields[0]; i++) {
        size_t n = strlen(s_fields[i].field);
        if (strncmp(field, s_fields[i].field, n) == 0 && (field[n] == '\0' || field[n] == '.')) {
            snprintf(out, len, "%s", s_fields[i].flag);
            return 0;
        }
    }
    return -1;
}

/* A request name the server puts first ("destroy: "), compared with spaces for '_'. */
static size_t s_prefix(const char *msg, const char *what, const char *cmd)
{
    const char *colon = strstr(msg, ": ");
    if (!colon || colon - msg > 24)
        return 0;
    size_t n = (size_t)(colon - msg);
    char word[32];
    for (size_t i = 0; i < n; i++)
        word[i] = msg[i] == '_' ? ' ' : msg[i];
    word[n] = '\0';
    return strcmp(word, what) == 0 || strcmp(word, cmd) == 0 ? n + 2 : 0;
}

/* msg with the protocol's words replaced by the CLI's. */
static void s_cli_words(char *out, size_t len, const char *msg)
{
    size_t o = 0;
    while (*msg && o + 1 < len) {
        size_t k = 0;
        for (; k < sizeof s_words / sizeof s_words[0]; k++)
            if (strncmp(msg, s_words[k].proto, strlen(s_words[k].proto)) == 0)
                break;
        if (k < sizeof s_words / sizeof s_words[0]) {
            o += (size_t)snprintf(out + o, len - o, "%s", s_words[k].cli);
            msg += strlen(s_words[k].proto);
        } else {
            out[o++] = *msg++;
        }
    }
    out[o < len ? o : len - 1] = '\0';
}

int cli_fail(lugri_cli *cli, const char *cmd, const char *what, int rc)
{
    const lugre_client_error *e = cli->client ? lugre_client_last_error(cli->client) : NULL;
    int from_server = e && e->code == rc && *e->message;
    const char *msg = from_server ? e->message : lugre_strerror(rc);
    msg += s_prefix(msg, what, cmd);
    char text[768];
    s_cli_words(text, sizeof text, msg);
    if (strcmp(what, cmd) == 0)
        fprintf(stderr, "lugre %s: %s", cmd, text);
    else
        fprintf(stderr, "lugre %s: %s: %s", cmd, what, text);
    char flag[160];
    if (from_server && *e->field && s_field_flag(e->field, flag, sizeof flag) == 0)
        fprintf(stderr, " (%s)", flag);
    fputc('\n', stderr);
    return CLI_EXIT_FAIL;
}
