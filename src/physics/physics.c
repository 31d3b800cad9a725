/* physics.c - materials and the mesh-to-constraints bridge: the one file that
 * knows both the halfedge mesh and the solver's plain-array interface. */
#include "physics/physics.h"

#include "base/alloc.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* The materials. Weights are the k of physics.h's rule (energy
 * k (A / D^2) r^2 per term): a sheet of area D^2 / 2 stretched by 1% costs
 * about k * 5e-5, and a handle (PHYSICS_HANDLE_W = 1e2) that falls short by
 * 1% of D costs 1e-2. So paper (1e4 on edges and triangles) gives way to a
 * handle only by a fraction of a percent: a pull the cut does not allow is
 * resisted and the handle falls short. Bending is weak (3e-3, some 3e-7 of
 * stretching: (t / D)^2 / 12 for a sheet 1/500 of its size thick), so paper
 * twists and folds out of plane instead of stretching (the net garland
 * buckles to a fifth of its flat energy, its edges within 1%). Cloth holds its 5% stretch limit with the
 * same stiffness outside it and is free inside it; rubber is free to stretch
 * from 0.5x to 2x but holds its area to +-10% with 1e4; shrink wants 70%.
 *
 * What stiffness costs: the stiffer a material against its loads, the more
 * iterations projective dynamics needs, and a buckling sheet (a slow, soft
 * mode) needs many: the net garland runs to the normal preset's 1000
 * iterations. On examples/rotating-squares.sh (paper, 40 x 40) --preset
 * draft takes 12 iterations and normal 29, both with every edge within 0.6%
 * of rest and the handle 96% short of its target (the squares' one-cell
 * hinges cannot turn without stretching); exact takes some 49000, and there
 * the default ripple grows into a buckled sheet (z +-1.5) of 2% less energy
 * whose handle gets 8% further: a mode so slow that the normal tolerances
 * stop before it moves. Pick exact when buckling matters. */
static const physics_material materials[] = {
    {"paper", "inextensible, bends easily, faces stay rigid", 1e4, 1, 1, 1e4, 1, 1, 0, 1, 1,
     3e-3, 1, 1, 0.0, 0},
    {"cloth", "stretches up to 5%, no shear limit, floppy", 0, 1, 1, 1e4, 0.95, 1.05, 0, 1, 1,
     1e-3, 1, 1, 0.0, 0},
    {"rubber", "stretches 0.5x to 2x, keeps its area, resists bending", 0, 1, 1, 1e2, 0.5, 2.0,
     1e4, 0.9, 1.1, 1e-1, 1, 1, 0.0, 0},
    {"shrink", "wants 70% of its rest size in every direction", 0, 1, 1, 1e2, 0.7, 0.7, 0, 1, 1,
     1e-2, 1, 1, 0.0, 0},
};

const physics_material *physics_materials(size_t *count)
{
    *count = sizeof materials / sizeof materials[0];
    return materials;
}

const physics_material *physics_material_find(const char *name)
{
    for (size_t i = 0; i < sizeof materials / sizeof materials[0]; i++)
        if (!strcmp(materials[i].name, name))
            return &materials[i];
    return NULL;
}

void physics_scene_init(physics_scene *sc)
{
    memset(sc, 0, sizeof *sc);
    sc->material = physics_material_find("paper");
    sc->anchor.fix_w = PHYSICS_FIX_W;
    sc->anchor.handle_w = PHYSICS_HANDLE_W;
    sc->perturb = PHYSICS_PERTURB;
    sc->preset = PD_PRESET_NORMAL;
    sc->accel = -1;
    sc->dt = 0.01;
    sc->damping = 0.02;
}

void physics_scene_free(physics_scene *sc)
{
    if (!sc)
        return;
    kiri_free(sc->fixed);
    kiri_free(sc->handles);
    sc->fixed = sc->handles = NULL;
    sc->n_fixed = sc->n_handles = 0;
}

/* What a selector is, for messages: its label, or a description. */
static void selector_name(const physics_selector *sel, int fix, char *buf, size_t size)
{
    if (sel->label[0])
        snprintf(buf, size, "%s", sel->label);
    else if (sel->side[0])
        snprintf(buf, size, "the %s side '%s'", fix ? "fixed" : "handle", sel->side);
    else
        snprintf(buf, size, "the %s disc of radius %g around (%g, %g)", fix ? "fixed" : "handle",
                 sel->r, sel->u, sel->v);
}

