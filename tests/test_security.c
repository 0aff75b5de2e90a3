/* test_security.c: lugred with CURVE as a separate process on free loopback ports (argv[1]
 * is lugred, argv[2] the lugre CLI), an allowlist directory of keys made by `lugre keygen`,
 * clients through the library (and raw sockets where a handshake is watched):
 *
 * - a controller key works; an unknown key, a plaintext client and a wrong server key are
 *   all refused: no reply within a short timeout (the TCP connection is accepted, the CURVE
 *   handshake fails, so the REQ socket never gets an answer), and the daemon's request
 *   counter shows that nothing reached dispatch; the unknown key's client sees the ZAP 400;
 * - the refusals libzmq makes without asking ZAP (a plaintext client on the ROUTER and on the
 *   PUB socket, a wrong server key) each get a WARN line with the socket, the event and its
 *   reason and a running count; a refused key stays one WARN line (the ZAP handler's); a flood
 *   of bad handshakes is held to a few lines a second plus a count of the rest;
 * - a monitor key gets PERMISSION_DENIED on Step, Configure, Destroy (and Create) but can
 *   Get, List, ReadTrace and subscribe; a subscriber without keys receives nothing;
 * - another controller's private session is refused, a shared one allowed;
 * - session quotas count per key, across connections;
 * - keys added to the allowlist and reloaded by SIGHUP take effect, removed ones stop working
 *   for new connections and, on an open connection, at the next request (UNAUTHENTICATED);
 *   a broken file is skipped and logged, an unreadable directory keeps the old list;
 * - idle sessions expire with a log line;
 * - binding 0.0.0.0 without CURVE is refused unless --insecure;
 * - `lugre keygen` writes the secret with mode 0600 and never overwrites by accident; the
 *   CLI takes --server-key/--key and LUGRE_SERVER_KEY/LUGRE_KEY. */
#define _XOPEN_SOURCE 700 /* POSIX 2008 with X/Open */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <zmq.h>

#include "lugre/cert.h"
#include "lugre/client.h"
#include "lugre/v1/lugre.pb-c.h"
#include "support/clock.h"
#include "support/fs.h"
#include "support/proc.h"

#define SHORT_MS   400 /* how long a refused client waits for a reply */
#define PER_CLIENT 3   /* --max-sessions-per-client */
#define RELOAD_S   5.0 /* how long a SIGHUP may take to show */

static const char *s_lugred, *s_lugre;

typedef struct fixture {
    char dir[256];  /* everything of this run */
    char keys[300]; /* the allowlist */
    char log[300];  /* lugred's stderr */
    proc_daemon d;
    char server_pub[41];
} fixture;

static fixture s_f;

/* ---- helpers ---------------------------------------------------------------------------- */

static void s_path(char *out, size_t len, const char *rel)
{
    snprintf(out, len, "%s/%s", s_f.dir, rel);
}

static void s_copy(const char *from_rel, const char *to_rel)
{
    char from[512], to[512], buf[4096];
    s_path(from, sizeof from, from_rel);
    s_path(to, sizeof to, to_rel);
    FILE *in = fopen(from, "rb"), *out = fopen(to, "wb");
    assert_non_null(in);
    assert_non_null(out);
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, in)) > 0)
        assert_int_equal(fwrite(buf, 1, n, out), n);
    fclose(in);
    assert_int_equal(fclose(out), 0);
}

/* `lugre keygen DIR/name`; the public key into pub (may be NULL). */
static void s_keygen(const char *name, char pub[41])
{
    char path[512];
    s_path(path, sizeof path, name);
    char *argv[] = {(char *)s_lugre, "keygen", path, NULL};
    proc_result r;
    assert_int_equal(proc_run(argv, &r, 30), 0);
    if (r.status != 0)
        print_error("lugre keygen: %s\n", r.err);
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "public key "));
    proc_result_free(&r);
    if (pub) {
        lugre_cert c;
        char err[512];
        assert_int_equal(lugre_cert_load(&c, path, LUGRE_CERT_PUBLIC, err, sizeof err), LUGRE_OK);
        memcpy(pub, c.public_key, 41);
    }
}

/* A client with key pair `name` (NULL: plaintext); server_key NULL: the daemon's. */
static lugre_client *s_client(const char *name, const char *server_key, int timeout_ms, int retries)
{
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.timeout_ms = timeout_ms;
    o.retries = retries;
    lugre_client_keys k;
    char spath[512], kpath[512], err[512];
    s_path(spath, sizeof spath, "server");
    if (name) {
        s_path(kpath, sizeof kpath, name);
        int rc =
            lugre_client_keys_load(&k, server_key ? server_key : spath, kpath, err, sizeof err);
        if (rc != LUGRE_OK)
            print_error("keys: %s\n", err);
        assert_int_equal(rc, LUGRE_OK);
        assert_true(k.loaded);
        lugre_client_keys_apply(&k, &o);
    }
    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, s_f.d.rpc, &o), LUGRE_OK);
    if (name)
        lugre_client_keys_clear(&k);
    return c;
}

static void s_hello_ok(lugre_client *c)
{
    int rc = lugre_client_hello(c, NULL);
    if (rc != LUGRE_OK)
        print_error("hello: %s\n", lugre_client_last_error(c)->message);
    assert_int_equal(rc, LUGRE_OK);
}

static uint64_t s_requests_served(void)
{
    lugre_client *c = s_client("alice", NULL, 5000, 1);
    lugre_stats st;
    assert_int_equal(lugre_client_stats(c, &st), LUGRE_OK);
    lugre_client_destroy(&c);
    return st.requests;
}

