/* security.c: see security.h. */
#include <arpa/inet.h>
#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include <zmq.h>

#include "lugre/cert.h"
#include "security.h"

/* A draft option in libzmq 4.3 (Debian builds it); refused when the library lacks it. */
#ifndef ZMQ_ZAP_ENFORCE_DOMAIN
#define ZMQ_ZAP_ENFORCE_DOMAIN 93
#endif

#define MAX_KEYS_PER_ROLE 65536 /* more files in a role directory are skipped, with a warning */
#define ZAP_FRAMES        8     /* ZAP request frames kept; CURVE sends 7 */
#define REFUSALS_LOGGED   10    /* refusal lines per second at most; the rest are counted */

/* ---- the allowlist ---------------------------------------------------------------------- */

typedef struct s_key {
    uint8_t key[LUGRE_CERT_KEY_LEN];
    lugri_role role;
} s_key;

struct lugri_allowlist {
    s_key *v; /* sorted by key */
    size_t n, cap;
    size_t count[3]; /* by role; [LUGRI_ROLE_NONE]: files skipped */
};

static int s_key_cmp(const void *a, const void *b)
{
    return memcmp(((const s_key *)a)->key, ((const s_key *)b)->key, LUGRE_CERT_KEY_LEN);
}

const char *lugri_role_name(lugri_role role)
{
    return role == LUGRI_ROLE_CONTROLLER ? "controller"
           : role == LUGRI_ROLE_MONITOR  ? "monitor"
                                         : "none";
}

static int s_push(lugri_allowlist *a, const uint8_t *key, lugri_role role)
{
    if (a->n == a->cap) {
        size_t nc = a->cap ? a->cap * 2 : 16;
        s_key *nv = realloc(a->v, nc * sizeof *nv);
        if (!nv)
            return LUGRE_ENOMEM;
        a->v = nv;
        a->cap = nc;
    }
    memcpy(a->v[a->n].key, key, LUGRE_CERT_KEY_LEN);
    a->v[a->n++].role = role;
    return LUGRE_OK;
}

static int s_has_suffix(const char *name, const char *suffix)
{
    size_t n = strlen(name), k = strlen(suffix);
    return n > k && strcmp(name + n - k, suffix) == 0;
}

/* Reads one role directory into a. ENOENT is an empty role; other errors fail the load. */
static int s_load_role(lugri_allowlist *a, const char *dir, const char *sub, lugri_role role,
                       const lugri_log *log, char *err, size_t errlen)
{
    char path[4096];
    if (snprintf(path, sizeof path, "%s/%s", dir, sub) >= (int)sizeof path) {
        snprintf(err, errlen, "%s/%s: path too long", dir, sub);
        return LUGRE_EINVAL;
    }
    DIR *d = opendir(path);
    if (!d) {
        if (errno == ENOENT) {
            LOG_DEBUG(log, "allowlist: no %s (no %s keys)", path, lugri_role_name(role));
            return LUGRE_OK;
        }
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        return LUGRE_EIO;
    }
    size_t taken = 0;
    int rc = LUGRE_OK;
    for (struct dirent *e; rc == LUGRE_OK && (errno = 0, e = readdir(d)) != NULL;) {
        if (e->d_name[0] == '.' || !s_has_suffix(e->d_name, ".key"))
            continue;
        char file[4096 + 256], why[512];
        snprintf(file, sizeof file, "%s/%s", path, e->d_name);
        struct stat st;
        lugre_cert c;
        if (stat(file, &st) != 0 || !S_ISREG(st.st_mode)) {
            LOG_WARN(log, "allowlist: skipped %s: not a readable regular file", file);
            a->count[LUGRI_ROLE_NONE]++;
            continue;
        }
        if (lugre_cert_load(&c, file, LUGRE_CERT_PUBLIC, why, sizeof why) != LUGRE_OK) {
            LOG_WARN(log, "allowlist: skipped %s", why);
            a->count[LUGRI_ROLE_NONE]++;
            continue;
        }
        if (taken == MAX_KEYS_PER_ROLE) {
            LOG_WARN(log, "allowlist: skipped %s: more than %d %s keys", file, MAX_KEYS_PER_ROLE,
                     lugri_role_name(role));
            a->count[LUGRI_ROLE_NONE]++;
            continue;
        }
        rc = s_push(a, c.public_bin, role);
        taken++;
        LOG_DEBUG(log, "allowlist: %s key %s (%s)", lugri_role_name(role), c.public_key, file);
    }
    if (rc == LUGRE_OK && errno != 0) {
        snprintf(err, errlen, "%s: %s", path, strerror(errno));
        rc = LUGRE_EIO;
    } else if (rc != LUGRE_OK) {
        snprintf(err, errlen, "%s: out of memory", path);
    }
    closedir(d);
    return rc;
}

