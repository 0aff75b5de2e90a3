/* trace_sink.c: see trace_sink.h. The CSV back end is trace_csv.c's rows on a FILE, the MCAP
 * one trace_mcap.c; this file chooses, names the temporary file and renames it. */
#include "trace_sink.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "trace_csv.h"
#include "trace_mcap.h"

struct trace_sink {
    trace_sink_opts o;
    trace_format format;
    FILE *f;          /* CSV, or NULL */
    trace_mcap *mcap; /* MCAP, or NULL */
    char *path;       /* the name asked for */
    char *tmp;        /* the name written until close, or NULL (in place) */
    uint64_t rows;
    int failed; /* a sample or session the back end refused (MCAP: a channel too many) */
};

trace_format trace_sink_format_of(const char *path, trace_format f)
{
    if (f != TRACE_FORMAT_AUTO)
        return f;
    size_t n = path ? strlen(path) : 0;
    return n > 5 && strcmp(path + n - 5, ".mcap") == 0 ? TRACE_FORMAT_MCAP : TRACE_FORMAT_CSV;
}

static char *s_dup(const char *a, const char *b)
{
    size_t na = strlen(a), nb = strlen(b);
    char *p = malloc(na + nb + 1);
    if (p) {
        memcpy(p, a, na);
        memcpy(p + na, b, nb + 1);
    }
    return p;
}

static void s_free(trace_sink *s)
{
    free(s->path);
    free(s->tmp);
    free(s);
}

/* The CSV back end: the file (or stdout) and its header. */
static int s_open_csv(trace_sink *s, const char *name, char *err, size_t errlen)
{
    int out = strcmp(s->path, "-") == 0;
    s->f = out ? stdout : fopen(name, "w");
    if (!s->f) {
        snprintf(err, errlen, "%s %s: %s", s->o.flag, s->path, strerror(errno));
        return -1;
    }
    if (!out)
        setvbuf(s->f, NULL, _IOFBF, 1 << 16);
    if (s->o.session_column)
        fputs("session,", s->f);
    if (s->o.seq_column)
        fputs("seq,", s->f);
    trace_csv_header(s->f, s->o.units);
    return 0;
}

static int s_open_mcap(trace_sink *s, const char *name, char *err, size_t errlen)
{
    if (strcmp(s->path, "-") == 0) {
        snprintf(err, errlen, "%s -: MCAP is written to a file, not to stdout", s->o.flag);
        return -1;
    }
    char why[300] = "";
    s->mcap = trace_mcap_new(name, why, sizeof why);
    if (!s->mcap) { /* why is "NAME: reason": say the name asked for, not the temporary one */
        size_t n = strlen(name);
        const char *reason = strncmp(why, name, n) == 0 && why[n] == ':' ? why + n + 2 : why;
        snprintf(err, errlen, "%s %s: %s", s->o.flag, s->path, reason);
        return -1;
    }
    return 0;
}

trace_sink *trace_sink_open(const char *path, const trace_sink_opts *o, char *err, size_t errlen)
{
    trace_sink *s = calloc(1, sizeof *s);
    if (s) {
        s->o = *o;
        s->path = s_dup(path, "");
    }
    if (!s || !s->path) {
        snprintf(err, errlen, "%s %s: out of memory", o->flag, path);
        if (s)
            s_free(s);
        return NULL;
    }
    if (!s->o.flag)
        s->o.flag = "";
    s->format = trace_sink_format_of(path, o->format);
    struct stat st;
    int special = stat(path, &st) == 0 && !S_ISREG(st.st_mode); /* /dev/null, a FIFO */
    if (!o->live && !special && strcmp(path, "-") != 0 && !(s->tmp = s_dup(path, ".part"))) {
        snprintf(err, errlen, "%s %s: out of memory", s->o.flag, path);
        s_free(s);
        return NULL;
    }
    const char *name = s->tmp ? s->tmp : path;
    int rc = s->format == TRACE_FORMAT_MCAP ? s_open_mcap(s, name, err, errlen)
                                            : s_open_csv(s, name, err, errlen);
    if (rc != 0) {
        s_free(s);
        return NULL;
    }
    return s;
}

int trace_sink_session(trace_sink *s, const lugre_session_detail *d)
{
    if (!s->mcap)
        return 0;
    if (trace_mcap_session(s->mcap, d) != 0) {
        s->failed = 1;
        return -1;
    }
    return 0;
}

int trace_sink_samples(trace_sink *s, uint32_t session, const lugre_sample *x, size_t n)
{
    if (s->mcap) {
        if (trace_mcap_samples(s->mcap, session, x, n) != 0) {
            s->failed = 1;
            return -1;
        }
        s->rows += n;
        return 0;
    }
    for (size_t i = 0; i < n; i++) {
        if (s->o.session_column)
            fprintf(s->f, "%u,", (unsigned)session);
        if (s->o.seq_column)
            fprintf(s->f, "%llu,", (unsigned long long)x[i].seq);
        trace_csv_row(s->f, &x[i]);
    }
    s->rows += n;
    return ferror(s->f) ? -1 : 0;
}

void trace_sink_flush(trace_sink *s)
{
    if (s->f)
        fflush(s->f);
}

uint64_t trace_sink_rows(const trace_sink *s)
{
    return s->rows;
}

trace_format trace_sink_format(const trace_sink *s)
{
    return s->format;
}

int trace_sink_atomic(const trace_sink *s)
{
    return s->tmp != NULL;
}

/* Closes the back end; -1 with err when a write failed. */
static int s_finish(trace_sink *s, char *err, size_t errlen)
{
    if (s->mcap) {
        char why[200] = "";
        if (trace_mcap_close(&s->mcap, why, sizeof why) != 0) {
            snprintf(err, errlen, "%s %s: writing failed: %s", s->o.flag, s->path, why);
            return -1;
        }
        if (s->failed) {
            snprintf(err, errlen, "%s %s: writing failed: a session's channel could not be added",
                     s->o.flag, s->path);
            return -1;
        }
        return 0;
    }
    /* any write that failed, not only the last flush: a full disk loses no row quietly */
    return trace_csv_close(s->f, s->o.flag, s->path, err, errlen);
}

int trace_sink_close(trace_sink **sp, int keep, char *err, size_t errlen)
{
    if (!sp || !*sp)
        return 0;
    trace_sink *s = *sp;
    *sp = NULL;
    int rc = s_finish(s, err, errlen);
    if (s->tmp && rc == 0 && keep && rename(s->tmp, s->path) != 0) {
        snprintf(err, errlen, "%s %s: %s", s->o.flag, s->path, strerror(errno));
        rc = -1;
    }
    if (s->tmp && (rc != 0 || !keep))
        unlink(s->tmp);
    s_free(s);
    return rc;
}
