/* mex_client.c: the commands of lugre.Client, one per call of liblugre-client. Arguments come
 * checked from the classdef (names, defaults); what a user can still get wrong (types, ranges)
 * is checked here and raised as lugre:INVALID_ARGUMENT before anything is sent. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mex_cmds.h"

#define S_EVENTS_CAP 256 /* events of one Step kept (the rest counted in events_dropped) */

static void s_nargs(int nrhs, int min, int max, const char *cmd)
{
    if (nrhs < min || nrhs > max)
        lugri_mex_fail("INVALID_ARGUMENT", "%s: %d arguments, want %d to %d", cmd, nrhs, min, max);
}

static lugre_client *s_client(const mxArray *a)
{
    return lugri_mex_handle_get(a, LUGRI_MEX_CLIENT);
}

static uint32_t s_sid(const mxArray *a)
{
    return (uint32_t)lugri_mex_uint(a, "session id", UINT32_MAX);
}

/* An option of the struct o: its value, or def when it is not there or []. */
static double s_opt_num(const mxArray *o, const char *name, double def)
{
    const mxArray *v = lugri_mex_field(o, name);
    return v && !mxIsEmpty(v) ? lugri_mex_double(v, name) : def;
}

static uint64_t s_opt_uint(const mxArray *o, const char *name, uint64_t max)
{
    const mxArray *v = lugri_mex_field(o, name);
    return v && !mxIsEmpty(v) ? lugri_mex_uint(v, name, max) : 0;
}

/* A whole-number option of at most INT32_MAX, or def when it is not there or []. */
static int s_opt_int(const mxArray *o, const char *name, int def)
{
    const mxArray *v = lugri_mex_field(o, name);
    return v && !mxIsEmpty(v) ? (int)lugri_mex_uint(v, name, INT32_MAX) : def;
}

static char *s_opt_str(const mxArray *o, const char *name)
{
    return lugri_mex_string(lugri_mex_field(o, name), name);
}

void lugri_mex_client_destroy(void *c)
{
    lugre_client *cl = c;
    lugre_client_destroy(&cl);
}

lugre_client *lugri_mex_connect(const char *endpoint, const mxArray *o)
{
    lugre_client_opts co;
    lugre_client_opts_default(&co);
    co.timeout_ms = s_opt_int(o, "timeout_ms", co.timeout_ms);
    co.retries = s_opt_int(o, "retries", co.retries);
    co.first_timeout_ms = s_opt_int(o, "first_timeout_ms", 0);
    co.first_retries = s_opt_int(o, "first_retries", 0);
    if (co.timeout_ms <= 0)
        lugri_mex_fail("INVALID_ARGUMENT", "timeout_ms must be > 0");
    char *name = s_opt_str(o, "name");
    co.name = *name ? name : "lugre.Client (MEX)";
    char *server_key = s_opt_str(o, "server_key"), *key = s_opt_str(o, "key");
    /* as the C tools: what is not given comes from LUGRE_SERVER_KEY and LUGRE_KEY */
    lugre_client_keys keys;
    char err[300];
    int rc = lugre_client_keys_load(&keys, server_key, key, err, sizeof err);
    if (rc != LUGRE_OK)
        lugri_mex_fail(lugri_mex_code_name(rc, 0), "CURVE keys: %s", err);
    lugre_client_keys_apply(&keys, &co);
    lugre_client *c = NULL;
    rc = lugre_client_new(&c, endpoint, &co);
    lugre_client_keys_clear(&keys); /* the client keeps its own copy */
    if (rc != LUGRE_OK)
        lugri_mex_fail(lugri_mex_code_name(rc, 0), "%s: %s", endpoint,
                       rc == LUGRE_EINVAL ? "not a ZeroMQ endpoint (e.g. tcp://127.0.0.1:5555)"
                                          : lugre_strerror(rc));
    return c;
}

/* lugre_mex('client_new', endpoint, opts) -> handle */
void lugri_mex_cmd_client_new(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 1, 2, "client_new");
    char *endpoint = lugri_mex_string(prhs[0], "endpoint");
    lugre_client *c = lugri_mex_connect(endpoint, nrhs > 1 ? prhs[1] : NULL);
    uint32_t id = lugri_mex_handle_add(LUGRI_MEX_CLIENT, c, lugri_mex_client_destroy);
    plhs[0] = mxCreateDoubleScalar(id);
}

