/* test_plot.c: `lugre plot` on what the other commands write besides a trace CSV (#23 item 7):
 * - an MCAP recording (here from `lugre simulate --csv FILE.mcap`) draws the same data as the
 *   CSV of the same run; one with several sessions draws one line per session, --session one;
 *   an MCAP file that is not lugre's gets one clear line and exit status 1;
 * - a sweep CSV (`lugre sweep`) draws its metrics against the swept parameter, one line per
 *   combination of the other swept parameters.
 * A fake gnuplot (a shell script) keeps the script and the data files it was given, so the
 * checks read exactly what would be drawn; with the real gnuplot a PNG is written. No server:
 * simulate and sweep run on their embedded one. */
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

#include "support/fs.h"
#include "mcap.h"
#include "support/proc.h"
#include "trace_sink.h"

static char s_dir[256];

static void s_path(char *buf, size_t len, const char *name)
{
    snprintf(buf, len, "%s/%s", s_dir, name);
}

static void s_write(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    assert_int_equal(fclose(f), 0);
}

/* A gnuplot that keeps its script (script.gp) and every data file Dn (dataN), and writes a
 * placeholder image where the script says. */
static void s_fake_gnuplot(void)
{
    char path[300], text[4096];
    s_path(path, sizeof path, "gnuplot");
    snprintf(text, sizeof text,
             "#!/bin/sh\n"
             "cat > '%s/script.gp'\n"
             "rm -f '%s'/data?\n"
             "sed -n \"s/^D\\([0-9]\\) = '\\(.*\\)'$/\\1 \\2/p\" '%s/script.gp' |\n"
             "while read n d; do cp \"$d\" '%s'/data$n; done\n"
             "o=$(sed -n \"s/^set output '\\(.*\\)'$/\\1/p\" '%s/script.gp' | head -n 1)\n"
             "printf 'fake image' > \"$o\"\n",
             s_dir, s_dir, s_dir, s_dir, s_dir);
    s_write(path, text);
    assert_int_equal(chmod(path, 0755), 0);
    setenv("LUGRE_GNUPLOT", path, 1);
}

static int s_have_gnuplot(void)
{
    return system("command -v gnuplot >/dev/null 2>&1") == 0;
}

static char *s_read(const char *name)
{
    char path[300];
    s_path(path, sizeof path, name);
    return (char *)fs_read_file(path, NULL);
}

static size_t s_lines(const char *s)
{
    size_t n = 0;
    for (; s && *s; s++)
        n += *s == '\n';
    return n;
}

/* lugre ARGS... to completion; its exit status. */
static int s_lugre(proc_result *r, ...)
{
    char *argv[32] = {LUGRE_PATH};
    int n = 1;
    va_list ap;
    va_start(ap, r);
    for (char *a; n < 31 && (a = va_arg(ap, char *));)
        argv[n++] = a;
    va_end(ap);
    assert_int_equal(proc_run(argv, r, 300), 0);
    return r->status;
}

static int s_is_png(const char *path)
{
    unsigned char m[8] = {0};
    FILE *f = fopen(path, "rb");
    if (!f)
        return 0;
    size_t n = fread(m, 1, sizeof m, f);
    fclose(f);
    return n == 8 && memcmp(m, "\x89PNG\r\n\x1a\n", 8) == 0;
}

/* ---- MCAP -------------------------------------------------------------------------------- */

static void mcap_draws_what_the_csv_draws(void **state)
{
    (void)state;
    char csv[300], mcap[300], png[300];
    s_path(csv, sizeof csv, "run.csv");
    s_path(mcap, sizeof mcap, "run.mcap");
    s_path(png, sizeof png, "run.png");
    proc_result r;
    assert_int_equal(s_lugre(&r, "simulate", "--preset", "paper-fig4", "--until", "20", "--csv",
                             csv, "--quiet", NULL),
                     0);
    proc_result_free(&r);
    assert_int_equal(s_lugre(&r, "simulate", "--preset", "paper-fig4", "--until", "20", "--csv",
                             mcap, "--quiet", NULL),
                     0);
    proc_result_free(&r);
    char *bytes = s_read("run.mcap"); /* simulate --csv FILE.mcap records MCAP */
    assert_non_null(bytes);
    assert_memory_equal(bytes, "\x89MCAP0\r\n", 8);
    free(bytes);
    s_fake_gnuplot();
    assert_int_equal(s_lugre(&r, "plot", csv, "--out", png, NULL), 0);
    assert_int_equal(r.out_len, 0);
    proc_result_free(&r);
    char *from_csv = s_read("data0");
    assert_non_null(from_csv);
    assert_int_equal(s_lines(from_csv), 2001); /* t = 0 and 2000 steps */
    assert_int_equal(s_lugre(&r, "plot", mcap, "--out", png, NULL), 0);
    assert_int_equal(r.out_len, 0);
    proc_result_free(&r);
    char *from_mcap = s_read("data0");
    assert_non_null(from_mcap);
    assert_string_equal(from_csv, from_mcap); /* the same numbers, row for row */
    char *script = s_read("script.gp");
    assert_null(strstr(script, "D1 = ")); /* one session, one line */
    free(script);
    free(from_csv);
    free(from_mcap);
    unsetenv("LUGRE_GNUPLOT");
    if (!s_have_gnuplot())
        return;
    unlink(png);
    assert_int_equal(s_lugre(&r, "plot", mcap, "--out", png, NULL), 0);
    proc_result_free(&r);
    assert_true(s_is_png(png));
}

