/* monitor.h: `lugre monitor`, in small parts that share these types:
 *
 *   monitor.c         following sessions: List to find them (and new ones), the subscriber for
 *                     their streams, ReadTrace for gaps and for quiet sessions' tails
 *   monitor_series.c  a scrolling window of (t, v, F, l) per session for the plots
 *   monitor_canvas.c  a dot canvas drawn with Unicode braille (or ASCII) characters
 *   monitor_view.c    the screen (ANSI escapes) and the one-line status without a terminal
 *   monitor_record.c  the CSV recording
 *   cmd_monitor.c     options, the loop, signals, the summary
 */
#ifndef LUGRI_MONITOR_H
#define LUGRI_MONITOR_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "lugre/client.h"

#define MON_MAX_SESSIONS 64 /* followed at once */

/* ---- scrolling window (monitor_series.c) ----------------------------------------------- */

typedef struct mon_point {
    double t, v, F, l;
} mon_point;

typedef struct mon_series {
    mon_point *p; /* ring of cap points, oldest at head */
    size_t cap, head, n;
    double window; /* simulated seconds shown */
    double min_dt; /* points closer than this are not kept: window / (cap / 2) */
} mon_series;

int mon_series_init(mon_series *s, size_t cap, double window);
void mon_series_free(mon_series *s);
/* Adds a sample; a time going backwards (a Reset) starts the window afresh. */
void mon_series_push(mon_series *s, const lugre_sample *x);
/* Point i of the window, 0 the oldest kept. */
const mon_point *mon_series_at(const mon_series *s, size_t i);

/* ---- dot canvas (monitor_canvas.c) ------------------------------------------------------ */

typedef struct mon_canvas {
    int cols, rows; /* character cells */
    int ascii;      /* 1: ASCII, 1 x 2 dots per cell; 0: braille, 2 x 4 */
    uint8_t *cell;  /* dot bits per cell */
} mon_canvas;

int mon_canvas_init(mon_canvas *c, int cols, int rows, int ascii);
void mon_canvas_free(mon_canvas *c);
int mon_canvas_width(const mon_canvas *c);  /* in dots */
int mon_canvas_height(const mon_canvas *c); /* in dots, 0 at the top */
/* A line between two dot positions (clipped). */
void mon_canvas_line(mon_canvas *c, double x0, double y0, double x1, double y1);
/* Row r as text (UTF-8 for braille) into out; returns its length in bytes. */
size_t mon_canvas_row(const mon_canvas *c, int r, char *out, size_t len);

/* ---- recording (monitor_record.c) ------------------------------------------------------- */

typedef struct mon_record mon_record;

/* Opens path ('-': stdout) and writes the header: t,x,v,z,l,F,vp,u, after a session column
 * when with_session; with units, the header names each column's unit. A path ending in .mcap
 * records MCAP instead (with_session and units unused). */
int mon_record_open(mon_record **out, const char *path, int with_session, int units, char *err,
                    size_t errlen);
/* A session is followed: its channel and metadata (MCAP; nothing for CSV). */
void mon_record_session(mon_record *r, const lugre_session_detail *d);
void mon_record_samples(mon_record *r, uint32_t session, const lugre_sample *s, size_t n);
/* Pushes buffered rows to the file (so a killed monitor loses little). */
void mon_record_flush(mon_record *r);
uint64_t mon_record_rows(const mon_record *r);
const char *mon_record_path(const mon_record *r);
/* Closes; -1 with err when a write failed. */
int mon_record_close(mon_record **rp, char *err, size_t errlen);

/* ---- following sessions (monitor.c) ----------------------------------------------------- */

typedef enum mon_state {
    MON_WAITING = 0, /* named but not on the server (yet) */
    MON_FOLLOWING,
    MON_NO_TRACE, /* the session keeps no ring: nothing to follow */
    MON_GONE      /* was followed, no longer on the server */
} mon_state;

