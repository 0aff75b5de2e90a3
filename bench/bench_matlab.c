/* bench_matlab.c: the Octave client's Step round trip against the C client's, in one run, on
 * one lugred started here (free loopback ports).
 *
 * Each round times --steps Step requests (count 1, the inputs in the request, a fresh
 * paper-fig4 session, after 200 untimed ones) through liblugre-client from C, then runs
 * octave-cli on bench_matlab_step.m, which times the same through lugre.Client and through the
 * MEX alone (lugre_mex('step', ...), without the classdef). Rounds alternate which side goes
 * first. Octave's start-up is not timed; every figure is one round trip as the caller sees
 * it (C: CLOCK_MONOTONIC around lugre_client_step; Octave: tic/toc around the call, 1 us
 * resolution). Prints one JSON object: the medians over the rounds of each side's median,
 * p99 and mean, and the ratios against the C client's. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_proc.h"
#include "lugre/client.h"

#ifndef LUGRED_PATH
#error "LUGRED_PATH must name the built lugred binary"
#endif
#ifndef LUGRE_MATLAB_DIR
#error "LUGRE_MATLAB_DIR must name the build tree's +lugre and lugre_mex folder"
#endif
#ifndef BENCH_SOURCE_DIR
#error "BENCH_SOURCE_DIR must name bench/ (bench_matlab_step.m)"
#endif

#define S_ROUNDS_MAX 50
#define S_WARMUP     200

/* median, p99, mean [s] of one round: C, Octave through lugre.Client, Octave MEX alone */
typedef struct s_round {
    double c[3], oct[3], mex[3];
} s_round;

static void s_c_round(const char *ep, int steps, double out[3])
{
    lugre_client *c = NULL;
    if (lugre_client_new(&c, ep, NULL) != LUGRE_OK)
        die("lugre_client_new");
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.preset = "paper-fig4";
    lugre_session_info info;
    if (lugre_client_create(c, &co, &info) != LUGRE_OK)
        die(lugre_client_last_error(c)->message);
    lugre_inputs in = {.vp = 2, .u = 0};
    lugre_step_result r = {0};
    uint64_t step = 0;
    for (int i = 0; i < S_WARMUP; i++) {
        if (lugre_client_step(c, info.id, step, 1, &in, &r) != LUGRE_OK)
            die(lugre_client_last_error(c)->message);
        step = r.step_index;
    }
    double *dt = malloc((size_t)steps * sizeof *dt);
    if (!dt)
        die("out of memory");
    double t_all = now_s();
    for (int i = 0; i < steps; i++) {
        double t0 = now_s();
        if (lugre_client_step(c, info.id, step, 1, &in, &r) != LUGRE_OK)
            die(lugre_client_last_error(c)->message);
        dt[i] = now_s() - t0;
        step = r.step_index;
    }
    out[2] = (now_s() - t_all) / steps;
    qsort(dt, (size_t)steps, sizeof *dt, cmp_dbl);
    out[0] = quantile(dt, (size_t)steps, 0.5);
    out[1] = quantile(dt, (size_t)steps, 0.99);
    free(dt);
    lugre_client_destroy_session(c, info.id);
    lugre_client_destroy(&c);
}

static void s_octave_round(const char *octave, const char *ep, int steps, s_round *r)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd,
             "'%s' --no-gui --no-history --no-window-system --quiet --eval "
             "\"addpath('%s'); addpath('%s'); bench_matlab_step('%s', %d);\"",
             octave, LUGRE_MATLAB_DIR, BENCH_SOURCE_DIR, ep, steps);
    FILE *p = popen(cmd, "r");
    if (!p)
        die("popen octave-cli");
    char line[512];
    int got = 0;
    while (fgets(line, sizeof line, p)) {
        if (sscanf(line, "OCTAVE %lf %lf %lf %lf %lf %lf", &r->oct[0], &r->oct[1], &r->oct[2],
                   &r->mex[0], &r->mex[1], &r->mex[2]) == 6)
            got = 1;
    }
    if (pclose(p) != 0 || !got)
        die("octave-cli did not run bench_matlab_step.m (is the client built? octave-cli on "
            "PATH or --octave?)");
}

