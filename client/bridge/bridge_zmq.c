/* bridge_zmq.c: --zmq-view: a PUB socket shaped for PlotJuggler's ZMQ subscriber: frame 1
 * the topic, frame 2 a serialized lugre.v1.Sample, no third (timestamp) frame, since
 * PlotJuggler takes the message's own `timestamp` field. NULL security: PlotJuggler has no
 * CURVE, so the endpoint is loopback or ipc:// unless --insecure. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <zmq.h>

#include "bridge_internal.h"

struct bridge_zmq {
    void *pub;
    uint64_t sent;
    char endpoint[256]; /* as bound: "tcp://127.0.0.1:*" becomes the port the kernel chose */
};

bridge_zmq *bridge_zmq_new(void *ctx, const char *endpoint, char *err, size_t errlen)
{
    bridge_zmq *z = calloc(1, sizeof *z);
    if (!z) {
        snprintf(err, errlen, "out of memory");
        return NULL;
    }
    z->pub = zmq_socket(ctx, ZMQ_PUB);
    int hwm = 100000, linger = 0;
    if (!z->pub || zmq_setsockopt(z->pub, ZMQ_SNDHWM, &hwm, sizeof hwm) != 0 ||
        zmq_setsockopt(z->pub, ZMQ_LINGER, &linger, sizeof linger) != 0 ||
        zmq_bind(z->pub, endpoint) != 0) {
        snprintf(err, errlen, "--zmq-view %s: %s", endpoint, zmq_strerror(zmq_errno()));
        if (z->pub)
            zmq_close(z->pub);
        free(z);
        return NULL;
    }
    size_t n = sizeof z->endpoint;
    if (zmq_getsockopt(z->pub, ZMQ_LAST_ENDPOINT, z->endpoint, &n) != 0)
        snprintf(z->endpoint, sizeof z->endpoint, "%s", endpoint);
    return z;
}

const char *bridge_zmq_endpoint(const bridge_zmq *self)
{
    return self->endpoint;
}

void bridge_zmq_send(bridge_zmq *self, const char *topic, const void *p, size_t len)
{
    if (zmq_send(self->pub, topic, strlen(topic), ZMQ_SNDMORE | ZMQ_DONTWAIT) < 0)
        return;
    if (zmq_send(self->pub, p, len, ZMQ_DONTWAIT) >= 0)
        self->sent++;
}

uint64_t bridge_zmq_sent(const bridge_zmq *self)
{
    return self->sent;
}

void bridge_zmq_destroy(bridge_zmq **self_p)
{
    if (!self_p || !*self_p)
        return;
    zmq_close((*self_p)->pub);
    free(*self_p);
    *self_p = NULL;
}
