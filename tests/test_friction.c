/* test_friction.c: the friction laws (friction.c) against hand-evaluated numbers, the model's
 * closed forms (steady state, Stribeck limits, sgn(0) = 0) and central finite differences. */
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

static lugre_friction_eval eval(lugre_law_id law, const lugre_params *p, double v, double z)
{
    lugre_friction_eval e;
    memset(&e, 0xCC, sizeof e);
    lugre_law(law)->eval(p, v, z, &e);
    return e;
}

static double sgn(double v)
{
    return (v > 0) - (v < 0);
}

/* g(v) = Fc + (Fs - Fc) exp(-|v/vs|^alpha), written out here independently. */
static double g_ref(const lugre_params *p, double v)
{
    return p->Fc + (p->Fs - p->Fc) * exp(-pow(fabs(v) / p->vs, p->alpha));
}

/* g at hand-evaluated points (paper Fc=2.94 Fs=5.88 vs=0.1): g(0.1) = 2.94 (1 + e^-1) etc. */
static void test_g_hand_values(void **state)
{
    (void)state;
    lugre_params p = ref_paper(LUGRE_LAW_LUGRE);
    assert_rel(lugre_g(&p, 0.1), 2.94 + 2.94 * exp(-1.0), 1e-14);
    assert_rel(lugre_g(&p, 0.1), 4.02156555704404, 1e-13);
    assert_rel(lugre_g(&p, 0.05), 4.723200139555142, 1e-13); /* 2.94 (1 + e^-0.5) */
    assert_rel(lugre_g(&p, 1.0), 2.940133475793502, 1e-13);  /* 2.94 (1 + e^-10) */
    assert_rel(lugre_g(&p, -0.2), 3.337885732715641, 1e-13); /* 2.94 (1 + e^-2), even */
    p.alpha = 2.0;
    assert_rel(lugre_g(&p, 0.2), 2.9938479783328784, 1e-13); /* 2.94 (1 + e^-4) */
    assert_rel(lugre_g(&p, -0.05), 5.22967430222993, 1e-13); /* 2.94 (1 + e^-0.25) */
    p.alpha = 0.5;
    assert_rel(lugre_g(&p, 0.4), 3.337885732715641, 1e-13);    /* 2.94 (1 + e^-2) */
    assert_rel(lugre_g(&p, -0.025), 4.723200139555142, 1e-13); /* 2.94 (1 + e^-0.5) */
}

/* g(0) = Fs exactly, g is even, decreasing in |v| when Fs > Fc, and tends to Fc for |v| >> vs. */
static void test_g_limits(void **state)
{
    (void)state;
    const double alphas[] = {0.5, 1.0, 2.0, 3.0};
    for (int c = 0; c < 2; c++) {
        lugre_params p = c ? ref_canudas(LUGRE_LAW_LUGRE) : ref_paper(LUGRE_LAW_LUGRE);
        for (size_t a = 0; a < sizeof alphas / sizeof alphas[0]; a++) {
            p.alpha = alphas[a];
            assert_close(lugre_g(&p, 0.0), p.Fs, 0.0);
            assert_close(lugre_g(&p, -0.0), p.Fs, 0.0);
            /* e^-(50^alpha) <= e^-7.07: (Fs - Fc) e^-(50^0.5) for alpha = 0.5 */
            double far = 50.0 * p.vs;
            assert_close(lugre_g(&p, far), p.Fc, (p.Fs - p.Fc) * exp(-pow(50.0, p.alpha)) * 1.0001);
            assert_close(lugre_g(&p, -1e4 * p.vs), p.Fc,
                         1e-12 * p.Fc + (p.Fs - p.Fc) * exp(-100.0));
            double prev = lugre_g(&p, 0.0);
            for (double v = 0.01 * p.vs; v < 3 * p.vs; v *= 1.5) { /* e^-27 still > 0 */
                double gv = lugre_g(&p, v);
                assert_close(lugre_g(&p, -v), gv, 0.0);
                assert_true(gv < prev);
                assert_true(gv > p.Fc);
                assert_rel(gv, g_ref(&p, v), 1e-14);
                prev = gv;
            }
        }
    }
}

