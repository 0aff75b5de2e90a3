/* test_budget_proc.c: the memory budget of lugred as a process (docs/tenancy.md). An
 * adversarial client asks for the largest ring, then creates streaming sessions with large
 * rings on one connection after another and Runs them until their rings are full, until
 * lugred refuses; lugred's peak RSS (VmHWM) stays within --memory-limit plus a fixed
 * overhead, the refusals are RESOURCE_EXHAUSTED naming the budget, another client creates and
 * steps, and the daemon stays up and stops cleanly. Then the same with the default budget
 * inside a memory cgroup (v2 memory.max, or v1 memory.limit_in_bytes where the memory
 * controller is on v1), where the kernel's OOM killer must not strike. Skips (unless
 * LUGRE_TESTS_NO_SKIP=1 and the cgroup can be made) when there is no writable memory cgroup.
 *
 * argv[1]: the lugred binary. Prints the figures: peak RSS against the budget, and how long a
 * refused Create takes (median and p99 of 1000). */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "lugre/client.h"
#include "support/clock.h"
#include "support/proc.h"

#define MIB      (1024.0 * 1024.0)
#define RING     (1u << 20)   /* 76 MiB a ring: three fill a 256 MiB budget */
#define OVERHEAD (48.0 * MIB) /* what lugred holds beside the budget: see docs/tenancy.md */

/* ASan's shadow memory and quarantine are not lugred's: its RSS is checked without them */
#if defined(__SANITIZE_ADDRESS__)
#define CHECK_RSS 0
#else
#define CHECK_RSS 1
#endif

static const char *s_lugred;

static lugre_client *s_client(const char *ep)
{
    lugre_client_opts o;
    memset(&o, 0, sizeof o);
    o.timeout_ms = 20000;
    o.retries = 0;
    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, ep, &o), LUGRE_OK);
    lugre_hello_info h;
    assert_int_equal(lugre_client_hello(c, &h), LUGRE_OK);
    return c;
}

static int s_create(lugre_client *c, uint32_t ring, int stream, uint32_t *id)
{
    lugre_create_opts o;
    lugre_create_opts_init(&o);
    o.ring_capacity = ring;
    o.stream = stream;
    lugre_session_info info;
    int rc = lugre_client_create(c, &o, &info);
    if (rc == LUGRE_OK && id)
        *id = info.id;
    return rc;
}

static void s_expect_refused(lugre_client *c, uint32_t ring, const char *flag)
{
    assert_int_equal(s_create(c, ring, 1, NULL), LUGRE_ELIMIT);
    const lugre_client_error *e = lugre_client_last_error(c);
    print_message("  refused: %s\n", e->message);
    assert_int_equal(e->wire_code, 4 /* RESOURCE_EXHAUSTED */);
    assert_non_null(strstr(e->message, "memory budget: "));
    assert_non_null(strstr(e->message, flag));
}

typedef struct run_result {
    double budget, hwm, rss_start;
    int refused_client, refused_daemon;
} run_result;

/* Ring after ring, a new connection (a new client, in adv[]) whenever one is refused, until
 * the daemon's total refuses: bounded by the budget, at most 8 connections. The sessions made
 * (each Run far ahead) in ids; how many. */
static size_t s_fill_budget(const proc_daemon *d, lugre_client **adv, uint32_t *ids,
                            run_result *out)
{
    size_t n = 0;
    for (size_t k = 0; k < 8; k++) {
        if (!adv[k])
            adv[k] = s_client(d->rpc);
        int made = 0;
        for (;;) {
            uint32_t id;
            int rc = s_create(adv[k], RING, 1, &id);
            if (rc != LUGRE_OK) {
                assert_int_equal(rc, LUGRE_ELIMIT);
                const char *m = lugre_client_last_error(adv[k])->message;
                if (strstr(m, "--memory-limit-per-client"))
                    out->refused_client++;
                else if (strstr(m, "(--memory-limit)"))
                    out->refused_daemon++;
                else
                    fail_msg("refused without the budget: %s", m);
                break;
            }
            ids[n] = id;
            /* Run far ahead: the ring fills (every page touched) and keeps wrapping */
            assert_int_equal(lugre_client_run(adv[k], id, 1e7, NULL, NULL), LUGRE_OK);
            n++;
            made++;
        }
        if (!made) /* the total is spent: even a new client's first is refused */
            break;
    }
    return n;
}

