/* fuzz_common.h: what the fuzz targets (and the corpus generator) share: a live service
 * without sockets, with a few sessions in it, built the same way for every input so that a
 * finding replays from its input alone. */
#ifndef LUGRI_FUZZ_COMMON_H
#define LUGRI_FUZZ_COMMON_H

#include <stddef.h>
#include <stdint.h>

#include "service.h"

/* Limits small enough that one input stays fast (Step counts, rings, batches). */
void fuzz_config(lugre_server_config *c);
/* A fresh service (no state dir) holding the sessions below; aborts on failure. */
lugri_service *fuzz_service(void);
/* Sends one request (bytes) through lugri_dispatch and checks the reply decodes and names
 * the request's id; aborts on a broken invariant. */
void fuzz_dispatch(lugri_service *svc, const uint8_t *data, size_t len);
/* Packs and dispatches a request built in code (the setup and the corpus generator). The
 * reply bytes go to *out when out is not NULL (caller frees). */
void fuzz_request(lugri_service *svc, void *request, uint8_t **out, size_t *outlen);

/* The most solver steps per communication step that fuzz_snapshot and fuzz_session_file let a
 * decoded session take: a fifth of the daemon's least --max-internal-steps, so that their
 * worst legitimate input (a replay of the budget, steps past it, each failed one undone by
 * a replay, a second load) stays seconds under ASan, on the same solver paths as at any
 * limit. A request that runs past its own bound still reaches libFuzzer's timeout. */
#define FUZZ_RUN_INTERNAL_STEPS 20000

/* The sessions fuzz_service() makes: 1 lockstep, streaming with a ring; 2 real time (paused);
 * 3 lockstep with a ring and no stream, running a Run to t = 0.05. */
#define FUZZ_SESSIONS 3

#endif
