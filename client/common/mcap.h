/* mcap.h: a small writer of MCAP files (the container Foxglove, PlotJuggler and Rerun open).
 *
 * Writes the unchunked layout: magic, Header, then Schema, Channel and Message records as they
 * come, Data End, a summary section (every Schema and Channel again, one Statistics record),
 * Summary Offset records, Footer, magic. CRCs are 0 ("not computed", as the format allows).
 * Records are little-endian; strings are u32 length + UTF-8, maps u32 byte length + entries.
 * The writer owns its FILE and copies what the summary repeats; one writer per thread.
 */
#ifndef LUGRI_MCAP_H
#define LUGRI_MCAP_H

#include <stddef.h>
#include <stdint.h>

typedef struct mcap_writer mcap_writer;

/* One metadata entry of a channel. */
typedef struct mcap_kv {
    const char *key, *value;
} mcap_kv;

/* Creates path and writes the magic and Header (profile "", library `library`). NULL on
 * failure with err set. */
mcap_writer *mcap_writer_new(const char *path, const char *library, char *err, size_t errlen);
/* Adds a schema; its id (from 1) in *id. 0 ok, -1 on failure. */
int mcap_writer_schema(mcap_writer *self, const char *name, const char *encoding, const void *data,
                       size_t len, uint16_t *id);
/* Adds a channel on schema_id with metadata meta[0..n_meta); its id (from 1) in *id. */
int mcap_writer_channel(mcap_writer *self, uint16_t schema_id, const char *topic,
                        const char *message_encoding, const mcap_kv *meta, size_t n_meta,
                        uint16_t *id);
/* One message; times in ns. */
int mcap_writer_message(mcap_writer *self, uint16_t channel_id, uint32_t sequence,
                        uint64_t log_time, uint64_t publish_time, const void *data, size_t len);
uint64_t mcap_writer_messages(const mcap_writer *self);
/* Writes the summary and the footer and closes; destroys *self_p (NULL allowed) and nulls it.
 * 0 ok, -1 when any write failed (err says why). */
int mcap_writer_close(mcap_writer **self_p, char *err, size_t errlen);

#endif
