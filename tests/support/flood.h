/* flood.h: connection floods on loopback, for the tests and the benchmark of floods
 * (test_flood.c, bench/bench_flood.c): many TCP connections that say nothing, or stop half-way
 * through a ZMTP greeting or an HTTP request; and what a process holds meanwhile (descriptors,
 * CPU time, resident memory, read from /proc). The flood stops when the caller closes it. */
#ifndef LUGRI_TEST_SUPPORT_FLOOD_H
#define LUGRI_TEST_SUPPORT_FLOOD_H

#include <stddef.h>
#include <sys/types.h>

#include "support/proc.h"

typedef enum flood_kind {
    FLOOD_SILENT = 0,        /* connect, then nothing */
    FLOOD_HALF_GREETING = 1, /* the ZMTP 3 signature and major version (11 of 64 bytes) */
    FLOOD_HALF_HTTP = 2      /* a request line and one header, never the blank line */
} flood_kind;

typedef struct flood {
    int *fd;
    unsigned n, cap;
} flood;

/* Opens n connections to 127.0.0.1:port (added to f), each sending what kind says; waits at
 * most timeout_s for them to connect. Returns how many connected. */
unsigned flood_open(flood *f, unsigned port, unsigned n, flood_kind kind, double timeout_s);
/* How many of f's connections the other side has closed (EOF or reset; what it sent first,
 * a greeting, is read and ignored). */
unsigned flood_closed_by_peer(flood *f);
/* Closes them all: the flood is over. */
void flood_close(flood *f);

/* This process's soft descriptor limit raised to need (within the hard limit): 0, or -1 when
 * the hard limit is below need. */
int flood_need_fds(unsigned need);
/* lugred as proc_lugred_start() starts it, with its soft descriptor limit set to soft before
 * exec (the hard one stays this process's). */
int flood_lugred_start(proc_daemon *d, const char *path, unsigned soft, const char *const *extra,
                       const char *err_path);
/* argv in the background with its soft descriptor limit set to soft (0: this process's),
 * stdout to /dev/null and stderr appended to err_path; its pid or -1. Stop it with
 * proc_daemon_stop on a proc_daemon holding the pid. */
pid_t flood_spawn(char *const argv[], unsigned soft, const char *err_path);
/* 1 once something accepts TCP connections on 127.0.0.1:port, within timeout_s; else 0. */
int flood_wait_listening(unsigned port, double timeout_s);

/* What process pid holds: descriptors (entries of /proc/PID/fd), user + system CPU time in
 * seconds, resident memory in KiB, its soft descriptor limit (/proc/PID/limits). 0 or -1
 * when unknown. */
unsigned proc_fds(pid_t pid);
double proc_cpu_s(pid_t pid);
long proc_rss_kib(pid_t pid); /* VmRSS */
long proc_fd_soft_limit(pid_t pid);
/* The port of "tcp://HOST:PORT"; 0 when there is none. */
unsigned endpoint_port(const char *ep);

#endif
