/* test_monitor.c: `lugre monitor`, `lugre plot` and `lugre paper` as processes, against lugred
 * as a process on loopback with free ports.
 *
 * - the monitor's recording of a run equals, byte for byte, the trace the stepping
 *   client saw, for a lockstep session stepped here through the client library (the monitor
 *   joining late, so the start comes back from the ring), and equals the ring of a real-time
 *   session;
 * - with a tiny ring and a stalled monitor (SIGSTOP while the session steps far past the ring,
 *   against a lugred whose PUB queue holds one message), the lost count it reports equals the
 *   samples missing from its recording, and every missing sample is one the ring could no
 *   longer hold;
 * - `lugre plot` writes a PNG (signature checked) and an SVG, and says clearly when gnuplot is
 *   missing;
 * - `lugre paper --quick` writes the report with every study, claim and figure;
 * - on a terminal (a pty) p pauses the view (its top line keeps saying PAUSED, for how long,
 *   and shows a daemon that stopped answering) and q ends the monitor; the header follows a
 *   Reset. */
#define _XOPEN_SOURCE 700 /* posix_openpt, grantpt, unlockpt, ptsname */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <setjmp.h>
#include <signal.h>
#include <spawn.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "lugre/client.h"
#include "support/proc.h"
#include "support/clock.h"
#include "support/client.h"
#include "support/fs.h"
#include "support/pty.h"
#include "trace_csv.h"

#if !defined(LUGRED_PATH) || !defined(LUGRE_PATH)
#error "LUGRED_PATH and LUGRE_PATH must name the built binaries"
#endif

extern char **environ;

static proc_daemon s_lugred; /* ordinary */
static proc_daemon s_lossy;  /* --pub-hwm 1: its stream drops under bursts */
static char s_dir[64];       /* scratch directory of this run */

/* --until-idle for monitors the tests end by SIGTERM: only so that one left behind by a failed
 * test ends on its own */
#define S_LONG_IDLE "120000"

/* ---- processes and files ------------------------------------------------------------------ */

static void s_path(char *out, size_t len, const char *name)
{
    snprintf(out, len, "%s/%s", s_dir, name);
}

/* A number member of a flat JSON object ("key":123), or -1. */
static double s_json_num(const char *json, const char *key)
{
    char pat[64];
    snprintf(pat, sizeof pat, "\"%s\":", key);
    const char *p = json ? strstr(json, pat) : NULL;
    return p ? strtod(p + strlen(pat), NULL) : -1;
}

static size_t s_lines(const char *s)
{
    size_t n = 0;
    for (; s && *s; s++)
        n += *s == '\n';
    return n;
}

/* The whole lines of the file that begin with prefix (NULL: all of them). */
static size_t s_file_lines(const char *path, const char *prefix)
{
    char *s = (char *)fs_read_file(path, NULL);
    size_t n = 0, plen = prefix ? strlen(prefix) : 0;
    for (const char *p = s; p && *p;) {
        const char *e = strchr(p, '\n');
        if (!e)
            break; /* a row still being written */
        n += !prefix || strncmp(p, prefix, plen) == 0;
        p = e + 1;
    }
    free(s);
    return n;
}

/* Waits until the recording holds at least `rows` such lines. A monitor is ended this way
 * (then SIGTERM, on which it writes its summary and exits 0 unless samples were lost) rather
 * than by --until-idle, which a stall anywhere on a loaded machine would set off early. */
static int s_wait_rows(const char *path, const char *prefix, size_t rows, double timeout_s)
{
    double end = now_s() + timeout_s;
    while (now_s() < end) {
        if (s_file_lines(path, prefix) >= rows)
            return 1;
        sleep_s(0.05);
    }
    return s_file_lines(path, prefix) >= rows;
}

/* SIGTERM, and the monitor's exit status. */
static int s_stop(pid_t pid)
{
    assert_int_equal(kill(pid, SIGTERM), 0);
    return proc_wait(pid, 60);
}

/* ---- fixtures --------------------------------------------------------------------------- */

