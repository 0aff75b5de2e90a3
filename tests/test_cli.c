/* test_cli.c: the `lugre` program itself (argv[1]): --help everywhere, usage errors exit 2
 * with one line, simulate's CSV and metrics JSON, sweep shards whose union is the whole sweep,
 * linearize's JSON, the parameter table (all on the embedded server); the session commands
 * against a lugred (argv[2]), their refusal without --server or LUGRE_SERVER, and a fast
 * failure when nothing answers. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "support/proc.h"
#include "support/fs.h"
#include "support/json_check.h"

static const char *s_lugre;  /* path of the binary under test (argv[1]) */
static const char *s_lugred; /* the daemon (argv[2]) */
static proc_daemon s_daemon; /* started by the tests that need one */

#define RUN(r, ...)                                                                                \
    do {                                                                                           \
        char *argv_[] = {(char *)s_lugre, __VA_ARGS__, NULL};                                      \
        assert_int_equal(proc_run(argv_, (r), 120), 0);                                            \
    } while (0)

static size_t s_count_lines(const char *s)
{
    size_t n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

static void s_tmpname(char *buf, size_t len, const char *tag)
{
    snprintf(buf, len, "%s/lugre-test-%ld-%s", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp",
             (long)getpid(), tag);
}

/* ---- help and usage --------------------------------------------------------------------- */

static void test_help_everywhere(void **state)
{
    (void)state;
    static const char *const cmds[] = {"simulate", "sweep", "linearize", "params",  "create",
                                       "list",     "get",   "set",       "inputs",  "step",
                                       "run",      "reset", "snapshot",  "restore", "destroy",
                                       "trace",    "watch", "stats"};
    proc_result r;
    RUN(&r, "--help");
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "usage: lugre"));
    for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++)
        assert_non_null(strstr(r.out, cmds[i]));
    proc_result_free(&r);
    for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++) {
        RUN(&r, (char *)cmds[i], "--help");
        if (r.status != 0 || !strstr(r.out, "usage: lugre ") || r.err_len != 0)
            fail_msg("lugre %s --help: status %d, out '%s', err '%s'", cmds[i], r.status, r.out,
                     r.err);
        proc_result_free(&r);
    }
}

static void test_usage_errors_exit_2(void **state)
{
    (void)state;
    static const char *const bad[][12] = {
        {NULL},
        {"bogus", NULL},
        {"--frobnicate", "simulate", NULL},
        {"--timeout", "soon", "stats", NULL},
        {"--server", NULL},
        {"simulate", NULL},
        {"simulate", "--preset", "paper-fig4", NULL},
        {"simulate", "--preset", "nope", "--until", "1", NULL},
        {"simulate", "--preset", "paper-fig4", "--until", "abc", NULL},
        {"simulate", "--preset", "paper-fig4", "--until", "-1", NULL},
        {"simulate", "--preset", "paper-fig4", "--until", "1", "--set", "m=-1", NULL},
        {"simulate", "--preset", "paper-fig4", "--until", "1", "--set", "zeta=1", NULL},
        {"simulate", "--preset", "paper-fig4", "--until", "1", "--set", "Fs=1", NULL},
        {"simulate", "--preset", "paper-fig4", "--until", "1", "--method", "euler", NULL},
        {"simulate", "--preset", "paper-fig4", "--until", "1", "--dt", "0", NULL},
        {"simulate", "--preset", "paper-fig4", "--until", "1", "--until", "2", NULL},
        {"simulate", "--preset", "paper-fig4", "--until", "nan", NULL},
        {"simulate", "--preset", "paper-fig4", "--until", "1", "extra", NULL},
        {"sweep", "--preset", "paper-fig4", "--until", "1", NULL},
        {"sweep", "--preset", "paper-fig4", "--vary", "sigma2=0:1", "--until", "1", NULL},
        {"sweep", "--preset", "paper-fig4", "--vary", "sigma2=0:1:0", "--until", "1", NULL},
        {"sweep", "--preset", "paper-fig4", "--vary", "sigma2=-1:1:3", "--until", "1", NULL},
        {"sweep", "--preset", "paper-fig4", "--vary", "law=0:1:2", "--until", "1", NULL},
        {"sweep", "--preset", "paper-fig4", "--vary", "k=1:2:2", "--until", "1", "--shard", "3/2",
         NULL},
        {"linearize", NULL},
        {"linearize", "--preset", "paper-fig4", "--state", "1,2", NULL},
        {"get", NULL},
        {"get", "zero", NULL},
        {"step", "0", NULL},
        {"set", "1", "sigma2", NULL},
        {"run", "1", "--until", "1", "--stop", NULL},
        {"params", "--bogus", NULL},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        char *argv[14] = {(char *)s_lugre};
        size_t n = 1;
        for (size_t k = 0; bad[i][k]; k++)
            argv[n++] = (char *)bad[i][k];
        argv[n] = NULL;
        proc_result r;
        assert_int_equal(proc_run(argv, &r, 60), 0);
        if (r.status != 2 || r.err_len == 0 || s_count_lines(r.err) != 1 || r.out_len != 0 ||
            strncmp(r.err, "lugre", 5) != 0)
            fail_msg("case %zu (%s %s): status %d, stdout '%s', stderr '%s'", i,
                     bad[i][0] ? bad[i][0] : "", bad[i][0] && bad[i][1] ? bad[i][1] : "", r.status,
                     r.out, r.err);
        proc_result_free(&r);
    }
}

