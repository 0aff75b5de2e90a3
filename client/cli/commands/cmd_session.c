/* cmd_session.c: the session commands of `lugre`: create, list, get, set, inputs, step, run,
 * reset, destroy, stats. Snapshots are in cmd_snapshot.c. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"

/* ---- create ----------------------------------------------------------------------------- */

/* The command line of create, as its table fills it. */
typedef struct s_create_args {
    const char *preset, *label;
    opt_list set;
    opt_solver sa;
    double realtime;
    uint64_t decimation, batch, ring, idle;
    int stream, shared, json;
} s_create_args;

/* The table, --help and every check before connecting, then the request's options in co;
 * -1 to go on, else the exit code. */
static int s_create_parse(s_create_args *a, lugre_create_opts *co, int argc, char **argv)
{
    opt_row opts[] = {
        OPT_MODEL_ROWS(&a->preset, &a->set, "paper-fig4"),
        OPT_SOLVER_ROWS(&a->sa, OPT_SOLVER_DT_DEFAULT),
        {ROW_STR("label", &a->label, "TEXT", "free-text label")},
        {ROW_DBL("realtime", &a->realtime, "FACTOR",
                 "advance on the server's clock at this real-time factor"),
         ROW_POSITIVE},
        {ROW_FLAG("stream", &a->stream, "publish the trace on the stream")},
        {ROW_UINT("decimation", &a->decimation, "N", "publish every N-th step"),
         ROW_RANGE(0, UINT32_MAX)},
        {ROW_UINT("batch", &a->batch, "N", "samples per stream message"), ROW_RANGE(0, UINT32_MAX)},
        {ROW_UINT("ring", &a->ring, "N", "trace samples kept for ReadTrace"),
         ROW_RANGE(0, UINT32_MAX)},
        {ROW_FLAG("shared", &a->shared, "let other controller keys drive it")},
        {ROW_UINT("idle", &a->idle, "S", "expire after this many seconds unused"),
         ROW_RANGE(0, UINT32_MAX)},
        {ROW_FLAG("json", &a->json, "print the session as JSON")},
        OPT_ROW_END};
    opt_spec spec = CLI_SPEC("lugre create", "", "Creates a session and prints its id.", 0, 0);
    char *pos[CLI_MAXPOS];
    int npos;
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    char err[512];
    if (rc < 0 && opt_model_check(a->preset, &a->set, NULL, err, sizeof err) != LUGRE_OK)
        rc = opt_usage(&spec, "%s", err);
    lugre_create_opts_init(co);
    opt_solver_to(&a->sa, &co->solver);
    co->preset = a->preset;
    co->set = a->set.v;
    co->n_set = a->set.n;
    co->label = a->label;
    co->mode = opt_given(opts, "realtime") ? LUGRE_MODE_REALTIME : LUGRE_MODE_LOCKSTEP;
    co->realtime_factor = a->realtime;
    co->stream = a->stream;
    co->decimation = (uint32_t)a->decimation;
    co->batch_samples = (uint32_t)a->batch;
    co->ring_capacity = (uint32_t)a->ring;
    co->shared = a->shared;
    co->idle_timeout_s = (uint32_t)a->idle;
    return rc;
}

int cmd_create(lugri_cli *cli, int argc, char **argv)
{
    s_create_args a = {0};
    lugre_create_opts co;
    int rc = s_create_parse(&a, &co, argc, argv);
    if (rc < 0 && (rc = cli_connect(cli, "create")) == CLI_EXIT_OK) {
        lugre_session_info info;
        int e = lugre_client_create(cli->client, &co, &info);
        if (e != LUGRE_OK)
            rc = cli_fail(cli, "create", "create", e);
        else
            cli_print_new_session(&info, a.json);
        if (e == LUGRE_OK && !a.stream && !a.ring) /* said now, not when a plot finds nothing */
            fprintf(stderr,
                    "lugre create: session %u keeps no trace: lugre trace and lugre plot need "
                    "--ring N or --stream\n",
                    (unsigned)info.id);
    }
    opt_list_free(&a.set);
    return rc;
}

/* ---- list, get -------------------------------------------------------------------------- */

