/* cli_embed.c: the embedded server of the CLI: lugre_server on inproc:// endpoints of the
 * CLI's ZeroMQ context, served by lugre_server_run() in its own thread. */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>

#include "cli.h"
#include "lugre/server.h"

struct cli_embed {
    lugre_server *srv;
    pthread_t thread;
    int rc;
};

static void *s_serve(void *arg)
{
    cli_embed *e = arg;
    e->rc = lugre_server_run(e->srv);
    return NULL;
}

int cli_embed_start(cli_embed **out, void *ctx, char *rpc_ep, size_t rpc_len, char *pub_ep,
                    size_t pub_len, char *err, size_t errlen)
{
    *out = NULL;
    cli_embed *e = calloc(1, sizeof *e);
    if (!e)
        return LUGRE_ENOMEM;
    lugre_server_config cfg;
    lugre_server_config_default(&cfg);
    snprintf(cfg.rpc_endpoint, sizeof cfg.rpc_endpoint, "inproc://lugre-rpc");
    snprintf(cfg.pub_endpoint, sizeof cfg.pub_endpoint, "inproc://lugre-pub");
    cfg.log_level = LUGRE_LOG_WARN;
    int rc = lugre_server_new(&e->srv, &cfg, ctx, err, errlen);
    if (rc != LUGRE_OK) {
        free(e);
        return rc;
    }
    snprintf(rpc_ep, rpc_len, "%s", lugre_server_rpc_endpoint(e->srv));
    snprintf(pub_ep, pub_len, "%s", lugre_server_pub_endpoint(e->srv));
    if (pthread_create(&e->thread, NULL, s_serve, e) != 0) {
        snprintf(err, errlen, "cannot start the server thread");
        lugre_server_destroy(&e->srv);
        free(e);
        return LUGRE_EIO;
    }
    *out = e;
    return LUGRE_OK;
}

void cli_embed_stop(cli_embed **ep)
{
    if (!ep || !*ep)
        return;
    cli_embed *e = *ep;
    lugre_server_stop(e->srv);
    pthread_join(e->thread, NULL);
    lugre_server_destroy(&e->srv);
    free(e);
    *ep = NULL;
}
