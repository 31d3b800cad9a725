/* test_solver_factor.c - the global step's own parts: the geometric nested
 * dissection ordering (a permutation for any input, a small factor on a
 * sheet) and the multifrontal factorization (the same factor as CHOLMOD's,
 * the same solves, failures named). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/alloc.h"
#include "solver/solver.h"
#include "solver/linsolve/linsolve_int.h"
#include "solver/solver_internal.h"
#include "solver/linsolve/solver_order.h"
#include "solver/linsolve/solver_symbolic.h"
#include "fixtures.h"

#include <cholmod.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* In a loop over entries (i, j): a == b exactly, else the test fails
 * naming the entry and both values. */
#define assert_entry_equal(i, j, a, b)                                                                             \
    do {                                                                                                           \
        if (!((a) == (b)))                                                                                         \
            fail_msg("entry (%d, %d): %.17g, expected %.17g", (int)(i), (int)(j), (double)(a), (double)(b));      \
    } while (0)

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static double urand(void) { return fixture_urand(&rng_state); }

/* A symmetric pattern as an upper-triangular CSC with the diagonal. */
typedef struct pattern {
    int n;
    int *p, *i;
    double *x; /* 3n positions */
} pattern;

static int cmp_int(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

/* ne random vertex pairs among n points, as 2 ne ints (pairs may repeat or
 * join a point to itself). */
static int *random_edges(int n, int ne)
{
    int *e = malloc((2 * (size_t)ne + 2) * sizeof(int));
    for (int k = 0; k < 2 * ne; k++)
        e[k] = (int)(urand() * n);
    return e;
}

/* From an edge list (any order, duplicates allowed). */
static pattern from_edges(int n, const int *e, int ne)
{
    pattern g = {n, calloc((size_t)n + 1, sizeof(int)), NULL, calloc(3 * (size_t)n, sizeof(double))};
    int *cnt = calloc((size_t)n, sizeof(int));
    for (int k = 0; k < ne; k++) {
        int a = e[2 * k], b = e[2 * k + 1];
        if (a != b)
            cnt[a > b ? a : b]++;
    }
    for (int j = 0; j < n; j++)
        g.p[j + 1] = g.p[j] + cnt[j] + 1;
    g.i = malloc((size_t)g.p[n] * sizeof(int));
    for (int j = 0; j < n; j++)
        cnt[j] = g.p[j], g.i[cnt[j]++] = j;
    for (int k = 0; k < ne; k++) {
        int a = e[2 * k], b = e[2 * k + 1];
        if (a != b)
            g.i[cnt[a > b ? a : b]++] = a < b ? a : b;
    }
    /* sort each column and drop duplicates in place */
    int q = 0;
    for (int j = 0; j < n; j++) {
        int a = g.p[j], b = g.p[j + 1];
        qsort(g.i + a, (size_t)(b - a), sizeof(int), cmp_int);
        g.p[j] = q;
        for (int t = a; t < b; t++)
            if (t == a || g.i[t] != g.i[t - 1])
                g.i[q++] = g.i[t];
    }
    g.p[n] = q;
    free(cnt);
    return g;
}

/* The comparison sheet's graph: nx x ny points, cells split along (i,j)-(i+1,j+1). */
static pattern grid(int nx, int ny)
{
    int *e = calloc(6 * (size_t)nx * ny, sizeof(int)), ne = 0;
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++) {
            int v = j * nx + i;
            if (i + 1 < nx)
                e[2 * ne] = v, e[2 * ne + 1] = v + 1, ne++;
            if (j + 1 < ny)
                e[2 * ne] = v, e[2 * ne + 1] = v + nx, ne++;
            if (i + 1 < nx && j + 1 < ny)
                e[2 * ne] = v, e[2 * ne + 1] = v + nx + 1, ne++;
        }
    pattern g = from_edges(nx * ny, e, ne);
    for (int j = 0; j < ny; j++)
        for (int i = 0; i < nx; i++)
            g.x[3 * (j * nx + i)] = i, g.x[3 * (j * nx + i) + 1] = j;
    free(e);
    return g;
}

static void pattern_free(pattern *g)
{
    free(g->p);
    free(g->i);
    free(g->x);
}

static void assert_permutation(const int *perm, int n)
{
    char *seen = calloc((size_t)n, 1);
    for (int k = 0; k < n; k++) {
        assert_true(perm[k] >= 0 && perm[k] < n);
        assert_false(seen[perm[k]]);
        seen[perm[k]] = 1;
    }
    free(seen);
}

