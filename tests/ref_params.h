/* ref_params.h: the paper's Figure 4 and the Canudas de Wit et al. (1995) parameter sets,
 * written out by hand for the core's tests, so that no test takes its reference from the
 * preset table it checks. */
#ifndef LUGRI_TEST_REF_PARAMS_H
#define LUGRI_TEST_REF_PARAMS_H

#include <math.h>
#include <string.h>

#include "lugre/sim.h"

static inline lugre_params ref_paper(lugre_law_id law)
{
    lugre_params p;
    memset(&p, 0, sizeof p);
    p.law = law;
    p.m = 1.0;
    p.k = 2.0;
    p.sigma0 = 2900.0;
    p.sigma1 = 107.0;
    p.sigma2 = 0.0;
    p.Fc = 2.94;
    p.Fs = 5.88;
    p.vs = 0.1;
    p.alpha = 1.0;
    p.vd = 0.0;
    p.v_stick = 0.0;
    p.v_reg = 1e-3;
    return p;
}

static inline lugre_params ref_canudas(lugre_law_id law)
{
    lugre_params p = ref_paper(law);
    p.sigma0 = 1e5;
    p.sigma1 = sqrt(1e5);
    p.sigma2 = 0.4;
    p.Fc = 1.0;
    p.Fs = 1.5;
    p.vs = 0.001;
    p.alpha = 2.0;
    return p;
}

#endif
