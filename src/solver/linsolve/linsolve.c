/* linsolve.c - the global step's interface (linsolve.h): the choice of
 * backend, and the calls, each through the backend's table. */
#include "solver/linsolve/linsolve_int.h"

#include <math.h>

pd_backend pd_ls_choose(pd_backend asked)
{
    /* kiri's backend measures faster than CHOLMOD's at every size the
     * benchmark runs (docs/performance.md) */
    return asked == PD_SOLVE_AUTO ? PD_SOLVE_KIRI : asked;
}

pd_ls *pd_ls_new(pd_backend b, kiri_error *err)
{
    switch (b) {
    case PD_SOLVE_CHOLMOD_SUPER:
    case PD_SOLVE_CHOLMOD_SIMPLICIAL: return pd_ls_cholmod_new(b, err);
    case PD_SOLVE_KIRI: return pd_ls_kiri_new(err);
    default: break;
    }
    kiri_fail(err, KIRI_ERR_INVALID, "no global-step backend %d", (int)b);
    return NULL;
}

void pd_ls_free(pd_ls **ls)
{
    if (!ls || !*ls)
        return;
    (*ls)->ops->free(*ls);
    *ls = NULL;
}

int pd_ls_analyse(pd_ls *ls, const pd_csc *K, const pd_ls_analysis *a, pd_ls_times *t, kiri_error *err)
{
    *t = (pd_ls_times){0};
    ls->n = K->n;
    return ls->ops->analyse(ls, K, a, t, err);
}

pd_precision pd_ls_precision(const pd_ls *ls, pd_precision prec) { return ls->ops->precision(ls, prec); }

int pd_ls_factorize(pd_ls *ls, const pd_csc *K, int threads, pd_precision prec, pd_ls_fact *out,
                    kiri_error *err)
{
    *out = (pd_ls_fact){-1, INFINITY, PD_PREC_DOUBLE};
    return ls->ops->factorize(ls, K, threads, prec, out, err);
}

int pd_ls_to_float(pd_ls *ls, kiri_error *err) { return ls->ops->to_float ? ls->ops->to_float(ls, err) : KIRI_OK; }

int pd_ls_plan(pd_ls *ls, int T, kiri_error *err) { return ls->ops->plan ? ls->ops->plan(ls, T, err) : KIRI_OK; }

int pd_ls_solve(pd_ls *ls, double *r, int threads, double *dmax, kiri_error *err)
{
    return ls->ops->solve(ls, r, threads, dmax, err);
}

int pd_ls_step(pd_ls *ls, double *r, double *x, int threads, double *dmax, kiri_error *err)
{
    if (ls->ops->step)
        return ls->ops->step(ls, r, x, threads, dmax, err);
    int rc = ls->ops->solve(ls, r, threads, NULL, err);
    if (rc)
        return rc;
    double mx = pd_take_step(r, x, 0, ls->n);
    if (dmax)
        *dmax = sqrt(mx);
    return KIRI_OK;
}

const int *pd_ls_perm(const pd_ls *ls) { return ls->ops->perm ? ls->ops->perm(ls) : NULL; }

int pd_ls_owner(const pd_ls *ls, int T, unsigned char *own)
{
    return ls->ops->owner ? ls->ops->owner(ls, T, own) : 0;
}

void pd_ls_report(const pd_ls *ls, pd_report *rep) { ls->ops->report(ls, rep); }
