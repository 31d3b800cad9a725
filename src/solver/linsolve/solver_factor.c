/* solver_factor.c - the global step's CHOLMOD side: analysis (ordering by
 * size), numeric factorization when weights change, the error handler, the
 * float32 copy, and the solve (cholmod_solve2, or kiri's supernodal solves).
 * Only the solver's files include cholmod.h. */
#include "solver/linsolve/solver_factor.h"

#include "base/alloc.h"
#include "solver/linsolve/solver_order.h"
#include "solver/linsolve/solver_symbolic.h"

#include <dlfcn.h>
#include <pthread.h>
#include <stdint.h>
#include <sys/mman.h>
#include <unistd.h>
#include <math.h>
#include <string.h>
#include <stdlib.h>
#ifdef _OPENMP
#include <omp.h>
#endif

/* ------------------------------------------------------------------------ */
/* CHOLMOD errors: copied into the error record of the call in progress. */

static _Thread_local kiri_error *cholmod_err;
static _Atomic long cholmod_leaked;

long pd_cholmod_leaked(void) { return cholmod_leaked; }

void pd_cholmod_errors_to(kiri_error *err) { cholmod_err = err; }

static void cholmod_handler(int status, const char *file, int line, const char *message)
{
    if (status >= 0 || !cholmod_err)
        return;
    const char *what = status == CHOLMOD_OUT_OF_MEMORY ? "out of memory"
                       : status == CHOLMOD_TOO_LARGE   ? "problem too large"
                       : status == CHOLMOD_INVALID     ? "invalid input"
                       : status == CHOLMOD_NOT_INSTALLED ? "method not installed"
                                                         : "error";
    const char *base = file ? strrchr(file, '/') : NULL;
    kiri_fail(cholmod_err, status == CHOLMOD_OUT_OF_MEMORY ? KIRI_ERR_NOMEM : KIRI_ERR_NUMERIC, "CHOLMOD %s: %s (%s:%d)", what, message ? message : "?",
                   base ? base + 1 : file ? file : "?", line);
}

/* CHOLMOD allocates through kiri's allocator: its factor then sits in huge
 * pages like kiri's arrays (alloc.c), and failure injection reaches it. */
static void *ss_malloc(size_t n) { return kiri_malloc(n); }
static void *ss_calloc(size_t n, size_t size) { return kiri_calloc(n, size); }
static void *ss_realloc(void *p, size_t n) { return kiri_realloc_array(p, n, 1); }
static void ss_free(void *p) { kiri_free(p); }

static void blas_single_thread(void);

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

static int factor_new(pd_solver *pd, kiri_error *err)
{
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    pthread_once(&once, library_setup);
    pd_factor *f = kiri_calloc(1, sizeof *f);
    if (!f)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (solver factor)");
    cholmod_err = err;
    cholmod_start(&f->c);
    f->started = 1;
    f->c.print = 0;
    f->c.error_handler = cholmod_handler;
    f->ordering = -1;
    f->backend = -1;
    pd->f = f;
    return KIRI_OK;
}


static void free_numeric(pd_factor *f)
{
    cholmod_free_factor(&f->L, &f->c);
    cholmod_free_dense(&f->B, &f->c);
    cholmod_free_dense(&f->X, &f->c);
    cholmod_free_dense(&f->Y, &f->c);
    cholmod_free_dense(&f->E, &f->c);
    pd_ksolve_free(f);
    pd_chol_free(f);
    f->analysed = f->factored = 0;
}

void pd_factor_free(pd_factor **fp)
{
    if (!fp || !*fp)
        return;
    pd_factor *f = *fp;
    if (f->started) {
        free_numeric(f);
        cholmod_free_sparse(&f->A, &f->c);
        cholmod_finish(&f->c);
        cholmod_leaked = (long)f->c.malloc_count;
    }
    kiri_free(f->comp);
    kiri_free(f->reg);
    kiri_free(f);
    *fp = NULL;
}

/* ------------------------------------------------------------------------ */

