/* solver_chol.c - kiri's numeric Cholesky factorization of the global matrix:
 * multifrontal over CHOLMOD's supernodal symbolic factor, the dense work of
 * small fronts in kiri's own kernels (solver_dense.c) and of large ones in
 * LAPACK/BLAS (dpotrf, dtrsm, dsyrk), written into CHOLMOD's own layout so
 * every solve (kiri's, or cholmod_solve2) reads it unchanged.
 *
 * Why not cholmod_factorize: on these sheets most of its time is
 * per-supernode overhead, not arithmetic; the front of a 2D nested
 * dissection is a few dense blocks a BLAS does at full speed. The method is
 * the textbook multifrontal one (Duff & Reid 1983; Liu 1992, "The
 * multifrontal method for sparse matrix solution: theory and practice"):
 * each supernode assembles its rows of K and its children's update matrices
 * (extend-add) into a front, factors its columns and leaves the Schur
 * complement for its parent on a stack. Subtrees of the supernodal tree run
 * on separate threads, each with its own stack; the separators above them
 * run after, their large fronts split over two threads (dense_update). */
#include "solver/linsolve/ls_kiri_int.h"

#include "base/alloc.h"

#include <math.h>
#include <string.h>

/* LAPACK and BLAS, Fortran interface (as CHOLMOD calls them). */
void dpotrf_(const char *uplo, const int *n, double *a, const int *lda, int *info);
void dtrsm_(const char *side, const char *uplo, const char *transa, const char *diag, const int *m,
            const int *n, const double *alpha, const double *a, const int *lda, double *b, const int *ldb);
void dgemm_(const char *ta, const char *tb, const int *m, const int *n, const int *k, const double *alpha,
            const double *a, const int *lda, const double *b, const int *ldb, const double *beta, double *c,
            const int *ldc);
void dsyrk_(const char *uplo, const char *trans, const int *n, const int *k, const double *alpha,
            const double *a, const int *lda, const double *beta, double *c, const int *ldc);

int pd_dense_max_rows = 300;

void pd_chol_free(pd_kfactor *f)
{
    kiri_free(f->cp), f->cp = NULL;
    kiri_free(f->ci), f->ci = NULL;
    kiri_free(f->cq), f->cq = NULL;
    kiri_free(f->kid_p), f->kid_p = NULL;
    kiri_free(f->kid), f->kid = NULL;
    kiri_huge_free(f->stack), f->stack = NULL;
    kiri_free(f->map), f->map = NULL;
    kiri_free(f->uptr), f->uptr = NULL;
    kiri_free(f->arena_off), f->arena_off = NULL;
    kiri_huge_free(f->fbuf), f->fbuf = NULL;
    pd_split_free(&f->csplit);
    f->stack_size = 0;
    f->chol_threads = 0;
    f->chol_ready = 0;
}

static size_t upd_size(const cholmod_factor *L, int s)
{
    const int *super = L->super, *pi = L->pi;
    size_t m = (size_t)(pi[s + 1] - pi[s]) - (size_t)(super[s + 1] - super[s]);
    return m * m;
}

/* The lower triangle of P A P^T by columns, diagonal included (column j:
 * rows i >= j), A the upper triangle, iperm the inverse order: Lp (n + 1),
 * and *Li, *Lq allocated, Lq each entry's position in A; fill is n ints of
 * scratch. Returns -1 when out of memory. */
static int lower_pattern(const pd_csc *A, const int *iperm, int *Lp, int **Li_out, int **Lq_out, int *fill)
{
    int n = A->n;
    const int *Ap = A->p, *Ai = A->i;
    memset(Lp, 0, ((size_t)n + 1) * sizeof *Lp);
    for (int j = 0; j < n; j++)
        for (int q = Ap[j]; q < Ap[j + 1]; q++) {
            int a = iperm[Ai[q]], b = iperm[j];
            Lp[(a < b ? a : b) + 1]++;
        }
    for (int j = 0; j < n; j++)
        Lp[j + 1] += Lp[j];
    int *Li = kiri_malloc(((size_t)Lp[n] + 1) * sizeof *Li);
    int *Lq = kiri_malloc(((size_t)Lp[n] + 1) * sizeof *Lq);
    if (!Li || !Lq) {
        kiri_free(Li);
        kiri_free(Lq);
        return -1;
    }
    memcpy(fill, Lp, (size_t)n * sizeof *fill);
    for (int j = 0; j < n; j++)
        for (int q = Ap[j]; q < Ap[j + 1]; q++) {
            int a = iperm[Ai[q]], b = iperm[j];
            int at = fill[a < b ? a : b]++;
            Li[at] = a < b ? b : a;
            Lq[at] = q;
        }
    *Li_out = Li;
    *Lq_out = Lq;
    return 0;
}

