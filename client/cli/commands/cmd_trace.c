/* cmd_trace.c: `lugre trace` (samples from a session's ring buffer with ReadTrace, as CSV or,
 * with --out FILE.mcap, as an MCAP recording) and
 * `lugre watch` (the live stream through the subscriber, gaps filled from the ring). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "clock.h"
#include "trace_mcap.h"

#define S_CHUNK 4096u

static void s_row(FILE *f, const lugre_sample *s, int seq)
{
    if (seq)
        fprintf(f, "%llu,", (unsigned long long)s->seq);
    cli_csv_trace_row(f, s);
}

int cmd_trace(lugri_cli *cli, int argc, char **argv)
{
    uint64_t from = 0, count = 0;
    int seq = 0, units = 0;
    const char *outp = NULL;
    cli_opt opts[] = {
        {ROW_UINT("from", &from, "SEQ", "first sequence number (default: the oldest kept)")},
        {ROW_FLAG("units", &units,
                  "the header with units: t[s],x[m],v[m/s],z[m],l[m],F[N],vp[m/s],u[N]")},
        {ROW_UINT("count", &count, "N", "at most this many samples (default: all kept)")},
        {ROW_FLAG("seq", &seq, "add a first column with the sequence number")},
        {ROW_STR(
            "out", &outp, "FILE",
            "write to FILE instead of stdout; FILE.mcap: an MCAP recording (lugre.v1.Sample)")},
        OPT_ROW_END};
    cli_spec spec =
        CLI_SPEC("lugre trace", "ID",
                 "Prints samples from the session's trace ring buffer as CSV "
                 "(t,x,v,z,l,F,vp,u; numbers that read back to the same double), or records "
                 "them as MCAP with --out FILE.mcap.",
                 1, 1);
    uint32_t id = 0;
    int rc = cli_begin_session(cli, &spec, opts, argc, argv, &id);
    if (rc >= 0)
        return rc;
    char err[256] = "";
    FILE *out = stdout;
    trace_mcap *mc = NULL;
    size_t olen = outp ? strlen(outp) : 0;
    if (olen > 5 && strcmp(outp + olen - 5, ".mcap") == 0) {
        lugre_session_detail d;
        int e = lugre_client_get(cli->client, id, &d);
        if (e != LUGRE_OK)
            return cli_fail(cli, "trace", "get", e);
        mc = trace_mcap_new(outp, err, sizeof err);
        if (!mc) {
            fprintf(stderr, "lugre trace: --out %s\n", err);
            return CLI_EXIT_FAIL;
        }
        if (trace_mcap_session(mc, &d) != 0) {
            trace_mcap_close(&mc, err, sizeof err); /* says why */
            fprintf(stderr, "lugre trace: --out %s: %s\n", outp, err);
            return CLI_EXIT_FAIL;
        }
        out = NULL;
    } else if (outp && strcmp(outp, "-") != 0 && !(out = fopen(outp, "w"))) {
        fprintf(stderr, "lugre trace: --out %s: %s\n", outp, strerror(errno));
        return CLI_EXIT_FAIL;
    }
    lugre_sample *buf = malloc(S_CHUNK * sizeof *buf);
    if (!buf) {
        fprintf(stderr, "lugre trace: out of memory\n");
        trace_mcap_close(&mc, err, sizeof err);
        return CLI_EXIT_FAIL;
    }
    if (out) {
        if (seq)
            fputs("seq,", out);
        cli_csv_trace_header(out, units);
    }
    uint64_t next = from, done = 0, lost = 0;
    int first = !opt_given(opts, "from");
    for (;;) {
        lugre_trace tr;
        memset(&tr, 0, sizeof tr);
        tr.samples = buf;
        tr.cap = S_CHUNK;
        uint32_t want = S_CHUNK;
        if (count && count - done < want)
            want = (uint32_t)(count - done);
        if (want == 0)
            break;
        int e = lugre_client_read_trace(cli->client, id, next, want, &tr);
        if (e != LUGRE_OK) {
            free(buf);
            trace_mcap_close(&mc, err, sizeof err);
            if (out && out != stdout)
                fclose(out);
            return cli_fail(cli, "trace", "read trace", e);
        }
        if (first) {
            /* From the oldest: what lies before it is not lost, just not asked for. */
            first = 0;
            if (tr.first_seq > next)
                next = tr.first_seq;
        }
        lost += tr.first_seq > next ? tr.first_seq - next : 0;
        if (mc && trace_mcap_samples(mc, id, buf, tr.n) != 0)
            break; /* the close below tells why */
        for (size_t i = 0; out && i < tr.n; i++)
            s_row(out, &buf[i], seq);
        done += tr.n;
        if (tr.n == 0)
            break;
        next = tr.first_seq + tr.n;
    }
    free(buf);
    rc = CLI_EXIT_OK;
    if (mc && trace_mcap_close(&mc, err, sizeof err) != 0) {
        fprintf(stderr, "lugre trace: --out %s: %s\n", outp, err);
        rc = CLI_EXIT_FAIL;
    }
    if (out && trace_csv_close(out, "--out", outp ? outp : "-", err, sizeof err) != 0) {
        fprintf(stderr, "lugre trace: %s\n", err); /* any write that failed, stdout's too */
        rc = CLI_EXIT_FAIL;
    }
    if (lost)
        fprintf(stderr, "lugre trace: %llu samples were no longer in the ring\n",
                (unsigned long long)lost);
    return rc;
}

