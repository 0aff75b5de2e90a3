/* numfmt.c: see numfmt.h. */
#include <float.h>
#include <math.h>
#include <stdlib.h>

#include "numfmt.h"

char *num_format(char *buf, size_t len, double v)
{
    if (!isfinite(v)) { /* inf, -inf, nan: as printf says them (the JSON writer says null) */
        snprintf(buf, len, "%g", v);
        return buf;
    }
    /* The fewest digits that read back: a normal double's form of up to 15 digits is what
     * %.15g prints (DBL_DIG), so its search starts there; a subnormal carries fewer bits and
     * may need fewer digits than %.15g gives (5e-324, not 4.94065645841247e-324). %.17g always
     * reads back. */
    int p = v != 0 && fabs(v) < DBL_MIN ? 1 : DBL_DIG;
    for (; p < 17; p++) {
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
