/* ls_kiri.c - kiri's backend of the global step: the analysis (kiri's
 * geometric ordering and symbolic factor, or CHOLMOD's AMD / METIS), the
 * multifrontal factorization (solver_chol.c), the float32 factor, and the
 * supernodal solves on parallel subtrees (solver_ksolve.c). The solve takes
 * r in the factor's order, so the iteration runs in that order too. */
#include "solver/linsolve/ls_kiri_int.h"

#include "base/alloc.h"

#include <math.h>
#include <string.h>

/* The factor's values, double or float, and the structures made for them. */
static void drop_values(pd_kfactor *f)
{
    pd_float_drop(f);
    if (f->Lx_own)
        kiri_huge_free(f->Lx);
    f->Lx = NULL;
    f->Lx_own = 0;
    f->factored = 0;
}

static void free_numeric(pd_kfactor *f)
{
    drop_values(f);
    pd_ksolve_free(f);
    pd_chol_free(f);
    cholmod_free_factor(&f->L, &f->c);
    f->analysed = 0;
}

static int k_analyse(pd_ls *ls, const pd_csc *K, const pd_ls_analysis *a, pd_ls_times *t, kiri_error *err)
{
    pd_kfactor *f = (pd_kfactor *)ls;
    free_numeric(f);
    f->L = pd_cm_analyse(&f->c, K, a, 0, 1, t, err);
    if (!f->L)
        return err ? err->status : KIRI_ERR_NUMERIC;
    double t1 = kiri_now();
    int rc = pd_ksolve_tree(f, err);
    if (!rc)
        rc = pd_chol_analyse(f, K, err);
    if (rc) {
        free_numeric(f); /* a half-built analysis must not be taken for done next time */
        return rc;
    }
    t->t_plan = kiri_now() - t1;
    f->analysed = 1;
    return KIRI_OK;
}

static pd_precision k_precision(const pd_ls *ls, pd_precision prec)
{
    const pd_kfactor *f = (const pd_kfactor *)ls;
    if (prec != PD_PREC_AUTO)
        return prec;
    return f->L && f->L->xsize >= PD_FLOAT_MIN_FACTOR ? PD_PREC_FLOAT : PD_PREC_DOUBLE;
}

/* The float32 factor, in its own block, from the double one (Lx), whose
 * small diagonal blocks are inverted on the way (PD_INV_MAX_COLS); the
 * double values are given back. */
static int k_to_float(pd_ls *ls, kiri_error *err)
{
    pd_kfactor *f = (pd_kfactor *)ls;
    const cholmod_factor *L = f->L;
    if (f->xf || !f->Lx)
        return KIRI_OK;
    const int *pi = L->pi, *px = L->px, *super = L->super;
    size_t most = 1;
    for (size_t s = 0; s < L->nsuper; s++) {
        size_t sz = (size_t)(pi[s + 1] - pi[s]) * (size_t)(super[s + 1] - super[s]);
        most = sz > most ? sz : most;
    }
    float *xf = kiri_huge_alloc((L->xsize ? L->xsize : 1) * sizeof *xf, 0);
    double *blk = kiri_malloc(most * sizeof *blk);
    if (!xf || !blk) {
        kiri_huge_free(xf);
        kiri_free(blk);
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (float factor)");
    }
    for (size_t s = 0; s < L->nsuper; s++) {
        int nr = pi[s + 1] - pi[s], nc = super[s + 1] - super[s];
        size_t sz = (size_t)nr * (size_t)nc;
        const double *src = f->Lx + px[s];
        if (nc <= PD_INV_MAX_COLS) {
            memcpy(blk, src, sz * sizeof *blk);
            pd_dense_trinv(blk, nr, nc);
            src = blk;
        }
        for (size_t q = 0; q < sz; q++)
            xf[px[s] + q] = (float)src[q];
    }
    kiri_free(blk);
    if (f->Lx_own)
        kiri_huge_free(f->Lx);
    else if (!cholmod_change_factor(CHOLMOD_PATTERN, 1, 1, 1, 1, f->L, &f->c)) /* CHOLMOD's values in L */
        pd_cm_status(&f->c, 0, "factor change", NULL); /* (the values stay: only memory lost) */
    f->Lx = NULL;
    f->Lx_own = 0;
    f->xf = xf;
    return KIRI_OK;
}

/* CHOLMOD's factorization, for a supernodal tree kiri's cannot take (not
 * postordered): its values stay in L, lent to Lx. */
