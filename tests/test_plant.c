/* test_plant.c: the plant's right-hand side, Jacobian and outputs (plant.c) against the model
 * equations written out here by hand and central finite differences of the right-hand side. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "lugre/sim.h"
#include "ref_params.h"
#include "support/approx.h"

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
        p.vd = 0.25;
        p.sigma2 = 0.5;
        p.m = 3.5;
        p.alpha = 0.5;
        break;
    default:
        p = ref_canudas(law);
        p.vd = 0.004;
        p.k = 8.0;
        p.m = 0.25;
        p.v_reg = 1e-5;
        break;
    }
    return p;
}
#define N_SETS 4

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static double urand(double lo, double hi) /* xorshift64*, uniform in [lo, hi) */
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    double u = (double)((rng_state * 2685821657736338717ull) >> 11) / 9007199254740992.0;
    return lo + (hi - lo) * u;
}

/* A random state with |v| between 0.02 vs and 20 vs (log-uniform) and z of the order Fs/sigma0. */
static void random_state(const lugre_params *p, double y[LUGRE_NSTATE])
{
    y[LUGRE_IX] = urand(-5, 5);
    y[LUGRE_IL] = urand(-3, 3);
    double mag = p->vs * exp(urand(log(0.02), log(20.0)));
    y[LUGRE_IV] = urand(0, 1) < 0.5 ? -mag : mag;
    y[LUGRE_IZ] = urand(-1.5, 1.5) * p->Fs / p->sigma0;
}

/* The model written out by hand: F and z' for each law. */
static void friction_ref(const lugre_params *p, double v, double z, double *F, double *zdot)
{
    double g = p->Fc + (p->Fs - p->Fc) * exp(-pow(fabs(v) / p->vs, p->alpha));
    double s1 = p->vd > 0 ? p->sigma1 * exp(-(v * v) / (p->vd * p->vd)) : p->sigma1;
    switch (p->law) {
    case LUGRE_LAW_LUGRE:
        *zdot = v - p->sigma0 * fabs(v) * z / g;
        *F = p->sigma0 * z + s1 * *zdot + p->sigma2 * v;
        break;
    case LUGRE_LAW_DAHL:
        *zdot = v - p->sigma0 * fabs(v) * z / p->Fc;
        *F = p->sigma0 * z + s1 * *zdot + p->sigma2 * v;
        break;
    default:
        *zdot = 0.0;
        *F = g * tanh(v / p->v_reg) + p->sigma2 * v;
        break;
    }
}

/* Magnitude of the terms summed in each rhs row: the scale of its rounding error. */
static void row_term_scales(const lugre_params *p, const lugre_inputs *in,
                            const double y[LUGRE_NSTATE], double sc[LUGRE_NSTATE])
{
    double v = fabs(y[LUGRE_IV]), z = fabs(y[LUGRE_IZ]);
    double zs = v + p->sigma0 * v * z / p->Fc;
    double Fs = p->sigma0 * z + p->sigma1 * zs + p->sigma2 * v + p->Fs;
    sc[LUGRE_IX] = v;
    sc[LUGRE_IL] = fabs(in->vp) + v;
    sc[LUGRE_IV] = (fabs(p->k * y[LUGRE_IL]) + Fs + fabs(in->u)) / p->m;
    sc[LUGRE_IZ] = p->law == LUGRE_LAW_STATIC ? 0.0 : zs;
}

/* rhs equals x' = v, l' = vp - v, m v' = k l - F + u, z' = v - sigma0 |v| z / g (random y). */
static void test_rhs_matches_equations(void **state)
{
    (void)state;
    for (int law = 0; law < LUGRE_LAW_COUNT; law++)
        for (int set = 0; set < N_SETS; set++) {
            lugre_params p = param_set(set, (lugre_law_id)law);
            for (int n = 0; n < 200; n++) {
                double y[LUGRE_NSTATE], yd[LUGRE_NSTATE];
                random_state(&p, y);
                lugre_inputs in = {.vp = urand(-3, 3), .u = urand(-2, 2)};
                assert_int_equal(lugre_plant_rhs(&p, &in, y, yd), 0);
                double F, zdot;
                friction_ref(&p, y[LUGRE_IV], y[LUGRE_IZ], &F, &zdot);
                double v = y[LUGRE_IV], l = y[LUGRE_IL];
                assert_close(yd[LUGRE_IX], v, 0.0);
                assert_rel(yd[LUGRE_IL], in.vp - v, 1e-15);
                double acc = (p.k * l - F + in.u) / p.m;
                double accscale =
                    (fabs(p.k * l) + fabs(F) + fabs(in.u) + fabs(p.sigma0 * y[LUGRE_IZ])) / p.m;
                assert_close(yd[LUGRE_IV], acc, 1e-12 * accscale);
                assert_close(yd[LUGRE_IZ], zdot,
                             1e-12 * (fabs(v) + p.sigma0 * fabs(v * y[LUGRE_IZ]) / p.Fc));
            }
        }
}

