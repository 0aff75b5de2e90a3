/* bridge_addr.c: what --listen and --zmq-view name, and whether it is loopback (the bridge's
 * streams are readable by anyone who reaches them, so by default only this machine may). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include <arpa/inet.h>

#include "bridge_internal.h"

int bridge_parse_listen(const char *s, char *host, size_t hostlen, int *port)
{
    const char *colon;
    size_t hl;
    if (s[0] == '[') {
        const char *close = strchr(s, ']');
        if (!close || close[1] != ':')
            return -1;
        hl = (size_t)(close - s - 1);
        memcpy(host, s + 1, hl < hostlen ? hl : 0);
        colon = close + 1;
        s++;
    } else {
        colon = strrchr(s, ':');
        if (!colon || strchr(s, ':') != colon)
            return -1;
        hl = (size_t)(colon - s);
    }
    if (hl == 0 || hl >= hostlen)
        return -1;
    memcpy(host, s, hl);
    host[hl] = '\0';
    char *end;
    long p = strtol(colon + 1, &end, 10);
    if (colon[1] == '\0' || *end || p < 0 || p > 65535)
        return -1;
    *port = (int)p;
    return 0;
}

int bridge_host_is_loopback(const char *host)
{
    if (strcasecmp(host, "localhost") == 0)
        return 1;
    unsigned char a[16];
    if (inet_pton(AF_INET, host, a) == 1)
        return a[0] == 127;
    if (inet_pton(AF_INET6, host, a) == 1) {
        static const unsigned char one[16] = {[15] = 1};
        return memcmp(a, one, 16) == 0;
    }
    return 0;
}

int bridge_zmq_is_local(const char *ep)
{
    if (strncmp(ep, "ipc://", 6) == 0)
        return 1;
    if (strncmp(ep, "tcp://", 6) != 0)
        return 0;
    /* only the host counts: the port may be a number or ZeroMQ's wildcard '*' */
    const char *h = ep + 6, *colon = strrchr(h, ':');
    if (!colon || colon == h)
        return 0;
    size_t n = (size_t)(colon - h);
    if (h[0] == '[' && h[n - 1] == ']') /* [::1] */
        h++, n -= 2;
    char host[256];
    if (n == 0 || n >= sizeof host)
        return 0;
    memcpy(host, h, n);
    host[n] = '\0';
    return bridge_host_is_loopback(host);
}
