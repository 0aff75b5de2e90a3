/* security.h: CURVE on the daemon's sockets, its ZAP handler, the allowlist of client keys
 * and who a request comes from (docs/security.md).
 *
 * lugri_security  the daemon's secret key, the allowlist in force and the ZAP handler: a REP
 *                 socket at inproc://zeromq.zap.01 of the server's context that the poll loop
 *                 serves. libzmq asks it about every CURVE handshake on the ROUTER and the
 *                 PUB socket (ZMQ_ZAP_DOMAIN "lugre", ZMQ_ZAP_ENFORCE_DOMAIN on, so without
 *                 an answer nobody gets in). It answers 200 with the key's Z85 as user id and
 *                 a "Role" property for keys in the allowlist, 400 for any other. libzmq then
 *                 puts the user id on every message of that connection ("User-Id"), and
 *                 lugri_security_caller() turns it into a lugri_caller, looking the key up
 *                 again in the allowlist in force (a reload revokes at the next request).
 * lugri_allowlist the keys of DIR/controllers/ *.key and DIR/monitors/ *.key (public czmq
 *                 certificates), sorted for binary search; immutable once loaded, replaced
 *                 whole on reload.
 *
 * Without a secret key there is no lugri_security (NULL): requests are a controller's, known
 * by their ROUTER routing id, and only loopback endpoints may be bound unless `insecure`. */
#ifndef LUGRI_SERVER_SECURITY_H
#define LUGRI_SERVER_SECURITY_H

#include <stddef.h>
#include <stdint.h>

#include "dispatch.h"
#include "log.h"
#include "lugre/server.h"

#define LUGRI_ZAP_ENDPOINT   "inproc://zeromq.zap.01"
#define LUGRI_ZAP_DOMAIN     "lugre"
#define LUGRI_ZAP_DOMAIN_PUB "lugre.pub" /* the PUB socket's: its admissions are budgeted */
#define LUGRI_ROLE_PROPERTY  "Role"      /* the ZAP metadata property: "controller" or "monitor" */

/* ---- the allowlist ---------------------------------------------------------------------- */

typedef struct lugri_allowlist lugri_allowlist;

/* Reads dir/controllers/ *.key and dir/monitors/ *.key. A file that does not parse as a
 * public certificate is logged and skipped; a missing role directory is empty. LUGRE_EIO
 * (and nothing loaded) when dir or a role directory exists but cannot be read. A key in both
 * directories is a monitor (the lesser role), with a warning. */
int lugri_allowlist_load(lugri_allowlist **out, const char *dir, const lugri_log *log, char *err,
                         size_t errlen);
void lugri_allowlist_destroy(lugri_allowlist **ap);
/* The role of a 32-byte key, LUGRI_ROLE_NONE when it is not listed. */
lugri_role lugri_allowlist_role(const lugri_allowlist *a, const uint8_t key[32]);
/* Keys of a role (LUGRI_ROLE_NONE: files skipped at load). */
size_t lugri_allowlist_count(const lugri_allowlist *a, lugri_role role);

/* ---- ZAP -------------------------------------------------------------------------------- */

/* The decision on one ZAP request (RFC 27), without sockets; either domain (the ROUTER's,
 * the PUB socket's) takes the same keys. Returns the status code (200,
 * 400 or 500); sets *role and user_id (the key's Z85, 41 bytes) on 200, and *why always. */
int lugri_zap_decide(const lugri_allowlist *a, const char *domain, const char *mechanism,
                     const uint8_t *credential, size_t credential_len, char user_id[41],
                     lugri_role *role, const char **why);

/* "controller", "monitor" or "none". */
const char *lugri_role_name(lugri_role role);

/* ---- the daemon's security -------------------------------------------------------------- */

typedef struct lugri_security lugri_security;

/* Reads the secret certificate and the allowlist that cfg names. *out stays NULL (LUGRE_OK)
 * when CURVE is off; then every endpoint must be loopback, inproc or ipc unless
 * cfg->insecure, or LUGRE_EPERM with err saying why. A missing or bad key file, an allowlist
 * that cannot be read, or one of the two options without the other is LUGRE_EINVAL/EIO. */
int lugri_security_new(lugri_security **out, const lugre_server_config *cfg, const lugri_log *log,
                       char *err, size_t errlen);
/* Without CURVE: a ZAP handler alone, so that the PUB socket's plaintext (NULL mechanism)
 * connections are asked about too (lugri_security_apply_pub, the admit hook); it admits
 * them on LUGRI_ZAP_DOMAIN_PUB and refuses everything else. */
int lugri_security_new_plain(lugri_security **out, const lugri_log *log);
/* 1 when s is CURVE's (s not NULL and made by lugri_security_new). */
int lugri_security_curve(const lugri_security *s);
/* Asked before the handler admits a connection of LUGRI_ZAP_DOMAIN_PUB: returns 1 to admit,
 * 0 to refuse with why (the status text, logged as a refusal). NULL: admit. */
typedef int (*lugri_zap_admit_fn)(void *ud, char *why, size_t len);
void lugri_security_set_admit(lugri_security *s, lugri_zap_admit_fn fn, void *ud);
/* Closes the ZAP socket and wipes the secret key; NULL allowed. */
void lugri_security_destroy(lugri_security **sp);

/* Binds the ZAP handler in ctx; before any CURVE socket accepts connections. One per
 * context: LUGRE_EIO when another handler is bound there. */
int lugri_security_bind_zap(lugri_security *s, void *ctx, char *err, size_t errlen);
/* Makes sock a CURVE server with the daemon's key in the ZAP domain; before bind. */
int lugri_security_apply(const lugri_security *s, void *sock, char *err, size_t errlen);
/* The same for the PUB socket, in LUGRI_ZAP_DOMAIN_PUB; without CURVE the domain alone (so
 * that libzmq asks the handler about NULL-mechanism connections). */
int lugri_security_apply_pub(const lugri_security *s, void *sock, char *err, size_t errlen);
/* The ZAP socket, for the poll loop's zmq_poll. */
void *lugri_security_zap_socket(const lugri_security *s);
/* Answers up to max waiting ZAP requests; returns how many it answered. */
int lugri_security_handle_zap(lugri_security *s, int max);
/* Rereads the allowlist. On failure the one in force stays, whole, and the error is logged. */
int lugri_security_reload(lugri_security *s);

/* Who sent a request: with CURVE (s not NULL) the key in user_id (the frame's "User-Id",
 * NULL or "" over inproc, which has no handshake) and its role in the allowlist in force,
 * LUGRI_ROLE_NONE when it is not listed (any more); without CURVE a controller whose quota
 * key is its routing id rid. The strings point into buf (at least 96 bytes). */
void lugri_security_caller(const lugri_security *s, const char *user_id, const uint8_t *rid,
                           size_t rid_len, lugri_caller *who, char *buf, size_t buflen);

/* 1 when endpoint only reaches this host: inproc://, ipc://, or tcp:// on 127.0.0.0/8,
 * [::1], "localhost" or the "lo" interface; 0 for anything else (wildcards, other
 * addresses, other transports). */
int lugri_endpoint_is_local(const char *endpoint);

#endif
