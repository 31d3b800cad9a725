/* test_solver.c - the projective-dynamics solver: every projection (feasible,
 * idempotent, closest), monotone energy, known answers, extremes, Anderson
 * acceleration, backends, live changes, cancellation, failure injection. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/alloc.h"
#include "solver/solver.h"

#include <SuiteSparse_config.h>
#include "solver/solver_internal.h"
#include "fixtures.h"

#include <math.h>
#ifdef _OPENMP
#include <omp.h>
#endif
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- helpers ---- */

/* The backend the solver tests run under: main runs them once as the
 * defaults are (kiri's backend) and once more with CHOLMOD's, the oracle.
 * A test that names a backend keeps it. */
static pd_backend backend_under_test = PD_SOLVE_AUTO;
static void settings_for_test(pd_settings *s)
{
    pd_settings_default(s);
    s->backend = backend_under_test;
}
#define pd_settings_default settings_for_test


static uint64_t rng_state = 88172645463325252ull;
static double urand(void) { return fixture_urand(&rng_state); }
static double srand1(void) { return 2 * urand() - 1; }

static double dist(const double *a, const double *b, int k)
{
    double s = 0;
    for (int i = 0; i < k; i++)
        s += (a[i] - b[i]) * (a[i] - b[i]);
    return sqrt(s);
}

static double norm(const double *a, int k)
{
    double s = 0;
    for (int i = 0; i < k; i++)
        s += a[i] * a[i];
    return sqrt(s);
}

/* singular values of a 3x2 matrix, descending */
static void sv32(const double g[6], double s[2])
{
    double a = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
    double b = g[0] * g[3] + g[1] * g[4] + g[2] * g[5];
    double c = g[3] * g[3] + g[4] * g[4] + g[5] * g[5];
    double m = 0.5 * (a + c), d = sqrt(0.25 * (a - c) * (a - c) + b * b);
    s[0] = sqrt(m + d);
    s[1] = sqrt(fmax(m - d, 0));
}

/* a random 3x2 matrix with given singular values */
static void rand_g(const double s[2], double g[6])
{
    double u0[3] = {srand1(), srand1(), srand1()}, t[3] = {srand1(), srand1(), srand1()};
    double l = norm(u0, 3);
    for (int k = 0; k < 3; k++)
        u0[k] /= l;
    double p = u0[0] * t[0] + u0[1] * t[1] + u0[2] * t[2];
    double u1[3] = {t[0] - p * u0[0], t[1] - p * u0[1], t[2] - p * u0[2]};
    l = norm(u1, 3);
    for (int k = 0; k < 3; k++)
        u1[k] /= l;
    double th = 6.283185307179586 * urand();
    double v0[2] = {cos(th), sin(th)}, v1[2] = {-sin(th), cos(th)};
    for (int c = 0; c < 2; c++)
        for (int k = 0; k < 3; k++)
            g[3 * c + k] = s[0] * u0[k] * v0[c] + s[1] * u1[k] * v1[c];
}

static void silence(kiri_error *e) { memset(e, 0, sizeof *e); }

/* A flat nx x ny grid at spacing h in the xy plane, cells split on the
 * (i,j)-(i+1,j+1) diagonal. */
typedef struct grid {
    int nx, ny, n;
    double *x;
} grid;

static grid make_grid(int nx, int ny, double h)
{
    grid g = {nx, ny, nx * ny, malloc(3 * (size_t)nx * ny * sizeof(double))};
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            double *p = g.x + 3 * (j * nx + i);
            p[0] = i * h, p[1] = j * h, p[2] = 0;
        }
    return g;
}
#define GV(g, i, j) ((j) * (g).nx + (i))

static void add_grid_edges(pd_solver *pd, const grid *g, double w, double lo, double hi)
{
    for (int j = 0; j < g->ny; j++)
        for (int i = 0; i < g->nx; i++) {
            if (i + 1 < g->nx)
                assert_true(pd_add_edge_strain(pd, GV(*g, i, j), GV(*g, i + 1, j), w, lo, hi, NULL) >= 0);
            if (j + 1 < g->ny)
                assert_true(pd_add_edge_strain(pd, GV(*g, i, j), GV(*g, i, j + 1), w, lo, hi, NULL) >= 0);
            if (i + 1 < g->nx && j + 1 < g->ny)
                assert_true(pd_add_edge_strain(pd, GV(*g, i, j), GV(*g, i + 1, j + 1), w, lo, hi, NULL) >= 0);
        }
}

static void add_grid_bending(pd_solver *pd, const grid *g, double w, double lo, double hi)
{
    int nx = g->nx, ny = g->ny;
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            if (i + 1 < nx && j > 0 && j + 1 < ny)
                assert_true(pd_add_bending(pd, GV(*g, i, j), GV(*g, i + 1, j), GV(*g, i + 1, j + 1),
                                           GV(*g, i, j - 1), w, lo, hi, NULL) >= 0);
            if (j + 1 < ny && i > 0 && i + 1 < nx)
                assert_true(pd_add_bending(pd, GV(*g, i, j), GV(*g, i, j + 1), GV(*g, i + 1, j + 1),
                                           GV(*g, i - 1, j), w, lo, hi, NULL) >= 0);
            if (i + 1 < nx && j + 1 < ny)
                assert_true(pd_add_bending(pd, GV(*g, i, j), GV(*g, i + 1, j + 1), GV(*g, i + 1, j),
                                           GV(*g, i, j + 1), w, lo, hi, NULL) >= 0);
        }
}

static void add_grid_triangles(pd_solver *pd, const grid *g, int area, double w, double lo, double hi)
{
    for (int j = 0; j + 1 < g->ny; j++)
        for (int i = 0; i + 1 < g->nx; i++) {
            int a = GV(*g, i, j), b = GV(*g, i + 1, j), c = GV(*g, i + 1, j + 1), d = GV(*g, i, j + 1);
            if (area) {
                assert_true(pd_add_area(pd, a, b, c, w, lo, hi, NULL) >= 0);
                assert_true(pd_add_area(pd, a, c, d, w, lo, hi, NULL) >= 0);
            } else {
                assert_true(pd_add_triangle_strain(pd, a, b, c, w, lo, hi, NULL) >= 0);
                assert_true(pd_add_triangle_strain(pd, a, c, d, w, lo, hi, NULL) >= 0);
            }
        }
}

static int all_finite(const pd_solver *pd)
{
    const double *x = pd_positions(pd);
    for (int i = 0; i < 3 * pd_count(pd); i++)
        if (!isfinite(x[i]))
            return 0;
    return 1;
}

static pd_settings tight(int accel)
{
    pd_settings s;
    pd_settings_default(&s);
    s.accel = accel;
    s.max_iters = 200000;
    s.tol_x = 1e-13;
    s.tol_e = 1e-15;
    return s;
}

/* ---- projections ---- */

static void test_proj_length(void **state)
{
    (void)state;
    for (int t = 0; t < 2000; t++) {
        double lo = 2 * urand(), hi = lo + 2 * urand();
        if (t % 10 == 0)
            hi = lo; /* [1, 1]-like exact ranges */
        double d[3] = {3 * srand1(), 3 * srand1(), 3 * srand1()}, p[3], q[3];
        pd_proj_length(d, lo, hi, p);
        double l = norm(p, 3);
        assert_true(l >= lo - 1e-12 && l <= hi + 1e-12);
        pd_proj_length(p, lo, hi, q);
        assert_true(dist(p, q, 3) <= 1e-12 * (1 + l));
        double best = dist(d, p, 3);
        for (int k = 0; k < 50; k++) {
            double f[3] = {p[0] + 0.3 * srand1(), p[1] + 0.3 * srand1(), p[2] + 0.3 * srand1()}, ff[3];
            double lf = norm(f, 3), target = lo + (hi - lo) * urand();
            for (int c = 0; c < 3; c++)
                ff[c] = f[c] / lf * target;
            assert_true(dist(d, ff, 3) >= best - 1e-12);
        }
    }
    /* zero input with a positive minimum gets a point at that length */
    double z[3] = {0, 0, 0}, p[3];
    pd_proj_length(z, 1, 2, p);
    assert_true(fabs(norm(p, 3) - 1) < 1e-15);
}

static void test_proj_strain(void **state)
{
    (void)state;
    for (int t = 0; t < 2000; t++) {
        double lo = 1.5 * urand(), hi = lo + urand();
        if (t % 7 == 0)
            hi = lo;
        double s0[2] = {3 * urand(), 3 * urand()};
        if (t % 13 == 0)
            s0[1] = 0; /* collinear */
        if (t % 29 == 0)
            s0[0] = s0[1] = 0;
        double g[6], p[6], q[6], s[2];
        rand_g(s0, g);
        pd_proj_strain(g, lo, hi, p);
        sv32(p, s);
        assert_true(s[0] <= hi + 1e-9 && s[1] >= lo - 1e-9);
        pd_proj_strain(p, lo, hi, q);
        assert_true(dist(p, q, 6) <= 1e-10 * (1 + norm(p, 6)));
        double best = dist(g, p, 6);
        for (int k = 0; k < 40; k++) {
            double fs[2] = {lo + (hi - lo) * urand(), lo + (hi - lo) * urand()}, f[6];
            rand_g(fs, f);
            assert_true(dist(g, f, 6) >= best - 1e-10);
            /* feasible points near the projection */
            double h[6];
            for (int c = 0; c < 6; c++)
                h[c] = p[c] + 0.05 * srand1();
            pd_proj_strain(h, lo, hi, f);
            assert_true(dist(g, f, 6) >= best - 1e-10);
        }
    }
}

static void test_proj_area(void **state)
{
    (void)state;
    for (int t = 0; t < 3000; t++) {
        double lo = 2 * urand(), hi = lo + 2 * urand();
        if (t % 5 == 0)
            hi = lo;
        if (t % 17 == 0)
            lo = hi = 0; /* area to zero */
        double s0[2] = {3 * urand(), 3 * urand()};
        if (t % 11 == 0)
            s0[1] = 0;
        if (t % 19 == 0)
            s0[0] = s0[1] = 1e-3 * urand();
        double g[6], p[6], q[6];
        rand_g(s0, g);
        pd_proj_area(g, lo, hi, p);
        /* the area ratio s0 s1 = |column 0 x column 1| */
        double cr[3] = {p[1] * p[5] - p[2] * p[4], p[2] * p[3] - p[0] * p[5], p[0] * p[4] - p[1] * p[3]};
        double a = norm(cr, 3);
        assert_true(a >= lo - 1e-9 * (1 + lo) && a <= hi + 1e-9 * (1 + hi));
        pd_proj_area(p, lo, hi, q);
        assert_true(dist(p, q, 6) <= 1e-9 * (1 + norm(p, 6)));
        double best = dist(g, p, 6);
        for (int k = 0; k < 60; k++) {
            /* random feasible: singular values on the hyperbolas of the range */
            double target = lo + (hi - lo) * urand(), f[6];
            double t1 = 0.1 + 3 * urand(), fs[2] = {t1, target / t1};
            rand_g(fs, f);
            assert_true(dist(g, f, 6) >= best - 1e-9);
            double h[6];
            for (int c = 0; c < 6; c++)
                h[c] = p[c] + 0.05 * srand1();
            pd_proj_area(h, lo, hi, f);
            assert_true(dist(g, f, 6) >= best - 1e-9);
        }
    }
}

