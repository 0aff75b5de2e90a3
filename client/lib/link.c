/* link.c: is the daemon at the other end of a socket still there? A socket monitor reports
 * the ZMTP handshakes and disconnections of the socket's connection; libzmq's heartbeats
 * (ZMQ_HEARTBEAT_IVL/TIMEOUT, answered by the daemon's I/O thread even while it is busy
 * stepping) turn a daemon that is frozen or cut off into a disconnection, and a killed one
 * closes its TCP connection at once. inproc:// reports nothing: such a link is never "up"
 * and so never judged. */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include <zmq.h>

#include "client_internal.h"

int64_t lugri_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

int lugri_link_heartbeats(void *sock)
{
    int ivl = LUGRI_HEARTBEAT_IVL_MS, timeout = LUGRI_HEARTBEAT_TIMEOUT_MS,
        ttl = LUGRI_HEARTBEAT_TTL_MS;
    return zmq_setsockopt(sock, ZMQ_HEARTBEAT_IVL, &ivl, sizeof ivl) == 0 &&
                   zmq_setsockopt(sock, ZMQ_HEARTBEAT_TIMEOUT, &timeout, sizeof timeout) == 0 &&
                   zmq_setsockopt(sock, ZMQ_HEARTBEAT_TTL, &ttl, sizeof ttl) == 0
               ? 0
               : -1;
}

int lugri_link_attach(lugri_link *l, void *ctx, void *sock)
{
    static const int events = ZMQ_EVENT_HANDSHAKE_SUCCEEDED | ZMQ_EVENT_DISCONNECTED |
                              ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL |
                              ZMQ_EVENT_HANDSHAKE_FAILED_AUTH |
                              ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL;
    /* a name no other monitor of the process has had: an old one may still be bound while
     * its socket is reaped, and a new link can sit at a freed link's address */
    static unsigned s_serial;
    char ep[64];
    snprintf(ep, sizeof ep, "inproc://lugre-link-%u",
             __atomic_add_fetch(&s_serial, 1u, __ATOMIC_RELAXED));
    if (zmq_socket_monitor(sock, ep, events) != 0)
        return -1;
    void *mon = zmq_socket(ctx, ZMQ_PAIR);
    int linger = 0;
    if (!mon || zmq_setsockopt(mon, ZMQ_LINGER, &linger, sizeof linger) != 0 ||
        zmq_connect(mon, ep) != 0) {
        if (mon)
            zmq_close(mon);
        zmq_socket_monitor(sock, NULL, 0);
        return -1;
    }
    l->mon = mon;
    /* A new socket has no connection yet: from a link that was up, the clock of its absence
     * starts now (a daemon that is there answers the new connection within milliseconds). */
    if (l->up) {
        l->up = 0;
        l->down_since_ms = lugri_now_ms();
    }
    return 0;
}

void lugri_link_detach(lugri_link *l, void *sock)
{
    if (!l->mon)
        return;
    zmq_socket_monitor(sock, NULL, 0);
    zmq_close(l->mon);
    l->mon = NULL;
}

/* One event: two frames, (uint16 event, uint32 value) and the endpoint. 1 read, 0 none. */
static int s_event(lugri_link *l)
{
    zmq_msg_t a, b;
    zmq_msg_init(&a);
    if (zmq_msg_recv(&a, l->mon, ZMQ_DONTWAIT) < 0) {
        zmq_msg_close(&a);
        return 0;
    }
    uint16_t ev = 0;
    uint32_t value = 0;
    if (zmq_msg_size(&a) >= 6) {
        memcpy(&ev, zmq_msg_data(&a), 2);
        memcpy(&value, (const char *)zmq_msg_data(&a) + 2, 4);
    }
    int more = zmq_msg_more(&a);
    zmq_msg_close(&a);
    if (more) {
        zmq_msg_init(&b);
        zmq_msg_recv(&b, l->mon, 0);
        zmq_msg_close(&b);
    }
    if (ev == ZMQ_EVENT_HANDSHAKE_SUCCEEDED) {
        l->up = l->ever_up = 1;
        l->handshake_error = l->handshake_closed = 0;
    } else if (ev == ZMQ_EVENT_DISCONNECTED) {
        if (l->up)
            l->down_since_ms = lugri_now_ms();
        l->up = 0;
    } else if (ev == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL || ev == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH) {
        l->handshake_error = ev == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH ? -1 : (int)value;
    } else if (ev == ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL) {
        /* a daemon that refuses the mechanism can close before its greeting is read (the
         * client's next bytes turn its close into a reset): counted, judged at the timeout */
        l->handshake_closed++;
    }
    return 1;
}

void lugri_link_drain(lugri_link *l)
{
    while (l->mon && s_event(l))
        ;
}

int64_t lugri_link_down_ms(lugri_link *l)
{
    lugri_link_drain(l);
    if (l->up || !l->ever_up)
        return 0;
    int64_t d = lugri_now_ms() - l->down_since_ms;
    return d > 0 ? d : 1;
}

void *lugri_link_socket(const lugri_link *l)
{
    return l->mon;
}
