/* test_params.c: the parameter table, parsing, validation, presets, help text, solver options
 * and error names (params.c, solver_opts.c, error.c). References are the paper's Figure 4
 * values and the preset definitions written out by hand here, not read back from the table. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "lugre/sim.h"

#define ERRLEN 256

#define assert_dbl_eq(a, b)                                                                        \
    do {                                                                                           \
        double a_ = (a), b_ = (b);                                                                 \
        if (!(a_ == b_)) {                                                                         \
            print_error("%s = %.17g, expected %s = %.17g\n", #a, a_, #b, b_);                      \
            fail();                                                                                \
        }                                                                                          \
    } while (0)

#define assert_rel(a, b, rtol)                                                                     \
    do {                                                                                           \
        double a_ = (a), b_ = (b);                                                                 \
        if (!(fabs(a_ - b_) <= (rtol)*fabs(b_))) {                                                 \
            print_error("%s = %.17g, expected %s = %.17g (rtol %g)\n", #a, a_, #b, b_,             \
                        (double)(rtol));                                                           \
            fail();                                                                                \
        }                                                                                          \
    } while (0)

/* The field names the API documents, with the model member each one must address. */
static double *member(lugre_model *m, const char *name)
{
    static const struct {
        const char *name;
        size_t off;
    } map[] = {
        {"m", offsetof(lugre_model, p.m)},
        {"k", offsetof(lugre_model, p.k)},
        {"sigma0", offsetof(lugre_model, p.sigma0)},
        {"sigma1", offsetof(lugre_model, p.sigma1)},
        {"sigma2", offsetof(lugre_model, p.sigma2)},
        {"Fc", offsetof(lugre_model, p.Fc)},
        {"Fs", offsetof(lugre_model, p.Fs)},
        {"vs", offsetof(lugre_model, p.vs)},
        {"alpha", offsetof(lugre_model, p.alpha)},
        {"vd", offsetof(lugre_model, p.vd)},
        {"v_stick", offsetof(lugre_model, p.v_stick)},
        {"v_reg", offsetof(lugre_model, p.v_reg)},
        {"vp", offsetof(lugre_model, in.vp)},
        {"u", offsetof(lugre_model, in.u)},
        {"x0", offsetof(lugre_model, x0.x)},
        {"l0", offsetof(lugre_model, x0.l)},
        {"v0", offsetof(lugre_model, x0.v)},
        {"z0", offsetof(lugre_model, x0.z)},
    };
    for (size_t i = 0; i < sizeof map / sizeof map[0]; i++)
        if (strcmp(map[i].name, name) == 0)
            return (double *)((char *)m + map[i].off);
    return NULL;
}

static const char *const k_double_fields[] = {"m",  "k",  "sigma0", "sigma1", "sigma2",  "Fc",
                                              "Fs", "vs", "alpha",  "vd",     "v_stick", "v_reg",
                                              "vp", "u",  "x0",     "l0",     "v0",      "z0"};
#define N_DOUBLE_FIELDS (sizeof k_double_fields / sizeof k_double_fields[0])

/* The paper's Figure 4 case, written out by hand. */
static void paper_fig4(lugre_model *m)
{
    memset(m, 0, sizeof *m);
    m->p.law = LUGRE_LAW_LUGRE;
    m->p.m = 1.0;
    m->p.k = 2.0;
    m->p.sigma0 = 2900.0;
    m->p.sigma1 = 107.0;
    m->p.sigma2 = 0.0;
    m->p.Fc = 2.94;
    m->p.Fs = 5.88;
    m->p.vs = 0.1;
    m->p.alpha = 1.0;
    m->in.vp = 2.0;
    m->in.u = 0.0;
}

/* Number of members (law and every double) in which a and b differ; *which gets the last one. */
static int count_diffs(lugre_model *a, lugre_model *b, const char **which)
{
    int n = 0;
    if (a->p.law != b->p.law) {
        n++;
        *which = "law";
    }
    for (size_t i = 0; i < N_DOUBLE_FIELDS; i++)
        if (*member(a, k_double_fields[i]) != *member(b, k_double_fields[i])) {
            n++;
            *which = k_double_fields[i];
        }
    return n;
}

