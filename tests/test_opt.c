/* test_opt.c: the one option parser (common/opt.c), "did you mean" (suggest.c), and
 * the JSON, trace CSV and number writers the programs share. */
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

#include "json_writer.h"
#include "opt.h"
#include "suggest.h"
#include "trace_csv.h"

/* ---- capture what a call writes to stderr ----------------------------------------------- */

static char s_err[4096];
static int s_saved = -1;
static FILE *s_tmp;

static void s_capture(void)
{
    fflush(stderr);
    s_tmp = tmpfile();
    assert_non_null(s_tmp);
    s_saved = dup(fileno(stderr));
    dup2(fileno(s_tmp), fileno(stderr));
}

static const char *s_captured(void)
{
    fflush(stderr);
    dup2(s_saved, fileno(stderr));
    close(s_saved);
    rewind(s_tmp);
    size_t n = fread(s_err, 1, sizeof s_err - 1, s_tmp);
    s_err[n] = '\0';
    fclose(s_tmp);
    return s_err;
}

/* ---- a table ---------------------------------------------------------------------------- */

typedef struct s_vals {
    int flag, count, mode;
    uint64_t n;
    double dt, frac;
    const char *name;
    opt_list set;
} s_vals;

static const char *const s_modes[] = {"lockstep", "realtime", NULL};

#define S_ROWS(v)                                                                                  \
    opt_row rows[] = {                                                                             \
        {ROW_FLAG("flag", &(v).flag, "a flag")},                                                   \
        {ROW_INT("count", &(v).count, "N", "a count"), ROW_RANGE(1, 10), ROW_DEF("3")},            \
        {ROW_UINT("n", &(v).n, "N", "a big count")},                                               \
        {ROW_DBL("dt", &(v).dt, "S", "a step"), ROW_POSITIVE},                                     \
        {ROW_DBL("frac", &(v).frac, "F", "a fraction"), ROW_FLAGS(OPT_BOUNDED | OPT_MAX_OPEN),     \
         .min = 0, .max = 1},                                                                      \
        {ROW_STR("name", &(v).name, "TEXT", "a name"), ROW_ENV("TEST_OPT_NAME")},                  \
        {ROW_ENUM("mode", &(v).mode, s_modes, "MODE", "the mode")},                                \
        {ROW_LIST("set", &(v).set, "K=V", "an override")},                                         \
        {ROW_STR("param", &(v).name, "TEXT", "old name"), .alias_of = "name"},                     \
        OPT_ROW_END}

static const opt_spec s_spec = {
    .prog = "prog cmd", .args = "[X]", .summary = "Tests.", .min_pos = 0, .max_pos = 1};

static int s_run(opt_row *rows, int argc, char **argv, int *npos)
{
    char *pos[16];
    return opt_parse(&s_spec, rows, argc, argv, pos, npos);
}

static void test_defaults_and_values(void **state)
{
    (void)state;
    unsetenv("TEST_OPT_NAME");
    s_vals v = {0};
    S_ROWS(v);
    char *argv[] = {"cmd",    "--flag",   "--count=7", "--n", "123",   "--dt", "0.5",
                    "--mode", "realtime", "--set",     "a=1", "--set", "b=2",  "pos"};
    int npos = 0;
    assert_int_equal(s_run(rows, 14, argv, &npos), OPT_OK);
    assert_int_equal(v.flag, 1);
    assert_int_equal(v.count, 7);
    assert_int_equal(v.n, 123);
    assert_true(v.dt == 0.5);
    assert_int_equal(v.mode, 1);
    assert_int_equal(v.set.n, 2);
    assert_string_equal(v.set.v[1], "b=2");
    assert_int_equal(npos, 1);
    assert_true(opt_given(rows, "dt"));
    assert_false(opt_given(rows, "frac"));
    assert_false(opt_given(rows, "nonexistent"));
    opt_list_free(&v.set);
}

static void test_default_applies(void **state)
{
    (void)state;
    s_vals w = {0};
    S_ROWS(w);
    char *argv2[] = {"cmd"};
    int npos;
    assert_int_equal(opt_parse(&s_spec, rows, 1, argv2, NULL, &npos), OPT_OK);
    assert_int_equal(w.count, 3); /* the row's default */
    assert_false(opt_given(rows, "count"));
}

static void test_environment(void **state)
{
    (void)state;
    setenv("TEST_OPT_NAME", "from-env", 1);
    s_vals v = {0};
    S_ROWS(v);
    char *argv[] = {"cmd"};
    int npos;
    assert_int_equal(s_run(rows, 1, argv, &npos), OPT_OK);
    assert_string_equal(v.name, "from-env");
    assert_true(opt_given(rows, "name"));
    /* the command line wins over the environment, and is not "given twice" */
    char *argv2[] = {"cmd", "--name", "flag"};
    assert_int_equal(s_run(rows, 3, argv2, &npos), OPT_OK);
    assert_string_equal(v.name, "flag");
    unsetenv("TEST_OPT_NAME");
}

