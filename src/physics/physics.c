/* physics.c - materials and the mesh-to-constraints bridge: the one file that
 * knows both the halfedge mesh and the solver's plain-array interface. */
#include "physics/physics.h"

#include "base/alloc.h"

#include <math.h>
#include <string.h>

/* Weights are relative: each constraint's rows are already scaled by the
 * square root of its rest measure (ShapeOp's formulation), so a material is a
 * balance between stretch, shear and bending. Paper barely stretches and
 * bends easily; cloth stretches a little and has almost no bending
 * stiffness; rubber stretches a lot but keeps its area; a shrinking sheet
 * wants 70% of its rest size (heat-shrink film, a drying pastry). */
static const physics_material materials[] = {
    {"paper", "inextensible, bends easily, faces stay rigid", 10, 1, 1, 10, 1, 1, 0, 1, 1,
     0.05, 1, 1, 0.0, 0},
    {"cloth", "stretches up to 5%, no shear limit, floppy", 0, 1, 1, 1, 0.95, 1.05, 0, 1, 1,
     0.001, 1, 1, 0.0, 0},
    {"rubber", "stretches 0.5x to 2x, keeps its area, resists bending", 0, 1, 1, 1, 0.5, 2.0, 1,
     0.9, 1.1, 0.05, 1, 1, 0.0, 0},
    {"shrink", "wants 70% of its rest size in every direction", 0, 1, 1, 1, 0.7, 0.7, 0, 1, 1,
     0.01, 1, 1, 0.0, 0},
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
    sc->anchor.fix_w = 1e3;
    sc->anchor.handle_w = 1e2;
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

/* Append the vertices one selector picks to list[*n], skipping those mark
 * already holds (mark keeps the list a set). */
static int select_one(const mesh *m, const physics_selector *sel, double tol, unsigned char *mark,
                      uint32_t *list, size_t *n, kiri_error *err)
{
    uint32_t *pick;
    size_t np;
    int rc = sel->side[0] ? physics_select_side(m, sel->side, tol, &pick, &np, err)
                          : physics_select_disc(m, sel->u, sel->v, sel->r, &pick, &np, err);
    if (rc)
        return rc;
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
    double tol = 1e-9 * (1 + mesh_mean_edge_rest_length(m));
    for (size_t s = 0; s < sc->n_fix_sel && !rc; s++)
        rc = select_one(m, &sc->fix_sel[s], tol, mark, sc->fixed, &sc->n_fixed, err);
    for (size_t s = 0; s < sc->n_handle_sel && !rc; s++)
        rc = select_one(m, &sc->handle_sel[s], tol, mark + m->nv, sc->handles, &sc->n_handles, err);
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
    if (!mesh_is_compact(m)) {
        kiri_fail(err, KIRI_ERR_INVALID, "physics needs a compact mesh (call mesh_compact first)");
        return NULL;
    }
    if (m->nv == 0 || m->nv > (size_t)INT32_MAX) {
        kiri_fail(err, KIRI_ERR_INVALID, "physics needs 1 to %d vertices, got %zu", INT32_MAX, m->nv);
        return NULL;
    }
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

/* The material's constraints on every edge: strain, and bending (or the
 * crease weight) across each interior edge. */
static int add_edges(pd_solver *pd, const mesh *m, const physics_material *mat, physics_counts *c,
                     kiri_error *err)
{
    for (uint32_t e = 0; e < m->nh / 2; e++) {
        int i = (int)m->he_to[2 * e + 1], j = (int)m->he_to[2 * e];
        if (mat->edge_w > 0)
            ADD(pd_add_edge_strain(pd, i, j, mat->edge_w, mat->edge_min, mat->edge_max, err), c->edges);
        /* Bending across an interior edge between two faces. For polygons the
         * opposite corners are those next to the edge, as ShapeOp takes them
         * for triangles. */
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
 * triangle, the rectangle on each quad. */
static int add_faces(pd_solver *pd, const mesh *m, const physics_material *mat, physics_counts *c,
                     kiri_error *err)
{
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
                ADD(pd_add_triangle_strain(pd, a, b, d, mat->tri_w, mat->tri_min, mat->tri_max, err),
                    c->triangles);
            if (mat->area_w > 0)
                ADD(pd_add_area(pd, a, b, d, mat->area_w, mat->area_min, mat->area_max, err), c->areas);
        }
        if (deg == 4 && mat->rect_w > 0)
            ADD(pd_add_rectangle(pd, corner, mat->rect_w, err), c->rects);
    }
    return KIRI_OK;
}

/* Closeness constraints: the fixed vertices to where they start, the
 * handles to there plus the pull. */
static int add_anchors(pd_solver *pd, const physics_scene *sc, const double *x, pd_id *handle_ids,
                       physics_counts *c, kiri_error *err)
{
    size_t nv = sc->mesh->nv;
    for (size_t k = 0; k < sc->n_fixed; k++) {
        uint32_t v = sc->fixed[k];
        if (v >= nv)
            return kiri_fail(err, KIRI_ERR_INVALID, "fixed vertex %u out of range", v);
        ADD(pd_add_closeness(pd, (int)v, sc->anchor.fix_w, &x[3 * (size_t)v], err), c->fixed);
    }
    for (size_t k = 0; k < sc->n_handles; k++) {
        uint32_t v = sc->handles[k];
        if (v >= nv)
            return kiri_fail(err, KIRI_ERR_INVALID, "handle vertex %u out of range", v);
        double t[3];
        for (int a = 0; a < 3; a++)
            t[a] = x[3 * (size_t)v + a] + sc->pull[a];
        pd_id id = pd_add_closeness(pd, (int)v, sc->anchor.handle_w, t, err);
        if (id < 0)
            return id;
        if (handle_ids)
            handle_ids[k] = id;
        c->handles++;
    }
    return KIRI_OK;
}

#undef ADD

pd_solver *physics_build(const physics_scene *sc, pd_id *handle_ids, physics_counts *counts,
                         kiri_error *err)
{
    kiri_error_clear(err);
    const mesh *m = sc->mesh;
    physics_counts c;
    memset(&c, 0, sizeof c);
    pd_solver *pd = NULL;
    double *lifted = NULL;
    const double *x = m->x;
    /* A flat sheet pulled in its plane stays in it by symmetry; a small
     * smooth ripple lets it find the out-of-plane shape real paper takes.
     * The ripple is in the start positions (and so in the anchors' targets),
     * never in the caller's mesh. */
    if (sc->perturb != 0 && mesh_is_compact(m) && m->nv > 0) {
        lifted = kiri_malloc(3 * m->nv * sizeof *lifted);
        if (!lifted) {
            kiri_fail(err, KIRI_ERR_NOMEM, "out of memory building constraints");
            return NULL;
        }
        memcpy(lifted, m->x, 3 * m->nv * sizeof *lifted);
        for (size_t v = 0; v < m->nv; v++)
            lifted[3 * v + 2] += sc->perturb * sin(1.3 * m->rest[2 * v]) * cos(1.7 * m->rest[2 * v + 1]);
        x = lifted;
    }
    pd = build_solver(m, x, err);
    if (!pd)
        goto out;
    if (add_edges(pd, m, sc->material, &c, err) || add_faces(pd, m, sc->material, &c, err) ||
        add_anchors(pd, sc, x, handle_ids, &c, err))
        goto fail;
    if (sc->gravity != 0) {
        const double g[3] = {0, 0, -sc->gravity};
        if (pd_set_gravity(pd, g, err))
            goto fail;
    }
    if (sc->dynamic_steps > 0 && pd_set_mode(pd, PD_DYNAMIC, sc->dt, sc->damping, err))
        goto fail;
    if (counts)
        *counts = c;
    goto out;
fail:
    pd_free(&pd);
out:
    kiri_free(lifted);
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
