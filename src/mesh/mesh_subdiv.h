/* mesh_subdiv.h - Loop subdivision of a sheet, boundary and creases kept as
 * curves: what a scene's `subdivide: N` does to its mesh before cutting. */
#ifndef KIRI_MESH_SUBDIV_H
#define KIRI_MESH_SUBDIV_H

#include "base/error.h"
#include "mesh/mesh.h"

/* levels >= 0 rounds of Loop subdivision of `in` into the empty mesh `out`
 * (mesh_init). Each round splits every triangle into four and puts a vertex
 * on every edge; the same weights move the rest-plane positions (2D) and the
 * 3D positions x:
 * - interior edge: 3/8, 3/8 of its ends, 1/8, 1/8 of the two opposite corners;
 * - boundary or crease edge: the midpoint of its ends;
 * - vertex with no sharp edge (or one, the tip of a crease): (1 - n b) of
 *   itself plus b of each of its n neighbours, Loop's
 *   b = (5/8 - (3/8 + cos(2 pi / n) / 4)^2) / n;
 * - vertex with exactly two sharp edges: 3/4 of itself, 1/8 of each of the
 *   two neighbours along them (a boundary or a crease is a cubic B-spline);
 * - vertex with more than two sharp edges, a hinge of a hinged sheet (two
 *   fans or more) or where a crease meets the boundary: stays where it is.
 * A sharp edge is a boundary edge, or an interior edge with MESH_EF_CREASE.
 * There is no corner rule for a boundary vertex: the corners of a square are
 * smoothed like the rest of its boundary, so the square comes out rounded
 * (its rest area shrinks towards that of the limit curve).
 * Faces of more than 3 corners are first split into a fan of triangles from
 * the from-vertex of their fhe halfedge (fine for convex faces such as the
 * quads of a generator); the fan's diagonals are interior edges.
 *
 * Numbering and flags: the input's live vertices come first, in order, and
 * keep their index in every round (vertex 0 stays vertex 0 however many
 * levels); edge points follow. An old vertex keeps its flags, an edge point
 * takes the flags both ends share. Both halves of an old edge keep its edge
 * flags (a crease stays a crease, a cut a cut); the new edges inside a
 * triangle, and the fan diagonals, get none. Every triangle keeps the flags
 * of the face it came from.
 *
 * The input must be valid (mesh_validate) and need not be compact (deleted
 * slots are skipped); out is compact and valid. levels = 0 gives a compact
 * copy, faces of more than 3 corners kept. Returns KIRI_OK, KIRI_ERR_INVALID
 * (NULL or a non-empty out), KIRI_ERR_RANGE for levels < 0 or a result of
 * more than MESH_GEN_MAX_FACES faces (checked before anything is allocated),
 * KIRI_ERR_NOMEM; on any error out stays empty. Cost: O(size of the result)
 * time; the peak memory is mesh_build's for the result plus the last two
 * rounds' triangle arrays. */
int mesh_subdivide_loop(const mesh *in, int levels, mesh *out, kiri_error *err);

#endif
