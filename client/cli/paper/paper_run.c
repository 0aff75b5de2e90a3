/* paper_run.c: the paper's studies and one run of a study through the service: a lockstep
 * session of the preset, advanced with every step's sample read back from its ring
 * (cli_advance, as `lugre simulate --csv` does, so nothing is lost), the trace written as
 * CSV, the session's metrics and its linearisation at the final state kept for the claims. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "clock.h"
#include "paper.h"

#define S_RING 32768u

/* The durations follow examples/paper_demo.c; --quick keeps at least three cycles of each
 * limit cycle after the first, so the verdicts can still be reached. */
static const paper_study s_studies[] = {
    {"paper-fig4", "fig4", "Figure 4", 200, 30, 30, 0},
    {"paper-sigma2-0.2", "sigma2-0.2", "Figures 5(a) and 6(a)", 200, 30, 30, 1},
    {"paper-sigma2-0.5", "sigma2-0.5", "Figures 5(b) and 6(b)", 200, 30, 30, 1},
    {"paper-sigma2-crit", "sigma2-crit", "Section 2, sigma2 = 2 sqrt 2 (no figure)", 200, 30, 30,
     1},
    {"paper-vp-0.2", "vp-0.2", "Figure 7 and the conclusions", 400, 70, 100, 1},
    {"paper-vp-fast", "vp-fast", "Figure 7", 200, 30, 30, 1},
    {"paper-k-0.5", "k-0.5", "Figure 8", 400, 60, 60, 0},
    {"paper-k-8", "k-8", "Figure 8", 200, 30, 30, 0},
};

const paper_study *paper_studies(size_t *n)
{
    *n = sizeof s_studies / sizeof s_studies[0];
    return s_studies;
}

typedef struct s_scan {
    FILE *f;
    double v_stick;
    int have, sticking, slipped;
    double last_t, last_stick_start;
} s_scan;

/* Writes the row and follows the stick/slip phase by the metrics' own threshold. */
static void s_on_sample(void *arg, const lugre_sample *s)
{
    s_scan *c = arg;
    if (c->have && !(s->t > c->last_t))
        return; /* one row per time */
    trace_csv_row(c->f, s);
    int stick = fabs(s->v) < c->v_stick;
    if (c->have && stick && !c->sticking && c->slipped)
        c->last_stick_start = s->t;
    if (!stick)
        c->slipped = 1;
    c->sticking = stick;
    c->have = 1;
    c->last_t = s->t;
}

static void s_fail(paper_result *r, lugri_cli *cli, const char *what, int rc)
{
    const lugre_client_error *e = cli->client ? lugre_client_last_error(cli->client) : NULL;
    snprintf(r->err, sizeof r->err, "%s: %s", what,
             e && e->code == rc && *e->message ? e->message : lugre_strerror(rc));
}

/* The study's lockstep session; its ring (in *ring) no larger than the daemon allows. */
static int s_create(lugri_cli *cli, const paper_study *st, uint32_t *ring, lugre_session_info *info)
{
    *ring = S_RING;
    const lugre_limits *lim = &cli->hello.limits;
    if (lim->max_ring_capacity && lim->max_ring_capacity < *ring)
        *ring = lim->max_ring_capacity;
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    co.preset = st->preset;
    co.label = "lugre paper";
    co.ring_capacity = *ring;
    return lugre_client_create(cli->client, &co, info);
}

/* From the session's detail: its step and parameters kept in r, the trace's header and first
 * row (the state before the first step) written to f, the scan that follows it set up. */
static void s_trace_start(paper_result *r, const lugre_session_detail *d, FILE *f, s_scan *sc)
{
    r->dt = d->info.dt > 0 ? d->info.dt : d->solver.dt;
    r->p = d->model.p;
    r->v_stick = r->p.v_stick > 0 ? r->p.v_stick : r->p.vs / 2;
    *sc = (s_scan){f, r->v_stick, 0, 0, 0, 0, NAN};
    trace_csv_header(f, 0);
    lugre_sample s0 = {0,          d->info.t,    d->state.x,   d->state.v, d->state.z,
                       d->state.l, d->outputs.F, d->inputs.vp, d->inputs.u};
    s_on_sample(sc, &s0);
}

