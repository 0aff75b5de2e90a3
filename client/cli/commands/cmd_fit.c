/* cmd_fit.c: `lugre fit`: the model's parameters from a measured trace (and, with --stribeck,
 * the static ones from a steady-state curve first). The engine is fit/ (lugre_fit); this file
 * turns the options into a lugri_fit_spec, checks them and the trace here (usage errors, exit
 * 2), runs the dynamic fit as a job of the daemon (--server, else the embedded server:
 * fit_remote.c) and prints the result as the table or the JSON object. The static fit of
 * --stribeck is quick and runs in this process. docs/fit.md. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "clock.h"
#include "fit.h"
#include "fit_cli.h"
#include "plot.h"
#include "read_file.h"

#define S_MAX_FILE ((size_t)512 << 20)

static int s_col_of(const char *name)
{
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        if (strcmp(name, lugri_fit_col_names[c]) == 0)
            return c;
    return -1;
}

/* --free NAME[,NAME...] into parameter ids */
static int s_parse_free(const opt_spec *spec, const char *list, lugri_fit_spec *fs)
{
    char buf[512];
    snprintf(buf, sizeof buf, "%s", list);
    char *save = NULL;
    fs->np = 0;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        int id = lugri_fit_param_find(tok);
        if (id < 0) {
            if (lugre_field_find(tok))
                return opt_usage(spec, "--free %s: not a parameter that can be fitted (%s)", tok,
                                 LUGRI_FIT_PARAMS);
            return opt_usage(spec, "--free %s: unknown parameter (%s)", tok, LUGRI_FIT_PARAMS);
        }
        for (int k = 0; k < fs->np; k++)
            if (fs->free[k] == id)
                return opt_usage(spec, "--free: %s named twice", tok);
        if (fs->np == LUGRI_FIT_MAXP)
            return opt_usage(spec, "--free: at most %d parameters", LUGRI_FIT_MAXP);
        fs->free[fs->np++] = id;
    }
    if (fs->np == 0)
        return opt_usage(spec, "--free: no parameter named");
    return -1;
}

static int s_parse_bounds(const opt_spec *spec, const opt_list *b, lugri_fit_spec *fs)
{
    for (size_t i = 0; i < b->n; i++) {
        char buf[256];
        snprintf(buf, sizeof buf, "%s", b->v[i]);
        char *eq = strchr(buf, '='), *colon = eq ? strchr(eq, ':') : NULL;
        if (!eq || !colon)
            return opt_usage(spec, "--bounds %s: expected NAME=LO:HI", b->v[i]);
        *eq = *colon = '\0';
        int id = lugri_fit_param_find(buf), k = -1;
        for (int j = 0; id >= 0 && j < fs->np; j++)
            if (fs->free[j] == id)
                k = j;
        if (k < 0)
            return opt_usage(spec, "--bounds %s: %s is not among --free", b->v[i], buf);
        double lo, hi;
        if (opt_parse_double(eq + 1, &lo) != 0 || opt_parse_double(colon + 1, &hi) != 0)
            return opt_usage(spec, "--bounds %s: LO and HI must be numbers", b->v[i]);
        if (!(lo > 0) || !(hi > lo))
            return opt_usage(spec, "--bounds %s: need 0 < LO < HI (the search is in log scale)",
                             b->v[i]);
        fs->lo[k] = lo;
        fs->hi[k] = hi;
    }
    return -1;
}

static int s_parse_weights(const opt_spec *spec, const char *list, double w[LUGRI_FIT_NCOL])
{
    char buf[256];
    snprintf(buf, sizeof buf, "%s", list);
    char *save = NULL;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        char *eq = strchr(tok, '=');
        if (!eq)
            return opt_usage(spec, "--weights %s: expected COLUMN=W", tok);
        *eq = '\0';
        int c = s_col_of(tok);
        double v;
        if (c < 0)
            return opt_usage(spec, "--weights: unknown column '%s' (x, v, l, F, z)", tok);
        if (opt_parse_double(eq + 1, &v) != 0 || v < 0)
            return opt_usage(spec, "--weights %s=%s: W must be a number >= 0", tok, eq + 1);
        w[c] = v;
    }
    return -1;
}

static int s_read(const opt_spec *spec, const char *flag, const char *path, char **data,
                  size_t *len)
{
    char err[512];
    if (read_file(path, S_MAX_FILE, data, len, err, sizeof err) != 0)
        return opt_usage(spec, "%s%s%s", flag ? flag : "", flag ? " " : "", err);
    return -1;
}

/* the options of `lugre fit` */
typedef struct s_args {
    const char *preset, *free_list, *weights, *plot, *stribeck;
    opt_list set, bounds;
    int json, quiet, starts, stages, max_iter;
    double max_seconds;
} s_args;

/* the start model, --free, the default bounds and --weights into fs; the usage checks that
 * need no file. -1 to go on, else the exit code. */