/* Waits (on the state, with a generous deadline) until every ring is full, lugred's RSS within
 * the budget all the while. */
static void s_await_rings_full(const proc_daemon *d, lugre_client *mon, const uint32_t *ids,
                               size_t n, const run_result *out)
{
    double deadline = now_s() + 240;
    for (size_t i = 0; i < n; i++) {
        lugre_session_detail det;
        for (;;) {
            assert_int_equal(lugre_client_get(mon, ids[i], &det), LUGRE_OK);
            double rss = proc_status_bytes(d->pid, "VmRSS");
            if (det.counters.next_seq >= RING)
                break;
            if (CHECK_RSS)
                assert_true(rss <= out->budget + OVERHEAD);
            assert_true(now_s() < deadline);
            sleep_ms(50);
        }
    }
}

/* How long a refusal takes (the adversary's next try): median and p99 of 1000, printed. */
static void s_refusal_times(lugre_client *adv)
{
    enum { NT = 1000 };
    static double t[NT];
    for (int i = 0; i < NT; i++) {
        double t0 = now_s();
        assert_int_equal(s_create(adv, RING, 1, NULL), LUGRE_ELIMIT);
        t[i] = (now_s() - t0) * 1e3;
    }
    for (int i = 1; i < NT; i++) /* insertion sort: 1000 values */
        for (int j = i; j > 0 && t[j - 1] > t[j]; j--) {
            double x = t[j];
            t[j] = t[j - 1];
            t[j - 1] = x;
        }
    print_message("  a refused Create takes %.3f ms (median of %d round trips over TCP loopback), "
                  "p99 %.3f ms\n",
                  t[NT / 2], NT, t[NT * 99 / 100]);
}

/* The adversary and the honest client against lugred d (its budget: Stats). */
static void s_adversary(const proc_daemon *d, run_result *out)
{
    memset(out, 0, sizeof *out);
    out->rss_start = proc_status_bytes(d->pid, "VmRSS");
    lugre_client *mon = s_client(d->rpc);
    lugre_stats st;
    assert_int_equal(lugre_client_stats(mon, &st), LUGRE_OK);
    out->budget = (double)st.memory_limit_bytes;
    assert_true(st.memory_limit_bytes > 0);
    double one = RING * 76.0; /* a session's ring; the rest of a session is ~37 KB */
    /* the largest ring at once: past this client's share (or the total) */
    lugre_client *adv[8] = {0};
    uint32_t ids[64] = {0};
    adv[0] = s_client(d->rpc);
    s_expect_refused(adv[0], 4194304, "--memory-limit");
    size_t n = s_fill_budget(d, adv, ids, out);
    print_message("  %zu sessions of a %u-sample ring (%.1f MiB each) made; refused %d times by a "
                  "client's share, %d by the total\n",
                  n, RING, one / MIB, out->refused_client, out->refused_daemon);
    assert_true(n >= 1);
    assert_true(out->refused_daemon >= 1);
    s_await_rings_full(d, mon, ids, n, out);
    /* the honest client: it creates and steps while the adversary holds everything it may */
    lugre_client *honest = s_client(d->rpc);
    uint32_t hid = 0;
    assert_int_equal(s_create(honest, 0, 0, &hid), LUGRE_OK);
    lugre_step_result sr;
    assert_int_equal(lugre_client_step(honest, hid, 0, 100, NULL, &sr), LUGRE_OK);
    assert_int_equal(sr.step_index, 100);
    s_refusal_times(adv[0]);
    assert_int_equal(lugre_client_stats(mon, &st), LUGRE_OK);
    assert_true(st.memory_used_bytes <= st.memory_limit_bytes);
    assert_true(st.memory_largest_client_bytes <= st.memory_limit_per_client_bytes);
    out->hwm = proc_status_bytes(d->pid, "VmHWM");
    print_message("  budget %.1f MiB, counted %.1f MiB; lugred's RSS at start %.1f MiB, peak "
                  "(VmHWM) %.1f MiB: %.1f MiB above the budget (allowed: %.0f MiB)\n",
                  out->budget / MIB, st.memory_used_bytes / MIB, out->rss_start / MIB,
                  out->hwm / MIB, (out->hwm - out->budget) / MIB, OVERHEAD / MIB);
    if (CHECK_RSS)
        assert_true(out->hwm <= out->budget + OVERHEAD);
    assert_int_equal(kill(d->pid, 0), 0); /* alive */
    for (size_t k = 0; k < 8; k++)
        lugre_client_destroy(&adv[k]);
    lugre_client_destroy(&honest);
    lugre_client_destroy(&mon);
}

