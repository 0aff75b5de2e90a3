/* test_shard_env.c: the shard contract of `lugre sweep` (client/cli/commands/shard_env.c) row
 * by row, with the variables given through the callback: --shard, LUGRE_SHARD,
 * JOB_COMPLETION_INDEX + LUGRE_SHARD_COUNT, SLURM_ARRAY_TASK_ID (normalised, or with
 * LUGRE_SHARD_COUNT), AWS_BATCH_JOB_ARRAY_INDEX + _SIZE, nothing; the order between them; and
 * every conflict and out-of-range value as an error naming the variables. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "shard_env.h"

/* A fake environment: NULL-terminated name, value pairs. */
static const char *s_env(void *arg, const char *name)
{
    const char *const *kv = arg;
    for (; kv && kv[0]; kv += 2)
        if (strcmp(kv[0], name) == 0)
            return kv[1];
    return NULL;
}

/* Resolves with `flag` and the pairs after it; checks the shard and that the source names
 * `source_has`. */
static void s_ok(const char *flag, uint64_t i, uint64_t n, int from_env, const char *source_has,
                 const char *const *kv)
{
    shard_choice c;
    char err[512] = "";
    int rc = shard_resolve(flag, s_env, (void *)kv, &c, err, sizeof err);
    if (rc != 0)
        fail_msg("expected shard %llu/%llu, got the error: %s", (unsigned long long)i,
                 (unsigned long long)n, err);
    assert_int_equal(c.index, i);
    assert_int_equal(c.count, n);
    assert_int_equal(c.from_env, from_env);
    if (!strstr(c.source, source_has))
        fail_msg("source '%s' does not say '%s'", c.source, source_has);
}

/* Expects an error whose one line names each of the NULL-terminated words. */
static void s_bad(const char *flag, const char *const *kv, ...)
{
    shard_choice c;
    char err[512] = "";
    int rc = shard_resolve(flag, s_env, (void *)kv, &c, err, sizeof err);
    if (rc == 0)
        fail_msg("expected an error, got shard %llu/%llu from %s", (unsigned long long)c.index,
                 (unsigned long long)c.count, c.source);
    assert_int_equal(rc, -1);
    assert_null(strchr(err, '\n'));
    va_list ap;
    va_start(ap, kv);
    for (const char *w; (w = va_arg(ap, const char *)) != NULL;)
        if (!strstr(err, w))
            fail_msg("error '%s' does not name '%s'", err, w);
    va_end(ap);
}

#define ENV(...) ((const char *const[]){__VA_ARGS__, NULL})

/* row: nothing set -> 0/1, the whole sweep */
static void test_nothing_is_whole_sweep(void **state)
{
    (void)state;
    s_ok(NULL, 0, 1, 0, "whole sweep", NULL);
    s_ok(NULL, 0, 1, 0, "whole sweep", ENV("HOME", "/root"));
    /* empty variables count as unset */
    s_ok(NULL, 0, 1, 0, "whole sweep",
         ENV("LUGRE_SHARD", "", "JOB_COMPLETION_INDEX", "", "SLURM_ARRAY_TASK_ID", "",
             "AWS_BATCH_JOB_ARRAY_INDEX", "", "LUGRE_SHARD_COUNT", ""));
}

/* row: --shard I/N wins over every variable */
static void test_flag(void **state)
{
    (void)state;
    s_ok("1/4", 1, 4, 0, "--shard 1/4", NULL);
    s_ok("0/1", 0, 1, 0, "--shard 0/1", NULL);
    s_ok("2/3", 2, 3, 0, "ignoring LUGRE_SHARD, SLURM_ARRAY_TASK_ID",
         ENV("LUGRE_SHARD", "0/5", "SLURM_ARRAY_TASK_ID", "1", "SLURM_ARRAY_TASK_COUNT", "2",
             "LUGRE_SHARD_COUNT", "9"));
    /* even a bad variable does not matter then */
    s_ok("0/2", 0, 2, 0, "--shard", ENV("LUGRE_SHARD_COUNT", "x", "JOB_COMPLETION_INDEX", "y"));
    static const char *const bad[] = {"4/4",  "1/0",  "x/2",       "1", "-1/4", "1/4/",
                                      "1/+4", " 1/4", "1/1000001", "",  "/4",   "1/"};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++)
        s_bad(bad[k], NULL, "--shard", NULL);
    s_ok("999999/1000000", 999999, 1000000, 0, "--shard", NULL);
}

