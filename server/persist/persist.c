/* persist.c: see persist.h. The object (persist_internal.h): open and close, the id counter,
 * loading at start, the queue the writer thread (persist_writer.c) drains. File formats are in
 * persist_record.c, file operations in persist_files.c. */
#define _DEFAULT_SOURCE /* flock(): a lock per open file, so a second open in one process fails */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "lugre/error.h"
#include "persist_files.h"
#include "persist_internal.h"

int lugri_persist_check_dir(const char *dir, char *err, size_t errlen)
{
    if (!dir || !dir[0] || strlen(dir) > DIR_LEN - 16) {
        snprintf(err, errlen, "state dir: the path is empty or too long");
        return LUGRE_EINVAL;
    }
    char sub[DIR_LEN];
    if (lugri_fs_mkdir(dir, err, errlen) != LUGRE_OK || lugri_fs_probe(dir, err, errlen) != 0)
        return LUGRE_EINVAL;
    static const char *const folders[] = {"sessions", "corrupt"};
    for (size_t i = 0; i < 2; i++) {
        snprintf(sub, sizeof sub, "%s/%s", dir, folders[i]);
        if (lugri_fs_mkdir(sub, err, errlen) != LUGRE_OK || lugri_fs_probe(sub, err, errlen) != 0)
            return LUGRE_EINVAL;
    }
    return LUGRE_OK;
}

static void s_read_ids(lugri_persist *p)
{
    char path[PATH_LEN], err[160];
    snprintf(path, sizeof path, "%s/ids", p->dir);
    uint8_t *b;
    size_t n;
    if (lugri_fs_read(path, &b, &n, 4096) != 0) {
        p->ids_status = errno == ENOENT ? 0 : -1;
        if (p->ids_status < 0)
            LOG_WARN(p->log, "state: %s unreadable: %s", path, strerror(errno));
        return;
    }
    uint64_t v = 0;
    int rc = lugri_persist_ids_decode(b, n, &v, err, sizeof err);
    free(b);
    if (rc != LUGRE_OK) {
        p->ids_status = -1;
        char dst[PATH_LEN + 64];
        time_t now = time(NULL);
        struct tm tm;
        gmtime_r(&now, &tm);
        char stamp[32];
        strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &tm);
        snprintf(dst, sizeof dst, "%s/ids.%s", p->corrupt, stamp);
        LOG_ERROR(p->log, "state: %s rejected (%s); moved to %s", path, err, dst);
        if (rename(path, dst) == 0) {
            lugri_fs_fsync_dir(p->dir);
            lugri_fs_fsync_dir(p->corrupt);
        }
        return;
    }
    p->ids = v;
    p->ids_status = 1;
}

int lugri_persist_open(lugri_persist **out, const char *dir, const lugri_log *log, char *err,
                       size_t errlen)
{
    *out = NULL;
    if (!dir || !dir[0] || strlen(dir) > DIR_LEN - 16) {
        snprintf(err, errlen, "state dir: the path is empty or too long");
        return LUGRE_EINVAL;
    }
    if (sodium_init() < 0) {
        snprintf(err, errlen, "state dir: libsodium failed to initialise");
        return LUGRE_EINTERNAL;
    }
    lugri_persist *p = calloc(1, sizeof *p);
    if (!p)
        return LUGRE_ENOMEM;
    p->log = log;
    p->lock_fd = p->sessions_fd = -1;
    lugri_log_limit_init(&p->fail_log, LUGRI_PERSIST_LOG_EVERY_MS);
    snprintf(p->dir, sizeof p->dir, "%s", dir);
    snprintf(p->sessions, sizeof p->sessions, "%s/sessions", dir);
    snprintf(p->corrupt, sizeof p->corrupt, "%s/corrupt", dir);
    pthread_mutex_init(&p->mu, NULL);
    pthread_cond_init(&p->wake, NULL);
    pthread_cond_init(&p->idle, NULL);
    int rc = lugri_persist_check_dir(dir, err, errlen);
    if (rc != LUGRE_OK) {
        lugri_persist_close(&p);
        return rc;
    }
    char path[PATH_LEN];
    snprintf(path, sizeof path, "%s/lock", dir);
    p->lock_fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0600);
    if (p->lock_fd < 0 || flock(p->lock_fd, LOCK_EX | LOCK_NB) != 0) {
        int e = errno;
        snprintf(err, errlen, "state dir %s: %s", dir,
                 e == EWOULDBLOCK ? "in use by another lugred (DIR/lock is held)" : strerror(e));
        lugri_persist_close(&p);
        return LUGRE_EIO;
    }
    p->sessions_fd = open(p->sessions, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (p->sessions_fd < 0) {
        snprintf(err, errlen, "state dir: %s: %s", p->sessions, strerror(errno));
        lugri_persist_close(&p);
        return LUGRE_EIO;
    }
    s_read_ids(p);
    if (pthread_create(&p->writer, NULL, lugri_persist_writer, p) != 0) {
        snprintf(err, errlen, "state dir: cannot start the writer thread");
        lugri_persist_close(&p);
        return LUGRE_ENOMEM;
    }
    p->writer_started = 1;
    *out = p;
    return LUGRE_OK;
}

