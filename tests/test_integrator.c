/* test_integrator.c: the generic ODE integrator (sim/integrator.h) on ODEs with closed-form
 * solutions: exponential decay y' = -a y (y = y0 e^{-a t}) and the harmonic oscillator
 * y1' = y2, y2' = -w^2 y1 (y1 = cos w t, y2 = -w sin w t from (1, 0)). Every reference value
 * below is one of these formulas; none comes from the code under test. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "integrator.h"
#include "support/approx.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define ERRLEN 256

/* ---- test ODEs ------------------------------------------------------------------------------ */

typedef struct test_ctx {
    double a;      /* decay rate */
    double w;      /* oscillator frequency */
    double fail_t; /* rhs fails for t >= fail_t ... */
    int fail_rc;   /* ... returning this (0: never) */
    double once_y; /* rhs returns +1 once, the first time |y0| < once_y (0: never) */
    int once_fired;
    long rhs_calls;
    double check_t; /* check refuses every step ending after check_t */
    double check_h; /* last h the check saw */
    long check_calls;
} test_ctx;

static int decay_rhs(double t, const double *y, double *ydot, void *vctx)
{
    test_ctx *c = vctx;
    c->rhs_calls++;
    if (c->fail_rc != 0 && t >= c->fail_t)
        return c->fail_rc;
    if (c->once_y > 0 && !c->once_fired && fabs(y[0]) < c->once_y) {
        c->once_fired = 1;
        return 1;
    }
    ydot[0] = -c->a * y[0];
    return 0;
}

static int decay_jac(double t, const double *y, double *J, void *vctx)
{
    (void)t, (void)y;
    test_ctx *c = vctx;
    J[0] = -c->a;
    return 0;
}

static int osc_rhs(double t, const double *y, double *ydot, void *vctx)
{
    test_ctx *c = vctx;
    c->rhs_calls++;
    if (c->fail_rc != 0 && t >= c->fail_t)
        return c->fail_rc;
    ydot[0] = y[1];
    ydot[1] = -c->w * c->w * y[0];
    return 0;
}

static int osc_jac(double t, const double *y, double *J, void *vctx)
{
    (void)t, (void)y;
    test_ctx *c = vctx;
    J[0] = 0, J[1] = 1;
    J[2] = -c->w * c->w, J[3] = 0;
    return 0;
}

static int osc_root(double t, const double *y, double *g, void *vctx)
{
    (void)t, (void)vctx;
    g[0] = y[0];
    return 0;
}

/* The oscillator's y1 as the root function, but NaN for t in (0.5, 0.9) */
static int nan_root(double t, const double *y, double *g, void *vctx)
{
    (void)vctx;
    g[0] = t > 0.5 && t < 0.9 ? NAN : y[0];
    return 0;
}

static int refuse_check(double t, double h, const double *y, void *vctx)
{
    (void)y;
    test_ctx *c = vctx;
    c->check_calls++;
    c->check_h = h;
    return t > c->check_t ? 1 : 0;
}

static lugri_ode decay_ode(test_ctx *c)
{
    lugri_ode o = {.dim = 1, .rhs = decay_rhs, .jac = decay_jac, .ctx = c};
    return o;
}

static lugri_ode osc_ode(test_ctx *c)
{
    lugri_ode o = {.dim = 2, .rhs = osc_rhs, .jac = osc_jac, .ctx = c};
    return o;
}

/* Adaptive settings, or RK4 at fixed step h (dt only bounds fixed_step there). */
static lugre_solver_opts opts_for(lugre_method m, double rtol, double atol, double h)
{
    lugre_solver_opts o;
    lugre_solver_opts_default(&o);
    o.method = m;
    o.dt = 10.0;
    o.rtol = rtol;
    o.atol = atol;
    o.fixed_step = m == LUGRE_METHOD_RK4 ? h : 0.0;
    o.max_internal_steps = 1000000;
    return o;
}