/* 1 when `name` occurs in `s` as a whole word (not inside a longer identifier). */
static int has_word(const char *s, const char *name)
{
    size_t n = strlen(name);
    for (const char *p = strstr(s, name); p; p = strstr(p + 1, name)) {
        int before = p > s && (p[-1] == '_' || (p[-1] >= 'a' && p[-1] <= 'z') ||
                               (p[-1] >= 'A' && p[-1] <= 'Z') || (p[-1] >= '0' && p[-1] <= '9'));
        char c = p[n];
        int after =
            c == '_' || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
        if (!before && !after)
            return 1;
    }
    return 0;
}

/* Every table entry has a name, unit and doc; names are unique and lugre_field_find finds them. */
static void test_field_table_complete(void **state)
{
    (void)state;
    size_t n = 0;
    const lugre_field *f = lugre_fields(&n);
    assert_non_null(f);
    assert_int_equal(n, N_DOUBLE_FIELDS + 1); /* the documented fields plus law */
    for (size_t i = 0; i < n; i++) {
        assert_non_null(f[i].name);
        assert_non_null(f[i].unit);
        assert_non_null(f[i].doc);
        assert_true(strlen(f[i].name) > 0);
        assert_true(strlen(f[i].unit) > 0);
        assert_true(strlen(f[i].doc) > 0);
        assert_ptr_equal(lugre_field_find(f[i].name), &f[i]);
        for (size_t j = 0; j < i; j++)
            assert_string_not_equal(f[i].name, f[j].name);
        assert_true(f[i].min <= f[i].max);
    }
    assert_non_null(lugre_field_find("law"));
    for (size_t i = 0; i < N_DOUBLE_FIELDS; i++)
        assert_non_null(lugre_field_find(k_double_fields[i]));
    assert_null(lugre_field_find("nope"));
    assert_null(lugre_field_find(""));
    assert_null(lugre_field_find(NULL));
}

/* Each field's offset and kind address the struct member of that name (map written by hand). */
static void test_field_offsets_and_kinds(void **state)
{
    (void)state;
    for (size_t i = 0; i < N_DOUBLE_FIELDS; i++) {
        const char *name = k_double_fields[i];
        const lugre_field *f = lugre_field_find(name);
        assert_non_null(f);
        assert_int_equal(f->is_law, 0);
        lugre_model m;
        memset(&m, 0, sizeof m);
        lugre_field_set(&m, f, 12.5 + (double)i);
        assert_dbl_eq(*member(&m, name), 12.5 + (double)i);
        assert_dbl_eq(lugre_field_get(&m, f), 12.5 + (double)i);
        lugre_model zero;
        memset(&zero, 0, sizeof zero);
        *member(&zero, name) = 12.5 + (double)i;
        assert_memory_equal(&m, &zero, sizeof m); /* nothing else was touched */
        lugre_field_kind want = LUGRE_FIELD_PARAM;
        if (strcmp(name, "vp") == 0 || strcmp(name, "u") == 0)
            want = LUGRE_FIELD_INPUT;
        else if (strcmp(name, "x0") == 0 || strcmp(name, "l0") == 0 || strcmp(name, "v0") == 0 ||
                 strcmp(name, "z0") == 0)
            want = LUGRE_FIELD_INIT;
        assert_int_equal(f->kind, want);
    }
    const lugre_field *law = lugre_field_find("law");
    assert_int_equal(law->is_law, 1);
    assert_int_equal(law->kind, LUGRE_FIELD_PARAM);
    lugre_model m;
    memset(&m, 0, sizeof m);
    lugre_field_set(&m, law, (double)LUGRE_LAW_STATIC);
    assert_int_equal(m.p.law, LUGRE_LAW_STATIC);
    assert_dbl_eq(lugre_field_get(&m, law), 2.0);
}

