/* codec.h: bytes <-> lugre.v1 messages (protobuf-c) with size limits, conversions between
 * the wire messages and the core's structs, and the error-reply builder. Knows no socket and
 * no session. */
#ifndef LUGRI_SERVER_CODEC_H
#define LUGRI_SERVER_CODEC_H

#include <stddef.h>
#include <stdint.h>

#include "arena.h"
#include "lugre/sim.h"
#include "lugre/v1/lugre.pb-c.h"
#include "wire.h" /* the version and the error map, defined once */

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

/* ---- conversions: core -> wire (sub-messages taken from the arena, NULL when it is full) -- */

Lugre__V1__State *lugri_pb_state(lugri_arena *a, const lugre_state *s);
Lugre__V1__Inputs *lugri_pb_inputs(lugri_arena *a, const lugre_inputs *in);
Lugre__V1__Outputs *lugri_pb_outputs(lugri_arena *a, const lugre_outputs *y);
Lugre__V1__Metrics *lugri_pb_metrics(lugri_arena *a, const lugre_metrics *m);
Lugre__V1__Event *lugri_pb_event(lugri_arena *a, const lugre_event *e, uint64_t step_index);
Lugre__V1__SolverSettings *lugri_pb_solver(lugri_arena *a, const lugre_solver_opts *o);
/* Every field of the model's parameter table (laws as text), in table order. */
Lugre__V1__Param **lugri_pb_params(lugri_arena *a, const lugre_model *m, size_t *n);

/* ---- conversions: wire -> core (each checks finiteness and names the field) ------------ */

/* `field` receives the offending field (e.g. "inputs.vp") on failure; prefix is prepended. */
int lugri_pb_to_state(const Lugre__V1__State *in, lugre_state *out, const char *prefix, char *field,
                      size_t fieldlen, char *err, size_t errlen);
int lugri_pb_to_inputs(const Lugre__V1__Inputs *in, lugre_inputs *out, const char *prefix,
                       char *field, size_t fieldlen, char *err, size_t errlen);
/* Zero fields take the defaults; validated with lugre_solver_opts_validate(). */
int lugri_pb_to_solver(const Lugre__V1__SolverSettings *in, lugre_solver_opts *out, char *field,
                       size_t fieldlen, char *err, size_t errlen);

/* Which kinds of table fields a parameter patch may touch. */
enum { LUGRI_PATCH_PARAMS = 1, LUGRI_PATCH_INPUTS = 2, LUGRI_PATCH_INIT = 4, LUGRI_PATCH_ALL = 7 };
#define LUGRI_MAX_PARAMS_PER_REQUEST 256

/* Applies params in order to m (name/value, or name/text for the law), then validates the
 * relations between fields. Unknown names: LUGRE_ENOTFOUND; anything else: LUGRE_EINVAL. */
int lugri_pb_apply_params(lugre_model *m, Lugre__V1__Param *const *params, size_t n, int kinds,
                          char *field, size_t fieldlen, char *err, size_t errlen);

#endif
