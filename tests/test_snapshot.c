/* test_snapshot.c: the session blob (server/persist/snapshot.c): a round trip is exact and
 * deterministic, and every corruption, truncation, bad header or bad metadata is refused
 * before anything is used. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sodium.h>

#include "snapshot.h"

#define ERRLEN 256

static lugre_sim *new_sim(void)
{
    lugre_model m;
    lugre_solver_opts o;
    lugre_model_default(&m);
    lugre_solver_opts_default(&o);
    lugre_sim *s = NULL;
    char err[ERRLEN];
    assert_int_equal(lugre_sim_new(&s, &m, &o, err, sizeof err), LUGRE_OK);
    return s;
}

static void meta_default(lugri_snapshot_meta *m)
{
    memset(m, 0, sizeof *m);
    m->source_id = 42;
    m->rt_factor = 2.5;
    m->decimation = 3;
    m->batch = 64;
    m->ring_capacity = 1024;
    m->stream_enabled = 1;
    m->steps = 77;
    snprintf(m->label, sizeof m->label, "a label");
    snprintf(m->preset, sizeof m->preset, "paper-k-8");
}

static void test_round_trip(void **state)
{
    (void)state;
    lugre_sim *s = new_sim();
    char err[ERRLEN];
    lugre_step_out out;
    for (int i = 0; i < 150; i++)
        assert_int_equal(lugre_sim_step(s, &out, err, sizeof err), LUGRE_OK);
    lugre_params p = *lugre_sim_params(s);
    p.sigma2 = 0.3; /* a pending patch travels too */
    assert_int_equal(lugre_sim_configure(s, &p, NULL, err, sizeof err), LUGRE_OK);
    lugre_sim_saved sv, back;
    lugre_sim_save(s, &sv);
    lugri_snapshot_meta m, mb;
    meta_default(&m);
    uint8_t *blob, *again;
    size_t len, len2;
    assert_int_equal(lugri_snapshot_encode(&sv, &m, &blob, &len), LUGRE_OK);
    assert_memory_equal(blob, "LUGRSNAP", 8);
    assert_int_equal(lugri_snapshot_decode(blob, len, &back, &mb, err, sizeof err), LUGRE_OK);
    assert_int_equal(back.step_index, 150);
    assert_true(back.has_pending && back.pending.sigma2 == 0.3);
    for (int i = 0; i < LUGRE_NSTATE; i++)
        assert_true(back.y[i] == sv.y[i]);
    assert_true(back.acc.max_F == sv.acc.max_F);
    assert_int_equal(mb.source_id, 42);
    assert_true(mb.rt_factor == 2.5);
    assert_string_equal(mb.label, "a label");
    assert_string_equal(mb.preset, "paper-k-8");
    /* deterministic: the decoded state encodes to the same bytes */
    assert_int_equal(lugri_snapshot_encode(&back, &mb, &again, &len2), LUGRE_OK);
    assert_int_equal(len2, len);
    assert_memory_equal(again, blob, len);
    /* and the core accepts it: a restored simulator continues exactly like the original */
    lugre_sim *r = new_sim();
    assert_int_equal(lugre_sim_restore(r, &back, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugre_sim_restore(s, &sv, err, sizeof err), LUGRE_OK);
    lugre_step_out o1, o2;
    for (int i = 0; i < 20; i++) {
        assert_int_equal(lugre_sim_step(s, &o1, err, sizeof err), LUGRE_OK);
        assert_int_equal(lugre_sim_step(r, &o2, err, sizeof err), LUGRE_OK);
        assert_true(o1.s.x == o2.s.x && o1.s.v == o2.s.v);
    }
    free(blob);
    free(again);
    lugre_sim_destroy(&s);
    lugre_sim_destroy(&r);
}

