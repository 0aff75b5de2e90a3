/* test_controllers.c: the controller programs as separate processes closing the loop against
 * lugred, itself a separate process on loopback with free ports. Each controller runs with
 * --json and its own figures are checked: the dwell controller's stations reached and held,
 * the compensated position controller settling where the uncompensated one hunts, in lockstep,
 * one short real-time run against the stream, calls slower than the first Hello's short
 * attempts that still end; and with --embed (the daemon in the controller), lockstep, a
 * subscriber here following its --pub stream over loopback, and `lugre monitor` recording it
 * through --rpc and --pub. Binary paths come from CMake. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <pthread.h>
#include <stdatomic.h>

#include <cmocka.h>

#include "lugre/client.h"
#include "support/proc.h"
#include "support/fs.h"
#include "support/json_check.h"

#if !defined(LUGRED_PATH) || !defined(LUGRE_DWELL_PATH) || !defined(LUGRE_POSITION_PATH)
#error "LUGRED_PATH, LUGRE_DWELL_PATH and LUGRE_POSITION_PATH must name the built binaries"
#endif

#define RUN_TIMEOUT_S 120

static proc_daemon s_lugred;

static int s_setup(void **state)
{
    (void)state;
    char *argv[] = {
        LUGRED_PATH, "--rpc", "tcp://127.0.0.1:*", "--pub", "tcp://127.0.0.1:*", "--log-level",
        "warn",      NULL};
    if (proc_daemon_start(&s_lugred, argv, 20) != 0) {
        fprintf(stderr, "lugred did not start\n");
        return -1;
    }
    return 0;
}

static int s_teardown(void **state)
{
    (void)state;
    return proc_daemon_stop(&s_lugred) == 0 ? 0 : -1;
}

/* ---- running a controller --------------------------------------------------------------- */

/* Runs prog with the arguments plus --server (--embed when embed) and --json when json. */
static void s_vrun(const char *prog, int json, int embed, proc_result *r, va_list ap)
{
    char *argv[64];
    int n = 0;
    argv[n++] = (char *)prog;
    for (const char *a; (a = va_arg(ap, const char *)) != NULL && n < 58;)
        argv[n++] = (char *)a;
    if (embed) {
        argv[n++] = "--embed";
    } else {
        argv[n++] = "--server";
        argv[n++] = s_lugred.rpc;
    }
    if (json)
        argv[n++] = "--json";
    argv[n] = NULL;
    assert_int_equal(proc_run(argv, r, RUN_TIMEOUT_S), 0);
    if (r->status != 0 || (json && !json_valid(r->out, r->out_len)))
        fprintf(stderr, "%s exited %d\nstdout: %s\nstderr: %s\n", prog, r->status, r->out, r->err);
}

/* Runs prog with the given arguments plus --server (and --json when json), into r. */
static void s_run(const char *prog, int json, proc_result *r, ...)
{
    va_list ap;
    va_start(ap, r);
    s_vrun(prog, json, 0, r, ap);
    va_end(ap);
}

/* The same with --embed: the daemon in the controller's own process. */
static void s_run_embed(const char *prog, int json, proc_result *r, ...)
{
    va_list ap;
    va_start(ap, r);
    s_vrun(prog, json, 1, r, ap);
    va_end(ap);
}

/* A number member; null reads as NAN. */
static double s_num(const cJSON *obj, const char *key)
{
    const cJSON *v = json_must_member(obj, key);
    if (cJSON_IsNull(v))
        return NAN;
    assert_true(cJSON_IsNumber(v));
    return v->valuedouble;
}

static int s_bool(const cJSON *obj, const char *key)
{
    const cJSON *v = json_must_member(obj, key);
    assert_true(cJSON_IsBool(v));
    return cJSON_IsTrue(v);
}

/* The program's --json output (the caller frees it with cJSON_Delete). */
static cJSON *s_json(const proc_result *r)
{
    assert_int_equal(r->status, 0);
    return json_must_parse(r->out, r->out_len);
}

/* ---- the dwell controller --------------------------------------------------------------- */

/* Every station reached with |error| inside the arrival band the controller reports (the
 * band is max(v_max dt, 4 Fs/sigma0): a capsule at full speed covers v_max dt between two
 * decisions, and the relaxed bristles give way by up to Fs/sigma0) and below `bound`, the
 * drift while dwelling below Fs/sigma0 more, at rest for >= 95 % of each dwell. */
