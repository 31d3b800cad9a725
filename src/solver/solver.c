/* solver.c - the solver's life and its iteration: settings and presets, the
 * points, the local-global loop with Anderson acceleration, the stopping
 * rules, automatic threads and the solve report. */
#include "solver/solver_internal.h"

#include "base/alloc.h"
#include "base/vec3.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void pd_settings_default(pd_settings *s)
{
    memset(s, 0, sizeof *s);
    s->max_iters = 1000;
    s->tol_x = 1e-6;
    s->tol_e = 1e-9;
    s->accel = -1;
    s->accel_window = 5;
    s->threads = 0;
    s->ordering = PD_ORDER_AUTO;
    s->backend = PD_SOLVE_AUTO;
    s->precision = PD_PREC_AUTO;
}

void pd_settings_preset(pd_settings *s, pd_preset preset)
{
    switch (preset) {
    case PD_PRESET_DRAFT:
        s->max_iters = 100;
        s->tol_x = 1e-3;
        s->tol_e = 1e-4;
        s->precision = PD_PREC_AUTO;
        break;
    case PD_PRESET_NORMAL:
        s->max_iters = 1000;
        s->tol_x = 1e-5;
        s->tol_e = 1e-7;
        s->precision = PD_PREC_AUTO;
        break;
    case PD_PRESET_EXACT:
    default:
        s->max_iters = 100000;
        s->tol_x = 1e-10;
        s->tol_e = 1e-13;
        s->precision = PD_PREC_DOUBLE;
        break;
    }
}

const char *pd_stop_name(pd_stop stop)
{
    switch (stop) {
    case PD_STOP_NONE: return "none";
    case PD_STOP_CONVERGED: return "converged";
    case PD_STOP_MAX_ITERS: return "max_iters";
    case PD_STOP_TIME: return "max_seconds";
    case PD_STOP_CANCELLED: return "cancelled";
    case PD_STOP_ERROR: return "error";
    }
    return "?";
}

const char *pd_ordering_name(pd_ordering o)
{
    switch (o) {
    case PD_ORDER_AUTO: return "auto";
    case PD_ORDER_AMD: return "amd";
    case PD_ORDER_METIS: return "metis";
    case PD_ORDER_NESDIS: return "nesdis";
    case PD_ORDER_GEOMETRIC: return "geometric";
    }
    return "?";
}

const char *pd_backend_name(pd_backend b)
{
    switch (b) {
    case PD_SOLVE_AUTO: return "auto";
    case PD_SOLVE_KIRI: return "kiri";
    case PD_SOLVE_CHOLMOD_SUPER: return "cholmod-supernodal";
    case PD_SOLVE_CHOLMOD_SIMPLICIAL: return "cholmod-simplicial";
    }
    return "?";
}


/* ------------------------------------------------------------------------ */

pd_solver *pd_new(int n, const double *rest, kiri_error *err)
{
    kiri_error_clear(err);
    if (n < 1 || n > PD_ID_MASK || !rest) {
        kiri_fail(err, KIRI_ERR_INVALID, "solver needs 1 to %d points, got %d", PD_ID_MASK, n);
        return NULL;
    }
    for (int i = 0; i < n; i++)
        if (!finite3(rest + 3 * (size_t)i)) {
            kiri_fail(err, KIRI_ERR_NUMERIC, "point %d has a non-finite coordinate", i);
            return NULL;
        }
    pd_solver *pd = kiri_calloc(1, sizeof *pd);
    if (!pd)
        goto nomem;
    pd->n = n;
    pd->kmax = 4;
    size_t n3 = 3 * (size_t)n;
    pd->x = kiri_malloc(n3 * sizeof(double));
    pd->rest = kiri_malloc(n3 * sizeof(double));
    if (!pd->x || !pd->rest)
        goto nomem;
    memcpy(pd->x, rest, n3 * sizeof(double));
    memcpy(pd->rest, rest, n3 * sizeof(double));
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) {
            double v = rest[3 * (size_t)i + c];
            if (v < lo[c])
                lo[c] = v;
            if (v > hi[c])
                hi[c] = v;
        }
    double d2 = 0, big = 0;
    for (int c = 0; c < 3; c++) {
        d2 += (hi[c] - lo[c]) * (hi[c] - lo[c]);
        if (fabs(hi[c]) > big)
            big = fabs(hi[c]);
        if (fabs(lo[c]) > big)
            big = fabs(lo[c]);
    }
    pd->scale = sqrt(d2);
    pd->xmag = big;
    if (!(pd->scale > 0))
        pd->scale = big > 0 ? big : 1;
    pd->mode = PD_STATIC;
    pd->h = 1.0 / 60;
    pd->structure_dirty = 1;
    return pd;
