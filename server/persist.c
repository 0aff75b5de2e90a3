/* persist.c: see persist.h. The writer thread owns nothing but its queue: the loop hands it
 * finished file images and asks it to drain. A removal is done by the caller: it leaves a
 * tombstone (under the mutex) and unlinks; the writer checks for a tombstone before and after
 * each rename, so a write still in hand cannot bring a removed file back. The mutex is never
 * held across a syscall. */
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
#include "persist.h"

#define PATH_LEN    4096 /* any path built below */
#define DIR_LEN     3072 /* the folders kept; checked at open */
#define BATCH_FILES 128  /* files written before they are fsync'd and renamed together */

static const unsigned char s_magic_sess[8] = {'L', 'U', 'G', 'R', 'S', 'E', 'S', 'S'};
static const unsigned char s_magic_ids[8] = {'L', 'U', 'G', 'R', 'N', 'X', 'I', 'D'};

/* ---- the frame ------------------------------------------------------------------------ */

typedef struct s_buf {
    uint8_t *p;
    size_t cap, pos;
    int bad;
} s_buf;

static void s_put(s_buf *b, const void *v, size_t n)
{
    if (b->bad || n > b->cap - b->pos) {
        b->bad = 1;
        return;
    }
    if (n)
        memcpy(b->p + b->pos, v, n);
    b->pos += n;
}

static void s_put_u64(s_buf *b, uint64_t v)
{
    uint8_t x[8];
    for (int i = 0; i < 8; i++)
        x[i] = (uint8_t)(v >> (8 * i));
    s_put(b, x, 8);
}

static void s_put_u32(s_buf *b, uint32_t v)
{
    uint8_t x[4];
    for (int i = 0; i < 4; i++)
        x[i] = (uint8_t)(v >> (8 * i));
    s_put(b, x, 4);
}

static void s_put_bytes(s_buf *b, const void *v, size_t n)
{
    if (n > UINT32_MAX) {
        b->bad = 1;
        return;
    }
    s_put_u32(b, (uint32_t)n);
    s_put(b, v, n);
}

static const uint8_t *s_get(s_buf *b, size_t n)
{
    if (b->bad || n > b->cap - b->pos) {
        b->bad = 1;
        return NULL;
    }
    const uint8_t *p = b->p + b->pos;
    b->pos += n;
    return p;
}

static uint64_t s_get_u64(s_buf *b)
{
    const uint8_t *x = s_get(b, 8);
    uint64_t v = 0;
    for (int i = 0; x && i < 8; i++)
        v |= (uint64_t)x[i] << (8 * i);
    return v;
}

static uint32_t s_get_u32(s_buf *b)
{
    const uint8_t *x = s_get(b, 4);
    uint32_t v = 0;
    for (int i = 0; x && i < 4; i++)
        v |= (uint32_t)x[i] << (8 * i);
    return v;
}

/* Length-prefixed bytes of at most max. */
static const uint8_t *s_get_bytes(s_buf *b, size_t max, size_t *n)
{
    uint32_t len = s_get_u32(b);
    *n = 0;
    if (b->bad || len > max) {
        b->bad = 1;
        return NULL;
    }
    *n = len;
    return s_get(b, len);
}

static void s_checksum(const uint8_t *file, size_t len, uint8_t out[32])
{
    crypto_generichash_state st;
    crypto_generichash_init(&st, NULL, 0, 32);
    crypto_generichash_update(&st, file, 16);
    crypto_generichash_update(&st, file + LUGRE_PERSIST_HEADER, len - LUGRE_PERSIST_HEADER);
    crypto_generichash_final(&st, out, 32);
}

/* Frames a payload of plen bytes that the caller wrote at file + LUGRE_PERSIST_HEADER. */
static void s_seal(uint8_t *file, const unsigned char magic[8], size_t plen)
{
    s_buf h = {.p = file, .cap = 16};
    s_put(&h, magic, 8);
    s_put_u32(&h, LUGRE_PERSIST_FORMAT);
    s_put_u32(&h, (uint32_t)plen);
    s_checksum(file, LUGRE_PERSIST_HEADER + plen, file + 16);
}

