/* physics.h - the bridge from a cut sheet to the solver: a material turns a
 * mesh's faces and edges into projective-dynamics constraints, plain arrays out. */
#ifndef KIRI_PHYSICS_H
#define KIRI_PHYSICS_H

#include "base/error.h"
#include "mesh/mesh.h"
#include "solver/solver.h"

#include <stddef.h>
#include <stdint.h>

/* Weights. Every term is weighted by the rest measure it stands for, and
 * every length is measured in units of the sheet's size D (the diagonal of
 * its rest bounding box, physics_sheet_size), so that a term's energy is
 *
 *     k * (A / D^2) * r^2
 *
 * with k the material's or anchor's weight, A the rest area the term stands
 * for and r a dimensionless residual:
 *   edge strain      A = the edge's share of its faces' rest area (each face
 *                    splits its area evenly among its edges), r = l/L - clamp;
 *   triangle strain, area
 *                    A = the fan triangle's rest area, r = the deformation
 *                    gradient's (or area ratio's) distance to its range;
 *   bending          A = the hinge's rest area, r = kappa D (the solver's rows
 *                    already carry 3 / (A0 + A1), so the weight is k itself);
 *   rectangle        A = the quad's rest area, r = its corners' distance to
 *                    the nearest rectangle over the quad's size;
 *   fix, handle      a selection is a region held or pulled with total
 *                    stiffness k: each vertex gets k * (its lumped rest area /
 *                    the set's) * (|x - target| / D)^2 (lumped area: each face
 *                    splits its area evenly among its corners);
 *   mass, gravity    area density: m_v = A_v / D^4 and gravity G acts as
 *                    G * D per unit mass, so a load's energy is
 *                    -2 G (A_v / D^2) (z / D) and inertia in dynamic mode
 *                    (A_v / D^2) (|x - s| / D)^2 / h^2.
 * Why: the sums of k A r^2 over a finer mesh converge to the same integrals
 * (the same scene at 40 x 40 and 300 x 300 over the same size gives the same
 * shape, up to discretisation error), and with r and A / D^2 dimensionless the
 * energy is the same number in any unit (a scene scaled by 1e-3 or 1e3, pull
 * alike, gives the same shape up to the scale). A handle's pull is thus
 * resisted by the material in proportion to how much of the sheet must
 * stretch, not by how many vertices the handle has. Tolerances follow the
 * same rule: a side takes the vertices within PHYSICS_SIDE_TOL * D of it,
 * and the perturbation ripple is perturb * D high. */

/* The defaults: fixed regions hold with total stiffness PHYSICS_FIX_W,
 * handles pull with PHYSICS_HANDLE_W (in the units of the material weights,
 * whose sheet of area D^2 / 2 stretched by 1% in one direction has energy
 * about k / 2 * 1e-4), and a flat start is lifted by a ripple of
 * PHYSICS_PERTURB * D. */
#define PHYSICS_FIX_W 1e6
#define PHYSICS_HANDLE_W 1e2
#define PHYSICS_PERTURB 1e-4
#define PHYSICS_SIDE_TOL 1e-9

/* What a sheet is made of: which constraints each face and edge gets, with
 * what weight and range (multiples of the rest measure). A weight of 0 leaves
 * that constraint type out entirely (it then costs nothing). Weights are the
 * k of the rule above.
 *
 * A material is a handful of named constraint sets (physics_material_sets in
 * physics_sets.h), the names a scene file overrides one of them by:
 *   stretch    edge-strain on every edge          (edge_w, edge_min..edge_max)
 *   strain     triangle-strain on every fan triangle (tri_w, tri_min..tri_max)
 *   area       area on every fan triangle         (area_w, area_min..area_max)
 *   bend       bending on every interior edge but the creases
 *                                                 (bend_w, bend_min..bend_max)
 *   crease     bending on the crease (fold) edges (crease_w, bend_min..bend_max)
 *   rectangle  rectangle on every quad face       (rect_w)
 * A set whose weight is 0 is not part of the material. */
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

