/* solver_ksolve.c - kiri's triangular solves on a supernodal factor: the
 * elimination tree of supernodes split into subtrees for the threads (the top
 * separators serially), kernels for double or float values, 3 right-hand
 * sides interleaved. Reads the factor in CHOLMOD's layout. */
#include "solver/linsolve/ls_kiri_int.h"

#include "base/alloc.h"

#include <string.h>

void pd_float_drop(pd_kfactor *f)
{
    kiri_huge_free(f->xf);
    f->xf = NULL;
}

/* The partition of the solve for a thread count (pd_ksolve_partition). */
static void partition_free(pd_kfactor *f)
{
    kiri_free(f->tasks), f->tasks = NULL;
    kiri_free(f->top), f->top = NULL;
    kiri_free(f->topcols), f->topcols = NULL;
    kiri_free(f->acc), f->acc = NULL;
    kiri_free(f->ws), f->ws = NULL;
    f->ws_threads = 0;
    f->ntasks = f->ntop = f->ntopcols = 0;
    f->share = 0;
    f->part_threads = 0;
}

void pd_ksolve_free(pd_kfactor *f)
{
    pd_float_drop(f);
    kiri_free(f->dinv), f->dinv = NULL;
    kiri_free(f->sparent), f->sparent = NULL;
    kiri_free(f->sfirst), f->sfirst = NULL;
    kiri_free(f->sweight), f->sweight = NULL;
    kiri_free(f->topmap), f->topmap = NULL;
    partition_free(f);
}

/* ------------------------------------------------------------------------ */
/* kiri's supernodal solve: the elimination tree of supernodes, split into
 * subtrees for the threads (the top separators are solved serially). */

int pd_ksolve_tree(pd_kfactor *f, kiri_error *err)
{
    cholmod_factor *L = f->L;
    int ns = (int)L->nsuper, n = (int)L->n;
    const int *super = L->super, *pi = L->pi, *Ls = L->s;
    pd_ksolve_free(f);
    int *smap = kiri_malloc((size_t)n * sizeof(int));
    int *cnt = kiri_malloc((size_t)(ns ? ns : 1) * sizeof(int));
    f->sparent = kiri_malloc((size_t)(ns ? ns : 1) * sizeof(int));
    f->sfirst = kiri_malloc((size_t)(ns ? ns : 1) * sizeof(int));
    f->sweight = kiri_malloc((size_t)(ns ? ns : 1) * sizeof(double));
    f->dinv = kiri_malloc((size_t)n * sizeof(double));
    f->topmap = kiri_malloc((size_t)n * sizeof(int));
    if (!smap || !cnt || !f->sparent || !f->sfirst || !f->sweight || !f->dinv || !f->topmap) {
        kiri_free(smap);
        kiri_free(cnt);
        pd_ksolve_free(f);
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (supernodal tree)");
    }
    for (int s = 0; s < ns; s++)
        for (int j = super[s]; j < super[s + 1]; j++)
            smap[j] = s;
    for (int s = 0; s < ns; s++) {
        int nc = super[s + 1] - super[s], nr = pi[s + 1] - pi[s];
        f->sparent[s] = nr > nc ? smap[Ls[pi[s] + nc]] : -1;
        f->sfirst[s] = s;
        f->sweight[s] = (double)nr * nc - 0.5 * (double)nc * (nc - 1);
        cnt[s] = 1;
    }
    f->postordered = 1;
    for (int s = 0; s < ns; s++) {
        int p = f->sparent[s];
        if (p >= 0) {
            if (p <= s)
                f->postordered = 0;
            else {
                if (f->sfirst[s] < f->sfirst[p])
                    f->sfirst[p] = f->sfirst[s];
                cnt[p] += cnt[s];
            }
        }
    }
    for (int s = 0; s < ns && f->postordered; s++)
        if (s - f->sfirst[s] + 1 != cnt[s])
            f->postordered = 0;
    kiri_free(smap);
    kiri_free(cnt);
    return KIRI_OK;
}

/* One thread's solve workspace, for a supernode of m + nc rows: three
 * coordinates of the m rows below its diagonal, the backward products (3 nc)
 * and the diagonal block's rows as vectors of four (4 nc). */
static size_t ws_size(const cholmod_factor *L)
{
    const int *pi = L->pi;
    int mx = 1;
    for (size_t s = 0; s < L->nsuper; s++)
        if (pi[s + 1] - pi[s] > mx)
            mx = pi[s + 1] - pi[s];
    return 7 * (size_t)mx;
}

