/* cmd_monitor.c: `lugre monitor [SESSION ...]`: options, the loop (List now and then, poll the
 * stream, redraw a few times a second or print a status line), the end (duration, idle, the
 * named sessions gone, SIGINT/SIGTERM) and the summary. */
#include <langinfo.h>
#include <locale.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include "cli.h"
#include "clock.h"
#include "monitor.h"

static volatile sig_atomic_t s_stop;

/* Keys on a terminal: stdin without line buffering or echo while the monitor runs. */
typedef struct s_keys {
    int on;
    struct termios saved;
} s_keys;

static void s_keys_on(s_keys *k)
{
    k->on = 0;
    if (!isatty(STDIN_FILENO) || tcgetattr(STDIN_FILENO, &k->saved) != 0)
        return;
    struct termios raw = k->saved;
    raw.c_lflag &= ~(tcflag_t)(ICANON | ECHO);
    raw.c_cc[VMIN] = 0;
    raw.c_cc[VTIME] = 0;
    k->on = tcsetattr(STDIN_FILENO, TCSANOW, &raw) == 0;
}

static void s_keys_off(s_keys *k)
{
    if (k->on)
        tcsetattr(STDIN_FILENO, TCSANOW, &k->saved);
    k->on = 0;
}

/* The next key pressed, or 0. */
static int s_key(const s_keys *k)
{
    if (!k->on)
        return 0;
    struct pollfd p = {.fd = STDIN_FILENO, .events = POLLIN};
    unsigned char c;
    if (poll(&p, 1, 0) == 1 && read(STDIN_FILENO, &c, 1) == 1)
        return c;
    return 0;
}

static void s_on_signal(int sig)
{
    s_stop = sig;
}

typedef struct s_ui {
    int tty;
    mon_view view;
} s_ui;

static void s_note(void *arg, const char *msg)
{
    s_ui *ui = arg;
    if (ui->tty)
        snprintf(ui->view.note, sizeof ui->view.note, " %.290s", msg);
    else
        fprintf(stderr, "lugre monitor: %s\n", msg);
}