/* lugre_mex('client_close', h) -> true when it was open */
void lugri_mex_cmd_client_close(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 1, 1, "client_close");
    plhs[0] = mxCreateLogicalScalar(lugri_mex_handle_remove(prhs[0], LUGRI_MEX_CLIENT) != 0);
}

static mxArray *s_limits(const lugre_limits *l)
{
    static const char *const names[] = {"max_message_bytes",       "max_sessions",
                                        "max_sessions_per_client", "max_steps_per_request",
                                        "max_samples_per_batch",   "default_ring_capacity",
                                        "max_ring_capacity"};
    const double v[] = {l->max_message_bytes,       l->max_sessions,
                        l->max_sessions_per_client, l->max_steps_per_request,
                        l->max_samples_per_batch,   l->default_ring_capacity,
                        l->max_ring_capacity};
    mxArray *s = lugri_mex_struct(names, 7);
    for (int i = 0; i < 7; i++)
        mxSetField(s, 0, names[i], mxCreateDoubleScalar(v[i]));
    return s;
}

/* lugre_mex('hello', h) -> struct */
void lugri_mex_cmd_hello(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 1, 1, "hello");
    lugre_client *c = s_client(prhs[0]);
    lugre_hello_info h;
    int rc = lugre_client_hello(c, &h);
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "hello", rc);
    static const char *const names[] = {"major", "minor", "server", "stream_endpoint", "limits"};
    mxArray *s = lugri_mex_struct(names, 5);
    lugri_mex_set_num(s, "major", h.major);
    lugri_mex_set_num(s, "minor", h.minor);
    lugri_mex_set_str(s, "server", h.server);
    lugri_mex_set_str(s, "stream_endpoint", h.stream_endpoint);
    lugri_mex_set(s, "limits", s_limits(&h.limits));
    plhs[0] = s;
}

/* lugre_mex('create', h, preset, params, opts) -> info */
void lugri_mex_cmd_create(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 1, 4, "create");
    lugre_client *c = s_client(prhs[0]);
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.preset = lugri_mex_string(nrhs > 1 ? prhs[1] : NULL, "preset");
    co.set = lugri_mex_params(nrhs > 2 ? prhs[2] : NULL, "params", &co.n_set);
    const mxArray *o = nrhs > 3 ? prhs[3] : NULL;
    char *method = s_opt_str(o, "method");
    if (*method && lugre_method_from_name(method, &co.solver.method) != LUGRE_OK)
        lugri_mex_fail("INVALID_ARGUMENT",
                       "create: method '%s': not a method (bdf, dopri5, dirk, "
                       "rk4)",
                       method);
    co.solver.dt = s_opt_num(o, "dt", 0);
    co.solver.rtol = s_opt_num(o, "rtol", 0);
    co.solver.atol = s_opt_num(o, "atol", 0);
    co.solver.max_step = s_opt_num(o, "max_step", 0);
    co.solver.fixed_step = s_opt_num(o, "fixed_step", 0);
    co.solver.max_internal_steps = (long)s_opt_uint(o, "max_internal_steps", INT32_MAX);
    char *mode = s_opt_str(o, "mode");
    if (*mode && strcmp(mode, "lockstep") && strcmp(mode, "realtime"))
        lugri_mex_fail("INVALID_ARGUMENT", "create: mode '%s': want 'lockstep' or 'realtime'",
                       mode);
    co.mode = !strcmp(mode, "realtime") ? LUGRE_MODE_REALTIME : LUGRE_MODE_LOCKSTEP;
    co.realtime_factor = s_opt_num(o, "realtime_factor", 0);
    co.stream = s_opt_num(o, "stream", 0) != 0;
    co.decimation = (uint32_t)s_opt_uint(o, "decimation", UINT32_MAX);
    co.batch_samples = (uint32_t)s_opt_uint(o, "batch_samples", UINT32_MAX);
    co.ring_capacity = (uint32_t)s_opt_uint(o, "ring_capacity", UINT32_MAX);
    co.label = s_opt_str(o, "label");
    co.shared = s_opt_num(o, "shared", 0) != 0;
    co.idle_timeout_s = (uint32_t)s_opt_uint(o, "idle_timeout_s", UINT32_MAX);
    lugre_session_info info;
    int rc = lugre_client_create(c, &co, &info);
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "create", rc);
    plhs[0] = lugri_mex_info(&info);
}

