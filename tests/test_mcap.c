/* test_mcap.c: the MCAP writer (client/common/mcap.c), read back by a small reader here that
 * checks the layout the format asks for: magic at both ends, records as opcode | u64 length |
 * content, the Data End after the messages, a summary that repeats schema and channel with a
 * Statistics record, Summary Offset records that point at each group, and a Footer that points
 * at both. (tests/viewers/test_mcap.mjs reads real recordings with Foxglove's own reader.) */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "mcap.h"
#include "support/fs.h"
#include "trace_mcap.h"

static const unsigned char s_magic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

static uint64_t s_le(const unsigned char *p, int n)
{
    uint64_t v = 0;
    for (int i = n - 1; i >= 0; i--)
        v = v << 8 | p[i];
    return v;
}

typedef struct s_rec {
    unsigned op;
    size_t at, len; /* offset of the opcode, content length */
    const unsigned char *c;
} s_rec;

/* Splits the records between the magics; returns how many. */
static size_t s_records(const unsigned char *b, size_t n, s_rec *out, size_t max)
{
    assert_true(n >= 16);
    assert_memory_equal(b, s_magic, 8);
    assert_memory_equal(b + n - 8, s_magic, 8);
    size_t k = 0;
    for (size_t at = 8; at < n - 8;) {
        assert_true(at + 9 <= n - 8);
        uint64_t len = s_le(b + at + 1, 8);
        assert_true(at + 9 + len <= n - 8);
        assert_true(k < max);
        out[k++] = (s_rec){b[at], at, (size_t)len, b + at + 9};
        at += 9 + (size_t)len;
    }
    return k;
}

/* A fresh scratch directory in dir, and the recording's path in it (fs_rm_rf(dir) after). */
static void s_tmp(char *dir, size_t dlen, char *path, size_t len)
{
    assert_non_null(fs_temp_dir(dir, dlen, "lugre-test-mcap"));
    snprintf(path, len, "%s/t.mcap", dir);
}

static void test_layout(void **state)
{
    (void)state;
    char dir[64], path[80], err[128] = "";
    s_tmp(dir, sizeof dir, path, sizeof path);
    mcap_writer *w = mcap_writer_new(path, "test", err, sizeof err);
    assert_non_null(w);
    uint16_t sid = 0, cid = 0;
    const unsigned char schema[] = {1, 2, 3, 4, 5};
    assert_int_equal(mcap_writer_schema(w, "pkg.Msg", "protobuf", schema, sizeof schema, &sid), 0);
    assert_int_equal(sid, 1);
    mcap_kv meta[] = {{"preset", "paper-fig4"}, {"config_version", "3"}};
    assert_int_equal(mcap_writer_channel(w, sid, "/a", "protobuf", meta, 2, &cid), 0);
    assert_int_equal(cid, 1);
    assert_int_equal(mcap_writer_message(w, 2, 0, 0, 0, "x", 1), -1); /* no such channel */
    for (uint32_t i = 0; i < 3; i++)
        assert_int_equal(
            mcap_writer_message(w, cid, 7 + i, 1000 * (i + 1), 1000 * (i + 1), "abc", i), 0);
    assert_int_equal(mcap_writer_messages(w), 3);
    assert_int_equal(mcap_writer_close(&w, err, sizeof err), 0);
    assert_null(w);

    size_t n;
    unsigned char *b = fs_read_file(path, &n);
    assert_non_null(b);
    s_rec r[32];
    size_t k = s_records(b, n, r, 32);
    static const unsigned ops[] = {0x01, 0x03, 0x04, 0x05, 0x05, 0x05, 0x0F,
                                   0x03, 0x04, 0x0B, 0x0E, 0x0E, 0x0E, 0x02};
    assert_int_equal(k, sizeof ops / sizeof ops[0]);
    for (size_t i = 0; i < k; i++)
        assert_int_equal(r[i].op, ops[i]);
    /* Header: profile "", library "test" */
    assert_int_equal(s_le(r[0].c, 4), 0);
    assert_int_equal(s_le(r[0].c + 4, 4), 4);
    assert_memory_equal(r[0].c + 8, "test", 4);
    /* Schema: id, name, encoding, data */
    assert_int_equal(s_le(r[1].c, 2), 1);
    assert_int_equal(s_le(r[1].c + 2, 4), 7);
    assert_memory_equal(r[1].c + 6, "pkg.Msg", 7);
    assert_int_equal(s_le(r[1].c + 13 + 12, 4), sizeof schema);
    assert_memory_equal(r[1].c + 13 + 16, schema, sizeof schema);
    /* Channel: id, schema id, topic, encoding, metadata map byte length */
    assert_int_equal(s_le(r[2].c, 2), 1);
    assert_int_equal(s_le(r[2].c + 2, 2), 1);
    size_t map_at = 4 + 4 + 2 + 4 + 8;
    assert_int_equal(s_le(r[2].c + map_at, 4), 4 + 6 + 4 + 10 + 4 + 14 + 4 + 1);
    assert_int_equal(r[2].len, map_at + 4 + 47);
    /* Messages: channel, sequence, log time, publish time, data */
    for (int i = 0; i < 3; i++) {
        const unsigned char *c = r[3 + i].c;
        assert_int_equal(s_le(c, 2), 1);
        assert_int_equal(s_le(c + 2, 4), 7 + i);
        assert_int_equal(s_le(c + 6, 8), 1000 * (i + 1));
        assert_int_equal(s_le(c + 14, 8), 1000 * (i + 1));
        assert_int_equal(r[3 + i].len, 22 + (size_t)i);
    }
    /* the summary repeats schema and channel byte for byte */
    assert_int_equal(r[7].len, r[1].len);
    assert_memory_equal(r[7].c, r[1].c, r[1].len);
    assert_memory_equal(r[8].c, r[2].c, r[2].len);
    /* Statistics: 3 messages, 1 schema, 1 channel, times 1000..3000, channel 1: 3 */
    const unsigned char *st = r[9].c;
    assert_int_equal(s_le(st, 8), 3);
    assert_int_equal(s_le(st + 8, 2), 1);
    assert_int_equal(s_le(st + 10, 4), 1);
    assert_int_equal(s_le(st + 26, 8), 1000);
    assert_int_equal(s_le(st + 34, 8), 3000);
    assert_int_equal(s_le(st + 42, 4), 10);
    assert_int_equal(s_le(st + 46, 2), 1);
    assert_int_equal(s_le(st + 48, 8), 3);
    /* Summary Offsets: each group's opcode, start and length */
    const unsigned groups[] = {0x03, 0x04, 0x0B};
    for (int i = 0; i < 3; i++) {
        const unsigned char *o = r[10 + i].c;
        assert_int_equal(o[0], groups[i]);
        assert_int_equal(s_le(o + 1, 8), r[7 + i].at);
        assert_int_equal(s_le(o + 9, 8), 9 + r[7 + i].len);
    }
    /* Footer: summary start, summary offset start, crc 0 */
    assert_int_equal(s_le(r[13].c, 8), r[7].at);
    assert_int_equal(s_le(r[13].c + 8, 8), r[10].at);
    assert_int_equal(s_le(r[13].c + 16, 4), 0);
    free(b);
    assert_int_equal(fs_rm_rf(dir), 0);
}