static void rand_unit(double *u)
{
    do {
        u[0] = srand1(), u[1] = srand1(), u[2] = srand1();
    } while (norm(u, 3) < 0.1);
    double l = norm(u, 3);
    u[0] /= l, u[1] /= l, u[2] /= l;
}

static void centre(double *y, int k)
{
    double c[3] = {0, 0, 0};
    for (int i = 0; i < k; i++)
        for (int p = 0; p < 3; p++)
            c[p] += y[3 * i + p] / k;
    for (int i = 0; i < k; i++)
        for (int p = 0; p < 3; p++)
            y[3 * i + p] -= c[p];
}

static void test_proj_plane(void **state)
{
    (void)state;
    double y[30], p[30], q[30], f[30];
    for (int t = 0; t < 1000; t++) {
        int k = 3 + t % 8;
        for (int i = 0; i < 3 * k; i++)
            y[i] = srand1();
        centre(y, k);
        pd_proj_plane(y, k, p);
        /* coplanar: the covariance of p has a zero eigenvalue */
        double c[9] = {0}, val[3], vec[9];
        for (int i = 0; i < k; i++)
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++)
                    c[3 * a + b] += p[3 * i + a] * p[3 * i + b];
        pd_eig3(c, val, vec);
        assert_true(fabs(val[0]) < 1e-12 * (1 + val[2]));
        pd_proj_plane(p, k, q);
        assert_true(dist(p, q, 3 * k) < 1e-10);
        double best = dist(y, p, 3 * k);
        for (int m = 0; m < 30; m++) {
            double nrm[3];
            rand_unit(nrm);
            for (int i = 0; i < k; i++) {
                double d = y[3 * i] * nrm[0] + y[3 * i + 1] * nrm[1] + y[3 * i + 2] * nrm[2];
                for (int a = 0; a < 3; a++)
                    f[3 * i + a] = y[3 * i + a] - d * nrm[a] + 0.01 * srand1() * 0;
            }
            assert_true(dist(y, f, 3 * k) >= best - 1e-12);
        }
    }
}

static void test_proj_quads(void **state)
{
    (void)state;
    double y[12], p[12], q[12], f[12];
    for (int t = 0; t < 3000; t++) {
        for (int i = 0; i < 12; i++)
            y[i] = srand1();
        if (t % 9 == 0) /* planar, nearly a rectangle */
            for (int i = 0; i < 4; i++)
                y[3 * i + 2] = 0.01 * srand1();
        centre(y, 4);
        for (int rect = 0; rect <= 1; rect++) {
            if (rect)
                pd_proj_rectangle(y, p);
            else
                pd_proj_parallelogram(y, p);
            /* a parallelogram: p0 + p2 = p1 + p3; a rectangle also has p1 - p0 orthogonal to p2 - p1 */
            for (int c = 0; c < 3; c++)
                assert_close_at(c, p[c] + p[6 + c] - p[3 + c] - p[9 + c], 0, 1e-12);
            if (rect) {
                double a[3], b[3];
                for (int c = 0; c < 3; c++)
                    a[c] = p[3 + c] - p[c], b[c] = p[6 + c] - p[3 + c];
                assert_true(fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) < 1e-12);
            }
            if (rect)
                pd_proj_rectangle(p, q);
            else
                pd_proj_parallelogram(p, q);
            assert_true(dist(p, q, 12) < 1e-12);
            double best = dist(y, p, 12);
            for (int m = 0; m < 40; m++) {
                double A[3], B[3];
                for (int c = 0; c < 3; c++)
                    A[c] = srand1(), B[c] = srand1();
                if (m % 2) /* near the projection */
                    for (int c = 0; c < 3; c++) {
                        A[c] = 0.5 * (p[6 + c] - p[9 + c]) + 0.05 * srand1();
                        B[c] = 0.5 * (p[6 + c] - p[3 + c]) + 0.05 * srand1();
                    }
                if (rect) {
                    double d = (A[0] * B[0] + A[1] * B[1] + A[2] * B[2]) / (A[0] * A[0] + A[1] * A[1] + A[2] * A[2]);
                    for (int c = 0; c < 3; c++)
                        B[c] -= d * A[c];
                }
                for (int c = 0; c < 3; c++) {
                    f[c] = -A[c] - B[c], f[3 + c] = A[c] - B[c], f[6 + c] = A[c] + B[c], f[9 + c] = -A[c] + B[c];
                }
                assert_true(dist(y, f, 12) >= best - 1e-12);
            }
        }
    }
}

/* ---- the iteration ---- */

typedef struct etrace {
    double e[4096];
    int n;
    int cancel_at;
} etrace;

static int trace_cb(void *d, int it, double energy, double seconds)
{
    (void)seconds;
    etrace *t = d;
    if (t->n < 4096)
        t->e[t->n++] = energy;
    return t->cancel_at > 0 && it >= t->cancel_at;
}

static pd_solver *random_sheet(int nx, int ny, int kinds)
{
    grid g = make_grid(nx, ny, 1);
    for (int i = 0; i < g.n; i++)
        g.x[3 * i + 2] = 0.2 * srand1();
    pd_solver *pd = pd_new(g.n, g.x, NULL);
    assert_non_null(pd);
    add_grid_edges(pd, &g, 0.1 + 3 * urand(), 0.9, 1.1);
    if (kinds & 1)
        add_grid_triangles(pd, &g, 0, 0.1 + 3 * urand(), 0.8, 1.2);
    if (kinds & 2)
        add_grid_triangles(pd, &g, 1, 0.1 + 3 * urand(), 0.7, 1.3);
    if (kinds & 4)
        add_grid_bending(pd, &g, 0.1 + 3 * urand(), 0.5 * urand(), 1 + urand());
    if (kinds & 8)
        for (int j = 0; j + 1 < ny; j += 2)
            for (int i = 0; i + 1 < nx; i += 2) {
                int q[4] = {GV(g, i, j), GV(g, i + 1, j), GV(g, i + 1, j + 1), GV(g, i, j + 1)};
                assert_true(pd_add_rectangle(pd, q, 0.5 + urand(), NULL) >= 0);
                int r[4] = {q[1], q[2], q[3], q[0]};
                assert_true(pd_add_parallelogram(pd, r, 0.2 + urand(), NULL) >= 0);
            }
    if (kinds & 16) {
        int v[12], *perm = malloc((size_t)g.n * sizeof(int));
        for (int k = 0; k < g.n; k++)
            perm[k] = k;
        for (int k = 0; k < 12; k++) {
            int q = k + (int)(urand() * (g.n - k));
            int tmp = perm[k];
            perm[k] = perm[q], perm[q] = tmp;
            v[k] = perm[k];
        }
        free(perm);
        assert_true(pd_add_plane(pd, v, 12, 1 + urand(), NULL) >= 0);
    }
    double t[3] = {g.x[0], g.x[1], g.x[2]};
    assert_true(pd_add_closeness(pd, 0, 100, t, NULL) >= 0);
    int c = g.n - 1;
    double t2[3] = {g.x[3 * c] + 2, g.x[3 * c + 1] - 1, g.x[3 * c + 2] + 1.5};
    assert_true(pd_add_closeness(pd, c, 10, t2, NULL) >= 0);
    free(g.x);
    return pd;
}

static void test_energy_monotone(void **state)
{
    (void)state;
    for (int trial = 0; trial < 24; trial++) {
        pd_solver *pd = random_sheet(5 + trial % 4, 4 + trial % 3, trial + 1);
        /* random start */
        double *x = malloc(3 * (size_t)pd_count(pd) * sizeof(double));
        memcpy(x, pd_positions(pd), 3 * (size_t)pd_count(pd) * sizeof(double));
        for (int i = 0; i < 3 * pd_count(pd); i++)
            x[i] += 0.3 * srand1();
        assert_int_equal(pd_set_positions(pd, x, NULL), KIRI_OK);
        free(x);
        pd_settings s;
        pd_settings_default(&s);
        s.accel = 0;
        s.max_iters = 300;
        s.tol_x = s.tol_e = 0;
        s.backend = (trial % 3 == 0) ? PD_SOLVE_CHOLMOD_SIMPLICIAL : PD_SOLVE_KIRI;
        etrace tr = {.n = 0};
        s.progress = trace_cb;
        s.progress_data = &tr;
        pd_report rep;
        kiri_error err = {0};
        assert_int_equal(pd_solve(pd, &s, &rep, &err), KIRI_OK);
        double prev = rep.energy_start;
        for (int k = 0; k < tr.n; k++) {
            if (!(tr.e[k] <= prev * (1 + 1e-11) + 1e-13))
                fail_msg("trial %d: energy rose at iteration %d: %.17g -> %.17g", trial, k + 1, prev, tr.e[k]);
            prev = tr.e[k];
        }
        assert_true(tr.e[tr.n - 1] < rep.energy_start);
        pd_free(&pd);
    }
}

/* A record that still holds an earlier failure comes back from every
 * succeeding call saying KIRI_OK (error.h's contract). */
static void stale(kiri_error *err)
{
    kiri_fail(err, KIRI_ERR_NUMERIC, "an earlier failure");
}