/* g as CHOLMOD's symmetric pattern (upper triangle), borrowing its arrays. */
static cholmod_sparse as_cholmod(const pattern *g)
{
    cholmod_sparse A = {0};
    A.nrow = A.ncol = (size_t)g->n;
    A.nzmax = (size_t)g->p[g->n];
    A.p = g->p;
    A.i = g->i;
    A.stype = 1;
    A.itype = CHOLMOD_INT;
    A.xtype = CHOLMOD_PATTERN;
    A.dtype = CHOLMOD_DOUBLE;
    A.sorted = 1;
    A.packed = 1;
    return A;
}

/* Nonzeros of the Cholesky factor of g under perm (NULL: CHOLMOD's AMD). */
static double factor_nnz(const pattern *g, const int *perm)
{
    cholmod_common c;
    cholmod_start(&c);
    cholmod_sparse A = as_cholmod(g);
    c.nmethods = 1;
    c.method[0].ordering = perm ? CHOLMOD_GIVEN : CHOLMOD_AMD;
    c.supernodal = CHOLMOD_SIMPLICIAL;
    cholmod_factor *L = cholmod_analyze_p(&A, (int *)perm, NULL, 0, &c);
    assert_non_null(L);
    double lnz = c.lnz;
    cholmod_free_factor(&L, &c);
    cholmod_finish(&c);
    return lnz;
}

/* The geometric ordering of a pattern, through its graph. */
static int order_pattern(const pattern *g, int threads, int *perm)
{
    pd_graph gr;
    int rc = pd_graph_build(g->n, g->p, g->i, &gr, NULL);
    if (rc == KIRI_OK)
        rc = pd_order_geometric(&gr, g->x, threads, perm, NULL);
    pd_graph_free(&gr);
    return rc;
}

static void test_order_sheet_fill(void **state)
{
    (void)state;
    /* a sheet, as laid out, turned in its plane, and tilted out of it */
    for (int pose = 0; pose < 3; pose++) {
        pattern g = grid(60, 45);
        double a = 0.5, ca = cos(a), sa = sin(a);
        for (int v = 0; v < g.n && pose > 0; v++) {
            double *p = g.x + 3 * v, x = p[0], y = p[1];
            p[0] = ca * x - sa * y, p[1] = sa * x + ca * y;
            if (pose == 2)
                p[2] = 0.7 * p[1], p[1] *= 0.7;
        }
        int *perm = malloc((size_t)g.n * sizeof(int));
        assert_int_equal(order_pattern(&g, 2, perm), KIRI_OK);
        assert_permutation(perm, g.n);
        double geo = factor_nnz(&g, perm), amd = factor_nnz(&g, NULL);
        /* Nested dissection matches minimum degree on a grid this size when
         * cut along its lines (1.02x AMD's fill, measured; it wins from a
         * few thousand points on: METIS's 4.03M at N=316 against AMD's
         * 4.75M), and cut at an angle to them its separators zigzag (1.16x
         * turned by 0.5 rad). */
        if (!(geo <= (pose == 0 ? 1.1 : 1.25) * amd))
            fail_msg("pose %d: geometric factor %.0f vs AMD %.0f", pose, geo, amd);
        free(perm);
        pattern_free(&g);
    }
}

/* The halves run on threads above a size: the order must not depend on it. */
static void test_order_deterministic(void **state)
{
    (void)state;
    pattern g = grid(170, 130);
    int *p1 = malloc((size_t)g.n * sizeof(int)), *p2 = malloc((size_t)g.n * sizeof(int));
    for (int round = 0; round < 3; round++) {
        assert_int_equal(order_pattern(&g, 1, p1), KIRI_OK);
        assert_int_equal(order_pattern(&g, 2, p2), KIRI_OK);
        assert_permutation(p1, g.n);
        assert_memory_equal(p1, p2, (size_t)g.n * sizeof(int));
    }
    free(p1);
    free(p2);
    pattern_free(&g);
}