static void s_expect_usage(int argc, char **argv, const char *needle)
{
    s_vals v = {0};
    S_ROWS(v);
    int npos;
    s_capture();
    int rc = s_run(rows, argc, argv, &npos);
    const char *err = s_captured();
    assert_int_equal(rc, OPT_USAGE);
    if (!strstr(err, needle))
        fail_msg("wanted '%s' in '%s'", needle, err);
    /* one line, naming the program once */
    assert_non_null(strstr(err, "prog cmd: "));
    assert_null(strstr(strstr(err, "prog cmd: ") + 1, "prog cmd: "));
    opt_list_free(&v.set);
}

static void test_bounds(void **state)
{
    (void)state;
    s_expect_usage(3, (char *[]){"cmd", "--count", "0", NULL}, "--count 0: must be 1..10");
    s_expect_usage(3, (char *[]){"cmd", "--count", "11", NULL}, "--count 11: must be 1..10");
    s_expect_usage(3, (char *[]){"cmd", "--count", "2.5", NULL}, "--count 2.5: not an integer");
    s_expect_usage(3, (char *[]){"cmd", "--dt", "0", NULL}, "--dt 0: must be positive");
    s_expect_usage(3, (char *[]){"cmd", "--dt", "-1", NULL}, "--dt -1: must be positive");
    s_expect_usage(3, (char *[]){"cmd", "--dt", "nan", NULL}, "--dt nan: not a finite number");
    s_expect_usage(3, (char *[]){"cmd", "--frac", "1", NULL}, "--frac 1: must be in [0, 1)");
    s_expect_usage(3, (char *[]){"cmd", "--n", "-3", NULL}, "--n -3: not a non-negative integer");
    s_expect_usage(3, (char *[]){"cmd", "--mode", "realtim", NULL},
                   "--mode realtim: want lockstep or realtime; did you mean 'realtime'?");
    s_expect_usage(3, (char *[]){"cmd", "--name", "", NULL}, "--name: empty value");
    s_expect_usage(2, (char *[]){"cmd", "--dt", NULL}, "--dt needs an argument (S)");
    s_expect_usage(5, (char *[]){"cmd", "--dt", "1", "--dt", "2", NULL}, "--dt given twice");
    s_expect_usage(2, (char *[]){"cmd", "--flag=1", NULL}, "--flag takes no value");
    s_expect_usage(3, (char *[]){"cmd", "a", "b", NULL}, "unexpected argument 'b'");
    s_expect_usage(2, (char *[]){"cmd", "--cuont", NULL},
                   "unknown option '--cuont'; did you mean '--count'?");
    s_expect_usage(2, (char *[]){"cmd", "--zzzzzz", NULL}, "unknown option '--zzzzzz' (see");

    /* in range is fine, at both closed ends */
    s_vals v = {0};
    S_ROWS(v);
    int npos;
    assert_int_equal(s_run(rows, 5, (char *[]){"cmd", "--count", "10", "--frac", "0", NULL}, &npos),
                     OPT_OK);
}

static void test_required_and_alias(void **state)
{
    (void)state;
    const char *name = NULL;
    double until = 0;
    opt_row rows[] = {{ROW_DBL("until", &until, "T", "end"), ROW_POSITIVE, ROW_REQUIRED},
                      {ROW_STR("set", &name, "K=V", "new name")},
                      {ROW_STR("param", &name, "K=V", "old name"), .alias_of = "set"},
                      OPT_ROW_END};
    char *pos[4];
    int npos;
    s_capture();
    int rc = opt_parse(&s_spec, rows, 1, (char *[]){"cmd", NULL}, pos, &npos);
    assert_int_equal(rc, OPT_USAGE);
    assert_non_null(strstr(s_captured(), "--until T is required"));
    s_capture();
    rc = opt_parse(&s_spec, rows, 5, (char *[]){"cmd", "--until", "1", "--param", "a=1", NULL}, pos,
                   &npos);
    const char *err = s_captured();
    assert_int_equal(rc, OPT_OK);
    assert_string_equal(name, "a=1");
    assert_true(opt_given(rows, "set"));
    assert_non_null(strstr(err, "--param is deprecated: use --set"));
}

/* --help names every row the parser takes, with its metavar, and nothing else. */
static void test_help_from_table(void **state)
{
    (void)state;
    s_vals v = {0};
    S_ROWS(v);
    char buf[8192];
    FILE *f = fmemopen(buf, sizeof buf, "w");
    opt_help(f, &s_spec, rows);
    fclose(f);
    assert_non_null(strstr(buf, "usage: prog cmd [options] [X]"));
    for (opt_row *o = rows; o->name; o++) {
        char want[64];
        if (o->type == OPT_FLAG)
            snprintf(want, sizeof want, "  --%s ", o->name);
        else
            snprintf(want, sizeof want, "  --%s %s", o->name, o->metavar);
        if (!strstr(buf, want))
            fail_msg("help lacks '%s'", want);
    }
    assert_non_null(strstr(buf, "(repeatable)"));
    assert_non_null(strstr(buf, "(env TEST_OPT_NAME)"));
    assert_non_null(strstr(buf, "deprecated: the same as --name"));
    assert_non_null(strstr(buf, "-h, --help"));

    /* --help itself: OPT_EXIT, nothing parsed after it */
    FILE *saved = stdout;
    stdout = fopen("/dev/null", "w");
    int npos;
    int rc = s_run(rows, 3, (char *[]){"cmd", "--help", "--bogus", NULL}, &npos);
    fclose(stdout);
    stdout = saved;
    assert_int_equal(rc, OPT_EXIT);
}

