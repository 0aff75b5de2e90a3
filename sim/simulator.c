/* simulator.c: plant + friction law + integrator + inputs held over a communication step.
 *
 * The simulator's whole dynamic state is one lugre_sim_saved, so saving, restoring and undoing
 * a failed step are struct copies. Inputs and parameter patches queue and take effect at the
 * next step boundary, where the integrator restarts (the right-hand side jumps there; a
 * multistep history must not straddle it). No allocation, I/O or logging after _new().
 *
 * Exact state: the integrator restarts only at points the request history fixes (see
 * LUGRE_RESTART_EVERY in sim.h), and the saved state names the last one, so a restore
 * re-integrates from it and arrives with the very integrator history the saved simulator had.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "integrator.h"
#include "lugre/sim.h"

enum { ROOT_V = 0, ROOT_VPLUS = 1, ROOT_VMINUS = 2, NROOTS = 3 };
#define MAX_ROOT_STOPS 100000 /* per step: a chattering root would otherwise never finish */

struct lugre_sim {
    lugre_sim_saved d;
    lugri_integ *it;
    double vth; /* stick threshold of the parameters in force */
    /* set by the RK4 stability check when it refuses a step */
    int unstable;
    double unstable_t, unstable_h, unstable_hmax;
    lugre_inexact inexact; /* why the last restore or undo restarted at a state (see sim.h) */
    long replay_budget;    /* solver steps one re-integration may take; 0: max_internal_steps */
};

/* ---- the ODE as data ---------------------------------------------------------------------- */

static int s_rhs(double t, const double *y, double *ydot, void *ctx)
{
    (void)t;
    lugre_sim *s = ctx;
    return lugre_plant_rhs(&s->d.model.p, &s->d.in, y, ydot);
}

static int s_jac(double t, const double *y, double *J, void *ctx)
{
    (void)t;
    lugre_sim *s = ctx;
    lugre_plant_jac(&s->d.model.p, &s->d.in, y, (double(*)[LUGRE_NSTATE])J);
    return 0;
}

static int s_roots(double t, const double *y, double *g, void *ctx)
{
    (void)t;
    lugre_sim *s = ctx;
    double v = y[LUGRE_IV];
    /* The reversal root keeps v's sign but never comes near underflow: a mass at rest rings
     * down to |v| ~ 1e-160 and below, where CVODE's sign tests on products of g values
     * underflow (spurious roots by the 100000) and an exact 0 at both ends of a step is an
     * error ("root found at and very near t"). Below 1e-100 vth only the sign matters. */
    double floor_g = 1e-100 * s->vth;
    g[ROOT_V] = fabs(v) > floor_g ? v : (v < 0 ? -floor_g : floor_g);
    /* The threshold roots are never exactly 0 either, nor so small that their products
     * underflow: just after a root was located at v = vth, t is small and CVODE's probe step
     * (about 1e-14 t) does not move v by an ulp, so an exact 0 there and at the probe is the
     * same error. |v| = vth counts as inside the band [-vth, vth]. */
    double up = v - s->vth, down = v + s->vth;
    g[ROOT_VPLUS] = up != 0 ? up : -floor_g;
    g[ROOT_VMINUS] = down != 0 ? down : floor_g;
    return 0;
}

/* |R(z)| of classical RK4, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24, for complex z. */
static double s_rk4_gain(double zr, double zi)
{
    double rr = 1, ri = 0, tr = 1, ti = 0;
    for (int k = 1; k <= 4; k++) {
        double nr = (tr * zr - ti * zi) / k, ni = (tr * zi + ti * zr) / k;
        tr = nr, ti = ni;
        rr += tr, ri += ti;
    }
    return hypot(rr, ri);
}

/* Largest h (by bisection on the exact stability function) for which every decaying mode
 * of the linearisation at y is damped by RK4. Growing modes (Re > 0) are physics, not
 * instability of the method, and are left out. */
