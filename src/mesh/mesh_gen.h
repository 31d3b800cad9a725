/* mesh_gen.h - generators of flat sheets (and a tube) with their rest coordinates.
 * Every generator builds through mesh_build; a table lets front ends look them up by name. */
#ifndef KIRI_MESH_GEN_H
#define KIRI_MESH_GEN_H

#include "base/error.h"
#include "mesh/mesh.h"

#include <stddef.h>

/* No generator makes more faces than this (building takes some 300-600
 * bytes of peak memory per face, so the limit stays within a workstation's
 * memory); bigger requests, and any parameter above MESH_GEN_MAX_PARAM,
 * fail with KIRI_ERR_RANGE before anything is allocated. */
#define MESH_GEN_MAX_FACES 20000000L
#define MESH_GEN_MAX_PARAM 1000000000L

/* Every generator fills an empty mesh `out` (left empty on error) and
 * returns KIRI_OK, KIRI_ERR_RANGE (a parameter out of range; the message
 * names it) or KIRI_ERR_NOMEM. Lengths are in units of one edge (see
 * mesh_gen_sized for a physical size). Flat meshes
 * lie in z = 0 with x = (rest.x, rest.y, 0); faces are counter-clockwise
 * seen from +z.
 *
 * quad W H: W x H unit squares over [0,W] x [0,H]. Vertex (i,j) is
 *   j*(W+1)+i, face (i,j) is j*W+i. W, H >= 1.
 * hex R: a regular hexagon of unit equilateral triangles, R edges from the
 *   centre to each corner, built ring by ring counter-clockwise: vertex 0 is
 *   the centre at the origin, ring k (k = 1..R) holds 6k vertices starting
 *   on the +x axis; faces come ring by ring, side by side. R = 0 gives one
 *   triangle (0,0) (1,0) (1/2,sqrt(3)/2); R >= 1 gives 6R^2 triangles.
 * trisquare N: N x N unit cells over [0,N]^2, vertices as quad N N, each
 *   cell split into two right triangles. The diagonal of cell (i,j) runs
 *   from (i,j) to (i+1,j+1) when i+j is even, else from (i+1,j) to (i,j+1)
 *   (the "union jack" pattern): the tiling is mirror symmetric about both
 *   diagonals of the square for every N, and about both axes too when N is
 *   even. Cell (i,j) gives faces 2(j*N+i) and 2(j*N+i)+1. N >= 1.
 * trirect W H: the rectangle [0,W] x [0,H] tiled with isosceles triangles of
 *   base 1 and height 1 in H rows. Row line j (y = j, j = 0..H) has the
 *   vertices x = 0,1,..,W when j is even and x = 0, 1/2, 3/2, .., W-1/2, W
 *   when j is odd, numbered row by row from the left. Each row of the strip
 *   holds W triangles with their base on one row line, W-1 between them
 *   pointing the other way, and a right half-triangle at each end:
 *   H(2W+1) faces, (H+1)(W+1) + (H+1)/2 vertices. W, H >= 1.
 * tube N M: a tube of N segments around and M along the z axis, every
 *   square split along the same diagonal (from (i,j) to (i+1,j+1) in the
 *   strip). Radius 1/(2 sin(pi/N)) so that every edge around is 1 long and
 *   each 3D triangle is congruent to its rest triangle. The rest plane is
 *   the unrolled strip [0,N] x [0,M]; since a vertex has one rest position,
 *   the tube is slit along its seam: the vertices of strip column 0 and of
 *   column N sit at the same 3D points but are distinct, so there are
 *   (N+1)(M+1) vertices, 2NM faces, one boundary loop and Euler
 *   characteristic 1 (a disk). Glue the seam for a closed cylinder.
 *   Vertex (i,j) is j*(N+1)+i at angle 2 pi i / N, height j. N >= 3, M >= 1.
 * hinged-quad W H: the faces of quad W H (same order, same places), but
 *   no two share an edge: each pair of edge neighbours shares exactly one
 *   corner, the hinge. Square (i,j) with i+j even hinges each of its edges
 *   at the edge's first corner in counter-clockwise order, the others at the
 *   second, so every vertex joins at most two squares and the sheet opens
 *   like rotating squares. 4WH edges, all boundary; 4WH - (2WH - W - H)
 *   vertices; one component. 10 x 10: 100 faces, 400 edges, 220 vertices.
 * hinged-hex R: the faces of hex R hinged the same way (upward triangles
 *   like even squares): R = 3 gives 54 faces, 162 edges, 90 vertices.
 * In both hinged sheets the boundary loops are the outer border plus one
 * hole around every interior vertex of the unhinged tiling. */
int mesh_gen_quad(mesh *out, long w, long h, kiri_error *err);
int mesh_gen_hex(mesh *out, long r, kiri_error *err);
int mesh_gen_trisquare(mesh *out, long n, kiri_error *err);
int mesh_gen_trirect(mesh *out, long w, long h, kiri_error *err);
int mesh_gen_tube(mesh *out, long n, long m, kiri_error *err);
int mesh_gen_hinged_quad(mesh *out, long w, long h, kiri_error *err);
int mesh_gen_hinged_hex(mesh *out, long r, kiri_error *err);

/* The generator table, for front ends and the scene loader. */
typedef struct mesh_gen_info {
    const char *name;    /* "quad", "hinged-hex", ... */
    size_t nparams;      /* how many integer parameters it takes */
    const char *params;  /* their names in order, "W H" */
    const char *summary; /* one line of help */
} mesh_gen_info;

/* The table (static storage) and its length. */
const mesh_gen_info *mesh_gen_table(size_t *count);
/* The entry called name, or NULL. */
const mesh_gen_info *mesh_gen_find(const char *name);
/* Run generator `name` on params[0..nparams-1]. KIRI_ERR_INVALID for an
 * unknown name or a wrong number of parameters; otherwise as the generator. */
int mesh_gen_by_name(const char *name, const long *params, size_t nparams, mesh *out,
                     kiri_error *err);
/* The same at a physical size independent of the resolution: the rest
 * bounding box spans sx x sy (each axis scaled on its own, about the
 * origin: quad W H then lies over [0, sx] x [0, sy]; the 3D shape follows,
 * the tube's circumference with sx and its length with sy). sx = sy = 0
 * keeps the natural size above (edge units), exactly mesh_gen_by_name's
 * mesh; otherwise both must be finite and > 0 (else KIRI_ERR_RANGE, out
 * left empty). */
int mesh_gen_sized(const char *name, const long *params, size_t nparams, double sx, double sy,
                   mesh *out, kiri_error *err);

#endif