/* row: LUGRE_SHARD=I/N */
static void test_lugre_shard(void **state)
{
    (void)state;
    s_ok(NULL, 2, 5, 1, "LUGRE_SHARD=2/5", ENV("LUGRE_SHARD", "2/5"));
    s_ok(NULL, 2, 5, 1, "LUGRE_SHARD=2/5", ENV("LUGRE_SHARD", "2/5", "LUGRE_SHARD_COUNT", "5"));
    /* before the engines' variables */
    s_ok(NULL, 1, 2, 1, "ignoring JOB_COMPLETION_INDEX, SLURM_ARRAY_TASK_ID, AWS_BATCH_JOB",
         ENV("LUGRE_SHARD", "1/2", "JOB_COMPLETION_INDEX", "0", "SLURM_ARRAY_TASK_ID", "3",
             "AWS_BATCH_JOB_ARRAY_INDEX", "4"));
    s_bad(NULL, ENV("LUGRE_SHARD", "5/5"), "LUGRE_SHARD", NULL);
    s_bad(NULL, ENV("LUGRE_SHARD", "abc"), "LUGRE_SHARD", NULL);
    s_bad(NULL, ENV("LUGRE_SHARD", "1/4", "LUGRE_SHARD_COUNT", "8"), "LUGRE_SHARD=1/4",
          "LUGRE_SHARD_COUNT=8", "conflicts", NULL);
}

/* row: JOB_COMPLETION_INDEX with LUGRE_SHARD_COUNT (Kubernetes Indexed Job) */
static void test_kubernetes(void **state)
{
    (void)state;
    s_ok(NULL, 3, 4, 1, "JOB_COMPLETION_INDEX=3, LUGRE_SHARD_COUNT=4",
         ENV("JOB_COMPLETION_INDEX", "3", "LUGRE_SHARD_COUNT", "4"));
    s_ok(NULL, 0, 4, 1, "ignoring SLURM_ARRAY_TASK_ID, AWS_BATCH_JOB_ARRAY_INDEX",
         ENV("JOB_COMPLETION_INDEX", "0", "LUGRE_SHARD_COUNT", "4", "SLURM_ARRAY_TASK_ID", "2",
             "SLURM_ARRAY_TASK_COUNT", "4", "AWS_BATCH_JOB_ARRAY_INDEX", "1"));
    s_bad(NULL, ENV("JOB_COMPLETION_INDEX", "3"), "JOB_COMPLETION_INDEX=3", "LUGRE_SHARD_COUNT",
          NULL);
    s_bad(NULL, ENV("JOB_COMPLETION_INDEX", "4", "LUGRE_SHARD_COUNT", "4"),
          "JOB_COMPLETION_INDEX=4", "out of range", "LUGRE_SHARD_COUNT=4", NULL);
    s_bad(NULL, ENV("JOB_COMPLETION_INDEX", "one", "LUGRE_SHARD_COUNT", "4"),
          "JOB_COMPLETION_INDEX", NULL);
}

