/* bridge_subs.c: the subscriptions of one WebSocket connection (Foxglove ids on channels) and
 * where each one's backfill stands: waiting for it (live samples held back), then at the join,
 * where a live sample closer to the backfill's last one than --max-rate allows is dropped (the
 * backfill was decimated on its own). No I/O: bridge_ws.c queues what these decide. */
#include "bridge_internal.h"

bridge_sub *bridge_subs_find(bridge_subs *s, uint32_t id)
{
    for (size_t k = 0; k < s->n; k++)
        if (s->v[k].id == id)
            return &s->v[k];
    return NULL;
}

bridge_sub *bridge_subs_add(bridge_subs *s, uint32_t id, uint32_t channel)
{
    if (s->n == BRIDGE_MAX_SUBS || bridge_subs_find(s, id))
        return NULL;
    bridge_sub *b = &s->v[s->n++];
    *b = (bridge_sub){.id = id, .channel = channel};
    return b;
}

void bridge_subs_remove(bridge_subs *s, uint32_t id)
{
    bridge_sub *b = bridge_subs_find(s, id);
    if (b)
        *b = s->v[--s->n];
}

void bridge_subs_drop_channel(bridge_subs *s, uint32_t channel)
{
    for (size_t k = 0; k < s->n;)
        if (s->v[k].channel == channel)
            s->v[k] = s->v[--s->n];
        else
            k++;
}

size_t bridge_subs_pending(const bridge_subs *s)
{
    size_t n = 0;
    for (size_t k = 0; k < s->n; k++)
        n += s->v[k].req != 0;
    return n;
}

bridge_sub *bridge_subs_by_req(bridge_subs *s, uint32_t req)
{
    for (size_t k = 0; req && k < s->n; k++)
        if (s->v[k].req == req)
            return &s->v[k];
    return NULL;
}

void bridge_sub_backfilled(bridge_sub *b, uint64_t ns, double min_dt)
{
    b->seam = min_dt > 0;
    b->seam_t = (double)ns * 1e-9 + min_dt;
}

int bridge_sub_live(bridge_sub *b, uint64_t ns, double min_dt)
{
    if (b->req)
        return 0;
    double t = (double)ns * 1e-9;
    /* the decimator's slack, and its rule that a time further back is a Reset (sent) */
    if (b->seam && t + min_dt * 1e-6 < b->seam_t && t >= b->seam_t - 2 * min_dt)
        return 0;
    b->seam = 0;
    return 1;
}
