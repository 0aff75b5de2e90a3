/* persist_writer.c: the writer thread of the state directory (persist_internal.h). It owns
 * nothing but its queue: the loop hands it finished file images and asks it to drain. A
 * removal marks the writes of its id that the writer has in hand (under the mutex) and
 * unlinks; the writer checks the mark before and after each rename, so a write still in hand
 * cannot bring a removed file back. The mutex is never held across a syscall. */
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "lugre/error.h"
#include "clock.h"
#include "persist_files.h"
#include "persist_internal.h"

/* Appends x to a growing array; LUGRE_ENOMEM when it cannot grow. */
static int s_push_id(uint32_t **v, size_t *n, size_t *cap, uint32_t x)
{
    if (*n == *cap) {
        size_t nc = *cap ? *cap * 2 : 16;
        uint32_t *nv = realloc(*v, nc * sizeof *nv);
        if (!nv)
            return LUGRE_ENOMEM;
        *v = nv;
        *cap = nc;
    }
    (*v)[(*n)++] = x;
    return LUGRE_OK;
}

/* Counts a refused write (under mu) and tells whether to log it: the first failure and then
 * one line per LUGRI_PERSIST_LOG_EVERY_MS, with the count of those in between. */
int lugri_persist_count_failure(lugri_persist *p, uint64_t *unlogged)
{
    p->st.write_errors++;
    return lugri_log_limit_fail(&p->fail_log, lugri_mono_ms(), unlogged);
}

static void s_fail_id(lugri_persist *p, const lugri_persist_op *op, const char *what)
{
    int e = errno;
    uint32_t id = op->id;
    uint64_t more = 0;
    pthread_mutex_lock(&p->mu);
    int say = lugri_persist_count_failure(p, &more);
    (void)s_push_id(&p->failed, &p->nfailed, &p->capfailed, id);
    lugri_persist_outcome_add(p, id, e ? e : EIO, op->tag);
    pthread_mutex_unlock(&p->mu);
    if (say)
        LOG_ERROR(p->log,
                  "state: session %u not written (%s: %s; %llu more refused since the last "
                  "report); the file it would replace stands; retried at every checkpoint, "
                  "reported at most every %d s",
                  id, what, strerror(e), (unsigned long long)more,
                  LUGRI_PERSIST_LOG_EVERY_MS / 1000);
}

void lugri_persist_wrote(lugri_persist *p)
{
    uint64_t missed = 0;
    pthread_mutex_lock(&p->mu);
    int say = lugri_log_limit_ok(&p->fail_log, &missed); /* after failures: said once */
    pthread_mutex_unlock(&p->mu);
    if (say)
        LOG_WARN(p->log, "state: writing again in %s (%llu writes refused since the last report)",
                 p->dir, (unsigned long long)missed);
}

/* Writes up to BATCH_FILES files: all written, each fsync'd, each renamed. */
static void s_write_batch(lugri_persist *p, lugri_persist_op *ops, size_t n)
{
    int fds[BATCH_FILES];
    char tmp[PATH_LEN], dst[PATH_LEN];
    for (size_t i = 0; i < n; i++) {
        fds[i] = -1;
        if (!ops[i].data || ops[i].id == 0) /* DIR/retry: s_write_ops writes it after these */
            continue;
        snprintf(tmp, sizeof tmp, "%s/%u.snap.tmp", p->sessions, ops[i].id);
        fds[i] = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
        if (fds[i] < 0 || lugri_fs_write_all(fds[i], ops[i].data, ops[i].len) != 0) {
            s_fail_id(p, &ops[i], "write");
            if (fds[i] >= 0)
                close(fds[i]);
            fds[i] = -1;
            unlink(tmp);
        }
    }
    for (size_t i = 0; i < n; i++)
        if (fds[i] >= 0 && fsync(fds[i]) != 0) {
            s_fail_id(p, &ops[i], "fsync");
            close(fds[i]);
            fds[i] = -1;
            snprintf(tmp, sizeof tmp, "%s/%u.snap.tmp", p->sessions, ops[i].id);
            unlink(tmp);
        }
    /* No syscall under the mutex (a rename can wait for the journal): a removal marks the id
     * under it first and then unlinks, so a rename that raced with it is seen afterwards
     * here, and this thread unlinks the file it brought back. */
    for (size_t i = 0; i < n; i++) {
        if (fds[i] < 0)
            continue;
        close(fds[i]);
        snprintf(tmp, sizeof tmp, "%s/%u.snap.tmp", p->sessions, ops[i].id);
        snprintf(dst, sizeof dst, "%s/%u.snap", p->sessions, ops[i].id);
        pthread_mutex_lock(&p->mu);
        int gone = ops[i].gone;
        pthread_mutex_unlock(&p->mu);
        if (gone) {
            unlink(tmp); /* destroyed meanwhile: its file must not come back */
            continue;
        }
        if (rename(tmp, dst) != 0) {
            s_fail_id(p, &ops[i], "rename");
            unlink(tmp);
            continue;
        }
        pthread_mutex_lock(&p->mu);
        gone = ops[i].gone;
        if (!gone) {
            p->st.files_written++;
            p->st.bytes_written += ops[i].len;
            lugri_persist_outcome_add(p, ops[i].id, 0, ops[i].tag);
        }
        pthread_mutex_unlock(&p->mu);
        if (gone)
            unlink(dst);
        lugri_persist_wrote(p);
    }
    pthread_mutex_lock(&p->mu);
    p->st.batches++;
    pthread_mutex_unlock(&p->mu);
}

