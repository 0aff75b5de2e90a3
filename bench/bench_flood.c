/* bench_flood: lugred under a connection flood (docs/security.md, floods). lugred is started
 * the way a shell starts it (soft descriptor limit 1024) on free loopback ports, and measured
 * before, during and after a flood of --connections silent TCP connections on its ROUTER port:
 * the descriptors it holds, its CPU use (user + system time over --window seconds, from
 * /proc/PID/stat) and a new client's Hello latency (connect, handshake, Hello, reply; the
 * median and the largest of --hellos new clients). Two scenarios, one JSON line each:
 *   raised   lugred as shipped: it raises its soft limit to the hard one at start (this
 *            process's hard limit), so the flood is far from the limit;
 *   at_limit lugred under prlimit --nofile=1024:1024 (it cannot raise it): the flood takes
 *            every descriptor, accept() fails with EMFILE and libzmq 4.3's listener retries it
 *            at once, for ever (its CPU during the flood says how much that costs), and new
 *            clients get no answer.
 * --handshake-timeout is the bench's (default 10000 ms: the flood holds for the measurement);
 * "after" is measured once the daemon has closed the flood's connections by itself. Then
 * (raised) --rounds more floods, closed by this side once the daemon holds them, and the
 * daemon's resident set after each: a leak grows with them, an allocator's cache does not.
 * Ratios are against "before" of the same scenario, in the same run. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <sys/resource.h>

#include "lugre/client.h"
#include "support/clock.h"
#include "support/flood.h"
#include "support/proc.h"

#ifndef LUGRED_PATH
#define LUGRED_PATH "lugred"
#endif
#define MAX_HELLOS 1000

typedef struct opts {
    const char *lugred;
    unsigned connections, hellos;
    double window_s;
    const char *handshake_ms;
    int only;        /* 0: both scenarios, 1: raised, 2: at_limit */
    unsigned rounds; /* raised: floods more after "after", the resident set after each */
} opts;

typedef struct phase {
    unsigned fds;
    double cpu;      /* fraction of one core over the window */
    double cpu_loop; /* of which the poll loop's thread */
    double cpu_io;   /* and libzmq's I/O thread (the listener) */
    double hello_p50_ms, hello_max_ms;
    unsigned hello_ok;     /* Hellos answered (of o->hellos) */
    unsigned hello_failed; /* not answered in 2 s (after three the phase stops trying) */
    double old_p50_ms;     /* a Hello of the client connected before the flood (-1: failed) */
    long rss_kib;          /* the daemon's resident set */
} phase;

