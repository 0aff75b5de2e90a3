/* cmd_bridge.c: `lugre bridge`: the options and the connection, then bridge_run() of the
 * bridge library (client/bridge/). */
#include <math.h>
#include <stdio.h>

#include "bridge.h"
#include "cli.h"

#define S_STR(x)  S_STR2(x)
#define S_STR2(x) #x

int cmd_bridge(lugri_cli *cli, int argc, char **argv)
{
    bridge_opts o;
    bridge_opts_init(&o);
    opt_row opts[] = {
        {ROW_STR("listen", &o.listen, "HOST:PORT",
                 "where to serve the Foxglove WebSocket protocol and the page "
                 "(default " BRIDGE_DEFAULT_LISTEN "; port 0: a free one, printed)")},
        {ROW_STR("zmq-view", &o.zmq_view, "EP",
                 "also publish for PlotJuggler's ZMQ subscriber: frames (topic, lugre.v1.Sample), "
                 "NULL security (tcp://127.0.0.1:PORT or ipc://PATH; port *: a free one, "
                 "printed)")},
        {ROW_DBL("max-rate", &o.max_rate, "HZ",
                 "samples per simulated second per session at most (default 1000; 0: all)"),
         ROW_RANGE(0, HUGE_VAL)},
        {ROW_UINT("backfill", &o.backfill, "N",
                  "a client that subscribes to a session first gets its last N samples from "
                  "lugred's ring, then the live ones (default " S_STR(
                      BRIDGE_DEFAULT_BACKFILL) "; 0: live only)"),
         ROW_RANGE(0, BRIDGE_MAX_BACKFILL)},
        {ROW_DBL("list-every", &o.list_every, "S",
                 "seconds between looks for new and vanished sessions (default 0.5)"),
         ROW_RANGE(0.05, 3600)},
        {ROW_STR("web-root", &o.web_root, "DIR",
                 "the built page (default: share/lugre/web beside the program, else " LUGRE_WEB_ROOT
                 ")")},
        {ROW_STR("tls-cert", &o.tls_cert, "FILE",
                 "serve wss:// and https:// with this PEM certificate")},
        {ROW_STR("tls-key", &o.tls_key, "FILE", "the PEM private key of --tls-cert")},
        {ROW_FLAG("insecure", &o.insecure,
                  "allow a non-loopback --listen without TLS, and a non-loopback --zmq-view")},
        OPT_ROW_END};
    opt_spec spec = CLI_SPEC(
        "lugre bridge", "",
        "Serves lugred's sessions to viewers: the Foxglove WebSocket protocol (Foxglove, "
        "Lichtblick; subprotocols foxglove.websocket.v1 and foxglove.sdk.v1), one channel per "
        "session carrying lugre.v1.Sample as protobuf, with time messages in simulation time; a "
        "web page at / on the same port that plots them live, from the recent trace on; with "
        "--zmq-view a PUB for PlotJuggler. A client of lugred like lugre monitor (with CURVE: a "
        "monitor key). Binds loopback unless TLS is configured or --insecure is given. Ends on "
        "SIGINT/SIGTERM.",
        0, 0);
    char *pos[CLI_MAXPOS], err[512];
    int npos, rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    if (rc < 0 && !cli->server)
        rc = opt_usage(&spec, "needs --server: the embedded server has no sessions to serve");
    if (rc < 0 && bridge_opts_check(&o, err, sizeof err) != 0)
        rc = opt_usage(&spec, "%s", err);
    if (rc >= 0 || (rc = cli_connect(cli, "bridge")) != CLI_EXIT_OK)
        return rc;
    if (!(o.stream = cli_stream_endpoint(cli))) {
        fprintf(stderr, "lugre bridge: the server named no stream endpoint; give --stream EP\n");
        return CLI_EXIT_FAIL;
    }
    o.server = cli->server;
    return bridge_run(cli->client, cli->ctx, &o) == 0 ? CLI_EXIT_OK : CLI_EXIT_FAIL;
}
