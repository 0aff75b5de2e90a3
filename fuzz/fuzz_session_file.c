/* fuzz_session_file.c: snapshot loading, the session file of --state-dir (persist.c,
 * checkpoint.c): bytes -> frame and record checks -> the Snapshot blob inside -> a session
 * rebuilt and added to a live registry (lugri_checkpoint_restore, the daemon's load path),
 * then Get, Step, Snapshot and a loop turn on it. The first byte of an input may ask to
 * reseal the file (and the blob inside it) so that the fields behind the checksums get
 * fuzzed too. */
#include <sodium.h>
#include <stdio.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "checkpoint.h"
#include "fuzz_common.h"
#include "persist.h"
#include "snapshot.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Reseals the blob inside (found by decoding the record) and then the file. */
static void s_reseal(uint8_t *b, size_t n)
{
    lugri_frame_checksum(b, n);
    lugri_persist_record r;
    char err[256];
    if (lugri_persist_decode(b, n, &r, err, sizeof err) == LUGRE_OK && r.snapshot_len) {
        lugri_frame_checksum((uint8_t *)r.snapshot, r.snapshot_len);
        lugri_frame_checksum(b, n);
    }
}

static void s_ref(lugri_service *svc, int body, uint32_t id)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__SessionRef ref = LUGRE__V1__SESSION_REF__INIT;
    ref.session_id = id;
    q.request_id = 77;
    q.body_case = (Lugre__V1__Request__BodyCase)body;
    q.get = &ref;
    uint8_t *buf;
    size_t len = lugre__v1__request__get_packed_size(&q);
    buf = malloc(len ? len : 1);
    lugre__v1__request__pack(&q, buf);
    fuzz_dispatch(svc, buf, len);
    free(buf);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || sodium_init() < 0)
        return 0;
    uint8_t *b = malloc(size);
    if (!b)
        return 0;
    memcpy(b, data + 1, size - 1);
    if (data[0] & 1)
        s_reseal(b, size - 1);
    lugri_service *svc = fuzz_service();
    /* a file's max_internal_steps is clamped to the daemon's limit on load (checkpoint.c) */
    svc->cfg.max_internal_steps = FUZZ_RUN_INTERNAL_STEPS;
    char err[256];
    lugri_persist_record r;
    int rc = lugri_checkpoint_restore(&svc->scope, 0, b, size - 1, err, sizeof err);
    if (rc == LUGRE_OK && lugri_persist_decode(b, size - 1, &r, err, sizeof err) == LUGRE_OK) {
        lugri_session *s = lugri_registry_get(svc->reg, r.id);
        if (!s)
            abort(); /* restored but not there */
        s_ref(svc, LUGRE__V1__REQUEST__BODY_GET, r.id);
        s_ref(svc, LUGRE__V1__REQUEST__BODY_SNAPSHOT, r.id);
        Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
        Lugre__V1__Step st = LUGRE__V1__STEP__INIT;
        st.session_id = r.id;
        st.expected_step = lugre_sim_step_index(lugri_session_sim(s));
        st.count = 2;
        q.request_id = r.has_last ? r.last_request_id : 5;
        q.client_id = r.has_last ? r.last_client_id : 0;
        q.body_case = LUGRE__V1__REQUEST__BODY_STEP;
        q.step = &st;
        size_t len = lugre__v1__request__get_packed_size(&q);
        uint8_t *buf = malloc(len ? len : 1);
        lugre__v1__request__pack(&q, buf);
        fuzz_dispatch(svc, buf, len);
        free(buf);
        lugri_service_tick(svc, 0.2, 0);
        /* what was restored encodes again into a file that restores */
        uint8_t *file;
        size_t flen;
        if ((s = lugri_registry_get(svc->reg, r.id)) &&
            lugri_checkpoint_encode(s, &file, &flen) == LUGRE_OK) {
            lugri_service_drop_session(svc, s);
            if (lugri_checkpoint_restore(&svc->scope, r.id, file, flen, err, sizeof err) !=
                LUGRE_OK) {
                fprintf(stderr, "a restored session's own file does not restore: %s\n", err);
                abort();
            }
            free(file);
        }
    }
    lugri_service_destroy(&svc);
    free(b);
    return 0;
}
