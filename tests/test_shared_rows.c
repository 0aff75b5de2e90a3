/* test_shared_rows.c: the model and solver options are declared once (common/opt_model.h,
 * opt_solver.h), so every program that makes a session takes them alike: the solver rows'
 * bounds are the core's (lugre_solver_opts_validate), their help names the core's defaults,
 * and lugre create, simulate, sweep, lugre-dwell and lugre-position refuse the same bad values
 * with the same text, show the same help rows and accept the same good values. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "lugre/sim.h"
#include "opt_solver.h"
#include "support/proc.h"

/* ---- in process: the rows against the core ---------------------------------------------- */

/* Parses "prog --NAME VALUE" with the solver rows alone; 0 when accepted. */
static int s_accepts(const char *name, const char *value, opt_solver *out)
{
    opt_solver s = {0};
    opt_row rows[] = {OPT_SOLVER_ROWS(&s, NULL), OPT_ROW_END};
    opt_spec spec = {.prog = "test", .args = "", .summary = ""};
    char flag[64];
    snprintf(flag, sizeof flag, "--%s", name);
    char *argv[] = {"test", flag, (char *)value, NULL};
    char *pos[4];
    int npos = 0;
    FILE *keep = stderr; /* the refusals' lines are not this test's output */
    stderr = fopen("/dev/null", "w");
    int rc = opt_parse(&spec, rows, 3, argv, pos, &npos);
    fclose(stderr);
    stderr = keep;
    if (out)
        *out = s;
    return rc == OPT_OK ? 0 : -1;
}

/* Whether the core takes v for that field, the others at their defaults. */
static int s_core_accepts(const char *name, double v)
{
    lugre_solver_opts o;
    lugre_solver_opts_default(&o);
    if (strcmp(name, "dt") == 0)
        o.dt = v;
    else if (strcmp(name, "rtol") == 0)
        o.rtol = v;
    else if (strcmp(name, "atol") == 0)
        o.atol = v;
    else if (strcmp(name, "max-internal-steps") == 0)
        o.max_internal_steps = (long)v;
    else
        fail_msg("no such field %s", name);
    char err[256];
    return lugre_solver_opts_validate(&o, err, sizeof err) == LUGRE_OK;
}

/* dt, rtol, atol and max-internal-steps: a value the rows take is one the core takes, and
 * the other way round (0, the "daemon's default" of the struct, is not a value to give). */
