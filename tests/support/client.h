/* client.h: cmocka helpers on the client library for the tests that drive a daemon: a client
 * ready, a patient one, a session's steps checked, a worker's client ended (include after
 * <cmocka.h>; the test links lugre_client). */
#ifndef LUGRI_TEST_SUPPORT_CLIENT_H
#define LUGRI_TEST_SUPPORT_CLIENT_H

#include <stdio.h>

#include "lugre/client.h"

/* A client of ep with the default options, its first Hello answered (asserted). */
static inline lugre_client *client_ready(const char *ep)
{
    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, ep, NULL), LUGRE_OK);
    lugre_hello_info h;
    assert_int_equal(lugre_client_hello(c, &h), LUGRE_OK);
    return c;
}

/* A client of ep that gets through dropped replies by retrying (150 ms, 40 retries). */
static inline lugre_client *client_patient(const char *ep)
{
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.timeout_ms = 150;
    o.retries = 40;
    lugre_client *c = NULL;
    assert_int_equal(lugre_client_new(&c, ep, &o), LUGRE_OK);
    return c;
}

/* Session id is exactly at step `asked`, and took as many steps: none applied twice. */
static inline void client_assert_steps(lugre_client *c, uint32_t id, uint64_t asked)
{
    lugre_session_detail det;
    assert_int_equal(lugre_client_get(c, id, &det), LUGRE_OK);
    assert_int_equal(det.info.step_index, asked);
    assert_int_equal(det.counters.steps, asked); /* none applied twice */
}

/* The end of a worker thread's client c: when rc says it failed and msg says nothing yet, the
 * client's last error (or "new": there was none) into msg; its counters into *k; c destroyed. */
static inline void client_worker_end(lugre_client **c, int rc, char *msg, size_t len,
                                     lugre_client_counters *k)
{
    if (rc != LUGRE_OK && !msg[0])
        snprintf(msg, len, "%s", *c ? lugre_client_last_error(*c)->message : "new");
    if (*c)
        lugre_client_counters_get(*c, k);
    lugre_client_destroy(c);
}

#endif
