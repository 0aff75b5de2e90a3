/* load_checkpoint.h: bench_load's checkpoint of many sessions (see load_checkpoint.c). */
#ifndef LUGRI_BENCH_LOAD_CHECKPOINT_H
#define LUGRI_BENCH_LOAD_CHECKPOINT_H

#include "bench_load.h"

/* --checkpoint-sessions N: prints the "checkpoint" line; 1 when every session was written
 * and restored. */
int run_checkpoint(const opts *o);

#endif
