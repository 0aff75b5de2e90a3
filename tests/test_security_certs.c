/* test_security_certs.c: the security pieces without sockets: the czmq certificate parser
 * and writer (cert/cert.c: good files, missing sections, bad Z85, truncation at every offset,
 * modes), the allowlist directory (server/security/security.c), the ZAP decision, which endpoints
 * count as loopback, and the access rules of dispatch (roles, owners, shared sessions,
 * per-key quotas) driven through lugri_dispatch_as(). */
#define _XOPEN_SOURCE 700 /* POSIX 2008 with X/Open */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <zmq.h>

#include "config.h"
#include "dispatch.h"
#include "lugre/cert.h"
#include "security.h"
#include "support/fs.h"
#include "support/requests.h"

#define ERRLEN 512

/* A key pair made once by libzmq for the texts below. */
typedef struct pair {
    char pub[41], sec[41];
} pair;

static pair s_pair(void)
{
    pair p;
    assert_int_equal(zmq_curve_keypair(p.pub, p.sec), 0);
    return p;
}

static int s_parse(const char *text, lugre_cert_kind kind, lugre_cert *c, char *err)
{
    return lugre_cert_parse(c, text, strlen(text), kind, err, ERRLEN);
}

static char *s_public_text(const pair *p, const char *name)
{
    char *t = malloc(1024);
    snprintf(t, 1024,
             "#   ****  Generated on 2024-01-01 00:00:00 by CZMQ  ****\n"
             "#   ZeroMQ CURVE Public Certificate\n"
             "\n"
             "metadata\n"
             "    name = \"%s\"\n"
             "    email = \"x@example.org\"   # a comment after a value\n"
             "curve\n"
             "    public-key = \"%s\"\n",
             name, p->pub);
    return t;
}

static char *s_secret_text(const pair *p)
{
    char *t = malloc(1024);
    snprintf(t, 1024,
             "#   ZeroMQ CURVE **Secret** Certificate\n"
             "metadata\n"
             "curve\n"
             "    public-key = \"%s\"\n"
             "    secret-key = \"%s\"\n",
             p->pub, p->sec);
    return t;
}

/* ---- the parser ------------------------------------------------------------------------- */

static void test_good_files(void **state)
{
    (void)state;
    pair p = s_pair();
    lugre_cert c;
    char err[ERRLEN];
    char *pub = s_public_text(&p, "alice");
    assert_int_equal(s_parse(pub, LUGRE_CERT_PUBLIC, &c, err), LUGRE_OK);
    assert_string_equal(c.public_key, p.pub);
    assert_string_equal(c.secret_key, "");
    assert_string_equal(c.name, "alice");
    uint8_t bin[32];
    assert_non_null(zmq_z85_decode(bin, p.pub));
    assert_memory_equal(c.public_bin, bin, 32);
    assert_int_equal(s_parse(pub, LUGRE_CERT_ANY, &c, err), LUGRE_OK);
    /* a public certificate is not a secret one */
    assert_int_equal(s_parse(pub, LUGRE_CERT_SECRET, &c, err), LUGRE_EINVAL);
    assert_non_null(strstr(err, "no secret-key"));
    char *sec = s_secret_text(&p);
    assert_int_equal(s_parse(sec, LUGRE_CERT_SECRET, &c, err), LUGRE_OK);
    assert_string_equal(c.public_key, p.pub);
    assert_string_equal(c.secret_key, p.sec);
    assert_string_equal(c.name, "");
    lugre_cert_clear(&c);
    assert_string_equal(c.secret_key, "");
    /* a secret certificate is never taken where a public one belongs (the allowlist) */
    assert_int_equal(s_parse(sec, LUGRE_CERT_PUBLIC, &c, err), LUGRE_EINVAL);
    assert_non_null(strstr(err, "secret-key"));
    assert_int_equal(s_parse(sec, LUGRE_CERT_ANY, &c, err), LUGRE_OK);
    free(pub);
    free(sec);
    /* ZPL variants: CRLF, single quotes, unquoted values, no metadata, no final newline,
     * other sections and deeper children skipped */
    char t[1024];
    snprintf(t, sizeof t,
             "other\r\n    deep\r\n        deeper = 1\r\ncurve\r\n    public-key = '%s'\r\n"
             "    secret-key = %s",
             p.pub, p.sec);
    assert_int_equal(s_parse(t, LUGRE_CERT_SECRET, &c, err), LUGRE_OK);
    assert_string_equal(c.secret_key, p.sec);
}