void lugri_persist_close(lugri_persist **pp)
{
    if (!pp || !*pp)
        return;
    lugri_persist *p = *pp;
    if (p->writer_started) {
        pthread_mutex_lock(&p->mu);
        p->stop = 1;
        pthread_cond_signal(&p->wake);
        pthread_mutex_unlock(&p->mu);
        pthread_join(p->writer, NULL);
    }
    for (size_t i = 0; i < p->nq; i++)
        free(p->q[i].data);
    free(p->q);
    free(p->failed);
    free(p->outs);
    if (p->sessions_fd >= 0)
        close(p->sessions_fd);
    if (p->lock_fd >= 0)
        close(p->lock_fd); /* releases the lock */
    pthread_mutex_destroy(&p->mu);
    pthread_cond_destroy(&p->wake);
    pthread_cond_destroy(&p->idle);
    free(p);
    *pp = NULL;
}

const char *lugri_persist_dir(const lugri_persist *p)
{
    return p->dir;
}

/* ---- ids ------------------------------------------------------------------------------ */

uint64_t lugri_persist_ids(const lugri_persist *p, int *status)
{
    if (status)
        *status = p->ids_status;
    return p->ids_status == 1 ? p->ids : 0;
}

int lugri_persist_write_ids(lugri_persist *p, uint64_t next_id, char *err, size_t errlen)
{
    uint8_t file[LUGRI_PERSIST_IDS_FILE];
    if (lugri_persist_ids_encode(next_id, file) != LUGRE_OK) {
        snprintf(err, errlen, "state: encoding %s/ids failed", p->dir);
        return LUGRE_EINTERNAL;
    }
    if (lugri_fs_replace(p->dir, "ids", file, sizeof file) != 0) {
        snprintf(err, errlen, "state: writing %s/ids: %s", p->dir, strerror(errno));
        /* counted, and marks the disk failing, but the caller logs it (checkpoint.c, with its
         * own interval): this takes no slot from the session files' log line */
        pthread_mutex_lock(&p->mu);
        p->st.write_errors++;
        lugri_log_limit_mark(&p->fail_log);
        pthread_mutex_unlock(&p->mu);
        return LUGRE_EIO;
    }
    lugri_persist_wrote(p);
    return LUGRE_OK;
}

/* ---- loading -------------------------------------------------------------------------- */

/* 1 when name is "<id>.snap" with id in 1..UINT32_MAX written without leading zeros. */
static int s_parse_name(const char *name, uint32_t *id)
{
    const char *dot = strchr(name, '.');
    size_t digits = dot ? (size_t)(dot - name) : 0;
    if (digits == 0 || digits > 10 || strcmp(dot, ".snap") != 0 || name[0] == '0')
        return 0;
    uint64_t v = 0;
    for (size_t i = 0; i < digits; i++) {
        if (name[i] < '0' || name[i] > '9')
            return 0;
        v = v * 10 + (uint64_t)(name[i] - '0');
    }
    if (v == 0 || v > UINT32_MAX)
        return 0;
    *id = (uint32_t)v;
    return 1;
}