#define FAIL(...)                                                                                  \
    do {                                                                                           \
        snprintf(err, errlen, __VA_ARGS__);                                                        \
        return LUGRE_EINVAL;                                                                       \
    } while (0)

/* Checks the frame; on success *payload describes the payload and *version_out (when not
 * NULL) is the file's format version. */
static int s_open_frame(const uint8_t *buf, size_t len, const unsigned char magic[8],
                        const char *what, s_buf *payload, uint32_t *version_out, char *err,
                        size_t errlen)
{
    if (!buf || len < LUGRE_PERSIST_HEADER)
        FAIL("%s: %zu bytes is shorter than its header", what, len);
    if (memcmp(buf, magic, 8) != 0)
        FAIL("%s: bad magic", what);
    s_buf h = {.p = (uint8_t *)buf, .cap = 16, .pos = 8};
    uint32_t version = s_get_u32(&h);
    uint32_t plen = s_get_u32(&h);
    if (version < 1 || version > LUGRE_PERSIST_FORMAT)
        FAIL("%s: format version %u, this daemon reads 1 to %u", what, version,
             LUGRE_PERSIST_FORMAT);
    if ((size_t)plen != len - LUGRE_PERSIST_HEADER)
        FAIL("%s: payload length %u but %zu bytes follow the header", what, plen,
             len - LUGRE_PERSIST_HEADER);
    if (sodium_init() < 0)
        FAIL("%s: libsodium failed to initialise", what);
    uint8_t sum[32];
    s_checksum(buf, len, sum);
    if (sodium_memcmp(sum, buf + 16, 32) != 0)
        FAIL("%s: checksum mismatch (corrupted)", what);
    *payload = (s_buf){.p = (uint8_t *)buf + LUGRE_PERSIST_HEADER, .cap = plen};
    if (version_out)
        *version_out = version;
    return LUGRE_OK;
}

int lugre_persist_encode(const lugre_persist_record *r, uint8_t **out, size_t *len)
{
    *out = NULL;
    *len = 0;
    size_t klen = strnlen(r->client, sizeof r->client);
    size_t olen = strnlen(r->owner, sizeof r->owner);
    if (sodium_init() < 0)
        return LUGRE_EINTERNAL;
    if (klen > LUGRE_PERSIST_MAX_KEY || olen > LUGRE_PERSIST_MAX_KEY ||
        r->last_len > LUGRE_PERSIST_MAX_REPLY || r->snapshot_len > LUGRE_PERSIST_MAX_FILE / 2)
        return LUGRE_EINVAL;
    size_t cap = LUGRE_PERSIST_HEADER + 128 + klen + olen + r->last_len + r->snapshot_len;
    uint8_t *file = calloc(1, cap);
    if (!file)
        return LUGRE_ENOMEM;
    s_buf b = {.p = file + LUGRE_PERSIST_HEADER, .cap = cap - LUGRE_PERSIST_HEADER};
    s_put_u32(&b, r->id);
    s_put_u64(&b, r->created_ms);
    s_put_u64(&b, r->last_used_ms);
    s_put_u64(&b, r->requests);
    s_put_u64(&b, r->errors);
    s_put_u64(&b, r->next_seq);
    s_put_u32(&b, r->dec_phase);
    s_put_u32(&b, r->run);
    s_put_u64(&b, r->run_target);
    s_put_bytes(&b, r->client, klen);
    s_put_bytes(&b, r->owner, olen);
    s_put_u32(&b, r->has_last ? 1u : 0u);
    s_put_u64(&b, r->last_request_id);
    s_put_u64(&b, r->last_expected);
    s_put_u64(&b, r->last_client_id);
    s_put_bytes(&b, r->last_reply, r->has_last ? r->last_len : 0);
    s_put_bytes(&b, r->snapshot, r->snapshot_len);
    if (b.bad) {
        free(file);
        return LUGRE_EINTERNAL;
    }
    s_seal(file, s_magic_sess, b.pos);
    *out = file;
    *len = LUGRE_PERSIST_HEADER + b.pos;
    return LUGRE_OK;
}

