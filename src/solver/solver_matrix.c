/* solver_matrix.c - the global matrix K = sum A_i^T A_i as a plain CSC matrix
 * (linsolve.h): its pattern from the constraints' vertex sets, its values
 * (+ masses / h^2, + the weak closeness that regularises a component
 * nothing anchors), and the components of the constraint graph. */
#include "solver/solver_internal.h"

#include "base/alloc.h"

#include <assert.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

/* ------------------------------------------------------------------------ */
/* The constraints' vertex sets, for the pattern and the values. */

/* Calls fn(ctx, v, k, coef) for each active constraint with its k vertices
 * and the k x k block it adds to K (row-major). */
typedef void (*block_fn)(void *ctx, const int32_t *v, int k, const double *blk);

static void tri_block(const pd_tri *t, double *blk)
{
    /* rows c = 0, 1: coefficients x0: -(R0c + R1c), x1: R0c, x2: R1c, times s */
    double s2 = t->sw * t->sw * t->sa * t->sa;
    double co[2][3];
    for (int c = 0; c < 2; c++) {
        double r0 = t->r[2 * c], r1 = t->r[2 * c + 1];
        co[c][0] = -(r0 + r1), co[c][1] = r0, co[c][2] = r1;
    }
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            blk[3 * a + b] = s2 * (co[0][a] * co[0][b] + co[1][a] * co[1][b]);
}

/* Which constraints add to K: the values and the pattern's walk both ask
 * these, so that the pattern always holds every block's entries. */
static int edge_active(const pd_edges *e, size_t c) { return e->rest[c] > 0; }
static int tri_active(const pd_tri *t) { return t->sa > 0; }
static int bend_active(const pd_bend *b) { return b->sc > 0; }

/* The block of every constraint of three points and more (closeness and
 * edges, most of K on a sheet, pd_matrix_values adds directly). */
static void for_each_block(const pd_solver *pd, block_fn fn, void *ctx, double *scratch)
{
    double blk[16];
    for (int ty = PD_T_TRI; ty <= PD_T_AREA; ty++) {
        const pd_tri *arr = ty == PD_T_TRI ? pd->tri : pd->area;
        for (size_t c = 0; c < pd->cnt[ty]; c++) {
            if (!tri_active(&arr[c]))
                continue;
            tri_block(&arr[c], blk);
            fn(ctx, arr[c].v, 3, blk);
        }
    }
    for (size_t c = 0; c < pd->cnt[PD_T_BEND]; c++) {
        const pd_bend *b = &pd->bend[c];
        if (!bend_active(b))
            continue;
        double s2 = b->sw * b->sw * b->sc * b->sc;
        for (int a = 0; a < 4; a++)
            for (int q = 0; q < 4; q++)
                blk[4 * a + q] = s2 * b->cw[a] * b->cw[q];
        fn(ctx, b->v, 4, blk);
    }
    for (int ty = PD_T_RECT; ty <= PD_T_PARA; ty++) {
        const pd_quad *arr = ty == PD_T_RECT ? pd->rect : pd->para;
        for (size_t c = 0; c < pd->cnt[ty]; c++) {
            double w = arr[c].sw * arr[c].sw;
            for (int a = 0; a < 4; a++)
                for (int q = 0; q < 4; q++)
                    blk[4 * a + q] = w * ((a == q ? 1.0 : 0.0) - 0.25);
            fn(ctx, arr[c].v, 4, blk);
        }
    }
    for (size_t c = 0; c < pd->cnt[PD_T_PLANE]; c++) {
        const pd_plane *pl = &pd->plane[c];
        int k = pl->count;
        double w = pl->sw * pl->sw;
        for (int a = 0; a < k; a++)
            for (int q = 0; q < k; q++)
                scratch[(size_t)k * a + q] = w * ((a == q ? 1.0 : 0.0) - 1.0 / k);
        fn(ctx, pd->plane_v + pl->first, k, scratch);
    }
}

/* Pattern: the pairs counted per column, then written, in one scratch block,
 * sorted and compacted in place, copied into A; the components from A. */

