/* clock.h: the daemon's two clocks, one place: monotonic for deadlines and budgets, wall for
 * the times a client sees (created, last used). */
#ifndef LUGRE_SERVER_CLOCK_H
#define LUGRE_SERVER_CLOCK_H

#include <stdint.h>

double lugre_mono_ms(void);   /* CLOCK_MONOTONIC [ms] */
uint64_t lugre_wall_ms(void); /* CLOCK_REALTIME [ms since the epoch] */

#endif
