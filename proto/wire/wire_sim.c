/* wire_sim.c: the core's state, inputs, outputs, metrics, events and solver settings
 * (lugre/sim.h) to and from their lugre.v1 messages (wire.h). The _checked readers are the
 * daemon's: every value that came off the wire is checked (finite, in range, known enum)
 * here or in the core's validators they call, and the offending field is named. */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "wire.h"

/* ---- state, inputs, outputs ------------------------------------------------------------- */

void lugri_wire_state_to_msg(const lugre_state *s, Lugre__V1__State *m)
{
    lugre__v1__state__init(m);
    m->x = s->x, m->l = s->l, m->v = s->v, m->z = s->z;
}

void lugri_wire_state_from_msg(const Lugre__V1__State *m, lugre_state *s)
{
    memset(s, 0, sizeof *s);
    if (m)
        *s = (lugre_state){.x = m->x, .l = m->l, .v = m->v, .z = m->z};
}

void lugri_wire_inputs_to_msg(const lugre_inputs *in, Lugre__V1__Inputs *m)
{
    lugre__v1__inputs__init(m);
    m->vp = in->vp, m->u = in->u;
}

void lugri_wire_inputs_from_msg(const Lugre__V1__Inputs *m, lugre_inputs *in)
{
    memset(in, 0, sizeof *in);
    if (m)
        *in = (lugre_inputs){.vp = m->vp, .u = m->u};
}

void lugri_wire_outputs_to_msg(const lugre_outputs *y, Lugre__V1__Outputs *m)
{
    lugre__v1__outputs__init(m);
    m->friction = y->F, m->spring = y->spring, m->zdot = y->zdot, m->accel = y->accel;
}

void lugri_wire_outputs_from_msg(const Lugre__V1__Outputs *m, lugre_outputs *y)
{
    memset(y, 0, sizeof *y);
    if (m)
        *y = (lugre_outputs){
            .F = m->friction, .spring = m->spring, .zdot = m->zdot, .accel = m->accel};
}

/* ---- metrics and events ----------------------------------------------------------------- */

void lugri_wire_metrics_to_msg(const lugre_metrics *x, Lugre__V1__Metrics *m)
{
    lugre__v1__metrics__init(m);
    m->cycles = x->cycles;
    m->breakaways = x->breakaways;
    m->first_breakaway = x->first_breakaway;
    m->period = x->period;
    m->stick_time = x->stick_time;
    m->slip_time = x->slip_time;
    m->displacement_per_cycle = x->displacement_per_cycle;
    m->peak_velocity = x->peak_velocity;
    m->mean_velocity = x->mean_velocity;
    m->max_friction = x->max_friction;
    m->max_elongation = x->max_elongation;
    m->time_in_stick = x->time_in_stick;
    m->sticking = x->sticking != 0;
}

void lugri_wire_metrics_from_msg(const Lugre__V1__Metrics *m, lugre_metrics *x)
{
    memset(x, 0, sizeof *x);
    if (!m) {
        /* no metrics sent: everything undefined */
        x->first_breakaway = x->period = x->stick_time = x->slip_time = NAN;
        x->displacement_per_cycle = x->mean_velocity = NAN;
        return;
    }
    x->cycles = m->cycles;
    x->breakaways = m->breakaways;
    x->first_breakaway = m->first_breakaway;
    x->period = m->period;
    x->stick_time = m->stick_time;
    x->slip_time = m->slip_time;
    x->displacement_per_cycle = m->displacement_per_cycle;
    x->peak_velocity = m->peak_velocity;
    x->mean_velocity = m->mean_velocity;
    x->max_friction = m->max_friction;
    x->max_elongation = m->max_elongation;
    x->time_in_stick = m->time_in_stick;
    x->sticking = m->sticking ? 1 : 0;
}

void lugri_wire_event_to_msg(const lugre_event *e, uint64_t step_index, Lugre__V1__Event *m,
                             Lugre__V1__State *state)
{
    lugre__v1__event__init(m);
    m->t = e->t;
    m->kind = (Lugre__V1__EventKind)e->kind; /* the core's kinds are the wire's numbers */
    m->direction = e->direction;
    lugri_wire_state_to_msg(&e->s, state);
    m->state = state;
    m->step_index = step_index;
}

void lugri_wire_event_from_msg(const Lugre__V1__Event *m, lugre_step_event *out)
{
    memset(out, 0, sizeof *out);
    out->ev.t = m->t;
    switch (m->kind) {
    case LUGRE__V1__EVENT_KIND__SLIP:
        out->ev.kind = LUGRE_EV_SLIP;
        break;
    case LUGRE__V1__EVENT_KIND__STICK:
        out->ev.kind = LUGRE_EV_STICK;
        break;
    default:
        out->ev.kind = LUGRE_EV_REVERSAL;
        break;
    }
    out->ev.direction = m->direction;
    lugri_wire_state_from_msg(m->state, &out->ev.s);
    out->step_index = m->step_index;
}

/* ---- solver settings -------------------------------------------------------------------- */

void lugri_wire_solver_to_msg(const lugre_solver_opts *o, Lugre__V1__SolverSettings *m)
{
    lugre__v1__solver_settings__init(m);
    m->method = (Lugre__V1__Method)o->method;
    m->dt = o->dt, m->rtol = o->rtol, m->atol = o->atol;
    m->max_step = o->max_step, m->fixed_step = o->fixed_step;
    m->max_internal_steps = o->max_internal_steps;
}