int cmd_list(lugri_cli *cli, int argc, char **argv)
{
    int json = 0;
    opt_row opts[] = {{ROW_FLAG("json", &json, "print a JSON array")}, OPT_ROW_END};
    opt_spec spec = CLI_SPEC("lugre list", "", "Lists the sessions of the server.", 0, 0);
    int rc = cli_begin(cli, &spec, opts, argc, argv);
    if (rc >= 0)
        return rc;
    lugre_session_info *v = NULL;
    size_t n = 0;
    int e = lugre_client_list(cli->client, &v, &n);
    if (e != LUGRE_OK)
        return cli_fail(cli, "list", "list", e);
    if (json) {
        jw w;
        jw_init(&w, stdout);
        jw_arr(&w, NULL);
        for (size_t i = 0; i < n; i++)
            cli_jw_info(&w, NULL, &v[i]);
        jw_end(&w, ']');
    } else {
        printf("%-8s %-16s %-18s %-8s %12s %14s %s\n", "id", "label", "preset", "mode", "step", "t",
               "running");
        for (size_t i = 0; i < n; i++)
            printf("%-8u %-16s %-18s %-8s %12llu %14s %s\n", (unsigned)v[i].id, v[i].label,
                   v[i].preset, v[i].mode == LUGRE_MODE_REALTIME ? "realtime" : "lockstep",
                   (unsigned long long)v[i].step_index, NUM_STR(v[i].t),
                   v[i].running ? "yes" : "no");
    }
    free(v);
    return CLI_EXIT_OK;
}

/* The parameters of a model: a law by its name, the others as numbers. */
static void s_jw_params(jw *w, const lugre_model *m)
{
    size_t n = 0;
    const lugre_field *fields = lugre_fields(&n);
    jw_obj(w, "params");
    for (size_t i = 0; i < n; i++) {
        const lugre_field *fd = &fields[i];
        if (fd->kind != LUGRE_FIELD_PARAM)
            continue;
        double v = lugre_field_get(m, fd);
        if (fd->is_law)
            jw_str(w, fd->name, lugre_law_name((lugre_law_id)(int)v));
        else
            jw_num(w, fd->name, v);
    }
    jw_end(w, '}');
}

static void s_print_params(FILE *f, const lugre_model *m)
{
    size_t n = 0;
    const lugre_field *fields = lugre_fields(&n);
    const char *sep = "";
    for (size_t i = 0; i < n; i++) {
        const lugre_field *fd = &fields[i];
        if (fd->kind != LUGRE_FIELD_PARAM)
            continue;
        double v = lugre_field_get(m, fd);
        if (fd->is_law)
            fprintf(f, "%s%s=%s", sep, fd->name, lugre_law_name((lugre_law_id)(int)v));
        else
            fprintf(f, "%s%s=%s", sep, fd->name, NUM_STR(v));
        sep = " ";
    }
}

static void s_get_json(FILE *f, const lugre_session_detail *d)
{
    jw w;
    jw_init(&w, f);
    jw_obj(&w, NULL);
    cli_jw_info(&w, "info", &d->info);
    s_jw_params(&w, &d->model);
    jw_obj(&w, "inputs");
    jw_num(&w, "vp", d->inputs.vp);
    jw_num(&w, "u", d->inputs.u);
    jw_end(&w, '}');
    cli_jw_state(&w, "state", &d->state);
    jw_obj(&w, "outputs");
    jw_num(&w, "F", d->outputs.F);
    jw_num(&w, "spring", d->outputs.spring);
    jw_num(&w, "zdot", d->outputs.zdot);
    jw_num(&w, "accel", d->outputs.accel);
    jw_end(&w, '}');
    jw_obj(&w, "metrics");
    cli_jw_metrics(&w, &d->metrics);
    jw_end(&w, '}');
    jw_obj(&w, "solver");
    jw_str(&w, "method", lugre_method_name(d->solver.method));
    jw_num(&w, "dt", d->solver.dt);
    jw_end(&w, '}');
    const lugre_counters *c = &d->counters;
    jw_obj(&w, "counters");
    jw_u64(&w, "steps", c->steps);
    jw_u64(&w, "requests", c->requests);
    jw_u64(&w, "errors", c->errors);
    jw_i64(&w, "solver_steps", c->solver_steps);
    jw_i64(&w, "rhs_evals", c->rhs_evals);
    jw_i64(&w, "jac_evals", c->jac_evals);
    jw_u64(&w, "samples_published", c->samples_published);
    jw_u64(&w, "next_seq", c->next_seq);
    jw_u64(&w, "deadline_misses", c->deadline_misses);
    jw_end(&w, '}');
    jw_end(&w, '}');
}

