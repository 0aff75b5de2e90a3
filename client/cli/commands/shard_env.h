/* shard_env.h: the shard contract of `lugre sweep`: which shard i of n this process runs, from
 * --shard or from the index variables a batch engine sets, in this order (the first that is
 * set wins; an empty variable counts as unset):
 *
 *   --shard I/N                     I of N
 *   LUGRE_SHARD=I/N                 I of N (LUGRE_SHARD_COUNT, if set, must equal N)
 *   JOB_COMPLETION_INDEX=I          I of LUGRE_SHARD_COUNT (Kubernetes Indexed Job; required)
 *   SLURM_ARRAY_TASK_ID=ID          with LUGRE_SHARD_COUNT=N: ID of N (a resubmitted subset's
 *                                   MIN and COUNT describe the subset, not the sweep);
 *                                   without: (ID - MIN) / STEP of SLURM_ARRAY_TASK_COUNT
 *   AWS_BATCH_JOB_ARRAY_INDEX=I     I of AWS_BATCH_JOB_ARRAY_SIZE (or LUGRE_SHARD_COUNT; both
 *                                   set: they must agree)
 *   nothing set                     0 of 1: the whole sweep (the serial fallback)
 *
 * Pure: the variables are read through a callback, so that the table is testable without
 * touching the process environment. */
#ifndef LUGRI_CLI_SHARD_ENV_H
#define LUGRI_CLI_SHARD_ENV_H

#include <stddef.h>
#include <stdint.h>

/* The largest shard count accepted. */
#define SHARD_MAX_COUNT 1000000u

/* Returns the value of variable `name`, or NULL when it is not set (getenv's contract). */
typedef const char *(*shard_getenv_fn)(void *arg, const char *name);

typedef struct shard_choice {
    uint64_t index, count; /* 0 <= index < count */
    int from_env;          /* 1 when an engine's or LUGRE_ variable chose it */
    char source[384];      /* where it came from, for stderr: "SLURM_ARRAY_TASK_ID=2, ..." */
} shard_choice;

/* Parses "I/N" with 0 <= I < N <= SHARD_MAX_COUNT (decimal digits only). 0 ok, -1 bad. */
int shard_parse_spec(const char *s, uint64_t *index, uint64_t *count);

/* Chooses the shard: `flag` is --shard's value or NULL. Returns 0 with *out filled, or -1
 * with one line in err that names the variables at fault (conflicting, out of range, not a
 * number, a count missing). */
int shard_resolve(const char *flag, shard_getenv_fn get, void *arg, shard_choice *out, char *err,
                  size_t errlen);

#endif