/* Defaults equal the paper's Figure 4 values (m=1 k=2 vp=2 sigma0=2900 sigma1=107 ...). */
static void test_defaults_are_paper_fig4(void **state)
{
    (void)state;
    lugre_model m;
    memset(&m, 0xA5, sizeof m);
    lugre_model_default(&m);
    assert_int_equal(m.p.law, LUGRE_LAW_LUGRE);
    assert_dbl_eq(m.p.m, 1.0);
    assert_dbl_eq(m.p.k, 2.0);
    assert_dbl_eq(m.in.vp, 2.0);
    assert_dbl_eq(m.in.u, 0.0);
    assert_dbl_eq(m.p.sigma0, 2900.0);
    assert_dbl_eq(m.p.sigma1, 107.0);
    assert_dbl_eq(m.p.sigma2, 0.0);
    assert_dbl_eq(m.p.Fc, 2.94);
    assert_dbl_eq(m.p.Fs, 5.88);
    assert_dbl_eq(m.p.vs, 0.1);
    assert_dbl_eq(m.p.alpha, 1.0);
    assert_dbl_eq(m.p.vd, 0.0);
    assert_dbl_eq(m.x0.x, 0.0);
    assert_dbl_eq(m.x0.l, 0.0);
    assert_dbl_eq(m.x0.v, 0.0);
    assert_dbl_eq(m.x0.z, 0.0);
    assert_true(m.p.v_reg > 0);
    /* the table's def column agrees with what lugre_model_default wrote */
    size_t n;
    const lugre_field *f = lugre_fields(&n);
    for (size_t i = 0; i < n; i++)
        assert_dbl_eq(lugre_field_get(&m, &f[i]), f[i].def);
    char err[ERRLEN] = "";
    assert_int_equal(lugre_model_validate(&m, err, sizeof err), LUGRE_OK);
}

/* Valid assignments change exactly the named member to the parsed value. */
static void test_set_valid(void **state)
{
    (void)state;
    static const struct {
        const char *text, *name;
        double want;
    } cases[] = {
        {"sigma2=0.5", "sigma2", 0.5},
        {"vp=-3", "vp", -3.0},
        {"k=0", "k", 0.0},
        {"m=1e-9", "m", 1e-9},
        {"Fs=1e9", "Fs", 1e9},
        {"alpha=10", "alpha", 10.0},
        {"x0=-2.5", "x0", -2.5},
        {"z0=1e-3", "z0", 1e-3},
        {"vd=0.25", "vd", 0.25},
        {"u=+4", "u", 4.0},
        {"sigma1=316.5", "sigma1", 316.5},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        lugre_model m, before;
        paper_fig4(&m);
        before = m;
        char err[ERRLEN] = "";
        int rc = lugre_model_set(&m, cases[i].text, err, sizeof err);
        if (rc != LUGRE_OK)
            print_error("'%s' -> %d (%s)\n", cases[i].text, rc, err);
        assert_int_equal(rc, LUGRE_OK);
        assert_dbl_eq(*member(&m, cases[i].name), cases[i].want);
        *member(&before, cases[i].name) = cases[i].want;
        const char *which = NULL;
        assert_int_equal(count_diffs(&m, &before, &which), 0);
    }
    lugre_model m;
    paper_fig4(&m);
    char err[ERRLEN];
    assert_int_equal(lugre_model_set(&m, "law=dahl", err, sizeof err), LUGRE_OK);
    assert_int_equal(m.p.law, LUGRE_LAW_DAHL);
    assert_int_equal(lugre_model_set(&m, "law=static", err, sizeof err), LUGRE_OK);
    assert_int_equal(m.p.law, LUGRE_LAW_STATIC);
    assert_int_equal(lugre_model_set(&m, "law=lugre", err, sizeof err), LUGRE_OK);
    assert_int_equal(m.p.law, LUGRE_LAW_LUGRE);
}

/* An unknown name is LUGRE_ENOTFOUND, names itself in the message and changes nothing. */
static void test_set_unknown_name(void **state)
{
    (void)state;
    lugre_model m, before;
    paper_fig4(&m);
    before = m;
    char err[ERRLEN] = "";
    assert_int_equal(lugre_model_set(&m, "nope=1", err, sizeof err), LUGRE_ENOTFOUND);
    assert_true(has_word(err, "nope"));
    assert_int_equal(lugre_model_set(&m, "sigma=1", err, sizeof err), LUGRE_ENOTFOUND);
    assert_int_equal(lugre_model_set(&m, "M=1", err, sizeof err), LUGRE_ENOTFOUND);
    assert_memory_equal(&m, &before, sizeof m);
}

