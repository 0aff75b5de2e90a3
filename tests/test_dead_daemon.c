/* test_dead_daemon.c: every program that follows or drives a daemon notices when it is killed
 * (SIGKILL, so nothing is said on the way out) and says so in the same words, "lugred at EP
 * stopped answering":
 *
 * - a library call on a connection that was up ends with LUGRE_ETIMEOUT and those words;
 * - lugre-dwell (lockstep and real time), `lugre simulate` and `lugre sweep` exit non-zero;
 * - `lugre monitor --no-tty` exits non-zero; `lugre monitor` on a terminal shows it and
 *   picks up again when a daemon is back on the same endpoints.
 *
 * And the other way round, the command interrupted (issue 23, item 4): `lugre simulate --csv`,
 * `lugre sweep` and `lugre paper` given SIGINT or SIGTERM while they step leave no session on
 * the daemon and no file cut short, say "interrupted" and exit 128 + the signal.
 *
 * Each test starts its own lugred on free loopback ports and kills only that pid; it waits on
 * states (a session stepping, a line of output, the follower's exit) with generous deadlines
 * and prints the time from the kill to the follower's exit as a figure: no timed assertion. */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <setjmp.h>
#include <signal.h>
#include <spawn.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "lugre/client.h"
#include "support/client.h"
#include "support/clock.h"
#include "support/fs.h"
#include "support/proc.h"
#include "support/pty.h"

#if !defined(LUGRED_PATH) || !defined(LUGRE_PATH) || !defined(LUGRE_DWELL_PATH)
#error "LUGRED_PATH, LUGRE_PATH and LUGRE_DWELL_PATH must name the built binaries"
#endif

extern char **environ;

#define S_DEADLINE_S 60.0 /* for any state waited on: generous, never a measurement */

static char s_dir[64];

static void s_path(char *out, size_t len, const char *name)
{
    snprintf(out, len, "%s/%s", s_dir, name);
}

static void s_start(proc_daemon *d)
{
    char log[128];
    s_path(log, sizeof log, "lugred.err");
    assert_int_equal(proc_lugred_start(d, LUGRED_PATH, "warn", NULL, log, 30), 0);
}

/* The kill; returns the time it happened. */
static double s_kill(proc_daemon *d)
{
    assert_int_equal(kill(d->pid, SIGKILL), 0);
    double t = now_s();
    waitpid(d->pid, NULL, 0);
    d->pid = 0;
    return t;
}

/* Waits until some session of the daemon has taken more than `steps` steps. */
static void s_wait_stepping(const char *ep, uint64_t steps)
{
    lugre_client *c = client_ready(ep);
    double end = now_s() + S_DEADLINE_S;
    int ok = 0;
    while (!ok && now_s() < end) {
        lugre_session_info *v = NULL;
        size_t n = 0;
        if (lugre_client_list(c, &v, &n) == LUGRE_OK)
            for (size_t i = 0; i < n; i++)
                ok |= v[i].step_index > steps;
        free(v);
        if (!ok)
            sleep_s(0.05);
    }
    lugre_client_destroy(&c);
    assert_true(ok);
}

static void s_words(char *out, size_t len, const char *ep)
{
    snprintf(out, len, LUGRE_STOPPED_ANSWERING, ep);
}

/* Runs argv against a fresh lugred (EP substituted for "@RPC"), waits until it steps, kills
 * the daemon and checks the follower's exit and words; prints the detection time. */
static void s_follower_notices(const char *name, char **argv)
{
    proc_daemon d;
    s_start(&d);
    for (char **a = argv; *a; a++)
        if (strcmp(*a, "@RPC") == 0)
            *a = d.rpc;
    char out[128], err[128], words[300];
    s_path(out, sizeof out, "follower.out");
    s_path(err, sizeof err, "follower.err");
    pid_t pid = proc_spawn_files(argv, out, err);
    assert_true(pid > 0);
    s_wait_stepping(d.rpc, 100);
    double t_kill = s_kill(&d);
    int st = proc_wait(pid, S_DEADLINE_S);
    double took = now_s() - t_kill;
    char *text = (char *)fs_read_file(err, NULL);
    s_words(words, sizeof words, d.rpc);
    if (!text || !strstr(text, words))
        print_message("%s said: %s\n", name, text ? text : "(nothing)");
    assert_non_null(text);
    assert_non_null(strstr(text, words));
    free(text);
    assert_int_not_equal(st, 0);
    assert_true(st < 128); /* it exited, it was not killed at the deadline */
    print_message("detection: %s exited %.2f s after lugred was killed\n", name, took);
}

