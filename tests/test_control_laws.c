/* test_control_laws.c: the controllers' laws (client/controllers/), pure functions, against
 * a tiny plant integrated here: the core's right-hand side (lugre_plant_rhs) under classical
 * RK4 at a fixed substep far below every stability limit, inputs held over each control step
 * as the server holds them. No server, no sockets: this is the control engineering alone. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "control.h"
#include "dwell_law.h"
#include "observer.h"
#include "position_law.h"
#include "stations.h"
#include "stats.h"

/* ---- the in-test plant ------------------------------------------------------------------ */

typedef struct plant {
    lugre_params p;
    double y[LUGRE_NSTATE]; /* x, l, v, z */
    double t;
    double h;            /* RK4 substep */
    unsigned breakaways; /* |v| rising through the stick threshold, sampled per substep */
    int sticking;
} plant;

static void plant_init(plant *pl, const char *preset)
{
    lugre_model m;
    char err[128];
    assert_int_equal(lugre_model_preset(&m, preset, err, sizeof err), LUGRE_OK);
    memset(pl, 0, sizeof *pl);
    pl->p = m.p;
    /* RK4's real stability limit is 2.79/|lambda|; the bristle mode reaches
     * sigma0 |v| / Fc while slipping (1e4 /s for canudas1995 at 0.1 m/s) */
    pl->h = pl->p.sigma0 > 1e4 ? 2e-5 : 1e-4;
    pl->sticking = 1;
}

static void plant_rk4(plant *pl, const lugre_inputs *in, double h)
{
    double k[4][LUGRE_NSTATE], y[LUGRE_NSTATE];
    const double c[4] = {0, 0.5, 0.5, 1};
    for (int s = 0; s < 4; s++) {
        for (int i = 0; i < LUGRE_NSTATE; i++)
            y[i] = pl->y[i] + (s ? c[s] * h * k[s - 1][i] : 0);
        assert_int_equal(lugre_plant_rhs(&pl->p, in, y, k[s]), 0);
    }
    for (int i = 0; i < LUGRE_NSTATE; i++)
        pl->y[i] += h / 6 * (k[0][i] + 2 * k[1][i] + 2 * k[2][i] + k[3][i]);
}

/* One control step of dt with the inputs held; the sample at its end. */
static void plant_step(plant *pl, const lugre_inputs *in, double dt, ctl_meas *m)
{
    int n = (int)ceil(dt / pl->h - 1e-9);
    double vs = lugre_stick_threshold(&pl->p);
    for (int i = 0; i < n; i++) {
        plant_rk4(pl, in, dt / n);
        int stick = fabs(pl->y[LUGRE_IV]) < vs;
        if (pl->sticking && !stick)
            pl->breakaways++;
        pl->sticking = stick;
    }
    pl->t += dt;
    *m = (ctl_meas){.t = pl->t,
                    .x = pl->y[LUGRE_IX],
                    .v = pl->y[LUGRE_IV],
                    .l = pl->y[LUGRE_IL],
                    .vp = in->vp,
                    .u = in->u};
}

static ctl_meas plant_meas(const plant *pl)
{
    return (ctl_meas){.t = pl->t, .x = pl->y[LUGRE_IX], .v = pl->y[LUGRE_IV], .l = pl->y[LUGRE_IL]};
}

/* ---- helpers ---------------------------------------------------------------------------- */

static void test_helpers(void **state)
{
    (void)state;
    assert_true(ctl_sat(3, 2) == 2 && ctl_sat(-3, 2) == -2 && ctl_sat(1, 2) == 1);
    assert_true(ctl_sgn(-0.1) == -1 && ctl_sgn(0) == 0 && ctl_sgn(5) == 1);
    lugre_model m;
    lugre_model_default(&m);
    assert_true(fabs(ctl_g(&m.p, 0) - m.p.Fs) < 1e-12);
    assert_true(fabs(ctl_g(&m.p, 0.3) - lugre_g(&m.p, 0.3)) < 1e-12);
    m.p.law = LUGRE_LAW_DAHL;
    assert_true(ctl_g(&m.p, 0) == m.p.Fc);
    assert_true(ctl_sigma1(&m.p, 1.0) == m.p.sigma1);
    m.p.vd = 0.5;
    assert_true(fabs(ctl_sigma1(&m.p, 0.5) - m.p.sigma1 * exp(-1)) < 1e-12);
}