/* Steps the session to until, every sample read back into the trace; its last step's metrics,
 * state and inputs kept in r. 0, or -1 with r->err said. */
static int s_advance(lugri_cli *cli, uint32_t id, const lugre_session_detail *d, uint32_t ring,
                     double until, s_scan *sc, paper_result *r)
{
    cli_advance a;
    memset(&a, 0, sizeof a);
    a.id = id;
    a.step0 = d->info.step_index;
    a.steps = cli_steps_to(until, r->dt);
    a.read_trace = 1;
    a.max_chunk = ring;
    a.seq = d->counters.next_seq;
    a.on_sample = s_on_sample;
    a.arg = sc;
    int rc = cli_advance_run(cli, &a);
    if (a.interrupted) {
        snprintf(r->err, sizeof r->err, "interrupted");
        return -1;
    }
    if (rc != LUGRE_OK) {
        if (rc == LUGRE_ELIMIT && a.lost)
            snprintf(r->err, sizeof r->err, "%llu samples were no longer in the ring",
                     (unsigned long long)a.lost);
        else
            s_fail(r, cli, a.what ? a.what : "step", rc);
        return -1;
    }
    r->steps = a.done;
    r->m = a.last.metrics;
    r->final = a.last.state;
    r->in = a.last.inputs;
    r->last_stick_start = sc->last_stick_start;
    return 0;
}

/* The linearisation at the final state, when the daemon gives it. */
static void s_linearize(lugri_cli *cli, uint32_t id, paper_result *r)
{
    lugre_linearize_opts lo = {.session_id = id};
    lugre_linearization lz;
    if (lugre_client_linearize(cli->client, &lo, &lz) == LUGRE_OK) {
        r->have_eig = 1;
        r->n_eig = lz.n_eigenvalues;
        memcpy(r->eig, lz.eigenvalues, sizeof r->eig);
        r->critical_damping = lz.critical_damping;
    }
}

/* The trace file closed: renamed from part to r->csv when the run is whole, removed otherwise
 * (no trace cut short). */
static void s_trace_close(paper_result *r, FILE *f, const char *part)
{
    r->rows = 0;
    if (fclose(f) != 0 && r->ok) {
        snprintf(r->err, sizeof r->err, "%s: write failed", r->csv);
        r->ok = 0;
    }
    if (r->ok && rename(part, r->csv) != 0) {
        snprintf(r->err, sizeof r->err, "%s: %s", r->csv, strerror(errno));
        r->ok = 0;
    }
    if (r->ok)
        r->rows = r->steps + 1;
    else
        unlink(part);
}

void paper_run(lugri_cli *cli, const paper_study *st, double until, const char *dir,
               paper_result *r)
{
    memset(r, 0, sizeof *r);
    r->st = st;
    r->until = until;
    r->last_stick_start = NAN;
    double t0 = lugri_mono_s();
    snprintf(r->csv, sizeof r->csv, "%s/%s.csv", dir, st->name);
    uint32_t ring;
    lugre_session_info info;
    int rc = s_create(cli, st, &ring, &info);
    if (rc != LUGRE_OK) {
        s_fail(r, cli, "create", rc);
        return;
    }
    FILE *f = NULL;
    char part[sizeof r->csv + 8]; /* the trace is written here, renamed when whole */
    snprintf(part, sizeof part, "%s.part", r->csv);
    lugre_session_detail d;
    if ((rc = lugre_client_get(cli->client, info.id, &d)) != LUGRE_OK) {
        s_fail(r, cli, "get", rc);
    } else if (!(f = fopen(part, "w"))) {
        snprintf(r->err, sizeof r->err, "%s: %s", r->csv, strerror(errno));
    } else {
        setvbuf(f, NULL, _IOFBF, 1 << 16);
        s_scan sc;
        s_trace_start(r, &d, f, &sc);
        if (s_advance(cli, info.id, &d, ring, until, &sc, r) == 0) {
            s_linearize(cli, info.id, r);
            r->ok = 1;
        }
    }
    if (f)
        s_trace_close(r, f, part);
    if (lugre_client_down_ms(cli->client) == 0)
        lugre_client_destroy_session(cli->client, info.id);
    r->wall_s = lugri_mono_s() - t0;
}
