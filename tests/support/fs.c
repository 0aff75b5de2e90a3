/* fs.c: see fs.h. */
#include "clock.h"
#include "fs.h"

#include <dirent.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

char *fs_temp_dir(char *buf, size_t len, const char *prefix)
{
    snprintf(buf, len, "/tmp/%s-XXXXXX", prefix);
    return mkdtemp(buf);
}

int fs_rm_rf(const char *path)
{
    struct stat st;
    if (lstat(path, &st) != 0)
        return -1;
    if (!S_ISDIR(st.st_mode)) /* a link is removed, never followed */
        return unlink(path) == 0 ? 0 : -1;
    DIR *d = opendir(path);
    if (!d)
        return -1;
    int rc = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
            continue;
        char p[4096];
        snprintf(p, sizeof p, "%s/%s", path, e->d_name);
        rc |= fs_rm_rf(p);
    }
    closedir(d);
    return rmdir(path) == 0 ? rc : -1;
}

uint8_t *fs_read_file(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    size_t cap = 1 << 16, len = 0;
    uint8_t *b = malloc(cap);
    while (b) {
        len += fread(b + len, 1, cap - 1 - len, f); /* room for the NUL */
        if (len < cap - 1)
            break;
        uint8_t *nb = realloc(b, cap * 2);
        if (!nb) {
            free(b);
            b = NULL;
            break;
        }
        b = nb;
        cap *= 2;
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        free(b);
        return NULL;
    }
    if (b) {
        b[len] = '\0';
        if (n)
            *n = len;
    }
    return b;
}

int fs_wait_for(const char *path, long from, const char *needle, double timeout_s)
{
    double end = now_s() + timeout_s;
    do {
        size_t n = 0;
        char *s = (char *)fs_read_file(path, &n);
        int found = s && (long)n > from && strstr(s + from, needle);
        free(s);
        if (found)
            return 1;
        sleep_s(0.02);
    } while (now_s() < end);
    return 0;
}

int fs_count_files(const char *dir, const char *suffix)
{
    DIR *d = opendir(dir);
    int n = 0;
    struct dirent *e;
    while (d && (e = readdir(d))) {
        if (e->d_name[0] == '.')
            continue;
        size_t a = strlen(e->d_name), b = suffix ? strlen(suffix) : 0;
        if (!suffix || (a >= b && !strcmp(e->d_name + a - b, suffix)))
            n++;
    }
    if (d)
        closedir(d);
    return n;
}

int fs_read_line(int fd, char *buf, size_t len, double timeout_s)
{
    size_t n = 0;
    double deadline = now_s() + timeout_s;
    while (n < len - 1 && now_s() < deadline) {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        if (poll(&p, 1, 100) <= 0)
            continue;
        if (read(fd, buf + n, 1) != 1)
            return -1;
        if (buf[n] == '\n') {
            buf[n] = '\0';
            return 0;
        }
        n++;
    }
    return -1;
}