static int s_has_suffix(const char *s, const char *suffix)
{
    size_t n = strlen(s), k = strlen(suffix);
    return n >= k && strcmp(s + n - k, suffix) == 0;
}

uint32_t lugri_persist_max_name_id(const lugri_persist *p)
{
    DIR *d = opendir(p->sessions);
    uint32_t max = 0, id;
    struct dirent *e;
    while (d && (e = readdir(d)))
        if (s_parse_name(e->d_name, &id) && id > max)
            max = id;
    if (d)
        closedir(d);
    return max;
}

int lugri_persist_quarantine(lugri_persist *p, const char *name, const char *why)
{
    char src[PATH_LEN], dst[PATH_LEN + 64], stamp[48];
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    struct tm tm;
    gmtime_r(&ts.tv_sec, &tm);
    size_t k = strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%S", &tm);
    snprintf(stamp + k, sizeof stamp - k, ".%03ldZ", ts.tv_nsec / 1000000);
    snprintf(src, sizeof src, "%s/%s", p->sessions, name);
    snprintf(dst, sizeof dst, "%s/%s.%s", p->corrupt, name, stamp);
    for (int i = 1; access(dst, F_OK) == 0 && i < 1000; i++) /* never overwrite an earlier one */
        snprintf(dst, sizeof dst, "%s/%s.%s-%d", p->corrupt, name, stamp, i);
    if (rename(src, dst) != 0) {
        LOG_ERROR(p->log, "state: %s rejected (%s) and could not be moved aside: %s", src, why,
                  strerror(errno));
        return LUGRE_EIO;
    }
    LOG_ERROR(p->log, "state: %s rejected (%s); moved to %s", src, why, dst);
    lugri_fs_fsync_dir(p->sessions);
    lugri_fs_fsync_dir(p->corrupt);
    return LUGRE_OK;
}

/* Session files in id order (what a budget smaller than the directory loads is the oldest
 * sessions, the same at every start); other names after them. */
static int s_by_id(const void *a, const void *b)
{
    const char *x = *(const char *const *)a, *y = *(const char *const *)b;
    uint32_t i = 0, j = 0;
    int px = s_parse_name(x, &i), py = s_parse_name(y, &j);
    if (px != py)
        return py - px;
    if (px && i != j)
        return (i > j) - (i < j);
    return strcmp(x, y);
}

int lugri_persist_load(lugri_persist *p, lugri_persist_load_fn fn, void *ud,
                       lugri_persist_load_stats *st)
{
    memset(st, 0, sizeof *st);
    DIR *d = opendir(p->sessions);
    if (!d) {
        LOG_ERROR(p->log, "state: %s: %s", p->sessions, strerror(errno));
        return LUGRE_EIO;
    }
    /* names first: quarantining renames entries, which readdir need not survive */
    char **names = NULL;
    size_t n = 0, cap = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.')
            continue;
        if (n == cap) {
            size_t nc = cap ? cap * 2 : 64;
            char **nn = realloc(names, nc * sizeof *nn);
            if (!nn)
                break;
            names = nn;
            cap = nc;
        }
        if (!(names[n] = strdup(e->d_name)))
            break;
        n++;
    }
    closedir(d);
    if (n > 1)
        qsort(names, n, sizeof *names, s_by_id);
    for (size_t i = 0; i < n; i++) {
        const char *name = names[i];
        char path[PATH_LEN], err[256];
        snprintf(path, sizeof path, "%s/%s", p->sessions, name);
        uint32_t id;
        if (s_has_suffix(name, ".tmp")) { /* a write the crash interrupted: the old file stands */
            unlink(path);
            st->leftovers++;
            LOG_INFO(p->log, "state: removed %s, an unfinished write", path);
            continue;
        }
        if (!s_parse_name(name, &id)) {
            LOG_WARN(p->log, "state: %s is not <id>.snap: left alone", path);
            continue;
        }
        uint8_t *buf;
        size_t len;
        if (lugri_fs_read(path, &buf, &len, LUGRI_PERSIST_MAX_FILE) != 0) {
            snprintf(err, sizeof err, "unreadable: %s", strerror(errno));
            if (errno == EFBIG) {
                lugri_persist_quarantine(p, name, "larger than any session file");
                st->corrupt++;
            } else {
                LOG_ERROR(p->log, "state: %s %s; left in place", path, err);
                st->skipped++;
            }
            continue;
        }
        err[0] = '\0';
        int rc = fn(ud, id, buf, len, err, sizeof err);
        free(buf);
        if (rc == LUGRE_OK) {
            st->loaded++;
        } else if (rc == LUGRE_EINVAL) {
            lugri_persist_quarantine(p, name, err[0] ? err : "invalid");
            st->corrupt++;
        } else {
            LOG_ERROR(p->log, "state: %s not restored (%s: %s); left in place", path,
                      lugre_strerror(rc), err);
            st->skipped++;
        }
    }
    for (size_t i = 0; i < n; i++)
        free(names[i]);
    free(names);
    if (st->corrupt || st->leftovers)
        lugri_fs_fsync_dir(p->sessions);
    return LUGRE_OK;
}

