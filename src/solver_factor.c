/* solver_factor.c - the global step: the matrix K = sum A_i^T A_i (+ masses,
 * + regularisation), its CHOLMOD analysis and factorization, and the solves
 * (cholmod_solve2, or kiri's own supernodal solves over parallel subtrees,
 * in double or from a float32 copy of the factor). The only file that
 * includes cholmod.h. */
#include "solver_internal.h"

#include "alloc.h"

#include <cholmod.h>
#include <dlfcn.h>
#include <stdint.h>
#include <sys/mman.h>
#include <unistd.h>
#include <math.h>
#include <string.h>
#include <stdlib.h>
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

double pd_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int pd_threads(int requested)
{
    int t = requested;
    if (t <= 0) {
#ifdef _OPENMP
        t = omp_get_num_procs();
#else
        t = 1;
#endif
    }
    if (t < 1)
        t = 1;
    if (t > PD_MAX_THREADS)
        t = PD_MAX_THREADS;
    return t;
}

/* From this many factor entries the automatic precision is float: the solve
 * then reads half the bytes (below it the factor sits in cache anyway). */
#define PD_FLOAT_MIN_FACTOR 2000000

/* Below this many factor entries the solve stays serial: waking threads costs
 * more than the work (tens of microseconds a parallel region here). */
#define PD_PAR_MIN_FACTOR 100000

/* A subtree of the supernodal elimination tree solved by one thread. */
typedef struct pd_task {
    int first, root; /* supernodes first..root, contiguous (postorder) */
    int lim;         /* its last column: rows above it belong to the top part */
    int thread;
} pd_task;

struct pd_factor {
    cholmod_common c;
    int started;
    cholmod_sparse *A; /* K, upper triangle (stype 1), sorted columns */
    cholmod_factor *L;
    cholmod_dense *B, *X, *Y, *E; /* cholmod_solve2's input and reused workspace */

    /* components of the constraint graph, for the anchoring test */
    int *comp;
    int ncomp;
    double *reg; /* n: regularisation added to the diagonal */
    int reg_components, reg_vertices, reg_all;

    /* what the current analysis / factorization was made with */
    pd_ordering ordering;
    pd_backend backend;
    pd_precision precision;
    int analysed, factored;
    double t_analyse, t_factorize;
    double fl;        /* flops of the factorization (from the analysis) */
    int blas_threads; /* for large factorizations */

    /* kiri's supernodal solve */
    float *xf;      /* the float copy of the factor, in L->x itself (NULL: double) */
    int float_failed; /* a float step raised the energy: double from now on */
    double *dinv;   /* n: 1 / L_jj */
    double *y;      /* 3n: the permuted right-hand side, x then y then z */
    double *ws;     /* per thread: 3 * maxesize */
    int ws_threads;
    int *sparent;   /* nsuper */
    int *sfirst;    /* nsuper */
    double *sweight;
    int postordered;
    /* the partition for part_threads threads */
    int part_threads;
    pd_task *tasks;
    int ntasks;
    int *top;       /* supernodes solved serially, ascending */
    int ntop;
    int *topmap;    /* n: index of a top column in the accumulators, -1 otherwise */
    int *topcols;   /* ntopcols */
    int ntopcols;
    double *acc;    /* threads * 3 * ntopcols */
    double share;   /* of the factor in parallel tasks */
};

/* ------------------------------------------------------------------------ */
/* CHOLMOD errors: copied into the error record of the call in progress. */

static _Thread_local kiri_error *cholmod_err;
static _Atomic long cholmod_leaked;

long pd_cholmod_leaked(void) { return cholmod_leaked; }

static void cholmod_handler(int status, const char *file, int line, const char *message)
{
    if (status >= 0 || !cholmod_err)
        return;
    const char *what = status == CHOLMOD_OUT_OF_MEMORY ? "out of memory"
                       : status == CHOLMOD_TOO_LARGE   ? "problem too large"
                       : status == CHOLMOD_INVALID     ? "invalid input"
                       : status == CHOLMOD_NOT_INSTALLED ? "method not installed"
                                                         : "error";
    const char *base = file ? strrchr(file, '/') : NULL;
    kiri_error_set(cholmod_err, status == CHOLMOD_OUT_OF_MEMORY ? KIRI_ERR_NOMEM : KIRI_ERR_NUMERIC, NULL, 0,
                   0, "CHOLMOD %s: %s (%s:%d)", what, message ? message : "?",
                   base ? base + 1 : file ? file : "?", line);
}

