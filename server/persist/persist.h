/* persist.h: lugred's state directory (--state-dir DIR). It knows files and bytes, not
 * sessions (checkpoint.c turns sessions into records and back):
 *
 *   DIR/lock              flock()ed while a daemon uses DIR: one daemon per DIR
 *   DIR/ids               the id counter: no session id at or above it was ever handed out
 *   DIR/sessions/<id>.snap  one file per session
 *   DIR/retry             the retry cache (retry_cache.h), written by the writer after the
 *                         session files of the same checkpoint pass
 *   DIR/corrupt/<name>.<time>  files that failed their checks, moved aside, never loaded
 *
 * Every file is replaced the same way: written to <name>.tmp in the same folder, fsync'd,
 * renamed over <name>, then the folder fsync'd, so a crash leaves the old file or the new one,
 * never a mix. Session files are written by one writer thread in batches (write every file of
 * the batch, fsync each, rename each, fsync the folder once), so the loop only encodes; the id
 * counter is written synchronously by the caller's thread.
 *
 * The files' formats are in persist_record.h. Not thread-safe apart from the writer it runs
 * itself: one caller thread. */
#ifndef LUGRI_SERVER_PERSIST_H
#define LUGRI_SERVER_PERSIST_H

#include <stddef.h>
#include <stdint.h>

#include "log.h"
#include "persist_record.h"

#define LUGRI_PERSIST_LOG_EVERY_MS 10000 /* a failing disk: one log line per this */

typedef struct lugri_persist lugri_persist;

/* Creates DIR, DIR/sessions and DIR/corrupt when missing and checks that a file can be made
 * in each (a full disk passes: the daemon rides it out). LUGRE_EINVAL with a one-line err
 * ("state dir D is not writable: Read-only file system") otherwise: lugred exits 2. */
int lugri_persist_check_dir(const char *dir, char *err, size_t errlen);

/* Checks DIR (lugri_persist_check_dir: LUGRE_EINVAL), takes DIR/lock, reads DIR/ids and
 * starts the writer. LUGRE_EIO with err when another daemon holds DIR or it fails later.
 * A write the disk refuses (full, I/O error) leaves the file it would replace as it was,
 * counts in write_errors and is logged at most once per LUGRI_PERSIST_LOG_EVERY_MS; the
 * first write that works again is logged once. */
int lugri_persist_open(lugri_persist **out, const char *dir, const lugri_log *log, char *err,
                       size_t errlen);
/* Writes whatever is queued, stops the writer, releases the lock. Accepts NULL. */
void lugri_persist_close(lugri_persist **pp);

const char *lugri_persist_dir(const lugri_persist *p);

/* The id counter read at open: 0 when DIR/ids was missing or corrupt (*status 0 missing,
 * -1 corrupt and moved aside, 1 read). */
uint64_t lugri_persist_ids(const lugri_persist *p, int *status);
/* Replaces DIR/ids (synchronously: temp, fsync, rename, fsync DIR). */
int lugri_persist_write_ids(lugri_persist *p, uint64_t next_id, char *err, size_t errlen);

/* The largest id among the names DIR/sessions/<id>.snap (0: none). */
uint32_t lugri_persist_max_name_id(const lugri_persist *p);

/* Called for each DIR/sessions/<id>.snap with its bytes: LUGRE_OK when the session was
 * restored; LUGRE_EINVAL (err says why) when the file is corrupt: it is moved aside; any other
 * code (a limit, no memory): the file stays where it is, unused, and is logged. */
typedef int (*lugri_persist_load_fn)(void *ud, uint32_t id, const uint8_t *buf, size_t len,
                                     char *err, size_t errlen);

typedef struct lugri_persist_load_stats {
    uint32_t loaded, corrupt, skipped, leftovers; /* leftovers: *.tmp files removed */
} lugri_persist_load_stats;

/* Reads every session file through fn (in no particular order). Files whose name is not
 * <id>.snap are left alone and logged. */
int lugri_persist_load(lugri_persist *p, lugri_persist_load_fn fn, void *ud,
                       lugri_persist_load_stats *st);

/* Moves DIR/sessions/<name> to DIR/corrupt/<name>.<UTC time>, logging why. */
int lugri_persist_quarantine(lugri_persist *p, const char *name, const char *why);

/* Queues a session file for the writer; takes data (malloc'd) in every case. */
int lugri_persist_put(lugri_persist *p, uint32_t id, uint8_t *data, size_t len);
/* The same with a tag (the step index it holds, for checkpoint.c) that its outcome carries. */
int lugri_persist_put_tagged(lugri_persist *p, uint32_t id, uint64_t tag, uint8_t *data,
                             size_t len);

/* What became of a session file put: on disk (err 0) or refused (err an errno). */
typedef struct lugri_persist_outcome {
    uint32_t id;
    int err;
    uint64_t tag;
} lugri_persist_outcome;
/* The outcomes since the last call, oldest first (at most cap; the rest next time). */
size_t lugri_persist_outcomes(lugri_persist *p, lugri_persist_outcome *out, size_t cap);
/* Removes DIR/sessions/<id>.snap now; a write of it still queued or in hand is dropped. */
int lugri_persist_remove(lugri_persist *p, uint32_t id);
/* Queues DIR/retry with this payload (copied) for the writer, which writes it after the
 * session files queued before it. */
int lugri_persist_put_retry(lugri_persist *p, const uint8_t *payload, size_t plen);
/* 1 when the last write of DIR/retry failed (cleared by the call). */
int lugri_persist_retry_failed(lugri_persist *p);
/* Reads DIR/retry: 1 with *file (malloc'd, caller frees) and the checked payload inside it;
 * 0 when there is none; -1 when it failed its checks (moved aside to DIR/corrupt/, logged). */
int lugri_persist_read_retry(lugri_persist *p, uint8_t **file, const uint8_t **payload,
                             size_t *plen);
/* Moves DIR/retry aside to DIR/corrupt/, logging why. */
void lugri_persist_reject_retry(lugri_persist *p, const char *why);

/* 1 while the writer has files queued or in hand. */
int lugri_persist_busy(lugri_persist *p);
/* Waits until everything queued is on disk (or failed). */
void lugri_persist_drain(lugri_persist *p);
/* Ids whose write failed since the last call (at most cap of them; the rest next time). */
size_t lugri_persist_failed(lugri_persist *p, uint32_t *ids, size_t cap);

typedef struct lugri_persist_stats {
    uint64_t files_written, bytes_written, removed, batches;
    uint64_t write_errors; /* session and id files the disk refused (each retried) */
    double writer_ms;      /* time the writer spent on its last round of batches */
} lugri_persist_stats;

void lugri_persist_stats_get(lugri_persist *p, lugri_persist_stats *out);

#endif
