/* loop.c: connection, session and trace of a controller's loop; the loops themselves are in
 * loop_lockstep.c and loop_realtime.c. */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <zmq.h>

#include "clock.h"
#include "loop_internal.h"
#include "stats.h"

/* The one static: what the signal handler may touch (an atomic flag). */
static volatile sig_atomic_t s_interrupted;

static void s_on_signal(int sig)
{
    (void)sig;
    s_interrupted = 1;
}

int ctl_loop_interrupted(void)
{
    return s_interrupted != 0;
}

/* The flag of a request field the server names (the programs' words, not the protocol's). */
static const char *s_flag_of(const char *field)
{
    static const struct {
        const char *field, *flag;
    } map[] = {{"preset", "--preset"},
               {"params", "--set"},
               {"label", "--label"},
               {"mode", "--mode"},
               {"realtime_factor", "--rt-factor"},
               {"inputs", "the inputs"},
               {"count", "--dt"}};
    for (size_t i = 0; i < sizeof map / sizeof map[0]; i++) {
        size_t n = strlen(map[i].field);
        if (strncmp(field, map[i].field, n) == 0 && (field[n] == '\0' || field[n] == '.'))
            return map[i].flag;
    }
    return NULL;
}

int ctl_loop_fail(ctl_loop *L, const char *what, int rc, char *err, size_t errlen)
{
    const lugre_client_error *e = L && L->c ? lugre_client_last_error(L->c) : NULL;
    if (L && L->c && rc == LUGRE_ETIMEOUT && lugre_client_down_ms(L->c) > 0)
        L->gone = 1;
    int from_server = e && e->code == rc && *e->message;
    const char *msg = from_server ? e->message : lugre_strerror(rc);
    char solver_flag[160]; /* the solver's fields: their options from the rows */
    const char *flag = NULL;
    if (from_server && *e->field)
        flag = opt_solver_flag(e->field, solver_flag, sizeof solver_flag) == 0
                   ? solver_flag
                   : s_flag_of(e->field);
    if (flag)
        snprintf(err, errlen, "%s: %s (%s)", what, msg, flag);
    else
        snprintf(err, errlen, "%s: %s", what, msg);
    return rc;
}

void ctl_sample_from_step(const lugre_step_result *r, lugre_sample *s)
{
    *s = (lugre_sample){.seq = r->step_index,
                        .t = r->t,
                        .x = r->state.x,
                        .v = r->state.v,
                        .z = r->state.z,
                        .l = r->state.l,
                        .F = r->outputs.F,
                        .vp = r->inputs.vp,
                        .u = r->inputs.u};
}

void ctl_sample_from_detail(const lugre_session_detail *d, lugre_sample *s)
{
    lugre_step_result r = {.step_index = d->info.step_index, .t = d->info.t, .state = d->state};
    r.outputs = d->outputs;
    r.inputs = d->inputs;
    ctl_sample_from_step(&r, s);
}

void ctl_meas_from_sample(const lugre_sample *s, ctl_meas *m)
{
    *m = (ctl_meas){.t = s->t, .x = s->x, .v = s->v, .l = s->l, .vp = s->vp, .u = s->u};
}

/* The stream endpoint: --stream, or the server's with a wildcard host ("*", 0.0.0.0, [::])
 * replaced by the host the requests go to. */
static void s_stream_endpoint(ctl_loop *L)
{
    if (L->o.stream) {
        snprintf(L->stream_ep, sizeof L->stream_ep, "%s", L->o.stream);
        return;
    }
    const char *ep = L->hello.stream_endpoint, *rpc = L->o.server;
    const char *host = strstr(ep, "://"), *rhost = strstr(rpc, "://");
    const char *port = host ? strrchr(host + 3, ':') : NULL;
    if (!host || !rhost || !port) {
        snprintf(L->stream_ep, sizeof L->stream_ep, "%s", ep);
        return;
    }
    host += 3;
    rhost += 3;
    size_t hlen = (size_t)(port - host);
    int wild = (hlen == 1 && host[0] == '*') || (hlen == 7 && !strncmp(host, "0.0.0.0", 7)) ||
               (hlen == 4 && !strncmp(host, "[::]", 4));
    if (!wild) {
        snprintf(L->stream_ep, sizeof L->stream_ep, "%s", ep);
        return;
    }
    const char *rport = strrchr(rhost, ':');
    size_t rlen = rport ? (size_t)(rport - rhost) : strlen(rhost);
    snprintf(L->stream_ep, sizeof L->stream_ep, "%.*s%.*s%s", (int)(host - ep), ep, (int)rlen,
             rhost, port);
}