int pd_chol_analyse(pd_kfactor *f, const pd_csc *A, kiri_error *err)
{
    pd_chol_free(f);
    const cholmod_factor *L = f->L;
    if (!L->is_super || !f->postordered)
        return KIRI_OK; /* CHOLMOD factorizes this one */
    int n = (int)L->n, ns = (int)L->nsuper;
    const int *perm = L->Perm;
    int *iperm = kiri_malloc((size_t)n * sizeof *iperm);
    f->cp = kiri_malloc(((size_t)n + 1) * sizeof *f->cp);
    f->kid_p = kiri_calloc((size_t)ns + 1, sizeof *f->kid_p);
    f->kid = kiri_malloc((size_t)(ns ? ns : 1) * sizeof *f->kid);
    f->uptr = kiri_malloc((size_t)(ns ? ns : 1) * sizeof *f->uptr);
    int *at = kiri_malloc((size_t)n * sizeof *at); /* fill positions, twice */
    if (iperm)
        for (int k = 0; k < n; k++)
            iperm[perm[k]] = k;
    /* K's lower triangle in the factor's order, each entry pointing at its
     * value in A (upper, original order): refactoring only gathers values */
    if (!iperm || !at || !f->cp || !f->kid_p || !f->kid || !f->uptr ||
        lower_pattern(A, iperm, f->cp, &f->ci, &f->cq, at)) {
        kiri_free(iperm);
        kiri_free(at);
        pd_chol_free(f);
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (factorization)");
    }
    kiri_free(iperm);
    /* children of each supernode, ascending (the order they finish in) */
    for (int s = 0; s < ns; s++)
        if (f->sparent[s] >= 0)
            f->kid_p[f->sparent[s] + 1]++;
    for (int s = 0; s < ns; s++)
        f->kid_p[s + 1] += f->kid_p[s];
    memcpy(at, f->kid_p, (size_t)(ns < n ? ns : n) * sizeof *at);
    for (int s = 0; s < ns; s++)
        if (f->sparent[s] >= 0)
            f->kid[at[f->sparent[s]]++] = s;
    kiri_free(at);
    f->chol_ready = 1;
    return KIRI_OK;
}

static int member(const char *in, int s, int want) { return !in || (in[s] != 0) == want; }

/* The peak of an update-matrix stack over supernodes first..last (those
 * with in[s] == want; in NULL: all), children outside the set not on it. */
static size_t stack_peak(const pd_kfactor *f, int first, int last, const char *in, int want)
{
    const cholmod_factor *L = f->L;
    size_t top = 0, peak = 0;
    for (int s = first; s <= last; s++) {
        if (!member(in, s, want))
            continue;
        size_t base = top;
        for (int q = f->kid_p[s]; q < f->kid_p[s + 1]; q++)
            if (member(in, f->kid[q], want))
                base -= upd_size(L, f->kid[q]);
        size_t u = upd_size(L, s);
        if (top + u > peak)
            peak = top + u;
        top = base + u;
    }
    return peak;
}

/* The largest front (rows x columns) among supernodes s with in[s] == want
 * (in NULL: all). */
static size_t max_front(const cholmod_factor *L, const char *in, int want)
{
    const int *super = L->super, *pi = L->pi;
    size_t mx = 1;
    for (int s = 0; s < (int)L->nsuper; s++)
        if (member(in, s, want)) {
            size_t sz = (size_t)(pi[s + 1] - pi[s]) * (size_t)(super[s + 1] - super[s]);
            mx = sz > mx ? sz : mx;
        }
    return mx;
}

