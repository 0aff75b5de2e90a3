/* persist_record.h: the formats of the state directory's files (persist.h), each in the
 * checksummed frame of frame.h with version LUGRI_PERSIST_FORMAT and the magic named below.
 * Payloads, all little-endian:
 *   "LUGRSESS" a session file: id u32, created_ms u64, last_used_ms u64, requests u64,
 *      errors u64, next_seq u64, dec_phase u32, run u32, run_target u64, client (u32 length +
 *      bytes), owner (u32 length + bytes), has_last u32, last_request_id u64, last_expected
 *      u64, last_client_id u64 (since version 2), last reply (u32 length + bytes), snapshot
 *      blob (u32 length + bytes); since version 3 the retry entry of the request that made
 *      the session: has_made u32, caller u64, client_id u64, request_id u64, request hash
 *      u64, reply (u32 length + bytes). Files of versions 1 (no last_client_id: 0) and 2
 *      (no retry entry) are read as well.
 *   "LUGRNXID" DIR/ids: next_id u64.
 *   "LUGRRTRY" DIR/retry: lugri_retry_cache_encode's payload.
 * Decoding checks magic, version, length, checksum and every length and range before it
 * returns anything. */
#ifndef LUGRI_SERVER_PERSIST_RECORD_H
#define LUGRI_SERVER_PERSIST_RECORD_H

#include <stddef.h>
#include <stdint.h>

#include "frame.h"
#include "retry_cache.h"

#define LUGRI_PERSIST_FORMAT    3u
#define LUGRI_PERSIST_HEADER    LUGRI_FRAME_HEADER
#define LUGRI_PERSIST_MAX_KEY   255u       /* client key bytes */
#define LUGRI_PERSIST_MAX_REPLY (1u << 20) /* a kept reply: Step's, or the one making it */
#define LUGRI_PERSIST_MAX_FILE  (4u << 20) /* larger session files are corrupt */
#define LUGRI_PERSIST_MAX_RETRY (1u << 30) /* retry cache payload bytes */
#define LUGRI_PERSIST_IDS_FILE  (LUGRI_PERSIST_HEADER + 8u)

/* What one session file holds besides the Snapshot blob: what the blob (portable between
 * daemons) leaves out and this daemon needs to continue the session as it was. */
typedef struct lugri_persist_record {
    uint32_t id;
    uint64_t created_ms, last_used_ms;
    uint64_t requests, errors;
    uint64_t next_seq;                      /* trace sequence number of the next sample */
    uint32_t dec_phase;                     /* decimation phase */
    uint32_t run;                           /* lugri_run_kind */
    uint64_t run_target;                    /* its target step */
    char client[LUGRI_PERSIST_MAX_KEY + 1]; /* the quota key that created it */
    char owner[LUGRI_PERSIST_MAX_KEY + 1];  /* the owner's CURVE key (Z85), "" without CURVE */
    /* the exactly-once cache: the reply of the last applied Step */
    uint32_t has_last;
    uint64_t last_request_id, last_expected;
    uint64_t last_client_id;   /* Request.client_id of that Step, 0 without */
    const uint8_t *last_reply; /* decode: points into the buffer decoded */
    size_t last_len;
    const uint8_t *snapshot; /* the Snapshot blob (snapshot.h); decode: into the buffer */
    size_t snapshot_len;
    /* the retry cache's entry for the request that made the session (session.h has_made) */
    uint32_t has_made;
    lugri_retry_key made_key;
    uint64_t made_hash;
    const uint8_t *made_reply; /* decode: into the buffer */
    size_t made_len;
} lugri_persist_record;

/* A malloc'd session file in *out (caller frees). */
int lugri_persist_encode(const lugri_persist_record *r, uint8_t **out, size_t *len);
/* LUGRE_EINVAL with err saying which check failed; r's pointers point into buf. The blob
 * inside is not decoded here (lugri_snapshot_decode does that). */
int lugri_persist_decode(const uint8_t *buf, size_t len, lugri_persist_record *r, char *err,
                         size_t errlen);

/* DIR/ids holding next_id, in file (LUGRI_PERSIST_IDS_FILE bytes). */
int lugri_persist_ids_encode(uint64_t next_id, uint8_t file[LUGRI_PERSIST_IDS_FILE]);
/* LUGRE_EINVAL with err when the frame or the value (1 .. 2^32) is wrong. */
int lugri_persist_ids_decode(const uint8_t *buf, size_t len, uint64_t *next_id, char *err,
                             size_t errlen);
/* DIR/retry around a retry cache payload: a malloc'd file in *out (caller frees);
 * LUGRE_ELIMIT above LUGRI_PERSIST_MAX_RETRY. */
int lugri_persist_retry_encode(const uint8_t *payload, size_t plen, uint8_t **out, size_t *len);
/* *payload points into buf. LUGRE_EINVAL with err. */
int lugri_persist_retry_decode(const uint8_t *buf, size_t len, const uint8_t **payload,
                               size_t *plen, char *err, size_t errlen);

#endif