static int set_ordering(pd_factor *f, pd_ordering o)
{
    f->c.nmethods = 1;
    f->c.postorder = 1;
    switch (o) {
    case PD_ORDER_METIS: f->c.method[0].ordering = CHOLMOD_METIS; break;
    case PD_ORDER_NESDIS: f->c.method[0].ordering = CHOLMOD_NESDIS; break;
    case PD_ORDER_GEOMETRIC: f->c.method[0].ordering = CHOLMOD_GIVEN; break;
    default: f->c.method[0].ordering = CHOLMOD_AMD; break;
    }
    return 0;
}

/* The smallest pivot relative to its diagonal entry of K: tiny means the
 * matrix is singular in all but rounding. */
static double min_pivot_ratio(const pd_factor *f)
{
    const cholmod_factor *L = f->L;
    const cholmod_sparse *A = f->A;
    const int *Ap = A->p, *perm = L->Perm;
    const double *Ax = A->x, *Lx = L->x;
    double worst = INFINITY;
    int n = (int)L->n;
    if (L->is_super) {
        const int *super = L->super, *pi = L->pi, *px = L->px;
        for (int s = 0; s < (int)L->nsuper; s++) {
            int nr = pi[s + 1] - pi[s];
            for (int j = super[s]; j < super[s + 1]; j++) {
                double d = Lx[px[s] + (size_t)(j - super[s]) * nr + (j - super[s])];
                double k = Ax[Ap[perm[j] + 1] - 1];
                double r = k > 0 ? d * d / k : 0;
                if (r < worst)
                    worst = r;
            }
        }
    } else {
        const int *Lp = L->p;
        for (int j = 0; j < n; j++) {
            double d = Lx[Lp[j]];
            if (L->is_ll)
                d *= d;
            double k = Ax[Ap[perm[j] + 1] - 1];
            double r = k > 0 ? d / k : 0;
            if (r < worst)
                worst = r;
        }
    }
    return worst;
}

/* Debian's CHOLMOD opens an OpenMP region of 4 threads around small loops
 * for every supernode (clearing maps and blocks), which on 2 cores costs
 * more than the loops: run those regions inactive, one thread each. The BLAS
 * keeps its own threads. */
static int serial_openmp_begin(void)
{
#ifdef _OPENMP
    int levels = omp_get_max_active_levels();
    omp_set_max_active_levels(0);
    return levels;
#else
    return 0;
#endif
}

static void serial_openmp_end(int levels)
{
#ifdef _OPENMP
    omp_set_max_active_levels(levels);
#else
    (void)levels;
#endif
}

/* OpenBLAS's threads spin (sched_yield) for about 0.1 s after every call
 * they take part in, and after every change of their number: on 2 cores
 * that halved the speed of the iterations that followed (N=100: 1.2 ms
 * against 0.6). kiri's factorization runs its own threads, so the BLAS
 * gets one, once, for the whole process. Found at run time: any BLAS works. */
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
    /* and its idle workers spin for their first 0.13 s: end them (OpenBLAS
     * starts them again if a call ever asks for more threads) */
    void *c = dlsym(RTLD_DEFAULT, "blas_thread_shutdown_");
    if (c) {
        int (*shutdown)(void);
        memcpy(&shutdown, &c, sizeof shutdown);
        shutdown();
    }
}

/* The float32 copy of the factor for the per-iteration solves, written over
 * the front half of L->x (through memcpy, so no aliasing), the back half's
 * pages handed back to the system: no extra memory. CHOLMOD rewrites all of
 * L->x when it factorizes again. */
static void to_float_in_place(pd_factor *f)
{
    cholmod_factor *L = f->L;
    size_t n = L->xsize;
    char *base = L->x;
    const int *pi = L->pi, *px = L->px, *super = L->super;
    for (size_t s = 0; s < L->nsuper; s++) /* the float factor's small diagonal blocks are inverted */
        if (super[s + 1] - super[s] <= PD_INV_MAX_COLS)
            pd_dense_trinv((double *)(void *)base + px[s], pi[s + 1] - pi[s], super[s + 1] - super[s]);
    double in[512];
    float out[512];
    for (size_t i = 0; i < n; i += 512) {
        size_t k = n - i < 512 ? n - i : 512;
        memcpy(in, base + 8 * i, k * sizeof(double));
        for (size_t q = 0; q < k; q++)
            out[q] = (float)in[q];
        memcpy(base + 4 * i, out, k * sizeof(float));
    }
    long page = sysconf(_SC_PAGESIZE);
    if (page > 0) {
        uintptr_t lo = ((uintptr_t)base + 4 * n + (uintptr_t)page - 1) & ~((uintptr_t)page - 1);
        uintptr_t hi = ((uintptr_t)base + 8 * n) & ~((uintptr_t)page - 1);
        if (hi > lo)
            madvise((void *)lo, hi - lo, MADV_DONTNEED);
    }
    f->xf = (float *)(void *)base;
}

