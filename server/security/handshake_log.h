/* handshake_log.h: the listening sockets' monitor. It counts what happens to connections on
 * the ROUTER and the PUB socket (accepted, accept refused, greeting not finished, closed) for
 * Stats (conn_counts.h), and logs the failures:
 * - with CURVE, a WARN line for each handshake that libzmq refuses on its own, before (or
 *   without) asking the ZAP handler: a plaintext client (the mechanisms do not match), a
 *   client with the wrong server key (its HELLO does not open), a peer that drops the
 *   connection or never finishes the handshake (docs/security.md);
 * - without CURVE, failed greetings (a port scanner, a flood of silent connections, a peer
 *   that stopped half-way) through the log limiter: the first, then one line per
 *   HANDSHAKE_LOG_EVERY_MS with the count of those in between;
 * - the descriptor limit, reached (a flood has taken the descriptors: accept() fails with
 *   EMFILE), the same way: checked once a second (not libzmq's ACCEPT_FAILED events, which
 *   come as fast as its listener retries, some 200000 a second).
 *
 * It watches the sockets with zmq_socket_monitor() and reads the events from PAIR sockets that
 * the daemon's poll loop polls, in the same thread. The v1 events of Debian's libzmq 4.3 name
 * the bound endpoint, not the peer, so the lines cannot say who it was; the ZAP handler's line
 * names the address of a refused key.
 *
 * CURVE lines: at most HANDSHAKE_LINES_PER_S a second (ROUTER and PUB together); the rest are
 * counted and one summary line says how many were not logged. Every line carries the number
 * of refused handshakes so far. HANDSHAKE_FAILED_AUTH (the ZAP handler said no, and logged the
 * key) is counted and logged at DEBUG only, so a refused key is one WARN line, the ZAP
 * handler's. */
#ifndef LUGRI_SERVER_HANDSHAKE_LOG_H
#define LUGRI_SERVER_HANDSHAKE_LOG_H

#include <stddef.h>
#include <stdint.h>

#include <zmq.h>

#include "conn_counts.h"
#include "log.h"
#include "log_limit.h"

#define HANDSHAKE_LINES_PER_S 10 /* refusal lines a second at most; then a count */
#define HANDSHAKE_WATCH_MAX   2  /* sockets watched (the ROUTER and the PUB) */
#define HANDSHAKE_LOG_EVERY_MS                                                                     \
    10000                      /* without CURVE, and the descriptor limit: a line this often */
#define HANDSHAKE_FD_MARGIN 16 /* fewer descriptors left than this: the limit is reached */

typedef struct lugri_handshake_log lugri_handshake_log;

/* A watcher in ctx (the watched sockets' context); nothing watched yet. curve: the sockets are
 * CURVE servers. It counts into *counts, which must outlive it. */
int lugri_handshake_log_new(lugri_handshake_log **out, void *ctx, int curve,
                            lugri_conn_counts *counts, const lugri_log *log, char *err,
                            size_t errlen);
/* Starts watching sock, before it binds; name ("ROUTER", "PUB") says which socket in the lines.
 * At most HANDSHAKE_WATCH_MAX sockets. */
int lugri_handshake_log_watch(lugri_handshake_log *h, void *sock, const char *name, char *err,
                              size_t errlen);
/* Fills up to max poll items (ZMQ_POLLIN on the event sockets); returns how many. NULL: 0. */
int lugri_handshake_log_poll_items(const lugri_handshake_log *h, zmq_pollitem_t *items, int max);
/* Reads up to max waiting events per watched socket, counts them and logs the failures among
 * them; writes the summaries of what the limits held back. Every loop turn (cheap when nothing
 * waits). NULL: nothing. */
void lugri_handshake_log_handle(lugri_handshake_log *h, int max);
/* Stops the monitors and closes the event sockets, after logging what is still pending; while
 * the watched sockets are still open (before zmq_close on them). NULL allowed. */
void lugri_handshake_log_destroy(lugri_handshake_log **hp);

#endif