/* lugre_mex('step', h, id, expected_step, count[, vp, u]) -> struct */
void lugri_mex_cmd_step(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    if (nrhs != 4 && nrhs != 6)
        lugri_mex_fail("INVALID_ARGUMENT", "step: want (id, expected_step, count[, vp, u])");
    lugre_client *c = s_client(prhs[0]);
    uint32_t sid = s_sid(prhs[1]);
    uint64_t expected = lugri_mex_uint(prhs[2], "expected_step", UINT64_MAX);
    uint32_t count = (uint32_t)lugri_mex_uint(prhs[3], "count", UINT32_MAX);
    lugre_inputs in, *inp = NULL;
    if (nrhs == 6) {
        in.vp = lugri_mex_double(prhs[4], "vp");
        in.u = lugri_mex_double(prhs[5], "u");
        inp = &in;
    }
    lugre_step_event ev[S_EVENTS_CAP];
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    r.events = ev;
    r.events_cap = S_EVENTS_CAP;
    int rc = lugre_client_step(c, sid, expected, count, inp, &r);
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "step", rc);
    static const char *const names[] = {"step_index",
                                        "t",
                                        "x",
                                        "v",
                                        "z",
                                        "l",
                                        "F",
                                        "vp",
                                        "u",
                                        "spring",
                                        "zdot",
                                        "accel",
                                        "config_version",
                                        "events",
                                        "events_dropped",
                                        "metrics"};
    mxArray *s = lugri_mex_struct(names, (int)(sizeof names / sizeof names[0]));
    const double v[] = {(double)r.step_index,
                        r.t,
                        r.state.x,
                        r.state.v,
                        r.state.z,
                        r.state.l,
                        r.outputs.F,
                        r.inputs.vp,
                        r.inputs.u,
                        r.outputs.spring,
                        r.outputs.zdot,
                        r.outputs.accel,
                        r.config_version};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++)
        mxSetField(s, 0, names[i], mxCreateDoubleScalar(v[i]));
    mxSetField(s, 0, "events", lugri_mex_events(ev, r.n_events));
    mxSetField(s, 0, "events_dropped", mxCreateDoubleScalar((double)r.events_dropped));
    mxSetField(s, 0, "metrics", lugri_mex_metrics(&r.metrics));
    plhs[0] = s;
}

/* lugre_mex('configure', h, id, params) -> struct config_version, effective_step */
void lugri_mex_cmd_configure(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 3, 3, "configure");
    lugre_client *c = s_client(prhs[0]);
    uint32_t sid = s_sid(prhs[1]);
    size_t n;
    const char **set = lugri_mex_params(prhs[2], "params", &n);
    if (n == 0)
        lugri_mex_fail("INVALID_ARGUMENT", "configure: no parameter given");
    uint32_t version = 0;
    uint64_t effective = 0;
    int rc = lugre_client_configure(c, sid, set, n, &version, &effective);
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "configure", rc);
    static const char *const names[] = {"config_version", "effective_step"};
    mxArray *s = lugri_mex_struct(names, 2);
    lugri_mex_set_num(s, "config_version", version);
    lugri_mex_set_num(s, "effective_step", (double)effective);
    plhs[0] = s;
}

/* lugre_mex('set_inputs', h, id, vp, u) -> effective_step */
void lugri_mex_cmd_set_inputs(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 4, 4, "set_inputs");
    lugre_client *c = s_client(prhs[0]);
    uint32_t sid = s_sid(prhs[1]);
    lugre_inputs in = {.vp = lugri_mex_double(prhs[2], "vp"), .u = lugri_mex_double(prhs[3], "u")};
    uint64_t effective = 0;
    int rc = lugre_client_set_inputs(c, sid, &in, &effective);
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "set_inputs", rc);
    plhs[0] = mxCreateDoubleScalar((double)effective);
}

