/* paper.h: `lugre paper`: the paper's studies rerun through the service, in parts:
 *
 *   paper_run.c      the studies' table; one study as a lockstep session: trace CSV, metrics,
 *                    a few facts read off the samples, the eigenvalues at the final state
 *   paper_claims.c   each claim of the paper, the criterion it is judged by, and the verdict
 *                    computed from the measured numbers (docs/paper-claims.md in code)
 *   paper_figures.c  the figures of each study, drawn by gnuplot (plot.c)
 *   paper_report.c   DIR/report.md
 *   cmd_paper.c      options and progress
 */
#ifndef LUGRI_PAPER_H
#define LUGRI_PAPER_H

#include <stddef.h>
#include <stdio.h>

#include "cli.h"
#include "lugre/sim.h"

typedef struct paper_study {
    const char *preset; /* the preset of lugre/sim (docs/model.md) */
    const char *name;   /* file stem in DIR */
    const char *paper;  /* where it is in the paper */
    double until;       /* simulated time of the full run [s] */
    double quick_until; /* with --quick */
    double view_to;     /* the four-panel figure shows [0, view_to] (the whole run if shorter) */
    int phase;          /* 1: also the l-v phase portrait (the sigma2 and vp studies) */
} paper_study;

const paper_study *paper_studies(size_t *n);

typedef struct paper_result {
    const paper_study *st;
    int ok; /* 0: the run failed, err says why */
    char err[800];
    char csv[512]; /* the trace file */
    double until;  /* simulated time asked for */
    double dt;
    uint64_t steps, rows;
    double wall_s;
    lugre_params p; /* as the session ran them */
    lugre_inputs in;
    lugre_state final;
    lugre_metrics m; /* the session's metrics at the end */
    /* read off the trace */
    double v_stick;          /* the stick threshold of the metrics */
    double last_stick_start; /* NaN when the run never came back to stick after a slip */
    /* Linearize at the final state */
    int have_eig;
    size_t n_eig;
    lugre_complex eig[LUGRE_NSTATE];
    double critical_damping; /* 2 sqrt(k m) */
} paper_result;

/* Runs one study on the server of cli to `until`, writing DIR/<name>.csv (header
 * t,x,v,z,l,F,vp,u, a row at t = 0, then one per step, at %.17g). Fills r (r->ok). */
void paper_run(lugri_cli *cli, const paper_study *st, double until, const char *dir,
               paper_result *r);

/* ---- claims (paper_claims.c) ------------------------------------------------------------- */

typedef enum paper_verdict {
    PAPER_HOLDS = 0,
    PAPER_FAILS = 1,       /* the model does not give what the paper says */
    PAPER_UNDETERMINED = 2 /* the runs do not decide (a run failed, too few cycles) */
} paper_verdict;

typedef struct paper_claim {
    const char *claim;     /* the paper's words */
    const char *where;     /* figure or section */
    const char *criterion; /* what is checked, with its tolerance */
    char measured[600];    /* what the model gives */
    paper_verdict verdict;
} paper_claim;

#define PAPER_MAX_CLAIMS 16

/* Judges every claim from the results (any order, missing ones undetermined). */
size_t paper_claims(const paper_result *res, size_t n, paper_claim *out);
const char *paper_verdict_name(paper_verdict v);

/* ---- figures (paper_figures.c) ----------------------------------------------------------- */

typedef struct paper_figure {
    char file[160]; /* relative to DIR */
    char caption[200];
    const char *study; /* name of the study it belongs to, NULL for a comparison */
    int ok;
    char err[256];
} paper_figure;

#define PAPER_MAX_FIGURES 24

/* Draws the figures of the successful results into dir as .png or .svg (fmt). */
size_t paper_figures(const paper_result *res, size_t n, const char *dir, const char *fmt,
                     paper_figure *out, int progress);

/* ---- report (paper_report.c) ------------------------------------------------------------- */

typedef struct paper_report_info {
    const char *server; /* NULL: the embedded server */
    int quick;
    double wall_s;
} paper_report_info;

/* Writes the report to f. */
void paper_report(FILE *f, const paper_report_info *ri, const paper_result *res, size_t n,
                  const paper_claim *claims, size_t n_claims, const paper_figure *figs,
                  size_t n_figs);

#endif
