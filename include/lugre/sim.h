/* lugre/sim.h: the numerical core of lugred.
 *
 * A capsule of mass m is pulled through a spring of stiffness k whose far end moves at the
 * pulling velocity vp; LuGre friction acts between capsule and wall (the paper's eq. 1-8):
 *
 *   x' = v                         capsule position
 *   l' = vp - v                    spring elongation          (the paper's eq. 6 lost the dot)
 *   m v' = k l - F + u             u: external force (actuator input, 0 in the paper)
 *   z' = v - sigma0 |v| z / g(v)   bristle deflection
 *   F  = sigma0 z + sigma1(v) z' + sigma2 v
 *
 * The core is pure: no sockets, files, globals or logging, and no allocation after
 * lugre_sim_new(). Every call that can fail returns a lugre_err (see error.h) and, where it
 * takes one, writes a one-line reason into a caller-supplied buffer.
 */
#ifndef LUGRE_SIM_H
#define LUGRE_SIM_H

#include <stddef.h>
#include <stdint.h>

#include "lugre/error.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- model ------------------------------------------------------------------------------ */

/* State vector order, also the order of the Jacobian's rows and columns. */
enum { LUGRE_IX = 0, LUGRE_IL = 1, LUGRE_IV = 2, LUGRE_IZ = 3, LUGRE_NSTATE = 4 };

typedef struct lugre_state {
    double x; /* capsule position [m] */
    double l; /* spring elongation [m] */
    double v; /* capsule velocity [m/s] */
    double z; /* bristle deflection [m] */
} lugre_state;

typedef enum lugre_law_id {
    LUGRE_LAW_LUGRE = 0,  /* eq. 1, 2, 5 with optional sigma1(v) */
    LUGRE_LAW_DAHL = 1,   /* eq. 3: LuGre with g(v) = Fc (no Stribeck effect) */
    LUGRE_LAW_STATIC = 2, /* eq. 4: F = Fss(v), sign regularised over v_reg, no internal state */
    LUGRE_LAW_COUNT = 3
} lugre_law_id;

typedef struct lugre_params {
    lugre_law_id law;
    double m;       /* mass [kg] */
    double k;       /* spring stiffness [N/m] */
    double sigma0;  /* bristle stiffness [N/m] */
    double sigma1;  /* bristle (micro) damping [N s/m] */
    double sigma2;  /* viscous damping [N s/m] */
    double Fc;      /* Coulomb force [N] */
    double Fs;      /* stiction force [N] */
    double vs;      /* Stribeck velocity [m/s] */
    double alpha;   /* Stribeck exponent [-] */
    double vd;      /* sigma1(v) = sigma1 exp(-(v/vd)^2) when vd > 0; constant when 0 [m/s] */
    double v_stick; /* |v| below this is "stick" for events and metrics; 0 = automatic */
    double v_reg;   /* sign regularisation width of the static law [m/s] */
} lugre_params;

typedef struct lugre_inputs {
    double vp; /* pulling velocity [m/s] */
    double u;  /* external force on the capsule [N] */
} lugre_inputs;

/* Everything a preset fixes: parameters, initial inputs and initial state. */
typedef struct lugre_model {
    lugre_params p;
    lugre_inputs in;
    lugre_state x0;
} lugre_model;

/* Outputs at a state. */
typedef struct lugre_outputs {
    double F;      /* friction force [N] */
    double spring; /* spring force k l [N] */
    double zdot;   /* bristle rate [m/s] */
    double accel;  /* v' [m/s^2] */
} lugre_outputs;

/* ---- parameter table (params.c) --------------------------------------------------------- */

typedef enum lugre_field_kind {
    LUGRE_FIELD_PARAM = 0, /* lugre_params member: Configure may change it */
    LUGRE_FIELD_INPUT = 1, /* lugre_inputs member: initial value; SetInputs changes it */
    LUGRE_FIELD_INIT = 2   /* lugre_state member of the initial state (x0, l0, v0, z0) */
} lugre_field_kind;

typedef struct lugre_field {
    const char *name;
    const char *unit;
    lugre_field_kind kind;
    size_t offset;   /* into lugre_model */
    int is_law;      /* 1: the member is a lugre_law_id parsed by name */
    double def;      /* default (paper-fig4) */
    double min, max; /* closed range */
    int min_open;    /* 1: the minimum itself is excluded (strictly positive quantities) */
    const char *doc;
} lugre_field;