static void test_quantile(void **state)
{
    (void)state;
    double x[] = {5, 1, 4, 2, 3};
    assert_true(ctl_quantile(x, 5, 0.5) == 3);
    double y[100];
    for (int i = 0; i < 100; i++)
        y[i] = 100 - i; /* 1..100 */
    assert_true(ctl_quantile(y, 100, 0.99) == 99);
    assert_true(ctl_quantile(y, 100, 1.0) == 100);
    assert_true(ctl_quantile(y, 100, 0.0) == 1);
    assert_true(isnan(ctl_quantile(y, 0, 0.5)));
}

static void test_stations_parse(void **state)
{
    (void)state;
    dwell_station st[4];
    size_t n = 0;
    char err[256];
    assert_int_equal(ctl_stations_parse("1:2,2.5:0,-0.5:1e-1", st, 4, &n, err, sizeof err), 0);
    assert_int_equal(n, 3);
    assert_true(st[0].x == 1 && st[0].dwell == 2 && st[1].x == 2.5 && st[1].dwell == 0);
    assert_true(st[2].x == -0.5 && st[2].dwell == 0.1);
    const char *bad[] = {
        "", "1", "1:", ":2", "1:2,", "1:-1", "a:1", "1:2x", "1;2", "1:nan", "1:2,2:3,3:4,4:5,5:6"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        err[0] = '\0';
        assert_int_equal(ctl_stations_parse(bad[i], st, 4, &n, err, sizeof err), -1);
        assert_true(err[0] != '\0');
    }
}

/* ---- the dwell cascade ------------------------------------------------------------------ */

static void test_dwell_loops(void **state)
{
    (void)state;
    lugre_model m;
    lugre_model_default(&m);
    dwell_gains g;
    dwell_gains_default(&g, &m.p, 0.01);
    char err[256];
    assert_int_equal(dwell_gains_check(&g, &m.p, 0.01, err, sizeof err), 0);
    /* the position loop: nothing inside half the band, then rising, bounded by the linear
     * law, the braking parabola and v_max, with the sign of the error */
    assert_true(dwell_v_des(&g, 0.49 * g.tol) == 0 && dwell_v_des(&g, -0.49 * g.tol) == 0);
    double prev = 0;
    for (double e = 0.5 * g.tol; e < 10; e *= 1.3) {
        double v = dwell_v_des(&g, e);
        assert_true(v > 0 && v >= prev - 1e-15);
        assert_true(v <= g.v_max && v <= g.kx * e + 1e-12 && v <= sqrt(2 * g.a_brake * e) + 1e-12);
        assert_true(dwell_v_des(&g, -e) == -v);
        prev = v;
    }
    assert_true(dwell_v_des(&g, 100) == g.v_max);
    /* at rest with somewhere to go, the feedforward asks for more than the stiction force */
    double f = dwell_f_des(&m.p, &g, dwell_v_des(&g, 0.5), 0);
    assert_true(f > m.p.Fs);
    assert_true(dwell_f_des(&m.p, &g, -dwell_v_des(&g, 0.5), 0) < -m.p.Fs);
    /* no target velocity: only the velocity loop, braking */
    assert_true(fabs(dwell_f_des(&m.p, &g, 0, 0.2) + m.p.m * g.kv * 0.2) < 1e-12);
    /* the spring loop, and its bound */
    double vp = dwell_vp(&m.p, &g, 1.0, 0.1, 0.45);
    assert_true(fabs(vp - (0.1 + g.kl * (1.0 / m.p.k - 0.45))) < 1e-12);
    assert_true(dwell_vp(&m.p, &g, 1e6, 0, 0) == g.vp_max);
    assert_true(dwell_vp(&m.p, &g, -1e6, 0, 0) == -g.vp_max);
    /* a model without a spring, or a nonsense gain, is refused with a reason */
    lugre_params p0 = m.p;
    p0.k = 0;
    assert_int_equal(dwell_gains_check(&g, &p0, 0.01, err, sizeof err), -1);
    assert_non_null(strstr(err, "k = 0"));
    dwell_gains bad = g;
    bad.kv = -1;
    assert_int_equal(dwell_gains_check(&bad, &m.p, 0.01, err, sizeof err), -1);
    assert_non_null(strstr(err, "kv"));
    assert_int_equal(dwell_gains_check(&g, &m.p, 0.05, err, sizeof err), -1); /* kl dt = 2.5 */
    assert_non_null(strstr(err, "kl dt"));
}