static void test_error_cleared_on_entry(void **state)
{
    (void)state;
    const double x[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    kiri_error err;
    stale(&err);
    pd_solver *pd = pd_new(3, x, &err);
    assert_non_null(pd);
    assert_int_equal(err.status, KIRI_OK);
    const double t0[3] = {0, 0, 0}, t1[3] = {2, 0, 0};
    const int tri[3] = {0, 1, 2};
    stale(&err);
    assert_true(pd_add_edge_strain(pd, 0, 1, 1, 1, 1, &err) >= 0);
    assert_int_equal(err.status, KIRI_OK);
    stale(&err);
    assert_true(pd_add_triangle_strain(pd, tri[0], tri[1], tri[2], 1, 1, 1, &err) >= 0);
    assert_int_equal(err.status, KIRI_OK);
    stale(&err);
    assert_true(pd_add_closeness(pd, 0, 10, t0, &err) >= 0);
    assert_int_equal(err.status, KIRI_OK);
    stale(&err);
    pd_id h = pd_add_closeness(pd, 1, 2, t1, &err);
    assert_true(h >= 0);
    assert_int_equal(err.status, KIRI_OK);
    stale(&err);
    assert_int_equal(pd_set_weight(pd, h, 3, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    pd_settings s;
    pd_settings_default(&s);
    pd_report rep;
    stale(&err);
    assert_int_equal(pd_prepare(pd, &s, &rep, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    stale(&err);
    assert_int_equal(pd_solve(pd, &s, &rep, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    assert_string_equal(err.message, "");
    pd_free(&pd);
}

static void test_single_edge_handle(void **state)
{
    (void)state;
    const double x[6] = {0, 0, 0, 1, 0, 0};
    pd_solver *pd = pd_new(2, x, NULL);
    assert_non_null(pd);
    double u[3] = {2.0 / 3, 1.0 / 3, -2.0 / 3}, D = 3, wf = 10, wh = 2, we = 1, L = 1;
    double t0[3] = {0, 0, 0}, t1[3] = {D * u[0], D * u[1], D * u[2]};
    assert_true(pd_add_edge_strain(pd, 0, 1, we, 1, 1, NULL) >= 0);
    assert_true(pd_add_closeness(pd, 0, wf, t0, NULL) >= 0);
    pd_id h = pd_add_closeness(pd, 1, wh, t1, NULL);
    assert_true(h >= 0);
    assert_string_equal(pd_constraint_type(h), "closeness");
    for (int accel = 0; accel <= 1; accel++) {
        assert_int_equal(pd_set_positions(pd, x, NULL), KIRI_OK);
        pd_settings s = tight(accel);
        pd_report rep;
        assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
        assert_int_equal(rep.stop, PD_STOP_CONVERGED);
        /* 1D: w_f a = k (b - a - L) = w_h (D - b), k = w_e / L */
        double k = we / L, F = k * (D - L) / (1 + k / wh + k / wf);
        double a = F / wf, b = D - F / wh;
        const double *p = pd_positions(pd);
        for (int c = 0; c < 3; c++) {
            assert_close_at(c, p[c], a * u[c], 1e-9);
            assert_close_at(c, p[3 + c], b * u[c], 1e-9);
        }
        assert_true(fabs(dist(p, p + 3, 3) - (b - a)) < 1e-9);
        assert_int_equal(rep.regularised, 0);
    }
    pd_free(&pd);
}

static void test_closeness_only(void **state)
{
    (void)state;
    int n = 50;
    double x[150], t[150];
    for (int i = 0; i < 150; i++)
        x[i] = srand1(), t[i] = 10 * srand1();
    pd_solver *pd = pd_new(n, x, NULL);
    for (int i = 0; i < n; i++)
        assert_true(pd_add_closeness(pd, i, pow(10, 6 * urand() - 3), t + 3 * i, NULL) >= 0);
    pd_settings s;
    pd_settings_default(&s);
    pd_report rep;
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.stop, PD_STOP_CONVERGED);
    const double *p = pd_positions(pd);
    for (int i = 0; i < 150; i++)
        assert_near_i(p[i], t[i], 1e-13 * (1 + fabs(t[i])), i);
    assert_true(rep.energy < 1e-20);
    assert_true(rep.max_closeness_dist < 1e-12);
    assert_int_equal(rep.regularised, 0);
    pd_free(&pd);
}

/* The largest distance of the points from their best-fit plane. */
static double flatness(const pd_solver *pd)
{
    int n = pd_count(pd);
    const double *x = pd_positions(pd);
    double *y = malloc(3 * (size_t)n * sizeof(double)), *p = malloc(3 * (size_t)n * sizeof(double));
    memcpy(y, x, 3 * (size_t)n * sizeof(double));
    centre(y, n);
    pd_proj_plane(y, n, p);
    double worst = 0;
    for (int i = 0; i < n; i++) {
        double d = dist(y + 3 * i, p + 3 * i, 3);
        if (d > worst)
            worst = d;
    }
    free(y);
    free(p);
    return worst;
}

static pd_solver *curved_strip(int nx, int ny, double scale)
{
    grid g = make_grid(nx, ny, 1);
    double R = 3;
    for (int i = 0; i < g.n; i++) {
        double u = g.x[3 * i], v = g.x[3 * i + 1], th = u / R;
        g.x[3 * i] = scale * R * sin(th);
        g.x[3 * i + 1] = scale * v;
        g.x[3 * i + 2] = scale * R * (1 - cos(th));
    }
    pd_solver *pd = pd_new(g.n, g.x, NULL);
    assert_non_null(pd);
    add_grid_edges(pd, &g, 1, 1, 1);
    add_grid_bending(pd, &g, 1, 0, 0);
    free(g.x);
    return pd;
}

static void test_bending_flattens(void **state)
{
    (void)state;
    pd_solver *pd = curved_strip(12, 3, 1);
    assert_true(flatness(pd) > 0.5);
    pd_settings s = tight(1);
    pd_report rep;
    kiri_error err = {0};
    assert_int_equal(pd_solve(pd, &s, &rep, &err), KIRI_OK);
    assert_int_equal(rep.stop, PD_STOP_CONVERGED);
    /* nothing anchors it: regularised, and the report says so */
    assert_int_equal(rep.regularised, 1);
    assert_int_equal(rep.regularised_components, 1);
    double size = 11 * 1.0;
    assert_true(flatness(pd) < 1e-6 * size);
    assert_true(rep.max_edge_error < 1e-6);
    pd_free(&pd);
}

static void test_hanging_strip(void **state)
{
    (void)state;
    grid g = make_grid(8, 2, 0.125); /* 0.875 long along x, 0.125 wide */
    pd_solver *pd = pd_new(g.n, g.x, NULL);
    add_grid_edges(pd, &g, 100, 1, 1);
    add_grid_bending(pd, &g, 0.01, 1, 1);
    int tri[2 * 7 * 3], nt = 0;
    for (int i = 0; i + 1 < 8; i++) {
        int a = GV(g, i, 0), b = GV(g, i + 1, 0), c = GV(g, i + 1, 1), d = GV(g, i, 1);
        tri[3 * nt] = a, tri[3 * nt + 1] = b, tri[3 * nt + 2] = c, nt++;
        tri[3 * nt] = a, tri[3 * nt + 1] = c, tri[3 * nt + 2] = d, nt++;
    }
    assert_int_equal(pd_masses_from_triangles(pd, tri, nt, 1, NULL), KIRI_OK);
    int fixed[2] = {GV(g, 0, 0), GV(g, 0, 1)};
    for (int k = 0; k < 2; k++)
        assert_true(pd_add_closeness(pd, fixed[k], 1e8, g.x + 3 * fixed[k], NULL) >= 0);
    double grav[3] = {0, 0, -9.81};
    assert_int_equal(pd_set_gravity(pd, grav, NULL), KIRI_OK);
    assert_int_equal(pd_set_mode(pd, PD_DYNAMIC, 1.0 / 50, 0.05, NULL), KIRI_OK);
    pd_settings s;
    pd_settings_default(&s);
    s.max_iters = 60;
    s.tol_x = 1e-10;
    s.tol_e = 1e-12;
    pd_report rep;
    double vmax = 0;
    for (int step = 0; step < 1500; step++) {
        assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
        assert_int_equal(rep.accel, 0);
    }
    const double *v = pd_velocities(pd);
    for (int i = 0; i < g.n; i++)
        vmax = fmax(vmax, norm(v + 3 * i, 3));
    assert_true(vmax < 1e-4); /* at rest */
    const double *x = pd_positions(pd);
    for (int k = 0; k < 2; k++)
        assert_true(dist(x + 3 * fixed[k], g.x + 3 * fixed[k], 3) < 1e-6);
    /* it hangs: the free end below the fixed end by about the strip's length */
    int tip = GV(g, 7, 0);
    assert_true(x[3 * tip + 2] < -0.8);
    assert_true(fabs(x[3 * tip]) < 0.1);
    assert_int_equal(rep.regularised, 0);
    free(g.x);
    pd_free(&pd);
}

/* ---- extremes ---- */

static void test_extreme_weights(void **state)
{
    (void)state;
    grid g = make_grid(6, 6, 1);
    pd_solver *pd = pd_new(g.n, g.x, NULL);
    int k = 0;
    for (int j = 0; j < g.ny; j++)
        for (int i = 0; i + 1 < g.nx; i++, k++)
            assert_true(pd_add_edge_strain(pd, GV(g, i, j), GV(g, i + 1, j), pow(10, -8 + (k % 17)), 1, 1, NULL) >= 0);
    for (int j = 0; j + 1 < g.ny; j++)
        for (int i = 0; i < g.nx; i++, k++)
            assert_true(pd_add_edge_strain(pd, GV(g, i, j), GV(g, i, j + 1), pow(10, 8 - (k % 17)), 1, 1, NULL) >= 0);
    add_grid_triangles(pd, &g, 0, 1e-8, 1, 1);
    assert_true(pd_add_closeness(pd, 0, 1e8, g.x, NULL) >= 0);
    double t[3] = {10, 10, 10};
    assert_true(pd_add_closeness(pd, g.n - 1, 1e-8, t, NULL) >= 0);
    pd_settings s;
    pd_settings_default(&s);
    s.max_iters = 500;
    pd_report rep;
    kiri_error err = {0};
    assert_int_equal(pd_solve(pd, &s, &rep, &err), KIRI_OK);
    assert_true(all_finite(pd));
    assert_true(isfinite(rep.energy));
    assert_true(rep.stop == PD_STOP_CONVERGED || rep.stop == PD_STOP_MAX_ITERS);
    free(g.x);
    pd_free(&pd);
}

/* The same system from a float factor: the energy never rises but once,
 * when the solver notices and goes back to double. */
static void test_float_fallback(void **state)
{
    (void)state;
    for (int scene = 0; scene < 2; scene++) {
        grid g = make_grid(8, 8, 1);
        pd_solver *pd = pd_new(g.n, g.x, NULL);
        int k = 0;
        for (int j = 0; j < g.ny; j++)
            for (int i = 0; i + 1 < g.nx; i++, k++)
                assert_true(pd_add_edge_strain(pd, GV(g, i, j), GV(g, i + 1, j),
                                               scene ? pow(10, -8 + (k % 17)) : 1, 1, 1, NULL) >= 0);
        for (int j = 0; j + 1 < g.ny; j++)
            for (int i = 0; i < g.nx; i++, k++)
                assert_true(pd_add_edge_strain(pd, GV(g, i, j), GV(g, i, j + 1),
                                               scene ? pow(10, 8 - (k % 17)) : 1, 1, 1, NULL) >= 0);
        add_grid_triangles(pd, &g, 0, scene ? 1e-8 : 1, 1, 1);
        assert_true(pd_add_closeness(pd, 0, scene ? 1e8 : 10, g.x, NULL) >= 0);
        double t[3] = {10, 10, 10};
        assert_true(pd_add_closeness(pd, g.n - 1, 1, t, NULL) >= 0);
        pd_settings s;
        pd_settings_default(&s);
        s.accel = 0;
        s.precision = PD_PREC_FLOAT;
        s.max_iters = 300;
        etrace tr = {.n = 0};
        s.progress = trace_cb;
        s.progress_data = &tr;
        pd_report rep;
        assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
        int rises = 0;
        double prev = rep.energy_start;
        for (int q = 0; q < tr.n; q++) {
            assert_true(isfinite(tr.e[q]));
            if (tr.e[q] > prev + 1e-9 * fabs(prev))
                rises++;
            prev = tr.e[q];
        }
        assert_true(rises <= 1);
        if (rises)
            assert_int_equal(rep.precision_fallback, 1);
        if (rep.precision_fallback)
            assert_int_equal(rep.precision, PD_PREC_DOUBLE);
        else
            assert_int_equal(rep.precision, PD_PREC_FLOAT);
        assert_true(all_finite(pd));
        free(g.x);
        pd_free(&pd);
    }
}

static void test_degenerate_rest(void **state)
{
    (void)state;
    /* points 0 and 1 coincide; 0 1 2 has zero area; 2 3 4 is collinear */
    const double x[] = {0, 0, 0, 0, 0, 0, 1, 0, 0, 2, 0, 0, 3, 0, 0, 0, 1, 0};
    pd_solver *pd = pd_new(6, x, NULL);
    assert_true(pd_add_edge_strain(pd, 0, 1, 1, 1, 1, NULL) >= 0);
    assert_true(pd_add_edge_strain(pd, 1, 5, 1, 1, 1, NULL) >= 0);
    assert_true(pd_add_edge_strain(pd, 2, 5, 1, 1, 1, NULL) >= 0);
    assert_true(pd_add_triangle_strain(pd, 0, 1, 2, 1, 1, 1, NULL) >= 0);
    assert_true(pd_add_area(pd, 2, 3, 4, 1, 1, 1, NULL) >= 0);
    assert_true(pd_add_triangle_strain(pd, 2, 4, 5, 1, 1, 1, NULL) >= 0);
    assert_true(pd_add_bending(pd, 2, 3, 4, 5, 1, 1, 1, NULL) >= 0);
    assert_true(pd_add_closeness(pd, 5, 1, x + 15, NULL) >= 0);
    pd_settings s;
    pd_settings_default(&s);
    pd_report rep;
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.degenerate, 4); /* edge 0-1, triangle 0 1 2, area 2 3 4, hinge 2-3 */
    assert_true(all_finite(pd));
    assert_true(isfinite(rep.energy));
    pd_free(&pd);
}

static void test_collinear_current(void **state)
{
    (void)state;
    grid g = make_grid(5, 5, 1);
    pd_solver *pd = pd_new(g.n, g.x, NULL);
    add_grid_edges(pd, &g, 1, 1, 1);
    add_grid_triangles(pd, &g, 0, 1, 1, 1);
    add_grid_triangles(pd, &g, 1, 1, 1, 1);
    add_grid_bending(pd, &g, 1, 1, 1);
    /* start with the whole sheet on a line, and with all points in one place */
    for (int round = 0; round < 2; round++) {
        double *y = malloc(3 * (size_t)g.n * sizeof(double));
        for (int i = 0; i < g.n; i++) {
            y[3 * i] = round ? 0.5 : i * 0.1;
            y[3 * i + 1] = y[3 * i + 2] = 0;
        }
        assert_int_equal(pd_set_positions(pd, y, NULL), KIRI_OK);
        free(y);
        pd_settings s;
        pd_settings_default(&s);
        s.max_iters = 300;
        pd_report rep;
        assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
        assert_true(all_finite(pd));
        assert_true(rep.energy < rep.energy_start);
        assert_int_equal(rep.regularised, 1);
    }
    free(g.x);
    pd_free(&pd);
}

/* The pulled sheet with bending at a scale s. ShapeOp's row scaling gives
 * edge terms the units of a length, closeness terms of an area and bending
 * terms none, so the same problem at scale s has edge weights / s and
 * closeness weights / s^2; then every iterate, and the answer, scale by s. */
static void scaled_sheet(double sc, double *out, pd_report *rep)
{
    int N = 8;
    grid g = make_grid(N, N, sc);
    for (int i = 0; i < g.n; i++)
        g.x[3 * i + 2] = sc * 1e-3 * sin(g.x[3 * i] / sc) * cos(g.x[3 * i + 1] / sc);
    pd_solver *pd = pd_new(g.n, g.x, NULL);
    add_grid_edges(pd, &g, 1 / sc, 1, 1);
    add_grid_bending(pd, &g, 1, 1, 1);
    for (int i = 0; i < N; i++)
        assert_true(pd_add_closeness(pd, GV(g, i, N - 1), 1e3 / (sc * sc), g.x + 3 * GV(g, i, N - 1), NULL) >= 0);
    const double *c = g.x + 3 * GV(g, N - 1, 0);
    double t[3] = {c[0] + 0.3 * N * sc, c[1] - 0.1 * N * sc, c[2] + 0.2 * N * sc};
    assert_true(pd_add_closeness(pd, GV(g, N - 1, 0), 1e2 / (sc * sc), t, NULL) >= 0);
    pd_settings s = tight(1);
    s.tol_x = 1e-12;
    s.tol_e = 1e-14;
    kiri_error err = {0};
    assert_int_equal(pd_solve(pd, &s, rep, &err), KIRI_OK);
    assert_int_equal(rep->stop, PD_STOP_CONVERGED);
    assert_true(all_finite(pd));
    memcpy(out, pd_positions(pd), 3 * (size_t)g.n * sizeof(double));
    free(g.x);
    pd_free(&pd);
}

static void test_scaled_coordinates(void **state)
{
    (void)state;
    static double a[192], b[192], c[192];
    pd_report ra, rb, rc;
    scaled_sheet(1, a, &ra);
    scaled_sheet(1e-6, b, &rb);
    scaled_sheet(1e6, c, &rc);
    for (int i = 0; i < 192; i++) {
        assert_close_at(i, b[i] / 1e-6, a[i], 1e-6);
        assert_close_at(i, c[i] / 1e6, a[i], 1e-6);
    }
    assert_true(fabs(rb.energy - ra.energy) < 1e-9 * ra.energy);
    assert_true(fabs(rc.energy - ra.energy) < 1e-9 * ra.energy);
    assert_int_equal(rb.regularised, 0);
    assert_int_equal(rc.regularised, 0);
}

static void test_single_triangle(void **state)
{
    (void)state;
    const double x[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    pd_solver *pd = pd_new(3, x, NULL);
    assert_true(pd_add_triangle_strain(pd, 0, 1, 2, 1, 1.2, 1.5, NULL) >= 0);
    pd_settings s = tight(1);
    pd_report rep;
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.regularised, 1);
    assert_int_equal(rep.stop, PD_STOP_CONVERGED);
    assert_true(rep.max_violation < 1e-6);
    /* stretched to at least 1.2 in every direction */
    const double *p = pd_positions(pd);
    assert_true(dist(p, p + 3, 3) >= 1.2 - 1e-6);
    assert_true(dist(p, p + 6, 3) >= 1.2 - 1e-6);
    pd_free(&pd);
}

static void test_all_fixed_none_fixed(void **state)
{
    (void)state;
    grid g = make_grid(5, 4, 1);
    /* every point fixed, at targets away from the rest shape */
    pd_solver *pd = pd_new(g.n, g.x, NULL);
    add_grid_edges(pd, &g, 1, 1, 1);
    double *t = malloc(3 * (size_t)g.n * sizeof(double));
    for (int i = 0; i < 3 * g.n; i++)
        t[i] = g.x[i] + 0.1 * srand1();
    for (int i = 0; i < g.n; i++)
        assert_true(pd_add_closeness(pd, i, 1e8, t + 3 * i, NULL) >= 0);
    pd_settings s;
    pd_settings_default(&s);
    pd_report rep;
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.regularised, 0);
    const double *p = pd_positions(pd);
    for (int i = 0; i < 3 * g.n; i++)
        assert_close_at(i, p[i], t[i], 1e-6);
    pd_free(&pd);
    /* nothing fixed: two components, neither anchored; stays at its rest state */
    pd = pd_new(g.n, g.x, NULL);
    for (int i = 0; i + 1 < g.nx; i++) {
        assert_true(pd_add_edge_strain(pd, GV(g, i, 0), GV(g, i + 1, 0), 1, 1, 1, NULL) >= 0);
        assert_true(pd_add_edge_strain(pd, GV(g, i, 2), GV(g, i + 1, 2), 1, 1, 1, NULL) >= 0);
    }
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.regularised, 1);
    /* rows 0 and 2 are two components; rows 1 and 3 are ten lone points */
    assert_int_equal(rep.regularised_components, 2 + 2 * g.nx);
    assert_int_equal(rep.regularised_vertices, g.n);
    assert_true(all_finite(pd));
    assert_true(rep.energy < 1e-20);
    p = pd_positions(pd);
    for (int i = 0; i < 3 * g.n; i++)
        assert_close_at(i, p[i], g.x[i], 1e-12);
    free(t);
    free(g.x);
    pd_free(&pd);
}

static void test_rejects_bad_input(void **state)
{
    (void)state;
    kiri_error err;
    double x[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    x[4] = NAN;
    silence(&err);
    assert_null(pd_new(3, x, &err));
    assert_int_equal(err.status, KIRI_ERR_NUMERIC);
    assert_string_equal(err.message, "point 1 has a non-finite coordinate");
    x[4] = INFINITY;
    silence(&err);
    assert_null(pd_new(3, x, &err));
    assert_int_equal(err.status, KIRI_ERR_NUMERIC);
    silence(&err);
    assert_null(pd_new(0, x, &err));
    assert_int_equal(err.status, KIRI_ERR_INVALID);
    x[4] = 0;
    pd_solver *pd = pd_new(3, x, NULL);
    double bad[9] = {0, 0, 0, 1, 0, 0, 0, -INFINITY, 0};
    silence(&err);
    assert_int_equal(pd_set_positions(pd, bad, &err), KIRI_ERR_NUMERIC);
    assert_string_equal(err.message, "point 2 has a non-finite coordinate");
    silence(&err);
    assert_int_equal(pd_add_edge_strain(pd, 0, 3, 1, 1, 1, &err), KIRI_ERR_INVALID);
    assert_string_equal(err.message, "edge strain: point 3 out of range (0..2)");
    silence(&err);
    assert_int_equal(pd_add_edge_strain(pd, 1, 1, 1, 1, 1, &err), KIRI_ERR_INVALID);
    assert_string_equal(err.message, "edge strain: point 1 appears twice");
    silence(&err);
    assert_int_equal(pd_add_edge_strain(pd, 0, 1, NAN, 1, 1, &err), KIRI_ERR_RANGE);
    assert_string_equal(err.message, "edge strain: weight nan must be finite and >= 0");
    silence(&err);
    assert_int_equal(pd_add_triangle_strain(pd, 0, 1, 2, 1, 2, 1, &err), KIRI_ERR_RANGE);
    assert_string_equal(err.message, "triangle: range [2, 1] must have 0 <= min <= max (max may be inf)");
    double tnan[3] = {0, NAN, 0};
    silence(&err);
    assert_int_equal(pd_add_closeness(pd, 0, 1, tnan, &err), KIRI_ERR_NUMERIC);
    assert_string_equal(err.message, "closeness: target must be finite");
    int pl[3] = {0, 1, 1};
    silence(&err);
    assert_int_equal(pd_add_plane(pd, pl, 3, 1, &err), KIRI_ERR_INVALID);
    silence(&err);
    assert_int_equal(pd_add_plane(pd, pl, 2, 1, &err), KIRI_ERR_INVALID);
    assert_string_equal(err.message, "plane: needs at least 3 points, got 2");
    pd_id e = pd_add_edge_strain(pd, 0, 1, 1, 0.5, INFINITY, NULL);
    assert_true(e >= 0);
    silence(&err);
    assert_int_equal(pd_set_target(pd, e, x, &err), KIRI_ERR_INVALID);
    assert_string_equal(err.message, "a edge constraint has no target");
    silence(&err);
    assert_int_equal(pd_set_weight(pd, 12345, 1, &err), KIRI_ERR_INVALID);
    silence(&err);
    assert_int_equal(pd_set_mode(pd, PD_DYNAMIC, 0, 0, &err), KIRI_ERR_RANGE);
    assert_string_equal(err.message, "time step 0 must be > 0");
    double grav[3] = {0, NAN, 0};
    silence(&err);
    assert_int_equal(pd_set_gravity(pd, grav, &err), KIRI_ERR_NUMERIC);
    pd_free(&pd);
    pd_free(&pd); /* NULL is fine */
}

/* ---- acceleration, backends, live changes ---- */

static pd_solver *pulled_sheet(int N, int bending)
{
    grid g = make_grid(N, N, 1);
    for (int i = 0; i < g.n; i++)
        g.x[3 * i + 2] = 1e-3 * sin(g.x[3 * i]) * cos(g.x[3 * i + 1]);
    pd_solver *pd = pd_new(g.n, g.x, NULL);
    add_grid_edges(pd, &g, 1, 1, 1);
    if (bending)
        add_grid_bending(pd, &g, 1, 1, 1);
    for (int i = 0; i < N; i++)
        assert_true(pd_add_closeness(pd, GV(g, i, N - 1), 1e3, g.x + 3 * GV(g, i, N - 1), NULL) >= 0);
    const double *c = g.x + 3 * GV(g, N - 1, 0);
    double t[3] = {c[0] + 0.3 * N, c[1] - 0.1 * N, c[2] + 0.2 * N};
    assert_true(pd_add_closeness(pd, GV(g, N - 1, 0), 1e2, t, NULL) >= 0);
    free(g.x);
    return pd;
}

static void test_accel_same_answer(void **state)
{
    (void)state;
    for (int scene = 0; scene < 3; scene++) {
        pd_solver *pd = pulled_sheet(scene == 2 ? 12 : 8, scene != 0);
        int n3 = 3 * pd_count(pd);
        double *x0 = malloc((size_t)n3 * sizeof(double)), *xp = malloc((size_t)n3 * sizeof(double));
        memcpy(x0, pd_positions(pd), (size_t)n3 * sizeof(double));
        pd_report rp, ra;
        pd_settings s = tight(0);
        assert_int_equal(pd_solve(pd, &s, &rp, NULL), KIRI_OK);
        assert_int_equal(rp.stop, PD_STOP_CONVERGED);
        memcpy(xp, pd_positions(pd), (size_t)n3 * sizeof(double));
        assert_int_equal(pd_set_positions(pd, x0, NULL), KIRI_OK);
        s = tight(1);
        assert_int_equal(pd_solve(pd, &s, &ra, NULL), KIRI_OK);
        assert_int_equal(ra.stop, PD_STOP_CONVERGED);
        assert_true(ra.accel);
        assert_true(ra.iterations < rp.iterations);
        const double *xa = pd_positions(pd);
        for (int i = 0; i < n3; i++)
            assert_close_at(i, xa[i], xp[i], 1e-6);
        assert_true(fabs(ra.energy - rp.energy) <= 1e-9 * (1 + rp.energy));
        free(x0);
        free(xp);
        pd_free(&pd);
    }
}

/* pd_prepare leaves the solve nothing to allocate (and so nothing to first
 * touch inside its clock or a wall-clock budget): with every allocation
 * failing after it, plain and accelerated solves run, on one thread and two. */
static void test_prepare_then_solve_allocates_nothing(void **state)
{
    (void)state;
    for (int c = 0; c < 4; c++) {
        pd_solver *pd = pulled_sheet(12, c % 2);
        pd_settings s;
        pd_settings_default(&s);
        s.accel = c < 2;
        s.threads = 1 + c % 2;
        s.max_iters = 20;
        s.tol_x = s.tol_e = 0;
        pd_report rep;
        kiri_error err = {0};
        assert_int_equal(pd_prepare(pd, &s, &rep, &err), KIRI_OK);
        assert_true(rep.t_scratch >= 0);
        kiri_alloc_fail_after(0);
        int rc = pd_solve(pd, &s, &rep, &err);
        kiri_alloc_fail_after(-1);
        if (rc != KIRI_OK)
            fail_msg("case %d (accel %d, %d threads): the solve needed memory: %s", c, s.accel, s.threads,
                     err.message);
        assert_int_equal(rep.iterations, 20);
        pd_free(&pd);
    }
}

/* One implicit time step, plain and accelerated: the same positions. */
static void test_accel_dynamic(void **state)
{
    (void)state;
    double xs[2][3 * 24];
    for (int a = 0; a <= 1; a++) {
        grid g = make_grid(6, 4, 0.2);
        pd_solver *pd = pd_new(g.n, g.x, NULL);
        add_grid_edges(pd, &g, 10, 1, 1);
        add_grid_bending(pd, &g, 0.1, 1, 1);
        assert_true(pd_add_closeness(pd, 0, 1e4, g.x, NULL) >= 0);
        double grav[3] = {0, 0, -9.81};
        assert_int_equal(pd_set_gravity(pd, grav, NULL), KIRI_OK);
        assert_int_equal(pd_set_mode(pd, PD_DYNAMIC, 0.05, 0, NULL), KIRI_OK);
        pd_settings s = tight(a);
        pd_report rep;
        for (int step = 0; step < 5; step++) {
            assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
            assert_int_equal(rep.stop, PD_STOP_CONVERGED);
            assert_int_equal(rep.accel, a);
        }
        memcpy(xs[a], pd_positions(pd), sizeof xs[a]);
        free(g.x);
        pd_free(&pd);
    }
    for (int i = 0; i < 3 * 24; i++)
        assert_close_at(i, xs[0][i], xs[1][i], 1e-8);
}

static void test_backends_agree(void **state)
{
    (void)state;
    pd_backend be[4] = {PD_SOLVE_KIRI, PD_SOLVE_KIRI, PD_SOLVE_CHOLMOD_SUPER, PD_SOLVE_CHOLMOD_SIMPLICIAL};
    pd_ordering ord[4] = {PD_ORDER_AMD, PD_ORDER_METIS, PD_ORDER_NESDIS, PD_ORDER_AMD};
    double ref[3 * 100];
    for (int k = 0; k < 5; k++) {
        pd_solver *pd = pulled_sheet(10, 1);
        pd_settings s = tight(1);
        s.backend = be[k % 4];
        s.ordering = ord[k % 4];
        s.threads = k % 2 ? 2 : 1;
        s.precision = k == 4 ? PD_PREC_FLOAT : PD_PREC_DOUBLE;
        if (k == 4)
            s.backend = PD_SOLVE_KIRI;
        pd_report rep;
        kiri_error err = {0};
        assert_int_equal(pd_solve(pd, &s, &rep, &err), KIRI_OK);
        assert_int_equal(rep.stop, PD_STOP_CONVERGED);
        assert_int_equal(rep.backend, s.backend);
        assert_int_equal(rep.precision, s.precision);
        if (k == 0)
            memcpy(ref, pd_positions(pd), sizeof ref);
        else
            for (int i = 0; i < 300; i++)
                assert_close_at(i, pd_positions(pd)[i], ref[i], 1e-6);
        pd_free(&pd);
    }
}

static void test_parallel_solve(void **state)
{
    (void)state;
    /* big enough for subtree tasks: a parallel solve must match the serial one */
    pd_solver *pd = pulled_sheet(60, 1);
    pd_settings s;
    pd_settings_default(&s);
    s.accel = 0;
    s.max_iters = 5;
    s.tol_x = s.tol_e = 0;
    s.threads = 1;
    int n3 = 3 * pd_count(pd);
    double *x0 = malloc((size_t)n3 * sizeof(double)), *x1 = malloc((size_t)n3 * sizeof(double));
    memcpy(x0, pd_positions(pd), (size_t)n3 * sizeof(double));
    pd_report rep;
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    memcpy(x1, pd_positions(pd), (size_t)n3 * sizeof(double));
    for (int T = 2; T <= 4; T++) {
        assert_int_equal(pd_set_positions(pd, x0, NULL), KIRI_OK);
        s.threads = T;
        assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
        assert_true(rep.parallel_tasks >= 2);
        assert_true(rep.parallel_share > 0.5);
        assert_true(rep.nnz_factor >= 100000); /* big enough to run in parallel */
        for (int i = 0; i < n3; i++)
            assert_close_at(i, pd_positions(pd)[i], x1[i], 1e-9);
    }
    /* the float copy of the factor (in place), serial and parallel: the same
     * iterates but for float rounding; then back to double */
    for (int k = 0; k < 3; k++) {
        assert_int_equal(pd_set_positions(pd, x0, NULL), KIRI_OK);
        s.threads = k == 1 ? 2 : 1;
        s.precision = k == 2 ? PD_PREC_DOUBLE : PD_PREC_FLOAT;
        assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
        assert_int_equal(rep.precision, s.precision);
        assert_int_equal(rep.factorized, k == 2); /* float from double in place; back needs a refactor */
        for (int i = 0; i < n3; i++)
            assert_close_at(i, pd_positions(pd)[i], x1[i], k == 2 ? 1e-9 : 1e-4);
    }
    free(x0);
    free(x1);
    pd_free(&pd);
}

/* Solvers in the threads of an enclosing parallel region (their own regions
 * then get one thread): the same answers as alone. */
static void test_nested_threads(void **state)
{
    (void)state;
    static double ref[3 * 3600], got[2][3 * 3600];
    pd_settings s;
    pd_settings_default(&s);
    s.accel = 0;
    s.max_iters = 4;
    s.tol_x = s.tol_e = 0;
    s.threads = 2;
    pd_report rep;
    pd_solver *pd = pulled_sheet(60, 1);
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    memcpy(ref, pd_positions(pd), sizeof ref);
    pd_free(&pd);
    int ok[2] = {0, 0};
#pragma omp parallel num_threads(2)
    {
#ifdef _OPENMP
        int t = omp_get_thread_num();
#else
        int t = 0;
#endif
        if (t < 2) {
            pd_solver *q = pulled_sheet(60, 1);
            pd_report rq;
            ok[t] = pd_solve(q, &s, &rq, NULL) == KIRI_OK;
            memcpy(got[t], pd_positions(q), sizeof got[t]);
            pd_free(&q);
        }
    }
#ifdef _OPENMP
    const int teams = 2;
#else
    const int teams = 1; /* the region is one thread: thread 1 never ran */
    assert_false(ok[1]);
#endif
    for (int t = 0; t < teams; t++) {
        assert_true(ok[t]);
        for (int i = 0; i < 3 * 3600; i++)
            if (!(fabs(got[t][i] - ref[i]) < 1e-9))
                fail_msg("thread %d, coordinate %d: %.17g against %.17g alone", t, i, got[t][i], ref[i]);
    }
}

/* The iteration stores the constraints in the solve's order of the points
 * (each type sorted by its first point): ids given out before still name
 * the same constraints, in changes and in the report. */
static void test_reordered_ids(void **state)
{
    (void)state;
    int N = 30;
    grid g = make_grid(N, N, 1);
    pd_solver *pd = pd_new(g.n, g.x, NULL);
    add_grid_edges(pd, &g, 1, 1, 1);
    for (int i = 0; i < N; i++)
        assert_true(pd_add_closeness(pd, GV(g, i, 0), 1e3, g.x + 3 * GV(g, i, 0), NULL) >= 0);
    /* one edge asked to double: the most violated after a step */
    pd_id e = pd_add_edge_strain(pd, GV(g, 3, 20), GV(g, 4, 20), 1, 2, 2, NULL);
    /* a handle in the middle */
    int hv = GV(g, 17, 11);
    pd_id h = pd_add_closeness(pd, hv, 1e6, g.x + 3 * hv, NULL);
    assert_true(e >= 0 && h >= 0);
    pd_settings s;
    pd_settings_default(&s);
    s.accel = 0;
    s.max_iters = 1;
    s.tol_x = s.tol_e = 0;
    pd_report rep;
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    /* (the storage did move: else this test proves nothing) */
    assert_true(pd->cmap_n[PD_T_EDGE] > 0 && pd->cmap_n[PD_T_CLOSE] > 0);
    assert_int_equal(rep.max_violation_id, e);
    double t[3] = {g.x[3 * hv] + 0.5, g.x[3 * hv + 1] - 0.25, 2};
    assert_int_equal(pd_set_target(pd, h, t, NULL), KIRI_OK);
    assert_int_equal(pd_set_range(pd, e, 1, 1, NULL), KIRI_OK);
    pd_settings_default(&s);
    s.accel = 0;
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_true(dist(pd_positions(pd) + 3 * hv, t, 3) < 1e-3);
    /* the edge's range is back to its rest length: it is no longer the worst */
    assert_true(rep.max_violation_id != e);
    free(g.x);
    pd_free(&pd);
}

/* The report names the hinge that is furthest from its range: a folded
 * hinge beside a flat one, both asked to be flat, every point held. */
static void test_bending_violation_reported(void **state)
{
    (void)state;
    /* hinge h: points 4h..4h+3 at x = 10h; hinge 2 folded 90 degrees */
    double p[5][4][3];
    for (int h = 0; h < 5; h++) {
        double q[4][3] = {{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, h == 2 ? 0 : -1, h == 2 ? 1 : 0}};
        for (int k = 0; k < 4; k++)
            for (int c = 0; c < 3; c++)
                p[h][k][c] = q[k][c] + (c == 0 ? 10 * h : 0);
    }
    pd_solver *pd = pd_new(20, &p[0][0][0], NULL);
    pd_id fold = -1;
    for (int h = 0; h < 5; h++) {
        pd_id id = pd_add_bending(pd, 4 * h, 4 * h + 1, 4 * h + 2, 4 * h + 3, 1e-6, 0, 0, NULL);
        assert_true(id >= 0);
        if (h == 2)
            fold = id;
    }
    for (int i = 0; i < 20; i++)
        assert_true(pd_add_closeness(pd, i, 1e8, &p[i / 4][i % 4][0], NULL) >= 0);
    pd_settings s;
    pd_settings_default(&s);
    s.max_iters = 1;
    s.tol_x = s.tol_e = 0;
    pd_report rep;
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.max_violation_id, fold);
    /* |H| against its length scale: of order one for a right angle */
    assert_true(rep.max_violation > 0.3 && rep.max_violation <= 1 + 1e-9);
    pd_free(&pd);
}

/* A progress callback sees the iterate in the points' order, the same as a
 * solve stopped there (the iteration keeps it in the solve's order). */
typedef struct seen_ctx {
    const pd_solver *pd;
    int at, n3;
    double *x;
} seen_ctx;

static int seen_cb(void *data, int it, double energy, double seconds)
{
    (void)energy, (void)seconds;
    seen_ctx *c = data;
    if (it == c->at)
        memcpy(c->x, pd_positions(c->pd), (size_t)c->n3 * sizeof(double));
    return 0;
}

static void test_progress_positions(void **state)
{
    (void)state;
    for (int accel = 0; accel <= 1; accel++) {
        pd_solver *pd = pulled_sheet(40, 1);
        int n3 = 3 * pd_count(pd);
        double *x0 = malloc((size_t)n3 * sizeof(double)), *mid = malloc((size_t)n3 * sizeof(double));
        double *end = malloc((size_t)n3 * sizeof(double));
        memcpy(x0, pd_positions(pd), (size_t)n3 * sizeof(double));
        pd_settings s;
        pd_settings_default(&s);
        s.accel = accel;
        s.threads = 2;
        s.tol_x = s.tol_e = 0;
        s.max_iters = 12;
        seen_ctx c = {pd, 7, n3, mid};
        s.progress = seen_cb;
        s.progress_data = &c;
        pd_report rep;
        assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
        memcpy(end, pd_positions(pd), (size_t)n3 * sizeof(double));
        /* the same 7 iterations alone */
        assert_int_equal(pd_set_positions(pd, x0, NULL), KIRI_OK);
        s.progress = NULL;
        s.max_iters = 7;
        assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
        assert_memory_equal(pd_positions(pd), mid, (size_t)n3 * sizeof(double));
        /* and on to 12: the callback's reads changed nothing */
        s.max_iters = 5;
        assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
        double worst = 0;
        for (int i = 0; i < n3; i++)
            worst = fmax(worst, fabs(pd_positions(pd)[i] - end[i]));
        /* (a second solve restarts Anderson's history) */
        assert_true(accel ? worst < 1 : worst == 0);
        free(x0), free(mid), free(end);
        pd_free(&pd);
    }
}

static void test_live_changes(void **state)
{
    (void)state;
    pd_solver *pd = pulled_sheet(8, 0);
    pd_settings s = tight(1);
    s.tol_e = 1e-12; /* (1e-15 is the energy's rounding noise) */
    pd_report rep;
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.stop, PD_STOP_CONVERGED);
    assert_int_equal(rep.analysed, 1);
    assert_int_equal(rep.factorized, 1);
    long na = rep.n_analyse, nf = rep.n_factorize;
    /* warm start: nothing changed, converged at once */
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.analysed, 0);
    assert_int_equal(rep.factorized, 0);
    assert_int_equal(rep.stop, PD_STOP_CONVERGED);
    assert_true(rep.iterations <= 2);
    /* a handle target moves: no refactoring */
    pd_id handle = PD_ID(PD_T_CLOSE, 8); /* the corner, added last */
    double t[3] = {12, -2, 3};
    assert_int_equal(pd_set_target(pd, handle, t, NULL), KIRI_OK);
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.factorized, 0);
    assert_int_equal(rep.n_factorize, nf);
    assert_true(dist(pd_positions(pd) + 3 * 7, t, 3) < 2);
    /* a weight changes: numeric refactor, same analysis */
    assert_int_equal(pd_set_weight(pd, handle, 1e4, NULL), KIRI_OK);
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.analysed, 0);
    assert_int_equal(rep.factorized, 1);
    assert_int_equal(rep.n_analyse, na);
    assert_int_equal(rep.n_factorize, nf + 1);
    assert_true(rep.max_closeness_dist < 0.1 + dist(pd_positions(pd) + 3 * 7, t, 3));
    /* a range change needs nothing either */
    assert_int_equal(pd_set_range(pd, PD_ID(PD_T_EDGE, 0), 0.5, 2, NULL), KIRI_OK);
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.factorized, 0);
    /* a new constraint: new analysis */
    assert_true(pd_add_edge_strain(pd, 0, 63, 1, 1, 1, NULL) >= 0);
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.analysed, 1);
    assert_int_equal(rep.n_analyse, na + 1);
    pd_free(&pd);
}

