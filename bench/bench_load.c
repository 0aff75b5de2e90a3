/* bench_load.c: lugred under load, over TCP loopback only, bounded in count and time. Each
 * figure is one JSON line on stdout (progress on stderr).
 *   load        --clients N threads (default 50), each with its own lugre_client and its own
 *               session, step it --steps times (default 10,000, one step per request) while
 *               the daemon drops --drop of its replies (default 0.01). Every session's final
 *               step index must equal the steps requested, with zero errors. Reports
 *               requests/s, latency p50/p90/p99/p99.9/max over every call (retries included)
 *               and p99 over the calls answered at the first attempt.
 *   soak        (--soak-seconds S) the same clients go on stepping for S seconds, destroying
 *               and recreating their session every 5,000 steps; the daemon's resident set is
 *               sampled every 10 s and fitted with a line: the slope says whether it grows.
 *   checkpoint  (--checkpoint-sessions N) a daemon with --state-dir holds N sessions, each
 *               changed once: how long a checkpoint of all of them takes, how much loop time
 *               it used and its longest turn, the Step round trip to another session during
 *               it, the SIGTERM write and the restart that restores them.
 * The daemon is the built lugred (LUGRED_PATH, or --lugred PATH), a separate process on
 * free ports. Exit status 1 when a check fails or --max-seconds passes.
 * Usage: bench_load [--clients N] [--steps N] [--drop F] [--timeout-ms MS] [--soak-seconds S]
 *                   [--checkpoint-sessions N] [--no-load] [--max-seconds S] [--lugred PATH] */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "lugre/client.h"

#ifndef LUGRED_PATH
#define LUGRED_PATH "lugred"
#endif

typedef struct opts {
    const char *lugred;
    int clients;
    uint64_t steps;
    double drop;
    int timeout_ms;
    double soak_s;
    uint32_t ckpt_sessions;
    int no_load;
    double max_s;
} opts;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void sleep_s(double s)
{
    struct timespec ts = {(time_t)s, (long)((s - floor(s)) * 1e9)};
    nanosleep(&ts, NULL);
}

static void die(const char *what)
{
    fprintf(stderr, "bench_load: %s\n", what);
    exit(1);
}

static int cmp_dbl(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* v sorted */
static double quantile(const double *v, size_t n, double q)
{
    if (n == 0)
        return NAN;
    size_t i = (size_t)floor(q * (double)(n - 1) + 0.5);
    return v[i < n ? i : n - 1];
}

/* ---- the daemon ----------------------------------------------------------------------- */

typedef struct daemon_proc {
    pid_t pid;
    char rpc[256], pub[256];
    char log[256]; /* its stderr */
} daemon_proc;

static void start_lugred(daemon_proc *d, const char *path, const char *const *extra)
{
    int fds[2];
    if (pipe(fds) != 0)
        die("pipe");
    snprintf(d->log, sizeof d->log, "/tmp/bench_load-%d-XXXXXX", (int)getpid());
    int lfd = mkstemp(d->log);
    if (lfd < 0)
        die("mkstemp");
    d->pid = fork();
    if (d->pid == 0) {
        dup2(fds[1], 1);
        dup2(lfd, 2);
        close(fds[0]);
        close(fds[1]);
        char *argv[32] = {(char *)path,  "--rpc", "tcp://127.0.0.1:*", "--pub", "tcp://127.0.0.1:*",
                          "--log-level", "info"};
        int n = 7;
        for (int i = 0; extra && extra[i] && n < 31; i++)
            argv[n++] = (char *)extra[i];
        argv[n] = NULL;
        execv(path, argv);
        _exit(127);
    }
    close(fds[1]);
    close(lfd);
    char line[600] = "";
    size_t n = 0;
    double deadline = now_s() + 30;
    while (!strchr(line, '\n') && n < sizeof line - 1 && now_s() < deadline) {
        struct pollfd p = {.fd = fds[0], .events = POLLIN};
        if (poll(&p, 1, 100) <= 0)
            continue;
        ssize_t k = read(fds[0], line + n, sizeof line - 1 - n);
        if (k <= 0)
            break;
        n += (size_t)k;
        line[n] = '\0';
    }
    close(fds[0]);
    if (sscanf(line, "rpc=%255s pub=%255s", d->rpc, d->pub) != 2)
        die("lugred did not start (pass --lugred PATH)");
}

static int s_daemon_failed; /* a daemon exited with a non-zero status (a sanitizer report) */

/* SIGTERM; returns the seconds it took to exit. A daemon that exits with an error keeps its
 * log, and the run fails. */
static double stop_lugred(daemon_proc *d, int keep_log)
{
    double t0 = now_s();
    kill(d->pid, SIGTERM);
    int st;
    waitpid(d->pid, &st, 0);
    double t = now_s() - t0;
    if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) {
        fprintf(stderr, "bench_load: lugred exited with status %d; its log: %s\n",
                WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st), d->log);
        s_daemon_failed = 1;
        keep_log = 1;
    }
    if (!keep_log)
        unlink(d->log);
    return t;
}