static void test_dwell_gain_scaling(void **state)
{
    (void)state;
    lugre_model m;
    lugre_model_default(&m);
    dwell_gains g;
    dwell_gains_default(&g, &m.p, 0.01);
    assert_true(g.kl == 50 && g.kv == 10 && g.kx == 5);
    dwell_gains_default(&g, &m.p, 0.001); /* capped by what vp_max can follow */
    assert_true(g.kl == 50);
    dwell_gains_default(&g, &m.p, 0.05);
    assert_true(g.kl == 10 && g.kl * 0.05 < 1);
    assert_true(fabs(g.vp_max - m.p.Fs / (m.p.k * 0.1)) < 1e-12);
}

typedef struct dwell_case {
    const char *preset;
    double dt;
    const char *stations;
} dwell_case;

/* The whole dwell plan on the in-test plant: every station reached inside the band, held at
 * rest for at least 95 % of its dwell, each reached in one move (one breakaway). */
static void s_dwell_on_plant(const dwell_case *dc)
{
    plant pl;
    plant_init(&pl, dc->preset);
    dwell_station st[8];
    dwell_result res[8];
    size_t n = 0;
    char err[256];
    assert_int_equal(ctl_stations_parse(dc->stations, st, 8, &n, err, sizeof err), 0);
    dwell_gains g;
    dwell_gains_default(&g, &pl.p, dc->dt);
    dwell_plan d;
    dwell_plan_init(&d, &pl.p, &g, st, res, n);
    ctl_meas m = plant_meas(&pl);
    lugre_inputs in;
    int done = 0;
    while (!done && pl.t < 60) {
        done = dwell_plan_step(&d, &m, &in);
        assert_true(in.u == 0 && fabs(in.vp) <= g.vp_max);
        plant_step(&pl, &in, dc->dt, &m);
    }
    assert_true(done);
    for (size_t i = 0; i < n; i++) {
        assert_true(res[i].reached);
        assert_true(fabs(res[i].error) <= g.tol);
        /* the relaxing spring unloads the bristles: at most Fs/sigma0 more */
        assert_true(fabs(res[i].error_end) <= g.tol + pl.p.Fs / pl.p.sigma0);
        assert_true(res[i].rest_time >= 0.95 * st[i].dwell);
        assert_int_equal(res[i].breakaways, 1);
        assert_true(res[i].travel_time > 0 && !isnan(res[i].t_leave));
    }
    assert_int_equal(pl.breakaways, n);
}

static void test_dwell_fig4(void **state)
{
    (void)state;
    dwell_case c = {"paper-fig4", 0.01, "1:1,2.5:1,0.5:0.5,0.52:0.5"};
    s_dwell_on_plant(&c);
}

static void test_dwell_canudas(void **state)
{
    (void)state;
    dwell_case c = {"canudas1995", 0.01, "0.02:1,0.05:1,0.01:0.5"};
    s_dwell_on_plant(&c);
}

