/* sweep_files.h: what `lugre sweep --out-dir` writes and `lugre sweep-gather` reads.
 *
 * A shard file D/shard-IIII-of-NNNN.csv (at least four digits each) is the shard's CSV with
 * one line before it that identifies the shard and the grid:
 *
 *   # lugre-sweep shard=I/N points=P grid=<the grid's canonical arguments>
 *
 * where the grid is everything that decides the rows (lugre's version, preset, --set, --vary,
 * --until and the solver options). The gather takes every shard's line, checks that I/N is the
 * file's name and that P and the grid are the same in every file, and leaves the line out.
 *
 * Files are written atomically: a temporary file in the same folder, fsync, rename over the
 * final name, fsync of the folder. A retried shard overwrites its own file with the same
 * bytes, and a file that has its final name is whole. */
#ifndef LUGRI_CLI_SWEEP_FILES_H
#define LUGRI_CLI_SWEEP_FILES_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#define SWEEP_ID_PREFIX "# lugre-sweep "

/* "shard-IIII-of-NNNN.csv" into buf. */
void sweep_file_name(char *buf, size_t len, uint64_t index, uint64_t count);
/* Parses a directory entry: 0 with index/count when it is exactly such a name (as
 * sweep_file_name() writes it), -1 otherwise. */
int sweep_file_parse_name(const char *name, uint64_t *index, uint64_t *count);

/* A file being written atomically. */
typedef struct sweep_atomic {
    FILE *f;         /* write here */
    char tmp[4096];  /* the temporary file */
    char path[4096]; /* the final name */
} sweep_atomic;

/* Creates folder `dir` (and its parents) when missing. 0 ok, -1 with err. */
int sweep_mkdirs(const char *dir, char *err, size_t errlen);
/* Opens a temporary file beside `path`. 0 ok, -1 with err. */
int sweep_atomic_open(sweep_atomic *a, const char *path, char *err, size_t errlen);
/* Flushes, fsyncs, closes and renames it to its final name, then fsyncs the folder. 0 ok, -1
 * with err (the temporary file is removed). */
int sweep_atomic_commit(sweep_atomic *a, char *err, size_t errlen);
/* Closes and removes the temporary file; accepts an unopened or committed one. */
void sweep_atomic_abort(sweep_atomic *a);

#endif
