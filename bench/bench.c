/* bench.c - building issue 4's comparison sheet, running a case with its
 * figures (timings, energies at 1/10/100/1000 iterations, factor size,
 * bandwidth bound, peak memory), and the speed-versus-accuracy runs. */
#include "bench/bench.h"

#include "base/alloc.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

const int bench_marks[BENCH_MARKS] = {1, 10, 100, 1000};

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

void bench_case_default(bench_case *c)
{
    memset(c, 0, sizeof *c);
    c->n = 100;
    c->iters = 1000;
    c->ordering = PD_ORDER_AUTO;
    c->backend = PD_SOLVE_AUTO;
    c->precision = PD_PREC_AUTO;
}

int bench_sheet(int N, int bending, pd_solver **out, kiri_error *err)
{
    *out = NULL;
    if (N < 2 || N > 20000)
        return kiri_fail(err, KIRI_ERR_RANGE, "bench: N = %d must be in 2..20000", N);
    int n = N * N;
    double *x = kiri_malloc(3 * (size_t)n * sizeof(double));
    if (!x)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (bench sheet)");
    for (int j = 0; j < N; j++)
        for (int i = 0; i < N; i++) {
            double *p = x + 3 * ((size_t)j * N + i);
            p[0] = i, p[1] = j, p[2] = 1e-3 * sin((double)i) * cos((double)j);
        }
    pd_solver *pd = pd_new(n, x, err);
    int rc = KIRI_OK;
    if (!pd) {
        rc = err ? err->status : KIRI_ERR_NOMEM;
        goto out;
    }
#define V(i, j) ((j) * N + (i))
#define CHECK(call)                                                                                \
    do {                                                                                           \
        if ((rc = (call)) < 0)                                                                     \
            goto out;                                                                              \
    } while (0)
    /* edges, cell by cell: horizontal, vertical, diagonal */
    for (int j = 0; j < N; j++)
        for (int i = 0; i < N; i++) {
            if (i + 1 < N)
                CHECK(pd_add_edge_strain(pd, V(i, j), V(i + 1, j), 1, 1, 1, err));
            if (j + 1 < N)
                CHECK(pd_add_edge_strain(pd, V(i, j), V(i, j + 1), 1, 1, 1, err));
            if (i + 1 < N && j + 1 < N)
                CHECK(pd_add_edge_strain(pd, V(i, j), V(i + 1, j + 1), 1, 1, 1, err));
        }
    for (int i = 0; i < N; i++) {
        const double *p = x + 3 * (size_t)V(i, N - 1);
        CHECK(pd_add_closeness(pd, V(i, N - 1), 1e3, p, err));
    }
    const double *c = x + 3 * (size_t)V(N - 1, 0);
    double t[3] = {c[0] + 0.3 * N, c[1] - 0.1 * N, c[2] + 0.2 * N};
    CHECK(pd_add_closeness(pd, V(N - 1, 0), 1e2, t, err));
    if (bending) {
        /* Triangles of cell (i, j): A = (i,j) (i+1,j) (i+1,j+1), B = (i,j) (i+1,j+1) (i,j+1). */
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                /* horizontal edge (i,j)-(i+1,j): A of cell (i,j) above, B of cell (i,j-1) below */
                if (i + 1 < N && j > 0 && j + 1 < N)
                    CHECK(pd_add_bending(pd, V(i, j), V(i + 1, j), V(i + 1, j + 1), V(i, j - 1), 1, 1, 1, err));
                /* vertical edge (i,j)-(i,j+1): B of cell (i,j), A of cell (i-1,j) */
                if (j + 1 < N && i > 0 && i + 1 < N)
                    CHECK(pd_add_bending(pd, V(i, j), V(i, j + 1), V(i + 1, j + 1), V(i - 1, j), 1, 1, 1, err));
                /* diagonal (i,j)-(i+1,j+1): A and B of cell (i,j) */
                if (i + 1 < N && j + 1 < N)
                    CHECK(pd_add_bending(pd, V(i, j), V(i + 1, j + 1), V(i + 1, j), V(i, j + 1), 1, 1, 1, err));
            }
    }