static void s_check_dwell(const cJSON *o, size_t n_stations, double bound)
{
    const cJSON *g = json_must_member(o, "gains");
    double tol = s_num(g, "tol");
    assert_true(tol <= bound);
    assert_true(s_bool(o, "all_reached"));
    assert_true(s_bool(o, "controller_finished"));
    const cJSON *st = json_must_member(o, "stations");
    assert_true(cJSON_IsArray(st));
    assert_int_equal(cJSON_GetArraySize(st), (int)n_stations);
    for (const cJSON *s = st->child; s; s = s->next) {
        assert_true(s_bool(s, "reached") && s_bool(s, "completed"));
        assert_true(fabs(s_num(s, "error")) <= tol);
        assert_true(fabs(s_num(s, "error_end")) <= 1.5 * tol);
        assert_true(s_num(s, "rest_fraction") >= 0.95);
        assert_true(s_num(s, "travel_time") > 0);
        double brk = s_num(s, "breakaways");
        assert_true(brk >= 1 && brk <= 2); /* one move; a second only as a small correction */
    }
    assert_true(s_num(o, "max_error") <= tol);
}

static void test_dwell_fig4(void **state)
{
    (void)state;
    proc_result r;
    s_run(LUGRE_DWELL_PATH, 1, &r, "--stations", "1:1,2.5:1,0.5:1,0.52:0.5", NULL);
    cJSON *o = s_json(&r);
    /* paper-fig4 at dt = 0.01 s: v_max = 1 m/s, so the band is 1 cm */
    s_check_dwell(o, 4, 0.01);
    assert_true(s_num(json_must_member(o, "metrics"), "breakaways") >= 4);
    cJSON_Delete(o);
    proc_result_free(&r);
}

/* An empty temporary file for a controller's --csv, named in path (a mkstemp template). */
static void s_temp_csv(char *path)
{
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
}

/* A --csv trace opened for reading, past its header (which must be the CLI's). */
static FILE *s_open_trace(const char *path)
{
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    char line[512];
    assert_non_null(fgets(line, sizeof line, f));
    assert_string_equal(line, "t,x,v,z,l,F,vp,u\n");
    return f;
}

/* canudas1995, and the CSV it wrote is the session's own trace, sample for sample. */
static void test_dwell_canudas_trace(void **state)
{
    (void)state;
    char csv[] = "/tmp/lugre-test-dwell-XXXXXX";
    s_temp_csv(csv);
    proc_result r;
    s_run(LUGRE_DWELL_PATH, 1, &r, "--preset", "canudas1995", "--stations",
          "0.02:1,0.05:1,0.01:0.5", "--csv", csv, "--keep", NULL);
    cJSON *o = s_json(&r);
    /* v_max = 10 vs = 1 cm/s, so the band is 0.1 mm */
    s_check_dwell(o, 3, 1e-4);
    uint32_t sid = (uint32_t)s_num(o, "session");
    size_t samples = (size_t)s_num(o, "samples");
    cJSON_Delete(o);
    proc_result_free(&r);

    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, s_lugred.rpc, NULL), LUGRE_OK);
    size_t cap = samples + 16;
    lugre_sample *ring = calloc(cap, sizeof *ring);
    size_t have = 0;
    for (;;) { /* in chunks: a reply holds at most the server's max-samples-per-batch */
        lugre_trace tr = {.samples = ring + have, .cap = cap - have};
        assert_int_equal(lugre_client_read_trace(c, sid, have, 0, &tr), LUGRE_OK);
        assert_true(tr.lost == 0);
        have += tr.n;
        if (tr.n == 0 || have >= tr.next_seq)
            break;
    }
    FILE *f = s_open_trace(csv);
    char line[512];
    size_t rows = 0;
    while (fgets(line, sizeof line, f)) {
        double col[8];
        char *p = line;
        for (int k = 0; k < 8; k++) {
            col[k] = strtod(p, &p);
            p++;
        }
        assert_true(rows < have);
        const lugre_sample *s = &ring[rows];
        double want[8] = {s->t, s->x, s->v, s->z, s->l, s->F, s->vp, s->u};
        for (int k = 0; k < 8; k++)
            assert_true(col[k] == want[k]);
        rows++;
    }
    fclose(f);
    unlink(csv);
    /* one row per step: every sample but the initial state, which is no step */
    assert_int_equal(rows, samples - 1);
    assert_int_equal(rows, have);
    assert_int_equal(lugre_client_destroy_session(c, sid), LUGRE_OK);
    lugre_client_destroy(&c);
    free(ring);
}