static void s_term_size(int *cols, int *rows)
{
    struct winsize ws;
    if (ioctl(STDOUT_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0 && ws.ws_row > 0) {
        *cols = ws.ws_col;
        *rows = ws.ws_row;
    } else {
        *cols = 80;
        *rows = 24;
    }
}

static int s_utf8_locale(void)
{
    setlocale(LC_CTYPE, "");
    const char *cs = nl_langinfo(CODESET);
    return cs && (strcmp(cs, "UTF-8") == 0 || strcmp(cs, "utf8") == 0);
}

static void s_summary_text(FILE *f, const mon *m, const char *rec, uint64_t rows, double wall,
                           const char *ended)
{
    lugre_subscriber_stats t;
    mon_totals(m, &t);
    fprintf(f,
            "lugre monitor: %zu session%s, %llu samples in %.1f s (%s); %llu gap%s, %llu samples "
            "read back, %llu lost",
            m->n, m->n == 1 ? "" : "s", (unsigned long long)m->samples, wall, ended,
            (unsigned long long)t.gaps, t.gaps == 1 ? "" : "s", (unsigned long long)t.filled,
            (unsigned long long)t.lost);
    if (rec)
        fprintf(f, "; %llu rows recorded to %s", (unsigned long long)rows, rec);
    fputc('\n', f);
    for (size_t i = 0; i < m->n; i++) {
        const mon_sess *s = &m->s[i];
        fprintf(f, "  session %u (%s): ", (unsigned)s->id, s->info.label[0] ? s->info.label : "-");
        if (s->have)
            fprintf(f, "%llu samples, t %.6g..%.6g s, %llu slips, %llu sticks, ",
                    (unsigned long long)s->samples, s->first.t, s->last.t,
                    (unsigned long long)s->slips, (unsigned long long)s->sticks);
        else
            fprintf(f, "%s, ",
                    s->state == MON_WAITING    ? "never appeared"
                    : s->state == MON_NO_TRACE ? "keeps no trace"
                                               : "no samples");
        fprintf(f, "%llu gaps, %llu read back, %llu lost\n", (unsigned long long)s->st.gaps,
                (unsigned long long)s->st.filled, (unsigned long long)s->st.lost);
    }
    if (t.lost)
        fprintf(f,
                "lugre monitor: %llu samples were no longer in the ring buffer when they were "
                "asked for%s%s%s (a larger --ring at Create, or a faster reader, keeps them)\n",
                (unsigned long long)t.lost, rec ? " and are missing from " : "", rec ? rec : "",
                rec ? "" : "");
}

static void s_summary_json(FILE *f, const mon *m, uint64_t rows, double wall, const char *ended)
{
    static const char *const st[] = {"waiting", "following", "no_trace", "gone"};
    lugre_subscriber_stats t;
    mon_totals(m, &t);
    jw w;
    jw_init(&w, f);
    jw_obj(&w, NULL);
    jw_str(&w, "ended", ended);
    w.digits = 6; /* a wall time, to the microsecond */
    jw_num(&w, "wall_s", wall);
    w.digits = 0;
    jw_u64(&w, "samples", m->samples);
    jw_u64(&w, "recorded", rows);
    jw_u64(&w, "gaps", t.gaps);
    jw_u64(&w, "filled", t.filled);
    jw_u64(&w, "lost", t.lost);
    jw_arr(&w, "sessions");
    for (size_t i = 0; i < m->n; i++) {
        const mon_sess *s = &m->s[i];
        jw_obj(&w, NULL);
        jw_u64(&w, "id", s->id);
        jw_str(&w, "label", s->info.label);
        jw_str(&w, "state", st[s->state]);
        jw_u64(&w, "samples", s->samples);
        jw_num(&w, "first_t", s->have ? s->first.t : NAN);
        jw_num(&w, "last_t", s->have ? s->last.t : NAN);
        jw_u64(&w, "slips", s->slips);
        jw_u64(&w, "sticks", s->sticks);
        jw_u64(&w, "gaps", s->st.gaps);
        jw_u64(&w, "filled", s->st.filled);
        jw_u64(&w, "lost", s->st.lost);
        jw_u64(&w, "duplicates", s->st.duplicates);
        jw_end(&w, '}');
    }
    jw_end(&w, ']');
    jw_end(&w, '}');
}

/* The command line: what the options table fills in, kept together so the pieces below share it. */
typedef struct s_args {
    const char *record, *summary;
    double duration, window, refresh, status_every, list_every;
    uint64_t idle_ms;
    int no_tty, from_now, ascii, units;
    uint32_t ids[CLI_MAXPOS]; /* the named sessions; mon keeps a pointer to them */
    int npos;
    int tty; /* a screen, not status lines */
} s_args;

/* The session ids; -1 to go on, else the usage exit code. */
static int s_ids(const opt_spec *spec, char **pos, int npos, uint32_t *ids)
{
    for (int i = 0; i < npos; i++) {
        int rc = cli_session_arg(spec, pos[i], &ids[i]);
        if (rc >= 0)
            return rc;
    }
    return -1;
}

/* Options, --help and the checks made before connecting; -1 to go on, else the exit code. */
static int s_parse(lugri_cli *cli, s_args *a, int argc, char **argv)
{
    *a = (s_args){.window = 10, .refresh = 5, .status_every = 1, .list_every = 1};
    opt_row opts[] = {
        {ROW_STR("record", &a->record, "FILE",
                 "write every sample as CSV: t,x,v,z,l,F,vp,u (numbers that read back to the "
                 "same double), after a session column unless exactly one SESSION is given "
                 "('-': stdout, with --no-tty); a FILE ending in .mcap is an MCAP recording "
                 "instead (lugre.v1.Sample, one channel per session)")},
        {ROW_FLAG("units", &a->units,
                  "--record's header with units: t[s],x[m],v[m/s],...,F[N],...")},
        {ROW_FLAG(
            "no-tty", &a->no_tty,
            "no screen: a status line every --status-every seconds (also when stdout is not a "
            "terminal)")},
        {ROW_DBL("duration", &a->duration, "S", "end after this many seconds"), ROW_POSITIVE},
        {ROW_UINT("until-idle", &a->idle_ms, "MS",
                  "end once no sample has come for this long (counted from the first sample)"),
         ROW_RANGE(1, 86400000)},
        {ROW_DBL("window", &a->window, "S", "simulated seconds in the plots"), ROW_DEF("10"),
         ROW_FLAGS(OPT_BOUNDED | OPT_MIN_OPEN | OPT_SHOW_DEF), .max = HUGE_VAL},
        {ROW_DBL("refresh", &a->refresh, "HZ", "redraws per second"), ROW_DEF("5"),
         ROW_FLAGS(OPT_BOUNDED | OPT_SHOW_DEF), .min = 0.2, .max = 50},
        {ROW_DBL("status-every", &a->status_every, "S",
                 "seconds between status lines without a terminal"),
         ROW_DEF("1"), ROW_FLAGS(OPT_BOUNDED | OPT_SHOW_DEF), .min = 0.05, .max = HUGE_VAL},
        {ROW_DBL("list-every", &a->list_every, "S",
                 "seconds between looks for new and vanished sessions"),
         ROW_DEF("1"), ROW_FLAGS(OPT_BOUNDED | OPT_SHOW_DEF), .min = 0.05, .max = HUGE_VAL},
        {ROW_FLAG("from-now", &a->from_now,
                  "follow from the sessions' current end instead of their oldest kept sample")},
        {ROW_FLAG("ascii", &a->ascii, "plot with ASCII instead of Unicode braille")},
        {ROW_STR("summary", &a->summary, "FILE", "also write the summary as JSON to FILE")},
        OPT_ROW_END};
    opt_spec spec = CLI_SPEC(
        "lugre monitor", "[SESSION ...]",
        "Follows sessions live: each one's state, stick/slip phase and plots of v, F and l over "
        "a scrolling window. Without SESSION it follows every session and picks up new ones; a "
        "named session that does not exist yet is waited for. Samples come from the stream; "
        "gaps are filled from the session's ring buffer (ReadTrace), and a session is followed "
        "from its oldest kept sample, so --record holds every sample while the ring still had "
        "it, and the summary (stderr) says how many it did not. Ends on --duration, "
        "--until-idle, when every named session is gone, on Ctrl-C, or on q at a terminal; p or "
        "space pauses the view (the session and --record go on; the top line says PAUSED). The "
        "header follows Reset and "
        "Restore. Exit status 1 when samples of a recording were lost.",
        0, CLI_MAXPOS);
    char *pos[CLI_MAXPOS];
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &a->npos);
    if (rc < 0)
        rc = s_ids(&spec, pos, a->npos, a->ids);
    if (rc < 0)
        rc = cli_need_server(cli, "monitor");
    a->tty = !a->no_tty && isatty(STDOUT_FILENO);
    if (rc < 0 && a->record && strcmp(a->record, "-") == 0 && a->tty)
        rc = opt_usage(&spec, "--record - writes to stdout: give --no-tty");
    return rc;
}