static int s_setup(void **state)
{
    (void)state;
    if (!fs_temp_dir(s_dir, sizeof s_dir, "lugre-test-monitor"))
        return -1;
    char *a[] = {
        LUGRED_PATH, "--rpc", "tcp://127.0.0.1:*", "--pub", "tcp://127.0.0.1:*", "--log-level",
        "warn",      NULL};
    char *b[] = {LUGRED_PATH,   "--rpc", "tcp://127.0.0.1:*", "--pub", "tcp://127.0.0.1:*",
                 "--log-level", "warn",  "--pub-hwm",         "1",     NULL};
    if (proc_daemon_start(&s_lugred, a, 20) != 0 || proc_daemon_start(&s_lossy, b, 20) != 0) {
        fprintf(stderr, "lugred did not start\n");
        return -1;
    }
    return 0;
}

static int s_teardown(void **state)
{
    (void)state;
    int rc = proc_daemon_stop(&s_lugred) == 0 && proc_daemon_stop(&s_lossy) == 0 ? 0 : -1;
    if (fs_rm_rf(s_dir) != 0)
        rc = -1;
    return rc;
}

static uint32_t s_create(lugre_client *c, lugre_mode mode, double rt, uint32_t batch, uint32_t ring)
{
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.preset = "paper-fig4";
    co.mode = mode;
    co.realtime_factor = rt;
    co.stream = 1;
    co.batch_samples = batch;
    co.ring_capacity = ring;
    co.label = "test-monitor";
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c, &co, &info), LUGRE_OK);
    return info.id;
}

/* Starts `lugre monitor ID --record` against ep; files named after tag. */
static pid_t s_monitor(const char *ep, uint32_t id, const char *tag, const char *idle_ms)
{
    char sid[16], rec[128], sum[128], out[128], err[128], n[64];
    snprintf(sid, sizeof sid, "%u", (unsigned)id);
    snprintf(n, sizeof n, "%s.csv", tag);
    s_path(rec, sizeof rec, n);
    snprintf(n, sizeof n, "%s.json", tag);
    s_path(sum, sizeof sum, n);
    snprintf(n, sizeof n, "%s.out", tag);
    s_path(out, sizeof out, n);
    snprintf(n, sizeof n, "%s.err", tag);
    s_path(err, sizeof err, n);
    char *argv[] = {LUGRE_PATH,  "--server", (char *)ep, "monitor",      sid,
                    "--no-tty",  "--record", rec,        "--until-idle", (char *)idle_ms,
                    "--summary", sum,        NULL};
    pid_t pid = proc_spawn_files(argv, out, err);
    assert_true(pid > 0);
    assert_true(fs_wait_for(err, 0, "following session", 30));
    return pid;
}

/* A row as the programs write it (client/common's number format). */
static void s_row(FILE *f, const lugre_step_result *r)
{
    lugre_sample s = {0,          r->t,         r->state.x,   r->state.v, r->state.z,
                      r->state.l, r->outputs.F, r->inputs.vp, r->inputs.u};
    trace_csv_row(f, &s);
}

/* ---- the recording equals the trace -------------------------------------------------------- */

/* A controller-like lockstep loop: one step per request with new inputs each time, every
 * reply written as a row. The monitor joins after 300 steps (read back from the ring) and
 * follows the stream for the remaining 1700. */
