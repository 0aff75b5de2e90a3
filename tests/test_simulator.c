/* test_simulator.c: the public lugre_sim_* API. References are closed-form solutions of the
 * plant in cases where friction vanishes or is constant, the steady sliding state of eq. 4,
 * agreement between independent integrators, and the behaviour sim.h documents (step
 * boundaries, failed steps leave the simulator unchanged, save/restore). No reference value
 * is taken from the code under test. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "lugre/sim.h"
#include "support/approx.h"

#define ERRLEN 256
#define DT     0.01

/* ---- helpers -------------------------------------------------------------------------------- */

static lugre_solver_opts sim_opts(lugre_method m, double rtol, double atol, double fixed_step)
{
    lugre_solver_opts o;
    lugre_solver_opts_default(&o);
    o.method = m;
    o.dt = DT;
    o.rtol = rtol;
    o.atol = atol;
    o.fixed_step = fixed_step;
    return o;
}

/* rtol 1e-10 / atol 1e-12 for the adaptive methods, RK4 at fixed_step 1e-3. */
static lugre_solver_opts tight_opts(lugre_method m)
{
    return sim_opts(m, 1e-10, 1e-12, m == LUGRE_METHOD_RK4 ? 1e-3 : 0.0);
}

static lugre_sim *make_sim(const lugre_model *m, const lugre_solver_opts *o)
{
    lugre_sim *s = NULL;
    char err[ERRLEN] = "";
    int rc = lugre_sim_new(&s, m, o, err, sizeof err);
    if (rc != LUGRE_OK)
        fail_msg("lugre_sim_new: %d %s", rc, err);
    return s;
}

static void step_ok(lugre_sim *s, lugre_step_out *out)
{
    char err[ERRLEN] = "";
    int rc = lugre_sim_step(s, out, err, sizeof err);
    if (rc != LUGRE_OK)
        fail_msg("step %llu failed: %d %s", (unsigned long long)lugre_sim_step_index(s), rc, err);
}

static void run_steps(lugre_sim *s, int n, lugre_step_out *out)
{
    for (int i = 0; i < n; i++)
        step_ok(s, out);
}

static lugre_model paper_model(void)
{
    lugre_model m;
    char err[ERRLEN] = "";
    if (lugre_model_preset(&m, "paper-fig4", err, sizeof err) != LUGRE_OK)
        fail_msg("preset paper-fig4: %s", err);
    return m;
}

/* Friction reduced to pure viscous damping c v: the static law with Fc = Fs = 1e-9 N and
 * v_reg = 1e3 m/s. Its Coulomb part g tanh(v / v_reg) = 1e-9 tanh(v / 1e3) is at most
 * 1e-12 |v| <= 1.5e-12 N here (|v| <= sqrt(k/m) l0), which moves v by < 1.5e-11 and x, l by
 * < 1.5e-10 over 10 s: far below the 1e-6 of the comparisons. The plant is then
 *   x' = v,  l' = vp - v,  m v' = k l - c v + u.
 * Paper values m = 1, k = 2; start x0 = 0, l0 = 1, v0 = 0, z0 = 0, vp = u = 0. */
static lugre_model viscous_model(double c)
{
    lugre_model m = paper_model();
    m.p.law = LUGRE_LAW_STATIC;
    m.p.sigma2 = c;
    m.p.Fc = 1e-9;
    m.p.Fs = 1e-9;
    m.p.v_reg = 1e3;
    m.in.vp = 0;
    m.in.u = 0;
    m.x0.x = 0;
    m.x0.l = 1.0;
    m.x0.v = 0;
    m.x0.z = 0;
    return m;
}

/* Hand-derived solution of the model above with vp = u = 0: l' = -v and m v' = k l - c v give
 * l'' + (c/m) l' + (k/m) l = 0, l(0) = l0, l'(0) = -v0 = 0, and x = x0 + l0 - l.
 * w0 = sqrt(k/m), gamma = c/(2m):
 *   c = 0:            l = l0 cos w0 t,                        v = l0 w0 sin w0 t
 *   0 < gamma < w0:   wd = sqrt(w0^2 - gamma^2),
 *                     l = l0 e^{-gamma t} (cos wd t + gamma/wd sin wd t),
 *                     v = -l' = l0 (w0^2/wd) e^{-gamma t} sin wd t
 *   gamma = w0:       l = l0 (1 + w0 t) e^{-w0 t},            v = l0 w0^2 t e^{-w0 t} */
static void viscous_exact(double m, double k, double c, double l0, double t, double *x, double *l,
                          double *v)
{
    double w0 = sqrt(k / m), g = c / (2 * m);
    if (c == 0) {
        *l = l0 * cos(w0 * t);
        *v = l0 * w0 * sin(w0 * t);
    } else if (fabs(g - w0) < 1e-12 * w0) {
        *l = l0 * (1 + w0 * t) * exp(-w0 * t);
        *v = l0 * w0 * w0 * t * exp(-w0 * t);
    } else {
        double wd = sqrt(w0 * w0 - g * g);
        *l = l0 * exp(-g * t) * (cos(wd * t) + g / wd * sin(wd * t));
        *v = l0 * (w0 * w0 / wd) * exp(-g * t) * sin(wd * t);
    }
    *x = l0 - *l;
}

/* Stribeck curve of eq. 5, written out here (not the code's lugre_g). */
static double stribeck(const lugre_params *p, double v)
{
    return p->Fc + (p->Fs - p->Fc) * exp(-pow(fabs(v / p->vs), p->alpha));
}

static int same_bits(const void *a, const void *b, size_t n)
{
    return memcmp(a, b, n) == 0;
}

static int params_same(const lugre_params *a, const lugre_params *b)
{
    /* m .. v_reg are contiguous doubles, no padding between them */
    return a->law == b->law &&
           same_bits(&a->m, &b->m,
                     offsetof(lugre_params, v_reg) + sizeof(double) - offsetof(lugre_params, m));
}

static int opts_same(const lugre_solver_opts *a, const lugre_solver_opts *b)
{
    return a->method == b->method &&
           same_bits(&a->dt, &b->dt,
                     offsetof(lugre_solver_opts, fixed_step) + sizeof(double) -
                         offsetof(lugre_solver_opts, dt)) &&
           a->max_internal_steps == b->max_internal_steps;
}

#define SAME(f) same_bits(&a->f, &b->f, sizeof a->f)

static int acc_same(const lugre_metrics_acc *a, const lugre_metrics_acc *b)
{
    return SAME(t0) && SAME(x0) && SAME(t_last) && SAME(x_last) && SAME(sticking) &&
           SAME(have_stick_start) && SAME(last_stick_start) && SAME(last_breakaway) &&
           SAME(last_stick_x) && SAME(first_breakaway) && SAME(cycles) && SAME(breakaways) &&
           SAME(n_complete) && SAME(sum_period) && SAME(sum_stick) && SAME(sum_slip) &&
           SAME(sum_disp) && SAME(stick_since) && SAME(time_in_stick) && SAME(peak_v) &&
           SAME(max_F) && SAME(max_l);
}

/* Field by field and bit for bit (padding bytes are not part of the state). */
static int saved_same(const lugre_sim_saved *a, const lugre_sim_saved *b)
{
    return SAME(layout) && params_same(&a->model.p, &b->model.p) && SAME(model.in) &&
           SAME(model.x0) && opts_same(&a->opts, &b->opts) && SAME(in) && SAME(has_pending) &&
           params_same(&a->pending, &b->pending) && SAME(pending_in) && SAME(has_pending_in) &&
           SAME(step_index) && SAME(config_version) && SAME(active_version) && SAME(t) && SAME(y) &&
           acc_same(&a->acc, &b->acc) && SAME(restart_index) && SAME(restart_y);
}

