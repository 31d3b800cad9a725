/* svg_path.c - SVG numbers, transform lists and path data, and the builder that
 * transforms geometry and flattens curves and arcs to a tolerance. */
#include "svg/svg_path.h"

#include "base/affine2.h"

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "base/alloc.h"
#include "base/error.h"

#define SVG_PI 3.14159265358979323846
/* Deepest bisection of a cubic: 2^24 pieces, never reached before max_points. */
#define CUBIC_MAX_DEPTH 24

/* ---- numbers ---------------------------------------------------------- */

static int is_digit(char c) { return c >= '0' && c <= '9'; }
static int is_wsp(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f'; }

void svgp_skip_wsp(const char *s, size_t *pos)
{
    while (is_wsp(s[*pos]))
        (*pos)++;
}

void svgp_skip_comma_wsp(const char *s, size_t *pos)
{
    svgp_skip_wsp(s, pos);
    if (s[*pos] == ',') {
        (*pos)++;
        svgp_skip_wsp(s, pos);
    }
}

/* mantissa * 10^e without strtod (whose decimal point follows the locale).
 * Exact powers of ten up to 1e22 keep short decimals correctly rounded. */
static double scale10(double mant, long e)
{
    if (mant == 0.0)
        return 0.0;
    if (e > 400)
        return HUGE_VAL;
    if (e < -400)
        return 0.0;
    if (e >= 0)
        return mant * pow(10.0, (double)e);
    if (e >= -22)
        return mant / pow(10.0, (double)-e);
    if (e >= -300)
        return mant * pow(10.0, (double)e);
    return mant * 1e-100 * pow(10.0, (double)(e + 100));
}

int svgp_number(const char *s, size_t *pos, double *v)
{
    size_t i = *pos;
    int neg = 0, any = 0;
    uint64_t mant = 0;
    long e10 = 0;
    if (s[i] == '+' || s[i] == '-') {
        neg = s[i] == '-';
        i++;
    }
    while (is_digit(s[i])) {
        any = 1;
        if (mant < 100000000000000000ULL)
            mant = mant * 10 + (uint64_t)(s[i] - '0');
        else
            e10++;
        i++;
    }
    if (s[i] == '.' && (any || is_digit(s[i + 1]))) {
        i++;
        while (is_digit(s[i])) {
            any = 1;
            if (mant < 100000000000000000ULL) {
                mant = mant * 10 + (uint64_t)(s[i] - '0');
                e10--;
            }
            i++;
        }
    }
    if (!any)
        return 0;
    if ((s[i] == 'e' || s[i] == 'E') &&
        (is_digit(s[i + 1]) || ((s[i + 1] == '+' || s[i + 1] == '-') && is_digit(s[i + 2])))) {
        int eneg = 0;
        long ex = 0;
        i++;
        if (s[i] == '+' || s[i] == '-') {
            eneg = s[i] == '-';
            i++;
        }
        while (is_digit(s[i])) {
            if (ex < 100000)
                ex = ex * 10 + (s[i] - '0');
            i++;
        }
        e10 += eneg ? -ex : ex;
    }
    double x = scale10((double)mant, e10);
    if (!isfinite(x))
        return -1;
    *v = neg ? -x : x;
    *pos = i;
    return 1;
}

/* ---- matrices --------------------------------------------------------- */

static void xf_apply(const double m[6], double x, double y, double *ox, double *oy)
{
    *ox = m[0] * x + m[2] * y + m[4];
    *oy = m[1] * x + m[3] * y + m[5];
}

/* ---- the builder ------------------------------------------------------ */

void svgb_init(svgb *b, double tol, size_t max_points)
{
    memset(b, 0, sizeof *b);
    b->m[0] = b->m[3] = 1.0;
    b->tol = tol;
    b->max_points = max_points;
}

void svgb_free(svgb *b)
{
    if (!b)
        return;
    for (size_t i = 0; i < b->npolys; i++)
        kiri_free(b->polys[i].pts);
    kiri_free(b->polys);
    kiri_free(b->cur);
    memset(b, 0, sizeof *b);
}

void svgb_set_matrix(svgb *b, const double m[6]) { memcpy(b->m, m, sizeof b->m); }

svgb_poly *svgb_take(svgb *b, size_t *n)
{
    svgb_poly *p = b->polys;
    *n = b->npolys;
    b->polys = NULL;
    b->npolys = b->cappolys = 0;
    return p;
}

/* Append an output point to the subpath in progress (not a repeat of the last). */
static int emit(svgb *b, double x, double y)
{
    if (!isfinite(x) || !isfinite(y))
        return KIRI_ERR_NUMERIC;
    if (b->ncur > 0 && b->cur[2 * b->ncur - 2] == x && b->cur[2 * b->ncur - 1] == y)
        return KIRI_OK;
    if (b->total_points >= b->max_points)
        return KIRI_ERR_RANGE;
    if (kiri_grow((void **)&b->cur, &b->capcur, 2 * (b->ncur + 1), sizeof(double)))
        return KIRI_ERR_NOMEM;
    b->cur[2 * b->ncur] = x;
    b->cur[2 * b->ncur + 1] = y;
    b->ncur++;
    b->total_points++;
    return KIRI_OK;
}

static int emit_local(svgb *b, double x, double y)
{
    double ox, oy;
    xf_apply(b->m, x, y, &ox, &oy);
    return emit(b, ox, oy);
}

/* Make sure a subpath is open, starting at the current point. */
static int ensure_open(svgb *b)
{
    if (b->open)
        return KIRI_OK;
    b->open = 1;
    b->ncur = 0;
    return emit_local(b, b->lx, b->ly);
}

/* Finish the subpath in progress; degenerate ones are dropped. */
static int finish(svgb *b, int closed)
{
    int st = KIRI_OK;
    if (!b->open)
        goto out;
    b->open = 0;
    size_t n = b->ncur;
    if (closed && n > 1 && b->cur[0] == b->cur[2 * n - 2] && b->cur[1] == b->cur[2 * n - 1])
        n--;
    if (closed && n < 3)
        closed = 0; /* there and back: an open slit */
    if (n < 2) {
        b->total_points -= b->ncur;
        b->ncur = 0;
        goto out;
    }
    if (kiri_grow((void **)&b->polys, &b->cappolys, b->npolys + 1, sizeof *b->polys)) {
        st = KIRI_ERR_NOMEM;
        goto out;
    }
    double *pts = kiri_malloc(2 * n * sizeof(double));
    if (!pts) {
        st = KIRI_ERR_NOMEM;
        goto out;
    }
    memcpy(pts, b->cur, 2 * n * sizeof(double));
    b->total_points -= b->ncur - n;
    b->polys[b->npolys].pts = pts;
    b->polys[b->npolys].n = n;
    b->polys[b->npolys].closed = closed;
    b->npolys++;
    b->ncur = 0;
out:
    return st;
}

int svgb_end(svgb *b) { return finish(b, 0); }

int svgb_close(svgb *b)
{
    int st = KIRI_OK;
    if (b->open && b->ncur > 0) {
        /* back to the subpath start: the local start is where the subpath
         * began, which svgb_move recorded in the first point. */
        st = finish(b, 1);
    }
    return st;
}

int svgb_move(svgb *b, double x, double y)
{
    int st = finish(b, 0);
    b->lx = x;
    b->ly = y;
    return st;
}

int svgb_line(svgb *b, double x, double y)
{
    int st = ensure_open(b);
    if (st)
        return st;
    b->lx = x;
    b->ly = y;
    return emit_local(b, x, y);
}

static double dist_point_segment(double px, double py, double ax, double ay, double bx, double by)
{
    double dx = bx - ax, dy = by - ay;
    double len2 = dx * dx + dy * dy;
    double t = 0.0;
    if (len2 > 0.0) {
        t = ((px - ax) * dx + (py - ay) * dy) / len2;
        t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    }
    double qx = ax + t * dx - px, qy = ay + t * dy - py;
    return sqrt(qx * qx + qy * qy);
}

/* Bisect until both inner control points lie within tol of the chord: the
 * curve stays in its control polygon's hull, so every curve point is within
 * tol of the chord, and (the curve's projection on the chord being onto) the
 * chord's points are within tol of the curve. */
static int cubic_rec(svgb *b, const double p[8], int depth)
{
    /* Pieces whose ends round to the same point emit nothing: bound the work
     * too, not only the points (huge coordinates, tiny tolerance). */
    if (++b->steps > 4 * b->max_points + 1024)
        return KIRI_ERR_RANGE;
    if (depth >= CUBIC_MAX_DEPTH ||
        (dist_point_segment(p[2], p[3], p[0], p[1], p[6], p[7]) <= b->tol &&
         dist_point_segment(p[4], p[5], p[0], p[1], p[6], p[7]) <= b->tol))
        return emit(b, p[6], p[7]);
    double l[8], r[8];
    double m01x = 0.5 * p[0] + 0.5 * p[2], m01y = 0.5 * p[1] + 0.5 * p[3];
    double m12x = 0.5 * p[2] + 0.5 * p[4], m12y = 0.5 * p[3] + 0.5 * p[5];
    double m23x = 0.5 * p[4] + 0.5 * p[6], m23y = 0.5 * p[5] + 0.5 * p[7];
    double ax = 0.5 * m01x + 0.5 * m12x, ay = 0.5 * m01y + 0.5 * m12y;
    double bx = 0.5 * m12x + 0.5 * m23x, by = 0.5 * m12y + 0.5 * m23y;
    double cx = 0.5 * ax + 0.5 * bx, cy = 0.5 * ay + 0.5 * by;
    l[0] = p[0], l[1] = p[1], l[2] = m01x, l[3] = m01y, l[4] = ax, l[5] = ay, l[6] = cx, l[7] = cy;
    r[0] = cx, r[1] = cy, r[2] = bx, r[3] = by, r[4] = m23x, r[5] = m23y, r[6] = p[6], r[7] = p[7];
    int st = cubic_rec(b, l, depth + 1);
    if (st)
        return st;
    return cubic_rec(b, r, depth + 1);
}

int svgb_cubic(svgb *b, double x1, double y1, double x2, double y2, double x, double y)
{
    int st = ensure_open(b);
    if (st)
        return st;
    double p[8];
    /* Affine maps take Béziers to Béziers: flatten in output coordinates. */
    xf_apply(b->m, b->lx, b->ly, &p[0], &p[1]);
    xf_apply(b->m, x1, y1, &p[2], &p[3]);
    xf_apply(b->m, x2, y2, &p[4], &p[5]);
    xf_apply(b->m, x, y, &p[6], &p[7]);
    for (int i = 0; i < 8; i++)
        if (!isfinite(p[i]))
            return KIRI_ERR_NUMERIC;
    b->lx = x;
    b->ly = y;
    return cubic_rec(b, p, 0);
}

/* Largest singular value of the 2x2 matrix with columns u and v, without
 * overflowing on large entries. */
static double sigma_max(double ux, double uy, double vx, double vy)
{
    double s = fmax(fmax(fabs(ux), fabs(uy)), fmax(fabs(vx), fabs(vy)));
    if (s == 0.0 || !isfinite(s))
        return s;
    ux /= s, uy /= s, vx /= s, vy /= s;
    double uu = ux * ux + uy * uy, vv = vx * vx + vy * vy, uv = ux * vx + uy * vy;
    double d = uu - vv;
    double l = 0.5 * (uu + vv + sqrt(d * d + 4.0 * uv * uv));
    return s * sqrt(l);
}

/* Emit the points of an ellipse arc after its start, ending exactly at
 * (ex, ey) (local). The ellipse maps a unit circle by the linear part A of
 * m * R(phi) * diag(rx, ry); a chord of parameter step h deviates from the
 * circle by 1 - cos(h/2) and from the image by at most sigma_max(A) times
 * that, so a uniform step with sigma(1 - cos(h/2)) <= tol meets tol. */
static int arc_points(svgb *b, double cx, double cy, double rx, double ry, double phi, double t0,
                      double dt, double ex, double ey)
{
    double cp = cos(phi), sp = sin(phi);
    const double *m = b->m;
    double ux = m[0] * rx * cp + m[2] * rx * sp, uy = m[1] * rx * cp + m[3] * rx * sp;
    double vx = -m[0] * ry * sp + m[2] * ry * cp, vy = -m[1] * ry * sp + m[3] * ry * cp;
    double sig = sigma_max(ux, uy, vx, vy);
    if (!isfinite(sig))
        return KIRI_ERR_NUMERIC;
    double step = SVG_PI / 2;
    if (b->tol < sig) {
        double h = 4.0 * asin(sqrt(0.5 * b->tol / sig));
        if (h < step)
            step = h;
    }
    double nd = ceil(fabs(dt) / step);
    if (nd < 1.0)
        nd = 1.0;
    if (nd > (double)(b->max_points - b->total_points) + 1.0)
        return KIRI_ERR_RANGE;
    size_t n = (size_t)nd;
    for (size_t k = 1; k < n; k++) {
        double t = t0 + dt * (double)k / (double)n;
        double ct = cos(t), st_ = sin(t);
        double x = cx + rx * ct * cp - ry * st_ * sp;
        double y = cy + rx * ct * sp + ry * st_ * cp;
        int st = emit_local(b, x, y);
        if (st)
            return st;
    }
    b->lx = ex;
    b->ly = ey;
    return emit_local(b, ex, ey);
}

int svgb_ellipse_arc(svgb *b, double cx, double cy, double rx, double ry, double t0, double dt)
{
    int st = ensure_open(b);
    if (st)
        return st;
    double t1 = t0 + dt;
    return arc_points(b, cx, cy, rx, ry, 0.0, t0, dt, cx + rx * cos(t1), cy + ry * sin(t1));
}

/* Endpoint to centre parameterisation, SVG 1.1 appendix F.6.5-F.6.6, written
 * in coordinates divided by the radii (X = x1'/rx, Y = y1'/ry) so that large
 * radii cannot overflow the squares. */
int svgb_arc(svgb *b, double rx, double ry, double phi, int large, int sweep, double x, double y)
{
    double x1 = b->lx, y1 = b->ly;
    if (x1 == x && y1 == y)
        return KIRI_OK; /* F.6.2: the arc is omitted */
    rx = fabs(rx);
    ry = fabs(ry);
    if (rx == 0.0 || ry == 0.0)
        return svgb_line(b, x, y);
    int st = ensure_open(b);
    if (st)
        return st;
    double ph = fmod(phi, 360.0) * SVG_PI / 180.0;
    double cp = cos(ph), sp = sin(ph);
    double hx = 0.5 * x1 - 0.5 * x, hy = 0.5 * y1 - 0.5 * y;
    double x1p = cp * hx + sp * hy, y1p = -sp * hx + cp * hy;
    double X = x1p / rx, Y = y1p / ry;
    double lam = X * X + Y * Y;
    if (!(lam > 0.0) || !isfinite(lam))
        return svgb_line(b, x, y);
    if (lam > 1.0) {
        double s = sqrt(lam);
        rx *= s, ry *= s, X /= s, Y /= s;
        lam = X * X + Y * Y;
    }
    double q = (1.0 - lam) / lam;
    double coef = sqrt(q > 0.0 ? q : 0.0);
    if (large == sweep)
        coef = -coef;
    double cxp = coef * rx * Y, cyp = -coef * ry * X;
    double cx = cp * cxp - sp * cyp + (0.5 * x1 + 0.5 * x);
    double cy = sp * cxp + cp * cyp + (0.5 * y1 + 0.5 * y);
    double ux = X - coef * Y, uy = Y + coef * X;    /* (x1' - cx')/rx, (y1' - cy')/ry */
    double vx = -X - coef * Y, vy = -Y + coef * X;  /* (-x1' - cx')/rx, (-y1' - cy')/ry */
    double t1 = atan2(uy, ux);
    double dt = atan2(ux * vy - uy * vx, ux * vx + uy * vy);
    if (!sweep && dt > 0.0)
        dt -= 2.0 * SVG_PI;
    else if (sweep && dt < 0.0)
        dt += 2.0 * SVG_PI;
    if (!isfinite(cx) || !isfinite(cy))
        return KIRI_ERR_NUMERIC;
    return arc_points(b, cx, cy, rx, ry, ph, t1, dt, x, y);
}

/* ---- path data -------------------------------------------------------- */

typedef struct pparse {
    const char *s;
    size_t i;
    svgb *b;
    size_t *off;
    char *msg;
    size_t msgsize;
} pparse;

static int pfail(pparse *p, size_t at, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static int pfail(pparse *p, size_t at, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->msg, p->msgsize, fmt, ap);
    va_end(ap);
    *p->off = at;
    return KIRI_ERR_PARSE;
}

/* Describe the character at s[i] for a message. */
static void describe(const char *s, size_t i, char *buf, size_t size)
{
    unsigned char c = (unsigned char)s[i];
    if (c == 0)
        snprintf(buf, size, "end of data");
    else if (c >= 0x20 && c < 0x7f)
        snprintf(buf, size, "'%c'", c);
    else
        snprintf(buf, size, "byte 0x%02x", c);
}

static int pnum(pparse *p, char cmd, double *v)
{
    size_t at = p->i;
    int r = svgp_number(p->s, &p->i, v);
    if (r < 0)
        return pfail(p, at, "number out of range");
    if (r == 0) {
        char what[32];
        describe(p->s, at, what, sizeof what);
        return pfail(p, at, "expected a number after '%c', found %s", cmd, what);
    }
    svgp_skip_comma_wsp(p->s, &p->i);
    return KIRI_OK;
}

static int pflag(pparse *p, int *f)
{
    char c = p->s[p->i];
    if (c != '0' && c != '1') {
        char what[32];
        describe(p->s, p->i, what, sizeof what);
        return pfail(p, p->i, "arc flag must be 0 or 1, found %s", what);
    }
    *f = c == '1';
    p->i++;
    svgp_skip_comma_wsp(p->s, &p->i);
    return KIRI_OK;
}

/* A builder status: NUMERIC (the transform overflowed) and RANGE keep their
 * status but get a message and offset like a parse error. */
static int pcheck(pparse *p, size_t at, int st)
{
    if (st == KIRI_ERR_NUMERIC) {
        pfail(p, at, "coordinate out of range after transform");
        return st;
    }
    if (st == KIRI_ERR_RANGE) {
        pfail(p, at, "more than %zu points: the flattening tolerance is too fine",
              p->b->max_points);
        return st;
    }
    if (st)
        *p->off = at;
    return st;
}

static int is_num_start(char c) { return is_digit(c) || c == '.' || c == '+' || c == '-'; }

/* The state of a path between segments (SVG 1.1, 8.3): the current point,
 * the subpath's start (where Z returns), the last control point (for the
 * smooth S and T, which reflect it), and the command in force with the one
 * before it. Coordinates are local (before the builder's transform). */
typedef struct pstate {
    char cmd;  /* in force: later number groups repeat it; 0 before the first */
    char prev; /* the previous segment's command, upper case */
    double cx, cy, sx, sy, ctlx, ctly;
} pstate;

/* One segment's arguments as read. */
typedef struct pargs {
    double v[7];
    int f1, f2; /* the arc's large-arc and sweep flags */
} pargs;

/* Read a command letter at p->i, or accept a number that repeats the
 * command in force. Z closes the subpath at once (*done = 1: no arguments
 * follow). Rejects an unknown letter, anything before the first M/m, a
 * stray character, and a number after Z. */
static int path_command(pparse *p, pstate *ps, size_t at, int *done)
{
    char c = p->s[p->i];
    *done = 0;
    if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z')) {
        if (!strchr("MmLlHhVvCcSsQqTtAaZz", c))
            return pfail(p, at, "unknown command '%c'", c);
        if (!ps->cmd && c != 'M' && c != 'm')
            return pfail(p, at, "path data must start with a moveto (M or m), found '%c'", c);
        ps->cmd = c;
        p->i++;
        svgp_skip_wsp(p->s, &p->i);
        if (c == 'Z' || c == 'z') {
            int st = pcheck(p, at, svgb_close(p->b));
            if (st)
                return st;
            ps->cx = ps->sx, ps->cy = ps->sy;
            p->b->lx = ps->sx, p->b->ly = ps->sy;
            ps->prev = c;
            *done = 1;
        }
        return KIRI_OK;
    }
    if (!(ps->cmd && is_num_start(c))) {
        char what[32];
        describe(p->s, at, what, sizeof what);
        return pfail(p, at, ps->cmd ? "unexpected %s" : "path data must start with a moveto (M or m), found %s",
                     what);
    }
    if (ps->cmd == 'Z' || ps->cmd == 'z')
        return pfail(p, at, "unexpected number after '%c'", ps->cmd);
    return KIRI_OK;
}

