/* affine2.h - 2D affine maps in SVG's matrix order a b c d e f:
 * x' = a x + c y + e, y' = b x + d y + f. What patterns, their placement on
 * the rest plane, glue's rest alignment and the layout export share. */
#ifndef KIRI_AFFINE2_H
#define KIRI_AFFINE2_H

#include <math.h>
#include <string.h>

/* out = m p (out may be p). */
static inline void affine2_apply(const double m[6], const double p[2], double out[2])
{
    double x = p[0], y = p[1];
    out[0] = m[0] * x + m[2] * y + m[4];
    out[1] = m[1] * x + m[3] * y + m[5];
}

/* r = a b: b first, then a (r may be a or b). */
static inline void affine2_mul(double r[6], const double a[6], const double b[6])
{
    double t[6];
    t[0] = a[0] * b[0] + a[2] * b[1];
    t[1] = a[1] * b[0] + a[3] * b[1];
    t[2] = a[0] * b[2] + a[2] * b[3];
    t[3] = a[1] * b[2] + a[3] * b[3];
    t[4] = a[0] * b[4] + a[2] * b[5] + a[4];
    t[5] = a[1] * b[4] + a[3] * b[5] + a[5];
    memcpy(r, t, sizeof t);
}

/* r = m's inverse (r may be m); -1 (r untouched) when m is singular or not finite. */
static inline int affine2_invert(const double m[6], double r[6])
{
    double det = m[0] * m[3] - m[1] * m[2];
    if (!(det != 0) || !isfinite(det))
        return -1;
    double t[6] = {m[3] / det, -m[1] / det, -m[2] / det, m[0] / det, 0, 0};
    t[4] = -(t[0] * m[4] + t[2] * m[5]);
    t[5] = -(t[1] * m[4] + t[3] * m[5]);
    memcpy(r, t, sizeof t);
    return 0;
}

#endif
