/* physics.c - materials, the command line's scene (selectors, settings) and
 * physics_build, which turns it into one solver through physics_sets.c. */
#include "physics/physics.h"

#include "base/alloc.h"
#include "physics/physics_int.h"
#include "physics/physics_sets.h"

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

double physics_sheet_size(const mesh *m)
{
    double lo[2], hi[2];
    mesh_rest_bbox(m, lo, hi);
    double d = hypot(hi[0] - lo[0], hi[1] - lo[1]);
    return d > 0 && isfinite(d) ? d : 1;
}

/* The material's sets (physics_material_sets) over the elements their
 * where names, counted into c. A set that finds nothing to act on (no quad
 * for the rectangle, no interior edge to bend) adds nothing. (A material
 * with a crease weight gets its crease hinges after the other hinges.) */
static int add_material(pd_solver *pd, const mesh *m, const physics_material *mat,
                        const physics_measures *rm, physics_counts *c, kiri_error *err)
{
    physics_material_set sets[PHYSICS_MAX_MATERIAL_SETS];
    size_t n;
    physics_material_sets(mat, sets, &n);
    unsigned char *emask = NULL;
    int rc = KIRI_OK;
    for (size_t k = 0; k < n && !rc; k++) {
        physics_selection sel = {NULL, NULL, NULL};
        if (sets[k].where != PHYSICS_ON_ALL) {
            if (!emask && !(emask = kiri_malloc(m->nh / 2 ? m->nh / 2 : 1))) {
                rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory building constraints");
                break;
            }
            physics_where_edges(m, sets[k].where, emask);
            sel.e = emask;
        }
        physics_set_built b;
        rc = physics_set_add_terms(pd, m, rm, &sets[k].set, &sel, 1, &b, err);
        if (!rc) {
            switch (b.type) {
            case PHYSICS_SET_EDGE_STRAIN: c->edges += b.n; break;
            case PHYSICS_SET_TRIANGLE_STRAIN: c->triangles += b.n; break;
            case PHYSICS_SET_AREA: c->areas += b.n; break;
            case PHYSICS_SET_BENDING:
                c->bends += b.n;
                if (sets[k].where == PHYSICS_ON_CREASES)
                    c->creases += b.n;
                break;
            case PHYSICS_SET_RECTANGLE: c->rects += b.n; break;
            default: break;
            }
        }
        physics_set_built_free(&b);
    }
    kiri_free(emask);
    return rc;
}

/* Closeness constraints: the fixed vertices to where they start, the
 * handles to there plus the pull (x: the start positions, unrippled), each
 * set held as a region (physics_set_add_list), in the scene's order. */
static int add_anchors(pd_solver *pd, const physics_scene *sc, const double *x,
                       const physics_measures *rm, pd_id *handle_ids, physics_counts *c,
                       kiri_error *err)
{
    size_t nv = sc->mesh->nv;
    for (size_t k = 0; k < sc->n_fixed; k++)
        if (sc->fixed[k] >= nv)
            return kiri_fail(err, KIRI_ERR_INVALID, "fixed vertex %u out of range", sc->fixed[k]);
    for (size_t k = 0; k < sc->n_handles; k++)
        if (sc->handles[k] >= nv)
            return kiri_fail(err, KIRI_ERR_INVALID, "handle vertex %u out of range", sc->handles[k]);
    physics_set fix = {PHYSICS_SET_FIXED, sc->anchor.fix_w, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    physics_set handle = {PHYSICS_SET_HANDLE, sc->anchor.handle_w, 1, 1,
                          {sc->pull[0], sc->pull[1], sc->pull[2]}, 0, {0, 0, 0}};
    physics_set_built b;
    int rc = physics_set_add_list(pd, sc->mesh, rm, x, &fix, sc->fixed, sc->n_fixed, &b, err);
    c->fixed += b.n;
    physics_set_built_free(&b);
    if (rc)
        return rc;
    rc = physics_set_add_list(pd, sc->mesh, rm, x, &handle, sc->handles, sc->n_handles, &b, err);
    if (!rc && handle_ids && b.n)
        memcpy(handle_ids, b.ids, b.n * sizeof *handle_ids);
    c->handles += b.n;
    physics_set_built_free(&b);
    return rc;
}

pd_solver *physics_build(const physics_scene *sc, pd_id *handle_ids, physics_counts *counts,
                         kiri_error *err)
{
    kiri_error_clear(err);
    const mesh *m = sc->mesh;
    physics_counts c;
    memset(&c, 0, sizeof c);
    pd_solver *pd = NULL;
    double *start = NULL;
    physics_measures rm = {0, NULL, NULL};
    if (physics_check_mesh(m, err) || physics_measures_init(&rm, m, err))
        return NULL;
    start = kiri_malloc(3 * m->nv * sizeof *start);
    if (!start) {
        kiri_fail(err, KIRI_ERR_NOMEM, "out of memory building constraints");
        goto out;
    }
    physics_start_shape(m, sc->perturb, start);
    pd = physics_solver_new(m, start, err);
    if (!pd)
        goto out;
    for (uint32_t f = 0; f < m->nf; f++)
        c.skipped += mesh_face_degree(m, f) > PHYSICS_MAX_CORNERS;
    if (add_material(pd, m, sc->material, &rm, &c, err) ||
        add_anchors(pd, sc, m->x, &rm, handle_ids, &c, err))
        goto fail;
    if (sc->gravity != 0 || sc->dynamic_steps > 0) {
        const double g[3] = {0, 0, -sc->gravity};
        if (physics_add_masses(pd, m, &rm, g, err))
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
    kiri_free(start);
    physics_measures_free(&rm);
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
