/* cert.c: see lugre/cert.h. The ZPL reader takes one line at a time and keeps only the path
 * of section names above it; it understands what a certificate needs and skips the rest. */
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <sodium.h>
#include <zmq.h>

#include "lugre/cert.h"

#define MAX_DEPTH 8   /* ZPL nesting kept track of; a certificate needs 2 */
#define MAX_NAME  64  /* longest ZPL name */
#define MAX_VALUE 256 /* longest value kept (longer ones are refused) */

static const char s_z85[] = "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                            ".-:+=^!/*?&<>()[]{}@%$#";

static int s_fail(char *err, size_t errlen, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

static int s_fail(char *err, size_t errlen, const char *fmt, ...)
{
    if (err && errlen) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, errlen, fmt, ap);
        va_end(ap);
    }
    return LUGRE_EINVAL;
}

int lugre_cert_z85_key(const char *z85, uint8_t bin[LUGRE_CERT_KEY_LEN])
{
    if (!z85 || strlen(z85) != LUGRE_CERT_Z85_LEN || strspn(z85, s_z85) != LUGRE_CERT_Z85_LEN)
        return 0;
    uint8_t tmp[LUGRE_CERT_KEY_LEN];
    /* zmq_z85_decode refuses a group whose value overflows 32 bits */
    if (!zmq_z85_decode(tmp, z85))
        return 0;
    if (bin)
        memcpy(bin, tmp, sizeof tmp);
    return 1;
}

void lugre_cert_clear(lugre_cert *c)
{
    if (c)
        sodium_memzero(c->secret_key, sizeof c->secret_key);
}

/* ---- ZPL -------------------------------------------------------------------------------- */

static int s_name_char(char ch)
{
    return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
           strchr("$-_@.&+/", ch) != NULL;
}

/* One ZPL line split: depth, name, optional value. */
typedef struct s_line {
    int depth;
    char name[MAX_NAME + 1];
    int has_value;
    char value[MAX_VALUE + 1];
} s_line;

/* Parses p[0..n) (one line without its newline). 1: an item; 0: blank or comment; <0 bad. */
static int s_parse_line(const char *p, size_t n, s_line *l, int lineno, char *err, size_t errlen)
{
    if (n > 0 && p[n - 1] == '\r')
        n--;
    size_t i = 0;
    while (i < n && p[i] == ' ')
        i++;
    if (i == n || p[i] == '#')
        return 0;
    if (p[i] == '\t')
        return s_fail(err, errlen, "line %d: tab in the indentation (ZPL indents by 4 spaces)",
                      lineno);
    if (i % 4 != 0)
        return s_fail(err, errlen, "line %d: indentation of %zu spaces is not a multiple of 4",
                      lineno, i);
    l->depth = (int)(i / 4);
    size_t k = 0;
    while (i < n && s_name_char(p[i])) {
        if (k == MAX_NAME)
            return s_fail(err, errlen, "line %d: name longer than %d characters", lineno, MAX_NAME);
        l->name[k++] = p[i++];
    }
    l->name[k] = '\0';
    if (k == 0)
        return s_fail(err, errlen, "line %d: expected a name, found byte 0x%02x", lineno,
                      (unsigned char)p[i]);
    while (i < n && (p[i] == ' ' || p[i] == '\t'))
        i++;
    l->has_value = 0;
    l->value[0] = '\0';
    if (i < n && p[i] == '=') {
        i++;
        while (i < n && (p[i] == ' ' || p[i] == '\t'))
            i++;
        l->has_value = 1;
        k = 0;
        if (i < n && (p[i] == '"' || p[i] == '\'')) {
            char q = p[i++];
            while (i < n && p[i] != q) {
                if (k == MAX_VALUE)
                    return s_fail(err, errlen, "line %d: value longer than %d characters", lineno,
                                  MAX_VALUE);
                l->value[k++] = p[i++];
            }
            if (i == n)
                return s_fail(err, errlen, "line %d: %s: the quoted value does not end", lineno,
                              l->name);
            i++;
        } else {
            while (i < n && p[i] != ' ' && p[i] != '\t') {
                if (k == MAX_VALUE)
                    return s_fail(err, errlen, "line %d: value longer than %d characters", lineno,
                                  MAX_VALUE);
                l->value[k++] = p[i++];
            }
        }
        l->value[k] = '\0';
        while (i < n && (p[i] == ' ' || p[i] == '\t'))
            i++;
    }
    if (i < n && p[i] != '#')
        return s_fail(err, errlen, "line %d: unexpected text after %s", lineno, l->name);
    return 1;
}

