/* params.c: the one parameter table (name, unit, default, range, doc) that drives parsing,
 * validation and help, and the presets built on it. Defaults are the paper's Figure 4 case. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugre/sim.h"

#define P(member) LUGRE_FIELD_PARAM, offsetof(lugre_model, p.member)
#define I(member) LUGRE_FIELD_INPUT, offsetof(lugre_model, in.member)
#define S(member) LUGRE_FIELD_INIT, offsetof(lugre_model, x0.member)

static const lugre_field s_fields[] = {
    {"law", "-", P(law), 1, 0, 0, LUGRE_LAW_COUNT - 1, 0,
     "friction law: lugre (eq. 1-2, 5), dahl (eq. 3), static (eq. 4, sign regularised)"},
    {"m", "kg", P(m), 0, 1.0, 0, 1e6, 1, "capsule mass"},
    {"k", "N/m", P(k), 0, 2.0, 0, 1e9, 0, "pulling-spring stiffness"},
    {"sigma0", "N/m", P(sigma0), 0, 2900.0, 0, 1e10, 1, "bristle stiffness"},
    {"sigma1", "N s/m", P(sigma1), 0, 107.0, 0, 1e8, 0, "bristle (micro) damping"},
    {"sigma2", "N s/m", P(sigma2), 0, 0.0, 0, 1e8, 0, "viscous damping f(v) = sigma2 v"},
    {"Fc", "N", P(Fc), 0, 2.94, 0, 1e9, 1, "Coulomb friction force"},
    {"Fs", "N", P(Fs), 0, 5.88, 0, 1e9, 1, "stiction force (Fs >= Fc)"},
    {"vs", "m/s", P(vs), 0, 0.1, 0, 1e6, 1, "Stribeck velocity"},
    {"alpha", "-", P(alpha), 0, 1.0, 0, 10, 1, "Stribeck exponent"},
    {"vd", "m/s", P(vd), 0, 0.0, 0, 1e6, 0,
     "sigma1(v) = sigma1 exp(-(v/vd)^2) when > 0; 0 keeps sigma1 constant"},
    {"v_stick", "m/s", P(v_stick), 0, 0.0, 0, 1e6, 0,
     "stick threshold on |v| for events and metrics; 0 = automatic, vs/2"},
    {"v_reg", "m/s", P(v_reg), 0, 1e-3, 0, 1e3, 1, "sign regularisation of the static law"},
    {"vp", "m/s", I(vp), 0, 2.0, -1e6, 1e6, 0, "pulling velocity (input)"},
    {"u", "N", I(u), 0, 0.0, -1e9, 1e9, 0, "external force on the capsule (input)"},
    {"x0", "m", S(x), 0, 0.0, -1e9, 1e9, 0, "initial position"},
    {"l0", "m", S(l), 0, 0.0, -1e9, 1e9, 0, "initial spring elongation"},
    {"v0", "m/s", S(v), 0, 0.0, -1e6, 1e6, 0, "initial velocity"},
    {"z0", "m", S(z), 0, 0.0, -1e3, 1e3, 0, "initial bristle deflection"},
};

#undef P
#undef I
#undef S

#define NFIELDS (sizeof s_fields / sizeof s_fields[0])

static const char *const s_law_names[LUGRE_LAW_COUNT] = {"lugre", "dahl", "static"};

/* The paper's studies (section 2) are the Figure 4 case with one parameter changed. */
static const lugre_preset s_presets[] = {
    {"paper-fig4", "the paper's Figure 4: m=1 k=2 vp=2 sigma0=2900 sigma1=107, at rest", ""},
    {"canudas1995", "the classic set of Canudas de Wit et al. (1995)",
     "sigma0=1e5 sigma1=316.22776601683796 sigma2=0.4 Fc=1 Fs=1.5 vs=0.001 alpha=2 m=1 k=2 "
     "vp=0.1"},
    {"paper-sigma2-0.2", "Figure 5a/6a: viscous damping sigma2 = 0.2", "sigma2=0.2"},
    {"paper-sigma2-0.5", "Figure 5b/6b: viscous damping sigma2 = 0.5", "sigma2=0.5"},
    {"paper-sigma2-crit", "the claimed critical damping sigma2 = 2 sqrt 2 = 2 sqrt(k m)",
     "sigma2=2.8284271247461903"},
    {"paper-vp-0.2", "Figure 7: slow pulling, vp = 0.2", "vp=0.2"},
    {"paper-vp-fast", "Figure 7: fast pulling, vp = 2.3 sqrt 2", "vp=3.2526911934581184"},
    {"paper-k-0.5", "Figure 8: soft spring, k = 0.5", "k=0.5"},
    {"paper-k-8", "Figure 8: stiff spring, k = 8", "k=8"},
};

