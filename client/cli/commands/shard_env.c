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

/* A rule's answer when its index variable is not set: the next rule decides. */
#define S_UNSET 1

/* What every engine's rule reads: the variables, LUGRE_SHARD_COUNT and the error line. */
typedef struct s_env {
    shard_getenv_fn get;
    void *arg;
    uint64_t lsc; /* LUGRE_SHARD_COUNT, when lsc_set */
    int lsc_set;
    char *err;
    size_t errlen;
} s_env;

/* --shard I/N wins over every variable; the ones set too are named as ignored. */
static int s_from_flag(const char *flag, shard_getenv_fn get, void *arg, shard_choice *out,
                       char *err, size_t errlen)
{
    uint64_t i = 0, n = 0;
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

/* LUGRE_SHARD=I/N: the by-hand or wrapper variable; LUGRE_SHARD_COUNT, if set, must agree. */
static int s_lugre_shard(const s_env *e, shard_choice *out)
{
    const char *ls = s_var(e->get, e->arg, "LUGRE_SHARD");
    if (!ls)
        return S_UNSET;
    uint64_t i = 0, n = 0;
    if (shard_parse_spec(ls, &i, &n) != 0) {
        snprintf(e->err, e->errlen, "LUGRE_SHARD='%.64s': expected I/N with 0 <= I < N <= %u", ls,
                 SHARD_MAX_COUNT);
        return -1;
    }
    if (e->lsc_set && e->lsc != n) {
        snprintf(e->err, e->errlen, "LUGRE_SHARD=%s conflicts with LUGRE_SHARD_COUNT=%llu", ls,
                 (unsigned long long)e->lsc);
        return -1;
    }
    s_choose(out, i, n, 1);
    snprintf(out->source, sizeof out->source, "LUGRE_SHARD=%s", ls);
    s_note_ignored(e->get, e->arg, 1, out);
    return 0;
}

/* Kubernetes Indexed Job: JOB_COMPLETION_INDEX, with the count that such a Job does not set. */
static int s_kubernetes(const s_env *e, shard_choice *out)
{
    uint64_t i = 0;
    int set;
    if (s_num(e->get, e->arg, "JOB_COMPLETION_INDEX", &i, &set, e->err, e->errlen) != 0)
        return -1;
    if (!set)
        return S_UNSET;
    if (!e->lsc_set) {
        snprintf(e->err, e->errlen,
                 "JOB_COMPLETION_INDEX=%llu needs LUGRE_SHARD_COUNT (a Kubernetes Indexed "
                 "Job sets no count: give it the Job's completions)",
                 (unsigned long long)i);
        return -1;
    }
    char what[64];
    snprintf(what, sizeof what, "JOB_COMPLETION_INDEX=%llu", (unsigned long long)i);
    if (s_range(what, i, "LUGRE_SHARD_COUNT", e->lsc, e->err, e->errlen) != 0)
        return -1;
    s_choose(out, i, e->lsc, 1);
    snprintf(out->source, sizeof out->source, "%s, LUGRE_SHARD_COUNT=%llu", what,
             (unsigned long long)e->lsc);
    s_note_ignored(e->get, e->arg, 2, out);
    return 0;
}

/* Slurm with LUGRE_SHARD_COUNT: the task id is the shard index itself (`what` names it). */
static int s_slurm_with_count(const s_env *e, uint64_t id, uint64_t min, uint64_t step,
                              uint64_t cnt, int cnt_set, const char *what, shard_choice *out)
{
    /* A resubmitted index (--array=2) has MIN 2 and COUNT 1, which describe the resubmission,
     * not the sweep. But when the whole array is there and is not numbered 0..N-1, the id is
     * not a shard index. */
    if (cnt_set && cnt == e->lsc && (min != 0 || step != 1)) {
        snprintf(e->err, e->errlen,
                 "SLURM_ARRAY_TASK_MIN=%llu, SLURM_ARRAY_TASK_STEP=%llu conflict with "
                 "LUGRE_SHARD_COUNT=%llu, which takes SLURM_ARRAY_TASK_ID as the shard "
                 "index: number the array 0-%llu",
                 (unsigned long long)min, (unsigned long long)step, (unsigned long long)e->lsc,
                 (unsigned long long)(e->lsc - 1));
        return -1;
    }
    if (s_range(what, id, "LUGRE_SHARD_COUNT", e->lsc, e->err, e->errlen) != 0)
        return -1;
    s_choose(out, id, e->lsc, 1);
    snprintf(out->source, sizeof out->source, "%s, LUGRE_SHARD_COUNT=%llu", what,
             (unsigned long long)e->lsc);
    return 0;
}

/* Slurm alone: the array's own numbering, (ID - MIN) / STEP of SLURM_ARRAY_TASK_COUNT. */
static int s_slurm_normalised(const s_env *e, uint64_t id, uint64_t min, uint64_t step,
                              uint64_t cnt, int cnt_set, const char *what, shard_choice *out)
{
    if (!cnt_set) {
        snprintf(e->err, e->errlen,
                 "%s needs SLURM_ARRAY_TASK_COUNT or LUGRE_SHARD_COUNT for the shard "
                 "count",
                 what);
        return -1;
    }
    if (step == 0 || id < min || (id - min) % step != 0) {
        snprintf(e->err, e->errlen,
                 "%s is not SLURM_ARRAY_TASK_MIN=%llu plus a multiple of "
                 "SLURM_ARRAY_TASK_STEP=%llu",
                 what, (unsigned long long)min, (unsigned long long)step);
        return -1;
    }
    uint64_t i = (id - min) / step;
    char norm[192];
    snprintf(norm, sizeof norm,
             "%s (- SLURM_ARRAY_TASK_MIN=%llu, / SLURM_ARRAY_TASK_STEP=%llu: %llu)", what,
             (unsigned long long)min, (unsigned long long)step, (unsigned long long)i);
    if (s_range(norm, i, "SLURM_ARRAY_TASK_COUNT", cnt, e->err, e->errlen) != 0)
        return -1;
    s_choose(out, i, cnt, 1);
    snprintf(out->source, sizeof out->source, "%s, SLURM_ARRAY_TASK_COUNT=%llu", norm,
             (unsigned long long)cnt);
    return 0;
}

/* Slurm job array: reads SLURM_ARRAY_TASK_ID, _MIN, _STEP and _COUNT, then one of the two above. */
static int s_slurm(const s_env *e, shard_choice *out)
{
    uint64_t id;
    int set;
    if (s_num(e->get, e->arg, "SLURM_ARRAY_TASK_ID", &id, &set, e->err, e->errlen) != 0)
        return -1;
    if (!set)
        return S_UNSET;
    uint64_t min = 0, step = 1, cnt = 0;
    int min_set, step_set, cnt_set;
    if (s_num(e->get, e->arg, "SLURM_ARRAY_TASK_MIN", &min, &min_set, e->err, e->errlen) != 0 ||
        s_num(e->get, e->arg, "SLURM_ARRAY_TASK_STEP", &step, &step_set, e->err, e->errlen) != 0 ||
        s_count(e->get, e->arg, "SLURM_ARRAY_TASK_COUNT", &cnt, &cnt_set, e->err, e->errlen) != 0)
        return -1;
    if (!min_set)
        min = 0;
    if (!step_set)
        step = 1;
    char what[64];
    snprintf(what, sizeof what, "SLURM_ARRAY_TASK_ID=%llu", (unsigned long long)id);
    int rc = e->lsc_set ? s_slurm_with_count(e, id, min, step, cnt, cnt_set, what, out)
                        : s_slurm_normalised(e, id, min, step, cnt, cnt_set, what, out);
    if (rc != 0)
        return rc;
    s_note_ignored(e->get, e->arg, 3, out);
    return 0;
}

/* AWS Batch array job: the index of ARRAY_SIZE or LUGRE_SHARD_COUNT (both set: they must agree). */
static int s_aws_batch(const s_env *e, shard_choice *out)
{
    uint64_t i = 0;
    int set;
    if (s_num(e->get, e->arg, "AWS_BATCH_JOB_ARRAY_INDEX", &i, &set, e->err, e->errlen) != 0)
        return -1;
    if (!set)
        return S_UNSET;
    uint64_t size = 0;
    int size_set;
    if (s_count(e->get, e->arg, "AWS_BATCH_JOB_ARRAY_SIZE", &size, &size_set, e->err, e->errlen) !=
        0)
        return -1;
    if (size_set && e->lsc_set && size != e->lsc) {
        snprintf(e->err, e->errlen,
                 "AWS_BATCH_JOB_ARRAY_SIZE=%llu conflicts with "
                 "LUGRE_SHARD_COUNT=%llu",
                 (unsigned long long)size, (unsigned long long)e->lsc);
        return -1;
    }
    if (!size_set && !e->lsc_set) {
        snprintf(e->err, e->errlen,
                 "AWS_BATCH_JOB_ARRAY_INDEX=%llu needs AWS_BATCH_JOB_ARRAY_SIZE or "
                 "LUGRE_SHARD_COUNT for the shard count",
                 (unsigned long long)i);
        return -1;
    }
    uint64_t n = size_set ? size : e->lsc;
    const char *cname = size_set ? "AWS_BATCH_JOB_ARRAY_SIZE" : "LUGRE_SHARD_COUNT";
    char what[64];
    snprintf(what, sizeof what, "AWS_BATCH_JOB_ARRAY_INDEX=%llu", (unsigned long long)i);
    if (s_range(what, i, cname, n, e->err, e->errlen) != 0)
        return -1;
    s_choose(out, i, n, 1);
    snprintf(out->source, sizeof out->source, "%s, %s=%llu", what, cname, (unsigned long long)n);
    return 0;
}

/* No index: the whole sweep, unless LUGRE_SHARD_COUNT says an engine failed to set one. */
static int s_no_index(const s_env *e, shard_choice *out)
{
    if (e->lsc_set) {
        snprintf(e->err, e->errlen,
                 "LUGRE_SHARD_COUNT=%llu is set but no shard index is (LUGRE_SHARD, "
                 "JOB_COMPLETION_INDEX, SLURM_ARRAY_TASK_ID or AWS_BATCH_JOB_ARRAY_INDEX)",
                 (unsigned long long)e->lsc);
        return -1;
    }
    s_choose(out, 0, 1, 0);
    snprintf(out->source, sizeof out->source, "no shard variable set: the whole sweep");
    return 0;
}

int shard_resolve(const char *flag, shard_getenv_fn get, void *arg, shard_choice *out, char *err,
                  size_t errlen)
{
    memset(out, 0, sizeof *out);
    if (flag)
        return s_from_flag(flag, get, arg, out, err, errlen);
    s_env e = {.get = get, .arg = arg, .err = err, .errlen = errlen};
    if (s_count(get, arg, "LUGRE_SHARD_COUNT", &e.lsc, &e.lsc_set, err, errlen) != 0)
        return -1;
    /* The rules in the order of s_index_vars: the first whose index variable is set decides. */
    static int (*const rules[])(const s_env *, shard_choice *) = {s_lugre_shard, s_kubernetes,
                                                                  s_slurm, s_aws_batch};
    for (size_t k = 0; k < sizeof rules / sizeof rules[0]; k++) {
        int rc = rules[k](&e, out);
        if (rc != S_UNSET)
            return rc;
    }
    return s_no_index(&e, out);
}