nomem:
    pd_free(&pd);
    kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (solver with %d points)", n);
    return NULL;
}

void pd_free(pd_solver **pdp)
{
    if (!pdp || !*pdp)
        return;
    pd_solver *pd = *pdp;
    pd_global_free(pd);
    kiri_free(pd->x);
    kiri_free(pd->rest);
    kiri_free(pd->v);
    kiri_free(pd->close);
    kiri_free(pd->edge.v); /* (the block of every edge field) */
    kiri_free(pd->tri);
    kiri_free(pd->area);
    kiri_free(pd->bend);
    kiri_free(pd->rect);
    kiri_free(pd->para);
    kiri_free(pd->plane);
    kiri_free(pd->plane_v);
    kiri_free(pd->mass);
    kiri_free(pd->force);
    kiri_free(pd->r);
    kiri_free(pd->s);
    kiri_free(pd->xprev);
    kiri_free(pd->xs);
    kiri_free(pd->sperm);
    kiri_free(pd->hidx);
    pd_local_split_free(pd);
    for (int t = 0; t < PD_T_COUNT; t++)
        kiri_free(pd->cpos[t]), kiri_free(pd->cid[t]);
    kiri_free(pd->tbuf);
    kiri_free(pd->lscratch);
    kiri_free(pd->aa_df);
    kiri_free(pd->aa_dg);
    for (int k = 0; k < 2; k++) {
        kiri_free(pd->aa_f[k]);
        kiri_free(pd->aa_g[k]);
    }
    kiri_free(pd);
    *pdp = NULL;
}

int pd_count(const pd_solver *pd) { return pd->n; }

int pd_constraint_count(const pd_solver *pd)
{
    size_t t = 0;
    for (int k = 0; k < PD_T_COUNT; k++)
        t += pd->cnt[k];
    return (int)t;
}

/* During a solve (a progress callback) x lags the iterate, which is kept in
 * the iteration's order: asking for it brings it up to date. The solver is
 * not const then, only the caller's view of it. */
const double *pd_positions(const pd_solver *pd)
{
    if (pd->x_stale) {
        pd_solver *m = (pd_solver *)pd;
        pd_from_order(m, m->xs, m->x);
        m->x_stale = 0;
    }
    return pd->x;
}
const double *pd_velocities(const pd_solver *pd) { return pd->v; }

int pd_set_positions(pd_solver *pd, const double *x, kiri_error *err)
{
    kiri_error_clear(err);
    for (int i = 0; i < pd->n; i++)
        if (!finite3(x + 3 * (size_t)i))
            return kiri_fail(err, KIRI_ERR_NUMERIC, "point %d has a non-finite coordinate", i);
    memcpy(pd->x, x, 3 * (size_t)pd->n * sizeof(double));
    return KIRI_OK;
}

/* ------------------------------------------------------------------------ */
/* The iteration. */

/* A block of scratch, written once through: a page's first touch is
 * costly, and pd_prepare allocates the iteration's scratch so that
 * pd_solve's clock (and a wall-clock budget) starts with none of that left. */
static void *scratch_block(size_t bytes)
{
    void *p = kiri_malloc(bytes);
    if (p)
        memset(p, 0, bytes);
    return p;
}

static int ensure_scratch(pd_solver *pd, int threads, int accel, int m, kiri_error *err)
{
    size_t n3 = 3 * (size_t)pd->n;
    if (!pd->r)
        pd->r = scratch_block(n3 * sizeof(double));
    if (!pd->xprev)
        pd->xprev = scratch_block(n3 * sizeof(double));
    if (!pd->xs)
        pd->xs = scratch_block(n3 * sizeof(double));
    if (!pd->r || !pd->xprev || !pd->xs)
        goto nomem;
    /* the prediction and the velocities only exist in dynamic mode */
    if (pd->mode == PD_DYNAMIC && !pd->s)
        pd->s = scratch_block(n3 * sizeof(double));
    if (pd->mode == PD_DYNAMIC && !pd->v)
        pd->v = scratch_block(n3 * sizeof(double)); /* zeros: at rest */
    if (pd->mode == PD_DYNAMIC && (!pd->s || !pd->v))
        goto nomem;
    if (pd->tbuf_threads < threads - 1) {
        kiri_free(pd->tbuf);
        pd->tbuf_threads = 0;
        pd->tbuf = scratch_block((size_t)(threads - 1) * n3 * sizeof(double)); /* zeros: read as such */
        if (!pd->tbuf)
            goto nomem;
        pd->tbuf_threads = threads - 1;
    }
    size_t ls = (size_t)threads * 6 * (size_t)pd->kmax; /* kmax: the constraints' largest */
    if (pd->lscratch_n < ls || !pd->lscratch) {
        kiri_free(pd->lscratch);
        pd->lscratch_n = 0;
        pd->lscratch = kiri_malloc((ls ? ls : 1) * sizeof(double));
        if (!pd->lscratch)
            goto nomem;
        pd->lscratch_n = ls;
    }
    if (accel && pd->aa_m < m) {
        kiri_free(pd->aa_df), kiri_free(pd->aa_dg);
        pd->aa_df = scratch_block((size_t)m * n3 * sizeof(float));
        pd->aa_dg = scratch_block((size_t)m * n3 * sizeof(float));
        pd->aa_m = 0;
        if (!pd->aa_df || !pd->aa_dg)
            goto nomem;
        pd->aa_m = m;
    }
    for (int k = 0; accel && k < 2; k++) {
        if (!pd->aa_f[k])
            pd->aa_f[k] = scratch_block(n3 * sizeof(double));
        if (!pd->aa_g[k])
            pd->aa_g[k] = scratch_block(n3 * sizeof(double));
        if (!pd->aa_f[k] || !pd->aa_g[k])
            goto nomem;
    }
    return KIRI_OK;
nomem:
    return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (solver workspace)");
}

