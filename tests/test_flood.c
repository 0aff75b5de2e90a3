/* test_flood.c: peers without keys cannot lock others out (docs/security.md, floods). lugred
 * (argv[1]) and `lugre bridge` (argv[2]) as processes on loopback, started with a soft
 * descriptor limit of 1024 and this process's higher hard limit:
 * - both raise the soft limit to the hard one at start;
 * - a flood of FLOOD_N connections on each of the ROUTER, PUB and bridge ports, half of them
 *   silent, half stopping half-way through the ZMTP greeting (the HTTP request's headers on
 *   the bridge's): meanwhile a new client's Hello succeeds, a client connected before
 *   keeps stepping, and the bridge still serves its page;
 * - the daemon and the bridge close the flood's connections themselves after their handshake
 *   (header) timeout, while the flood still holds its ends;
 * - after the flood the descriptors are back to their level before, and the resident memory
 *   within RSS_MARGIN_KIB of it (32 MiB; 128 MiB under ASan);
 * - under CURVE: a flood of silent connections and of handshakes with the wrong server key or
 *   a key nobody listed, the same way;
 * - --heartbeat: a peer that finished its ZMTP handshake and then answers no PING is closed.
 * Every flood is bounded in count and stops when the test closes it; every wait is on a state
 * with a generous deadline. Needs a hard descriptor limit of at least FDS_NEEDED (skipped
 * below it unless LUGRE_TESTS_NO_SKIP=1). */
#define _XOPEN_SOURCE 700 /* POSIX 2008 with X/Open */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <unistd.h>

#include <zmq.h>

#include "lugre/client.h"
#include "support/clock.h"
#include "support/flood.h"
#include "support/fs.h"
#include "support/proc.h"

#define FLOOD_N                1100 /* connections per port */
#define CURVE_BAD_N            200  /* wrong-key handshakes of each kind */
#define SOFT_LIMIT             1024 /* the limit lugred is started with (a shell's default) */
#define FDS_NEEDED             5000 /* this process: four floods at once, and the daemon 2 * FLOOD_N */
#define HANDSHAKE_MS           "4000" /* --handshake-timeout */
#define DEADLINE_S             60.0   /* for anything the daemon is waited on */
#define BRIDGE_MAX_CONNECTIONS 1024   /* lugre bridge's (bridge_ws.c) */
/* what the daemon may keep of a flood (allocator caches); ASan's quarantine holds freed memory */
#if defined(__SANITIZE_ADDRESS__)
#define RSS_MARGIN_KIB (128 * 1024)
#else
#define RSS_MARGIN_KIB (32 * 1024)
#endif

static const char *s_lugred, *s_lugre;

typedef struct fixture {
    char dir[256];
    char log[300];
    char blog[300]; /* the bridge's stderr */
    proc_daemon d;
    proc_daemon bridge; /* only pid is used */
    unsigned bridge_port;
} fixture;

static fixture s_f;

/* ---- helpers ---------------------------------------------------------------------------- */

static int s_skip_or_fail(const char *why)
{
    const char *no = getenv("LUGRE_TESTS_NO_SKIP");
    if (no && strcmp(no, "1") == 0)
        fail_msg("%s (LUGRE_TESTS_NO_SKIP=1)", why);
    fprintf(stderr, "skipped: %s\n", why);
    skip();
    return 0;
}

/* this process needs FDS_NEEDED descriptors: the floods' ends */
static void s_need_fds(void)
{
    if (flood_need_fds(FDS_NEEDED) != 0)
        s_skip_or_fail("the hard descriptor limit is below what the floods need");
}

static lugre_client *s_client(const char *endpoint, const lugre_client_keys *k)
{
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.timeout_ms = 10000;
    o.retries = 2;
    if (k)
        lugre_client_keys_apply(k, &o);
    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, endpoint, &o), LUGRE_OK);
    return c;
}

static void s_ok(lugre_client *c, int rc, const char *what)
{
    if (rc != LUGRE_OK)
        print_error("%s: %s\n", what, lugre_client_last_error(c)->message);
    assert_int_equal(rc, LUGRE_OK);
}

