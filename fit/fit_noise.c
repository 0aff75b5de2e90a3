/* fit_noise.c: the noise of a measured column, estimated from the data alone (the default
 * weights of a fit). For white noise of SD s, the deviation of sample i from the straight line
 * through samples i-1 and i+1, d_i = y_i - (b y_{i-1} + a y_{i+1}) with a + b = 1 the
 * interpolation weights, has SD s sqrt(1 + a^2 + b^2); a smooth signal adds only its
 * curvature over two sample intervals. The median absolute deviation makes the few samples
 * around a breakaway (where v jumps) outliers rather than noise. */
#include <math.h>
#include <stdlib.h>

#include "fit.h"

static int s_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

double lugri_noise_estimate(const double *t, const double *y, size_t n)
{
    if (n < 3)
        return 0.0;
    double *d = malloc((n - 2) * sizeof *d);
    if (!d)
        return 0.0;
    for (size_t i = 1; i + 1 < n; i++) {
        double h = t[i + 1] - t[i - 1];
        double a = (t[i] - t[i - 1]) / h; /* weight of y[i+1] */
        double b = 1.0 - a;
        double dev = y[i] - (b * y[i - 1] + a * y[i + 1]);
        d[i - 1] = fabs(dev) / sqrt(1.0 + a * a + b * b);
    }
    qsort(d, n - 2, sizeof *d, s_cmp);
    size_t m = n - 2;
    double med = m % 2 ? d[m / 2] : 0.5 * (d[m / 2 - 1] + d[m / 2]);
    free(d);
    /* |N(0, s)| has median 0.6745 s */
    return med / 0.6744897501960817;
}
