/* conn_counts.h: what the socket monitors saw on the listening sockets (handshake_log.c), for
 * Stats (StatsReply connections_accepted, fd_limit_reached, handshake_failures...). */
#ifndef LUGRI_SERVER_CONN_COUNTS_H
#define LUGRI_SERVER_CONN_COUNTS_H

#include <stdint.h>

typedef struct lugri_conn_counts {
    uint64_t accepted;           /* connections accepted (ZMQ_EVENT_ACCEPTED), tcp and ipc */
    uint64_t fd_limit_reached;   /* seconds (checked once a second) with fewer than
                                    HANDSHAKE_FD_MARGIN descriptors left: accept() fails */
    uint64_t handshake_failures; /* ZMTP/CURVE greetings not finished (HANDSHAKE_FAILED_*) */
    uint64_t disconnected;       /* connections closed (ZMQ_EVENT_DISCONNECTED) */
    /* of accepted and disconnected, the PUB socket's: its open connections, which the
     * stream's budget charge follows (stream_admit.c) */
    uint64_t pub_accepted, pub_disconnected;
} lugri_conn_counts;

#endif