/* What an iteration under s needs: threads, acceleration and its window. */
static void iter_shape(const pd_solver *pd, const pd_settings *s, int *T, int *accel, int *m)
{
    *T = kiri_threads(s->threads);
    /* (on by default in static mode: it measures faster to the same answer, docs/performance.md) */
    *accel = s->accel < 0 ? pd->mode == PD_STATIC : s->accel != 0;
    *m = s->accel_window < 1 ? 1 : s->accel_window > PD_ACCEL_MAX ? PD_ACCEL_MAX : s->accel_window;
}

/* Everything an iteration under (T, accel, m) reads besides the factor:
 * its scratch, the constraints in the factor's order, the threads' split. */
static int iteration_ready(pd_solver *pd, int T, int accel, int m, kiri_error *err)
{
    int rc = ensure_scratch(pd, T, accel, m, err);
    if (!rc)
        rc = pd_hot_order(pd, pd_global_perm(pd), err);
    if (rc || pd_local_split_current(pd, T))
        return rc;
    if (T < 2)
        return pd_local_split(pd, T, NULL, err);
    /* the local step's split follows the solve's: the owner of each row */
    unsigned char *own = kiri_malloc((size_t)pd->n);
    if (!own)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (local step split)");
    rc = pd_local_split(pd, T, T > 1 && pd_global_owner(pd, T, own) ? own : NULL, err);
    kiri_free(own);
    return rc;
}

/* The residual r = K (x_next - x) of one plain step, and E(x), with the
 * inertia (dynamic: towards s) or the forces (static). x, r and s are in
 * the iteration's order: position k is point sperm[k]. */
static double evaluate(pd_solver *pd, const double *x, double *r, int zeroed, int threads, pd_local_out *lo)
{
    int n = pd->n;
    const int *sp = pd->sperm;
    double extra = 0;
    if (pd->mode == PD_DYNAMIC) {
        double ih2 = 1 / (pd->h * pd->h);
        for (int k = 0; k < n; k++) {
            int i = sp ? sp[k] : k;
            double m = (pd->mass ? pd->mass[i] : 1.0) * ih2;
            for (int c = 0; c < 3; c++) {
                size_t q = 3 * (size_t)k + c;
                double d = pd->s[q] - x[q];
                r[q] = m * d;
                extra += m * d * d;
            }
        }
    } else if (pd->has_gravity || pd->force) {
        for (int k = 0; k < n; k++) {
            int i = sp ? sp[k] : k;
            double m = pd->mass ? pd->mass[i] : 1.0;
            for (int c = 0; c < 3; c++) {
                size_t q = 3 * (size_t)k + c;
                double f = m * pd->gravity[c] + (pd->force ? pd->force[3 * (size_t)i + c] : 0);
                r[q] = f;
                extra -= 2 * f * x[q];
            }
        }
    } else if (!zeroed) { /* (a plain step leaves r zero) */
        memset(r, 0, 3 * (size_t)n * sizeof(double));
    }
    pd_local_step(pd, x, r, threads, lo);
    return lo->energy + extra;
}

