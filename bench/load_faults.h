/* load_faults.h: bench_load --faults MODE: the load under real network faults, in a network
 * namespace of bench_load's own (tests/support/netfault.c; see load_faults.c). */
#ifndef LUGRI_BENCH_LOAD_FAULTS_H
#define LUGRI_BENCH_LOAD_FAULTS_H

#include <stdint.h>

#include "bench_load.h"
#include "bench_proc.h"

/* The kind named by --faults ("netns-drop", "partition", "reset"); -1 for another name. */
int faults_kind(const char *name);

/* Runs bench_load again inside `unshare -n` and returns its exit status (77 when no
 * namespace can be made); inside, brings up loopback and nftables and returns -1: go on. */
int faults_enter(char **argv);

typedef struct load_faults load_faults;

/* The fault on the daemon's ports: at once (netns-drop, reset) or, for partition, a thread
 * that partitions them for 10 s once half of the load's steps are done. */
load_faults *faults_start(const opts *o, const load_progress *p, const daemon_proc *d);

/* What the clients saw. */
typedef struct faults_figures {
    uint64_t requests, attempts, retries, reconnects, timeouts;
    uint64_t steps_asked, steps_lost, steps_doubled; /* the daemon's count against the asked */
    uint64_t errors;
    double seconds;
} faults_figures;

/* Heals, prints the "faults" line and frees f; 1 when the run survived every fault exactly. */
int faults_finish(load_faults *f, const faults_figures *fig);

#endif