static uint32_t s_create(lugre_client *c, int shared, int stream, uint32_t idle)
{
    lugre_create_opts o;
    lugre_create_opts_init(&o);
    o.shared = shared;
    o.stream = stream;
    o.batch_samples = 10;
    o.idle_timeout_s = idle;
    lugre_session_info info;
    int rc = lugre_client_create(c, &o, &info);
    if (rc != LUGRE_OK)
        print_error("create: %s\n", lugre_client_last_error(c)->message);
    assert_int_equal(rc, LUGRE_OK);
    return info.id;
}

static void s_read_keys(const char *name, char pub[41], char sec[41])
{
    char path[512], err[512];
    s_path(path, sizeof path, name);
    strcat(path, "_secret");
    lugre_cert c;
    assert_int_equal(lugre_cert_load(&c, path, LUGRE_CERT_SECRET, err, sizeof err), LUGRE_OK);
    memcpy(pub, c.public_key, 41);
    memcpy(sec, c.secret_key, 41);
    lugre_cert_clear(&c);
}

/* What a raw REQ socket saw in wait_ms: a reply, and the handshake events of its monitor. */
typedef struct probe {
    int replied;
    int succeeded;     /* ZMQ_EVENT_HANDSHAKE_SUCCEEDED */
    int auth_status;   /* ZMQ_EVENT_HANDSHAKE_FAILED_AUTH: the ZAP status code */
    int protocol_fail; /* ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL */
} probe;

static probe s_probe(const char *what, int verbose, const char *server_key, const char *pub,
                     const char *sec, int wait_ms)
{
    probe p = {0};
    void *ctx = zmq_ctx_new();
    void *req = zmq_socket(ctx, ZMQ_REQ);
    int linger = 0;
    zmq_setsockopt(req, ZMQ_LINGER, &linger, sizeof linger);
    if (server_key) {
        assert_int_equal(zmq_setsockopt(req, ZMQ_CURVE_SERVERKEY, server_key, 40), 0);
        assert_int_equal(zmq_setsockopt(req, ZMQ_CURVE_PUBLICKEY, pub, 40), 0);
        assert_int_equal(zmq_setsockopt(req, ZMQ_CURVE_SECRETKEY, sec, 40), 0);
    }
    assert_int_equal(zmq_socket_monitor(req, "inproc://probe", ZMQ_EVENT_ALL), 0);
    void *mon = zmq_socket(ctx, ZMQ_PAIR);
    zmq_setsockopt(mon, ZMQ_LINGER, &linger, sizeof linger);
    assert_int_equal(zmq_connect(mon, "inproc://probe"), 0);
    assert_int_equal(zmq_connect(req, s_f.d.rpc), 0);
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Hello h = LUGRE__V1__HELLO__INIT;
    h.major = 1;
    q.request_id = 1;
    q.body_case = LUGRE__V1__REQUEST__BODY_HELLO;
    q.hello = &h;
    uint8_t buf[64];
    size_t n = lugre__v1__request__pack(&q, buf);
    assert_int_equal(zmq_send(req, buf, n, 0), (int)n);
    double end = now_s() + wait_ms / 1e3;
    while (now_s() < end && !p.replied && !p.auth_status) {
        zmq_pollitem_t it[] = {{.socket = req, .events = ZMQ_POLLIN},
                               {.socket = mon, .events = ZMQ_POLLIN}};
        int left = (int)((end - now_s()) * 1e3) + 1;
        if (zmq_poll(it, 2, left) <= 0)
            continue;
        if (it[0].revents & ZMQ_POLLIN) {
            char r[4096];
            if (zmq_recv(req, r, sizeof r, ZMQ_DONTWAIT) >= 0)
                p.replied = 1;
        }
        if (it[1].revents & ZMQ_POLLIN) {
            uint8_t ev[6];
            char ep[256];
            if (zmq_recv(mon, ev, sizeof ev, 0) == 6 && zmq_recv(mon, ep, sizeof ep, 0) >= 0) {
                uint16_t e;
                uint32_t v;
                memcpy(&e, ev, 2);
                memcpy(&v, ev + 2, 4);
                if (e == ZMQ_EVENT_HANDSHAKE_SUCCEEDED)
                    p.succeeded = 1;
                else if (e == ZMQ_EVENT_HANDSHAKE_FAILED_AUTH)
                    p.auth_status = (int)v;
                else if (e == ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL)
                    p.protocol_fail = 1;
            }
        }
    }
    if (verbose)
        print_message("%-18s reply %d, handshake succeeded %d, ZAP status %d, protocol error %d\n",
                      what, p.replied, p.succeeded, p.auth_status, p.protocol_fail);
    zmq_socket_monitor(req, NULL, 0);
    zmq_close(mon);
    zmq_close(req);
    zmq_ctx_term(ctx);
    return p;
}

/* Hello as `name` on a new connection: 1 answered, 0 refused by the ZAP handler (the 400 is
 * seen on the socket monitor, so a slow daemon is not mistaken for a refusal). */
static int s_admitted(const char *name)
{
    char pub[41], sec[41];
    s_read_keys(name, pub, sec);
    probe p = s_probe(name, 0, s_f.server_pub, pub, sec, 10000);
    assert_true(p.replied || p.auth_status == 400);
    return p.replied;
}

/* The log's size now: what a test reads after it is what happened since. */
static long s_log_size(void)
{
    struct stat st;
    return stat(s_f.log, &st) == 0 ? (long)st.st_size : 0;
}

static char *s_read_log(void)
{
    char *buf = (char *)fs_read_file(s_f.log, NULL);
    assert_non_null(buf);
    return buf;
}

/* The log from byte `from` on. */
static char *s_read_log_from(long from)
{
    char *all = s_read_log();
    size_t n = strlen(all);
    if (from > 0 && (size_t)from <= n)
        memmove(all, all + from, n - (size_t)from + 1);
    return all;
}