/* row: SLURM_ARRAY_TASK_ID, normalised (ID - MIN) / STEP of SLURM_ARRAY_TASK_COUNT */
static void test_slurm_normalised(void **state)
{
    (void)state;
    s_ok(NULL, 2, 4, 1, "SLURM_ARRAY_TASK_COUNT=4",
         ENV("SLURM_ARRAY_TASK_ID", "2", "SLURM_ARRAY_TASK_MIN", "0", "SLURM_ARRAY_TASK_STEP", "1",
             "SLURM_ARRAY_TASK_COUNT", "4"));
    /* --array=1-4 */
    s_ok(NULL, 0, 4, 1, "SLURM_ARRAY_TASK_ID=1",
         ENV("SLURM_ARRAY_TASK_ID", "1", "SLURM_ARRAY_TASK_MIN", "1", "SLURM_ARRAY_TASK_STEP", "1",
             "SLURM_ARRAY_TASK_COUNT", "4"));
    /* --array=1-7:2 -> 1, 3, 5, 7 */
    s_ok(NULL, 3, 4, 1, "SLURM_ARRAY_TASK_STEP=2",
         ENV("SLURM_ARRAY_TASK_ID", "7", "SLURM_ARRAY_TASK_MIN", "1", "SLURM_ARRAY_TASK_STEP", "2",
             "SLURM_ARRAY_TASK_COUNT", "4", "AWS_BATCH_JOB_ARRAY_INDEX", "0"));
    /* MIN and STEP missing: 0 and 1 */
    s_ok(NULL, 1, 3, 1, "SLURM_ARRAY_TASK_ID=1",
         ENV("SLURM_ARRAY_TASK_ID", "1", "SLURM_ARRAY_TASK_COUNT", "3"));
    s_bad(NULL,
          ENV("SLURM_ARRAY_TASK_ID", "4", "SLURM_ARRAY_TASK_MIN", "1", "SLURM_ARRAY_TASK_STEP", "2",
              "SLURM_ARRAY_TASK_COUNT", "4"),
          "SLURM_ARRAY_TASK_ID=4", "SLURM_ARRAY_TASK_MIN=1", "SLURM_ARRAY_TASK_STEP=2", NULL);
    s_bad(
        NULL,
        ENV("SLURM_ARRAY_TASK_ID", "0", "SLURM_ARRAY_TASK_MIN", "1", "SLURM_ARRAY_TASK_COUNT", "4"),
        "SLURM_ARRAY_TASK_ID=0", "SLURM_ARRAY_TASK_MIN=1", NULL);
    s_bad(NULL,
          ENV("SLURM_ARRAY_TASK_ID", "9", "SLURM_ARRAY_TASK_MIN", "1", "SLURM_ARRAY_TASK_STEP", "2",
              "SLURM_ARRAY_TASK_COUNT", "4"),
          "SLURM_ARRAY_TASK_ID=9", "out of range", "SLURM_ARRAY_TASK_COUNT=4", NULL);
    s_bad(NULL,
          ENV("SLURM_ARRAY_TASK_ID", "2", "SLURM_ARRAY_TASK_STEP", "0", "SLURM_ARRAY_TASK_COUNT",
              "4"),
          "SLURM_ARRAY_TASK_STEP=0", NULL);
    s_bad(NULL, ENV("SLURM_ARRAY_TASK_ID", "2"), "SLURM_ARRAY_TASK_ID=2", "SLURM_ARRAY_TASK_COUNT",
          "LUGRE_SHARD_COUNT", NULL);
    s_bad(NULL, ENV("SLURM_ARRAY_TASK_ID", "2", "SLURM_ARRAY_TASK_COUNT", "0"),
          "SLURM_ARRAY_TASK_COUNT=0", NULL);
    s_bad(
        NULL,
        ENV("SLURM_ARRAY_TASK_ID", "2", "SLURM_ARRAY_TASK_MIN", "x", "SLURM_ARRAY_TASK_COUNT", "4"),
        "SLURM_ARRAY_TASK_MIN", NULL);
}

/* row: SLURM_ARRAY_TASK_ID with LUGRE_SHARD_COUNT: the id is the shard index (resubmissions) */
static void test_slurm_with_count(void **state)
{
    (void)state;
    /* the whole array --array=0-3, LUGRE_SHARD_COUNT=4 as well */
    s_ok(NULL, 3, 4, 1, "SLURM_ARRAY_TASK_ID=3, LUGRE_SHARD_COUNT=4",
         ENV("SLURM_ARRAY_TASK_ID", "3", "SLURM_ARRAY_TASK_MIN", "0", "SLURM_ARRAY_TASK_STEP", "1",
             "SLURM_ARRAY_TASK_COUNT", "4", "LUGRE_SHARD_COUNT", "4"));
    /* only index 2 resubmitted (--array=2): MIN 2, COUNT 1 */
    s_ok(NULL, 2, 4, 1, "LUGRE_SHARD_COUNT=4",
         ENV("SLURM_ARRAY_TASK_ID", "2", "SLURM_ARRAY_TASK_MIN", "2", "SLURM_ARRAY_TASK_MAX", "2",
             "SLURM_ARRAY_TASK_STEP", "1", "SLURM_ARRAY_TASK_COUNT", "1", "LUGRE_SHARD_COUNT",
             "4"));
    /* indexes 1 and 3 resubmitted (--array=1,3) */
    s_ok(NULL, 3, 4, 1, "LUGRE_SHARD_COUNT=4",
         ENV("SLURM_ARRAY_TASK_ID", "3", "SLURM_ARRAY_TASK_MIN", "1", "SLURM_ARRAY_TASK_COUNT", "2",
             "LUGRE_SHARD_COUNT", "4"));
    /* a whole array numbered 1-4 cannot be taken as shard indexes */
    s_bad(NULL,
          ENV("SLURM_ARRAY_TASK_ID", "2", "SLURM_ARRAY_TASK_MIN", "1", "SLURM_ARRAY_TASK_STEP", "1",
              "SLURM_ARRAY_TASK_COUNT", "4", "LUGRE_SHARD_COUNT", "4"),
          "SLURM_ARRAY_TASK_MIN=1", "LUGRE_SHARD_COUNT=4", "conflict", NULL);
    s_bad(NULL,
          ENV("SLURM_ARRAY_TASK_ID", "4", "SLURM_ARRAY_TASK_COUNT", "1", "LUGRE_SHARD_COUNT", "4"),
          "SLURM_ARRAY_TASK_ID=4", "out of range", "LUGRE_SHARD_COUNT=4", NULL);
}

