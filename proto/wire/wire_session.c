/* wire_session.c: sessions, the daemon's limits, a session's counters and the daemon's stats
 * (lugre/client.h) to and from their lugre.v1 messages (wire.h). */
#include <stdio.h>
#include <string.h>

#include "wire.h"

static void s_copy(char *dst, size_t len, const char *src)
{
    snprintf(dst, len, "%s", src ? src : "");
}

void lugri_wire_session_info_to_msg(const lugre_session_info *s, Lugre__V1__SessionInfo *m)
{
    lugre__v1__session_info__init(m);
    m->id = s->id;
    m->label = (char *)s->label;
    m->owner = (char *)s->owner;
    m->preset = (char *)s->preset;
    m->created_ms = s->created_ms;
    m->last_used_ms = s->last_used_ms;
    m->idle_timeout_s = s->idle_timeout_s;
    m->mode =
        s->mode == LUGRE_MODE_REALTIME ? LUGRE__V1__MODE__REALTIME : LUGRE__V1__MODE__LOCKSTEP;
    m->realtime_factor = s->realtime_factor;
    m->step_index = s->step_index;
    m->t = s->t;
    m->dt = s->dt;
    m->config_version = s->config_version;
    m->running = s->running != 0;
    m->shared = s->shared != 0;
    m->realtime_epoch_ms = s->realtime_epoch_ms;
    m->realtime_epoch_step = s->realtime_epoch_step;
    m->state_unsaved = s->state_unsaved != 0;
}

void lugri_wire_session_info_from_msg(const Lugre__V1__SessionInfo *m, lugre_session_info *s)
{
    memset(s, 0, sizeof *s);
    if (!m)
        return;
    s->id = m->id;
    s_copy(s->label, sizeof s->label, m->label);
    s_copy(s->owner, sizeof s->owner, m->owner);
    s_copy(s->preset, sizeof s->preset, m->preset);
    s->created_ms = m->created_ms;
    s->last_used_ms = m->last_used_ms;
    s->idle_timeout_s = m->idle_timeout_s;
    s->mode = m->mode == LUGRE__V1__MODE__REALTIME ? LUGRE_MODE_REALTIME : LUGRE_MODE_LOCKSTEP;
    s->realtime_factor = m->realtime_factor;
    s->step_index = m->step_index;
    s->t = m->t;
    s->dt = m->dt;
    s->config_version = m->config_version;
    s->running = m->running ? 1 : 0;
    s->shared = m->shared ? 1 : 0;
    s->realtime_epoch_ms = m->realtime_epoch_ms;
    s->realtime_epoch_step = m->realtime_epoch_step;
    s->state_unsaved = m->state_unsaved;
}

/* ---- limits and Hello ------------------------------------------------------------------- */

void lugri_wire_limits_to_msg(const lugre_limits *l, Lugre__V1__Limits *m)
{
    lugre__v1__limits__init(m);
    m->max_message_bytes = l->max_message_bytes;
    m->max_sessions = l->max_sessions;
    m->max_sessions_per_client = l->max_sessions_per_client;
    m->max_steps_per_request = l->max_steps_per_request;
    m->max_samples_per_batch = l->max_samples_per_batch;
    m->default_ring_capacity = l->default_ring_capacity;
    m->max_ring_capacity = l->max_ring_capacity;
}

void lugri_wire_limits_from_msg(const Lugre__V1__Limits *m, lugre_limits *l)
{
    memset(l, 0, sizeof *l);
    if (!m)
        return;
    l->max_message_bytes = m->max_message_bytes;
    l->max_sessions = m->max_sessions;
    l->max_sessions_per_client = m->max_sessions_per_client;
    l->max_steps_per_request = m->max_steps_per_request;
    l->max_samples_per_batch = m->max_samples_per_batch;
    l->default_ring_capacity = m->default_ring_capacity;
    l->max_ring_capacity = m->max_ring_capacity;
}

void lugri_wire_hello_to_msg(const lugre_hello_info *h, Lugre__V1__HelloReply *m,
                             Lugre__V1__Limits *limits)
{
    lugre__v1__hello_reply__init(m);
    m->major = h->major;
    m->minor = h->minor;
    m->server = (char *)h->server;
    m->stream_endpoint = (char *)h->stream_endpoint;
    lugri_wire_limits_to_msg(&h->limits, limits);
    m->limits = limits;
}

void lugri_wire_hello_from_msg(const Lugre__V1__HelloReply *m, lugre_hello_info *h)
{
    memset(h, 0, sizeof *h);
    h->major = m->major;
    h->minor = m->minor;
    s_copy(h->server, sizeof h->server, m->server);
    s_copy(h->stream_endpoint, sizeof h->stream_endpoint, m->stream_endpoint);
    lugri_wire_limits_from_msg(m->limits, &h->limits);
}