/* Every field of the parameter table (parameters, initial inputs, initial state), the law by
 * its name. */
static mxArray *s_params_struct(const lugre_model *m)
{
    size_t n;
    const lugre_field *f = lugre_fields(&n);
    mxArray *s = mxCreateStructMatrix(1, 1, 0, NULL);
    for (size_t i = 0; i < n; i++) {
        double v = lugre_field_get(m, &f[i]);
        if (f[i].is_law) {
            const char *name = lugre_law_name((lugre_law_id)v);
            lugri_mex_set_str(s, f[i].name, name ? name : "");
        } else {
            lugri_mex_set_num(s, f[i].name, v);
        }
    }
    return s;
}

static mxArray *s_solver(const lugre_solver_opts *o)
{
    static const char *const names[] = {
        "method", "dt", "rtol", "atol", "max_step", "fixed_step", "max_internal_steps"};
    mxArray *s = lugri_mex_struct(names, 7);
    const char *m = lugre_method_name(o->method);
    lugri_mex_set_str(s, "method", m ? m : "");
    lugri_mex_set_num(s, "dt", o->dt);
    lugri_mex_set_num(s, "rtol", o->rtol);
    lugri_mex_set_num(s, "atol", o->atol);
    lugri_mex_set_num(s, "max_step", o->max_step);
    lugri_mex_set_num(s, "fixed_step", o->fixed_step);
    lugri_mex_set_num(s, "max_internal_steps", (double)o->max_internal_steps);
    return s;
}

static mxArray *s_counters(const lugre_counters *k)
{
    static const char *const names[] = {
        "steps",     "requests",          "errors",   "solver_steps",   "rhs_evals",
        "jac_evals", "samples_published", "next_seq", "deadline_misses"};
    const double v[] = {(double)k->steps,
                        (double)k->requests,
                        (double)k->errors,
                        (double)k->solver_steps,
                        (double)k->rhs_evals,
                        (double)k->jac_evals,
                        (double)k->samples_published,
                        (double)k->next_seq,
                        (double)k->deadline_misses};
    mxArray *s = lugri_mex_struct(names, 9);
    for (int i = 0; i < 9; i++)
        mxSetField(s, 0, names[i], mxCreateDoubleScalar(v[i]));
    return s;
}

/* lugre_mex('get', h, id) -> struct info, params, inputs, state, outputs, metrics, counters,
 * solver */
void lugri_mex_cmd_get(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 2, 2, "get");
    lugre_client *c = s_client(prhs[0]);
    uint32_t sid = s_sid(prhs[1]);
    lugre_session_detail d;
    int rc = lugre_client_get(c, sid, &d);
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "get", rc);
    static const char *const names[] = {"info",    "params",  "inputs",   "state",
                                        "outputs", "metrics", "counters", "solver"};
    mxArray *s = lugri_mex_struct(names, 8);
    mxSetField(s, 0, "info", lugri_mex_info(&d.info));
    mxSetField(s, 0, "params", s_params_struct(&d.model));
    mxSetField(s, 0, "inputs", lugri_mex_inputs(&d.inputs));
    mxSetField(s, 0, "state", lugri_mex_state(&d.state));
    mxSetField(s, 0, "outputs", lugri_mex_outputs(&d.outputs));
    mxSetField(s, 0, "metrics", lugri_mex_metrics(&d.metrics));
    mxSetField(s, 0, "counters", s_counters(&d.counters));
    mxSetField(s, 0, "solver", s_solver(&d.solver));
    plhs[0] = s;
}

/* lugre_mex('list', h) -> 1 x n struct array of infos */
void lugri_mex_cmd_list(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 1, 1, "list");
    lugre_client *c = s_client(prhs[0]);
    lugre_session_info *v = NULL;
    size_t n = 0;
    int rc = lugre_client_list(c, &v, &n);
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "list", rc);
    plhs[0] = lugri_mex_infos(v, n);
    free(v);
}