static const lugre_method all_methods[] = {LUGRE_METHOD_BDF, LUGRE_METHOD_DOPRI5, LUGRE_METHOD_DIRK,
                                           LUGRE_METHOD_RK4};
#define NMETHODS (sizeof all_methods / sizeof all_methods[0])

/* Tight settings of the brief: rtol 1e-10 / atol 1e-12, RK4 at h = 1e-3. */
static lugre_solver_opts tight(lugre_method m)
{
    return opts_for(m, 1e-10, 1e-12, 1e-3);
}

/* Advances to tout expecting no root and no failure. */
static void advance_ok(lugri_integ *it, double tout, double *y)
{
    char err[ERRLEN] = "";
    double t = -1;
    int rc = lugri_integ_advance(it, tout, &t, y, NULL, err, sizeof err);
    if (rc != 0)
        fail_msg("advance to %g returned %d: %s", tout, rc, err);
    assert_true(fabs(t - tout) <= 1e-12 * fmax(1.0, fabs(tout)));
}

/* Integrates the oscillator (w, from (1, 0)) to T and returns the max-norm error at T. */
static double osc_error_at(const lugre_solver_opts *o, double w, double T)
{
    test_ctx c = {.w = w};
    lugri_ode ode = osc_ode(&c);
    double y0[2] = {1, 0}, y[2];
    lugri_integ *it = NULL;
    char err[ERRLEN] = "";
    int rc = lugri_integ_new(&it, &ode, o, 0.0, y0, err, sizeof err);
    if (rc != LUGRE_OK)
        fail_msg("new: %s", err);
    advance_ok(it, T, y);
    lugri_integ_destroy(&it);
    double e1 = fabs(y[0] - cos(w * T));
    double e2 = fabs(y[1] + w * sin(w * T)) / w; /* y2 scaled to the amplitude of y1 */
    return fmax(e1, e2);
}

/* ---- accuracy against closed forms ---------------------------------------------------------- */

/* Global-error bound for the decay at rtol 1e-10 / atol 1e-12: the methods control the local
 * error per step (<= rtol |y| + atol) and a decaying problem only adds the local errors up, over
 * a few hundred steps here; 1000 rtol relative plus 100 atol absolute covers that sum. */
static int decay_close(double y, double ex)
{
    return fabs(y - ex) <= 1e-7 * fabs(ex) + 1e-10;
}

/* Reference: y(t) = e^{-a t}, a = 3, at t = 0.25, 0.5, ..., 5 for every method (bound above). */
static void test_decay_exact_all_methods(void **state)
{
    (void)state;
    const double a = 3.0;
    int bad = 0;
    for (size_t m = 0; m < NMETHODS; m++) {
        test_ctx c = {.a = a};
        lugri_ode ode = decay_ode(&c);
        lugre_solver_opts o = tight(all_methods[m]);
        double y0 = 1.0, y = 0;
        lugri_integ *it = NULL;
        char err[ERRLEN] = "";
        assert_int_equal(lugri_integ_new(&it, &ode, &o, 0.0, &y0, err, sizeof err), LUGRE_OK);
        for (int i = 1; i <= 20; i++) {
            double t = 0.25 * i;
            advance_ok(it, t, &y);
            double ex = exp(-a * t);
            EXPECT(bad, decay_close(y, ex), "%s: decay y(%g) = %.17g, exact %.17g",
                   lugre_method_name(all_methods[m]), t, y, ex);
        }
        lugri_integ_destroy(&it);
    }
    assert_int_equal(bad, 0);
}

/* Reference: y1 = cos w t, y2 = -w sin w t, w = 2, checked every 0.5 up to T = 10 (3 periods).
 * Bound 1e-7 (y2 / w): an undamped oscillator does not damp local errors, so they add up over
 * the run's ~10^3 steps to ~1e3 rtol = 1e-7 at worst for the adaptive methods; classical RK4 at
 * h = 1e-3 has a phase error of T w^5 h^4 / 120 ~ 3e-12. */
