/* monitor_series.c: the plots' scrolling window. A ring of points thinned to at most two per
 * (window / cap) of simulated time, so a fine dt or a fast real-time factor never makes the
 * window shorter than asked for a fixed memory. */
#include <stdlib.h>
#include <string.h>

#include "monitor.h"

int mon_series_init(mon_series *s, size_t cap, double window)
{
    memset(s, 0, sizeof *s);
    s->p = calloc(cap, sizeof *s->p);
    if (!s->p)
        return LUGRE_ENOMEM;
    s->cap = cap;
    s->window = window;
    s->min_dt = window / (double)(cap / 2);
    return LUGRE_OK;
}

void mon_series_free(mon_series *s)
{
    free(s->p);
    memset(s, 0, sizeof *s);
}

const mon_point *mon_series_at(const mon_series *s, size_t i)
{
    return &s->p[(s->head + i) % s->cap];
}

void mon_series_push(mon_series *s, const lugre_sample *x)
{
    if (!s->p)
        return;
    if (s->n) {
        const mon_point *last = mon_series_at(s, s->n - 1);
        if (x->t < last->t) { /* reset or restore: a new run */
            s->head = 0;
            s->n = 0;
        } else if (x->t - last->t < s->min_dt) {
            return;
        }
    }
    mon_point p = {x->t, x->v, x->F, x->l};
    if (s->n < s->cap) {
        s->p[(s->head + s->n) % s->cap] = p;
        s->n++;
    } else {
        s->p[s->head] = p;
        s->head = (s->head + 1) % s->cap;
    }
}
