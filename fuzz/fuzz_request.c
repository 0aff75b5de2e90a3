/* fuzz_request.c: the request path, bytes -> decode -> validate -> dispatch -> handler,
 * against a live registry (fuzz_common.c: three sessions, one streaming, one real time, one
 * running), through service.c without sockets. An input is one or more requests, each as a
 * 2-byte little-endian length and that many bytes (a last one shorter than its length takes
 * what is left); after each one the timer work of a loop turn runs. Every reply must decode
 * and name its request, every published batch must decode. */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    lugri_service *svc = fuzz_service();
    for (int n = 0; size >= 2 && n < 16; n++) {
        size_t len = (size_t)data[0] | (size_t)data[1] << 8;
        data += 2;
        size -= 2;
        if (len > size)
            len = size;
        fuzz_dispatch(svc, data, len);
        lugri_service_tick(svc, 0.2, 0);
        data += len;
        size -= len;
    }
    lugri_service_destroy(&svc);
    return 0;
}
