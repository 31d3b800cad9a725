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

/* At most this many side / disc selectors of each kind in a scene. */
#define PHYSICS_MAX_SELECTORS 16

/* A set of vertices picked on the rest plane: a side of its bounding box
 * ("left", "right", "bottom" or "top", see physics_select_side), or, when
 * side is "", the disc of radius r around (u, v). Plain data, no pointers. */
typedef struct physics_selector {
    char side[8];
    double u, v, r;
} physics_selector;

/* Everything a solve of one sheet needs, as a command line or a scene file
 * describes it: which sheet, what it is made of, what holds and pulls it,
 * and how to solve. Plain data a loader fills field by field after
 * physics_scene_init.
 *
 * Ownership: mesh and material are borrowed (they must outlive every use of
 * the scene). fixed and handles are the scene's own: kiri_malloc'd arrays
 * that physics_scene_select fills (or a caller sets) and physics_scene_free
 * frees. Everything else is held by value. */
typedef struct physics_scene {
    const mesh *mesh;                 /* the sheet; compact (NULL after init) */
    const physics_material *material; /* default "paper" */
    physics_anchor anchor;            /* default {1e3, 1e2} */

    /* What to hold (fix_sel) and what to pull (handle_sel), as selectors... */
    physics_selector fix_sel[PHYSICS_MAX_SELECTORS], handle_sel[PHYSICS_MAX_SELECTORS];
    size_t n_fix_sel, n_handle_sel;
    /* ... and as the vertex sets they pick (physics_scene_select). */
    uint32_t *fixed, *handles;
    size_t n_fixed, n_handles;

    double pull[3];  /* every handle's target: its start position plus pull (default 0) */
    double gravity;  /* acceleration along -z (default 0: none) */
    double perturb;  /* lift the start shape by up to this, a fixed smooth ripple
                        (default 0), so a flat sheet can buckle out of its plane */

    pd_preset preset; /* tolerances (default PD_PRESET_NORMAL) */
    int max_iters;    /* > 0: at most this many iterations; 0 (default): the preset's */
    int accel;        /* pd_settings.accel: -1 (default) auto, 0 off, 1 on */

    int dynamic_steps;     /* 0 (default): one static solve; N: N time steps */
    double dt, damping;    /* dynamic mode's time step and damping (0.01, 0.02) */
} physics_scene;

/* The defaults above; no memory is allocated. */
void physics_scene_init(physics_scene *sc);

/* Free fixed and handles and set them to NULL (counts to 0); the rest of
 * the scene stays as it is. Accepts NULL. */
void physics_scene_free(physics_scene *sc);

/* Replace sc->fixed and sc->handles by the vertices of sc->mesh that the
 * fix and handle selectors pick, in selector order, each vertex once per set
 * (a side takes the vertices within 1e-9 (1 + mean rest edge length) of it).
 * On error sc->fixed and sc->handles are empty. */
int physics_scene_select(physics_scene *sc, kiri_error *err);

/* The solver settings the scene asks for (pd_settings_default, the preset,
 * then max_iters and accel). */
void physics_scene_settings(const physics_scene *sc, pd_settings *set);

/* A solver for the scene's sheet sc->mesh (which must be compact: vertex i of
 * the solver is vertex i of the mesh) with rest shape (rest u, rest v, 0) and
 * start positions mesh->x, with z raised by perturb * sin(1.3 u) cos(1.7 v)
 * when sc->perturb is not 0. Every fixed vertex
 * gets a closeness constraint to its start position, every handle one to its
 * start position plus sc->pull; gravity and the dynamic mode are set when the
 * scene asks for them. handle_ids, when not NULL, receives the n_handles
 * constraint ids so a caller can move the targets later; counts (may be
 * NULL) what was built. The mesh is not changed. Returns NULL on error (err
 * says why; a non-compact mesh is KIRI_ERR_INVALID). */
pd_solver *physics_build(const physics_scene *sc, pd_id *handle_ids, physics_counts *counts,
                         kiri_error *err);

/* The vertices on one side of the rest-plane bounding box: side is "left",
 * "right", "bottom" or "top" (rest u min / max, v min / max), within tol of
 * the extreme. *out is a new array (kiri_free), ascending. */
int physics_select_side(const mesh *m, const char *side, double tol, uint32_t **out, size_t *n,
                        kiri_error *err);

/* The vertices whose rest position lies within radius r of (u, v). */
int physics_select_disc(const mesh *m, double u, double v, double r, uint32_t **out, size_t *n,
                        kiri_error *err);

#endif
