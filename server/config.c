/* config.c: the option table and everything generated from it. Precedence: defaults, then
 * environment variables, then flags. Nothing here is global: the table is const data. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "budget.h"
#include "config.h"
#include "log.h"
#include "suggest.h"

#define SRV(member, k)                                                                             \
    .offset = offsetof(lugri_daemon_config, server.member),                                        \
    .size = sizeof(((lugre_server_config *)0)->member), .kind = (k)
#define FAULT(member, k)                                                                           \
    .offset = offsetof(lugri_daemon_config, fault.member),                                         \
    .size = sizeof(((lugri_fault_config *)0)->member), .kind = (k)
/* a row's offset into the daemon config is its offset into the server config too */
_Static_assert(offsetof(lugri_daemon_config, server) == 0, "server must come first");

/* --help shows the default, and for numbers the closed range, as lugred's help always did */
#define S_SHOW_DEF .flags = OPT_SHOW_DEF
#define S_RANGE(lo, hi)                                                                            \
    .flags = OPT_BOUNDED | OPT_SHOW_DEF | OPT_SHOW_RANGE, .min = (lo), .max = (hi)
#define S_TEST_HEADING "Test-only options (fault injection; never use them in production):"
static const char *const s_levels[] = {"error", "warn", "info", "debug", NULL};

/* The rows of the one option parser (common/opt.h), over lugri_daemon_config: each row's
 * value lands at .offset, .size bytes wide, as .kind says (config.h). --help, the man page
 * and the bash completion come from these rows as every other program's do. */
