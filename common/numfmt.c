/* numfmt.c: see numfmt.h. */
#include <stdlib.h>

#include "numfmt.h"

char *num_format(char *buf, size_t len, double v)
{
    /* %.17g always reads back; shorter is nicer to read (0.2, not 0.20000000000000001) */
    for (int p = 15; p < 17; p++) {
        snprintf(buf, len, "%.*g", p, v);
        if (strtod(buf, NULL) == v)
            return buf;
    }
    snprintf(buf, len, "%.17g", v);
    return buf;
}

void num_put(FILE *f, double v)
{
    char b[NUM_BUF];
    fputs(num_format(b, sizeof b, v), f);
}