/* The first WARN line of text holding a and b (b may be NULL), copied into line; 0: none. */
static int s_warn_line(const char *text, const char *a, const char *b, char *line, size_t len)
{
    for (const char *p = text; *p;) {
        const char *end = strchr(p, '\n');
        size_t n = end ? (size_t)(end - p) : strlen(p);
        char buf[2048];
        size_t k = n < sizeof buf - 1 ? n : sizeof buf - 1;
        memcpy(buf, p, k);
        buf[k] = '\0';
        if (strstr(buf, " lugred warn ") && strstr(buf, a) && (!b || strstr(buf, b))) {
            if (line)
                snprintf(line, len, "%s", buf);
            return 1;
        }
        p += n + (end != NULL);
    }
    return 0;
}

/* A SUB without keys on the daemon's stream for wait_ms: 1 if anything arrived. */
static int s_plain_subscriber(int wait_ms)
{
    void *ctx = zmq_ctx_new();
    void *sub = zmq_socket(ctx, ZMQ_SUB);
    int linger = 0;
    zmq_setsockopt(sub, ZMQ_LINGER, &linger, sizeof linger);
    zmq_setsockopt(sub, ZMQ_SUBSCRIBE, "", 0);
    assert_int_equal(zmq_connect(sub, s_f.d.pub), 0);
    zmq_pollitem_t it = {.socket = sub, .events = ZMQ_POLLIN};
    int got = zmq_poll(&it, 1, wait_ms) > 0;
    zmq_close(sub);
    zmq_ctx_term(ctx);
    return got;
}

/* Makes refused handshakes (`what`: 0 plaintext on the ROUTER, 1 wrong server key, 2 plaintext
 * on the PUB), each refused, until the log since `from` has a WARN line with a and b, within
 * a generous deadline (libzmq retries on its own schedule; the daemon may be slow). */
static int s_refused_until_logged(int what, long from, const char *a, const char *b, char *line,
                                  size_t len)
{
    char apub[41], asec[41], epub[41], esec[41];
    s_read_keys("alice", apub, asec);
    s_read_keys("eve", epub, esec);
    double end = now_s() + 60.0;
    while (now_s() < end) {
        if (what == 2) {
            assert_false(s_plain_subscriber(300));
        } else {
            probe p = what == 0 ? s_probe("plaintext", 0, NULL, NULL, NULL, 300)
                                : s_probe("wrong server key", 0, epub, apub, asec, 300);
            assert_false(p.replied);
            assert_false(p.succeeded);
        }
        for (int i = 0; i < 20; i++) { /* up to 2 s for the line of this try */
            char *log = s_read_log_from(from);
            int found = s_warn_line(log, a, b, line, len);
            free(log);
            if (found)
                return 1;
            sleep_ms(100);
        }
    }
    return 0;
}

/* The running count at the end of a refusal line ("; N refused so far"); 0 if none. */
static unsigned long long s_refused_count(const char *line)
{
    const char *last = NULL;
    for (const char *q = strstr(line, "; "); q; q = strstr(q + 2, "; "))
        last = q;
    unsigned long long n = 0;
    return last && sscanf(last, "; %llu refused so far", &n) == 1 ? n : 0;
}

/* ---- setup ------------------------------------------------------------------------------ */

