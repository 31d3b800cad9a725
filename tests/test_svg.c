/* test_svg.c - the SVG pattern reader: path commands, elements, transforms,
 * units, colours, modes, flattening error, bad input, patterns, regressions. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/alloc.h"
#include "svg/svg.h"

#include "fixtures.h"


#define PI 3.14159265358979323846
#define HEAD "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 100 100\">"
#define SVG(body) HEAD body "</svg>"

/* ---- helpers ---------------------------------------------------------- */

static svg_doc *parse_ok(const char *xml, const svg_options *opt)
{
    svg_doc *d = NULL;
    kiri_error e;
    int st = svg_parse_memory(xml, strlen(xml), "t.svg", opt, &d, &e);
    if (st)
        fail_msg("unexpected error %d: %s (line %ld col %ld)", st, e.message, e.line, e.column);
    assert_non_null(d);
    return d;
}

static svg_doc *path_ok(const char *dstr, double tol)
{
    svg_doc *d = NULL;
    kiri_error e;
    int st = svg_parse_path_data(dstr, tol, 0, &d, &e);
    if (st)
        fail_msg("unexpected error %d: %s", st, e.message);
    assert_non_null(d);
    return d;
}

/* Parse expecting failure; returns the formatted error. */
static void parse_err(const char *xml, int status, kiri_error *e)
{
    svg_doc *d = (svg_doc *)(uintptr_t)1;
    int st = svg_parse_memory(xml, strlen(xml), "t.svg", NULL, &d, e);
    assert_int_equal(st, status);
    assert_int_equal(e->status, status);
    assert_null(d);
}

static void path_err(const char *dstr, long column, const char *message)
{
    svg_doc *d = (svg_doc *)(uintptr_t)1;
    kiri_error e;
    int st = svg_parse_path_data(dstr, 0.1, 0, &d, &e);
    assert_int_equal(st, KIRI_ERR_PARSE);
    assert_null(d);
    assert_int_equal(e.column, column);
    assert_string_equal(e.message, message);
}

static void assert_pt(const svg_shape *s, size_t k, double x, double y)
{
    assert_true(k < s->npts);
    if (fabs(s->pts[2 * k] - x) > 1e-9 || fabs(s->pts[2 * k + 1] - y) > 1e-9)
        fail_msg("point %zu is (%.12g, %.12g), expected (%.12g, %.12g)", k, s->pts[2 * k],
                 s->pts[2 * k + 1], x, y);
}

/* Distance from (px, py) to a parametric curve on [t0, t1]: dense sampling,
 * then a ternary search around the best sample. */
typedef void (*curve_fn)(double t, const double *u, double *x, double *y);

static double curve_dist(curve_fn f, const double *u, double t0, double t1, double px, double py)
{
    const int n = 2000;
    double best = INFINITY, bt = t0, h = (t1 - t0) / n;
    for (int i = 0; i <= n; i++) {
        double t = t0 + h * i, x, y;
        f(t, u, &x, &y);
        double d = hypot(x - px, y - py);
        if (d < best)
            best = d, bt = t;
    }
    double a = fmax(t0, bt - h), b = fmin(t1, bt + h);
    for (int it = 0; it < 80; it++) {
        double m1 = a + (b - a) / 3, m2 = b - (b - a) / 3, x1, y1, x2, y2;
        f(m1, u, &x1, &y1);
        f(m2, u, &x2, &y2);
        if (hypot(x1 - px, y1 - py) < hypot(x2 - px, y2 - py))
            b = m2;
        else
            a = m1;
    }
    double x, y;
    f(0.5 * (a + b), u, &x, &y);
    return fmin(best, hypot(x - px, y - py));
}

/* Largest distance of the points and of the segment midpoints from the curve. */
static void curve_error(const svg_shape *s, curve_fn f, const double *u, double t0, double t1,
                        double *pt_err, double *mid_err)
{
    *pt_err = *mid_err = 0;
    size_t nseg = s->closed ? s->npts : s->npts - 1;
    for (size_t k = 0; k < s->npts; k++)
        *pt_err = fmax(*pt_err, curve_dist(f, u, t0, t1, s->pts[2 * k], s->pts[2 * k + 1]));
    for (size_t k = 0; k < nseg; k++) {
        size_t j = (k + 1) % s->npts;
        double mx = 0.5 * (s->pts[2 * k] + s->pts[2 * j]), my = 0.5 * (s->pts[2 * k + 1] + s->pts[2 * j + 1]);
        *mid_err = fmax(*mid_err, curve_dist(f, u, t0, t1, mx, my));
    }
}

/* u = {cx, cy, rx, ry, phi}: x = cx + rx cos t cos phi - ry sin t sin phi ... */
static void ellipse_fn(double t, const double *u, double *x, double *y)
{
    double c = cos(u[4]), s = sin(u[4]);
    *x = u[0] + u[2] * cos(t) * c - u[3] * sin(t) * s;
    *y = u[1] + u[2] * cos(t) * s + u[3] * sin(t) * c;
}

/* u = 8 control coordinates */
static void cubic_fn(double t, const double *u, double *x, double *y)
{
    double s = 1 - t;
    *x = s * s * s * u[0] + 3 * s * s * t * u[2] + 3 * s * t * t * u[4] + t * t * t * u[6];
    *y = s * s * s * u[1] + 3 * s * s * t * u[3] + 3 * s * t * t * u[5] + t * t * t * u[7];
}

/* ---- path commands ---------------------------------------------------- */

static void test_path_lines(void **state)
{
    (void)state;
    svg_doc *d = path_ok("M1 2 L3 4 5 6", 0.1);
    assert_int_equal(d->nshapes, 1);
    assert_int_equal(d->shapes[0].npts, 3);
    assert_false(d->shapes[0].closed);
    assert_pt(&d->shapes[0], 0, 1, 2);
    assert_pt(&d->shapes[0], 1, 3, 4);
    assert_pt(&d->shapes[0], 2, 5, 6);
    svg_doc_free(&d);
    assert_null(d);

    /* relative moveto: later pairs are relative linetos */
    d = path_ok("m1 2 3 4 l1 1", 0.1);
    assert_int_equal(d->shapes[0].npts, 3);
    assert_pt(&d->shapes[0], 1, 4, 6);
    assert_pt(&d->shapes[0], 2, 5, 7);
    svg_doc_free(&d);

    /* H V h v z: a closed square, first point not repeated */
    d = path_ok("M0 0 H5 V5 h-5 v-5 z", 0.1);
    assert_int_equal(d->nshapes, 1);
    assert_true(d->shapes[0].closed);
    assert_int_equal(d->shapes[0].npts, 4);
    assert_pt(&d->shapes[0], 2, 5, 5);
    assert_pt(&d->shapes[0], 3, 0, 5);
    svg_doc_free(&d);

    /* numbers: .5.5 is two numbers, -1-2 too, exponents */
    d = path_ok("M.5.5-1-2L1e-3,2E+1 3e1-4.5e-1", 0.1);
    assert_int_equal(d->shapes[0].npts, 4);
    assert_pt(&d->shapes[0], 0, 0.5, 0.5);
    assert_pt(&d->shapes[0], 1, -1, -2);
    assert_pt(&d->shapes[0], 2, 0.001, 20);
    assert_pt(&d->shapes[0], 3, 30, -0.45);
    svg_doc_free(&d);

    /* subpaths; after z a drawing command starts again at the subpath start */
    d = path_ok("M0 0 L4 0 L4 4 Z L0 -3 M10 10 l1 0", 0.1);
    assert_int_equal(d->nshapes, 3);
    assert_true(d->shapes[0].closed);
    assert_int_equal(d->shapes[0].npts, 3);
    assert_false(d->shapes[1].closed);
    assert_pt(&d->shapes[1], 0, 0, 0);
    assert_pt(&d->shapes[1], 1, 0, -3);
    assert_pt(&d->shapes[2], 0, 10, 10);
    assert_pt(&d->shapes[2], 1, 11, 10);
    svg_doc_free(&d);

    /* degenerate pieces are dropped: lone moveto, zero-length segment;
     * an explicit return to the start before z is not doubled */
    d = path_ok("M5 5 M1 1 L1 1 M0 0 L2 0 L2 2 L0 0 Z", 0.1);
    assert_int_equal(d->nshapes, 1);
    assert_int_equal(d->shapes[0].npts, 3);
    assert_true(d->shapes[0].closed);
    svg_doc_free(&d);

    /* empty and blank data: no shapes, no error */
    d = path_ok("  \n ", 0.1);
    assert_int_equal(d->nshapes, 0);
    svg_doc_free(&d);
}

static void test_path_cubic(void **state)
{
    (void)state;
    /* inner control points 4 from the chord: one piece at tol 10 */
    svg_doc *d = path_ok("M0 0 C0 4 4 4 4 0", 10);
    assert_int_equal(d->shapes[0].npts, 2);
    svg_doc_free(&d);
    /* tol 2.5: one bisection, the curve's midpoint (2, 3) */
    d = path_ok("M0 0 C0 4 4 4 4 0", 2.5);
    assert_int_equal(d->shapes[0].npts, 3);
    assert_pt(&d->shapes[0], 1, 2, 3);
    assert_pt(&d->shapes[0], 2, 4, 0);
    svg_doc_free(&d);
    /* relative c gives the same */
    d = path_ok("M0 0 c0 4 4 4 4 0", 2.5);
    assert_pt(&d->shapes[0], 1, 2, 3);
    svg_doc_free(&d);
    /* S reflects the previous second control point (4,4) about (4,0) */
    d = path_ok("M0 0 C0 4 4 4 4 0 S8 -4 8 0", 2.5);
    assert_int_equal(d->shapes[0].npts, 5);
    assert_pt(&d->shapes[0], 3, 6, -3);
    assert_pt(&d->shapes[0], 4, 8, 0);
    svg_doc_free(&d);
    d = path_ok("M0 0 C0 4 4 4 4 0 s4 -4 4 0", 2.5);
    assert_pt(&d->shapes[0], 3, 6, -3);
    svg_doc_free(&d);
    /* S without a previous cubic: first control point is the current point */
    d = path_ok("M0 0 S4 4 4 0", 0.01);
    double u[8] = {0, 0, 0, 0, 4, 4, 4, 0}, pe, me;
    curve_error(&d->shapes[0], cubic_fn, u, 0, 1, &pe, &me);
    assert_true(pe < 1e-9);
    assert_true(me <= 0.01);
    svg_doc_free(&d);
    /* implicit repeat of C */
    d = path_ok("M0 0 C0 4 4 4 4 0 4 -4 8 -4 8 0", 2.5);
    assert_int_equal(d->shapes[0].npts, 5);
    assert_pt(&d->shapes[0], 3, 6, -3);
    svg_doc_free(&d);
}

static void parabola_fn(double t, const double *u, double *x, double *y)
{
    /* quadratic Bezier u[0..5] */
    double s = 1 - t;
    *x = s * s * u[0] + 2 * s * t * u[2] + t * t * u[4];
    *y = s * s * u[1] + 2 * s * t * u[3] + t * t * u[5];
}

