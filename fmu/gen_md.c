/* gen_md.c: lugre_fmu_md, run by the build: writes the modelDescription.xml of the FMI 3.0 or
 * FMI 2.0 FMU from the variable list (vars.c, itself from the core's parameter table), with
 * the same instantiation token the binary checks. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vars.h"

#ifndef LUGRE_FMU_VERSION
#define LUGRE_FMU_VERSION "0"
#endif

#define S_MODEL "lugre-capsule"
#define S_IDENT "lugre_capsule"

static void s_usage(FILE *out)
{
    fputs("usage: lugre_fmu_md --fmi 2|3 OUTPUT\n\n"
          "Writes the modelDescription.xml of the lugre-capsule FMU (FMI 3.0 or 2.0\n"
          "Co-Simulation) to OUTPUT ('-': stdout). The build runs it; the variables come\n"
          "from the core's parameter table.\n\n"
          "options:\n"
          "  --fmi V      2 or 3\n"
          "  -h, --help   show this help\n",
          out);
}

/* Text as an XML attribute value. */
static void s_attr(FILE *f, const char *name, const char *text)
{
    fprintf(f, " %s=\"", name);
    for (const char *p = text; *p; p++) {
        switch (*p) {
        case '&':
            fputs("&amp;", f);
            break;
        case '<':
            fputs("&lt;", f);
            break;
        case '>':
            fputs("&gt;", f);
            break;
        case '"':
            fputs("&quot;", f);
            break;
        default:
            fputc(*p, f);
        }
    }
    fputc('"', f);
}

/* The shortest decimal that reads back to the same double (2.94, not 2.9399999999999999). */
static void s_num(FILE *f, const char *name, double x)
{
    char buf[32];
    for (int prec = 15; prec <= 17; prec++) {
        snprintf(buf, sizeof buf, "%.*g", prec, x);
        if (strtod(buf, NULL) == x)
            break;
    }
    fprintf(f, " %s=\"%s\"", name, buf);
}

/* SI exponents of the units the table uses; a unit not listed gets no BaseUnit. */
typedef struct s_unit {
    const char *name;
    int kg, m, s;
} s_unit;

static const s_unit s_units[] = {
    {"s", 0, 0, 1},  {"m", 0, 1, 0},    {"m/s", 0, 1, -1},   {"kg", 1, 0, 0},
    {"N", 1, 1, -2}, {"N/m", 1, 0, -2}, {"N s/m", 1, 0, -1},
};

static void s_unit_defs(FILE *f)
{
    fputs("  <UnitDefinitions>\n", f);
    const char *seen[64];
    size_t nseen = 0;
    lugri_fmu_var v;
    for (size_t i = 0; lugri_fmu_var_at(i, &v) == 0; i++) {
        if (!v.unit)
            continue;
        int dup = 0;
        for (size_t k = 0; k < nseen; k++)
            dup |= strcmp(seen[k], v.unit) == 0;
        if (dup || nseen == sizeof seen / sizeof seen[0])
            continue;
        seen[nseen++] = v.unit;
        fputs("    <Unit", f);
        s_attr(f, "name", v.unit);
        const s_unit *u = NULL;
        for (size_t k = 0; k < sizeof s_units / sizeof s_units[0]; k++)
            if (strcmp(s_units[k].name, v.unit) == 0)
                u = &s_units[k];
        if (!u) {
            fputs("/>\n", f);
            continue;
        }
        fputs("><BaseUnit", f);
        if (u->kg)
            fprintf(f, " kg=\"%d\"", u->kg);
        if (u->m)
            fprintf(f, " m=\"%d\"", u->m);
        if (u->s)
            fprintf(f, " s=\"%d\"", u->s);
        fputs("/></Unit>\n", f);
    }
    fputs("  </UnitDefinitions>\n", f);
}

static const char *s_enum_type(lugri_enum e)
{
    return e == LUGRI_ENUM_LAW ? "Law" : "Method";
}

static void s_type_defs(FILE *f, int fmi)
{
    fputs("  <TypeDefinitions>\n", f);
    lugri_enum es[] = {LUGRI_ENUM_LAW, LUGRI_ENUM_METHOD};
    for (size_t i = 0; i < 2; i++) {
        if (fmi == 3) {
            fputs("    <EnumerationType", f);
            s_attr(f, "name", s_enum_type(es[i]));
            fputs(">\n", f);
        } else {
            fputs("    <SimpleType", f);
            s_attr(f, "name", s_enum_type(es[i]));
            fputs("><Enumeration>\n", f);
        }
        const char *doc;
        const char *item;
        for (int k = 0; (item = lugri_fmu_enum_item(es[i], k, &doc)) != NULL; k++) {
            fputs("      <Item", f);
            s_attr(f, "name", item);
            fprintf(f, " value=\"%d\"", k);
            s_attr(f, "description", doc);
            fputs("/>\n", f);
        }
        fputs(fmi == 3 ? "    </EnumerationType>\n" : "    </Enumeration></SimpleType>\n", f);
    }
    fputs("  </TypeDefinitions>\n", f);
}

