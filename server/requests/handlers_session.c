/* handlers_session.c: Hello, Create, Destroy, List, Get, Stats, and the helpers that build
 * sessions and describe them. */
#include <malloc.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "checkpoint.h"
#include "fd_limit.h"
#include "handlers.h"

#define MAX_LABEL      256u
#define MAX_DECIMATION 1000000u
#define MAX_RT_FACTOR  1e6

Lugre__V1__SessionInfo *lugri_h_session_info(lugri_arena *a, const lugri_session *s)
{
    Lugre__V1__SessionInfo *m = LUGRI_ARENA_NEW(a, Lugre__V1__SessionInfo);
    if (!m)
        return NULL;
    lugre__v1__session_info__init(m);
    m->id = lugri_session_id(s);
    m->label = lugri_arena_strdup(a, lugri_session_label(s));
    m->preset = lugri_arena_strdup(a, lugri_session_preset(s));
    m->owner = lugri_arena_strdup(a, lugri_session_owner(s)); /* "" without CURVE */
    if (!m->label || !m->preset || !m->owner)
        return NULL;
    m->created_ms = lugri_session_created_ms(s);
    m->last_used_ms = lugri_session_last_used_ms(s);
    m->idle_timeout_s = lugri_session_idle_timeout_s(s);
    m->mode = lugri_session_mode_of(s) == LUGRI_SESSION_REALTIME ? LUGRE__V1__MODE__REALTIME
                                                                 : LUGRE__V1__MODE__LOCKSTEP;
    m->realtime_factor = lugri_session_rt_factor(s);
    m->step_index = lugre_sim_step_index(lugri_session_sim(s));
    m->t = lugre_sim_time(lugri_session_sim(s));
    m->config_version = lugre_sim_config_version(lugri_session_sim(s));
    m->running = lugri_session_sched_get(s)->run != LUGRI_RUN_NONE;
    m->shared = lugri_session_shared(s) != 0;
    m->dt = lugre_sim_opts(lugri_session_sim(s))->dt;
    m->state_unsaved = lugri_session_marks_get(s)->disk_err != 0;
    if (lugri_session_sched_get(s)->run == LUGRI_RUN_REALTIME) {
        m->realtime_epoch_ms = lugri_session_sched_get(s)->rt_wall0_ms;
        m->realtime_epoch_step = lugri_session_sched_get(s)->rt_step0;
    }
    return m;
}

int lugri_h_session_reply(lugri_call *call, const lugri_session *s, int body_case)
{
    Lugre__V1__SessionReply *r = LUGRI_ARENA_NEW(call->arena, Lugre__V1__SessionReply);
    if (!r)
        return lugri_reply_nomem(call->rb);
    lugre__v1__session_reply__init(r);
    r->info = lugri_h_session_info(call->arena, s);
    if (!r->info)
        return lugri_reply_nomem(call->rb);
    call->rb->reply.body_case = (Lugre__V1__Reply__BodyCase)body_case;
    call->rb->reply.create = r; /* every SessionReply case shares the union slot */
    return LUGRE_OK;
}

/* ---- Hello ------------------------------------------------------------------------------ */

int lugri_h_hello(lugri_service *svc, lugri_call *call)
{
    const Lugre__V1__Hello *h = call->req->hello;
    if (h->major != LUGRI_WIRE_MAJOR)
        return lugri_reply_fail(call->rb, LUGRE_ESTATE, "major",
                                "this server speaks lugre.v%u (major %u); the client speaks "
                                "major %u",
                                LUGRI_WIRE_MAJOR, LUGRI_WIRE_MAJOR, h->major);
    LOG_DEBUG(svc->log, "hello from '%.80s' (%s), lugre.v%u.%u", h->client ? h->client : "",
              call->client, h->major, h->minor);
    Lugre__V1__HelloReply *r = LUGRI_ARENA_NEW(call->arena, Lugre__V1__HelloReply);
    Lugre__V1__Limits *l = LUGRI_ARENA_NEW(call->arena, Lugre__V1__Limits);
    if (!r || !l)
        return lugri_reply_nomem(call->rb);
    lugre__v1__hello_reply__init(r);
    const lugre_server_config *c = &svc->cfg;
    const lugre_limits lim = {
        .max_message_bytes = c->max_message_bytes,
        .max_sessions = c->max_sessions,
        .max_sessions_per_client = c->max_sessions_per_client,
        .max_steps_per_request = c->max_steps_per_request,
        .max_samples_per_batch = c->max_samples_per_batch,
        .default_ring_capacity = c->default_ring_capacity,
        .max_ring_capacity = c->max_ring_capacity,
    };
    lugri_wire_limits_to_msg(&lim, l);
    l->memory_limit_bytes = c->memory_limit; /* as resolved at start */
    l->memory_limit_per_client_bytes = c->memory_limit_per_client;
    r->major = LUGRI_WIRE_MAJOR;
    r->minor = LUGRI_WIRE_MINOR;
    r->server = (char *)"lugred " LUGRI_SERVER_VERSION;
    r->limits = l;
    /* an inproc:// stream is out of reach of a client in another process: it gets the
     * second PUB endpoint when there is one (a controller's --embed --rpc EP --pub EP2) */
    int unreachable = call->networked && strncmp(svc->pub_endpoint, "inproc://", 9) == 0;
    r->stream_endpoint =
        unreachable && svc->pub_extra_endpoint[0] ? svc->pub_extra_endpoint : svc->pub_endpoint;
    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_HELLO;
    call->rb->reply.hello = r;
    return LUGRE_OK;
}

