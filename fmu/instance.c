/* instance.c: an FMU instance over the core.
 *
 * Any communication step size: the core steps at a fixed dt (its time is step_index * dt), so
 * the instance runs the core in segments. A segment is a simulator whose dt is the step size
 * the importer asks for; FMU time = t_seg + the simulator's time. When the importer asks for
 * another size, a new simulator with that dt takes over at the current state (brought in
 * through lugre_sim_restore, as a restart point), which restarts the integrator there, as an
 * input change does. At a constant step size the FMU is the core stepping: the same numbers
 * as `lugre simulate --dt H`. Events (stick, slip, reversal) are located inside the step by
 * the core's root finding, as in every other use of the core. */
#include "instance.h"

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "states.h"

static const char *const s_mode_names[] = {
    [LUGRI_MODE_INSTANTIATED] = "instantiated",
    [LUGRI_MODE_CONFIGURATION] = "in configuration mode",
    [LUGRI_MODE_INITIALIZATION] = "in initialization mode",
    [LUGRI_MODE_STEP] = "in step mode",
    [LUGRI_MODE_TERMINATED] = "terminated",
};

int lugri_fmu_fail(lugri_fmu *f, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (f->log)
        f->log(f->log_ctx, 1, msg);
    return -1;
}

static int s_bad_mode(lugri_fmu *f, const char *what)
{
    return lugri_fmu_fail(f, "%s is not allowed when the FMU is %s", what, s_mode_names[f->mode]);
}

void lugri_fmu_init(lugri_fmu *f, int fmi_version, lugri_log_fn log, void *ctx)
{
    memset(f, 0, sizeof *f);
    f->fmi_version = fmi_version;
    f->log = log;
    f->log_ctx = ctx;
    lugri_fmu_reset(f);
}

void lugri_fmu_reset(lugri_fmu *f)
{
    lugre_sim_destroy(&f->sim);
    char err[8];
    if (lugre_model_preset(&f->model, "paper-fig4", err, sizeof err) != LUGRE_OK)
        lugre_model_default(&f->model);
    lugre_solver_opts_default(&f->opts);
    f->t_seg = 0;
    f->params_dirty = 0;
    f->mode = LUGRI_MODE_INSTANTIATED;
}

void lugri_fmu_free(lugri_fmu *f)
{
    lugre_sim_destroy(&f->sim);
    lugri_fmu_states_free_all(f);
}

double lugri_fmu_time(const lugri_fmu *f)
{
    return f->t_seg + (f->sim ? lugre_sim_time(f->sim) : 0.0);
}

/* ---- values ------------------------------------------------------------------------------ */

static int s_find(lugri_fmu *f, uint32_t vr, lugri_fmu_var *v)
{
    if (lugri_fmu_var_find(vr, v) != 0 || (f->fmi_version == 2 && v->role == LUGRI_ROLE_TIME))
        return lugri_fmu_fail(f, "no variable has value reference %u", (unsigned)vr);
    return 0;
}

/* Output k now: the state, or the friction force at it (the only one that costs a
 * friction law evaluation). */
static double s_output(const lugri_fmu *f, size_t k)
{
    lugre_state s;
    if (f->sim)
        lugre_sim_state(f->sim, &s);
    else
        s = f->model.x0;
    switch (k) {
    case LUGRI_OUT_X:
        return s.x;
    case LUGRI_OUT_V:
        return s.v;
    case LUGRI_OUT_L:
        return s.l;
    case LUGRI_OUT_Z:
        return s.z;
    default:
        break;
    }
    lugre_outputs y;
    if (f->sim)
        lugre_sim_outputs(f->sim, &y);
    else
        lugre_plant_outputs(&f->model.p, &f->model.in, &s, &y);
    return y.F;
}

