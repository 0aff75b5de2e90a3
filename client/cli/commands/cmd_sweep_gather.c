/* cmd_sweep_gather.c: `lugre sweep-gather D` (also `lugre sweep --gather D`): checks that the
 * shard files `lugre sweep --out-dir D` wrote (sweep_files.h) are all there, each once, of the
 * same grid and header, each with exactly its own points in order, and joins their rows in
 * grid (index) order: the unsharded sweep's CSV, byte for byte. Missing shards are named. */
#include <dirent.h>
#include <errno.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "cli.h"
#include "clock.h"
#include "read_file.h"
#include "sweep_files.h"

#define S_MAX_LISTED 32 /* missing shards named on the error line, at most */

typedef struct s_shard {
    char *buf;  /* the whole file, NUL-terminated */
    char *rows; /* the first data row */
    char *cur;  /* the next row to write */
} s_shard;

typedef struct s_gather {
    const char *dir;
    uint64_t count;  /* shards */
    uint64_t points; /* from the identity lines */
    s_shard *shard;
    const char *grid; /* shard 0's grid text (into its buffer), up to the newline */
    size_t grid_len;
    const char *header; /* shard 0's header line, with its newline */
    size_t header_len;
} s_gather;

static int s_fail(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static int s_fail(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "lugre sweep-gather: ");
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    return CLI_EXIT_FAIL;
}

/* Lists D: the shard count and which shards are there. */
static int s_scan(s_gather *g, unsigned char **present_out, size_t *temps)
{
    DIR *d = opendir(g->dir);
    if (!d)
        return s_fail("%s: %s", g->dir, strerror(errno));
    unsigned char *present = NULL;
    char first[256] = "";
    int rc = CLI_EXIT_OK;
    struct dirent *e;
    while (rc == CLI_EXIT_OK && (e = readdir(d)) != NULL) {
        uint64_t i, n;
        if (strncmp(e->d_name, ".shard-", 7) == 0) {
            (*temps)++;
            continue;
        }
        if (sweep_file_parse_name(e->d_name, &i, &n) != 0)
            continue;
        /* Only a regular file is a shard (a folder of that name, say, is a missing shard). */
        char path[4096];
        struct stat st;
        snprintf(path, sizeof path, "%s/%s", g->dir, e->d_name);
        if (stat(path, &st) != 0 || !S_ISREG(st.st_mode))
            continue;
        if (n == 0 || i >= n) {
            rc = s_fail("%s/%s: shard index beyond its count", g->dir, e->d_name);
        } else if (!present) {
            g->count = n;
            snprintf(first, sizeof first, "%s", e->d_name);
            present = calloc((size_t)n, 1);
            if (!present)
                rc = s_fail("out of memory for %llu shards", (unsigned long long)n);
        } else if (n != g->count) {
            rc = s_fail("%s: shard files of two sweeps: %s and %s (one shard count per folder)",
                        g->dir, first, e->d_name);
        }
        if (rc == CLI_EXIT_OK)
            present[i] = 1;
    }
    closedir(d);
    if (rc == CLI_EXIT_OK && !present)
        rc = s_fail("%s: no shard files (shard-IIII-of-NNNN.csv from 'lugre sweep --out-dir')",
                    g->dir);
    if (rc != CLI_EXIT_OK) {
        free(present);
        return rc;
    }
    *present_out = present;
    return CLI_EXIT_OK;
}

/* One line naming every missing shard (the first S_MAX_LISTED of them). */
static int s_missing(const s_gather *g, const unsigned char *present)
{
    uint64_t missing = 0;
    for (uint64_t i = 0; i < g->count; i++)
        missing += !present[i];
    if (!missing)
        return CLI_EXIT_OK;
    fprintf(stderr, "lugre sweep-gather: %s: %llu of %llu shards missing:", g->dir,
            (unsigned long long)missing, (unsigned long long)g->count);
    uint64_t listed = 0;
    for (uint64_t i = 0; i < g->count && listed < S_MAX_LISTED; i++) {
        if (present[i])
            continue;
        char name[96];
        sweep_file_name(name, sizeof name, i, g->count);
        fprintf(stderr, "%s %llu (%s)", listed ? "," : "", (unsigned long long)i, name);
        listed++;
    }
    if (listed < missing)
        fprintf(stderr, " and %llu more", (unsigned long long)(missing - listed));
    fputc('\n', stderr);
    return CLI_EXIT_FAIL;
}

