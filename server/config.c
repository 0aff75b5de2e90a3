/* config.c: the option table and everything generated from it. Precedence: defaults, then
 * environment variables, then flags. Nothing here is global: the table is const data. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "budget.h"
#include "config.h"
#include "log.h"

#define OFF(member)                                                                                \
    offsetof(lugri_daemon_config, server.member), sizeof(((lugre_server_config *)0)->member)
#define FOFF(member)                                                                               \
    offsetof(lugri_daemon_config, fault.member), sizeof(((lugri_fault_config *)0)->member)
#define NONE 0, 0
/* a row's offset into the daemon config is its offset into the server config too */
_Static_assert(offsetof(lugri_daemon_config, server) == 0, "server must come first");

static const lugri_option s_options[] = {
    {"rpc", LUGRI_OPT_STR, OFF(rpc_endpoint), "tcp://127.0.0.1:5555", 0, 0, "LUGRED_RPC",
     "ENDPOINT", "request (ROUTER) endpoint to bind (\"tcp://127.0.0.1:*\": a free port)", 0},
    {"pub", LUGRI_OPT_STR, OFF(pub_endpoint), "tcp://127.0.0.1:5556", 0, 0, "LUGRED_PUB",
     "ENDPOINT", "trace stream (PUB) endpoint to bind", 0},
    {"log-level", LUGRI_OPT_LEVEL, OFF(log_level), "info", 0, 0, "LUGRED_LOG_LEVEL", "LEVEL",
     "error, warn, info or debug; logs go to stderr", 0},
    {"max-message-bytes", LUGRI_OPT_U32, OFF(max_message_bytes), "1048576", 256, 1 << 30,
     "LUGRED_MAX_MESSAGE_BYTES", "N",
     "largest request; bigger ones get RESOURCE_EXHAUSTED, and past twice this libzmq drops "
     "the connection (ZMQ_MAXMSGSIZE)",
     0},
    {"max-sessions", LUGRI_OPT_U32, OFF(max_sessions), "100000", 1, 10000000, "LUGRED_MAX_SESSIONS",
     "N", "sessions held at once, in all", 0},
    {"max-sessions-per-client", LUGRI_OPT_U32, OFF(max_sessions_per_client), "20000", 1, 10000000,
     "LUGRED_MAX_SESSIONS_PER_CLIENT", "N",
     "sessions one client may hold; a client is its ROUTER routing id (per connection, or "
     "the name a client sets with ZMQ_ROUTING_ID), later its CURVE key",
     0},
    {"max-steps-per-request", LUGRI_OPT_U32, OFF(max_steps_per_request), "100000", 1, 1000000000,
     "LUGRED_MAX_STEPS_PER_REQUEST", "N", "bound on Step.count", 0},
    {"max-samples-per-batch", LUGRI_OPT_U32, OFF(max_samples_per_batch), "4096", 1, 1 << 20,
     "LUGRED_MAX_SAMPLES_PER_BATCH", "N",
     "bound on samples in a TraceBatch or ReadTrace reply and on events in a StepReply", 0},
    {"batch-samples", LUGRI_OPT_U32, OFF(default_batch_samples), "256", 1, 1 << 20,
     "LUGRED_BATCH_SAMPLES", "N", "samples per TraceBatch when a session does not say", 0},
    {"ring-capacity", LUGRI_OPT_U32, OFF(default_ring_capacity), "65536", 1, 1 << 28,
     "LUGRED_RING_CAPACITY", "N",
     "trace samples kept per streaming session for ReadTrace (76 bytes each)", 0},
    {"max-ring-capacity", LUGRI_OPT_U32, OFF(max_ring_capacity), "4194304", 1, 1 << 28,
     "LUGRED_MAX_RING_CAPACITY", "N", "largest ring a session may ask for", 0},
    {"idle-timeout", LUGRI_OPT_U32, OFF(default_idle_timeout_s), "0", 0, 100000000,
     "LUGRED_IDLE_TIMEOUT", "SECONDS",
     "sessions unused this long are destroyed (0: never) unless Create says otherwise", 0},
    {"run-slice-ms", LUGRI_OPT_F64, OFF(run_slice_ms), "5", 0.05, 1000, "LUGRED_RUN_SLICE_MS", "MS",
     "simulation work per loop turn for Run and real-time sessions (bounds latency)", 0},
    {"pub-hwm", LUGRI_OPT_U32, OFF(pub_hwm), "10000", 1, 10000000, "LUGRED_PUB_HWM", "N",
     "trace messages queued per subscriber before PUB drops (ZMQ_SNDHWM)", 0},
    /* # security: CURVE, the allowlist, --insecure (security.c, docs/security.md) */
    {"secret-key", LUGRI_OPT_STR, OFF(secret_key_file), NULL, 0, 0, "LUGRED_SECRET_KEY", "FILE",
     "the daemon's secret certificate (lugre keygen NAME: NAME_secret): CURVE on both sockets, "
     "clients need NAME's public key; needs --keys-dir",
     0},
    {"keys-dir", LUGRI_OPT_STR, OFF(keys_dir), NULL, 0, 0, "LUGRED_KEYS_DIR", "DIR",
     "the allowlist: public certificates in DIR/controllers/*.key (may do everything) and "
     "DIR/monitors/*.key (may only read); SIGHUP rereads it",
     0},
    {"allow", LUGRI_OPT_STR, OFF(keys_dir), NULL, 0, 0, NULL, "DIR", "the same as --keys-dir", 0},
    {"insecure", LUGRI_OPT_FLAG, OFF(insecure), "0", 0, 1, "LUGRED_INSECURE", NULL,
     "allow binding endpoints other hosts can reach without CURVE (refused otherwise)", 0},
    /* # end of security */
    /* # persistence: --state-dir, --checkpoint-interval (persist.c, checkpoint.c) */
    {"state-dir", LUGRI_OPT_STR, OFF(state_dir), NULL, 0, 0, "LUGRED_STATE_DIR", "DIR",
     "keep every session in DIR/sessions/<id>.snap (written every --checkpoint-interval and "
     "at SIGTERM, restored at start; corrupt files go to DIR/corrupt/); unset: keep nothing",
     0},
    {"checkpoint-interval", LUGRI_OPT_F64, OFF(checkpoint_interval_s), "10", 0.01, 86400,
     "LUGRED_CHECKPOINT_INTERVAL", "SECONDS",
     "how often the sessions changed since their last write are written (with --state-dir)", 0},
    /* the work limits of robust stepping: no request holds the loop for long */
    {"max-step-ms", LUGRI_OPT_F64, OFF(max_step_ms), "1000", 1, 3600000, "LUGRED_MAX_STEP_MS", "MS",
     "a Step stops after this long (RESOURCE_EXHAUSTED with current_step; the steps done are "
     "kept): long spans belong in Run, which yields every --run-slice-ms",
     0},
    {"max-internal-steps", LUGRI_OPT_U32, OFF(max_internal_steps), "1000000", 100000, 1000000000,
     "LUGRED_MAX_INTERNAL_STEPS", "N",
     "largest solver.max_internal_steps a session may ask for (bounds one communication step)", 0},
    {"batch-threads", LUGRI_OPT_U32, OFF(batch_threads), "0", 0, 64, "LUGRED_BATCH_THREADS", "N",
     "threads that step a BatchStep's sessions, the loop's included (0: one per CPU the daemon "
     "may use; 1: the loop's alone)",
     0},
    /* retries of clients that set Request.client_id are answered once (retry_cache.h) */
    {"retry-cache-clients", LUGRI_OPT_U32, OFF(retry_cache_clients), "16384", 1, 1 << 24,
     "LUGRED_RETRY_CACHE_CLIENTS", "N",
     "clients whose latest state-changing reply is kept, so that a retry is answered, not "
     "applied twice (the least recently heard-from go first)",
     0},
    {"retry-cache-kib", LUGRI_OPT_U32, OFF(retry_cache_kib), "8192", 1, 1 << 22,
     "LUGRED_RETRY_CACHE_KIB", "KIB",
     "memory for those replies at most (a reply above an eighth of it is not kept)", 0},
    /* # end of persistence */
    /* # real time: the deadline loop's thread priority (rt_priority.c) */
    {"realtime-priority", LUGRI_OPT_U32, OFF(realtime_priority), "0", 0, 99,
     "LUGRED_REALTIME_PRIORITY", "N",
     "run the loop under SCHED_FIFO at priority N (1-99) and lock memory (mlockall); needs "
     "CAP_SYS_NICE (docker: --cap-add=SYS_NICE --ulimit rtprio=99), logs what is refused; "
     "0: the normal scheduler",
     0},
    {"spin-us", LUGRI_OPT_U32, OFF(spin_us), "0", 0, 1000, "LUGRED_SPIN_US", "N",
     "wake N microseconds before each real-time step's deadline and busy-wait the rest "
     "(requests are still answered), so the step starts without the timer's wake-up "
     "latency; costs that much CPU per step (1 kHz, N 100: a tenth of a core); 0: off",
     0},
    /* # end of real time */
    /* # floods: peers without keys cannot lock others out (server.c, docs/security.md) */
    {"handshake-timeout", LUGRI_OPT_U32, OFF(handshake_timeout_ms), "5000", 100, 600000,
     "LUGRED_HANDSHAKE_TIMEOUT", "MS",
     "close a connection that has not finished its ZMTP/CURVE greeting this long after it "
     "was accepted (ZMQ_HANDSHAKE_IVL, on every listening socket)",
     0},
    {"heartbeat", LUGRI_OPT_U32, OFF(heartbeat_ms), "10000", 0, 600000, "LUGRED_HEARTBEAT", "MS",
     "ping every peer this often and close those silent for three times as long "
     "(ZMQ_HEARTBEAT_IVL, _TIMEOUT, _TTL); 0: no heartbeats",
     0},
    /* # end of floods */
    /* # memory budget (budget.c, docs/tenancy.md) */
    {"memory-limit", LUGRI_OPT_SIZE, OFF(memory_limit), "auto", 0, 0, "LUGRED_MEMORY_LIMIT", "SIZE",
     "memory the sessions, trace rings and buffers may take in all (bytes, or K/M/G); past it "
     "requests get RESOURCE_EXHAUSTED; auto: half of the smaller of the cgroup's memory.max "
     "and MemTotal; 0: no limit",
     0},
    {"memory-limit-per-client", LUGRI_OPT_SIZE, OFF(memory_limit_per_client), "auto", 0, 0,
     "LUGRED_MEMORY_LIMIT_PER_CLIENT", "SIZE",
     "the share of it one client may take (a client as for --max-sessions-per-client); auto: "
     "half of --memory-limit; 0: no limit but the total",
     0},
    /* # end of memory budget */
    /* # fit jobs: Fit, FitStatus, FitCancel on threads of their own (fit_jobs.c) */
    {"fit-jobs", LUGRI_OPT_U32, OFF(fit_jobs), "2", 0, 64, "LUGRED_FIT_JOBS", "N",
     "fit jobs running at once, in all, each on a thread of its own (a Fit past it gets "
     "RESOURCE_EXHAUSTED); 0: Fit is refused",
     0},
    {"fit-jobs-per-client", LUGRI_OPT_U32, OFF(fit_jobs_per_client), "1", 1, 64,
     "LUGRED_FIT_JOBS_PER_CLIENT", "N", "fit jobs one client may have running at once", 0},
    {"fit-max-seconds", LUGRI_OPT_F64, OFF(fit_max_seconds), "3600", 1, 604800,
     "LUGRED_FIT_MAX_SECONDS", "SECONDS",
     "a fit job stops after this long (its best estimate so far, not converged); a Fit asking "
     "for more is refused",
     0},
    {"fit-keep-seconds", LUGRI_OPT_F64, OFF(fit_keep_seconds), "600", 1, 604800,
     "LUGRED_FIT_KEEP_SECONDS", "SECONDS",
     "a finished fit job's result is kept this long for FitStatus, then dropped", 0},
    {"fit-orphan-seconds", LUGRI_OPT_F64, OFF(fit_orphan_seconds), "60", 1, 604800,
     "LUGRED_FIT_ORPHAN_SECONDS", "SECONDS",
     "a running fit job whose client sent no FitStatus for this long is cancelled (the client "
     "is gone), so that it does not hold its slot until --fit-max-seconds",
     0},
    /* # end of fit jobs */
    {"fault-drop-replies", LUGRI_OPT_F64, FOFF(drop_replies), "0", 0, 1, NULL, "FRACTION",
     "TEST ONLY: never send this fraction of replies (exercises client retries)", 1},
    {"fault-delay-ms", LUGRI_OPT_U32, FOFF(delay_ms), "0", 0, 60000, NULL, "N",
     "TEST ONLY: hold every reply this long before sending it", 1},
    {"fault-delay-after", LUGRI_OPT_U32, FOFF(delay_after), "0", 0, 4294967295.0, NULL, "N",
     "TEST ONLY: send the first N replies at once, and hold only those after them", 1},
    {"fault-seed", LUGRI_OPT_U32, FOFF(seed), "1", 0, 4294967295.0, NULL, "N",
     "TEST ONLY: seed of the reply-drop draw", 1},
    {"help", LUGRI_OPT_ACTION, NONE, NULL, 0, 0, NULL, NULL, "print this help and exit", 0},
    {"help-params", LUGRI_OPT_ACTION, NONE, NULL, 0, 0, NULL, NULL,
     "print the model parameter table and exit", 0},
    {"version", LUGRI_OPT_ACTION, NONE, NULL, 0, 0, NULL, NULL, "print the version and exit", 0},
};

