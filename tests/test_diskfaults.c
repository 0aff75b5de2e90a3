/* test_diskfaults.c: lugred (argv[1]) with --state-dir on a 1 MiB tmpfs that fills up, in a
 * mount namespace of the test's own (it runs itself again inside `unshare -m`; the tmpfs goes
 * away with it).
 *   disk full   sessions checkpointed; the disk filled; the daemon goes on serving (Steps,
 *               a Create), counts the refused files in Stats.state_write_errors, logs them
 *               once per 10 s rather than once per file (11 s full: hundreds refused, at
 *               most two lines), and leaves every session file as it
 *               was; space freed: it writes again (and says so once). Filled once more, it is
 *               killed with SIGKILL while a checkpoint pass is writing (a temp file has just
 *               appeared); restarted on the full disk, every session is back at its last
 *               checkpoint, none half-loaded, nothing moved aside as corrupt.
 *   ids         full when the reserved block of session ids runs out: Create refused with
 *               RESOURCE_EXHAUSTED saying why, Steps served, one log line; space: Create works.
 *   unwritable  a state dir on a read-only file system (new or existing): exit status 2 and
 *               one line on stderr, before anything starts.
 * Without root or `unshare -m` it exits 77 (SKIPPED in ctest), or fails with
 * LUGRE_TESTS_NO_SKIP set (CI). */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/inotify.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "lugre/client.h"
#include "support/clock.h"
#include "support/fs.h"
#include "support/proc.h"
#include "support/netfault.h"

#define SESSIONS 16
#define INTERVAL "0.2" /* --checkpoint-interval: many passes, each refused, while full */
#define ID_BLOCK 1024  /* ids checkpoint.c reserves on disk at a time */
#define FULL_S   11.0  /* the first time full: longer than persist.c's 10 s between lines */

static const char *s_lugred;

typedef struct disk {
    char mnt[64];   /* the tmpfs */
    char state[96]; /* --state-dir, on it */
    char log[64];   /* the daemon's stderr, off the tmpfs */
    char filler[96];
} disk;

static void s_disk(disk *k, const char *opts)
{
    assert_non_null(fs_temp_dir(k->mnt, sizeof k->mnt, "lugre-disk"));
    assert_int_equal(mount("tmpfs", k->mnt, "tmpfs", 0, opts), 0);
    snprintf(k->state, sizeof k->state, "%s/state", k->mnt);
    snprintf(k->filler, sizeof k->filler, "%s/filler", k->mnt);
    snprintf(k->log, sizeof k->log, "/tmp/lugre-disk-log-XXXXXX");
    int fd = mkstemp(k->log);
    assert_true(fd >= 0);
    close(fd);
}

static void s_disk_gone(disk *k)
{
    umount2(k->mnt, MNT_DETACH);
    rmdir(k->mnt);
    unlink(k->log);
}

/* Writes the filler until the tmpfs refuses another byte; its size. */
static long s_fill(const disk *k)
{
    int fd = open(k->filler, O_WRONLY | O_CREAT | O_APPEND, 0600);
    assert_true(fd >= 0);
    static char block[65536];
    long total = 0;
    for (size_t chunk = sizeof block; chunk >= 512; chunk /= 2)
        for (;;) {
            ssize_t n = write(fd, block, chunk);
            if (n <= 0)
                break;
            total += n;
        }
    close(fd);
    return total;
}

/* lugred with its stderr appended to k->log (through sh, which execs it: the same pid). */
static void s_start(proc_daemon *d, const disk *k)
{
    char redirect[160];
    snprintf(redirect, sizeof redirect, "exec \"$0\" \"$@\" 2>>%s", k->log);
    char *argv[] = {"/bin/sh",
                    "-c",
                    redirect,
                    (char *)s_lugred,
                    "--rpc",
                    "tcp://127.0.0.1:*",
                    "--pub",
                    "tcp://127.0.0.1:*",
                    "--log-level",
                    "info",
                    "--state-dir",
                    (char *)k->state,
                    "--checkpoint-interval",
                    INTERVAL,
                    NULL};
    assert_int_equal(proc_daemon_start(d, argv, 30), 0);
}

