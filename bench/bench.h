/* bench.h - the solver benchmark's library side: the comparison sheet of
 * issue 4 (N x N points, edge strain, fixed row, pulled corner, optional
 * bending), one case run with its figures, the speed-versus-accuracy runs.
 * Nothing here prints; the `kiri bench` front end does. */
#ifndef KIRI_BENCH_H
#define KIRI_BENCH_H

#include "base/error.h"
#include "solver/solver.h"

#include <stddef.h>

/* The sheet: point (i, j) is number j * N + i at (i, j, 1e-3 sin i cos j);
 * each cell split along (i, j)-(i+1, j+1); edge strain weight 1 range [1, 1]
 * on every edge; closeness 1e3 on row j = N-1; closeness 1e2 on the corner
 * (N-1, 0) with its target moved by (0.3N, -0.1N, 0.2N); optionally bending
 * weight 1 range [1, 1] on every interior edge. Static mode. */
int bench_sheet(int N, int bending, pd_solver **out, kiri_error *err);

typedef struct bench_case {
    int n;       /* N */
    int bending;
    int accel;   /* 0 plain, 1 Anderson */
    int threads; /* 0: all cores */
    int iters;   /* iterations to run */
    pd_ordering ordering;
    pd_backend backend;
    pd_precision precision;
} bench_case;

void bench_case_default(bench_case *c);

#define BENCH_MARKS 4 /* energies after 1, 10, 100, 1000 iterations */
extern const int bench_marks[BENCH_MARKS];

typedef struct bench_result {
    int n, vertices, constraints, bending, accel, threads, iters;
    int threads_local, threads_global; /* what the automatic choice settled on */
    double analyse_s;   /* pattern, ordering, symbolic analysis (everything before factorize) */
    double factorize_s; /* numeric factorization */
    double pattern_s, ordering_s, symbolic_s, plan_s; /* analyse_s's parts (the rest: set-up) */
    double scratch_s; /* of analyse_s: the iteration's scratch, allocated and first touched */
    double init_again_s; /* analyse + factorize of an identical sheet built afterwards in the same
                            process: what a re-analysis costs once the process's memory, threads
                            and libraries are warm (the live loop's case) */
    double ms_per_iter, local_ms, global_ms, accel_ms;
    double energy[BENCH_MARKS];   /* NAN when the run was shorter */
    double edge_err[BENCH_MARKS]; /* largest |l/L - 1| at the same marks */
    double max_rel_edge_err;      /* at the end of the run */
    double final_energy;
    double nnz_factor;
    double factor_mb;     /* bytes one triangular solve reads */
    double bandwidth_gbs; /* measured read bandwidth with the same threads */
    double bound_ms;      /* 2 factor reads / bandwidth: the floor of one iteration */
    double peak_rss_mb;
    int accel_rejected;
    int parallel_tasks;
    double parallel_share;
    int regularised;
    pd_stop stop;
    char ordering[16], backend[24], precision[8];
} bench_result;

/* Run one case in this process (peak memory is the process's). */
int bench_run(const bench_case *c, bench_result *r, kiri_error *err);

/* The CSV columns (the first 17 are the interface of issue 4). */
int bench_csv_header(char *buf, size_t size);
int bench_csv_row(const bench_result *r, char *buf, size_t size);

/* Read bandwidth in GB/s with the given threads (0: all), over a buffer of
 * mb megabytes. */
double bench_bandwidth_gbs(int threads, int mb);
double bench_peak_rss_mb(void);

/* Speed versus accuracy: a converged reference, then each preset plain and
 * accelerated from the same start. */
typedef struct bench_acc_row {
    pd_preset preset;
    int accel;
    double seconds;   /* solve wall time (iterations only; the factor is shared) */
    int iterations;
    double energy;
    double gap;       /* (energy - reference) / reference */
    pd_stop stop;
} bench_acc_row;

#define BENCH_ACC_ROWS 6
int bench_accuracy(int N, int bending, int threads, double ref_seconds, bench_acc_row rows[BENCH_ACC_ROWS],
                   double *e_ref, int *ref_iters, kiri_error *err);

/* Energy against wall time for plain and accelerated iteration (double
 * precision): energies[k] at budgets[k] seconds (the last iterate within). */
int bench_budgets(int N, int bending, int threads, const double *budgets, int nb, double *plain,
                  double *accel, kiri_error *err);

#endif