int lugre_persist_decode(const uint8_t *buf, size_t len, lugre_persist_record *r, char *err,
                         size_t errlen)
{
    s_buf b;
    uint32_t version;
    if (s_open_frame(buf, len, s_magic_sess, "session file", &b, &version, err, errlen) != LUGRE_OK)
        return LUGRE_EINVAL;
    lugre_persist_record x;
    memset(&x, 0, sizeof x);
    x.id = s_get_u32(&b);
    x.created_ms = s_get_u64(&b);
    x.last_used_ms = s_get_u64(&b);
    x.requests = s_get_u64(&b);
    x.errors = s_get_u64(&b);
    x.next_seq = s_get_u64(&b);
    x.dec_phase = s_get_u32(&b);
    x.run = s_get_u32(&b);
    x.run_target = s_get_u64(&b);
    size_t klen;
    const uint8_t *key = s_get_bytes(&b, LUGRE_PERSIST_MAX_KEY, &klen);
    size_t olen;
    const uint8_t *owner = s_get_bytes(&b, LUGRE_PERSIST_MAX_KEY, &olen);
    x.has_last = s_get_u32(&b);
    x.last_request_id = s_get_u64(&b);
    x.last_expected = s_get_u64(&b);
    x.last_client_id = version >= 2 ? s_get_u64(&b) : 0;
    x.last_reply = s_get_bytes(&b, LUGRE_PERSIST_MAX_REPLY, &x.last_len);
    x.snapshot = s_get_bytes(&b, LUGRE_PERSIST_MAX_FILE, &x.snapshot_len);
    if (b.bad)
        FAIL("session file: payload is malformed");
    if (b.pos != b.cap)
        FAIL("session file: %zu stray bytes after the payload", b.cap - b.pos);
    if (x.id == 0)
        FAIL("session file: session id 0");
    if (x.run > 2)
        FAIL("session file: run kind %u is unknown", x.run);
    if (x.has_last > 1 || (!x.has_last && x.last_len))
        FAIL("session file: a cached reply without its flag");
    if ((klen && memchr(key, '\0', klen)) || (olen && memchr(owner, '\0', olen)))
        FAIL("session file: a NUL inside a key");
    if (klen)
        memcpy(x.client, key, klen);
    x.client[klen] = '\0';
    if (olen)
        memcpy(x.owner, owner, olen);
    x.owner[olen] = '\0';
    *r = x;
    return LUGRE_OK;
}

/* ---- the object ----------------------------------------------------------------------- */

typedef struct s_op {
    uint32_t id; /* 0: fsync the folder only (after a removal) */
    uint8_t *data;
    size_t len;
} s_op;

struct lugre_persist {
    char dir[DIR_LEN], sessions[DIR_LEN], corrupt[DIR_LEN];
    const lugre_log *log;
    int lock_fd, sessions_fd;
    uint64_t ids;
    int ids_status;
    pthread_t writer;
    int writer_started;
    pthread_mutex_t mu;
    pthread_cond_t wake, idle;
    /* under mu */
    s_op *q;
    size_t nq, capq;
    int busy, stop;
    uint32_t *tomb; /* removed while a write of them may be in hand */
    size_t ntomb, captomb;
    uint32_t *failed;
    size_t nfailed, capfailed;
    lugre_persist_stats st;
    /* a failing disk is logged once per LUGRE_PERSIST_LOG_EVERY_MS, not once per file */
    double fail_logged_ms;    /* when the last such line went out; 0: none since writes worked */
    uint64_t fail_unlogged;   /* failures since that line */
    int failing;              /* the last write failed: the next one that works says so */
};

static int s_push_u32(uint32_t **v, size_t *n, size_t *cap, uint32_t x)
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

static double s_mono_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

static int s_fsync_dir(const char *path)
{
    int fd = open(path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
        return -1;
    int rc = fsync(fd);
    close(fd);
    return rc;
}

static int s_write_all(int fd, const uint8_t *p, size_t n)
{
    while (n > 0) {
        ssize_t k = write(fd, p, n);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0)
            return -1;
        p += k;
        n -= (size_t)k;
    }
    return 0;
}

