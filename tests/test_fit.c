/* test_fit.c: the fitting engine (fit/) and the sensitivities under it (sim/plant_sens.c,
 * sim/sensitivity.c). Synthetic traces are made here with the simulator from known
 * parameters, with seeded Gaussian noise on the measured x, v, l (z and F not measured):
 * the fit must reach the noise floor, recover the parameters within their standard errors,
 * converge from a start 30 % away, and say which parameter a trace cannot determine. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fit.h"
#include "sensitivity.h"

/* ---- helpers ----------------------------------------------------------------------------- */

static uint64_t s_rng = 1;
static double s_uniform(void)
{
    s_rng = s_rng * 6364136223846793005ULL + 1442695040888963407ULL;
    return ((double)(s_rng >> 11) + 0.5) / 9007199254740992.0;
}
static double s_gauss(void)
{
    return sqrt(-2 * log(s_uniform())) * cos(6.283185307179586 * s_uniform());
}

static const double s_noise[3] = {1e-3, 1e-2, 1e-3}; /* x [m], v [m/s], l [m] */

/* The simulator's trace of preset over [0, T] at dt with noise on x, v, l. */
static void s_synth(const lugre_model *m, double T, double dt, uint64_t seed, lugri_trace *tr)
{
    s_rng = seed;
    char err[256];
    lugre_solver_opts o;
    lugre_solver_opts_default(&o);
    o.dt = dt;
    o.rtol = 1e-10;
    o.atol = 1e-12;
    lugre_sim *s = NULL;
    assert_int_equal(lugre_sim_new(&s, m, &o, err, sizeof err), LUGRE_OK);
    size_t n = (size_t)llround(T / dt) + 1;
    memset(tr, 0, sizeof *tr);
    tr->n = n;
    tr->t = malloc(n * sizeof(double));
    int cols[3] = {LUGRI_FC_X, LUGRI_FC_V, LUGRI_FC_L};
    for (int k = 0; k < 3; k++)
        tr->col[cols[k]] = malloc(n * sizeof(double));
    lugre_state st = m->x0;
    for (size_t i = 0; i < n; i++) {
        if (i > 0) {
            lugre_step_out so;
            assert_int_equal(lugre_sim_step(s, &so, err, sizeof err), LUGRE_OK);
            st = so.s;
        }
        tr->t[i] = (double)i * dt;
        tr->col[LUGRI_FC_X][i] = st.x + s_noise[0] * s_gauss();
        tr->col[LUGRI_FC_V][i] = st.v + s_noise[1] * s_gauss();
        tr->col[LUGRI_FC_L][i] = st.l + s_noise[2] * s_gauss();
    }
    lugre_sim_destroy(&s);
}

static void s_spec(lugri_fit_spec *sp, const lugre_model *truth, const char *const *names,
                   const double *factor, int np)
{
    memset(sp, 0, sizeof *sp);
    sp->model = *truth;
    sp->np = np;
    for (int j = 0; j < np; j++) {
        sp->free[j] = lugri_fit_param_find(names[j]);
        assert_true(sp->free[j] >= 0);
        double v = lugri_fit_param_get(&truth->p, sp->free[j]) * factor[j];
        lugri_sens_param_set(&sp->model.p, (lugri_sens_param)sp->free[j], v);
        lugri_fit_default_bounds(sp->free[j], v, &sp->lo[j], &sp->hi[j]);
    }
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        sp->weight[c] = -1;
}

static void s_print(const lugri_fit_spec *sp, const lugri_fit_result *r, const lugre_model *t)
{
    printf("  %-7s %12s %10s %12s %12s %s\n", "param", "estimate", "stderr", "start", "true",
           "error/stderr");
    for (int j = 0; j < r->np; j++) {
        double tv = lugri_fit_param_get(&t->p, sp->free[j]);
        printf("  %-7s %12.6g %10.3g %12.6g %12.6g %+.2f%s\n", lugri_fit_param_name(sp->free[j]),
               r->value[j], r->stderr_[j], r->start[j], tv, (r->value[j] - tv) / r->stderr_[j],
               r->determined[j] ? "" : " undetermined");
    }
    printf("  rms x %.4g v %.4g l %.4g (noise estimated %.4g %.4g %.4g, true %g %g %g)\n",
           r->rms[0], r->rms[1], r->rms[2], r->noise[0], r->noise[1], r->noise[2], s_noise[0],
           s_noise[1], s_noise[2]);
    printf("  cost %.4g, %s (%s), %d iterations, %d model runs, %.2f s\n", r->cost,
           r->converged ? "converged" : "not converged", r->reason, r->iterations, r->evaluations,
           r->seconds);
}

