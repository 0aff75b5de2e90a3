/* test_fmu.c: the FMUs as an importer sees them. Each FMU is unpacked from its ZIP, its binary
 * dlopened and driven by the standard's Co-Simulation calling sequence: step size changes,
 * FMU state save/restore and serialization bit for bit, a parameter change, structural
 * parameters, refusals (token, calls out of order, bad input) with a log message through the
 * logger, the exported symbols, the ZIP rules, xmllint; and (group "simulate") the trace
 * equal to `lugre simulate` at the same settings. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_import.h"
#include "support/approx.h"
#include "support/fs.h"
#include "support/proc.h"

static fmu3 F3;
static fmu2 F2;

/* ---- the importer's logger ---------------------------------------------------------------- */

static char s_msg[1024];
static int s_nlog;

static void s_log3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message)
{
    (void)env, (void)status, (void)category;
    snprintf(s_msg, sizeof s_msg, "%s", message ? message : "");
    s_nlog++;
}

static void s_log2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env, (void)name, (void)status, (void)category;
    va_list ap;
    va_start(ap, message);
    vsnprintf(s_msg, sizeof s_msg, message, ap);
    va_end(ap);
    s_nlog++;
}

static void s_log_clear(void)
{
    s_msg[0] = '\0';
    s_nlog = 0;
}

/* An error was logged, and its message names want. */
#define assert_logged(want)                                                                        \
    do {                                                                                           \
        if (s_nlog == 0 || !strstr(s_msg, want))                                                   \
            fail_msg("expected a log message with '%s', got %d messages, last '%s'", want, s_nlog, \
                     s_msg);                                                                       \
        s_log_clear();                                                                             \
    } while (0)

/* ---- variables by name, from modelDescription.xml, as an importer finds them -------------- */

static fmi3ValueReference s_vr_read(const char *dir, const char *name);

/* Looked up once per FMU and name. */
static fmi3ValueReference s_vr(const char *dir, const char *name)
{
    static struct {
        const char *dir;
        char name[32];
        fmi3ValueReference vr;
    } cache[64];
    static size_t n;
    for (size_t i = 0; i < n; i++)
        if (cache[i].dir == dir && strcmp(cache[i].name, name) == 0)
            return cache[i].vr;
    fmi3ValueReference vr = s_vr_read(dir, name);
    if (n < sizeof cache / sizeof cache[0] && strlen(name) < sizeof cache[0].name) {
        cache[n].dir = dir;
        strcpy(cache[n].name, name);
        cache[n++].vr = vr;
    }
    return vr;
}

static fmi3ValueReference s_vr_read(const char *dir, const char *name)
{
    char path[512], key[96];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    snprintf(key, sizeof key, " name=\"%s\" valueReference=\"", name);
    char *text = (char *)fs_read_file(path, NULL);
    assert_non_null(text);
    const char *p = strstr(text, key);
    if (!p)
        fail_msg("no variable '%s' in %s", name, path);
    unsigned long vr = strtoul(p + strlen(key), NULL, 10);
    free(text);
    return (fmi3ValueReference)vr;
}

enum { NOUT = 5 };
static const char *const s_out_names[NOUT] = {"x", "v", "z", "l", "F"}; /* the CSV's order */

/* ---- FMI 3 helpers ------------------------------------------------------------------------- */

static fmi3Instance s_new3(void)
{
    s_log_clear();
    fmi3Instance in = F3.InstantiateCoSimulation("capsule", F3.token, F3.resources, false, true,
                                                 false, false, NULL, 0, NULL, s_log3, NULL);
    assert_non_null(in);
    return in;
}

static void s_init3(fmi3Instance in)
{
    assert_int_equal(F3.EnterInitializationMode(in, false, 0, 0.0, false, 0), fmi3OK);
    assert_int_equal(F3.ExitInitializationMode(in), fmi3OK);
}

static double s_get3(fmi3Instance in, const char *name)
{
    fmi3ValueReference vr = s_vr(F3.dir, name);
    double x = NAN;
    assert_int_equal(F3.GetFloat64(in, &vr, 1, &x, 1), fmi3OK);
    return x;
}

static fmi3Status s_set3(fmi3Instance in, const char *name, double x)
{
    fmi3ValueReference vr = s_vr(F3.dir, name);
    return F3.SetFloat64(in, &vr, 1, &x, 1);
}

static void s_outs3(fmi3Instance in, double y[NOUT])
{
    fmi3ValueReference vr[NOUT];
    for (int i = 0; i < NOUT; i++)
        vr[i] = s_vr(F3.dir, s_out_names[i]);
    assert_int_equal(F3.GetFloat64(in, vr, NOUT, y, NOUT), fmi3OK);
}

static fmi3Status s_step3(fmi3Instance in, double t, double h)
{
    fmi3Boolean ev = true, term = true, early = true;
    double last = NAN;
    fmi3Status st = F3.DoStep(in, t, h, false, &ev, &term, &early, &last);
    if (st == fmi3OK) {
        assert_false(ev);
        assert_false(term);
        assert_false(early);
    }
    return st;
}

/* n steps of h from *t, the importer adding up its communication points */
static void s_run3(fmi3Instance in, double *t, double h, int n)
{
    for (int i = 0; i < n; i++) {
        fmi3Status st = s_step3(in, *t, h);
        if (st != fmi3OK)
            fail_msg("DoStep(%.17g, %g): status %d: %s", *t, h, st, s_msg);
        *t += h;
    }
}

static void assert_same_outputs(const double a[NOUT], const double b[NOUT])
{
    for (int i = 0; i < NOUT; i++)
        if (memcmp(&a[i], &b[i], sizeof a[i]) != 0)
            fail_msg("%s: %.17g != %.17g", s_out_names[i], a[i], b[i]);
}

/* ---- FMI 3: the calling sequence ----------------------------------------------------------- */

