/* test_analysis.c: cubic roots, characteristic polynomial, eigenvalues, critical damping and the
 * online cycle metrics (analysis.c). References: cubics built from chosen roots, the closed-form
 * origin polynomial, determinants of J - lambda I computed here, hand-computed metric values. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <complex.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "lugre/sim.h"
#include "ref_params.h"
#include "support/approx.h"

typedef double complex cplx;

static lugre_params param_set(int which, lugre_law_id law)
{
    lugre_params p;
    switch (which) {
    case 0:
        p = ref_paper(law);
        break;
    case 1:
        p = ref_canudas(law);
        break;
    case 2:
        p = ref_paper(law);
        p.sigma2 = 0.5;
        p.vd = 0.2;
        p.alpha = 0.5;
        p.m = 2.5;
        break;
    default:
        p = ref_canudas(law);
        p.k = 8.0;
        p.m = 0.3;
        p.vd = 0.003;
        break;
    }
    return p;
}
#define N_SETS 4

static uint64_t rng_state = 0x2545F4914F6CDD1Dull;
static double urand(double lo, double hi)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    double u = (double)((rng_state * 2685821657736338717ull) >> 11) / 9007199254740992.0;
    return lo + (hi - lo) * u;
}

/* ---- cubic roots -------------------------------------------------------------------------- */

/* c[0] s^3 + ... from the leading coefficient and three roots (a conjugate pair or three reals). */
static void cubic_from_roots(double lead, const cplx r[3], double c[4])
{
    cplx e1 = r[0] + r[1] + r[2];
    cplx e2 = r[0] * r[1] + r[0] * r[2] + r[1] * r[2];
    cplx e3 = r[0] * r[1] * r[2];
    c[0] = lead;
    c[1] = -lead * creal(e1);
    c[2] = lead * creal(e2);
    c[3] = -lead * creal(e3);
}

/* Relative condition number of root r of the cubic c: sum |c_j| |r|^(3-j) / |r p'(r)|. The best
 * any method can do from rounded coefficients is a few eps times this. */
static double root_cond(const double c[4], cplx r)
{
    double a = cabs(r);
    double num = fabs(c[0]) * a * a * a + fabs(c[1]) * a * a + fabs(c[2]) * a + fabs(c[3]);
    cplx dp = 3 * c[0] * r * r + 2 * c[1] * r + c[2];
    return num / (a * cabs(dp));
}

/* Each expected root is matched by a distinct computed root within rtol (or the conditioning
 * limit, whichever is larger); roots come sorted by real part, descending. */
static void check_roots(const double c[4], const cplx want[3], double rtol, double zero_scale)
{
    lugre_complex r[3];
    memset(r, 0xCC, sizeof r);
    assert_int_equal(lugre_cubic_roots(c, r), LUGRE_OK);
    for (int i = 0; i < 2; i++)
        assert_true(r[i].re >= r[i + 1].re);
    int used[3] = {0, 0, 0};
    for (int i = 0; i < 3; i++) {
        double mag = cabs(want[i]);
        double tol = mag > 0 ? fmax(rtol, 64 * DBL_EPSILON * root_cond(c, want[i])) * mag
                             : rtol * zero_scale;
        int hit = -1;
        for (int j = 0; j < 3; j++) {
            if (used[j])
                continue;
            if (cabs((r[j].re + r[j].im * I) - want[i]) <= tol) {
                hit = j;
                break;
            }
        }
        if (hit < 0) {
            print_error("cubic [%.17g %.17g %.17g %.17g]: root %.17g%+.17gi not found within %.3g; "
                        "got %.17g%+.17gi, %.17g%+.17gi, %.17g%+.17gi\n",
                        c[0], c[1], c[2], c[3], creal(want[i]), cimag(want[i]), tol, r[0].re,
                        r[0].im, r[1].re, r[1].im, r[2].re, r[2].im);
            fail();
        }
        used[hit] = 1;
    }
}

