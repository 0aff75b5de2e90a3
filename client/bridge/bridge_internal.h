/* bridge_internal.h: inside the bridge library (its interface: bridge.h). Two threads: the
 * lugred side (REQ + SUB through the client library) turns trace samples into
 * lugre.v1.Sample messages and hands them over through the hub; the WebSocket side (one
 * libwebsockets service loop) serves the Foxglove WebSocket protocol and the page. A second
 * hub carries the WebSocket side's requests back: the ring of a session a client subscribed
 * to (the backfill).
 *
 *   bridge.c           threads up, signals, the summary
 *   bridge_opts.c      the options' defaults and checks, the default web root
 *   bridge_addr.c      --listen / --zmq-view parsing and the loopback rule
 *   bridge_hub.c       the handoff between the two threads (a locked ring of events)
 *   bridge_lugred.c    the lugred side: List to find sessions, Get, the subscriber, ReadTrace
 *   bridge_backfill.c  the ring of a session read for a new subscription (ReadTrace)
 *   bridge_decimate.c  per-channel decimation to --max-rate samples per simulated second
 *   bridge_fox.c       the Foxglove protocol: JSON ops and binary frames
 *   bridge_ws.c        libwebsockets: connections, client operations, write queues
 *   bridge_subs.c      a connection's subscriptions and where their backfills stand
 *   bridge_http.c      the page at / (files of the web root), or "page not built"
 *   bridge_zmq.c       the PlotJuggler-shaped PUB (--zmq-view)
 */
#ifndef LUGRI_BRIDGE_INTERNAL_H
#define LUGRI_BRIDGE_INTERNAL_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include "bridge.h"
#include "lugre/client.h"
#include "sample_msg.h"

#define BRIDGE_TOPIC_FMT "/lugre/session/%u"

/* ---- addresses (bridge_addr.c) --------------------------------------------------------- */

/* Splits "host:port" / "[v6]:port" into host (brackets removed) and port 0..65535; 0 ok. */
int bridge_parse_listen(const char *s, char *host, size_t hostlen, int *port);
/* 1 for 127.0.0.0/8, ::1 and localhost. */
int bridge_host_is_loopback(const char *host);
/* 1 for ipc:// and tcp:// on a loopback host. */
int bridge_zmq_is_local(const char *ep);

/* ---- the handoff (bridge_hub.c) -------------------------------------------------------- */

typedef enum hub_kind {
    HUB_ADVERTISE = 0, /* a channel appeared: data = topic, then "\nNAME=VALUE" lines (label,
                        * preset) that fox_advertise() puts in the channel's "lugre" object */
    HUB_UNADVERTISE,   /* a channel went */
    HUB_MESSAGE,       /* data = serialized lugre.v1.Sample, ns = log time */
    HUB_TIME,          /* ns = simulation time */
    HUB_STATUS,        /* data = text, level 0 info, 1 warning, 2 error */
    /* the backfill: the WebSocket side asks (to the lugred side's hub) for the ring of
     * session `channel` for its request `req`; the answer is the ring's samples as
     * HUB_BACKFILL (data, ns as HUB_MESSAGE) then HUB_BACKFILL_END (level 1: skipped, the
     * hub had no room), between the live samples before and after the point it was read up
     * to */
    HUB_BACKFILL_REQ,
    HUB_BACKFILL,
    HUB_BACKFILL_END
} hub_kind;

#define HUB_DATA_MAX 240

typedef struct hub_event {
    uint8_t kind, level;
    uint16_t len;
    uint32_t channel;
    uint32_t req; /* the backfill request (HUB_BACKFILL_*) */
    uint64_t ns;
    uint8_t data[HUB_DATA_MAX];
} hub_event;

typedef struct bridge_hub bridge_hub;