static void test_oscillator_exact_all_methods(void **state)
{
    (void)state;
    const double w = 2.0;
    int bad = 0;
    for (size_t m = 0; m < NMETHODS; m++) {
        test_ctx c = {.w = w};
        lugri_ode ode = osc_ode(&c);
        lugre_solver_opts o = tight(all_methods[m]);
        double y0[2] = {1, 0}, y[2];
        lugri_integ *it = NULL;
        char err[ERRLEN] = "";
        assert_int_equal(lugri_integ_new(&it, &ode, &o, 0.0, y0, err, sizeof err), LUGRE_OK);
        double worst = 0, tworst = 0;
        for (int i = 1; i <= 20; i++) {
            double t = 0.5 * i;
            advance_ok(it, t, y);
            double e = fmax(fabs(y[0] - cos(w * t)), fabs(y[1] + w * sin(w * t)) / w);
            if (e > worst)
                worst = e, tworst = t;
        }
        EXPECT(bad, worst <= 1e-7, "%s: oscillator error %.3g at t = %g (bound 1e-7)",
               lugre_method_name(all_methods[m]), worst, tworst);
        lugri_integ_destroy(&it);
    }
    assert_int_equal(bad, 0);
}

/* Reference: on a linear ODE y' = A y one classical RK4 step is y <- R(hA) y with
 * R(Z) = I + Z + Z^2/2 + Z^3/6 + Z^4/24 (the tableau c = (0, 1/2, 1/2, 1), b = (1, 2, 2, 1)/6
 * applied to f = A y). Oscillator w = 2, h = 0.1: after n steps y = R(hA)^n y0, to round-off. */
static void test_rk4_steps_are_classical_rk4(void **state)
{
    (void)state;
    const double w = 2.0, h = 0.1;
    /* R = I + Z + Z^2/2 + Z^3/6 + Z^4/24 with Z = h [[0, 1], [-w^2, 0]] */
    double Z[4] = {0, h, -w * w * h, 0}, P[4] = {1, 0, 0, 1}, R[4] = {1, 0, 0, 1};
    for (int k = 1; k <= 4; k++) {
        double Q[4] = {(P[0] * Z[0] + P[1] * Z[2]) / k, (P[0] * Z[1] + P[1] * Z[3]) / k,
                       (P[2] * Z[0] + P[3] * Z[2]) / k, (P[2] * Z[1] + P[3] * Z[3]) / k};
        memcpy(P, Q, sizeof P);
        for (int i = 0; i < 4; i++)
            R[i] += P[i];
    }
    test_ctx c = {.w = w};
    lugri_ode ode = osc_ode(&c);
    lugre_solver_opts o = opts_for(LUGRE_METHOD_RK4, 1e-6, 1e-10, h);
    double y0[2] = {1, 0}, y[2], ref[2] = {1, 0};
    lugri_integ *it = NULL;
    char err[ERRLEN] = "";
    assert_int_equal(lugri_integ_new(&it, &ode, &o, 0.0, y0, err, sizeof err), LUGRE_OK);
    int bad = 0;
    for (int n = 1; n <= 5; n++) {
        advance_ok(it, n * h, y);
        double r0 = R[0] * ref[0] + R[1] * ref[1], r1 = R[2] * ref[0] + R[3] * ref[1];
        ref[0] = r0, ref[1] = r1;
        EXPECT(bad, fabs(y[0] - ref[0]) < 1e-13 && fabs(y[1] - ref[1]) < 1e-13,
               "rk4 after %d steps: y = (%.15g, %.15g), R(hA)^n y0 = (%.15g, %.15g)", n, y[0], y[1],
               ref[0], ref[1]);
    }
    lugre_work wk;
    lugri_integ_work(it, &wk);
    /* 4 stages per step, none shared between steps (b != last row of A: not FSAL) */
    EXPECT(bad, wk.rhs_evals >= 4 * wk.steps, "rk4: %ld rhs evaluations for %ld steps",
           wk.rhs_evals, wk.steps);
    lugri_integ_destroy(&it);
    assert_int_equal(bad, 0);
}

