/* fuzz_common.c: see fuzz_common.h. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec.h"
#include "dispatch.h"
#include "fuzz_common.h"

static lugri_log s_log; /* errors only, to /dev/null: the fuzzer's output stays readable */

static int s_sink(void *ud, const void *topic, size_t tlen, const void *data, size_t len)
{
    (void)ud;
    /* every published batch must decode */
    if (tlen < 3 || memcmp(topic, "s/", 2) != 0)
        abort();
    Lugre__V1__TraceBatch *b = lugre__v1__trace_batch__unpack(NULL, len, data);
    if (!b)
        abort();
    lugre__v1__trace_batch__free_unpacked(b, NULL);
    return 0;
}

void fuzz_config(lugre_server_config *c)
{
    lugre_server_config_default(c);
    c->log_level = LUGRE_LOG_ERROR;
    c->max_message_bytes = 65536;
    c->max_sessions = 16;
    c->max_sessions_per_client = 8;
    c->max_steps_per_request = 64;
    c->max_samples_per_batch = 128;
    c->default_batch_samples = 16;
    c->default_ring_capacity = 256;
    c->max_ring_capacity = 1024;
    c->run_slice_ms = 0.2;
    c->max_step_ms = 20; /* no input may hold the loop: the daemon's own limits */
    c->max_internal_steps = 100000;
    c->retry_cache_clients = 4; /* small: inputs of a few clients reach its evictions */
    c->retry_cache_kib = 4;
    c->fit_jobs = 0; /* a Fit is checked whole, then refused: no job threads, whose timing
                      * would make a run depend on the machine */
}

void fuzz_dispatch(lugri_service *svc, const uint8_t *data, size_t len)
{
    uint8_t *out = NULL;
    size_t n = 0;
    if (lugri_dispatch(svc, data, len, "fuzz", &out, &n) != LUGRE_OK)
        return; /* out of memory: allowed */
    Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, n, out);
    if (!r)
        abort(); /* the daemon sent bytes that are not a Reply */
    Lugre__V1__Request *q = lugre__v1__request__unpack(NULL, len, data);
    if (q && len <= svc->cfg.max_message_bytes && r->request_id != q->request_id)
        abort(); /* a reply that does not name its request */
    if (r->error && r->error->code && r->body_case != LUGRE__V1__REPLY__BODY__NOT_SET)
        abort(); /* an error with a body */
    if (q)
        lugre__v1__request__free_unpacked(q, NULL);
    lugre__v1__reply__free_unpacked(r, NULL);
    free(out);
}

void fuzz_request(lugri_service *svc, void *request, uint8_t **out, size_t *outlen)
{
    Lugre__V1__Request *q = request;
    uint8_t *buf, *rep;
    size_t len, n;
    if (lugri_codec_pack(&q->base, &buf, &len) != LUGRE_OK)
        abort();
    if (lugri_dispatch(svc, buf, len, "fuzz", &rep, &n) != LUGRE_OK)
        abort();
    free(buf);
    Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, n, rep);
    if (!r || (r->error && r->error->code)) {
        fprintf(stderr, "fuzz setup: request %d failed: %s\n", (int)q->body_case,
                r && r->error ? r->error->message : "undecodable reply");
        abort();
    }
    lugre__v1__reply__free_unpacked(r, NULL);
    if (out) {
        *out = rep;
        *outlen = n;
    } else {
        free(rep);
    }
}

static void s_create(lugri_service *svc, int stream, int realtime, uint32_t ring)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    Lugre__V1__StreamSettings st = LUGRE__V1__STREAM_SETTINGS__INIT;
    st.enabled = stream;
    c.stream = &st;
    c.ring_capacity = ring;
    c.mode = realtime ? LUGRE__V1__MODE__REALTIME : LUGRE__V1__MODE__LOCKSTEP;
    q.request_id = 1;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &c;
    fuzz_request(svc, &q, NULL, NULL);
}

lugri_service *fuzz_service(void)
{
    static FILE *devnull;
    if (!devnull)
        devnull = fopen("/dev/null", "w");
    s_log.level = LUGRE_LOG_ERROR;
    s_log.out = devnull;
    lugre_server_config c;
    fuzz_config(&c);
    lugri_service *svc = NULL;
    char err[256];
    if (lugri_service_new(&svc, &c, &s_log, err, sizeof err) != LUGRE_OK)
        abort();
    lugri_service_set_sink(svc, s_sink, NULL);
    s_create(svc, 1, 0, 64); /* 1 */
    s_create(svc, 0, 1, 0);  /* 2 */
    s_create(svc, 0, 0, 32); /* 3 */
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Run run = LUGRE__V1__RUN__INIT;
    run.session_id = 2, run.stop = 1;
    q.request_id = 3;
    q.body_case = LUGRE__V1__REQUEST__BODY_RUN;
    q.run = &run;
    fuzz_request(svc, &q, NULL, NULL);
    run.session_id = 3, run.stop = 0, run.until = 0.05;
    q.request_id = 4;
    fuzz_request(svc, &q, NULL, NULL);
    return svc;
}