/* row: AWS_BATCH_JOB_ARRAY_INDEX with AWS_BATCH_JOB_ARRAY_SIZE */
static void test_aws_batch(void **state)
{
    (void)state;
    s_ok(NULL, 3, 5, 1, "AWS_BATCH_JOB_ARRAY_INDEX=3, AWS_BATCH_JOB_ARRAY_SIZE=5",
         ENV("AWS_BATCH_JOB_ARRAY_INDEX", "3", "AWS_BATCH_JOB_ARRAY_SIZE", "5"));
    s_ok(NULL, 1, 3, 1, "AWS_BATCH_JOB_ARRAY_INDEX=1, LUGRE_SHARD_COUNT=3",
         ENV("AWS_BATCH_JOB_ARRAY_INDEX", "1", "LUGRE_SHARD_COUNT", "3"));
    s_ok(NULL, 4, 5, 1, "AWS_BATCH_JOB_ARRAY_SIZE=5",
         ENV("AWS_BATCH_JOB_ARRAY_INDEX", "4", "AWS_BATCH_JOB_ARRAY_SIZE", "5", "LUGRE_SHARD_COUNT",
             "5"));
    s_bad(NULL, ENV("AWS_BATCH_JOB_ARRAY_INDEX", "5", "AWS_BATCH_JOB_ARRAY_SIZE", "5"),
          "AWS_BATCH_JOB_ARRAY_INDEX=5", "out of range", "AWS_BATCH_JOB_ARRAY_SIZE=5", NULL);
    s_bad(NULL, ENV("AWS_BATCH_JOB_ARRAY_INDEX", "1"), "AWS_BATCH_JOB_ARRAY_INDEX=1",
          "AWS_BATCH_JOB_ARRAY_SIZE", NULL);
    s_bad(NULL,
          ENV("AWS_BATCH_JOB_ARRAY_INDEX", "1", "AWS_BATCH_JOB_ARRAY_SIZE", "5",
              "LUGRE_SHARD_COUNT", "4"),
          "AWS_BATCH_JOB_ARRAY_SIZE=5", "LUGRE_SHARD_COUNT=4", "conflicts", NULL);
    s_bad(NULL, ENV("AWS_BATCH_JOB_ARRAY_INDEX", "1", "AWS_BATCH_JOB_ARRAY_SIZE", "2000000"),
          "AWS_BATCH_JOB_ARRAY_SIZE=2000000", "out of range", NULL);
}

/* LUGRE_SHARD_COUNT alone, or bad: an error, never the whole sweep by mistake */
static void test_count_errors(void **state)
{
    (void)state;
    s_bad(NULL, ENV("LUGRE_SHARD_COUNT", "4"), "LUGRE_SHARD_COUNT=4", "no shard index", NULL);
    s_bad(NULL, ENV("LUGRE_SHARD_COUNT", "0", "JOB_COMPLETION_INDEX", "0"), "LUGRE_SHARD_COUNT=0",
          "out of range", NULL);
    s_bad(NULL, ENV("LUGRE_SHARD_COUNT", "four", "JOB_COMPLETION_INDEX", "0"), "LUGRE_SHARD_COUNT",
          NULL);
    s_bad(NULL, ENV("LUGRE_SHARD_COUNT", "-4", "SLURM_ARRAY_TASK_ID", "0"), "LUGRE_SHARD_COUNT",
          NULL);
}

static void test_parse_spec(void **state)
{
    (void)state;
    uint64_t i = 9, n = 9;
    assert_int_equal(shard_parse_spec("0/1", &i, &n), 0);
    assert_int_equal(i, 0);
    assert_int_equal(n, 1);
    assert_int_equal(shard_parse_spec("18446744073709551616/2", &i, &n), -1);
    assert_int_equal(shard_parse_spec(NULL, &i, &n), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_nothing_is_whole_sweep),
        cmocka_unit_test(test_flag),
        cmocka_unit_test(test_lugre_shard),
        cmocka_unit_test(test_kubernetes),
        cmocka_unit_test(test_slurm_normalised),
        cmocka_unit_test(test_slurm_with_count),
        cmocka_unit_test(test_aws_batch),
        cmocka_unit_test(test_count_errors),
        cmocka_unit_test(test_parse_spec),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
