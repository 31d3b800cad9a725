/* physics_sets.h - named constraint sets on chosen parts of a sheet: what a
 * scene file's `constraints:` list builds, one set at a time, weighted by
 * the rest measures the way physics.h's rule says, and changed live (a
 * weight, a range, a handle's target) without rebuilding.
 *
 * A set is one constraint type over the elements a selection picks:
 *   fixed, handle     one closeness term per selected vertex, the set held
 *                     (or pulled) as a region of total stiffness k: vertex
 *                     weight k (A_v / A_set) / D^2 (A_v the lumped rest area);
 *   edge-strain       every selected edge, k A_e / (D^2 L);
 *   triangle-strain, area
 *                     every fan triangle of every selected face, k / D^2;
 *   bending           every selected interior edge between two faces, k;
 *   rectangle, parallelogram
 *                     every selected face of four corners, k / D^2;
 *   plane             one term over all selected vertices (at least 3),
 *                     their best-fit plane, k / (n D^2): its energy is k
 *                     times the mean of (distance / D)^2.
 * A handle's target is the vertex's start position plus the set's move, or,
 * with has_to, the start position translated so that the set's area-weighted
 * centroid lands on `to`.
 *
 * Ownership: physics_set_built holds arrays of its own (kiri_malloc);
 * physics_set_built_free frees them. Nothing here keeps a pointer to the
 * mesh or the selection after returning. */
#ifndef KIRI_PHYSICS_SETS_H
#define KIRI_PHYSICS_SETS_H

#include "base/error.h"
#include "mesh/mesh.h"
#include "physics/physics.h"
#include "solver/solver.h"

#include <stddef.h>
#include <stdint.h>

typedef enum physics_set_type {
    PHYSICS_SET_FIXED,
    PHYSICS_SET_HANDLE,
    PHYSICS_SET_EDGE_STRAIN,
    PHYSICS_SET_TRIANGLE_STRAIN,
    PHYSICS_SET_AREA,
    PHYSICS_SET_BENDING,
    PHYSICS_SET_RECTANGLE,
    PHYSICS_SET_PARALLELOGRAM,
    PHYSICS_SET_PLANE,
    PHYSICS_SET_COUNT
} physics_set_type;

/* "fixed", "handle", "edge-strain", "triangle-strain", "area", "bending",
 * "rectangle", "parallelogram", "plane" (static storage). */
const char *physics_set_type_name(physics_set_type t);
/* Whether the type takes a range (edge-strain, triangle-strain, area, bending). */
int physics_set_type_has_range(physics_set_type t);

/* The rest measures weights stand for: the sheet's size D (physics_sheet_size),
 * each vertex's lumped rest area, each edge's share of rest area (a face's
 * area split evenly among its corners and among its edges). */
typedef struct physics_measures {
    double size;    /* D */
    double *vertex; /* nv */
    double *edge;   /* nh / 2 */
} physics_measures;

/* Fill rm for m (compact, else KIRI_ERR_INVALID); rm's arrays are its own
 * (physics_measures_free, which accepts NULL and sets them to NULL). */
int physics_measures_init(physics_measures *rm, const mesh *m, kiri_error *err);
void physics_measures_free(physics_measures *rm);

/* What a set acts on: masks over m's slots, 1 = selected. v has nv entries,
 * e nh / 2, f nf. Each type reads the masks it needs (vertex types v, edge
 * types e, face types f). A NULL mask follows from v: v NULL is every
 * vertex, e NULL the edges with both ends in v, f NULL the faces with every
 * corner in v (so all three NULL, or a NULL selection, is everything). */
typedef struct physics_selection {
    const unsigned char *v, *e, *f;
} physics_selection;

/* One set as a scene describes it. */
typedef struct physics_set {
    physics_set_type type;
    double weight;   /* k >= 0; 0 builds the terms with weight 0 (so a later
                        weight change needs no rebuild) */
    double lo, hi;   /* range, multiples of the rest measure (types with a range) */
    double move[3];  /* handle: target offset from the start position */
    int has_to;      /* handle: 1 = the set's centroid goes to `to` instead */
    double to[3];
} physics_set;

/* What physics_set_add built: one id per term, and what a live change needs. */
typedef struct physics_set_built {
    physics_set_type type;
    size_t n;          /* terms */
    pd_id *ids;        /* n solver ids */
    double *scale;     /* n: term weight = k * scale[i] */
    uint32_t *verts;   /* fixed / handle: n vertices, ascending; plane: the
                          selected vertices; NULL otherwise */
    size_t nverts;
    double *start;     /* fixed / handle: 3 n start positions (the targets
                          are offsets of them) */
    double centroid[3];/* fixed / handle: the set's area-weighted start centroid */
    double area;       /* the set's rest area (sum of its elements' measures:
                          lumped vertex areas, edges' shares, faces' areas) */
    size_t skipped;    /* triangle-strain, area: selected faces of more than
                          64 corners, left out (their fan is not built) */
} physics_set_built;

