/* cmd_trace.c: `lugre trace` (samples from a session's ring buffer with ReadTrace) and
 * `lugre watch` (the live stream through the subscriber, gaps filled from the ring), both
 * written through the trace sink (trace_sink.h): CSV on stdout, or --out FILE, FILE.mcap an
 * MCAP recording. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "clock.h"
#include "trace_sink.h"

#define S_CHUNK 4096u

#define S_UNITS_HELP "the header with units: t[s],x[m],v[m/s],z[m],l[m],F[N],vp[m/s],u[N]"
#define S_OUT_HELP   "write to FILE instead of stdout; FILE.mcap: an MCAP recording (lugre.v1.Sample)"

/* What trace and watch were asked for. */
typedef struct s_args {
    uint64_t from, count, idle_ms;
    int seq, units, has_from;
    const char *out; /* NULL: stdout */
} s_args;

/* Opens --out (stdout without it) for session id; MCAP gets the session's metadata from d,
 * which may be NULL for CSV. NULL after saying why on stderr. */
static trace_sink *s_open(const char *cmd, const s_args *a, int live, const lugre_session_detail *d)
{
    char err[600];
    trace_sink_opts so = {.flag = "--out", .units = a->units, .seq_column = a->seq, .live = live};
    trace_sink *sink = trace_sink_open(a->out ? a->out : "-", &so, err, sizeof err);
    if (!sink) {
        fprintf(stderr, "lugre %s: %s\n", cmd, err);
        return NULL;
    }
    if (d && trace_sink_session(sink, d) != 0) {
        trace_sink_close(&sink, 0, err, sizeof err); /* says why */
        fprintf(stderr, "lugre %s: %s\n", cmd, err);
        return NULL;
    }
    return sink;
}

/* Closes the sink: keep it when rc is fine; a write that failed turns rc into a failure. */
static int s_close(const char *cmd, trace_sink **sink, int rc)
{
    char err[600];
    if (trace_sink_close(sink, rc == CLI_EXIT_OK, err, sizeof err) != 0 && rc == CLI_EXIT_OK) {
        fprintf(stderr, "lugre %s: %s\n", cmd, err); /* any write that failed, stdout's too */
        rc = CLI_EXIT_FAIL;
    }
    return rc;
}

static int s_is_mcap(const s_args *a)
{
    return a->out && trace_sink_format_of(a->out, TRACE_FORMAT_AUTO) == TRACE_FORMAT_MCAP;
}

/* ---- trace ------------------------------------------------------------------------------ */

/* ReadTrace in chunks from a->from (the oldest kept without --from) into sink; the samples
 * that were no longer in the ring counted in *lost. */
static int s_read_all(lugri_cli *cli, const s_args *a, uint32_t id, trace_sink *sink,
                      uint64_t *lost)
{
    lugre_sample *buf = malloc(S_CHUNK * sizeof *buf);
    if (!buf) {
        fprintf(stderr, "lugre trace: out of memory\n");
        return CLI_EXIT_FAIL;
    }
    uint64_t next = a->from, done = 0;
    int first = !a->has_from, rc = CLI_EXIT_OK;
    for (;;) {
        lugre_trace tr = {.samples = buf, .cap = S_CHUNK};
        uint32_t want = S_CHUNK;
        if (a->count && a->count - done < want)
            want = (uint32_t)(a->count - done);
        if (want == 0)
            break;
        int e = lugre_client_read_trace(cli->client, id, next, want, &tr);
        if (e != LUGRE_OK) {
            rc = cli_fail(cli, "trace", "read trace", e);
            break;
        }
        if (first) { /* from the oldest: what lies before it is not lost, just not asked for */
            first = 0;
            if (tr.first_seq > next)
                next = tr.first_seq;
        }
        *lost += tr.first_seq > next ? tr.first_seq - next : 0;
        if (trace_sink_samples(sink, id, buf, tr.n) != 0 || tr.n == 0)
            break; /* a failed write: the close tells why */
        done += tr.n;
        next = tr.first_seq + tr.n;
    }
    free(buf);
    return rc;
}

int cmd_trace(lugri_cli *cli, int argc, char **argv)
{
    s_args a = {0};
    opt_row opts[] = {
        {ROW_UINT("from", &a.from, "SEQ", "first sequence number (default: the oldest kept)")},
        {ROW_FLAG("units", &a.units, S_UNITS_HELP)},
        {ROW_UINT("count", &a.count, "N", "at most this many samples (default: all kept)")},
        {ROW_FLAG("seq", &a.seq, "add a first column with the sequence number")},
        {ROW_STR("out", &a.out, "FILE", S_OUT_HELP)},
        OPT_ROW_END};
    opt_spec spec =
        CLI_SPEC("lugre trace", "ID",
                 "Prints samples from the session's trace ring buffer as CSV "
                 "(t,x,v,z,l,F,vp,u; numbers that read back to the same double), or records "
                 "them as MCAP with --out FILE.mcap.",
                 1, 1);
    uint32_t id = 0;
    int rc = cli_begin_session(cli, &spec, opts, argc, argv, &id);
    if (rc >= 0)
        return rc;
    a.has_from = opt_given(opts, "from");
    lugre_session_detail d;
    if (s_is_mcap(&a)) {
        int e = lugre_client_get(cli->client, id, &d);
        if (e != LUGRE_OK)
            return cli_fail(cli, "trace", "get", e);
    }
    trace_sink *sink = s_open("trace", &a, 0, s_is_mcap(&a) ? &d : NULL);
    if (!sink)
        return CLI_EXIT_FAIL;
    uint64_t lost = 0;
    rc = s_close("trace", &sink, s_read_all(cli, &a, id, sink, &lost));
    if (lost)
        fprintf(stderr, "lugre trace: %llu samples were no longer in the ring\n",
                (unsigned long long)lost);
    return rc;
}

