/* physics_sets.c - named constraint sets on chosen parts of a sheet, weighted
 * by the rest measures physics.h's rule names, and their live changes. */
#include "physics/physics_sets.h"

#include "base/alloc.h"
#include "physics/physics_int.h"

#include <math.h>
#include <string.h>

static const char *const type_names[PHYSICS_SET_COUNT] = {
    "fixed", "handle", "edge-strain", "triangle-strain", "area",
    "bending", "rectangle", "parallelogram", "plane"};

const char *physics_set_type_name(physics_set_type t)
{
    return (unsigned)t < PHYSICS_SET_COUNT ? type_names[t] : "unknown";
}

int physics_set_type_has_range(physics_set_type t)
{
    return t == PHYSICS_SET_EDGE_STRAIN || t == PHYSICS_SET_TRIANGLE_STRAIN || t == PHYSICS_SET_AREA ||
           t == PHYSICS_SET_BENDING;
}

int physics_check_mesh(const mesh *m, kiri_error *err)
{
    if (!m || !mesh_is_compact(m))
        return kiri_fail(err, KIRI_ERR_INVALID, "physics needs a compact mesh (call mesh_compact first)");
    if (m->nv == 0 || m->nv > (size_t)INT32_MAX)
        return kiri_fail(err, KIRI_ERR_INVALID, "physics needs 1 to %d vertices, got %zu", INT32_MAX,
                         m->nv);
    return KIRI_OK;
}

/* ---- the sheet: measures, start shape, solver, masses ---- */

void physics_measures_free(physics_measures *rm)
{
    if (!rm)
        return;
    kiri_free(rm->vertex);
    kiri_free(rm->edge);
    rm->vertex = rm->edge = NULL;
}

int physics_measures_init(physics_measures *rm, const mesh *m, kiri_error *err)
{
    kiri_error_clear(err);
    rm->vertex = rm->edge = NULL;
    rm->size = 1;
    if (!m || !mesh_is_compact(m))
        return kiri_fail(err, KIRI_ERR_INVALID, "physics needs a compact mesh (call mesh_compact first)");
    rm->size = physics_sheet_size(m);
    rm->vertex = kiri_calloc(m->nv ? m->nv : 1, sizeof *rm->vertex);
    rm->edge = kiri_calloc(m->nh / 2 ? m->nh / 2 : 1, sizeof *rm->edge);
    if (!rm->vertex || !rm->edge) {
        physics_measures_free(rm);
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory building constraints");
    }
    for (uint32_t f = 0; f < m->nf; f++) {
        double a = fabs(mesh_face_rest_area(m, f)) / (double)mesh_face_degree(m, f);
        MESH_FOR_FACE_HE(m, f, h)
        {
            rm->vertex[m->he_to[h]] += a;
            rm->edge[h >> 1] += a;
        }
    }
    return KIRI_OK;
}

/* Is the start shape flat (one z for every vertex)? */
static int start_is_flat(const mesh *m)
{
    for (size_t v = 1; v < m->nv; v++)
        if (m->x[3 * v + 2] != m->x[2])
            return 0;
    return 1;
}

/* A flat sheet pulled in its plane stays in it by symmetry; a small smooth
 * ripple of the start shape lets it find the out-of-plane shape real paper
 * takes. The ripple is relative to the sheet (amplitude perturb D, a few
 * waves across it), only in the start positions (anchors hold to the
 * unrippled ones), never in the caller's mesh. */
void physics_start_shape(const mesh *m, double perturb, double *out)
{
    if (m->nv)
        memcpy(out, m->x, 3 * m->nv * sizeof *out);
    if (perturb == 0 || !start_is_flat(m))
        return;
    double lo[2], hi[2], d = physics_sheet_size(m);
    mesh_rest_bbox(m, lo, hi);
    for (size_t v = 0; v < m->nv; v++) {
        double u = (m->rest[2 * v] - lo[0]) / d, w = (m->rest[2 * v + 1] - lo[1]) / d;
        out[3 * v + 2] += perturb * d * sin(13.0 * u + 0.5) * cos(17.0 * w + 0.3);
    }
}