/* ---- simulate --------------------------------------------------------------------------- */

static void s_check_csv(const char *path, size_t steps, double until)
{
    char *csv = (char *)fs_read_file(path, NULL);
    assert_non_null(csv);
    assert_int_equal(strncmp(csv, "t,x,v,z,l,F,vp,u\n", 17), 0);
    assert_int_equal(s_count_lines(csv), steps + 2);
    /* rows: 8 numbers, t from 0 up, strictly increasing */
    char *save = NULL;
    char *line = strtok_r(csv, "\n", &save);
    double last = -1;
    size_t rows = 0;
    for (line = strtok_r(NULL, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        double v[8];
        int n = sscanf(line, "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4],
                       &v[5], &v[6], &v[7]);
        assert_int_equal(n, 8);
        if (rows == 0)
            assert_true(v[0] == 0.0);
        assert_true(v[0] > last);
        last = v[0];
        rows++;
    }
    assert_int_equal(rows, steps + 1);
    assert_true(fabs(last - until) < 1e-9);
    free(csv);
}

static void s_expect_line(proc_result *r, int status, const char *prefix,
                          const char *const *needles);

static void test_simulate_csv(void **state)
{
    (void)state;
    char path[256];
    s_tmpname(path, sizeof path, "sim.csv");
    proc_result r;
    RUN(&r, "simulate", "--preset", "paper-fig4", "--until", "2", "--csv", path);
    assert_int_equal(r.status, 0);
    assert_int_equal(r.out_len, 0);
    proc_result_free(&r);
    s_check_csv(path, 200, 2.0);
    /* another dt and method, and a horizon that is not a multiple of dt (rounded up) */
    RUN(&r, "simulate", "--preset", "paper-k-8", "--until", "0.98", "--dt", "0.05", "--method",
        "dopri5", "--csv", path);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    s_check_csv(path, 20, 1.0);
    /* more steps than one chunk of the ring */
    RUN(&r, "simulate", "--preset", "paper-fig4", "--until", "400", "--csv", path);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    s_check_csv(path, 40000, 400.0);
    unlink(path);
    /* to stdout */
    RUN(&r, "simulate", "--preset", "paper-fig4", "--until", "0.1", "--csv", "-");
    assert_int_equal(r.status, 0);
    assert_int_equal(strncmp(r.out, "t,x,v,z,l,F,vp,u\n", 17), 0);
    assert_int_equal(s_count_lines(r.out), 12);
    proc_result_free(&r);
    /* a file that cannot take the rows (a full disk): exit 1 and say so, never a quiet loss */
    RUN(&r, "simulate", "--preset", "paper-fig4", "--until", "20", "--csv", "/dev/full");
    s_expect_line(
        &r, 1, "lugre simulate: ", (const char *const[]){"--csv /dev/full: writing failed", NULL});
    proc_result_free(&r);
}

static const char *const s_metric_keys[] = {
    "cycles",        "period",        "first_breakaway",        "stick_time",   "slip_time",
    "peak_velocity", "mean_velocity", "displacement_per_cycle", "max_friction", "max_elongation"};

static void s_check_metrics(const char *json, size_t len, int expect_cycles)
{
    cJSON *o = json_must_parse(json, len);
    assert_true(cJSON_IsObject(o));
    assert_int_equal(cJSON_GetArraySize(o), 10);
    for (size_t i = 0; i < 10; i++) {
        const cJSON *v = json_must_member(o, s_metric_keys[i]);
        assert_true(cJSON_IsNumber(v) || cJSON_IsNull(v));
    }
    assert_true(cJSON_IsNumber(json_must_member(o, "cycles")));
    const cJSON *period = json_must_member(o, "period");
    if (expect_cycles)
        assert_true(cJSON_IsNumber(period));
    else
        assert_true(cJSON_IsNull(period));
    cJSON_Delete(o);
}

static void test_simulate_metrics_json(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "simulate", "--preset", "paper-fig4", "--until", "30", "--metrics", "--json");
    assert_int_equal(r.status, 0);
    assert_int_equal(s_count_lines(r.out), 1);
    s_check_metrics(r.out, r.out_len, 1);
    proc_result_free(&r);
    /* too short for two cycles: the period is undefined, null */
    RUN(&r, "simulate", "--preset", "paper-fig4", "--until", "1", "--metrics", "--json");
    assert_int_equal(r.status, 0);
    s_check_metrics(r.out, r.out_len, 0);
    proc_result_free(&r);
    /* CSV and metrics in one run */
    char path[256];
    s_tmpname(path, sizeof path, "sim2.csv");
    RUN(&r, "simulate", "--preset", "paper-fig4", "--set", "sigma2=0.2", "--until", "5", "--csv",
        path, "--metrics", "--json");
    assert_int_equal(r.status, 0);
    s_check_metrics(r.out, r.out_len, 0);
    proc_result_free(&r);
    s_check_csv(path, 500, 5.0);
    unlink(path);
}

/* ---- sweep ------------------------------------------------------------------------------ */

