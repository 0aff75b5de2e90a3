/* test_sweep_shards.c: `lugre sweep` (argv[1]) spread the way engines spread it: the shard
 * taken from each engine's variables gives the same bytes as --shard; --out-dir files that a
 * retry rewrites identically; sweep-gather (and sweep --gather) joining them into the
 * unsharded sweep's CSV; missing shards named; shards of another grid refused; conflicting
 * variables a usage error of one line. */
#include <dirent.h>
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
#include "support/proc.h"

static const char *s_lugre;
static char s_dir[256]; /* this test's scratch folder */

#define GRID "--preset", "paper-fig4", "--vary", "sigma2=0:1:3", "--vary", "k=1:4:3", "--until", "6"

#define RUN(r, ...)                                                                                \
    do {                                                                                           \
        char *argv_[] = {(char *)s_lugre, __VA_ARGS__, NULL};                                      \
        assert_int_equal(proc_run(argv_, (r), 120), 0);                                            \
    } while (0)

static const char *const s_vars[] = {"LUGRE_SHARD",
                                     "LUGRE_SHARD_COUNT",
                                     "JOB_COMPLETION_INDEX",
                                     "SLURM_ARRAY_TASK_ID",
                                     "SLURM_ARRAY_TASK_MIN",
                                     "SLURM_ARRAY_TASK_STEP",
                                     "SLURM_ARRAY_TASK_COUNT",
                                     "AWS_BATCH_JOB_ARRAY_INDEX",
                                     "AWS_BATCH_JOB_ARRAY_SIZE"};

static void s_clear_env(void)
{
    for (size_t i = 0; i < sizeof s_vars / sizeof s_vars[0]; i++)
        unsetenv(s_vars[i]);
}

/* Sets NULL-terminated name, value pairs (after clearing the shard variables). */
static void s_env(const char *name, ...)
{
    s_clear_env();
    va_list ap;
    va_start(ap, name);
    for (const char *n = name; n; n = va_arg(ap, const char *))
        setenv(n, va_arg(ap, const char *), 1);
    va_end(ap);
}

static void s_sub(char *buf, size_t len, const char *name)
{
    snprintf(buf, len, "%s/%s", s_dir, name);
}

/* The unsharded sweep's stdout, and shard 1/3's. */
static proc_result s_whole, s_shard1;

static int s_setup(void **state)
{
    (void)state;
    s_clear_env();
    RUN(&s_whole, "sweep", GRID, "--quiet");
    assert_int_equal(s_whole.status, 0);
    RUN(&s_shard1, "sweep", GRID, "--quiet", "--shard", "1/3");
    assert_int_equal(s_shard1.status, 0);
    return 0;
}

static int s_teardown(void **state)
{
    (void)state;
    proc_result_free(&s_whole);
    proc_result_free(&s_shard1);
    return 0;
}

/* Shard 1 of 3 from each engine's variables: the same stdout as --shard 1/3, byte for byte,
 * and stderr says where the shard came from (even with --quiet). */
static void test_engine_variables_same_bytes(void **state)
{
    (void)state;
    struct {
        const char *say;
        const char *v[10];
    } rows[] = {
        {"LUGRE_SHARD=1/3", {"LUGRE_SHARD", "1/3", NULL}},
        {"JOB_COMPLETION_INDEX=1", {"JOB_COMPLETION_INDEX", "1", "LUGRE_SHARD_COUNT", "3", NULL}},
        {"SLURM_ARRAY_TASK_ID=2",
         {"SLURM_ARRAY_TASK_ID", "2", "SLURM_ARRAY_TASK_MIN", "1", "SLURM_ARRAY_TASK_STEP", "1",
          "SLURM_ARRAY_TASK_COUNT", "3", NULL}},
        {"SLURM_ARRAY_TASK_ID=1, LUGRE_SHARD_COUNT=3",
         {"SLURM_ARRAY_TASK_ID", "1", "SLURM_ARRAY_TASK_MIN", "1", "SLURM_ARRAY_TASK_COUNT", "1",
          "LUGRE_SHARD_COUNT", "3", NULL}},
        {"AWS_BATCH_JOB_ARRAY_INDEX=1",
         {"AWS_BATCH_JOB_ARRAY_INDEX", "1", "AWS_BATCH_JOB_ARRAY_SIZE", "3", NULL}},
    };
    for (size_t k = 0; k < sizeof rows / sizeof rows[0]; k++) {
        s_clear_env();
        for (size_t j = 0; rows[k].v[j]; j += 2)
            setenv(rows[k].v[j], rows[k].v[j + 1], 1);
        proc_result r;
        RUN(&r, "sweep", GRID, "--quiet");
        assert_int_equal(r.status, 0);
        assert_int_equal(r.out_len, s_shard1.out_len);
        assert_memory_equal(r.out, s_shard1.out, r.out_len);
        if (!strstr(r.err, "shard 1/3, from ") || !strstr(r.err, rows[k].say))
            fail_msg("stderr for %s: %s", rows[k].say, r.err);
        proc_result_free(&r);
    }
    /* --shard wins */
    s_env("LUGRE_SHARD", "0/3", NULL);
    proc_result r;
    RUN(&r, "sweep", GRID, "--quiet", "--shard", "1/3");
    assert_int_equal(r.status, 0);
    assert_int_equal(r.out_len, s_shard1.out_len);
    assert_memory_equal(r.out, s_shard1.out, r.out_len);
    proc_result_free(&r);
    s_clear_env();
}

