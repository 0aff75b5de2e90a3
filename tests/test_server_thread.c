/* test_server_thread.c: lugre_server_thread (lugre/server.h), the server in a thread of this
 * process: started on inproc:// endpoints of a context, a client on the same context says
 * Hello, creates a session and steps it, then the thread stops cleanly; a start that cannot
 * bind says why and leaves no thread and no server behind; a second PUB endpoint
 * (pub_extra_endpoint) carries the stream too; a second request endpoint (rpc_extra_endpoint)
 * on loopback TCP serves a client of its own while the inproc:// one still works, and Hello
 * names each the stream it can reach. */
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>
#include <zmq.h>

#include "lugre/client.h"
#include "lugre/server.h"
#include "support/proc.h"

static void s_config(lugre_server_config *cfg, const char *rpc, const char *pub)
{
    lugre_server_config_default(cfg);
    snprintf(cfg->rpc_endpoint, sizeof cfg->rpc_endpoint, "%s", rpc);
    snprintf(cfg->pub_endpoint, sizeof cfg->pub_endpoint, "%s", pub);
    cfg->log_level = LUGRE_LOG_ERROR;
}

/* A client of ep, on ctx (NULL: a context of its own), with a generous timeout: only so that
 * nothing hangs. */
static lugre_client *s_client(void *ctx, const char *ep)
{
    lugre_client_opts co;
    lugre_client_opts_default(&co);
    co.zmq_ctx = ctx;
    co.timeout_ms = 10000;
    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, ep, &co), LUGRE_OK);
    return c;
}

/* Hello (stream_endpoint want_stream), Create and ten Steps of 1 ms on c; returns the session
 * id. */
static uint32_t s_create_step(lugre_client *c, const char *want_stream)
{
    lugre_hello_info hi;
    assert_int_equal(lugre_client_hello(c, &hi), LUGRE_OK);
    assert_int_equal(hi.major, 1);
    assert_string_equal(hi.stream_endpoint, want_stream);
    lugre_create_opts o;
    lugre_create_opts_init(&o);
    o.preset = "canudas1995";
    o.solver.dt = 1e-3;
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c, &o, &info), LUGRE_OK);
    assert_true(info.id > 0);
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    assert_int_equal(lugre_client_step(c, info.id, 0, 10, NULL, &r), LUGRE_OK);
    assert_int_equal(r.step_index, 10);
    assert_true(r.t > 9e-3 && r.t < 11e-3);
    return info.id;
}

static void test_serves_inproc(void **state)
{
    (void)state;
    void *ctx = zmq_ctx_new();
    assert_non_null(ctx);
    lugre_server_config cfg;
    s_config(&cfg, "inproc://st-rpc", "inproc://st-pub");
    sigset_t before, after;
    pthread_sigmask(SIG_SETMASK, NULL, &before);
    char err[512] = "";
    lugre_server_thread *t = NULL;
    assert_int_equal(lugre_server_thread_start(&t, &cfg, ctx, err, sizeof err), LUGRE_OK);
    assert_non_null(t);
    /* the caller's own signal mask is what it was */
    pthread_sigmask(SIG_SETMASK, NULL, &after);
    assert_int_equal(sigismember(&before, SIGINT), sigismember(&after, SIGINT));
    assert_int_equal(sigismember(&before, SIGTERM), sigismember(&after, SIGTERM));
    assert_string_equal(lugre_server_thread_rpc_endpoint(t), "inproc://st-rpc");
    assert_string_equal(lugre_server_thread_pub_endpoint(t), "inproc://st-pub");

    lugre_client *c = s_client(ctx, lugre_server_thread_rpc_endpoint(t));
    assert_true(s_create_step(c, "inproc://st-pub") > 0);
    lugre_client_destroy(&c);

    assert_int_equal(lugre_server_thread_stop(&t), LUGRE_OK);
    assert_null(t);
    assert_int_equal(lugre_server_thread_stop(&t), LUGRE_OK); /* NULL: nothing to do */
    assert_int_equal(lugre_server_thread_stop(NULL), LUGRE_OK);
    assert_int_equal(zmq_ctx_term(ctx), 0); /* nothing of the server left open in it */
}