static void test_path_quadratic(void **state)
{
    (void)state;
    svg_doc *d = path_ok("M0 0 Q2 4 4 0", 10);
    assert_int_equal(d->shapes[0].npts, 2);
    svg_doc_free(&d);
    /* one bisection: the curve's midpoint (2, 2) */
    d = path_ok("M0 0 Q2 4 4 0", 1.5);
    assert_int_equal(d->shapes[0].npts, 3);
    assert_pt(&d->shapes[0], 1, 2, 2);
    svg_doc_free(&d);
    /* T reflects the control point (2,4) about (4,0) -> (6,-4) */
    d = path_ok("M0 0 Q2 4 4 0 T8 0", 1.5);
    assert_int_equal(d->shapes[0].npts, 5);
    assert_pt(&d->shapes[0], 3, 6, -2);
    svg_doc_free(&d);
    d = path_ok("m0 0 q2 4 4 0 t4 0", 1.5);
    assert_pt(&d->shapes[0], 3, 6, -2);
    assert_pt(&d->shapes[0], 4, 8, 0);
    svg_doc_free(&d);
    /* fine tolerance: every point on the parabola, midpoints within tol */
    d = path_ok("M0 0 Q2 4 4 0", 0.001);
    double u[6] = {0, 0, 2, 4, 4, 0}, pe, me;
    curve_error(&d->shapes[0], parabola_fn, u, 0, 1, &pe, &me);
    assert_true(pe < 1e-9);
    assert_true(me <= 0.001);
    svg_doc_free(&d);
}

static void test_path_arc(void **state)
{
    (void)state;
    double pe, me;
    /* sweep 1 from (0,0) to (10,0) radius 5: the half above (y < 0, y down) */
    svg_doc *d = path_ok("M0 0 A5 5 0 0 1 10 0", 0.01);
    double u[5] = {5, 0, 5, 5, 0};
    const svg_shape *s = &d->shapes[0];
    assert_pt(s, 0, 0, 0);
    assert_pt(s, s->npts - 1, 10, 0);
    for (size_t k = 1; k + 1 < s->npts; k++)
        assert_true(s->pts[2 * k + 1] < 0);
    curve_error(s, ellipse_fn, u, -PI, PI, &pe, &me);
    assert_true(pe < 1e-9);
    assert_true(me <= 0.01);
    svg_doc_free(&d);

    /* relative, sweep 0: the lower half; flags packed with the next number */
    d = path_ok("M0 0 a5 5 0 0010 0", 0.01);
    s = &d->shapes[0];
    assert_pt(s, s->npts - 1, 10, 0);
    for (size_t k = 1; k + 1 < s->npts; k++)
        assert_true(s->pts[2 * k + 1] > 0);
    svg_doc_free(&d);

    /* radii too small are scaled up (F.6.6): same as radius 5 */
    d = path_ok("M0 0 A1 1 0 0 1 10 0", 0.01);
    curve_error(&d->shapes[0], ellipse_fn, u, -PI, PI, &pe, &me);
    assert_true(pe < 1e-9);
    assert_true(me <= 0.01);
    svg_doc_free(&d);

    /* large arc: centre (5, 5) radius 5*sqrt2 from (0,0) to (10,0) the long way */
    d = path_ok("M0 0 A7.0710678118654755 7.0710678118654755 0 1 0 10 0", 0.01);
    s = &d->shapes[0];
    double ymax = -INFINITY;
    for (size_t k = 0; k < s->npts; k++)
        ymax = fmax(ymax, s->pts[2 * k + 1]);
    assert_true(fabs(ymax - (5 + 7.0710678118654755)) < 0.01);
    svg_doc_free(&d);

    /* rotated ellipse: rx 10 along y (phi 90), endpoints on its major axis */
    d = path_ok("M0 0 A10 5 90 0 1 0 20", 0.001);
    double ue[5] = {0, 10, 10, 5, PI / 2};
    curve_error(&d->shapes[0], ellipse_fn, ue, -PI, PI, &pe, &me);
    assert_true(pe < 1e-9);
    assert_true(me <= 0.001);
    svg_doc_free(&d);

    /* zero radius: a straight line; same endpoints: omitted */
    d = path_ok("M0 0 A0 5 0 0 1 10 0 A3 3 0 0 1 10 0", 0.01);
    assert_int_equal(d->shapes[0].npts, 2);
    svg_doc_free(&d);
}

/* ---- bad path data ---------------------------------------------------- */

static void test_path_errors(void **state)
{
    (void)state;
    path_err("M0 0 X", 6, "bad path data at offset 5 in d: unknown command 'X'");
    path_err("M 1", 4, "bad path data at offset 3 in d: expected a number after 'M', found end of data");
    path_err("M1 2 L3", 8, "bad path data at offset 7 in d: expected a number after 'L', found end of data");
    path_err("M1 2 L3 #", 9, "bad path data at offset 8 in d: expected a number after 'L', found '#'");
    path_err("M0 0 A1 1 0 2 0 1 1", 13, "bad path data at offset 12 in d: arc flag must be 0 or 1, found '2'");
    path_err("M0 0 a1 1 0 0-1 1 1", 14, "bad path data at offset 13 in d: arc flag must be 0 or 1, found '-'");
    path_err("M0 0 L1e999 0", 7, "bad path data at offset 6 in d: number out of range");
    path_err("M0 0 L-1e400 0", 7, "bad path data at offset 6 in d: number out of range");
    path_err("M0 0 Lnan 0", 7, "bad path data at offset 6 in d: expected a number after 'L', found 'n'");
    path_err("M0 0 Linf 0", 7, "bad path data at offset 6 in d: expected a number after 'L', found 'i'");
    path_err("L1 2", 1, "bad path data at offset 0 in d: path data must start with a moveto (M or m), found 'L'");
    path_err("10 10", 1, "bad path data at offset 0 in d: path data must start with a moveto (M or m), found '1'");
    path_err("M0 0 L1 1 Z 3 4", 13, "bad path data at offset 12 in d: unexpected number after 'Z'");
    path_err("M0 0 L1 1 ; L2 2", 11, "bad path data at offset 10 in d: unexpected ';'");
    /* accumulated relative moves that overflow */
    path_err("m1e308 0 l1e308 0", 10, "bad path data at offset 9 in d: coordinate out of range");

    /* in a file: the element's line and column (issue 16: the column is the
     * element's, no longer the offset in d, which the message keeps), the
     * element by its index and first coordinates, the file name */
    kiri_error e;
    parse_err(HEAD "\n<g>\n  <path d=\"M0 0 L5 5 X 7\"/>\n</g></svg>", KIRI_ERR_PARSE, &e);
    assert_string_equal(e.file, "t.svg");
    assert_int_equal(e.line, 3);
    assert_int_equal(e.column, 3);
    assert_string_equal(e.message, "<path> #1 (d=M0 0 L5 5 X 7): bad path data at offset 10 in d: unknown command 'X'");
    char buf[600];
    kiri_error_format(&e, buf, sizeof buf);
    assert_string_equal(buf, "t.svg:3:3: <path> #1 (d=M0 0 L5 5 X 7): bad path data at offset 10 in d: unknown command 'X'");

    /* the line is where the element starts, not where its start tag ends;
     * an element with an id is named by it */
    parse_err(HEAD "\n<path id=\"a\"\n      d=\"M0 0\n         L1 1 Q\"\n/></svg>", KIRI_ERR_PARSE, &e);
    assert_int_equal(e.line, 2);
    assert_int_equal(e.column, 1);
    assert_string_equal(e.message, "<path id=\"a\">: bad path data at offset 20 in d: expected a number after 'Q', found end of data");

    /* an error anywhere means no document, even after good shapes */
    parse_err(SVG("<path d=\"M0 0 L1 1\"/>\n<path d=\"M0 0 A1 1 0 0 7 1 1\"/>"), KIRI_ERR_PARSE, &e);
    assert_int_equal(e.line, 2);
    assert_int_equal(e.column, 1);
    assert_string_equal(e.message, "<path> #2 (d=M0 0 A1 1 0 0 7 1 1): bad path data at offset 14 in d: arc flag must be 0 or 1, found '7'");
}

static void test_bad_documents(void **state)
{
    (void)state;
    kiri_error e;
    char buf[700];
    /* not well-formed: file:line: message from libxml2 */
    parse_err("<svg>\n<g>\n</svg>\n", KIRI_ERR_PARSE, &e);
    assert_int_equal(e.line, 3);
    kiri_error_format(&e, buf, sizeof buf);
    assert_string_equal(buf, "t.svg:3: Opening and ending tag mismatch: g line 2 and svg");
    parse_err("", KIRI_ERR_PARSE, &e);
    assert_string_equal(e.file, "t.svg");
    parse_err("<svg><path d='M0 0'/>\n<path d=\"x'/></svg>", KIRI_ERR_PARSE, &e);
    assert_int_equal(e.line, 2);
    /* root must be svg */
    parse_err("<html/>", KIRI_ERR_PARSE, &e);
    assert_string_equal(e.message, "the root element is <html>, not <svg>");
    /* attributes of known elements that cannot be read: the element's line
     * and column (HEAD is 62 characters, so an element right after it is
     * at column 63), the element named first (issue 16) */
    parse_err(SVG("\n<path transform=\"rotate(1 2)\" d=\"M0 0 L1 1\"/>"), KIRI_ERR_PARSE, &e);
    assert_int_equal(e.line, 2);
    assert_int_equal(e.column, 1);
    assert_string_equal(e.message, "<path> #1 (d=M0 0 L1 1): bad transform at offset 0: rotate() does not take 2 numbers");
    parse_err(SVG("<path transform=\"translate(1 2) spin(3)\" d=\"M0 0 L1 1\"/>"), KIRI_ERR_PARSE, &e);
    assert_int_equal(e.line, 1);
    assert_int_equal(e.column, 63);
    assert_string_equal(e.message, "<path> #1 (d=M0 0 L1 1): bad transform at offset 15: expected matrix, translate, scale, "
                                   "rotate, skewX or skewY, found 's'");
    parse_err(SVG("<polyline points=\"0 0 1 1 2\"/>"), KIRI_ERR_PARSE, &e);
    assert_string_equal(e.message, "<polyline> #1 (points=0 0 1 1 2): odd number of coordinates (5) in points");
    parse_err(SVG("<path d=\"\"/><polygon points=\"0 0 1 x\"/>"), KIRI_ERR_PARSE, &e);
    assert_string_equal(e.message, "<polygon> #2 (points=0 0 1 x): bad points at offset 6: expected a number");
    assert_int_equal(e.column, 75);
    parse_err(SVG("<g data-kiri=\"cutt\"><path d=\"M0 0 L1 1\"/></g>"), KIRI_ERR_PARSE, &e);
    assert_string_equal(e.message, "<g>: unknown data-kiri value 'cutt' (expected cut, clamp, fold, fix, handle, outline or ignore)");
    assert_int_equal(e.column, 63);
    parse_err("<svg viewBox=\"0 0 -1 5\"/>", KIRI_ERR_PARSE, &e);
    assert_string_equal(e.message, "<svg>: bad viewBox \"0 0 -1 5\": expected x y width height, width and height > 0");
    parse_err(SVG("<circle id=\"c\" r=\"5furlong\"/>"), KIRI_ERR_PARSE, &e);
    assert_string_equal(e.message, "<circle id=\"c\">: bad length in r=\"5furlong\"");
    parse_err(SVG("<circle cx=\"1\" cy=\"2\" r=\"5furlong\"/>"), KIRI_ERR_PARSE, &e);
    assert_string_equal(e.message, "<circle> #1 (cx=1, cy=2): bad length in r=\"5furlong\"");
    /* a transform that overflows the coordinates */
    parse_err(SVG("<path transform=\"scale(1e300)\" d=\"M0 0 L1e10 0\"/>"), KIRI_ERR_NUMERIC, &e);
    assert_string_equal(e.message, "<path> #1 (d=M0 0 L1e10 0): bad path data at offset 5 in d: coordinate out of range after transform");
    parse_err(SVG("<line transform=\"scale(1e300)\" x2=\"1e10\"/>"), KIRI_ERR_NUMERIC, &e);
    assert_string_equal(e.message, "<line> #1: coordinate out of range after transform");
    /* tolerance far too fine for the drawing */
    svg_options o = svg_options_default();
    o.tolerance = 1e-12;
    o.max_points = 1000;
    svg_doc *d = NULL;
    const char *big = SVG("<circle r=\"50\"/>");
    assert_int_equal(svg_parse_memory(big, strlen(big), "t.svg", &o, &d, &e), KIRI_ERR_RANGE);
    assert_null(d);
    o.tolerance = 0;
    assert_int_equal(svg_parse_memory(big, strlen(big), "t.svg", &o, &d, &e), KIRI_ERR_RANGE);
    assert_int_equal(svg_parse_path_data("M0 0 L1 1", -1, 0, &d, &e), KIRI_ERR_RANGE);
    assert_int_equal(svg_parse_path_data("M0 0 L1 1 A50 50 0 0 1 100 0", 1e-9, 100, &d, &e), KIRI_ERR_RANGE);
    assert_null(d);
    assert_int_equal(e.column, 11);
    assert_string_equal(e.message, "bad path data at offset 10 in d: more than 100 points: the "
                                   "flattening tolerance is too fine");
    /* missing file */
    assert_int_equal(svg_parse_file("/nonexistent/x.svg", NULL, &d, &e), KIRI_ERR_IO);
    assert_string_equal(e.file, "/nonexistent/x.svg");
    assert_null(d);
}