int pd_factor_is_float(const pd_solver *pd) { return pd->f && pd->f->xf; }

void pd_factor_float_failed(pd_solver *pd)
{
    if (pd->f)
        pd->f->float_failed = 1;
}

static int factorize(pd_solver *pd, int reg_all, int want_float, kiri_error *err)
{
    pd_factor *f = pd->f;
    int rc = pd_matrix_values(pd, reg_all, err);
    if (rc)
        return rc;
    cholmod_err = err;
    double t0 = pd_now();
    int ok = 1;
    if (f->chol_ready) {
        if (pd_chol_factorize(f, f->threads, want_float, err))
            ok = 0;
    } else {
        int levels = serial_openmp_begin();
        ok = cholmod_factorize(f->A, f->L, &f->c);
        serial_openmp_end(levels);
    }
    f->t_factorize += pd_now() - t0;
    pd->n_factorize++;
    if (!ok || f->c.status < 0) {
        if (err && err->status == KIRI_OK)
            kiri_fail(err, KIRI_ERR_NUMERIC, "CHOLMOD factorization failed (status %d)",
                           f->c.status);
        return err ? err->status : KIRI_ERR_NUMERIC;
    }
    if (f->L->minor < f->L->n || (f->chol_ready ? f->min_pivot : min_pivot_ratio(f)) < 1e-12) {
        if (!reg_all)
            return factorize(pd, 1, want_float, err); /* regularise every component once */
        int col = f->L->minor < f->L->n ? ((int *)f->L->Perm)[f->L->minor] : -1;
        return kiri_fail(err, KIRI_ERR_NUMERIC, "matrix not positive definite even regularised (point %d)", col);
    }
    return KIRI_OK;
}

