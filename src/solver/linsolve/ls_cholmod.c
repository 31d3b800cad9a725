/* ls_cholmod.c - the CHOLMOD backend of the global step (cholmod_analyze,
 * cholmod_factorize, cholmod_solve2 with reused workspace: short, and the
 * oracle kiri's backend is tested against), and what both backends share
 * of CHOLMOD: its setup, its allocation hooks, its status, its analysis. */
#include "solver/linsolve/linsolve_int.h"

#include "base/alloc.h"
#include "solver/linsolve/solver_order.h"
#include "solver/linsolve/solver_symbolic.h"

#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

/* ------------------------------------------------------------------------ */
/* Errors: the handler keeps CHOLMOD's words for the status check that
 * follows the call (pd_cm_status), which is the one place they become a
 * kiri_status; nothing outlives that check. */

static _Thread_local struct {
    int status, line;
    char text[200], file[64];
} cm_msg;
static _Atomic long cholmod_leaked;

long pd_cholmod_leaked(void) { return cholmod_leaked; }

static void cholmod_handler(int status, const char *file, int line, const char *message)
{
    if (status >= 0 || cm_msg.status < 0) /* warnings are read from the common; the first error wins */
        return;
    const char *base = file ? strrchr(file, '/') : NULL;
    cm_msg.status = status;
    cm_msg.line = line;
    snprintf(cm_msg.text, sizeof cm_msg.text, "%s", message ? message : "?");
    snprintf(cm_msg.file, sizeof cm_msg.file, "%s", base ? base + 1 : file ? file : "?");
}

int pd_cm_status(cholmod_common *c, int ok, const char *what, kiri_error *err)
{
    int st = c->status < 0 ? c->status : cm_msg.status < 0 ? cm_msg.status : 0;
    int rc = KIRI_OK;
    if (!ok || st < 0) {
        int kst = st == CHOLMOD_OUT_OF_MEMORY ? KIRI_ERR_NOMEM : KIRI_ERR_NUMERIC;
        const char *name = st == CHOLMOD_OUT_OF_MEMORY  ? "out of memory"
                           : st == CHOLMOD_TOO_LARGE    ? "problem too large"
                           : st == CHOLMOD_INVALID      ? "invalid input"
                           : st == CHOLMOD_NOT_INSTALLED ? "method not installed"
                                                         : "error";
        if (cm_msg.status < 0)
            rc = kiri_fail(err, kst, "CHOLMOD %s: %s (%s:%d)", name, cm_msg.text, cm_msg.file, cm_msg.line);
        else
            rc = kiri_fail(err, kst, "CHOLMOD %s failed (status %d)", what, st);
    }
    cm_msg.status = 0;
    return rc;
}

/* CHOLMOD allocates through kiri's allocator, so that failure injection
 * reaches it. (Its blocks may be grown with realloc, so none of them can
 * come from kiri_huge_alloc; kiri's backend keeps its factor's values in
 * blocks of its own, which do.) */
static void *ss_malloc(size_t n) { return kiri_malloc(n); }
static void *ss_calloc(size_t n, size_t size) { return kiri_calloc(n, size); }
static void *ss_realloc(void *p, size_t n) { return kiri_realloc_array(p, n, 1); }
static void ss_free(void *p) { kiri_free(p); }

/* OpenBLAS's threads spin (sched_yield) for a while after every call they
 * take part in, and after every change of their number, which slows the
 * iterations that follow on a machine with few cores. kiri's factorization
 * runs its own threads, so the BLAS gets one, once, for the whole process.
 * Found at run time: any BLAS works. */
static void blas_single_thread(void)
{
    void (*set)(int);
    int (*get)(void);
    void *a = dlsym(RTLD_DEFAULT, "openblas_set_num_threads");
    void *b = dlsym(RTLD_DEFAULT, "openblas_get_num_threads");
    if (!a || !b)
        return;
    memcpy(&set, &a, sizeof set);
    memcpy(&get, &b, sizeof get);
    if (get() != 1) /* setting it even to 1 starts the thread pool */
        set(1);
    /* and its idle workers spin at first: end them (OpenBLAS starts them
     * again if a call ever asks for more threads) */
    void *c = dlsym(RTLD_DEFAULT, "blas_thread_shutdown_");
    if (c) {
        int (*shutdown)(void);
        memcpy(&shutdown, &c, sizeof shutdown);
        shutdown();
    }
}

static void library_setup(void)
{
    blas_single_thread();
    if (SuiteSparse_config.malloc_func != malloc) /* the program installed its own */
        return;
    SuiteSparse_config.malloc_func = ss_malloc;
    SuiteSparse_config.calloc_func = ss_calloc;
    SuiteSparse_config.realloc_func = ss_realloc;
    SuiteSparse_config.free_func = ss_free;
}

void pd_cm_start(cholmod_common *c)
{
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    pthread_once(&once, library_setup);
    cholmod_start(c);
    c->print = 0;
    c->error_handler = cholmod_handler;
    cm_msg.status = 0;
}

void pd_cm_finish(cholmod_common *c)
{
    cholmod_finish(c);
    cholmod_leaked = (long)c->malloc_count;
    cm_msg.status = 0;
}

cholmod_sparse pd_cm_wrap(const pd_csc *K)
{
    cholmod_sparse A = {0};
    A.nrow = A.ncol = (size_t)K->n;
    A.nzmax = (size_t)K->p[K->n];
    A.p = K->p;
    A.i = K->i;
    A.x = K->x;
    A.stype = 1;
    A.itype = CHOLMOD_INT;
    A.xtype = CHOLMOD_REAL;
    A.dtype = CHOLMOD_DOUBLE;
    A.sorted = 1;
    A.packed = 1;
    return A;
}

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
