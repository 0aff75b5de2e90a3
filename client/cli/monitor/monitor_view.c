/* monitor_view.c: what `lugre monitor` shows. On a terminal: a frame of ANSI escapes redrawn
 * in place on the alternate screen (built in memory and written at once, so it does not
 * flicker), per session a header, the state, and plots of v, F and l over the scrolling
 * window; sessions that do not fit get their header only. Without a terminal: one status
 * line. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "clock.h"
#include "monitor.h"

#define S_LABEL_W 11 /* left margin of the plots: variable name and axis values */
#define S_MAX_PH  12 /* rows per plot at most */

/* ANSI: reset, bold, dim, reverse, and the plots' colours */
#define A_RESET "\033[0m"
#define A_BOLD  "\033[1m"
#define A_DIM   "\033[2m"
#define A_REV   "\033[7m"

void mon_view_enter(FILE *f)
{
    fputs("\033[?1049h\033[?25l\033[H\033[2J", f); /* alternate screen, hide the cursor */
    fflush(f);
}

void mon_view_leave(FILE *f)
{
    fputs(A_RESET "\033[?25h\033[?1049l", f);
    fflush(f);
}

int mon_info_newer(const mon_sess *s)
{
    if (!s->have)
        return 1;
    return s->info_wall > s->last_data_wall && s->info.t != s->last.t;
}

const char *mon_phase(const mon_sess *s)
{
    if (!s->have || mon_info_newer(s))
        return "-";
    return s->sticking ? "STICK" : "SLIP";
}

static const char *s_state(const mon_sess *s, double now)
{
    switch (s->state) {
    case MON_WAITING:
        return "waiting for it to appear";
    case MON_NO_TRACE:
        return "keeps no trace";
    case MON_GONE:
        return "gone";
    case MON_FOLLOWING:
        break;
    }
    if (s->info.running)
        return "running";
    return s->have && now - s->last_data_wall < 1.0 ? "live" : "idle";
}

/* A text line cut to `cols` (the text is ASCII), then cleared to the end of the line. */
static void s_line(FILE *f, const char *style, const char *text, int cols)
{
    fprintf(f, "%s%.*s" A_RESET "\033[K\n", style, cols, text);
}

static void s_header(char *buf, size_t len, const mon_sess *s, double now, int down)
{
    const lugre_session_info *i = &s->info;
    int from_info = mon_info_newer(s);
    char since[48] = "";
    if (!from_info)
        snprintf(since, sizeof since, " since %.2f s", s->phase_since);
    /* the step and time of the newest source: the last sample (its step from t, so a Reset
     * or Restore does not confuse it with the sequence number), or the last List */
    double t = from_info ? i->t : s->last.t;
    unsigned long long step = from_info || !(i->dt > 0)
                                  ? (unsigned long long)i->step_index
                                  : (unsigned long long)llround(s->last.t / i->dt);
    char rt[32] = "";
    if (i->mode == LUGRE_MODE_REALTIME)
        snprintf(rt, sizeof rt, " x%g", i->realtime_factor);
    snprintf(buf, len, "session %u  %s  %s  %s%s  dt %g s  step %llu  t %.3f s  %s%s  [%s]",
             (unsigned)s->id, i->label[0] ? i->label : "-", i->preset[0] ? i->preset : "paper-fig4",
             i->mode == LUGRE_MODE_REALTIME ? "realtime" : "lockstep", rt, i->dt, step, t,
             mon_phase(s), since, down ? "not answering" : s_state(s, now));
}

static void s_values(char *buf, size_t len, const mon_sess *s)
{
    const lugre_sample *x = &s->last;
    char st[160];
    snprintf(st, sizeof st, "samples %llu  gaps %llu  read back %llu  lost %llu  slips %llu",
             (unsigned long long)s->samples, (unsigned long long)s->st.gaps,
             (unsigned long long)s->st.filled, (unsigned long long)s->st.lost,
             (unsigned long long)s->slips);
    if (!s->have) {
        snprintf(buf, len, "  no sample yet   %s", st);
        return;
    }
    snprintf(buf, len, "  x %-9.4g v %-9.4g z %-9.3g l %-9.4g F %-9.4g vp %-7.4g u %-7.4g %s", x->x,
             x->v, x->z, x->l, x->F, x->vp, x->u, st);
}