/* An MCAP file of two sessions, written through the trace sink as the monitor does. */
static void s_two_sessions(const char *path)
{
    char err[256];
    trace_sink_opts o = {.flag = "--record", .live = 1};
    trace_sink *k = trace_sink_open(path, &o, err, sizeof err);
    assert_non_null(k);
    for (uint64_t i = 0; i < 30; i++) {
        lugre_sample a = {.seq = i, .t = 0.01 * (double)i, .x = 0.1, .v = 1, .F = 2, .vp = 2};
        lugre_sample b = a;
        b.v = -1;
        assert_int_equal(trace_sink_samples(k, 3, &a, 1), 0);
        if (i < 20)
            assert_int_equal(trace_sink_samples(k, 5, &b, 1), 0);
    }
    assert_int_equal(trace_sink_close(&k, 1, err, sizeof err), 0);
}

static void mcap_sessions_are_lines(void **state)
{
    (void)state;
    char mcap[300], png[300];
    s_path(mcap, sizeof mcap, "two.mcap");
    s_path(png, sizeof png, "two.png");
    s_two_sessions(mcap);
    s_fake_gnuplot();
    proc_result r;
    assert_int_equal(s_lugre(&r, "plot", mcap, "--panels", "v", "--out", png, NULL), 0);
    proc_result_free(&r);
    char *script = s_read("script.gp"), *d0 = s_read("data0"), *d1 = s_read("data1");
    assert_non_null(strstr(script, "title 'session 3'"));
    assert_non_null(strstr(script, "title 'session 5'"));
    assert_int_equal(s_lines(d0), 30);
    assert_int_equal(s_lines(d1), 20);
    assert_non_null(strstr(d1, " -1 ")); /* session 5's velocity */
    free(script);
    free(d0);
    free(d1);
    /* --session: that one only */
    assert_int_equal(s_lugre(&r, "plot", mcap, "--session", "5", "--out", png, NULL), 0);
    proc_result_free(&r);
    script = s_read("script.gp");
    assert_null(strstr(script, "D1 = "));
    free(script);
    d0 = s_read("data0");
    assert_int_equal(s_lines(d0), 20);
    free(d0);
    assert_int_equal(s_lugre(&r, "plot", mcap, "--session", "9", "--out", png, NULL), 1);
    assert_non_null(strstr(r.err, "no rows to draw"));
    proc_result_free(&r);
    unsetenv("LUGRE_GNUPLOT");
}

static void mcap_not_lugres_is_refused(void **state)
{
    (void)state;
    char mcap[300], png[300], err[256];
    s_path(mcap, sizeof mcap, "other.mcap");
    s_path(png, sizeof png, "other.png");
    mcap_writer *w = mcap_writer_new(mcap, "another tool", err, sizeof err);
    assert_non_null(w);
    uint16_t schema = 0, ch = 0;
    assert_int_equal(mcap_writer_schema(w, "foo.Pose", "jsonschema", "{}", 2, &schema), 0);
    assert_int_equal(mcap_writer_channel(w, schema, "/pose", "json", NULL, 0, &ch), 0);
    assert_int_equal(mcap_writer_message(w, ch, 0, 1, 1, "{\"x\":1}", 7), 0);
    assert_int_equal(mcap_writer_close(&w, err, sizeof err), 0);
    s_fake_gnuplot();
    proc_result r;
    assert_int_equal(s_lugre(&r, "plot", mcap, "--out", png, NULL), 1);
    assert_int_equal(s_lines(r.err), 1);
    assert_non_null(strstr(r.err, "not a recording of lugre's"));
    assert_null(strstr(r.err, "no column"));
    proc_result_free(&r);
    assert_int_equal(access(png, F_OK), -1);
    /* the magic, then a record longer than any of lugre's */
    s_write(mcap, "\x89MCAP0\r\n\x05\xff\xff\xff\xff\xff\xff\xff\x7f");
    assert_int_equal(s_lugre(&r, "plot", mcap, "--out", png, NULL), 1);
    assert_non_null(strstr(r.err, "not a recording of lugre's"));
    proc_result_free(&r);
    unsetenv("LUGRE_GNUPLOT");
}

/* ---- sweep ------------------------------------------------------------------------------- */