/* LuGre Fss(v) = g(v) sgn(v) + sigma2 v at hand-evaluated points; Fss(0) = 0. */
static void test_lugre_fss_hand_values(void **state)
{
    (void)state;
    const lugre_law_ops *law = lugre_law(LUGRE_LAW_LUGRE);
    lugre_params p = ref_paper(LUGRE_LAW_LUGRE);
    assert_rel(law->fss(&p, 0.1), 4.02156555704404, 1e-13);
    assert_rel(law->fss(&p, -0.1), -4.02156555704404, 1e-13);
    assert_rel(law->fss(&p, 0.05), 4.723200139555142, 1e-13);
    assert_rel(law->fss(&p, 1.0), 2.940133475793502, 1e-13);
    assert_close(law->fss(&p, 0.0), 0.0, 0.0);
    p.sigma2 = 0.5;
    assert_rel(law->fss(&p, 0.1), 4.02156555704404 + 0.05, 1e-13);
    assert_rel(law->fss(&p, -0.2), -3.337885732715641 - 0.1, 1e-13);
    assert_rel(law->fss(&p, 3.0), 2.94 + 2.94 * exp(-30.0) + 1.5, 1e-13);
    assert_close(law->fss(&p, 0.0), 0.0, 0.0);
    p.alpha = 2.0;
    assert_rel(law->fss(&p, 0.2), 2.9938479783328784 + 0.1, 1e-13);
}

/* At z = g(v) sgn(v) / sigma0 the LuGre z' vanishes and F equals Fss(v). */
static void test_lugre_steady_state(void **state)
{
    (void)state;
    const double alphas[] = {0.5, 1.0, 2.0};
    const double vds[] = {0.0, 0.3};
    const double vs_[] = {-3.0, -0.4, -0.1, -0.013, 0.002, 0.05, 0.1, 0.7, 2.0, 10.0};
    for (int c = 0; c < 2; c++)
        for (size_t a = 0; a < 3; a++)
            for (size_t d = 0; d < 2; d++)
                for (size_t i = 0; i < sizeof vs_ / sizeof vs_[0]; i++) {
                    lugre_params p = c ? ref_canudas(LUGRE_LAW_LUGRE) : ref_paper(LUGRE_LAW_LUGRE);
                    p.alpha = alphas[a];
                    p.vd = vds[d];
                    p.sigma2 = 0.3;
                    double v = vs_[i] * p.vs / 0.1;
                    double zss = g_ref(&p, v) * sgn(v) / p.sigma0;
                    lugre_friction_eval e = eval(LUGRE_LAW_LUGRE, &p, v, zss);
                    assert_close(e.zdot, 0.0, 1e-13 * fabs(v));
                    double fss = g_ref(&p, v) * sgn(v) + p.sigma2 * v;
                    assert_rel(e.F, fss, 1e-12);
                    assert_rel(lugre_law(LUGRE_LAW_LUGRE)->fss(&p, v), fss, 1e-14);
                    /* off the steady state z' has the sign that drives z back to it */
                    lugre_friction_eval lo = eval(LUGRE_LAW_LUGRE, &p, v, zss - 1e-3 * fabs(zss));
                    lugre_friction_eval hi = eval(LUGRE_LAW_LUGRE, &p, v, zss + 1e-3 * fabs(zss));
                    assert_true(lo.zdot > 0);
                    assert_true(hi.zdot < 0);
                }
}

