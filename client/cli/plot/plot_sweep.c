/* plot_sweep.c: `lugre plot SWEEP.csv`: a sweep's cycle metrics against its swept parameter,
 * one panel per metric, drawn by gnuplot (plot.c). The CSV is the one `lugre sweep` and
 * `lugre sweep-gather` write: index, the varied parameters, cycles ... max_elongation, error;
 * a point that failed has empty metrics, which gnuplot leaves out. With several varied
 * parameters each combination of the others is a line of its own. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "plot.h"

#define S_MAX_COLS 64

/* The metrics drawn without --panels (those of them with a value at some point). */
static const char *const s_default[] = {
    "period",      "stick_time", "peak_velocity", "mean_velocity", "displacement_per_cycle",
    "max_friction"};
static const char *const s_units[][2] = {
    {"period", "s"},       {"first_breakaway", "s"},        {"stick_time", "s"},
    {"slip_time", "s"},    {"peak_velocity", "m/s"},        {"mean_velocity", "m/s"},
    {"max_friction", "N"}, {"displacement_per_cycle", "m"}, {"max_elongation", "m"}};

typedef struct s_sweep {
    char *names[S_MAX_COLS];
    int ncols, first_metric, error_col; /* columns [1, first_metric) are the varied ones */
    double *v;                          /* nrows x ncols */
    size_t nrows, cap;
    int x;                                   /* the column on the x axis */
    int panel[PLOT_MAX_PANELS], npanels;     /* metric columns */
    double key[PLOT_MAX_TRACES][S_MAX_COLS]; /* the other varied values of each line */
    int nlines;
    char data[PLOT_MAX_TRACES][64];
    const plot_sweep_spec *spec;
} s_sweep;

/* The header: the first line that is not a '#' comment. NULL at the end. */
static char *s_header_line(FILE *f, char **line, size_t *cap)
{
    while (getline(line, cap, f) >= 0)
        if ((*line)[0] != '#')
            return *line;
    return NULL;
}

/* Splits the header into names; 0 when it is a sweep's. */
static int s_parse_header(s_sweep *w, char *line)
{
    line[strcspn(line, "\r\n")] = '\0';
    char *save = NULL;
    for (char *t = strtok_r(line, ",", &save); t && w->ncols < S_MAX_COLS;
         t = strtok_r(NULL, ",", &save)) {
        if (strcmp(t, "cycles") == 0 && !w->first_metric)
            w->first_metric = w->ncols;
        w->names[w->ncols++] = strdup(t);
    }
    w->error_col = w->ncols - 1;
    return w->ncols >= 4 && w->names[0] && strcmp(w->names[0], "index") == 0 &&
                   w->names[w->error_col] && strcmp(w->names[w->error_col], "error") == 0 &&
                   w->first_metric > 1
               ? 0
               : -1;
}

static void s_free(s_sweep *w)
{
    for (int i = 0; i < w->ncols; i++)
        free(w->names[i]);
    free(w->v);
}

int plot_is_sweep(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return 0;
    char *line = NULL;
    size_t cap = 0;
    s_sweep w = {0};
    int yes = s_header_line(f, &line, &cap) && s_parse_header(&w, line) == 0;
    s_free(&w);
    free(line);
    fclose(f);
    return yes;
}

/* One data row: the numbers before the error column (NaN where empty). */
static int s_row(s_sweep *w, const char *line)
{
    if (w->nrows == w->cap) {
        size_t cap = w->cap ? 2 * w->cap : 256;
        double *nv = realloc(w->v, cap * (size_t)w->ncols * sizeof *nv);
        if (!nv)
            return -1;
        w->v = nv;
        w->cap = cap;
    }
    double *r = w->v + w->nrows++ * (size_t)w->ncols;
    const char *p = line;
    for (int j = 0; j < w->ncols; j++) {
        char *end = NULL;
        r[j] = p && j < w->error_col ? strtod(p, &end) : NAN;
        if (p && end == p)
            r[j] = NAN;
        p = p ? strchr(p, ',') : NULL;
        if (p)
            p++;
    }
    return 0;
}

static int s_load(s_sweep *w, const char *path, char *err, size_t errlen)
{
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return -1;
    }
    char *line = NULL;
    size_t cap = 0;
    int rc = s_header_line(f, &line, &cap) && s_parse_header(w, line) == 0 ? 0 : -1;
    if (rc != 0)
        snprintf(err, errlen, "%s: not a sweep CSV (header index,...,cycles,...,error)", path);
    while (rc == 0 && getline(&line, &cap, f) >= 0)
        if (line[0] != '\n' && line[0] != '#' && s_row(w, line) != 0) {
            snprintf(err, errlen, "out of memory");
            rc = -1;
        }
    if (rc == 0 && w->nrows == 0) {
        snprintf(err, errlen, "%s: a sweep CSV without points", path);
        rc = -1;
    }
    free(line);
    fclose(f);
    return rc;
}