/* ---- queue ---------------------------------------------------------------------------- */

int lugri_persist_put(lugri_persist *p, uint32_t id, uint8_t *data, size_t len)
{
    return lugri_persist_put_tagged(p, id, 0, data, len);
}

void lugri_persist_outcome_add(lugri_persist *p, uint32_t id, int err, uint64_t tag)
{
    if (p->nouts == p->capouts) {
        size_t nc = p->capouts ? p->capouts * 2 : 64;
        lugri_persist_outcome *no = realloc(p->outs, nc * sizeof *no);
        if (!no)
            return; /* the session keeps the state it had: said at the next outcome */
        p->outs = no;
        p->capouts = nc;
    }
    p->outs[p->nouts++] = (lugri_persist_outcome){.id = id, .err = err, .tag = tag};
}

size_t lugri_persist_outcomes(lugri_persist *p, lugri_persist_outcome *out, size_t cap)
{
    pthread_mutex_lock(&p->mu);
    size_t n = p->nouts < cap ? p->nouts : cap;
    if (n) {
        memcpy(out, p->outs, n * sizeof *out);
        memmove(p->outs, p->outs + n, (p->nouts - n) * sizeof *p->outs);
        p->nouts -= n;
    }
    pthread_mutex_unlock(&p->mu);
    return n;
}

int lugri_persist_put_tagged(lugri_persist *p, uint32_t id, uint64_t tag, uint8_t *data, size_t len)
{
    pthread_mutex_lock(&p->mu);
    if (p->nq == p->capq) {
        size_t nc = p->capq ? p->capq * 2 : 64;
        lugri_persist_op *nq = realloc(p->q, nc * sizeof *nq);
        if (!nq) {
            pthread_mutex_unlock(&p->mu);
            free(data);
            return LUGRE_ENOMEM;
        }
        p->q = nq;
        p->capq = nc;
    }
    p->q[p->nq++] = (lugri_persist_op){.id = id, .data = data, .len = len, .tag = tag};
    pthread_cond_signal(&p->wake);
    pthread_mutex_unlock(&p->mu);
    return LUGRE_OK;
}

int lugri_persist_remove(lugri_persist *p, uint32_t id)
{
    char path[PATH_LEN];
    snprintf(path, sizeof path, "%s/%u.snap", p->sessions, id);
    int rc = LUGRE_OK;
    pthread_mutex_lock(&p->mu);
    /* mark its writes in the writer's hands: it looks before and after each rename. A mark in
     * place, not a list of removed ids, so that a removal cannot fail for want of memory */
    for (size_t i = 0; i < p->nhand; i++)
        if (p->hand[i].id == id)
            p->hand[i].gone = 1;
    /* drop its queued writes: the writer has not taken them yet */
    for (size_t i = 0; i < p->nq; i++)
        if (p->q[i].id == id && p->q[i].data) {
            free(p->q[i].data);
            p->q[i].data = NULL;
        }
    pthread_mutex_unlock(&p->mu);
    int removed = unlink(path) == 0;
    if (!removed && errno != ENOENT) {
        LOG_ERROR(p->log, "state: unlink %s: %s", path, strerror(errno));
        rc = LUGRE_EIO;
    }
    pthread_mutex_lock(&p->mu);
    p->st.removed += removed;
    pthread_mutex_unlock(&p->mu);
    if (removed) /* the folder's fsync comes with the writer's next round: an empty op asks */
        (void)lugri_persist_put(p, 0, NULL, 0);
    return rc;
}

