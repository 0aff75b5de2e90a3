/* paper_claims.c: the paper's claims (docs/paper-claims.md), each with the criterion it is
 * judged by and a verdict computed from the measured numbers; nothing here knows the answer.
 * The tolerances are those of tests/test_paper.c where it has them. Where a claim fails, the
 * mechanics estimate that explains the model's number is given beside it (test_paper.c's):
 * a slip is half an oscillation of the mass on the spring, pi sqrt(m/k), and the velocity
 * swings about vp with amplitude sqrt(vp^2 + ((Fs - Fc) / sqrt(k m))^2). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "paper.h"

const char *paper_verdict_name(paper_verdict v)
{
    switch (v) {
    case PAPER_HOLDS:
        return "holds";
    case PAPER_FAILS:
        return "does not hold";
    case PAPER_UNDETERMINED:
        break;
    }
    return "undetermined";
}

static const paper_result *s_get(const paper_result *res, size_t n, const char *preset)
{
    for (size_t i = 0; i < n; i++)
        if (res[i].ok && strcmp(res[i].st->preset, preset) == 0)
            return &res[i];
    return NULL;
}

static double s_end(const paper_result *r)
{
    return (double)r->steps * r->dt;
}

/* Still stick-slipping at the end: at least 3 cycles, the last one ending within two periods
 * of the end of the run (a decaying oscillation stops coming back to stick). */
static int s_cycling(const paper_result *r)
{
    return r->m.cycles >= 3 && isfinite(r->m.period) && isfinite(r->last_stick_start) &&
           r->last_stick_start >= s_end(r) - 2 * r->m.period;
}

static double s_rel(double a, double b)
{
    return fabs(a - b) / fabs(b);
}

static double s_peak_estimate(const paper_result *r)
{
    double a = (r->p.Fs - r->p.Fc) / sqrt(r->p.k * r->p.m);
    return r->in.vp + sqrt(r->in.vp * r->in.vp + a * a);
}

static int s_missing(paper_claim *c, const char *what)
{
    snprintf(c->measured, sizeof c->measured, "no result: the run of %s failed", what);
    c->verdict = PAPER_UNDETERMINED;
    return 1;
}

static void s_fig4(const paper_result *res, size_t n, paper_claim *c)
{
    c->claim = "all four curves are periodic, and the period is 4.75 s";
    c->where = "Figure 4";
    c->criterion = "at least 3 cycles, the last ending within 2 periods of the end; period "
                   "within 1 % of 4.75 s";
    const paper_result *r = s_get(res, n, "paper-fig4");
    if (!r && s_missing(c, "paper-fig4"))
        return;
    snprintf(c->measured, sizeof c->measured,
             "%s: %llu cycles in %.0f s, period **%.3f s** (%.2f %% off; stick %.2f s, slip "
             "%.2f s); first breakaway at %.2f s",
             s_cycling(r) ? "limit cycle" : "no sustained cycle", (unsigned long long)r->m.cycles,
             s_end(r), r->m.period, 100 * s_rel(r->m.period, 4.75), r->m.stick_time, r->m.slip_time,
             r->m.first_breakaway);
    if (!isfinite(r->m.period))
        c->verdict = PAPER_UNDETERMINED;
    else
        c->verdict = s_cycling(r) && s_rel(r->m.period, 4.75) <= 0.01 ? PAPER_HOLDS : PAPER_FAILS;
}

static void s_sigma2_02(const paper_result *res, size_t n, paper_claim *c)
{
    c->claim = "sigma2 = 0.2 makes the system a cycle movement (limit cycle)";
    c->where = "Figures 5(a), 6(a)";
    c->criterion = "at least 3 cycles, the last ending within 2 periods of the end of the run";
    const paper_result *r = s_get(res, n, "paper-sigma2-0.2");
    if (!r && s_missing(c, "paper-sigma2-0.2"))
        return;
    snprintf(c->measured, sizeof c->measured,
             "%llu cycles in %.0f s, period %.3f s, last stick at %.2f s",
             (unsigned long long)r->m.cycles, s_end(r), r->m.period, r->last_stick_start);
    c->verdict = s_cycling(r) ? PAPER_HOLDS : PAPER_FAILS;
}

