/* test_persist.c: the state directory (server/persist/persist.c, checkpoint.c) against temp dirs.
 * In-process: the session file format; the store (atomic writes, removal, the lock, the id
 * counter); a service that stops and starts again with its sessions, ids, trace numbering
 * and exactly-once cache intact; checkpoints that rewrite only changed sessions; session
 * files truncated at every offset and with every byte flipped, each rejected and moved
 * aside while the good one loads. The crash test (lugred killed with SIGKILL) is
 * test_crash.c. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <sodium.h>

#include "checkpoint.h"
#include "codec.h"
#include "dispatch.h"
#include "persist.h"
#include "persist_internal.h"
#include "snapshot.h"
#include "support/clock.h"
#include "support/fs.h"
#include "support/requests.h"
#include "support/replies.h"

/* ---- temp dirs ------------------------------------------------------------------------ */

static void s_tempdir(char *buf, size_t len)
{
    assert_non_null(fs_temp_dir(buf, len, "lugre-persist"));
}

static void s_write(const char *path, const uint8_t *b, size_t n)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(b, 1, n, f), n);
    fclose(f);
}

/* Logs only with LUGRE_TEST_VERBOSE set (every rejected file is an error line). */
static void s_quiet(lugri_log *log)
{
    static FILE *devnull;
    if (getenv("LUGRE_TEST_VERBOSE")) {
        log->level = LUGRE_LOG_DEBUG;
        return;
    }
    if (!devnull)
        devnull = fopen("/dev/null", "w");
    log->level = LUGRE_LOG_ERROR;
    log->out = devnull;
}

/* ---- an in-process service ------------------------------------------------------------ */

typedef struct world {
    lugri_service *svc;
    lugri_log log;
    char dir[256];
    uint64_t next_id;
} world;

static void s_open(world *w, double interval_s)
{
    lugre_server_config c;
    req_config(&c);
    s_quiet(&w->log);
    c.log_level = w->log.level;
    snprintf(c.state_dir, sizeof c.state_dir, "%s", w->dir);
    c.checkpoint_interval_s = interval_s;
    assert_int_equal(req_service_new(&w->svc, &c, &w->log), LUGRE_OK);
}

static void s_close(world *w)
{
    lugri_service_destroy(&w->svc);
}

static Lugre__V1__Reply *s_rq(world *w, Lugre__V1__Request *q)
{
    if (!q->request_id)
        q->request_id = ++w->next_id;
    Lugre__V1__Reply *r = req_dispatch(w->svc, q, "test-key", NULL, NULL, NULL);
    assert_non_null(r);
    return r;
}

static uint32_t s_create(world *w, int stream, int realtime)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    Lugre__V1__StreamSettings st = LUGRE__V1__STREAM_SETTINGS__INIT;
    st.enabled = stream;
    st.batch_samples = 16;
    c.stream = &st;
    c.ring_capacity = stream ? 256 : 0;
    c.label = (char *)"persisted";
    c.mode = realtime ? LUGRE__V1__MODE__REALTIME : LUGRE__V1__MODE__LOCKSTEP;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &c;
    Lugre__V1__Reply *r = s_rq(w, &q);
    assert_int_equal(reply_code(r), 0);
    uint32_t id = r->create->info->id;
    lugre__v1__reply__free_unpacked(r, NULL);
    return id;
}

/* A Step; returns the raw reply's step index, or -1 - error code. */
static long long s_step(world *w, uint32_t sid, uint64_t rid, uint64_t expected, uint32_t count)
{
    Lugre__V1__Request q;
    Lugre__V1__Step s;
    req_step(&q, &s, sid, expected, count);
    q.request_id = rid;
    Lugre__V1__Reply *r = s_rq(w, &q);
    long long v = reply_code(r) ? -1 - reply_code(r) : (long long)r->step->step_index;
    lugre__v1__reply__free_unpacked(r, NULL);
    return v;
}

static void s_destroy_session(world *w, uint32_t sid)
{
    Lugre__V1__Request q;
    Lugre__V1__SessionRef ref;
    req_ref(&q, &ref, LUGRE__V1__REQUEST__BODY_DESTROY, sid);
    Lugre__V1__Reply *r = s_rq(w, &q);
    assert_int_equal(reply_code(r), 0);
    lugre__v1__reply__free_unpacked(r, NULL);
}

static lugri_session *s_get(world *w, uint32_t id)
{
    return lugri_registry_get(w->svc->reg, id);
}

static char *s_path(const world *w, const char *fmt, uint32_t id, char *buf, size_t len)
{
    char name[64];
    snprintf(name, sizeof name, fmt, id);
    snprintf(buf, len, "%s/%s", w->dir, name);
    return buf;
}

/* ---- the file format ------------------------------------------------------------------ */

