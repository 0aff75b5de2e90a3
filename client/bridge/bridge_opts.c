/* bridge_opts.c: the options' defaults, the rules a front end checks before bridge_run() (the
 * loopback rule: the bridge's streams are readable by anyone who reaches them), and where the
 * page is. */
#include <limits.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "bridge_internal.h"

#ifndef LUGRE_WEB_ROOT
#define LUGRE_WEB_ROOT "/usr/local/share/lugre/web"
#endif

void bridge_opts_init(bridge_opts *o)
{
    memset(o, 0, sizeof *o);
    o->listen = BRIDGE_DEFAULT_LISTEN;
    o->max_rate = BRIDGE_DEFAULT_MAX_RATE;
    o->list_every = BRIDGE_DEFAULT_LIST_EVERY;
    o->backfill = BRIDGE_DEFAULT_BACKFILL;
}

int bridge_opts_check(const bridge_opts *o, char *err, size_t errlen)
{
    char host[256];
    int port;
    if (!o->listen || bridge_parse_listen(o->listen, host, sizeof host, &port) != 0)
        snprintf(err, errlen, "--listen '%s': not HOST:PORT", o->listen ? o->listen : "");
    else if (!o->tls_cert != !o->tls_key)
        snprintf(err, errlen, "--tls-cert and --tls-key go together");
    else if (!bridge_host_is_loopback(host) && !o->tls_cert && !o->insecure)
        snprintf(err, errlen,
                 "--listen %s is not loopback: anyone who reaches it could read every session; "
                 "give --tls-cert/--tls-key, or --insecure",
                 o->listen);
    else if (o->backfill > BRIDGE_MAX_BACKFILL)
        snprintf(err, errlen, "--backfill %llu: at most %d", (unsigned long long)o->backfill,
                 BRIDGE_MAX_BACKFILL);
    else if (o->zmq_view && !bridge_zmq_is_local(o->zmq_view) && !o->insecure)
        snprintf(err, errlen,
                 "--zmq-view %s is not loopback or ipc://: the view has no security "
                 "(PlotJuggler speaks no CURVE); give --insecure to publish it anyway",
                 o->zmq_view);
    else
        return 0;
    return -1;
}

const char *bridge_default_web_root(char *buf, size_t len)
{
    char exe[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n > 0) {
        exe[n] = '\0';
        char *slash = strrchr(exe, '/');
        static const char rel[] = "/../share/lugre/web";
        size_t dir = slash ? (size_t)(slash - exe) : 0;
        if (slash && dir + sizeof rel + sizeof "/index.html" <= len) {
            memcpy(buf, exe, dir);
            memcpy(buf + dir, rel, sizeof rel);
            memcpy(buf + dir + sizeof rel - 1, "/index.html", sizeof "/index.html");
            int ok = access(buf, R_OK) == 0;
            buf[dir + sizeof rel - 1] = '\0';
            if (ok)
                return buf;
        }
    }
    return LUGRE_WEB_ROOT;
}