/* Reference: classical RK4 is fourth order, so e(h) / e(h/2) -> 2^4 on a smooth problem.
 * Oscillator w = 1, T = 10, h = 0.1, 0.05, 0.025 (RK4's phase error T h^4 / 120 ~ 8e-6 .. 3e-8,
 * far above round-off). */
static void test_rk4_order_of_convergence(void **state)
{
    (void)state;
    const double w = 1.0, T = 10.0;
    double e[3];
    for (int i = 0; i < 3; i++) {
        double h = 0.1 / (double)(1 << i);
        lugre_solver_opts o = opts_for(LUGRE_METHOD_RK4, 1e-6, 1e-10, h);
        e[i] = osc_error_at(&o, w, T);
    }
    int bad = 0;
    for (int i = 0; i < 2; i++) {
        double order = log2(e[i] / e[i + 1]);
        EXPECT(bad, order >= 3.7 && order <= 4.3,
               "rk4: observed order %.3f between h/%d and h/%d (errors %.3g, %.3g)", order, 1 << i,
               1 << (i + 1), e[i], e[i + 1]);
    }
    /* and the size of the error itself: phase error of RK4 on the oscillator, per step
     * arg R(i w h) - w h = -(w h)^5 / 120 + O(h^7), so |e(T)| ~ T w^5 h^4 / 120 (8.3e-6 at h=0.1)
     */
    double expect0 = T * pow(w, 5) * pow(0.1, 4) / 120;
    EXPECT(bad, e[0] < 2 * expect0, "rk4: error %.3g at h = 0.1, classical RK4 gives %.3g", e[0],
           expect0);
    assert_int_equal(bad, 0);
}

/* Reference: oscillator closed form at T = 10; tightening rtol (atol = rtol / 100) by 100x
 * must make an adaptive method's global error smaller (at least 2x per 100x, conservatively). */
static void test_adaptive_error_decreases_with_rtol(void **state)
{
    (void)state;
    const lugre_method ms[] = {LUGRE_METHOD_BDF, LUGRE_METHOD_DOPRI5, LUGRE_METHOD_DIRK};
    const double rtols[] = {1e-4, 1e-6, 1e-8, 1e-10};
    int bad = 0;
    for (size_t m = 0; m < sizeof ms / sizeof ms[0]; m++) {
        double prev = INFINITY;
        for (size_t r = 0; r < sizeof rtols / sizeof rtols[0]; r++) {
            lugre_solver_opts o = opts_for(ms[m], rtols[r], rtols[r] * 1e-2, 0);
            double e = osc_error_at(&o, 2.0, 10.0);
            EXPECT(bad, e < prev / 2, "%s: error %.3g at rtol %g is not below half of %.3g",
                   lugre_method_name(ms[m]), e, rtols[r], prev);
            prev = e;
        }
        /* and the tightest setting meets the oscillator bound of the accuracy test */
        EXPECT(bad, prev <= 1e-7, "%s: error %.3g at rtol 1e-10", lugre_method_name(ms[m]), prev);
    }
    assert_int_equal(bad, 0);
}

/* ---- root finding --------------------------------------------------------------------------- */

/* Reference: y1 = cos w t vanishes at t_n = pi/(2w) + n pi/w, falling (-1) for even n and
 * rising (+1) for odd n; there y2 = -w sin(w t_n) = -w (-1)^n. w = 2, T = 10: n = 0..5. */
