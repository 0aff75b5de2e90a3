/* load_faults.c: bench_load --faults netns-drop|partition|reset. bench_load runs itself again
 * inside `unshare -n` (nothing outside the namespace is touched); lugred binds loopback there
 * and nftables rules on its two ports make the faults of test_netfaults.c:
 *   netns-drop  5 % of the packets dropped at random, both ways, the whole load;
 *   partition   every packet dropped for 10 s once half of the load's steps are done;
 *   reset       2 % of the packets answered with a TCP reset, both ways, the whole load.
 * The clients retry as the client library does (many more attempts than the partition
 * lasts). The "faults" line: requests, attempts, retries, reconnects, the packets nft
 * dropped or reset, partitions and resets survived (faults after which every session still
 * ended at exactly its steps), steps lost and doubled (the daemon's step count of each
 * session against the steps its client asked for). */
#include "load_faults.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support/netfault.h"

#define DROP_PER_MILLE  50
#define RESET_PER_MILLE 20
#define PARTITION_S     10.0

struct load_faults {
    const opts *o;
    const load_progress *progress;
    netfault_kind kind;
    unsigned ports[2];
    pthread_t th;
    int has_thread;
    double partition_s; /* how long it lasted */
};

int faults_kind(const char *name)
{
    for (int k = NETFAULT_DROP; k <= NETFAULT_RESET; k++)
        if (!strcmp(name, netfault_name((netfault_kind)k)))
            return k;
    return -1;
}

int faults_enter(char **argv)
{
    char why[256];
    int rc = netfault_reexec(argv, "-n", why, sizeof why);
    if (rc == NETFAULT_INSIDE)
        rc = netfault_setup(why, sizeof why);
    else if (rc != NETFAULT_SKIP)
        return rc; /* the status of the run inside */
    if (rc == NETFAULT_SKIP) {
        fprintf(stderr, "bench_load: --faults: %s\n", why);
        return NETFAULT_SKIP;
    }
    return -1;
}

static void *s_partition(void *arg)
{
    load_faults *f = arg;
    uint64_t half = (uint64_t)f->o->clients * f->o->steps / 2;
    while (__atomic_load_n(&f->progress->steps, __ATOMIC_RELAXED) < half &&
           !__atomic_load_n(&f->progress->done, __ATOMIC_RELAXED))
        sleep_s(0.01);
    if (__atomic_load_n(&f->progress->done, __ATOMIC_RELAXED))
        return NULL;
    fprintf(stderr, "bench_load: partition for %.0f s...\n", PARTITION_S);
    double t0 = now_s();
    if (netfault_apply(NETFAULT_PARTITION, 0, f->ports, 2) != 0)
        die("nft: could not partition");
    sleep_s(PARTITION_S);
    if (netfault_apply(NETFAULT_NONE, 0, f->ports, 2) != 0)
        die("nft: could not heal the partition");
    f->partition_s = now_s() - t0;
    fprintf(stderr, "bench_load: partition healed\n");
    return NULL;
}

load_faults *faults_start(const opts *o, const load_progress *p, const daemon_proc *d)
{
    load_faults *f = calloc(1, sizeof *f);
    if (!f)
        die("out of memory");
    f->o = o;
    f->progress = p;
    f->kind = (netfault_kind)o->faults;
    f->ports[0] = netfault_port(d->rpc);
    f->ports[1] = netfault_port(d->pub);
    if (!f->ports[0] || !f->ports[1])
        die("--faults: the daemon's endpoints are not TCP");
    if (f->kind == NETFAULT_PARTITION) {
        if (pthread_create(&f->th, NULL, s_partition, f) != 0)
            die("pthread_create");
        f->has_thread = 1;
    } else if (netfault_apply(f->kind, f->kind == NETFAULT_DROP ? DROP_PER_MILLE : RESET_PER_MILLE,
                              f->ports, 2) != 0) {
        die("nft: could not apply the fault");
    }
    return f;
}

int faults_finish(load_faults *f, const faults_figures *fig)
{
    if (f->has_thread)
        pthread_join(f->th, NULL);
    if (netfault_apply(NETFAULT_NONE, 0, f->ports, 2) != 0)
        die("nft: could not heal");
    netfault_tally t;
    netfault_tally_get(&t);
    int exact = fig->errors == 0 && fig->timeouts == 0 && fig->steps_lost == 0 &&
                fig->steps_doubled == 0;
    int ok = exact && (f->kind != NETFAULT_PARTITION || t.partitions == 1) &&
             (f->kind != NETFAULT_RESET || t.resets > 0) &&
             (f->kind != NETFAULT_DROP || t.dropped > 0);
    unsigned pm = f->kind == NETFAULT_DROP ? DROP_PER_MILLE
                  : f->kind == NETFAULT_RESET ? RESET_PER_MILLE
                                              : 1000;
    printf("{\"bench\":\"faults\",\"mode\":\"%s\",\"packets_faulted_pct\":%.1f,"
           "\"partition_s\":%.1f,\"clients\":%d,\"seconds\":%.2f,\"requests\":%llu,"
           "\"attempts\":%llu,\"retries\":%llu,\"reconnects\":%llu,\"timeouts\":%llu,"
           "\"nft_dropped\":%llu,\"nft_resets\":%llu,\"partitions_survived\":%llu,"
           "\"resets_survived\":%llu,\"steps_asked\":%llu,\"steps_lost\":%llu,"
           "\"steps_doubled\":%llu,\"errors\":%llu,\"ok\":%s}\n",
           netfault_name(f->kind), pm / 10.0, f->partition_s, f->o->clients, fig->seconds,
           (unsigned long long)fig->requests, (unsigned long long)fig->attempts,
           (unsigned long long)fig->retries, (unsigned long long)fig->reconnects,
           (unsigned long long)fig->timeouts, (unsigned long long)t.dropped,
           (unsigned long long)t.resets, (unsigned long long)(exact ? t.partitions : 0),
           (unsigned long long)(exact ? t.resets : 0), (unsigned long long)fig->steps_asked,
           (unsigned long long)fig->steps_lost, (unsigned long long)fig->steps_doubled,
           (unsigned long long)fig->errors, ok ? "true" : "false");
    fflush(stdout);
    free(f);
    return ok;
}