static void s_get_text(FILE *f, const lugre_session_detail *d)
{
    const lugre_session_info *i = &d->info;
    fprintf(f, "session   %u \"%s\" preset %s, %s, method %s, dt %s\n", (unsigned)i->id, i->label,
            i->preset, i->mode == LUGRE_MODE_REALTIME ? "realtime" : "lockstep",
            lugre_method_name(d->solver.method), NUM_STR(d->solver.dt));
    fprintf(f, "step      %llu  t %s  config_version %u%s\n", (unsigned long long)i->step_index,
            NUM_STR(i->t), (unsigned)i->config_version, i->running ? "  running" : "");
    if (i->state_unsaved)
        fputs("durable   no: the state dir refused its last write (a restart brings back an "
              "older state, or nothing)\n",
              f);
    fprintf(f, "state     x=%s l=%s v=%s z=%s\n", NUM_STR(d->state.x), NUM_STR(d->state.l),
            NUM_STR(d->state.v), NUM_STR(d->state.z));
    fprintf(f, "outputs   F=%s spring=%s\n", NUM_STR(d->outputs.F), NUM_STR(d->outputs.spring));
    fprintf(f, "inputs    vp=%s u=%s\n", NUM_STR(d->inputs.vp), NUM_STR(d->inputs.u));
    fputs("params    ", f);
    s_print_params(f, &d->model);
    fputc('\n', f);
    double mv[CLI_N_METRICS];
    cli_metric_values(&d->metrics, mv);
    fputs("metrics  ", f);
    for (int k = 0; k < CLI_N_METRICS; k++)
        fprintf(f, " %s=%s", cli_metric_names()[k], NUM_STR(mv[k]));
    fputc('\n', f);
    const lugre_counters *c = &d->counters;
    fprintf(f,
            "counters  steps=%llu requests=%llu errors=%llu solver_steps=%lld next_seq=%llu "
            "deadline_misses=%llu\n",
            (unsigned long long)c->steps, (unsigned long long)c->requests,
            (unsigned long long)c->errors, (long long)c->solver_steps,
            (unsigned long long)c->next_seq, (unsigned long long)c->deadline_misses);
}

int cmd_get(lugri_cli *cli, int argc, char **argv)
{
    int json = 0;
    opt_row opts[] = {{ROW_FLAG("json", &json, "print JSON")}, OPT_ROW_END};
    opt_spec spec =
        CLI_SPEC("lugre get", "ID",
                 "Shows a session: parameters, inputs, state, outputs, metrics, counters.", 1, 1);
    uint32_t id = 0;
    int rc = cli_begin_session(cli, &spec, opts, argc, argv, &id);
    if (rc >= 0)
        return rc;
    lugre_session_detail d;
    int e = lugre_client_get(cli->client, id, &d);
    if (e != LUGRE_OK)
        return cli_fail(cli, "get", "get", e);
    if (json)
        s_get_json(stdout, &d);
    else
        s_get_text(stdout, &d);
    return CLI_EXIT_OK;
}

/* ---- set, inputs ------------------------------------------------------------------------ */

