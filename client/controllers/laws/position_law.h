/* position_law.h: the position controller's law, pure (no I/O). The capsule is moved by the
 * external force u with the pulling end at rest (vp = 0), so the spring is a load k l that
 * the controller reads from the state and cancels:
 *
 *   u = kp (b x_target - x) + ki int(e) - kd v  - k l  [+ F_hat]        e = x_target - x
 *
 * F_hat from the LuGre observer (observer.h) when compensation is on. Without it the PID
 * hunts: stuck off target the integral winds up until the force passes Fs, the capsule
 * breaks away, friction falls to about Fc, and the stored force throws it past the target
 * where it sticks again; with it the loop sees (nearly) a bare mass and settles.
 */
#ifndef LUGRI_POSITION_LAW_H
#define LUGRI_POSITION_LAW_H

#include "observer.h"

typedef struct position_gains {
    double kp;   /* [N/m] */
    double ki;   /* [N/(m s)] */
    double kd;   /* [N s/m] */
    double b;    /* set-point weight of the proportional term [-] */
    double L;    /* observer correction [1/s] */
    double band; /* settling band on |e| [m] */
} position_gains;

/* A PID tuned for the bare mass m with a triple pole at -omega (see position_law.c). */
void position_gains_default(position_gains *g, const lugre_params *p, double omega);

typedef struct position_law {
    lugre_params p;
    position_gains g;
    double target;
    int compensation; /* 1: add F_hat */
    lugri_observer obs;
    double integ;     /* int(e) dt [m s] */
    double t_prev;    /* NAN before the first sample */
    double t0;        /* time of the first sample */
    double t_settled; /* start of the current stay inside the band, NAN when outside */
    double f_hat;     /* last friction estimate [N] (0 when compensation is off) */
    double e;         /* last error [m] */
} position_law;

void position_law_init(position_law *c, const lugre_params *p, const position_gains *g,
                       double target, int compensation);
/* Takes the sample m and decides the inputs for the next step (u; vp = 0). */
void position_law_step(position_law *c, const ctl_meas *m, lugre_inputs *out);
/* Settling time: from the first sample to the start of the stay inside the band that lasts
 * to the latest sample; NAN when the latest sample is outside the band. */
double position_law_settling_time(const position_law *c);

#endif