/* LuGre F and z' at a hand-evaluated point (paper, sigma2 = 0.5, v = 0.1, z = 1e-3). */
static void test_lugre_eval_hand_value(void **state)
{
    (void)state;
    /* g = 2.94 (1 + e^-1) = 4.02156555704404, h = 290 / g = 72.1112203410549,
     * z' = 0.1 - h 1e-3 = 0.027888779658945, F = 2.9 + 107 z' + 0.05 = 5.934099423507125 */
    lugre_params p = ref_paper(LUGRE_LAW_LUGRE);
    p.sigma2 = 0.5;
    lugre_friction_eval e = eval(LUGRE_LAW_LUGRE, &p, 0.1, 1e-3);
    assert_rel(e.zdot, 0.027888779658945095, 1e-12);
    assert_rel(e.F, 5.934099423507125, 1e-13);
    /* mirror image: v -> -v, z -> -z flips F and z' */
    lugre_friction_eval m = eval(LUGRE_LAW_LUGRE, &p, -0.1, -1e-3);
    assert_rel(m.zdot, -0.027888779658945095, 1e-12);
    assert_rel(m.F, -5.934099423507125, 1e-13);
}

/* F = sigma0 z + sigma1(v) z' + sigma2 v with sigma1(v) = sigma1 exp(-(v/vd)^2), by hand. */
static void test_sigma1_velocity_dependent(void **state)
{
    (void)state;
    const double pts[][2] = {{0.1, 1e-3}, {-0.25, -2e-3}, {0.6, 5e-4}, {-1.5, 1.9e-3}, {0.03, 0}};
    for (int vdcase = 0; vdcase < 3; vdcase++)
        for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
            lugre_params p = ref_paper(LUGRE_LAW_LUGRE);
            p.sigma2 = 0.2;
            p.vd = vdcase == 0 ? 0.0 : vdcase == 1 ? 0.3 : 1e-3;
            double v = pts[i][0], z = pts[i][1];
            double zdot = v - p.sigma0 * fabs(v) * z / g_ref(&p, v);
            double s1 = p.vd > 0 ? p.sigma1 * exp(-(v / p.vd) * (v / p.vd)) : p.sigma1;
            lugre_friction_eval e = eval(LUGRE_LAW_LUGRE, &p, v, z);
            assert_rel(e.zdot, zdot, 1e-12);
            double F = p.sigma0 * z + s1 * zdot + p.sigma2 * v;
            assert_close(e.F, F,
                         1e-12 * (fabs(p.sigma0 * z) + fabs(s1 * zdot) + fabs(p.sigma2 * v)));
        }
}

/* Dahl: Fss = Fc sgn(v) + sigma2 v; z' = v - sigma0 |v| z / Fc; Fs, vs and alpha play no part. */
static void test_dahl_law(void **state)
{
    (void)state;
    const lugre_law_ops *law = lugre_law(LUGRE_LAW_DAHL);
    lugre_params p = ref_paper(LUGRE_LAW_LUGRE);
    p.law = LUGRE_LAW_DAHL;
    p.sigma2 = 0.5;
    assert_rel(law->fss(&p, 0.1), 2.94 + 0.05, 1e-14);
    assert_rel(law->fss(&p, -2.0), -2.94 - 1.0, 1e-14);
    assert_rel(law->fss(&p, 1e-6), 2.94 + 5e-7, 1e-14);
    assert_close(law->fss(&p, 0.0), 0.0, 0.0);
    const double vs_[] = {-2.0, -0.1, -1e-3, 1e-3, 0.05, 0.3, 4.0};
    const double zs[] = {-2e-3, 0.0, 7e-4, 1.5e-3};
    for (size_t i = 0; i < sizeof vs_ / sizeof vs_[0]; i++) {
        double v = vs_[i];
        double zss = p.Fc * sgn(v) / p.sigma0;
        lugre_friction_eval e = eval(LUGRE_LAW_DAHL, &p, v, zss);
        assert_close(e.zdot, 0.0, 1e-13 * fabs(v));
        assert_rel(e.F, p.Fc * sgn(v) + p.sigma2 * v, 1e-12);
        for (size_t j = 0; j < sizeof zs / sizeof zs[0]; j++) {
            double z = zs[j];
            double zdot = v - p.sigma0 * fabs(v) * z / p.Fc;
            e = eval(LUGRE_LAW_DAHL, &p, v, z);
            assert_close(e.zdot, zdot, 1e-13 * (fabs(v) + fabs(p.sigma0 * v * z / p.Fc)));
            assert_close(e.F, p.sigma0 * z + p.sigma1 * zdot + p.sigma2 * v,
                         1e-12 * (fabs(p.sigma0 * z) + fabs(p.sigma1 * zdot) + fabs(v)));
            lugre_params q = p;
            q.Fs = 9.0;
            q.vs = 0.01;
            q.alpha = 2.0;
            lugre_friction_eval e2 = eval(LUGRE_LAW_DAHL, &q, v, z);
            assert_memory_equal(&e, &e2, sizeof e);
        }
    }
}

