/* bench_proc.c: the benchmarks' clock and quantiles, and lugred as a process of its own:
 * started on free ports, its resident set, the lines of its log, its exit status. */
#define _GNU_SOURCE /* program_invocation_short_name: die() names the benchmark */
#include "bench_proc.h"

#include <errno.h>

#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void sleep_s(double s)
{
    struct timespec ts = {(time_t)s, (long)((s - floor(s)) * 1e9)};
    nanosleep(&ts, NULL);
}

void die(const char *what)
{
    fprintf(stderr, "%s: %s\n", program_invocation_short_name, what);
    exit(1);
}

int cmp_dbl(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

double quantile(const double *v, size_t n, double q)
{
    if (n == 0)
        return NAN;
    size_t i = (size_t)floor(q * (double)(n - 1) + 0.5);
    return v[i < n ? i : n - 1];
}

/* ---- the daemon ----------------------------------------------------------------------- */

/* In the forked child: stdout to the pipe that reads its endpoints, stderr to the log. */
static _Noreturn void s_exec_lugred(const char *path, const char *const *extra, const int fds[2],
                                    int log)
{
    dup2(fds[1], 1);
    dup2(log, 2);
    close(fds[0]);
    close(fds[1]);
    char *argv[32] = {(char *)path,  "--rpc", "tcp://127.0.0.1:*", "--pub", "tcp://127.0.0.1:*",
                      "--log-level", "info"};
    int n = 7;
    for (int i = 0; extra && extra[i] && n < 31; i++)
        argv[n++] = (char *)extra[i];
    argv[n] = NULL;
    execv(path, argv);
    _exit(127);
}

/* Its first line on stdout, "rpc=... pub=...", within 30 s. */
static void s_read_endpoints(daemon_proc *d, int fd)
{
    char line[600] = "";
    size_t n = 0;
    double deadline = now_s() + 30;
    while (!strchr(line, '\n') && n < sizeof line - 1 && now_s() < deadline) {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        if (poll(&p, 1, 100) <= 0)
            continue;
        ssize_t k = read(fd, line + n, sizeof line - 1 - n);
        if (k <= 0)
            break;
        n += (size_t)k;
        line[n] = '\0';
    }
    if (sscanf(line, "rpc=%255s pub=%255s", d->rpc, d->pub) != 2)
        die("lugred did not start (pass --lugred PATH)");
}

void start_lugred(daemon_proc *d, const char *path, const char *const *extra)
{
    int fds[2];
    if (pipe(fds) != 0)
        die("pipe");
    snprintf(d->log, sizeof d->log, "/tmp/%s-%d-XXXXXX", program_invocation_short_name,
             (int)getpid());
    int lfd = mkstemp(d->log);
    if (lfd < 0)
        die("mkstemp");
    d->pid = fork();
    if (d->pid == 0)
        s_exec_lugred(path, extra, fds, lfd);
    close(fds[1]);
    close(lfd);
    s_read_endpoints(d, fds[0]);
    close(fds[0]);
}

static int s_daemon_failed;

double stop_lugred(daemon_proc *d, int keep_log)
{
    double t0 = now_s();
    kill(d->pid, SIGTERM);
    int st;
    waitpid(d->pid, &st, 0);
    double t = now_s() - t0;
    if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) {
        fprintf(stderr, "%s: lugred exited with status %d; its log: %s\n",
                program_invocation_short_name, WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st),
                d->log);
        s_daemon_failed = 1;
        keep_log = 1;
    }
    if (!keep_log)
        unlink(d->log);
    return t;
}

int lugred_failed(void)
{
    return s_daemon_failed;
}

long rss_kib(pid_t pid)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%d/status", (int)pid);
    FILE *f = fopen(path, "r");
    long kb = -1;
    while (f && fgets(line, sizeof line, f))
        if (sscanf(line, "VmRSS: %ld kB", &kb) == 1)
            break;
    if (f)
        fclose(f);
    return kb;
}

int find_log_line(const daemon_proc *d, const char *what, int skip, char *out, size_t len)
{
    FILE *f = fopen(d->log, "r");
    char line[1024];
    int found = 0;
    while (f && fgets(line, sizeof line, f))
        if (strstr(line, what) && skip-- <= 0) {
            snprintf(out, len, "%s", strstr(line, what));
            out[strcspn(out, "\n")] = '\0';
            found = 1;
            break;
        }
    if (f)
        fclose(f);
    return found;
}
