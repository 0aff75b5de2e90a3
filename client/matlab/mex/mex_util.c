/* mex_util.c: see mex_util.h. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "mex_util.h"

/* mxGetDoubles is the typed accessor of MATLAB's interleaved API (mex -R2018a) and of
 * Octave's; mxGetPr the one of the separate-complex API. */
static double *s_doubles(const mxArray *a)
{
#if MX_HAS_INTERLEAVED_COMPLEX
    return mxGetDoubles(a);
#else
    return mxGetPr(a);
#endif
}

void lugri_mex_fail(const char *code, const char *fmt, ...)
{
    char id[64], msg[512];
    snprintf(id, sizeof id, "lugre:%s", code);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    /* error(struct('message', ..., 'identifier', ...)) raises the message as it is: Octave's
     * mexErrMsgIdAndTxt would put the MEX's name in front of it */
    static const char *const names[] = {"message", "identifier"};
    mxArray *e = mxCreateStructMatrix(1, 1, 2, (const char **)names);
    mxSetField(e, 0, "message", mxCreateString(msg));
    mxSetField(e, 0, "identifier", mxCreateString(id));
    mexCallMATLAB(0, NULL, 1, &e, "error");
    mexErrMsgIdAndTxt(id, "%s", msg); /* not reached: error() does not return */
}

const char *lugri_mex_code_name(int rc, int wire_code)
{
    /* lugre.v1.ErrorCode, by number (lugre.proto) */
    static const char *const wire[] = {"OK",
                                       "INVALID_ARGUMENT",
                                       "NOT_FOUND",
                                       "FAILED_PRECONDITION",
                                       "RESOURCE_EXHAUSTED",
                                       "PERMISSION_DENIED",
                                       "UNAUTHENTICATED",
                                       "SOLVER_FAILED",
                                       "UNIMPLEMENTED",
                                       "INTERNAL"};
    if (wire_code > 0 && (size_t)wire_code < sizeof wire / sizeof wire[0])
        return wire[wire_code];
    switch (rc) {
    case LUGRE_EINVAL:
        return "INVALID_ARGUMENT";
    case LUGRE_ENOTFOUND:
        return "NOT_FOUND";
    case LUGRE_ESTATE:
        return "FAILED_PRECONDITION";
    case LUGRE_ELIMIT:
        return "RESOURCE_EXHAUSTED";
    case LUGRE_EPERM:
        return "PERMISSION_DENIED";
    case LUGRE_EAUTH:
        return "UNAUTHENTICATED";
    case LUGRE_ESOLVER:
    case LUGRE_EUNSTABLE:
        return "SOLVER_FAILED";
    case LUGRE_EUNIMPL:
        return "UNIMPLEMENTED";
    case LUGRE_ETIMEOUT: /* no reply after every attempt */
        return "TIMEOUT";
    case LUGRE_EPROTO: /* a reply that does not decode or answers something else */
        return "PROTOCOL";
    case LUGRE_EIO:
        return "IO";
    case LUGRE_ENOMEM:
        return "OUT_OF_MEMORY";
    default:
        return "INTERNAL";
    }
}

void lugri_mex_client_fail(const lugre_client *c, const char *what, int rc)
{
    const lugre_client_error *e = c ? lugre_client_last_error(c) : NULL;
    int wire = e ? e->wire_code : 0;
    const char *msg = e && e->message[0] ? e->message : lugre_strerror(rc);
    const char *code = lugri_mex_code_name(rc, wire);
    /* the daemon's messages name the request already ("step: no session 9 ...") */
    size_t n = strlen(what);
    const char *sep = ": ";
    if (strncmp(msg, what, n) == 0 && msg[n] == ':')
        what = sep = "";
    if (e && e->field[0])
        lugri_mex_fail(code, "%s%s%s (field %s)", what, sep, msg, e->field);
    lugri_mex_fail(code, "%s%s%s", what, sep, msg);
}

/* ---- arguments --------------------------------------------------------------------------- */