int lugri_allowlist_load(lugri_allowlist **out, const char *dir, const lugri_log *log, char *err,
                         size_t errlen)
{
    *out = NULL;
    struct stat st;
    const char *why = !dir || !*dir          ? "no allowlist directory given"
                      : stat(dir, &st) != 0  ? strerror(errno)
                      : !S_ISDIR(st.st_mode) ? "not a directory"
                                             : NULL;
    if (why) {
        snprintf(err, errlen, "%s: %s", dir && *dir ? dir : "(none)", why);
        return LUGRE_EIO;
    }
    lugri_allowlist *a = calloc(1, sizeof *a);
    if (!a)
        return LUGRE_ENOMEM;
    int rc = s_load_role(a, dir, "controllers", LUGRI_ROLE_CONTROLLER, log, err, errlen);
    if (rc == LUGRE_OK)
        rc = s_load_role(a, dir, "monitors", LUGRI_ROLE_MONITOR, log, err, errlen);
    if (rc != LUGRE_OK) {
        lugri_allowlist_destroy(&a);
        return rc;
    }
    /* sort, then merge duplicates: a key listed twice keeps the lesser role */
    if (a->n)
        qsort(a->v, a->n, sizeof *a->v, s_key_cmp);
    size_t k = 0;
    for (size_t i = 0; i < a->n; i++) {
        if (k > 0 && s_key_cmp(&a->v[k - 1], &a->v[i]) == 0) {
            if (a->v[k - 1].role != a->v[i].role) {
                char z85[41];
                zmq_z85_encode(z85, a->v[i].key, LUGRE_CERT_KEY_LEN);
                LOG_WARN(log, "allowlist: key %s is both a controller and a monitor: a monitor",
                         z85);
                a->v[k - 1].role = LUGRI_ROLE_MONITOR;
            }
            continue;
        }
        a->v[k++] = a->v[i];
    }
    a->n = k;
    for (size_t i = 0; i < a->n; i++)
        a->count[a->v[i].role]++;
    *out = a;
    return LUGRE_OK;
}

void lugri_allowlist_destroy(lugri_allowlist **ap)
{
    if (!ap || !*ap)
        return;
    free((*ap)->v);
    free(*ap);
    *ap = NULL;
}

lugri_role lugri_allowlist_role(const lugri_allowlist *a, const uint8_t key[32])
{
    if (!a || !a->n)
        return LUGRI_ROLE_NONE;
    s_key probe;
    memcpy(probe.key, key, LUGRE_CERT_KEY_LEN);
    const s_key *hit = bsearch(&probe, a->v, a->n, sizeof *a->v, s_key_cmp);
    return hit ? hit->role : LUGRI_ROLE_NONE;
}

size_t lugri_allowlist_count(const lugri_allowlist *a, lugri_role role)
{
    return a && (unsigned)role <= LUGRI_ROLE_MONITOR ? a->count[role] : 0;
}

/* ---- ZAP -------------------------------------------------------------------------------- */

