/* bench_load.h: what bench_load.c shares with the scenarios in the files beside it
 * (load_stall.c, load_checkpoint.c): the options, and how far the load has got. */
#ifndef LUGRI_BENCH_LOAD_H
#define LUGRI_BENCH_LOAD_H

#include <stdint.h>

typedef struct opts {
    const char *lugred;
    int clients;
    uint64_t steps;
    double drop;
    int timeout_ms;
    double soak_s;
    uint32_t ckpt_sessions;
    int no_load;
    double max_s;
    double stall_s;    /* --stall-seconds: the stalled subscriber; 0: none */
    const char *argv0; /* to run bench_load's own --subscriber-child */
    int faults;        /* --faults: a netfault_kind (load_faults.c); 0: none */
} opts;

/* Written by the clients, read by the stall, which starts halfway (both atomic). */
typedef struct load_progress {
    uint64_t steps; /* Steps done in the load */
    int done;
} load_progress;

#endif