static uint32_t s_create(lugre_client *c)
{
    lugre_create_opts o;
    lugre_create_opts_init(&o);
    lugre_session_info info;
    s_ok(c, lugre_client_create(c, &o, &info), "create");
    return info.id;
}

static void s_steps(lugre_client *c, uint32_t id, uint64_t *step, uint32_t count)
{
    lugre_step_result r;
    s_ok(c, lugre_client_step(c, id, *step, count, NULL, &r), "step");
    *step += count;
}

/* A new client's Hello, and the client's Stats. */
static void s_new_hello(const char *endpoint, const lugre_client_keys *k)
{
    lugre_client *c = s_client(endpoint, k);
    s_ok(c, lugre_client_hello(c, NULL), "hello of a new client");
    lugre_client_destroy(&c);
}

/* Waits until pid holds more than level descriptors (above) or at most level (!above). */
static unsigned s_wait_fds(pid_t pid, int above, unsigned level, double timeout_s)
{
    double deadline = now_s() + timeout_s;
    unsigned n = proc_fds(pid);
    while ((above ? n <= level : n > level) && now_s() < deadline) {
        sleep_s(0.05);
        n = proc_fds(pid);
    }
    return n;
}

/* Waits until every connection of f has been closed by the other side. */
static unsigned s_wait_closed(flood *f, double timeout_s)
{
    double deadline = now_s() + timeout_s;
    unsigned n = flood_closed_by_peer(f);
    while (n < f->n && now_s() < deadline) {
        sleep_s(0.2);
        n = flood_closed_by_peer(f);
    }
    return n;
}

/* GET / on the bridge; 1 when an HTTP response came (within timeout_s). */
static int s_http_get(unsigned port, double timeout_s)
{
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0 || connect(fd, (struct sockaddr *)&a, sizeof a) != 0) {
        if (fd >= 0)
            close(fd);
        return 0;
    }
    static const char req[] = "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
    char buf[16] = "";
    size_t got = 0;
    double deadline = now_s() + timeout_s;
    if (send(fd, req, sizeof req - 1, MSG_NOSIGNAL) == (ssize_t)(sizeof req - 1))
        while (got < 9 && now_s() < deadline) {
            struct pollfd p = {fd, POLLIN, 0};
            if (poll(&p, 1, 100) <= 0)
                continue;
            ssize_t n = recv(fd, buf + got, 9 - got, 0);
            if (n <= 0)
                break;
            got += (size_t)n;
        }
    close(fd);
    return got == 9 && memcmp(buf, "HTTP/1.1 ", 9) == 0;
}

/* FLOOD_N connections to port: FLOOD_N / 2 silent, the others sending what half says. */
static void s_flood_half_and_half(flood *f, unsigned port, flood_kind half)
{
    assert_int_equal(flood_open(f, port, FLOOD_N / 2, FLOOD_SILENT, 20), FLOOD_N / 2);
    assert_int_equal(flood_open(f, port, FLOOD_N - FLOOD_N / 2, half, 20), FLOOD_N - FLOOD_N / 2);
    assert_int_equal(f->n, FLOOD_N);
}

static void s_stats(lugre_client *c, lugre_stats *st)
{
    s_ok(c, lugre_client_stats(c, st), "stats");
}

static int setup(void **state)
{
    (void)state;
    memset(&s_f, 0, sizeof s_f);
    if (!fs_temp_dir(s_f.dir, sizeof s_f.dir, "lugre-flood"))
        return -1;
    snprintf(s_f.log, sizeof s_f.log, "%s/lugred.log", s_f.dir);
    snprintf(s_f.blog, sizeof s_f.blog, "%s/bridge.log", s_f.dir);
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    int st = 0;
    if (s_f.bridge.pid > 0)
        st |= proc_daemon_stop(&s_f.bridge);
    if (s_f.d.pid > 0)
        st |= proc_daemon_stop(&s_f.d);
    if (st != 0) { /* a sanitizer report, a crash: show the logs */
        fprintf(stderr, "exit status %d; lugred's log:\n", st);
        char *log = (char *)fs_read_file(s_f.log, NULL);
        fprintf(stderr, "%s\nthe bridge's log:\n", log ? log : "");
        free(log);
        log = (char *)fs_read_file(s_f.blog, NULL);
        fprintf(stderr, "%s\n", log ? log : "");
        free(log);
    }
    fs_rm_rf(s_f.dir);
    return st == 0 ? 0 : -1;
}

