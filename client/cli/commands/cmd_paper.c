/* cmd_paper.c: `lugre paper --out DIR`: the paper's studies through the service (the embedded
 * server, or --server), then their figures and DIR/report.md, with progress on stderr. */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "clock.h"
#include "paper.h"
#include "plot.h"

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
    return mkdir(buf, 0755) != 0 && errno != EEXIST ? -1 : 0;
}

/* What an interrupted run kept: the whole traces of the studies done, what else, no report. */
static int s_interrupted(const char *dir, const paper_result *res, size_t ran, size_t n,
                         const char *also)
{
    size_t whole = 0;
    for (size_t i = 0; i < ran; i++)
        whole += res[i].ok != 0;
    fprintf(stderr,
            "lugre paper: interrupted: kept the traces of %zu of %zu studies in %s (each whole), "
            "%s; no report.md\n",
            whole, n, dir, also);
    return cli_interrupt_exit();
}

/* One run of `lugre paper`: what the options asked for. */
typedef struct s_job {
    lugri_cli *cli;
    const char *dir, *fmt;
    int quick, no_figures, quiet;
    double t0; /* when it started, for the report's wall time */
} s_job;

/* The studies one after another, with progress; how many ran (one that Ctrl-C cut short
 * counted), *failed set when one failed. */
static size_t s_studies(const s_job *j, const paper_study *st, size_t n, paper_result *res,
                        int *failed)
{
    size_t ran = 0;
    for (size_t i = 0; i < n && i < 16 && !cli_interrupted(); i++, ran++) {
        double until = j->quick ? st[i].quick_until : st[i].until;
        if (!j->quiet)
            fprintf(stderr, "lugre paper: [%zu/%zu] %s for %g s ...\n", i + 1, n, st[i].preset,
                    until);
        paper_run(j->cli, &st[i], until, j->dir, &res[i]);
        const paper_result *r = &res[i];
        if (!r->ok && cli_interrupted()) {
            ran++;
            break; /* said by the caller */
        }
        if (!r->ok) {
            *failed = 1;
            fprintf(stderr, "lugre paper: %s failed: %s\n", st[i].preset, r->err);
        } else if (!j->quiet) {
            fprintf(stderr,
                    "lugre paper: [%zu/%zu] %s: %llu steps in %.2f s, %llu cycles, period "
                    "%.4g s, peak v %.4g m/s -> %s\n",
                    i + 1, n, st[i].preset, (unsigned long long)r->steps, r->wall_s,
                    (unsigned long long)r->m.cycles, r->m.period, r->m.peak_velocity, r->csv);
        }
    }
    return ran;
}

/* DIR/report.md, then the verdicts on stderr (unless --quiet); CLI_EXIT_OK or CLI_EXIT_FAIL. */
static int s_report(const s_job *j, const paper_result *res, size_t n, const paper_claim *claims,
                    size_t n_claims, const paper_figure *figs, size_t n_figs)
{
    char path[600];
    snprintf(path, sizeof path, "%s/report.md", j->dir);
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "lugre paper: %s: %s\n", path, strerror(errno));
        return CLI_EXIT_FAIL;
    }
    paper_report_info ri = {j->cli->server, j->quick, lugri_mono_s() - j->t0};
    paper_report(f, &ri, res, n, claims, n_claims, figs, n_figs);
    if (fclose(f) != 0) {
        fprintf(stderr, "lugre paper: %s: write failed\n", path);
        return CLI_EXIT_FAIL;
    }
    if (!j->quiet) {
        for (size_t k = 0; k < n_claims; k++)
            fprintf(stderr, "lugre paper: %-13s  %s: %s\n", paper_verdict_name(claims[k].verdict),
                    claims[k].where, claims[k].claim);
        fprintf(stderr, "lugre paper: wrote %s (%zu claims, %zu figures) in %.1f s\n", path,
                n_claims, n_figs, lugri_mono_s() - j->t0);
    }
    return CLI_EXIT_OK;
}