/* One vertex pair of a constraint, i != j, as entry (min, max) of the strict
 * upper part: with rows NULL counted in col[max + 1], otherwise written at
 * rows[col[max]++]. */
static inline void pattern_pair(int i, int j, int *col, int *rows)
{
    if (i == j)
        return;
    if (i > j) {
        int t = i;
        i = j;
        j = t;
    }
    if (rows)
        rows[col[j]++] = i;
    else
        col[j + 1]++;
}

static inline void pattern_set(const int32_t *v, int k, int *col, int *rows)
{
    for (int a = 0; a < k; a++)
        for (int b = a + 1; b < k; b++)
            pattern_pair(v[a], v[b], col, rows);
}

/* The vertex pairs of the constraints that add to K (closeness has none),
 * without their blocks and without a call per constraint. */
static void pattern_pass(const pd_solver *pd, int *col, int *rows)
{
    for (size_t c = 0; c < pd->cnt[PD_T_EDGE]; c++)
        if (edge_active(&pd->edge, c))
            pattern_pair(pd->edge.v[2 * c], pd->edge.v[2 * c + 1], col, rows);
    for (int ty = PD_T_TRI; ty <= PD_T_AREA; ty++) {
        const pd_tri *arr = ty == PD_T_TRI ? pd->tri : pd->area;
        for (size_t c = 0; c < pd->cnt[ty]; c++)
            if (tri_active(&arr[c]))
                pattern_set(arr[c].v, 3, col, rows);
    }
    for (size_t c = 0; c < pd->cnt[PD_T_BEND]; c++)
        if (bend_active(&pd->bend[c]))
            pattern_set(pd->bend[c].v, 4, col, rows);
    for (int ty = PD_T_RECT; ty <= PD_T_PARA; ty++) {
        const pd_quad *arr = ty == PD_T_RECT ? pd->rect : pd->para;
        for (size_t c = 0; c < pd->cnt[ty]; c++)
            pattern_set(arr[c].v, 4, col, rows);
    }
    for (size_t c = 0; c < pd->cnt[PD_T_PLANE]; c++)
        pattern_set(pd->plane_v + pd->plane[c].first, pd->plane[c].count, col, rows);
}

/* At most how many pairs pattern_pass yields (every constraint counted as
 * active), or SIZE_MAX from INT_MAX on. */
static size_t pattern_bound(const pd_solver *pd)
{
    size_t b = pd->cnt[PD_T_EDGE];
    size_t ntri = pd->cnt[PD_T_TRI] + pd->cnt[PD_T_AREA];
    size_t nquad = pd->cnt[PD_T_BEND] + pd->cnt[PD_T_RECT] + pd->cnt[PD_T_PARA];
    if (ntri > (size_t)INT_MAX || nquad > (size_t)INT_MAX)
        return SIZE_MAX;
    b += 3 * ntri + 6 * nquad;
    for (size_t c = 0; c < pd->cnt[PD_T_PLANE] && b <= (size_t)INT_MAX; c++) {
        size_t k = (size_t)pd->plane[c].count;
        b += k > 1 ? k * (k - 1) / 2 : 0;
    }
    return b > (size_t)INT_MAX ? SIZE_MAX : b;
}

static int uf_find(int *uf, int a)
{
    while (uf[a] != a) {
        uf[a] = uf[uf[a]];
        a = uf[a];
    }
    return a;
}

static void isort(int *a, int n)
{
    for (int i = 1; i < n; i++) {
        int x = a[i], j = i - 1;
        while (j >= 0 && a[j] > x) {
            a[j + 1] = a[j];
            j--;
        }
        a[j + 1] = x;
    }
}

/* The components of the pattern's graph into comp: union-find on the
 * columns, a root always the smallest point of its set (a column's own point
 * is still alone when its column comes: it appears only in later columns),
 * so parent <= child and one ascending pass numbers the components by their
 * smallest point in place. Returns their count. */