/* lugred with the soft limit SOFT_LIMIT; the limit it runs with is the hard one. */
static void s_start_lugred(const char *const *extra)
{
    assert_int_equal(flood_lugred_start(&s_f.d, s_lugred, SOFT_LIMIT, extra, s_f.log), 0);
    long soft = proc_fd_soft_limit(s_f.d.pid);
    fprintf(stderr, "lugred runs with a descriptor limit of %ld (started with %d)\n", soft,
            SOFT_LIMIT);
    assert_true(soft >= FDS_NEEDED);
}

/* ---- tests ------------------------------------------------------------------------------ */

static void test_plaintext_flood(void **state)
{
    (void)state;
    s_need_fds();
    const char *extra[] = {"--handshake-timeout", HANDSHAKE_MS, NULL};
    s_start_lugred(extra);
    /* the bridge, with the same soft limit */
    s_f.bridge_port = proc_free_port();
    char listen[64];
    snprintf(listen, sizeof listen, "127.0.0.1:%u", s_f.bridge_port);
    char *bargv[] = {(char *)s_lugre, "--server", s_f.d.rpc, "bridge", "--listen", listen, NULL};
    s_f.bridge.pid = flood_spawn(bargv, SOFT_LIMIT, s_f.blog);
    assert_true(s_f.bridge.pid > 0);
    assert_true(flood_wait_listening(s_f.bridge_port, 20));
    assert_true(proc_fd_soft_limit(s_f.bridge.pid) >= FDS_NEEDED);

    /* a client from before the flood, with a session */
    lugre_client *old = s_client(s_f.d.rpc, NULL);
    s_ok(old, lugre_client_hello(old, NULL), "hello");
    uint32_t id = s_create(old);
    uint64_t step = 0;
    s_steps(old, id, &step, 10);
    assert_true(s_http_get(s_f.bridge_port, 20));
    unsigned fds0 = proc_fds(s_f.d.pid), bfds0 = proc_fds(s_f.bridge.pid);
    long rss0 = proc_rss_kib(s_f.d.pid);
    lugre_stats st0;
    s_stats(old, &st0);

    /* the flood */
    flood router = {0}, pub = {0}, bridge = {0};
    double t0 = now_s();
    /* half of each port's silent, half stopping part-way (ZMTP greeting, HTTP headers) */
    s_flood_half_and_half(&router, endpoint_port(s_f.d.rpc), FLOOD_HALF_GREETING);
    s_flood_half_and_half(&pub, endpoint_port(s_f.d.pub), FLOOD_HALF_GREETING);
    s_flood_half_and_half(&bridge, s_f.bridge_port, FLOOD_HALF_HTTP);
    /* it holds more descriptors of the daemon than the limit it was started with */
    unsigned peak = s_wait_fds(s_f.d.pid, 1, SOFT_LIMIT, DEADLINE_S);
    fprintf(stderr, "flood of %u connections: lugred holds %u descriptors (%u before), %.2f s\n",
            3 * FLOOD_N, peak, fds0, now_s() - t0);
    assert_true(peak > SOFT_LIMIT);

    /* meanwhile: a new client gets in, the old one keeps stepping, the bridge serves */
    s_new_hello(s_f.d.rpc, NULL);
    s_steps(old, id, &step, 10);
    s_steps(old, id, &step, 10);
    /* the bridge holds at most its limit of connections (1024), the rest wait to be accepted */
    unsigned bfds = proc_fds(s_f.bridge.pid);
    fprintf(stderr, "the bridge holds %u descriptors (%u before) of a flood of %u\n", bfds, bfds0,
            FLOOD_N);
    assert_true(bfds <= bfds0 + BRIDGE_MAX_CONNECTIONS + 8);
    assert_true(s_http_get(s_f.bridge_port, 30)); /* past its connection limit: may wait */
    lugre_stats st;
    s_stats(old, &st);
    assert_int_equal(st.fd_limit_reached, st0.fd_limit_reached);
    assert_true(st.fd_limit >= FDS_NEEDED);

    /* the daemon and the bridge close the flood's connections themselves */
    unsigned after = s_wait_fds(s_f.d.pid, 0, fds0 + 8, DEADLINE_S);
    fprintf(stderr, "lugred closed the flood: %u descriptors %.2f s after it began\n", after,
            now_s() - t0);
    assert_true(after <= fds0 + 8);
    assert_int_equal(s_wait_closed(&router, DEADLINE_S), FLOOD_N);
    assert_int_equal(s_wait_closed(&pub, DEADLINE_S), FLOOD_N);
    assert_true(s_wait_fds(s_f.bridge.pid, 0, bfds0 + 8, DEADLINE_S) <= bfds0 + 8);
    assert_int_equal(s_wait_closed(&bridge, DEADLINE_S), FLOOD_N);
    s_stats(old, &st);
    assert_true(st.handshake_failures >= st0.handshake_failures + 2 * FLOOD_N);
    assert_true(st.connections_closed >= st0.connections_closed + 2 * FLOOD_N);

    /* after it: nothing leaked */
    flood_close(&router);
    flood_close(&pub);
    flood_close(&bridge);
    s_steps(old, id, &step, 10);
    unsigned fds1 = s_wait_fds(s_f.d.pid, 0, fds0, DEADLINE_S);
    long rss1 = proc_rss_kib(s_f.d.pid);
    fprintf(stderr, "after the flood: %u descriptors (%u before), resident %ld KiB (%ld before)\n",
            fds1, fds0, rss1, rss0);
    assert_true(fds1 <= fds0);
    assert_true(rss1 <= rss0 + RSS_MARGIN_KIB);
    assert_true(s_wait_fds(s_f.bridge.pid, 0, bfds0, DEADLINE_S) <= bfds0);
    s_stats(old, &st);
    assert_int_equal(st.fd_limit_reached, st0.fd_limit_reached);
    assert_true(st.connections_open <= st0.connections_open);
    lugre_client_destroy(&old);
}

