/* trace_ref.c: the C client's side of test_matlab_trace.m. Makes the same requests as that
 * script, in the same order, and writes what came back as raw doubles (native byte order) to
 * OUT: after every Step its t, x, v, z, l, F; then the session's trace and the fork's, each as
 * its sample count followed by seq, t, x, v, z, l, F, vp, u per sample. The script compares
 * its own numbers with these bit for bit.
 *
 * usage: matlab_trace_ref ENDPOINT OUT */
#include <stdio.h>
#include <stdlib.h>

#include "lugre/client.h"

#define S_CAP 100000

static lugre_client *s_c;
static FILE *s_out;

static void s_check(int rc, const char *what)
{
    if (rc == LUGRE_OK)
        return;
    fprintf(stderr, "matlab_trace_ref: %s: %s\n", what, lugre_client_last_error(s_c)->message);
    exit(1);
}

static void s_put(double v)
{
    if (fwrite(&v, sizeof v, 1, s_out) != 1) {
        perror("matlab_trace_ref: write");
        exit(1);
    }
}

static uint64_t s_step(uint32_t sid, uint64_t expected, uint32_t count, const lugre_inputs *in)
{
    lugre_step_result r = {0};
    s_check(lugre_client_step(s_c, sid, expected, count, in, &r), "step");
    const double v[] = {r.t, r.state.x, r.state.v, r.state.z, r.state.l, r.outputs.F};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++)
        s_put(v[i]);
    return r.step_index;
}

static void s_trace(uint32_t sid, lugre_sample *buf)
{
    lugre_trace tr = {.samples = buf, .cap = S_CAP};
    s_check(lugre_client_read_trace(s_c, sid, 0, 0, &tr), "read_trace");
    s_put((double)tr.n);
    for (size_t i = 0; i < tr.n; i++) {
        const lugre_sample *s = &buf[i];
        const double v[] = {(double)s->seq, s->t, s->x, s->v, s->z, s->l, s->F, s->vp, s->u};
        for (size_t k = 0; k < sizeof v / sizeof v[0]; k++)
            s_put(v[k]);
    }
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: matlab_trace_ref ENDPOINT OUT\n");
        return 2;
    }
    s_check(lugre_client_new(&s_c, argv[1], NULL), "connect");
    s_out = fopen(argv[2], "wb");
    if (!s_out) {
        perror(argv[2]);
        return 1;
    }
    /* 1. a session with two overrides, dt 0.01, a ring of 1000 samples */
    const char *set[] = {"sigma2=0.3", "Fs=5.5"};
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.preset = "paper-fig4";
    co.set = set;
    co.n_set = 2;
    co.solver.dt = 0.01;
    co.ring_capacity = 1000;
    lugre_session_info info;
    s_check(lugre_client_create(s_c, &co, &info), "create");
    uint32_t sid = info.id;
    /* 2. 100 steps of one, with inputs each */
    uint64_t step = 0;
    for (int i = 0; i < 100; i++) {
        lugre_inputs in = {.vp = 0.5 + 0.125 * (i % 8), .u = 0.25 * (i % 3) - 0.25};
        step = s_step(sid, step, 1, &in);
    }
    /* 3. a parameter patch, 4. 200 steps in one request */
    const char *patch[] = {"sigma1=90"};
    s_check(lugre_client_configure(s_c, sid, patch, 1, NULL, NULL), "configure");
    step = s_step(sid, step, 200, NULL);
    /* 5. inputs apart from a step, 6. 150 steps */
    lugre_inputs in2 = {.vp = 2.0, .u = 0.5};
    s_check(lugre_client_set_inputs(s_c, sid, &in2, NULL), "set_inputs");
    step = s_step(sid, step, 150, NULL);
    /* 7. a fork, stepped 100 with inputs */
    lugre_session_info fi;
    s_check(lugre_client_fork(s_c, sid, "ref-fork", &fi), "fork");
    lugre_inputs in3 = {.vp = 1.0, .u = 0.0};
    s_step(fi.id, step, 100, &in3);
    /* 8. both traces */
    lugre_sample *buf = malloc(S_CAP * sizeof *buf);
    if (!buf)
        return 1;
    s_trace(sid, buf);
    s_trace(fi.id, buf);
    free(buf);
    s_check(lugre_client_destroy_session(s_c, fi.id), "destroy");
    s_check(lugre_client_destroy_session(s_c, sid), "destroy");
    lugre_client_destroy(&s_c);
    if (fclose(s_out) != 0) {
        perror(argv[2]);
        return 1;
    }
    return 0;
}