static int factor_new(pd_solver *pd, kiri_error *err)
{
    pd_factor *f = kiri_calloc(1, sizeof *f);
    if (!f)
        return kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (solver factor)");
    cholmod_err = err;
    cholmod_start(&f->c);
    f->started = 1;
    f->c.print = 0;
    f->c.error_handler = cholmod_handler;
    f->ordering = -1;
    f->backend = -1;
    pd->f = f;
    return KIRI_OK;
}

static void free_kiri_solve(pd_factor *f)
{
    f->xf = NULL; /* lives in L->x */
    kiri_free(f->dinv), f->dinv = NULL;
    kiri_free(f->y), f->y = NULL;
    kiri_free(f->ws), f->ws = NULL;
    f->ws_threads = 0;
    kiri_free(f->sparent), f->sparent = NULL;
    kiri_free(f->sfirst), f->sfirst = NULL;
    kiri_free(f->sweight), f->sweight = NULL;
    kiri_free(f->tasks), f->tasks = NULL;
    kiri_free(f->top), f->top = NULL;
    kiri_free(f->topmap), f->topmap = NULL;
    kiri_free(f->topcols), f->topcols = NULL;
    kiri_free(f->acc), f->acc = NULL;
    f->ntasks = f->ntop = f->ntopcols = 0;
    f->part_threads = 0;
}

static void free_numeric(pd_factor *f)
{
    cholmod_free_factor(&f->L, &f->c);
    cholmod_free_dense(&f->B, &f->c);
    cholmod_free_dense(&f->X, &f->c);
    cholmod_free_dense(&f->Y, &f->c);
    cholmod_free_dense(&f->E, &f->c);
    free_kiri_solve(f);
    f->analysed = f->factored = 0;
}

void pd_factor_free(pd_factor **fp)
{
    if (!fp || !*fp)
        return;
    pd_factor *f = *fp;
    if (f->started) {
        free_numeric(f);
        cholmod_free_sparse(&f->A, &f->c);
        cholmod_finish(&f->c);
        cholmod_leaked = (long)f->c.malloc_count;
    }
    kiri_free(f->comp);
    kiri_free(f->reg);
    kiri_free(f);
    *fp = NULL;
}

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

static int build_pattern(pd_solver *pd, kiri_error *err)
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
    cholmod_err = err;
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

static int fill_values(pd_solver *pd, int reg_all, kiri_error *err)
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

/* ------------------------------------------------------------------------ */
/* kiri's supernodal solve: the elimination tree of supernodes, split into
 * subtrees for the threads (the top separators are solved serially). */

static int build_tree(pd_factor *f, kiri_error *err)
{
    cholmod_factor *L = f->L;
    int ns = (int)L->nsuper, n = (int)L->n;
    const int *super = L->super, *pi = L->pi, *Ls = L->s;
    free_kiri_solve(f);
    int *smap = kiri_malloc((size_t)n * sizeof(int));
    int *cnt = kiri_malloc((size_t)(ns ? ns : 1) * sizeof(int));
    f->sparent = kiri_malloc((size_t)(ns ? ns : 1) * sizeof(int));
    f->sfirst = kiri_malloc((size_t)(ns ? ns : 1) * sizeof(int));
    f->sweight = kiri_malloc((size_t)(ns ? ns : 1) * sizeof(double));
    f->y = kiri_malloc(3 * (size_t)n * sizeof(double));
    f->dinv = kiri_malloc((size_t)n * sizeof(double));
    f->topmap = kiri_malloc((size_t)n * sizeof(int));
    if (!smap || !cnt || !f->sparent || !f->sfirst || !f->sweight || !f->y || !f->dinv || !f->topmap) {
        kiri_free(smap);
        kiri_free(cnt);
        free_kiri_solve(f);
        return kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (supernodal tree)");
    }
    for (int s = 0; s < ns; s++)
        for (int j = super[s]; j < super[s + 1]; j++)
            smap[j] = s;
    for (int s = 0; s < ns; s++) {
        int nc = super[s + 1] - super[s], nr = pi[s + 1] - pi[s];
        f->sparent[s] = nr > nc ? smap[Ls[pi[s] + nc]] : -1;
        f->sfirst[s] = s;
        f->sweight[s] = (double)nr * nc - 0.5 * (double)nc * (nc - 1);
        cnt[s] = 1;
    }
    f->postordered = 1;
    for (int s = 0; s < ns; s++) {
        int p = f->sparent[s];
        if (p >= 0) {
            if (p <= s)
                f->postordered = 0;
            else {
                if (f->sfirst[s] < f->sfirst[p])
                    f->sfirst[p] = f->sfirst[s];
                cnt[p] += cnt[s];
            }
        }
    }
    for (int s = 0; s < ns && f->postordered; s++)
        if (s - f->sfirst[s] + 1 != cnt[s])
            f->postordered = 0;
    kiri_free(smap);
    kiri_free(cnt);
    return KIRI_OK;
}