/* lugred started as s_start does, and a client of it. */
static lugre_client *s_start_client(proc_daemon *d, const disk *k)
{
    s_start(d, k);
    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, d->rpc, NULL), LUGRE_OK);
    return c;
}

/* A 1 MiB disk, lugred on it and a client of it. */
static lugre_client *s_open(disk *k, proc_daemon *d)
{
    s_disk(k, "size=1m");
    return s_start_client(d, k);
}

static void s_kill(proc_daemon *d)
{
    kill(d->pid, SIGKILL);
    int st;
    waitpid(d->pid, &st, 0);
    close(d->out_fd);
    d->pid = 0;
}

/* Lines of the log containing what (printed when show). */
static int s_log_lines(const disk *k, const char *what, int show)
{
    FILE *f = fopen(k->log, "r");
    int n = 0;
    char line[1024];
    while (f && fgets(line, sizeof line, f))
        if (strstr(line, what)) {
            n++;
            if (show)
                print_message("  lugred: %s", line);
        }
    if (f)
        fclose(f);
    return n;
}

static int s_log_count(const disk *k, const char *what)
{
    return s_log_lines(k, what, 0);
}

static int s_files_in(const char *dir)
{
    DIR *d = opendir(dir);
    int n = 0;
    struct dirent *e;
    while (d && (e = readdir(d)))
        n += e->d_name[0] != '.';
    if (d)
        closedir(d);
    return n;
}

static int s_stat_file(const disk *k, uint32_t id, struct stat *sb)
{
    char path[160];
    snprintf(path, sizeof path, "%s/sessions/%u.snap", k->state, id);
    return stat(path, sb);
}

/* A session file's identity: the writer replaces a file by renaming a new one over it, so a
 * rewrite changes the inode (and mostly the mtime). Wall-clock comparisons are not used: the
 * file system stamps files with the coarse clock, a tick behind CLOCK_REALTIME, so a file
 * written just after a time read could look older than it. */
static int s_same_file(const struct stat *a, const struct stat *b)
{
    return a->st_ino == b->st_ino && a->st_size == b->st_size &&
           a->st_mtim.tv_sec == b->st_mtim.tv_sec && a->st_mtim.tv_nsec == b->st_mtim.tv_nsec;
}

/* Stats every session file; how many exist. */
static size_t s_stat_all(const disk *k, const uint32_t *ids, size_t n, struct stat *sb)
{
    size_t there = 0;
    for (size_t i = 0; i < n; i++) {
        if (s_stat_file(k, ids[i], &sb[i]) == 0)
            there++;
        else
            memset(&sb[i], 0, sizeof sb[i]);
    }
    return there;
}

static void s_fail_waiting(const disk *k, const char *what, size_t got, size_t n)
{
    s_log_lines(k, "", 1);
    fail_msg("%s: %zu of %zu session files after 30 s", what, got, n);
}

#define STABLE_S 1.0 /* five checkpoint intervals with no file rewritten: the writer is done */

/* Waits (at most 30 s) until every session file exists, none is still the one in `old` (the
 * first n_old of them; NULL: none), and none has been rewritten for STABLE_S; their stats in
 * `out`. A session made dirty before the call is written within one interval, and a clean one
 * is not rewritten, so a quiet second means the files hold the sessions' present state. */