static void test_fmi3_sequence(void **state)
{
    (void)state;
    assert_string_equal(F3.GetVersion(), "3.0");
    fmi3Instance in = s_new3();
    assert_int_equal(s_set3(in, "vp", 2.0), fmi3OK);
    assert_int_equal(F3.EnterInitializationMode(in, false, 0, 0.0, true, 10.0), fmi3OK);
    assert_int_equal(s_set3(in, "x0", 0.0), fmi3OK); /* start values in initialization mode */
    assert_int_equal(F3.ExitInitializationMode(in), fmi3OK);
    double y[NOUT];
    s_outs3(in, y);
    for (int i = 0; i < NOUT; i++)
        assert_true(y[i] == 0.0);
    double t = 0;
    s_run3(in, &t, 0.01, 100);
    assert_close(s_get3(in, "time"), 1.0, 1e-12);
    /* other step sizes, one that divides nothing */
    s_run3(in, &t, 0.005, 100);
    s_run3(in, &t, 0.037, 30);
    s_run3(in, &t, 0.25, 4);
    assert_close(s_get3(in, "time"), t, 1e-9);
    s_outs3(in, y);
    for (int i = 0; i < NOUT; i++)
        assert_true(isfinite(y[i]));
    assert_true(s_get3(in, "x") > 0.5); /* pulled at 2 m/s for 3 s: it slid */
    assert_int_equal(F3.Terminate(in), fmi3OK);
    assert_true(isfinite(s_get3(in, "v"))); /* outputs stay readable */
    F3.FreeInstance(in);
}

/* A change of step size mid-run continues the same physics: the run that switches from 0.01 to
 * 0.004 at t = 1 ends (t = 3) where the constant-step run does, to the solver's tolerance. */
static void test_fmi3_step_size_change(void **state)
{
    (void)state;
    double ya[NOUT], yb[NOUT];
    fmi3Instance a = s_new3(), b = s_new3();
    s_init3(a);
    s_init3(b);
    double ta = 0, tb = 0;
    s_run3(a, &ta, 0.01, 300);
    s_run3(b, &tb, 0.01, 100);
    s_run3(b, &tb, 0.004, 500);
    assert_close(s_get3(b, "time"), 3.0, 1e-9);
    s_outs3(a, ya);
    s_outs3(b, yb);
    assert_close(yb[0], ya[0], 1e-4 * fabs(ya[0]) + 1e-6); /* x */
    assert_close(yb[1], ya[1], 1e-3);                      /* v */
    assert_close(yb[4], ya[4], 1e-2);                      /* F */
    F3.FreeInstance(a);
    F3.FreeInstance(b);
}

/* ---- FMI 3: FMU state ---------------------------------------------------------------------- */

/* A damaged or short serialised state (buf, size bytes) is refused with a reason; one whose
 * content is broken is refused on set, and other stays as it was (its outputs ref). */
static void s_bad_states3(fmi3Instance other, fmi3Byte *buf, size_t size, const double *ref)
{
    double y[NOUT];
    s_log_clear();
    fmi3FMUState bad = NULL;
    assert_int_equal(F3.DeserializeFMUState(other, buf, size - 1, &bad), fmi3Error);
    assert_logged("deserialize");
    buf[3] ^= 0x5a;
    assert_int_equal(F3.DeserializeFMUState(other, buf, size, &bad), fmi3Error);
    assert_logged("not a state of this FMU");
    assert_null(bad);
    /* a state whose content is broken: the core refuses it on set */
    buf[3] ^= 0x5a;
    {
        size_t off = size - 64; /* the core's restart point: a restart index past the end */
        memset(buf + off, 0xff, 32);
        assert_int_equal(F3.DeserializeFMUState(other, buf, size, &bad), fmi3OK);
        s_log_clear();
        assert_int_equal(F3.SetFMUState(other, bad), fmi3Error);
        assert_logged("FMU state refused");
        assert_int_equal(F3.FreeFMUState(other, &bad), fmi3OK);
    }
    /* the instance is as before the refusal */
    s_outs3(other, y);
    assert_same_outputs(y, ref);
}

static void test_fmi3_state(void **state)
{
    (void)state;
    fmi3Instance in = s_new3();
    s_init3(in);
    double t = 0;
    s_run3(in, &t, 0.01, 100);
    s_run3(in, &t, 0.02, 10); /* the saved state is of a later segment */
    fmi3FMUState saved = NULL;
    assert_int_equal(F3.GetFMUState(in, &saved), fmi3OK);
    assert_non_null(saved);
    double t_saved = t, time_saved = s_get3(in, "time");
    s_run3(in, &t, 0.02, 150);
    double ref[NOUT], y[NOUT];
    s_outs3(in, ref);

    /* back and again: the same bits */
    assert_int_equal(F3.SetFMUState(in, saved), fmi3OK);
    assert_true(s_get3(in, "time") == time_saved);
    t = t_saved;
    s_run3(in, &t, 0.02, 150);
    s_outs3(in, y);
    assert_same_outputs(y, ref);

    /* from a segment of another step size, then back */
    s_run3(in, &t, 0.05, 7);
    assert_int_equal(F3.SetFMUState(in, saved), fmi3OK);
    t = t_saved;
    s_run3(in, &t, 0.02, 150);
    s_outs3(in, y);
    assert_same_outputs(y, ref);

    /* serialized, into another instance */
    size_t size = 0;
    assert_int_equal(F3.SerializedFMUStateSize(in, saved, &size), fmi3OK);
    assert_true(size > 0);
    fmi3Byte *buf = malloc(size);
    assert_non_null(buf);
    assert_int_equal(F3.SerializeFMUState(in, saved, buf, size), fmi3OK);
    assert_int_equal(F3.FreeFMUState(in, &saved), fmi3OK);
    assert_null(saved);
    fmi3Instance other = s_new3();
    s_init3(other);
    double t2 = 0;
    s_run3(other, &t2, 0.01, 3);
    fmi3FMUState back = NULL;
    assert_int_equal(F3.DeserializeFMUState(other, buf, size, &back), fmi3OK);
    assert_int_equal(F3.SetFMUState(other, back), fmi3OK);
    t2 = t_saved;
    s_run3(other, &t2, 0.02, 150);
    s_outs3(other, y);
    assert_same_outputs(y, ref);

    s_bad_states3(other, buf, size, ref);
    free(buf);
    /* a state where its address is due (fmusim v0.0.39 frees so), or another instance's:
     * refused, never dereferenced */
    s_log_clear();
    assert_int_equal(F3.FreeFMUState(other, (fmi3FMUState *)back), fmi3Error);
    assert_logged("not an FMU state");
    assert_int_equal(F3.SetFMUState(in, back), fmi3Error);
    assert_logged("not an FMU state");
    assert_int_equal(F3.FreeFMUState(other, &back), fmi3OK);
    assert_null(back);
    fmi3FMUState left = NULL; /* one the importer never frees: FreeInstance does */
    assert_int_equal(F3.GetFMUState(other, &left), fmi3OK);
    F3.FreeInstance(other);
    F3.FreeInstance(in);
}