/* Conflicting or out-of-range variables: exit 2, one line naming them, no output. */
static void test_conflicts_are_usage_errors(void **state)
{
    (void)state;
    struct {
        const char *v[6];
        const char *say[3];
    } rows[] = {
        {{"LUGRE_SHARD", "1/3", "LUGRE_SHARD_COUNT", "4", NULL},
         {"LUGRE_SHARD=1/3", "LUGRE_SHARD_COUNT=4"}},
        {{"JOB_COMPLETION_INDEX", "3", "LUGRE_SHARD_COUNT", "3", NULL},
         {"JOB_COMPLETION_INDEX=3", "out of range"}},
        {{"JOB_COMPLETION_INDEX", "0", NULL}, {"JOB_COMPLETION_INDEX=0", "LUGRE_SHARD_COUNT"}},
        {{"SLURM_ARRAY_TASK_ID", "5", "SLURM_ARRAY_TASK_COUNT", "3", NULL},
         {"SLURM_ARRAY_TASK_ID=5", "SLURM_ARRAY_TASK_COUNT=3"}},
        {{"LUGRE_SHARD_COUNT", "3", NULL}, {"LUGRE_SHARD_COUNT=3", "no shard index"}},
    };
    for (size_t k = 0; k < sizeof rows / sizeof rows[0]; k++) {
        s_clear_env();
        for (size_t j = 0; rows[k].v[j]; j += 2)
            setenv(rows[k].v[j], rows[k].v[j + 1], 1);
        proc_result r;
        RUN(&r, "sweep", GRID);
        assert_int_equal(r.status, 2);
        assert_int_equal(r.out_len, 0);
        char *nl = strchr(r.err, '\n');
        assert_non_null(nl);
        assert_string_equal(nl + 1, "");
        for (size_t j = 0; rows[k].say[j]; j++)
            if (!strstr(r.err, rows[k].say[j]))
                fail_msg("'%s' does not say '%s'", r.err, rows[k].say[j]);
        proc_result_free(&r);
    }
    s_clear_env();
}

/* Three shards into a folder, from Kubernetes' variables; a retried shard rewrites the same
 * bytes; the gather is the unsharded sweep byte for byte; then one missing, one of another
 * grid. */