static void s_await_written(const disk *k, const uint32_t *ids, size_t n, const struct stat *old,
                            size_t n_old, struct stat *out)
{
    struct stat cur[SESSIONS + 1], last[SESSIONS + 1];
    assert_true(n <= SESSIONS + 1);
    double deadline = now_s() + 30, quiet_since = now_s();
    s_stat_all(k, ids, n, last);
    for (;;) {
        size_t there = s_stat_all(k, ids, n, cur), renewed = 0, changed = 0;
        for (size_t i = 0; i < n; i++) {
            int exists = cur[i].st_ino != 0;
            renewed += exists && (old == NULL || i >= n_old || !s_same_file(&cur[i], &old[i]));
            changed += !s_same_file(&cur[i], &last[i]);
        }
        memcpy(last, cur, n * sizeof cur[0]);
        if (changed || renewed < n)
            quiet_since = now_s();
        else if (now_s() - quiet_since >= STABLE_S) {
            memcpy(out, cur, n * sizeof cur[0]);
            return;
        }
        if (now_s() > deadline)
            s_fail_waiting(k, renewed < n ? "not rewritten" : "still being rewritten",
                           renewed < n ? renewed : there, n);
        sleep_s(0.05);
    }
}

static uint64_t s_write_errors(lugre_client *c)
{
    lugre_stats st;
    assert_int_equal(lugre_client_stats(c, &st), LUGRE_OK);
    return st.state_write_errors;
}

/* Waits (at most 30 s) until Stats counts more than `above` refused files. */
static uint64_t s_await_errors(lugre_client *c, uint64_t above)
{
    double deadline = now_s() + 30;
    uint64_t e;
    while ((e = s_write_errors(c)) <= above && now_s() < deadline)
        sleep_s(0.05);
    assert_true(e > above);
    return e;
}

static void s_step_all(lugre_client *c, const uint32_t *ids, size_t n, uint64_t from, uint64_t to)
{
    for (size_t i = 0; i < n; i++) {
        lugre_step_result r;
        memset(&r, 0, sizeof r);
        assert_int_equal(lugre_client_step(c, ids[i], from, (uint32_t)(to - from), NULL, &r),
                         LUGRE_OK);
        assert_int_equal(r.step_index, to);
    }
}

/* SIGKILL as soon as the writer makes a temp file in sessions/ (a pass is writing). 1 when
 * it caught one within 30 s. */
static int s_kill_mid_pass(proc_daemon *d, const disk *k)
{
    char dir[160];
    snprintf(dir, sizeof dir, "%s/sessions", k->state);
    int fd = inotify_init1(IN_CLOEXEC);
    assert_true(fd >= 0);
    assert_true(inotify_add_watch(fd, dir, IN_CREATE) >= 0);
    int caught = 0;
    double deadline = now_s() + 30;
    char buf[4096] __attribute__((aligned(__alignof__(struct inotify_event))));
    while (!caught && now_s() < deadline) {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        if (poll(&p, 1, 100) <= 0)
            continue;
        ssize_t n = read(fd, buf, sizeof buf);
        for (char *q = buf; n > 0 && q < buf + n;) {
            const struct inotify_event *ev = (const struct inotify_event *)q;
            if (ev->len && strstr(ev->name, ".tmp"))
                caught = 1;
            q += sizeof *ev + ev->len;
        }
    }
    s_kill(d);
    close(fd);
    return caught;
}

/* The disk full: the daemon serves on, counts and logs the refusals (once per 10 s, not per
 * file), keeps the old files (before[]) and writes none for the session created meanwhile
 * (ids[SESSIONS]). */
static void s_while_full(const disk *k, lugre_client *c, uint32_t *ids, const struct stat *before)
{
    long filled = s_fill(k);
    double t_full = now_s();
    uint64_t e0 = s_write_errors(c);
    s_step_all(c, ids, SESSIONS, 100, 200);
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.label = "created-while-full";
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_OK);
    ids[SESSIONS] = info.id;
    /* many passes refused: more than one refusal per session */
    s_await_errors(c, e0 + 3 * SESSIONS);
    while (now_s() - t_full < FULL_S) /* past one log interval: a second line, not hundreds */
        sleep_s(0.1);
    uint64_t e1 = s_write_errors(c);
    double full_s = now_s() - t_full;
    int lines = s_log_lines(k, "not written", 1);
    print_message("disk full (%ld bytes of filler): %llu files refused in %.1f s, %d log "
                  "line(s)\n",
                  filled, (unsigned long long)(e1 - e0), full_s, lines);
    assert_true(lines >= 1);
    assert_true(lines <= 1 + (int)(full_s / 10.0) + 1); /* once per 10 s, not per file */
    for (int i = 0; i < SESSIONS; i++) {
        struct stat sb;
        assert_int_equal(s_stat_file(k, ids[i], &sb), 0);
        assert_true(s_same_file(&sb, &before[i])); /* the old file stands, whole */
    }
    struct stat sb;
    assert_int_equal(s_stat_file(k, ids[SESSIONS], &sb), -1); /* never written */
}

