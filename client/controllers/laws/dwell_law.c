/* dwell_law.c: see dwell_law.h. */
#include <math.h>
#include <stdio.h>

#include "dwell_law.h"

#define S_TAU_F 0.1 /* [s] time in which vp_max takes the spring force from 0 to Fs */

/* Defaults, all scaled from the model so that one set works on paper-fig4 and canudas1995:
 * - kl = min(0.5/dt, 5/tau_f): the spring loop settles in a few samples (kl dt must stay
 *   below 1: with the zero-order hold l follows l_des by the factor 1 - kl dt per step), but
 *   no faster than vp_max allows: past 5/tau_f a change of F_des by Fs/5 already saturates vp
 *   and the loops turn bang-bang (seen at dt = 2 ms: the capsule hunted around a station);
 * - kv = kl/5 and kx = kv/2: each loop slower than the one inside it (kx = kv/4 was tried:
 *   the approach then crawls through the Stribeck region and stops short, twice as far off);
 * - v_max = 10 vs: well clear of the Stribeck region, where friction falls with speed and a
 *   velocity loop has to fight a negative damping of up to (Fs - Fc)/vs;
 * - a_brake = Fc/m: the deceleration that friction alone gives with a relaxed spring;
 * - vp_max = Fs/(k tau_f), tau_f = 0.1 s: the pulling end can take the spring from relaxed
 *   to the stiction force in 0.1 s (the spring is soft: 2.9 m of elongation in paper-fig4);
 * - tol = max(v_max dt, 4 Fs/sigma0): a capsule at full speed covers v_max dt between two
 *   decisions, and at rest the bristles give way by up to Fs/sigma0 (presliding), which the
 *   relaxing spring partly undoes while the capsule dwells: the band must be wider than both;
 * - settle = max(5 dt, vs/a_brake): a reversal of v crosses the stick band |v| < vs/2 in
 *   vs/a at deceleration a, and must not pass for an arrival. */
void dwell_gains_default(dwell_gains *g, const lugre_params *p, double dt)
{
    g->kl = fmin(0.5 / dt, 5.0 / S_TAU_F);
    g->kv = g->kl / 5.0;
    g->kx = g->kv / 2.0;
    g->v_max = 10.0 * p->vs;
    g->a_brake = p->Fc / p->m;
    g->vp_max = p->k > 0 ? p->Fs / (p->k * S_TAU_F) : 0;
    g->tol = fmax(g->v_max * dt, 4.0 * p->Fs / p->sigma0);
    g->settle = fmax(5.0 * dt, p->vs / g->a_brake);
    g->boost = p->Fs;
}

int dwell_gains_check(const dwell_gains *g, const lugre_params *p, double dt, char *err,
                      size_t errlen)
{
    if (!(p->k > 0)) {
        snprintf(err, errlen,
                 "the spring stiffness k = %g: with no spring vp cannot move the "
                 "capsule",
                 p->k);
        return -1;
    }
    const struct {
        const char *name;
        double v;
    } pos[] = {{"kx", g->kx},           {"kv", g->kv},         {"kl", g->kl},  {"v-max", g->v_max},
               {"a-brake", g->a_brake}, {"vp-max", g->vp_max}, {"tol", g->tol}};
    for (size_t i = 0; i < sizeof pos / sizeof pos[0]; i++)
        if (!(pos[i].v > 0) || !isfinite(pos[i].v)) {
            snprintf(err, errlen, "%s = %g must be a finite number > 0", pos[i].name, pos[i].v);
            return -1;
        }
    if (!(g->settle >= 0) || !(g->boost >= 0)) {
        snprintf(err, errlen, "settle and boost must be >= 0");
        return -1;
    }
    /* sampled, the spring loop multiplies the elongation error by 1 - kl dt per step */
    if (!(g->kl * dt < 2)) {
        snprintf(err, errlen,
                 "kl = %g with dt = %g: kl dt must be below 2 (below 1 to settle "
                 "without ringing), or the spring loop is unstable",
                 g->kl, dt);
        return -1;
    }
    return 0;
}

double dwell_v_des(const dwell_gains *g, double e)
{
    double a = fabs(e);
    if (a < 0.5 * g->tol) /* inside the band: stop and let friction hold it */
        return 0;
    double v = fmin(g->v_max, fmin(g->kx * a, sqrt(2.0 * g->a_brake * a)));
    return ctl_sgn(e) * v;
}