#undef SAME

static void save_of(const lugre_sim *s, lugre_sim_saved *sv)
{
    memset(sv, 0, sizeof *sv);
    lugre_sim_save(s, sv);
}

/* Largest of |a - b| / (1 + |b|) over x, l, v (absolute near zero, relative for large values)
 * and |a.z - b.z| / 2e-3. */
static double state_diff(const lugre_state *a, const lugre_state *b)
{
    double d = fabs(a->x - b->x) / (1 + fabs(b->x));
    d = fmax(d, fabs(a->l - b->l) / (1 + fabs(b->l)));
    d = fmax(d, fabs(a->v - b->v) / (1 + fabs(b->v)));
    /* z is of the order Fs / sigma0 = 2e-3: compare it on that scale */
    d = fmax(d, fabs(a->z - b->z) / 2e-3);
    return d;
}

typedef struct ev_list {
    int n;
    lugre_event_kind kind[64];
    double t[64];
} ev_list;

static void collect(ev_list *l, const lugre_step_out *out, int slip_stick_only)
{
    for (unsigned i = 0; i < out->n_events; i++) {
        const lugre_event *e = &out->events[i];
        if (slip_stick_only && e->kind == LUGRE_EV_REVERSAL)
            continue;
        if (l->n < 64) {
            l->kind[l->n] = e->kind;
            l->t[l->n] = e->t;
            l->n++;
        }
    }
}

static const char *ev_name(lugre_event_kind k)
{
    return k == LUGRE_EV_SLIP ? "slip" : k == LUGRE_EV_STICK ? "stick" : "reversal";
}

/* ---- closed-form plant ---------------------------------------------------------------------- */

/* Reference: viscous_exact() (undamped c = 0, underdamped c = 0.5, critical c = 2 sqrt(k m)),
 * x, l, v after every step of 10 s, to 1e-6, for every method; z stays 0 (static law). */
static void test_viscous_oscillator_closed_form(void **state)
{
    (void)state;
    const lugre_method ms[] = {LUGRE_METHOD_BDF, LUGRE_METHOD_DOPRI5, LUGRE_METHOD_DIRK,
                               LUGRE_METHOD_RK4};
    const double cs[] = {0.0, 0.5, 2.0 * sqrt(2.0 * 1.0)};
    int bad = 0;
    for (size_t mi = 0; mi < sizeof ms / sizeof ms[0]; mi++)
        for (size_t ci = 0; ci < sizeof cs / sizeof cs[0]; ci++) {
            lugre_model m = viscous_model(cs[ci]);
            lugre_solver_opts o = tight_opts(ms[mi]);
            lugre_sim *s = make_sim(&m, &o);
            double worst = 0, tworst = 0;
            for (int i = 1; i <= 1000; i++) {
                lugre_step_out out;
                step_ok(s, &out);
                double x, l, v;
                viscous_exact(m.p.m, m.p.k, cs[ci], m.x0.l, out.t, &x, &l, &v);
                double e = fmax(fabs(out.s.x - x), fmax(fabs(out.s.l - l), fabs(out.s.v - v)));
                e = fmax(e, fabs(out.s.z));
                if (e > worst)
                    worst = e, tworst = out.t;
                assert_true(fabs(out.t - i * DT) < 1e-12);
            }
            EXPECT(bad, worst <= 1e-6, "%s, c = %g: error %.3g at t = %g (bound 1e-6)",
                   lugre_method_name(ms[mi]), cs[ci], worst, tworst);
            lugre_sim_destroy(&s);
        }
    assert_int_equal(bad, 0);
}

/* Reference: steady sliding (eq. 4): with v0 = vp, z0 = g(vp) sgn(vp) / sigma0 (z' = 0) and
 * l0 = Fss(vp) / k, Fss = g(vp) sgn(vp) + sigma2 vp (v' = 0), the state is an equilibrium of the
 * moving frame: v = vp, l = l0, z = z0, x = vp t, F = Fss for all t. Paper case (vp = 2,
 * sigma2 = 0) and a reversed, viscous one (vp = -1, sigma2 = 0.5); 2 s; x, l, v to 1e-6, z to
 * 1e-9 (1e-6 of Fs / sigma0), F to 1e-6 for the implicit methods.
 * DOPRI5 is explicit: sliding makes the bristle mode stiff (lambda ~ -sigma0 |v| / g ~ -1e3 /s),
 * its step sits at the stability boundary, where the stiff component rings at a few 1e-10 in z;
 * F = sigma0 z + sigma1 z' amplifies z by |sigma0 - sigma1 sigma0 |v| / g| ~ 1e5, so F can only
 * be held to 1e-4 by DOPRI5 (the state itself must still meet 1e-6). */
static void test_steady_sliding(void **state)
{
    (void)state;
    const double vps[] = {2.0, -1.0}, s2[] = {0.0, 0.5};
    const lugre_method ms[] = {LUGRE_METHOD_BDF, LUGRE_METHOD_DIRK, LUGRE_METHOD_DOPRI5};
    int bad = 0;
    for (size_t c = 0; c < 2; c++)
        for (size_t mi = 0; mi < sizeof ms / sizeof ms[0]; mi++) {
            lugre_model m = paper_model();
            m.p.sigma2 = s2[c];
            m.in.vp = vps[c];
            double vp = vps[c], sg = vp > 0 ? 1.0 : -1.0;
            double g = stribeck(&m.p, vp);
            double fss = g * sg + m.p.sigma2 * vp;
            m.x0.x = 0;
            m.x0.v = vp;
            m.x0.z = g * sg / m.p.sigma0;
            m.x0.l = fss / m.p.k;
            lugre_solver_opts o = tight_opts(ms[mi]);
            lugre_sim *s = make_sim(&m, &o);
            double es = 0, ez = 0, eF = 0;
            for (int i = 1; i <= 200; i++) {
                lugre_step_out out;
                step_ok(s, &out);
                es = fmax(es, fabs(out.s.v - vp));
                es = fmax(es, fabs(out.s.l - m.x0.l));
                es = fmax(es, fabs(out.s.x - vp * out.t));
                ez = fmax(ez, fabs(out.s.z - m.x0.z));
                eF = fmax(eF, fabs(out.y.F - fss));
                EXPECT(bad, out.n_events == 0, "sliding: unexpected event at t = %g", out.t);
            }
            double tolF = ms[mi] == LUGRE_METHOD_DOPRI5 ? 1e-4 : 1e-6;
            const char *name = lugre_method_name(ms[mi]);
            EXPECT(bad, es <= 1e-6, "%s, vp = %g: x, l or v drifted by %.3g", name, vp, es);
            EXPECT(bad, ez <= 1e-9, "%s, vp = %g: z drifted by %.3g", name, vp, ez);
            EXPECT(bad, eF <= tolF, "%s, vp = %g: F drifted from Fss = %.15g by %.3g", name, vp,
                   fss, eF);
            lugre_sim_destroy(&s);
        }
    assert_int_equal(bad, 0);
}

/* ---- agreement between integrators on the paper's case ------------------------------------ */

/* Runs paper-fig4 for 20 s with method m at rtol 1e-10 / atol 1e-12; returns the final state
 * and the slip/stick events. */