/* A hand-computed rhs (paper, v = 0.1, z = 1e-3, l = 3, vp = 2, u = 0.5). */
static void test_rhs_hand_value(void **state)
{
    (void)state;
    /* z' = 0.1 - 290/(2.94 (1 + e^-1)) 1e-3 = 0.027888779658945, F = 2.9 + 107 z' = 5.884099423507,
     * v' = (6 - F + 0.5)/1 = 0.615900576492875 */
    lugre_params p = ref_paper(LUGRE_LAW_LUGRE);
    lugre_inputs in = {.vp = 2.0, .u = 0.5};
    double y[LUGRE_NSTATE] = {
        [LUGRE_IX] = 7.0, [LUGRE_IL] = 3.0, [LUGRE_IV] = 0.1, [LUGRE_IZ] = 1e-3};
    double yd[LUGRE_NSTATE];
    assert_int_equal(lugre_plant_rhs(&p, &in, y, yd), 0);
    assert_close(yd[LUGRE_IX], 0.1, 0.0);
    assert_rel(yd[LUGRE_IL], 1.9, 1e-15);
    assert_rel(yd[LUGRE_IV], 0.615900576492875, 1e-12);
    assert_rel(yd[LUGRE_IZ], 0.027888779658945095, 1e-12);
}

/* J = df/dy against central differences of lugre_plant_rhs, rtol 1e-6, all laws and sets. */
static void test_jacobian_fd(void **state)
{
    (void)state;
    int bad = 0;
    for (int law = 0; law < LUGRE_LAW_COUNT; law++)
        for (int set = 0; set < N_SETS; set++) {
            lugre_params p = param_set(set, (lugre_law_id)law);
            for (int n = 0; n < 100; n++) {
                double y[LUGRE_NSTATE], J[LUGRE_NSTATE][LUGRE_NSTATE],
                    Jfd[LUGRE_NSTATE][LUGRE_NSTATE];
                random_state(&p, y);
                lugre_inputs in = {.vp = urand(-3, 3), .u = urand(-2, 2)};
                lugre_plant_jac(&p, &in, y, J);
                double yp_minus_ym[LUGRE_NSTATE];
                for (int j = 0; j < LUGRE_NSTATE; j++) {
                    double h;
                    switch (j) {
                    case LUGRE_IV: /* stays on one side of v = 0 */
                        h = 1e-4 * fabs(y[j]);
                        break;
                    case LUGRE_IZ:
                        h = 1e-6 * fmax(fabs(y[j]), p.Fs / p.sigma0);
                        break;
                    default:
                        h = 1e-6 * fmax(fabs(y[j]), 1.0);
                        break;
                    }
                    double yp[LUGRE_NSTATE], ym[LUGRE_NSTATE], fp[LUGRE_NSTATE], fm[LUGRE_NSTATE];
                    memcpy(yp, y, sizeof yp);
                    memcpy(ym, y, sizeof ym);
                    yp[j] += h;
                    ym[j] -= h;
                    assert_int_equal(lugre_plant_rhs(&p, &in, yp, fp), 0);
                    assert_int_equal(lugre_plant_rhs(&p, &in, ym, fm), 0);
                    yp_minus_ym[j] = yp[j] - ym[j];
                    for (int i = 0; i < LUGRE_NSTATE; i++)
                        Jfd[i][j] = (fp[i] - fm[i]) / (yp[j] - ym[j]);
                }
                double termscale[LUGRE_NSTATE];
                row_term_scales(&p, &in, y, termscale);
                for (int i = 0; i < LUGRE_NSTATE; i++) {
                    double rowmax = 0;
                    for (int j = 0; j < LUGRE_NSTATE; j++)
                        rowmax = fmax(rowmax, fabs(J[i][j]));
                    for (int j = 0; j < LUGRE_NSTATE; j++) {
                        /* 1e-6 relative, plus the rounding noise of the difference quotient */
                        double noise = 16 * DBL_EPSILON * termscale[i] / (yp_minus_ym[j] / 2);
                        double tol =
                            1e-6 * fmax(fabs(J[i][j]), fabs(Jfd[i][j])) + 1e-10 * rowmax + noise;
                        if (!(fabs(J[i][j] - Jfd[i][j]) <= tol)) {
                            if (bad++ < 10)
                                print_error(
                                    "law %d set %d y = (%g, %g, %g, %g): J[%d][%d] = %.12g, "
                                    "fd %.12g\n",
                                    law, set, y[0], y[1], y[2], y[3], i, j, J[i][j], Jfd[i][j]);
                        }
                    }
                }
            }
        }
    assert_int_equal(bad, 0);
}