double dwell_f_des(const lugre_params *p, const dwell_gains *g, double v_des, double v)
{
    double ff = v_des != 0 ? ctl_g(p, v) * ctl_sgn(v_des) + p->sigma2 * v_des : 0;
    return ff + p->m * g->kv * (v_des - v);
}

double dwell_vp(const lugre_params *p, const dwell_gains *g, double f_des, double v, double l)
{
    return ctl_sat(v + g->kl * (f_des / p->k - l), g->vp_max);
}

void dwell_plan_init(dwell_plan *d, const lugre_params *p, const dwell_gains *g,
                     const dwell_station *st, dwell_result *res, size_t n)
{
    d->p = *p;
    d->g = *g;
    d->v_stick = lugre_stick_threshold(p);
    d->st = st;
    d->res = res;
    d->n = n;
    d->i = 0;
    d->phase = n ? DWELL_TRAVEL : DWELL_DONE;
    d->t_phase = NAN;
    d->t_calm = NAN;
    d->boost = 0;
    d->t_prev = NAN;
    d->resting = 1;
    for (size_t k = 0; k < n; k++)
        res[k] = (dwell_result){0, NAN, NAN, NAN, 0, NAN, NAN, 0};
}

/* Travel: the cascade, and the arrival test (at rest inside the band for `settle`). */
static double s_travel(dwell_plan *d, const ctl_meas *m, double h, int resting)
{
    const dwell_station *s = &d->st[d->i];
    dwell_result *r = &d->res[d->i];
    double e = s->x - m->x;
    int in_band = fabs(e) <= d->g.tol;
    if (resting && in_band) {
        if (isnan(d->t_calm))
            d->t_calm = m->t;
        if (m->t - d->t_calm >= d->g.settle - 1e-12) {
            r->reached = 1;
            r->error = -e;
            r->t_arrive = m->t;
            r->travel_time = m->t - d->t_phase;
            d->phase = DWELL_HOLD;
            d->t_phase = m->t;
            d->boost = 0;
            return dwell_vp(&d->p, &d->g, 0, m->v, m->l);
        }
    } else {
        d->t_calm = NAN;
    }
    /* stuck outside the band although the feedforward asks for Fs: the model is off */
    if (resting && !in_band && h > 0)
        d->boost = ctl_sat(d->boost + ctl_sgn(e) * d->g.boost * h, d->p.Fs);
    else if (!resting)
        d->boost = 0;
    double v_des = dwell_v_des(&d->g, e);
    double f = dwell_f_des(&d->p, &d->g, v_des, m->v) + (in_band ? 0 : d->boost);
    return dwell_vp(&d->p, &d->g, f, m->v, m->l);
}

/* Hold: relax the spring, count the time at rest, leave when the dwell is over. */
static double s_hold(dwell_plan *d, const ctl_meas *m, double h, int resting)
{
    const dwell_station *s = &d->st[d->i];
    dwell_result *r = &d->res[d->i];
    if (resting)
        r->rest_time += h;
    if (m->t - d->t_phase >= s->dwell - 1e-9) {
        r->error_end = m->x - s->x;
        r->t_leave = m->t;
        d->i++;
        d->phase = d->i < d->n ? DWELL_TRAVEL : DWELL_DONE;
        d->t_phase = m->t;
        d->t_calm = NAN;
    }
    return dwell_vp(&d->p, &d->g, 0, m->v, m->l);
}

int dwell_plan_step(dwell_plan *d, const ctl_meas *m, lugre_inputs *out)
{
    double h = isnan(d->t_prev) ? 0 : m->t - d->t_prev;
    if (isnan(d->t_phase))
        d->t_phase = m->t;
    d->t_prev = m->t;
    int resting = fabs(m->v) < d->v_stick;
    if (d->phase == DWELL_TRAVEL && d->resting && !resting)
        d->res[d->i].breakaways++;
    d->resting = resting;
    out->u = 0;
    if (d->phase == DWELL_TRAVEL)
        out->vp = s_travel(d, m, h, resting);
    else if (d->phase == DWELL_HOLD)
        out->vp = s_hold(d, m, h, resting);
    else
        out->vp = dwell_vp(&d->p, &d->g, 0, m->v, m->l);
    return d->phase == DWELL_DONE;
}