/* Bad or out-of-range values are LUGRE_EINVAL, leave the model alone and name the field. */
static void test_set_invalid_value(void **state)
{
    (void)state;
    static const struct {
        const char *text, *field; /* field: the name the message must mention (NULL: none) */
    } cases[] = {
        {"m=0", "m"},
        {"m=-1", "m"},
        {"m=abc", "m"},
        {"m=", "m"},
        {"=3", NULL},
        {"m=nan", "m"},
        {"m=inf", "m"},
        {"m=-inf", "m"},
        {"m=1e999", "m"},
        {"m=1x", "m"},
        {"law=foo", "law"},
        {"law=1", "law"},
        {"law=", "law"},
        {"sigma0=0", "sigma0"},
        {"Fc=-1", "Fc"},
        {"vs=0", "vs"},
        {"alpha=10.5", "alpha"},
        {"alpha=0", "alpha"},
        {"k=-0.1", "k"},
        {"sigma2=-1", "sigma2"},
        {"v_reg=0", "v_reg"},
        {"vp=2e6", "vp"},
        {"z0=1e4", "z0"},
        {"m", NULL},
        {"", NULL},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        lugre_model m, before;
        paper_fig4(&m);
        before = m;
        char err[ERRLEN] = "";
        int rc = lugre_model_set(&m, cases[i].text, err, sizeof err);
        if (rc != LUGRE_EINVAL || err[0] == '\0' ||
            (cases[i].field && !has_word(err, cases[i].field)))
            print_error("'%s' -> %d, message '%s'\n", cases[i].text, rc, err);
        assert_int_equal(rc, LUGRE_EINVAL);
        assert_true(err[0] != '\0');
        if (cases[i].field)
            assert_true(has_word(err, cases[i].field));
        assert_memory_equal(&m, &before, sizeof m);
    }
    /* NULL assignment, and an error buffer far too small for the message */
    lugre_model m;
    paper_fig4(&m);
    char err[ERRLEN];
    assert_int_equal(lugre_model_set(&m, NULL, err, sizeof err), LUGRE_EINVAL);
    char tiny[6];
    memset(tiny, 'X', sizeof tiny);
    assert_int_equal(lugre_model_set(&m, "sigma0=abc", tiny, 4), LUGRE_EINVAL);
    assert_int_equal(tiny[3], '\0');
    assert_int_equal(tiny[4], 'X');
    assert_int_equal(tiny[5], 'X');
}

/* Law names are lugre, dahl, static; name <-> id round trip; NULL / ENOTFOUND otherwise. */
static void test_law_names(void **state)
{
    (void)state;
    static const char *const names[LUGRE_LAW_COUNT] = {"lugre", "dahl", "static"};
    for (int i = 0; i < LUGRE_LAW_COUNT; i++) {
        assert_string_equal(lugre_law_name((lugre_law_id)i), names[i]);
        lugre_law_id id = LUGRE_LAW_COUNT;
        assert_int_equal(lugre_law_from_name(names[i], &id), LUGRE_OK);
        assert_int_equal(id, i);
        assert_non_null(lugre_law((lugre_law_id)i));
        assert_string_equal(lugre_law((lugre_law_id)i)->name, names[i]);
    }
    assert_null(lugre_law_name(LUGRE_LAW_COUNT));
    assert_null(lugre_law_name((lugre_law_id)-1));
    assert_null(lugre_law(LUGRE_LAW_COUNT));
    lugre_law_id id = LUGRE_LAW_DAHL;
    assert_int_equal(lugre_law_from_name("foo", &id), LUGRE_ENOTFOUND);
    assert_int_equal(lugre_law_from_name("", &id), LUGRE_ENOTFOUND);
    assert_int_equal(lugre_law_from_name(NULL, &id), LUGRE_ENOTFOUND);
    assert_int_equal(id, LUGRE_LAW_DAHL); /* untouched on failure */
}

