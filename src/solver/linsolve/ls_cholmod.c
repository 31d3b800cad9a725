/* ls_cholmod.c - the CHOLMOD backend of the global step (cholmod_analyze,
 * cholmod_factorize, cholmod_solve2 with reused workspace): short, and the
 * oracle kiri's backend is tested against. The CHOLMOD setup and analysis
 * it shares with kiri's backend are ls_cm.c and ls_cm_analyse.c. */
#include "solver/linsolve/linsolve_int.h"

#include "base/alloc.h"

#include <math.h>
#include <string.h>

/* ------------------------------------------------------------------------ */
/* The backend: CHOLMOD's factor and cholmod_solve2's reused workspace. */

typedef struct cm_backend {
    pd_ls base;
    cholmod_common c;
    cholmod_factor *L;
    cholmod_dense *B, *X, *Y, *E; /* cholmod_solve2's input and reused workspace */
} cm_backend;

static void cm_free_numeric(cm_backend *b)
{
    cholmod_free_factor(&b->L, &b->c);
    cholmod_free_dense(&b->B, &b->c);
    cholmod_free_dense(&b->X, &b->c);
    cholmod_free_dense(&b->Y, &b->c);
    cholmod_free_dense(&b->E, &b->c);
}

static int cm_solve2(cm_backend *b, const double *r, kiri_error *err);

static int cm_analyse(pd_ls *ls, const pd_csc *K, const pd_ls_analysis *a, pd_ls_times *t, kiri_error *err)
{
    cm_backend *b = (cm_backend *)ls;
    cm_free_numeric(b);
    b->L = pd_cm_analyse(&b->c, K, a, ls->backend == PD_SOLVE_CHOLMOD_SIMPLICIAL, 0, t, err);
    return b->L ? KIRI_OK : err ? err->status : KIRI_ERR_NUMERIC;
}

static pd_precision cm_precision(const pd_ls *ls, pd_precision prec)
{
    (void)ls, (void)prec;
    return PD_PREC_DOUBLE; /* CHOLMOD's factor is double */
}

static int cm_factorize(pd_ls *ls, const pd_csc *K, int threads, pd_precision prec, pd_ls_fact *out,
                        kiri_error *err)
{
    cm_backend *b = (cm_backend *)ls;
    (void)threads, (void)prec;
    int rc = pd_cm_factorize(&b->c, K, b->L, err);
    if (rc)
        return rc;
    const cholmod_factor *L = b->L;
    out->precision = PD_PREC_DOUBLE;
    out->minor = L->minor < L->n ? ((const int *)L->Perm)[L->minor] : -1;
    out->min_pivot = out->minor < 0 ? pd_cm_min_pivot(L, L->x, K) : 0;
    /* the solve's workspace now, so that the iterations allocate nothing */
    return out->minor < 0 ? cm_solve2(b, NULL, err) : KIRI_OK;
}

/* B = r (n x 3, by columns) and X = K^-1 B through cholmod_solve2, whose
 * workspace (X, Y, E) is kept from one call to the next. */
static int cm_solve2(cm_backend *b, const double *r, kiri_error *err)
{
    int n = b->base.n;
    if (!b->B) {
        b->B = cholmod_allocate_dense((size_t)n, 3, (size_t)n, CHOLMOD_REAL, &b->c);
        int rc = pd_cm_status(&b->c, b->B != NULL, "right-hand side", err);
        if (rc)
            return rc;
    }
    double *rhs = b->B->x;
    for (int i = 0; i < n; i++)
        for (int c = 0; c < 3; c++)
            rhs[(size_t)c * n + i] = r ? r[3 * (size_t)i + c] : 0;
    int ok = cholmod_solve2(CHOLMOD_A, b->L, b->B, NULL, &b->X, NULL, &b->Y, &b->E, &b->c);
    return pd_cm_status(&b->c, ok, "solve", err);
}

static int cm_solve(pd_ls *ls, double *r, int threads, double *dmax, kiri_error *err)
{
    cm_backend *b = (cm_backend *)ls;
    int n = ls->n;
    (void)threads;
    int rc = cm_solve2(b, r, err);
    if (rc)
        return rc;
    const double *x = b->X->x;
    double mx = 0;
    for (int i = 0; i < n; i++) {
        double *q = r + 3 * (size_t)i, d2 = 0;
        for (int c = 0; c < 3; c++) {
            q[c] = x[(size_t)c * n + i];
            d2 += q[c] * q[c];
        }
        mx = d2 > mx ? d2 : mx;
    }
    if (dmax)
        *dmax = sqrt(mx);
    return KIRI_OK;
}

static void cm_report(const pd_ls *ls, pd_report *rep)
{
    const cm_backend *b = (const cm_backend *)ls;
    const cholmod_factor *L = b->L;
    if (!L)
        return;
    rep->supernodal = L->is_super;
    rep->precision = PD_PREC_DOUBLE;
    if (L->is_super) {
        rep->nnz_factor = (double)L->xsize;
        rep->factor_bytes = (double)L->xsize * 8 + (double)L->ssize * 4 + (double)L->nsuper * 12;
    } else {
        double nz = 0;
        const int *Lnz = L->nz;
        for (size_t j = 0; j < L->n; j++)
            nz += Lnz[j];
        rep->nnz_factor = nz;
        rep->factor_bytes = nz * 12 + (double)L->n * 8;
    }
    rep->parallel_tasks = 0;
    rep->parallel_share = 0;
}

static void cm_free(pd_ls *ls)
{
    cm_backend *b = (cm_backend *)ls;
    cm_free_numeric(b);
    pd_cm_finish(&b->c);
    kiri_free(b);
}

static const pd_ls_ops cm_ops = {
    .analyse = cm_analyse,
    .precision = cm_precision,
    .factorize = cm_factorize,
    .solve = cm_solve,
    .report = cm_report,
    .free = cm_free,
};

pd_ls *pd_ls_cholmod_new(pd_backend be, kiri_error *err)
{
    cm_backend *b = kiri_calloc(1, sizeof *b);
    if (!b) {
        kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (solver factor)");
        return NULL;
    }
    b->base.ops = &cm_ops;
    b->base.backend = be;
    pd_cm_start(&b->c);
    return &b->base;
}
