/* log_limit.c: see log_limit.h. */
#include "log_limit.h"

void lugri_log_limit_init(lugri_log_limit *l, double every_ms)
{
    *l = (lugri_log_limit){.every_ms = every_ms};
}

int lugri_log_limit_fail(lugri_log_limit *l, double now_ms, uint64_t *unlogged)
{
    l->failing = 1;
    l->unlogged++;
    if (l->logged_ms > 0 && now_ms - l->logged_ms < l->every_ms)
        return 0;
    l->logged_ms = now_ms > 0 ? now_ms : 1e-3; /* 0 means "none": a clock at 0 is still a line */
    *unlogged = l->unlogged - 1;
    l->unlogged = 0;
    return 1;
}

void lugri_log_limit_mark(lugri_log_limit *l)
{
    l->failing = 1;
}

int lugri_log_limit_ok(lugri_log_limit *l, uint64_t *unlogged)
{
    l->logged_ms = 0;
    if (!l->failing)
        return 0;
    l->failing = 0;
    if (unlogged)
        *unlogged = l->unlogged;
    l->unlogged = 0;
    return 1;
}

int lugri_log_limit_due(lugri_log_limit *l, double now_ms, uint64_t *unlogged)
{
    if (!l->unlogged || l->logged_ms <= 0 || now_ms - l->logged_ms < l->every_ms)
        return 0;
    l->logged_ms = now_ms > 0 ? now_ms : 1e-3;
    *unlogged = l->unlogged;
    l->unlogged = 0;
    return 1;
}