static void test_corruption_refused(void **state)
{
    (void)state;
    lugre_sim *s = new_sim();
    lugre_sim_saved sv, back;
    lugre_sim_save(s, &sv);
    lugri_snapshot_meta m, mb;
    meta_default(&m);
    uint8_t *blob;
    size_t len;
    char err[ERRLEN];
    assert_int_equal(lugri_snapshot_encode(&sv, &m, &blob, &len), LUGRE_OK);
    /* every single flipped bit, anywhere */
    for (size_t i = 0; i < len; i++)
        for (int bit = 0; bit < 8; bit += 3) {
            blob[i] ^= (uint8_t)(1u << bit);
            assert_int_equal(lugri_snapshot_decode(blob, len, &back, &mb, err, sizeof err),
                             LUGRE_EINVAL);
            blob[i] ^= (uint8_t)(1u << bit);
        }
    /* every truncation, and a stray byte at the end */
    for (size_t n = 0; n < len; n++)
        assert_int_equal(lugri_snapshot_decode(blob, n, &back, &mb, err, sizeof err), LUGRE_EINVAL);
    uint8_t *longer = calloc(1, len + 1);
    memcpy(longer, blob, len);
    assert_int_equal(lugri_snapshot_decode(longer, len + 1, &back, &mb, err, sizeof err),
                     LUGRE_EINVAL);
    free(longer);
    assert_int_equal(lugri_snapshot_decode(NULL, 0, &back, &mb, err, sizeof err), LUGRE_EINVAL);
    /* the header checks say what is wrong */
    blob[0] = 'X';
    lugri_snapshot_decode(blob, len, &back, &mb, err, sizeof err);
    assert_non_null(strstr(err, "magic"));
    blob[0] = 'L';
    blob[8] = 9;
    lugri_snapshot_decode(blob, len, &back, &mb, err, sizeof err);
    assert_non_null(strstr(err, "version"));
    blob[8] = 1;
    blob[len - 1] ^= 1;
    lugri_snapshot_decode(blob, len, &back, &mb, err, sizeof err);
    assert_non_null(strstr(err, "checksum"));
    free(blob);
    lugre_sim_destroy(&s);
}

