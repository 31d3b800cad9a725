/* vec3.h - the small vector helpers every module shares: 3-vectors as
 * double[3], inline so that they cost nothing in the solver's hot loops. */
#ifndef KIRI_VEC3_H
#define KIRI_VEC3_H

#include <math.h>

static inline double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static inline double norm3(const double *a) { return sqrt(dot3(a, a)); }
static inline int finite3(const double *v) { return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]); }
/* c = a - b */
static inline void sub3(const double *a, const double *b, double *c)
{
    c[0] = a[0] - b[0];
    c[1] = a[1] - b[1];
    c[2] = a[2] - b[2];
}
/* c = a x b (c must not alias a or b) */
static inline void cross3(const double *a, const double *b, double *c)
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}
/* the z of (ax, ay, 0) x (bx, by, 0) */
static inline double cross2(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }

#endif