static int s_cmp_str(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

/* Splits the lines of s (in place) into v; returns their number. */
static size_t s_lines(char *s, char **v, size_t max)
{
    size_t n = 0;
    char *save = NULL;
    for (char *l = strtok_r(s, "\n", &save); l && n < max; l = strtok_r(NULL, "\n", &save))
        v[n++] = l;
    return n;
}

/* JSON lines ordered by their "index". */
static int s_cmp_index(const void *a, const void *b)
{
    long ia = strtol(*(const char *const *)a + strlen("{\"index\":"), NULL, 10);
    long ib = strtol(*(const char *const *)b + strlen("{\"index\":"), NULL, 10);
    return (ia > ib) - (ia < ib);
}

static void test_sweep_shards_union(void **state)
{
    (void)state;
    proc_result whole;
    RUN(&whole, "sweep", "--preset", "paper-fig4", "--vary", "sigma2=0:1:3", "--vary", "k=1:4:3",
        "--until", "8", "--json");
    assert_int_equal(whole.status, 0);
    assert_non_null(strstr(whole.err, "9/9 points")); /* progress on stderr */
    char *all[16];
    size_t n_all = s_lines(whole.out, all, 16);
    assert_int_equal(n_all, 9);
    for (size_t i = 0; i < n_all; i++) {
        cJSON *row = json_must_parse(all[i], strlen(all[i]));
        char want[32];
        snprintf(want, sizeof want, "{\"index\":%zu,", i);
        assert_int_equal(strncmp(all[i], want, strlen(want)), 0);
        assert_true(cJSON_IsNull(json_must_member(row, "error")));
        for (size_t k = 0; k < 10; k++)
            json_must_member(row, s_metric_keys[k]);
        cJSON_Delete(row);
    }
    /* the last --vary varies fastest */
    assert_non_null(strstr(all[1], "\"sigma2\":0,\"k\":2.5"));
    assert_non_null(strstr(all[3], "\"sigma2\":0.5,\"k\":1"));

    char *parts[16];
    size_t n_parts = 0;
    proc_result shard[3];
    for (int i = 0; i < 3; i++) {
        char spec[8];
        snprintf(spec, sizeof spec, "%d/3", i);
        RUN(&shard[i], "sweep", "--preset", "paper-fig4", "--vary", "sigma2=0:1:3", "--vary",
            "k=1:4:3", "--until", "8", "--json", "--shard", spec);
        assert_int_equal(shard[i].status, 0);
        size_t got = s_lines(shard[i].out, parts + n_parts, 16 - n_parts);
        assert_int_equal(got, 3);
        for (size_t k = 0; k < got; k++) {
            long idx = strtol(parts[n_parts + k] + strlen("{\"index\":"), NULL, 10);
            assert_int_equal(idx % 3, i);
        }
        n_parts += got;
    }
    qsort(parts, n_parts, sizeof parts[0], s_cmp_index);
    assert_int_equal(n_parts, n_all);
    for (size_t i = 0; i < n_all; i++)
        assert_string_equal(parts[i], all[i]);
    for (int i = 0; i < 3; i++)
        proc_result_free(&shard[i]);
    proc_result_free(&whole);

    /* CSV: the same header in every shard, data rows that add up to the whole */
    RUN(&whole, "sweep", "--preset", "paper-fig4", "--vary", "vp=0.5:2:4", "--until", "5", "--csv",
        "--quiet");
    assert_int_equal(whole.status, 0);
    assert_int_equal(whole.err_len, 0);
    n_all = s_lines(whole.out, all, 16);
    assert_int_equal(n_all, 5);
    assert_string_equal(all[0], "index,vp,cycles,period,first_breakaway,stick_time,slip_time,"
                                "peak_velocity,mean_velocity,displacement_per_cycle,"
                                "max_friction,max_elongation,error");
    n_parts = 0;
    for (int i = 0; i < 2; i++) {
        char spec[8];
        snprintf(spec, sizeof spec, "%d/2", i);
        RUN(&shard[i], "sweep", "--preset", "paper-fig4", "--vary", "vp=0.5:2:4", "--until", "5",
            "--shard", spec, "--quiet");
        assert_int_equal(shard[i].status, 0);
        char *l[8];
        size_t got = s_lines(shard[i].out, l, 8);
        assert_int_equal(got, 3);
        assert_string_equal(l[0], all[0]);
        parts[n_parts++] = l[1];
        parts[n_parts++] = l[2];
    }
    qsort(parts, n_parts, sizeof parts[0], s_cmp_str);
    qsort(all + 1, n_all - 1, sizeof all[0], s_cmp_str);
    for (size_t i = 0; i < n_parts; i++)
        assert_string_equal(parts[i], all[i + 1]);
    for (int i = 0; i < 2; i++)
        proc_result_free(&shard[i]);
    proc_result_free(&whole);
}

static void test_sweep_point_errors(void **state)
{
    (void)state;
    /* Fs below Fc at one point: that row says why, the others run, the exit status is 1 */
    proc_result r;
    RUN(&r, "sweep", "--preset", "paper-fig4", "--vary", "Fs=1:6:2", "--until", "2", "--json");
    assert_int_equal(r.status, 1);
    char *l[4];
    assert_int_equal(s_lines(r.out, l, 4), 2);
    cJSON *bad = json_must_parse(l[0], strlen(l[0])), *good = json_must_parse(l[1], strlen(l[1]));
    assert_false(cJSON_IsNull(json_must_member(bad, "error")));
    assert_true(cJSON_IsNull(json_must_member(good, "error")));
    cJSON_Delete(bad);
    cJSON_Delete(good);
    proc_result_free(&r);
}

/* ---- linearize, params ------------------------------------------------------------------ */

static void test_linearize_json(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "linearize", "--preset", "paper-fig4", "--set", "sigma2=0.5", "--json");
    assert_int_equal(r.status, 0);
    cJSON *o = json_must_parse(r.out, r.out_len);
    const cJSON *jac = json_must_member(o, "jacobian");
    assert_true(cJSON_IsArray(jac));
    assert_int_equal(cJSON_GetArraySize(jac), 4);
    for (const cJSON *row = jac->child; row; row = row->next) {
        assert_true(cJSON_IsArray(row));
        assert_int_equal(cJSON_GetArraySize(row), 4);
    }
    const cJSON *eig = json_must_member(o, "eigenvalues");
    assert_true(cJSON_IsArray(eig));
    int n = cJSON_GetArraySize(eig);
    assert_true(n >= 3 && n <= 4);
    for (const cJSON *e = eig->child; e; e = e->next) {
        assert_true(cJSON_IsArray(e));
        assert_int_equal(cJSON_GetArraySize(e), 2); /* [re, im] */
        assert_true(cJSON_IsNumber(cJSON_GetArrayItem(e, 0)));
        assert_true(cJSON_IsNumber(cJSON_GetArrayItem(e, 1)));
    }
    const cJSON *poly = json_must_member(o, "characteristic_polynomial");
    assert_true(cJSON_IsArray(poly));
    assert_int_equal(cJSON_GetArraySize(poly), 4);
    const cJSON *lead = cJSON_GetArrayItem(poly, 0);
    assert_true(cJSON_IsNumber(lead) && lead->valuedouble == 1.0); /* monic, highest power first */
    const cJSON *damping = json_must_member(o, "critical_damping");
    assert_true(cJSON_IsNumber(damping));
    assert_true(fabs(damping->valuedouble - 2.0 * sqrt(2.0)) < 1e-12);
    cJSON_Delete(o);
    proc_result_free(&r);
    RUN(&r, "linearize", "--preset", "canudas1995", "--state", "0,0.5,0.01,0");
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "eigenvalues"));
    proc_result_free(&r);
}

