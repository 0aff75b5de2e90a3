/* friction.c: the friction laws as const ops tables. Each gives F and z' at (v, z) with the
 * partial derivatives that the plant's analytic Jacobian needs. sgn(0) = 0 throughout. */
#include <math.h>

#include "lugre/sim.h"

static double s_sgn(double v)
{
    return (v > 0) - (v < 0);
}

double lugre_g(const lugre_params *p, double v)
{
    return p->Fc + (p->Fs - p->Fc) * exp(-pow(fabs(v / p->vs), p->alpha));
}

/* |v| g'(v), finite at v = 0 for every alpha > 0 (g' alone is not when alpha < 1). */
static double s_absv_dg(const lugre_params *p, double v)
{
    double r = pow(fabs(v / p->vs), p->alpha);
    return -(p->Fs - p->Fc) * exp(-r) * p->alpha * r * s_sgn(v);
}

/* sigma1(v) and its derivative: the velocity-dependent micro damping, constant when vd = 0. */
static double s_sigma1(const lugre_params *p, double v, double *dsig)
{
    if (p->vd <= 0) {
        *dsig = 0;
        return p->sigma1;
    }
    double s = p->sigma1 * exp(-(v / p->vd) * (v / p->vd));
    *dsig = -2.0 * v / (p->vd * p->vd) * s;
    return s;
}

/* The LuGre structure with a given g (Dahl: g = Fc):
 *   h = sigma0 |v| / g,  z' = v - h z,  F = sigma0 z + sigma1(v) z' + sigma2 v.
 * The value alone is what the right-hand side needs; the partials only the Jacobian. */
static void s_bristle_value(const lugre_params *p, double v, double z, double g, double *F,
                            double *zdot)
{
    double dsig;
    double sig1 = s_sigma1(p, v, &dsig);
    *zdot = v - p->sigma0 * fabs(v) / g * z;
    *F = p->sigma0 * z + sig1 * *zdot + p->sigma2 * v;
}

static void s_bristle(const lugre_params *p, double v, double z, double g, double absv_dg,
                      lugre_friction_eval *o)
{
    s_bristle_value(p, v, z, g, &o->F, &o->zdot);
    double h = p->sigma0 * fabs(v) / g;
    double dh_dv = p->sigma0 * (s_sgn(v) * g - absv_dg) / (g * g);
    double dsig;
    double sig1 = s_sigma1(p, v, &dsig);
    o->dzdot_dv = 1.0 - z * dh_dv;
    o->dzdot_dz = -h;
    o->dF_dv = dsig * o->zdot + sig1 * o->dzdot_dv + p->sigma2;
    o->dF_dz = p->sigma0 + sig1 * o->dzdot_dz;
}

static void s_lugre_value(const lugre_params *p, double v, double z, double *F, double *zdot)
{
    s_bristle_value(p, v, z, lugre_g(p, v), F, zdot);
}

static void s_dahl_value(const lugre_params *p, double v, double z, double *F, double *zdot)
{
    s_bristle_value(p, v, z, p->Fc, F, zdot);
}

static void s_lugre_eval(const lugre_params *p, double v, double z, lugre_friction_eval *o)
{
    s_bristle(p, v, z, lugre_g(p, v), s_absv_dg(p, v), o);
}

static double s_lugre_fss(const lugre_params *p, double v)
{
    return lugre_g(p, v) * s_sgn(v) + p->sigma2 * v;
}

static void s_dahl_eval(const lugre_params *p, double v, double z, lugre_friction_eval *o)
{
    s_bristle(p, v, z, p->Fc, 0.0, o);
}

static double s_dahl_fss(const lugre_params *p, double v)
{
    return p->Fc * s_sgn(v) + p->sigma2 * v;
}

/* Static map F = g(v) sgn(v) + sigma2 v with sgn regularised as tanh(v / v_reg): a
 * regularised static law cannot hold a stick against a force (it creeps), by construction. */
static void s_static_value(const lugre_params *p, double v, double z, double *F, double *zdot)
{
    (void)z;
    *F = lugre_g(p, v) * tanh(v / p->v_reg) + p->sigma2 * v;
    *zdot = 0;
}

static void s_static_eval(const lugre_params *p, double v, double z, lugre_friction_eval *o)
{
    (void)z;
    double g = lugre_g(p, v);
    double th = tanh(v / p->v_reg);
    double dg = v != 0 ? s_absv_dg(p, v) / fabs(v) : 0.0;
    o->F = g * th + p->sigma2 * v;
    o->dF_dv = dg * th + g * (1.0 - th * th) / p->v_reg + p->sigma2;
    o->dF_dz = 0;
    o->zdot = 0;
    o->dzdot_dv = 0;
    o->dzdot_dz = 0;
}

static const lugre_law_ops s_laws[LUGRE_LAW_COUNT] = {
    [LUGRE_LAW_LUGRE] = {.name = "lugre",
                         .doc = "LuGre: bristle state z, Stribeck curve g(v) (eq. 1, 2, 5)",
                         .has_state = 1,
                         .eval = s_lugre_eval,
                         .value = s_lugre_value,
                         .fss = s_lugre_fss},
    [LUGRE_LAW_DAHL] = {.name = "dahl",
                        .doc = "Dahl: LuGre with g(v) = Fc, no Stribeck effect (eq. 3)",
                        .has_state = 1,
                        .eval = s_dahl_eval,
                        .value = s_dahl_value,
                        .fss = s_dahl_fss},
    [LUGRE_LAW_STATIC] = {.name = "static",
                          .doc = "Coulomb + viscous + Stribeck static map (eq. 4)",
                          .has_state = 0,
                          .eval = s_static_eval,
                          .value = s_static_value,
                          .fss = s_lugre_fss},
};

const lugre_law_ops *lugre_law(lugre_law_id id)
{
    return (id >= 0 && id < LUGRE_LAW_COUNT) ? &s_laws[id] : NULL;
}