static void recording_equals_lockstep_trace(void **state)
{
    (void)state;
    lugre_client *c = client_ready(s_lugred.rpc);
    uint32_t id = s_create(c, LUGRE_MODE_LOCKSTEP, 0, 0, 0);
    char ref[128];
    s_path(ref, sizeof ref, "stepper.csv");
    FILE *f = fopen(ref, "w");
    assert_non_null(f);
    fputs("t,x,v,z,l,F,vp,u\n", f);
    pid_t mon = 0;
    lugre_step_result r = {0};
    for (uint64_t k = 0; k < 2000; k++) {
        if (k == 300)
            mon = s_monitor(s_lugred.rpc, id, "lockstep", S_LONG_IDLE);
        lugre_inputs in = {2.0 + sin(0.01 * (double)k), 0.1 * cos(0.02 * (double)k)};
        assert_int_equal(lugre_client_step(c, id, k, 1, &in, &r), LUGRE_OK);
        s_row(f, &r);
    }
    assert_int_equal(fclose(f), 0);
    char rec[128], sum[128];
    s_path(rec, sizeof rec, "lockstep.csv");
    s_path(sum, sizeof sum, "lockstep.json");
    assert_true(s_wait_rows(rec, NULL, 2001, 60));
    assert_int_equal(s_stop(mon), 0);
    size_t la, lb;
    char *a = (char *)fs_read_file(ref, &la), *b = (char *)fs_read_file(rec, &lb);
    assert_non_null(a);
    assert_non_null(b);
    assert_int_equal(s_lines(b), 2001);
    assert_int_equal(la, lb);
    assert_memory_equal(a, b, la);
    char *js = (char *)fs_read_file(sum, NULL);
    assert_true(s_json_num(js, "lost") == 0);
    assert_true(s_json_num(js, "recorded") == 2000);
    assert_true(s_json_num(js, "filled") >= 300); /* the first 300 came from the ring */
    free(js);
    free(a);
    free(b);
    lugre_client_destroy_session(c, id);
    lugre_client_destroy(&c);
}

/* A real-time session (factor 10: 1000 steps a second) for about 1.5 s: the recording equals
 * the session's ring read back afterwards. */
static void recording_equals_realtime_ring(void **state)
{
    (void)state;
    lugre_client *c = client_ready(s_lugred.rpc);
    uint32_t id = s_create(c, LUGRE_MODE_REALTIME, 10, 16, 0);
    pid_t mon = s_monitor(s_lugred.rpc, id, "realtime", S_LONG_IDLE);
    sleep_s(1.5);
    assert_int_equal(lugre_client_run_stop(c, id), LUGRE_OK);
    lugre_session_detail d;
    assert_int_equal(lugre_client_get(c, id, &d), LUGRE_OK);
    uint64_t n = d.counters.next_seq;
    assert_true(n > 100);
    char ref[128], rec[128];
    s_path(ref, sizeof ref, "realtime-ring.csv");
    s_path(rec, sizeof rec, "realtime.csv");
    assert_true(s_wait_rows(rec, NULL, n + 1, 60));
    assert_int_equal(s_stop(mon), 0);
    FILE *f = fopen(ref, "w");
    assert_non_null(f);
    fputs("t,x,v,z,l,F,vp,u\n", f);
    lugre_sample *buf = calloc(4096, sizeof *buf);
    assert_non_null(buf);
    for (uint64_t from = 0; from < n;) {
        lugre_trace tr;
        memset(&tr, 0, sizeof tr);
        tr.samples = buf;
        tr.cap = 4096;
        assert_int_equal(lugre_client_read_trace(c, id, from, 0, &tr), LUGRE_OK);
        assert_int_equal(tr.first_seq, from);
        assert_true(tr.n > 0);
        for (size_t i = 0; i < tr.n; i++)
            trace_csv_row(f, &buf[i]);
        from += tr.n;
    }
    free(buf);
    assert_int_equal(fclose(f), 0);
    size_t la, lb;
    char *a = (char *)fs_read_file(ref, &la), *b = (char *)fs_read_file(rec, &lb);
    assert_non_null(a);
    assert_non_null(b);
    assert_int_equal(s_lines(b), n + 1);
    assert_int_equal(la, lb);
    assert_memory_equal(a, b, la);
    free(a);
    free(b);
    lugre_client_destroy_session(c, id);
    lugre_client_destroy(&c);
}

/* lugre-dwell, a controller process of its own, in lockstep, while a monitor follows every
 * session (picking up new ones): the monitor's rows of the controller's session equal the
 * trace the controller wrote. */
