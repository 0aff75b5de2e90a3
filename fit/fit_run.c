/* fit_run.c: the dynamic fit. Why each piece (docs/fit.md has the measurements):
 * - log-scaled parameters: the parameters span decades (sigma0 ~ 1e3, vs ~ 1e-1) and are
 *   positive; LM steps in log p are relative steps. Bounds enter through a logistic map
 *   q = lo + (hi - lo) / (1 + exp(-theta)) of log p, so lmder's unbounded search stays inside.
 * - the exact Jacobian (CVODES sensitivities): a difference quotient of a stick-slip run is
 *   dominated by the solver's error and by the shift of the breakaway times; plain LM with it
 *   stops at once.
 * - a growing horizon: a small error in a parameter shifts the phase of every later cycle, so
 *   the cost over the whole trace is rugged; over the first part it is not. Fit the first
 *   1/2^(stages-1) of the trace, then double the horizon, each stage starting from the last.
 * - several starts on the first (cheap) stage, the best kept. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cminpack.h>

#include "clock.h"
#include "fit_model.h"

typedef struct s_fit {
    lugri_fit_model fm;
    const lugri_fit_spec *spec;
    double qlo[LUGRI_FIT_MAXP], qhi[LUGRI_FIT_MAXP];
    size_t nh; /* samples in the current horizon */
    int m;     /* residuals in the current horizon */
    /* the last point evaluated with its Jacobian (lmder asks for J where it just asked for r) */
    double cached_theta[LUGRI_FIT_MAXP];
    int cached;
    double *Jq; /* d r / d log p at cached_theta */
    double t_start;
    int iterations;
    int stopped;    /* 1 cancelled, 2 time limit, 3 model failed (in one LM run) */
    int run_failed; /* the last LM run ended on a failed model run */
    int stage1;     /* the first of several stages: short runs, the best start goes on */
    double h1;
    char err[256];
    lugri_fit_progress prog;
} s_fit;

static double s_sigmoid(double x)
{
    return 1.0 / (1.0 + exp(-x));
}

static void s_theta_to_q(const s_fit *f, const double *theta, double *q)
{
    for (int j = 0; j < f->fm.np; j++)
        q[j] = f->qlo[j] + (f->qhi[j] - f->qlo[j]) * s_sigmoid(theta[j]);
}

static void s_q_to_theta(const s_fit *f, const double *q, double *theta)
{
    for (int j = 0; j < f->fm.np; j++) {
        double u = (q[j] - f->qlo[j]) / (f->qhi[j] - f->qlo[j]);
        u = fmin(fmax(u, 1e-9), 1.0 - 1e-9);
        theta[j] = log(u / (1.0 - u));
    }
}

static int s_should_stop(s_fit *f)
{
    if (f->spec->max_seconds > 0 && lugri_mono_s() - f->t_start > f->spec->max_seconds) {
        f->stopped = 2;
        return 1;
    }
    return 0;
}

/* r (and with J the Jacobian in theta) at theta; a failed model run gives large residuals so
 * that LM rejects the step (where a step is being tried), or stops the fit (at a Jacobian). */
static int s_eval(s_fit *f, const double *theta, double *r, double *J, int ld)
{
    double q[LUGRI_FIT_MAXP];
    s_theta_to_q(f, theta, q);
    int with_j = !f->spec->fd_jacobian;
    int rc = lugri_fit_model_eval(&f->fm, q, f->nh, r, with_j ? f->Jq : NULL, f->m, f->err,
                                  sizeof f->err);
    if (rc != LUGRE_OK) {
        for (int i = 0; i < f->m; i++)
            r[i] = 1e6;
        f->cached = 0;
        return J ? -1 : 0;
    }
    if (f->fm.step_budget == 0) /* the first run of a stage sets the budget of the others */
        f->fm.step_budget = 20 * (f->fm.last_steps > 500 ? f->fm.last_steps : 500);
    if (with_j) {
        memcpy(f->cached_theta, theta, sizeof(double) * (size_t)f->fm.np);
        f->cached = 1;
    }
    (void)J, (void)ld;
    return 0;
}