typedef struct cand {
    int s;
    double w;
} cand;

static int cand_cmp(const void *a, const void *b)
{
    double x = ((const cand *)a)->w, y = ((const cand *)b)->w;
    return x < y ? 1 : x > y ? -1 : 0;
}

/* Choose subtrees for T threads: split the heaviest subtree at its root
 * until the estimated time (serial top part + the most loaded thread) stops
 * improving; keep the best split seen. */
static int build_partition(pd_factor *f, int T, kiri_error *err)
{
    cholmod_factor *L = f->L;
    int ns = (int)L->nsuper, n = (int)L->n;
    const int *super = L->super;
    kiri_free(f->tasks), f->tasks = NULL;
    kiri_free(f->top), f->top = NULL;
    kiri_free(f->topcols), f->topcols = NULL;
    kiri_free(f->acc), f->acc = NULL;
    kiri_free(f->ws), f->ws = NULL;
    f->ntasks = f->ntop = f->ntopcols = 0;
    f->share = 0;
    f->part_threads = T;
    size_t wsz = 3 * (L->maxesize ? L->maxesize : 1);
    f->ws = kiri_malloc((size_t)T * wsz * sizeof(double));
    f->ws_threads = T;
    if (!f->ws)
        goto nomem;
    if (T <= 1 || !f->postordered || ns < 2)
        return KIRI_OK;
    double *sub = kiri_malloc((size_t)ns * sizeof(double));
    int *head = kiri_malloc((size_t)ns * sizeof(int)), *next = kiri_malloc((size_t)ns * sizeof(int));
    cand *fr = kiri_malloc((size_t)ns * sizeof(cand));
    cand *best_fr = kiri_malloc((size_t)ns * sizeof(cand));
    char *istop = kiri_calloc((size_t)ns, 1);
    char *best_top = kiri_calloc((size_t)ns, 1);
    int rc = KIRI_OK;
    if (!sub || !head || !next || !fr || !best_fr || !istop || !best_top) {
        rc = kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (solve partition)");
        goto done;
    }
    double total = 0;
    for (int s = 0; s < ns; s++)
        head[s] = -1, sub[s] = f->sweight[s], total += f->sweight[s];
    for (int s = 0; s < ns; s++) {
        int p = f->sparent[s];
        if (p >= 0) {
            sub[p] += sub[s];
            next[s] = head[p];
            head[p] = s;
        }
    }
    int nf = 0;
    for (int s = 0; s < ns; s++)
        if (f->sparent[s] < 0)
            fr[nf++] = (cand){s, sub[s]};
    double topw = 0, best = total;
    int best_nf = 0;
    for (int it = 0; it < 256 && nf > 0; it++) {
        qsort(fr, (size_t)nf, sizeof *fr, cand_cmp);
        double bins[PD_MAX_THREADS] = {0};
        for (int q = 0; q < nf; q++) {
            int b = 0;
            for (int t = 1; t < T; t++)
                if (bins[t] < bins[b])
                    b = t;
            bins[b] += fr[q].w;
        }
        double mx = 0;
        for (int t = 0; t < T; t++)
            if (bins[t] > mx)
                mx = bins[t];
        double cost = topw + mx;
        if (cost < best * 0.999) {
            best = cost;
            best_nf = nf;
            memcpy(best_fr, fr, (size_t)nf * sizeof *fr);
            memcpy(best_top, istop, (size_t)ns);
        }
        /* split the heaviest */
        int s = fr[0].s;
        if (head[s] < 0)
            break;
        fr[0] = fr[--nf];
        istop[s] = 1;
        topw += f->sweight[s];
        for (int c = head[s]; c >= 0; c = next[c])
            fr[nf++] = (cand){c, sub[c]};
    }
    if (best_nf == 0)
        goto done; /* serial is best */
    f->tasks = kiri_malloc((size_t)best_nf * sizeof(pd_task));
    int ntop = 0;
    for (int s = 0; s < ns; s++)
        ntop += best_top[s];
    f->top = kiri_malloc((size_t)(ntop ? ntop : 1) * sizeof(int));
    if (!f->tasks || !f->top) {
        rc = kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (solve partition)");
        goto done;
    }
    /* assign (LPT again, same result as measured) */
    double bins[PD_MAX_THREADS] = {0};
    double par = 0;
    for (int q = 0; q < best_nf; q++) {
        int b = 0;
        for (int t = 1; t < T; t++)
            if (bins[t] < bins[b])
                b = t;
        bins[b] += best_fr[q].w;
        par += best_fr[q].w;
        int s = best_fr[q].s;
        f->tasks[q] = (pd_task){f->sfirst[s], s, super[s + 1] - 1, b};
    }
    f->ntasks = best_nf;
    f->share = total > 0 ? par / total : 0;
    int ncols = 0;
    for (int s = 0; s < ns; s++)
        if (best_top[s]) {
            f->top[f->ntop++] = s;
            ncols += super[s + 1] - super[s];
        }
    f->topcols = kiri_malloc((size_t)(ncols ? ncols : 1) * sizeof(int));
    f->acc = kiri_malloc((size_t)T * 3 * (size_t)(ncols ? ncols : 1) * sizeof(double));
    if (!f->topcols || !f->acc) {
        rc = kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (solve partition)");
        goto done;
    }
    for (int j = 0; j < n; j++)
        f->topmap[j] = -1;
    for (int q = 0; q < f->ntop; q++) {
        int s = f->top[q];
        for (int j = super[s]; j < super[s + 1]; j++) {
            f->topmap[j] = f->ntopcols;
            f->topcols[f->ntopcols++] = j;
        }
    }
done:
    kiri_free(sub);
    kiri_free(head);
    kiri_free(next);
    kiri_free(fr);
    kiri_free(best_fr);
    kiri_free(istop);
    kiri_free(best_top);
    if (rc) {
        kiri_free(f->tasks), f->tasks = NULL;
        f->ntasks = 0;
        f->ntop = 0;
    }
    return rc;
nomem:
    return kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (solve workspace)");
}