/* Validation: Fs < Fc is rejected naming Fs and Fc; Fs == Fc is allowed; ranges of every kind. */
static void test_validate(void **state)
{
    (void)state;
    char err[ERRLEN];
    lugre_model m;
    paper_fig4(&m);
    m.p.v_reg = 1e-3;
    assert_int_equal(lugre_model_validate(&m, err, sizeof err), LUGRE_OK);

    m.p.Fs = 2.0; /* below Fc = 2.94 */
    err[0] = '\0';
    assert_int_equal(lugre_model_validate(&m, err, sizeof err), LUGRE_EINVAL);
    assert_true(has_word(err, "Fs"));
    assert_true(has_word(err, "Fc"));
    assert_int_equal(lugre_params_validate(&m.p, err, sizeof err), LUGRE_EINVAL);

    m.p.Fs = m.p.Fc; /* equal: no Stribeck dip, allowed */
    assert_int_equal(lugre_model_validate(&m, err, sizeof err), LUGRE_OK);

    static const struct {
        const char *field;
        double value;
    } bad[] = {
        {"m", 0.0},     {"m", -1.0},   {"m", NAN},       {"sigma0", INFINITY}, {"vs", 0.0},
        {"alpha", 0.0}, {"alpha", 11}, {"sigma1", -1.0}, {"vp", 1e7},          {"vp", NAN},
        {"u", -2e9},    {"x0", NAN},   {"l0", 2e9},      {"v0", -INFINITY},    {"z0", 1e4},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        paper_fig4(&m);
        m.p.v_reg = 1e-3;
        *member(&m, bad[i].field) = bad[i].value;
        err[0] = '\0';
        int rc = lugre_model_validate(&m, err, sizeof err);
        if (rc != LUGRE_EINVAL || !has_word(err, bad[i].field))
            print_error("%s = %g -> %d '%s'\n", bad[i].field, bad[i].value, rc, err);
        assert_int_equal(rc, LUGRE_EINVAL);
        assert_true(has_word(err, bad[i].field));
    }
    paper_fig4(&m);
    m.p.v_reg = 1e-3;
    m.p.law = LUGRE_LAW_COUNT;
    assert_int_equal(lugre_model_validate(&m, err, sizeof err), LUGRE_EINVAL);
    assert_true(has_word(err, "law"));

    lugre_inputs in = {.vp = 1.0, .u = 0.0};
    assert_int_equal(lugre_inputs_validate(&in, err, sizeof err), LUGRE_OK);
    in.u = NAN;
    assert_int_equal(lugre_inputs_validate(&in, err, sizeof err), LUGRE_EINVAL);
    assert_true(has_word(err, "u"));
}

/* Every preset has a name and doc, loads, validates; the documented presets all exist. */
static void test_presets_load_and_validate(void **state)
{
    (void)state;
    static const char *const expected[] = {
        "paper-fig4",       "canudas1995",       "paper-sigma2-0.2",
        "paper-sigma2-0.5", "paper-sigma2-crit", "paper-vp-0.2",
        "paper-vp-fast",    "paper-k-0.5",       "paper-k-8"};
    size_t n = 0;
    const lugre_preset *ps = lugre_presets(&n);
    assert_non_null(ps);
    assert_true(n >= sizeof expected / sizeof expected[0]);
    for (size_t i = 0; i < n; i++) {
        assert_non_null(ps[i].name);
        assert_non_null(ps[i].doc);
        assert_true(strlen(ps[i].doc) > 0);
        for (size_t j = 0; j < i; j++)
            assert_string_not_equal(ps[i].name, ps[j].name);
        lugre_model m;
        char err[ERRLEN] = "";
        int rc = lugre_model_preset(&m, ps[i].name, err, sizeof err);
        if (rc != LUGRE_OK)
            print_error("preset %s -> %d (%s)\n", ps[i].name, rc, err);
        assert_int_equal(rc, LUGRE_OK);
        rc = lugre_model_validate(&m, err, sizeof err);
        if (rc != LUGRE_OK)
            print_error("preset %s invalid: %s\n", ps[i].name, err);
        assert_int_equal(rc, LUGRE_OK);
    }
    for (size_t e = 0; e < sizeof expected / sizeof expected[0]; e++) {
        int found = 0;
        for (size_t i = 0; i < n; i++)
            found |= strcmp(ps[i].name, expected[e]) == 0;
        if (!found)
            print_error("preset %s missing\n", expected[e]);
        assert_true(found);
    }
    /* paper-fig4 is exactly the defaults */
    lugre_model a, b;
    char err[ERRLEN];
    assert_int_equal(lugre_model_preset(&a, "paper-fig4", err, sizeof err), LUGRE_OK);
    lugre_model_default(&b);
    assert_memory_equal(&a, &b, sizeof a);
}

