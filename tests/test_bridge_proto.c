/* test_bridge_proto.c: the bridge's pure parts (client/bridge): the Foxglove protocol's
 * JSON ops from clients (every malformed one is a typed refusal, never a crash), its binary
 * frames, the advertise with the embedded schema, the decimator, the loopback rule, and a
 * connection's subscriptions with their backfill states. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cJSON.h>
#include <cmocka.h>

#include "bridge_internal.h"
#include "descriptor.h"

static void s_parse(const char *text, fox_op *op)
{
    fox_parse(text, strlen(text), op);
}

static void test_subscribe(void **state)
{
    (void)state;
    fox_op op;
    s_parse("{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":1,\"channelId\":7},"
            "{\"id\":2,\"channelId\":4294967295}]}",
            &op);
    assert_int_equal(op.kind, FOX_SUBSCRIBE);
    assert_int_equal(op.n, 2);
    assert_int_equal(op.subs[0].id, 1);
    assert_int_equal(op.subs[0].channel, 7);
    assert_int_equal(op.subs[1].channel, 4294967295u);
    s_parse("{\"op\":\"unsubscribe\",\"subscriptionIds\":[1,2,3]}", &op);
    assert_int_equal(op.kind, FOX_UNSUBSCRIBE);
    assert_int_equal(op.n, 3);
    assert_int_equal(op.subs[2].id, 3);
    s_parse("{\"op\":\"setParameters\",\"parameters\":[]}", &op);
    assert_int_equal(op.kind, FOX_IGNORED);
    assert_string_equal(op.name, "setParameters");
}

static void test_malformed(void **state)
{
    (void)state;
    static const char *const bad[] = {
        "",
        "not json",
        "[]",
        "{}",
        "{\"op\":3}",
        "{\"op\":\"subscribe\"}",
        "{\"op\":\"subscribe\",\"subscriptions\":{}}",
        "{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":1}]}",
        "{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":-1,\"channelId\":1}]}",
        "{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":1.5,\"channelId\":1}]}",
        "{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":4294967296,\"channelId\":1}]}",
        "{\"op\":\"subscribe\",\"subscriptions\":[{\"id\":\"1\",\"channelId\":1}]}",
        "{\"op\":\"unsubscribe\",\"subscriptionIds\":[\"a\"]}",
        "{\"op\":\"unsubscribe\"}",
        "{\"op\":\"subscribe\",\"subscriptions\":[1]}"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        fox_op op;
        s_parse(bad[i], &op);
        assert_int_equal(op.kind, FOX_BAD);
        assert_true(op.err[0] != '\0');
    }
    /* more subscriptions than one message may carry */
    char big[8192];
    size_t n = (size_t)snprintf(big, sizeof big, "{\"op\":\"subscribe\",\"subscriptions\":[");
    for (int i = 0; i < 100; i++)
        n += (size_t)snprintf(big + n, sizeof big - n, "%s{\"id\":%d,\"channelId\":1}",
                              i ? "," : "", i);
    snprintf(big + n, sizeof big - n, "]}");
    fox_op op;
    s_parse(big, &op);
    assert_int_equal(op.kind, FOX_BAD);
    assert_int_equal(op.n, 64);
    /* not NUL-terminated: the length bounds the parse */
    static const char json[] = "{\"op\":\"unsubscribe\",\"subscriptionIds\":[1]}garbage";
    fox_parse(json, sizeof json - 1 - strlen("garbage"), &op);
    assert_int_equal(op.kind, FOX_UNSUBSCRIBE);
}

static void test_frames(void **state)
{
    (void)state;
    uint8_t b[64];
    size_t n = fox_message_data(b, 0x01020304u, 0x1122334455667788ull, "xyz", 3);
    assert_int_equal(n, 16);
    static const uint8_t want[] = {0x01, 0x04, 0x03, 0x02, 0x01, 0x88, 0x77, 0x66,
                                   0x55, 0x44, 0x33, 0x22, 0x11, 'x',  'y',  'z'};
    assert_memory_equal(b, want, sizeof want);
    assert_int_equal(fox_time(b, 5), FOX_TIME_LEN);
    assert_int_equal(b[0], 0x02);
    assert_int_equal(b[1], 5);
    assert_int_equal(b[8], 0);
}