static int s_spec(const opt_spec *spec, const s_args *a, int has_trace, lugri_fit_spec *fs)
{
    if (!has_trace && !a->stribeck)
        return opt_usage(spec, "no TRACE.csv given (or --stribeck CURVE.csv alone)");
    if (has_trace && !a->free_list)
        return opt_usage(spec, "--free NAME[,NAME...] is required with a trace");
    char err[512];
    memset(fs, 0, sizeof *fs);
    if (opt_model_check(a->preset, &a->set, &fs->model, err, sizeof err) != LUGRE_OK)
        return opt_usage(spec, "%s", err);
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        fs->weight[c] = -1;
    int rc;
    if (has_trace) {
        if ((rc = s_parse_free(spec, a->free_list, fs)) >= 0)
            return rc;
        for (int j = 0; j < fs->np; j++)
            lugri_fit_default_bounds(fs->free[j], lugri_fit_param_get(&fs->model.p, fs->free[j]),
                                     &fs->lo[j], &fs->hi[j]);
        if (a->weights && (rc = s_parse_weights(spec, a->weights, fs->weight)) >= 0)
            return rc;
    } else if (a->bounds.n || a->weights || a->plot) {
        return opt_usage(spec, "--bounds, --weights and --plot need a TRACE.csv");
    }
    if (a->plot && plot_check_out(a->plot, err, sizeof err) != 0)
        return opt_usage(spec, "--plot: %s", err);
    return -1;
}

/* step 1 of the procedure: the static parameters from the curve, the start of the dynamic
 * step. -1 to go on, else the exit code. */
static int s_stribeck(const opt_spec *spec, const char *path, lugri_fit_spec *fs, fit_cli_out *out)
{
    char err[512];
    char *data = NULL;
    size_t len = 0;
    int rc;
    if ((rc = s_read(spec, "--stribeck", path, &data, &len)) >= 0)
        return rc;
    lugri_curve curve;
    int prc = lugri_curve_parse(data, len, &curve, err, sizeof err);
    free(data);
    if (prc != LUGRE_OK)
        return opt_usage(spec, "--stribeck %s: %s", path, err);
    int st_free[LUGRI_STRIBECK_NP] = {1, 1, 1, 1, 1};
    prc = lugri_stribeck_fit(&curve, &fs->model.p, st_free, &out->st, err, sizeof err);
    lugri_curve_free(&curve);
    if (prc != LUGRE_OK)
        return opt_usage(spec, "%s", err);
    out->has_stribeck = 1;
    fs->model.p.Fc = out->st.value[0];
    fs->model.p.Fs = out->st.value[1];
    fs->model.p.vs = out->st.value[2];
    fs->model.p.alpha = out->st.value[3];
    fs->model.p.sigma2 = out->st.value[4];
    /* the dynamic step starts from the static result: the default bounds around it */
    for (int j = 0; j < fs->np; j++)
        lugri_fit_default_bounds(fs->free[j], lugri_fit_param_get(&fs->model.p, fs->free[j]),
                                 &fs->lo[j], &fs->hi[j]);
    return -1;
}

/* step 2: the trace, checked here, fitted as a job of the daemon. -1 to go on (tr to be
 * freed), else the exit code (tr freed). */
static int s_dynamic(lugri_cli *cli, const opt_spec *spec, const s_args *a, const char *path,
                     lugri_fit_spec *fs, lugri_trace *tr, fit_cli_out *out)
{
    char err[512];
    char *data = NULL;
    size_t len = 0;
    int rc;
    if ((rc = s_read(spec, NULL, path, &data, &len)) >= 0)
        return rc;
    int prc = lugri_trace_parse(data, len, tr, err, sizeof err);
    free(data);
    if (prc != LUGRE_OK)
        return opt_usage(spec, "%s: %s", path, err);
    fs->starts = a->starts;
    fs->stages = a->stages;
    fs->max_iterations = a->max_iter;
    fs->max_seconds = a->max_seconds;
    /* what the daemon would refuse, said here first with the CLI's words */
    if (lugri_fit_validate(tr, fs, err, sizeof err) != LUGRE_OK) {
        lugri_trace_free(tr);
        return opt_usage(spec, "%s", err);
    }
    if ((rc = cli_connect(cli, "fit")) != CLI_EXIT_OK ||
        (rc = fit_cli_remote(cli, tr, fs, a->preset, &a->set, a->quiet, &out->res)) !=
            CLI_EXIT_OK) {
        lugri_trace_free(tr);
        return rc;
    }
    out->has_fit = 1;
    out->spec = fs;
    return -1;
}

/* the table or the JSON object, the plot, and the exit code */
static int s_report(const s_args *a, const fit_cli_out *out, const lugri_trace *tr,
                    const lugri_fit_spec *fs)
{
    char err[512];
    if (a->json)
        fit_cli_json(stdout, out);
    else
        fit_cli_table(stdout, out);
    int rc = CLI_EXIT_OK;
    if (out->has_fit && a->plot && fit_cli_plot(a->plot, tr, fs, &out->res, err, sizeof err) != 0) {
        fprintf(stderr, "lugre fit: --plot %s: %s\n", a->plot, err);
        rc = CLI_EXIT_FAIL;
    }
    if ((out->has_fit && !out->res.converged) || (out->has_stribeck && !out->st.converged)) {
        fprintf(stderr, "lugre fit: did not converge: %s\n",
                out->has_fit && !out->res.converged ? out->res.reason : out->st.reason);
        rc = CLI_EXIT_FAIL;
    }
    return rc;
}

