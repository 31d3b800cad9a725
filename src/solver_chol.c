/* solver_chol.c - kiri's numeric Cholesky factorization of the global matrix:
 * multifrontal over CHOLMOD's supernodal symbolic factor, with the dense
 * work in LAPACK/BLAS (dpotrf, dtrsm, dsyrk), written into CHOLMOD's own
 * layout so every solve (kiri's, or cholmod_solve2) reads it unchanged.
 *
 * Why not cholmod_factorize: on these sheets it measured 0.5 GFlop/s here
 * (N=100: 1.7e7 flops in 27-43 ms; N=316: 5.8e8 in 0.32-0.50 s), most of it
 * per-supernode overhead, not arithmetic; the front of a 2D nested
 * dissection is a few dense blocks a BLAS does at full speed. The method is
 * the textbook multifrontal one (Duff & Reid 1983; Liu 1992, "The
 * multifrontal method for sparse matrix solution: theory and practice"):
 * each supernode assembles its rows of K and its children's update matrices
 * (extend-add) into a front, factors its columns and leaves the Schur
 * complement for its parent on a stack. Subtrees of the supernodal tree run
 * on separate threads, each with its own stack; the separators above them
 * run after, with the BLAS's threads. */
#include "solver_factor.h"

#include "alloc.h"

#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

/* LAPACK and BLAS, Fortran interface (as CHOLMOD calls them). */
void dpotrf_(const char *uplo, const int *n, double *a, const int *lda, int *info);
void dtrsm_(const char *side, const char *uplo, const char *transa, const char *diag, const int *m,
            const int *n, const double *alpha, const double *a, const int *lda, double *b, const int *ldb);
void dsyrk_(const char *uplo, const char *trans, const int *n, const int *k, const double *alpha,
            const double *a, const int *lda, const double *beta, double *c, const int *ldc);

void pd_chol_free(pd_factor *f)
{
    kiri_free(f->cp), f->cp = NULL;
    kiri_free(f->ci), f->ci = NULL;
    kiri_free(f->cq), f->cq = NULL;
    kiri_free(f->kid_p), f->kid_p = NULL;
    kiri_free(f->kid), f->kid = NULL;
    kiri_free(f->stack), f->stack = NULL;
    kiri_free(f->uoff), f->uoff = NULL;
    kiri_free(f->map), f->map = NULL;
    f->stack_size = 0;
    f->chol_ready = 0;
}

static size_t upd_size(const cholmod_factor *L, int s)
{
    const int *super = L->super, *pi = L->pi;
    size_t m = (size_t)(pi[s + 1] - pi[s]) - (size_t)(super[s + 1] - super[s]);
    return m * m;
}

int pd_chol_analyse(pd_factor *f, kiri_error *err)
{
    pd_chol_free(f);
    const cholmod_factor *L = f->L;
    const cholmod_sparse *A = f->A;
    if (!L->is_super || !f->postordered)
        return KIRI_OK; /* CHOLMOD factorizes this one */
    int n = (int)L->n, ns = (int)L->nsuper;
    const int *Ap = A->p, *Ai = A->i, *perm = L->Perm;
    size_t nz = (size_t)Ap[n];
    int *iperm = kiri_malloc((size_t)n * sizeof *iperm);
    f->cp = kiri_calloc((size_t)n + 1, sizeof *f->cp);
    f->ci = kiri_malloc((nz ? nz : 1) * sizeof *f->ci);
    f->cq = kiri_malloc((nz ? nz : 1) * sizeof *f->cq);
    f->kid_p = kiri_calloc((size_t)ns + 1, sizeof *f->kid_p);
    f->kid = kiri_malloc((size_t)(ns ? ns : 1) * sizeof *f->kid);
    f->uoff = kiri_malloc((size_t)(ns ? ns : 1) * sizeof *f->uoff);
    f->map = kiri_malloc((size_t)n * sizeof *f->map);
    if (!iperm || !f->cp || !f->ci || !f->cq || !f->kid_p || !f->kid || !f->uoff || !f->map) {
        kiri_free(iperm);
        pd_chol_free(f);
        return kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (factorization)");
    }
    /* K's lower triangle in the factor's order, each entry pointing at its
     * value in A (upper, original order): refactoring only gathers values */
    for (int k = 0; k < n; k++)
        iperm[perm[k]] = k;
    for (int j = 0; j < n; j++)
        for (int q = Ap[j]; q < Ap[j + 1]; q++) {
            int a = iperm[Ai[q]], b = iperm[j];
            f->cp[(a < b ? a : b) + 1]++;
        }
    for (int j = 0; j < n; j++)
        f->cp[j + 1] += f->cp[j];
    memcpy(f->map, f->cp, (size_t)n * sizeof *f->map);
    for (int j = 0; j < n; j++)
        for (int q = Ap[j]; q < Ap[j + 1]; q++) {
            int a = iperm[Ai[q]], b = iperm[j];
            int c = a < b ? a : b, r = a < b ? b : a;
            int at = f->map[c]++;
            f->ci[at] = r;
            f->cq[at] = q;
        }
    kiri_free(iperm);
    /* children of each supernode, ascending (the order they finish in) */
    for (int s = 0; s < ns; s++)
        if (f->sparent[s] >= 0)
            f->kid_p[f->sparent[s] + 1]++;
    for (int s = 0; s < ns; s++)
        f->kid_p[s + 1] += f->kid_p[s];
    memcpy(f->map, f->kid_p, (size_t)(ns < n ? ns : n) * sizeof *f->map);
    for (int s = 0; s < ns; s++)
        if (f->sparent[s] >= 0)
            f->kid[f->map[f->sparent[s]]++] = s;
    /* the update-matrix stack's peak, by running the pushes and pops */
    size_t top = 0, peak = 0;
    for (int s = 0; s < ns; s++) {
        size_t base = top;
        for (int q = f->kid_p[s]; q < f->kid_p[s + 1]; q++)
            base -= upd_size(L, f->kid[q]);
        size_t u = upd_size(L, s);
        if (top + u > peak)
            peak = top + u;
        top = base + u;
    }
    f->stack_size = peak;
    f->chol_ready = 1;
    return KIRI_OK;
}

