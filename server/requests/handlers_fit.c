/* handlers_fit.c: Fit, FitStatus, FitCancel (docs/fit.md, "In the daemon"). Fit checks the
 * whole request here, on the loop, so that a bad trace or spec is INVALID_ARGUMENT with the
 * field at once (the same checks as `lugre fit`, in the wire library: wire_fit_spec.h), then
 * hands the job to fit_jobs.c. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fit_jobs.h"
#include "handlers.h"
#include "wire_fit_spec.h"

/* The request into *fs and *tr, checked: LUGRE_OK, or the error reply. */
static int s_read(lugri_service *svc, lugri_call *call, const Lugre__V1__Fit *q, lugri_fit_spec *fs,
                  lugri_trace *tr)
{
    char err[320], field[96] = "";
    int rc = lugri_wire_fit_spec_from_msg_checked(q, svc->cfg.fit_max_seconds, fs, field,
                                                  sizeof field, err, sizeof err);
    if (rc == LUGRE_OK)
        rc = lugri_wire_fit_trace_from_msg_checked(q, tr, field, sizeof field, err, sizeof err);
    if (rc == LUGRE_ENOMEM)
        return lugri_reply_nomem(call->rb);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc, field, "%s", err);
    char verr[256];
    if ((rc = lugri_fit_validate(tr, fs, verr, sizeof verr)) != LUGRE_OK) {
        const char *f = strncmp(verr, "--bounds", 8) == 0 ? "bounds"
                        : strncmp(verr, "--free", 6) == 0 ? "free"
                        : strstr(verr, "law")             ? "params"
                                                          : "weights";
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, f, "fit: %s", verr);
    }
    return LUGRE_OK;
}