static void test_dwell_other_steps(void **state)
{
    (void)state;
    dwell_case a = {"paper-fig4", 0.002, "1:0.5,0.5:0.5"};
    s_dwell_on_plant(&a);
    dwell_case b = {"paper-k-8", 0.005, "1:0.5,0.5:0.5"};
    s_dwell_on_plant(&b);
}

/* ---- the observer ----------------------------------------------------------------------- */

/* While sticking z' ~ v: with L = 0 the observer integrates the measured displacement, so a
 * presliding wiggle of 0.1 um gives z_hat = x - x0 and F_hat = sigma0 (x - x0) + ... */
static void test_observer_presliding(void **state)
{
    (void)state;
    lugre_model m;
    char err[128];
    assert_int_equal(lugre_model_preset(&m, "canudas1995", err, sizeof err), LUGRE_OK);
    lugri_observer o;
    lugri_observer_init(&o, &m.p, 0, 0);
    double h = 1e-3, A = 1e-7, w = 20;
    /* what the dissipation sigma0 |v| / g z_hat can take away by time t: at most
     * sigma0 (A w) / Fc * A * t; the rest of z_hat is the displacement itself */
    double rate = m.p.sigma0 * A * w / m.p.Fc * A;
    for (int i = 0; i <= 100; i++) {
        double t = i * h, x = A * sin(w * t), v = A * w * cos(w * t);
        lugri_observer_update(&o, x, v, 0, i ? h : 0);
        assert_true(fabs(o.z_hat - x) <= rate * t + 1e-18);
    }
    assert_true(rate * 0.1 < 0.03 * A); /* and that is a few percent of the wiggle */
}

/* The exact exponential update: with the velocity held, z_hat relaxes to (v - L e)/a. */
static void test_observer_update_exact(void **state)
{
    (void)state;
    lugre_model m;
    lugre_model_default(&m);
    lugri_observer o;
    double L = 0.5, e = 0.01, v = 0.3, h = 0.01;
    lugri_observer_init(&o, &m.p, L, 0);
    lugri_observer_update(&o, 0, v, e, 0);
    lugri_observer_update(&o, v * h, v, e, h);
    double a = m.p.sigma0 * v / lugre_g(&m.p, v);
    double zss = (v - L * e) / a;
    assert_true(fabs(o.z_hat - zss * (1 - exp(-a * h))) < 1e-15);
    /* a long slide at constant v: the steady state, F_hat = g(v) + sigma2 v - sigma0 L e/a */
    for (int i = 2; i < 200; i++)
        lugri_observer_update(&o, v * h * i, v, e, h);
    assert_true(fabs(o.z_hat - zss) < 1e-12);
    double f = lugri_observer_force(&o, v, e);
    assert_true(fabs(f - (m.p.sigma0 * zss + m.p.sigma2 * v)) < 1e-9);
}

/* On the plant, pushed by a constant force past breakaway, the observer (L = 0) follows the
 * true friction through the slip without ever seeing z. */
static void test_observer_tracks_plant(void **state)
{
    (void)state;
    plant pl;
    plant_init(&pl, "canudas1995");
    pl.p.k = 0; /* no spring: the force alone drives it */
    lugri_observer o;
    lugri_observer_init(&o, &pl.p, 0, 0);
    lugre_inputs in = {.vp = 0, .u = 1.6};
    ctl_meas m = plant_meas(&pl);
    lugri_observer_update(&o, m.x, m.v, 0, 0);
    double h = 1e-3, worst = 0;
    for (int i = 0; i < 1000; i++) {
        plant_step(&pl, &in, h, &m);
        double fh = lugri_observer_update(&o, m.x, m.v, 0, h);
        lugre_state s = {.x = pl.y[0], .l = pl.y[1], .v = pl.y[2], .z = pl.y[3]};
        lugre_outputs out;
        lugre_plant_outputs(&pl.p, &in, &s, &out);
        if (i > 20) /* after the first presliding transient of a few ms */
            worst = fmax(worst, fabs(fh - out.F));
    }
    assert_true(m.v > 0.1); /* it slipped */
    assert_true(worst < 0.02 * pl.p.Fc);
}