/* ---- the library ---------------------------------------------------------------------- */

static void library_call_says_stopped_answering(void **state)
{
    (void)state;
    proc_daemon d;
    s_start(&d);
    lugre_client *c = client_ready(d.rpc);
    lugre_session_info info;
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_OK);
    assert_int_equal(lugre_client_down_ms(c), 0);
    double t_kill = s_kill(&d);
    lugre_session_detail det;
    int rc = lugre_client_get(c, info.id, &det);
    double took = now_s() - t_kill;
    assert_int_equal(rc, LUGRE_ETIMEOUT);
    char words[300];
    s_words(words, sizeof words, d.rpc);
    assert_string_equal(lugre_client_last_error(c)->message, words);
    assert_true(lugre_client_down_ms(c) > 0);
    /* the next call says the same without waiting as long again */
    double t1 = now_s();
    assert_int_equal(lugre_client_get(c, info.id, &det), LUGRE_ETIMEOUT);
    assert_string_equal(lugre_client_last_error(c)->message, words);
    print_message("detection: a Get returned %.2f s after the kill; the next %.2f s\n", took,
                  now_s() - t1);
    lugre_client_destroy(&c);
}

/* ---- the programs that drive sessions ---------------------------------------------------- */

static void dwell_lockstep_notices(void **state)
{
    (void)state;
    char *argv[] = {LUGRE_DWELL_PATH, "--server",   "@RPC",   "--stations",
                    "1:100000",       "--duration", "100000", NULL};
    s_follower_notices("lugre-dwell (lockstep)", argv);
}

static void dwell_realtime_notices(void **state)
{
    (void)state;
    char *argv[] = {LUGRE_DWELL_PATH, "--server",    "@RPC",   "--stations",
                    "1:100000",       "--duration",  "100000", "--mode",
                    "realtime",       "--rt-factor", "20",     NULL};
    s_follower_notices("lugre-dwell (realtime)", argv);
}

static void simulate_notices(void **state)
{
    (void)state;
    char *argv[] = {LUGRE_PATH,   "--server", "@RPC",    "simulate", "--preset",
                    "paper-fig4", "--until",  "1000000", "--quiet",  NULL};
    s_follower_notices("lugre simulate", argv);
}

static void sweep_notices(void **state)
{
    (void)state;
    char *argv[] = {LUGRE_PATH, "--server", "@RPC",   "sweep",      "--preset", "paper-fig4",
                    "--until",  "100000",   "--vary", "k=1:100:20", NULL};
    s_follower_notices("lugre sweep", argv);
}

/* ---- the monitor ------------------------------------------------------------------------- */

/* A real-time session stepping on its own (fast), for the monitors to follow. */
static uint32_t s_running_session(const char *ep)
{
    lugre_client *c = client_ready(ep);
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.mode = LUGRE_MODE_REALTIME;
    co.realtime_factor = 10;
    co.stream = 1;
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_OK);
    lugre_client_destroy(&c);
    s_wait_stepping(ep, 10);
    return info.id;
}

static void monitor_no_tty_exits(void **state)
{
    (void)state;
    proc_daemon d;
    s_start(&d);
    s_running_session(d.rpc);
    char out[128], err[128], words[300];
    s_path(out, sizeof out, "monitor.out");
    s_path(err, sizeof err, "monitor.err");
    char *argv[] = {LUGRE_PATH, "--server", d.rpc, "monitor", "--no-tty", NULL};
    pid_t pid = proc_spawn_files(argv, out, err);
    assert_true(pid > 0);
    assert_true(fs_wait_for(out, 0, "monitor ", S_DEADLINE_S)); /* its first status line */
    double t_kill = s_kill(&d);
    int st = proc_wait(pid, S_DEADLINE_S);
    double took = now_s() - t_kill;
    s_words(words, sizeof words, d.rpc);
    assert_true(fs_wait_for(err, 0, words, 0));
    assert_int_equal(st, 1);
    print_message("detection: lugre monitor --no-tty exited %.2f s after the kill\n", took);
}