/* The Jacobian's fixed entries: x' = v, l' = vp - v, k/m in v', x in no rhs, no z row (static). */
static void test_jacobian_structure(void **state)
{
    (void)state;
    for (int law = 0; law < LUGRE_LAW_COUNT; law++)
        for (int set = 0; set < N_SETS; set++) {
            lugre_params p = param_set(set, (lugre_law_id)law);
            double y[LUGRE_NSTATE], J[LUGRE_NSTATE][LUGRE_NSTATE];
            random_state(&p, y);
            lugre_inputs in = {.vp = 1.5, .u = -0.5};
            lugre_plant_jac(&p, &in, y, J);
            for (int i = 0; i < LUGRE_NSTATE; i++)
                assert_close(J[i][LUGRE_IX], 0.0, 0.0);
            assert_close(J[LUGRE_IX][LUGRE_IV], 1.0, 0.0);
            assert_close(J[LUGRE_IX][LUGRE_IL], 0.0, 0.0);
            assert_close(J[LUGRE_IX][LUGRE_IZ], 0.0, 0.0);
            assert_close(J[LUGRE_IL][LUGRE_IV], -1.0, 0.0);
            assert_close(J[LUGRE_IL][LUGRE_IL], 0.0, 0.0);
            assert_close(J[LUGRE_IL][LUGRE_IZ], 0.0, 0.0);
            assert_rel(J[LUGRE_IV][LUGRE_IL], p.k / p.m, 1e-15);
            assert_close(J[LUGRE_IZ][LUGRE_IL], 0.0, 0.0);
            if (law == LUGRE_LAW_STATIC) {
                assert_close(J[LUGRE_IZ][LUGRE_IV], 0.0, 0.0);
                assert_close(J[LUGRE_IZ][LUGRE_IZ], 0.0, 0.0);
                assert_close(J[LUGRE_IV][LUGRE_IZ], 0.0, 0.0);
            }
        }
}