/* ---- the position controller ------------------------------------------------------------ */

static void test_position_hunts_then_settles(void **state)
{
    (void)state;
    proc_result off, on;
    /* canudas1995 (the program's default preset): 20 s of 5 ms steps, 4000 round trips each */
    s_run(LUGRE_POSITION_PATH, 1, &off, "--target", "0.1", "--compensation", "off", "--dt", "0.005",
          "--duration", "20", NULL);
    s_run(LUGRE_POSITION_PATH, 1, &on, "--target", "0.1", "--compensation", "on", "--dt", "0.005",
          "--duration", "20", NULL);
    cJSON *a = s_json(&off), *b = s_json(&on);
    double band = s_num(a, "band");
    assert_true(band == 1e-3);
    /* the plain PID hunts: the move and at least three stick-slip cycles, off target */
    assert_true(s_num(a, "breakaways") >= 4);
    assert_false(s_bool(a, "settled"));
    assert_true(isnan(s_num(a, "settling_time")));
    assert_true(fabs(s_num(a, "final_error")) > band);
    /* compensated it settles in one move and stays */
    assert_true(s_bool(b, "settled"));
    assert_true(s_num(b, "settling_time") < 3.0);
    assert_true(fabs(s_num(b, "final_error")) < 1e-6);
    assert_true(s_num(b, "breakaways") <= 2);
    assert_true(s_num(b, "max_error_after_entry") <= band);
    cJSON_Delete(a);
    cJSON_Delete(b);
    proc_result_free(&off);
    proc_result_free(&on);
}

/* ---- real time -------------------------------------------------------------------------- */

static void test_position_realtime(void **state)
{
    (void)state;
    proc_result r;
    /* At a quarter of real time each 2 ms step leaves the loop 8 ms of wall clock: the test
     * is about the loop closing over the stream, and must not depend on how loaded the
     * shared machine is (pacing itself is measured by bench/bench_control). */
    char csv[] = "/tmp/lugre-test-rt-XXXXXX";
    s_temp_csv(csv);
    s_run(LUGRE_POSITION_PATH, 1, &r, "--target", "0.1", "--mode", "realtime", "--dt", "0.002",
          "--rt-factor", "0.25", "--duration", "3", "--csv", csv, NULL);
    cJSON *o = s_json(&r);
    assert_true(s_bool(o, "settled"));
    /* --csv: a row per sample the loop saw, in order (written after the inputs went out) */
    FILE *f = s_open_trace(csv);
    char line[512];
    size_t rows = 0;
    double last = -1;
    while (fgets(line, sizeof line, f)) {
        double t = strtod(line, NULL);
        assert_true(t > last);
        last = t;
        rows++;
    }
    fclose(f);
    unlink(csv);
    assert_int_equal(rows, (size_t)s_num(o, "samples"));
    assert_true(fabs(s_num(o, "final_error")) <= s_num(o, "band"));
    assert_true(s_num(o, "samples") >= 1400); /* 3 s of 2 ms steps, the loop saw them all */
    const cJSON *rt = json_must_member(o, "realtime");
    double sent = s_num(rt, "inputs_sent");
    assert_true(sent > 100);
    const cJSON *h = json_must_member(rt, "lag_hist");
    double sum = 0;
    for (int i = 0; i < 4; i++) {
        const cJSON *e = cJSON_GetArrayItem(h, i);
        assert_true(cJSON_IsNumber(e));
        sum += e->valuedouble;
    }
    assert_true(sum == sent);
    assert_true(s_num(rt, "lost") == 0);
    fprintf(stderr,
            "real time: %.0f SetInputs, lag mean %.3g max %.0f steps; pacing median "
            "%.3g ms p99 %.3g ms\n",
            sent, s_num(rt, "lag_mean"), s_num(rt, "lag_max"), 1e3 * s_num(rt, "pace_median_s"),
            1e3 * s_num(rt, "pace_p99_s"));
    cJSON_Delete(o);
    proc_result_free(&r);
}

/* ---- --embed: the daemon in the controller ---------------------------------------------- */

