/* solver_constraint.c - adding constraints with their rest measures (lengths,
 * rest-frame gradients, cotangent weights; degenerate ones disabled and
 * counted), and the live changes: weights, ranges, targets, masses, forces. */
#include "solver/solver_internal.h"

#include "base/alloc.h"
#include "base/vec3.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char *const type_names[PD_T_COUNT] = {"closeness", "edge",      "triangle",      "area",
                                                   "bending",   "rectangle", "parallelogram", "plane"};

const char *pd_constraint_type(pd_id id)
{
    if (id < 0)
        return "invalid";
    int t = id >> PD_ID_SHIFT;
    return t < PD_T_COUNT ? type_names[t] : "invalid";
}

/* ------------------------------------------------------------------------ */
/* Adding constraints. */

static int check_vertices(const pd_solver *pd, const int *v, int k, const char *what, kiri_error *err)
{
    for (int a = 0; a < k; a++) {
        if (v[a] < 0 || v[a] >= pd->n)
            return kiri_fail(err, KIRI_ERR_INVALID, "%s: point %d out of range (0..%d)",
                                  what, v[a], pd->n - 1);
        if (k <= 8)
            for (int b = 0; b < a; b++)
                if (v[a] == v[b])
                    return kiri_fail(err, KIRI_ERR_INVALID, "%s: point %d appears twice", what, v[a]);
    }
    return KIRI_OK;
}

static int check_weight(double w, const char *what, kiri_error *err)
{
    if (!isfinite(w) || w < 0)
        return kiri_fail(err, KIRI_ERR_RANGE, "%s: weight %g must be finite and >= 0",
                              what, w);
    return KIRI_OK;
}

static int check_range(double lo, double hi, const char *what, kiri_error *err)
{
    if (!isfinite(lo) || lo < 0 || isnan(hi) || hi < lo)
        return kiri_fail(err, KIRI_ERR_RANGE, "%s: range [%g, %g] must have 0 <= min <= max (max may be inf)", what, lo, hi);
    return KIRI_OK;
}

/* Room for one more of type t; returns its index or a negative status. */
static int grow(pd_solver *pd, int t, void **arr, size_t elem, kiri_error *err)
{
    if (pd->cnt[t] >= (size_t)PD_ID_MASK)
        return kiri_fail(err, KIRI_ERR_RANGE, "too many %s constraints", type_names[t]);
    if (kiri_grow(arr, &pd->cap[t], pd->cnt[t] + 1, elem))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (%s constraint)", type_names[t]);
    return (int)pd->cnt[t]++;
}

/* Room for one more edge. The fields share one block (v first, then sw,
 * rest, min, max, cap of each): one large allocation where five would each
 * be rounded up and grown on their own. It grows by
 * reallocation, which leaves the spare capacity untouched (no memory), and
 * the fields move out to their new places, the last first. */
static int grow_edge(pd_solver *pd, kiri_error *err)
{
    size_t cnt = pd->cnt[PD_T_EDGE], cap = pd->cap[PD_T_EDGE];
    if (cnt >= (size_t)PD_ID_MASK)
        return kiri_fail(err, KIRI_ERR_RANGE, "too many %s constraints",
                              type_names[PD_T_EDGE]);
    if (cnt < cap)
        return (int)pd->cnt[PD_T_EDGE]++;
    size_t nc = cap ? 2 * cap : 64, rec = 2 * sizeof(int32_t) + 4 * sizeof(double);
    char *blk = kiri_realloc_array(pd->edge.v, nc, rec);
    if (!blk)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (%s constraint)",
                              type_names[PD_T_EDGE]);
    pd_edges *e = &pd->edge;
    double *from = (double *)(void *)(blk + cap * 2 * sizeof(int32_t));
    e->v = (int32_t *)(void *)blk;
    e->sw = (double *)(void *)(blk + nc * 2 * sizeof(int32_t));
    e->rest = e->sw + nc, e->min = e->rest + nc, e->max = e->min + nc;
    double *to[4] = {e->sw, e->rest, e->min, e->max};
    for (int q = 3; q >= 0 && cnt; q--)
        memmove(to[q], from + (size_t)q * cap, cnt * sizeof(double));
    pd->cap[PD_T_EDGE] = nc;
    return (int)pd->cnt[PD_T_EDGE]++;
}