/* canudas1995: sigma0=1e5, sigma1=sqrt(1e5), sigma2=0.4, Fc=1, Fs=1.5, vs=1e-3, alpha=2, vp=0.1. */
static void test_preset_canudas1995(void **state)
{
    (void)state;
    lugre_model m;
    char err[ERRLEN];
    assert_int_equal(lugre_model_preset(&m, "canudas1995", err, sizeof err), LUGRE_OK);
    assert_int_equal(m.p.law, LUGRE_LAW_LUGRE);
    assert_dbl_eq(m.p.sigma0, 1e5);
    assert_rel(m.p.sigma1, sqrt(1e5), 1e-15);
    assert_dbl_eq(m.p.sigma2, 0.4);
    assert_dbl_eq(m.p.Fc, 1.0);
    assert_dbl_eq(m.p.Fs, 1.5);
    assert_dbl_eq(m.p.vs, 0.001);
    assert_dbl_eq(m.p.alpha, 2.0);
    assert_dbl_eq(m.in.vp, 0.1);
    assert_dbl_eq(m.p.m, 1.0);
    assert_dbl_eq(m.p.k, 2.0);
    assert_dbl_eq(m.x0.x, 0.0);
    assert_dbl_eq(m.x0.l, 0.0);
    assert_dbl_eq(m.x0.v, 0.0);
    assert_dbl_eq(m.x0.z, 0.0);
}

/* The study presets differ from paper-fig4 in exactly one value, the documented one. */
static void test_preset_studies_change_one_value(void **state)
{
    (void)state;
    const struct {
        const char *preset, *field;
        double want;
    } cases[] = {
        {"paper-sigma2-0.2", "sigma2", 0.2},
        {"paper-sigma2-0.5", "sigma2", 0.5},
        {"paper-sigma2-crit", "sigma2", 2.0 * sqrt(2.0)},
        {"paper-vp-0.2", "vp", 0.2},
        {"paper-vp-fast", "vp", 2.3 * sqrt(2.0)},
        {"paper-k-0.5", "k", 0.5},
        {"paper-k-8", "k", 8.0},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        lugre_model m, ref;
        char err[ERRLEN];
        assert_int_equal(lugre_model_preset(&m, cases[i].preset, err, sizeof err), LUGRE_OK);
        paper_fig4(&ref);
        ref.p.v_stick = m.p.v_stick; /* not a paper value: compared against the defaults below */
        ref.p.v_reg = m.p.v_reg;
        const char *which = NULL;
        int nd = count_diffs(&m, &ref, &which);
        if (nd != 1 || strcmp(which, cases[i].field) != 0)
            print_error("%s: %d differences, last %s\n", cases[i].preset, nd, which ? which : "-");
        assert_int_equal(nd, 1);
        assert_string_equal(which, cases[i].field);
        assert_rel(*member(&m, cases[i].field), cases[i].want, 1e-15);
        lugre_model def;
        lugre_model_default(&def);
        assert_dbl_eq(m.p.v_stick, def.p.v_stick);
        assert_dbl_eq(m.p.v_reg, def.p.v_reg);
    }
}

/* Unknown (and NULL) preset names are LUGRE_ENOTFOUND with the name in the message. */
static void test_preset_unknown(void **state)
{
    (void)state;
    lugre_model m;
    char err[ERRLEN] = "";
    assert_int_equal(lugre_model_preset(&m, "no-such-preset", err, sizeof err), LUGRE_ENOTFOUND);
    assert_non_null(strstr(err, "no-such-preset"));
    assert_int_equal(lugre_model_preset(&m, "", err, sizeof err), LUGRE_ENOTFOUND);
    assert_int_equal(lugre_model_preset(&m, "PAPER-FIG4", err, sizeof err), LUGRE_ENOTFOUND);
    assert_int_equal(lugre_model_preset(&m, NULL, err, sizeof err), LUGRE_ENOTFOUND);
}