/* Lockstep on the embedded server: the same settling as against lugred, no --server. */
static void test_position_embed(void **state)
{
    (void)state;
    proc_result r;
    s_run_embed(LUGRE_POSITION_PATH, 1, &r, "--target", "0.1", "--dt", "0.005", "--duration", "5",
                NULL);
    cJSON *o = s_json(&r);
    assert_int_equal((int)s_num(o, "session"), 1); /* a server of its own: the first session */
    assert_true(s_bool(o, "settled"));
    assert_true(fabs(s_num(o, "final_error")) < 1e-6);
    assert_int_equal((int)s_num(o, "samples"), 1001); /* 5 s of 5 ms steps and the start */
    cJSON_Delete(o);
    proc_result_free(&r);
    /* dwell too, through the same common options */
    s_run_embed(LUGRE_DWELL_PATH, 1, &r, "--stations", "1:1,0.5:0.5", NULL);
    o = s_json(&r);
    s_check_dwell(o, 2, 0.01);
    cJSON_Delete(o);
    proc_result_free(&r);
}

/* A controller running in a thread of the test (no cmocka assertion there). */
typedef struct s_bg {
    char *argv[24];
    proc_result r;
    int rc;
    atomic_int done;
} s_bg;

static void *s_bg_main(void *arg)
{
    s_bg *b = arg;
    b->rc = proc_run(b->argv, &b->r, RUN_TIMEOUT_S);
    atomic_store(&b->done, 1);
    return NULL;
}

typedef struct s_got {
    uint64_t samples;
    double t_max;
    int ordered; /* no delivery's sequence went back */
    uint64_t next;
} s_got;

static void s_on_samples(void *arg, uint32_t sid, const lugre_sample *x, size_t n)
{
    s_got *g = arg;
    (void)sid;
    if (g->samples && x[0].seq < g->next)
        g->ordered = 0;
    g->samples += n;
    g->next = x[n - 1].seq + 1;
    if (x[n - 1].t > g->t_max)
        g->t_max = x[n - 1].t;
}

/* --embed --pub: a subscriber in another process (this test) follows the embedded server's
 * session over TCP loopback while the controller runs it in real time. */
static void test_position_embed_pub(void **state)
{
    (void)state;
    char ep[64];
    unsigned port = proc_free_port();
    assert_true(port > 0);
    snprintf(ep, sizeof ep, "tcp://127.0.0.1:%u", port);
    s_got got = {.ordered = 1};
    lugre_subscriber_handler h = {.samples = s_on_samples, .arg = &got};
    lugre_subscriber *sub = NULL;
    /* connected first: ZeroMQ reconnects until the controller has bound ep */
    assert_int_equal(lugre_subscriber_new(&sub, ep, NULL, &h, NULL), LUGRE_OK);
    assert_int_equal(lugre_subscriber_add(sub, 1, 0), LUGRE_OK);
    /* a quarter of real time: 2 s of 2 ms steps over 8 s of wall clock, time enough for the
     * subscription to reach the server whatever the load */
    s_bg b = {.argv = {LUGRE_POSITION_PATH, "--embed", "--pub", ep, "--target", "0.1", "--mode",
                       "realtime", "--dt", "0.002", "--rt-factor", "0.25", "--duration", "2",
                       "--json", NULL}};
    atomic_init(&b.done, 0);
    pthread_t th;
    assert_int_equal(pthread_create(&th, NULL, s_bg_main, &b), 0);
    while (!atomic_load(&b.done))
        assert_true(lugre_subscriber_poll(sub, 100) >= 0);
    pthread_join(th, NULL);
    lugre_subscriber_destroy(&sub);
    assert_int_equal(b.rc, 0);
    if (b.r.status != 0)
        fprintf(stderr, "stdout: %s\nstderr: %s\n", b.r.out, b.r.err);
    cJSON *o = s_json(&b.r);
    assert_int_equal((int)s_num(o, "session"), 1);
    assert_true(s_bool(o, "settled"));
    fprintf(stderr, "--pub: the subscriber received %llu of %.0f samples, to t = %.3f s\n",
            (unsigned long long)got.samples, s_num(o, "samples"), got.t_max);
    assert_true(got.samples > 0);
    assert_true(got.ordered);
    assert_true(got.t_max > 0 && got.t_max <= 2.0 + 1e-9);
    cJSON_Delete(o);
    proc_result_free(&b.r);
}