static int cholmod_numeric(pd_kfactor *f, const pd_csc *K, pd_precision prec, pd_ls_fact *out, kiri_error *err)
{
    cholmod_factor *L = f->L;
    int rc = pd_cm_factorize(&f->c, K, L, err);
    if (rc)
        return rc;
    const int *super = L->super, *pi = L->pi, *px = L->px;
    const double *x = L->x;
    for (size_t q = 0; q < L->nsuper; q++) {
        int nr = pi[q + 1] - pi[q];
        for (int j = super[q]; j < super[q + 1]; j++)
            f->dinv[j] = 1 / x[px[q] + (size_t)(j - super[q]) * nr + (j - super[q])];
    }
    f->Lx = L->x;
    f->Lx_own = 0;
    out->min_pivot = L->minor < L->n ? 0 : pd_cm_min_pivot(L, f->Lx, K);
    return prec == PD_PREC_FLOAT ? k_to_float(&f->base, err) : KIRI_OK;
}

static int k_factorize(pd_ls *ls, const pd_csc *K, int threads, pd_precision prec, pd_ls_fact *out,
                       kiri_error *err)
{
    pd_kfactor *f = (pd_kfactor *)ls;
    int keep = f->chol_ready && prec != PD_PREC_FLOAT && f->Lx_own; /* rewritten in place */
    double *Lx = keep ? f->Lx : NULL;
    f->Lx_own = 0;
    drop_values(f);
    f->Lx = Lx;
    f->Lx_own = keep;
    int rc;
    f->K = K;
    if (f->chol_ready) {
        /* a float factor is written directly: the double one never exists */
        rc = pd_chol_factorize(f, threads, prec == PD_PREC_FLOAT, err);
        out->min_pivot = f->min_pivot;
    } else {
        rc = cholmod_numeric(f, K, prec, out, err);
    }
    f->K = NULL;
    if (rc)
        return rc;
    const cholmod_factor *L = f->L;
    out->minor = L->minor < L->n ? ((const int *)L->Perm)[L->minor] : -1;
    out->precision = f->xf ? PD_PREC_FLOAT : PD_PREC_DOUBLE;
    f->factored = 1;
    return KIRI_OK;
}

static int k_plan(pd_ls *ls, int T, kiri_error *err)
{
    pd_kfactor *f = (pd_kfactor *)ls;
    if (f->part_threads == T)
        return KIRI_OK;
    int rc = pd_ksolve_partition(f, T, err);
    if (rc)
        f->part_threads = 0; /* partitioned again next time */
    return rc;
}

/* The solve, and with x the step (x += d, r = 0). */
static int k_step(pd_ls *ls, double *r, double *x, int threads, double *dmax, kiri_error *err)
{
    pd_kfactor *f = (pd_kfactor *)ls;
    (void)err;
    double mx = pd_ksolve_run(f, r, kiri_threads(threads), x);
    if (dmax && !x)
        mx = pd_take_step(r, NULL, 0, ls->n);
    if (dmax)
        *dmax = sqrt(mx);
    return KIRI_OK;
}

static int k_solve(pd_ls *ls, double *r, int threads, double *dmax, kiri_error *err)
{
    return k_step(ls, r, NULL, threads, dmax, err);
}

static const int *k_perm(const pd_ls *ls)
{
    const pd_kfactor *f = (const pd_kfactor *)ls;
    return f->L ? f->L->Perm : NULL;
}

static int k_owner(const pd_ls *ls, int T, unsigned char *own)
{
    const pd_kfactor *f = (const pd_kfactor *)ls;
    return f->L && f->factored ? pd_ksolve_owner(f, T, own) : 0;
}

static void k_report(const pd_ls *ls, pd_report *rep)
{
    const pd_kfactor *f = (const pd_kfactor *)ls;
    const cholmod_factor *L = f->L;
    if (!L)
        return;
    rep->supernodal = L->is_super;
    rep->precision = f->xf ? PD_PREC_FLOAT : PD_PREC_DOUBLE;
    rep->nnz_factor = (double)L->xsize;
    rep->factor_bytes = (double)L->xsize * (f->xf ? 4 : 8) + (double)L->ssize * 4 + (double)L->nsuper * 12;
    rep->parallel_tasks = f->ntasks;
    rep->parallel_share = f->share;
}

static void k_free(pd_ls *ls)
{
    pd_kfactor *f = (pd_kfactor *)ls;
    free_numeric(f);
    pd_cm_finish(&f->c);
    kiri_free(f);
}

static const pd_ls_ops kiri_ops = {
    .analyse = k_analyse,
    .precision = k_precision,
    .factorize = k_factorize,
    .to_float = k_to_float,
    .plan = k_plan,
    .solve = k_solve,
    .step = k_step,
    .perm = k_perm,
    .owner = k_owner,
    .report = k_report,
    .free = k_free,
};

pd_ls *pd_ls_kiri_new(kiri_error *err)
{
    pd_kfactor *f = kiri_calloc(1, sizeof *f);
    if (!f) {
        kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (solver factor)");
        return NULL;
    }
    f->base.ops = &kiri_ops;
    f->base.backend = PD_SOLVE_KIRI;
    pd_cm_start(&f->c);
    f->started = 1;
    return &f->base;
}