int lugri_zap_decide(const lugri_allowlist *a, const char *domain, const char *mechanism,
                     const uint8_t *credential, size_t credential_len, char user_id[41],
                     lugri_role *role, const char **why)
{
    *role = LUGRI_ROLE_NONE;
    user_id[0] = '\0';
    if (!domain ||
        (strcmp(domain, LUGRI_ZAP_DOMAIN) != 0 && strcmp(domain, LUGRI_ZAP_DOMAIN_PUB))) {
        *why = "unknown ZAP domain";
        return 400;
    }
    if (!mechanism || strcmp(mechanism, "CURVE") != 0) {
        *why = "only CURVE is accepted";
        return 400;
    }
    if (!credential || credential_len != LUGRE_CERT_KEY_LEN) {
        *why = "a CURVE credential is a 32-byte key";
        return 400;
    }
    if (!zmq_z85_encode(user_id, credential, LUGRE_CERT_KEY_LEN)) {
        user_id[0] = '\0';
        *why = "internal error encoding the key";
        return 500;
    }
    *role = lugri_allowlist_role(a, credential);
    if (*role == LUGRI_ROLE_NONE) {
        *why = "key not in the allowlist";
        return 400;
    }
    *why = "OK";
    return 200;
}

struct lugri_security {
    const lugri_log *log;
    int curve;                /* 0: lugri_security_new_plain's, a ZAP handler alone */
    lugri_zap_admit_fn admit; /* asked about LUGRI_ZAP_DOMAIN_PUB connections */
    void *admit_ud;
    char keys_dir[256];
    lugre_cert cert;        /* the daemon's key pair; the secret is wiped on destroy */
    lugri_allowlist *allow; /* in force */
    void *zap;              /* REP, bound by lugri_security_bind_zap() */
    uint64_t admitted, refused;
    time_t refusal_second; /* log rate limit: the second counted and its lines */
    unsigned refusal_lines;
    uint64_t refusals_unlogged;
};

/* What an endpoint's host part is: points into the endpoint; sets *len. NULL: no host. */
static const char *s_tcp_host(const char *ep, size_t *len)
{
    if (strncmp(ep, "tcp://", 6) != 0)
        return NULL;
    const char *h = ep + 6;
    const char *semi = strchr(h, ';'); /* "source;destination" is a connect form */
    if (semi)
        return NULL;
    const char *colon = strrchr(h, ':');
    *len = colon ? (size_t)(colon - h) : strlen(h);
    return h;
}

int lugri_endpoint_is_local(const char *ep)
{
    if (!ep)
        return 0;
    if (strncmp(ep, "inproc://", 9) == 0 || strncmp(ep, "ipc://", 6) == 0)
        return 1;
    size_t n = 0;
    const char *h = s_tcp_host(ep, &n);
    if (!h || n == 0 || n >= 64)
        return 0;
    char host[64];
    memcpy(host, h, n);
    host[n] = '\0';
    if (host[0] == '[' && n >= 2 && host[n - 1] == ']') {
        memmove(host, host + 1, n - 2);
        host[n - 2] = '\0';
    }
    if (strcmp(host, "localhost") == 0 || strcmp(host, "lo") == 0)
        return 1;
    struct in_addr v4;
    struct in6_addr v6;
    if (inet_pton(AF_INET, host, &v4) == 1)
        return (ntohl(v4.s_addr) >> 24) == 127;
    if (inet_pton(AF_INET6, host, &v6) == 1)
        return memcmp(&v6, &in6addr_loopback, sizeof v6) == 0;
    return 0;
}

static int s_check_binds(const lugre_server_config *cfg, const lugri_log *log, char *err,
                         size_t errlen)
{
    const char *eps[4] = {cfg->rpc_endpoint, cfg->pub_endpoint, cfg->pub_extra_endpoint,
                          cfg->rpc_extra_endpoint};
    for (int i = 0; i < 4; i++) {
        if (!eps[i][0] || lugri_endpoint_is_local(eps[i]))
            continue;
        if (cfg->insecure) {
            LOG_WARN(log,
                     "--insecure: %s is bound without CURVE: anyone who reaches it may create, "
                     "step and destroy sessions and read every trace",
                     eps[i]);
            continue;
        }
        snprintf(err, errlen,
                 "refusing to bind %s without CURVE: it is reachable from other hosts, and "
                 "without keys anyone who reaches it could create, step and destroy sessions "
                 "and read every trace. Give --secret-key FILE and --keys-dir DIR (see "
                 "docs/security.md), bind a loopback address (tcp://127.0.0.1:PORT), or pass "
                 "--insecure to accept the risk",
                 eps[i]);
        return LUGRE_EPERM;
    }
    return LUGRE_OK;
}