static void test_budget_holds_rss(void **state)
{
    (void)state;
    const char *extra[] = {"--memory-limit", "256M", NULL};
    proc_daemon d;
    assert_int_equal(proc_lugred_start(&d, s_lugred, "warn", extra, NULL, 30), 0);
    run_result r;
    s_adversary(&d, &r);
    assert_int_equal(r.budget, 256.0 * MIB);
    assert_true(r.refused_client >= 1);
    assert_int_equal(proc_daemon_stop(&d), 0);
}

/* ---- inside a memory cgroup ---------------------------------------------------------------- */

static int s_no_skip(void)
{
    const char *v = getenv("LUGRE_TESTS_NO_SKIP");
    return v && strcmp(v, "1") == 0;
}

/* The folder of this process's cgroup where a child with a memory limit can be made: v2 when
 * its memory controller is there, else v1's memory hierarchy. *v2 says which. 0 when found. */
static int s_memory_cgroup(char *dir, size_t len, int *v2)
{
    FILE *f = fopen("/proc/self/cgroup", "r");
    if (!f)
        return -1;
    char line[512], rel1[400] = "", rel2[400] = "";
    int have1 = 0, have2 = 0;
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\n")] = '\0';
        const char *c = strchr(line, ':');
        if (strncmp(line, "0::", 3) == 0)
            have2 = snprintf(rel2, sizeof rel2, "%s", line + 3) >= 0;
        else if (c && strncmp(c, ":memory:", 8) == 0)
            have1 = snprintf(rel1, sizeof rel1, "%s", c + 8) >= 0;
    }
    fclose(f);
    const char *roots2[] = {"/sys/fs/cgroup", "/sys/fs/cgroup/unified"};
    for (size_t i = 0; have2 && i < 2; i++) {
        char p[1024], ctl[256] = "";
        snprintf(p, sizeof p, "%s%s/cgroup.controllers", roots2[i], rel2);
        FILE *g = fopen(p, "r");
        if (!g)
            continue;
        if (!fgets(ctl, sizeof ctl, g))
            ctl[0] = '\0';
        fclose(g);
        if (strstr(ctl, "memory")) {
            snprintf(dir, len, "%s%s", roots2[i], strcmp(rel2, "/") ? rel2 : "");
            *v2 = 1;
            return 0;
        }
    }
    if (have1) {
        snprintf(dir, len, "/sys/fs/cgroup/memory%s", strcmp(rel1, "/") ? rel1 : "");
        struct stat sb;
        if (stat(dir, &sb) == 0) {
            *v2 = 0;
            return 0;
        }
    }
    return -1;
}

static int s_write(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    int ok = fputs(text, f) >= 0;
    return fclose(f) == 0 && ok ? 0 : -1;
}

