/* fake_peer.h: a fake lugred for the client tests: a ROUTER socket served by a thread that
 * hands every decoded Request to a handler, which fills the Reply, drops it, or sends raw
 * bytes instead. */
#ifndef LUGRI_TEST_FAKE_PEER_H
#define LUGRI_TEST_FAKE_PEER_H

#include <stddef.h>

#include "lugre/v1/lugre.pb-c.h"

typedef enum fake_action {
    FAKE_REPLY = 0, /* send *rep (request_id already set to the request's) */
    FAKE_DROP = 1,  /* send nothing */
    FAKE_RAW = 2    /* send raw->data instead */
} fake_action;

typedef struct fake_raw {
    const void *data;
    size_t len;
} fake_raw;

/* Runs on the peer's thread; rep is initialised and its storage is the handler's until the
 * handler is called again. */
typedef fake_action (*fake_handler)(void *arg, const Lugre__V1__Request *req, Lugre__V1__Reply *rep,
                                    fake_raw *raw);

typedef struct fake_peer fake_peer;

int fake_peer_start(fake_peer **out, void *ctx, const char *endpoint, fake_handler h, void *arg);
/* Stops the thread and closes the socket. */
void fake_peer_stop(fake_peer **pp);

/* A fake TraceBatch's eight columns (t, x, v, z, l, friction, vp, u) on rows 0 to 7 of cols
 * (a double cols[8][N]), n samples each. */
#define FAKE_BATCH_COLUMNS(tb, cols, n)                                                            \
    do {                                                                                           \
        (tb)->n_t = (tb)->n_x = (tb)->n_v = (tb)->n_z = (tb)->n_l = (n);                           \
        (tb)->n_friction = (tb)->n_vp = (tb)->n_u = (n);                                           \
        (tb)->t = (cols)[0], (tb)->x = (cols)[1], (tb)->v = (cols)[2], (tb)->z = (cols)[3];        \
        (tb)->l = (cols)[4], (tb)->friction = (cols)[5], (tb)->vp = (cols)[6];                     \
        (tb)->u = (cols)[7];                                                                       \
    } while (0)

#endif