static void test_order_any_input(void **state)
{
    (void)state;
    for (int trial = 0; trial < 40; trial++) {
        int n = 1 + (int)(urand() * 300), ne = (int)(urand() * 3 * n);
        int *e = random_edges(n, ne);
        pattern g = from_edges(n, e, ne);
        /* positions: random, all coincident, on a line, or with ties */
        for (int v = 0; v < n; v++)
            for (int c = 0; c < 3; c++) {
                double r = urand();
                g.x[3 * v + c] = trial % 4 == 0 ? 1.5 : trial % 4 == 1 ? (c == 0 ? v : 0)
                                 : trial % 4 == 2 ? floor(4 * r) : r;
            }
        int *perm = malloc((size_t)n * sizeof(int));
        assert_int_equal(order_pattern(&g, 1 + trial % 2, perm), KIRI_OK);
        assert_permutation(perm, n);
        free(perm);
        free(e);
        pattern_free(&g);
    }
}

/* ---- the symbolic analysis ---- */

/* Its factor's layout is CHOLMOD's, it holds every entry of P A P^T, its
 * supernodes' rows are sorted, and its size is CHOLMOD's to a few percent. */
static void check_symbolic(const pattern *g, const int *perm)
{
    cholmod_common c;
    cholmod_start(&c);
    cholmod_sparse A = as_cholmod(g);
    kiri_error err = {0};
    pd_graph gr;
    assert_int_equal(pd_graph_build(g->n, g->p, g->i, &gr, NULL), KIRI_OK);
    long count0 = (long)c.malloc_count;
    cholmod_factor *L = pd_symbolic(&gr, perm, &c, &err);
    pd_graph_free(&gr);
    if (!L)
        fail_msg("pd_symbolic: %s", err.message);
    int n = g->n, ns = (int)L->nsuper;
    const int *super = L->super, *pi = L->pi, *px = L->px, *Ls = L->s, *P = L->Perm;
    assert_true(L->is_super && L->is_ll);
    assert_int_equal(super[0], 0);
    assert_int_equal(super[ns], n);
    assert_int_equal(pi[0], 0);
    assert_int_equal(px[0], 0);
    assert_permutation(P, n);
    int *iperm = malloc((size_t)n * sizeof(int)), *sup = malloc((size_t)n * sizeof(int));
    for (int k = 0; k < n; k++)
        iperm[P[k]] = k;
    for (int s = 0; s < ns; s++) {
        int nc = super[s + 1] - super[s], nr = pi[s + 1] - pi[s];
        assert_true(nc >= 1 && nr >= nc);
        assert_int_equal(px[s + 1] - px[s], nr * nc);
        for (int r = 0; r < nr; r++) {
            if (r < nc)
                assert_int_equal(Ls[pi[s] + r], super[s] + r);
            else
                assert_true(Ls[pi[s] + r] > Ls[pi[s] + r - 1]);
        }
        for (int j = super[s]; j < super[s + 1]; j++)
            sup[j] = s;
    }
    /* every entry of the permuted matrix is in its column's supernode */
    for (int j = 0; j < n; j++)
        for (int q = g->p[j]; q < g->p[j + 1]; q++) {
            int a = iperm[g->i[q]], b = iperm[j], lo = a < b ? a : b, hi = a < b ? b : a, s = sup[lo], found = 0;
            for (int r = pi[s]; r < pi[s + 1] && !found; r++)
                found = Ls[r] == hi;
            assert_true(found);
        }
    double a = (double)L->xsize, trap = 0; /* the blocks, and their lower trapezoids */
    for (int s = 0; s < ns; s++) {
        double nc = super[s + 1] - super[s], nr = pi[s + 1] - pi[s];
        trap += nr * nc - nc * (nc - 1) / 2;
    }
    cholmod_free_factor(&L, &c);
    assert_int_equal((long)c.malloc_count, count0); /* all of it was in the factor */
    /* the same ordering through CHOLMOD: the same size within the relaxation */
    c.nmethods = 1;
    c.method[0].ordering = CHOLMOD_GIVEN;
    c.supernodal = CHOLMOD_SUPERNODAL;
    cholmod_factor *R = cholmod_analyze_p(&A, (int *)perm, NULL, 0, &c);
    assert_non_null(R);
    double b = R->is_super ? (double)R->xsize : INFINITY;
    cholmod_free_factor(&R, &c);
    /* the exact fill: the supernodes must hold at least that (relaxation
     * only adds zeros), and no more than CHOLMOD's relaxed ones do */
    c.supernodal = CHOLMOD_SIMPLICIAL;
    R = cholmod_analyze_p(&A, (int *)perm, NULL, 0, &c);
    assert_non_null(R);
    double exact = c.lnz;
    cholmod_free_factor(&R, &c);
    if (!(trap >= exact && a <= 1.05 * b + 64))
        fail_msg("n %d: factor of %.0f entries (%.0f lower), exact fill %.0f, CHOLMOD's supernodes %.0f", n, a,
                 trap, exact, b);
    cholmod_finish(&c);
    assert_int_equal(c.malloc_count, 0);
    free(iperm);
    free(sup);
}

