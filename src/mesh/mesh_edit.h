/* mesh_edit.h - topology edits on the halfedge mesh: split edge/face, cut,
 * split/merge vertices, combine, glue, and cutting along any set of edges. */
#ifndef KIRI_MESH_EDIT_H
#define KIRI_MESH_EDIT_H

#include "base/error.h"
#include "mesh/mesh.h"

#include <stddef.h>
#include <stdint.h>

/* Conventions for every function here:
 * - the mesh must be valid (mesh_validate) on entry and is valid on return;
 * - out-of-range or deleted indices give KIRI_ERR_INVALID, a precondition
 *   that does not hold (wrong corner, not a boundary, ...) KIRI_ERR_INVALID
 *   or KIRI_ERR_TOPOLOGY, out of memory KIRI_ERR_NOMEM; on any error the
 *   mesh is unchanged (its arrays may have grown capacity) and err (which may
 *   be NULL) says why;
 * - new elements are appended (new index = old slot count), nothing is
 *   renumbered and nothing is compacted, so indices the caller holds stay
 *   valid; merges mark the dropped elements MESH_DELETED;
 * - every attribute array (x, rest, flags) is kept in step;
 * - out pointers may be NULL when the caller does not need the value.
 * Cost: split_edge O(1); split_face O(degree of f); cut_edge, split_vertex,
 * merge_vertices, merge_edges O(valence of the vertices involved);
 * cut_along O(k log k + sum of the valences of the touched vertices) plus
 * one O(V) fill of the origin map; combine and glue O(size of the mesh). */

/* Insert a vertex on edge e at parameter t in [0, 1], measured from the
 * from-vertex a of halfedge 2e towards its to-vertex b: x and rest are
 * (1 - t) * a + t * b, vflags the flags a and b share. O(1).
 * Afterwards, with w = *new_v (= old m->nv) and e' = *new_e (= old edge
 * slot count):
 *   halfedge 2e    runs a -> w   (same face as before),
 *   halfedge 2e'   runs w -> b   (same face as 2e, follows 2e in it),
 *   halfedge 2e'+1 runs b -> w   (the face of 2e+1),
 *   halfedge 2e+1  runs w -> a   (the face of 2e+1, follows 2e'+1 in it).
 * Both faces gain the corner w; a boundary side stays a boundary side;
 * fhe of both faces is unchanged. e' copies the flags of e (a crease stays
 * a crease on both halves). t = 0 or 1 is accepted and puts w on top of an
 * end (callers that snap, like map, should use the end vertex instead).
 * KIRI_ERR_RANGE when t is not in [0, 1] (NaN included).
 * Walking a segment across faces: split_edge at each crossing, then
 * split_face(f, w_in, w_out) in the face between two consecutive ones. */
int mesh_split_edge(mesh *m, uint32_t e, double t, uint32_t *new_v, uint32_t *new_e,
                    kiri_error *err);

/* Split face f by a new edge between its corners a and b (vertex indices;
 * they must be corners of f, distinct and not adjacent along f). O(deg f).
 * Afterwards, with e' = *new_e (= old edge slot count) and g = old m->nf:
 *   halfedge 2e'   runs a -> b and lies in f, which keeps the corners
 *                  b, ..., a (f's old order from b round to a);
 *   halfedge 2e'+1 runs b -> a and lies in the new face g = *new_f, which
 *                  takes the corners a, ..., b.
 * fhe[f] becomes 2e' and fhe[g] 2e'+1. g copies f's flags; e' gets none.
 * KIRI_ERR_INVALID when a or b is not a corner of f, a == b, or they are
 * adjacent (an edge already joins them along f). */
int mesh_split_face(mesh *m, uint32_t f, uint32_t a, uint32_t b, uint32_t *new_e,
                    uint32_t *new_f, kiri_error *err);

/* Poke face f: a new vertex w = *new_v (= old m->nv) at rest position rest
 * (which should lie inside f), joined by a new edge to every corner, so f
 * of degree k becomes k triangles (f keeps the one on its fhe halfedge,
 * k - 1 faces are appended, each copying f's flags). x (may be NULL) is
 * w's 3D position; NULL interpolates it from f's corners (barycentric, in
 * the triangle of the fan from f's first corner that holds rest). Spoke i
 * (edge old slot count + i) joins the from-vertex of the i-th halfedge of f
 * from fhe[f] to w. O(deg f). Used to put a vertex at a drawn corner that
 * lies inside a face. */
int mesh_poke_face(mesh *m, uint32_t f, const double rest[2], const double x[3], uint32_t *new_v,
                   kiri_error *err);

/* Cut interior edge e (from a to b along halfedge 2e) into two boundary
 * edges, the two lips of an incision. Edge e keeps halfedge 2e in its face;
 * the new edge e' = *new_e takes over the face of 2e+1 (halfedge 2e'+1,
 * b -> a); 2e+1 and 2e' become boundary halfedges. a and b stay shared: each
 * gains a boundary gap (a vertex already on the boundary then has two fans,
 * like a hinge, until mesh_split_vertex opens it). Both edges get
 * MESH_EF_CUT. KIRI_ERR_INVALID when e is already a boundary edge. */