/* ---- sensitivities ----------------------------------------------------------------------- */

/* p df/dp of plant_sens.c against central differences of the right-hand side */
static void test_dfdp_matches_differences(void **state)
{
    (void)state;
    lugre_model m;
    lugre_model_default(&m);
    m.p.sigma2 = 0.3;
    m.p.vd = 0.5;
    m.p.alpha = 1.7;
    const double ys[3][LUGRE_NSTATE] = {
        {0.1, 1.2, 0.35, 1.1e-3}, {0.5, 2.0, -0.02, -4e-4}, {1.0, 0.4, 2.5, 2e-3}};
    for (int law = 0; law < 2; law++) {
        m.p.law = (lugre_law_id)law;
        for (int w = 0; w < LUGRI_SP_COUNT; w++)
            for (int k = 0; k < 3; k++) {
                double d[LUGRE_NSTATE];
                lugri_plant_dfdlogp(&m.p, &m.in, ys[k], (lugri_sens_param)w, d);
                double dF = lugri_plant_force_dlogp(&m.p, ys[k], (lugri_sens_param)w);
                double p0 = lugri_sens_param_get(&m.p, (lugri_sens_param)w);
                double h = 1e-6 * p0;
                lugre_params a = m.p, b = m.p;
                lugri_sens_param_set(&a, (lugri_sens_param)w, p0 + h);
                lugri_sens_param_set(&b, (lugri_sens_param)w, p0 - h);
                double fa[LUGRE_NSTATE], fb[LUGRE_NSTATE];
                lugre_plant_rhs(&a, &m.in, ys[k], fa);
                lugre_plant_rhs(&b, &m.in, ys[k], fb);
                for (int i = 0; i < LUGRE_NSTATE; i++) {
                    double num = (fa[i] - fb[i]) / (2 * h) * p0;
                    assert_true(fabs(num - d[i]) <= 1e-6 * (1 + fabs(num)));
                }
                lugre_state sa, sb;
                lugre_state_from_array(ys[k], &sa);
                sb = sa;
                lugre_outputs oa, ob;
                lugre_plant_outputs(&a, &m.in, &sa, &oa);
                lugre_plant_outputs(&b, &m.in, &sb, &ob);
                double numF = (oa.F - ob.F) / (2 * h) * p0;
                assert_true(fabs(numF - dF) <= 1e-6 * (1 + fabs(numF)));
            }
    }
}

/* the sensitivities' solution against central differences of whole runs (a slip included) */
static void test_sensitivities_match_runs(void **state)
{
    (void)state;
    lugre_model m;
    lugre_model_default(&m);
    m.p.sigma2 = 0.2;
    const lugri_sens_param which[3] = {LUGRI_SP_FC, LUGRI_SP_SIGMA1, LUGRI_SP_VS};
    char err[256];
    lugri_sens *s = NULL, *plain = NULL;
    lugri_sens_opts o = {.rtol = 1e-10, .atol = 1e-13, .rtol_s = 1e-9};
    assert_int_equal(lugri_sens_new(&s, 3, which, &o, err, sizeof err), LUGRE_OK);
    o.no_sensitivities = 1;
    assert_int_equal(lugri_sens_new(&plain, 3, which, &o, err, sizeof err), LUGRE_OK);
    double y0[LUGRE_NSTATE] = {0};
    const double tend = 2.5; /* past the first breakaway (about 1.5 s) */
    assert_int_equal(lugri_sens_start(s, &m.p, &m.in, 0, y0, err, sizeof err), LUGRE_OK);
    double y[LUGRE_NSTATE], S[3 * LUGRE_NSTATE];
    assert_int_equal(lugri_sens_advance(s, tend, y, S, NULL, NULL, err, sizeof err), LUGRE_OK);
    for (int j = 0; j < 3; j++) {
        double ya[LUGRE_NSTATE], yb[LUGRE_NSTATE];
        double p0 = lugri_sens_param_get(&m.p, which[j]), h = 1e-5;
        lugre_params a = m.p, b = m.p;
        lugri_sens_param_set(&a, which[j], p0 * exp(h));
        lugri_sens_param_set(&b, which[j], p0 * exp(-h));
        assert_int_equal(lugri_sens_start(plain, &a, &m.in, 0, y0, err, sizeof err), LUGRE_OK);
        assert_int_equal(lugri_sens_advance(plain, tend, ya, NULL, NULL, NULL, err, sizeof err),
                         LUGRE_OK);
        assert_int_equal(lugri_sens_start(plain, &b, &m.in, 0, y0, err, sizeof err), LUGRE_OK);
        assert_int_equal(lugri_sens_advance(plain, tend, yb, NULL, NULL, NULL, err, sizeof err),
                         LUGRE_OK);
        double peak = 0;
        for (int i = 0; i < LUGRE_NSTATE; i++)
            peak = fmax(peak, fabs(S[j * LUGRE_NSTATE + i]));
        for (int i = 0; i < 3; i++) { /* x, l, v (z is 1e-3 in size; its own scale below) */
            double num = (ya[i] - yb[i]) / (2 * h);
            /* 2 % of the column's peak: the sensitivity equations cross the kinks of |v| at
             * the stick without jump conditions (measured: 1.5 % for sigma1 on v) */
            if (!(fabs(num - S[j * LUGRE_NSTATE + i]) <= 2e-2 * peak + 1e-6))
                fail_msg("param %d state %d: sensitivity %.9g, differences %.9g", j, i,
                         S[j * LUGRE_NSTATE + i], num);
        }
    }
    lugri_sens_destroy(&s);
    lugri_sens_destroy(&plain);
}