static void test_bind_failure(void **state)
{
    (void)state;
    void *ctx = zmq_ctx_new();
    assert_non_null(ctx);
    lugre_server_config cfg;
    char err[512] = "";
    lugre_server_thread *t = (lugre_server_thread *)&err; /* overwritten with NULL */
    /* not an endpoint */
    s_config(&cfg, "nowhere://x", "inproc://bf-pub");
    assert_int_not_equal(lugre_server_thread_start(&t, &cfg, ctx, err, sizeof err), LUGRE_OK);
    assert_null(t);
    assert_non_null(strstr(err, "nowhere://x"));

    /* an endpoint already bound: the second server's start fails, the first keeps serving */
    lugre_server_thread *first = NULL;
    s_config(&cfg, "inproc://bf-rpc", "inproc://bf-pub");
    assert_int_equal(lugre_server_thread_start(&first, &cfg, ctx, err, sizeof err), LUGRE_OK);
    err[0] = '\0';
    s_config(&cfg, "inproc://bf-rpc2", "inproc://bf-pub");
    assert_int_not_equal(lugre_server_thread_start(&t, &cfg, ctx, err, sizeof err), LUGRE_OK);
    assert_null(t);
    assert_non_null(strstr(err, "inproc://bf-pub"));
    lugre_client *c = s_client(ctx, "inproc://bf-rpc");
    lugre_hello_info hi;
    assert_int_equal(lugre_client_hello(c, &hi), LUGRE_OK);
    lugre_client_destroy(&c);
    assert_int_equal(lugre_server_thread_stop(&first), LUGRE_OK);

    /* a bad configuration is refused before any thread */
    s_config(&cfg, "inproc://bf-rpc", "inproc://bf-pub");
    cfg.max_message_bytes = 0;
    err[0] = '\0';
    assert_int_not_equal(lugre_server_thread_start(&t, &cfg, ctx, err, sizeof err), LUGRE_OK);
    assert_null(t);
    assert_true(err[0] != '\0');
    assert_int_equal(zmq_ctx_term(ctx), 0);
}

/* pub_extra_endpoint: the PUB socket also bound there; a session's stream arrives on it. A
 * non-loopback one is refused without CURVE, as the other endpoints are. */
static void test_pub_extra(void **state)
{
    (void)state;
    void *ctx = zmq_ctx_new();
    lugre_server_config cfg;
    s_config(&cfg, "inproc://px-rpc", "inproc://px-pub");
    snprintf(cfg.pub_extra_endpoint, sizeof cfg.pub_extra_endpoint, "tcp://0.0.0.0:1");
    char err[512] = "";
    lugre_server_thread *t = NULL;
    assert_int_not_equal(lugre_server_thread_start(&t, &cfg, ctx, err, sizeof err), LUGRE_OK);
    assert_null(t);
    assert_non_null(strstr(err, "tcp://0.0.0.0:1"));

    snprintf(cfg.pub_extra_endpoint, sizeof cfg.pub_extra_endpoint, "inproc://px-pub2");
    assert_int_equal(lugre_server_thread_start(&t, &cfg, ctx, err, sizeof err), LUGRE_OK);
    assert_string_equal(lugre_server_thread_pub_endpoint(t), "inproc://px-pub");
    void *sub = zmq_socket(ctx, ZMQ_SUB);
    assert_int_equal(zmq_connect(sub, "inproc://px-pub2"), 0);
    assert_int_equal(zmq_setsockopt(sub, ZMQ_SUBSCRIBE, "", 0), 0);
    lugre_client *c = s_client(ctx, "inproc://px-rpc");
    lugre_create_opts o;
    lugre_create_opts_init(&o);
    o.preset = "canudas1995";
    o.stream = 1;
    o.batch_samples = 1;
    lugre_session_info info;
    assert_int_equal(lugre_client_create(c, &o, &info), LUGRE_OK);
    /* step until a batch comes: the subscription reaches the PUB socket asynchronously */
    int timeout = 100, got = 0;
    assert_int_equal(zmq_setsockopt(sub, ZMQ_RCVTIMEO, &timeout, sizeof timeout), 0);
    for (int i = 0; i < 200 && !got; i++) { /* 20 s at most: only so that nothing hangs */
        lugre_step_result r;
        memset(&r, 0, sizeof r);
        assert_int_equal(lugre_client_step(c, info.id, (uint64_t)i, 1, NULL, &r), LUGRE_OK);
        char topic[64];
        int n = zmq_recv(sub, topic, sizeof topic - 1, 0);
        if (n > 0) {
            topic[n < (int)sizeof topic - 1 ? n : (int)sizeof topic - 1] = '\0';
            char want[32];
            snprintf(want, sizeof want, "s/%u/", (unsigned)info.id);
            assert_non_null(strstr(topic, want));
            got = 1;
        }
    }
    assert_true(got);
    lugre_client_destroy(&c);
    int linger = 0;
    zmq_setsockopt(sub, ZMQ_LINGER, &linger, sizeof linger);
    zmq_close(sub);
    assert_int_equal(lugre_server_thread_stop(&t), LUGRE_OK);
    assert_int_equal(zmq_ctx_term(ctx), 0);
}