static const opt_row s_options[] = {
    {ROW_STR("rpc", NULL, "ENDPOINT",
             "request (ROUTER) endpoint to bind (\"tcp://127.0.0.1:*\": a free port)"),
     ROW_DEF("tcp://127.0.0.1:5555"), S_SHOW_DEF, ROW_ENV("LUGRED_RPC"),
     SRV(rpc_endpoint, LUGRI_OPT_STR)},
    {ROW_STR("pub", NULL, "ENDPOINT", "trace stream (PUB) endpoint to bind"),
     ROW_DEF("tcp://127.0.0.1:5556"), S_SHOW_DEF, ROW_ENV("LUGRED_PUB"),
     SRV(pub_endpoint, LUGRI_OPT_STR)},
    {ROW_ENUM("log-level", NULL, s_levels, "LEVEL",
              "error, warn, info or debug; logs go to stderr"),
     ROW_DEF("info"), S_SHOW_DEF, ROW_ENV("LUGRED_LOG_LEVEL"), SRV(log_level, LUGRI_OPT_LEVEL)},
    {ROW_UINT("max-message-bytes", NULL, "N",
              "largest request; bigger ones get RESOURCE_EXHAUSTED, and past twice this libzmq "
              "drops the connection (ZMQ_MAXMSGSIZE)"),
     ROW_DEF("1048576"), S_RANGE(256, 1 << 30), ROW_ENV("LUGRED_MAX_MESSAGE_BYTES"),
     SRV(max_message_bytes, LUGRI_OPT_U32)},
    {ROW_UINT("max-sessions", NULL, "N", "sessions held at once, in all"), ROW_DEF("100000"),
     S_RANGE(1, 10000000), ROW_ENV("LUGRED_MAX_SESSIONS"), SRV(max_sessions, LUGRI_OPT_U32)},
    {ROW_UINT("max-sessions-per-client", NULL, "N",
              "sessions one client may hold; a client is its ROUTER routing id (per connection, or "
              "the name a client sets with ZMQ_ROUTING_ID), later its CURVE key"),
     ROW_DEF("20000"), S_RANGE(1, 10000000), ROW_ENV("LUGRED_MAX_SESSIONS_PER_CLIENT"),
     SRV(max_sessions_per_client, LUGRI_OPT_U32)},
    {ROW_UINT("max-steps-per-request", NULL, "N", "bound on Step.count"), ROW_DEF("100000"),
     S_RANGE(1, 1000000000), ROW_ENV("LUGRED_MAX_STEPS_PER_REQUEST"),
     SRV(max_steps_per_request, LUGRI_OPT_U32)},
    {ROW_UINT("max-samples-per-batch", NULL, "N",
              "bound on samples in a TraceBatch or ReadTrace reply and on events in a StepReply"),
     ROW_DEF("4096"), S_RANGE(1, 1 << 20), ROW_ENV("LUGRED_MAX_SAMPLES_PER_BATCH"),
     SRV(max_samples_per_batch, LUGRI_OPT_U32)},
    {ROW_UINT("batch-samples", NULL, "N", "samples per TraceBatch when a session does not say"),
     ROW_DEF("256"), S_RANGE(1, 1 << 20), ROW_ENV("LUGRED_BATCH_SAMPLES"),
     SRV(default_batch_samples, LUGRI_OPT_U32)},
    {ROW_UINT("ring-capacity", NULL, "N",
              "trace samples kept per streaming session for ReadTrace (76 bytes each)"),
     ROW_DEF("65536"), S_RANGE(1, 1 << 28), ROW_ENV("LUGRED_RING_CAPACITY"),
     SRV(default_ring_capacity, LUGRI_OPT_U32)},
    {ROW_UINT("max-ring-capacity", NULL, "N", "largest ring a session may ask for"),
     ROW_DEF("4194304"), S_RANGE(1, 1 << 28), ROW_ENV("LUGRED_MAX_RING_CAPACITY"),
     SRV(max_ring_capacity, LUGRI_OPT_U32)},
    {ROW_UINT("idle-timeout", NULL, "SECONDS",
              "sessions unused this long are destroyed (0: never) unless Create says otherwise"),
     ROW_DEF("0"), S_RANGE(0, 100000000), ROW_ENV("LUGRED_IDLE_TIMEOUT"),
     SRV(default_idle_timeout_s, LUGRI_OPT_U32)},
    {ROW_DBL("run-slice-ms", NULL, "MS",
             "simulation work per loop turn for Run and real-time sessions (bounds latency)"),
     ROW_DEF("5"), S_RANGE(0.050000000000000003, 1000), ROW_ENV("LUGRED_RUN_SLICE_MS"),
     SRV(run_slice_ms, LUGRI_OPT_F64)},
    {ROW_UINT("pub-hwm", NULL, "N",
              "trace messages queued per subscriber before PUB drops (ZMQ_SNDHWM)"),
     ROW_DEF("10000"), S_RANGE(1, 10000000), ROW_ENV("LUGRED_PUB_HWM"),
     SRV(pub_hwm, LUGRI_OPT_U32)},
    {ROW_STR("stream-queue", NULL, "SIZE",
             "bytes of trace messages queued per subscriber before PUB drops (bytes, or K/M/G): "
             "the PUB high-water mark is this over the largest TraceBatch (32 KiB), at least 1, "
             "at most --pub-hwm"),
     ROW_DEF("4M"), S_SHOW_DEF, ROW_ENV("LUGRED_STREAM_QUEUE"),
     SRV(stream_queue_bytes, LUGRI_OPT_SIZE)},
    /* # security: CURVE, the allowlist, --insecure (security.c, docs/security.md) */
    {ROW_STR("secret-key", NULL, "FILE",
             "the daemon's secret certificate (lugre keygen NAME: NAME_secret): CURVE on both "
             "sockets, clients need NAME's public key; needs --keys-dir"),
     ROW_ENV("LUGRED_SECRET_KEY"), SRV(secret_key_file, LUGRI_OPT_STR)},
    {ROW_STR("keys-dir", NULL, "DIR",
             "the allowlist: public certificates in DIR/controllers/*.key (may do everything) and "
             "DIR/monitors/*.key (may only read); SIGHUP rereads it"),
     ROW_ENV("LUGRED_KEYS_DIR"), SRV(keys_dir, LUGRI_OPT_STR)},
    {ROW_STR("allow", NULL, "DIR", "the same as --keys-dir"), SRV(keys_dir, LUGRI_OPT_STR)},
    {ROW_FLAG("insecure", NULL,
              "allow binding endpoints other hosts can reach without CURVE (refused otherwise)"),
     ROW_DEF("0"), ROW_ENV("LUGRED_INSECURE"), SRV(insecure, LUGRI_OPT_FLAG)},
    /* # end of security */
    /* # persistence: --state-dir, --checkpoint-interval (persist.c, checkpoint.c) */
    {ROW_STR(
         "state-dir", NULL, "DIR",
         "keep every session in DIR/sessions/<id>.snap (written every --checkpoint-interval and at "
         "SIGTERM, restored at start; corrupt files go to DIR/corrupt/); unset: keep nothing"),
     ROW_ENV("LUGRED_STATE_DIR"), SRV(state_dir, LUGRI_OPT_STR)},
    {ROW_DBL(
         "checkpoint-interval", NULL, "SECONDS",
         "how often the sessions changed since their last write are written (with --state-dir)"),
     ROW_DEF("10"), S_RANGE(0.01, 86400), ROW_ENV("LUGRED_CHECKPOINT_INTERVAL"),
     SRV(checkpoint_interval_s, LUGRI_OPT_F64)},
    /* the work limits of robust stepping: no request holds the loop for long */
    {ROW_DBL("max-step-ms", NULL, "MS",
             "a Step stops after this long (RESOURCE_EXHAUSTED with current_step; the steps done "
             "are kept): long spans belong in Run, which yields every --run-slice-ms"),
     ROW_DEF("1000"), S_RANGE(1, 3600000), ROW_ENV("LUGRED_MAX_STEP_MS"),
     SRV(max_step_ms, LUGRI_OPT_F64)},
    {ROW_UINT(
         "max-internal-steps", NULL, "N",
         "largest solver.max_internal_steps a session may ask for (bounds one communication step)"),
     ROW_DEF("1000000"), S_RANGE(100000, 1000000000), ROW_ENV("LUGRED_MAX_INTERNAL_STEPS"),
     SRV(max_internal_steps, LUGRI_OPT_U32)},
    {ROW_UINT("batch-threads", NULL, "N",
              "threads that step a BatchStep's sessions, the loop's included (0: one per CPU the "
              "daemon may use; 1: the loop's alone)"),
     ROW_DEF("0"), S_RANGE(0, 64), ROW_ENV("LUGRED_BATCH_THREADS"),
     SRV(batch_threads, LUGRI_OPT_U32)},
    /* retries of clients that set Request.client_id are answered once (retry_cache.h) */
    {ROW_UINT("retry-cache-clients", NULL, "N",
              "clients whose latest state-changing reply is kept, so that a retry is answered, not "
              "applied twice (the least recently heard-from go first)"),
     ROW_DEF("16384"), S_RANGE(1, 1 << 24), ROW_ENV("LUGRED_RETRY_CACHE_CLIENTS"),
     SRV(retry_cache_clients, LUGRI_OPT_U32)},
    {ROW_UINT("retry-cache-kib", NULL, "KIB",
              "memory for those replies at most (a reply above an eighth of it is not kept)"),
     ROW_DEF("8192"), S_RANGE(1, 1 << 22), ROW_ENV("LUGRED_RETRY_CACHE_KIB"),
     SRV(retry_cache_kib, LUGRI_OPT_U32)},
    /* # end of persistence */
    /* # real time: the deadline loop's thread priority (rt_priority.c) */
    {ROW_UINT("realtime-priority", NULL, "N",
              "run the loop under SCHED_FIFO at priority N (1-99) and lock memory (mlockall); "
              "needs CAP_SYS_NICE (docker: --cap-add=SYS_NICE --ulimit rtprio=99), logs what is "
              "refused; 0: the normal scheduler"),
     ROW_DEF("0"), S_RANGE(0, 99), ROW_ENV("LUGRED_REALTIME_PRIORITY"),
     SRV(realtime_priority, LUGRI_OPT_U32)},
    {ROW_UINT("spin-us", NULL, "N",
              "wake N microseconds before each real-time step's deadline and busy-wait the rest "
              "(requests are still answered), so the step starts without the timer's wake-up "
              "latency; costs that much CPU per step (1 kHz, N 100: a tenth of a core); 0: off"),
     ROW_DEF("0"), S_RANGE(0, 1000), ROW_ENV("LUGRED_SPIN_US"), SRV(spin_us, LUGRI_OPT_U32)},
    /* # end of real time */
    /* # floods: peers without keys cannot lock others out (server.c, docs/security.md) */
    {ROW_UINT("handshake-timeout", NULL, "MS",
              "close a connection that has not finished its ZMTP/CURVE greeting this long after it "
              "was accepted (ZMQ_HANDSHAKE_IVL, on every listening socket)"),
     ROW_DEF("5000"), S_RANGE(100, 600000), ROW_ENV("LUGRED_HANDSHAKE_TIMEOUT"),
     SRV(handshake_timeout_ms, LUGRI_OPT_U32)},
    {ROW_UINT("heartbeat", NULL, "MS",
              "ping every peer this often and close those silent for three times as long "
              "(ZMQ_HEARTBEAT_IVL, _TIMEOUT, _TTL); 0: no heartbeats"),
     ROW_DEF("10000"), S_RANGE(0, 600000), ROW_ENV("LUGRED_HEARTBEAT"),
     SRV(heartbeat_ms, LUGRI_OPT_U32)},
    /* # end of floods */
    /* # memory budget (budget.c, docs/tenancy.md) */
    {ROW_STR("memory-limit", NULL, "SIZE",
             "memory the sessions, trace rings and buffers may take in all (bytes, or K/M/G); past "
             "it requests get RESOURCE_EXHAUSTED; auto: half of the smaller of the cgroup's "
             "memory.max and MemTotal; 0: no limit"),
     ROW_DEF("auto"), S_SHOW_DEF, ROW_ENV("LUGRED_MEMORY_LIMIT"),
     SRV(memory_limit, LUGRI_OPT_SIZE)},
    {ROW_STR("memory-limit-per-client", NULL, "SIZE",
             "the share of it one client may take (a client as for --max-sessions-per-client); "
             "auto: half of --memory-limit; 0: no limit but the total"),
     ROW_DEF("auto"), S_SHOW_DEF, ROW_ENV("LUGRED_MEMORY_LIMIT_PER_CLIENT"),
     SRV(memory_limit_per_client, LUGRI_OPT_SIZE)},
    /* # end of memory budget */
    /* # fit jobs: Fit, FitStatus, FitCancel on threads of their own (fit_jobs.c) */
    {ROW_UINT("fit-jobs", NULL, "N",
              "fit jobs running at once, in all, each on a thread of its own (a Fit past it "
              "gets RESOURCE_EXHAUSTED); 0: Fit is refused"),
     ROW_DEF("2"), S_RANGE(0, 64), ROW_ENV("LUGRED_FIT_JOBS"), SRV(fit_jobs, LUGRI_OPT_U32)},
    {ROW_UINT("fit-jobs-per-client", NULL, "N", "fit jobs one client may have running at once"),
     ROW_DEF("1"), S_RANGE(1, 64), ROW_ENV("LUGRED_FIT_JOBS_PER_CLIENT"),
     SRV(fit_jobs_per_client, LUGRI_OPT_U32)},
    {ROW_DBL("fit-max-seconds", NULL, "SECONDS",
             "a fit job stops after this long (its best estimate so far, not converged); a Fit "
             "asking for more is refused"),
     ROW_DEF("3600"), S_RANGE(1, 604800), ROW_ENV("LUGRED_FIT_MAX_SECONDS"),
     SRV(fit_max_seconds, LUGRI_OPT_F64)},
    {ROW_DBL("fit-keep-seconds", NULL, "SECONDS",
             "a finished fit job's result is kept this long for FitStatus, then dropped"),
     ROW_DEF("600"), S_RANGE(1, 604800), ROW_ENV("LUGRED_FIT_KEEP_SECONDS"),
     SRV(fit_keep_seconds, LUGRI_OPT_F64)},
    {ROW_DBL("fit-orphan-seconds", NULL, "SECONDS",
             "a running fit job whose client sent no FitStatus for this long is cancelled (the "
             "client is gone), so that it does not hold its slot until --fit-max-seconds"),
     ROW_DEF("60"), S_RANGE(1, 604800), ROW_ENV("LUGRED_FIT_ORPHAN_SECONDS"),
     SRV(fit_orphan_seconds, LUGRI_OPT_F64)},
    /* # end of fit jobs */
    {ROW_ACTION("help", NULL, "print this help and exit"), .kind = LUGRI_OPT_ACTION},
    {ROW_ACTION("help-params", NULL, "print the model parameter table and exit"),
     .kind = LUGRI_OPT_ACTION},
    {ROW_ACTION("version", NULL, "print the version and exit"), .kind = LUGRI_OPT_ACTION},
    /* the build's documents (cmake/docs.cmake): the man page and the bash completion */
    {ROW_ACTION("help-man", NULL, "print the man page (roff) and exit"), ROW_FLAGS(OPT_HIDDEN),
     .kind = LUGRI_OPT_ACTION},
    {ROW_ACTION("help-completion", NULL, "print the bash completion and exit"),
     ROW_FLAGS(OPT_HIDDEN), .kind = LUGRI_OPT_ACTION},
    {ROW_HEADING(S_TEST_HEADING)},
    {ROW_DBL("fault-drop-replies", NULL, "FRACTION",
             "TEST ONLY: never send this fraction of replies (exercises client retries)"),
     ROW_DEF("0"), S_RANGE(0, 1), FAULT(drop_replies, LUGRI_OPT_F64)},
    {ROW_UINT("fault-delay-ms", NULL, "N",
              "TEST ONLY: hold every reply this long before sending it"),
     ROW_DEF("0"), S_RANGE(0, 60000), FAULT(delay_ms, LUGRI_OPT_U32)},
    {ROW_UINT("fault-delay-after", NULL, "N",
              "TEST ONLY: send the first N replies at once, and hold only those after them"),
     ROW_DEF("0"), S_RANGE(0, 4294967295.0), FAULT(delay_after, LUGRI_OPT_U32)},
    {ROW_UINT("fault-seed", NULL, "N", "TEST ONLY: seed of the reply-drop draw"), ROW_DEF("1"),
     S_RANGE(0, 4294967295.0), FAULT(seed, LUGRI_OPT_U32)},
    OPT_ROW_END,
};