static int setup(void **state)
{
    (void)state;
    memset(&s_f, 0, sizeof s_f);
    if (!fs_temp_dir(s_f.dir, sizeof s_f.dir, "lugre-security"))
        return -1;
    snprintf(s_f.keys, sizeof s_f.keys, "%s/keys", s_f.dir);
    snprintf(s_f.log, sizeof s_f.log, "%s/lugred.log", s_f.dir);
    char sub[400];
    mkdir(s_f.keys, 0755);
    snprintf(sub, sizeof sub, "%s/controllers", s_f.keys);
    mkdir(sub, 0755);
    snprintf(sub, sizeof sub, "%s/monitors", s_f.keys);
    mkdir(sub, 0755);
    /* the daemon, three controllers, a monitor, and two keys nobody listed (yet) */
    s_keygen("server", s_f.server_pub);
    const char *names[] = {"alice", "bob", "carol", "mon", "eve", "dave"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        s_keygen(names[i], NULL);
    s_copy("alice", "keys/controllers/alice.key");
    s_copy("bob", "keys/controllers/bob.key");
    s_copy("carol", "keys/controllers/carol.key");
    s_copy("mon", "keys/monitors/mon.key");
    /* lugred with its stderr in a file, for the log lines */
    char secret[512], script[512], per[16];
    s_path(secret, sizeof secret, "server_secret");
    snprintf(script, sizeof script, "exec \"$0\" \"$@\" 2>>%s", s_f.log);
    snprintf(per, sizeof per, "%d", PER_CLIENT);
    char *argv[] = {"/bin/sh",
                    "-c",
                    script,
                    (char *)s_lugred,
                    "--rpc",
                    "tcp://127.0.0.1:*",
                    "--pub",
                    "tcp://127.0.0.1:*",
                    "--secret-key",
                    secret,
                    "--keys-dir",
                    s_f.keys,
                    "--max-sessions-per-client",
                    per,
                    NULL};
    if (proc_daemon_start(&s_f.d, argv, 30) != 0)
        return -1;
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    int st = s_f.d.pid > 0 ? proc_daemon_stop(&s_f.d) : 0;
    if (st != 0) { /* a sanitizer report, a crash: show the log */
        char *log = s_read_log();
        fprintf(stderr, "lugred exit status %d; its log:\n%s\n", st, log);
        free(log);
    }
    fs_rm_rf(s_f.dir);
    return st == 0 ? 0 : -1;
}

/* ---- tests ------------------------------------------------------------------------------ */

static void test_controller_key_works(void **state)
{
    (void)state;
    lugre_client *c = s_client("alice", NULL, 5000, 1);
    lugre_hello_info h;
    assert_int_equal(lugre_client_hello(c, &h), LUGRE_OK);
    uint32_t id = s_create(c, 0, 0, 0);
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    assert_int_equal(lugre_client_step(c, id, 0, 25, NULL, &r), LUGRE_OK);
    assert_int_equal(r.step_index, 25);
    lugre_session_detail d;
    assert_int_equal(lugre_client_get(c, id, &d), LUGRE_OK);
    char alice[41], sec[41];
    s_read_keys("alice", alice, sec);
    assert_string_equal(d.info.owner, alice); /* SessionInfo.owner is the creator's key */
    assert_int_equal(lugre_client_destroy_session(c, id), LUGRE_OK);
    lugre_client_destroy(&c);
}

static void test_refused(void **state)
{
    (void)state;
    uint64_t before = s_requests_served();
    char pub[41], sec[41], apub[41], asec[41];
    /* a key that is not in the allowlist: the daemon's ZAP handler says 400 */
    s_read_keys("eve", pub, sec);
    probe p = s_probe("unknown key", 1, s_f.server_pub, pub, sec, 10000); /* see s_admitted */
    assert_false(p.replied);
    assert_false(p.succeeded);
    assert_int_equal(p.auth_status, 400);
    /* a plaintext client: the mechanisms do not match, no handshake */
    p = s_probe("plaintext", 1, NULL, NULL, NULL, 1000);
    assert_false(p.replied);
    assert_false(p.succeeded); /* (its monitor usually reports a protocol error) */
    /* the right client key but the wrong server key: the daemon cannot open its hello */
    s_read_keys("alice", apub, asec);
    p = s_probe("wrong server key", 1, pub, apub, asec, 1000);
    assert_false(p.replied);
    assert_false(p.succeeded);
    /* the same through the client library: the refusals it is told of are said as such */
    lugre_client *e = s_client("eve", NULL, SHORT_MS, 0);
    assert_int_equal(lugre_client_hello(e, NULL), LUGRE_EAUTH);
    assert_non_null(strstr(lugre_client_last_error(e)->message, "refused this client's CURVE key"));
    lugre_client_destroy(&e);
    lugre_client *c = s_client(NULL, NULL, SHORT_MS, 1);
    assert_int_equal(lugre_client_hello(c, NULL), LUGRE_EAUTH); /* MECHANISM_MISMATCH */
    assert_non_null(strstr(lugre_client_last_error(c)->message, "CURVE keys"));
    lugre_client_destroy(&c);
    char wrong[512];
    s_path(wrong, sizeof wrong, "eve");
    c = s_client("alice", wrong, SHORT_MS, 0);
    int rc = lugre_client_hello(c, NULL); /* the daemon closes the handshake, or is silent */
    assert_true(rc == LUGRE_EAUTH || rc == LUGRE_ETIMEOUT);
    lugre_client_destroy(&c);
    /* none of it reached dispatch: only the two Stats of s_requests_served() */
    assert_int_equal(s_requests_served(), before + 1);
}

static void test_refusals_logged(void **state)
{
    (void)state;
    long from = s_log_size();
    char pub[41], sec[41];
    /* an unknown key first: the ZAP handler's WARN line only (checked at the end, when the
     * later refusals' lines show that the daemon has read its event too) */
    s_read_keys("eve", pub, sec);
    probe p = s_probe("unknown key", 0, s_f.server_pub, pub, sec, 10000);
    assert_int_equal(p.auth_status, 400);
    /* a plaintext client on the ROUTER: the mechanisms do not match */
    char plain[2048], wrong[2048], sub[2048];
    int ok =
        s_refused_until_logged(0, from, "CURVE handshake refused on the ROUTER tcp://127.0.0.1:",
                               "ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL "
                               "ZMQ_PROTOCOL_ERROR_ZMTP_MECHANISM_MISMATCH",
                               plain, sizeof plain);
    /* the right client key and the wrong server key: the HELLO does not open */
    ok = ok && s_refused_until_logged(1, from, "CURVE handshake refused on the ROUTER",
                                      "ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL "
                                      "ZMQ_PROTOCOL_ERROR_ZMTP_CRYPTOGRAPHIC",
                                      wrong, sizeof wrong);
    /* a plaintext subscriber on the PUB socket (which side of the handshake notices the
     * mismatch first varies: MECHANISM_MISMATCH, or NO_DETAIL when the client hung up first) */
    ok =
        ok && s_refused_until_logged(2, from, "CURVE handshake refused on the PUB tcp://127.0.0.1:",
                                     "ZMQ_EVENT_HANDSHAKE_FAILED_", sub, sizeof sub);
    char *log = s_read_log_from(from);
    if (!ok)
        print_error("refusal lines missing; the log since the test began:\n%s\n", log);
    assert_true(ok);
    print_message("%s\n%s\n%s\n", plain, wrong, sub);
    /* a running count: later lines count more */
    unsigned long long n1 = s_refused_count(plain), n2 = s_refused_count(wrong),
                       n3 = s_refused_count(sub);
    assert_true(n1 >= 1);
    assert_true(n2 > n1);
    assert_true(n3 > n2);
    /* the refused key: the ZAP handler's line, and no second WARN line for its handshake */
    assert_true(s_warn_line(log, "ZAP: refused key", pub, NULL, 0));
    assert_false(s_warn_line(log, "HANDSHAKE_FAILED_AUTH", NULL, NULL, 0));
    free(log);
    /* the daemon serves on */
    lugre_client *c = s_client("alice", NULL, 5000, 1);
    s_hello_ok(c);
    lugre_client_destroy(&c);
}

/* Many plaintext connections at once: at most 10 refusal lines a second (the daemon's limit;
 * 20 per log second allows for a line stamped just after its second), then a count. */
static void test_refusals_rate_limited(void **state)
{
    (void)state;
    enum { BATCH = 40, LIMIT = 10 };
    long from = s_log_size();
    void *ctx = zmq_ctx_new();
    char *log = NULL, summary[2048] = "";
    double end = now_s() + 60.0;
    while (now_s() < end) {
        void *socks[BATCH];
        int linger = 0;
        for (int i = 0; i < BATCH; i++) {
            socks[i] = zmq_socket(ctx, ZMQ_REQ);
            zmq_setsockopt(socks[i], ZMQ_LINGER, &linger, sizeof linger);
            assert_int_equal(zmq_connect(socks[i], s_f.d.rpc), 0);
        }
        sleep_ms(300);
        for (int i = 0; i < BATCH; i++)
            zmq_close(socks[i]);
        for (int i = 0; i < 20 && !summary[0]; i++) { /* the count comes after its second */
            free(log);
            log = s_read_log_from(from);
            if (!s_warn_line(log, "CURVE handshake refusals: ", " more not logged; ", summary,
                             sizeof summary))
                sleep_ms(100);
        }
        if (summary[0])
            break;
    }
    zmq_ctx_term(ctx);
    if (!summary[0])
        print_error("no summary line; the log since the test began:\n%s\n", log);
    assert_true(summary[0] != '\0');
    unsigned long long skipped = 0, total = 0;
    const char *p = strstr(summary, "CURVE handshake refusals: ");
    assert_int_equal(sscanf(p,
                            "CURVE handshake refusals: %llu more not logged; %llu refused so far",
                            &skipped, &total),
                     2);
    print_message("%s\n", summary);
    assert_true(skipped >= 1);
    assert_true(total >= skipped + LIMIT);
    /* the lines per second of the log's time stamps ("2024-01-01T12:00:00") */
    char second[32] = "";
    int in_second = 0, most = 0, lines = 0;
    for (const char *q = log; *q;) {
        const char *eol = strchr(q, '\n');
        size_t n = eol ? (size_t)(eol - q) : strlen(q);
        char buf[2048];
        size_t k = n < sizeof buf - 1 ? n : sizeof buf - 1;
        memcpy(buf, q, k);
        buf[k] = '\0';
        if (strstr(buf, " lugred warn  CURVE handshake refused on the ") && k > 19) {
            lines++;
            if (strncmp(buf, second, 19) != 0) {
                memcpy(second, buf, 19);
                second[19] = '\0';
                in_second = 0;
            }
            if (++in_second > most)
                most = in_second;
        }
        q += n + (eol != NULL);
    }
    print_message("%d refusal lines, at most %d in one second of the log\n", lines, most);
    assert_true(lines >= 1);
    assert_true(most <= 2 * LIMIT);
    free(log);
    /* the daemon serves on */
    lugre_client *c = s_client("alice", NULL, 5000, 1);
    s_hello_ok(c);
    lugre_client_destroy(&c);
}

static void test_monitor_reads_only(void **state)
{
    (void)state;
    lugre_client *a = s_client("alice", NULL, 5000, 1);
    lugre_client *m = s_client("mon", NULL, 5000, 1);
    uint32_t id = s_create(a, 0, 1, 0);
    /* the subscriber takes the monitor's keys from its rpc client */
    lugre_subscriber *sub = NULL;
    assert_int_equal(lugre_subscriber_new(&sub, s_f.d.pub, m, NULL, NULL), LUGRE_OK);
    assert_int_equal(lugre_subscriber_add(sub, id, 0), LUGRE_OK);
    /* and a SUB socket without keys, which must get nothing */
    void *ctx = zmq_ctx_new(), *plain = zmq_socket(ctx, ZMQ_SUB);
    int linger = 0;
    zmq_setsockopt(plain, ZMQ_LINGER, &linger, sizeof linger);
    zmq_setsockopt(plain, ZMQ_SUBSCRIBE, "", 0);
    assert_int_equal(zmq_connect(plain, s_f.d.pub), 0);

    lugre_step_result r;
    memset(&r, 0, sizeof r);
    assert_int_equal(lugre_client_step(m, id, 0, 1, NULL, &r), LUGRE_EPERM);
    assert_int_equal(lugre_client_last_error(m)->wire_code,
                     LUGRE__V1__ERROR_CODE__PERMISSION_DENIED);
    assert_non_null(strstr(lugre_client_last_error(m)->message, "monitor"));
    const char *set[] = {"sigma0=1e5"};
    assert_int_equal(lugre_client_configure(m, id, set, 1, NULL, NULL), LUGRE_EPERM);
    assert_int_equal(lugre_client_destroy_session(m, id), LUGRE_EPERM);
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    lugre_session_info info;
    assert_int_equal(lugre_client_create(m, &co, &info), LUGRE_EPERM);
    /* what it may do: subscribe over CURVE. The subscription reaches the PUB socket some time
     * after the connect (a slow joiner), so step one at a time until a batch comes on the
     * stream; what was published before is filled by ReadTrace. Then the rest of TOTAL. */
    enum { TOTAL = 50 };
    lugre_subscriber_stats ss;
    uint64_t total = 0;
    double end = now_s() + 30;
    do {
        assert_int_equal(lugre_client_step(a, id, total, 1, NULL, &r), LUGRE_OK);
        total++;
        lugre_subscriber_poll(sub, 100);
        assert_int_equal(lugre_subscriber_stats_get(sub, id, &ss), LUGRE_OK);
    } while (ss.batches == 0 && now_s() < end);
    assert_true(ss.batches >= 1); /* at least one came on the stream, not all by ReadTrace */
    print_message("the first batch came after %llu single steps\n", (unsigned long long)total);
    if (total < TOTAL) {
        assert_int_equal(lugre_client_step(a, id, total, (uint32_t)(TOTAL - total), NULL, &r),
                         LUGRE_OK);
        total = TOTAL;
    }
    lugre_session_detail d;
    assert_int_equal(lugre_client_get(m, id, &d), LUGRE_OK);
    assert_int_equal(d.info.step_index, total);
    lugre_session_info *list = NULL;
    size_t n = 0;
    assert_int_equal(lugre_client_list(m, &list, &n), LUGRE_OK);
    assert_true(n >= 1);
    free(list);
    lugre_stats st;
    assert_int_equal(lugre_client_stats(m, &st), LUGRE_OK);
    lugre_sample *samples = calloc(total, sizeof *samples);
    assert_non_null(samples);
    lugre_trace t = {.samples = samples, .cap = total};
    assert_int_equal(lugre_client_read_trace(m, id, 0, 0, &t), LUGRE_OK);
    assert_int_equal(t.n, total);
    free(samples);
    /* every sample once, by the stream or ReadTrace */
    end = now_s() + 30;
    do {
        lugre_subscriber_poll(sub, 100);
        assert_int_equal(lugre_subscriber_stats_get(sub, id, &ss), LUGRE_OK);
    } while (ss.delivered < total && now_s() < end);
    assert_int_equal(ss.delivered, total);
    char buf[256];
    assert_int_equal(zmq_recv(plain, buf, sizeof buf, ZMQ_DONTWAIT), -1);
    zmq_close(plain);
    zmq_ctx_term(ctx);
    lugre_subscriber_destroy(&sub);
    assert_int_equal(lugre_client_destroy_session(a, id), LUGRE_OK);
    lugre_client_destroy(&m);
    lugre_client_destroy(&a);
}

static void test_ownership(void **state)
{
    (void)state;
    lugre_client *a = s_client("alice", NULL, 5000, 1);
    lugre_client *b = s_client("bob", NULL, 5000, 1);
    uint32_t mine = s_create(a, 0, 0, 0), shared = s_create(a, 1, 0, 0);
    void *blob = NULL;
    size_t len = 0;
    assert_int_equal(lugre_client_snapshot(a, mine, &blob, &len, NULL), LUGRE_OK);
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    lugre_inputs in = {0};
    const char *set[] = {"sigma0=1e5"};
    lugre_session_info info;
    void *b_blob = NULL;
    size_t b_len = 0;
    int rcs[] = {
        lugre_client_step(b, mine, 0, 1, NULL, &r),
        lugre_client_configure(b, mine, set, 1, NULL, NULL),
        lugre_client_set_inputs(b, mine, &in, NULL),
        lugre_client_run(b, mine, 1.0, NULL, NULL),
        lugre_client_reset(b, mine, &info),
        lugre_client_snapshot(b, mine, &b_blob, &b_len, NULL),
        lugre_client_restore(b, blob, len, mine, NULL, &info),
        lugre_client_destroy_session(b, mine),
    };
    for (size_t i = 0; i < sizeof rcs / sizeof rcs[0]; i++) {
        if (rcs[i] != LUGRE_EPERM)
            print_error("request %zu on another's session: %d\n", i, rcs[i]);
        assert_int_equal(rcs[i], LUGRE_EPERM);
    }
    assert_null(b_blob);
    /* reading is allowed, and forking a snapshot one holds makes one's own session */
    lugre_session_detail d;
    assert_int_equal(lugre_client_get(b, mine, &d), LUGRE_OK);
    /* a shared session is anyone's to drive */
    assert_int_equal(lugre_client_step(b, shared, 0, 5, NULL, &r), LUGRE_OK);
    assert_int_equal(lugre_client_configure(b, shared, set, 1, NULL, NULL), LUGRE_OK);
    /* the owner still does everything on its own */
    assert_int_equal(lugre_client_step(a, mine, 0, 5, NULL, &r), LUGRE_OK);
    assert_int_equal(lugre_client_restore(a, blob, len, mine, NULL, &info), LUGRE_OK);
    free(blob);
    assert_int_equal(lugre_client_destroy_session(b, shared), LUGRE_OK);
    assert_int_equal(lugre_client_destroy_session(a, mine), LUGRE_OK);
    lugre_client_destroy(&b);
    lugre_client_destroy(&a);
}

static void test_quota_per_key(void **state)
{
    (void)state;
    /* two connections of one key share its quota; another key has its own */
    lugre_client *c1 = s_client("carol", NULL, 5000, 1);
    lugre_client *c2 = s_client("carol", NULL, 5000, 1);
    lugre_client *b = s_client("bob", NULL, 5000, 1);
    uint32_t ids[PER_CLIENT];
    for (int i = 0; i < PER_CLIENT; i++)
        ids[i] = s_create(i % 2 ? c2 : c1, 0, 0, 0);
    lugre_create_opts o;
    lugre_create_opts_init(&o);
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c1, &o, &info), LUGRE_ELIMIT);
    assert_int_equal(lugre_client_create(c2, &o, &info), LUGRE_ELIMIT);
    uint32_t bob = s_create(b, 0, 0, 0);
    assert_int_equal(lugre_client_destroy_session(b, bob), LUGRE_OK);
    assert_int_equal(lugre_client_destroy_session(c2, ids[0]), LUGRE_OK);
    ids[0] = s_create(c1, 0, 0, 0); /* freed quota is free again */
    for (int i = 0; i < PER_CLIENT; i++)
        assert_int_equal(lugre_client_destroy_session(c1, ids[i]), LUGRE_OK);
    lugre_client_destroy(&b);
    lugre_client_destroy(&c2);
    lugre_client_destroy(&c1);
}