/* ---- watch ------------------------------------------------------------------------------ */

typedef struct s_watch {
    FILE *f;
    int seq;
    uint64_t got, max;
} s_watch;

static void s_on_samples(void *arg, uint32_t id, const lugre_sample *s, size_t n)
{
    (void)id;
    s_watch *w = arg;
    for (size_t i = 0; i < n && (!w->max || w->got < w->max); i++, w->got++)
        s_row(w->f, &s[i], w->seq);
    fflush(w->f);
}

static void s_on_gap(void *arg, uint32_t id, uint64_t from, uint64_t to, uint64_t lost)
{
    (void)arg;
    fprintf(stderr, "lugre watch: session %u: gap [%llu, %llu), %llu lost\n", (unsigned)id,
            (unsigned long long)from, (unsigned long long)to, (unsigned long long)lost);
}

int cmd_watch(lugri_cli *cli, int argc, char **argv)
{
    uint64_t from = 0, count = 0, idle_ms = 0;
    int seq = 0, units = 0;
    cli_opt opts[] = {
        {ROW_FLAG("units", &units,
                  "the header with units: t[s],x[m],v[m/s],z[m],l[m],F[N],vp[m/s],u[N]")},
        {ROW_UINT("from", &from, "SEQ",
                  "start at this sequence number, read back from the ring (default: now)")},
        {ROW_UINT("count", &count, "N", "stop after this many samples")},
        {ROW_UINT("idle", &idle_ms, "MS", "stop after this long without samples")},
        {ROW_FLAG("seq", &seq, "add a first column with the sequence number")},
        OPT_ROW_END};
    cli_spec spec =
        CLI_SPEC("lugre watch", "ID",
                 "Follows a streaming session and prints its samples as CSV, in order; a "
                 "gap in the stream is filled from the ring buffer (and reported on stderr).",
                 1, 1);
    uint32_t id = 0;
    int rc = cli_parse_session_cmd(&spec, opts, argc, argv, &id);
    if (rc < 0)
        rc = cli_need_server(cli, "watch");
    if (rc >= 0)
        return rc;
    if ((rc = cli_connect(cli, "watch")) != CLI_EXIT_OK)
        return rc;
    const char *ep = cli_stream_endpoint(cli);
    if (!ep) {
        fprintf(stderr, "lugre watch: the server named no stream endpoint; give --stream EP\n");
        return CLI_EXIT_FAIL;
    }
    if (!opt_given(opts, "from")) {
        lugre_session_detail d;
        int e = lugre_client_get(cli->client, id, &d);
        if (e != LUGRE_OK)
            return cli_fail(cli, "watch", "get", e);
        from = d.counters.next_seq;
    }
    s_watch w = {stdout, seq, 0, count};
    lugre_subscriber_handler h = {.samples = s_on_samples, .gap = s_on_gap, .arg = &w};
    lugre_subscriber *sub = NULL;
    int e = lugre_subscriber_new(&sub, ep, cli->client, &h, cli->ctx);
    if (e == LUGRE_OK)
        e = lugre_subscriber_add(sub, id, from);
    if (e != LUGRE_OK) {
        lugre_subscriber_destroy(&sub);
        fprintf(stderr, "lugre watch: --stream '%s': %s\n", ep, lugre_strerror(e));
        return CLI_EXIT_FAIL;
    }
    if (seq)
        fputs("seq,", stdout);
    cli_csv_trace_header(stdout, units);
    fflush(stdout); /* a reader through a pipe or a file sees that it is following */
    if (opt_given(opts, "from"))
        lugre_subscriber_catch_up(sub, id);
    double last = lugri_mono_s(), last_read = last;
    uint64_t seen = w.got;
    while (!count || w.got < count) {
        e = lugre_subscriber_poll(sub, 100);
        if (e < 0) {
            fprintf(stderr, "lugre watch: %s\n", lugre_strerror(e));
            rc = CLI_EXIT_FAIL;
            break;
        }
        double now = lugri_mono_s();
        if (w.got != seen) {
            seen = w.got;
            last = last_read = now;
            continue;
        }
        if (idle_ms && (now - last) * 1000.0 >= (double)idle_ms)
            break;
        /* A gap shows only when a later batch comes: samples published before the SUB had
         * joined, with nothing after them, would wait for ever. When the stream is quiet,
         * read the ring's end (twice a second at most). */
        if (now - last_read >= 0.5) {
            last_read = now;
            if ((e = lugre_subscriber_catch_up(sub, id)) != LUGRE_OK) {
                rc = cli_fail(cli, "watch", "read trace", e);
                break;
            }
        }
    }
    lugre_subscriber_destroy(&sub);
    return rc;
}
