/* test_shutdown_truth.c: lugred (argv[1]) whose --state-dir, a tmpfs in a mount namespace of
 * the test's own (it runs itself again inside `unshare -m`), turns read-only while it runs:
 * session 1 checkpointed at step 100, then the disk read-only, session 2 created and session
 * 1 stepped to 200. While it lasts Stats counts both as not durable and Get says so for each;
 * at SIGTERM the last lines say exactly what is on disk ("1 of 2 sessions saved; session 2
 * not saved: Read-only file system; session 1 saved at step 100, not 200") and the exit status
 * is 1. Restarted on the disk made writable again, session 1 is back at step 100 and session
 * 2 is not: what the lines said. Without root or `unshare -m` it exits 77 (SKIPPED), or fails
 * with LUGRE_TESTS_NO_SKIP set (CI). */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <unistd.h>

#include "lugre/client.h"
#include "support/clock.h"
#include "support/fs.h"
#include "support/netfault.h"
#include "support/proc.h"

#define S_DEADLINE_S 60.0 /* a state waited on, never a measurement */

static const char *s_lugred;

static lugre_client *s_client(const char *ep)
{
    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, ep, NULL), LUGRE_OK);
    return c;
}

static long s_size(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (long)st.st_size : 0;
}

static void s_start(proc_daemon *d, const char *state, const char *log)
{
    const char *extra[] = {"--state-dir", state, "--checkpoint-interval", "0.1", NULL};
    assert_int_equal(proc_lugred_start(d, s_lugred, "debug", extra, log, 30), 0);
}

/* The state dir read-only: the tmpfs remounted so, or (when a file open for writing, the lock,
 * keeps the kernel from it) a read-only bind mount of it over itself. */
static int s_readonly(const char *mnt)
{
    if (mount(NULL, mnt, NULL, MS_REMOUNT | MS_RDONLY, NULL) == 0) {
        print_message("the tmpfs remounted read-only\n");
        return 0;
    }
    int e = errno;
    assert_int_equal(mount(mnt, mnt, NULL, MS_BIND, NULL), 0);
    assert_int_equal(mount(NULL, mnt, NULL, MS_BIND | MS_REMOUNT | MS_RDONLY, NULL), 0);
    print_message("the tmpfs bound read-only over itself (remount: %s)\n", strerror(e));
    return 1;
}

/* Undoes s_readonly. */
static void s_writable(const char *mnt, int bound)
{
    if (bound)
        assert_int_equal(umount2(mnt, 0), 0); /* the bind mount; the tmpfs under it is rw */
    else
        assert_int_equal(mount(NULL, mnt, NULL, MS_REMOUNT, NULL), 0);
}

static void shutdown_tells_what_is_on_disk(void **state)
{
    (void)state;
    char mnt[64], dir[96], log[64];
    assert_non_null(fs_temp_dir(mnt, sizeof mnt, "lugre-ro"));
    assert_int_equal(mount("tmpfs", mnt, "tmpfs", 0, "size=16m"), 0);
    snprintf(dir, sizeof dir, "%s/state", mnt);
    snprintf(log, sizeof log, "/tmp/lugre-ro-log-XXXXXX");
    int fd = mkstemp(log);
    assert_true(fd >= 0);
    close(fd);

    proc_daemon d;
    s_start(&d, dir, log);
    lugre_client *c = s_client(d.rpc);
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    lugre_session_info s1, s2;
    assert_int_equal(lugre_client_create(c, &co, &s1), LUGRE_OK);
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    long from = s_size(log);
    assert_int_equal(lugre_client_step(c, s1.id, 0, 100, NULL, &r), LUGRE_OK);
    /* a checkpoint pass after the steps: session 1 on disk at step 100 */
    assert_true(fs_wait_for(log, from, "checkpoint: 1 sessions in", S_DEADLINE_S));

    int bound = s_readonly(mnt);
    assert_int_equal(lugre_client_create(c, &co, &s2), LUGRE_OK);
    assert_int_equal(lugre_client_step(c, s1.id, 100, 100, NULL, &r), LUGRE_OK);
    assert_int_equal(r.step_index, 200);
    /* while it lasts: both not durable, in Stats and in Get */
    lugre_stats st;
    double end = now_s() + S_DEADLINE_S;
    do {
        assert_int_equal(lugre_client_stats(c, &st), LUGRE_OK);
        if (st.state_unsaved_sessions < 2)
            sleep_s(0.05);
    } while (st.state_unsaved_sessions < 2 && now_s() < end);
    assert_int_equal(st.state_unsaved_sessions, 2);
    assert_true(st.state_write_errors > 0);
    lugre_session_detail det;
    assert_int_equal(lugre_client_get(c, s1.id, &det), LUGRE_OK);
    assert_true(det.info.state_unsaved);
    assert_int_equal(lugre_client_get(c, s2.id, &det), LUGRE_OK);
    assert_true(det.info.state_unsaved);
    lugre_client_destroy(&c);

    from = s_size(log);
    assert_int_equal(proc_daemon_stop(&d), 1); /* something was not saved */
    char *text = (char *)fs_read_file(log, NULL);
    assert_non_null(text);
    const char *tail = text + from;
    char want[256];
    snprintf(want, sizeof want, "state: 1 of 2 sessions saved in %s", dir);
    if (!strstr(tail, want))
        print_message("the last lines:\n%s\n", tail);
    assert_non_null(strstr(tail, want));
    snprintf(want, sizeof want, "session %u not saved: Read-only file system", s2.id);
    assert_non_null(strstr(tail, want));
    snprintf(want, sizeof want, "session %u saved at step 100, not 200 (Read-only file system)",
             s1.id);
    assert_non_null(strstr(tail, want));
    assert_null(strstr(tail, "state: 2 sessions saved")); /* the old untrue line */
    free(text);

    /* the disk writable again: what comes back is what the lines said */
    s_writable(mnt, bound);
    s_start(&d, dir, log);
    c = s_client(d.rpc);
    assert_int_equal(lugre_client_get(c, s1.id, &det), LUGRE_OK);
    assert_int_equal(det.info.step_index, 100);
    assert_false(det.info.state_unsaved);
    assert_int_equal(lugre_client_get(c, s2.id, &det), LUGRE_ENOTFOUND);
    lugre_client_destroy(&c);
    from = s_size(log);
    assert_int_equal(proc_daemon_stop(&d), 0); /* everything there is on disk */
    assert_true(fs_wait_for(log, from, "state: 1 of 1 sessions saved in", 0));
    umount2(mnt, MNT_DETACH);
    rmdir(mnt);
    unlink(log);
}

int main(int argc, char **argv)
{
    int rc = netfault_reexec_tmpfs(argv, "lugre-ro-probe");
    if (rc != NETFAULT_INSIDE)
        return rc;
    s_lugred = argc > 1 ? argv[1] : "lugred";
    signal(SIGPIPE, SIG_IGN);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(shutdown_tells_what_is_on_disk),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