pd_solver *physics_solver_new(const mesh *m, const double *x, kiri_error *err)
{
    kiri_error_clear(err);
    if (physics_check_mesh(m, err))
        return NULL;
    double *rest = kiri_malloc(3 * m->nv * sizeof *rest);
    if (!rest) {
        kiri_fail(err, KIRI_ERR_NOMEM, "out of memory building constraints");
        return NULL;
    }
    for (size_t v = 0; v < m->nv; v++) {
        rest[3 * v] = m->rest[2 * v];
        rest[3 * v + 1] = m->rest[2 * v + 1];
        rest[3 * v + 2] = 0;
    }
    pd_solver *pd = pd_new((int)m->nv, rest, err);
    kiri_free(rest);
    if (pd && pd_set_positions(pd, x, err))
        pd_free(&pd);
    return pd;
}

/* Masses are an area density over D^4 and gravity acts as g D (physics.h),
 * so that inertia and load weigh like every other term; the lumped masses
 * come from the faces' fan triangles. */
int physics_add_masses(pd_solver *pd, const mesh *m, const physics_measures *rm, const double g[3],
                       kiri_error *err)
{
    kiri_error_clear(err);
    if (physics_check_mesh(m, err))
        return err ? err->status : KIRI_ERR_INVALID;
    if (pd_count(pd) != (int)m->nv)
        return kiri_fail(err, KIRI_ERR_INVALID, "masses: the solver has %d points, the mesh %zu vertices",
                         pd_count(pd), m->nv);
    size_t ntri = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        size_t deg = mesh_face_degree(m, f);
        ntri += deg > 2 ? deg - 2 : 0;
    }
    if (ntri > (size_t)INT32_MAX)
        return kiri_fail(err, KIRI_ERR_RANGE, "too many triangles for masses");
    int *tri = kiri_malloc((ntri ? ntri : 1) * 3 * sizeof *tri);
    if (!tri)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory building masses");
    size_t t = 0;
    for (uint32_t f = 0; f < m->nf; f++) {
        int first = -1, prev = -1;
        MESH_FOR_FACE_HE(m, f, h)
        {
            int v = (int)m->he_to[m->he_prev[h]];
            if (first < 0)
                first = v;
            else if (prev >= 0 && prev != first) {
                tri[3 * t] = first, tri[3 * t + 1] = prev, tri[3 * t + 2] = v;
                t++;
            }
            prev = v;
        }
    }
    double d = rm->size, d4 = d * d * d * d;
    int rc = pd_masses_from_triangles(pd, tri, (int)t, 1 / d4, err);
    kiri_free(tri);
    if (!rc && g && (g[0] != 0 || g[1] != 0 || g[2] != 0)) {
        const double gd[3] = {g[0] * d, g[1] * d, g[2] * d};
        rc = pd_set_gravity(pd, gd, err);
    }
    return rc;
}

/* ---- building sets ---- */

void physics_set_built_free(physics_set_built *b)
{
    if (!b)
        return;
    kiri_free(b->ids);
    kiri_free(b->scale);
    kiri_free(b->verts);
    kiri_free(b->start);
    memset(b, 0, sizeof *b);
}

void physics_where_edges(const mesh *m, physics_where where, unsigned char *e)
{
    for (uint32_t k = 0; k < m->nh / 2; k++) {
        int crease = (m->eflags[k] & MESH_EF_CREASE) != 0;
        e[k] = where == PHYSICS_ON_ALL || (where == PHYSICS_ON_CREASES) == crease;
    }
}

/* What a selection picks (physics_sets.h: a NULL mask follows from v). */
static int vertex_in(const physics_selection *sel, uint32_t v)
{
    return !sel || !sel->v || sel->v[v];
}

static int edge_in(const mesh *m, const physics_selection *sel, uint32_t e)
{
    if (!sel || sel->e)
        return !sel || sel->e[e];
    return !sel->v || (sel->v[m->he_to[2 * e]] && sel->v[m->he_to[2 * e + 1]]);
}

static int face_in(const mesh *m, const physics_selection *sel, uint32_t f)
{
    if (!sel || sel->f)
        return !sel || sel->f[f];
    if (!sel->v)
        return 1;
    MESH_FOR_FACE_HE(m, f, h)
    {
        if (!sel->v[m->he_to[h]])
            return 0;
    }
    return 1;
}

/* A face's corners in order (the first is the origin of its first
 * halfedge), at most PHYSICS_MAX_CORNERS of them; returns its degree. */