/* The table, in display order; *count receives its length. */
const lugre_field *lugre_fields(size_t *count);
const lugre_field *lugre_field_find(const char *name);

/* Name of a law ("lugre", "dahl", "static"); NULL for ids out of range. */
const char *lugre_law_name(lugre_law_id id);
int lugre_law_from_name(const char *name, lugre_law_id *out);

/* Reads/writes one field of a model (laws as their numeric id). */
double lugre_field_get(const lugre_model *m, const lugre_field *f);
void lugre_field_set(lugre_model *m, const lugre_field *f, double value);

/* Applies "name=value" (value a number, or a law name for "law"); checks the field's range.
 * LUGRE_ENOTFOUND for an unknown name, LUGRE_EINVAL for a bad or out-of-range value. */
int lugre_model_set(lugre_model *m, const char *assignment, char *err, size_t errlen);

/* Checks every field's range and the relations between them (Fs >= Fc, ...). */
int lugre_model_validate(const lugre_model *m, char *err, size_t errlen);
int lugre_params_validate(const lugre_params *p, char *err, size_t errlen);
int lugre_inputs_validate(const lugre_inputs *in, char *err, size_t errlen);

/* The stick threshold in force: v_stick, or when 0 the automatic rule (see params.c). */
double lugre_stick_threshold(const lugre_params *p);

typedef struct lugre_preset {
    const char *name;
    const char *doc;
    const char *overrides; /* space-separated name=value over the paper-fig4 defaults */
} lugre_preset;

const lugre_preset *lugre_presets(size_t *count);
/* Fills *m from the named preset; LUGRE_ENOTFOUND for an unknown name. */
int lugre_model_preset(lugre_model *m, const char *name, char *err, size_t errlen);
/* The defaults (the paper's Figure 4 case). */
void lugre_model_default(lugre_model *m);

/* Writes the option help ("name  unit  default  [min, max]  doc" per line) into buf.
 * Returns the length it needed, like snprintf. */
int lugre_fields_help(char *buf, size_t len);

/* ---- friction laws (friction.c) --------------------------------------------------------- */

/* What a law gives at (v, z), with the partial derivatives the Jacobian needs. */
typedef struct lugre_friction_eval {
    double F, zdot;
    double dF_dv, dF_dz, dzdot_dv, dzdot_dz;
} lugre_friction_eval;

typedef struct lugre_law_ops {
    const char *name;
    const char *doc;
    int has_state; /* 1: z is a state of the law; 0: z stays at 0 */
    void (*eval)(const lugre_params *p, double v, double z, lugre_friction_eval *out);
    /* F and z' alone, the same arithmetic as eval's: the right-hand side's fast path */
    void (*value)(const lugre_params *p, double v, double z, double *F, double *zdot);
    double (*fss)(const lugre_params *p, double v); /* steady-state friction at constant v */
} lugre_law_ops;

const lugre_law_ops *lugre_law(lugre_law_id id);

/* The Stribeck curve g(v) of eq. 5 and the LuGre steady state Fss(v) of eq. 4. */
double lugre_g(const lugre_params *p, double v);

/* ---- plant (plant.c) -------------------------------------------------------------------- */

/* Right-hand side: ydot = f(y; p, in). Returns 0, or >0 when f is undefined there (NaN). */
int lugre_plant_rhs(const lugre_params *p, const lugre_inputs *in, const double y[LUGRE_NSTATE],
                    double ydot[LUGRE_NSTATE]);
/* Analytic Jacobian df/dy, row-major J[row][col]. At v = 0 exactly, sgn(0) = 0 is used. */
void lugre_plant_jac(const lugre_params *p, const lugre_inputs *in, const double y[LUGRE_NSTATE],
                     double J[LUGRE_NSTATE][LUGRE_NSTATE]);
void lugre_plant_outputs(const lugre_params *p, const lugre_inputs *in, const lugre_state *s,
                         lugre_outputs *out);

void lugre_state_to_array(const lugre_state *s, double y[LUGRE_NSTATE]);
void lugre_state_from_array(const double y[LUGRE_NSTATE], lugre_state *s);

