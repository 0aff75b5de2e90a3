/* stream_admit.h: the stream's subscribers charged to the memory budget (docs/tenancy.md).
 * libzmq may queue up to --stream-queue bytes of trace messages for each subscriber that reads
 * slowly (stream.h: the PUB high-water mark), so each open connection on the PUB socket holds
 * that many bytes of the budget, as the daemon's own. The ZAP handler asks before it admits a
 * connection (lugri_stream_admit_one: refused when the reservation does not fit); the socket
 * monitor's counts of the PUB socket's open connections (conn_counts.h) give the bytes back
 * as connections close (lugri_stream_admit_sync). inproc:// subscribers have no handshake and
 * are not charged. Single-threaded: the loop's. */
#ifndef LUGRI_SERVER_STREAM_ADMIT_H
#define LUGRI_SERVER_STREAM_ADMIT_H

#include <stddef.h>
#include <stdint.h>

#include "budget.h"
#include "conn_counts.h"

typedef struct lugri_stream_admit {
    lugri_budget *budget;            /* not owned */
    const lugri_conn_counts *counts; /* not owned: the PUB socket's connections */
    uint64_t per_subscriber;         /* --stream-queue */
    uint64_t held;                   /* connections holding a reservation */
    uint64_t refused;                /* connections refused for the budget */
} lugri_stream_admit;

void lugri_stream_admit_init(lugri_stream_admit *a, lugri_budget *budget,
                             const lugri_conn_counts *counts, uint64_t per_subscriber);
/* Reserves per_subscriber bytes for a connection being admitted: 1, or 0 with why set (the
 * ZAP status text) when the budget cannot take it. Call lugri_stream_admit_sync first. */
int lugri_stream_admit_one(lugri_stream_admit *a, char *why, size_t len);
/* Gives back the reservations beyond the PUB socket's open connections (accepted and not
 * closed, as the monitor has seen them so far). Every loop turn; cheap. */
void lugri_stream_admit_sync(lugri_stream_admit *a);
/* The bytes the subscribers hold (Stats memory_stream_bytes). */
uint64_t lugri_stream_admit_bytes(const lugri_stream_admit *a);

#endif