/* OPT_SHOW_RANGE: the closed range beside the default (lugred's --help), only when asked. */
static void test_help_range(void **state)
{
    (void)state;
    uint64_t n = 0;
    double x = 0;
    opt_row rows[] = {{ROW_UINT("n", &n, "N", "count"), ROW_DEF("5"),
                       .flags = OPT_BOUNDED | OPT_SHOW_DEF | OPT_SHOW_RANGE, .min = 1,
                       .max = 1 << 20},
                      {ROW_DBL("x", &x, "X", "ratio"), ROW_DEF("0.5"), ROW_RANGE(0, 1)},
                      OPT_ROW_END};
    opt_spec spec = {.prog = "prog", .summary = "s"};
    char buf[2048];
    FILE *f = fmemopen(buf, sizeof buf, "w");
    opt_help(f, &spec, rows);
    fclose(f);
    assert_non_null(strstr(buf, "count (default 5, range [1, 1048576])"));
    assert_non_null(strstr(buf, "ratio\n")); /* neither default nor range unless asked */
}

static void test_stop_at_positional(void **state)
{
    (void)state;
    const char *server = NULL;
    opt_row rows[] = {{ROW_STR("server", &server, "EP", "endpoint")}, OPT_ROW_END};
    opt_spec spec = {.prog = "lugre", .stop_at_pos = 1, .max_pos = -1};
    char *pos[8];
    int npos;
    char *argv[] = {"lugre", "--server", "tcp://x:1", "list", "--json", "--server", "y"};
    assert_int_equal(opt_parse(&spec, rows, 7, argv, pos, &npos), OPT_OK);
    assert_string_equal(server, "tcp://x:1");
    assert_int_equal(npos, 4);
    assert_string_equal(pos[0], "list");
    assert_string_equal(pos[1], "--json");
}

static void test_suggest(void **state)
{
    (void)state;
    assert_int_equal(suggest_distance("sigm2", "sigma2"), 1);
    assert_int_equal(suggest_distance("", "abc"), 3);
    assert_int_equal(suggest_distance("kitten", "sitting"), 3);
    const char *names[] = {"sigma0", "sigma1", "sigma2", "Fc", "Fs", NULL};
    assert_string_equal(suggest_best("sigm2", names, 5), "sigma2");
    assert_string_equal(suggest_best("sigma", names, 5), "sigma0"); /* a prefix */
    assert_null(suggest_best("velocity", names, 5));
    assert_null(suggest_best("", names, 5));
}

static void test_writers(void **state)
{
    (void)state;
    char buf[1024];
    FILE *f = fmemopen(buf, sizeof buf, "w");
    jw w;
    jw_init(&w, f);
    jw_obj(&w, NULL);
    jw_str(&w, "s", "a\"b\n");
    jw_num(&w, "x", 0.25);
    jw_num(&w, "nan", NAN);
    jw_arr(&w, "a");
    jw_u64(&w, NULL, 1);
    jw_bool(&w, NULL, 0);
    jw_end(&w, ']');
    jw_end(&w, '}');
    fclose(f);
    assert_string_equal(buf, "{\"s\":\"a\\\"b\\n\",\"x\":0.25,\"nan\":null,\"a\":[1,false]}\n");

    f = fmemopen(buf, sizeof buf, "w");
    trace_csv_header(f, 0);
    trace_csv_header(f, 1);
    lugre_sample s = {
        .t = 0.5, .x = 1, .v = -2.5, .z = 0x1p-40, .l = 0, .F = 3, .vp = 0.125, .u = 0};
    trace_csv_row(f, &s);
    fclose(f);
    assert_string_equal(buf, "t,x,v,z,l,F,vp,u\nt[s],x[m],v[m/s],z[m],l[m],F[N],vp[m/"
                             "s],u[N]\n0.5,1,-2.5,9.094947017729282e-13,0,3,0.125,0\n");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_and_values),
        cmocka_unit_test(test_default_applies),
        cmocka_unit_test(test_environment),
        cmocka_unit_test(test_bounds),
        cmocka_unit_test(test_required_and_alias),
        cmocka_unit_test(test_help_from_table),
        cmocka_unit_test(test_help_range),
        cmocka_unit_test(test_stop_at_positional),
        cmocka_unit_test(test_suggest),
        cmocka_unit_test(test_writers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
