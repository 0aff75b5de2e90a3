/* shard_env.c: the shard contract (see shard_env.h for the table). */
#include "shard_env.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The variables in order of precedence, and the count variable; used to name the ones a
 * choice ignored. */
static const char *const s_index_vars[] = {"LUGRE_SHARD", "JOB_COMPLETION_INDEX",
                                           "SLURM_ARRAY_TASK_ID", "AWS_BATCH_JOB_ARRAY_INDEX"};
#define S_N_INDEX_VARS (sizeof s_index_vars / sizeof s_index_vars[0])

/* A variable's value, NULL when unset or empty. */
static const char *s_var(shard_getenv_fn get, void *arg, const char *name)
{
    const char *v = get ? get(arg, name) : NULL;
    return v && *v ? v : NULL;
}

/* Decimal digits only, no sign, no spaces; at most UINT64_MAX. 0 ok, -1 bad. */
static int s_parse_u64(const char *s, uint64_t *out)
{
    if (!s || !*s)
        return -1;
    for (const char *p = s; *p; p++)
        if (*p < '0' || *p > '9')
            return -1;
    errno = 0;
    char *end = NULL;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno == ERANGE || *end != '\0')
        return -1;
    *out = (uint64_t)v;
    return 0;
}

int shard_parse_spec(const char *s, uint64_t *index, uint64_t *count)
{
    char buf[64];
    if (!s || strlen(s) >= sizeof buf)
        return -1;
    snprintf(buf, sizeof buf, "%s", s);
    char *slash = strchr(buf, '/');
    if (!slash)
        return -1;
    *slash = '\0';
    uint64_t i, n;
    if (s_parse_u64(buf, &i) != 0 || s_parse_u64(slash + 1, &n) != 0 || n == 0 ||
        n > SHARD_MAX_COUNT || i >= n)
        return -1;
    *index = i;
    *count = n;
    return 0;
}

/* Reads variable `name` as a number into *v (*set says whether it was there). -1 with err
 * when it is set but not a number. */
static int s_num(shard_getenv_fn get, void *arg, const char *name, uint64_t *v, int *set, char *err,
                 size_t errlen)
{
    const char *s = s_var(get, arg, name);
    *set = s != NULL;
    if (!s)
        return 0;
    if (s_parse_u64(s, v) != 0) {
        snprintf(err, errlen, "%s='%.64s' is not a non-negative integer", name, s);
        return -1;
    }
    return 0;
}

/* A count variable: a number 1..SHARD_MAX_COUNT. */
static int s_count(shard_getenv_fn get, void *arg, const char *name, uint64_t *v, int *set,
                   char *err, size_t errlen)
{
    if (s_num(get, arg, name, v, set, err, errlen) != 0)
        return -1;
    if (*set && (*v == 0 || *v > SHARD_MAX_COUNT)) {
        snprintf(err, errlen, "%s=%llu is out of range (1..%u)", name, (unsigned long long)*v,
                 SHARD_MAX_COUNT);
        return -1;
    }
    return 0;
}

static int s_range(const char *what, uint64_t i, const char *count_what, uint64_t n, char *err,
                   size_t errlen)
{
    if (i < n)
        return 0;
    snprintf(err, errlen, "%s is out of range for %s=%llu (shards 0..%llu)", what, count_what,
             (unsigned long long)n, (unsigned long long)(n - 1));
    return -1;
}

/* Appends ", ignoring X, Y" for the index variables after position `from` that are set too. */
static void s_note_ignored(shard_getenv_fn get, void *arg, size_t from, shard_choice *out)
{
    int first = 1;
    for (size_t k = from; k < S_N_INDEX_VARS; k++) {
        if (!s_var(get, arg, s_index_vars[k]))
            continue;
        size_t used = strlen(out->source);
        snprintf(out->source + used, sizeof out->source - used, "%s%s",
                 first ? "; ignoring " : ", ", s_index_vars[k]);
        first = 0;
    }
}

static void s_choose(shard_choice *out, uint64_t i, uint64_t n, int from_env)
{
    out->index = i;
    out->count = n;
    out->from_env = from_env;
}