static void test_out_dir_and_gather(void **state)
{
    (void)state;
    char dir[320], f1[400], gout[400];
    s_sub(dir, sizeof dir, "results/sub");
    s_sub(gout, sizeof gout, "gathered.csv");
    snprintf(f1, sizeof f1, "%s/shard-0001-of-0003.csv", dir);
    proc_result r;
    for (int i = 0; i < 3; i++) {
        char idx[8];
        snprintf(idx, sizeof idx, "%d", i);
        s_env("JOB_COMPLETION_INDEX", idx, "LUGRE_SHARD_COUNT", "3", NULL);
        RUN(&r, "sweep", GRID, "--out-dir", dir);
        assert_int_equal(r.status, 0);
        assert_int_equal(r.out_len, 0);
        assert_non_null(strstr(r.err, "wrote "));
        proc_result_free(&r);
    }
    s_clear_env();
    size_t n1;
    char *first = (char *)fs_read_file(f1, &n1);
    assert_non_null(first);
    /* the identity line, then exactly --shard 1/3's CSV */
    assert_int_equal(strncmp(first, "# lugre-sweep shard=1/3 points=9 grid=lugre ", 44), 0);
    char *csv = strchr(first, '\n') + 1;
    assert_int_equal(n1 - (size_t)(csv - first), s_shard1.out_len);
    assert_memory_equal(csv, s_shard1.out, s_shard1.out_len);
    /* a retry (here through --shard) rewrites the same bytes: over a spoilt file, so that a
     * retry that kept the old file could not pass */
    FILE *spoil = fopen(f1, "w");
    assert_non_null(spoil);
    fputs("spoilt\n", spoil);
    assert_int_equal(fclose(spoil), 0);
    RUN(&r, "sweep", GRID, "--quiet", "--shard", "1/3", "--out-dir", dir);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    size_t n2;
    char *again = (char *)fs_read_file(f1, &n2);
    assert_int_equal(n2, n1);
    assert_memory_equal(again, first, n1);
    free(again);
    free(first);

    /* a leftover temporary file of a killed shard is not a shard */
    char tmp[400];
    snprintf(tmp, sizeof tmp, "%s/.shard-0002-of-0003.csv.abcdef", dir);
    FILE *t = fopen(tmp, "w");
    assert_non_null(t);
    fputs("partial", t);
    fclose(t);

    RUN(&r, "sweep-gather", dir);
    assert_int_equal(r.status, 0);
    assert_int_equal(r.out_len, s_whole.out_len);
    assert_memory_equal(r.out, s_whole.out, r.out_len);
    assert_non_null(strstr(r.err, "3 shards, 9 rows"));
    proc_result_free(&r);
    RUN(&r, "sweep", "--gather", dir, "--out", gout, "--quiet");
    assert_int_equal(r.status, 0);
    assert_int_equal(r.out_len, 0);
    proc_result_free(&r);
    size_t gn;
    char *g = (char *)fs_read_file(gout, &gn);
    assert_non_null(g);
    assert_int_equal(gn, s_whole.out_len);
    assert_memory_equal(g, s_whole.out, gn);
    free(g);

    /* missing: exit 1 naming them */
    char f0[400], f2[400], keep[400];
    snprintf(f0, sizeof f0, "%s/shard-0000-of-0003.csv", dir);
    snprintf(f2, sizeof f2, "%s/shard-0002-of-0003.csv", dir);
    s_sub(keep, sizeof keep, "keep.csv");
    assert_int_equal(rename(f0, keep), 0);
    assert_int_equal(unlink(f2), 0);
    RUN(&r, "sweep-gather", dir);
    assert_int_equal(r.status, 1);
    assert_int_equal(r.out_len, 0);
    assert_non_null(strstr(r.err, "2 of 3 shards missing: 0 (shard-0000-of-0003.csv), 2 "
                                  "(shard-0002-of-0003.csv)"));
    proc_result_free(&r);
    assert_int_equal(rename(keep, f0), 0);

    /* shard 2 of another grid (another --until): refused, naming the file */
    RUN(&r, "sweep", "--preset", "paper-fig4", "--vary", "sigma2=0:1:3", "--vary", "k=1:4:3",
        "--until", "7", "--quiet", "--shard", "2/3", "--out-dir", dir);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    RUN(&r, "sweep-gather", dir);
    assert_int_equal(r.status, 1);
    assert_non_null(strstr(r.err, "shard-0002-of-0003.csv: another grid"));
    proc_result_free(&r);

    /* a shard file of another count in the same folder */
    RUN(&r, "sweep", GRID, "--quiet", "--shard", "0/2", "--out-dir", dir);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    RUN(&r, "sweep-gather", dir);
    assert_int_equal(r.status, 1);
    assert_non_null(strstr(r.err, "two sweeps"));
    proc_result_free(&r);

    /* an empty folder, a missing one */
    char empty[400];
    s_sub(empty, sizeof empty, "empty");
    assert_int_equal(mkdir(empty, 0700), 0);
    RUN(&r, "sweep-gather", empty);
    assert_int_equal(r.status, 1);
    assert_non_null(strstr(r.err, "no shard files"));
    proc_result_free(&r);
    s_sub(empty, sizeof empty, "nowhere");
    RUN(&r, "sweep-gather", empty);
    assert_int_equal(r.status, 1);
    proc_result_free(&r);
}

/* Usage: --out-dir with --json, sweep-gather without its folder, --gather without a value. */
static void test_usage(void **state)
{
    (void)state;
    proc_result r;
    RUN(&r, "sweep", GRID, "--json", "--out-dir", s_dir);
    assert_int_equal(r.status, 2);
    proc_result_free(&r);
    RUN(&r, "sweep-gather");
    assert_int_equal(r.status, 2);
    proc_result_free(&r);
    RUN(&r, "sweep", "--gather");
    assert_int_equal(r.status, 2);
    proc_result_free(&r);
    RUN(&r, "sweep-gather", "--help");
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "usage: lugre sweep-gather"));
    proc_result_free(&r);
    RUN(&r, "sweep", "--help");
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "--out-dir D"));
    assert_non_null(strstr(r.out, "--gather D"));
    proc_result_free(&r);
    RUN(&r, "--help");
    assert_non_null(strstr(r.out, "  sweep-gather "));
    proc_result_free(&r);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_sweep_shards PATH-TO-lugre\n");
        return 2;
    }
    s_lugre = argv[1];
    snprintf(s_dir, sizeof s_dir, "%s/lugre-test-shards-%ld",
             getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp", (long)getpid());
    fs_rm_rf(s_dir);
    if (mkdir(s_dir, 0700) != 0) {
        perror(s_dir);
        return 1;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_engine_variables_same_bytes),
        cmocka_unit_test(test_conflicts_are_usage_errors),
        cmocka_unit_test(test_out_dir_and_gather),
        cmocka_unit_test(test_usage),
    };
    int rc = cmocka_run_group_tests(tests, s_setup, s_teardown);
    fs_rm_rf(s_dir);
    return rc;
}