/* Shard i's rows (from s->rows on) are exactly the points i, i + N, i + 2N, ... */
static int s_check_rows(const s_gather *g, uint64_t i, const char *path)
{
    uint64_t want = g->points / g->count + (i < g->points % g->count ? 1 : 0);
    uint64_t k = 0;
    for (const char *r = g->shard[i].rows; *r; k++) {
        char *end;
        errno = 0;
        unsigned long long idx = strtoull(r, &end, 10);
        if (end == r || *end != ',' || errno)
            return s_fail("%s: row %llu does not start with a point index", path,
                          (unsigned long long)k + 1);
        if (k >= want || idx != i + k * g->count)
            return s_fail("%s: row %llu is point %llu, expected %s%llu", path,
                          (unsigned long long)k + 1, idx, k >= want ? "none after point " : "",
                          k >= want ? (unsigned long long)(i + (k - 1) * g->count)
                                    : (unsigned long long)(i + k * g->count));
        r = strchr(r, '\n') + 1;
    }
    if (k != want)
        return s_fail("%s: %llu rows, expected %llu: the shard did not finish", path,
                      (unsigned long long)k, (unsigned long long)want);
    return CLI_EXIT_OK;
}

/* Reads and checks shard i: its identity line against its name and shard 0's, its header, and
 * that its rows are exactly the points i, i + N, i + 2N, ... */
static int s_load(s_gather *g, uint64_t i)
{
    char name[96], path[4096];
    sweep_file_name(name, sizeof name, i, g->count);
    snprintf(path, sizeof path, "%s/%s", g->dir, name);
    size_t len = 0;
    s_shard *s = &g->shard[i];
    char err[4200];
    if (read_file(path, SIZE_MAX / 4, &s->buf, &len, err, sizeof err) != 0)
        return s_fail("%s", err);
    if (strlen(s->buf) != len)
        return s_fail("%s: a NUL byte: not a shard file", path);
    if (len == 0 || s->buf[len - 1] != '\n')
        return s_fail("%s: does not end with a newline: not a whole shard file", path);
    /* identity */
    unsigned long long fi, fn, fp;
    int off = -1;
    if (strncmp(s->buf, SWEEP_ID_PREFIX, strlen(SWEEP_ID_PREFIX)) != 0 ||
        sscanf(s->buf + strlen(SWEEP_ID_PREFIX), "shard=%llu/%llu points=%llu grid=%n", &fi, &fn,
               &fp, &off) != 3 ||
        off < 0)
        return s_fail("%s: no '%sshard=I/N points=P grid=...' first line", path, SWEEP_ID_PREFIX);
    if (fi != i || fn != g->count)
        return s_fail("%s: its first line says shard %llu/%llu", path, fi, fn);
    const char *grid = s->buf + strlen(SWEEP_ID_PREFIX) + off;
    const char *nl = strchr(grid, '\n');
    size_t grid_len = (size_t)(nl - grid);
    const char *header = nl + 1;
    const char *hnl = strchr(header, '\n');
    if (!hnl || strncmp(header, "index,", 6) != 0)
        return s_fail("%s: no CSV header line after the first line", path);
    size_t header_len = (size_t)(hnl - header) + 1;
    if (i == 0) {
        g->points = fp;
        g->grid = grid;
        g->grid_len = grid_len;
        g->header = header;
        g->header_len = header_len;
    } else {
        if (fp != g->points)
            return s_fail("%s: %llu points, but shard 0 has %llu: another sweep", path, fp,
                          (unsigned long long)g->points);
        if (grid_len != g->grid_len || memcmp(grid, g->grid, grid_len) != 0)
            return s_fail("%s: another grid than shard 0's: '%.*s' vs '%.*s'", path, (int)grid_len,
                          grid, (int)g->grid_len, g->grid);
        if (header_len != g->header_len || memcmp(header, g->header, header_len) != 0)
            return s_fail("%s: another CSV header than shard 0's", path);
    }
    s->rows = s->cur = (char *)header + header_len;
    return s_check_rows(g, i, path);
}