#undef CHECK
#undef V
    rc = KIRI_OK;
out:
    kiri_free(x);
    if (rc < 0)
        pd_free(&pd);
    *out = pd;
    return rc < 0 ? rc : KIRI_OK;
}

/* Largest |l/L - 1| over the sheet's edges; sn[i] = sin i, cs[j] = cos j give
 * the rest heights without a sine per edge. */
static double sheet_edge_error(const double *x, int N, const double *sn, const double *cs)
{
    double worst = 0;
    for (int j = 0; j < N; j++)
        for (int i = 0; i < N; i++) {
            int a = j * N + i;
            double za = 1e-3 * sn[i] * cs[j];
            for (int k = 0; k < 3; k++) {
                int di = k != 1, dj = k != 0;
                if (i + di >= N || j + dj >= N)
                    continue;
                int b = a + di + dj * N;
                double r2 = 1e-3 * sn[i + di] * cs[j + dj] - za;
                double L = sqrt((double)(di + dj) + r2 * r2);
                const double *p = x + 3 * (size_t)a, *q = x + 3 * (size_t)b;
                double d0 = q[0] - p[0], d1 = q[1] - p[1], d2 = q[2] - p[2];
                double e = fabs(sqrt(d0 * d0 + d1 * d1 + d2 * d2) / L - 1);
                if (e > worst)
                    worst = e;
            }
        }
    return worst;
}

typedef struct mark_ctx {
    pd_solver *pd;
    int N;
    bench_result *r;
    const double *sn, *cs;
    double spent; /* seconds in here, taken off the iteration time */
} mark_ctx;

static int mark_cb(void *data, int it, double energy, double seconds)
{
    (void)seconds;
    mark_ctx *m = data;
    for (int k = 0; k < BENCH_MARKS; k++)
        if (it == bench_marks[k]) {
            double t = now();
            m->r->energy[k] = energy;
            m->r->edge_err[k] = sheet_edge_error(pd_positions(m->pd), m->N, m->sn, m->cs);
            m->spent += now() - t;
        }
    return 0;
}

double bench_peak_rss_mb(void)
{
    struct rusage ru;
    if (getrusage(RUSAGE_SELF, &ru))
        return NAN;
    return (double)ru.ru_maxrss / 1024.0;
}

double bench_bandwidth_gbs(int threads, int mb)
{
    size_t n = (size_t)mb * 1024 * 1024 / sizeof(double);
    double *a = kiri_malloc(n * sizeof(double));
    if (!a)
        return NAN;
    int T = threads;
#ifdef _OPENMP
    if (T <= 0)
        T = omp_get_num_procs();
#else
    T = 1;
    (void)T; /* (read only by the pragmas, which are off) */
#endif
#pragma omp parallel for num_threads(T)
    for (size_t i = 0; i < n; i++)
        a[i] = (double)(i & 1023);
    double best = INFINITY, sink = 0;
    for (int rep = 0; rep < 5; rep++) {
        double t = now(), s = 0;
#pragma omp parallel for num_threads(T) reduction(+ : s)
        for (size_t i = 0; i < n; i++)
            s += a[i];
        t = now() - t;
        sink += s;
        if (t < best)
            best = t;
    }
    kiri_free(a);
    if (!(sink >= 0))
        return NAN;
    return (double)n * sizeof(double) / best / 1e9;
}

