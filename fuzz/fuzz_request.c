/* fuzz_request.c: the request path, bytes -> decode -> validate -> dispatch -> handler,
 * against a live registry (fuzz_common.c: three sessions, one streaming, one real time, one
 * running), through service.c without sockets. An input is one or more requests, each as a
 * 2-byte little-endian length and that many bytes (a last one shorter than its length takes
 * what is left); after each one the timer work of a loop turn runs. Every reply must decode
 * and name its request, every published batch must decode. The daemon bounds the work of one
 * request (a step's max_internal_steps, a replay's budget, --max-step-ms), not of sixteen:
 * an input stops taking requests after 5 s of them, so that only one request that runs past
 * its bound can reach libFuzzer's timeout. */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include "clock.h"
#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    lugri_service *svc = fuzz_service();
    double t0 = lugri_mono_s();
    for (int n = 0; size >= 2 && n < 16; n++) {
        if (lugri_mono_s() - t0 >= 5)
            break;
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