int lugri_security_new(lugri_security **out, const lugre_server_config *cfg, const lugri_log *log,
                       char *err, size_t errlen)
{
    *out = NULL;
    if (!cfg->secret_key_file[0]) {
        if (cfg->keys_dir[0]) {
            snprintf(err, errlen,
                     "--keys-dir %s needs --secret-key (the daemon's own secret "
                     "certificate) to turn CURVE on",
                     cfg->keys_dir);
            return LUGRE_EINVAL;
        }
        return s_check_binds(cfg, log, err, errlen);
    }
    if (!cfg->keys_dir[0]) {
        snprintf(err, errlen,
                 "--secret-key needs --keys-dir DIR, the allowlist of client keys "
                 "(DIR/controllers/ *.key, DIR/monitors/ *.key)");
        return LUGRE_EINVAL;
    }
    if (!zmq_has("curve")) {
        snprintf(err, errlen, "this libzmq has no CURVE support");
        return LUGRE_EUNIMPL;
    }
    lugri_security *s = calloc(1, sizeof *s);
    if (!s)
        return LUGRE_ENOMEM;
    s->log = log;
    s->curve = 1;
    snprintf(s->keys_dir, sizeof s->keys_dir, "%s", cfg->keys_dir);
    char why[600];
    int rc = lugre_cert_load(&s->cert, cfg->secret_key_file, LUGRE_CERT_SECRET, why, sizeof why);
    if (rc != LUGRE_OK) {
        snprintf(err, errlen, "--secret-key %s", why);
        lugri_security_destroy(&s);
        return rc == LUGRE_EIO ? LUGRE_EIO : LUGRE_EINVAL;
    }
    struct stat st;
    if (stat(cfg->secret_key_file, &st) == 0 && (st.st_mode & 077))
        LOG_WARN(log, "%s is readable by others (mode %03o): it holds the daemon's secret key",
                 cfg->secret_key_file, (unsigned)(st.st_mode & 0777));
    rc = lugri_allowlist_load(&s->allow, s->keys_dir, log, why, sizeof why);
    if (rc != LUGRE_OK) {
        snprintf(err, errlen, "--keys-dir %s", why);
        lugri_security_destroy(&s);
        return rc;
    }
    if (!strncmp(cfg->rpc_endpoint, "inproc://", 9) || !strncmp(cfg->pub_endpoint, "inproc://", 9))
        LOG_WARN(log, "inproc:// has no CURVE handshake: requests that come that way are "
                      "refused as UNAUTHENTICATED");
    LOG_INFO(log, "CURVE on, server key %s; allowlist %s: %zu controller and %zu monitor keys",
             s->cert.public_key, s->keys_dir, s->allow->count[LUGRI_ROLE_CONTROLLER],
             s->allow->count[LUGRI_ROLE_MONITOR]);
    if (s->allow->n == 0)
        LOG_WARN(log,
                 "the allowlist %s holds no key: no client can connect until keys are "
                 "added and lugred gets SIGHUP",
                 s->keys_dir);
    *out = s;
    return LUGRE_OK;
}

int lugri_security_new_plain(lugri_security **out, const lugri_log *log)
{
    *out = calloc(1, sizeof **out);
    if (!*out)
        return LUGRE_ENOMEM;
    (*out)->log = log;
    return LUGRE_OK;
}

int lugri_security_curve(const lugri_security *s)
{
    return s && s->curve;
}

void lugri_security_set_admit(lugri_security *s, lugri_zap_admit_fn fn, void *ud)
{
    s->admit = fn;
    s->admit_ud = ud;
}