static void test_missing_sections(void **state)
{
    (void)state;
    pair p = s_pair();
    lugre_cert c;
    char err[ERRLEN], t[1024];
    assert_int_equal(s_parse("", LUGRE_CERT_ANY, &c, err), LUGRE_EINVAL);
    assert_int_equal(s_parse("# only a comment\n\n", LUGRE_CERT_ANY, &c, err), LUGRE_EINVAL);
    assert_non_null(strstr(err, "no curve section"));
    assert_int_equal(s_parse("metadata\n    name = \"x\"\n", LUGRE_CERT_ANY, &c, err),
                     LUGRE_EINVAL);
    assert_non_null(strstr(err, "no curve section"));
    assert_int_equal(s_parse("metadata\ncurve\n", LUGRE_CERT_ANY, &c, err), LUGRE_EINVAL);
    assert_non_null(strstr(err, "no public-key"));
    /* the key in the wrong section, or at the top level, does not count */
    snprintf(t, sizeof t, "metadata\n    public-key = \"%s\"\ncurve\n", p.pub);
    assert_int_equal(s_parse(t, LUGRE_CERT_ANY, &c, err), LUGRE_EINVAL);
    snprintf(t, sizeof t, "public-key = \"%s\"\ncurve\n", p.pub);
    assert_int_equal(s_parse(t, LUGRE_CERT_ANY, &c, err), LUGRE_EINVAL);
    /* a secret that is not the public key's */
    pair q = s_pair();
    snprintf(t, sizeof t, "curve\n    public-key = \"%s\"\n    secret-key = \"%s\"\n", p.pub,
             q.sec);
    assert_int_equal(s_parse(t, LUGRE_CERT_SECRET, &c, err), LUGRE_EINVAL);
    assert_non_null(strstr(err, "does not belong"));
    assert_string_equal(c.secret_key, ""); /* nothing half-filled */
    /* a key given twice */
    snprintf(t, sizeof t, "curve\n    public-key = \"%s\"\n    public-key = \"%s\"\n", p.pub,
             q.pub);
    assert_int_equal(s_parse(t, LUGRE_CERT_ANY, &c, err), LUGRE_EINVAL);
    assert_non_null(strstr(err, "twice"));
    snprintf(t, sizeof t, "curve\n    public-key\n");
    assert_int_equal(s_parse(t, LUGRE_CERT_ANY, &c, err), LUGRE_EINVAL);
    assert_non_null(strstr(err, "no value"));
}

static void test_bad_syntax(void **state)
{
    (void)state;
    pair p = s_pair();
    lugre_cert c;
    char err[ERRLEN], t[1024];
    static const char *const bad[] = {
        "curve\n\tpublic-key = \"%s\"\n",       /* tab */
        "curve\n  public-key = \"%s\"\n",       /* 2 spaces */
        "curve\n        public-key = \"%s\"\n", /* two levels at once */
        "curve\n    public-key = \"%s\" junk\n",
        "curve\n    public-key = \"%s\n", /* the quote does not end */
        "curve\n    public key = \"%s\"\n",
        "curve\n    =\"%s\"\n",
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        snprintf(t, sizeof t, bad[i], p.pub);
        assert_int_equal(s_parse(t, LUGRE_CERT_ANY, &c, err), LUGRE_EINVAL);
        assert_non_null(strstr(err, "line 2"));
    }
    /* a NUL byte, an oversized text */
    snprintf(t, sizeof t, "curve\n    public-key = \"%s\"\n", p.pub);
    size_t n = strlen(t);
    t[3] = '\0';
    assert_int_equal(lugre_cert_parse(&c, t, n, LUGRE_CERT_ANY, err, ERRLEN), LUGRE_EINVAL);
    char *big = calloc(1, LUGRE_CERT_MAX_BYTES + 2);
    memset(big, '#', LUGRE_CERT_MAX_BYTES + 1);
    assert_int_equal(
        lugre_cert_parse(&c, big, LUGRE_CERT_MAX_BYTES + 1, LUGRE_CERT_ANY, err, ERRLEN),
        LUGRE_EINVAL);
    free(big);
}

static void test_bad_z85(void **state)
{
    (void)state;
    pair p = s_pair();
    lugre_cert c;
    char err[ERRLEN], t[1024], key[64];
    assert_true(lugre_cert_z85_key(p.pub, NULL));
    /* too short, too long, outside the alphabet, a group that overflows 32 bits */
    const char *cases[5];
    char shorter[41], longer[42], comma[41], tilde[41];
    memcpy(shorter, p.pub, 39);
    shorter[39] = '\0';
    snprintf(longer, sizeof longer, "%s0", p.pub);
    memcpy(comma, p.pub, 41);
    comma[7] = ',';
    memcpy(tilde, p.pub, 41);
    tilde[20] = '~';
    cases[0] = shorter, cases[1] = longer, cases[2] = comma, cases[3] = tilde;
    cases[4] = "########################################";
    for (int i = 0; i < 5; i++) {
        assert_false(lugre_cert_z85_key(cases[i], NULL));
        snprintf(key, sizeof key, "%s", cases[i]);
        snprintf(t, sizeof t, "curve\n    public-key = \"%s\"\n", key);
        assert_int_equal(s_parse(t, LUGRE_CERT_ANY, &c, err), LUGRE_EINVAL);
        assert_non_null(strstr(err, "not a key"));
    }
    assert_false(lugre_cert_z85_key(NULL, NULL));
    assert_false(lugre_cert_z85_key("", NULL));
}