/* Solve the small symmetric system (G + lambda I) g = b by Cholesky. */
static int small_spd_solve(const double *G, const double *b, int m, double *gam)
{
    double a[PD_ACCEL_MAX * PD_ACCEL_MAX], y[PD_ACCEL_MAX];
    double tr = 0;
    for (int i = 0; i < m; i++)
        tr += G[i * m + i];
    if (!(tr > 0))
        return -1;
    double lam = 1e-10 * tr / m;
    for (int i = 0; i < m; i++)
        for (int j = 0; j < m; j++)
            a[i * m + j] = G[i * m + j] + (i == j ? lam : 0);
    for (int j = 0; j < m; j++) {
        double d = a[j * m + j];
        for (int k = 0; k < j; k++)
            d -= a[j * m + k] * a[j * m + k];
        if (!(d > 0))
            return -1;
        d = sqrt(d);
        a[j * m + j] = d;
        for (int i = j + 1; i < m; i++) {
            double s = a[i * m + j];
            for (int k = 0; k < j; k++)
                s -= a[i * m + k] * a[j * m + k];
            a[i * m + j] = s / d;
        }
    }
    for (int i = 0; i < m; i++) {
        double s = b[i];
        for (int k = 0; k < i; k++)
            s -= a[i * m + k] * y[k];
        y[i] = s / a[i * m + i];
    }
    for (int i = m - 1; i >= 0; i--) {
        double s = y[i];
        for (int k = i + 1; k < m; k++)
            s -= a[k * m + i] * gam[k];
        gam[i] = s / a[i * m + i];
    }
    for (int i = 0; i < m; i++)
        if (!isfinite(gam[i]))
            return -1;
    return 0;
}

typedef struct aa_state {
    int m;     /* window */
    int count; /* columns held */
    int head;  /* next slot */
    int have_prev;
    int prev;  /* which of the two f / g buffers holds the previous pair */
    double G[PD_ACCEL_MAX * PD_ACCEL_MAX]; /* dF_i . dF_j by slot */
} aa_state;

/* One Anderson step on the fixed-point map G(x) = x + f, f = the plain step
 * (in r). It keeps the differences dF, dG of the last m pairs (in float: the
 * least-squares weights need no more, and half the bytes is most of the
 * step's cost) and the previous f and g. Writes g = x + f to a buffer and
 * returns it; when it has history, overwrites x with the accelerated point
 * g - dG gamma and sets *acc. One pass builds the new differences and every
 * inner product, a second the new point. */
static double *aa_step(pd_solver *pd, aa_state *st, double *x, const double *f, int threads, int *acc)
{
    size_t n3 = 3 * (size_t)pd->n;
    int m = st->m;
    int cur = 1 - st->prev;
    double *fn = pd->aa_f[cur], *gn = pd->aa_g[cur];
    *acc = 0;
    if (!st->have_prev) {
        for (size_t i = 0; i < n3; i++) {
            fn[i] = f[i];
            gn[i] = x[i] + f[i];
        }
        st->have_prev = 1;
        st->prev = cur;
        return gn;
    }
    const double *fp = pd->aa_f[st->prev], *gp = pd->aa_g[st->prev];
    int slot = st->head;
    float *df = pd->aa_df + (size_t)slot * n3, *dg = pd->aa_dg + (size_t)slot * n3;
    int cnt = st->count < m ? st->count + 1 : m;
    /* slots in use after the push: the cnt most recent, this one first */
    int used[PD_ACCEL_MAX];
    const float *cols[PD_ACCEL_MAX];
    for (int q = 0; q < cnt; q++) {
        used[q] = ((slot - q) % m + m) % m;
        cols[q] = pd->aa_df + (size_t)used[q] * n3;
    }
    double dots[2 * PD_ACCEL_MAX] = {0}; /* new . dF_q, then dF_q . f */
    /* Each thread sums a fixed share of the rows, and the shares are added
     * in thread order: the same bits for the same thread count, run after
     * run (a reduction clause adds them in whatever order threads finish). */
    double part[KIRI_MAX_THREADS][2 * PD_ACCEL_MAX];
    int nt = n3 > 30000 && threads > 1 ? (threads < KIRI_MAX_THREADS ? threads : KIRI_MAX_THREADS) : 1;
    int team = 1;
    (void)nt; /* (without OpenMP the pragma goes, and with it nt's one use) */
#pragma omp parallel num_threads(nt) if (nt > 1)
    {
        int t, nthr;
        kiri_team(&t, &nthr);
        if (t == 0)
            team = nthr;
        double dl[2 * PD_ACCEL_MAX] = {0};
        size_t lo = n3 * (size_t)t / (size_t)nthr, hi = n3 * (size_t)(t + 1) / (size_t)nthr;
        for (size_t i = lo; i < hi; i++) {
            double fi = f[i], gi = x[i] + fi;
            float a = (float)(fi - fp[i]);
            df[i] = a;
            dg[i] = (float)(gi - gp[i]);
            fn[i] = fi;
            gn[i] = gi;
            double ad = a;
            dl[0] += ad * ad;
            dl[PD_ACCEL_MAX] += ad * fi;
            for (int q = 1; q < cnt; q++) {
                double dj = cols[q][i];
                dl[q] += ad * dj;
                dl[PD_ACCEL_MAX + q] += dj * fi;
            }
        }
        memcpy(part[t], dl, sizeof dl);
    }
    for (int t = 0; t < team; t++)
        for (int q = 0; q < 2 * PD_ACCEL_MAX; q++)
            dots[q] += part[t][q];
    st->prev = cur;
    for (int q = 0; q < cnt; q++) {
        st->G[slot * m + used[q]] = dots[q];
        st->G[used[q] * m + slot] = dots[q];
    }
    st->count = cnt;
    st->head = (slot + 1) % m;
    double Gs[PD_ACCEL_MAX * PD_ACCEL_MAX], b[PD_ACCEL_MAX], gam[PD_ACCEL_MAX];
    for (int p = 0; p < cnt; p++) {
        b[p] = dots[PD_ACCEL_MAX + p];
        for (int q = 0; q < cnt; q++)
            Gs[p * cnt + q] = st->G[used[p] * m + used[q]];
    }
    if (small_spd_solve(Gs, b, cnt, gam))
        return gn;
    const float *gcols[PD_ACCEL_MAX];
    for (int q = 0; q < cnt; q++)
        gcols[q] = pd->aa_dg + (size_t)used[q] * n3;
#pragma omp parallel for num_threads(threads) if (n3 > 30000)
    for (size_t i = 0; i < n3; i++) {
        double v = gn[i];
        for (int q = 0; q < cnt; q++)
            v -= gam[q] * gcols[q][i];
        x[i] = v;
    }
    *acc = 1;
    return gn;
}

