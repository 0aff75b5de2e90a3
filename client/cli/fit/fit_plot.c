/* fit_plot.c: `lugre fit --plot FILE.png`: per fitted column, the measurement and the fitted
 * model over time, and beneath it the residual (measured - fitted), drawn by gnuplot from a
 * temporary data file through plot.c's runner (the image is written to a temporary name and
 * renamed when gnuplot succeeded, as lugre plot does). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fit_cli.h"
#include "plot.h"

/* What the script draws. */
typedef struct s_fig {
    const char *fmt;
    const lugri_trace *tr;
    const lugri_fit_result *res;
    char data[256];
    int ncols;
} s_fig;

/* The data file: t, then per measured column the measurement and the fitted model. */
static int s_data(s_fig *fig, double *fit[LUGRI_FIT_NCOL], char *err, size_t errlen)
{
    const lugri_trace *tr = fig->tr;
    FILE *f = plot_temp_file(fig->data, sizeof fig->data, "fit", err, errlen);
    if (!f)
        return -1;
    for (size_t i = 0; i < tr->n; i++) {
        fprintf(f, "%.17g", tr->t[i]);
        for (int c = 0; c < LUGRI_FIT_NCOL; c++)
            if (tr->col[c])
                fprintf(f, " %.17g %.17g", tr->col[c][i], fit[c][i]);
        fputc('\n', f);
    }
    if (fclose(f) != 0) {
        unlink(fig->data);
        snprintf(err, errlen, "temporary file %s: write failed", fig->data);
        return -1;
    }
    return 0;
}

/* The fitted model's columns along the trace, into the data file. */
static int s_fitted(s_fig *fig, const lugri_fit_spec *spec, char *err, size_t errlen)
{
    const lugri_trace *tr = fig->tr;
    lugre_model m = spec->model;
    m.p = fig->res->params;
    double *fit[LUGRI_FIT_NCOL] = {0};
    int rc = 0;
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        if (tr->col[c]) {
            fit[c] = malloc(tr->n * sizeof(double));
            fig->ncols++;
            if (!fit[c])
                rc = -1;
        }
    if (rc != 0)
        snprintf(err, errlen, "out of memory");
    if (rc == 0 && lugri_fit_simulate(tr, &m, fit, err, errlen) != LUGRE_OK)
        rc = -1;
    if (rc == 0)
        rc = s_data(fig, fit, err, errlen);
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        free(fit[c]);
    return rc;
}

static void s_script(FILE *g, const char *tmp, void *arg)
{
    const s_fig *fig = arg;
    plot_terminal(g, fig->fmt, 1000, 120 + 300 * fig->ncols);
    fputs("set output ", g);
    plot_quote(g, tmp);
    fprintf(g, "\nset multiplot layout %d,1 title 'lugre fit: cost %.4g'\n", 2 * fig->ncols,
            fig->res->cost);
    fputs("set grid\nset key top left\n", g);
    int k = 0;
    for (int c = 0; c < LUGRI_FIT_NCOL; c++) {
        if (!fig->tr->col[c])
            continue;
        int meas = 2 + 2 * k, fitc = 3 + 2 * k;
        const char *n = lugri_fit_col_names[c];
        fprintf(g, "set ylabel '%s'\nplot ", n);
        plot_quote(g, fig->data);
        fprintf(g,
                " using 1:%d with points pt 7 ps 0.3 lc rgb '#888888' title 'measured %s', '' "
                "using 1:%d with lines lw 1.5 lc rgb '#1f77b4' title 'fitted'\n",
                meas, n, fitc);
        fprintf(g, "set ylabel 'residual %s'\nplot ", n);
        plot_quote(g, fig->data);
        fprintf(g,
                " using 1:($%d-$%d) with lines lc rgb '#d62728' title 'measured - fitted (rms "
                "%.3g)'\n",
                meas, fitc, fig->res->rms[c]);
        k++;
    }
    fputs("unset multiplot\nset output\n", g);
}

int fit_cli_plot(const char *out, const lugri_trace *tr, const lugri_fit_spec *spec,
                 const lugri_fit_result *res, char *err, size_t errlen)
{
    char gnuplot[1024];
    if (plot_find_gnuplot(gnuplot, sizeof gnuplot, err, errlen) != 0)
        return -1;
    s_fig fig = {.fmt = plot_format(out), .tr = tr, .res = res};
    if (!fig.fmt) {
        snprintf(err, errlen, "the file name must end in .png or .svg");
        return -1;
    }
    if (s_fitted(&fig, spec, err, errlen) != 0)
        return -1;
    int rc = plot_gnuplot(out, s_script, &fig, err, errlen);
    unlink(fig.data);
    return rc;
}
