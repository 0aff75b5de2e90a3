/* cli_embed_none.c: the embedded server of a build without lugre_server: there is none, and
 * --server is needed. */
#include <stdio.h>

#include "cli.h"

int cli_embed_start(cli_embed **out, void *ctx, char *rpc_ep, size_t rpc_len, char *pub_ep,
                    size_t pub_len, char *err, size_t errlen)
{
    (void)ctx;
    (void)rpc_ep;
    (void)rpc_len;
    (void)pub_ep;
    (void)pub_len;
    *out = NULL;
    snprintf(err, errlen, "this build has no embedded server; give --server EP");
    return LUGRE_EUNIMPL;
}

void cli_embed_stop(cli_embed **ep)
{
    if (ep)
        *ep = NULL;
}
