/* trace_sink.h: the one place a trace is recorded to a file, in either format: CSV
 * (trace_csv.h: header t,x,v,z,l,F,vp,u, one row per sample) or MCAP (trace_mcap.h: one
 * channel of lugre.v1.Sample per session). The format follows the file name (FILE.mcap: MCAP,
 * anything else: CSV) unless the caller names it. Used by `lugre simulate --csv`, `lugre trace
 * --out`, `lugre watch --out`, `lugre monitor --record` and the controllers' --csv.
 *
 * A regular file is written under a temporary name beside it (FILE.part) and renamed over
 * FILE by trace_sink_close, so FILE is whole or absent, never cut mid-row; a recording that
 * is followed while it grows (live) is written in place, and so are files that are not
 * regular (/dev/null, a FIFO) and "-", stdout (CSV only). */
#ifndef LUGRI_TRACE_SINK_H
#define LUGRI_TRACE_SINK_H

#include <stddef.h>
#include <stdint.h>

#include "lugre/client.h"

typedef enum trace_format {
    TRACE_FORMAT_AUTO = 0, /* from the name: .mcap is MCAP, else CSV */
    TRACE_FORMAT_CSV,
    TRACE_FORMAT_MCAP
} trace_format;

typedef struct trace_sink_opts {
    const char *flag;    /* the option that named the file, for messages ("--csv") */
    trace_format format; /* AUTO: from the name */
    int units;           /* CSV: the header with units, t[s],x[m],... */
    int seq_column;      /* CSV: a first column seq, the samples' sequence numbers */
    int session_column;  /* CSV: a first column session, the samples' session id */
    int live;            /* in place, flushed by trace_sink_flush: for readers that follow */
} trace_sink_opts;

typedef struct trace_sink trace_sink;

/* The format path gets: f, or the name's when f is AUTO. */
trace_format trace_sink_format_of(const char *path, trace_format f);

/* Creates the file (CSV: with its header); NULL with "FLAG PATH: why" in err. */
trace_sink *trace_sink_open(const char *path, const trace_sink_opts *o, char *err, size_t errlen);
/* A session's metadata (MCAP: its channel, once; CSV: nothing to write). 0 ok, -1 on failure
 * (trace_sink_close says why). */
int trace_sink_session(trace_sink *s, const lugre_session_detail *d);
/* Samples of a session, in order. 0 ok, -1 on failure (trace_sink_close says why). */
int trace_sink_samples(trace_sink *s, uint32_t session, const lugre_sample *x, size_t n);
/* Hands what is buffered to the file (a live recording, stdout). */
void trace_sink_flush(trace_sink *s);
/* Samples written. */
uint64_t trace_sink_rows(const trace_sink *s);
trace_format trace_sink_format(const trace_sink *s);
/* 1 when the file is written under a temporary name until trace_sink_close. */
int trace_sink_atomic(const trace_sink *s);

/* Finishes the file. keep: rename it into place (0: remove the temporary name, the file is
 * not written). 0 ok, -1 with "FLAG PATH: writing failed: why" (or the rename's error) in err
 * when any write failed; the temporary name is removed then. Destroys *sp (NULL allowed). */
int trace_sink_close(trace_sink **sp, int keep, char *err, size_t errlen);

#endif