int lugri_fmu_get_real(lugri_fmu *f, uint32_t vr, double *out)
{
    lugri_fmu_var v;
    if (s_find(f, vr, &v) != 0)
        return -1;
    if (v.enumeration != LUGRI_ENUM_NONE)
        return lugri_fmu_fail(f, "%s is an enumeration: get it as an integer", v.name);
    if (v.role == LUGRI_ROLE_TIME) {
        *out = lugri_fmu_time(f);
    } else if (v.role == LUGRI_ROLE_OUTPUT) {
        *out = s_output(f, v.index);
    } else {
        *out = lugre_field_get(&f->model, &lugre_fields(NULL)[v.index]);
    }
    return 0;
}

/* The table's range of the variable; NaN and infinities are out of every range. */
static int s_in_range(const lugri_fmu_var *v, double x)
{
    return isfinite(x) && x >= v->min && x <= v->max && !(v->min_open && x <= v->min);
}

static int s_range_fail(lugri_fmu *f, const lugri_fmu_var *v, double x)
{
    return lugri_fmu_fail(f, "%s = %.17g is out of range %s%.17g, %.17g] (%s)", v->name, x,
                          v->min_open ? "(" : "[", v->min, v->max, v->doc);
}

int lugri_fmu_set_real(lugri_fmu *f, uint32_t vr, double value)
{
    lugri_fmu_var v;
    if (s_find(f, vr, &v) != 0)
        return -1;
    if (v.enumeration != LUGRI_ENUM_NONE)
        return lugri_fmu_fail(f, "%s is an enumeration: set it as an integer", v.name);
    if (v.role != LUGRI_ROLE_FIELD)
        return lugri_fmu_fail(f, "%s is %s: it cannot be set", v.name,
                              v.role == LUGRI_ROLE_TIME ? "the independent variable" : "an output");
    int ok_mode = f->mode == LUGRI_MODE_INSTANTIATED || f->mode == LUGRI_MODE_INITIALIZATION ||
                  (f->mode == LUGRI_MODE_STEP && v.variability != LUGRI_VAR_FIXED);
    if (!ok_mode) {
        char what[96];
        snprintf(what, sizeof what, "setting %s %s",
                 v.variability == LUGRI_VAR_FIXED ? "the fixed parameter" : "", v.name);
        return s_bad_mode(f, what);
    }
    if (!s_in_range(&v, value))
        return s_range_fail(f, &v, value);
    const lugre_field *fd = &lugre_fields(NULL)[v.index];
    lugre_field_set(&f->model, fd, value);
    if (fd->kind == LUGRE_FIELD_PARAM && f->sim)
        f->params_dirty = 1;
    return 0;
}

int lugri_fmu_get_int(lugri_fmu *f, uint32_t vr, int64_t *out)
{
    lugri_fmu_var v;
    if (s_find(f, vr, &v) != 0)
        return -1;
    if (v.enumeration == LUGRI_ENUM_NONE)
        return lugri_fmu_fail(f, "%s is not an enumeration: get it as a real", v.name);
    if (v.role == LUGRI_ROLE_METHOD)
        *out = (int64_t)f->opts.method;
    else
        *out = (int64_t)lugre_field_get(&f->model, &lugre_fields(NULL)[v.index]);
    return 0;
}

int lugri_fmu_set_int(lugri_fmu *f, uint32_t vr, int64_t value)
{
    lugri_fmu_var v;
    if (s_find(f, vr, &v) != 0)
        return -1;
    if (v.enumeration == LUGRI_ENUM_NONE)
        return lugri_fmu_fail(f, "%s is not an enumeration: set it as a real", v.name);
    int ok_mode =
        f->mode == LUGRI_MODE_INSTANTIATED ||
        f->mode == (f->fmi_version == 3 ? LUGRI_MODE_CONFIGURATION : LUGRI_MODE_INITIALIZATION);
    if (!ok_mode) {
        char what[96];
        snprintf(what, sizeof what, "setting the structural parameter %s", v.name);
        return s_bad_mode(f, what);
    }
    int n = lugri_fmu_enum_count(v.enumeration);
    if (value < 0 || value >= n)
        return lugri_fmu_fail(f, "%s = %lld: not one of its %d items (0 to %d)", v.name,
                              (long long)value, n, n - 1);
    if (v.role == LUGRI_ROLE_METHOD)
        f->opts.method = (lugre_method)value;
    else
        lugre_field_set(&f->model, &lugre_fields(NULL)[v.index], (double)value);
    return 0;
}