/* Takes one key value into dst (Z85) and bin (may be NULL). */
static int s_take_key(const s_line *l, int lineno, char *dst, uint8_t *bin, char *err,
                      size_t errlen)
{
    if (*dst)
        return s_fail(err, errlen, "line %d: %s given twice", lineno, l->name);
    if (!l->has_value)
        return s_fail(err, errlen, "line %d: %s has no value", lineno, l->name);
    if (!lugre_cert_z85_key(l->value, bin))
        return s_fail(err, errlen, "line %d: %s: not a key (%zu characters; want %d of Z85)",
                      lineno, l->name, strlen(l->value), LUGRE_CERT_Z85_LEN);
    memcpy(dst, l->value, LUGRE_CERT_Z85_LEN + 1);
    return LUGRE_OK;
}

int lugre_cert_parse(lugre_cert *out, const char *text, size_t len, lugre_cert_kind kind, char *err,
                     size_t errlen)
{
    memset(out, 0, sizeof *out);
    if (!text || len == 0)
        return s_fail(err, errlen, "empty certificate");
    if (len > LUGRE_CERT_MAX_BYTES)
        return s_fail(err, errlen, "%zu bytes: larger than a certificate can be (%d)", len,
                      LUGRE_CERT_MAX_BYTES);
    if (memchr(text, '\0', len))
        return s_fail(err, errlen, "a NUL byte: not a text file");
    char path[MAX_DEPTH][MAX_NAME + 1]; /* names of the open sections by depth */
    int depth = -1, have_curve = 0, rc = LUGRE_OK;
    s_line l;
    const char *p = text, *end = text + len;
    for (int lineno = 1; p < end && rc == LUGRE_OK; lineno++) {
        const char *nl = memchr(p, '\n', (size_t)(end - p));
        size_t n = nl ? (size_t)(nl - p) : (size_t)(end - p);
        int got = s_parse_line(p, n, &l, lineno, err, errlen);
        p += n + (nl != NULL);
        if (got < 0) {
            rc = got;
            break;
        }
        if (got == 0)
            continue;
        if (l.depth > depth + 1) {
            rc = s_fail(err, errlen,
                        "line %d: %s is indented deeper than a child of the line "
                        "above",
                        lineno, l.name);
            break;
        }
        depth = l.depth;
        if (depth < MAX_DEPTH)
            snprintf(path[depth], sizeof path[depth], "%s", l.name);
        if (depth == 0 && strcmp(l.name, "curve") == 0)
            have_curve = 1;
        if (depth != 1)
            continue;
        if (strcmp(path[0], "curve") == 0 && strcmp(l.name, "public-key") == 0)
            rc = s_take_key(&l, lineno, out->public_key, out->public_bin, err, errlen);
        else if (strcmp(path[0], "curve") == 0 && strcmp(l.name, "secret-key") == 0)
            rc = s_take_key(&l, lineno, out->secret_key, NULL, err, errlen);
        else if (strcmp(path[0], "metadata") == 0 && strcmp(l.name, "name") == 0)
            snprintf(out->name, sizeof out->name, "%.63s", l.value); /* longer: cut */
    }
    sodium_memzero(&l, sizeof l); /* may hold the secret key's text */
    if (rc == LUGRE_OK && !have_curve)
        rc = s_fail(err, errlen, "no curve section");
    else if (rc == LUGRE_OK && !out->public_key[0])
        rc = s_fail(err, errlen, "the curve section has no public-key");
    else if (rc == LUGRE_OK && kind == LUGRE_CERT_SECRET && !out->secret_key[0])
        rc = s_fail(err, errlen,
                    "the curve section has no secret-key (a public certificate, "
                    "not NAME_secret)");
    else if (rc == LUGRE_OK && kind == LUGRE_CERT_PUBLIC && out->secret_key[0])
        rc = s_fail(err, errlen,
                    "holds a secret-key: give the public certificate NAME, never "
                    "NAME_secret");
    if (rc == LUGRE_OK && out->secret_key[0]) {
        char pub[LUGRE_CERT_Z85_LEN + 1];
        if (zmq_curve_public(pub, out->secret_key) != 0 || strcmp(pub, out->public_key) != 0)
            rc = s_fail(err, errlen, "secret-key does not belong to public-key");
    }
    if (rc != LUGRE_OK) {
        sodium_memzero(out, sizeof *out);
    }
    return rc;
}