static double s_median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_dbl);
    return quantile(v, (size_t)n, 0.5);
}

static void s_usage(FILE *f)
{
    fprintf(f, "usage: bench_matlab [--steps N] [--rounds R] [--octave PATH] [--lugred PATH]\n"
               "\n"
               "The Octave client's Step round trip (lugre.Client, and the MEX alone) against\n"
               "the C client's, in one run on one lugred started here; one JSON object.\n"
               "  --steps N     timed round trips per side and round (default 2000)\n"
               "  --rounds R    rounds, alternating which side goes first (default 3, max 50)\n"
               "  --octave P    octave-cli to run (default: octave-cli on PATH)\n"
               "  --lugred P    the daemon (default: the build tree's)\n");
}

int main(int argc, char **argv)
{
    int steps = 2000, rounds = 3;
    const char *octave = "octave-cli", *lugred = LUGRED_PATH;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            s_usage(stdout);
            return 0;
        } else if (!strcmp(a, "--steps") && v) {
            steps = atoi(v), i++;
        } else if (!strcmp(a, "--rounds") && v) {
            rounds = atoi(v), i++;
        } else if (!strcmp(a, "--octave") && v) {
            octave = v, i++;
        } else if (!strcmp(a, "--lugred") && v) {
            lugred = v, i++;
        } else {
            fprintf(stderr, "bench_matlab: unknown or incomplete argument '%s'\n", a);
            s_usage(stderr);
            return 2;
        }
    }
    if (steps < 10 || steps > 10000000 || rounds < 1 || rounds > S_ROUNDS_MAX) {
        fprintf(stderr, "bench_matlab: --steps in [10, 1e7], --rounds in [1, %d]\n", S_ROUNDS_MAX);
        return 2;
    }
    daemon_proc d;
    start_lugred(&d, lugred, NULL);
    s_round r[S_ROUNDS_MAX];
    for (int k = 0; k < rounds; k++) {
        fprintf(stderr, "bench_matlab: round %d of %d (%d steps each side)\n", k + 1, rounds,
                steps);
        if (k % 2 == 0) {
            s_c_round(d.rpc, steps, r[k].c);
            s_octave_round(octave, d.rpc, steps, &r[k]);
        } else {
            s_octave_round(octave, d.rpc, steps, &r[k]);
            s_c_round(d.rpc, steps, r[k].c);
        }
    }
    stop_lugred(&d, 0);
    double m[3][3]; /* [c, octave, mex][median, p99, mean] */
    for (int q = 0; q < 3; q++) {
        double a[S_ROUNDS_MAX], b[S_ROUNDS_MAX], c[S_ROUNDS_MAX];
        for (int k = 0; k < rounds; k++)
            a[k] = r[k].c[q], b[k] = r[k].oct[q], c[k] = r[k].mex[q];
        m[0][q] = s_median(a, rounds);
        m[1][q] = s_median(b, rounds);
        m[2][q] = s_median(c, rounds);
    }
    printf("{\"bench\":\"matlab_step\",\"steps\":%d,\"rounds\":%d,"
           "\"c_us\":{\"median\":%.2f,\"p99\":%.2f,\"mean\":%.2f},"
           "\"octave_client_us\":{\"median\":%.2f,\"p99\":%.2f,\"mean\":%.2f},"
           "\"octave_mex_us\":{\"median\":%.2f,\"p99\":%.2f,\"mean\":%.2f},"
           "\"ratio_octave_client_over_c\":{\"median\":%.2f,\"mean\":%.2f},"
           "\"ratio_octave_mex_over_c\":{\"median\":%.2f,\"mean\":%.2f}}\n",
           steps, rounds, m[0][0] * 1e6, m[0][1] * 1e6, m[0][2] * 1e6, m[1][0] * 1e6, m[1][1] * 1e6,
           m[1][2] * 1e6, m[2][0] * 1e6, m[2][1] * 1e6, m[2][2] * 1e6, m[1][0] / m[0][0],
           m[1][2] / m[0][2], m[2][0] / m[0][0], m[2][2] / m[0][2]);
    return lugred_failed() ? 1 : 0;
}
