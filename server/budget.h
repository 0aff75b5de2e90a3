/* budget.h: the daemon's memory budget (--memory-limit, --memory-limit-per-client). It counts
 * bytes, not allocations: what a client makes the daemon hold (a session's simulator and its
 * trace ring at full capacity, a BatchStep's buffers while it runs) against the client's
 * share and the daemon's total, and what the daemon holds for everyone (the retry cache at
 * its ceiling, BatchStep's step-output buffer as it grows) against the total alone. A
 * reservation that would pass either limit is refused, with a message that names the budget,
 * what is in use and the flag that raises it; a refusal changes nothing. A client is the
 * registry's quota key (its CURVE key, or its ROUTER routing id). Single-threaded; owned by
 * the service. */
#ifndef LUGRI_SERVER_BUDGET_H
#define LUGRI_SERVER_BUDGET_H

#include <stddef.h>
#include <stdint.h>

/* What lugre_server_config.memory_limit(_per_client) hold to mean "the default". */
#define LUGRI_BUDGET_AUTO UINT64_MAX

typedef struct lugri_budget lugri_budget;
typedef struct lugri_budget_acct lugri_budget_acct; /* one client's bytes */

/* limit: the daemon's total in bytes (0: none); per_client: each client's (0: none). */
int lugri_budget_new(lugri_budget **out, uint64_t limit, uint64_t per_client);
void lugri_budget_destroy(lugri_budget **bp);

/* Reserves bytes for the client `key` against its share and the total. what names the thing
 * asked for in the refusal ("the session", "the ring"). On success *acct is the client's
 * account, to release the same bytes into later (each reservation holds it until released).
 * LUGRE_ELIMIT with err when a limit would be passed; LUGRE_ENOMEM. */
int lugri_budget_reserve(lugri_budget *b, const char *key, uint64_t bytes, const char *what,
                         lugri_budget_acct **acct, char *err, size_t errlen);
/* Gives back bytes of one reservation; *acct is set to NULL (NULL is a no-op). */
void lugri_budget_release(lugri_budget *b, lugri_budget_acct **acct, uint64_t bytes);
/* Changes a held reservation from `from` to `to` bytes (a Restore in place of another size):
 * a growth is checked as a reservation of the difference and refused the same way. */
int lugri_budget_resize(lugri_budget *b, lugri_budget_acct *acct, uint64_t from, uint64_t to,
                        const char *what, char *err, size_t errlen);

/* The daemon's own memory (no client's): counted against the total only. */
int lugri_budget_reserve_daemon(lugri_budget *b, uint64_t bytes, const char *what, char *err,
                                size_t errlen);
void lugri_budget_release_daemon(lugri_budget *b, uint64_t bytes);

typedef struct lugri_budget_stats {
    uint64_t limit, per_client; /* 0: none */
    uint64_t used;              /* every client's bytes and the daemon's own */
    uint64_t daemon;            /* the daemon's own */
    uint64_t largest_client;    /* the bytes of the client that holds most */
    uint32_t clients;           /* clients holding bytes */
} lugri_budget_stats;
void lugri_budget_stats_get(const lugri_budget *b, lugri_budget_stats *out);
/* The bytes client `key` holds (0 when none). */
uint64_t lugri_budget_client_bytes(const lugri_budget *b, const char *key);

/* The default total: half of the smaller of the cgroup v2 memory.max of this process
 * (/proc/self/cgroup, then /sys/fs/cgroup/<path>/memory.max; "max" is none) and MemTotal
 * (/proc/meminfo). 0 when neither can be read. *source says which ("cgroup memory.max",
 * "MemTotal"). proc_root/sys_root: "/proc" and "/sys/fs/cgroup" (tests pass others). */
uint64_t lugri_budget_default_limit(const char *proc_root, const char *cgroup_root,
                                    const char **source);

/* Parses a size: bytes, or with a K, M, G or T suffix (powers of 1024; "KiB", "MB" and such
 * are read the same). 0 on success. */
int lugri_budget_parse_size(const char *text, uint64_t *out);
/* "1.5 MiB": a size for messages. */
void lugri_budget_format(char *buf, size_t len, uint64_t bytes);

#endif