/* ---- FMI 3: parameters --------------------------------------------------------------------- */

static void test_fmi3_parameter_change(void **state)
{
    (void)state;
    fmi3Instance a = s_new3(), b = s_new3();
    s_init3(a);
    s_init3(b);
    double ta = 0, tb = 0;
    s_run3(a, &ta, 0.01, 100);
    s_run3(b, &tb, 0.01, 100);
    double ya[NOUT], yb[NOUT];
    s_outs3(a, ya);
    s_outs3(b, yb);
    assert_same_outputs(ya, yb);
    assert_int_equal(s_set3(a, "sigma2", 0.5), fmi3OK); /* tunable: at the next step */
    assert_true(s_get3(a, "sigma2") == 0.5);
    s_run3(a, &ta, 0.01, 200);
    s_run3(b, &tb, 0.01, 200);
    s_outs3(a, ya);
    s_outs3(b, yb);
    assert_true(fabs(ya[1] - yb[1]) > 1e-6); /* damping changed the motion */
    /* fixed and structural parameters cannot change after initialization */
    s_log_clear();
    assert_int_equal(s_set3(a, "x0", 1.0), fmi3Error);
    assert_logged("x0");
    fmi3ValueReference law = s_vr(F3.dir, "law");
    fmi3Int64 dahl = 1;
    assert_int_equal(F3.SetInt64(a, &law, 1, &dahl, 1), fmi3Error);
    assert_logged("law");
    F3.FreeInstance(a);
    F3.FreeInstance(b);
}

static void test_fmi3_structural(void **state)
{
    (void)state;
    fmi3Instance in = s_new3();
    fmi3ValueReference vr[2] = {s_vr(F3.dir, "law"), s_vr(F3.dir, "method")};
    fmi3Int64 v[2] = {1, 2}; /* dahl, dirk */
    assert_int_equal(F3.EnterConfigurationMode(in), fmi3OK);
    assert_int_equal(F3.SetInt64(in, vr, 2, v, 2), fmi3OK);
    fmi3Int64 bad = 7;
    s_log_clear();
    assert_int_equal(F3.SetInt64(in, &vr[1], 1, &bad, 1), fmi3Error);
    assert_logged("method");
    double d = 1;
    assert_int_equal(F3.SetFloat64(in, &vr[0], 1, &d, 1), fmi3Error); /* an enumeration */
    assert_logged("enumeration");
    assert_int_equal(F3.ExitConfigurationMode(in), fmi3OK);
    s_init3(in);
    double t = 0;
    s_run3(in, &t, 0.01, 100);
    fmi3Int64 got[2];
    assert_int_equal(F3.GetInt64(in, vr, 2, got, 2), fmi3OK);
    assert_int_equal(got[0], 1);
    assert_int_equal(got[1], 2);
    assert_true(s_get3(in, "x") > 0);
    F3.FreeInstance(in);
}

/* ---- FMI 3: refusals ----------------------------------------------------------------------- */

static void test_fmi3_wrong_token(void **state)
{
    (void)state;
    s_log_clear();
    fmi3Instance in =
        F3.InstantiateCoSimulation("capsule", "{00000000-0000-0000-0000-000000000000}", NULL, false,
                                   false, false, false, NULL, 0, NULL, s_log3, NULL);
    assert_null(in);
    assert_logged("token");
    in = F3.InstantiateCoSimulation("capsule", NULL, NULL, false, false, false, false, NULL, 0,
                                    NULL, s_log3, NULL);
    assert_null(in);
    assert_logged("token");
    /* Model Exchange is not provided */
    in = F3.InstantiateModelExchange("capsule", F3.token, NULL, false, false, NULL, s_log3);
    assert_null(in);
    assert_logged("Co-Simulation");
}

static void test_fmi3_out_of_order(void **state)
{
    (void)state;
    fmi3Instance in = s_new3();
    assert_int_equal(s_step3(in, 0, 0.01), fmi3Error);
    assert_logged("not allowed");
    assert_int_equal(F3.ExitInitializationMode(in), fmi3Error);
    assert_logged("not allowed");
    fmi3FMUState st = NULL;
    assert_int_equal(F3.GetFMUState(in, &st), fmi3Error);
    assert_logged("not allowed");
    assert_int_equal(F3.EnterInitializationMode(in, false, 0, 0, false, 0), fmi3OK);
    assert_int_equal(F3.EnterInitializationMode(in, false, 0, 0, false, 0), fmi3Error);
    assert_logged("not allowed");
    assert_int_equal(F3.ExitInitializationMode(in), fmi3OK);
    assert_int_equal(F3.EnterConfigurationMode(in), fmi3Error);
    assert_logged("not allowed");
    assert_int_equal(F3.EnterEventMode(in), fmi3Error);
    assert_logged("not supported");
    assert_int_equal(F3.EnterStepMode(in), fmi3Error);
    assert_logged("not supported");
    double x[4];
    assert_int_equal(F3.GetContinuousStates(in, x, 4), fmi3Error);
    assert_logged("not supported");
    assert_int_equal(s_step3(in, 0, 0.01), fmi3OK);
    assert_int_equal(F3.Terminate(in), fmi3OK);
    assert_int_equal(s_step3(in, 0.01, 0.01), fmi3Error);
    assert_logged("terminated");
    /* reset: instantiated again, and a new run */
    assert_int_equal(F3.Reset(in), fmi3OK);
    assert_true(s_get3(in, "time") == 0);
    s_init3(in);
    assert_int_equal(s_step3(in, 0, 0.01), fmi3OK);
    F3.FreeInstance(in);
}

