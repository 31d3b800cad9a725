/* map.h - placing SVG patterns on a mesh's rest plane: fit, walk (insert the
 * curve's edges), clamp (follow existing edges), fold creases, fix/handle sets. */
#ifndef KIRI_MAP_H
#define KIRI_MAP_H

#include "base/error.h"
#include "mesh/mesh.h"
#include "svg/svg.h"

#include <stddef.h>
#include <stdint.h>

/* How patterns are placed. Lengths given as fractions are fractions of the
 * mesh's mean edge rest length L (mesh_mean_edge_rest_length).
 *
 * Fit: with has_transform 0, each document's viewBox is fitted to the mesh's
 * rest-plane bounding box, aspect kept, centred, SVG's y axis (down) flipped
 * to the rest plane's (up). With has_transform 1, `transform` maps user units
 * to the rest plane for every document (SVG matrix order a b c d e f:
 * x' = a x + c y + e, y' = b x + d y + f; no automatic flip). With
 * has_fit_rect 1 (and no transform), the viewBox is fitted the same way to
 * the rest-plane rectangle fit_rect (u0 v0 u1 v1) instead of the mesh's
 * bounding box: a scene's `fit:`. */
typedef struct map_options {
    double snap;         /* walk: a crossing within snap * L of a vertex uses the vertex */
    double clamp_weight; /* clamp: cost of an edge = length + weight * distance from the curve */
    double tolerance;    /* curve flattening tolerance (map_read_svg), fraction of L */
    int keep;            /* walk keeps the drawing (MAP_KEEP_*, default 1); 0: the walk
                            of before issue 16 (the curve snaps to vertices, a corner
                            inside a face becomes a chord, end pieces inside a face
                            are dropped) */
    int has_transform;
    double transform[6];
    int has_fit_rect;
    double fit_rect[4];
} map_options;

/* How walk mode keeps the drawing (fractions of L, angles in degrees).
 * Before a curve is walked:
 *  - where it crosses an edge of an earlier curve within MAP_KEEP_VSNAP of
 *    that edge's end vertex, the vertex slides along the edge to the
 *    crossing (so two curves meet at a vertex on both, not at one the
 *    second would snap to), when its faces stay well shaped;
 *  - its corners are found: the open ends, every point where it turns by
 *    more than MAP_KEEP_TURN, and the points Douglas-Peucker keeps at
 *    MAP_KEEP_FLAT (so that a chord across a face strays at most about that
 *    far from the curve). Two corners closer than MAP_KEEP_MIN_SEG are more
 *    than the mesh can resolve without slivers: the one that turns less
 *    goes, and the piece between them is counted in map_result.unresolved
 *    (Douglas-Peucker runs between consecutive turning points);
 *  - each corner gets a vertex: one already there; else a movable vertex
 *    within MAP_KEEP_NEAR moved onto it (a split that near a vertex would
 *    leave a sliver); else the nearest
 *    movable vertex within MAP_KEEP_CORNER_R moved onto it; else one within
 *    the snap distance used as it is; else a vertex on the face's edge
 *    (within snap of it) or a new vertex poking the face (mesh_poke_face);
 *  - then every movable vertex within MAP_KEEP_CURVE_R of the curve moves
 *    to its nearest point on it, nearest first.
 * Movable: an original interior vertex of one fan, on no curve yet (a
 * vertex a curve has placed is pinned for the later ones). A move is made
 * only when every face round the vertex stays convex and counter-clockwise
 * in the rest plane, with no corner angle under MAP_KEEP_MIN_ANGLE and no
 * area under MAP_KEEP_MIN_AREA of the median face (or, for a face already
 * under those, no worse than it was); otherwise the walk splits edges as
 * before. A moved vertex takes the start shape's point at its new rest
 * position (barycentric in its old star), so a flat start stays flat and
 * a curved one keeps its surface. The walk then finds the curve through
 * those vertices, snapping only to vertices that could not move: to one
 * within the snap distance of the curve, or within MAP_KEEP_VSNAP of it
 * when the crossing would fall within MAP_KEEP_NEAR of it along the edge
 * (a split there would leave a sliver; the cut stays within the Hausdorff
 * target of 0.1 L). After the walk, each movable vertex within
 * MAP_KEEP_NEAR + 1 of the curve (on no curve) that has a face under the
 * sliver bounds next to it moves, by at most MAP_KEEP_NEAR, to where the
 * worst face round it is best (a search over 16 directions): the cut stays
 * where it is and its small faces grow. Slivers between crossings close
 * together on edges out of one vertex that may not move can remain. */