#undef SRV
#undef FAULT
#undef S_SHOW_DEF
#undef S_RANGE

#define NOPTIONS (sizeof s_options / sizeof s_options[0] - 1) /* without the end */

const opt_row *lugri_options(size_t *count)
{
    if (count)
        *count = NOPTIONS;
    return s_options;
}

const opt_row *lugri_option_find(const char *name)
{
    for (size_t i = 0; name && i < NOPTIONS; i++)
        if (s_options[i].type != OPT_HEADING && strcmp(s_options[i].name, name) == 0)
            return &s_options[i];
    return NULL;
}

int lugri_option_test_only(const opt_row *o)
{
    return o->kind != LUGRI_OPT_ACTION && o->type != OPT_HEADING &&
           o->offset >= offsetof(lugri_daemon_config, fault);
}

/* "did you mean", worded as every lugre command's parser words it (common/opt.c) */
static void s_did_you_mean(char *err, size_t errlen, const char *near, const char *dashes)
{
    size_t n = strlen(err);
    if (near && n < errlen)
        snprintf(err + n, errlen - n, "; did you mean '%s%s'?", dashes, near);
}

static void s_bad_choice(const opt_row *o, const char *text, char *err, size_t errlen)
{
    size_t n = 0, used = 0;
    char list[128] = "";
    for (; o->choices && o->choices[n]; n++)
        ;
    for (size_t i = 0; i < n && used < sizeof list; i++)
        used += (size_t)snprintf(list + used, sizeof list - used, "%s%s",
                                 i ? (i + 1 == n ? " or " : ", ") : "", o->choices[i]);
    snprintf(err, errlen, "--%s %s: want %s", o->name, text, list);
    s_did_you_mean(err, errlen, suggest_best(text, o->choices, n), "");
}

