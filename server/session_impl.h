/* session_impl.h: the layout of struct lugri_session, for session.c and white-box tests only
 * (every other module uses session.h's verbs and accessors; see there who writes which part). */
#ifndef LUGRI_SERVER_SESSION_IMPL_H
#define LUGRI_SERVER_SESSION_IMPL_H

#include "session.h"

struct lugri_session {
    uint32_t id;
    lugre_sim *sim;       /* owned */
    lugri_ring *ring;     /* owned, NULL unless streaming or a ring was asked for */
    lugri_stream *stream; /* owned, NULL unless streaming */
    char *label;          /* owned, never NULL */
    char preset[32];
    char owner[LUGRI_SESSION_OWNER_LEN]; /* the creator's CURVE key (Z85); "" without CURVE */
    uint64_t created_ms, last_used_ms;   /* Unix time [ms] */
    uint32_t idle_timeout_s;
    lugri_session_mode mode;
    int shared;
    double rt_factor;
    uint32_t decimation, dec_phase, batch;
    /* advancing outside requests: the scheduler's (session.h) */
    lugri_session_sched q;
    uint64_t deadline_misses; /* real-time steps taken after their successor was due */
    /* counters */
    uint64_t steps, requests, errors;
    /* exactly-once Step: the reply of the last applied Step, as sent, and who sent it */
    int has_last;
    uint64_t last_request_id, last_expected, last_client_id;
    uint8_t *last_reply;
    size_t last_len, last_cap;
    /* exactly-once Create: the reply of the request that made this session (Create, or a
     * Restore into a new one) when its client deduplicates, kept in the session's files: a
     * SIGKILL may come after the file and before DIR/retry (checkpoint.c) */
    int has_made;
    lugri_retry_key made_key;
    uint64_t made_hash;
    uint8_t *made_reply;
    size_t made_len;
    /* persistence: checkpoint.c's (session.h) */
    lugri_session_marks marks;
    /* the memory budget: the bytes this session holds of its client's share (budget.h),
     * given back when it is destroyed */
    lugri_budget *budget;
    lugri_budget_acct *budget_acct;
    uint64_t budget_bytes;
};

#endif