int cmd_set(lugri_cli *cli, int argc, char **argv)
{
    opt_row opts[] = {OPT_ROW_END};
    opt_spec spec =
        CLI_SPEC("lugre set", "ID NAME=VALUE...",
                 "Changes parameters of a session, all or none, from its next step on.", 2, -1);
    char *pos[CLI_MAXPOS];
    int npos;
    uint32_t id = 0;
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    if (rc < 0)
        rc = cli_session_arg(&spec, pos[0], &id);
    /* Names, numbers and single ranges are checked here; relations (Fs >= Fc) need the
     * session's parameters and are the server's to check. */
    for (int i = 1; rc < 0 && i < npos; i++) {
        lugre_model m;
        char err[256];
        /* an input is set with its own command: named with this session and this value */
        const char *eq = strchr(pos[i], '=');
        char name[32];
        snprintf(name, sizeof name, "%.*s", eq ? (int)(eq - pos[i]) : 0, pos[i]);
        const lugre_field *f = eq ? lugre_field_find(name) : NULL;
        if (f && f->kind == LUGRE_FIELD_INPUT) {
            fprintf(stderr,
                    "lugre set: %s is an input, not a parameter: use lugre inputs %u --%s %s\n",
                    f->name, (unsigned)id, f->name, eq + 1);
            return CLI_EXIT_USAGE;
        }
        lugre_model_default(&m);
        if (opt_model_set(&m, NULL, pos[i], err, sizeof err) != LUGRE_OK)
            rc = opt_usage(&spec, "%s", err);
    }
    if (rc >= 0)
        return rc;
    if ((rc = cli_connect(cli, "set")) != CLI_EXIT_OK)
        return rc;
    uint32_t version = 0;
    uint64_t eff = 0;
    int e = lugre_client_configure(cli->client, id, (const char *const *)(pos + 1),
                                   (size_t)(npos - 1), &version, &eff);
    if (e != LUGRE_OK)
        return cli_fail(cli, "set", "configure", e);
    printf("config_version %u effective_step %llu\n", (unsigned)version, (unsigned long long)eff);
    return CLI_EXIT_OK;
}

/* Fills the inputs not given on the command line from the session. */
static int s_inputs(lugri_cli *cli, const char *cmd, uint32_t id, const opt_row *opts,
                    lugre_inputs *in)
{
    int has_vp = opt_given(opts, "vp"), has_u = opt_given(opts, "u");
    if (has_vp && has_u)
        return CLI_EXIT_OK;
    lugre_session_detail d;
    int e = lugre_client_get(cli->client, id, &d);
    if (e != LUGRE_OK)
        return cli_fail(cli, cmd, "get", e);
    if (!has_vp)
        in->vp = d.inputs.vp;
    if (!has_u)
        in->u = d.inputs.u;
    return CLI_EXIT_OK;
}

int cmd_inputs(lugri_cli *cli, int argc, char **argv)
{
    lugre_inputs in = {0, 0};
    opt_row opts[] = {{ROW_DBL("vp", &in.vp, "V", "pulling velocity [m/s]")},
                      {ROW_DBL("u", &in.u, "F", "external force [N]")},
                      OPT_ROW_END};
    opt_spec spec =
        CLI_SPEC("lugre inputs", "ID",
                 "Sets the inputs of a session from its next step on; an input not given "
                 "keeps its value.",
                 1, 1);
    uint32_t id = 0;
    int rc = cli_parse_session_cmd(&spec, opts, argc, argv, &id);
    if (rc < 0 && !opt_given(opts, "vp") && !opt_given(opts, "u"))
        rc = opt_usage(&spec, "give --vp and/or --u");
    if (rc >= 0)
        return rc;
    if ((rc = cli_connect(cli, "inputs")) != CLI_EXIT_OK)
        return rc;
    /* one request: the daemon keeps the input not given */
    int has_vp = opt_given(opts, "vp"), has_u = opt_given(opts, "u");
    uint64_t eff = 0;
    int e = lugre_client_update_inputs(cli->client, id, has_vp ? &in.vp : NULL,
                                       has_u ? &in.u : NULL, &eff);
    if (e != LUGRE_OK)
        return cli_fail(cli, "inputs", "set inputs", e);
    printf("effective_step %llu\n", (unsigned long long)eff);
    return CLI_EXIT_OK;
}

/* ---- step, run, reset ------------------------------------------------------------------- */

static const char *s_event_name(lugre_event_kind k)
{
    switch (k) {
    case LUGRE_EV_SLIP:
        return "slip";
    case LUGRE_EV_STICK:
        return "stick";
    default:
        return "reversal";
    }
}