#ifdef LUGRE_PATH
/* --embed --rpc EP --pub EP2: `lugre --server EP monitor` in another process finds session 1
 * of the embedded server over EP, follows it on the stream Hello names for it (EP2: the
 * controller's own is inproc://) and records it; after both end the recording holds samples
 * of session 1 in order. The monitor stops on its --duration, half of the controller's wall
 * clock, so that it never races the embedded server's exit ("server lost", status 1). */
static void test_position_embed_monitor(void **state)
{
    (void)state;
    char rpc[64], pub[64], dir[64], rec[128];
    unsigned p1 = proc_free_port(), p2;
    assert_true(p1 > 0);
    while ((p2 = proc_free_port()) == p1)
        ;
    assert_true(p2 > 0);
    snprintf(rpc, sizeof rpc, "tcp://127.0.0.1:%u", p1);
    snprintf(pub, sizeof pub, "tcp://127.0.0.1:%u", p2);
    assert_non_null(fs_temp_dir(dir, sizeof dir, "lugre-embed-monitor"));
    snprintf(rec, sizeof rec, "%s/rec.csv", dir);
    /* a quarter of real time, as test_position_embed_pub: 8 s of wall clock */
    s_bg ctl = {.argv = {LUGRE_POSITION_PATH, "--embed", "--rpc", rpc, "--pub", pub, "--target",
                         "0.1", "--mode", "realtime", "--dt", "0.002", "--rt-factor", "0.25",
                         "--duration", "2", "--json", NULL}};
    atomic_init(&ctl.done, 0);
    pthread_t tc, tm;
    assert_int_equal(pthread_create(&tc, NULL, s_bg_main, &ctl), 0);
    /* the monitor once the embedded server answers on EP; Hello names EP2 to this client */
    lugre_client_opts co;
    lugre_client_opts_default(&co);
    co.timeout_ms = 20000; /* generous: ZeroMQ reconnects until the controller has bound EP */
    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, rpc, &co), LUGRE_OK);
    lugre_hello_info hi;
    int hello = lugre_client_hello(c, &hi);
    lugre_client_destroy(&c);
    assert_int_equal(hello, LUGRE_OK);
    assert_string_equal(hi.stream_endpoint, pub);
    s_bg mon = {.argv = {LUGRE_PATH, "--server", rpc, "monitor", "--no-tty", "--record", rec,
                         "--duration", "4", "1", NULL}};
    atomic_init(&mon.done, 0);
    assert_int_equal(pthread_create(&tm, NULL, s_bg_main, &mon), 0);
    pthread_join(tc, NULL);
    pthread_join(tm, NULL);
    assert_int_equal(ctl.rc, 0);
    assert_int_equal(mon.rc, 0);
    if (ctl.r.status != 0 || mon.r.status != 0)
        fprintf(stderr, "controller: %d %s\nmonitor: %d %s\n", ctl.r.status, ctl.r.err,
                mon.r.status, mon.r.err);
    cJSON *o = s_json(&ctl.r);
    assert_int_equal((int)s_num(o, "session"), 1);
    double samples = s_num(o, "samples");
    cJSON_Delete(o);
    assert_int_equal(mon.r.status, 0);
    assert_non_null(strstr(mon.r.err, "session 1"));
    /* one SESSION given: no session column; rows in order of t, within the run */
    char *csv = (char *)fs_read_file(rec, NULL);
    assert_non_null(csv);
    assert_memory_equal(csv, "t,x,v,z,l,F,vp,u\n", 17);
    size_t rows = 0;
    double last = 0;
    for (char *line = strchr(csv, '\n'); line && line[1]; line = strchr(line + 1, '\n')) {
        char *end;
        double t = strtod(line + 1, &end);
        assert_true(end > line + 1 && *end == ',');
        assert_true(t > last);
        assert_true(t <= 2.0 + 1e-9);
        last = t;
        rows++;
    }
    fprintf(stderr, "--rpc: the monitor recorded %zu of %.0f samples, to t = %.3f s\n", rows,
            samples, last);
    assert_true(rows > 0);
    free(csv);
    fs_rm_rf(dir);
    proc_result_free(&ctl.r);
    proc_result_free(&mon.r);
}
#endif

/* ---- the command lines ------------------------------------------------------------------ */

