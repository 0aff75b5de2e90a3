/* cmd_linearize.c: `lugre linearize`: the plant's Jacobian, its eigenvalues and the
 * characteristic polynomial of the (l, v, z) block, from the server's Linearize. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"

static int s_parse_state(const char *arg, lugre_state *s)
{
    char buf[256];
    snprintf(buf, sizeof buf, "%s", arg);
    double v[4];
    char *p = buf;
    for (int i = 0; i < 4; i++) {
        char *comma = strchr(p, ',');
        if ((i < 3) != (comma != NULL))
            return -1;
        if (comma)
            *comma = '\0';
        if (opt_parse_double(p, &v[i]) != 0)
            return -1;
        p = comma ? comma + 1 : p;
    }
    s->x = v[0];
    s->l = v[1];
    s->v = v[2];
    s->z = v[3];
    return 0;
}

static void s_json(const lugre_linearization *L)
{
    jw w;
    jw_init(&w, stdout);
    jw_obj(&w, NULL);
    jw_arr(&w, "jacobian");
    for (int i = 0; i < LUGRE_NSTATE; i++) {
        jw_arr(&w, NULL);
        for (int j = 0; j < LUGRE_NSTATE; j++)
            jw_num(&w, NULL, L->J[i][j]);
        jw_end(&w, ']');
    }
    jw_end(&w, ']');
    jw_arr(&w, "eigenvalues");
    for (size_t i = 0; i < L->n_eigenvalues; i++) {
        jw_arr(&w, NULL);
        jw_num(&w, NULL, L->eigenvalues[i].re);
        jw_num(&w, NULL, L->eigenvalues[i].im);
        jw_end(&w, ']');
    }
    jw_end(&w, ']');
    jw_arr(&w, "characteristic_polynomial");
    for (size_t i = 0; i < L->n_charpoly; i++)
        jw_num(&w, NULL, L->charpoly[i]);
    jw_end(&w, ']');
    jw_num(&w, "critical_damping", L->critical_damping);
    cli_jw_state(&w, "state", &L->state);
    jw_end(&w, '}');
}

static void s_text(const lugre_linearization *L)
{
    static const char *const names[LUGRE_NSTATE] = {"x", "l", "v", "z"};
    printf("jacobian at x=%s l=%s v=%s z=%s (rows d/dt of, columns d by):\n", NUM_STR(L->state.x),
           NUM_STR(L->state.l), NUM_STR(L->state.v), NUM_STR(L->state.z));
    printf("     %23s %23s %23s %23s\n", names[0], names[1], names[2], names[3]);
    for (int i = 0; i < LUGRE_NSTATE; i++)
        printf("  %s' %23s %23s %23s %23s\n", names[i], NUM_STR(L->J[i][0]), NUM_STR(L->J[i][1]),
               NUM_STR(L->J[i][2]), NUM_STR(L->J[i][3]));
    printf("eigenvalues of this jacobian (at the state above):\n");
    for (size_t i = 0; i < L->n_eigenvalues; i++)
        printf("  %s %c %s i\n", NUM_STR(L->eigenvalues[i].re),
               L->eigenvalues[i].im < 0 ? '-' : '+', NUM_STR(fabs(L->eigenvalues[i].im)));
    printf("characteristic polynomial of the (l, v, z) block at the origin (x = l = v = z = 0, "
           "eq. 12), highest power first:");
    for (size_t i = 0; i < L->n_charpoly; i++)
        printf(" %s", NUM_STR(L->charpoly[i]));
    printf("\ncritical damping 2 sqrt(k m): %s\n", NUM_STR(L->critical_damping));
}

int cmd_linearize(lugri_cli *cli, int argc, char **argv)
{
    const char *preset = NULL, *state = NULL;
    opt_list set = {0};
    uint64_t session = 0;
    int json = 0;
    opt_row opts[] = {
        OPT_MODEL_ROWS(&preset, &set, NULL),
        {ROW_UINT("session", &session, "ID", "linearize a session at its state instead"),
         ROW_RANGE(1, UINT32_MAX)},
        {ROW_STR("state", &state, "X,L,V,Z", "linearize at this state (default: the origin)")},
        {ROW_FLAG(
            "json", &json,
            "print JSON: jacobian (4 rows), eigenvalues as [re, im] pairs, "
            "characteristic_polynomial (the (l, v, z) block at the origin, highest power first), "
            "critical_damping, state")},
        OPT_ROW_END};
    opt_spec spec =
        CLI_SPEC("lugre linearize", "",
                 "Linearizes the plant: the Jacobian in state order x, l, v, z and its "
                 "eigenvalues, both at --state (or the session's state with --session; "
                 "default the origin), then the characteristic polynomial of the (l, v, z) "
                 "block always at the origin (the paper's eq. 12, whatever --state), and the "
                 "critical damping 2 sqrt(k m)."
                 " Without --server (or LUGRE_SERVER) it runs on an embedded in-process server.",
                 0, 0);
    char *pos[CLI_MAXPOS];
    int npos;
    char err[512];
    lugre_linearize_opts lo;
    memset(&lo, 0, sizeof lo);
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    int has_session = rc < 0 && opt_given(opts, "session");
    if (rc < 0 && has_session && (preset || set.n))
        rc = opt_usage(&spec, "--session and --preset/--set exclude each other");
    if (rc < 0 && !has_session && !preset)
        rc = opt_usage(&spec, "--preset NAME is required (see 'lugre params')");
    if (rc < 0 && preset && opt_model_check(preset, &set, NULL, err, sizeof err) != LUGRE_OK)
        rc = opt_usage(&spec, "%s", err);
    if (rc < 0 && state && s_parse_state(state, &lo.state) != 0)
        rc = opt_usage(&spec, "--state '%s': expected four numbers X,L,V,Z", state);
    if (rc >= 0 || (rc = cli_connect(cli, "linearize")) != CLI_EXIT_OK) {
        opt_list_free(&set);
        return rc;
    }
    lo.session_id = (uint32_t)session;
    lo.preset = preset;
    lo.set = set.v;
    lo.n_set = set.n;
    lo.at_state = state != NULL;
    lugre_linearization L;
    int e = lugre_client_linearize(cli->client, &lo, &L);
    opt_list_free(&set);
    if (e != LUGRE_OK)
        return cli_fail(cli, "linearize", "linearize", e);
    if (json)
        s_json(&L);
    else
        s_text(&L);
    return CLI_EXIT_OK;
}
