/* fit_jobs.c: see fit_jobs.h. */
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fit_jobs.h"
#include "lugre/error.h"

typedef struct s_job {
    struct s_job *next;
    lugri_fit_jobs *tab;
    uint64_t id;
    char owner[LUGRI_FIT_OWNER_MAX];
    lugri_trace tr;
    lugri_fit_spec spec;
    /* under tab->mu: */
    lugri_fit_state state;
    int cancel;
    int joined; /* the thread was joined (or never started) */
    lugri_fit_progress prog;
    double t_start, t_end;
    double last_seen; /* the owner's latest start, view or cancel of it */
    char message[256];
    lugri_fit_result res;
    pthread_t thread;
} s_job;

struct lugri_fit_jobs {
    pthread_mutex_t mu;
    s_job *head; /* newest first */
    uint64_t next_id;
    uint32_t max_running, max_per_client;
    double keep_s, orphan_s;
};

static double s_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int lugri_fit_jobs_new(lugri_fit_jobs **out, uint32_t max_running, uint32_t max_per_client,
                       double keep_s, double orphan_s)
{
    *out = NULL;
    lugri_fit_jobs *j = calloc(1, sizeof *j);
    if (!j)
        return LUGRE_ENOMEM;
    if (pthread_mutex_init(&j->mu, NULL) != 0) {
        free(j);
        return LUGRE_ENOMEM;
    }
    j->next_id = 1;
    j->max_running = max_running;
    j->max_per_client = max_per_client;
    j->keep_s = keep_s;
    j->orphan_s = orphan_s;
    *out = j;
    return LUGRE_OK;
}

static void s_job_free(s_job *job)
{
    lugri_trace_free(&job->tr);
    free(job);
}

/* the engine's progress callback, on the job's thread: publish, and say whether to stop */
static int s_progress(void *arg, const lugri_fit_progress *p)
{
    s_job *job = arg;
    pthread_mutex_lock(&job->tab->mu);
    job->prog = *p;
    int stop = job->cancel;
    pthread_mutex_unlock(&job->tab->mu);
    return stop;
}

static void *s_run(void *arg)
{
    s_job *job = arg;
    lugri_fit_result *res = malloc(sizeof *res);
    char err[256] = "";
    int rc = res ? lugri_fit_run(&job->tr, &job->spec, res, err, sizeof err) : LUGRE_ENOMEM;
    pthread_mutex_lock(&job->tab->mu);
    job->t_end = s_now();
    if (rc == LUGRE_OK) {
        job->res = *res;
        job->state = job->cancel ? LUGRI_FIT_CANCELLED : LUGRI_FIT_DONE;
    } else {
        job->state = LUGRI_FIT_FAILED;
        snprintf(job->message, sizeof job->message, "%s", err[0] ? err : lugre_strerror(rc));
    }
    pthread_mutex_unlock(&job->tab->mu);
    free(res);
    return NULL;
}

/* under mu: join what ended (its thread is past its last lock), drop what expired */
static void s_sweep_locked(lugri_fit_jobs *j)
{
    double now = s_now();
    for (s_job **pp = &j->head; *pp;) {
        s_job *job = *pp;
        if (job->state == LUGRI_FIT_RUNNING && !job->cancel && now - job->last_seen > j->orphan_s) {
            job->cancel = 1;
            snprintf(job->message, sizeof job->message,
                     "cancelled: its client sent no FitStatus for %g s (--fit-orphan-seconds)",
                     j->orphan_s);
        }
        if (job->state != LUGRI_FIT_RUNNING && !job->joined) {
            pthread_join(job->thread, NULL);
            job->joined = 1;
            lugri_trace_free(&job->tr); /* the result is all that is read from now on */
        }
        if (job->joined && now - job->t_end > j->keep_s) {
            *pp = job->next;
            s_job_free(job);
            continue;
        }
        pp = &job->next;
    }
}

void lugri_fit_jobs_sweep(lugri_fit_jobs *j)
{
    pthread_mutex_lock(&j->mu);
    s_sweep_locked(j);
    pthread_mutex_unlock(&j->mu);
}

void lugri_fit_jobs_count(lugri_fit_jobs *j, uint32_t *running, uint32_t *held)
{
    uint32_t r = 0, h = 0;
    pthread_mutex_lock(&j->mu);
    s_sweep_locked(j);
    for (s_job *job = j->head; job; job = job->next) {
        r += !job->joined;
        h++;
    }
    pthread_mutex_unlock(&j->mu);
    if (running)
        *running = r;
    if (held)
        *held = h;
}

/* under mu: the oldest finished job of owner goes when owner holds LUGRI_FIT_KEEP_PER_OWNER */
static void s_drop_oldest_finished(lugri_fit_jobs *j, const char *owner)
{
    s_job **victim = NULL;
    int finished = 0;
    for (s_job **pp = &j->head; *pp; pp = &(*pp)->next)
        if ((*pp)->joined && strcmp((*pp)->owner, owner) == 0) {
            finished++;
            victim = pp; /* the list is newest first: the last match is the oldest */
        }
    if (victim && finished >= LUGRI_FIT_KEEP_PER_OWNER) {
        s_job *job = *victim;
        *victim = job->next;
        s_job_free(job);
    }
}