static void test_symbolic_structure(void **state)
{
    (void)state;
    pattern g = grid(37, 29);
    int *perm = malloc((size_t)g.n * sizeof(int));
    assert_int_equal(order_pattern(&g, 2, perm), KIRI_OK);
    check_symbolic(&g, perm);
    for (int k = 0; k < g.n; k++) /* the natural order too (banded) */
        perm[k] = k;
    check_symbolic(&g, perm);
    free(perm);
    pattern_free(&g);
    for (int trial = 0; trial < 30; trial++) {
        int n = 1 + (int)(urand() * 250), ne = (int)(urand() * 2.5 * n);
        int *e = random_edges(n, ne);
        pattern h = from_edges(n, e, ne);
        for (int v = 0; v < 3 * n; v++)
            h.x[v] = urand();
        int *p = malloc((size_t)n * sizeof(int));
        if (trial % 2) {
            assert_int_equal(order_pattern(&h, 2, p), KIRI_OK);
        } else {
            for (int k = 0; k < n; k++)
                p[k] = k;
            for (int k = n - 1; k > 0; k--) { /* a random order */
                int q = (int)(urand() * (k + 1)), t = p[k];
                p[k] = p[q], p[q] = t;
            }
        }
        check_symbolic(&h, p);
        free(p);
        free(e);
        pattern_free(&h);
    }
}

/* ---- through the solver: the multifrontal factor against CHOLMOD's ---- */

static pd_solver *sheet(int N, int bending, int anchored)
{
    int n = N * N;
    double *x = calloc(3 * (size_t)n, sizeof(double));
    for (int j = 0; j < N; j++)
        for (int i = 0; i < N; i++) {
            double *p = x + 3 * (j * N + i);
            p[0] = i, p[1] = j, p[2] = 1e-3 * sin(i) * cos(j);
        }
    pd_solver *pd = pd_new(n, x, NULL);
    assert_non_null(pd);
    for (int j = 0; j < N; j++)
        for (int i = 0; i < N; i++) {
            int v = j * N + i;
            if (i + 1 < N)
                assert_true(pd_add_edge_strain(pd, v, v + 1, 1 + urand(), 1, 1, NULL) >= 0);
            if (j + 1 < N)
                assert_true(pd_add_edge_strain(pd, v, v + N, 1 + urand(), 1, 1, NULL) >= 0);
            if (i + 1 < N && j + 1 < N) {
                assert_true(pd_add_edge_strain(pd, v, v + N + 1, 1 + urand(), 1, 1, NULL) >= 0);
                if (bending && i > 0 && j > 0) {
                    assert_true(pd_add_bending(pd, v, v + N + 1, v + 1, v + N, 1, 1, 1, NULL) >= 0);
                }
            }
        }
    if (anchored) {
        for (int i = 0; i < N; i++)
            assert_true(pd_add_closeness(pd, (N - 1) * N + i, 1e3, x + 3 * ((N - 1) * N + i), NULL) >= 0);
        double t[3] = {N - 1 + 0.3 * N, -0.1 * N, 0.2 * N};
        assert_true(pd_add_closeness(pd, N - 1, 1e2, t, NULL) >= 0);
    }
    free(x);
    return pd;
}

/* A few plain iterations from the same start: positions after each backend. */
static double *run_p(int N, int bending, int anchored, pd_ordering o, pd_backend b, int threads, int iters,
                     pd_precision prec)
{
    rng_state = 0x9E3779B97F4A7C15ull;
    pd_solver *pd = sheet(N, bending, anchored);
    pd_settings s;
    pd_settings_default(&s);
    s.accel = 0;
    s.max_iters = iters;
    s.tol_x = s.tol_e = 0;
    s.ordering = o;
    s.backend = b;
    s.precision = prec;
    s.threads = threads;
    pd_report rep;
    kiri_error err = {0};
    if (pd_solve(pd, &s, &rep, &err) != KIRI_OK)
        fail_msg("solve failed: %s", err.message);
    assert_int_equal(rep.iterations, iters);
    assert_int_equal(rep.precision, prec);
    assert_int_equal(rep.ordering, o);
    assert_int_equal(rep.regularised, !anchored);
    size_t n3 = 3 * (size_t)pd_count(pd);
    double *x = malloc(n3 * sizeof(double));
    memcpy(x, pd_positions(pd), n3 * sizeof(double));
    pd_free(&pd);
    return x;
}