int bench_run(const bench_case *c, bench_result *r, kiri_error *err)
{
    memset(r, 0, sizeof *r);
    for (int k = 0; k < BENCH_MARKS; k++)
        r->energy[k] = r->edge_err[k] = NAN;
    pd_solver *pd = NULL;
    int rc = bench_sheet(c->n, c->bending, &pd, err);
    if (rc)
        return rc;
    pd_settings s;
    pd_settings_default(&s);
    s.threads = c->threads;
    s.ordering = c->ordering;
    s.backend = c->backend;
    s.precision = c->precision;
    s.accel = c->accel;
    s.max_iters = c->iters;
    s.tol_x = 0; /* run every iteration */
    s.tol_e = 0;
    pd_report rep;
    double t0 = now();
    if ((rc = pd_prepare(pd, &s, &rep, err)))
        goto out;
    double t_prep = now() - t0;
    r->factorize_s = rep.t_factorize;
    r->analyse_s = t_prep - rep.t_factorize;
    r->pattern_s = rep.t_pattern;
    r->ordering_s = rep.t_ordering;
    r->symbolic_s = rep.t_symbolic;
    r->plan_s = rep.t_plan;
    r->scratch_s = rep.t_scratch;
    double *sn = kiri_malloc(2 * (size_t)c->n * sizeof(double));
    if (!sn) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (bench)");
        goto out;
    }
    for (int i = 0; i < c->n; i++)
        sn[i] = sin((double)i), sn[c->n + i] = cos((double)i);
    mark_ctx m = {pd, c->n, r, sn, sn + c->n, 0};
    s.progress = mark_cb;
    s.progress_data = &m;
    t0 = now();
    rc = pd_solve(pd, &s, &rep, err);
    double t_solve = now() - t0 - m.spent;
    if (rc) {
        kiri_free(sn);
        goto out;
    }
    r->n = c->n;
    r->vertices = pd_count(pd);
    r->constraints = pd_constraint_count(pd);
    r->bending = c->bending;
    r->accel = rep.accel;
    r->threads = rep.threads;
    r->threads_local = rep.threads_local;
    r->threads_global = rep.threads_global;
    r->iters = rep.iterations;
    if (rep.iterations > 0) {
        r->ms_per_iter = 1e3 * (t_solve - rep.t_analyse - rep.t_factorize) / rep.iterations;
        r->local_ms = 1e3 * rep.t_local / rep.iterations;
        r->global_ms = 1e3 * rep.t_global / rep.iterations;
        r->accel_ms = 1e3 * rep.t_accel / rep.iterations;
    }
    r->final_energy = rep.energy;
    r->max_rel_edge_err = sheet_edge_error(pd_positions(pd), c->n, sn, sn + c->n);
    kiri_free(sn);
    r->nnz_factor = rep.nnz_factor;
    r->factor_mb = rep.factor_bytes / 1e6;
    r->accel_rejected = rep.accel_rejected;
    r->parallel_tasks = rep.parallel_tasks;
    r->parallel_share = rep.parallel_share;
    r->regularised = rep.regularised;
    r->stop = rep.stop;
    snprintf(r->ordering, sizeof r->ordering, "%s", pd_ordering_name(rep.ordering));
    snprintf(r->backend, sizeof r->backend, "%s", pd_backend_name(rep.backend));
    snprintf(r->precision, sizeof r->precision, "%s", rep.precision == PD_PREC_FLOAT ? "float" : "double");
    /* peak memory before the bandwidth probe allocates its buffer */
    r->peak_rss_mb = bench_peak_rss_mb();
    pd_free(&pd);
    /* the same initialisation again, on a new identical sheet */
    r->init_again_s = NAN;
    if (bench_sheet(c->n, c->bending, &pd, err) == KIRI_OK) {
        pd_report rep2;
        t0 = now();
        if (pd_prepare(pd, &s, &rep2, err) == KIRI_OK)
            r->init_again_s = now() - t0;
        pd_free(&pd);
    }
    r->bandwidth_gbs = bench_bandwidth_gbs(rep.threads, 256);
    r->bound_ms = r->bandwidth_gbs > 0 ? 1e3 * 2 * rep.factor_bytes / (r->bandwidth_gbs * 1e9) : NAN;
out:
    pd_free(&pd);
    return rc;
}