static void test_fmi3_bad_input(void **state)
{
    (void)state;
    fmi3Instance in = s_new3();
    s_init3(in);
    double t = 0;
    s_run3(in, &t, 0.01, 10);
    assert_int_equal(s_set3(in, "vp", NAN), fmi3Error);
    assert_logged("vp");
    assert_true(s_get3(in, "vp") == 2.0); /* refused: the value before stays */
    assert_int_equal(s_set3(in, "u", INFINITY), fmi3Error);
    assert_logged("u");
    assert_int_equal(s_step3(in, t, -0.01), fmi3Error);
    assert_logged("step size");
    assert_int_equal(s_step3(in, t, 0), fmi3Error);
    assert_logged("step size");
    assert_int_equal(s_step3(in, t, NAN), fmi3Error);
    assert_logged("step size");
    assert_int_equal(s_step3(in, t, 5000), fmi3Error); /* past the core's dt range */
    assert_logged("step size");
    assert_int_equal(s_step3(in, t + 1, 0.01), fmi3Error);
    assert_logged("communication point");
    assert_int_equal(s_set3(in, "m", -1), fmi3Error);
    assert_logged("m = -1");
    assert_int_equal(s_set3(in, "m", 0), fmi3Error); /* strictly positive */
    assert_logged("out of range");
    assert_int_equal(s_set3(in, "sigma0", 1e11), fmi3Error);
    assert_logged("sigma0");
    assert_int_equal(s_set3(in, "x", 1), fmi3Error);
    assert_logged("output");
    fmi3ValueReference none = 999;
    double v = 0;
    assert_int_equal(F3.GetFloat64(in, &none, 1, &v, 1), fmi3Error);
    assert_logged("999");
    fmi3ValueReference two[2] = {s_vr(F3.dir, "x"), s_vr(F3.dir, "v")};
    double vals[2];
    assert_int_equal(F3.GetFloat64(in, two, 2, vals, 1), fmi3Error);
    assert_logged("values");
    fmi3Int32 i32 = 0;
    assert_int_equal(F3.SetInt32(in, two, 1, &i32, 1), fmi3Error);
    assert_logged("Int32");
    /* in range but against a relation (Fs >= Fc): refused where it takes effect */
    assert_int_equal(s_set3(in, "Fs", 1.0), fmi3OK);
    assert_int_equal(s_step3(in, t, 0.01), fmi3Error);
    assert_logged("Fs");
    assert_int_equal(s_set3(in, "Fs", 1.0), fmi3OK);
    assert_int_equal(s_step3(in, t, 0.02), fmi3Error); /* refused at another step size */
    assert_logged("Fs");
    assert_int_equal(s_set3(in, "Fs", 5.88), fmi3OK);
    /* still working, and no trace of any of it: the same bits as a run that saw none */
    s_run3(in, &t, 0.01, 10);
    assert_close(s_get3(in, "time"), 0.2, 1e-12);
    fmi3Instance ref = s_new3();
    s_init3(ref);
    double tr = 0, y[NOUT], yr[NOUT];
    s_run3(ref, &tr, 0.01, 20);
    s_outs3(in, y);
    s_outs3(ref, yr);
    assert_same_outputs(y, yr);
    F3.FreeInstance(ref);
    F3.FreeInstance(in);
}

/* ---- FMI 2 --------------------------------------------------------------------------------- */

static fmi2CallbackFunctions s_cb2 = {s_log2, NULL, NULL, NULL, NULL};

static fmi2Component s_new2(void)
{
    s_log_clear();
    fmi2Component c =
        F2.Instantiate("capsule", fmi2CoSimulation, F2.token, NULL, &s_cb2, fmi2False, fmi2True);
    assert_non_null(c);
    assert_int_equal(F2.SetupExperiment(c, fmi2False, 0, 0.0, fmi2False, 0), fmi2OK);
    assert_int_equal(F2.EnterInitializationMode(c), fmi2OK);
    assert_int_equal(F2.ExitInitializationMode(c), fmi2OK);
    return c;
}

static void s_outs2(fmi2Component c, double y[NOUT])
{
    fmi2ValueReference vr[NOUT];
    for (int i = 0; i < NOUT; i++)
        vr[i] = s_vr(F2.dir, s_out_names[i]);
    assert_int_equal(F2.GetReal(c, vr, NOUT, y), fmi2OK);
}

static void s_run2(fmi2Component c, double *t, double h, int n)
{
    for (int i = 0; i < n; i++) {
        fmi2Status st = F2.DoStep(c, *t, h, fmi2True);
        if (st != fmi2OK)
            fail_msg("fmi2DoStep(%.17g, %g): status %d: %s", *t, h, st, s_msg);
        *t += h;
    }
}

/* FMI 2 and FMI 3 are the same core: the same bits for the same steps. */
static void test_fmi2_sequence(void **state)
{
    (void)state;
    assert_string_equal(F2.GetVersion(), "2.0");
    fmi2Component c = s_new2();
    fmi3Instance in = s_new3();
    s_init3(in);
    double t2 = 0, t3 = 0, y2[NOUT], y3[NOUT];
    s_run2(c, &t2, 0.01, 100);
    s_run2(c, &t2, 0.03, 50);
    s_run3(in, &t3, 0.01, 100);
    s_run3(in, &t3, 0.03, 50);
    s_outs2(c, y2);
    s_outs3(in, y3);
    assert_same_outputs(y2, y3);
    double last = 0;
    assert_int_equal(F2.GetRealStatus(c, fmi2LastSuccessfulTime, &last), fmi2OK);
    assert_close(last, 2.5, 1e-9);

    /* state, serialized, bit for bit */
    fmi2FMUstate s = NULL;
    assert_int_equal(F2.GetFMUstate(c, &s), fmi2OK);
    double t_saved = t2, ref[NOUT], y[NOUT];
    s_run2(c, &t2, 0.03, 40);
    s_outs2(c, ref);
    size_t size = 0;
    assert_int_equal(F2.SerializedFMUstateSize(c, s, &size), fmi2OK);
    fmi2Byte *buf = malloc(size);
    assert_non_null(buf);
    assert_int_equal(F2.SerializeFMUstate(c, s, buf, size), fmi2OK);
    assert_int_equal(F2.SetFMUstate(c, s), fmi2OK);
    t2 = t_saved;
    s_run2(c, &t2, 0.03, 40);
    s_outs2(c, y);
    assert_same_outputs(y, ref);
    fmi2Component other = s_new2();
    fmi2FMUstate back = NULL;
    assert_int_equal(F2.DeSerializeFMUstate(other, buf, size, &back), fmi2OK);
    assert_int_equal(F2.SetFMUstate(other, back), fmi2OK);
    t2 = t_saved;
    s_run2(other, &t2, 0.03, 40);
    s_outs2(other, y);
    assert_same_outputs(y, ref);
    free(buf);
    assert_int_equal(F2.FreeFMUstate(c, &s), fmi2OK);
    assert_int_equal(F2.FreeFMUstate(other, &back), fmi2OK);
    assert_int_equal(F2.Terminate(c), fmi2OK);
    F2.FreeInstance(other);
    F2.FreeInstance(c);
    F3.FreeInstance(in);
}

