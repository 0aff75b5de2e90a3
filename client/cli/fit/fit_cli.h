/* fit_cli.h: what `lugre fit` prints: the table, the JSON object and the plot of measured
 * against fitted (fit_out.c, fit_plot.c). */
#ifndef LUGRI_FIT_CLI_H
#define LUGRI_FIT_CLI_H

#include <stdio.h>

#include "cli.h"
#include "fit.h"

typedef struct fit_cli_out {
    int has_stribeck, has_fit;
    lugri_stribeck_result st;
    lugri_fit_result res;
    const lugri_fit_spec *spec;
} fit_cli_out;

void fit_cli_table(FILE *f, const fit_cli_out *o);
void fit_cli_json(FILE *f, const fit_cli_out *o);
/* Measured against fitted per column, residuals beneath; 0, or -1 with err. */
int fit_cli_plot(const char *out, const lugri_trace *tr, const lugri_fit_spec *spec,
                 const lugri_fit_result *res, char *err, size_t errlen);

/* The dynamic fit of tr and spec (checked already) as a job of cli's daemon (connected):
 * progress lines on stderr unless quiet, Ctrl-C cancels the job; the result into *res.
 * CLI_EXIT_OK with *res set (converged or not), else the exit code after the message. The
 * start is preset with set and the model's static parameters (after a --stribeck fit).
 * (fit_remote.c) */
int fit_cli_remote(lugri_cli *cli, const lugri_trace *tr, const lugri_fit_spec *spec,
                   const char *preset, const opt_list *set, int quiet, lugri_fit_result *res);

#endif
