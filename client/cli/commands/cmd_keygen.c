/* cmd_keygen.c: `lugre keygen NAME`: a new CURVE key pair as czmq certificates, NAME (public,
 * to hand to the daemon's allowlist or to clients) and NAME_secret (mode 0600, to keep). */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "lugre/cert.h"

int cmd_keygen(lugri_cli *cli, int argc, char **argv)
{
    (void)cli;
    int force = 0, json = 0;
    const char *label = NULL;
    opt_row opts[] = {
        {ROW_FLAG("force", &force, "overwrite NAME and NAME_secret when they exist")},
        {ROW_STR("name", &label, "TEXT", "metadata name in the files (default: NAME's file name)")},
        {ROW_FLAG("json", &json, "print the files and the public key as JSON")},
        OPT_ROW_END};
    opt_spec spec = CLI_SPEC(
        "lugre keygen", "NAME",
        "Makes a CURVE key pair with libzmq (zmq_curve_keypair) and writes it in the czmq "
        "certificate format: NAME holds the public key, NAME_secret the public and the "
        "secret key and is created with mode 0600. Give a controller's or a monitor's NAME to "
        "the daemon (DIR/controllers/NAME.key or DIR/monitors/NAME.key of its --keys-dir) and "
        "the daemon's NAME to its clients (--server-key); keep every NAME_secret to its owner "
        "(--key NAME, --secret-key NAME_secret for lugred). See docs/security.md.",
        1, 1);
    char *pos[CLI_MAXPOS];
    int npos;
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    if (rc >= 0)
        return rc;
    const char *path = pos[0];
    if (!*path)
        return opt_usage(&spec, "NAME is empty");
    if (!label) {
        const char *slash = strrchr(path, '/');
        label = slash ? slash + 1 : path;
    }
    lugre_cert c;
    rc = lugre_cert_generate(&c, label);
    if (rc != LUGRE_OK) {
        fprintf(stderr, "lugre keygen: %s\n",
                rc == LUGRE_EUNIMPL ? "this libzmq has no CURVE support" : lugre_strerror(rc));
        return CLI_EXIT_FAIL;
    }
    char err[512];
    rc = lugre_cert_save(&c, path, force, err, sizeof err);
    lugre_cert_clear(&c);
    if (rc != LUGRE_OK) {
        fprintf(stderr, "lugre keygen: %s\n", err);
        return CLI_EXIT_FAIL;
    }
    if (json) {
        char spath[4200];
        snprintf(spath, sizeof spath, "%s_secret", path);
        jw w;
        jw_init(&w, stdout);
        jw_obj(&w, NULL);
        jw_str(&w, "public", path);
        jw_str(&w, "secret", spath);
        jw_str(&w, "public_key", c.public_key);
        jw_str(&w, "name", c.name);
        jw_end(&w, '}');
    } else {
        printf("public key %s\nwrote %s (public) and %s_secret (secret, mode 0600)\n", c.public_key,
               path, path);
    }
    return CLI_EXIT_OK;
}
