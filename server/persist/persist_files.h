/* persist_files.h: the file operations of the state directory, each one whole: a file
 * replaced atomically (write <name>.tmp, fsync, rename over <name>, fsync the folder, so a
 * crash leaves the old file or the new one, never a mix), a file read whole up to a size,
 * folders made and probed. -1 (or LUGRE_EIO) with errno set on failure. */
#ifndef LUGRI_SERVER_PERSIST_FILES_H
#define LUGRI_SERVER_PERSIST_FILES_H

#include <stddef.h>
#include <stdint.h>

#define PATH_LEN 4096 /* any path built in the state directory */

int lugri_fs_fsync_dir(const char *path);
int lugri_fs_write_all(int fd, const uint8_t *p, size_t n);
/* folder/name replaced by len bytes of data, the one-file path above. */
int lugri_fs_replace(const char *folder, const char *name, const uint8_t *data, size_t len);
/* A malloc'd copy of path in *out (at most max bytes; larger: EFBIG). */
int lugri_fs_read(const char *path, uint8_t **out, size_t *len, size_t max);
/* Makes path (0700) unless it is a folder already; LUGRE_EIO with err. */
int lugri_fs_mkdir(const char *path, char *err, size_t errlen);
/* 0 when a file can be made in folder (made and removed again); a full disk counts as
 * writable (it is a fault the daemon rides out, not a wrong setting). -1 with err. */
int lugri_fs_probe(const char *folder, char *err, size_t errlen);

#endif