/* The kernels, for double and float factor values. y holds the three
 * permuted right-hand sides interleaved (x y z of a row in one cache line);
 * dinv the inverse diagonal of L; rows above lim go to the accumulators
 * (interleaved too). The dense parts work on local copies laid out by
 * coordinate, so their loops vectorise. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
/* AVX2 and FMA where the machine has them (measured 15-20% faster solves). */
#define PD_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define PD_CLONES
#endif

#define PD_KERNELS(SUF, T)                                                                          \
    PD_CLONES static void fwd_##SUF(const cholmod_factor *L, const T *Lx, const double *dinv, int s,         \
                          double *y, int lim, const int *topmap, double *acc, double *ws)          \
    {                                                                                              \
        const int *super = L->super, *pi = L->pi, *px = L->px, *Ls = L->s;                         \
        int k1 = super[s], nc = super[s + 1] - k1, psi = pi[s], nr = pi[s + 1] - psi, m = nr - nc; \
        const T *X = Lx + px[s];                                                                   \
        double *z = y + 3 * (size_t)k1;                                                            \
        double *t0 = ws, *t1 = ws + m, *t2 = ws + 2 * m;                                           \
        if (m)                                                                                     \
            memset(ws, 0, 3 * (size_t)m * sizeof(double));                                        \
        for (int jj = 0; jj < nc; jj++) {                                                          \
            const T *col = X + (size_t)jj * nr;                                                    \
            double id = dinv[k1 + jj];                                                             \
            double a = z[3 * jj] * id, b = z[3 * jj + 1] * id, c = z[3 * jj + 2] * id;             \
            z[3 * jj] = a, z[3 * jj + 1] = b, z[3 * jj + 2] = c;                                   \
            for (int ii = jj + 1; ii < nc; ii++) {                                                 \
                double l = col[ii];                                                                \
                z[3 * ii] -= l * a, z[3 * ii + 1] -= l * b, z[3 * ii + 2] -= l * c;                \
            }                                                                                      \
            const T *off = col + nc;                                                               \
            _Pragma("omp simd") for (int r = 0; r < m; r++)                                        \
            {                                                                                      \
                double l = off[r];                                                                 \
                t0[r] += l * a, t1[r] += l * b, t2[r] += l * c;                                    \
            }                                                                                      \
        }                                                                                          \
        if (m == 0)                                                                                \
            return;                                                                                \
        const int *rows = Ls + psi + nc;                                                           \
        int r = 0;                                                                                 \
        for (; r < m && rows[r] <= lim; r++) {                                                     \
            double *q = y + 3 * (size_t)rows[r];                                                   \
            q[0] -= t0[r], q[1] -= t1[r], q[2] -= t2[r];                                           \
        }                                                                                          \
        for (; r < m; r++) {                                                                       \
            double *q = acc + 3 * (size_t)topmap[rows[r]];                                         \
            q[0] += t0[r], q[1] += t1[r], q[2] += t2[r];                                           \
        }                                                                                          \
    }                                                                                              \
    PD_CLONES static void bwd_##SUF(const cholmod_factor *L, const T *Lx, const double *dinv, int s,         \
                          double *y, double *ws)                                                   \
    {                                                                                              \
        const int *super = L->super, *pi = L->pi, *px = L->px, *Ls = L->s;                         \
        int k1 = super[s], nc = super[s + 1] - k1, psi = pi[s], nr = pi[s + 1] - psi, m = nr - nc; \
        const T *X = Lx + px[s];                                                                   \
        double *g0 = ws, *g1 = ws + m, *g2 = ws + 2 * m;                                           \
        const int *rows = Ls + psi + nc;                                                           \
        for (int r = 0; r < m; r++) {                                                              \
            const double *q = y + 3 * (size_t)rows[r];                                             \
            g0[r] = q[0], g1[r] = q[1], g2[r] = q[2];                                              \
        }                                                                                          \
        double *z = y + 3 * (size_t)k1;                                                            \
        for (int jj = nc - 1; jj >= 0; jj--) {                                                     \
            const T *col = X + (size_t)jj * nr;                                                    \
            double s0 = 0, s1 = 0, s2 = 0;                                                         \
            const T *off = col + nc;                                                               \
            _Pragma("omp simd reduction(+ : s0, s1, s2)") for (int r = 0; r < m; r++)              \
            {                                                                                      \
                double l = off[r];                                                                 \
                s0 += l * g0[r], s1 += l * g1[r], s2 += l * g2[r];                                 \
            }                                                                                      \
            for (int ii = jj + 1; ii < nc; ii++) {                                                 \
                double l = col[ii];                                                                \
                s0 += l * z[3 * ii], s1 += l * z[3 * ii + 1], s2 += l * z[3 * ii + 2];             \
            }                                                                                      \
            double id = dinv[k1 + jj];                                                             \
            z[3 * jj] = (z[3 * jj] - s0) * id;                                                     \
            z[3 * jj + 1] = (z[3 * jj + 1] - s1) * id;                                             \
            z[3 * jj + 2] = (z[3 * jj + 2] - s2) * id;                                             \
        }                                                                                          \
    }

