/* convert.c: lugre.v1 messages to and from the plain structs of sim.h and client.h. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "client_internal.h"

static void s_copy(char *dst, size_t len, const char *src)
{
    snprintf(dst, len, "%s", src ? src : "");
}

int lugri_param_list_init(lugri_param_list *pl, const char *const *set, size_t n, char *err,
                          size_t errlen)
{
    memset(pl, 0, sizeof *pl);
    if (n == 0)
        return LUGRE_OK;
    if (!set) {
        snprintf(err, errlen, "no assignments given");
        return LUGRE_EINVAL;
    }
    size_t total = 0;
    for (size_t i = 0; i < n; i++) {
        if (!set[i]) {
            snprintf(err, errlen, "assignment %zu is NULL", i);
            return LUGRE_EINVAL;
        }
        total += strlen(set[i]) + 1;
    }
    pl->items = calloc(n, sizeof *pl->items);
    pl->ptrs = calloc(n, sizeof *pl->ptrs);
    pl->text = malloc(total);
    if (!pl->items || !pl->ptrs || !pl->text) {
        lugri_param_list_clear(pl);
        snprintf(err, errlen, "out of memory");
        return LUGRE_ENOMEM;
    }
    char *p = pl->text;
    for (size_t i = 0; i < n; i++) {
        size_t len = strlen(set[i]);
        memcpy(p, set[i], len + 1);
        char *eq = strchr(p, '=');
        if (!eq || eq == p || eq[1] == '\0') {
            snprintf(err, errlen, "'%s': expected name=value", set[i]);
            lugri_param_list_clear(pl);
            return LUGRE_EINVAL;
        }
        *eq = '\0';
        Lugre__V1__Param *w = &pl->items[i];
        lugre__v1__param__init(w);
        w->name = p;
        char *end = NULL;
        double v = strtod(eq + 1, &end);
        if (end && *end == '\0')
            w->value = v;
        else
            w->text = eq + 1;
        pl->ptrs[i] = w;
        p += len + 1;
    }
    pl->n = n;
    return LUGRE_OK;
}

void lugri_param_list_clear(lugri_param_list *pl)
{
    free(pl->items);
    free(pl->ptrs);
    free(pl->text);
    memset(pl, 0, sizeof *pl);
}

void lugri_info_from_wire(const Lugre__V1__SessionInfo *w, lugre_session_info *out)
{
    memset(out, 0, sizeof *out);
    if (!w)
        return;
    out->id = w->id;
    s_copy(out->label, sizeof out->label, w->label);
    s_copy(out->owner, sizeof out->owner, w->owner);
    s_copy(out->preset, sizeof out->preset, w->preset);
    out->created_ms = w->created_ms;
    out->last_used_ms = w->last_used_ms;
    out->idle_timeout_s = w->idle_timeout_s;
    out->mode = w->mode == LUGRE__V1__MODE__REALTIME ? LUGRE_MODE_REALTIME : LUGRE_MODE_LOCKSTEP;
    out->realtime_factor = w->realtime_factor;
    out->step_index = w->step_index;
    out->t = w->t;
    out->dt = w->dt;
    out->config_version = w->config_version;
    out->running = w->running ? 1 : 0;
    out->shared = w->shared ? 1 : 0;
    out->realtime_epoch_ms = w->realtime_epoch_ms;
    out->realtime_epoch_step = w->realtime_epoch_step;
    out->state_unsaved = w->state_unsaved;
}

void lugri_state_from_wire(const Lugre__V1__State *w, lugre_state *out)
{
    memset(out, 0, sizeof *out);
    if (!w)
        return;
    out->x = w->x;
    out->l = w->l;
    out->v = w->v;
    out->z = w->z;
}

void lugri_state_to_wire(const lugre_state *s, Lugre__V1__State *w)
{
    lugre__v1__state__init(w);
    w->x = s->x;
    w->l = s->l;
    w->v = s->v;
    w->z = s->z;
}

void lugri_outputs_from_wire(const Lugre__V1__Outputs *w, lugre_outputs *out)
{
    memset(out, 0, sizeof *out);
    if (!w)
        return;
    out->F = w->friction;
    out->spring = w->spring;
    out->zdot = w->zdot;
    out->accel = w->accel;
}

void lugri_inputs_from_wire(const Lugre__V1__Inputs *w, lugre_inputs *out)
{
    memset(out, 0, sizeof *out);
    if (!w)
        return;
    out->vp = w->vp;
    out->u = w->u;
}

void lugri_metrics_from_wire(const Lugre__V1__Metrics *w, lugre_metrics *out)
{
    memset(out, 0, sizeof *out);
    if (!w) {
        /* No metrics sent: everything undefined. */
        out->first_breakaway = out->period = out->stick_time = out->slip_time = NAN;
        out->displacement_per_cycle = out->mean_velocity = NAN;
        return;
    }
    out->cycles = w->cycles;
    out->breakaways = w->breakaways;
    out->first_breakaway = w->first_breakaway;
    out->period = w->period;
    out->stick_time = w->stick_time;
    out->slip_time = w->slip_time;
    out->displacement_per_cycle = w->displacement_per_cycle;
    out->peak_velocity = w->peak_velocity;
    out->mean_velocity = w->mean_velocity;
    out->max_friction = w->max_friction;
    out->max_elongation = w->max_elongation;
    out->time_in_stick = w->time_in_stick;
    out->sticking = w->sticking ? 1 : 0;
}

