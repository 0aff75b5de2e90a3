/* plot.h: figures drawn by gnuplot (`lugre plot`, `lugre paper`, `lugre fit --plot`) of trace
 * CSV files, of the MCAP recordings lugre writes (plot_mcap.c: one series per session) and of
 * sweep CSVs (plot_sweep.c: metrics against a swept parameter).
 *
 * The program writes a gnuplot script into a pipe (popen) and gnuplot draws it with its
 * pngcairo terminal (png when built without cairo) or svg. Columns are found by name in each
 * file's header, so a trace with extra columns (session, seq) plots too. */
#ifndef LUGRI_PLOT_H
#define LUGRI_PLOT_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

typedef enum plot_kind {
    PLOT_PANELS = 0, /* one panel per variable over time, stacked (the paper's Figure 4) */
    PLOT_PHASE = 1   /* v against l (the paper's l-v figures) */
} plot_kind;

typedef struct plot_trace {
    const char *path;  /* CSV with a header naming t and the drawn columns, or lugre's MCAP */
    const char *label; /* legend entry; NULL: the file's base name */
} plot_trace;

#define PLOT_MAX_TRACES 8
#define PLOT_MAX_PANELS 8

typedef struct plot_spec {
    plot_kind kind;
    plot_trace traces[PLOT_MAX_TRACES]; /* several are overlaid in each panel */
    size_t n_traces;
    const char *panels; /* PLOT_PANELS: comma-separated columns, NULL: "v,z,l,F" */
    const char *out;    /* FILE.png or FILE.svg: the format follows the extension */
    const char *title;  /* NULL: none */
    double from, to;    /* time window [s]; NaN: the whole trace */
    int has_session;    /* 1: only rows whose session column equals session */
    uint32_t session;
    int width, height; /* pixels; 0: by kind and panel count */
} plot_spec;

/* Fills the defaults (panels, no window, no session filter). */
void plot_spec_init(plot_spec *s);

/* The output format from the file name: "png", "svg", or NULL. */
const char *plot_format(const char *out);

/* 0 when the folder of out exists and is writable, else -1 with "--out OUT: ..." in err. */
int plot_check_out(const char *out, char *err, size_t errlen);

/* Parses a --panels list ("v,z,l,F"; NULL: that) into column indices (PLOT_COL_*). 0 ok, -1
 * with err. */
int plot_parse_panels(const char *spec, int *cols, size_t *n, char *err, size_t errlen);

/* Looks for gnuplot ($LUGRE_GNUPLOT, else "gnuplot" in PATH): 0 and its path, or -1 and a
 * message saying how to install it. */
int plot_find_gnuplot(char *path, size_t len, char *err, size_t errlen);

/* ---- gnuplot, shared by the figures (plot.c) --------------------------------------------- */

/* Colour of the i-th overlaid line. */
const char *plot_colour(size_t i);
/* s as a gnuplot single-quoted string. */
void plot_quote(FILE *g, const char *s);
/* The terminal of fmt ("png": pngcairo, else png; "svg") at w x h pixels. */
void plot_terminal(FILE *g, const char *fmt, int w, int h);
/* A new temporary file in $TMPDIR (tag names it: "lugre-TAG-XXXXXX"), its name in name[len],
 * open for writing; NULL with err. */
FILE *plot_temp_file(char *name, size_t len, const char *tag, char *err, size_t errlen);
/* Writes a script into gnuplot's stdin; its figure goes to tmp. */
typedef void (*plot_script_fn)(FILE *g, const char *tmp, void *arg);
/* Finds gnuplot, runs script and renames the figure to out when gnuplot succeeded and the
 * file is not empty (out's format from its name). 0 ok; -1 with one line in err. */
int plot_gnuplot(const char *out, plot_script_fn script, void *arg, char *err, size_t errlen);