static void test_record_roundtrip(void **state)
{
    (void)state;
    const uint8_t reply[] = {1, 2, 3, 0, 5};
    const uint8_t snap[] = "not really a snapshot";
    const uint8_t made[] = {9, 8, 7};
    lugri_persist_record r = {.id = 42,
                              .created_ms = 1700000000123ull,
                              .last_used_ms = 1700000000999ull,
                              .requests = 7,
                              .errors = 1,
                              .next_seq = 123456789012ull,
                              .dec_phase = 2,
                              .run = 1,
                              .run_target = 5000,
                              .has_last = 1,
                              .last_request_id = 99,
                              .last_expected = 10,
                              .last_client_id = 0xfedcba9876543210ull,
                              .last_reply = reply,
                              .last_len = sizeof reply,
                              .snapshot = snap,
                              .snapshot_len = sizeof snap,
                              .has_made = 1,
                              .made_key = {.caller = 0x1111222233334444ull,
                                           .client_id = 0x5555666677778888ull,
                                           .request_id = 12},
                              .made_hash = 0x9999aaaabbbbccccull,
                              .made_reply = made,
                              .made_len = sizeof made};
    snprintf(r.client, sizeof r.client, "peer:00ab");
    snprintf(r.owner, sizeof r.owner, "rq:8vxPNOrB+}x0W#%%zCLiu*RcVh$2E{4e4MmZpO");
    uint8_t *file;
    size_t len;
    assert_int_equal(lugri_persist_encode(&r, &file, &len), LUGRE_OK);
    lugri_persist_record b;
    char err[256];
    assert_int_equal(lugri_persist_decode(file, len, &b, err, sizeof err), LUGRE_OK);
    assert_int_equal(b.id, 42);
    assert_true(b.created_ms == r.created_ms && b.last_used_ms == r.last_used_ms);
    assert_true(b.next_seq == r.next_seq && b.run_target == 5000 && b.run == 1);
    assert_int_equal(b.dec_phase, 2);
    assert_string_equal(b.client, "peer:00ab");
    assert_string_equal(b.owner, "rq:8vxPNOrB+}x0W#%zCLiu*RcVh$2E{4e4MmZpO");
    assert_int_equal(b.last_len, sizeof reply);
    assert_memory_equal(b.last_reply, reply, sizeof reply);
    assert_true(b.last_request_id == 99 && b.last_expected == 10);
    assert_true(b.last_client_id == 0xfedcba9876543210ull);
    assert_int_equal(b.snapshot_len, sizeof snap);
    assert_memory_equal(b.snapshot, snap, sizeof snap);
    assert_int_equal(b.has_made, 1);
    assert_memory_equal(&b.made_key, &r.made_key, sizeof r.made_key);
    assert_true(b.made_hash == r.made_hash);
    assert_int_equal(b.made_len, sizeof made);
    assert_memory_equal(b.made_reply, made, sizeof made);
    /* every truncation and every flipped bit of the frame is refused */
    for (size_t i = 0; i < len; i++) {
        assert_int_equal(lugri_persist_decode(file, i, &b, err, sizeof err), LUGRE_EINVAL);
        for (int bit = 0; bit < 8; bit++) {
            file[i] ^= (uint8_t)(1u << bit);
            assert_int_equal(lugri_persist_decode(file, len, &b, err, sizeof err), LUGRE_EINVAL);
            file[i] ^= (uint8_t)(1u << bit);
        }
    }
    free(file);
}

/* Files of older versions are read: version 2 (no retry entry of the Create: has_made 0)
 * and version 1 (nor the cached Step reply's client_id: 0); a version beyond this daemon's
 * is refused. */
static void s_reseal(uint8_t *file, size_t len, uint32_t version)
{
    uint32_t plen = (uint32_t)(len - LUGRI_PERSIST_HEADER);
    memcpy(file + 8, &version, 4); /* little-endian machines, as the tests run on */
    memcpy(file + 12, &plen, 4);
    lugri_frame_checksum(file, len);
}

#define MADE_TAIL (4 + 4 * 8 + 4) /* version 3's retry entry, has_made 0 */

static void test_reads_older_versions(void **state)
{
    (void)state;
    const uint8_t reply[] = {7, 7};
    lugri_persist_record r = {.id = 5,
                              .has_last = 1,
                              .last_request_id = 3,
                              .last_expected = 4,
                              .last_client_id = 77,
                              .last_reply = reply,
                              .last_len = sizeof reply};
    snprintf(r.client, sizeof r.client, "ab");
    uint8_t *file;
    size_t len;
    assert_int_equal(lugri_persist_encode(&r, &file, &len), LUGRE_OK);
    lugri_persist_record b;
    char err[256];
    /* version 2: the payload without the retry entry at its end */
    len -= MADE_TAIL;
    s_reseal(file, len, 2);
    assert_int_equal(lugri_persist_decode(file, len, &b, err, sizeof err), LUGRE_OK);
    assert_true(b.id == 5 && b.last_client_id == 77 && b.has_made == 0 && b.made_len == 0);
    /* version 1: nor last_client_id, after last_expected */
    size_t at = LUGRI_PERSIST_HEADER + 4 + 5 * 8 + 4 + 4 + 8 + (4 + 2) + (4 + 0) + 4 + 8 + 8;
    uint64_t cid;
    memcpy(&cid, file + at, 8);
    assert_true(cid == 77);
    memmove(file + at, file + at + 8, len - at - 8);
    s_reseal(file, len - 8, 1);
    assert_int_equal(lugri_persist_decode(file, len - 8, &b, err, sizeof err), LUGRE_OK);
    assert_int_equal(b.id, 5);
    assert_true(b.last_request_id == 3 && b.last_expected == 4 && b.last_client_id == 0);
    assert_int_equal(b.last_len, sizeof reply);
    assert_memory_equal(b.last_reply, reply, sizeof reply);
    s_reseal(file, len - 8, LUGRI_PERSIST_FORMAT + 1);
    assert_int_equal(lugri_persist_decode(file, len - 8, &b, err, sizeof err), LUGRE_EINVAL);
    assert_non_null(strstr(err, "format version"));
    free(file);
}

/* ---- the store ------------------------------------------------------------------------ */

typedef struct seen {
    uint32_t ids[16];
    int n;
} seen;

static int s_seen(void *ud, uint32_t id, const uint8_t *buf, size_t len, char *err, size_t errlen)
{
    seen *s = ud;
    if (len != 5 || memcmp(buf, "hello", 5) != 0) {
        snprintf(err, errlen, "not hello");
        return LUGRE_EINVAL;
    }
    s->ids[s->n++] = id;
    return LUGRE_OK;
}