/* The studies, their claims and figures, the report; the exit status. */
static int s_paper(s_job *j)
{
    j->t0 = lugri_mono_s();
    size_t n;
    const paper_study *st = paper_studies(&n);
    paper_result res[16];
    int failed = 0;
    cli_interrupt_on(); /* Ctrl-C: no trace, figure or report cut short */
    size_t ran = s_studies(j, st, n, res, &failed);
    if (cli_interrupted())
        return s_interrupted(j->dir, res, ran, n, "no figures");
    paper_claim claims[PAPER_MAX_CLAIMS];
    size_t n_claims = paper_claims(res, n, claims);
    paper_figure figs[PAPER_MAX_FIGURES];
    size_t n_figs = j->no_figures ? 0 : paper_figures(res, n, j->dir, j->fmt, figs, !j->quiet);
    if (cli_interrupted())
        return s_interrupted(j->dir, res, ran, n, "the figures drawn before it");
    for (size_t k = 0; k < n_figs; k++)
        if (!figs[k].ok)
            failed = 1;
    int rc = s_report(j, res, n, claims, n_claims, figs, n_figs);
    return rc != CLI_EXIT_OK ? rc : failed ? CLI_EXIT_FAIL : CLI_EXIT_OK;
}

int cmd_paper(lugri_cli *cli, int argc, char **argv)
{
    static const char *const formats[] = {"png", "svg", NULL};
    const char *dir = "out/paper";
    int format = 0;
    int quick = 0, no_figures = 0, quiet = 0;
    opt_row opts[] = {{ROW_STR("out", &dir, "DIR", "where the traces, figures and report.md go"),
                       ROW_DEF("out/paper"), ROW_FLAGS(OPT_SHOW_DEF)},
                      {ROW_FLAG("quick", &quick,
                                "shortened runs (30 to 70 s instead of 200 to 400 s), for tests")},
                      {ROW_ENUM("format", &format, formats, "FMT", "figures as png or svg"),
                       ROW_DEF("png"), ROW_FLAGS(OPT_SHOW_DEF)},
                      {ROW_FLAG("no-figures", &no_figures, "traces and report only (no gnuplot)")},
                      {ROW_FLAG("quiet", &quiet, "no progress on stderr")},
                      OPT_ROW_END};
    opt_spec spec = CLI_SPEC(
        "lugre paper", "",
        "Reruns the paper's studies through the service: Figure 4; sigma2 = 0.2, 0.5, 2 sqrt 2; "
        "vp = 0.2 and 2.3 sqrt 2; k = 0.5 and 8 (presets paper-fig4, paper-sigma2-0.2, "
        "paper-sigma2-0.5, paper-sigma2-crit, paper-vp-0.2, paper-vp-fast, paper-k-0.5, "
        "paper-k-8). Writes DIR/<study>.csv, the figures drawn by gnuplot (four panels per "
        "study, the l-v phase portrait of the sigma2 and vp studies, the velocity comparisons "
        "of Figures 7 and 8) and DIR/report.md, which sets each claim of the paper beside what "
        "the model gives, with a verdict computed from the numbers. Exit status 1 when a run or "
        "a figure failed (the report says which)."
        " Without --server (or LUGRE_SERVER) it runs on an embedded in-process server.",
        0, 0);
    char *pos[CLI_MAXPOS];
    int npos;
    char err[512];
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    if (rc < 0 && strlen(dir) > 400)
        rc = opt_usage(&spec, "--out: path too long");
    if (rc >= 0)
        return rc;
    char gp[1024];
    if (!no_figures && plot_find_gnuplot(gp, sizeof gp, err, sizeof err) != 0) {
        fprintf(stderr, "lugre paper: %s (or give --no-figures)\n", err);
        return CLI_EXIT_FAIL;
    }
    if (s_mkdir_p(dir) != 0) {
        fprintf(stderr, "lugre paper: cannot create %s: %s\n", dir, strerror(errno));
        return CLI_EXIT_FAIL;
    }
    if ((rc = cli_connect(cli, "paper")) != CLI_EXIT_OK)
        return rc;
    s_job j = {cli, dir, formats[format], quick, no_figures, quiet, 0};
    return s_paper(&j);
}
