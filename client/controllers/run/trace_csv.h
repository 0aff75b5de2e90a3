/* trace_csv.h: the trace a controller saw, as CSV: header t,x,v,z,l,F,vp,u and one row per
 * step, numbers with 17 significant digits so that a row reads back to the same doubles (the
 * monitor's recording of the same session can be compared sample for sample). */
#ifndef LUGRE_TRACE_CSV_H
#define LUGRE_TRACE_CSV_H

#include <stddef.h>
#include <stdio.h>

#include "lugre/client.h"

/* Opens path for writing ("-" is stdout) and writes the header; NULL with err on failure. */
FILE *ctl_csv_open(const char *path, char *err, size_t errlen);
void ctl_csv_row(FILE *f, const lugre_sample *s);
/* Flushes and closes (stdout is only flushed); -1 with err when a write failed. */
int ctl_csv_close(FILE *f, const char *path, char *err, size_t errlen);

#endif
