/* observer.c: see observer.h.
 *
 * Discretisation: over a sample interval z_hat' = w - a z_hat with w = vbar - L e and
 * a = sigma0 |vbar| / g(vbar), vbar the mean velocity (x_n - x_{n-1}) / h, held constant; it
 * is integrated exactly, z_hat -> z_ss + (z_hat - z_ss) exp(-a h). Why exactly: while
 * slipping a reaches sigma0 |v| / Fc, 1e4 /s in canudas1995, and forward Euler would need
 * h < 2e-4 s; and why vbar: while sticking z' ~ v, so z_hat then integrates the measured
 * displacement itself, and the presliding deflection is estimated without a drift. */
#include <math.h>

#include "observer.h"

void lugri_observer_init(lugri_observer *o, const lugre_params *p, double L, double z0)
{
    o->p = *p;
    o->L = L;
    o->z_hat = z0;
    o->x_prev = NAN;
}

static double s_rate(const lugre_params *p, double v)
{
    return p->sigma0 * fabs(v) / ctl_g(p, v);
}

double lugri_observer_force(const lugri_observer *o, double v, double e)
{
    const lugre_params *p = &o->p;
    double zdot = v - s_rate(p, v) * o->z_hat - o->L * e;
    return p->sigma0 * o->z_hat + ctl_sigma1(p, v) * zdot + p->sigma2 * v;
}

double lugri_observer_update(lugri_observer *o, double x, double v, double e, double h)
{
    if (!isnan(o->x_prev) && h > 0) {
        double vbar = (x - o->x_prev) / h;
        double w = vbar - o->L * e;
        double a = s_rate(&o->p, vbar);
        double ah = a * h;
        if (ah > 1e-8) {
            double zss = w / a;
            o->z_hat = zss + (o->z_hat - zss) * exp(-ah);
        } else {
            o->z_hat += h * (w - a * o->z_hat);
        }
    }
    o->x_prev = x;
    return lugri_observer_force(o, v, e);
}