static void s_sigma2_05(const paper_result *res, size_t n, paper_claim *c)
{
    c->claim = "sigma2 = 0.5: non-periodic, under-damped with overshoot";
    c->where = "Figures 5(b), 6(b)";
    c->criterion = "one breakaway and no stick after it; peak velocity more than 5 % above vp; "
                   "final |v - vp| below 1 % of vp";
    const paper_result *r = s_get(res, n, "paper-sigma2-0.5");
    if (!r && s_missing(c, "paper-sigma2-0.5"))
        return;
    double vp = r->in.vp, over = r->m.peak_velocity / vp - 1;
    snprintf(c->measured, sizeof c->measured,
             "%llu breakaway%s, %llu cycles; peak velocity %.3f m/s (**%.0f %% overshoot** over "
             "vp = %g), then sliding at v = %.4f",
             (unsigned long long)r->m.breakaways, r->m.breakaways == 1 ? "" : "s",
             (unsigned long long)r->m.cycles, r->m.peak_velocity, 100 * over, vp, r->final.v);
    int ok = r->m.breakaways == 1 && r->m.cycles == 0 && over > 0.05 &&
             fabs(r->final.v - vp) < 0.01 * vp;
    c->verdict = ok ? PAPER_HOLDS : PAPER_FAILS;
}

static void s_sigma2_crit(const paper_result *res, size_t n, paper_claim *c)
{
    c->claim = "sigma2 = 2 sqrt 2 is critical damping: the velocity gets to a constant value "
               "without any overshoot";
    c->where = "Section 2 (text)";
    c->criterion = "one breakaway; peak velocity at most vp (1 + 1e-3); final |v - vp| below "
                   "1e-3 vp; every eigenvalue at the final state real (|Im| <= 1e-3 |Re|)";
    const paper_result *r = s_get(res, n, "paper-sigma2-crit");
    if (!r && s_missing(c, "paper-sigma2-crit"))
        return;
    double vp = r->in.vp;
    int real = r->have_eig;
    for (size_t i = 0; i < r->n_eig; i++)
        if (fabs(r->eig[i].im) > 1e-3 * fabs(r->eig[i].re) + 1e-9)
            real = 0;
    snprintf(c->measured, sizeof c->measured,
             "%llu breakaway%s, peak velocity **%.4f** (vp = %g), final v = %.6f; eigenvalues at "
             "the final state %s; sigma2 = %.4f = 2 sqrt(k m) = %.4f, the critical damping of the "
             "sliding mass-spring",
             (unsigned long long)r->m.breakaways, r->m.breakaways == 1 ? "" : "s",
             r->m.peak_velocity, vp, r->final.v,
             !r->have_eig ? "not available"
             : real       ? "all real"
                          : "not all real",
             r->p.sigma2, 2 * sqrt(r->p.k * r->p.m));
    if (!r->have_eig)
        c->verdict = PAPER_UNDETERMINED;
    else
        c->verdict = r->m.breakaways == 1 && r->m.peak_velocity <= vp * (1 + 1e-3) &&
                             fabs(r->final.v - vp) < 1e-3 * vp && real
                         ? PAPER_HOLDS
                         : PAPER_FAILS;
}

