/* linsolve_int.h - what the global step's files share, private to
 * src/solver/linsolve/: CHOLMOD's common handling (both backends), kiri's
 * backend record and its factorization, solve and dense kernels. */
#ifndef KIRI_LINSOLVE_INT_H
#define KIRI_LINSOLVE_INT_H

#include "base/simd.h"
#include "base/threads.h"
#include "solver/linsolve/linsolve.h"
#include "solver/linsolve/solver_split.h"

#include <cholmod.h>

/* From this many factor entries the automatic precision is float: the solve
 * then reads half the bytes, and the first factorization faults in half the
 * fresh memory, while the presets end at the same gaps to a converged
 * reference. The exact preset stays in double. */
#define PD_FLOAT_MIN_FACTOR 300000

/* Below this many factor entries the solve stays serial: waking threads costs
 * more than the work (tens of microseconds a parallel region here). */
#define PD_PAR_MIN_FACTOR 100000

/* Below this many flops the factorization stays serial: a team whose
 * worker is not already spinning can take milliseconds to start, so only
 * work this large pays for it. */
#define PD_PAR_MIN_FLOPS 1e8

/* A subtree of the supernodal elimination tree solved by one thread. */
typedef struct pd_task {
    int first, root; /* supernodes first..root, contiguous (postorder) */
    int lim;         /* its last column: rows above it belong to the top part */
    int thread;
} pd_task;


/* kiri's backend: its record (ls_kiri.c), read by its factorization
 * (solver_chol.c) and solves (solver_ksolve.c). */
typedef struct pd_kfactor {
    pd_ls base;
    cholmod_common c; /* CHOLMOD holds the symbolic factor's layout (and AMD / METIS) */
    int started;
    cholmod_factor *L; /* supernodal, symbolic: values in Lx or xf */
    const pd_csc *K;   /* during a factorization: the matrix */

    int analysed, factored;

    /* the factor's values: double (Lx, CHOLMOD's layout, kept out of L so
     * that L never claims values it does not hold) or float (xf) */
    double *Lx;
    int Lx_own;     /* Lx is kiri's block (else CHOLMOD's values in L, lent) */
    float *xf;
    double *dinv;   /* n: 1 / L_jj */
    double *ws;     /* per thread: ws_size doubles (7 x the most rows of a supernode) */
    size_t ws_size;
    int ws_threads;
    int *sparent;   /* nsuper */
    int *sfirst;    /* nsuper */
    double *sweight;
    int postordered;
    /* the solve's partition for part_threads threads */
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

    /* the multifrontal factorization (solver_chol.c) */
    int chol_ready;   /* the structures below match L */
    int *cp, *ci, *cq; /* K's lower triangle in factor order: rows, and positions in K->x */
    int *kid_p, *kid;  /* children of each supernode */
    double **uptr;     /* where each supernode's update matrix sits */
    double *stack;     /* the stacks of the update matrices, one per subtree and the top's */
    size_t *arena_off; /* where each of those stacks starts in it */
    size_t stack_size; /* doubles */
    int *map;          /* per thread: n for a row's place in the front, then maxesize */
    pd_split csplit;   /* subtrees factored in parallel */
    int chol_threads;  /* what the plan above was made for (0: none yet) */
    int chol_par;      /* it runs on threads (enough flops) */
    double *fbuf;      /* float mode: the fronts' double buffers, per thread */
    size_t front_sub, front_top; /* their sizes: per subtree thread, and the top's */
    double min_pivot;  /* of the last factorization: smallest L_jj^2 / K_jj */
} pd_kfactor;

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

/* solver_ksolve.c: kiri's supernodal solves of L L^T y = y in place (y in
 * the factor's order, x y z interleaved: the iteration works in that order),
 * subtrees of the elimination tree on the threads. */
int pd_ksolve_tree(pd_kfactor *f, kiri_error *err);
int pd_ksolve_partition(pd_kfactor *f, int threads, kiri_error *err);
/* With x (3n, the same order), also take the plain step (pd_take_step) on
 * the rows each thread solved; returns its largest |y_i|^2 (0 without x). */
double pd_ksolve_run(pd_kfactor *f, double *y, int threads, double *x);
/* own[k] (n) = the thread whose subtrees hold column k (the top's: 0) in
 * the solve's partition for T threads; 0 when it has none. */
int pd_ksolve_owner(const pd_kfactor *f, int T, unsigned char *own);
void pd_ksolve_free(pd_kfactor *f);
/* Forget the float factor (freeing it when it is its own block). */
void pd_float_drop(pd_kfactor *f);

/* solver_chol.c: kiri's multifrontal numeric factorization into L (which
 * must be supernodal and postordered; otherwise analyse leaves chol_ready 0
 * and CHOLMOD factorizes). analyse after every cholmod_analyze and
 * pd_ksolve_tree; factorize sets L->minor to n or the failed column, fills
 * dinv and min_pivot, and with want_float keeps only a float factor in xf
 * (L stays symbolic). */
int pd_chol_analyse(pd_kfactor *f, const pd_csc *K, kiri_error *err);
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
int pd_chol_factorize(pd_kfactor *f, int threads, int want_float, kiri_error *err);
void pd_chol_free(pd_kfactor *f);

#endif