/* Restarted on the full disk: every session at its last checkpoint (200; the one created
 * while full at 0), none half-loaded, nothing corrupt. How many sessions it restored. */
static size_t s_check_restart(const disk *k, lugre_client *c, const uint32_t *ids)
{
    lugre_session_info *list = NULL;
    size_t n = 0;
    assert_int_equal(lugre_client_list(c, &list, &n), LUGRE_OK);
    assert_int_equal(n, SESSIONS + 1);
    for (size_t i = 0; i < n; i++) {
        uint64_t want = list[i].id == ids[SESSIONS] ? 0 : 200;
        if (list[i].step_index != want)
            fail_msg("session %u restored at step %llu, its checkpoint was %llu", list[i].id,
                     (unsigned long long)list[i].step_index, (unsigned long long)want);
    }
    free(list);
    char corrupt[128];
    snprintf(corrupt, sizeof corrupt, "%s/corrupt", k->state);
    assert_int_equal(s_files_in(corrupt), 0);
    assert_int_equal(s_log_count(k, "(0 corrupt moved aside, 0 left in place)"), 2);
    return n;
}

static void test_disk_full(void **state)
{
    (void)state;
    disk k;
    proc_daemon d;
    lugre_client *c = s_open(&k, &d);
    uint32_t ids[SESSIONS + 1];
    for (int i = 0; i < SESSIONS; i++) {
        lugre_create_opts co;
        lugre_create_opts_init(&co);
        co.label = "diskfaults";
        lugre_session_info info;
        assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_OK);
        ids[i] = info.id;
    }
    struct stat created[SESSIONS], before[SESSIONS + 1];
    s_await_written(&k, ids, SESSIONS, NULL, 0, created); /* at step 0 */
    s_step_all(c, ids, SESSIONS, 0, 100);
    s_await_written(&k, ids, SESSIONS, created, SESSIONS, before); /* at step 100 */
    s_while_full(&k, c, ids, before);

    /* space again: every session written at its steps now, said once */
    assert_int_equal(unlink(k.filler), 0);
    struct stat freed[SESSIONS + 1];
    s_await_written(&k, ids, SESSIONS + 1, before, SESSIONS, freed); /* at step 200 */
    assert_int_equal(s_log_lines(&k, "writing again", 1), 1);
    uint64_t e2 = s_write_errors(c);

    /* full again, more steps refused, then SIGKILL while a pass writes */
    s_fill(&k);
    s_step_all(c, ids, SESSIONS, 200, 300);
    uint64_t e3 = s_await_errors(c, e2);
    lugre_client_destroy(&c);
    assert_int_equal(s_kill_mid_pass(&d, &k), 1);
    c = s_start_client(&d, &k);
    size_t n = s_check_restart(&k, c, ids);
    print_message("space freed: written again (%llu refused before); full again: %llu more "
                  "refused, SIGKILL mid-pass; restarted: %zu sessions, each at its last "
                  "checkpoint, 0 corrupt, %d unfinished temp file(s) removed\n",
                  (unsigned long long)e2, (unsigned long long)(e3 - e2), n,
                  s_log_count(&k, "an unfinished write"));
    lugre_client_destroy(&c);
    unlink(k.filler);
    assert_int_equal(proc_daemon_stop(&d), 0);
    s_disk_gone(&k);
}