/* How strongly selected regions hold (the total stiffness k of each set's
 * closeness terms, spread over its vertices by lumped area). */
typedef struct physics_anchor {
    double fix_w;    /* fixed vertices: default PHYSICS_FIX_W */
    double handle_w; /* handles: default PHYSICS_HANDLE_W */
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
 * side is "", the disc of radius r around (u, v). label names it in
 * messages as the user wrote it ("--fix-disc 100 100 1"); "" means a
 * generic description ("the fixed disc of radius 1 around (100, 100)").
 * Plain data, no pointers. */
typedef struct physics_selector {
    char side[8];
    double u, v, r;
    char label[64];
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
    physics_anchor anchor;            /* default {PHYSICS_FIX_W, PHYSICS_HANDLE_W} */

    /* What to hold (fix_sel) and what to pull (handle_sel), as selectors... */
    physics_selector fix_sel[PHYSICS_MAX_SELECTORS], handle_sel[PHYSICS_MAX_SELECTORS];
    size_t n_fix_sel, n_handle_sel;
    /* ... and as the vertex sets they pick (physics_scene_select). */
    uint32_t *fixed, *handles;
    size_t n_fixed, n_handles;

    double pull[3];  /* every handle's target: its start position plus pull (default 0) */
    double gravity;  /* acceleration along -z, in sheet sizes (default 0: none) */
    double perturb;  /* lift a flat start shape by up to perturb * D, a fixed
                        smooth ripple (default PHYSICS_PERTURB; 0: none), so a
                        flat sheet can buckle out of its plane */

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
 * (a side takes the vertices within PHYSICS_SIDE_TOL * D of it). A selector
 * that picks no vertex is KIRI_ERR_RANGE, the message naming it (its label)
 * and the rest plane's extent. On error sc->fixed and sc->handles are empty. */
int physics_scene_select(physics_scene *sc, kiri_error *err);

/* The solver settings the scene asks for (pd_settings_default, the preset,
 * then max_iters and accel). */
void physics_scene_settings(const physics_scene *sc, pd_settings *set);

/* A solver for the scene's sheet sc->mesh (which must be compact: vertex i of
 * the solver is vertex i of the mesh) with rest shape (rest u, rest v, 0) and
 * start positions mesh->x; when every start z is the same and sc->perturb is
 * not 0, z is raised by perturb D sin(13 u' + 0.5) cos(17 v' + 0.3), with
 * (u', v') the rest position from the bounding box's low corner over D.
 * Every fixed vertex gets a closeness constraint to its (unrippled) start
 * position, every handle one to there plus sc->pull, weighted as the rule
 * at the top says; area-lumped masses, gravity and the dynamic mode are set
 * when the scene asks for them. handle_ids, when not NULL, receives the n_handles
 * constraint ids so a caller can move the targets later; counts (may be
 * NULL) what was built. The mesh is not changed. Returns NULL on error (err
 * says why; a non-compact mesh is KIRI_ERR_INVALID). */
pd_solver *physics_build(const physics_scene *sc, pd_id *handle_ids, physics_counts *counts,
                         kiri_error *err);

/* The sheet's size D: the diagonal of the rest bounding box (1 when that
 * is 0). */
double physics_sheet_size(const mesh *m);

/* The vertices on one side of the rest-plane bounding box: side is "left",
 * "right", "bottom" or "top" (rest u min / max, v min / max), within tol of
 * the extreme. *out is a new array (kiri_free), ascending. */
int physics_select_side(const mesh *m, const char *side, double tol, uint32_t **out, size_t *n,
                        kiri_error *err);

/* The vertices whose rest position lies within radius r of (u, v). */
int physics_select_disc(const mesh *m, double u, double v, double r, uint32_t **out, size_t *n,
                        kiri_error *err);

#endif