static void s_chain(const s_fit *f, const double *theta, double *J, int ld)
{
    for (int j = 0; j < f->fm.np; j++) {
        double s = s_sigmoid(theta[j]);
        double dq = (f->qhi[j] - f->qlo[j]) * s * (1.0 - s);
        for (int i = 0; i < f->m; i++)
            J[(size_t)j * (size_t)ld + (size_t)i] =
                f->Jq[(size_t)j * (size_t)f->m + (size_t)i] * dq;
    }
}

static double s_sumsq(const double *r, int m)
{
    double acc = 0;
    for (int i = 0; i < m; i++)
        acc += r[i] * r[i];
    return acc;
}

static int s_progress(s_fit *f, const double *r)
{
    f->iterations++;
    f->prog.iterations = f->iterations;
    f->prog.evaluations = (int)f->fm.evaluations;
    f->prog.cost = s_sumsq(r, f->m) / fmax(1.0, (double)(f->m - f->fm.np));
    if (f->spec->progress && f->spec->progress(f->spec->progress_arg, &f->prog)) {
        f->stopped = 1;
        return -1;
    }
    return s_should_stop(f) ? -1 : 0;
}

static int s_lmder_fn(void *p, int m, int n, const double *x, double *fvec, double *fjac,
                      int ldfjac, int iflag)
{
    (void)m, (void)n;
    s_fit *f = p;
    if (iflag == 1) {
        if (s_should_stop(f))
            return -1;
        return s_eval(f, x, fvec, NULL, 0);
    }
    if (iflag == 2) {
        if (!f->cached || memcmp(f->cached_theta, x, sizeof(double) * (size_t)f->fm.np) != 0) {
            double *tmp = malloc((size_t)f->m * sizeof *tmp);
            if (!tmp)
                return -1;
            int rc = s_eval(f, x, tmp, fjac, ldfjac);
            free(tmp);
            if (rc < 0) {
                f->stopped = 3;
                return -1;
            }
        }
        s_chain(f, x, fjac, ldfjac);
        /* lmder asks for J once per iteration, after fvec at the same point */
        return s_progress(f, fvec);
    }
    return 0;
}

static int s_lmdif_fn(void *p, int m, int n, const double *x, double *fvec, int iflag)
{
    (void)m, (void)n;
    s_fit *f = p;
    if (iflag == 0)
        return s_progress(f, fvec);
    if (s_should_stop(f))
        return -1;
    return s_eval(f, x, fvec, NULL, 0);
}

/* One LM run over the current horizon from theta (updated). Returns lmder's info. */
static int s_lm(s_fit *f, double *theta, double *r, double *fjac)
{
    int n = f->fm.np, m = f->m;
    int ipvt[LUGRI_FIT_MAXP];
    double diag[LUGRI_FIT_MAXP], qtf[LUGRI_FIT_MAXP], wa1[LUGRI_FIT_MAXP], wa2[LUGRI_FIT_MAXP],
        wa3[LUGRI_FIT_MAXP];
    double *wa4 = malloc((size_t)m * sizeof *wa4);
    if (!wa4)
        return -100;
    int maxit = f->spec->max_iterations > 0 ? f->spec->max_iterations : 200;
    if (f->stage1 && maxit > 60)
        maxit = 60;
    int nfev = 0, njev = 0, info;
    f->cached = 0;
    if (f->spec->fd_jacobian)
        info = lmdif(s_lmdif_fn, f, m, n, theta, r, 1e-8, 1e-7, 0.0, maxit * (n + 1), 1e-8, diag, 1,
                     1.0, 1, &nfev, fjac, m, ipvt, qtf, wa1, wa2, wa3, wa4);
    else
        info = lmder(s_lmder_fn, f, m, n, theta, r, fjac, m, 1e-8, 1e-7, 0.0, maxit * 2, diag, 1,
                     1.0, 0, &nfev, &njev, ipvt, qtf, wa1, wa2, wa3, wa4);
    free(wa4);
    if (f->stopped == 3) { /* this run failed; the next start or stage may not */
        f->run_failed = 1;
        f->stopped = 0;
        if (info >= 0)
            info = -1;
    }
    return info;
}

static const char *s_info_text(int info)
{
    switch (info) {
    case 1:
        return "the cost stopped decreasing (ftol)";
    case 2:
        return "the parameters stopped moving (xtol)";
    case 3:
        return "the cost and the parameters stopped changing";
    case 4:
        return "the gradient vanished";
    case 5:
        return "the iteration limit was reached";
    case 6:
    case 7:
    case 8:
        return "no further improvement possible at machine precision";
    default:
        return "improper input";
    }
}

