/* pty.h: a program on a pseudo-terminal of the test's own, for the tests of what the tools
 * draw on a terminal (lugre monitor): the program sees a controlling terminal of rows x cols,
 * the test reads the screen from the master side and types keys into it. */
#ifndef LUGRI_TEST_SUPPORT_PTY_H
#define LUGRI_TEST_SUPPORT_PTY_H

#include <stddef.h>
#include <sys/types.h>

/* Starts argv (argv[0] a path) in a new session whose controlling terminal (stdin, stdout,
 * stderr) is a new pty of rows x cols; its pid, the master side in *master (the caller closes
 * it), or -1 when the pty or the process cannot be made. */
pid_t pty_spawn(char *const argv[], unsigned short rows, unsigned short cols, int *master);

/* Reads the master fd into buf[0..cap) (at *len bytes so far; the tail is kept when it is full:
 * the frames repeat) until needle appears in it, within timeout_s. 1 when it appeared; with
 * needle NULL it only drains the output, until the timeout or the end, and returns 1. */
int pty_wait(int fd, char *buf, size_t cap, size_t *len, const char *needle, double timeout_s);

#endif
