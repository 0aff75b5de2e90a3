/* fit_stribeck.c: the static step of the standard procedure (Canudas de Wit et al. 1995):
 * Fc, Fs, vs, alpha, sigma2 from steady-state friction at constant velocities,
 *   Fss(v) = (Fc + (Fs - Fc) exp(-|v/vs|^alpha)) sgn v + sigma2 v.
 * Fc, Fs and sigma2 enter linearly: for each of a few trial vs (the start times 0.1 to 10),
 * they are first solved by linear least squares, then lmder polishes all the free ones, vs
 * and alpha in log scale, with the analytic Jacobian. The best run is kept. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cminpack.h>

#include "fit.h"

const char *const lugri_stribeck_names[LUGRI_STRIBECK_NP] = {"Fc", "Fs", "vs", "alpha", "sigma2"};
enum { S_FC, S_FS, S_VS, S_ALPHA, S_SIGMA2 };

typedef struct s_st {
    const lugri_curve *c;
    double p[LUGRI_STRIBECK_NP]; /* all five; vs and alpha as logs */
    int idx[LUGRI_STRIBECK_NP];  /* free -> which */
    int nf;
    int evals;
} s_st;

static void s_unpack(const s_st *s, const double *x, double p[LUGRI_STRIBECK_NP])
{
    memcpy(p, s->p, sizeof s->p);
    for (int j = 0; j < s->nf; j++)
        p[s->idx[j]] = x[j];
}

/* F at v and its derivatives by the five (log vs, log alpha) */
static double s_model(const double p[LUGRI_STRIBECK_NP], double v, double d[LUGRI_STRIBECK_NP])
{
    double vs = exp(p[S_VS]), al = exp(p[S_ALPHA]);
    double a = fabs(v) / vs, sg = (v > 0) - (v < 0);
    double r = pow(a, al), e = exp(-r);
    double dF = p[S_FS] - p[S_FC];
    d[S_FC] = (1 - e) * sg;
    d[S_FS] = e * sg;
    d[S_VS] = dF * e * r * al * sg;
    d[S_ALPHA] = a > 0 ? -dF * e * r * log(a) * al * sg : 0;
    d[S_SIGMA2] = v;
    return (p[S_FC] + dF * e) * sg + p[S_SIGMA2] * v;
}

static int s_fn(void *arg, int m, int n, const double *x, double *fvec, double *fjac, int ld,
                int iflag)
{
    (void)n;
    s_st *s = arg;
    double p[LUGRI_STRIBECK_NP], d[LUGRI_STRIBECK_NP];
    s_unpack(s, x, p);
    if (iflag == 1)
        s->evals++;
    for (int i = 0; i < m; i++) {
        double F = s_model(p, s->c->v[i], d);
        if (iflag == 1)
            fvec[i] = F - s->c->F[i];
        else if (iflag == 2)
            for (int j = 0; j < s->nf; j++)
                fjac[(size_t)j * (size_t)ld + (size_t)i] = d[s->idx[j]];
    }
    return 0;
}

/* Fc, Fs, sigma2 (those free) by linear least squares at the current vs, alpha */
static void s_linear(s_st *s, const int is_free[LUGRI_STRIBECK_NP])
{
    static const int lin[3] = {S_FC, S_FS, S_SIGMA2};
    int k[3], nk = 0;
    for (int i = 0; i < 3; i++)
        if (is_free[lin[i]])
            k[nk++] = lin[i];
    if (nk == 0)
        return;
    double A[3][4] = {{0}};
    double d[LUGRI_STRIBECK_NP];
    for (size_t i = 0; i < s->c->n; i++) {
        double F = s_model(s->p, s->c->v[i], d);
        double rest = s->c->F[i] - F; /* with the linear ones' own part added back below */
        for (int a = 0; a < nk; a++)
            rest += d[k[a]] * s->p[k[a]];
        for (int a = 0; a < nk; a++) {
            for (int b = 0; b < nk; b++)
                A[a][b] += d[k[a]] * d[k[b]];
            A[a][3] += d[k[a]] * rest;
        }
    }
    /* Gaussian elimination with partial pivoting; a singular system keeps the start */
    for (int c = 0; c < nk; c++) {
        int piv = c;
        for (int r = c + 1; r < nk; r++)
            if (fabs(A[r][c]) > fabs(A[piv][c]))
                piv = r;
        if (!(fabs(A[piv][c]) > 1e-300))
            return;
        for (int j = 0; j < 4; j++) {
            double t = A[c][j];
            A[c][j] = A[piv][j];
            A[piv][j] = t;
        }
        for (int r = 0; r < nk; r++)
            if (r != c) {
                double f = A[r][c] / A[c][c];
                for (int j = 0; j < 4; j++)
                    A[r][j] -= f * A[c][j];
            }
    }
    for (int a = 0; a < nk; a++)
        s->p[k[a]] = A[a][3] / A[a][a];
}