static void s_step_json(FILE *f, const lugre_step_result *r)
{
    jw w;
    jw_init(&w, f);
    jw_obj(&w, NULL);
    jw_u64(&w, "step_index", r->step_index);
    jw_num(&w, "t", r->t);
    cli_jw_state(&w, "state", &r->state);
    jw_num(&w, "F", r->outputs.F);
    jw_arr(&w, "events");
    for (size_t i = 0; i < r->n_events; i++) {
        jw_obj(&w, NULL);
        jw_num(&w, "t", r->events[i].ev.t);
        jw_str(&w, "kind", s_event_name(r->events[i].ev.kind));
        jw_i64(&w, "direction", r->events[i].ev.direction);
        jw_u64(&w, "step_index", r->events[i].step_index);
        jw_end(&w, '}');
    }
    jw_end(&w, ']');
    jw_u64(&w, "events_dropped", r->events_dropped);
    jw_obj(&w, "metrics");
    cli_jw_metrics(&w, &r->metrics);
    jw_end(&w, '}');
    jw_end(&w, '}');
}

static void s_step_text(FILE *f, const lugre_step_result *r)
{
    fprintf(f, "step %llu t %s x %s l %s v %s z %s F %s\n", (unsigned long long)r->step_index,
            NUM_STR(r->t), NUM_STR(r->state.x), NUM_STR(r->state.l), NUM_STR(r->state.v),
            NUM_STR(r->state.z), NUM_STR(r->outputs.F));
    for (size_t i = 0; i < r->n_events; i++)
        fprintf(f, "event %s t %s step %llu\n", s_event_name(r->events[i].ev.kind),
                NUM_STR(r->events[i].ev.t), (unsigned long long)r->events[i].step_index);
}

int cmd_step(lugri_cli *cli, int argc, char **argv)
{
    uint64_t count = 1, expect = 0;
    lugre_inputs in = {0, 0};
    int json = 0;
    opt_row opts[] = {
        {ROW_UINT("count", &count, "N", "steps to take"), ROW_DEF("1"),
         ROW_FLAGS(OPT_BOUNDED | OPT_SHOW_DEF), .min = 1, .max = UINT32_MAX},
        {ROW_UINT("expect", &expect, "K",
                  "the step index the session must be at (default: its current one)")},
        {ROW_DBL("vp", &in.vp, "V", "pulling velocity from the first of these steps")},
        {ROW_DBL("u", &in.u, "F", "external force from the first of these steps")},
        {ROW_FLAG("json", &json, "print JSON")},
        OPT_ROW_END};
    opt_spec spec =
        CLI_SPEC("lugre step", "ID",
                 "Advances a session by --count steps of dt and prints the state.", 1, 1);
    uint32_t id = 0;
    int rc = cli_parse_session_cmd(&spec, opts, argc, argv, &id);
    if (rc >= 0)
        return rc;
    if ((rc = cli_connect(cli, "step")) != CLI_EXIT_OK)
        return rc;
    int set_in = opt_given(opts, "vp") || opt_given(opts, "u");
    if (set_in && (rc = s_inputs(cli, "step", id, opts, &in)) != CLI_EXIT_OK)
        return rc;
    if (!opt_given(opts, "expect")) {
        lugre_session_detail d;
        int e = lugre_client_get(cli->client, id, &d);
        if (e != LUGRE_OK)
            return cli_fail(cli, "step", "get", e);
        expect = d.info.step_index;
    }
    lugre_step_event events[64];
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    r.events = events;
    r.events_cap = sizeof events / sizeof events[0];
    int e = lugre_client_step(cli->client, id, expect, (uint32_t)count, set_in ? &in : NULL, &r);
    const lugre_client_error *le = lugre_client_last_error(cli->client);
    if (e == LUGRE_ESTATE && strcmp(le->field, "expected_step") == 0 &&
        le->current_step != expect) {
        fprintf(stderr, "lugre step: the session is at step %llu, not %llu\n",
                (unsigned long long)lugre_client_last_error(cli->client)->current_step,
                (unsigned long long)expect);
        return CLI_EXIT_FAIL;
    }
    if (e != LUGRE_OK)
        return cli_fail(cli, "step", "step", e);
    if (json)
        s_step_json(stdout, &r);
    else
        s_step_text(stdout, &r);
    return CLI_EXIT_OK;
}

/* Steps of dt a lockstep run without --until is given: the server's bound is 9e15. */
#define S_OPEN_STEPS 8e15