/* ---- trace input ------------------------------------------------------------------------- */

static void s_bad(const char *text, const char *want)
{
    lugri_trace tr;
    char err[256] = "";
    assert_int_equal(lugri_trace_parse(text, strlen(text), &tr, err, sizeof err), LUGRE_EINVAL);
    if (!strstr(err, want))
        fail_msg("'%s': error '%s' lacks '%s'", text, err, want);
}

static void test_trace_bad_inputs(void **state)
{
    (void)state;
    s_bad("x,v\n1,2\n3,4\n5,6\n", "no column t");
    s_bad("t,x\n0,1\n0.1,abc\n0.2,3\n", "not a number");
    s_bad("t,x\n0,1\n0.1,nan\n0.2,3\n", "not finite");
    s_bad("t,x\n0,1\n0.2,2\n0.1,3\n", "does not increase");
    s_bad("t,x\n0,1\n0.1,2\n0.1,3\n", "does not increase");
    s_bad("t,x,v\n0,1,2\n0.1,2\n0.2,3,4\n", "2 cells, the header has 3");
    s_bad("t,x\n0,1\n0.1,2,7\n0.2,3\n", "more cells");
    s_bad("t,x\n0,1\n0.1,\n0.2,3\n", "empty cell");
    s_bad("t,x,q\n0,1,2\n", "unknown column 'q'");
    s_bad("t,vp\n0,1\n0.1,1\n0.2,1\n", "no measured column");
    s_bad("t,x\n0,1\n", "at least 3");
    s_bad("", "empty");
    /* the header of lugre simulate --csv --units reads */
    const char *ok = "t[s],x[m],v[m/s],z[m],l[m],F[N],vp[m/s],u[N]\n0,0,0,0,0,0,2,0\n"
                     "0.01,0,0,0,0.02,0,2,0\n0.02,0,0,0,0.04,0,2,0\n";
    lugri_trace tr;
    char err[256];
    assert_int_equal(lugri_trace_parse(ok, strlen(ok), &tr, err, sizeof err), LUGRE_OK);
    assert_int_equal(tr.n, 3);
    assert_non_null(tr.col[LUGRI_FC_F]);
    assert_non_null(tr.vp);
    lugri_trace_free(&tr);
}