/* ---- Create ----------------------------------------------------------------------------- */

int lugri_h_new_session(lugri_service *svc, lugri_call *call, const lugre_model *model,
                        const lugre_solver_opts *opts, const lugri_session_opts *so,
                        const lugre_sim_saved *sv, lugri_session **out)
{
    char err[256];
    *out = NULL;
    int rc = lugri_registry_check_quota(svc->reg, call->client, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc, NULL, "%s", err);
    if (opts->max_internal_steps > (long)svc->cfg.max_internal_steps)
        return lugri_reply_fail(call->rb, LUGRE_ELIMIT,
                                sv ? "snapshot" : "solver.max_internal_steps",
                                "max_internal_steps %ld exceeds this daemon's limit %u "
                                "(lugred --max-internal-steps)",
                                opts->max_internal_steps, svc->cfg.max_internal_steps);
    /* the budget before any allocation or id: a refused session takes nothing */
    uint64_t cost = lugri_session_cost(so);
    lugri_budget_acct *acct = NULL;
    char what[96];
    if (so->ring_capacity)
        snprintf(what, sizeof what, "the session (a ring of %u samples)", so->ring_capacity);
    else
        snprintf(what, sizeof what, "the session");
    rc = lugri_budget_reserve(svc->budget, call->client, cost, what, &acct, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc,
                                sv                  ? "snapshot"
                                : so->ring_capacity ? "ring_capacity"
                                                    : NULL,
                                "%s", err);
    uint32_t id = lugri_registry_take_id(svc->reg);
    if (id == 0)
        lugri_budget_release(svc->budget, &acct, cost);
    if (id == 0 && lugri_registry_peek_id(svc->reg) != 0) /* the id block was not reserved */
        return lugri_reply_fail(call->rb, LUGRE_ELIMIT, NULL,
                                "no session ids: the state dir refused to reserve more (disk "
                                "full?); sessions already there are served, try again later");
    if (id == 0)
        return lugri_reply_fail(call->rb, LUGRE_ELIMIT, NULL, "session ids are exhausted");
    lugre_sim *sim = NULL;
    rc = lugri_session_make_sim(&sim, model, opts, sv, err, sizeof err);
    if (rc != LUGRE_OK) /* a failed restore's err says "snapshot: " already */
        lugri_budget_release(svc->budget, &acct, cost);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc,
                                sv                    ? "snapshot"
                                : rc == LUGRE_ESOLVER ? "solver"
                                                      : "params",
                                "%s", err);
    if (sv && !lugre_sim_exact(sim))
        LOG_WARN(svc->log,
                 "a snapshot restored not bit for bit: %s; the new session continues from its "
                 "state (docs/state.md)",
                 lugre_inexact_text(lugre_sim_inexact(sim)));
    lugri_session *s = NULL;
    rc = lugri_session_new(&s, id, &sim, so, lugri_wall_ms(), err, sizeof err);
    if (rc != LUGRE_OK)
        lugri_budget_release(svc->budget, &acct, cost);
    if (rc == LUGRE_OK) {
        lugri_session_hold(s, svc->budget, &acct, cost); /* given back when s is destroyed */
        lugri_session_set_owner(s, call->owner ? call->owner : "");
        rc = lugri_registry_add(svc->reg, s, call->client, err, sizeof err);
    }
    if (rc != LUGRE_OK) {
        lugri_session_destroy(&s);
        lugre_sim_destroy(&sim);
        return lugri_reply_fail(call->rb, rc, NULL, "%s", err);
    }
    svc->stats.sessions_created++;
    if (so->mode == LUGRI_SESSION_REALTIME)
        lugri_service_set_running(svc, s, LUGRI_RUN_REALTIME, UINT64_MAX);
    LOG_DEBUG(svc->log, "session %u created (%s%s%s, %s, dt %g, ring %u) for %s", id,
              so->preset ? so->preset : "", so->label && so->label[0] ? ", label " : "",
              so->label ? so->label : "",
              so->mode == LUGRI_SESSION_REALTIME ? "real time" : "lockstep", opts->dt,
              so->ring_capacity, call->client);
    call->made = 1;
    *out = s;
    return LUGRE_OK;
}

