/* fit_out.c: the result of `lugre fit` as a table (stdout) or one JSON object (--json). A
 * parameter the data cannot determine is printed as such, with its most correlated partner,
 * never with a confident-looking standard error. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fit_cli.h"
#include "json_writer.h"

static const char *s_bound(int b)
{
    return b < 0 ? "lo" : b > 0 ? "hi" : "-";
}

static void s_table_fit(FILE *f, const lugri_fit_result *r, const lugri_fit_spec *sp)
{
    fprintf(f, "%-8s %14s %12s %14s %6s\n", "param", "estimate", "stderr", "start", "bound");
    for (int j = 0; j < r->np; j++) {
        const char *name = lugri_fit_param_name(sp->free[j]);
        fprintf(f, "%-8s %14.7g ", name, r->value[j]);
        if (r->determined[j])
            fprintf(f, "%12.3g", r->stderr_[j]);
        else
            fprintf(f, "%12s", "undetermined");
        fprintf(f, " %14.7g %6s", r->start[j], s_bound(r->bound[j]));
        if (!r->determined[j]) {
            int k = r->partner[j];
            if (k >= 0)
                fprintf(f, "  (correlated with %s, r = %.3f)", lugri_fit_param_name(sp->free[k]),
                        r->corr[j][k]);
            else
                fprintf(f, "  (the data do not depend on it)");
        }
        fputc('\n', f);
    }
    fprintf(f, "%-8s %14s %14s %10s\n", "column", "rms", "noise", "weight");
    for (int c = 0; c < LUGRI_FIT_NCOL; c++)
        if (!isnan(r->noise[c]))
            fprintf(f, "%-8s %14.4g %14.4g %10.4g\n", lugri_fit_col_names[c], r->rms[c],
                    r->noise[c], r->weight[c]);
    fprintf(f,
            "cost %.4g (weighted sum of squares per degree of freedom; 1 at the noise floor)\n"
            "%s: %s; %d iterations, %d model runs, %.3g s\n",
            r->cost, r->converged ? "converged" : "NOT converged", r->reason, r->iterations,
            r->evaluations, r->seconds);
}

static void s_table_stribeck(FILE *f, const lugri_stribeck_result *s)
{
    fprintf(f, "static fit (Stribeck curve):\n%-8s %14s %12s %14s\n", "param", "estimate", "stderr",
            "start");
    for (int i = 0; i < LUGRI_STRIBECK_NP; i++) {
        fprintf(f, "%-8s %14.7g ", lugri_stribeck_names[i], s->value[i]);
        if (!s->free[i])
            fprintf(f, "%12s", "held");
        else if (s->determined[i])
            fprintf(f, "%12.3g", s->stderr_[i]);
        else
            fprintf(f, "%12s", "undetermined");
        fprintf(f, " %14.7g\n", s->start[i]);
    }
    fprintf(f, "rms %.4g, noise %.4g, cost %.4g; %s\n", s->rms, s->noise, s->cost,
            s->converged ? "converged" : "NOT converged");
}

void fit_cli_table(FILE *f, const fit_cli_out *o)
{
    if (o->has_stribeck)
        s_table_stribeck(f, &o->st);
    if (o->has_stribeck && o->has_fit)
        fputs("dynamic fit (trace):\n", f);
    if (o->has_fit)
        s_table_fit(f, &o->res, o->spec);
}

static void s_json_stribeck(jw *w, const lugri_stribeck_result *s)
{
    jw_obj(w, "stribeck");
    jw_obj(w, "parameters");
    for (int i = 0; i < LUGRI_STRIBECK_NP; i++) {
        jw_obj(w, lugri_stribeck_names[i]);
        jw_num(w, "value", s->value[i]);
        if (s->free[i] && s->determined[i])
            jw_num(w, "stderr", s->stderr_[i]);
        else
            jw_null(w, "stderr");
        jw_num(w, "start", s->start[i]);
        jw_bool(w, "determined", s->free[i] && s->determined[i]);
        jw_end(w, '}');
    }
    jw_end(w, '}');
    jw_num(w, "rms", s->rms);
    jw_num(w, "noise", s->noise);
    jw_num(w, "cost", s->cost);
    jw_bool(w, "converged", s->converged);
    jw_end(w, '}');
}

void fit_cli_json(FILE *f, const fit_cli_out *o)
{
    jw w;
    jw_init(&w, f);
    jw_obj(&w, NULL);
    if (o->has_fit) {
        const lugri_fit_result *r = &o->res;
        jw_obj(&w, "parameters");
        for (int j = 0; j < r->np; j++) {
            jw_obj(&w, lugri_fit_param_name(o->spec->free[j]));
            jw_num(&w, "value", r->value[j]);
            if (r->determined[j])
                jw_num(&w, "stderr", r->stderr_[j]);
            else
                jw_null(&w, "stderr");
            jw_num(&w, "start", r->start[j]);
            jw_bool(&w, "determined", r->determined[j]);
            if (r->bound[j])
                jw_str(&w, "bound", s_bound(r->bound[j]));
            else
                jw_null(&w, "bound");
            int k = r->partner[j];
            jw_str(&w, "partner", k >= 0 ? lugri_fit_param_name(o->spec->free[k]) : NULL);
            jw_end(&w, '}');
        }
        jw_end(&w, '}');
        jw_obj(&w, "rms");
        for (int c = 0; c < LUGRI_FIT_NCOL; c++)
            if (!isnan(r->rms[c]))
                jw_num(&w, lugri_fit_col_names[c], r->rms[c]);
        jw_end(&w, '}');
        jw_obj(&w, "noise");
        for (int c = 0; c < LUGRI_FIT_NCOL; c++)
            if (!isnan(r->noise[c]))
                jw_num(&w, lugri_fit_col_names[c], r->noise[c]);
        jw_end(&w, '}');
        jw_num(&w, "cost", r->cost);
        jw_bool(&w, "converged", r->converged);
        jw_str(&w, "reason", r->reason);
        jw_u64(&w, "iterations", (uint64_t)r->iterations);
        jw_u64(&w, "evaluations", (uint64_t)r->evaluations);
        jw_num(&w, "seconds", r->seconds);
        jw_arr(&w, "correlation");
        for (int i = 0; i < r->np; i++) {
            jw_arr(&w, NULL);
            for (int j = 0; j < r->np; j++)
                jw_num(&w, NULL, r->corr[i][j]);
            jw_end(&w, ']');
        }
        jw_end(&w, ']');
    }
    if (o->has_stribeck)
        s_json_stribeck(&w, &o->st);
    jw_end(&w, '}');
}