/* Every proper prefix of a secret certificate up to the end of its secret key fails, and
 * never leaves a key behind; so does the file with any byte of a key flipped. */
static void test_truncated(void **state)
{
    (void)state;
    pair p = s_pair();
    char *text = s_secret_text(&p);
    size_t n = strlen(text);
    const char *sk = strstr(text, "secret-key");
    size_t end = (size_t)(strchr(strchr(sk, '"') + 1, '"') - text) + 1; /* after its quote */
    lugre_cert c;
    char err[ERRLEN];
    for (size_t k = 0; k < n; k++) {
        int rc = lugre_cert_parse(&c, text, k, LUGRE_CERT_SECRET, err, ERRLEN);
        if (k < end) {
            assert_int_equal(rc, LUGRE_EINVAL);
            assert_string_equal(c.public_key, "");
            assert_string_equal(c.secret_key, "");
        } else {
            assert_int_equal(rc, LUGRE_OK); /* only the final newline is missing */
        }
    }
    const char *pk = strstr(text, "public-key");
    size_t key0 = (size_t)(strchr(pk, '"') - text) + 1;
    for (size_t k = key0; k < key0 + 40; k++) {
        char saved = text[k];
        text[k] = saved == '0' ? '1' : '0';
        assert_int_equal(lugre_cert_parse(&c, text, n, LUGRE_CERT_SECRET, err, ERRLEN),
                         LUGRE_EINVAL);
        text[k] = saved;
    }
    free(text);
}

/* ---- files ------------------------------------------------------------------------------ */

static char s_tmp[256];

static int setup_tmp(void **state)
{
    (void)state;
    return fs_temp_dir(s_tmp, sizeof s_tmp, "lugre-certs") ? 0 : -1;
}

static int teardown_tmp(void **state)
{
    (void)state;
    return fs_rm_rf(s_tmp);
}

static void s_path(char *out, size_t len, const char *rel)
{
    snprintf(out, len, "%s/%s", s_tmp, rel);
}

