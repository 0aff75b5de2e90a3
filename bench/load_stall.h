/* load_stall.h: bench_load's stalled subscriber: one more session streams during the load to
 * a subscriber in a child process, which is stopped halfway through it (see load_stall.c). */
#ifndef LUGRI_BENCH_LOAD_STALL_H
#define LUGRI_BENCH_LOAD_STALL_H

#include "bench_load.h"
#include "bench_proc.h"

/* The child is bench_load itself, run as: bench_load STALL_CHILD_OPTION RPC PUB SESSION
 * TIMEOUT_MS; main hands it argv from RPC on. */
#define STALL_CHILD_OPTION "--subscriber-child"
int stall_child_main(char **argv);

typedef struct stall stall;

/* The session and its subscriber, before the clients start; dies when they do not. */
stall *stall_start(const opts *o, const load_progress *p, const daemon_proc *d);
/* Its own thread streams while the clients step and stops the subscriber halfway. */
void stall_run(stall *s);
/* After the load: waits for the thread, prints the "stall" line and frees s; 1 if ok. */
int stall_finish(stall *s);

#endif
