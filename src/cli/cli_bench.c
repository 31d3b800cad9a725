/* cli_bench.c - `kiri bench`: run one case of the solver benchmark and print
 * its figures (optionally as CSV), or the speed-versus-accuracy table. */
#include "bench/bench.h"
#include "cli/cli.h"
#include "pipeline/pipeline.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static void bench_usage(FILE *f)
{
    fprintf(f,
            "usage: kiri bench --n N [--bending] [--accel on|off] [--threads T] [--iters K] [--csv FILE]\n"
            "                  [--ordering auto|amd|metis|nesdis|geometric] [--backend kiri|cholmod-super|cholmod-simplicial]\n"
            "                  [--precision auto|double|float] [--no-header]\n"
            "       kiri bench --n N [--bending] --accuracy [--seconds S] [--threads T]\n"
            "       kiri bench --n N [--bending] --budgets S1,S2,... [--threads T]\n"
            "       kiri bench --live SCENE.yaml [--runs K] [--threads T]\n\n"
            "Runs issue 4's comparison sheet: N x N points, edge strain on every edge, row j = N-1\n"
            "fixed, corner (N-1, 0) pulled by (0.3N, -0.1N, 0.2N); --bending adds bending on every\n"
            "interior edge. Prints counts, analyse/factorize times, ms per iteration (local, global),\n"
            "energies after 1/10/100/1000 iterations, factor size, the bandwidth bound and peak memory.\n"
            "--accuracy prints energy gap to a converged reference against time for the draft, normal\n"
            "and exact presets, plain and accelerated; --budgets the energies reached within each\n"
            "wall-clock budget, plain and accelerated.\n"
            "--live times a weight change of a scene's first handle set (else its first set) and\n"
            "the warm re-solve after it (pipe_set_weight, pipe_solve), K times (default 20)\n"
            "alternating between twice the weight and the weight, after one untimed change;\n"
            "prints key: value lines: medians, the stages the changes ran, and the solve split\n"
            "into the solver's own parts (bench/live.sh).\n");
}

static int parse_int(const char *s, int lo, int hi, int *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || *end || end == s || v < lo || v > hi)
        return -1;
    *out = (int)v;
    return 0;
}

static const char *preset_name(pd_preset p)
{
    return p == PD_PRESET_DRAFT ? "draft" : p == PD_PRESET_NORMAL ? "normal" : "exact";
}

static int run_accuracy(int N, int bending, int threads, double seconds)
{
    bench_acc_row rows[BENCH_ACC_ROWS];
    double ref;
    int ref_iters;
    kiri_error err = {0};
    if (bench_accuracy(N, bending, threads, seconds, rows, &ref, &ref_iters, &err)) {
        cli_print_error(&err);
        return CLI_BAD_INPUT;
    }
    printf("speed vs accuracy: N=%d %s, reference energy %.12g (accelerated, %d iterations)\n", N,
           bending ? "edges + bending" : "edges", ref, ref_iters);
    printf("| preset | accel | iterations | time (s) | energy | gap to reference | stop |\n");
    printf("|---|---|---|---|---|---|---|\n");
    for (int k = 0; k < BENCH_ACC_ROWS; k++)
        printf("| %s | %s | %d | %.3f | %.10g | %.2e | %s |\n", preset_name(rows[k].preset),
               rows[k].accel ? "on" : "off", rows[k].iterations, rows[k].seconds, rows[k].energy,
               rows[k].gap, pd_stop_name(rows[k].stop));
    return CLI_OK;
}

