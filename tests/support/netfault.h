/* netfault.h: real network faults for the fault tests and bench_load --faults: the program
 * runs again inside a private network (and mount) namespace of its own (`unshare`), loopback
 * is brought up there, and nftables rules on the daemon's TCP ports drop packets at random,
 * drop every packet (a partition) or answer packets with a TCP reset. Nothing outside the
 * namespace is touched: its loopback and its ruleset go away with the last process in it. */
#ifndef LUGRI_TEST_NETFAULT_H
#define LUGRI_TEST_NETFAULT_H

#include <stddef.h>
#include <stdint.h>

#define NETFAULT_SKIP 77 /* ctest's SKIP_RETURN_CODE: no namespaces, no nft, not root */

/* A test that cannot run here: prints "SKIPPED: why" and returns NETFAULT_SKIP, or, with
 * LUGRE_TESTS_NO_SKIP set in the environment (CI, where root and the tools are there), prints
 * "FAILED: why" and returns 1, so that a broken set-up cannot pass for a skip. */
int netfault_skip(const char *why);
#define NETFAULT_INSIDE -1 /* netfault_reexec: this is the process inside the namespace */

/* In the outer process: runs this program (argv as given, argv[0] replaced by its own
 * executable) inside `unshare FLAGS` ("-n", "-nm") and returns its exit status, or
 * NETFAULT_SKIP with the reason in why when the namespace cannot be made. In the process
 * inside (the environment says so): returns NETFAULT_INSIDE at once. */
int netfault_reexec(char **argv, const char *flags, char *why, size_t len);

/* netfault_reexec with "-m", and inside a check that a tmpfs can be mounted there (a container
 * may forbid it; the probe directory is /tmp/PREFIX-XXXXXX): NETFAULT_INSIDE in the process
 * inside when it can, otherwise the status for main to return (the skip said, as by
 * netfault_skip, or the status of the process inside). */
int netfault_reexec_tmpfs(char **argv, const char *prefix);

/* Inside the namespace: loopback up, an empty nftables table of ours. 0, or NETFAULT_SKIP
 * with why (no iproute2, no nftables in the kernel). */
int netfault_setup(char *why, size_t len);

typedef enum netfault_kind {
    NETFAULT_NONE = 0,
    NETFAULT_DROP,      /* per_mille of packets dropped at random, both ways */
    NETFAULT_PARTITION, /* every packet dropped, both ways */
    NETFAULT_RESET,     /* per_mille of packets answered with a TCP reset, both ways */
} netfault_kind;

/* The TCP port of "tcp://HOST:PORT" (0 when there is none). */
unsigned netfault_port(const char *endpoint);

/* Replaces the rules on ports[0..n) with one kind of fault (NONE: heals). The packets the
 * rules it replaces had matched are added to the tallies first. 0 or -1. */
int netfault_apply(netfault_kind kind, unsigned per_mille, const unsigned *ports, size_t n);

/* Packets the rules matched so far (the rules in force included), by kind. */
typedef struct netfault_tally {
    uint64_t dropped;    /* by DROP and PARTITION rules */
    uint64_t resets;     /* packets answered with a reset */
    uint64_t partitions; /* PARTITION rules applied and then healed */
} netfault_tally;

void netfault_tally_get(netfault_tally *out);

/* The name of a kind as bench_load --faults takes it ("netns-drop", "partition", "reset"). */
const char *netfault_name(netfault_kind kind);

#endif
