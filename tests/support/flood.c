/* flood.c: see flood.h. */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <arpa/inet.h>
#include <dirent.h>
#include <netinet/in.h>
#include <sys/resource.h>
#include <sys/socket.h>

#include "support/clock.h"
#include "support/flood.h"

extern char **environ;

static int s_push(flood *f, int fd)
{
    if (f->n == f->cap) {
        unsigned cap = f->cap ? 2 * f->cap : 1024;
        int *p = realloc(f->fd, cap * sizeof *p);
        if (!p)
            return -1;
        f->fd = p;
        f->cap = cap;
    }
    f->fd[f->n++] = fd;
    return 0;
}

static void s_say(int fd, flood_kind kind)
{
    static const unsigned char zmtp[11] = {0xff, 0, 0, 0, 0, 0, 0, 0, 0, 0x7f, 3};
    static const char http[] = "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n";
    ssize_t rc = 0;
    if (kind == FLOOD_HALF_GREETING)
        rc = send(fd, zmtp, sizeof zmtp, MSG_NOSIGNAL);
    else if (kind == FLOOD_HALF_HTTP)
        rc = send(fd, http, sizeof http - 1, MSG_NOSIGNAL);
    (void)rc; /* a connection the peer already closed says nothing: still a flood's */
}

unsigned flood_open(flood *f, unsigned port, unsigned n, flood_kind kind, double timeout_s)
{
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    int *pending = calloc(n ? n : 1, sizeof *pending);
    if (!pending)
        return 0;
    unsigned np = 0, ok = 0;
    for (unsigned i = 0; i < n; i++) {
        int fd = socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
        if (fd < 0)
            break;
        if (connect(fd, (struct sockaddr *)&a, sizeof a) == 0) {
            s_say(fd, kind);
            ok += s_push(f, fd) == 0;
        } else if (errno == EINPROGRESS) {
            pending[np++] = fd;
        } else {
            close(fd);
        }
    }
    double deadline = now_s() + timeout_s;
    struct pollfd *p = calloc(np ? np : 1, sizeof *p);
    while (p && np > 0 && now_s() < deadline) {
        for (unsigned i = 0; i < np; i++)
            p[i] = (struct pollfd){pending[i], POLLOUT, 0};
        if (poll(p, np, 100) <= 0)
            continue;
        unsigned k = 0;
        for (unsigned i = 0; i < np; i++) {
            if (!p[i].revents) {
                pending[k++] = pending[i];
                continue;
            }
            int err = 0;
            socklen_t len = sizeof err;
            if (getsockopt(pending[i], SOL_SOCKET, SO_ERROR, &err, &len) == 0 && err == 0) {
                s_say(pending[i], kind);
                if (s_push(f, pending[i]) == 0) {
                    ok++;
                    continue;
                }
            }
            close(pending[i]);
        }
        np = k;
    }
    for (unsigned i = 0; i < np; i++)
        close(pending[i]);
    free(p);
    free(pending);
    return ok;
}

unsigned flood_closed_by_peer(flood *f)
{
    unsigned closed = 0;
    for (unsigned i = 0; i < f->n; i++) {
        char buf[256];
        for (;;) {
            ssize_t got = recv(f->fd[i], buf, sizeof buf, MSG_DONTWAIT);
            if (got > 0)
                continue; /* the peer's greeting */
            if (got == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR))
                closed++;
            break;
        }
    }
    return closed;
}

void flood_close(flood *f)
{
    for (unsigned i = 0; i < f->n; i++)
        close(f->fd[i]);
    free(f->fd);
    memset(f, 0, sizeof *f);
}

int flood_need_fds(unsigned need)
{
    struct rlimit rl;
    if (getrlimit(RLIMIT_NOFILE, &rl) != 0)
        return -1;
    if (rl.rlim_cur != RLIM_INFINITY && rl.rlim_cur >= need)
        return 0;
    if (rl.rlim_max != RLIM_INFINITY && rl.rlim_max < need)
        return -1;
    rl.rlim_cur = need;
    return setrlimit(RLIMIT_NOFILE, &rl) == 0 ? 0 : -1;
}