static int s_col(const s_sweep *w, const char *name, int lo, int hi)
{
    for (int j = lo; j < hi; j++)
        if (strcmp(w->names[j], name) == 0)
            return j;
    return -1;
}

static int s_has_value(const s_sweep *w, int col)
{
    for (size_t i = 0; i < w->nrows; i++)
        if (isfinite(w->v[i * (size_t)w->ncols + (size_t)col]))
            return 1;
    return 0;
}

/* The x column and the panels from the spec. */
static int s_choose(s_sweep *w, char *err, size_t errlen)
{
    const plot_sweep_spec *s = w->spec;
    w->x = s->x ? s_col(w, s->x, 1, w->first_metric) : 1;
    if (w->x < 0) {
        snprintf(err, errlen, "--x %s: not a swept parameter of %s (it varies %s%s)", s->x, s->path,
                 w->names[1], w->first_metric > 2 ? ", ..." : "");
        return -1;
    }
    if (!s->metrics) {
        for (size_t i = 0; i < sizeof s_default / sizeof s_default[0]; i++) {
            int c = s_col(w, s_default[i], w->first_metric, w->error_col);
            if (c >= 0 && s_has_value(w, c))
                w->panel[w->npanels++] = c;
        }
        if (w->npanels == 0)
            snprintf(err, errlen, "%s: no metric has a value at any point", s->path);
        return w->npanels ? 0 : -1;
    }
    char buf[256];
    snprintf(buf, sizeof buf, "%s", s->metrics);
    char *save = NULL;
    for (char *t = strtok_r(buf, ",", &save); t; t = strtok_r(NULL, ",", &save)) {
        int c = s_col(w, t, w->first_metric, w->error_col);
        if (c < 0) {
            snprintf(err, errlen, "--panels: '%s' is not a metric of the sweep (%s, ..., %s)", t,
                     w->names[w->first_metric], w->names[w->error_col - 1]);
            return -1;
        }
        if (w->npanels == PLOT_MAX_PANELS) {
            snprintf(err, errlen, "--panels: at most %d panels", PLOT_MAX_PANELS);
            return -1;
        }
        if (!s_has_value(w, c)) {
            snprintf(err, errlen, "--panels: %s has no value at any point of %s", t, s->path);
            return -1;
        }
        w->panel[w->npanels++] = c;
    }
    return w->npanels ? 0 : -1;
}

/* 1 when row r has the other varied values of line k. */
static int s_same(const s_sweep *w, const double *r, int k)
{
    for (int j = 1; j < w->first_metric; j++)
        if (j != w->x && !(r[j] == w->key[k][j] || (isnan(r[j]) && isnan(w->key[k][j]))))
            return 0;
    return 1;
}

/* The line of row r, a new one for a new combination; -1 past PLOT_MAX_TRACES. */
static int s_line_of(s_sweep *w, const double *r)
{
    for (int k = 0; k < w->nlines; k++)
        if (s_same(w, r, k))
            return k;
    if (w->nlines == PLOT_MAX_TRACES)
        return -1;
    memcpy(w->key[w->nlines], r, (size_t)w->ncols * sizeof *r);
    return w->nlines++;
}

/* One data file per line: x, then the panels' metrics. */
static int s_data(s_sweep *w, char *err, size_t errlen)
{
    FILE *f[PLOT_MAX_TRACES] = {0};
    int rc = 0;
    for (size_t i = 0; i < w->nrows && rc == 0; i++) {
        const double *r = w->v + i * (size_t)w->ncols;
        int k = s_line_of(w, r);
        if (k < 0) {
            snprintf(err, errlen,
                     "%s: more than %d combinations of the other swept parameters; give a "
                     "sweep with fewer, or --x the parameter with most values",
                     w->spec->path, PLOT_MAX_TRACES);
            rc = -1;
        } else if (!f[k] &&
                   !(f[k] = plot_temp_file(w->data[k], sizeof w->data[k], "sweep", err, errlen))) {
            rc = -1;
        }
        for (int p = -1; rc == 0 && p < w->npanels; p++) {
            double d = r[p < 0 ? w->x : w->panel[p]];
            if (p >= 0)
                fputc(' ', f[k]);
            if (isnan(d))
                fputs("NaN", f[k]);
            else
                fprintf(f[k], "%.10g", d);
        }
        if (rc == 0)
            fputc('\n', f[k]);
    }
    for (int k = 0; k < PLOT_MAX_TRACES; k++)
        if (f[k] && fclose(f[k]) != 0 && rc == 0) {
            snprintf(err, errlen, "temporary file %s: write failed", w->data[k]);
            rc = -1;
        }
    return rc;
}

