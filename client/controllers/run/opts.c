/* opts.c: see opts.h. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "opts.h"

enum {
    O_SERVER = 1000,
    O_STREAM,
    O_TIMEOUT,
    O_RETRIES,
    O_SERVER_KEY,
    O_KEY,
    O_PRESET,
    O_SET,
    O_DT,
    O_METHOD,
    O_MODE,
    O_RT_FACTOR,
    O_DURATION,
    O_CSV,
    O_JSON,
    O_LABEL,
    O_KEEP,
    O_HELP
};

static const ctl_opt s_common[] = {
    {"server", "EP", "request endpoint of lugred (default tcp://127.0.0.1:5555)", O_SERVER},
    {"stream", "EP", "its stream endpoint, for --mode realtime (default: as the server says)",
     O_STREAM},
    {"timeout", "MS", "wait this long for a reply before retrying (default 5000)", O_TIMEOUT},
    {"retries", "N", "resend a request this often before giving up (default 3)", O_RETRIES},
    {"server-key", "FILE|Z85", "CURVE: the daemon's public key (default: env LUGRE_SERVER_KEY)",
     O_SERVER_KEY},
    {"key", "NAME", "CURVE: this controller's key pair NAME, NAME_secret (default: LUGRE_KEY)",
     O_KEY},
    {"preset", "NAME", "model preset of the session", O_PRESET},
    {"set", "NAME=VALUE", "parameter override on the preset (repeatable)", O_SET},
    {"dt", "S", "communication step: the controller decides once per step", O_DT},
    {"method", "M", "solver: bdf, dopri5, dirk or rk4 (default: the server's, bdf)", O_METHOD},
    {"mode", "MODE",
     "lockstep (default): step, read, decide; realtime: the session runs on "
     "the server's clock, the loop follows its stream and sets the inputs",
     O_MODE},
    {"rt-factor", "F", "real-time factor of --mode realtime (default 1)", O_RT_FACTOR},
    {"duration", "S", "stop at this session time at the latest", O_DURATION},
    {"csv", "FILE",
     "write the trace the controller saw (t,x,v,z,l,F,vp,u); '-': stdout, the "
     "summary then goes to stderr",
     O_CSV},
    {"json", NULL, "print the summary as one JSON object", O_JSON},
    {"label", "TEXT", "session label (default: the program's name)", O_LABEL},
    {"keep", NULL, "leave the session on the server at the end", O_KEEP},
    {"help", NULL, "show this help", O_HELP},
    {0},
};

void ctl_common_defaults(ctl_common *c, const char *prog)
{
    memset(c, 0, sizeof *c);
    c->loop.prog = prog;
    c->loop.server = "tcp://127.0.0.1:5555";
    c->loop.timeout_ms = 5000;
    c->loop.retries = 3;
    c->loop.dt = 0.01;
    c->loop.mode = LUGRE_MODE_LOCKSTEP;
    c->loop.rt_factor = 1.0;
    c->loop.duration = 60;
}

int ctl_parse_double(const char *opt, const char *arg, double *out, char *err, size_t errlen)
{
    char *end = NULL;
    errno = 0;
    double v = strtod(arg, &end);
    if (end == arg || *end || errno == ERANGE || !isfinite(v)) {
        snprintf(err, errlen, "--%s %s: not a finite number", opt, arg);
        return -1;
    }
    *out = v;
    return 0;
}

int ctl_parse_positive(const char *opt, const char *arg, double *out, char *err, size_t errlen)
{
    if (ctl_parse_double(opt, arg, out, err, errlen) != 0)
        return -1;
    if (!(*out > 0)) {
        snprintf(err, errlen, "--%s %s: must be > 0", opt, arg);
        return -1;
    }
    return 0;
}

static int s_parse_int(const char *opt, const char *arg, int lo, int hi, int *out, char *err,
                       size_t errlen)
{
    char *end = NULL;
    errno = 0;
    long v = strtol(arg, &end, 10);
    if (end == arg || *end || errno == ERANGE || v < lo || v > hi) {
        snprintf(err, errlen, "--%s %s: want an integer in [%d, %d]", opt, arg, lo, hi);
        return -1;
    }
    *out = (int)v;
    return 0;
}

static int s_common_opt(ctl_common *c, int id, const char *arg, char *err, size_t errlen)
{
    ctl_loop_opts *o = &c->loop;
    switch (id) {
    case O_SERVER:
        o->server = arg;
        return 0;
    case O_STREAM:
        o->stream = arg;
        return 0;
    case O_SERVER_KEY:
        o->server_key = arg;
        return 0;
    case O_KEY:
        o->key = arg;
        return 0;
    case O_TIMEOUT:
        return s_parse_int("timeout", arg, 1, 3600000, &o->timeout_ms, err, errlen);
    case O_RETRIES:
        return s_parse_int("retries", arg, 0, 1000, &o->retries, err, errlen);
    case O_PRESET:
        o->preset = arg;
        return 0;
    case O_SET:
        if (o->n_set == CTL_MAX_SET) {
            snprintf(err, errlen, "--set: at most %d overrides", CTL_MAX_SET);
            return -1;
        }
        if (!strchr(arg, '=')) {
            snprintf(err, errlen, "--set %s: want NAME=VALUE", arg);
            return -1;
        }
        o->set[o->n_set++] = arg;
        return 0;
    case O_DT:
        return ctl_parse_positive("dt", arg, &o->dt, err, errlen);
    case O_METHOD: {
        lugre_method mth;
        if (lugre_method_from_name(arg, &mth) != LUGRE_OK) {
            snprintf(err, errlen, "--method %s: want bdf, dopri5, dirk or rk4", arg);
            return -1;
        }
        o->method = arg;
        return 0;
    }
    case O_MODE:
        if (!strcmp(arg, "lockstep"))
            o->mode = LUGRE_MODE_LOCKSTEP;
        else if (!strcmp(arg, "realtime"))
            o->mode = LUGRE_MODE_REALTIME;
        else {
            snprintf(err, errlen, "--mode %s: want lockstep or realtime", arg);
            return -1;
        }
        return 0;
    case O_RT_FACTOR:
        return ctl_parse_positive("rt-factor", arg, &o->rt_factor, err, errlen);
    case O_DURATION:
        return ctl_parse_positive("duration", arg, &o->duration, err, errlen);
    case O_CSV:
        o->csv = arg;
        return 0;
    case O_JSON:
        c->json = 1;
        return 0;
    case O_LABEL:
        o->label = arg;
        return 0;
    case O_KEEP:
        o->keep = 1;
        return 0;
    default:
        return -1;
    }
}

#define S_HELP_WIDTH  100
#define S_HELP_INDENT 27

/* Prints text from column S_HELP_INDENT, wrapped at spaces before S_HELP_WIDTH. */
static void s_wrap(const char *text)
{
    size_t room = S_HELP_WIDTH - S_HELP_INDENT;
    while (strlen(text) > room) {
        size_t cut = room;
        while (cut > 0 && text[cut] != ' ')
            cut--;
        if (cut == 0)
            cut = room;
        printf("%.*s\n%*s", (int)cut, text, S_HELP_INDENT, "");
        text += cut + (text[cut] == ' ');
    }
    printf("%s\n", text);
}