int bench_csv_header(char *buf, size_t size)
{
    return snprintf(buf, size,
                    "n,vertices,constraints,bending,accel,analyse_s,factorize_s,ms_per_iter,local_ms,"
                    "global_ms,energy_1,energy_10,energy_100,energy_1000,max_rel_edge_err,nnz_factor,"
                    "peak_rss_mb,threads,iters,accel_ms,edge_err_1,edge_err_10,edge_err_100,edge_err_1000,"
                    "final_energy,factor_mb,bandwidth_gbs,bound_ms,ordering,backend,precision,"
                    "parallel_tasks,parallel_share,accel_rejected,threads_local,threads_global,init_again_s,pattern_s,ordering_s,symbolic_s,plan_s,scratch_s\n");
}

static int put_num(char *buf, size_t size, double v, const char *fmt)
{
    if (isnan(v))
        return snprintf(buf, size, ",");
    return snprintf(buf, size, fmt, v);
}

int bench_csv_row(const bench_result *r, char *buf, size_t size)
{
    size_t o = 0;
#define PUT(...)                                                                                    \
    do {                                                                                           \
        int k_ = snprintf(buf + o, o < size ? size - o : 0, __VA_ARGS__);                          \
        if (k_ > 0)                                                                                \
            o += (size_t)k_;                                                                       \
    } while (0)
#define PUTN(v, fmt)                                                                               \
    do {                                                                                           \
        int k_ = put_num(buf + o, o < size ? size - o : 0, v, fmt);                                \
        if (k_ > 0)                                                                                \
            o += (size_t)k_;                                                                       \
    } while (0)
    PUT("%d,%d,%d,%d,%d,%.4f,%.4f,%.3f,%.3f,%.3f", r->n, r->vertices, r->constraints, r->bending, r->accel,
        r->analyse_s, r->factorize_s, r->ms_per_iter, r->local_ms, r->global_ms);
    for (int k = 0; k < BENCH_MARKS; k++)
        PUTN(r->energy[k], ",%.10g");
    PUT(",%.6g,%.0f,%.1f,%d,%d,%.3f", r->max_rel_edge_err, r->nnz_factor, r->peak_rss_mb, r->threads,
        r->iters, r->accel_ms);
    for (int k = 0; k < BENCH_MARKS; k++)
        PUTN(r->edge_err[k], ",%.6g");
    PUT(",%.10g,%.2f,%.2f,%.3f,%s,%s,%s,%d,%.3f,%d,%d,%d", r->final_energy, r->factor_mb, r->bandwidth_gbs,
        r->bound_ms, r->ordering, r->backend, r->precision, r->parallel_tasks, r->parallel_share,
        r->accel_rejected, r->threads_local, r->threads_global);
    PUTN(r->init_again_s, ",%.4f");
    PUT(",%.5f,%.5f,%.5f,%.5f,%.5f", r->pattern_s, r->ordering_s, r->symbolic_s, r->plan_s, r->scratch_s);
    PUT("\n");
#undef PUT
#undef PUTN
    return (int)o;
}

/* ------------------------------------------------------------------------ */

typedef struct trace {
    double *t, *e;
    int n, cap;
} trace;

static int trace_cb(void *data, int it, double energy, double seconds)
{
    (void)it;
    trace *tr = data;
    if (tr->n < tr->cap) {
        tr->t[tr->n] = seconds;
        tr->e[tr->n] = energy;
        tr->n++;
    }
    return 0;
}