/* The one-file path: temp, fsync, rename, fsync the folder. */
static int s_replace_file(const char *folder, const char *name, const uint8_t *data, size_t len)
{
    char tmp[PATH_LEN], dst[PATH_LEN];
    snprintf(tmp, sizeof tmp, "%s/%s.tmp", folder, name);
    snprintf(dst, sizeof dst, "%s/%s", folder, name);
    int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (fd < 0)
        return -1;
    if (s_write_all(fd, data, len) != 0 || fsync(fd) != 0) {
        close(fd);
        unlink(tmp);
        return -1;
    }
    close(fd);
    if (rename(tmp, dst) != 0) {
        unlink(tmp);
        return -1;
    }
    return s_fsync_dir(folder);
}

static int s_read_file(const char *path, uint8_t **out, size_t *len, size_t max)
{
    *out = NULL;
    *len = 0;
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return -1;
    struct stat sb;
    if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode) || (uint64_t)sb.st_size > max) {
        close(fd);
        errno = EFBIG;
        return -1;
    }
    size_t n = (size_t)sb.st_size;
    uint8_t *b = malloc(n ? n : 1);
    size_t got = 0;
    while (b && got < n) {
        ssize_t k = read(fd, b + got, n - got);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0)
            break;
        got += (size_t)k;
    }
    close(fd);
    if (!b)
        return -1;
    *out = b;
    *len = got; /* a file that shrank while read is simply shorter: its checks fail */
    return 0;
}

/* ---- the writer ----------------------------------------------------------------------- */

static int s_tombstoned(const lugre_persist *p, uint32_t id)
{
    for (size_t i = 0; i < p->ntomb; i++)
        if (p->tomb[i] == id)
            return 1;
    return 0;
}

/* Counts a refused write (under mu) and tells whether to log it: the first failure and then
 * one line per LUGRE_PERSIST_LOG_EVERY_MS, with the count of those in between. */
static int s_count_failure(lugre_persist *p, uint64_t *unlogged)
{
    double now = s_mono_ms();
    p->st.write_errors++;
    p->failing = 1;
    p->fail_unlogged++;
    if (p->fail_logged_ms > 0 && now - p->fail_logged_ms < LUGRE_PERSIST_LOG_EVERY_MS)
        return 0;
    p->fail_logged_ms = now;
    *unlogged = p->fail_unlogged - 1;
    p->fail_unlogged = 0;
    return 1;
}

/* A write that worked after failures: one line saying so (under mu; logged by the caller). */
static int s_count_success(lugre_persist *p, uint64_t *unlogged)
{
    if (!p->failing)
        return 0;
    p->failing = 0;
    p->fail_logged_ms = 0;
    *unlogged = p->fail_unlogged;
    p->fail_unlogged = 0;
    return 1;
}

static void s_fail_id(lugre_persist *p, uint32_t id, const char *what)
{
    int e = errno;
    uint64_t more = 0;
    pthread_mutex_lock(&p->mu);
    int say = s_count_failure(p, &more);
    (void)s_push_u32(&p->failed, &p->nfailed, &p->capfailed, id);
    pthread_mutex_unlock(&p->mu);
    if (say)
        LOG_ERROR(p->log,
                  "state: session %u not written (%s: %s; %llu more refused since the last "
                  "report); the file it would replace stands; retried at every checkpoint, "
                  "reported at most every %d s",
                  id, what, strerror(e), (unsigned long long)more,
                  LUGRE_PERSIST_LOG_EVERY_MS / 1000);
}

static void s_wrote(lugre_persist *p)
{
    uint64_t missed = 0;
    pthread_mutex_lock(&p->mu);
    int say = s_count_success(p, &missed);
    pthread_mutex_unlock(&p->mu);
    if (say)
        LOG_WARN(p->log, "state: writing again in %s (%llu writes refused since the last report)",
                 p->dir, (unsigned long long)missed);
}

