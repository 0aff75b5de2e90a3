/* paper_report.c: DIR/report.md: the claims table (claim, what the model gives, criterion,
 * verdict), then each study's numbers and figures, then the files. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "paper.h"

/* %.3f, or "-" where undefined. */
static void s_num(FILE *f, double v)
{
    if (isfinite(v))
        fprintf(f, " %.3f |", v);
    else
        fputs(" - |", f);
}

/* A table cell: '|' would end it, so it is escaped. */
static void s_cell(FILE *f, const char *text)
{
    fputs(" ", f);
    for (; *text; text++) {
        if (*text == '|')
            fputc('\\', f);
        fputc(*text, f);
    }
    fputs(" |", f);
}

static void s_claims(FILE *f, const paper_claim *c, size_t n)
{
    size_t count[3] = {0, 0, 0};
    fputs("## The claims\n\n| the paper says | where | what the model gives | criterion | "
          "verdict |\n|---|---|---|---|---|\n",
          f);
    for (size_t i = 0; i < n; i++) {
        count[c[i].verdict]++;
        fputc('|', f);
        s_cell(f, c[i].claim);
        s_cell(f, c[i].where);
        s_cell(f, c[i].measured);
        s_cell(f, c[i].criterion);
        fprintf(f, " **%s** |\n", paper_verdict_name(c[i].verdict));
    }
    fprintf(f, "\n%zu claims: %zu hold, %zu do not hold, %zu undetermined.\n\n", n, count[0],
            count[1], count[2]);
}

static void s_studies(FILE *f, const paper_result *res, size_t n)
{
    fputs("## The runs\n\nMetrics as lugred computes them (`docs/model.md`, Metrics): period, "
          "stick and slip are means over the complete cycles after the first; "
          "times in s, velocities in m/s, l in m, F in N.\n\n"
          "| study | preset | run | steps | cycles | breakaways | period | stick | slip | peak v "
          "| mean v | max l | max F | wall |\n|---|---|---|---|---|---|---|---|---|---|---|---|---"
          "|---|\n",
          f);
    for (size_t i = 0; i < n; i++) {
        const paper_result *r = &res[i];
        if (!r->ok) {
            fprintf(f, "| %s | %s | failed: %s |||||||||||\n", r->st->name, r->st->preset, r->err);
            continue;
        }
        fprintf(f, "| %s | %s | %g | %llu | %llu | %llu |", r->st->name, r->st->preset, r->until,
                (unsigned long long)r->steps, (unsigned long long)r->m.cycles,
                (unsigned long long)r->m.breakaways);
        s_num(f, r->m.period);
        s_num(f, r->m.stick_time);
        s_num(f, r->m.slip_time);
        s_num(f, r->m.peak_velocity);
        s_num(f, r->m.mean_velocity);
        s_num(f, r->m.max_elongation);
        s_num(f, r->m.max_friction);
        fprintf(f, " %.2f |\n", r->wall_s);
    }
    fputc('\n', f);
}

static void s_figures(FILE *f, const paper_result *res, size_t n, const paper_figure *figs,
                      size_t nf)
{
    fputs("## The figures\n\n", f);
    if (nf == 0) {
        fputs("None drawn (--no-figures, or no run succeeded).\n\n", f);
        return;
    }
    for (size_t i = 0; i < n; i++) {
        const paper_result *r = &res[i];
        if (!r->ok)
            continue;
        fprintf(f, "### %s (%s; %s)\n\nTrace: [%s.csv](%s.csv)\n\n", r->st->name, r->st->preset,
                r->st->paper, r->st->name, r->st->name);
        for (size_t k = 0; k < nf; k++)
            if (figs[k].study && strcmp(figs[k].study, r->st->name) == 0) {
                if (figs[k].ok)
                    fprintf(f, "![%s](%s)\n\n", figs[k].caption, figs[k].file);
                else
                    fprintf(f, "(%s could not be drawn: %s)\n\n", figs[k].file, figs[k].err);
            }
    }
    fputs("### Velocity comparisons (Figures 7 and 8)\n\n", f);
    for (size_t k = 0; k < nf; k++)
        if (!figs[k].study) {
            if (figs[k].ok)
                fprintf(f, "![%s](%s)\n\n", figs[k].caption, figs[k].file);
            else
                fprintf(f, "(%s could not be drawn: %s)\n\n", figs[k].file, figs[k].err);
        }
}

void paper_report(FILE *f, const paper_report_info *ri, const paper_result *res, size_t n,
                  const paper_claim *claims, size_t n_claims, const paper_figure *figs,
                  size_t n_figs)
{
    char when[64] = "";
    time_t now = time(NULL);
    struct tm tm;
    if (gmtime_r(&now, &tm))
        strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", &tm);
    double dt = NAN;
    for (size_t i = 0; i < n && isnan(dt); i++)
        if (res[i].ok)
            dt = res[i].dt;
    fprintf(f,
            "# The paper's claims, rerun through lugred\n\n"
            "Written by `lugre paper` on %s against %s in %.1f s%s. The paper: "
            "\"Modelling and Development of Control Algorithm of Endoscopy\"; its equations "
            "with the misprints corrected as in `docs/model.md`, the "
            "paper's parameters, the server's default solver (CVODE BDF) at dt = %g s. Each "
            "verdict is computed from the numbers of these runs by the criterion in its row; "
            "`docs/paper-claims.md` discusses them.\n\n",
            when, ri->server ? ri->server : "the embedded server", ri->wall_s,
            ri->quick ? " with **--quick** (shortened runs: the numbers are less settled than "
                        "those of a full run)"
                      : "",
            dt);
    s_claims(f, claims, n_claims);
    s_studies(f, res, n);
    s_figures(f, res, n, figs, n_figs);
}
