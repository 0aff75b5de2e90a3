/* clock.c: see clock.h. */
#include "clock.h"

#include <errno.h>
#include <time.h>

double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double now_ms(void)
{
    return 1e3 * now_s();
}

void sleep_s(double s)
{
    struct timespec ts = {(time_t)s, (long)((s - (double)(time_t)s) * 1e9)};
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) /* the rest, after a signal */
        ;
}

void sleep_ms(int ms)
{
    sleep_s(ms / 1000.0);
}
