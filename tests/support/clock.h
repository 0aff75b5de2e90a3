/* clock.h: the monotonic clock in seconds, and a sleep in seconds, for tests and benchmarks
 * (deadlines and pacing only: the tests assert no speed). */
#ifndef LUGRI_TEST_SUPPORT_CLOCK_H
#define LUGRI_TEST_SUPPORT_CLOCK_H

double now_s(void);     /* CLOCK_MONOTONIC, in seconds */
double now_ms(void);    /* the same, in milliseconds */
void sleep_s(double s); /* s >= 0, the whole of it even when a signal comes */
void sleep_ms(int ms);  /* sleep_s(ms / 1000.0) */

#endif