/* Starts the checked job and replies with its id. */
static int s_start(lugri_service *svc, lugri_call *call, lugri_trace *tr, const lugri_fit_spec *fs)
{
    char err[256];
    uint64_t id = 0;
    size_t n = tr->n;
    int rc = lugri_fit_jobs_start(svc->fit_jobs, call->client, tr, fs, &id, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_reply_fail(call->rb, rc, NULL, "%s", err);
    Lugre__V1__FitReply *r = LUGRI_ARENA_NEW(call->arena, Lugre__V1__FitReply);
    if (!r)
        return lugri_reply_nomem(call->rb); /* the job runs; FitStatus finds it */
    lugre__v1__fit_reply__init(r);
    r->job_id = id;
    call->rb->reply.body_case = LUGRE__V1__REPLY__BODY_FIT;
    call->rb->reply.fit = r;
    LOG_INFO(svc->log, "fit job %llu started: %d parameters, %zu samples", (unsigned long long)id,
             fs->np, n);
    return LUGRE_OK;
}

int lugri_h_fit(lugri_service *svc, lugri_call *call)
{
    const Lugre__V1__Fit *q = call->req->fit;
    if (!q)
        return lugri_reply_fail(call->rb, LUGRE_EPROTO, "body", "fit: empty body");
    lugri_fit_spec *fs = calloc(1, sizeof *fs);
    if (!fs)
        return lugri_reply_nomem(call->rb);
    lugri_trace tr;
    memset(&tr, 0, sizeof tr);
    int rc = s_read(svc, call, q, fs, &tr);
    if (rc == LUGRE_OK && (!svc->fit_jobs || svc->cfg.fit_jobs == 0))
        /* after the checks: a daemon without jobs still says what is wrong with a request
         * (and the fuzzer, which runs none, reaches every check) */
        rc = lugri_reply_fail(call->rb, LUGRE_ELIMIT, NULL,
                              "fit: this daemon runs no fit jobs (--fit-jobs 0)");
    else if (rc == LUGRE_OK)
        rc = s_start(svc, call, &tr, fs);
    lugri_trace_free(&tr);
    free(fs);
    return rc;
}

/* ---- the status reply ------------------------------------------------------------------ */

/* The job's result as the client library's type, which the wire library packs. */
static void s_result(const lugri_fit_job_view *v, lugre_fit_result *out)
{
    const lugri_fit_result *res = &v->res;
    int np = res->np > 0 ? res->np : v->spec.np;
    memset(out, 0, sizeof *out);
    out->np = (size_t)np;
    for (int j = 0; j < np; j++) {
        lugre_fit_param *q = &out->param[j];
        snprintf(q->name, sizeof q->name, "%s", lugri_fit_param_name(v->spec.free[j]));
        q->value = res->value[j];
        q->std_error = res->determined[j] ? res->stderr_[j] : NAN;
        q->start = res->start[j];
        q->determined = res->determined[j] != 0;
        q->bound = res->bound[j];
        q->partner = res->partner[j] >= 0 && res->partner[j] < np ? res->partner[j] : -1;
        q->lo = v->spec.lo[j];
        q->hi = v->spec.hi[j];
        for (int i = 0; i < np; i++)
            out->corr[j][i] = res->corr[j][i];
    }
    for (int c = 0; c < LUGRI_FIT_NCOL; c++) {
        out->rms[c] = res->rms[c];
        out->noise[c] = res->noise[c];
        out->weight[c] = res->weight[c];
    }
    out->cost = res->cost;
    out->converged = res->converged != 0;
    snprintf(out->reason, sizeof out->reason, "%s", res->reason);
    out->iterations = (uint32_t)res->iterations;
    out->evaluations = (uint32_t)res->evaluations;
    out->seconds = res->seconds;
    out->residuals = res->n_residuals;
}

static int s_status_reply(lugri_call *call, const lugri_fit_job_view *v, int cancel)
{
    lugri_wire_fit_status_msg *buf = LUGRI_ARENA_NEW(call->arena, lugri_wire_fit_status_msg);
    if (!buf)
        return lugri_reply_nomem(call->rb);
    lugre_fit_status status, *st = &status;
    *st = (lugre_fit_status){
        .job_id = v->id,
        .state = (lugre_fit_state)v->state,
        .cancel_requested = v->cancel_requested != 0,
        .stage = (uint32_t)v->prog.stage,
        .stages = (uint32_t)v->prog.stages,
        .start = (uint32_t)v->prog.start,
        .iterations = (uint32_t)v->prog.iterations,
        .evaluations = (uint32_t)v->prog.evaluations,
        .horizon = v->prog.horizon,
        .cost = v->prog.cost,
        .elapsed_s = v->elapsed_s,
        .has_result = v->has_result,
    };
    snprintf(st->message, sizeof st->message, "%s", v->message);
    if (v->has_result)
        s_result(v, &st->result);
    Lugre__V1__FitStatusReply *r = lugri_wire_fit_status_to_msg(st, buf); /* copies st */
    call->rb->reply.body_case =
        cancel ? LUGRE__V1__REPLY__BODY_FIT_CANCEL : LUGRE__V1__REPLY__BODY_FIT_STATUS;
    if (cancel)
        call->rb->reply.fit_cancel = r;
    else
        call->rb->reply.fit_status = r;
    return LUGRE_OK;
}

static int s_job_call(lugri_service *svc, lugri_call *call, const Lugre__V1__FitJobRef *q,
                      int cancel)
{
    const char *name = cancel ? "fit_cancel" : "fit_status";
    if (!q)
        return lugri_reply_fail(call->rb, LUGRE_EPROTO, "body", "%s: empty body", name);
    if (q->job_id == 0)
        return lugri_reply_fail(call->rb, LUGRE_EINVAL, "job_id",
                                "%s: job_id is required (ids start at 1)", name);
    lugri_fit_job_view *v = malloc(sizeof *v);
    if (!v)
        return lugri_reply_nomem(call->rb);
    int rc = !svc->fit_jobs ? LUGRE_ENOTFOUND
             : cancel       ? lugri_fit_jobs_cancel(svc->fit_jobs, call->client, q->job_id, v)
                            : lugri_fit_jobs_view(svc->fit_jobs, call->client, q->job_id, v);
    if (rc == LUGRE_ENOTFOUND)
        rc = lugri_reply_fail(call->rb, rc, "job_id",
                              "%s: no fit job %llu of this client (finished jobs are kept "
                              "--fit-keep-seconds %g)",
                              name, (unsigned long long)q->job_id, svc->cfg.fit_keep_seconds);
    else
        rc = s_status_reply(call, v, cancel);
    if (cancel && rc == LUGRE_OK)
        LOG_INFO(svc->log, "fit job %llu: cancel asked", (unsigned long long)q->job_id);
    free(v);
    return rc;
}

int lugri_h_fit_status(lugri_service *svc, lugri_call *call)
{
    return s_job_call(svc, call, call->req->fit_status, 0);
}

int lugri_h_fit_cancel(lugri_service *svc, lugri_call *call)
{
    return s_job_call(svc, call, call->req->fit_cancel, 1);
}
