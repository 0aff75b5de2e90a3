/* read_file.c: see read_file.h. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "read_file.h"

int read_file(const char *path, size_t max, char **data, size_t *len, char *err, size_t errlen)
{
    FILE *f = strcmp(path, "-") == 0 ? stdin : fopen(path, "rb");
    if (!f) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return -1;
    }
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    const char *why = buf ? NULL : "out of memory";
    while (!why) {
        size_t got = fread(buf + n, 1, cap - 1 - n, f); /* room for the NUL */
        n += got;
        if (got == 0)
            break;
        if (n < cap - 1)
            continue;
        char *nb = cap > max ? NULL : realloc(buf, cap * 2);
        if (!nb)
            why = cap > max ? "too large" : "out of memory";
        else
            buf = nb, cap *= 2;
    }
    if (!why && ferror(f))
        why = "read failed";
    if (f != stdin)
        fclose(f);
    if (!why && n > max)
        why = "too large";
    if (why) {
        if (!strcmp(why, "too large"))
            snprintf(err, errlen, "%s: larger than %zu bytes", path, max);
        else
            snprintf(err, errlen, "%s: %s", path, why);
        free(buf);
        return -1;
    }
    buf[n] = '\0';
    *data = buf;
    *len = n;
    return 0;
}