/* a deterministic spread of starts: factors exp(+-0.4) in a pattern per start */
static void s_start_point(int k, int np, const double *q0, const double *qlo, const double *qhi,
                          double *q)
{
    unsigned s = 2463534242u + 977u * (unsigned)k;
    for (int j = 0; j < np; j++) {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        double d = k == 0 ? 0.0 : (s & 1u ? 0.4 : -0.4) * (1.0 + 0.25 * (double)((s >> 1) % 3));
        double span = qhi[j] - qlo[j];
        q[j] = fmin(fmax(q0[j] + d, qlo[j] + 0.01 * span), qhi[j] - 0.01 * span);
    }
}

int lugri_fit_param_find(const char *name)
{
    return lugri_sens_param_find(name);
}

const char *lugri_fit_param_name(int id)
{
    return lugri_sens_param_name((lugri_sens_param)id);
}

void lugri_fit_param_set(lugre_params *p, int id, double value)
{
    lugri_sens_param_set(p, (lugri_sens_param)id, value);
}

double lugri_fit_param_get(const lugre_params *p, int id)
{
    return lugri_sens_param_get(p, (lugri_sens_param)id);
}

void lugri_fit_default_bounds(int param, double p0, double *lo, double *hi)
{
    const lugre_field *f = lugre_field_find(lugri_sens_param_name((lugri_sens_param)param));
    double flo = f ? f->min : 0, fhi = f ? f->max : HUGE_VAL;
    *lo = fmax(flo, p0 * 1e-6);
    *hi = fmin(fhi, p0 * 1e6);
}

static int s_validate(const lugri_trace *tr, const lugri_fit_spec *sp, char *err, size_t errlen)
{
    if (sp->np < 1 || sp->np > LUGRI_FIT_MAXP) {
        snprintf(err, errlen, "--free: %d parameters (1 to %d)", sp->np, LUGRI_FIT_MAXP);
        return LUGRE_EINVAL;
    }
    if (sp->model.p.law == LUGRE_LAW_STATIC) {
        snprintf(err, errlen, "the static law has no dynamics to fit (use law=lugre or dahl)");
        return LUGRE_EINVAL;
    }
    for (int j = 0; j < sp->np; j++) {
        if (sp->free[j] < 0 || sp->free[j] >= LUGRI_SP_COUNT) {
            snprintf(err, errlen, "--free: parameter %d cannot be fitted", sp->free[j]);
            return LUGRE_EINVAL;
        }
        const char *name = lugri_sens_param_name((lugri_sens_param)sp->free[j]);
        for (int k = 0; k < j; k++)
            if (sp->free[k] == sp->free[j]) {
                snprintf(err, errlen, "--free: %s named twice", name);
                return LUGRE_EINVAL;
            }
        double p0 = lugri_sens_param_get(&sp->model.p, (lugri_sens_param)sp->free[j]);
        if (!(p0 > 0)) {
            snprintf(err, errlen,
                     "--free %s: the start is %g; a fitted parameter must start above 0 (set it "
                     "with --set %s=VALUE)",
                     name, p0, name);
            return LUGRE_EINVAL;
        }
        if (!(sp->lo[j] > 0) || !(sp->hi[j] > sp->lo[j]) || !isfinite(sp->hi[j])) {
            snprintf(err, errlen, "--bounds %s=%g:%g: need 0 < LO < HI", name, sp->lo[j],
                     sp->hi[j]);
            return LUGRE_EINVAL;
        }
        if (!(p0 > sp->lo[j] && p0 < sp->hi[j])) {
            snprintf(err, errlen, "--bounds %s=%g:%g exclude the start %s=%g", name, sp->lo[j],
                     sp->hi[j], name, p0);
            return LUGRE_EINVAL;
        }
    }
    int weighted = 0;
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        weighted += tr->col[c] && sp->weight[c] != 0;
    if (!weighted) {
        snprintf(err, errlen, "no measured column left with a weight above 0");
        return LUGRE_EINVAL;
    }
    return LUGRE_OK;
}

int lugri_fit_validate(const lugri_trace *tr, const lugri_fit_spec *spec, char *err, size_t errlen)
{
    return s_validate(tr, spec, err, errlen);
}

