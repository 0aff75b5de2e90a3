/* trace_csv.c: see trace_csv.h. */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "numfmt.h"
#include "trace_csv.h"

const char *const trace_csv_cols[TRACE_CSV_NCOLS] = {"t", "x", "v", "z", "l", "F", "vp", "u"};
const char *const trace_csv_units[TRACE_CSV_NCOLS] = {"s", "m", "m/s", "m", "m", "N", "m/s", "N"};

void trace_csv_header(FILE *f, int units)
{
    for (int i = 0; i < TRACE_CSV_NCOLS; i++)
        if (units)
            fprintf(f, "%s%s[%s]", i ? "," : "", trace_csv_cols[i], trace_csv_units[i]);
        else
            fprintf(f, "%s%s", i ? "," : "", trace_csv_cols[i]);
    fputc('\n', f);
}

void trace_csv_num(FILE *f, double v)
{
    if (!isnan(v))
        num_put(f, v);
}

void trace_csv_row(FILE *f, const lugre_sample *s)
{
    const double v[TRACE_CSV_NCOLS] = {s->t, s->x, s->v, s->z, s->l, s->F, s->vp, s->u};
    for (int i = 0; i < TRACE_CSV_NCOLS; i++) {
        if (i)
            fputc(',', f);
        num_put(f, v[i]);
    }
    fputc('\n', f);
}

FILE *trace_csv_open(const char *flag, const char *path, int units, char *err, size_t errlen)
{
    FILE *f = strcmp(path, "-") == 0 ? stdout : fopen(path, "w");
    if (!f) {
        snprintf(err, errlen, "%s %s: %s", flag, path, strerror(errno));
        return NULL;
    }
    trace_csv_header(f, units);
    return f;
}

int trace_csv_close(FILE *f, const char *flag, const char *path, char *err, size_t errlen)
{
    int bad = ferror(f) != 0;
    if (f == stdout)
        bad |= fflush(f) != 0;
    else
        bad |= fclose(f) != 0;
    if (bad) {
        snprintf(err, errlen, "%s %s: writing failed: %s", flag, path, strerror(errno));
        return -1;
    }
    return 0;
}