static long rss_kib(pid_t pid)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%d/status", (int)pid);
    FILE *f = fopen(path, "r");
    long kb = -1;
    while (f && fgets(line, sizeof line, f))
        if (sscanf(line, "VmRSS: %ld kB", &kb) == 1)
            break;
    if (f)
        fclose(f);
    return kb;
}

/* The first line of the daemon's log containing `what`, after the first `skip` of them. */
static int find_log_line(const daemon_proc *d, const char *what, int skip, char *out, size_t len)
{
    FILE *f = fopen(d->log, "r");
    char line[1024];
    int found = 0;
    while (f && fgets(line, sizeof line, f))
        if (strstr(line, what) && skip-- <= 0) {
            snprintf(out, len, "%s", strstr(line, what));
            out[strcspn(out, "\n")] = '\0';
            found = 1;
            break;
        }
    if (f)
        fclose(f);
    return found;
}

/* ---- the clients ---------------------------------------------------------------------- */

typedef struct shared {
    const opts *o;
    const char *rpc;
    pthread_barrier_t start;
    volatile int soak_stop;
} shared;

typedef struct worker {
    shared *sh;
    int index;
    uint32_t sid;
    uint64_t at; /* step index of its session */
    double *lat; /* seconds per call, load phase */
    unsigned char *retried;
    uint64_t n_lat;
    uint64_t errors;     /* calls that failed */
    uint64_t mismatches; /* replies whose step index was not the one asked for */
    uint64_t soak_steps, soak_sessions;
    lugre_client_counters k;
    char msg[384];
} worker;

static int w_create(worker *w, lugre_client *c)
{
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.label = "bench_load";
    co.idle_timeout_s = 10; /* the spare a retried Create leaves behind expires by itself */
    lugre_session_info info;
    int rc = lugre_client_create(c, &co, &info);
    if (rc != LUGRE_OK) {
        snprintf(w->msg, sizeof w->msg, "create: %.255s", lugre_client_last_error(c)->message);
        return rc;
    }
    w->sid = info.id;
    w->at = 0;
    return LUGRE_OK;
}

static int w_step(worker *w, lugre_client *c)
{
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    int rc = lugre_client_step(c, w->sid, w->at, 1, NULL, &r);
    if (rc != LUGRE_OK) {
        w->errors++;
        snprintf(w->msg, sizeof w->msg, "step %llu of session %u: %.255s",
                 (unsigned long long)w->at, w->sid, lugre_client_last_error(c)->message);
        if (rc == LUGRE_ESTATE) /* resynchronise on the server's index */
            w->at = lugre_client_last_error(c)->current_step;
        return rc;
    }
    if (r.step_index != w->at + 1)
        w->mismatches++;
    w->at = r.step_index;
    return LUGRE_OK;
}

