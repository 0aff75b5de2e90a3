/* fit_model.c: one model run over a trace. The run starts at the trace's first time from the
 * model's initial state; sample i's inputs (vp, u columns, else the model's) are held until
 * sample i+1, where the solver stops exactly and restarts when they change. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fit_model.h"

static const int s_state_of[LUGRI_FIT_NCOL] = {[LUGRI_FC_X] = LUGRE_IX,
                                               [LUGRI_FC_V] = LUGRE_IV,
                                               [LUGRI_FC_L] = LUGRE_IL,
                                               [LUGRI_FC_F] = -1,
                                               [LUGRI_FC_Z] = LUGRE_IZ};

int lugri_fit_model_init(lugri_fit_model *fm, const lugri_trace *tr, const lugre_model *base,
                         int np, const int *which, const double *w, double rtol, char *err,
                         size_t errlen)
{
    memset(fm, 0, sizeof *fm);
    fm->tr = tr;
    fm->base = *base;
    fm->np = np;
    for (int j = 0; j < np; j++)
        fm->which[j] = (lugri_sens_param)which[j];
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        if (tr->col[c] && w[c] > 0) {
            fm->cols[fm->ncols] = c;
            fm->w[fm->ncols++] = w[c];
        }
    lugri_sens_opts o = {.rtol = rtol};
    int rc = lugri_sens_new(&fm->sens, np, fm->which, &o, err, errlen);
    if (rc == LUGRE_OK) {
        o.no_sensitivities = 1;
        rc = lugri_sens_new(&fm->plain, np, fm->which, &o, err, errlen);
    }
    if (rc != LUGRE_OK)
        lugri_fit_model_free(fm);
    return rc;
}

void lugri_fit_model_free(lugri_fit_model *fm)
{
    lugri_sens_destroy(&fm->sens);
    lugri_sens_destroy(&fm->plain);
}

static void s_params(const lugri_fit_model *fm, const double *q, lugre_params *p)
{
    *p = fm->base.p;
    for (int j = 0; j < fm->np; j++)
        lugri_sens_param_set(p, fm->which[j], exp(q[j]));
}

static void s_inputs(const lugri_fit_model *fm, size_t i, lugre_inputs *in)
{
    *in = fm->base.in;
    if (fm->tr->vp)
        in->vp = fm->tr->vp[i];
    if (fm->tr->u)
        in->u = fm->tr->u[i];
}

/* Runs samples 0..nh-1; per sample calls back with the state, sensitivities and force. */
typedef void (*s_sample_fn)(void *arg, size_t i, const double y[LUGRE_NSTATE], const double *S,
                            double F, const double *dF);

static int s_run(lugri_fit_model *fm, const double *q, size_t nh, int with_sens, s_sample_fn fn,
                 void *arg, char *err, size_t errlen)
{
    lugri_sens *s = with_sens ? fm->sens : fm->plain;
    lugre_params p;
    s_params(fm, q, &p);
    lugre_inputs in;
    s_inputs(fm, 0, &in);
    double y0[LUGRE_NSTATE];
    lugre_state_to_array(&fm->base.x0, y0);
    fm->evaluations++;
    int rc = lugri_sens_start(s, &p, &in, fm->tr->t[0], y0, err, errlen);
    long steps0 = lugri_sens_steps(s);
    double y[LUGRE_NSTATE], S[LUGRI_SENS_MAXP * LUGRE_NSTATE], F, dF[LUGRI_SENS_MAXP];
    for (size_t i = 0; rc == LUGRE_OK && i < nh; i++) {
        if (i > 0) {
            s_inputs(fm, i - 1, &in);
            rc = lugri_sens_set_inputs(s, &in, err, errlen);
        }
        if (rc == LUGRE_OK)
            rc = lugri_sens_advance(s, fm->tr->t[i], y, with_sens ? S : NULL, &F,
                                    with_sens ? dF : NULL, err, errlen);
        if (rc == LUGRE_OK)
            fn(arg, i, y, with_sens ? S : NULL, F, with_sens ? dF : NULL);
        /* a trial point far out (very stiff bristles, chattering) can cost a hundred times
         * the start's run; the search loses nothing by refusing it */
        fm->last_steps = lugri_sens_steps(s) - steps0;
        if (rc == LUGRE_OK && fm->step_budget > 0 && fm->last_steps > fm->step_budget) {
            snprintf(err, errlen, "the model run took more than %ld solver steps", fm->step_budget);
            rc = LUGRE_ELIMIT;
        }
    }
    return rc;
}

typedef struct s_eval_ctx {
    lugri_fit_model *fm;
    double *r, *J;
    int ld;
} s_eval_ctx;

static void s_eval_sample(void *arg, size_t i, const double y[LUGRE_NSTATE], const double *S,
                          double F, const double *dF)
{
    s_eval_ctx *e = arg;
    const lugri_fit_model *fm = e->fm;
    for (int k = 0; k < fm->ncols; k++) {
        int c = fm->cols[k];
        int ix = s_state_of[c];
        size_t row = i * (size_t)fm->ncols + (size_t)k;
        double model = ix >= 0 ? y[ix] : F;
        e->r[row] = fm->w[k] * (model - fm->tr->col[c][i]);
        if (e->J && S)
            for (int j = 0; j < fm->np; j++)
                e->J[(size_t)j * (size_t)e->ld + row] =
                    fm->w[k] * (ix >= 0 ? S[j * LUGRE_NSTATE + ix] : dF[j]);
    }
}

int lugri_fit_model_eval(lugri_fit_model *fm, const double *q, size_t nh, double *r, double *J,
                         int ld, char *err, size_t errlen)
{
    s_eval_ctx e = {.fm = fm, .r = r, .J = J, .ld = ld};
    return s_run(fm, q, nh, J != NULL, s_eval_sample, &e, err, errlen);
}

typedef struct s_run_ctx {
    const lugri_fit_model *fm;
    double **out;
} s_run_ctx;

static void s_run_sample(void *arg, size_t i, const double y[LUGRE_NSTATE], const double *S,
                         double F, const double *dF)
{
    (void)S, (void)dF;
    s_run_ctx *e = arg;
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        if (e->out[c])
            e->out[c][i] = s_state_of[c] >= 0 ? y[s_state_of[c]] : F;
}

int lugri_fit_model_run(lugri_fit_model *fm, const double *q, double *out[LUGRI_FIT_NCOL],
                        char *err, size_t errlen)
{
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        for (size_t i = 0; out[c] && i < fm->tr->n; i++)
            out[c][i] = NAN;
    s_run_ctx e = {.fm = fm, .out = out};
    return s_run(fm, q, fm->tr->n, 0, s_run_sample, &e, err, errlen);
}
