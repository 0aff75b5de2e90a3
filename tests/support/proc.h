/* proc.h: programs as processes, for the tests and the benchmarks: a command to completion with
 * its output, or a daemon (lugred) in the background until its readiness line
 * ("rpc=EP pub=EP") appears on stdout. */
#ifndef LUGRI_TEST_SUPPORT_PROC_H
#define LUGRI_TEST_SUPPORT_PROC_H

#include <stddef.h>
#include <sys/types.h>

typedef struct proc_result {
    int status; /* exit code; 128 + signal when killed; -1 when it could not run */
    char *out;  /* NUL-terminated stdout, malloc'd */
    size_t out_len;
    char *err; /* NUL-terminated stderr, malloc'd */
    size_t err_len;
} proc_result;

/* Runs argv (argv[0] a path) with stdin from /dev/null; kills it after timeout_s. */
int proc_run(char *const argv[], proc_result *r, int timeout_s);
void proc_result_free(proc_result *r);

typedef struct proc_daemon {
    pid_t pid;
    int out_fd;
    char rpc[256];
    char pub[256];
} proc_daemon;

/* Starts argv and waits (at most timeout_s) for "rpc=EP pub=EP" on its stdout. A daemon still
 * running when the test program exits (a failed assertion skipped its stop) is killed then. */
int proc_daemon_start(proc_daemon *d, char *const argv[], int timeout_s);
/* lugred on free loopback ports: PATH --rpc tcp://127.0.0.1:* --pub tcp://127.0.0.1:*
 * --log-level LEVEL, then the NULL-terminated extra arguments (extra may be NULL); its stderr
 * appended to err_path when that is not NULL (else inherited). Waits as proc_daemon_start. */
int proc_lugred_start(proc_daemon *d, const char *path, const char *level, const char *const *extra,
                      const char *err_path, int timeout_s);
/* Starts argv (argv[0] a path) in the background, stdin from /dev/null, stdout and stderr into
 * the files out and err (created or truncated); its pid, or -1. */
pid_t proc_spawn_files(char *const argv[], const char *out, const char *err);
/* Waits for pid, killing it after timeout_s; its exit status, 128 + signal when killed, -1 on
 * error. */
int proc_wait(pid_t pid, double timeout_s);

/* SIGTERM, then waits; returns the exit status as proc_run does. */
int proc_daemon_stop(proc_daemon *d);

/* A TCP port of 127.0.0.1 that nothing listens on at the moment (asked of the kernel, then
 * released for the program to bind); 0 when the kernel gave none. Two calls can return the
 * same port: a caller that needs two different ones asks again. */
unsigned proc_free_port(void);

/* A field of /proc/PID/status ("VmRSS", "VmHWM") in bytes; 0 when it is not there. */
double proc_status_bytes(pid_t pid, const char *field);

#endif
