/* frame.c: see frame.h. */
#include <sodium.h>
#include <stdio.h>
#include <string.h>

#include "frame.h"
#include "lugre/error.h"

static void s_put_u32le(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        p[i] = (uint8_t)(v >> (8 * i));
}

static uint32_t s_get_u32le(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void s_checksum(const uint8_t *blob, size_t len, uint8_t out[32])
{
    crypto_generichash_state st;
    crypto_generichash_init(&st, NULL, 0, 32);
    crypto_generichash_update(&st, blob, 16);
    crypto_generichash_update(&st, blob + LUGRI_FRAME_HEADER, len - LUGRI_FRAME_HEADER);
    crypto_generichash_final(&st, out, 32);
}

void lugri_frame_checksum(uint8_t *blob, size_t len)
{
    if (len >= LUGRI_FRAME_HEADER && sodium_init() >= 0)
        s_checksum(blob, len, blob + 16);
}

int lugri_frame_seal(uint8_t *blob, const char magic[8], uint32_t version, size_t plen)
{
    if (plen > UINT32_MAX || sodium_init() < 0)
        return LUGRE_EINTERNAL;
    memcpy(blob, magic, 8);
    s_put_u32le(blob + 8, version);
    s_put_u32le(blob + 12, (uint32_t)plen);
    s_checksum(blob, LUGRI_FRAME_HEADER + plen, blob + 16);
    return LUGRE_OK;
}

#define FAIL(...)                                                                                  \
    do {                                                                                           \
        snprintf(err, errlen, __VA_ARGS__);                                                        \
        return LUGRE_EINVAL;                                                                       \
    } while (0)

int lugri_frame_open(const uint8_t *buf, size_t len, const char magic[8], uint32_t max_version,
                     const char *what, const char *not_magic, const uint8_t **payload, size_t *plen,
                     uint32_t *version, char *err, size_t errlen)
{
    if (!buf || len < LUGRI_FRAME_HEADER)
        FAIL("%s: %zu bytes is shorter than its header", what, len);
    if (memcmp(buf, magic, 8) != 0) {
        if (not_magic)
            FAIL("%s: bad magic (%s)", what, not_magic);
        FAIL("%s: bad magic", what);
    }
    uint32_t v = s_get_u32le(buf + 8);
    uint32_t n = s_get_u32le(buf + 12);
    if (v < 1 || v > max_version)
        FAIL("%s: format version %u, this daemon reads 1 to %u", what, v, max_version);
    if ((size_t)n != len - LUGRI_FRAME_HEADER)
        FAIL("%s: payload length %u but %zu bytes follow the header", what, n,
             len - LUGRI_FRAME_HEADER);
    if (sodium_init() < 0)
        FAIL("%s: libsodium failed to initialise", what);
    uint8_t sum[32];
    s_checksum(buf, len, sum);
    if (sodium_memcmp(sum, buf + 16, 32) != 0)
        FAIL("%s: checksum mismatch (corrupted)", what);
    *payload = buf + LUGRI_FRAME_HEADER;
    *plen = n;
    if (version)
        *version = v;
    return LUGRE_OK;
}