PD_KERNELS(d, double)
PD_KERNELS(f, float)

static void kiri_solve(pd_factor *f, int T)
{
    const cholmod_factor *L = f->L;
    int n = (int)L->n, ns = (int)L->nsuper;
    double *y = f->y;
    const double *Lxd = L->x, *dinv = f->dinv;
    const float *Lxf = f->xf;
    size_t wsz = 3 * (L->maxesize ? L->maxesize : 1);
    int nacc = f->ntopcols;
#define FWD(s, lim, acc, ws)                                                                       \
    (Lxf ? fwd_f(L, Lxf, dinv, s, y, lim, f->topmap, acc, ws) : fwd_d(L, Lxd, dinv, s, y, lim, f->topmap, acc, ws))
#define BWD(s, ws) (Lxf ? bwd_f(L, Lxf, dinv, s, y, ws) : bwd_d(L, Lxd, dinv, s, y, ws))
    if (f->ntasks == 0 || T <= 1 || T != f->part_threads || L->xsize < PD_PAR_MIN_FACTOR) {
        for (int s = 0; s < ns; s++)
            FWD(s, n, NULL, f->ws);
        for (int s = ns - 1; s >= 0; s--)
            BWD(s, f->ws);
        return;
    }
    memset(f->acc, 0, (size_t)T * 3 * (size_t)nacc * sizeof(double));
#pragma omp parallel num_threads(T)
    {
        /* the team may be smaller than asked (nested, dynamic): tasks go round it */
        int t = 0, nthr = 1;
#ifdef _OPENMP
        t = omp_get_thread_num();
        nthr = omp_get_num_threads();
#endif
        double *ws = f->ws + (size_t)t * wsz, *acc = f->acc + (size_t)t * 3 * (size_t)nacc;
        for (int q = 0; q < f->ntasks; q++) {
            if (f->tasks[q].thread % nthr != t)
                continue;
            for (int s = f->tasks[q].first; s <= f->tasks[q].root; s++)
                FWD(s, f->tasks[q].lim, acc, ws);
        }
    }
    for (int q = 0; q < nacc; q++) {
        double *yj = y + 3 * (size_t)f->topcols[q];
        for (int t = 0; t < T; t++) {
            const double *acc = f->acc + (size_t)t * 3 * (size_t)nacc + 3 * (size_t)q;
            yj[0] -= acc[0], yj[1] -= acc[1], yj[2] -= acc[2];
        }
    }
    for (int q = 0; q < f->ntop; q++)
        FWD(f->top[q], n, NULL, f->ws);
    for (int q = f->ntop - 1; q >= 0; q--)
        BWD(f->top[q], f->ws);
#pragma omp parallel num_threads(T)
    {
        int t = 0, nthr = 1;
#ifdef _OPENMP
        t = omp_get_thread_num();
        nthr = omp_get_num_threads();
#endif
        double *ws = f->ws + (size_t)t * wsz;
        for (int q = 0; q < f->ntasks; q++) {
            if (f->tasks[q].thread % nthr != t)
                continue;
            for (int s = f->tasks[q].root; s >= f->tasks[q].first; s--)
                BWD(s, ws);
        }
    }
#undef FWD
#undef BWD
}