static size_t s_samples_until(const lugri_trace *tr, double t)
{
    size_t n = 0;
    while (n < tr->n && tr->t[n] <= t * (1 + 1e-12))
        n++;
    return n;
}

static double s_first_activity(const lugri_trace *tr)
{
    static const int order[] = {LUGRI_FC_V, LUGRI_FC_F, LUGRI_FC_L};
    for (size_t k = 0; k < sizeof order / sizeof order[0]; k++) {
        const double *y = tr->col[order[k]];
        if (!y)
            continue;
        double peak = 0;
        for (size_t i = 0; i < tr->n; i++)
            peak = fmax(peak, fabs(y[i] - y[0]));
        for (size_t i = 0; i < tr->n; i++)
            if (fabs(y[i] - y[0]) >= 0.5 * peak)
                return tr->t[i] - tr->t[0];
    }
    return 0;
}

/* the weights: given, or 1/noise (noise from the data, floored where it is 0) */
static void s_weights(const lugri_trace *tr, const lugri_fit_spec *sp, lugri_fit_result *res,
                      double w[LUGRI_FIT_NCOL])
{
    for (int c = 0; c < LUGRI_FIT_NCOL; c++) {
        res->noise[c] = res->rms[c] = NAN;
        res->weight[c] = w[c] = 0;
        if (!tr->col[c])
            continue;
        res->noise[c] = lugri_noise_estimate(tr->t, tr->col[c], tr->n);
        double lo = HUGE_VAL, hi = -HUGE_VAL;
        for (size_t i = 0; i < tr->n; i++) {
            lo = fmin(lo, tr->col[c][i]);
            hi = fmax(hi, tr->col[c][i]);
        }
        /* noise-free data (a simulation): the model's own accuracy is the floor */
        double floor = fmax(1e-6 * (hi - lo), 1e-15);
        w[c] = sp->weight[c] < 0 ? 1.0 / fmax(res->noise[c], floor) : sp->weight[c];
        res->weight[c] = w[c];
    }
}

/* the start and the bounds in log p */
static void s_log_bounds(s_fit *f, const lugri_fit_spec *sp, lugri_fit_result *res, double *q0)
{
    for (int j = 0; j < sp->np; j++) {
        res->start[j] = lugri_sens_param_get(&sp->model.p, (lugri_sens_param)sp->free[j]);
        q0[j] = log(res->start[j]);
        f->qlo[j] = log(sp->lo[j]);
        f->qhi[j] = log(sp->hi[j]);
    }
}

/* the residuals and the Jacobians of the full trace (f->Jq as well) */
static int s_buffers(s_fit *f, const lugri_trace *tr, int np, double **r, double **fjac, char *err,
                     size_t errlen)
{
    size_t mmax = tr->n * (size_t)f->fm.ncols;
    /* lmder counts residuals in an int */
    int too_big = mmax * (size_t)np > (size_t)1 << 30;
    *r = too_big ? NULL : malloc(mmax * sizeof **r);
    *fjac = too_big ? NULL : malloc(mmax * (size_t)np * sizeof **fjac);
    f->Jq = too_big ? NULL : malloc(mmax * (size_t)np * sizeof *f->Jq);
    if (!*r || !*fjac || !f->Jq) {
        snprintf(err, errlen, "fit: out of memory for %zu residuals", mmax);
        return LUGRE_ENOMEM;
    }
    return LUGRE_OK;
}

/* stages: horizons T/2^(S-1), ..., T/2, T, the first with at least 20 samples; sets f->h1 */
static int s_plan_stages(s_fit *f, const lugri_trace *tr, const lugri_fit_spec *sp)
{
    int stages = sp->stages > 0 ? sp->stages : 4;
    double T = tr->t[tr->n - 1] - tr->t[0];
    while (stages > 1 && s_samples_until(tr, tr->t[0] + T / pow(2, stages - 1)) < 20)
        stages--;
    /* the first horizon must hold the first slip (a stick alone determines only sigma0):
     * at least 1.5 times the time to the first sample where |v| (else |F|, else |l|)
     * reaches half its largest value */
    double t_first = s_first_activity(tr);
    double h1 = T / pow(2, stages - 1);
    if (t_first > 0 && h1 < 1.5 * t_first) {
        while (stages > 1 && T / pow(2, stages - 1) < 1.5 * t_first)
            stages--;
        h1 = T / pow(2, stages - 1);
    }
    f->h1 = h1;
    return stages;
}