void lugri_security_destroy(lugri_security **sp)
{
    if (!sp || !*sp)
        return;
    lugri_security *s = *sp;
    if (s->zap)
        zmq_close(s->zap);
    lugre_cert_clear(&s->cert);
    lugri_allowlist_destroy(&s->allow);
    free(s);
    *sp = NULL;
}

int lugri_security_bind_zap(lugri_security *s, void *ctx, char *err, size_t errlen)
{
    s->zap = zmq_socket(ctx, ZMQ_REP);
    int linger = 0;
    if (!s->zap || zmq_setsockopt(s->zap, ZMQ_LINGER, &linger, sizeof linger) != 0) {
        snprintf(err, errlen, "ZAP socket: %s", zmq_strerror(zmq_errno()));
        return LUGRE_EIO;
    }
    if (zmq_bind(s->zap, LUGRI_ZAP_ENDPOINT) != 0) {
        int e = zmq_errno();
        snprintf(err, errlen, "bind %s: %s%s", LUGRI_ZAP_ENDPOINT, zmq_strerror(e),
                 e == EADDRINUSE ? " (another ZAP handler is bound in this ZeroMQ context: one "
                                   "CURVE server per context)"
                                 : "");
        return LUGRE_EIO;
    }
    return LUGRE_OK;
}

static int s_apply(const lugri_security *s, void *sock, const char *domain, char *err,
                   size_t errlen)
{
    int one = 1;
    if (zmq_setsockopt(sock, ZMQ_CURVE_SERVER, &one, sizeof one) != 0 ||
        zmq_setsockopt(sock, ZMQ_CURVE_SECRETKEY, s->cert.secret_key, LUGRE_CERT_Z85_LEN) != 0 ||
        zmq_setsockopt(sock, ZMQ_ZAP_DOMAIN, domain, strlen(domain)) != 0) {
        snprintf(err, errlen, "CURVE socket options: %s", zmq_strerror(zmq_errno()));
        return LUGRE_EIO;
    }
    if (zmq_setsockopt(sock, ZMQ_ZAP_ENFORCE_DOMAIN, &one, sizeof one) != 0) {
        snprintf(err, errlen,
                 "ZMQ_ZAP_ENFORCE_DOMAIN: %s (this libzmq lacks the option; "
                 "lugred will not run CURVE without it)",
                 zmq_strerror(zmq_errno()));
        return LUGRE_EUNIMPL;
    }
    return LUGRE_OK;
}

int lugri_security_apply(const lugri_security *s, void *sock, char *err, size_t errlen)
{
    return s_apply(s, sock, LUGRI_ZAP_DOMAIN, err, errlen);
}

int lugri_security_apply_pub(const lugri_security *s, void *sock, char *err, size_t errlen)
{
    if (s->curve)
        return s_apply(s, sock, LUGRI_ZAP_DOMAIN_PUB, err, errlen);
    if (zmq_setsockopt(sock, ZMQ_ZAP_DOMAIN, LUGRI_ZAP_DOMAIN_PUB, strlen(LUGRI_ZAP_DOMAIN_PUB)) !=
        0) {
        snprintf(err, errlen, "ZMQ_ZAP_DOMAIN: %s", zmq_strerror(zmq_errno()));
        return LUGRE_EIO;
    }
    return LUGRE_OK;
}

void *lugri_security_zap_socket(const lugri_security *s)
{
    return s ? s->zap : NULL;
}

static void s_log_refusal(lugri_security *s, const char *user_id, const char *address,
                          const char *why)
{
    time_t now = time(NULL);
    if (now != s->refusal_second) {
        if (s->refusals_unlogged)
            LOG_WARN(s->log, "ZAP: %llu more refusals not logged",
                     (unsigned long long)s->refusals_unlogged);
        s->refusal_second = now;
        s->refusal_lines = 0;
        s->refusals_unlogged = 0;
    }
    if (s->refusal_lines++ < REFUSALS_LOGGED)
        LOG_WARN(s->log, "ZAP: refused %s%s from %s: %s", user_id[0] ? "key " : "a handshake",
                 user_id, address[0] ? address : "?", why);
    else
        s->refusals_unlogged++;
}