int shard_resolve(const char *flag, shard_getenv_fn get, void *arg, shard_choice *out, char *err,
                  size_t errlen)
{
    memset(out, 0, sizeof *out);
    uint64_t i = 0, n = 0, lsc = 0;
    int lsc_set = 0;

    if (flag) {
        if (shard_parse_spec(flag, &i, &n) != 0) {
            snprintf(err, errlen, "--shard '%.64s': expected I/N with 0 <= I < N <= %u", flag,
                     SHARD_MAX_COUNT);
            return -1;
        }
        s_choose(out, i, n, 0);
        snprintf(out->source, sizeof out->source, "--shard %s", flag);
        s_note_ignored(get, arg, 0, out);
        return 0;
    }
    if (s_count(get, arg, "LUGRE_SHARD_COUNT", &lsc, &lsc_set, err, errlen) != 0)
        return -1;

    const char *ls = s_var(get, arg, "LUGRE_SHARD");
    if (ls) {
        if (shard_parse_spec(ls, &i, &n) != 0) {
            snprintf(err, errlen, "LUGRE_SHARD='%.64s': expected I/N with 0 <= I < N <= %u", ls,
                     SHARD_MAX_COUNT);
            return -1;
        }
        if (lsc_set && lsc != n) {
            snprintf(err, errlen, "LUGRE_SHARD=%s conflicts with LUGRE_SHARD_COUNT=%llu", ls,
                     (unsigned long long)lsc);
            return -1;
        }
        s_choose(out, i, n, 1);
        snprintf(out->source, sizeof out->source, "LUGRE_SHARD=%s", ls);
        s_note_ignored(get, arg, 1, out);
        return 0;
    }

    int set;
    if (s_num(get, arg, "JOB_COMPLETION_INDEX", &i, &set, err, errlen) != 0)
        return -1;
    if (set) {
        if (!lsc_set) {
            snprintf(err, errlen,
                     "JOB_COMPLETION_INDEX=%llu needs LUGRE_SHARD_COUNT (a Kubernetes Indexed "
                     "Job sets no count: give it the Job's completions)",
                     (unsigned long long)i);
            return -1;
        }
        char what[64];
        snprintf(what, sizeof what, "JOB_COMPLETION_INDEX=%llu", (unsigned long long)i);
        if (s_range(what, i, "LUGRE_SHARD_COUNT", lsc, err, errlen) != 0)
            return -1;
        s_choose(out, i, lsc, 1);
        snprintf(out->source, sizeof out->source, "%s, LUGRE_SHARD_COUNT=%llu", what,
                 (unsigned long long)lsc);
        s_note_ignored(get, arg, 2, out);
        return 0;
    }

    uint64_t id;
    if (s_num(get, arg, "SLURM_ARRAY_TASK_ID", &id, &set, err, errlen) != 0)
        return -1;
    if (set) {
        uint64_t min = 0, step = 1, cnt = 0;
        int min_set, step_set, cnt_set;
        if (s_num(get, arg, "SLURM_ARRAY_TASK_MIN", &min, &min_set, err, errlen) != 0 ||
            s_num(get, arg, "SLURM_ARRAY_TASK_STEP", &step, &step_set, err, errlen) != 0 ||
            s_count(get, arg, "SLURM_ARRAY_TASK_COUNT", &cnt, &cnt_set, err, errlen) != 0)
            return -1;
        if (!min_set)
            min = 0;
        if (!step_set)
            step = 1;
        char what[64];
        snprintf(what, sizeof what, "SLURM_ARRAY_TASK_ID=%llu", (unsigned long long)id);
        if (lsc_set) {
            /* The task id is the shard index itself: a resubmitted index (--array=2) has
             * MIN 2 and COUNT 1, which describe the resubmission, not the sweep. But when the
             * whole array is there and is not numbered 0..N-1, the id is not a shard index. */
            if (cnt_set && cnt == lsc && (min != 0 || step != 1)) {
                snprintf(err, errlen,
                         "SLURM_ARRAY_TASK_MIN=%llu, SLURM_ARRAY_TASK_STEP=%llu conflict with "
                         "LUGRE_SHARD_COUNT=%llu, which takes SLURM_ARRAY_TASK_ID as the shard "
                         "index: number the array 0-%llu",
                         (unsigned long long)min, (unsigned long long)step, (unsigned long long)lsc,
                         (unsigned long long)(lsc - 1));
                return -1;
            }
            if (s_range(what, id, "LUGRE_SHARD_COUNT", lsc, err, errlen) != 0)
                return -1;
            s_choose(out, id, lsc, 1);
            snprintf(out->source, sizeof out->source, "%s, LUGRE_SHARD_COUNT=%llu", what,
                     (unsigned long long)lsc);
        } else {
            if (!cnt_set) {
                snprintf(err, errlen,
                         "%s needs SLURM_ARRAY_TASK_COUNT or LUGRE_SHARD_COUNT for the shard "
                         "count",
                         what);
                return -1;
            }
            if (step == 0 || id < min || (id - min) % step != 0) {
                snprintf(err, errlen,
                         "%s is not SLURM_ARRAY_TASK_MIN=%llu plus a multiple of "
                         "SLURM_ARRAY_TASK_STEP=%llu",
                         what, (unsigned long long)min, (unsigned long long)step);
                return -1;
            }
            i = (id - min) / step;
            char norm[192];
            snprintf(norm, sizeof norm,
                     "%s (- SLURM_ARRAY_TASK_MIN=%llu, / SLURM_ARRAY_TASK_STEP=%llu: %llu)", what,
                     (unsigned long long)min, (unsigned long long)step, (unsigned long long)i);
            if (s_range(norm, i, "SLURM_ARRAY_TASK_COUNT", cnt, err, errlen) != 0)
                return -1;
            s_choose(out, i, cnt, 1);
            snprintf(out->source, sizeof out->source, "%s, SLURM_ARRAY_TASK_COUNT=%llu", norm,
                     (unsigned long long)cnt);
        }
        s_note_ignored(get, arg, 3, out);
        return 0;
    }

    if (s_num(get, arg, "AWS_BATCH_JOB_ARRAY_INDEX", &i, &set, err, errlen) != 0)
        return -1;
    if (set) {
        uint64_t size = 0;
        int size_set;
        if (s_count(get, arg, "AWS_BATCH_JOB_ARRAY_SIZE", &size, &size_set, err, errlen) != 0)
            return -1;
        if (size_set && lsc_set && size != lsc) {
            snprintf(err, errlen,
                     "AWS_BATCH_JOB_ARRAY_SIZE=%llu conflicts with "
                     "LUGRE_SHARD_COUNT=%llu",
                     (unsigned long long)size, (unsigned long long)lsc);
            return -1;
        }
        if (!size_set && !lsc_set) {
            snprintf(err, errlen,
                     "AWS_BATCH_JOB_ARRAY_INDEX=%llu needs AWS_BATCH_JOB_ARRAY_SIZE or "
                     "LUGRE_SHARD_COUNT for the shard count",
                     (unsigned long long)i);
            return -1;
        }
        n = size_set ? size : lsc;
        const char *cname = size_set ? "AWS_BATCH_JOB_ARRAY_SIZE" : "LUGRE_SHARD_COUNT";
        char what[64];
        snprintf(what, sizeof what, "AWS_BATCH_JOB_ARRAY_INDEX=%llu", (unsigned long long)i);
        if (s_range(what, i, cname, n, err, errlen) != 0)
            return -1;
        s_choose(out, i, n, 1);
        snprintf(out->source, sizeof out->source, "%s, %s=%llu", what, cname,
                 (unsigned long long)n);
        return 0;
    }

    if (lsc_set) {
        snprintf(err, errlen,
                 "LUGRE_SHARD_COUNT=%llu is set but no shard index is (LUGRE_SHARD, "
                 "JOB_COMPLETION_INDEX, SLURM_ARRAY_TASK_ID or AWS_BATCH_JOB_ARRAY_INDEX)",
                 (unsigned long long)lsc);
        return -1;
    }
    s_choose(out, 0, 1, 0);
    snprintf(out->source, sizeof out->source, "no shard variable set: the whole sweep");
    return 0;
}