/* The subtrees for T threads (weighted by the flops of their fronts), each
 * with its own stack, and a stack for the separators above them. */
static int plan(pd_kfactor *f, int T, kiri_error *err)
{
    const cholmod_factor *L = f->L;
    const int *super = L->super, *pi = L->pi;
    int ns = (int)L->nsuper;
    pd_split_free(&f->csplit);
    kiri_free(f->arena_off), f->arena_off = NULL;
    f->chol_threads = 0;
    int rc = KIRI_OK;
    double *w = kiri_malloc((size_t)(ns ? ns : 1) * sizeof *w);
    if (!w)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (factorization plan)");
    double flops = 0;
    for (int s = 0; s < ns; s++) {
        double nc = super[s + 1] - super[s], m = pi[s + 1] - pi[s] - nc;
        w[s] = nc * nc * nc / 3 + m * nc * nc + m * m * nc + m * m; /* potrf, trsm, syrk, extend-add */
        flops += w[s];
    }
    f->chol_threads = T; /* what was asked; the plan may use fewer */
    if (flops < PD_PAR_MIN_FLOPS)
        T = 1;
    if (T > 1 && (rc = pd_tree_split(ns, f->sparent, w, T, &f->csplit, err)))
        goto out;
    int na = f->csplit.n + 1; /* the subtrees' stacks, then the top's */
    f->arena_off = kiri_malloc((size_t)(na + 1) * sizeof *f->arena_off);
    if (!f->arena_off) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (factorization plan)");
        goto out;
    }
    size_t total = 0;
    for (int q = 0; q < f->csplit.n; q++) {
        int r = f->csplit.root[q];
        f->arena_off[q] = total;
        total += stack_peak(f, f->sfirst[r], r, NULL, 0);
    }
    f->arena_off[na - 1] = total;
    total += f->csplit.n ? stack_peak(f, 0, ns - 1, f->csplit.istop, 1) : stack_peak(f, 0, ns - 1, NULL, 0);
    f->arena_off[na] = total;
    f->stack_size = total;
    f->chol_par = T > 1;
    /* float mode's front buffers: one per thread for the subtrees, one for the top */
    f->front_sub = f->csplit.n ? max_front(L, f->csplit.istop, 0) : 0;
    f->front_top = f->csplit.n ? max_front(L, f->csplit.istop, 1) : max_front(L, NULL, 0);
out:
    if (rc)
        f->chol_threads = 0;
    kiri_free(w);
    return rc;
}

/* L21 = A21 L11^-T and U -= L21 L21^T for a front of nr rows and nc
 * columns; with par, on two threads: the rows of the solve in halves, and
 * the update in a block split so both do the same work (rows a.. against
 * all: syrk of the lower-right part on one, syrk of the upper-left plus the
 * gemm below it on the other; a = 0.29 m equalises them). */
static void dense_update(double *X, int nr, int nc, int m, double *U, int par)
{
    const double one = 1, mone = -1;
    double *B = X + nc;
    if (!par) {
        dtrsm_("R", "L", "T", "N", &m, &nc, &one, X, &nr, B, &nr);
        dsyrk_("L", "N", &m, &nc, &mone, B, &nr, &one, U, &m);
        return;
    }
    int h = m / 2, a = (int)(0.29 * m), ma = m - a;
#pragma omp parallel num_threads(2)
    {
        int t, nthr;
        kiri_team(&t, &nthr);
        if (nthr < 2) {
            dtrsm_("R", "L", "T", "N", &m, &nc, &one, X, &nr, B, &nr);
            dsyrk_("L", "N", &m, &nc, &mone, B, &nr, &one, U, &m);
        } else {
            int r0 = t ? h : 0, rm = t ? m - h : h;
            dtrsm_("R", "L", "T", "N", &rm, &nc, &one, X, &nr, B + r0, &nr);
#pragma omp barrier
            if (t == 0) {
                dsyrk_("L", "N", &a, &nc, &mone, B, &nr, &one, U, &m);
                dgemm_("N", "T", &ma, &a, &nc, &mone, B + a, &nr, B, &nr, &one, U + a, &m);
            } else {
                dsyrk_("L", "N", &ma, &nc, &mone, B + a, &nr, &one, U + a + (size_t)a * m, &m);
            }
        }
    }
}