/* Resolves the stream, ring, mode and label settings of a Create against the limits. */
static int s_session_opts(lugri_service *svc, lugri_call *call, const Lugre__V1__Create *c,
                          lugri_session_opts *so)
{
    const lugre_server_config *cfg = &svc->cfg;
    memset(so, 0, sizeof *so);
    if ((int)c->mode != LUGRE__V1__MODE__LOCKSTEP && (int)c->mode != LUGRE__V1__MODE__REALTIME)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "mode", "mode %d is unknown", (int)c->mode);
    so->mode =
        c->mode == LUGRE__V1__MODE__REALTIME ? LUGRI_SESSION_REALTIME : LUGRI_SESSION_LOCKSTEP;
    double f = c->realtime_factor;
    if (!isfinite(f) || f < 0 || f > MAX_RT_FACTOR)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "realtime_factor",
                                "realtime_factor = %g must be in [0, %g] (0: 1.0)", f,
                                MAX_RT_FACTOR);
    so->rt_factor = f > 0 ? f : 1.0;
    if (c->label && strlen(c->label) > MAX_LABEL)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "label", "label longer than %u bytes",
                                MAX_LABEL);
    so->label = c->label;
    so->shared = c->shared;
    so->idle_timeout_s = c->idle_timeout_s ? c->idle_timeout_s : cfg->default_idle_timeout_s;
    const Lugre__V1__StreamSettings *st = c->stream;
    so->stream_enabled = st && st->enabled;
    so->decimation = st && st->decimation ? st->decimation : 1;
    if (so->decimation > MAX_DECIMATION)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "stream.decimation",
                                "decimation %u exceeds %u", so->decimation, MAX_DECIMATION);
    so->batch = st && st->batch_samples ? st->batch_samples : cfg->default_batch_samples;
    if (so->batch > cfg->max_samples_per_batch)
        return lugri_reply_fail(call->rb, LUGRE_ELIMIT, "stream.batch_samples",
                                "batch_samples %u exceeds max_samples_per_batch %u", so->batch,
                                cfg->max_samples_per_batch);
    uint32_t ring = c->ring_capacity;
    if (ring > cfg->max_ring_capacity)
        return lugri_reply_fail(call->rb, LUGRE_ELIMIT, "ring_capacity",
                                "ring_capacity %u exceeds max_ring_capacity %u", ring,
                                cfg->max_ring_capacity);
    if (ring == 0 && so->stream_enabled)
        ring = cfg->default_ring_capacity;
    if (so->stream_enabled && ring < so->batch) /* a batch must fit in the ring */
        ring = so->batch;
    so->ring_capacity = ring;
    return LUGRE_OK;
}

int lugri_h_create(lugri_service *svc, lugri_call *call)
{
    const Lugre__V1__Create *c = call->req->create;
    char err[256], field[96];
    lugre_model m;
    const char *preset = c->preset && c->preset[0] ? c->preset : "paper-fig4";
    int rc = lugre_model_preset(&m, preset, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc, "preset", "%s", err);
    rc = lugri_wire_params_from_msg_checked(c->params, c->n_params, LUGRI_WIRE_PATCH_ALL, &m, field,
                                            sizeof field, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc, field, "%s", err);
    lugre_solver_opts opts;
    rc = lugri_wire_solver_from_msg_checked(c->solver, &opts, field, sizeof field, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc, field, "%s", err);
    lugri_session_opts so;
    if ((rc = s_session_opts(svc, call, c, &so)) != LUGRE_OK)
        return rc;
    so.preset = preset;
    lugri_session *s;
    if ((rc = lugri_h_new_session(svc, call, &m, &opts, &so, NULL, &s)) != LUGRE_OK)
        return rc;
    call->session = s;
    return lugri_h_session_reply(call, s, LUGRE__V1__REPLY__BODY_CREATE);
}

