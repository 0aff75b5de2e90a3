/* cli_embed.c: the embedded server of the CLI: lugre_server on inproc:// endpoints of the
 * CLI's ZeroMQ context, in a thread of its own (lugre_server_thread, lugre/server.h). */
#include <stdio.h>
#include <stdlib.h>

#include "cli.h"
#include "lugre/server.h"

struct cli_embed {
    lugre_server_thread *t;
};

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
    int rc = lugre_server_thread_start(&e->t, &cfg, ctx, err, errlen);
    if (rc != LUGRE_OK) {
        free(e);
        return rc;
    }
    snprintf(rpc_ep, rpc_len, "%s", lugre_server_thread_rpc_endpoint(e->t));
    snprintf(pub_ep, pub_len, "%s", lugre_server_thread_pub_endpoint(e->t));
    *out = e;
    return LUGRE_OK;
}

void cli_embed_stop(cli_embed **ep)
{
    if (!ep || !*ep)
        return;
    (void)lugre_server_thread_stop(&(*ep)->t);
    free(*ep);
    *ep = NULL;
}