static void test_roots_oscillator(void **state)
{
    (void)state;
    const double w = 2.0, T = 10.0;
    int bad = 0;
    for (size_t m = 0; m < NMETHODS; m++) {
        test_ctx c = {.w = w};
        lugri_ode ode = osc_ode(&c);
        ode.nroots = 1;
        ode.roots = osc_root;
        lugre_solver_opts o = tight(all_methods[m]);
        const char *name = lugre_method_name(all_methods[m]);
        double y0[2] = {1, 0}, y[2], t = 0;
        lugri_integ *it = NULL;
        char err[ERRLEN] = "";
        assert_int_equal(lugri_integ_new(&it, &ode, &o, 0.0, y0, err, sizeof err), LUGRE_OK);
        int n = 0;
        for (int guard = 0; guard < 100; guard++) {
            int roots[1] = {0};
            int rc = lugri_integ_advance(it, T, &t, y, roots, err, sizeof err);
            if (rc < 0)
                fail_msg("%s: advance failed: %s", name, err);
            if (rc == 0)
                break;
            assert_int_equal(rc, 1);
            double tn = M_PI / (2 * w) + n * M_PI / w;
            int dir = (n % 2 == 0) ? -1 : +1;
            EXPECT(bad, fabs(t - tn) <= 1e-8, "%s: root %d at %.15g, expected %.15g", name, n, t,
                   tn);
            EXPECT(bad, roots[0] == dir, "%s: root %d direction %d, expected %d", name, n, roots[0],
                   dir);
            EXPECT(bad, fabs(y[0]) < 1e-8, "%s: y1 = %.3g at root %d", name, y[0], n);
            EXPECT(bad, fabs(y[1] - (-w * (n % 2 == 0 ? 1.0 : -1.0))) < 1e-7,
                   "%s: y2 = %.15g at root %d", name, y[1], n);
            n++;
        }
        EXPECT(bad, n == 6, "%s: %d roots in [0, 10], expected 6", name, n);
        EXPECT(bad, fabs(t - T) < 1e-12, "%s: stopped at %.15g", name, t);
        lugre_work wk;
        lugri_integ_work(it, &wk);
        EXPECT(bad, wk.root_evals > 0, "%s: no root evaluations counted", name);
        lugri_integ_destroy(&it);
    }
    assert_int_equal(bad, 0);
}

/* ---- failing callbacks ---------------------------------------------------------------------- */

/* Reference: integrator.h: a failure is LUGRE_ESOLVER with a reason. A root function that is
 * NaN somewhere in a step must end the advance so (regression: SUNDIALS' root finding never
 * ended on a NaN, for every method; a fuzzed session file held a Step for ever). The
 * oscillator's first root is at pi/4 = 0.785, inside the NaN window. */
static void test_root_not_finite(void **state)
{
    (void)state;
    for (size_t m = 0; m < NMETHODS; m++) {
        test_ctx c = {.w = 2.0};
        lugri_ode ode = osc_ode(&c);
        ode.nroots = 1;
        ode.roots = nan_root;
        lugre_solver_opts o = tight(all_methods[m]);
        double y0[2] = {1, 0}, y[2], t = 0;
        lugri_integ *it = NULL;
        char err[ERRLEN] = "";
        assert_int_equal(lugri_integ_new(&it, &ode, &o, 0.0, y0, err, sizeof err), LUGRE_OK);
        int roots[1] = {0};
        int rc = lugri_integ_advance(it, 2.0, &t, y, roots, err, sizeof err);
        if (rc != LUGRE_ESOLVER || !strstr(err, "root function was not finite"))
            fail_msg("%s: rc %d, '%s'", lugre_method_name(all_methods[m]), rc, err);
        lugri_integ_destroy(&it);
    }
}

/* Reference: the interface contract (integrator.h): a fatal (<0) right-hand side stops the
 * solver, which must report LUGRE_ESOLVER with a reason; both at the first call and mid-run. */
static void test_rhs_fatal_failure(void **state)
{
    (void)state;
    const double fail_at[] = {0.0, 0.5};
    int bad = 0;
    for (size_t m = 0; m < NMETHODS; m++)
        for (size_t f = 0; f < 2; f++) {
            test_ctx c = {.w = 2.0, .fail_t = fail_at[f], .fail_rc = -1};
            lugri_ode ode = osc_ode(&c);
            lugre_solver_opts o = tight(all_methods[m]);
            double y0[2] = {1, 0}, y[2] = {0, 0}, t = 0;
            lugri_integ *it = NULL;
            char err[ERRLEN] = "";
            assert_int_equal(lugri_integ_new(&it, &ode, &o, 0.0, y0, err, sizeof err), LUGRE_OK);
            err[0] = '\0';
            int rc = lugri_integ_advance(it, 1.0, &t, y, NULL, err, sizeof err);
            EXPECT(bad, rc == LUGRE_ESOLVER && strlen(err) > 0,
                   "%s, fatal rhs from t=%g: rc %d (%s)", lugre_method_name(all_methods[m]),
                   fail_at[f], rc, err);
            lugri_integ_destroy(&it);
        }
    assert_int_equal(bad, 0);
}

