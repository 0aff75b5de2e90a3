/* cmd_snapshot.c: `lugre snapshot` and `lugre restore`: a session's opaque snapshot to a file
 * and back, into the same session or a new one; `lugre fork`: both in one command. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "read_file.h"

#define S_MAX_FILE (256u << 20)

int cmd_snapshot(lugri_cli *cli, int argc, char **argv)
{
    const char *out = NULL;
    opt_row opts[] = {
        {ROW_STR("out", &out, "FILE", "where to write it ('-': stdout)"), ROW_REQUIRED},
        OPT_ROW_END};
    opt_spec spec = CLI_SPEC(
        "lugre snapshot", "ID",
        "Writes the opaque snapshot of a session (versioned, checksummed) to --out.", 1, 1);
    uint32_t id = 0;
    int rc = cli_parse_session_cmd(&spec, opts, argc, argv, &id);
    if (rc >= 0)
        return rc;
    if ((rc = cli_connect(cli, "snapshot")) != CLI_EXIT_OK)
        return rc;
    void *blob = NULL;
    size_t len = 0;
    uint64_t step = 0;
    int e = lugre_client_snapshot(cli->client, id, &blob, &len, &step);
    if (e != LUGRE_OK)
        return cli_fail(cli, "snapshot", "snapshot", e);
    int to_stdout = strcmp(out, "-") == 0;
    FILE *f = to_stdout ? stdout : fopen(out, "wb");
    if (!f) {
        fprintf(stderr, "lugre snapshot: %s: %s\n", out, strerror(errno));
        free(blob);
        return CLI_EXIT_FAIL;
    }
    int ok = fwrite(blob, 1, len, f) == len;
    ok = (to_stdout ? fflush(f) : fclose(f)) == 0 && ok;
    free(blob);
    if (!ok) {
        fprintf(stderr, "lugre snapshot: %s: write failed\n", out);
        return CLI_EXIT_FAIL;
    }
    if (!to_stdout)
        fprintf(stderr, "lugre snapshot: session %u at step %llu, %zu bytes to %s\n", (unsigned)id,
                (unsigned long long)step, len, out);
    return CLI_EXIT_OK;
}

int cmd_restore(lugri_cli *cli, int argc, char **argv)
{
    uint64_t into = 0;
    const char *label = NULL;
    int json = 0;
    opt_row opts[] = {{ROW_UINT("into", &into, "ID", "overwrite this session (default: a new one)"),
                       ROW_RANGE(1, UINT32_MAX)},
                      {ROW_STR("label", &label, "TEXT", "label of the new session")},
                      {ROW_FLAG("json", &json, "print the session as JSON")},
                      OPT_ROW_END};
    opt_spec spec =
        CLI_SPEC("lugre restore", "FILE",
                 "Restores a snapshot file ('-': stdin) into a new session (a fork) or into "
                 "--into ID, and prints the session id. Into ID, its trace is cut there: the "
                 "samples after the snapshot's time leave its ring.",
                 1, 1);
    char *pos[CLI_MAXPOS];
    int npos;
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    if (rc < 0)
        rc = cli_need_server(cli, "restore");
    if (rc >= 0)
        return rc;
    char *blob = NULL;
    size_t len = 0;
    char err[512];
    if (read_file(pos[0], S_MAX_FILE, &blob, &len, err, sizeof err) != 0) {
        fprintf(stderr, "lugre restore: %s\n", err);
        return CLI_EXIT_FAIL;
    }
    if ((rc = cli_connect(cli, "restore")) != CLI_EXIT_OK) {
        free(blob);
        return rc;
    }
    lugre_session_info info;
    int e = lugre_client_restore(cli->client, blob, len, (uint32_t)into, label, &info);
    free(blob);
    if (e != LUGRE_OK)
        return cli_fail(cli, "restore", "restore", e);
    cli_print_new_session(&info, json);
    return CLI_EXIT_OK;
}

int cmd_fork(lugri_cli *cli, int argc, char **argv)
{
    const char *label = NULL;
    int json = 0;
    opt_row opts[] = {{ROW_STR("label", &label, "TEXT", "label of the new session")},
                      {ROW_FLAG("json", &json, "print the new session as JSON")},
                      OPT_ROW_END};
    opt_spec spec =
        CLI_SPEC("lugre fork", "ID",
                 "Makes a new session from session ID's current state (step, time, state, "
                 "inputs, parameters, solver, metrics) and prints its id; ID is left as it "
                 "was. It is a snapshot and a restore in one command: the snapshot goes "
                 "from the daemon to this client and back, nothing is written to disk. The "
                 "fork's solver starts afresh at that state, so it follows ID's trajectory "
                 "to the solver's tolerance, and two forks of the same moment follow each "
                 "other bit for bit.",
                 1, 1);
    uint32_t id = 0;
    int rc = cli_begin_session(cli, &spec, opts, argc, argv, &id);
    if (rc >= 0)
        return rc;
    lugre_session_info info;
    int e = lugre_client_fork(cli->client, id, label, &info);
    if (e != LUGRE_OK)
        return cli_fail(cli, "fork", "fork", e);
    cli_print_new_session(&info, json);
    return CLI_EXIT_OK;
}
