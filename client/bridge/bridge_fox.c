/* bridge_fox.c: the Foxglove WebSocket protocol (v1) as this server speaks it. Text frames
 * are JSON objects with an "op"; binary frames are little-endian: message data = 0x01 | u32
 * subscription id | u64 log time ns | payload, time = 0x02 | u64 ns. Channels carry
 * lugre.v1.Sample as protobuf with the FileDescriptorSet as a base64 schema. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cJSON.h>
#include <libwebsockets.h>

#include "bridge_internal.h"
#include "descriptor.h"

static char *s_print(cJSON *o)
{
    char *s = o ? cJSON_PrintUnformatted(o) : NULL;
    cJSON_Delete(o);
    return s;
}

char *fox_server_info(const char *name, const char *lugred, const char *session_id)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "op", "serverInfo");
    cJSON_AddStringToObject(o, "name", name);
    cJSON *caps = cJSON_AddArrayToObject(o, "capabilities");
    cJSON_AddItemToArray(caps, cJSON_CreateString("time"));
    cJSON_AddArrayToObject(o, "supportedEncodings");
    cJSON *meta = cJSON_AddObjectToObject(o, "metadata");
    cJSON_AddStringToObject(meta, "lugred", lugred ? lugred : "");
    cJSON_AddStringToObject(meta, "schema", LUGRE_SAMPLE_SCHEMA);
    cJSON_AddStringToObject(o, "sessionId", session_id);
    return s_print(o);
}

/* The schema, base64, computed on first use (the WebSocket thread only). */
static const char *s_schema_b64(void)
{
    static char *b64;
    if (!b64) {
        size_t n = 4 * ((lugre_descriptor_set_len + 2) / 3) + 8;
        b64 = malloc(n);
        if (b64 && lws_b64_encode_string((const char *)lugre_descriptor_set,
                                         (int)lugre_descriptor_set_len, b64, (int)n) < 0) {
            free(b64);
            b64 = NULL;
        }
    }
    return b64;
}

char *fox_advertise(uint32_t channel, const char *topic)
{
    const char *schema = s_schema_b64();
    if (!schema)
        return NULL;
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "op", "advertise");
    cJSON *chs = cJSON_AddArrayToObject(o, "channels");
    cJSON *c = cJSON_CreateObject();
    cJSON_AddItemToArray(chs, c);
    cJSON_AddNumberToObject(c, "id", channel);
    const char *nl = strchr(topic, '\n');
    char name[HUB_DATA_MAX + 1];
    snprintf(name, sizeof name, "%.*s", nl ? (int)(nl - topic) : (int)strlen(topic), topic);
    cJSON_AddStringToObject(c, "topic", name);
    if (nl) { /* "\nNAME=VALUE" lines: the session's description */
        cJSON *meta = cJSON_AddObjectToObject(c, "lugre");
        for (const char *p = nl + 1; *p;) {
            const char *end = strchr(p, '\n'), *eq = strchr(p, '=');
            size_t n = end ? (size_t)(end - p) : strlen(p);
            if (eq && (size_t)(eq - p) < n) {
                char key[64], val[HUB_DATA_MAX + 1];
                snprintf(key, sizeof key, "%.*s", (int)(eq - p), p);
                snprintf(val, sizeof val, "%.*s", (int)(n - (size_t)(eq - p) - 1), eq + 1);
                cJSON_AddStringToObject(meta, key, val);
            }
            p += n + (end != NULL);
        }
    }
    cJSON_AddStringToObject(c, "encoding", "protobuf");
    cJSON_AddStringToObject(c, "schemaName", LUGRE_SAMPLE_SCHEMA);
    cJSON_AddStringToObject(c, "schema", schema);
    cJSON_AddStringToObject(c, "schemaEncoding", "protobuf");
    return s_print(o);
}

char *fox_unadvertise(uint32_t channel)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "op", "unadvertise");
    cJSON *ids = cJSON_AddArrayToObject(o, "channelIds");
    cJSON_AddItemToArray(ids, cJSON_CreateNumber(channel));
    return s_print(o);
}