static int pattern_components(int n, const int *Ap, const int *Ai, int *comp)
{
    for (int j = 0; j < n; j++) {
        int r = j;
        comp[j] = j;
        for (int p = Ap[j]; p < Ap[j + 1] - 1; p++) { /* the diagonal last */
            int ri = uf_find(comp, Ai[p]);
            if (ri < r)
                comp[r] = ri, r = ri;
            else if (ri > r)
                comp[ri] = r;
        }
    }
    int nc = 0;
    for (int i = 0; i < n; i++)
        comp[i] = comp[i] == i ? nc++ : comp[comp[i]];
    return nc;
}

/* ------------------------------------------------------------------------ */
/* Anchoring and loads. */

void pd_matrix_anchored(const pd_solver *pd, int *anchored)
{
    memset(anchored, 0, (size_t)pd->ncomp * sizeof(int));
    for (size_t c = 0; c < pd->cnt[PD_T_CLOSE]; c++)
        if (pd->close[c].sw > 0)
            anchored[pd->comp[pd->close[c].v]] = 1;
}

int pd_matrix_unbounded(const pd_solver *pd, kiri_error *err)
{
    if (pd->mode != PD_STATIC || (!pd->has_gravity && !pd->force) || !pd->comp)
        return KIRI_OK;
    int nc = pd->ncomp, rc = KIRI_OK;
    int *anchored = kiri_calloc((size_t)nc + 1, sizeof(int));
    int *first = kiri_malloc(((size_t)nc + 1) * sizeof(int));
    double *load = kiri_calloc(4 * (size_t)nc + 1, sizeof(double)); /* net x y z, then sum |f| */
    if (!anchored || !first || !load) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (load check)");
        goto out;
    }
    pd_matrix_anchored(pd, anchored);
    for (int c = 0; c < nc; c++)
        first[c] = -1;
    for (int i = 0; i < pd->n; i++) {
        int c = pd->comp[i];
        if (first[c] < 0)
            first[c] = i;
        double m = pd->mass ? pd->mass[i] : 1.0;
        double *l = load + 4 * (size_t)c;
        for (int k = 0; k < 3; k++) {
            double f = m * pd->gravity[k] + (pd->force ? pd->force[3 * (size_t)i + k] : 0);
            l[k] += f;
            l[3] += fabs(f);
        }
    }
    /* a net force on a free piece: E falls without bound as it moves along
     * it (a balanced set of forces only turns it, and that is bounded) */
    for (int c = 0; c < nc && !rc; c++) {
        const double *l = load + 4 * (size_t)c;
        double net = sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
        if (!anchored[c] && net > 1e-9 * l[3])
            rc = kiri_fail(err, KIRI_ERR_RANGE,
                           "component %d (point %d, at rest %g %g %g) has a net load and nothing holds it: a "
                           "static solve has no minimum (fix a point of it, or solve dynamically)",
                           c, first[c], pd->rest[3 * (size_t)first[c]], pd->rest[3 * (size_t)first[c] + 1],
                           pd->rest[3 * (size_t)first[c] + 2]);
    }
out:
    kiri_free(anchored);
    kiri_free(first);
    kiri_free(load);
    return rc;
}

void pd_matrix_free(pd_solver *pd)
{
    kiri_free(pd->K.p), pd->K.p = NULL;
    kiri_free(pd->K.i), pd->K.i = NULL;
    kiri_huge_free(pd->K.x), pd->K.x = NULL;
    kiri_free(pd->comp), pd->comp = NULL;
    kiri_free(pd->reg), pd->reg = NULL;
    kiri_free(pd->kdiag), pd->kdiag = NULL;
    pd->K.n = 0;
}

