/* integrator.c: the SUNDIALS wrappers behind lugri_integ. All SUNDIALS memory is taken in
 * lugri_integ_new(); advancing and re-initialising allocate nothing. SUNDIALS' own error
 * printing is replaced by a handler that keeps the last message, so the core does no I/O. */
#include <math.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_erkstep.h>
#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "integrator.h"

typedef enum { S_CVODE, S_ERK, S_ARK } s_backend;

struct lugri_integ {
    lugri_ode ode;
    lugre_solver_opts o;
    s_backend be;
    SUNContext sun;
    void *mem;
    N_Vector y;
    SUNMatrix A;
    SUNLinearSolver LS;
    ARKodeButcherTable rk4;
    double h_fixed;
    long max_steps; /* the solver's limit of steps per advance, as last set */
    int bad_root;   /* 1: the last advance ended at a root function value that was not finite */
    double bad_root_t;
    lugre_work base; /* counters of solver runs before the last re-init */
    long root_calls; /* root function evaluations, counted here: SUNDIALS leaves its own
                        counter uninitialised when a run fails before its first step */
    char msg[200];   /* SUNDIALS' last error message */
};

/* ---- callbacks: SUNDIALS types to plain arrays -------------------------------------------- */

static int s_rhs(realtype t, N_Vector y, N_Vector ydot, void *ud)
{
    lugri_integ *it = ud;
    return it->ode.rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), it->ode.ctx);
}

static int s_jac(realtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *ud, N_Vector t1,
                 N_Vector t2, N_Vector t3)
{
    (void)fy, (void)t1, (void)t2, (void)t3;
    lugri_integ *it = ud;
    double Jr[LUGRI_INTEG_MAXDIM * LUGRI_INTEG_MAXDIM];
    int rc = it->ode.jac(t, N_VGetArrayPointer(y), Jr, it->ode.ctx);
    if (rc != 0)
        return rc;
    int n = it->ode.dim;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++)
            SM_ELEMENT_D(J, i, j) = Jr[i * n + j];
    return 0;
}

static int s_roots(realtype t, N_Vector y, realtype *g, void *ud)
{
    lugri_integ *it = ud;
    it->root_calls++;
    int rc = it->ode.roots(t, N_VGetArrayPointer(y), g, it->ode.ctx);
    if (rc != 0)
        return rc;
    /* SUNDIALS' root finding never ends on a NaN (its sign tests all fail): refuse it */
    for (int i = 0; i < it->ode.nroots; i++)
        if (!isfinite(g[i])) {
            it->bad_root = 1;
            it->bad_root_t = t;
            return -1;
        }
    return 0;
}

static int s_post_step(realtype t, N_Vector y, void *ud)
{
    lugri_integ *it = ud;
    return it->ode.check(t, it->h_fixed, N_VGetArrayPointer(y), it->ode.ctx);
}

static void s_err_handler(int code, const char *module, const char *function, char *msg, void *ud)
{
    lugri_integ *it = ud;
    snprintf(it->msg, sizeof it->msg, "%s %s (%d): %s", module, function, code, msg);
}

/* ---- set-up ------------------------------------------------------------------------------ */

static int s_fail(char *err, size_t errlen, const char *what)
{
    snprintf(err, errlen, "solver set-up failed: %s", what);
    return LUGRE_ESOLVER;
}

/* The classical fourth-order Runge-Kutta tableau (ARKODE ships none by that name), written
 * with a fifth stage at c = 1 whose row equals b: that stage is y_{n+1} itself, b5 = 0.
 * Why: SUNDIALS before 6.7 treats every table whose last node is c = 1 as first-same-as-last
 * and reuses the last stage's f as the next step's first stage. For plain RK4 (last row
 * != b) that silently makes it third order (measured: order 3.04, tests/test_integrator.c).
 * With the extra stage the reuse is exact, so the method is classical RK4 at 4 new
 * right-hand sides per step on any SUNDIALS version. */
static ARKodeButcherTable s_rk4_table(void)
{
    static const realtype c[5] = {0.0, 0.5, 0.5, 1.0, 1.0};
    static const realtype A[25] = {0, 0, 0,       0,       0,       0.5,     0, 0, 0,
                                   0, 0, 0.5,     0,       0,       0,       0, 0, 1.0,
                                   0, 0, 1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6, 0};
    static const realtype b[5] = {1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6, 0};
    return ARKodeButcherTable_Create(5, 4, 0, (realtype *)c, (realtype *)A, (realtype *)b, NULL);
}