/* lmder's buffers, m residuals and n free parameters */
typedef struct s_work {
    int m, n;
    double *fvec, *fjac, *wa4;
} s_work;

/* one lmder run from the start with vs times vs_scale (Fc, Fs, sigma2 solved linearly first);
 * x the end point, *ss the sum of squares there; lmder's info */
static int s_try(s_st *s, const double start[LUGRI_STRIBECK_NP], double vs_scale,
                 const int *is_free, s_work *w, double *x, double *ss, int *njev_total)
{
    s->p[S_FC] = start[S_FC];
    s->p[S_FS] = start[S_FS];
    s->p[S_VS] = log(start[S_VS] * vs_scale);
    s->p[S_ALPHA] = log(start[S_ALPHA]);
    s->p[S_SIGMA2] = start[S_SIGMA2];
    s_linear(s, is_free);
    double diag[LUGRI_STRIBECK_NP], qtf[LUGRI_STRIBECK_NP];
    double wa1[LUGRI_STRIBECK_NP], wa2[LUGRI_STRIBECK_NP], wa3[LUGRI_STRIBECK_NP];
    int ipvt[LUGRI_STRIBECK_NP], nfev = 0, njev = 0;
    int m = w->m, n = w->n;
    for (int j = 0; j < n; j++)
        x[j] = s->p[s->idx[j]];
    int info = lmder(s_fn, s, m, n, x, w->fvec, w->fjac, m, 1e-12, 1e-10, 0.0, 2000, diag, 1, 1.0,
                     0, &nfev, &njev, ipvt, qtf, wa1, wa2, wa3, w->wa4);
    *njev_total += njev;
    s_fn(s, m, n, x, w->fvec, NULL, m, 1);
    *ss = 0;
    for (int i = 0; i < m; i++)
        *ss += w->fvec[i] * w->fvec[i];
    return info;
}

/* the trial vs (only the start's when vs is fixed), the best run kept in bestp; its sum of
 * squares (HUGE_VAL when no run succeeded) */
static double s_search(s_st *s, const double start[LUGRI_STRIBECK_NP], const int *is_free,
                       s_work *w, double bestp[LUGRI_STRIBECK_NP], int *best_info, int *njev_total)
{
    static const double vs_try[] = {1.0, 0.1, 0.3, 3.0, 10.0};
    double best = HUGE_VAL;
    for (size_t t = 0; t < (is_free[S_VS] ? sizeof vs_try / sizeof vs_try[0] : 1); t++) {
        double x[LUGRI_STRIBECK_NP], ss;
        int info = s_try(s, start, vs_try[t], is_free, w, x, &ss, njev_total);
        if (info > 0 && ss < best) {
            best = ss;
            *best_info = info;
            s_unpack(s, x, bestp);
        }
    }
    return best;
}

/* the noise from the curve itself (sorted by v), the weights of the cost */
static double s_curve_noise(const lugri_curve *c, int m)
{
    double *vv = malloc((size_t)m * sizeof *vv), *ff = malloc((size_t)m * sizeof *ff);
    int ok = vv && ff;
    for (int i = 0; ok && i < m; i++)
        vv[i] = c->v[i], ff[i] = c->F[i];
    for (int i = 1; ok && i < m; i++) /* insertion sort: curves are short */
        for (int j = i; j > 0 && vv[j - 1] > vv[j]; j--) {
            double t = vv[j];
            vv[j] = vv[j - 1], vv[j - 1] = t;
            t = ff[j];
            ff[j] = ff[j - 1], ff[j - 1] = t;
        }
    double noise = ok ? lugri_noise_estimate(vv, ff, (size_t)m) : NAN;
    free(vv), free(ff);
    return noise;
}

/* the values, standard errors, rms and cost at the best (sum of squares best): J with every
 * column as d/d log p */
