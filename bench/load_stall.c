/* load_stall.c: bench_load's stalled subscriber, test_faults.c's under the load.
 *   stall       (--stall-seconds S, default 3; 0: none) during the load one more session
 *               streams (ring 4096, batches of 64), stepped by a thread of its own that the
 *               load figures leave out, to a subscriber in a child process (bench_load
 *               --subscriber-child). Halfway through the load the child is stopped with
 *               SIGSTOP for S seconds while 400,000 samples stream, then resumed: it must
 *               deliver every sample in order, recover by ReadTrace what the ring still held
 *               and count the rest lost, delivered + lost = produced.
 * The child is bench_load itself run as --subscriber-child: a fork of this process, which
 * has threads and ZeroMQ contexts, may do nothing but exec. */
#include "load_stall.h"

#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "lugre/client.h"
#include "support/fs.h"

#define STALL_RING      4096u
#define STALL_BATCH     64u
#define STALL_SAMPLES   400000u /* while stopped: far beyond the PUB queue, TCP buffers, ring */
#define STALL_CHUNK     256u    /* steps per Step while stopped: short turns of the loop, */
#define STALL_CHUNK_MAX 4096u   /* longer ones when round trips behind the clients are slow */
#define STALL_AFTER     640u    /* after the resume, so that the stream shows the gap */
#define STALL_PACE_S    0.05    /* between batches before the stall: a stream it keeps up with */

/* ---- the child: bench_load --subscriber-child RPC PUB SESSION TIMEOUT_MS ---------------- */

typedef struct sub_state {
    uint64_t next, bad;
    uint64_t lost_to; /* where the last loss ended: the ring's start when it was filled */
} sub_state;

static void sub_on_samples(void *arg, uint32_t id, const lugre_sample *s, size_t n)
{
    (void)id;
    sub_state *st = arg;
    for (size_t i = 0; i < n; i++) {
        st->bad += s[i].seq < st->next; /* out of order or repeated */
        st->next = s[i].seq + 1;
    }
}

static void sub_on_gap(void *arg, uint32_t id, uint64_t from, uint64_t to, uint64_t lost)
{
    (void)id, (void)to;
    sub_state *st = arg;
    if (lost > 0) /* the lost samples are the gap's first ones */
        st->lost_to = from + lost;
}

/* Follows the stream: "ready" on stdout at the first samples; then, once stdin says how many
 * samples there are, up to the last of them (at most 30 s more). */
static int sub_follow(lugre_subscriber *sub, const sub_state *st)
{
    uint64_t total = UINT64_MAX, seen = 0;
    int ready = 0;
    double deadline = INFINITY, quiet_since = now_s();
    while (st->next < total && now_s() < deadline) {
        if (lugre_subscriber_poll(sub, 20) < 0)
            return 2;
        if (st->next != seen) {
            seen = st->next;
            quiet_since = now_s();
        } else if (total != UINT64_MAX && now_s() - quiet_since > 1.0) {
            break; /* the last batches were dropped: no later one shows the gap; catch up */
        }
        if (!ready && st->next > 0)
            ready = dprintf(1, "ready\n") > 0;
        struct pollfd p = {.fd = 0, .events = POLLIN};
        if (total == UINT64_MAX && poll(&p, 1, 0) > 0) {
            char line[64];
            ssize_t k = read(0, line, sizeof line - 1);
            if (k <= 0)
                return 3; /* the parent is gone */
            line[k] = '\0';
            total = strtoull(line, NULL, 10);
            deadline = now_s() + 30;
        }
    }
    return 0;
}

/* Reports "delivered filled lost gaps next_seq out_of_order lost_to" on stdout. */
int stall_child_main(char **argv)
{
    signal(SIGPIPE, SIG_IGN);
    uint32_t sid = (uint32_t)strtoul(argv[2], NULL, 10);
    lugre_client_opts co;
    lugre_client_opts_default(&co);
    co.timeout_ms = atoi(argv[3]);
    co.retries = 20; /* its ReadTraces lose replies too */
    co.name = "bench_load-subscriber";
    lugre_client *c = NULL;
    lugre_subscriber *sub = NULL;
    sub_state st = {0};
    lugre_subscriber_handler h = {.samples = sub_on_samples, .gap = sub_on_gap, .arg = &st};
    if (lugre_client_new(&c, argv[0], &co) != LUGRE_OK ||
        lugre_subscriber_new(&sub, argv[1], c, &h, NULL) != LUGRE_OK ||
        lugre_subscriber_add(sub, sid, 0) != LUGRE_OK)
        return 1;
    int rc = sub_follow(sub, &st);
    lugre_subscriber_catch_up(sub, sid);
    lugre_subscriber_stats ss;
    lugre_subscriber_stats_get(sub, sid, &ss);
    dprintf(1, "%llu %llu %llu %llu %llu %llu %llu\n", (unsigned long long)ss.delivered,
            (unsigned long long)ss.filled, (unsigned long long)ss.lost, (unsigned long long)ss.gaps,
            (unsigned long long)ss.next_seq, (unsigned long long)st.bad,
            (unsigned long long)st.lost_to);
    lugre_subscriber_destroy(&sub);
    lugre_client_destroy(&c);
    return rc;
}