/* (s-1)(s-2)(s-3) and other cubics with three distinct real roots, also non-monic. */
static void test_cubic_real_roots(void **state)
{
    (void)state;
    const double c1[4] = {1, -6, 11, -6};
    const cplx w1[3] = {1, 2, 3};
    check_roots(c1, w1, 1e-9, 1);
    const double c2[4] = {2, -12, 22, -12}; /* 2 (s-1)(s-2)(s-3) */
    check_roots(c2, w1, 1e-9, 1);
    const double c3[4] = {-1, -2, 13, 14}; /* -(s+1)(s^2 + s - 14) */
    const cplx w3[3] = {-1, (-1 + sqrt(57)) / 2, (-1 - sqrt(57)) / 2};
    check_roots(c3, w3, 1e-9, 1);
    const cplx w4[3] = {-0.5, 4.25, -7};
    double c4[4];
    cubic_from_roots(3.0, w4, c4);
    check_roots(c4, w4, 1e-9, 1);
}

/* (s+1)(s^2+2s+5): -1 and -1 +- 2i; (s-3)(s^2-4s+13): 3 and 2 +- 3i; pairs stay conjugate. */
static void test_cubic_complex_pair(void **state)
{
    (void)state;
    const double c1[4] = {1, 3, 7, 5};
    const cplx w1[3] = {-1, -1 + 2 * I, -1 - 2 * I};
    check_roots(c1, w1, 1e-9, 1);
    const double c2[4] = {1, -7, 25, -39};
    const cplx w2[3] = {3, 2 + 3 * I, 2 - 3 * I};
    check_roots(c2, w2, 1e-9, 1);
    lugre_complex r[3];
    assert_int_equal(lugre_cubic_roots(c2, r), LUGRE_OK);
    /* sorted: 3, then 2 + 3i and 2 - 3i with exactly opposite imaginary parts */
    assert_rel(r[0].re, 3.0, 1e-12);
    assert_close(r[0].im, 0.0, 0.0);
    assert_close(r[1].re, r[2].re, 0.0);
    assert_close(r[1].im, -r[2].im, 0.0);
}

/* Triple roots with exactly representable coefficients: (s-2)^3, (s+3)^3, 5 (s-0.5)^3. */
static void test_cubic_triple_root(void **state)
{
    (void)state;
    const double c1[4] = {1, -6, 12, -8};
    const cplx w1[3] = {2, 2, 2};
    const double c2[4] = {1, 9, 27, 27};
    const cplx w2[3] = {-3, -3, -3};
    const double c3[4] = {5, -7.5, 3.75, -0.625};
    const cplx w3[3] = {0.5, 0.5, 0.5};
    /* conditioning is infinite at a triple root; these coefficients are exact, so 1e-9 holds */
    lugre_complex r[3];
    const double *cs[3] = {c1, c2, c3};
    const cplx *ws[3] = {w1, w2, w3};
    for (int k = 0; k < 3; k++) {
        assert_int_equal(lugre_cubic_roots(cs[k], r), LUGRE_OK);
        for (int i = 0; i < 3; i++) {
            if (!(cabs((r[i].re + r[i].im * I) - ws[k][0]) <= 1e-9 * cabs(ws[k][0])))
                print_error("triple root %g: got %.17g%+.17gi\n", creal(ws[k][0]), r[i].re,
                            r[i].im);
            assert_true(cabs((r[i].re + r[i].im * I) - ws[k][0]) <= 1e-9 * cabs(ws[k][0]));
        }
    }
}

/* Roots spanning 1e-3 .. 1e5 (real and complex), each to relative 1e-9. */
static void test_cubic_wide_range(void **state)
{
    (void)state;
    const cplx sets[][3] = {
        {-1e-3, -1, -1e5},
        {1e-3, 1e2, 1e5},
        {-1e-3, 30, -1e5},
        {1e-3, -2e4 + 9e4 * I, -2e4 - 9e4 * I},
        {-1e5, -1e-3 + 1e-2 * I, -1e-3 - 1e-2 * I},
        {1e5, 2e-3 + 5e-3 * I, 2e-3 - 5e-3 * I},
        {-3e-3, -2.5e4 + 1e3 * I, -2.5e4 - 1e3 * I},
        {7e4, -1e-3, 4e-3},
    };
    for (size_t k = 0; k < sizeof sets / sizeof sets[0]; k++) {
        double c[4];
        cubic_from_roots(1.0, sets[k], c);
        check_roots(c, sets[k], 1e-9, 1);
        cubic_from_roots(-0.25, sets[k], c);
        check_roots(c, sets[k], 1e-9, 1);
    }
}