/* Writes up to BATCH_FILES files: all written, each fsync'd, each renamed. */
static void s_write_batch(lugre_persist *p, s_op *ops, size_t n)
{
    int fds[BATCH_FILES];
    char tmp[PATH_LEN], dst[PATH_LEN];
    for (size_t i = 0; i < n; i++) {
        fds[i] = -1;
        if (!ops[i].data)
            continue;
        snprintf(tmp, sizeof tmp, "%s/%u.snap.tmp", p->sessions, ops[i].id);
        fds[i] = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
        if (fds[i] < 0 || s_write_all(fds[i], ops[i].data, ops[i].len) != 0) {
            s_fail_id(p, ops[i].id, "write");
            if (fds[i] >= 0)
                close(fds[i]);
            fds[i] = -1;
            unlink(tmp);
        }
    }
    for (size_t i = 0; i < n; i++)
        if (fds[i] >= 0 && fsync(fds[i]) != 0) {
            s_fail_id(p, ops[i].id, "fsync");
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
        int gone = s_tombstoned(p, ops[i].id);
        pthread_mutex_unlock(&p->mu);
        if (gone) {
            unlink(tmp); /* destroyed meanwhile: its file must not come back */
            continue;
        }
        if (rename(tmp, dst) != 0) {
            s_fail_id(p, ops[i].id, "rename");
            unlink(tmp);
            continue;
        }
        pthread_mutex_lock(&p->mu);
        gone = s_tombstoned(p, ops[i].id);
        if (!gone) {
            p->st.files_written++;
            p->st.bytes_written += ops[i].len;
        }
        pthread_mutex_unlock(&p->mu);
        if (gone)
            unlink(dst);
        s_wrote(p);
    }
    pthread_mutex_lock(&p->mu);
    p->st.batches++;
    pthread_mutex_unlock(&p->mu);
}

/* Writes a taken queue in order, BATCH_FILES at a time; the same id twice in one batch would
 * share a temp file, so a later write of it ends the batch. */
static void s_write_ops(lugre_persist *p, s_op *ops, size_t n)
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
    for (size_t j = 0; j < n; j++)
        free(ops[j].data);
}

static void *s_writer(void *arg)
{
    lugre_persist *p = arg;
    pthread_mutex_lock(&p->mu);
    for (;;) {
        while (p->nq == 0 && !p->stop)
            pthread_cond_wait(&p->wake, &p->mu);
        if (p->nq == 0 && p->stop)
            break;
        s_op *ops = p->q;
        size_t n = p->nq;
        p->q = NULL;
        p->nq = p->capq = 0;
        p->busy = 1;
        pthread_mutex_unlock(&p->mu);
        double t0 = s_mono_ms();
        s_write_ops(p, ops, n);
        free(ops);
        pthread_mutex_lock(&p->mu);
        p->st.writer_ms = s_mono_ms() - t0;
        p->busy = 0;
        if (p->nq == 0) {
            p->ntomb = 0; /* nothing in hand any more that a tombstone could stop */
            pthread_cond_broadcast(&p->idle);
        }
    }
    pthread_mutex_unlock(&p->mu);
    return NULL;
}

/* ---- open, close ---------------------------------------------------------------------- */

static int s_mkdir(const char *path, char *err, size_t errlen)
{
    if (mkdir(path, 0700) == 0 || errno == EEXIST) {
        struct stat sb;
        if (stat(path, &sb) == 0 && S_ISDIR(sb.st_mode))
            return LUGRE_OK;
        errno = ENOTDIR;
    }
    snprintf(err, errlen, "state dir: %s: %s", path, strerror(errno));
    return LUGRE_EIO;
}

/* 0 when a file can be made in folder (made and removed again); a full disk counts as
 * writable (it is a fault the daemon rides out, not a wrong setting). */
static int s_probe(const char *folder, char *err, size_t errlen)
{
    char path[PATH_LEN];
    snprintf(path, sizeof path, "%s/.probe-%ld", folder, (long)getpid());
    int fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd < 0 && errno != ENOSPC && errno != EDQUOT && errno != EEXIST) {
        snprintf(err, errlen, "state dir %s is not writable: %s", folder, strerror(errno));
        return -1;
    }
    if (fd >= 0)
        close(fd);
    unlink(path);
    return 0;
}