static void recording_equals_dwell_trace(void **state)
{
    (void)state;
#ifndef LUGRE_DWELL_PATH
    skip();
#else
    char rec[128], sum[128], out[128], err[128], ref[128];
    s_path(rec, sizeof rec, "all.csv");
    s_path(sum, sizeof sum, "all.json");
    s_path(out, sizeof out, "all.out");
    s_path(err, sizeof err, "all.err");
    s_path(ref, sizeof ref, "dwell.csv");
    char *mon_argv[] = {
        LUGRE_PATH,     "--server",  s_lugred.rpc,   "monitor", "--no-tty",  "--record", rec,
        "--until-idle", S_LONG_IDLE, "--list-every", "0.1",     "--summary", sum,        NULL};
    pid_t mon = proc_spawn_files(mon_argv, out, err);
    assert_true(mon > 0);
    assert_true(fs_wait_for(out, 0, "monitor", 30)); /* it is up and listing */
    proc_result r;
    char *dw[] = {LUGRE_DWELL_PATH, "--server", s_lugred.rpc, "--stations", "1:1,0.5:1",
                  "--csv",          ref,        "--keep",     "--json",     NULL};
    assert_int_equal(proc_run(dw, &r, 120), 0);
    assert_int_equal(r.status, 0);
    double sid = s_json_num(r.out, "session");
    proc_result_free(&r);
    assert_true(sid > 0);
    char prefix[32];
    int plen = snprintf(prefix, sizeof prefix, "%u,", (unsigned)sid);
    char *want = (char *)fs_read_file(ref, NULL);
    assert_non_null(want);
    assert_true(s_wait_rows(rec, prefix, s_lines(want) - 1, 60)); /* want has a header */
    assert_int_equal(s_stop(mon), 0);
    /* the controller's session's rows, without their session column */
    char *all = (char *)fs_read_file(rec, NULL);
    assert_non_null(all);
    assert_int_equal(strncmp(all, "session,t,x,v,z,l,F,vp,u\n", 25), 0);
    size_t cap = strlen(all) + 32, n = 0;
    char *mine = malloc(cap);
    assert_non_null(mine);
    n += (size_t)snprintf(mine, cap, "t,x,v,z,l,F,vp,u\n");
    for (char *p = strchr(all, '\n') + 1; *p;) {
        char *e = strchr(p, '\n');
        size_t len = e ? (size_t)(e - p) + 1 : strlen(p);
        if (strncmp(p, prefix, (size_t)plen) == 0) {
            memcpy(mine + n, p + plen, len - (size_t)plen);
            n += len - (size_t)plen;
        }
        p += len;
    }
    mine[n] = '\0';
    assert_true(s_lines(want) > 100);
    assert_string_equal(mine, want);
    free(mine);
    free(all);
    free(want);
    lugre_client *c = client_ready(s_lugred.rpc);
    lugre_client_destroy_session(c, (uint32_t)sid);
    lugre_client_destroy(&c);
#endif
}

/* ---- lost samples ------------------------------------------------------------------------ */

#define S_RING  64u
#define S_BURST 20000u