static double s_rk4_hmax(const lugre_complex *ev)
{
    double hmax = INFINITY;
    for (int i = 0; i < LUGRE_NSTATE; i++) {
        double mag = hypot(ev[i].re, ev[i].im);
        if (ev[i].re >= 0 || mag == 0)
            continue;
        double lo = 0, hi = 4.0 / mag; /* RK4's region lies inside |z| < 3 */
        for (int it = 0; it < 60; it++) {
            double mid = 0.5 * (lo + hi);
            if (s_rk4_gain(mid * ev[i].re, mid * ev[i].im) <= 1.0)
                lo = mid;
            else
                hi = mid;
        }
        if (lo < hmax)
            hmax = lo;
    }
    return hmax;
}

static int s_check(double t, double h, const double *y, void *ctx)
{
    lugre_sim *s = ctx;
    lugre_state st;
    lugre_complex ev[LUGRE_NSTATE];
    lugre_state_from_array(y, &st);
    if (lugre_eigenvalues(&s->d.model.p, &s->d.in, &st, ev) != LUGRE_OK)
        return 0; /* non-finite state: the solver reports it */
    for (int i = 0; i < LUGRE_NSTATE; i++) {
        if (ev[i].re >= 0)
            continue;
        if (s_rk4_gain(h * ev[i].re, h * ev[i].im) > 1.0 + 1e-12) {
            s->unstable = 1;
            s->unstable_t = t;
            s->unstable_h = h;
            s->unstable_hmax = s_rk4_hmax(ev);
            return 1;
        }
    }
    return 0;
}

/* ---- life cycle ---------------------------------------------------------------------------- */

static int s_sticking(const lugre_sim *s, double v)
{
    return fabs(v) < s->vth;
}

static void s_apply_params(lugre_sim *s)
{
    s->vth = lugre_stick_threshold(&s->d.model.p);
}

