/* lugre_mex.c: the MEX entry of the Octave/MATLAB client: lugre_mex('command', ...) runs one
 * command of mex_cmds.h. The classdefs +lugre/Client.m and +lugre/Subscriber.m are its only
 * callers; they name the arguments and give the defaults.
 *
 * Builds with Octave's `mkoctfile --mex -R2018a` and MATLAB's `mex -R2018a` from the same
 * source (the C MEX API alone), against liblugre-client (docs/matlab.md). */
#include <string.h>

#include "mex_cmds.h"

static void s_handles(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    (void)nrhs;
    (void)prhs;
    plhs[0] = mxCreateDoubleScalar((double)lugri_mex_handle_count());
}

static const struct {
    const char *name;
    lugri_mex_cmd_fn fn;
} s_cmds[] = {
    {"client_new", lugri_mex_cmd_client_new},
    {"client_close", lugri_mex_cmd_client_close},
    {"hello", lugri_mex_cmd_hello},
    {"create", lugri_mex_cmd_create},
    {"step", lugri_mex_cmd_step},
    {"configure", lugri_mex_cmd_configure},
    {"set_inputs", lugri_mex_cmd_set_inputs},
    {"get", lugri_mex_cmd_get},
    {"list", lugri_mex_cmd_list},
    {"reset", lugri_mex_cmd_reset},
    {"destroy", lugri_mex_cmd_destroy},
    {"snapshot", lugri_mex_cmd_snapshot},
    {"restore", lugri_mex_cmd_restore},
    {"fork", lugri_mex_cmd_fork},
    {"read_trace", lugri_mex_cmd_read_trace},
    {"run", lugri_mex_cmd_run},
    {"stop", lugri_mex_cmd_stop},
    {"stats", lugri_mex_cmd_stats},
    {"counters", lugri_mex_cmd_counters},
    {"sub_new", lugri_mex_cmd_sub_new},
    {"sub_close", lugri_mex_cmd_sub_close},
    {"sub_read", lugri_mex_cmd_sub_read},
    {"sub_stats", lugri_mex_cmd_sub_stats},
    {"handles", s_handles},
};

void mexFunction(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[])
{
    if (nrhs < 1 || !mxIsChar(prhs[0]))
        lugri_mex_fail("INVALID_ARGUMENT", "lugre_mex: the first argument names a command; "
                                           "use lugre.Client and lugre.Subscriber");
    char cmd[32];
    if (mxGetString(prhs[0], cmd, sizeof cmd) != 0)
        lugri_mex_fail("INVALID_ARGUMENT", "lugre_mex: no such command");
    for (size_t i = 0; i < sizeof s_cmds / sizeof s_cmds[0]; i++) {
        if (strcmp(cmd, s_cmds[i].name) == 0) {
            s_cmds[i].fn(nlhs, plhs, nrhs - 1, prhs + 1);
            return;
        }
    }
    lugri_mex_fail("INVALID_ARGUMENT", "lugre_mex: no command '%s'", cmd);
}