/* Supernode s: assemble, factor, leave its update matrix on the stack
 * (arena, *top doubles used). Children on this stack are popped; those on
 * other stacks (the roots of subtrees done by threads) are read in place.
 * Returns 0, or the 1-based column of s where K is not positive definite. */
/* The per-thread results of the fronts: the smallest pivot relative to its
 * diagonal entry of K (tiny: singular in all but rounding). */
typedef struct front_out {
    double min_pivot;
} front_out;

static int front(pd_kfactor *f, int s, double *arena, size_t *top, int *map, int *rel, int par, double *xbuf,
                 front_out *out)
{
    cholmod_factor *L = f->L;
    const int *super = L->super, *pi = L->pi, *px = L->px, *Ls = L->s;
    const double *Ax = f->K->x;
    int k0 = super[s], nc = super[s + 1] - k0, nr = pi[s + 1] - pi[s], m = nr - nc;
    const int *rows = Ls + pi[s];
    /* in float mode the front is built in xbuf and only its float copy kept */
    double *X = xbuf ? xbuf : f->Lx + px[s];
    for (int i = 0; i < nr; i++)
        map[rows[i]] = i;
    memset(X, 0, (size_t)nr * nc * sizeof *X);
    double *U = arena + *top;
    for (int j = 0; j < m; j++) /* the lower triangle is all that is read */
        memset(U + (size_t)j * m + j, 0, (size_t)(m - j) * sizeof *U);
    for (int j = 0; j < nc; j++) {
        double *col = X + (size_t)j * nr;
        for (int q = f->cp[k0 + j]; q < f->cp[k0 + j + 1]; q++)
            col[map[f->ci[q]]] += Ax[f->cq[q]];
    }
    /* extend-add: the children's update matrices hold rows of s only */
    size_t base = *top;
    for (int q = f->kid_p[s]; q < f->kid_p[s + 1]; q++) {
        int c = f->kid[q];
        int cnc = super[c + 1] - super[c], mc = pi[c + 1] - pi[c] - cnc;
        const int *crows = Ls + pi[c] + cnc;
        const double *Uc = f->uptr[c];
        if (Uc >= arena && Uc < arena + *top && (size_t)(Uc - arena) < base)
            base = (size_t)(Uc - arena);
        for (int i = 0; i < mc; i++)
            rel[i] = map[crows[i]];
        for (int jj = 0; jj < mc; jj++) {
            int lc = rel[jj];
            const double *uc = Uc + (size_t)jj * mc;
            double *col = lc < nc ? X + (size_t)lc * nr : U + (size_t)(lc - nc) * m - nc;
            for (int ii = jj; ii < mc; ii++)
                col[rel[ii]] += uc[ii];
        }
    }
    int small = nr <= pd_dense_max_rows, info = 0;
    if (small)
        info = pd_dense_panel(X, nr, nc);
    else
        dpotrf_("L", &nc, X, &nr, &info);
    if (info)
        return info;
    const int *Ap = f->K->p, *Perm = L->Perm;
    for (int j = 0; j < nc; j++) {
        double d = X[(size_t)j * nr + j], k = Ax[Ap[Perm[k0 + j] + 1] - 1]; /* K's diagonal: last in its column */
        double r = k > 0 ? d * d / k : 0;
        if (r < out->min_pivot)
            out->min_pivot = r;
        f->dinv[k0 + j] = 1 / d;
    }
    if (m && small)
        pd_dense_syrk(U, m, X + nc, nr, nc);
    else if (m)
        dense_update(X, nr, nc, m, U, par && (double)m * m * nc > 4e6);
    if (xbuf) {
        if (nc <= PD_INV_MAX_COLS)
            pd_dense_trinv(X, nr, nc); /* X is scratch here: the float copy is the factor */
        float *xf = f->xf + px[s];
        for (size_t q = 0; q < (size_t)nr * nc; q++)
            xf[q] = (float)X[q];
    }
    if (m) {
        /* pop the children, push U */
        if (base != *top)
            memmove(arena + base, U, (size_t)m * m * sizeof *U);
        f->uptr[s] = arena + base;
        *top = base + (size_t)m * m;
    } else {
        *top = base;
    }
    return 0;
}