int pd_factor_prepare(pd_solver *pd, const pd_settings *s, pd_report *rep, kiri_error *err)
{
    int rc;
    if (!pd->f && (rc = factor_new(pd, err)))
        return rc;
    pd_factor *f = pd->f;
    cholmod_err = err;
    f->t_analyse = f->t_factorize = 0;
    f->t_pattern = f->t_ordering = f->t_symbolic = f->t_plan = 0;
    int analysed = 0, factored = 0;
    pd_backend be = s->backend == PD_SOLVE_AUTO ? PD_SOLVE_KIRI : s->backend;
    pd_ordering ord = s->ordering;
    if (ord == PD_ORDER_AUTO)
        ord = pd->n < PD_GEOMETRIC_MIN_N ? PD_ORDER_AMD : PD_ORDER_GEOMETRIC;
    pd_precision prec = be == PD_SOLVE_KIRI ? s->precision : PD_PREC_DOUBLE;
    if (pd->structure_dirty) {
        free_numeric(f);
        double t0 = pd_now();
        if ((rc = pd_matrix_pattern(pd, err)))
            return rc;
        f->t_pattern = pd_now() - t0;
        pd->structure_dirty = 0;
        pd->values_dirty = 1;
    }
    if (!f->L || ord != f->ordering || be != f->backend) {
        free_numeric(f);
        set_ordering(f, ord);
        f->c.supernodal = be == PD_SOLVE_CHOLMOD_SIMPLICIAL ? CHOLMOD_SIMPLICIAL : CHOLMOD_SUPERNODAL;
        double t0 = pd_now();
        if (ord == PD_ORDER_GEOMETRIC) {
            pd_graph g;
            if ((rc = pd_graph_build(pd->n, f->A->p, f->A->i, &g, err)))
                return rc;
            int *perm = kiri_malloc((size_t)pd->n * sizeof *perm);
            rc = perm ? pd_order_geometric(&g, pd->rest, pd_threads(s->threads), perm, err)
                      : kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (ordering)");
            if (rc) {
                kiri_free(perm);
                pd_graph_free(&g);
                return rc;
            }
            f->t_ordering = pd_now() - t0;
            /* kiri's solve and factorization take its own symbolic analysis;
             * CHOLMOD's backends keep CHOLMOD's */
            f->L = be == PD_SOLVE_KIRI ? pd_symbolic(&g, perm, &f->c, err)
                                       : cholmod_analyze_p(f->A, perm, NULL, 0, &f->c);
            kiri_free(perm);
            pd_graph_free(&g);
            f->t_symbolic = pd_now() - t0 - f->t_ordering;
        } else {
            f->L = cholmod_analyze(f->A, &f->c); /* ordering and symbolic in one */
            f->t_symbolic = pd_now() - t0;
        }
        pd->n_analyse++;
        if (!f->L) {
            if (err && err->status == KIRI_OK)
                kiri_fail(err, KIRI_ERR_NUMERIC, "CHOLMOD analysis failed (status %d)",
                               f->c.status);
            return err ? err->status : KIRI_ERR_NUMERIC;
        }
        f->ordering = ord;
        f->backend = be;
        double t1 = pd_now();
        if (be == PD_SOLVE_KIRI && ((rc = pd_ksolve_tree(f, err)) || (rc = pd_chol_analyse(f, err)))) {
            free_numeric(f); /* a half-built analysis must not be taken for done next time */
            return rc;
        }
        f->t_plan = pd_now() - t1;
        f->t_analyse = f->t_pattern + f->t_ordering + f->t_symbolic + f->t_plan;
        analysed = 1;
        pd->values_dirty = 1;
    }
    f->threads = pd_threads(s->threads);
    if (prec == PD_PREC_AUTO)
        prec = f->L->xsize >= PD_FLOAT_MIN_FACTOR && !f->float_failed ? PD_PREC_FLOAT : PD_PREC_DOUBLE;
    if (pd->values_dirty || !f->factored || (f->xf && prec == PD_PREC_DOUBLE)) {
        /* (a float factor has no double one beside it: back to double means
         * factorizing again) */
        f->factored = 0;
        pd_float_drop(f);
        /* kiri's factorization writes a float factor directly, so the double
         * one never exists (N=1000: 281 MB less at the peak) */
        if ((rc = factorize(pd, 0, f->chol_ready && prec == PD_PREC_FLOAT, err)))
            return rc;
        factored = 1;
        f->precision = f->xf ? PD_PREC_FLOAT : PD_PREC_DOUBLE;
        if (be == PD_SOLVE_KIRI && !f->chol_ready) {
            const cholmod_factor *L = f->L;
            const int *super = L->super, *pi = L->pi, *px = L->px;
            const double *x = L->x;
            for (size_t q = 0; q < L->nsuper; q++) {
                int nr = pi[q + 1] - pi[q];
                for (int j = super[q]; j < super[q + 1]; j++)
                    f->dinv[j] = 1 / x[px[q] + (size_t)(j - super[q]) * nr + (j - super[q])];
            }
        }
        f->factored = 1;
        pd->values_dirty = 0;
    }
    if (prec == PD_PREC_FLOAT && !f->xf) {
        to_float_in_place(f);
        f->precision = PD_PREC_FLOAT;
    }
    int T = f->threads;
    if (be == PD_SOLVE_KIRI && f->part_threads != T && (rc = pd_ksolve_partition(f, T, err))) {
        f->part_threads = 0; /* partitioned again next time */
        return rc;
    }
    if (rep) {
        rep->analysed = analysed;
        rep->factorized = factored;
        rep->t_analyse = f->t_analyse;
        rep->t_factorize = f->t_factorize;
        rep->t_pattern = f->t_pattern;
        rep->t_ordering = f->t_ordering;
        rep->t_symbolic = f->t_symbolic;
        rep->t_plan = f->t_plan;
    }
    return KIRI_OK;
}

const int *pd_factor_perm(const pd_solver *pd)
{
    const pd_factor *f = pd->f;
    if (!f || !f->L || pd->structure_dirty || f->backend != PD_SOLVE_KIRI)
        return NULL;
    return f->L->Perm;
}