/* Read the numbers (and an arc's flags) of one segment of the command in
 * force. L, H, V and M move the current point here, as offsets from (ox,
 * oy) (the current point for a relative command, else 0); M also starts a
 * subpath and turns the command in force into L or l, since SVG reads the
 * pairs after a moveto as linetos. */
static int path_args(pparse *p, pstate *ps, size_t at, double ox, double oy, pargs *a)
{
    char cmd = ps->cmd;
    double *v = a->v;
    int st = KIRI_OK;
    switch (cmd) {
    case 'M': case 'm':
        if ((st = pnum(p, cmd, &v[0])) || (st = pnum(p, cmd, &v[1])))
            return st;
        ps->cx = ox + v[0], ps->cy = oy + v[1];
        if (!isfinite(ps->cx) || !isfinite(ps->cy))
            return pfail(p, at, "coordinate out of range");
        ps->sx = ps->cx, ps->sy = ps->cy;
        if ((st = pcheck(p, at, svgb_move(p->b, ps->cx, ps->cy))))
            return st;
        ps->cmd = cmd >= 'a' ? 'l' : 'L'; /* later pairs are implicit linetos */
        break;
    case 'L': case 'l':
        if ((st = pnum(p, cmd, &v[0])) || (st = pnum(p, cmd, &v[1])))
            return st;
        ps->cx = ox + v[0], ps->cy = oy + v[1];
        break;
    case 'H': case 'h':
        if ((st = pnum(p, cmd, &v[0])))
            return st;
        ps->cx = ox + v[0];
        break;
    case 'V': case 'v':
        if ((st = pnum(p, cmd, &v[0])))
            return st;
        ps->cy = oy + v[0];
        break;
    case 'C': case 'c':
        for (int k = 0; k < 6; k++)
            if ((st = pnum(p, cmd, &v[k])))
                return st;
        break;
    case 'S': case 's': case 'Q': case 'q':
        for (int k = 0; k < 4; k++)
            if ((st = pnum(p, cmd, &v[k])))
                return st;
        break;
    case 'T': case 't':
        if ((st = pnum(p, cmd, &v[0])) || (st = pnum(p, cmd, &v[1])))
            return st;
        break;
    case 'A': case 'a':
        for (int k = 0; k < 3; k++)
            if ((st = pnum(p, cmd, &v[k])))
                return st;
        if ((st = pflag(p, &a->f1)) || (st = pflag(p, &a->f2)))
            return st;
        if ((st = pnum(p, cmd, &v[3])) || (st = pnum(p, cmd, &v[4])))
            return st;
        break;
    }
    return KIRI_OK;
}

