/* plot.c: drives gnuplot through a pipe. The rows go into temporary data files after
 * plot_csv.c (or plot_mcap.c) has filtered them, so gnuplot never parses the CSV itself; the
 * script, written into the pipe, draws stacked panels or the l-v phase portrait into a
 * temporary file that is renamed only when gnuplot succeeded, so a failed run leaves no
 * half-written figure behind. An MCAP file with several sessions is one line per session. */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "plot.h"

/* Colours of overlaid traces (colour-blind friendly, in order). */
static const char *const s_colours[PLOT_MAX_TRACES] = {"#0072b2", "#d55e00", "#009e73", "#cc79a7",
                                                       "#e69f00", "#56b4e9", "#000000", "#f0e442"};

void plot_spec_init(plot_spec *s)
{
    memset(s, 0, sizeof *s);
    s->kind = PLOT_PANELS;
    s->from = NAN;
    s->to = NAN;
}

const char *plot_format(const char *out)
{
    const char *dot = out ? strrchr(out, '.') : NULL;
    if (!dot)
        return NULL;
    if (strcmp(dot, ".png") == 0 || strcmp(dot, ".PNG") == 0)
        return "png";
    if (strcmp(dot, ".svg") == 0 || strcmp(dot, ".SVG") == 0)
        return "svg";
    return NULL;
}

int plot_find_gnuplot(char *path, size_t len, char *err, size_t errlen)
{
    const char *env = getenv("LUGRE_GNUPLOT");
    if (env && *env) {
        if (access(env, X_OK) == 0) {
            snprintf(path, len, "%s", env);
            return 0;
        }
        snprintf(err, errlen, "LUGRE_GNUPLOT=%s is not an executable program", env);
        return -1;
    }
    const char *p = getenv("PATH");
    if (!p || !*p)
        p = "/usr/local/bin:/usr/bin:/bin";
    while (*p) {
        size_t n = strcspn(p, ":");
        snprintf(path, len, "%.*s/gnuplot", (int)n, n ? p : ".");
        if (access(path, X_OK) == 0)
            return 0;
        p += n;
        if (*p == ':')
            p++;
    }
    snprintf(err, errlen,
             "gnuplot not found in PATH: install it (Debian: apt-get install "
             "gnuplot-nox, or run scripts/deps.sh) or set LUGRE_GNUPLOT");
    return -1;
}

const char *plot_colour(size_t i)
{
    return s_colours[i % PLOT_MAX_TRACES];
}

/* A gnuplot single-quoted string: ' doubles, line breaks become spaces. */
void plot_quote(FILE *g, const char *s)
{
    fputc('\'', g);
    for (; s && *s; s++) {
        if (*s == '\'')
            fputs("''", g);
        else if (*s == '\n' || *s == '\r')
            fputc(' ', g);
        else
            fputc(*s, g);
    }
    fputc('\'', g);
}

/* The shell word for popen: '...' with ' written as '\''. */
static void s_shell_word(char *out, size_t len, const char *s)
{
    size_t k = 0;
    if (k + 1 < len)
        out[k++] = '\'';
    for (; *s && k + 5 < len; s++) {
        if (*s == '\'') {
            memcpy(out + k, "'\\''", 4);
            k += 4;
        } else {
            out[k++] = *s;
        }
    }
    if (k + 1 < len)
        out[k++] = '\'';
    out[k] = '\0';
}

static const char *s_base(const char *path)
{
    const char *b = strrchr(path, '/');
    return b ? b + 1 : path;
}

int plot_parse_panels(const char *spec, int *cols, size_t *n, char *err, size_t errlen)
{
    char buf[128];
    snprintf(buf, sizeof buf, "%s", spec ? spec : "v,z,l,F");
    *n = 0;
    char *save = NULL;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        int k = plot_col_index(tok);
        if (k < 0 || k == PLOT_COL_T || k == PLOT_COL_SESSION) {
            snprintf(err, errlen, "--panels: '%s' is not one of x,v,z,l,F,vp,u", tok);
            return -1;
        }
        if (*n == PLOT_MAX_PANELS) {
            snprintf(err, errlen, "--panels: at most %d panels", PLOT_MAX_PANELS);
            return -1;
        }
        cols[(*n)++] = k;
    }
    if (*n == 0) {
        snprintf(err, errlen, "--panels: no panel named");
        return -1;
    }
    return 0;
}

