/* solver_global.c - the global step as the iteration sees it: K assembled
 * (solver_matrix.c) and handed to the backend (linsolve.h) to analyse when
 * the pattern, ordering or backend changed, to factorize when values did
 * (regularising every component if K is not positive definite), and to
 * solve every iteration; the factor's part of the report. */
#include "solver/solver_internal.h"

#include "base/alloc.h"

#include <math.h>
#include <string.h>

void pd_global_free(pd_solver *pd)
{
    pd_ls_free(&pd->ls);
    pd_matrix_free(pd);
}

/* Factorize K's current values, regularised everywhere when they are not
 * positive definite (or all but singular) as they stand. */
static int factorize(pd_solver *pd, int threads, pd_precision prec, kiri_error *err)
{
    for (int reg_all = 0;; reg_all = 1) {
        int rc = pd_matrix_values(pd, reg_all, err);
        if (rc)
            return rc;
#ifdef KIRI_DEBUG
        pd_matrix_check(pd);
#endif
        pd_ls_fact fo;
        double t0 = kiri_now();
        rc = pd_ls_factorize(pd->ls, &pd->K, threads, prec, &fo, err);
        pd->t_factorize += kiri_now() - t0;
        pd->n_factorize++;
        if (rc)
            return rc;
        pd->ls_precision = fo.precision;
        if (fo.minor < 0 && fo.min_pivot >= 1e-12)
            return KIRI_OK;
        if (reg_all)
            return kiri_fail(err, KIRI_ERR_NUMERIC, "matrix not positive definite even regularised (point %d)",
                             fo.minor);
    }
}

/* The ordering a setting means. */
static pd_ordering choose_ordering(const pd_solver *pd, pd_ordering asked)
{
    if (asked != PD_ORDER_AUTO)
        return asked;
    return pd->n < PD_GEOMETRIC_MIN_N ? PD_ORDER_AMD : PD_ORDER_GEOMETRIC;
}

/* A new analysis under backend be and ordering ord (a new backend first
 * when be changed). */
static int analyse(pd_solver *pd, pd_backend be, pd_ordering ord, int threads, kiri_error *err)
{
    pd->ls_factored = 0;
    if (pd->ls && pd->ls->backend != be)
        pd_ls_free(&pd->ls);
    if (!pd->ls && !(pd->ls = pd_ls_new(be, err)))
        return err ? err->status : KIRI_ERR_NOMEM;
    pd->ls_ordering = (pd_ordering)-1;
    pd_ls_analysis a = {ord, pd->rest, threads};
    pd_ls_times t;
    int rc = pd_ls_analyse(pd->ls, &pd->K, &a, &t, err);
    pd->n_analyse++;
    if (rc)
        return rc;
    pd->ls_ordering = ord;
    pd->t_ordering = t.t_ordering;
    pd->t_symbolic = t.t_symbolic;
    pd->t_plan = t.t_plan;
    pd->t_analyse = pd->t_pattern + pd->t_ordering + pd->t_symbolic + pd->t_plan;
    pd->values_dirty = 1;
    return KIRI_OK;
}

int pd_global_prepare(pd_solver *pd, const pd_settings *s, pd_report *rep, kiri_error *err)
{
    int rc, analysed = 0, factored = 0;
    pd->t_analyse = pd->t_factorize = 0;
    pd->t_pattern = pd->t_ordering = pd->t_symbolic = pd->t_plan = 0;
    pd_backend be = pd_ls_choose(s->backend);
    pd_ordering ord = choose_ordering(pd, s->ordering);
    int T = kiri_threads(s->threads);
    if (pd->structure_dirty) {
        pd_ls_free(&pd->ls); /* its factor is of the old pattern */
        double t0 = kiri_now();
        if ((rc = pd_matrix_pattern(pd, err)))
            return rc;
        pd->t_pattern = kiri_now() - t0;
        pd->structure_dirty = 0;
        pd->values_dirty = 1;
    }
    if (!pd->ls || pd->ls_ordering != ord || pd->ls->backend != be) {
        if ((rc = analyse(pd, be, ord, T, err)))
            return rc;
        analysed = 1;
    }
    pd_precision prec = s->precision == PD_PREC_AUTO && pd->float_failed ? PD_PREC_DOUBLE : s->precision;
    prec = pd_ls_precision(pd->ls, prec);
    if (pd->values_dirty || !pd->ls_factored || (pd->ls_precision == PD_PREC_FLOAT && prec == PD_PREC_DOUBLE)) {
        /* (a float factor has no double one beside it: back to double means
         * factorizing again) */
        pd->ls_factored = 0;
        if ((rc = factorize(pd, T, prec, err)))
            return rc;
        factored = 1;
        pd->ls_factored = 1;
        pd->values_dirty = 0;
    }
    if (prec == PD_PREC_FLOAT && pd->ls_precision != PD_PREC_FLOAT) {
        if ((rc = pd_ls_to_float(pd->ls, err)))
            return rc;
        pd->ls_precision = PD_PREC_FLOAT;
    }
    if ((rc = pd_ls_plan(pd->ls, T, err)))
        return rc;
    if (rep) {
        rep->analysed = analysed;
        rep->factorized = factored;
        rep->t_analyse = pd->t_analyse;
        rep->t_factorize = pd->t_factorize;
        rep->t_pattern = pd->t_pattern;
        rep->t_ordering = pd->t_ordering;
        rep->t_symbolic = pd->t_symbolic;
        rep->t_plan = pd->t_plan;
    }
    return KIRI_OK;
}

int pd_global_solve(pd_solver *pd, double *r, int threads, double *dmax, kiri_error *err)
{
    return pd_ls_solve(pd->ls, r, threads, dmax, err);
}

int pd_global_step(pd_solver *pd, double *r, double *x, int threads, double *dmax, kiri_error *err)
{
    return pd_ls_step(pd->ls, r, x, threads, dmax, err);
}

const int *pd_global_perm(const pd_solver *pd)
{
    if (!pd->ls || pd->structure_dirty || pd->ls_ordering == (pd_ordering)-1)
        return NULL;
    return pd_ls_perm(pd->ls);
}

int pd_global_owner(const pd_solver *pd, int T, unsigned char *own)
{
    if (!pd_global_perm(pd) || !pd->ls_factored)
        return 0;
    return pd_ls_owner(pd->ls, T, own);
}

void pd_global_float_failed(pd_solver *pd) { pd->float_failed = 1; }

int pd_global_is_float(const pd_solver *pd) { return pd->ls && pd->ls_factored && pd->ls_precision == PD_PREC_FLOAT; }

void pd_global_fill_report(const pd_solver *pd, pd_report *rep)
{
    if (!pd->ls || pd->ls_ordering == (pd_ordering)-1)
        return;
    rep->ordering = pd->ls_ordering;
    rep->backend = pd->ls->backend;
    rep->regularised_components = pd->reg_components;
    rep->regularised_vertices = pd->reg_vertices;
    rep->regularised = pd->reg_components > 0;
    pd_ls_report(pd->ls, rep);
}