int pd_matrix_pattern(pd_solver *pd, kiri_error *err)
{
    int n = pd->n;
    int rc = KIRI_OK;
    int *col = NULL;
    kiri_free(pd->comp);
    pd->comp = kiri_malloc((size_t)n * sizeof(int));
    kiri_free(pd->reg);
    pd->reg = kiri_calloc((size_t)n, sizeof(double));
    kiri_free(pd->kdiag);
    pd->kdiag = kiri_calloc((size_t)n, sizeof(double));
    if (!pd->comp || !pd->reg || !pd->kdiag) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (matrix pattern)");
        goto out;
    }
    /* one block: column starts (n + 1), then the rows with room for the
     * diagonal of each column */
    size_t bound = pattern_bound(pd);
    if (bound == SIZE_MAX || bound + (size_t)n > (size_t)INT_MAX) {
        rc = kiri_fail(err, KIRI_ERR_RANGE, "matrix too large for 32-bit indices");
        goto out;
    }
    size_t ints = (size_t)n + 1 + bound + (size_t)n;
    col = kiri_malloc(ints * sizeof(int));
    if (!col) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (matrix pattern)");
        goto out;
    }
    int *rows = col + n + 1;
    memset(col, 0, ((size_t)n + 1) * sizeof(int));
    pattern_pass(pd, col, NULL);
    /* col[j] = where column j starts, each with one more for its diagonal */
    for (int j = 0; j < n; j++)
        col[j + 1] += col[j] + 1;
    pattern_pass(pd, col, rows);
    /* now col[j] is the end of column j's rows, the diagonal's place: sort,
     * drop duplicates and close with the diagonal, compacting in place (a
     * column never grows), col[j] becoming the compacted start */
    int q = 0, a = 0;
    for (int j = 0; j < n; j++) {
        int b = col[j];
        isort(rows + a, b - a);
        col[j] = q;
        for (int p = a; p < b; p++)
            if (q == col[j] || rows[q - 1] != rows[p])
                rows[q++] = rows[p];
        rows[q++] = j;
        a = b + 1;
    }
    col[n] = q;
    size_t nnz = (size_t)q;
    /* K: copies of the block's columns and rows, values of their own */
    pd_csc *K = &pd->K;
    kiri_free(K->p), kiri_free(K->i), kiri_huge_free(K->x);
    K->n = n;
    K->p = kiri_malloc(((size_t)n + 1) * sizeof(int));
    K->i = kiri_malloc((nnz ? nnz : 1) * sizeof(int));
    K->x = kiri_huge_alloc((nnz ? nnz : 1) * sizeof(double), 0);
    if (!K->p || !K->i || !K->x) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (matrix)");
        goto out;
    }
    memcpy(K->p, col, ((size_t)n + 1) * sizeof(int));
    memcpy(K->i, rows, nnz * sizeof(int));
    pd->ncomp = pattern_components(n, col, rows, pd->comp);
out:
    kiri_free(col);
    if (rc)
        pd_matrix_free(pd);
    return rc;
}

/* Values: scatter each block into the sorted columns. */
static int find_row(const int *Ai, int a, int b, int row)
{
    while (a < b) {
        int m = (a + b) / 2;
        if (Ai[m] < row)
            a = m + 1;
        else
            b = m;
    }
    return a;
}

static void values_fn(void *vctx, const int32_t *v, int k, const double *blk)
{
    pd_csc *A = vctx;
    const int *Ap = A->p, *Ai = A->i;
    double *Ax = A->x;
    for (int a = 0; a < k; a++)
        for (int b = 0; b < k; b++) {
            int i = v[a], j = v[b];
            if (i > j)
                continue;
            int p = i == j ? Ap[j + 1] - 1 : find_row(Ai, Ap[j], Ap[j + 1], i);
            Ax[p] += blk[k * a + b];
        }
}

