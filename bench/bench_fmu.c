/* bench_fmu.c: the FMU's cost over the core's. In one run, the paper's Figure 4 case (preset
 * paper-fig4, bdf, dt 0.01) stepped for the same span by
 *   core        lugre_sim_step(), one call per dt (the baseline);
 *   fmu_dostep  fmi3DoStep(h = dt) of lugre-capsule.fmu, dlopened from the unpacked FMU;
 *   fmu_loop    an importer's loop per step: fmi3SetFloat64(vp, u), fmi3DoStep,
 *               fmi3GetFloat64(x, v, F, l, z);
 *   fmu_varstep fmi3DoStep with the step size alternating between dt and dt/2 (a new
 *               segment at every step: the worst case of variable step sizes), per step;
 * and prints one JSON line each and a summary with the ratios against core, all measured in
 * this run (CPU time, median of the repetitions, interleaved). Nothing here asserts a time. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmu_import.h"
#include "lugre/sim.h"

#define MAX_REPEAT 51

typedef struct cfg {
    double t_end, dt;
    int repeat;
} cfg;

static double s_cpu(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int s_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double s_median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof v[0], s_cmp);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* ---- contestants: each returns its CPU seconds, the final state in y (x, v, F, l, z) ------- */

static double s_core(const cfg *c, long steps, double y[5])
{
    lugre_model m;
    lugre_solver_opts o;
    char err[256];
    lugre_model_preset(&m, "paper-fig4", err, sizeof err);
    lugre_solver_opts_default(&o);
    o.dt = c->dt;
    lugre_sim *s = NULL;
    if (lugre_sim_new(&s, &m, &o, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "bench_fmu: %s\n", err);
        exit(1);
    }
    lugre_step_out out;
    double t0 = s_cpu();
    for (long i = 0; i < steps; i++)
        if (lugre_sim_step(s, &out, err, sizeof err) != LUGRE_OK) {
            fprintf(stderr, "bench_fmu: core step %ld: %s\n", i, err);
            exit(1);
        }
    double cpu = s_cpu() - t0;
    y[0] = out.s.x, y[1] = out.s.v, y[2] = out.y.F, y[3] = out.s.l, y[4] = out.s.z;
    lugre_sim_destroy(&s);
    return cpu;
}

enum { MODE_DOSTEP, MODE_LOOP, MODE_VARSTEP };

static void s_log(fmi3InstanceEnvironment env, fmi3Status st, fmi3String cat, fmi3String msg)
{
    (void)env, (void)st, (void)cat;
    if (getenv("BENCH_FMU_LOG"))
        fprintf(stderr, "bench_fmu: FMU: %s\n", msg);
}

static double s_fmu(const fmu3 *f, const cfg *c, long steps, int mode, double y[5], long *retried)
{
    *retried = 0;
    fmi3Instance in = f->InstantiateCoSimulation("bench", f->token, f->resources, false, false,
                                                 false, false, NULL, 0, NULL, s_log, NULL);
    if (!in || f->EnterInitializationMode(in, false, 0, 0, false, 0) != fmi3OK ||
        f->ExitInitializationMode(in) != fmi3OK) {
        fprintf(stderr, "bench_fmu: the FMU did not initialize\n");
        exit(1);
    }
    /* value references as vars.h numbers them: x v F l z = 1..5; vp, u: rows 13, 14 + 10 */
    const fmi3ValueReference outs[5] = {1, 2, 3, 4, 5}, ins[2] = {23, 24};
    const double u[2] = {2.0, 0.0};
    double t = 0, t0 = s_cpu();
    fmi3Boolean ev, term, early;
    double last;
    for (long i = 0; i < steps; i++) {
        double h = mode == MODE_VARSTEP && (i % 2) ? 0.5 * c->dt : c->dt;
        if (mode == MODE_LOOP && f->SetFloat64(in, ins, 2, u, 2) != fmi3OK)
            exit(1);
        if (f->DoStep(in, t, h, false, &ev, &term, &early, &last) != fmi3OK) {
            /* the core refuses to restart shortly before v grazes the stick threshold
             * (bench/README.md); a refused step leaves the FMU as it was, and the step size
             * before needs no restart: an importer's answer */
            h = mode == MODE_VARSTEP && i > 0 && !(i % 2) ? 0.5 * c->dt : c->dt;
            if (mode != MODE_VARSTEP ||
                f->DoStep(in, t, h, false, &ev, &term, &early, &last) != fmi3OK) {
                fprintf(stderr, "bench_fmu: DoStep %ld failed\n", i);
                exit(1);
            }
            (*retried)++;
        }
        t += h;
        if (mode == MODE_LOOP && f->GetFloat64(in, outs, 5, y, 5) != fmi3OK)
            exit(1);
    }
    double cpu = s_cpu() - t0;
    f->GetFloat64(in, outs, 5, y, 5);
    f->FreeInstance(in);
    return cpu;
}

