/* codec.h: bytes <-> lugre.v1 messages (protobuf-c) with size limits, and the error-reply
 * builder. The conversions between the messages and the core's structs are the wire
 * library's (proto/wire/wire.h), shared with the client library. Knows no socket and no
 * session. */
#ifndef LUGRI_SERVER_CODEC_H
#define LUGRI_SERVER_CODEC_H

#include <stddef.h>
#include <stdint.h>

#include "arena.h"
#include "lugre/sim.h"
#include "lugre/v1/lugre.pb-c.h"
#include "wire.h" /* the version, the error map and the conversions, defined once */

/* ---- bytes ------------------------------------------------------------------------------ */

/* Parses a Request of at most max_bytes (0: no limit). LUGRE_ELIMIT when too large,
 * LUGRE_EPROTO when the bytes are not a Request. Free with lugri_codec_free_request(). */
int lugri_codec_decode_request(const void *data, size_t len, size_t max_bytes,
                               Lugre__V1__Request **out, char *err, size_t errlen);
void lugri_codec_free_request(Lugre__V1__Request *r);

/* 1 when bytes are a Reply that names request_id: a reply kept for retries, read back from
 * --state-dir, is sent as it is, so it must answer the request it is kept for. */
int lugri_codec_reply_names(const uint8_t *bytes, size_t len, uint64_t request_id);

/* Packs any message into a malloc'd buffer the caller frees; LUGRE_ENOMEM. */
int lugri_codec_pack(const ProtobufCMessage *m, uint8_t **out, size_t *len);

/* ---- replies and errors ----------------------------------------------------------------- */

/* A reply under construction. The Error lives here, not in an arena, so an error can be
 * reported even when memory is short. */
typedef struct lugri_reply_buf {
    Lugre__V1__Reply reply;
    Lugre__V1__Error error;
    char message[320];
    char field[96];
} lugri_reply_buf;

void lugri_reply_init(lugri_reply_buf *rb, uint64_t request_id);
/* Turns rb into an error reply: code from err (a negative lugre_err), the offending field
 * (may be NULL), a one-line message. Returns err so handlers can `return lugri_reply_fail()`. */
int lugri_reply_fail(lugri_reply_buf *rb, int err, const char *field, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* lugri_reply_fail with RESOURCE_EXHAUSTED "out of memory building the reply". */
int lugri_reply_nomem(lugri_reply_buf *rb);

#endif