static size_t face_corners(const mesh *m, uint32_t f, int corner[PHYSICS_MAX_CORNERS])
{
    size_t deg = 0;
    MESH_FOR_FACE_HE(m, f, h)
    {
        if (deg < PHYSICS_MAX_CORNERS)
            corner[deg] = (int)m->he_to[m->he_prev[h]];
        deg++;
    }
    return deg;
}

/* One pass over a set's elements: with pd NULL it only counts them (n, their
 * rest area and the skipped faces), else it adds each term and records its id and scale. */
typedef struct adder {
    pd_solver *pd;
    const mesh *m;
    const physics_measures *rm;
    const physics_set *s;
    const physics_selection *sel;
    size_t n, skipped;
    double area; /* the counted elements' rest measures */
    pd_id *ids;
    double *scale;
    kiri_error *err;
} adder;

/* Record the term just added (a negative id is the solver's status). */
static int put(adder *a, pd_id id, double scale)
{
    if (id < 0)
        return id;
    a->ids[a->n] = id;
    a->scale[a->n] = isfinite(scale) ? scale : 0;
    a->n++;
    return KIRI_OK;
}

/* Edge strain: the solver's row is sqrt(w / L), so w = k A_e / (D^2 L)
 * makes the energy k (A_e / D^2) (l / L - clamp)^2. A zero rest length
 * gives a weight that is not finite: 0 (the solver disables the term). */
static int pass_edges(adder *a)
{
    const mesh *m = a->m;
    double d2 = a->rm->size * a->rm->size, k = a->s->weight;
    for (uint32_t e = 0; e < m->nh / 2; e++) {
        if (!edge_in(m, a->sel, e))
            continue;
        if (!a->pd) {
            a->n++;
            a->area += a->rm->edge[e];
            continue;
        }
        int i = (int)m->he_to[2 * e + 1], j = (int)m->he_to[2 * e];
        const double *p = &m->rest[2 * (size_t)i], *q = &m->rest[2 * (size_t)j];
        double len = fmax(hypot(p[0] - q[0], p[1] - q[1]), 1e-300);
        double w = k * a->rm->edge[e] / (d2 * len), sc = a->rm->edge[e] / (d2 * len);
        int rc = put(a, pd_add_edge_strain(a->pd, i, j, isfinite(w) ? w : 0, a->s->lo, a->s->hi, a->err),
                     sc);
        if (rc)
            return rc;
    }
    return KIRI_OK;
}

/* Bending across an interior edge between two faces. For polygons the
 * opposite corners are those next to the edge, as ShapeOp takes them for
 * triangles. The solver's rows already carry 3 / (A0 + A1), which makes
 * their energy k (A / D^2) (kappa D)^2: the weight is k as it stands. */
static int pass_bends(adder *a)
{
    const mesh *m = a->m;
    for (uint32_t e = 0; e < m->nh / 2; e++) {
        uint32_t h = 2 * e, o = h ^ 1u;
        if (m->he_face[h] == MESH_NONE || m->he_face[o] == MESH_NONE || !edge_in(m, a->sel, e))
            continue;
        int i = (int)m->he_to[o], j = (int)m->he_to[h];
        int k = (int)m->he_to[m->he_next[h]], l = (int)m->he_to[m->he_next[o]];
        if (k == l)
            continue;
        if (!a->pd) {
            a->n++;
            a->area += a->rm->edge[e];
            continue;
        }
        int rc = put(a, pd_add_bending(a->pd, i, j, k, l, a->s->weight, a->s->lo, a->s->hi, a->err), 1);
        if (rc)
            return rc;
    }
    return KIRI_OK;
}

/* Triangle strain and area on each fan triangle of a face (from its first
 * corner): the solver's rows carry the triangle's rest area, so the weight
 * is k / D^2. Quads' rectangle and parallelogram rows are plain positions
 * (length^2 per unit weight): k A_f / (D^2 A_f) = k / D^2 makes them area
 * terms too. Degenerate rest triangles are the solver's to disable
 * (relative to the sheet's size); only faces too large to fan are skipped. */