/* Append the vertices one selector picks to list[*n], skipping those mark
 * already holds (mark keeps the list a set). A selector that picks no
 * vertex at all is an error: it names the selector and the rest plane. */
static int select_one(const mesh *m, const physics_selector *sel, int fix, double tol,
                      unsigned char *mark, uint32_t *list, size_t *n, kiri_error *err)
{
    uint32_t *pick;
    size_t np;
    int rc = sel->side[0] ? physics_select_side(m, sel->side, tol, &pick, &np, err)
                          : physics_select_disc(m, sel->u, sel->v, sel->r, &pick, &np, err);
    if (rc)
        return rc;
    if (np == 0) {
        kiri_free(pick);
        char name[160];
        double lo[2], hi[2];
        selector_name(sel, fix, name, sizeof name);
        mesh_rest_bbox(m, lo, hi);
        return kiri_fail(err, KIRI_ERR_RANGE,
                         "%s selects no vertex (the sheet's rest plane spans [%g, %g] x [%g, %g])",
                         name, lo[0], hi[0], lo[1], hi[1]);
    }
    for (size_t k = 0; k < np; k++)
        if (!mark[pick[k]]) {
            mark[pick[k]] = 1;
            list[(*n)++] = pick[k];
        }
    kiri_free(pick);
    return KIRI_OK;
}

int physics_scene_select(physics_scene *sc, kiri_error *err)
{
    kiri_error_clear(err);
    physics_scene_free(sc);
    const mesh *m = sc->mesh;
    if (!m || m->nv == 0)
        return kiri_fail(err, KIRI_ERR_INVALID, "selecting vertices needs a mesh with vertices");
    int rc = KIRI_OK;
    /* One mark per vertex and set: a vertex may be both fixed and a handle. */
    unsigned char *mark = kiri_calloc(m->nv, 2);
    sc->fixed = kiri_malloc(m->nv * sizeof *sc->fixed);
    sc->handles = kiri_malloc(m->nv * sizeof *sc->handles);
    if (!mark || !sc->fixed || !sc->handles) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory");
        goto out;
    }
    double tol = PHYSICS_SIDE_TOL * physics_sheet_size(m);
    for (size_t s = 0; s < sc->n_fix_sel && !rc; s++)
        rc = select_one(m, &sc->fix_sel[s], 1, tol, mark, sc->fixed, &sc->n_fixed, err);
    for (size_t s = 0; s < sc->n_handle_sel && !rc; s++)
        rc = select_one(m, &sc->handle_sel[s], 0, tol, mark + m->nv, sc->handles, &sc->n_handles,
                        err);
out:
    kiri_free(mark);
    if (rc)
        physics_scene_free(sc);
    return rc;
}

void physics_scene_settings(const physics_scene *sc, pd_settings *set)
{
    pd_settings_default(set);
    pd_settings_preset(set, sc->preset);
    if (sc->max_iters > 0)
        set->max_iters = sc->max_iters;
    set->accel = sc->accel;
}

/* Add one constraint and count it; a negative id is the solver's error
 * status (err holds its message), which the adding function returns. */
#define ADD(call, counter)                                                                         \
    do {                                                                                           \
        pd_id id_ = (call);                                                                        \
        if (id_ < 0)                                                                               \
            return id_;                                                                            \
        counter++;                                                                                 \
    } while (0)