static void test_cancel_and_limits(void **state)
{
    (void)state;
    pd_solver *pd = pulled_sheet(10, 0);
    pd_settings s;
    pd_settings_default(&s);
    atomic_int flag = 1;
    s.cancel = &flag;
    pd_report rep;
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.stop, PD_STOP_CANCELLED);
    assert_int_equal(rep.iterations, 0);
    flag = 0;
    etrace tr = {.n = 0, .cancel_at = 3};
    s.progress = trace_cb;
    s.progress_data = &tr;
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.stop, PD_STOP_CANCELLED);
    assert_int_equal(rep.iterations, 3);
    s.progress = NULL;
    s.cancel = NULL;
    s.max_iters = 7;
    s.tol_x = s.tol_e = 0;
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.stop, PD_STOP_MAX_ITERS);
    assert_int_equal(rep.iterations, 7);
    assert_true(rep.t_local > 0 && rep.t_global > 0 && rep.t_total >= rep.t_local + rep.t_global);
    /* the words kiri solve --help documents (issue 17: they were "iteration limit" ...) */
    assert_string_equal(pd_stop_name(rep.stop), "max_iters");
    assert_string_equal(pd_stop_name(PD_STOP_NONE), "none");
    assert_string_equal(pd_stop_name(PD_STOP_CONVERGED), "converged");
    assert_string_equal(pd_stop_name(PD_STOP_CANCELLED), "cancelled");
    assert_string_equal(pd_stop_name(PD_STOP_ERROR), "error");
    s.max_iters = 100000000;
    s.max_seconds = 0.05;
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.stop, PD_STOP_TIME);
    assert_string_equal(pd_stop_name(rep.stop), "max_seconds");
    pd_free(&pd);
}