/* ------------------------------------------------------------------------ */

static int set_ordering(pd_factor *f, pd_ordering o)
{
    f->c.nmethods = 1;
    f->c.postorder = 1;
    switch (o) {
    case PD_ORDER_METIS: f->c.method[0].ordering = CHOLMOD_METIS; break;
    case PD_ORDER_NESDIS: f->c.method[0].ordering = CHOLMOD_NESDIS; break;
    default: f->c.method[0].ordering = CHOLMOD_AMD; break;
    }
    return 0;
}

/* The smallest pivot relative to its diagonal entry of K: tiny means the
 * matrix is singular in all but rounding. */
static double min_pivot_ratio(const pd_factor *f)
{
    const cholmod_factor *L = f->L;
    const cholmod_sparse *A = f->A;
    const int *Ap = A->p, *perm = L->Perm;
    const double *Ax = A->x, *Lx = L->x;
    double worst = INFINITY;
    int n = (int)L->n;
    if (L->is_super) {
        const int *super = L->super, *pi = L->pi, *px = L->px;
        for (int s = 0; s < (int)L->nsuper; s++) {
            int nr = pi[s + 1] - pi[s];
            for (int j = super[s]; j < super[s + 1]; j++) {
                double d = Lx[px[s] + (size_t)(j - super[s]) * nr + (j - super[s])];
                double k = Ax[Ap[perm[j] + 1] - 1];
                double r = k > 0 ? d * d / k : 0;
                if (r < worst)
                    worst = r;
            }
        }
    } else {
        const int *Lp = L->p;
        for (int j = 0; j < n; j++) {
            double d = Lx[Lp[j]];
            if (L->is_ll)
                d *= d;
            double k = Ax[Ap[perm[j] + 1] - 1];
            double r = k > 0 ? d / k : 0;
            if (r < worst)
                worst = r;
        }
    }
    return worst;
}

/* Debian's CHOLMOD opens an OpenMP region of 4 threads around small loops
 * for every supernode (clearing maps and blocks), which on 2 cores costs
 * more than the loops: run those regions inactive, one thread each. The BLAS
 * keeps its own threads. */
static int serial_openmp_begin(void)
{
#ifdef _OPENMP
    int levels = omp_get_max_active_levels();
    omp_set_max_active_levels(0);
    return levels;
#else
    return 0;
#endif
}

static void serial_openmp_end(int levels)
{
#ifdef _OPENMP
    omp_set_max_active_levels(levels);
#else
    (void)levels;
#endif
}

/* OpenBLAS's threads spin (sched_yield) for a while after every call they
 * take part in; for a small factorization that costs more than it saves and
 * steals the core the iterations need. Found at run time: any BLAS works. */
typedef void (*blas_set_fn)(int);
typedef int (*blas_get_fn)(void);

/* Set OpenBLAS's thread count (when it is the BLAS); returns the old one. */
static int blas_threads(int n)
{
    blas_set_fn set;
    blas_get_fn get;
    void *a = dlsym(RTLD_DEFAULT, "openblas_set_num_threads");
    void *b = dlsym(RTLD_DEFAULT, "openblas_get_num_threads");
    if (!a || !b)
        return 0;
    memcpy(&set, &a, sizeof set);
    memcpy(&get, &b, sizeof get);
    int old = get();
    if (n > 0)
        set(n);
    return old;
}

/* The float32 copy of the factor for the per-iteration solves, written over
 * the front half of L->x (through memcpy, so no aliasing), the back half's
 * pages handed back to the system: no extra memory. CHOLMOD rewrites all of
 * L->x when it factorizes again. */
static void to_float_in_place(pd_factor *f)
{
    cholmod_factor *L = f->L;
    size_t n = L->xsize;
    char *base = L->x;
    double in[512];
    float out[512];
    for (size_t i = 0; i < n; i += 512) {
        size_t k = n - i < 512 ? n - i : 512;
        memcpy(in, base + 8 * i, k * sizeof(double));
        for (size_t q = 0; q < k; q++)
            out[q] = (float)in[q];
        memcpy(base + 4 * i, out, k * sizeof(float));
    }
    long page = sysconf(_SC_PAGESIZE);
    if (page > 0) {
        uintptr_t lo = ((uintptr_t)base + 4 * n + (uintptr_t)page - 1) & ~((uintptr_t)page - 1);
        uintptr_t hi = ((uintptr_t)base + 8 * n) & ~((uintptr_t)page - 1);
        if (hi > lo)
            madvise((void *)lo, hi - lo, MADV_DONTNEED);
    }
    f->xf = (float *)(void *)base;
}

