/* cmd_batch.c: `lugre step-batch`, several sessions stepped in one BatchStep round trip (the
 * CLI form of lugre_client_batch_step()). Each session is ID or ID:EXPECT (the step index it
 * must be at; default its current one); --count, --vp and --u apply to every one of them.
 * One line per session (its step or its error); the exit status is 1 when any failed. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "numfmt.h"

static int s_parse_item(const opt_spec *spec, const char *arg, lugre_batch_item *it,
                        int *has_expect)
{
    char buf[64];
    snprintf(buf, sizeof buf, "%s", arg);
    char *colon = strchr(buf, ':');
    if (colon)
        *colon = '\0';
    if (cli_session_arg(spec, buf, &it->session_id) >= 0)
        return CLI_EXIT_USAGE;
    *has_expect = colon != NULL;
    if (colon && opt_parse_u64(colon + 1, &it->expected_step) != 0)
        return opt_usage(spec, "'%s': the expected step after ':' is not a whole number", arg);
    return -1;
}

/* One session's line: its step, or its error with the server's field and message. */
static void s_print_item(const lugre_batch_item *it, int json)
{
    if (json) {
        jw w;
        jw_init(&w, stdout);
        jw_obj(&w, NULL);
        jw_u64(&w, "session_id", it->session_id);
        if (it->rc == LUGRE_OK) {
            jw_u64(&w, "step_index", it->result.step_index);
            jw_num(&w, "t", it->result.t);
            cli_jw_state(&w, "state", &it->result.state);
            jw_num(&w, "F", it->result.outputs.F);
        } else {
            jw_str(&w, "error", lugre_strerror(it->rc));
            jw_str(&w, "field", it->error.field);
            jw_u64(&w, "current_step", it->error.current_step);
            jw_str(&w, "message", it->error.message);
        }
        jw_end(&w, '}');
    } else if (it->rc == LUGRE_OK) {
        printf("session %u step %llu t %s x %s l %s v %s z %s F %s\n", it->session_id,
               (unsigned long long)it->result.step_index, NUM_STR(it->result.t),
               NUM_STR(it->result.state.x), NUM_STR(it->result.state.l),
               NUM_STR(it->result.state.v), NUM_STR(it->result.state.z),
               NUM_STR(it->result.outputs.F));
    } else {
        printf("session %u error %s: %s\n", it->session_id, lugre_strerror(it->rc),
               it->error.message);
    }
}

/* Each item's count, inputs and expected step: what is not given comes from the session (its
 * step index; the input not given keeps its value). */
static int s_fill_items(lugri_cli *cli, const opt_row *opts, lugre_batch_item *items,
                        const int *has_expect, lugre_inputs *ins, int n, uint64_t count,
                        const lugre_inputs *in)
{
    int has_vp = opt_given(opts, "vp"), has_u = opt_given(opts, "u");
    int set_in = has_vp || has_u, both = has_vp && has_u;
    for (int i = 0; i < n; i++) {
        items[i].count = (uint32_t)count;
        ins[i] = *in;
        items[i].inputs = set_in ? &ins[i] : NULL;
        if (has_expect[i] && (!set_in || both))
            continue;
        lugre_session_detail d;
        int e = lugre_client_get(cli->client, items[i].session_id, &d);
        if (e == LUGRE_ENOTFOUND)
            continue; /* the batch reports it, beside the others */
        if (e != LUGRE_OK)
            return cli_fail(cli, "step-batch", "get", e);
        if (!has_expect[i])
            items[i].expected_step = d.info.step_index;
        if (!has_vp)
            ins[i].vp = d.inputs.vp;
        if (!has_u)
            ins[i].u = d.inputs.u;
    }
    return CLI_EXIT_OK;
}

int cmd_step_batch(lugri_cli *cli, int argc, char **argv)
{
    uint64_t count = 1;
    lugre_inputs in = {0, 0};
    int json = 0;
    opt_row opts[] = {
        {ROW_UINT("count", &count, "N", "steps to take in each session (default 1)")},
        {ROW_DBL("vp", &in.vp, "V", "pulling velocity for every session, from its first step")},
        {ROW_DBL("u", &in.u, "F", "external force for every session, from its first step")},
        {ROW_FLAG("json", &json, "print one JSON object per session")},
        OPT_ROW_END};
    opt_spec spec =
        CLI_SPEC("lugre step-batch", "ID[:EXPECT]...",
                 "Steps several sessions in one request (BatchStep): each by --count steps "
                 "from EXPECT (default: where it is); one line per session, its step or "
                 "its error.",
                 1, CLI_MAXPOS);
    char *pos[CLI_MAXPOS];
    int npos = 0;
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    if (rc < 0 && (count == 0 || count > UINT32_MAX))
        rc = opt_usage(&spec, "--count: must be 1..%u", UINT32_MAX);
    lugre_batch_item items[CLI_MAXPOS];
    int has_expect[CLI_MAXPOS];
    memset(items, 0, sizeof items);
    for (int i = 0; rc < 0 && i < npos; i++)
        rc = s_parse_item(&spec, pos[i], &items[i], &has_expect[i]);
    if (rc >= 0)
        return rc;
    if ((rc = cli_connect(cli, "step-batch")) != CLI_EXIT_OK)
        return rc;
    lugre_inputs ins[CLI_MAXPOS];
    if ((rc = s_fill_items(cli, opts, items, has_expect, ins, npos, count, &in)) != CLI_EXIT_OK)
        return rc;
    size_t failed = 0;
    int e = lugre_client_batch_step(cli->client, items, (size_t)npos, &failed);
    if (e != LUGRE_OK)
        return cli_fail(cli, "step-batch", "batch step", e);
    for (int i = 0; i < npos; i++)
        s_print_item(&items[i], json);
    return failed ? CLI_EXIT_FAIL : CLI_EXIT_OK;
}
