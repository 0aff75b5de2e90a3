/* bench_proc.h: what the benchmarks that drive lugred share (bench_load's scenarios,
 * bench_service): quantiles, and lugred run as a separate process on free loopback
 * ports (its stderr kept in a log file). */
#ifndef LUGRI_BENCH_PROC_H
#define LUGRI_BENCH_PROC_H

#include <stddef.h>
#include <sys/types.h>

#include "support/clock.h" /* now_s, sleep_s */

_Noreturn void die(const char *what); /* "PROGRAM: what" on stderr, exit status 1 */

int cmp_dbl(const void *a, const void *b);            /* for qsort, ascending */
double quantile(const double *v, size_t n, double q); /* v sorted; NAN when n is 0 */

typedef struct daemon_proc {
    pid_t pid;
    char rpc[256], pub[256];
    char log[256]; /* its stderr */
} daemon_proc;

/* Starts path on free ports with --log-level info and the NULL-terminated extra arguments,
 * and waits for the line that names its endpoints. Dies if it does not come. */
void start_lugred(daemon_proc *d, const char *path, const char *const *extra);
/* SIGTERM; returns the seconds it took to exit. A daemon that exits with an error keeps its
 * log, and lugred_failed() says so. */
double stop_lugred(daemon_proc *d, int keep_log);
int lugred_failed(void); /* a daemon exited with a non-zero status (a sanitizer report) */

long rss_kib(pid_t pid); /* the resident set, -1 when unknown */
/* The first line of the daemon's log containing `what`, after the first `skip` of them. */
int find_log_line(const daemon_proc *d, const char *what, int skip, char *out, size_t len);

#endif
