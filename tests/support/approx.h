/* approx.h: cmocka assertions on doubles (include after <cmocka.h> and <math.h>): equal within
 * an absolute tolerance, within a relative one, NaN. A failure prints both sides. */
#ifndef LUGRI_TEST_SUPPORT_APPROX_H
#define LUGRI_TEST_SUPPORT_APPROX_H

#define assert_close(a, b, tol)                                                                    \
    do {                                                                                           \
        double a_ = (a), b_ = (b), t_ = (tol);                                                     \
        if (!(fabs(a_ - b_) <= t_)) {                                                              \
            print_error("%s = %.17g, expected %s = %.17g (|diff| %.3g > %.3g)\n", #a, a_, #b, b_,  \
                        fabs(a_ - b_), t_);                                                        \
            fail();                                                                                \
        }                                                                                          \
    } while (0)
#define assert_rel(a, b, rtol) assert_close(a, b, (rtol)*fabs(b))
#define assert_nan(a)                                                                              \
    do {                                                                                           \
        double a_ = (a);                                                                           \
        if (!isnan(a_)) {                                                                          \
            print_error("%s = %.17g, expected NaN\n", #a, a_);                                     \
            fail();                                                                                \
        }                                                                                          \
    } while (0)

/* Records a failed expectation in the counter bad and goes on, so that one run reports every
 * case that fails (the test asserts bad == 0 at the end). */
#define EXPECT(bad, cond, ...)                                                                     \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            print_error(__VA_ARGS__);                                                              \
            print_error("\n");                                                                     \
            (bad)++;                                                                               \
        }                                                                                          \
    } while (0)

#endif
