/* rt_priority.h: --realtime-priority: the calling thread (the poll loop's) under SCHED_FIFO at
 * a priority, and the daemon's memory locked (mlockall) so that a page fault never delays a
 * step. Each part is tried on its own; what the system refuses is logged with what it needs
 * (CAP_SYS_NICE or an RLIMIT_RTPRIO; CAP_IPC_LOCK or an RLIMIT_MEMLOCK), and the daemon runs
 * on without it. */
#ifndef LUGRI_SERVER_RT_PRIORITY_H
#define LUGRI_SERVER_RT_PRIORITY_H

#include "log.h"

/* priority 1..99. Returns 0 when both took effect, -1 when either was refused (logged). */
int lugri_rt_priority_apply(unsigned priority, const lugri_log *log);

#endif