/* An unknown --NAME: the nearest row --help shows, if one is near. */
static void s_unknown(const char *name, char *err, size_t errlen)
{
    const char *names[NOPTIONS];
    size_t k = 0;
    for (size_t i = 0; i < NOPTIONS; i++)
        if (s_options[i].type != OPT_HEADING && !(s_options[i].flags & OPT_HIDDEN))
            names[k++] = s_options[i].name;
    snprintf(err, errlen, "unknown option '--%s'", name);
    s_did_you_mean(err, errlen, suggest_best(name, names, k), "--");
    size_t n = strlen(err);
    if (n < errlen)
        snprintf(err + n, errlen - n, " (see 'lugred --help')");
}

int lugri_option_set(lugri_daemon_config *c, const opt_row *o, const char *text, char *err,
                     size_t errlen)
{
    char *base = (char *)c + o->offset;
    if (!text)
        text = "";
    switch ((lugri_opt_type)o->kind) {
    case LUGRI_OPT_STR: {
        size_t n = strlen(text);
        if (n == 0 || n >= o->size) {
            snprintf(err, errlen, "--%s: must be 1 to %zu characters", o->name, o->size - 1);
            return LUGRE_EINVAL;
        }
        memcpy(base, text, n + 1);
        return LUGRE_OK;
    }
    case LUGRI_OPT_LEVEL: {
        lugre_log_level lv;
        if (lugri_log_level_parse(text, &lv) != 0) {
            s_bad_choice(o, text, err, errlen);
            return LUGRE_EINVAL;
        }
        memcpy(base, &lv, sizeof lv);
        return LUGRE_OK;
    }
    case LUGRI_OPT_U32:
    case LUGRI_OPT_F64: {
        char *end = NULL;
        errno = 0;
        double v = strtod(text, &end);
        if (end == text || *end != '\0' || errno == ERANGE || !isfinite(v)) {
            snprintf(err, errlen, "--%s: '%s' is not a number", o->name, text);
            return LUGRE_EINVAL;
        }
        if (o->kind == LUGRI_OPT_U32 && v != floor(v)) {
            snprintf(err, errlen, "--%s: '%s' is not a whole number", o->name, text);
            return LUGRE_EINVAL;
        }
        if (v < o->min || v > o->max) {
            snprintf(err, errlen, "--%s: %s is out of range [%.15g, %.15g]", o->name, text, o->min,
                     o->max);
            return LUGRE_EINVAL;
        }
        if (o->kind == LUGRI_OPT_U32) {
            uint32_t u = (uint32_t)v;
            memcpy(base, &u, sizeof u);
        } else {
            memcpy(base, &v, sizeof v);
        }
        return LUGRE_OK;
    }
    case LUGRI_OPT_FLAG: {
        int on = !strcmp(text, "1") || !strcmp(text, "true") || !strcmp(text, "yes");
        if (!on && strcmp(text, "0") && strcmp(text, "false") && strcmp(text, "no")) {
            snprintf(err, errlen, "--%s: '%s' is not 1/0, true/false or yes/no", o->name, text);
            return LUGRE_EINVAL;
        }
        memcpy(base, &on, sizeof on);
        return LUGRE_OK;
    }
    case LUGRI_OPT_SIZE: {
        uint64_t v = LUGRE_MEMORY_AUTO;
        if (strcmp(text, "auto") != 0 && lugri_budget_parse_size(text, &v) != 0) {
            snprintf(err, errlen, "--%s: '%s' is not a size (bytes, or with K, M or G; auto; 0)",
                     o->name, text);
            return LUGRE_EINVAL;
        }
        memcpy(base, &v, sizeof v);
        return LUGRE_OK;
    }
    case LUGRI_OPT_ACTION:
        break;
    }
    snprintf(err, errlen, "--%s takes no value", o->name);
    return LUGRE_EINVAL;
}