static double *run(int N, int bending, int anchored, pd_ordering o, pd_backend b, int threads, int iters)
{
    return run_p(N, bending, anchored, o, b, threads, iters, PD_PREC_DOUBLE);
}

static void test_multifrontal_matches_cholmod(void **state)
{
    (void)state;
    const pd_ordering ords[3] = {PD_ORDER_GEOMETRIC, PD_ORDER_AMD, PD_ORDER_METIS};
    const int dense_rows = pd_dense_max_rows;
    for (int c = 0; c < 8; c++) {
        /* cases 6 and 7 again with every front in LAPACK instead of kiri's
         * dense kernels */
        pd_dense_max_rows = c < 6 ? dense_rows : 0;
        int N = c < 3 ? 23 : 71, bending = c % 2, anchored = c != 4; /* 71: factors of 1e5+ entries, run on threads */
        pd_ordering o = ords[c % 3];
        double *ref = run(N, bending, anchored, o, PD_SOLVE_CHOLMOD_SIMPLICIAL, 1, 3);
        for (int t = 1; t <= 2; t++) {
            double *x = run(N, bending, anchored, o, PD_SOLVE_KIRI, t, 3);
            double worst = 0;
            for (int i = 0; i < 3 * N * N; i++)
                worst = fmax(worst, fabs(x[i] - ref[i]));
            if (!(worst <= 1e-9 * N))
                fail_msg("case %d, %d threads: kiri and CHOLMOD differ by %g", c, t, worst);
            free(x);
            /* the float factor, written straight from the fronts: the same
             * steps to float's precision */
            x = run_p(N, bending, anchored, o, PD_SOLVE_KIRI, t, 3, PD_PREC_FLOAT);
            worst = 0;
            for (int i = 0; i < 3 * N * N; i++)
                worst = fmax(worst, fabs(x[i] - ref[i]));
            if (!(worst <= 1e-4 * N))
                fail_msg("case %d, %d threads: kiri's float factor and CHOLMOD differ by %g", c, t, worst);
            free(x);
        }
        free(ref);
    }
    pd_dense_max_rows = dense_rows;
}

/* Random constraint graphs (pieces, isolated points, coincident points):
 * kiri's analysis and factorization give CHOLMOD's step. */
static void test_factor_random_graphs(void **state)
{
    (void)state;
    for (int trial = 0; trial < 24; trial++) {
        int n = 2 + (int)(urand() * 300), ne = (int)(urand() * 3 * n);
        double *x = malloc(3 * (size_t)n * sizeof(double));
        for (int v = 0; v < 3 * n; v++)
            x[v] = trial % 5 == 0 ? 0.5 * floor(4 * urand()) : urand();
        int *e = random_edges(n, ne);
        double *res[2];
        for (int b = 0; b < 2; b++) {
            pd_solver *pd = pd_new(n, x, NULL);
            assert_non_null(pd);
            for (int k = 0; k < ne; k++)
                if (e[2 * k] != e[2 * k + 1])
                    assert_true(pd_add_edge_strain(pd, e[2 * k], e[2 * k + 1], 1 + (k % 7), 0.9, 1.1, NULL) >= 0);
            double t[3] = {x[0] + 1, x[1], x[2] - 1};
            if (trial % 3)
                assert_true(pd_add_closeness(pd, 0, 50, t, NULL) >= 0);
            pd_settings s;
            pd_settings_default(&s);
            s.accel = 0;
            s.max_iters = 2;
            s.tol_x = s.tol_e = 0;
            s.precision = PD_PREC_DOUBLE;
            s.ordering = b ? PD_ORDER_AMD : PD_ORDER_GEOMETRIC;
            s.backend = b ? PD_SOLVE_CHOLMOD_SIMPLICIAL : PD_SOLVE_KIRI;
            kiri_error err = {0};
            pd_report rep;
            if (pd_solve(pd, &s, &rep, &err) != KIRI_OK)
                fail_msg("trial %d: %s", trial, err.message);
            res[b] = malloc(3 * (size_t)n * sizeof(double));
            memcpy(res[b], pd_positions(pd), 3 * (size_t)n * sizeof(double));
            pd_free(&pd);
        }
        for (int v = 0; v < 3 * n; v++)
            if (!(fabs(res[0][v] - res[1][v]) <= 1e-7))
                fail_msg("trial %d (n %d): coordinate %d differs, %g vs %g", trial, n, v, res[0][v], res[1][v]);
        free(res[0]);
        free(res[1]);
        free(e);
        free(x);
    }
}