/* ---- analysis (analysis.c) -------------------------------------------------------------- */

typedef struct lugre_complex {
    double re, im;
} lugre_complex;

/* Eigenvalues of the plant's Jacobian at state s (4 values, sorted by real part, descending).
 * Uses the Jacobian's structure: one zero (x) and the roots of a cubic. */
int lugre_eigenvalues(const lugre_params *p, const lugre_inputs *in, const lugre_state *s,
                      lugre_complex ev[LUGRE_NSTATE]);
/* Characteristic polynomial det(sI - J) of the (l, v, z) Jacobian at the origin (the paper's
 * eq. 11), coefficients from s^3 down: c[0] s^3 + c[1] s^2 + c[2] s + c[3]. */
void lugre_charpoly_origin(const lugre_params *p, double c[4]);
/* The same polynomial of the (l, v, z) Jacobian at any state and inputs. */
void lugre_charpoly(const lugre_params *p, const lugre_inputs *in, const lugre_state *s,
                    double c[4]);
/* Roots of c[0] s^3 + c[1] s^2 + c[2] s + c[3] (c[0] != 0), sorted by real part, descending. */
int lugre_cubic_roots(const double c[4], lugre_complex r[3]);
/* Critical viscous damping 2 sqrt(k m) of the sliding mass-spring. */
double lugre_critical_damping(const lugre_params *p);

/* Online cycle metrics. A cycle ends when the capsule sticks again after a slip; the first
 * cycle starts from the initial state. See analysis.c for the exact definitions. */
typedef struct lugre_metrics {
    uint64_t cycles;        /* completed stick -> slip -> stick cycles */
    uint64_t breakaways;    /* stick -> slip transitions */
    double first_breakaway; /* time of the first breakaway, NAN before it */
    double period;          /* mean length of the complete cycles after the first, NAN if none */
    double stick_time;      /* mean stick time per cycle after the first, NAN if none */
    double slip_time;       /* mean slip time per cycle after the first, NAN if none */
    double displacement_per_cycle; /* mean x advance per cycle after the first, NAN if none */
    double peak_velocity;          /* max v over the run */
    double mean_velocity;          /* (x - x0) / t over the run, NAN at t = 0 */
    double max_friction;           /* max |F| over the run */
    double max_elongation;         /* max |l| over the run */
    double time_in_stick;          /* total time spent sticking over the run */
    int sticking;                  /* 1 while |v| < the stick threshold */
} lugre_metrics;

/* Accumulator behind lugre_metrics: plain data, saved with the simulator. */
typedef struct lugre_metrics_acc {
    double t0, x0;
    double t_last, x_last;
    int sticking;
    int have_stick_start; /* a stick started after a slip (end of a cycle) */
    double last_stick_start, last_breakaway, last_stick_x;
    double first_breakaway;
    uint64_t cycles, breakaways;
    uint64_t n_complete; /* complete cycles after the first */
    double sum_period, sum_stick, sum_slip, sum_disp;
    double stick_since; /* start of the current stick (time_in_stick) */
    double time_in_stick;
    double peak_v, max_F, max_l;
} lugre_metrics_acc;

void lugre_metrics_init(lugre_metrics_acc *a, double t0, const lugre_state *s, int sticking);
/* A sample at time t (after the events up to t were fed). */
void lugre_metrics_sample(lugre_metrics_acc *a, double t, const lugre_state *s, double F);
/* A transition: to_stick = 1 when |v| fell below the threshold, 0 when it rose above. */
void lugre_metrics_transition(lugre_metrics_acc *a, double t, const lugre_state *s, int to_stick);
void lugre_metrics_get(const lugre_metrics_acc *a, lugre_metrics *out);

/* ---- solver settings and the simulator (integrator.c, simulator.c) ------------------------ */

typedef enum lugre_method {
    LUGRE_METHOD_BDF = 0,    /* CVODE variable-order BDF, Newton with the analytic Jacobian */
    LUGRE_METHOD_DOPRI5 = 1, /* ARKODE ERK Dormand-Prince 5(4), adaptive */
    LUGRE_METHOD_DIRK = 2,   /* ARKODE ESDIRK 4(3) (ESDIRK436L2SA), adaptive, implicit */
    LUGRE_METHOD_RK4 = 3,    /* classical RK4 at a fixed step, for deterministic real time */
    LUGRE_METHOD_COUNT = 4
} lugre_method;

