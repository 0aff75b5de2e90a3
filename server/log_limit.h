/* log_limit.h: a failure that repeats (a full disk refusing every file, every Create) is
 * logged the first time, then at most once per interval with the count of those in between,
 * so the log says what is wrong without a line per refusal; the first success after failures
 * can be said once. Time comes in as an argument (monotonic ms). Not thread-safe: the caller
 * holds its own lock. */
#ifndef LUGRI_SERVER_LOG_LIMIT_H
#define LUGRI_SERVER_LOG_LIMIT_H

#include <stdint.h>

typedef struct lugri_log_limit {
    double every_ms;
    double logged_ms;  /* when the last line went out; 0: none since things worked */
    uint64_t unlogged; /* failures since that line */
    int failing;       /* the last outcome was a failure */
} lugri_log_limit;

void lugri_log_limit_init(lugri_log_limit *l, double every_ms);
/* Counts a failure at now_ms: 1 when it is to be logged, with *unlogged the failures since the
 * last line that were not; 0 when it is only counted. */
int lugri_log_limit_fail(lugri_log_limit *l, double now_ms, uint64_t *unlogged);
/* Marks a failure that another limit logs: the next success is said, but this takes no line's
 * slot and is not counted. */
void lugri_log_limit_mark(lugri_log_limit *l);
/* A success: 1 when failures came before it (to be said once), with *unlogged (unless NULL)
 * the failures not logged since the last line; 0 otherwise. The next failure is logged at
 * once. */
int lugri_log_limit_ok(lugri_log_limit *l, uint64_t *unlogged);
/* For failures that come in bursts and then stop (a connection flood): 1 when failures were
 * counted but not logged and the interval since the last line is over, with *unlogged their
 * count (then taken as logged); 0 otherwise. Call it now and then to say the end of a burst. */
int lugri_log_limit_due(lugri_log_limit *l, double now_ms, uint64_t *unlogged);

#endif
