/* proc.c: see proc.h. */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include "clock.h"
#include "proc.h"

extern char **environ;

static int s_status(int st)
{
    if (WIFEXITED(st))
        return WEXITSTATUS(st);
    if (WIFSIGNALED(st))
        return 128 + WTERMSIG(st);
    return -1;
}

typedef struct s_buf {
    char *p;
    size_t n, cap;
} s_buf;

static int s_append(s_buf *b, const char *data, size_t n)
{
    if (b->n + n + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->n + n + 1)
            cap *= 2;
        char *p = realloc(b->p, cap);
        if (!p)
            return -1;
        b->p = p;
        b->cap = cap;
    }
    memcpy(b->p + b->n, data, n);
    b->n += n;
    b->p[b->n] = '\0';
    return 0;
}

/* stdout to *out_fd; stderr to *err_fd when err_fd, else appended to err_path when set. */
static pid_t s_spawn(char *const argv[], int *out_fd, int *err_fd, const char *err_path)
{
    int po[2], pe[2];
    if (pipe(po) != 0)
        return -1;
    if (err_fd && pipe(pe) != 0) {
        close(po[0]);
        close(po[1]);
        return -1;
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&fa, po[1], 1);
    if (err_fd)
        posix_spawn_file_actions_adddup2(&fa, pe[1], 2);
    else if (err_path)
        posix_spawn_file_actions_addopen(&fa, 2, err_path, O_WRONLY | O_CREAT | O_APPEND, 0600);
    posix_spawn_file_actions_addclose(&fa, po[0]);
    if (err_fd)
        posix_spawn_file_actions_addclose(&fa, pe[0]);
    pid_t pid = -1;
    int rc = posix_spawn(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    close(po[1]);
    if (err_fd)
        close(pe[1]);
    if (rc != 0) {
        close(po[0]);
        if (err_fd)
            close(pe[0]);
        return -1;
    }
    *out_fd = po[0];
    if (err_fd)
        *err_fd = pe[0];
    return pid;
}

int proc_run(char *const argv[], proc_result *r, int timeout_s)
{
    memset(r, 0, sizeof *r);
    r->status = -1;
    int fo = -1, fe = -1;
    pid_t pid = s_spawn(argv, &fo, &fe, NULL);
    if (pid < 0)
        return -1;
    s_buf out = {0}, err = {0};
    s_append(&out, "", 0);
    s_append(&err, "", 0);
    double deadline = now_s() + timeout_s;
    int open_fds = 2;
    int killed = 0;
    while (open_fds > 0) {
        struct pollfd p[2] = {{fo, POLLIN, 0}, {fe, POLLIN, 0}};
        int left = (int)((deadline - now_s()) * 1000);
        if (left <= 0 && !killed) {
            kill(pid, SIGKILL);
            killed = 1;
        }
        int n = poll(p, 2, left > 0 ? left : 100);
        if (n < 0 && errno != EINTR)
            break;
        for (int i = 0; i < 2; i++) {
            if (p[i].fd < 0 || !(p[i].revents & (POLLIN | POLLHUP | POLLERR)))
                continue;
            char buf[65536];
            ssize_t got = read(p[i].fd, buf, sizeof buf);
            if (got > 0) {
                s_append(i == 0 ? &out : &err, buf, (size_t)got);
            } else {
                close(p[i].fd);
                if (i == 0)
                    fo = -1;
                else
                    fe = -1;
                open_fds--;
            }
        }
    }
    if (fo >= 0)
        close(fo);
    if (fe >= 0)
        close(fe);
    int st = 0;
    while (waitpid(pid, &st, 0) < 0 && errno == EINTR)
        ;
    r->status = s_status(st);
    r->out = out.p;
    r->out_len = out.n;
    r->err = err.p;
    r->err_len = err.n;
    return 0;
}

void proc_result_free(proc_result *r)
{
    free(r->out);
    free(r->err);
    memset(r, 0, sizeof *r);
}

/* Daemons started here, killed at exit if still running: a failed assertion skips the test's
 * stop, and a daemon left behind would hold ctest's stderr pipe open until its timeout. */
#define S_TRACKED 256
static pid_t s_started[S_TRACKED];
static unsigned s_n_started;

/* Only a child of ours not yet reaped (waitpid WNOHANG gives 0) is killed: its pid cannot have
 * been reused by another process. */
static void s_kill_left(void)
{
    unsigned n = __atomic_load_n(&s_n_started, __ATOMIC_ACQUIRE);
    for (unsigned i = 0; i < n && i < S_TRACKED; i++) {
        int st;
        if (s_started[i] > 0 && waitpid(s_started[i], &st, WNOHANG) == 0) {
            kill(s_started[i], SIGKILL);
            waitpid(s_started[i], &st, 0);
        }
    }
}

static void s_track(pid_t pid)
{
    unsigned i = __atomic_fetch_add(&s_n_started, 1, __ATOMIC_ACQ_REL);
    if (i == 0)
        atexit(s_kill_left);
    if (i < S_TRACKED)
        s_started[i] = pid;
}

static int s_daemon_start(proc_daemon *d, char *const argv[], const char *err_path, int timeout_s)
{
    memset(d, 0, sizeof *d);
    d->pid = s_spawn(argv, &d->out_fd, NULL, err_path);
    if (d->pid < 0)
        return -1;
    s_track(d->pid);
    char line[1024];
    size_t n = 0;
    double deadline = now_s() + timeout_s;
    while (n < sizeof line - 1) {
        struct pollfd p = {d->out_fd, POLLIN, 0};
        int left = (int)((deadline - now_s()) * 1000);
        if (left <= 0 || poll(&p, 1, left) <= 0)
            break;
        ssize_t got = read(d->out_fd, line + n, 1);
        if (got <= 0)
            break;
        if (line[n] == '\n') {
            line[n] = '\0';
            if (sscanf(line, "rpc=%255s pub=%255s", d->rpc, d->pub) == 2)
                return 0;
            n = 0;
            continue;
        }
        n++;
    }
    proc_daemon_stop(d);
    return -1;
}

int proc_daemon_start(proc_daemon *d, char *const argv[], int timeout_s)
{
    return s_daemon_start(d, argv, NULL, timeout_s);
}

int proc_lugred_start(proc_daemon *d, const char *path, const char *level, const char *const *extra,
                      const char *err_path, int timeout_s)
{
    char *argv[64] = {(char *)path,        "--rpc",       "tcp://127.0.0.1:*", "--pub",
                      "tcp://127.0.0.1:*", "--log-level", (char *)level};
    size_t n = 7;
    for (size_t i = 0; extra && extra[i]; i++) {
        if (n == sizeof argv / sizeof argv[0] - 1)
            return -1;
        argv[n++] = (char *)extra[i];
    }
    argv[n] = NULL;
    return s_daemon_start(d, argv, err_path, timeout_s);
}

int proc_daemon_stop(proc_daemon *d)
{
    if (d->pid <= 0)
        return -1;
    kill(d->pid, SIGTERM);
    int st = 0;
    double deadline = now_s() + 20;
    for (;;) {
        pid_t w = waitpid(d->pid, &st, WNOHANG);
        if (w == d->pid)
            break;
        if (w < 0 && errno != EINTR)
            break;
        if (now_s() > deadline) {
            kill(d->pid, SIGKILL);
            waitpid(d->pid, &st, 0);
            break;
        }
        struct timespec ts = {0, 10000000};
        nanosleep(&ts, NULL);
    }
    if (d->out_fd > 0)
        close(d->out_fd);
    d->out_fd = -1;
    d->pid = 0;
    return s_status(st);
}

unsigned proc_free_port(void)
{
    int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0)
        return 0;
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_addr.s_addr = htonl(INADDR_LOOPBACK)};
    socklen_t n = sizeof a;
    int ok = bind(fd, (struct sockaddr *)&a, sizeof a) == 0 &&
             getsockname(fd, (struct sockaddr *)&a, &n) == 0;
    close(fd);
    return ok ? ntohs(a.sin_port) : 0;
}

pid_t proc_spawn_files(char *const argv[], const char *out, const char *err)
{
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, out, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, err, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = -1;
    int rc = posix_spawn(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    return rc == 0 ? pid : -1;
}

int proc_wait(pid_t pid, double timeout_s)
{
    double end = now_s() + timeout_s;
    int st = 0;
    for (;;) {
        pid_t w = waitpid(pid, &st, WNOHANG);
        if (w == pid)
            break;
        if (w < 0 && errno != EINTR)
            return -1;
        if (now_s() > end) {
            kill(pid, SIGKILL);
            waitpid(pid, &st, 0);
            break;
        }
        sleep_s(0.02);
    }
    return WIFEXITED(st) ? WEXITSTATUS(st) : WIFSIGNALED(st) ? 128 + WTERMSIG(st) : -1;
}

double proc_status_bytes(pid_t pid, const char *field)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%d/status", (int)pid);
    FILE *f = fopen(path, "r");
    if (!f)
        return 0;
    double v = 0;
    size_t n = strlen(field);
    while (fgets(line, sizeof line, f))
        if (strncmp(line, field, n) == 0 && line[n] == ':') {
            v = strtod(line + n + 1, NULL) * 1024.0;
            break;
        }
    fclose(f);
    return v;
}
