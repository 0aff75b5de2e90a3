/* test_cli.c: the `lugre` program itself (argv[1]), with its embedded server: --help
 * everywhere, usage errors exit 2 with one line, simulate's CSV and metrics JSON, sweep shards
 * whose union is the whole sweep, linearize's JSON, the parameter table. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "json_check.h"
#include "proc_util.h"

static const char *s_lugre; /* path of the binary under test (argv[1]) */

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

static char *s_read_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)n + 1);
    assert_non_null(buf);
    assert_int_equal(fread(buf, 1, (size_t)n, f), (size_t)n);
    buf[n] = '\0';
    fclose(f);
    return buf;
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
        {"run", "1", NULL},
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
    char *csv = s_read_file(path);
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
}

static const char *const s_metric_keys[] = {
    "cycles",        "period",        "first_breakaway",        "stick_time",   "slip_time",
    "peak_velocity", "mean_velocity", "displacement_per_cycle", "max_friction", "max_elongation"};

static void s_check_metrics(const char *json, size_t len, int expect_cycles)
{
    assert_true(json_valid(json, len));
    assert_int_equal(json_object_size(json, len), 10);
    for (size_t i = 0; i < 10; i++) {
        const char *v;
        size_t vl;
        if (!json_member(json, len, s_metric_keys[i], &v, &vl))
            fail_msg("no key %s in %.*s", s_metric_keys[i], (int)len, json);
        assert_true(json_is_number(v, vl) || json_is_null(v, vl));
    }
    const char *v;
    size_t vl;
    assert_true(json_member(json, len, "cycles", &v, &vl));
    assert_true(json_is_number(v, vl));
    assert_true(json_member(json, len, "period", &v, &vl));
    if (expect_cycles)
        assert_true(json_is_number(v, vl));
    else
        assert_true(json_is_null(v, vl));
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
        assert_true(json_valid(all[i], strlen(all[i])));
        char want[32];
        snprintf(want, sizeof want, "{\"index\":%zu,", i);
        assert_int_equal(strncmp(all[i], want, strlen(want)), 0);
        const char *v;
        size_t vl;
        assert_true(json_member(all[i], strlen(all[i]), "error", &v, &vl));
        assert_true(json_is_null(v, vl));
        for (size_t k = 0; k < 10; k++)
            assert_true(json_member(all[i], strlen(all[i]), s_metric_keys[k], &v, &vl));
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
    const char *v;
    size_t vl;
    assert_true(json_member(l[0], strlen(l[0]), "error", &v, &vl));
    assert_false(json_is_null(v, vl));
    assert_true(json_member(l[1], strlen(l[1]), "error", &v, &vl));
    assert_true(json_is_null(v, vl));
    proc_result_free(&r);
}

/* ---- linearize, params ------------------------------------------------------------------ */

static void test_linearize_json(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "linearize", "--preset", "paper-fig4", "--set", "sigma2=0.5", "--json");
    assert_int_equal(r.status, 0);
    assert_true(json_valid(r.out, r.out_len));
    const char *v, *e;
    size_t vl, el;
    assert_true(json_member(r.out, r.out_len, "jacobian", &v, &vl));
    assert_int_equal(json_array_len(v, vl), 4);
    for (size_t i = 0; i < 4; i++) {
        assert_true(json_array_at(v, vl, i, &e, &el));
        assert_int_equal(json_array_len(e, el), 4);
    }
    assert_true(json_member(r.out, r.out_len, "eigenvalues", &v, &vl));
    int n = json_array_len(v, vl);
    assert_true(n >= 3 && n <= 4);
    for (int i = 0; i < n; i++) {
        assert_true(json_array_at(v, vl, (size_t)i, &e, &el));
        assert_int_equal(json_array_len(e, el), 2); /* [re, im] */
        const char *x;
        size_t xl;
        assert_true(json_array_at(e, el, 0, &x, &xl));
        assert_true(json_is_number(x, xl));
        assert_true(json_array_at(e, el, 1, &x, &xl));
        assert_true(json_is_number(x, xl));
    }
    assert_true(json_member(r.out, r.out_len, "characteristic_polynomial", &v, &vl));
    assert_int_equal(json_array_len(v, vl), 4);
    assert_true(json_array_at(v, vl, 0, &e, &el));
    assert_true(el == 1 && e[0] == '1'); /* monic, highest power first */
    assert_true(json_member(r.out, r.out_len, "critical_damping", &v, &vl));
    assert_true(json_is_number(v, vl));
    assert_true(fabs(strtod(v, NULL) - 2.0 * sqrt(2.0)) < 1e-12);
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
    assert_true(json_valid(r.out, r.out_len));
    proc_result_free(&r);
}

static void test_session_commands_embedded(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "create", "--preset", "paper-fig4", "--label", "x");
    assert_int_equal(r.status, 0);
    assert_true(strtol(r.out, NULL, 10) > 0);
    proc_result_free(&r);
    /* the embedded server starts empty each time */
    RUN(&r, "get", "1");
    assert_int_equal(r.status, 1);
    assert_int_equal(s_count_lines(r.err), 1);
    assert_non_null(strstr(r.err, "lugre get"));
    proc_result_free(&r);
    RUN(&r, "stats", "--json");
    assert_int_equal(r.status, 0);
    assert_true(json_valid(r.out, r.out_len));
    proc_result_free(&r);
}

/* step-batch: usage, help, and per-session outcomes (the embedded server starts empty, so a
 * session of its own first; the unknown one fails alone and makes the exit status 1). */
static void test_step_batch(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "step-batch");
    assert_int_equal(r.status, 2);
    proc_result_free(&r);
    RUN(&r, "step-batch", "--help");
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "usage: lugre step-batch"));
    proc_result_free(&r);
    RUN(&r, "step-batch", "x:1");
    assert_int_equal(r.status, 2);
    proc_result_free(&r);
    RUN(&r, "step-batch", "--json", "7", "8:3");
    assert_int_equal(r.status, 1);
    assert_int_equal(s_count_lines(r.out), 2);
    assert_non_null(strstr(r.out, "\"session_id\":7,\"error\":\"not found\""));
    assert_non_null(strstr(r.out, "\"session_id\":8,\"error\""));
    proc_result_free(&r);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_cli PATH-TO-lugre\n");
        return 2;
    }
    s_lugre = argv[1];
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_help_everywhere),
        cmocka_unit_test(test_usage_errors_exit_2),
        cmocka_unit_test(test_simulate_csv),
        cmocka_unit_test(test_simulate_metrics_json),
        cmocka_unit_test(test_sweep_shards_union),
        cmocka_unit_test(test_sweep_point_errors),
        cmocka_unit_test(test_linearize_json),
        cmocka_unit_test(test_params_table),
        cmocka_unit_test(test_session_commands_embedded),
        cmocka_unit_test(test_step_batch),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
