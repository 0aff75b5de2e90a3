/* keys.c: CURVE keys for a client from czmq certificate files or Z85 text, with the
 * environment (LUGRE_SERVER_KEY, LUGRE_KEY) as the fallback every program shares. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "lugre/cert.h"
#include "lugre/client.h"

static int s_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* The daemon's public key: a certificate file (public or, by mistake, secret: only the public
 * key is taken) or the key itself in Z85. */
static int s_server_key(char out[41], const char *server, char *err, size_t errlen)
{
    if (s_exists(server)) {
        lugre_cert c;
        char why[512];
        int rc = lugre_cert_load(&c, server, LUGRE_CERT_ANY, why, sizeof why);
        if (rc != LUGRE_OK) {
            snprintf(err, errlen, "server key %s", why);
            return rc;
        }
        memcpy(out, c.public_key, 41);
        lugre_cert_clear(&c);
        return LUGRE_OK;
    }
    if (lugre_cert_z85_key(server, NULL)) {
        memcpy(out, server, 41);
        return LUGRE_OK;
    }
    snprintf(err, errlen, "server key '%.60s': neither a certificate file nor 40 characters of Z85",
             server);
    return LUGRE_EINVAL;
}

/* The client's pair from NAME_secret (or NAME itself when it is the secret file), checked
 * against the public certificate NAME when there is one. */
static int s_key_pair(lugre_client_keys *k, const char *name, char *err, size_t errlen)
{
    char spath[4096];
    if (snprintf(spath, sizeof spath, "%s_secret", name) >= (int)sizeof spath) {
        snprintf(err, errlen, "key %.60s...: path too long", name);
        return LUGRE_EINVAL;
    }
    const char *secret = spath, *public = name;
    size_t n = strlen(name);
    if (!s_exists(spath) && n > 7 && strcmp(name + n - 7, "_secret") == 0) {
        secret = name; /* given NAME_secret itself */
        public = NULL;
    }
    lugre_cert c;
    char why[512];
    int rc = lugre_cert_load(&c, secret, LUGRE_CERT_SECRET, why, sizeof why);
    if (rc != LUGRE_OK) {
        snprintf(err, errlen, "key %s", why);
        return rc;
    }
    if (public && s_exists(public)) {
        lugre_cert p;
        rc = lugre_cert_load(&p, public, LUGRE_CERT_ANY, why, sizeof why);
        if (rc == LUGRE_OK && strcmp(p.public_key, c.public_key) != 0)
            snprintf(why, sizeof why, "%.200s: its public key is not the one of %.200s", public,
                     secret);
        if (rc != LUGRE_OK || strcmp(p.public_key, c.public_key) != 0) {
            lugre_cert_clear(&c);
            lugre_cert_clear(&p);
            snprintf(err, errlen, "key %s", why);
            return rc != LUGRE_OK ? rc : LUGRE_EINVAL;
        }
        lugre_cert_clear(&p);
    }
    memcpy(k->public_key, c.public_key, 41);
    memcpy(k->secret_key, c.secret_key, 41);
    lugre_cert_clear(&c);
    return LUGRE_OK;
}

int lugre_client_keys_load(lugre_client_keys *k, const char *server, const char *key, char *err,
                           size_t errlen)
{
    if (!k)
        return LUGRE_EINVAL;
    memset(k, 0, sizeof *k);
    if (!server || !*server)
        server = getenv("LUGRE_SERVER_KEY");
    if (!key || !*key)
        key = getenv("LUGRE_KEY");
    int have_server = server && *server, have_key = key && *key;
    if (!have_server && !have_key)
        return LUGRE_OK;
    if (!have_server || !have_key) {
        snprintf(err, errlen,
                 "CURVE needs both the server's public key (--server-key or "
                 "LUGRE_SERVER_KEY) and a key pair of this client (--key NAME or "
                 "LUGRE_KEY)");
        return LUGRE_EINVAL;
    }
    int rc = s_server_key(k->server_key, server, err, errlen);
    if (rc == LUGRE_OK)
        rc = s_key_pair(k, key, err, errlen);
    if (rc != LUGRE_OK) {
        lugre_client_keys_clear(k);
        memset(k, 0, sizeof *k);
        return rc;
    }
    k->loaded = 1;
    return LUGRE_OK;
}

void lugre_client_keys_apply(const lugre_client_keys *k, lugre_client_opts *o)
{
    if (!k || !o || !k->loaded)
        return;
    o->server_key = k->server_key;
    o->public_key = k->public_key;
    o->secret_key = k->secret_key;
}

void lugre_client_keys_clear(lugre_client_keys *k)
{
    if (!k)
        return;
    volatile char *p = k->secret_key; /* not optimised away like a memset before free */
    for (size_t i = 0; i < sizeof k->secret_key; i++)
        p[i] = 0;
}