/* The follower, told where the stream is and whom to tell what it notices. */
static int s_mon_start(mon *m, lugri_cli *cli, const s_args *a, const char *ep, s_ui *ui,
                       mon_record *rec, char *err, size_t errlen)
{
    mon_opts mo = {.ids = a->ids,
                   .n_ids = (size_t)a->npos,
                   .from_now = a->from_now,
                   .window = a->window,
                   .quiet_s = 0.5,
                   .stream = ep,
                   .note = s_note,
                   .note_arg = ui};
    if (mon_init(m, cli->client, cli->ctx, &mo, rec, err, errlen) != LUGRE_OK)
        return -1;
    return mon_discover(m, err, errlen) != LUGRE_OK ? -1 : 0;
}

/* SIGINT and SIGTERM end the loop instead of the process, so the summary is still written. */
static void s_signals_on(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = s_on_signal; /* no SA_RESTART: the poll returns at once */
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

/* One frame at the terminal's current size (it may have been resized since the last). */
static void s_draw(s_ui *ui, const mon *m)
{
    int cols, rows;
    s_term_size(&cols, &rows);
    mon_view_draw(stdout, &ui->view, m, cols, rows);
}

/* The daemon's state on the screen: gone (the words, once, as a note too) or back (a List
 * answered and the stream is up again). */
static void s_daemon(s_ui *ui, const mon *m, int gone, int answered)
{
    if (gone && !ui->view.down[0]) {
        snprintf(ui->view.down, sizeof ui->view.down, LUGRE_STOPPED_ANSWERING, ui->view.server);
        s_note(ui, ui->view.down);
    } else if (answered && ui->view.down[0] && lugre_subscriber_down_ms(m->sub) == 0) {
        s_note(ui, "lugred answers again");
        ui->view.down[0] = '\0';
    }
}

/* The keys: 1 on q; p or space toggles the pause and shows it at once. */
static int s_on_key(const s_keys *keys, s_ui *ui, const mon *m, double *next_out)
{
    int key = s_key(keys);
    if (key == 'q' || key == 'Q')
        return 1;
    if (key == 'p' || key == 'P' || key == ' ') {
        ui->view.paused = !ui->view.paused;
        *next_out = lugri_mono_s(); /* resumed: the next frame at once */
        if (ui->view.paused) {      /* one last frame that says so, then it stands still */
            ui->view.paused_at = *next_out;
            s_draw(ui, m);
            *next_out += 1.0; /* its top line is redrawn once a second */
        }
    }
    return 0;
}

/* Why the monitor ends now (--duration, --until-idle, the named sessions gone), or NULL. */
static const char *s_end_reason(const s_args *a, const mon *m, double now, double t0)
{
    if (a->duration > 0 && now - t0 >= a->duration)
        return "duration";
    if (a->idle_ms && m->last_sample_wall > 0 &&
        (now - m->last_sample_wall) * 1000.0 >= (double)a->idle_ms)
        return "idle";
    if (mon_all_gone(m))
        return "sessions gone";
    return NULL;
}

/* The loop: keys, the end conditions, List now and then, redraw or status, flush, poll. Sets
 * *ended; returns the exit code so far. */
static int s_follow(const s_args *a, mon *m, s_ui *ui, const s_keys *keys, mon_record *rec,
                    FILE *status, const char **ended)
{
    char err[512];
    double t0 = ui->view.t0, next_list = t0 + a->list_every, next_out = t0, next_flush = t0 + 0.25;
    double out_every = a->tty ? 1.0 / a->refresh : a->status_every;
    while (!s_stop) {
        if (s_on_key(keys, ui, m, &next_out)) {
            *ended = "q";
            break;
        }
        double now = lugri_mono_s();
        const char *why = s_end_reason(a, m, now, t0);
        if (why) {
            *ended = why;
            break;
        }
        if (now >= next_list) {
            int e = mon_discover(m, err, sizeof err);
            s_daemon(ui, m, e == LUGRE_ETIMEOUT, e == LUGRE_OK);
            next_list = lugri_mono_s() + a->list_every;
        }
        s_daemon(ui, m, lugre_subscriber_down_ms(m->sub) >= LUGRE_CLIENT_DEAD_AFTER_MS, 0);
        if (ui->view.down[0] && !a->tty) { /* no screen to show it on: the follower ends */
            *ended = "lugred stopped answering";
            return CLI_EXIT_FAIL;
        }
        if (now >= next_out && a->tty && ui->view.paused) { /* the frame stands still */
            int cols, rows;
            s_term_size(&cols, &rows);
            mon_view_title(stdout, &ui->view, m, cols);
            next_out = now + 1.0;
        } else if (now >= next_out) {
            if (a->tty)
                s_draw(ui, m);
            else
                mon_view_status(status, &ui->view, m);
            next_out = now + out_every;
        }
        if (rec && now >= next_flush) {
            mon_record_flush(rec);
            next_flush = now + 0.25;
        }
        double wait = fmin(fmin(next_out, next_list) - lugri_mono_s(), 0.1);
        int e = mon_poll(m, wait > 0 ? (int)ceil(wait * 1000) : 0);
        if (e != LUGRE_OK && e != LUGRE_ETIMEOUT) {
            snprintf(err, sizeof err, "stream: %s", lugre_strerror(e));
            s_note(ui, err);
            *ended = "stream failed";
            return CLI_EXIT_FAIL;
        }
    }
    return CLI_EXIT_OK;
}

/* --summary FILE: the JSON summary; 0, or -1 when it could not be written. */
static int s_write_summary(const char *path, const mon *m, uint64_t rows, double wall,
                           const char *ended)
{
    FILE *f = fopen(path, "w");
    if (f) {
        s_summary_json(f, m, rows, wall, ended);
        if (fclose(f) != 0)
            f = NULL;
    }
    return f ? 0 : -1;
}

/* After the loop: closes the recording, writes the summaries, and turns lost samples of a
 * recording into exit status 1. */
static int s_report(const s_args *a, const mon *m, mon_record **rec, double t0, const char *ended,
                    int rc)
{
    char err[512];
    double wall = lugri_mono_s() - t0;
    uint64_t rows = *rec ? mon_record_rows(*rec) : 0;
    const char *rec_path = a->record && strcmp(a->record, "-") != 0 ? a->record
                           : a->record                              ? "stdout"
                                                                    : NULL;
    if (*rec && mon_record_close(rec, err, sizeof err) != 0) {
        fprintf(stderr, "lugre monitor: %s\n", err);
        rc = CLI_EXIT_FAIL;
    }
    s_summary_text(stderr, m, rec_path, rows, wall, ended);
    if (a->summary && s_write_summary(a->summary, m, rows, wall, ended) != 0) {
        fprintf(stderr, "lugre monitor: --summary %s: cannot write\n", a->summary);
        rc = CLI_EXIT_FAIL;
    }
    lugre_subscriber_stats tot;
    mon_totals(m, &tot);
    if (a->record && tot.lost)
        rc = CLI_EXIT_FAIL;
    return rc;
}

int cmd_monitor(lugri_cli *cli, int argc, char **argv)
{
    s_args a;
    int rc = s_parse(cli, &a, argc, argv);
    if (rc >= 0)
        return rc;
    if ((rc = cli_connect(cli, "monitor")) != CLI_EXIT_OK)
        return rc;
    const char *ep = cli_stream_endpoint(cli);
    if (!ep) {
        fprintf(stderr, "lugre monitor: the server named no stream endpoint; give --stream EP\n");
        return CLI_EXIT_FAIL;
    }

    char err[512];
    mon_record *rec = NULL;
    if (a.record &&
        mon_record_open(&rec, a.record, a.npos != 1, a.units, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "lugre monitor: %s\n", err);
        return CLI_EXIT_FAIL;
    }
    s_ui ui;
    memset(&ui, 0, sizeof ui);
    ui.tty = a.tty;
    ui.view.ascii = a.ascii || !s_utf8_locale();
    ui.view.server = cli->server;
    ui.view.t0 = lugri_mono_s();
    mon m;
    if (s_mon_start(&m, cli, &a, ep, &ui, rec, err, sizeof err) != 0) {
        fprintf(stderr, "lugre monitor: %s\n", err);
        mon_fini(&m);
        mon_record_close(&rec, err, sizeof err);
        return CLI_EXIT_FAIL;
    }

    s_signals_on();
    s_keys keys = {0};
    if (a.tty) {
        mon_view_enter(stdout);
        s_keys_on(&keys);
    }
    const char *ended = "signal";
    /* status lines go to stdout, unless the recording does */
    FILE *status = a.record && strcmp(a.record, "-") == 0 ? stderr : stdout;
    rc = s_follow(&a, &m, &ui, &keys, rec, status, &ended);
    mon_finish(&m); /* what the rings still hold of the last moments */
    s_keys_off(&keys);
    if (a.tty)
        mon_view_leave(stdout);
    else
        mon_view_status(status, &ui.view, &m);
    rc = s_report(&a, &m, &rec, ui.view.t0, ended, rc);
    mon_fini(&m);
    return rc;
}
