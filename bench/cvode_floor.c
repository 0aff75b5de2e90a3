/* cvode_floor.c: the minimal CVODE program of the benchmark (see cvode_floor.h). It uses
 * SUNDIALS and libm only. The arithmetic of the right-hand side follows the model's formulas
 * in the same order as the project's, so both solvers see the same numbers and take the same
 * steps; what differs is only what is wrapped around them. */
#include "cvode_floor.h"

#include <math.h>
#include <string.h>
#include <time.h>

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

void cvode_floor_params_fig4(cvode_floor_params *p)
{
    p->m = 1.0;
    p->k = 2.0;
    p->vp = 2.0;
    p->u = 0.0;
    p->sigma0 = 2900.0;
    p->sigma1 = 107.0;
    p->sigma2 = 0.0;
    p->Fc = 2.94;
    p->Fs = 5.88;
    p->vs = 0.1;
    p->alpha = 1.0;
    p->vth = p->vs / 2.0;
}

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int rhs(realtype t, N_Vector yv, N_Vector ydv, void *ud)
{
    (void)t;
    const cvode_floor_params *p = ud;
    const double *y = N_VGetArrayPointer(yv);
    double *yd = N_VGetArrayPointer(ydv);
    double l = y[1], v = y[2], z = y[3];
    double g = p->Fc + (p->Fs - p->Fc) * exp(-pow(fabs(v / p->vs), p->alpha));
    double h = p->sigma0 * fabs(v) / g;
    double zdot = v - h * z;
    double F = p->sigma0 * z + p->sigma1 * zdot + p->sigma2 * v;
    yd[0] = v;
    yd[1] = p->vp - v;
    yd[2] = (p->k * l - F + p->u) / p->m;
    yd[3] = zdot;
    return 0;
}

/* CVODE zeroes the matrix before calling this (direct linear solver): only the non-zero
 * entries are written. */
static int jac(realtype t, N_Vector yv, N_Vector fy, SUNMatrix J, void *ud, N_Vector t1,
               N_Vector t2, N_Vector t3)
{
    (void)t, (void)fy, (void)t1, (void)t2, (void)t3;
    const cvode_floor_params *p = ud;
    const double *y = N_VGetArrayPointer(yv);
    double v = y[2], z = y[3];
    double sg = (v > 0) - (v < 0);
    double r = pow(fabs(v / p->vs), p->alpha);
    double e = exp(-r);
    double g = p->Fc + (p->Fs - p->Fc) * e;
    double absv_dg = -(p->Fs - p->Fc) * e * p->alpha * r * sg; /* |v| g'(v) */
    double h = p->sigma0 * fabs(v) / g;
    double dh_dv = p->sigma0 * (sg * g - absv_dg) / (g * g);
    double dzdot_dv = 1.0 - z * dh_dv;
    double dzdot_dz = -h;
    double dF_dv = p->sigma1 * dzdot_dv + p->sigma2;
    double dF_dz = p->sigma0 + p->sigma1 * dzdot_dz;
    SM_ELEMENT_D(J, 0, 2) = 1.0;
    SM_ELEMENT_D(J, 1, 2) = -1.0;
    SM_ELEMENT_D(J, 2, 1) = p->k / p->m;
    SM_ELEMENT_D(J, 2, 2) = -dF_dv / p->m;
    SM_ELEMENT_D(J, 2, 3) = -dF_dz / p->m;
    SM_ELEMENT_D(J, 3, 2) = dzdot_dv;
    SM_ELEMENT_D(J, 3, 3) = dzdot_dz;
    return 0;
}

static int roots(realtype t, N_Vector yv, realtype *gout, void *ud)
{
    (void)t;
    const cvode_floor_params *p = ud;
    double v = N_VGetArrayPointer(yv)[2];
    gout[0] = v;
    gout[1] = v - p->vth;
    gout[2] = v + p->vth;
    return 0;
}

static void record_sample(const cvode_floor_problem *pb, cvode_floor_result *res, double t,
                          const double *y)
{
    if (!pb->sample_t || res->n_samples >= pb->n_samples_max)
        return;
    pb->sample_t[res->n_samples] = t;
    pb->sample_x[res->n_samples] = y[0];
    pb->sample_v[res->n_samples] = y[2];
    res->n_samples++;
}