int lugri_fmu_check_values(lugri_fmu *f, const void *vr, size_t nvr, const void *values)
{
    if (nvr > 0 && (!vr || !values))
        return lugri_fmu_fail(f, "NULL value references or values");
    return 0;
}

int lugri_fmu_get_reals(lugri_fmu *f, const uint32_t vr[], size_t nvr, double out[])
{
    for (size_t i = 0; i < nvr; i++)
        if (lugri_fmu_get_real(f, vr[i], &out[i]) != 0)
            return -1;
    return 0;
}

int lugri_fmu_set_reals(lugri_fmu *f, const uint32_t vr[], size_t nvr, const double values[])
{
    for (size_t i = 0; i < nvr; i++)
        if (lugri_fmu_set_real(f, vr[i], values[i]) != 0)
            return -1;
    return 0;
}

int lugri_fmu_get_ints(lugri_fmu *f, const uint32_t vr[], size_t nvr, int64_t out[])
{
    for (size_t i = 0; i < nvr; i++)
        if (lugri_fmu_get_int(f, vr[i], &out[i]) != 0)
            return -1;
    return 0;
}

int lugri_fmu_set_ints(lugri_fmu *f, const uint32_t vr[], size_t nvr, const int64_t values[])
{
    for (size_t i = 0; i < nvr; i++)
        if (lugri_fmu_set_int(f, vr[i], values[i]) != 0)
            return -1;
    return 0;
}

int lugri_fmu_no_type(lugri_fmu *f, size_t nvr, const char *type)
{
    if (nvr == 0)
        return 0;
    return lugri_fmu_fail(f, "this FMU has no variable of type %s", type);
}

int lugri_fmu_check_categories(lugri_fmu *f, const char *fn, size_t n, const char *const cats[])
{
    for (size_t i = 0; i < n; i++) {
        const char *c = cats ? cats[i] : NULL;
        if (!c || (strcmp(c, "logStatusError") != 0 && strcmp(c, "logStatusWarning") != 0))
            return lugri_fmu_fail(f, "%s: unknown log category '%s'", fn, c ? c : "(null)");
    }
    return 0;
}

/* ---- modes ------------------------------------------------------------------------------- */

int lugri_fmu_enter_config(lugri_fmu *f)
{
    if (f->mode != LUGRI_MODE_INSTANTIATED)
        return s_bad_mode(f, "entering configuration mode");
    f->mode = LUGRI_MODE_CONFIGURATION;
    return 0;
}

int lugri_fmu_exit_config(lugri_fmu *f)
{
    if (f->mode != LUGRI_MODE_CONFIGURATION)
        return s_bad_mode(f, "leaving configuration mode");
    f->mode = LUGRI_MODE_INSTANTIATED;
    return 0;
}

int lugri_fmu_enter_init(lugri_fmu *f, int tolerance_defined, double tolerance, double start_time)
{
    if (f->mode != LUGRI_MODE_INSTANTIATED)
        return s_bad_mode(f, "entering initialization mode");
    if (!isfinite(start_time))
        return lugri_fmu_fail(f, "start time %g is not finite", start_time);
    lugre_solver_opts o = f->opts;
    if (tolerance_defined)
        o.rtol = tolerance; /* the importer's relative tolerance replaces the default 1e-6 */
    char err[256];
    if (lugre_solver_opts_validate(&o, err, sizeof err) != LUGRE_OK)
        return lugri_fmu_fail(f, "tolerance %g: %s", tolerance, err);
    f->opts = o;
    f->t_seg = start_time;
    f->mode = LUGRI_MODE_INITIALIZATION;
    return 0;
}