/* s^3 + 107 s^2 + 2902 s (the paper's origin polynomial): 0 and -53.5 +- i sqrt(159)/2. */
static void test_cubic_paper_origin(void **state)
{
    (void)state;
    const double c[4] = {1, 107, 2902, 0};
    const cplx w[3] = {0, -53.5 + 0.5 * sqrt(159.0) * I, -53.5 - 0.5 * sqrt(159.0) * I};
    check_roots(c, w, 1e-9, 53.87);
    lugre_complex r[3];
    assert_int_equal(lugre_cubic_roots(c, r), LUGRE_OK);
    assert_close(r[0].re, 0.0, 1e-9); /* the largest real part is the zero root */
    assert_close(r[0].im, 0.0, 1e-9);
}

/* c[0] = 0 and non-finite coefficients are LUGRE_EINVAL. */
static void test_cubic_invalid(void **state)
{
    (void)state;
    lugre_complex r[3];
    const double c0[4] = {0, 1, 2, 3};
    assert_int_equal(lugre_cubic_roots(c0, r), LUGRE_EINVAL);
    const double cn[4] = {1, NAN, 2, 3};
    assert_int_equal(lugre_cubic_roots(cn, r), LUGRE_EINVAL);
    const double ci[4] = {1, 2, 3, INFINITY};
    assert_int_equal(lugre_cubic_roots(ci, r), LUGRE_EINVAL);
    const double cl[4] = {-INFINITY, 2, 3, 4};
    assert_int_equal(lugre_cubic_roots(cl, r), LUGRE_EINVAL);
}

/* ---- characteristic polynomial and eigenvalues -------------------------------------------- */

/* The origin polynomial is s^3 + (sigma1 + sigma2)/m s^2 + (sigma0 + k)/m s (eq. 12 corrected). */
static void test_charpoly_origin_closed_form(void **state)
{
    (void)state;
    for (int law = LUGRE_LAW_LUGRE; law <= LUGRE_LAW_DAHL; law++) {
        for (int set = 0; set < N_SETS + 20; set++) {
            lugre_params p = param_set(set < N_SETS ? set : set % 2, (lugre_law_id)law);
            if (set >= N_SETS) {
                p.m = urand(0.1, 10);
                p.k = urand(0, 20);
                p.sigma0 = exp(urand(log(10.0), log(1e6)));
                p.sigma1 = urand(0, 500);
                p.sigma2 = urand(0, 3);
                p.vd = urand(0, 1) < 0.5 ? 0 : urand(1e-3, 1);
                p.alpha = urand(0.3, 3);
            }
            double c[4];
            memset(c, 0xCC, sizeof c);
            lugre_charpoly_origin(&p, c);
            assert_rel(c[0], 1.0, 1e-15);
            assert_rel(c[1], (p.sigma1 + p.sigma2) / p.m, 1e-14);
            assert_rel(c[2], (p.sigma0 + p.k) / p.m, 1e-14);
            assert_close(c[3], 0.0, 0.0);
        }
    }
    /* the paper's numbers: s^3 + 107 s^2 + 2902 s */
    lugre_params p = ref_paper(LUGRE_LAW_LUGRE);
    double c[4];
    lugre_charpoly_origin(&p, c);
    assert_rel(c[1], 107.0, 1e-15);
    assert_rel(c[2], 2902.0, 1e-15);
}

static cplx det3(cplx a[3][3])
{
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}