const char *lugre_method_name(lugre_method m);
int lugre_method_from_name(const char *name, lugre_method *out);

typedef struct lugre_solver_opts {
    lugre_method method;
    double dt; /* communication step: inputs held over it, one sample per step, [1e-9, 1000] s */
    double rtol, atol;       /* adaptive methods */
    double max_step;         /* largest internal step, 0 = unlimited [s] */
    double fixed_step;       /* RK4 internal step, 0 = dt [s] */
    long max_internal_steps; /* per communication step, 0 = 100000 */
} lugre_solver_opts;

void lugre_solver_opts_default(lugre_solver_opts *o);
int lugre_solver_opts_validate(const lugre_solver_opts *o, char *err, size_t errlen);

typedef enum lugre_event_kind {
    LUGRE_EV_SLIP = 1,    /* |v| rose above the stick threshold: breakaway */
    LUGRE_EV_STICK = 2,   /* |v| fell below the stick threshold */
    LUGRE_EV_REVERSAL = 3 /* v crossed zero; direction gives the sign of v' */
} lugre_event_kind;

typedef struct lugre_event {
    double t;
    lugre_event_kind kind;
    int direction; /* +1 rising, -1 falling */
    lugre_state s;
} lugre_event;

#define LUGRE_STEP_EVENTS_MAX 16

/* What one communication step produced. */
typedef struct lugre_step_out {
    uint64_t step_index; /* index after the step */
    double t;
    lugre_state s;
    lugre_outputs y;
    uint32_t config_version; /* the configuration this step ran with */
    unsigned n_events;       /* events stored in events[] */
    unsigned events_dropped; /* events beyond LUGRE_STEP_EVENTS_MAX (metrics still saw them) */
    lugre_event events[LUGRE_STEP_EVENTS_MAX];
} lugre_step_out;

/* Solver work counters. */
typedef struct lugre_work {
    long steps, rhs_evals, jac_evals, lin_setups, err_fails, conv_fails, root_evals;
} lugre_work;

typedef struct lugre_sim lugre_sim;

/* Everything needed to bring a simulator back: a plain struct, safe to copy as bytes. */
typedef struct lugre_sim_saved {
    uint32_t layout;   /* LUGRE_SAVED_LAYOUT */
    lugre_model model; /* parameters in force, initial inputs and initial state */
    lugre_solver_opts opts;
    lugre_inputs in; /* inputs in force */
    int has_pending;
    lugre_params pending; /* parameter patch waiting for the next step boundary */
    lugre_inputs pending_in;
    int has_pending_in;
    uint64_t step_index;
    uint32_t config_version; /* latest accepted configuration */
    uint32_t active_version; /* configuration the last step ran with */
    double t;                /* step_index * opts.dt */
    double y[LUGRE_NSTATE];  /* x, l, v, z */
    lugre_metrics_acc acc;
    /* The last restart point: the step index at which the integrator was last started afresh
     * and the state it started from. Restore re-integrates step_index - restart_index steps
     * from there, so that it arrives with the integrator's whole history (step size, order,
     * Nordsieck array) and continues bit for bit. */
    uint64_t restart_index;
    double restart_y[LUGRE_NSTATE];
} lugre_sim_saved;

#define LUGRE_SAVED_LAYOUT 2u

/* The integrator restarts (afresh, from the state at the step boundary) only where the request
 * history says: before the first step, after Reset, where new inputs or parameters take
 * effect, and after LUGRE_RESTART_EVERY steps without any of these. A failed step gets its
 * history back by re-integrating from the last restart point (a restart only when that
 * re-integration does not arrive at the same bits). The
 * last bounds what a restore re-integrates; it costs about 1 % more solver steps with BDF on
 * paper-fig4 (bench/README.md). Changing it changes trajectories: it is part of the build. */
#define LUGRE_RESTART_EVERY 1000u

/* Creates a simulator; all memory is taken here. */
int lugre_sim_new(lugre_sim **out, const lugre_model *model, const lugre_solver_opts *opts,
                  char *err, size_t errlen);