/* Draw the segment whose arguments path_args read, from (px, py), the
 * current point before it, and move the current point to its end. Returns
 * the builder's status (unchecked) or a parse failure for a non-finite
 * coordinate. A moveto arrives here as L (see path_args): its line to its
 * own point is what opens the subpath in the builder. Quadratics are drawn
 * as the cubics they equal (degree elevation); S and T reflect the last
 * control point only after a curve of their own kind. */
static int path_draw(pparse *p, pstate *ps, size_t at, char up, double ox, double oy, const pargs *a)
{
    const double *v = a->v;
    double px = ps->cx, py = ps->cy; /* for L, H, V: already the end point */
    svgb *b = p->b;
    int st = KIRI_OK;
    switch (up) {
    case 'L': case 'H': case 'V':
        if (!isfinite(ps->cx) || !isfinite(ps->cy))
            return pfail(p, at, "coordinate out of range");
        st = svgb_line(b, ps->cx, ps->cy);
        break;
    case 'C': {
        double x1 = ox + v[0], y1 = oy + v[1], x2 = ox + v[2], y2 = oy + v[3];
        ps->cx = ox + v[4], ps->cy = oy + v[5];
        if (!isfinite(x1 + y1 + x2 + y2 + ps->cx + ps->cy))
            return pfail(p, at, "coordinate out of range");
        st = svgb_cubic(b, x1, y1, x2, y2, ps->cx, ps->cy);
        ps->ctlx = x2, ps->ctly = y2;
        break;
    }
    case 'S': {
        double x1 = px, y1 = py;
        if (ps->prev == 'C' || ps->prev == 'S')
            x1 = 2 * px - ps->ctlx, y1 = 2 * py - ps->ctly;
        double x2 = ox + v[0], y2 = oy + v[1];
        ps->cx = ox + v[2], ps->cy = oy + v[3];
        if (!isfinite(x1 + y1 + x2 + y2 + ps->cx + ps->cy))
            return pfail(p, at, "coordinate out of range");
        st = svgb_cubic(b, x1, y1, x2, y2, ps->cx, ps->cy);
        ps->ctlx = x2, ps->ctly = y2;
        break;
    }
    case 'Q': case 'T': {
        double qx, qy, cx, cy;
        if (up == 'Q') {
            qx = ox + v[0], qy = oy + v[1];
            cx = ox + v[2], cy = oy + v[3];
        } else {
            qx = px, qy = py;
            if (ps->prev == 'Q' || ps->prev == 'T')
                qx = 2 * px - ps->ctlx, qy = 2 * py - ps->ctly;
            cx = ox + v[0], cy = oy + v[1];
        }
        ps->cx = cx, ps->cy = cy;
        if (!isfinite(qx + qy + cx + cy))
            return pfail(p, at, "coordinate out of range");
        /* degree elevation: the same curve as a cubic */
        st = svgb_cubic(b, px + 2.0 / 3.0 * (qx - px), py + 2.0 / 3.0 * (qy - py),
                        cx + 2.0 / 3.0 * (qx - cx), cy + 2.0 / 3.0 * (qy - cy), cx, cy);
        ps->ctlx = qx, ps->ctly = qy;
        break;
    }
    case 'A':
        ps->cx = ox + v[3], ps->cy = oy + v[4];
        if (!isfinite(ps->cx) || !isfinite(ps->cy))
            return pfail(p, at, "coordinate out of range");
        st = svgb_arc(b, v[0], v[1], v[2], a->f1, a->f2, ps->cx, ps->cy);
        b->lx = ps->cx, b->ly = ps->cy;
        break;
    }
    return st;
}