/* An external entity is neither fetched nor substituted; internal ones are. */
static void test_entities(void **state)
{
    (void)state;
    const char *xml = "<?xml version=\"1.0\"?>\n"
                      "<!DOCTYPE svg [<!ENTITY ext SYSTEM \"file:///etc/passwd\">"
                      "<!ENTITY d \"M0 0 L10 0\">]>\n"
                      "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 10 10\">"
                      "<path d=\"&d;\"/><desc>&ext;</desc></svg>";
    svg_doc *d = parse_ok(xml, NULL);
    assert_int_equal(d->nshapes, 1);
    assert_pt(&d->shapes[0], 1, 10, 0);
    svg_doc_free(&d);
    /* an exponential entity blow-up is refused, not expanded */
    const char *lol = "<?xml version=\"1.0\"?><!DOCTYPE svg ["
                      "<!ENTITY a \"aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\">"
                      "<!ENTITY b \"&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;\">"
                      "<!ENTITY c \"&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;\">"
                      "<!ENTITY e \"&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;\">"
                      "<!ENTITY f \"&e;&e;&e;&e;&e;&e;&e;&e;&e;&e;&e;&e;&e;&e;&e;&e;\">"
                      "<!ENTITY g \"&f;&f;&f;&f;&f;&f;&f;&f;&f;&f;&f;&f;&f;&f;&f;&f;\">"
                      "<!ENTITY h \"&g;&g;&g;&g;&g;&g;&g;&g;&g;&g;&g;&g;&g;&g;&g;&g;\">"
                      "]><svg><path id=\"&h;\" d=\"M0 0 L1 1\"/></svg>";
    kiri_error e;
    parse_err(lol, KIRI_ERR_PARSE, &e);
}

/* ---- elements --------------------------------------------------------- */

static void test_elements(void **state)
{
    (void)state;
    svg_doc *d = parse_ok(SVG("<rect x=\"1\" y=\"2\" width=\"10\" height=\"5\"/>"
                              "<line x1=\"0\" y1=\"0\" x2=\"3\" y2=\"4\"/>"
                              "<polyline points=\"0,0 1,1 2,0\"/>"
                              "<polygon points=\"0 0,4 0 4 3\"/>"
                              "<g><g><circle cx=\"50\" cy=\"50\" r=\"10\"/></g></g>"
                              "<ellipse cx=\"20\" cy=\"30\" rx=\"8\" ry=\"4\"/>"
                              "<rect width=\"0\" height=\"5\"/><circle r=\"0\"/>"),
                          NULL);
    assert_int_equal(d->nshapes, 6);
    const svg_shape *s = &d->shapes[0];
    assert_string_equal(s->tag, "rect");
    assert_true(s->closed);
    assert_int_equal(s->npts, 4);
    assert_pt(s, 0, 1, 2);
    assert_pt(s, 1, 11, 2);
    assert_pt(s, 2, 11, 7);
    assert_pt(s, 3, 1, 7);
    s = &d->shapes[1];
    assert_string_equal(s->tag, "line");
    assert_false(s->closed);
    assert_int_equal(s->npts, 2);
    assert_pt(s, 1, 3, 4);
    s = &d->shapes[2];
    assert_false(s->closed);
    assert_int_equal(s->npts, 3);
    s = &d->shapes[3];
    assert_string_equal(s->tag, "polygon");
    assert_true(s->closed);
    assert_int_equal(s->npts, 3);
    assert_pt(s, 2, 4, 3);
    s = &d->shapes[4];
    assert_string_equal(s->tag, "circle");
    assert_true(s->closed);
    assert_pt(s, 0, 60, 50);
    double u[5] = {50, 50, 10, 10, 0}, pe, me;
    curve_error(s, ellipse_fn, u, -PI, PI, &pe, &me);
    assert_true(pe < 1e-9);
    assert_true(me <= 0.1);
    s = &d->shapes[5];
    double ue[5] = {20, 30, 8, 4, 0};
    curve_error(s, ellipse_fn, ue, -PI, PI, &pe, &me);
    assert_true(pe < 1e-9);
    assert_true(me <= 0.1);
    for (size_t i = 0; i < d->nshapes; i++)
        assert_int_equal(d->shapes[i].elem, i);
    svg_doc_free(&d);
}

static void test_rounded_rect(void **state)
{
    (void)state;
    svg_doc *d = parse_ok(SVG("<rect x=\"0\" y=\"0\" width=\"20\" height=\"10\" rx=\"4\"/>"
                              "<rect width=\"20\" height=\"10\" rx=\"30\" ry=\"2\"/>"
                              "<rect width=\"20\" height=\"10\" rx=\"auto\" ry=\"4\"/>"),
                          NULL);
    assert_int_equal(d->nshapes, 3);
    /* rx auto takes ry: the same outline as the first */
    assert_int_equal(d->shapes[2].npts, d->shapes[0].npts);
    for (size_t k = 0; k < 2 * d->shapes[0].npts; k++)
        assert_close_at(k, d->shapes[2].pts[k], d->shapes[0].pts[k], 1e-12);
    const svg_shape *s = &d->shapes[0];
    assert_true(s->closed);
    assert_pt(s, 0, 4, 0);
    /* every point lies on an edge or on its corner's quarter circle (ry = rx) */
    double cxs[4] = {16, 16, 4, 4}, cys[4] = {4, 6, 6, 4};
    int on_corner = 0;
    for (size_t k = 0; k < s->npts; k++) {
        double x = s->pts[2 * k], y = s->pts[2 * k + 1];
        int ok = (fabs(y) < 1e-9 && x >= 4 - 1e-9 && x <= 16 + 1e-9) ||
                 (fabs(y - 10) < 1e-9 && x >= 4 - 1e-9 && x <= 16 + 1e-9) ||
                 (fabs(x) < 1e-9 && y >= 4 - 1e-9 && y <= 6 + 1e-9) ||
                 (fabs(x - 20) < 1e-9 && y >= 4 - 1e-9 && y <= 6 + 1e-9);
        for (int c = 0; c < 4 && !ok; c++)
            if (fabs(hypot(x - cxs[c], y - cys[c]) - 4) < 1e-9) {
                ok = 1;
                on_corner++;
            }
        if (!ok)
            fail_msg("point (%g, %g) is off the rounded rectangle", x, y);
    }
    assert_true(on_corner >= 4);
    /* rx clamped to half the width, ry to what is given */
    s = &d->shapes[1];
    for (size_t k = 0; k < s->npts; k++) {
        double x = s->pts[2 * k], y = s->pts[2 * k + 1];
        assert_true(x >= -1e-9 && x <= 20 + 1e-9 && y >= -1e-9 && y <= 10 + 1e-9);
    }
    assert_pt(s, 0, 10, 0);
    svg_doc_free(&d);
}

static void test_skipped(void **state)
{
    (void)state;
    const char *xml =
        "<?xml version=\"1.0\"?>\n"
        "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:sodipodi=\"http://sodipodi.sourceforge.net/DTD/sodipodi-0.dtd\"\n"
        " xmlns:inkscape=\"http://www.inkscape.org/namespaces/inkscape\" viewBox=\"0 0 100 100\">\n"
        "<sodipodi:namedview inkscape:zoom=\"1\"><path d=\"M0 0 L1 1\"/></sodipodi:namedview>\n"
        "<metadata><path d=\"M0 0 L1 1\"/></metadata>\n"
        "<defs><path id=\"p\" d=\"M0 0 L1 1\"/></defs>\n"
        "<clipPath><rect width=\"5\" height=\"5\"/></clipPath><mask><circle r=\"3\"/></mask>\n"
        "<symbol><line x2=\"4\"/></symbol><text>hi</text><use href=\"#nowhere\"/><use href=\"other.svg#p\"/><frobnicate><path d=\"M0 0 L1 1\"/></frobnicate>\n"
        "<g style=\"display:none\"><path d=\"M0 0 L1 1\"/></g><path display=\"none\" d=\"M0 0 L1 1\"/>\n"
        "<g inkscape:groupmode=\"layer\" inkscape:label=\"cuts\" style=\"display:inline\">\n"
        "  <path id=\"keep\" sodipodi:nodetypes=\"cc\" wobble=\"3\" d=\"M0 0 L1 1\"/>\n"
        "</g></svg>";
    svg_doc *d = parse_ok(xml, NULL);
    assert_int_equal(d->nshapes, 1);
    assert_string_equal(d->shapes[0].id, "keep");
    assert_int_equal(d->shapes[0].line, 11);
    svg_doc_free(&d);
}

