/* loop_embed.c: a controller's --embed: the daemon served in a thread of the controller
 * (lugre_server_thread, lugre/server.h) on inproc:// of the loop's ZeroMQ context, so that
 * requests and the stream go through no socket of the kernel; --pub and --rpc bind its
 * sockets on a second endpoint each, for monitors in other processes. In a build without the
 * server library the options are still listed, and --embed fails at start saying why. */
#include <stdio.h>
#include <stdlib.h>

#include "loop_internal.h"

#ifdef LUGRE_CTL_HAVE_SERVER
#include "lugre/server.h"

struct ctl_embed {
    lugre_server_thread *t;
};

int ctl_embed_start(ctl_embed **out, void *ctx, const char *pub, const char *rpc_extra,
                    const char **rpc, char *err, size_t errlen)
{
    *out = NULL;
    lugre_server_config cfg;
    lugre_server_config_default(&cfg);
    snprintf(cfg.rpc_endpoint, sizeof cfg.rpc_endpoint, "inproc://lugre-ctl-rpc");
    snprintf(cfg.pub_endpoint, sizeof cfg.pub_endpoint, "inproc://lugre-ctl-pub");
    if (pub && snprintf(cfg.pub_extra_endpoint, sizeof cfg.pub_extra_endpoint, "%s", pub) >=
                   (int)sizeof cfg.pub_extra_endpoint) {
        snprintf(err, errlen, "--pub %s: longer than %zu bytes", pub,
                 sizeof cfg.pub_extra_endpoint - 1);
        return LUGRE_EINVAL;
    }
    if (rpc_extra && snprintf(cfg.rpc_extra_endpoint, sizeof cfg.rpc_extra_endpoint, "%s",
                              rpc_extra) >= (int)sizeof cfg.rpc_extra_endpoint) {
        snprintf(err, errlen, "--rpc %s: longer than %zu bytes", rpc_extra,
                 sizeof cfg.rpc_extra_endpoint - 1);
        return LUGRE_EINVAL;
    }
    cfg.log_level = LUGRE_LOG_WARN;
    ctl_embed *e = calloc(1, sizeof *e);
    if (!e) {
        snprintf(err, errlen, "out of memory");
        return LUGRE_ENOMEM;
    }
    char why[512];
    int rc = lugre_server_thread_start(&e->t, &cfg, ctx, why, sizeof why);
    char ep[256] = "";
    if (rc == LUGRE_EPERM && sscanf(why, "refusing to bind %255s", ep) == 1)
        /* the server's reason names lugred's key options, which a controller does not have */
        snprintf(err, errlen,
                 "--embed: refusing to bind %s without CURVE, which the embedded server does "
                 "not have: bind a loopback address (tcp://127.0.0.1:PORT) or ipc://, or run "
                 "lugred with its keys (docs/security.md) and give --server EP",
                 ep);
    if (rc != LUGRE_OK) {
        if (!ep[0])
            snprintf(err, errlen, "--embed: the server did not start: %s", why);
        free(e);
        return rc;
    }
    *rpc = lugre_server_thread_rpc_endpoint(e->t);
    *out = e;
    return LUGRE_OK;
}

const char *ctl_embed_rpc_extra(const ctl_embed *e)
{
    return lugre_server_thread_rpc_extra_endpoint(e->t);
}

const char *ctl_embed_pub_extra(const ctl_embed *e)
{
    return lugre_server_thread_pub_extra_endpoint(e->t);
}

void ctl_embed_stop(ctl_embed **ep)
{
    if (!ep || !*ep)
        return;
    (void)lugre_server_thread_stop(&(*ep)->t);
    free(*ep);
    *ep = NULL;
}

#else

int ctl_embed_start(ctl_embed **out, void *ctx, const char *pub, const char *rpc_extra,
                    const char **rpc, char *err, size_t errlen)
{
    (void)ctx;
    (void)pub;
    (void)rpc_extra;
    (void)rpc;
    *out = NULL;
    snprintf(err, errlen, "--embed: this build has no server library; give --server EP");
    return LUGRE_EUNIMPL;
}

const char *ctl_embed_rpc_extra(const ctl_embed *e)
{
    (void)e;
    return "";
}

const char *ctl_embed_pub_extra(const ctl_embed *e)
{
    (void)e;
    return "";
}

void ctl_embed_stop(ctl_embed **ep)
{
    if (ep)
        *ep = NULL;
}

#endif