static void test_spec_bad_inputs(void **state)
{
    (void)state;
    lugre_model m;
    lugre_model_default(&m);
    lugri_trace tr;
    s_synth(&m, 1.0, 0.01, 3, &tr);
    const char *names[1] = {"sigma0"};
    double one[1] = {1.0};
    lugri_fit_spec sp;
    lugri_fit_result r;
    char err[256];
    s_spec(&sp, &m, names, one, 1);
    sp.lo[0] = 3000, sp.hi[0] = 4000; /* the start 2900 outside */
    assert_int_equal(lugri_fit_run(&tr, &sp, &r, err, sizeof err), LUGRE_EINVAL);
    assert_non_null(strstr(err, "exclude the start"));
    s_spec(&sp, &m, names, one, 1);
    sp.free[0] = lugri_fit_param_find("sigma2"); /* starts at 0: no log scale */
    assert_int_equal(lugri_fit_run(&tr, &sp, &r, err, sizeof err), LUGRE_EINVAL);
    assert_non_null(strstr(err, "must start above 0"));
    assert_int_equal(lugri_fit_param_find("v_reg"), -1);
    assert_int_equal(lugri_fit_param_find("nonsense"), -1);
    lugri_trace_free(&tr);
}

/* ---- the dynamic fit --------------------------------------------------------------------- */

static void s_check_recovery(const lugri_fit_spec *sp, const lugri_fit_result *r,
                             const lugre_model *truth)
{
    assert_true(r->converged);
    /* the noise floor: the cost per degree of freedom near 1, each rms near the noise */
    assert_true(r->cost > 0.8 && r->cost < 1.2);
    for (int k = 0; k < 3; k++) {
        int c = (int[]){LUGRI_FC_X, LUGRI_FC_V, LUGRI_FC_L}[k];
        assert_true(fabs(r->rms[c] / s_noise[k] - 1) < 0.1);
        assert_true(fabs(r->noise[c] / s_noise[k] - 1) < 0.15);
    }
    for (int j = 0; j < r->np; j++) {
        double tv = lugri_fit_param_get(&truth->p, sp->free[j]);
        assert_true(r->determined[j]);
        /* the standard error covers the true error (4 sigma: six parameters, one seed) */
        assert_true(fabs(r->value[j] - tv) < 4 * r->stderr_[j]);
        assert_true(r->stderr_[j] < 0.05 * tv);
    }
}

/* four parameters from 8 s of stick-slip, the start 20-50 % away */
static void test_fit_recovers_from_far_start(void **state)
{
    (void)state;
    lugre_model truth;
    char err[256];
    assert_int_equal(lugre_model_preset(&truth, "paper-sigma2-0.2", err, sizeof err), LUGRE_OK);
    lugri_trace tr;
    s_synth(&truth, 8.0, 0.01, 11, &tr);
    const char *names[4] = {"Fc", "Fs", "sigma2", "sigma1"};
    const double factor[4] = {1.3, 1 / 1.2, 1.5, 0.7};
    lugri_fit_spec sp;
    s_spec(&sp, &truth, names, factor, 4);
    sp.starts = 4;
    lugri_fit_result r;
    assert_int_equal(lugri_fit_run(&tr, &sp, &r, err, sizeof err), LUGRE_OK);
    printf("four parameters, 8 s, start 20-50 %% away:\n");
    s_print(&sp, &r, &truth);
    s_check_recovery(&sp, &r, &truth);
    lugri_trace_free(&tr);
}

/* the six of the standard procedure from the 20 s, four-cycle trace (docs/fit.md's example) */
static void test_fit_six_parameters(void **state)
{
    (void)state;
    lugre_model truth;
    char err[256];
    assert_int_equal(lugre_model_preset(&truth, "paper-sigma2-0.2", err, sizeof err), LUGRE_OK);
    lugri_trace tr;
    s_synth(&truth, 20.0, 0.01, 7, &tr);
    const char *names[6] = {"Fc", "Fs", "vs", "sigma2", "sigma0", "sigma1"};
    const double factor[6] = {1.3, 1 / 1.3, 1.3, 1.3, 1 / 1.3, 1.3};
    lugri_fit_spec sp;
    s_spec(&sp, &truth, names, factor, 6);
    lugri_fit_result r;
    assert_int_equal(lugri_fit_run(&tr, &sp, &r, err, sizeof err), LUGRE_OK);
    printf("six parameters, 20 s, start 30 %% away:\n");
    s_print(&sp, &r, &truth);
    s_check_recovery(&sp, &r, &truth);
    lugri_trace_free(&tr);
}

