/* solver_factor.h - what the solver's CHOLMOD files share: the factor record
 * (matrix, CHOLMOD factor, kiri's solve structures) and their functions. */
#ifndef KIRI_SOLVER_FACTOR_H
#define KIRI_SOLVER_FACTOR_H

#include "solver/solver_internal.h"
#include "solver/linsolve/solver_split.h"

#include <cholmod.h>

/* From this many factor entries the automatic precision is float: the solve
 * then reads half the bytes, and the first factorization faults in half the
 * fresh memory. N=100 sheet (426k entries), float against double:
 * initialisation 4.4 against 4.8 ms (median of 21 fresh processes), an
 * iteration 0.41 against 0.49 ms, the energy after 1000 iterations equal
 * to 1.3e-7; with bending, the speed-versus-accuracy presets end at the
 * same gaps to a converged reference (normal, accelerated: 1.4e-5 against
 * 0.9e-5). The exact preset stays in double. (It was 2M entries before
 * these measurements.) */
#define PD_FLOAT_MIN_FACTOR 300000

/* Below this many factor entries the solve stays serial: waking threads costs
 * more than the work (tens of microseconds a parallel region here). */
#define PD_PAR_MIN_FACTOR 100000

/* Below this many flops the factorization stays serial (N=100 sheet, 2e7
 * flops, in a fresh process: median 2.7 ms on one thread, 5.8 on two; N=316,
 * 5.8e8: 45 ms on one, 31-52 on two). On this VM a team whose worker is not
 * already spinning takes milliseconds to start (a trivial first omp
 * parallel: 5-8 ms), so only work that large pays for it. */
#define PD_PAR_MIN_FLOPS 1e8

/* A subtree of the supernodal elimination tree solved by one thread. */
typedef struct pd_task {
    int first, root; /* supernodes first..root, contiguous (postorder) */
    int lim;         /* its last column: rows above it belong to the top part */
    int thread;
} pd_task;


struct pd_factor {
    cholmod_common c;
    int started;
    cholmod_sparse *A; /* K, upper triangle (stype 1), sorted columns */
    cholmod_factor *L;
    cholmod_dense *B, *X, *Y, *E; /* cholmod_solve2's input and reused workspace */

    /* components of the constraint graph, for the anchoring test */
    int *comp;
    int ncomp;
    double *reg; /* n: regularisation added to the diagonal */
    int reg_components, reg_vertices, reg_all;

    /* what the current analysis / factorization was made with */
    pd_ordering ordering;
    pd_backend backend;
    pd_precision precision;
    int analysed, factored;
    double t_analyse, t_factorize;
    double t_pattern, t_ordering, t_symbolic, t_plan; /* parts of the last analysis */
    int threads;      /* for the factorization */

    /* kiri's supernodal solve */
    float *xf;      /* the float copy of the factor, in L->x itself (NULL: double) */
    int float_failed; /* a float step raised the energy: double from now on */
    double *dinv;   /* n: 1 / L_jj */
    double *ws;     /* per thread: ws_size doubles (7 x the most rows of a supernode) */
    size_t ws_size;
    int ws_threads;
    int *sparent;   /* nsuper */
    int *sfirst;    /* nsuper */
    double *sweight;
    int postordered;
    /* the partition for part_threads threads */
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

    /* kiri's multifrontal factorization (solver_chol.c) */
    int chol_ready;   /* the structures below match L */
    int *cp, *ci, *cq; /* K's lower triangle in factor order: rows, and positions in A->x */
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
    int xf_own;        /* xf is its own block (kiri's float mode), not in L->x */
};

/* CHOLMOD's errors in this thread go to err from now on (solver_factor.c). */
void pd_cholmod_errors_to(kiri_error *err);

/* solver_matrix.c: K's pattern (and the components of the constraint graph),
 * then its values with the masses and the regularisation of weak components. */
int pd_matrix_pattern(pd_solver *pd, kiri_error *err);
int pd_matrix_values(pd_solver *pd, int reg_all, kiri_error *err);

/* solver_ksolve.c: kiri's supernodal solves of L L^T y = y in place (y in
 * the factor's order, x y z interleaved: the iteration works in that order),
 * subtrees of the elimination tree on the threads. */
int pd_ksolve_tree(pd_factor *f, kiri_error *err);
int pd_ksolve_partition(pd_factor *f, int threads, kiri_error *err);
/* Rows lo..hi of the plain step: x += y, y's rows zeroed (the next residual
 * is summed into them); returns their largest |y_i|^2. With x NULL, only
 * that. */
double pd_take_step(double *y, double *x, int lo, int hi);
/* With x (3n, the same order), also take the plain step (pd_take_step) on
 * the rows each thread solved; returns its largest |y_i|^2 (0 without x). */
double pd_ksolve_run(pd_factor *f, double *y, int threads, double *x);
/* own[k] (n) = the thread whose subtrees hold column k (the top's: 0) in
 * the solve's partition for T threads; 0 when it has none. */
int pd_ksolve_owner(const pd_factor *f, int T, unsigned char *own);
void pd_ksolve_free(pd_factor *f);
/* Forget the float factor (freeing it when it is its own block). */
void pd_float_drop(pd_factor *f);

/* solver_chol.c: kiri's multifrontal numeric factorization into L (which
 * must be supernodal and postordered; otherwise analyse leaves chol_ready 0
 * and CHOLMOD factorizes). analyse after every cholmod_analyze and
 * pd_ksolve_tree; factorize sets L->minor to n or the failed column, fills
 * dinv and min_pivot, and with want_float keeps only a float factor in xf
 * (L stays symbolic). */
int pd_chol_analyse(pd_factor *f, kiri_error *err);
/* solver_dense.c: the small fronts' dense work. pd_dense_panel factors X
 * (nr x nc, column-major, ld nr) in place: its top nc x nc block becomes the
 * lower Cholesky factor L11 (the strict upper part untouched), the rows
 * below it A21 L11^-T; returns 0, or the 1-based column whose pivot is not
 * positive (as dpotrf's info). pd_dense_syrk: U (m x m, lower triangle)
 * -= B B^T, B m x k with ld. */
/* Fronts of up to this many rows use these, larger ones LAPACK and the
 * BLAS, whose packing pays from about there (a front of 300 x 100: 1.3x
 * faster here, 500 x 200: 0.9x; scratch benchmark against OpenBLAS 0.3.21
 * on this machine). A variable so that tests reach both paths. */
extern int pd_dense_max_rows;
int pd_dense_panel(double *X, int nr, int nc);
void pd_dense_syrk(double *U, int m, const double *B, int ld, int k);
/* The float factor's diagonal blocks of up to PD_INV_MAX_COLS columns hold
 * their inverses: the solves multiply by them (independent rows) instead of
 * substituting (a chain of nc dependent steps, the larger part of a small
 * supernode's time). The N=100 sheet: 1166 of its 1198 supernodes have up
 * to 16 columns, 25 more up to 32; its global step 0.263 -> 0.231 ms
 * (median of 5 alternating runs), the factorization 1.85 -> 2.0 ms. Wider
 * blocks' rows no longer fit in registers, and their substitution's chains
 * are long enough to overlap. */
#define PD_INV_MAX_COLS 32
/* The top nc x nc block of X (ld nr; nc <= PD_INV_MAX_COLS), a lower
 * triangle with a positive diagonal, replaced by its inverse; its strict
 * upper part set to zero. */
void pd_dense_trinv(double *X, int nr, int nc);
int pd_chol_factorize(pd_factor *f, int threads, int want_float, kiri_error *err);
void pd_chol_free(pd_factor *f);

#endif