/* the steps in order, once the options are parsed */
static int s_run(lugri_cli *cli, const opt_spec *spec, const s_args *a, const char *trace)
{
    lugri_fit_spec fs;
    int rc = s_spec(spec, a, trace != NULL, &fs);
    if (rc >= 0)
        return rc;
    fit_cli_out out;
    memset(&out, 0, sizeof out);
    if (a->stribeck && (rc = s_stribeck(spec, a->stribeck, &fs, &out)) >= 0)
        return rc;
    lugri_trace tr;
    memset(&tr, 0, sizeof tr);
    if (trace) {
        if ((rc = s_parse_bounds(spec, &a->bounds, &fs)) >= 0)
            return rc;
        if ((rc = s_dynamic(cli, spec, a, trace, &fs, &tr, &out)) >= 0)
            return rc;
    }
    rc = s_report(a, &out, &tr, &fs);
    lugri_trace_free(&tr);
    return rc;
}

int cmd_fit(lugri_cli *cli, int argc, char **argv)
{
    s_args a;
    memset(&a, 0, sizeof a);
    opt_row opts[] = {
        {ROW_STR("preset", &a.preset, "NAME", "the model to start from (see 'lugre params')"),
         ROW_DEF("paper-fig4")},
        {ROW_LIST("set", &a.set, "NAME=VALUE", "parameter override on the preset (the start)")},
        {ROW_STR("free", &a.free_list, "NAME[,NAME...]",
                 "the parameters to estimate (" LUGRI_FIT_PARAMS ")")},
        {ROW_LIST("bounds", &a.bounds, "NAME=LO:HI",
                  "bounds of a free parameter (default: the parameter table's range, within "
                  "1e-6..1e6 times the start)")},
        {ROW_STR("weights", &a.weights, "COL=W[,...]",
                 "residual weights of the columns x, v, l, F, z (0 leaves one out; default: 1 / "
                 "the noise estimated from the data)")},
        {ROW_FLAG("json", &a.json,
                  "print one JSON object: parameters (value, stderr, start, ...), rms, noise, "
                  "cost, converged, iterations, evaluations, seconds, correlation")},
        {ROW_STR("plot", &a.plot, "FILE.png",
                 "draw measured against fitted, per column, with the residuals (gnuplot)"),
         ROW_FLAGS(OPT_PATH)},
        {ROW_STR("stribeck", &a.stribeck, "CURVE.csv",
                 "first fit Fc, Fs, vs, alpha, sigma2 to a steady-state curve (columns v,F)"),
         ROW_FLAGS(OPT_PATH)},
        {ROW_INT("starts", &a.starts, "N", "starts of the first stage (default 8)"),
         ROW_RANGE(1, 64)},
        {ROW_INT("stages", &a.stages, "N",
                 "growing-horizon stages: the first fits 1/2^(N-1) of the trace (default 4)"),
         ROW_RANGE(1, 10)},
        {ROW_INT("max-iterations", &a.max_iter, "N", "iterations per least-squares run (200)"),
         ROW_RANGE(1, 100000)},
        {ROW_DBL("max-seconds", &a.max_seconds, "S", "give up after this long (exit 1)"),
         ROW_POSITIVE},
        {ROW_FLAG("quiet", &a.quiet, "no progress lines on stderr")},
        OPT_ROW_END};
    opt_spec spec = CLI_SPEC(
        "lugre fit", "[TRACE.csv]",
        "Estimates the --free parameters of the model from a measured trace: the columns among "
        "x, v, l, F, z that TRACE.csv has (the header of 'lugre simulate --csv', or any subset "
        "with t) are the measurements; vp and u, when present, are the inputs sample by sample. "
        "Weighted least squares over log parameters (Levenberg-Marquardt, MINPACK) with the "
        "exact Jacobian from CVODES sensitivities, a growing horizon and several starts. "
        "Prints estimates with standard errors; a parameter the data cannot determine is "
        "reported with its correlated partner. The fit runs as a job of the daemon (--server, "
        "else the embedded server) with progress on stderr; Ctrl-C cancels it. Exit 1 when the "
        "fit did not converge. With --stribeck alone, only the static fit (in this process). "
        "docs/fit.md describes the procedure.",
        0, 1);
    char *pos[CLI_MAXPOS];
    int npos;
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    if (rc < 0)
        rc = s_run(cli, &spec, &a, npos == 1 ? pos[0] : NULL);
    opt_list_free(&a.set);
    opt_list_free(&a.bounds);
    return rc;
}
