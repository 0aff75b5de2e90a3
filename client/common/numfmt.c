/* numfmt.c: see numfmt.h. */
#include "numfmt.h"

char *num_format(char *buf, size_t len, double v)
{
    snprintf(buf, len, "%.17g", v);
    return buf;
}

void num_put(FILE *f, double v)
{
    char b[40];
    fputs(num_format(b, sizeof b, v), f);
}