static void *w_main(void *arg)
{
    worker *w = arg;
    const opts *o = w->sh->o;
    lugre_client_opts co;
    lugre_client_opts_default(&co);
    co.timeout_ms = o->timeout_ms;
    co.retries = 20;
    co.name = "bench_load";
    lugre_client *c = NULL;
    if (lugre_client_new(&c, w->sh->rpc, &co) != LUGRE_OK || w_create(w, c) != LUGRE_OK) {
        w->errors++;
        pthread_barrier_wait(&w->sh->start);
        pthread_barrier_wait(&w->sh->start);
        lugre_client_destroy(&c);
        return NULL;
    }
    pthread_barrier_wait(&w->sh->start);
    lugre_client_counters k0, k1;
    for (uint64_t i = 0; i < o->steps && !o->no_load; i++) {
        lugre_client_counters_get(c, &k0);
        double t0 = now_s();
        w_step(w, c);
        w->lat[w->n_lat] = now_s() - t0;
        lugre_client_counters_get(c, &k1);
        w->retried[w->n_lat++] = k1.retries != k0.retries;
    }
    if (!o->no_load) { /* the server's own view of the session */
        lugre_session_detail d;
        if (lugre_client_get(c, w->sid, &d) != LUGRE_OK || d.info.step_index != o->steps ||
            d.counters.steps != o->steps) {
            w->mismatches++;
            snprintf(w->msg, sizeof w->msg, "session %u ends at step %llu, asked %llu", w->sid,
                     (unsigned long long)d.info.step_index, (unsigned long long)o->steps);
        }
    }
    pthread_barrier_wait(&w->sh->start); /* load done: the soak starts together */
    while (o->soak_s > 0 && !w->sh->soak_stop) {
        if (w->at >= 5000) { /* churn: a session's whole life, again and again */
            int rc = lugre_client_destroy_session(c, w->sid);
            /* Destroy is not deduplicated: NOT_FOUND after a retry means the first went in */
            if (rc != LUGRE_OK && rc != LUGRE_ENOTFOUND) {
                w->errors++;
                snprintf(w->msg, sizeof w->msg, "destroy: %.255s",
                         lugre_client_last_error(c)->message);
            }
            if (w_create(w, c) != LUGRE_OK) {
                w->errors++;
                continue; /* w->at is still >= 5000: the next turn tries again */
            }
            w->soak_sessions++;
        }
        if (w_step(w, c) == LUGRE_OK)
            w->soak_steps++;
    }
    lugre_client_counters_get(c, &w->k);
    lugre_client_destroy(&c);
    return NULL;
}

static void *s_alarm(void *arg)
{
    const opts *o = arg;
    sleep_s(o->max_s);
    fprintf(stderr, "bench_load: --max-seconds %.0f passed\n", o->max_s);
    _exit(1);
    return NULL;
}

/* ---- load and soak -------------------------------------------------------------------- */