int lugre_persist_check_dir(const char *dir, char *err, size_t errlen)
{
    if (!dir || !dir[0] || strlen(dir) > DIR_LEN - 16) {
        snprintf(err, errlen, "state dir: the path is empty or too long");
        return LUGRE_EINVAL;
    }
    char sub[DIR_LEN];
    if (s_mkdir(dir, err, errlen) != LUGRE_OK || s_probe(dir, err, errlen) != 0)
        return LUGRE_EINVAL;
    static const char *const folders[] = {"sessions", "corrupt"};
    for (size_t i = 0; i < 2; i++) {
        snprintf(sub, sizeof sub, "%s/%s", dir, folders[i]);
        if (s_mkdir(sub, err, errlen) != LUGRE_OK || s_probe(sub, err, errlen) != 0)
            return LUGRE_EINVAL;
    }
    return LUGRE_OK;
}

static void s_read_ids(lugre_persist *p)
{
    char path[PATH_LEN], err[160];
    snprintf(path, sizeof path, "%s/ids", p->dir);
    uint8_t *b;
    size_t n;
    if (s_read_file(path, &b, &n, 4096) != 0) {
        p->ids_status = errno == ENOENT ? 0 : -1;
        if (p->ids_status < 0)
            LOG_WARN(p->log, "state: %s unreadable: %s", path, strerror(errno));
        return;
    }
    s_buf pl;
    int rc = s_open_frame(b, n, s_magic_ids, "ids file", &pl, NULL, err, sizeof err);
    uint64_t v = rc == LUGRE_OK ? s_get_u64(&pl) : 0;
    if (rc == LUGRE_OK && (pl.bad || pl.pos != pl.cap || v == 0 || v > (uint64_t)UINT32_MAX + 1)) {
        snprintf(err, sizeof err, "ids file: malformed payload");
        rc = LUGRE_EINVAL;
    }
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
            s_fsync_dir(p->dir);
            s_fsync_dir(p->corrupt);
        }
        return;
    }
    p->ids = v;
    p->ids_status = 1;
}

int lugre_persist_open(lugre_persist **out, const char *dir, const lugre_log *log, char *err,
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
    lugre_persist *p = calloc(1, sizeof *p);
    if (!p)
        return LUGRE_ENOMEM;
    p->log = log;
    p->lock_fd = p->sessions_fd = -1;
    snprintf(p->dir, sizeof p->dir, "%s", dir);
    snprintf(p->sessions, sizeof p->sessions, "%s/sessions", dir);
    snprintf(p->corrupt, sizeof p->corrupt, "%s/corrupt", dir);
    pthread_mutex_init(&p->mu, NULL);
    pthread_cond_init(&p->wake, NULL);
    pthread_cond_init(&p->idle, NULL);
    int rc = lugre_persist_check_dir(dir, err, errlen);
    if (rc != LUGRE_OK) {
        lugre_persist_close(&p);
        return rc;
    }
    char path[PATH_LEN];
    snprintf(path, sizeof path, "%s/lock", dir);
    p->lock_fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0600);
    if (p->lock_fd < 0 || flock(p->lock_fd, LOCK_EX | LOCK_NB) != 0) {
        int e = errno;
        snprintf(err, errlen, "state dir %s: %s", dir,
                 e == EWOULDBLOCK ? "in use by another lugred (DIR/lock is held)" : strerror(e));
        lugre_persist_close(&p);
        return LUGRE_EIO;
    }
    p->sessions_fd = open(p->sessions, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (p->sessions_fd < 0) {
        snprintf(err, errlen, "state dir: %s: %s", p->sessions, strerror(errno));
        lugre_persist_close(&p);
        return LUGRE_EIO;
    }
    s_read_ids(p);
    if (pthread_create(&p->writer, NULL, s_writer, p) != 0) {
        snprintf(err, errlen, "state dir: cannot start the writer thread");
        lugre_persist_close(&p);
        return LUGRE_ENOMEM;
    }
    p->writer_started = 1;
    *out = p;
    return LUGRE_OK;
}