static void test_use(void **state)
{
    (void)state;
    const char *xml =
        "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\" viewBox=\"0 0 100 100\">\n"
        "<defs><path id=\"slit\" d=\"M0 0 H10\"/>\n"
        "<g id=\"pair\"><use href=\"#slit\"/><use href=\"#slit\" y=\"5\"/></g>\n"
        "<symbol id=\"sym\"><line x2=\"3\"/></symbol></defs>\n"
        "<use href=\"#slit\" x=\"20\" y=\"30\"/>\n"
        "<use xlink:href=\"#slit\" transform=\"rotate(90)\" x=\"1\" stroke=\"blue\"/>\n"
        "<use href=\"#pair\" transform=\"translate(50 50)\" class=\"kiri-clamp\"/>\n"
        "<use href=\"#sym\" x=\"5\"/>\n"
        "</svg>";
    svg_doc *d = parse_ok(xml, NULL);
    assert_int_equal(d->nshapes, 5);
    assert_pt(&d->shapes[0], 0, 20, 30);
    assert_pt(&d->shapes[0], 1, 30, 30);
    assert_int_equal(d->shapes[0].mode, SVG_MODE_CUT);
    assert_string_equal(d->shapes[0].id, "slit");
    assert_int_equal(d->shapes[0].line, 2);
    /* transform first, then the translation by x y; style from the use */
    assert_pt(&d->shapes[1], 0, 0, 1);
    assert_pt(&d->shapes[1], 1, 0, 11);
    assert_int_equal(d->shapes[1].mode, SVG_MODE_FOLD);
    assert_pt(&d->shapes[2], 0, 50, 50);
    assert_pt(&d->shapes[3], 0, 50, 55);
    assert_int_equal(d->shapes[3].mode, SVG_MODE_CLAMP);
    assert_string_equal(d->shapes[4].tag, "line");
    assert_pt(&d->shapes[4], 1, 8, 0);
    /* one element per drawn instance */
    for (size_t i = 0; i < d->nshapes; i++)
        assert_int_equal(d->shapes[i].elem, i);
    svg_doc_free(&d);

    kiri_error e;
    parse_err(SVG("\n<g id=\"loop\"><use href=\"#loop\"/></g>"), KIRI_ERR_PARSE, &e);
    assert_int_equal(e.line, 2);
    assert_int_equal(e.column, 14);
    assert_string_equal(e.message, "<use> (href=#loop): <use> nested more than 16 deep (does #loop refer to itself?)");
    /* a reference blow-up: 10^7 instances are refused, not drawn */
    parse_err(SVG("<defs><path id=\"a\" d=\"M0 0 L1 1\"/>"
                  "<g id=\"b\"><use href=\"#a\"/><use href=\"#a\"/><use href=\"#a\"/><use href=\"#a\"/><use href=\"#a\"/><use href=\"#a\"/><use href=\"#a\"/><use href=\"#a\"/><use href=\"#a\"/><use href=\"#a\"/></g>"
                  "<g id=\"c\"><use href=\"#b\"/><use href=\"#b\"/><use href=\"#b\"/><use href=\"#b\"/><use href=\"#b\"/><use href=\"#b\"/><use href=\"#b\"/><use href=\"#b\"/><use href=\"#b\"/><use href=\"#b\"/></g>"
                  "<g id=\"d\"><use href=\"#c\"/><use href=\"#c\"/><use href=\"#c\"/><use href=\"#c\"/><use href=\"#c\"/><use href=\"#c\"/><use href=\"#c\"/><use href=\"#c\"/><use href=\"#c\"/><use href=\"#c\"/></g>"
                  "<g id=\"f\"><use href=\"#d\"/><use href=\"#d\"/><use href=\"#d\"/><use href=\"#d\"/><use href=\"#d\"/><use href=\"#d\"/><use href=\"#d\"/><use href=\"#d\"/><use href=\"#d\"/><use href=\"#d\"/></g>"
                  "<g id=\"h\"><use href=\"#f\"/><use href=\"#f\"/><use href=\"#f\"/><use href=\"#f\"/><use href=\"#f\"/><use href=\"#f\"/><use href=\"#f\"/><use href=\"#f\"/><use href=\"#f\"/><use href=\"#f\"/></g>"
                  "</defs><use href=\"#h\"/><use href=\"#h\"/><use href=\"#h\"/><use href=\"#h\"/><use href=\"#h\"/><use href=\"#h\"/><use href=\"#h\"/><use href=\"#h\"/><use href=\"#h\"/><use href=\"#h\"/>"),
              KIRI_ERR_RANGE, &e);
}

static void test_subpaths_grouped(void **state)
{
    (void)state;
    svg_doc *d = parse_ok(SVG("<path d=\"M0 0 L1 0\"/>\n<path id=\"two\" class=\"fold\" "
                              "d=\"M0 0 L1 0 M5 5 L6 6 L5 7 z\"/>"),
                          NULL);
    assert_int_equal(d->nshapes, 3);
    assert_int_equal(d->shapes[1].elem, 1);
    assert_int_equal(d->shapes[2].elem, 1);
    assert_string_equal(d->shapes[1].id, "two");
    assert_string_equal(d->shapes[2].id, "two");
    assert_null(d->shapes[0].id);
    assert_int_equal(d->shapes[2].line, 2);
    assert_int_equal(d->shapes[2].mode, SVG_MODE_FOLD);
    assert_false(d->shapes[1].closed);
    assert_true(d->shapes[2].closed);
    svg_doc_free(&d);
}

/* ---- transforms ------------------------------------------------------- */

static void assert_mat(const double m[6], double a, double b, double c, double d, double e, double f)
{
    double want[6] = {a, b, c, d, e, f};
    for (int i = 0; i < 6; i++)
        if (fabs(m[i] - want[i]) > 1e-12)
            fail_msg("matrix entry %d is %.15g, expected %.15g", i, m[i], want[i]);
}

static void test_transform_parse(void **state)
{
    (void)state;
    double m[6];
    kiri_error e;
    assert_int_equal(svg_parse_transform("", m, &e), KIRI_OK);
    assert_mat(m, 1, 0, 0, 1, 0, 0);
    assert_int_equal(svg_parse_transform("translate(3)", m, &e), KIRI_OK);
    assert_mat(m, 1, 0, 0, 1, 3, 0);
    assert_int_equal(svg_parse_transform(" translate( 3 , -4 ) ", m, &e), KIRI_OK);
    assert_mat(m, 1, 0, 0, 1, 3, -4);
    assert_int_equal(svg_parse_transform("scale(2)", m, &e), KIRI_OK);
    assert_mat(m, 2, 0, 0, 2, 0, 0);
    assert_int_equal(svg_parse_transform("scale(2,-1)", m, &e), KIRI_OK);
    assert_mat(m, 2, 0, 0, -1, 0, 0);
    assert_int_equal(svg_parse_transform("rotate(90)", m, &e), KIRI_OK);
    assert_mat(m, 0, 1, -1, 0, 0, 0);
    /* rotate about (5,5): (10,5) goes to (5,10) */
    assert_int_equal(svg_parse_transform("rotate(90 5 5)", m, &e), KIRI_OK);
    assert_true(fabs(m[0] * 10 + m[2] * 5 + m[4] - 5) < 1e-12);
    assert_true(fabs(m[1] * 10 + m[3] * 5 + m[5] - 10) < 1e-12);
    assert_int_equal(svg_parse_transform("skewX(45)", m, &e), KIRI_OK);
    assert_mat(m, 1, 0, 1, 1, 0, 0);
    assert_int_equal(svg_parse_transform("skewY(45)", m, &e), KIRI_OK);
    assert_mat(m, 1, 1, 0, 1, 0, 0);
    assert_int_equal(svg_parse_transform("matrix(1 2 3 4 5 6)", m, &e), KIRI_OK);
    assert_mat(m, 1, 2, 3, 4, 5, 6);
    /* a list applies right to left to a point: first scale, then translate */
    assert_int_equal(svg_parse_transform("translate(10,0),scale(2)", m, &e), KIRI_OK);
    assert_mat(m, 2, 0, 0, 2, 10, 0);
    assert_int_equal(svg_parse_transform("scale(2) translate(10,0)", m, &e), KIRI_OK);
    assert_mat(m, 2, 0, 0, 2, 20, 0);
    assert_int_equal(svg_parse_transform("translate(1 2)scale(3)", m, &e), KIRI_OK);
    assert_mat(m, 3, 0, 0, 3, 1, 2);
    /* errors with offsets */
    assert_int_equal(svg_parse_transform("scale()", m, &e), KIRI_ERR_PARSE);
    assert_string_equal(e.message, "bad transform at offset 0: scale() does not take 0 numbers");
    assert_int_equal(svg_parse_transform("translate(1 2", m, &e), KIRI_ERR_PARSE);
    assert_int_equal(e.column, 14);
    assert_int_equal(svg_parse_transform("matrix(1 2 3 4 5 6 7)", m, &e), KIRI_ERR_PARSE);
    assert_string_equal(e.message, "bad transform at offset 19: too many numbers in matrix()");
}

static void test_transform_compose(void **state)
{
    (void)state;
    /* parent translate after child scale: (1,1) -> (2,2) -> (12,2) */
    svg_doc *d = parse_ok(SVG("<g transform=\"translate(10,0)\"><path transform=\"scale(2)\" d=\"M1 1 L2 1\"/></g>"
                              "<g transform=\"scale(2)\"><g transform=\"translate(10,0)\"><line x1=\"1\" y1=\"1\" x2=\"2\" y2=\"1\"/></g></g>"
                              "<g transform=\"rotate(90 5 5)\"><polyline points=\"10 5 5 5\"/></g>"
                              "<circle transform=\"translate(50 50) scale(3 1)\" r=\"10\"/>"),
                          NULL);
    assert_int_equal(d->nshapes, 4);
    assert_pt(&d->shapes[0], 0, 12, 2);
    assert_pt(&d->shapes[0], 1, 14, 2);
    assert_pt(&d->shapes[1], 0, 22, 2);
    assert_pt(&d->shapes[1], 1, 24, 2);
    assert_pt(&d->shapes[2], 0, 5, 10);
    assert_pt(&d->shapes[2], 1, 5, 5);
    /* the circle became an ellipse 30 x 10, flattened in output units */
    double u[5] = {50, 50, 30, 10, 0}, pe, me;
    curve_error(&d->shapes[3], ellipse_fn, u, -PI, PI, &pe, &me);
    assert_true(pe < 1e-9);
    assert_true(me <= 0.1);
    svg_doc_free(&d);

    /* an arc under a shear still meets the tolerance in output units */
    d = parse_ok(SVG("<path transform=\"matrix(2 0.5 1 1 3 4)\" d=\"M0 0 A5 5 0 0 1 10 0\"/>"), NULL);
    double pe2 = 0, me2 = 0;
    /* true curve: the transform of the upper half circle centre (5,0) r 5 */
    const svg_shape *s = &d->shapes[0];
    for (size_t k = 0; k + 1 < s->npts; k++) {
        for (int half = 0; half < 2; half++) {
            double px = s->pts[2 * k], py = s->pts[2 * k + 1];
            if (half)
                px = 0.5 * (px + s->pts[2 * k + 2]), py = 0.5 * (py + s->pts[2 * k + 3]);
            /* ellipse in output: centre M(5,0), axes M(5,0) and M(0,5) */
            double best = INFINITY;
            for (int i = 0; i <= 200000; i++) {
                double t = -PI + PI * i / 200000.0;
                double lx = 5 + 5 * cos(t), ly = 5 * sin(t);
                double ox = 2 * lx + 1 * ly + 3, oy = 0.5 * lx + 1 * ly + 4;
                best = fmin(best, hypot(ox - px, oy - py));
            }
            if (half)
                me2 = fmax(me2, best);
            else
                pe2 = fmax(pe2, best);
        }
    }
    assert_true(pe2 < 1e-3); /* limited by the sampling above */
    assert_true(me2 <= 0.1 + 1e-3);
    svg_doc_free(&d);
}

/* ---- viewBox and units ------------------------------------------------ */