static int pass_faces(adder *a)
{
    const mesh *m = a->m;
    physics_set_type t = a->s->type;
    double d2 = a->rm->size * a->rm->size, w = a->s->weight / d2, sc = 1 / d2;
    for (uint32_t f = 0; f < m->nf; f++) {
        if (!face_in(m, a->sel, f))
            continue;
        int c[PHYSICS_MAX_CORNERS];
        size_t deg = face_corners(m, f, c);
        int quad = t == PHYSICS_SET_RECTANGLE || t == PHYSICS_SET_PARALLELOGRAM;
        if (quad) {
            if (deg != 4)
                continue;
            if (!a->pd) {
                a->n++;
                a->area += fabs(mesh_face_rest_area(m, f));
                continue;
            }
            pd_id id = t == PHYSICS_SET_RECTANGLE ? pd_add_rectangle(a->pd, c, w, a->err)
                                                  : pd_add_parallelogram(a->pd, c, w, a->err);
            int rc = put(a, id, sc);
            if (rc)
                return rc;
            continue;
        }
        if (deg > PHYSICS_MAX_CORNERS) {
            a->skipped += !a->pd;
            continue;
        }
        if (!a->pd && deg > 2)
            a->area += fabs(mesh_face_rest_area(m, f));
        for (size_t k = 1; k + 1 < deg; k++) {
            if (!a->pd) {
                a->n++;
                continue;
            }
            pd_id id = t == PHYSICS_SET_AREA
                           ? pd_add_area(a->pd, c[0], c[k], c[k + 1], w, a->s->lo, a->s->hi, a->err)
                           : pd_add_triangle_strain(a->pd, c[0], c[k], c[k + 1], w, a->s->lo, a->s->hi,
                                                    a->err);
            int rc = put(a, id, sc);
            if (rc)
                return rc;
        }
    }
    return KIRI_OK;
}

static int pass(adder *a)
{
    switch (a->s->type) {
    case PHYSICS_SET_EDGE_STRAIN: return pass_edges(a);
    case PHYSICS_SET_BENDING: return pass_bends(a);
    default: return pass_faces(a);
    }
}

/* The check every set's description passes: a weight k >= 0, a range
 * 0 <= lo <= hi (hi may be inf) where the type has one, a finite move. */
static int check_set(const physics_set *s, kiri_error *err)
{
    if ((unsigned)s->type >= PHYSICS_SET_COUNT)
        return kiri_fail(err, KIRI_ERR_INVALID, "unknown constraint set type %d", (int)s->type);
    const char *name = type_names[s->type];
    if (!isfinite(s->weight) || s->weight < 0)
        return kiri_fail(err, KIRI_ERR_RANGE, "%s: weight %g must be finite and >= 0", name, s->weight);
    if (physics_set_type_has_range(s->type) &&
        (!isfinite(s->lo) || s->lo < 0 || isnan(s->hi) || s->hi < s->lo))
        return kiri_fail(err, KIRI_ERR_RANGE,
                         "%s: range [%g, %g] must have 0 <= min <= max (max may be inf)", name, s->lo,
                         s->hi);
    if (s->type == PHYSICS_SET_HANDLE) {
        const double *p = s->has_to ? s->to : s->move;
        if (!isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2]))
            return kiri_fail(err, KIRI_ERR_RANGE, "handle: %s must be finite", s->has_to ? "to" : "move");
    }
    return KIRI_OK;
}

/* What a type needs when its selection gives it nothing, for the message. */
static int fail_empty(const physics_set *s, const physics_selection *sel, size_t skipped,
                      kiri_error *err)
{
    const char *name = type_names[s->type];
    int derived_e = sel && !sel->e && sel->v, derived_f = sel && !sel->f && sel->v;
    switch (s->type) {
    case PHYSICS_SET_EDGE_STRAIN:
        return kiri_fail(err, KIRI_ERR_RANGE, "%s needs %s; the selection has none", name,
                         derived_e ? "edges with both ends selected" : "selected edges");
    case PHYSICS_SET_BENDING:
        return kiri_fail(err, KIRI_ERR_RANGE, "%s needs interior edges between two faces%s; the selection has none",
                         name, derived_e ? " with both ends selected" : "");
    case PHYSICS_SET_TRIANGLE_STRAIN:
    case PHYSICS_SET_AREA:
        if (skipped)
            return kiri_fail(err, KIRI_ERR_RANGE,
                             "%s needs faces of at most %d corners; the selection has only %zu larger ones",
                             name, PHYSICS_MAX_CORNERS, skipped);
        return kiri_fail(err, KIRI_ERR_RANGE, "%s needs %s; the selection has none", name,
                         derived_f ? "faces with every corner selected" : "selected faces");
    case PHYSICS_SET_RECTANGLE:
    case PHYSICS_SET_PARALLELOGRAM:
        return kiri_fail(err, KIRI_ERR_RANGE, "%s needs faces of four corners%s; the selection has none",
                         name, derived_f ? " with every corner selected" : "");
    default: return kiri_fail(err, KIRI_ERR_RANGE, "%s needs vertices; the selection has none", name);
    }
}

