/* fd_limit.c: see fd_limit.h. */
#include <errno.h>
#include <stdio.h>
#include <sys/resource.h>

#include "fd_limit.h"

int fd_limit_raise(unsigned long long *before, unsigned long long *now)
{
    struct rlimit rl;
    *before = *now = 0;
    if (getrlimit(RLIMIT_NOFILE, &rl) != 0)
        return errno;
    *before = *now = (unsigned long long)rl.rlim_cur;
    rlim_t want = rl.rlim_max;
    if (want == RLIM_INFINITY) { /* Linux allows fs.nr_open at most */
        unsigned long long v = 0;
        FILE *f = fopen("/proc/sys/fs/nr_open", "r");
        if (f) {
            if (fscanf(f, "%llu", &v) != 1)
                v = 0;
            fclose(f);
        }
        want = v ? (rlim_t)v : (rlim_t)1048576;
    }
    if (rl.rlim_cur == RLIM_INFINITY || rl.rlim_cur >= want)
        return 0;
    struct rlimit up = {want, rl.rlim_max};
    if (setrlimit(RLIMIT_NOFILE, &up) != 0)
        return errno;
    *now = (unsigned long long)want;
    return 0;
}