/* Draws the figure into s->out (written to a temporary name, renamed when gnuplot succeeded
 * and the file is not empty; gnuplot's stdout goes nowhere, so no image bytes ever reach a
 * terminal). Where time goes backwards in a trace (a reset) its line breaks. 0 ok; -1 with one line
 * in err (a usage problem with the data or the options: bad column, no rows; or gnuplot missing or
 * failing). */
int plot_draw(const plot_spec *s, char *err, size_t errlen);

/* ---- the CSV side (plot_csv.c) ---------------------------------------------------------- */

enum {
    PLOT_COL_T,
    PLOT_COL_X,
    PLOT_COL_V,
    PLOT_COL_Z,
    PLOT_COL_L,
    PLOT_COL_F,
    PLOT_COL_VP,
    PLOT_COL_U,
    PLOT_COL_SESSION,
    PLOT_NCOLS
};

/* Which rows to draw: a time window (NaN ends: open) and one session of a recording. */
typedef struct plot_filter {
    double from, to;
    int has_session;
    uint32_t session;
} plot_filter;

typedef struct plot_csv_info {
    int have[PLOT_NCOLS]; /* 1: the header names the column */
    uint64_t rows;        /* data rows that passed the filter */
    uint64_t sessions;    /* distinct values of the session column (0 without one) */
    uint32_t session_id[PLOT_MAX_TRACES]; /* the first of them, in order of appearance */
} plot_csv_info;

/* One row: the known columns (NaN where absent or empty). */
typedef void (*plot_row_fn)(void *arg, const double v[PLOT_NCOLS]);

/* The column index of a variable name ("t", "v", ..., "session"), or -1. */
int plot_col_index(const char *name);
/* The unit of a column for axis labels ("m/s"), "" when none. */
const char *plot_col_unit(int col);
/* Reads path: checks the header has the n_need columns of need (those the figure draws; a
 * unit suffix such as "F[N]" is allowed), then hands every row that passes flt to fn (may be
 * NULL: just count). 0 ok, -1 with err. */
int plot_csv_read(const char *path, const plot_filter *flt, const int *need, size_t n_need,
                  plot_row_fn fn, void *arg, plot_csv_info *info, char *err, size_t errlen);

/* ---- lugre's MCAP recordings (plot_mcap.c) ------------------------------------------------ */

/* 1 when path starts with the MCAP magic. */
int plot_is_mcap(const char *path);
/* Reads the lugre.v1.Sample messages of an MCAP file as rows (every column, the session
 * column the Sample's session_id), as plot_csv_read does a CSV. -1 with err for a file that
 * is not an unchunked MCAP with lugre.v1.Sample messages (not lugre's) or is cut short. */
int plot_mcap_read(const char *path, const plot_filter *flt, plot_row_fn fn, void *arg,
                   plot_csv_info *info, char *err, size_t errlen);
/* plot_mcap_read or plot_csv_read, by the file's first bytes. */
int plot_read(const char *path, const plot_filter *flt, const int *need, size_t n_need,
              plot_row_fn fn, void *arg, plot_csv_info *info, char *err, size_t errlen);

/* ---- sweep CSVs (plot_sweep.c) ------------------------------------------------------------ */

/* A sweep CSV as `lugre sweep` and sweep-gather write it: header index,<the varied
 * parameters>,cycles,...,max_elongation,error (a shard file's "# lugre-sweep" line first). */
int plot_is_sweep(const char *path);

typedef struct plot_sweep_spec {
    const char *path;
    const char *x;       /* the swept parameter on the x axis; NULL: the first */
    const char *metrics; /* comma-separated; NULL: those of a default list that have values */
    const char *out, *title;
    int width, height; /* 0: 1000 x (70 + 210 per panel) */
} plot_sweep_spec;

/* One panel per metric against x; with several varied parameters, one line per combination
 * of the others (at most PLOT_MAX_TRACES). 0 ok, -1 with one line in err. */
int plot_sweep_draw(const plot_sweep_spec *s, char *err, size_t errlen);

#endif
