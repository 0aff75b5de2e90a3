/* requests.h: for the tests of the server's modules, a service in process, and a Request handed
 * to it as a socket would hand it (packed, through lugri_dispatch), its Reply unpacked. */
#ifndef LUGRI_TEST_SUPPORT_REQUESTS_H
#define LUGRI_TEST_SUPPORT_REQUESTS_H

#include <stddef.h>
#include <stdint.h>

#include "dispatch.h"

/* The daemon's default configuration with its log at LUGRE_LOG_ERROR: what the tests of the
 * service start from before they change what they test. */
void req_config(lugre_server_config *c);
/* lugri_service_new on c, *log at c's log level; LUGRE_OK, or its error (the reason printed on
 * stderr). */
int req_service_new(lugri_service **svc, const lugre_server_config *c, lugri_log *log);

/* A cmocka teardown for a test's world, malloc'd, whose first member is its service
 * (lugri_service *svc; a pointer to a struct is one to its first member): the service
 * destroyed, the world freed. */
int req_world_teardown(void **state);

/* *q a Step of session sid: count steps from expected (request id 0); its body in *s. */
void req_step(Lugre__V1__Request *q, Lugre__V1__Step *s, uint32_t sid, uint64_t expected,
              uint32_t count);
/* *q a request whose body is a SessionRef (Get, Destroy, Snapshot, ...: body says which) of
 * session sid (request id 0); the ref in *ref. */
void req_ref(Lugre__V1__Request *q, Lugre__V1__SessionRef *ref, Lugre__V1__Request__BodyCase body,
             uint32_t sid);

/* in[0..len) dispatched as client; the Reply unpacked (the caller frees it with
 * lugre__v1__reply__free_unpacked), or NULL when dispatch or unpacking fails. The reply's
 * bytes stay in *raw, *rawlen (malloc'd, the caller's) when raw is not NULL. */
Lugre__V1__Reply *req_dispatch_bytes(lugri_service *svc, const uint8_t *in, size_t len,
                                     const char *client, uint8_t **raw, size_t *rawlen);
/* q packed and dispatched as client, or as who (lugri_dispatch_as) when who is not NULL;
 * otherwise as req_dispatch_bytes. */
Lugre__V1__Reply *req_dispatch(lugri_service *svc, const Lugre__V1__Request *q, const char *client,
                               const lugri_caller *who, uint8_t **raw, size_t *rawlen);

#endif
