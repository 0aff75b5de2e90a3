/* fs.h: files and directories for the tests and the benchmarks: temporary directories, rm -rf,
 * a whole file read into memory or waited on for a text, files counted in a directory, a line
 * read from a pipe. */
#ifndef LUGRI_TEST_SUPPORT_FS_H
#define LUGRI_TEST_SUPPORT_FS_H

#include <stddef.h>
#include <stdint.h>

/* mkdtemp on "/tmp/PREFIX-XXXXXX" into buf; buf, or NULL when it cannot be made. */
char *fs_temp_dir(char *buf, size_t len, const char *prefix);
/* Removes path and everything below it (a file, or a directory tree; links are not followed),
 * going on past errors; 0, or -1 when something could not be removed. */
int fs_rm_rf(const char *path);
/* The whole file, malloc'd (the caller frees it) with a NUL after its last byte (so text can be
 * read as a string), its size in *n when n is not NULL; NULL when it cannot be read. */
uint8_t *fs_read_file(const char *path, size_t *n);
/* The entries of dir whose names do not start with '.' and end with suffix (any when suffix is
 * NULL); 0 when dir cannot be opened. */
int fs_count_files(const char *dir, const char *suffix);
/* Waits (at most timeout_s, reading it again every 20 ms) until the text of the file after its
 * first `from` bytes contains needle; 1 when it does, 0 on timeout. */
int fs_wait_for(const char *path, long from, const char *needle, double timeout_s);
/* A line from fd within timeout_s seconds, without its newline, NUL-terminated in buf; 0, or -1
 * on timeout, end of file or a line longer than len - 1. */
int fs_read_line(int fd, char *buf, size_t len, double timeout_s);

#endif