void physics_set_built_free(physics_set_built *b);

/* Add set s on the elements sel picks to pd, whose points are m's vertices
 * (m compact). x is the start shape the fixed and handle targets refer to
 * (3 per vertex, usually m->x: not the perturbed start). A selection that
 * gives the type no element (no quad for rectangle, fewer than 3 vertices
 * for plane, no interior edge for bending) is KIRI_ERR_RANGE, the message
 * starting with the type's name and saying what it needed ("edge-strain
 * needs edges with both ends selected; the selection has none"). A weight
 * that is not finite or < 0, a range not 0 <= lo <= hi (hi may be inf) and
 * a move or to that is not finite are KIRI_ERR_RANGE too. Terms come in
 * slot order (vertices, edges, faces ascending; a face's fan from its first
 * corner). Faces of more than 64 corners are left out of triangle-strain
 * and area and counted in out->skipped (an error only when nothing else is
 * selected). *out is filled on success and empty on error (terms already
 * added to pd stay there: build a new solver).
 *
 * Cost: a plane couples every pair of its vertices in the global matrix (a
 * dense block of n^2 entries): keep plane selections to hundreds of
 * vertices. */
int physics_set_add(pd_solver *pd, const mesh *m, const physics_measures *rm, const double *x,
                    const physics_set *s, const physics_selection *sel, physics_set_built *out,
                    kiri_error *err);

/* Live changes to a built set (the solver refactors numerically for a
 * weight, and nothing for a range or a target). physics_set_weight gives
 * term i the weight weight * scale[i] (physics_set_add computed the same
 * product in an order that may differ in the last bit); a range is for the
 * types with one (else KIRI_ERR_INVALID), checked as physics_set_add does.
 * On an error from the solver some terms may have changed already. */
int physics_set_weight(pd_solver *pd, const physics_set_built *b, double weight, kiri_error *err);
int physics_set_range(pd_solver *pd, const physics_set_built *b, double lo, double hi,
                      kiri_error *err);
/* A handle set's targets: start + move (has_to 0) or start + to - centroid
 * (the set moves rigidly). KIRI_ERR_INVALID for any other type. */
int physics_set_target(pd_solver *pd, const physics_set_built *b, const double move[3], int has_to,
                       const double to[3], kiri_error *err);

/* The sets a material stands for, so a scene can start from a material and
 * replace one set by name. Where says which elements each set covers. */
typedef enum physics_where {
    PHYSICS_ON_ALL,        /* every edge / face */
    PHYSICS_ON_NOT_CREASE, /* every interior edge but the creases */
    PHYSICS_ON_CREASES     /* the crease edges */
} physics_where;

typedef struct physics_material_set {
    const char *name; /* "stretch", "strain", "area", "bend", "crease", "rectangle" */
    physics_set set;
    physics_where where;
} physics_material_set;

#define PHYSICS_MAX_MATERIAL_SETS 6

/* The material's sets with nonzero weight, in that order: stretch
 * (edge-strain, edge_w), strain (triangle-strain, tri_w), area (area_w),
 * bend (bending on every interior edge but the creases, bend_w), crease
 * (bending on the creases, crease_w, range bend_min..bend_max), rectangle
 * (rect_w). *n <= 6. Adding them with physics_set_add over the elements
 * where says (physics_where_edges), plus fixed and handle sets, builds what
 * physics_build builds (it does just that). */
void physics_material_sets(const physics_material *mat, physics_material_set out[], size_t *n);

/* The edge mask a where stands for: e (nh / 2 entries) gets 1 for every
 * edge (PHYSICS_ON_ALL), every edge not marked MESH_EF_CREASE
 * (PHYSICS_ON_NOT_CREASE: bending then takes the interior ones) or every
 * crease (PHYSICS_ON_CREASES). Face sets take every face for any where. */
void physics_where_edges(const mesh *m, physics_where where, unsigned char *e);

/* The start shape physics_build uses: m->x, lifted by the ripple of
 * physics.h when every z is the same and perturb != 0 (perturb in sheet
 * sizes). out has 3 nv entries. */
void physics_start_shape(const mesh *m, double perturb, double *out);

/* A solver over m's vertices with rest (u, v, 0), started at x (3 per
 * vertex). m must be compact with 1 to INT32_MAX vertices (else
 * KIRI_ERR_INVALID). NULL on error. */
pd_solver *physics_solver_new(const mesh *m, const double *x, kiri_error *err);

/* Area-density masses (A_v / D^4) on m's fan triangles, and gravity g
 * (in sheet sizes: the solver gets g D); g NULL or zero leaves the
 * solver's gravity as it is. Masses cover every vertex of m whatever the
 * sets select (they replace the solver's masses: call once per solver, when
 * the scene has gravity or runs dynamic, as physics_build does); they
 * matter only for gravity and the dynamic mode, never for a static solve
 * without gravity. */
int physics_add_masses(pd_solver *pd, const mesh *m, const physics_measures *rm, const double g[3],
                       kiri_error *err);

#endif