/* lugre_mex('reset', h, id) -> info */
void lugri_mex_cmd_reset(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 2, 2, "reset");
    lugre_client *c = s_client(prhs[0]);
    lugre_session_info info;
    int rc = lugre_client_reset(c, s_sid(prhs[1]), &info);
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "reset", rc);
    plhs[0] = lugri_mex_info(&info);
}

/* lugre_mex('destroy', h, id) */
void lugri_mex_cmd_destroy(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    (void)plhs;
    s_nargs(nrhs, 2, 2, "destroy");
    lugre_client *c = s_client(prhs[0]);
    int rc = lugre_client_destroy_session(c, s_sid(prhs[1]));
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "destroy", rc);
}

/* lugre_mex('snapshot', h, id) -> struct data (uint8 column), step_index */
void lugri_mex_cmd_snapshot(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 2, 2, "snapshot");
    lugre_client *c = s_client(prhs[0]);
    void *blob = NULL;
    size_t len = 0;
    uint64_t step = 0;
    int rc = lugre_client_snapshot(c, s_sid(prhs[1]), &blob, &len, &step);
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "snapshot", rc);
    mxArray *data = mxCreateNumericMatrix((mwSize)len, 1, mxUINT8_CLASS, mxREAL);
    if (len)
        memcpy(mxGetData(data), blob, len);
    free(blob);
    static const char *const names[] = {"data", "step_index"};
    mxArray *s = lugri_mex_struct(names, 2);
    mxSetField(s, 0, "data", data);
    lugri_mex_set_num(s, "step_index", (double)step);
    plhs[0] = s;
}

/* lugre_mex('restore', h, data, into, label) -> info */
void lugri_mex_cmd_restore(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 4, 4, "restore");
    lugre_client *c = s_client(prhs[0]);
    const mxArray *d = prhs[1];
    if (!mxIsUint8(d) || mxIsComplex(d))
        lugri_mex_fail("INVALID_ARGUMENT", "restore: want the snapshot as uint8 (the data of "
                                           "what snapshot returned)");
    uint32_t into = s_sid(prhs[2]);
    char *label = lugri_mex_string(prhs[3], "label");
    lugre_session_info info;
    int rc = lugre_client_restore(c, mxGetData(d), mxGetNumberOfElements(d), into, label, &info);
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "restore", rc);
    plhs[0] = lugri_mex_info(&info);
}

/* lugre_mex('fork', h, id, label) -> info */
void lugri_mex_cmd_fork(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 3, 3, "fork");
    lugre_client *c = s_client(prhs[0]);
    uint32_t sid = s_sid(prhs[1]);
    char *label = lugri_mex_string(prhs[2], "label");
    lugre_session_info info;
    int rc = lugre_client_fork(c, sid, label, &info);
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "fork", rc);
    plhs[0] = lugri_mex_info(&info);
}

/* lugre_mex('read_trace', h, id, from_seq, max_samples) -> struct of columns and the ring's
 * bounds. max_samples 0: the daemon's max_samples_per_batch. */
void lugri_mex_cmd_read_trace(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 4, 4, "read_trace");
    lugre_client *c = s_client(prhs[0]);
    uint32_t sid = s_sid(prhs[1]);
    uint64_t from = lugri_mex_uint(prhs[2], "from_seq", UINT64_MAX);
    uint32_t max = (uint32_t)lugri_mex_uint(prhs[3], "max_samples", UINT32_MAX);
    if (max == 0) {
        const lugre_limits *l = lugre_client_limits(c);
        if (!l) { /* the limits come with Hello */
            int rc = lugre_client_hello(c, NULL);
            if (rc != LUGRE_OK)
                lugri_mex_client_fail(c, "read_trace", rc);
            l = lugre_client_limits(c);
        }
        max = l && l->max_samples_per_batch ? l->max_samples_per_batch : 10000;
    }
    lugre_trace tr;
    memset(&tr, 0, sizeof tr);
    tr.samples = mxMalloc((size_t)max * sizeof *tr.samples);
    tr.cap = max;
    lugre_step_event ev[S_EVENTS_CAP];
    tr.events = ev;
    tr.events_cap = S_EVENTS_CAP;
    int rc = lugre_client_read_trace(c, sid, from, max, &tr);
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "read_trace", rc);
    mxArray *s = lugri_mex_samples(tr.samples, tr.n);
    lugri_mex_set_num(s, "first_seq", (double)tr.first_seq);
    lugri_mex_set_num(s, "lost", (double)tr.lost);
    lugri_mex_set_num(s, "oldest_seq", (double)tr.oldest_seq);
    lugri_mex_set_num(s, "next_seq", (double)tr.next_seq);
    lugri_mex_set_num(s, "step_index", (double)tr.step_index);
    lugri_mex_set_num(s, "config_version", tr.config_version);
    lugri_mex_set(s, "events", lugri_mex_events(ev, tr.n_events));
    mxFree(tr.samples);
    plhs[0] = s;
}

