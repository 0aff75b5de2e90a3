/* pty.c: see pty.h. */
#define _XOPEN_SOURCE 700 /* posix_openpt, grantpt, unlockpt, ptsname */
#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include "clock.h"
#include "pty.h"

pid_t pty_spawn(char *const argv[], unsigned short rows, unsigned short cols, int *master)
{
    int m = posix_openpt(O_RDWR | O_NOCTTY);
    if (m < 0)
        return -1;
    const char *slave = NULL;
    if (grantpt(m) != 0 || unlockpt(m) != 0 || !(slave = ptsname(m))) {
        close(m);
        return -1;
    }
    struct winsize ws = {.ws_row = rows, .ws_col = cols};
    ioctl(m, TIOCSWINSZ, &ws);
    pid_t pid = fork();
    if (pid < 0) {
        close(m);
        return -1;
    }
    if (pid == 0) {
        setsid();
        int fd = open(slave, O_RDWR); /* the controlling terminal of the new session */
        if (fd < 0)
            _exit(127);
        dup2(fd, 0);
        dup2(fd, 1);
        dup2(fd, 2);
        close(m);
        execv(argv[0], argv);
        _exit(127);
    }
    *master = m;
    return pid;
}

int pty_wait(int fd, char *buf, size_t cap, size_t *len, const char *needle, double timeout_s)
{
    double end = now_s() + timeout_s;
    for (;;) {
        buf[*len] = '\0';
        if (needle && strstr(buf, needle))
            return 1;
        if (now_s() >= end)
            return !needle;
        struct pollfd p = {.fd = fd, .events = POLLIN};
        if (poll(&p, 1, 100) == 1) {
            char tmp[4096];
            ssize_t n = read(fd, tmp, sizeof tmp);
            if (n <= 0)
                return !needle;
            if (*len + (size_t)n >= cap) { /* keep the tail: the frames repeat */
                size_t keep = cap / 2;
                memmove(buf, buf + *len - keep, keep);
                *len = keep;
            }
            memcpy(buf + *len, tmp, (size_t)n);
            *len += (size_t)n;
        }
    }
}