/* The window's time range: it fills from the left, then scrolls. */
static void s_trange(const mon_series *sr, double *t0, double *t1)
{
    double last = mon_series_at(sr, sr->n - 1)->t, first = mon_series_at(sr, 0)->t;
    *t0 = last - sr->window > first ? last - sr->window : first;
    *t1 = *t0 + sr->window;
}

static double s_val(const mon_point *p, int which)
{
    return which == 0 ? p->v : which == 1 ? p->F : p->l;
}

/* One plot of ph rows: v (which 0), F (1) or l (2) over the window. */
static void s_plot(FILE *f, const mon_view *v, const mon_sess *s, int which, int ph, int cols)
{
    static const char *const name[3] = {"v [m/s]", "F [N]", "l [m]"};
    static const char *const tag[3] = {"v", "F", "l"}; /* on the top row, for short plots */
    static const char *const colour[3] = {"\033[36m", "\033[33m", "\033[32m"};
    int pw = cols - S_LABEL_W - 1;
    mon_canvas c;
    if (pw < 4 || mon_canvas_init(&c, pw, ph, v->ascii) != LUGRE_OK)
        return;
    const mon_series *sr = &s->series;
    double lo = INFINITY, hi = -INFINITY, t0 = 0, t1 = 1;
    if (sr->n) {
        s_trange(sr, &t0, &t1);
        for (size_t i = 0; i < sr->n; i++) {
            const mon_point *p = mon_series_at(sr, i);
            if (p->t < t0)
                continue;
            double y = s_val(p, which);
            lo = fmin(lo, y);
            hi = fmax(hi, y);
        }
    }
    if (!(hi >= lo)) {
        lo = -1;
        hi = 1;
    } else if (hi - lo < 1e-12 * (fabs(hi) + 1)) { /* a flat line sits in the middle */
        double d = 0.1 * fabs(hi) + 1e-9;
        lo -= d;
        hi += d;
    }
    int W = mon_canvas_width(&c), H = mon_canvas_height(&c);
    double px = 0, py = 0;
    int have = 0;
    for (size_t i = 0; i < sr->n; i++) {
        const mon_point *p = mon_series_at(sr, i);
        if (p->t < t0)
            continue;
        double x = (p->t - t0) / (t1 - t0) * (W - 1);
        double y = (hi - s_val(p, which)) / (hi - lo) * (H - 1);
        mon_canvas_line(&c, have ? px : x, have ? py : y, x, y);
        px = x;
        py = y;
        have = 1;
    }
    char row[4 * 512 + 8];
    for (int r = 0; r < ph; r++) {
        char lab[32];
        if (r == 0)
            snprintf(lab, sizeof lab, "%s%*.4g", tag[which], S_LABEL_W - 2, hi);
        else if (r == ph - 1)
            snprintf(lab, sizeof lab, "%*.4g", S_LABEL_W - 1, lo);
        else if (r == (ph - 1) / 2)
            snprintf(lab, sizeof lab, "%-*s", S_LABEL_W - 1, name[which]);
        else
            snprintf(lab, sizeof lab, "%*s", S_LABEL_W - 1, "");
        mon_canvas_row(&c, r, row, sizeof row);
        fprintf(f, "%.*s%s%s%s" A_RESET "\033[K\n", S_LABEL_W - 1, lab, v->ascii ? "|" : "\u2502",
                colour[which], row);
    }
    mon_canvas_free(&c);
}

static void s_time_axis(FILE *f, const mon_sess *s, int cols)
{
    double t0 = 0, t1 = s->series.window;
    if (s->series.n)
        s_trange(&s->series, &t0, &t1);
    char left[32], right[32];
    snprintf(left, sizeof left, "t %.2f s", t0);
    snprintf(right, sizeof right, "%.2f s", t1);
    int pw = cols - S_LABEL_W;
    int gap = pw - (int)strlen(left) - (int)strlen(right);
    if (gap < 1)
        gap = 1;
    fprintf(f, A_DIM "%*s%s%*s%s" A_RESET "\033[K\n", S_LABEL_W, "", left, gap, "", right);
}

/* The top line: the keys first (a narrow terminal still shows them), PAUSED and for how long
 * while the view stands still, the daemon's absence in red. */
