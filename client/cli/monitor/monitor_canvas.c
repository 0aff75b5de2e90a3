/* monitor_canvas.c: a canvas of dots in character cells. Braille characters (U+2800 + 8 dot
 * bits) give 2 x 4 dots per cell, so a plot 60 cells wide has 120 points across; where the
 * locale is not UTF-8, ASCII gives 1 x 2 per cell (' ' '\'' '.' ':'). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "monitor.h"

/* Braille dot bits by (column, row) inside a cell: the Unicode order 1-2-3-7 / 4-5-6-8. */
static const uint8_t s_braille[4][2] = {{0x01, 0x08}, {0x02, 0x10}, {0x04, 0x20}, {0x40, 0x80}};

int mon_canvas_init(mon_canvas *c, int cols, int rows, int ascii)
{
    memset(c, 0, sizeof *c);
    if (cols < 1 || rows < 1)
        return LUGRE_EINVAL;
    c->cell = calloc((size_t)cols * (size_t)rows, 1);
    if (!c->cell)
        return LUGRE_ENOMEM;
    c->cols = cols;
    c->rows = rows;
    c->ascii = ascii;
    return LUGRE_OK;
}

void mon_canvas_free(mon_canvas *c)
{
    free(c->cell);
    memset(c, 0, sizeof *c);
}

int mon_canvas_width(const mon_canvas *c)
{
    return c->cols * (c->ascii ? 1 : 2);
}

int mon_canvas_height(const mon_canvas *c)
{
    return c->rows * (c->ascii ? 2 : 4);
}

static void s_dot(mon_canvas *c, int x, int y)
{
    if (x < 0 || y < 0 || x >= mon_canvas_width(c) || y >= mon_canvas_height(c))
        return;
    int dx = c->ascii ? 1 : 2, dy = c->ascii ? 2 : 4;
    uint8_t *cell = &c->cell[(size_t)(y / dy) * (size_t)c->cols + (size_t)(x / dx)];
    *cell |= c->ascii ? (uint8_t)(1u << (y % 2)) : s_braille[y % 4][x % 2];
}

void mon_canvas_line(mon_canvas *c, double x0, double y0, double x1, double y1)
{
    if (!isfinite(x0) || !isfinite(y0) || !isfinite(x1) || !isfinite(y1))
        return;
    /* clamp far-off values so the step count below stays bounded */
    double lim = 4.0 * (mon_canvas_width(c) + mon_canvas_height(c));
    x0 = fmax(-lim, fmin(lim, x0));
    x1 = fmax(-lim, fmin(lim, x1));
    y0 = fmax(-lim, fmin(lim, y0));
    y1 = fmax(-lim, fmin(lim, y1));
    double n = fmax(fabs(x1 - x0), fabs(y1 - y0));
    int steps = (int)ceil(n);
    if (steps < 1)
        steps = 1;
    for (int i = 0; i <= steps; i++) {
        double f = (double)i / steps;
        s_dot(c, (int)lround(x0 + f * (x1 - x0)), (int)lround(y0 + f * (y1 - y0)));
    }
}

size_t mon_canvas_row(const mon_canvas *c, int r, char *out, size_t len)
{
    static const char ascii[4] = {' ', '\'', '.', ':'};
    size_t k = 0;
    for (int i = 0; i < c->cols && k + 4 < len; i++) {
        uint8_t b = c->cell[(size_t)r * (size_t)c->cols + (size_t)i];
        if (c->ascii) {
            out[k++] = ascii[b & 3];
        } else if (b == 0) {
            out[k++] = ' '; /* a blank rather than U+2800: lighter for the terminal */
        } else {
            unsigned cp = 0x2800u + b; /* three UTF-8 bytes: 1110xxxx 10xxxxxx 10xxxxxx */
            out[k++] = (char)(0xE0 | (cp >> 12));
            out[k++] = (char)(0x80 | ((cp >> 6) & 0x3F));
            out[k++] = (char)(0x80 | (cp & 0x3F));
        }
    }
    out[k] = '\0';
    return k;
}