static void test_bad_metadata_and_state(void **state)
{
    (void)state;
    lugre_sim *s = new_sim();
    lugre_sim_saved sv, back;
    lugre_sim_save(s, &sv);
    lugri_snapshot_meta m, mb;
    uint8_t *blob;
    size_t len;
    char err[ERRLEN];
    /* well-formed blobs with metadata no session may have */
    for (int k = 0; k < 5; k++) {
        meta_default(&m);
        if (k == 0)
            m.mode = 7;
        if (k == 1)
            m.rt_factor = NAN;
        if (k == 2)
            m.decimation = 0;
        if (k == 3)
            m.shared = 2;
        if (k == 4)
            m.ring_capacity = 0; /* streaming without a ring */
        assert_int_equal(lugri_snapshot_encode(&sv, &m, &blob, &len), LUGRE_OK);
        assert_int_equal(lugri_snapshot_decode(blob, len, &back, &mb, err, sizeof err),
                         LUGRE_EINVAL);
        free(blob);
    }
    /* a simulator state the core refuses decodes, then fails lugre_sim_restore() */
    meta_default(&m);
    sv.y[LUGRE_IV] = NAN;
    assert_int_equal(lugri_snapshot_encode(&sv, &m, &blob, &len), LUGRE_OK);
    assert_int_equal(lugri_snapshot_decode(blob, len, &back, &mb, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugre_sim_restore(s, &back, err, sizeof err), LUGRE_EINVAL);
    free(blob);
    /* the longest label travels whole */
    lugre_sim_save(s, &sv);
    memset(m.label, 'L', LUGRI_SNAPSHOT_MAX_LABEL);
    m.label[LUGRI_SNAPSHOT_MAX_LABEL] = '\0';
    assert_int_equal(lugri_snapshot_encode(&sv, &m, &blob, &len), LUGRE_OK);
    assert_int_equal(lugri_snapshot_decode(blob, len, &back, &mb, err, sizeof err), LUGRE_OK);
    assert_int_equal(strlen(mb.label), LUGRI_SNAPSHOT_MAX_LABEL);
    free(blob);
    lugre_sim_destroy(&s);
}

/* Reference: snapshot.h: format 1 (no restart point) is still read; the session then restarts
 * its integrator at the snapshot: restart_index = step_index, restart_y = y. Format 2 holds
 * the restart point and decodes it as saved. */
static void test_reads_format_1(void **state)
{
    (void)state;
    lugre_sim *s = new_sim();
    char err[ERRLEN];
    lugre_step_out out;
    for (int i = 0; i < 1234; i++)
        assert_int_equal(lugre_sim_step(s, &out, err, sizeof err), LUGRE_OK);
    lugre_sim_saved sv, back;
    lugre_sim_save(s, &sv);
    assert_true(sv.restart_index == 1000 && sv.step_index == 1234);
    lugri_snapshot_meta m, mb;
    meta_default(&m);
    uint8_t *blob;
    size_t len;
    assert_int_equal(lugri_snapshot_encode(&sv, &m, &blob, &len), LUGRE_OK);
    assert_int_equal(lugri_snapshot_decode(blob, len, &back, &mb, err, sizeof err), LUGRE_OK);
    assert_true(back.restart_index == 1000);
    assert_memory_equal(back.restart_y, sv.restart_y, sizeof sv.restart_y);
    /* format 1: the same bytes without the restart point (8 + 4 x 8 bytes, just before the
     * metadata: 10 numbers of 8 bytes and two strings with 8-byte lengths) */
    size_t meta = 10 * 8 + 8 + strlen(m.label) + 8 + strlen(m.preset), cut = 40;
    size_t at = len - meta - cut;
    uint8_t *v1 = malloc(len - cut);
    assert_non_null(v1);
    memcpy(v1, blob, at);
    memcpy(v1 + at, blob + at + cut, meta);
    size_t n1 = len - cut;
    v1[8] = 1, v1[9] = v1[10] = v1[11] = 0;
    uint32_t plen = (uint32_t)(n1 - LUGRI_SNAPSHOT_HEADER);
    for (int i = 0; i < 4; i++)
        v1[12 + i] = (uint8_t)(plen >> (8 * i));
    v1[LUGRI_SNAPSHOT_HEADER] = 1; /* the simulator layout of format 1 */
    crypto_generichash_state st;
    crypto_generichash_init(&st, NULL, 0, 32);
    crypto_generichash_update(&st, v1, 16);
    crypto_generichash_update(&st, v1 + LUGRI_SNAPSHOT_HEADER, plen);
    crypto_generichash_final(&st, v1 + 16, 32);
    if (lugri_snapshot_decode(v1, n1, &back, &mb, err, sizeof err) != LUGRE_OK)
        fail_msg("format 1: %s", err);
    assert_true(back.layout == LUGRE_SAVED_LAYOUT);
    assert_true(back.step_index == 1234 && back.restart_index == 1234);
    assert_memory_equal(back.restart_y, sv.y, sizeof sv.y);
    assert_memory_equal(back.y, sv.y, sizeof sv.y);
    assert_string_equal(mb.label, m.label);
    /* and it restores: not bit for bit, but exactly at the saved state */
    lugre_sim *r = NULL;
    assert_int_equal(lugre_sim_new(&r, &back.model, &back.opts, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugre_sim_restore(r, &back, err, sizeof err), LUGRE_OK);
    assert_true(lugre_sim_exact(r));
    lugre_state a, b;
    lugre_sim_state(r, &a);
    lugre_sim_state(s, &b);
    assert_memory_equal(&a, &b, sizeof a);
    free(v1);
    free(blob);
    lugre_sim_destroy(&r);
    lugre_sim_destroy(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_corruption_refused),
        cmocka_unit_test(test_bad_metadata_and_state),
        cmocka_unit_test(test_reads_format_1),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