static void fill_report_common(pd_solver *pd, pd_report *rep, const pd_local_out *lo)
{
    rep->max_violation = lo->max_violation;
    rep->max_violation_id = lo->max_violation_id;
    rep->max_edge_error = lo->max_edge_error;
    rep->max_closeness_dist = lo->max_close_dist;
    rep->constraint_energy = lo->energy;
    rep->degenerate = pd->degenerate;
    rep->n_analyse = pd->n_analyse;
    rep->n_factorize = pd->n_factorize;
    rep->n_iterations = pd->n_iterations;
    pd_global_fill_report(pd, rep);
}

int pd_prepare(pd_solver *pd, const pd_settings *s_in, pd_report *rep, kiri_error *err)
{
    kiri_error_clear(err);
    pd_settings s;
    if (s_in)
        s = *s_in;
    else
        pd_settings_default(&s);
    int rc = pd_global_prepare(pd, &s, rep, err);
    if (rc)
        return rc;
    /* and the iteration's scratch, so that pd_solve starts with nothing to
     * allocate or first touch */
    int T, accel, m;
    iter_shape(pd, &s, &T, &accel, &m);
    double t0 = kiri_now();
    rc = iteration_ready(pd, T, accel, m, err);
    if (rep)
        rep->t_scratch = kiri_now() - t0;
    return rc;
}

double pd_energy(pd_solver *pd)
{
    if (pd->x_stale || ensure_scratch(pd, 1, 0, 0, NULL) || pd_hot_order(pd, pd_global_perm(pd), NULL))
        return NAN; /* (inside a solve its scratch is the iterate) */
    pd_mode m = pd->mode;
    pd->mode = PD_STATIC; /* no inertia outside a step */
    pd_local_out lo;
    pd_to_order(pd, pd->x, pd->xs);
    double e = evaluate(pd, pd->xs, pd->r, 0, 1, &lo);
    pd->mode = m;
    return e;
}

/* Dynamic mode: the prediction s = x + h v + h^2 a (gravity and forces
 * over the masses), the iteration's start (all in its order). */
static void predict(pd_solver *pd, double *x)
{
    double h = pd->h;
    const int *sp = pd->sperm;
    for (int k = 0; k < pd->n; k++) {
        int i = sp ? sp[k] : k;
        double im = 1 / (pd->mass ? pd->mass[i] : 1.0);
        for (int c = 0; c < 3; c++) {
            size_t q = 3 * (size_t)k + c, qi = 3 * (size_t)i + c;
            double acc = pd->gravity[c] + (pd->force ? pd->force[qi] * im : 0);
            pd->s[q] = x[q] + h * pd->v[qi] + h * h * acc;
            x[q] = pd->s[q];
        }
    }
}

/* What one solve's iterations share. */
typedef struct iter_ctx {
    pd_solver *pd;
    const pd_settings *s;
    pd_report *rep;
    int T, accel;
    double *x, *r;
    double E;       /* the energy at x */
    double r0_2;    /* the squared norm of the residual at the solve's start */
    pd_local_out lo;
    aa_state st;
} iter_ctx;