static void s_defaults(lugri_daemon_config *c)
{
    memset(c, 0, sizeof *c);
    char err[160];
    for (size_t i = 0; i < NOPTIONS; i++)
        if (s_options[i].def && s_options[i].kind != LUGRI_OPT_ACTION)
            (void)lugri_option_set(c, &s_options[i], s_options[i].def, err, sizeof err);
}

void lugre_server_config_default(lugre_server_config *c)
{
    lugri_daemon_config d;
    s_defaults(&d);
    *c = d.server;
}

static const char *s_env_lookup(char *const *envp, const char *name)
{
    size_t n = strlen(name);
    for (; envp && *envp; envp++)
        if (strncmp(*envp, name, n) == 0 && (*envp)[n] == '=')
            return *envp + n + 1;
    return NULL;
}

static int s_action_of(const char *name)
{
    return strcmp(name, "help") == 0              ? LUGRI_CONFIG_HELP
           : strcmp(name, "help-params") == 0     ? LUGRI_CONFIG_HELP_PARAMS
           : strcmp(name, "help-man") == 0        ? LUGRI_CONFIG_HELP_MAN
           : strcmp(name, "help-completion") == 0 ? LUGRI_CONFIG_HELP_COMPLETION
                                                  : LUGRI_CONFIG_VERSION;
}