/* The solve's partition: subtrees weighted by their factor entries. */
int pd_ksolve_partition(pd_kfactor *f, int T, kiri_error *err)
{
    cholmod_factor *L = f->L;
    int ns = (int)L->nsuper, n = (int)L->n;
    const int *super = L->super;
    partition_free(f);
    f->part_threads = T;
    size_t wsz = ws_size(L);
    f->ws_size = wsz;
    f->ws = kiri_malloc((size_t)T * wsz * sizeof(double));
    f->ws_threads = T;
    if (!f->ws)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (solve workspace)");
    if (T <= 1 || !f->postordered || ns < 2)
        return KIRI_OK;
    pd_split sp;
    int rc = pd_tree_split(ns, f->sparent, f->sweight, T, &sp, err);
    if (rc || sp.n == 0)
        return rc;
    int ntop = 0;
    for (int s = 0; s < ns; s++)
        ntop += sp.istop[s];
    f->tasks = kiri_malloc((size_t)sp.n * sizeof(pd_task));
    f->top = kiri_malloc((size_t)(ntop ? ntop : 1) * sizeof(int));
    if (!f->tasks || !f->top) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (solve partition)");
        goto done;
    }
    for (int q = 0; q < sp.n; q++) {
        int s = sp.root[q];
        f->tasks[q] = (pd_task){f->sfirst[s], s, super[s + 1] - 1, sp.thread[q]};
    }
    f->ntasks = sp.n;
    f->share = sp.share;
    int ncols = 0;
    for (int s = 0; s < ns; s++)
        if (sp.istop[s]) {
            f->top[f->ntop++] = s;
            ncols += super[s + 1] - super[s];
        }
    f->topcols = kiri_malloc((size_t)(ncols ? ncols : 1) * sizeof(int));
    f->acc = kiri_malloc((size_t)T * 3 * (size_t)(ncols ? ncols : 1) * sizeof(double));
    if (!f->topcols || !f->acc) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (solve partition)");
        goto done;
    }
    for (int j = 0; j < n; j++)
        f->topmap[j] = -1;
    for (int q = 0; q < f->ntop; q++) {
        int s = f->top[q];
        for (int j = super[s]; j < super[s + 1]; j++) {
            f->topmap[j] = f->ntopcols;
            f->topcols[f->ntopcols++] = j;
        }
    }
done:
    pd_split_free(&sp);
    if (rc) {
        kiri_free(f->tasks), f->tasks = NULL;
        f->ntasks = 0;
        f->ntop = 0;
    }
    return rc;
}

/* The kernels, for double and float factor values. y holds the three
 * permuted right-hand sides interleaved (x y z of a row in one cache line);
 * dinv the inverse diagonal of L; rows above lim go to the accumulators
 * (interleaved too).
 *
 * On a sheet most of the factor sits in supernodes of 9-16 columns over
 * some 30 rows, where a loop per column spends more on its own overhead and
 * on re-reading its update vector than on the factor. So the rectangular
 * part of a supernode is one register-blocked product: forward, each block
 * of 8 rows keeps its three sums in registers over all columns (one load of
 * L per three FMAs); backward, each pair of columns keeps its six sums over
 * all rows (vectors: v4d, base/simd.h). */

#define KT double
#define KNAME(x) x##_d
#define KLOAD4 load4_d
#define KINV 0
#include "solver/linsolve/solver_kernel.h"
#undef KT
#undef KNAME
#undef KLOAD4
#undef KINV
#define KT float
#define KNAME(x) x##_f
#define KLOAD4 load4_f
#define KINV 1
#include "solver/linsolve/solver_kernel.h"
#undef KT
#undef KNAME
#undef KLOAD4
#undef KINV

int pd_ksolve_owner(const pd_kfactor *f, int T, unsigned char *own)
{
    const cholmod_factor *L = f->L;
    if (f->ntasks == 0 || T <= 1 || T != f->part_threads)
        return 0;
    memset(own, 0, L->n); /* the top's columns: thread 0, which solves them */
    const int *super = L->super;
    for (int q = 0; q < f->ntasks; q++)
        memset(own + super[f->tasks[q].first], f->tasks[q].thread % T,
               (size_t)(super[f->tasks[q].root + 1] - super[f->tasks[q].first]));
    return 1;
}

