/* calls_fit.c: Fit, FitStatus, FitCancel (lugre/client.h, "fit jobs"). */
#include <string.h>

#include "client_internal.h"

void lugre_fit_opts_init(lugre_fit_opts *o)
{
    memset(o, 0, sizeof *o);
    for (int c = 0; c < LUGRE_FIT_NCOL; c++)
        o->weight[c] = -1;
}

/* A request above the daemon's limit is refused, and above twice that the daemon drops the
 * connection (no reply, only timeouts): say so here. */
static int s_check_size(lugre_client *c, const Lugre__V1__Request *req)
{
    const lugre_limits *lim = lugre_client_limits(c);
    size_t bytes = lugre__v1__request__get_packed_size(req);
    if (lim && lim->max_message_bytes && bytes > lim->max_message_bytes)
        return lugri_client_fail(c, LUGRE_ELIMIT, "columns",
                                 "the trace makes a request of %zu bytes, above the daemon's "
                                 "limit of %u (lugred --max-message-bytes)",
                                 bytes, lim->max_message_bytes);
    return LUGRE_OK;
}

int lugre_client_fit(lugre_client *c, const lugre_fit_opts *o, uint64_t *job_id)
{
    if (o->n_free > LUGRE_FIT_MAXP)
        return lugri_client_fail(c, LUGRE_EINVAL, "free", "at most %d free parameters",
                                 LUGRE_FIT_MAXP);
    char err[200];
    lugri_wire_params pl;
    int rc = lugri_wire_assignments_to_msg(o->set, o->n_set, &pl, err, sizeof err);
    if (rc != LUGRE_OK)
        return lugri_client_fail(c, rc, "params", "%s", err);
    lugri_wire_fit_msg f;
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    req.body_case = LUGRE__V1__REQUEST__BODY_FIT;
    req.fit = lugri_wire_fit_to_msg(o, &pl, &f);
    Lugre__V1__Reply *r = NULL;
    rc = s_check_size(c, &req);
    if (rc == LUGRE_OK)
        rc = lugre_client_call(c, &req, &r);
    lugri_wire_params_free(&pl);
    if (rc == LUGRE_OK && !r->fit)
        rc = lugri_client_fail(c, LUGRE_EPROTO, NULL, "reply without a body");
    if (rc == LUGRE_OK && job_id)
        *job_id = r->fit->job_id;
    lugre_client_reply_free(&r);
    return rc;
}

static int s_job_call(lugre_client *c, uint64_t job_id, int cancel, lugre_fit_status *out)
{
    Lugre__V1__FitJobRef ref = LUGRE__V1__FIT_JOB_REF__INIT;
    ref.job_id = job_id;
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    req.body_case =
        cancel ? LUGRE__V1__REQUEST__BODY_FIT_CANCEL : LUGRE__V1__REQUEST__BODY_FIT_STATUS;
    if (cancel)
        req.fit_cancel = &ref;
    else
        req.fit_status = &ref;
    Lugre__V1__Reply *r = NULL;
    int rc = lugre_client_call(c, &req, &r);
    const Lugre__V1__FitStatusReply *s =
        rc == LUGRE_OK ? (cancel ? r->fit_cancel : r->fit_status) : NULL;
    if (rc == LUGRE_OK && !s)
        rc = lugri_client_fail(c, LUGRE_EPROTO, NULL, "reply without a body");
    if (rc == LUGRE_OK && out)
        lugri_wire_fit_status_from_msg(s, out);
    lugre_client_reply_free(&r);
    return rc;
}

int lugre_client_fit_status(lugre_client *c, uint64_t job_id, lugre_fit_status *out)
{
    return s_job_call(c, job_id, 0, out);
}

int lugre_client_fit_cancel(lugre_client *c, uint64_t job_id, lugre_fit_status *out)
{
    return s_job_call(c, job_id, 1, out);
}