static int run_load(const opts *o)
{
    daemon_proc d;
    char drop[32];
    snprintf(drop, sizeof drop, "%g", o->drop);
    const char *const extra[] = {"--fault-drop-replies", drop, "--fault-seed", "4242", NULL};
    start_lugred(&d, o->lugred, extra);
    long rss0 = rss_kib(d.pid);
    shared sh = {.o = o, .rpc = d.rpc};
    pthread_barrier_init(&sh.start, NULL, (unsigned)o->clients + 1);
    worker *w = calloc((size_t)o->clients, sizeof *w);
    pthread_t *th = calloc((size_t)o->clients, sizeof *th);
    for (int i = 0; i < o->clients; i++) {
        w[i].sh = &sh;
        w[i].index = i;
        w[i].lat = malloc((o->steps + 1) * sizeof(double));
        w[i].retried = malloc(o->steps + 1);
        if (!w[i].lat || !w[i].retried || pthread_create(&th[i], NULL, w_main, &w[i]) != 0)
            die("out of memory or threads");
    }
    pthread_barrier_wait(&sh.start);
    double t0 = now_s();
    fprintf(stderr, "bench_load: %d clients x %llu steps, %g of replies dropped...\n", o->clients,
            (unsigned long long)o->steps, o->drop);
    pthread_barrier_wait(&sh.start); /* every client has done its steps */
    double wall = now_s() - t0;
    long rss1 = rss_kib(d.pid);
    /* the load figures */
    uint64_t n = 0, errors = 0, mism = 0, nfirst = 0;
    for (int i = 0; i < o->clients; i++) {
        n += w[i].n_lat;
        errors += w[i].errors;
        mism += w[i].mismatches;
        if (w[i].msg[0])
            fprintf(stderr, "bench_load: client %d: %s\n", i, w[i].msg);
    }
    double *all = malloc((n + 1) * sizeof *all), *first = malloc((n + 1) * sizeof *first);
    uint64_t k = 0, retried = 0;
    for (int i = 0; i < o->clients; i++)
        for (uint64_t j = 0; j < w[i].n_lat; j++) {
            all[k++] = w[i].lat[j];
            if (w[i].retried[j])
                retried++;
            else
                first[nfirst++] = w[i].lat[j];
        }
    qsort(all, n, sizeof *all, cmp_dbl);
    qsort(first, nfirst, sizeof *first, cmp_dbl);
    int ok = errors == 0 && mism == 0 && n == (uint64_t)o->clients * o->steps;
    if (!o->no_load)
        printf("{\"bench\":\"load\",\"clients\":%d,\"steps_per_client\":%llu,\"drop\":%g,"
               "\"timeout_ms\":%d,\"requests\":%llu,\"seconds\":%.2f,\"requests_per_s\":%.0f,"
               "\"p50_ms\":%.3f,\"p90_ms\":%.3f,\"p99_ms\":%.3f,\"p999_ms\":%.3f,\"max_ms\":%.1f,"
               "\"p99_first_attempt_ms\":%.3f,\"calls_retried\":%llu,\"errors\":%llu,"
               "\"final_index_mismatches\":%llu,\"rss_kib_before\":%ld,\"rss_kib_after\":%ld,"
               "\"ok\":%s}\n",
               o->clients, (unsigned long long)o->steps, o->drop, o->timeout_ms,
               (unsigned long long)n, wall, (double)n / wall, 1e3 * quantile(all, n, 0.5),
               1e3 * quantile(all, n, 0.9), 1e3 * quantile(all, n, 0.99),
               1e3 * quantile(all, n, 0.999), 1e3 * quantile(all, n, 1.0),
               1e3 * quantile(first, nfirst, 0.99), (unsigned long long)retried,
               (unsigned long long)errors, (unsigned long long)mism, rss0, rss1,
               ok ? "true" : "false");
    fflush(stdout);
    free(all);
    free(first);

    /* the soak: the same clients go on; the resident set every 10 s */
    if (o->soak_s > 0) {
        fprintf(stderr, "bench_load: soak for %.0f s...\n", o->soak_s);
        size_t cap = (size_t)(o->soak_s / 10) + 2, ns = 0;
        double *ts = malloc(cap * sizeof *ts), *rs = malloc(cap * sizeof *rs);
        double s0 = now_s();
        for (;;) {
            double t = now_s() - s0;
            long r = rss_kib(d.pid);
            if (ns < cap) {
                ts[ns] = t;
                rs[ns++] = (double)r;
            }
            uint64_t steps = 0;
            for (int i = 0; i < o->clients; i++)
                steps += w[i].soak_steps;
            printf("{\"bench\":\"soak_sample\",\"t_s\":%.0f,\"rss_kib\":%ld,\"steps\":%llu}\n", t,
                   r, (unsigned long long)steps);
            fflush(stdout);
            if (t >= o->soak_s - 0.5)
                break;
            double next = s0 + 10.0 * (double)ns;
            if (next > now_s())
                sleep_s(next - now_s());
        }
        sh.soak_stop = 1;
        for (int i = 0; i < o->clients; i++)
            pthread_join(th[i], NULL);
        double soak_wall = now_s() - s0;
        /* least squares rss = a + b t, on all samples and on the second half */
        double fit[2];
        for (int half = 0; half < 2; half++) {
            size_t from = half ? ns / 2 : 0;
            double mt = 0, mr = 0, stt = 0, str = 0;
            for (size_t i = from; i < ns; i++)
                mt += ts[i], mr += rs[i];
            mt /= (double)(ns - from);
            mr /= (double)(ns - from);
            for (size_t i = from; i < ns; i++) {
                stt += (ts[i] - mt) * (ts[i] - mt);
                str += (ts[i] - mt) * (rs[i] - mr);
            }
            fit[half] = stt > 0 ? str / stt : 0; /* KiB per second */
        }
        double lo = rs[0], hi = rs[0];
        for (size_t i = 0; i < ns; i++) {
            lo = rs[i] < lo ? rs[i] : lo;
            hi = rs[i] > hi ? rs[i] : hi;
        }
        uint64_t steps = 0, sessions = 0, serr = 0, smism = 0, retries = 0;
        for (int i = 0; i < o->clients; i++) {
            steps += w[i].soak_steps;
            sessions += w[i].soak_sessions;
            serr += w[i].errors;
            smism += w[i].mismatches;
            retries += w[i].k.retries;
        }
        uint64_t expired = 0, held = 0;
        {
            lugre_client *sc = NULL;
            lugre_stats dst;
            if (lugre_client_new(&sc, d.rpc, NULL) == LUGRE_OK &&
                lugre_client_stats(sc, &dst) == LUGRE_OK) {
                expired = dst.sessions_expired;
                held = dst.sessions;
            }
            lugre_client_destroy(&sc);
        }
        /* flat: the fitted growth over the soak within 2 % of the resident set (noise) */
        double growth = fit[0] * soak_wall;
        int flat = fabs(growth) <= 0.02 * hi || fabs(growth) <= 1024;
        printf("{\"bench\":\"soak\",\"seconds\":%.0f,\"clients\":%d,\"steps\":%llu,"
               "\"steps_per_s\":%.0f,\"sessions_recreated\":%llu,\"errors\":%llu,"
               "\"mismatches\":%llu,\"client_retries\":%llu,\"spares_expired\":%llu,"
               "\"sessions_at_end\":%llu,\"rss_samples\":%zu,"
               "\"rss_kib_first\":%.0f,\"rss_kib_last\":%.0f,\"rss_kib_min\":%.0f,"
               "\"rss_kib_max\":%.0f,\"slope_kib_per_min\":%.2f,"
               "\"slope_second_half_kib_per_min\":%.2f,\"fitted_growth_kib\":%.0f,\"flat\":%s}\n",
               soak_wall, o->clients, (unsigned long long)steps, (double)steps / soak_wall,
               (unsigned long long)sessions, (unsigned long long)serr, (unsigned long long)smism,
               (unsigned long long)retries, (unsigned long long)expired, (unsigned long long)held,
               ns, rs[0], rs[ns - 1], lo, hi, fit[0] * 60, fit[1] * 60, growth,
               flat ? "true" : "false");
        ok = ok && serr == 0 && smism == 0 && flat;
        free(ts);
        free(rs);
    } else {
        for (int i = 0; i < o->clients; i++)
            pthread_join(th[i], NULL);
    }
    stop_lugred(&d, 0);
    for (int i = 0; i < o->clients; i++) {
        free(w[i].lat);
        free(w[i].retried);
    }
    free(w);
    free(th);
    pthread_barrier_destroy(&sh.start);
    return ok;
}