/* `lugre keygen DIR/name` */
static void s_keygen(const char *name)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", s_f.dir, name);
    char *argv[] = {(char *)s_lugre, "keygen", path, NULL};
    proc_result r;
    assert_int_equal(proc_run(argv, &r, 30), 0);
    if (r.status != 0)
        print_error("lugre keygen: %s\n", r.err);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
}

/* n DEALERs in ctx that try a CURVE handshake once (no reconnect): with a random server key
 * (wrong_server) or the right one and a client key nobody listed. */
static void s_bad_handshakes(void *ctx, void **socks, int n, const char *ep, const char *server,
                             int wrong_server)
{
    for (int i = 0; i < n; i++) {
        char pub[41], sec[41], fake[41], fake_sec[41];
        assert_int_equal(zmq_curve_keypair(pub, sec), 0);
        assert_int_equal(zmq_curve_keypair(fake, fake_sec), 0);
        void *s = zmq_socket(ctx, ZMQ_DEALER);
        assert_non_null(s);
        int linger = 0, never = -1;
        zmq_setsockopt(s, ZMQ_LINGER, &linger, sizeof linger);
        zmq_setsockopt(s, ZMQ_RECONNECT_IVL, &never, sizeof never);
        assert_int_equal(zmq_setsockopt(s, ZMQ_CURVE_SERVERKEY, wrong_server ? fake : server, 40),
                         0);
        assert_int_equal(zmq_setsockopt(s, ZMQ_CURVE_PUBLICKEY, pub, 40), 0);
        assert_int_equal(zmq_setsockopt(s, ZMQ_CURVE_SECRETKEY, sec, 40), 0);
        assert_int_equal(zmq_connect(s, ep), 0);
        socks[i] = s;
    }
}