/* At v = 0 exactly the Jacobian is the symmetric difference (sgn(0) = 0): the |v| terms cancel. */
static void test_jacobian_at_zero_velocity(void **state)
{
    (void)state;
    for (int law = 0; law < LUGRE_LAW_COUNT; law++)
        for (int set = 0; set < N_SETS; set++) {
            lugre_params p = param_set(set, (lugre_law_id)law);
            const double zr[] = {-1.2, 0.0, 0.7};
            for (size_t k = 0; k < 3; k++) {
                double y[LUGRE_NSTATE] = {0.3, -0.4, 0.0, zr[k] * p.Fs / p.sigma0};
                lugre_inputs in = {.vp = 0.2, .u = 0.0};
                double J[LUGRE_NSTATE][LUGRE_NSTATE];
                lugre_plant_jac(&p, &in, y, J);
                double h = 1e-4 * fmin(p.vs, p.v_reg); /* truncation (h/v_reg)^2/3 for tanh */
                double yp[LUGRE_NSTATE], ym[LUGRE_NSTATE], fp[LUGRE_NSTATE], fm[LUGRE_NSTATE];
                memcpy(yp, y, sizeof yp);
                memcpy(ym, y, sizeof ym);
                yp[LUGRE_IV] = h;
                ym[LUGRE_IV] = -h;
                assert_int_equal(lugre_plant_rhs(&p, &in, yp, fp), 0);
                assert_int_equal(lugre_plant_rhs(&p, &in, ym, fm), 0);
                double termscale[LUGRE_NSTATE];
                row_term_scales(&p, &in, y, termscale);
                /* static law: the quotient is g(h) tanh(h/v_reg)/h, and Fs - g(h) <= (Fs - Fc)
                 * (h/vs)^alpha converges slowly for alpha < 1; that bound joins the tolerance */
                double trunc = law == LUGRE_LAW_STATIC
                                   ? (p.Fs - p.Fc) * pow(h / p.vs, p.alpha) / (p.v_reg * p.m)
                                   : 0.0;
                for (int i = 0; i < LUGRE_NSTATE; i++) {
                    double fd = (fp[i] - fm[i]) / (2 * h);
                    assert_close(J[i][LUGRE_IV], fd,
                                 1e-6 * fmax(fabs(fd), 1.0) + 16 * DBL_EPSILON * termscale[i] / h +
                                     (i == LUGRE_IV ? trunc : 0.0));
                }
                /* closed form, bristle laws: dz'/dv = 1, dv'/dv = -(sigma1 + sigma2)/m */
                if (law != LUGRE_LAW_STATIC) {
                    assert_rel(J[LUGRE_IZ][LUGRE_IV], 1.0, 1e-15);
                    assert_rel(J[LUGRE_IV][LUGRE_IV], -(p.sigma1 + p.sigma2) / p.m, 1e-14);
                    assert_rel(J[LUGRE_IV][LUGRE_IZ], -p.sigma0 / p.m, 1e-15);
                    assert_close(J[LUGRE_IZ][LUGRE_IZ], 0.0, 0.0);
                } else {
                    assert_rel(J[LUGRE_IV][LUGRE_IV], -(p.Fs / p.v_reg + p.sigma2) / p.m, 1e-14);
                }
            }
        }
}

/* A non-finite rhs (NaN/inf state or input, k l overflow) returns > 0; finite states return 0. */
static void test_rhs_nonfinite(void **state)
{
    (void)state;
    for (int law = 0; law < LUGRE_LAW_COUNT; law++)
        for (int set = 0; set < N_SETS; set++) {
            lugre_params p = param_set(set, (lugre_law_id)law);
            lugre_inputs in = {.vp = 2.0, .u = 0.0};
            double y[LUGRE_NSTATE], yd[LUGRE_NSTATE];
            random_state(&p, y);
            assert_int_equal(lugre_plant_rhs(&p, &in, y, yd), 0);
            double bad[LUGRE_NSTATE];
            memcpy(bad, y, sizeof bad);
            bad[LUGRE_IV] = NAN;
            assert_true(lugre_plant_rhs(&p, &in, bad, yd) > 0);
            bad[LUGRE_IV] = INFINITY;
            assert_true(lugre_plant_rhs(&p, &in, bad, yd) > 0);
            bad[LUGRE_IV] = -INFINITY;
            assert_true(lugre_plant_rhs(&p, &in, bad, yd) > 0);
            memcpy(bad, y, sizeof bad);
            bad[LUGRE_IL] = NAN;
            assert_true(lugre_plant_rhs(&p, &in, bad, yd) > 0);
            memcpy(bad, y, sizeof bad);
            bad[LUGRE_IL] = 1e308; /* k l overflows for k >= 2 */
            assert_true(lugre_plant_rhs(&p, &in, bad, yd) > 0);
            memcpy(bad, y, sizeof bad);
            bad[LUGRE_IZ] = NAN;
            if (law != LUGRE_LAW_STATIC)
                assert_true(lugre_plant_rhs(&p, &in, bad, yd) > 0);
            lugre_inputs badin = {.vp = NAN, .u = 0.0};
            assert_true(lugre_plant_rhs(&p, &badin, y, yd) > 0);
            badin.vp = 2.0;
            badin.u = NAN;
            assert_true(lugre_plant_rhs(&p, &badin, y, yd) > 0);
        }
}