static void test_bounds_are_the_core_s(void **state)
{
    (void)state;
    const char *names[] = {"dt", "rtol", "atol"};
    const char *probes[] = {"-1",    "0",    "1e-300", "1e-15", "1e-14", "1e-10",
                            "9e-10", "1e-9", "1e-6",   "0.01",  "0.5",   "0.999",
                            "1",     "1.5",  "999",    "1000",  "1001",  "1e9"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        for (size_t k = 0; k < sizeof probes / sizeof probes[0]; k++) {
            double v = strtod(probes[k], NULL);
            int rows = s_accepts(names[i], probes[k], NULL) == 0;
            if (rows != s_core_accepts(names[i], v))
                fail_msg("--%s %s: the rows %s it, the core %s", names[i], probes[k],
                         rows ? "take" : "refuse", rows ? "refuses" : "takes");
        }
    const char *steps[] = {"1", "2", "100000", "1000000000", "1000000001"};
    for (size_t k = 0; k < sizeof steps / sizeof steps[0]; k++)
        assert_int_equal(s_accepts("max-internal-steps", steps[k], NULL) == 0,
                         s_core_accepts("max-internal-steps", strtod(steps[k], NULL)));
    assert_int_not_equal(s_accepts("max-internal-steps", "0", NULL), 0);
    assert_int_not_equal(s_accepts("max-step", "0", NULL), 0);
    assert_int_not_equal(s_accepts("fixed-step", "-1", NULL), 0);
    opt_solver s;
    assert_int_equal(s_accepts("method", "rk4", &s), 0);
    assert_int_equal(s.method, LUGRE_METHOD_RK4);
    assert_int_not_equal(s_accepts("method", "rk5", NULL), 0);
    for (int m = 0; m < LUGRE_METHOD_COUNT; m++)
        assert_string_equal(opt_solver_methods[m], lugre_method_name((lugre_method)m));
    assert_null(opt_solver_methods[LUGRE_METHOD_COUNT]);
}

/* The number after "(default " in a row's help (or its def), against the core's default. */
static void s_expect_default(const opt_row *rows, const char *name, double want)
{
    const opt_row *r = opt_find((opt_row *)rows, name);
    assert_non_null(r);
    const char *text = r->def;
    if (!text) {
        const char *p = strstr(r->help, "(default ");
        assert_non_null(p);
        text = p + strlen("(default ");
    }
    if (strtod(text, NULL) != want)
        fail_msg("--%s: the help says %s, the core's default is %g", name, text, want);
}

static void test_defaults_are_the_core_s(void **state)
{
    (void)state;
    opt_solver s = {0};
    opt_row rows[] = {OPT_SOLVER_ROWS(&s, OPT_SOLVER_DT_DEFAULT), OPT_ROW_END};
    lugre_solver_opts d;
    lugre_solver_opts_default(&d);
    s_expect_default(rows, "dt", d.dt);
    s_expect_default(rows, "rtol", d.rtol);
    s_expect_default(rows, "atol", d.atol);
    s_expect_default(rows, "max-internal-steps", (double)d.max_internal_steps);
    assert_non_null(
        strstr(opt_find(rows, "method")->help, "(default bdf)")); /* lugre_method_name(d.method) */
    assert_string_equal(lugre_method_name(d.method), "bdf");
    /* nothing given: zero fields, the daemon's defaults */
    lugre_solver_opts o;
    opt_solver none = {0};
    opt_solver_to(&none, &o);
    assert_true(o.dt == 0 && o.rtol == 0 && o.atol == 0 && o.max_step == 0 && o.fixed_step == 0 &&
                o.max_internal_steps == 0 && o.method == LUGRE_METHOD_BDF);
}

static void test_flag_of_field(void **state)
{
    (void)state;
    char f[160];
    assert_int_equal(opt_solver_flag("solver.max_internal_steps", f, sizeof f), 0);
    assert_string_equal(f, "--max-internal-steps");
    assert_int_equal(opt_solver_flag("solver.dt", f, sizeof f), 0);
    assert_string_equal(f, "--dt");
    assert_int_equal(opt_solver_flag("solver.fixed_step", f, sizeof f), 0);
    assert_string_equal(f, "--fixed-step");
    assert_int_equal(opt_solver_flag("solver", f, sizeof f), 0);
    assert_string_equal(f, "--dt, --method, --rtol, --atol, --max-step, --fixed-step, "
                           "--max-internal-steps");
    assert_int_equal(opt_solver_flag("solverx", f, sizeof f), -1);
    assert_int_equal(opt_solver_flag("solver.nothing", f, sizeof f), -1);
    assert_int_equal(opt_solver_flag("preset", f, sizeof f), -1);
}

/* ---- the programs ----------------------------------------------------------------------- */

#define S_NPROG 5

/* The programs and the arguments each needs besides the solver options. */
static const char *const *s_prog_args(int i, const char **path)
{
    static const char *const create[] = {"create", NULL};
    static const char *const simulate[] = {"simulate", "--preset", "paper-fig4", "--until",
                                           "0.05",     "--quiet",  NULL};
    static const char *const sweep[] = {"sweep",   "--preset", "paper-fig4", "--vary", "k=1:2:2",
                                        "--until", "0.05",     "--quiet",    NULL};
    static const char *const dwell[] = {"--embed",    "--stations", "0.001:0.01",
                                        "--duration", "0.05",       NULL};
    static const char *const position[] = {"--embed",    "--target", "0.001",
                                           "--duration", "0.05",     NULL};
    const char *const *v[S_NPROG] = {create, simulate, sweep, dwell, position};
    const char *p[S_NPROG] = {LUGRE_PATH, LUGRE_PATH, LUGRE_PATH, LUGRE_DWELL_PATH,
                              LUGRE_POSITION_PATH};
    *path = p[i];
    return v[i];
}

/* Runs program i with its arguments and then extra (NULL-terminated); create with --server
 * when server is not NULL (it has no embedded server). */
static void s_run_on(const char *server, int i, const char *const *extra, proc_result *r)
{
    const char *path;
    const char *const *args = s_prog_args(i, &path);
    char *argv[32];
    int n = 0;
    argv[n++] = (char *)path;
    if (server && i == 0) {
        argv[n++] = "--server";
        argv[n++] = (char *)server;
    }
    int own_preset = 0; /* extra's --preset replaces the program's */
    for (const char *const *e = extra; e && *e; e++)
        own_preset |= strcmp(*e, "--preset") == 0;
    for (; *args; args++) {
        if (own_preset && strcmp(*args, "--preset") == 0) {
            args++;
            continue;
        }
        argv[n++] = (char *)*args;
    }
    for (; extra && *extra; extra++)
        argv[n++] = (char *)*extra;
    argv[n] = NULL;
    assert_int_equal(proc_run(argv, r, 120), 0);
}

static void s_run(int i, const char *const *extra, proc_result *r)
{
    s_run_on(NULL, i, extra, r);
}

/* The usage line without its program name and pointer: "PROG: TEXT (see 'PROG --help')". */
static void s_reason(const char *err, char *out, size_t len)
{
    const char *p = strstr(err, ": ");
    assert_non_null(p);
    snprintf(out, len, "%s", p + 2);
    char *see = strstr(out, " (see '");
    assert_non_null(see);
    *see = '\0';
}

static void test_same_refusals(void **state)
{
    (void)state;
    const char *bad[][2] = {{"--dt", "0"},
                            {"--dt", "1e-10"},
                            {"--dt", "1001"},
                            {"--dt", "x"},
                            {"--rtol", "1"},
                            {"--rtol", "1e-15"},
                            {"--atol", "0"},
                            {"--atol", "2"},
                            {"--max-step", "0"},
                            {"--fixed-step", "-1"},
                            {"--max-internal-steps", "0"},
                            {"--max-internal-steps", "1000000001"},
                            {"--method", "rk5"},
                            {"--set", "foo"},
                            {"--set", "sigm2=1"},
                            {"--set", "sigma2=-1"},
                            {"--preset", "paper-fig"}};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        char first[512] = "";
        for (int i = 0; i < S_NPROG; i++) {
            proc_result r;
            const char *extra[] = {bad[k][0], bad[k][1], NULL};
            s_run(i, extra, &r);
            if (r.status != 2)
                fail_msg("program %d %s %s: status %d (%s)", i, bad[k][0], bad[k][1], r.status,
                         r.err);
            char why[512];
            s_reason(r.err, why, sizeof why);
            if (i == 0)
                snprintf(first, sizeof first, "%s", why);
            else if (strcmp(first, why) != 0)
                fail_msg("%s %s: '%s' against create's '%s'", bad[k][0], bad[k][1], why, first);
            proc_result_free(&r);
        }
        printf("  all refuse %s %s: %s\n", bad[k][0], bad[k][1], first);
    }
}