static void sweep_metrics_against_the_parameter(void **state)
{
    (void)state;
    char csv[300], png[300];
    s_path(csv, sizeof csv, "sweep.csv");
    s_path(png, sizeof png, "sweep.png");
    proc_result r;
    assert_int_equal(s_lugre(&r, "sweep", "--preset", "paper-fig4", "--vary", "vp=0.5:2:4",
                             "--until", "5", "--quiet", NULL),
                     0);
    s_write(csv, r.out);
    proc_result_free(&r);
    s_fake_gnuplot();
    assert_int_equal(s_lugre(&r, "plot", csv, "--out", png, NULL), 0);
    assert_int_equal(r.out_len, 0);
    proc_result_free(&r);
    char *script = s_read("script.gp"), *d0 = s_read("data0");
    assert_non_null(strstr(script, "set xlabel 'vp' noenhanced"));
    assert_non_null(strstr(script, "set ylabel 'peak_velocity [m/s]' noenhanced"));
    assert_null(strstr(script, "'period")); /* no point has a period: not drawn by default */
    assert_null(strstr(script, "D1 = "));
    assert_int_equal(s_lines(d0), 4);
    assert_int_equal(strncmp(d0, "0.5 ", 4), 0);
    assert_non_null(strstr(d0, "\n2 "));
    free(script);
    free(d0);
    /* usage: trace options, a metric that is not one, a parameter that was not swept */
    assert_int_equal(s_lugre(&r, "plot", csv, "--phase", "--out", png, NULL), 2);
    assert_non_null(strstr(r.err, "sweep CSV"));
    proc_result_free(&r);
    assert_int_equal(s_lugre(&r, "plot", csv, "--panels", "speed", "--out", png, NULL), 1);
    assert_non_null(strstr(r.err, "'speed' is not a metric"));
    proc_result_free(&r);
    assert_int_equal(s_lugre(&r, "plot", csv, "--x", "k", "--out", png, NULL), 1);
    assert_non_null(strstr(r.err, "not a swept parameter"));
    proc_result_free(&r);
    unsetenv("LUGRE_GNUPLOT");
    if (!s_have_gnuplot())
        return;
    unlink(png);
    assert_int_equal(s_lugre(&r, "plot", csv, "--out", png, NULL), 0);
    proc_result_free(&r);
    assert_true(s_is_png(png));
}

static void sweep_of_two_parameters(void **state)
{
    (void)state;
    char csv[300], png[300];
    s_path(csv, sizeof csv, "grid.csv");
    s_path(png, sizeof png, "grid.png");
    /* as a shard file has it: the identity line first; a failed point has no metrics */
    s_write(csv, "# lugre-sweep shard=0/1 points=6 grid=...\n"
                 "index,vp,sigma2,cycles,period,first_breakaway,stick_time,slip_time,"
                 "peak_velocity,mean_velocity,displacement_per_cycle,max_friction,"
                 "max_elongation,error\n"
                 "0,0.5,0.2,1,2,,,,1,0.5,,5,2,\n"
                 "1,0.5,0.5,1,3,,,,1.5,0.5,,5,2,\n"
                 "2,1,0.2,2,1,,,,2,1,,5,3,\n"
                 "3,1,0.5,,,,,,,,,,,\"step: failed, badly\"\n"
                 "4,2,0.2,4,0.5,,,,4,2,,5,4,\n"
                 "5,2,0.5,4,0.7,,,,4.5,2,,5,4,\n");
    s_fake_gnuplot();
    proc_result r;
    assert_int_equal(
        s_lugre(&r, "plot", csv, "--panels", "period,peak_velocity", "--out", png, NULL), 0);
    proc_result_free(&r);
    char *script = s_read("script.gp"), *d1 = s_read("data1");
    assert_non_null(strstr(script, "title 'sigma2=0.2' noenhanced"));
    assert_non_null(strstr(script, "title 'sigma2=0.5' noenhanced"));
    assert_string_equal(d1, "0.5 3 1.5\n1 NaN NaN\n2 0.7 4.5\n");
    free(script);
    free(d1);
    /* the other parameter on the x axis: one line per vp */
    assert_int_equal(s_lugre(&r, "plot", csv, "--x", "sigma2", "--out", png, NULL), 0);
    proc_result_free(&r);
    script = s_read("script.gp");
    assert_non_null(strstr(script, "title 'vp=2' noenhanced"));
    assert_non_null(strstr(script, "D2 = "));
    assert_null(strstr(script, "D3 = "));
    free(script);
    unsetenv("LUGRE_GNUPLOT");
}

static int s_setup(void **state)
{
    (void)state;
    return fs_temp_dir(s_dir, sizeof s_dir, "lugre-test-plot") ? 0 : -1;
}

static int s_teardown(void **state)
{
    (void)state;
    return fs_rm_rf(s_dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(mcap_draws_what_the_csv_draws),
        cmocka_unit_test(mcap_sessions_are_lines),
        cmocka_unit_test(mcap_not_lugres_is_refused),
        cmocka_unit_test(sweep_metrics_against_the_parameter),
        cmocka_unit_test(sweep_of_two_parameters),
    };
    return cmocka_run_group_tests(tests, s_setup, s_teardown);
}