/* --budgets S1,S2,...: at most 32 positive numbers, comma-separated. */
static int run_budgets(int N, int bending, int threads, const char *list)
{
    double b[32];
    int nb = 0;
    const char *p = list;
    while (*p && nb < 32) {
        char *end;
        double v = strtod(p, &end);
        if (end == p || !(v > 0)) {
            fprintf(stderr, "kiri: bad budget list '%s'\n", list);
            return CLI_USAGE;
        }
        b[nb++] = v;
        p = *end == ',' ? end + 1 : end;
        if (*end && *end != ',') {
            fprintf(stderr, "kiri: bad budget list '%s'\n", list);
            return CLI_USAGE;
        }
    }
    double plain[32], accel[32];
    kiri_error err = {0};
    if (bench_budgets(N, bending, threads, b, nb, plain, accel, &err)) {
        cli_print_error(&err);
        return CLI_BAD_INPUT;
    }
    printf("energy within a wall-clock budget: N=%d %s\n", N, bending ? "edges + bending" : "edges");
    printf("| budget (s) | plain | accelerated | accelerated lower |\n|---|---|---|---|\n");
    for (int k = 0; k < nb; k++)
    {
        char pa[32], ac[32];
        snprintf(pa, sizeof pa, isnan(plain[k]) ? "-" : "%.10g", plain[k]);
        snprintf(ac, sizeof ac, isnan(accel[k]) ? "-" : "%.10g", accel[k]);
        printf("| %g | %s | %s | %s |\n", b[k], pa, ac,
               isnan(plain[k]) || isnan(accel[k]) ? "-" : accel[k] < plain[k] ? "yes" : "no");
    }
    return CLI_OK;
}

/* ---- --live: the live changes of a scene, timed in one process --------- */