void lugri_wire_solver_from_msg(const Lugre__V1__SolverSettings *m, lugre_solver_opts *o)
{
    memset(o, 0, sizeof *o);
    if (!m)
        return;
    o->method =
        (unsigned)m->method < LUGRE_METHOD_COUNT ? (lugre_method)m->method : LUGRE_METHOD_BDF;
    o->dt = m->dt, o->rtol = m->rtol, o->atol = m->atol;
    o->max_step = m->max_step, o->fixed_step = m->fixed_step;
    o->max_internal_steps = (long)m->max_internal_steps;
}

/* ---- the daemon's checked readers ------------------------------------------------------- */

static int s_finite(double v, const char *prefix, const char *name, char *field, size_t fieldlen,
                    char *err, size_t errlen)
{
    if (isfinite(v))
        return LUGRE_OK;
    snprintf(field, fieldlen, "%s%s", prefix, name);
    snprintf(err, errlen, "%s%s = %g: must be a finite number", prefix, name, v);
    return LUGRE_EINVAL;
}

void lugri_wire_field_from_message(const char *prefix, const char *msg, char *field,
                                   size_t fieldlen)
{
    size_t n = 0;
    while (msg[n] && (isalnum((unsigned char)msg[n]) || msg[n] == '_'))
        n++;
    snprintf(field, fieldlen, "%s%.*s", prefix, (int)n, msg);
}

int lugri_wire_state_from_msg_checked(const Lugre__V1__State *m, lugre_state *s, const char *prefix,
                                      char *field, size_t fieldlen, char *err, size_t errlen)
{
    const char *names[] = {"x", "l", "v", "z"};
    const double v[] = {m->x, m->l, m->v, m->z};
    for (size_t i = 0; i < 4; i++) {
        int rc = s_finite(v[i], prefix, names[i], field, fieldlen, err, errlen);
        if (rc != LUGRE_OK)
            return rc;
    }
    lugri_wire_state_from_msg(m, s);
    return LUGRE_OK;
}

int lugri_wire_inputs_from_msg_checked(const Lugre__V1__Inputs *m, lugre_inputs *in,
                                       const char *prefix, char *field, size_t fieldlen, char *err,
                                       size_t errlen)
{
    int rc = s_finite(m->vp, prefix, "vp", field, fieldlen, err, errlen);
    if (rc == LUGRE_OK)
        rc = s_finite(m->u, prefix, "u", field, fieldlen, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    lugre_inputs v;
    lugri_wire_inputs_from_msg(m, &v);
    rc = lugre_inputs_validate(&v, err, errlen);
    if (rc != LUGRE_OK) {
        lugri_wire_field_from_message(prefix, err, field, fieldlen);
        return rc;
    }
    *in = v;
    return LUGRE_OK;
}

/* The fields of m over the defaults (zero: the default), each checked. */
static int s_solver_fields(const Lugre__V1__SolverSettings *m, lugre_solver_opts *o, char *field,
                           size_t fieldlen, char *err, size_t errlen)
{
    const struct {
        const char *name;
        double v;
        double *dst;
    } d[] = {{"dt", m->dt, &o->dt},
             {"rtol", m->rtol, &o->rtol},
             {"atol", m->atol, &o->atol},
             {"max_step", m->max_step, &o->max_step},
             {"fixed_step", m->fixed_step, &o->fixed_step}};
    for (size_t i = 0; i < sizeof d / sizeof d[0]; i++) {
        int rc = s_finite(d[i].v, "solver.", d[i].name, field, fieldlen, err, errlen);
        if (rc != LUGRE_OK)
            return rc;
        if (d[i].v != 0)
            *d[i].dst = d[i].v;
    }
    if ((int)m->method < 0 || (int)m->method >= LUGRE_METHOD_COUNT) {
        snprintf(field, fieldlen, "solver.method");
        snprintf(err, errlen, "solver.method = %d: unknown (BDF, DOPRI5, DIRK, RK4)",
                 (int)m->method);
        return LUGRE_EINVAL;
    }
    o->method = (lugre_method)m->method;
    if (m->max_internal_steps < 0 || m->max_internal_steps > 1000000000L) {
        snprintf(field, fieldlen, "solver.max_internal_steps");
        snprintf(err, errlen, "solver.max_internal_steps = %lld must be in [0, 1e9]",
                 (long long)m->max_internal_steps);
        return LUGRE_EINVAL;
    }
    if (m->max_internal_steps)
        o->max_internal_steps = (long)m->max_internal_steps;
    return LUGRE_OK;
}

int lugri_wire_solver_from_msg_checked(const Lugre__V1__SolverSettings *m, lugre_solver_opts *o,
                                       char *field, size_t fieldlen, char *err, size_t errlen)
{
    lugre_solver_opts v;
    lugre_solver_opts_default(&v);
    if (m) {
        int rc = s_solver_fields(m, &v, field, fieldlen, err, errlen);
        if (rc != LUGRE_OK)
            return rc;
    }
    int rc = lugre_solver_opts_validate(&v, err, errlen);
    if (rc != LUGRE_OK) {
        lugri_wire_field_from_message("solver.", err, field, fieldlen);
        return rc;
    }
    *o = v;
    return LUGRE_OK;
}