int lugri_persist_put_retry(lugri_persist *p, const uint8_t *payload, size_t plen)
{
    uint8_t *file;
    size_t len;
    int rc = lugri_persist_retry_encode(payload, plen, &file, &len);
    if (rc != LUGRE_OK)
        return rc;
    return lugri_persist_put(p, 0, file, len);
}

int lugri_persist_retry_failed(lugri_persist *p)
{
    pthread_mutex_lock(&p->mu);
    int f = p->retry_failed;
    p->retry_failed = 0;
    pthread_mutex_unlock(&p->mu);
    return f;
}

int lugri_persist_read_retry(lugri_persist *p, uint8_t **file, const uint8_t **payload,
                             size_t *plen)
{
    *file = NULL;
    *payload = NULL;
    *plen = 0;
    char path[PATH_LEN], err[160];
    snprintf(path, sizeof path, "%s/retry", p->dir);
    uint8_t *b;
    size_t n;
    if (lugri_fs_read(path, &b, &n, LUGRI_PERSIST_HEADER + LUGRI_PERSIST_MAX_RETRY) != 0) {
        if (errno == ENOENT)
            return 0;
        snprintf(err, sizeof err, "unreadable: %s", strerror(errno));
    } else {
        if (lugri_persist_retry_decode(b, n, payload, plen, err, sizeof err) == LUGRE_OK) {
            *file = b;
            return 1;
        }
        free(b);
    }
    lugri_persist_reject_retry(p, err);
    return -1;
}

void lugri_persist_reject_retry(lugri_persist *p, const char *why)
{
    char path[PATH_LEN], dst[PATH_LEN + 64], stamp[32];
    snprintf(path, sizeof path, "%s/retry", p->dir);
    time_t now = time(NULL);
    struct tm tm;
    gmtime_r(&now, &tm);
    strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &tm);
    snprintf(dst, sizeof dst, "%s/retry.%s", p->corrupt, stamp);
    LOG_ERROR(p->log,
              "state: %s rejected (%s); moved to %s: retries of requests before the "
              "restart are not recognised",
              path, why, dst);
    if (rename(path, dst) == 0) {
        lugri_fs_fsync_dir(p->dir);
        lugri_fs_fsync_dir(p->corrupt);
    }
}

int lugri_persist_busy(lugri_persist *p)
{
    pthread_mutex_lock(&p->mu);
    int b = p->busy || p->nq > 0;
    pthread_mutex_unlock(&p->mu);
    return b;
}

void lugri_persist_drain(lugri_persist *p)
{
    pthread_mutex_lock(&p->mu);
    while (p->busy || p->nq > 0)
        pthread_cond_wait(&p->idle, &p->mu);
    pthread_mutex_unlock(&p->mu);
}

size_t lugri_persist_failed(lugri_persist *p, uint32_t *ids, size_t cap)
{
    pthread_mutex_lock(&p->mu);
    size_t n = p->nfailed < cap ? p->nfailed : cap;
    if (n)
        memcpy(ids, p->failed + p->nfailed - n, n * sizeof *ids);
    p->nfailed -= n;
    pthread_mutex_unlock(&p->mu);
    return n;
}

void lugri_persist_stats_get(lugri_persist *p, lugri_persist_stats *out)
{
    pthread_mutex_lock(&p->mu);
    *out = p->st;
    pthread_mutex_unlock(&p->mu);
}