#define NPRESETS (sizeof s_presets / sizeof s_presets[0])

const lugre_field *lugre_fields(size_t *count)
{
    if (count)
        *count = NFIELDS;
    return s_fields;
}

const lugre_field *lugre_field_find(const char *name)
{
    if (!name)
        return NULL;
    for (size_t i = 0; i < NFIELDS; i++)
        if (strcmp(s_fields[i].name, name) == 0)
            return &s_fields[i];
    return NULL;
}

const char *lugre_law_name(lugre_law_id id)
{
    return (id >= 0 && id < LUGRE_LAW_COUNT) ? s_law_names[id] : NULL;
}

int lugre_law_from_name(const char *name, lugre_law_id *out)
{
    for (int i = 0; name && i < LUGRE_LAW_COUNT; i++)
        if (strcmp(name, s_law_names[i]) == 0) {
            *out = (lugre_law_id)i;
            return LUGRE_OK;
        }
    return LUGRE_ENOTFOUND;
}

double lugre_field_get(const lugre_model *m, const lugre_field *f)
{
    const char *base = (const char *)m + f->offset;
    if (f->is_law) {
        lugre_law_id id;
        memcpy(&id, base, sizeof id);
        return (double)id;
    }
    double v;
    memcpy(&v, base, sizeof v);
    return v;
}

void lugre_field_set(lugre_model *m, const lugre_field *f, double value)
{
    char *base = (char *)m + f->offset;
    if (f->is_law) {
        lugre_law_id id = (lugre_law_id)(int)value;
        memcpy(base, &id, sizeof id);
    } else {
        memcpy(base, &value, sizeof value);
    }
}

static int s_check_range(const lugre_field *f, double v, char *err, size_t errlen)
{
    if (!isfinite(v)) {
        snprintf(err, errlen, "%s: must be a finite number", f->name);
        return LUGRE_EINVAL;
    }
    if (f->is_law) {
        if (v != floor(v) || v < f->min || v > f->max) {
            snprintf(err, errlen, "%s: unknown law (lugre, dahl, static)", f->name);
            return LUGRE_EINVAL;
        }
        return LUGRE_OK;
    }
    if (v < f->min || v > f->max || (f->min_open && v == f->min)) {
        snprintf(err, errlen, "%s = %g is out of range %c%g, %g] %s", f->name, v,
                 f->min_open ? '(' : '[', f->min, f->max, f->unit);
        return LUGRE_EINVAL;
    }
    return LUGRE_OK;
}

int lugre_model_set(lugre_model *m, const char *assignment, char *err, size_t errlen)
{
    char name[64];
    const char *eq = assignment ? strchr(assignment, '=') : NULL;
    if (!eq || eq == assignment) {
        snprintf(err, errlen, "'%s': expected name=value", assignment ? assignment : "");
        return LUGRE_EINVAL;
    }
    if ((size_t)(eq - assignment) >= sizeof name) {
        snprintf(err, errlen, "%.*s...: unknown parameter", 32, assignment);
        return LUGRE_ENOTFOUND;
    }
    memcpy(name, assignment, (size_t)(eq - assignment));
    name[eq - assignment] = '\0';
    const lugre_field *f = lugre_field_find(name);
    if (!f) {
        snprintf(err, errlen, "%s: unknown parameter (see --help-params)", name);
        return LUGRE_ENOTFOUND;
    }
    const char *text = eq + 1;
    double v;
    if (f->is_law) {
        lugre_law_id id;
        if (lugre_law_from_name(text, &id) != LUGRE_OK) {
            snprintf(err, errlen, "law: '%s' is not one of lugre, dahl, static", text);
            return LUGRE_EINVAL;
        }
        v = (double)id;
    } else {
        char *end = NULL;
        errno = 0;
        v = strtod(text, &end);
        /* underflow to a subnormal or zero is a value; only overflow is out of reach */
        if (end == text || *end != '\0' || (errno == ERANGE && fabs(v) == HUGE_VAL)) {
            snprintf(err, errlen, "%s: '%s' is not a number", name, text);
            return LUGRE_EINVAL;
        }
    }
    int rc = s_check_range(f, v, err, errlen);
    if (rc == LUGRE_OK)
        lugre_field_set(m, f, v);
    return rc;
}