static void test_viewport(void **state)
{
    (void)state;
    svg_doc *d = parse_ok("<svg width=\"100mm\" height=\"50mm\" viewBox=\"10 20 200 100\"/>", NULL);
    assert_true(d->has_viewbox);
    assert_true(d->vb_x == 10 && d->vb_y == 20 && d->vb_w == 200 && d->vb_h == 100);
    assert_true(d->has_size);
    assert_true(fabs(d->width_mm - 100) < 1e-9 && fabs(d->height_mm - 50) < 1e-9);
    svg_doc_free(&d);

    static const struct {
        const char *w, *h;
        double wmm, hmm;
    } u[] = {{"4in", "2in", 101.6, 50.8},  {"72pt", "36pt", 25.4, 12.7}, {"6pc", "3pc", 25.4, 12.7},
             {"10cm", "5cm", 100, 50},     {"96", "48px", 25.4, 12.7},   {" 20mm ", "1e1mm", 20, 10}};
    for (size_t i = 0; i < sizeof u / sizeof u[0]; i++) {
        char xml[200];
        snprintf(xml, sizeof xml, "<svg width=\"%s\" height=\"%s\" viewBox=\"0 0 2 1\"/>", u[i].w, u[i].h);
        d = parse_ok(xml, NULL);
        assert_true(d->has_size);
        if (fabs(d->width_mm - u[i].wmm) > 1e-9 || fabs(d->height_mm - u[i].hmm) > 1e-9)
            fail_msg("%s x %s gave %g x %g mm", u[i].w, u[i].h, d->width_mm, d->height_mm);
        svg_doc_free(&d);
    }
    /* percentages: size unknown */
    d = parse_ok("<svg width=\"100%\" height=\"100%\" viewBox=\"0,0,4,3\"/>", NULL);
    assert_false(d->has_size);
    assert_true(d->has_viewbox && d->vb_w == 4 && d->vb_h == 3);
    svg_doc_free(&d);
    /* one absolute side and the viewBox's aspect */
    d = parse_ok("<svg width=\"40mm\" viewBox=\"0 0 4 3\"/>", NULL);
    assert_true(d->has_size);
    assert_true(fabs(d->height_mm - 30) < 1e-9);
    svg_doc_free(&d);
    /* no viewBox: width and height in px define it */
    d = parse_ok("<svg width=\"10mm\" height=\"1in\"><path d=\"M0 0 L1 1\"/></svg>", NULL);
    assert_true(d->has_viewbox);
    assert_true(fabs(d->vb_w - 10 * 96 / 25.4) < 1e-9 && fabs(d->vb_h - 96) < 1e-9);
    svg_doc_free(&d);
    /* nothing at all: the bounding box of the shapes */
    d = parse_ok("<svg><path d=\"M-1 2 L3 5 L0 9\"/></svg>", NULL);
    assert_false(d->has_viewbox);
    assert_false(d->has_size);
    assert_true(d->vb_x == -1 && d->vb_y == 2 && d->vb_w == 4 && d->vb_h == 7);
    svg_doc_free(&d);
    /* shape lengths: units and percentages of the viewBox */
    d = parse_ok("<svg viewBox=\"0 0 200 100\"><rect width=\"50%\" height=\"50%\"/>"
                 "<line x2=\"1in\"/><circle r=\"1mm\"/></svg>",
                 NULL);
    assert_pt(&d->shapes[0], 2, 100, 50);
    assert_pt(&d->shapes[1], 1, 96, 0);
    assert_pt(&d->shapes[2], 0, 96 / 25.4, 0);
    svg_doc_free(&d);
}

/* ---- colours and modes ------------------------------------------------ */

static void test_colors(void **state)
{
    (void)state;
    static const struct {
        const char *s;
        svg_paint_kind kind;
        uint32_t rgb;
    } c[] = {
        {"#f00", SVG_PAINT_COLOR, 0xff0000},      {"#FF0000", SVG_PAINT_COLOR, 0xff0000},
        {"#1a2B3c", SVG_PAINT_COLOR, 0x1a2b3c},   {"#abc", SVG_PAINT_COLOR, 0xaabbcc},
        {"#ff000080", SVG_PAINT_COLOR, 0xff0000}, {"rgb(255,0,0)", SVG_PAINT_COLOR, 0xff0000},
        {"rgb( 0 , 128 , 255 )", SVG_PAINT_COLOR, 0x0080ff},
        {"rgb(100%,0%,50%)", SVG_PAINT_COLOR, 0xff0080},
        {"rgb(300,-5,0)", SVG_PAINT_COLOR, 0xff0000}, {"rgba(0,0,255,0.5)", SVG_PAINT_COLOR, 0x0000ff},
        {"rgb(0 0 255 / 50%)", SVG_PAINT_COLOR, 0x0000ff}, {"red", SVG_PAINT_COLOR, 0xff0000},
        {" Blue ", SVG_PAINT_COLOR, 0x0000ff},   {"black", SVG_PAINT_COLOR, 0x000000},
        {"cornflowerblue", SVG_PAINT_COLOR, 0x6495ed}, {"rebeccapurple", SVG_PAINT_COLOR, 0x663399},
        {"lightgoldenrodyellow", SVG_PAINT_COLOR, 0xfafad2}, {"grey", SVG_PAINT_COLOR, 0x808080},
        {"none", SVG_PAINT_NONE, 0},              {"transparent", SVG_PAINT_NONE, 0},
        {"url(#grad)", SVG_PAINT_OTHER, 0},       {"currentColor", SVG_PAINT_OTHER, 0},
        {"#ff000", SVG_PAINT_OTHER, 0},            {"#gg0000", SVG_PAINT_OTHER, 0},
        {"rgb(1,2)", SVG_PAINT_OTHER, 0},         {"rgb(1,2,3", SVG_PAINT_OTHER, 0},
        {"reddish", SVG_PAINT_OTHER, 0},          {"", SVG_PAINT_OTHER, 0},
    };
    for (size_t i = 0; i < sizeof c / sizeof c[0]; i++) {
        uint32_t rgb = 0xdeadbeef;
        svg_paint_kind k = svg_parse_color(c[i].s, &rgb);
        if (k != c[i].kind || (k == SVG_PAINT_COLOR && rgb != c[i].rgb))
            fail_msg("'%s': kind %d rgb %06x, expected kind %d rgb %06x", c[i].s, k, rgb, c[i].kind,
                     c[i].rgb);
    }
}

/* What a colour means is the user's to say: COLOR=MODE in every CSS form,
 * bad words refused by name, the table left as it was on an error. */
