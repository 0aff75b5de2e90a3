/* test_fit_jobs.c: Fit, FitStatus, FitCancel through lugri_dispatch() with no socket
 * (server/handlers_fit.c, fit_jobs.c): a job to completion on a small synthetic trace whose
 * result is the in-process engine's for the same input, bit for bit; cancel; each bad input's
 * typed error and field; the limits (jobs per client and in all, time, message size); another
 * client's job is not found; a job nobody polls is cancelled; a running job at shutdown is
 * cancelled and joined. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dispatch.h"
#include "fit.h"
#include "support/replies.h"
#include "support/requests.h"

#define ERRLEN   256
#define DEADLINE 120.0 /* s: generous; a state is waited for, never a time */

typedef struct world {
    lugri_service *svc;
    lugri_log log;
    lugri_trace tr; /* noise-free x, v, l of paper-sigma2-0.2, 4 s */
} world;

static void s_tweak_none(lugre_server_config *c)
{
    (void)c;
}

static void s_tweak_limits(lugre_server_config *c)
{
    c->fit_jobs = 2;
    c->fit_jobs_per_client = 1;
    c->fit_max_seconds = 100;
    c->max_message_bytes = 16384;
}

static void s_tweak_orphan(lugre_server_config *c)
{
    c->fit_orphan_seconds = 1;
}

static void s_tweak_off(lugre_server_config *c)
{
    c->fit_jobs = 0;
}

static int s_setup_with(void **state, void (*tweak)(lugre_server_config *))
{
    world *w = calloc(1, sizeof *w);
    lugre_server_config c;
    req_config(&c);
    tweak(&c);
    if (req_service_new(&w->svc, &c, &w->log) != LUGRE_OK)
        return -1;
    char err[ERRLEN];
    /* the trace: the model's x, v, l at 100 Hz (what the CLI test fits too) */
    lugre_model m;
    if (lugre_model_preset(&m, "paper-sigma2-0.2", err, sizeof err) != LUGRE_OK)
        return -1;
    size_t n = 401;
    lugri_trace *tr = &w->tr;
    tr->n = n;
    tr->t = malloc(n * sizeof(double));
    int cols[3] = {LUGRI_FC_X, LUGRI_FC_V, LUGRI_FC_L};
    for (int k = 0; k < 3; k++)
        tr->col[cols[k]] = malloc(n * sizeof(double));
    for (size_t i = 0; i < n; i++)
        tr->t[i] = 0.01 * (double)i;
    double *out[LUGRI_FIT_NCOL] = {0};
    for (int k = 0; k < 3; k++)
        out[cols[k]] = tr->col[cols[k]];
    if (lugri_fit_simulate(tr, &m, out, err, sizeof err) != LUGRE_OK)
        return -1;
    *state = w;
    return 0;
}

static int setup(void **state)
{
    return s_setup_with(state, s_tweak_none);
}

static int setup_limits(void **state)
{
    return s_setup_with(state, s_tweak_limits);
}

static int setup_orphan(void **state)
{
    return s_setup_with(state, s_tweak_orphan);
}

static int setup_off(void **state)
{
    return s_setup_with(state, s_tweak_off);
}

static int teardown(void **state)
{
    world *w = *state;
    lugri_service_destroy(&w->svc); /* cancels and joins the jobs still running */
    lugri_trace_free(&w->tr);
    free(w);
    return 0;
}

static double s_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void s_sleep_ms(int ms)
{
    struct timespec ts = {.tv_sec = 0, .tv_nsec = ms * 1000000L};
    nanosleep(&ts, NULL);
}

/* ---- building requests ----------------------------------------------------------------- */

typedef struct s_fit_req {
    Lugre__V1__Fit fit;
    Lugre__V1__FitColumn col[8];
    Lugre__V1__FitColumn *colp[8];
    Lugre__V1__Param par[4];
    Lugre__V1__Param *parp[4];
    char *free_names[8];
    Lugre__V1__FitBound bnd[4];
    Lugre__V1__FitBound *bndp[4];
} s_fit_req;