static void test_store(void **state)
{
    (void)state;
    char dir[256], err[256], path[512];
    s_tempdir(dir, sizeof dir);
    lugri_log log = {0};
    s_quiet(&log);
    lugri_persist *p = NULL, *q = NULL;
    assert_int_equal(lugri_persist_open(&p, dir, &log, err, sizeof err), LUGRE_OK);
    int status;
    assert_int_equal(lugri_persist_ids(p, &status), 0);
    assert_int_equal(status, 0);
    /* one daemon per directory */
    assert_int_equal(lugri_persist_open(&q, dir, &log, err, sizeof err), LUGRE_EIO);
    assert_non_null(strstr(err, "in use"));
    for (uint32_t id = 1; id <= 3; id++) {
        uint8_t *b = malloc(5);
        memcpy(b, "hello", 5);
        assert_int_equal(lugri_persist_put(p, id, b, 5), LUGRE_OK);
    }
    lugri_persist_drain(p);
    assert_int_equal(lugri_persist_busy(p), 0);
    snprintf(path, sizeof path, "%s/sessions", dir);
    assert_int_equal(fs_count_files(path, ".snap"), 3);
    assert_int_equal(fs_count_files(path, ".tmp"), 0);
    assert_int_equal(lugri_persist_remove(p, 2), LUGRE_OK);
    assert_int_equal(fs_count_files(path, ".snap"), 2);
    assert_int_equal(lugri_persist_max_name_id(p), 3);
    assert_int_equal(lugri_persist_write_ids(p, 77, err, sizeof err), LUGRE_OK);
    lugri_persist_stats st;
    lugri_persist_stats_get(p, &st);
    assert_int_equal(st.files_written, 3);
    assert_int_equal(st.removed, 1);
    lugri_persist_close(&p);
    assert_null(p);

    /* a leftover temp file, a stray name and a bad file beside the good ones */
    snprintf(path, sizeof path, "%s/sessions/9.snap.tmp", dir);
    s_write(path, (const uint8_t *)"half", 4);
    snprintf(path, sizeof path, "%s/sessions/notes.txt", dir);
    s_write(path, (const uint8_t *)"x", 1);
    snprintf(path, sizeof path, "%s/sessions/5.snap", dir);
    s_write(path, (const uint8_t *)"jello", 5);
    assert_int_equal(lugri_persist_open(&p, dir, &log, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugri_persist_ids(p, &status), 77);
    assert_int_equal(status, 1);
    seen s = {0};
    lugri_persist_load_stats ls;
    assert_int_equal(lugri_persist_load(p, s_seen, &s, &ls), LUGRE_OK);
    assert_int_equal(ls.loaded, 2);
    assert_int_equal(ls.corrupt, 1);
    assert_int_equal(ls.leftovers, 1);
    assert_int_equal(s.n, 2);
    assert_true((s.ids[0] == 1 && s.ids[1] == 3) || (s.ids[0] == 3 && s.ids[1] == 1));
    snprintf(path, sizeof path, "%s/corrupt", dir);
    assert_int_equal(fs_count_files(path, NULL), 1);
    snprintf(path, sizeof path, "%s/sessions", dir);
    assert_int_equal(fs_count_files(path, ".tmp"), 0);
    assert_int_equal(fs_count_files(path, ".txt"), 1); /* not ours: left alone */
    /* a removal wins over a write still queued for the same session */
    uint8_t *b = malloc(5);
    memcpy(b, "hello", 5);
    assert_int_equal(lugri_persist_put(p, 8, b, 5), LUGRE_OK);
    assert_int_equal(lugri_persist_remove(p, 8), LUGRE_OK);
    lugri_persist_drain(p);
    snprintf(path, sizeof path, "%s/sessions/8.snap", dir);
    assert_int_equal(access(path, F_OK), -1);
    lugri_persist_close(&p);

    /* a corrupt id counter is moved aside, not trusted */
    snprintf(path, sizeof path, "%s/ids", dir);
    size_t n = 0;
    uint8_t *ids = fs_read_file(path, &n);
    assert_non_null(ids);
    ids[n - 1] ^= 0x40;
    s_write(path, ids, n);
    free(ids);
    assert_int_equal(lugri_persist_open(&p, dir, &log, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugri_persist_ids(p, &status), 0);
    assert_int_equal(status, -1);
    lugri_persist_close(&p);
    snprintf(path, sizeof path, "%s/corrupt", dir);
    assert_int_equal(fs_count_files(path, NULL), 2);
    fs_rm_rf(dir);
}

/* realloc, wrapped at link time (tests/CMakeLists.txt): fails with ENOMEM on the thread
 * that sets s_fail_realloc, and only there (the writer thread allocates as usual). */
void *__real_realloc(void *ptr, size_t size);
void *__wrap_realloc(void *ptr, size_t size);
static _Thread_local int s_fail_realloc;

void *__wrap_realloc(void *ptr, size_t size)
{
    if (s_fail_realloc) {
        errno = ENOMEM;
        return NULL;
    }
    return __real_realloc(ptr, size);
}

static void s_put(lugri_persist *p, uint32_t id)
{
    uint8_t *b = malloc(5);
    assert_non_null(b);
    memcpy(b, "hello", 5);
    assert_int_equal(lugri_persist_put(p, id, b, 5), LUGRE_OK);
}

/* Waits until the writer has taken the whole queue (it is busy, nothing is queued). */
static void s_wait_taken(lugri_persist *p)
{
    int taken = 0;
    for (int i = 0; i < 30000 && !taken; i++) {
        pthread_mutex_lock(&p->mu);
        taken = p->busy && p->nq == 0;
        pthread_mutex_unlock(&p->mu);
        if (!taken)
            sleep_ms(1);
    }
    assert_true(taken);
}

/* Lets the writer past a FIFO it is opening as a temp file: reads what it writes there. */
static void s_read_fifo(const char *fifo)
{
    int fd = open(fifo, O_RDONLY | O_CLOEXEC);
    assert_true(fd >= 0);
    char b[16];
    assert_int_equal(read(fd, b, sizeof b), 5);
    close(fd);
}

/* Reference: persist_writer.c: a removal stops a write of its session that the writer has in
 * hand, so a destroyed session's file never comes back, and it needs no memory to do so
 * (regression: it pushed a tombstone; when that push failed for want of memory the write
 * went on and recreated the file, and the session came back at the next start). Session 2
 * has a file; its next write is held in the writer's hand behind session 1's, whose temp
 * file is a FIFO (the writer's open blocks until the test reads it). Session 3's FIFO holds
 * the writer first, so that it takes 1 and 2 together. The removal runs with every realloc
 * on its thread failing. */
static void test_remove_stops_write_in_hand_without_memory(void **state)
{
    (void)state;
    char dir[256], err[256], fifo1[512], fifo3[512], path[512];
    s_tempdir(dir, sizeof dir);
    lugri_log log = {0};
    s_quiet(&log);
    lugri_persist *p = NULL;
    assert_int_equal(lugri_persist_open(&p, dir, &log, err, sizeof err), LUGRE_OK);
    s_put(p, 2);
    lugri_persist_drain(p);
    snprintf(path, sizeof path, "%s/sessions/2.snap", dir);
    assert_int_equal(access(path, F_OK), 0);
    snprintf(fifo1, sizeof fifo1, "%s/sessions/1.snap.tmp", dir);
    snprintf(fifo3, sizeof fifo3, "%s/sessions/3.snap.tmp", dir);
    assert_int_equal(mkfifo(fifo1, 0600), 0);
    assert_int_equal(mkfifo(fifo3, 0600), 0);
    s_put(p, 3);
    s_wait_taken(p); /* held on 3's FIFO */
    s_put(p, 1);
    s_put(p, 2);
    s_read_fifo(fifo3);
    s_wait_taken(p); /* 1 and 2 in hand, held on 1's FIFO */

    s_fail_realloc = 1;
    int rc = lugri_persist_remove(p, 2);
    s_fail_realloc = 0;
    s_read_fifo(fifo1);
    lugri_persist_drain(p);
    assert_int_equal(access(path, F_OK), -1); /* not brought back */
    assert_int_equal(rc, LUGRE_OK);
    lugri_persist_close(&p);

    /* and the next start does not load it (nor 1 or 3: whatever became of their FIFOs) */
    for (uint32_t id = 1; id <= 3; id += 2) {
        char name[512];
        snprintf(name, sizeof name, "%s/sessions/%u.snap", dir, id);
        unlink(name);
        snprintf(name, sizeof name, "%s/sessions/%u.snap.tmp", dir, id);
        unlink(name);
    }
    assert_int_equal(lugri_persist_open(&p, dir, &log, err, sizeof err), LUGRE_OK);
    seen s = {0};
    lugri_persist_load_stats ls;
    assert_int_equal(lugri_persist_load(p, s_seen, &s, &ls), LUGRE_OK);
    assert_int_equal(s.n, 0);
    lugri_persist_close(&p);
    fs_rm_rf(dir);
}

/* ---- a service across restarts -------------------------------------------------------- */

static void test_restart_keeps_sessions(void **state)
{
    (void)state;
    world w = {0};
    s_tempdir(w.dir, sizeof w.dir);
    s_open(&w, 60);
    uint32_t a = s_create(&w, 0, 0), b = s_create(&w, 1, 0), c = s_create(&w, 0, 0);
    uint32_t rt = s_create(&w, 0, 1); /* real time, advancing on the clock */
    assert_int_equal(a, 1);
    assert_int_equal(rt, 4);
    assert_int_equal(s_step(&w, a, 1000, 0, 40), 40);
    assert_int_equal(s_step(&w, a, 1001, 40, 7), 47);
    assert_int_equal(s_step(&w, b, 1002, 0, 300), 300); /* streams; wraps its 256-sample ring */
    s_destroy_session(&w, c);
    lugre_state sa, sb;
    lugre_sim_state(lugri_session_sim(s_get(&w, a)), &sa);
    lugre_sim_state(lugri_session_sim(s_get(&w, b)), &sb);
    uint64_t seq_b = lugri_session_next_seq(s_get(&w, b));
    assert_int_equal(seq_b, 300);
    s_close(&w); /* a clean stop writes everything */

    char path[512];
    assert_int_equal(access(s_path(&w, "sessions/%u.snap", c, path, sizeof path), F_OK), -1);
    s_open(&w, 60);
    assert_int_equal(lugri_registry_count(w.svc->reg), 3);
    lugri_session *x = s_get(&w, a), *y = s_get(&w, b), *r = s_get(&w, rt);
    assert_non_null(x);
    assert_non_null(y);
    assert_non_null(r);
    assert_null(s_get(&w, c));
    assert_int_equal(lugre_sim_step_index(lugri_session_sim(x)), 47);
    assert_int_equal(lugri_session_steps(x), 47);
    lugre_state ta, tb;
    lugre_sim_state(lugri_session_sim(x), &ta);
    lugre_sim_state(lugri_session_sim(y), &tb);
    assert_memory_equal(&ta, &sa, sizeof ta);
    assert_memory_equal(&tb, &sb, sizeof tb);
    assert_string_equal(lugri_session_label(x), "persisted");
    assert_string_equal(lugri_registry_client_key(x), "test-key");
    /* the trace numbering goes on; what the old ring held is gone, and says so */
    assert_non_null(lugri_session_ring(y));
    assert_non_null(lugri_session_stream(y));
    assert_int_equal(lugri_session_next_seq(y), seq_b);
    assert_int_equal(lugri_ring_oldest(lugri_session_ring(y)), seq_b);
    /* the real-time session is advancing again */
    assert_int_equal(lugri_session_sched_get(r)->run, LUGRI_RUN_REALTIME);
    /* the exactly-once cache survived: a retry of the last Step replays it */
    assert_int_equal(s_step(&w, a, 1001, 40, 7), 47);
    assert_int_equal(lugre_sim_step_index(lugri_session_sim(x)), 47);
    /* stepping on works, and ids are never reused */
    assert_int_equal(s_step(&w, a, 1003, 47, 3), 50);
    assert_int_equal(s_step(&w, b, 1004, 300, 5), 305);
    assert_int_equal(lugri_session_next_seq(y), 305);
    assert_int_equal(s_create(&w, 0, 0), 5);
    s_close(&w);
    s_open(&w, 60);
    assert_int_equal(lugri_registry_count(w.svc->reg), 4);
    assert_int_equal(lugre_sim_step_index(lugri_session_sim(s_get(&w, a))), 50);
    assert_int_equal(s_create(&w, 0, 0), 6);
    s_close(&w);
    fs_rm_rf(w.dir);
}

/* ---- the retry cache across a restart ----------------------------------------------- */

/* Packs q as a client with client_id would send it, once: a retry resends these bytes. */
static uint8_t *s_pack(Lugre__V1__Request *q, uint64_t client_id, uint64_t rid, size_t *len)
{
    q->client_id = client_id;
    q->request_id = rid;
    uint8_t *buf;
    assert_int_equal(lugri_codec_pack(&q->base, &buf, len), LUGRE_OK);
    return buf;
}

/* A Create (label "once") as client cid sends it as its request rid. */
static uint8_t *s_pack_create(uint64_t cid, uint64_t rid, size_t *len)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    c.label = (char *)"once";
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &c;
    return s_pack(&q, cid, rid, len);
}

static uint8_t *s_send(world *w, const uint8_t *in, size_t len, size_t *n)
{
    uint8_t *out;
    assert_int_equal(lugri_dispatch(w->svc, in, len, "test-key", &out, n), LUGRE_OK);
    return out;
}

/* Reference: issue 13 item 2; persist.h (DIR/retry): a Create, Step or Destroy whose reply
 * was lost, retried after the daemon restarted, is answered with the first reply and not
 * applied again: one session, one step, one destroy. A corrupt DIR/retry is moved aside and
 * the daemon starts without it. */
static void test_retry_cache_survives_restart(void **state)
{
    (void)state;
    world w = {0};
    s_tempdir(w.dir, sizeof w.dir);
    s_open(&w, 3600);
    const uint64_t cid = 0x5eed1234abcd0001ull;
    /* Create: its reply is "lost" */
    size_t clen, n1, n2;
    uint8_t *create = s_pack_create(cid, 7, &clen);
    uint8_t *first = s_send(&w, create, clen, &n1);
    Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, n1, first);
    assert_non_null(r);
    assert_int_equal(reply_code(r), 0);
    uint32_t id = r->create->info->id;
    lugre__v1__reply__free_unpacked(r, NULL);
    assert_int_equal(lugri_registry_count(w.svc->reg), 1);
    s_close(&w);
    s_open(&w, 3600);
    uint8_t *again = s_send(&w, create, clen, &n2);
    assert_int_equal(n2, n1);
    assert_memory_equal(again, first, n1);                 /* the same reply, byte for byte */
    assert_int_equal(lugri_registry_count(w.svc->reg), 1); /* and no second session */
    free(again);
    free(first);
    free(create);

    /* Step: applied once, its reply lost, retried after a restart */
    Lugre__V1__Request sq;
    Lugre__V1__Step st;
    req_step(&sq, &st, id, 0, 5);
    size_t slen;
    uint8_t *step = s_pack(&sq, cid, 8, &slen);
    first = s_send(&w, step, slen, &n1);
    s_close(&w);
    s_open(&w, 3600);
    again = s_send(&w, step, slen, &n2);
    assert_int_equal(n2, n1);
    assert_memory_equal(again, first, n1);
    assert_int_equal(lugre_sim_step_index(lugri_session_sim(s_get(&w, id))), 5);
    free(again);
    free(first);
    free(step);

    /* Destroy: the retry after a restart is OK again, not NOT_FOUND */
    Lugre__V1__Request dq;
    Lugre__V1__SessionRef ref;
    req_ref(&dq, &ref, LUGRE__V1__REQUEST__BODY_DESTROY, id);
    size_t dlen;
    uint8_t *destroy = s_pack(&dq, cid, 9, &dlen);
    first = s_send(&w, destroy, dlen, &n1);
    assert_int_equal(lugri_registry_count(w.svc->reg), 0);
    s_close(&w);
    s_open(&w, 3600);
    again = s_send(&w, destroy, dlen, &n2);
    assert_int_equal(n2, n1);
    assert_memory_equal(again, first, n1);
    r = lugre__v1__reply__unpack(NULL, n2, again);
    assert_non_null(r);
    assert_int_equal(reply_code(r), 0);
    lugre__v1__reply__free_unpacked(r, NULL);
    free(again);
    free(first);
    s_close(&w);

    /* a corrupt DIR/retry: moved aside, the daemon starts, the retry is not recognised */
    char path[512];
    snprintf(path, sizeof path, "%s/retry", w.dir);
    size_t flen = 0;
    uint8_t *file = fs_read_file(path, &flen);
    assert_non_null(file);
    file[flen - 1] ^= 0x40;
    s_write(path, file, flen);
    free(file);
    s_open(&w, 3600);
    assert_int_equal(access(path, F_OK), -1);
    char corrupt[512];
    snprintf(corrupt, sizeof corrupt, "%s/corrupt", w.dir);
    assert_int_equal(fs_count_files(corrupt, NULL), 1);
    again = s_send(&w, destroy, dlen, &n2);
    r = lugre__v1__reply__unpack(NULL, n2, again);
    assert_non_null(r);
    assert_int_equal(reply_code(r), LUGRE__V1__ERROR_CODE__NOT_FOUND);
    lugre__v1__reply__free_unpacked(r, NULL);
    free(again);
    free(destroy);
    s_close(&w);
    fs_rm_rf(w.dir);
}

