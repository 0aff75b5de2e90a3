/* checkpoint.h: sessions to and from the state directory (persist.h does the files).
 *
 * A session that a request or the timer changed is marked (lugre_checkpoint_touch: a flag
 * and its id on a list); a new one is encoded and handed to the writer at once. Every interval the
 * marked ones are encoded (Snapshot blob plus the record persist.h describes) a few per loop turn,
 * within a time budget, and handed to the writer thread; a pass starts only when the writer has
 * finished the previous one. At close every marked session is written and the id counter gets the
 * exact next id. Session ids are reserved on disk in blocks before they are handed out, so that a
 * crash never lets an id be reused. At open every session file is decoded, checked and rebuilt
 * completely before it joins the registry: a file that fails is moved aside, never half-loaded. */
#ifndef LUGRE_SERVER_CHECKPOINT_H
#define LUGRE_SERVER_CHECKPOINT_H

#include <stddef.h>
#include <stdint.h>

#include "lugre/server.h"
#include "persist.h"
#include "registry.h"
#include "retry_cache.h"

#define LUGRE_CHECKPOINT_ID_BLOCK 1024u /* ids reserved on disk at a time */

typedef struct lugre_checkpoint lugre_checkpoint;

/* What a checkpoint works on: the daemon's configuration, its sessions and their retry
 * cache, handed over by service.c (which owns them and the checkpoint), never the service. */
typedef struct lugre_checkpoint_scope {
    const lugre_server_config *cfg;
    lugre_registry *reg;
    lugre_retry_cache *retry; /* NULL: none kept */
} lugre_checkpoint_scope;

/* Opens the state directory (cfg->state_dir) and computes the first session id to hand
 * out (*first_id) from DIR/ids and the files there. Called before the registry exists. */
int lugre_checkpoint_open(lugre_checkpoint **out, const lugre_server_config *cfg,
                          const lugre_log *log, uint32_t *first_id, char *err, size_t errlen);
/* Restores every session file into sc->reg and installs the registry hooks. */
int lugre_checkpoint_load(lugre_checkpoint *ck, const lugre_checkpoint_scope *sc,
                          lugre_persist_load_stats *st);
/* Writes every changed session and the id counter, waits for the disk, closes. NULL ok. */
void lugre_checkpoint_close(lugre_checkpoint **ckp, const lugre_checkpoint_scope *sc);

/* Marks s changed since its last write. */
void lugre_checkpoint_touch(lugre_checkpoint *ck, lugre_session *s);
/* The work of one loop turn: at most about budget_ms of encoding when a pass is due or
 * under way. Returns how long the loop may sleep before it is needed again (ms). */
int lugre_checkpoint_tick(lugre_checkpoint *ck, const lugre_checkpoint_scope *sc, double budget_ms);
/* Encodes and queues every changed session now, and waits until they are on disk. */
void lugre_checkpoint_flush(lugre_checkpoint *ck, const lugre_checkpoint_scope *sc);

/* Decodes one session file and adds the session to sc->reg (the load path; the fuzz target
 * drives it directly). LUGRE_EINVAL with err when the file is corrupt or does not belong to
 * id (0: any id). */
int lugre_checkpoint_restore(const lugre_checkpoint_scope *sc, uint32_t id, const uint8_t *buf, size_t len,
                             char *err, size_t errlen);
/* The session file of s (malloc'd, caller frees). */
int lugre_checkpoint_encode(const lugre_session *s, uint8_t **out, size_t *len);

typedef struct lugre_checkpoint_stats {
    uint64_t passes, sessions_written;
    uint32_t last_sessions;  /* written by the last pass */
    double last_encode_ms;   /* loop time the last pass took, all turns together */
    double last_max_turn_ms; /* its longest single turn */
    uint32_t last_turns;     /* loop turns it was spread over */
    double last_total_ms;    /* pass start to the last file on disk */
} lugre_checkpoint_stats;

void lugre_checkpoint_stats_get(const lugre_checkpoint *ck, lugre_checkpoint_stats *out);

/* Files the disk refused so far (persist.h write_errors), for Stats. NULL: 0. */
uint64_t lugre_checkpoint_write_errors(lugre_checkpoint *ck);

#endif
