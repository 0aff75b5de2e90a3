/* stations.c: see stations.h. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "stations.h"

/* One number ending at one of the characters in `ends` (or the end of the text). */
static int s_number(const char **p, const char *ends, double *out)
{
    char *end = NULL;
    errno = 0;
    double v = strtod(*p, &end);
    if (end == *p || errno == ERANGE || !isfinite(v))
        return -1;
    if (*end && !strchr(ends, *end))
        return -1;
    *out = v;
    *p = end;
    return 0;
}

int ctl_stations_parse(const char *text, dwell_station *st, size_t cap, size_t *n, char *err,
                       size_t errlen)
{
    *n = 0;
    const char *p = text;
    if (!p || !*p) {
        snprintf(err, errlen, "the station list is empty (want x1:dwell1,x2:dwell2,...)");
        return -1;
    }
    for (;;) {
        if (*n == cap) {
            snprintf(err, errlen, "more than %zu stations", cap);
            return -1;
        }
        dwell_station s;
        const char *item = p;
        if (s_number(&p, ":", &s.x) != 0 || *p != ':') {
            snprintf(err, errlen, "station %zu '%.*s': want POSITION:DWELL, e.g. 0.5:2", *n + 1,
                     (int)strcspn(item, ","), item);
            return -1;
        }
        p++;
        if (s_number(&p, ",", &s.dwell) != 0 || s.dwell < 0) {
            snprintf(err, errlen, "station %zu '%.*s': the dwell time must be a number >= 0 [s]",
                     *n + 1, (int)strcspn(item, ","), item);
            return -1;
        }
        st[(*n)++] = s;
        if (!*p)
            return 0;
        p++; /* ',' */
    }
}
