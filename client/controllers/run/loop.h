/* loop.h: the closed loop between a control law and a session on lugred, in the two ways a
 * controller can run:
 *
 * - lockstep: the session advances only when asked; per cycle the law decides from the last
 *   state, one Step(count = 1, inputs) applies the inputs and returns the next state;
 * - real time: the daemon advances the session on its clock; the loop follows the session's
 *   stream (lugre_subscriber), lets the law decide on every sample and sends SetInputs. The
 *   inputs then lag: the reply names the step they take effect at, and the loop counts by how
 *   many steps that is later than the step right after the sample they were decided on.
 *
 * The law only ever sees ctl_meas (no z). The loop writes the trace it saw (--csv).
 */
#ifndef LUGRI_CTL_LOOP_H
#define LUGRI_CTL_LOOP_H

#include <stddef.h>
#include <stdint.h>

#include "control.h"
#include "lugre/client.h"
#include "opt_solver.h"

#define CTL_MAX_SET 32

typedef struct ctl_loop_opts {
    const char *prog;        /* program name, for the Hello and the label */
    const char *server;      /* request endpoint */
    const char *stream;      /* stream endpoint; NULL: as the server's Hello says */
    int timeout_ms, retries; /* per request */
    const char *server_key;  /* CURVE: the daemon's public key (file or Z85); NULL: env */
    const char *key;         /* CURVE: NAME of this client's key pair; NULL: LUGRE_KEY */
    const char *preset;
    const char *set[CTL_MAX_SET]; /* "name=value" on the preset, after the loop's vp=0 u=0 */
    size_t n_set;
    opt_solver solver; /* the solver rows (opt_solver.h): dt the program's default, the
                          other fields zero for the server's */
    lugre_mode mode;
    double rt_factor;  /* real time: simulated seconds per wall second */
    double duration;   /* stop at this session time at the latest [s] */
    const char *csv;   /* NULL: no trace */
    int units;         /* the trace's header with units: t[s],x[m],... */
    const char *label; /* NULL: the program name */
    int keep;          /* leave the session on the server at the end */
    int same_host;     /* real time: the daemon shares this host's CLOCK_MONOTONIC, so pace
                          against its SessionInfo.realtime_epoch_ms, not the Create round trip */
    void *zmq_ctx;     /* a context to share (inproc:// to a server embedded in this process);
                          NULL: the loop makes and owns one */
    int embed;         /* run the daemon in this process (lugre_server_thread on inproc:// of
                          the loop's context) instead of reaching one at server */
    const char *pub;   /* with embed: an endpoint its PUB socket binds too, for monitors in
                          other processes; NULL: none */
    const char *rpc;   /* with embed: an endpoint its ROUTER socket binds too, for monitors
                          that make requests (lugre monitor --server); NULL: none */
} ctl_loop_opts;

/* A law: decides the inputs for the next step from a sample; returns 1 when it is done. */
typedef int (*ctl_decide_fn)(void *law, const ctl_meas *m, lugre_inputs *out);

typedef struct ctl_loop_result {
    uint32_t session_id;
    uint64_t samples;      /* samples the law saw */
    double t_end;          /* session time of the last one */
    int law_done;          /* 1: the law finished before the duration ran out */
    int interrupted;       /* 1: SIGINT or SIGTERM ended the loop early */
    lugre_metrics metrics; /* the session's, at the end */
    double wall_s;         /* wall time of the loop */
    /* lockstep only: the controller's own time per cycle, decide + Step round trip + read */
    double cycle_median_s, cycle_p99_s, cycle_max_s;
    /* real time only: pacing, the lag of each sample's arrival behind the wall-clock time its
     * step was due at (the session's clock starts while Create is handled; its start is taken
     * as the midpoint of the Create round trip, so the figures are +- pace_uncertainty_s);
     * over the samples that came on the stream, not those read back with ReadTrace */
    double pace_median_s, pace_p99_s, pace_max_s, pace_uncertainty_s;
    uint64_t inputs_sent; /* SetInputs requests */
    uint64_t lag_hist[4]; /* inputs that lagged 0, 1, 2, >= 3 steps */
    uint64_t lag_max;
    double lag_mean;
    uint64_t gaps, filled, lost; /* the subscriber's */
    uint64_t deadline_misses;    /* real time: the daemon's count for the session, at the end */
} ctl_loop_result;

typedef struct ctl_loop ctl_loop;

/* Connects (Hello), creates the session and reads it back. */
int ctl_loop_open(ctl_loop **out, const ctl_loop_opts *o, char *err, size_t errlen);
/* The session as created: parameters (what the law may know), initial state, solver. */
const lugre_session_detail *ctl_loop_session(const ctl_loop *L);
/* Runs the loop until the law is done or the duration is over. SIGINT and SIGTERM end it
 * early (res->interrupted) with the session stopped and the figures so far. */
int ctl_loop_run(ctl_loop *L, ctl_decide_fn decide, void *law, ctl_loop_result *res, char *err,
                 size_t errlen);
/* The raw figures behind the last run's order statistics, in ascending order: the lockstep
 * cycle times or the real-time pacing lags [s]. Valid until the next run or destroy. */
const double *ctl_loop_times(const ctl_loop *L, size_t *n);
/* Destroys the session (unless keep) and the connection; NULL allowed. */
void ctl_loop_destroy(ctl_loop **Lp);

#endif