/* ---- counters and stats ----------------------------------------------------------------- */

void lugri_wire_counters_to_msg(const lugre_counters *c, Lugre__V1__Counters *m)
{
    lugre__v1__counters__init(m);
    m->steps = c->steps;
    m->requests = c->requests;
    m->errors = c->errors;
    m->solver_steps = c->solver_steps;
    m->rhs_evals = c->rhs_evals;
    m->jac_evals = c->jac_evals;
    m->samples_published = c->samples_published;
    m->next_seq = c->next_seq;
    m->deadline_misses = c->deadline_misses;
}

void lugri_wire_counters_from_msg(const Lugre__V1__Counters *m, lugre_counters *c)
{
    memset(c, 0, sizeof *c);
    if (!m)
        return;
    c->steps = m->steps;
    c->requests = m->requests;
    c->errors = m->errors;
    c->solver_steps = m->solver_steps;
    c->rhs_evals = m->rhs_evals;
    c->jac_evals = m->jac_evals;
    c->samples_published = m->samples_published;
    c->next_seq = m->next_seq;
    c->deadline_misses = m->deadline_misses;
}

/* The fields lugre_stats and StatsReply share, one line each, for both directions. */
#define S_STATS_FIELDS(X)                                                                          \
    X(sessions)                                                                                    \
    X(requests)                                                                                    \
    X(steps)                                                                                       \
    X(errors)                                                                                      \
    X(uptime_s)                                                                                    \
    X(samples_published)                                                                           \
    X(sessions_created)                                                                            \
    X(sessions_expired)                                                                            \
    X(bytes_in)                                                                                    \
    X(bytes_out)                                                                                   \
    X(retries_replayed)                                                                            \
    X(heap_in_use_bytes)                                                                           \
    X(heap_held_bytes)                                                                             \
    X(state_write_errors)                                                                          \
    X(deadline_misses)                                                                             \
    X(connections_accepted)                                                                        \
    X(fd_limit_reached)                                                                            \
    X(handshake_failures)                                                                          \
    X(connections_closed)                                                                          \
    X(connections_open)                                                                            \
    X(fds_open)                                                                                    \
    X(fd_limit)                                                                                    \
    X(memory_limit_bytes)                                                                          \
    X(memory_used_bytes)                                                                           \
    X(memory_largest_client_bytes)                                                                 \
    X(memory_limit_per_client_bytes)                                                               \
    X(memory_daemon_bytes)                                                                         \
    X(state_unsaved_sessions)                                                                      \
    X(memory_stream_bytes)

void lugri_wire_stats_to_msg(const lugre_stats *s, Lugre__V1__StatsReply *m)
{
    lugre__v1__stats_reply__init(m);
#define S_TO(f) m->f = s->f;
    S_STATS_FIELDS(S_TO)
#undef S_TO
}

void lugri_wire_stats_from_msg(const Lugre__V1__StatsReply *m, lugre_stats *s)
{
    memset(s, 0, sizeof *s);
#define S_FROM(f) s->f = m->f;
    S_STATS_FIELDS(S_FROM)
#undef S_FROM
}

/* ---- Create ----------------------------------------------------------------------------- */

Lugre__V1__Create *lugri_wire_create_to_msg(const lugre_create_opts *o,
                                            const lugri_wire_params *params,
                                            lugri_wire_create_msg *buf)
{
    Lugre__V1__Create *cr = &buf->create;
    lugre__v1__create__init(cr);
    lugre__v1__stream_settings__init(&buf->stream);
    lugri_wire_solver_to_msg(&o->solver, &buf->solver);
    cr->preset = (char *)(o->preset ? o->preset : "");
    cr->n_params = params->n;
    cr->params = params->ptrs;
    cr->solver = &buf->solver;
    cr->mode =
        o->mode == LUGRE_MODE_REALTIME ? LUGRE__V1__MODE__REALTIME : LUGRE__V1__MODE__LOCKSTEP;
    cr->realtime_factor = o->realtime_factor;
    buf->stream.enabled = o->stream ? 1 : 0;
    buf->stream.decimation = o->decimation;
    buf->stream.batch_samples = o->batch_samples;
    cr->stream = &buf->stream;
    cr->label = (char *)(o->label ? o->label : "");
    cr->shared = o->shared ? 1 : 0;
    cr->idle_timeout_s = o->idle_timeout_s;
    cr->ring_capacity = o->ring_capacity;
    return cr;
}
