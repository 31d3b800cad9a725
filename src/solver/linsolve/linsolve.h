/* linsolve.h - the global step's sparse solve behind one interface: the
 * symmetric positive definite K (n x n, the same for x, y and z) analysed
 * once per pattern, factorized when its values change, solved for n x 3
 * right-hand sides every iteration. Two backends: CHOLMOD (the oracle) and
 * kiri's own (geometric ordering, symbolic analysis, multifrontal
 * factorization, supernodal solves on parallel subtrees).
 *
 * The solver core owns K and calls only what is here; a backend owns its
 * factor. Every call returns KIRI_OK or a negative kiri_status with err
 * filled (err may be NULL); what a failed call leaves is a backend that
 * must be analysed again before it factorizes. */
#ifndef KIRI_LINSOLVE_H
#define KIRI_LINSOLVE_H

#include "base/error.h"
#include "solver/solver.h"

/* K: the upper triangle by compressed columns, each column's rows sorted
 * ascending and its diagonal entry last (so the diagonal of column j is
 * x[p[j + 1] - 1]). The core fills it; backends read it. */
typedef struct pd_csc {
    int n;
    int *p; /* n + 1 column starts */
    int *i; /* p[n] rows */
    double *x; /* p[n] values */
} pd_csc;

/* What an analysis is made for. */
typedef struct pd_ls_analysis {
    pd_ordering ordering;  /* not PD_ORDER_AUTO */
    const double *coords;  /* 3n rest positions, for the geometric ordering */
    int threads;           /* for the ordering */
} pd_ls_analysis;

/* The parts of an analysis's time (seconds). */
typedef struct pd_ls_times {
    double t_ordering, t_symbolic, t_plan;
} pd_ls_times;

/* What a factorization found. */
typedef struct pd_ls_fact {
    int minor;           /* -1, or the point (K's numbering) whose pivot was not positive */
    double min_pivot;    /* the smallest L_jj^2 / K_jj: tiny means singular but for rounding */
    pd_precision precision; /* of the factor now held: PD_PREC_DOUBLE or PD_PREC_FLOAT */
} pd_ls_fact;

typedef struct pd_ls pd_ls;

/* A backend: each keeps its own private record, whose first member is a
 * pd_ls. Optional entries are NULL. */
typedef struct pd_ls_ops {
    int (*analyse)(pd_ls *ls, const pd_csc *K, const pd_ls_analysis *a, pd_ls_times *t, kiri_error *err);
    /* the precision a factorization asked for prec would have (AUTO resolved) */
    pd_precision (*precision)(const pd_ls *ls, pd_precision prec);
    int (*factorize)(pd_ls *ls, const pd_csc *K, int threads, pd_precision prec, pd_ls_fact *out,
                     kiri_error *err);
    /* optional: the double factor held turned into a float one (no refactoring) */
    int (*to_float)(pd_ls *ls, kiri_error *err);
    /* optional: make the solve's plan for T threads */
    int (*plan)(pd_ls *ls, int T, kiri_error *err);
    /* r (3n, x y z interleaved, in the order pd_ls_perm gives) becomes K^-1 r;
     * *dmax the largest |row| when non-NULL */
    int (*solve)(pd_ls *ls, double *r, int threads, double *dmax, kiri_error *err);
    /* optional: the plain step, x += K^-1 r, r = 0, *dmax as solve's */
    int (*step)(pd_ls *ls, double *r, double *x, int threads, double *dmax, kiri_error *err);
    /* optional: the order the solve takes r in (perm[k] = the point at k) */
    const int *(*perm)(const pd_ls *ls);
    /* optional: own[k] = the thread that solves position k for T threads; 0 if unsplit */
    int (*owner)(const pd_ls *ls, int T, unsigned char *own);
    /* the factor's fields of the report */
    void (*report)(const pd_ls *ls, pd_report *rep);
    void (*free)(pd_ls *ls);
} pd_ls_ops;

struct pd_ls {
    const pd_ls_ops *ops;
    pd_backend backend; /* what it was made for (never PD_SOLVE_AUTO) */
    int n;              /* K's order, from the last analysis */
};

/* The backend a setting means: PD_SOLVE_AUTO is the one that measures
 * faster today (kiri's). The one place that choice is made. */
pd_backend pd_ls_choose(pd_backend asked);

/* A backend for b (pd_ls_choose's result); NULL with err set. */
pd_ls *pd_ls_new(pd_backend b, kiri_error *err);
void pd_ls_free(pd_ls **ls);

int pd_ls_analyse(pd_ls *ls, const pd_csc *K, const pd_ls_analysis *a, pd_ls_times *t, kiri_error *err);
pd_precision pd_ls_precision(const pd_ls *ls, pd_precision prec);
int pd_ls_factorize(pd_ls *ls, const pd_csc *K, int threads, pd_precision prec, pd_ls_fact *out,
                    kiri_error *err);
int pd_ls_to_float(pd_ls *ls, kiri_error *err);
int pd_ls_plan(pd_ls *ls, int T, kiri_error *err);
int pd_ls_solve(pd_ls *ls, double *r, int threads, double *dmax, kiri_error *err);
int pd_ls_step(pd_ls *ls, double *r, double *x, int threads, double *dmax, kiri_error *err);
const int *pd_ls_perm(const pd_ls *ls);
int pd_ls_owner(const pd_ls *ls, int T, unsigned char *own);
void pd_ls_report(const pd_ls *ls, pd_report *rep);

/* Rows lo..hi of the plain step: x += y, y's rows zeroed (the next residual
 * is summed into them); returns their largest |y_i|^2. With x NULL, only
 * that. */
double pd_take_step(double *y, double *x, int lo, int hi);

/* CHOLMOD objects still allocated when a backend last called cholmod_finish (0). */
long pd_cholmod_leaked(void);

#endif