/* Permanent of |a|: the scale of the rounding error in det3(a). */
static double perm3(cplx a[3][3])
{
    double b[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            b[i][j] = cabs(a[i][j]);
    return b[0][0] * (b[1][1] * b[2][2] + b[1][2] * b[2][1]) +
           b[0][1] * (b[1][0] * b[2][2] + b[1][2] * b[2][0]) +
           b[0][2] * (b[1][0] * b[2][1] + b[1][1] * b[2][0]);
}

/* det and permanent of |.| of a 4x4 complex matrix by the Leibniz sum over the 24 permutations. */
static cplx det4(cplx a[4][4], double *perm)
{
    cplx det = 0;
    double pm = 0;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            for (int k = 0; k < 4; k++) {
                int l = 6 - i - j - k;
                if (i == j || i == k || j == k || l < 0 || l > 3 || l == i || l == j || l == k)
                    continue;
                int sig[4] = {i, j, k, l}, inv = 0;
                for (int x = 0; x < 4; x++)
                    for (int y = x + 1; y < 4; y++)
                        inv += sig[x] > sig[y];
                cplx t = a[0][i] * a[1][j] * a[2][k] * a[3][l];
                det += (inv % 2) ? -t : t;
                pm += cabs(a[0][i]) * cabs(a[1][j]) * cabs(a[2][k]) * cabs(a[3][l]);
            }
    if (perm)
        *perm = pm;
    return det;
}

/* f(lambda) = det(J - lambda I) and f'(lambda) = -(sum of the principal 3x3 minors). */
static cplx charfun(const double J[4][4], cplx lam, cplx *dfdl, double *perm)
{
    cplx a[4][4];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            a[i][j] = J[i][j] - (i == j ? lam : 0);
    cplx d = det4(a, perm);
    cplx sum = 0;
    for (int skip = 0; skip < 4; skip++) {
        cplx m[3][3];
        for (int i = 0, ii = 0; i < 4; i++) {
            if (i == skip)
                continue;
            for (int j = 0, jj = 0; j < 4; j++) {
                if (j == skip)
                    continue;
                m[ii][jj++] = a[i][j];
            }
            ii++;
        }
        sum += det3(m);
    }
    *dfdl = -sum;
    return d;
}

static void random_state(const lugre_params *p, lugre_state *s)
{
    s->x = urand(-5, 5);
    s->l = urand(-3, 3);
    double mag = p->vs * exp(urand(log(0.02), log(20.0)));
    s->v = urand(0, 1) < 0.5 ? -mag : mag;
    s->z = urand(-1.5, 1.5) * p->Fs / p->sigma0;
}

/* lugre_charpoly(s) equals det(s I - M) of the (l, v, z) block of lugre_plant_jac. */
static void test_charpoly_matches_jacobian(void **state)
{
    (void)state;
    for (int law = 0; law < LUGRE_LAW_COUNT; law++)
        for (int set = 0; set < N_SETS; set++)
            for (int n = 0; n < 20; n++) {
                lugre_params p = param_set(set, (lugre_law_id)law);
                lugre_state s;
                random_state(&p, &s);
                lugre_inputs in = {.vp = urand(-2, 2), .u = urand(-1, 1)};
                double y[4], J[4][4], c[4];
                lugre_state_to_array(&s, y);
                lugre_plant_jac(&p, &in, y, J);
                lugre_charpoly(&p, &in, &s, c);
                const cplx pts[] = {0, 1, -2.5, 3 * I, 40 - 7 * I, -1e3, 1e4 * I};
                for (size_t k = 0; k < sizeof pts / sizeof pts[0]; k++) {
                    cplx sv = pts[k], m[3][3];
                    for (int i = 0; i < 3; i++)
                        for (int j = 0; j < 3; j++)
                            m[i][j] = (i == j ? sv : 0) - J[i + 1][j + 1];
                    cplx want = det3(m);
                    cplx got = ((c[0] * sv + c[1]) * sv + c[2]) * sv + c[3];
                    double a = cabs(sv);
                    double horner =
                        ((fabs(c[0]) * a + fabs(c[1])) * a + fabs(c[2])) * a + fabs(c[3]);
                    double tol = 1e-12 * (perm3(m) + horner);
                    if (!(cabs(got - want) <= tol))
                        print_error(
                            "law %d set %d s = %g%+gi: charpoly %.12g%+.12gi, det %.12g%+.12gi\n",
                            law, set, creal(sv), cimag(sv), creal(got), cimag(got), creal(want),
                            cimag(want));
                    assert_true(cabs(got - want) <= tol);
                }
            }
}

/* At the origin the eigenvalues are 0, 0 and the roots of s^2 + (s1+s2)/m s + (s0+k)/m. */
static void test_eigenvalues_origin(void **state)
{
    (void)state;
    for (int set = 0; set < N_SETS + 2; set++) {
        lugre_params p = param_set(set < N_SETS ? set : 0, LUGRE_LAW_LUGRE);
        if (set == N_SETS) { /* real roots: (s1+s2)^2 > 4 m (s0+k) */
            p.sigma1 = 200;
            p.sigma0 = 100;
        } else if (set == N_SETS + 1) {
            p.law = LUGRE_LAW_DAHL;
        }
        double b = (p.sigma1 + p.sigma2) / p.m, c = (p.sigma0 + p.k) / p.m;
        double disc = b * b - 4 * c;
        cplx q1, q2;
        if (disc >= 0) {
            double big = -0.5 * (b + sqrt(disc)); /* no cancellation */
            q1 = big;
            q2 = c / big;
        } else {
            q1 = -b / 2 + 0.5 * sqrt(-disc) * I;
            q2 = -b / 2 - 0.5 * sqrt(-disc) * I;
        }
        lugre_state zero = {0, 0, 0, 0};
        lugre_inputs none = {0, 0};
        lugre_complex ev[4];
        assert_int_equal(lugre_eigenvalues(&p, &none, &zero, ev), LUGRE_OK);
        for (int i = 0; i < 3; i++)
            assert_true(ev[i].re >= ev[i + 1].re);
        double scale = cabs(q1) + cabs(q2);
        /* sorted descending by real part: the two zeros first (the others have Re < 0) */
        assert_close(ev[0].re, 0.0, 1e-12 * scale);
        assert_close(ev[0].im, 0.0, 1e-12 * scale);
        assert_close(ev[1].re, 0.0, 1e-12 * scale);
        assert_close(ev[1].im, 0.0, 1e-12 * scale);
        cplx e2 = ev[2].re + ev[2].im * I, e3 = ev[3].re + ev[3].im * I;
        int direct = cabs(e2 - q1) <= 1e-9 * cabs(q1) && cabs(e3 - q2) <= 1e-9 * cabs(q2);
        int swapped = cabs(e2 - q2) <= 1e-9 * cabs(q2) && cabs(e3 - q1) <= 1e-9 * cabs(q1);
        if (!direct && !swapped)
            print_error("set %d: got %.17g%+.17gi, %.17g%+.17gi; want %.17g%+.17gi, %.17g%+.17gi\n",
                        set, ev[2].re, ev[2].im, ev[3].re, ev[3].im, creal(q1), cimag(q1),
                        creal(q2), cimag(q2));
        assert_true(direct || swapped);
    }
}

/* At random states each eigenvalue is a root of det(J - lambda I) and their sum is trace(J). */
static void test_eigenvalues_are_roots(void **state)
{
    (void)state;
    /* root test: the Newton correction |f/f'| below 1e-9 |lambda|, with f = det(J - lambda I) and
     * f' computed here from lugre_plant_jac */
    int bad = 0;
    for (int law = 0; law < LUGRE_LAW_COUNT; law++)
        for (int set = 0; set < N_SETS; set++)
            for (int n = 0; n < 50; n++) {
                lugre_params p = param_set(set, (lugre_law_id)law);
                lugre_state s;
                random_state(&p, &s);
                lugre_inputs in = {.vp = urand(-2, 2), .u = urand(-1, 1)};
                double y[4], J[4][4];
                lugre_state_to_array(&s, y);
                lugre_plant_jac(&p, &in, y, J);
                lugre_complex ev[4];
                assert_int_equal(lugre_eigenvalues(&p, &in, &s, ev), LUGRE_OK);
                double scale = 0, tr = 0;
                cplx sum = 0;
                for (int i = 0; i < 4; i++) {
                    scale = fmax(scale, hypot(ev[i].re, ev[i].im));
                    sum += ev[i].re + ev[i].im * I;
                    tr += J[i][i];
                }
                for (int i = 0; i < 3; i++)
                    assert_true(ev[i].re >= ev[i + 1].re);
                /* x gives one exact zero; the static law's z row is zero too, giving a second */
                int zeros = 0;
                for (int i = 0; i < 4; i++) {
                    cplx lam = ev[i].re + ev[i].im * I;
                    if (cabs(lam) <= 1e-12 * scale) {
                        zeros++;
                        continue;
                    }
                    cplx df;
                    double perm;
                    cplx f = charfun(J, lam, &df, &perm);
                    double delta = cabs(f / df);
                    /* rounding floor of evaluating f: a few thousand eps of the permanent */
                    double tol = 1e-9 * cabs(lam) + 1e-12 * perm / cabs(df);
                    if (!(delta <= tol) && bad++ < 10)
                        print_error("law %d set %d state (%g %g %g %g): ev %.12g%+.12gi, "
                                    "Newton step %.3g > %.3g\n",
                                    law, set, s.x, s.l, s.v, s.z, creal(lam), cimag(lam), delta,
                                    tol);
                }
                assert_int_equal(zeros, law == LUGRE_LAW_STATIC ? 2 : 1);
                double abssum = 0;
                for (int i = 0; i < 4; i++)
                    abssum += hypot(ev[i].re, ev[i].im);
                if (!(fabs(creal(sum) - tr) <= 1e-10 * abssum &&
                      fabs(cimag(sum)) <= 1e-10 * abssum) &&
                    bad++ < 10)
                    print_error("law %d set %d: sum of eigenvalues %.15g%+.15gi, trace %.15g\n",
                                law, set, creal(sum), cimag(sum), tr);
            }
    assert_int_equal(bad, 0);
}

/* Critical damping 2 sqrt(k m): 2 sqrt 2 for the paper, 12 for m = 4, k = 9, 1 for 0.5/0.5. */
static void test_critical_damping(void **state)
{
    (void)state;
    lugre_params p = ref_paper(LUGRE_LAW_LUGRE);
    assert_rel(lugre_critical_damping(&p), 2.8284271247461903, 1e-15);
    p.m = 4;
    p.k = 9;
    assert_rel(lugre_critical_damping(&p), 12.0, 1e-15);
    p.m = 0.5;
    p.k = 0.5;
    assert_rel(lugre_critical_damping(&p), 1.0, 1e-15);
    p.k = 0;
    assert_close(lugre_critical_damping(&p), 0.0, 0.0);
}

/* ---- online metrics ------------------------------------------------------------------------ */

static lugre_state st(double x, double l, double v)
{
    lugre_state s = {.x = x, .l = l, .v = v, .z = 0};
    return s;
}

static void sample(lugre_metrics_acc *a, double t, double x, double l, double v, double F)
{
    lugre_state s = st(x, l, v);
    lugre_metrics_sample(a, t, &s, F);
}

static void transition(lugre_metrics_acc *a, double t, double x, double l, double v, int to_stick)
{
    lugre_state s = st(x, l, v);
    lugre_metrics_transition(a, t, &s, to_stick);
}

static lugre_metrics get(const lugre_metrics_acc *a)
{
    lugre_metrics m;
    memset(&m, 0xCC, sizeof m);
    lugre_metrics_get(a, &m);
    return m;
}

/* The hand-made run, optionally with duplicate transitions (which must change nothing):
 * stick from t = 0, breakaways at 1, 5, 9, stick starts at 3, 7.5, 12, last sample at 13. */
static void feed_run(lugre_metrics_acc *a, int duplicates, lugre_metrics *mid4, lugre_metrics *mid8)
{
    lugre_state s0 = st(0, 0, 0);
    lugre_metrics_init(a, 0.0, &s0, 1);
    sample(a, 0.5, 0.001, 0.999, 0.002, 1.0);
    transition(a, 1.0, 0.002, 2.0, 0.05, 0);
    if (duplicates)
        transition(a, 1.5, 0.4, 1.8, 1.0, 0);
    sample(a, 2.0, 1.5, 1.0, 2.5, -4.5); /* |F| max is a negative force */
    transition(a, 3.0, 3.0, -0.5, 0.05, 1);
    if (duplicates) {
        transition(a, 3.2, 3.0, -0.4, 0.01, 1);
        transition(a, 3.4, 3.0, -0.3, 0.02, 1);
    }
    sample(a, 4.0, 3.01, 1.5, 0.001, 3.0);
    if (mid4)
        *mid4 = get(a);
    transition(a, 5.0, 3.02, 2.8, 0.05, 0);
    sample(a, 6.0, 4.0, 0.2, 3.1, -3.9); /* peak velocity, in a sample */
    if (duplicates)
        transition(a, 6.5, 5.0, 0.1, 2.0, 0);
    transition(a, 7.5, 6.5, -0.7, 0.05, 1);
    sample(a, 8.0, 6.51, 1.0, -0.01, 2.0);
    if (mid8)
        *mid8 = get(a);
    transition(a, 9.0, 6.52, -3.5, 0.05, 0); /* max |l|, in an event state */
    sample(a, 10.0, 8.0, 0.5, 2.0, 4.2);
    transition(a, 12.0, 10.5, -0.2, 0.05, 1);
    if (duplicates)
        transition(a, 12.2, 10.5, -0.1, 0.0, 1);
    sample(a, 13.0, 10.55, 1.0, 0.0, 1.0);
}

/* Cycle metrics of the hand-made run against values computed by hand:
 * complete cycles after the first: [3, 7.5) split at 5, dx 3.5; [7.5, 12) split at 9, dx 4. */
static void check_run(const lugre_metrics *m)
{
    assert_int_equal(m->cycles, 3);
    assert_int_equal(m->breakaways, 3);
    assert_close(m->first_breakaway, 1.0, 0.0);
    assert_rel(m->period, (4.5 + 4.5) / 2, 1e-15);
    assert_rel(m->stick_time, (2.0 + 1.5) / 2, 1e-15);
    assert_rel(m->slip_time, (2.5 + 3.0) / 2, 1e-15);
    assert_rel(m->displacement_per_cycle, (3.5 + 4.0) / 2, 1e-14);
    assert_close(m->peak_velocity, 3.1, 0.0);
    assert_rel(m->mean_velocity, 10.55 / 13.0, 1e-15);
    assert_close(m->max_friction, 4.5, 0.0);
    assert_close(m->max_elongation, 3.5, 0.0);
    assert_rel(m->time_in_stick, 1.0 + 2.0 + 1.5 + 1.0, 1e-15); /* [0,1) [3,5) [7.5,9) [12,13] */
    assert_int_equal(m->sticking, 1);
}

/* The hand-made event sequence gives the hand-computed cycles, period, stick/slip times, ... */
static void test_metrics_hand_sequence(void **state)
{
    (void)state;
    lugre_metrics_acc a;
    lugre_metrics mid4, mid8;
    feed_run(&a, 0, &mid4, &mid8);
    lugre_metrics m = get(&a);
    check_run(&m);
    /* at t = 4: one cycle ([0, 3)), none after the first yet */
    assert_int_equal(mid4.cycles, 1);
    assert_int_equal(mid4.breakaways, 1);
    assert_close(mid4.first_breakaway, 1.0, 0.0);
    assert_nan(mid4.period);
    assert_nan(mid4.stick_time);
    assert_nan(mid4.slip_time);
    assert_nan(mid4.displacement_per_cycle);
    assert_rel(mid4.time_in_stick, 1.0 + 1.0, 1e-15);
    assert_rel(mid4.mean_velocity, 3.01 / 4.0, 1e-15);
    assert_close(mid4.max_elongation, 2.0, 0.0);
    assert_close(mid4.max_friction, 4.5, 0.0);
    assert_close(mid4.peak_velocity, 2.5, 0.0);
    assert_int_equal(mid4.sticking, 1);
    /* at t = 8: two cycles, the complete one [3, 7.5) */
    assert_int_equal(mid8.cycles, 2);
    assert_int_equal(mid8.breakaways, 2);
    assert_rel(mid8.period, 4.5, 1e-15);
    assert_rel(mid8.stick_time, 2.0, 1e-15);
    assert_rel(mid8.slip_time, 2.5, 1e-15);
    assert_rel(mid8.displacement_per_cycle, 3.5, 1e-15);
    assert_rel(mid8.time_in_stick, 1.0 + 2.0 + 0.5, 1e-15);
    assert_close(mid8.max_elongation, 2.8, 0.0);
    assert_close(mid8.peak_velocity, 3.1, 0.0);
}

/* Repeated transitions in the same direction are ignored: same result as the clean run. */
static void test_metrics_duplicate_transitions(void **state)
{
    (void)state;
    lugre_metrics_acc a;
    feed_run(&a, 1, NULL, NULL);
    lugre_metrics m = get(&a);
    check_run(&m);
}

/* Before any breakaway and with a single cycle: counts 0/1, period and means NaN. */
static void test_metrics_fewer_than_two_cycles(void **state)
{
    (void)state;
    lugre_metrics_acc a;
    lugre_state s0 = st(2.0, -0.5, 0.0);
    lugre_metrics_init(&a, 10.0, &s0, 1);
    lugre_metrics m = get(&a);
    assert_int_equal(m.cycles, 0);
    assert_int_equal(m.breakaways, 0);
    assert_nan(m.first_breakaway);
    assert_nan(m.period);
    assert_nan(m.stick_time);
    assert_nan(m.slip_time);
    assert_nan(m.displacement_per_cycle);
    assert_nan(m.mean_velocity); /* t = t0 */
    assert_close(m.max_elongation, 0.5, 0.0);
    assert_close(m.peak_velocity, 0.0, 0.0);
    assert_close(m.max_friction, 0.0, 0.0);
    assert_close(m.time_in_stick, 0.0, 0.0);
    assert_int_equal(m.sticking, 1);

    sample(&a, 11.0, 2.001, 1.0, -0.003, 2.0); /* creeping backwards: not a peak */
    m = get(&a);
    assert_rel(m.mean_velocity, 0.001 / 1.0, 1e-12);
    assert_close(m.peak_velocity, 0.0, 0.0);
    assert_rel(m.time_in_stick, 1.0, 1e-15);
    assert_nan(m.first_breakaway);

    transition(&a, 12.0, 2.002, 2.5, 0.05, 0);
    sample(&a, 13.0, 3.0, 1.0, 1.5, 3.5);
    m = get(&a);
    assert_int_equal(m.cycles, 0);
    assert_int_equal(m.breakaways, 1);
    assert_close(m.first_breakaway, 12.0, 0.0);
    assert_nan(m.period);
    assert_rel(m.time_in_stick, 2.0, 1e-15);
    assert_int_equal(m.sticking, 0);

    transition(&a, 14.0, 4.0, -1.0, 0.05, 1);
    sample(&a, 15.0, 4.01, 1.2, 0.001, 3.0);
    m = get(&a);
    assert_int_equal(m.cycles, 1);
    assert_nan(m.period);
    assert_nan(m.stick_time);
    assert_nan(m.slip_time);
    assert_nan(m.displacement_per_cycle);
    assert_rel(m.time_in_stick, 2.0 + 1.0, 1e-15);
    assert_rel(m.mean_velocity, 2.01 / 5.0, 1e-14);
    assert_close(m.max_elongation, 2.5, 0.0);
    assert_close(m.max_friction, 3.5, 0.0);
    assert_close(m.peak_velocity, 1.5, 0.0);
}

/* Starting in slip: one cycle (ended by the first stick after a breakaway) leaves period NaN. */
static void test_metrics_initial_slip(void **state)
{
    (void)state;
    /* analysis.c: "A cycle ends at a stick start that follows a breakaway. The first cycle runs
     * from the initial state"; the stop at t = 2 follows no breakaway, so cycle 1 = [0, 5) and
     * there is no complete cycle after the first: period etc. are NaN (fewer than two cycles). */
    lugre_metrics_acc a;
    lugre_state s0 = st(0.0, 0.0, 1.0);
    lugre_metrics_init(&a, 0.0, &s0, 0);
    sample(&a, 1.0, 1.0, 1.0, 1.0, 3.0);
    transition(&a, 2.0, 2.0, 0.5, 0.05, 1); /* stops: not the end of a cycle, no breakaway yet */
    sample(&a, 2.5, 2.001, 1.5, 0.001, 4.0);
    transition(&a, 3.0, 2.002, 2.5, 0.05, 0); /* the first breakaway */
    sample(&a, 4.0, 3.0, 1.0, 2.0, 3.0);
    transition(&a, 5.0, 4.0, -0.5, 0.05, 1); /* ends cycle 1 = [0, 5) */
    sample(&a, 5.5, 4.001, 0.5, 0.001, 2.0);
    lugre_metrics m = get(&a);
    assert_int_equal(m.cycles, 1);
    assert_int_equal(m.breakaways, 1);
    assert_close(m.first_breakaway, 3.0, 0.0);
    assert_rel(m.time_in_stick, 1.0 + 0.5, 1e-15); /* [2, 3) and [5, 5.5] */
    assert_close(m.peak_velocity, 2.0, 0.0);
    assert_rel(m.mean_velocity, 4.001 / 5.5, 1e-15);
    assert_nan(m.period); /* fewer than two cycles */
    assert_nan(m.stick_time);
    assert_nan(m.slip_time);
    assert_nan(m.displacement_per_cycle);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cubic_real_roots),
        cmocka_unit_test(test_cubic_complex_pair),
        cmocka_unit_test(test_cubic_triple_root),
        cmocka_unit_test(test_cubic_wide_range),
        cmocka_unit_test(test_cubic_paper_origin),
        cmocka_unit_test(test_cubic_invalid),
        cmocka_unit_test(test_charpoly_origin_closed_form),
        cmocka_unit_test(test_charpoly_matches_jacobian),
        cmocka_unit_test(test_eigenvalues_origin),
        cmocka_unit_test(test_eigenvalues_are_roots),
        cmocka_unit_test(test_critical_damping),
        cmocka_unit_test(test_metrics_hand_sequence),
        cmocka_unit_test(test_metrics_duplicate_transitions),
        cmocka_unit_test(test_metrics_fewer_than_two_cycles),
        cmocka_unit_test(test_metrics_initial_slip),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
