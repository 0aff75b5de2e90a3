/* test_cli_run_restore.c: `lugre restore SNAP --into ID` and `lugre run ID` against lugred as
 * a process (#23):
 * - run, snapshot, run more, restore --into, run: `lugre trace ID` afterwards reads t that
 *   never goes back (the abandoned branch left the ring), the restored branch whole, and the
 *   samples before the snapshot still there;
 * - `lugre run ID` without --until runs open-ended until SIGINT (Ctrl-C) or SIGTERM, then stops
 *   the run and prints the step and t it stopped at, which Get confirms; lockstep and real time.
 * argv[1] lugre, argv[2] lugred. */
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "lugre/client.h"
#include "support/clock.h"
#include "support/fs.h"
#include "support/proc.h"

#define DEADLINE_S 60.0 /* generous: a state waited on, not a measurement */

static const char *s_lugre, *s_lugred;

/* `lugre --server EP ARGS...` to completion, exit status 0 expected; its stdout (malloc'd). */
static char *s_cli(const proc_daemon *d, const char *const *args)
{
    char *argv[16] = {(char *)s_lugre, "--server", (char *)d->rpc};
    int n = 3;
    for (; args[n - 3]; n++)
        argv[n] = (char *)args[n - 3];
    argv[n] = NULL;
    proc_result r;
    assert_int_equal(proc_run(argv, &r, 120), 0);
    if (r.status != 0)
        fail_msg("lugre %s: exit %d: %s", args[0], r.status, r.err);
    free(r.err);
    return r.out;
}

static lugre_client *s_client(const char *ep)
{
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.timeout_ms = 10000;
    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, ep, &o), LUGRE_OK);
    return c;
}

/* Waits until the session's running flag is `running`; its info then. */
static lugre_session_info s_wait_running(lugre_client *c, uint32_t id, int running)
{
    lugre_session_detail d;
    double end = now_s() + DEADLINE_S;
    for (;;) {
        assert_int_equal(lugre_client_get(c, id, &d), LUGRE_OK);
        if (d.info.running == running || now_s() > end)
            break;
        sleep_s(0.01);
    }
    assert_int_equal(d.info.running, running);
    return d.info;
}

/* `lugre run ID --until T`, then waits for the run's end. */
static void s_run_until(const proc_daemon *d, lugre_client *c, const char *id, const char *t)
{
    free(s_cli(d, (const char *[]){"run", id, "--until", t, NULL}));
    lugre_session_info i = s_wait_running(c, (uint32_t)atoi(id), 0);
    assert_true(i.t == atof(t));
}

static void test_trace_after_restore_into_is_monotone(void **state)
{
    (void)state;
    proc_daemon d;
    assert_int_equal(proc_lugred_start(&d, s_lugred, "warn", NULL, NULL, 20), 0);
    lugre_client *c = s_client(d.rpc);
    char id[32], dir[256], snap[300];
    char *out = s_cli(&d, (const char *[]){"create", "--ring", "1000", NULL});
    snprintf(id, sizeof id, "%ld", strtol(out, NULL, 10));
    free(out);
    assert_non_null(fs_temp_dir(dir, sizeof dir, "lugre-cut"));
    snprintf(snap, sizeof snap, "%s/snap", dir);
    s_run_until(&d, c, id, "1");
    free(s_cli(&d, (const char *[]){"snapshot", id, "--out", snap, NULL}));
    s_run_until(&d, c, id, "2");
    free(s_cli(&d, (const char *[]){"restore", snap, "--into", id, NULL}));
    s_run_until(&d, c, id, "1.5");
    out = s_cli(&d, (const char *[]){"trace", id, NULL});
    /* t,x,... rows: t never goes back, 100 before the snapshot and 50 after */
    char *line = strchr(out, '\n');
    assert_non_null(line);
    size_t rows = 0;
    double prev = -1, last = 0;
    for (char *p = line + 1; *p; p = strchr(p, '\n') + 1) {
        double t = strtod(p, NULL);
        if (!(t > prev))
            fail_msg("row %zu: t %g after %g: the trace goes back in time", rows + 1, t, prev);
        prev = last = t;
        rows++;
        if (!strchr(p, '\n'))
            break;
    }
    assert_int_equal(rows, 150);
    assert_true(last > 1.49 && last < 1.51);
    free(out);
    fs_rm_rf(dir);
    lugre_client_destroy(&c);
    assert_int_equal(proc_daemon_stop(&d), 0);
}

