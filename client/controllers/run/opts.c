/* opts.c: see opts.h. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugre/sim.h"
#include "numfmt.h"
#include "opt_model.h"
#include "opts.h"

#ifndef LUGRE_VERSION
#define LUGRE_VERSION "0"
#endif

void ctl_common_defaults(ctl_common *c, const char *prog)
{
    memset(c, 0, sizeof *c);
    c->loop.prog = prog;
    c->loop.server = "tcp://127.0.0.1:5555";
    c->loop.timeout_ms = 5000;
    c->loop.retries = 3;
    c->loop.solver.dt = 0.01;
    c->loop.mode = LUGRE_MODE_LOCKSTEP;
    c->loop.rt_factor = 1.0;
    c->loop.duration = 60;
}

static const char *const s_modes[] = {"lockstep", "realtime", NULL};

/* The common rows, bound to c; defs holds the texts of the program's defaults. */
typedef struct s_common_rows {
    opt_list set;
    int mode;
    int man, completion; /* the build's --help-man, --help-completion */
    char dt[32], duration[32];
} s_common_rows;

#define S_NCOMMON 30

static void s_common_table(ctl_common *c, s_common_rows *x, opt_row *r)
{
    ctl_loop_opts *o = &c->loop;
    snprintf(x->dt, sizeof x->dt, "%s", NUM_STR(o->solver.dt));
    snprintf(x->duration, sizeof x->duration, "%g", o->duration);
    x->mode = o->mode == LUGRE_MODE_REALTIME;
    const opt_row rows[S_NCOMMON] = {
        {ROW_HEADING("common options:")},
        {ROW_STR("server", &o->server, "EP",
                 "request endpoint of lugred (default tcp://127.0.0.1:5555, lugred's own)"),
         ROW_ENV("LUGRE_SERVER")},
        {ROW_STR("stream", &o->stream, "EP",
                 "its stream endpoint, for --mode realtime (default: as the server says)")},
        {ROW_FLAG("embed", &o->embed,
                  "run lugred inside this program, on inproc:// (no network), instead of "
                  "reaching one at --server")},
        {ROW_STR("pub", &o->pub, "EP",
                 "with --embed: its stream also on EP (e.g. tcp://127.0.0.1:5556; port *: "
                 "any free one), for monitors in other processes; the bound EP is printed on "
                 "stderr")},
        {ROW_STR("rpc", &o->rpc, "EP",
                 "with --embed: its requests also on EP (e.g. tcp://127.0.0.1:5555; port *: "
                 "any free one), for lugre --server EP monitor (give --pub too); the bound EP "
                 "is printed on stderr")},
        {ROW_INT("timeout", &o->timeout_ms, "MS",
                 "wait this long for a reply before retrying (default 5000)"),
         ROW_RANGE(1, 3600000)},
        {ROW_INT("retries", &o->retries, "N",
                 "resend a request this often before giving up (default 3)"),
         ROW_RANGE(0, 1000)},
        {ROW_STR("server-key", &o->server_key, "FILE|Z85",
                 "CURVE: the daemon's public key (default: env LUGRE_SERVER_KEY)")},
        {ROW_STR("key", &o->key, "NAME",
                 "CURVE: this controller's key pair NAME, NAME_secret (default: LUGRE_KEY)")},
        OPT_MODEL_ROWS(&o->preset, &x->set, o->preset),
        OPT_SOLVER_ROWS(&o->solver, x->dt),
        {ROW_ENUM("mode", &x->mode, s_modes, "MODE",
                  "lockstep (default): step, read, decide; realtime: the session runs on the "
                  "server's clock, the loop follows its stream and sets the inputs")},
        {ROW_DBL("rt-factor", &o->rt_factor, "F",
                 "real-time factor of --mode realtime (default 1)"),
         ROW_POSITIVE},
        {ROW_DBL("duration", &o->duration, "S", "stop at this session time at the latest"),
         ROW_FLAGS(OPT_BOUNDED | OPT_MIN_OPEN | OPT_SHOW_DEF), .max = HUGE_VAL, .def = x->duration},
        {ROW_STR("csv", &o->csv, "FILE",
                 "write the trace the controller saw (t,x,v,z,l,F,vp,u); '-': stdout, the "
                 "summary then goes to stderr; FILE.mcap: an MCAP recording")},
        {ROW_FLAG("units", &o->units,
                  "--csv's header with units: t[s],x[m],v[m/s],z[m],l[m],F[N],vp[m/s],u[N]")},
        {ROW_FLAG("json", &c->json, "print the summary as one JSON object")},
        {ROW_STR("label", &o->label, "TEXT", "session label (default: the program's name)")},
        {ROW_FLAG("keep", &o->keep, "leave the session on the server at the end")},
        {ROW_FLAG("help", &c->help, "show this help")},
        {ROW_ACTION("help-man", &x->man, "print the man page"), ROW_FLAGS(OPT_HIDDEN)},
        {ROW_ACTION("help-completion", &x->completion, "print the bash completion"),
         ROW_FLAGS(OPT_HIDDEN)},
    };
    memcpy(r, rows, sizeof rows);
}

