/* cvode_floor.h: the floor of the core benchmark. The paper's Figure 4 stick-slip case written
 * directly against SUNDIALS CVODE, with nothing of lugre in it: BDF, Newton with the dense
 * direct solver and an analytic Jacobian written inline, one CVode(..., CV_NORMAL) call per
 * output time, and the same three root functions as the project (v, v - vth, v + vth), so
 * that the solver does the same work as lugre_sim_step() does. What the project costs over
 * this program is its overhead.
 *
 * State y = (x, l, v, z):
 *   x' = v,  l' = vp - v,  m v' = k l - F + u,  z' = v - sigma0 |v| z / g(v),
 *   F = sigma0 z + sigma1 z' + sigma2 v,  g(v) = Fc + (Fs - Fc) exp(-|v/vs|^alpha).
 */
#ifndef LUGRI_BENCH_CVODE_FLOOR_H
#define LUGRI_BENCH_CVODE_FLOOR_H

#include <stddef.h>

typedef struct cvode_floor_params {
    double m, k, vp, u;
    double sigma0, sigma1, sigma2;
    double Fc, Fs, vs, alpha;
    double vth; /* stick threshold on |v| for the root functions */
} cvode_floor_params;

/* The paper's Figure 4 case: m=1 k=2 vp=2 u=0 sigma0=2900 sigma1=107 sigma2=0 Fc=2.94
 * Fs=5.88 vs=0.1 alpha=1, vth = vs/2. */
void cvode_floor_params_fig4(cvode_floor_params *p);

typedef struct cvode_floor_problem {
    cvode_floor_params p;
    double y0[4]; /* x, l, v, z at t = 0 */
    double rtol, atol;
    double dt;          /* output interval: one CVode call per output time k dt */
    long n_out;         /* number of output times */
    long max_steps;     /* CVodeSetMaxNumSteps; 0 = 100000 */
    long restart_every; /* CVodeReInit at every this many outputs, as lugre_sim_step does
                           (LUGRE_RESTART_EVERY); 0 = never */
    /* Optional recording (NULL to skip): the state every sample_stride outputs, starting
     * with t = 0, into t/x/v[0 .. n_samples_max), and the times at which |v| rose above
     * vth after a stick (slip events) into slip_t[0 .. n_slip_max). */
    long sample_stride;
    double *sample_t, *sample_x, *sample_v;
    size_t n_samples_max;
    double *slip_t;
    size_t n_slip_max;
} cvode_floor_problem;

typedef struct cvode_floor_result {
    double t;    /* time reached */
    double y[4]; /* state there */
    long steps, rhs_evals, jac_evals, lin_setups, err_fails, conv_fails, root_evals;
    long root_stops;           /* returns of CVode at a root */
    size_t n_samples, n_slips; /* recorded (n_slips counts all, even past n_slip_max) */
    double cpu_s;              /* process CPU time from set-up to tear-down */
    int flag;                  /* 0, or the failing CVODE return code */
} cvode_floor_result;

/* Runs the problem. Returns 0 on success, the CVODE error code (< 0) otherwise. */
int cvode_floor_run(const cvode_floor_problem *pb, cvode_floor_result *res);

#endif