/* What a SIGKILL leaves: the files of src as they are now (ids, sessions/), copied to a new
 * temp dir in dst; DIR/retry is left behind, as a kill before the next pass would. */
static void s_copy_as_killed(const char *src, char *dst, size_t dlen)
{
    s_tempdir(dst, dlen);
    char from[512], to[512];
    snprintf(to, sizeof to, "%s/sessions", dst);
    assert_int_equal(mkdir(to, 0700), 0);
    snprintf(from, sizeof from, "%s/sessions", src);
    DIR *d = opendir(from);
    assert_non_null(d);
    struct dirent *e;
    while ((e = readdir(d))) {
        size_t n = strlen(e->d_name);
        if (n < 5 || strcmp(e->d_name + n - 5, ".snap") != 0)
            continue;
        snprintf(from, sizeof from, "%s/sessions/%s", src, e->d_name);
        snprintf(to, sizeof to, "%s/sessions/%s", dst, e->d_name);
        size_t len = 0;
        uint8_t *b = fs_read_file(from, &len);
        assert_non_null(b);
        s_write(to, b, len);
        free(b);
    }
    closedir(d);
    snprintf(from, sizeof from, "%s/ids", src);
    snprintf(to, sizeof to, "%s/ids", dst);
    size_t len = 0;
    uint8_t *b = fs_read_file(from, &len);
    assert_non_null(b);
    s_write(to, b, len);
    free(b);
}