/* `lugre run ID` without --until: the server advances the session with no end in sight (a
 * real-time one with until 0, a lockstep one to a target it never reaches) while this waits;
 * Ctrl-C (or SIGTERM) stops the run and says where the session is. Exit 0 then, or when the
 * run was stopped otherwise (`run --stop`, a Reset, a solver failure). */
static int s_run_open(lugri_cli *cli, uint32_t id)
{
    lugre_session_detail d;
    int e = lugre_client_get(cli->client, id, &d);
    if (e != LUGRE_OK)
        return cli_fail(cli, "run", "get", e);
    cli_interrupt_on();
    int rt = d.info.mode == LUGRE_MODE_REALTIME;
    e = lugre_client_run(cli->client, id, rt ? 0.0 : S_OPEN_STEPS * d.info.dt, NULL, NULL);
    if (e != LUGRE_OK)
        return cli_fail(cli, "run", "run", e);
    fprintf(stderr, "lugre run: session %u runs from t %s with no end: Ctrl-C stops it\n",
            (unsigned)id, NUM_STR(d.info.t));
    while (!cli_interrupted()) {
        nanosleep(&(struct timespec){0, 100 * 1000 * 1000}, NULL); /* a signal ends it early */
        if (cli_interrupted())
            break;
        if ((e = lugre_client_get(cli->client, id, &d)) != LUGRE_OK)
            return cli_fail(cli, "run", "get", e);
        if (!d.info.running) {
            printf("session %u stopped (not by this command) at step %llu t %s\n", (unsigned)id,
                   (unsigned long long)d.info.step_index, NUM_STR(d.info.t));
            return CLI_EXIT_OK;
        }
    }
    if ((e = lugre_client_run_stop(cli->client, id)) != LUGRE_OK ||
        (e = lugre_client_get(cli->client, id, &d)) != LUGRE_OK)
        return cli_fail(cli, "run", "stop", e);
    printf("session %u stopped at step %llu t %s\n", (unsigned)id,
           (unsigned long long)d.info.step_index, NUM_STR(d.info.t));
    return CLI_EXIT_OK;
}

int cmd_run(lugri_cli *cli, int argc, char **argv)
{
    double until = 0;
    int stop = 0;
    opt_row opts[] = {{ROW_DBL("until", &until, "T", "simulated time to reach [s]"), ROW_POSITIVE},
                      {ROW_FLAG("stop", &stop, "stop a run (pause a real-time session)")},
                      OPT_ROW_END};
    opt_spec spec = CLI_SPEC("lugre run", "ID",
                             "Lets the server advance a session to --until in the background, "
                             "streaming as it goes, and returns; --stop stops it. Without "
                             "--until it runs open-ended while this command waits: Ctrl-C stops "
                             "the run and prints the step and t the session is at.",
                             1, 1);
    uint32_t id = 0;
    int rc = cli_parse_session_cmd(&spec, opts, argc, argv, &id);
    if (rc < 0 && opt_given(opts, "until") && stop)
        rc = opt_usage(&spec, "give --until T or --stop, not both");
    if (rc >= 0)
        return rc;
    if ((rc = cli_connect(cli, "run")) != CLI_EXIT_OK)
        return rc;
    if (!stop && !opt_given(opts, "until"))
        return s_run_open(cli, id);
    if (stop) {
        int e = lugre_client_run_stop(cli->client, id);
        return e == LUGRE_OK ? CLI_EXIT_OK : cli_fail(cli, "run", "stop", e);
    }
    uint64_t target = 0;
    double tt = 0;
    int e = lugre_client_run(cli->client, id, until, &target, &tt);
    if (e != LUGRE_OK)
        return cli_fail(cli, "run", "run", e);
    printf("target_step %llu target_t %s\n", (unsigned long long)target, NUM_STR(tt));
    return CLI_EXIT_OK;
}

