/* trace_csv.h: the one trace CSV writer (the lugre commands, the monitor's recording, the
 * controllers): header t,x,v,z,l,F,vp,u (F the friction force) and one row per sample, numbers
 * as text that reads back to the same doubles, so two recordings compare sample for sample. */
#ifndef LUGRI_COMMON_TRACE_CSV_H
#define LUGRI_COMMON_TRACE_CSV_H

#include <stddef.h>
#include <stdio.h>

#include "lugre/client.h"

/* The column names, in order, and their units. */
#define TRACE_CSV_NCOLS 8
extern const char *const trace_csv_cols[TRACE_CSV_NCOLS];
extern const char *const trace_csv_units[TRACE_CSV_NCOLS];

/* The header line; with units each name carries its unit: t[s],x[m],v[m/s],...,F[N],... */
void trace_csv_header(FILE *f, int units);
void trace_csv_row(FILE *f, const lugre_sample *s);
/* A CSV number; empty for NaN. */
void trace_csv_num(FILE *f, double v);

/* Opens path for writing ("-" is stdout) and writes the header; NULL with "FLAG PATH: why" in
 * err on failure (flag: the option that named the file, e.g. "--csv"). */
FILE *trace_csv_open(const char *flag, const char *path, int units, char *err, size_t errlen);
/* Flushes and closes (stdout is only flushed); -1 with err when a write failed. */
int trace_csv_close(FILE *f, const char *flag, const char *path, char *err, size_t errlen);

#endif