typedef struct mon_sess {
    uint32_t id;
    mon_state state;
    lugre_session_info info; /* as the last List said */
    double info_wall;        /* when that List was read */
    double v_stick;          /* the stick threshold of the session's model */
    int have;                /* a sample arrived */
    lugre_sample first, last;
    uint64_t samples;          /* delivered */
    int sticking;              /* |v| < v_stick at the last sample */
    double phase_since;        /* time of the first sample of the current phase */
    uint64_t slips, sticks;    /* phase changes seen in the samples */
    lugre_subscriber_stats st; /* the subscriber's, refreshed after every poll */
    unsigned gap_notes;        /* gaps told so far */
    double last_data_wall, last_catch_up_wall;
    mon_series series;
} mon_sess;

typedef struct mon_opts {
    const uint32_t *ids; /* sessions to follow; none: every session, new ones too */
    size_t n_ids;
    int from_now;       /* follow from the sessions' current end, not from their start */
    double window;      /* simulated seconds in the plots */
    double quiet_s;     /* a session silent this long has its ring read to the end */
    const char *stream; /* stream endpoint */
    /* messages worth telling (gaps, sessions found or gone): to stderr or the screen */
    void (*note)(void *arg, const char *msg);
    void *note_arg;
} mon_opts;

typedef struct mon {
    mon_opts o;
    lugre_client *c; /* borrowed */
    lugre_subscriber *sub;
    mon_record *rec; /* borrowed, may be NULL */
    mon_sess s[MON_MAX_SESSIONS];
    size_t n;
    int skipped;             /* sessions beyond MON_MAX_SESSIONS, not followed */
    uint64_t samples;        /* delivered, all sessions */
    double last_sample_wall; /* 0 before the first sample */
} mon;

int mon_init(mon *m, lugre_client *c, void *zmq_ctx, const mon_opts *o, mon_record *rec, char *err,
             size_t errlen);
/* Lists the server's sessions: follows new ones (named, or all), marks the vanished as gone,
 * refreshes each one's info. */
int mon_discover(mon *m, char *err, size_t errlen);
/* Waits up to timeout_ms for stream messages and handles them; reads the ring of sessions
 * that have been quiet for quiet_s. Returns a lugre_err. */
int mon_poll(mon *m, int timeout_ms);
/* Reads every followed session's ring to its end (before the summary). */
void mon_finish(mon *m);
/* 1 when every named session has been followed and is gone again. */
int mon_all_gone(const mon *m);
/* Sums of the sessions' subscriber counters. */
void mon_totals(const mon *m, lugre_subscriber_stats *tot);
void mon_fini(mon *m);

/* ---- drawing (monitor_view.c) ----------------------------------------------------------- */

typedef struct mon_view {
    int ascii;      /* no braille (not a UTF-8 locale, or --ascii) */
    char note[300]; /* the last message, shown at the bottom */
    const char *server;
    double t0;        /* wall clock at start */
    int paused;       /* the view is frozen (p or space); the session and the recording go on */
    double paused_at; /* wall clock when it was */
    char down[300];   /* "lugred at EP stopped answering" while it does not; "" while it does */
} mon_view;

/* Enters the alternate screen and hides the cursor; mon_view_leave() undoes it. */
void mon_view_enter(FILE *f);
void mon_view_leave(FILE *f);
/* Draws one frame for a terminal of the given size. */
void mon_view_draw(FILE *f, const mon_view *v, const mon *m, int cols, int rows);
/* Redraws the top line alone (the rest of the frame stands still): while paused it keeps
 * saying PAUSED and for how long, and shows a daemon that stopped answering. */
void mon_view_title(FILE *f, const mon_view *v, const mon *m, int cols);
/* One line of status (no terminal). */
void mon_view_status(FILE *f, const mon_view *v, const mon *m);
/* 1 when the last List is newer than the last sample and says the session is elsewhere (a
 * Reset or Restore with no sample since): the header then shows the List's step and t. */
int mon_info_newer(const mon_sess *s);
/* "STICK" / "SLIP" / "-" from the last sample and the session's threshold. */
const char *mon_phase(const mon_sess *s);

#endif
