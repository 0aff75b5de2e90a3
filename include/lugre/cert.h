/* lugre/cert.h: CURVE key pairs in the czmq certificate file format, the one `lugre keygen`
 * writes, lugred reads (its own secret certificate and the allowlist) and the clients read.
 *
 * A certificate is ZPL text (ZeroMQ RFC 4): comment lines start with '#', a line is `name` or
 * `name = "value"`, and four spaces of indentation make a child of the line above:
 *
 *     metadata
 *         name = "alice"
 *     curve
 *         public-key = "<40 Z85 characters>"
 *         secret-key = "<40 Z85 characters>"      (only in NAME_secret)
 *
 * The `curve` section and its `public-key` are required; `metadata` is optional (czmq always
 * writes it). A secret certificate's public key must be the one its secret key gives. Keys are
 * 32 bytes, 40 characters of Z85 (ZeroMQ RFC 32). Nothing here keeps state or allocates
 * beyond a call; text that held a secret is wiped before it is freed.
 */
#ifndef LUGRE_CERT_H
#define LUGRE_CERT_H

#include <stddef.h>
#include <stdint.h>

#include "lugre/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LUGRE_CERT_KEY_LEN   32    /* bytes of a CURVE key */
#define LUGRE_CERT_Z85_LEN   40    /* characters of a key in Z85 */
#define LUGRE_CERT_MAX_BYTES 65536 /* larger files are refused */

/* A certificate as read or generated. */
typedef struct lugre_cert {
    char public_key[LUGRE_CERT_Z85_LEN + 1]; /* Z85 */
    char secret_key[LUGRE_CERT_Z85_LEN + 1]; /* Z85; "" for a public certificate */
    uint8_t public_bin[LUGRE_CERT_KEY_LEN];  /* public_key decoded */
    char name[64];                           /* metadata `name`, "" when there is none */
} lugre_cert;

/* What a reader requires of a file. */
typedef enum lugre_cert_kind {
    LUGRE_CERT_PUBLIC = 0, /* secret-key must be absent (the allowlist: no secrets there) */
    LUGRE_CERT_SECRET = 1, /* secret-key required and matching public-key */
    LUGRE_CERT_ANY = 2     /* either; a secret-key present must match */
} lugre_cert_kind;

/* Parses certificate text (len bytes, no NUL needed). LUGRE_OK, or LUGRE_EINVAL with err
 * naming the line and the rule ("line 7: secret-key: not 40 Z85 characters"). */
int lugre_cert_parse(lugre_cert *out, const char *text, size_t len, lugre_cert_kind kind, char *err,
                     size_t errlen);
/* Reads and parses a file (regular, at most LUGRE_CERT_MAX_BYTES); LUGRE_EIO when it cannot
 * be read. err starts with the path. */
int lugre_cert_load(lugre_cert *out, const char *path, lugre_cert_kind kind, char *err,
                    size_t errlen);

/* A new key pair (zmq_curve_keypair) with metadata name (may be NULL; quotes, backslashes
 * and control characters are replaced by '_'). */
int lugre_cert_generate(lugre_cert *out, const char *name);
/* Writes the public certificate to path (mode 0644 less the umask) and, when c has a secret,
 * the secret certificate to path + "_secret" (mode 0600). Refuses with LUGRE_ESTATE when
 * either file exists, unless overwrite. The secret file is created, never followed through
 * a symbolic link. */
int lugre_cert_save(const lugre_cert *c, const char *path, int overwrite, char *err, size_t errlen);
/* Wipes the secret key of c. */
void lugre_cert_clear(lugre_cert *c);

/* 1 when z85 is exactly 40 characters of the Z85 alphabet that decode to a key (into bin
 * when not NULL), else 0. */
int lugre_cert_z85_key(const char *z85, uint8_t bin[LUGRE_CERT_KEY_LEN]);

#ifdef __cplusplus
}
#endif
#endif