static void lost_samples_reported(void **state)
{
    (void)state;
    lugre_client *c = client_ready(s_lossy.rpc);
    uint32_t id = s_create(c, LUGRE_MODE_LOCKSTEP, 0, 1, S_RING);
    pid_t mon = s_monitor(s_lossy.rpc, id, "lost", S_LONG_IDLE);
    lugre_step_result r = {0};
    /* live first: a few steps that arrive */
    for (uint64_t k = 0; k < 20; k++)
        assert_int_equal(lugre_client_step(c, id, k, 1, NULL, &r), LUGRE_OK);
    char rec[128], sum[128], err[128];
    s_path(rec, sizeof rec, "lost.csv");
    s_path(sum, sizeof sum, "lost.json");
    s_path(err, sizeof err, "lost.err");
    assert_true(s_wait_rows(rec, NULL, 21, 20)); /* the header and the 20 live rows */
    /* stalled while the session steps far past its ring */
    assert_int_equal(kill(mon, SIGSTOP), 0);
    uint64_t step = 20;
    while (step < 20 + S_BURST) {
        assert_int_equal(lugre_client_step(c, id, step, 1000, NULL, &r), LUGRE_OK);
        step += 1000;
    }
    assert_int_equal(kill(mon, SIGCONT), 0);
    uint64_t total = step;
    /* it has caught up when its recording ends with the run's last sample (from the stream or
     * the ring; the ring still holds it) */
    lugre_sample last;
    lugre_trace lt = {.samples = &last, .cap = 1};
    assert_int_equal(lugre_client_read_trace(c, id, total - 1, 1, &lt), LUGRE_OK);
    assert_int_equal(lt.n, 1);
    char last_row[512];
    FILE *lw = fmemopen(last_row, sizeof last_row, "w");
    assert_non_null(lw);
    trace_csv_row(lw, &last);
    fclose(lw);
    int caught_up = 0;
    for (double end = now_s() + 60; !caught_up && now_s() < end; sleep_s(0.05)) {
        size_t n;
        char *s = (char *)fs_read_file(rec, &n);
        size_t k = strlen(last_row);
        caught_up = s && n > k && s[n - k - 1] == '\n' && strcmp(s + n - k, last_row) == 0;
        free(s);
    }
    assert_true(caught_up);
    assert_int_equal(s_stop(mon), 1); /* a recording with lost samples fails */

    /* the reference: the same run in a session with a ring that holds it all */
    uint32_t ref = s_create(c, LUGRE_MODE_LOCKSTEP, 0, 0, 32768);
    /* in Steps of at most 1000, as above: one Step of all of them can pass lugred's
     * --max-step-ms on a loaded machine (the trace is the same either way: docs/state.md) */
    for (uint64_t k = 0; k < total;) {
        uint32_t n = total - k < 1000 ? (uint32_t)(total - k) : 1000u;
        assert_int_equal(lugre_client_step(c, ref, k, n, NULL, &r), LUGRE_OK);
        k += n;
    }
    char *got = (char *)fs_read_file(rec, NULL);
    assert_non_null(got);
    char *line = strchr(got, '\n');
    assert_non_null(line);
    line++;
    lugre_sample *buf = calloc(4096, sizeof *buf);
    assert_non_null(buf);
    uint64_t rows = 0, last_missing = 0, missing = 0;
    for (uint64_t from = 0; from < total;) {
        lugre_trace tr;
        memset(&tr, 0, sizeof tr);
        tr.samples = buf;
        tr.cap = 4096;
        assert_int_equal(lugre_client_read_trace(c, ref, from, 0, &tr), LUGRE_OK);
        assert_true(tr.n > 0);
        for (size_t i = 0; i < tr.n; i++) {
            char want[512];
            FILE *w = fmemopen(want, sizeof want, "w");
            assert_non_null(w);
            trace_csv_row(w, &buf[i]);
            fclose(w);
            if (*line && strncmp(line, want, strlen(want)) == 0) {
                line += strlen(want); /* this sample was recorded, in order */
                rows++;
            } else {
                missing++;
                last_missing = buf[i].seq;
            }
        }
        from += tr.n;
    }
    free(buf);
    assert_int_equal(*line, '\0'); /* every row is a sample of the run, in order */
    char *js = (char *)fs_read_file(sum, NULL);
    double lost = s_json_num(js, "lost");
    print_message("lost test: %llu steps, ring %u: %llu recorded, %llu missing, %g reported "
                  "lost\n",
                  (unsigned long long)total, S_RING, (unsigned long long)rows,
                  (unsigned long long)missing, lost);
    assert_true(missing > 0);
    assert_true(lost == (double)missing);
    assert_true(s_json_num(js, "recorded") == (double)rows);
    /* what is missing is what the ring could no longer hold: the last S_RING are there */
    assert_true(last_missing < total - S_RING);
    free(js);
    free(got);
    assert_true(fs_wait_for(err, 0, "no longer in the ring", 1));
    lugre_client_destroy_session(c, id);
    lugre_client_destroy_session(c, ref);
    lugre_client_destroy(&c);
}

/* ---- plot and paper ---------------------------------------------------------------------- */

