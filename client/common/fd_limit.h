/* fd_limit.h: raises the soft descriptor limit (RLIMIT_NOFILE) to the hard one, for programs
 * that accept connections (`lugre bridge`): each connection costs a descriptor before it has
 * said anything, so the default 1024 is a flood of a thousand connections away. lugred does
 * the same in server/security/fd_limit.c (docs/security.md). */
#ifndef LUGRI_COMMON_FD_LIMIT_H
#define LUGRI_COMMON_FD_LIMIT_H

/* Raises it (to fs.nr_open when the hard limit is unlimited); *before and *now: the soft limit
 * found and the one in force after. 0, or an errno when it was not raised (*now: unchanged). */
int fd_limit_raise(unsigned long long *before, unsigned long long *now);

#endif