/* Waits (at most 30 s) for the writer to put session id's file in place. */
static void s_await_file(const world *w, uint32_t id)
{
    char path[512];
    s_path(w, "sessions/%u.snap", id, path, sizeof path);
    for (double end = now_s() + 30; access(path, F_OK) != 0 && now_s() < end;)
        sleep_ms(10);
    assert_int_equal(access(path, F_OK), 0);
}

static uint32_t s_reply_session(const uint8_t *b, size_t n)
{
    Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, n, b);
    assert_non_null(r);
    assert_int_equal(reply_code(r), 0);
    uint32_t id =
        r->body_case == LUGRE__V1__REPLY__BODY_CREATE ? r->create->info->id : r->restore->info->id;
    lugre__v1__reply__free_unpacked(r, NULL);
    return id;
}

/* Reference: issue 13 item 2. A new session's file is written at once, DIR/retry only at the
 * next checkpoint pass: killed in between, the restarted daemon has the session but not the
 * retry cache's entry for the Create. The session file holds that entry too, so the retried
 * Create (and a retried Restore into a new session, a fork) gets its first reply and makes
 * no second session. */
static void test_create_retry_after_kill_before_retry_file(void **state)
{
    (void)state;
    world w = {0};
    s_tempdir(w.dir, sizeof w.dir);
    s_open(&w, 3600); /* no pass: DIR/retry is not written before the "kill" */
    const uint64_t cid = 0x5eed1234abcd0002ull;
    size_t clen, n1, n2;
    uint8_t *create = s_pack_create(cid, 7, &clen);
    uint8_t *first = s_send(&w, create, clen, &n1);
    uint32_t id = s_reply_session(first, n1);
    s_await_file(&w, id);
    char path[512];
    snprintf(path, sizeof path, "%s/retry", w.dir);
    assert_int_equal(access(path, F_OK), -1);
    world k = {0};
    s_copy_as_killed(w.dir, k.dir, sizeof k.dir);
    s_open(&k, 3600);
    uint8_t *again = s_send(&k, create, clen, &n2);
    assert_int_equal(n2, n1);
    assert_memory_equal(again, first, n1);                 /* the same reply, byte for byte */
    assert_int_equal(lugri_registry_count(k.svc->reg), 1); /* and no second session */
    free(again);
    free(first);

    /* a fork of it by the same client: the same, across a second kill */
    Lugre__V1__Request sq;
    Lugre__V1__SessionRef ref;
    req_ref(&sq, &ref, LUGRE__V1__REQUEST__BODY_SNAPSHOT, id);
    Lugre__V1__Reply *sr = s_rq(&k, &sq);
    assert_int_equal(reply_code(sr), 0);
    Lugre__V1__Request fq = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Restore rs = LUGRE__V1__RESTORE__INIT;
    rs.snapshot = sr->snapshot->snapshot;
    rs.label = (char *)"fork";
    fq.body_case = LUGRE__V1__REQUEST__BODY_RESTORE;
    fq.restore = &rs;
    size_t flen;
    uint8_t *fork = s_pack(&fq, cid, 8, &flen);
    lugre__v1__reply__free_unpacked(sr, NULL);
    first = s_send(&k, fork, flen, &n1);
    uint32_t fid = s_reply_session(first, n1);
    assert_true(fid != id);
    s_await_file(&k, fid);
    world k2 = {0};
    s_copy_as_killed(k.dir, k2.dir, sizeof k2.dir);
    s_open(&k2, 3600);
    again = s_send(&k2, fork, flen, &n2);
    assert_int_equal(n2, n1);
    assert_memory_equal(again, first, n1);
    assert_int_equal(lugri_registry_count(k2.svc->reg), 2);
    free(again);
    /* the Create is older than the client's latest request now: stale, not applied */
    again = s_send(&k2, create, clen, &n2);
    Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, n2, again);
    assert_non_null(r);
    assert_int_equal(reply_code(r), LUGRE__V1__ERROR_CODE__FAILED_PRECONDITION);
    lugre__v1__reply__free_unpacked(r, NULL);
    assert_int_equal(lugri_registry_count(k2.svc->reg), 2);
    free(again);
    free(first);
    free(fork);
    free(create);
    s_close(&k2);
    s_close(&k);
    s_close(&w);
    fs_rm_rf(k2.dir);
    fs_rm_rf(k.dir);
    fs_rm_rf(w.dir);
}

