/* fake_peer.c: see fake_peer.h. */
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include <zmq.h>

#include "fake_peer.h"

struct fake_peer {
    void *sock;
    pthread_t thread;
    atomic_int stop;
    fake_handler h;
    void *arg;
};

static void s_serve_one(fake_peer *p)
{
    zmq_msg_t id, empty, body;
    zmq_msg_init(&id);
    zmq_msg_init(&empty);
    zmq_msg_init(&body);
    if (zmq_msg_recv(&id, p->sock, ZMQ_DONTWAIT) < 0)
        goto out;
    if (!zmq_msg_more(&id) || zmq_msg_recv(&empty, p->sock, 0) < 0 || !zmq_msg_more(&empty) ||
        zmq_msg_recv(&body, p->sock, 0) < 0)
        goto out;
    Lugre__V1__Request *req =
        lugre__v1__request__unpack(NULL, zmq_msg_size(&body), zmq_msg_data(&body));
    if (!req)
        goto out;
    Lugre__V1__Reply rep = LUGRE__V1__REPLY__INIT;
    fake_raw raw = {NULL, 0};
    rep.request_id = req->request_id;
    fake_action a = p->h(p->arg, req, &rep, &raw);
    lugre__v1__request__free_unpacked(req, NULL);
    if (a == FAKE_DROP)
        goto out;
    uint8_t *buf = NULL;
    size_t len = 0;
    if (a == FAKE_RAW) {
        len = raw.len;
    } else {
        len = lugre__v1__reply__get_packed_size(&rep);
        buf = malloc(len ? len : 1);
        if (!buf)
            goto out;
        lugre__v1__reply__pack(&rep, buf);
    }
    zmq_send(p->sock, zmq_msg_data(&id), zmq_msg_size(&id), ZMQ_SNDMORE);
    zmq_send(p->sock, "", 0, ZMQ_SNDMORE);
    zmq_send(p->sock, a == FAKE_RAW ? raw.data : buf, len, 0);
    free(buf);
out:
    zmq_msg_close(&id);
    zmq_msg_close(&empty);
    zmq_msg_close(&body);
}

static void *s_run(void *arg)
{
    fake_peer *p = arg;
    while (!atomic_load(&p->stop)) {
        zmq_pollitem_t item = {.socket = p->sock, .events = ZMQ_POLLIN};
        if (zmq_poll(&item, 1, 10) > 0)
            s_serve_one(p);
    }
    return NULL;
}

int fake_peer_start(fake_peer **out, void *ctx, const char *endpoint, fake_handler h, void *arg)
{
    *out = NULL;
    fake_peer *p = calloc(1, sizeof *p);
    if (!p)
        return -1;
    p->h = h;
    p->arg = arg;
    atomic_init(&p->stop, 0);
    p->sock = zmq_socket(ctx, ZMQ_ROUTER);
    int linger = 0;
    if (!p->sock || zmq_setsockopt(p->sock, ZMQ_LINGER, &linger, sizeof linger) != 0 ||
        zmq_bind(p->sock, endpoint) != 0) {
        if (p->sock)
            zmq_close(p->sock);
        free(p);
        return -1;
    }
    if (pthread_create(&p->thread, NULL, s_run, p) != 0) {
        zmq_close(p->sock);
        free(p);
        return -1;
    }
    *out = p;
    return 0;
}

void fake_peer_stop(fake_peer **pp)
{
    if (!pp || !*pp)
        return;
    fake_peer *p = *pp;
    atomic_store(&p->stop, 1);
    pthread_join(p->thread, NULL);
    zmq_close(p->sock);
    free(p);
    *pp = NULL;
}