/* one stage: LM from each start (the first stage) or from the last stage's best; the best
 * point goes to best_theta, lmder's last info to *info */
static void s_stage(s_fit *f, int st, const double *q0, double *r, double *fjac, double *best_theta,
                    int *info)
{
    const lugri_fit_spec *sp = f->spec;
    int ns = st == 1 ? (sp->starts > 0 ? sp->starts : 8) : 1;
    double theta[LUGRI_FIT_MAXP];
    double best = HUGE_VAL;
    for (int k = 0; k < ns && !f->stopped; k++) {
        f->prog.start = k;
        f->run_failed = 0;
        double q[LUGRI_FIT_MAXP];
        if (st == 1) {
            s_start_point(k, sp->np, q0, f->qlo, f->qhi, q);
            s_q_to_theta(f, q, theta);
        } else {
            memcpy(theta, best_theta, sizeof theta);
        }
        *info = s_lm(f, theta, r, fjac);
        double c = s_sumsq(r, f->m);
        if (*info > 0 && c < best) {
            best = c;
            memcpy(best_theta, theta, sizeof theta);
        }
        if (ns == 1)
            memcpy(best_theta, theta, sizeof theta);
    }
    if (best == HUGE_VAL && !f->stopped)
        memcpy(best_theta, theta, sizeof theta);
}

/* the growing horizon, stage by stage, each from the last one's best */
static int s_search(s_fit *f, const lugri_trace *tr, int stages, const double *q0, double *r,
                    double *fjac, double *best_theta, int *info, char *err, size_t errlen)
{
    double T = tr->t[tr->n - 1] - tr->t[0];
    f->prog.stages = stages;
    for (int st = 1; st <= stages && !f->stopped; st++) {
        f->prog.stage = st;
        f->prog.horizon = T / pow(2, stages - st);
        f->stage1 = st == 1 && stages > 1;
        f->nh = st == stages ? tr->n : s_samples_until(tr, tr->t[0] + f->prog.horizon);
        f->m = (int)(f->nh * (size_t)f->fm.ncols);
        f->fm.step_budget = 0;
        if (f->m <= f->spec->np) {
            snprintf(err, errlen, "fit: %d residuals for %d parameters", f->m, f->spec->np);
            return LUGRE_EINVAL;
        }
        s_stage(f, st, q0, r, fjac, best_theta, info);
    }
    return LUGRE_OK;
}

/* the estimates, their standard errors and the rms of each column, from r and f->Jq */
static void s_statistics(const s_fit *f, const double *q, const double *r, lugri_fit_result *res)
{
    const lugri_fit_spec *sp = f->spec;
    double ss = s_sumsq(r, f->m);
    res->n_residuals = (size_t)f->m;
    res->cost = ss / fmax(1.0, (double)(f->m - sp->np));
    double se[LUGRI_FIT_MAXP];
    lugri_fit_stats(f->Jq, (size_t)f->m, sp->np, res->cost, se, res->corr, res->determined,
                    res->partner);
    for (int j = 0; j < sp->np; j++) {
        res->value[j] = exp(q[j]);
        res->stderr_[j] = isfinite(se[j]) ? res->value[j] * se[j] : INFINITY;
        double u = (q[j] - f->qlo[j]) / (f->qhi[j] - f->qlo[j]);
        res->bound[j] = u < 1e-3 ? -1 : u > 1 - 1e-3 ? 1 : 0;
    }
    for (int k = 0; k < f->fm.ncols; k++) {
        int c = f->fm.cols[k];
        double acc = 0;
        for (size_t i = 0; i < f->nh; i++) {
            double d = r[i * (size_t)f->fm.ncols + (size_t)k] / f->fm.w[k];
            acc += d * d;
        }
        res->rms[c] = sqrt(acc / (double)f->nh);
    }
}

