/* bench_load.c: lugred under load, over TCP loopback only, bounded in count and time. Each
 * figure is one JSON line on stdout (progress on stderr).
 *   load        --clients N threads (default 50), each with its own lugre_client and its own
 *               session, step it --steps times (default 10,000, one step per request) while
 *               the daemon drops --drop of its replies (default 0.01). Every session's final
 *               step index must equal the steps requested, with zero errors. Reports
 *               requests/s, latency p50/p90/p99/p99.9/max over every call (retries included)
 *               and p99 over the calls answered at the first attempt.
 *   stall       (--stall-seconds S, default 3; 0: none) during the load one more session
 *               streams to a subscriber in a child process, stopped for S seconds halfway
 *               through the load: every sample delivered or counted lost (load_stall.c).
 *   soak        (--soak-seconds S) the same clients go on stepping for S seconds, destroying
 *               and recreating their session every 5,000 steps; the daemon's resident set is
 *               sampled every 10 s and fitted with a line: the slope says whether it grows.
 *   checkpoint  (--checkpoint-sessions N) a daemon with --state-dir checkpoints, is stopped
 *               and restores N sessions (load_checkpoint.c).
 *   faults      (--faults netns-drop|partition|reset) the load in a network namespace of its
 *               own with nftables faults on the daemon's ports: 5 % of packets dropped, a
 *               10 s partition halfway, 2 % of packets reset (load_faults.c). Defaults then:
 *               20 clients, 500 steps, --drop 0, --timeout-ms 250, no stall.
 * The daemon is the built lugred (LUGRED_PATH, or --lugred PATH), a separate process on
 * free ports (bench_proc.c). Exit status 1 when a check fails or --max-seconds passes.
 * Usage: bench_load [--clients N] [--steps N] [--drop F] [--timeout MS] [--stall-seconds S]
 *                   [--soak-seconds S] [--checkpoint-sessions N] [--no-load] [--max-seconds S]
 *                   [--faults netns-drop|partition|reset] [--lugred PATH] */
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bench_load.h"
#include "load_checkpoint.h"
#include "load_faults.h"
#include "bench_proc.h"
#include "load_stall.h"
#include "lugre/client.h"
#include "opt.h"

#ifndef LUGRED_PATH
#define LUGRED_PATH "lugred"
#endif

/* ---- the clients ---------------------------------------------------------------------- */

/* What the clients share with run_load. */
typedef struct shared {
    const opts *o;
    const char *rpc;
    pthread_barrier_t start; /* the clients and run_load meet here between the phases */
    volatile int soak_stop;
    load_progress progress;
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
    uint64_t steps_lost, steps_doubled; /* the daemon's step count against o->steps */
    lugre_client_counters k, k_load;    /* at the end; after the load */
    char msg[384];
} worker;