int mesh_cut_edge(mesh *m, uint32_t e, uint32_t *new_e, kiri_error *err);

/* Give each fan of faces at v its own vertex (cuts meeting at v, a hinge):
 * v keeps the fan that ends at its boundary halfedge vhe[v], each other fan
 * gets a new vertex (same x, rest and flags as v, appended in the order of
 * the cycle round v). out (may be NULL, else room for out_cap entries)
 * receives v followed by the new vertices; *n_out the count (the number of
 * fans, mesh_vertex_fans). A vertex with one fan is left alone (*n_out = 1).
 * KIRI_ERR_RANGE (nothing changed) when out is too small. */
int mesh_split_vertex(mesh *m, uint32_t v, uint32_t *out, size_t out_cap, size_t *n_out,
                      kiri_error *err);

/* Stitch boundary vertex b onto boundary vertex a: a takes over all of b's
 * edges (a keeps its own x, rest and flags), b is marked deleted. The fans
 * of a and b are linked into one cycle at a, so a becomes a hinge until an
 * edge merge closes the gap; the boundary loops through a and b are
 * reconnected (one loop through both splits in two, two loops join).
 * Rejected: a == b, either not on the boundary, a and b joined by an edge
 * or corners of one face (the result would be degenerate). */
int mesh_merge_vertices(mesh *m, uint32_t a, uint32_t b, kiri_error *err);

/* Un-cut: merge two boundary edges joining the same two vertices in opposite
 * directions into one interior edge. ha and hb are their boundary halfedges
 * (ha from u to w, hb from w to u). The edge of ha survives, with the flags
 * of both edges OR-ed, minus MESH_EF_CUT; ha takes the place of hb's
 * opposite in its face; the edge of hb is marked deleted. *kept receives
 * the surviving edge. Rejected: not boundary halfedges, different ends. */
int mesh_merge_edges(mesh *m, uint32_t ha, uint32_t hb, uint32_t *kept, kiri_error *err);

/* Where each input of mesh_combine landed: input i's vertex v is v + v0,
 * edge e is e + e0 (halfedge h is h + 2 * e0), face f is f + f0. */
typedef struct mesh_offsets {
    size_t v0, e0, f0;
} mesh_offsets;

/* Put n meshes side by side into out (which must be empty, mesh_init):
 * one mesh of several components, every slot and attribute copied (deleted
 * slots included, so the offsets are exact). offsets (may be NULL) receives
 * n entries. On error out stays empty. */
int mesh_combine(const mesh *const *meshes, size_t n, mesh *out, mesh_offsets *offsets,
                 kiri_error *err);

/* Stitch two boundary paths of n >= 2 vertices each, path_a[i] onto
 * path_b[i] (path_a's vertices survive, path_b's that differ are deleted),
 * merging the boundary edge path_a[i]-path_a[i+1] with path_b[i]-path_b[i+1]
 * for every i. Both paths must follow boundary edges, and for a
 * consistently oriented result they must run in opposite boundary
 * directions: if a's boundary halfedge runs a[i] -> a[i+1], b's must run
 * b[i+1] -> b[i]; otherwise KIRI_ERR_TOPOLOGY saying to reverse one path.
 * path_a[i] == path_b[i] is allowed (zipping up a loop from a shared end).
 * All or nothing: the mesh is unchanged on any error. */
int mesh_glue(mesh *m, const uint32_t *path_a, const uint32_t *path_b, size_t n,
              kiri_error *err);

/* What mesh_cut_along did. Free with mesh_cut_result_free. */
typedef struct mesh_cut_result {
    /* origin[v] for every vertex slot v of the result (n_origin = m->nv
     * afterwards): the vertex it was split from; identity for old slots. */
    uint32_t *origin;
    size_t n_origin;
    size_t first_new, n_new; /* the new vertices are first_new .. first_new + n_new - 1 */
    /* The edges actually cut (interior ones, duplicates dropped), ascending,
     * and the edge each was duplicated into: twin[i] is the copy of cut[i]. */
    uint32_t *cut, *twin;
    size_t n_cut;
    size_t n_ignored; /* listed edges that were already on the boundary */
} mesh_cut_result;

void mesh_cut_result_init(mesh_cut_result *r);
void mesh_cut_result_free(mesh_cut_result *r);

/* Cut along a set of edges: duplicate every interior edge of the set (as
 * mesh_cut_edge), then give every vertex touched by a cut edge one vertex
 * per fan of faces the cut edges and the boundary separate (as
 * mesh_split_vertex; at a touched hinge every fan is opened). Slit tips stay
 * single vertices; loops cut pieces out. Edges listed twice count once;
 * edges already on the boundary are ignored; an empty set changes nothing.
 * Cut edges and their copies get MESH_EF_CUT. Every vertex keeps its
 * position (a cut moves nothing). res (may be NULL; else initialised or
 * zeroed, its old contents are freed) receives the origin map and the list
 * of cut edges. All memory is reserved before the first edit: on
 * KIRI_ERR_NOMEM the mesh is unchanged. */
int mesh_cut_along(mesh *m, const uint32_t *edges, size_t n, mesh_cut_result *res,
                   kiri_error *err);

#endif
