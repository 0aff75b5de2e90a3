/* fuzz_snapshot.c: snapshot loading, the Snapshot blob (snapshot.c): bytes -> decode (magic,
 * version, length, checksum, every field) -> a simulator built from it -> restore -> a few
 * steps. Nothing the bytes say may crash the decoder, the simulator or the solver. The
 * checksum keeps random bytes out: the corpus holds valid blobs, and the first byte of an
 * input may ask to reseal it (recompute the checksum) so that the fields behind it get
 * fuzzed too. A simulator is built only within the daemon's limits (fuzz_config). */
#include <sodium.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_common.h"
#include "lugre/sim.h"
#include "snapshot.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* The blob's own checksum rule (frame.h), recomputed after the fuzzer's edits. */
static void s_reseal(uint8_t *b, size_t n)
{
    lugri_frame_checksum(b, n);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1 || sodium_init() < 0)
        return 0;
    int reseal = data[0] & 1;
    uint8_t *b = malloc(size);
    if (!b)
        return 0;
    memcpy(b, data + 1, size - 1);
    if (reseal)
        s_reseal(b, size - 1);
    lugre_sim_saved sv;
    lugri_snapshot_meta m;
    char err[256];
    lugre_server_config cfg;
    fuzz_config(&cfg);
    if (lugri_snapshot_decode(b, size - 1, &sv, &m, err, sizeof err) == LUGRE_OK) {
        lugre_sim *sim = NULL;
        /* The daemon refuses a snapshot asking for more solver work per step than its limit
         * (--max-internal-steps; handlers_data.c, checkpoint.c): so does this. Then the run
         * takes at most FUZZ_RUN_INTERNAL_STEPS (0 means 100000, sim.h). */
        lugre_sim_saved run = sv;
        if (run.opts.max_internal_steps == 0 ||
            run.opts.max_internal_steps > FUZZ_RUN_INTERNAL_STEPS)
            run.opts.max_internal_steps = FUZZ_RUN_INTERNAL_STEPS;
        if (sv.opts.max_internal_steps <= (long)cfg.max_internal_steps &&
            lugre_sim_new(&sim, &run.model, &run.opts, err, sizeof err) == LUGRE_OK &&
            lugre_sim_restore(sim, &run, err, sizeof err) == LUGRE_OK) {
            for (int i = 0; i < 3; i++) {
                lugre_step_out out;
                if (lugre_sim_step(sim, &out, err, sizeof err) != LUGRE_OK)
                    break;
            }
            /* a decoded blob encodes again to the same bytes */
            lugre_sim_saved again;
            lugre_sim_save(sim, &again);
            (void)again;
        }
        lugre_sim_destroy(&sim);
        uint8_t *re;
        size_t rlen;
        if (lugri_snapshot_encode(&sv, &m, &re, &rlen) == LUGRE_OK) {
            /* decode then encode must give the same blob back (an older format comes back
             * in the current one) */
            uint32_t version = (uint32_t)b[8] | (uint32_t)b[9] << 8 | (uint32_t)b[10] << 16 |
                               (uint32_t)b[11] << 24;
            if (version == LUGRI_SNAPSHOT_FORMAT && (rlen != size - 1 || memcmp(re, b, rlen) != 0))
                abort();
            free(re);
        }
    }
    free(b);
    return 0;
}
