/* requests.c: see requests.h. */
#include "requests.h"

#include <stdio.h>
#include <stdlib.h>

void req_config(lugre_server_config *c)
{
    lugre_server_config_default(c);
    c->log_level = LUGRE_LOG_ERROR;
}

int req_service_new(lugri_service **svc, const lugre_server_config *c, lugri_log *log)
{
    log->level = c->log_level;
    char err[256];
    int rc = lugri_service_new(svc, c, log, err, sizeof err);
    if (rc != LUGRE_OK)
        fprintf(stderr, "lugri_service_new: %s\n", err);
    return rc;
}

int req_world_teardown(void **state)
{
    lugri_service **svc = *state; /* the world's first member */
    lugri_service_destroy(svc);
    free(*state);
    *state = NULL;
    return 0;
}

void req_step(Lugre__V1__Request *q, Lugre__V1__Step *s, uint32_t sid, uint64_t expected,
              uint32_t count)
{
    *s = (Lugre__V1__Step)LUGRE__V1__STEP__INIT;
    s->session_id = sid, s->expected_step = expected, s->count = count;
    *q = (Lugre__V1__Request)LUGRE__V1__REQUEST__INIT;
    q->body_case = LUGRE__V1__REQUEST__BODY_STEP;
    q->step = s;
}

void req_ref(Lugre__V1__Request *q, Lugre__V1__SessionRef *ref, Lugre__V1__Request__BodyCase body,
             uint32_t sid)
{
    *ref = (Lugre__V1__SessionRef)LUGRE__V1__SESSION_REF__INIT;
    ref->session_id = sid;
    *q = (Lugre__V1__Request)LUGRE__V1__REQUEST__INIT;
    q->body_case = body;
    q->get = ref; /* the bodies are one union: every SessionRef one is this pointer */
}

static Lugre__V1__Reply *s_unpack(uint8_t *out, size_t n, uint8_t **raw, size_t *rawlen)
{
    Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, n, out);
    if (r && raw) {
        *raw = out;
        *rawlen = n;
    } else {
        free(out);
    }
    return r;
}

Lugre__V1__Reply *req_dispatch_bytes(lugri_service *svc, const uint8_t *in, size_t len,
                                     const char *client, uint8_t **raw, size_t *rawlen)
{
    uint8_t *out = NULL;
    size_t n = 0;
    if (lugri_dispatch(svc, in, len, client, &out, &n) != LUGRE_OK)
        return NULL;
    return s_unpack(out, n, raw, rawlen);
}

Lugre__V1__Reply *req_dispatch(lugri_service *svc, const Lugre__V1__Request *q, const char *client,
                               const lugri_caller *who, uint8_t **raw, size_t *rawlen)
{
    uint8_t *buf, *out = NULL;
    size_t len, n = 0;
    if (lugri_codec_pack(&q->base, &buf, &len) != LUGRE_OK)
        return NULL;
    int rc = who ? lugri_dispatch_as(svc, buf, len, who, &out, &n)
                 : lugri_dispatch(svc, buf, len, client, &out, &n);
    free(buf);
    if (rc != LUGRE_OK)
        return NULL;
    return s_unpack(out, n, raw, rawlen);
}
