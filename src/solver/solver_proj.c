/* solver_proj.c - the constraint projections (each the exact closest feasible
 * point) and the parallel local step that applies them and builds the residual. */
#include "solver/solver_internal.h"

#include "base/alloc.h"
#include "base/vec3.h"

#include <math.h>
#include <string.h>

static double clampd(double v, double lo, double hi)
{
    if (v < lo)
        v = lo;
    if (v > hi)
        v = hi;
    return v;
}

/* A unit vector orthogonal to the unit vector u. */
static void any_orthogonal(const double *u, double *o)
{
    double e[3] = {0, 0, 0};
    int k = 0;
    if (fabs(u[1]) < fabs(u[k]))
        k = 1;
    if (fabs(u[2]) < fabs(u[k]))
        k = 2;
    e[k] = 1;
    cross3(u, e, o);
    double l = norm3(o);
    o[0] /= l, o[1] /= l, o[2] /= l;
}

void pd_proj_length(const double d[3], double lo, double hi, double out[3])
{
    double l = norm3(d);
    double c = clampd(l, lo, hi);
    if (l > 0) {
        double s = c / l;
        out[0] = d[0] * s, out[1] = d[1] * s, out[2] = d[2] * s;
    } else {
        out[0] = c, out[1] = 0, out[2] = 0;
    }
}

/* Singular value decomposition of a 3x2 matrix g = s0 u0 v0^T + s1 u1 v1^T
 * by one exact Jacobi rotation of its columns; u orthonormal even when g is
 * rank deficient. */
static void svd32(const double g[6], double s[2], double u[6], double v[4])
{
    double a = dot3(g, g), b = dot3(g, g + 3), c = dot3(g + 3, g + 3);
    double th = 0.5 * atan2(2 * b, a - c);
    double cs = cos(th), sn = sin(th);
    v[0] = cs, v[1] = sn;  /* v0 */
    v[2] = -sn, v[3] = cs; /* v1 */
    double w0[3], w1[3];
    for (int k = 0; k < 3; k++) {
        w0[k] = g[k] * cs + g[3 + k] * sn;
        w1[k] = -g[k] * sn + g[3 + k] * cs;
    }
    s[0] = norm3(w0), s[1] = norm3(w1);
    /* Order so that s0 >= s1. */
    if (s[1] > s[0]) {
        double t = s[0];
        s[0] = s[1], s[1] = t;
        for (int k = 0; k < 3; k++) {
            t = w0[k], w0[k] = w1[k], w1[k] = t;
        }
        /* swap v0, v1 and keep a rotation: v0 = old v1, v1 = -old v0 */
        double v0x = v[0], v0y = v[1];
        v[0] = v[2], v[1] = v[3];
        v[2] = -v0x, v[3] = -v0y;
        for (int k = 0; k < 3; k++)
            w1[k] = -w1[k];
    }
    if (s[0] > 0) {
        for (int k = 0; k < 3; k++)
            u[k] = w0[k] / s[0];
    } else {
        u[0] = 1, u[1] = 0, u[2] = 0;
    }
    /* u1: w1 made orthogonal to u0 (exact in theory), or any orthogonal. */
    double p = dot3(w1, u);
    double t[3] = {w1[0] - p * u[0], w1[1] - p * u[1], w1[2] - p * u[2]};
    double lt = norm3(t);
    if (s[1] > 0 && lt > 1e-300 && lt > 1e-12 * s[0]) {
        for (int k = 0; k < 3; k++)
            u[3 + k] = t[k] / lt;
    } else {
        any_orthogonal(u, u + 3);
    }
}

static void svd32_compose(const double s[2], const double u[6], const double v[4], double out[6])
{
    /* out = s0 u0 v0^T + s1 u1 v1^T; column c gets v0[c], v1[c]. */
    for (int c = 0; c < 2; c++)
        for (int k = 0; k < 3; k++)
            out[3 * c + k] = s[0] * u[k] * v[c] + s[1] * u[3 + k] * v[2 + c];
}

void pd_proj_strain(const double g[6], double lo, double hi, double out[6])
{
    double s[2], u[6], v[4];
    svd32(g, s, u, v);
    if (s[0] >= lo && s[0] <= hi && s[1] >= lo && s[1] <= hi) {
        memcpy(out, g, 6 * sizeof *g);
        return;
    }
    s[0] = clampd(s[0], lo, hi);
    s[1] = clampd(s[1], lo, hi);
    svd32_compose(s, u, v, out);
}

/* h(t) = t^4 - a t^3 + b c t - c^2, whose roots are the critical points of
 * the squared distance from (a, b) to (t, c / t). */
