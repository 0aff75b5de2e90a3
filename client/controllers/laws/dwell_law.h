/* dwell_law.h: the dwell controller's law, pure (no I/O): a cascade that moves the capsule
 * with the pulling velocity vp alone, and the sequencer that takes it through the stations.
 *
 *   position   v_des = sgn(e) min(v_max, kx |e|, sqrt(2 a_brake |e|)), 0 inside tol/2
 *   velocity   F_des = g(v) sgn(v_des) + sigma2 v_des + m kv (v_des - v) + boost
 *   spring     vp    = sat(v + kl (F_des / k - l), vp_max)
 *
 * The spring is the actuator: since l' = vp - v, the inner loop makes k l follow F_des with
 * the time constant 1/kl. The friction feedforward uses the static map g(v) at the measured
 * v (no z): at rest it asks for the stiction force Fs, so a breakaway needs no windup, and as
 * the capsule speeds up it follows the Stribeck drop instead of overshooting. While dwelling
 * the spring is relaxed (l_des = 0): its force then stays far below Fs and the capsule sticks.
 */
#ifndef LUGRI_DWELL_LAW_H
#define LUGRI_DWELL_LAW_H

#include <stddef.h>

#include "control.h"

typedef struct dwell_gains {
    double kx;      /* position loop [1/s] */
    double a_brake; /* deceleration the velocity profile plans for [m/s^2] */
    double v_max;   /* travel speed [m/s] */
    double kv;      /* velocity loop [1/s] */
    double kl;      /* spring-elongation loop [1/s] */
    double vp_max;  /* bound on |vp| [m/s] */
    double tol;     /* arrival band on |x - target| [m] */
    double settle;  /* time at rest inside the band before the dwell starts [s] */
    double boost;   /* force ramp while stuck outside the band [N/s] (model mismatch) */
} dwell_gains;

/* Defaults scaled from the model (see dwell_law.c for the reasons) for a controller that
 * decides every dt seconds. */
void dwell_gains_default(dwell_gains *g, const lugre_params *p, double dt);
/* 0, or -1 with a reason in err when a gain or the model cannot work (k = 0, kl dt >= 2). */
int dwell_gains_check(const dwell_gains *g, const lugre_params *p, double dt, char *err,
                      size_t errlen);

/* The three loops, each a pure function. */
double dwell_v_des(const dwell_gains *g, double e);
double dwell_f_des(const lugre_params *p, const dwell_gains *g, double v_des, double v);
double dwell_vp(const lugre_params *p, const dwell_gains *g, double f_des, double v, double l);

typedef struct dwell_station {
    double x;     /* target position [m] */
    double dwell; /* time to stay at rest there [s] */
} dwell_station;

/* What happened at one station. Times are session times [s]. */
typedef struct dwell_result {
    int reached;        /* came to rest inside the band */
    double error;       /* x - target when the dwell began [m] */
    double error_end;   /* x - target when it ended (the relaxing spring may shift it) */
    double travel_time; /* from leaving the previous station to the start of the dwell */
    double rest_time;   /* time with |v| < v_stick during the dwell */
    double t_arrive, t_leave;
    unsigned breakaways; /* stick -> slip transitions on the way (1 = a clean move) */
} dwell_result;

typedef enum dwell_phase { DWELL_TRAVEL = 0, DWELL_HOLD = 1, DWELL_DONE = 2 } dwell_phase;

typedef struct dwell_plan {
    lugre_params p;
    dwell_gains g;
    double v_stick;          /* the session's stick threshold */
    const dwell_station *st; /* borrowed, n entries */
    dwell_result *res;       /* borrowed, n entries, filled as the stations go by */
    size_t n, i;             /* stations, current one */
    dwell_phase phase;
    double t_phase; /* start of the current phase */
    double t_calm;  /* start of the current rest inside the band, NAN when none */
    double boost;   /* breakaway ramp [N] */
    double t_prev;  /* time of the previous sample, NAN before the first */
    int resting;    /* |v| < v_stick at the previous sample */
} dwell_plan;

void dwell_plan_init(dwell_plan *d, const lugre_params *p, const dwell_gains *g,
                     const dwell_station *st, dwell_result *res, size_t n);
/* Takes the sample m, decides the inputs for the next step (vp; u = 0). Returns 1 once every
 * station's dwell is over (the spring is then being relaxed), 0 before. */
int dwell_plan_step(dwell_plan *d, const ctl_meas *m, lugre_inputs *out);

#endif