static int s_validate_kind(const lugre_model *m, int kind, char *err, size_t errlen)
{
    for (size_t i = 0; i < NFIELDS; i++) {
        if (kind >= 0 && (int)s_fields[i].kind != kind)
            continue;
        int rc = s_check_range(&s_fields[i], lugre_field_get(m, &s_fields[i]), err, errlen);
        if (rc != LUGRE_OK)
            return rc;
    }
    return LUGRE_OK;
}

int lugre_params_validate(const lugre_params *p, char *err, size_t errlen)
{
    lugre_model m;
    lugre_model_default(&m);
    m.p = *p;
    int rc = s_validate_kind(&m, LUGRE_FIELD_PARAM, err, errlen);
    if (rc != LUGRE_OK)
        return rc;
    if (p->Fs < p->Fc) {
        snprintf(err, errlen, "Fs = %g must not be below Fc = %g", p->Fs, p->Fc);
        return LUGRE_EINVAL;
    }
    return LUGRE_OK;
}

int lugre_inputs_validate(const lugre_inputs *in, char *err, size_t errlen)
{
    lugre_model m;
    lugre_model_default(&m);
    m.in = *in;
    return s_validate_kind(&m, LUGRE_FIELD_INPUT, err, errlen);
}

int lugre_model_validate(const lugre_model *m, char *err, size_t errlen)
{
    int rc = lugre_params_validate(&m->p, err, errlen);
    if (rc == LUGRE_OK)
        rc = s_validate_kind(m, LUGRE_FIELD_INPUT, err, errlen);
    if (rc == LUGRE_OK)
        rc = s_validate_kind(m, LUGRE_FIELD_INIT, err, errlen);
    return rc;
}

/* Why vs/2: LuGre never holds the mass at exactly v = 0. While it sticks it creeps at about
 * k vp / sigma0 (1.4e-3 m/s in the paper's case, 2e-6 in canudas1995), and when a slip ends
 * the bristles recoil and the mass swings briefly backwards: -0.018 m/s (vs/5.6) in the
 * paper's case, between vs/4 and vs/2 in canudas1995. A threshold below the recoil counts it
 * as a backward slip and doubles the cycle count (vs/10 and vs/4 do, measured); slip
 * velocities are of the order of vp and above. Half the Stribeck velocity clears creep and
 * recoil on every preset, and below it friction is still closer to stiction than to Fc. */
double lugre_stick_threshold(const lugre_params *p)
{
    return p->v_stick > 0 ? p->v_stick : p->vs / 2.0;
}

void lugre_model_default(lugre_model *m)
{
    memset(m, 0, sizeof *m);
    for (size_t i = 0; i < NFIELDS; i++)
        lugre_field_set(m, &s_fields[i], s_fields[i].def);
}

const lugre_preset *lugre_presets(size_t *count)
{
    if (count)
        *count = NPRESETS;
    return s_presets;
}

int lugre_model_preset(lugre_model *m, const char *name, char *err, size_t errlen)
{
    for (size_t i = 0; i < NPRESETS; i++) {
        if (!name || strcmp(name, s_presets[i].name) != 0)
            continue;
        lugre_model_default(m);
        char buf[512];
        snprintf(buf, sizeof buf, "%s", s_presets[i].overrides);
        char *save = NULL;
        for (char *tok = strtok_r(buf, " ", &save); tok; tok = strtok_r(NULL, " ", &save)) {
            int rc = lugre_model_set(m, tok, err, errlen);
            if (rc != LUGRE_OK)
                return LUGRE_EINTERNAL;
        }
        return LUGRE_OK;
    }
    snprintf(err, errlen, "%s: unknown preset", name ? name : "(null)");
    return LUGRE_ENOTFOUND;
}

int lugre_fields_help(char *buf, size_t len)
{
    size_t used = 0;
    int total = 0;
    for (size_t i = 0; i < NFIELDS; i++) {
        const lugre_field *f = &s_fields[i];
        char def[32];
        if (f->is_law)
            snprintf(def, sizeof def, "%s", s_law_names[(int)f->def]);
        else
            snprintf(def, sizeof def, "%g", f->def);
        int n = snprintf(buf ? buf + used : NULL, buf && used < len ? len - used : 0,
                         "  %-8s %-6s %-8s %c%g, %g]  %s\n", f->name, f->unit, def,
                         f->min_open ? '(' : '[', f->min, f->max, f->doc);
        if (n < 0)
            return n;
        total += n;
        used = (size_t)total < len ? (size_t)total : len;
    }
    return total;
}