/* Static law: F = g(v) tanh(v/v_reg) + sigma2 v (no state); F -> Fss for |v| >> v_reg. */
static void test_static_law(void **state)
{
    (void)state;
    const lugre_law_ops *law = lugre_law(LUGRE_LAW_STATIC);
    for (int c = 0; c < 2; c++) {
        lugre_params p = c ? ref_canudas(LUGRE_LAW_LUGRE) : ref_paper(LUGRE_LAW_LUGRE);
        p.law = LUGRE_LAW_STATIC;
        p.sigma2 = 0.5;
        p.v_reg = c ? 1e-5 : 1e-3;
        /* closed form near v_reg (tanh(1) = 0.76159415595576489) */
        lugre_friction_eval e = eval(LUGRE_LAW_STATIC, &p, p.v_reg, 0.0);
        assert_rel(e.F, g_ref(&p, p.v_reg) * 0.76159415595576489 + p.sigma2 * p.v_reg, 1e-14);
        assert_close(e.zdot, 0.0, 0.0);
        e = eval(LUGRE_LAW_STATIC, &p, 0.0, 1e-3);
        assert_close(e.F, 0.0, 0.0);
        for (double r = 0.1; r < 1e4; r *= 1.7) {
            double v = r * p.v_reg;
            double fss = g_ref(&p, v) + p.sigma2 * v;
            e = eval(LUGRE_LAW_STATIC, &p, v, 0.0);
            lugre_friction_eval n = eval(LUGRE_LAW_STATIC, &p, -v, 5e-3); /* z is ignored */
            assert_rel(e.F, g_ref(&p, v) * tanh(r) + p.sigma2 * v, 1e-13);
            assert_rel(n.F, -e.F, 1e-15);
            /* |F - Fss| = g (1 - tanh r) <= 2 g e^(-2r) */
            assert_close(e.F, fss, 2.0 * g_ref(&p, v) * exp(-2.0 * r) + 1e-14 * fabs(fss));
            if (r > 20) {
                assert_rel(e.F, law->fss(&p, v), 1e-13);
                assert_rel(n.F, law->fss(&p, -v), 1e-13);
            }
            assert_close(e.zdot, 0.0, 0.0);
            assert_close(e.dF_dz, 0.0, 0.0);
            assert_close(e.dzdot_dv, 0.0, 0.0);
            assert_close(e.dzdot_dz, 0.0, 0.0);
        }
        assert_rel(law->fss(&p, 0.1), g_ref(&p, 0.1) + 0.05, 1e-14);
        assert_close(law->fss(&p, 0.0), 0.0, 0.0);
    }
}

/* The ops table: names, docs, has_state (lugre and dahl 1, static 0) and function pointers. */
static void test_law_table(void **state)
{
    (void)state;
    const int has_state[LUGRE_LAW_COUNT] = {1, 1, 0};
    for (int i = 0; i < LUGRE_LAW_COUNT; i++) {
        const lugre_law_ops *law = lugre_law((lugre_law_id)i);
        assert_non_null(law);
        assert_non_null(law->name);
        assert_non_null(law->doc);
        assert_non_null(law->eval);
        assert_non_null(law->fss);
        assert_int_equal(law->has_state, has_state[i]);
    }
    assert_null(lugre_law(LUGRE_LAW_COUNT));
}

/* Central differences of F and z' in v and z, step relative to the argument. */
typedef struct fd4 {
    double dF_dv, dF_dz, dzdot_dv, dzdot_dz;
} fd4;

/* FD steps: in v a fraction of |v| (never crossing v = 0), in z of its natural scale. */
static double fd_hv(double v)
{
    return 1e-4 * fabs(v);
}

