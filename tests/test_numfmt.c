/* test_numfmt.c: num_format() writes the shortest text that reads back to the same double,
 * bit for bit (recordings are compared sample for sample), for every kind of double: the
 * usual decimals, products that are not the decimal they look like, subnormals, the extremes,
 * signed zeros; infinities and NaN as printf says them. */
#include <float.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "numfmt.h"

static void s_expect(double v, const char *want)
{
    char b[NUM_BUF];
    assert_string_equal(num_format(b, sizeof b, v), want);
}

static void test_cases(void **state)
{
    (void)state;
    s_expect(505.96, "505.96");
    s_expect(50596 * 0.01, "505.96000000000004"); /* a session's t at step 50596 of 0.01 s */
    s_expect(0.2, "0.2");
    s_expect(0.1 + 0.2, "0.30000000000000004");
    s_expect(1.0 / 3, "0.3333333333333333");
    s_expect(100, "100");
    s_expect(1e21, "1e+21");
    s_expect(1e-300, "1e-300");
    s_expect(-0.0, "-0");
    s_expect(0.0, "0");
    s_expect(DBL_MAX, "1.7976931348623157e+308");
    s_expect(DBL_MIN, "2.2250738585072014e-308");
    s_expect(5e-324, "5e-324"); /* the least subnormal: %.15g would say 4.94065645841247e-324 */
    s_expect(-5e-324, "-5e-324");
    s_expect(1e-310, "1e-310");
    s_expect(2.5e-320, "2.5e-320");
    s_expect(INFINITY, "inf");
    s_expect(-INFINITY, "-inf");
    s_expect(NAN, "nan");
}

static uint64_t s_bits(double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

/* Significant digits of a printed number: its mantissa without sign, point, leading and
 * trailing zeros ("100" has 1, "0.30000000000000004" 17). */
static int s_digits(const char *s)
{
    char d[32];
    int n = 0;
    for (; *s && *s != 'e'; s++)
        if (*s >= '0' && *s <= '9' && (n > 0 || *s != '0') && n < (int)sizeof d)
            d[n++] = *s;
    while (n > 0 && d[n - 1] == '0')
        n--;
    return n;
}

/* Doubles from random bit patterns (normal, subnormal, both signs) and from decimals: each
 * reads back bit for bit, and no shorter %.Ng does. */
static void test_round_trip_and_shortest(void **state)
{
    (void)state;
    uint64_t x = 0x9E3779B97F4A7C15ull;
    for (int i = 0; i < 200000; i++) {
        x ^= x << 13, x ^= x >> 7, x ^= x << 17; /* xorshift64 */
        double v;
        uint64_t u = x;
        if (i % 4 == 1)
            u &= 0x800FFFFFFFFFFFFFull; /* a subnormal */
        memcpy(&v, &u, sizeof v);
        if (i % 4 == 2)
            v = (double)(x % 100000) / 100.0; /* a decimal of two places */
        if (i % 4 == 3)
            v = (double)(x % 1000000) * 0.01; /* a step index times dt */
        if (!isfinite(v))
            continue;
        char b[NUM_BUF];
        num_format(b, sizeof b, v);
        if (s_bits(strtod(b, NULL)) != s_bits(v))
            fail_msg("%s does not read back to %a", b, v);
        char shorter[400];
        for (int p = 1; p < s_digits(b); p++) {
            snprintf(shorter, sizeof shorter, "%.*g", p, v);
            if (s_bits(strtod(shorter, NULL)) == s_bits(v))
                fail_msg("%a: %s reads back too, shorter than %s", v, shorter, b);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cases),
        cmocka_unit_test(test_round_trip_and_shortest),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