int svgp_parse_d(svgb *b, const char *d, size_t *off, char *msg, size_t msgsize)
{
    pparse p = {d, 0, b, off, msg, msgsize};
    pstate ps = {0, 0, 0, 0, 0, 0, 0, 0};
    int st = KIRI_OK;
    svgp_skip_wsp(d, &p.i);
    /* one segment per round: a command letter or a repeated number group */
    while (d[p.i]) {
        size_t at = p.i;
        int done = 0;
        if ((st = path_command(&p, &ps, at, &done)))
            return st;
        if (done)
            continue;
        int rel = ps.cmd >= 'a';
        double ox = rel ? ps.cx : 0, oy = rel ? ps.cy : 0;
        pargs a = {{0}, 0, 0};
        if ((st = path_args(&p, &ps, at, ox, oy, &a)))
            return st;
        char up = (char)(ps.cmd & ~0x20);
        if ((st = pcheck(&p, at, path_draw(&p, &ps, at, up, ox, oy, &a))))
            return st;
        ps.prev = up;
    }
    return pcheck(&p, p.i, svgb_end(b));
}

/* ---- transform lists -------------------------------------------------- */

static const struct {
    const char *name;
    int nmin, nmax, nalt; /* counts allowed: nmin..nmax, and nalt (-1: none) */
} xf_kinds[] = {
    {"matrix", 6, 6, -1}, {"translate", 1, 2, -1}, {"scale", 1, 2, -1},
    {"rotate", 1, 1, 3},  {"skewX", 1, 1, -1},     {"skewY", 1, 1, -1},
};