static void s_vp_rest(const paper_result *res, size_t n, paper_claim *c)
{
    c->claim = "vp = 0.2: the velocity of the mass remains zero for 14.3 s";
    c->where = "Conclusions, Figure 7";
    c->criterion = "stick time per cycle within 3 % of 14.3 s";
    const paper_result *r = s_get(res, n, "paper-vp-0.2");
    if (!r && s_missing(c, "paper-vp-0.2"))
        return;
    snprintf(c->measured, sizeof c->measured,
             "at rest **%.2f s** per cycle (%.1f %% off), period %.2f s, %llu cycles",
             r->m.stick_time, 100 * s_rel(r->m.stick_time, 14.3), r->m.period,
             (unsigned long long)r->m.cycles);
    if (!isfinite(r->m.stick_time))
        c->verdict = PAPER_UNDETERMINED;
    else
        c->verdict = s_rel(r->m.stick_time, 14.3) <= 0.03 ? PAPER_HOLDS : PAPER_FAILS;
}

static void s_vp_move(const paper_result *res, size_t n, paper_claim *c)
{
    c->claim = "vp = 0.2: ... then the mass moves only 1 s";
    c->where = "Conclusions";
    c->criterion = "slip time per cycle within 10 % of 1 s";
    const paper_result *r = s_get(res, n, "paper-vp-0.2");
    if (!r && s_missing(c, "paper-vp-0.2"))
        return;
    double half = acos(-1.0) * sqrt(r->p.m / r->p.k);
    snprintf(c->measured, sizeof c->measured,
             "moving **%.2f s** per cycle; a slip is about half an oscillation of the mass on "
             "the spring, pi sqrt(m/k) = %.2f s, whatever vp is",
             r->m.slip_time, half);
    if (!isfinite(r->m.slip_time))
        c->verdict = PAPER_UNDETERMINED;
    else
        c->verdict = s_rel(r->m.slip_time, 1.0) <= 0.10 ? PAPER_HOLDS : PAPER_FAILS;
}

static double s_stick_fraction(const paper_result *r)
{
    return r ? r->m.stick_time / r->m.period : NAN;
}

static void s_vp_small(const paper_result *res, size_t n, paper_claim *c)
{
    c->claim = "a small vp keeps the mass at rest for most of a period";
    c->where = "Figure 7";
    c->criterion = "share of a cycle at rest above 50 % for vp = 0.2, and above that of vp = 2 "
                   "and vp = 2.3 sqrt 2";
    const paper_result *a = s_get(res, n, "paper-vp-0.2"), *b = s_get(res, n, "paper-fig4"),
                       *f = s_get(res, n, "paper-vp-fast");
    if (!a || !b || !f) {
        s_missing(c, "paper-vp-0.2, paper-fig4 or paper-vp-fast");
        return;
    }
    double fa = s_stick_fraction(a), fb = s_stick_fraction(b), ff = s_stick_fraction(f);
    snprintf(c->measured, sizeof c->measured,
             "at rest **%.0f %%** of each cycle for vp = 0.2, %.0f %% for vp = 2, %.0f %% for "
             "vp = 2.3 sqrt 2",
             100 * fa, 100 * fb, 100 * ff);
    if (!isfinite(fa) || !isfinite(fb) || !isfinite(ff))
        c->verdict = PAPER_UNDETERMINED;
    else
        c->verdict = fa > 0.5 && fa > fb && fa > ff ? PAPER_HOLDS : PAPER_FAILS;
}

static void s_vp_fast(const paper_result *res, size_t n, paper_claim *c)
{
    c->claim = "to move fast, a large vp is preferred";
    c->where = "Figure 7";
    c->criterion = "mean velocity rises with vp: vp = 0.2 < vp = 2 < vp = 2.3 sqrt 2";
    const paper_result *a = s_get(res, n, "paper-vp-0.2"), *b = s_get(res, n, "paper-fig4"),
                       *f = s_get(res, n, "paper-vp-fast");
    if (!a || !b || !f) {
        s_missing(c, "paper-vp-0.2, paper-fig4 or paper-vp-fast");
        return;
    }
    snprintf(c->measured, sizeof c->measured,
             "mean velocity %.3f, %.3f and %.3f m/s (peak %.2f, %.2f, %.2f m/s)",
             a->m.mean_velocity, b->m.mean_velocity, f->m.mean_velocity, a->m.peak_velocity,
             b->m.peak_velocity, f->m.peak_velocity);
    c->verdict = a->m.mean_velocity < b->m.mean_velocity && b->m.mean_velocity < f->m.mean_velocity
                     ? PAPER_HOLDS
                     : PAPER_FAILS;
}