/* Adds the counters of the run since the last (re)init to res (CVodeReInit zeroes them). */
static void add_counters(void *mem, cvode_floor_result *res)
{
    long n[7] = {0};
    CVodeGetNumSteps(mem, &n[0]);
    CVodeGetNumRhsEvals(mem, &n[1]);
    CVodeGetNumJacEvals(mem, &n[2]);
    CVodeGetNumLinSolvSetups(mem, &n[3]);
    CVodeGetNumErrTestFails(mem, &n[4]);
    CVodeGetNumNonlinSolvConvFails(mem, &n[5]);
    CVodeGetNumGEvals(mem, &n[6]);
    res->steps += n[0], res->rhs_evals += n[1], res->jac_evals += n[2];
    res->lin_setups += n[3], res->err_fails += n[4], res->conv_fails += n[5];
    res->root_evals += n[6];
}

int cvode_floor_run(const cvode_floor_problem *pb, cvode_floor_result *res)
{
    memset(res, 0, sizeof *res);
    double c0 = cpu_now();
    cvode_floor_params p = pb->p; /* user data: lives for the whole run */
    SUNContext sun = NULL;
    void *mem = NULL;
    N_Vector y = NULL;
    SUNMatrix A = NULL;
    SUNLinearSolver LS = NULL;
    int flag = -1;
    if (SUNContext_Create(NULL, &sun) != 0)
        goto done;
    y = N_VNew_Serial(4, sun);
    A = SUNDenseMatrix(4, 4, sun);
    if (!y || !A)
        goto done;
    LS = SUNLinSol_Dense(y, A, sun);
    mem = CVodeCreate(CV_BDF, sun);
    if (!LS || !mem)
        goto done;
    double *yd = N_VGetArrayPointer(y);
    memcpy(yd, pb->y0, sizeof pb->y0);
    if ((flag = CVodeInit(mem, rhs, 0.0, y)) != CV_SUCCESS ||
        (flag = CVodeSetUserData(mem, &p)) != CV_SUCCESS ||
        (flag = CVodeSStolerances(mem, pb->rtol, pb->atol)) != CV_SUCCESS ||
        (flag = CVodeSetLinearSolver(mem, LS, A)) != CV_SUCCESS ||
        (flag = CVodeSetJacFn(mem, jac)) != CV_SUCCESS ||
        (flag = CVodeSetMaxNumSteps(mem, pb->max_steps > 0 ? pb->max_steps : 100000)) !=
            CV_SUCCESS ||
        (flag = CVodeRootInit(mem, 3, roots)) != CV_SUCCESS)
        goto done;

    int sticking = fabs(pb->y0[2]) < p.vth;
    long stride = pb->sample_stride > 0 ? pb->sample_stride : 1;
    realtype t = 0.0;
    record_sample(pb, res, 0.0, yd);
    for (long k = 1; k <= pb->n_out; k++) {
        realtype tout = (double)k * pb->dt;
        if (pb->restart_every > 0 && k > 1 && (k - 1) % pb->restart_every == 0) {
            add_counters(mem, res);
            if ((flag = CVodeReInit(mem, (double)(k - 1) * pb->dt, y)) != CV_SUCCESS)
                goto done;
        }
        for (;;) {
            flag = CVode(mem, tout, y, &t, CV_NORMAL);
            if (flag < 0)
                goto done;
            if (flag != CV_ROOT_RETURN)
                break;
            int found[3];
            CVodeGetRootInfo(mem, found);
            res->root_stops++;
            /* the phase changes as the project's: |v| rose above vth (v - vth rising or
             * v + vth falling) or fell below it */
            for (int i = 1; i <= 2; i++) {
                if (!found[i])
                    continue;
                int rising_abs = (i == 1) == (found[i] > 0);
                if (rising_abs == !sticking)
                    continue;
                sticking = !rising_abs;
                if (rising_abs) {
                    if (pb->slip_t && res->n_slips < pb->n_slip_max)
                        pb->slip_t[res->n_slips] = t;
                    res->n_slips++;
                }
            }
        }
        if (k % stride == 0)
            record_sample(pb, res, tout, yd);
    }
    flag = 0;
    res->t = t;
    memcpy(res->y, yd, sizeof res->y);
    add_counters(mem, res);
done:
    if (mem)
        CVodeFree(&mem);
    if (LS)
        SUNLinSolFree(LS);
    if (A)
        SUNMatDestroy(A);
    if (y)
        N_VDestroy(y);
    if (sun)
        SUNContext_Free(&sun);
    res->flag = flag;
    res->cpu_s = cpu_now() - c0;
    return flag;
}