/* ---- checkpoint of many sessions ------------------------------------------------------ */

static uint32_t count_files(const char *dir)
{
    DIR *dd = opendir(dir);
    uint32_t k = 0;
    struct dirent *e;
    while (dd && (e = readdir(dd)))
        k += e->d_name[0] != '.' && !strstr(e->d_name, ".tmp");
    if (dd)
        closedir(dd);
    return k;
}

static void rm_state(const char *dir)
{
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "bench_load: could not remove %s\n", dir);
}

static void step_all(lugre_client *c, const uint32_t *ids, uint64_t *at, uint32_t n)
{
    for (uint32_t i = 0; i < n; i++) {
        lugre_step_result r;
        memset(&r, 0, sizeof r);
        if (lugre_client_step(c, ids[i], at[i], 1, NULL, &r) != LUGRE_OK)
            die("step failed");
        at[i] = r.step_index;
    }
}

static int run_checkpoint(const opts *o)
{
    char dir[256];
    snprintf(dir, sizeof dir, "/tmp/bench_load-state-XXXXXX");
    if (!mkdtemp(dir))
        die("mkdtemp");
    const char *const extra[] = {"--state-dir",
                                 dir,
                                 "--checkpoint-interval",
                                 "8",
                                 "--max-sessions",
                                 "200000",
                                 "--max-sessions-per-client",
                                 "200000",
                                 NULL};
    daemon_proc d;
    start_lugred(&d, o->lugred, extra);
    lugre_client_opts co;
    lugre_client_opts_default(&co);
    co.timeout_ms = 30000;
    co.retries = 0;
    lugre_client *c = NULL, *probe = NULL;
    if (lugre_client_new(&c, d.rpc, &co) != LUGRE_OK || lugre_client_new(&probe, d.rpc, &co))
        die("client");
    uint32_t n = o->ckpt_sessions;
    uint32_t *ids = malloc(n * sizeof *ids);
    uint64_t *at = calloc(n, sizeof *at);
    fprintf(stderr, "bench_load: %u sessions with --state-dir %s...\n", n, dir);
    for (uint32_t i = 0; i < n; i++) {
        lugre_create_opts cr;
        lugre_create_opts_init(&cr);
        lugre_session_info info;
        if (lugre_client_create(c, &cr, &info) != LUGRE_OK)
            die("create failed");
        ids[i] = info.id;
    }
    lugre_create_opts cr;
    lugre_create_opts_init(&cr);
    lugre_session_info pinfo;
    if (lugre_client_create(probe, &cr, &pinfo) != LUGRE_OK)
        die("create failed");
    /* new sessions are written at once: wait until they all are, then change each once */
    char line[1024], sess_dir[300];
    snprintf(sess_dir, sizeof sess_dir, "%s/sessions", dir);
    double deadline = now_s() + 120;
    while (count_files(sess_dir) < n + 1 && now_s() < deadline)
        sleep_s(0.1);
    step_all(c, ids, at, n);
    /* probe the loop with Step round trips until the checkpoint of them has been logged */
    uint64_t pat = 0;
    size_t np = 0, capp = 1 << 20;
    double *lat = malloc(capp * sizeof *lat);
    deadline = now_s() + 120;
    while (!find_log_line(&d, "checkpoint:", 0, line, sizeof line) && now_s() < deadline) {
        for (int i = 0; i < 200 && np < capp; i++) {
            lugre_step_result r;
            memset(&r, 0, sizeof r);
            double t0 = now_s();
            if (lugre_client_step(probe, pinfo.id, pat, 1, NULL, &r) != LUGRE_OK)
                die("probe step failed");
            lat[np++] = now_s() - t0;
            pat = r.step_index;
        }
    }
    qsort(lat, np, sizeof *lat, cmp_dbl);
    unsigned sess = 0, turns = 0;
    double total_ms = 0, loop_ms = 0, longest_ms = 0;
    if (sscanf(line, "checkpoint: %u sessions in %lf ms (loop %lf ms over %u turns, longest %lf",
               &sess, &total_ms, &loop_ms, &turns, &longest_ms) != 5)
        fprintf(stderr, "bench_load: no checkpoint line in the log: %s\n", line);
    /* every session changed again, then SIGTERM writes them all */
    step_all(c, ids, at, n);
    lugre_client_destroy(&c);
    lugre_client_destroy(&probe);
    double stop_s = stop_lugred(&d, 0);
    /* and a restart restores them */
    double t0 = now_s();
    start_lugred(&d, o->lugred, extra);
    double start_s = now_s() - t0;
    unsigned restored = 0;
    double restore_ms = NAN;
    char l[1024];
    FILE *f = fopen(d.log, "r");
    while (f && fgets(l, sizeof l, f)) {
        char *q = strstr(l, "state: ");
        if (q && strstr(q, "sessions restored"))
            sscanf(q, "state: %u sessions restored from %*s in %lf", &restored, &restore_ms);
    }
    if (f)
        fclose(f);
    stop_lugred(&d, 0);
    printf("{\"bench\":\"checkpoint\",\"sessions\":%u,\"written\":%u,\"checkpoint_ms\":%.1f,"
           "\"loop_ms\":%.2f,\"turns\":%u,\"longest_turn_ms\":%.2f,\"probe_steps\":%zu,"
           "\"probe_p50_ms\":%.3f,\"probe_p99_ms\":%.3f,\"probe_max_ms\":%.2f,"
           "\"sigterm_exit_s\":%.2f,\"restart_ready_s\":%.2f,\"restored\":%u,"
           "\"restore_ms\":%.0f}\n",
           n + 1, sess, total_ms, loop_ms, turns, longest_ms, np, 1e3 * quantile(lat, np, 0.5),
           1e3 * quantile(lat, np, 0.99), 1e3 * quantile(lat, np, 1.0), stop_s, start_s, restored,
           restore_ms);
    free(lat);
    free(ids);
    free(at);
    rm_state(dir);
    return sess >= n && restored == n + 1;
}