int pd_factor_is_float(const pd_solver *pd) { return pd->f && pd->f->xf; }

void pd_factor_float_failed(pd_solver *pd)
{
    if (pd->f)
        pd->f->float_failed = 1;
}

static int factorize(pd_solver *pd, int reg_all, kiri_error *err)
{
    pd_factor *f = pd->f;
    int rc = fill_values(pd, reg_all, err);
    if (rc)
        return rc;
    cholmod_err = err;
    double t0 = pd_now();
    int levels = serial_openmp_begin();
    /* flops from the analysis: below ~1e8 one BLAS thread is faster (measured) */
    int old_blas = blas_threads(f->fl < 1e8 ? 1 : f->blas_threads);
    int ok = cholmod_factorize(f->A, f->L, &f->c);
    blas_threads(old_blas);
    serial_openmp_end(levels);
    f->t_factorize += pd_now() - t0;
    pd->n_factorize++;
    if (!ok || f->c.status < 0) {
        if (err && err->status == KIRI_OK)
            kiri_error_set(err, KIRI_ERR_NUMERIC, NULL, 0, 0, "CHOLMOD factorization failed (status %d)",
                           f->c.status);
        return err ? err->status : KIRI_ERR_NUMERIC;
    }
    if (f->L->minor < f->L->n || min_pivot_ratio(f) < 1e-12) {
        if (!reg_all)
            return factorize(pd, 1, err); /* regularise every component once */
        int col = f->L->minor < f->L->n ? ((int *)f->L->Perm)[f->L->minor] : -1;
        return kiri_error_set(err, KIRI_ERR_NUMERIC, NULL, 0, 0,
                              "matrix not positive definite even regularised (point %d)", col);
    }
    return KIRI_OK;
}

int pd_factor_prepare(pd_solver *pd, const pd_settings *s, pd_report *rep, kiri_error *err)
{
    int rc;
    if (!pd->f && (rc = factor_new(pd, err)))
        return rc;
    pd_factor *f = pd->f;
    cholmod_err = err;
    f->t_analyse = f->t_factorize = 0;
    int analysed = 0, factored = 0;
    pd_backend be = s->backend == PD_SOLVE_AUTO ? PD_SOLVE_KIRI : s->backend;
    pd_ordering ord = s->ordering;
    if (ord == PD_ORDER_AUTO)
        ord = pd->n < PD_METIS_MIN_N ? PD_ORDER_AMD : PD_ORDER_METIS;
    pd_precision prec = be == PD_SOLVE_KIRI ? s->precision : PD_PREC_DOUBLE;
    if (pd->structure_dirty) {
        free_numeric(f);
        if ((rc = build_pattern(pd, err)))
            return rc;
        pd->structure_dirty = 0;
        pd->values_dirty = 1;
    }
    if (!f->L || ord != f->ordering || be != f->backend) {
        free_numeric(f);
        set_ordering(f, ord);
        f->c.supernodal = be == PD_SOLVE_CHOLMOD_SIMPLICIAL ? CHOLMOD_SIMPLICIAL : CHOLMOD_SUPERNODAL;
        double t0 = pd_now();
        f->L = cholmod_analyze(f->A, &f->c);
        f->t_analyse = pd_now() - t0;
        pd->n_analyse++;
        if (!f->L) {
            if (err && err->status == KIRI_OK)
                kiri_error_set(err, KIRI_ERR_NUMERIC, NULL, 0, 0, "CHOLMOD analysis failed (status %d)",
                               f->c.status);
            return err ? err->status : KIRI_ERR_NUMERIC;
        }
        f->ordering = ord;
        f->backend = be;
        f->fl = f->c.fl;
        if (be == PD_SOLVE_KIRI && (rc = build_tree(f, err)))
            return rc;
        analysed = 1;
        pd->values_dirty = 1;
    }
    f->blas_threads = pd_threads(s->threads);
    if (prec == PD_PREC_AUTO)
        prec = f->L->xsize >= PD_FLOAT_MIN_FACTOR && !f->float_failed ? PD_PREC_FLOAT : PD_PREC_DOUBLE;
    if (pd->values_dirty || !f->factored || (f->xf && prec == PD_PREC_DOUBLE)) {
        /* (the float copy lives in L->x: back to double means factorizing again) */
        f->factored = 0;
        f->xf = NULL;
        if ((rc = factorize(pd, 0, err)))
            return rc;
        factored = 1;
        f->precision = PD_PREC_DOUBLE;
        if (be == PD_SOLVE_KIRI) {
            const cholmod_factor *L = f->L;
            const int *super = L->super, *pi = L->pi, *px = L->px;
            const double *x = L->x;
            for (size_t q = 0; q < L->nsuper; q++) {
                int nr = pi[q + 1] - pi[q];
                for (int j = super[q]; j < super[q + 1]; j++)
                    f->dinv[j] = 1 / x[px[q] + (size_t)(j - super[q]) * nr + (j - super[q])];
            }
        }
        f->factored = 1;
        pd->values_dirty = 0;
    }
    if (prec == PD_PREC_FLOAT && !f->xf) {
        to_float_in_place(f);
        f->precision = PD_PREC_FLOAT;
    }
    int T = pd_threads(s->threads);
    if (be == PD_SOLVE_KIRI && f->part_threads != T && (rc = build_partition(f, T, err)))
        return rc;
    if (rep) {
        rep->analysed = analysed;
        rep->factorized = factored;
        rep->t_analyse = f->t_analyse;
        rep->t_factorize = f->t_factorize;
    }
    return KIRI_OK;
}

