/* test_budget.c: the memory budget (server/budget.c) alone, then through the service
 * (lugri_dispatch, no socket): Create, Restore and BatchStep past a client's share and past the
 * daemon's total get RESOURCE_EXHAUSTED naming the budget, what is in use and the flag, change
 * nothing held, and leave another client free to create and step; Destroy and expiry give the
 * bytes back; a restart with a smaller budget than its state dir loads what fits in id order
 * and leaves the rest on disk. And what a simulator really takes (mallinfo2), against the
 * constant the budget counts for it. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <malloc.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "budget.h"
#include "clock.h"
#include "config.h"
#include "dispatch.h"
#include "session_impl.h" /* white-box: sets fields directly */
#include "handlers.h"
#include "support/fs.h"
#include "support/replies.h"
#include "support/requests.h"

#define MIB  (1024.0 * 1024.0)
#define RING 100000u /* 7.25 MiB a ring */

/* ---- budget.c alone ------------------------------------------------------------------------ */

static void test_reserve_release(void **state)
{
    (void)state;
    lugri_budget *b;
    char err[256];
    assert_int_equal(lugri_budget_new(&b, 1000, 600), LUGRE_OK);
    lugri_budget_acct *a1, *a2, *b1, *x;
    assert_int_equal(lugri_budget_reserve(b, "a", 500, "the ring", &a1, err, sizeof err), 0);
    /* past the client's share: refused, nothing changed */
    assert_int_equal(lugri_budget_reserve(b, "a", 200, "the ring", &x, err, sizeof err),
                     LUGRE_ELIMIT);
    assert_null(x);
    assert_string_equal(err, "memory budget: this client holds 500 bytes of its 600 bytes "
                             "(--memory-limit-per-client); the ring asked for 200 bytes");
    assert_int_equal(lugri_budget_client_bytes(b, "a"), 500);
    assert_int_equal(lugri_budget_reserve(b, "a", 100, "x", &a2, err, sizeof err), 0);
    /* past the total: another client is refused by the daemon's budget */
    assert_int_equal(lugri_budget_reserve(b, "b", 401, "the session", &x, err, sizeof err),
                     LUGRE_ELIMIT);
    assert_string_equal(err, "memory budget: the daemon holds 600 bytes of its 1000 bytes "
                             "(--memory-limit); the session asked for 401 bytes");
    assert_int_equal(lugri_budget_reserve(b, "b", 400, "x", &b1, err, sizeof err), 0);
    lugri_budget_stats st;
    lugri_budget_stats_get(b, &st);
    assert_int_equal(st.used, 1000);
    assert_int_equal(st.largest_client, 600);
    assert_int_equal(st.clients, 2);
    assert_int_equal(st.limit, 1000);
    assert_int_equal(st.per_client, 600);
    /* resize: a growth is checked, a shrink gives back */
    assert_int_equal(lugri_budget_resize(b, b1, 400, 401, "the restore", err, sizeof err),
                     LUGRE_ELIMIT);
    assert_int_equal(lugri_budget_resize(b, b1, 400, 300, "the restore", err, sizeof err), 0);
    assert_int_equal(lugri_budget_client_bytes(b, "b"), 300);
    lugri_budget_release(b, &a1, 500);
    assert_null(a1);
    lugri_budget_release(b, &a1, 500); /* NULL: nothing */
    assert_int_equal(lugri_budget_client_bytes(b, "a"), 100);
    lugri_budget_release(b, &a2, 100);
    lugri_budget_release(b, &b1, 300);
    lugri_budget_stats_get(b, &st);
    assert_int_equal(st.used, 0);
    assert_int_equal(st.clients, 0); /* accounts go with their last reservation */
    /* the daemon's own: the total alone */
    assert_int_equal(lugri_budget_reserve_daemon(b, 900, "buffers", err, sizeof err), 0);
    assert_int_equal(lugri_budget_reserve_daemon(b, 101, "buffers", err, sizeof err), LUGRE_ELIMIT);
    assert_int_equal(lugri_budget_reserve(b, "a", 101, "x", &x, err, sizeof err), LUGRE_ELIMIT);
    lugri_budget_release_daemon(b, 900);
    lugri_budget_stats_get(b, &st);
    assert_int_equal(st.used, 0);
    assert_int_equal(st.daemon, 0);
    lugri_budget_destroy(&b);
    assert_null(b);
}