/* A new solver for m's rest plane (z = 0), started at x. */
static pd_solver *build_solver(const mesh *m, const double *x, kiri_error *err)
{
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

/* The rest measures the weights stand for (physics.h, "Weights"): the
 * sheet's size D, each vertex's lumped rest area and each edge's share of
 * rest area (a face's area split evenly among its corners, and among its
 * edges). */
typedef struct rest_measures {
    double size;    /* D: the rest bounding box's diagonal (1 for a point) */
    double *vertex; /* nv lumped areas */
    double *edge;   /* nh / 2 areas */
} rest_measures;

static void measures_free(rest_measures *rm)
{
    kiri_free(rm->vertex);
    kiri_free(rm->edge);
    rm->vertex = rm->edge = NULL;
}

static int measures_init(rest_measures *rm, const mesh *m, kiri_error *err)
{
    rm->size = physics_sheet_size(m);
    rm->vertex = kiri_calloc(m->nv, sizeof *rm->vertex);
    rm->edge = kiri_calloc(m->nh / 2 ? m->nh / 2 : 1, sizeof *rm->edge);
    if (!rm->vertex || !rm->edge) {
        measures_free(rm);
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

double physics_sheet_size(const mesh *m)
{
    double lo[2], hi[2];
    mesh_rest_bbox(m, lo, hi);
    double d = hypot(hi[0] - lo[0], hi[1] - lo[1]);
    return d > 0 && isfinite(d) ? d : 1;
}

/* The material's constraints on every edge: strain, and bending (or the
 * crease weight) across each interior edge. An edge's strain weight is
 * k A_e / (D^2 L): the solver's row is sqrt(w / L), so its energy is
 * k (A_e / D^2) (l / L - 1)^2 (physics.h). */
static int add_edges(pd_solver *pd, const mesh *m, const physics_material *mat,
                     const rest_measures *rm, physics_counts *c, kiri_error *err)
{
    double d2 = rm->size * rm->size;
    for (uint32_t e = 0; e < m->nh / 2; e++) {
        int i = (int)m->he_to[2 * e + 1], j = (int)m->he_to[2 * e];
        if (mat->edge_w > 0) {
            const double *a = &m->rest[2 * (size_t)i], *b = &m->rest[2 * (size_t)j];
            double len = fmax(hypot(a[0] - b[0], a[1] - b[1]), 1e-300);
            double w = mat->edge_w * rm->edge[e] / (d2 * len);
            ADD(pd_add_edge_strain(pd, i, j, isfinite(w) ? w : 0, mat->edge_min, mat->edge_max, err),
                c->edges);
        }
        /* Bending across an interior edge between two faces. For polygons the
         * opposite corners are those next to the edge, as ShapeOp takes them
         * for triangles. The solver's bending rows already carry
         * 3 / (A0 + A1), which makes their energy k (A / D^2) (kappa D)^2:
         * the weight is the material's as it stands. */
        uint32_t h = 2 * e, o = h ^ 1u;
        int crease = (m->eflags[e] & MESH_EF_CREASE) != 0;
        double bw = crease ? mat->crease_w : mat->bend_w;
        if (bw > 0 && m->he_face[h] != MESH_NONE && m->he_face[o] != MESH_NONE) {
            int k = (int)m->he_to[m->he_next[h]], l = (int)m->he_to[m->he_next[o]];
            if (k != l) {
                ADD(pd_add_bending(pd, i, j, k, l, bw, mat->bend_min, mat->bend_max, err), c->bends);
                if (crease)
                    c->creases++;
            }
        }
    }
    return KIRI_OK;
}

/* The material's constraints on every face: strain and area on each fan
 * triangle, the rectangle on each quad. The solver's strain and area rows
 * carry the triangle's rest area, so their weight is k / D^2. */
static int add_faces(pd_solver *pd, const mesh *m, const physics_material *mat,
                     const rest_measures *rm, physics_counts *c, kiri_error *err)
{
    double d2 = rm->size * rm->size;
    for (uint32_t f = 0; f < m->nf; f++) {
        int corner[64];
        size_t deg = 0;
        MESH_FOR_FACE_HE(m, f, h)
        {
            if (deg < 64)
                corner[deg] = (int)m->he_to[m->he_prev[h]];
            deg++;
        }
        /* Degenerate rest triangles are the solver's to disable (relative to
         * the sheet's size); only faces too large to fan here are skipped. */
        if (deg > 64) {
            c->skipped++;
            continue;
        }
        /* Fan triangles from the first corner. */
        for (size_t t = 1; t + 1 < deg; t++) {
            int a = corner[0], b = corner[t], d = corner[t + 1];
            if (mat->tri_w > 0)
                ADD(pd_add_triangle_strain(pd, a, b, d, mat->tri_w / d2, mat->tri_min, mat->tri_max,
                                           err),
                    c->triangles);
            if (mat->area_w > 0)
                ADD(pd_add_area(pd, a, b, d, mat->area_w / d2, mat->area_min, mat->area_max, err),
                    c->areas);
        }
        /* The rectangle's rows are plain positions (length^2 per unit
         * weight): k A_f / (D^2 A_f) = k / D^2 makes it an area term too. */
        if (deg == 4 && mat->rect_w > 0)
            ADD(pd_add_rectangle(pd, corner, mat->rect_w / d2, err), c->rects);
    }
    return KIRI_OK;
}

/* The closeness weights of one vertex set held with total stiffness k: each
 * vertex's share of the set's lumped area, over D^2 (physics.h); equal
 * shares when the set has no area (lone vertices). */
static double set_area(const uint32_t *set, size_t n, const rest_measures *rm)
{
    double a = 0;
    for (size_t k = 0; k < n; k++)
        a += rm->vertex[set[k]];
    return a;
}

static double closeness_weight(double k, uint32_t v, size_t n, double area, const rest_measures *rm)
{
    double share = area > 0 ? rm->vertex[v] / area : 1.0 / (double)n;
    return k * share / (rm->size * rm->size);
}

/* Closeness constraints: the fixed vertices to where they start, the
 * handles to there plus the pull (x: the start positions, unrippled). */
static int add_anchors(pd_solver *pd, const physics_scene *sc, const double *x,
                       const rest_measures *rm, pd_id *handle_ids, physics_counts *c,
                       kiri_error *err)
{
    size_t nv = sc->mesh->nv;
    for (size_t k = 0; k < sc->n_fixed; k++)
        if (sc->fixed[k] >= nv)
            return kiri_fail(err, KIRI_ERR_INVALID, "fixed vertex %u out of range", sc->fixed[k]);
    for (size_t k = 0; k < sc->n_handles; k++)
        if (sc->handles[k] >= nv)
            return kiri_fail(err, KIRI_ERR_INVALID, "handle vertex %u out of range", sc->handles[k]);
    double fa = set_area(sc->fixed, sc->n_fixed, rm), ha = set_area(sc->handles, sc->n_handles, rm);
    for (size_t k = 0; k < sc->n_fixed; k++) {
        uint32_t v = sc->fixed[k];
        double w = closeness_weight(sc->anchor.fix_w, v, sc->n_fixed, fa, rm);
        ADD(pd_add_closeness(pd, (int)v, w, &x[3 * (size_t)v], err), c->fixed);
    }
    for (size_t k = 0; k < sc->n_handles; k++) {
        uint32_t v = sc->handles[k];
        double t[3];
        for (int a = 0; a < 3; a++)
            t[a] = x[3 * (size_t)v + a] + sc->pull[a];
        double w = closeness_weight(sc->anchor.handle_w, v, sc->n_handles, ha, rm);
        pd_id id = pd_add_closeness(pd, (int)v, w, t, err);
        if (id < 0)
            return id;
        if (handle_ids)
            handle_ids[k] = id;
        c->handles++;
    }
    return KIRI_OK;
}

#undef ADD

/* Gravity and masses: area density over D^4, gravity times D (physics.h),
 * on the fan triangles of the faces. */
static int add_masses(pd_solver *pd, const mesh *m, const physics_scene *sc, const rest_measures *rm,
                      kiri_error *err)
{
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
    if (!rc && sc->gravity != 0) {
        const double g[3] = {0, 0, -sc->gravity * d};
        rc = pd_set_gravity(pd, g, err);
    }
    return rc;
}

/* Is the start shape flat (one z for every vertex)? */
static int start_is_flat(const mesh *m)
{
    for (size_t v = 1; v < m->nv; v++)
        if (m->x[3 * v + 2] != m->x[2])
            return 0;
    return 1;
}

pd_solver *physics_build(const physics_scene *sc, pd_id *handle_ids, physics_counts *counts,
                         kiri_error *err)
{
    kiri_error_clear(err);
    const mesh *m = sc->mesh;
    physics_counts c;
    memset(&c, 0, sizeof c);
    pd_solver *pd = NULL;
    double *lifted = NULL;
    rest_measures rm = {0, NULL, NULL};
    if (!mesh_is_compact(m)) {
        kiri_fail(err, KIRI_ERR_INVALID, "physics needs a compact mesh (call mesh_compact first)");
        return NULL;
    }
    if (m->nv == 0 || m->nv > (size_t)INT32_MAX) {
        kiri_fail(err, KIRI_ERR_INVALID, "physics needs 1 to %d vertices, got %zu", INT32_MAX, m->nv);
        return NULL;
    }
    if (measures_init(&rm, m, err))
        return NULL;
    const double *x = m->x;
    /* A flat sheet pulled in its plane stays in it by symmetry; a small
     * smooth ripple of the start shape lets it find the out-of-plane shape
     * real paper takes. The ripple is relative to the sheet (amplitude
     * perturb D, a few waves across it), only in the start positions (the
     * anchors hold to the unrippled ones), never in the caller's mesh. */
    if (sc->perturb != 0 && start_is_flat(m)) {
        lifted = kiri_malloc(3 * m->nv * sizeof *lifted);
        if (!lifted) {
            kiri_fail(err, KIRI_ERR_NOMEM, "out of memory building constraints");
            goto out;
        }
        double lo[2], hi[2];
        mesh_rest_bbox(m, lo, hi);
        memcpy(lifted, m->x, 3 * m->nv * sizeof *lifted);
        for (size_t v = 0; v < m->nv; v++) {
            double u = (m->rest[2 * v] - lo[0]) / rm.size, w = (m->rest[2 * v + 1] - lo[1]) / rm.size;
            lifted[3 * v + 2] += sc->perturb * rm.size * sin(13.0 * u + 0.5) * cos(17.0 * w + 0.3);
        }
    }
    pd = build_solver(m, lifted ? lifted : x, err);
    if (!pd)
        goto out;
    if (add_edges(pd, m, sc->material, &rm, &c, err) || add_faces(pd, m, sc->material, &rm, &c, err) ||
        add_anchors(pd, sc, x, &rm, handle_ids, &c, err))
        goto fail;
    if ((sc->gravity != 0 || sc->dynamic_steps > 0) && add_masses(pd, m, sc, &rm, err))
        goto fail;
    if (sc->dynamic_steps > 0 && pd_set_mode(pd, PD_DYNAMIC, sc->dt, sc->damping, err))
        goto fail;
    if (counts)
        *counts = c;
    goto out;
fail:
    pd_free(&pd);
out:
    kiri_free(lifted);
    measures_free(&rm);
    return pd;
}

int physics_select_side(const mesh *m, const char *side, double tol, uint32_t **out, size_t *n,
                        kiri_error *err)
{
    int axis, take_max;
    kiri_error_clear(err);
    *out = NULL;
    *n = 0;
    if (!strcmp(side, "left"))
        axis = 0, take_max = 0;
    else if (!strcmp(side, "right"))
        axis = 0, take_max = 1;
    else if (!strcmp(side, "bottom"))
        axis = 1, take_max = 0;
    else if (!strcmp(side, "top"))
        axis = 1, take_max = 1;
    else
        return kiri_fail(err, KIRI_ERR_INVALID, "unknown side '%s' (left, right, bottom or top)", side);
    double lo[2], hi[2];
    mesh_rest_bbox(m, lo, hi);
    double edge = take_max ? hi[axis] : lo[axis];
    uint32_t *sel = kiri_malloc((m->nv ? m->nv : 1) * sizeof *sel);
    if (!sel)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory selecting a side");
    size_t k = 0;
    for (uint32_t v = 0; v < m->nv; v++)
        if (!mesh_vertex_deleted(m, v) && fabs(m->rest[2 * (size_t)v + axis] - edge) <= tol)
            sel[k++] = v;
    *out = sel;
    *n = k;
    return KIRI_OK;
}

int physics_select_disc(const mesh *m, double u, double v, double r, uint32_t **out, size_t *n,
                        kiri_error *err)
{
    kiri_error_clear(err);
    *out = NULL;
    *n = 0;
    if (!(r >= 0) || !isfinite(u) || !isfinite(v) || !isfinite(r))
        return kiri_fail(err, KIRI_ERR_INVALID, "a disc needs a finite centre and radius >= 0");
    uint32_t *sel = kiri_malloc((m->nv ? m->nv : 1) * sizeof *sel);
    if (!sel)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory selecting a disc");
    size_t k = 0;
    for (uint32_t w = 0; w < m->nv; w++)
        if (!mesh_vertex_deleted(m, w) &&
            hypot(m->rest[2 * (size_t)w] - u, m->rest[2 * (size_t)w + 1] - v) <= r)
            sel[k++] = w;
    *out = sel;
    *n = k;
    return KIRI_OK;
}
