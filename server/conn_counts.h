/* conn_counts.h: what the socket monitors saw on the listening sockets (handshake_log.c), for
 * Stats (StatsReply accept_failures, handshake_failures, connections_open...). */
#ifndef LUGRI_SERVER_CONN_COUNTS_H
#define LUGRI_SERVER_CONN_COUNTS_H

#include <stdint.h>

typedef struct lugri_conn_counts {
    uint64_t accepted;           /* connections accepted (ZMQ_EVENT_ACCEPTED), tcp and ipc */
    uint64_t accept_failures;    /* accept() refused (ZMQ_EVENT_ACCEPT_FAILED: EMFILE...) */
    uint64_t handshake_failures; /* ZMTP/CURVE greetings not finished (HANDSHAKE_FAILED_*) */
    uint64_t disconnected;       /* connections closed (ZMQ_EVENT_DISCONNECTED) */
} lugri_conn_counts;

#endif