static const char *s_causality(const lugri_fmu_var *v, int fmi)
{
    switch (v->causality) {
    case LUGRI_CAUS_INDEPENDENT:
        return "independent";
    case LUGRI_CAUS_INPUT:
        return "input";
    case LUGRI_CAUS_OUTPUT:
        return "output";
    case LUGRI_CAUS_STRUCTURAL:
        return fmi == 3 ? "structuralParameter" : "parameter";
    case LUGRI_CAUS_PARAMETER:
        break;
    }
    return "parameter";
}

static const char *s_variability(const lugri_fmu_var *v)
{
    return v->variability == LUGRI_VAR_FIXED     ? "fixed"
           : v->variability == LUGRI_VAR_TUNABLE ? "tunable"
                                                 : "continuous";
}

/* The attributes FMI 2 puts on <Real>/<Enumeration> and FMI 3 on the variable element. */
static void s_value_attrs(FILE *f, const lugri_fmu_var *v)
{
    if (v->enumeration != LUGRI_ENUM_NONE) {
        s_attr(f, "declaredType", s_enum_type(v->enumeration));
        fprintf(f, " start=\"%d\"", (int)v->start);
        return;
    }
    if (v->unit)
        s_attr(f, "unit", v->unit);
    if (v->has_range) {
        s_num(f, "min", v->min);
        s_num(f, "max", v->max);
    }
    if (v->has_start)
        s_num(f, "start", v->start);
}

static void s_variables(FILE *f, int fmi)
{
    fputs("  <ModelVariables>\n", f);
    lugri_fmu_var v;
    for (size_t i = 0; lugri_fmu_var_at(i, &v) == 0; i++) {
        if (fmi == 2 && v.role == LUGRI_ROLE_TIME)
            continue;
        char doc[512];
        snprintf(doc, sizeof doc, "%s%s", v.doc,
                 v.min_open ? " (the minimum itself is excluded)" : "");
        const char *elem = v.enumeration != LUGRI_ENUM_NONE ? "Enumeration" : "Float64";
        if (fmi == 3)
            fprintf(f, "    <%s", elem);
        else
            fputs("    <ScalarVariable", f);
        s_attr(f, "name", v.name);
        fprintf(f, " valueReference=\"%u\"", (unsigned)v.vr);
        s_attr(f, "description", doc);
        s_attr(f, "causality", s_causality(&v, fmi));
        s_attr(f, "variability", s_variability(&v));
        if (fmi == 2 &&
            (v.causality == LUGRI_CAUS_PARAMETER || v.causality == LUGRI_CAUS_STRUCTURAL))
            s_attr(f, "initial", "exact");
        if (fmi == 3) {
            s_value_attrs(f, &v);
            fputs("/>\n", f);
        } else {
            fprintf(f, ">\n      <%s", v.enumeration != LUGRI_ENUM_NONE ? "Enumeration" : "Real");
            s_value_attrs(f, &v);
            fputs("/>\n    </ScalarVariable>\n", f);
        }
    }
    fputs("  </ModelVariables>\n", f);
}

/* Outputs depend on no input directly (F is a function of v and z alone): no algebraic loop
 * through the FMU in a closed loop. */
static void s_structure(FILE *f, int fmi)
{
    fputs("  <ModelStructure>\n", f);
    lugri_fmu_var v;
    if (fmi == 3) {
        for (size_t i = 0; lugri_fmu_var_at(i, &v) == 0; i++)
            if (v.role == LUGRI_ROLE_OUTPUT)
                fprintf(f, "    <Output valueReference=\"%u\" dependencies=\"\"/>\n", v.vr);
        for (size_t i = 0; lugri_fmu_var_at(i, &v) == 0; i++)
            if (v.role == LUGRI_ROLE_OUTPUT)
                fprintf(f, "    <InitialUnknown valueReference=\"%u\"/>\n", v.vr);
    } else {
        /* FMI 2 names a variable by its 1-based index in ModelVariables (time left out) */
        for (int pass = 0; pass < 2; pass++) {
            fputs(pass == 0 ? "    <Outputs>\n" : "    <InitialUnknowns>\n", f);
            for (size_t i = 1; lugri_fmu_var_at(i, &v) == 0; i++)
                if (v.role == LUGRI_ROLE_OUTPUT)
                    fprintf(f, "      <Unknown index=\"%zu\"%s/>\n", i,
                            pass == 0 ? " dependencies=\"\"" : "");
            fputs(pass == 0 ? "    </Outputs>\n" : "    </InitialUnknowns>\n", f);
        }
    }
    fputs("  </ModelStructure>\n", f);
}