static void test_unwritable(void **state)
{
    (void)state;
    char err[256] = "";
    assert_null(mcap_writer_new("/nonexistent-dir/x.mcap", "t", err, sizeof err));
    assert_non_null(strstr(err, "/nonexistent-dir/x.mcap"));
    assert_null(trace_mcap_new("/nonexistent-dir/x.mcap", err, sizeof err));
    mcap_writer *w = NULL;
    assert_int_equal(mcap_writer_close(&w, err, sizeof err), 0); /* NULL is fine */
}

static void test_trace_recording(void **state)
{
    (void)state;
    char dir[64], path[80], err[128] = "";
    s_tmp(dir, sizeof dir, path, sizeof path);
    trace_mcap *t = trace_mcap_new(path, err, sizeof err);
    assert_non_null(t);
    lugre_sample s[2] = {{.seq = 5, .t = 0.5, .v = 1}, {.seq = 6, .t = 0.501, .v = 0}};
    assert_int_equal(trace_mcap_samples(t, 9, s, 2), 0); /* a channel without metadata */
    assert_int_equal(trace_mcap_rows(t), 2);
    assert_int_equal(trace_mcap_close(&t, err, sizeof err), 0);
    size_t n;
    unsigned char *b = fs_read_file(path, &n);
    assert_non_null(b);
    s_rec r[32];
    size_t k = s_records(b, n, r, 32);
    assert_true(k >= 5);
    assert_int_equal(r[2].op, 0x04);
    assert_int_equal(s_le(r[2].c + 4, 4), strlen("/lugre/session/9"));
    assert_memory_equal(r[2].c + 8, "/lugre/session/9", strlen("/lugre/session/9"));
    assert_int_equal(r[3].op, 0x05);
    assert_int_equal(s_le(r[3].c + 2, 4), 5);
    assert_int_equal(s_le(r[3].c + 6, 8), 500000000);
    assert_int_equal(s_le(r[4].c + 6, 8), 501000000);
    free(b);
    assert_int_equal(fs_rm_rf(dir), 0);
    assert_int_equal(trace_mcap_time_ns(-1), 0);
    assert_int_equal(trace_mcap_time_ns(0), 0);
    assert_int_equal(trace_mcap_time_ns(1.5), 1500000000);
    assert_int_equal(trace_mcap_time_ns(1e30), UINT64_MAX);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_layout),
                                       cmocka_unit_test(test_unwritable),
                                       cmocka_unit_test(test_trace_recording)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