static void test_no_limit_and_many_clients(void **state)
{
    (void)state;
    lugri_budget *b;
    char err[256];
    assert_int_equal(lugri_budget_new(&b, 0, 0), LUGRE_OK);
    lugri_budget_acct *acct[500];
    for (int i = 0; i < 500; i++) { /* the table grows */
        char key[16];
        snprintf(key, sizeof key, "c%d", i);
        assert_int_equal(
            lugri_budget_reserve(b, key, (uint64_t)1 << 40, "x", &acct[i], err, sizeof err), 0);
    }
    lugri_budget_stats st;
    lugri_budget_stats_get(b, &st);
    assert_int_equal(st.clients, 500);
    assert_int_equal(lugri_budget_client_bytes(b, "c499"), (uint64_t)1 << 40);
    for (int i = 0; i < 500; i++)
        lugri_budget_release(b, &acct[i], (uint64_t)1 << 40);
    lugri_budget_stats_get(b, &st);
    assert_int_equal(st.used, 0);
    assert_int_equal(st.clients, 0);
    lugri_budget_destroy(&b);
    /* no budget at all: everything passes */
    lugri_budget_acct *x;
    assert_int_equal(lugri_budget_reserve(NULL, "a", 1, "x", &x, err, sizeof err), 0);
    assert_null(x);
    lugri_budget_release(NULL, &x, 1);
}

static void test_parse_size(void **state)
{
    (void)state;
    uint64_t v;
    assert_int_equal(lugri_budget_parse_size("0", &v), 0);
    assert_int_equal(v, 0);
    assert_int_equal(lugri_budget_parse_size("1048576", &v), 0);
    assert_int_equal(v, 1048576);
    assert_int_equal(lugri_budget_parse_size("256M", &v), 0);
    assert_int_equal(v, 256ull << 20);
    assert_int_equal(lugri_budget_parse_size("4k", &v), 0);
    assert_int_equal(v, 4096);
    assert_int_equal(lugri_budget_parse_size("2GiB", &v), 0);
    assert_int_equal(v, 2ull << 30);
    assert_int_equal(lugri_budget_parse_size("1T", &v), 0);
    assert_int_equal(v, 1ull << 40);
    const char *bad[] = {
        "", "x", "5x", "-1", "1.5G", "1 G", "1GG", "99999999999999999999", "17179869184G"};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++)
        assert_int_equal(lugri_budget_parse_size(bad[i], &v), -1);
    char buf[32];
    lugri_budget_format(buf, sizeof buf, 1536 * 1024);
    assert_string_equal(buf, "1.5 MiB");
    lugri_budget_format(buf, sizeof buf, 12);
    assert_string_equal(buf, "12 bytes");
}

static int s_parse(lugre_server_config *c, char **argv, char **envp, char *err, size_t errlen)
{
    lugri_daemon_config d;
    lugri_config_action act;
    int argc = 0;
    while (argv[argc])
        argc++;
    int rc = lugri_config_parse(&d, argc, argv, envp, &act, err, errlen);
    *c = d.server;
    return rc;
}

