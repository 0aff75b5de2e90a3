/* trace_csv.c: see trace_csv.h. */
#include <errno.h>
#include <string.h>

#include "trace_csv.h"

FILE *ctl_csv_open(const char *path, char *err, size_t errlen)
{
    FILE *f = strcmp(path, "-") == 0 ? stdout : fopen(path, "w");
    if (!f) {
        snprintf(err, errlen, "--csv %s: %s", path, strerror(errno));
        return NULL;
    }
    fputs("t,x,v,z,l,F,vp,u\n", f);
    return f;
}

void ctl_csv_row(FILE *f, const lugre_sample *s)
{
    fprintf(f, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", s->t, s->x, s->v, s->z, s->l,
            s->F, s->vp, s->u);
}

int ctl_csv_close(FILE *f, const char *path, char *err, size_t errlen)
{
    int bad = ferror(f) != 0;
    if (f == stdout)
        bad |= fflush(f) != 0;
    else
        bad |= fclose(f) != 0;
    if (bad) {
        snprintf(err, errlen, "--csv %s: writing failed: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}
