/* tui_braille.c - a dot canvas drawn as Unicode braille: each cell holds
 * 2 x 4 dots (U+2800 plus one bit per dot), lines by Bresenham after
 * clipping them to the canvas (Liang-Barsky), so a zoomed-in sheet costs no
 * more than the canvas has dots. */
#include "tui/tui_int.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The dot bits of U+2800..U+28FF, by column and row of the cell. */
static const uint8_t dot_bit[2][4] = {{0x01, 0x02, 0x04, 0x40}, {0x08, 0x10, 0x20, 0x80}};

int tui_canvas_init(tui_canvas *c, int w, int h)
{
    memset(c, 0, sizeof *c);
    if (w <= 0 || h <= 0)
        return 0;
    c->bits = calloc((size_t)w * (size_t)h, 1);
    c->cls = calloc((size_t)w * (size_t)h, 1);
    if (!c->bits || !c->cls) {
        tui_canvas_free(c);
        return -1;
    }
    c->w = w, c->h = h;
    return 0;
}

void tui_canvas_free(tui_canvas *c)
{
    free(c->bits);
    free(c->cls);
    memset(c, 0, sizeof *c);
}

static void plot(tui_canvas *c, long x, long y, uint8_t cls)
{
    if (x < 0 || y < 0 || x >= 2L * c->w || y >= 4L * c->h)
        return;
    size_t i = (size_t)(y / 4) * (size_t)c->w + (size_t)(x / 2);
    c->bits[i] |= dot_bit[x % 2][y % 4];
    if (cls > c->cls[i])
        c->cls[i] = cls;
}

void tui_canvas_dot(tui_canvas *c, double x, double y, uint8_t cls)
{
    if (isfinite(x) && isfinite(y) && x >= 0 && y >= 0)
        plot(c, (long)x, (long)y, cls);
}

/* Clip p + t d, t in [0, 1], to [0, xmax) x [0, ymax); 0 when nothing is left. */
static int clip(double *x0, double *y0, double *x1, double *y1, double xmax, double ymax)
{
    double t0 = 0, t1 = 1, dx = *x1 - *x0, dy = *y1 - *y0;
    double p[4] = {-dx, dx, -dy, dy}, q[4] = {*x0, xmax - *x0, *y0, ymax - *y0};
    for (int i = 0; i < 4; i++) {
        if (p[i] == 0) {
            if (q[i] < 0)
                return 0;
            continue;
        }
        double r = q[i] / p[i];
        if (p[i] < 0) {
            if (r > t1)
                return 0;
            if (r > t0)
                t0 = r;
        } else {
            if (r < t0)
                return 0;
            if (r < t1)
                t1 = r;
        }
    }
    double ax = *x0 + t0 * dx, ay = *y0 + t0 * dy;
    *x1 = *x0 + t1 * dx, *y1 = *y0 + t1 * dy;
    *x0 = ax, *y0 = ay;
    return 1;
}

void tui_canvas_line(tui_canvas *c, double x0, double y0, double x1, double y1, uint8_t cls)
{
    if (!c->w || !isfinite(x0) || !isfinite(y0) || !isfinite(x1) || !isfinite(y1))
        return;
    double xmax = 2.0 * c->w - 1e-9, ymax = 4.0 * c->h - 1e-9;
    if (!clip(&x0, &y0, &x1, &y1, xmax, ymax))
        return;
    long ax = (long)x0, ay = (long)y0, bx = (long)x1, by = (long)y1;
    long dx = labs(bx - ax), dy = -labs(by - ay);
    long sx = ax < bx ? 1 : -1, sy = ay < by ? 1 : -1, e = dx + dy;
    for (;;) {
        plot(c, ax, ay, cls);
        if (ax == bx && ay == by)
            break;
        long e2 = 2 * e;
        if (e2 >= dy)
            e += dy, ax += sx;
        if (e2 <= dx)
            e += dx, ay += sy;
    }
}

int tui_braille_utf8(uint8_t bits, char out[4])
{
    unsigned cp = 0x2800u + bits; /* three bytes: 1110xxxx 10xxxxxx 10xxxxxx */
    out[0] = (char)(0xe0 | (cp >> 12));
    out[1] = (char)(0x80 | ((cp >> 6) & 0x3f));
    out[2] = (char)(0x80 | (cp & 0x3f));
    out[3] = 0;
    return 3;
}