static const double *R(const pd_solver *pd, int i) { return pd->rest + 3 * (size_t)i; }

/* Degenerate rest elements are disabled (no rows, counted in
 * pd_report.degenerate), judged relative to the rest shape so that a sheet
 * gives the same answer in any unit: an edge shorter than PD_DEGEN_LEN of
 * the rest bounding box's diagonal, a triangle or hinge triangle whose
 * height is below PD_DEGEN_HEIGHT of its longest (for a hinge: its shared)
 * edge. Such a sliver's rows would be some 1 / PD_DEGEN_HEIGHT times the
 * sheet's others (its gradient grows as one over its height), enough to
 * swamp every other row of the global matrix and stall the solve, while it
 * stands for no area worth the name. No mesh a generator can make comes
 * near them (at MESH_GEN_MAX_FACES a cell is still 2e-4 of the sheet). */
#define PD_DEGEN_LEN 1e-8
#define PD_DEGEN_HEIGHT 1e-6

static double cross_norm(const double *a, const double *b)
{
    double c[3];
    cross3(a, b, c);
    return norm3(c);
}

pd_id pd_add_closeness(pd_solver *pd, int i, double weight, const double target[3], kiri_error *err)
{
    kiri_error_clear(err);
    int rc;
    if ((rc = check_vertices(pd, &i, 1, "closeness", err)) || (rc = check_weight(weight, "closeness", err)))
        return rc;
    if (!target || !finite3(target))
        return kiri_fail(err, KIRI_ERR_NUMERIC, "closeness: target must be finite");
    int k = grow(pd, PD_T_CLOSE, (void **)&pd->close, sizeof *pd->close, err);
    if (k < 0)
        return k;
    pd_close *c = &pd->close[k];
    c->v = i;
    c->sw = sqrt(weight);
    memcpy(c->t, target, sizeof c->t);
    pd->structure_dirty = 1;
    return PD_ID(PD_T_CLOSE, k);
}

pd_id pd_add_edge_strain(pd_solver *pd, int i, int j, double weight, double min, double max,
                         kiri_error *err)
{
    kiri_error_clear(err);
    int v[2] = {i, j}, rc;
    if ((rc = check_vertices(pd, v, 2, "edge strain", err)) || (rc = check_weight(weight, "edge strain", err)) ||
        (rc = check_range(min, max, "edge strain", err)))
        return rc;
    int k = grow_edge(pd, err);
    if (k < 0)
        return k;
    pd_edges *e = &pd->edge;
    e->v[2 * k] = i, e->v[2 * k + 1] = j;
    e->sw[k] = sqrt(weight);
    double d[3];
    sub3(R(pd, j), R(pd, i), d);
    e->rest[k] = norm3(d);
    if (!(e->rest[k] > PD_DEGEN_LEN * pd->scale)) {
        e->rest[k] = 0;
        pd->degenerate++;
    }
    e->min[k] = min, e->max[k] = max;
    pd->structure_dirty = 1;
    return PD_ID(PD_T_EDGE, k);
}