int lugri_fmu_exit_init(lugri_fmu *f)
{
    if (f->mode != LUGRI_MODE_INITIALIZATION)
        return s_bad_mode(f, "leaving initialization mode");
    char err[256];
    if (lugre_sim_new(&f->sim, &f->model, &f->opts, err, sizeof err) != LUGRE_OK)
        return lugri_fmu_fail(f, "the start values are refused: %s", err);
    f->params_dirty = 0;
    f->mode = LUGRI_MODE_STEP;
    return 0;
}

int lugri_fmu_terminate(lugri_fmu *f)
{
    if (f->mode != LUGRI_MODE_STEP)
        return s_bad_mode(f, "terminating");
    f->mode = LUGRI_MODE_TERMINATED;
    return 0;
}

/* ---- stepping ---------------------------------------------------------------------------- */

/* A simulator for a new segment at step size h, from the current state, parameters and
 * inputs in force; NULL (logged) when refused. */
static lugre_sim *s_segment(lugri_fmu *f, double h, lugre_solver_opts *o)
{
    char err[256];
    *o = f->opts;
    o->dt = h;
    if (lugre_solver_opts_validate(o, err, sizeof err) != LUGRE_OK) {
        lugri_fmu_fail(f, "communication step size %.17g: %s", h, err);
        return NULL;
    }
    lugre_sim_saved old, sv;
    lugre_sim_save(f->sim, &old);
    lugre_model m = f->model;
    m.p = old.model.p;
    m.in = old.in;
    lugre_sim *ns = NULL;
    int rc = lugre_sim_new(&ns, &m, o, err, sizeof err);
    if (rc == LUGRE_OK) {
        /* the current state as the new simulator's restart point at its t = 0 */
        lugre_sim_save(ns, &sv);
        memcpy(sv.y, old.y, sizeof sv.y);
        memcpy(sv.restart_y, old.y, sizeof sv.restart_y);
        rc = lugre_sim_restore(ns, &sv, err, sizeof err);
    }
    if (rc != LUGRE_OK) {
        lugre_sim_destroy(&ns);
        lugri_fmu_fail(f, "communication step size %.17g: %s", h, err);
    }
    return ns;
}

/* The parameters as set differ (in any bit) from those in force in sim. An importer may set
 * every tunable parameter at every step: only a change reaches the core, whose configure
 * restarts the integrator. */
static int s_params_differ(const lugri_fmu *f, const lugre_sim *sim)
{
    lugre_model in_force = f->model;
    in_force.p = *lugre_sim_params(sim);
    size_t n;
    const lugre_field *fields = lugre_fields(&n);
    for (size_t i = 0; i < n; i++) {
        if (fields[i].kind != LUGRE_FIELD_PARAM)
            continue;
        double a = lugre_field_get(&f->model, &fields[i]);
        double b = lugre_field_get(&in_force, &fields[i]);
        if (memcmp(&a, &b, sizeof a) != 0)
            return 1;
    }
    return 0;
}