/* The ZMTP metadata of a 200 reply: one property, Role. */
static size_t s_metadata(uint8_t *buf, size_t cap, lugri_role role)
{
    const char *name = LUGRI_ROLE_PROPERTY, *value = lugri_role_name(role);
    size_t nl = strlen(name), vl = strlen(value);
    if (1 + nl + 4 + vl > cap)
        return 0;
    size_t k = 0;
    buf[k++] = (uint8_t)nl;
    memcpy(buf + k, name, nl);
    k += nl;
    buf[k++] = (uint8_t)(vl >> 24);
    buf[k++] = (uint8_t)(vl >> 16);
    buf[k++] = (uint8_t)(vl >> 8);
    buf[k++] = (uint8_t)vl;
    memcpy(buf + k, value, vl);
    return k + vl;
}

/* A frame as a C string (copied, cut to len - 1). */
static void s_frame_str(zmq_msg_t *m, char *out, size_t len)
{
    size_t n = zmq_msg_size(m);
    if (n >= len)
        n = len - 1;
    memcpy(out, zmq_msg_data(m), n);
    out[n] = '\0';
}

/* Without CURVE the handler is asked about the PUB socket's connections alone. */
static int s_plain_decide(const char *domain, const char *mechanism, lugri_role *role,
                          const char **why)
{
    *role = LUGRI_ROLE_MONITOR;
    if (strcmp(domain, LUGRI_ZAP_DOMAIN_PUB) != 0 || strcmp(mechanism, "NULL") != 0) {
        *why = "only the stream's plaintext subscribers are asked about without CURVE";
        return 400;
    }
    *why = "OK";
    return 200;
}

/* Receives one request and answers it; 0 when none was waiting. */
static int s_zap_one(lugri_security *s)
{
    zmq_msg_t f[ZAP_FRAMES];
    size_t n = 0, total = 0;
    for (int more = 1; more;) {
        zmq_msg_t m;
        zmq_msg_init(&m);
        if (zmq_msg_recv(&m, s->zap, total == 0 ? ZMQ_DONTWAIT : 0) < 0) {
            zmq_msg_close(&m);
            break;
        }
        more = zmq_msg_more(&m);
        total++;
        if (n < ZAP_FRAMES)
            f[n++] = m;
        else
            zmq_msg_close(&m);
    }
    if (total == 0)
        return 0;
    char version[8] = "", domain[64] = "", address[64] = "", mechanism[16] = "", uid[41] = "";
    lugri_role role = LUGRI_ROLE_NONE;
    const char *why = "malformed ZAP request";
    int status = 500;
    if (n >= 6) {
        s_frame_str(&f[0], version, sizeof version);
        s_frame_str(&f[2], domain, sizeof domain);
        s_frame_str(&f[3], address, sizeof address);
        s_frame_str(&f[5], mechanism, sizeof mechanism);
        if (strcmp(version, "1.0") == 0 && s->curve)
            status =
                lugri_zap_decide(s->allow, domain, mechanism, n >= 7 ? zmq_msg_data(&f[6]) : NULL,
                                 n == 7 && total == 7 ? zmq_msg_size(&f[6]) : 0, uid, &role, &why);
        else if (strcmp(version, "1.0") == 0) /* plain: the PUB socket's NULL mechanism only */
            status = s_plain_decide(domain, mechanism, &role, &why);
    }
    char admit_why[256];
    if (status == 200 && s->admit && strcmp(domain, LUGRI_ZAP_DOMAIN_PUB) == 0 &&
        !s->admit(s->admit_ud, admit_why, sizeof admit_why)) {
        status = 400;
        why = admit_why;
    }
    /* the reply: version, request id, status code, status text, user id, metadata */
    char code[4];
    snprintf(code, sizeof code, "%d", status);
    uint8_t meta[64];
    size_t meta_len = status == 200 ? s_metadata(meta, sizeof meta, role) : 0;
    int ok = zmq_send(s->zap, "1.0", 3, ZMQ_SNDMORE) >= 0;
    if (ok && n >= 2)
        ok = zmq_send(s->zap, zmq_msg_data(&f[1]), zmq_msg_size(&f[1]), ZMQ_SNDMORE) >= 0;
    else if (ok)
        ok = zmq_send(s->zap, "", 0, ZMQ_SNDMORE) >= 0;
    ok = ok && zmq_send(s->zap, code, 3, ZMQ_SNDMORE) >= 0 &&
         zmq_send(s->zap, why, strlen(why), ZMQ_SNDMORE) >= 0 &&
         zmq_send(s->zap, status == 200 ? uid : "", status == 200 ? strlen(uid) : 0, ZMQ_SNDMORE) >=
             0 &&
         zmq_send(s->zap, meta, meta_len, 0) >= 0;
    if (!ok)
        LOG_ERROR(s->log, "ZAP: reply not sent: %s", zmq_strerror(zmq_errno()));
    if (status == 200) {
        s->admitted++;
        LOG_DEBUG(s->log, "ZAP: admitted %s key %s from %s", lugri_role_name(role), uid, address);
    } else {
        s->refused++;
        s_log_refusal(s, uid, address, why);
    }
    for (size_t i = 0; i < n; i++)
        zmq_msg_close(&f[i]);
    return 1;
}