static void test_curve_flood(void **state)
{
    (void)state;
    s_need_fds();
    s_keygen("server");
    s_keygen("alice");
    char keys[400], sub[420], from[512], to[512], secret[512];
    snprintf(keys, sizeof keys, "%s/keys", s_f.dir);
    mkdir(keys, 0755);
    snprintf(sub, sizeof sub, "%s/controllers", keys);
    mkdir(sub, 0755);
    snprintf(from, sizeof from, "%s/alice", s_f.dir);
    snprintf(to, sizeof to, "%s/alice.key", sub);
    size_t n = 0;
    uint8_t *cert = fs_read_file(from, &n);
    assert_non_null(cert);
    FILE *f = fopen(to, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(cert, 1, n, f), n);
    fclose(f);
    free(cert);
    snprintf(secret, sizeof secret, "%s/server_secret", s_f.dir);
    const char *extra[] = {"--secret-key",        secret,       "--keys-dir", keys,
                           "--handshake-timeout", HANDSHAKE_MS, NULL};
    s_start_lugred(extra);

    char spath[512], apath[512], err[512];
    snprintf(spath, sizeof spath, "%s/server", s_f.dir);
    snprintf(apath, sizeof apath, "%s/alice", s_f.dir);
    lugre_client_keys k;
    assert_int_equal(lugre_client_keys_load(&k, spath, apath, err, sizeof err), LUGRE_OK);
    lugre_client *old = s_client(s_f.d.rpc, &k);
    s_ok(old, lugre_client_hello(old, NULL), "hello");
    uint32_t id = s_create(old);
    uint64_t step = 0;
    s_steps(old, id, &step, 10);
    unsigned fds0 = proc_fds(s_f.d.pid);
    long rss0 = proc_rss_kib(s_f.d.pid);
    lugre_stats st0;
    s_stats(old, &st0);

    /* silent connections, and handshakes with a wrong server key or an unlisted client key */
    flood silent = {0};
    assert_int_equal(flood_open(&silent, endpoint_port(s_f.d.rpc), FLOOD_N, FLOOD_SILENT, 20),
                     FLOOD_N);
    void *ctx = zmq_ctx_new();
    assert_non_null(ctx);
    assert_int_equal(zmq_ctx_set(ctx, ZMQ_MAX_SOCKETS, 4 * CURVE_BAD_N + 16), 0);
    void *socks[2 * CURVE_BAD_N];
    s_bad_handshakes(ctx, socks, CURVE_BAD_N, s_f.d.rpc, k.server_key, 1);
    s_bad_handshakes(ctx, socks + CURVE_BAD_N, CURVE_BAD_N, s_f.d.rpc, k.server_key, 0);
    unsigned peak = s_wait_fds(s_f.d.pid, 1, SOFT_LIMIT, DEADLINE_S);
    fprintf(stderr, "CURVE flood: lugred holds %u descriptors (%u before)\n", peak, fds0);
    assert_true(peak > SOFT_LIMIT);

    /* meanwhile */
    s_new_hello(s_f.d.rpc, &k);
    s_steps(old, id, &step, 10);

    /* the wrong keys are refused, the silent ones closed after the handshake timeout */
    lugre_stats st;
    double deadline = now_s() + DEADLINE_S;
    do {
        sleep_s(0.1);
        s_stats(old, &st);
    } while (st.handshake_failures < st0.handshake_failures + FLOOD_N + 2 * CURVE_BAD_N &&
             now_s() < deadline);
    fprintf(stderr, "CURVE flood: %llu handshakes failed\n",
            (unsigned long long)(st.handshake_failures - st0.handshake_failures));
    assert_true(st.handshake_failures >= st0.handshake_failures + FLOOD_N + 2 * CURVE_BAD_N);
    assert_int_equal(st.fd_limit_reached, st0.fd_limit_reached);
    assert_true(s_wait_fds(s_f.d.pid, 0, fds0 + 8, DEADLINE_S) <= fds0 + 8);
    assert_int_equal(s_wait_closed(&silent, DEADLINE_S), FLOOD_N);

    /* after it */
    for (int i = 0; i < 2 * CURVE_BAD_N; i++)
        zmq_close(socks[i]);
    zmq_ctx_term(ctx);
    flood_close(&silent);
    s_steps(old, id, &step, 10);
    unsigned fds1 = s_wait_fds(s_f.d.pid, 0, fds0, DEADLINE_S);
    long rss1 = proc_rss_kib(s_f.d.pid);
    fprintf(stderr,
            "after the CURVE flood: %u descriptors (%u before), resident %ld KiB "
            "(%ld before)\n",
            fds1, fds0, rss1, rss0);
    assert_true(fds1 <= fds0);
    assert_true(rss1 <= rss0 + RSS_MARGIN_KIB);
    lugre_client_destroy(&old);
    lugre_client_keys_clear(&k);
}

