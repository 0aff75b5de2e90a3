/* loop_internal.h: what loop.c, loop_lockstep.c and loop_realtime.c share. */
#ifndef LUGRI_CTL_LOOP_INTERNAL_H
#define LUGRI_CTL_LOOP_INTERNAL_H

#include <stdio.h>

#include "loop.h"
#include "trace_sink.h"

typedef struct ctl_embed ctl_embed;

struct ctl_loop {
    ctl_loop_opts o;
    void *ctx;        /* ZeroMQ context, owned unless ctl_loop_opts.zmq_ctx gave it */
    lugre_client *c;  /* owned */
    ctl_embed *embed; /* the daemon in this process (--embed), owned; NULL: none */
    lugre_hello_info hello;
    char stream_ep[256];
    uint32_t sid;                /* 0 until created */
    lugre_session_detail detail; /* as created */
    trace_sink *csv;             /* --csv FILE (CSV, or MCAP for FILE.mcap); NULL: none */
    double t_create0, t_create1; /* monotonic clock around the Create round trip [s] */
    double *times;               /* per-cycle times or pacing lags [s], owned */
    size_t n_times, cap_times;
    int gone; /* lugred stopped answering: nothing is left to clean up there */
};

/* The embedded daemon of --embed (loop_embed.c): lugre_server_thread on inproc:// of ctx,
 * its PUB socket also on pub and its ROUTER socket also on rpc_extra when not NULL; *rpc
 * names its (inproc://) request endpoint. */
int ctl_embed_start(ctl_embed **out, void *ctx, const char *pub, const char *rpc_extra,
                    const char **rpc, char *err, size_t errlen);
/* rpc_extra and pub as bound (a port * resolved); "" when not given. */
const char *ctl_embed_rpc_extra(const ctl_embed *e);
const char *ctl_embed_pub_extra(const ctl_embed *e);
void ctl_embed_stop(ctl_embed **ep);

/* Appends to L->times; -1 when out of memory. */
int ctl_loop_time(ctl_loop *L, double t);
/* Median, p99 and max of L->times into the three outputs (NAN when empty); sorts them. */
void ctl_loop_time_stats(ctl_loop *L, double *median, double *p99, double *max);

/* 1 once SIGINT or SIGTERM arrived during ctl_loop_run. */
int ctl_loop_interrupted(void);
/* "what: the server's message (field F)" into err; returns rc. */
int ctl_loop_fail(ctl_loop *L, const char *what, int rc, char *err, size_t errlen);
/* The sample a loop writes to the trace, from a step result. */
void ctl_sample_from_step(const lugre_step_result *r, lugre_sample *s);
/* What the law sees of a sample. */
void ctl_meas_from_sample(const lugre_sample *s, ctl_meas *m);
/* The state a session was read back in (its Get), as a sample. */
void ctl_sample_from_detail(const lugre_session_detail *d, lugre_sample *s);

int ctl_loop_lockstep(ctl_loop *L, ctl_decide_fn decide, void *law, ctl_loop_result *res, char *err,
                      size_t errlen);
int ctl_loop_realtime(ctl_loop *L, ctl_decide_fn decide, void *law, ctl_loop_result *res, char *err,
                      size_t errlen);

#endif