/* The static law has no internal state: z' = 0 and the rhs does not depend on z. */
static void test_static_law_ignores_z(void **state)
{
    (void)state;
    for (int set = 0; set < N_SETS; set++) {
        lugre_params p = param_set(set, LUGRE_LAW_STATIC);
        lugre_inputs in = {.vp = 0.7, .u = 0.1};
        double y[LUGRE_NSTATE], yd[LUGRE_NSTATE], yd2[LUGRE_NSTATE];
        random_state(&p, y);
        assert_int_equal(lugre_plant_rhs(&p, &in, y, yd), 0);
        assert_close(yd[LUGRE_IZ], 0.0, 0.0);
        y[LUGRE_IZ] = 123.0;
        assert_int_equal(lugre_plant_rhs(&p, &in, y, yd2), 0);
        assert_memory_equal(yd, yd2, sizeof yd);
    }
}

/* Outputs: spring = k l, F and z' from the law, accel = rhs v' (and = (k l - F + u)/m). */
static void test_outputs(void **state)
{
    (void)state;
    for (int law = 0; law < LUGRE_LAW_COUNT; law++)
        for (int set = 0; set < N_SETS; set++) {
            lugre_params p = param_set(set, (lugre_law_id)law);
            for (int n = 0; n < 50; n++) {
                double y[LUGRE_NSTATE], yd[LUGRE_NSTATE];
                random_state(&p, y);
                if (n == 0)
                    y[LUGRE_IV] = 0.0;
                lugre_inputs in = {.vp = urand(-3, 3), .u = urand(-2, 2)};
                lugre_state s = {
                    .x = y[LUGRE_IX], .l = y[LUGRE_IL], .v = y[LUGRE_IV], .z = y[LUGRE_IZ]};
                lugre_outputs o;
                lugre_plant_outputs(&p, &in, &s, &o);
                assert_int_equal(lugre_plant_rhs(&p, &in, y, yd), 0);
                assert_rel(o.spring, p.k * s.l, 1e-15);
                double F, zdot;
                friction_ref(&p, s.v, s.z, &F, &zdot);
                double Fscale = fabs(p.sigma0 * s.z) + fabs(F) + p.sigma1 * fabs(zdot);
                assert_close(o.F, F, 1e-12 * Fscale);
                assert_close(o.zdot, yd[LUGRE_IZ], 0.0);
                assert_close(o.accel, yd[LUGRE_IV], 0.0);
                assert_close(o.accel, (o.spring - o.F + in.u) / p.m,
                             1e-14 * (Fscale + fabs(o.spring)));
            }
        }
}

/* State <-> array: x, l, v, z go to indices LUGRE_IX, IL, IV, IZ and come back unchanged. */
static void test_state_array_round_trip(void **state)
{
    (void)state;
    assert_int_equal(LUGRE_IX, 0);
    assert_int_equal(LUGRE_IL, 1);
    assert_int_equal(LUGRE_IV, 2);
    assert_int_equal(LUGRE_IZ, 3);
    assert_int_equal(LUGRE_NSTATE, 4);
    lugre_state s = {.x = 1.25, .l = -2.5, .v = 3.75, .z = -4e-3};
    double y[LUGRE_NSTATE] = {0};
    lugre_state_to_array(&s, y);
    assert_close(y[LUGRE_IX], 1.25, 0.0);
    assert_close(y[LUGRE_IL], -2.5, 0.0);
    assert_close(y[LUGRE_IV], 3.75, 0.0);
    assert_close(y[LUGRE_IZ], -4e-3, 0.0);
    lugre_state back;
    memset(&back, 0xEE, sizeof back);
    lugre_state_from_array(y, &back);
    assert_memory_equal(&back, &s, sizeof s);
    double y2[LUGRE_NSTATE] = {-0.0, 1e-300, -1e300, 42.0};
    lugre_state_from_array(y2, &back);
    double y3[LUGRE_NSTATE];
    lugre_state_to_array(&back, y3);
    assert_memory_equal(y2, y3, sizeof y2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rhs_matches_equations),
        cmocka_unit_test(test_rhs_hand_value),
        cmocka_unit_test(test_jacobian_fd),
        cmocka_unit_test(test_jacobian_structure),
        cmocka_unit_test(test_jacobian_at_zero_velocity),
        cmocka_unit_test(test_rhs_nonfinite),
        cmocka_unit_test(test_static_law_ignores_z),
        cmocka_unit_test(test_outputs),
        cmocka_unit_test(test_state_array_round_trip),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
