/* stream_admit.c: see stream_admit.h. Open connections include those still handshaking, so a
 * reservation may outlive its connection until the handshaking ones close too: it errs on
 * holding, never on letting the queue grow past what the budget counts. */
#include <stdio.h>

#include "lugre/error.h"
#include "stream_admit.h"

void lugri_stream_admit_init(lugri_stream_admit *a, lugri_budget *budget,
                             const lugri_conn_counts *counts, uint64_t per_subscriber)
{
    *a = (lugri_stream_admit){.budget = budget, .counts = counts, .per_subscriber = per_subscriber};
}

int lugri_stream_admit_one(lugri_stream_admit *a, char *why, size_t len)
{
    char err[256];
    if (lugri_budget_reserve_daemon(a->budget, a->per_subscriber, "a subscriber's stream queue",
                                    err, sizeof err) == LUGRE_OK) {
        a->held++;
        return 1;
    }
    a->refused++;
    lugri_budget_stats bs;
    lugri_budget_stats_get(a->budget, &bs);
    char held[32], limit[32], q[32];
    lugri_budget_format(held, sizeof held, lugri_stream_admit_bytes(a));
    lugri_budget_format(limit, sizeof limit, bs.limit);
    lugri_budget_format(q, sizeof q, a->per_subscriber);
    snprintf(why, len,
             "memory budget: the stream's subscribers hold %s of the %s budget; one more needs "
             "%s (--stream-queue, --memory-limit)",
             held, limit, q);
    return 0;
}

void lugri_stream_admit_sync(lugri_stream_admit *a)
{
    const lugri_conn_counts *c = a->counts;
    uint64_t open =
        c->pub_accepted > c->pub_disconnected ? c->pub_accepted - c->pub_disconnected : 0;
    if (a->held > open) {
        lugri_budget_release_daemon(a->budget, (a->held - open) * a->per_subscriber);
        a->held = open;
    }
}

uint64_t lugri_stream_admit_bytes(const lugri_stream_admit *a)
{
    return a->held * a->per_subscriber;
}
