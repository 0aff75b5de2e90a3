/* bench_fit.c: a six-parameter fit (Fc, Fs, vs, sigma2, sigma0, sigma1) of a 20 s, four-cycle
 * stick-slip trace of paper-sigma2-0.2 with x, v, l measured (seeded noise 1 mm, 1 cm/s,
 * 1 mm), the start 30 % away: the exact Jacobian from CVODES sensitivities (what lugre fit
 * does) against the same fit with lmdif's finite-difference Jacobian, in the same run.
 * Prints one JSON object: each fit's CPU seconds, model runs, iterations, cost, converged,
 * the largest parameter error in standard errors, and the ratios fd / sensitivities. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fit.h"
#include "opt.h"
#include "sensitivity.h"

static uint64_t s_rng = 7;
static double s_uniform(void)
{
    s_rng = s_rng * 6364136223846793005ULL + 1442695040888963407ULL;
    return ((double)(s_rng >> 11) + 0.5) / 9007199254740992.0;
}
static double s_gauss(void)
{
    return sqrt(-2 * log(s_uniform())) * cos(6.283185307179586 * s_uniform());
}

static double s_cpu(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int s_synth(const lugre_model *m, double T, double dt, lugri_trace *tr)
{
    char err[256];
    lugre_solver_opts o;
    lugre_solver_opts_default(&o);
    o.dt = dt;
    o.rtol = 1e-10;
    o.atol = 1e-12;
    lugre_sim *s = NULL;
    if (lugre_sim_new(&s, m, &o, err, sizeof err) != LUGRE_OK)
        return -1;
    size_t n = (size_t)llround(T / dt) + 1;
    memset(tr, 0, sizeof *tr);
    tr->n = n;
    tr->t = malloc(n * sizeof(double));
    int cols[3] = {LUGRI_FC_X, LUGRI_FC_V, LUGRI_FC_L};
    const double noise[3] = {1e-3, 1e-2, 1e-3};
    for (int k = 0; k < 3; k++)
        tr->col[cols[k]] = malloc(n * sizeof(double));
    lugre_state st = m->x0;
    for (size_t i = 0; i < n; i++) {
        if (i > 0) {
            lugre_step_out so;
            if (lugre_sim_step(s, &so, err, sizeof err) != LUGRE_OK)
                return -1;
            st = so.s;
        }
        tr->t[i] = (double)i * dt;
        tr->col[LUGRI_FC_X][i] = st.x + noise[0] * s_gauss();
        tr->col[LUGRI_FC_V][i] = st.v + noise[1] * s_gauss();
        tr->col[LUGRI_FC_L][i] = st.l + noise[2] * s_gauss();
    }
    lugre_sim_destroy(&s);
    return 0;
}

static void s_json_fit(const char *key, const lugri_fit_result *r, const lugri_fit_spec *sp,
                       const lugre_model *truth, double cpu)
{
    double worst = 0;
    for (int j = 0; j < r->np; j++) {
        double tv = lugri_fit_param_get(&truth->p, sp->free[j]);
        worst = fmax(worst, fabs(r->value[j] - tv) / r->stderr_[j]);
    }
    printf("\"%s\":{\"cpu_seconds\":%.3f,\"evaluations\":%d,\"iterations\":%d,\"cost\":%.6g,"
           "\"converged\":%s,\"max_error_in_stderr\":%.3g},",
           key, cpu, r->evaluations, r->iterations, r->cost, r->converged ? "true" : "false",
           worst);
}

int main(int argc, char **argv)
{
    double T = 20, factor = 1.3;
    opt_row rows[] = {
        {ROW_DBL("seconds", &T, "S", "trace length"), ROW_RANGE(2, 100), ROW_DEF("20")},
        {ROW_DBL("factor", &factor, "F", "start = truth times F or 1/F"), ROW_RANGE(1, 3),
         ROW_DEF("1.3")},
        OPT_ROW_END};
    opt_spec spec = {.prog = "bench_fit",
                     .summary = "A six-parameter fit of a 20 s stick-slip trace: exact "
                                "(sensitivity) Jacobian against finite differences.",
                     .max_pos = 0};
    int rc = opt_parse_exit(&spec, rows, argc, argv);
    if (rc >= 0)
        return rc;
    lugre_model truth;
    char err[256];
    if (lugre_model_preset(&truth, "paper-sigma2-0.2", err, sizeof err) != LUGRE_OK)
        return 1;
    lugri_trace tr;
    if (s_synth(&truth, T, 0.01, &tr) != 0)
        return 1;
    static const char *const names[6] = {"Fc", "Fs", "vs", "sigma2", "sigma0", "sigma1"};
    const double f[6] = {factor, 1 / factor, factor, factor, 1 / factor, factor};
    lugri_fit_spec sp;
    memset(&sp, 0, sizeof sp);
    sp.model = truth;
    sp.np = 6;
    for (int j = 0; j < 6; j++) {
        sp.free[j] = lugri_fit_param_find(names[j]);
        double v = lugri_fit_param_get(&truth.p, sp.free[j]) * f[j];
        lugri_sens_param_set(&sp.model.p, (lugri_sens_param)sp.free[j], v);
        lugri_fit_default_bounds(sp.free[j], v, &sp.lo[j], &sp.hi[j]);
    }
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        sp.weight[c] = -1;
    lugri_fit_result rs, rf;
    double t0 = s_cpu();
    if (lugri_fit_run(&tr, &sp, &rs, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "bench_fit: %s\n", err);
        return 1;
    }
    double cpu_s = s_cpu() - t0;
    sp.fd_jacobian = 1;
    t0 = s_cpu();
    if (lugri_fit_run(&tr, &sp, &rf, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "bench_fit: %s\n", err);
        return 1;
    }
    double cpu_f = s_cpu() - t0;
    printf("{\"case\":\"paper-sigma2-0.2, %g s, dt 0.01, x v l measured, start %g x away, 6 "
           "parameters\",",
           T, factor);
    s_json_fit("sensitivities", &rs, &sp, &truth, cpu_s);
    s_json_fit("finite_differences", &rf, &sp, &truth, cpu_f);
    printf("\"fd_over_sens_seconds\":%.3g,\"fd_over_sens_evaluations\":%.3g}\n", cpu_f / cpu_s,
           (double)rf.evaluations / rs.evaluations);
    lugri_trace_free(&tr);
    return 0;
}
