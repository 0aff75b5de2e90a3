/* test_paper.c: the paper's claims, one by one, under its own equations (docs/paper-claims.md).
 *
 * Each test runs a preset and checks the outcome against the paper's number where the claim
 * holds, and against an independent estimate from mechanics where it does not; nothing here
 * is tuned. The estimates: over a limit cycle l is periodic, so the mean velocity is vp; a slip
 * is half an oscillation of the mass on the spring, pi sqrt(m/k); at breakaway the spring
 * holds Fs while sliding friction is near Fc, so the velocity oscillates about vp with
 * amplitude sqrt(vp^2 + ((Fs - Fc) / sqrt(k m))^2). */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "lugre/sim.h"

/* Runs preset for T seconds at dt = 0.01 with BDF at rtol 1e-8; returns metrics and final. */
static void s_run(const char *preset, double T, lugre_metrics *m, lugre_state *final,
                  lugre_params *p, lugre_inputs *in)
{
    lugre_model model;
    char err[256];
    assert_int_equal(lugre_model_preset(&model, preset, err, sizeof err), LUGRE_OK);
    lugre_solver_opts o;
    lugre_solver_opts_default(&o);
    o.rtol = 1e-8;
    o.atol = 1e-12;
    lugre_sim *s = NULL;
    assert_int_equal(lugre_sim_new(&s, &model, &o, err, sizeof err), LUGRE_OK);
    lugre_step_out out;
    long n = lround(T / o.dt);
    for (long i = 0; i < n; i++) {
        int rc = lugre_sim_step(s, &out, err, sizeof err);
        if (rc != LUGRE_OK)
            fail_msg("%s: step %ld: %s", preset, i, err);
    }
    lugre_sim_metrics(s, m);
    lugre_sim_state(s, final);
    if (p)
        *p = *lugre_sim_params(s);
    if (in)
        *in = *lugre_sim_inputs(s);
    lugre_sim_destroy(&s);
    print_message("%-18s cycles=%llu period=%.4f stick=%.4f slip=%.4f peak_v=%.4f mean_v=%.4f "
                  "max_l=%.4f\n",
                  preset, (unsigned long long)m->cycles, m->period, m->stick_time, m->slip_time,
                  m->peak_velocity, m->mean_velocity, m->max_elongation);
}

static double s_peak_estimate(const lugre_params *p, double vp)
{
    double a = (p->Fs - p->Fc) / sqrt(p->k * p->m);
    return vp + sqrt(vp * vp + a * a);
}

/* Figure 4: "all four curves are periodic, and period is 4.75 s" (holds within 1%). */
static void fig4_period(void **st)
{
    (void)st;
    lugre_metrics m;
    lugre_state f;
    lugre_params p;
    lugre_inputs in;
    s_run("paper-fig4", 100, &m, &f, &p, &in);
    assert_true(m.cycles >= 19);
    assert_true(fabs(m.period - 4.75) / 4.75 < 0.01);
    assert_true(fabs(m.mean_velocity - in.vp) / in.vp < 0.03);
    assert_true(fabs(m.peak_velocity - s_peak_estimate(&p, in.vp)) / m.peak_velocity < 0.05);
}

/* Figure 5a/6a: sigma2 = 0.2 keeps a limit cycle (holds): still cycling after 200 s. */
static void sigma2_02_limit_cycle(void **st)
{
    (void)st;
    lugre_metrics m;
    lugre_state f;
    s_run("paper-sigma2-0.2", 200, &m, &f, NULL, NULL);
    assert_true(m.cycles >= 40);
    assert_true(isfinite(m.period));
}

/* Figure 5b/6b: sigma2 = 0.5: no limit cycle, an overshoot, then steady sliding (holds). */
static void sigma2_05_no_cycle(void **st)
{
    (void)st;
    lugre_metrics m;
    lugre_state f;
    lugre_inputs in;
    s_run("paper-sigma2-0.5", 200, &m, &f, NULL, &in);
    assert_int_equal(m.breakaways, 1);
    assert_int_equal(m.cycles, 0);
    assert_true(isnan(m.period));
    assert_true(m.peak_velocity > 1.2 * in.vp); /* under-damped: overshoot */
    assert_true(fabs(f.v - in.vp) < 1e-3);
}

/* sigma2 = 2 sqrt 2 = 2 sqrt(k m): "the velocity gets into a constant value without any
 * overshoot" (holds): v never exceeds vp, and the slow sliding modes are real. */