/* Reference: the interface contract: a right-hand side that stays recoverably failed (>0) from
 * t = 0.5 on cannot be stepped past, so after its retries the solver must give LUGRE_ESOLVER. */
static void test_rhs_recoverable_always(void **state)
{
    (void)state;
    int bad = 0;
    for (size_t m = 0; m < NMETHODS; m++) {
        test_ctx c = {.w = 2.0, .fail_t = 0.5, .fail_rc = 1};
        lugri_ode ode = osc_ode(&c);
        lugre_solver_opts o = tight(all_methods[m]);
        /* an adaptive method may creep towards t = 0.5 with ever smaller successful steps until
         * it runs out of steps: a bounded budget keeps that short, the outcome is the same */
        o.max_internal_steps = 20000;
        double y0[2] = {1, 0}, y[2] = {0, 0}, t = 0;
        lugri_integ *it = NULL;
        char err[ERRLEN] = "";
        assert_int_equal(lugri_integ_new(&it, &ode, &o, 0.0, y0, err, sizeof err), LUGRE_OK);
        err[0] = '\0';
        int rc = lugri_integ_advance(it, 1.0, &t, y, NULL, err, sizeof err);
        EXPECT(bad, rc == LUGRE_ESOLVER && strlen(err) > 0, "%s: rc %d (%s)",
               lugre_method_name(all_methods[m]), rc, err);
        lugri_integ_destroy(&it);
    }
    assert_int_equal(bad, 0);
}

/* Reference: the contract of integrator.h: a one-off recoverable (>0) failure is retried by
 * BDF (inside its Newton iteration) and the answer stays exact, e^{-a T}; every other method
 * either recovers with the exact answer or fails with LUGRE_ESOLVER and a message, never a
 * wrong value (SUNDIALS 6 cannot retry a failed explicit stage). The failure fires the first
 * time y drops below a threshold; several thresholds hit different stages. */
static void test_rhs_recoverable_once(void **state)
{
    (void)state;
    const lugre_method ms[] = {LUGRE_METHOD_BDF, LUGRE_METHOD_DOPRI5, LUGRE_METHOD_DIRK};
    const double thresholds[] = {0.3, 0.5, 0.7, 0.9};
    const double a = 3.0, T = 2.0;
    int bad = 0;
    for (size_t m = 0; m < sizeof ms / sizeof ms[0]; m++) {
        for (size_t k = 0; k < sizeof thresholds / sizeof thresholds[0]; k++) {
            test_ctx c = {.a = a, .once_y = thresholds[k]};
            lugri_ode ode = decay_ode(&c);
            lugre_solver_opts o = tight(ms[m]);
            double y0 = 1.0, y = 0, t = 0;
            lugri_integ *it = NULL;
            char err[ERRLEN] = "";
            assert_int_equal(lugri_integ_new(&it, &ode, &o, 0.0, &y0, err, sizeof err), LUGRE_OK);
            int rc = lugri_integ_advance(it, T, &t, &y, NULL, err, sizeof err);
            EXPECT(bad, c.once_fired == 1, "%s: the failure was never triggered",
                   lugre_method_name(ms[m]));
            if (ms[m] == LUGRE_METHOD_BDF)
                EXPECT(bad, rc == 0, "bdf: a recoverable rhs failure was not recovered: %d (%s)",
                       rc, err);
            EXPECT(bad, rc == 0 || (rc == LUGRE_ESOLVER && strlen(err) > 0),
                   "%s: failed with rc %d and message '%s'", lugre_method_name(ms[m]), rc, err);
            double ex = exp(-a * T);
            EXPECT(bad, rc != 0 || decay_close(y, ex), "%s: y(T) = %.15g, exact %.15g",
                   lugre_method_name(ms[m]), y, ex);
            lugri_integ_destroy(&it);
        }
    }
    assert_int_equal(bad, 0);
}