int pd_factor_owner(const pd_solver *pd, int T, unsigned char *own)
{
    const pd_factor *f = pd->f;
    if (!pd_factor_perm(pd) || !f->factored)
        return 0;
    return pd_ksolve_owner(f, T, own);
}

/* The solve (and with x the step, x += d, r = 0) in kiri's backend. */
static void ksolve(pd_solver *pd, double *r, int threads, double *x, double *dmax)
{
    pd_factor *f = pd->f;
    int T = pd_threads(threads);
    double mx = pd_ksolve_run(f, r, T, x);
    if (dmax && !x)
        mx = pd_take_step(r, NULL, 0, pd->n);
    if (dmax)
        *dmax = sqrt(mx);
}

int pd_factor_step(pd_solver *pd, double *r, double *x, int threads, double *dmax, kiri_error *err)
{
    if (pd->f->backend == PD_SOLVE_KIRI) {
        ksolve(pd, r, threads, x, dmax);
        return KIRI_OK;
    }
    int rc = pd_factor_solve(pd, r, threads, NULL, err);
    if (rc)
        return rc;
    double mx = pd_take_step(r, x, 0, pd->n);
    if (dmax)
        *dmax = sqrt(mx);
    return KIRI_OK;
}

int pd_factor_solve(pd_solver *pd, double *r, int threads, double *dmax, kiri_error *err)
{
    pd_factor *f = pd->f;
    int n = pd->n;
    cholmod_err = err;
    if (f->backend == PD_SOLVE_KIRI) {
        /* r is in the factor's order already (pd->sperm) */
        ksolve(pd, r, threads, NULL, dmax);
        return KIRI_OK;
    }
    if (!f->B) {
        f->B = cholmod_allocate_dense((size_t)n, 3, (size_t)n, CHOLMOD_REAL, &f->c);
        if (!f->B)
            return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (CHOLMOD rhs)");
    }
    double *b = f->B->x;
    for (int i = 0; i < n; i++)
        for (int c = 0; c < 3; c++)
            b[(size_t)c * n + i] = r[3 * (size_t)i + c];
    if (!cholmod_solve2(CHOLMOD_A, f->L, f->B, NULL, &f->X, NULL, &f->Y, &f->E, &f->c)) {
        if (err && err->status == KIRI_OK)
            kiri_fail(err, KIRI_ERR_NUMERIC, "CHOLMOD solve failed (status %d)", f->c.status);
        return err ? err->status : KIRI_ERR_NUMERIC;
    }
    const double *x = f->X->x;
    double mx = 0;
    for (int i = 0; i < n; i++) {
        double *q = r + 3 * (size_t)i, d2 = 0;
        for (int c = 0; c < 3; c++) {
            q[c] = x[(size_t)c * n + i];
            d2 += q[c] * q[c];
        }
        if (d2 > mx)
            mx = d2;
    }
    if (dmax)
        *dmax = sqrt(mx);
    return KIRI_OK;
}

void pd_factor_fill_report(const pd_solver *pd, pd_report *rep)
{
    const pd_factor *f = pd->f;
    if (!f || !f->L)
        return;
    const cholmod_factor *L = f->L;
    rep->ordering = f->ordering;
    rep->backend = f->backend;
    rep->precision = f->precision;
    rep->supernodal = L->is_super;
    rep->regularised_components = f->reg_components;
    rep->regularised_vertices = f->reg_vertices;
    rep->regularised = f->reg_components > 0;
    if (L->is_super) {
        rep->nnz_factor = (double)L->xsize;
        rep->factor_bytes = (double)L->xsize * (f->xf ? 4 : 8) + (double)L->ssize * 4 +
                            (double)L->nsuper * 12;
    } else {
        double nz = 0;
        const int *Lnz = L->nz;
        for (size_t j = 0; j < L->n; j++)
            nz += Lnz[j];
        rep->nnz_factor = nz;
        rep->factor_bytes = nz * 12 + (double)L->n * 8;
    }
    rep->parallel_tasks = f->ntasks;
    rep->parallel_share = f->share;
}