/* The plane: one term over its vertices, weight k / (n D^2), so its energy
 * is k times the mean squared distance to their plane in sheet sizes. Its
 * rows couple every pair of its vertices (a dense block of the matrix). */
static int add_plane(pd_solver *pd, const mesh *m, const physics_measures *rm, const physics_set *s,
                     const physics_selection *sel, int allow_empty, physics_set_built *out,
                     kiri_error *err)
{
    size_t n = 0;
    for (uint32_t v = 0; v < m->nv; v++)
        n += vertex_in(sel, v);
    if (n < 3) {
        if (allow_empty)
            return KIRI_OK;
        if (n == 0)
            return kiri_fail(err, KIRI_ERR_RANGE, "plane needs at least 3 vertices; the selection has none");
        return kiri_fail(err, KIRI_ERR_RANGE, "plane needs at least 3 vertices; the selection has %zu", n);
    }
    int *iv = kiri_malloc(n * sizeof *iv);
    out->verts = kiri_malloc(n * sizeof *out->verts);
    out->ids = kiri_malloc(sizeof *out->ids);
    out->scale = kiri_malloc(sizeof *out->scale);
    int rc = KIRI_OK;
    if (!iv || !out->verts || !out->ids || !out->scale) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory building a plane");
        goto out;
    }
    size_t k = 0;
    for (uint32_t v = 0; v < m->nv; v++)
        if (vertex_in(sel, v)) {
            out->verts[k] = v;
            iv[k++] = (int)v;
            out->area += rm->vertex[v];
        }
    out->nverts = n;
    double d2 = rm->size * rm->size;
    pd_id id = pd_add_plane(pd, iv, (int)n, s->weight / ((double)n * d2), err);
    if (id < 0) {
        rc = id;
        goto out;
    }
    out->ids[0] = id;
    out->scale[0] = 1 / ((double)n * d2);
    out->n = 1;
out:
    kiri_free(iv);
    return rc;
}

int physics_set_add_terms(pd_solver *pd, const mesh *m, const physics_measures *rm,
                          const physics_set *s, const physics_selection *sel, int allow_empty,
                          physics_set_built *out, kiri_error *err)
{
    memset(out, 0, sizeof *out);
    out->type = s->type;
    int rc = check_set(s, err);
    if (rc)
        return rc;
    if (s->type == PHYSICS_SET_FIXED || s->type == PHYSICS_SET_HANDLE)
        return kiri_fail(err, KIRI_ERR_INVALID, "%s sets are built from vertex lists", type_names[s->type]);
    if (s->type == PHYSICS_SET_PLANE) {
        rc = add_plane(pd, m, rm, s, sel, allow_empty, out, err);
    } else {
        adder a = {NULL, m, rm, s, sel, 0, 0, 0, NULL, NULL, err};
        if ((rc = pass(&a)))
            goto out;
        out->skipped = a.skipped;
        out->area = a.area;
        if (a.n == 0) {
            if (!allow_empty)
                rc = fail_empty(s, sel, a.skipped, err);
            goto out;
        }
        out->ids = a.ids = kiri_malloc(a.n * sizeof *a.ids);
        out->scale = a.scale = kiri_malloc(a.n * sizeof *a.scale);
        if (!a.ids || !a.scale) {
            rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory building %s", type_names[s->type]);
            goto out;
        }
        a.pd = pd;
        a.n = 0;
        rc = pass(&a);
        out->n = a.n;
    }
out:
    if (rc) {
        physics_set_built_free(out);
        out->type = s->type;
    }
    return rc;
}

/* The set's centroid: its vertices' start positions weighted by their
 * lumped rest areas (equally when the set has no area). */
static void centroid(const double *x, const uint32_t *verts, size_t n, const physics_measures *rm,
                     double area, double c[3])
{
    c[0] = c[1] = c[2] = 0;
    for (size_t k = 0; k < n; k++) {
        double w = area > 0 ? rm->vertex[verts[k]] / area : 1.0 / (double)n;
        for (int a = 0; a < 3; a++)
            c[a] += w * x[3 * (size_t)verts[k] + a];
    }
}