/* ---- the parent: the session, stepped by its own thread, and the stop ------------------ */

struct stall {
    const opts *o;
    const load_progress *progress;
    lugre_client *c;
    uint32_t sid;
    uint64_t at; /* the session's step index: one sample per step */
    pid_t pid;
    int to_child, from_child;
    pthread_t th;
    double stalled_s;
    uint64_t at_stop, at_resume;
    int load_running; /* at the resume */
    /* the child's report */
    unsigned long long delivered, filled, lost, gaps, next, bad, lost_to;
    char msg[300]; /* what failed, "" when nothing did */
};

static int stall_step(stall *s, uint64_t n)
{
    while (n > 0) {
        uint32_t k = n > STALL_CHUNK_MAX ? STALL_CHUNK_MAX : (uint32_t)n;
        lugre_step_result r;
        memset(&r, 0, sizeof r);
        if (lugre_client_step(s->c, s->sid, s->at, k, NULL, &r) != LUGRE_OK) {
            snprintf(s->msg, sizeof s->msg, "step %llu: %.255s", (unsigned long long)s->at,
                     lugre_client_last_error(s->c)->message);
            return -1;
        }
        s->at = r.step_index;
        n -= k;
    }
    return 0;
}

/* Execs bench_load --subscriber-child with pipes on its stdin and stdout. It dies with this
 * process: stopped, it would otherwise outlive a failed run. */
static void stall_spawn(stall *s, const char *rpc, const char *pub)
{
    int in[2], out[2];
    if (pipe(in) != 0 || pipe(out) != 0)
        die("pipe");
    char sid[16], tmo[16];
    snprintf(sid, sizeof sid, "%u", s->sid);
    snprintf(tmo, sizeof tmo, "%d", s->o->timeout_ms);
    char *argv[] = {
        (char *)s->o->argv0, STALL_CHILD_OPTION, (char *)rpc, (char *)pub, sid, tmo, NULL};
    pid_t parent = getpid();
    s->pid = fork();
    if (s->pid == 0) {
        dup2(in[0], 0);
        dup2(out[1], 1);
        close(in[0]), close(in[1]), close(out[0]), close(out[1]);
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent)
            _exit(1);
        execv("/proc/self/exe", argv);
        execvp(argv[0], argv);
        _exit(127);
    }
    if (s->pid < 0)
        die("fork");
    close(in[0]), close(out[1]);
    s->to_child = in[1];
    s->from_child = out[0];
}

/* The streaming session, with a client of its own that retries as the load's clients do. */
static void stall_create(stall *s, const daemon_proc *d)
{
    lugre_client_opts co;
    lugre_client_opts_default(&co);
    co.timeout_ms = s->o->timeout_ms;
    co.retries = 20;
    co.name = "bench_load-stall";
    lugre_create_opts cr;
    lugre_create_opts_init(&cr);
    cr.label = "bench_load-stall";
    cr.stream = 1;
    cr.decimation = 1;
    cr.batch_samples = STALL_BATCH;
    cr.ring_capacity = STALL_RING;
    lugre_session_info info;
    if (lugre_client_new(&s->c, d->rpc, &co) != LUGRE_OK ||
        lugre_client_create(s->c, &cr, &info) != LUGRE_OK)
        die("stall: could not create the streaming session");
    s->sid = info.id;
}

/* One batch at a time until the subscriber has its first samples (its SUB socket joins
 * late). */
static void stall_await_ready(stall *s)
{
    char line[64];
    for (int i = 0; i < 500 && stall_step(s, STALL_BATCH) == 0; i++) {
        struct pollfd p = {.fd = s->from_child, .events = POLLIN};
        if (poll(&p, 1, 10) > 0)
            break;
    }
    if (fs_read_line(s->from_child, line, sizeof line, 5) != 0 || strcmp(line, "ready") != 0) {
        fprintf(stderr, "bench_load: stall: %s\n",
                s->msg[0] ? s->msg : "the subscriber did not start");
        exit(1);
    }
}

stall *stall_start(const opts *o, const load_progress *progress, const daemon_proc *d)
{
    stall *s = calloc(1, sizeof *s);
    if (!s)
        die("out of memory");
    s->o = o;
    s->progress = progress;
    stall_create(s, d);
    stall_spawn(s, d->rpc, d->pub);
    stall_await_ready(s);
    return s;
}

static int stall_halfway(const stall *s)
{
    uint64_t half = (uint64_t)s->o->clients * s->o->steps / 2;
    return __atomic_load_n(&s->progress->steps, __ATOMIC_RELAXED) >= half ||
           __atomic_load_n(&s->progress->done, __ATOMIC_RELAXED);
}

