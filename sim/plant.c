/* plant.c: the stick-slip plant of the paper's Figure 3, eq. 6-8, with state y = (x, l, v, z):
 *
 *   x' = v,  l' = vp - v,  v' = (k l - F + u) / m,  z' = z'(v, z) of the friction law.
 *
 * Where the paper is garbled, this file follows the model, not the print:
 * - eq. 6 reads "l = vp - v"; the elongation's *rate* is vp - v (l' = vp - v).
 * - eq. 9 reads F = sigma1 v + f(v) + [sigma0 - sigma1 h(v)], which drops the state: substituting
 *   eq. 8 into eq. 2 gives F = sigma1 v + f(v) + [sigma0 - sigma1 h(v)] z.
 * - eq. 10 (the Jacobian in l, v, z) has the sign of f'(v) flipped in its middle entry: the
 *   correct entry is -(sigma1 (1 - z h'(v)) + f'(v)) / m, as lugre_plant_jac() computes.
 * - eq. 12 drops the s^2 term: det(sI - J) of eq. 11 is
 *   s^3 + (sigma1 + sigma2)/m s^2 + (sigma0 + k)/m s  (see lugre_charpoly_origin()).
 * - the second "eq. 10" (steady state) writes sigma0 g(v) sgn(v) and |z|/vs; the steady state
 *   z = g(v) sgn(v) / sigma0 gives Fss = g(v) sgn(v) + sigma2 v with g of eq. 5 in |v/vs|.
 */
#include <math.h>

#include "lugre/sim.h"

void lugre_state_to_array(const lugre_state *s, double y[LUGRE_NSTATE])
{
    y[LUGRE_IX] = s->x;
    y[LUGRE_IL] = s->l;
    y[LUGRE_IV] = s->v;
    y[LUGRE_IZ] = s->z;
}

void lugre_state_from_array(const double y[LUGRE_NSTATE], lugre_state *s)
{
    s->x = y[LUGRE_IX];
    s->l = y[LUGRE_IL];
    s->v = y[LUGRE_IV];
    s->z = y[LUGRE_IZ];
}

int lugre_plant_rhs(const lugre_params *p, const lugre_inputs *in, const double y[LUGRE_NSTATE],
                    double ydot[LUGRE_NSTATE])
{
    const lugre_law_ops *law = lugre_law(p->law);
    double F, zdot;
    double v = y[LUGRE_IV];
    law->value(p, v, y[LUGRE_IZ], &F, &zdot);
    ydot[LUGRE_IX] = v;
    ydot[LUGRE_IL] = in->vp - v;
    ydot[LUGRE_IV] = (p->k * y[LUGRE_IL] - F + in->u) / p->m;
    ydot[LUGRE_IZ] = law->has_state ? zdot : 0.0;
    for (int i = 0; i < LUGRE_NSTATE; i++)
        if (!isfinite(ydot[i]))
            return 1; /* recoverable: the solver retries with a smaller step */
    return 0;
}

void lugre_plant_jac(const lugre_params *p, const lugre_inputs *in, const double y[LUGRE_NSTATE],
                     double J[LUGRE_NSTATE][LUGRE_NSTATE])
{
    (void)in;
    const lugre_law_ops *law = lugre_law(p->law);
    lugre_friction_eval fe;
    law->eval(p, y[LUGRE_IV], y[LUGRE_IZ], &fe);
    for (int i = 0; i < LUGRE_NSTATE; i++)
        for (int j = 0; j < LUGRE_NSTATE; j++)
            J[i][j] = 0.0;
    J[LUGRE_IX][LUGRE_IV] = 1.0;
    J[LUGRE_IL][LUGRE_IV] = -1.0;
    J[LUGRE_IV][LUGRE_IL] = p->k / p->m;
    J[LUGRE_IV][LUGRE_IV] = -fe.dF_dv / p->m;
    J[LUGRE_IV][LUGRE_IZ] = -fe.dF_dz / p->m;
    if (law->has_state) {
        J[LUGRE_IZ][LUGRE_IV] = fe.dzdot_dv;
        J[LUGRE_IZ][LUGRE_IZ] = fe.dzdot_dz;
    }
}

void lugre_plant_outputs(const lugre_params *p, const lugre_inputs *in, const lugre_state *s,
                         lugre_outputs *out)
{
    const lugre_law_ops *law = lugre_law(p->law);
    double F, zdot;
    law->value(p, s->v, s->z, &F, &zdot);
    out->F = F;
    out->spring = p->k * s->l;
    out->zdot = law->has_state ? zdot : 0.0;
    out->accel = (out->spring - F + in->u) / p->m;
}