/* ---- Destroy, List ---------------------------------------------------------------------- */

int lugri_h_destroy(lugri_service *svc, lugri_call *call)
{
    lugri_session *s = call->session;
    int rc =
        lugri_h_session_reply(call, s, LUGRE__V1__REPLY__BODY_DESTROY); /* copies the strings */
    if (rc != LUGRE_OK)
        return rc;
    LOG_DEBUG(svc->log, "session %u destroyed at step %llu", lugri_session_id(s),
              (unsigned long long)lugre_sim_step_index(lugri_session_sim(s)));
    lugri_service_drop_session(svc, s);
    call->session = NULL;
    return LUGRE_OK;
}

static int s_by_id(const void *a, const void *b)
{
    const Lugre__V1__SessionInfo *x = *(Lugre__V1__SessionInfo *const *)a;
    const Lugre__V1__SessionInfo *y = *(Lugre__V1__SessionInfo *const *)b;
    return (x->id > y->id) - (x->id < y->id);
}

int lugri_h_list(lugri_service *svc, lugri_call *call)
{
    uint32_t n = lugri_registry_count(svc->reg);
    Lugre__V1__ListReply *r = LUGRI_ARENA_NEW(call->arena, Lugre__V1__ListReply);
    Lugre__V1__SessionInfo **v = lugri_arena_calloc(call->arena, n ? n : 1, sizeof *v);
    if (!r || !v)
        return lugri_reply_nomem(call->rb);
    lugre__v1__list_reply__init(r);
    size_t cursor = 0, k = 0;
    lugri_session *s;
    while (k < n && (s = lugri_registry_next(svc->reg, &cursor)))
        if (!(v[k++] = lugri_h_session_info(call->arena, s)))
            return lugri_reply_nomem(call->rb);
    qsort(v, k, sizeof *v, s_by_id);
    r->n_sessions = k;
    r->sessions = v;
    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_LIST;
    call->rb->reply.list = r;
    return LUGRE_OK;
}

/* ---- Get -------------------------------------------------------------------------------- */

static void s_counters(const lugri_session *s, lugre_counters *c)
{
    lugre_work w;
    lugre_sim_work(lugri_session_sim(s), &w);
    *c = (lugre_counters){
        .steps = lugri_session_steps(s),
        .requests = lugri_session_requests(s),
        .errors = lugri_session_errors(s),
        .solver_steps = w.steps,
        .rhs_evals = w.rhs_evals,
        .jac_evals = w.jac_evals,
        .samples_published = lugri_session_stream(s) ? lugri_session_stream(s)->published : 0,
        .next_seq = lugri_session_next_seq(s),
        .deadline_misses = lugri_session_deadline_misses(s),
    };
}

/* The Get reply's sub-messages, in one arena allocation. */
typedef struct s_get_msg {
    Lugre__V1__GetReply reply;
    Lugre__V1__Inputs inputs;
    Lugre__V1__State state;
    Lugre__V1__Outputs outputs;
    Lugre__V1__Metrics metrics;
    Lugre__V1__Counters counters;
    Lugre__V1__SolverSettings solver;
} s_get_msg;

int lugri_h_get(lugri_service *svc, lugri_call *call)
{
    (void)svc;
    const lugri_session *s = call->session;
    const lugre_sim *sim = lugri_session_sim(s);
    lugri_arena *a = call->arena;
    size_t np = lugri_wire_params_count();
    s_get_msg *g = LUGRI_ARENA_NEW(a, s_get_msg);
    Lugre__V1__Param *p = lugri_arena_calloc(a, np, sizeof *p);
    Lugre__V1__Param **pv = lugri_arena_calloc(a, np, sizeof *pv);
    if (!g || !p || !pv)
        return lugri_reply_nomem(call->rb);
    Lugre__V1__GetReply *r = &g->reply;
    lugre__v1__get_reply__init(r);
    r->info = lugri_h_session_info(a, s);
    lugre_state st;
    lugre_outputs y;
    lugre_metrics m;
    lugre_counters k;
    lugre_sim_state(sim, &st);
    lugre_sim_outputs(sim, &y);
    lugre_sim_metrics(sim, &m);
    s_counters(s, &k);
    lugri_wire_params_to_msg(lugre_sim_model(sim), p, pv);
    lugri_wire_inputs_to_msg(lugre_sim_inputs(sim), &g->inputs);
    lugri_wire_state_to_msg(&st, &g->state);
    lugri_wire_outputs_to_msg(&y, &g->outputs);
    lugri_wire_metrics_to_msg(&m, &g->metrics);
    lugri_wire_counters_to_msg(&k, &g->counters);
    lugri_wire_solver_to_msg(lugre_sim_opts(sim), &g->solver);
    r->n_params = np;
    r->params = pv;
    r->inputs = &g->inputs;
    r->state = &g->state;
    r->outputs = &g->outputs;
    r->metrics = &g->metrics;
    r->counters = &g->counters;
    r->solver = &g->solver;
    if (!r->info)
        return lugri_reply_nomem(call->rb);
    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_GET;
    call->rb->reply.get = r;
    return LUGRE_OK;
}