static double fd_hz(const lugre_params *p, double z)
{
    return 1e-3 * fmax(fabs(z), p->Fs / p->sigma0);
}

static fd4 central_fd(lugre_law_id law, const lugre_params *p, double v, double z)
{
    double hv = fd_hv(v), hz = fd_hz(p, z);
    lugre_friction_eval vp = eval(law, p, v + hv, z), vm = eval(law, p, v - hv, z);
    lugre_friction_eval zp = eval(law, p, v, z + hz), zm = eval(law, p, v, z - hz);
    fd4 d;
    d.dF_dv = (vp.F - vm.F) / (2 * hv);
    d.dzdot_dv = (vp.zdot - vm.zdot) / (2 * hv);
    d.dF_dz = (zp.F - zm.F) / (2 * hz);
    d.dzdot_dz = (zp.zdot - zm.zdot) / (2 * hz);
    return d;
}

/* |an - fd| <= 1e-6 max(|an|, |fd|, floor) + noise: floor is the derivative's natural scale,
 * noise the rounding error of the difference quotient (16 eps of the terms summed, over h). */
static int close_fd(const char *what, double an, double fd, double floor_, double noise, double v,
                    double z, const lugre_params *p)
{
    double scale = fmax(fmax(fabs(an), fabs(fd)), floor_);
    if (fabs(an - fd) <= 1e-6 * scale + noise)
        return 1;
    print_error("%s at v = %.6g z = %.6g (alpha %g vd %g sigma0 %g): analytic %.12g, fd %.12g\n",
                what, v, z, p->alpha, p->vd, p->sigma0, an, fd);
    return 0;
}

static void check_partials(lugre_law_id law, const lugre_params *p, double v, double z)
{
    lugre_friction_eval e = eval(law, p, v, z);
    fd4 d = central_fd(law, p, v, z);
    double s1 = p->sigma1 > 0 ? p->sigma1 : 1.0;
    double zscale = fabs(v) + p->sigma0 * fabs(v * z) / p->Fc;
    double Fscale = p->sigma0 * fabs(z) + p->sigma1 * zscale + p->sigma2 * fabs(v);
    double ev = 16 * DBL_EPSILON / fd_hv(v), ez = 16 * DBL_EPSILON / fd_hz(p, z);
    int ok = close_fd("dF_dv", e.dF_dv, d.dF_dv, s1 * 1e-3 + p->sigma2, ev * Fscale, v, z, p);
    ok &= close_fd("dF_dz", e.dF_dz, d.dF_dz, p->sigma0 * 1e-3, ez * Fscale, v, z, p);
    ok &= close_fd("dzdot_dv", e.dzdot_dv, d.dzdot_dv, 1e-3, ev * zscale, v, z, p);
    ok &= close_fd("dzdot_dz", e.dzdot_dz, d.dzdot_dz, 1e-3 * p->sigma0 * fabs(v) / p->Fs,
                   ez * zscale, v, z, p);
    assert_true(ok);
}

/* LuGre partials vs central differences for alpha = 1, 2, 0.5 and vd = 0 and > 0, v != 0. */
static void test_lugre_partials_fd(void **state)
{
    (void)state;
    const double alphas[] = {1.0, 2.0, 0.5};
    const double vd_rel[] = {0.0, 3.0, 0.5}; /* vd in units of vs */
    const double vr[] = {-40.0, -12.0, -3.5, -1.0, -0.7, -0.2, -0.03, 0.03,
                         0.1,   0.5,   1.0,  1.3,  2.7,  8.0,  35.0}; /* v in units of vs */
    const double zr[] = {-1.2, -0.6, -0.1, 0.0, 0.25, 0.8, 1.0, 1.4}; /* z in units of Fs/sigma0 */
    for (int c = 0; c < 2; c++)
        for (size_t a = 0; a < 3; a++)
            for (size_t d = 0; d < 3; d++) {
                lugre_params p = c ? ref_canudas(LUGRE_LAW_LUGRE) : ref_paper(LUGRE_LAW_LUGRE);
                p.alpha = alphas[a];
                p.vd = vd_rel[d] * p.vs;
                p.sigma2 = c ? 0.4 : 0.25;
                for (size_t i = 0; i < sizeof vr / sizeof vr[0]; i++)
                    for (size_t j = 0; j < sizeof zr / sizeof zr[0]; j++)
                        check_partials(LUGRE_LAW_LUGRE, &p, vr[i] * p.vs, zr[j] * p.Fs / p.sigma0);
            }
}