static void test_params_table(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "params");
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "sigma0"));
    assert_non_null(strstr(r.out, "paper-fig4"));
    proc_result_free(&r);
    RUN(&r, "params", "--json");
    assert_int_equal(r.status, 0);
    assert_json_valid(r.out, r.out_len);
    proc_result_free(&r);
}

static int s_daemon_up(void **state)
{
    (void)state;
    return proc_lugred_start(&s_daemon, s_lugred, "warn", NULL, NULL, 20) == 0 ? 0 : -1;
}

static int s_daemon_down(void **state)
{
    (void)state;
    return proc_daemon_stop(&s_daemon) == 0 ? 0 : -1;
}

static void test_session_commands_daemon(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "--server", s_daemon.rpc, "create", "--preset", "paper-fig4", "--label", "x");
    assert_int_equal(r.status, 0);
    assert_true(strtol(r.out, NULL, 10) > 0);
    proc_result_free(&r);
    /* a session the daemon never had */
    RUN(&r, "--server", s_daemon.rpc, "get", "999999");
    assert_int_equal(r.status, 1);
    assert_int_equal(s_count_lines(r.err), 1);
    assert_non_null(strstr(r.err, "lugre get"));
    proc_result_free(&r);
    RUN(&r, "--server", s_daemon.rpc, "stats", "--json");
    assert_int_equal(r.status, 0);
    assert_json_valid(r.out, r.out_len);
    proc_result_free(&r);
}

/* LUGRE_SERVER stands for --server; --server wins over it. */
static void test_lugre_server_variable(void **state)
{
    (void)state;
    proc_result r;
    setenv("LUGRE_SERVER", s_daemon.rpc, 1);
    RUN(&r, "create", "--preset", "paper-fig4");
    unsetenv("LUGRE_SERVER");
    assert_int_equal(r.status, 0);
    assert_true(strtol(r.out, NULL, 10) > 0);
    proc_result_free(&r);
    setenv("LUGRE_SERVER", "tcp://127.0.0.1:1", 1);
    RUN(&r, "--server", s_daemon.rpc, "list");
    unsetenv("LUGRE_SERVER");
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    /* --help says where the default comes from */
    RUN(&r, "--help");
    assert_non_null(strstr(r.out, "(env LUGRE_SERVER)"));
    proc_result_free(&r);
}