static void s_help_table(const ctl_opt *t, const ctl_common *c)
{
    for (; t->name; t++) {
        char left[64], help[512];
        snprintf(left, sizeof left, "--%s%s%s", t->name, t->metavar ? " " : "",
                 t->metavar ? t->metavar : "");
        /* the defaults a program sets for the common options */
        if (c && t->id == O_PRESET)
            snprintf(help, sizeof help, "%s (default %s)", t->help, c->loop.preset);
        else if (c && t->id == O_DT)
            snprintf(help, sizeof help, "%s (default %g)", t->help, c->loop.dt);
        else if (c && t->id == O_DURATION)
            snprintf(help, sizeof help, "%s (default %g)", t->help, c->loop.duration);
        else
            snprintf(help, sizeof help, "%s", t->help);
        printf("  %-24s ", left);
        s_wrap(help);
    }
}

static void s_help(const ctl_prog *p, const ctl_common *c)
{
    printf("usage: %s %s\n\n%s\n\n%s options:\n", p->name, p->usage, p->about, p->name);
    s_help_table(p->opts, NULL);
    printf("\ncommon options:\n");
    s_help_table(s_common, c);
    printf("\nExit status: 0 the loop ran to its end (the summary says whether the goals were "
           "met),\n1 failed or interrupted (SIGINT, SIGTERM), 2 usage error.\n");
}

static size_t s_count(const ctl_opt *t)
{
    size_t n = 0;
    while (t[n].name)
        n++;
    return n;
}

static int s_usage(const ctl_prog *p, const char *msg)
{
    fprintf(stderr, "%s: %s\n(%s --help lists the options)\n", p->name, msg, p->name);
    return CTL_EXIT_USAGE;
}

int ctl_parse(const ctl_prog *p, ctl_common *c, int argc, char **argv)
{
    size_t np = s_count(p->opts), nc = s_count(s_common);
    struct option *lo = calloc(np + nc + 1, sizeof *lo);
    if (!lo)
        return s_usage(p, "out of memory");
    for (size_t i = 0; i < np + nc; i++) {
        const ctl_opt *o = i < np ? &p->opts[i] : &s_common[i - np];
        lo[i] = (struct option){o->name, o->metavar ? required_argument : no_argument, NULL, o->id};
    }
    char err[512] = "";
    int rc = CTL_EXIT_OK;
    opterr = 0;
    optind = 1;
    int id, idx = -1;
    while (rc == CTL_EXIT_OK && (id = getopt_long(argc, argv, ":h", lo, &idx)) != -1) {
        if (id == 'h' || id == O_HELP) {
            s_help(p, c);
            c->help = 1;
            break;
        }
        if (id == '?' || id == ':') {
            const char *bad = argv[optind - 1];
            snprintf(err, sizeof err, "%s: %s", bad,
                     id == ':' ? "needs an argument" : "unknown option");
            rc = s_usage(p, err);
            break;
        }
        int r = id >= O_SERVER ? s_common_opt(c, id, optarg, err, sizeof err)
                               : p->handle(p->self, id, optarg, err, sizeof err);
        if (r != 0)
            rc = s_usage(p, err);
    }
    if (rc == CTL_EXIT_OK && !c->help && optind < argc) {
        snprintf(err, sizeof err, "unexpected argument '%s'", argv[optind]);
        rc = s_usage(p, err);
    }
    free(lo);
    return rc;
}