static const char *s_unit(const char *metric)
{
    for (size_t i = 0; i < sizeof s_units / sizeof s_units[0]; i++)
        if (strcmp(s_units[i][0], metric) == 0)
            return s_units[i][1];
    return NULL;
}

/* "sigma2=0.2 k=1": what line k holds fixed. */
static void s_line_title(const s_sweep *w, int k, char *out, size_t len)
{
    size_t n = 0;
    out[0] = '\0';
    for (int j = 1; j < w->first_metric && n < len; j++)
        if (j != w->x)
            n += (size_t)snprintf(out + n, len - n, "%s%s=%.6g", n ? " " : "", w->names[j],
                                  w->key[k][j]);
}

static void s_label(FILE *g, const char *axis, const char *name)
{
    const char *u = s_unit(name);
    char lab[96];
    snprintf(lab, sizeof lab, u ? "%s [%s]" : "%s", name, u);
    fprintf(g, "set %slabel ", axis);
    plot_quote(g, lab);
    fputs(" noenhanced\n", g); /* an underscore is a character, not a subscript */
}

static void s_script(FILE *g, const char *tmp, void *arg)
{
    const s_sweep *w = arg;
    const char *fmt = plot_format(w->spec->out);
    int width = w->spec->width > 0 ? w->spec->width : 1000;
    int height = w->spec->height > 0 ? w->spec->height : 70 + 210 * w->npanels;
    plot_terminal(g, fmt, width, height);
    fputs("set datafile missing 'NaN'\n", g);
    for (int k = 0; k < w->nlines; k++) {
        fprintf(g, "D%d = ", k);
        plot_quote(g, w->data[k]);
        fputc('\n', g);
    }
    fputs("set output ", g);
    plot_quote(g, tmp);
    fputs("\nset grid\nset key outside top center horizontal\nset lmargin 12\nset rmargin 3\n", g);
    fprintf(g, "set multiplot layout %d,1", w->npanels);
    if (w->spec->title) {
        fputs(" title ", g);
        plot_quote(g, w->spec->title);
    }
    fprintf(g, "\nset tmargin %s\nset bmargin 2\nset offsets graph 0.02, graph 0.02, 0, 0\n",
            w->nlines > 1 ? "3" : "1");
    for (int p = 0; p < w->npanels; p++) {
        if (p + 1 == w->npanels) {
            fputs("set bmargin 3\n", g);
            s_label(g, "x", w->names[w->x]);
        }
        s_label(g, "y", w->names[w->panel[p]]);
        fputs("plot ", g);
        for (int k = 0; k < w->nlines; k++) {
            fprintf(g, "%sD%d using 1:%d with linespoints lw 1.3 pt 7 ps 0.6 lc rgb '%s' ",
                    k ? ", " : "", k, p + 2, plot_colour((size_t)k));
            char title[256];
            s_line_title(w, k, title, sizeof title);
            if (w->nlines > 1) {
                fputs("title ", g);
                plot_quote(g, title);
                fputs(" noenhanced", g);
            } else {
                fputs("notitle", g);
            }
        }
        fputc('\n', g);
        if (p == 0)
            fputs("unset key\nset tmargin 1\n", g);
    }
    fputs("unset multiplot\nset output\nexit\n", g);
}

int plot_sweep_draw(const plot_sweep_spec *s, char *err, size_t errlen)
{
    if (!plot_format(s->out)) {
        snprintf(err, errlen, "--out %s: the name must end in .png or .svg", s->out ? s->out : "");
        return -1;
    }
    s_sweep *w = calloc(1, sizeof *w);
    if (!w) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    w->spec = s;
    char gnuplot[1024];
    int rc = plot_check_out(s->out, err, errlen) == 0 && s_load(w, s->path, err, errlen) == 0 &&
                     s_choose(w, err, errlen) == 0 &&
                     plot_find_gnuplot(gnuplot, sizeof gnuplot, err, errlen) == 0 &&
                     s_data(w, err, errlen) == 0
                 ? plot_gnuplot(s->out, s_script, w, err, errlen)
                 : -1;
    for (int k = 0; k < PLOT_MAX_TRACES; k++)
        if (w->data[k][0])
            unlink(w->data[k]);
    s_free(w);
    free(w);
    return rc;
}
