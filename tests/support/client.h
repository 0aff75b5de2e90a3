/* client.h: cmocka helpers on the client library for the tests that drive a daemon: a client
 * ready, a patient one, a session's steps checked (include after <cmocka.h>; the test links
 * lugre_client). */
#ifndef LUGRI_TEST_SUPPORT_CLIENT_H
#define LUGRI_TEST_SUPPORT_CLIENT_H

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

#endif