/* Stopped for --stall-seconds (longer if the daemon is slower) while STALL_SAMPLES stream,
 * spread over the stall so that the clients meet no burst. Behind the schedule, the wait
 * behind the clients' requests (and a retry's timeout) is what costs the time: longer
 * Steps, fewer of them; ahead of it, shorter ones again. */
static int stall_stopped(stall *s)
{
    double t0 = now_s();
    s->at_stop = s->at;
    kill(s->pid, SIGSTOP);
    int rc = 0;
    uint32_t chunk = STALL_CHUNK;
    while (rc == 0 && s->at - s->at_stop < STALL_SAMPLES) {
        rc = stall_step(s, chunk);
        double due = t0 + s->o->stall_s * (double)(s->at - s->at_stop) / STALL_SAMPLES;
        if (due > now_s()) {
            sleep_s(due - now_s());
            chunk = chunk > STALL_CHUNK ? chunk / 2 : chunk;
        } else if (chunk < STALL_CHUNK_MAX) {
            chunk *= 2;
        }
    }
    s->stalled_s = now_s() - t0;
    s->at_resume = s->at;
    s->load_running = !__atomic_load_n(&s->progress->done, __ATOMIC_RELAXED);
    kill(s->pid, SIGCONT);
    return rc;
}

/* Tells the child how many samples there are and reads its report. */
static void stall_collect(stall *s)
{
    char line[256];
    dprintf(s->to_child, "%llu\n", (unsigned long long)s->at);
    if (fs_read_line(s->from_child, line, sizeof line, 60) != 0 ||
        sscanf(line, "%llu %llu %llu %llu %llu %llu %llu", &s->delivered, &s->filled, &s->lost,
               &s->gaps, &s->next, &s->bad, &s->lost_to) != 7)
        snprintf(s->msg, sizeof s->msg, "no report from the subscriber");
}

/* Waits for the child and destroys the session: the soak counts the clients' sessions alone. */
static void stall_reap(stall *s)
{
    int st;
    waitpid(s->pid, &st, 0);
    if (!s->msg[0] && (!WIFEXITED(st) || WEXITSTATUS(st) != 0))
        snprintf(s->msg, sizeof s->msg, "the subscriber exited with status %d",
                 WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st));
    close(s->to_child);
    close(s->from_child);
    if (lugre_client_destroy_session(s->c, s->sid) != LUGRE_OK && !s->msg[0])
        snprintf(s->msg, sizeof s->msg, "destroy: %.255s", lugre_client_last_error(s->c)->message);
    lugre_client_destroy(&s->c);
}

static void *stall_main(void *arg)
{
    stall *s = arg;
    int rc = 0;
    while (rc == 0 && !stall_halfway(s)) {
        rc = stall_step(s, STALL_BATCH);
        sleep_s(STALL_PACE_S);
    }
    if (rc == 0)
        rc = stall_stopped(s);
    if (rc == 0)
        rc = stall_step(s, STALL_AFTER);
    if (rc == 0)
        stall_collect(s);
    else
        kill(s->pid, SIGKILL);
    stall_reap(s);
    return NULL;
}

void stall_run(stall *s)
{
    if (pthread_create(&s->th, NULL, stall_main, s) != 0)
        die("out of threads");
}

/* Every sample delivered in order or counted lost, some of each recovered and lost; the loss
 * ends where the ring began when the gap was filled, after the resume (the last STALL_AFTER
 * steps may have moved it on): nothing the ring held was counted lost. */
static int stall_ok(const stall *s)
{
    return !s->msg[0] && s->bad == 0 && s->next == s->at && s->delivered + s->lost == s->at &&
           s->lost > 0 && s->filled > 0 && s->lost_to + STALL_RING >= s->at_resume &&
           s->lost_to + STALL_RING <= s->at;
}

static uint64_t s_minus(uint64_t a, uint64_t b)
{
    return a > b ? a - b : 0;
}

int stall_finish(stall *s)
{
    pthread_join(s->th, NULL);
    int ok = stall_ok(s);
    if (s->msg[0])
        fprintf(stderr, "bench_load: stall: %s\n", s->msg);
    printf("{\"bench\":\"stall\",\"stalled_s\":%.2f,\"ring\":%u,\"batch\":%u,\"produced\":%llu,"
           "\"produced_while_stalled\":%llu,\"delivered\":%llu,\"recovered_by_readtrace\":%llu,"
           "\"lost\":%llu,\"gaps\":%llu,\"out_of_order\":%llu,\"lost_until_seq\":%llu,"
           "\"ring_start_bounds\":[%llu,%llu],\"load_running_at_resume\":%s,\"ok\":%s}\n",
           s->stalled_s, STALL_RING, STALL_BATCH, (unsigned long long)s->at,
           (unsigned long long)(s->at_resume - s->at_stop), s->delivered, s->filled, s->lost,
           s->gaps, s->bad, s->lost_to, (unsigned long long)s_minus(s->at_resume, STALL_RING),
           (unsigned long long)s_minus(s->at, STALL_RING), s->load_running ? "true" : "false",
           ok ? "true" : "false");
    fflush(stdout);
    free(s);
    return ok;
}