static void test_color_words(void **state)
{
    (void)state;
    static const struct {
        const char *arg;
        uint32_t rgb;
        svg_mode mode;
    } ok[] = {
        {"red=outline", 0xff0000, SVG_MODE_OUTLINE},
        {"RED=cut", 0xff0000, SVG_MODE_CUT},
        {"#0f0=ignore", 0x00ff00, SVG_MODE_IGNORE},
        {"#00FF00=fold", 0x00ff00, SVG_MODE_FOLD},
        {"rgb(0,0,255)=handle", 0x0000ff, SVG_MODE_HANDLE},
        {"rgb( 0 , 128 , 0 )=fix", 0x008000, SVG_MODE_FIX},
        {"rgb(100%,50%,0%)=clamp", 0xff8000, SVG_MODE_CLAMP},
        {"rebeccapurple=cut", 0x663399, SVG_MODE_CUT},
        {" orange =ignore", 0xffa500, SVG_MODE_IGNORE},
    };
    for (size_t i = 0; i < sizeof ok / sizeof ok[0]; i++) {
        svg_options o = svg_options_default();
        kiri_error e;
        if (svg_options_parse_color_arg(&o, ok[i].arg, &e))
            fail_msg("'%s': %s", ok[i].arg, e.message);
        assert_int_equal(e.status, KIRI_OK);
        size_t k = 0;
        while (k < o.ncolors && o.colors[k].rgb != ok[i].rgb)
            k++;
        if (k == o.ncolors || o.colors[k].mode != ok[i].mode)
            fail_msg("'%s': no rule %06x -> %s", ok[i].arg, ok[i].rgb, svg_mode_name(ok[i].mode));
    }
    static const struct {
        const char *arg, *message;
    } bad[] = {
        {"red", "'red' is not COLOR=MODE"},
        {"reddish=cut", "'reddish' is not a colour (a CSS name, #rgb, #rrggbb, rgb(r,g,b) or rgb(r%,g%,b%))"},
        {"=cut", "'' is not a colour (a CSS name, #rgb, #rrggbb, rgb(r,g,b) or rgb(r%,g%,b%))"},
        {"none=cut", "'none' is not a colour (a CSS name, #rgb, #rrggbb, rgb(r,g,b) or rgb(r%,g%,b%))"},
        {"#ff000=cut", "'#ff000' is not a colour (a CSS name, #rgb, #rrggbb, rgb(r,g,b) or rgb(r%,g%,b%))"},
        {"rgb(1,2)=cut", "'rgb(1,2)' is not a colour (a CSS name, #rgb, #rrggbb, rgb(r,g,b) or rgb(r%,g%,b%))"},
        {"url(#a)=cut", "'url(#a)' is not a colour (a CSS name, #rgb, #rrggbb, rgb(r,g,b) or rgb(r%,g%,b%))"},
        {"red=slice", "'slice' is not a mode (cut, clamp, fold, fix, handle, outline or ignore)"},
        {"red=", "'' is not a mode (cut, clamp, fold, fix, handle, outline or ignore)"},
        {"red=CUT", "'CUT' is not a mode (cut, clamp, fold, fix, handle, outline or ignore)"},
        {"red=cut=fold", "'red=cut' is not a colour (a CSS name, #rgb, #rrggbb, rgb(r,g,b) or rgb(r%,g%,b%))"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        svg_options o = svg_options_default(), before = o;
        kiri_error e;
        assert_int_equal(svg_options_parse_color_arg(&o, bad[i].arg, &e), KIRI_ERR_PARSE);
        assert_string_equal(e.message, bad[i].message);
        assert_memory_equal(&o, &before, sizeof o);
    }
    kiri_error e;
    svg_options o = svg_options_default();
    assert_int_equal(svg_options_parse_color_arg(&o, NULL, &e), KIRI_ERR_PARSE);
    assert_int_equal(svg_options_set_color_words(&o, "red", NULL, &e), KIRI_ERR_PARSE);
    assert_int_equal(svg_options_set_color_words(NULL, "red", "cut", &e), KIRI_ERR_INVALID);
    /* a full table */
    for (uint32_t k = 0; o.ncolors < SVG_MAX_COLOR_RULES; k++)
        assert_int_equal(svg_options_set_color(&o, 0x101010 + k, SVG_MODE_CUT), 0);
    assert_int_equal(svg_options_set_color_words(&o, "rgb(1,2,3)", "cut", &e), KIRI_ERR_RANGE);
    assert_int_equal(svg_options_set_color_words(&o, "red", "fold", &e), KIRI_OK); /* an old rule */

    /* the override decides a shape's mode; a mode named in the file still wins */
    o = svg_options_default();
    assert_int_equal(svg_options_parse_color_arg(&o, "red=outline", &e), KIRI_OK);
    assert_int_equal(svg_options_parse_color_arg(&o, "#000=ignore", &e), KIRI_OK);
    assert_int_equal(svg_options_parse_color_arg(&o, "rgb(0,0,255)=cut", &e), KIRI_OK);
    svg_doc *d = parse_ok(SVG("<rect stroke=\"red\" width=\"10\" height=\"10\"/>"
                              "<path stroke=\"black\" d=\"M0 0 L1 1\"/>"
                              "<path stroke=\"#0000fe\" d=\"M0 0 L1 1\"/>"
                              "<path stroke=\"red\" data-kiri=\"fold\" d=\"M0 0 L1 1\"/>"),
                          &o);
    assert_int_equal(d->nshapes, 3);
    assert_int_equal(d->shapes[0].mode, SVG_MODE_OUTLINE);
    assert_int_equal(d->shapes[0].explicit_mode, 0);
    assert_int_equal(d->shapes[1].mode, SVG_MODE_CUT);
    assert_int_equal(d->shapes[2].mode, SVG_MODE_FOLD);
    assert_int_equal(d->shapes[2].explicit_mode, 1);
    assert_int_equal(d->nignored, 1);
    svg_doc_free(&d);
}

/* Where a mode needs a closed curve (fix, handle, outline): pieces whose
 * ends meet are joined; an open one is an error when the file names the
 * mode, else a warning and the shape is left out. */
static void test_open_shapes(void **state)
{
    (void)state;
    kiri_error e;
    char buf[700];
    /* named by data-kiri or a class (here on a group): an error at the element */
    parse_err(SVG("\n  <path id=\"anchor\" d=\"M1 1 L2 1 L2 2\" data-kiri=\"fix\"/>"), KIRI_ERR_PARSE, &e);
    kiri_error_format(&e, buf, sizeof buf);
    assert_string_equal(buf, "t.svg:2:3: <path id=\"anchor\">: fix shape is not closed (it runs from (1, 1) "
                             "to (2, 2)): a fix shape selects the vertices inside a closed curve");
    parse_err(SVG("<g class=\"kiri-outline\"><line x1=\"1\" y1=\"2\" x2=\"3\" y2=\"4\"/></g>"),
              KIRI_ERR_PARSE, &e);
    assert_int_equal(e.column, 63 + 24);
    assert_string_equal(e.message, "<line> #1 (x1=1, y1=2): outline shape is not closed (it runs from "
                                   "(1, 2) to (3, 4)): a outline shape crops the sheet to a closed curve");
    /* by colour: a warning, the shape left out, the rest kept */
    svg_doc *d = parse_ok(SVG("<path stroke=\"red\" d=\"M0 5 H10\"/>\n"
                              "<path stroke=\"green\" d=\"M1 1 L2 1 L2 2\"/>\n"
                              "<circle stroke=\"lime\" cx=\"5\" cy=\"5\" r=\"1\"/>"),
                          NULL);
    assert_int_equal(d->nshapes, 2);
    assert_int_equal(d->shapes[0].mode, SVG_MODE_CUT);
    assert_int_equal(d->shapes[1].mode, SVG_MODE_FIX);
    assert_string_equal(d->shapes[1].tag, "circle");
    assert_int_equal(d->shapes[1].elem, 1);
    assert_int_equal(d->shapes[1].index, 3);
    assert_int_equal(d->nwarnings, 1);
    assert_int_equal(d->nwarnings_total, 1);
    assert_int_equal(d->warnings[0].line, 2);
    assert_int_equal(d->warnings[0].column, 1);
    assert_string_equal(d->warnings[0].message, "<path> #2 (d=M1 1 L2 1 L2 2): fix shape (by its colour) "
                                                "is not closed (it runs from (1, 1) to (2, 2)); left out");
    svg_doc_free(&d);

    /* an outline drawn as <line> sides in no order and direction, an open
     * polyline back at its start, a square of handle lines one side short */
    d = parse_ok(SVG("<g stroke=\"lime\">"
                     "<line x1=\"10\" y1=\"0\" x2=\"10\" y2=\"10\"/>"
                     "<line stroke=\"red\" x1=\"0\" y1=\"0\" x2=\"10\" y2=\"0\"/>"
                     "<line x1=\"0\" y1=\"10\" x2=\"10\" y2=\"10\"/>"
                     "<line x1=\"0\" y1=\"0\" x2=\"10\" y2=\"0\"/>"
                     "<line x1=\"0\" y1=\"0\" x2=\"0\" y2=\"10\"/></g>"
                     "<polyline stroke=\"lime\" points=\"20 0 30 0 30 10 20 0.01\"/>"
                     "<g stroke=\"magenta\"><line x1=\"40\" y1=\"0\" x2=\"50\" y2=\"0\"/>"
                     "<line x1=\"50\" y1=\"10\" x2=\"50\" y2=\"0\"/>"
                     "<line id=\"s\" x1=\"50\" y1=\"10\" x2=\"40\" y2=\"10\"/></g>"),
                 NULL);
    assert_int_equal(d->nshapes, 3);
    const svg_shape *sq = &d->shapes[0];
    assert_int_equal(sq->mode, SVG_MODE_FIX);
    assert_true(sq->closed);
    assert_int_equal(sq->npts, 4);
    assert_int_equal(sq->index, 1); /* the first piece in document order */
    assert_string_equal(sq->tag, "line");
    assert_pt(sq, 0, 10, 0);
    assert_pt(sq, 1, 10, 10);
    assert_pt(sq, 2, 0, 10);
    assert_pt(sq, 3, 0, 0);
    assert_int_equal(d->shapes[1].mode, SVG_MODE_CUT); /* the red line, not joined */
    assert_int_equal(d->shapes[1].elem, 1);
    assert_true(d->shapes[2].closed); /* back within the tolerance of its start */
    assert_int_equal(d->shapes[2].npts, 3);
    assert_int_equal(d->shapes[2].elem, 2);
    assert_int_equal(d->nwarnings, 1);
    assert_string_equal(d->warnings[0].message,
                        "<line> #7 (x1=40, y1=0): handle shape (by its colour) is not closed (it runs "
                        "from (40, 0) to (40, 10) through pieces joined end to end); left out");
    svg_doc_free(&d);

    /* two pieces along one another enclose nothing */
    parse_err(SVG("<path data-kiri=\"fix\" d=\"M0 0 L5 5 M5 5 L0 0\"/>"), KIRI_ERR_PARSE, &e);
    assert_string_equal(e.message, "<path> #1 (d=M0 0 L5 5 M5 5 L0 0): fix shape is not closed (its "
                                   "pieces meet end to end but enclose no area): a fix shape selects "
                                   "the vertices inside a closed curve");
    /* many open pieces: SVG_MAX_WARNINGS kept, all counted */
    char *big = malloc(200 * 64 + 200);
    assert_non_null(big);
    size_t k = (size_t)sprintf(big, "%s", HEAD);
    for (int i = 0; i < 150; i++)
        k += (size_t)sprintf(big + k, "<line stroke=\"green\" x1=\"%d\" x2=\"%d.5\"/>", i, i);
    sprintf(big + k, "</svg>");
    d = parse_ok(big, NULL);
    assert_int_equal(d->nshapes, 0);
    assert_int_equal(d->nwarnings, SVG_MAX_WARNINGS);
    assert_int_equal(d->nwarnings_total, 150);
    assert_int_equal(d->warnings[99].line, 1);
    const char *el = big;
    for (int i = 0; i < 100; i++)
        el = strstr(el + 1, "<line");
    assert_int_equal(d->warnings[99].column, (long)(el - big) + 1);
    svg_doc_free(&d);
    free(big);
}

/* A pattern as other kirigami tools save it (tests/svg/other-tool.svg):
 * one long line of <line> elements, rgb() colours, no viewBox. */
static void test_other_tool_file(void **state)
{
    (void)state;
    svg_options o = svg_options_default();
    kiri_error e;
    svg_doc *d = NULL;
    /* the colours as the file means them */
    assert_int_equal(svg_options_parse_color_arg(&o, "red=outline", &e), KIRI_OK);
    assert_int_equal(svg_options_parse_color_arg(&o, "rgb(0,255,0)=ignore", &e), KIRI_OK);
    assert_int_equal(svg_options_parse_color_arg(&o, "blue=ignore", &e), KIRI_OK);
    if (svg_parse_file("tests/svg/other-tool.svg", &o, &d, &e))
        fail_msg("%s:%ld:%ld: %s", e.file, e.line, e.column, e.message);
    size_t n[SVG_MODE_COUNT] = {0};
    for (size_t i = 0; i < d->nshapes; i++)
        n[d->shapes[i].mode]++;
    assert_int_equal(n[SVG_MODE_OUTLINE], 1);
    assert_int_equal(n[SVG_MODE_CUT], 9);
    assert_int_equal(d->nshapes, 10);
    assert_int_equal(d->nignored, 18);
    assert_int_equal(d->nwarnings, 0);
    assert_true(d->has_viewbox); /* from width and height */
    assert_true(d->vb_w == 300 && d->vb_h == 300);
    const svg_shape *ol = &d->shapes[0];
    assert_int_equal(ol->mode, SVG_MODE_OUTLINE);
    assert_true(ol->closed);
    assert_int_equal(ol->npts, 24);
    assert_int_equal(ol->line, 3);
    for (size_t i = 0; i < ol->npts; i++) {
        double r = hypot(ol->pts[2 * i] - 150, ol->pts[2 * i + 1] - 150);
        if (fabs(r - 120) > 0.1)
            fail_msg("outline point %zu at radius %g", i, r);
    }
    /* each element of its own, in order */
    for (size_t i = 0; i < d->nshapes; i++)
        assert_int_equal(d->shapes[i].elem, i);
    svg_doc_free(&d);

    /* with the default table green means fix: each hinge is an open fix
     * shape, left out with a warning that finds it on the one long line */
    if (svg_parse_file("tests/svg/other-tool.svg", NULL, &d, &e))
        fail_msg("%s:%ld:%ld: %s", e.file, e.line, e.column, e.message);
    assert_int_equal(d->nwarnings, 9);
    assert_int_equal(d->nshapes, 24 + 9 + 9); /* red and black cut, blue fold */
    for (size_t i = 0; i < d->nwarnings; i++) {
        assert_int_equal(d->warnings[i].line, 3);
        assert_true(d->warnings[i].column > 1000);
        assert_non_null(strstr(d->warnings[i].message, "fix shape (by its colour) is not closed"));
    }
    assert_string_equal(d->warnings[0].message,
                        "<line> #13 (x1=112, y1=87): fix shape (by its colour) is not closed (it runs "
                        "from (112, 87) to (112, 93)); left out");
    svg_doc_free(&d);

    /* an error on a one-line file names the element by its index, line and
     * column: the 212th <line>, at the byte where it starts */
    assert_int_equal(svg_parse_file("tests/svg/one-line-error.svg", NULL, &d, &e), KIRI_ERR_PARSE);
    FILE *f = fopen("tests/svg/one-line-error.svg", "rb");
    assert_non_null(f);
    char text[32768];
    size_t len = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[len] = '\0';
    const char *nl = strchr(text, '\n'), *at = strstr(text, "<line x1=\"70.7\"");
    assert_non_null(nl);
    assert_non_null(at);
    assert_int_equal(e.line, 2);
    assert_int_equal(e.column, (long)(at - nl));
    assert_string_equal(e.message, "<line> #212 (x1=70.7, y1=317.3): fix shape is not closed (it runs "
                                   "from (70.7, 317.3) to (90.7, 317.3)): a fix shape selects the "
                                   "vertices inside a closed curve");
}

/* Columns count characters, not bytes; a recoded file has none. */
static void test_columns(void **state)
{
    (void)state;
    kiri_error e;
    parse_err(SVG("<!-- \xc3\xa9\xc3\xa9 --><line x1=\"q\"/>"), KIRI_ERR_PARSE, &e);
    assert_int_equal(e.column, 63 + 11); /* the comment is 11 characters, 13 bytes */
    parse_err("<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?><svg><line x1=\"q\"/></svg>", KIRI_ERR_PARSE, &e);
    assert_int_equal(e.line, 1);
    assert_int_equal(e.column, 0);
    assert_string_equal(e.message, "<line> #1 (x1=q): bad length in x1=\"q\"");
    /* a label keeps to printable ASCII and a bounded length */
    parse_err(SVG("<path id=\"\xc3\xa9t\xc3\xa9\" d=\"M0 0 Q\"/>"), KIRI_ERR_PARSE, &e);
    assert_string_equal(e.message, "<path id=\"??t??\">: bad path data at offset 6 in d: expected a "
                                   "number after 'Q', found end of data");
    parse_err(SVG("<path d=\"M 0 0 L 1 1 L 2 2 L 3 3 L 4 4 Q\"/>"), KIRI_ERR_PARSE, &e);
    assert_string_equal(e.message, "<path> #1 (d=M 0 0 L 1 1 L 2 2 L ...): bad path data at offset 31 in "
                                   "d: expected a number after 'Q', found end of data");
    svg_shape s;
    memset(&s, 0, sizeof s);
    char buf[64];
    s.tag = "rect";
    assert_string_equal(svg_shape_label(&s, buf, sizeof buf), "<rect>");
    s.index = 7;
    assert_string_equal(svg_shape_label(&s, buf, sizeof buf), "<rect> #7");
    s.id = "r\n1";
    assert_string_equal(svg_shape_label(&s, buf, sizeof buf), "<rect id=\"r?1\">");
    assert_string_equal(svg_shape_label(&s, buf, 5), "<rec");
}

static void test_mode_precedence(void **state)
{
    (void)state;
    svg_doc *d = parse_ok(
        SVG("<path stroke=\"red\" d=\"M0 0 L1 1 L0 1z\"/>"                                   /* 0 cut */
            "<path stroke=\"#00f\" d=\"M0 0 L1 1 L0 1z\"/>"                                  /* 1 fold */
            "<path style=\"fill:none;stroke:#0000ff;stroke-width:0.3\" d=\"M0 0 L1 1 L0 1z\"/>" /* 2 fold */
            "<path stroke=\"red\" style=\"stroke:blue\" d=\"M0 0 L1 1 L0 1z\"/>"              /* 3 style wins */
            "<path stroke=\"blue\" class=\"x kiri-clamp\" d=\"M0 0 L1 1 L0 1z\"/>"           /* 4 class wins */
            "<path stroke=\"blue\" class=\"cut\" data-kiri=\"handle\" d=\"M0 0 L1 1 L0 1z\"/>" /* 5 data-kiri */
            "<g stroke=\"blue\"><path d=\"M0 0 L1 1 L0 1z\"/><g style=\"stroke:red\"><path d=\"M0 0 L1 1 L0 1z\"/></g></g>" /* 6 fold 7 cut */
            "<g class=\"fix\"><path stroke=\"blue\" d=\"M0 0 L1 1 L0 1z\"/><path data-kiri=\"fold\" d=\"M0 0 L1 1 L0 1z\"/></g>" /* 8 fix 9 fold */
            "<path fill=\"lime\" d=\"M0 0 L1 1 L0 1z\"/>"                            /* 10 fix by fill */
            "<path d=\"M0 0 L1 1 L0 1z\"/>"                                                /* 11 default fill black: cut */
            "<path fill=\"none\" stroke=\"none\" d=\"M0 0 L1 1 L0 1z\"/>"                  /* 12 unmatched */
            "<path stroke=\"#e00010\" d=\"M0 0 L1 1 L0 1z\"/>"                             /* 13 near red */
            "<path stroke=\"orange\" d=\"M0 0 L1 1 L0 1z\"/>"                              /* 14 unmatched */
            "<path stroke=\"url(#g)\" fill=\"blue\" d=\"M0 0 L1 1 L0 1z\"/>"               /* 15 unmatched */
            "<g stroke=\"blue\"><path stroke=\"inherit\" d=\"M0 0 L1 1 L0 1z\"/></g>"      /* 16 fold */
            "<path stroke=\"magenta\" d=\"M0 0 L1 1 L0 1z\"/>"                             /* 17 handle */
            "<path data-kiri=\" clamp \" d=\"M0 0 L1 1 L0 1z\"/>"                          /* 18 clamp */
            "<path data-kiri=\"ignore\" d=\"M0 0 L1 1 L0 1z\"/>"),                         /* dropped */
        NULL);
    static const svg_mode want[] = {
        SVG_MODE_CUT,  SVG_MODE_FOLD, SVG_MODE_FOLD,   SVG_MODE_FOLD, SVG_MODE_CLAMP,
        SVG_MODE_HANDLE, SVG_MODE_FOLD, SVG_MODE_CUT,  SVG_MODE_FIX,  SVG_MODE_FOLD,
        SVG_MODE_FIX,  SVG_MODE_CUT,  SVG_MODE_CUT,    SVG_MODE_CUT,  SVG_MODE_CUT,
        SVG_MODE_CUT,  SVG_MODE_FOLD, SVG_MODE_HANDLE, SVG_MODE_CLAMP,
    };
    assert_int_equal(d->nshapes, sizeof want / sizeof want[0]);
    for (size_t i = 0; i < d->nshapes; i++)
        if (d->shapes[i].mode != want[i])
            fail_msg("shape %zu: mode %s, expected %s", i, svg_mode_name(d->shapes[i].mode),
                     svg_mode_name(want[i]));
    svg_doc_free(&d);

    /* the root's mode and style are inherited, its transform is not read */
    d = parse_ok("<svg data-kiri=\"fold\" transform=\"scale(5)\"><path d=\"M0 0 L1 1 L0 1z\"/></svg>", NULL);
    assert_int_equal(d->shapes[0].mode, SVG_MODE_FOLD);
    assert_pt(&d->shapes[0], 1, 1, 1);
    svg_doc_free(&d);
    d = parse_ok("<svg style=\"stroke:blue\"><path d=\"M0 0 L1 1 L0 1z\"/><path class=\"kiri-fix\" d=\"M0 0 L1 1 L0 1z\"/></svg>", NULL);
    assert_int_equal(d->shapes[0].mode, SVG_MODE_FOLD);
    assert_int_equal(d->shapes[1].mode, SVG_MODE_FIX);
    svg_doc_free(&d);

    /* the caller's table: orange folds, red is ignored, the rest clamps,
     * exact matches only */
    svg_options o = svg_options_default();
    assert_int_equal(svg_options_set_color(&o, 0xffa500, SVG_MODE_FOLD), 0);
    assert_int_equal(svg_options_set_color(&o, 0xff0000, SVG_MODE_SKIP), 0);
    o.unmatched_mode = SVG_MODE_CLAMP;
    o.color_distance = 0;
    d = parse_ok(SVG("<path stroke=\"orange\" d=\"M0 0 L1 1 L0 1z\"/><path stroke=\"red\" d=\"M0 0 L1 1 L0 1z\"/>"
                     "<path stroke=\"#fe0000\" d=\"M0 0 L1 1 L0 1z\"/><path stroke=\"#000\" d=\"M0 0 L1 1 L0 1z\"/>"),
                 &o);
    assert_int_equal(d->nshapes, 3);
    assert_int_equal(d->shapes[0].mode, SVG_MODE_FOLD);
    assert_int_equal(d->shapes[1].mode, SVG_MODE_CLAMP);
    assert_int_equal(d->shapes[2].mode, SVG_MODE_CUT);
    assert_int_equal(d->shapes[2].elem, 2);
    svg_doc_free(&d);
    /* a full table refuses more rules */
    for (uint32_t i = 0; o.ncolors < SVG_MAX_COLOR_RULES; i++)
        assert_int_equal(svg_options_set_color(&o, 0x100000 + i, SVG_MODE_CUT), 0);
    assert_int_equal(svg_options_set_color(&o, 0x123456, SVG_MODE_CUT), -1);
    assert_int_equal(svg_options_set_color(&o, 0x100000, SVG_MODE_FIX), 0);

    svg_mode m;
    assert_int_equal(svg_mode_from_name("handle", &m), 0);
    assert_int_equal(m, SVG_MODE_HANDLE);
    assert_int_equal(svg_mode_from_name("Cut", &m), -1);
    assert_string_equal(svg_mode_name(SVG_MODE_CLAMP), "clamp");
}

/* <style> sheets as Illustrator writes them: class rules only. */
static void test_style_sheet(void **state)
{
    (void)state;
    const char *xml =
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 100 100\">\n"
        "<defs><style><![CDATA[ /* laser layers */\n"
        "  @import url(x.css); @media print { .cls-1 { stroke: red } }\n"
        "  .cls-1 { fill: none; stroke: #0000ff; stroke-miterlimit: 10 }\n"
        "  .cls-2, .cls-3 {stroke:#f00} g > .cls-1 {stroke: magenta} .hide{display:none}\n"
        "  .cls-4 { stroke: lime !important; }\n"
        "]]></style></defs>\n"
        "<path class=\"cls-1\" d=\"M0 0 L1 1 L0 1z\"/>\n"                            /* fold */
        "<path class=\"cls-3\" d=\"M0 0 L1 1 L0 1z\"/>\n"                            /* cut */
        "<path class=\"cls-1 cls-2\" d=\"M0 0 L1 1 L0 1z\"/>\n"                      /* later rule: cut */
        "<path class=\"cls-1\" style=\"stroke:#ff00ff\" d=\"M0 0 L1 1 L0 1z\"/>\n" /* style attr: handle */
        "<path class=\"cls-2\" stroke=\"blue\" d=\"M0 0 L1 1 L0 1z\"/>\n"          /* sheet beats attr: cut */
        "<g class=\"cls-4\"><path d=\"M0 0 L1 1 L0 1z\"/></g>\n"                    /* inherited: fix */
        "<path class=\"hide\" d=\"M0 0 L1 1 L0 1z\"/>\n"                             /* hidden */
        "<path class=\"cls-1 kiri-clamp\" d=\"M0 0 L1 1 L0 1z\"/>\n"                 /* class mode: clamp */
        "</svg>";
    svg_doc *d = parse_ok(xml, NULL);
    static const svg_mode want[] = {SVG_MODE_FOLD, SVG_MODE_CUT, SVG_MODE_CUT,  SVG_MODE_HANDLE,
                                    SVG_MODE_CUT,  SVG_MODE_FIX, SVG_MODE_CLAMP};
    assert_int_equal(d->nshapes, sizeof want / sizeof want[0]);
    for (size_t i = 0; i < d->nshapes; i++)
        if (d->shapes[i].mode != want[i])
            fail_msg("shape %zu (line %ld): mode %s, expected %s", i, d->shapes[i].line,
                     svg_mode_name(d->shapes[i].mode), svg_mode_name(want[i]));
    svg_doc_free(&d);
    /* sheets of another type, and broken ones, are skipped */
    d = parse_ok(SVG("<style type=\"text/sass\">.a{stroke:blue}</style><style>.b{stroke:blue</style>"
                     "<style>}}{.c{</style><path class=\"a\" d=\"M0 0 L1 1\"/>"
                     "<path class=\"b\" d=\"M0 0 L1 1\"/>"),
                 NULL);
    assert_int_equal(d->nshapes, 2);
    assert_int_equal(d->shapes[0].mode, SVG_MODE_CUT);
    assert_int_equal(d->shapes[1].mode, SVG_MODE_FOLD);
    svg_doc_free(&d);
}

/* ---- flattening error ------------------------------------------------- */

static void test_flatten_tolerance(void **state)
{
    (void)state;
    const double tols[] = {1, 0.1, 0.01, 0.001};
    for (size_t i = 0; i < sizeof tols / sizeof tols[0]; i++) {
        double tol = tols[i];
        svg_options o = svg_options_default();
        o.tolerance = tol;
        svg_doc *d = parse_ok(SVG("<circle cx=\"50\" cy=\"40\" r=\"10\"/>"
                                  "<path d=\"M10 10 A30 15 30 1 0 60 20\"/>"
                                  "<path d=\"M0 0 C10 90 90 -60 100 30\"/>"),
                              &o);
        assert_int_equal(d->nshapes, 3);
        double pe, me;
        double uc[5] = {50, 40, 10, 10, 0};
        curve_error(&d->shapes[0], ellipse_fn, uc, -PI, PI, &pe, &me);
        assert_true(pe < 1e-9);
        if (me > tol)
            fail_msg("circle at tol %g: midpoint error %g", tol, me);
        /* not over-refined: within 1.5x the fewest chords that could do */
        double ideal = ceil(PI / acos(1 - tol / 10));
        if ((double)d->shapes[0].npts > 1.5 * ideal + 1)
            fail_msg("circle at tol %g: %zu points, ideal %g", tol, d->shapes[0].npts, ideal);
        /* the elliptic arc: every point and midpoint from the ellipse; the
         * radii are large enough that no scaling happens. Its centre is
         * found from the flattened points' fit: check against both centre
         * candidates by sampling the full ellipse through the endpoints. */
        const svg_shape *s = &d->shapes[1];
        assert_pt(s, 0, 10, 10);
        assert_pt(s, s->npts - 1, 60, 20);
        double cc[2][2];
        {
            /* F.6.5 by hand for this arc */
            double phi = 30 * PI / 180, cp = cos(phi), sp = sin(phi);
            double hx = (10 - 60) / 2.0, hy = (10 - 20) / 2.0;
            double x1 = cp * hx + sp * hy, y1 = -sp * hx + cp * hy;
            double rx = 30, ry = 15;
            double num = rx * rx * ry * ry - rx * rx * y1 * y1 - ry * ry * x1 * x1;
            double den = rx * rx * y1 * y1 + ry * ry * x1 * x1;
            double k = sqrt(num / den);
            for (int sg = 0; sg < 2; sg++) {
                double kk = sg ? -k : k;
                double cxp = kk * rx * y1 / ry, cyp = -kk * ry * x1 / rx;
                cc[sg][0] = cp * cxp - sp * cyp + 35;
                cc[sg][1] = sp * cxp + cp * cyp + 15;
            }
        }
        /* large-arc 1, sweep 0: fa != fs so the + root (sg 0) */
        double ua[5] = {cc[0][0], cc[0][1], 30, 15, 30 * PI / 180};
        curve_error(s, ellipse_fn, ua, -PI, PI, &pe, &me);
        assert_true(pe < 1e-9);
        if (me > tol)
            fail_msg("arc at tol %g: midpoint error %g", tol, me);
        /* a large arc spans more than half the ellipse: its length > pi*ry */
        double len = 0;
        for (size_t k = 0; k + 1 < s->npts; k++)
            len += hypot(s->pts[2 * k + 2] - s->pts[2 * k], s->pts[2 * k + 3] - s->pts[2 * k + 1]);
        assert_true(len > PI * 15);
        /* the cubic */
        double ub[8] = {0, 0, 10, 90, 90, -60, 100, 30};
        curve_error(&d->shapes[2], cubic_fn, ub, 0, 1, &pe, &me);
        assert_true(pe < 1e-9);
        if (me > tol)
            fail_msg("cubic at tol %g: midpoint error %g", tol, me);
        svg_doc_free(&d);
    }
}

/* ---- allocation failures ---------------------------------------------- */

static void test_alloc_failures(void **state)
{
    (void)state;
    const char *xml = SVG("<style>.k{stroke:blue} .j{fill:none}</style>"
                          "<g id=\"g\" class=\"k\" transform=\"rotate(10)\"><path id=\"p\" d=\"M0 0 C0 40 40 40 40 0 "
                          "M50 50 A10 10 0 1 1 60 60 Z\"/><rect id=\"r\" width=\"20\" height=\"20\" rx=\"3\"/>"
                          "<polygon points=\"1 1 5 1 5 5\"/></g>");
    int ok = 0;
    for (long n = 0; n < 10000 && !ok; n++) {
        svg_doc *d = NULL;
        kiri_error e;
        kiri_alloc_fail_after(n);
        int st = svg_parse_memory(xml, strlen(xml), "t.svg", NULL, &d, &e);
        kiri_alloc_fail_after(-1);
        if (st == KIRI_OK) {
            assert_int_equal(d->nshapes, 4);
            ok = 1;
        } else {
            assert_int_equal(st, KIRI_ERR_NOMEM);
            assert_null(d);
        }
        svg_doc_free(&d);
    }
    assert_true(ok);
    ok = 0;
    for (long n = 0; n < 10000 && !ok; n++) {
        svg_doc *d = NULL;
        kiri_error e;
        kiri_alloc_fail_after(n);
        int st = svg_parse_path_data("M0 0 Q5 5 10 0 T20 0 M1 1 L2 2", 0.01, 0, &d, &e);
        kiri_alloc_fail_after(-1);
        if (st == KIRI_OK) {
            assert_int_equal(d->nshapes, 2);
            ok = 1;
        } else {
            assert_int_equal(st, KIRI_ERR_NOMEM);
            assert_null(d);
        }
        svg_doc_free(&d);
    }
    assert_true(ok);
    /* joined pieces and a warning (tracking elements, close_pieces) */
    const char *lines = SVG("<g stroke=\"lime\"><line x1=\"0\" x2=\"10\"/><line x1=\"10\" x2=\"10\" y2=\"10\"/>"
                            "<line x2=\"10\" y2=\"10\"/><line x1=\"50\" x2=\"60\"/></g>");
    ok = 0;
    for (long n = 0; n < 10000 && !ok; n++) {
        svg_doc *d = NULL;
        kiri_error e;
        kiri_alloc_fail_after(n);
        int st = svg_parse_memory(lines, strlen(lines), "t.svg", NULL, &d, &e);
        kiri_alloc_fail_after(-1);
        if (st == KIRI_OK) {
            assert_int_equal(d->nshapes, 1);
            assert_int_equal(d->nwarnings, 1);
            ok = 1;
        } else {
            assert_int_equal(st, KIRI_ERR_NOMEM);
            assert_null(d);
        }
        svg_doc_free(&d);
    }
    assert_true(ok);
    svg_doc_free(NULL);
}

/* ---- the pattern library ---------------------------------------------- */

static void test_patterns(void **state)
{
    (void)state;
    static const struct {
        const char *file;
        size_t nshapes;
    } pats[] = {
        {"patterns/square-garland.svg", 8},  {"patterns/christmas-tree.svg", 1},
        {"patterns/net-garland.svg", 47},    {"patterns/pinwheel.svg", 4},
        {"patterns/basket.svg", 16},         {"patterns/lantern.svg", 11},
        {"patterns/central-slit.svg", 1},    {"patterns/lateral-slit.svg", 1},
        {"patterns/rotating-squares.svg", 99},
    };
    for (size_t i = 0; i < sizeof pats / sizeof pats[0]; i++) {
        svg_doc *d = NULL;
        kiri_error e;
        int st = svg_parse_file(pats[i].file, NULL, &d, &e);
        if (st)
            fail_msg("%s: %s (line %ld)", pats[i].file, e.message, e.line);
        assert_true(d->has_viewbox);
        if (d->nshapes != pats[i].nshapes)
            fail_msg("%s: %zu shapes, expected %zu", pats[i].file, d->nshapes, pats[i].nshapes);
        assert_true(d->nshapes > 0);
        for (size_t k = 0; k < d->nshapes; k++) {
            const svg_shape *s = &d->shapes[k];
            assert_int_equal(s->mode, SVG_MODE_CUT);
            for (size_t j = 0; j < s->npts; j++) {
                double x = s->pts[2 * j], y = s->pts[2 * j + 1];
                if (x < d->vb_x - 1e-9 || x > d->vb_x + d->vb_w + 1e-9 || y < d->vb_y - 1e-9 ||
                    y > d->vb_y + d->vb_h + 1e-9)
                    fail_msg("%s: shape %zu point (%g, %g) outside the viewBox", pats[i].file, k, x, y);
            }
        }
        svg_doc_free(&d);
    }
}

/* ---- regression inputs ------------------------------------------------ */

/* The fuzzer's dispatch (tests/fuzz_svg.c): an even first byte feeds the
 * whole input to the SVG reader, an odd one the rest to the path parser. */
static int replay(const unsigned char *data, size_t size)
{
    svg_doc *d = NULL;
    kiri_error e;
    svg_options o = svg_options_default();
    o.max_points = 1 << 14;
    if (size == 0 || (data[0] & 1) == 0) {
        svg_parse_memory((const char *)data, size, "fuzz.svg", &o, &d, &e);
    } else {
        char *s = malloc(size);
        assert_non_null(s);
        memcpy(s, data + 1, size - 1);
        s[size - 1] = '\0';
        svg_parse_path_data(s, 0.05, 1 << 14, &d, &e);
        free(s);
    }
    int ok = 1;
    if (d)
        for (size_t i = 0; i < d->nshapes; i++)
            for (size_t k = 0; k < 2 * d->shapes[i].npts; k++)
                ok &= isfinite(d->shapes[i].pts[k]) != 0;
    svg_doc_free(&d);
    return ok;
}

static void test_regressions(void **state)
{
    (void)state;
    const char *dir = "tests/regress/svg";
    DIR *dp = opendir(dir);
    assert_non_null(dp);
    struct dirent *de;
    int count = 0;
    while ((de = readdir(dp))) {
        if (de->d_name[0] == '.')
            continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
        FILE *f = fopen(path, "rb");
        assert_non_null(f);
        unsigned char *buf = NULL;
        size_t len = 0, cap = 0;
        for (;;) {
            if (len == cap) {
                cap = cap ? 2 * cap : 4096;
                buf = realloc(buf, cap);
                assert_non_null(buf);
            }
            size_t got = fread(buf + len, 1, cap - len, f);
            if (!got)
                break;
            len += got;
        }
        fclose(f);
        if (!replay(buf, len))
            fail_msg("%s: non-finite output point", path);
        free(buf);
        count++;
    }
    closedir(dp);
    assert_true(count > 0);
}

/* The error contract (base/error.h): a public function clears err on entry,
 * so a reused record that held a failure reads KIRI_OK after a success. */
static void test_error_cleared_on_success(void **state)
{
    (void)state;
    static const char xml[] = "<svg xmlns='http://www.w3.org/2000/svg' viewBox='0 0 10 10'>"
                              "<path d='M 1 1 L 9 9'/></svg>";
    kiri_error err;
    svg_doc *d = NULL;
    kiri_error_set(&err, KIRI_ERR_PARSE, "old.svg", 7, 3, "an earlier failure");
    assert_int_equal(svg_parse_memory(xml, sizeof xml - 1, "t.svg", NULL, &d, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    assert_string_equal(err.message, "");
    svg_doc_free(&d);

    kiri_error_set(&err, KIRI_ERR_PARSE, "old.svg", 7, 3, "an earlier failure");
    assert_int_equal(svg_parse_path_data("M 0 0 L 1 1", 0.1, 0, &d, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    svg_doc_free(&d);

    double m[6];
    kiri_error_set(&err, KIRI_ERR_PARSE, "old.svg", 7, 3, "an earlier failure");
    assert_int_equal(svg_parse_transform("translate(1 2)", m, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    assert_int_equal(err.column, 0);

    /* a file that cannot be opened fails; the record then holds only that */
    assert_int_equal(svg_parse_file("/nonexistent/kiri-test.svg", NULL, &d, &err), KIRI_ERR_IO);
    assert_int_equal(err.status, KIRI_ERR_IO);
    assert_int_equal(err.line, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_error_cleared_on_success),
        cmocka_unit_test(test_path_lines),      cmocka_unit_test(test_path_cubic),
        cmocka_unit_test(test_path_quadratic),  cmocka_unit_test(test_path_arc),
        cmocka_unit_test(test_path_errors),     cmocka_unit_test(test_bad_documents),
        cmocka_unit_test(test_entities),        cmocka_unit_test(test_elements),
        cmocka_unit_test(test_rounded_rect),    cmocka_unit_test(test_skipped),
        cmocka_unit_test(test_use),
        cmocka_unit_test(test_subpaths_grouped), cmocka_unit_test(test_transform_parse),
        cmocka_unit_test(test_transform_compose), cmocka_unit_test(test_viewport),
        cmocka_unit_test(test_colors),          cmocka_unit_test(test_mode_precedence),
        cmocka_unit_test(test_color_words),     cmocka_unit_test(test_open_shapes),
        cmocka_unit_test(test_other_tool_file), cmocka_unit_test(test_columns),
        cmocka_unit_test(test_style_sheet),
        cmocka_unit_test(test_flatten_tolerance), cmocka_unit_test(test_alloc_failures),
        cmocka_unit_test(test_patterns),        cmocka_unit_test(test_regressions),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