/* `lugre run ID` on a session of the given mode, stopped by sig once it runs. */
static void s_open_run(const char *mode_flag, int sig)
{
    proc_daemon d;
    assert_int_equal(proc_lugred_start(&d, s_lugred, "warn", NULL, NULL, 20), 0);
    lugre_client *c = s_client(d.rpc);
    char id[32];
    char *out = s_cli(&d, (const char *[]){"create", mode_flag, "1", NULL});
    snprintf(id, sizeof id, "%ld", strtol(out, NULL, 10));
    free(out);
    char dir[256], outp[300], errp[300];
    assert_non_null(fs_temp_dir(dir, sizeof dir, "lugre-run"));
    snprintf(outp, sizeof outp, "%s/out", dir);
    snprintf(errp, sizeof errp, "%s/err", dir);
    char *argv[] = {(char *)s_lugre, "--server", d.rpc, "run", id, NULL};
    pid_t pid = proc_spawn_files(argv, outp, errp);
    assert_true(pid > 0);
    /* it says so once its Run is sent (and Ctrl-C is its own): a real-time session runs
     * from its Create on, so running alone does not tell */
    char *err = NULL;
    for (double end = now_s() + DEADLINE_S; now_s() < end; sleep_s(0.01)) {
        free(err);
        err = (char *)fs_read_file(errp, NULL);
        if (err && strstr(err, "Ctrl-C stops it"))
            break;
    }
    assert_non_null(err);
    if (!strstr(err, "Ctrl-C stops it"))
        fail_msg("lugre run did not start: %s", err);
    free(err);
    /* it keeps running: a step later than now comes */
    lugre_session_info a = s_wait_running(c, (uint32_t)atoi(id), 1), b = a;
    for (double end = now_s() + DEADLINE_S; b.step_index == a.step_index && now_s() < end;)
        b = s_wait_running(c, (uint32_t)atoi(id), 1);
    assert_true(b.step_index > a.step_index);
    kill(pid, sig);
    assert_int_equal(proc_wait(pid, DEADLINE_S), 0);
    lugre_session_info end = s_wait_running(c, (uint32_t)atoi(id), 0);
    char *said = (char *)fs_read_file(outp, NULL);
    err = (char *)fs_read_file(errp, NULL);
    assert_non_null(said);
    assert_non_null(err);
    char want[128];
    snprintf(want, sizeof want, "session %s stopped at step %llu t ", id,
             (unsigned long long)end.step_index);
    if (!strstr(said, want))
        fail_msg("stdout %s (want %s...), stderr %s", said, want, err);
    free(said);
    free(err);
    fs_rm_rf(dir);
    lugre_client_destroy(&c);
    assert_int_equal(proc_daemon_stop(&d), 0);
}

static void test_open_run_lockstep_sigint(void **state)
{
    (void)state;
    s_open_run("--ring", SIGINT);
}

static void test_open_run_realtime_sigterm(void **state)
{
    (void)state;
    s_open_run("--realtime", SIGTERM);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_cli_run_restore LUGRE LUGRED\n");
        return 2;
    }
    s_lugre = argv[1];
    s_lugred = argv[2];
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_trace_after_restore_into_is_monotone),
        cmocka_unit_test(test_open_run_lockstep_sigint),
        cmocka_unit_test(test_open_run_realtime_sigterm),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