/* Sends SIGHUP and waits until `name` is admitted (want 1) or refused (want 0). */
static void s_reload_until(const char *name, int want)
{
    assert_int_equal(kill(s_f.d.pid, SIGHUP), 0);
    double end = now_s() + RELOAD_S;
    int got;
    while ((got = s_admitted(name)) != want && now_s() < end)
        sleep_ms(50);
    assert_int_equal(got, want);
}

static void test_sighup_reload(void **state)
{
    (void)state;
    /* dave is not listed: refused; listed and reloaded: admitted. A broken file in the same
     * reload is skipped, the rest applies. */
    assert_false(s_admitted("dave"));
    s_copy("dave", "keys/controllers/dave.key");
    char broken[512];
    s_path(broken, sizeof broken, "keys/controllers/broken.key");
    FILE *f = fopen(broken, "w");
    assert_non_null(f);
    fputs("curve\n    public-key = \"tr", f); /* truncated */
    fclose(f);
    s_reload_until("dave", 1);
    lugre_client *dave = s_client("dave", NULL, 5000, 1);
    uint32_t id = s_create(dave, 0, 0, 0);
    assert_int_equal(lugre_client_destroy_session(dave, id), LUGRE_OK);
    lugre_client_destroy(&dave);
    /* bob removed: new connections refused; his open connection is refused at its next
     * request (UNAUTHENTICATED), the others go on */
    lugre_client *bob = s_client("bob", NULL, 5000, 0);
    s_hello_ok(bob);
    char bobkey[512];
    s_path(bobkey, sizeof bobkey, "keys/controllers/bob.key");
    assert_int_equal(unlink(bobkey), 0);
    s_reload_until("bob", 0);
    lugre_stats st;
    assert_int_equal(lugre_client_stats(bob, &st), LUGRE_EAUTH);
    assert_int_equal(lugre_client_last_error(bob)->wire_code,
                     LUGRE__V1__ERROR_CODE__UNAUTHENTICATED);
    lugre_client_destroy(&bob);
    assert_true(s_admitted("alice"));
    /* an allowlist that cannot be read is not applied: the previous one stays whole */
    char moved[512];
    s_path(moved, sizeof moved, "keys-moved");
    assert_int_equal(rename(s_f.keys, moved), 0);
    assert_int_equal(kill(s_f.d.pid, SIGHUP), 0);
    double end = now_s() + RELOAD_S;
    char *log = NULL;
    while (now_s() < end) { /* wait for the reload to have been tried */
        free(log);
        log = s_read_log();
        if (strstr(log, "allowlist not reloaded"))
            break;
        sleep_ms(50);
    }
    int alice = s_admitted("alice"), dave_in = s_admitted("dave"), bob_in = s_admitted("bob");
    assert_int_equal(rename(moved, s_f.keys), 0); /* before any assertion can end the test */
    assert_non_null(strstr(log, "allowlist not reloaded"));
    free(log);
    assert_true(alice);
    assert_true(dave_in);
    assert_false(bob_in);
}