/* utime + stime of a /proc stat file, in seconds; 0 when unknown. */
static double s_stat_cpu(const char *path)
{
    char buf[1024];
    FILE *f = fopen(path, "r");
    if (!f)
        return 0;
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    const char *p = strrchr(buf, ')');
    unsigned long long ut = 0, st = 0;
    if (!p || sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %llu %llu", &ut, &st) != 2)
        return 0;
    return (double)(ut + st) / (double)sysconf(_SC_CLK_TCK);
}

static int s_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* CPU seconds of the daemon's threads: the loop's (the main thread) and libzmq's I/O thread
 * (the listener that accepts), from /proc/PID/task/TID/stat. */
static void s_thread_cpu(pid_t pid, double *loop, double *io)
{
    char path[96];
    *loop = proc_cpu_s(pid);
    *io = 0;
    for (int tid = pid + 1; tid < pid + 64; tid++) {
        snprintf(path, sizeof path, "/proc/%d/task/%d/comm", (int)pid, tid);
        FILE *f = fopen(path, "r");
        char name[32] = "";
        if (!f)
            continue;
        if (!fgets(name, sizeof name, f))
            name[0] = '\0';
        fclose(f);
        if (strncmp(name, "ZMQbg/IO/0", 10) == 0) {
            snprintf(path, sizeof path, "/proc/%d/task/%d/stat", (int)pid, tid);
            *io = s_stat_cpu(path);
            break;
        }
    }
}

/* The CPU the daemon uses over the window, and the Hellos of new clients after it. */
static void s_measure(const opts *o, const proc_daemon *d, lugre_client *old, phase *p)
{
    double c0 = proc_cpu_s(d->pid), t0 = now_s(), l0, io0, l1, io1;
    char path[64];
    snprintf(path, sizeof path, "/proc/%d/task/%d/stat", (int)d->pid, (int)d->pid);
    l0 = s_stat_cpu(path);
    s_thread_cpu(d->pid, &l1, &io0);
    sleep_s(o->window_s);
    double dt = now_s() - t0;
    p->cpu = (proc_cpu_s(d->pid) - c0) / dt;
    s_thread_cpu(d->pid, &l1, &io1);
    p->cpu_loop = (s_stat_cpu(path) - l0) / dt;
    p->cpu_io = (io1 - io0) / dt;
    p->fds = proc_fds(d->pid);
    p->rss_kib = proc_rss_kib(d->pid);
    double lat[MAX_HELLOS];
    unsigned n = 0;
    p->hello_ok = p->hello_failed = 0;
    for (unsigned i = 0; i < o->hellos; i++) {
        lugre_client_opts co;
        lugre_client_opts_default(&co);
        co.timeout_ms = 2000;
        co.retries = 0;
        lugre_client *c = NULL;
        double t = now_s();
        if (lugre_client_new(&c, d->rpc, &co) != LUGRE_OK)
            continue;
        int rc = lugre_client_hello(c, NULL);
        double ms = (now_s() - t) * 1e3;
        lugre_client_destroy(&c);
        if (rc == LUGRE_OK) {
            p->hello_ok++;
            lat[n++] = ms;
        } else if (++p->hello_failed == 3) {
            break; /* locked out: three are enough to say so */
        }
    }
    qsort(lat, n, sizeof lat[0], s_cmp);
    p->hello_p50_ms = n ? lat[n / 2] : -1;
    p->hello_max_ms = n ? lat[n - 1] : -1;
    n = 0;
    for (unsigned i = 0; i < o->hellos; i++) {
        double t = now_s();
        if (lugre_client_hello(old, NULL) != LUGRE_OK)
            break;
        lat[n++] = (now_s() - t) * 1e3;
    }
    qsort(lat, n, sizeof lat[0], s_cmp);
    p->old_p50_ms = n == o->hellos ? lat[n / 2] : -1;
}

static void s_print_phase(const char *name, const phase *p, const phase *base, int last)
{
    printf("\"%s\":{\"fds\":%u,\"cpu_core\":%.3f,\"cpu_loop\":%.3f,\"cpu_zmq_io\":%.3f,"
           "\"hello_ok\":%u,\"hello_failed\":%u,\"hello_p50_ms\":%.3f,\"hello_max_ms\":%.3f,"
           "\"old_client_hello_p50_ms\":%.3f,\"rss_kib\":%ld",
           name, p->fds, p->cpu, p->cpu_loop, p->cpu_io, p->hello_ok, p->hello_failed,
           p->hello_p50_ms, p->hello_max_ms, p->old_p50_ms, p->rss_kib);
    if (base && base->hello_p50_ms > 0 && p->hello_p50_ms > 0)
        printf(",\"hello_p50_vs_before\":%.2f", p->hello_p50_ms / base->hello_p50_ms);
    if (base && base->fds)
        printf(",\"fds_vs_before\":%.2f", (double)p->fds / base->fds);
    printf("}%s", last ? "" : ",");
}

static int s_scenario(const opts *o, int at_limit)
{
    char log[64];
    snprintf(log, sizeof log, "/tmp/bench_flood.%d.log", (int)getpid());
    proc_daemon d;
    const char *extra[] = {"--handshake-timeout", o->handshake_ms, NULL};
    int rc;
    if (at_limit) {
        /* a hard limit of 1024 too: it cannot raise it (prlimit sets both before exec) */
        char script[128];
        snprintf(script, sizeof script, "exec \"$0\" \"$@\" 2>>%s", log);
        char *argv[] = {"/bin/sh",
                        "-c",
                        script,
                        "/usr/bin/prlimit",
                        "--nofile=1024:1024",
                        "--",
                        (char *)o->lugred,
                        "--rpc",
                        "tcp://127.0.0.1:*",
                        "--pub",
                        "tcp://127.0.0.1:*",
                        "--handshake-timeout",
                        (char *)o->handshake_ms,
                        NULL};
        rc = proc_daemon_start(&d, argv, 20);
    } else {
        rc = flood_lugred_start(&d, o->lugred, 1024, extra, log);
    }
    if (rc != 0) {
        fprintf(stderr, "bench_flood: lugred did not start (%s)\n", at_limit ? "prlimit" : log);
        return 1;
    }
    long limit = proc_fd_soft_limit(d.pid);
    lugre_client_opts co;
    lugre_client_opts_default(&co);
    co.timeout_ms = 2000;
    co.retries = 0;
    lugre_client *old = NULL;
    if (lugre_client_new(&old, d.rpc, &co) != LUGRE_OK ||
        lugre_client_hello(old, NULL) != LUGRE_OK) {
        fprintf(stderr, "bench_flood: no Hello before the flood\n");
        lugre_client_destroy(&old);
        proc_daemon_stop(&d);
        return 1;
    }
    phase before, during, after;
    s_measure(o, &d, old, &before);
    flood f = {0};
    double t0 = now_s();
    unsigned opened = flood_open(&f, endpoint_port(d.rpc), o->connections, FLOOD_SILENT, 20);
    /* the flood is in: the daemon holds what the kernel lets it accept */
    double settle = now_s() + 5;
    unsigned last = 0, fds = proc_fds(d.pid);
    while (now_s() < settle && fds != last) {
        last = fds;
        sleep_s(0.2);
        fds = proc_fds(d.pid);
    }
    double in_s = now_s() - t0;
    s_measure(o, &d, old, &during);
    /* after: the daemon closes them by itself (the handshake timeout), or the flood ends */
    double deadline = now_s() + 120;
    while (proc_fds(d.pid) > before.fds + 4 && now_s() < deadline)
        sleep_s(0.1);
    double closed_s = now_s() - t0;
    unsigned closed_by_daemon = flood_closed_by_peer(&f);
    flood_close(&f);
    deadline = now_s() + 30;
    while (proc_fds(d.pid) > before.fds && now_s() < deadline)
        sleep_s(0.1);
    s_measure(o, &d, old, &after);
    printf("{\"scenario\":\"%s\",\"connections\":%u,\"opened\":%u,\"fd_limit\":%ld,"
           "\"handshake_timeout_ms\":%s,\"flood_in_s\":%.2f,\"closed_after_s\":%.2f,"
           "\"closed_by_daemon\":%u,\"hellos\":%u,\"window_s\":%.2f,",
           at_limit ? "at_limit" : "raised", o->connections, opened, limit, o->handshake_ms, in_s,
           closed_s, closed_by_daemon, o->hellos, o->window_s);
    s_print_phase("before", &before, NULL, 0);
    s_print_phase("during", &during, &before, 0);
    s_print_phase("after", &after, &before, 1);
    /* more floods, each closed by this side once the daemon holds it: does memory grow? */
    if (!at_limit && o->rounds) {
        printf(",\"rounds_rss_kib\":[");
        for (unsigned r = 0; r < o->rounds; r++) {
            flood g = {0};
            flood_open(&g, endpoint_port(d.rpc), o->connections, FLOOD_SILENT, 20);
            double until = now_s() + 20;
            while (proc_fds(d.pid) < before.fds + g.n && now_s() < until)
                sleep_s(0.05);
            flood_close(&g);
            until = now_s() + 20;
            while (proc_fds(d.pid) > before.fds && now_s() < until)
                sleep_s(0.05);
            printf("%s%ld", r ? "," : "", proc_rss_kib(d.pid));
        }
        printf("]");
    }
    lugre_stats stats;
    memset(&stats, 0, sizeof stats);
    (void)lugre_client_stats(old, &stats);
    printf(",\"stats\":{\"fd_limit_reached_s\":%llu,\"handshake_failures\":%llu,"
           "\"connections_accepted\":%llu}}\n",
           (unsigned long long)stats.fd_limit_reached, (unsigned long long)stats.handshake_failures,
           (unsigned long long)stats.connections_accepted);
    fflush(stdout);
    lugre_client_destroy(&old);
    int st = proc_daemon_stop(&d);
    unlink(log);
    return st == 0 ? 0 : 1;
}

static void s_usage(FILE *f)
{
    fprintf(
        f, "usage: bench_flood [--lugred PATH] [--connections N] [--hellos N] [--window S]\n"
           "                   [--handshake-timeout MS] [--only raised|at_limit] [--rounds N]\n"
           "lugred's descriptors, CPU and a new client's Hello latency before, during and\n"
           "after a flood of N silent connections (default 2000), as shipped (raised) and\n"
           "with a hard descriptor limit of 1024 (at_limit); then (raised) N more floods (default\n"
           "10), the resident set after each; one JSON line per scenario.\n");
}

int main(int argc, char **argv)
{
    opts o = {LUGRED_PATH, 2000, 20, 1.0, "10000", 0, 10};
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            s_usage(stdout);
            return 0;
        }
        if (!v) {
            fprintf(stderr, "bench_flood: %s needs a value (see --help)\n", a);
            return 2;
        }
        i++;
        if (!strcmp(a, "--lugred"))
            o.lugred = v;
        else if (!strcmp(a, "--connections"))
            o.connections = (unsigned)strtoul(v, NULL, 10);
        else if (!strcmp(a, "--hellos"))
            o.hellos = (unsigned)strtoul(v, NULL, 10);
        else if (!strcmp(a, "--window"))
            o.window_s = strtod(v, NULL);
        else if (!strcmp(a, "--handshake-timeout"))
            o.handshake_ms = v;
        else if (!strcmp(a, "--rounds"))
            o.rounds = (unsigned)strtoul(v, NULL, 10);
        else if (!strcmp(a, "--only") && (!strcmp(v, "raised") || !strcmp(v, "at_limit")))
            o.only = !strcmp(v, "raised") ? 1 : 2;
        else {
            fprintf(stderr, "bench_flood: %s %s: not an option or a bad value (see --help)\n", a,
                    v);
            return 2;
        }
    }
    if (o.connections < 1 || o.connections > 60000 || o.hellos < 1 || o.hellos > MAX_HELLOS ||
        o.rounds > 1000 || !(o.window_s > 0 && o.window_s <= 60)) {
        fprintf(stderr, "bench_flood: --connections 1..60000, --hellos 1..%d, --window (0, 60]\n",
                MAX_HELLOS);
        return 2;
    }
    if (flood_need_fds(o.connections + 256) != 0) {
        fprintf(stderr, "bench_flood: this process needs %u descriptors (ulimit -Hn)\n",
                o.connections + 256);
        return 1;
    }
    int rc = 0;
    if (o.only != 2)
        rc |= s_scenario(&o, 0);
    if (o.only != 1)
        rc |= s_scenario(&o, 1);
    return rc;
}