static int s_is_real_scalar(const mxArray *a)
{
    return a && (mxIsNumeric(a) || mxIsLogical(a)) && !mxIsComplex(a) && !mxIsSparse(a) &&
           mxGetNumberOfElements(a) == 1;
}

double lugri_mex_double(const mxArray *a, const char *what)
{
    if (!s_is_real_scalar(a))
        lugri_mex_fail("INVALID_ARGUMENT", "%s: want a real number", what);
    return mxGetScalar(a);
}

uint64_t lugri_mex_uint(const mxArray *a, const char *what, uint64_t max)
{
    if (!s_is_real_scalar(a))
        lugri_mex_fail("INVALID_ARGUMENT", "%s: want a whole number", what);
    uint64_t v = 0;
    if (mxIsUint64(a)) { /* the whole range, which a double cannot hold */
        memcpy(&v, mxGetData(a), sizeof v);
    } else if (mxIsInt64(a)) {
        int64_t s;
        memcpy(&s, mxGetData(a), sizeof s);
        if (s < 0)
            lugri_mex_fail("INVALID_ARGUMENT", "%s: %lld is negative", what, (long long)s);
        v = (uint64_t)s;
    } else {
        double d = mxGetScalar(a);
        if (!(d >= 0) || d != floor(d) || d > 9007199254740992.0)
            lugri_mex_fail("INVALID_ARGUMENT", "%s: %g is not a whole number in [0, 2^53]", what,
                           d);
        v = (uint64_t)d;
    }
    if (v > max)
        lugri_mex_fail("INVALID_ARGUMENT", "%s: %llu is more than %llu", what,
                       (unsigned long long)v, (unsigned long long)max);
    return v;
}

char *lugri_mex_string(const mxArray *a, const char *what)
{
    if (!a || mxIsEmpty(a)) {
        char *s = mxMalloc(1);
        s[0] = '\0';
        return s;
    }
    if (!mxIsChar(a) || mxGetM(a) != 1)
        lugri_mex_fail("INVALID_ARGUMENT", "%s: want a character row vector", what);
    char *s = mxArrayToString(a);
    if (!s)
        lugri_mex_fail("INVALID_ARGUMENT", "%s: cannot read the text", what);
    return s;
}

const mxArray *lugri_mex_field(const mxArray *a, const char *name)
{
    if (!a || mxIsEmpty(a) || !mxIsStruct(a))
        return NULL;
    return mxGetField(a, 0, name);
}

const char **lugri_mex_params(const mxArray *a, const char *what, size_t *n)
{
    *n = 0;
    /* never NULL: the library takes an empty list as "no assignments" only from a pointer */
    if (!a || (mxIsEmpty(a) && !mxIsStruct(a)))
        return mxCalloc(1, sizeof(const char *));
    if (!mxIsStruct(a) || mxGetNumberOfElements(a) > 1)
        lugri_mex_fail("INVALID_ARGUMENT", "%s: want a scalar struct of parameters", what);
    int nf = mxIsEmpty(a) ? 0 : mxGetNumberOfFields(a);
    const char **set = mxCalloc((size_t)nf + 1, sizeof *set);
    for (int i = 0; i < nf; i++) {
        const char *name = mxGetFieldNameByNumber(a, i);
        const mxArray *v = mxGetFieldByNumber(a, 0, i);
        size_t len = strlen(name) + 40;
        char *item;
        if (v && mxIsChar(v)) {
            char *text = lugri_mex_string(v, name);
            len += strlen(text);
            item = mxMalloc(len);
            snprintf(item, len, "%s=%s", name, text);
        } else if (s_is_real_scalar(v)) {
            item = mxMalloc(len);
            snprintf(item, len, "%s=%.17g", name, mxGetScalar(v));
        } else {
            lugri_mex_fail("INVALID_ARGUMENT", "%s.%s: want a real number or text", what, name);
            return NULL;
        }
        set[i] = item;
    }
    *n = (size_t)nf;
    return set;
}