/* rpc_extra_endpoint: the ROUTER socket also bound on loopback TCP; a client there says
 * Hello, creates and steps while one on inproc:// does the same. Hello tells the TCP client
 * the second PUB endpoint (it cannot reach inproc://) and the inproc:// one its own. A
 * non-loopback or unbindable extra endpoint is refused at start, saying which. */
static void test_rpc_extra(void **state)
{
    (void)state;
    void *ctx = zmq_ctx_new();
    lugre_server_config cfg;
    char err[512] = "";
    lugre_server_thread *t = NULL;
    s_config(&cfg, "inproc://rx-rpc", "inproc://rx-pub");
    snprintf(cfg.rpc_extra_endpoint, sizeof cfg.rpc_extra_endpoint, "tcp://0.0.0.0:1");
    assert_int_not_equal(lugre_server_thread_start(&t, &cfg, ctx, err, sizeof err), LUGRE_OK);
    assert_null(t);
    assert_non_null(strstr(err, "tcp://0.0.0.0:1"));
    assert_non_null(strstr(err, "CURVE"));
    err[0] = '\0';
    snprintf(cfg.rpc_extra_endpoint, sizeof cfg.rpc_extra_endpoint, "nowhere://x");
    assert_int_not_equal(lugre_server_thread_start(&t, &cfg, ctx, err, sizeof err), LUGRE_OK);
    assert_null(t);
    assert_non_null(strstr(err, "nowhere://x"));

    /* ports *: bound to free ones, and the server says which */
    snprintf(cfg.rpc_extra_endpoint, sizeof cfg.rpc_extra_endpoint, "tcp://127.0.0.1:*");
    snprintf(cfg.pub_extra_endpoint, sizeof cfg.pub_extra_endpoint, "tcp://127.0.0.1:*");
    assert_int_equal(lugre_server_thread_start(&t, &cfg, ctx, err, sizeof err), LUGRE_OK);
    assert_string_equal(lugre_server_thread_rpc_endpoint(t), "inproc://rx-rpc");
    char rpc[64], pub[64];
    snprintf(rpc, sizeof rpc, "%s", lugre_server_thread_rpc_extra_endpoint(t));
    snprintf(pub, sizeof pub, "%s", lugre_server_thread_pub_extra_endpoint(t));
    assert_memory_equal(rpc, "tcp://127.0.0.1:", 16);
    assert_memory_equal(pub, "tcp://127.0.0.1:", 16);
    assert_null(strchr(rpc, '*'));
    assert_null(strchr(pub, '*'));
    assert_string_not_equal(rpc, pub);
    lugre_client *net = s_client(NULL, rpc), *in = s_client(ctx, "inproc://rx-rpc");
    uint32_t a = s_create_step(net, pub);
    uint32_t b = s_create_step(in, "inproc://rx-pub");
    assert_int_not_equal(a, b);
    /* each sees the other's session: one server behind both endpoints */
    lugre_session_detail d;
    assert_int_equal(lugre_client_get(net, b, &d), LUGRE_OK);
    assert_int_equal(d.counters.steps, 10);
    assert_int_equal(lugre_client_get(in, a, &d), LUGRE_OK);
    assert_int_equal(d.counters.steps, 10);
    lugre_client_destroy(&net);
    lugre_client_destroy(&in);
    assert_int_equal(lugre_server_thread_stop(&t), LUGRE_OK);

    /* without pub_extra_endpoint a TCP client is told pub_endpoint, the only one there is
     * (a new port: libzmq closes the old listener asynchronously); no extra stream: "" */
    cfg.pub_extra_endpoint[0] = '\0';
    /* new inproc names too: libzmq unbinds the old ones asynchronously as well, and binding
     * one again at once failed now and then on a busy machine (EADDRINUSE) */
    snprintf(cfg.rpc_endpoint, sizeof cfg.rpc_endpoint, "inproc://rx-rpc2");
    snprintf(cfg.pub_endpoint, sizeof cfg.pub_endpoint, "inproc://rx-pub2");
    assert_int_equal(lugre_server_thread_start(&t, &cfg, ctx, err, sizeof err), LUGRE_OK);
    assert_string_equal(lugre_server_thread_pub_extra_endpoint(t), "");
    snprintf(rpc, sizeof rpc, "%s", lugre_server_thread_rpc_extra_endpoint(t));
    net = s_client(NULL, rpc);
    lugre_hello_info hi;
    assert_int_equal(lugre_client_hello(net, &hi), LUGRE_OK);
    assert_string_equal(hi.stream_endpoint, "inproc://rx-pub2");
    lugre_client_destroy(&net);
    assert_int_equal(lugre_server_thread_stop(&t), LUGRE_OK);
    assert_int_equal(zmq_ctx_term(ctx), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_serves_inproc),
        cmocka_unit_test(test_bind_failure),
        cmocka_unit_test(test_pub_extra),
        cmocka_unit_test(test_rpc_extra),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