int lugri_fmu_do_step(lugri_fmu *f, double t, double h, double *t_end)
{
    *t_end = lugri_fmu_time(f);
    if (f->mode != LUGRI_MODE_STEP)
        return s_bad_mode(f, "a step");
    if (!isfinite(h) || h <= 0)
        return lugri_fmu_fail(f, "communication step size %g: must be finite and > 0", h);
    double now = lugri_fmu_time(f);
    /* an importer that adds up its steps drifts from t_seg + n h by rounding only */
    double tol = 1e-6 * h + 1e-9 * fabs(now);
    if (!isfinite(t) || fabs(t - now) > tol)
        return lugri_fmu_fail(f, "communication point %.17g is not the FMU's time %.17g", t, now);
    /* The same step size: h itself, or a step to where the current one ends, to rounding.
     * An importer on a grid of output points (fmusim) asks t_{i+1} - t_i, which is not its
     * interval bit for bit: snapping keeps one segment, hence the core's trajectory. */
    double next = f->t_seg + (double)(lugre_sim_step_index(f->sim) + 1) * f->opts.dt;
    int same = h == f->opts.dt || fabs(next - (t + h)) <= 1e-9 * h + 16 * DBL_EPSILON * fabs(t + h);
    /* a new segment takes over only once its first step is done: a refused step leaves the
     * instance as it was, so the importer may go on at the step size before */
    lugre_solver_opts o = f->opts;
    lugre_sim *ns = same ? NULL : s_segment(f, h, &o);
    if (!same && !ns)
        return -1;
    lugre_sim *sim = ns ? ns : f->sim;
    char err[256];
    int rc = 0;
    int configure = f->params_dirty && s_params_differ(f, sim);
    lugre_sim_saved before;
    if (configure && !ns)
        lugre_sim_save(sim, &before); /* to take a refused step's patch back */
    if (configure && lugre_sim_configure(sim, &f->model.p, NULL, err, sizeof err))
        rc = lugri_fmu_fail(f, "the parameters are refused: %s", err);
    else if (lugre_sim_set_inputs(sim, &f->model.in, err, sizeof err) != LUGRE_OK)
        rc = lugri_fmu_fail(f, "the inputs are refused: %s", err);
    lugre_step_out out;
    if (rc == 0 && lugre_sim_step(sim, &out, err, sizeof err) != LUGRE_OK)
        rc = lugri_fmu_fail(f, "step from t = %.17g by %.17g: %s", now, h, err);
    if (rc != 0) {
        if (configure && !ns && lugre_sim_restore(sim, &before, err, sizeof err) != LUGRE_OK)
            lugri_fmu_fail(f, "after the refused step: %s", err);
        lugre_sim_destroy(&ns);
        return -1;
    }
    if (ns) {
        lugre_sim_destroy(&f->sim);
        f->sim = ns;
        f->t_seg = now;
        f->opts = o;
    }
    f->params_dirty = 0;
    *t_end = lugri_fmu_time(f);
    return 0;
}

/* ---- FMU state --------------------------------------------------------------------------- */

int lugri_fmu_get_state(lugri_fmu *f, lugri_fmu_state *out)
{
    if (!f->sim)
        return s_bad_mode(f, "getting the FMU state");
    memset(out, 0, sizeof *out); /* padding too: the bytes are serialized */
    out->mode = f->mode;
    out->model = f->model;
    out->t_seg = f->t_seg;
    out->params_dirty = f->params_dirty;
    lugre_sim_save(f->sim, &out->core);
    return 0;
}

static int s_same_opts(const lugre_solver_opts *a, const lugre_solver_opts *b)
{
    return a->method == b->method && a->dt == b->dt && a->rtol == b->rtol && a->atol == b->atol &&
           a->max_step == b->max_step && a->fixed_step == b->fixed_step &&
           a->max_internal_steps == b->max_internal_steps;
}

/* Every value of the table in its range (relations such as Fs >= Fc may be broken between
 * two sets: the core checks them where they take effect). */
static int s_check_model(lugri_fmu *f, const lugre_model *m)
{
    lugri_fmu_var v;
    for (size_t i = 0; lugri_fmu_var_at(i, &v) == 0; i++) {
        if (v.role != LUGRI_ROLE_FIELD)
            continue;
        double x = lugre_field_get(m, &lugre_fields(NULL)[v.index]);
        if (v.enumeration != LUGRI_ENUM_NONE ? !(x >= 0 && x < lugri_fmu_enum_count(v.enumeration))
                                             : !s_in_range(&v, x))
            return lugri_fmu_fail(f, "FMU state refused: %s = %.17g out of range", v.name, x);
    }
    return 0;
}

