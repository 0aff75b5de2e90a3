/* mex_subscriber.c: the commands of lugre.Subscriber. A subscriber follows one session: its
 * own client (for Hello and for ReadTrace, which fills the gaps the stream leaves, as
 * liblugre-client does) and a SUB socket; the samples delivered between two reads wait in a
 * buffer of the subscriber, in order, each once. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mex_cmds.h"

typedef struct s_sub {
    lugre_client *rpc;
    lugre_subscriber *sub;
    uint32_t session_id;
    lugre_sample *buf; /* delivered since the last read */
    size_t n, cap;
    uint64_t lost;    /* samples of gaps that could not be read back, since the last read */
    uint64_t dropped; /* samples the buffer had no memory for (counted as lost too) */
    char stream[256];
} s_sub;

static void s_on_samples(void *arg, uint32_t session_id, const lugre_sample *s, size_t n)
{
    s_sub *u = arg;
    if (session_id != u->session_id)
        return;
    if (u->n + n > u->cap) {
        size_t cap = u->cap ? u->cap : 1024;
        while (cap < u->n + n)
            cap *= 2;
        lugre_sample *b = realloc(u->buf, cap * sizeof *b);
        if (!b) {
            u->dropped += n;
            u->lost += n;
            return;
        }
        u->buf = b;
        u->cap = cap;
    }
    memcpy(u->buf + u->n, s, n * sizeof *s);
    u->n += n;
}

static void s_on_gap(void *arg, uint32_t session_id, uint64_t from, uint64_t to, uint64_t lost)
{
    s_sub *u = arg;
    (void)from;
    (void)to;
    if (session_id == u->session_id)
        u->lost += lost;
}

static void s_destroy(void *p)
{
    s_sub *u = p;
    lugre_subscriber_destroy(&u->sub);
    lugre_client_destroy(&u->rpc);
    free(u->buf);
    free(u);
}

/* The daemon's stream endpoint as reachable from here: a wildcard bind host (*, 0.0.0.0,
 * [::]) is replaced by the host the requests go to, as the C controllers do. */
static void s_reachable(const char *bound, const char *via, char *out, size_t len)
{
    const char *host = strstr(bound, "://"), *vhost = strstr(via, "://");
    const char *port = host ? strrchr(host + 3, ':') : NULL;
    snprintf(out, len, "%s", bound);
    if (!host || !vhost || !port)
        return;
    host += 3;
    vhost += 3;
    size_t hlen = (size_t)(port - host);
    int wild = (hlen == 1 && host[0] == '*') || (hlen == 7 && !strncmp(host, "0.0.0.0", 7)) ||
               (hlen == 4 && !strncmp(host, "[::]", 4));
    if (!wild)
        return;
    const char *vport = strrchr(vhost, ':');
    size_t vlen = vport ? (size_t)(vport - vhost) : strlen(vhost);
    snprintf(out, len, "%.*s%.*s%s", (int)(host - bound), bound, (int)vlen, vhost, port);
}

/* Frees what sub_new made before it raises: the error leaves the MEX function at once. */
__attribute__((format(printf, 3, 4))) static void s_fail_new(s_sub *u, const char *code,
                                                             const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    s_destroy(u);
    lugri_mex_fail(code, "%s", msg);
}

/* lugre_mex('sub_new', endpoint, session_id, opts) -> handle. endpoint: the daemon's request
 * endpoint; opts: the connection's (server_key, key, timeout_ms, ...), stream (the PUB
 * endpoint; '': the one Hello names), from_seq (default 0: from the session's first
 * sample). */