/* The checks that need more than one row's bounds. */
static int s_check(const opt_spec *spec, ctl_common *c, s_common_rows *x)
{
    ctl_loop_opts *o = &c->loop;
    if (x->set.n > CTL_MAX_SET)
        return opt_usage(spec, "--set: at most %d overrides", CTL_MAX_SET);
    char why[512];
    if (opt_model_check(o->preset, &x->set, NULL, why, sizeof why) != LUGRE_OK)
        return opt_usage(spec, "%s", why);
    for (size_t i = 0; i < x->set.n; i++)
        o->set[o->n_set++] = x->set.v[i];
    o->mode = x->mode ? LUGRE_MODE_REALTIME : LUGRE_MODE_LOCKSTEP;
    return OPT_OK;
}

/* --embed replaces --server: both on the command line is a usage error, while LUGRE_SERVER
 * in the environment is ignored with --embed. --pub and --rpc are the embedded server's: they
 * need --embed. */
static int s_check_embed(const opt_spec *spec, const ctl_common *c, const opt_row *rows)
{
    const ctl_loop_opts *o = &c->loop;
    if (o->embed && opt_given_on_argv(rows, "server"))
        return opt_usage(spec, "--embed and --server exclude each other: --embed runs lugred "
                               "in this program, --server reaches one elsewhere");
    if (o->embed && (opt_given_on_argv(rows, "server-key") || opt_given_on_argv(rows, "key")))
        return opt_usage(spec, "--server-key and --key need --server (the embedded server has "
                               "no CURVE)");
    if (o->pub && !o->embed)
        return opt_usage(spec, "--pub EP needs --embed (a lugred of its own has its own --pub)");
    if (o->rpc && !o->embed)
        return opt_usage(spec, "--rpc EP needs --embed (a lugred of its own has its own --rpc)");
    return OPT_OK;
}

/* The man page or the bash completion of the program, from its rows. */
static void s_docs(const ctl_prog *p, const opt_spec *spec, const opt_row *rows, int man)
{
    if (!man) {
        opt_completion_begin(stdout, p->name, rows, NULL, 0);
        opt_completion_end(stdout, p->name);
        return;
    }
    opt_man m = {.name = p->name, .section = 1, .title = p->title, .version = LUGRE_VERSION};
    opt_man_header(stdout, &m, spec->usage + strlen(p->name) + 1, p->about);
    opt_man_options(stdout, "OPTIONS", 0, rows);
    opt_man_section(stdout, "ENVIRONMENT",
                    "LUGRE_SERVER: the default of --server (ignored with --embed). "
                    "LUGRE_SERVER_KEY, LUGRE_KEY: the CURVE keys of --server-key and --key.");
    opt_man_section(stdout, "EXIT STATUS",
                    "0 the loop ran to its end (the summary says whether the goals were met), 1 "
                    "failed or interrupted (SIGINT, SIGTERM), 2 usage error.");
    opt_man_section(stdout, "SEE ALSO", "lugre(1), lugred(8), lugre-dwell(1), lugre-position(1)");
}

int ctl_parse(const ctl_prog *p, ctl_common *c, int argc, char **argv)
{
    size_t np = 0;
    while (p->opts[np].name)
        np++;
    opt_row *rows = calloc(np + S_NCOMMON + 1, sizeof *rows);
    char **pos = calloc((size_t)argc + 1, sizeof *pos);
    s_common_rows x;
    memset(&x, 0, sizeof x);
    char usage[256], title[96];
    snprintf(usage, sizeof usage, "%s %s", p->name, p->usage);
    snprintf(title, sizeof title, "%s options:", p->name);
    opt_spec spec = {.prog = p->name,
                     .usage = usage,
                     .summary = p->about,
                     .summary_raw = 1,
                     .options_title = title,
                     .indent = 27,
                     .width = 100,
                     .no_help_line = 1,
                     .max_pos = 0,
                     .epilog = "\nExit status: 0 the loop ran to its end (the summary says "
                               "whether the goals were met),\n1 failed or interrupted (SIGINT, "
                               "SIGTERM), 2 usage error.\n"};
    if (!rows || !pos) { /* not a usage error: status 1, as the help says */
        free(rows);
        free(pos);
        fprintf(stderr, "%s: out of memory\n", p->name);
        return CTL_EXIT_FAIL;
    }
    memcpy(rows, p->opts, np * sizeof *rows);
    s_common_table(c, &x, rows + np);
    int npos = 0;
    int rc = opt_parse(&spec, rows, argc, argv, pos, &npos);
    if (rc == OPT_EXIT && (x.man || x.completion))
        s_docs(p, &spec, rows, x.man);
    if (rc == OPT_EXIT)
        c->help = 1;
    else if (rc == OPT_OK)
        rc = s_check(&spec, c, &x);
    if (rc == OPT_OK)
        rc = s_check_embed(&spec, c, rows + np);
    /* the caller's rows learn what was given */
    for (size_t i = 0; i < np; i++)
        p->opts[i].seen = rows[i].seen;
    opt_list_free(&x.set);
    free(rows);
    free(pos);
    return rc == OPT_USAGE ? CTL_EXIT_USAGE : CTL_EXIT_OK;
}