#define MAP_KEEP_TURN 20.0
#define MAP_KEEP_FLAT 0.03
#define MAP_KEEP_NEAR 0.3
#define MAP_KEEP_VSNAP 0.07
#define MAP_KEEP_MIN_SEG 0.25
#define MAP_KEEP_CORNER_R 0.75
#define MAP_KEEP_CURVE_R 0.3
#define MAP_KEEP_MIN_ANGLE 12.0
#define MAP_KEEP_MIN_AREA 0.1

/* snap 0.05, clamp_weight 1, tolerance 0.05, keep 1, no transform (fit). */
map_options map_options_default(void);

/* What map_apply did. Vertex lists are ascending indices into the cut mesh,
 * owned by the result: free with map_result_free. */
typedef struct map_result {
    size_t crossings;   /* vertices inserted where a walk curve crosses an edge */
    size_t snapped;     /* times a walk curve went through an existing vertex
                           (exactly, or within the snap distance) */
    size_t face_splits; /* edges inserted across faces between two crossings */
    size_t gaps;        /* diagnostic: consecutive crossings that could not be joined
                           though the curve between them runs inside a face, more
                           than the snap distance from its outline (should be 0) */
    size_t edges_cut;   /* interior edges cut (each became two boundary edges) */
    double cut_length;  /* their total rest-plane length */
    size_t creases;     /* edges marked MESH_EF_CREASE by fold shapes */
    size_t missed;      /* shapes that touched nothing (off the sheet, inside one face) */
    size_t relocated;   /* walk: vertices moved onto a curve (MAP_KEEP_*) */
    size_t corners;     /* walk: drawn corners given a vertex (moved there or new) */
    size_t unresolved;  /* pieces of walked curves too short for the mesh: corners
                           dropped (closer than MAP_KEEP_MIN_SEG) and shapes on the
                           sheet that touched nothing */
    double unresolved_length; /* their total length (rest plane) */
    double resolve_edge; /* a mean edge length that would resolve them all (the
                            shortest piece / MAP_KEEP_MIN_SEG); 0 when none */
    size_t clamped;     /* clamp shapes clamped */
    double clamp_deviation; /* clamp: the largest Hausdorff distance (both ways)
                               between a clamp shape and its path, in units of L
                               (0 without clamp shapes) */
    size_t components;  /* of the mesh after cutting */
    uint32_t *fixed;    /* vertices selected by fix shapes (all copies of split ones) */
    size_t n_fixed;
    uint32_t *handles;  /* vertices selected by handle shapes */
    size_t n_handles;
} map_result;

void map_result_init(map_result *r);
/* Free the lists and zero the record. Accepts NULL. */
void map_result_free(map_result *r);

/* The user-unit -> rest-plane affine map for doc on m (as map_options says).
 * KIRI_ERR_INVALID for an empty mesh, a doc with an empty viewBox (both sides
 * 0) when fitting, or a singular explicit transform. */
int map_fit(const mesh *m, const svg_doc *doc, const map_options *opt, double t[6],
            kiri_error *err);

/* Parse an SVG file for placing on m: the flattening tolerance in user units
 * is opt->tolerance * L divided by the fit's scale (the file is read once to
 * learn its viewBox, then flattened at that tolerance). base (NULL: the
 * defaults) gives the colour table and the other svg_options. */
int map_read_svg(const mesh *m, const char *path, const svg_options *base,
                 const map_options *opt, svg_doc **out, kiri_error *err);