/* Help lists every field on its own line; the return value is the full length (snprintf). */
static void test_fields_help_full(void **state)
{
    (void)state;
    int need = lugre_fields_help(NULL, 0);
    assert_true(need > 0);
    char buf[8192];
    assert_true((size_t)need < sizeof buf);
    memset(buf, 'X', sizeof buf);
    assert_int_equal(lugre_fields_help(buf, sizeof buf), need);
    assert_int_equal(strlen(buf), (size_t)need);
    size_t n;
    const lugre_field *f = lugre_fields(&n);
    size_t lines = 0;
    for (const char *p = buf; *p; p++)
        lines += *p == '\n';
    assert_int_equal(lines, n);
    /* each line mentions its field's name as a word, in table order */
    const char *line = buf;
    for (size_t i = 0; i < n; i++) {
        const char *nl = strchr(line, '\n');
        assert_non_null(nl);
        char one[512];
        size_t len = (size_t)(nl - line);
        assert_true(len < sizeof one);
        memcpy(one, line, len);
        one[len] = '\0';
        if (!has_word(one, f[i].name))
            print_error("help line %zu lacks %s: '%s'\n", i, f[i].name, one);
        assert_true(has_word(one, f[i].name));
        line = nl + 1;
    }
    /* exact size works too */
    char *exact = buf + 4096;
    assert_true((size_t)need + 1 <= 4096);
    assert_int_equal(lugre_fields_help(exact, (size_t)need + 1), need);
    assert_int_equal(strlen(exact), (size_t)need);
    assert_memory_equal(exact, buf, (size_t)need);
}

/* A small buffer gets a NUL-terminated prefix, nothing past len, and the full length back. */
static void test_fields_help_truncates(void **state)
{
    (void)state;
    int need = lugre_fields_help(NULL, 0);
    assert_true(need > 40);
    char full[8192];
    assert_int_equal(lugre_fields_help(full, sizeof full), need);
    const size_t sizes[] = {1, 2, 7, 16, 33, 100, (size_t)need - 1, (size_t)need};
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        size_t len = sizes[i];
        char buf[8192 + 16];
        memset(buf, 'X', sizeof buf);
        assert_int_equal(lugre_fields_help(buf, len), need);
        assert_int_equal(buf[len - 1], '\0');
        assert_int_equal(strlen(buf), len - 1);
        assert_memory_equal(buf, full, len - 1);
        for (size_t j = len; j < len + 16; j++)
            assert_int_equal(buf[j], 'X');
    }
    char guard[4];
    memset(guard, 'X', sizeof guard);
    assert_int_equal(lugre_fields_help(guard, 0), need); /* len 0: nothing written */
    for (size_t j = 0; j < sizeof guard; j++)
        assert_int_equal(guard[j], 'X');
}

/* The stick threshold is v_stick when > 0, else vs / 2. */
static void test_stick_threshold(void **state)
{
    (void)state;
    lugre_model m;
    paper_fig4(&m);
    m.p.v_stick = 0;
    assert_rel(lugre_stick_threshold(&m.p), 0.05, 1e-15);
    m.p.vs = 0.001;
    assert_rel(lugre_stick_threshold(&m.p), 0.0005, 1e-15);
    m.p.v_stick = 0.3;
    assert_dbl_eq(lugre_stick_threshold(&m.p), 0.3);
    m.p.v_stick = 1e-7;
    assert_dbl_eq(lugre_stick_threshold(&m.p), 1e-7);
}

/* Default solver options validate; each bad field is rejected and named. */
static void test_solver_opts(void **state)
{
    (void)state;
    char err[ERRLEN];
    lugre_solver_opts d;
    memset(&d, 0x5A, sizeof d);
    lugre_solver_opts_default(&d);
    assert_int_equal(lugre_solver_opts_validate(&d, err, sizeof err), LUGRE_OK);
    assert_true(d.dt > 0);
    assert_true(d.rtol > 0 && d.rtol < 1);
    assert_true(d.atol > 0);
    assert_non_null(lugre_method_name(d.method));

    lugre_solver_opts o = d;
    o.fixed_step = o.dt; /* equal to dt is allowed */
    assert_int_equal(lugre_solver_opts_validate(&o, err, sizeof err), LUGRE_OK);
    o.method = LUGRE_METHOD_RK4;
    o.fixed_step = o.dt / 10;
    assert_int_equal(lugre_solver_opts_validate(&o, err, sizeof err), LUGRE_OK);

    static const char *const field[] = {"dt",         "dt",     "dt",    "dt",
                                        "rtol",       "rtol",   "atol",  "fixed_step",
                                        "fixed_step", "method", "method"};
    for (size_t i = 0; i < sizeof field / sizeof field[0]; i++) {
        o = d;
        switch (i) {
        case 0:
            o.dt = 0;
            break;
        case 1:
            o.dt = -0.01;
            break;
        case 2:
            o.dt = NAN;
            break;
        case 3:
            o.dt = INFINITY;
            break;
        case 4:
            o.rtol = NAN;
            break;
        case 5:
            o.rtol = 0;
            break;
        case 6:
            o.atol = -1;
            break;
        case 7:
            o.fixed_step = 2 * o.dt;
            break;
        case 8:
            o.fixed_step = -1e-3;
            break;
        case 9:
            o.method = LUGRE_METHOD_COUNT;
            break;
        default:
            o.method = (lugre_method)99;
            break;
        }
        err[0] = '\0';
        int rc = lugre_solver_opts_validate(&o, err, sizeof err);
        if (rc != LUGRE_EINVAL || !has_word(err, field[i]))
            print_error("case %zu (%s) -> %d '%s'\n", i, field[i], rc, err);
        assert_int_equal(rc, LUGRE_EINVAL);
        assert_true(has_word(err, field[i]));
    }
}

