/* bridge_decimate.c: at most --max-rate samples per simulated second per channel, so a
 * 10 kHz session does not flood a browser. Counted in simulated time, the samples kept do not
 * depend on how fast the session runs or how its steps were batched; at a real-time factor
 * of 1 that is the same rate in wall time. What is dropped here is on purpose, never "lost". */
#include "bridge_internal.h"

void bridge_decimator_init(bridge_decimator *d, double max_rate)
{
    d->min_dt = max_rate > 0 ? 1.0 / max_rate : 0;
    d->next_t = 0;
    d->started = 0;
}

int bridge_decimator_keep(bridge_decimator *d, double t)
{
    /* a relative slack keeps a session whose dt equals 1 / max_rate at every sample despite
     * the rounding of t */
    double slack = d->min_dt * 1e-6;
    if (d->min_dt == 0 || !d->started || t + slack >= d->next_t || t < d->next_t - 2 * d->min_dt) {
        d->started = 1;
        d->next_t = t + d->min_dt;
        return 1;
    }
    return 0;
}