static pd_id add_tri(pd_solver *pd, int type, int i, int j, int l, double weight, double min, double max,
                     kiri_error *err)
{
    const char *what = type_names[type];
    int v[3] = {i, j, l}, rc;
    if ((rc = check_vertices(pd, v, 3, what, err)) || (rc = check_weight(weight, what, err)) ||
        (rc = check_range(min, max, what, err)))
        return rc;
    pd_tri **arr = type == PD_T_TRI ? &pd->tri : &pd->area;
    int k = grow(pd, type, (void **)arr, sizeof **arr, err);
    if (k < 0)
        return k;
    pd_tri *t = &(*arr)[k];
    memcpy(t->v, v, sizeof t->v);
    t->sw = sqrt(weight);
    t->min = min, t->max = max;
    double e1[3], e2[3], e3[3];
    sub3(R(pd, j), R(pd, i), e1);
    sub3(R(pd, l), R(pd, i), e2);
    sub3(R(pd, l), R(pd, j), e3);
    double l1 = norm3(e1), lmax = fmax(l1, fmax(norm3(e2), norm3(e3)));
    double area2 = cross_norm(e1, e2); /* twice the area */
    memset(t->r, 0, sizeof t->r);
    t->sa = 0;
    if (lmax > PD_DEGEN_LEN * pd->scale && area2 > PD_DEGEN_HEIGHT * lmax * lmax && l1 > 0) {
        /* rest frame p0 = e1 / l1, p1 in the plane; X = [[l1, e2.p0], [0, h]] */
        double p0[3] = {e1[0] / l1, e1[1] / l1, e1[2] / l1};
        double a = dot3(e2, p0);
        double h = area2 / l1;
        t->r[0] = 1 / l1;
        t->r[1] = 0;
        t->r[2] = -a / (l1 * h);
        t->r[3] = 1 / h;
        t->sa = sqrt(0.5 * area2);
    } else {
        pd->degenerate++;
    }
    pd->structure_dirty = 1;
    return PD_ID(type, k);
}

pd_id pd_add_triangle_strain(pd_solver *pd, int i, int j, int k, double weight, double min, double max,
                             kiri_error *err)
{
    kiri_error_clear(err);
    return add_tri(pd, PD_T_TRI, i, j, k, weight, min, max, err);
}

pd_id pd_add_area(pd_solver *pd, int i, int j, int k, double weight, double min, double max,
                  kiri_error *err)
{
    kiri_error_clear(err);
    return add_tri(pd, PD_T_AREA, i, j, k, weight, min, max, err);
}

pd_id pd_add_bending(pd_solver *pd, int i, int j, int k, int l, double weight, double min, double max,
                     kiri_error *err)
{
    kiri_error_clear(err);
    int v[4] = {i, j, k, l}, rc;
    if ((rc = check_vertices(pd, v, 4, "bending", err)) || (rc = check_weight(weight, "bending", err)) ||
        (rc = check_range(min, max, "bending", err)))
        return rc;
    int q = grow(pd, PD_T_BEND, (void **)&pd->bend, sizeof *pd->bend, err);
    if (q < 0)
        return q;
    pd_bend *b = &pd->bend[q];
    memcpy(b->v, v, sizeof b->v);
    b->sw = sqrt(weight);
    b->min = min, b->max = max;
    const double *p0 = R(pd, i), *p1 = R(pd, j), *p2 = R(pd, k), *p3 = R(pd, l);
    double e01[3], e02[3], e03[3], e10[3], e12[3], e13[3];
    sub3(p1, p0, e01);
    sub3(p2, p0, e02);
    sub3(p3, p0, e03);
    sub3(p0, p1, e10);
    sub3(p2, p1, e12);
    sub3(p3, p1, e13);
    double l01 = norm3(e01);
    double a0 = 0.5 * cross_norm(e01, e02), a1 = 0.5 * cross_norm(e01, e03);
    memset(b->cw, 0, sizeof b->cw);
    b->sc = 0;
    b->h0 = 0;
    double lim = 0.5 * PD_DEGEN_HEIGHT * l01 * l01; /* area = l01 height / 2 */
    if (l01 > PD_DEGEN_LEN * pd->scale && a0 > lim && a1 > lim) {
        double c0t0 = dot3(e01, e02) / (2 * a0), c1t0 = dot3(e10, e12) / (2 * a0);
        double c0t1 = dot3(e01, e03) / (2 * a1), c1t1 = dot3(e10, e13) / (2 * a1);
        b->cw[0] = c1t0 + c1t1;
        b->cw[1] = c0t0 + c0t1;
        b->cw[2] = -(c0t0 + c1t0);
        b->cw[3] = -(c0t1 + c1t1);
        double h[3] = {0, 0, 0};
        const double *p[4] = {p0, p1, p2, p3};
        for (int a = 0; a < 4; a++)
            for (int c = 0; c < 3; c++)
                h[c] += b->cw[a] * p[a][c];
        b->h0 = norm3(h);
        b->sc = sqrt(3 / (a0 + a1));
    } else {
        pd->degenerate++;
    }
    pd->structure_dirty = 1;
    return PD_ID(PD_T_BEND, q);
}