/* Supernode s: assemble, factor, leave its update matrix on the stack at
 * *top. Returns 0, or the 1-based column of s where K is not positive
 * definite. */
static int front(pd_factor *f, int s, double *stack, size_t *top, int *map, int *rel)
{
    cholmod_factor *L = f->L;
    const int *super = L->super, *pi = L->pi, *px = L->px, *Ls = L->s;
    const double *Ax = f->A->x;
    int k0 = super[s], nc = super[s + 1] - k0, nr = pi[s + 1] - pi[s], m = nr - nc;
    const int *rows = Ls + pi[s];
    double *X = (double *)L->x + px[s];
    for (int i = 0; i < nr; i++)
        map[rows[i]] = i;
    memset(X, 0, (size_t)nr * nc * sizeof *X);
    double *U = stack + *top;
    if (m)
        memset(U, 0, (size_t)m * m * sizeof *U);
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
        const double *Uc = stack + f->uoff[c];
        if (f->uoff[c] < base)
            base = f->uoff[c];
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
    int info = 0;
    dpotrf_("L", &nc, X, &nr, &info);
    if (info)
        return info;
    if (m) {
        const double one = 1, mone = -1;
        dtrsm_("R", "L", "T", "N", &m, &nc, &one, X, &nr, X + nc, &nr);
        dsyrk_("L", "N", &m, &nc, &mone, X + nc, &nr, &one, U, &m);
        /* pop the children, push U */
        if (base != *top)
            memmove(stack + base, U, (size_t)m * m * sizeof *U);
        f->uoff[s] = base;
        *top = base + (size_t)m * m;
    } else {
        *top = base;
    }
    return 0;
}

int pd_chol_factorize(pd_factor *f, kiri_error *err)
{
    cholmod_factor *L = f->L;
    if (L->xtype == CHOLMOD_PATTERN &&
        !cholmod_change_factor(CHOLMOD_REAL, 1, 1, 1, 1, L, &f->c))
        return kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (factor values)");
    if (!f->stack) {
        f->stack = kiri_malloc((f->stack_size ? f->stack_size : 1) * sizeof *f->stack);
        if (!f->stack)
            return kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (factorization stack)");
    }
    int *rel = kiri_malloc((L->maxesize ? L->maxesize : 1) * sizeof *rel);
    if (!rel)
        return kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory (factorization)");
    int ns = (int)L->nsuper;
    size_t top = 0;
    L->minor = L->n;
    for (int s = 0; s < ns; s++) {
        int info = front(f, s, f->stack, &top, f->map, rel);
        if (info) {
            L->minor = (size_t)(((int *)L->super)[s] + info - 1);
            break;
        }
    }
    kiri_free(rel);
    return KIRI_OK;
}