/* Every allocation of the geometric path (ordering, symbolic analysis,
 * multifrontal factorization in double and float, on threads) failing in
 * turn: an out-of-memory error, nothing leaked, and the solver still works
 * once memory is back. */
static void test_factor_out_of_memory(void **state)
{
    (void)state;
    int ok = 0;
    for (long k = 0; k < 2000 && !ok; k++) {
        rng_state = 0x9E3779B97F4A7C15ull;
        pd_solver *pd = sheet(14, 1, 1);
        pd_settings s;
        pd_settings_default(&s);
        s.ordering = PD_ORDER_GEOMETRIC;
        s.precision = k % 2 ? PD_PREC_FLOAT : PD_PREC_DOUBLE;
        s.threads = 2;
        s.max_iters = 3;
        pd_report rep;
        kiri_error err = {0};
        kiri_alloc_fail_after(k / 2);
        int rc = pd_solve(pd, &s, &rep, &err);
        kiri_alloc_fail_after(-1);
        if (rc == KIRI_OK) {
            ok = k / 2 > 0;
        } else {
            if (rc != KIRI_ERR_NOMEM || !strstr(err.message, "out of memory"))
                fail_msg("k=%ld: rc %d, message '%s'", k, rc, err.message);
            assert_int_equal(rep.stop, PD_STOP_ERROR);
            /* and the same solver recovers */
            kiri_error err2 = {0};
            if (pd_solve(pd, &s, &rep, &err2) != KIRI_OK)
                fail_msg("k=%ld: no recovery: %s", k, err2.message);
        }
        pd_free(&pd);
        assert_int_equal(pd_cholmod_leaked(), 0);
    }
    assert_true(ok);
}

/* The dense kernels of the small fronts: on a random SPD matrix S split as
 * [S11 S21^T; S21 S22], the panel gives L11 L11^T = S11 and B L11^T = S21,
 * and the update U = S22 - B B^T; the strict upper parts are left alone;
 * a pivot that is not positive is reported as dpotrf reports it. Sizes
 * cover every remainder of the 8 x 4 blocks. */
