/* rt_priority.c: see rt_priority.h. */
#define _GNU_SOURCE
#include <errno.h>
#include <sched.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>

#include "rt_priority.h"

int lugri_rt_priority_apply(unsigned priority, const lugri_log *log)
{
    int ok = 0;
    struct sched_param sp = {.sched_priority = (int)priority};
    if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
        LOG_INFO(log, "real time: the loop runs under SCHED_FIFO priority %u", priority);
    } else {
        int e = errno;
        struct rlimit rl = {0, 0};
        getrlimit(RLIMIT_RTPRIO, &rl);
        LOG_WARN(log,
                 "real time: SCHED_FIFO priority %u refused (%s): needs CAP_SYS_NICE or an "
                 "RLIMIT_RTPRIO of at least %u (now %llu; docker: --cap-add=SYS_NICE --ulimit "
                 "rtprio=99); the loop stays under the normal scheduler",
                 priority, strerror(e), priority, (unsigned long long)rl.rlim_cur);
        ok = -1;
        /* the normal scheduler's 50 us timer slack would add to every poll timeout */
        (void)prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    }
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
        LOG_INFO(log, "real time: memory locked (mlockall)");
    } else {
        int e = errno;
        LOG_WARN(log,
                 "real time: mlockall refused (%s): needs CAP_IPC_LOCK or a large enough "
                 "RLIMIT_MEMLOCK (docker: --ulimit memlock=-1); pages may still fault",
                 strerror(e));
        ok = -1;
    }
    return ok;
}