/* Columns written into the data blocks, in order: gnuplot column i + 1 is s_block[i]. */
static const int s_block[] = {PLOT_COL_T, PLOT_COL_X, PLOT_COL_V,  PLOT_COL_Z,
                              PLOT_COL_L, PLOT_COL_F, PLOT_COL_VP, PLOT_COL_U};
#define S_NBLOCK ((int)(sizeof s_block / sizeof s_block[0]))

static int s_gcol(int col)
{
    for (int i = 0; i < S_NBLOCK; i++)
        if (s_block[i] == col)
            return i + 1;
    return 0;
}

/* A data block being written: a blank line where time goes backwards (a reset or restore in
 * the trace) makes gnuplot break the line there instead of drawing back to the start. */
typedef struct s_block_out {
    FILE *g;
    double last_t;
} s_block_out;

static void s_emit_row(void *arg, const double v[PLOT_NCOLS])
{
    s_block_out *b = arg;
    FILE *g = b->g;
    if (!isnan(v[PLOT_COL_T])) {
        if (!isnan(b->last_t) && v[PLOT_COL_T] < b->last_t)
            fputc('\n', g);
        b->last_t = v[PLOT_COL_T];
    }
    for (int i = 0; i < S_NBLOCK; i++) {
        double d = v[s_block[i]];
        if (isnan(d))
            fputs(i ? " NaN" : "NaN", g);
        else
            fprintf(g, i ? " %.10g" : "%.10g", d);
    }
    fputc('\n', g);
}

static void s_axis_label(FILE *g, const char *axis, int col)
{
    static const char *const names[PLOT_NCOLS] = {"t", "x", "v", "z", "l", "F", "vp", "u", ""};
    char lab[48];
    snprintf(lab, sizeof lab, "%s [%s]", names[col], plot_col_unit(col));
    fprintf(g, "set %slabel ", axis);
    plot_quote(g, lab);
    fputc('\n', g);
}

static void s_plot_line(FILE *g, const plot_spec *s, int xcol, int ycol)
{
    fputs("plot ", g);
    for (size_t i = 0; i < s->n_traces; i++) {
        fprintf(g, "%sD%zu using %d:%d with lines lw 1.3 lc rgb '%s' ", i ? ", " : "", i,
                s_gcol(xcol), s_gcol(ycol), s_colours[i]);
        if (s->n_traces > 1) {
            fputs("title ", g);
            plot_quote(g, s->traces[i].label ? s->traces[i].label : s_base(s->traces[i].path));
        } else {
            fputs("notitle", g);
        }
    }
    fputc('\n', g);
}

void plot_terminal(FILE *g, const char *fmt, int w, int h)
{
    if (strcmp(fmt, "svg") == 0)
        fprintf(g, "set terminal svg size %d,%d font 'sans,11' background rgb 'white'\n", w, h);
    else /* gnuplot-nox has pngcairo; a build without cairo still has libgd's png */
        fprintf(g,
                "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
                "  set terminal pngcairo size %d,%d font 'sans,10' background rgb 'white'\n"
                "} else {\n  set terminal png size %d,%d\n}\n",
                w, h, w, h);
}

/* What plot_draw draws: the spec with each MCAP file split into one trace per session. */
typedef struct s_draw {
    plot_spec s;
    plot_filter flt[PLOT_MAX_TRACES];
    char labels[PLOT_MAX_TRACES][160];
    char data[PLOT_MAX_TRACES][64]; /* the temporary data files */
    size_t made;
    const char *fmt;
    int cols[PLOT_MAX_PANELS];
    size_t n_cols;
    int w, h;
} s_draw;