/* Reference: the interface contract: a check callback that refuses an RK4 step gives
 * LUGRE_EUNSTABLE, and it is shown the fixed step size h it asked for (1e-2 here). */
static void test_rk4_check_refuses_step(void **state)
{
    (void)state;
    test_ctx c = {.w = 2.0, .check_t = 0.3};
    lugri_ode ode = osc_ode(&c);
    ode.check = refuse_check;
    lugre_solver_opts o = opts_for(LUGRE_METHOD_RK4, 1e-6, 1e-10, 1e-2);
    double y0[2] = {1, 0}, y[2];
    lugri_integ *it = NULL;
    char err[ERRLEN] = "";
    assert_int_equal(lugri_integ_new(&it, &ode, &o, 0.0, y0, err, sizeof err), LUGRE_OK);
    advance_ok(it, 0.25, y); /* before check_t: every step accepted */
    assert_true(c.check_calls >= 25);
    assert_true(fabs(c.check_h - 1e-2) < 1e-15);
    double t = 0;
    err[0] = '\0';
    int rc = lugri_integ_advance(it, 1.0, &t, y, NULL, err, sizeof err);
    assert_int_equal(rc, LUGRE_EUNSTABLE);
    assert_true(strlen(err) > 0);
    lugri_integ_destroy(&it);
}

/* ---- restart and work counters -------------------------------------------------------------- */

/* Reference: after reinit at (t0, y0) = (5, 2) the decay continues as y = 2 e^{-a (t - 5)};
 * counters are cumulative (integrator.h: lugri_integ_work), so they never drop across reinit. */
static void test_reinit_and_work_counters(void **state)
{
    (void)state;
    const double a = 3.0;
    for (size_t m = 0; m < NMETHODS; m++) {
        test_ctx c = {.a = a};
        lugri_ode ode = decay_ode(&c);
        lugre_solver_opts o = tight(all_methods[m]);
        double y0 = 1.0, y = 0;
        lugri_integ *it = NULL;
        char err[ERRLEN] = "";
        assert_int_equal(lugri_integ_new(&it, &ode, &o, 0.0, &y0, err, sizeof err), LUGRE_OK);
        lugre_work w0, w1, w2, w3;
        lugri_integ_work(it, &w0);
        advance_ok(it, 1.0, &y);
        assert_true(decay_close(y, exp(-a)));
        lugri_integ_work(it, &w1);
        assert_true(w1.steps > w0.steps);
        assert_true(w1.rhs_evals > w0.rhs_evals);
        if (all_methods[m] == LUGRE_METHOD_BDF || all_methods[m] == LUGRE_METHOD_DIRK)
            assert_true(w1.lin_setups > 0);

        double ynew = 2.0;
        assert_int_equal(lugri_integ_reinit(it, 5.0, &ynew, err, sizeof err), LUGRE_OK);
        lugri_integ_work(it, &w2);
        assert_true(w2.steps >= w1.steps);
        assert_true(w2.rhs_evals >= w1.rhs_evals);
        assert_true(w2.jac_evals >= w1.jac_evals);
        assert_true(w2.lin_setups >= w1.lin_setups);

        advance_ok(it, 6.0, &y);
        double ex = 2.0 * exp(-a);
        if (!decay_close(y, ex))
            fail_msg("%s: after reinit y(6) = %.15g, exact %.15g",
                     lugre_method_name(all_methods[m]), y, ex);
        lugri_integ_work(it, &w3);
        assert_true(w3.steps > w2.steps);
        assert_true(w3.rhs_evals > w2.rhs_evals);
        lugri_integ_destroy(&it);
    }
}

