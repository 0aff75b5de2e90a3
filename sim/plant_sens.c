/* plant_sens.c: analytic derivatives of the plant's right-hand side and of the friction force
 * with respect to the parameters (times the parameter: d/d log p). With g(v) = Fc + (Fs - Fc) e,
 * e = exp(-r), r = |v/vs|^alpha:
 *   dg/dFc = 1 - e, dg/dFs = e, dg/dvs = (Fs - Fc) e r alpha / vs,
 *   dg/dalpha = -(Fs - Fc) e r ln|v/vs|  (0 at v = 0, where r ln r -> 0),
 *   z' = v - sigma0 |v| z / g:  dz'/dg = sigma0 |v| z / g^2,  dz'/dsigma0 = -|v| z / g,
 *   F = sigma0 z + sigma1(v) z' + sigma2 v,  v' = (k l - F + u) / m.
 * The Dahl law is the same with g = Fc. tests/test_fit_sens.c checks every one against
 * central differences. */
#include <math.h>
#include <string.h>

#include "plant_sens.h"

static const struct {
    const char *name;
    size_t offset;
} s_params[LUGRI_SP_COUNT] = {
    [LUGRI_SP_M] = {"m", offsetof(lugre_params, m)},
    [LUGRI_SP_K] = {"k", offsetof(lugre_params, k)},
    [LUGRI_SP_SIGMA0] = {"sigma0", offsetof(lugre_params, sigma0)},
    [LUGRI_SP_SIGMA1] = {"sigma1", offsetof(lugre_params, sigma1)},
    [LUGRI_SP_SIGMA2] = {"sigma2", offsetof(lugre_params, sigma2)},
    [LUGRI_SP_FC] = {"Fc", offsetof(lugre_params, Fc)},
    [LUGRI_SP_FS] = {"Fs", offsetof(lugre_params, Fs)},
    [LUGRI_SP_VS] = {"vs", offsetof(lugre_params, vs)},
    [LUGRI_SP_ALPHA] = {"alpha", offsetof(lugre_params, alpha)},
    [LUGRI_SP_VD] = {"vd", offsetof(lugre_params, vd)},
};

int lugri_sens_param_find(const char *name)
{
    for (int i = 0; name && i < LUGRI_SP_COUNT; i++)
        if (strcmp(name, s_params[i].name) == 0)
            return i;
    return -1;
}

const char *lugri_sens_param_name(lugri_sens_param which)
{
    return (which >= 0 && which < LUGRI_SP_COUNT) ? s_params[which].name : "?";
}

double lugri_sens_param_get(const lugre_params *p, lugri_sens_param which)
{
    double v;
    memcpy(&v, (const char *)p + s_params[which].offset, sizeof v);
    return v;
}

void lugri_sens_param_set(lugre_params *p, lugri_sens_param which, double value)
{
    memcpy((char *)p + s_params[which].offset, &value, sizeof value);
}

/* p dg/dp at v */
static double s_dg(const lugre_params *p, double v, lugri_sens_param w)
{
    if (p->law == LUGRE_LAW_DAHL)
        return w == LUGRI_SP_FC ? p->Fc : 0.0;
    double a = fabs(v / p->vs);
    double r = pow(a, p->alpha);
    double e = exp(-r);
    switch (w) {
    case LUGRI_SP_FC:
        return p->Fc * (1.0 - e);
    case LUGRI_SP_FS:
        return p->Fs * e;
    case LUGRI_SP_VS:
        return (p->Fs - p->Fc) * e * r * p->alpha;
    case LUGRI_SP_ALPHA:
        return a > 0 ? -(p->Fs - p->Fc) * e * r * log(a) * p->alpha : 0.0;
    default:
        return 0.0;
    }
}

/* sigma1(v) and p dsigma1(v)/dp */
static double s_sig1(const lugre_params *p, double v, lugri_sens_param w, double *dsig)
{
    double wv = p->vd > 0 ? exp(-(v / p->vd) * (v / p->vd)) : 1.0;
    double s = p->sigma1 * wv;
    *dsig = w == LUGRI_SP_SIGMA1            ? s
            : w == LUGRI_SP_VD && p->vd > 0 ? s * 2.0 * (v / p->vd) * (v / p->vd)
                                            : 0.0;
    return s;
}

/* p dz'/dp and p dF/dp at fixed (v, z); *zdot and *F receive the values */
static void s_bristle_dp(const lugre_params *p, double v, double z, lugri_sens_param w,
                         double *dzdot, double *dF)
{
    double g = p->law == LUGRE_LAW_DAHL ? p->Fc : lugre_g(p, v);
    double zdot = v - p->sigma0 * fabs(v) / g * z;
    double dz = p->sigma0 * fabs(v) * z / (g * g) * s_dg(p, v, w);
    if (w == LUGRI_SP_SIGMA0)
        dz += -fabs(v) * z / g * p->sigma0;
    double dsig;
    double sig1 = s_sig1(p, v, w, &dsig);
    double df = dsig * zdot + sig1 * dz;
    if (w == LUGRI_SP_SIGMA0)
        df += p->sigma0 * z;
    if (w == LUGRI_SP_SIGMA2)
        df += p->sigma2 * v;
    *dzdot = dz;
    *dF = df;
}

double lugri_plant_force_dlogp(const lugre_params *p, const double y[LUGRE_NSTATE],
                               lugri_sens_param which)
{
    if (p->law == LUGRE_LAW_STATIC)
        return 0.0;
    double dz, dF;
    s_bristle_dp(p, y[LUGRE_IV], y[LUGRE_IZ], which, &dz, &dF);
    return dF;
}

void lugri_plant_dfdlogp(const lugre_params *p, const lugre_inputs *in,
                         const double y[LUGRE_NSTATE], lugri_sens_param which,
                         double dfdp[LUGRE_NSTATE])
{
    for (int i = 0; i < LUGRE_NSTATE; i++)
        dfdp[i] = 0.0;
    if (p->law == LUGRE_LAW_STATIC)
        return;
    double dz, dF;
    s_bristle_dp(p, y[LUGRE_IV], y[LUGRE_IZ], which, &dz, &dF);
    double dv = -dF / p->m;
    if (which == LUGRI_SP_K)
        dv += y[LUGRE_IL] * p->k / p->m;
    if (which == LUGRI_SP_M) {
        double F, zdot;
        lugre_law(p->law)->value(p, y[LUGRE_IV], y[LUGRE_IZ], &F, &zdot);
        dv = -(p->k * y[LUGRE_IL] - F + in->u) / p->m; /* p d/dp of (.)/m */
    }
    dfdp[LUGRE_IV] = dv;
    dfdp[LUGRE_IZ] = dz;
}
