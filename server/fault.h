/* fault.h: test-only fault injection on the reply path: drop a fraction of replies (client
 * retries), hold every reply back a while (slow networks). Not part of the embeddable API
 * (include/lugre/server.h): lugred turns it on from its TEST ONLY options (--fault-*), a test
 * that embeds the server through the one hook lugri_server_set_faults(). Without it the
 * server sends every reply at once and this module is never called. */
#ifndef LUGRI_SERVER_FAULT_H
#define LUGRI_SERVER_FAULT_H

#include <stddef.h>
#include <stdint.h>

#include "log.h"

typedef struct lugri_fault_config {
    double drop_replies;  /* fraction of replies never sent, 0..1 */
    uint32_t delay_ms;    /* every reply held this long ... */
    uint32_t delay_after; /* ... except the first delay_after replies (a fast Hello) */
    uint32_t seed;        /* of the drop draw */
} lugri_fault_config;

/* 1 when c asks for any fault. */
int lugri_fault_active(const lugri_fault_config *c);

typedef struct lugri_fault lugri_fault;

/* NULL config or no fault asked for: *out NULL, LUGRE_OK (the server then never calls it). */
int lugri_fault_new(lugri_fault **out, const lugri_fault_config *c, const lugri_log *log);
/* Frees held replies unsent. Accepts NULL. */
void lugri_fault_destroy(lugri_fault **fp);

/* How a reply goes out when its time comes: the ROUTER envelope and the bytes (taken). */
typedef void (*lugri_fault_send_fn)(void *ud, const void *id, size_t id_len, int delim,
                                    uint8_t *data, size_t len);

/* Takes a reply: drops it (freed), holds it back, or hands it to send at once. */
void lugri_fault_reply(lugri_fault *f, const void *id, size_t id_len, int delim, uint8_t *data,
                       size_t len, lugri_fault_send_fn send, void *ud);
/* Sends the held replies that are due (all when `all`); returns the ms until the next one is
 * due, or max_wait_ms when none is held. */
int lugri_fault_flush(lugri_fault *f, int all, int max_wait_ms, lugri_fault_send_fn send, void *ud);

/* The hook (server.c): faults on the reply path of a server that is not running yet. Replaces
 * what was set before; c NULL or without faults turns them off. */
struct lugre_server;
int lugri_server_set_faults(struct lugre_server *s, const lugri_fault_config *c);

#endif