static void s_write(FILE *f, int fmi)
{
    char token[48];
    lugri_fmu_token(token, sizeof token);
    fputs("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n", f);
    fprintf(f, "<!-- generated by lugre_fmu_md from the core's parameter table -->\n");
    fputs("<fmiModelDescription", f);
    s_attr(f, "fmiVersion", fmi == 3 ? "3.0" : "2.0");
    s_attr(f, "modelName", S_MODEL);
    s_attr(f, fmi == 3 ? "instantiationToken" : "guid", token);
    s_attr(f, "description",
           "capsule endoscope pulled through a spring under LuGre friction, after "
           "\"Modelling and Development of Control Algorithm of Endoscopy\"; the lugred core");
    s_attr(f, "version", LUGRE_FMU_VERSION);
    s_attr(f, "generationTool", "lugre_fmu_md (lugred " LUGRE_FMU_VERSION ")");
    s_attr(f, "variableNamingConvention", "flat");
    if (fmi == 2)
        s_attr(f, "numberOfEventIndicators", "0");
    fputs(">\n", f);
    fputs("  <CoSimulation", f);
    s_attr(f, "modelIdentifier", S_IDENT);
    s_attr(f, "canHandleVariableCommunicationStepSize", "true");
    if (fmi == 3) {
        s_attr(f, "canGetAndSetFMUState", "true");
        s_attr(f, "canSerializeFMUState", "true");
        s_attr(f, "hasEventMode", "false");
        s_attr(f, "providesIntermediateUpdate", "false");
        s_attr(f, "canReturnEarlyAfterIntermediateUpdate", "false");
        s_attr(f, "maxOutputDerivativeOrder", "0");
    } else {
        s_attr(f, "canGetAndSetFMUstate", "true");
        s_attr(f, "canSerializeFMUstate", "true");
        s_attr(f, "canNotUseMemoryManagementFunctions", "true");
        s_attr(f, "canInterpolateInputs", "false");
        s_attr(f, "maxOutputDerivativeOrder", "0");
    }
    fputs("/>\n", f);
    s_unit_defs(f);
    s_type_defs(f, fmi);
    fputs("  <LogCategories>\n"
          "    <Category name=\"logStatusError\" description=\"a refused call and why (always "
          "logged)\"/>\n"
          "    <Category name=\"logStatusWarning\" description=\"an FMU state restored, not bit "
          "for bit\"/>\n"
          "  </LogCategories>\n",
          f);
    lugre_solver_opts o;
    lugre_solver_opts_default(&o);
    fputs("  <DefaultExperiment startTime=\"0\" stopTime=\"20\"", f);
    s_num(f, "stepSize", o.dt);
    fputs("/>\n", f);
    s_variables(f, fmi);
    s_structure(f, fmi);
    fputs("</fmiModelDescription>\n", f);
}

int main(int argc, char **argv)
{
    int fmi = 0;
    const char *out = NULL;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            s_usage(stdout);
            return 0;
        } else if (strcmp(argv[i], "--fmi") == 0 && i + 1 < argc) {
            fmi = atoi(argv[++i]);
        } else if (!out && argv[i][0] != '-') {
            out = argv[i];
        } else if (!out && strcmp(argv[i], "-") == 0) {
            out = argv[i];
        } else {
            fprintf(stderr, "lugre_fmu_md: unexpected argument '%s'\n", argv[i]);
            s_usage(stderr);
            return 2;
        }
    }
    if ((fmi != 2 && fmi != 3) || !out) {
        fprintf(stderr, "lugre_fmu_md: give --fmi 2 or --fmi 3 and an OUTPUT file\n");
        s_usage(stderr);
        return 2;
    }
    FILE *f = strcmp(out, "-") == 0 ? stdout : fopen(out, "w");
    if (!f) {
        fprintf(stderr, "lugre_fmu_md: %s: %s\n", out, strerror(errno));
        return 1;
    }
    s_write(f, fmi);
    if (f != stdout ? fclose(f) != 0 : fflush(f) != 0) {
        fprintf(stderr, "lugre_fmu_md: writing %s: %s\n", out, strerror(errno));
        return 1;
    }
    return 0;
}