void lugri_mex_cmd_sub_new(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    if (nrhs < 2 || nrhs > 3)
        lugri_mex_fail("INVALID_ARGUMENT", "sub_new: want (endpoint, session_id[, opts])");
    char *endpoint = lugri_mex_string(prhs[0], "endpoint");
    uint32_t sid = (uint32_t)lugri_mex_uint(prhs[1], "session id", UINT32_MAX);
    const mxArray *o = nrhs > 2 ? prhs[2] : NULL;
    char *stream = lugri_mex_string(lugri_mex_field(o, "stream"), "stream");
    const mxArray *fs = lugri_mex_field(o, "from_seq");
    uint64_t from = fs && !mxIsEmpty(fs) ? lugri_mex_uint(fs, "from_seq", UINT64_MAX) : 0;
    /* before anything is held: it raises on a bad option or key */
    lugre_client *rpc = lugri_mex_connect(endpoint, o);
    s_sub *u = calloc(1, sizeof *u);
    if (!u) {
        lugre_client_destroy(&rpc);
        lugri_mex_fail("OUT_OF_MEMORY", "no memory for a subscriber");
    }
    u->session_id = sid;
    u->rpc = rpc;
    if (*stream) {
        snprintf(u->stream, sizeof u->stream, "%s", stream);
    } else {
        lugre_hello_info h;
        int rc = lugre_client_hello(u->rpc, &h);
        if (rc != LUGRE_OK) {
            const lugre_client_error *e = lugre_client_last_error(u->rpc);
            char msg[300];
            snprintf(msg, sizeof msg, "%s", e->message[0] ? e->message : lugre_strerror(rc));
            s_fail_new(u, lugri_mex_code_name(rc, e->wire_code),
                       "hello: %s (asking %s for its stream)", msg, endpoint);
        }
        s_reachable(h.stream_endpoint, endpoint, u->stream, sizeof u->stream);
    }
    lugre_subscriber_handler hd = {.samples = s_on_samples, .gap = s_on_gap, .arg = u};
    int rc = lugre_subscriber_new(&u->sub, u->stream, u->rpc, &hd, NULL);
    if (rc != LUGRE_OK)
        s_fail_new(u, lugri_mex_code_name(rc, 0), "%s: cannot subscribe (%s)", u->stream,
                   lugre_strerror(rc));
    rc = lugre_subscriber_add(u->sub, sid, from);
    if (rc != LUGRE_OK)
        s_fail_new(u, lugri_mex_code_name(rc, 0), "subscribe to session %u: %s", sid,
                   lugre_strerror(rc));
    plhs[0] = mxCreateDoubleScalar(lugri_mex_handle_add(LUGRI_MEX_SUBSCRIBER, u, s_destroy));
}

/* lugre_mex('sub_close', h) -> true when it was open */
void lugri_mex_cmd_sub_close(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    if (nrhs != 1)
        lugri_mex_fail("INVALID_ARGUMENT", "sub_close: want (handle)");
    plhs[0] = mxCreateLogicalScalar(lugri_mex_handle_remove(prhs[0], LUGRI_MEX_SUBSCRIBER) != 0);
}

/* lugre_mex('sub_read', h, timeout_ms, catch_up) -> the samples since the last read (struct
 * of columns seq, t, x, v, z, l, F, vp, u) and `lost`, the samples of gaps that were no longer
 * in the ring. Waits up to timeout_ms for the first stream message, then takes every one
 * queued; catch_up also reads the ring to its end (what the stream has not brought yet). */
void lugri_mex_cmd_sub_read(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    if (nrhs != 3)
        lugri_mex_fail("INVALID_ARGUMENT", "sub_read: want (handle, timeout_ms, catch_up)");
    s_sub *u = lugri_mex_handle_get(prhs[0], LUGRI_MEX_SUBSCRIBER);
    int timeout = (int)lugri_mex_uint(prhs[1], "timeout_ms", INT32_MAX);
    int catch_up = lugri_mex_double(prhs[2], "catch_up") != 0;
    int rc = lugre_subscriber_poll(u->sub, timeout);
    while (rc > 0)
        rc = lugre_subscriber_poll(u->sub, 0);
    if (rc == LUGRE_OK && catch_up)
        rc = lugre_subscriber_catch_up(u->sub, u->session_id);
    if (rc < 0) /* the samples already delivered stay for the next read */
        lugri_mex_client_fail(u->rpc, "read", rc);
    mxArray *s = lugri_mex_samples(u->buf, u->n);
    lugri_mex_set_num(s, "lost", (double)u->lost);
    u->n = 0;
    u->lost = 0;
    plhs[0] = s;
}

/* lugre_mex('sub_stats', h) -> the subscriber's counters of its session */
void lugri_mex_cmd_sub_stats(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    if (nrhs != 1)
        lugri_mex_fail("INVALID_ARGUMENT", "sub_stats: want (handle)");
    s_sub *u = lugri_mex_handle_get(prhs[0], LUGRI_MEX_SUBSCRIBER);
    lugre_subscriber_stats st;
    memset(&st, 0, sizeof st);
    lugre_subscriber_stats_get(u->sub, u->session_id, &st);
    static const char *const names[] = {"next_seq",    "batches", "delivered", "duplicates",
                                        "gaps",        "filled",  "lost",      "malformed",
                                        "fill_errors", "dropped"};
    const double v[] = {(double)st.next_seq,   (double)st.batches,   (double)st.delivered,
                        (double)st.duplicates, (double)st.gaps,      (double)st.filled,
                        (double)st.lost,       (double)st.malformed, (double)st.fill_errors,
                        (double)u->dropped};
    mxArray *s = lugri_mex_struct(names, 10);
    for (int i = 0; i < 10; i++)
        mxSetField(s, 0, names[i], mxCreateDoubleScalar(v[i]));
    lugri_mex_set_str(s, "stream", u->stream);
    plhs[0] = s;
}
