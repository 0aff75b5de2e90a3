/* fit_remote.c: `lugre fit`'s dynamic fit as a job of the daemon (--server, or the embedded
 * server): Fit with the trace checked here already, FitStatus every 200 ms with a progress
 * line, FitCancel on Ctrl-C (SIGINT), then the job's result in the engine's struct so that
 * the table, the JSON and the plot are the same as ever. */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "clock.h"
#include "fit_cli.h"

static volatile sig_atomic_t s_interrupted;

static void s_on_sigint(int sig)
{
    (void)sig;
    s_interrupted = 1;
}

static void s_sleep_ms(int ms)
{
    struct timespec ts = {.tv_sec = ms / 1000, .tv_nsec = (long)(ms % 1000) * 1000000L};
    nanosleep(&ts, NULL); /* a signal ends it early: the loop looks at the flag */
}

/* the job's result into the engine's struct (the free parameters in fs's order) */
static void s_result(const lugre_fit_result *w, const lugri_fit_spec *fs, lugri_fit_result *r)
{
    memset(r, 0, sizeof *r);
    r->np = fs->np;
    for (int j = 0; j < fs->np && (size_t)j < w->np; j++) {
        const lugre_fit_param *p = &w->param[j];
        r->value[j] = p->value;
        r->start[j] = p->start;
        r->stderr_[j] = p->determined && isfinite(p->std_error) ? p->std_error : INFINITY;
        r->bound[j] = p->bound;
        r->determined[j] = p->determined;
        r->partner[j] = p->partner;
        for (int k = 0; k < fs->np && (size_t)k < w->np; k++)
            r->corr[j][k] = w->corr[j][k];
    }
    for (int c = 0; c < LUGRI_FIT_NCOL; c++) {
        r->rms[c] = w->rms[c];
        r->noise[c] = w->noise[c];
        r->weight[c] = w->weight[c];
    }
    r->cost = w->cost;
    r->n_residuals = (size_t)w->residuals;
    r->converged = w->converged;
    snprintf(r->reason, sizeof r->reason, "%s", w->reason);
    r->iterations = (int)w->iterations;
    r->evaluations = (int)w->evaluations;
    r->seconds = w->seconds;
    r->params = fs->model.p;
    for (int j = 0; j < fs->np; j++)
        lugri_fit_param_set(&r->params, fs->free[j], r->value[j]);
}

/* the start as the daemon must build it: the preset, --set, and what the static fit changed
 * (the model's values of the five static parameters, exactly); sv has set->n + 5 rows */
static void s_start_set(const opt_list *set, const lugre_params *p, const char **sv,
                        char extra[5][64])
{
    for (size_t i = 0; i < set->n; i++)
        sv[i] = set->v[i];
    snprintf(extra[0], 64, "Fc=%.17g", p->Fc);
    snprintf(extra[1], 64, "Fs=%.17g", p->Fs);
    snprintf(extra[2], 64, "vs=%.17g", p->vs);
    snprintf(extra[3], 64, "alpha=%.17g", p->alpha);
    snprintf(extra[4], 64, "sigma2=%.17g", p->sigma2);
    for (int k = 0; k < 5; k++)
        sv[set->n + (size_t)k] = extra[k];
}

/* the Fit request: the trace, the start (sv) and the fit's settings from fs */
static void s_opts(const lugri_trace *tr, const lugri_fit_spec *fs, const char *preset,
                   const char **sv, size_t nset, const char *fnames[LUGRI_FIT_MAXP],
                   lugre_fit_opts *o)
{
    lugre_fit_opts_init(o);
    o->preset = preset;
    o->set = sv;
    o->n_set = nset;
    o->n = tr->n;
    o->t = tr->t;
    for (int c = 0; c < LUGRI_FIT_NCOL; c++) {
        o->col[c] = tr->col[c];
        o->weight[c] = fs->weight[c];
    }
    o->vp = tr->vp;
    o->u = tr->u;
    for (int j = 0; j < fs->np; j++)
        fnames[j] = lugri_fit_param_name(fs->free[j]);
    o->free_names = fnames;
    o->n_free = (size_t)fs->np;
    o->lo = fs->lo;
    o->hi = fs->hi;
    o->starts = (uint32_t)fs->starts;
    o->stages = (uint32_t)fs->stages;
    o->max_iterations = (uint32_t)fs->max_iterations;
    o->max_seconds = fs->max_seconds;
}