static void test_fmi2_refusals(void **state)
{
    (void)state;
    s_log_clear();
    fmi2Component c =
        F2.Instantiate("capsule", fmi2CoSimulation, "{wrong}", NULL, &s_cb2, fmi2False, fmi2False);
    assert_null(c);
    assert_logged("GUID");
    c = F2.Instantiate("capsule", fmi2ModelExchange, F2.token, NULL, &s_cb2, fmi2False, fmi2False);
    assert_null(c);
    assert_logged("Co-Simulation");
    c = F2.Instantiate("capsule", fmi2CoSimulation, F2.token, NULL, &s_cb2, fmi2False, fmi2False);
    assert_non_null(c);
    assert_int_equal(F2.DoStep(c, 0, 0.01, fmi2True), fmi2Error); /* before initialization */
    assert_logged("not allowed");
    assert_int_equal(F2.EnterInitializationMode(c), fmi2OK);
    /* structural parameters are fixed parameters in FMI 2: set in initialization mode */
    fmi2ValueReference method = s_vr(F2.dir, "method");
    fmi2Integer dopri5 = 1;
    assert_int_equal(F2.SetInteger(c, &method, 1, &dopri5), fmi2OK);
    assert_int_equal(F2.ExitInitializationMode(c), fmi2OK);
    fmi2ValueReference vp = s_vr(F2.dir, "vp");
    double nan = NAN;
    assert_int_equal(F2.SetReal(c, &vp, 1, &nan), fmi2Error);
    assert_logged("vp");
    assert_int_equal(F2.DoStep(c, 0, -1, fmi2True), fmi2Error);
    assert_logged("step size");
    double dx[4];
    assert_int_equal(F2.GetDerivatives(c, dx, 4), fmi2Error);
    assert_logged("not supported");
    double t = 0;
    s_run2(c, &t, 0.01, 20);
    F2.FreeInstance(c);
}

/* An importer gone wrong: a long fixed-seed sequence of random calls with random arguments
 * (NaN, infinities, negative and huge steps, unknown references, calls out of order, garbled
 * serialized states). Every call answers OK or Error, nothing crashes (the sanitize preset
 * checks memory too), and after every accepted step the outputs are finite. */
static uint64_t s_rng = 0x2545f4914f6cdd1dull;

static uint32_t s_rand(void)
{
    s_rng ^= s_rng << 13;
    s_rng ^= s_rng >> 7;
    s_rng ^= s_rng << 17;
    return (uint32_t)(s_rng >> 11);
}

static double s_rand_value(void)
{
    static const double special[] = {NAN,    INFINITY, -INFINITY, 0.0,  -0.0, 1e300, -1e300,
                                     1e-300, 5e-324,   1.0,       -1.0, 2.0,  0.01};
    if (s_rand() % 3 == 0)
        return special[s_rand() % (sizeof special / sizeof special[0])];
    return ((double)s_rand() / 4294967296.0 - 0.5) * pow(10.0, (double)(s_rand() % 12) - 4);
}

/* What the random calls share: the instance, a state got from it, that state serialised. */
typedef struct s_fuzz3 {
    fmi3Instance in;
    fmi3FMUState st;
    size_t size;
    fmi3Byte *buf;
    int steps_ok;
} s_fuzz3;

/* Mostly sensible steps, so that the instance gets somewhere; an accepted one has finite
 * outputs. */
static fmi3Status s_random_step3(s_fuzz3 *f, int i, double x, double now)
{
    double h = s_rand() % 4 ? 0.001 * (1 + s_rand() % 50) : x;
    double t = s_rand() % 8 ? now : x;
    fmi3Status rc = s_step3(f->in, t, h);
    f->steps_ok += rc == fmi3OK;
    if (rc == fmi3OK) {
        double y[NOUT];
        s_outs3(f->in, y);
        for (int k = 0; k < NOUT; k++)
            if (!isfinite(y[k]))
                fail_msg("call %d: %s = %g after an accepted step", i, s_out_names[k], y[k]);
    }
    return rc;
}

/* Now and then a terminate, else the paper's values back (a random value may break a
 * relation, Fs >= Fc, which refuses every step until repaired). */
static fmi3Status s_random_repair3(fmi3Instance in)
{
    if (s_rand() % 64 == 0)
        return F3.Terminate(in);
    const char *names[] = {"m",  "k",     "sigma0", "sigma1",  "sigma2", "Fc", "Fs",
                           "vs", "alpha", "vd",     "v_stick", "v_reg",  "vp", "u"};
    const double paper[] = {1, 2, 2900, 107, 0, 2.94, 5.88, 0.1, 1, 0, 0, 1e-3, 2, 0};
    for (size_t k = 0; k < sizeof paper / sizeof paper[0]; k++)
        s_set3(in, names[k], paper[k]); /* refused outside the modes that allow it */
    return fmi3OK;
}

/* Calls 11 to 14: get, set, serialise and (now and then a bit flipped) deserialise a state. */
static fmi3Status s_random_state3(s_fuzz3 *f, unsigned call)
{
    fmi3Status rc = fmi3OK;
    if (call == 11) {
        rc = F3.GetFMUState(f->in, &f->st);
    } else if (call == 12) {
        rc = f->st ? F3.SetFMUState(f->in, f->st) : fmi3OK;
    } else if (call == 13) {
        if (f->st && F3.SerializedFMUStateSize(f->in, f->st, &f->size) == fmi3OK) {
            free(f->buf);
            f->buf = malloc(f->size);
            assert_non_null(f->buf);
            rc = F3.SerializeFMUState(f->in, f->st, f->buf, f->size);
        }
    } else if (f->buf) {
        fmi3FMUState d = NULL;
        if (s_rand() % 2)
            f->buf[s_rand() % f->size] ^= (fmi3Byte)(1u << (s_rand() % 8));
        rc = F3.DeserializeFMUState(f->in, f->buf, f->size, &d);
        if (rc == fmi3OK) {
            rc = F3.SetFMUState(f->in, d);
            assert_int_equal(F3.FreeFMUState(f->in, &d), fmi3OK);
        }
    }
    return rc;
}