/* Every command on a daemon's sessions refuses to run on a throwaway embedded server. */
static void test_daemon_commands_need_server(void **state)
{
    (void)state;
    static const char *const cmds[][6] = {
        {"create", NULL},
        {"list", NULL},
        {"get", "1", NULL},
        {"set", "1", "sigma2=0.5", NULL},
        {"inputs", "1", "--vp", "0.1", NULL},
        {"step", "1", NULL},
        {"run", "1", "--until", "1", NULL},
        {"reset", "1", NULL},
        {"snapshot", "1", "--out", "/dev/null", NULL},
        {"restore", "/nonexistent/snapshot", NULL},
        {"destroy", "1", NULL},
        {"stats", NULL},
        {"trace", "1", NULL},
        {"watch", "1", NULL},
        {"monitor", "--no-tty", NULL},
        {"fork", "1", NULL},
    };
    unsetenv("LUGRE_SERVER");
    for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++) {
        char *argv[8] = {(char *)s_lugre};
        size_t n = 1;
        for (size_t k = 0; cmds[i][k]; k++)
            argv[n++] = (char *)cmds[i][k];
        argv[n] = NULL;
        proc_result r;
        assert_int_equal(proc_run(argv, &r, 60), 0);
        if (r.status != 2 || s_count_lines(r.err) != 1 || !strstr(r.err, "--server") ||
            !strstr(r.err, "LUGRE_SERVER") || r.out_len != 0)
            fail_msg("lugre %s: status %d, stdout '%s', stderr '%s'", cmds[i][0], r.status, r.out,
                     r.err);
        char want[64];
        snprintf(want, sizeof want, "lugre %s: ", cmds[i][0]);
        assert_true(strncmp(r.err, want, strlen(want)) == 0);
        proc_result_free(&r);
    }
    /* the embedded server stays where it serves, and their --help says so */
    static const char *const embedded[] = {"simulate", "sweep", "linearize", "paper"};
    for (size_t i = 0; i < 4; i++) {
        proc_result r;
        RUN(&r, (char *)embedded[i], "--help");
        if (!strstr(r.out, "embedded"))
            fail_msg("lugre %s --help does not mention the embedded server", embedded[i]);
        proc_result_free(&r);
    }
}

/* Nothing at the endpoint: one line naming it, asking whether lugred runs there, exit 1, long
 * before the 20 s that --timeout 5000 and 3 retries would take (bounded here only by the
 * generous limit of proc_run, never asserted as a speed). */
static void test_fail_fast(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "--server", "tcp://127.0.0.1:1", "list");
    assert_int_equal(r.status, 1);
    assert_int_equal(s_count_lines(r.err), 1);
    assert_non_null(strstr(r.err, "lugre list: "));
    assert_non_null(strstr(r.err, "tcp://127.0.0.1:1"));
    assert_non_null(strstr(r.err, "is lugred running there?"));
    proc_result_free(&r);
}

/* The first Hello is short (it fails fast when nothing answers), but a call after it keeps
 * --timeout: against a daemon that answers Hello at once and holds every later reply 1.5 s
 * (three times the Hello's attempt), a call with --timeout 10000 and no retries succeeds. */
static void test_slow_call_after_fast_hello(void **state)
{
    (void)state;
    const char *extra[] = {"--fault-delay-ms", "1500", "--fault-delay-after", "1", NULL};
    proc_daemon d;
    assert_int_equal(proc_lugred_start(&d, s_lugred, "warn", extra, NULL, 20), 0);
    proc_result r;
    RUN(&r, "--server", d.rpc, "--timeout", "10000", "--retries", "0", "stats", "--json");
    if (r.status != 0)
        fail_msg("lugre stats after a fast Hello: status %d, '%s'", r.status, r.err);
    assert_json_valid(r.out, r.out_len);
    proc_result_free(&r);
    assert_int_equal(proc_daemon_stop(&d), 0);
}

/* How often needle occurs in hay. */
static int s_count(const char *hay, const char *needle)
{
    int n = 0;
    for (const char *p = hay; (p = strstr(p, needle)) != NULL; p += strlen(needle))
        n++;
    return n;
}

/* One line on stderr with exit status `status`, the program and command said once, and every
 * needle in it. */
static void s_expect_line(proc_result *r, int status, const char *prefix,
                          const char *const *needles)
{
    if (r->status != status || s_count_lines(r->err) != 1 || s_count(r->err, prefix) != 1 ||
        strncmp(r->err, prefix, strlen(prefix)) != 0)
        fail_msg("want status %d and one line starting '%s'; got %d, '%s'", status, prefix,
                 r->status, r->err);
    for (; *needles; needles++)
        if (!strstr(r->err, *needles))
            fail_msg("'%s' lacks '%s'", r->err, *needles);
}

/* "did you mean" for parameters, presets, commands, flags and choices; 'lugre params' as the
 * pointer (not a --help-params the CLI has not got). */
static void test_messages_suggest(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "simulate", "--preset", "paper-fig4", "--until", "1", "--set", "sigm2=0.5");
    s_expect_line(&r, 2, "lugre simulate: ",
                  (const char *const[]){"did you mean 'sigma2'?", "(see 'lugre params')", NULL});
    assert_null(strstr(r.err, "--help-params"));
    proc_result_free(&r);
    RUN(&r, "simulate", "--preset", "paper-fg4", "--until", "1");
    s_expect_line(&r, 2,
                  "lugre simulate: ", (const char *const[]){"did you mean 'paper-fig4'?", NULL});
    proc_result_free(&r);
    RUN(&r, "simulat", "--preset", "paper-fig4");
    s_expect_line(&r, 2, "lugre: ", (const char *const[]){"did you mean 'simulate'?", NULL});
    proc_result_free(&r);
    RUN(&r, "simulate", "--preset", "paper-fig4", "--untl", "1");
    s_expect_line(&r, 2,
                  "lugre simulate: ", (const char *const[]){"did you mean '--until'?", NULL});
    proc_result_free(&r);
    RUN(&r, "--servr", "tcp://127.0.0.1:1", "list");
    s_expect_line(&r, 2, "lugre: ", (const char *const[]){"did you mean '--server'?", NULL});
    proc_result_free(&r);
    RUN(&r, "simulate", "--preset", "paper-fig4", "--until", "1", "--method", "rk5");
    s_expect_line(&r, 2, "lugre simulate: ", (const char *const[]){"did you mean 'rk4'?", NULL});
    proc_result_free(&r);
    RUN(&r, "sweep", "--preset", "paper-fig4", "--vary", "sigm2=0:1:2", "--until", "1");
    s_expect_line(&r, 2, "lugre sweep: ", (const char *const[]){"did you mean 'sigma2'?", NULL});
    proc_result_free(&r);
    RUN(&r, "simulate", "--preset", "paper-fig4", "--until", "0");
    s_expect_line(&r, 2,
                  "lugre simulate: ", (const char *const[]){"--until 0: must be positive", NULL});
    proc_result_free(&r);
}

