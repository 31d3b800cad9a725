/* ls_cm_analyse.c - the analysis and numeric factorization both backends
 * share: CHOLMOD's symbolic factor for an ordering (its own, or kiri's
 * geometric one through pd_symbolic), cholmod_factorize, and the smallest
 * pivot of a factor. */
#include "solver/linsolve/linsolve_int.h"

#include "base/alloc.h"
#include "solver/linsolve/solver_order.h"
#include "solver/linsolve/solver_symbolic.h"

#include <math.h>
#ifdef _OPENMP
#include <omp.h>
#endif

/* ------------------------------------------------------------------------ */
/* The analysis both backends share. */

static void set_ordering(cholmod_common *c, pd_ordering o)
{
    c->nmethods = 1;
    c->postorder = 1;
    switch (o) {
    case PD_ORDER_METIS: c->method[0].ordering = CHOLMOD_METIS; break;
    case PD_ORDER_NESDIS: c->method[0].ordering = CHOLMOD_NESDIS; break;
    case PD_ORDER_GEOMETRIC: c->method[0].ordering = CHOLMOD_GIVEN; break;
    default: c->method[0].ordering = CHOLMOD_AMD; break;
    }
}

/* The geometric ordering, then the symbolic factor for it. */
static cholmod_factor *analyse_geometric(cholmod_common *c, const pd_csc *K, const pd_ls_analysis *a,
                                         int kiri_symbolic, pd_ls_times *t, kiri_error *err)
{
    double t0 = kiri_now();
    pd_graph g;
    if (pd_graph_build(K->n, K->p, K->i, &g, err))
        return NULL;
    cholmod_factor *L = NULL;
    int *perm = kiri_malloc((size_t)K->n * sizeof *perm);
    if (!perm)
        kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (ordering)");
    else if (!pd_order_geometric(&g, a->coords, a->threads, perm, err)) {
        t->t_ordering = kiri_now() - t0;
        if (kiri_symbolic) {
            L = pd_symbolic(&g, perm, c, err);
        } else {
            cholmod_sparse A = pd_cm_wrap(K);
            L = cholmod_analyze_p(&A, perm, NULL, 0, c);
            if (pd_cm_status(c, L != NULL, "analysis", err))
                cholmod_free_factor(&L, c);
        }
        t->t_symbolic = kiri_now() - t0 - t->t_ordering;
    }
    kiri_free(perm);
    pd_graph_free(&g);
    return L;
}

cholmod_factor *pd_cm_analyse(cholmod_common *c, const pd_csc *K, const pd_ls_analysis *a, int simplicial,
                              int kiri_symbolic, pd_ls_times *t, kiri_error *err)
{
    set_ordering(c, a->ordering);
    c->supernodal = simplicial ? CHOLMOD_SIMPLICIAL : CHOLMOD_SUPERNODAL;
    if (a->ordering == PD_ORDER_GEOMETRIC)
        return analyse_geometric(c, K, a, kiri_symbolic, t, err);
    double t0 = kiri_now();
    cholmod_sparse A = pd_cm_wrap(K);
    cholmod_factor *L = cholmod_analyze(&A, c); /* ordering and symbolic in one */
    if (pd_cm_status(c, L != NULL, "analysis", err))
        cholmod_free_factor(&L, c);
    t->t_symbolic = kiri_now() - t0;
    return L;
}

/* Debian's CHOLMOD opens an OpenMP region around small loops for every
 * supernode (clearing maps and blocks), which on few cores costs more than
 * the loops: run those regions inactive, one thread each. The BLAS keeps
 * its own threads. */
int pd_cm_factorize(cholmod_common *c, const pd_csc *K, cholmod_factor *L, kiri_error *err)
{
    cholmod_sparse A = pd_cm_wrap(K);
#ifdef _OPENMP
    int levels = omp_get_max_active_levels();
    omp_set_max_active_levels(0);
#endif
    int ok = cholmod_factorize(&A, L, c);
#ifdef _OPENMP
    omp_set_max_active_levels(levels);
#endif
    return pd_cm_status(c, ok, "factorization", err);
}

double pd_cm_min_pivot(const cholmod_factor *L, const double *Lx, const pd_csc *K)
{
    const int *Ap = K->p, *perm = L->Perm;
    const double *Ax = K->x;
    double worst = INFINITY;
    if (L->is_super) {
        const int *super = L->super, *pi = L->pi, *px = L->px;
        for (int s = 0; s < (int)L->nsuper; s++) {
            int nr = pi[s + 1] - pi[s];
            for (int j = super[s]; j < super[s + 1]; j++) {
                double d = Lx[px[s] + (size_t)(j - super[s]) * nr + (j - super[s])];
                double k = Ax[Ap[perm[j] + 1] - 1];
                double r = k > 0 ? d * d / k : 0;
                worst = r < worst ? r : worst;
            }
        }
        return worst;
    }
    const int *Lp = L->p;
    for (int j = 0; j < (int)L->n; j++) {
        double d = Lx[Lp[j]];
        if (L->is_ll)
            d *= d;
        double k = Ax[Ap[perm[j] + 1] - 1];
        double r = k > 0 ? d / k : 0;
        worst = r < worst ? r : worst;
    }
    return worst;
}