int lugri_fmu_set_state(lugri_fmu *f, const lugri_fmu_state *st)
{
    if (f->mode == LUGRI_MODE_CONFIGURATION)
        return s_bad_mode(f, "setting the FMU state");
    if ((st->mode != LUGRI_MODE_STEP && st->mode != LUGRI_MODE_TERMINATED) ||
        !isfinite(st->t_seg) || (st->params_dirty & ~1))
        return lugri_fmu_fail(f, "FMU state refused: it is inconsistent");
    if (s_check_model(f, &st->model) != 0)
        return -1;
    char err[256];
    lugre_sim *ns = NULL;
    lugre_sim *target = f->sim;
    if (!target || !s_same_opts(lugre_sim_opts(target), &st->core.opts)) {
        /* another step size (segment) or method: a simulator of the saved settings */
        if (lugre_sim_new(&ns, &st->core.model, &st->core.opts, err, sizeof err) != LUGRE_OK)
            return lugri_fmu_fail(f, "FMU state refused: %s", err);
        target = ns;
    }
    if (lugre_sim_restore(target, &st->core, err, sizeof err) != LUGRE_OK) {
        lugre_sim_destroy(&ns);
        return lugri_fmu_fail(f, "FMU state refused: %s", err);
    }
    if (!lugre_sim_exact(target) && f->log) {
        char msg[256];
        snprintf(msg, sizeof msg, "FMU state restored, not bit for bit: %s",
                 lugre_inexact_text(lugre_sim_inexact(target)));
        f->log(f->log_ctx, 0, msg);
    }
    if (ns) {
        lugre_sim_destroy(&f->sim);
        f->sim = ns;
    }
    f->mode = st->mode;
    f->model = st->model;
    f->opts = st->core.opts;
    f->t_seg = st->t_seg;
    f->params_dirty = st->params_dirty;
    return 0;
}

typedef struct s_header {
    char magic[8];
    uint32_t format, size;
    char token[40];
} s_header;

#define S_MAGIC  "LUGREFMU"
#define S_FORMAT 1u

size_t lugri_fmu_serialized_size(void)
{
    return sizeof(s_header) + sizeof(lugri_fmu_state);
}

int lugri_fmu_serialize(lugri_fmu *f, const lugri_fmu_state *st, void *buf, size_t size)
{
    if (size < lugri_fmu_serialized_size())
        return lugri_fmu_fail(f, "serialize: %zu bytes given, the state needs %zu", size,
                              lugri_fmu_serialized_size());
    s_header h;
    memset(&h, 0, sizeof h);
    memcpy(h.magic, S_MAGIC, sizeof h.magic);
    h.format = S_FORMAT;
    h.size = (uint32_t)sizeof *st;
    lugri_fmu_token(h.token, sizeof h.token);
    memcpy(buf, &h, sizeof h);
    memcpy((char *)buf + sizeof h, st, sizeof *st);
    return 0;
}

int lugri_fmu_deserialize(lugri_fmu *f, const void *buf, size_t size, lugri_fmu_state *out)
{
    s_header h, want;
    if (!buf || size != lugri_fmu_serialized_size())
        return lugri_fmu_fail(f, "deserialize: %zu bytes, a state of this FMU has %zu", size,
                              lugri_fmu_serialized_size());
    memcpy(&h, buf, sizeof h);
    memset(&want, 0, sizeof want);
    lugri_fmu_token(want.token, sizeof want.token);
    if (memcmp(h.magic, S_MAGIC, sizeof h.magic) != 0 || h.format != S_FORMAT ||
        h.size != sizeof *out || memcmp(h.token, want.token, sizeof h.token) != 0)
        return lugri_fmu_fail(f, "deserialize: not a state of this FMU (another build?)");
    memcpy(out, (const char *)buf + sizeof h, sizeof *out);
    return 0;
}
