/* monitor_record.c: `lugre monitor --record FILE`: every delivered sample as a CSV row, in the
 * order the subscriber hands them over (per session: sequence order, gaps filled), as the
 * shortest text that reads back to the same doubles as the trace a controller wrote; or, for
 * a FILE ending in .mcap, as lugre.v1.Sample messages in an MCAP file (trace_mcap.h). */
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "monitor.h"
#include "trace_mcap.h"

struct mon_record {
    FILE *f;          /* CSV, or NULL */
    trace_mcap *mcap; /* MCAP, or NULL */
    int own;          /* 0 for stdout */
    int with_session;
    uint64_t rows;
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
    size_t len = strlen(path);
    if (len > 5 && strcmp(path + len - 5, ".mcap") == 0) {
        r->mcap = trace_mcap_new(path, err, errlen);
        if (!r->mcap) {
            free(r);
            return LUGRE_EIO;
        }
        snprintf(r->path, sizeof r->path, "%s", path);
        *out = r;
        return LUGRE_OK;
    }
    r->own = strcmp(path, "-") != 0;
    r->f = r->own ? fopen(path, "w") : stdout;
    if (!r->f) {
        snprintf(err, errlen, "--record %s: %s", path, strerror(errno));
        free(r);
        return LUGRE_EIO;
    }
    setvbuf(r->f, NULL, _IOFBF, 1 << 16);
    r->with_session = with_session;
    snprintf(r->path, sizeof r->path, "%s", path);
    if (with_session)
        fputs("session,", r->f);
    cli_csv_trace_header(r->f, units);
    *out = r;
    return LUGRE_OK;
}

void mon_record_session(mon_record *r, const lugre_session_detail *d)
{
    if (r->mcap)
        trace_mcap_session(r->mcap, d);
}

void mon_record_samples(mon_record *r, uint32_t session, const lugre_sample *s, size_t n)
{
    if (r->mcap) {
        if (trace_mcap_samples(r->mcap, session, s, n) == 0)
            r->rows += n;
        return;
    }
    for (size_t i = 0; i < n; i++) {
        if (r->with_session)
            fprintf(r->f, "%u,", (unsigned)session);
        cli_csv_trace_row(r->f, &s[i]);
    }
    r->rows += n;
}

void mon_record_flush(mon_record *r)
{
    if (r->f)
        fflush(r->f);
}

uint64_t mon_record_rows(const mon_record *r)
{
    return r->rows;
}

const char *mon_record_path(const mon_record *r)
{
    return r->path;
}

int mon_record_close(mon_record **rp, char *err, size_t errlen)
{
    if (!rp || !*rp)
        return 0;
    mon_record *r = *rp;
    if (r->mcap) {
        char why[200] = "";
        int rc = trace_mcap_close(&r->mcap, why, sizeof why);
        if (rc != 0)
            snprintf(err, errlen, "--record %s: writing failed: %s", r->path, why);
        free(r);
        *rp = NULL;
        return rc;
    }
    int bad = ferror(r->f) != 0;
    bad |= r->own ? fclose(r->f) != 0 : fflush(r->f) != 0;
    if (bad)
        snprintf(err, errlen, "--record %s: writing failed: %s", r->path, strerror(errno));
    free(r);
    *rp = NULL;
    return bad ? -1 : 0;
}
