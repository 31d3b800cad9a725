/* solver_matrix.c - the global matrix K = sum A_i^T A_i: its pattern from the
 * constraints' vertex sets, its values (+ masses / h^2, + the weak closeness
 * that regularises a component nothing anchors), and the components. */
#include "solver_factor.h"

#include "alloc.h"

#include <math.h>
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

static void for_each_block(const pd_solver *pd, block_fn fn, void *ctx, double *scratch)
{
    double blk[16];
    for (size_t c = 0; c < pd->cnt[PD_T_CLOSE]; c++) {
        blk[0] = pd->close[c].sw * pd->close[c].sw;
        fn(ctx, &pd->close[c].v, 1, blk);
    }
    for (size_t c = 0; c < pd->cnt[PD_T_EDGE]; c++) {
        const pd_edge *e = &pd->edge[c];
        if (!(e->rest > 0))
            continue;
        double w = e->sw * e->sw / e->rest;
        blk[0] = w, blk[1] = -w, blk[2] = -w, blk[3] = w;
        fn(ctx, e->v, 2, blk);
    }
    for (int ty = PD_T_TRI; ty <= PD_T_AREA; ty++) {
        const pd_tri *arr = ty == PD_T_TRI ? pd->tri : pd->area;
        for (size_t c = 0; c < pd->cnt[ty]; c++) {
            if (!(arr[c].sa > 0))
                continue;
            tri_block(&arr[c], blk);
            fn(ctx, arr[c].v, 3, blk);
        }
    }
    for (size_t c = 0; c < pd->cnt[PD_T_BEND]; c++) {
        const pd_bend *b = &pd->bend[c];
        if (!(b->sc > 0))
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

/* Pattern: count, then fill, the rows of each column's upper part. */
typedef struct pattern_ctx {
    int *cnt;  /* n + 1 */
    int *rows; /* fill position per column in the second pass */
    int *pos;
    int pass;
    int *uf; /* union-find parents */
} pattern_ctx;

static int uf_find(int *uf, int a)
{
    while (uf[a] != a) {
        uf[a] = uf[uf[a]];
        a = uf[a];
    }
    return a;
}

static void pattern_fn(void *vctx, const int32_t *v, int k, const double *blk)
{
    (void)blk;
    pattern_ctx *ctx = vctx;
    for (int a = 0; a < k; a++)
        for (int b = 0; b < k; b++) {
            int i = v[a], j = v[b];
            if (i >= j)
                continue; /* strictly upper here; the diagonal is added for all */
            if (ctx->pass == 0)
                ctx->cnt[j]++;
            else
                ctx->rows[ctx->pos[j]++] = i;
        }
    if (ctx->pass == 0 && k > 1) {
        int r0 = uf_find(ctx->uf, v[0]);
        for (int a = 1; a < k; a++) {
            int ra = uf_find(ctx->uf, v[a]);
            if (ra != r0)
                ctx->uf[ra] = r0;
        }
    }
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

int pd_matrix_pattern(pd_solver *pd, kiri_error *err)
{
    pd_factor *f = pd->f;
    int n = pd->n;
    int rc = KIRI_OK;
    pattern_ctx ctx = {0};
    double *scratch = NULL;
    int *rows = NULL;
    ctx.cnt = kiri_calloc((size_t)n + 1, sizeof(int));
    ctx.pos = kiri_malloc(((size_t)n + 1) * sizeof(int));
    ctx.uf = kiri_malloc((size_t)n * sizeof(int));
    scratch = kiri_malloc((size_t)pd->kmax * (size_t)pd->kmax * sizeof(double));
    kiri_free(f->comp);
    f->comp = kiri_malloc((size_t)n * sizeof(int));
    kiri_free(f->reg);
    f->reg = kiri_calloc((size_t)n, sizeof(double));
    if (!ctx.cnt || !ctx.pos || !ctx.uf || !scratch || !f->comp || !f->reg) {
        rc = kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (matrix pattern)");
        goto out;
    }
    for (int i = 0; i < n; i++)
        ctx.uf[i] = i;
    ctx.pass = 0;
    for_each_block(pd, pattern_fn, &ctx, scratch);
    /* column starts with room for the diagonal */
    size_t total = 0;
    for (int j = 0; j < n; j++) {
        size_t c = (size_t)ctx.cnt[j] + 1;
        ctx.pos[j] = (int)total;
        total += c;
        if (total > (size_t)2147483647) {
            rc = kiri_error_set(err, KIRI_ERR_RANGE, NULL, 0, 0, "matrix too large for 32-bit indices");
            goto out;
        }
    }
    ctx.pos[n] = (int)total;
    rows = kiri_malloc(total * sizeof(int));
    if (!rows) {
        rc = kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (matrix pattern)");
        goto out;
    }
    int *start = ctx.cnt; /* reuse: start of each column */
    for (int j = 0; j <= n; j++)
        start[j] = ctx.pos[j];
    ctx.rows = rows;
    ctx.pass = 1;
    for_each_block(pd, pattern_fn, &ctx, scratch);
    /* diagonal last, then sort and drop duplicates per column */
    size_t nnz = 0;
    for (int j = 0; j < n; j++) {
        int a = start[j], b = ctx.pos[j];
        rows[b] = j;
        isort(rows + a, b - a);
        int m = 0;
        for (int p = a; p <= b; p++)
            if (m == 0 || rows[a + m - 1] != rows[p])
                rows[a + m++] = rows[p];
        ctx.pos[j] = m; /* count */
        nnz += (size_t)m;
    }
    pd_cholmod_errors_to(err);
    cholmod_free_sparse(&f->A, &f->c);
    f->A = cholmod_allocate_sparse((size_t)n, (size_t)n, nnz, 1, 1, 1, CHOLMOD_REAL, &f->c);
    if (!f->A) {
        rc = kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (CHOLMOD matrix)");
        goto out;
    }
    int *Ap = f->A->p, *Ai = f->A->i;
    size_t q = 0;
    for (int j = 0; j < n; j++) {
        Ap[j] = (int)q;
        memcpy(Ai + q, rows + start[j], (size_t)ctx.pos[j] * sizeof(int));
        q += (size_t)ctx.pos[j];
    }
    Ap[n] = (int)q;
    /* components */
    int nc = 0;
    for (int i = 0; i < n; i++)
        f->comp[i] = -1;
    for (int i = 0; i < n; i++) {
        int r = uf_find(ctx.uf, i);
        if (f->comp[r] < 0)
            f->comp[r] = nc++;
        f->comp[i] = f->comp[r];
    }
    f->ncomp = nc;
out:
    kiri_free(ctx.cnt);
    kiri_free(ctx.pos);
    kiri_free(ctx.uf);
    kiri_free(scratch);
    kiri_free(rows);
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
    cholmod_sparse *A = vctx;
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
    pd_factor *f = pd->f;
    int n = pd->n;
    cholmod_sparse *A = f->A;
    double *Ax = A->x;
    const int *Ap = A->p;
    memset(Ax, 0, (size_t)Ap[n] * sizeof(double));
    double *scratch = kiri_malloc((size_t)pd->kmax * (size_t)pd->kmax * sizeof(double));
    double *csum = kiri_calloc(2 * (size_t)f->ncomp + 1, sizeof(double));
    int *csize = kiri_calloc((size_t)f->ncomp + 1, sizeof(int));
    int rc = KIRI_OK;
    if (!scratch || !csum || !csize) {
        rc = kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (matrix values)");
        goto out;
    }
    for_each_block(pd, values_fn, A, scratch);
    /* anchoring: closeness weight against the component's total stiffness */
    double *anchor = csum, *dsum = csum + f->ncomp;
    for (size_t c = 0; c < pd->cnt[PD_T_CLOSE]; c++)
        anchor[f->comp[pd->close[c].v]] += pd->close[c].sw * pd->close[c].sw;
    for (int i = 0; i < n; i++) {
        dsum[f->comp[i]] += Ax[Ap[i + 1] - 1];
        csize[f->comp[i]]++;
    }
    if (pd->mode == PD_DYNAMIC) {
        double ih2 = 1 / (pd->h * pd->h);
        for (int i = 0; i < n; i++)
            Ax[Ap[i + 1] - 1] += (pd->mass ? pd->mass[i] : 1.0) * ih2;
    }
    f->reg_components = f->reg_vertices = 0;
    f->reg_all = reg_all;
    double dtot = 0;
    for (int c = 0; c < f->ncomp; c++)
        dtot += dsum[c];
    for (int i = 0; i < n; i++)
        f->reg[i] = 0;
    if (pd->mode == PD_STATIC || reg_all) {
        for (int c = 0; c < f->ncomp; c++) {
            int weak = anchor[c] <= 1e-9 * dsum[c];
            if (pd->mode == PD_DYNAMIC)
                weak = 0;
            if (!weak && !reg_all)
                continue;
            /* weak closeness to the current positions: 1e-6 of the mean diagonal */
            double eps = dsum[c] > 0 ? 1e-6 * dsum[c] / csize[c] : (dtot > 0 ? 1e-6 * dtot / n : 1);
            anchor[c] = -eps; /* mark */
            f->reg_components++;
        }
        for (int i = 0; i < n; i++) {
            double e = anchor[f->comp[i]];
            if (e < 0) {
                f->reg[i] = -e;
                Ax[Ap[i + 1] - 1] += -e;
                f->reg_vertices++;
            }
        }
    }
out:
    kiri_free(scratch);
    kiri_free(csum);
    kiri_free(csize);
    return rc;
}

double pd_factor_reg(const pd_solver *pd, int i)
{
    return pd->f && pd->f->reg ? pd->f->reg[i] : 0;
}