static int s_have_gnuplot(void)
{
    return system("command -v gnuplot >/dev/null 2>&1") == 0;
}

static void s_run_ok(char *const argv[], proc_result *r)
{
    assert_int_equal(proc_run(argv, r, 300), 0);
    if (r->status != 0)
        fprintf(stderr, "%s exited %d\nstdout: %s\nstderr: %s\n", argv[3] ? argv[3] : argv[1],
                r->status, r->out, r->err);
}

static int s_is_png(const char *path)
{
    size_t n;
    char *s = (char *)fs_read_file(path, &n);
    int ok = s && n > 1000 && memcmp(s, "\x89PNG\r\n\x1a\n", 8) == 0;
    free(s);
    return ok;
}

static void plot_png_and_svg(void **state)
{
    (void)state;
    if (!s_have_gnuplot())
        skip();
    char csv[128], png[128], svg[128], phase[128];
    s_path(csv, sizeof csv, "plot.csv");
    s_path(png, sizeof png, "plot.png");
    s_path(svg, sizeof svg, "plot.svg");
    s_path(phase, sizeof phase, "phase.png");
    proc_result r;
    char *sim[] = {LUGRE_PATH, "simulate", "--preset", "paper-fig4", "--until",
                   "20",       "--csv",    csv,        NULL};
    s_run_ok(sim, &r);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    char *a[] = {LUGRE_PATH, "plot", csv, "--out", png, "--title", "Figure 4", NULL};
    s_run_ok(a, &r);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    assert_true(s_is_png(png));
    char *b[] = {LUGRE_PATH, "plot", csv, "--out", svg, NULL};
    s_run_ok(b, &r);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    char *s = (char *)fs_read_file(svg, NULL);
    assert_non_null(s);
    assert_non_null(strstr(s, "<svg"));
    assert_non_null(strstr(s, "</svg>"));
    free(s);
    char *c[] = {LUGRE_PATH, "plot", csv, "--phase", "--out", phase, NULL};
    s_run_ok(c, &r);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    assert_true(s_is_png(phase));
    /* usage errors: exit 2 with one line */
    char *d[] = {LUGRE_PATH, "plot", csv, "--out", "x.jpg", NULL};
    assert_int_equal(proc_run(d, &r, 60), 0);
    assert_int_equal(r.status, 2);
    assert_int_equal(s_lines(r.err), 1);
    proc_result_free(&r);
}

static void plot_without_gnuplot(void **state)
{
    (void)state;
    char csv[128], png[128];
    s_path(csv, sizeof csv, "nognuplot.csv");
    s_path(png, sizeof png, "nognuplot.png");
    FILE *f = fopen(csv, "w");
    assert_non_null(f);
    fputs("t,x,v,z,l,F,vp,u\n0,0,0,0,0,0,2,0\n0.01,0,0.1,0,0.02,0.1,2,0\n", f);
    assert_int_equal(fclose(f), 0);
    setenv("LUGRE_GNUPLOT", "/nonexistent/gnuplot", 1);
    proc_result r;
    char *a[] = {LUGRE_PATH, "plot", csv, "--out", png, NULL};
    assert_int_equal(proc_run(a, &r, 60), 0);
    unsetenv("LUGRE_GNUPLOT");
    assert_int_equal(r.status, 1);
    assert_non_null(strstr(r.err, "gnuplot"));
    assert_int_equal(s_lines(r.err), 1);
    assert_int_equal(access(png, F_OK), -1);
    proc_result_free(&r);
}