/* The flags and their environment variables, as lugred reads them. */
static void test_config_flags(void **state)
{
    (void)state;
    lugre_server_config c;
    char err[256];
    char *none[] = {"lugred", NULL};
    assert_int_equal(s_parse(&c, none, NULL, err, sizeof err), 0);
    assert_true(c.memory_limit == LUGRE_MEMORY_AUTO);
    assert_true(c.memory_limit_per_client == LUGRE_MEMORY_AUTO);
    lugre_server_config def;
    lugre_server_config_default(&def); /* the embedded server's default is the same */
    assert_true(def.memory_limit == LUGRE_MEMORY_AUTO);
    char *flags[] = {"lugred", "--memory-limit", "256M", "--memory-limit-per-client=64M", NULL};
    assert_int_equal(s_parse(&c, flags, NULL, err, sizeof err), 0);
    assert_int_equal(c.memory_limit, 256u << 20);
    assert_int_equal(c.memory_limit_per_client, 64u << 20);
    char *env[] = {"LUGRED_MEMORY_LIMIT=1G", "LUGRED_MEMORY_LIMIT_PER_CLIENT=0", NULL};
    assert_int_equal(s_parse(&c, none, env, err, sizeof err), 0);
    assert_int_equal(c.memory_limit, 1u << 30);
    assert_int_equal(c.memory_limit_per_client, 0);
    char *zero[] = {"lugred", "--memory-limit", "0", NULL};
    assert_int_equal(s_parse(&c, zero, env, err, sizeof err), 0);
    assert_int_equal(c.memory_limit, 0);
    char *bad[] = {"lugred", "--memory-limit", "lots", NULL};
    assert_int_equal(s_parse(&c, bad, NULL, err, sizeof err), LUGRE_EINVAL);
    assert_string_equal(err, "--memory-limit: 'lots' is not a size (bytes, or with K, M or G; "
                             "auto; 0)");
    char *above[] = {"lugred", "--memory-limit", "1M", "--memory-limit-per-client", "2M", NULL};
    assert_int_equal(s_parse(&c, above, NULL, err, sizeof err), LUGRE_EINVAL);
    assert_non_null(strstr(err, "--memory-limit-per-client 2097152 exceeds --memory-limit"));
    char help[16384];
    lugri_config_help(help, sizeof help, "lugred");
    assert_non_null(strstr(help, "--memory-limit SIZE"));
    assert_non_null(strstr(help, "--memory-limit-per-client SIZE"));
}