static void test_json_ops(void **state)
{
    (void)state;
    char *s = fox_advertise(3, "/lugre/session/3");
    cJSON *o = cJSON_Parse(s);
    assert_non_null(o);
    cJSON *c = cJSON_GetArrayItem(cJSON_GetObjectItem(o, "channels"), 0);
    assert_int_equal(cJSON_GetObjectItem(c, "id")->valueint, 3);
    assert_string_equal(cJSON_GetObjectItem(c, "schemaName")->valuestring, "lugre.v1.Sample");
    assert_string_equal(cJSON_GetObjectItem(c, "encoding")->valuestring, "protobuf");
    assert_string_equal(cJSON_GetObjectItem(c, "schemaEncoding")->valuestring, "protobuf");
    size_t b64 = strlen(cJSON_GetObjectItem(c, "schema")->valuestring);
    assert_int_equal(b64, 4 * ((lugre_descriptor_set_len + 2) / 3));
    assert_null(cJSON_GetObjectItem(c, "lugre")); /* a topic alone: no description */
    cJSON_Delete(o);
    free(s);
    /* the session's description after the topic: a "lugre" object, the topic alone */
    s = fox_advertise(4, "/lugre/session/4\nlabel=my run\npreset=paper-fig4");
    o = cJSON_Parse(s);
    c = cJSON_GetArrayItem(cJSON_GetObjectItem(o, "channels"), 0);
    assert_string_equal(cJSON_GetObjectItem(c, "topic")->valuestring, "/lugre/session/4");
    cJSON *meta = cJSON_GetObjectItem(c, "lugre");
    assert_non_null(meta);
    assert_string_equal(cJSON_GetObjectItem(meta, "label")->valuestring, "my run");
    assert_string_equal(cJSON_GetObjectItem(meta, "preset")->valuestring, "paper-fig4");
    cJSON_Delete(o);
    free(s);
    s = fox_status(1, "quote \" and newline \n");
    o = cJSON_Parse(s);
    assert_non_null(o);
    assert_string_equal(cJSON_GetObjectItem(o, "message")->valuestring, "quote \" and newline \n");
    cJSON_Delete(o);
    free(s);
    s = fox_server_info("n", "tcp://x", "1");
    o = cJSON_Parse(s);
    assert_string_equal(cJSON_GetArrayItem(cJSON_GetObjectItem(o, "capabilities"), 0)->valuestring,
                        "time");
    cJSON_Delete(o);
    free(s);
}

static void test_decimator(void **state)
{
    (void)state;
    bridge_decimator d;
    bridge_decimator_init(&d, 1000);
    for (int i = 0; i < 10000; i++) /* dt = 1 / max_rate: every sample */
        assert_true(bridge_decimator_keep(&d, i * 0.001));
    bridge_decimator_init(&d, 1000);
    int kept = 0;
    for (int i = 0; i < 100000; i++) /* 10 kHz for 10 s: 1000 per simulated second */
        kept += bridge_decimator_keep(&d, i * 0.0001);
    assert_int_equal(kept, 10000);
    assert_true(bridge_decimator_keep(&d, 0)); /* a Reset starts afresh */
    bridge_decimator_init(&d, 0);
    for (int i = 0; i < 100; i++)
        assert_true(bridge_decimator_keep(&d, 1e-9 * i));
}

/* A connection's subscriptions: ids once each, the bound, removal by id and by channel, and a
 * backfill's states: live samples held while it is under way, then at the join none closer
 * to its last sample than 1 / --max-rate, a Reset (time far back) sent. */