/* --max-internal-steps bounds one communication step, stick/slip stops included (sim.h): one
 * step of 20 s of paper-fig4 with --max-step 1e-3 takes at least 20000 solver steps, so it fails
 * at 5000 as too much work, naming the flag, and passes at 100000; a limit past the daemon's
 * names the daemon's option and the user's flag. */
static void test_max_internal_steps(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "simulate", "--preset", "paper-fig4", "--until", "20", "--dt", "20", "--max-step",
        "1e-3", "--max-internal-steps", "5000", "--quiet");
    s_expect_line(&r, 1, "lugre simulate: ",
                  (const char *const[]){"too much work", "max_internal_steps", "intact", NULL});
    proc_result_free(&r);
    RUN(&r, "simulate", "--preset", "paper-fig4", "--until", "20", "--dt", "20", "--max-step",
        "1e-3", "--max-internal-steps", "100000", "--quiet");
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "t 20"));
    proc_result_free(&r);
    RUN(&r, "simulate", "--preset", "paper-fig4", "--until", "1", "--max-internal-steps",
        "20000000");
    s_expect_line(
        &r, 1, "lugre simulate: ",
        (const char *const[]){"lugred --max-internal-steps", "(--max-internal-steps)", NULL});
    proc_result_free(&r);
    RUN(&r, "create", "--max-internal-steps", "0");
    assert_int_equal(r.status, 2);
    proc_result_free(&r);
}

/* The server's errors: the program and command once, in the words of the CLI. */
static void test_messages_daemon(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "--server", s_daemon.rpc, "destroy", "999999");
    s_expect_line(&r, 1, "lugre destroy: ", (const char *const[]){"no session 999999", NULL});
    assert_null(strstr(r.err, "destroy: destroy"));
    assert_null(strstr(r.err, "session_id"));
    proc_result_free(&r);
    RUN(&r, "--server", s_daemon.rpc, "create", "--preset", "paper-fig4");
    char id[32];
    snprintf(id, sizeof id, "%ld", strtol(r.out, NULL, 10));
    assert_non_null(strstr(r.err, "keeps no trace")); /* said at once, not at the plot */
    proc_result_free(&r);
    /* --dt 0 is refused, not taken for the default (the core's bounds: test_solver_rows) */
    RUN(&r, "--server", s_daemon.rpc, "create", "--dt", "0");
    s_expect_line(
        &r, 2, "lugre create: ", (const char *const[]){"--dt 0: must be in [1e-09, 1000]", NULL});
    proc_result_free(&r);
    /* an input given to `set` is named with the command that sets it, and that one works */
    RUN(&r, "--server", s_daemon.rpc, "set", id, "vp=0.5");
    char want[96];
    snprintf(want, sizeof want, "use lugre inputs %s --vp 0.5", id);
    s_expect_line(&r, 2, "lugre set: ", (const char *const[]){want, NULL});
    proc_result_free(&r);
    RUN(&r, "--server", s_daemon.rpc, "inputs", id, "--vp", "0.5");
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    RUN(&r, "--server", s_daemon.rpc, "trace", id);
    s_expect_line(&r, 1, "lugre trace: ", (const char *const[]){"lugre create --stream", NULL});
    assert_null(strstr(r.err, "stream.enabled"));
    proc_result_free(&r);
    /* a trace whose file is full: exit 1 and say so */
    RUN(&r, "--server", s_daemon.rpc, "create", "--preset", "paper-fig4", "--stream");
    snprintf(id, sizeof id, "%ld", strtol(r.out, NULL, 10));
    proc_result_free(&r);
    RUN(&r, "--server", s_daemon.rpc, "step", id, "--count", "2000");
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    RUN(&r, "--server", s_daemon.rpc, "trace", id, "--out", "/dev/full");
    s_expect_line(&r, 1,
                  "lugre trace: ", (const char *const[]){"--out /dev/full: writing failed", NULL});
    proc_result_free(&r);
    RUN(&r, "--server", s_daemon.rpc, "create", "--preset", "paper-fig4", "--realtime", "1");
    snprintf(id, sizeof id, "%ld", strtol(r.out, NULL, 10));
    proc_result_free(&r);
    RUN(&r, "--server", s_daemon.rpc, "step", id);
    s_expect_line(&r, 1, "lugre step: ", (const char *const[]){"lugre run ID --stop", NULL});
    assert_null(strstr(r.err, "Run{stop}"));
    proc_result_free(&r);
}

