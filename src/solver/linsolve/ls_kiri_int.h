/* ls_kiri_int.h - kiri's backend, private to the three files that make it:
 * its record (ls_kiri.c), its multifrontal factorization (solver_chol.c)
 * and its supernodal solves (solver_ksolve.c). */
#ifndef KIRI_LS_KIRI_INT_H
#define KIRI_LS_KIRI_INT_H

#include "solver/linsolve/linsolve_int.h"

/* From this many factor entries the automatic precision is float: the solve
 * then reads half the bytes, and the first factorization faults in half the
 * fresh memory, while the presets end at the same gaps to a converged
 * reference. The exact preset stays in double. */
#define PD_FLOAT_MIN_FACTOR 300000

/* Below this many factor entries the solve stays serial: waking threads
 * (a parallel region's start and end) costs more than the work. */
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
int pd_chol_factorize(pd_kfactor *f, int threads, int want_float, kiri_error *err);
void pd_chol_free(pd_kfactor *f);

#endif