/* ---- the position law ------------------------------------------------------------------- */

static void test_position_gains(void **state)
{
    (void)state;
    lugre_model m;
    lugre_model_default(&m);
    position_gains g;
    position_gains_default(&g, &m.p, 2);
    /* m s^3 + kd s^2 + kp s + ki = m (s + 2)^3 */
    assert_true(g.kd == 6 && g.kp == 12 && g.ki == 8 && g.b == 0 && g.band == 1e-3);
    assert_true(fabs(g.L - 2.0 / 70) < 1e-15);
}

static void test_settling_time(void **state)
{
    (void)state;
    lugre_model m;
    lugre_model_default(&m);
    position_gains g;
    position_gains_default(&g, &m.p, 1);
    position_law c;
    position_law_init(&c, &m.p, &g, 1.0, 0);
    double xs[] = {0, 0.5, 0.9995, 1.0005, 1.01, 1.0002, 0.9999, 1.0};
    lugre_inputs in;
    for (int i = 0; i < 8; i++) {
        ctl_meas s = {.t = 0.1 * i, .x = xs[i]};
        position_law_step(&c, &s, &in);
        if (i < 2 || i == 4)
            assert_true(isnan(position_law_settling_time(&c)));
    }
    assert_true(fabs(position_law_settling_time(&c) - 0.5) < 1e-12);
    assert_true(in.vp == 0);
    /* the spring's force is cancelled: u carries -k l */
    position_law_init(&c, &m.p, &g, 0.0, 0);
    ctl_meas s0 = {.t = 0, .x = 0, .v = 0, .l = 0.25};
    position_law_step(&c, &s0, &in);
    assert_true(fabs(in.u + m.p.k * 0.25) < 1e-12);
}

typedef struct pos_run {
    double final_error, settling;
    unsigned breakaways;
} pos_run;

static pos_run s_position_on_plant(int compensation, double T)
{
    plant pl;
    plant_init(&pl, "canudas1995");
    position_gains g;
    position_gains_default(&g, &pl.p, 7);
    position_law c;
    position_law_init(&c, &pl.p, &g, 0.1, compensation);
    ctl_meas m = plant_meas(&pl);
    lugre_inputs in;
    double dt = 2e-3;
    while (pl.t < T - 1e-9) {
        position_law_step(&c, &m, &in);
        plant_step(&pl, &in, dt, &m);
    }
    position_law_step(&c, &m, &in);
    return (pos_run){m.x - 0.1, position_law_settling_time(&c), pl.breakaways};
}

/* The experiment the controller exists for: the plain PID hunts, the compensated one does
 * not. */
static void test_position_hunts_without_compensation(void **state)
{
    (void)state;
    pos_run r = s_position_on_plant(0, 20);
    assert_true(r.breakaways >= 4); /* the move and at least three hunts */
    assert_true(isnan(r.settling));
    assert_true(fabs(r.final_error) > 1e-3);
}

static void test_position_settles_with_compensation(void **state)
{
    (void)state;
    pos_run r = s_position_on_plant(1, 5);
    assert_int_equal(r.breakaways, 1);
    assert_true(r.settling < 2.0);
    assert_true(fabs(r.final_error) < 1e-6);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_helpers),
        cmocka_unit_test(test_quantile),
        cmocka_unit_test(test_stations_parse),
        cmocka_unit_test(test_dwell_loops),
        cmocka_unit_test(test_dwell_gain_scaling),
        cmocka_unit_test(test_dwell_fig4),
        cmocka_unit_test(test_dwell_canudas),
        cmocka_unit_test(test_dwell_other_steps),
        cmocka_unit_test(test_observer_presliding),
        cmocka_unit_test(test_observer_update_exact),
        cmocka_unit_test(test_observer_tracks_plant),
        cmocka_unit_test(test_position_gains),
        cmocka_unit_test(test_settling_time),
        cmocka_unit_test(test_position_hunts_without_compensation),
        cmocka_unit_test(test_position_settles_with_compensation),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