static void test_idle_expiry_logged(void **state)
{
    (void)state;
    lugre_client *a = s_client("alice", NULL, 5000, 1);
    uint32_t id = s_create(a, 0, 0, 1);
    char want[96];
    snprintf(want, sizeof want, "session %u (no label) expired after 1 s idle", id);
    /* the daemon checks about once a second; wait for its line in the log (reading the log
     * is no use of the session, a Get would be) */
    char *log = NULL;
    double end = now_s() + 30;
    do {
        free(log);
        log = s_read_log();
        if (strstr(log, want))
            break;
        sleep_ms(100);
    } while (now_s() < end);
    assert_non_null(strstr(log, want));
    free(log);
    lugre_session_detail d;
    assert_int_equal(lugre_client_get(a, id, &d), LUGRE_ENOTFOUND);
    lugre_client_destroy(&a);
}

static void test_bind_policy(void **state)
{
    (void)state;
    char *refused[] = {(char *)s_lugred,    "--rpc", "tcp://0.0.0.0:*", "--pub",
                       "tcp://127.0.0.1:*", NULL};
    proc_result r;
    assert_int_equal(proc_run(refused, &r, 30), 0);
    assert_int_equal(r.status, 1);
    assert_non_null(strstr(r.err, "refusing to bind tcp://0.0.0.0:* without CURVE"));
    assert_non_null(strstr(r.err, "--insecure"));
    assert_string_equal(r.out, ""); /* never ready */
    proc_result_free(&r);
    char *insecure[] = {
        (char *)s_lugred, "--rpc",       "tcp://0.0.0.0:*", "--pub", "tcp://127.0.0.1:*",
        "--insecure",     "--log-level", "error",           NULL};
    proc_daemon d;
    assert_int_equal(proc_daemon_start(&d, insecure, 30), 0);
    assert_int_equal(proc_daemon_stop(&d), 0);
    /* with CURVE any address may be bound */
    char secret[512];
    s_path(secret, sizeof secret, "server_secret");
    char *curve[] = {(char *)s_lugred, "--rpc", "tcp://0.0.0.0:*", "--pub",  "tcp://0.0.0.0:*",
                     "--secret-key",   secret,  "--keys-dir",      s_f.keys, "--log-level",
                     "error",          NULL};
    assert_int_equal(proc_daemon_start(&d, curve, 30), 0);
    assert_int_equal(proc_daemon_stop(&d), 0);
    /* CURVE half configured, or the public certificate where the secret one belongs */
    char pub[512];
    s_path(pub, sizeof pub, "server");
    char *half[] = {(char *)s_lugred, "--rpc", "tcp://127.0.0.1:*", "--pub",  "tcp://127.0.0.1:*",
                    "--secret-key",   pub,     "--keys-dir",        s_f.keys, NULL};
    assert_int_equal(proc_run(half, &r, 30), 0);
    assert_int_equal(r.status, 1);
    assert_non_null(strstr(r.err, "no secret-key"));
    proc_result_free(&r);
    half[5] = "--keys-dir";
    half[6] = s_f.keys;
    half[7] = NULL;
    assert_int_equal(proc_run(half, &r, 30), 0);
    assert_int_equal(r.status, 1);
    assert_non_null(strstr(r.err, "needs --secret-key"));
    proc_result_free(&r);
}