/* The local step at x, timed: E(x) and r. */
static double timed_evaluate(iter_ctx *c, int zeroed, pd_local_out *lo)
{
    double t0 = kiri_now();
    double e = evaluate(c->pd, c->x, c->r, zeroed, c->T, lo);
    c->rep->t_local += kiri_now() - t0;
    return e;
}

/* The new point after the global step: the accelerated candidate if the
 * energy did not rise, else the plain step x + d (g). Its energy in *Enew,
 * its local step in lon. */
static int new_point(iter_ctx *c, const double *g, int *used_acc, double *Enew, pd_local_out *lon, kiri_error *err)
{
    pd_solver *pd = c->pd;
    pd_report *rep = c->rep;
    if (*used_acc) {
        *Enew = timed_evaluate(c, 0, lon);
        /* the safeguard (Peng et al.): keep it only if the energy did not
         * rise, else take the plain step, which never raises it, and
         * restart the history (half the refusals, no worse energies than
         * keeping it) */
        if (!(*Enew <= c->E) || !isfinite(*Enew)) {
            rep->accel_rejected++;
            *used_acc = 0;
            c->st.count = 0;
            c->st.have_prev = 0;
        }
    }
    if (*used_acc)
        return KIRI_OK;
    if (c->accel)
        memcpy(c->x, g, 3 * (size_t)pd->n * sizeof(double)); /* (plain: the solve took the step) */
    *Enew = timed_evaluate(c, !c->accel, lon);
    /* a plain step never raises the energy but by rounding; when a float
     * factor's step does, go back to double (numeric refactor). The rise is
     * measured against the energy's own size, and, for a sheet at (or near)
     * rest, whose energy is rounding noise, against the energy of moving
     * every point by 1e-10 of the sheet's size. */
    double noise = pd->kdiag_sum * (1e-10 * pd->scale) * (1e-10 * pd->scale);
    if (*Enew - c->E > 1e-9 * fmax(fabs(c->E), noise) + noise && pd_global_is_float(pd)) {
        pd_global_float_failed(pd);
        rep->precision_fallback = 1;
        pd_report rp;
        int rc = pd_global_prepare(pd, c->s, &rp, err);
        if (rc)
            return rc;
        rep->t_factorize += rp.t_factorize;
        rep->factorized = 1;
    }
    return KIRI_OK;
}

/* The largest Jacobi step of the residual r (in the iteration's order):
 * max |r_i| / D_i, D_i the point's own diagonal entry of K without the
 * regularisation (with masses / h^2 in dynamic mode), the move its own
 * stiffness asks for. A gradient test in units of length: it sees a large
 * residual even when a heavy regularisation (or any other damping of K)
 * has made the plain step short. */
static double jacobi_step(const pd_solver *pd, const double *r)
{
    const int *sp = pd->sperm;
    double ih2 = pd->mode == PD_DYNAMIC ? 1 / (pd->h * pd->h) : 0;
    double mx = 0;
    for (int k = 0; k < pd->n; k++) {
        int i = sp ? sp[k] : k;
        double d = pd->kdiag[i] + ih2 * (pd->mass ? pd->mass[i] : 1.0);
        if (!(d > 0))
            continue; /* (a point nothing acts on: its residual is its load, refused before) */
        for (int q = 0; q < 3; q++) {
            double v = fabs(r[3 * (size_t)k + q]) / d;
            mx = v > mx ? v : mx;
        }
    }
    return mx;
}

/* The squared 2-norms of the residual and of the forces from outside the
 * sheet's own constraints at x (iteration order): closeness pulls
 * w (t - x) and, in static mode, gravity and the point forces. At an
 * equilibrium the constraints' forces balance those, so the residual is a
 * small share of them; a stalled iterate (a handle far from its target and
 * nothing pulling back) shows a residual as large as the pull itself. A
 * sheet with no outside force (a free one relaxing) is measured against
 * its residual at the start instead. */
static void force_balance(const pd_solver *pd, const double *x, const double *r, double *r2, double *f2)
{
    size_t n3 = 3 * (size_t)pd->n;
    double a = 0, b = 0;
    for (size_t i = 0; i < n3; i++)
        a += r[i] * r[i];
    const int32_t *hv = pd->hidx + pd->hoff[PD_T_CLOSE];
    for (size_t c = 0; c < pd->cnt[PD_T_CLOSE]; c++) {
        const pd_close *k = &pd->close[c];
        const double *p = x + 3 * (size_t)hv[c];
        double w = k->sw * k->sw;
        for (int q = 0; q < 3; q++)
            b += w * w * (k->t[q] - p[q]) * (k->t[q] - p[q]);
    }
    if (pd->mode == PD_STATIC && (pd->has_gravity || pd->force)) {
        const int *sp = pd->sperm;
        for (int k = 0; k < pd->n; k++) {
            int i = sp ? sp[k] : k;
            double m = pd->mass ? pd->mass[i] : 1.0;
            for (int q = 0; q < 3; q++) {
                double f = m * pd->gravity[q] + (pd->force ? pd->force[3 * (size_t)i + q] : 0);
                b += f * f;
            }
        }
    }
    *r2 = a, *f2 = b;
}