int lugri_fit_jobs_start(lugri_fit_jobs *j, const char *owner, lugri_trace *tr,
                         const lugri_fit_spec *spec, uint64_t *id, char *err, size_t errlen)
{
    pthread_mutex_lock(&j->mu);
    s_sweep_locked(j);
    uint32_t running = 0, mine = 0;
    for (s_job *job = j->head; job; job = job->next)
        if (!job->joined) {
            running++;
            mine += strcmp(job->owner, owner) == 0;
        }
    int limited = 1;
    if (j->max_running == 0)
        snprintf(err, errlen, "fit: this daemon runs no fit jobs (--fit-jobs 0)");
    else if (running >= j->max_running)
        snprintf(err, errlen, "fit: %u fit jobs are running, the daemon's limit (--fit-jobs %u)",
                 running, j->max_running);
    else if (mine >= j->max_per_client)
        snprintf(err, errlen,
                 "fit: this client has %u fit jobs running, the limit per client "
                 "(--fit-jobs-per-client %u); wait for one or cancel it",
                 mine, j->max_per_client);
    else
        limited = 0;
    if (limited) {
        pthread_mutex_unlock(&j->mu);
        return LUGRE_ELIMIT;
    }
    s_drop_oldest_finished(j, owner);
    s_job *job = calloc(1, sizeof *job);
    if (!job) {
        pthread_mutex_unlock(&j->mu);
        snprintf(err, errlen, "fit: out of memory");
        return LUGRE_ENOMEM;
    }
    job->tab = j;
    job->id = j->next_id;
    snprintf(job->owner, sizeof job->owner, "%s", owner);
    job->tr = *tr;
    job->spec = *spec;
    job->spec.progress = s_progress;
    job->spec.progress_arg = job;
    job->state = LUGRI_FIT_RUNNING;
    job->t_start = job->last_seen = s_now();
    /* the job's thread takes no signals: they are the loop's (lugred's handlers) */
    sigset_t all, old;
    sigfillset(&all);
    pthread_sigmask(SIG_SETMASK, &all, &old);
    int prc = pthread_create(&job->thread, NULL, s_run, job);
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    if (prc != 0) {
        pthread_mutex_unlock(&j->mu);
        free(job); /* *tr stays the caller's */
        snprintf(err, errlen, "fit: cannot start a thread: %s", strerror(prc));
        return LUGRE_ELIMIT;
    }
    memset(tr, 0, sizeof *tr);
    j->next_id++;
    job->next = j->head;
    j->head = job;
    *id = job->id;
    pthread_mutex_unlock(&j->mu);
    return LUGRE_OK;
}

static s_job *s_find(lugri_fit_jobs *j, const char *owner, uint64_t id)
{
    for (s_job *job = j->head; job; job = job->next)
        if (job->id == id && strcmp(job->owner, owner) == 0)
            return job;
    return NULL;
}

static void s_view(const s_job *job, lugri_fit_job_view *out)
{
    memset(out, 0, sizeof *out);
    out->id = job->id;
    out->state = job->state;
    out->cancel_requested = job->cancel;
    out->prog = job->prog;
    out->elapsed_s = (job->state == LUGRI_FIT_RUNNING ? s_now() : job->t_end) - job->t_start;
    snprintf(out->message, sizeof out->message, "%s", job->message);
    out->has_result = job->state == LUGRI_FIT_DONE || job->state == LUGRI_FIT_CANCELLED;
    if (out->has_result)
        out->res = job->res;
    out->spec = job->spec;
    out->spec.progress = NULL;
    out->spec.progress_arg = NULL;
}

int lugri_fit_jobs_view(lugri_fit_jobs *j, const char *owner, uint64_t id, lugri_fit_job_view *out)
{
    pthread_mutex_lock(&j->mu);
    s_sweep_locked(j);
    s_job *job = s_find(j, owner, id);
    if (job) {
        job->last_seen = s_now();
        s_view(job, out);
    }
    pthread_mutex_unlock(&j->mu);
    return job ? LUGRE_OK : LUGRE_ENOTFOUND;
}

int lugri_fit_jobs_cancel(lugri_fit_jobs *j, const char *owner, uint64_t id,
                          lugri_fit_job_view *out)
{
    pthread_mutex_lock(&j->mu);
    s_sweep_locked(j);
    s_job *job = s_find(j, owner, id);
    if (job) {
        job->last_seen = s_now();
        if (job->state == LUGRI_FIT_RUNNING)
            job->cancel = 1;
        s_view(job, out);
    }
    pthread_mutex_unlock(&j->mu);
    return job ? LUGRE_OK : LUGRE_ENOTFOUND;
}

void lugri_fit_jobs_destroy(lugri_fit_jobs **jp)
{
    lugri_fit_jobs *j = *jp;
    if (!j)
        return;
    pthread_mutex_lock(&j->mu);
    for (s_job *job = j->head; job; job = job->next)
        job->cancel = 1;
    pthread_mutex_unlock(&j->mu);
    /* the threads take the lock to finish: join outside it */
    for (s_job *job = j->head; job; job = job->next)
        if (!job->joined) {
            pthread_join(job->thread, NULL);
            job->joined = 1;
        }
    while (j->head) {
        s_job *job = j->head;
        j->head = job->next;
        s_job_free(job);
    }
    pthread_mutex_destroy(&j->mu);
    free(j);
    *jp = NULL;
}