static pd_id add_quad(pd_solver *pd, int type, const int v[4], double weight, kiri_error *err)
{
    const char *what = type_names[type];
    int rc;
    if (!v)
        return kiri_fail(err, KIRI_ERR_INVALID, "%s: no vertices", what);
    if ((rc = check_vertices(pd, v, 4, what, err)) || (rc = check_weight(weight, what, err)))
        return rc;
    pd_quad **arr = type == PD_T_RECT ? &pd->rect : &pd->para;
    int k = grow(pd, type, (void **)arr, sizeof **arr, err);
    if (k < 0)
        return k;
    pd_quad *q = &(*arr)[k];
    memcpy(q->v, v, sizeof q->v);
    q->sw = sqrt(weight);
    pd->structure_dirty = 1;
    return PD_ID(type, k);
}

pd_id pd_add_rectangle(pd_solver *pd, const int v[4], double weight, kiri_error *err)
{
    kiri_error_clear(err);
    return add_quad(pd, PD_T_RECT, v, weight, err);
}

pd_id pd_add_parallelogram(pd_solver *pd, const int v[4], double weight, kiri_error *err)
{
    kiri_error_clear(err);
    return add_quad(pd, PD_T_PARA, v, weight, err);
}

static int int_cmp(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

pd_id pd_add_plane(pd_solver *pd, const int *v, int count, double weight, kiri_error *err)
{
    kiri_error_clear(err);
    int rc;
    if (!v || count < 3)
        return kiri_fail(err, KIRI_ERR_INVALID, "plane: needs at least 3 points, got %d",
                              v ? count : 0);
    if ((rc = check_vertices(pd, v, count, "plane", err)) || (rc = check_weight(weight, "plane", err)))
        return rc;
    if (count > 8) {
        int *tmp = kiri_malloc((size_t)count * sizeof(int));
        if (!tmp)
            return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (plane constraint)");
        memcpy(tmp, v, (size_t)count * sizeof(int));
        qsort(tmp, (size_t)count, sizeof(int), int_cmp);
        int dup = -1;
        for (int a = 1; a < count && dup < 0; a++)
            if (tmp[a] == tmp[a - 1])
                dup = tmp[a];
        kiri_free(tmp);
        if (dup >= 0)
            return kiri_fail(err, KIRI_ERR_INVALID, "plane: point %d appears twice", dup);
    }
    if (pd->plane_v_cnt + (size_t)count > (size_t)2147483647)
        return kiri_fail(err, KIRI_ERR_RANGE, "plane constraints too large");
    if (kiri_grow((void **)&pd->plane_v, &pd->plane_v_cap, pd->plane_v_cnt + (size_t)count, sizeof(int32_t)))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (plane constraint)");
    int k = grow(pd, PD_T_PLANE, (void **)&pd->plane, sizeof *pd->plane, err);
    if (k < 0)
        return k;
    pd_plane *pl = &pd->plane[k];
    pl->first = (int32_t)pd->plane_v_cnt;
    pl->count = count;
    pl->sw = sqrt(weight);
    memcpy(pd->plane_v + pd->plane_v_cnt, v, (size_t)count * sizeof(int32_t));
    pd->plane_v_cnt += (size_t)count;
    if (count > pd->kmax)
        pd->kmax = count;
    pd->structure_dirty = 1;
    return PD_ID(PD_T_PLANE, k);
}

/* ------------------------------------------------------------------------ */
/* Live changes. */

static int lookup(const pd_solver *pd, pd_id id, int *type, size_t *idx, kiri_error *err)
{
    if (id < 0)
        return kiri_fail(err, KIRI_ERR_INVALID, "invalid constraint id %d", id);
    *type = id >> PD_ID_SHIFT;
    *idx = (size_t)(id & PD_ID_MASK);
    if (*type >= PD_T_COUNT || *idx >= pd->cnt[*type])
        return kiri_fail(err, KIRI_ERR_INVALID, "no constraint with id %d", id);
    if (*idx < pd->cmap_n[*type]) /* stored in the iteration's order */
        *idx = (size_t)pd->cpos[*type][*idx];
    return KIRI_OK;
}

int pd_set_weight(pd_solver *pd, pd_id id, double weight, kiri_error *err)
{
    kiri_error_clear(err);
    int type = 0, rc;
    size_t k = 0;
    if ((rc = lookup(pd, id, &type, &k, err)) || (rc = check_weight(weight, type_names[type], err)))
        return rc;
    double sw = sqrt(weight), *p = NULL;
    switch (type) {
    case PD_T_CLOSE: p = &pd->close[k].sw; break;
    case PD_T_EDGE: p = &pd->edge.sw[k]; break;
    case PD_T_TRI: p = &pd->tri[k].sw; break;
    case PD_T_AREA: p = &pd->area[k].sw; break;
    case PD_T_BEND: p = &pd->bend[k].sw; break;
    case PD_T_RECT: p = &pd->rect[k].sw; break;
    case PD_T_PARA: p = &pd->para[k].sw; break;
    default: p = &pd->plane[k].sw; break;
    }
    if (*p != sw) {
        *p = sw;
        pd->values_dirty = 1;
    }
    return KIRI_OK;
}

int pd_set_range(pd_solver *pd, pd_id id, double min, double max, kiri_error *err)
{
    kiri_error_clear(err);
    int type = 0, rc;
    size_t k = 0;
    if ((rc = lookup(pd, id, &type, &k, err)) || (rc = check_range(min, max, type_names[type], err)))
        return rc;
    switch (type) {
    case PD_T_EDGE: pd->edge.min[k] = min, pd->edge.max[k] = max; break;
    case PD_T_TRI: pd->tri[k].min = min, pd->tri[k].max = max; break;
    case PD_T_AREA: pd->area[k].min = min, pd->area[k].max = max; break;
    case PD_T_BEND: pd->bend[k].min = min, pd->bend[k].max = max; break;
    default:
        return kiri_fail(err, KIRI_ERR_INVALID, "a %s constraint has no range",
                              type_names[type]);
    }
    return KIRI_OK;
}

int pd_set_target(pd_solver *pd, pd_id id, const double target[3], kiri_error *err)
{
    kiri_error_clear(err);
    int type = 0, rc;
    size_t k = 0;
    if ((rc = lookup(pd, id, &type, &k, err)))
        return rc;
    if (type != PD_T_CLOSE)
        return kiri_fail(err, KIRI_ERR_INVALID, "a %s constraint has no target",
                              type_names[type]);
    if (!target || !finite3(target))
        return kiri_fail(err, KIRI_ERR_NUMERIC, "closeness: target must be finite");
    memcpy(pd->close[k].t, target, sizeof pd->close[k].t);
    return KIRI_OK;
}

int pd_set_mode(pd_solver *pd, pd_mode mode, double h, double damping, kiri_error *err)
{
    kiri_error_clear(err);
    if (mode != PD_STATIC && mode != PD_DYNAMIC)
        return kiri_fail(err, KIRI_ERR_INVALID, "unknown solver mode %d", (int)mode);
    if (mode == PD_DYNAMIC) {
        if (!isfinite(h) || h <= 0)
            return kiri_fail(err, KIRI_ERR_RANGE, "time step %g must be > 0", h);
        if (!(damping >= 0 && damping <= 1))
            return kiri_fail(err, KIRI_ERR_RANGE, "damping %g must be in [0, 1]", damping);
        if (pd->mode != mode || pd->h != h)
            pd->values_dirty = 1;
        pd->h = h;
        pd->damping = damping;
    } else if (pd->mode != mode) {
        pd->values_dirty = 1;
    }
    pd->mode = mode;
    return KIRI_OK;
}

int pd_set_masses(pd_solver *pd, const double *mass, kiri_error *err)
{
    kiri_error_clear(err);
    for (int i = 0; i < pd->n; i++)
        if (!isfinite(mass[i]) || mass[i] <= 0)
            return kiri_fail(err, KIRI_ERR_RANGE, "mass of point %d is %g, must be > 0", i,
                                  mass[i]);
    if (!pd->mass && !(pd->mass = kiri_malloc((size_t)pd->n * sizeof(double))))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (masses)");
    memcpy(pd->mass, mass, (size_t)pd->n * sizeof(double));
    pd->values_dirty = 1;
    return KIRI_OK;
}

int pd_masses_from_triangles(pd_solver *pd, const int *tri, int ntri, double density, kiri_error *err)
{
    kiri_error_clear(err);
    if (!isfinite(density) || density <= 0)
        return kiri_fail(err, KIRI_ERR_RANGE, "density %g must be > 0", density);
    double *m = kiri_calloc((size_t)pd->n, sizeof(double));
    if (!m)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (masses)");
    int rc = KIRI_OK;
    double total = 0;
    for (int t = 0; t < ntri; t++) {
        const int *v = tri + 3 * (size_t)t;
        if ((rc = check_vertices(pd, v, 3, "mass triangle", err)))
            goto out;
        double e1[3], e2[3];
        sub3(R(pd, v[1]), R(pd, v[0]), e1);
        sub3(R(pd, v[2]), R(pd, v[0]), e2);
        double a = 0.5 * cross_norm(e1, e2) * density / 3;
        for (int k = 0; k < 3; k++)
            m[v[k]] += a;
        total += 3 * a;
    }
    double floor_m = total > 0 ? 1e-6 * total / pd->n : 1;
    for (int i = 0; i < pd->n; i++)
        if (m[i] < floor_m)
            m[i] = floor_m;
    rc = pd_set_masses(pd, m, err);
out:
    kiri_free(m);
    return rc;
}

int pd_set_gravity(pd_solver *pd, const double g[3], kiri_error *err)
{
    kiri_error_clear(err);
    if (!g || !finite3(g))
        return kiri_fail(err, KIRI_ERR_NUMERIC, "gravity must be finite");
    memcpy(pd->gravity, g, sizeof pd->gravity);
    pd->has_gravity = g[0] != 0 || g[1] != 0 || g[2] != 0;
    return KIRI_OK;
}

int pd_set_force(pd_solver *pd, int i, const double f[3], kiri_error *err)
{
    kiri_error_clear(err);
    int rc;
    if ((rc = check_vertices(pd, &i, 1, "force", err)))
        return rc;
    if (!f || !finite3(f))
        return kiri_fail(err, KIRI_ERR_NUMERIC, "force on point %d must be finite", i);
    if (!pd->force && !(pd->force = kiri_calloc(3 * (size_t)pd->n, sizeof(double))))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (forces)");
    memcpy(pd->force + 3 * (size_t)i, f, 3 * sizeof(double));
    return KIRI_OK;
}

/* ------------------------------------------------------------------------ */
/* The iteration's order of the points and the constraints' points in it. */

const int pd_hot_per[PD_T_COUNT] = {1, 2, 3, 3, 4, 4, 4, 0};

/* hidx is current when it was built for this analysis, with the order it
 * asks for, and has room for exactly today's constraints (they are only
 * ever added, so their count says whether they changed). */
static int hot_current(const pd_solver *pd, const int *perm)
{
    if (!pd->hot_valid || pd->hot_analyse != pd->n_analyse || (perm != NULL) != (pd->sperm != NULL))
        return 0;
    size_t need = 0;
    for (int t = 0; t < PD_T_COUNT; t++) {
        if (pd->hoff[t] != need)
            return 0;
        need += (size_t)pd_hot_per[t] * pd->cnt[t];
    }
    return pd->hidx_n == need + pd->plane_v_cnt;
}

/* A constraint's points (the points' own numbers): pd_hot_per[t] of them,
 * a plane's its count. */
static const int32_t *points_of(const pd_solver *pd, int t, size_t c)
{
    switch (t) {
    case PD_T_CLOSE: return &pd->close[c].v;
    case PD_T_EDGE: return pd->edge.v + 2 * c;
    case PD_T_TRI: return pd->tri[c].v;
    case PD_T_AREA: return pd->area[c].v;
    case PD_T_BEND: return pd->bend[c].v;
    case PD_T_RECT: return pd->rect[c].v;
    case PD_T_PARA: return pd->para[c].v;
    default: return pd->plane_v + pd->plane[c].first;
    }
}

static int first_point(const pd_solver *pd, int t, size_t c) { return points_of(pd, t, c)[0]; }

/* Move element ord[p] of arr (cnt of elem bytes) to p, through tmp (as
 * large): independent loads, where following the permutation's cycles in
 * place chains one cache miss to the next. */
static void permute(void *arr, size_t elem, size_t cnt, const uint32_t *ord, void *tmp)
{
    if (elem == sizeof(uint64_t)) { /* the edges' fields: no call per element */
        const uint64_t *a = arr;
        uint64_t *t = tmp;
        for (size_t p = 0; p < cnt; p++)
            t[p] = a[ord[p]];
    } else {
        for (size_t p = 0; p < cnt; p++)
            memcpy((char *)tmp + p * elem, (const char *)arr + ord[p] * elem, elem);
    }
    memcpy(arr, tmp, cnt * elem);
}

/* Sort type t's storage by its first points' positions in the iteration's
 * order (ip: point -> position), stably, so that the local step walks the
 * points in the solve's order: constraints left in the users' order over
 * points in the solve's read the points scattered, slower than both in the
 * users' order. The ids stay: cpos maps an id's index to its position, cid
 * back. */
static int reorder(pd_solver *pd, int t, const int *ip, kiri_error *err)
{
    static const size_t elem[PD_T_COUNT] = {sizeof(pd_close), 0, sizeof(pd_tri), sizeof(pd_tri),
                                           sizeof(pd_bend), sizeof(pd_quad), sizeof(pd_quad),
                                           sizeof(pd_plane)};
    void *const rec[PD_T_COUNT] = {pd->close, NULL,     pd->tri,  pd->area,
                                   pd->bend,  pd->rect, pd->para, pd->plane};
    size_t cnt = pd->cnt[t], n = (size_t)pd->n;
    int sorted = 1;
    for (size_t c = 1; c < cnt && sorted; c++)
        sorted = ip[first_point(pd, t, c - 1)] <= ip[first_point(pd, t, c)];
    if (sorted)
        return KIRI_OK;
    /* the counts and the order, and the moves' buffer, in the iteration's
     * residual and iterate, free until a solve starts, when large enough
     * (buffers of their own would set the peak memory of a large sheet, and
     * their first touches cost a good part of the reorder) */
    size_t big = cnt * (t == PD_T_EDGE ? sizeof(double) : elem[t]), room = 3 * n * sizeof(double);
    int fits = pd->xs && big <= room, fits_ord = pd->r && (n + 1 + cnt) * sizeof(uint32_t) <= room;
    uint32_t *own_ord = fits_ord ? NULL : kiri_malloc((n + 1 + cnt) * sizeof(uint32_t));
    uint32_t *start = fits_ord ? (uint32_t *)pd->r : own_ord, *ord = start ? start + n + 1 : NULL;
    int32_t *cid = kiri_malloc(cnt * sizeof *cid), *cpos = kiri_malloc(cnt * sizeof *cpos);
    void *own = fits ? NULL : kiri_malloc(big), *tmp = fits ? (void *)pd->xs : own;
    int rc = KIRI_OK;
    if (!start || !cid || !cpos || !tmp) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (constraint order)");
        goto out;
    }
    memset(start, 0, (n + 1) * sizeof *start);
    int32_t *key = cpos; /* (filled last) */
    for (size_t c = 0; c < cnt; c++) {
        key[c] = ip[first_point(pd, t, c)];
        start[key[c] + 1]++;
    }
    for (size_t k = 0; k < n; k++)
        start[k + 1] += start[k];
    for (size_t c = 0; c < cnt; c++)
        ord[start[key[c]]++] = (uint32_t)c;
    if (t == PD_T_EDGE) {
        pd_edges *e = &pd->edge;
        permute(e->v, 2 * sizeof *e->v, cnt, ord, tmp);
        double *f[4] = {e->sw, e->rest, e->min, e->max};
        for (int q = 0; q < 4; q++)
            permute(f[q], sizeof(double), cnt, ord, tmp);
    } else {
        permute(rec[t], elem[t], cnt, ord, tmp);
    }
    for (size_t p = 0; p < cnt; p++) {
        size_t q = ord[p];
        cid[p] = q < pd->cmap_n[t] ? pd->cid[t][q] : (int32_t)q;
    }
    for (size_t p = 0; p < cnt; p++)
        cpos[cid[p]] = (int32_t)p;
    kiri_free(pd->cid[t]), kiri_free(pd->cpos[t]);
    pd->cid[t] = cid, pd->cpos[t] = cpos, pd->cmap_n[t] = cnt;
    cid = cpos = NULL;
out:
    kiri_free(own_ord), kiri_free(cid), kiri_free(cpos), kiri_free(own);
    return rc;
}

