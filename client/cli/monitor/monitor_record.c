/* monitor_record.c: `lugre monitor --record FILE`: every delivered sample, in the order the
 * subscriber hands them over (per session: sequence order, gaps filled), through the trace
 * sink (trace_sink.h): CSV rows as the shortest text that reads back to the same doubles as
 * the trace a controller wrote, or, for FILE.mcap, lugre.v1.Sample messages in MCAP. The file
 * is written in place (live), so that it can be followed while the monitor runs. */
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "monitor.h"
#include "trace_sink.h"

struct mon_record {
    trace_sink *sink;
    char path[512];
};

int mon_record_open(mon_record **out, const char *path, int with_session, int units, char *err,
                    size_t errlen)
{
    *out = NULL;
    mon_record *r = calloc(1, sizeof *r);
    if (!r) {
        snprintf(err, errlen, "out of memory");
        return LUGRE_ENOMEM;
    }
    trace_sink_opts so = {
        .flag = "--record", .units = units, .session_column = with_session, .live = 1};
    r->sink = trace_sink_open(path, &so, err, errlen);
    if (!r->sink) {
        free(r);
        return LUGRE_EIO;
    }
    snprintf(r->path, sizeof r->path, "%s", path);
    *out = r;
    return LUGRE_OK;
}

void mon_record_session(mon_record *r, const lugre_session_detail *d)
{
    trace_sink_session(r->sink, d);
}

void mon_record_samples(mon_record *r, uint32_t session, const lugre_sample *s, size_t n)
{
    trace_sink_samples(r->sink, session, s, n); /* a failed write: the close says so */
}

void mon_record_flush(mon_record *r)
{
    trace_sink_flush(r->sink);
}

uint64_t mon_record_rows(const mon_record *r)
{
    return trace_sink_rows(r->sink);
}

const char *mon_record_path(const mon_record *r)
{
    return r->path;
}

int mon_record_close(mon_record **rp, char *err, size_t errlen)
{
    if (!rp || !*rp)
        return 0;
    int rc = trace_sink_close(&(*rp)->sink, 1, err, errlen);
    free(*rp);
    *rp = NULL;
    return rc;
}