static void paper_quick_report(void **state)
{
    (void)state;
    if (!s_have_gnuplot())
        skip();
    char dir[128];
    s_path(dir, sizeof dir, "paper");
    proc_result r;
    char *a[] = {LUGRE_PATH, "--server", s_lugred.rpc, "paper", "--quick", "--out", dir, NULL};
    s_run_ok(a, &r);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    char path[256];
    snprintf(path, sizeof path, "%s/report.md", dir);
    char *md = (char *)fs_read_file(path, NULL);
    assert_non_null(md);
    static const char *const studies[][2] = {{"fig4", "paper-fig4"},
                                             {"sigma2-0.2", "paper-sigma2-0.2"},
                                             {"sigma2-0.5", "paper-sigma2-0.5"},
                                             {"sigma2-crit", "paper-sigma2-crit"},
                                             {"vp-0.2", "paper-vp-0.2"},
                                             {"vp-fast", "paper-vp-fast"},
                                             {"k-0.5", "paper-k-0.5"},
                                             {"k-8", "paper-k-8"}};
    for (size_t i = 0; i < sizeof studies / sizeof studies[0]; i++) {
        char want[64];
        snprintf(want, sizeof want, "| %s | %s |", studies[i][0], studies[i][1]);
        assert_non_null(strstr(md, want));
        snprintf(path, sizeof path, "%s/%s.csv", dir, studies[i][0]);
        assert_int_equal(access(path, R_OK), 0);
        snprintf(path, sizeof path, "%s/%s.png", dir, studies[i][0]);
        assert_true(s_is_png(path));
    }
    static const char *const figs[] = {"sigma2-0.2-phase", "sigma2-0.5-phase", "sigma2-crit-phase",
                                       "vp-0.2-phase",     "vp-fast-phase",    "fig7-velocity",
                                       "fig8-velocity"};
    for (size_t i = 0; i < sizeof figs / sizeof figs[0]; i++) {
        snprintf(path, sizeof path, "%s/%s.png", dir, figs[i]);
        assert_true(s_is_png(path));
        snprintf(path, sizeof path, "](%s.png)", figs[i]);
        assert_non_null(strstr(md, path));
    }
    /* the paper by its title, never by a path the reader does not have */
    assert_non_null(strstr(md, "\"Modelling and Development of Control Algorithm of Endoscopy\""));
    assert_null(strstr(md, "shared/"));
    /* ten claims, each with a verdict; the short runs reach those of docs/paper-claims.md */
    assert_non_null(strstr(md, "10 claims: 8 hold, 2 do not hold, 0 undetermined."));
    free(md);
}

/* ---- keys and the header ---------------------------------------------------------------- */

/* `lugre --server EP monitor SID --refresh 10` on a new pty of 160 x 40; its pid, the
 * master side in *master. */
static pid_t s_monitor_on_a_pty(const char *ep, const char *sid, int *master_out)
{
    char *argv[] = {LUGRE_PATH,  "--server",  (char *)ep, "monitor",
                    (char *)sid, "--refresh", "10",       NULL};
    pid_t pid = pty_spawn(argv, 40, 160, master_out);
    assert_true(pid > 0);
    return pid;
}

static void monitor_keys_on_a_terminal(void **state)
{
    (void)state;
    lugre_client *c = client_ready(s_lugred.rpc);
    uint32_t id = s_create(c, LUGRE_MODE_LOCKSTEP, 0, 0, 0);
    char sid[16];
    snprintf(sid, sizeof sid, "%u", (unsigned)id);
    int master = -1;
    pid_t pid = s_monitor_on_a_pty(s_lugred.rpc, sid, &master);
    static char screen[1 << 16];
    size_t len = 0;
    assert_true(pty_wait(master, screen, sizeof screen, &len, "q quits, p pauses", 30));
    assert_int_equal(write(master, "p", 1), 1);
    assert_true(pty_wait(master, screen, sizeof screen, &len, "PAUSED for 0 s", 30));
    /* the frame stands still, its top line goes on saying so */
    assert_true(pty_wait(master, screen, sizeof screen, &len, "PAUSED for 1 s", 30));
    assert_int_equal(write(master, " ", 1), 1); /* space resumes */
    len = 0;
    assert_true(pty_wait(master, screen, sizeof screen, &len, "q quits, p pauses", 30));
    assert_int_equal(write(master, "q", 1), 1);
    pty_wait(master, screen, sizeof screen, &len, NULL, 5);
    int st = proc_wait(pid, 30);
    close(master);
    assert_int_equal(st, 0);
    /* the session went on: pausing the view is not pausing the session */
    lugre_session_detail d;
    assert_int_equal(lugre_client_get(c, id, &d), LUGRE_OK);
    lugre_client_destroy_session(c, id);
    lugre_client_destroy(&c);
}

