/* calls_batch.c: lugre_client_batch_step(), many sessions stepped in one BatchStep round
 * trip; each item's result or error goes back into its lugre_batch_item. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "client_internal.h"

static void s_item_error(lugre_batch_item *it, const Lugre__V1__Error *e)
{
    it->rc = lugri_wire_error_from_msg(e, &it->error);
}

/* One result into its item: the step, or the item's error. */
static void s_item(lugre_batch_item *it, const Lugre__V1__BatchStepResult *res)
{
    memset(&it->error, 0, sizeof it->error);
    if (res->session_id != it->session_id) {
        s_item_error(it, &(Lugre__V1__Error){.code = LUGRE__V1__ERROR_CODE__INTERNAL,
                                             .message = "result for another session",
                                             .field = "session_id"});
        it->rc = LUGRE_EPROTO;
    } else if (res->error && res->error->code != LUGRE__V1__ERROR_CODE__OK) {
        s_item_error(it, res->error);
    } else if (!res->step) {
        s_item_error(it, &(Lugre__V1__Error){.code = LUGRE__V1__ERROR_CODE__INTERNAL,
                                             .message = "result without a step",
                                             .field = ""});
        it->rc = LUGRE_EPROTO;
    } else {
        it->rc = LUGRE_OK;
        lugri_wire_step_from_msg(res->step, &it->result);
    }
}

/* The BatchStep of the n items, sent: lugre_client_call's outcome. */
static int s_call(lugre_client *c, const lugre_batch_item *items, size_t n, Lugre__V1__Reply **r)
{
    Lugre__V1__Step *st = calloc(n, sizeof *st);
    Lugre__V1__Step **sp = calloc(n, sizeof *sp);
    Lugre__V1__Inputs *in = calloc(n, sizeof *in);
    if (!st || !sp || !in) {
        free(st), free(sp), free(in);
        return lugri_client_fail(c, LUGRE_ENOMEM, NULL, "out of memory");
    }
    for (size_t i = 0; i < n; i++) {
        lugri_wire_step_request_to_msg(&items[i], &st[i], &in[i]);
        sp[i] = &st[i];
    }
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__BatchStep b = LUGRE__V1__BATCH_STEP__INIT;
    b.n_steps = n;
    b.steps = sp;
    req.body_case = LUGRE__V1__REQUEST__BODY_BATCH_STEP;
    req.batch_step = &b;
    int rc = lugre_client_call(c, &req, r);
    free(st), free(sp), free(in);
    return rc;
}

int lugre_client_batch_step(lugre_client *c, lugre_batch_item *items, size_t n, size_t *n_failed)
{
    if (n_failed)
        *n_failed = 0;
    if (n == 0 || !items)
        return lugri_client_fail(c, LUGRE_EINVAL, "steps", "a batch needs at least one item");
    Lugre__V1__Reply *r = NULL;
    int rc = s_call(c, items, n, &r);
    if (rc != LUGRE_OK) {
        lugre_client_reply_free(&r);
        return rc;
    }
    const Lugre__V1__BatchStepReply *br = r->batch_step;
    if (!br || br->n_results != n) {
        size_t got = br ? br->n_results : 0;
        lugre_client_reply_free(&r);
        return lugri_client_fail(c, LUGRE_EPROTO, "steps", "%zu results for %zu items", got, n);
    }
    size_t failed = 0;
    for (size_t i = 0; i < n; i++) {
        s_item(&items[i], br->results[i]);
        failed += items[i].rc != LUGRE_OK;
    }
    lugre_client_reply_free(&r);
    if (n_failed)
        *n_failed = failed;
    return LUGRE_OK;
}