static void test_out_of_memory(void **state)
{
    (void)state;
    int ok = 0;
    for (long k = 0; k < 400 && !ok; k++) {
        kiri_error err = {0};
        kiri_alloc_fail_after(k);
        int rc = KIRI_OK;
        pd_solver *pd = NULL;
        grid g = make_grid(4, 4, 1);
        pd = pd_new(g.n, g.x, &err);
        if (!pd) {
            rc = err.status;
        } else {
            for (int i = 0; i + 1 < g.n && rc == KIRI_OK; i++) {
                int r2 = pd_add_edge_strain(pd, i, i + 1, 1, 1, 1, &err);
                if (r2 < 0)
                    rc = r2;
            }
            if (rc == KIRI_OK) {
                int r2 = pd_add_closeness(pd, 0, 1, g.x, &err);
                if (r2 < 0)
                    rc = r2;
            }
            if (rc == KIRI_OK) {
                pd_settings s;
                pd_settings_default(&s);
                s.threads = 2;
                pd_report rep;
                rc = pd_solve(pd, &s, &rep, &err);
                if (rc)
                    assert_int_equal(rep.stop, PD_STOP_ERROR);
            }
        }
        kiri_alloc_fail_after(-1);
        if (rc == KIRI_OK)
            ok = 1;
        else {
            assert_int_equal(rc, KIRI_ERR_NOMEM);
            assert_true(strstr(err.message, "out of memory") != NULL);
        }
        pd_free(&pd);
        free(g.x);
    }
    assert_true(ok);
    assert_int_equal(pd_cholmod_leaked(), 0);
}