static void test_dense_kernels(void **state)
{
    (void)state;
    const int sizes[][2] = {{1, 0}, {1, 1}, {2, 3}, {3, 5}, {4, 4}, {5, 7}, {6, 9}, {7, 12}, {8, 8},
                            {9, 13}, {11, 17}, {13, 27}, {16, 30}, {17, 33}, {33, 70}, {6, 1}, {5, 2},
                            {10, 1}, {9, 2}, {7, 0}, {6, 3}};
    for (size_t c = 0; c < sizeof sizes / sizeof *sizes; c++) {
        int nc = sizes[c][0], m = sizes[c][1], nr = nc + m;
        double *R = malloc((size_t)nr * nr * sizeof *R), *S = malloc((size_t)nr * nr * sizeof *S);
        double *X = malloc((size_t)nr * nc * sizeof *X), *U = malloc(((size_t)m * m + 1) * sizeof *U);
        for (int q = 0; q < nr * nr; q++)
            R[q] = urand() - 0.5;
        for (int j = 0; j < nr; j++) /* S = R R^T + I, column-major */
            for (int i = 0; i < nr; i++) {
                double v = i == j;
                for (int p = 0; p < nr; p++)
                    v += R[i + p * nr] * R[j + p * nr];
                S[i + (size_t)j * nr] = v;
            }
        for (int j = 0; j < nc; j++)
            for (int i = 0; i < nr; i++)
                X[i + (size_t)j * nr] = i < j ? 7.0 : S[i + (size_t)j * nr]; /* 7: must stay */
        for (int j = 0; j < m; j++)
            for (int i = 0; i < m; i++)
                U[i + (size_t)j * m] = i < j ? 7.0 : S[nc + i + (size_t)(nc + j) * nr];
        assert_int_equal(pd_dense_panel(X, nr, nc), 0);
        if (m)
            pd_dense_syrk(U, m, X + nc, nr, nc);
        double worst = 0;
        for (int j = 0; j < nc; j++)
            for (int i = 0; i < nr; i++) {
                if (i < j) {
                    assert_entry_equal(i, j, X[i + (size_t)j * nr], 7.0);
                    continue;
                }
                double v = 0; /* (L L^T)_ij over the panel's columns */
                for (int p = 0; p <= j; p++)
                    v += X[i + (size_t)p * nr] * X[j + (size_t)p * nr];
                worst = fmax(worst, fabs(v - S[i + (size_t)j * nr]));
            }
        for (int j = 0; j < m; j++)
            for (int i = 0; i < m; i++) {
                if (i < j) {
                    assert_entry_equal(i, j, U[i + (size_t)j * m], 7.0);
                    continue;
                }
                double v = U[i + (size_t)j * m];
                for (int p = 0; p < nc; p++)
                    v += X[nc + i + (size_t)p * nr] * X[nc + j + (size_t)p * nr];
                worst = fmax(worst, fabs(v - S[nc + i + (size_t)(nc + j) * nr]));
            }
        if (!(worst <= 1e-12 * nr * nr))
            fail_msg("front %d x %d: L L^T + U differs from S by %g", nr, nc, worst);
        /* column k of the panel not positive definite: info k + 1 */
        if (nc > 1) {
            int k = nc / 2;
            for (int j = 0; j < nc; j++)
                for (int i = 0; i < nr; i++)
                    X[i + (size_t)j * nr] = i == j ? (j == k ? -1.0 : 2.0) : 0.0;
            assert_int_equal(pd_dense_panel(X, nr, nc), k + 1);
            X[k + (size_t)k * nr] = NAN;
            for (int j = 0; j < k; j++)
                X[j + (size_t)j * nr] = 2.0;
            assert_int_equal(pd_dense_panel(X, nr, nc), k + 1);
        }
        free(R), free(S), free(X), free(U);
    }
}

/* The float factor's small diagonal blocks are inverted: L11 times its
 * inverse is the identity, the strict upper part zeros, the rows below
 * untouched. */
static void test_triangle_inverse(void **state)
{
    (void)state;
    const int sizes[][2] = {{1, 0}, {1, 3}, {2, 0}, {3, 4}, {5, 1}, {7, 9}, {8, 0}, {12, 18}, {15, 2}, {PD_INV_MAX_COLS, 30}};
    for (size_t c = 0; c < sizeof sizes / sizeof *sizes; c++) {
        int nc = sizes[c][0], nr = nc + sizes[c][1];
        double *L = malloc((size_t)nr * nc * sizeof *L), *X = malloc((size_t)nr * nc * sizeof *X);
        for (int j = 0; j < nc; j++)
            for (int i = 0; i < nr; i++) /* a Cholesky-like triangle: diagonal 1..2, entries small */
                L[i + (size_t)j * nr] = i < j ? 7.0 : i == j ? 1 + urand() : (urand() - 0.5) / sqrt(nc);
        memcpy(X, L, (size_t)nr * nc * sizeof *X);
        pd_dense_trinv(X, nr, nc);
        double worst = 0;
        for (int j = 0; j < nc; j++)
            for (int i = 0; i < nr; i++) {
                double xij = X[i + (size_t)j * nr];
                if (i < j) {
                    assert_entry_equal(i, j, xij, 0.0);
                } else if (i >= nc) {
                    assert_entry_equal(i, j, xij, L[i + (size_t)j * nr]);
                } else {
                    double v = 0; /* (L11 X)_ij */
                    for (int p = j; p <= i; p++)
                        v += L[i + (size_t)p * nr] * X[p + (size_t)j * nr];
                    worst = fmax(worst, fabs(v - (i == j)));
                }
            }
        if (!(worst <= 1e-12 * nc))
            fail_msg("triangle of %d columns: L11 times its inverse is off the identity by %g", nc, worst);
        free(L), free(X);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_order_sheet_fill),
        cmocka_unit_test(test_order_deterministic),
        cmocka_unit_test(test_order_any_input),
        cmocka_unit_test(test_symbolic_structure),
        cmocka_unit_test(test_multifrontal_matches_cholmod),
        cmocka_unit_test(test_factor_random_graphs),
        cmocka_unit_test(test_factor_out_of_memory),
        cmocka_unit_test(test_dense_kernels),
        cmocka_unit_test(test_triangle_inverse),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
