/* bridge_hub.c: the handoff from the lugred thread to the WebSocket thread: a ring of events
 * under a mutex. The producer never waits: a full ring drops (and counts) the event. */
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "bridge_internal.h"

struct bridge_hub {
    pthread_mutex_t mu;
    hub_event *ring;
    size_t cap, head, n;
    uint64_t dropped;
    void (*wake)(void *);
    void *wake_arg;
};

bridge_hub *bridge_hub_new(size_t cap)
{
    bridge_hub *h = calloc(1, sizeof *h);
    if (!h)
        return NULL;
    h->ring = malloc(cap * sizeof *h->ring);
    if (!h->ring || pthread_mutex_init(&h->mu, NULL) != 0) {
        free(h->ring);
        free(h);
        return NULL;
    }
    h->cap = cap;
    return h;
}

void bridge_hub_set_wake(bridge_hub *self, void (*wake)(void *), void *arg)
{
    pthread_mutex_lock(&self->mu);
    self->wake = wake;
    self->wake_arg = arg;
    pthread_mutex_unlock(&self->mu);
}

void bridge_hub_destroy(bridge_hub **self_p)
{
    if (!self_p || !*self_p)
        return;
    pthread_mutex_destroy(&(*self_p)->mu);
    free((*self_p)->ring);
    free(*self_p);
    *self_p = NULL;
}

int bridge_hub_push(bridge_hub *self, const hub_event *e)
{
    pthread_mutex_lock(&self->mu);
    int rc = 0;
    if (self->n == self->cap) {
        self->dropped++;
        rc = -1;
    } else {
        hub_event *d = &self->ring[(self->head + self->n) % self->cap];
        size_t len = e->len <= HUB_DATA_MAX ? e->len : HUB_DATA_MAX;
        memcpy(d, e, offsetof(hub_event, data));
        d->len = (uint16_t)len;
        memcpy(d->data, e->data, len);
        self->n++;
    }
    pthread_mutex_unlock(&self->mu);
    return rc;
}

void bridge_hub_wake(bridge_hub *self)
{
    pthread_mutex_lock(&self->mu);
    void (*wake)(void *) = self->wake;
    void *arg = self->wake_arg;
    pthread_mutex_unlock(&self->mu);
    if (wake)
        wake(arg);
}

size_t bridge_hub_drain(bridge_hub *self, hub_event *out, size_t max)
{
    pthread_mutex_lock(&self->mu);
    size_t k = 0;
    while (k < max && self->n > 0) {
        out[k++] = self->ring[self->head];
        self->head = (self->head + 1) % self->cap;
        self->n--;
    }
    pthread_mutex_unlock(&self->mu);
    return k;
}

uint64_t bridge_hub_dropped(const bridge_hub *self)
{
    pthread_mutex_lock((pthread_mutex_t *)&self->mu);
    uint64_t d = self->dropped;
    pthread_mutex_unlock((pthread_mutex_t *)&self->mu);
    return d;
}

size_t bridge_hub_room(bridge_hub *self)
{
    pthread_mutex_lock(&self->mu);
    size_t room = self->cap - self->n;
    pthread_mutex_unlock(&self->mu);
    return room;
}
