/* sensitivity.c: the plant with forward sensitivities in CVODES (BDF, dense Newton with the
 * analytic Jacobian). The sensitivity right-hand side is exact: S_j' = J S_j + p_j df/dp_j
 * with J = lugre_plant_jac() and p df/dp from plant_sens.c, so the Jacobian of a fit is the
 * solution of the sensitivity equations to the solver's tolerance, not a difference quotient
 * of whole runs. The sensitivities take part in the error test (CVodeSetSensErrCon). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "sensitivity.h"

struct lugri_sens {
    int np;
    lugri_sens_param which[LUGRI_SENS_MAXP];
    lugri_sens_opts o;
    lugre_params p;
    lugre_inputs in;
    double t; /* where the solution stands */
    SUNContext sun;
    void *mem;
    N_Vector y;
    N_Vector *yS;
    SUNMatrix A;
    SUNLinearSolver LS;
    long steps_before; /* steps of the runs before the last (re)start */
    int started;
    char msg[200];
};

static int s_rhs(realtype t, N_Vector y, N_Vector ydot, void *ud)
{
    (void)t;
    lugri_sens *s = ud;
    return lugre_plant_rhs(&s->p, &s->in, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
}

static int s_jac(realtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *ud, N_Vector t1,
                 N_Vector t2, N_Vector t3)
{
    (void)t, (void)fy, (void)t1, (void)t2, (void)t3;
    lugri_sens *s = ud;
    double Jr[LUGRE_NSTATE][LUGRE_NSTATE];
    lugre_plant_jac(&s->p, &s->in, N_VGetArrayPointer(y), Jr);
    for (int i = 0; i < LUGRE_NSTATE; i++)
        for (int j = 0; j < LUGRE_NSTATE; j++)
            SM_ELEMENT_D(J, i, j) = Jr[i][j];
    return 0;
}

static int s_rhs_sens(int ns, realtype t, N_Vector y, N_Vector ydot, N_Vector *yS, N_Vector *ySdot,
                      void *ud, N_Vector t1, N_Vector t2)
{
    (void)t, (void)ydot, (void)t1, (void)t2;
    lugri_sens *s = ud;
    const double *yy = N_VGetArrayPointer(y);
    double J[LUGRE_NSTATE][LUGRE_NSTATE];
    lugre_plant_jac(&s->p, &s->in, yy, J);
    for (int j = 0; j < ns; j++) {
        const double *S = N_VGetArrayPointer(yS[j]);
        double *Sd = N_VGetArrayPointer(ySdot[j]);
        double dfdp[LUGRE_NSTATE];
        lugri_plant_dfdlogp(&s->p, &s->in, yy, s->which[j], dfdp);
        for (int r = 0; r < LUGRE_NSTATE; r++) {
            double acc = dfdp[r];
            for (int c = 0; c < LUGRE_NSTATE; c++)
                acc += J[r][c] * S[c];
            Sd[r] = acc;
            if (!isfinite(acc))
                return 1;
        }
    }
    return 0;
}

static void s_err_handler(int code, const char *module, const char *function, char *msg, void *ud)
{
    lugri_sens *s = ud;
    snprintf(s->msg, sizeof s->msg, "%s %s (%d): %s", module, function, code, msg);
}

int lugri_sens_new(lugri_sens **out, int np, const lugri_sens_param *which,
                   const lugri_sens_opts *o, char *err, size_t errlen)
{
    *out = NULL;
    if (np < 0 || np > LUGRI_SENS_MAXP) {
        snprintf(err, errlen, "sensitivities: %d parameters (at most %d)", np, LUGRI_SENS_MAXP);
        return LUGRE_EINVAL;
    }
    for (int j = 0; j < np; j++)
        if (which[j] < 0 || which[j] >= LUGRI_SP_COUNT) {
            snprintf(err, errlen, "sensitivities: parameter %d out of range", (int)which[j]);
            return LUGRE_EINVAL;
        }
    lugri_sens *s = calloc(1, sizeof *s);
    if (!s)
        return LUGRE_ENOMEM;
    s->np = np;
    memcpy(s->which, which, sizeof(*which) * (size_t)np);
    if (o)
        s->o = *o;
    if (s->o.rtol <= 0)
        s->o.rtol = 1e-8;
    if (s->o.atol <= 0)
        s->o.atol = 1e-10;
    if (s->o.rtol_s <= 0)
        s->o.rtol_s = 1e-6;
    if (s->o.max_steps <= 0)
        s->o.max_steps = 200000;
    if (s->o.no_sensitivities)
        s->np = 0;
    lugre_model m;
    lugre_model_default(&m);
    s->p = m.p;
    s->in = m.in;
    int bad = SUNContext_Create(NULL, &s->sun) != 0;
    if (!bad) {
        s->y = N_VNew_Serial(LUGRE_NSTATE, s->sun);
        s->A = s->y ? SUNDenseMatrix(LUGRE_NSTATE, LUGRE_NSTATE, s->sun) : NULL;
        s->LS = s->A ? SUNLinSol_Dense(s->y, s->A, s->sun) : NULL;
        bad = !s->LS;
    }
    if (!bad && s->np > 0) {
        s->yS = N_VCloneVectorArray(s->np, s->y);
        bad = !s->yS;
    }
    if (!bad) {
        N_VConst(0.0, s->y);
        s->mem = CVodeCreate(CV_BDF, s->sun);
        bad = !s->mem || CVodeInit(s->mem, s_rhs, 0.0, s->y) != CV_SUCCESS;
    }
    if (!bad) {
        CVodeSetErrHandlerFn(s->mem, s_err_handler, s);
        CVodeSetUserData(s->mem, s);
        bad = CVodeSStolerances(s->mem, s->o.rtol, s->o.atol) != CV_SUCCESS ||
              CVodeSetLinearSolver(s->mem, s->LS, s->A) != CV_SUCCESS ||
              CVodeSetJacFn(s->mem, s_jac) != CV_SUCCESS ||
              CVodeSetMaxNumSteps(s->mem, s->o.max_steps) != CV_SUCCESS;
    }
    if (!bad && s->np > 0) {
        for (int j = 0; j < s->np; j++)
            N_VConst(0.0, s->yS[j]);
        double abstol[LUGRI_SENS_MAXP];
        for (int j = 0; j < s->np; j++)
            abstol[j] = s->o.atol;
        bad = CVodeSensInit(s->mem, s->np, CV_STAGGERED, s_rhs_sens, s->yS) != CV_SUCCESS ||
              CVodeSensSStolerances(s->mem, s->o.rtol_s, abstol) != CV_SUCCESS ||
              CVodeSetSensErrCon(s->mem, SUNTRUE) != CV_SUCCESS;
    }
    if (bad) {
        snprintf(err, errlen, "sensitivity solver set-up failed%s%s", s->msg[0] ? ": " : "",
                 s->msg);
        lugri_sens_destroy(&s);
        return LUGRE_ESOLVER;
    }
    *out = s;
    return LUGRE_OK;
}

void lugri_sens_destroy(lugri_sens **sp)
{
    if (!sp || !*sp)
        return;
    lugri_sens *s = *sp;
    if (s->mem)
        CVodeFree(&s->mem);
    if (s->yS)
        N_VDestroyVectorArray(s->yS, s->np);
    if (s->LS)
        SUNLinSolFree(s->LS);
    if (s->A)
        SUNMatDestroy(s->A);
    if (s->y)
        N_VDestroy(s->y);
    if (s->sun)
        SUNContext_Free(&s->sun);
    free(s);
    *sp = NULL;
}

static long s_run_steps(const lugri_sens *s)
{
    long n = 0;
    if (s->started)
        CVodeGetNumSteps(s->mem, &n);
    return n;
}

/* Restarts at s->t from the solution in s->y and s->yS (a discontinuity of the inputs). */
static int s_restart(lugri_sens *s, char *err, size_t errlen)
{
    s->steps_before += s_run_steps(s);
    s->msg[0] = '\0';
    int rc = CVodeReInit(s->mem, s->t, s->y);
    if (rc == CV_SUCCESS && s->np > 0)
        rc = CVodeSensReInit(s->mem, CV_STAGGERED, s->yS);
    if (rc != CV_SUCCESS) {
        snprintf(err, errlen, "sensitivity solver restart failed: %s", s->msg);
        return LUGRE_ESOLVER;
    }
    s->started = 1;
    return LUGRE_OK;
}

int lugri_sens_start(lugri_sens *s, const lugre_params *p, const lugre_inputs *in, double t0,
                     const double y0[LUGRE_NSTATE], char *err, size_t errlen)
{
    /* Not lugre_params_validate(): a search may cross its relations (Fs >= Fc) on the way;
     * the right-hand side needs only positive m, vs, alpha, Fc, Fs and a known law. */
    if (!lugre_law(p->law) || !(p->m > 0) || !(p->vs > 0) || !(p->alpha > 0) || !(p->Fc > 0) ||
        !(p->Fs > 0) ||
        !isfinite(p->m + p->k + p->sigma0 + p->sigma1 + p->sigma2 + p->Fc + p->Fs + p->vs +
                  p->alpha + p->vd)) {
        snprintf(err, errlen, "parameters outside the model's domain");
        return LUGRE_EINVAL;
    }
    s->p = *p;
    s->in = *in;
    s->t = t0;
    memcpy(N_VGetArrayPointer(s->y), y0, sizeof(double) * LUGRE_NSTATE);
    for (int j = 0; j < s->np; j++)
        N_VConst(0.0, s->yS[j]);
    return s_restart(s, err, errlen);
}

int lugri_sens_set_inputs(lugri_sens *s, const lugre_inputs *in, char *err, size_t errlen)
{
    if (in->vp == s->in.vp && in->u == s->in.u)
        return LUGRE_OK;
    s->in = *in;
    return s_restart(s, err, errlen);
}

int lugri_sens_advance(lugri_sens *s, double tout, double y[LUGRE_NSTATE], double *S, double *F,
                       double *dF, char *err, size_t errlen)
{
    if (!s->started) {
        snprintf(err, errlen, "sensitivity solver not started");
        return LUGRE_EINVAL;
    }
    if (tout > s->t) {
        realtype tret = s->t;
        s->msg[0] = '\0';
        /* tout is a sample time: stop there exactly (inputs may change at it) */
        CVodeSetStopTime(s->mem, tout);
        int rc = CVode(s->mem, tout, s->y, &tret, CV_NORMAL);
        if (rc < 0) {
            snprintf(err, errlen, "the model run failed at t = %.6g s (CVODES code %d)%s%s", tret,
                     rc, s->msg[0] ? ": " : "", s->msg);
            return LUGRE_ESOLVER;
        }
        s->t = tout;
        if (s->np > 0 && CVodeGetSens(s->mem, &tret, s->yS) != CV_SUCCESS) {
            snprintf(err, errlen, "sensitivities unavailable at t = %.6g s", tout);
            return LUGRE_ESOLVER;
        }
    }
    const double *yy = N_VGetArrayPointer(s->y);
    memcpy(y, yy, sizeof(double) * LUGRE_NSTATE);
    if (S)
        for (int j = 0; j < s->np; j++)
            memcpy(S + j * LUGRE_NSTATE, N_VGetArrayPointer(s->yS[j]),
                   sizeof(double) * LUGRE_NSTATE);
    if (F || dF) {
        const lugre_law_ops *law = lugre_law(s->p.law);
        lugre_friction_eval fe;
        law->eval(&s->p, yy[LUGRE_IV], yy[LUGRE_IZ], &fe);
        if (F)
            *F = fe.F;
        for (int j = 0; dF && j < s->np; j++) {
            const double *Sj = N_VGetArrayPointer(s->yS[j]);
            dF[j] = fe.dF_dv * Sj[LUGRE_IV] + fe.dF_dz * Sj[LUGRE_IZ] +
                    lugri_plant_force_dlogp(&s->p, yy, s->which[j]);
        }
    }
    return LUGRE_OK;
}

long lugri_sens_steps(const lugri_sens *s)
{
    return s->steps_before + s_run_steps(s);
}