/* The work memory lives through one factorization only (the plan stays). */
static void release_work(pd_kfactor *f)
{
    kiri_huge_free(f->stack), f->stack = NULL;
    kiri_free(f->map), f->map = NULL;
    kiri_huge_free(f->fbuf), f->fbuf = NULL;
}

int pd_chol_factorize(pd_kfactor *f, int threads, int want_float, kiri_error *err)
{
    cholmod_factor *L = f->L;
    int rc;
    pd_float_drop(f);
    /* the values in a block of their own (L stays symbolic); with
     * want_float no double factor at all: each front's float copy goes
     * straight to xf */
    size_t xs = L->xsize ? L->xsize : 1;
    if (want_float && !(f->xf = kiri_huge_alloc(xs * sizeof *f->xf, 0)))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (float factor)");
    if (!want_float) {
        if (!f->Lx_own)
            f->Lx = NULL;
        if (!f->Lx && !(f->Lx = kiri_huge_alloc(xs * sizeof *f->Lx, 0)))
            return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (factor values)");
        f->Lx_own = 1;
    }
    int T = threads < 1 ? 1 : threads;
    if (f->chol_threads != T && (rc = plan(f, T, err)))
        goto fail;
    if (!f->chol_par)
        T = 1;
    const int *super = L->super;
    int ns = (int)L->nsuper, n = (int)L->n, nsub = f->csplit.n;
    size_t mapsz = (size_t)n + L->maxesize + 1, fsub = f->front_sub, ftop = f->front_top;
    f->stack = kiri_huge_alloc((f->stack_size ? f->stack_size : 1) * sizeof *f->stack, 0);
    f->map = kiri_malloc((size_t)(nsub ? T : 1) * mapsz * sizeof *f->map);
    if (!f->stack || !f->map ||
        (want_float && !(f->fbuf = kiri_huge_alloc(((size_t)T * fsub + ftop) * sizeof *f->fbuf, 0)))) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (factorization stack)");
        goto fail;
    }
    int bad = n; /* the smallest failed column */
    double min_pivot = INFINITY;
    L->minor = L->n;
    if (nsub) {
#pragma omp parallel num_threads(T) reduction(min : min_pivot)
        {
            int t, nthr;
            kiri_team(&t, &nthr);
            int *map = f->map + (size_t)t * mapsz, *rel = map + n;
            double *xbuf = want_float ? f->fbuf + ftop + (size_t)t * fsub : NULL;
            front_out out = {INFINITY};
            for (int q = 0; q < nsub; q++) {
                if (f->csplit.thread[q] % nthr != t)
                    continue;
                int r = f->csplit.root[q];
                double *arena = f->stack + f->arena_off[q];
                size_t top = 0;
                for (int s = f->sfirst[r]; s <= r; s++) {
                    int info = front(f, s, arena, &top, map, rel, 0, xbuf, &out);
                    if (info) {
#pragma omp critical(kiri_chol_minor)
                        if (super[s] + info - 1 < bad)
                            bad = super[s] + info - 1;
                        break;
                    }
                }
            }
            min_pivot = out.min_pivot;
        }
    }
    if (bad == n) {
        double *arena = f->stack + f->arena_off[nsub];
        size_t top = 0;
        front_out out = {min_pivot};
        for (int s = 0; s < ns; s++) {
            if (nsub && !f->csplit.istop[s])
                continue;
            int info = front(f, s, arena, &top, f->map, f->map + n, T > 1, want_float ? f->fbuf : NULL, &out);
            if (info) {
                bad = super[s] + info - 1;
                break;
            }
        }
        min_pivot = out.min_pivot;
    }
    if (bad < n)
        L->minor = (size_t)bad;
    f->min_pivot = min_pivot;
    /* the stacks and front buffers only live through a factorization: the
     * iterations get their memory */
    release_work(f);
    return KIRI_OK;
fail:
    release_work(f);
    pd_float_drop(f);
    return rc;
}