/* The state line of `lugre get`: "state     x=... l=... v=... z=...". */
static char *s_state_line(const char *id)
{
    proc_result r;
    RUN(&r, "--server", s_daemon.rpc, "get", (char *)id);
    assert_int_equal(r.status, 0);
    const char *p = strstr(r.out, "\nstate ");
    assert_non_null(p);
    p++;
    size_t n = strcspn(p, "\n");
    char *line = strndup(p, n);
    proc_result_free(&r);
    return line;
}

/* lugre fork: a new session at the source's state; the source and its forks go on bit for bit
 * alike under the same steps (docs/state.md). */
static void test_fork(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "--server", s_daemon.rpc, "create", "--preset", "paper-fig4");
    char src[32], dst[32];
    snprintf(src, sizeof src, "%ld", strtol(r.out, NULL, 10));
    proc_result_free(&r);
    RUN(&r, "--server", s_daemon.rpc, "step", src, "--count", "137");
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    RUN(&r, "--server", s_daemon.rpc, "fork", src, "--label", "branch", "--json");
    assert_int_equal(r.status, 0);
    assert_json_valid(r.out, r.out_len);
    assert_non_null(strstr(r.out, "\"label\":\"branch\""));
    assert_non_null(strstr(r.out, "\"step_index\":137"));
    const char *idp = strstr(r.out, "\"id\":");
    assert_non_null(idp);
    snprintf(dst, sizeof dst, "%ld", strtol(idp + 5, NULL, 10));
    assert_string_not_equal(src, dst);
    proc_result_free(&r);
    RUN(&r, "--server", s_daemon.rpc, "fork", src);
    assert_int_equal(r.status, 0);
    char dst2[32];
    snprintf(dst2, sizeof dst2, "%ld", strtol(r.out, NULL, 10));
    proc_result_free(&r);
    /* the same steps on both forks give the same state, to the bit */
    const char *ids[] = {src, dst, dst2};
    for (int i = 0; i < 3; i++) {
        RUN(&r, "--server", s_daemon.rpc, "step", (char *)ids[i], "--count", "250");
        assert_int_equal(r.status, 0);
        proc_result_free(&r);
    }
    char *a = s_state_line(dst), *b = s_state_line(dst2), *c = s_state_line(src);
    assert_string_equal(a, b);
    /* and the source too, to the bit (docs/state.md: a fork continues as its origin) */
    assert_string_equal(a, c);
    free(a);
    free(b);
    free(c);
    /* a session that is not there: one line, exit 1 */
    RUN(&r, "--server", s_daemon.rpc, "fork", "999999");
    assert_int_equal(r.status, 1);
    assert_int_equal(s_count_lines(r.err), 1);
    assert_non_null(strstr(r.err, "lugre fork: "));
    proc_result_free(&r);
    /* and no daemon named: refused like the other session commands */
    RUN(&r, "fork", src);
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "LUGRE_SERVER"));
    proc_result_free(&r);
}

/* The help texts say what reset and linearize do. */
static void test_help_says_what_it_does(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "reset", "--help");
    assert_non_null(strstr(r.out, "the inputs vp and u to the model's"));
    proc_result_free(&r);
    RUN(&r, "linearize", "--preset", "canudas1995", "--state", "0,0.5,0.01,0");
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "eigenvalues of this jacobian (at the state above)"));
    assert_non_null(
        strstr(r.out, "characteristic polynomial of the (l, v, z) block at the origin"));
    proc_result_free(&r);
}

/* One vocabulary: numbers as the shortest text that reads back, an optional units header. */
static void test_vocabulary(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "sweep", "--preset", "paper-fig4", "--vary", "sigma2=0:0.2:3", "--until", "2",
        "--quiet");
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, ",0.1,"));
    assert_non_null(strstr(r.out, ",0.2,"));
    assert_null(strstr(r.out, "0.20000000000000001"));
    assert_null(strstr(r.out, "0.10000000000000001"));
    proc_result_free(&r);
    char path[256];
    s_tmpname(path, sizeof path, "units.csv");
    RUN(&r, "simulate", "--preset", "paper-fig4", "--until", "0.05", "--csv", path, "--units");
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    char *csv = (char *)fs_read_file(path, NULL);
    assert_non_null(csv);
    assert_true(
        strncmp(csv, "t[s],x[m],v[m/s],z[m],l[m],F[N],vp[m/s],u[N]\n0,0,0,0,0,0,2,0\n", 57) == 0);
    /* every number reads back: the rows parse as five rows after the header */
    assert_int_equal(s_count_lines(csv), 7);
    free(csv);
    unlink(path);
}

/* ---- plot ------------------------------------------------------------------------------- */

