/* fit_cli.h: what `lugre fit` prints: the table, the JSON object and the plot of measured
 * against fitted (fit_out.c, fit_plot.c). */
#ifndef LUGRI_FIT_CLI_H
#define LUGRI_FIT_CLI_H

#include <stdio.h>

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

#endif
