/* stats.h: order statistics of a sample (latencies, lags). */
#ifndef LUGRI_CTL_STATS_H
#define LUGRI_CTL_STATS_H

#include <stddef.h>

/* The q-quantile (0 <= q <= 1) of x[0..n-1] by the nearest-rank rule: the smallest value
 * with at least q n values at or below it. Sorts x in place. NAN when n = 0. */
double ctl_quantile(double *x, size_t n, double q);

#endif
