/* opt_row.c: the commands' openings on top of the one option parser (client/common/opt.c):
 * parse with the command's table, then the positional session id most commands take. */
#include <stdlib.h>
#include <string.h>

#include "cli.h"

int cli_parse_session(const char *s, uint32_t *out)
{
    uint64_t v;
    if (opt_parse_u64(s, &v) != 0 || v == 0 || v > UINT32_MAX)
        return -1;
    *out = (uint32_t)v;
    return 0;
}

int cli_parse_cmd(const opt_spec *spec, opt_row *opts, int argc, char **argv, char **pos, int *npos)
{
    if (argc - 1 > CLI_MAXPOS)
        return opt_usage(spec, "too many arguments");
    int rc = opt_parse(spec, opts, argc, argv, pos, npos);
    if (rc == OPT_EXIT)
        return CLI_EXIT_OK;
    if (rc != OPT_OK)
        return CLI_EXIT_USAGE;
    return -1;
}

int cli_session_arg(const opt_spec *spec, const char *arg, uint32_t *id)
{
    if (cli_parse_session(arg, id) != 0)
        return opt_usage(spec, "'%s' is not a session id (a positive integer)", arg);
    return -1;
}

int cli_parse_session_cmd(const opt_spec *spec, opt_row *opts, int argc, char **argv, uint32_t *id)
{
    char *pos[CLI_MAXPOS];
    int npos;
    int rc = cli_parse_cmd(spec, opts, argc, argv, pos, &npos);
    return rc < 0 ? cli_session_arg(spec, pos[0], id) : rc;
}
