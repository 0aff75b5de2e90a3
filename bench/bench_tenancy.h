/* bench_tenancy.h: bench_service's `tenancy` figure (issue 19), one JSON line: many clients on
 * one lugred started here with the default options. Another client's batch work, 200 sessions
 * in Run at dt 1 ms flat out, beside
 *   - a real-time session at 1 kHz: its deadline misses (rt_miss_pct_alone,
 *     rt_miss_pct_beside_batch; target <= 1 % and <= 2x alone, one miss of slack);
 *   - a client stepping its own lockstep session at 1 kHz: the Step median against the same
 *     client alone (step_median_ratio_beside_batch; target <= 2x + 0.1 ms);
 *   - and the batch work's own steps/s against what it gets alone (batch_throughput_ratio;
 *     target >= 0.8);
 * and the fair share: the part of the Run steps a client with one Run gets beside a client
 * with 200 (fair_share_one_session_client; 0.5 is fair). Every baseline comes from the same
 * daemon in the same run. */
#ifndef LUGRI_BENCH_TENANCY_H
#define LUGRI_BENCH_TENANCY_H

/* quick: one round of 3 s windows and 2,500 Steps (else three rounds of 4 s and 3,500:
 * alone, batch alone, beside batch in each, so that load from elsewhere hits all alike). */
void bench_tenancy(const char *lugred_path, int quick);

#endif