static int s_setup_cvode(lugri_integ *it, double t0)
{
    it->mem = CVodeCreate(CV_BDF, it->sun);
    if (!it->mem || CVodeInit(it->mem, s_rhs, t0, it->y) != CV_SUCCESS)
        return -1;
    CVodeSetErrHandlerFn(it->mem, s_err_handler, it);
    CVodeSetUserData(it->mem, it);
    if (CVodeSStolerances(it->mem, it->o.rtol, it->o.atol) != CV_SUCCESS)
        return -1;
    if (CVodeSetLinearSolver(it->mem, it->LS, it->A) != CV_SUCCESS)
        return -1;
    if (it->ode.jac)
        CVodeSetJacFn(it->mem, s_jac);
    CVodeSetMaxNumSteps(it->mem, it->o.max_internal_steps);
    if (it->o.max_step > 0)
        CVodeSetMaxStep(it->mem, it->o.max_step);
    if (it->ode.nroots > 0 && CVodeRootInit(it->mem, it->ode.nroots, s_roots) != CV_SUCCESS)
        return -1;
    return 0;
}

static int s_setup_erk(lugri_integ *it, double t0)
{
    it->mem = ERKStepCreate(s_rhs, t0, it->y, it->sun);
    if (!it->mem)
        return -1;
    ERKStepSetErrHandlerFn(it->mem, s_err_handler, it);
    ERKStepSetUserData(it->mem, it);
    if (it->o.method == LUGRE_METHOD_RK4) {
        it->rk4 = s_rk4_table();
        if (!it->rk4 || ERKStepSetTable(it->mem, it->rk4) != ARK_SUCCESS)
            return -1;
        if (ERKStepSetFixedStep(it->mem, it->h_fixed) != ARK_SUCCESS)
            return -1;
        if (it->ode.check)
            ERKStepSetPostprocessStepFn(it->mem, s_post_step);
    } else {
        if (ERKStepSetTableNum(it->mem, ARKODE_DORMAND_PRINCE_7_4_5) != ARK_SUCCESS)
            return -1;
        if (ERKStepSStolerances(it->mem, it->o.rtol, it->o.atol) != ARK_SUCCESS)
            return -1;
        if (it->o.max_step > 0)
            ERKStepSetMaxStep(it->mem, it->o.max_step);
    }
    ERKStepSetMaxNumSteps(it->mem, it->o.max_internal_steps);
    if (it->ode.nroots > 0 && ERKStepRootInit(it->mem, it->ode.nroots, s_roots) != ARK_SUCCESS)
        return -1;
    return 0;
}

static int s_setup_ark(lugri_integ *it, double t0)
{
    it->mem = ARKStepCreate(NULL, s_rhs, t0, it->y, it->sun);
    if (!it->mem)
        return -1;
    ARKStepSetErrHandlerFn(it->mem, s_err_handler, it);
    ARKStepSetUserData(it->mem, it);
    if (ARKStepSetTableNum(it->mem, ARKODE_ESDIRK436L2SA_6_3_4, ARKODE_ERK_NONE) != ARK_SUCCESS)
        return -1;
    if (ARKStepSStolerances(it->mem, it->o.rtol, it->o.atol) != ARK_SUCCESS)
        return -1;
    if (ARKStepSetLinearSolver(it->mem, it->LS, it->A) != ARK_SUCCESS)
        return -1;
    if (it->ode.jac)
        ARKStepSetJacFn(it->mem, s_jac);
    /* ARKStep keeps its Newton matrix while gamma changes by < 20 % and then trusts a stale
     * convergence rate: stage values pass with one iteration and miss the tolerance
     * (error 7.5e-5 at rtol 1e-10 on an oscillator). A 4x4 LU is cheap: rebuild it whenever
     * gamma moves. */
    ARKStepSetDeltaGammaMax(it->mem, 1e-6);
    ARKStepSetMaxNumSteps(it->mem, it->o.max_internal_steps);
    if (it->o.max_step > 0)
        ARKStepSetMaxStep(it->mem, it->o.max_step);
    if (it->ode.nroots > 0 && ARKStepRootInit(it->mem, it->ode.nroots, s_roots) != ARK_SUCCESS)
        return -1;
    return 0;
}

