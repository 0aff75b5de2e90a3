/* fd_limit.c: see fd_limit.h. */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/resource.h>
#include <unistd.h>

#include "fd_limit.h"

/* The most a soft limit may be when the hard one is unlimited (Linux refuses more). */
static rlim_t s_nr_open(void)
{
    unsigned long long v = 0;
    FILE *f = fopen("/proc/sys/fs/nr_open", "r");
    if (f) {
        if (fscanf(f, "%llu", &v) != 1)
            v = 0;
        fclose(f);
    }
    return v ? (rlim_t)v : (rlim_t)1048576; /* the kernel's default nr_open */
}

int lugri_fd_limit_raise(lugri_fd_limit *out)
{
    memset(out, 0, sizeof *out);
    struct rlimit rl;
    if (getrlimit(RLIMIT_NOFILE, &rl) != 0) {
        out->err = errno;
        return -1;
    }
    rlim_t want = rl.rlim_max == RLIM_INFINITY ? s_nr_open() : rl.rlim_max;
    out->before = out->soft = (uint64_t)rl.rlim_cur;
    out->hard = (uint64_t)want;
    if (rl.rlim_cur != RLIM_INFINITY && rl.rlim_cur < want) {
        struct rlimit up = {want, rl.rlim_max};
        if (setrlimit(RLIMIT_NOFILE, &up) == 0)
            out->soft = (uint64_t)want;
        else
            out->err = errno;
    }
    return 0;
}

void lugri_fd_limit_log(const lugri_fd_limit *l, const lugri_log *log)
{
    if (l->err)
        LOG_WARN(log,
                 "descriptor limit %llu (hard %llu): raising it failed: %s; a flood of about "
                 "that many connections locks new clients out (docs/security.md)",
                 (unsigned long long)l->soft, (unsigned long long)l->hard, strerror(l->err));
    else if (l->soft > l->before)
        LOG_INFO(log, "descriptor limit %llu (raised from %llu to the hard limit)",
                 (unsigned long long)l->soft, (unsigned long long)l->before);
    else
        LOG_INFO(log, "descriptor limit %llu (the hard limit)", (unsigned long long)l->soft);
}

uint64_t lugri_fd_limit_soft(void)
{
    struct rlimit rl;
    return getrlimit(RLIMIT_NOFILE, &rl) == 0 ? (uint64_t)rl.rlim_cur : 0;
}

int lugri_fd_limit_near(int any_fd, unsigned margin)
{
    uint64_t limit = lugri_fd_limit_soft();
    if (any_fd < 0 || limit <= margin || limit > (uint64_t)INT32_MAX)
        return 0;
    int fd = fcntl(any_fd, F_DUPFD_CLOEXEC, (int)(limit - margin));
    if (fd >= 0) {
        close(fd);
        return 0;
    }
    return errno == EMFILE;
}

uint32_t lugri_fd_count(void)
{
    DIR *d = opendir("/proc/self/fd");
    if (!d)
        return 0;
    uint32_t n = 0;
    for (struct dirent *e; (e = readdir(d));)
        if (e->d_name[0] != '.')
            n++;
    closedir(d);
    return n ? n - 1 : 0; /* not the directory's own descriptor */
}
