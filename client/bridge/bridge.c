/* bridge.c: bridge_run(): the hubs, the ZMQ view, the WebSocket server and the lugred thread
 * up; serve until SIGINT/SIGTERM (or lugred stops answering); the summary on stderr. */
#include <limits.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "bridge_internal.h"

#define S_HUB_CAP 65536 /* events between the threads: about a minute of one 1 kHz session */
#define S_REQ_CAP 1024  /* backfill requests waiting for the lugred thread */

static volatile sig_atomic_t s_stop;

static void s_on_signal(int sig)
{
    (void)sig;
    s_stop = 1;
}

typedef struct s_thread {
    bridge_lugred *side;
    int rc;
} s_thread;

static void *s_lugred_main(void *arg)
{
    s_thread *t = arg;
    t->rc = bridge_lugred_run(t->side, &s_stop);
    return NULL;
}

static void s_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = s_on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

/* The start line on stdout: where the viewers connect (tests and scripts read it). */
static void s_start_line(const bridge_opts *o, bridge_ws *ws, bridge_zmq *view)
{
    char host[256];
    int port;
    bridge_parse_listen(o->listen, host, sizeof host, &port);
    const char *h = strchr(host, ':') ? "[" : "";
    const char *t = *h ? "]" : "";
    printf("lugre bridge: Foxglove WebSocket at %s://%s%s%s:%d, the page at %s://%s%s%s:%d/",
           o->tls_cert ? "wss" : "ws", h, host, t, bridge_ws_port(ws),
           o->tls_cert ? "https" : "http", h, host, t, bridge_ws_port(ws));
    if (view)
        printf(", PlotJuggler ZMQ view at %s", bridge_zmq_endpoint(view));
    printf("\n");
    fflush(stdout);
}

static void s_summary(bridge_lugred *side, bridge_ws *ws, bridge_zmq *view)
{
    bridge_lugred_stats ls;
    bridge_ws_stats wst;
    bridge_lugred_stats_get(side, &ls);
    bridge_ws_stats_get(ws, &wst);
    fprintf(stderr,
            "lugre bridge: %llu sessions seen; %llu samples in, %llu out, %llu decimated (on "
            "purpose), %llu lost (no longer in the ring); %llu backfills (%llu samples from the "
            "ring); %llu client connections, %llu messages sent, %llu dropped for slow clients",
            (unsigned long long)ls.sessions_seen, (unsigned long long)ls.samples_in,
            (unsigned long long)ls.samples_out, (unsigned long long)ls.decimated,
            (unsigned long long)ls.lost, (unsigned long long)ls.backfills,
            (unsigned long long)ls.backfilled, (unsigned long long)wst.connections,
            (unsigned long long)wst.messages_sent,
            (unsigned long long)(wst.frames_dropped + ls.hub_dropped));
    if (view)
        fprintf(stderr, "; %llu ZMQ view messages", (unsigned long long)bridge_zmq_sent(view));
    fprintf(stderr, "\n");
}

int bridge_run(lugre_client *c, void *zmq_ctx, const bridge_opts *opts)
{
    char err[512] = "", root[PATH_MAX];
    bridge_opts o = *opts;
    if (!o.web_root)
        o.web_root = bridge_default_web_root(root, sizeof root);
    bridge_hub *hub = bridge_hub_new(S_HUB_CAP), *reqs = bridge_hub_new(S_REQ_CAP);
    bridge_zmq *view = NULL;
    bridge_ws *ws = NULL;
    bridge_lugred *side = NULL;
    int rc = 1;
    if (!hub || !reqs) {
        snprintf(err, sizeof err, "out of memory");
        goto done;
    }
    if (o.zmq_view && !(view = bridge_zmq_new(zmq_ctx, o.zmq_view, err, sizeof err)))
        goto done;
    if (!(ws = bridge_ws_new(&o, hub, reqs, err, sizeof err)))
        goto done;
    if (!(side = bridge_lugred_new(c, zmq_ctx, &o, hub, reqs, view, err, sizeof err)))
        goto done;
    bridge_hub_set_wake(hub, bridge_ws_wake, ws);
    s_signals();
    s_start_line(&o, ws, view);
    s_thread th = {side, 0};
    pthread_t tid;
    if (pthread_create(&tid, NULL, s_lugred_main, &th) != 0) {
        snprintf(err, sizeof err, "cannot start a thread");
        goto done;
    }
    bridge_ws_run(ws, &s_stop);
    s_stop = 1;
    pthread_join(tid, NULL);
    s_summary(side, ws, view);
    rc = th.rc == LUGRE_OK ? 0 : 1;
done:
    if (*err)
        fprintf(stderr, "lugre bridge: %s\n", err);
    bridge_lugred_destroy(&side);
    bridge_ws_destroy(&ws);
    bridge_zmq_destroy(&view);
    bridge_hub_destroy(&hub);
    bridge_hub_destroy(&reqs);
    return rc;
}