/* The CLI test's small fit: the start sigma1 = 140 (truth 107), sigma1 and Fc free. */
static void s_small(s_fit_req *q, const lugri_trace *tr)
{
    memset(q, 0, sizeof *q);
    lugre__v1__fit__init(&q->fit);
    q->fit.preset = "paper-sigma2-0.2";
    static const char *names[4] = {"t", "x", "v", "l"};
    const double *data[4] = {tr->t, tr->col[LUGRI_FC_X], tr->col[LUGRI_FC_V], tr->col[LUGRI_FC_L]};
    for (int k = 0; k < 4; k++) {
        lugre__v1__fit_column__init(&q->col[k]);
        q->col[k].name = (char *)names[k];
        q->col[k].n_values = tr->n;
        q->col[k].values = (double *)data[k];
        q->colp[k] = &q->col[k];
    }
    q->fit.n_columns = 4;
    q->fit.columns = q->colp;
    lugre__v1__param__init(&q->par[0]);
    q->par[0].name = "sigma1";
    q->par[0].value = 140;
    q->parp[0] = &q->par[0];
    q->fit.n_params = 1;
    q->fit.params = q->parp;
    q->free_names[0] = "sigma1";
    q->free_names[1] = "Fc";
    q->fit.n_free = 2;
    q->fit.free = q->free_names;
    q->fit.starts = 2;
}

/* A fit that runs for long (six parameters, 64 starts of the whole trace, many iterations):
 * for cancel and the limits. */
static void s_long(s_fit_req *q, const lugri_trace *tr)
{
    s_small(q, tr);
    static char *six[6] = {"sigma0", "sigma1", "Fc", "Fs", "vs", "m"};
    memcpy(q->free_names, six, sizeof six);
    q->fit.n_free = 6;
    q->fit.starts = 64;
    q->fit.stages = 1;
    q->fit.max_iterations = 100000;
}

static Lugre__V1__Reply *s_send_fit(world *w, s_fit_req *q, const char *client)
{
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    req.request_id = 1;
    req.body_case = LUGRE__V1__REQUEST__BODY_FIT;
    req.fit = &q->fit;
    Lugre__V1__Reply *r = req_dispatch(w->svc, &req, client, NULL, NULL, NULL);
    assert_non_null(r);
    return r;
}

static uint64_t s_start(world *w, s_fit_req *q, const char *client)
{
    Lugre__V1__Reply *r = s_send_fit(w, q, client);
    assert_ok(r);
    assert_int_equal(r->body_case, LUGRE__V1__REPLY__BODY_FIT);
    uint64_t id = r->fit->job_id;
    assert_true(id > 0);
    lugre__v1__reply__free_unpacked(r, NULL);
    return id;
}

static Lugre__V1__Reply *s_job(world *w, uint64_t id, const char *client, int cancel)
{
    Lugre__V1__FitJobRef ref = LUGRE__V1__FIT_JOB_REF__INIT;
    ref.job_id = id;
    Lugre__V1__Request req = LUGRE__V1__REQUEST__INIT;
    req.request_id = 2;
    req.body_case =
        cancel ? LUGRE__V1__REQUEST__BODY_FIT_CANCEL : LUGRE__V1__REQUEST__BODY_FIT_STATUS;
    if (cancel)
        req.fit_cancel = &ref;
    else
        req.fit_status = &ref;
    Lugre__V1__Reply *r = req_dispatch(w->svc, &req, client, NULL, NULL, NULL);
    assert_non_null(r);
    return r;
}

/* FitStatus until the job's state is not RUNNING (or, with min_iterations, until it has
 * made that many iterations); the last reply (the caller frees it). */
static Lugre__V1__Reply *s_wait(world *w, uint64_t id, const char *client, uint32_t min_iter)
{
    double t0 = s_now();
    for (;;) {
        Lugre__V1__Reply *r = s_job(w, id, client, 0);
        assert_ok(r);
        const Lugre__V1__FitStatusReply *s = r->fit_status;
        assert_non_null(s);
        if (s->state != LUGRE__V1__FIT_STATE__FIT_RUNNING ||
            (min_iter && s->iterations >= min_iter))
            return r;
        lugre__v1__reply__free_unpacked(r, NULL);
        if (s_now() - t0 > DEADLINE)
            fail_msg("fit job %llu still running after %g s", (unsigned long long)id, DEADLINE);
        s_sleep_ms(10);
    }
}

/* ---- tests ----------------------------------------------------------------------------- */