void lugre_persist_close(lugre_persist **pp)
{
    if (!pp || !*pp)
        return;
    lugre_persist *p = *pp;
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
    free(p->tomb);
    free(p->failed);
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

const char *lugre_persist_dir(const lugre_persist *p)
{
    return p->dir;
}

/* ---- ids ------------------------------------------------------------------------------ */

uint64_t lugre_persist_ids(const lugre_persist *p, int *status)
{
    if (status)
        *status = p->ids_status;
    return p->ids_status == 1 ? p->ids : 0;
}

int lugre_persist_write_ids(lugre_persist *p, uint64_t next_id, char *err, size_t errlen)
{
    uint8_t file[LUGRE_PERSIST_HEADER + 8];
    memset(file, 0, sizeof file);
    s_buf b = {.p = file + LUGRE_PERSIST_HEADER, .cap = 8};
    s_put_u64(&b, next_id);
    s_seal(file, s_magic_ids, 8);
    if (s_replace_file(p->dir, "ids", file, sizeof file) != 0) {
        snprintf(err, errlen, "state: writing %s/ids: %s", p->dir, strerror(errno));
        uint64_t more;
        pthread_mutex_lock(&p->mu);
        (void)s_count_failure(p, &more); /* the caller logs it */
        pthread_mutex_unlock(&p->mu);
        return LUGRE_EIO;
    }
    s_wrote(p);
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

uint32_t lugre_persist_max_name_id(const lugre_persist *p)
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

int lugre_persist_quarantine(lugre_persist *p, const char *name, const char *why)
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
    s_fsync_dir(p->sessions);
    s_fsync_dir(p->corrupt);
    return LUGRE_OK;
}

int lugre_persist_load(lugre_persist *p, lugre_persist_load_fn fn, void *ud,
                       lugre_persist_load_stats *st)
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
        if (s_read_file(path, &buf, &len, LUGRE_PERSIST_MAX_FILE) != 0) {
            snprintf(err, sizeof err, "unreadable: %s", strerror(errno));
            if (errno == EFBIG) {
                lugre_persist_quarantine(p, name, "larger than any session file");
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
            lugre_persist_quarantine(p, name, err[0] ? err : "invalid");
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
        s_fsync_dir(p->sessions);
    return LUGRE_OK;
}

/* ---- queue ---------------------------------------------------------------------------- */

int lugre_persist_put(lugre_persist *p, uint32_t id, uint8_t *data, size_t len)
{
    pthread_mutex_lock(&p->mu);
    if (p->nq == p->capq) {
        size_t nc = p->capq ? p->capq * 2 : 64;
        s_op *nq = realloc(p->q, nc * sizeof *nq);
        if (!nq) {
            pthread_mutex_unlock(&p->mu);
            free(data);
            return LUGRE_ENOMEM;
        }
        p->q = nq;
        p->capq = nc;
    }
    p->q[p->nq++] = (s_op){.id = id, .data = data, .len = len};
    pthread_cond_signal(&p->wake);
    pthread_mutex_unlock(&p->mu);
    return LUGRE_OK;
}

int lugre_persist_remove(lugre_persist *p, uint32_t id)
{
    char path[PATH_LEN];
    snprintf(path, sizeof path, "%s/%u.snap", p->sessions, id);
    int rc = LUGRE_OK;
    pthread_mutex_lock(&p->mu);
    if ((p->busy || p->nq) && s_push_u32(&p->tomb, &p->ntomb, &p->captomb, id) != LUGRE_OK)
        rc = LUGRE_ENOMEM;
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
        (void)lugre_persist_put(p, 0, NULL, 0);
    return rc;
}

int lugre_persist_busy(lugre_persist *p)
{
    pthread_mutex_lock(&p->mu);
    int b = p->busy || p->nq > 0;
    pthread_mutex_unlock(&p->mu);
    return b;
}

void lugre_persist_drain(lugre_persist *p)
{
    pthread_mutex_lock(&p->mu);
    while (p->busy || p->nq > 0)
        pthread_cond_wait(&p->idle, &p->mu);
    pthread_mutex_unlock(&p->mu);
}

size_t lugre_persist_failed(lugre_persist *p, uint32_t *ids, size_t cap)
{
    pthread_mutex_lock(&p->mu);
    size_t n = p->nfailed < cap ? p->nfailed : cap;
    if (n)
        memcpy(ids, p->failed + p->nfailed - n, n * sizeof *ids);
    p->nfailed -= n;
    pthread_mutex_unlock(&p->mu);
    return n;
}

void lugre_persist_stats_get(lugre_persist *p, lugre_persist_stats *out)
{
    pthread_mutex_lock(&p->mu);
    *out = p->st;
    pthread_mutex_unlock(&p->mu);
}
