/* physics.h - the bridge from a cut sheet to the solver: a material turns a
 * mesh's faces and edges into projective-dynamics constraints, plain arrays out. */
#ifndef KIRI_PHYSICS_H
#define KIRI_PHYSICS_H

#include "base/error.h"
#include "mesh/mesh.h"
#include "solver/solver.h"

#include <stddef.h>
#include <stdint.h>

/* What a sheet is made of: which constraints each face and edge gets, with
 * what weight and range (multiples of the rest measure). A weight of 0 leaves
 * that constraint type out entirely (it then costs nothing). */
typedef struct physics_material {
    const char *name;
    const char *summary;
    double edge_w, edge_min, edge_max;    /* edge strain on every edge */
    double tri_w, tri_min, tri_max;       /* triangle strain on every (fan) triangle */
    double area_w, area_min, area_max;    /* area on every (fan) triangle */
    double bend_w, bend_min, bend_max;    /* bending on every interior edge */
    double crease_w;                      /* bending weight on crease (fold) edges */
    double rect_w;                        /* rectangle on every quad face */
} physics_material;

/* The built-in materials ("paper", "cloth", "rubber", "shrink"). */
const physics_material *physics_materials(size_t *count);
const physics_material *physics_material_find(const char *name);

/* How strongly selected vertices hold (closeness weights). */
typedef struct physics_anchor {
    double fix_w;    /* fixed vertices: default 1e3 */
    double handle_w; /* handles: default 1e2 */
} physics_anchor;

/* What physics_build made, for reports and later live edits. */
typedef struct physics_counts {
    size_t edges, triangles, areas, bends, creases, rects, fixed, handles;
    size_t skipped; /* faces of more than 64 corners, left out */
} physics_counts;

/* A solver for m (which must be compact: vertex i of the solver is vertex i
 * of the mesh) with rest shape (rest u, rest v, 0) and current positions
 * m->x. fixed and handles (ascending or not, may be NULL) get closeness
 * constraints: fixed to their current positions, handles to their current
 * positions plus pull (NULL: no move). handle_ids, when not NULL, receives
 * the n_handles constraint ids so a caller can move the targets later.
 * Returns NULL on error (err says why; a non-compact mesh is
 * KIRI_ERR_INVALID). */
pd_solver *physics_build(const mesh *m, const physics_material *mat, const physics_anchor *anchor,
                         const uint32_t *fixed, size_t n_fixed, const uint32_t *handles,
                         size_t n_handles, const double pull[3], pd_id *handle_ids,
                         physics_counts *counts, kiri_error *err);

/* The vertices on one side of the rest-plane bounding box: side is "left",
 * "right", "bottom" or "top" (rest u min / max, v min / max), within tol of
 * the extreme. *out is a new array (kiri_free), ascending. */
int physics_select_side(const mesh *m, const char *side, double tol, uint32_t **out, size_t *n,
                        kiri_error *err);

/* The vertices whose rest position lies within radius r of (u, v). */
int physics_select_disc(const mesh *m, double u, double v, double r, uint32_t **out, size_t *n,
                        kiri_error *err);

#endif