static void test_job_equals_engine(void **state)
{
    world *w = *state;
    s_fit_req q;
    s_small(&q, &w->tr);
    uint64_t id = s_start(w, &q, "peer:a");
    Lugre__V1__Reply *r = s_wait(w, id, "peer:a", 0);
    const Lugre__V1__FitStatusReply *s = r->fit_status;
    assert_int_equal(s->state, LUGRE__V1__FIT_STATE__FIT_DONE);
    assert_int_equal(s->job_id, id);
    assert_non_null(s->result);
    const Lugre__V1__FitResult *res = s->result;
    assert_true(res->converged);
    assert_true(s->iterations > 0 && s->stages > 0); /* progress was published */
    /* the same input to the engine in this process */
    lugri_fit_spec sp;
    memset(&sp, 0, sizeof sp);
    char err[ERRLEN];
    assert_int_equal(lugre_model_preset(&sp.model, "paper-sigma2-0.2", err, sizeof err), LUGRE_OK);
    sp.model.p.sigma1 = 140;
    sp.np = 2;
    sp.free[0] = lugri_fit_param_find("sigma1");
    sp.free[1] = lugri_fit_param_find("Fc");
    for (int j = 0; j < 2; j++)
        lugri_fit_default_bounds(sp.free[j], lugri_fit_param_get(&sp.model.p, sp.free[j]),
                                 &sp.lo[j], &sp.hi[j]);
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        sp.weight[c] = -1;
    sp.starts = 2;
    lugri_fit_result *e = calloc(1, sizeof *e);
    assert_int_equal(lugri_fit_run(&w->tr, &sp, e, err, sizeof err), LUGRE_OK);
    assert_int_equal(res->n_parameters, 2);
    for (int j = 0; j < 2; j++) {
        const Lugre__V1__FitParameter *p = res->parameters[j];
        assert_string_equal(p->name, lugri_fit_param_name(sp.free[j]));
        assert_true(p->value == e->value[j]);
        assert_true(p->start == e->start[j]);
        assert_int_equal(p->determined, e->determined[j]);
        if (e->determined[j])
            assert_true(p->std_error == e->stderr_[j]);
        assert_true(p->lo == sp.lo[j] && p->hi == sp.hi[j]);
        for (int k = 0; k < 2; k++)
            assert_true(res->correlation[j * 2 + k] == e->corr[j][k]);
    }
    assert_true(fabs(res->parameters[0]->value / 107 - 1) < 1e-3); /* sigma1 recovered */
    assert_true(res->cost == e->cost);
    assert_int_equal(res->converged, e->converged);
    assert_int_equal(res->iterations, e->iterations);
    assert_int_equal(res->evaluations, e->evaluations);
    assert_string_equal(res->reason, e->reason);
    assert_int_equal(res->residuals, e->n_residuals);
    assert_int_equal(res->n_columns, 3); /* x, v, l */
    for (size_t i = 0; i < res->n_columns; i++) {
        int c = -1;
        for (int k = 0; k < LUGRI_FIT_NCOL; k++)
            if (strcmp(res->columns[i]->name, lugri_fit_col_names[k]) == 0)
                c = k;
        assert_true(c >= 0);
        assert_true(res->columns[i]->rms == e->rms[c]);
        assert_true(res->columns[i]->noise == e->noise[c]);
        assert_true(res->columns[i]->weight == e->weight[c]);
    }
    free(e);
    lugre__v1__reply__free_unpacked(r, NULL);
    /* a finished job is still there (--fit-keep-seconds), and cancelling it changes nothing */
    r = s_job(w, id, "peer:a", 1);
    assert_ok(r);
    assert_int_equal(r->body_case, LUGRE__V1__REPLY__BODY_FIT_CANCEL);
    assert_int_equal(r->fit_cancel->state, LUGRE__V1__FIT_STATE__FIT_DONE);
    lugre__v1__reply__free_unpacked(r, NULL);
}

static void test_cancel(void **state)
{
    world *w = *state;
    s_fit_req q;
    s_long(&q, &w->tr);
    uint64_t id = s_start(w, &q, "peer:a");
    Lugre__V1__Reply *r = s_wait(w, id, "peer:a", 1); /* it is running: an iteration made */
    assert_int_equal(r->fit_status->state, LUGRE__V1__FIT_STATE__FIT_RUNNING);
    lugre__v1__reply__free_unpacked(r, NULL);
    r = s_job(w, id, "peer:a", 1);
    assert_ok(r);
    assert_true(r->fit_cancel->cancel_requested);
    lugre__v1__reply__free_unpacked(r, NULL);
    r = s_wait(w, id, "peer:a", 0);
    const Lugre__V1__FitStatusReply *s = r->fit_status;
    assert_int_equal(s->state, LUGRE__V1__FIT_STATE__FIT_CANCELLED);
    assert_non_null(s->result); /* the estimate when it stopped */
    assert_false(s->result->converged);
    assert_string_equal(s->result->reason, "cancelled");
    assert_int_equal(s->result->n_parameters, 6);
    lugre__v1__reply__free_unpacked(r, NULL);
}