static void s_expect(int status, const char *in_err, const char *prog, ...)
{
    char *argv[32];
    int n = 0;
    argv[n++] = (char *)prog;
    va_list ap;
    va_start(ap, prog);
    for (const char *a; (a = va_arg(ap, const char *)) != NULL && n < 31;)
        argv[n++] = (char *)a;
    va_end(ap);
    argv[n] = NULL;
    proc_result r;
    assert_int_equal(proc_run(argv, &r, RUN_TIMEOUT_S), 0);
    if (r.status != status || (in_err && !strstr(r.err, in_err)))
        fprintf(stderr, "%s: want status %d and '%s'; got %d\nstdout: %s\nstderr: %s\n", prog,
                status, in_err ? in_err : "", r.status, r.out, r.err);
    assert_int_equal(r.status, status);
    if (in_err)
        assert_non_null(strstr(r.err, in_err));
    proc_result_free(&r);
}

static void test_command_lines(void **state)
{
    (void)state;
    proc_result r;
    char *help[] = {LUGRE_DWELL_PATH, "--help", NULL};
    assert_int_equal(proc_run(help, &r, RUN_TIMEOUT_S), 0);
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "--stations"));
    assert_non_null(strstr(r.out, "--mode"));
    proc_result_free(&r);
    char *help2[] = {LUGRE_POSITION_PATH, "--help", NULL};
    assert_int_equal(proc_run(help2, &r, RUN_TIMEOUT_S), 0);
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "--compensation"));
    assert_non_null(strstr(r.out, "--embed"));
    assert_non_null(strstr(r.out, "--pub EP"));
    assert_non_null(strstr(r.out, "--rpc EP"));
    proc_result_free(&r);

    s_expect(2, "--stations is required", LUGRE_DWELL_PATH, NULL);
    s_expect(2, "station 2", LUGRE_DWELL_PATH, "--stations", "1:1,2", NULL);
    s_expect(2, "dwell time", LUGRE_DWELL_PATH, "--stations", "1:-1", NULL);
    s_expect(2, "--mode sideways", LUGRE_DWELL_PATH, "--stations", "1:1", "--mode", "sideways",
             NULL);
    s_expect(2, "unknown option", LUGRE_DWELL_PATH, "--stations", "1:1", "--bogus", NULL);
    s_expect(2, "needs an argument", LUGRE_DWELL_PATH, "--stations", NULL);
    s_expect(2, "--target is required", LUGRE_POSITION_PATH, NULL);
    s_expect(2, "--embed and --server exclude each other", LUGRE_POSITION_PATH, "--target", "1",
             "--embed", "--server", "tcp://127.0.0.1:1", NULL);
    s_expect(2, "--pub EP needs --embed", LUGRE_DWELL_PATH, "--stations", "1:1", "--pub",
             "tcp://127.0.0.1:1", NULL);
    s_expect(2, "--rpc EP needs --embed", LUGRE_POSITION_PATH, "--target", "1", "--rpc",
             "tcp://127.0.0.1:1", NULL);
    s_expect(2, "--server-key and --key need --server", LUGRE_POSITION_PATH, "--target", "1",
             "--embed", "--key", "ctl", NULL);
    /* CURVE keys in the environment are for a daemon elsewhere: --embed runs without them (a
     * key file that does not exist would fail the run if it were read) */
    setenv("LUGRE_SERVER_KEY", "/nonexistent/lugre-server.key", 1);
    s_expect(0, NULL, LUGRE_POSITION_PATH, "--target", "0.1", "--duration", "0.1", "--embed", NULL);
    unsetenv("LUGRE_SERVER_KEY");
    /* a stream endpoint the embedded server may not bind: said in the controller's words (no
     * lugred key options), status 1; only the endpoint at fault is named */
    s_expect(1, "refusing to bind tcp://0.0.0.0:1 without CURVE, which the embedded server",
             LUGRE_POSITION_PATH, "--target", "1", "--embed", "--pub", "tcp://0.0.0.0:1", NULL);
    s_expect(1, "--embed: refusing to bind tcp://0.0.0.0:2 without", LUGRE_POSITION_PATH,
             "--target", "1", "--embed", "--pub", "ipc:///nonexistent/x", "--rpc",
             "tcp://0.0.0.0:2", NULL);
    s_expect(1, "refusing to bind tcp://0.0.0.0:2", LUGRE_POSITION_PATH, "--target", "1", "--embed",
             "--rpc", "tcp://0.0.0.0:2", NULL);
    /* a port given as * is bound to a free one, and the endpoints as bound are said */
    proc_result r2;
    char *star[] = {(char *)LUGRE_POSITION_PATH,
                    "--embed",
                    "--rpc",
                    "tcp://127.0.0.1:*",
                    "--pub",
                    "tcp://127.0.0.1:*",
                    "--target",
                    "0.1",
                    "--duration",
                    "0.1",
                    NULL};
    assert_int_equal(proc_run(star, &r2, RUN_TIMEOUT_S), 0);
    assert_int_equal(r2.status, 0);
    unsigned port = 0;
    const char *at = strstr(r2.err, "--rpc: requests on tcp://127.0.0.1:");
    assert_non_null(at);
    assert_int_equal(sscanf(at, "--rpc: requests on tcp://127.0.0.1:%u", &port), 1);
    assert_true(port > 0);
    at = strstr(r2.err, "--pub: stream on tcp://127.0.0.1:");
    assert_non_null(at);
    assert_int_equal(sscanf(at, "--pub: stream on tcp://127.0.0.1:%u", &port), 1);
    assert_true(port > 0);
    proc_result_free(&r2);
    /* the old name of --stations still works, with a note */
    s_expect(1, "--station is deprecated: use --stations", LUGRE_DWELL_PATH, "--station", "1:1",
             "--server", "tcp://127.0.0.1:1", "--retries", "0", NULL);
    s_expect(2, "want on or off", LUGRE_POSITION_PATH, "--target", "1", "--compensation", "maybe",
             NULL);
    s_expect(2, "--dt -1", LUGRE_POSITION_PATH, "--target", "1", "--dt", "-1", NULL);
    /* a model the law cannot drive: no spring for vp to act through */
    s_expect(2, "k = 0", LUGRE_DWELL_PATH, "--stations", "1:1", "--set", "k=0", "--server",
             s_lugred.rpc, NULL);
    /* the model is checked before anything is sent, as lugre simulate checks it */
    s_expect(2, "--preset no-such-preset: unknown preset", LUGRE_DWELL_PATH, "--stations", "1:1",
             "--preset", "no-such-preset", "--server", s_lugred.rpc, NULL);
    /* what the server refuses is said, with its field in the program's words (past lugred's
     * --max-internal-steps) */
    s_expect(1, "(--max-internal-steps)", LUGRE_DWELL_PATH, "--stations", "1:1",
             "--max-internal-steps", "20000000", "--server", s_lugred.rpc, NULL);
    /* nobody there: said, after the timeout, with exit status 1 */
    s_expect(1, "no lugred answers", LUGRE_POSITION_PATH, "--target", "1", "--server",
             "tcp://127.0.0.1:1", "--timeout", "200", "--retries", "0", NULL);
}