/* a trace that holds only the stick (no sliding) cannot tell vs: said, by name */
static void test_fit_says_vs_undetermined(void **state)
{
    (void)state;
    lugre_model truth;
    char err[256];
    assert_int_equal(lugre_model_preset(&truth, "paper-sigma2-0.2", err, sizeof err), LUGRE_OK);
    lugri_trace tr;
    s_synth(&truth, 1.2, 0.01, 5, &tr); /* the first breakaway is at about 1.5 s */
    const char *names[2] = {"sigma0", "vs"};
    const double factor[2] = {1.2, 1.3};
    lugri_fit_spec sp;
    s_spec(&sp, &truth, names, factor, 2);
    sp.starts = 2;
    sp.stages = 1; /* no slip to grow towards */
    lugri_fit_result r;
    assert_int_equal(lugri_fit_run(&tr, &sp, &r, err, sizeof err), LUGRE_OK);
    printf("sigma0 and vs from the stick alone:\n");
    s_print(&sp, &r, &truth);
    assert_true(r.determined[0]);  /* the stick's stiffness shows in x */
    assert_false(r.determined[1]); /* vs does not */
    lugri_trace_free(&tr);
}

/* ---- the static fit ---------------------------------------------------------------------- */

static void test_stribeck_recovers_static_parameters(void **state)
{
    (void)state;
    lugre_model truth;
    lugre_model_default(&truth);
    truth.p.sigma2 = 0.4;
    truth.p.alpha = 1.0;
    s_rng = 99;
    lugri_curve c = {.n = 50};
    c.v = malloc(c.n * sizeof(double));
    c.F = malloc(c.n * sizeof(double));
    for (size_t i = 0; i < 25; i++) { /* 5 mm/s to 3 m/s, log spaced, both directions */
        double v = 0.005 * pow(3.0 / 0.005, (double)i / 24);
        for (int sgn = 0; sgn < 2; sgn++) {
            double vv = sgn ? -v : v;
            c.v[2 * i + (size_t)sgn] = vv;
            c.F[2 * i + (size_t)sgn] =
                lugre_law(LUGRE_LAW_LUGRE)->fss(&truth.p, vv) + 0.01 * truth.p.Fc * s_gauss();
        }
    }
    lugre_params start = truth.p;
    start.Fc *= 1.3, start.Fs *= 0.8, start.vs *= 2.0, start.sigma2 = 0.1;
    int all[LUGRI_STRIBECK_NP] = {1, 1, 1, 1, 1};
    lugri_stribeck_result r;
    char err[256];
    assert_int_equal(lugri_stribeck_fit(&c, &start, all, &r, err, sizeof err), LUGRE_OK);
    const double tv[LUGRI_STRIBECK_NP] = {truth.p.Fc, truth.p.Fs, truth.p.vs, truth.p.alpha,
                                          truth.p.sigma2};
    printf("Stribeck curve, 50 points, noise 1 %% of Fc:\n");
    for (int i = 0; i < LUGRI_STRIBECK_NP; i++) {
        printf("  %-7s %10.5g +- %8.3g (true %g)\n", lugri_stribeck_names[i], r.value[i],
               r.stderr_[i], tv[i]);
        assert_true(r.determined[i]);
        assert_true(fabs(r.value[i] - tv[i]) < 4 * r.stderr_[i]);
    }
    assert_true(r.converged);
    assert_true(fabs(r.value[0] / tv[0] - 1) < 0.02); /* Fc */
    assert_true(fabs(r.value[1] / tv[1] - 1) < 0.02); /* Fs */
    assert_true(fabs(r.value[2] / tv[2] - 1) < 0.15); /* vs, the weakest */
    assert_true(fabs(r.rms / (0.01 * truth.p.Fc) - 1) < 0.3);
    lugri_curve_free(&c);
}

int main(int argc, char **argv)
{
    /* "slow" runs only the 20 s six-parameter fit (its own ctest entry) */
    if (argc > 1 && strcmp(argv[1], "slow") == 0) {
        const struct CMUnitTest slow[] = {cmocka_unit_test(test_fit_six_parameters)};
        return cmocka_run_group_tests(slow, NULL, NULL);
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dfdp_matches_differences),
        cmocka_unit_test(test_sensitivities_match_runs),
        cmocka_unit_test(test_trace_bad_inputs),
        cmocka_unit_test(test_spec_bad_inputs),
        cmocka_unit_test(test_fit_recovers_from_far_start),
        cmocka_unit_test(test_fit_says_vs_undetermined),
        cmocka_unit_test(test_stribeck_recovers_static_parameters),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
