/* bench_proc.c: the benchmarks' quantiles, and lugred as a process of its own:
 * started on free ports (support/proc.c), its resident set, the lines of its log, its exit
 * status. */
#define _GNU_SOURCE /* program_invocation_short_name: die() names the benchmark */
#include "bench_proc.h"
#include "support/proc.h"

#include <errno.h>

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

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

void start_lugred(daemon_proc *d, const char *path, const char *const *extra)
{
    snprintf(d->log, sizeof d->log, "/tmp/%s-%d-XXXXXX", program_invocation_short_name,
             (int)getpid());
    int lfd = mkstemp(d->log);
    if (lfd < 0)
        die("mkstemp");
    close(lfd);
    /* its stdout is read only for the line naming its endpoints */
    proc_daemon p;
    if (proc_lugred_start(&p, path, "info", extra, d->log, 30) != 0)
        die("lugred did not start (pass --lugred PATH)");
    close(p.out_fd);
    d->pid = p.pid;
    _Static_assert(sizeof d->rpc == sizeof p.rpc && sizeof d->pub == sizeof p.pub, "endpoints");
    memcpy(d->rpc, p.rpc, sizeof d->rpc);
    memcpy(d->pub, p.pub, sizeof d->pub);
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