/* A handle's target: its start plus move, or plus to - centroid. */
static void target_of(const physics_set_built *b, size_t k, const double move[3], int has_to,
                      const double to[3], double t[3])
{
    for (int a = 0; a < 3; a++)
        t[a] = b->start[3 * k + a] + (has_to ? to[a] - b->centroid[a] : move[a]);
}

/* Closeness of a region held with total stiffness k: each vertex gets its
 * share of the set's lumped rest area (equal shares when the set has none:
 * lone vertices), over D^2, so that the energy k sum (A_v / A_set)
 * (|x - t| / D)^2 is the same at any resolution (physics.h). */
int physics_set_add_list(pd_solver *pd, const mesh *m, const physics_measures *rm,
                         const double *x, const physics_set *s, const uint32_t *verts, size_t n,
                         physics_set_built *out, kiri_error *err)
{
    memset(out, 0, sizeof *out);
    out->type = s->type;
    int rc = check_set(s, err);
    if (rc)
        return rc;
    if (s->type != PHYSICS_SET_FIXED && s->type != PHYSICS_SET_HANDLE)
        return kiri_fail(err, KIRI_ERR_INVALID, "a %s set is not built from a vertex list",
                         physics_set_type_name(s->type));
    for (size_t k = 0; k < n; k++)
        if (verts[k] >= m->nv)
            return kiri_fail(err, KIRI_ERR_INVALID, "%s vertex %u out of range", type_names[s->type],
                             verts[k]);
    if (n == 0)
        return KIRI_OK;
    out->ids = kiri_malloc(n * sizeof *out->ids);
    out->scale = kiri_malloc(n * sizeof *out->scale);
    out->verts = kiri_malloc(n * sizeof *out->verts);
    out->start = kiri_malloc(3 * n * sizeof *out->start);
    if (!out->ids || !out->scale || !out->verts || !out->start) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory building %s", type_names[s->type]);
        goto out;
    }
    memcpy(out->verts, verts, n * sizeof *verts);
    out->nverts = n;
    for (size_t k = 0; k < n; k++) {
        out->area += rm->vertex[verts[k]];
        memcpy(&out->start[3 * k], &x[3 * (size_t)verts[k]], 3 * sizeof *x);
    }
    centroid(x, verts, n, rm, out->area, out->centroid);
    double d2 = rm->size * rm->size;
    for (size_t k = 0; k < n; k++) {
        uint32_t v = verts[k];
        double share = out->area > 0 ? rm->vertex[v] / out->area : 1.0 / (double)n;
        double t[3];
        if (s->type == PHYSICS_SET_HANDLE)
            target_of(out, k, s->move, s->has_to, s->to, t);
        else
            memcpy(t, &out->start[3 * k], sizeof t);
        pd_id id = pd_add_closeness(pd, (int)v, s->weight * share / d2, t, err);
        if (id < 0) {
            rc = id;
            goto out;
        }
        out->ids[k] = id;
        out->scale[k] = share / d2;
        out->n = k + 1;
    }
out:
    if (rc) {
        physics_set_built_free(out);
        out->type = s->type;
    }
    return rc;
}

int physics_set_add(pd_solver *pd, const mesh *m, const physics_measures *rm, const double *x,
                    const physics_set *s, const physics_selection *sel, physics_set_built *out,
                    kiri_error *err)
{
    kiri_error_clear(err);
    memset(out, 0, sizeof *out);
    out->type = s->type;
    if (physics_check_mesh(m, err))
        return err ? err->status : KIRI_ERR_INVALID;
    if (pd_count(pd) != (int)m->nv)
        return kiri_fail(err, KIRI_ERR_INVALID, "%s: the solver has %d points, the mesh %zu vertices",
                         physics_set_type_name(s->type), pd_count(pd), m->nv);
    if (s->type != PHYSICS_SET_FIXED && s->type != PHYSICS_SET_HANDLE)
        return physics_set_add_terms(pd, m, rm, s, sel, 0, out, err);
    uint32_t *list = kiri_malloc(m->nv * sizeof *list);
    if (!list)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory building %s", physics_set_type_name(s->type));
    size_t n = 0;
    for (uint32_t v = 0; v < m->nv; v++)
        if (vertex_in(sel, v))
            list[n++] = v;
    int rc = n ? physics_set_add_list(pd, m, rm, x, s, list, n, out, err)
               : fail_empty(s, sel, 0, err);
    kiri_free(list);
    return rc;
}

