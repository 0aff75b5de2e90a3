/* fd_limit.h: the descriptor limit (RLIMIT_NOFILE). Each connection a peer opens costs the
 * daemon a descriptor before any handshake, so lugred raises its soft limit to the hard one at
 * start (a flood then needs tens of thousands of connections, not the default thousand), and
 * Stats reports the limit and the descriptors in use (docs/security.md). */
#ifndef LUGRI_SERVER_FD_LIMIT_H
#define LUGRI_SERVER_FD_LIMIT_H

#include <stdint.h>

#include "log.h"

typedef struct lugri_fd_limit {
    uint64_t before; /* the soft limit found */
    uint64_t soft;   /* the soft limit now */
    uint64_t hard;
    int err; /* errno of a refused raise, 0: none */
} lugri_fd_limit;

/* Raises the soft limit to the hard one (to fs.nr_open when the hard one is unlimited);
 * fills out with what it found and did. 0, or -1 when the limit could not be read. */
int lugri_fd_limit_raise(lugri_fd_limit *out);
/* One line about it: INFO with the limit the process runs with, WARN when the raise failed. */
void lugri_fd_limit_log(const lugri_fd_limit *l, const lugri_log *log);
/* The soft limit in force; 0 when unknown. */
uint64_t lugri_fd_limit_soft(void);
/* Descriptors open in this process (entries of /proc/self/fd); 0 when unknown. */
uint32_t lugri_fd_count(void);
/* 1 when fewer than margin descriptors are left below the soft limit (new connections are
 * refused then: accept() fails with EMFILE), 0 otherwise. O(1): it asks the kernel for a
 * descriptor at or above limit - margin (a copy of any_fd, closed at once); descriptors are
 * handed out lowest first, so those slots are taken only when nearly all are. */
int lugri_fd_limit_near(int any_fd, unsigned margin);

#endif