char *fox_status(int level, const char *message)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "op", "status");
    cJSON_AddNumberToObject(o, "level", level);
    cJSON_AddStringToObject(o, "message", message);
    return s_print(o);
}

static void s_le(uint8_t *p, uint64_t v, int bytes)
{
    for (int i = 0; i < bytes; i++)
        p[i] = (uint8_t)(v >> (8 * i));
}

size_t fox_message_data(uint8_t *out, uint32_t sub_id, uint64_t log_ns, const void *p, size_t len)
{
    out[0] = FOX_OP_MESSAGE_DATA;
    s_le(out + 1, sub_id, 4);
    s_le(out + 5, log_ns, 8);
    memcpy(out + FOX_MESSAGE_HEADER, p, len);
    return FOX_MESSAGE_HEADER + len;
}

size_t fox_time(uint8_t *out, uint64_t ns)
{
    out[0] = FOX_OP_TIME;
    s_le(out + 1, ns, 8);
    return FOX_TIME_LEN;
}

/* A JSON number that is an integer in 0..2^32-1. */
static int s_u32(const cJSON *n, uint32_t *out)
{
    if (!cJSON_IsNumber(n) || !(n->valuedouble >= 0 && n->valuedouble <= 4294967295.0) ||
        n->valuedouble != (double)(uint32_t)n->valuedouble)
        return -1;
    *out = (uint32_t)n->valuedouble;
    return 0;
}

static void s_bad(fox_op *out, const char *what)
{
    out->kind = FOX_BAD;
    snprintf(out->err, sizeof out->err, "%s", what);
}

void fox_parse(const char *text, size_t len, fox_op *out)
{
    memset(out, 0, sizeof *out);
    cJSON *o = cJSON_ParseWithLength(text, len);
    const cJSON *op = o ? cJSON_GetObjectItemCaseSensitive(o, "op") : NULL;
    if (!cJSON_IsObject(o) || !cJSON_IsString(op)) {
        s_bad(out, "not a JSON object with a string \"op\"");
        cJSON_Delete(o);
        return;
    }
    snprintf(out->name, sizeof out->name, "%s", op->valuestring);
    if (strcmp(op->valuestring, "subscribe") == 0) {
        out->kind = FOX_SUBSCRIBE;
        const cJSON *subs = cJSON_GetObjectItemCaseSensitive(o, "subscriptions");
        const cJSON *s;
        if (!cJSON_IsArray(subs))
            s_bad(out, "subscribe: \"subscriptions\" must be an array");
        const cJSON *arr = cJSON_IsArray(subs) ? subs : NULL;
        cJSON_ArrayForEach(s, arr)
        {
            fox_sub v;
            if (out->n == sizeof out->subs / sizeof out->subs[0]) {
                s_bad(out, "subscribe: at most 64 subscriptions per message");
                break;
            }
            if (s_u32(cJSON_GetObjectItemCaseSensitive(s, "id"), &v.id) != 0 ||
                s_u32(cJSON_GetObjectItemCaseSensitive(s, "channelId"), &v.channel) != 0) {
                s_bad(out, "subscribe: each subscription needs integer \"id\" and \"channelId\"");
                break;
            }
            out->subs[out->n++] = v;
        }
    } else if (strcmp(op->valuestring, "unsubscribe") == 0) {
        out->kind = FOX_UNSUBSCRIBE;
        const cJSON *ids = cJSON_GetObjectItemCaseSensitive(o, "subscriptionIds");
        const cJSON *s;
        if (!cJSON_IsArray(ids))
            s_bad(out, "unsubscribe: \"subscriptionIds\" must be an array");
        const cJSON *arr = cJSON_IsArray(ids) ? ids : NULL;
        cJSON_ArrayForEach(s, arr)
        {
            if (out->n == sizeof out->subs / sizeof out->subs[0]) {
                s_bad(out, "unsubscribe: at most 64 ids per message");
                break;
            }
            if (s_u32(s, &out->subs[out->n].id) != 0) {
                s_bad(out, "unsubscribe: ids must be integers");
                break;
            }
            out->n++;
        }
    } else {
        out->kind = FOX_IGNORED;
    }
    cJSON_Delete(o);
}