/* ---- live changes ---- */

int physics_set_weight(pd_solver *pd, const physics_set_built *b, double weight, kiri_error *err)
{
    kiri_error_clear(err);
    if (!isfinite(weight) || weight < 0)
        return kiri_fail(err, KIRI_ERR_RANGE, "%s: weight %g must be finite and >= 0",
                         physics_set_type_name(b->type), weight);
    for (size_t i = 0; i < b->n; i++) {
        int rc = pd_set_weight(pd, b->ids[i], weight * b->scale[i], err);
        if (rc)
            return rc;
    }
    return KIRI_OK;
}

int physics_set_range(pd_solver *pd, const physics_set_built *b, double lo, double hi,
                      kiri_error *err)
{
    kiri_error_clear(err);
    const char *name = physics_set_type_name(b->type);
    if (!physics_set_type_has_range(b->type))
        return kiri_fail(err, KIRI_ERR_INVALID, "a %s set has no range", name);
    if (!isfinite(lo) || lo < 0 || isnan(hi) || hi < lo)
        return kiri_fail(err, KIRI_ERR_RANGE,
                         "%s: range [%g, %g] must have 0 <= min <= max (max may be inf)", name, lo, hi);
    for (size_t i = 0; i < b->n; i++) {
        int rc = pd_set_range(pd, b->ids[i], lo, hi, err);
        if (rc)
            return rc;
    }
    return KIRI_OK;
}

int physics_set_target(pd_solver *pd, const physics_set_built *b, const double move[3], int has_to,
                       const double to[3], kiri_error *err)
{
    kiri_error_clear(err);
    if (b->type != PHYSICS_SET_HANDLE)
        return kiri_fail(err, KIRI_ERR_INVALID, "a %s set has no target (only handles move)",
                         physics_set_type_name(b->type));
    const double *p = has_to ? to : move;
    if (!p || !isfinite(p[0]) || !isfinite(p[1]) || !isfinite(p[2]))
        return kiri_fail(err, KIRI_ERR_RANGE, "handle: %s must be finite", has_to ? "to" : "move");
    for (size_t k = 0; k < b->n; k++) {
        double t[3];
        target_of(b, k, move, has_to, to, t);
        int rc = pd_set_target(pd, b->ids[k], t, err);
        if (rc)
            return rc;
    }
    return KIRI_OK;
}

/* ---- materials as sets ---- */

void physics_material_sets(const physics_material *mat, physics_material_set out[], size_t *n)
{
    const struct {
        const char *name;
        physics_set_type type;
        double w, lo, hi;
        physics_where where;
    } all[PHYSICS_MAX_MATERIAL_SETS] = {
        {"stretch", PHYSICS_SET_EDGE_STRAIN, mat->edge_w, mat->edge_min, mat->edge_max, PHYSICS_ON_ALL},
        {"strain", PHYSICS_SET_TRIANGLE_STRAIN, mat->tri_w, mat->tri_min, mat->tri_max, PHYSICS_ON_ALL},
        {"area", PHYSICS_SET_AREA, mat->area_w, mat->area_min, mat->area_max, PHYSICS_ON_ALL},
        {"bend", PHYSICS_SET_BENDING, mat->bend_w, mat->bend_min, mat->bend_max, PHYSICS_ON_NOT_CREASE},
        {"crease", PHYSICS_SET_BENDING, mat->crease_w, mat->bend_min, mat->bend_max, PHYSICS_ON_CREASES},
        {"rectangle", PHYSICS_SET_RECTANGLE, mat->rect_w, 1, 1, PHYSICS_ON_ALL},
    };
    *n = 0;
    for (size_t k = 0; k < PHYSICS_MAX_MATERIAL_SETS; k++) {
        if (!(all[k].w > 0))
            continue;
        physics_material_set *o = &out[(*n)++];
        memset(o, 0, sizeof *o);
        o->name = all[k].name;
        o->set.type = all[k].type;
        o->set.weight = all[k].w;
        o->set.lo = all[k].lo;
        o->set.hi = all[k].hi;
        o->where = all[k].where;
    }
}