/* Header, then point 0, 1, 2, ...: point p is the next row of shard p % N. */
static int s_write(s_gather *g, FILE *f)
{
    fwrite(g->header, 1, g->header_len, f);
    for (uint64_t p = 0; p < g->points; p++) {
        s_shard *s = &g->shard[p % g->count];
        char *nl = strchr(s->cur, '\n');
        fwrite(s->cur, 1, (size_t)(nl - s->cur) + 1, f);
        s->cur = nl + 1;
    }
    return ferror(f) ? -1 : 0;
}

/* Every shard loaded and checked, with progress about once a second. */
static int s_load_all(s_gather *g, int quiet, double t0)
{
    double last = t0;
    int rc = CLI_EXIT_OK;
    for (uint64_t i = 0; rc == CLI_EXIT_OK && i < g->count; i++) {
        rc = s_load(g, i);
        double now = lugri_mono_s();
        if (rc == CLI_EXIT_OK && !quiet && now - last >= 1.0) {
            last = now;
            fprintf(stderr, "lugre sweep-gather: %llu/%llu shards checked, %.1f s\n",
                    (unsigned long long)i + 1, (unsigned long long)g->count, now - t0);
        }
    }
    return rc;
}

/* The joined CSV on stdout, or into --out FILE whole (a temporary name, renamed). */
static int s_output(s_gather *g, const char *out)
{
    char err[512];
    sweep_atomic a;
    if (!out) {
        if (s_write(g, stdout) != 0 || fflush(stdout) != 0)
            return s_fail("writing stdout: %s", strerror(errno));
    } else if (sweep_atomic_open(&a, out, err, sizeof err) != 0) {
        return s_fail("--out: %s", err);
    } else if (s_write(g, a.f) != 0) {
        int rc = s_fail("--out: writing %s: %s", out, strerror(errno));
        sweep_atomic_abort(&a);
        return rc;
    } else if (sweep_atomic_commit(&a, err, sizeof err) != 0) {
        return s_fail("--out: %s", err);
    }
    return CLI_EXIT_OK;
}

int cmd_sweep_gather(lugri_cli *cli, int argc, char **argv)
{
    (void)cli;
    const char *out = NULL;
    int quiet = 0;
    opt_row opts[] = {
        {ROW_STR("out", &out, "FILE", "write the joined CSV to FILE (atomically), not stdout")},
        {ROW_FLAG("quiet", &quiet, "no progress on stderr")},
        OPT_ROW_END};
    opt_spec spec = CLI_SPEC(
        "lugre sweep-gather", "D",
        "Joins the shard files that 'lugre sweep --out-dir D' wrote (D/shard-IIII-of-NNNN.csv) "
        "into the CSV the unsharded sweep prints: checks that every shard 0..N-1 is there "
        "exactly once, that all have the same grid (their first '# lugre-sweep' line) and CSV "
        "header, and that each holds exactly its points; then writes the header and the rows "
        "in index order. Exit status 1 naming the missing shards, or the file at fault. Also "
        "'lugre sweep --gather D'.",
        1, 1);
    char *pos[CLI_MAXPOS];
    int npos;
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    if (rc < 0 && !*pos[0])
        rc = opt_usage(&spec, "D: empty folder name");
    if (rc >= 0)
        return rc;

    s_gather g;
    memset(&g, 0, sizeof g);
    g.dir = pos[0];
    double t0 = lugri_mono_s();
    unsigned char *present = NULL;
    size_t temps = 0;
    rc = s_scan(&g, &present, &temps);
    if (rc == CLI_EXIT_OK)
        rc = s_missing(&g, present);
    free(present);
    if (rc != CLI_EXIT_OK)
        return rc;
    if (temps && !quiet)
        fprintf(stderr,
                "lugre sweep-gather: %s: ignoring %zu unfinished temporary file(s) (.shard-*)\n",
                g.dir, temps);
    g.shard = calloc((size_t)g.count, sizeof *g.shard);
    if (!g.shard)
        return s_fail("out of memory for %llu shards", (unsigned long long)g.count);
    rc = s_load_all(&g, quiet, t0);
    if (rc == CLI_EXIT_OK)
        rc = s_output(&g, out);
    if (rc == CLI_EXIT_OK && !quiet)
        fprintf(stderr, "lugre sweep-gather: %llu shards, %llu rows in index order -> %s, %.1f s\n",
                (unsigned long long)g.count, (unsigned long long)g.points, out ? out : "stdout",
                lugri_mono_s() - t0);
    for (uint64_t i = 0; i < g.count; i++)
        free(g.shard[i].buf);
    free(g.shard);
    return rc;
}