/* lugre_mex('run', h, id, until) -> struct target_step, target_t */
void lugri_mex_cmd_run(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 3, 3, "run");
    lugre_client *c = s_client(prhs[0]);
    uint32_t sid = s_sid(prhs[1]);
    double until = lugri_mex_double(prhs[2], "until");
    uint64_t step = 0;
    double t = 0;
    int rc = lugre_client_run(c, sid, until, &step, &t);
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "run", rc);
    static const char *const names[] = {"target_step", "target_t"};
    mxArray *s = lugri_mex_struct(names, 2);
    lugri_mex_set_num(s, "target_step", (double)step);
    lugri_mex_set_num(s, "target_t", t);
    plhs[0] = s;
}

/* lugre_mex('stop', h, id) */
void lugri_mex_cmd_stop(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    (void)plhs;
    s_nargs(nrhs, 2, 2, "stop");
    lugre_client *c = s_client(prhs[0]);
    int rc = lugre_client_run_stop(c, s_sid(prhs[1]));
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "stop", rc);
}

/* lugre_mex('stats', h) -> struct */
void lugri_mex_cmd_stats(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 1, 1, "stats");
    lugre_client *c = s_client(prhs[0]);
    lugre_stats st;
    int rc = lugre_client_stats(c, &st);
    if (rc != LUGRE_OK)
        lugri_mex_client_fail(c, "stats", rc);
    static const char *const names[] = {
        "sessions",         "requests",           "steps",
        "errors",           "uptime_s",           "samples_published",
        "sessions_created", "sessions_expired",   "bytes_in",
        "bytes_out",        "retries_replayed",   "heap_in_use_bytes",
        "heap_held_bytes",  "state_write_errors", "deadline_misses"};
    const double v[] = {st.sessions,
                        (double)st.requests,
                        (double)st.steps,
                        (double)st.errors,
                        st.uptime_s,
                        (double)st.samples_published,
                        (double)st.sessions_created,
                        (double)st.sessions_expired,
                        (double)st.bytes_in,
                        (double)st.bytes_out,
                        (double)st.retries_replayed,
                        (double)st.heap_in_use_bytes,
                        (double)st.heap_held_bytes,
                        (double)st.state_write_errors,
                        (double)st.deadline_misses};
    mxArray *s = lugri_mex_struct(names, (int)(sizeof names / sizeof names[0]));
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++)
        mxSetField(s, 0, names[i], mxCreateDoubleScalar(v[i]));
    plhs[0] = s;
}

/* lugre_mex('counters', h) -> what the connection did, and the handles the MEX holds */
void lugri_mex_cmd_counters(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs)
{
    (void)nlhs;
    s_nargs(nrhs, 1, 1, "counters");
    lugre_client *c = s_client(prhs[0]);
    lugre_client_counters k;
    lugre_client_counters_get(c, &k);
    static const char *const names[] = {"requests",   "attempts", "retries",
                                        "reconnects", "timeouts", "handles"};
    const double v[] = {(double)k.requests,   (double)k.attempts, (double)k.retries,
                        (double)k.reconnects, (double)k.timeouts, (double)lugri_mex_handle_count()};
    mxArray *s = lugri_mex_struct(names, 6);
    for (int i = 0; i < 6; i++)
        mxSetField(s, 0, names[i], mxCreateDoubleScalar(v[i]));
    plhs[0] = s;
}