/* Dahl and static partials vs central differences (static: only dF_dv is nonzero). */
static void test_dahl_static_partials_fd(void **state)
{
    (void)state;
    const double vr[] = {-20.0, -2.0, -0.5, -0.05, 0.02, 0.3, 1.0, 6.0, 40.0};
    const double zr[] = {-1.0, -0.3, 0.0, 0.5, 1.2};
    for (int c = 0; c < 2; c++)
        for (int vd = 0; vd < 2; vd++) {
            lugre_params p = c ? ref_canudas(LUGRE_LAW_LUGRE) : ref_paper(LUGRE_LAW_LUGRE);
            p.vd = vd ? 2.0 * p.vs : 0.0;
            p.sigma2 = 0.3;
            p.law = LUGRE_LAW_DAHL;
            for (size_t i = 0; i < sizeof vr / sizeof vr[0]; i++)
                for (size_t j = 0; j < sizeof zr / sizeof zr[0]; j++)
                    check_partials(LUGRE_LAW_DAHL, &p, vr[i] * p.vs, zr[j] * p.Fc / p.sigma0);
            p.law = LUGRE_LAW_STATIC;
            const double alphas[] = {1.0, 2.0, 0.5};
            for (size_t a = 0; a < 3; a++) {
                p.alpha = alphas[a];
                /* v in units of v_reg, through the tanh knee and the Stribeck dip */
                const double rr[] = {-300.0, -20.0, -2.0, -0.4, 0.05, 0.5, 1.0, 3.0, 60.0, 1000.0};
                for (size_t i = 0; i < sizeof rr / sizeof rr[0]; i++) {
                    double v = rr[i] * p.v_reg;
                    lugre_friction_eval e = eval(LUGRE_LAW_STATIC, &p, v, 0.0);
                    fd4 d = central_fd(LUGRE_LAW_STATIC, &p, v, 0.0);
                    double noise = 16 * DBL_EPSILON * (p.Fs + p.sigma2 * fabs(v)) / fd_hv(v);
                    assert_true(close_fd("static dF_dv", e.dF_dv, d.dF_dv, p.sigma2 + 1e-3, noise,
                                         v, 0.0, &p));
                    assert_close(e.dF_dz, 0.0, 0.0);
                    assert_close(d.dF_dz, 0.0, 0.0);
                }
            }
        }
}

