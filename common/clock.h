/* clock.h: the one clock of every program, the daemon included: monotonic for deadlines,
 * budgets, pacing and progress; wall for the times a user sees (created, last used). */
#ifndef LUGRI_COMMON_CLOCK_H
#define LUGRI_COMMON_CLOCK_H

#include <stdint.h>

double lugri_mono_s(void);    /* CLOCK_MONOTONIC [s] */
double lugri_mono_ms(void);   /* the same clock [ms] */
int64_t lugri_mono_ns(void);  /* the same clock [ns] */
uint64_t lugri_wall_ms(void); /* CLOCK_REALTIME [ms since the epoch] */

#endif