int lugre_cert_load(lugre_cert *out, const char *path, lugre_cert_kind kind, char *err,
                    size_t errlen)
{
    memset(out, 0, sizeof *out);
    int fd = open(path, O_RDONLY | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return LUGRE_EIO;
    }
    struct stat st;
    const char *why_not = fstat(fd, &st) != 0                 ? strerror(errno)
                          : !S_ISREG(st.st_mode)              ? "not a regular file"
                          : st.st_size > LUGRE_CERT_MAX_BYTES ? "too large for a certificate"
                                                              : NULL;
    if (why_not) {
        snprintf(err, errlen, "%s: %s", path, why_not);
        close(fd);
        return LUGRE_EIO;
    }
    size_t cap = (size_t)st.st_size + 1, n = 0;
    char *buf = malloc(cap);
    if (!buf) {
        close(fd);
        snprintf(err, errlen, "%s: out of memory", path);
        return LUGRE_ENOMEM;
    }
    for (;;) { /* the file may change size under us: read at most cap - 1 bytes */
        ssize_t got = read(fd, buf + n, cap - 1 - n);
        if (got < 0 && errno == EINTR)
            continue;
        if (got < 0) {
            snprintf(err, errlen, "%s: %s", path, strerror(errno));
            close(fd);
            sodium_memzero(buf, cap);
            free(buf);
            return LUGRE_EIO;
        }
        if (got == 0 || (n += (size_t)got) == cap - 1)
            break;
    }
    close(fd);
    char why[200];
    int rc = lugre_cert_parse(out, buf, n, kind, why, sizeof why);
    sodium_memzero(buf, cap);
    free(buf);
    if (rc != LUGRE_OK)
        snprintf(err, errlen, "%s: %s", path, why);
    return rc;
}

/* ---- writing ---------------------------------------------------------------------------- */

int lugre_cert_generate(lugre_cert *out, const char *name)
{
    memset(out, 0, sizeof *out);
    if (zmq_curve_keypair(out->public_key, out->secret_key) != 0)
        return LUGRE_EUNIMPL; /* libzmq built without CURVE */
    if (!lugre_cert_z85_key(out->public_key, out->public_bin)) {
        lugre_cert_clear(out);
        return LUGRE_EINTERNAL;
    }
    snprintf(out->name, sizeof out->name, "%s", name ? name : "");
    for (char *c = out->name; *c; c++)
        if (*c == '"' || *c == '\'' || *c == '\\' || (unsigned char)*c < 0x20 || *c == 0x7f)
            *c = '_';
    return LUGRE_OK;
}