static double area_h(double t, double a, double b, double c) { return ((t - a) * t * t) * t + b * c * t - c * c; }
static double area_dh(double t, double a, double b, double c)
{
    return (4 * t - 3 * a) * t * t + b * c;
}

/* f(t) = h(t) (which = 0) or h'(t) (which = 1), with its derivative. */
static double area_fn(int which, double t, double a, double b, double c, double *df)
{
    if (which == 0) {
        *df = area_dh(t, a, b, c);
        return area_h(t, a, b, c);
    }
    *df = 12 * t * t - 6 * a * t;
    return area_dh(t, a, b, c);
}

/* The root of a function monotone on [lo, hi] with a sign change there
 * (increasing when up), by Newton steps kept inside a shrinking bracket. */
static double root_bracketed(int which, double lo, double hi, int up, double a, double b, double c)
{
    double t = 0.5 * (lo + hi);
    for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; it++) {
        double df, f = area_fn(which, t, a, b, c, &df);
        if (f == 0)
            return t;
        if ((f > 0) == (up != 0))
            hi = t;
        else
            lo = t;
        double tn = df != 0 ? t - f / df : 0.5 * (lo + hi);
        if (!(tn > lo && tn < hi))
            tn = 0.5 * (lo + hi);
        t = tn;
    }
    return t;
}

/* The closest point (t, c/t), t > 0, to (a, b) with a >= b >= 0, c > 0. */
static void closest_on_hyperbola(double a, double b, double c, double *t1, double *t2)
{
    /* By symmetry the answer has t >= sqrt(c). h' = 4t^3 - 3at^2 + bc is
     * decreasing on (0, a/2) and increasing after, so h has at most three
     * monotone pieces; search the roots of h in each and keep the nearest. */
    double sc = sqrt(c);
    double lo = sc, hi = sc > a ? sc : a;
    if (hi <= 0)
        hi = 1;
    while (area_h(hi, a, b, c) <= 0)
        hi *= 2;
    double cuts[4];
    int nc = 0;
    cuts[nc++] = lo;
    if (b * c - a * a * a / 4 < 0) {
        /* roots r1 < a/2 < r2 of h'; h' decreasing then increasing */
        double r1 = root_bracketed(1, 0, a / 2, 0, a, b, c);
        double r2_hi = a;
        while (area_dh(r2_hi, a, b, c) < 0)
            r2_hi *= 2;
        double r2 = root_bracketed(1, a / 2, r2_hi, 1, a, b, c);
        if (r1 > lo && r1 < hi)
            cuts[nc++] = r1;
        if (r2 > lo && r2 < hi)
            cuts[nc++] = r2;
    }
    cuts[nc++] = hi;
    double best = INFINITY, bt = sc;
    for (int k = 0; k + 1 < nc; k++) {
        double x0 = cuts[k], x1 = cuts[k + 1];
        double h0 = area_h(x0, a, b, c), h1 = area_h(x1, a, b, c);
        double cand[3];
        int ncand = 0;
        cand[ncand++] = x0;
        cand[ncand++] = x1;
        if ((h0 <= 0) != (h1 <= 0))
            cand[ncand++] = root_bracketed(0, x0, x1, h1 > h0, a, b, c);
        for (int q = 0; q < ncand; q++) {
            double t = cand[q];
            double d = (t - a) * (t - a) + (c / t - b) * (c / t - b);
            if (d < best)
                best = d, bt = t;
        }
    }
    *t1 = bt;
    *t2 = c / bt;
}

void pd_proj_area(const double g[6], double lo, double hi, double out[6])
{
    double s[2], u[6], v[4];
    svd32(g, s, u, v);
    double p = s[0] * s[1];
    if (p >= lo && p <= hi) {
        memcpy(out, g, 6 * sizeof *g);
        return;
    }
    double c = p < lo ? lo : hi;
    if (c <= 0) {
        s[1] = 0;
    } else {
        double t1, t2;
        closest_on_hyperbola(s[0], s[1], c, &t1, &t2);
        s[0] = t1, s[1] = t2;
    }
    svd32_compose(s, u, v, out);
}