/* Reads what the pty shows into buf (keeping the tail) until needle appears or timeout_s. */
static void monitor_tty_shows_and_picks_up(void **state)
{
    (void)state;
    proc_daemon d;
    s_start(&d);
    s_running_session(d.rpc);
    char rpc[256], pub[256], words[300];
    snprintf(rpc, sizeof rpc, "%s", d.rpc);
    snprintf(pub, sizeof pub, "%s", d.pub);
    char *argv[] = {LUGRE_PATH, "--server", rpc, "monitor", "--refresh", "10", NULL};
    int master = -1;
    pid_t pid = pty_spawn(argv, 40, 200, &master);
    assert_true(pid > 0);
    static char screen[1 << 16];
    size_t len = 0;
    assert_true(pty_wait(master, screen, sizeof screen, &len, "q quits, p pauses", 30));
    double t_kill = s_kill(&d);
    s_words(words, sizeof words, rpc);
    len = 0;
    assert_true(pty_wait(master, screen, sizeof screen, &len, words, S_DEADLINE_S));
    double took = now_s() - t_kill;
    /* a daemon back on the same endpoints: the monitor follows it again */
    char *dargv[] = {LUGRED_PATH, "--rpc", rpc, "--pub", pub, "--log-level", "warn", NULL};
    assert_int_equal(proc_daemon_start(&d, dargv, 30), 0);
    len = 0;
    assert_true(
        pty_wait(master, screen, sizeof screen, &len, "lugred answers again", S_DEADLINE_S));
    assert_true(pty_wait(master, screen, sizeof screen, &len, "q quits, p pauses", S_DEADLINE_S));
    assert_int_equal(write(master, "q", 1), 1);
    pty_wait(master, screen, sizeof screen, &len, NULL, 5);
    int st = proc_wait(pid, S_DEADLINE_S);
    close(master);
    proc_daemon_stop(&d);
    assert_int_equal(st, 0);
    print_message("detection: lugre monitor on a terminal showed it %.2f s after the kill\n", took);
}

/* ---- interrupted commands ----------------------------------------------------------------- */

static uint32_t s_sessions(const char *ep)
{
    lugre_client *c = client_ready(ep);
    lugre_session_info *v = NULL;
    size_t n = 0;
    assert_int_equal(lugre_client_list(c, &v, &n), LUGRE_OK);
    free(v);
    lugre_client_destroy(&c);
    return (uint32_t)n;
}

/* argv (with "@RPC") against a fresh lugred, sig once it steps: exit 128 + sig, "interrupted",
 * no session left; returns its stderr (caller frees). */
static char *s_interrupted(char **argv, int sig)
{
    proc_daemon d;
    s_start(&d);
    for (char **a = argv; *a; a++)
        if (strcmp(*a, "@RPC") == 0)
            *a = d.rpc;
    char out[128], err[128];
    s_path(out, sizeof out, "cmd.out");
    s_path(err, sizeof err, "cmd.err");
    pid_t pid = proc_spawn_files(argv, out, err);
    assert_true(pid > 0);
    s_wait_stepping(d.rpc, 1000);
    assert_int_equal(kill(pid, sig), 0);
    int st = proc_wait(pid, S_DEADLINE_S);
    char *text = (char *)fs_read_file(err, NULL);
    assert_non_null(text);
    if (st != 128 + sig || !strstr(text, "interrupted"))
        print_message("exit %d, stderr:\n%s\n", st, text);
    assert_int_equal(st, 128 + sig);
    assert_non_null(strstr(text, "interrupted"));
    assert_int_equal(s_sessions(d.rpc), 0); /* nothing left behind on the daemon */
    assert_int_equal(proc_daemon_stop(&d), 0);
    return text;
}

static void simulate_interrupted_leaves_nothing(void **state)
{
    (void)state;
    char csv[128], part[160];
    s_path(csv, sizeof csv, "trace.csv");
    snprintf(part, sizeof part, "%s.part", csv);
    char *argv[] = {LUGRE_PATH, "--server", "@RPC",  "simulate", "--preset", "paper-fig4",
                    "--until",  "1000000",  "--csv", csv,        "--quiet",  NULL};
    char *err = s_interrupted(argv, SIGINT);
    assert_non_null(strstr(err, "not written"));
    assert_non_null(strstr(err, "destroyed"));
    free(err);
    assert_int_not_equal(access(csv, F_OK), 0); /* no file cut mid-row */
    assert_int_not_equal(access(part, F_OK), 0);
}