int lugri_config_parse(lugri_daemon_config *c, int argc, char *const *argv, char *const *envp,
                       lugri_config_action *action, char *err, size_t errlen)
{
    s_defaults(c);
    *action = LUGRI_CONFIG_RUN;
    for (size_t i = 0; i < NOPTIONS; i++) {
        const char *v = s_options[i].env ? s_env_lookup(envp, s_options[i].env) : NULL;
        if (!v)
            continue;
        int rc = lugri_option_set(c, &s_options[i], v, err, errlen);
        if (rc != LUGRE_OK) {
            size_t n = strlen(err);
            snprintf(err + n, n < errlen ? errlen - n : 0, " (from %s)", s_options[i].env);
            return rc;
        }
    }
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        if (strncmp(arg, "--", 2) != 0) {
            snprintf(err, errlen, "'%s': expected an option (see --help)", arg);
            return LUGRE_EINVAL;
        }
        char name[64];
        const char *eq = strchr(arg + 2, '=');
        size_t n = eq ? (size_t)(eq - arg - 2) : strlen(arg + 2);
        if (n >= sizeof name)
            n = sizeof name - 1;
        memcpy(name, arg + 2, n);
        name[n] = '\0';
        const opt_row *o = lugri_option_find(name);
        if (!o) {
            s_unknown(name, err, errlen);
            return LUGRE_EINVAL;
        }
        if (o->kind == LUGRI_OPT_ACTION) {
            if (eq) {
                snprintf(err, errlen, "--%s takes no value", name);
                return LUGRE_EINVAL;
            }
            *action = (lugri_config_action)s_action_of(name);
            continue;
        }
        const char *value = eq ? eq + 1 : NULL;
        if (!value && o->kind == LUGRI_OPT_FLAG)
            value = "1";
        if (!value) {
            if (i + 1 >= argc) {
                snprintf(err, errlen, "--%s needs a value (%s)", name, o->metavar);
                return LUGRE_EINVAL;
            }
            value = argv[++i];
        }
        int rc = lugri_option_set(c, o, value, err, errlen);
        if (rc != LUGRE_OK)
            return rc;
    }
    return lugri_config_validate(&c->server, err, errlen);
}

