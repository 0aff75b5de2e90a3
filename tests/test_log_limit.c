/* test_log_limit.c: a repeating failure logged once, then once per interval with the count in
 * between; the first success after failures said once (server/log_limit.c). */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "log_limit.h"

static void test_first_failure_then_one_line_per_interval(void **state)
{
    (void)state;
    lugri_log_limit l;
    lugri_log_limit_init(&l, 10000);
    uint64_t more = 99;
    assert_int_equal(lugri_log_limit_fail(&l, 5000, &more), 1); /* the first: logged */
    assert_int_equal(more, 0);
    for (int i = 1; i <= 500; i++) /* 500 more within the interval: counted only */
        assert_int_equal(lugri_log_limit_fail(&l, 5000 + 19.9 * i, &more), 0);
    assert_int_equal(lugri_log_limit_fail(&l, 15000, &more), 1); /* the interval is up */
    assert_int_equal(more, 500);
    assert_int_equal(lugri_log_limit_fail(&l, 15001, &more), 0);
    assert_int_equal(lugri_log_limit_ok(&l, &more), 1); /* works again: said once */
    assert_int_equal(more, 1);
    assert_int_equal(lugri_log_limit_ok(&l, &more), 0);
    /* a new failure after a success is logged at once, whatever the clock says */
    assert_int_equal(lugri_log_limit_fail(&l, 15002, &more), 1);
    assert_int_equal(more, 0);
}

static void test_success_without_failure_says_nothing(void **state)
{
    (void)state;
    lugri_log_limit l;
    lugri_log_limit_init(&l, 1000);
    uint64_t more = 7;
    assert_int_equal(lugri_log_limit_ok(&l, &more), 0);
    assert_int_equal(more, 7);                               /* untouched */
    assert_int_equal(lugri_log_limit_fail(&l, 0, &more), 1); /* a clock at 0 is still a line */
    assert_int_equal(lugri_log_limit_fail(&l, 1, &more), 0);
    assert_int_equal(lugri_log_limit_fail(&l, 1000.5, &more), 1);
    assert_int_equal(more, 1);
}

static void test_mark_takes_no_slot_and_is_not_counted(void **state)
{
    (void)state;
    lugri_log_limit l;
    lugri_log_limit_init(&l, 10000);
    uint64_t more = 7;
    lugri_log_limit_mark(&l);                                   /* another limit logged it */
    assert_int_equal(lugri_log_limit_fail(&l, 5000, &more), 1); /* still logged at once */
    assert_int_equal(more, 0);
    lugri_log_limit_mark(&l);
    assert_int_equal(lugri_log_limit_fail(&l, 5001, &more), 0);
    assert_int_equal(lugri_log_limit_ok(&l, &more), 1);
    assert_int_equal(more, 1); /* the fail only, not the marks */
    lugri_log_limit_mark(&l);  /* alone: the next success is said, with nothing unlogged */
    more = 7;
    assert_int_equal(lugri_log_limit_ok(&l, &more), 1);
    assert_int_equal(more, 0);
    assert_int_equal(lugri_log_limit_ok(&l, &more), 0);
}

static void test_ok_without_a_count(void **state)
{
    (void)state;
    lugri_log_limit l;
    lugri_log_limit_init(&l, 1000);
    uint64_t more;
    assert_int_equal(lugri_log_limit_ok(&l, NULL), 0);
    assert_int_equal(lugri_log_limit_fail(&l, 10, &more), 1);
    assert_int_equal(lugri_log_limit_fail(&l, 11, &more), 0);
    assert_int_equal(lugri_log_limit_ok(&l, NULL), 1); /* said, the count reset all the same */
    assert_int_equal(lugri_log_limit_ok(&l, NULL), 0);
    assert_int_equal(lugri_log_limit_fail(&l, 12, &more), 1);
    assert_int_equal(more, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_first_failure_then_one_line_per_interval),
        cmocka_unit_test(test_success_without_failure_says_nothing),
        cmocka_unit_test(test_mark_takes_no_slot_and_is_not_counted),
        cmocka_unit_test(test_ok_without_a_count),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