/* The whole script after the data blocks. */
static void s_script(FILE *g, const s_draw *d, const char *tmp)
{
    const plot_spec *s = &d->s;
    plot_terminal(g, d->fmt, d->w, d->h);
    fputs("set output ", g);
    plot_quote(g, tmp);
    /* the legend (several traces only) goes above the plot, where it hides no curve */
    fputs("\nset grid\nset key outside top center horizontal\nset lmargin 12\nset rmargin 3\n", g);
    if (s->kind == PLOT_PHASE) {
        if (s->title) {
            fputs("set title ", g);
            plot_quote(g, s->title);
            fputc('\n', g);
        }
        s_axis_label(g, "x", PLOT_COL_L);
        s_axis_label(g, "y", PLOT_COL_V);
        s_plot_line(g, s, PLOT_COL_L, PLOT_COL_V);
    } else {
        fprintf(g, "set multiplot layout %zu,1", d->n_cols);
        if (s->title) {
            fputs(" title ", g);
            plot_quote(g, s->title);
        }
        /* room for the legend over the first panel */
        fprintf(g, "\nset tmargin %s\nset bmargin 2\nset autoscale xfix\n",
                s->n_traces > 1 ? "3" : "1");
        if (!isnan(s->from) || !isnan(s->to)) {
            fputs("set xrange [", g);
            if (!isnan(s->from))
                fprintf(g, "%.10g", s->from);
            fputc(':', g);
            if (!isnan(s->to))
                fprintf(g, "%.10g", s->to);
            fputs("]\n", g);
        }
        for (size_t i = 0; i < d->n_cols; i++) {
            if (i + 1 == d->n_cols) {
                fputs("set bmargin 3\n", g);
                s_axis_label(g, "x", PLOT_COL_T);
            }
            s_axis_label(g, "y", d->cols[i]);
            s_plot_line(g, s, PLOT_COL_T, d->cols[i]);
            if (i == 0)
                fputs("unset key\nset tmargin 1\n", g); /* one legend, over the first panel */
        }
        fputs("unset multiplot\n", g);
    }
    fputs("set output\nexit\n", g);
}

static void s_draw_script(FILE *g, const char *tmp, void *arg)
{
    const s_draw *d = arg;
    fputs("set datafile missing 'NaN'\n", g);
    for (size_t i = 0; i < d->made; i++) {
        fprintf(g, "D%zu = ", i);
        plot_quote(g, d->data[i]);
        fputc('\n', g);
    }
    s_script(g, d, tmp);
}

FILE *plot_temp_file(char *name, size_t len, const char *tag, char *err, size_t errlen)
{
    const char *tmpdir = getenv("TMPDIR");
    if (!tmpdir || !*tmpdir)
        tmpdir = "/tmp";
    if ((size_t)snprintf(name, len, "%.40s/lugre-%s-XXXXXX", tmpdir, tag) >= len) {
        snprintf(err, errlen, "TMPDIR is too long");
        return NULL;
    }
    int fd = mkstemp(name);
    FILE *f = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!f) {
        snprintf(err, errlen, "temporary file in %s: %s", tmpdir, strerror(errno));
        if (fd >= 0) {
            close(fd);
            unlink(name);
        }
    }
    return f;
}

/* Writes the filtered rows of every trace into temporary files (gnuplot reads a pipe one
 * byte per read(2), a file in blocks: 20000 rows take 3 s one way and 0.1 s the other). */
static int s_data_files(s_draw *d, char *err, size_t errlen)
{
    for (d->made = 0; d->made < d->s.n_traces; d->made++) {
        char *name = d->data[d->made];
        FILE *f = plot_temp_file(name, sizeof d->data[0], "plot", err, errlen);
        if (!f)
            return -1;
        plot_csv_info info;
        s_block_out b = {f, NAN};
        int rc = plot_read(d->s.traces[d->made].path, &d->flt[d->made], NULL, 0, s_emit_row, &b,
                           &info, err, errlen);
        if (fclose(f) != 0 && rc == 0) {
            snprintf(err, errlen, "temporary file %s: write failed", name);
            rc = -1;
        }
        if (rc != 0) {
            unlink(name);
            return -1;
        }
    }
    return 0;
}