int lugri_config_validate(const lugre_server_config *c, char *err, size_t errlen)
{
    if (!c->rpc_endpoint[0] || !c->pub_endpoint[0]) {
        snprintf(err, errlen, "--rpc and --pub must both be set");
        return LUGRE_EINVAL;
    }
    if (strcmp(c->rpc_endpoint, c->pub_endpoint) == 0 && !strchr(c->rpc_endpoint, '*')) {
        snprintf(err, errlen, "--rpc and --pub must differ (%s)", c->rpc_endpoint);
        return LUGRE_EINVAL;
    }
    if (c->default_batch_samples > c->max_samples_per_batch) {
        snprintf(err, errlen, "--batch-samples %u exceeds --max-samples-per-batch %u",
                 c->default_batch_samples, c->max_samples_per_batch);
        return LUGRE_EINVAL;
    }
    if (c->default_ring_capacity > c->max_ring_capacity) {
        snprintf(err, errlen, "--ring-capacity %u exceeds --max-ring-capacity %u",
                 c->default_ring_capacity, c->max_ring_capacity);
        return LUGRE_EINVAL;
    }
    /* the same bounds the table gives, for configs built in code (embedding); the rows of
     * the test-only faults lie beside the server configuration, not in it */
    for (size_t i = 0; i < NOPTIONS; i++) {
        const opt_row *o = &s_options[i];
        if (o->kind == LUGRI_OPT_ACTION || o->type == OPT_HEADING ||
            o->offset + o->size > sizeof *c)
            continue;
        const char *base = (const char *)c + o->offset;
        double v;
        if (o->kind == LUGRI_OPT_U32) {
            uint32_t u;
            memcpy(&u, base, sizeof u);
            v = u;
        } else if (o->kind == LUGRI_OPT_F64) {
            memcpy(&v, base, sizeof v);
        } else {
            continue;
        }
        if (!(v >= o->min && v <= o->max)) {
            snprintf(err, errlen, "%s = %.15g is out of range [%.15g, %.15g]", o->name, v, o->min,
                     o->max);
            return LUGRE_EINVAL;
        }
    }
    if (c->memory_limit != LUGRE_MEMORY_AUTO && c->memory_limit &&
        c->memory_limit_per_client != LUGRE_MEMORY_AUTO &&
        c->memory_limit_per_client > c->memory_limit) {
        snprintf(err, errlen, "--memory-limit-per-client %llu exceeds --memory-limit %llu",
                 (unsigned long long)c->memory_limit_per_client,
                 (unsigned long long)c->memory_limit);
        return LUGRE_EINVAL;
    }
    if (c->stream_queue_bytes == LUGRE_MEMORY_AUTO) {
        snprintf(err, errlen, "--stream-queue takes a size (bytes, or with K, M or G), not auto");
        return LUGRE_EINVAL;
    }
    if (c->log_level < LUGRE_LOG_ERROR || c->log_level > LUGRE_LOG_DEBUG) {
        snprintf(err, errlen, "log-level %d is not a level", (int)c->log_level);
        return LUGRE_EINVAL;
    }
    return LUGRE_OK;
}
