/* netfault.c: see netfault.h. nft and ip run as programs (posix_spawnp), the way a person
 * would type them; their counters are read back from `nft list`. */
#include "netfault.h"
#include "fs.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

extern char **environ;

#define INSIDE_ENV "LUGRE_NETFAULT_INSIDE"
#define TABLE      "inet lugre_faults"

static pthread_mutex_t s_mu = PTHREAD_MUTEX_INITIALIZER;
static netfault_kind s_kind; /* the rules in force */
static netfault_tally s_tally;

/* Runs argv (found on PATH) with stdout and, unless show_err, stderr on /dev/null; its exit
 * status, -1 when it could not run. */
static int s_run(char *const argv[], int show_err)
{
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    if (!show_err)
        posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
    pid_t pid;
    int rc = posix_spawnp(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0)
        return -1;
    int st;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR)
            return -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

static int s_nft(const char *cmd, int show_err)
{
    char *argv[] = {"nft", (char *)cmd, NULL};
    return s_run(argv, show_err);
}

int netfault_reexec(char **argv, const char *flags, char *why, size_t len)
{
    if (getenv(INSIDE_ENV))
        return NETFAULT_INSIDE;
    if (geteuid() != 0) {
        snprintf(why, len, "not root: no namespace of its own");
        return NETFAULT_SKIP;
    }
    char *probe[] = {"unshare", (char *)flags, "true", NULL};
    if (s_run(probe, 0) != 0) {
        snprintf(why, len, "`unshare %s` is not available here", flags);
        return NETFAULT_SKIP;
    }
    char exe[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0) {
        snprintf(why, len, "/proc/self/exe: %s", strerror(errno));
        return NETFAULT_SKIP;
    }
    exe[n] = '\0';
    size_t argc = 0;
    while (argv[argc])
        argc++;
    char **args = calloc(argc + 4, sizeof *args);
    if (!args)
        return 1;
    args[0] = "unshare";
    args[1] = (char *)flags;
    args[2] = "--";
    args[3] = exe;
    for (size_t i = 1; i < argc; i++)
        args[3 + i] = argv[i];
    setenv(INSIDE_ENV, "1", 1);
    fflush(NULL);
    pid_t pid;
    int rc = posix_spawnp(&pid, "unshare", NULL, NULL, args, environ);
    free(args);
    unsetenv(INSIDE_ENV);
    if (rc != 0) {
        snprintf(why, len, "unshare: %s", strerror(rc));
        return NETFAULT_SKIP;
    }
    int st;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR)
            return 1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

int netfault_setup(char *why, size_t len)
{
    char *lo[] = {"ip", "link", "set", "lo", "up", NULL};
    if (s_run(lo, 1) != 0) {
        snprintf(why, len, "`ip link set lo up` failed (iproute2 missing?)");
        return NETFAULT_SKIP;
    }
    if (s_nft("add table " TABLE, 1) != 0 ||
        s_nft("add chain " TABLE " in { type filter hook input priority 0 ; }", 1) != 0) {
        snprintf(why, len, "nftables is not usable here (nft missing or no nf_tables)");
        return NETFAULT_SKIP;
    }
    return 0;
}

unsigned netfault_port(const char *endpoint)
{
    const char *colon = endpoint ? strrchr(endpoint, ':') : NULL;
    if (!colon || strncmp(endpoint, "tcp://", 6) != 0)
        return 0;
    unsigned long p = strtoul(colon + 1, NULL, 10);
    return p > 0 && p < 65536 ? (unsigned)p : 0;
}

/* The packets our chain's rules matched (the sum of their counters); 0 when unreadable. */
static uint64_t s_counted(void)
{
    FILE *f = popen("nft list chain " TABLE " in 2>/dev/null", "r");
    if (!f)
        return 0;
    uint64_t sum = 0;
    char line[512];
    while (fgets(line, sizeof line, f)) {
        const char *c = strstr(line, "counter packets ");
        if (c)
            sum += strtoull(c + 16, NULL, 10);
    }
    pclose(f);
    return sum;
}