/* The id block runs out on a full disk: Create is refused (RESOURCE_EXHAUSTED, saying why)
 * while the sessions there are served, logged once rather than per Create; space again: a
 * Create works. */
static void test_ids_on_full_disk(void **state)
{
    (void)state;
    disk k;
    proc_daemon d;
    lugre_client *c = s_open(&k, &d);
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_OK); /* reserves a block */
    uint32_t first = info.id;
    s_fill(&k);
    int made = 1, rc = LUGRE_OK;
    uint32_t *ids = calloc(2 * ID_BLOCK, sizeof *ids);
    assert_non_null(ids);
    while (made < 2 * ID_BLOCK && (rc = lugre_client_create(c, &co, &info)) == LUGRE_OK)
        ids[made++] = info.id;
    assert_int_equal(rc, LUGRE_ELIMIT);
    print_message("full disk: %d Creates answered from the reserved id block, then: %s\n", made,
                  lugre_client_last_error(c)->message);
    assert_int_equal(made, ID_BLOCK);
    assert_non_null(strstr(lugre_client_last_error(c)->message, "state dir"));
    for (int i = 0; i < 20; i++) /* asking again is refused again, without a line each */
        assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_ELIMIT);
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    assert_int_equal(lugre_client_step(c, first, 0, 10, NULL, &r), LUGRE_OK); /* served */
    assert_int_equal(s_log_lines(&k, "ids not written", 1), 1);
    for (int i = 1; i < made; i++) /* their files could not be written: 4 KiB pages each */
        assert_int_equal(lugre_client_destroy_session(c, ids[i]), LUGRE_OK);
    free(ids);
    assert_int_equal(unlink(k.filler), 0);
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_OK);
    lugre_client_destroy(&c);
    assert_int_equal(proc_daemon_stop(&d), 0);
    s_disk_gone(&k);
}

/* lugred --state-dir dir: its exit status and stderr. */
static void s_expect_refused(const char *dir)
{
    char *argv[] = {(char *)s_lugred,    "--rpc",       "tcp://127.0.0.1:*", "--pub",
                    "tcp://127.0.0.1:*", "--state-dir", (char *)dir,         NULL};
    proc_result r;
    assert_int_equal(proc_run(argv, &r, 30), 0);
    print_message("--state-dir %s: exit status %d: %s", dir, r.status, r.err);
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "state dir"));
    assert_non_null(strstr(r.err, "Read-only file system"));
    char *nl = strchr(r.err, '\n');
    assert_true(nl && nl[1] == '\0'); /* one line */
    proc_result_free(&r);
}

static void test_unwritable_state_dir(void **state)
{
    (void)state;
    disk k;
    s_disk(&k, "size=1m");
    /* a state dir that exists (from an earlier run), then the file system read-only */
    char sessions[128];
    snprintf(sessions, sizeof sessions, "%s/sessions", k.state);
    assert_int_equal(mkdir(k.state, 0700), 0);
    assert_int_equal(mkdir(sessions, 0700), 0);
    assert_int_equal(mount(NULL, k.mnt, NULL, MS_REMOUNT | MS_RDONLY, "size=1m"), 0);
    s_expect_refused(k.state);
    /* one it would have to make */
    char fresh[128];
    snprintf(fresh, sizeof fresh, "%s/new", k.mnt);
    s_expect_refused(fresh);
    s_disk_gone(&k);
}

int main(int argc, char **argv)
{
    int rc = netfault_reexec_tmpfs(argv, "lugre-disk-probe");
    if (rc != NETFAULT_INSIDE)
        return rc;
    s_lugred = argc > 1 ? argv[1] : "lugred";
    signal(SIGPIPE, SIG_IGN);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_disk_full),
        cmocka_unit_test(test_ids_on_full_disk),
        cmocka_unit_test(test_unwritable_state_dir),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