/* Method names bdf, dopri5, dirk, rk4 round trip; unknown names and ids are refused. */
static void test_method_names(void **state)
{
    (void)state;
    static const char *const names[LUGRE_METHOD_COUNT] = {"bdf", "dopri5", "dirk", "rk4"};
    for (int i = 0; i < LUGRE_METHOD_COUNT; i++) {
        assert_string_equal(lugre_method_name((lugre_method)i), names[i]);
        lugre_method m = LUGRE_METHOD_COUNT;
        assert_int_equal(lugre_method_from_name(names[i], &m), LUGRE_OK);
        assert_int_equal(m, i);
        assert_int_equal(lugre_method_from_name(lugre_method_name(m), &m), LUGRE_OK);
        assert_int_equal(m, i);
    }
    assert_null(lugre_method_name(LUGRE_METHOD_COUNT));
    lugre_method m = LUGRE_METHOD_DIRK;
    assert_int_equal(lugre_method_from_name("euler", &m), LUGRE_ENOTFOUND);
    assert_int_equal(lugre_method_from_name("BDF", &m), LUGRE_ENOTFOUND);
    assert_int_equal(lugre_method_from_name("", &m), LUGRE_ENOTFOUND);
    assert_int_equal(lugre_method_from_name(NULL, &m), LUGRE_ENOTFOUND);
    assert_int_equal(m, LUGRE_METHOD_DIRK);
}

/* lugre_strerror names each of the 15 codes distinctly and says "unknown error" otherwise. */
static void test_strerror(void **state)
{
    (void)state;
    const char *seen[15];
    for (int code = 0; code >= LUGRE_EINTERNAL; code--) {
        const char *s = lugre_strerror(code);
        assert_non_null(s);
        assert_true(strlen(s) > 0);
        assert_string_not_equal(s, "unknown error");
        for (int j = 0; j < -code; j++)
            assert_string_not_equal(s, seen[j]);
        seen[-code] = s;
    }
    assert_int_equal(LUGRE_EINTERNAL, -14);
    assert_string_equal(lugre_strerror(LUGRE_OK), "ok");
    const int others[] = {1, 2, -15, -100, 12345, INT_MAX, INT_MIN};
    for (size_t i = 0; i < sizeof others / sizeof others[0]; i++)
        assert_string_equal(lugre_strerror(others[i]), "unknown error");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_field_table_complete),
        cmocka_unit_test(test_field_offsets_and_kinds),
        cmocka_unit_test(test_defaults_are_paper_fig4),
        cmocka_unit_test(test_set_valid),
        cmocka_unit_test(test_set_unknown_name),
        cmocka_unit_test(test_set_invalid_value),
        cmocka_unit_test(test_law_names),
        cmocka_unit_test(test_validate),
        cmocka_unit_test(test_presets_load_and_validate),
        cmocka_unit_test(test_preset_canudas1995),
        cmocka_unit_test(test_preset_studies_change_one_value),
        cmocka_unit_test(test_preset_unknown),
        cmocka_unit_test(test_fields_help_full),
        cmocka_unit_test(test_fields_help_truncates),
        cmocka_unit_test(test_stick_threshold),
        cmocka_unit_test(test_solver_opts),
        cmocka_unit_test(test_method_names),
        cmocka_unit_test(test_strerror),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