static void s_write(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* The default from a fake /proc and /sys/fs/cgroup: cgroup v2, "max", v1, none. */
static void test_default_limit(void **state)
{
    (void)state;
    char dir[256], p[512], cg[512];
    assert_non_null(fs_temp_dir(dir, sizeof dir, "lugre-budget"));
    snprintf(p, sizeof p, "%s/proc", dir);
    mkdir(p, 0700);
    snprintf(p, sizeof p, "%s/proc/self", dir);
    mkdir(p, 0700);
    snprintf(cg, sizeof cg, "%s/cg", dir);
    mkdir(cg, 0700);
    snprintf(p, sizeof p, "%s/cg/box", dir);
    mkdir(p, 0700);
    snprintf(p, sizeof p, "%s/proc/meminfo", dir);
    s_write(p, "MemFree:  100 kB\nMemTotal:       4194304 kB\n"); /* 4 GiB */
    snprintf(p, sizeof p, "%s/proc/self/cgroup", dir);
    s_write(p, "0::/box\n");
    snprintf(p, sizeof p, "%s/cg/box/memory.max", dir);
    s_write(p, "1073741824\n");
    char proc[512];
    snprintf(proc, sizeof proc, "%s/proc", dir);
    const char *src = NULL;
    assert_int_equal(lugri_budget_default_limit(proc, cg, &src), 512ull << 20);
    assert_string_equal(src, "cgroup memory.max");
    s_write(p, "max\n");
    assert_int_equal(lugri_budget_default_limit(proc, cg, &src), 2ull << 30);
    assert_string_equal(src, "MemTotal");
    s_write(p, "17179869184\n"); /* a cgroup above the machine: MemTotal is smaller */
    assert_int_equal(lugri_budget_default_limit(proc, cg, &src), 2ull << 30);
    /* cgroup v1 (a hybrid system): memory.limit_in_bytes of the memory controller */
    snprintf(p, sizeof p, "%s/proc/self/cgroup", dir);
    s_write(p, "4:memory:/box\n1:cpu:/\n0::/\n");
    snprintf(p, sizeof p, "%s/cg/memory", dir);
    mkdir(p, 0700);
    snprintf(p, sizeof p, "%s/cg/memory/box", dir);
    mkdir(p, 0700);
    snprintf(p, sizeof p, "%s/cg/memory/box/memory.limit_in_bytes", dir);
    s_write(p, "268435456\n");
    assert_int_equal(lugri_budget_default_limit(proc, cg, &src), 128ull << 20);
    s_write(p, "9223372036854771712\n"); /* v1's "no limit" */
    assert_int_equal(lugri_budget_default_limit(proc, cg, &src), 2ull << 30);
    /* nothing readable: no limit */
    assert_int_equal(lugri_budget_default_limit("/nonexistent", "/nonexistent", &src), 0);
    fs_rm_rf(dir);
}

/* ---- what a simulator takes ---------------------------------------------------------------- */

#if !defined(__SANITIZE_ADDRESS__) /* ASan's allocator does not report through mallinfo2 */
static size_t s_in_use(void)
{
    struct mallinfo2 mi = mallinfo2();
    return mi.uordblks + mi.hblkhd;
}
#endif

/* lugre_sim_new of each method and its first 1000 steps (the integrators allocate some of
 * their work space at the first step), per simulator, against LUGRI_SESSION_SIM_BYTES. */
static void test_sim_bytes_measured(void **state)
{
    (void)state;
#if defined(__SANITIZE_ADDRESS__)
    skip(); /* ASan's allocator does not report through mallinfo2 */
#else
    enum { N = 50 };
    char err[256];
    for (int method = 0; method < LUGRE_METHOD_COUNT; method++) {
        lugre_model m;
        assert_int_equal(lugre_model_preset(&m, "paper-fig4", err, sizeof err), 0);
        lugre_solver_opts o;
        lugre_solver_opts_default(&o);
        o.method = (lugre_method)method;
        if (o.method == LUGRE_METHOD_RK4)
            o.dt = 1e-6; /* inside its stability limit (the fast bristle mode) */
        lugre_sim *s[N];
        size_t before = s_in_use();
        for (int i = 0; i < N; i++)
            assert_int_equal(lugre_sim_new(&s[i], &m, &o, err, sizeof err), 0);
        size_t made = s_in_use();
        lugre_step_out out;
        for (int i = 0; i < N; i++)
            for (int k = 0; k < 1000; k++)
                assert_int_equal(lugre_sim_step(s[i], &out, err, sizeof err), 0);
        size_t stepped = s_in_use();
        double per_new = ((double)made - (double)before) / N;
        double per_all = ((double)stepped - (double)before) / N;
        print_message(
            "  %-6s lugre_sim_new %.0f bytes, after 1000 steps %.0f bytes (counted: %u)\n",
            lugre_method_name(o.method), per_new, per_all, LUGRI_SESSION_SIM_BYTES);
        assert_true(per_all > 1000);
        assert_true(per_all <= LUGRI_SESSION_SIM_BYTES);
        for (int i = 0; i < N; i++)
            lugre_sim_destroy(&s[i]);
    }
#endif
}

/* ---- through the service ------------------------------------------------------------------- */

typedef struct world {
    lugri_service *svc;
    lugri_log log;
    uint64_t next_id;
    char dir[256];
    uint64_t limit, per_client;
} world;

static int s_start(world *w)
{
    lugre_server_config c;
    lugre_server_config_default(&c);
    c.log_level = LUGRE_LOG_ERROR;
    c.retry_cache_kib = 64;
    c.retry_cache_clients = 16;
    c.memory_limit = w->limit;
    c.memory_limit_per_client = w->per_client;
    if (w->dir[0])
        snprintf(c.state_dir, sizeof c.state_dir, "%s", w->dir);
    w->log.level = LUGRE_LOG_WARN;
    char err[256];
    return lugri_service_new(&w->svc, &c, &w->log, err, sizeof err);
}

static Lugre__V1__Reply *rq(world *w, Lugre__V1__Request *q, const char *client)
{
    if (!q->request_id)
        q->request_id = ++w->next_id;
    Lugre__V1__Reply *r = req_dispatch(w->svc, q, client, NULL, NULL, NULL);
    assert_non_null(r);
    return r;
}

static void done(Lugre__V1__Reply *r)
{
    lugre__v1__reply__free_unpacked(r, NULL);
}

static Lugre__V1__Reply *do_create(world *w, const char *client, uint32_t ring, int stream)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    Lugre__V1__StreamSettings st = LUGRE__V1__STREAM_SETTINGS__INIT;
    st.enabled = stream;
    c.stream = &st;
    c.ring_capacity = ring;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &c;
    return rq(w, &q, client);
}