/* The file text of c (public or secret) into buf; returns its length or -1. */
static int s_format(const lugre_cert *c, int secret, char *buf, size_t len)
{
    char when[32] = "";
    time_t now = time(NULL);
    struct tm tm;
    if (gmtime_r(&now, &tm))
        strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S UTC", &tm);
    int n = snprintf(buf, len,
                     "#   ****  Generated on %s by lugre keygen  ****\n"
                     "#   ZeroMQ CURVE %s Certificate\n"
                     "%s"
                     "\n"
                     "metadata\n"
                     "    name = \"%s\"\n"
                     "curve\n"
                     "    public-key = \"%s\"\n",
                     when, secret ? "**Secret**" : "Public",
                     secret ? "#   DO NOT PROVIDE THIS FILE TO OTHER USERS nor change its "
                              "permissions.\n"
                            : "#   Exchange securely, or use a secure mechanism to verify the "
                              "contents\n#   of this file after exchange.\n",
                     c->name, c->public_key);
    if (n < 0 || (size_t)n >= len)
        return -1;
    if (secret) {
        int m = snprintf(buf + n, len - (size_t)n, "    secret-key = \"%s\"\n", c->secret_key);
        if (m < 0 || (size_t)(n + m) >= len)
            return -1;
        n += m;
    }
    return n;
}

static int s_write_file(const char *path, const char *data, size_t len, mode_t mode, int exact,
                        int overwrite, char *err, size_t errlen)
{
    if (overwrite && unlink(path) != 0 && errno != ENOENT) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return LUGRE_EIO;
    }
    int fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, mode);
    if (fd < 0) {
        int e = errno;
        snprintf(err, errlen, "%s: %s%s", path, strerror(e),
                 e == EEXIST ? " (--force overwrites)" : "");
        return e == EEXIST ? LUGRE_ESTATE : LUGRE_EIO;
    }
    int ok = !exact || fchmod(fd, mode) == 0;
    for (size_t done = 0; ok && done < len;) {
        ssize_t w = write(fd, data + done, len - done);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            ok = 0;
        else
            done += (size_t)w;
    }
    if (ok && fsync(fd) != 0)
        ok = 0;
    int e = errno;
    if (close(fd) != 0)
        ok = 0;
    if (!ok) {
        snprintf(err, errlen, "%s: %s", path, strerror(e));
        unlink(path);
        return LUGRE_EIO;
    }
    return LUGRE_OK;
}

int lugre_cert_save(const lugre_cert *c, const char *path, int overwrite, char *err, size_t errlen)
{
    if (!c || !path || !*path || !lugre_cert_z85_key(c->public_key, NULL))
        return s_fail(err, errlen, "nothing to save");
    char spath[4096];
    if (snprintf(spath, sizeof spath, "%s_secret", path) >= (int)sizeof spath)
        return s_fail(err, errlen, "%s: path too long", path);
    struct stat st;
    if (!overwrite && (lstat(path, &st) == 0 || (c->secret_key[0] && lstat(spath, &st) == 0))) {
        snprintf(err, errlen, "%s: exists (--force overwrites)",
                 lstat(path, &st) == 0 ? path : spath);
        return LUGRE_ESTATE;
    }
    char text[1024];
    int rc = LUGRE_OK;
    if (c->secret_key[0]) {
        int n = s_format(c, 1, text, sizeof text);
        rc = n < 0 ? s_fail(err, errlen, "%s: name too long", path)
                   : s_write_file(spath, text, (size_t)n, 0600, 1, overwrite, err, errlen);
        sodium_memzero(text, sizeof text);
        if (rc != LUGRE_OK)
            return rc;
    }
    int n = s_format(c, 0, text, sizeof text);
    rc = n < 0 ? s_fail(err, errlen, "%s: name too long", path)
               : s_write_file(path, text, (size_t)n, 0644, 0, overwrite, err, errlen);
    if (rc != LUGRE_OK && c->secret_key[0])
        unlink(spath); /* a key pair is written whole or not at all */
    return rc;
}