static void s_write(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* A stand-in gnuplot that keeps the script and the first data block it was given and writes a
 * stand-in figure, so the test sees exactly what lugre plot hands to gnuplot. */
static void s_fake_gnuplot(const char *dir, char *path, size_t len)
{
    snprintf(path, len, "%s/gnuplot", dir);
    char text[2048];
    snprintf(text, sizeof text,
             "#!/bin/sh\n"
             "cat > '%s/script.gp'\n"
             "d=$(sed -n \"s/^D0 = '\\(.*\\)'$/\\1/p\" '%s/script.gp')\n"
             "cp \"$d\" '%s/data0'\n"
             "o=$(sed -n \"s/^set output '\\(.*\\)'$/\\1/p\" '%s/script.gp' | head -n 1)\n"
             "printf 'fake image' > \"$o\"\n",
             dir, dir, dir, dir);
    s_write(path, text);
    assert_int_equal(chmod(path, 0755), 0);
}

static void test_plot(void **state)
{
    (void)state;
    char dir[256], gp[300], csv[300], png[300], data[300];
    s_tmpname(dir, sizeof dir, "plot");
    assert_int_equal(mkdir(dir, 0700), 0);
    s_fake_gnuplot(dir, gp, sizeof gp);
    setenv("LUGRE_GNUPLOT", gp, 1);
    snprintf(csv, sizeof csv, "%s/reset.csv", dir);
    snprintf(png, sizeof png, "%s/out.png", dir);
    snprintf(data, sizeof data, "%s/data0", dir);
    /* a trace with a reset in it, and only the columns of the panel drawn (t, v), the
     * second with a unit suffix */
    s_write(csv, "t,v[m/s]\n0,0\n1,1\n2,2\n0,0\n1,1\n");
    proc_result r;
    RUN(&r, "plot", csv, "--panels", "v", "--out", png);
    if (r.status != 0)
        fail_msg("plot: status %d, '%s'", r.status, r.err);
    assert_int_equal(r.out_len, 0);
    proc_result_free(&r);
    /* the data block breaks (a blank line) where time goes back, and only there */
    char *block = (char *)fs_read_file(data, NULL);
    assert_non_null(block);
    const char *gap = strstr(block, "\n\n");
    assert_non_null(gap);
    assert_null(strstr(gap + 2, "\n\n"));
    assert_true(strncmp(gap + 2, "0 ", 2) == 0);
    free(block);
    /* a column that is drawn must be there */
    RUN(&r, "plot", csv, "--panels", "F", "--out", png);
    assert_int_equal(r.status, 1);
    assert_non_null(strstr(r.err, "no column 'F'"));
    proc_result_free(&r);
    unsetenv("LUGRE_GNUPLOT");

    /* an output folder that does not exist: one clear line, nothing on stdout (no image
     * bytes on a terminal or anywhere else) */
    RUN(&r, "plot", csv, "--panels", "v", "--out", "/nonexistent/dir/x.png");
    assert_int_equal(r.status, 2);
    assert_int_equal(r.out_len, 0);
    assert_int_equal(s_count_lines(r.err), 1);
    assert_non_null(strstr(r.err, "the folder /nonexistent/dir does not exist"));
    proc_result_free(&r);
    assert_int_equal(fs_rm_rf(dir), 0);
}

/* step-batch: usage, help, and per-session outcomes on a daemon (a fresh one: sessions 7 and 8
 * are not there, so each fails alone and the exit status is 1). */
static void test_step_batch(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "--server", s_daemon.rpc, "step-batch");
    assert_int_equal(r.status, 2);
    proc_result_free(&r);
    RUN(&r, "step-batch", "--help");
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "usage: lugre step-batch"));
    proc_result_free(&r);
    RUN(&r, "--server", s_daemon.rpc, "step-batch", "x:1");
    assert_int_equal(r.status, 2);
    proc_result_free(&r);
    RUN(&r, "--server", s_daemon.rpc, "step-batch", "--json", "7", "8:3");
    assert_int_equal(r.status, 1);
    assert_int_equal(s_count_lines(r.out), 2);
    assert_non_null(strstr(r.out, "\"session_id\":7,\"error\":\"not found\""));
    assert_non_null(strstr(r.out, "\"session_id\":8,\"error\""));
    proc_result_free(&r);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_cli PATH-TO-lugre PATH-TO-lugred\n");
        return 2;
    }
    s_lugre = argv[1];
    s_lugred = argv[2];
    unsetenv("LUGRE_SERVER"); /* the embedded server's tests run without a daemon */
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_help_everywhere),
        cmocka_unit_test(test_usage_errors_exit_2),
        cmocka_unit_test(test_simulate_csv),
        cmocka_unit_test(test_simulate_metrics_json),
        cmocka_unit_test(test_sweep_shards_union),
        cmocka_unit_test(test_sweep_point_errors),
        cmocka_unit_test(test_linearize_json),
        cmocka_unit_test(test_params_table),
        cmocka_unit_test_setup_teardown(test_session_commands_daemon, s_daemon_up, s_daemon_down),
        cmocka_unit_test_setup_teardown(test_lugre_server_variable, s_daemon_up, s_daemon_down),
        cmocka_unit_test(test_daemon_commands_need_server),
        cmocka_unit_test(test_fail_fast),
        cmocka_unit_test(test_slow_call_after_fast_hello),
        cmocka_unit_test(test_messages_suggest),
        cmocka_unit_test(test_max_internal_steps),
        cmocka_unit_test(test_plot),
        cmocka_unit_test(test_vocabulary),
        cmocka_unit_test_setup_teardown(test_fork, s_daemon_up, s_daemon_down),
        cmocka_unit_test(test_help_says_what_it_does),
        cmocka_unit_test_setup_teardown(test_messages_daemon, s_daemon_up, s_daemon_down),
        cmocka_unit_test_setup_teardown(test_step_batch, s_daemon_up, s_daemon_down),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
