/* read_file.h: a whole file into memory, for the commands that read what they or lugred wrote
 * (a snapshot, a sweep's shard files). */
#ifndef LUGRI_COMMON_READ_FILE_H
#define LUGRI_COMMON_READ_FILE_H

#include <stddef.h>

/* path ("-": stdin) into a malloc'd buffer *data of *len bytes, with a NUL after them (for
 * text); at most max bytes. 0, or -1 with the reason in err ("PATH: why"). */
int read_file(const char *path, size_t max, char **data, size_t *len, char *err, size_t errlen);

#endif