static uint32_t s_create(world *w, const char *client, uint32_t ring)
{
    Lugre__V1__Reply *r = do_create(w, client, ring, 1);
    assert_ok(r);
    uint32_t id = r->create->info->id;
    done(r);
    return id;
}

static Lugre__V1__Reply *do_step(world *w, const char *client, uint32_t sid, uint64_t expected,
                                 uint32_t count)
{
    Lugre__V1__Request q;
    Lugre__V1__Step s;
    req_step(&q, &s, sid, expected, count);
    return rq(w, &q, client);
}

static Lugre__V1__Reply *do_batch(world *w, const char *client, uint32_t sid, uint64_t expected,
                                  uint32_t count)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__BatchStep b = LUGRE__V1__BATCH_STEP__INIT;
    Lugre__V1__Step s = LUGRE__V1__STEP__INIT, *sp = &s;
    s.session_id = sid, s.expected_step = expected, s.count = count;
    b.n_steps = 1;
    b.steps = &sp;
    q.body_case = LUGRE__V1__REQUEST__BODY_BATCH_STEP;
    q.batch_step = &b;
    return rq(w, &q, client);
}

static Lugre__V1__Reply *do_ref(world *w, int body, uint32_t sid, const char *client)
{
    Lugre__V1__Request q;
    Lugre__V1__SessionRef ref;
    req_ref(&q, &ref, (Lugre__V1__Request__BodyCase)body, sid);
    return rq(w, &q, client);
}

typedef struct stats {
    uint64_t limit, used, largest, per_client, daemon;
    uint32_t sessions;
} stats;

static stats s_stats(world *w)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Stats sr = LUGRE__V1__STATS__INIT;
    q.body_case = LUGRE__V1__REQUEST__BODY_STATS;
    q.stats = &sr;
    Lugre__V1__Reply *r = rq(w, &q, "monitor");
    assert_ok(r);
    const Lugre__V1__StatsReply *s = r->stats;
    stats out = {s->memory_limit_bytes,          s->memory_used_bytes,
                 s->memory_largest_client_bytes, s->memory_limit_per_client_bytes,
                 s->memory_daemon_bytes,         s->sessions};
    done(r);
    return out;
}

static uint64_t s_step_index(world *w, uint32_t sid, const char *client)
{
    Lugre__V1__Reply *r = do_ref(w, LUGRE__V1__REQUEST__BODY_GET, sid, client);
    assert_ok(r);
    uint64_t k = r->get->info->step_index;
    done(r);
    return k;
}

static uint64_t s_session_bytes(uint32_t ring)
{
    lugri_session_opts so = {.stream_enabled = 1, .ring_capacity = ring};
    return lugri_session_cost(&so);
}

/* A whole Create through the service (the session, its stream and ring, the registry's
 * entries, the cached reply), per session, against what the budget counts for it. */