/* One random call of the kind `call` (0 to 15) with a random value reference and value. */
static fmi3Status s_random_call3(s_fuzz3 *f, int i, unsigned call, fmi3ValueReference vr, double x,
                                 double now)
{
    fmi3Instance in = f->in;
    switch (call) {
    case 0:
        return F3.SetFloat64(in, &vr, 1, &x, 1);
    case 1: {
        double y;
        return F3.GetFloat64(in, &vr, 1, &y, 1);
    }
    case 2: {
        fmi3Int64 e = (fmi3Int64)(s_rand() % 6) - 1;
        return F3.SetInt64(in, &vr, 1, &e, 1);
    }
    case 3:
    case 4:
    case 5:
        return s_random_step3(f, i, x, now);
    case 6:
        return s_rand() % 4 ? F3.EnterInitializationMode(in, false, 0, 0, false, 0)
                            : F3.EnterInitializationMode(in, s_rand() % 2, x, x, s_rand() % 2, x);
    case 7:
        return F3.ExitInitializationMode(in);
    case 8:
        return s_rand() % 2 ? F3.EnterConfigurationMode(in) : F3.ExitConfigurationMode(in);
    case 9:
        return s_random_repair3(in);
    case 10:
        return s_rand() % 4 ? fmi3OK : F3.Reset(in);
    case 11:
    case 12:
    case 13:
    case 14:
        return s_random_state3(f, call);
    default:
        return s_rand() % 2 ? F3.EnterEventMode(in) : F3.EnterStepMode(in);
    }
}

static void test_fmi3_random_calls(void **state)
{
    (void)state;
    s_fuzz3 f = {s_new3(), NULL, 0, NULL, 0};
    int refused = 0;
    for (int i = 0; i < 20000; i++) {
        fmi3ValueReference vr = s_rand() % 32;
        double x = s_rand_value();
        double now = s_get3(f.in, "time");
        unsigned call = s_rand() % 16;
        fmi3Status rc = s_random_call3(&f, i, call, vr, x, now);
        if (rc != fmi3OK && rc != fmi3Error)
            fail_msg("call %d: status %d", i, rc);
        refused += rc == fmi3Error;
    }
    print_message("random calls: %d steps accepted, %d calls refused of 20000\n", f.steps_ok,
                  refused);
    assert_true(f.steps_ok > 1000 && refused > 1000); /* both paths taken, many times */
    free(f.buf);
    assert_int_equal(F3.FreeFMUState(f.in, &f.st), fmi3OK);
    F3.FreeInstance(f.in);
}

/* ---- the binaries and the ZIPs ------------------------------------------------------------- */

/* The function lists of FMI 3.0.2 and FMI 2.0.5. */
static const char *const s_fmi3_names[] = {"fmi3ActivateModelPartition",
                                           "fmi3CompletedIntegratorStep",
                                           "fmi3DeserializeFMUState",
                                           "fmi3DoStep",
                                           "fmi3EnterConfigurationMode",
                                           "fmi3EnterContinuousTimeMode",
                                           "fmi3EnterEventMode",
                                           "fmi3EnterInitializationMode",
                                           "fmi3EnterStepMode",
                                           "fmi3EvaluateDiscreteStates",
                                           "fmi3ExitConfigurationMode",
                                           "fmi3ExitInitializationMode",
                                           "fmi3FreeFMUState",
                                           "fmi3FreeInstance",
                                           "fmi3GetAdjointDerivative",
                                           "fmi3GetBinary",
                                           "fmi3GetBoolean",
                                           "fmi3GetClock",
                                           "fmi3GetContinuousStateDerivatives",
                                           "fmi3GetContinuousStates",
                                           "fmi3GetDirectionalDerivative",
                                           "fmi3GetEventIndicators",
                                           "fmi3GetFMUState",
                                           "fmi3GetFloat32",
                                           "fmi3GetFloat64",
                                           "fmi3GetInt16",
                                           "fmi3GetInt32",
                                           "fmi3GetInt64",
                                           "fmi3GetInt8",
                                           "fmi3GetIntervalDecimal",
                                           "fmi3GetIntervalFraction",
                                           "fmi3GetNominalsOfContinuousStates",
                                           "fmi3GetNumberOfContinuousStates",
                                           "fmi3GetNumberOfEventIndicators",
                                           "fmi3GetNumberOfVariableDependencies",
                                           "fmi3GetOutputDerivatives",
                                           "fmi3GetShiftDecimal",
                                           "fmi3GetShiftFraction",
                                           "fmi3GetString",
                                           "fmi3GetUInt16",
                                           "fmi3GetUInt32",
                                           "fmi3GetUInt64",
                                           "fmi3GetUInt8",
                                           "fmi3GetVariableDependencies",
                                           "fmi3GetVersion",
                                           "fmi3InstantiateCoSimulation",
                                           "fmi3InstantiateModelExchange",
                                           "fmi3InstantiateScheduledExecution",
                                           "fmi3Reset",
                                           "fmi3SerializeFMUState",
                                           "fmi3SerializedFMUStateSize",
                                           "fmi3SetBinary",
                                           "fmi3SetBoolean",
                                           "fmi3SetClock",
                                           "fmi3SetContinuousStates",
                                           "fmi3SetDebugLogging",
                                           "fmi3SetFMUState",
                                           "fmi3SetFloat32",
                                           "fmi3SetFloat64",
                                           "fmi3SetInt16",
                                           "fmi3SetInt32",
                                           "fmi3SetInt64",
                                           "fmi3SetInt8",
                                           "fmi3SetIntervalDecimal",
                                           "fmi3SetIntervalFraction",
                                           "fmi3SetShiftDecimal",
                                           "fmi3SetShiftFraction",
                                           "fmi3SetString",
                                           "fmi3SetTime",
                                           "fmi3SetUInt16",
                                           "fmi3SetUInt32",
                                           "fmi3SetUInt64",
                                           "fmi3SetUInt8",
                                           "fmi3Terminate",
                                           "fmi3UpdateDiscreteStates"};

