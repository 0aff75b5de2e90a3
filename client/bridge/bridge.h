/* bridge.h: the bridge library (lugre_bridge), the interface `lugre bridge` and any other
 * front end use: a client of lugred that serves its sessions to viewers: the Foxglove
 * WebSocket protocol and the web page on one HTTP port, and a PUB for PlotJuggler. A page or
 * viewer that subscribes to a session gets its recent trace first, read from lugred's ring,
 * then the live samples, with no gap or double between them. How it is built inside:
 * bridge_internal.h. */
#ifndef LUGRI_BRIDGE_H
#define LUGRI_BRIDGE_H

#include <stddef.h>
#include <stdint.h>

#include "lugre/client.h"

typedef struct bridge_opts {
    const char *listen;   /* host:port of the WebSocket + HTTP server */
    const char *zmq_view; /* PUB endpoint, NULL: none */
    const char *web_root; /* the built page, NULL: bridge_default_web_root() */
    const char *tls_cert, *tls_key;
    int insecure;       /* allow a non-loopback --listen / --zmq-view without TLS */
    double max_rate;    /* samples per simulated second per channel, 0: all */
    double list_every;  /* seconds between Lists */
    uint64_t backfill;  /* ring samples sent to a new subscription first, 0: none */
    const char *stream; /* lugred's stream endpoint */
    const char *server; /* lugred's request endpoint (for serverInfo) */
} bridge_opts;

/* The defaults of the options (`lugre bridge --help` states them). */
#define BRIDGE_DEFAULT_LISTEN     "127.0.0.1:8765"
#define BRIDGE_DEFAULT_MAX_RATE   1000
#define BRIDGE_DEFAULT_LIST_EVERY 0.5
#define BRIDGE_DEFAULT_BACKFILL   10000 /* 10 s of a 1 kHz session: the page's window */
#define BRIDGE_MAX_BACKFILL       50000 /* what a connection queues at most */

void bridge_opts_init(bridge_opts *o);
/* 0 when o can be served, else -1 with what is wrong in err: --listen not HOST:PORT, a TLS
 * half, a non-loopback --listen without TLS or --zmq-view without --insecure. */
int bridge_opts_check(const bridge_opts *o, char *err, size_t errlen);
/* The page next to the program, <bin>/../share/lugre/web (the build tree and the installed
 * tree alike), else the compiled-in install location; in buf when it is the former. */
const char *bridge_default_web_root(char *buf, size_t len);

/* Serves until SIGINT/SIGTERM (c has said Hello; it is used by the bridge's lugred thread
 * only from then on); the summary on stderr. 0 on a clean end. */
int bridge_run(lugre_client *c, void *zmq_ctx, const bridge_opts *o);

#endif