static void test_keygen_files(void **state)
{
    (void)state;
    char path[512], spath[600];
    s_path(path, sizeof path, "alice");
    snprintf(spath, sizeof spath, "%s_secret", path);
    struct stat st;
    assert_int_equal(stat(spath, &st), 0);
    assert_int_equal(st.st_mode & 0777, 0600);
    assert_int_equal(stat(path, &st), 0);
    assert_int_equal(st.st_mode & 0600, 0600); /* the public one is for others to read */
    /* not overwritten by accident */
    char before[41], sec[41], after[41];
    s_read_keys("alice", before, sec);
    char *again[] = {(char *)s_lugre, "keygen", path, NULL};
    proc_result r;
    assert_int_equal(proc_run(again, &r, 30), 0);
    assert_int_equal(r.status, 1);
    assert_non_null(strstr(r.err, "exists"));
    proc_result_free(&r);
    s_read_keys("alice", after, sec);
    assert_string_equal(before, after);
    s_path(path, sizeof path, "frank");
    char *json[] = {(char *)s_lugre, "keygen", "--json", "--force", path, NULL};
    assert_int_equal(proc_run(json, &r, 30), 0);
    assert_int_equal(r.status, 0);
    assert_non_null(strstr(r.out, "\"public_key\":\""));
    proc_result_free(&r);
}

