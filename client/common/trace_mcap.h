/* trace_mcap.h: sessions' trace samples recorded as MCAP (mcap.h): schema lugre.v1.Sample
 * from the embedded FileDescriptorSet, one channel per session (topic "/lugre/session/<id>",
 * metadata: session_id, label, preset, mode, dt, config_version and the parameters as JSON),
 * one message per sample with log time = publish time = simulation time in ns and sequence
 * = the sample's seq (mod 2^32). Used by `lugre monitor --record` and `lugre trace --out`. */
#ifndef LUGRI_TRACE_MCAP_H
#define LUGRI_TRACE_MCAP_H

#include <stddef.h>
#include <stdint.h>

#include "lugre/client.h"

typedef struct trace_mcap trace_mcap;

/* Creates path with the Header and the Schema; NULL with err on failure. */
trace_mcap *trace_mcap_new(const char *path, char *err, size_t errlen);
/* The channel of d's session, with its metadata (once per session; later calls only update
 * the config version and threshold the next samples carry). */
int trace_mcap_session(trace_mcap *self, const lugre_session_detail *d);
/* Samples of a session (a session not announced gets a channel without metadata). */
int trace_mcap_samples(trace_mcap *self, uint32_t session, const lugre_sample *s, size_t n);
uint64_t trace_mcap_rows(const trace_mcap *self);
/* The simulation time of a sample in ns (negative times clamp to 0). */
uint64_t trace_mcap_time_ns(double t);
/* Finishes the file; 0 ok, -1 with err. Destroys *self_p and nulls it. */
int trace_mcap_close(trace_mcap **self_p, char *err, size_t errlen);

#endif