static void paper_run_20s(lugre_method meth, lugre_state *fin, ev_list *ev)
{
    lugre_model m = paper_model();
    lugre_solver_opts o = tight_opts(meth);
    lugre_sim *s = make_sim(&m, &o);
    lugre_step_out out;
    memset(ev, 0, sizeof *ev);
    for (int i = 0; i < 2000; i++) {
        step_ok(s, &out);
        collect(ev, &out, 1);
    }
    assert_true(fabs(out.t - 20.0) < 1e-12);
    *fin = out.s;
    lugre_sim_destroy(&s);
}

/* Compares a run of method meth with the BDF run (state at t = 20, first 6 event times). */
static int agree_with_bdf(lugre_method meth)
{
    lugre_state fin[2];
    ev_list ev[2];
    paper_run_20s(LUGRE_METHOD_BDF, &fin[0], &ev[0]);
    paper_run_20s(meth, &fin[1], &ev[1]);
    const char *name = lugre_method_name(meth);
    int bad = 0;
    double d = state_diff(&fin[1], &fin[0]);
    EXPECT(bad, d <= 1e-7,
           "t = 20: bdf (x %.10g l %.10g v %.10g z %.10g) vs %s (x %.10g l %.10g v %.10g "
           "z %.10g): scaled difference %.3g",
           fin[0].x, fin[0].l, fin[0].v, fin[0].z, name, fin[1].x, fin[1].l, fin[1].v, fin[1].z, d);
    /* stick-slip really happened: at least 3 slips and 3 sticks */
    EXPECT(bad, ev[0].n >= 6, "bdf: only %d slip/stick events in 20 s", ev[0].n);
    EXPECT(bad, ev[0].n == ev[1].n, "event counts differ: bdf %d, %s %d", ev[0].n, name, ev[1].n);
    int n = ev[0].n < ev[1].n ? ev[0].n : ev[1].n;
    if (n > 6)
        n = 6;
    for (int i = 0; i < n; i++) {
        EXPECT(bad, ev[0].kind[i] == ev[1].kind[i], "event %d: %s vs %s", i, ev_name(ev[0].kind[i]),
               ev_name(ev[1].kind[i]));
        EXPECT(bad, fabs(ev[0].t[i] - ev[1].t[i]) <= 1e-6, "event %d (%s): t %.12g vs %s %.12g", i,
               ev_name(ev[0].kind[i]), ev[0].t[i], name, ev[1].t[i]);
    }
    return bad;
}

/* Reference: two independent integrators (CVODE BDF and ARKODE Dormand-Prince) at rtol 1e-10,
 * atol 1e-12 on paper-fig4 over 20 s (4 stick-slip cycles). Each keeps its local error near
 * 1e-10 over some 10^4 steps; the cycle is neutrally stable along the orbit, so phase errors
 * are not damped, and every root stop adds a root-location error. The accepted difference at
 * t = 20 is 1e-7 on the (1 + |value|) scale (z on Fs / sigma0): 1e3 times the local tolerance
 * for that accumulation, and far below what a wrong model, law or event handling produces.
 * Slip/stick event times: 1e-6 s. */
static void test_bdf_dopri5_agree_on_paper_case(void **state)
{
    (void)state;
    assert_int_equal(agree_with_bdf(LUGRE_METHOD_DOPRI5), 0);
}

/* Reference: as above, for ARKODE's ESDIRK against CVODE BDF (same tolerance, same bounds). */
static void test_dirk_agrees_with_bdf_on_paper_case(void **state)
{
    (void)state;
    assert_int_equal(agree_with_bdf(LUGRE_METHOD_DIRK), 0);
}

/* ---- events ------------------------------------------------------------------------------- */

/* Reference: sim.h's event definitions. paper-fig4 starts at rest (sticking, |v| < vs/2 = 0.05);
 * the first LUGRE_EV_SLIP is |v| rising through 0.05, so its state has v = +0.05 (to the root
 * tolerance, 1e-9), direction +1, and its time lies inside the step that reported it. */
static void test_first_slip_event(void **state)
{
    (void)state;
    lugre_model m = paper_model();
    const double vth = m.p.vs / 2;
    const lugre_method ms[] = {LUGRE_METHOD_BDF, LUGRE_METHOD_DOPRI5};
    int bad = 0;
    for (size_t mi = 0; mi < 2; mi++) {
        lugre_solver_opts o = tight_opts(ms[mi]);
        lugre_sim *s = make_sim(&m, &o);
        int found = 0;
        double t_slip = NAN;
        for (int i = 0; i < 1000 && !found; i++) {
            double t_before = lugre_sim_time(s);
            lugre_step_out out;
            step_ok(s, &out);
            for (unsigned j = 0; j < out.n_events && !found; j++) {
                const lugre_event *e = &out.events[j];
                EXPECT(bad, e->kind != LUGRE_EV_STICK, "%s: stick at t = %g before any slip",
                       lugre_method_name(ms[mi]), e->t);
                if (e->kind != LUGRE_EV_SLIP)
                    continue;
                found = 1;
                t_slip = e->t;
                EXPECT(bad, fabs(fabs(e->s.v) - vth) <= 1e-9, "%s: slip at |v| = %.15g",
                       lugre_method_name(ms[mi]), fabs(e->s.v));
                EXPECT(bad, e->s.v > 0 && e->direction == +1, "%s: slip v %g direction %d",
                       lugre_method_name(ms[mi]), e->s.v, e->direction);
                EXPECT(bad, e->t > t_before && e->t <= out.t,
                       "%s: slip at t = %.12g outside its step (%.12g, %.12g]",
                       lugre_method_name(ms[mi]), e->t, t_before, out.t);
            }
        }
        EXPECT(bad, found, "%s: no slip in 10 s", lugre_method_name(ms[mi]));
        /* the metrics saw the same transition (analysis.c: first_breakaway = its time) */
        lugre_metrics mt;
        lugre_sim_metrics(s, &mt);
        EXPECT(bad, mt.breakaways == 1 && mt.first_breakaway == t_slip,
               "%s: metrics after the first slip: breakaways %llu, first at %.12g (event %.12g)",
               lugre_method_name(ms[mi]), (unsigned long long)mt.breakaways, mt.first_breakaway,
               t_slip);
        lugre_sim_destroy(&s);
    }
    assert_int_equal(bad, 0);
}

/* ---- RK4 stability ------------------------------------------------------------------------ */

/* Reference: RK4's stability region reaches only |h lambda| ~ 2.8 on the negative real axis;
 * sliding at |v| ~ 1 makes the bristle mode lambda ~ -sigma0 |v| / g ~ -1000 /s, so fixed
 * h = dt = 0.01 cannot be stable (h |lambda| ~ 10). sim.h: the step must fail with
 * LUGRE_EUNSTABLE ("stability" in the reason) and leave the simulator exactly as before. */
