/* test_trace_sink.c: the trace sink (client/common/trace_sink.h) that every recording command
 * writes through:
 * - CSV through the sink is byte for byte trace_csv's header and rows (with the seq and
 *   session columns in front when asked), MCAP byte for byte trace_mcap's recording;
 * - a regular file is FILE.part until the close renames it (whole or absent), a live one is
 *   in place from the start, and a close that does not keep it leaves nothing;
 * - errors name the flag and the file: a folder that does not exist, a full device, MCAP to
 *   stdout. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "support/fs.h"
#include "trace_csv.h"
#include "trace_mcap.h"
#include "trace_sink.h"

static char s_dir[256];

static void s_path(char *buf, size_t len, const char *name)
{
    snprintf(buf, len, "%s/%s", s_dir, name);
}

static void s_samples(lugre_sample *s, size_t n)
{
    for (size_t i = 0; i < n; i++)
        s[i] = (lugre_sample){.seq = 7 + i,
                              .t = 0.01 * (double)i,
                              .x = 1e-3 * (double)i,
                              .v = 0.1,
                              .z = 1e-6,
                              .l = 0.02,
                              .F = 0.5,
                              .vp = 2,
                              .u = 0};
}

static void csv_is_trace_csv(void **state)
{
    (void)state;
    char path[300], err[256];
    s_path(path, sizeof path, "a.csv");
    lugre_sample s[5];
    s_samples(s, 5);
    trace_sink_opts o = {.flag = "--out", .units = 1, .seq_column = 1, .session_column = 1};
    trace_sink *k = trace_sink_open(path, &o, err, sizeof err);
    assert_non_null(k);
    assert_int_equal(trace_sink_format(k), TRACE_FORMAT_CSV);
    assert_int_equal(trace_sink_atomic(k), 1);
    assert_int_equal(trace_sink_samples(k, 4, s, 5), 0);
    assert_int_equal(trace_sink_rows(k), 5);
    assert_int_equal(access(path, F_OK), -1); /* not there until whole */
    assert_int_equal(trace_sink_close(&k, 1, err, sizeof err), 0);
    assert_null(k);
    char want[4096];
    FILE *w = fmemopen(want, sizeof want, "w");
    fputs("session,seq,", w);
    trace_csv_header(w, 1);
    for (int i = 0; i < 5; i++) {
        fprintf(w, "4,%llu,", (unsigned long long)s[i].seq);
        trace_csv_row(w, &s[i]);
    }
    fclose(w);
    char *got = (char *)fs_read_file(path, NULL);
    assert_non_null(got);
    assert_string_equal(got, want);
    free(got);
    char part[310];
    snprintf(part, sizeof part, "%s.part", path);
    assert_int_equal(access(part, F_OK), -1);
}

static void mcap_is_trace_mcap(void **state)
{
    (void)state;
    char a[300], b[300], err[256];
    s_path(a, sizeof a, "sink.mcap");
    s_path(b, sizeof b, "direct.mcap");
    lugre_sample s[40];
    s_samples(s, 40);
    trace_sink_opts o = {.flag = "--record"};
    trace_sink *k = trace_sink_open(a, &o, err, sizeof err);
    assert_non_null(k);
    assert_int_equal(trace_sink_format(k), TRACE_FORMAT_MCAP);
    assert_int_equal(trace_sink_samples(k, 2, s, 40), 0);
    assert_int_equal(trace_sink_samples(k, 3, s, 10), 0);
    assert_int_equal(trace_sink_close(&k, 1, err, sizeof err), 0);
    trace_mcap *m = trace_mcap_new(b, err, sizeof err);
    assert_non_null(m);
    assert_int_equal(trace_mcap_samples(m, 2, s, 40), 0);
    assert_int_equal(trace_mcap_samples(m, 3, s, 10), 0);
    assert_int_equal(trace_mcap_close(&m, err, sizeof err), 0);
    size_t na = 0, nb = 0;
    uint8_t *x = fs_read_file(a, &na), *y = fs_read_file(b, &nb);
    assert_non_null(x);
    assert_non_null(y);
    assert_int_equal(na, nb);
    assert_memory_equal(x, y, na);
    free(x);
    free(y);
    /* the format named by the caller, whatever the name */
    assert_int_equal(trace_sink_format_of("x.csv", TRACE_FORMAT_MCAP), TRACE_FORMAT_MCAP);
    assert_int_equal(trace_sink_format_of("x.mcap", TRACE_FORMAT_AUTO), TRACE_FORMAT_MCAP);
    assert_int_equal(trace_sink_format_of(".mcap", TRACE_FORMAT_AUTO), TRACE_FORMAT_CSV);
}