int svgp_parse_transform(const char *s, double m[6], size_t *off, char *msg, size_t msgsize)
{
    pparse p = {s, 0, NULL, off, msg, msgsize};
    double acc[6] = {1, 0, 0, 1, 0, 0};
    int st = KIRI_OK;
    svgp_skip_wsp(s, &p.i);
    while (s[p.i]) {
        size_t at = p.i;
        int kind = -1;
        for (int k = 0; k < (int)(sizeof xf_kinds / sizeof xf_kinds[0]); k++) {
            size_t len = strlen(xf_kinds[k].name);
            if (!strncmp(s + p.i, xf_kinds[k].name, len)) {
                size_t j = p.i + len;
                svgp_skip_wsp(s, &j);
                if (s[j] == '(') {
                    kind = k;
                    p.i = j + 1;
                    break;
                }
            }
        }
        if (kind < 0) {
            char what[32];
            describe(s, at, what, sizeof what);
            st = pfail(&p, at, "expected matrix, translate, scale, rotate, skewX or skewY, found %s",
                       what);
            goto out;
        }
        svgp_skip_wsp(s, &p.i);
        double v[6];
        int n = 0;
        while (s[p.i] != ')') {
            size_t nat = p.i;
            if (n == 6) {
                st = pfail(&p, nat, "too many numbers in %s()", xf_kinds[kind].name);
                goto out;
            }
            int r = svgp_number(s, &p.i, &v[n]);
            if (r < 0) {
                st = pfail(&p, nat, "number out of range");
                goto out;
            }
            if (r == 0) {
                char what[32];
                describe(s, nat, what, sizeof what);
                st = pfail(&p, nat, "expected a number or ')' in %s(), found %s", xf_kinds[kind].name,
                           what);
                goto out;
            }
            n++;
            svgp_skip_comma_wsp(s, &p.i);
        }
        p.i++;
        if (!((n >= xf_kinds[kind].nmin && n <= xf_kinds[kind].nmax) || n == xf_kinds[kind].nalt)) {
            st = pfail(&p, at, "%s() does not take %d number%s", xf_kinds[kind].name, n,
                       n == 1 ? "" : "s");
            goto out;
        }
        double t[6] = {1, 0, 0, 1, 0, 0};
        switch (kind) {
        case 0:
            memcpy(t, v, sizeof t);
            break;
        case 1:
            t[4] = v[0];
            t[5] = n > 1 ? v[1] : 0.0;
            break;
        case 2:
            t[0] = v[0];
            t[3] = n > 1 ? v[1] : v[0];
            break;
        case 3: {
            double a = fmod(v[0], 360.0) * SVG_PI / 180.0;
            double c = cos(a), sn = sin(a);
            t[0] = c, t[1] = sn, t[2] = -sn, t[3] = c;
            if (n == 3) { /* translate(cx cy) rotate(a) translate(-cx -cy) */
                t[4] = v[1] - c * v[1] + sn * v[2];
                t[5] = v[2] - sn * v[1] - c * v[2];
            }
            break;
        }
        case 4:
            t[2] = tan(fmod(v[0], 360.0) * SVG_PI / 180.0);
            break;
        case 5:
            t[1] = tan(fmod(v[0], 360.0) * SVG_PI / 180.0);
            break;
        }
        affine2_mul(acc, acc, t);
        for (int k = 0; k < 6; k++)
            if (!isfinite(acc[k])) {
                st = pfail(&p, at, "transform out of range");
                goto out;
            }
        svgp_skip_comma_wsp(s, &p.i);
    }
    memcpy(m, acc, sizeof acc);
out:
    return st;
}