static void sweep_interrupted_leaves_nothing(void **state)
{
    (void)state;
    char *argv[] = {LUGRE_PATH, "--server", "@RPC",   "sweep",      "--preset", "paper-fig4",
                    "--until",  "100000",   "--vary", "k=1:100:20", NULL};
    char *err = s_interrupted(argv, SIGTERM);
    assert_non_null(strstr(err, "sessions destroyed"));
    free(err);
}

static void paper_interrupted_leaves_nothing_cut(void **state)
{
    (void)state;
    char dir[128], report[160];
    s_path(dir, sizeof dir, "paper");
    snprintf(report, sizeof report, "%s/report.md", dir);
    char *argv[] = {LUGRE_PATH, "--server", "@RPC", "paper", "--out", dir, "--quiet", NULL};
    char *err = s_interrupted(argv, SIGINT);
    print_message("%s", err);
    assert_non_null(strstr(err, "no report.md"));
    free(err);
    assert_int_equal(fs_count_files(dir, ".part"), 0); /* no trace or figure cut short */
    assert_int_not_equal(access(report, F_OK), 0);
}

/* A monitor that starts after the ring dropped the session's first samples records what the
 * ring still holds, counts nothing as lost and exits 0 (issue 23, item 7). */
static void monitor_late_start_loses_nothing(void **state)
{
    (void)state;
    proc_daemon d;
    s_start(&d);
    lugre_client *c = client_ready(d.rpc);
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.stream = 1;
    co.ring_capacity = 100;
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_OK);
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    assert_int_equal(lugre_client_step(c, info.id, 0, 1000, NULL, &r), LUGRE_OK);
    lugre_client_destroy(&c);
    char rec[128], sum[128], out[128], err[128], sid[16];
    s_path(rec, sizeof rec, "late.csv");
    s_path(sum, sizeof sum, "late.json");
    s_path(out, sizeof out, "late.out");
    s_path(err, sizeof err, "late.err");
    snprintf(sid, sizeof sid, "%u", (unsigned)info.id);
    char *argv[] = {LUGRE_PATH, "--server",  d.rpc, "monitor",    sid, "--no-tty", "--record",
                    rec,        "--summary", sum,   "--duration", "1", NULL};
    pid_t pid = proc_spawn_files(argv, out, err);
    assert_true(pid > 0);
    int st = proc_wait(pid, S_DEADLINE_S);
    char *json = (char *)fs_read_file(sum, NULL);
    if (st != 0)
        print_message("exit %d; summary %s\n", st, json ? json : "(none)");
    assert_int_equal(st, 0);
    assert_non_null(json);
    int keys = 0; /* every "lost" of the summary, the session's and the total, is 0 */
    for (const char *p = strstr(json, "\"lost\":"); p; p = strstr(p + 1, "\"lost\":")) {
        keys++;
        assert_int_equal(strtol(p + 7, NULL, 10), 0);
    }
    assert_true(keys > 0);
    free(json);
    assert_int_equal(proc_daemon_stop(&d), 0);
}

static int s_setup(void **state)
{
    (void)state;
    snprintf(s_dir, sizeof s_dir, "/tmp/lugre-dead-XXXXXX");
    return mkdtemp(s_dir) ? 0 : -1;
}

static int s_teardown(void **state)
{
    (void)state;
    fs_rm_rf(s_dir);
    return 0;
}

int main(void)
{
    signal(SIGPIPE, SIG_IGN);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(library_call_says_stopped_answering),
        cmocka_unit_test(dwell_lockstep_notices),
        cmocka_unit_test(dwell_realtime_notices),
        cmocka_unit_test(simulate_notices),
        cmocka_unit_test(sweep_notices),
        cmocka_unit_test(monitor_no_tty_exits),
        cmocka_unit_test(monitor_tty_shows_and_picks_up),
        cmocka_unit_test(simulate_interrupted_leaves_nothing),
        cmocka_unit_test(sweep_interrupted_leaves_nothing),
        cmocka_unit_test(monitor_late_start_loses_nothing),
        cmocka_unit_test(paper_interrupted_leaves_nothing_cut),
    };
    return cmocka_run_group_tests(tests, s_setup, s_teardown);
}
