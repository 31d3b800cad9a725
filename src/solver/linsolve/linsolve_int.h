/* linsolve_int.h - what the global step's files share, private to
 * src/solver/linsolve/: CHOLMOD's common handling (both backends), the
 * backends' constructors, the dense kernels. kiri's backend record is in
 * ls_kiri_int.h. */
#ifndef KIRI_LINSOLVE_INT_H
#define KIRI_LINSOLVE_INT_H

#include "base/simd.h"
#include "base/threads.h"
#include "solver/linsolve/linsolve.h"
#include "solver/linsolve/solver_split.h"

#include <cholmod.h>

/* ---- CHOLMOD's side, shared by both backends (ls_cholmod.c) ---- */

/* cholmod_start on c with kiri's settings (errors kept, not printed),
 * the library set up once per process; and cholmod_finish, noting what
 * it leaked (pd_cholmod_leaked). */
void pd_cm_start(cholmod_common *c);
void pd_cm_finish(cholmod_common *c);
/* The status of the CHOLMOD call just made on c (ok its return value): KIRI_OK,
 * or CHOLMOD's error as a kiri_status with its message in err. The one place
 * CHOLMOD's status is read. */
int pd_cm_status(cholmod_common *c, int ok, const char *what, kiri_error *err);
/* K as CHOLMOD sees it (a header over K's arrays, upper triangle). */
cholmod_sparse pd_cm_wrap(const pd_csc *K);
/* The symbolic factor of K for a (CHOLMOD's analysis, or with the geometric
 * ordering kiri's own when kiri_symbolic). NULL with err set. */
cholmod_factor *pd_cm_analyse(cholmod_common *c, const pd_csc *K, const pd_ls_analysis *a, int simplicial,
                              int kiri_symbolic, pd_ls_times *t, kiri_error *err);
/* CHOLMOD's own numeric factorization of K into L, its OpenMP regions run
 * inactive (see ls_cholmod.c). */
int pd_cm_factorize(cholmod_common *c, const pd_csc *K, cholmod_factor *L, kiri_error *err);
/* The smallest pivot relative to its diagonal entry of K for a factor
 * whose values are Lx (CHOLMOD's layout). */
double pd_cm_min_pivot(const cholmod_factor *L, const double *Lx, const pd_csc *K);

pd_ls *pd_ls_cholmod_new(pd_backend b, kiri_error *err);
pd_ls *pd_ls_kiri_new(kiri_error *err);

/* solver_dense.c: the small fronts' dense work. pd_dense_panel factors X
 * (nr x nc, column-major, ld nr) in place: its top nc x nc block becomes the
 * lower Cholesky factor L11 (the strict upper part untouched), the rows
 * below it A21 L11^-T; returns 0, or the 1-based column whose pivot is not
 * positive (as dpotrf's info). pd_dense_syrk: U (m x m, lower triangle)
 * -= B B^T, B m x k with ld. */
/* Fronts of up to this many rows use these, larger ones LAPACK and the
 * BLAS, whose packing pays from about there. A variable so that tests
 * reach both paths. */
extern int pd_dense_max_rows;
int pd_dense_panel(double *X, int nr, int nc);
void pd_dense_syrk(double *U, int m, const double *B, int ld, int k);
/* The float factor's diagonal blocks of up to PD_INV_MAX_COLS columns hold
 * their inverses: the solves multiply by them (independent rows) instead of
 * substituting (a chain of nc dependent steps, the larger part of a small
 * supernode's time); most supernodes of a sheet are that small. Wider
 * blocks' rows no longer fit in registers, and their substitution's chains
 * are long enough to overlap. */
#define PD_INV_MAX_COLS 32
/* The top nc x nc block of X (ld nr; nc <= PD_INV_MAX_COLS), a lower
 * triangle with a positive diagonal, replaced by its inverse; its strict
 * upper part set to zero. */
void pd_dense_trinv(double *X, int nr, int nc);

#endif