double pd_take_step(double *y, double *x, int lo, int hi)
{
    double mx = 0;
    for (size_t k = 3 * (size_t)lo; k < 3 * (size_t)hi; k += 3) {
        double d2 = y[k] * y[k] + y[k + 1] * y[k + 1] + y[k + 2] * y[k + 2];
        if (d2 > mx)
            mx = d2;
        if (x) {
            x[k] += y[k], x[k + 1] += y[k + 1], x[k + 2] += y[k + 2];
            y[k] = y[k + 1] = y[k + 2] = 0;
        }
    }
    return mx;
}

double pd_ksolve_run(pd_kfactor *f, double *y, int T, double *x)
{
    const cholmod_factor *L = f->L;
    int n = (int)L->n, ns = (int)L->nsuper;
    const double *Lxd = f->Lx, *dinv = f->dinv;
    const float *Lxf = f->xf;
    size_t wsz = f->ws_size;
    int nacc = f->ntopcols;
#define FWD(s, lim, acc, ws)                                                                       \
    (Lxf ? fwd_f(L, Lxf, dinv, s, y, lim, f->topmap, acc, ws) : fwd_d(L, Lxd, dinv, s, y, lim, f->topmap, acc, ws))
#define BWD(s, ws) (Lxf ? bwd_f(L, Lxf, dinv, s, y, ws) : bwd_d(L, Lxd, dinv, s, y, ws))
    if (f->ntasks == 0 || T <= 1 || T != f->part_threads || L->xsize < PD_PAR_MIN_FACTOR) {
        for (int s = 0; s < ns; s++)
            FWD(s, n, NULL, f->ws);
        for (int s = ns - 1; s >= 0; s--)
            BWD(s, f->ws);
        return x ? pd_take_step(y, x, 0, n) : 0;
    }
    memset(f->acc, 0, (size_t)T * 3 * (size_t)nacc * sizeof(double));
#pragma omp parallel num_threads(T)
    {
        /* the team may be smaller than asked (nested, dynamic): tasks go round it */
        int t, nthr;
        kiri_team(&t, &nthr);
        double *ws = f->ws + (size_t)t * wsz, *acc = f->acc + (size_t)t * 3 * (size_t)nacc;
        for (int q = 0; q < f->ntasks; q++) {
            if (f->tasks[q].thread % nthr != t)
                continue;
            for (int s = f->tasks[q].first; s <= f->tasks[q].root; s++)
                FWD(s, f->tasks[q].lim, acc, ws);
        }
    }
    for (int q = 0; q < nacc; q++) {
        double *yj = y + 3 * (size_t)f->topcols[q];
        for (int t = 0; t < T; t++) {
            const double *acc = f->acc + (size_t)t * 3 * (size_t)nacc + 3 * (size_t)q;
            yj[0] -= acc[0], yj[1] -= acc[1], yj[2] -= acc[2];
        }
    }
    for (int q = 0; q < f->ntop; q++)
        FWD(f->top[q], n, NULL, f->ws);
    for (int q = f->ntop - 1; q >= 0; q--)
        BWD(f->top[q], f->ws);
    /* with x, each thread takes the step on the rows it has just solved, so
     * they stay in its cache for the local step, which gives every thread
     * the constraints on its own rows (pd_local_split); a subtree's rows are
     * read by no other subtree */
    double mx = 0;
    const int *super = L->super;
#pragma omp parallel num_threads(T) reduction(max : mx)
    {
        int t, nthr;
        kiri_team(&t, &nthr);
        double *ws = f->ws + (size_t)t * wsz;
        for (int q = 0; q < f->ntasks; q++) {
            if (f->tasks[q].thread % nthr != t)
                continue;
            for (int s = f->tasks[q].root; s >= f->tasks[q].first; s--)
                BWD(s, ws);
            if (x) {
                double m = pd_take_step(y, x, super[f->tasks[q].first], super[f->tasks[q].root + 1]);
                mx = m > mx ? m : mx;
            }
        }
    }
    /* the top's rows last: every subtree's backward solve reads them */
    for (int q = 0; x && q < f->ntop; q++) {
        double m = pd_take_step(y, x, super[f->top[q]], super[f->top[q] + 1]);
        mx = m > mx ? m : mx;
    }
#undef FWD
#undef BWD
    return mx;
}