int netfault_apply(netfault_kind kind, unsigned per_mille, const unsigned *ports, size_t n)
{
    char set[256] = "{ ";
    for (size_t i = 0; i < n; i++) {
        size_t k = strlen(set);
        snprintf(set + k, sizeof set - k, "%s%u", i ? ", " : "", ports[i]);
    }
    strncat(set, " }", sizeof set - strlen(set) - 1);
    pthread_mutex_lock(&s_mu);
    uint64_t seen = s_kind != NETFAULT_NONE ? s_counted() : 0;
    if (s_kind == NETFAULT_RESET)
        s_tally.resets += seen;
    else
        s_tally.dropped += seen;
    if (s_kind == NETFAULT_PARTITION && kind != NETFAULT_PARTITION)
        s_tally.partitions++;
    int rc = s_nft("flush chain " TABLE " in", 1) == 0 ? 0 : -1;
    s_kind = NETFAULT_NONE;
    char what[96];
    if (kind == NETFAULT_DROP)
        snprintf(what, sizeof what, "numgen random mod 1000 < %u counter drop", per_mille);
    else if (kind == NETFAULT_PARTITION)
        snprintf(what, sizeof what, "counter drop");
    else if (kind == NETFAULT_RESET)
        snprintf(what, sizeof what, "numgen random mod 1000 < %u counter reject with tcp reset",
                 per_mille);
    for (int dir = 0; rc == 0 && kind != NETFAULT_NONE && dir < 2; dir++) {
        char cmd[512];
        snprintf(cmd, sizeof cmd, "add rule " TABLE " in tcp %s %s %s", dir ? "sport" : "dport",
                 set, what);
        rc = s_nft(cmd, 1) == 0 ? 0 : -1;
    }
    if (rc == 0)
        s_kind = kind;
    pthread_mutex_unlock(&s_mu);
    return rc;
}

void netfault_tally_get(netfault_tally *out)
{
    pthread_mutex_lock(&s_mu);
    *out = s_tally;
    uint64_t now = s_kind != NETFAULT_NONE ? s_counted() : 0;
    if (s_kind == NETFAULT_RESET)
        out->resets += now;
    else
        out->dropped += now;
    pthread_mutex_unlock(&s_mu);
}

const char *netfault_name(netfault_kind kind)
{
    switch (kind) {
    case NETFAULT_DROP:
        return "netns-drop";
    case NETFAULT_PARTITION:
        return "partition";
    case NETFAULT_RESET:
        return "reset";
    default:
        return "none";
    }
}

int netfault_skip(const char *why)
{
    const char *no = getenv("LUGRE_TESTS_NO_SKIP");
    if (no && *no && strcmp(no, "0") != 0) {
        fprintf(stderr, "FAILED (LUGRE_TESTS_NO_SKIP is set, so no skip): %s\n", why);
        return 1;
    }
    fprintf(stderr, "SKIPPED: %s\n", why);
    return NETFAULT_SKIP;
}

int netfault_reexec_tmpfs(char **argv, const char *prefix)
{
    char why[256];
    int rc = netfault_reexec(argv, "-m", why, sizeof why);
    if (rc == NETFAULT_SKIP)
        return netfault_skip(why);
    if (rc != NETFAULT_INSIDE)
        return rc;
    char probe[64];
    if (!fs_temp_dir(probe, sizeof probe, prefix))
        return 1;
    if (mount("tmpfs", probe, "tmpfs", 0, "size=1m") != 0) { /* a container may forbid it */
        snprintf(why, sizeof why, "mount -t tmpfs: %s", strerror(errno));
        rmdir(probe);
        return netfault_skip(why);
    }
    umount2(probe, MNT_DETACH);
    rmdir(probe);
    return NETFAULT_INSIDE;
}
