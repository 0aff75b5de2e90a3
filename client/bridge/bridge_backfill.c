/* bridge_backfill.c: the recent trace of a session for a client that just subscribed to it,
 * read from lugred's ring (ReadTrace, as `lugre trace` does) in chunks. The lugred thread
 * reads it up to the seq its subscriber delivers next, between the live samples it pushed
 * before and those it pushes after: the client sees the trace once, in order. */
#include <stdlib.h>
#include <string.h>

#include "bridge_internal.h"
#include "trace_mcap.h"

#define S_CHUNK 2000 /* samples per ReadTrace */

static size_t s_push_chunk(bridge_hub *hub, const sample_ctx *ctx, bridge_decimator *dec,
                           const lugre_sample *x, size_t n, uint32_t req, uint64_t *dropped)
{
    size_t pushed = 0;
    for (size_t i = 0; i < n; i++) {
        if (!bridge_decimator_keep(dec, x[i].t))
            continue;
        hub_event e = {.kind = HUB_BACKFILL,
                       .channel = ctx->session_id,
                       .req = req,
                       .ns = trace_mcap_time_ns(x[i].t)};
        e.len = (uint16_t)sample_msg_pack(&x[i], ctx, e.data);
        if (bridge_hub_push(hub, &e) == 0)
            pushed++;
        else
            (*dropped)++;
    }
    return pushed;
}

size_t bridge_backfill_read(lugre_client *c, bridge_hub *hub, const sample_ctx *ctx, uint64_t from,
                            uint64_t to, double max_rate, uint32_t req, uint64_t *dropped)
{
    lugre_sample *buf = malloc(S_CHUNK * sizeof *buf);
    if (!buf)
        return 0;
    bridge_decimator dec;
    bridge_decimator_init(&dec, max_rate);
    size_t pushed = 0;
    while (from < to) {
        lugre_trace tr;
        memset(&tr, 0, sizeof tr);
        tr.samples = buf;
        tr.cap = S_CHUNK;
        uint32_t want = to - from < S_CHUNK ? (uint32_t)(to - from) : S_CHUNK;
        if (lugre_client_read_trace(c, ctx->session_id, from, want, &tr) != LUGRE_OK || !tr.n)
            break; /* the session went, or lugred: what was read stands */
        /* never past `to`: from there on the live samples bring them */
        size_t n =
            tr.first_seq + tr.n > to ? (size_t)(to > tr.first_seq ? to - tr.first_seq : 0) : tr.n;
        pushed += s_push_chunk(hub, ctx, &dec, buf, n, req, dropped);
        from = tr.first_seq + tr.n;
    }
    free(buf);
    return pushed;
}