#undef OFF
#undef NONE

#define NOPTIONS (sizeof s_options / sizeof s_options[0])

const lugri_option *lugri_options(size_t *count)
{
    if (count)
        *count = NOPTIONS;
    return s_options;
}

const lugri_option *lugri_option_find(const char *name)
{
    for (size_t i = 0; name && i < NOPTIONS; i++)
        if (strcmp(s_options[i].name, name) == 0)
            return &s_options[i];
    return NULL;
}

int lugri_option_set(lugri_daemon_config *c, const lugri_option *o, const char *text, char *err,
                     size_t errlen)
{
    char *base = (char *)c + o->offset;
    if (!text)
        text = "";
    switch (o->type) {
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
            snprintf(err, errlen, "--%s: '%s' is not one of error, warn, info, debug", o->name,
                     text);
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
        if (o->type == LUGRI_OPT_U32 && v != floor(v)) {
            snprintf(err, errlen, "--%s: '%s' is not a whole number", o->name, text);
            return LUGRE_EINVAL;
        }
        if (v < o->min || v > o->max) {
            snprintf(err, errlen, "--%s: %s is out of range [%.15g, %.15g]", o->name, text, o->min,
                     o->max);
            return LUGRE_EINVAL;
        }
        if (o->type == LUGRI_OPT_U32) {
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
        if (s_options[i].def)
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
    return strcmp(name, "help") == 0          ? LUGRI_CONFIG_HELP
           : strcmp(name, "help-params") == 0 ? LUGRI_CONFIG_HELP_PARAMS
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
        const lugri_option *o = lugri_option_find(name);
        if (!o) {
            snprintf(err, errlen, "--%s: unknown option (see --help)", name);
            return LUGRE_EINVAL;
        }
        if (o->type == LUGRI_OPT_ACTION) {
            if (eq) {
                snprintf(err, errlen, "--%s takes no value", name);
                return LUGRE_EINVAL;
            }
            *action = (lugri_config_action)s_action_of(name);
            continue;
        }
        const char *value = eq ? eq + 1 : NULL;
        if (!value && o->type == LUGRI_OPT_FLAG)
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
        const lugri_option *o = &s_options[i];
        if (o->offset + o->size > sizeof *c)
            continue;
        const char *base = (const char *)c + o->offset;
        double v;
        if (o->type == LUGRI_OPT_U32) {
            uint32_t u;
            memcpy(&u, base, sizeof u);
            v = u;
        } else if (o->type == LUGRI_OPT_F64) {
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
    if (c->log_level < LUGRE_LOG_ERROR || c->log_level > LUGRE_LOG_DEBUG) {
        snprintf(err, errlen, "log-level %d is not a level", (int)c->log_level);
        return LUGRE_EINVAL;
    }
    return LUGRE_OK;
}

/* snprintf into buf at *used, tracking the total length needed like snprintf does. */
static void s_add(char *buf, size_t len, size_t *used, int *total, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));

static void s_add(char *buf, size_t len, size_t *used, int *total, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(buf ? buf + *used : NULL, buf && *used < len ? len - *used : 0, fmt, ap);
    va_end(ap);
    if (n < 0)
        return;
    *total += n;
    *used = (size_t)*total < len ? (size_t)*total : len;
}

static void s_help_section(char *buf, size_t len, size_t *used, int *total, int test_only)
{
    for (size_t i = 0; i < NOPTIONS; i++) {
        const lugri_option *o = &s_options[i];
        if (o->test_only != test_only)
            continue;
        char flag[64];
        snprintf(flag, sizeof flag, "--%s%s%s", o->name, o->metavar ? " " : "",
                 o->metavar ? o->metavar : "");
        /* the doc wrapped at spaces to fit 100 columns */
        const char *d = o->doc;
        const char *col = flag;
        while (*d) {
            size_t n = strlen(d);
            if (n > 64) {
                n = 64;
                while (n > 0 && d[n] != ' ')
                    n--;
                if (n == 0)
                    n = 64;
            }
            s_add(buf, len, used, total, "  %-32s %.*s\n", col, (int)n, d);
            col = "";
            d += n;
            while (*d == ' ')
                d++;
        }
        if (o->def || o->env) {
            char bounds[64] = "", meta[160];
            if (o->type == LUGRI_OPT_U32 || o->type == LUGRI_OPT_F64)
                snprintf(bounds, sizeof bounds, ", range [%.10g, %.10g]", o->min, o->max);
            snprintf(meta, sizeof meta, "(default %s%s)", o->def ? o->def : "-", bounds);
            if (o->env && strlen(meta) + strlen(o->env) + 6 <= 64)
                snprintf(meta + strlen(meta) - 1, sizeof meta - strlen(meta) + 1, ", env %s)",
                         o->env);
            else if (o->env) { /* too long for one line: the variable goes below */
                s_add(buf, len, used, total, "  %-32s %s\n", "", meta);
                snprintf(meta, sizeof meta, "(env %s)", o->env);
            }
            s_add(buf, len, used, total, "  %-32s %s\n", "", meta);
        }
    }
}

int lugri_config_help(char *buf, size_t len, const char *prog)
{
    size_t used = 0;
    int total = 0;
    if (buf && len)
        buf[0] = '\0';
    s_add(buf, len, &used, &total,
          "Usage: %s [OPTION]...\n"
          "The LuGre stick-slip simulation daemon: lugre.v1 requests on a ZeroMQ ROUTER socket,\n"
          "trace batches on a PUB socket (see proto/lugre/v1/lugre.proto).\n"
          "Options (flags override environment variables, which override defaults):\n",
          prog ? prog : "lugred");
    s_help_section(buf, len, &used, &total, 0);
    s_add(buf, len, &used, &total,
          "Test-only options (fault injection; never use them in production):\n");
    s_help_section(buf, len, &used, &total, 1);
    s_add(buf, len, &used, &total,
          "Once both sockets are bound, lugred prints one line on stdout:\n"
          "  rpc=ENDPOINT pub=ENDPOINT\n"
          "with the ports actually bound. SIGINT and SIGTERM stop it cleanly (exit status 0);\n"
          "SIGHUP rereads the CURVE allowlist (--keys-dir).\n");
    return total;
}