/* CHOLMOD's own allocations failing: its error handler fills our record. */
static long ss_budget = -1;
static void *(*ss_malloc)(size_t);
static void *(*ss_calloc)(size_t, size_t);
static void *failing_malloc(size_t n)
{
    if (ss_budget == 0)
        return NULL;
    if (ss_budget > 0)
        ss_budget--;
    return ss_malloc(n);
}
static void *failing_calloc(size_t n, size_t k)
{
    if (ss_budget == 0)
        return NULL;
    if (ss_budget > 0)
        ss_budget--;
    return ss_calloc(n, k);
}

static void test_cholmod_out_of_memory(void **state)
{
    (void)state;
    ss_malloc = SuiteSparse_config.malloc_func;
    ss_calloc = SuiteSparse_config.calloc_func;
    SuiteSparse_config.malloc_func = failing_malloc;
    SuiteSparse_config.calloc_func = failing_calloc;
    int ok = 0, cholmod_msgs = 0;
    for (long k = 0; k < 300 && !ok; k++) {
        pd_solver *pd = pulled_sheet(6, k % 2);
        kiri_error err = {0};
        pd_settings s;
        pd_settings_default(&s);
        s.backend = k % 3 == 2 ? PD_SOLVE_CHOLMOD_SIMPLICIAL : PD_SOLVE_KIRI;
        pd_report rep;
        ss_budget = k;
        int rc = pd_solve(pd, &s, &rep, &err);
        ss_budget = -1;
        if (rc == KIRI_OK) {
            ok = 1;
        } else {
            if (rc != KIRI_ERR_NOMEM || !strstr(err.message, "out of memory"))
                fail_msg("k=%ld: rc %d, message '%s'", k, rc, err.message);
            assert_int_equal(rep.stop, PD_STOP_ERROR);
            if (strstr(err.message, "CHOLMOD out of memory: "))
                cholmod_msgs++;
        }
        pd_free(&pd);
        assert_int_equal(pd_cholmod_leaked(), 0);
    }
    SuiteSparse_config.malloc_func = ss_malloc;
    SuiteSparse_config.calloc_func = ss_calloc;
    assert_true(ok);
    assert_true(cholmod_msgs > 0); /* the handler's own words made it through */
}