int pd_matrix_values(pd_solver *pd, int reg_all, kiri_error *err)
{
    int n = pd->n;
    pd_csc *A = &pd->K;
    double *Ax = A->x;
    const int *Ap = A->p;
    memset(Ax, 0, (size_t)Ap[n] * sizeof(double));
    double *scratch = kiri_malloc((size_t)pd->kmax * (size_t)pd->kmax * sizeof(double));
    double *csum = kiri_calloc((size_t)pd->ncomp + 1, sizeof(double));
    int *anchored = kiri_calloc((size_t)pd->ncomp + 1, sizeof(int)); /* per component */
    int *csz = kiri_calloc((size_t)pd->ncomp + 1, sizeof(int));       /* its points */
    int rc = KIRI_OK;
    if (!scratch || !csum || !anchored || !csz) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (matrix values)");
        goto out;
    }
    /* closeness and edges without a call each; the other types' blocks after */
    const int *Ai = A->i;
    for (size_t c = 0; c < pd->cnt[PD_T_CLOSE]; c++) {
        int i = pd->close[c].v;
        Ax[Ap[i + 1] - 1] += pd->close[c].sw * pd->close[c].sw;
    }
    for (size_t c = 0; c < pd->cnt[PD_T_EDGE]; c++) {
        const pd_edges *e = &pd->edge;
        if (!edge_active(e, c))
            continue;
        double w = e->sw[c] * e->sw[c] / e->rest[c];
        int i = e->v[2 * c], j = e->v[2 * c + 1];
        if (i > j)
            i = e->v[2 * c + 1], j = e->v[2 * c];
        Ax[Ap[i + 1] - 1] += w; /* (its points are distinct: check_vertices) */
        Ax[Ap[j + 1] - 1] += w;
        Ax[find_row(Ai, Ap[j], Ap[j + 1] - 1, i)] -= w;
    }
    for_each_block(pd, values_fn, A, scratch);
    /* The constraints' diagonal, before masses and regularisation: each
     * point's own stiffness (its sum sets the energy scale of a move) */
    double dtot = 0;
    for (int i = 0; i < n; i++) {
        double d = Ax[Ap[i + 1] - 1];
        pd->kdiag[i] = d;
        dtot += d;
        csum[pd->comp[i]] += d;
        csz[pd->comp[i]]++;
    }
    pd->kdiag_sum = dtot;
    pd_matrix_anchored(pd, anchored);
    if (pd->mode == PD_DYNAMIC) {
        double ih2 = 1 / (pd->h * pd->h);
        for (int i = 0; i < n; i++)
            Ax[Ap[i + 1] - 1] += (pd->mass ? pd->mass[i] : 1.0) * ih2;
    }
    pd->reg_components = pd->reg_vertices = 0;
    pd->reg_all = reg_all;
    for (int i = 0; i < n; i++)
        pd->reg[i] = 0;
    if (pd->mode == PD_STATIC || reg_all) {
        /* A component is free when none of its points has a closeness
         * constraint of positive weight (never from a ratio of diagonals:
         * one stiff element would call an anchored piece free). A free
         * component (every component after a failed factorization) gets
         * a weak closeness to its current positions of 1e-6 of each point's
         * own diagonal entry: a relative change of K that damps no step by
         * more than that share, and leaves the fixed point where it was (the
         * residual does not see it). A point with no stiffness of its own
         * takes 1e-6 of its component's mean, or of the whole's. */
        for (int c = 0; c < pd->ncomp; c++) {
            int weak = pd->mode == PD_STATIC && !anchored[c];
            anchored[c] = weak || reg_all ? -1 : 0; /* -1: regularise */
            if (anchored[c] < 0)
                pd->reg_components++;
        }
        for (int i = 0; i < n; i++) {
            int c = pd->comp[i];
            if (anchored[c] >= 0)
                continue;
            double e = 1e-6 * pd->kdiag[i];
            if (!(e > 0))
                e = csum[c] > 0 ? 1e-6 * csum[c] / csz[c] : dtot > 0 ? 1e-6 * dtot / n : 1;
            pd->reg[i] = e;
            Ax[Ap[i + 1] - 1] += e;
            pd->reg_vertices++;
        }
    }
out:
    kiri_free(scratch);
    kiri_free(csum);
    kiri_free(anchored);
    kiri_free(csz);
    return rc;
}

void pd_matrix_check(const pd_solver *pd)
{
    const pd_csc *K = &pd->K;
    assert(K->n == pd->n && K->p[0] == 0);
    for (int j = 0; j < K->n; j++) {
        assert(K->p[j + 1] > K->p[j] && K->i[K->p[j + 1] - 1] == j);
        for (int q = K->p[j]; q < K->p[j + 1] - 1; q++)
            assert(K->i[q] >= 0 && K->i[q] < j && (q == K->p[j] || K->i[q - 1] < K->i[q]));
        for (int q = K->p[j]; q < K->p[j + 1]; q++)
            assert(isfinite(K->x[q]));
        assert(K->x[K->p[j + 1] - 1] >= 0);
    }
    (void)K;
}