/* Apply the shapes of ndocs documents to m, in this order:
 *  1. walk every cut, fold and outline shape, document by document, shape by shape,
 *     segment by segment: a vertex is inserted where the segment crosses an
 *     edge (mesh_split_edge) unless the crossing lies within the snap
 *     distance of a vertex, which is then used; a segment along an edge uses
 *     the edge; faces are split between consecutive crossings
 *     (mesh_split_face). Later curves see the vertices and edges of earlier
 *     ones, so curves crossing each other (or themselves) meet at a shared
 *     vertex. A curve that starts or ends inside a face begins or ends at its
 *     first or last crossing or vertex: the piece inside that face is
 *     dropped; an open end within the snap distance of an edge is moved
 *     onto it (so a cut drawn to the border reaches it). Every other
 *     inserted vertex lies on the curve. A polyline corner inside a face is
 *     replaced by the straight chord between the face's entry and exit (or
 *     by the face's side when both lie on one straight side). A closed
 *     curve is walked from a point where it meets the mesh round to it
 *     again. Curves may leave the sheet and come back; nothing is inserted
 *     outside it. Coincident edges (hinged sheets, earlier cuts) are
 *     crossed together. Faces are assumed convex in the rest plane. Where
 *     snapping makes several hits within the snap distance of each other,
 *     the walk reorders or skips hits to keep the chain joined; a join that
 *     still fails inside a face is counted in res->gaps (expected 0; the
 *     tests assert it on random crossing curves and on patterns/).
 *  2. clamp every clamp shape on the walked mesh: for each leg (consecutive
 *     polyline points, the closing leg too for a closed shape), the cheapest
 *     path along existing edges from the vertex nearest its start to the
 *     vertex nearest its end, cost = length + clamp_weight * the edge's mean
 *     distance from the leg (A*, Dijkstra with the straight-line distance as
 *     potential). A leg with no path is an error naming the shape and leg.
 *  3. mark the fold edges that are not also cut edges MESH_EF_CREASE
 *     (boundary edges are never marked).
 *  4. select the vertices inside fix and handle shapes: the shapes of one
 *     SVG element together, even-odd rule (a path's inner subpath makes a
 *     hole), a vertex within the snap distance of an outline counts as
 *     inside. An open fix or handle shape is an error.
 *  5. cut once along every cut and clamp edge (mesh_cut_along) and carry the
 *     selections through its vertex map (all copies of a split vertex);
 *     set MESH_VF_FIXED / MESH_VF_HANDLE on them.
 *  6. outline shapes (walked in step 1 as cuts) crop the sheet: every
 *     component of the cut mesh whose faces lie mostly outside them (face
 *     centroids, even-odd over all outline shapes) is dropped, the mesh is
 *     compacted and the fix and handle lists renumbered. An outline that is
 *     not closed on the sheet leaves it whole.
 * A document with shapes none of which touches the sheet is an error (the
 * fit or transform is almost surely wrong); a single shape that misses is
 * only counted (res->missed). names (may be NULL, or entries NULL) label the
 * documents in errors: err's file is the document name and line the shape's
 * line. On any error m is unchanged (the work is done on a copy).
 * res (may be NULL) must be initialised; its old lists are freed. */
int map_apply(mesh *m, const svg_doc *const *docs, const char *const *names, size_t ndocs,
              const map_options *opt, map_result *res, kiri_error *err);

/* Clamp one polyline (rest-plane points, 2 * n values) to m's edges without
 * changing m: *edges (a new array, free with kiri_free) receives the edges
 * of the path leg by leg, in order (an edge may repeat), *nedges their count.
 * weight as clamp_weight. A leg with no path: KIRI_ERR_TOPOLOGY, message
 * "leg K: ..." (K 1-based). */
int map_clamp_polyline(const mesh *m, const double *pts, size_t n, int closed, double weight,
                       uint32_t **edges, size_t *nedges, kiri_error *err);

#endif