/* A daemon that stops answering while the view is paused is said on the top line at once
 * (the frame would otherwise show a live-looking past), PAUSED still with it. */
static void monitor_paused_sees_daemon_gone(void **state)
{
    (void)state;
    char *a[] = {
        LUGRED_PATH, "--rpc", "tcp://127.0.0.1:*", "--pub", "tcp://127.0.0.1:*", "--log-level",
        "warn",      NULL};
    proc_daemon d;
    assert_int_equal(proc_daemon_start(&d, a, 20), 0);
    lugre_client *c = client_ready(d.rpc);
    uint32_t id = s_create(c, LUGRE_MODE_LOCKSTEP, 0, 0, 0);
    lugre_client_destroy(&c);
    char sid[16];
    snprintf(sid, sizeof sid, "%u", (unsigned)id);
    int master = -1;
    pid_t pid = s_monitor_on_a_pty(d.rpc, sid, &master);
    static char screen[1 << 16];
    size_t len = 0;
    assert_true(pty_wait(master, screen, sizeof screen, &len, "q quits, p pauses", 30));
    assert_int_equal(write(master, "p", 1), 1);
    assert_true(pty_wait(master, screen, sizeof screen, &len, "PAUSED for 0 s", 30));
    kill(d.pid, SIGKILL);
    waitpid(d.pid, NULL, 0);
    close(d.out_fd);
    len = 0;
    assert_true(pty_wait(master, screen, sizeof screen, &len,
                         "stopped answering: waiting for it; PAUSED", 30));
    assert_int_equal(write(master, "q", 1), 1);
    pty_wait(master, screen, sizeof screen, &len, NULL, 5);
    proc_wait(pid, 30); /* its exit status is the daemon's absence: not what is tested */
    close(master);
}

static void monitor_header_follows_reset(void **state)
{
    (void)state;
    lugre_client *c = client_ready(s_lugred.rpc);
    uint32_t id = s_create(c, LUGRE_MODE_LOCKSTEP, 0, 0, 0);
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    assert_int_equal(lugre_client_step(c, id, 0, 200, NULL, &r), LUGRE_OK);
    char sid[16], out[128], err[128];
    snprintf(sid, sizeof sid, "%u", (unsigned)id);
    s_path(out, sizeof out, "reset.out");
    s_path(err, sizeof err, "reset.err");
    char *argv[] = {LUGRE_PATH,       "--server", s_lugred.rpc,   "monitor", sid, "--no-tty",
                    "--status-every", "0.1",      "--list-every", "0.1",     NULL};
    pid_t pid = proc_spawn_files(argv, out, err);
    assert_true(pid > 0);
    assert_true(fs_wait_for(out, 0, "t 2.00 s", 30));
    assert_int_equal(lugre_client_reset(c, id, NULL), LUGRE_OK);
    /* the status follows the Reset although no sample came since */
    assert_true(fs_wait_for(out, 0, "t 0.00 s step 0, no sample since", 30));
    kill(pid, SIGTERM);
    assert_int_equal(proc_wait(pid, 30), 0);
    lugre_client_destroy_session(c, id);
    lugre_client_destroy(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(recording_equals_lockstep_trace),
        cmocka_unit_test(recording_equals_realtime_ring),
        cmocka_unit_test(recording_equals_dwell_trace),
        cmocka_unit_test(lost_samples_reported),
        cmocka_unit_test(monitor_keys_on_a_terminal),
        cmocka_unit_test(monitor_paused_sees_daemon_gone),
        cmocka_unit_test(monitor_header_follows_reset),
        cmocka_unit_test(plot_png_and_svg),
        cmocka_unit_test(plot_without_gnuplot),
        cmocka_unit_test(paper_quick_report),
    };
    return cmocka_run_group_tests(tests, s_setup, s_teardown);
}
