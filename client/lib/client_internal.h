/* client_internal.h: what the files of the client library share and nobody else sees. */
#ifndef LUGRI_CLIENT_INTERNAL_H
#define LUGRI_CLIENT_INTERNAL_H

#include <stdint.h>

#include "lugre/client.h"
#include "lugre/v1/lugre.pb-c.h"
#include "wire.h"

/* link.c: the state of a socket's connection to the daemon, from a socket monitor. */
#define LUGRI_HEARTBEAT_IVL_MS     500  /* ZMTP PING on the connection */
#define LUGRI_HEARTBEAT_TIMEOUT_MS 1500 /* no traffic for this long: the connection is dead */
#define LUGRI_HEARTBEAT_TTL_MS     6000 /* the daemon drops a client silent for this long */
typedef struct lugri_link {
    void *mon;             /* PAIR reading the monitor's events; NULL when detached */
    int up, ever_up;       /* a ZMTP handshake succeeded (and no disconnection since) */
    int64_t down_since_ms; /* when it went down (monotonic), while !up && ever_up */
    int handshake_error;   /* the last failed handshake: a ZMQ_PROTOCOL_ERROR_*, -1 auth */
    int handshake_closed;  /* handshakes the peer cut short (no detail) since the last success */
} lugri_link;
int64_t lugri_now_ms(void);
/* Sets the heartbeat options on sock (before it connects); 0 or -1. */
int lugri_link_heartbeats(void *sock);
/* Starts monitoring sock (before it connects); 0 or -1. */
int lugri_link_attach(lugri_link *l, void *ctx, void *sock);
void lugri_link_detach(lugri_link *l, void *sock);
/* Reads the events waiting. */
void lugri_link_drain(lugri_link *l);
/* After draining: how long the connection has been down, 0 when it is up or was never up. */
int64_t lugri_link_down_ms(lugri_link *l);
/* The monitor's socket, to poll beside the one it watches (NULL when detached). */
void *lugri_link_socket(const lugri_link *l);

/* client.c */
int lugri_client_reopen(lugre_client *c);
/* Records a local failure (printf-style message) and returns code. */
int lugri_client_fail(lugre_client *c, int code, const char *field, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
void lugri_client_set_limits(lugre_client *c, const lugre_limits *l);
void *lugri_client_zmq_ctx(const lugre_client *c);
const char *lugri_client_name(const lugre_client *c);
/* The CURVE keys of c (Z85, owned by c): 1 when it has them, else 0 and NULLs. */
int lugri_client_curve_keys(const lugre_client *c, const char **server_key, const char **public_key,
                            const char **secret_key);

/* The conversions between the wire's messages and the structs of sim.h and client.h are the
 * wire library's (proto/wire/wire.h), shared with the daemon. */

#endif