/* The first Hello is short (it fails fast when nothing answers), but the calls after it keep
 * --timeout: against a daemon that answers Hello at once and holds every later reply 700 ms
 * (longer than the Hello's attempt), a short run with --timeout 10000 and no retries ends. */
static void test_slow_calls_after_fast_hello(void **state)
{
    (void)state;
    const char *extra[] = {"--fault-delay-ms", "700", "--fault-delay-after", "1", NULL};
    proc_daemon d;
    assert_int_equal(proc_lugred_start(&d, LUGRED_PATH, "warn", extra, NULL, 20), 0);
    char *run[] = {
        LUGRE_POSITION_PATH, "--target", "0.001",     "--duration", "0.002",  "--server", d.rpc,
        "--timeout",         "10000",    "--retries", "0",          "--json", NULL};
    proc_result r;
    assert_int_equal(proc_run(run, &r, RUN_TIMEOUT_S), 0);
    if (r.status != 0)
        fail_msg("lugre-position after a fast Hello: status %d, '%s'", r.status, r.err);
    assert_true(json_valid(r.out, r.out_len));
    proc_result_free(&r);
    assert_int_equal(proc_daemon_stop(&d), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_command_lines),
        cmocka_unit_test(test_dwell_fig4),
        cmocka_unit_test(test_dwell_canudas_trace),
        cmocka_unit_test(test_position_hunts_then_settles),
        cmocka_unit_test(test_position_realtime),
        cmocka_unit_test(test_slow_calls_after_fast_hello),
        cmocka_unit_test(test_position_embed),
        cmocka_unit_test(test_position_embed_pub),
#ifdef LUGRE_PATH
        cmocka_unit_test(test_position_embed_monitor),
#endif
    };
    return cmocka_run_group_tests(tests, s_setup, s_teardown);
}