int lugre_sim_new(lugre_sim **out, const lugre_model *model, const lugre_solver_opts *opts,
                  char *err, size_t errlen)
{
    *out = NULL;
    int rc = lugre_model_validate(model, err, errlen);
    if (rc == LUGRE_OK)
        rc = lugre_solver_opts_validate(opts, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    lugre_sim *s = calloc(1, sizeof *s);
    if (!s)
        return LUGRE_ENOMEM;
    s->d.layout = LUGRE_SAVED_LAYOUT;
    s->d.model = *model;
    s->d.opts = *opts;
    if (s->d.opts.max_internal_steps <= 0)
        s->d.opts.max_internal_steps = 100000;
    s->d.config_version = s->d.active_version = 1;
    s_apply_params(s);
    lugre_sim_reset(s);
    s->inexact = LUGRE_EXACT;
    s->replay_budget = 0;
    lugri_ode ode = {.dim = LUGRE_NSTATE,
                     .rhs = s_rhs,
                     .jac = s_jac,
                     .nroots = NROOTS,
                     .roots = s_roots,
                     .check = opts->method == LUGRE_METHOD_RK4 ? s_check : NULL,
                     .ctx = s};
    rc = lugri_integ_new(&s->it, &ode, &s->d.opts, 0.0, s->d.y, err, errlen);
    if (rc != LUGRE_OK) {
        free(s);
        return rc;
    }
    *out = s;
    return LUGRE_OK;
}

void lugre_sim_destroy(lugre_sim **sp)
{
    if (!sp || !*sp)
        return;
    lugri_integ_destroy(&(*sp)->it);
    free(*sp);
    *sp = NULL;
}

/* Starts the integrator afresh at the current step boundary and records it as the restart
 * point. */
static int s_restart(lugre_sim *s, char *err, size_t errlen)
{
    s->d.restart_index = s->d.step_index;
    memcpy(s->d.restart_y, s->d.y, sizeof s->d.y);
    return s->it ? lugri_integ_reinit(s->it, s->d.t, s->d.y, err, errlen) : LUGRE_OK;
}

void lugre_sim_reset(lugre_sim *s)
{
    lugre_state_to_array(&s->d.model.x0, s->d.y);
    s->d.in = s->d.model.in;
    s->d.has_pending_in = 0;
    s->d.step_index = 0;
    s->d.t = 0;
    lugre_metrics_init(&s->d.acc, 0.0, &s->d.model.x0, s_sticking(s, s->d.model.x0.v));
    char err[8];
    s_restart(s, err, sizeof err);
}

int lugre_sim_set_inputs(lugre_sim *s, const lugre_inputs *in, char *err, size_t errlen)
{
    int rc = lugre_inputs_validate(in, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    s->d.pending_in = *in;
    s->d.has_pending_in = 1;
    return LUGRE_OK;
}

int lugre_sim_configure(lugre_sim *s, const lugre_params *p, uint32_t *version, char *err,
                        size_t errlen)
{
    int rc = lugre_params_validate(p, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    s->d.pending = *p;
    s->d.has_pending = 1;
    s->d.config_version++;
    if (version)
        *version = s->d.config_version;
    return LUGRE_OK;
}

/* ---- stepping ------------------------------------------------------------------------------ */

static void s_event(lugre_sim *s, lugre_step_out *out, double t, const double *y, int root, int dir)
{
    lugre_state st;
    lugre_state_from_array(y, &st);
    lugre_event_kind kind;
    int to_stick = -1;
    if (root == ROOT_V) {
        kind = LUGRE_EV_REVERSAL;
    } else {
        /* v - vth rising or v + vth falling: |v| rose above vth */
        int rising_abs = (root == ROOT_VPLUS) == (dir > 0);
        if (rising_abs == !s->d.acc.sticking)
            return; /* no change of phase (e.g. both thresholds crossed in one step) */
        kind = rising_abs ? LUGRE_EV_SLIP : LUGRE_EV_STICK;
        to_stick = !rising_abs;
    }
    if (to_stick >= 0)
        lugre_metrics_transition(&s->d.acc, t, &st, to_stick);
    if (out->n_events < LUGRE_STEP_EVENTS_MAX) {
        lugre_event *e = &out->events[out->n_events++];
        e->t = t;
        e->kind = kind;
        e->direction = dir;
        e->s = st;
    } else {
        out->events_dropped++;
    }
}

static int s_replay(lugre_sim *s, const lugre_sim_saved *sv);

static const char *const s_inexact_text[] = {
    [LUGRE_INEXACT_BITS] = "the re-integration arrived at other bits (a save from another "
                           "build or CPU?)",
    [LUGRE_INEXACT_BUDGET] = "the re-integration would pass the replay budget",
};

/* Puts note in front of err, cutting err's end if it must: a caller's buffer may be short. */
static void s_prepend(char *err, size_t errlen, const char *note)
{
    size_t n = strlen(note);
    if (!err || n >= errlen)
        return;
    size_t len = strnlen(err, errlen - 1);
    if (len > errlen - 1 - n)
        len = errlen - 1 - n;
    memmove(err + n, err, len);
    memcpy(err, note, n);
    err[n + len] = '\0';
}

static int s_fail_step(lugre_sim *s, const lugre_sim_saved *before, int rc, char *err,
                       size_t errlen)
{
    if (rc == LUGRE_EUNSTABLE && s->unstable)
        snprintf(err, errlen,
                 "rk4: fixed_step %g is past the stability limit (%.3g at t = %.6g, the fast "
                 "friction mode, whose limit shrinks as |v| grows: take a step well below it) "
                 "or use an implicit method (bdf, dirk)",
                 s->unstable_h, s->unstable_hmax, s->unstable_t);
    s->d = *before;
    s->unstable = 0;
    s_apply_params(s);
    /* back to the integrator history of before the call, by re-integration from the restart
     * point, so that a failed step leaves no trace (restarting here would be one) */
    int replayed = s_replay(s, before);
    if (replayed != LUGRE_OK) {
        /* the step is still undone, but the integrator starts afresh here: say so */
        s->d = *before;
        char tmp[8];
        s_restart(s, tmp, sizeof tmp);
        s->inexact = replayed == LUGRE_ELIMIT ? LUGRE_INEXACT_BUDGET : LUGRE_INEXACT_BITS;
        char note[128];
        snprintf(note, sizeof note,
                 "step undone, not bit for bit (%s): ", s_inexact_text[s->inexact]);
        s_prepend(err, errlen, note);
        return rc;
    }
    s->d = *before;
    return rc;
}

static int s_finite_state(const double *y)
{
    for (int i = 0; i < LUGRE_NSTATE; i++)
        if (!isfinite(y[i]))
            return 0;
    return 1;
}

/* Integrates from s->d.t to the end of the current step with everything in force; events go
 * to out. Leaves step_index and t to the caller. max_internal_steps bounds the whole step:
 * the solver counts its limit per advance, and every stick/slip event ends one. */
static int s_integrate(lugre_sim *s, lugre_step_out *out, double tout, char *err, size_t errlen)
{
    out->n_events = 0;
    out->events_dropped = 0;
    double t = s->d.t;
    long steps0 = lugri_integ_steps(s->it);
    for (int stops = 0;; stops++) {
        int roots[NROOTS] = {0};
        long left = s->d.opts.max_internal_steps;
        if (stops > 0) /* after an event: what the advances before it left */
            left -= lugri_integ_steps(s->it) - steps0;
        if (left < 1) {
            snprintf(err, errlen, "too much work (max_internal_steps %ld reached in one step)",
                     s->d.opts.max_internal_steps);
            return LUGRE_ESOLVER;
        }
        lugri_integ_limit_steps(s->it, left); /* a no-op when unchanged */
        int rc = lugri_integ_advance(s->it, tout, &t, s->d.y, roots, err, errlen);
        if (rc < 0)
            return rc;
        if (rc == 0)
            return LUGRE_OK;
        if (stops >= MAX_ROOT_STOPS) {
            snprintf(err, errlen, "more than %d stick/slip events in one step", MAX_ROOT_STOPS);
            return LUGRE_ESOLVER;
        }
        for (int i = 0; i < NROOTS; i++)
            if (roots[i])
                s_event(s, out, t, s->d.y, i, roots[i]);
    }
}

int lugre_sim_step(lugre_sim *s, lugre_step_out *out, char *err, size_t errlen)
{
    lugre_sim_saved before = s->d;
    int restart = 0;
    if (s->d.has_pending) {
        int drops_z = !lugre_law(s->d.pending.law)->has_state;
        s->d.model.p = s->d.pending;
        s->d.has_pending = 0;
        s->d.active_version = s->d.config_version;
        if (drops_z)
            s->d.y[LUGRE_IZ] = 0;
        s_apply_params(s);
        restart = 1;
    }
    if (s->d.has_pending_in) {
        /* a controller may resend the same inputs every step: only a change (of any bit, so
         * that -0 and 0 are told apart too) restarts */
        if (memcmp(&s->d.pending_in, &s->d.in, sizeof s->d.in) != 0)
            restart = 1;
        s->d.in = s->d.pending_in;
        s->d.has_pending_in = 0;
    }
    if (s->d.step_index - s->d.restart_index >= LUGRE_RESTART_EVERY)
        restart = 1;
    if (restart) {
        int rc = s_restart(s, err, errlen);
        if (rc != LUGRE_OK)
            return s_fail_step(s, &before, rc, err, errlen);
    }
    double tout = (double)(s->d.step_index + 1) * s->d.opts.dt;
    int rc = s_integrate(s, out, tout, err, errlen);
    if (rc == LUGRE_OK && !s_finite_state(s->d.y)) {
        /* a guard: the right-hand side refuses non-finite values, but a solver may still
         * arrive at one (as at a dt of a few denormals, now refused): never a NaN state */
        snprintf(err, errlen, "the solver arrived at a non-finite state at t = %.17g", tout);
        rc = LUGRE_ESOLVER;
    }
    if (rc != LUGRE_OK)
        return s_fail_step(s, &before, rc, err, errlen);
    s->d.step_index++;
    s->d.t = tout;
    lugre_state st;
    lugre_state_from_array(s->d.y, &st);
    lugre_outputs y;
    lugre_plant_outputs(&s->d.model.p, &s->d.in, &st, &y);
    lugre_metrics_sample(&s->d.acc, tout, &st, y.F);
    out->step_index = s->d.step_index;
    out->t = tout;
    out->s = st;
    out->y = y;
    out->config_version = s->d.active_version;
    return LUGRE_OK;
}

/* ---- save / restore ------------------------------------------------------------------------ */

void lugre_sim_save(const lugre_sim *s, lugre_sim_saved *out)
{
    *out = s->d;
}

static int s_same_opts(const lugre_solver_opts *a, const lugre_solver_opts *b)
{
    return a->method == b->method && a->dt == b->dt && a->rtol == b->rtol && a->atol == b->atol &&
           a->max_step == b->max_step && a->fixed_step == b->fixed_step &&
           a->max_internal_steps == b->max_internal_steps;
}

/* Solver steps spent so far (monotonic across re-inits). */
static long s_solver_steps(const lugre_sim *s)
{
    return lugri_integ_steps(s->it);
}

/* From the restart point of sv with its parameters and inputs in force (nothing pending:
 * that was applied at the restart point or is still to come), the steps up to sv's index.
 * LUGRE_OK when that arrives at sv's state bit for bit; LUGRE_ELIMIT when the replay budget
 * ran out first. The budget is checked between steps, so the overshoot is at most one step,
 * which max_internal_steps bounds as it bounds any step. */
static int s_replay(lugre_sim *s, const lugre_sim_saved *sv)
{
    char err[8];
    long budget = s->replay_budget > 0 ? s->replay_budget : s->d.opts.max_internal_steps;
    long spent0 = s_solver_steps(s);
    s->d.step_index = sv->restart_index;
    s->d.t = (double)sv->restart_index * sv->opts.dt;
    memcpy(s->d.y, sv->restart_y, sizeof s->d.y);
    s->d.has_pending = s->d.has_pending_in = 0;
    if (lugri_integ_reinit(s->it, s->d.t, s->d.y, err, sizeof err) != LUGRE_OK)
        return LUGRE_ESOLVER;
    lugre_step_out out; /* events and metrics of the replay are already in sv */
    while (s->d.step_index < sv->step_index) {
        if (s_solver_steps(s) - spent0 >= budget)
            return LUGRE_ELIMIT;
        double tout = (double)(s->d.step_index + 1) * sv->opts.dt;
        if (s_integrate(s, &out, tout, err, sizeof err) != LUGRE_OK)
            return LUGRE_ESOLVER;
        s->d.step_index++;
        s->d.t = tout;
    }
    return memcmp(s->d.y, sv->y, sizeof s->d.y) == 0 ? LUGRE_OK : LUGRE_ESOLVER;
}

int lugre_sim_restore(lugre_sim *s, const lugre_sim_saved *sv, char *err, size_t errlen)
{
    if (sv->layout != LUGRE_SAVED_LAYOUT) {
        snprintf(err, errlen, "saved state layout %u, this build reads %u", sv->layout,
                 LUGRE_SAVED_LAYOUT);
        return LUGRE_EINVAL;
    }
    int rc = lugre_model_validate(&sv->model, err, errlen);
    if (rc == LUGRE_OK)
        rc = lugre_solver_opts_validate(&sv->opts, err, errlen);
    if (rc == LUGRE_OK)
        rc = lugre_inputs_validate(&sv->in, err, errlen);
    if (rc == LUGRE_OK && sv->has_pending)
        rc = lugre_params_validate(&sv->pending, err, errlen);
    if (rc == LUGRE_OK && sv->has_pending_in)
        rc = lugre_inputs_validate(&sv->pending_in, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    if (!s_same_opts(&sv->opts, &s->d.opts)) {
        snprintf(err, errlen, "saved solver settings differ from this simulator's");
        return LUGRE_EINVAL;
    }
    if (!s_finite_state(sv->y)) {
        snprintf(err, errlen, "saved state is not finite");
        return LUGRE_EINVAL;
    }
    if (!s_finite_state(sv->restart_y)) {
        snprintf(err, errlen, "saved restart point is not finite");
        return LUGRE_EINVAL;
    }
    if (sv->t != (double)sv->step_index * sv->opts.dt || (sv->has_pending & ~1) ||
        (sv->has_pending_in & ~1) || sv->active_version > sv->config_version ||
        sv->restart_index > sv->step_index ||
        sv->step_index - sv->restart_index > LUGRE_RESTART_EVERY) {
        snprintf(err, errlen, "saved state is inconsistent");
        return LUGRE_EINVAL;
    }
    lugre_sim_saved before = s->d;
    s->d = *sv;
    s_apply_params(s);
    int replayed = s_replay(s, sv);
    if (replayed == LUGRE_OK) {
        s->d = *sv;
        s->inexact = LUGRE_EXACT;
        return LUGRE_OK;
    }
    /* not the saved state bit for bit, or too costly to find out: take it as it is and
     * restart there */
    s->d = *sv;
    rc = s_restart(s, err, errlen);
    if (rc != LUGRE_OK) {
        s->d = before;
        s_apply_params(s);
        char tmp[8];
        lugri_integ_reinit(s->it, s->d.t, s->d.y, tmp, sizeof tmp);
        return rc;
    }
    s->inexact = replayed == LUGRE_ELIMIT ? LUGRE_INEXACT_BUDGET : LUGRE_INEXACT_BITS;
    return LUGRE_OK;
}

int lugre_sim_exact(const lugre_sim *s)
{
    return s->inexact == LUGRE_EXACT;
}

lugre_inexact lugre_sim_inexact(const lugre_sim *s)
{
    return s->inexact;
}

const char *lugre_inexact_text(lugre_inexact why)
{
    return why == LUGRE_INEXACT_BITS || why == LUGRE_INEXACT_BUDGET ? s_inexact_text[why]
                                                                    : "bit for bit";
}

void lugre_sim_set_replay_budget(lugre_sim *s, long solver_steps)
{
    s->replay_budget = solver_steps > 0 ? solver_steps : 0;
}

/* ---- accessors ----------------------------------------------------------------------------- */

double lugre_sim_time(const lugre_sim *s)
{
    return s->d.t;
}
uint64_t lugre_sim_step_index(const lugre_sim *s)
{
    return s->d.step_index;
}
uint32_t lugre_sim_config_version(const lugre_sim *s)
{
    return s->d.config_version;
}
void lugre_sim_state(const lugre_sim *s, lugre_state *out)
{
    lugre_state_from_array(s->d.y, out);
}
const lugre_params *lugre_sim_params(const lugre_sim *s)
{
    return &s->d.model.p;
}
const lugre_inputs *lugre_sim_inputs(const lugre_sim *s)
{
    return &s->d.in;
}
const lugre_inputs *lugre_sim_next_inputs(const lugre_sim *s)
{
    return s->d.has_pending_in ? &s->d.pending_in : &s->d.in;
}
const lugre_solver_opts *lugre_sim_opts(const lugre_sim *s)
{
    return &s->d.opts;
}
const lugre_model *lugre_sim_model(const lugre_sim *s)
{
    return &s->d.model;
}
void lugre_sim_metrics(const lugre_sim *s, lugre_metrics *out)
{
    lugre_metrics_get(&s->d.acc, out);
}
void lugre_sim_work(const lugre_sim *s, lugre_work *out)
{
    lugri_integ_work(s->it, out);
}

void lugre_sim_outputs(const lugre_sim *s, lugre_outputs *out)
{
    lugre_state st;
    lugre_state_from_array(s->d.y, &st);
    lugre_plant_outputs(&s->d.model.p, &s->d.in, &st, out);
}