static void test_static_forces_and_planes(void **state)
{
    (void)state;
    /* a table top: a plane constraint pulls a wobbly quad grid flat; a force
     * on a free point moves it by f / w against its closeness */
    grid g = make_grid(4, 4, 1);
    for (int i = 0; i < g.n; i++)
        g.x[3 * i + 2] = 0.2 * srand1();
    pd_solver *pd = pd_new(g.n, g.x, NULL);
    int v[16];
    for (int i = 0; i < 16; i++)
        v[i] = i;
    assert_true(pd_add_plane(pd, v, 16, 10, NULL) >= 0);
    for (int i = 0; i < 16; i++)
        assert_true(pd_add_closeness(pd, i, 1e-3, g.x + 3 * i, NULL) >= 0);
    pd_settings s = tight(1);
    pd_report rep;
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_true(flatness(pd) < 1e-3);
    pd_free(&pd);
    const double x1[3] = {0, 0, 0};
    pd = pd_new(1, x1, NULL);
    assert_true(pd_add_closeness(pd, 0, 4, x1, NULL) >= 0);
    double f[3] = {1, 2, 3};
    assert_int_equal(pd_set_force(pd, 0, f, NULL), KIRI_OK);
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    for (int c = 0; c < 3; c++)
        assert_close_at(c, pd_positions(pd)[c], f[c] / 4, 1e-12);
    pd_free(&pd);
    free(g.x);
}

/* ---- numerics at the extremes (issue 17) ---- */

/* A paper-like 11 x 11 grid (edges, triangles, bending), its bottom row
 * fixed and its top row pulled by (0, 3, 2); with sliver, point (1, 1) sits
 * 1e-9 from (0, 1) in the rest shape. */
static pd_solver *paper_grid(int sliver, double edge_w)
{
    grid g = make_grid(11, 11, 1);
    if (sliver)
        g.x[3 * GV(g, 1, 1)] = 1e-9;
    pd_solver *pd = pd_new(g.n, g.x, NULL);
    add_grid_edges(pd, &g, edge_w, 1, 1);
    add_grid_triangles(pd, &g, 0, 1, 1, 1);
    add_grid_bending(pd, &g, 0.05, 1, 1);
    for (int i = 0; i < g.nx; i++) {
        const double *p = g.x + 3 * GV(g, i, 0), *q = g.x + 3 * GV(g, i, g.ny - 1);
        double t[3] = {q[0], q[1] + 3, q[2] + 2};
        assert_true(pd_add_closeness(pd, GV(g, i, 0), 1e3, p, NULL) >= 0);
        assert_true(pd_add_closeness(pd, GV(g, i, g.ny - 1), 1e2, t, NULL) >= 0);
    }
    free(g.x);
    return pd;
}

/* A sliver used to make one huge diagonal entry, the sheet count as
 * unanchored, the regularisation swamp its anchors and the solve stop
 * "converged" at its start energy. */
static void test_sliver_sheet(void **state)
{
    (void)state;
    double e[2];
    for (int sl = 0; sl < 2; sl++) {
        pd_solver *pd = paper_grid(sl, 10);
        pd_settings s;
        pd_settings_default(&s);
        pd_settings_preset(&s, PD_PRESET_NORMAL);
        pd_report rep;
        kiri_error err;
        assert_int_equal(pd_solve(pd, &s, &rep, &err), KIRI_OK);
        assert_int_equal(rep.stop, PD_STOP_CONVERGED);
        assert_int_equal(rep.regularised, 0);
        assert_true(rep.energy < 0.1 * rep.energy_start);
        /* the sliver's edge, its two thin triangles and their hinges */
        if (sl)
            assert_true(rep.degenerate >= 3);
        else
            assert_int_equal(rep.degenerate, 0);
        e[sl] = rep.energy;
        pd_free(&pd);
    }
    assert_true(fabs(e[1] - e[0]) < 0.05 * e[0]);
}

/* Edge weights of 1e10 and 1e12 against anchors of 1e3: a near-rigid
 * sheet. Nothing is regularised, and a solve that says converged has the
 * energy a stiff (1e6) sheet reaches. */
static void test_huge_weights(void **state)
{
    (void)state;
    pd_settings s;
    pd_settings_default(&s);
    pd_settings_preset(&s, PD_PRESET_NORMAL);
    s.max_iters = 3000;
    pd_report rep;
    pd_solver *pd = paper_grid(0, 1e6);
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.stop, PD_STOP_CONVERGED);
    double e_ref = rep.energy;
    pd_free(&pd);
    /* (they used to stop "converged" after 2 iterations at 13000; they
     * creep towards e_ref, as projective dynamics does on stiff sheets) */
    s.max_iters = 300;
    for (double w = 1e10; w <= 1e12; w *= 100) {
        pd = paper_grid(0, w);
        assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
        assert_int_equal(rep.regularised, 0);
        assert_true(all_finite(pd));
        assert_true(rep.energy < rep.energy_start);
        if (rep.stop == PD_STOP_CONVERGED)
            assert_true(fabs(rep.energy - e_ref) < 0.01 * e_ref);
        else
            assert_int_equal(rep.stop, PD_STOP_MAX_ITERS);
        pd_free(&pd);
    }
}

/* A static solve with a net load on a piece nothing holds has no minimum:
 * refused before iterating, naming the piece; balanced forces (which only
 * turn it) and a dynamic step are fine. */