/* ---- results ----------------------------------------------------------------------------- */

mxArray *lugri_mex_struct(const char *const *names, int n)
{
    return mxCreateStructMatrix(1, 1, n, (const char **)names);
}

void lugri_mex_set(mxArray *s, const char *name, mxArray *v)
{
    if (mxGetFieldNumber(s, name) < 0)
        mxAddField(s, name);
    mxSetField(s, 0, name, v);
}

void lugri_mex_set_num(mxArray *s, const char *name, double v)
{
    lugri_mex_set(s, name, mxCreateDoubleScalar(v));
}

void lugri_mex_set_str(mxArray *s, const char *name, const char *v)
{
    lugri_mex_set(s, name, mxCreateString(v ? v : ""));
}

void lugri_mex_set_bool(mxArray *s, const char *name, int v)
{
    lugri_mex_set(s, name, mxCreateLogicalScalar(v != 0));
}

mxArray *lugri_mex_column(size_t n, double **data)
{
    mxArray *a = mxCreateDoubleMatrix((mwSize)n, 1, mxREAL);
    *data = s_doubles(a);
    return a;
}

static void s_info_into(mxArray *s, size_t i, const lugre_session_info *in)
{
    mxSetField(s, i, "id", mxCreateDoubleScalar(in->id));
    mxSetField(s, i, "label", mxCreateString(in->label));
    mxSetField(s, i, "owner", mxCreateString(in->owner));
    mxSetField(s, i, "preset", mxCreateString(in->preset));
    mxSetField(s, i, "mode",
               mxCreateString(in->mode == LUGRE_MODE_REALTIME ? "realtime" : "lockstep"));
    mxSetField(s, i, "realtime_factor", mxCreateDoubleScalar(in->realtime_factor));
    mxSetField(s, i, "step_index", mxCreateDoubleScalar((double)in->step_index));
    mxSetField(s, i, "t", mxCreateDoubleScalar(in->t));
    mxSetField(s, i, "dt", mxCreateDoubleScalar(in->dt));
    mxSetField(s, i, "config_version", mxCreateDoubleScalar(in->config_version));
    mxSetField(s, i, "running", mxCreateLogicalScalar(in->running != 0));
    mxSetField(s, i, "shared", mxCreateLogicalScalar(in->shared != 0));
    mxSetField(s, i, "created_ms", mxCreateDoubleScalar((double)in->created_ms));
    mxSetField(s, i, "last_used_ms", mxCreateDoubleScalar((double)in->last_used_ms));
    mxSetField(s, i, "idle_timeout_s", mxCreateDoubleScalar(in->idle_timeout_s));
}

static const char *const s_info_names[] = {
    "id",         "label",           "owner",         "preset",
    "mode",       "realtime_factor", "step_index",    "t",
    "dt",         "config_version",  "running",       "shared",
    "created_ms", "last_used_ms",    "idle_timeout_s"};
#define S_INFO_N ((int)(sizeof s_info_names / sizeof s_info_names[0]))

mxArray *lugri_mex_info(const lugre_session_info *in)
{
    mxArray *s = lugri_mex_struct(s_info_names, S_INFO_N);
    s_info_into(s, 0, in);
    return s;
}

mxArray *lugri_mex_infos(const lugre_session_info *v, size_t n)
{
    mxArray *s = mxCreateStructMatrix(n ? 1 : 0, (mwSize)n, S_INFO_N, (const char **)s_info_names);
    for (size_t i = 0; i < n; i++)
        s_info_into(s, i, &v[i]);
    return s;
}

