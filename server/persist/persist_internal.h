/* persist_internal.h: the state directory object shared by persist.c (open, load, queue) and
 * persist_writer.c (the writer thread). Nothing outside those two includes it (but for
 * tests/test_persist.c, which waits on the writer's queue). */
#ifndef LUGRI_SERVER_PERSIST_INTERNAL_H
#define LUGRI_SERVER_PERSIST_INTERNAL_H

#include <pthread.h>
#include <stddef.h>
#include <stdint.h>

#include "log_limit.h"
#include "persist.h"

#define DIR_LEN     3072 /* the folders kept; checked at open */
#define BATCH_FILES 128  /* files written before they are fsync'd and renamed together */

typedef struct s_op {
    uint32_t id; /* 0: fsync the folder only (after a removal), or DIR/retry when data is set */
    uint8_t *data;
    size_t len;
    int gone;     /* under mu: the session was removed while the writer had this write in hand */
    uint64_t tag; /* carried to its outcome */
} lugri_persist_op;

struct lugri_persist {
    char dir[DIR_LEN], sessions[DIR_LEN], corrupt[DIR_LEN];
    const lugri_log *log;
    int lock_fd, sessions_fd;
    uint64_t ids;
    int ids_status;
    pthread_t writer;
    int writer_started;
    pthread_mutex_t mu;
    pthread_cond_t wake, idle;
    /* under mu */
    lugri_persist_op *q;
    size_t nq, capq;
    int busy, stop;
    lugri_persist_op *hand; /* the writes the writer has taken (its ops), NULL when idle: a
                               removal marks its id's there, so it needs no memory of its own */
    size_t nhand;
    uint32_t *failed;
    size_t nfailed, capfailed;
    lugri_persist_outcome *outs; /* what became of each session file, for checkpoint.c */
    size_t nouts, capouts;
    int retry_failed; /* the last write of DIR/retry failed */
    lugri_persist_stats st;
    /* a failing disk is logged once per LUGRI_PERSIST_LOG_EVERY_MS, not once per file; the
     * next write that works says so */
    lugri_log_limit fail_log;
};

/* Counts a refused write (under mu) and tells whether to log it: the first failure, then one
 * line per LUGRI_PERSIST_LOG_EVERY_MS with *unlogged, the count of those in between. */
int lugri_persist_count_failure(lugri_persist *p, uint64_t *unlogged);
/* Records what became of a session file (under mu); dropped when out of memory. */
void lugri_persist_outcome_add(lugri_persist *p, uint32_t id, int err, uint64_t tag);
/* A write that worked: after failures, one line saying so (takes mu). */
void lugri_persist_wrote(lugri_persist *p);
/* The writer thread's body; arg is the lugri_persist. */
void *lugri_persist_writer(void *arg);

#endif