static int s_create(ctl_loop *L, char *err, size_t errlen)
{
    const ctl_loop_opts *o = &L->o;
    /* the pulling end and the actuator start at rest whatever the preset says (paper-fig4
     * pulls at 2 m/s): the controller decides the inputs from the first sample on */
    const char *set[CTL_MAX_SET + 2] = {"vp=0", "u=0"};
    size_t n = 2;
    for (size_t i = 0; i < o->n_set; i++)
        set[n++] = o->set[i];
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.preset = o->preset;
    co.set = set;
    co.n_set = n;
    opt_solver_to(&o->solver, &co.solver);
    co.mode = o->mode;
    co.realtime_factor = o->mode == LUGRE_MODE_REALTIME ? o->rt_factor : 0;
    co.stream = 1;                                             /* a monitor can watch either mode */
    co.batch_samples = o->mode == LUGRE_MODE_REALTIME ? 1 : 0; /* every step as it happens */
    co.label = o->label ? o->label : o->prog;
    lugre_session_info info;
    L->t_create0 = lugri_mono_s();
    int rc = lugre_client_create(L->c, &co, &info);
    L->t_create1 = lugri_mono_s();
    if (rc != LUGRE_OK)
        return ctl_loop_fail(L, "create the session", rc, err, errlen);
    L->sid = info.id;
    rc = lugre_client_get(L->c, L->sid, &L->detail);
    if (rc != LUGRE_OK)
        return ctl_loop_fail(L, "read the session back", rc, err, errlen);
    return LUGRE_OK;
}

/* The daemon in this process (--embed): requests on inproc:// of L->ctx, L->o.server set to
 * them; the endpoints bound for --rpc and --pub said on stderr. */
