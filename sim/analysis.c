/* analysis.c: linearisation (eigenvalues, characteristic polynomial, critical damping) and the
 * online cycle metrics.
 *
 * Metric definitions. "Stick" is |v| below the stick threshold (lugre_stick_threshold()); a
 * breakaway is the moment |v| rises above it, a stick starts when it falls below it again.
 * A cycle ends at a stick start that follows a breakaway. The first cycle runs from the initial
 * state (at rest, spring relaxed in the paper) and is longer than the rest, so period, stick
 * time, slip time and displacement per cycle are means over the complete cycles after it:
 * cycle n = [stick start n-1, stick start n), split at its breakaway into stick and slip.
 * They are undefined (NaN, null on the wire) with fewer than two cycles. Peak velocity, maximum
 * |F| and maximum |l| are taken over the samples and the event states of the whole run; the mean
 * velocity is (x - x0) / (t - t0) over the run.
 */
#include <math.h>
#include <string.h>

#include "lugre/sim.h"

/* ---- linearisation ----------------------------------------------------------------------- */

static void s_block(const lugre_params *p, const lugre_inputs *in, const lugre_state *s, double *a,
                    double *b, double *c, double *d)
{
    double y[LUGRE_NSTATE], J[LUGRE_NSTATE][LUGRE_NSTATE];
    lugre_state_to_array(s, y);
    lugre_plant_jac(p, in, y, J);
    *a = J[LUGRE_IV][LUGRE_IV];
    *b = J[LUGRE_IV][LUGRE_IZ];
    *c = J[LUGRE_IZ][LUGRE_IV];
    *d = J[LUGRE_IZ][LUGRE_IZ];
}

/* x appears in no right-hand side, so J is block triangular: eigenvalue 0 for x, and the
 * (l, v, z) block [[0, -1, 0], [k/m, a, b], [0, c, d]] has
 * det(sI - M) = s^3 - (a + d) s^2 + (a d - b c + k/m) s - (k/m) d. */
void lugre_charpoly(const lugre_params *p, const lugre_inputs *in, const lugre_state *s,
                    double c[4])
{
    double a, b, cc, d;
    s_block(p, in, s, &a, &b, &cc, &d);
    double km = p->k / p->m;
    c[0] = 1.0;
    c[1] = -(a + d);
    c[2] = a * d - b * cc + km;
    c[3] = -km * d;
}

void lugre_charpoly_origin(const lugre_params *p, double c[4])
{
    lugre_state zero = {0, 0, 0, 0};
    lugre_inputs none = {0, 0};
    lugre_charpoly(p, &none, &zero, c);
}

double lugre_critical_damping(const lugre_params *p)
{
    return 2.0 * sqrt(p->k * p->m);
}

static void s_cpoly(const double c[4], double re, double im, double *pr, double *pi, double *dr,
                    double *di)
{
    /* Horner in complex arithmetic for p(s) and p'(s). */
    double vr = c[0], vi = 0, wr = 0, wi = 0;
    for (int i = 1; i < 4; i++) {
        double nwr = wr * re - wi * im + vr, nwi = wr * im + wi * re + vi;
        wr = nwr, wi = nwi;
        double nvr = vr * re - vi * im + c[i], nvi = vr * im + vi * re;
        vr = nvr, vi = nvi;
    }
    *pr = vr, *pi = vi, *dr = wr, *di = wi;
}

static void s_polish(const double c[4], lugre_complex *r)
{
    for (int it = 0; it < 3; it++) {
        double pr, pi, dr, di;
        s_cpoly(c, r->re, r->im, &pr, &pi, &dr, &di);
        double den = dr * dr + di * di;
        if (den == 0 || !isfinite(den))
            return;
        double qr = (pr * dr + pi * di) / den, qi = (pi * dr - pr * di) / den;
        double nr = r->re - qr, ni = r->im - qi;
        double pr2, pi2, t1, t2;
        s_cpoly(c, nr, ni, &pr2, &pi2, &t1, &t2);
        if (!(hypot(pr2, pi2) < hypot(pr, pi)))
            return; /* Newton no longer improves the residual */
        r->re = nr, r->im = ni;
    }
}

static void s_sort(lugre_complex *r, int n)
{
    for (int i = 1; i < n; i++)
        for (int j = i;
             j > 0 && (r[j].re > r[j - 1].re || (r[j].re == r[j - 1].re && r[j].im > r[j - 1].im));
             j--) {
            lugre_complex t = r[j];
            r[j] = r[j - 1];
            r[j - 1] = t;
        }
}