static void test_checkpoint_writes_changed_only(void **state)
{
    (void)state;
    world w = {0};
    s_tempdir(w.dir, sizeof w.dir);
    s_open(&w, 0.05);
    uint32_t ids[4];
    for (int i = 0; i < 4; i++)
        ids[i] = s_create(&w, 0, 0);
    lugri_checkpoint_stats st;
    char dir[512];
    snprintf(dir, sizeof dir, "%s/sessions", w.dir);
    /* new sessions go to the writer at once, without waiting for a checkpoint (the deadlines
     * are generous: fsync beside other tests' disk work can take a while) */
    double end = now_s() + 30;
    while (fs_count_files(dir, ".snap") < 4 && now_s() < end)
        sleep_ms(5);
    assert_int_equal(fs_count_files(dir, ".snap"), 4);
    for (int i = 0; i < 40; i++) { /* a few intervals: nothing changed, nothing written */
        lugri_service_tick(w.svc, 5, 10);
        sleep_ms(5);
    }
    lugri_checkpoint_stats_get(w.svc->ckpt, &st);
    uint64_t written = st.sessions_written;
    assert_int_equal(written, 0);
    /* one changes: only that one is written again */
    assert_int_equal(s_step(&w, ids[2], 1, 0, 10), 10);
    for (end = now_s() + 30; now_s() < end;) {
        lugri_service_tick(w.svc, 5, 10);
        lugri_checkpoint_stats_get(w.svc->ckpt, &st);
        if (st.sessions_written > written)
            break;
        sleep_ms(5);
    }
    lugri_checkpoint_stats_get(w.svc->ckpt, &st);
    assert_int_equal(st.sessions_written, written + 1);
    assert_int_equal(st.last_sessions, 1);
    /* the file on disk is the stepped state */
    char path[512];
    size_t n = 0;
    uint8_t *file = NULL;
    for (end = now_s() + 30; now_s() < end;) { /* the writer may still have it */
        lugri_service_tick(w.svc, 5, 10);
        free(file);
        file = fs_read_file(s_path(&w, "sessions/%u.snap", ids[2], path, sizeof path), &n);
        lugri_persist_record r;
        lugre_sim_saved sv;
        lugri_snapshot_meta m;
        char err[256];
        if (file && lugri_persist_decode(file, n, &r, err, sizeof err) == LUGRE_OK &&
            lugri_snapshot_decode(r.snapshot, r.snapshot_len, &sv, &m, err, sizeof err) ==
                LUGRE_OK &&
            sv.step_index == 10)
            break;
        sleep_ms(5);
    }
    lugri_persist_record r;
    lugre_sim_saved sv;
    lugri_snapshot_meta m;
    char err[256];
    assert_non_null(file);
    assert_int_equal(lugri_persist_decode(file, n, &r, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugri_snapshot_decode(r.snapshot, r.snapshot_len, &sv, &m, err, sizeof err),
                     LUGRE_OK);
    assert_int_equal(sv.step_index, 10);
    free(file);
    s_close(&w);
    fs_rm_rf(w.dir);
}

/* ---- corrupt files -------------------------------------------------------------------- */

/* A good session file for session `id`, built from the saved state of a real session. */
static uint8_t *s_file_for(const lugre_sim_saved *sv, const lugri_snapshot_meta *m0, uint32_t id,
                           size_t *len)
{
    lugri_snapshot_meta m = *m0;
    m.source_id = id;
    uint8_t *blob;
    size_t blen;
    assert_int_equal(lugri_snapshot_encode(sv, &m, &blob, &blen), LUGRE_OK);
    lugri_persist_record r = {
        .id = id, .created_ms = 1, .last_used_ms = 2, .snapshot = blob, .snapshot_len = blen};
    snprintf(r.client, sizeof r.client, "k");
    uint8_t *file;
    assert_int_equal(lugri_persist_encode(&r, &file, len), LUGRE_OK);
    free(blob);
    return file;
}

/* Variant v of the file of session *id (glen: a good file's length), in *len bytes: the
 * first glen every truncation, the next glen every byte flipped (one bit, a different one per
 * offset), then a correctly sealed file with a damaged snapshot inside, then a file under
 * another session's name (in *id). */
static uint8_t *s_variant(const lugre_sim_saved *sv, const lugri_snapshot_meta *m, size_t v,
                          size_t glen, uint32_t *id, size_t *len)
{
    uint8_t *f = s_file_for(sv, m, *id, len);
    if (v < glen) {
        *len = v; /* truncated */
    } else if (v < 2 * glen) {
        size_t at = v - glen;
        f[at] ^= (uint8_t)(1u << (at % 8));
    } else if (v == 2 * glen) { /* sealed again over a shortened snapshot */
        lugri_persist_record r;
        char err[256];
        assert_int_equal(lugri_persist_decode(f, *len, &r, err, sizeof err), LUGRE_OK);
        uint8_t *blob = malloc(r.snapshot_len);
        memcpy(blob, r.snapshot, r.snapshot_len);
        r.snapshot = blob;
        r.snapshot_len -= 8;
        uint8_t *g;
        assert_int_equal(lugri_persist_encode(&r, &g, len), LUGRE_OK);
        free(blob);
        free(f);
        f = g;
    } else { /* the file of session `id` under another id's name */
        *id = 99;
        free(f);
        f = s_file_for(sv, m, 98, len);
    }
    return f;
}

/* A load of a state dir with the good file of session 1 and k variants (the last one done):
 * only the good one loaded, every other one moved aside; the good one goes on, and the ids of
 * the rejected files (up to maxid) are never handed out. */
static void s_check_round(world *w, int k, size_t done, uint32_t maxid)
{
    char sess[512], corrupt[512];
    snprintf(sess, sizeof sess, "%s/sessions", w->dir);
    snprintf(corrupt, sizeof corrupt, "%s/corrupt", w->dir);
    s_open(w, 60);
    size_t cur = 0;
    for (lugri_session *x; (x = lugri_registry_next(w->svc->reg, &cur));)
        if (lugri_session_id(x) != 1)
            print_error("session %u loaded (variant %zu..%zu)\n", lugri_session_id(x),
                        done - (size_t)k, done);
    assert_int_equal(lugri_registry_count(w->svc->reg), 1);
    lugri_session *s = s_get(w, 1);
    assert_non_null(s);
    assert_int_equal(lugre_sim_step_index(lugri_session_sim(s)), 25);
    assert_int_equal(fs_count_files(sess, ".snap"), 1);
    assert_int_equal(fs_count_files(corrupt, NULL), k);
    assert_int_equal(s_step(w, 1, 7, 25, 5), 30);
    assert_true(s_create(w, 0, 0) > maxid);
    s_close(w);
}

#define PER_ROUND 128

static void test_corrupt_files_rejected(void **state)
{
    (void)state;
    /* a real session's state */
    world w = {0};
    s_tempdir(w.dir, sizeof w.dir);
    s_open(&w, 60);
    uint32_t a = s_create(&w, 1, 0);
    assert_int_equal(s_step(&w, a, 1, 0, 25), 25);
    uint8_t *good;
    size_t glen;
    assert_int_equal(lugri_checkpoint_encode(s_get(&w, a), &good, &glen), LUGRE_OK);
    s_close(&w);
    fs_rm_rf(w.dir);
    lugri_persist_record gr;
    lugre_sim_saved sv;
    lugri_snapshot_meta m;
    char err[256];
    assert_int_equal(lugri_persist_decode(good, glen, &gr, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugri_snapshot_decode(gr.snapshot, gr.snapshot_len, &sv, &m, err, sizeof err),
                     LUGRE_OK);

    /* variants: every truncation, every byte flipped (one bit, a different one per offset),
     * a correctly sealed file with a damaged snapshot inside, and a file under another name */
    free(s_file_for(&sv, &m, 1, &glen)); /* the length of the files below */
    size_t nvar = 2 * glen + 2, done = 0;
    int rounds = 0;
    while (done < nvar) {
        memset(&w, 0, sizeof w);
        s_tempdir(w.dir, sizeof w.dir);
        char path[512], sess[512];
        snprintf(sess, sizeof sess, "%s/sessions", w.dir);
        mkdir(sess, 0700);
        size_t n = 0;
        uint8_t *ok = s_file_for(&sv, &m, 1, &n);
        s_write(s_path(&w, "sessions/%u.snap", 1, path, sizeof path), ok, n);
        free(ok);
        int k = 0;
        uint32_t maxid = 1;
        for (; k < PER_ROUND && done < nvar; k++, done++) {
            uint32_t id = 100 + (uint32_t)k;
            size_t len;
            uint8_t *f = s_variant(&sv, &m, done, glen, &id, &len);
            s_write(s_path(&w, "sessions/%u.snap", id, path, sizeof path), f, len);
            free(f);
            maxid = id > maxid ? id : maxid;
        }
        s_check_round(&w, k, done, maxid);
        fs_rm_rf(w.dir);
        rounds++;
    }
    assert_int_equal(done, nvar);
    print_message("%zu corrupt variants of a %zu-byte session file rejected in %d loads\n", nvar,
                  glen, rounds);
    free(good);
}

int main(int argc, char **argv)
{
    (void)argc, (void)argv;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_record_roundtrip),
        cmocka_unit_test(test_reads_older_versions),
        cmocka_unit_test(test_store),
        cmocka_unit_test(test_remove_stops_write_in_hand_without_memory),
        cmocka_unit_test(test_restart_keeps_sessions),
        cmocka_unit_test(test_retry_cache_survives_restart),
        cmocka_unit_test(test_create_retry_after_kill_before_retry_file),
        cmocka_unit_test(test_checkpoint_writes_changed_only),
        cmocka_unit_test(test_corrupt_files_rejected),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
