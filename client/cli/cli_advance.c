/* cli_advance.c: advancing a lockstep session by a number of steps in chunks, optionally
 * reading every step's sample back from the session's ring (simulate and sweep). Chunks grow
 * while a request stays short, so no request runs into the client's timeout; cli_steps_to()
 * says how many steps reach a time. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "clock.h"

#define S_FIRST_CHUNK 256u
#define S_TARGET_S    0.25 /* wall time one Step request should take at most, roughly */
#define S_READ_CHUNK  4096u

/* Reads the samples [a->seq, end) of one chunk. */
static int s_read(lugri_cli *cli, cli_advance *a, uint64_t end, lugre_sample *buf, uint32_t batch)
{
    while (a->seq < end) {
        lugre_trace tr;
        memset(&tr, 0, sizeof tr);
        tr.samples = buf;
        tr.cap = batch;
        uint64_t want = end - a->seq < batch ? end - a->seq : batch;
        int rc = lugre_client_read_trace(cli->client, a->id, a->seq, (uint32_t)want, &tr);
        if (rc != LUGRE_OK) {
            a->what = "read trace";
            return rc;
        }
        if (tr.first_seq != a->seq || tr.n == 0) {
            a->what = "read trace";
            a->lost = tr.first_seq > a->seq ? tr.first_seq - a->seq : end - a->seq;
            return LUGRE_ELIMIT;
        }
        for (size_t i = 0; i < tr.n; i++)
            if (a->on_sample)
                a->on_sample(a->arg, &buf[i]);
        a->seq += tr.n;
        a->samples += tr.n;
    }
    return LUGRE_OK;
}

int cli_advance_run(lugri_cli *cli, cli_advance *a)
{
    const lugre_limits *lim = &cli->hello.limits;
    uint32_t max = a->max_chunk ? a->max_chunk : UINT32_MAX;
    if (lim->max_steps_per_request && lim->max_steps_per_request < max)
        max = lim->max_steps_per_request;
    uint32_t batch = S_READ_CHUNK;
    if (lim->max_samples_per_batch && lim->max_samples_per_batch < batch)
        batch = lim->max_samples_per_batch;
    lugre_sample *buf = NULL;
    if (a->read_trace) {
        buf = malloc(batch * sizeof *buf);
        if (!buf) {
            a->what = "read trace";
            return LUGRE_ENOMEM;
        }
    }
    uint32_t chunk = S_FIRST_CHUNK < max ? S_FIRST_CHUNK : max;
    int rc = LUGRE_OK;
    memset(&a->last, 0, sizeof a->last);
    while (a->done < a->steps) {
        if (cli_interrupted()) { /* between two requests: nothing half done */
            a->interrupted = 1;
            break;
        }
        uint64_t left = a->steps - a->done;
        uint32_t n = left < chunk ? (uint32_t)left : chunk;
        double t0 = lugri_mono_s();
        rc = lugre_client_step(cli->client, a->id, a->step0 + a->done, n, NULL, &a->last);
        if (rc != LUGRE_OK) {
            a->what = "step";
            break;
        }
        if (a->last.step_index != a->step0 + a->done + n) {
            a->what = "step";
            rc = LUGRE_EPROTO;
            break;
        }
        a->done += n;
        if (a->read_trace && (rc = s_read(cli, a, a->seq + n, buf, batch)) != LUGRE_OK)
            break;
        if (a->on_progress)
            a->on_progress(a->arg, a->done, a->steps);
        double dt = lugri_mono_s() - t0;
        if (dt < S_TARGET_S / 2 && chunk < max)
            chunk = chunk > max / 2 ? max : chunk * 2;
        else if (dt > S_TARGET_S * 2 && chunk > 1)
            chunk /= 2;
    }
    free(buf);
    return rc;
}

uint64_t cli_steps_to(double until, double dt)
{
    if (!(until > 0) || !(dt > 0))
        return 0;
    double r = until / dt;
    double n = nearbyint(r);
    if (fabs(r - n) <= 1e-9 * (r > 1 ? r : 1))
        return (uint64_t)n;
    return (uint64_t)ceil(r);
}
