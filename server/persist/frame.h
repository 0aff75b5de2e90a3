/* frame.h: the checksummed frame around every blob lugred hands out or keeps on disk: the
 * Snapshot blob (snapshot.c) and the state directory's files (persist_record.c). One layout,
 * all little-endian:
 *
 *   0  magic (8 bytes): what the blob is ("LUGRSNAP", "LUGRSESS", "LUGRNXID", "LUGRRTRY")
 *   8  format version (u32), of that kind of blob
 *  12  payload length (u32)
 *  16  BLAKE2b-256 (libsodium crypto_generichash) of bytes 0..15 and the payload (32 bytes)
 *  48  payload
 *
 * The checksum covers the header too, so a flipped version or length is caught like a flipped
 * payload byte. */
#ifndef LUGRI_SERVER_FRAME_H
#define LUGRI_SERVER_FRAME_H

#include <stddef.h>
#include <stdint.h>

#define LUGRI_FRAME_HEADER 48u

/* Writes the header of a frame whose plen payload bytes the caller has written at
 * blob + LUGRI_FRAME_HEADER. Returns LUGRE_EINTERNAL when libsodium cannot start or plen does
 * not fit in a u32. */
int lugri_frame_seal(uint8_t *blob, const char magic[8], uint32_t version, size_t plen);

/* Checks the frame of buf: its magic, a version from 1 to max_version, the length, the
 * checksum. On success *payload points into buf at the payload of *plen bytes, and *version
 * (may be NULL) is the blob's version. LUGRE_EINVAL otherwise, with err "WHAT: <which check>";
 * not_magic is said when the magic is wrong (e.g. "not a lugred snapshot"; NULL: nothing). */
int lugri_frame_open(const uint8_t *buf, size_t len, const char magic[8], uint32_t max_version,
                     const char *what, const char *not_magic, const uint8_t **payload, size_t *plen,
                     uint32_t *version, char *err, size_t errlen);

/* Recomputes the checksum of the len bytes at blob (no-op below LUGRI_FRAME_HEADER) over
 * whatever its header says, checking nothing: for tests and fuzzers that edit a blob and want
 * it past the checksum, to reach the checks behind it. */
void lugri_frame_checksum(uint8_t *blob, size_t len);

#endif
