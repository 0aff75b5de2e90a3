/* stations.h: the dwell controller's --stations list, "x1:dwell1,x2:dwell2,...". */
#ifndef LUGRI_STATIONS_H
#define LUGRI_STATIONS_H

#include <stddef.h>

#include "dwell_law.h"

#define CTL_MAX_STATIONS 256

/* Parses text into st (room for cap stations); *n receives the count. 0, or -1 with a reason
 * in err: an empty list, a missing ':', a number that does not parse or is not finite, a
 * negative dwell, more than cap stations. */
int ctl_stations_parse(const char *text, dwell_station *st, size_t cap, size_t *n, char *err,
                       size_t errlen);

#endif
