/* fit_jobs.h: the daemon's fit jobs (Fit, FitStatus, FitCancel; docs/fit.md). A fit takes
 * seconds to minutes, so each job runs lugri_fit_run on a thread of its own and the poll loop
 * only starts, reads and cancels jobs: the table's one mutex is held for copies, never for a
 * fit. A job belongs to its owner (the caller's quota key); another owner's id is not found.
 * Bounded: at most max_running jobs hold a thread in all and max_per_client per owner; a
 * finished job is kept keep_s seconds (and at most LUGRI_FIT_KEEP_PER_OWNER per owner),
 * then dropped. A running job its owner has not asked about (start, view, cancel) for
 * orphan_s seconds is cancelled: its client is gone and it would hold its slot until its
 * time limit. Threads end when their fit ends; destroy cancels and joins every one. */
#ifndef LUGRI_SERVER_FIT_JOBS_H
#define LUGRI_SERVER_FIT_JOBS_H

#include <stddef.h>
#include <stdint.h>

#include "fit.h"

#define LUGRI_FIT_KEEP_PER_OWNER 16
#define LUGRI_FIT_OWNER_MAX      128

/* The same numbers as lugre.v1.FitState. */
typedef enum lugri_fit_state {
    LUGRI_FIT_RUNNING = 1,
    LUGRI_FIT_DONE = 2,
    LUGRI_FIT_CANCELLED = 3,
    LUGRI_FIT_FAILED = 4
} lugri_fit_state;

typedef struct lugri_fit_jobs lugri_fit_jobs;

/* A copy of one job, taken under the table's lock. */
typedef struct lugri_fit_job_view {
    uint64_t id;
    lugri_fit_state state;
    int cancel_requested;
    lugri_fit_progress prog;
    double elapsed_s;
    char message[256]; /* LUGRI_FIT_FAILED: why */
    int has_result;    /* DONE, CANCELLED */
    lugri_fit_result res;
    lugri_fit_spec spec; /* what was asked (free ids, bounds); progress pointers cleared */
} lugri_fit_job_view;

int lugri_fit_jobs_new(lugri_fit_jobs **out, uint32_t max_running, uint32_t max_per_client,
                       double keep_s, double orphan_s);
/* Cancels every running job, joins its thread and frees everything. */
void lugri_fit_jobs_destroy(lugri_fit_jobs **jp);

/* Starts a job for owner on *tr (taken: *tr is zeroed) and spec (validated by the caller).
 * LUGRE_ELIMIT with err naming the limit's flag (--fit-jobs, --fit-jobs-per-client),
 * LUGRE_ENOMEM, or LUGRE_OK with *id. */
int lugri_fit_jobs_start(lugri_fit_jobs *j, const char *owner, lugri_trace *tr,
                         const lugri_fit_spec *spec, uint64_t *id, char *err, size_t errlen);
/* *out := owner's job id; LUGRE_ENOTFOUND when there is none (dropped, never made, or
 * another owner's). */
int lugri_fit_jobs_view(lugri_fit_jobs *j, const char *owner, uint64_t id, lugri_fit_job_view *out);
/* Asks owner's job id to stop (it ends at its next iteration, CANCELLED with its best
 * estimate); a finished job is left as it is. *out as lugri_fit_jobs_view. */
int lugri_fit_jobs_cancel(lugri_fit_jobs *j, const char *owner, uint64_t id,
                          lugri_fit_job_view *out);
/* Joins the threads of the jobs that ended, drops results older than keep_s and cancels the
 * orphans. Every call above does this first; the loop need not call it. */
void lugri_fit_jobs_sweep(lugri_fit_jobs *j);
/* Jobs holding a thread, and jobs held in all (running or finished). */
void lugri_fit_jobs_count(lugri_fit_jobs *j, uint32_t *running, uint32_t *held);

#endif