/* The help row of --NAME with its continuation lines, the white space squeezed. */
static void s_help_row(const char *help, const char *name, char *out, size_t len)
{
    char key[64];
    snprintf(key, sizeof key, "\n  --%s ", name);
    const char *p = strstr(help, key);
    assert_non_null(p);
    p += 1;
    const char *end = p + 1;
    while ((end = strchr(end, '\n')) && strncmp(end + 1, "    ", 4) == 0)
        end++; /* continuation lines are indented further than an option's "  --" */
    size_t o = 0;
    for (; p < (end ? end : p + strlen(p)) && o + 1 < len; p++)
        if (!(*p == ' ' || *p == '\n') || (o > 0 && out[o - 1] != ' '))
            out[o++] = *p == '\n' ? ' ' : *p;
    out[o] = '\0';
}

static void test_same_help(void **state)
{
    (void)state;
    const char *rows[] = {
        "dt", "method", "rtol", "atol", "max-step", "fixed-step", "max-internal-steps"};
    char *help[S_NPROG];
    for (int i = 0; i < S_NPROG; i++) {
        proc_result r;
        const char *extra[] = {"--help", NULL};
        s_run(i, extra, &r);
        assert_int_equal(r.status, 0);
        help[i] = strdup(r.out);
        proc_result_free(&r);
    }
    for (size_t k = 0; k < sizeof rows / sizeof rows[0]; k++) {
        char first[1024], row[1024];
        s_help_row(help[0], rows[k], first, sizeof first);
        for (int i = 1; i < S_NPROG; i++) {
            s_help_row(help[i], rows[k], row, sizeof row);
            /* lugre-position's own default dt (1 kHz) is the one difference */
            if (i == 4 && strcmp(rows[k], "dt") == 0) {
                assert_non_null(strstr(row, "(default 0.001)"));
                continue;
            }
            if (strcmp(first, row) != 0)
                fail_msg("--%s: '%s' against create's '%s'", rows[k], row, first);
        }
    }
    for (int i = 0; i < S_NPROG; i++)
        free(help[i]);
}

static void test_same_good_values(void **state)
{
    (void)state;
    const char *good[] = {"--dt",
                          "0.01",
                          "--method",
                          "dopri5",
                          "--rtol",
                          "1e-8",
                          "--atol",
                          "1e-12",
                          "--max-step",
                          "0.005",
                          "--max-internal-steps",
                          "50000",
                          NULL};
    const char *rk4[] = {"--dt", "0.01", "--method", "rk4", "--fixed-step", "0.001", NULL};
    proc_daemon d;
    assert_int_equal(proc_lugred_start(&d, LUGRED_PATH, "warn", NULL, NULL, 30), 0);
    for (int i = 0; i < S_NPROG; i++) {
        proc_result r;
        s_run_on(d.rpc, i, good, &r);
        if (r.status != 0)
            fail_msg("program %d: status %d (%s)", i, r.status, r.err);
        proc_result_free(&r);
        s_run_on(d.rpc, i, rk4, &r);
        if (r.status != 0)
            fail_msg("program %d with rk4: status %d (%s)", i, r.status, r.err);
        proc_result_free(&r);
    }
    proc_daemon_stop(&d);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bounds_are_the_core_s),
        cmocka_unit_test(test_defaults_are_the_core_s),
        cmocka_unit_test(test_flag_of_field),
        cmocka_unit_test(test_same_refusals),
        cmocka_unit_test(test_same_help),
        cmocka_unit_test(test_same_good_values),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
