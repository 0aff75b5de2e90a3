/* position_law.c: see position_law.h. */
#include <math.h>

#include "position_law.h"

/* kd = 3 m w, kp = 3 m w^2, ki = m w^3 put the three closed-loop poles of
 * m s^3 + kd s^2 + kp s + ki at -w. With the set-point weight b = 0 (proportional and
 * derivative act on x, only the integral on e) the reference reaches x through no zero, so
 * the bare mass does not overshoot: the reversals and the hunting that do show up come from
 * the friction. (b = 1 puts a zero at -ki/kp = -w/3: 2.5 cm of overshoot on a 0.1 m step in
 * canudas1995, a reversal even with perfect compensation.)
 * L = w/70: while slipping the correction biases the estimate by about L e g(v)/|v| (z_hat
 * settles at (v - L e)/(sigma0 |v|/g)), and on the approach |v| is about w |e|/3, so the bias
 * is about 3 L/w = 4 % of g. L = w was tried: 1.2 N of bias at the first stop in
 * canudas1995, the loop then broke away again ten times before it settled; L = 0 works too
 * but leaves nothing to pull z_hat back after a model error. */
void position_gains_default(position_gains *g, const lugre_params *p, double omega)
{
    g->kd = 3.0 * p->m * omega;
    g->kp = 3.0 * p->m * omega * omega;
    g->ki = p->m * omega * omega * omega;
    g->b = 0;
    g->L = omega / 70.0;
    g->band = 1e-3;
}

void position_law_init(position_law *c, const lugre_params *p, const position_gains *g,
                       double target, int compensation)
{
    c->p = *p;
    c->g = *g;
    c->target = target;
    c->compensation = compensation;
    lugri_observer_init(&c->obs, p, g->L, 0);
    c->integ = 0;
    c->t_prev = NAN;
    c->t0 = NAN;
    c->t_settled = NAN;
    c->f_hat = 0;
    c->e = NAN;
}

void position_law_step(position_law *c, const ctl_meas *m, lugre_inputs *out)
{
    double h = isnan(c->t_prev) ? 0 : m->t - c->t_prev;
    if (isnan(c->t0))
        c->t0 = m->t;
    c->t_prev = m->t;
    double e = c->target - m->x;
    c->e = e;
    c->integ += e * h;
    if (fabs(e) <= c->g.band) {
        if (isnan(c->t_settled))
            c->t_settled = m->t;
    } else {
        c->t_settled = NAN;
    }
    double u =
        c->g.kp * (c->g.b * c->target - m->x) + c->g.ki * c->integ - c->g.kd * m->v - c->p.k * m->l;
    /* the observer's e is x - x_target, the opposite sign of the PID's */
    double f_hat = lugri_observer_update(&c->obs, m->x, m->v, -e, h);
    c->f_hat = c->compensation ? f_hat : 0;
    out->u = u + c->f_hat;
    out->vp = 0;
}

double position_law_settling_time(const position_law *c)
{
    return isnan(c->t_settled) ? NAN : c->t_settled - c->t0;
}
