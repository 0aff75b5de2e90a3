/* snapshot.h: the opaque, versioned session blob of Snapshot/Restore (also inside each session
 * file of the state directory). In the frame of frame.h, magic "LUGRSNAP", version
 * LUGRI_SNAPSHOT_FORMAT; its payload: the simulator state (every member of lugre_sim_saved,
 * field by field, so no padding bytes leave the daemon) then the session metadata below.
 *
 * Decoding checks everything (magic, version, length, checksum, every enum, flag, length and
 * range of the metadata) before anything is used; lugre_sim_restore() validates the
 * simulator part again. */
#ifndef LUGRI_SERVER_SNAPSHOT_H
#define LUGRI_SERVER_SNAPSHOT_H

#include <stddef.h>
#include <stdint.h>

#include "frame.h"
#include "lugre/sim.h"

/* 2: the simulator part ends with the restart point (restart_index, restart_y), so a restore
 *    continues bit for bit. Format 1 (without it) is still read; such a session restarts
 *    its integrator at the snapshot. */
#define LUGRI_SNAPSHOT_FORMAT    2u
#define LUGRI_SNAPSHOT_HEADER    LUGRI_FRAME_HEADER
#define LUGRI_SNAPSHOT_MAX_LABEL 256u

typedef struct lugri_snapshot_meta {
    uint32_t source_id; /* the session it was taken from */
    uint32_t mode;      /* lugri_session_mode */
    double rt_factor;
    uint32_t shared;
    uint32_t idle_timeout_s;
    uint32_t stream_enabled;
    uint32_t decimation, batch, ring_capacity;
    uint64_t steps; /* the session's step counter */
    char label[LUGRI_SNAPSHOT_MAX_LABEL + 1];
    char preset[32];
} lugri_snapshot_meta;

/* A malloc'd blob in *out (caller frees). */
int lugri_snapshot_encode(const lugre_sim_saved *sv, const lugri_snapshot_meta *m, uint8_t **out,
                          size_t *len);
/* LUGRE_EINVAL with err saying which check failed. */
int lugri_snapshot_decode(const uint8_t *buf, size_t len, lugre_sim_saved *sv,
                          lugri_snapshot_meta *m, char *err, size_t errlen);

#endif