/* the job submitted (its id in *job); the exit code */
static int s_submit(lugri_cli *cli, const lugri_trace *tr, const lugri_fit_spec *fs,
                    const char *preset, const opt_list *set, uint64_t *job)
{
    size_t nset = set->n + 5;
    const char **sv = calloc(nset, sizeof *sv);
    if (!sv) {
        fprintf(stderr, "lugre fit: out of memory\n");
        return CLI_EXIT_FAIL;
    }
    char extra[5][64];
    s_start_set(set, &fs->model.p, sv, extra);
    const char *fnames[LUGRI_FIT_MAXP];
    lugre_fit_opts o;
    s_opts(tr, fs, preset, sv, nset, fnames, &o);
    int rc = lugre_client_fit(cli->client, &o, job);
    free(sv);
    if (rc != LUGRE_OK) {
        cli_fail(cli, "fit", "fit", rc);
        return rc == LUGRE_EINVAL ? CLI_EXIT_USAGE : CLI_EXIT_FAIL;
    }
    return CLI_EXIT_OK;
}

/* a line per stage and start, at most one a second in between, and the last */
static void s_progress_line(const lugre_fit_status *st, int over, uint32_t *key, double *last)
{
    double now = lugri_mono_s();
    uint32_t k = st->stage * 1000 + st->start;
    if (st->stage > 0 && (k != *key || now - *last >= 1.0 || over)) {
        *key = k;
        *last = now;
        fprintf(stderr,
                "lugre fit: stage %u/%u (first %.4g s)%s%.0u: iteration %u, %u model runs, "
                "cost %.4g\n",
                st->stage, st->stages, st->horizon, st->stage == 1 ? ", start " : "",
                st->stage == 1 ? st->start + 1 : 0, st->iterations, st->evaluations, st->cost);
    }
}

/* FitStatus every 200 ms until the job is over, FitCancel on Ctrl-C; the last call's code */
static int s_poll(lugri_cli *cli, uint64_t job, int quiet, lugre_fit_status *st)
{
    struct sigaction sa, old;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = s_on_sigint;
    sigemptyset(&sa.sa_mask);
    s_interrupted = 0;
    sigaction(SIGINT, &sa, &old);
    int rc = LUGRE_OK, asked = 0;
    double last = 0;
    uint32_t key = UINT32_MAX;
    for (;;) {
        if (s_interrupted && !asked) {
            asked = 1;
            if (!quiet)
                fprintf(stderr, "lugre fit: cancelling job %llu\n", (unsigned long long)job);
            if ((rc = lugre_client_fit_cancel(cli->client, job, NULL)) != LUGRE_OK)
                break;
        }
        if ((rc = lugre_client_fit_status(cli->client, job, st)) != LUGRE_OK)
            break;
        int over = st->state != LUGRE_FIT_RUNNING;
        if (!quiet)
            s_progress_line(st, over, &key, &last);
        if (over)
            break;
        s_sleep_ms(200);
    }
    sigaction(SIGINT, &old, NULL);
    return rc;
}

int fit_cli_remote(lugri_cli *cli, const lugri_trace *tr, const lugri_fit_spec *fs,
                   const char *preset, const opt_list *set, int quiet, lugri_fit_result *res)
{
    uint64_t job = 0;
    int exit_code = s_submit(cli, tr, fs, preset, set, &job);
    if (exit_code != CLI_EXIT_OK)
        return exit_code;
    exit_code = CLI_EXIT_FAIL;
    lugre_fit_status *st = malloc(sizeof *st);
    if (!quiet)
        fprintf(stderr, "lugre fit: job %llu on the daemon (Ctrl-C cancels it)\n",
                (unsigned long long)job);
    int rc = st ? s_poll(cli, job, quiet, st) : LUGRE_OK;
    if (!st) {
        fprintf(stderr, "lugre fit: out of memory\n");
    } else if (rc != LUGRE_OK) {
        cli_fail(cli, "fit", "fit job", rc);
    } else if (st->state == LUGRE_FIT_FAILED) {
        fprintf(stderr, "lugre fit: %s\n", st->message);
    } else if (st->has_result) {
        s_result(&st->result, fs, res);
        exit_code = CLI_EXIT_OK; /* the caller says "did not converge" (a cancel among it) */
    } else {
        fprintf(stderr, "lugre fit: job %llu ended without a result\n", (unsigned long long)job);
    }
    free(st);
    return exit_code;
}