/* reset and destroy: one session id, nothing else. */
static int s_simple(lugri_cli *cli, int argc, char **argv, const char *name, const char *summary,
                    int destroy)
{
    opt_row opts[] = {OPT_ROW_END};
    char full[32];
    snprintf(full, sizeof full, "lugre %s", name);
    opt_spec spec = CLI_SPEC(full, "ID", summary, 1, 1);
    uint32_t id = 0;
    int rc = cli_begin_session(cli, &spec, opts, argc, argv, &id);
    if (rc >= 0)
        return rc;
    int e = destroy ? lugre_client_destroy_session(cli->client, id)
                    : lugre_client_reset(cli->client, id, NULL);
    return e == LUGRE_OK ? CLI_EXIT_OK : cli_fail(cli, name, name, e);
}

int cmd_reset(lugri_cli *cli, int argc, char **argv)
{
    return s_simple(cli, argc, argv, "reset",
                    "Puts a session back to step 0 at t = 0: the state to its initial values "
                    "(the parameters x0, l0, v0, z0), the inputs vp and u to the model's (the "
                    "preset's, with the --set of create and later 'lugre set' changes; what "
                    "'lugre inputs' or 'step --vp/--u' set is dropped) and the metrics start "
                    "over. Parameters and solver stay; a run to a time (lugre run --until) "
                    "stops, a real-time session goes on from t = 0.",
                    0);
}

int cmd_destroy(lugri_cli *cli, int argc, char **argv)
{
    return s_simple(cli, argc, argv, "destroy", "Destroys a session; its id is never reused.", 1);
}

/* ---- stats ------------------------------------------------------------------------------ */

static void s_stats_json(const lugri_cli *cli, const lugre_stats *s)
{
    const lugre_limits *l = &cli->hello.limits;
    jw w;
    jw_init(&w, stdout);
    jw_obj(&w, NULL);
    jw_str(&w, "server", cli->hello.server);
    jw_u64(&w, "sessions", s->sessions);
    jw_u64(&w, "requests", s->requests);
    jw_u64(&w, "steps", s->steps);
    jw_u64(&w, "errors", s->errors);
    jw_num(&w, "uptime_s", s->uptime_s);
    jw_u64(&w, "samples_published", s->samples_published);
    jw_u64(&w, "sessions_created", s->sessions_created);
    jw_u64(&w, "sessions_expired", s->sessions_expired);
    jw_u64(&w, "bytes_in", s->bytes_in);
    jw_u64(&w, "bytes_out", s->bytes_out);
    jw_u64(&w, "retries_replayed", s->retries_replayed);
    jw_u64(&w, "state_write_errors", s->state_write_errors);
    jw_u64(&w, "memory_limit_bytes", s->memory_limit_bytes);
    jw_u64(&w, "memory_used_bytes", s->memory_used_bytes);
    jw_u64(&w, "memory_largest_client_bytes", s->memory_largest_client_bytes);
    jw_u64(&w, "memory_limit_per_client_bytes", s->memory_limit_per_client_bytes);
    jw_u64(&w, "memory_daemon_bytes", s->memory_daemon_bytes);
    jw_u64(&w, "memory_stream_bytes", s->memory_stream_bytes);
    jw_u64(&w, "state_unsaved_sessions", s->state_unsaved_sessions);
    jw_obj(&w, "limits");
    jw_u64(&w, "max_message_bytes", l->max_message_bytes);
    jw_u64(&w, "max_sessions", l->max_sessions);
    jw_u64(&w, "max_sessions_per_client", l->max_sessions_per_client);
    jw_u64(&w, "max_steps_per_request", l->max_steps_per_request);
    jw_u64(&w, "max_samples_per_batch", l->max_samples_per_batch);
    jw_u64(&w, "default_ring_capacity", l->default_ring_capacity);
    jw_u64(&w, "max_ring_capacity", l->max_ring_capacity);
    jw_end(&w, '}');
    jw_obj(&w, "connections");
    jw_u64(&w, "accepted", s->connections_accepted);
    jw_u64(&w, "fd_limit_reached_s", s->fd_limit_reached);
    jw_u64(&w, "handshake_failures", s->handshake_failures);
    jw_u64(&w, "closed", s->connections_closed);
    jw_u64(&w, "open", s->connections_open);
    jw_u64(&w, "fds_open", s->fds_open);
    jw_u64(&w, "fd_limit", s->fd_limit);
    jw_end(&w, '}');
    jw_end(&w, '}');
}