/* Runs gnuplot: the script into its stdin, its status checked. */
static int s_run(const char *gnuplot, const char *tmp, plot_script_fn script, void *arg, char *err,
                 size_t errlen)
{
    char cmd[1200];
    s_shell_word(cmd, sizeof cmd - 32, gnuplot);
    strcat(cmd, " - >/dev/null"); /* the image goes to the file or nowhere, never to stdout */
    void (*old)(int) = signal(SIGPIPE, SIG_IGN); /* a gnuplot that dies must not kill us */
    FILE *g = popen(cmd, "w");
    int st = -1, bad_write = 0;
    if (g) {
        script(g, tmp, arg);
        bad_write = ferror(g) != 0;
        st = pclose(g);
    } else {
        snprintf(err, errlen, "cannot start %s: %s", gnuplot, strerror(errno));
    }
    signal(SIGPIPE, old);
    if (!g)
        return -1;
    if (st == -1 || !WIFEXITED(st) || WEXITSTATUS(st) != 0 || bad_write) {
        if (st != -1 && WIFEXITED(st) && WEXITSTATUS(st) == 127)
            snprintf(err, errlen, "%s could not be run", gnuplot);
        else
            snprintf(err, errlen, "gnuplot failed (exit status %d; its messages are above)",
                     st != -1 && WIFEXITED(st) ? WEXITSTATUS(st) : -1);
        return -1;
    }
    return 0;
}

int plot_gnuplot(const char *out, plot_script_fn script, void *arg, char *err, size_t errlen)
{
    char gnuplot[1024], tmp[1100];
    if (plot_find_gnuplot(gnuplot, sizeof gnuplot, err, errlen) != 0)
        return -1;
    snprintf(tmp, sizeof tmp, "%s.part", out);
    if (s_run(gnuplot, tmp, script, arg, err, errlen) != 0) {
        unlink(tmp);
        return -1;
    }
    struct stat sb;
    if (stat(tmp, &sb) != 0 || sb.st_size == 0) {
        snprintf(err, errlen, "gnuplot wrote no %s", out);
        unlink(tmp);
        return -1;
    }
    if (rename(tmp, out) != 0) {
        snprintf(err, errlen, "%s: %s", out, strerror(errno));
        unlink(tmp);
        return -1;
    }
    return 0;
}

/* The folder of out must exist and be a folder: otherwise gnuplot cannot open the file. */
int plot_check_out(const char *out, char *err, size_t errlen)
{
    char dir[1024];
    const char *slash = strrchr(out, '/');
    if (!slash)
        return 0;
    size_t n = (size_t)(slash - out);
    if (n == 0)
        return 0; /* "/x.png" */
    if (n >= sizeof dir) {
        snprintf(err, errlen, "--out %s: the name is too long", out);
        return -1;
    }
    memcpy(dir, out, n);
    dir[n] = '\0';
    struct stat sb;
    if (stat(dir, &sb) != 0) {
        snprintf(err, errlen, "--out %s: the folder %s does not exist", out, dir);
        return -1;
    }
    if (!S_ISDIR(sb.st_mode)) {
        snprintf(err, errlen, "--out %s: %s is not a folder", out, dir);
        return -1;
    }
    if (access(dir, W_OK) != 0) {
        snprintf(err, errlen, "--out %s: the folder %s is not writable", out, dir);
        return -1;
    }
    return 0;
}

/* Adds trace t of the caller's spec to d, split into one trace per session for an MCAP file
 * with several (and no --session). */