static void test_session_bytes_measured(void **state)
{
    (void)state;
#if defined(__SANITIZE_ADDRESS__)
    skip();
#else
    enum { N = 200 };
    world w = {.limit = 0, .per_client = 0};
    assert_int_equal(s_start(&w), LUGRE_OK);
    uint32_t rings[] = {0, 1000};
    for (size_t k = 0; k < 2; k++) {
        Lugre__V1__Reply *r = do_create(&w, "warm", rings[k], rings[k] > 0); /* the arena */
        done(r);
        size_t before = s_in_use();
        for (int i = 0; i < N; i++) {
            r = do_create(&w, "m", rings[k], rings[k] > 0);
            assert_ok(r);
            done(r);
        }
        double per = ((double)s_in_use() - (double)before) / N;
        lugri_session_opts so = {.stream_enabled = rings[k] > 0, .ring_capacity = rings[k]};
        print_message("  a Create with a ring of %u samples: %.0f bytes held, %llu counted\n",
                      rings[k], per, (unsigned long long)lugri_session_cost(&so));
        assert_true(per <= (double)lugri_session_cost(&so));
    }
    lugri_service_destroy(&w.svc);
#endif
}

/* Create past the client's share and past the total; BatchStep past the share; a second
 * client unhindered; a refusal changes nothing; Destroy and expiry give the bytes back. */
static void test_service_refuses_past_budgets(void **state)
{
    (void)state;
    world w = {.limit = 64u << 20, .per_client = 24u << 20};
    assert_int_equal(s_start(&w), LUGRE_OK);
    stats st0 = s_stats(&w);
    assert_int_equal(st0.limit, 64u << 20);
    assert_int_equal(st0.per_client, 24u << 20);
    assert_true(st0.daemon >= (4u << 20)); /* BatchStep's buffer and the retry cache */
    assert_int_equal(st0.used, st0.daemon);
    uint64_t one = s_session_bytes(RING);
    /* client a: three big sessions fit its 24 MiB, the fourth does not */
    uint32_t a[3];
    for (int i = 0; i < 3; i++)
        a[i] = s_create(&w, "a", RING);
    stats st1 = s_stats(&w);
    assert_int_equal(st1.used, st0.used + 3 * one);
    assert_int_equal(st1.largest, 3 * one);
    Lugre__V1__Reply *r = do_create(&w, "a", RING, 1);
    assert_error(r, LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED, "ring_capacity");
    print_message("  refused: %s\n", r->error->message);
    assert_non_null(strstr(r->error->message, "memory budget: this client holds 21.9 MiB of its "
                                              "24.0 MiB (--memory-limit-per-client); the session "
                                              "(a ring of 100000 samples) asked for 7.3 MiB"));
    done(r);
    stats st2 = s_stats(&w);
    assert_int_equal(st2.used, st1.used);
    assert_int_equal(st2.sessions, 3);
    /* what a holds still works: a's sessions step */
    r = do_step(&w, "a", a[0], 0, 10);
    assert_ok(r);
    done(r);
    /* a BatchStep whose buffers would pass a's share: refused whole, nothing applied */
    r = do_batch(&w, "a", a[1], 0, 100000);
    assert_error(r, LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED, "steps");
    assert_non_null(strstr(r->error->message, "(--memory-limit-per-client); the batch asked for"));
    done(r);
    assert_int_equal(s_step_index(&w, a[1], "a"), 0);
    assert_int_equal(s_stats(&w).used, st1.used);
    r = do_batch(&w, "a", a[1], 0, 100); /* a small one fits */
    assert_ok(r);
    assert_int_equal(r->batch_step->failed, 0);
    done(r);
    assert_int_equal(s_step_index(&w, a[1], "a"), 100);
    assert_int_equal(s_stats(&w).used, st1.used); /* the batch gave its bytes back */
    /* client b is not held back by a */
    uint32_t b[3];
    for (int i = 0; i < 3; i++)
        b[i] = s_create(&w, "b", RING);
    r = do_step(&w, "b", b[2], 0, 5);
    assert_ok(r);
    done(r);
    /* client c meets the daemon's total: 4 + 6 x 7.3 = 47.9 MiB held, two more fit, no third */
    uint32_t c1 = s_create(&w, "c", RING), c2 = s_create(&w, "c", RING);
    (void)c2;
    r = do_create(&w, "c", RING, 1);
    assert_error(r, LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED, "ring_capacity");
    print_message("  refused: %s\n", r->error->message);
    assert_non_null(strstr(r->error->message, "memory budget: the daemon holds "));
    assert_non_null(strstr(r->error->message, "of its 64.0 MiB (--memory-limit); the session"));
    done(r);
    /* without a ring a session is small: it still fits */
    r = do_create(&w, "c", 0, 0);
    assert_ok(r);
    uint32_t small = r->create->info->id;
    done(r);
    r = do_step(&w, "c", small, 0, 3);
    assert_ok(r);
    done(r);
    /* Destroy gives the bytes back: a may create again */
    stats st3 = s_stats(&w);
    r = do_ref(&w, LUGRE__V1__REQUEST__BODY_DESTROY, a[2], "a");
    assert_ok(r);
    done(r);
    assert_int_equal(s_stats(&w).used, st3.used - one);
    r = do_create(&w, "c", RING, 1);
    assert_ok(r);
    uint32_t c3 = r->create->info->id;
    done(r);
    /* idle expiry gives them back as well (the registry's expiry, at a time far ahead) */
    lugri_session *s = lugri_registry_get(w.svc->reg, c3);
    assert_non_null(s);
    s->idle_timeout_s = 1;
    assert_int_equal(lugri_registry_expire(w.svc->reg, lugri_wall_ms() + 10000, &w.log), 1);
    assert_int_equal(s_stats(&w).used, st3.used - one);
    (void)c1;
    lugri_service_destroy(&w.svc);
}