static void s_expect(world *w, s_fit_req *q, int code, const char *field, const char *text)
{
    Lugre__V1__Reply *r = s_send_fit(w, q, "peer:a");
    assert_error(r, code, field);
    if (text && !strstr(r->error->message, text))
        fail_msg("'%s' lacks '%s'", r->error->message, text);
    lugre__v1__reply__free_unpacked(r, NULL);
}

static void test_bad_inputs(void **state)
{
    world *w = *state;
    s_fit_req q;
    enum { INV = LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT };
    /* no t */
    s_small(&q, &w->tr);
    q.col[0].name = "x";
    s_expect(w, &q, INV, "columns", "no column t");
    /* NaN */
    s_small(&q, &w->tr);
    double *x = malloc(w->tr.n * sizeof *x);
    memcpy(x, w->tr.col[LUGRI_FC_X], w->tr.n * sizeof *x);
    x[7] = NAN;
    q.col[1].values = x;
    s_expect(w, &q, INV, "columns.x", "not a finite number");
    /* decreasing time */
    s_small(&q, &w->tr);
    double *t = malloc(w->tr.n * sizeof *t);
    memcpy(t, w->tr.t, w->tr.n * sizeof *t);
    t[10] = t[8];
    q.col[0].values = t;
    s_expect(w, &q, INV, "columns.t", "does not increase");
    /* a column of the wrong length */
    s_small(&q, &w->tr);
    q.col[2].n_values = w->tr.n - 1;
    s_expect(w, &q, INV, "columns.v", "has 400 values where t has 401");
    /* an unknown column, a repeated one */
    s_small(&q, &w->tr);
    q.col[3].name = "q";
    s_expect(w, &q, INV, "columns", "unknown column 'q'");
    s_small(&q, &w->tr);
    q.col[3].name = "x";
    s_expect(w, &q, INV, "columns.x", "given twice");
    /* an unknown --free name, one that cannot be fitted, none */
    s_small(&q, &w->tr);
    q.free_names[1] = "sigmaX";
    s_expect(w, &q, INV, "free", "free sigmaX: unknown parameter");
    s_small(&q, &w->tr);
    q.fit.n_free = 0;
    s_expect(w, &q, INV, "free", NULL);
    /* bounds that exclude the start, bounds of a parameter not free */
    s_small(&q, &w->tr);
    lugre__v1__fit_bound__init(&q.bnd[0]);
    q.bnd[0].name = "sigma1";
    q.bnd[0].lo = 3000;
    q.bnd[0].hi = 4000;
    q.bndp[0] = &q.bnd[0];
    q.fit.n_bounds = 1;
    q.fit.bounds = q.bndp;
    s_expect(w, &q, INV, "bounds", "exclude the start");
    q.bnd[0].name = "sigma0";
    s_expect(w, &q, INV, "bounds", "not among the free");
    /* a parameter that starts at 0 (the engine's own check, said at once) */
    s_small(&q, &w->tr);
    q.par[0].name = "sigma2";
    q.par[0].value = 0;
    q.free_names[1] = "sigma2";
    s_expect(w, &q, INV, "free", "must start above 0");
    /* an unknown preset, a bad parameter */
    s_small(&q, &w->tr);
    q.fit.preset = "no-such-preset";
    s_expect(w, &q, LUGRE__V1__ERROR_CODE__NOT_FOUND, "preset", NULL);
    /* job ids: 0, and one that was never made */
    Lugre__V1__Reply *r = s_job(w, 0, "peer:a", 0);
    assert_error(r, INV, "job_id");
    lugre__v1__reply__free_unpacked(r, NULL);
    r = s_job(w, 12345, "peer:a", 1);
    assert_error(r, LUGRE__V1__ERROR_CODE__NOT_FOUND, "job_id");
    lugre__v1__reply__free_unpacked(r, NULL);
    free(x);
    free(t);
}