int pd_factor_solve(pd_solver *pd, double *r, int threads, double *dmax, kiri_error *err)
{
    pd_factor *f = pd->f;
    int n = pd->n;
    const int *perm = f->L->Perm;
    cholmod_err = err;
    if (f->backend == PD_SOLVE_KIRI) {
        double *y = f->y;
        for (int k = 0; k < n; k++) {
            const double *q = r + 3 * (size_t)perm[k];
            y[3 * k] = q[0], y[3 * k + 1] = q[1], y[3 * k + 2] = q[2];
        }
        kiri_solve(f, pd_threads(threads));
        double mx = 0;
        for (int k = 0; k < n; k++) {
            double *q = r + 3 * (size_t)perm[k];
            const double *z = y + 3 * k;
            double d2 = z[0] * z[0] + z[1] * z[1] + z[2] * z[2];
            if (d2 > mx)
                mx = d2;
            q[0] = z[0], q[1] = z[1], q[2] = z[2];
        }
        if (dmax)
            *dmax = sqrt(mx);
        return KIRI_OK;
    }
    if (!f->B) {
        f->B = cholmod_allocate_dense((size_t)n, 3, (size_t)n, CHOLMOD_REAL, &f->c);
        if (!f->B)
            return kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (CHOLMOD rhs)");
    }
    double *b = f->B->x;
    for (int i = 0; i < n; i++)
        for (int c = 0; c < 3; c++)
            b[(size_t)c * n + i] = r[3 * (size_t)i + c];
    if (!cholmod_solve2(CHOLMOD_A, f->L, f->B, NULL, &f->X, NULL, &f->Y, &f->E, &f->c)) {
        if (err && err->status == KIRI_OK)
            kiri_error_set(err, KIRI_ERR_NUMERIC, NULL, 0, 0, "CHOLMOD solve failed (status %d)", f->c.status);
        return err ? err->status : KIRI_ERR_NUMERIC;
    }
    const double *x = f->X->x;
    double mx = 0;
    for (int i = 0; i < n; i++) {
        double *q = r + 3 * (size_t)i, d2 = 0;
        for (int c = 0; c < 3; c++) {
            q[c] = x[(size_t)c * n + i];
            d2 += q[c] * q[c];
        }
        if (d2 > mx)
            mx = d2;
    }
    if (dmax)
        *dmax = sqrt(mx);
    return KIRI_OK;
}

void pd_factor_fill_report(const pd_solver *pd, pd_report *rep)
{
    const pd_factor *f = pd->f;
    if (!f || !f->L)
        return;
    const cholmod_factor *L = f->L;
    rep->ordering = f->ordering;
    rep->backend = f->backend;
    rep->precision = f->precision;
    rep->supernodal = L->is_super;
    rep->regularised_components = f->reg_components;
    rep->regularised_vertices = f->reg_vertices;
    rep->regularised = f->reg_components > 0;
    if (L->is_super) {
        rep->nnz_factor = (double)L->xsize;
        rep->factor_bytes = (double)L->xsize * (f->xf ? 4 : 8) + (double)L->ssize * 4 +
                            (double)L->nsuper * 12;
    } else {
        double nz = 0;
        const int *Lnz = L->nz;
        for (size_t j = 0; j < L->n; j++)
            nz += Lnz[j];
        rep->nnz_factor = nz;
        rep->factor_bytes = nz * 12 + (double)L->n * 8;
    }
    rep->parallel_tasks = f->ntasks;
    rep->parallel_share = f->share;
}