/* Writes a taken queue in order, BATCH_FILES at a time; the same id twice in one batch would
 * share a temp file, so a later write of it ends the batch. */
static void s_write_ops(lugri_persist *p, lugri_persist_op *ops, size_t n)
{
    size_t i = 0;
    while (i < n) {
        size_t k = 0;
        while (i + k < n && k < BATCH_FILES) {
            int dup = 0;
            for (size_t j = 0; j < k && ops[i + k].data; j++)
                if (ops[i + j].data && ops[i + j].id == ops[i + k].id)
                    dup = 1;
            if (dup)
                break;
            k++;
        }
        s_write_batch(p, ops + i, k);
        i += k;
    }
    if (fsync(p->sessions_fd) != 0)
        LOG_ERROR(p->log, "state: fsync %s: %s", p->sessions, strerror(errno));
    /* the retry cache after the session files it was taken with: only its latest image */
    for (size_t j = n; j-- > 0;) {
        if (ops[j].id != 0 || !ops[j].data)
            continue;
        int bad = lugri_fs_replace(p->dir, "retry", ops[j].data, ops[j].len) != 0;
        int e = errno;
        uint64_t more = 0;
        pthread_mutex_lock(&p->mu);
        p->retry_failed = bad;
        int say = bad && lugri_persist_count_failure(p, &more); /* one line per interval */
        if (!bad)
            p->st.bytes_written += ops[j].len;
        pthread_mutex_unlock(&p->mu);
        if (say)
            LOG_ERROR(p->log,
                      "state: %s/retry not written (%s; %llu more refused since the last "
                      "report); written again at the next checkpoint, reported at most every "
                      "%d s",
                      p->dir, strerror(e), (unsigned long long)more,
                      LUGRI_PERSIST_LOG_EVERY_MS / 1000);
        else if (!bad)
            lugri_persist_wrote(p);
        break;
    }
    for (size_t j = 0; j < n; j++)
        free(ops[j].data);
}

void *lugri_persist_writer(void *arg)
{
    lugri_persist *p = arg;
    pthread_mutex_lock(&p->mu);
    for (;;) {
        while (p->nq == 0 && !p->stop)
            pthread_cond_wait(&p->wake, &p->mu);
        if (p->nq == 0 && p->stop)
            break;
        lugri_persist_op *ops = p->q;
        size_t n = p->nq;
        p->q = NULL;
        p->nq = p->capq = 0;
        p->busy = 1;
        p->hand = ops;
        p->nhand = n;
        pthread_mutex_unlock(&p->mu);
        double t0 = lugri_mono_ms();
        s_write_ops(p, ops, n);
        pthread_mutex_lock(&p->mu);
        p->hand = NULL;
        p->nhand = 0;
        p->st.writer_ms = lugri_mono_ms() - t0;
        p->busy = 0;
        if (p->nq == 0)
            pthread_cond_broadcast(&p->idle);
        pthread_mutex_unlock(&p->mu);
        free(ops);
        pthread_mutex_lock(&p->mu);
    }
    pthread_mutex_unlock(&p->mu);
    return NULL;
}