int lugri_security_handle_zap(lugri_security *s, int max)
{
    int k = 0;
    while (s && s->zap && k < max && s_zap_one(s))
        k++;
    return k;
}

int lugri_security_reload(lugri_security *s)
{
    if (!s || !s->curve)
        return LUGRE_OK;
    char err[600];
    lugri_allowlist *a = NULL;
    int rc = lugri_allowlist_load(&a, s->keys_dir, s->log, err, sizeof err);
    if (rc != LUGRE_OK) {
        LOG_ERROR(s->log, "SIGHUP: allowlist not reloaded, the previous one stays in force: %s",
                  err);
        return rc;
    }
    LOG_INFO(s->log,
             "allowlist reloaded from %s: %zu controller and %zu monitor keys (were %zu and %zu), "
             "%zu files skipped",
             s->keys_dir, a->count[LUGRI_ROLE_CONTROLLER], a->count[LUGRI_ROLE_MONITOR],
             s->allow->count[LUGRI_ROLE_CONTROLLER], s->allow->count[LUGRI_ROLE_MONITOR],
             a->count[LUGRI_ROLE_NONE]);
    lugri_allowlist_destroy(&s->allow);
    s->allow = a;
    return LUGRE_OK;
}

/* ---- callers ---------------------------------------------------------------------------- */

void lugri_security_caller(const lugri_security *s, const char *user_id, const uint8_t *rid,
                           size_t rid_len, lugri_caller *who, char *buf, size_t buflen)
{
    static const char hex[] = "0123456789abcdef";
    buf[0] = '\0';
    who->quota_key = buf;
    who->key = buf;
    who->curve = s && s->curve;
    if (who->curve) {
        uint8_t key[LUGRE_CERT_KEY_LEN];
        if (user_id && lugre_cert_z85_key(user_id, key) && buflen > LUGRE_CERT_Z85_LEN) {
            memcpy(buf, user_id, LUGRE_CERT_Z85_LEN + 1);
            who->role = lugri_allowlist_role(s->allow, key);
        } else {
            who->role = LUGRI_ROLE_NONE; /* no handshake (inproc) or not a key */
        }
        return;
    }
    /* no CURVE: a controller known by its routing id (per connection unless it sets one) */
    who->role = LUGRI_ROLE_CONTROLLER;
    who->key = "";
    size_t k = (size_t)snprintf(buf, buflen, "peer:");
    for (size_t i = 0; i < rid_len && k + 2 < buflen; i++) {
        buf[k++] = hex[rid[i] >> 4];
        buf[k++] = hex[rid[i] & 15];
    }
    buf[k < buflen ? k : buflen - 1] = '\0';
}