static void test_unbounded_refused(void **state)
{
    (void)state;
    /* two 4 x 4 sheets side by side, not joined; the first fixed along a row */
    grid g = make_grid(8, 4, 1);
    pd_solver *pd = pd_new(g.n, g.x, NULL);
    for (int j = 0; j < g.ny; j++)
        for (int i = 0; i < g.nx; i++) {
            if (i + 1 < g.nx && i != 3)
                assert_true(pd_add_edge_strain(pd, GV(g, i, j), GV(g, i + 1, j), 1, 1, 1, NULL) >= 0);
            if (j + 1 < g.ny)
                assert_true(pd_add_edge_strain(pd, GV(g, i, j), GV(g, i, j + 1), 1, 1, 1, NULL) >= 0);
            if (i + 1 < g.nx && i != 3 && j + 1 < g.ny)
                assert_true(pd_add_edge_strain(pd, GV(g, i, j), GV(g, i + 1, j + 1), 1, 1, 1, NULL) >= 0);
        }
    for (int i = 0; i < 4; i++)
        assert_true(pd_add_closeness(pd, GV(g, i, 0), 1e3, g.x + 3 * GV(g, i, 0), NULL) >= 0);
    pd_settings s;
    pd_settings_default(&s);
    pd_report rep;
    kiri_error err;
    double grav[3] = {0, 0, -9.81};
    assert_int_equal(pd_set_gravity(pd, grav, NULL), KIRI_OK);
    assert_int_equal(pd_solve(pd, &s, &rep, &err), KIRI_ERR_RANGE);
    assert_int_equal(err.status, KIRI_ERR_RANGE);
    assert_int_equal(rep.stop, PD_STOP_ERROR);
    /* the free piece: component 1, its smallest point (4, 0) */
    assert_non_null(strstr(err.message, "component 1 (point 4,"));
    assert_memory_equal(pd_positions(pd), g.x, 3 * (size_t)g.n * sizeof(double)); /* untouched */
    /* a force on one point of the free piece: the same */
    double zero[3] = {0, 0, 0}, f[3] = {1, 0, 0}, mf[3] = {-1, 0, 0};
    assert_int_equal(pd_set_gravity(pd, zero, NULL), KIRI_OK);
    assert_int_equal(pd_set_force(pd, GV(g, 5, 2), f, NULL), KIRI_OK);
    assert_int_equal(pd_solve(pd, &s, &rep, &err), KIRI_ERR_RANGE);
    /* balanced by an opposite force elsewhere on it: bounded, it solves */
    assert_int_equal(pd_set_force(pd, GV(g, 7, 0), mf, NULL), KIRI_OK);
    assert_int_equal(pd_solve(pd, &s, &rep, &err), KIRI_OK);
    assert_int_equal(rep.regularised, 1);
    assert_true(all_finite(pd));
    /* on the held piece a load is fine; dynamic mode has inertia */
    assert_int_equal(pd_set_force(pd, GV(g, 7, 0), zero, NULL), KIRI_OK);
    assert_int_equal(pd_set_force(pd, GV(g, 5, 2), zero, NULL), KIRI_OK);
    assert_int_equal(pd_set_force(pd, GV(g, 1, 3), f, NULL), KIRI_OK);
    assert_int_equal(pd_solve(pd, &s, &rep, &err), KIRI_OK);
    assert_int_equal(pd_set_gravity(pd, grav, NULL), KIRI_OK);
    assert_int_equal(pd_set_mode(pd, PD_DYNAMIC, 0.01, 0.02, NULL), KIRI_OK);
    assert_int_equal(pd_solve(pd, &s, &rep, &err), KIRI_OK);
    assert_true(all_finite(pd));
    free(g.x);
    pd_free(&pd);
}

/* A sheet already at rest under a float factor: its energy is rounding
 * noise, and noise that rises is no reason to fall back to double. */
static void test_float_at_rest(void **state)
{
    (void)state;
    grid g = make_grid(12, 12, 1);
    pd_solver *pd = pd_new(g.n, g.x, NULL);
    add_grid_edges(pd, &g, 1, 1, 1);
    add_grid_triangles(pd, &g, 0, 1, 1, 1);
    add_grid_bending(pd, &g, 1, 1, 1);
    for (int i = 0; i < g.nx; i++)
        assert_true(pd_add_closeness(pd, GV(g, i, 0), 1e3, g.x + 3 * GV(g, i, 0), NULL) >= 0);
    pd_settings s;
    pd_settings_default(&s);
    s.backend = PD_SOLVE_KIRI;
    s.precision = PD_PREC_FLOAT;
    s.accel = 0;
    s.max_iters = 20;
    s.tol_x = s.tol_e = 0;
    pd_report rep;
    assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
    assert_int_equal(rep.precision_fallback, 0);
    assert_int_equal(rep.precision, PD_PREC_FLOAT);
    assert_true(rep.energy < 1e-12);
    free(g.x);
    pd_free(&pd);
}

/* The same problem and thread count give the same bits, run after run:
 * nothing depends on timings (the automatic threads follow sizes only, the
 * reductions add fixed shares in order). Different thread counts agree to
 * rounding. */
static void test_same_bits(void **state)
{
    (void)state;
    pd_solver *pd = pulled_sheet(110, 1);
    int n3 = 3 * pd_count(pd);
    size_t bytes = (size_t)n3 * sizeof(double);
    double *x0 = malloc(bytes), *first = malloc(bytes), *ref = malloc(bytes);
    memcpy(x0, pd_positions(pd), bytes);
    const int threads[] = {0, 2, 1};
    for (int k = 0; k < 3; k++) {
        pd_settings s;
        pd_settings_default(&s);
        s.max_iters = 15;
        s.tol_x = s.tol_e = 0;
        s.threads = threads[k];
        for (int run = 0; run < 3; run++) {
            assert_int_equal(pd_set_positions(pd, x0, NULL), KIRI_OK);
            pd_report rep;
            assert_int_equal(pd_solve(pd, &s, &rep, NULL), KIRI_OK);
            assert_int_equal(rep.iterations, 15);
            if (run == 0)
                memcpy(first, pd_positions(pd), bytes);
            else
                assert_memory_equal(pd_positions(pd), first, bytes);
        }
        if (k == 0)
            memcpy(ref, first, bytes);
        /* (rounding, grown by the acceleration over 15 iterations) */
        for (int i = 0; i < n3; i++)
            assert_close_at(i, first[i], ref[i], 1e-8 * 110);
    }
    free(x0);
    free(first);
    free(ref);
    pd_free(&pd);
}

/* The same scenes, the same iterations, under each backend: the energies
 * agree to a relative 1e-9 (both solve in double; they differ by rounding). */
static void test_backend_energies(void **state)
{
    (void)state;
    const pd_backend be[3] = {PD_SOLVE_KIRI, PD_SOLVE_CHOLMOD_SUPER, PD_SOLVE_CHOLMOD_SIMPLICIAL};
    for (int scene = 0; scene < 4; scene++) {
        double e[3], e0[3];
        for (int b = 0; b < 3; b++) {
            pd_solver *pd = pulled_sheet(scene < 2 ? 12 : 9, scene % 2);
            if (scene == 3)
                assert_int_equal(pd_set_mode(pd, PD_DYNAMIC, 0.05, 0.01, NULL), KIRI_OK);
            pd_settings s;
            pd_settings_default(&s);
            s.backend = be[b];
            s.precision = PD_PREC_DOUBLE;
            s.accel = scene == 2;
            s.max_iters = 40;
            s.tol_x = s.tol_e = 0;
            s.threads = 1 + (scene & 1);
            pd_report rep;
            kiri_error err = {0};
            assert_int_equal(pd_solve(pd, &s, &rep, &err), KIRI_OK);
            assert_int_equal(rep.backend, be[b]);
            e[b] = rep.energy;
            e0[b] = rep.energy_start;
            pd_free(&pd);
        }
        for (int b = 1; b < 3; b++)
            if (!(fabs(e[b] - e[0]) <= 1e-9 * fabs(e[0])) || !(fabs(e0[b] - e0[0]) <= 1e-9 * fabs(e0[0])))
                fail_msg("scene %d, %s: energy %.17g (start %.17g) against kiri's %.17g (%.17g)", scene,
                         pd_backend_name(be[b]), e[b], e0[b], e[0], e0[0]);
    }
}

static int under_kiri(void **state)
{
    (void)state;
    backend_under_test = PD_SOLVE_AUTO;
    return 0;
}

static int under_cholmod(void **state)
{
    (void)state;
    backend_under_test = PD_SOLVE_CHOLMOD_SUPER;
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_error_cleared_on_entry),
        cmocka_unit_test(test_proj_length),
        cmocka_unit_test(test_proj_strain),
        cmocka_unit_test(test_proj_area),
        cmocka_unit_test(test_proj_plane),
        cmocka_unit_test(test_proj_quads),
        cmocka_unit_test(test_energy_monotone),
        cmocka_unit_test(test_single_edge_handle),
        cmocka_unit_test(test_closeness_only),
        cmocka_unit_test(test_bending_flattens),
        cmocka_unit_test(test_hanging_strip),
        cmocka_unit_test(test_extreme_weights),
        cmocka_unit_test(test_float_fallback),
        cmocka_unit_test(test_degenerate_rest),
        cmocka_unit_test(test_collinear_current),
        cmocka_unit_test(test_scaled_coordinates),
        cmocka_unit_test(test_single_triangle),
        cmocka_unit_test(test_all_fixed_none_fixed),
        cmocka_unit_test(test_rejects_bad_input),
        cmocka_unit_test(test_accel_same_answer),
        cmocka_unit_test(test_accel_dynamic),
        cmocka_unit_test(test_backends_agree),
        cmocka_unit_test(test_parallel_solve),
        cmocka_unit_test(test_nested_threads),
        cmocka_unit_test(test_live_changes),
        cmocka_unit_test(test_reordered_ids),
        cmocka_unit_test(test_bending_violation_reported),
        cmocka_unit_test(test_progress_positions),
        cmocka_unit_test(test_cancel_and_limits),
        cmocka_unit_test(test_out_of_memory),
        cmocka_unit_test(test_prepare_then_solve_allocates_nothing),
        cmocka_unit_test(test_cholmod_out_of_memory),
        cmocka_unit_test(test_static_forces_and_planes),
        cmocka_unit_test(test_backend_energies),
        cmocka_unit_test(test_sliver_sheet),
        cmocka_unit_test(test_huge_weights),
        cmocka_unit_test(test_unbounded_refused),
        cmocka_unit_test(test_float_at_rest),
        cmocka_unit_test(test_same_bits),
    };
    /* the tests of the solver's behaviour, again with CHOLMOD's backend */
    const struct CMUnitTest with_cholmod[] = {
        cmocka_unit_test(test_energy_monotone),
        cmocka_unit_test(test_single_edge_handle),
        cmocka_unit_test(test_closeness_only),
        cmocka_unit_test(test_bending_flattens),
        cmocka_unit_test(test_hanging_strip),
        cmocka_unit_test(test_extreme_weights),
        cmocka_unit_test(test_degenerate_rest),
        cmocka_unit_test(test_collinear_current),
        cmocka_unit_test(test_scaled_coordinates),
        cmocka_unit_test(test_single_triangle),
        cmocka_unit_test(test_all_fixed_none_fixed),
        cmocka_unit_test(test_rejects_bad_input),
        cmocka_unit_test(test_accel_same_answer),
        cmocka_unit_test(test_accel_dynamic),
        cmocka_unit_test(test_nested_threads),
        cmocka_unit_test(test_live_changes),
        cmocka_unit_test(test_bending_violation_reported),
        cmocka_unit_test(test_progress_positions),
        cmocka_unit_test(test_cancel_and_limits),
        /* (not test_out_of_memory: Debian 12's cholmod_solve2 on a
         * supernodal factor crashes when its own workspace allocation
         * fails; test_cholmod_out_of_memory covers CHOLMOD's simplicial) */
        cmocka_unit_test(test_static_forces_and_planes),
        cmocka_unit_test(test_sliver_sheet),
        cmocka_unit_test(test_unbounded_refused),
    };
    /* KIRI_TEST_FILTER=pattern runs some (e.g. under valgrind) */
    const char *filter = getenv("KIRI_TEST_FILTER");
    if (filter)
        cmocka_set_test_filter(filter);
    int failed = cmocka_run_group_tests_name("kiri backend", tests, under_kiri, NULL);
    failed += cmocka_run_group_tests_name("cholmod backend", with_cholmod, under_cholmod, under_kiri);
    return failed;
}