static int w_create(worker *w, lugre_client *c)
{
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.label = "bench_load";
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

/* The load: o->steps Steps, each timed and marked retried or not; then the server's own view
 * of the session. */
static void w_load(worker *w, lugre_client *c)
{
    const opts *o = w->sh->o;
    lugre_client_counters k0, k1;
    for (uint64_t i = 0; i < o->steps && !o->no_load; i++) {
        lugre_client_counters_get(c, &k0);
        double t0 = now_s();
        w_step(w, c);
        w->lat[w->n_lat] = now_s() - t0;
        lugre_client_counters_get(c, &k1);
        w->retried[w->n_lat++] = k1.retries != k0.retries;
        __atomic_fetch_add(&w->sh->progress.steps, 1, __ATOMIC_RELAXED);
    }
    if (!o->no_load) {
        lugre_session_detail d;
        int got = lugre_client_get(c, w->sid, &d) == LUGRE_OK;
        if (got && d.counters.steps < o->steps)
            w->steps_lost = o->steps - d.counters.steps;
        if (got && d.counters.steps > o->steps)
            w->steps_doubled = d.counters.steps - o->steps;
        if (!got || d.info.step_index != o->steps || d.counters.steps != o->steps) {
            w->mismatches++;
            snprintf(w->msg, sizeof w->msg, "session %u ends at step %llu, asked %llu", w->sid,
                     (unsigned long long)d.info.step_index, (unsigned long long)o->steps);
        }
    }
    lugre_client_counters_get(c, &w->k_load);
}

/* The soak: Steps until soak_stop, the session destroyed and created again every 5,000. */
static void w_soak(worker *w, lugre_client *c)
{
    while (w->sh->o->soak_s > 0 && !w->sh->soak_stop) {
        if (w->at >= 5000) { /* churn: a session's whole life, again and again */
            /* retried Destroys and Creates are answered once (Request.client_id): a retry
             * is neither NOT_FOUND nor a second session */
            int rc = lugre_client_destroy_session(c, w->sid);
            if (rc != LUGRE_OK) {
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
}

/* A client's thread; one that could not start still meets the others at every barrier. */
static void *w_main(void *arg)
{
    worker *w = arg;
    const opts *o = w->sh->o;
    lugre_client_opts co;
    lugre_client_opts_default(&co);
    co.timeout_ms = o->timeout_ms;
    co.retries = o->faults ? 400 : 20; /* under --faults: far longer than the partition */
    co.name = "bench_load";
    lugre_client *c = NULL;
    if (lugre_client_new(&c, w->sh->rpc, &co) != LUGRE_OK || w_create(w, c) != LUGRE_OK) {
        w->errors++;
        pthread_barrier_wait(&w->sh->start);
        pthread_barrier_wait(&w->sh->start);
        if (o->soak_s > 0)
            pthread_barrier_wait(&w->sh->start);
        lugre_client_destroy(&c);
        return NULL;
    }
    pthread_barrier_wait(&w->sh->start);
    w_load(w, c);
    pthread_barrier_wait(&w->sh->start); /* load done */
    /* the soak starts together, once the stall is over too */
    if (o->soak_s > 0)
        pthread_barrier_wait(&w->sh->start);
    w_soak(w, c);
    lugre_client_counters_get(c, &w->k);
    lugre_client_destroy(&c);
    return NULL;
}

/* ---- load and soak -------------------------------------------------------------------- */

/* The clients against one daemon: the load, then the soak with the same clients. */
typedef struct load_run {
    const opts *o;
    daemon_proc d;
    shared sh;
    worker *w;
    pthread_t *th;
    stall *stl;       /* NULL: no stall */
    load_faults *flt; /* NULL: no --faults */
    long rss0;        /* the daemon's resident set before the load */
} load_run;

/* Sums over the clients. */
typedef struct totals {
    uint64_t calls, errors, mismatches, soak_steps, soak_sessions, retries;
} totals;

static totals sum_clients(const load_run *r)
{
    totals t = {0, 0, 0, 0, 0, 0};
    for (int i = 0; i < r->o->clients; i++) {
        const worker *w = &r->w[i];
        t.calls += w->n_lat;
        t.errors += w->errors;
        t.mismatches += w->mismatches;
        t.soak_steps += w->soak_steps;
        t.soak_sessions += w->soak_sessions;
        t.retries += w->k.retries;
    }
    return t;
}

/* The daemon dropping replies, the stall's session and subscriber, and the clients' threads
 * waiting at sh.start. */
static void load_start(load_run *r, const opts *o)
{
    memset(r, 0, sizeof *r);
    r->o = o;
    char drop[32];
    snprintf(drop, sizeof drop, "%g", o->drop);
    /* a PUB queue of 20 batches, as in test_faults: only the stalled subscriber streams */
    const char *const extra[] = {
        "--fault-drop-replies", drop, "--fault-seed", "4242", "--pub-hwm", "20", NULL};
    start_lugred(&r->d, o->lugred, extra);
    r->rss0 = rss_kib(r->d.pid);
    r->sh.o = o;
    r->sh.rpc = r->d.rpc;
    if (o->faults && !o->no_load)
        r->flt = faults_start(o, &r->sh.progress, &r->d);
    if (o->stall_s > 0 && !o->no_load)
        r->stl = stall_start(o, &r->sh.progress, &r->d);
    pthread_barrier_init(&r->sh.start, NULL, (unsigned)o->clients + 1);
    r->w = calloc((size_t)o->clients, sizeof *r->w);
    r->th = calloc((size_t)o->clients, sizeof *r->th);
    for (int i = 0; i < o->clients; i++) {
        worker *w = &r->w[i];
        w->sh = &r->sh;
        w->index = i;
        w->lat = malloc((o->steps + 1) * sizeof(double));
        w->retried = malloc(o->steps + 1);
        if (!w->lat || !w->retried || pthread_create(&r->th[i], NULL, w_main, w) != 0)
            die("out of memory or threads");
    }
}

/* Every call's latency and those answered at the first attempt, each sorted. */
typedef struct latencies {
    double *all, *first;
    uint64_t n, nfirst, retried;
} latencies;

static latencies gather_latencies(const load_run *r, uint64_t n)
{
    latencies l = {malloc((n + 1) * sizeof(double)), malloc((n + 1) * sizeof(double)), n, 0, 0};
    uint64_t k = 0;
    for (int i = 0; i < r->o->clients; i++)
        for (uint64_t j = 0; j < r->w[i].n_lat; j++) {
            l.all[k++] = r->w[i].lat[j];
            if (r->w[i].retried[j])
                l.retried++;
            else
                l.first[l.nfirst++] = r->w[i].lat[j];
        }
    qsort(l.all, n, sizeof *l.all, cmp_dbl);
    qsort(l.first, l.nfirst, sizeof *l.first, cmp_dbl);
    return l;
}

/* The "load" line (not with --no-load); 1 when every call succeeded at the index asked. */
static int load_report(const load_run *r, double wall, long rss1)
{
    const opts *o = r->o;
    for (int i = 0; i < o->clients; i++)
        if (r->w[i].msg[0])
            fprintf(stderr, "bench_load: client %d: %s\n", i, r->w[i].msg);
    totals t = sum_clients(r);
    latencies l = gather_latencies(r, t.calls);
    uint64_t n = l.n;
    int ok = t.errors == 0 && t.mismatches == 0 && n == (uint64_t)o->clients * o->steps;
    if (!o->no_load)
        printf("{\"bench\":\"load\",\"clients\":%d,\"steps_per_client\":%llu,\"drop\":%g,"
               "\"timeout_ms\":%d,\"requests\":%llu,\"seconds\":%.2f,\"requests_per_s\":%.0f,"
               "\"p50_ms\":%.3f,\"p90_ms\":%.3f,\"p99_ms\":%.3f,\"p999_ms\":%.3f,\"max_ms\":%.1f,"
               "\"p99_first_attempt_ms\":%.3f,\"calls_retried\":%llu,\"errors\":%llu,"
               "\"final_index_mismatches\":%llu,\"rss_kib_before\":%ld,\"rss_kib_after\":%ld,"
               "\"ok\":%s}\n",
               o->clients, (unsigned long long)o->steps, o->drop, o->timeout_ms,
               (unsigned long long)n, wall, (double)n / wall, 1e3 * quantile(l.all, n, 0.5),
               1e3 * quantile(l.all, n, 0.9), 1e3 * quantile(l.all, n, 0.99),
               1e3 * quantile(l.all, n, 0.999), 1e3 * quantile(l.all, n, 1.0),
               1e3 * quantile(l.first, l.nfirst, 0.99), (unsigned long long)l.retried,
               (unsigned long long)t.errors, (unsigned long long)t.mismatches, r->rss0, rss1,
               ok ? "true" : "false");
    fflush(stdout);
    free(l.all);
    free(l.first);
    return ok;
}

/* The clients' load, with the stall beside it; its report and the stall's. */
static int load_run_clients(load_run *r)
{
    const opts *o = r->o;
    pthread_barrier_wait(&r->sh.start);
    double t0 = now_s();
    fprintf(stderr, "bench_load: %d clients x %llu steps, %g of replies dropped...\n", o->clients,
            (unsigned long long)o->steps, o->drop);
    if (r->stl)
        stall_run(r->stl);
    pthread_barrier_wait(&r->sh.start); /* every client has done its steps */
    double wall = now_s() - t0;
    __atomic_store_n(&r->sh.progress.done, 1, __ATOMIC_RELAXED);
    int ok = load_report(r, wall, rss_kib(r->d.pid));
    if (r->stl)
        ok = stall_finish(r->stl) && ok;
    if (r->flt) {
        faults_figures fig = {.seconds = wall};
        for (int i = 0; i < o->clients; i++) {
            const worker *w = &r->w[i];
            fig.requests += w->k_load.requests;
            fig.attempts += w->k_load.attempts;
            fig.retries += w->k_load.retries;
            fig.reconnects += w->k_load.reconnects;
            fig.timeouts += w->k_load.timeouts;
            fig.steps_asked += o->steps;
            fig.steps_lost += w->steps_lost;
            fig.steps_doubled += w->steps_doubled;
            fig.errors += w->errors + w->mismatches;
        }
        ok = faults_finish(r->flt, &fig) && ok;
        r->flt = NULL;
    }
    return ok;
}

static void load_join(load_run *r)
{
    for (int i = 0; i < r->o->clients; i++)
        pthread_join(r->th[i], NULL);
}

static void load_stop(load_run *r)
{
    stop_lugred(&r->d, 0);
    for (int i = 0; i < r->o->clients; i++) {
        free(r->w[i].lat);
        free(r->w[i].retried);
    }
    free(r->w);
    free(r->th);
    pthread_barrier_destroy(&r->sh.start);
}

/* The daemon's resident set and heap in use (KiB) at t seconds into the soak. */
typedef struct soak_samples {
    size_t cap, n;
    double *t, *rss, *heap;
} soak_samples;

/* One sample every 10 s, each a "soak_sample" line, until o->soak_s. The heap's figures are
 * the daemon's allocator's, asked of it by sc. */
static void soak_sampling(load_run *r, lugre_client *sc, soak_samples *s, double s0)
{
    for (;;) {
        double t = now_s() - s0;
        long rss = rss_kib(r->d.pid);
        lugre_stats hst;
        memset(&hst, 0, sizeof hst);
        if (sc)
            (void)lugre_client_stats(sc, &hst);
        if (s->n < s->cap) {
            s->t[s->n] = t;
            s->heap[s->n] = (double)hst.heap_in_use_bytes / 1024.0;
            s->rss[s->n++] = (double)rss;
        }
        printf("{\"bench\":\"soak_sample\",\"t_s\":%.0f,\"rss_kib\":%ld,"
               "\"heap_in_use_kib\":%.0f,\"heap_held_kib\":%.0f,\"sessions\":%u,"
               "\"steps\":%llu}\n",
               t, rss, (double)hst.heap_in_use_bytes / 1024.0, (double)hst.heap_held_bytes / 1024.0,
               hst.sessions, (unsigned long long)sum_clients(r).soak_steps);
        fflush(stdout);
        if (t >= r->o->soak_s - 0.5)
            break;
        double next = s0 + 10.0 * (double)s->n;
        if (next > now_s())
            sleep_s(next - now_s());
    }
}

/* The least-squares slope of y over t on samples [from, n), per second. */
static double s_slope(const double *t, const double *y, size_t from, size_t n)
{
    double mt = 0, my = 0, stt = 0, sty = 0;
    for (size_t i = from; i < n; i++)
        mt += t[i], my += y[i];
    mt /= (double)(n - from);
    my /= (double)(n - from);
    for (size_t i = from; i < n; i++) {
        stt += (t[i] - mt) * (t[i] - mt);
        sty += (t[i] - mt) * (y[i] - my);
    }
    return stt > 0 ? sty / stt : 0;
}

/* Lines fitted to the resident set (on all samples and after the warm-up) and to the heap. */
typedef struct soak_fit {
    double warm_s;                        /* the warm-up */
    size_t warm;                          /* the first sample after it */
    double slope, slope_warm, heap_slope; /* KiB per second */
    double lo, hi;                        /* the resident set after the warm-up */
    double growth;                        /* fitted over the samples after the warm-up, KiB */
} soak_fit;

/* The warm-up is the first fifth of the soak (at most 60 s), while the allocator settles into
 * the churn of sessions destroyed and created that the load phase did not have. */
static soak_fit fit_samples(const soak_samples *s, double soak_s)
{
    soak_fit f;
    f.warm_s = soak_s / 5 < 60 ? soak_s / 5 : 60;
    f.warm = 0;
    while (f.warm < s->n && s->t[f.warm] < f.warm_s - 0.5)
        f.warm++;
    if (s->n - f.warm < 3)
        f.warm = 0;
    f.slope = s_slope(s->t, s->rss, 0, s->n);
    f.slope_warm = s_slope(s->t, s->rss, f.warm, s->n);
    f.heap_slope = s_slope(s->t, s->heap, f.warm, s->n);
    f.lo = f.hi = s->rss[f.warm];
    for (size_t i = f.warm; i < s->n; i++) {
        f.lo = s->rss[i] < f.lo ? s->rss[i] : f.lo;
        f.hi = s->rss[i] > f.hi ? s->rss[i] : f.hi;
    }
    f.growth = f.slope_warm * (s->t[s->n - 1] - s->t[f.warm]);
    return f;
}

/* The "soak" line; 1 when no call failed, the resident set is flat and no session was left
 * behind. */
static int soak_report(const load_run *r, lugre_client *sc, const soak_samples *s, double wall)
{
    const opts *o = r->o;
    soak_fit f = fit_samples(s, o->soak_s);
    totals t = sum_clients(r);
    uint64_t expired = 0, held = 0, replayed = 0;
    lugre_stats dst;
    if (sc && lugre_client_stats(sc, &dst) == LUGRE_OK) {
        expired = dst.sessions_expired;
        held = dst.sessions;
        replayed = dst.retries_replayed;
    }
    /* flat: after the warm-up, the fitted growth within 1 % of the resident set (the noise of
     * one 4 KiB page here and there), and not one session more than the clients hold (a
     * retried Create left behind would be one) */
    int flat = fabs(f.growth) <= 0.01 * f.hi;
    int no_orphans = held == (uint64_t)o->clients && expired == 0;
    printf("{\"bench\":\"soak\",\"seconds\":%.0f,\"clients\":%d,\"steps\":%llu,"
           "\"steps_per_s\":%.0f,\"sessions_recreated\":%llu,\"errors\":%llu,"
           "\"mismatches\":%llu,\"client_retries\":%llu,\"retries_replayed\":%llu,"
           "\"sessions_expired\":%llu,\"sessions_at_end\":%llu,\"rss_samples\":%zu,"
           "\"warmup_s\":%.0f,\"rss_kib_first\":%.0f,\"rss_kib_after_warmup\":%.0f,"
           "\"rss_kib_last\":%.0f,\"rss_kib_min_after_warmup\":%.0f,"
           "\"rss_kib_max_after_warmup\":%.0f,\"slope_kib_per_min\":%.2f,"
           "\"slope_after_warmup_kib_per_min\":%.2f,\"fitted_growth_after_warmup_kib\":%.0f,"
           "\"heap_in_use_kib_after_warmup\":%.0f,\"heap_in_use_kib_last\":%.0f,"
           "\"heap_slope_after_warmup_kib_per_min\":%.2f,\"flat\":%s}\n",
           wall, o->clients, (unsigned long long)t.soak_steps, (double)t.soak_steps / wall,
           (unsigned long long)t.soak_sessions, (unsigned long long)t.errors,
           (unsigned long long)t.mismatches, (unsigned long long)t.retries,
           (unsigned long long)replayed, (unsigned long long)expired, (unsigned long long)held,
           s->n, f.warm_s, s->rss[0], s->rss[f.warm], s->rss[s->n - 1], f.lo, f.hi, f.slope * 60,
           f.slope_warm * 60, f.growth, s->heap[f.warm], s->heap[s->n - 1], f.heap_slope * 60,
           flat ? "true" : "false");
    if (!no_orphans)
        fprintf(stderr, "bench_load: %llu sessions at the end for %d clients (%llu expired)\n",
                (unsigned long long)held, o->clients, (unsigned long long)expired);
    return t.errors == 0 && t.mismatches == 0 && flat && no_orphans;
}

/* The same clients go on for o->soak_s; the daemon's resident set every 10 s. */
static int run_soak(load_run *r)
{
    const opts *o = r->o;
    fprintf(stderr, "bench_load: soak for %.0f s...\n", o->soak_s);
    soak_samples s = {.cap = (size_t)(o->soak_s / 10) + 2};
    s.t = malloc(s.cap * sizeof *s.t);
    s.rss = malloc(s.cap * sizeof *s.rss);
    s.heap = malloc(s.cap * sizeof *s.heap);
    lugre_client *sc = NULL; /* asks the daemon for its allocator's figures */
    if (lugre_client_new(&sc, r->d.rpc, NULL) != LUGRE_OK)
        sc = NULL;
    pthread_barrier_wait(&r->sh.start); /* the clients go on */
    double s0 = now_s();
    soak_sampling(r, sc, &s, s0);
    r->sh.soak_stop = 1;
    load_join(r);
    int ok = soak_report(r, sc, &s, now_s() - s0);
    free(s.t);
    free(s.rss);
    free(s.heap);
    lugre_client_destroy(&sc);
    return ok;
}

static int run_load(const opts *o)
{
    load_run r;
    load_start(&r, o);
    int ok = load_run_clients(&r);
    if (o->soak_s > 0)
        ok = run_soak(&r) && ok;
    else
        load_join(&r);
    load_stop(&r);
    return ok;
}

static void *s_alarm(void *arg)
{
    const opts *o = arg;
    sleep_s(o->max_s);
    fprintf(stderr, "bench_load: --max-seconds %.0f passed\n", o->max_s);
    _exit(1);
    return NULL;
}

/* The command line: -1 to go on, else the exit status (0 after --help, 2 after an error). */
static int s_parse(opts *o, int argc, char **argv)
{
    uint64_t ckpt = 0;
    const char *faults = NULL;
    opt_row rows[] = {
        {ROW_INT("clients", &o->clients, "N",
                 "clients, each stepping its own session (default 50)"),
         ROW_RANGE(1, 1000)},
        {ROW_UINT("steps", &o->steps, "N", "Steps per client (default 10000)"),
         ROW_RANGE(0, 100000000)},
        {ROW_DBL("drop", &o->drop, "F", "fraction of replies the daemon drops (default 0.01)"),
         ROW_FLAGS(OPT_BOUNDED | OPT_MAX_OPEN), .min = 0, .max = 1},
        {ROW_INT("timeout", &o->timeout_ms, "MS", "the clients' reply timeout (default 100)"),
         ROW_RANGE(1, 3600000)},
        {ROW_INT("timeout-ms", &o->timeout_ms, "MS", NULL), .alias_of = "timeout"},
        {ROW_DBL("stall-seconds", &o->stall_s, "S",
                 "how long the stalled subscriber stops halfway (default 3; 0: no stall)"),
         ROW_RANGE(0, 600)},
        {ROW_DBL("soak-seconds", &o->soak_s, "S",
                 "soak this long more, sessions destroyed and created again every 5000 steps; "
                 "the daemon's resident set every 10 s must stay flat within 1 %"),
         ROW_RANGE(0, HUGE_VAL)},
        {ROW_UINT("checkpoint-sessions", &ckpt, "N",
                  "sessions written by a --state-dir daemon (1000 to 1000000; the daemon logs "
                  "the checkpoint figures this reads only from 1000 sessions on)"),
         ROW_RANGE(1000, 1000000)},
        {ROW_FLAG("no-load", &o->no_load,
                  "skip the load (for --soak-seconds or "
                  "--checkpoint-sessions alone)")},
        {ROW_DBL("max-seconds", &o->max_s, "S", "fail once this long has passed (default 900)"),
         ROW_RANGE(0, HUGE_VAL)},
        {ROW_STR("lugred", &o->lugred, "PATH", "the daemon to load (default: the one built here)")},
        {ROW_STR("faults", &faults, "MODE",
                 "netns-drop, partition or reset: the load in a network namespace of its own "
                 "(unshare -n, root) with nftables on the daemon's ports: 5 % of packets dropped, "
                 "a 10 s partition halfway, 2 % of packets reset; defaults then 20 clients, 500 "
                 "steps, --drop 0, --timeout 250, no stall (exit status 77 without a namespace)")},
        OPT_ROW_END};
    opt_spec spec = {
        .prog = "bench_load",
        .args = "",
        .summary =
            "lugred under load over TCP loopback, one JSON line per figure on stdout:\n"
            "  load        N clients each step their own session --steps times while the\n"
            "              daemon drops --drop of its replies; every final step index\n"
            "              must equal the steps asked, with no errors\n"
            "  stall       meanwhile one more session streams (ring 4096, batches of 64)\n"
            "              to a subscriber in a child process, stopped halfway through the\n"
            "              load for --stall-seconds while 400000 samples stream: in order,\n"
            "              delivered + lost = produced, what the ring held recovered by\n"
            "              ReadTrace, the rest counted lost\n"
            "  soak        --soak-seconds S more of it; the resident set fitted with a\n"
            "              line after a warm-up of S/5 (at most 60 s)\n"
            "  checkpoint  --checkpoint-sessions N sessions written by a --state-dir daemon\n"
            "  faults      --faults MODE: the load under nftables faults; the \"faults\"\n"
            "              line: requests, retries, partitions and resets survived, steps\n"
            "              lost and doubled",
        .summary_raw = 1,
        .max_pos = 0,
        .epilog = "\nExit status 1 when a check fails or --max-seconds passes.\n"};
    int rc = opt_parse_exit(&spec, rows, argc, argv);
    if (rc >= 0)
        return rc;
    o->ckpt_sessions = (uint32_t)ckpt;
    if (faults && (o->faults = faults_kind(faults)) <= 0) {
        fprintf(stderr, "bench_load: --faults: '%s' is not netns-drop, partition or reset\n",
                faults);
        return 2;
    }
    return -1;
}

int main(int argc, char **argv)
{
    opts o = {.lugred = LUGRED_PATH,
              .clients = 50,
              .steps = 10000,
              .drop = 0.01,
              .timeout_ms = 100,
              .max_s = 900,
              .stall_s = 3,
              .argv0 = argv[0]};
    if (argc == 6 && !strcmp(argv[1], STALL_CHILD_OPTION))
        return stall_child_main(argv + 2);
    for (int i = 1; i + 1 < argc; i++)
        if (!strcmp(argv[i], "--faults")) { /* its defaults, before the options override them */
            o.clients = 20;
            o.steps = 500;
            o.drop = 0;
            o.timeout_ms = 250;
            o.stall_s = 0;
        }
    int rc = s_parse(&o, argc, argv);
    if (rc >= 0)
        return rc;
    if (o.faults && (rc = faults_enter(argv)) >= 0)
        return rc; /* the run inside the namespace, or 77: none */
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
    return ok && !lugred_failed() ? 0 : 1;
}
