/* cli_conn.c: the CLI's connection: a remote daemon (--server) or the embedded server over
 * inproc://, reached through the same client library either way. */
#include <stdio.h>
#include <string.h>

#include <zmq.h>

#include "cli.h"

#ifndef LUGRE_VERSION
#define LUGRE_VERSION "0"
#endif

int cli_connect(lugre_cli *cli, const char *cmd)
{
    if (cli->client)
        return CLI_EXIT_OK;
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
        fprintf(stderr, "lugre %s: --server '%s': %s\n", cmd, ep,
                rc == LUGRE_EINVAL ? "not a ZeroMQ endpoint (e.g. tcp://127.0.0.1:5555)"
                                   : lugre_strerror(rc));
        return rc == LUGRE_EINVAL ? CLI_EXIT_USAGE : CLI_EXIT_FAIL;
    }
    rc = lugre_client_hello(cli->client, &cli->hello);
    if (rc != LUGRE_OK)
        return cli_fail(cli, cmd, "hello", rc);
    return CLI_EXIT_OK;
}

/* Connects after a parse that said go on (rc < 0), naming the command as its messages always
 * have: spec->name without "lugre ". */
static int s_begin(lugre_cli *cli, const cli_spec *spec, int rc)
{
    static const char prefix[] = "lugre ";
    const char *cmd = spec->prog;
    if (strncmp(cmd, prefix, sizeof prefix - 1) == 0)
        cmd += sizeof prefix - 1;
    if (rc < 0 && (rc = cli_connect(cli, cmd)) == CLI_EXIT_OK)
        rc = -1;
    return rc;
}

int cli_begin(lugre_cli *cli, const cli_spec *spec, cli_opt *opts, int argc, char **argv)
{
    char *pos[CLI_MAXPOS];
    int npos;
    return s_begin(cli, spec, cli_parse_cmd(spec, opts, argc, argv, pos, &npos));
}

int cli_begin_session(lugre_cli *cli, const cli_spec *spec, cli_opt *opts, int argc, char **argv,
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

const char *cli_stream_endpoint(lugre_cli *cli)
{
    if (cli->stream)
        return cli->stream;
    if (!*cli->stream_ep && *cli->hello.stream_endpoint)
        s_fix_host(cli->stream_ep, sizeof cli->stream_ep, cli->hello.stream_endpoint,
                   cli->client ? lugre_client_endpoint(cli->client) : "");
    return *cli->stream_ep ? cli->stream_ep : NULL;
}

void cli_close(lugre_cli *cli)
{
    lugre_client_destroy(&cli->client);
    lugre_client_keys_clear(&cli->keys);
    cli_embed_stop(&cli->embed);
    if (cli->ctx) {
        zmq_ctx_term(cli->ctx);
        cli->ctx = NULL;
    }
}

int cli_fail(lugre_cli *cli, const char *cmd, const char *what, int rc)
{
    const lugre_client_error *e = cli->client ? lugre_client_last_error(cli->client) : NULL;
    const char *msg = e && e->code == rc && *e->message ? e->message : lugre_strerror(rc);
    fprintf(stderr, "lugre %s: %s: %s", cmd, what, msg);
    if (e && e->code == rc && *e->field)
        fprintf(stderr, " (field %s)", e->field);
    fputc('\n', stderr);
    return CLI_EXIT_FAIL;
}
