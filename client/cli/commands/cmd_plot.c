/* cmd_plot.c: `lugre plot`: the paper's figures from trace CSV files, drawn by gnuplot
 * (plot.c). Needs no server. */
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

int cmd_plot(lugri_cli *cli, int argc, char **argv)
{
    (void)cli;
    const char *out = NULL, *title = NULL, *panels = NULL, *size = NULL;
    cli_list labels = {0};
    double from = NAN, to = NAN;
    uint64_t session = 0;
    int phase = 0;
    cli_opt opts[] = {
        {ROW_STR("out", &out, "FILE", "the figure: FILE.png (pngcairo) or FILE.svg")},
        {ROW_FLAG("phase", &phase,
                  "draw the l-v phase portrait (v against l) instead of the panels over time")},
        {ROW_STR("title", &title, "T", "title over the figure")},
        {ROW_STR("panels", &panels, "LIST",
                 "variables to stack over time, from x,v,z,l,F,vp,u (default v,z,l,F: the paper's "
                 "Figure 4)")},
        {ROW_DBL("from", &from, "T", "draw from this time on [s]")},
        {ROW_DBL("to", &to, "T", "draw up to this time [s]")},
        {ROW_UINT("session", &session, "ID",
                  "the session to draw from a recording with a session column"),
         ROW_RANGE(1, UINT32_MAX)},
        {ROW_LIST("label", &labels, "TEXT",
                  "legend entry of the next trace file, in order (default: the file name)")},
        {ROW_STR("size", &size, "WxH", "size in pixels (default 1000x910, phase 800x650)")},
        OPT_ROW_END};
    cli_spec spec =
        CLI_SPEC("lugre plot", "TRACE.csv [TRACE.csv ...]",
                 "Draws trace CSV files (header t,x,v,z,l,F,vp,u, as written by simulate, "
                 "watch, monitor --record and the controllers) with gnuplot: the paper's "
                 "four panels v, z, l, F over time, or with --phase the l-v phase portrait. "
                 "Several files are overlaid, one colour each (the paper's Figures 7 and 8 "
                 "with --panels v).",
                 1, PLOT_MAX_TRACES);
    char *pos[CLI_MAXPOS];
    int npos = 0;
    char err[512];
    plot_spec s;
    plot_spec_init(&s);
    int cols[PLOT_MAX_PANELS];
    size_t n_cols;
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    if (rc < 0 && !out)
        rc = cli_usage(&spec, "--out FILE.png|FILE.svg is required");
    if (rc < 0 && !plot_format(out))
        rc = cli_usage(&spec, "--out %s: the name must end in .png or .svg", out);
    if (rc < 0 && plot_check_out(out, err, sizeof err) != 0)
        rc = cli_usage(&spec, "%s", err);
    if (rc < 0 && phase && panels)
        rc = cli_usage(&spec, "--panels and --phase do not go together");
    if (rc < 0 && !phase && plot_parse_panels(panels, cols, &n_cols, err, sizeof err) != 0)
        rc = cli_usage(&spec, "%s", err);
    if (rc < 0 && !isnan(from) && !isnan(to) && !(to > from))
        rc = cli_usage(&spec, "--to must be after --from");
    if (rc < 0 && labels.n > (size_t)npos)
        rc = cli_usage(&spec, "%zu --label for %d trace files", labels.n, npos);
    if (rc < 0 && size && s_size(size, &s.width, &s.height) != 0)
        rc = cli_usage(&spec, "--size: '%s' is not WxH in pixels (100..10000 each)", size);
    if (rc >= 0) {
        cli_list_free(&labels);
        return rc;
    }
    s.kind = phase ? PLOT_PHASE : PLOT_PANELS;
    s.panels = panels;
    s.out = out;
    s.title = title;
    s.from = from;
    s.to = to;
    s.has_session = opt_given(opts, "session");
    s.session = (uint32_t)session;
    for (int i = 0; i < npos; i++) {
        s.traces[i].path = pos[i];
        s.traces[i].label = (size_t)i < labels.n ? labels.v[i] : NULL;
    }
    s.n_traces = (size_t)npos;
    rc = plot_draw(&s, err, sizeof err) == 0 ? CLI_EXIT_OK : CLI_EXIT_FAIL;
    if (rc != CLI_EXIT_OK)
        fprintf(stderr, "lugre plot: %s\n", err);
    cli_list_free(&labels);
    return rc;
}