/* ---- bad descriptions and destroy ----------------------------------------------------------- */

/* Reference: lugri_integ_new's documented preconditions: rhs set, 1 <= dim <= MAXDIM,
 * 0 <= nroots <= MAXROOTS with a roots function when nroots > 0, valid solver settings. */
static void test_bad_descriptions(void **state)
{
    (void)state;
    test_ctx c = {.w = 1.0};
    lugre_solver_opts o = tight(LUGRE_METHOD_BDF);
    double y0[LUGRI_INTEG_MAXDIM + 1] = {0};
    lugri_ode bad[6];
    for (int i = 0; i < 6; i++)
        bad[i] = osc_ode(&c);
    bad[0].dim = 0;
    bad[1].nroots = 1; /* roots NULL */
    bad[2].rhs = NULL;
    bad[3].dim = LUGRI_INTEG_MAXDIM + 1;
    bad[4].nroots = -1;
    bad[5].nroots = LUGRI_INTEG_MAXROOTS + 1;
    bad[5].roots = osc_root;
    for (int i = 0; i < 6; i++) {
        lugri_integ *it = (lugri_integ *)&c; /* must be overwritten with NULL */
        char err[ERRLEN] = "";
        assert_int_equal(lugri_integ_new(&it, &bad[i], &o, 0.0, y0, err, sizeof err), LUGRE_EINVAL);
        assert_null(it);
        assert_true(strlen(err) > 0);
    }
    /* A NULL description and invalid settings. */
    lugri_integ *it = NULL;
    char err[ERRLEN] = "";
    assert_int_equal(lugri_integ_new(&it, NULL, &o, 0.0, y0, err, sizeof err), LUGRE_EINVAL);
    assert_null(it);
    lugri_ode good = osc_ode(&c);
    lugre_solver_opts bo = o;
    bo.rtol = 0;
    err[0] = '\0';
    assert_int_equal(lugri_integ_new(&it, &good, &bo, 0.0, y0, err, sizeof err), LUGRE_EINVAL);
    assert_null(it);
    assert_true(strlen(err) > 0);
    bo = o;
    bo.method = LUGRE_METHOD_COUNT;
    assert_int_equal(lugri_integ_new(&it, &good, &bo, 0.0, y0, err, sizeof err), LUGRE_EINVAL);
    assert_null(it);
}

/* Reference: integrator.h: destroy accepts NULL and a pointer to NULL, and clears the pointer. */
static void test_destroy_null_safe(void **state)
{
    (void)state;
    lugri_integ_destroy(NULL);
    lugri_integ *it = NULL;
    lugri_integ_destroy(&it);
    assert_null(it);
    test_ctx c = {.a = 1.0};
    lugri_ode ode = decay_ode(&c);
    lugre_solver_opts o = tight(LUGRE_METHOD_DOPRI5);
    double y0 = 1.0;
    char err[ERRLEN] = "";
    assert_int_equal(lugri_integ_new(&it, &ode, &o, 0.0, &y0, err, sizeof err), LUGRE_OK);
    assert_non_null(it);
    lugri_integ_destroy(&it);
    assert_null(it);
    lugri_integ_destroy(&it);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_decay_exact_all_methods),
        cmocka_unit_test(test_oscillator_exact_all_methods),
        cmocka_unit_test(test_rk4_steps_are_classical_rk4),
        cmocka_unit_test(test_rk4_order_of_convergence),
        cmocka_unit_test(test_adaptive_error_decreases_with_rtol),
        cmocka_unit_test(test_roots_oscillator),
        cmocka_unit_test(test_root_not_finite),
        cmocka_unit_test(test_rhs_fatal_failure),
        cmocka_unit_test(test_rhs_recoverable_always),
        cmocka_unit_test(test_rhs_recoverable_once),
        cmocka_unit_test(test_rk4_check_refuses_step),
        cmocka_unit_test(test_reinit_and_work_counters),
        cmocka_unit_test(test_bad_descriptions),
        cmocka_unit_test(test_destroy_null_safe),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