static void sigma2_critical_no_overshoot(void **st)
{
    (void)st;
    lugre_metrics m;
    lugre_state f;
    lugre_params p;
    lugre_inputs in;
    s_run("paper-sigma2-crit", 100, &m, &f, &p, &in);
    assert_true(fabs(p.sigma2 - lugre_critical_damping(&p)) < 1e-12);
    assert_int_equal(m.breakaways, 1);
    assert_true(m.peak_velocity <= in.vp * (1 + 1e-6));
    assert_true(fabs(f.v - in.vp) < 1e-6);
    lugre_complex ev[LUGRE_NSTATE];
    assert_int_equal(lugre_eigenvalues(&p, &in, &f, ev), LUGRE_OK);
    for (int i = 0; i < LUGRE_NSTATE; i++)
        assert_true(fabs(ev[i].im) <= 1e-3 * fabs(ev[i].re) + 1e-9);
}

/* vp = 0.2: "the velocity of mass remain zero for 14.3 s then only move 1 s". The rest time
 * holds (within 3%); the 1 s does not: a slip lasts about half a spring-mass period. */
static void vp_slow_dwell(void **st)
{
    (void)st;
    lugre_metrics m;
    lugre_state f;
    lugre_params p;
    s_run("paper-vp-0.2", 200, &m, &f, &p, NULL);
    assert_true(m.cycles >= 10);
    assert_true(fabs(m.stick_time - 14.3) / 14.3 < 0.03);
    double half_period = acos(-1.0) * sqrt(p.m / p.k);
    assert_true(fabs(m.slip_time - half_period) / half_period < 0.10);
    assert_true(m.slip_time > 1.5); /* the paper's "1 s" is not what its equations give */
}

/* k = 0.5 vs 8: "only change 1 to velocity"; the peak velocity changes by about 2.2 and the
 * mean by under 0.1, each as the estimates above predict; l changes about tenfold (holds). */
static void spring_stiffness(void **st)
{
    (void)st;
    lugre_metrics soft, stiff;
    lugre_state f;
    lugre_params ps, pk;
    lugre_inputs in;
    s_run("paper-k-0.5", 200, &soft, &f, &ps, &in);
    s_run("paper-k-8", 200, &stiff, &f, &pk, NULL);
    assert_true(fabs(soft.peak_velocity - s_peak_estimate(&ps, in.vp)) / soft.peak_velocity < 0.05);
    assert_true(fabs(stiff.peak_velocity - s_peak_estimate(&pk, in.vp)) / stiff.peak_velocity <
                0.05);
    double dpeak = soft.peak_velocity - stiff.peak_velocity;
    assert_true(dpeak > 1.8 && dpeak < 2.6);
    assert_true(fabs(soft.mean_velocity - stiff.mean_velocity) < 0.1);
    assert_true(soft.max_elongation > 8 * stiff.max_elongation);
    assert_true(soft.period > 4 * stiff.period);
}

/* Eq. 12 as printed (s^3 + s ((sigma1+sigma2)/m + (sigma0+k)/m)) is not det(sI - J) of eq. 11;
 * the corrected polynomial has the damping on s^2. Checked against J of eq. 11 by hand. */
static void eq12_corrected(void **st)
{
    (void)st;
    lugre_model model;
    char err[128];
    assert_int_equal(lugre_model_preset(&model, "paper-fig4", err, sizeof err), LUGRE_OK);
    double c[4];
    lugre_charpoly_origin(&model.p, c);
    /* det(sI - J11), J11 = [[0,-1,0],[k/m,-(s1+s2)/m,-s0/m],[0,1,0]], at s = 2 and s = 3
     * (at s = 1, s^2 = s and the two forms coincide) */
    for (double s = 2; s <= 3; s += 1) {
        double k = model.p.k, m = model.p.m, d = (model.p.sigma1 + model.p.sigma2) / m;
        double det = s * ((s + d) * s + model.p.sigma0 / m) + (k / m) * s;
        double poly = ((c[0] * s + c[1]) * s + c[2]) * s + c[3];
        assert_true(fabs(det - poly) <= 1e-12 * fabs(det));
        double printed = s * s * s + s * (d + (model.p.sigma0 + k) / m);
        assert_true(fabs(printed - det) > 1.0); /* the printed form is a different polynomial */
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fig4_period),        cmocka_unit_test(sigma2_02_limit_cycle),
        cmocka_unit_test(sigma2_05_no_cycle), cmocka_unit_test(sigma2_critical_no_overshoot),
        cmocka_unit_test(vp_slow_dwell),      cmocka_unit_test(spring_stiffness),
        cmocka_unit_test(eq12_corrected),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