static void test_rk4_too_large_step_is_refused(void **state)
{
    (void)state;
    lugre_model m = paper_model();
    lugre_solver_opts o = sim_opts(LUGRE_METHOD_RK4, 1e-6, 1e-10, 0.0); /* fixed_step = dt */
    lugre_sim *s = make_sim(&m, &o);
    lugre_sim_saved before, after;
    char err[ERRLEN] = "";
    int rc = LUGRE_OK;
    lugre_step_out out;
    while (lugre_sim_time(s) < 5.0 - 1e-9) {
        save_of(s, &before);
        err[0] = '\0';
        rc = lugre_sim_step(s, &out, err, sizeof err);
        if (rc != LUGRE_OK)
            break;
    }
    assert_int_equal(rc, LUGRE_EUNSTABLE);
    if (!strstr(err, "stability"))
        fail_msg("reason does not mention stability: '%s'", err);
    save_of(s, &after);
    assert_true(saved_same(&before, &after));
    /* and failing again from there is deterministic and again changes nothing */
    double t_fail = lugre_sim_time(s);
    uint64_t n_fail = lugre_sim_step_index(s);
    rc = lugre_sim_step(s, &out, err, sizeof err);
    assert_int_equal(rc, LUGRE_EUNSTABLE);
    save_of(s, &after);
    assert_true(saved_same(&before, &after));
    assert_true(lugre_sim_time(s) == t_fail);
    lugre_sim_destroy(&s);

    /* The same failing step with an input change and a parameter patch queued (same values, so
     * the same trajectory): the failed step must give both back, still queued. */
    s = make_sim(&m, &o);
    for (uint64_t i = 0; i < n_fail; i++)
        step_ok(s, &out);
    lugre_inputs in = m.in;
    lugre_params p = m.p;
    uint32_t ver = 0;
    assert_int_equal(lugre_sim_set_inputs(s, &in, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugre_sim_configure(s, &p, &ver, err, sizeof err), LUGRE_OK);
    assert_int_equal(ver, 2);
    save_of(s, &before);
    assert_true(before.has_pending == 1 && before.has_pending_in == 1);
    rc = lugre_sim_step(s, &out, err, sizeof err);
    assert_int_equal(rc, LUGRE_EUNSTABLE);
    save_of(s, &after);
    assert_true(saved_same(&before, &after));
    assert_int_equal(lugre_sim_config_version(s), 2);
    lugre_sim_destroy(&s);
}

/* Reference: BDF at rtol 1e-10 (agrees with DOPRI5, see above); RK4 at h = 1e-4 keeps
 * h |lambda| <~ 0.3 and must run to 5 s and agree to 1e-4 (its error ~ (h lambda)^4 on the fast
 * modes, which decay, and h^4 on the slow ones). */
static void test_rk4_small_step_agrees_with_bdf(void **state)
{
    (void)state;
    lugre_model m = paper_model();
    lugre_solver_opts ob = tight_opts(LUGRE_METHOD_BDF);
    lugre_solver_opts o4 = sim_opts(LUGRE_METHOD_RK4, 1e-6, 1e-10, 1e-4);
    lugre_sim *sb = make_sim(&m, &ob), *s4 = make_sim(&m, &o4);
    lugre_step_out a, b;
    run_steps(sb, 500, &a);
    run_steps(s4, 500, &b);
    double d = state_diff(&b.s, &a.s);
    if (d > 1e-4)
        fail_msg("t = 5: rk4 (x %.8g l %.8g v %.8g z %.8g) vs bdf (x %.8g l %.8g v %.8g z %.8g): "
                 "scaled difference %.3g",
                 b.s.x, b.s.l, b.s.v, b.s.z, a.s.x, a.s.l, a.s.v, a.s.z, d);
    lugre_sim_destroy(&sb);
    lugre_sim_destroy(&s4);
}

/* ---- parameter changes -------------------------------------------------------------------- */

/* Reference: sim.h (configure queues for the next step boundary, returns the new version; the
 * step reports the configuration it ran with) and the closed form: the undamped viscous model
 * (c = 0, w0 = sqrt 2) until t_b = 1, then k = 8 (w = sqrt 8) from the exact boundary state:
 * l = l_b cos w tau - (v_b / w) sin w tau, v = l_b w sin w tau + v_b cos w tau, x = x_b + l_b - l.
 */
static void test_configure_at_step_boundary(void **state)
{
    (void)state;
    lugre_model m = viscous_model(0.0);
    lugre_solver_opts o = tight_opts(LUGRE_METHOD_BDF);
    lugre_sim *s = make_sim(&m, &o);
    lugre_step_out out;
    int bad = 0;
    assert_int_equal(lugre_sim_config_version(s), 1);
    for (int i = 0; i < 100; i++) {
        step_ok(s, &out);
        EXPECT(bad, out.config_version == 1, "step %d ran with version %u", i, out.config_version);
    }
    lugre_params p = *lugre_sim_params(s);
    p.k = 8.0;
    uint32_t ver = 0;
    char err[ERRLEN] = "";
    assert_int_equal(lugre_sim_configure(s, &p, &ver, err, sizeof err), LUGRE_OK);
    assert_int_equal(ver, 2);
    assert_int_equal(lugre_sim_config_version(s), 2);
    assert_true(lugre_sim_params(s)->k == 2.0); /* not in force before the boundary */

    double tb = 1.0, xb, lb, vb, w = sqrt(8.0);
    viscous_exact(1.0, 2.0, 0.0, 1.0, tb, &xb, &lb, &vb);
    double worst = 0;
    for (int i = 1; i <= 200; i++) {
        step_ok(s, &out);
        EXPECT(bad, out.config_version == 2, "step after configure ran with version %u",
               out.config_version);
        double tau = out.t - tb;
        double l = lb * cos(w * tau) - vb / w * sin(w * tau);
        double v = lb * w * sin(w * tau) + vb * cos(w * tau);
        double x = xb + lb - l;
        worst = fmax(worst, fmax(fabs(out.s.l - l), fmax(fabs(out.s.v - v), fabs(out.s.x - x))));
    }
    assert_true(lugre_sim_params(s)->k == 8.0);
    EXPECT(bad, worst <= 1e-6, "after k = 8: error %.3g against the closed form", worst);

    /* a second configure before the boundary replaces the first */
    p.k = 0.5;
    assert_int_equal(lugre_sim_configure(s, &p, &ver, err, sizeof err), LUGRE_OK);
    assert_int_equal(ver, 3);
    p.k = 4.0;
    assert_int_equal(lugre_sim_configure(s, &p, &ver, err, sizeof err), LUGRE_OK);
    assert_int_equal(ver, 4);
    step_ok(s, &out);
    EXPECT(bad, out.config_version == 4, "replaced patch: ran with version %u", out.config_version);
    EXPECT(bad, lugre_sim_params(s)->k == 4.0, "replaced patch: k = %g", lugre_sim_params(s)->k);
    lugre_sim_destroy(&s);
    assert_int_equal(bad, 0);
}

/* Reference: lugre_params_validate's documented rules (m > 0, Fs >= Fc, finite values, known
 * law): an invalid patch is refused with LUGRE_EINVAL and a reason, and changes nothing, not
 * even a valid patch already queued. */
static void test_configure_rejects_invalid(void **state)
{
    (void)state;
    lugre_model m = paper_model();
    lugre_solver_opts o = tight_opts(LUGRE_METHOD_BDF);
    lugre_sim *s = make_sim(&m, &o);
    lugre_step_out out;
    run_steps(s, 10, &out);
    lugre_params good = *lugre_sim_params(s);
    good.sigma2 = 0.25;
    uint32_t ver = 0;
    char err[ERRLEN] = "";
    assert_int_equal(lugre_sim_configure(s, &good, &ver, err, sizeof err), LUGRE_OK);
    assert_int_equal(ver, 2);

    lugre_params bad_p[5];
    for (int i = 0; i < 5; i++)
        bad_p[i] = good;
    bad_p[0].m = -1;
    bad_p[1].Fs = bad_p[1].Fc * 0.5; /* Fs < Fc */
    bad_p[2].sigma0 = NAN;
    bad_p[3].law = (lugre_law_id)7;
    bad_p[4].k = INFINITY;
    int bad = 0;
    for (int i = 0; i < 5; i++) {
        lugre_sim_saved before, after;
        save_of(s, &before);
        uint32_t v2 = 12345;
        err[0] = '\0';
        int rc = lugre_sim_configure(s, &bad_p[i], &v2, err, sizeof err);
        save_of(s, &after);
        EXPECT(bad, rc == LUGRE_EINVAL, "invalid patch %d accepted (rc %d)", i, rc);
        EXPECT(bad, strlen(err) > 0, "invalid patch %d: no reason", i);
        EXPECT(bad, saved_same(&before, &after), "invalid patch %d changed the simulator", i);
        EXPECT(bad, lugre_sim_config_version(s) == 2, "invalid patch %d bumped the version", i);
    }
    step_ok(s, &out);
    EXPECT(bad, out.config_version == 2, "the queued valid patch was lost: version %u",
           out.config_version);
    EXPECT(bad, lugre_sim_params(s)->sigma2 == 0.25, "the queued valid patch was not applied");
    lugre_sim_destroy(&s);
    assert_int_equal(bad, 0);
}

/* ---- inputs ------------------------------------------------------------------------------- */

/* Reference: sim.h (inputs take effect from the next step) and the closed form of the undamped
 * viscous model with constant inputs: l' = vp - v, m v' = k l + u give L'' = -(k/m) L for
 * L = l + u/k, so from the boundary (t_b = 1, exact state of the first phase):
 *   l = (l_b + u/k) cos w tau + ((vp - v_b) / w) sin w tau - u/k,  v = vp - l',
 *   x = x_b + vp tau - (l - l_b).  Also: l' = vp - v changes sign with vp while stuck. */
static void test_inputs_at_step_boundary(void **state)
{
    (void)state;
    lugre_model m = viscous_model(0.0);
    lugre_solver_opts o = tight_opts(LUGRE_METHOD_BDF);
    lugre_sim *s = make_sim(&m, &o);
    lugre_step_out out;
    char err[ERRLEN] = "";
    int bad = 0;
    run_steps(s, 100, &out);

    /* invalid inputs are refused and change nothing */
    lugre_inputs nan_vp = {NAN, 0}, inf_u = {0, INFINITY}, big = {2e6, 0};
    const lugre_inputs *invalid[3] = {&nan_vp, &inf_u, &big};
    for (int i = 0; i < 3; i++) {
        lugre_sim_saved before, after;
        save_of(s, &before);
        err[0] = '\0';
        int rc = lugre_sim_set_inputs(s, invalid[i], err, sizeof err);
        save_of(s, &after);
        EXPECT(bad, rc == LUGRE_EINVAL && strlen(err) > 0, "invalid input %d: rc %d '%s'", i, rc,
               err);
        EXPECT(bad, saved_same(&before, &after), "invalid input %d changed the simulator", i);
    }

    const double vp = 1.5, u = 0.7, k = 2.0, w = sqrt(2.0), tb = 1.0;
    lugre_inputs in = {vp, u};
    assert_int_equal(lugre_sim_set_inputs(s, &in, err, sizeof err), LUGRE_OK);
    EXPECT(bad, lugre_sim_inputs(s)->vp == 0.0, "inputs in force before the boundary");
    double xb, lb, vb;
    viscous_exact(1.0, 2.0, 0.0, 1.0, tb, &xb, &lb, &vb);
    double worst = 0;
    for (int i = 1; i <= 200; i++) {
        step_ok(s, &out);
        double tau = out.t - tb;
        double A = lb + u / k, B = (vp - vb) / w;
        double l = A * cos(w * tau) + B * sin(w * tau) - u / k;
        double ldot = -A * w * sin(w * tau) + B * w * cos(w * tau);
        double v = vp - ldot;
        double x = xb + vp * tau - (l - lb);
        worst = fmax(worst, fmax(fabs(out.s.l - l), fmax(fabs(out.s.v - v), fabs(out.s.x - x))));
    }
    EXPECT(bad, lugre_sim_inputs(s)->vp == vp && lugre_sim_inputs(s)->u == u,
           "inputs not in force after the boundary");
    EXPECT(bad, worst <= 1e-6, "after vp = 1.5, u = 0.7: error %.3g against the closed form",
           worst);
    lugre_sim_destroy(&s);

    /* paper-fig4 while stuck (v ~ 0): l' = vp - v > 0 at vp = 2, < 0 right after vp = -2 */
    lugre_model pm = paper_model();
    s = make_sim(&pm, &o);
    run_steps(s, 10, &out);
    double l1 = out.s.l;
    step_ok(s, &out);
    EXPECT(bad, out.s.l > l1, "vp = 2: l did not grow");
    lugre_inputs rev = {-2.0, 0.0};
    assert_int_equal(lugre_sim_set_inputs(s, &rev, err, sizeof err), LUGRE_OK);
    double l2 = out.s.l;
    step_ok(s, &out);
    EXPECT(bad, out.s.l < l2, "vp = -2: l did not shrink in the next step (%.12g -> %.12g)", l2,
           out.s.l);
    lugre_sim_destroy(&s);
    assert_int_equal(bad, 0);
}

/* ---- reset -------------------------------------------------------------------------------- */

/* Reference: sim.h: reset returns to the initial state and inputs at t = 0 with metrics cleared
 * (no cycles or breakaways, first breakaway NaN, mean velocity NaN at t = 0) and step index 0;
 * a queued input change is dropped. A run after reset follows a fresh simulator's run. */
static void test_reset(void **state)
{
    (void)state;
    lugre_model m = paper_model();
    lugre_solver_opts o = tight_opts(LUGRE_METHOD_BDF);
    lugre_sim *s = make_sim(&m, &o), *fresh = make_sim(&m, &o);
    lugre_step_out out, ref;
    run_steps(s, 300, &out);
    lugre_metrics mt;
    lugre_sim_metrics(s, &mt);
    assert_true(mt.breakaways >= 1); /* the run got past the first slip */
    lugre_inputs rev = {-1.0, 0.5};
    char err[ERRLEN] = "";
    assert_int_equal(lugre_sim_set_inputs(s, &rev, err, sizeof err), LUGRE_OK);

    lugre_sim_reset(s);
    int bad = 0;
    EXPECT(bad, lugre_sim_time(s) == 0.0, "t = %g after reset", lugre_sim_time(s));
    EXPECT(bad, lugre_sim_step_index(s) == 0, "step index after reset");
    lugre_state st;
    lugre_sim_state(s, &st);
    EXPECT(bad, memcmp(&st, &m.x0, sizeof st) == 0, "state after reset is not x0");
    EXPECT(bad, lugre_sim_inputs(s)->vp == m.in.vp && lugre_sim_inputs(s)->u == m.in.u,
           "inputs after reset");
    lugre_sim_metrics(s, &mt);
    EXPECT(bad, mt.cycles == 0 && mt.breakaways == 0, "metrics counters after reset");
    EXPECT(bad, isnan(mt.first_breakaway), "first breakaway after reset = %g", mt.first_breakaway);
    EXPECT(bad, isnan(mt.mean_velocity), "mean velocity at t = 0 after reset = %g",
           mt.mean_velocity);
    EXPECT(bad, mt.time_in_stick == 0.0, "time in stick after reset = %g", mt.time_in_stick);

    for (int i = 0; i < 300; i++) {
        step_ok(s, &out);
        step_ok(fresh, &ref);
    }
    EXPECT(bad, out.step_index == 300 && fabs(out.t - 3.0) < 1e-12, "index/time after rerun");
    EXPECT(bad, lugre_sim_inputs(s)->vp == m.in.vp, "queued input survived reset");
    double d = state_diff(&out.s, &ref.s);
    EXPECT(bad, d <= 1e-9, "run after reset differs from a fresh run by %.3g", d);
    lugre_metrics m1, m2;
    lugre_sim_metrics(s, &m1);
    lugre_sim_metrics(fresh, &m2);
    EXPECT(bad, m1.breakaways == m2.breakaways && m1.cycles == m2.cycles,
           "metrics after rerun: %llu/%llu breakaways", (unsigned long long)m1.breakaways,
           (unsigned long long)m2.breakaways);
    lugre_sim_destroy(&s);
    lugre_sim_destroy(&fresh);
    assert_int_equal(bad, 0);
}

/* ---- save / restore ----------------------------------------------------------------------- */

/* Runs 300 steps, saves, runs 300 more (A); restores into the same simulator (B) and into a new
 * one made from saved.model / saved.opts (C), 300 steps each. Returns the three final states. */
static void save_restore_run(const lugre_solver_opts *o, lugre_step_out fin[3],
                             lugre_sim_saved end[3])
{
    lugre_model m = paper_model();
    lugre_sim *s = make_sim(&m, o);
    lugre_step_out out;
    run_steps(s, 300, &out);
    lugre_sim_saved sv;
    save_of(s, &sv);
    run_steps(s, 300, &fin[0]);
    save_of(s, &end[0]);

    char err[ERRLEN] = "";
    if (lugre_sim_restore(s, &sv, err, sizeof err) != LUGRE_OK)
        fail_msg("restore into the same simulator: %s", err);
    assert_true(lugre_sim_step_index(s) == 300);
    assert_true(lugre_sim_time(s) == sv.t);
    run_steps(s, 300, &fin[1]);
    save_of(s, &end[1]);

    lugre_sim *s2 = make_sim(&sv.model, &sv.opts);
    if (lugre_sim_restore(s2, &sv, err, sizeof err) != LUGRE_OK)
        fail_msg("restore into a new simulator: %s", err);
    run_steps(s2, 300, &fin[2]);
    save_of(s2, &end[2]);
    lugre_sim_destroy(&s);
    lugre_sim_destroy(&s2);
}

/* Reference: the uninterrupted run A; sim.h: a restore re-integrates from the last restart
 * point and arrives with the integrator's whole history (BDF's order, step size, Nordsieck
 * array), so B and C continue as A did, bit for bit, for every adaptive method. */
static void test_save_restore_bdf(void **state)
{
    (void)state;
    const lugre_method ms[] = {LUGRE_METHOD_BDF, LUGRE_METHOD_DOPRI5, LUGRE_METHOD_DIRK};
    int bad = 0;
    for (size_t mi = 0; mi < sizeof ms / sizeof ms[0]; mi++) {
        lugre_solver_opts o = tight_opts(ms[mi]);
        lugre_step_out fin[3];
        lugre_sim_saved end[3];
        save_restore_run(&o, fin, end);
        for (int k = 1; k < 3; k++)
            EXPECT(bad, saved_same(&end[k], &end[0]),
                   "%s: restored run %c not bit for bit as the original (v %.17g vs %.17g)",
                   lugre_method_name(ms[mi]), k == 1 ? 'B' : 'C', end[k].y[LUGRE_IV],
                   end[0].y[LUGRE_IV]);
    }
    assert_int_equal(bad, 0);
}

/* Reference: the uninterrupted run A. RK4 at a fixed step has no history beyond the state, so
 * the continuation after restore must be the same arithmetic: bit for bit. */
static void test_save_restore_rk4_bitwise(void **state)
{
    (void)state;
    lugre_solver_opts o = sim_opts(LUGRE_METHOD_RK4, 1e-6, 1e-10, 1e-4);
    lugre_step_out fin[3];
    lugre_sim_saved end[3];
    save_restore_run(&o, fin, end);
    int bad = 0;
    for (int k = 1; k < 3; k++) {
        EXPECT(bad, memcmp(end[k].y, end[0].y, sizeof end[0].y) == 0,
               "rk4: run %c not bitwise equal: v %.17g vs %.17g (diff %.3g)", k == 1 ? 'B' : 'C',
               end[k].y[LUGRE_IV], end[0].y[LUGRE_IV], state_diff(&fin[k].s, &fin[0].s));
        EXPECT(bad, saved_same(&end[k], &end[0]), "rk4: saved state %c differs from A",
               k == 1 ? 'B' : 'C');
    }
    assert_int_equal(bad, 0);
}

/* Reference: sim.h: restore validates everything it reads; a corrupted or foreign saved state
 * is refused with LUGRE_EINVAL and a reason, and the simulator stays as it was. */
static void test_restore_rejects_corrupt(void **state)
{
    (void)state;
    lugre_model m = paper_model();
    lugre_solver_opts o = tight_opts(LUGRE_METHOD_BDF);
    lugre_sim *s = make_sim(&m, &o);
    lugre_step_out out;
    run_steps(s, 50, &out);
    lugre_sim_saved good;
    save_of(s, &good);
    run_steps(s, 7, &out); /* the simulator is now elsewhere than the save */

    enum { NBAD = 14 };
    lugre_sim_saved badv[NBAD];
    const char *what[NBAD] = {"layout",          "NaN state",        "t != step_index dt",
                              "rtol differs",    "method differs",   "m = -1",
                              "NaN input",       "has_pending = 2",  "active > config version",
                              "Fs < Fc patch",   "infinite z",       "restart after the state",
                              "replay too long", "NaN restart point"};
    for (int i = 0; i < NBAD; i++)
        badv[i] = good;
    badv[0].layout = LUGRE_SAVED_LAYOUT + 1;
    badv[1].y[LUGRE_IV] = NAN;
    badv[2].t = good.t + 0.5 * DT;
    badv[3].opts.rtol = 1e-6;
    badv[4].opts.method = LUGRE_METHOD_DOPRI5;
    badv[5].model.p.m = -1;
    badv[6].in.vp = NAN;
    badv[7].has_pending = 2;
    badv[8].active_version = good.config_version + 1;
    badv[9].has_pending = 1;
    badv[9].pending = good.model.p;
    badv[9].pending.Fs = good.model.p.Fc / 2;
    badv[10].y[LUGRE_IZ] = INFINITY;
    badv[11].restart_index = good.step_index + 1;
    badv[12].step_index = good.restart_index + LUGRE_RESTART_EVERY + 1;
    badv[12].t = (double)badv[12].step_index * good.opts.dt;
    badv[13].restart_y[LUGRE_IV] = NAN;
    int bad = 0;
    for (int i = 0; i < NBAD; i++) {
        lugre_sim_saved before, after;
        save_of(s, &before);
        char err[ERRLEN] = "";
        int rc = lugre_sim_restore(s, &badv[i], err, sizeof err);
        save_of(s, &after);
        EXPECT(bad, rc == LUGRE_EINVAL, "corrupt save (%s) accepted: rc %d", what[i], rc);
        EXPECT(bad, strlen(err) > 0, "corrupt save (%s): no reason", what[i]);
        EXPECT(bad, saved_same(&before, &after), "corrupt save (%s) changed the simulator",
               what[i]);
    }
    /* the untouched save is still accepted */
    char err[ERRLEN] = "";
    assert_int_equal(lugre_sim_restore(s, &good, err, sizeof err), LUGRE_OK);
    assert_true(lugre_sim_step_index(s) == 50);
    lugre_sim_destroy(&s);
    assert_int_equal(bad, 0);
}

/* Reference: sim.h: a save whose re-integration does not arrive at its state bit for bit (as
 * from another build or CPU) is taken as it is, the integrator restarts there, and
 * lugre_sim_exact() says so; the next exact restore clears it. */
static void test_restore_inexact_taken_as_is(void **state)
{
    (void)state;
    lugre_model m = paper_model();
    lugre_solver_opts o = tight_opts(LUGRE_METHOD_BDF);
    lugre_sim *s = make_sim(&m, &o);
    lugre_step_out out;
    run_steps(s, 120, &out);
    lugre_sim_saved good, other;
    save_of(s, &good);
    assert_true(good.restart_index == 0);
    other = good;
    other.y[LUGRE_IV] = nextafter(good.y[LUGRE_IV], INFINITY); /* the last bit differs */
    char err[ERRLEN] = "";
    assert_int_equal(lugre_sim_restore(s, &other, err, sizeof err), LUGRE_OK);
    assert_false(lugre_sim_exact(s));
    lugre_sim_saved now;
    save_of(s, &now);
    assert_memory_equal(now.y, other.y, sizeof now.y);
    assert_true(now.restart_index == other.step_index); /* restarted at the saved state */
    assert_memory_equal(now.restart_y, other.y, sizeof now.y);
    assert_int_equal(lugre_sim_restore(s, &good, err, sizeof err), LUGRE_OK);
    assert_true(lugre_sim_exact(s));
    lugre_sim_destroy(&s);
}

static long solver_steps(const lugre_sim *s)
{
    lugre_work w;
    lugre_sim_work(s, &w);
    return w.steps;
}

/* Reference: sim.h (lugre_sim_set_replay_budget): a restore re-integrates at most the replay
 * budget of solver steps, by default max_internal_steps, plus one step; past it the saved
 * state is taken as it is, as for a save from another build, and lugre_sim_inexact() says
 * LUGRE_INEXACT_BUDGET. RK4 at fixed_step dt / 100 makes every step exactly 100 solver
 * steps, so 300 steps since the restart point are 30000 to re-integrate, against a budget
 * of 200 (regression: a crafted snapshot made one Restore re-integrate up to 1000 steps of
 * max_internal_steps each). */
static void test_restore_over_replay_budget(void **state)
{
    (void)state;
    lugre_model m = paper_model();
    lugre_solver_opts o = sim_opts(LUGRE_METHOD_RK4, 1e-6, 1e-10, DT / 100);
    o.max_internal_steps = 200;
    lugre_sim *s = make_sim(&m, &o);
    lugre_step_out out;
    run_steps(s, 300, &out);
    lugre_sim_saved sv;
    save_of(s, &sv);
    assert_true(sv.restart_index == 0);

    lugre_sim *r = make_sim(&sv.model, &sv.opts);
    long w0 = solver_steps(r);
    char err[ERRLEN] = "";
    assert_int_equal(lugre_sim_restore(r, &sv, err, sizeof err), LUGRE_OK);
    long spent = solver_steps(r) - w0;
    if (spent > 2 * o.max_internal_steps)
        fail_msg("the restore re-integrated %ld solver steps, budget %ld", spent,
                 o.max_internal_steps);
    assert_false(lugre_sim_exact(r));
    assert_int_equal(lugre_sim_inexact(r), LUGRE_INEXACT_BUDGET);
    assert_non_null(strstr(lugre_inexact_text(LUGRE_INEXACT_BUDGET), "budget"));
    lugre_sim_saved now;
    save_of(r, &now); /* taken as it is, restarted there */
    assert_memory_equal(now.y, sv.y, sizeof now.y);
    assert_true(now.step_index == sv.step_index && now.t == sv.t);
    assert_true(now.restart_index == sv.step_index);
    run_steps(r, 10, &out); /* and it goes on */
    assert_true(lugre_sim_step_index(r) == 310);

    /* a larger budget re-integrates the whole way, bit for bit */
    lugre_sim_set_replay_budget(r, 100 * 300 + 1);
    assert_int_equal(lugre_sim_restore(r, &sv, err, sizeof err), LUGRE_OK);
    assert_true(lugre_sim_exact(r));
    assert_int_equal(lugre_sim_inexact(r), LUGRE_EXACT);
    lugre_sim_destroy(&r);
    lugre_sim_destroy(&s);
}

/* Reference: sim.h: a failed step is undone by re-integration from the restart point, within
 * the same replay budget; past it the step is still undone (the simulator is bit for bit as
 * before the call but for its restart point, now there: the integrator restarts there),
 * lugre_sim_exact() says so and the step's err names the budget. RK4 at fixed_step = dt is refused
 * past its stability limit (as in test_rk4_too_large_step_is_refused) after more steps than the
 * budget of 3. */
static void test_failed_step_over_replay_budget(void **state)
{
    (void)state;
    lugre_model m = paper_model();
    lugre_solver_opts o = sim_opts(LUGRE_METHOD_RK4, 1e-6, 1e-10, 0.0);
    o.max_internal_steps = 3;
    lugre_sim *s = make_sim(&m, &o);
    lugre_sim_saved before, after;
    char err[ERRLEN] = "";
    int rc = LUGRE_OK;
    lugre_step_out out;
    long w0 = 0;
    while (lugre_sim_time(s) < 5.0 - 1e-9) {
        save_of(s, &before);
        w0 = solver_steps(s);
        err[0] = '\0';
        rc = lugre_sim_step(s, &out, err, sizeof err);
        if (rc != LUGRE_OK)
            break;
    }
    assert_int_equal(rc, LUGRE_EUNSTABLE);
    assert_true(before.step_index - before.restart_index > 3 * (uint64_t)o.max_internal_steps);
    long spent = solver_steps(s) - w0;
    if (spent > 3 * o.max_internal_steps)
        fail_msg("the failed step and its undo took %ld solver steps, budget %ld", spent,
                 o.max_internal_steps);
    save_of(s, &after);
    lugre_sim_saved want = before; /* with the restart point moved to the step boundary */
    want.restart_index = before.step_index;
    memcpy(want.restart_y, before.y, sizeof want.restart_y);
    assert_true(saved_same(&want, &after));
    assert_false(lugre_sim_exact(s));
    assert_int_equal(lugre_sim_inexact(s), LUGRE_INEXACT_BUDGET);
    if (!strstr(err, "stability") || !strstr(err, "replay budget"))
        fail_msg("reason does not name stability and the replay budget: '%s'", err);
    /* failing again from there re-integrates nothing and changes nothing */
    assert_int_equal(lugre_sim_step(s, &out, err, sizeof err), LUGRE_EUNSTABLE);
    save_of(s, &before);
    assert_true(saved_same(&want, &before));
    lugre_sim_destroy(&s);
}

/* Reference: sim.h (lugre_sim_step), lugre_solver_opts.max_internal_steps bounds the solver
 * steps of one communication step, stick/slip stops included. BDF with max_step 1e-3 takes
 * at least 20000 solver steps for one step of 20 s of paper-fig4, which stops at several
 * stick/slip events on the way, each part below the limit of 5000: the step must fail as too much
 * work and be undone (regression: the limit held per part between events, so one step could
 * take the limit times 100000 stops; a fuzzed snapshot held the fuzzer 32 s). */
static void test_max_internal_steps_spans_events(void **state)
{
    (void)state;
    lugre_model m = paper_model();
    lugre_solver_opts o = sim_opts(LUGRE_METHOD_BDF, 1e-6, 1e-10, 0.0);
    o.dt = 20.0;
    o.max_step = 1e-3;
    o.max_internal_steps = 5000;
    lugre_sim *s = make_sim(&m, &o);
    lugre_sim_saved before, after;
    save_of(s, &before);
    long w0 = solver_steps(s);
    char err[ERRLEN] = "";
    lugre_step_out out;
    int rc = lugre_sim_step(s, &out, err, sizeof err);
    assert_int_equal(rc, LUGRE_ESOLVER);
    if (!strstr(err, "max_internal_steps"))
        fail_msg("reason does not name max_internal_steps: '%s'", err);
    long spent = solver_steps(s) - w0;
    if (spent > o.max_internal_steps)
        fail_msg("the failed step took %ld solver steps, limit %ld", spent, o.max_internal_steps);
    save_of(s, &after);
    assert_true(saved_same(&before, &after));
    assert_true(lugre_sim_exact(s));

    /* the same step with room for it passes, stopping at events on the way */
    o.max_internal_steps = 100000;
    lugre_sim *t = make_sim(&m, &o);
    step_ok(t, &out);
    assert_true(out.n_events >= 2);
    lugre_sim_destroy(&t);
    lugre_sim_destroy(&s);
}

/* ---- construction ------------------------------------------------------------------------- */

/* Reference: lugre_model_validate / lugre_solver_opts_validate's documented ranges; sim.h:
 * destroy accepts NULL and a pointer to NULL. */
static void test_new_rejects_invalid_and_destroy_null(void **state)
{
    (void)state;
    lugre_model good = paper_model();
    lugre_solver_opts go = tight_opts(LUGRE_METHOD_BDF);
    enum { NM = 7, NO = 11 };
    lugre_model bm[NM];
    for (int i = 0; i < NM; i++)
        bm[i] = good;
    bm[0].p.m = 0;
    bm[1].p.m = -1;
    bm[2].p.Fs = good.p.Fc / 2;
    bm[3].in.vp = NAN;
    bm[4].p.law = (lugre_law_id)5;
    bm[5].x0.l = NAN;
    bm[6].p.sigma0 = 0;
    lugre_solver_opts bo[NO];
    for (int i = 0; i < NO; i++)
        bo[i] = go;
    bo[0].dt = 0;
    bo[1].dt = NAN;
    bo[2].rtol = 0;
    bo[3].atol = 0;
    bo[4].fixed_step = 2 * go.dt;
    bo[5].method = (lugre_method)9;
    bo[6].max_internal_steps = -1;
    bo[7].max_step = -1;
    bo[8].dt = 4.9406564584124654e-324; /* the least double: every method stepped to NaN */
    bo[9].dt = 0.99e-9;
    bo[10].max_step = go.dt / 2e7; /* a subnormal one made CVODE's root finding spin */
    int bad = 0;
    for (int i = 0; i < NM + NO; i++) {
        lugre_sim *s = (lugre_sim *)&bad; /* must come back NULL */
        char err[ERRLEN] = "";
        int rc = i < NM ? lugre_sim_new(&s, &bm[i], &go, err, sizeof err)
                        : lugre_sim_new(&s, &good, &bo[i - NM], err, sizeof err);
        EXPECT(bad, rc == LUGRE_EINVAL, "invalid %s %d accepted: rc %d", i < NM ? "model" : "opts",
               i < NM ? i : i - NM, rc);
        EXPECT(bad, strlen(err) > 0, "invalid %s %d: no reason", i < NM ? "model" : "opts",
               i < NM ? i : i - NM);
        EXPECT(bad, s == NULL, "invalid %s %d: *out not NULL", i < NM ? "model" : "opts",
               i < NM ? i : i - NM);
        if (rc == LUGRE_OK)
            lugre_sim_destroy(&s);
    }
    lugre_sim_destroy(NULL);
    lugre_sim *s = NULL;
    lugre_sim_destroy(&s);
    assert_null(s);
    s = make_sim(&good, &go);
    lugre_sim_destroy(&s);
    assert_null(s);
    assert_int_equal(bad, 0);
}

/* Allocation inside a step is not tested: wrapping malloc is not portable; simulator.c and
 * integrator.c take all memory in _new() by construction (checked by reading the code). */

/* Reference: a mass at rest rings down to |v| ~ 1e-160 and to subnormals; the events must
 * stay events (regression: v ~ 1e-159 gave "more than 100000 events in one step", and a
 * subnormal v CVODE's "root found at and very near t"). Both states come from a controller
 * holding the capsule with vp = 0; 30 s of rest must step cleanly with few events. */
/* A restart just before v reaches the stick threshold (bench_fmu's variable steps found it):
 * the root is located at t ~ 7e-5, where CVODE's probe step does not move v by an ulp, and an
 * exact 0 of v - vth at the root and at the probe was "root found at and very near t". */
static void test_threshold_root_near_a_restart(void **state)
{
    (void)state;
    lugre_model m = paper_model();
    m.x0.x = 66.108051910206441;
    m.x0.l = 2.8519480897937828;
    m.x0.v = 0.04992709692100139;
    m.x0.z = 0.0017430277461878102;
    lugre_solver_opts o;
    lugre_solver_opts_default(&o);
    lugre_sim *s = make_sim(&m, &o);
    lugre_step_out out;
    run_steps(s, 10, &out);
    assert_true(out.s.v > 0.05);
    lugre_sim_destroy(&s);
}

static void test_tiny_velocity_at_rest(void **state)
{
    (void)state;
    const char *const cases[][3] = {
        {"l0=1.3616461896002507e-161", "v0=1.4729785952797763e-159", "z0=1.5445833336022414e-160"},
        {"l0=0", "v0=4.9406564584124654e-324", "z0=0"},
    };
    for (size_t c = 0; c < 2; c++) {
        lugre_model m;
        char err[256];
        assert_int_equal(lugre_model_preset(&m, "paper-fig4", err, sizeof err), LUGRE_OK);
        for (int i = 0; i < 3; i++)
            assert_int_equal(lugre_model_set(&m, cases[c][i], err, sizeof err), LUGRE_OK);
        m.in.vp = 0;
        lugre_solver_opts o;
        lugre_solver_opts_default(&o);
        lugre_sim *s = NULL;
        assert_int_equal(lugre_sim_new(&s, &m, &o, err, sizeof err), LUGRE_OK);
        lugre_step_out out;
        unsigned events = 0;
        for (int i = 0; i < 3000; i++) {
            int rc = lugre_sim_step(s, &out, err, sizeof err);
            if (rc != LUGRE_OK)
                fail_msg("case %zu step %d: %s", c, i, err);
            events += out.n_events + out.events_dropped;
        }
        assert_true(events < 200);
        assert_true(fabs(out.s.v) < 1e-100);
        lugre_sim_destroy(&s);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_viscous_oscillator_closed_form),
        cmocka_unit_test(test_steady_sliding),
        cmocka_unit_test(test_bdf_dopri5_agree_on_paper_case),
        cmocka_unit_test(test_dirk_agrees_with_bdf_on_paper_case),
        cmocka_unit_test(test_first_slip_event),
        cmocka_unit_test(test_rk4_too_large_step_is_refused),
        cmocka_unit_test(test_rk4_small_step_agrees_with_bdf),
        cmocka_unit_test(test_configure_at_step_boundary),
        cmocka_unit_test(test_configure_rejects_invalid),
        cmocka_unit_test(test_inputs_at_step_boundary),
        cmocka_unit_test(test_reset),
        cmocka_unit_test(test_save_restore_bdf),
        cmocka_unit_test(test_save_restore_rk4_bitwise),
        cmocka_unit_test(test_restore_rejects_corrupt),
        cmocka_unit_test(test_restore_inexact_taken_as_is),
        cmocka_unit_test(test_restore_over_replay_budget),
        cmocka_unit_test(test_failed_step_over_replay_budget),
        cmocka_unit_test(test_max_internal_steps_spans_events),
        cmocka_unit_test(test_new_rejects_invalid_and_destroy_null),
        cmocka_unit_test(test_tiny_velocity_at_rest),
        cmocka_unit_test(test_threshold_root_near_a_restart),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