static void s_usage(FILE *out)
{
    fputs("usage: bench_fmu [--t-end T] [--repeat N] [--quick]\n\n"
          "The FMU's fmi3DoStep against the core's lugre_sim_step for the same steps of the\n"
          "paper's Figure 4 case (bdf, dt 0.01): JSON lines and the ratios, one run.\n\n"
          "options:\n"
          "  --t-end T    simulated span [s] (default 1000)\n"
          "  --repeat N   timed repetitions, interleaved; the median counts (default 5)\n"
          "  --quick      --t-end 100 --repeat 3\n"
          "  -h, --help   show this help\n",
          out);
}

int main(int argc, char **argv)
{
    cfg c = {.t_end = 1000, .dt = 0.01, .repeat = 5};
    for (int i = 1; i < argc; i++) {
        char *end = NULL;
        if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")) {
            s_usage(stdout);
            return 0;
        } else if (!strcmp(argv[i], "--quick")) {
            c.t_end = 100, c.repeat = 3;
        } else if (!strcmp(argv[i], "--t-end") && i + 1 < argc) {
            c.t_end = strtod(argv[++i], &end);
            if (*end || !(c.t_end > 0 && c.t_end <= 1e6)) {
                fprintf(stderr, "bench_fmu: --t-end %s: give a span in (0, 1e6] s\n", argv[i]);
                return 2;
            }
        } else if (!strcmp(argv[i], "--repeat") && i + 1 < argc) {
            c.repeat = (int)strtol(argv[++i], &end, 10);
            if (*end || c.repeat < 1 || c.repeat > MAX_REPEAT) {
                fprintf(stderr, "bench_fmu: --repeat %s: give 1 to %d\n", argv[i], MAX_REPEAT);
                return 2;
            }
        } else {
            fprintf(stderr, "bench_fmu: unknown argument '%s'\n", argv[i]);
            s_usage(stderr);
            return 2;
        }
    }
    fmu3 f;
    if (fmu3_open(&f, LUGRE_CMAKE, LUGRE_FMU3_PATH) != 0)
        return 1;
    long steps = lround(c.t_end / c.dt);
    const char *names[4] = {"core", "fmu_dostep", "fmu_loop", "fmu_varstep"};
    double cpu[4][MAX_REPEAT], y[4][5];
    long retried[4] = {0};
    for (int r = 0; r < c.repeat; r++) {
        cpu[0][r] = s_core(&c, steps, y[0]);
        for (int k = 0; k < 3; k++)
            cpu[1 + k][r] = s_fmu(&f, &c, steps, k, y[1 + k], &retried[1 + k]);
        fprintf(stderr, "# repetition %d/%d done\n", r + 1, c.repeat);
    }
    /* the same steps, the same numbers: the FMU adds calls, not arithmetic */
    int same = memcmp(y[0], y[1], sizeof y[0]) == 0 && memcmp(y[0], y[2], sizeof y[0]) == 0;
    double ns[4];
    for (int k = 0; k < 4; k++) {
        ns[k] = 1e9 * s_median(cpu[k], c.repeat) / (double)steps;
        printf("{\"contestant\":\"%s\",\"steps\":%ld,\"dt\":%g,\"ns_per_step\":%.1f,"
               "\"steps_retried_at_the_size_before\":%ld}\n",
               names[k], steps, c.dt, ns[k], retried[k]);
    }
    printf("{\"summary\":\"fmu\",\"t_end\":%g,\"repeat\":%d,\"fmu_dostep_over_core\":%.4f,"
           "\"fmu_loop_over_core\":%.4f,\"fmu_varstep_over_core\":%.4f,\"same_final_state\":%s}"
           "\n",
           c.t_end, c.repeat, ns[1] / ns[0], ns[2] / ns[0], ns[3] / ns[0], same ? "true" : "false");
    fmu3_close(&f);
    return same ? 0 : 1;
}
