/* load_checkpoint.c: bench_load's checkpoint of many sessions.
 *   checkpoint  (--checkpoint-sessions N) a daemon with --state-dir holds N sessions, each
 *               changed once: how long a checkpoint of all of them takes, how much loop time
 *               it used and its longest turn, the Step round trip to another session during
 *               it, the SIGTERM write and the restart that restores them. */
#include "load_checkpoint.h"

#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_proc.h"
#include "support/fs.h"
#include "lugre/client.h"

typedef struct ckpt_figures {
    unsigned sessions, turns; /* from the daemon's "checkpoint:" line */
    double total_ms, loop_ms, longest_ms;
    double *lat; /* the probe's Step round trips, sorted */
    size_t np;
    double stop_s, start_s; /* the SIGTERM exit, the restart until ready */
    unsigned restored;
    double restore_ms;
} ckpt_figures;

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
    if (fs_rm_rf(dir) != 0)
        fprintf(stderr, "bench_load: could not remove %s\n", dir);
}

static uint32_t create_one(lugre_client *c)
{
    lugre_create_opts cr;
    lugre_create_opts_init(&cr);
    lugre_session_info info;
    if (lugre_client_create(c, &cr, &info) != LUGRE_OK)
        die("create failed");
    return info.id;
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

/* Steps session sid by round trips until the checkpoint has been logged (at most 120 s):
 * how long the loop kept the probe waiting meanwhile. */
static void probe_until_logged(ckpt_figures *f, const daemon_proc *d, lugre_client *probe,
                               uint32_t sid)
{
    char line[1024] = "";
    uint64_t pat = 0;
    size_t capp = 1 << 20;
    f->lat = malloc(capp * sizeof *f->lat);
    double deadline = now_s() + 120;
    while (!find_log_line(d, "checkpoint:", 0, line, sizeof line) && now_s() < deadline) {
        for (int i = 0; i < 200 && f->np < capp; i++) {
            lugre_step_result r;
            memset(&r, 0, sizeof r);
            double t0 = now_s();
            if (lugre_client_step(probe, sid, pat, 1, NULL, &r) != LUGRE_OK)
                die("probe step failed");
            f->lat[f->np++] = now_s() - t0;
            pat = r.step_index;
        }
    }
    qsort(f->lat, f->np, sizeof *f->lat, cmp_dbl);
    if (sscanf(line, "checkpoint: %u sessions in %lf ms (loop %lf ms over %u turns, longest %lf",
               &f->sessions, &f->total_ms, &f->loop_ms, &f->turns, &f->longest_ms) != 5)
        fprintf(stderr, "bench_load: no checkpoint line in the log: %s\n", line);
}

/* n sessions and the probe's, each written once and then changed once; then the probe
 * until the checkpoint of those changes is logged, and every session changed again. */
static void checkpoint_sessions(ckpt_figures *f, const daemon_proc *d, uint32_t n, const char *dir)
{
    lugre_client_opts co;
    lugre_client_opts_default(&co);
    co.timeout_ms = 30000;
    co.retries = 0;
    lugre_client *c = NULL, *probe = NULL;
    if (lugre_client_new(&c, d->rpc, &co) != LUGRE_OK || lugre_client_new(&probe, d->rpc, &co))
        die("client");
    uint32_t *ids = malloc(n * sizeof *ids);
    uint64_t *at = calloc(n, sizeof *at);
    fprintf(stderr, "bench_load: %u sessions with --state-dir %s...\n", n, dir);
    for (uint32_t i = 0; i < n; i++)
        ids[i] = create_one(c);
    uint32_t probe_id = create_one(probe);
    /* new sessions are written at once: wait until they all are, then change each once */
    char sess_dir[300];
    snprintf(sess_dir, sizeof sess_dir, "%s/sessions", dir);
    double deadline = now_s() + 120;
    while (count_files(sess_dir) < n + 1 && now_s() < deadline)
        sleep_s(0.1);
    step_all(c, ids, at, n);
    probe_until_logged(f, d, probe, probe_id);
    /* every session changed again, for SIGTERM to write them all */
    step_all(c, ids, at, n);
    lugre_client_destroy(&c);
    lugre_client_destroy(&probe);
    free(ids);
    free(at);
}

/* The daemon started again on the same --state-dir: how long until it is ready, and what its
 * log says it restored. */
static void restart(ckpt_figures *f, daemon_proc *d, const char *lugred, const char *const *extra)
{
    double t0 = now_s();
    start_lugred(d, lugred, extra);
    f->start_s = now_s() - t0;
    f->restore_ms = NAN;
    char l[1024];
    FILE *lf = fopen(d->log, "r");
    while (lf && fgets(l, sizeof l, lf)) {
        char *q = strstr(l, "state: ");
        if (q && strstr(q, "sessions restored"))
            sscanf(q, "state: %u sessions restored from %*s in %lf", &f->restored, &f->restore_ms);
    }
    if (lf)
        fclose(lf);
    stop_lugred(d, 0);
}

int run_checkpoint(const opts *o)
{
    char dir[256];
    if (!fs_temp_dir(dir, sizeof dir, "bench_load-state"))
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
    uint32_t n = o->ckpt_sessions;
    ckpt_figures f = {0};
    checkpoint_sessions(&f, &d, n, dir);
    f.stop_s = stop_lugred(&d, 0);
    restart(&f, &d, o->lugred, extra);
    printf("{\"bench\":\"checkpoint\",\"sessions\":%u,\"written\":%u,\"checkpoint_ms\":%.1f,"
           "\"loop_ms\":%.2f,\"turns\":%u,\"longest_turn_ms\":%.2f,\"probe_steps\":%zu,"
           "\"probe_p50_ms\":%.3f,\"probe_p99_ms\":%.3f,\"probe_max_ms\":%.2f,"
           "\"sigterm_exit_s\":%.2f,\"restart_ready_s\":%.2f,\"restored\":%u,"
           "\"restore_ms\":%.0f}\n",
           n + 1, f.sessions, f.total_ms, f.loop_ms, f.turns, f.longest_ms, f.np,
           1e3 * quantile(f.lat, f.np, 0.5), 1e3 * quantile(f.lat, f.np, 0.99),
           1e3 * quantile(f.lat, f.np, 1.0), f.stop_s, f.start_s, f.restored, f.restore_ms);
    free(f.lat);
    rm_state(dir);
    return f.sessions >= n && f.restored == n + 1;
}