static void s_write(const char *rel, const char *text)
{
    char path[512];
    s_path(path, sizeof path, rel);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static void test_generate_save_load(void **state)
{
    (void)state;
    char path[512], spath[600], err[ERRLEN];
    s_path(path, sizeof path, "alice");
    snprintf(spath, sizeof spath, "%s_secret", path);
    lugre_cert c, pub, sec;
    assert_int_equal(lugre_cert_generate(&c, "al\"ice\n"), LUGRE_OK);
    assert_string_equal(c.name, "al_ice_");
    assert_int_equal(lugre_cert_save(&c, path, 0, err, sizeof err), LUGRE_OK);
    struct stat st;
    assert_int_equal(stat(spath, &st), 0);
    assert_int_equal(st.st_mode & 0777, 0600);
    assert_int_equal(stat(path, &st), 0);
    mode_t mask = umask(0);
    umask(mask);
    assert_int_equal(st.st_mode & 0777, 0644 & ~mask); /* 0644 less the umask */
    assert_int_equal(lugre_cert_load(&pub, path, LUGRE_CERT_PUBLIC, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugre_cert_load(&sec, spath, LUGRE_CERT_SECRET, err, sizeof err), LUGRE_OK);
    assert_string_equal(pub.public_key, c.public_key);
    assert_string_equal(sec.secret_key, c.secret_key);
    assert_string_equal(pub.name, "al_ice_");
    /* never overwritten without asking, and never half written */
    lugre_cert d;
    assert_int_equal(lugre_cert_generate(&d, "d"), LUGRE_OK);
    assert_int_equal(lugre_cert_save(&d, path, 0, err, sizeof err), LUGRE_ESTATE);
    assert_non_null(strstr(err, "exists"));
    assert_int_equal(lugre_cert_load(&sec, spath, LUGRE_CERT_SECRET, err, sizeof err), LUGRE_OK);
    assert_string_equal(sec.secret_key, c.secret_key);
    assert_int_equal(lugre_cert_save(&d, path, 1, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugre_cert_load(&sec, spath, LUGRE_CERT_SECRET, err, sizeof err), LUGRE_OK);
    assert_string_equal(sec.secret_key, d.secret_key);
    assert_int_equal(stat(spath, &st), 0);
    assert_int_equal(st.st_mode & 0777, 0600);
    /* a symbolic link where the secret goes is not followed */
    char lpath[512], lspath[600], target[512];
    s_path(lpath, sizeof lpath, "linked");
    snprintf(lspath, sizeof lspath, "%s_secret", lpath);
    s_path(target, sizeof target, "target");
    assert_int_equal(symlink(target, lspath), 0);
    assert_int_equal(lugre_cert_save(&d, lpath, 0, err, sizeof err), LUGRE_ESTATE);
    assert_int_not_equal(access(target, F_OK), 0);
    /* unreadable paths */
    assert_int_equal(lugre_cert_load(&sec, s_tmp, LUGRE_CERT_ANY, err, sizeof err), LUGRE_EIO);
    assert_non_null(strstr(err, "not a regular file"));
    s_path(path, sizeof path, "nope");
    assert_int_equal(lugre_cert_load(&sec, path, LUGRE_CERT_ANY, err, sizeof err), LUGRE_EIO);
    assert_non_null(strstr(err, path));
    lugre_cert_clear(&c);
    lugre_cert_clear(&d);
    lugre_cert_clear(&sec);
}

/* ---- the allowlist and the ZAP decision ------------------------------------------------- */

static void test_allowlist(void **state)
{
    (void)state;
    lugri_log log = {.level = LUGRE_LOG_ERROR};
    char dir[512], err[ERRLEN], sub[600];
    s_path(dir, sizeof dir, "keys");
    lugri_allowlist *a = NULL;
    assert_int_equal(lugri_allowlist_load(&a, dir, &log, err, sizeof err), LUGRE_EIO);
    assert_null(a);
    assert_int_equal(mkdir(dir, 0755), 0);
    /* an empty directory: no keys, no error */
    assert_int_equal(lugri_allowlist_load(&a, dir, &log, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugri_allowlist_count(a, LUGRI_ROLE_CONTROLLER), 0);
    lugri_allowlist_destroy(&a);
    snprintf(sub, sizeof sub, "%s/controllers", dir);
    assert_int_equal(mkdir(sub, 0755), 0);
    snprintf(sub, sizeof sub, "%s/monitors", dir);
    assert_int_equal(mkdir(sub, 0755), 0);
    pair c1 = s_pair(), c2 = s_pair(), m1 = s_pair(), both = s_pair(), other = s_pair();
    char *t;
    s_write("keys/controllers/c1.key", t = s_public_text(&c1, "c1")), free(t);
    s_write("keys/controllers/c2.key", t = s_public_text(&c2, "c2")), free(t);
    s_write("keys/controllers/both.key", t = s_public_text(&both, "both")), free(t);
    s_write("keys/monitors/both.key", t = s_public_text(&both, "both")), free(t);
    s_write("keys/monitors/m1.key", t = s_public_text(&m1, "m1")), free(t);
    /* skipped: not .key, hidden, garbage, truncated, a secret certificate */
    s_write("keys/controllers/other.pub", t = s_public_text(&other, "x")), free(t);
    s_write("keys/controllers/.hidden.key", t = s_public_text(&other, "x")), free(t);
    s_write("keys/controllers/garbage.key", "\x01\x02 not zpl\n");
    s_write("keys/controllers/cut.key", "curve\n    public-key = \"abc");
    s_write("keys/monitors/secret.key", t = s_secret_text(&other)), free(t);
    assert_int_equal(lugri_allowlist_load(&a, dir, &log, err, sizeof err), LUGRE_OK);
    assert_int_equal(lugri_allowlist_count(a, LUGRI_ROLE_CONTROLLER), 2);
    assert_int_equal(lugri_allowlist_count(a, LUGRI_ROLE_MONITOR), 2);
    assert_int_equal(lugri_allowlist_count(a, LUGRI_ROLE_NONE), 3);
    uint8_t k[32];
    zmq_z85_decode(k, c1.pub);
    assert_int_equal(lugri_allowlist_role(a, k), LUGRI_ROLE_CONTROLLER);
    zmq_z85_decode(k, c2.pub);
    assert_int_equal(lugri_allowlist_role(a, k), LUGRI_ROLE_CONTROLLER);
    zmq_z85_decode(k, m1.pub);
    assert_int_equal(lugri_allowlist_role(a, k), LUGRI_ROLE_MONITOR);
    zmq_z85_decode(k, both.pub); /* in both directories: the lesser role */
    assert_int_equal(lugri_allowlist_role(a, k), LUGRI_ROLE_MONITOR);
    zmq_z85_decode(k, other.pub);
    assert_int_equal(lugri_allowlist_role(a, k), LUGRI_ROLE_NONE);

    /* the ZAP decision */
    char uid[41];
    lugri_role role;
    const char *why;
    zmq_z85_decode(k, c1.pub);
    assert_int_equal(lugri_zap_decide(a, "lugre", "CURVE", k, 32, uid, &role, &why), 200);
    assert_string_equal(uid, c1.pub);
    assert_int_equal(role, LUGRI_ROLE_CONTROLLER);
    zmq_z85_decode(k, m1.pub);
    assert_int_equal(lugri_zap_decide(a, "lugre", "CURVE", k, 32, uid, &role, &why), 200);
    assert_int_equal(role, LUGRI_ROLE_MONITOR);
    assert_int_equal(lugri_zap_decide(a, "other", "CURVE", k, 32, uid, &role, &why), 400);
    assert_int_equal(lugri_zap_decide(a, "lugre", "NULL", NULL, 0, uid, &role, &why), 400);
    assert_int_equal(lugri_zap_decide(a, "lugre", "PLAIN", k, 32, uid, &role, &why), 400);
    assert_int_equal(lugri_zap_decide(a, "lugre", "CURVE", k, 31, uid, &role, &why), 400);
    assert_string_equal(uid, "");
    zmq_z85_decode(k, other.pub);
    assert_int_equal(lugri_zap_decide(a, "lugre", "CURVE", k, 32, uid, &role, &why), 400);
    assert_int_equal(role, LUGRI_ROLE_NONE);
    assert_string_equal(why, "key not in the allowlist");
    assert_int_equal(lugri_zap_decide(NULL, "lugre", "CURVE", k, 32, uid, &role, &why), 400);
    lugri_allowlist_destroy(&a);
    assert_null(a);
    /* a role directory that cannot be read fails the whole load (root reads anything) */
    if (geteuid() != 0) {
        snprintf(sub, sizeof sub, "%s/monitors", dir);
        chmod(sub, 0);
        assert_int_equal(lugri_allowlist_load(&a, dir, &log, err, sizeof err), LUGRE_EIO);
        assert_null(a);
        chmod(sub, 0755);
    }
}

static void test_endpoints(void **state)
{
    (void)state;
    static const char *const local[] = {
        "tcp://127.0.0.1:5555", "tcp://127.0.0.1:*", "tcp://127.9.8.7:1", "tcp://[::1]:5555",
        "tcp://localhost:5555", "tcp://lo:*",        "inproc://x",        "ipc:///tmp/lugred.sock",
    };
    static const char *const remote[] = {
        "tcp://0.0.0.0:5555",
        "tcp://*:5555",
        "tcp://[::]:5555",
        "tcp://10.0.0.1:5555",
        "tcp://eth0:5555",
        "tcp://128.0.0.1:1",
        "tcp://example.org:1",
        "pgm://eth0;239.1.1.1:5555",
        "udp://127.0.0.1:1",
        "tcp://127.0.0.1;10.0.0.1:5",
        "tcp://:5555",
        "",
        "tcp://[::ffff:127.0.0.1]:5",
    };
    for (size_t i = 0; i < sizeof local / sizeof local[0]; i++)
        assert_true(lugri_endpoint_is_local(local[i]));
    for (size_t i = 0; i < sizeof remote / sizeof remote[0]; i++) {
        if (lugri_endpoint_is_local(remote[i]))
            print_error("%s counted as local\n", remote[i]);
        assert_false(lugri_endpoint_is_local(remote[i]));
    }
    assert_false(lugri_endpoint_is_local(NULL));

    /* without CURVE the daemon refuses what is not local, unless insecure */
    lugre_server_config c;
    lugre_server_config_default(&c);
    lugri_log log = {.level = LUGRE_LOG_ERROR};
    lugri_security *s = NULL;
    char err[ERRLEN];
    assert_int_equal(lugri_security_new(&s, &c, &log, err, sizeof err), LUGRE_OK);
    assert_null(s);
    snprintf(c.pub_endpoint, sizeof c.pub_endpoint, "tcp://0.0.0.0:5556");
    assert_int_equal(lugri_security_new(&s, &c, &log, err, sizeof err), LUGRE_EPERM);
    assert_non_null(strstr(err, "tcp://0.0.0.0:5556"));
    assert_non_null(strstr(err, "without CURVE"));
    assert_non_null(strstr(err, "--insecure"));
    c.insecure = 1;
    assert_int_equal(lugri_security_new(&s, &c, &log, err, sizeof err), LUGRE_OK);
    assert_null(s);
    /* one of --secret-key and --keys-dir without the other */
    snprintf(c.keys_dir, sizeof c.keys_dir, "%s", s_tmp);
    assert_int_equal(lugri_security_new(&s, &c, &log, err, sizeof err), LUGRE_EINVAL);
    c.keys_dir[0] = '\0';
    snprintf(c.secret_key_file, sizeof c.secret_key_file, "%.200s/x", s_tmp);
    assert_int_equal(lugri_security_new(&s, &c, &log, err, sizeof err), LUGRE_EINVAL);
    assert_null(s);
}

/* The "# security" options: flags, environment, the --allow alias. */
static void test_options(void **state)
{
    (void)state;
    lugri_daemon_config d; /* what lugred's command line sets */
    lugre_server_config c;
    lugri_config_action act;
    char err[ERRLEN];
    char *a1[] = {"lugred", "--insecure", "--secret-key", "s_secret", "--allow", "dir", NULL};
    assert_int_equal(lugri_config_parse(&d, 6, a1, NULL, &act, err, sizeof err), LUGRE_OK);
    assert_int_equal(d.server.insecure, 1);
    assert_string_equal(d.server.secret_key_file, "s_secret");
    assert_string_equal(d.server.keys_dir, "dir");
    char *a2[] = {"lugred", "--insecure=no", "--keys-dir=k", NULL};
    assert_int_equal(lugri_config_parse(&d, 3, a2, NULL, &act, err, sizeof err), LUGRE_OK);
    assert_int_equal(d.server.insecure, 0);
    assert_string_equal(d.server.keys_dir, "k");
    assert_string_equal(d.server.secret_key_file, "");
    char *a3[] = {"lugred", "--insecure=maybe", NULL};
    assert_int_equal(lugri_config_parse(&d, 2, a3, NULL, &act, err, sizeof err), LUGRE_EINVAL);
    assert_non_null(strstr(err, "--insecure"));
    char *env[] = {"LUGRED_INSECURE=yes", "LUGRED_SECRET_KEY=/k/s", "LUGRED_KEYS_DIR=/k", NULL};
    char *a4[] = {"lugred", NULL};
    assert_int_equal(lugri_config_parse(&d, 1, a4, env, &act, err, sizeof err), LUGRE_OK);
    assert_int_equal(d.server.insecure, 1);
    assert_string_equal(d.server.secret_key_file, "/k/s");
    assert_string_equal(d.server.keys_dir, "/k");
    lugre_server_config_default(&c);
    assert_int_equal(c.insecure, 0);
    assert_string_equal(c.secret_key_file, "");
}

/* ---- access rules through dispatch ------------------------------------------------------ */

typedef struct world {
    lugri_service *svc; /* first: req_world_teardown finds it there */
    lugri_log log;
    uint64_t next_id;
} world;

static int setup_world(void **state)
{
    world *w = calloc(1, sizeof *w);
    lugre_server_config c;
    req_config(&c);
    c.max_sessions_per_client = 2;
    if (req_service_new(&w->svc, &c, &w->log) != LUGRE_OK)
        return -1;
    *state = w;
    return 0;
}

static Lugre__V1__Reply *rq(world *w, const lugri_caller *who, Lugre__V1__Request *q)
{
    q->request_id = ++w->next_id;
    Lugre__V1__Reply *r = req_dispatch(w->svc, q, NULL, who, NULL, NULL);
    assert_non_null(r);
    return r;
}

static int code_of(Lugre__V1__Reply *r)
{
    int c = r->error ? (int)r->error->code : 0;
    lugre__v1__reply__free_unpacked(r, NULL);
    return c;
}

static Lugre__V1__Reply *create_as(world *w, const lugri_caller *who, int shared)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    c.shared = shared;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &c;
    return rq(w, who, &q);
}

static uint32_t create_ok(world *w, const lugri_caller *who, int shared)
{
    Lugre__V1__Reply *r = create_as(w, who, shared);
    assert_null(r->error ? r->error->message : NULL);
    uint32_t id = r->create->info->id;
    assert_string_equal(r->create->info->owner, who->curve ? who->key : "");
    lugre__v1__reply__free_unpacked(r, NULL);
    return id;
}

/* One request of each case on session sid. */
static int ask(world *w, const lugri_caller *who, int body, uint32_t sid)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__SessionRef ref = LUGRE__V1__SESSION_REF__INIT;
    Lugre__V1__Step st = LUGRE__V1__STEP__INIT;
    Lugre__V1__Configure cf = LUGRE__V1__CONFIGURE__INIT;
    Lugre__V1__SetInputs si = LUGRE__V1__SET_INPUTS__INIT;
    Lugre__V1__Inputs in = LUGRE__V1__INPUTS__INIT;
    Lugre__V1__Run run = LUGRE__V1__RUN__INIT;
    Lugre__V1__Restore rs = LUGRE__V1__RESTORE__INIT;
    Lugre__V1__ReadTrace rt = LUGRE__V1__READ_TRACE__INIT;
    Lugre__V1__Linearize li = LUGRE__V1__LINEARIZE__INIT;
    Lugre__V1__Hello he = LUGRE__V1__HELLO__INIT;
    Lugre__V1__List ls = LUGRE__V1__LIST__INIT;
    Lugre__V1__Stats sa = LUGRE__V1__STATS__INIT;
    ref.session_id = st.session_id = cf.session_id = si.session_id = run.session_id =
        rs.session_id = rt.session_id = li.session_id = sid;
    st.count = 1;
    st.expected_step = 0;
    si.inputs = &in;
    run.stop = 1;
    he.major = 1;
    q.body_case = (Lugre__V1__Request__BodyCase)body;
    switch (body) {
    case LUGRE__V1__REQUEST__BODY_STEP:
        q.step = &st;
        break;
    case LUGRE__V1__REQUEST__BODY_CONFIGURE:
        q.configure = &cf;
        break;
    case LUGRE__V1__REQUEST__BODY_SET_INPUTS:
        q.set_inputs = &si;
        break;
    case LUGRE__V1__REQUEST__BODY_RUN:
        q.run = &run;
        break;
    case LUGRE__V1__REQUEST__BODY_RESTORE:
        q.restore = &rs;
        break;
    case LUGRE__V1__REQUEST__BODY_READ_TRACE:
        q.read_trace = &rt;
        break;
    case LUGRE__V1__REQUEST__BODY_LINEARIZE:
        q.linearize = &li;
        break;
    case LUGRE__V1__REQUEST__BODY_HELLO:
        q.hello = &he;
        break;
    case LUGRE__V1__REQUEST__BODY_LIST:
        q.list = &ls;
        break;
    case LUGRE__V1__REQUEST__BODY_STATS:
        q.stats = &sa;
        break;
    default:
        q.get = &ref; /* every SessionRef case shares the union slot */
    }
    return code_of(rq(w, who, &q));
}

enum {
    DENIED = LUGRE__V1__ERROR_CODE__PERMISSION_DENIED,
    UNAUTH = LUGRE__V1__ERROR_CODE__UNAUTHENTICATED,
    EXHAUSTED = LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED
};

static const int s_owner_only[] = {
    LUGRE__V1__REQUEST__BODY_STEP,       LUGRE__V1__REQUEST__BODY_CONFIGURE,
    LUGRE__V1__REQUEST__BODY_SET_INPUTS, LUGRE__V1__REQUEST__BODY_RUN,
    LUGRE__V1__REQUEST__BODY_RESET,      LUGRE__V1__REQUEST__BODY_SNAPSHOT,
    LUGRE__V1__REQUEST__BODY_RESTORE,    LUGRE__V1__REQUEST__BODY_DESTROY,
};
#define N_OWNER_ONLY (sizeof s_owner_only / sizeof s_owner_only[0])

static void test_access_table(void **state)
{
    (void)state;
    static const struct {
        int body;
        lugri_access access;
    } want[] = {
        {LUGRE__V1__REQUEST__BODY_HELLO, LUGRI_ACCESS_READ},
        {LUGRE__V1__REQUEST__BODY_LIST, LUGRI_ACCESS_READ},
        {LUGRE__V1__REQUEST__BODY_GET, LUGRI_ACCESS_READ},
        {LUGRE__V1__REQUEST__BODY_READ_TRACE, LUGRI_ACCESS_READ},
        {LUGRE__V1__REQUEST__BODY_STATS, LUGRI_ACCESS_READ},
        {LUGRE__V1__REQUEST__BODY_LINEARIZE, LUGRI_ACCESS_USE},
        {LUGRE__V1__REQUEST__BODY_CREATE, LUGRI_ACCESS_OWNER},
    };
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++)
        assert_int_equal(lugri_dispatch_lookup(want[i].body)->access, want[i].access);
    for (size_t i = 0; i < N_OWNER_ONLY; i++)
        assert_int_equal(lugri_dispatch_lookup(s_owner_only[i])->access, LUGRI_ACCESS_OWNER);
}

static void test_roles_and_owners(void **state)
{
    world *w = *state;
    pair ka = s_pair(), kb = s_pair(), km = s_pair();
    lugri_caller a = {ka.pub, ka.pub, LUGRI_ROLE_CONTROLLER, 1, 0};
    lugri_caller b = {kb.pub, kb.pub, LUGRI_ROLE_CONTROLLER, 1, 0};
    lugri_caller m = {km.pub, km.pub, LUGRI_ROLE_MONITOR, 1, 0};
    lugri_caller gone = {ka.pub, ka.pub, LUGRI_ROLE_NONE, 1, 0};
    lugri_caller plain = {"peer:00", "", LUGRI_ROLE_CONTROLLER, 0, 0};
    uint32_t mine = create_ok(w, &a, 0), shared = create_ok(w, &a, 1);
    /* a monitor reads everything and changes nothing; Create and Linearize need a controller */
    assert_int_equal(code_of(create_as(w, &m, 0)), DENIED);
    assert_int_equal(ask(w, &m, LUGRE__V1__REQUEST__BODY_LINEARIZE, 0), DENIED);
    for (size_t i = 0; i < N_OWNER_ONLY; i++) {
        assert_int_equal(ask(w, &m, s_owner_only[i], mine), DENIED);
        assert_int_equal(ask(w, &m, s_owner_only[i], shared), DENIED);
    }
    assert_int_equal(ask(w, &m, LUGRE__V1__REQUEST__BODY_HELLO, 0), 0);
    assert_int_equal(ask(w, &m, LUGRE__V1__REQUEST__BODY_LIST, 0), 0);
    assert_int_equal(ask(w, &m, LUGRE__V1__REQUEST__BODY_STATS, 0), 0);
    assert_int_equal(ask(w, &m, LUGRE__V1__REQUEST__BODY_GET, mine), 0);
    assert_int_equal(ask(w, &m, LUGRE__V1__REQUEST__BODY_READ_TRACE, mine),
                     LUGRE__V1__ERROR_CODE__FAILED_PRECONDITION); /* passed: no ring */
    /* another controller: reads, but changes only shared sessions */
    for (size_t i = 0; i < N_OWNER_ONLY; i++)
        assert_int_equal(ask(w, &b, s_owner_only[i], mine), DENIED);
    assert_int_equal(ask(w, &b, LUGRE__V1__REQUEST__BODY_GET, mine), 0);
    assert_int_equal(ask(w, &b, LUGRE__V1__REQUEST__BODY_LINEARIZE, mine), 0);
    assert_int_equal(ask(w, &b, LUGRE__V1__REQUEST__BODY_STEP, shared), 0);
    assert_int_equal(ask(w, &b, LUGRE__V1__REQUEST__BODY_SNAPSHOT, shared), 0);
    /* the owner does everything */
    assert_int_equal(ask(w, &a, LUGRE__V1__REQUEST__BODY_STEP, mine), 0);
    assert_int_equal(ask(w, &a, LUGRE__V1__REQUEST__BODY_SNAPSHOT, mine), 0);
    /* a key no longer in the allowlist: nothing at all */
    assert_int_equal(ask(w, &gone, LUGRE__V1__REQUEST__BODY_HELLO, 0), UNAUTH);
    assert_int_equal(ask(w, &gone, LUGRE__V1__REQUEST__BODY_GET, mine), UNAUTH);
    /* without CURVE there are no owners: a plain controller may use any session */
    assert_int_equal(ask(w, &plain, LUGRE__V1__REQUEST__BODY_SET_INPUTS, mine), 0);
    /* refused requests do not count as use */
    Lugre__V1__Request q;
    Lugre__V1__SessionRef ref;
    req_ref(&q, &ref, LUGRE__V1__REQUEST__BODY_GET, mine);
    Lugre__V1__Reply *r = rq(w, &a, &q);
    uint64_t before = r->get->counters->requests;
    lugre__v1__reply__free_unpacked(r, NULL);
    assert_int_equal(ask(w, &b, LUGRE__V1__REQUEST__BODY_STEP, mine), DENIED);
    r = rq(w, &a, &q);
    assert_int_equal(r->get->counters->requests, before + 1); /* this Get only */
    lugre__v1__reply__free_unpacked(r, NULL);
    /* the owner destroys it; the other's destroy was refused above */
    assert_int_equal(ask(w, &a, LUGRE__V1__REQUEST__BODY_DESTROY, mine), 0);
}

static void test_quota_per_key(void **state)
{
    world *w = *state;
    pair ka = s_pair(), kb = s_pair();
    /* the quota key is the CURVE key: the same on every connection */
    lugri_caller a = {ka.pub, ka.pub, LUGRI_ROLE_CONTROLLER, 1, 0};
    lugri_caller b = {kb.pub, kb.pub, LUGRI_ROLE_CONTROLLER, 1, 0};
    create_ok(w, &a, 0);
    create_ok(w, &a, 0);
    assert_int_equal(code_of(create_as(w, &a, 0)), EXHAUSTED);
    create_ok(w, &b, 0);
    create_ok(w, &b, 0);
    assert_int_equal(code_of(create_as(w, &b, 0)), EXHAUSTED);
    /* the caller as the poll loop builds it */
    lugri_caller who;
    char buf[96];
    const uint8_t rid[] = {0x00, 0xab, 0x12};
    lugri_security_caller(NULL, NULL, rid, sizeof rid, &who, buf, sizeof buf);
    assert_string_equal(who.quota_key, "peer:00ab12");
    assert_string_equal(who.key, "");
    assert_int_equal(who.role, LUGRI_ROLE_CONTROLLER);
    assert_int_equal(who.curve, 0);
}

int main(void)
{
    const struct CMUnitTest parser[] = {
        cmocka_unit_test(test_good_files), cmocka_unit_test(test_missing_sections),
        cmocka_unit_test(test_bad_syntax), cmocka_unit_test(test_bad_z85),
        cmocka_unit_test(test_truncated),
    };
    const struct CMUnitTest files[] = {
        cmocka_unit_test(test_generate_save_load),
        cmocka_unit_test(test_allowlist),
        cmocka_unit_test(test_endpoints),
        cmocka_unit_test(test_options),
    };
    const struct CMUnitTest access[] = {
        cmocka_unit_test(test_access_table),
        cmocka_unit_test_setup_teardown(test_roles_and_owners, setup_world, req_world_teardown),
        cmocka_unit_test_setup_teardown(test_quota_per_key, setup_world, req_world_teardown),
    };
    int failed = cmocka_run_group_tests_name("parser", parser, NULL, NULL);
    failed += cmocka_run_group_tests_name("files", files, setup_tmp, teardown_tmp);
    failed += cmocka_run_group_tests_name("access", access, NULL, NULL);
    return failed ? 1 : 0;
}