/* A ZMTP 3.1 peer (NULL mechanism, a DEALER) that finishes its handshake on fd and then never
 * says anything again, not even an answer to a PING. 1 when the handshake went through. */
static int s_zmtp_ready_then_silent(int fd)
{
    unsigned char greeting[64] = {0xff, 0, 0, 0, 0, 0, 0, 0, 0, 0x7f, 3, 1, 'N', 'U', 'L', 'L'};
    static const unsigned char ready[] = {0x04, 28,  0x05, 'R', 'E', 'A', 'D', 'Y', 11,  'S',
                                          'o',  'c', 'k',  'e', 't', '-', 'T', 'y', 'p', 'e',
                                          0,    0,   0,    6,   'D', 'E', 'A', 'L', 'E', 'R'};
    int flags = fcntl(fd, F_GETFL);
    fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
    struct timeval tv = {10, 0};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    if (send(fd, greeting, sizeof greeting, MSG_NOSIGNAL) != (ssize_t)sizeof greeting ||
        send(fd, ready, sizeof ready, MSG_NOSIGNAL) != (ssize_t)sizeof ready)
        return 0;
    /* the daemon's greeting (64 bytes) and its READY command */
    unsigned char buf[256];
    size_t got = 0;
    while (got < 64 + 2) {
        ssize_t n = recv(fd, buf + got, sizeof buf - got, 0);
        if (n <= 0)
            return 0;
        got += (size_t)n;
    }
    return buf[0] == 0xff && buf[10] == 3 && (buf[64] & 0x04);
}

/* --heartbeat: a peer that finished its handshake and then went dead (answers no PING) is
 * closed by the daemon after three heartbeat intervals; a live client is not. */
static void test_heartbeat_closes_dead_peers(void **state)
{
    (void)state;
    const char *extra[] = {"--heartbeat", "300", NULL};
    s_start_lugred(extra);
    lugre_client *live = s_client(s_f.d.rpc, NULL);
    s_ok(live, lugre_client_hello(live, NULL), "hello");
    flood dead = {0};
    assert_int_equal(flood_open(&dead, endpoint_port(s_f.d.rpc), 1, FLOOD_SILENT, 20), 1);
    assert_true(s_zmtp_ready_then_silent(dead.fd[0]));
    fcntl(dead.fd[0], F_SETFL, fcntl(dead.fd[0], F_GETFL) | O_NONBLOCK);
    double t0 = now_s();
    assert_int_equal(s_wait_closed(&dead, DEADLINE_S), 1);
    fprintf(stderr, "a dead peer was closed %.2f s after its handshake (--heartbeat 300)\n",
            now_s() - t0);
    flood_close(&dead);
    s_ok(live, lugre_client_hello(live, NULL), "hello of the live client");
    lugre_client_destroy(&live);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: %s LUGRED LUGRE\n", argv[0]);
        return 2;
    }
    s_lugred = argv[1];
    s_lugre = argv[2];
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_plaintext_flood, setup, teardown),
        cmocka_unit_test_setup_teardown(test_curve_flood, setup, teardown),
        cmocka_unit_test_setup_teardown(test_heartbeat_closes_dead_peers, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