/* converged or not, and why */
static void s_verdict(const s_fit *f, const lugri_trace *tr, int info, lugri_fit_result *res)
{
    const lugri_fit_spec *sp = f->spec;
    res->converged = !f->stopped && !f->run_failed && info >= 1 && info != 5;
    if (f->stopped == 1)
        snprintf(res->reason, sizeof res->reason, "cancelled");
    else if (f->stopped == 2)
        snprintf(res->reason, sizeof res->reason, "the time limit of %g s was reached",
                 sp->max_seconds);
    else if (f->run_failed)
        snprintf(res->reason, sizeof res->reason, "the model failed: %.200s", f->err);
    else
        snprintf(res->reason, sizeof res->reason, "%s", s_info_text(info));
    /* with the noise as the weights the optimum's cost is about 1; far above it, the
     * search stopped in a local minimum (a phase slip of the stick-slip cycles) */
    int noise_weights = 1;
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        noise_weights &= !(tr->col[c] && sp->weight[c] >= 0);
    if (res->converged && noise_weights && res->cost > 4.0) {
        res->converged = 0;
        snprintf(res->reason, sizeof res->reason,
                 "stopped in a local minimum: cost %.3g where the noise floor is 1 (more "
                 "--starts, or a start closer to the answer with --set)",
                 res->cost);
    }
}

/* the result: the full horizon at best_theta, J in log p for the statistics */
static void s_result(s_fit *f, const lugri_trace *tr, const double *best_theta, int info, double *r,
                     lugri_fit_result *res)
{
    const lugri_fit_spec *sp = f->spec;
    f->nh = tr->n;
    f->m = (int)(f->nh * (size_t)f->fm.ncols);
    double q[LUGRI_FIT_MAXP];
    s_theta_to_q(f, best_theta, q);
    char e2[256];
    if (lugri_fit_model_eval(&f->fm, q, f->nh, r, f->Jq, f->m, e2, sizeof e2) != LUGRE_OK) {
        snprintf(res->reason, sizeof res->reason, "the model fails at the estimate: %.200s", e2);
        res->converged = 0;
        for (int j = 0; j < sp->np; j++) {
            res->value[j] = exp(q[j]);
            res->stderr_[j] = INFINITY;
            res->partner[j] = -1;
        }
    } else {
        s_statistics(f, q, r, res);
        s_verdict(f, tr, info, res);
    }
    res->params = sp->model.p;
    for (int j = 0; j < sp->np; j++)
        lugri_sens_param_set(&res->params, (lugri_sens_param)sp->free[j], res->value[j]);
    res->iterations = f->iterations;
    res->evaluations = (int)f->fm.evaluations;
    res->seconds = lugri_mono_s() - f->t_start;
}

int lugri_fit_run(const lugri_trace *tr, const lugri_fit_spec *sp, lugri_fit_result *res, char *err,
                  size_t errlen)
{
    memset(res, 0, sizeof *res);
    int rc = s_validate(tr, sp, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    s_fit *f = calloc(1, sizeof *f);
    if (!f)
        return LUGRE_ENOMEM;
    f->spec = sp;
    f->t_start = lugri_mono_s();
    res->np = sp->np;
    double w[LUGRI_FIT_NCOL];
    s_weights(tr, sp, res, w);
    rc = lugri_fit_model_init(&f->fm, tr, &sp->model, sp->np, sp->free, w,
                              sp->rtol > 0 ? sp->rtol : 1e-8, err, errlen);
    if (rc != LUGRE_OK) {
        free(f);
        return rc;
    }
    double q0[LUGRI_FIT_MAXP];
    s_log_bounds(f, sp, res, q0);
    double *r = NULL, *fjac = NULL;
    rc = s_buffers(f, tr, sp->np, &r, &fjac, err, errlen);
    double best_theta[LUGRI_FIT_MAXP];
    int info = 0;
    if (rc == LUGRE_OK)
        rc = s_search(f, tr, s_plan_stages(f, tr, sp), q0, r, fjac, best_theta, &info, err, errlen);
    if (rc == LUGRE_OK)
        s_result(f, tr, best_theta, info, r, res);
    free(r);
    free(fjac);
    free(f->Jq);
    lugri_fit_model_free(&f->fm);
    free(f);
    return rc;
}

int lugri_fit_simulate(const lugri_trace *tr, const lugre_model *m, double *out[LUGRI_FIT_NCOL],
                       char *err, size_t errlen)
{
    lugri_fit_model fm;
    double w[LUGRI_FIT_NCOL] = {1, 1, 1, 1, 1};
    int rc = lugri_fit_model_init(&fm, tr, m, 0, NULL, w, 1e-8, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    rc = lugri_fit_model_run(&fm, NULL, out, err, errlen);
    lugri_fit_model_free(&fm);
    return rc;
}