pd_id pd_public_id(const pd_solver *pd, pd_id pos)
{
    if (pos < 0)
        return pos;
    int t = pos >> PD_ID_SHIFT;
    size_t p = (size_t)(pos & PD_ID_MASK);
    return p < pd->cmap_n[t] ? PD_ID(t, pd->cid[t][p]) : pos;
}

int pd_hot_order(pd_solver *pd, const int *perm, kiri_error *err)
{
    if (hot_current(pd, perm))
        return KIRI_OK;
    pd->hot_valid = 0;
    size_t total = pd->plane_v_cnt;
    for (int t = 0; t < PD_T_COUNT; t++)
        total += (size_t)pd_hot_per[t] * pd->cnt[t];
    int32_t *h = kiri_malloc((total ? total : 1) * sizeof *h);
    int *sp = perm ? kiri_malloc((size_t)pd->n * sizeof *sp) : NULL;
    int *ip = perm ? kiri_malloc((size_t)pd->n * sizeof *ip) : NULL;
    if (!h || (perm && (!sp || !ip))) {
        kiri_free(h), kiri_free(sp), kiri_free(ip);
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory (constraint order)");
    }
    if (perm) {
        memcpy(sp, perm, (size_t)pd->n * sizeof *sp);
        for (int k = 0; k < pd->n; k++)
            ip[sp[k]] = k;
        int rc = KIRI_OK;
        for (int t = 0; t < PD_T_COUNT && !rc; t++)
            rc = reorder(pd, t, ip, err);
        if (rc) {
            kiri_free(h), kiri_free(sp), kiri_free(ip);
            return rc;
        }
    }
#define TO(v) (ip ? ip[(v)] : (v))
    size_t o = 0;
    for (int t = 0; t < PD_T_COUNT; t++) {
        pd->hoff[t] = o;
        for (size_t c = 0; t != PD_T_PLANE && c < pd->cnt[t]; c++) {
            const int32_t *v = points_of(pd, t, c);
            for (int k = 0; k < pd_hot_per[t]; k++)
                h[o++] = TO(v[k]);
        }
    }
    /* planes: their points, in plane_v's order */
    for (size_t q = 0; q < pd->plane_v_cnt; q++)
        h[o++] = TO(pd->plane_v[q]);
#undef TO
    kiri_free(ip);
    kiri_free(pd->hidx);
    kiri_free(pd->sperm);
    pd->hidx = h;
    pd->hidx_n = o;
    pd->sperm = sp;
    pd->hot_analyse = pd->n_analyse;
    pd->hot_valid = 1;
    pd->hot_builds++;
    return KIRI_OK;
}

/* Points from src to dst: into the iteration's order (to) or out of it. */
static void move_points(const pd_solver *pd, const double *src, double *dst, int to)
{
    const int *sp = pd->sperm;
    if (!sp) {
        memcpy(dst, src, 3 * (size_t)pd->n * sizeof *dst);
        return;
    }
    for (int k = 0; k < pd->n; k++) {
        size_t o = 3 * (size_t)k, i = 3 * (size_t)sp[k], f = to ? i : o, t = to ? o : i;
        dst[t] = src[f], dst[t + 1] = src[f + 1], dst[t + 2] = src[f + 2];
    }
}

void pd_to_order(const pd_solver *pd, const double *x, double *xo) { move_points(pd, x, xo, 1); }
void pd_from_order(const pd_solver *pd, const double *xo, double *x) { move_points(pd, xo, x, 0); }
