/* cmd_plot.c: `lugre plot`: the paper's figures from trace CSV files or lugre's MCAP
 * recordings, or a sweep CSV's metrics against its swept parameter, drawn by gnuplot (plot.c,
 * plot_sweep.c). Needs no server. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "plot.h"

/* "1000x800" */
static int s_size(const char *s, int *w, int *h)
{
    char *end = NULL;
    long a = strtol(s, &end, 10);
    if (end == s || (*end != 'x' && *end != 'X'))
        return -1;
    const char *p = end + 1;
    long b = strtol(p, &end, 10);
    if (end == p || *end || a < 100 || b < 100 || a > 10000 || b > 10000)
        return -1;
    *w = (int)a;
    *h = (int)b;
    return 0;
}

/* The command line. */
typedef struct s_args {
    const char *out, *title, *panels, *size, *xname;
    opt_list labels;
    double from, to;
    uint64_t session;
    int phase, has_session, sweep, width, height;
    char *pos[CLI_MAXPOS];
    int npos;
} s_args;

/* The checks of a sweep CSV's command line: alone, and none of the trace options. */
static int s_check_sweep(const opt_spec *spec, opt_row *opts, const s_args *a)
{
    static const char *const trace_only[] = {"phase", "from", "to", "session", "label"};
    if (a->npos > 1)
        return opt_usage(spec, "%s is a sweep CSV: it is drawn alone", a->pos[0]);
    for (size_t i = 0; i < sizeof trace_only / sizeof trace_only[0]; i++)
        if (opt_given(opts, trace_only[i]))
            return opt_usage(spec, "--%s is for traces; %s is a sweep CSV", trace_only[i],
                             a->pos[0]);
    return -1;
}

/* Every check that needs no data: -1 to go on, else the exit code. */
static int s_check(const opt_spec *spec, opt_row *opts, s_args *a)
{
    char err[512];
    int cols[PLOT_MAX_PANELS];
    size_t n_cols;
    if (!a->out)
        return opt_usage(spec, "--out FILE.png|FILE.svg is required");
    if (!plot_format(a->out))
        return opt_usage(spec, "--out %s: the name must end in .png or .svg", a->out);
    if (plot_check_out(a->out, err, sizeof err) != 0)
        return opt_usage(spec, "%s", err);
    if (a->size && s_size(a->size, &a->width, &a->height) != 0)
        return opt_usage(spec, "--size: '%s' is not WxH in pixels (100..10000 each)", a->size);
    a->sweep = plot_is_sweep(a->pos[0]);
    if (a->sweep)
        return s_check_sweep(spec, opts, a);
    if (a->xname)
        return opt_usage(spec, "--x is for a sweep CSV (%s is a trace)", a->pos[0]);
    if (a->phase && a->panels)
        return opt_usage(spec, "--panels and --phase do not go together");
    if (!a->phase && plot_parse_panels(a->panels, cols, &n_cols, err, sizeof err) != 0)
        return opt_usage(spec, "%s", err);
    if (!isnan(a->from) && !isnan(a->to) && !(a->to > a->from))
        return opt_usage(spec, "--to must be after --from");
    if (a->labels.n > (size_t)a->npos)
        return opt_usage(spec, "%zu --label for %d trace files", a->labels.n, a->npos);
    return -1;
}

/* Options and --help; -1 to go on, else the exit code. */
static int s_parse(s_args *a, int argc, char **argv)
{
    opt_row opts[] = {
        {ROW_STR("out", &a->out, "FILE", "the figure: FILE.png (pngcairo) or FILE.svg")},
        {ROW_FLAG("phase", &a->phase,
                  "draw the l-v phase portrait (v against l) instead of the panels over time")},
        {ROW_STR("title", &a->title, "T", "title over the figure")},
        {ROW_STR("panels", &a->panels, "LIST",
                 "variables to stack over time, from x,v,z,l,F,vp,u (default v,z,l,F: the paper's "
                 "Figure 4); for a sweep CSV its metrics (default: period, stick_time, "
                 "peak_velocity, mean_velocity, displacement_per_cycle, max_friction, those "
                 "with values)")},
        {ROW_DBL("from", &a->from, "T", "draw from this time on [s]")},
        {ROW_DBL("to", &a->to, "T", "draw up to this time [s]")},
        {ROW_UINT("session", &a->session, "ID",
                  "the session to draw from a recording with several (a session column, or "
                  "an MCAP file's sessions: without it, one line each)"),
         ROW_RANGE(1, UINT32_MAX)},
        {ROW_LIST("label", &a->labels, "TEXT",
                  "legend entry of the next trace file, in order (default: the file name)")},
        {ROW_STR("size", &a->size, "WxH", "size in pixels (default 1000x910, phase 800x650)")},
        {ROW_STR("x", &a->xname, "NAME",
                 "a sweep CSV: the swept parameter on the x axis (default: the first)")},
        OPT_ROW_END};
    opt_spec spec =
        CLI_SPEC("lugre plot", "TRACE.csv|TRACE.mcap [...] | SWEEP.csv",
                 "Draws trace CSV files (header t,x,v,z,l,F,vp,u, as written by simulate, "
                 "trace, watch, monitor --record and the controllers) or their MCAP recordings "
                 "(FILE.mcap: one line per session) with gnuplot: the paper's "
                 "four panels v, z, l, F over time, or with --phase the l-v phase portrait. "
                 "Several files are overlaid, one colour each (the paper's Figures 7 and 8 "
                 "with --panels v). A sweep CSV (as lugre sweep writes it) is drawn alone: its "
                 "metrics against the swept parameter, one line per combination of the other "
                 "swept parameters.",
                 1, PLOT_MAX_TRACES);
    int rc = cli_parse_cmd(&spec, opts, argc, argv, a->pos, &a->npos);
    if (rc < 0)
        rc = s_check(&spec, opts, a);
    a->has_session = opt_given(opts, "session");
    return rc;
}

static int s_draw_sweep(const s_args *a, char *err, size_t errlen)
{
    plot_sweep_spec w = {a->pos[0], a->xname, a->panels, a->out, a->title, a->width, a->height};
    return plot_sweep_draw(&w, err, errlen);
}

static int s_draw_traces(const s_args *a, char *err, size_t errlen)
{
    plot_spec s;
    plot_spec_init(&s);
    s.kind = a->phase ? PLOT_PHASE : PLOT_PANELS;
    s.panels = a->panels;
    s.out = a->out;
    s.title = a->title;
    s.from = a->from;
    s.to = a->to;
    s.has_session = a->has_session;
    s.session = (uint32_t)a->session;
    s.width = a->width;
    s.height = a->height;
    for (int i = 0; i < a->npos; i++) {
        s.traces[i].path = a->pos[i];
        s.traces[i].label = (size_t)i < a->labels.n ? a->labels.v[i] : NULL;
    }
    s.n_traces = (size_t)a->npos;
    return plot_draw(&s, err, errlen);
}

int cmd_plot(lugri_cli *cli, int argc, char **argv)
{
    (void)cli;
    s_args a = {.from = NAN, .to = NAN};
    int rc = s_parse(&a, argc, argv);
    if (rc < 0) {
        char err[512];
        int bad = a.sweep ? s_draw_sweep(&a, err, sizeof err) : s_draw_traces(&a, err, sizeof err);
        if (bad)
            fprintf(stderr, "lugre plot: %s\n", err);
        rc = bad ? CLI_EXIT_FAIL : CLI_EXIT_OK;
    }
    opt_list_free(&a.labels);
    return rc;
}