/* ---- Stats ------------------------------------------------------------------------------ */

int lugri_h_stats(lugri_service *svc, lugri_call *call)
{
    Lugre__V1__StatsReply *r = LUGRI_ARENA_NEW(call->arena, Lugre__V1__StatsReply);
    if (!r)
        return lugri_reply_nomem(call->rb);
    lugre_stats st; /* what lugre_client_stats shows; the daemon's internals after it */
    memset(&st, 0, sizeof st);
    uint64_t published = svc->stats.samples_published_gone, ring = 0;
    size_t cursor = 0;
    lugri_session *s;
    while ((s = lugri_registry_next(svc->reg, &cursor))) {
        published += lugri_session_stream(s) ? lugri_session_stream(s)->published : 0;
        ring += lugri_session_ring_bytes(s);
    }
    st.sessions = lugri_registry_count(svc->reg);
    st.requests = svc->stats.requests;
    st.steps = svc->stats.steps;
    st.errors = svc->stats.errors;
    st.uptime_s = (lugri_mono_ms() - svc->start_mono_ms) / 1e3;
    st.samples_published = published;
    st.sessions_created = svc->stats.sessions_created;
    st.sessions_expired = svc->stats.sessions_expired;
    st.bytes_in = svc->stats.bytes_in;
    st.bytes_out = svc->stats.bytes_out;
    st.deadline_misses = svc->stats.deadline_misses;
    const lugri_conn_counts *cc = &svc->stats.conn;
    st.connections_accepted = cc->accepted;
    st.fd_limit_reached = cc->fd_limit_reached;
    st.handshake_failures = cc->handshake_failures;
    st.connections_closed = cc->disconnected;
    st.connections_open =
        cc->accepted > cc->disconnected ? (uint32_t)(cc->accepted - cc->disconnected) : 0;
    st.fd_limit = lugri_fd_limit_soft();
    st.fds_open = lugri_fd_count();
    lugri_retry_stats rs;
    lugri_retry_cache_stats(svc->retry, &rs);
    st.retries_replayed = rs.replays + svc->stats.step_replays; /* both kinds of retry */
    st.state_write_errors = lugri_checkpoint_write_errors(svc->ckpt);
    lugri_budget_stats bs;
    lugri_budget_stats_get(svc->budget, &bs);
    st.memory_limit_bytes = bs.limit;
    st.memory_used_bytes = bs.used;
    st.memory_largest_client_bytes = bs.largest_client;
    st.memory_limit_per_client_bytes = bs.per_client;
    st.memory_daemon_bytes = bs.daemon;
    st.memory_stream_bytes = lugri_stream_admit_bytes(&svc->subscribers);
    st.state_unsaved_sessions = lugri_checkpoint_unsaved(svc->ckpt, &svc->scope);
#if defined(__GLIBC__) && (__GLIBC__ > 2 || __GLIBC_MINOR__ >= 33)
    /* growth of in_use is a leak or a cache; of held alone, the allocator's fragmentation */
    struct mallinfo2 mi = mallinfo2();
    st.heap_in_use_bytes = mi.uordblks + mi.hblkhd;
    st.heap_held_bytes = mi.arena + mi.hblkhd;
#endif
    lugri_wire_stats_to_msg(&st, r);
    r->ring_bytes = ring;
    r->sessions_running = lugri_registry_active_count(svc->reg);
    r->retry_cache_clients = rs.clients;
    r->retry_cache_bytes = rs.memory;
    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_STATS;
    call->rb->reply.stats = r;
    return LUGRE_OK;
}