static void s_statistics(s_st *s, const double bestp[LUGRI_STRIBECK_NP], double best, s_work *w,
                         lugri_stribeck_result *res)
{
    int m = w->m, n = w->n;
    memcpy(s->p, bestp, sizeof s->p);
    double x[LUGRI_STRIBECK_NP];
    for (int j = 0; j < n; j++)
        x[j] = bestp[s->idx[j]];
    s_fn(s, m, n, x, w->fvec, w->fjac, m, 2);
    double val[LUGRI_STRIBECK_NP];
    for (int i = 0; i < LUGRI_STRIBECK_NP; i++)
        val[i] = i == S_VS || i == S_ALPHA ? exp(bestp[i]) : bestp[i];
    double scale[LUGRI_STRIBECK_NP];
    for (int j = 0; j < n; j++) {
        int k = s->idx[j];
        scale[j] = k == S_VS || k == S_ALPHA ? 1.0 : (fabs(val[k]) > 0 ? fabs(val[k]) : 1.0);
        for (int i = 0; i < m; i++)
            w->fjac[(size_t)j * (size_t)m + (size_t)i] *= scale[j];
    }
    double noise_ord = s_curve_noise(s->c, m);
    double s2 = best / (double)(m - n);
    double se[LUGRI_FIT_MAXP], corr[LUGRI_FIT_MAXP][LUGRI_FIT_MAXP];
    int det[LUGRI_FIT_MAXP], partner[LUGRI_FIT_MAXP];
    lugri_fit_stats(w->fjac, (size_t)m, n, s2, se, corr, det, partner);
    for (int i = 0; i < LUGRI_STRIBECK_NP; i++) {
        res->value[i] = val[i];
        res->stderr_[i] = 0;
        res->determined[i] = 1;
    }
    for (int j = 0; j < n; j++) {
        int k = s->idx[j];
        res->stderr_[k] = (k == S_VS || k == S_ALPHA ? val[k] : 1.0) * se[j] * scale[j];
        res->determined[k] = det[j];
    }
    res->rms = sqrt(best / m);
    res->noise = noise_ord;
    res->cost = noise_ord > 0 ? s2 / (noise_ord * noise_ord) : NAN;
}

int lugri_stribeck_fit(const lugri_curve *c, const lugre_params *pp,
                       const int is_free[LUGRI_STRIBECK_NP], lugri_stribeck_result *res, char *err,
                       size_t errlen)
{
    memset(res, 0, sizeof *res);
    s_st s = {.c = c};
    double start[LUGRI_STRIBECK_NP] = {pp->Fc, pp->Fs, pp->vs, pp->alpha, pp->sigma2};
    memcpy(res->start, start, sizeof start);
    memcpy(res->free, is_free, sizeof res->free);
    for (int i = 0; i < LUGRI_STRIBECK_NP; i++)
        if (is_free[i])
            s.idx[s.nf++] = i;
    if (s.nf == 0) {
        snprintf(err, errlen, "--stribeck: no free static parameter (Fc, Fs, vs, alpha, sigma2)");
        return LUGRE_EINVAL;
    }
    if (c->n <= (size_t)s.nf) {
        snprintf(err, errlen, "--stribeck: %zu velocities for %d parameters", c->n, s.nf);
        return LUGRE_EINVAL;
    }
    s_work w = {.m = (int)c->n, .n = s.nf};
    w.fvec = malloc((size_t)w.m * sizeof *w.fvec);
    w.fjac = malloc((size_t)w.m * (size_t)w.n * sizeof *w.fjac);
    w.wa4 = malloc((size_t)w.m * sizeof *w.wa4);
    int rc = LUGRE_OK;
    double bestp[LUGRI_STRIBECK_NP];
    int best_info = 0, njev_total = 0;
    double best = HUGE_VAL;
    if (!w.fvec || !w.fjac || !w.wa4)
        rc = LUGRE_ENOMEM;
    else
        best = s_search(&s, start, is_free, &w, bestp, &best_info, &njev_total);
    if (rc == LUGRE_OK && best == HUGE_VAL) {
        snprintf(err, errlen, "--stribeck: the least-squares solver refused the problem");
        rc = LUGRE_EINVAL;
    }
    if (rc == LUGRE_OK) {
        s_statistics(&s, bestp, best, &w, res);
        res->converged = best_info >= 1 && best_info != 5;
        res->iterations = njev_total;
        res->evaluations = s.evals;
        snprintf(res->reason, sizeof res->reason, "lmder info %d", best_info);
    }
    free(w.fvec), free(w.fjac), free(w.wa4);
    return rc;
}
