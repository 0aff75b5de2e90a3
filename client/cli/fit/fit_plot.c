/* fit_plot.c: `lugre fit --plot FILE.png`: per fitted column, the measurement and the fitted
 * model over time, and beneath it the residual (measured - fitted), drawn by gnuplot from a
 * temporary data file. The image is written to a temporary name and renamed when gnuplot
 * succeeded, as lugre plot does. */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "fit_cli.h"
#include "plot.h"

static int s_data(char *name, size_t len, const lugri_trace *tr, double *fit[LUGRI_FIT_NCOL],
                  char *err, size_t errlen)
{
    const char *tmpdir = getenv("TMPDIR");
    if (!tmpdir || !*tmpdir)
        tmpdir = "/tmp";
    if ((size_t)snprintf(name, len, "%s/lugre-fit-XXXXXX", tmpdir) >= len) {
        snprintf(err, errlen, "TMPDIR is too long");
        return -1;
    }
    int fd = mkstemp(name);
    FILE *f = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!f) {
        snprintf(err, errlen, "temporary file in %s: %s", tmpdir, strerror(errno));
        if (fd >= 0) {
            close(fd);
            unlink(name);
        }
        return -1;
    }
    for (size_t i = 0; i < tr->n; i++) {
        fprintf(f, "%.17g", tr->t[i]);
        for (int c = 0; c < LUGRI_FIT_NCOL; c++)
            if (tr->col[c])
                fprintf(f, " %.17g %.17g", tr->col[c][i], fit[c][i]);
        fputc('\n', f);
    }
    if (fclose(f) != 0) {
        unlink(name);
        snprintf(err, errlen, "temporary file %s: write failed", name);
        return -1;
    }
    return 0;
}

int fit_cli_plot(const char *out, const lugri_trace *tr, const lugri_fit_spec *spec,
                 const lugri_fit_result *res, char *err, size_t errlen)
{
    char gnuplot[512];
    if (plot_find_gnuplot(gnuplot, sizeof gnuplot, err, errlen) != 0)
        return -1;
    const char *fmt = plot_format(out);
    if (!fmt) {
        snprintf(err, errlen, "the file name must end in .png or .svg");
        return -1;
    }
    lugre_model m = spec->model;
    m.p = res->params;
    double *fit[LUGRI_FIT_NCOL] = {0};
    int ncols = 0, rc = 0;
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        if (tr->col[c]) {
            fit[c] = malloc(tr->n * sizeof(double));
            ncols++;
            if (!fit[c])
                rc = -1;
        }
    if (rc == 0 && lugri_fit_simulate(tr, &m, fit, err, errlen) != LUGRE_OK)
        rc = -1;
    char data[256] = "", tmp[600];
    if (rc == 0)
        rc = s_data(data, sizeof data, tr, fit, err, errlen);
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        free(fit[c]);
    if (rc != 0)
        return -1;
    snprintf(tmp, sizeof tmp, "%s.tmp-%ld", out, (long)getpid());
    char cmd[600];
    snprintf(cmd, sizeof cmd, "'%s' - >/dev/null", gnuplot);
    void (*old)(int) = signal(SIGPIPE, SIG_IGN);
    FILE *g = strchr(gnuplot, '\'') ? NULL : popen(cmd, "w");
    int st = -1;
    if (g) {
        int w = 1000, h = 120 + 300 * ncols;
        if (strcmp(fmt, "svg") == 0)
            fprintf(g, "set terminal svg size %d,%d background rgb 'white'\n", w, h);
        else
            fprintf(g,
                    "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
                    "  set terminal pngcairo size %d,%d font 'sans,10' background rgb 'white'\n"
                    "} else {\n  set terminal png size %d,%d\n}\n",
                    w, h, w, h);
        fprintf(g, "set output '%s'\nset multiplot layout %d,1 title 'lugre fit: cost %.4g'\n", tmp,
                2 * ncols, res->cost);
        fputs("set grid\nset key top left\n", g);
        int k = 0;
        for (int c = 0; c < LUGRI_FIT_NCOL; c++) {
            if (!tr->col[c])
                continue;
            int meas = 2 + 2 * k, fitc = 3 + 2 * k;
            const char *n = lugri_fit_col_names[c];
            fprintf(g,
                    "set ylabel '%s'\nplot '%s' using 1:%d with points pt 7 ps 0.3 lc rgb "
                    "'#888888' title 'measured %s', '' using 1:%d with lines lw 1.5 lc rgb "
                    "'#1f77b4' title 'fitted'\n",
                    n, data, meas, n, fitc);
            fprintf(g,
                    "set ylabel 'residual %s'\nplot '%s' using 1:($%d-$%d) with lines lc rgb "
                    "'#d62728' title 'measured - fitted (rms %.3g)'\n",
                    n, data, meas, fitc, res->rms[c]);
            k++;
        }
        fputs("unset multiplot\nset output\n", g);
        st = pclose(g);
    } else {
        snprintf(err, errlen, "cannot start %s", gnuplot);
    }
    signal(SIGPIPE, old);
    unlink(data);
    if (!g)
        return -1;
    if (st == -1 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) {
        unlink(tmp);
        snprintf(err, errlen, "gnuplot failed (its messages are above)");
        return -1;
    }
    if (rename(tmp, out) != 0) {
        snprintf(err, errlen, "%s: %s", out, strerror(errno));
        unlink(tmp);
        return -1;
    }
    return 0;
}