static void s_title(FILE *f, const mon_view *v, const mon *m, double now, int cols)
{
    char line[1024], keys[96];
    if (v->paused)
        snprintf(keys, sizeof keys, "PAUSED for %.0f s: p or space resumes, q quits",
                 floor(now - v->paused_at));
    else
        snprintf(keys, sizeof keys, "q quits, p pauses");
    if (v->down[0]) /* what the screen shows is what was, until the daemon is back */
        snprintf(line, sizeof line, " lugre monitor  [%s: waiting for it%s]  up %.1f s", v->down,
                 v->paused ? "; PAUSED: p or space resumes, q quits" : ", q quits", now - v->t0);
    else
        snprintf(line, sizeof line,
                 " lugre monitor  [%s]  %s  %zu session%s  up %.1f s  window %g s", keys, v->server,
                 m->n, m->n == 1 ? "" : "s", now - v->t0, m->o.window);
    s_line(f, v->down[0] ? A_REV "\033[31m" : A_REV, line, cols);
}

void mon_view_title(FILE *out, const mon_view *v, const mon *m, int cols)
{
    if (cols > 512)
        cols = 512;
    fputs("\0337\033[H", out); /* save the cursor, home; restored after the line */
    s_title(out, v, m, lugri_mono_s(), cols);
    fputs("\0338", out);
    fflush(out);
}

void mon_view_draw(FILE *out, const mon_view *v, const mon *m, int cols, int rows)
{
    char *buf = NULL;
    size_t blen = 0;
    FILE *f = open_memstream(&buf, &blen);
    if (!f)
        return;
    if (cols > 512)
        cols = 512;
    double now = lugri_mono_s();
    char line[1024];
    fputs("\033[H", f);
    s_title(f, v, m, now, cols);
    int avail = rows - 2, n = (int)m->n;
    int k = 0, ph = 0;
    for (int tryk = n; tryk >= 1; tryk--) { /* sessions with plots: as many as fit */
        int p = (avail - 2 * n - tryk) / (3 * tryk);
        if (p >= 2) {
            k = tryk;
            ph = p < S_MAX_PH ? p : S_MAX_PH;
            break;
        }
    }
    int used = 0;
    if (n == 0) {
        s_line(f, "",
               m->o.n_ids ? " waiting for the sessions to appear"
                          : " no sessions on the server yet (looking every second)",
               cols);
        used++;
    }
    for (int i = 0; i < n && used + 2 <= avail; i++) {
        const mon_sess *s = &m->s[i];
        s_header(line, sizeof line, s, now, v->down[0] != '\0');
        s_line(f, strcmp(mon_phase(s), "STICK") == 0 ? A_BOLD "\033[31m" : A_BOLD, line, cols);
        s_values(line, sizeof line, s);
        s_line(f, "", line, cols);
        used += 2;
        if (i < k) {
            for (int w = 0; w < 3; w++)
                s_plot(f, v, s, w, ph, cols);
            s_time_axis(f, s, cols);
            used += 3 * ph + 1;
        }
    }
    for (; used < avail; used++)
        fputs("\033[K\n", f);
    s_line(f, A_DIM, v->note[0] ? v->note : " ", cols);
    fputs("\033[J", f);
    fclose(f);
    fwrite(buf, 1, blen, out);
    fflush(out);
    free(buf);
}

void mon_view_status(FILE *f, const mon_view *v, const mon *m)
{
    double now = lugri_mono_s();
    fprintf(f, "monitor %.1f s:", now - v->t0);
    if (m->n == 0)
        fputs(m->o.n_ids ? " waiting for the sessions" : " no sessions yet", f);
    for (size_t i = 0; i < m->n; i++) {
        const mon_sess *s = &m->s[i];
        fprintf(f, "%s session %u", i ? ";" : "", (unsigned)s->id);
        if (s->state != MON_FOLLOWING && !s->have) {
            fprintf(f, " %s", s_state(s, now));
            continue;
        }
        if (s->have && mon_info_newer(s)) /* reset or restored, no sample since */
            fprintf(f, " t %.2f s step %llu, no sample since |", s->info.t,
                    (unsigned long long)s->info.step_index);
        else if (s->have)
            fprintf(f, " t %.2f s %s x %.4g v %.4g F %.4g l %.4g |", s->last.t, mon_phase(s),
                    s->last.x, s->last.v, s->last.F, s->last.l);
        fprintf(f, " %llu samples, %llu gaps, %llu read back, %llu lost%s",
                (unsigned long long)s->samples, (unsigned long long)s->st.gaps,
                (unsigned long long)s->st.filled, (unsigned long long)s->st.lost,
                s->state == MON_GONE ? " (gone)" : "");
    }
    fputc('\n', f);
    fflush(f);
}