static const char *const s_fmi2_names[] = {"fmi2CancelStep",
                                           "fmi2CompletedIntegratorStep",
                                           "fmi2DeSerializeFMUstate",
                                           "fmi2DoStep",
                                           "fmi2EnterContinuousTimeMode",
                                           "fmi2EnterEventMode",
                                           "fmi2EnterInitializationMode",
                                           "fmi2ExitInitializationMode",
                                           "fmi2FreeFMUstate",
                                           "fmi2FreeInstance",
                                           "fmi2GetBoolean",
                                           "fmi2GetBooleanStatus",
                                           "fmi2GetContinuousStates",
                                           "fmi2GetDerivatives",
                                           "fmi2GetDirectionalDerivative",
                                           "fmi2GetEventIndicators",
                                           "fmi2GetFMUstate",
                                           "fmi2GetInteger",
                                           "fmi2GetIntegerStatus",
                                           "fmi2GetNominalsOfContinuousStates",
                                           "fmi2GetReal",
                                           "fmi2GetRealOutputDerivatives",
                                           "fmi2GetRealStatus",
                                           "fmi2GetStatus",
                                           "fmi2GetString",
                                           "fmi2GetStringStatus",
                                           "fmi2GetTypesPlatform",
                                           "fmi2GetVersion",
                                           "fmi2Instantiate",
                                           "fmi2NewDiscreteStates",
                                           "fmi2Reset",
                                           "fmi2SerializeFMUstate",
                                           "fmi2SerializedFMUstateSize",
                                           "fmi2SetBoolean",
                                           "fmi2SetContinuousStates",
                                           "fmi2SetDebugLogging",
                                           "fmi2SetFMUstate",
                                           "fmi2SetInteger",
                                           "fmi2SetReal",
                                           "fmi2SetRealInputDerivatives",
                                           "fmi2SetString",
                                           "fmi2SetTime",
                                           "fmi2SetupExperiment",
                                           "fmi2Terminate"};

#define NELEM(a) (sizeof(a) / sizeof((a)[0]))

/* nm -D --defined-only: every FMI function, and (outside sanitizer builds, whose runtime adds
 * its own) nothing else; and libc and libm the only libraries needed. */