static int s_add(s_draw *d, const plot_spec *s, size_t t, const plot_csv_info *info, char *err,
                 size_t errlen)
{
    const char *p = s->traces[t].path;
    int split = plot_is_mcap(p) && !s->has_session && info->sessions > 1;
    size_t n = split ? (size_t)info->sessions : 1;
    if (info->sessions > 1 && !s->has_session && !split) {
        snprintf(err, errlen, "%s holds %s%llu sessions: choose one with --session ID", p,
                 info->sessions >= 64 ? "at least " : "", (unsigned long long)info->sessions);
        return -1;
    }
    if (d->s.n_traces + n > PLOT_MAX_TRACES) {
        snprintf(err, errlen, "%s: %zu lines in all, at most %d: choose one with --session ID", p,
                 d->s.n_traces + n, PLOT_MAX_TRACES);
        return -1;
    }
    for (size_t k = 0; k < n; k++) {
        size_t i = d->s.n_traces++;
        d->s.traces[i] = s->traces[t];
        d->flt[i] = (plot_filter){s->from, s->to, s->has_session, s->session};
        if (!split)
            continue;
        d->flt[i].has_session = 1;
        d->flt[i].session = info->session_id[k];
        const char *name = s->traces[t].label ? s->traces[t].label : s_base(p);
        if (s->n_traces > 1)
            snprintf(d->labels[i], sizeof d->labels[i], "%s session %u", name,
                     (unsigned)info->session_id[k]);
        else
            snprintf(d->labels[i], sizeof d->labels[i], "session %u",
                     (unsigned)info->session_id[k]);
        d->s.traces[i].label = d->labels[i];
    }
    return 0;
}

/* The checks that need the data: the columns the figure draws (and no others) are there,
 * there are rows to draw, and which lines there are. */
static int s_check(s_draw *d, const plot_spec *s, char *err, size_t errlen)
{
    int need[PLOT_MAX_PANELS + 2];
    size_t n_need = 0;
    need[n_need++] = PLOT_COL_T;
    if (s->kind == PLOT_PHASE) {
        need[n_need++] = PLOT_COL_L;
        need[n_need++] = PLOT_COL_V;
    } else {
        for (size_t k = 0; k < d->n_cols; k++)
            need[n_need++] = d->cols[k];
    }
    plot_filter flt = {s->from, s->to, s->has_session, s->session};
    for (size_t i = 0; i < s->n_traces; i++) {
        plot_csv_info info;
        const char *p = s->traces[i].path;
        if (plot_read(p, &flt, need, n_need, NULL, NULL, &info, err, errlen) != 0)
            return -1;
        if (info.rows == 0) {
            snprintf(err, errlen, "%s: no rows to draw%s", p,
                     !isnan(s->from) || !isnan(s->to) || s->has_session
                         ? " in the chosen window/session"
                         : "");
            return -1;
        }
        if (s_add(d, s, i, &info, err, errlen) != 0)
            return -1;
    }
    return 0;
}

int plot_draw(const plot_spec *s, char *err, size_t errlen)
{
    s_draw *d = calloc(1, sizeof *d);
    if (!d) {
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    d->s = *s;
    d->s.n_traces = 0;
    d->fmt = plot_format(s->out);
    int rc = -1;
    if (!d->fmt)
        snprintf(err, errlen, "--out %s: the name must end in .png or .svg", s->out ? s->out : "");
    else if (s->n_traces == 0 || s->n_traces > PLOT_MAX_TRACES)
        snprintf(err, errlen, "give 1 to %d trace files", PLOT_MAX_TRACES);
    else if (s->kind != PLOT_PANELS ||
             plot_parse_panels(s->panels, d->cols, &d->n_cols, err, errlen) == 0)
        rc = 0;
    if (rc == 0 && plot_check_out(s->out, err, errlen) == 0 && s_check(d, s, err, errlen) == 0) {
        d->w = s->width > 0 ? s->width : s->kind == PLOT_PHASE ? 800 : 1000;
        d->h = s->height > 0           ? s->height
               : s->kind == PLOT_PHASE ? 650
                                       : (int)(70 + 210 * d->n_cols);
        char gnuplot[1024];
        rc = plot_find_gnuplot(gnuplot, sizeof gnuplot, err, errlen) != 0 ||
                     s_data_files(d, err, errlen) != 0
                 ? -1
                 : plot_gnuplot(s->out, s_draw_script, d, err, errlen);
        for (size_t i = 0; i < d->made; i++)
            unlink(d->data[i]);
    } else {
        rc = -1;
    }
    free(d);
    return rc;
}