/* How far the residual's Jacobi step may exceed the step tolerance at
 * convergence: D^-1 K is not the identity (a point's neighbours pull on it
 * through its off-diagonal entries, a few times its own), so a true fixed
 * point to tol_x can show a Jacobi step of several tol_x, never hundreds. */
#define PD_JACOBI_SLACK 100

/* Converged: the plain step's largest move and the energy's change below
 * tolerance, an accelerated point as close to the fixed point x_k, and the
 * residual at the new point small (its Jacobi step below PD_JACOBI_SLACK
 * tol_x of the rest size): a short step alone is not a fixed point. */
static int converged(const iter_ctx *c, int used_acc)
{
    const pd_solver *pd = c->pd;
    const pd_settings *s = c->s;
    const pd_report *rep = c->rep;
    /* The energy test is relative; at an energy that is rounding noise (a
     * sheet already at rest) its relative change is noise too, so a step
     * that moves nothing measurable (a thousandth of tol_x) passes. */
    if (!(rep->rel_dx <= s->tol_x && (rep->rel_de <= s->tol_e || rep->rel_dx <= 1e-3 * s->tol_x)))
        return 0;
    /* x_k was a fixed point to tolerance; an accelerated x_k+1 must also
     * lie that close to it (x_k = g - f of the pair just kept) */
    double away = 0;
    if (used_acc) {
        const double *gk = pd->aa_g[c->st.prev], *fk = pd->aa_f[c->st.prev];
        for (size_t i = 0; i < 3 * (size_t)pd->n; i++) {
            double d = fabs(c->x[i] - (gk[i] - fk[i]));
            away = d > away ? d : away;
        }
    }
    if (!(away <= s->tol_x * pd->scale))
        return 0;
    double jac = jacobi_step(pd, c->r);
    if (!(jac <= PD_JACOBI_SLACK * s->tol_x * pd->scale))
        return 0;
    /* A residual at rounding level (a Jacobi step of 1e-12 of the
     * coordinates' size) is a fixed point whatever else it shows; otherwise,
     * in static mode, the forces must balance: the residual at most
     * min(0.1, 1000 tol_x) of the outside forces (or of the residual the
     * solve started from, when that is larger). Stiff constraints make
     * every step and every Jacobi step short, so only this sees a sheet that
     * has stalled with a handle far from its target. */
    if (jac <= 1e-12 * (pd->scale + pd->xmag) || pd->mode != PD_STATIC)
        return 1;
    double r2, f2, tol_f = fmin(0.1, 1e3 * s->tol_x);
    force_balance(pd, c->x, c->r, &r2, &f2);
    return r2 <= tol_f * tol_f * fmax(f2, c->r0_2);
}

/* One iteration: the global step, the acceleration, the new point and its
 * energy. *stop is set when a stop criterion is met (rep->stop says which). */
static int iterate(iter_ctx *c, int it, double t_start, int *stop, kiri_error *err)
{
    pd_solver *pd = c->pd;
    const pd_settings *s = c->s;
    pd_report *rep = c->rep;
    /* global step: r becomes the plain step d = K^-1 r, g = x + d */
    double t0 = kiri_now();
    int Tg = c->T;
    double dmax = 0; /* the plain step's largest move: it measures convergence
                        (an accelerated step can be short without the iterate
                        being a fixed point) */
    /* without acceleration the solve takes the step itself: x += d, r = 0 */
    int rc = c->accel ? pd_global_solve(pd, c->r, Tg, &dmax, err) : pd_global_step(pd, c->r, c->x, Tg, &dmax, err);
    if (rc)
        return rc;
    rep->t_global += kiri_now() - t0;
    double *g = NULL;
    int used_acc = 0;
    if (c->accel) {
        t0 = kiri_now();
        /* g = x + d kept aside; x becomes the accelerated point when there is one */
        g = aa_step(pd, &c->st, c->x, c->r, c->T, &used_acc);
        rep->t_accel += kiri_now() - t0;
    }
    double Enew = 0;
    pd_local_out lon;
    if ((rc = new_point(c, g, &used_acc, &Enew, &lon, err)))
        return rc;
    if (!isfinite(Enew))
        return kiri_fail(err, KIRI_ERR_NUMERIC, "the solve diverged (non-finite energy at iteration %d)", it + 1);
    rep->iterations++;
    pd->n_iterations++;
    rep->rel_dx = dmax / pd->scale;
    double den = fabs(c->E) > 1e-300 ? fabs(c->E) : 1e-300;
    rep->rel_de = Enew == 0 && c->E == 0 ? 0 : fabs(c->E - Enew) / den;
    c->E = Enew;
    c->lo = lon;
    if (s->progress && s->progress(s->progress_data, rep->iterations, c->E, kiri_now() - t_start)) {
        rep->stop = PD_STOP_CANCELLED;
        *stop = 1;
    } else if (converged(c, used_acc)) {
        rep->stop = PD_STOP_CONVERGED;
        *stop = 1;
    }
    return KIRI_OK;
}