int lugre_cubic_roots(const double c[4], lugre_complex r[3])
{
    if (c[0] == 0 || !isfinite(c[0]) || !isfinite(c[1]) || !isfinite(c[2]) || !isfinite(c[3]))
        return LUGRE_EINVAL;
    double b = c[1] / c[0], cc = c[2] / c[0], d = c[3] / c[0];
    /* Depressed cubic t^3 + P t + Q with s = t - b/3; one real root first. */
    double P = cc - b * b / 3.0;
    double Q = 2.0 * b * b * b / 27.0 - b * cc / 3.0 + d;
    double disc = (Q / 2) * (Q / 2) + (P / 3) * (P / 3) * (P / 3);
    double t;
    if (disc > 0) {
        double sq = sqrt(disc);
        double u = cbrt(-Q / 2 - (Q >= 0 ? sq : -sq));
        t = u != 0 ? u - P / (3 * u) : 0;
    } else if (P < 0) {
        double m = 2 * sqrt(-P / 3);
        double arg = 3 * Q / (P * m);
        arg = arg > 1 ? 1 : arg < -1 ? -1 : arg;
        t = m * cos(acos(arg) / 3); /* the largest of three real roots */
    } else {
        t = 0; /* P = Q = 0: triple root */
    }
    lugre_complex r0 = {t - b / 3, 0};
    double mono[4] = {1, b, cc, d};
    s_polish(mono, &r0);
    r0.im = 0;
    /* Deflate: s^3 + b s^2 + cc s + d = (s - r0)(s^2 + p s + q). */
    double p = b + r0.re;
    double q = fabs(r0.re) > 1 ? -d / r0.re : cc + r0.re * p;
    double dq = p * p / 4 - q;
    lugre_complex r1, r2;
    if (dq >= 0) {
        double sq = sqrt(dq);
        double big = -p / 2 - (p >= 0 ? sq : -sq); /* no cancellation */
        r1.re = big, r1.im = 0;
        r2.re = big != 0 ? q / big : 0, r2.im = 0;
    } else {
        r1.re = -p / 2, r1.im = sqrt(-dq);
        r2.re = -p / 2, r2.im = -r1.im;
    }
    s_polish(mono, &r1);
    s_polish(mono, &r2);
    if (dq < 0) { /* keep the pair conjugate after polishing */
        r2.re = r1.re;
        r2.im = -r1.im;
    }
    r[0] = r0, r[1] = r1, r[2] = r2;
    s_sort(r, 3);
    return LUGRE_OK;
}

int lugre_eigenvalues(const lugre_params *p, const lugre_inputs *in, const lugre_state *s,
                      lugre_complex ev[LUGRE_NSTATE])
{
    double c[4];
    lugre_charpoly(p, in, s, c);
    lugre_complex r[3];
    int rc = lugre_cubic_roots(c, r);
    if (rc != LUGRE_OK)
        return rc;
    ev[0].re = 0, ev[0].im = 0;
    for (int i = 0; i < 3; i++)
        ev[i + 1] = r[i];
    s_sort(ev, LUGRE_NSTATE);
    return LUGRE_OK;
}

/* ---- online cycle metrics ---------------------------------------------------------------- */

static void s_extremes(lugre_metrics_acc *a, const lugre_state *s)
{
    if (s->v > a->peak_v)
        a->peak_v = s->v;
    if (fabs(s->l) > a->max_l)
        a->max_l = fabs(s->l);
}

void lugre_metrics_init(lugre_metrics_acc *a, double t0, const lugre_state *s, int sticking)
{
    memset(a, 0, sizeof *a);
    a->t0 = a->t_last = t0;
    a->x0 = a->x_last = s->x;
    a->sticking = sticking;
    a->stick_since = t0;
    a->first_breakaway = NAN;
    a->last_stick_start = a->last_breakaway = a->last_stick_x = NAN;
    a->peak_v = s->v;
    a->max_l = fabs(s->l);
    a->max_F = 0;
}

void lugre_metrics_sample(lugre_metrics_acc *a, double t, const lugre_state *s, double F)
{
    a->t_last = t;
    a->x_last = s->x;
    s_extremes(a, s);
    if (fabs(F) > a->max_F)
        a->max_F = fabs(F);
}

void lugre_metrics_transition(lugre_metrics_acc *a, double t, const lugre_state *s, int to_stick)
{
    s_extremes(a, s);
    if (t > a->t_last) { /* an event is a sample too: totals stay consistent without one */
        a->t_last = t;
        a->x_last = s->x;
    }
    if (!to_stick == !a->sticking)
        return;
    if (to_stick) {
        if (a->breakaways > 0) {
            if (a->have_stick_start) { /* a complete cycle after the first */
                a->n_complete++;
                a->sum_period += t - a->last_stick_start;
                a->sum_stick += a->last_breakaway - a->last_stick_start;
                a->sum_slip += t - a->last_breakaway;
                a->sum_disp += s->x - a->last_stick_x;
            }
            a->cycles++;
            a->have_stick_start = 1; /* only a stick after a breakaway ends a cycle */
        }
        a->last_stick_start = t;
        a->last_stick_x = s->x;
        a->stick_since = t;
        a->sticking = 1;
    } else {
        a->time_in_stick += t - a->stick_since;
        if (a->breakaways == 0)
            a->first_breakaway = t;
        a->breakaways++;
        a->last_breakaway = t;
        a->sticking = 0;
    }
}

void lugre_metrics_get(const lugre_metrics_acc *a, lugre_metrics *m)
{
    double n = (double)a->n_complete;
    m->cycles = a->cycles;
    m->breakaways = a->breakaways;
    m->first_breakaway = a->first_breakaway;
    m->period = n > 0 ? a->sum_period / n : NAN;
    m->stick_time = n > 0 ? a->sum_stick / n : NAN;
    m->slip_time = n > 0 ? a->sum_slip / n : NAN;
    m->displacement_per_cycle = n > 0 ? a->sum_disp / n : NAN;
    m->peak_velocity = a->peak_v;
    m->mean_velocity = a->t_last > a->t0 ? (a->x_last - a->x0) / (a->t_last - a->t0) : NAN;
    m->max_friction = a->max_F;
    m->max_elongation = a->max_l;
    m->time_in_stick = a->time_in_stick + (a->sticking ? a->t_last - a->stick_since : 0);
    m->sticking = a->sticking;
}