int lugri_integ_new(lugri_integ **out, const lugri_ode *ode, const lugre_solver_opts *o, double t0,
                    const double *y0, char *err, size_t errlen)
{
    *out = NULL;
    if (!ode || !ode->rhs || ode->dim < 1 || ode->dim > LUGRI_INTEG_MAXDIM || ode->nroots < 0 ||
        ode->nroots > LUGRI_INTEG_MAXROOTS || (ode->nroots > 0 && !ode->roots)) {
        snprintf(err, errlen, "integrator: bad ODE description");
        return LUGRE_EINVAL;
    }
    int rc = lugre_solver_opts_validate(o, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    lugri_integ *it = calloc(1, sizeof *it);
    if (!it)
        return LUGRE_ENOMEM;
    it->ode = *ode;
    it->o = *o;
    if (it->o.max_internal_steps <= 0)
        it->o.max_internal_steps = 100000;
    it->h_fixed = o->fixed_step > 0 ? o->fixed_step : o->dt;
    it->max_steps = it->o.max_internal_steps;
    it->be = o->method == LUGRE_METHOD_BDF    ? S_CVODE
             : o->method == LUGRE_METHOD_DIRK ? S_ARK
                                              : S_ERK;
    int bad = SUNContext_Create(NULL, &it->sun) != 0;
    if (!bad) {
        it->y = N_VNew_Serial(ode->dim, it->sun);
        bad = !it->y;
    }
    if (!bad) {
        memcpy(N_VGetArrayPointer(it->y), y0, sizeof(double) * (size_t)ode->dim);
        if (it->be != S_ERK) {
            it->A = SUNDenseMatrix(ode->dim, ode->dim, it->sun);
            it->LS = it->A ? SUNLinSol_Dense(it->y, it->A, it->sun) : NULL;
            bad = !it->LS;
        }
    }
    if (!bad) {
        bad = it->be == S_CVODE ? s_setup_cvode(it, t0)
              : it->be == S_ERK ? s_setup_erk(it, t0)
                                : s_setup_ark(it, t0);
    }
    if (bad) {
        s_fail(err, errlen, it->msg[0] ? it->msg : "SUNDIALS refused the settings");
        lugri_integ_destroy(&it);
        return LUGRE_ESOLVER;
    }
    *out = it;
    return LUGRE_OK;
}

void lugri_integ_destroy(lugri_integ **ip)
{
    if (!ip || !*ip)
        return;
    lugri_integ *it = *ip;
    if (it->mem) {
        if (it->be == S_CVODE)
            CVodeFree(&it->mem);
        else if (it->be == S_ERK)
            ERKStepFree(&it->mem);
        else
            ARKStepFree(&it->mem);
    }
    if (it->rk4)
        ARKodeButcherTable_Free(it->rk4);
    if (it->LS)
        SUNLinSolFree(it->LS);
    if (it->A)
        SUNMatDestroy(it->A);
    if (it->y)
        N_VDestroy(it->y);
    if (it->sun)
        SUNContext_Free(&it->sun);
    free(it);
    *ip = NULL;
}

/* Counters of the current run (since the last (re)init). */
static void s_run_work(const lugri_integ *it, lugre_work *w)
{
    memset(w, 0, sizeof *w);
    long nfi = 0;
    switch (it->be) {
    case S_CVODE:
        CVodeGetNumSteps(it->mem, &w->steps);
        CVodeGetNumRhsEvals(it->mem, &w->rhs_evals);
        CVodeGetNumJacEvals(it->mem, &w->jac_evals);
        CVodeGetNumLinSolvSetups(it->mem, &w->lin_setups);
        CVodeGetNumErrTestFails(it->mem, &w->err_fails);
        CVodeGetNumNonlinSolvConvFails(it->mem, &w->conv_fails);
        break;
    case S_ERK:
        ERKStepGetNumSteps(it->mem, &w->steps);
        ERKStepGetNumRhsEvals(it->mem, &w->rhs_evals);
        ERKStepGetNumErrTestFails(it->mem, &w->err_fails);
        break;
    case S_ARK:
        ARKStepGetNumSteps(it->mem, &w->steps);
        ARKStepGetNumRhsEvals(it->mem, &nfi, &w->rhs_evals); /* explicit part is empty */
        w->rhs_evals += nfi;
        ARKStepGetNumJacEvals(it->mem, &w->jac_evals);
        ARKStepGetNumLinSolvSetups(it->mem, &w->lin_setups);
        ARKStepGetNumErrTestFails(it->mem, &w->err_fails);
        ARKStepGetNumNonlinSolvConvFails(it->mem, &w->conv_fails);
        break;
    }
}

/* a + b for counters: never negative, saturating instead of overflowing */
static long s_count_add(long a, long b)
{
    if (a < 0)
        a = 0;
    if (b < 0)
        b = 0;
    return a > LONG_MAX - b ? LONG_MAX : a + b;
}

static void s_work_add(lugre_work *a, const lugre_work *b)
{
    a->steps = s_count_add(a->steps, b->steps);
    a->rhs_evals = s_count_add(a->rhs_evals, b->rhs_evals);
    a->jac_evals = s_count_add(a->jac_evals, b->jac_evals);
    a->lin_setups = s_count_add(a->lin_setups, b->lin_setups);
    a->err_fails = s_count_add(a->err_fails, b->err_fails);
    a->conv_fails = s_count_add(a->conv_fails, b->conv_fails);
}

long lugri_integ_steps(const lugri_integ *it)
{
    long n = 0;
    if (it->be == S_CVODE)
        CVodeGetNumSteps(it->mem, &n);
    else if (it->be == S_ERK)
        ERKStepGetNumSteps(it->mem, &n);
    else
        ARKStepGetNumSteps(it->mem, &n);
    return s_count_add(it->base.steps, n);
}

void lugri_integ_limit_steps(lugri_integ *it, long n)
{
    if (n < 1)
        n = 1;
    if (n > it->o.max_internal_steps)
        n = it->o.max_internal_steps;
    if (n == it->max_steps)
        return;
    if (it->be == S_CVODE)
        CVodeSetMaxNumSteps(it->mem, n);
    else if (it->be == S_ERK)
        ERKStepSetMaxNumSteps(it->mem, n);
    else
        ARKStepSetMaxNumSteps(it->mem, n);
    it->max_steps = n;
}

void lugri_integ_work(const lugri_integ *it, lugre_work *w)
{
    s_run_work(it, w);
    s_work_add(w, &it->base);
    w->root_evals = it->root_calls;
}

int lugri_integ_reinit(lugri_integ *it, double t0, const double *y0, char *err, size_t errlen)
{
    lugre_work run;
    s_run_work(it, &run);
    s_work_add(&it->base, &run);
    memcpy(N_VGetArrayPointer(it->y), y0, sizeof(double) * (size_t)it->ode.dim);
    int rc = it->be == S_CVODE ? CVodeReInit(it->mem, t0, it->y)
             : it->be == S_ERK ? ERKStepReInit(it->mem, s_rhs, t0, it->y)
                               : ARKStepReInit(it->mem, NULL, s_rhs, t0, it->y);
    if (rc != 0) {
        snprintf(err, errlen, "solver re-init failed: %s", it->msg);
        return LUGRE_ESOLVER;
    }
    return LUGRE_OK;
}

static int s_map_error(const lugri_integ *it, int rc, char *err, size_t errlen)
{
    if (it->bad_root) {
        snprintf(err, errlen, "a root function was not finite at t = %.6g", it->bad_root_t);
        return LUGRE_ESOLVER;
    }
    /* ARKODE and CVODE share the meaning of these codes; -37 is ARKODE's refused step. */
    if (it->be != S_CVODE && rc == ARK_POSTPROCESS_STEP_FAIL) {
        snprintf(err, errlen, "step refused by the stability check");
        return LUGRE_EUNSTABLE;
    }
    const char *what = rc == -1   ? "too much work (max_internal_steps reached)"
                       : rc == -2 ? "too much accuracy requested"
                       : rc == -3 ? "repeated error-test failures"
                       : rc == -4 ? "repeated convergence failures"
                       : rc == -8 || rc == -9 || rc == -10 || rc == -11
                           ? "the right-hand side failed"
                           : "solver error";
    snprintf(err, errlen, "%s (code %d)%s%s", what, rc, it->msg[0] ? ": " : "", it->msg);
    return LUGRE_ESOLVER;
}

int lugri_integ_advance(lugri_integ *it, double tout, double *t, double *y, int *roots, char *err,
                        size_t errlen)
{
    realtype tret = 0;
    int rc;
    it->msg[0] = '\0';
    it->bad_root = 0;
    switch (it->be) {
    case S_CVODE:
        rc = CVode(it->mem, tout, it->y, &tret, CV_NORMAL);
        break;
    case S_ERK:
        if (it->o.method == LUGRE_METHOD_RK4)
            ERKStepSetStopTime(it->mem, tout); /* land on the step boundary exactly */
        rc = ERKStepEvolve(it->mem, tout, it->y, &tret, ARK_NORMAL);
        break;
    default:
        rc = ARKStepEvolve(it->mem, tout, it->y, &tret, ARK_NORMAL);
        break;
    }
    if (rc < 0)
        return s_map_error(it, rc, err, errlen);
    *t = tret;
    memcpy(y, N_VGetArrayPointer(it->y), sizeof(double) * (size_t)it->ode.dim);
    if (rc == CV_ROOT_RETURN) { /* == ARK_ROOT_RETURN */
        if (roots) {
            if (it->be == S_CVODE)
                CVodeGetRootInfo(it->mem, roots);
            else if (it->be == S_ERK)
                ERKStepGetRootInfo(it->mem, roots);
            else
                ARKStepGetRootInfo(it->mem, roots);
        }
        return 1;
    }
    return 0;
}