/* A ring of cap events; wake(arg) is called by hub_wake() (lws_cancel_service). */
bridge_hub *bridge_hub_new(size_t cap);
void bridge_hub_set_wake(bridge_hub *self, void (*wake)(void *), void *arg);
void bridge_hub_destroy(bridge_hub **self_p);
/* Copies e in; -1 when the ring is full (the event is dropped and counted). */
int bridge_hub_push(bridge_hub *self, const hub_event *e);
/* Tells the other side that events wait (or that it should look at its stop flag). */
void bridge_hub_wake(bridge_hub *self);
/* Moves up to max events out, oldest first; returns how many. */
size_t bridge_hub_drain(bridge_hub *self, hub_event *out, size_t max);
uint64_t bridge_hub_dropped(const bridge_hub *self);
/* Events that can be pushed now before the ring is full. */
size_t bridge_hub_room(bridge_hub *self);

/* ---- decimation (bridge_decimate.c) ---------------------------------------------------- */

typedef struct bridge_decimator {
    double min_dt; /* simulated seconds between kept samples, 0: keep all */
    double next_t; /* a sample at or after this is kept */
    int started;
} bridge_decimator;

void bridge_decimator_init(bridge_decimator *d, double max_rate);
/* 1: keep the sample at simulated time t. A time going backwards (Reset) starts afresh. */
int bridge_decimator_keep(bridge_decimator *d, double t);

/* ---- the Foxglove protocol (bridge_fox.c) ---------------------------------------------- */

enum { FOX_OP_MESSAGE_DATA = 0x01, FOX_OP_TIME = 0x02 };
#define FOX_MESSAGE_HEADER 13 /* opcode, u32 subscription id, u64 log time */
#define FOX_TIME_LEN       9

/* JSON texts, malloc'd (free()), NULL when out of memory. */
char *fox_server_info(const char *name, const char *lugred, const char *session_id);
/* One channel with the schema (base64 FileDescriptorSet, computed once). */
/* topic: the channel's topic, optionally followed by "\nNAME=VALUE" lines: those go into a
 * "lugre" object of the channel (Foxglove's clients ignore it; the page shows label, preset). */
char *fox_advertise(uint32_t channel, const char *topic);
char *fox_unadvertise(uint32_t channel);
char *fox_status(int level, const char *message);
/* Binary frames into out: message data (FOX_MESSAGE_HEADER + len bytes) and time. */
size_t fox_message_data(uint8_t *out, uint32_t sub_id, uint64_t log_ns, const void *p, size_t len);
size_t fox_time(uint8_t *out, uint64_t ns);

typedef struct fox_sub {
    uint32_t id, channel;
} fox_sub;

typedef enum fox_op_kind {
    FOX_SUBSCRIBE = 0,
    FOX_UNSUBSCRIBE,
    FOX_IGNORED, /* an op this server does not implement (advertise, setParameters...) */
    FOX_BAD      /* not JSON, no op, wrong types: err says what */
} fox_op_kind;

typedef struct fox_op {
    fox_op_kind kind;
    fox_sub subs[64]; /* subscribe: (id, channelId); unsubscribe: ids in .id */
    size_t n;
    char name[32]; /* the op */
    char err[128];
} fox_op;

/* Parses one text frame from a client. */
void fox_parse(const char *text, size_t len, fox_op *out);

/* ---- the PlotJuggler PUB (bridge_zmq.c) ------------------------------------------------ */

typedef struct bridge_zmq bridge_zmq;

bridge_zmq *bridge_zmq_new(void *ctx, const char *endpoint, char *err, size_t errlen);
/* Two frames: topic, payload (no timestamp frame). Never blocks: a full queue drops. */
void bridge_zmq_send(bridge_zmq *self, const char *topic, const void *p, size_t len);
uint64_t bridge_zmq_sent(const bridge_zmq *self);
/* The endpoint bound (a wildcard port resolved), for the start line. */
const char *bridge_zmq_endpoint(const bridge_zmq *self);
void bridge_zmq_destroy(bridge_zmq **self_p);

/* ---- the lugred side (bridge_lugred.c) ------------------------------------------------- */

typedef struct bridge_lugred_stats {
    uint64_t sessions_seen, samples_in, samples_out, decimated, lost, gaps, hub_dropped;
    uint64_t backfills, backfilled; /* requests answered, samples sent in them */
} bridge_lugred_stats;

typedef struct bridge_lugred bridge_lugred;