/* Restore into a new session counts as a Create; the snapshot is refused with the message. */
static void test_restore_fork_counts(void **state)
{
    (void)state;
    world w = {.limit = 0, .per_client = 10u << 20};
    assert_int_equal(s_start(&w), LUGRE_OK);
    uint32_t id = s_create(&w, "a", RING);
    Lugre__V1__Reply *r = do_ref(&w, LUGRE__V1__REQUEST__BODY_SNAPSHOT, id, "a");
    assert_ok(r);
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Restore rs = LUGRE__V1__RESTORE__INIT;
    rs.snapshot = r->snapshot->snapshot;
    q.body_case = LUGRE__V1__REQUEST__BODY_RESTORE;
    q.restore = &rs;
    Lugre__V1__Reply *f = rq(&w, &q, "a"); /* a fork for a: past its 10 MiB */
    assert_error(f, LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED, "snapshot");
    assert_non_null(strstr(f->error->message, "--memory-limit-per-client"));
    done(f);
    q.request_id = 0;
    f = rq(&w, &q, "b"); /* the same for b: it fits */
    assert_ok(f);
    done(f);
    /* in place: the same session, the same bytes */
    uint64_t used = s_stats(&w).used;
    rs.session_id = id;
    q.request_id = 0;
    f = rq(&w, &q, "a");
    assert_ok(f);
    done(f);
    assert_int_equal(s_stats(&w).used, used);
    done(r);
    assert_int_equal(s_stats(&w).limit, 0); /* no total: the log says so */
    lugri_service_destroy(&w.svc);
}

/* A restart with a budget smaller than its state dir: the sessions that fit load in id order,
 * the others stay on disk (logged by id), and a later start with room loads them all. */