static void test_subs(void **state)
{
    (void)state;
    static bridge_subs s;
    memset(&s, 0, sizeof s);
    bridge_sub *a = bridge_subs_add(&s, 1, 7);
    assert_non_null(a);
    assert_null(bridge_subs_add(&s, 1, 8)); /* the id is in use */
    assert_non_null(bridge_subs_add(&s, 2, 8));
    assert_non_null(bridge_subs_add(&s, 3, 7));
    bridge_subs_drop_channel(&s, 7);
    assert_int_equal(s.n, 1);
    assert_int_equal(s.v[0].id, 2);
    bridge_subs_remove(&s, 2);
    assert_int_equal(s.n, 0);
    for (uint32_t i = 0; i < BRIDGE_MAX_SUBS; i++)
        assert_non_null(bridge_subs_add(&s, i + 10, 1));
    assert_null(bridge_subs_add(&s, 9, 1));
    s.n = 0;

    const double min_dt = 1e-3; /* --max-rate 1000 */
    bridge_sub *b = bridge_subs_add(&s, 5, 1);
    b->req = 42;
    assert_int_equal(bridge_subs_pending(&s), 1);
    assert_ptr_equal(bridge_subs_by_req(&s, 42), b);
    assert_null(bridge_subs_by_req(&s, 0));
    assert_false(bridge_sub_live(b, 0, min_dt)); /* held: it is in the backfill */
    bridge_sub_backfilled(b, 2000000, min_dt);   /* its last sample at t = 2 ms */
    b->req = 0;
    assert_false(bridge_sub_live(b, 2500000, min_dt)); /* 0.5 ms after it: decimated */
    assert_true(bridge_sub_live(b, 3000000, min_dt));  /* 1 ms after it */
    assert_true(bridge_sub_live(b, 3100000, min_dt));  /* the join is passed: all live */
    bridge_sub_backfilled(b, 2000000, min_dt);
    assert_true(bridge_sub_live(b, 0, min_dt)); /* a Reset */
    bridge_sub_backfilled(b, 2000000, 0);       /* --max-rate 0: nothing dropped */
    assert_true(bridge_sub_live(b, 2000100, 0));
}

static void test_addresses(void **state)
{
    (void)state;
    char h[64];
    int p;
    assert_int_equal(bridge_parse_listen("127.0.0.1:8765", h, sizeof h, &p), 0);
    assert_string_equal(h, "127.0.0.1");
    assert_int_equal(p, 8765);
    assert_int_equal(bridge_parse_listen("[::1]:0", h, sizeof h, &p), 0);
    assert_string_equal(h, "::1");
    assert_int_equal(p, 0);
    static const char *const bad[] = {"",     "8765", "host:",  ":80",     "h:99999",
                                      "h:-1", "h:1x", "::1:80", "[::1]80", "[::1"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
        assert_int_equal(bridge_parse_listen(bad[i], h, sizeof h, &p), -1);
    assert_true(bridge_host_is_loopback("127.0.0.1"));
    assert_true(bridge_host_is_loopback("127.3.2.1"));
    assert_true(bridge_host_is_loopback("::1"));
    assert_true(bridge_host_is_loopback("localhost"));
    assert_false(bridge_host_is_loopback("0.0.0.0"));
    assert_false(bridge_host_is_loopback("::"));
    assert_false(bridge_host_is_loopback("10.0.0.1"));
    assert_false(bridge_host_is_loopback("example.org"));
    assert_true(bridge_zmq_is_local("ipc:///tmp/x"));
    assert_true(bridge_zmq_is_local("tcp://127.0.0.1:5"));
    assert_true(bridge_zmq_is_local("tcp://[::1]:5"));
    assert_false(bridge_zmq_is_local("tcp://*:5"));
    assert_false(bridge_zmq_is_local("tcp://0.0.0.0:5"));
    assert_false(bridge_zmq_is_local("pgm://eth0;239.1.1.1:5"));
    assert_false(bridge_zmq_is_local("inproc://x"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_subscribe), cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_frames),    cmocka_unit_test(test_json_ops),
        cmocka_unit_test(test_decimator), cmocka_unit_test(test_addresses),
        cmocka_unit_test(test_subs)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