int main(int argc, char **argv)
{
    opts o = {.lugred = LUGRED_PATH,
              .clients = 50,
              .steps = 10000,
              .drop = 0.01,
              .timeout_ms = 100,
              .max_s = 900};
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--no-load")) {
            o.no_load = 1;
            continue;
        }
        if (!v) {
            fprintf(stderr, "bench_load: %s needs a value (see the comment at the top)\n", a);
            return 2;
        }
        i++;
        if (!strcmp(a, "--clients"))
            o.clients = atoi(v);
        else if (!strcmp(a, "--steps"))
            o.steps = strtoull(v, NULL, 10);
        else if (!strcmp(a, "--drop"))
            o.drop = atof(v);
        else if (!strcmp(a, "--timeout-ms"))
            o.timeout_ms = atoi(v);
        else if (!strcmp(a, "--soak-seconds"))
            o.soak_s = atof(v);
        else if (!strcmp(a, "--checkpoint-sessions"))
            o.ckpt_sessions = (uint32_t)strtoul(v, NULL, 10);
        else if (!strcmp(a, "--max-seconds"))
            o.max_s = atof(v);
        else if (!strcmp(a, "--lugred"))
            o.lugred = v;
        else {
            fprintf(stderr, "bench_load: unknown option %s\n", a);
            return 2;
        }
    }
    if (o.clients < 1 || o.clients > 1000 || o.steps > 100000000 || o.drop < 0 || o.drop >= 1 ||
        o.timeout_ms < 1)
        die("an option is out of range");
    signal(SIGPIPE, SIG_IGN);
    pthread_t alarm;
    if (o.max_s > 0)
        pthread_create(&alarm, NULL, s_alarm, &o);
    if (o.no_load)
        o.steps = 0;
    int ok = 1;
    if (!o.no_load || o.soak_s > 0)
        ok = run_load(&o);
    if (o.ckpt_sessions)
        ok = run_checkpoint(&o) && ok;
    return ok && !s_daemon_failed ? 0 : 1;
}
