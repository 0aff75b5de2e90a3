/* cmd_bridge.c: `lugre bridge`: options and the security rule, then bridge_run()
 * (client/cli/bridge/). */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bridge.h"
#include "cli.h"

#ifndef LUGRE_WEB_ROOT
#define LUGRE_WEB_ROOT "/usr/local/share/lugre/web"
#endif

/* The page next to the program: <bin>/../share/lugre/web (the build tree and the installed
 * tree alike), else the compiled-in install location. */
static const char *s_default_web_root(char *buf, size_t len)
{
    char exe[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n > 0) {
        exe[n] = '\0';
        char *slash = strrchr(exe, '/');
        static const char rel[] = "/../share/lugre/web";
        size_t dir = slash ? (size_t)(slash - exe) : 0;
        if (slash && dir + sizeof rel + sizeof "/index.html" <= len) {
            memcpy(buf, exe, dir);
            memcpy(buf + dir, rel, sizeof rel);
            memcpy(buf + dir + sizeof rel - 1, "/index.html", sizeof "/index.html");
            int ok = access(buf, R_OK) == 0;
            buf[dir + sizeof rel - 1] = '\0';
            if (ok)
                return buf;
        }
    }
    return LUGRE_WEB_ROOT;
}

int cmd_bridge(lugri_cli *cli, int argc, char **argv)
{
    const char *listen = "127.0.0.1:8765", *zmq_view = NULL, *web_root = NULL;
    const char *tls_cert = NULL, *tls_key = NULL;
    double max_rate = 1000, list_every = 0.5;
    int insecure = 0;
    cli_opt opts[] = {
        {ROW_STR(
            "listen", &listen, "HOST:PORT",
            "where to serve the Foxglove WebSocket protocol and the page (default 127.0.0.1:8765; "
            "port 0: a free one, printed)")},
        {ROW_STR("zmq-view", &zmq_view, "EP",
                 "also publish for PlotJuggler's ZMQ subscriber: frames (topic, lugre.v1.Sample), "
                 "NULL security (tcp://127.0.0.1:PORT or ipc://PATH; port *: a free one, "
                 "printed)")},
        {ROW_DBL("max-rate", &max_rate, "HZ",
                 "samples per simulated second per session at most (default 1000; 0: all)"),
         ROW_RANGE(0, HUGE_VAL)},
        {ROW_DBL("list-every", &list_every, "S",
                 "seconds between looks for new and vanished sessions (default 0.5)"),
         ROW_RANGE(0.05, 3600)},
        {ROW_STR("web-root", &web_root, "DIR",
                 "the built page (default: share/lugre/web beside the program, else " LUGRE_WEB_ROOT
                 ")")},
        {ROW_STR("tls-cert", &tls_cert, "FILE",
                 "serve wss:// and https:// with this PEM certificate")},
        {ROW_STR("tls-key", &tls_key, "FILE", "the PEM private key of --tls-cert")},
        {ROW_FLAG("insecure", &insecure,
                  "allow a non-loopback --listen without TLS, and a non-loopback --zmq-view")},
        OPT_ROW_END};
    cli_spec spec = CLI_SPEC(
        "lugre bridge", "",
        "Serves lugred's sessions to viewers: the Foxglove WebSocket protocol (Foxglove, "
        "Lichtblick; subprotocols foxglove.websocket.v1 and foxglove.sdk.v1), one channel per "
        "session carrying lugre.v1.Sample as protobuf, with time messages in simulation time; a "
        "web page at / on the same port that plots them live; with --zmq-view a PUB for "
        "PlotJuggler. A client of lugred like lugre monitor (with CURVE: a monitor key). Binds "
        "loopback unless TLS is configured or --insecure is given. Ends on SIGINT/SIGTERM.",
        0, 0);
    char *pos[CLI_MAXPOS];
    int npos;
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    char host[256];
    int port;
    if (rc < 0 && !cli->server)
        rc = cli_usage(&spec, "needs --server: the embedded server has no sessions to serve");
    if (rc < 0 && bridge_parse_listen(listen, host, sizeof host, &port) != 0)
        rc = cli_usage(&spec, "--listen '%s': not HOST:PORT", listen);
    if (rc < 0 && !tls_cert != !tls_key)
        rc = cli_usage(&spec, "--tls-cert and --tls-key go together");
    if (rc < 0 && !bridge_host_is_loopback(host) && !tls_cert && !insecure)
        rc = cli_usage(&spec,
                       "--listen %s is not loopback: anyone who reaches it could read every "
                       "session; give --tls-cert/--tls-key, or --insecure",
                       listen);
    if (rc < 0 && zmq_view && !bridge_zmq_is_local(zmq_view) && !insecure)
        rc = cli_usage(&spec,
                       "--zmq-view %s is not loopback or ipc://: the view has no security "
                       "(PlotJuggler speaks no CURVE); give --insecure to publish it anyway",
                       zmq_view);
    if (rc >= 0)
        return rc;
    if ((rc = cli_connect(cli, "bridge")) != CLI_EXIT_OK)
        return rc;
    const char *ep = cli_stream_endpoint(cli);
    if (!ep) {
        fprintf(stderr, "lugre bridge: the server named no stream endpoint; give --stream EP\n");
        return CLI_EXIT_FAIL;
    }
    char root[PATH_MAX];
    bridge_opts o = {.listen = listen,
                     .zmq_view = zmq_view,
                     .web_root = web_root ? web_root : s_default_web_root(root, sizeof root),
                     .tls_cert = tls_cert,
                     .tls_key = tls_key,
                     .insecure = insecure,
                     .max_rate = max_rate,
                     .list_every = list_every,
                     .stream = ep,
                     .server = cli->server};
    return bridge_run(cli->client, cli->ctx, &o) == 0 ? CLI_EXIT_OK : CLI_EXIT_FAIL;
}