static int s_embed(ctl_loop *L, const ctl_loop_opts *o, char *err, size_t errlen)
{
    int rc = ctl_embed_start(&L->embed, L->ctx, o->pub, o->rpc, &L->o.server, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    L->o.same_host = 1;
    /* as bound: a port given as * is known only now, and a monitor needs it */
    if (o->rpc)
        fprintf(stderr, "%s: --rpc: requests on %s\n", o->prog, ctl_embed_rpc_extra(L->embed));
    if (o->pub)
        fprintf(stderr, "%s: --pub: stream on %s\n", o->prog, ctl_embed_pub_extra(L->embed));
    return LUGRE_OK;
}

/* The client on L->o.server (with CURVE keys when given, or in the environment). */
static int s_client(ctl_loop *L, const ctl_loop_opts *o, char *err, size_t errlen)
{
    const char *server = L->o.server;
    lugre_client_opts co;
    lugre_client_opts_default(&co);
    co.timeout_ms = o->timeout_ms;
    co.retries = o->retries;
    /* the first Hello says within about 2 s that nothing answers; the calls after it wait
     * --timeout, as patiently as asked */
    co.first_timeout_ms = LUGRE_CLIENT_FAST_FIRST_TIMEOUT_MS;
    co.first_retries = LUGRE_CLIENT_FAST_FIRST_RETRIES;
    co.zmq_ctx = L->ctx;
    co.name = o->prog;
    lugre_client_keys keys; /* CURVE when given (or in the environment) */
    memset(&keys, 0, sizeof keys);
    /* the embedded server has no CURVE: keys in the environment are not for it */
    int rc =
        o->embed ? LUGRE_OK : lugre_client_keys_load(&keys, o->server_key, o->key, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    if (!o->embed)
        lugre_client_keys_apply(&keys, &co);
    rc = lugre_client_new(&L->c, server, &co);
    lugre_client_keys_clear(&keys); /* the client keeps its own copy */
    if (rc != LUGRE_OK)
        snprintf(err, errlen, "--server %s: %s", server,
                 rc == LUGRE_EINVAL ? "not a ZeroMQ endpoint (e.g. tcp://127.0.0.1:5555)"
                                    : lugre_strerror(rc));
    return rc;
}

/* The first Hello: the daemon's limits and stream endpoint, or that nothing answers. */
static int s_hello(ctl_loop *L, char *err, size_t errlen)
{
    const char *server = L->o.server;
    int rc = lugre_client_hello(L->c, &L->hello);
    if (rc == LUGRE_ETIMEOUT) {
        snprintf(err, errlen,
                 "no lugred answers at %s: is it running there? (--server, "
                 "LUGRE_SERVER)",
                 server);
    } else if (rc != LUGRE_OK) {
        char what[300];
        snprintf(what, sizeof what, "no lugred answers at %s", server);
        ctl_loop_fail(L, what, rc, err, errlen);
    }
    return rc;
}

int ctl_loop_open(ctl_loop **out, const ctl_loop_opts *o, char *err, size_t errlen)
{
    *out = NULL;
    ctl_loop *L = calloc(1, sizeof *L);
    if (!L)
        return LUGRE_ENOMEM;
    L->o = *o;
    L->ctx = o->zmq_ctx ? o->zmq_ctx : zmq_ctx_new();
    if (!L->ctx) {
        free(L);
        snprintf(err, errlen, "cannot create a ZeroMQ context");
        return LUGRE_EIO;
    }
    int rc = o->embed ? s_embed(L, o, err, errlen) : LUGRE_OK;
    if (rc == LUGRE_OK)
        rc = s_client(L, o, err, errlen);
    if (rc == LUGRE_OK)
        rc = s_hello(L, err, errlen);
    if (rc != LUGRE_OK) {
        ctl_loop_destroy(&L);
        return rc;
    }
    s_stream_endpoint(L);
    if ((rc = s_create(L, err, errlen)) != LUGRE_OK) {
        ctl_loop_destroy(&L);
        return rc;
    }
    trace_sink_opts so = {.flag = "--csv", .units = o->units};
    if (o->csv && !(L->csv = trace_sink_open(o->csv, &so, err, errlen))) {
        ctl_loop_destroy(&L);
        return LUGRE_EIO;
    }
    if (L->csv)
        trace_sink_session(L->csv, &L->detail); /* MCAP: the channel's metadata */
    *out = L;
    return LUGRE_OK;
}

int ctl_loop_time(ctl_loop *L, double t)
{
    if (L->n_times == L->cap_times) {
        size_t cap = L->cap_times ? 2 * L->cap_times : 4096;
        double *nt = realloc(L->times, cap * sizeof *nt);
        if (!nt)
            return -1;
        L->times = nt;
        L->cap_times = cap;
    }
    L->times[L->n_times++] = t;
    return 0;
}

void ctl_loop_time_stats(ctl_loop *L, double *median, double *p99, double *max)
{
    *median = ctl_quantile(L->times, L->n_times, 0.5);
    *p99 = ctl_quantile(L->times, L->n_times, 0.99);
    *max = L->n_times ? L->times[L->n_times - 1] : NAN;
}

const double *ctl_loop_times(const ctl_loop *L, size_t *n)
{
    *n = L->n_times;
    return L->times;
}

const lugre_session_detail *ctl_loop_session(const ctl_loop *L)
{
    return &L->detail;
}

int ctl_loop_run(ctl_loop *L, ctl_decide_fn decide, void *law, ctl_loop_result *res, char *err,
                 size_t errlen)
{
    memset(res, 0, sizeof *res);
    L->n_times = 0;
    res->session_id = L->sid;
    res->cycle_median_s = res->cycle_p99_s = res->cycle_max_s = NAN;
    res->pace_median_s = res->pace_p99_s = res->pace_max_s = res->pace_uncertainty_s = NAN;
    res->lag_mean = NAN;
    res->t_end = L->detail.info.t;
    /* no SA_RESTART: a blocking poll returns at once, the loop then stops cleanly and the
     * session is stopped and destroyed instead of left running on the server */
    struct sigaction sa, old_int, old_term;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = s_on_signal;
    sigemptyset(&sa.sa_mask);
    s_interrupted = 0;
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    double t0 = lugri_mono_s();
    int rc = L->o.mode == LUGRE_MODE_REALTIME ? ctl_loop_realtime(L, decide, law, res, err, errlen)
                                              : ctl_loop_lockstep(L, decide, law, res, err, errlen);
    res->wall_s = lugri_mono_s() - t0;
    sigaction(SIGINT, &old_int, NULL);
    sigaction(SIGTERM, &old_term, NULL);
    if (L->csv) { /* kept also after a failure: the trace of what the loop saw up to it */
        char cerr[300];
        if (trace_sink_close(&L->csv, 1, cerr, sizeof cerr) != 0 && rc == LUGRE_OK) {
            snprintf(err, errlen, "%s", cerr);
            rc = LUGRE_EIO;
        }
    }
    return rc;
}

void ctl_loop_destroy(ctl_loop **Lp)
{
    if (!Lp || !*Lp)
        return;
    ctl_loop *L = *Lp;
    char cerr[300];
    trace_sink_close(&L->csv, 1, cerr, sizeof cerr); /* never run: the header only */
    if (L->c && L->sid && !L->o.keep && !L->gone)
        (void)lugre_client_destroy_session(L->c, L->sid);
    lugre_client_destroy(&L->c);
    ctl_embed_stop(&L->embed); /* after its clients, before the context they share */
    free(L->times);
    if (L->ctx && L->ctx != L->o.zmq_ctx)
        zmq_ctx_term(L->ctx);
    free(L);
    *Lp = NULL;
}