static void s_check_exports(const char *dir, const char *platform, const char *const *names,
                            size_t n)
{
    char so[512];
    snprintf(so, sizeof so, "%s/binaries/%s/lugre_capsule.so", dir, platform);
    char *argv[] = {LUGRE_NM, "-D", "--defined-only", so, NULL};
    proc_result r;
    assert_int_equal(proc_run(argv, &r, 60), 0);
    assert_int_equal(r.status, 0);
    size_t found = 0, other = 0;
    char *save = NULL;
    for (char *line = strtok_r(r.out, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        const char *sym = strrchr(line, ' ');
        sym = sym ? sym + 1 : line;
        int known = 0;
        for (size_t i = 0; i < n; i++)
            known |= strcmp(sym, names[i]) == 0;
        if (known) {
            found++;
        } else {
            other++;
            if (!LUGRE_SANITIZED)
                print_error("%s exports %s\n", so, sym);
        }
    }
    proc_result_free(&r);
    assert_int_equal(found, n);
    if (!LUGRE_SANITIZED)
        assert_int_equal(other, 0);
    /* self-contained: libc and libm only (a sanitized build: its runtime too) */
    char *dump[] = {LUGRE_OBJDUMP, "-p", so, NULL};
    assert_int_equal(proc_run(dump, &r, 60), 0);
    assert_int_equal(r.status, 0);
    int needed = 0;
    save = NULL;
    for (char *line = strtok_r(r.out, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        char lib[128];
        if (sscanf(line, " NEEDED %127s", lib) != 1)
            continue;
        needed++;
        int ok = strcmp(lib, "libc.so.6") == 0 || strcmp(lib, "libm.so.6") == 0 ||
                 (LUGRE_SANITIZED &&
                  (strncmp(lib, "libasan", 7) == 0 || strncmp(lib, "libubsan", 8) == 0));
        if (!ok)
            fail_msg("%s needs %s", so, lib);
    }
    proc_result_free(&r);
    assert_true(needed >= 1);
}

static void test_exports(void **state)
{
    (void)state;
    s_check_exports(F3.dir, "x86_64-linux", s_fmi3_names, NELEM(s_fmi3_names));
    s_check_exports(F2.dir, "linux64", s_fmi2_names, NELEM(s_fmi2_names));
}

static uint32_t s_le32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static uint16_t s_le16(const uint8_t *p)
{
    return (uint16_t)(p[0] | p[1] << 8);
}

/* The ZIP's central directory: deflate or store only, no encryption, no links, '/' separators,
 * no absolute or ./ or .. names, and the entries an importer looks for. */
static void s_check_zip(const char *path, const char *so_entry)
{
    size_t n = 0;
    uint8_t *z = fs_read_file(path, &n);
    assert_non_null(z);
    assert_true(n > 22);
    size_t eocd = n - 22; /* no archive comment */
    while (eocd > 0 && s_le32(z + eocd) != 0x06054b50u)
        eocd--;
    assert_int_equal(s_le32(z + eocd), 0x06054b50u);
    unsigned entries = s_le16(z + eocd + 10);
    size_t off = s_le32(z + eocd + 16);
    int have_md = 0, have_so = 0;
    for (unsigned i = 0; i < entries; i++) {
        assert_true(off + 46 <= n);
        assert_int_equal(s_le32(z + off), 0x02014b50u);
        unsigned made_by = s_le16(z + off + 4), flags = s_le16(z + off + 8);
        unsigned method = s_le16(z + off + 10);
        size_t name_len = s_le16(z + off + 28), extra = s_le16(z + off + 30);
        size_t comment = s_le16(z + off + 32);
        uint32_t ext_attr = s_le32(z + off + 38);
        char name[512];
        assert_true(name_len < sizeof name && off + 46 + name_len <= n);
        memcpy(name, z + off + 46, name_len);
        name[name_len] = '\0';
        if (method != 0 && method != 8)
            fail_msg("%s: %s: compression method %u", path, name, method);
        if (flags & 1u)
            fail_msg("%s: %s: encrypted", path, name);
        if (strchr(name, '\\') || name[0] == '/' || strncmp(name, "./", 2) == 0 ||
            strstr(name, "..") || name[0] == '.')
            fail_msg("%s: bad entry name '%s'", path, name);
        /* made on Unix: the upper half is st_mode (file type bits 0170000, a link 0120000) */
        if ((made_by >> 8) == 3 && ((ext_attr >> 16) & 0170000u) == 0120000u)
            fail_msg("%s: %s is a link", path, name);
        have_md |= strcmp(name, "modelDescription.xml") == 0;
        have_so |= strcmp(name, so_entry) == 0;
        off += 46 + name_len + extra + comment;
    }
    free(z);
    assert_true(have_md);
    assert_true(have_so);
}

static void test_zip_rules(void **state)
{
    (void)state;
    s_check_zip(LUGRE_FMU3_PATH, "binaries/x86_64-linux/lugre_capsule.so");
    s_check_zip(LUGRE_FMU2_PATH, "binaries/linux64/lugre_capsule.so");
}

static void test_xmllint(void **state)
{
    (void)state;
    const char *dirs[] = {F3.dir, F2.dir};
    for (int i = 0; i < 2; i++) {
        char md[512];
        snprintf(md, sizeof md, "%s/modelDescription.xml", dirs[i]);
        char *argv[] = {LUGRE_XMLLINT, "--noout", md, NULL};
        proc_result r;
        assert_int_equal(proc_run(argv, &r, 60), 0);
        if (r.status != 0)
            fail_msg("xmllint --noout %s: status %d: %s", md, r.status, r.err);
        proc_result_free(&r);
    }
}

/* docs/fmi.md's table of variables names every variable of modelDescription.xml with its
 * value reference, and no other. */
static void test_docs_table(void **state)
{
    (void)state;
    char path[512];
    snprintf(path, sizeof path, "%s/modelDescription.xml", F3.dir);
    char *md = (char *)fs_read_file(path, NULL);
    char *doc = (char *)fs_read_file(LUGRE_SOURCE_DIR "/docs/fmi.md", NULL);
    assert_non_null(md);
    assert_non_null(doc);
    int vars = 0, rows = 0;
    const char *key = " name=\"";
    for (const char *p = strstr(md, "<ModelVariables>"); p && (p = strstr(p, key)) != NULL;) {
        p += strlen(key);
        char name[64];
        unsigned vr;
        if (sscanf(p, "%63[^\"]\" valueReference=\"%u\"", name, &vr) != 2)
            continue;
        char row[128];
        snprintf(row, sizeof row, "\n| `%s` | %u |", name, vr);
        if (!strstr(doc, row))
            fail_msg("docs/fmi.md has no row '%s'", row + 1);
        vars++;
    }
    for (const char *p = doc; (p = strstr(p, "\n| `")) != NULL; p++)
        if (strstr(p, "` | ") && isdigit((unsigned char)*(strstr(p, "` | ") + 4)))
            rows++;
    assert_int_equal(vars, 26);
    assert_int_equal(rows, vars);
    free(md);
    free(doc);
}

/* ---- the trace against `lugre simulate` ---------------------------------------------------- */

/* lugre simulate and the FMU at the same settings (paper-fig4, dt = h = 0.01, bdf): the same
 * core stepping, so the same numbers, row by row; for an importer that adds up its step size
 * and for one on a grid of output points that asks t_{i+1} - t_i (fmusim does), which is 0.01
 * only to rounding. */
static void test_trace_vs_simulate(void **state)
{
    (void)state;
    char *argv[] = {LUGRE_CLI, "simulate", "--preset", "paper-fig4", "--until", "5",
                    "--dt",    "0.01",     "--csv",    "-",          "--quiet", NULL};
    proc_result r;
    assert_int_equal(proc_run(argv, &r, 120), 0);
    if (r.status != 0)
        fail_msg("lugre simulate: status %d: %s", r.status, r.err);
    enum { ROWS = 501 };
    static double csv[ROWS][8];
    char *save = NULL;
    char *line = strtok_r(r.out, "\n", &save);
    assert_non_null(line);
    assert_string_equal(line, "t,x,v,z,l,F,vp,u");
    int rows = 0;
    while ((line = strtok_r(NULL, "\n", &save)) != NULL) {
        assert_true(rows < ROWS);
        char *p = line;
        for (int i = 0; i < 8; i++) {
            csv[rows][i] = strtod(p, &p);
            if (*p == ',')
                p++;
        }
        rows++;
    }
    assert_int_equal(rows, ROWS);
    proc_result_free(&r);
    for (int grid = 0; grid < 2; grid++) {
        fmi3Instance in = s_new3();
        s_init3(in);
        double t = 0;
        for (int row = 0; row < ROWS; row++) {
            if (row > 0 && !grid) {
                s_run3(in, &t, 0.01, 1);
            } else if (row > 0) {
                double t0 = (row - 1) * 0.01, t1 = row * 0.01;
                assert_int_equal(s_step3(in, t0, t1 - t0), fmi3OK);
            }
            double y[NOUT], time = s_get3(in, "time");
            s_outs3(in, y);
            if (time != csv[row][0])
                fail_msg("%s importer, row %d: time %.17g, lugre simulate %.17g",
                         grid ? "grid" : "adding", row, time, csv[row][0]);
            for (int i = 0; i < NOUT; i++)
                if (memcmp(&y[i], &csv[row][1 + i], sizeof y[i]) != 0)
                    fail_msg("%s importer, row %d (t = %g): %s = %.17g, lugre simulate %.17g",
                             grid ? "grid" : "adding", row, csv[row][0], s_out_names[i], y[i],
                             csv[row][1 + i]);
        }
        F3.FreeInstance(in);
    }
}

/* ---- main ---------------------------------------------------------------------------------- */

static int s_setup(void **state)
{
    (void)state;
    if (fmu3_open(&F3, LUGRE_CMAKE, LUGRE_FMU3_PATH) != 0 ||
        fmu2_open(&F2, LUGRE_CMAKE, LUGRE_FMU2_PATH) != 0)
        return -1;
    return 0;
}

static int s_teardown(void **state)
{
    (void)state;
    fmu3_close(&F3);
    fmu2_close(&F2);
    return 0;
}

int main(int argc, char **argv)
{
    const struct CMUnitTest importer[] = {
        cmocka_unit_test(test_fmi3_sequence),     cmocka_unit_test(test_fmi3_step_size_change),
        cmocka_unit_test(test_fmi3_state),        cmocka_unit_test(test_fmi3_parameter_change),
        cmocka_unit_test(test_fmi3_structural),   cmocka_unit_test(test_fmi3_wrong_token),
        cmocka_unit_test(test_fmi3_out_of_order), cmocka_unit_test(test_fmi3_bad_input),
        cmocka_unit_test(test_fmi3_random_calls), cmocka_unit_test(test_fmi2_sequence),
        cmocka_unit_test(test_fmi2_refusals),     cmocka_unit_test(test_exports),
        cmocka_unit_test(test_zip_rules),         cmocka_unit_test(test_xmllint),
        cmocka_unit_test(test_docs_table),
    };
    const struct CMUnitTest simulate[] = {
        cmocka_unit_test(test_trace_vs_simulate),
    };
    if (argc > 1 && strcmp(argv[1], "simulate") == 0)
        return cmocka_run_group_tests_name("fmu_simulate", simulate, s_setup, s_teardown);
    return cmocka_run_group_tests_name("fmu", importer, s_setup, s_teardown);
}
