/* service_latency.h: bench_service's figures of issue 14, each one JSON line beside its
 * baseline from the same run (service_latency.c):
 *   batch_step                 1,000 sessions stepped once each by one BatchStep per round,
 *                              against the same steps sent as one Step per request (at dt
 *                              1 ms, a control rate, and at the default 10 ms, where one step
 *                              of the solver costs about ten times more)
 *   step_round_trip_gapped     Step round trips with 1 ms of idle time between requests,
 *                              beside a bare libzmq echo with the same gaps; per transport
 *                              (tcp loopback, ipc, inproc to the embedded server) and with the
 *                              client spinning instead of sleeping in zmq_recv
 *   step_round_trip_transport  the same back to back: tcp loopback, ipc, inproc */
#ifndef LUGRI_BENCH_SERVICE_LATENCY_H
#define LUGRI_BENCH_SERVICE_LATENCY_H

#include <stddef.h>

/* rpc: a running lugred's request endpoint (tcp); sessions of the default preset at step dt;
 * batch_threads: the daemon's --batch-threads as resolved (printed with the figures). */
void bench_batch_step(const char *rpc, unsigned sessions, unsigned rounds, double dt,
                      unsigned batch_threads);
/* Starts what it needs itself: lugred on ipc://, the embedded server in a thread, echoes. */
void bench_gapped_and_transports(const char *lugred_path, const char *tcp_rpc, size_t n);

#endif