static void test_limits(void **state)
{
    world *w = *state;
    enum { EXH = LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED };
    s_fit_req q;
    /* a time limit above the daemon's */
    s_long(&q, &w->tr);
    q.fit.max_seconds = 101;
    s_expect(w, &q, EXH, "max_seconds", "--fit-max-seconds");
    /* a trace above the message size: the request is refused as any other */
    s_long(&q, &w->tr); /* 4 x 401 doubles: 12.8 kB with the rest */
    double big[2048] = {0};
    for (int i = 0; i < 2048; i++)
        big[i] = 0.001 * i;
    for (int k = 0; k < 4; k++) {
        q.col[k].values = big;
        q.col[k].n_values = 2048;
    }
    Lugre__V1__Reply *r = s_send_fit(w, &q, "peer:a");
    assert_int_equal(reply_code(r), EXH);
    assert_non_null(strstr(r->error->message, "--max-message-bytes"));
    lugre__v1__reply__free_unpacked(r, NULL);
    /* one job per client, two in all */
    s_long(&q, &w->tr);
    uint64_t a = s_start(w, &q, "peer:a");
    s_expect(w, &q, EXH, NULL, "--fit-jobs-per-client 1");
    uint64_t b = s_start(w, &q, "peer:b");
    r = s_send_fit(w, &q, "peer:c");
    assert_error(r, EXH, NULL);
    assert_non_null(strstr(r->error->message, "--fit-jobs 2"));
    lugre__v1__reply__free_unpacked(r, NULL);
    /* a's job is a's: b and c neither see nor cancel it */
    r = s_job(w, a, "peer:b", 0);
    assert_error(r, LUGRE__V1__ERROR_CODE__NOT_FOUND, "job_id");
    lugre__v1__reply__free_unpacked(r, NULL);
    r = s_job(w, a, "peer:c", 1);
    assert_error(r, LUGRE__V1__ERROR_CODE__NOT_FOUND, "job_id");
    lugre__v1__reply__free_unpacked(r, NULL);
    r = s_job(w, a, "peer:a", 0);
    assert_ok(r);
    assert_false(r->fit_status->cancel_requested);
    lugre__v1__reply__free_unpacked(r, NULL);
    /* a cancelled job frees its client's slot once it ended */
    r = s_job(w, a, "peer:a", 1);
    assert_ok(r);
    lugre__v1__reply__free_unpacked(r, NULL);
    lugre__v1__reply__free_unpacked(s_wait(w, a, "peer:a", 0), NULL);
    uint64_t a2 = s_start(w, &q, "peer:a");
    assert_true(a2 > b);
    uint32_t running = 0, held = 0;
    lugri_fit_jobs_count(w->svc->fit_jobs, &running, &held);
    assert_int_equal(running, 2);
    assert_int_equal(held, 3);
    /* b and a2 are still running: teardown cancels and joins them */
}

/* A job nobody asks about (its client is gone) is cancelled after --fit-orphan-seconds. */
static void test_orphan(void **state)
{
    world *w = *state;
    s_fit_req q;
    s_long(&q, &w->tr);
    uint64_t id = s_start(w, &q, "peer:a");
    double t0 = s_now();
    uint32_t running = 1;
    while (running) { /* counting looks at the jobs without asking about one */
        lugri_fit_jobs_count(w->svc->fit_jobs, &running, NULL);
        if (s_now() - t0 > DEADLINE)
            fail_msg("the orphaned job still runs after %g s", DEADLINE);
        s_sleep_ms(20);
    }
    Lugre__V1__Reply *r = s_job(w, id, "peer:a", 0);
    assert_ok(r);
    assert_int_equal(r->fit_status->state, LUGRE__V1__FIT_STATE__FIT_CANCELLED);
    assert_non_null(strstr(r->fit_status->message, "--fit-orphan-seconds"));
    lugre__v1__reply__free_unpacked(r, NULL);
}

static void test_off(void **state)
{
    world *w = *state;
    s_fit_req q;
    s_small(&q, &w->tr);
    s_expect(w, &q, LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED, NULL, "--fit-jobs 0");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_job_equals_engine, setup, teardown),
        cmocka_unit_test_setup_teardown(test_cancel, setup, teardown),
        cmocka_unit_test_setup_teardown(test_bad_inputs, setup, teardown),
        cmocka_unit_test_setup_teardown(test_limits, setup_limits, teardown),
        cmocka_unit_test_setup_teardown(test_orphan, setup_orphan, teardown),
        cmocka_unit_test_setup_teardown(test_off, setup_off, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