/* The counters of the daemon's work: sessions, requests, steps, durability, traffic. */
static void s_stats_work(const lugri_cli *cli, const lugre_stats *s)
{
    printf("server             %s (protocol %u.%u)\n", cli->hello.server,
           (unsigned)cli->hello.major, (unsigned)cli->hello.minor);
    printf("uptime             %.3f s\n", s->uptime_s);
    printf("sessions           %u (created %llu, expired %llu)\n", (unsigned)s->sessions,
           (unsigned long long)s->sessions_created, (unsigned long long)s->sessions_expired);
    printf("requests           %llu (errors %llu, retries answered again %llu)\n",
           (unsigned long long)s->requests, (unsigned long long)s->errors,
           (unsigned long long)s->retries_replayed);
    printf("steps              %llu\n", (unsigned long long)s->steps);
    if (s->state_write_errors)
        printf("state write errors %llu (files the disk refused; each retried)\n",
               (unsigned long long)s->state_write_errors);
    if (s->state_unsaved_sessions)
        printf("not durable        %u session%s (the state dir refused the last write; "
               "`lugre get ID` says which)\n",
               (unsigned)s->state_unsaved_sessions, s->state_unsaved_sessions == 1 ? "" : "s");
    printf("samples published  %llu\n", (unsigned long long)s->samples_published);
    printf("bytes in / out     %llu / %llu\n", (unsigned long long)s->bytes_in,
           (unsigned long long)s->bytes_out);
}

/* Connections, descriptors, memory and the limits a client meets. */
static void s_stats_limits(const lugri_cli *cli, const lugre_stats *s)
{
    const lugre_limits *l = &cli->hello.limits;
    printf("connections        %u open (accepted %llu, closed %llu, failed handshakes %llu)\n",
           (unsigned)s->connections_open, (unsigned long long)s->connections_accepted,
           (unsigned long long)s->connections_closed, (unsigned long long)s->handshake_failures);
    printf("descriptors        %u open, limit %llu", (unsigned)s->fds_open,
           (unsigned long long)s->fd_limit);
    if (s->fd_limit_reached)
        printf(" (all taken for %llu s: new connections refused then)",
               (unsigned long long)s->fd_limit_reached);
    printf("\n");
    char total[48] = "no limit", per[48] = "no limit";
    if (s->memory_limit_bytes)
        snprintf(total, sizeof total, "%.1f MiB", s->memory_limit_bytes / 1048576.0);
    if (s->memory_limit_per_client_bytes)
        snprintf(per, sizeof per, "%.1f MiB", s->memory_limit_per_client_bytes / 1048576.0);
    printf("memory budget      %.1f MiB used of %s (the largest client %.1f MiB of %s; the "
           "daemon's own buffers %.1f MiB, of which the stream's subscribers %.1f MiB)\n",
           s->memory_used_bytes / 1048576.0, total, s->memory_largest_client_bytes / 1048576.0, per,
           s->memory_daemon_bytes / 1048576.0, s->memory_stream_bytes / 1048576.0);
    printf("limits             steps/request %u, samples/batch %u, sessions %u (%u per "
           "client), message %u bytes, ring %u (max %u)\n",
           l->max_steps_per_request, l->max_samples_per_batch, l->max_sessions,
           l->max_sessions_per_client, l->max_message_bytes, l->default_ring_capacity,
           l->max_ring_capacity);
}

int cmd_stats(lugri_cli *cli, int argc, char **argv)
{
    int json = 0;
    opt_row opts[] = {{ROW_FLAG("json", &json, "print JSON")}, OPT_ROW_END};
    opt_spec spec = CLI_SPEC("lugre stats", "", "Prints the server's counters and limits.", 0, 0);
    int rc = cli_begin(cli, &spec, opts, argc, argv);
    if (rc >= 0)
        return rc;
    lugre_stats s;
    int e = lugre_client_stats(cli->client, &s);
    if (e != LUGRE_OK)
        return cli_fail(cli, "stats", "stats", e);
    if (json) {
        s_stats_json(cli, &s);
    } else {
        s_stats_work(cli, &s);
        s_stats_limits(cli, &s);
    }
    return CLI_EXIT_OK;
}