mxArray *lugri_mex_metrics(const lugre_metrics *m)
{
    static const char *const names[] = {
        "cycles",        "breakaways",   "first_breakaway",        "period",
        "stick_time",    "slip_time",    "displacement_per_cycle", "peak_velocity",
        "mean_velocity", "max_friction", "max_elongation",         "time_in_stick",
        "sticking"};
    mxArray *s = lugri_mex_struct(names, (int)(sizeof names / sizeof names[0]));
    const double v[] = {
        (double)m->cycles, (double)m->breakaways, m->first_breakaway,        m->period,
        m->stick_time,     m->slip_time,          m->displacement_per_cycle, m->peak_velocity,
        m->mean_velocity,  m->max_friction,       m->max_elongation,         m->time_in_stick};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++)
        mxSetField(s, 0, names[i], mxCreateDoubleScalar(v[i]));
    mxSetField(s, 0, "sticking", mxCreateLogicalScalar(m->sticking != 0));
    return s;
}

mxArray *lugri_mex_state(const lugre_state *x)
{
    static const char *const names[] = {"x", "l", "v", "z"};
    mxArray *s = lugri_mex_struct(names, 4);
    lugri_mex_set_num(s, "x", x->x);
    lugri_mex_set_num(s, "l", x->l);
    lugri_mex_set_num(s, "v", x->v);
    lugri_mex_set_num(s, "z", x->z);
    return s;
}

mxArray *lugri_mex_outputs(const lugre_outputs *y)
{
    static const char *const names[] = {"F", "spring", "zdot", "accel"};
    mxArray *s = lugri_mex_struct(names, 4);
    lugri_mex_set_num(s, "F", y->F);
    lugri_mex_set_num(s, "spring", y->spring);
    lugri_mex_set_num(s, "zdot", y->zdot);
    lugri_mex_set_num(s, "accel", y->accel);
    return s;
}

mxArray *lugri_mex_inputs(const lugre_inputs *in)
{
    static const char *const names[] = {"vp", "u"};
    mxArray *s = lugri_mex_struct(names, 2);
    lugri_mex_set_num(s, "vp", in->vp);
    lugri_mex_set_num(s, "u", in->u);
    return s;
}

mxArray *lugri_mex_events(const lugre_step_event *e, size_t n)
{
    static const char *const names[] = {"step_index", "t", "kind", "direction", "x", "l", "v", "z"};
    mxArray *s = lugri_mex_struct(names, 8);
    double *col[7];
    const char *const num[] = {"step_index", "t", "direction", "x", "l", "v", "z"};
    for (int k = 0; k < 7; k++)
        mxSetField(s, 0, num[k], lugri_mex_column(n, &col[k]));
    mxArray *kind = mxCreateCellMatrix((mwSize)n, 1);
    for (size_t i = 0; i < n; i++) {
        const lugre_event *ev = &e[i].ev;
        col[0][i] = (double)e[i].step_index;
        col[1][i] = ev->t;
        col[2][i] = ev->direction;
        col[3][i] = ev->s.x;
        col[4][i] = ev->s.l;
        col[5][i] = ev->s.v;
        col[6][i] = ev->s.z;
        const char *k = ev->kind == LUGRE_EV_SLIP    ? "slip"
                        : ev->kind == LUGRE_EV_STICK ? "stick"
                                                     : "reversal";
        mxSetCell(kind, (mwIndex)i, mxCreateString(k));
    }
    mxSetField(s, 0, "kind", kind);
    return s;
}

mxArray *lugri_mex_samples(const lugre_sample *smp, size_t n)
{
    static const char *const names[] = {"seq", "t", "x", "v", "z", "l", "F", "vp", "u"};
    mxArray *s = lugri_mex_struct(names, 9);
    double *col[9];
    for (int k = 0; k < 9; k++)
        mxSetField(s, 0, names[k], lugri_mex_column(n, &col[k]));
    for (size_t i = 0; i < n; i++) {
        const lugre_sample *p = &smp[i];
        col[0][i] = (double)p->seq;
        col[1][i] = p->t;
        col[2][i] = p->x;
        col[3][i] = p->v;
        col[4][i] = p->z;
        col[5][i] = p->l;
        col[6][i] = p->F;
        col[7][i] = p->vp;
        col[8][i] = p->u;
    }
    return s;
}
