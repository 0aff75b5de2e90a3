/* sample_msg.h: one trace sample as a serialized lugre.v1.Sample, the per-sample message that
 * viewers plot (the bridge's channels, the ZMQ view, MCAP recordings). */
#ifndef LUGRI_SAMPLE_MSG_H
#define LUGRI_SAMPLE_MSG_H

#include <stddef.h>
#include <stdint.h>

#include "lugre/client.h"

/* Bytes a packed Sample takes at most. */
#define SAMPLE_MSG_MAX 160

/* What a Sample carries beyond the lugre_sample. */
typedef struct sample_ctx {
    uint32_t session_id;
    uint32_t config_version;
    double v_stick; /* |v| below it is PHASE_STICK */
} sample_ctx;

/* Packs s into out (SAMPLE_MSG_MAX bytes); returns the length. */
size_t sample_msg_pack(const lugre_sample *s, const sample_ctx *c, uint8_t *out);
/* The stick threshold of a session (its v_stick, or the automatic rule). */
double sample_v_stick(const lugre_session_detail *d);

#endif
