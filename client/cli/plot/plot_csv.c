/* plot_csv.c: reading a trace CSV for `lugre plot`: columns found by name in the header, rows
 * filtered by time window and session here rather than in gnuplot (whose lines break at every
 * filtered-out row of an interleaved recording), and a count of what is left, since gnuplot
 * only warns about an empty file and writes an empty figure. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "plot.h"

static const char *const s_names[PLOT_NCOLS] = {"t", "x", "v", "z", "l", "F", "vp", "u", "session"};
static const char *const s_units[PLOT_NCOLS] = {"s", "m", "m/s", "m", "m", "N", "m/s", "N", ""};

#define S_MAX_COLS     64 /* columns of a header that are looked at */
#define S_MAX_DISTINCT 64 /* sessions told apart; more only need to be "several" */

int plot_col_index(const char *name)
{
    for (int i = 0; i < PLOT_NCOLS; i++)
        if (strcmp(name, s_names[i]) == 0)
            return i;
    return -1;
}

const char *plot_col_unit(int col)
{
    return col >= 0 && col < PLOT_NCOLS ? s_units[col] : "";
}

/* Maps each header column to a known variable (or -1). Returns the number of columns. */
static int s_header(char *line, int map[S_MAX_COLS], plot_csv_info *info)
{
    line[strcspn(line, "\r\n")] = '\0';
    int n = 0;
    char *save = NULL;
    for (char *tok = strtok_r(line, ",", &save); tok && n < S_MAX_COLS;
         tok = strtok_r(NULL, ",", &save)) {
        while (*tok == ' ')
            tok++;
        /* a unit-suffixed name ("F[N]", "v [m/s]", as --units writes) is the name */
        char name[32];
        size_t len = strcspn(tok, "[");
        while (len > 0 && tok[len - 1] == ' ')
            len--;
        snprintf(name, sizeof name, "%.*s", (int)(len < sizeof name ? len : sizeof name - 1), tok);
        int k = plot_col_index(name);
        if (k >= 0 && info->have[k])
            k = -1; /* the first of two equal names wins */
        if (k >= 0)
            info->have[k] = 1;
        map[n++] = k;
    }
    return n;
}

/* Parses a data line into v (NaN where empty or absent). */
static void s_row(const char *line, const int map[S_MAX_COLS], int ncols, double v[PLOT_NCOLS])
{
    for (int k = 0; k < PLOT_NCOLS; k++)
        v[k] = NAN;
    const char *p = line;
    for (int j = 0; j < ncols && p; j++) {
        if (map[j] >= 0) {
            char *end = NULL;
            double d = strtod(p, &end);
            if (end != p)
                v[map[j]] = d;
        }
        p = strchr(p, ',');
        if (p)
            p++;
    }
}

static int s_pass(const plot_filter *flt, const double v[PLOT_NCOLS])
{
    if (!flt)
        return 1;
    if (!isnan(flt->from) && !(v[PLOT_COL_T] >= flt->from))
        return 0;
    if (!isnan(flt->to) && !(v[PLOT_COL_T] <= flt->to))
        return 0;
    return !flt->has_session || v[PLOT_COL_SESSION] == (double)flt->session;
}

int plot_csv_read(const char *path, const plot_filter *flt, const int *need, size_t n_need,
                  plot_row_fn fn, void *arg, plot_csv_info *info, char *err, size_t errlen)
{
    memset(info, 0, sizeof *info);
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return -1;
    }
    char *line = NULL;
    size_t cap = 0;
    int rc = 0, map[S_MAX_COLS], ncols = 0;
    double seen[S_MAX_DISTINCT];
    size_t n_seen = 0;
    if (getline(&line, &cap, f) < 0) {
        snprintf(err, errlen, "%s: empty file (expected a header t,x,v,z,l,F,vp,u)", path);
        rc = -1;
        goto done;
    }
    ncols = s_header(line, map, info);
    for (size_t i = 0; i < n_need; i++)
        if (!info->have[need[i]]) {
            snprintf(err, errlen, "%s: no column '%s' in the header (expected t,x,v,z,l,F,vp,u)",
                     path, s_names[need[i]]);
            rc = -1;
            goto done;
        }
    if (flt && flt->has_session && !info->have[PLOT_COL_SESSION]) {
        snprintf(err, errlen, "%s: --session given but the file has no session column", path);
        rc = -1;
        goto done;
    }
    while (getline(&line, &cap, f) >= 0) {
        if (line[0] == '\n' || line[0] == '\r' || line[0] == '\0')
            continue;
        double v[PLOT_NCOLS];
        s_row(line, map, ncols, v);
        if (info->have[PLOT_COL_SESSION]) {
            size_t k = 0;
            while (k < n_seen && seen[k] != v[PLOT_COL_SESSION])
                k++;
            if (k == n_seen && n_seen < S_MAX_DISTINCT)
                seen[n_seen++] = v[PLOT_COL_SESSION];
        }
        if (!s_pass(flt, v))
            continue;
        info->rows++;
        if (fn)
            fn(arg, v);
    }
    info->sessions = n_seen;
    for (size_t k = 0; k < n_seen && k < PLOT_MAX_TRACES; k++)
        info->session_id[k] = (uint32_t)seen[k];
    if (ferror(f)) {
        snprintf(err, errlen, "%s: read error: %s", path, strerror(errno));
        rc = -1;
    }
done:
    free(line);
    fclose(f);
    return rc;
}
