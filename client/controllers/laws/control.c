/* control.c: see control.h. */
#include <math.h>

#include "control.h"

double ctl_sat(double a, double lim)
{
    return a > lim ? lim : a < -lim ? -lim : a;
}

double ctl_sgn(double a)
{
    return (a > 0) - (a < 0);
}

double ctl_g(const lugre_params *p, double v)
{
    return p->law == LUGRE_LAW_DAHL ? p->Fc : lugre_g(p, v);
}

double ctl_sigma1(const lugre_params *p, double v)
{
    return p->vd > 0 ? p->sigma1 * exp(-(v / p->vd) * (v / p->vd)) : p->sigma1;
}
