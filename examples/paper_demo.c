/* paper_demo.c: the core's own demo. Runs the paper's scenario (Figure 4) and its parameter
 * studies straight on the numerical core, writes the Figure 4 trace as CSV and prints each
 * claim of the paper beside what its equations give. The networked path (lugred + lugre
 * simulate) gives the same numbers; this program needs no daemon. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "lugre/sim.h"

typedef struct {
    const char *preset;
    double until;
    const char *claim;
} s_study;

static const s_study s_studies[] = {
    {"paper-fig4", 200, "Figure 4: periodic, period 4.75 s"},
    {"paper-sigma2-0.2", 200, "sigma2 = 0.2: a limit cycle"},
    {"paper-sigma2-0.5", 200, "sigma2 = 0.5: no limit cycle, under-damped with overshoot"},
    {"paper-sigma2-crit", 200, "sigma2 = 2 sqrt 2: critical damping, no overshoot"},
    {"paper-vp-0.2", 400, "vp = 0.2: at rest 14.3 s, then moving 1 s"},
    {"paper-vp-fast", 200, "vp = 2.3 sqrt 2: moves faster"},
    {"paper-k-0.5", 400, "k = 0.5 vs 8: velocity changes by about 1; l changes a lot"},
    {"paper-k-8", 200, "(k = 8, see k = 0.5)"},
    {"canudas1995", 400, "the classic 1995 parameter set (not in the paper)"},
};

static void s_usage(FILE *f)
{
    fprintf(f, "usage: lugre-paper-demo [--out DIR] [--dt DT] [--method bdf|dopri5|dirk|rk4]\n"
               "  Runs the paper's studies on the core, writes DIR/fig4.csv (t,x,v,z,l,F,vp,u)\n"
               "  and DIR/claims.md, and prints the claims table. DIR defaults to out/.\n");
}

static int s_mkdir_p(const char *dir)
{
    char buf[512];
    snprintf(buf, sizeof buf, "%s", dir);
    for (char *p = buf + 1; *p; p++)
        if (*p == '/') {
            *p = '\0';
            if (mkdir(buf, 0755) != 0 && errno != EEXIST)
                return -1;
            *p = '/';
        }
    return (mkdir(buf, 0755) != 0 && errno != EEXIST) ? -1 : 0;
}

static void s_num(char *buf, size_t n, double v)
{
    if (isnan(v))
        snprintf(buf, n, "-");
    else
        snprintf(buf, n, "%.3f", v);
}

/* Runs one preset; when csv is not NULL writes every sample to it. */
static int s_run(const s_study *st, const lugre_solver_opts *o, FILE *csv, lugre_metrics *m)
{
    lugre_model model;
    char err[256];
    if (lugre_model_preset(&model, st->preset, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "lugre-paper-demo: %s\n", err);
        return -1;
    }
    lugre_sim *sim = NULL;
    if (lugre_sim_new(&sim, &model, o, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "lugre-paper-demo: %s: %s\n", st->preset, err);
        return -1;
    }
    if (csv) {
        lugre_outputs y;
        lugre_sim_outputs(sim, &y);
        fprintf(csv, "t,x,v,z,l,F,vp,u\n%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", 0.0, model.x0.x,
                model.x0.v, model.x0.z, model.x0.l, y.F, model.in.vp, model.in.u);
    }
    long n = lround(st->until / o->dt);
    lugre_step_out out;
    for (long i = 0; i < n; i++) {
        if (lugre_sim_step(sim, &out, err, sizeof err) != LUGRE_OK) {
            fprintf(stderr, "lugre-paper-demo: %s: step %ld: %s\n", st->preset, i, err);
            lugre_sim_destroy(&sim);
            return -1;
        }
        if (csv) {
            const lugre_inputs *in = lugre_sim_inputs(sim);
            fprintf(csv, "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", out.t, out.s.x, out.s.v,
                    out.s.z, out.s.l, out.y.F, in->vp, in->u);
        }
    }
    lugre_sim_metrics(sim, m);
    lugre_sim_destroy(&sim);
    return 0;
}

int main(int argc, char **argv)
{
    const char *dir = "out";
    lugre_solver_opts o;
    lugre_solver_opts_default(&o);
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            s_usage(stdout);
            return 0;
        } else if (!strcmp(argv[i], "--out") && i + 1 < argc) {
            dir = argv[++i];
        } else if (!strcmp(argv[i], "--dt") && i + 1 < argc) {
            o.dt = strtod(argv[++i], NULL);
        } else if (!strcmp(argv[i], "--method") && i + 1 < argc) {
            if (lugre_method_from_name(argv[++i], &o.method) != LUGRE_OK) {
                fprintf(stderr, "lugre-paper-demo: unknown method '%s'\n", argv[i]);
                return 2;
            }
        } else {
            fprintf(stderr, "lugre-paper-demo: unknown argument '%s'\n", argv[i]);
            s_usage(stderr);
            return 2;
        }
    }
    char err[256];
    if (lugre_solver_opts_validate(&o, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "lugre-paper-demo: %s\n", err);
        return 2;
    }
    if (s_mkdir_p(dir) != 0) {
        fprintf(stderr, "lugre-paper-demo: cannot create %s: %s\n", dir, strerror(errno));
        return 1;
    }
    char path[600];
    snprintf(path, sizeof path, "%s/fig4.csv", dir);
    FILE *csv = fopen(path, "w");
    snprintf(path, sizeof path, "%s/claims.md", dir);
    FILE *md = fopen(path, "w");
    if (!csv || !md) {
        fprintf(stderr, "lugre-paper-demo: cannot write in %s: %s\n", dir, strerror(errno));
        return 1;
    }
    const char *head = "| preset | paper's claim | cycles | breakaways | period [s] | stick [s] | "
                       "slip [s] | peak v [m/s] | mean v [m/s] | max l [m] |\n"
                       "|---|---|---|---|---|---|---|---|---|---|\n";
    fputs(head, stdout);
    fputs(head, md);
    size_t n = sizeof s_studies / sizeof s_studies[0];
    for (size_t i = 0; i < n; i++) {
        lugre_metrics m;
        fprintf(stderr, "[%zu/%zu] %s for %g s\n", i + 1, n, s_studies[i].preset,
                s_studies[i].until);
        if (s_run(&s_studies[i], &o, i == 0 ? csv : NULL, &m) != 0)
            return 1;
        char per[32], sti[32], sli[32];
        s_num(per, sizeof per, m.period);
        s_num(sti, sizeof sti, m.stick_time);
        s_num(sli, sizeof sli, m.slip_time);
        char row[512];
        snprintf(row, sizeof row, "| %s | %s | %llu | %llu | %s | %s | %s | %.3f | %.3f | %.3f |\n",
                 s_studies[i].preset, s_studies[i].claim, (unsigned long long)m.cycles,
                 (unsigned long long)m.breakaways, per, sti, sli, m.peak_velocity, m.mean_velocity,
                 m.max_elongation);
        fputs(row, stdout);
        fputs(row, md);
    }
    fclose(csv);
    fclose(md);
    printf("\nwrote %s/fig4.csv (Figure 4 trace, dt = %g s) and %s/claims.md\n", dir, o.dt, dir);
    return 0;
}