void lugri_event_from_wire(const Lugre__V1__Event *w, lugre_step_event *out)
{
    memset(out, 0, sizeof *out);
    out->ev.t = w->t;
    switch (w->kind) {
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
    out->ev.direction = w->direction;
    lugri_state_from_wire(w->state, &out->ev.s);
    out->step_index = w->step_index;
}

void lugri_solver_from_wire(const Lugre__V1__SolverSettings *w, lugre_solver_opts *out)
{
    memset(out, 0, sizeof *out);
    if (!w)
        return;
    out->method =
        (unsigned)w->method < LUGRE_METHOD_COUNT ? (lugre_method)w->method : LUGRE_METHOD_BDF;
    out->dt = w->dt;
    out->rtol = w->rtol;
    out->atol = w->atol;
    out->max_step = w->max_step;
    out->fixed_step = w->fixed_step;
    out->max_internal_steps = (long)w->max_internal_steps;
}

void lugri_solver_to_wire(const lugre_solver_opts *o, Lugre__V1__SolverSettings *w)
{
    lugre__v1__solver_settings__init(w);
    w->method = (Lugre__V1__Method)o->method;
    w->dt = o->dt;
    w->rtol = o->rtol;
    w->atol = o->atol;
    w->max_step = o->max_step;
    w->fixed_step = o->fixed_step;
    w->max_internal_steps = o->max_internal_steps;
}

void lugri_model_from_wire(Lugre__V1__Param *const *params, size_t n, lugre_model *out)
{
    lugre_model_default(out);
    for (size_t i = 0; i < n; i++) {
        const Lugre__V1__Param *p = params[i];
        const lugre_field *f = p ? lugre_field_find(p->name) : NULL;
        if (!f)
            continue;
        if (f->is_law && p->text && *p->text) {
            lugre_law_id id;
            if (lugre_law_from_name(p->text, &id) == LUGRE_OK)
                lugre_field_set(out, f, (double)id);
        } else if (isfinite(p->value) &&
                   (!f->is_law || (p->value >= 0 && p->value < LUGRE_LAW_COUNT))) {
            lugre_field_set(out, f, p->value);
        }
    }
}

long lugri_batch_length(const Lugre__V1__TraceBatch *b)
{
    size_t n = b->n_t;
    if (b->n_x != n || b->n_v != n || b->n_z != n || b->n_l != n || b->n_friction != n ||
        b->n_vp != n || b->n_u != n)
        return -1;
    return (long)n;
}

void lugri_batch_samples(const Lugre__V1__TraceBatch *b, size_t from, size_t n, lugre_sample *out)
{
    for (size_t i = 0; i < n; i++) {
        size_t k = from + i;
        lugre_sample *s = &out[i];
        s->seq = b->first_seq + k;
        s->t = b->t[k];
        s->x = b->x[k];
        s->v = b->v[k];
        s->z = b->z[k];
        s->l = b->l[k];
        s->F = b->friction[k];
        s->vp = b->vp[k];
        s->u = b->u[k];
    }
}