static void test_cli_with_keys(void **state)
{
    (void)state;
    char skey[512], akey[512], mkey[512];
    s_path(skey, sizeof skey, "server");
    s_path(akey, sizeof akey, "alice");
    s_path(mkey, sizeof mkey, "mon");
    proc_result r;
    char *flags[] = {(char *)s_lugre, "--server", s_f.d.rpc, "--server-key", skey, "--key", akey,
                     "stats",         NULL};
    assert_int_equal(proc_run(flags, &r, 30), 0);
    if (r.status != 0)
        print_error("%s\n", r.err);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    /* the server key as Z85 text, the pair from the environment */
    setenv("LUGRE_KEY", akey, 1);
    char *env[] = {(char *)s_lugre, "--server", s_f.d.rpc, "--server-key",
                   s_f.server_pub,  "list",     NULL};
    assert_int_equal(proc_run(env, &r, 30), 0);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    setenv("LUGRE_SERVER_KEY", skey, 1);
    char *both_env[] = {(char *)s_lugre, "--server", s_f.d.rpc, "list", NULL};
    assert_int_equal(proc_run(both_env, &r, 30), 0);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    unsetenv("LUGRE_SERVER_KEY");
    unsetenv("LUGRE_KEY");
    /* a monitor's key through the CLI */
    char *mon[] = {(char *)s_lugre, "--server", s_f.d.rpc, "--server-key", skey, "--key", mkey,
                   "create",        NULL};
    assert_int_equal(proc_run(mon, &r, 30), 0);
    assert_int_equal(r.status, 1);
    assert_non_null(strstr(r.err, "monitor key may only read"));
    proc_result_free(&r);
    /* without keys: told that the daemon wants CURVE keys (MECHANISM_MISMATCH) */
    char *plain[] = {(char *)s_lugre, "--server", s_f.d.rpc, "--timeout", "300",
                     "--retries",     "0",        "list",    NULL};
    assert_int_equal(proc_run(plain, &r, 30), 0);
    assert_int_equal(r.status, 1);
    assert_non_null(strstr(r.err, "CURVE keys"));
    assert_null(strstr(r.err, "is lugred running there"));
    proc_result_free(&r);
    /* one half of the pair is a usage error */
    char *half[] = {(char *)s_lugre, "--server", s_f.d.rpc, "--key", akey, "list", NULL};
    assert_int_equal(proc_run(half, &r, 30), 0);
    assert_int_equal(r.status, 2);
    assert_non_null(strstr(r.err, "needs both"));
    proc_result_free(&r);
}

static void test_log_lines(void **state)
{
    (void)state;
    char *log = s_read_log();
    static const char *const want[] = {
        "CURVE on, server key",   "ZAP: refused key",       "key not in the allowlist",
        "allowlist reloaded",     "allowlist: skipped",     "broken.key",
        "allowlist not reloaded", "expired after 1 s idle",
    };
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++) {
        if (!strstr(log, want[i]))
            print_error("not in the log: %s\n%s\n", want[i], log);
        assert_non_null(strstr(log, want[i]));
    }
    free(log);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: %s LUGRED LUGRE\n", argv[0]);
        return 2;
    }
    s_lugred = argv[1];
    s_lugre = argv[2];
    signal(SIGPIPE, SIG_IGN);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_controller_key_works),
        cmocka_unit_test(test_refused),
        cmocka_unit_test(test_refusals_logged),
        cmocka_unit_test(test_monitor_reads_only),
        cmocka_unit_test(test_ownership),
        cmocka_unit_test(test_quota_per_key),
        cmocka_unit_test(test_sighup_reload),
        cmocka_unit_test(test_idle_expiry_logged),
        cmocka_unit_test(test_bind_policy),
        cmocka_unit_test(test_keygen_files),
        cmocka_unit_test(test_cli_with_keys),
        cmocka_unit_test(test_refusals_rate_limited),
        cmocka_unit_test(test_log_lines),
    };
    return cmocka_run_group_tests_name("security", tests, setup, teardown);
}