/* Destroys *sp (NULL allowed) and sets it to NULL. */
void lugre_sim_destroy(lugre_sim **sp);

/* Advances one communication step with the inputs held. On failure the simulator is left
 * exactly as before the call and err says why. */
int lugre_sim_step(lugre_sim *s, lugre_step_out *out, char *err, size_t errlen);

/* Inputs for the next step onwards. */
int lugre_sim_set_inputs(lugre_sim *s, const lugre_inputs *in, char *err, size_t errlen);
/* Validates p and queues it for the next step boundary; returns the new configuration
 * version in *version. A second call before that step replaces the first. */
int lugre_sim_configure(lugre_sim *s, const lugre_params *p, uint32_t *version, char *err,
                        size_t errlen);
/* Back to the initial state and inputs at t = 0, metrics cleared; parameters stay. */
void lugre_sim_reset(lugre_sim *s);

void lugre_sim_save(const lugre_sim *s, lugre_sim_saved *out);
/* Restores a saved state into s; the method must match (otherwise create a new simulator
 * from saved->model and saved->opts first). Validates everything it reads. It restarts the
 * integrator at saved->restart_index and re-integrates the steps since (at most
 * LUGRE_RESTART_EVERY), so s continues bit for bit as the simulator that was saved. Should the
 * re-integration not arrive at the saved state bit for bit (a save from another build or CPU),
 * the saved state is taken as it is, the integrator restarts there, and lugre_sim_exact()
 * returns 0 until the next restore; the same when the re-integration would take more than
 * the replay budget (lugre_sim_set_replay_budget). No allocation. */
int lugre_sim_restore(lugre_sim *s, const lugre_sim_saved *saved, char *err, size_t errlen);
/* 1 unless the last restore had to restart at the saved state (see lugre_sim_restore), or
 * the undo of a failed step had to restart at the state before it. */
int lugre_sim_exact(const lugre_sim *s);

/* Why a simulator is not exact (lugre_sim_exact() = 0). */
typedef enum lugre_inexact {
    LUGRE_EXACT = 0,
    LUGRE_INEXACT_BITS = 1,  /* the re-integration arrived at other bits (another build) */
    LUGRE_INEXACT_BUDGET = 2 /* the re-integration ran past the replay budget */
} lugre_inexact;
lugre_inexact lugre_sim_inexact(const lugre_sim *s);
/* Static text for why; never NULL. */
const char *lugre_inexact_text(lugre_inexact why);

/* The most solver steps (lugre_work.steps) one re-integration may take: that of a restore, or
 * of the undo of a failed step. It is checked between communication steps, so one step more
 * may run. When it is spent, the restore (or undo) takes the state as it is and restarts
 * there, as for a save from another build, and lugre_sim_inexact() says
 * LUGRE_INEXACT_BUDGET; a failed step's err says so too. solver_steps <= 0: the
 * simulator's max_internal_steps, so that by default a re-integration costs at most what
 * one communication step may; lugred keeps this default, bounded by --max-internal-steps. */
void lugre_sim_set_replay_budget(lugre_sim *s, long solver_steps);

double lugre_sim_time(const lugre_sim *s);
uint64_t lugre_sim_step_index(const lugre_sim *s);
uint32_t lugre_sim_config_version(const lugre_sim *s);
void lugre_sim_state(const lugre_sim *s, lugre_state *out);
void lugre_sim_outputs(const lugre_sim *s, lugre_outputs *out);
const lugre_params *lugre_sim_params(const lugre_sim *s);
const lugre_inputs *lugre_sim_inputs(const lugre_sim *s);
/* The inputs the next step will hold: those of the latest lugre_sim_set_inputs while it waits
 * for that step, else those in force. */
const lugre_inputs *lugre_sim_next_inputs(const lugre_sim *s);
const lugre_solver_opts *lugre_sim_opts(const lugre_sim *s);
const lugre_model *lugre_sim_model(const lugre_sim *s);
void lugre_sim_metrics(const lugre_sim *s, lugre_metrics *out);
void lugre_sim_work(const lugre_sim *s, lugre_work *out);

#ifdef __cplusplus
}
#endif
#endif
