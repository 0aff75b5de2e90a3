/* sweep_files.c: shard file names and atomic writes (see sweep_files.h). */
#include "sweep_files.h"

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

void sweep_file_name(char *buf, size_t len, uint64_t index, uint64_t count)
{
    snprintf(buf, len, "shard-%04llu-of-%04llu.csv", (unsigned long long)index,
             (unsigned long long)count);
}

int sweep_file_parse_name(const char *name, uint64_t *index, uint64_t *count)
{
    if (strncmp(name, "shard-", 6) != 0)
        return -1;
    const char *p = name + 6;
    char *end;
    if (*p < '0' || *p > '9')
        return -1;
    errno = 0;
    unsigned long long i = strtoull(p, &end, 10);
    if (errno || strncmp(end, "-of-", 4) != 0)
        return -1;
    p = end + 4;
    if (*p < '0' || *p > '9')
        return -1;
    unsigned long long n = strtoull(p, &end, 10);
    if (errno || strcmp(end, ".csv") != 0)
        return -1;
    char again[96];
    sweep_file_name(again, sizeof again, i, n);
    if (strcmp(again, name) != 0) /* leading zeros beyond four digits, a sign, ... */
        return -1;
    *index = i;
    *count = n;
    return 0;
}

int sweep_mkdirs(const char *dir, char *err, size_t errlen)
{
    char buf[4096];
    if (strlen(dir) >= sizeof buf || !*dir) {
        snprintf(err, errlen, "%.200s: bad folder name", dir);
        return -1;
    }
    snprintf(buf, sizeof buf, "%s", dir);
    for (char *p = buf + 1;; p++) {
        if (*p != '/' && *p != '\0')
            continue;
        char c = *p;
        *p = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST) {
            snprintf(err, errlen, "%.200s: %s", buf, strerror(errno));
            return -1;
        }
        *p = c;
        if (c == '\0')
            break;
    }
    struct stat st;
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)) {
        snprintf(err, errlen, "%.200s: not a folder", dir);
        return -1;
    }
    return 0;
}

/* The folder part of path ("." when there is none). */
static void s_dirname(const char *path, char *out, size_t len)
{
    const char *slash = strrchr(path, '/');
    if (!slash)
        snprintf(out, len, ".");
    else if (slash == path)
        snprintf(out, len, "/");
    else
        snprintf(out, len, "%.*s", (int)(slash - path), path);
}

int sweep_atomic_open(sweep_atomic *a, const char *path, char *err, size_t errlen)
{
    memset(a, 0, sizeof *a);
    if (strlen(path) + 16 >= sizeof a->tmp) {
        snprintf(err, errlen, "%.200s: path too long", path);
        return -1;
    }
    snprintf(a->path, sizeof a->path, "%s", path);
    /* A dot name beside the final one: same file system (so rename is atomic), and not
     * matched by the gather's shard-*.csv. */
    const char *base = strrchr(path, '/') ? strrchr(path, '/') + 1 : path;
    size_t dl = (size_t)(base - path), bl = strlen(base);
    memcpy(a->tmp, path, dl);
    a->tmp[dl] = '.';
    memcpy(a->tmp + dl + 1, base, bl);
    memcpy(a->tmp + dl + 1 + bl, ".XXXXXX", 8);
    int fd = mkstemp(a->tmp);
    if (fd < 0) {
        snprintf(err, errlen, "%.200s: %s", a->tmp, strerror(errno));
        a->tmp[0] = '\0';
        return -1;
    }
    /* mkstemp makes it 0600; give it the mode an ordinary new file would have. */
    mode_t um = umask(0);
    umask(um);
    (void)fchmod(fd, 0666 & ~um);
    a->f = fdopen(fd, "w");
    if (!a->f) {
        snprintf(err, errlen, "%.200s: %s", a->tmp, strerror(errno));
        close(fd);
        unlink(a->tmp);
        a->tmp[0] = '\0';
        return -1;
    }
    return 0;
}

int sweep_atomic_commit(sweep_atomic *a, char *err, size_t errlen)
{
    if (!a->f) {
        snprintf(err, errlen, "%.200s: not open", a->path);
        return -1;
    }
    int bad = fflush(a->f) != 0 || ferror(a->f) || fsync(fileno(a->f)) != 0;
    int e = errno;
    if (fclose(a->f) != 0 && !bad) {
        bad = 1;
        e = errno;
    }
    a->f = NULL;
    if (bad) {
        snprintf(err, errlen, "%.200s: %s", a->tmp, strerror(e));
        unlink(a->tmp);
        a->tmp[0] = '\0';
        return -1;
    }
    if (rename(a->tmp, a->path) != 0) {
        snprintf(err, errlen, "rename to %.200s: %s", a->path, strerror(errno));
        unlink(a->tmp);
        a->tmp[0] = '\0';
        return -1;
    }
    a->tmp[0] = '\0';
    char dir[4096];
    s_dirname(a->path, dir, sizeof dir);
    int dfd = open(dir, O_RDONLY | O_DIRECTORY);
    if (dfd < 0 || fsync(dfd) != 0) {
        snprintf(err, errlen, "fsync %.200s: %s", dir, strerror(errno));
        if (dfd >= 0)
            close(dfd);
        return -1;
    }
    close(dfd);
    return 0;
}

void sweep_atomic_abort(sweep_atomic *a)
{
    if (a->f)
        fclose(a->f);
    a->f = NULL;
    if (a->tmp[0])
        unlink(a->tmp);
    a->tmp[0] = '\0';
}