static double live_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return 1e3 * (double)ts.tv_sec + 1e-6 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The median of v[0..n-1] (sorts v). */
static double median(double *v, int n)
{
    if (n <= 0)
        return NAN;
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* One timed change: its wall milliseconds, the stages it ran and theirs. */
struct live_run {
    double ms; /* the whole change */
    unsigned stages;
    double stage_ms[PIPE_NSTAGES];
    int iterations;
    double local_ms, global_ms, accel_ms; /* the solver's report */
};

/* Print "PREFIX_ms_median" and friends over runs[0..n-1]. */
static void live_print(const char *prefix, struct live_run *r, int n, double *tmp)
{
    unsigned all = 0, every = ~0u;
    long its = 0;
    for (int k = 0; k < n; k++)
        all |= r[k].stages, every &= r[k].stages, its += r[k].iterations;
    for (int k = 0; k < n; k++)
        tmp[k] = r[k].ms;
    double lo = tmp[0], hi = tmp[0];
    for (int k = 1; k < n; k++)
        lo = fmin(lo, tmp[k]), hi = fmax(hi, tmp[k]);
    printf("%s_runs: %d\n", prefix, n);
    printf("%s_ms_median: %.3f\n", prefix, median(tmp, n));
    printf("%s_ms_min: %.3f\n%s_ms_max: %.3f\n", prefix, lo, prefix, hi);
    char buf[256];
    pipe_stages_text(all, buf, sizeof buf);
    printf("%s_stages: %s\n", prefix, buf);
    pipe_stages_text(all & ~every, buf, sizeof buf);
    printf("%s_stages_sometimes: %s\n", prefix, buf);
    printf("%s_iterations_mean: %.2f\n", prefix, (double)its / n);
    printf("%s_stage_ms_median:", prefix);
    for (int s = 0; s < PIPE_NSTAGES; s++) {
        if (!(all >> s & 1))
            continue;
        for (int k = 0; k < n; k++)
            tmp[k] = r[k].stage_ms[s];
        printf(" %s=%.3f", pipe_stage_name((pipe_stage)s), median(tmp, n));
    }
    printf("\n");
    /* the solve stage holds analyse and factorize (pd_solve runs them);
     * other: what is left (the end-of-solve measures, scratch) */
    printf("%s_solve_ms_median:", prefix);
    const char *part[] = {"local", "global", "accel", "other"};
    for (int j = 0; j < 4; j++) {
        for (int k = 0; k < n; k++) {
            const struct live_run *q = &r[k];
            tmp[k] = j == 0   ? q->local_ms
                     : j == 1 ? q->global_ms
                     : j == 2 ? q->accel_ms
                              : q->stage_ms[PIPE_SOLVE] - q->stage_ms[PIPE_ANALYSE] -
                                    q->stage_ms[PIPE_FACTORIZE] - q->local_ms - q->global_ms -
                                    q->accel_ms;
        }
        printf(" %s=%.3f", part[j], median(tmp, n));
    }
    printf("\n");
}

static void live_record(const pipeline *p, struct live_run *r, double ms)
{
    const pipe_stats *st = pipe_get_stats(p);
    r->ms = ms;
    r->stages = st->last;
    memcpy(r->stage_ms, st->last_ms, sizeof r->stage_ms);
    const pd_report *rep = pipe_report(p);
    r->iterations = rep->iterations;
    r->local_ms = 1e3 * rep->t_local;
    r->global_ms = 1e3 * rep->t_global;
    r->accel_ms = 1e3 * rep->t_accel;
}

static int live_fail(pipeline **p, const kiri_error *err)
{
    cli_print_error(err);
    pipe_free(p);
    return CLI_BAD_INPUT;
}

/* The live figures: the first run, then weight changes. */
static int run_live(const char *scene, int runs, int threads)
{
    kiri_error err = {0};
    scene_desc *d = NULL;
    pipeline *p = NULL;
    pipe_options o;
    pipe_options_default(&o);
    o.threads = threads;
    double t0 = live_now_ms();
    if (scene_load(scene, &d, &err) || !(p = pipe_new(&err))) {
        scene_free(&d);
        return live_fail(&p, &err);
    }
    if (pipe_run_scene(p, d, &o, &err))
        return live_fail(&p, &err);
    double t1 = live_now_ms();
    if (pipe_export(p, NULL, &err))
        return live_fail(&p, &err);
    double t2 = live_now_ms();
    printf("live_scene: %s\n", scene);
    printf("vertices: %zu\n", mesh_n_vertices(pipe_sheet(p)));
    printf("faces: %zu\n", mesh_n_faces(pipe_sheet(p)));
    printf("first_run_ms: %.3f\n", t1 - t0);
    printf("first_export_ms: %.3f\n", t2 - t1);

    struct live_run *r = calloc((size_t)runs, sizeof *r);
    double *tmp = calloc((size_t)runs, sizeof *tmp);
    if (!r || !tmp) {
        free(r), free(tmp);
        kiri_fail(&err, KIRI_ERR_NOMEM, "out of memory");
        return live_fail(&p, &err);
    }
    /* The weight: the first handle set's, else the first set's, and twice it. */
    size_t set = 0;
    for (size_t i = pipe_nsets(p); i-- > 0;)
        if (pipe_set_at(p, i)->type == PHYSICS_SET_HANDLE)
            set = i;
    int rc = CLI_OK;
    if (pipe_nsets(p)) {
        double w0 = pipe_set_at(p, set)->weight, w[2] = {w0 > 0 ? 2 * w0 : 1, w0};
        printf("weight_set: %s\n", pipe_set_at(p, set)->name);
        printf("weight_values: %.9g %.9g\n", w0, w[0]);
        /* warm: one change untimed, then the timed ones; each a change */
        for (int k = -1; k < runs && !rc; k++) {
            double a = live_now_ms();
            rc = pipe_set_weight(p, set, w[(k + 1) % 2], &err) || pipe_solve(p, &o, &err);
            if (!rc && k >= 0)
                live_record(p, &r[k], live_now_ms() - a);
        }
        if (rc)
            goto out;
        live_print("weight", r, runs, tmp);
        long an = 0;
        for (int k = 0; k < runs; k++)
            an += r[k].stages >> PIPE_ANALYSE & 1;
        printf("weight_analyse_in_runs: %ld\n", an);
    }
out:
    free(r), free(tmp);
    if (rc)
        return live_fail(&p, &err);
    pipe_free(&p);
    return CLI_OK;
}

/* The case's figures, for people (the CSV row is for scripts). */
static void print_case(const bench_result *r)
{
    printf("case N=%d %s, accel %s: %d vertices, %d constraints, %d threads (local step %d, global %d)\n",
           r->n, r->bending ? "edges + bending" : "edges", r->accel ? "on" : "off", r->vertices, r->constraints,
           r->threads, r->threads_local, r->threads_global);
    printf("  init: analyse %.3f s + factorize %.3f s  (ordering %s, backend %s, %s factor)\n", r->analyse_s,
           r->factorize_s, r->ordering, r->backend, r->precision);
    printf("  analyse: pattern %.4f s, ordering %.4f s, symbolic %.4f s, plan %.4f s, scratch %.4f s\n",
           r->pattern_s, r->ordering_s, r->symbolic_s, r->plan_s, r->scratch_s);
    if (!isnan(r->init_again_s))
        printf("  init again, same process: %.3f s  (an identical sheet analysed and factorized afterwards)\n",
               r->init_again_s);
    printf("  factor: %.0f entries, %.1f MB per solve pass; %d parallel subtrees (%.0f%% of the factor)\n",
           r->nnz_factor, r->factor_mb, r->parallel_tasks, 100 * r->parallel_share);
    printf("  per iteration: %.2f ms (local %.2f, global %.2f, accel %.2f); bound %.2f ms "
           "(2 x factor / %.1f GB/s)\n",
           r->ms_per_iter, r->local_ms, r->global_ms, r->accel_ms, r->bound_ms, r->bandwidth_gbs);
    printf("  iterations:");
    for (int k = 0; k < BENCH_MARKS; k++)
        printf(" %8d", bench_marks[k]);
    printf("\n  energy:    ");
    for (int k = 0; k < BENCH_MARKS; k++)
        isnan(r->energy[k]) ? printf(" %8s", "-") : printf(" %8.5g", r->energy[k]);
    printf("\n  edge error:");
    for (int k = 0; k < BENCH_MARKS; k++)
        isnan(r->edge_err[k]) ? printf(" %8s", "-") : printf(" %8.3g", r->edge_err[k]);
    printf("\n  after %d iterations: energy %.10g, max relative edge error %.4g%s\n", r->iters, r->final_energy,
           r->max_rel_edge_err, r->accel_rejected ? "" : "");
    if (r->accel)
        printf("  accelerated steps refused by the energy safeguard: %d\n", r->accel_rejected);
    printf("  peak memory: %.1f MB\n", r->peak_rss_mb);
}

enum {
    OPT_N = 256,
    OPT_BENDING,
    OPT_ACCEL,
    OPT_THREADS,
    OPT_ITERS,
    OPT_CSV,
    OPT_NO_HEADER,
    OPT_ORDERING,
    OPT_BACKEND,
    OPT_PRECISION,
    OPT_ACCURACY,
    OPT_SECONDS,
    OPT_BUDGETS,
    OPT_LIVE,
    OPT_RUNS
};

static const struct option bench_options[] = {
    {"help", no_argument, NULL, 'h'},
    {"n", required_argument, NULL, OPT_N},
    {"bending", no_argument, NULL, OPT_BENDING},
    {"accel", required_argument, NULL, OPT_ACCEL},
    {"threads", required_argument, NULL, OPT_THREADS},
    {"iters", required_argument, NULL, OPT_ITERS},
    {"csv", required_argument, NULL, OPT_CSV},
    {"no-header", no_argument, NULL, OPT_NO_HEADER},
    {"ordering", required_argument, NULL, OPT_ORDERING},
    {"backend", required_argument, NULL, OPT_BACKEND},
    {"precision", required_argument, NULL, OPT_PRECISION},
    {"accuracy", no_argument, NULL, OPT_ACCURACY},
    {"seconds", required_argument, NULL, OPT_SECONDS},
    {"budgets", required_argument, NULL, OPT_BUDGETS},
    {"live", required_argument, NULL, OPT_LIVE},
    {"runs", required_argument, NULL, OPT_RUNS},
    {NULL, 0, NULL, 0},
};

/* What a kiri bench command line asks for. */
struct bench_args {
    bench_case c;
    const char *csv, *budgets;
    const char *live;       /* --live SCENE */
    int runs;               /* --runs K (--live) */
    int have_n, accuracy, header;
    double seconds;
};

/* "kiri: MSG 'v'"-style refusal of an option's value: CLI_USAGE. */
static int bench_bad(const char *fmt, const char *v)
{
    fprintf(stderr, fmt, v);
    return CLI_USAGE;
}

/* The options that choose how the factorization runs. */
static int bench_solver_option(int opt, const char *v, bench_case *c)
{
    switch (opt) {
    case OPT_ORDERING:
        if (!strcmp(v, "auto"))
            c->ordering = PD_ORDER_AUTO;
        else if (!strcmp(v, "amd"))
            c->ordering = PD_ORDER_AMD;
        else if (!strcmp(v, "metis"))
            c->ordering = PD_ORDER_METIS;
        else if (!strcmp(v, "nesdis"))
            c->ordering = PD_ORDER_NESDIS;
        else if (!strcmp(v, "geometric"))
            c->ordering = PD_ORDER_GEOMETRIC;
        else
            return bench_bad("kiri: unknown ordering '%s' (auto, amd, metis, nesdis, geometric)\n", v);
        return CLI_OK;
    case OPT_BACKEND:
        if (!strcmp(v, "kiri") || !strcmp(v, "auto"))
            c->backend = PD_SOLVE_KIRI;
        else if (!strcmp(v, "cholmod-super"))
            c->backend = PD_SOLVE_CHOLMOD_SUPER;
        else if (!strcmp(v, "cholmod-simplicial"))
            c->backend = PD_SOLVE_CHOLMOD_SIMPLICIAL;
        else
            return bench_bad("kiri: unknown backend '%s' (kiri, cholmod-super, cholmod-simplicial)\n", v);
        return CLI_OK;
    default: /* OPT_PRECISION */
        if (!strcmp(v, "auto"))
            c->precision = PD_PREC_AUTO;
        else if (!strcmp(v, "double"))
            c->precision = PD_PREC_DOUBLE;
        else if (!strcmp(v, "float"))
            c->precision = PD_PREC_FLOAT;
        else
            return bench_bad("kiri: --precision takes auto, double or float, got '%s'\n", v);
        return CLI_OK;
    }
}

/* One option with its value v (never NULL here). */
static int bench_option(int opt, const char *v, struct bench_args *b)
{
    char *end;
    switch (opt) {
    case OPT_N:
        if (parse_int(v, 2, 20000, &b->c.n))
            return bench_bad("kiri: --n must be an integer in 2..20000, got '%s'\n", v);
        b->have_n = 1;
        return CLI_OK;
    case OPT_ACCEL:
        if (strcmp(v, "on") && strcmp(v, "off"))
            return bench_bad("kiri: --accel takes on or off, got '%s'\n", v);
        b->c.accel = !strcmp(v, "on");
        return CLI_OK;
    case OPT_THREADS:
        if (parse_int(v, 0, 64, &b->c.threads))
            return bench_bad("kiri: --threads must be in 0..64, got '%s'\n", v);
        return CLI_OK;
    case OPT_ITERS:
        if (parse_int(v, 1, 100000000, &b->c.iters))
            return bench_bad("kiri: --iters must be a positive integer, got '%s'\n", v);
        return CLI_OK;
    case OPT_CSV:
        b->csv = v;
        return CLI_OK;
    case OPT_SECONDS:
        b->seconds = strtod(v, &end);
        if (*end || !(b->seconds > 0))
            return bench_bad("kiri: --seconds must be > 0, got '%s'\n", v);
        return CLI_OK;
    case OPT_BUDGETS:
        b->budgets = v;
        return CLI_OK;
    case OPT_LIVE:
        b->live = v;
        return CLI_OK;
    case OPT_RUNS:
        if (parse_int(v, 1, 100000, &b->runs))
            return bench_bad("kiri: --runs must be in 1..100000, got '%s'\n", v);
        return CLI_OK;
    default:
        return bench_solver_option(opt, v, &b->c);
    }
}

/* Read the command line into b. Returns -1 to go on, or the exit code (0
 * after --help, CLI_USAGE after a usage error, already printed). */
static int bench_parse(int argc, char **argv, struct bench_args *b)
{
    cli_args a;
    int opt, rc = CLI_OK;
    bench_case_default(&b->c);
    b->csv = b->budgets = b->live = NULL;
    b->runs = 20;
    b->have_n = b->accuracy = 0;
    b->header = 1;
    b->seconds = 60;
    cli_args_begin(&a, argc, argv, "h", bench_options, 0);
    while (rc == CLI_OK && (opt = cli_args_next(&a)) != CLI_ARG_END) {
        if (opt == 'h') {
            bench_usage(stdout);
            return CLI_OK;
        } else if (opt == OPT_BENDING) {
            b->c.bending = 1;
        } else if (opt == OPT_NO_HEADER) {
            b->header = 0;
        } else if (opt == OPT_ACCURACY) {
            b->accuracy = 1;
        } else if (opt == CLI_ARG_UNKNOWN || opt == CLI_ARG_OPERAND) {
            fprintf(stderr, "kiri: unknown bench option '%s'\n", a.typed);
            bench_usage(stderr);
            return CLI_USAGE;
        } else if (!a.value) {
            fprintf(stderr, "kiri: %s needs a value\n", a.typed);
            return CLI_USAGE;
        } else {
            rc = bench_option(opt, a.value, b);
        }
    }
    if (rc != CLI_OK)
        return rc;
    if (!b->have_n && !b->live) {
        fprintf(stderr, "kiri: bench needs --n N\n");
        bench_usage(stderr);
        return CLI_USAGE;
    }
    return -1;
}

/* The case's one CSV row, after the column names unless header is 0. */
static int bench_write_csv(const char *csv, const bench_result *r, int header)
{
    char line[2048];
    FILE *f = fopen(csv, "w");
    if (!f) {
        fprintf(stderr, "kiri: cannot write %s: %s\n", csv, strerror(errno));
        return CLI_BAD_INPUT;
    }
    if (header) {
        bench_csv_header(line, sizeof line);
        fputs(line, f);
    }
    bench_csv_row(r, line, sizeof line);
    fputs(line, f);
    if (fclose(f)) {
        fprintf(stderr, "kiri: cannot write %s: %s\n", csv, strerror(errno));
        return CLI_BAD_INPUT;
    }
    return CLI_OK;
}

/* kiri bench: parse; then one of three runs (--accuracy, --budgets, or the
 * case itself), each printing its own table; the case's CSV row is written
 * after its figures are printed. */
int cli_bench(int argc, char **argv)
{
    struct bench_args b;
    int prc = bench_parse(argc, argv, &b);
    if (prc >= 0)
        return prc;
    if (b.live)
        return run_live(b.live, b.runs, b.c.threads);
    if (b.accuracy)
        return run_accuracy(b.c.n, b.c.bending, b.c.threads, b.seconds);
    if (b.budgets)
        return run_budgets(b.c.n, b.c.bending, b.c.threads, b.budgets);
    bench_result r;
    kiri_error err = {0};
    if (bench_run(&b.c, &r, &err)) {
        cli_print_error(&err);
        return CLI_BAD_INPUT;
    }
    print_case(&r);
    return b.csv ? bench_write_csv(b.csv, &r, b.header) : CLI_OK;
}
