/* checkpoint.h: sessions to and from the state directory (persist.h does the files).
 *
 * A session that a request or the timer changed is marked (lugri_checkpoint_touch: a flag
 * and its id on a list); a new one is encoded and handed to the writer at once. Every interval the
 * marked ones are encoded (Snapshot blob plus the record persist.h describes) a few per loop turn,
 * within a time budget, and handed to the writer thread; a pass starts only when the writer has
 * finished the previous one. At close every marked session is written and the id counter gets the
 * exact next id. Session ids are reserved on disk in blocks before they are handed out, so that a
 * crash never lets an id be reused. At open every session file is decoded, checked and rebuilt
 * completely before it joins the registry: a file that fails is moved aside, never half-loaded. */
#ifndef LUGRI_SERVER_CHECKPOINT_H
#define LUGRI_SERVER_CHECKPOINT_H

#include <stddef.h>
#include <stdint.h>

#include "budget.h"
#include "lugre/server.h"
#include "persist.h"
#include "registry.h"
#include "retry_cache.h"

#define LUGRI_CHECKPOINT_ID_BLOCK 1024u /* ids reserved on disk at a time */

typedef struct lugri_checkpoint lugri_checkpoint;

/* What a checkpoint works on: the daemon's configuration, its sessions and their retry
 * cache, handed over by service.c (which owns them and the checkpoint), never the service. */
typedef struct lugri_checkpoint_scope {
    const lugre_server_config *cfg;
    lugri_registry *reg;
    lugri_retry_cache *retry; /* NULL: none kept */
    const lugri_log *log;
    lugri_budget *budget; /* NULL: none; a session that does not fit stays on disk */
} lugri_checkpoint_scope;

/* Opens the state directory (cfg->state_dir) and computes the first session id to hand
 * out (*first_id) from DIR/ids and the files there. Called before the registry exists. */
int lugri_checkpoint_open(lugri_checkpoint **out, const lugre_server_config *cfg,
                          const lugri_log *log, uint32_t *first_id, char *err, size_t errlen);
/* Restores every session file into sc->reg and installs the registry hooks. */
int lugri_checkpoint_load(lugri_checkpoint *ck, const lugri_checkpoint_scope *sc,
                          lugri_persist_load_stats *st);
/* Writes every changed session and the id counter, waits for the disk, logs what is on disk
 * ("state: 1 of 2 sessions saved in DIR; session 2 not saved: ...; session 1 saved at step
 * 100, not 200 (...)"), closes. LUGRE_EIO when some session's latest state or the id counter
 * is not on disk. NULL ok (LUGRE_OK). */
int lugri_checkpoint_close(lugri_checkpoint **ckp, const lugri_checkpoint_scope *sc);
/* Sessions whose last write the disk refused (SessionInfo.state_unsaved), for Stats. */
uint32_t lugri_checkpoint_unsaved(lugri_checkpoint *ck, const lugri_checkpoint_scope *sc);

/* Marks s changed since its last write. */
void lugri_checkpoint_touch(lugri_checkpoint *ck, lugri_session *s);
/* The work of one loop turn: at most about budget_ms of encoding when a pass is due or
 * under way. Returns how long the loop may sleep before it is needed again (ms). */
int lugri_checkpoint_tick(lugri_checkpoint *ck, const lugri_checkpoint_scope *sc, double budget_ms);
/* Encodes and queues every changed session now, and waits until they are on disk. */
void lugri_checkpoint_flush(lugri_checkpoint *ck, const lugri_checkpoint_scope *sc);

/* Decodes one session file and adds the session to sc->reg (the load path; the fuzz target
 * drives it directly). LUGRE_EINVAL with err when the file is corrupt or does not belong to
 * id (0: any id). */
int lugri_checkpoint_restore(const lugri_checkpoint_scope *sc, uint32_t id, const uint8_t *buf,
                             size_t len, char *err, size_t errlen);
/* The session file of s (malloc'd, caller frees). */
int lugri_checkpoint_encode(const lugri_session *s, uint8_t **out, size_t *len);

typedef struct lugri_checkpoint_stats {
    uint64_t passes, sessions_written;
    uint32_t last_sessions;  /* written by the last pass */
    double last_encode_ms;   /* loop time the last pass took, all turns together */
    double last_max_turn_ms; /* its longest single turn */
    uint32_t last_turns;     /* loop turns it was spread over */
    double last_total_ms;    /* pass start to the last file on disk */
} lugri_checkpoint_stats;

void lugri_checkpoint_stats_get(const lugri_checkpoint *ck, lugri_checkpoint_stats *out);

/* Files the disk refused so far (persist.h write_errors), for Stats. NULL: 0. */
uint64_t lugri_checkpoint_write_errors(lugri_checkpoint *ck);

#endif
