/* paper_figures.c: the figures of `lugre paper`, as the paper draws them: per study the four
 * panels v, z, l, F over the first seconds (where the cycles can still be told apart), the l-v
 * phase portrait over the whole run for the sigma2 and vp studies (Figure 5), and the
 * velocity comparisons of Figures 7 and 8 as two runs overlaid. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "paper.h"
#include "plot.h"

#define S_COMPARE_T 60.0 /* seconds shown in the velocity comparisons */

static const paper_result *s_get(const paper_result *res, size_t n, const char *name)
{
    for (size_t i = 0; i < n; i++)
        if (res[i].ok && strcmp(res[i].st->name, name) == 0)
            return &res[i];
    return NULL;
}

static void s_draw(paper_figure *fig, plot_spec *ps, const char *dir, int progress)
{
    char path[700];
    snprintf(path, sizeof path, "%s/%s", dir, fig->file);
    ps->out = path;
    fig->ok = plot_draw(ps, fig->err, sizeof fig->err) == 0;
    if (progress && fig->ok)
        fprintf(stderr, "lugre paper: drew %s\n", path);
    else if (progress)
        fprintf(stderr, "lugre paper: could not draw %s: %s\n", path, fig->err);
}

/* A two-run velocity comparison; returns 1 when drawn (or tried). */
static int s_compare(const paper_result *res, size_t n, const char *a, const char *b,
                     const char *la, const char *lb, const char *file, const char *title,
                     const char *dir, const char *fmt, paper_figure *fig, int progress)
{
    const paper_result *ra = s_get(res, n, a), *rb = s_get(res, n, b);
    if (!ra || !rb)
        return 0;
    memset(fig, 0, sizeof *fig);
    snprintf(fig->file, sizeof fig->file, "%s.%s", file, fmt);
    snprintf(fig->caption, sizeof fig->caption, "%s", title);
    plot_spec ps;
    plot_spec_init(&ps);
    ps.panels = "v";
    ps.traces[0] = (plot_trace){ra->csv, la};
    ps.traces[1] = (plot_trace){rb->csv, lb};
    ps.n_traces = 2;
    ps.title = title;
    ps.from = 0;
    ps.to = fmin(S_COMPARE_T, fmin(ra->until, rb->until));
    ps.height = 420;
    s_draw(fig, &ps, dir, progress);
    return 1;
}

size_t paper_figures(const paper_result *res, size_t n, const char *dir, const char *fmt,
                     paper_figure *out, int progress)
{
    size_t k = 0;
    for (size_t i = 0; i < n && k + 2 <= PAPER_MAX_FIGURES - 2; i++) {
        const paper_result *r = &res[i];
        if (!r->ok)
            continue;
        plot_spec ps;
        plot_spec_init(&ps);
        ps.traces[0] = (plot_trace){r->csv, NULL};
        ps.n_traces = 1;
        char title[200];
        double to = fmin(r->st->view_to, r->until);
        snprintf(title, sizeof title, "%s: v, z, l, F over the first %g s (%s)", r->st->preset, to,
                 r->st->paper);
        ps.title = title;
        ps.from = 0;
        ps.to = to;
        paper_figure *fig = &out[k++];
        memset(fig, 0, sizeof *fig);
        fig->study = r->st->name;
        snprintf(fig->file, sizeof fig->file, "%s.%s", r->st->name, fmt);
        snprintf(fig->caption, sizeof fig->caption, "%s", title);
        s_draw(fig, &ps, dir, progress);
        if (!r->st->phase)
            continue;
        plot_spec_init(&ps);
        ps.kind = PLOT_PHASE;
        ps.traces[0] = (plot_trace){r->csv, NULL};
        ps.n_traces = 1;
        snprintf(title, sizeof title, "%s: l-v phase portrait over %g s (%s)", r->st->preset,
                 r->until, r->st->paper);
        ps.title = title;
        fig = &out[k++];
        memset(fig, 0, sizeof *fig);
        fig->study = r->st->name;
        snprintf(fig->file, sizeof fig->file, "%s-phase.%s", r->st->name, fmt);
        snprintf(fig->caption, sizeof fig->caption, "%s", title);
        s_draw(fig, &ps, dir, progress);
    }
    k += (size_t)s_compare(res, n, "vp-0.2", "vp-fast", "vp = 0.2", "vp = 2.3 sqrt 2",
                           "fig7-velocity", "Figure 7: velocity, vp = 0.2 and vp = 2.3 sqrt 2", dir,
                           fmt, &out[k], progress);
    k += (size_t)s_compare(res, n, "k-0.5", "k-8", "k = 0.5", "k = 8", "fig8-velocity",
                           "Figure 8: velocity, k = 0.5 and k = 8", dir, fmt, &out[k], progress);
    return k;
}
