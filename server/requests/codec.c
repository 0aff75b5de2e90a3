/* codec.c: see codec.h. Request parsing and reply packing are the only places bytes become
 * messages; every check of a value that came off the wire (finite, in range, known enum)
 * happens in the wire library's _checked readers (wire.h) or the core's validators. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"

/* ---- bytes ------------------------------------------------------------------------------ */

int lugri_codec_decode_request(const void *data, size_t len, size_t max_bytes,
                               Lugre__V1__Request **out, char *err, size_t errlen)
{
    *out = NULL;
    if (max_bytes && len > max_bytes) {
        snprintf(err, errlen,
                 "request of %zu bytes exceeds max_message_bytes %zu (lugred --max-message-bytes)",
                 len, max_bytes);
        return LUGRE_ELIMIT;
    }
    /* protobuf-c reads len bytes and no more: no terminator is needed */
    Lugre__V1__Request *r = lugre__v1__request__unpack(NULL, len, len ? data : (const void *)"");
    if (!r) {
        snprintf(err, errlen, "not a lugre.v1.Request: protobuf parse failed (%zu bytes)", len);
        return LUGRE_EPROTO;
    }
    *out = r;
    return LUGRE_OK;
}

void lugri_codec_free_request(Lugre__V1__Request *r)
{
    if (r)
        lugre__v1__request__free_unpacked(r, NULL);
}

int lugri_codec_reply_names(const uint8_t *bytes, size_t len, uint64_t request_id)
{
    Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, len, bytes);
    int ok = r && r->request_id == request_id;
    if (r)
        lugre__v1__reply__free_unpacked(r, NULL);
    return ok;
}

int lugri_codec_pack(const ProtobufCMessage *m, uint8_t **out, size_t *len)
{
    size_t n = protobuf_c_message_get_packed_size(m);
    uint8_t *buf = malloc(n ? n : 1);
    if (!buf)
        return LUGRE_ENOMEM;
    *len = protobuf_c_message_pack(m, buf);
    *out = buf;
    return LUGRE_OK;
}

/* ---- replies and errors ----------------------------------------------------------------- */

void lugri_reply_init(lugri_reply_buf *rb, uint64_t request_id)
{
    lugre__v1__reply__init(&rb->reply);
    lugre__v1__error__init(&rb->error);
    rb->reply.request_id = request_id;
    rb->message[0] = rb->field[0] = '\0';
}

int lugri_reply_nomem(lugri_reply_buf *rb)
{
    return lugri_reply_fail(rb, LUGRE_ENOMEM, NULL, "out of memory building the reply");
}

int lugri_reply_fail(lugri_reply_buf *rb, int err, const char *field, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(rb->message, sizeof rb->message, fmt, ap);
    va_end(ap);
    snprintf(rb->field, sizeof rb->field, "%s", field ? field : "");
    rb->error.code = lugri_wire_code_from_err(err);
    rb->error.message = rb->message;
    rb->error.field = rb->field;
    rb->reply.error = &rb->error;
    rb->reply.body_case = LUGRE__V1__REPLY__BODY__NOT_SET;
    return err;
}