/* c (borrowed) is used only by the thread bridge_lugred_run runs in. */
/* requests (the backfill) come in through reqs; answers and samples go out through hub. */
bridge_lugred *bridge_lugred_new(lugre_client *c, void *zmq_ctx, const bridge_opts *o,
                                 bridge_hub *hub, bridge_hub *reqs, bridge_zmq *view, char *err,
                                 size_t errlen);
/* Follows sessions until *stop; returns a lugre_err. */
int bridge_lugred_run(bridge_lugred *self, volatile sig_atomic_t *stop);
void bridge_lugred_stats_get(const bridge_lugred *self, bridge_lugred_stats *out);
void bridge_lugred_destroy(bridge_lugred **self_p);

/* ---- the backfill (bridge_backfill.c) ------------------------------------------------- */

/* Reads the ring of session ctx->session_id over [from, to) (from the oldest sample it still
 * holds when that is later), keeps what a fresh decimator at max_rate keeps, and pushes each
 * sample to hub as HUB_BACKFILL of request req (not the end). Returns the samples pushed;
 * *dropped counts those the full hub refused. The lugred thread's client only. */
size_t bridge_backfill_read(lugre_client *c, bridge_hub *hub, const sample_ctx *ctx, uint64_t from,
                            uint64_t to, double max_rate, uint32_t req, uint64_t *dropped);

/* ---- a connection's subscriptions (bridge_subs.c) -------------------------------------- */

#define BRIDGE_MAX_SUBS    256 /* per connection */
#define BRIDGE_MAX_PENDING 8   /* backfills under way per connection */

typedef struct bridge_sub {
    uint32_t id, channel;
    uint32_t req; /* the backfill it waits for (its live samples are held back), 0: none */
    int seam;     /* after a backfill: live samples before seam_t are dropped at the join */
    double since, seam_t;
} bridge_sub;

typedef struct bridge_subs {
    bridge_sub v[BRIDGE_MAX_SUBS];
    size_t n;
} bridge_subs;

bridge_sub *bridge_subs_find(bridge_subs *s, uint32_t id);
/* NULL when id is in use or BRIDGE_MAX_SUBS are. */
bridge_sub *bridge_subs_add(bridge_subs *s, uint32_t id, uint32_t channel);
void bridge_subs_remove(bridge_subs *s, uint32_t id);
void bridge_subs_drop_channel(bridge_subs *s, uint32_t channel);
/* Subscriptions waiting for their backfill. */
size_t bridge_subs_pending(const bridge_subs *s);
/* The subscription waiting for backfill req (nonzero), or NULL. */
bridge_sub *bridge_subs_by_req(bridge_subs *s, uint32_t req);
/* A backfill sample at log time ns went to b; min_dt: 1 / --max-rate (0: all). */
void bridge_sub_backfilled(bridge_sub *b, uint64_t ns, double min_dt);
/* 1: the live sample at ns goes to b (not while it waits for its backfill, nor at the join
 * closer than min_dt to the backfill's last sample). */
int bridge_sub_live(bridge_sub *b, uint64_t ns, double min_dt);

/* ---- the WebSocket + HTTP server (bridge_ws.c, bridge_http.c) -------------------------- */

typedef struct bridge_ws bridge_ws;

typedef struct bridge_ws_stats {
    uint64_t connections, messages_sent, frames_dropped; /* dropped: a client too slow */
} bridge_ws_stats;

/* Events come in through hub; backfill requests go out through reqs. */
bridge_ws *bridge_ws_new(const bridge_opts *o, bridge_hub *hub, bridge_hub *reqs, char *err,
                         size_t errlen);
/* The port bound (for a --listen with port 0). */
int bridge_ws_port(const bridge_ws *self);
/* Serves until *stop. */
void bridge_ws_run(bridge_ws *self, volatile sig_atomic_t *stop);
/* Wakes the service loop (any thread). */
void bridge_ws_wake(void *self);
void bridge_ws_stats_get(const bridge_ws *self, bridge_ws_stats *out);
void bridge_ws_destroy(bridge_ws **self_p);

struct lws;
/* The HTTP side: serves GET path from the web root, or the "page not built" message. Returns
 * what the lws HTTP callback returns. */
int bridge_http_serve(struct lws *wsi, const char *web_root, const char *path);

#endif