/* ---- watch ------------------------------------------------------------------------------ */

typedef struct s_watch {
    trace_sink *sink;
    uint64_t got, max;
} s_watch;

static void s_on_samples(void *arg, uint32_t id, const lugre_sample *s, size_t n)
{
    s_watch *w = arg;
    if (w->max && n > w->max - w->got)
        n = (size_t)(w->max - w->got);
    trace_sink_samples(w->sink, id, s, n); /* a failed write: the close tells why */
    w->got += n;
    trace_sink_flush(w->sink);
}

static void s_on_gap(void *arg, uint32_t id, uint64_t from, uint64_t to, uint64_t lost)
{
    (void)arg;
    fprintf(stderr, "lugre watch: session %u: gap [%llu, %llu), %llu lost\n", (unsigned)id,
            (unsigned long long)from, (unsigned long long)to, (unsigned long long)lost);
}

/* Polls until --count samples came or --idle passed without any; reads the ring's end when
 * the stream is quiet. */
static int s_follow(lugri_cli *cli, const s_args *a, uint32_t id, lugre_subscriber *sub,
                    const s_watch *w)
{
    double last = lugri_mono_s(), last_read = last;
    uint64_t seen = w->got;
    while (!a->count || w->got < a->count) {
        int e = lugre_subscriber_poll(sub, 100);
        if (e < 0) {
            fprintf(stderr, "lugre watch: %s\n", lugre_strerror(e));
            return CLI_EXIT_FAIL;
        }
        double now = lugri_mono_s();
        if (w->got != seen) {
            seen = w->got;
            last = last_read = now;
            continue;
        }
        if (a->idle_ms && (now - last) * 1000.0 >= (double)a->idle_ms)
            break;
        /* A gap shows only when a later batch comes: samples published before the SUB had
         * joined, with nothing after them, would wait for ever. When the stream is quiet,
         * read the ring's end (twice a second at most). */
        if (now - last_read >= 0.5) {
            last_read = now;
            if ((e = lugre_subscriber_catch_up(sub, id)) != LUGRE_OK)
                return cli_fail(cli, "watch", "read trace", e);
        }
    }
    return CLI_EXIT_OK;
}

/* Subscribes to session id from a->from (now without --from), opens the output once
 * subscribed, and follows; returns the exit code. */
static int s_watch_run(lugri_cli *cli, const s_args *a, uint32_t id, const char *ep)
{
    lugre_session_detail d;
    if (!a->has_from || s_is_mcap(a)) {
        int e = lugre_client_get(cli->client, id, &d);
        if (e != LUGRE_OK)
            return cli_fail(cli, "watch", "get", e);
    }
    s_watch w = {NULL, 0, a->count};
    lugre_subscriber_handler h = {.samples = s_on_samples, .gap = s_on_gap, .arg = &w};
    lugre_subscriber *sub = NULL;
    int e = lugre_subscriber_new(&sub, ep, cli->client, &h, cli->ctx);
    if (e == LUGRE_OK)
        e = lugre_subscriber_add(sub, id, a->has_from ? a->from : d.counters.next_seq);
    if (e != LUGRE_OK) {
        lugre_subscriber_destroy(&sub);
        fprintf(stderr, "lugre watch: --stream '%s': %s\n", ep, lugre_strerror(e));
        return CLI_EXIT_FAIL;
    }
    /* live: a reader of the pipe or the file sees at once that it is following */
    if (!(w.sink = s_open("watch", a, 1, s_is_mcap(a) ? &d : NULL))) {
        lugre_subscriber_destroy(&sub);
        return CLI_EXIT_FAIL;
    }
    trace_sink_flush(w.sink);
    if (a->has_from)
        lugre_subscriber_catch_up(sub, id);
    int rc = s_follow(cli, a, id, sub, &w);
    lugre_subscriber_destroy(&sub);
    return s_close("watch", &w.sink, rc);
}

int cmd_watch(lugri_cli *cli, int argc, char **argv)
{
    s_args a = {0};
    opt_row opts[] = {
        {ROW_FLAG("units", &a.units, S_UNITS_HELP)},
        {ROW_UINT("from", &a.from, "SEQ",
                  "start at this sequence number, read back from the ring (default: now)")},
        {ROW_UINT("count", &a.count, "N", "stop after this many samples")},
        {ROW_UINT("idle", &a.idle_ms, "MS", "stop after this long without samples")},
        {ROW_FLAG("seq", &a.seq, "add a first column with the sequence number")},
        {ROW_STR("out", &a.out, "FILE", S_OUT_HELP)},
        OPT_ROW_END};
    opt_spec spec =
        CLI_SPEC("lugre watch", "ID",
                 "Follows a streaming session and prints its samples as CSV, in order, or "
                 "records them with --out FILE (FILE.mcap: MCAP); a gap in the stream is filled "
                 "from the ring buffer (and reported on stderr).",
                 1, 1);
    uint32_t id = 0;
    int rc = cli_parse_session_cmd(&spec, opts, argc, argv, &id);
    if (rc < 0)
        rc = cli_need_server(cli, "watch");
    if (rc >= 0)
        return rc;
    if ((rc = cli_connect(cli, "watch")) != CLI_EXIT_OK)
        return rc;
    a.has_from = opt_given(opts, "from");
    const char *ep = cli_stream_endpoint(cli);
    if (!ep) {
        fprintf(stderr, "lugre watch: the server named no stream endpoint; give --stream EP\n");
        return CLI_EXIT_FAIL;
    }
    return s_watch_run(cli, &a, id, ep);
}