static void live_in_place_and_discarded(void **state)
{
    (void)state;
    char path[300], err[256];
    s_path(path, sizeof path, "live.csv");
    lugre_sample s[2];
    s_samples(s, 2);
    trace_sink_opts o = {.flag = "--record", .live = 1};
    trace_sink *k = trace_sink_open(path, &o, err, sizeof err);
    assert_non_null(k);
    assert_int_equal(trace_sink_atomic(k), 0);
    assert_int_equal(trace_sink_samples(k, 1, s, 2), 0);
    trace_sink_flush(k);
    char *got = (char *)fs_read_file(path, NULL); /* followed while it grows */
    assert_non_null(got);
    assert_int_equal(strncmp(got, "t,x,v,z,l,F,vp,u\n0,", 19), 0);
    free(got);
    assert_int_equal(trace_sink_close(&k, 1, err, sizeof err), 0);
    /* not kept: a failed run leaves no file */
    s_path(path, sizeof path, "failed.mcap");
    trace_sink_opts f = {.flag = "--csv"};
    k = trace_sink_open(path, &f, err, sizeof err);
    assert_non_null(k);
    assert_int_equal(trace_sink_samples(k, 1, s, 2), 0);
    assert_int_equal(trace_sink_close(&k, 0, err, sizeof err), 0);
    assert_int_equal(access(path, F_OK), -1);
    char part[310];
    snprintf(part, sizeof part, "%s.part", path);
    assert_int_equal(access(part, F_OK), -1);
}

static void errors_name_the_flag_and_file(void **state)
{
    (void)state;
    char err[256];
    trace_sink_opts o = {.flag = "--csv"};
    assert_null(trace_sink_open("/nonexistent-dir/x.csv", &o, err, sizeof err));
    assert_string_equal(err, "--csv /nonexistent-dir/x.csv: No such file or directory");
    assert_null(trace_sink_open("/nonexistent-dir/x.mcap", &o, err, sizeof err));
    assert_string_equal(err, "--csv /nonexistent-dir/x.mcap: No such file or directory");
    trace_sink_opts m = {.flag = "--out", .format = TRACE_FORMAT_MCAP};
    assert_null(trace_sink_open("-", &m, err, sizeof err));
    assert_non_null(strstr(err, "--out -: MCAP is written to a file"));
    if (access("/dev/full", W_OK) != 0)
        return;
    lugre_sample s[64];
    s_samples(s, 64);
    for (int fmt = TRACE_FORMAT_CSV; fmt <= TRACE_FORMAT_MCAP; fmt++) {
        trace_sink_opts d = {.flag = "--out", .format = (trace_format)fmt};
        trace_sink *k = trace_sink_open("/dev/full", &d, err, sizeof err);
        if (!k) { /* MCAP writes its header at once */
            assert_non_null(strstr(err, "--out /dev/full: "));
            continue;
        }
        assert_int_equal(trace_sink_atomic(k), 0); /* not a regular file: in place */
        for (int i = 0; i < 2000; i++)
            trace_sink_samples(k, 1, s, 64);
        assert_int_equal(trace_sink_close(&k, 1, err, sizeof err), -1);
        assert_non_null(strstr(err, "--out /dev/full: writing failed"));
    }
}

static int s_setup(void **state)
{
    (void)state;
    return fs_temp_dir(s_dir, sizeof s_dir, "lugre-test-sink") ? 0 : -1;
}

static int s_teardown(void **state)
{
    (void)state;
    return fs_rm_rf(s_dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(csv_is_trace_csv),
        cmocka_unit_test(mcap_is_trace_mcap),
        cmocka_unit_test(live_in_place_and_discarded),
        cmocka_unit_test(errors_name_the_flag_and_file),
    };
    return cmocka_run_group_tests(tests, s_setup, s_teardown);
}