static void s_k_velocity(const paper_result *res, size_t n, paper_claim *c)
{
    c->claim = "k from 0.5 to 8 only changes the velocity by 1";
    c->where = "Figure 8";
    c->criterion = "the peak or the mean velocity changes by 1 +- 0.25 m/s";
    const paper_result *a = s_get(res, n, "paper-k-0.5"), *b = s_get(res, n, "paper-k-8");
    if (!a || !b) {
        s_missing(c, "paper-k-0.5 or paper-k-8");
        return;
    }
    double dp = a->m.peak_velocity - b->m.peak_velocity;
    double dm = a->m.mean_velocity - b->m.mean_velocity;
    snprintf(c->measured, sizeof c->measured,
             "peak velocity %.2f m/s (k = 0.5) vs %.2f m/s (k = 8): a change of **%.2f**; mean "
             "velocity %.3f vs %.3f (change %.3f). The peak follows vp + sqrt(vp^2 + ((Fs - "
             "Fc)/sqrt(k m))^2): %.2f and %.2f predicted",
             a->m.peak_velocity, b->m.peak_velocity, dp, a->m.mean_velocity, b->m.mean_velocity, dm,
             s_peak_estimate(a), s_peak_estimate(b));
    c->verdict =
        fabs(fabs(dp) - 1) <= 0.25 || fabs(fabs(dm) - 1) <= 0.25 ? PAPER_HOLDS : PAPER_FAILS;
}

static void s_k_elongation(const paper_result *res, size_t n, paper_claim *c)
{
    c->claim = "k mainly changes the spring elongation l and the cycle of movement";
    c->where = "Figure 8";
    c->criterion = "max l changes by more than twice the factor the peak velocity changes by, "
                   "and the period by at least a factor 2";
    const paper_result *a = s_get(res, n, "paper-k-0.5"), *b = s_get(res, n, "paper-k-8");
    if (!a || !b) {
        s_missing(c, "paper-k-0.5 or paper-k-8");
        return;
    }
    double rl = a->m.max_elongation / b->m.max_elongation;
    double rv = a->m.peak_velocity / b->m.peak_velocity;
    double rp = a->m.period / b->m.period;
    snprintf(c->measured, sizeof c->measured,
             "max l %.2f m vs %.2f m (factor **%.1f**), period %.2f s vs %.2f s (factor %.1f), "
             "peak velocity factor %.2f",
             a->m.max_elongation, b->m.max_elongation, rl, a->m.period, b->m.period, rp, rv);
    if (!isfinite(rp))
        c->verdict = PAPER_UNDETERMINED;
    else
        c->verdict = rl > 2 * rv && rp >= 2 ? PAPER_HOLDS : PAPER_FAILS;
}

typedef void (*s_judge_fn)(const paper_result *res, size_t n, paper_claim *c);

static const s_judge_fn s_judges[] = {s_fig4,       s_sigma2_02,   s_sigma2_05, s_sigma2_crit,
                                      s_vp_rest,    s_vp_move,     s_vp_small,  s_vp_fast,
                                      s_k_velocity, s_k_elongation};

size_t paper_claims(const paper_result *res, size_t n, paper_claim *out)
{
    size_t k = 0;
    for (size_t i = 0; i < sizeof s_judges / sizeof s_judges[0] && k < PAPER_MAX_CLAIMS; i++) {
        memset(&out[k], 0, sizeof out[k]);
        s_judges[i](res, n, &out[k]);
        k++;
    }
    return k;
}