/* The OOM kills the kernel counted in the cgroup: v2 memory.events "oom_kill N", v1
 * memory.oom_control "oom_kill N"; -1 when unreadable. */
static long s_oom_kills(const char *cg, int v2)
{
    char p[1100], line[256];
    snprintf(p, sizeof p, "%s/%s", cg, v2 ? "memory.events" : "memory.oom_control");
    FILE *f = fopen(p, "r");
    if (!f)
        return -1;
    long n = -1;
    while (fgets(line, sizeof line, f))
        if (sscanf(line, "oom_kill %ld", &n) == 1)
            break;
    fclose(f);
    return n;
}

static void test_default_budget_in_cgroup(void **state)
{
    (void)state;
    char parent[600], cg[700];
    int v2 = 0;
    if (!CHECK_RSS) { /* the ASan build's lugred peaked at 593 MiB where the default's 235 */
        print_message("  SKIP: under AddressSanitizer lugred's shadow memory and allocator more "
                      "than double its RSS, so a cgroup limit would measure ASan, not the "
                      "budget (the default build runs this)\n");
        skip();
    }
    if (s_memory_cgroup(parent, sizeof parent, &v2) != 0) {
        print_message("  SKIP: no memory cgroup (v2 memory controller or v1 memory hierarchy) "
                      "for this process\n");
        skip();
    }
    snprintf(cg, sizeof cg, "%s/lugre-budget-%d", parent, (int)getpid());
    if (mkdir(cg, 0755) != 0) {
        print_message("  SKIP: cannot make a child cgroup %s: %s (needs root and a writable "
                      "cgroup file system)\n",
                      cg, strerror(errno));
        skip();
    }
    /* from here on the machine allows it: a failure is a failure, skip or not */
    char p[800], procs[800];
    snprintf(p, sizeof p, "%s/%s", cg, v2 ? "memory.max" : "memory.limit_in_bytes");
    snprintf(procs, sizeof procs, "%s/cgroup.procs", cg);
    int wrote = s_write(p, "536870912\n"); /* 512 MiB: the default budget is half of it */
    if (wrote != 0 && !s_no_skip()) {
        rmdir(cg);
        print_message("  SKIP: cannot set %s\n", p);
        skip();
    }
    assert_int_equal(wrote, 0);
    if (v2) /* no swap to run into instead of the limit */
        (void)s_write(strcat(strcpy(p, cg), "/memory.swap.max"), "0\n");
    else
        (void)s_write(strcat(strcpy(p, cg), "/memory.memsw.limit_in_bytes"), "536870912\n");
    /* lugred joins the cgroup before it starts (its default budget reads the limit then): a
     * shell writes its own pid into cgroup.procs and execs lugred in place */
    char *argv[] = {"/bin/sh",
                    "-c",
                    "echo $$ > \"$0\" && exec \"$@\"",
                    procs,
                    (char *)s_lugred,
                    "--rpc",
                    "tcp://127.0.0.1:*",
                    "--pub",
                    "tcp://127.0.0.1:*",
                    "--log-level",
                    "warn",
                    NULL};
    proc_daemon d;
    assert_int_equal(proc_daemon_start(&d, argv, 30), 0);
    run_result r;
    s_adversary(&d, &r);
    assert_int_equal(r.budget, 256.0 * MIB); /* half of memory.max */
    long kills = s_oom_kills(cg, v2);
    print_message("  cgroup %s (%s), limit 512 MiB: OOM kills %ld\n", cg, v2 ? "v2" : "v1", kills);
    assert_int_equal(kills, 0);
    assert_int_equal(proc_daemon_stop(&d), 0);
    /* the cgroup is empty once lugred is gone */
    double deadline = now_s() + 10;
    while (rmdir(cg) != 0 && now_s() < deadline) {
        sleep_ms(20);
    }
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s LUGRED\n", argv[0]);
        return 2;
    }
    s_lugred = argv[1];
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_budget_holds_rss),
        cmocka_unit_test(test_default_budget_in_cgroup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