/* Runs start(arg) with this process's soft descriptor limit at soft, so that what it spawns
 * inherits that limit at exec; lowered for the spawn alone (this process has few descriptors
 * open then, and nothing else runs in it meanwhile). */
static int s_with_soft_limit(unsigned soft, int (*start)(void *), void *arg)
{
    struct rlimit mine, child;
    if (getrlimit(RLIMIT_NOFILE, &mine) != 0)
        return -1;
    child = mine;
    if (soft)
        child.rlim_cur = soft;
    if (setrlimit(RLIMIT_NOFILE, &child) != 0)
        return -1;
    int rc = start(arg);
    setrlimit(RLIMIT_NOFILE, &mine);
    return rc;
}

typedef struct s_lugred_args {
    proc_daemon *d;
    const char *path, *err_path;
    const char *const *extra;
} s_lugred_args;

static int s_start_lugred(void *arg)
{
    s_lugred_args *a = arg;
    return proc_lugred_start(a->d, a->path, "info", a->extra, a->err_path, 20);
}

int flood_lugred_start(proc_daemon *d, const char *path, unsigned soft, const char *const *extra,
                       const char *err_path)
{
    s_lugred_args a = {d, path, err_path, extra};
    return s_with_soft_limit(soft, s_start_lugred, &a);
}

typedef struct s_spawn_args {
    char *const *argv;
    const char *err_path;
    pid_t pid;
} s_spawn_args;

static int s_spawn_quiet(void *arg)
{
    s_spawn_args *a = arg;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    if (a->err_path)
        posix_spawn_file_actions_addopen(&fa, 2, a->err_path, O_WRONLY | O_CREAT | O_APPEND, 0600);
    int rc = posix_spawn(&a->pid, a->argv[0], &fa, NULL, a->argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    return rc == 0 ? 0 : -1;
}

pid_t flood_spawn(char *const argv[], unsigned soft, const char *err_path)
{
    s_spawn_args a = {argv, err_path, -1};
    return s_with_soft_limit(soft, s_spawn_quiet, &a) == 0 ? a.pid : -1;
}

int flood_wait_listening(unsigned port, double timeout_s)
{
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    double deadline = now_s() + timeout_s;
    while (now_s() < deadline) {
        int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
        if (fd < 0)
            return 0;
        int rc = connect(fd, (struct sockaddr *)&a, sizeof a);
        close(fd);
        if (rc == 0)
            return 1;
        sleep_s(0.05);
    }
    return 0;
}

unsigned proc_fds(pid_t pid)
{
    char path[64];
    snprintf(path, sizeof path, "/proc/%d/fd", (int)pid);
    DIR *d = opendir(path);
    if (!d)
        return 0;
    unsigned n = 0;
    for (struct dirent *e; (e = readdir(d));)
        n += e->d_name[0] != '.';
    closedir(d);
    return n;
}

double proc_cpu_s(pid_t pid)
{
    char path[64], buf[1024];
    snprintf(path, sizeof path, "/proc/%d/stat", (int)pid);
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    const char *p = strrchr(buf, ')'); /* the name may hold spaces */
    unsigned long long ut = 0, st = 0;
    if (!p || sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %llu %llu", &ut, &st) != 2)
        return -1;
    return (double)(ut + st) / (double)sysconf(_SC_CLK_TCK);
}

long proc_rss_kib(pid_t pid)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%d/status", (int)pid);
    FILE *f = fopen(path, "r");
    long v = -1;
    while (f && fgets(line, sizeof line, f))
        if (strncmp(line, "VmRSS:", 6) == 0 && sscanf(line + 6, "%ld", &v) != 1)
            v = -1;
    if (f)
        fclose(f);
    return v;
}

long proc_fd_soft_limit(pid_t pid)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%d/limits", (int)pid);
    FILE *f = fopen(path, "r");
    long v = -1;
    while (f && fgets(line, sizeof line, f))
        if (strncmp(line, "Max open files", 14) == 0 && sscanf(line + 14, "%ld", &v) != 1)
            v = -1;
    if (f)
        fclose(f);
    return v;
}

unsigned endpoint_port(const char *ep)
{
    const char *c = ep ? strrchr(ep, ':') : NULL;
    unsigned port = 0;
    return c && sscanf(c + 1, "%u", &port) == 1 ? port : 0;
}