static void test_restart_smaller_budget(void **state)
{
    (void)state;
    world w = {.limit = 0, .per_client = 0};
    assert_non_null(fs_temp_dir(w.dir, sizeof w.dir, "lugre-budget-state"));
    assert_int_equal(s_start(&w), LUGRE_OK);
    uint32_t ids[5];
    for (int i = 0; i < 5; i++)
        ids[i] = s_create(&w, i % 2 ? "a" : "b", RING);
    Lugre__V1__Reply *r = do_step(&w, "b", ids[0], 0, 7);
    assert_ok(r);
    done(r);
    uint64_t daemon = s_stats(&w).daemon;
    lugri_service_destroy(&w.svc); /* a clean stop: every session on disk */
    char sessions[512];
    snprintf(sessions, sizeof sessions, "%s/sessions", w.dir);
    assert_int_equal(fs_count_files(sessions, ".snap"), 5);
    /* room for three sessions and a little */
    uint64_t one = s_session_bytes(RING);
    w.limit = daemon + 3 * one + one / 2;
    char logbuf[8192] = "";
    FILE *logf = fmemopen(logbuf, sizeof logbuf - 1, "w");
    assert_non_null(logf);
    w.log.out = logf;
    lugre_server_config c;
    lugre_server_config_default(&c);
    c.retry_cache_kib = 64;
    c.retry_cache_clients = 16;
    c.memory_limit = w.limit;
    c.memory_limit_per_client = 0;
    snprintf(c.state_dir, sizeof c.state_dir, "%s", w.dir);
    w.log.level = LUGRE_LOG_WARN;
    char err[256];
    assert_int_equal(lugri_service_new(&w.svc, &c, &w.log, err, sizeof err), LUGRE_OK);
    fflush(logf);
    stats st = s_stats(&w);
    assert_int_equal(st.sessions, 3);
    for (int i = 0; i < 3; i++)
        assert_non_null(lugri_registry_get(w.svc->reg, ids[i]));
    for (int i = 3; i < 5; i++)
        assert_null(lugri_registry_get(w.svc->reg, ids[i]));
    assert_int_equal(s_step_index(&w, ids[0], "b"), 7);
    char want[128];
    snprintf(want, sizeof want, "2 sessions stay on disk unloaded");
    assert_non_null(strstr(logbuf, want));
    snprintf(want, sizeof want, "nothing deleted): %u %u", ids[3], ids[4]);
    assert_non_null(strstr(logbuf, want));
    assert_non_null(strstr(logbuf, "memory budget: the daemon holds"));
    /* a new session is refused; the files stay */
    r = do_create(&w, "a", RING, 1);
    assert_error(r, LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED, "ring_capacity");
    done(r);
    lugri_service_destroy(&w.svc);
    fclose(logf);
    w.log.out = NULL;
    assert_int_equal(fs_count_files(sessions, ".snap"), 5);
    /* room again: all five */
    w.limit = 0;
    assert_int_equal(s_start(&w), LUGRE_OK);
    assert_int_equal(s_stats(&w).sessions, 5);
    lugri_service_destroy(&w.svc);
    fs_rm_rf(w.dir);
}

/* Too small a budget for the daemon's own buffers: refused at start, saying why. */
static void test_too_small_refused_at_start(void **state)
{
    (void)state;
    lugre_server_config c;
    lugre_server_config_default(&c);
    c.memory_limit = 1u << 20;
    c.memory_limit_per_client = 0;
    lugri_log log = {.level = LUGRE_LOG_ERROR};
    lugri_service *svc = NULL;
    char err[256];
    assert_int_equal(lugri_service_new(&svc, &c, &log, err, sizeof err), LUGRE_EINVAL);
    assert_null(svc);
    assert_non_null(strstr(err, "--memory-limit 1.0 MiB leaves no room for the daemon's own"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reserve_release),
        cmocka_unit_test(test_no_limit_and_many_clients),
        cmocka_unit_test(test_parse_size),
        cmocka_unit_test(test_config_flags),
        cmocka_unit_test(test_default_limit),
        cmocka_unit_test(test_sim_bytes_measured),
        cmocka_unit_test(test_session_bytes_measured),
        cmocka_unit_test(test_service_refuses_past_budgets),
        cmocka_unit_test(test_restore_fork_counts),
        cmocka_unit_test(test_restart_smaller_budget),
        cmocka_unit_test(test_too_small_refused_at_start),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