/* v = 0 (sgn(0) = 0): z' = 0, F = sigma0 z for every z; partials are the symmetric derivatives. */
static void test_zero_velocity(void **state)
{
    (void)state;
    /* dzdot_dv = 1, dzdot_dz = 0, dF_dz = sigma0, dF_dv = sigma1 + sigma2 (static: Fs / v_reg) */
    const double zs[] = {-1.3, -0.7, -1e-2, 0.0, 1e-3, 0.4, 1.0, 1.5}; /* units of Fs/sigma0 */
    const double alphas[] = {0.5, 1.0, 2.0};
    for (int c = 0; c < 2; c++)
        for (size_t a = 0; a < 3; a++)
            for (int vd = 0; vd < 2; vd++) {
                lugre_params p = c ? ref_canudas(LUGRE_LAW_LUGRE) : ref_paper(LUGRE_LAW_LUGRE);
                p.alpha = alphas[a];
                p.vd = vd ? p.vs : 0.0;
                p.sigma2 = 0.3;
                for (int law = LUGRE_LAW_LUGRE; law <= LUGRE_LAW_DAHL; law++) {
                    for (size_t j = 0; j < sizeof zs / sizeof zs[0]; j++) {
                        double z = zs[j] * p.Fs / p.sigma0;
                        lugre_friction_eval e = eval((lugre_law_id)law, &p, 0.0, z);
                        assert_close(e.zdot, 0.0, 0.0);
                        assert_rel(e.F, p.sigma0 * z, 1e-15);
                        assert_rel(e.dzdot_dv, 1.0, 1e-15);
                        assert_close(e.dzdot_dz, 0.0, 0.0);
                        assert_rel(e.dF_dz, p.sigma0, 1e-15);
                        assert_rel(e.dF_dv, p.sigma1 + p.sigma2, 1e-14);
                        /* the symmetric difference quotient: |v| terms cancel exactly, and
                         * sigma1(h) = sigma1 (1 - (h/vd)^2 + ...) is off by 1e-8 */
                        double h = 1e-4 * p.vs;
                        lugre_friction_eval ep = eval((lugre_law_id)law, &p, h, z);
                        lugre_friction_eval em = eval((lugre_law_id)law, &p, -h, z);
                        assert_rel((ep.zdot - em.zdot) / (2 * h), e.dzdot_dv, 1e-6);
                        assert_rel((ep.F - em.F) / (2 * h), e.dF_dv, 1e-6);
                    }
                    assert_close(lugre_law((lugre_law_id)law)->fss(&p, 0.0), 0.0, 0.0);
                }
                lugre_friction_eval s = eval(LUGRE_LAW_STATIC, &p, 0.0, 1e-3);
                assert_close(s.F, 0.0, 0.0);
                assert_rel(s.dF_dv, p.Fs / p.v_reg + p.sigma2, 1e-14); /* g(0) tanh'(0)/v_reg */
                assert_close(lugre_law(LUGRE_LAW_STATIC)->fss(&p, 0.0), 0.0, 0.0);
            }
}

/* Reference: the ops contract: value() is the right-hand side's fast path and must give
 * exactly eval()'s F and z' (bitwise) for every law, with vd on and off, over many (v, z). */
static void test_value_matches_eval(void **state)
{
    (void)state;
    lugre_model m;
    lugre_model_default(&m);
    for (int vdon = 0; vdon < 2; vdon++) {
        m.p.vd = vdon ? 0.3 : 0.0;
        for (int law = 0; law < LUGRE_LAW_COUNT; law++) {
            const lugre_law_ops *ops = lugre_law((lugre_law_id)law);
            assert_non_null(ops->value);
            for (double v = -3.0; v <= 3.0; v += 0.37) {
                for (double z = -2e-3; z <= 2e-3; z += 7e-4) {
                    lugre_friction_eval fe;
                    double F, zdot;
                    ops->eval(&m.p, v, z, &fe);
                    ops->value(&m.p, v, z, &F, &zdot);
                    assert_memory_equal(&F, &fe.F, sizeof F);
                    assert_memory_equal(&zdot, &fe.zdot, sizeof zdot);
                }
            }
        }
    }
}

/* ---- cross-check against MuJoCo's LuGre ---------------------------------------------
 *
 * An independent implementation: MuJoCo (google-deepmind/mujoco, 2026) models LuGre friction
 * on its dcmotor actuator, lugre="sigma0 sigma1 F_C F_S v_S", with the Stribeck exponent
 * fixed at 2: g(v) = F_C + (F_S - F_C) exp(-(v/v_S)^2) (mj_lugreStribeck,
 * src/engine/engine_util_misc.c), dz/dt = v - sigma0 |v| z / g(v) (src/engine/engine_forward.c),
 * and its tests (test/engine/engine_forward_test.cc: LuGreExactIntegration, LuGreSteadyState,
 * LuGreBristleSpring) use sigma0 = 100, sigma1 = 1, F_C = 0.5, F_S = 0.7, v_S = 10, a
 * timestep h = 1e-3 and z0 = 0.002 at v = 0.5. MuJoCo integrates z exactly at held v:
 * z(h) = e^(a h) z0 + (e^(a h) - 1) / a v with a = -sigma0 |v| / g(v). The numbers below are
 * those, printed to 10 decimals; each is checked against its closed form to 1e-12 relative,
 * and against the printed value to half a unit of its last digit. (The printed z(h) and
 * g / sigma0 are themselves only 3.6e-9 and 6.4e-9 relative from the exact values: 10
 * decimals of a number of size 2e-3 carry 8 significant digits.) */