void pd_eig3(const double a_in[9], double val[3], double vec[9])
{
    double a[9];
    memcpy(a, a_in, sizeof a);
    for (int k = 0; k < 9; k++)
        vec[k] = (k % 4 == 0) ? 1 : 0;
    for (int sweep = 0; sweep < 50; sweep++) {
        double off = a[1] * a[1] + a[2] * a[2] + a[5] * a[5];
        double diag = a[0] * a[0] + a[4] * a[4] + a[8] * a[8];
        if (off <= 1e-40 * diag || off == 0)
            break;
        for (int p = 0; p < 2; p++)
            for (int q = p + 1; q < 3; q++) {
                double apq = a[3 * p + q];
                if (apq == 0)
                    continue;
                double app = a[4 * p], aqq = a[4 * q];
                double theta = (aqq - app) / (2 * apq);
                double t = (theta >= 0 ? 1 : -1) / (fabs(theta) + sqrt(theta * theta + 1));
                double c = 1 / sqrt(t * t + 1), s = t * c;
                /* A' = J^T A J, J rotation in the (p, q) plane */
                for (int k = 0; k < 3; k++) {
                    double akp = a[3 * k + p], akq = a[3 * k + q];
                    a[3 * k + p] = c * akp - s * akq;
                    a[3 * k + q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; k++) {
                    double apk = a[3 * p + k], aqk = a[3 * q + k];
                    a[3 * p + k] = c * apk - s * aqk;
                    a[3 * q + k] = s * apk + c * aqk;
                }
                for (int k = 0; k < 3; k++) {
                    double vkp = vec[3 * k + p], vkq = vec[3 * k + q];
                    vec[3 * k + p] = c * vkp - s * vkq;
                    vec[3 * k + q] = s * vkp + c * vkq;
                }
            }
    }
    double d[3] = {a[0], a[4], a[8]};
    int idx[3] = {0, 1, 2};
    for (int i = 0; i < 3; i++)
        for (int j = i + 1; j < 3; j++)
            if (d[idx[j]] < d[idx[i]]) {
                int t = idx[i];
                idx[i] = idx[j], idx[j] = t;
            }
    double v2[9];
    for (int c = 0; c < 3; c++) {
        val[c] = d[idx[c]];
        for (int k = 0; k < 3; k++)
            v2[3 * k + c] = vec[3 * k + idx[c]];
    }
    memcpy(vec, v2, sizeof v2);
}

void pd_proj_plane(const double *y, int k, double *out)
{
    double c[9] = {0};
    for (int i = 0; i < k; i++)
        for (int p = 0; p < 3; p++)
            for (int q = 0; q < 3; q++)
                c[3 * p + q] += y[3 * i + p] * y[3 * i + q];
    double val[3], vec[9];
    pd_eig3(c, val, vec);
    double nrm[3] = {vec[0], vec[3], vec[6]}; /* column of the smallest eigenvalue */
    for (int i = 0; i < k; i++) {
        double d = dot3(y + 3 * i, nrm);
        for (int p = 0; p < 3; p++)
            out[3 * i + p] = y[3 * i + p] - d * nrm[p];
    }
}

/* The centred quad with half-diagonal vectors A, B: q0 = -A-B, q1 = A-B,
 * q2 = A+B, q3 = -A+B. For centred input the best unconstrained A, B are
 * alpha = (y1+y2-y0-y3)/4, beta = (y2+y3-y0-y1)/4. */
static void quad_ab(const double y[12], double al[3], double be[3])
{
    for (int p = 0; p < 3; p++) {
        al[p] = 0.25 * (y[3 + p] + y[6 + p] - y[p] - y[9 + p]);
        be[p] = 0.25 * (y[6 + p] + y[9 + p] - y[p] - y[3 + p]);
    }
}

static void quad_out(const double a[3], const double b[3], double out[12])
{
    for (int p = 0; p < 3; p++) {
        out[p] = -a[p] - b[p];
        out[3 + p] = a[p] - b[p];
        out[6 + p] = a[p] + b[p];
        out[9 + p] = -a[p] + b[p];
    }
}

void pd_proj_parallelogram(const double y[12], double out[12])
{
    double a[3], b[3];
    quad_ab(y, a, b);
    quad_out(a, b, out);
}

void pd_proj_rectangle(const double y[12], double out[12])
{
    /* Nearest (A, B) with A . B = 0 to (alpha, beta): in the plane of alpha
     * and beta, u at angle theta = arg(alpha^2 - beta^2) / 2 (as complex
     * numbers), v perpendicular; A = (u.alpha) u, B = (v.beta) v. */
    double al[3], be[3], e1[3], e2[3];
    quad_ab(y, al, be);
    double la = norm3(al), lb = norm3(be);
    if (la == 0 && lb == 0) {
        memset(out, 0, 12 * sizeof *out);
        return;
    }
    const double *f = la >= lb ? al : be;
    double lf = la >= lb ? la : lb;
    for (int p = 0; p < 3; p++)
        e1[p] = f[p] / lf;
    const double *g = la >= lb ? be : al;
    double pg = dot3(g, e1);
    double t[3] = {g[0] - pg * e1[0], g[1] - pg * e1[1], g[2] - pg * e1[2]};
    double lt = norm3(t);
    if (lt > 1e-14 * lf) {
        for (int p = 0; p < 3; p++)
            e2[p] = t[p] / lt;
    } else {
        any_orthogonal(e1, e2);
    }
    double ax = dot3(al, e1), ay = dot3(al, e2), bx = dot3(be, e1), by = dot3(be, e2);
    double zr = ax * ax - ay * ay - bx * bx + by * by;
    double zi = 2 * ax * ay - 2 * bx * by;
    double th = (zr == 0 && zi == 0) ? atan2(ay, ax) : 0.5 * atan2(zi, zr);
    double cs = cos(th), sn = sin(th);
    double u[3], v[3];
    for (int p = 0; p < 3; p++) {
        u[p] = cs * e1[p] + sn * e2[p];
        v[p] = -sn * e1[p] + cs * e2[p];
    }
    double ka = dot3(u, al), kb = dot3(v, be);
    double A[3], B[3];
    for (int p = 0; p < 3; p++) {
        A[p] = ka * u[p];
        B[p] = kb * v[p];
    }
    quad_out(A, B, out);
}

/* ------------------------------------------------------------------------ */
/* The local step. */

/* Per-thread sums, each on its own cache lines (threads update them for
 * every constraint: shared lines cost more than the parallel work). */
typedef struct acc {
    double energy, maxv, maxe, maxc;
    pd_id maxv_id;
    char pad[128 - 4 * sizeof(double) - sizeof(pd_id)];
} acc;

static void note_violation(acc *a, double v, pd_id id)
{
    if (v > a->maxv) {
        a->maxv = v;
        a->maxv_id = id;
    }
}

/* Each kernel reads its constraints' points from hv (hidx, the iteration's
 * order), not from the records. */
static void local_close(const pd_solver *pd, const int32_t *hv, const double *x, double *r, size_t lo,
                        size_t hi, acc *a)
{
    for (size_t c = lo; c < hi; c++) {
        const pd_close *k = &pd->close[c];
        const double *p = x + 3 * (size_t)hv[c];
        double w = k->sw * k->sw;
        double d[3] = {k->t[0] - p[0], k->t[1] - p[1], k->t[2] - p[2]};
        double dd = dot3(d, d);
        a->energy += w * dd;
        double dist = sqrt(dd);
        if (dist > a->maxc)
            a->maxc = dist;
        double *rv = r + 3 * (size_t)hv[c];
        rv[0] += w * d[0], rv[1] += w * d[1], rv[2] += w * d[2];
    }
}

/* The hot loop of the common sheet, in blocks: the gathers of a block are
 * scalar, its projections one vectorised loop over the fields' arrays, then
 * the scatter into r (edges share points, so it stays scalar; an edge's
 * first point is usually the last one's, and its sum is kept in registers
 * until the point changes). The sums stay in registers. */
#define EDGE_BLOCK 32
KIRI_CLONES static void local_edge(const pd_edges *edge, const int32_t *restrict hv, const double *restrict x,
                                 double *restrict r, size_t lo, size_t hi, acc *a)
{
    double energy = 0, maxv = 0;
    size_t arg = SIZE_MAX;
    int cur = -1; /* the point whose sum is held */
    double q0 = 0, q1 = 0, q2 = 0;
    for (size_t c0 = lo; c0 < hi; c0 += EDGE_BLOCK) {
        int nb = hi - c0 < EDGE_BLOCK ? (int)(hi - c0) : EDGE_BLOCK;
        double d0[EDGE_BLOCK], d1[EDGE_BLOCK], d2[EDGE_BLOCK], vio[EDGE_BLOCK];
        const int32_t *restrict v = hv + 2 * c0;
        const double *restrict rest = edge->rest + c0, *restrict sw = edge->sw + c0;
        const double *restrict mn = edge->min + c0, *restrict mx = edge->max + c0;
        for (int k = 0; k < nb; k++) {
            const double *pi = x + 3 * (size_t)v[2 * k], *pj = x + 3 * (size_t)v[2 * k + 1];
            d0[k] = pj[0] - pi[0], d1[k] = pj[1] - pi[1], d2[k] = pj[2] - pi[2];
        }
#pragma omp simd reduction(+ : energy)
        for (int k = 0; k < nb; k++) {
            int on = rest[k] > 0; /* a degenerate edge contributes nothing */
            double inv = 1 / (on ? rest[k] : 1);
            double a0 = d0[k] * inv, a1 = d1[k] * inv, a2 = d2[k] * inv;
            double l = sqrt(a0 * a0 + a1 * a1 + a2 * a2);
            double cl = clampd(l, mn[k], mx[k]);
            double s = cl / (l > 0 ? l : 1) - 1;
            double s0 = l > 0 ? a0 * s : cl, s1 = l > 0 ? a1 * s : 0, s2 = l > 0 ? a2 * s : 0;
            double ww = on ? sw[k] * sw[k] : 0;
            energy += ww * rest[k] * (s0 * s0 + s1 * s1 + s2 * s2);
            vio[k] = on ? fabs(l - cl) : 0;
            d0[k] = ww * s0, d1[k] = ww * s1, d2[k] = ww * s2;
        }
        for (int k = 0; k < nb; k++) {
            if (vio[k] > maxv) {
                maxv = vio[k];
                arg = c0 + (size_t)k;
            }
            double *rj = r + 3 * (size_t)v[2 * k + 1];
            rj[0] += d0[k], rj[1] += d1[k], rj[2] += d2[k];
            if (v[2 * k] != cur) {
                if (cur >= 0) {
                    double *ri = r + 3 * (size_t)cur;
                    ri[0] -= q0, ri[1] -= q1, ri[2] -= q2;
                }
                cur = v[2 * k], q0 = q1 = q2 = 0;
            }
            q0 += d0[k], q1 += d1[k], q2 += d2[k];
        }
    }
    if (cur >= 0) {
        double *ri = r + 3 * (size_t)cur;
        ri[0] -= q0, ri[1] -= q1, ri[2] -= q2;
    }
    a->energy += energy;
    if (maxv > a->maxe)
        a->maxe = maxv;
    if (arg != SIZE_MAX)
        note_violation(a, maxv, PD_ID(PD_T_EDGE, (int)arg));
}

static void local_tri(const pd_tri *arr, int type, const int32_t *hv, const double *x, double *r,
                      size_t lo, size_t hi, acc *a)
{
    for (size_t c = lo; c < hi; c++) {
        const pd_tri *t = &arr[c];
        if (!(t->sa > 0))
            continue;
        const int32_t *v = hv + 3 * c;
        const double *p0 = x + 3 * (size_t)v[0], *p1 = x + 3 * (size_t)v[1], *p2 = x + 3 * (size_t)v[2];
        double e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
        double e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
        double g[6], pr[6];
        for (int k = 0; k < 3; k++) {
            g[k] = e1[k] * t->r[0] + e2[k] * t->r[1];
            g[3 + k] = e1[k] * t->r[2] + e2[k] * t->r[3];
        }
        double viol;
        if (type == PD_T_TRI) {
            pd_proj_strain(g, t->min, t->max, pr);
        } else {
            pd_proj_area(g, t->min, t->max, pr);
        }
        double d[6], dd = 0;
        for (int k = 0; k < 6; k++) {
            d[k] = pr[k] - g[k];
            dd += d[k] * d[k];
        }
        if (type == PD_T_TRI) {
            viol = sqrt(dd);
        } else {
            double cr[3];
            cross3(g, g + 3, cr);
            double ar = norm3(cr);
            viol = fabs(ar - clampd(ar, t->min, t->max));
        }
        note_violation(a, viol, PD_ID(type, (int)c));
        double s2 = t->sw * t->sw * t->sa * t->sa;
        a->energy += s2 * dd;
        double *r0 = r + 3 * (size_t)v[0], *r1 = r + 3 * (size_t)v[1], *r2 = r + 3 * (size_t)v[2];
        for (int k = 0; k < 3; k++) {
            double g1 = s2 * (t->r[0] * d[k] + t->r[2] * d[3 + k]);
            double g2 = s2 * (t->r[1] * d[k] + t->r[3] * d[3 + k]);
            r1[k] += g1;
            r2[k] += g2;
            r0[k] -= g1 + g2;
        }
    }
}

/* Bending, in blocks as the edges: the mean-curvature vectors of a block
 * gathered, their projections onto the lengths [min, max] x rest (or zero
 * when flat at rest, as ShapeOp drives those flat) one vectorised loop,
 * then the scatter, rather than one hinge at a time. */
#define BEND_BLOCK 32
KIRI_CLONES static void local_bend(const pd_solver *pd, const int32_t *restrict hv, const double *restrict x,
                                 double *restrict r, size_t lo, size_t hi, acc *a)
{
    const pd_bend *restrict bend = pd->bend;
    double energy = 0, maxv = 0;
    size_t arg = SIZE_MAX;
    for (size_t c0 = lo; c0 < hi; c0 += BEND_BLOCK) {
        int nb = hi - c0 < BEND_BLOCK ? (int)(hi - c0) : BEND_BLOCK;
        double h0[BEND_BLOCK], h1[BEND_BLOCK], h2[BEND_BLOCK], lo_[BEND_BLOCK], hi_[BEND_BLOCK];
        double s2[BEND_BLOCK], ref[BEND_BLOCK], vio[BEND_BLOCK];
        for (int k = 0; k < nb; k++) {
            const pd_bend *b = &bend[c0 + k];
            const int32_t *v = hv + 4 * (c0 + k);
            double e0 = 0, e1 = 0, e2 = 0;
            for (int q = 0; q < 4; q++) {
                const double *p = x + 3 * (size_t)v[q];
                e0 += b->cw[q] * p[0], e1 += b->cw[q] * p[1], e2 += b->cw[q] * p[2];
            }
            h0[k] = e0, h1[k] = e1, h2[k] = e2;
            int on = b->sc > 0; /* a degenerate hinge contributes nothing */
            double len_scale = on ? 1 / b->sc : 1;
            int flat = b->h0 <= 1e-6 * sqrt(3.0) * len_scale;
            lo_[k] = flat ? 0 : b->min * b->h0, hi_[k] = flat ? 0 : b->max * b->h0;
            s2[k] = on ? b->sw * b->sw * b->sc * b->sc : 0;
            ref[k] = on ? (b->h0 > len_scale ? b->h0 : len_scale) : 0;
        }
#pragma omp simd reduction(+ : energy)
        for (int k = 0; k < nb; k++) {
            double l = sqrt(h0[k] * h0[k] + h1[k] * h1[k] + h2[k] * h2[k]);
            double cl = clampd(l, lo_[k], hi_[k]);
            double sc = l > 0 ? cl / l : 0;
            double d0 = (l > 0 ? h0[k] * sc : cl) - h0[k], d1 = h1[k] * sc - h1[k], d2 = h2[k] * sc - h2[k];
            double dd = d0 * d0 + d1 * d1 + d2 * d2;
            energy += s2[k] * dd;
            vio[k] = ref[k] > 0 ? sqrt(dd) / ref[k] : 0;
            h0[k] = s2[k] * d0, h1[k] = s2[k] * d1, h2[k] = s2[k] * d2;
        }
        for (int k = 0; k < nb; k++) {
            if (vio[k] > maxv) {
                maxv = vio[k];
                arg = c0 + (size_t)k;
            }
            const pd_bend *b = &bend[c0 + k];
            const int32_t *v = hv + 4 * (c0 + k);
            for (int q = 0; q < 4; q++) {
                double *rv = r + 3 * (size_t)v[q], f = b->cw[q];
                rv[0] += f * h0[k], rv[1] += f * h1[k], rv[2] += f * h2[k];
            }
        }
    }
    a->energy += energy;
    if (arg != SIZE_MAX)
        note_violation(a, maxv, PD_ID(PD_T_BEND, (int)arg));
}

/* Rectangle, parallelogram and plane share the centring rows. */
static void local_centred(const int32_t *v, int k, double sw, int type, pd_id id, const double *x,
                          double *r, acc *a, double *buf)
{
    double *y = buf, *pr = buf + 3 * k;
    double cen[3] = {0, 0, 0};
    for (int i = 0; i < k; i++)
        for (int p = 0; p < 3; p++)
            cen[p] += x[3 * (size_t)v[i] + p];
    for (int p = 0; p < 3; p++)
        cen[p] /= k;
    double yy = 0;
    for (int i = 0; i < k; i++)
        for (int p = 0; p < 3; p++) {
            y[3 * i + p] = x[3 * (size_t)v[i] + p] - cen[p];
            yy += y[3 * i + p] * y[3 * i + p];
        }
    if (type == PD_T_RECT)
        pd_proj_rectangle(y, pr);
    else if (type == PD_T_PARA)
        pd_proj_parallelogram(y, pr);
    else
        pd_proj_plane(y, k, pr);
    double w = sw * sw, dd = 0;
    for (int i = 0; i < k; i++) {
        double *rv = r + 3 * (size_t)v[i];
        for (int p = 0; p < 3; p++) {
            double d = pr[3 * i + p] - y[3 * i + p];
            dd += d * d;
            rv[p] += w * d;
        }
    }
    a->energy += w * dd;
    note_violation(a, yy > 0 ? sqrt(dd / yy) : 0, id);
}

typedef struct chunk {
    size_t lo, hi;
} chunk;

static chunk part(size_t n, int t, int nt)
{
    chunk c = {n * (size_t)t / (size_t)nt, n * (size_t)(t + 1) / (size_t)nt};
    return c;
}

/* Constraints lo..hi of one type. */
static void local_span(const pd_solver *pd, int type, size_t lo, size_t hi, const double *x, double *r, acc *a,
                       double *buf)
{
    const int32_t *hv = pd->hidx + pd->hoff[type];
    switch (type) {
    case PD_T_CLOSE: local_close(pd, hv, x, r, lo, hi, a); break;
    case PD_T_EDGE: local_edge(&pd->edge, hv, x, r, lo, hi, a); break;
    case PD_T_TRI: local_tri(pd->tri, PD_T_TRI, hv, x, r, lo, hi, a); break;
    case PD_T_AREA: local_tri(pd->area, PD_T_AREA, hv, x, r, lo, hi, a); break;
    case PD_T_BEND: local_bend(pd, hv, x, r, lo, hi, a); break;
    case PD_T_RECT:
    case PD_T_PARA: {
        const pd_quad *qd = type == PD_T_RECT ? pd->rect : pd->para;
        for (size_t q = lo; q < hi; q++)
            local_centred(hv + 4 * q, 4, qd[q].sw, type, PD_ID(type, (int)q), x, r, a, buf);
        break;
    }
    default:
        for (size_t q = lo; q < hi; q++) {
            const pd_plane *pl = &pd->plane[q];
            local_centred(hv + pl->first, pl->count, pl->sw, PD_T_PLANE, PD_ID(PD_T_PLANE, (int)q), x, r, a,
                          buf);
        }
        break;
    }
}

/* Thread t of nt's constraints: its runs of the solve's split (split), or
 * an even share of each type. */
static void local_range(const pd_solver *pd, const double *x, double *r, int t, int nt, int split, acc *out,
                        double *buf)
{
    acc la = *out, *a = &la; /* on this thread's stack while it works */
    for (int ty = 0; ty < PD_T_COUNT; ty++) {
        if (!pd->cnt[ty])
            continue;
        if (split) {
            const size_t *o = pd->lrun_off + (size_t)t * PD_T_COUNT + ty;
            for (size_t q = o[0]; q < o[1]; q++)
                local_span(pd, ty, pd->lrun[2 * q], pd->lrun[2 * q + 1], x, r, a, buf);
        } else {
            chunk c = part(pd->cnt[ty], t, nt);
            local_span(pd, ty, c.lo, c.hi, x, r, a, buf);
        }
    }
    *out = la;
}

/* A constraint's first point's position in the iteration's order. */
static int first_position(const pd_solver *pd, int type, size_t c)
{
    const int32_t *hv = pd->hidx + pd->hoff[type];
    return type == PD_T_PLANE ? hv[pd->plane[c].first] : hv[(size_t)pd_hot_per[type] * c];
}

void pd_local_split_free(pd_solver *pd)
{
    kiri_free(pd->lrun), pd->lrun = NULL;
    kiri_free(pd->lrun_off), pd->lrun_off = NULL;
    kiri_free(pd->vrun), pd->vrun = NULL;
    pd->vrun_n = 0;
    pd->lsplit_threads = 0;
}

/* Runs of equal owners: constraints of each type by their first point's
 * owner (pass 0 counts, pass 1 writes), then the points. */
static size_t split_runs(const pd_solver *pd, const unsigned char *own, int T, size_t *off, size_t *run)
{
    size_t nr = 0;
    for (int t = 0; t < T; t++)
        for (int ty = 0; ty < PD_T_COUNT; ty++) {
            if (off)
                off[(size_t)t * PD_T_COUNT + ty] = nr;
            for (size_t c = 0; c < pd->cnt[ty];) {
                if (own[first_position(pd, ty, c)] != t) {
                    c++;
                    continue;
                }
                size_t lo = c;
                while (c < pd->cnt[ty] && own[first_position(pd, ty, c)] == t)
                    c++;
                if (run)
                    run[2 * nr] = lo, run[2 * nr + 1] = c;
                nr++;
            }
        }
    if (off)
        off[(size_t)T * PD_T_COUNT] = nr;
    return nr;
}

int pd_local_split_current(const pd_solver *pd, int T)
{
    return pd->lsplit_asked == T && pd->lsplit_hot == pd->hot_builds;
}

int pd_local_split(pd_solver *pd, int T, const unsigned char *own, kiri_error *err)
{
    if (pd_local_split_current(pd, T))
        return KIRI_OK;
    pd_local_split_free(pd);
    pd->lsplit_asked = T;
    pd->lsplit_hot = pd->hot_builds;
    if (T < 2 || T > KIRI_MAX_THREADS || !pd->hidx)
        return KIRI_OK;
    int n = pd->n, rc = KIRI_OK;
    if (!own)
        return KIRI_OK; /* no split solve: an even share of each type */
    size_t nr = split_runs(pd, own, T, NULL, NULL), nv = 0;
    for (int k = 0; k < n; k++)
        nv += k == 0 || own[k] != own[k - 1];
    pd->lrun = kiri_malloc((2 * nr + 1) * sizeof *pd->lrun);
    pd->lrun_off = kiri_malloc(((size_t)T * PD_T_COUNT + 1) * sizeof *pd->lrun_off);
    pd->vrun = kiri_malloc(3 * nv * sizeof *pd->vrun);
    if (!pd->lrun || !pd->lrun_off || !pd->vrun) {
        pd_local_split_free(pd);
        goto nomem;
    }
    split_runs(pd, own, T, pd->lrun_off, pd->lrun);
    /* the points' runs: from, to, owner */
    for (int k = 0; k < n; k++) {
        if (k == 0 || own[k] != own[k - 1]) {
            pd->vrun[3 * pd->vrun_n] = (size_t)k;
            pd->vrun[3 * pd->vrun_n + 2] = own[k];
            pd->vrun_n++;
        }
        pd->vrun[3 * (pd->vrun_n - 1) + 1] = (size_t)k + 1;
    }
    pd->lsplit_threads = T;
    goto done;
nomem:
    pd->lsplit_asked = 0; /* asked again next time */
    rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (local step split)");
done:
    return rc;
}

/* r[lo..hi) += the other threads' buffers there, which are zeroed. */
static void sum_rows(pd_solver *pd, double *r, size_t lo, size_t hi, int nthr)
{
    for (int q = 1; q < nthr; q++) {
        double *b = pd->tbuf + (size_t)(q - 1) * 3 * (size_t)pd->n;
        for (size_t i = lo; i < hi; i++) {
            r[i] += b[i];
            b[i] = 0;
        }
    }
}

int pd_local_threads(const pd_solver *pd, int T)
{
    /* Small systems are not worth the threads. */
    size_t work = pd->cnt[PD_T_EDGE] + 2 * (pd->cnt[PD_T_TRI] + pd->cnt[PD_T_AREA] + pd->cnt[PD_T_BEND]) +
                  4 * (pd->cnt[PD_T_RECT] + pd->cnt[PD_T_PARA]) + pd->plane_v_cnt;
    return work < 20000 || T < 1 ? 1 : T;
}

void pd_local_step(pd_solver *pd, const double *x, double *r, int threads, pd_local_out *out)
{
    size_t n3 = 3 * (size_t)pd->n;
    int nt = pd_local_threads(pd, threads);
    if (nt > pd->tbuf_threads + 1)
        nt = pd->tbuf_threads + 1;
    if (nt > KIRI_MAX_THREADS)
        nt = KIRI_MAX_THREADS;
    acc accs[KIRI_MAX_THREADS];
    for (int t = 0; t < nt; t++)
        memset(&accs[t], 0, sizeof accs[t]), accs[t].maxv_id = -1;
    int used = 1;
#pragma omp parallel num_threads(nt) if (nt > 1)
    {
        /* the team may be smaller than asked (nested, dynamic): split by its size */
        int t, nthr;
        kiri_team(&t, &nthr);
        if (t == 0)
            used = nthr;
        int split = nthr == pd->lsplit_threads && pd->lsplit_hot == pd->hot_builds;
        double *rt = t == 0 ? r : pd->tbuf + (size_t)(t - 1) * n3;
        local_range(pd, x, rt, t, nthr, split, &accs[t], pd->lscratch + (size_t)t * 6 * (size_t)pd->kmax);
#pragma omp barrier
        /* the sums: with the solve's split, of the rows this thread then
         * solves; else of an even share */
        if (nthr > 1 && split) {
            for (size_t v = 0; v < pd->vrun_n; v++)
                if (pd->vrun[3 * v + 2] == (size_t)t)
                    sum_rows(pd, r, 3 * pd->vrun[3 * v], 3 * pd->vrun[3 * v + 1], nthr);
        } else if (nthr > 1) {
            chunk c = part(n3, t, nthr);
            sum_rows(pd, r, c.lo, c.hi, nthr);
        }
    }
    nt = used;
    memset(out, 0, sizeof *out);
    out->max_violation_id = -1;
    for (int t = 0; t < nt; t++) {
        out->energy += accs[t].energy;
        if (accs[t].maxv_id >= 0 && (out->max_violation_id < 0 || accs[t].maxv > out->max_violation)) {
            out->max_violation = accs[t].maxv;
            out->max_violation_id = pd_public_id(pd, accs[t].maxv_id);
        }
        if (accs[t].maxe > out->max_edge_error)
            out->max_edge_error = accs[t].maxe;
        if (accs[t].maxc > out->max_close_dist)
            out->max_close_dist = accs[t].maxc;
    }
}