int bench_accuracy(int N, int bending, int threads, double ref_seconds, bench_acc_row rows[BENCH_ACC_ROWS],
                   double *e_ref, int *ref_iters, kiri_error *err)
{
    pd_solver *pd = NULL;
    int rc = bench_sheet(N, bending, &pd, err);
    if (rc)
        return rc;
    double *x0 = kiri_malloc(3 * (size_t)pd_count(pd) * sizeof(double));
    if (!x0) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (bench)");
        goto out;
    }
    memcpy(x0, pd_positions(pd), 3 * (size_t)pd_count(pd) * sizeof(double));
    pd_settings s;
    pd_report rep;
    /* the reference: accelerated, double, until converged tightly or out of time */
    pd_settings_default(&s);
    s.threads = threads;
    s.accel = 1;
    s.max_iters = 1000000;
    s.tol_x = 1e-13;
    s.tol_e = 1e-15;
    s.max_seconds = ref_seconds;
    if ((rc = pd_solve(pd, &s, &rep, err)))
        goto out;
    double ref = rep.energy;
    *ref_iters = rep.iterations;
    int k = 0;
    for (int p = PD_PRESET_DRAFT; p <= PD_PRESET_EXACT; p++)
        for (int a = 0; a <= 1; a++, k++) {
            if ((rc = pd_set_positions(pd, x0, err)))
                goto out;
            pd_settings_default(&s);
            pd_settings_preset(&s, (pd_preset)p);
            s.threads = threads;
            s.accel = a;
            s.max_seconds = ref_seconds;
            if ((rc = pd_prepare(pd, &s, NULL, err)))
                goto out;
            if ((rc = pd_solve(pd, &s, &rep, err)))
                goto out;
            rows[k].preset = (pd_preset)p;
            rows[k].accel = a;
            rows[k].seconds = rep.t_total - rep.t_factorize - rep.t_analyse;
            rows[k].iterations = rep.iterations;
            rows[k].energy = rep.energy;
            rows[k].stop = rep.stop;
            if (rep.energy < ref)
                ref = rep.energy;
        }
    for (k = 0; k < BENCH_ACC_ROWS; k++)
        rows[k].gap = ref > 0 ? (rows[k].energy - ref) / ref : rows[k].energy - ref;
    *e_ref = ref;
out:
    kiri_free(x0);
    pd_free(&pd);
    return rc;
}

int bench_budgets(int N, int bending, int threads, const double *budgets, int nb, double *plain,
                  double *accel, kiri_error *err)
{
    pd_solver *pd = NULL;
    int rc = bench_sheet(N, bending, &pd, err);
    if (rc)
        return rc;
    double tmax = 0;
    for (int k = 0; k < nb; k++)
        if (budgets[k] > tmax)
            tmax = budgets[k];
    size_t n3 = 3 * (size_t)pd_count(pd);
    double *x0 = kiri_malloc(n3 * sizeof(double));
    trace tr = {0};
    tr.cap = 2000000;
    tr.t = kiri_malloc((size_t)tr.cap * sizeof(double));
    tr.e = kiri_malloc((size_t)tr.cap * sizeof(double));
    if (!x0 || !tr.t || !tr.e) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (bench)");
        goto out;
    }
    memcpy(x0, pd_positions(pd), n3 * sizeof(double));
    pd_settings s;
    pd_settings_default(&s);
    s.threads = threads;
    if ((rc = pd_prepare(pd, &s, NULL, err)))
        goto out;
    for (int a = 0; a <= 1; a++) {
        if ((rc = pd_set_positions(pd, x0, err)))
            goto out;
        pd_settings_default(&s);
        s.threads = threads;
        s.accel = a;
        s.max_iters = 10000000;
        s.tol_x = 0;
        s.tol_e = 0;
        s.max_seconds = tmax;
        s.progress = trace_cb;
        s.progress_data = &tr;
        tr.n = 0;
        pd_report rep;
        if ((rc = pd_solve(pd, &s, &rep, err)))
            goto out;
        double *dst = a ? accel : plain;
        for (int k = 0; k < nb; k++) {
            dst[k] = NAN;
            for (int q = 0; q < tr.n && tr.t[q] <= budgets[k]; q++)
                dst[k] = tr.e[q];
        }
    }
out:
    kiri_free(x0);
    kiri_free(tr.t);
    kiri_free(tr.e);
    pd_free(&pd);
    return rc;
}
