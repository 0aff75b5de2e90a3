/* retry_cache.h: the reply of each client's latest state-changing request, so that a retry of
 * a request whose reply was lost gets the reply it missed instead of the request applied
 * twice (a second session from a retried Create, a Destroy answered NOT_FOUND, ...).
 *
 * A client is (a hash of the caller's key, Request.client_id): client_id is a random 64-bit
 * number a client draws once (0: it takes part in no deduplication), so two clients that
 * both number their requests from 1 never meet here. A client talks through a REQ socket
 * and so has at most one request outstanding; its request ids increase. Hence one reply per
 * client is enough, whatever the request rate, and for each request of a known client:
 *   the id of its latest request, the same bytes    -> a retry: the reply again
 *   that id with other bytes                        -> a client bug: CONFLICT
 *   a smaller id                                    -> a stale duplicate from an abandoned
 *                                                      connection: STALE, not applied
 *   a larger id                                     -> a new request
 * Each entry holds a hash of its request's bytes to tell a retry from a reuse of the id.
 *
 * Bounded by clients and by reply bytes: the least recently heard-from client goes first.
 * A client pushed out loses only the deduplication of its latest request (Step still cannot
 * apply twice: its expected_step). */
#ifndef LUGRI_SERVER_RETRY_CACHE_H
#define LUGRI_SERVER_RETRY_CACHE_H

#include <stddef.h>
#include <stdint.h>

typedef struct lugri_retry_cache lugri_retry_cache;

typedef struct lugri_retry_key {
    uint64_t caller;    /* a hash of the caller's key (CURVE public key, "" without) */
    uint64_t client_id; /* Request.client_id, never 0 here */
    uint64_t request_id;
} lugri_retry_key;

typedef enum lugri_retry_hit {
    LUGRI_RETRY_MISS = 0,     /* new request: handle it, then lugri_retry_cache_put() */
    LUGRI_RETRY_REPLAY = 1,   /* a retry: send *reply again */
    LUGRI_RETRY_CONFLICT = 2, /* this id was used for a different request */
    LUGRI_RETRY_STALE = 3     /* older than the client's latest request */
} lugri_retry_hit;

/* max_clients >= 1, max_bytes >= 64: the reply bytes held in all. */
int lugri_retry_cache_new(lugri_retry_cache **out, uint32_t max_clients, size_t max_bytes);
void lugri_retry_cache_destroy(lugri_retry_cache **cp);

uint64_t lugri_retry_hash(const void *bytes, size_t len);

/* On REPLAY *reply points into the cache until the next put. On STALE and CONFLICT *latest
 * is the client's latest request id. */
lugri_retry_hit lugri_retry_cache_get(lugri_retry_cache *c, const lugri_retry_key *k,
                                      uint64_t request_hash, const uint8_t **reply, size_t *len,
                                      uint64_t *latest);
/* Keeps a copy of reply as the client's latest (pushing out the least recent clients as
 * needed). Returns 0, or -1 when it is not kept: empty, larger than an eighth of max_bytes,
 * or out of memory; the client's older entry is dropped then all the same. */
int lugri_retry_cache_put(lugri_retry_cache *c, const lugri_retry_key *k, uint64_t request_hash,
                          const uint8_t *reply, size_t len);

/* Puts reply as the client's latest only when the cache holds nothing newer for it: no entry,
 * or one of a smaller request id. For an entry kept elsewhere (a session file keeps the reply
 * of the Create that made it, and may be newer on disk than DIR/retry). 1 when put, 0 when the
 * cache already had this or a later request, -1 when not kept (as lugri_retry_cache_put). */
int lugri_retry_cache_offer(lugri_retry_cache *c, const lugri_retry_key *k, uint64_t request_hash,
                            const uint8_t *reply, size_t len);

/* Counts every change of what the cache holds: a checkpoint writes it again only when this
 * moved. */
uint64_t lugri_retry_cache_generation(const lugri_retry_cache *c);

/* Every entry, the least recently heard-from first, as a malloc'd payload in *out (caller
 * frees), little-endian: count u32, then per entry caller u64, client_id u64, request_id
 * u64, request hash u64, reply length u32, reply bytes. */
int lugri_retry_cache_encode(const lugri_retry_cache *c, uint8_t **out, size_t *len);
/* 1 when reply is fit to answer request_id (lugri_codec_reply_names); the cache itself holds
 * bytes only. */
typedef int (*lugri_retry_reply_check)(const uint8_t *reply, size_t len, uint64_t request_id);

/* Puts the entries of such a payload into c, in their order (so the least recent stays
 * least recent; c's own bounds apply). LUGRE_EINVAL when the payload is malformed or an
 * entry's reply fails check (NULL: none): then c is left as it was. */
int lugri_retry_cache_decode(lugri_retry_cache *c, const uint8_t *buf, size_t len,
                             lugri_retry_reply_check check);

typedef struct lugri_retry_stats {
    uint32_t clients;    /* clients with a reply kept */
    size_t bytes;        /* reply bytes held */
    size_t memory;       /* all the cache holds, buffers included */
    uint64_t replays;    /* gets that found a retry */
    uint64_t stale;      /* gets that found a stale duplicate */
    uint64_t evictions;  /* clients pushed out by others */
    uint64_t not_cached; /* replies not kept */
} lugri_retry_stats;
void lugri_retry_cache_stats(const lugri_retry_cache *c, lugri_retry_stats *out);
/* The most the cache can hold (its tables and max_bytes of replies): what the memory budget
 * counts for it. */
size_t lugri_retry_cache_ceiling(const lugri_retry_cache *c);

#endif