static lugre_params mujoco_params(void)
{
    lugre_params p = ref_paper(LUGRE_LAW_LUGRE);
    p.sigma0 = 100, p.sigma1 = 1, p.sigma2 = 0;
    p.Fc = 0.5, p.Fs = 0.7, p.vs = 10, p.alpha = 2, p.vd = 0;
    return p;
}

/* z' of the law at held v from z0 over h, by classical RK4 in n substeps */
static double integrate_held_v(const lugre_params *p, double v, double z0, double h, int n)
{
    const lugre_law_ops *ops = lugre_law(LUGRE_LAW_LUGRE);
    double z = z0, dt = h / n, F, k1, k2, k3, k4;
    for (int i = 0; i < n; i++) {
        ops->value(p, v, z, &F, &k1);
        ops->value(p, v, z + 0.5 * dt * k1, &F, &k2);
        ops->value(p, v, z + 0.5 * dt * k2, &F, &k3);
        ops->value(p, v, z + dt * k3, &F, &k4);
        z += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    return z;
}

static void test_mujoco_cross_check(void **state)
{
    (void)state;
    lugre_params p = mujoco_params();
    const double v = 0.5, z0 = 0.002, h = 1e-3;
    /* g(0.5) = 0.6995006245 */
    double g = lugre_g(&p, v);
    assert_rel(g, 0.5 + 0.2 * exp(-0.0025), 1e-12);
    assert_close(g, 0.6995006245, 0.5e-10);
    /* held at v = 0.5 from z0 = 0.002 for h: z = 0.0023445790 (MuJoCo's exact step) */
    double a = -p.sigma0 * fabs(v) / g;
    double z_exact = exp(a * h) * z0 + (exp(a * h) - 1) / a * v;
    double z = integrate_held_v(&p, v, z0, h, 1000);
    assert_rel(z, z_exact, 1e-12);
    assert_close(z, 0.0023445790, 0.5e-10);
    /* steady state z = g / sigma0 = 0.0069950062: z' vanishes there, and integrating at held v
     * for 1 s (71 time constants) arrives there */
    double zss = g / p.sigma0;
    assert_close(zss, 0.0069950062, 0.5e-10);
    lugre_friction_eval e = eval(LUGRE_LAW_LUGRE, &p, v, zss);
    assert_close(e.zdot, 0.0, 1e-15);
    assert_rel(e.F, g, 1e-12); /* the steady-state friction is g(v) (sigma2 = 0) */
    assert_rel(lugre_law(LUGRE_LAW_LUGRE)->fss(&p, v), g, 1e-12);
    assert_rel(integrate_held_v(&p, v, z0, 1.0, 100000), zss, 1e-12);
    /* at z = 0.01, v = 0 the bristle force is sigma0 z = 1.0 (z' = 0 there) */
    e = eval(LUGRE_LAW_LUGRE, &p, 0.0, 0.01);
    assert_rel(e.F, 1.0, 1e-12);
    assert_close(e.zdot, 0.0, 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_g_hand_values),
        cmocka_unit_test(test_g_limits),
        cmocka_unit_test(test_lugre_fss_hand_values),
        cmocka_unit_test(test_lugre_steady_state),
        cmocka_unit_test(test_lugre_eval_hand_value),
        cmocka_unit_test(test_sigma1_velocity_dependent),
        cmocka_unit_test(test_dahl_law),
        cmocka_unit_test(test_static_law),
        cmocka_unit_test(test_law_table),
        cmocka_unit_test(test_lugre_partials_fd),
        cmocka_unit_test(test_dahl_static_partials_fd),
        cmocka_unit_test(test_zero_velocity),
        cmocka_unit_test(test_value_matches_eval),
        cmocka_unit_test(test_mujoco_cross_check),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
