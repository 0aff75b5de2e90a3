/* clock.h: the daemon's two clocks, one place: monotonic for deadlines and budgets, wall for
 * the times a client sees (created, last used). */
#ifndef LUGRI_SERVER_CLOCK_H
#define LUGRI_SERVER_CLOCK_H

#include <stdint.h>

double lugri_mono_ms(void);   /* CLOCK_MONOTONIC [ms] */
int64_t lugri_mono_ns(void);  /* the same clock [ns] */
uint64_t lugri_wall_ms(void); /* CLOCK_REALTIME [ms since the epoch] */

#endif