/* Why the loop stops before iteration it, or PD_STOP_NONE. */
static pd_stop stop_before(const pd_settings *s, int it, double t_start)
{
    if (it >= s->max_iters)
        return PD_STOP_MAX_ITERS;
    if (s->cancel && atomic_load(s->cancel))
        return PD_STOP_CANCELLED;
    if (s->max_seconds > 0 && kiri_now() - t_start >= s->max_seconds)
        return PD_STOP_TIME;
    return PD_STOP_NONE;
}

int pd_solve(pd_solver *pd, const pd_settings *s_in, pd_report *rep_out, kiri_error *err)
{
    kiri_error_clear(err);
    pd_settings s;
    if (s_in)
        s = *s_in;
    else
        pd_settings_default(&s);
    pd_report rep;
    memset(&rep, 0, sizeof rep);
    rep.max_violation_id = -1;
    double t_start = kiri_now();
    iter_ctx c = {.pd = pd, .s = &s, .rep = &rep};
    int m;
    iter_shape(pd, &s, &c.T, &c.accel, &m);
    rep.threads = c.T;
    rep.accel = c.accel;
    size_t n3 = 3 * (size_t)pd->n;
    int rc;
    if (s.max_iters < 0 || !(s.tol_x >= 0) || !(s.tol_e >= 0) || !(s.max_seconds >= 0)) {
        rc = kiri_fail(err, KIRI_ERR_RANGE, "solver settings out of range (max_iters %d, tol_x %g, tol_e %g)",
                       s.max_iters, s.tol_x, s.tol_e);
        goto fail;
    }
    /* factor first: the iteration's scratch (and Anderson's history) then
     * never coexists with the factorization's own peak (its update stacks
     * and front buffers, freed when it ends) */
    if ((rc = pd_global_prepare(pd, &s, &rep, err)) || (rc = pd_matrix_unbounded(pd, err)) ||
        (rc = iteration_ready(pd, c.T, c.accel, m, err)))
        goto fail;
    /* the iterate lives in the iteration's order (xs) until the end */
    c.x = pd->xs, c.r = pd->r;
    memcpy(pd->xprev, pd->x, n3 * sizeof(double)); /* to restore on error, and for velocities */
    pd_to_order(pd, pd->x, c.x);
    pd->x_stale = 1;
    if (pd->mode == PD_DYNAMIC)
        predict(pd, c.x);
    c.E = rep.energy_start = timed_evaluate(&c, 0, &c.lo);
    for (size_t i = 0; i < n3; i++)
        c.r0_2 += c.r[i] * c.r[i];
    c.st.m = m;
    rep.stop = PD_STOP_MAX_ITERS;
    for (int it = 0, stop = 0; !stop; it++) {
        pd_stop why = stop_before(&s, it, t_start);
        if (why != PD_STOP_NONE) {
            rep.stop = why;
            break;
        }
        if ((rc = iterate(&c, it, t_start, &stop, err)))
            goto fail_restore;
#ifdef KIRI_DEBUG
        for (size_t i = 0; i < n3; i++)
            assert(isfinite(c.x[i]));
#endif
    }
    pd_from_order(pd, c.x, pd->x);
    pd->x_stale = 0;
    if (pd->mode == PD_DYNAMIC) {
        double k = (1 - pd->damping) / pd->h;
        for (size_t i = 0; i < n3; i++)
            pd->v[i] = k * (pd->x[i] - pd->xprev[i]);
    }
    rep.energy = c.E;
    fill_report_common(pd, &rep, &c.lo);
    rep.threads_local = pd_local_threads(pd, c.T);
    rep.threads_global = c.T > 1 && rep.parallel_tasks > 0 ? c.T : 1;
    rep.t_total = kiri_now() - t_start;
    if (rep_out)
        *rep_out = rep;
    return KIRI_OK;
fail_restore:
    memcpy(pd->x, pd->xprev, n3 * sizeof(double));
    pd->x_stale = 0;
fail:
    rep.stop = PD_STOP_ERROR;
    rep.t_total = kiri_now() - t_start;
    if (rep_out)
        *rep_out = rep;
    return rc;
}
