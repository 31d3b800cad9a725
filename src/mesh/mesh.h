/* mesh.h - index-based halfedge mesh: polygons, boundaries, hinge vertices.
 * The core every other stage of kiri reads and edits; knows nothing else. */
#ifndef KIRI_MESH_H
#define KIRI_MESH_H

#include "base/error.h"

#include <stddef.h>
#include <stdint.h>

#define MESH_NONE UINT32_MAX
/* Largest element count a mesh indexes (MESH_NONE stays reserved). */
#define MESH_MAX_INDEX ((size_t)UINT32_MAX - 1)

/* Flag bits. MESH_DELETED marks an element removed until mesh_compact. */
enum {
    MESH_DELETED = 1u << 31,
    /* vertex flags */
    MESH_VF_FIXED = 1u << 0,
    MESH_VF_HANDLE = 1u << 1,
    MESH_VF_SELECTED = 1u << 2,
    /* edge flags */
    MESH_EF_CREASE = 1u << 0, /* a fold line from a pattern */
    MESH_EF_CUT = 1u << 1,    /* the edge was made by a cut */
    MESH_EF_SELECTED = 1u << 2,
};

/* Halfedges come in pairs: the opposite of h is h ^ 1, its edge h >> 1.
 * A halfedge with he_face == MESH_NONE is a boundary halfedge.
 * Around a vertex, the outgoing halfedges h, opp(prev(h)), ... form one
 * cycle that visits every fan of faces at that vertex, hinges included:
 * the boundary halfedges link the fans. vhe[v] is an outgoing halfedge,
 * a boundary one when v lies on a boundary; MESH_NONE for an isolated vertex. */
typedef struct mesh {
    /* vertices: nv slots (deleted ones included) */
    size_t nv, cap_v;
    double *x;        /* 3D positions, 3 per vertex */
    double *rest;     /* rest-plane (pattern) positions, 2 per vertex */
    uint32_t *vflags;
    uint32_t *vhe;
    /* halfedges: nh = 2 * edge slots */
    size_t nh, cap_h;
    uint32_t *he_next, *he_prev, *he_to, *he_face;
    uint32_t *eflags; /* one per edge (nh / 2) */
    /* faces */
    size_t nf, cap_f;
    uint32_t *fhe;
    uint32_t *fflags;
    /* live counts (slots minus deleted) */
    size_t live_v, live_e, live_f;
} mesh;

/* old index -> new index maps from mesh_compact (MESH_NONE for deleted). */
typedef struct mesh_remap {
    uint32_t *vmap, *emap, *fmap;
    size_t nv, ne, nf; /* old slot counts */
} mesh_remap;

/* Boundary loops as vertex sequences, CSR style: loop i is
 * verts[start[i] .. start[i+1]-1], following the boundary halfedges. */
typedef struct mesh_loops {
    size_t count;
    size_t *start;   /* count + 1 entries */
    uint32_t *verts; /* the vertices, in order */
    uint32_t *hes;   /* the boundary halfedge leaving each vertex, in step with verts */
} mesh_loops;

static inline uint32_t mesh_opp(uint32_t h) { return h ^ 1u; }
static inline uint32_t mesh_edge_he(uint32_t e) { return e << 1; }
static inline uint32_t mesh_he_edge(uint32_t h) { return h >> 1; }
static inline uint32_t mesh_he_from(const mesh *m, uint32_t h) { return m->he_to[h ^ 1u]; }
static inline int mesh_he_is_boundary(const mesh *m, uint32_t h) { return m->he_face[h] == MESH_NONE; }
/* Make b follow a in their loop (next of a, prev of b). */
static inline void mesh_he_link(mesh *m, uint32_t a, uint32_t b)
{
    m->he_next[a] = b;
    m->he_prev[b] = a;
}
static inline size_t mesh_edge_slots(const mesh *m) { return m->nh / 2; }
static inline int mesh_vertex_deleted(const mesh *m, uint32_t v) { return (m->vflags[v] & MESH_DELETED) != 0; }
static inline int mesh_edge_deleted(const mesh *m, uint32_t e) { return (m->eflags[e] & MESH_DELETED) != 0; }
static inline int mesh_face_deleted(const mesh *m, uint32_t f) { return (m->fflags[f] & MESH_DELETED) != 0; }

/* Circulators. MESH_FOR_VERTEX_OUT visits every outgoing halfedge of v
 * (all fans); MESH_FOR_FACE_HE every halfedge of face f in order. Both
 * assume a valid mesh (mesh_validate) and must not be used while editing
 * the connectivity they walk. */
#define MESH_FOR_VERTEX_OUT(m, v, h)                                                               \
    for (uint32_t h##_0 = (m)->vhe[v], h = h##_0, h##_go = (h != MESH_NONE); h##_go;              \
         h = mesh_opp((m)->he_prev[h]), h##_go = (h != h##_0))
#define MESH_FOR_FACE_HE(m, f, h)                                                                  \
    for (uint32_t h##_0 = (m)->fhe[f], h = h##_0, h##_go = 1; h##_go;                             \
         h = (m)->he_next[h], h##_go = (h != h##_0))

/* An empty mesh. mesh_free releases everything and leaves an empty mesh. */
void mesh_init(mesh *m);
void mesh_free(mesh *m);

/* Build m (which must be empty) from nv vertices and nf polygons given CSR
 * style: face i has corners face_verts[face_start[i] .. face_start[i+1]-1],
 * counter-clockwise. x is 3 * nv; rest is 2 * nv, or NULL to take x and y.
 * Rejects out-of-range or repeated corners, faces of fewer than 3 corners,
 * edges in three or more faces (non-manifold), edges used twice in the same
 * direction (inconsistent orientation), and non-finite coordinates, naming
 * the face; m stays empty on any error. */
int mesh_build(mesh *m, size_t nv, const double *x, const double *rest, size_t nf,
               const size_t *face_start, const uint32_t *face_verts, kiri_error *err);

/* Deep copy; dst must be empty. */
int mesh_copy(mesh *dst, const mesh *src, kiri_error *err);

/* Growing the arrays for edit operations. Each returns the new index (for
 * an edge: its first halfedge, even) with connectivity set to MESH_NONE, or
 * MESH_NONE when memory runs out (nothing changed). */
int mesh_reserve(mesh *m, size_t nv, size_t ne, size_t nf);
uint32_t mesh_add_vertex(mesh *m, const double x[3], const double rest[2]);
uint32_t mesh_add_edge(mesh *m);
uint32_t mesh_add_face(mesh *m);
/* Mark deleted (the connectivity pointing at them is the caller's business). */
void mesh_delete_vertex(mesh *m, uint32_t v);
void mesh_delete_edge(mesh *m, uint32_t e);
void mesh_delete_face(mesh *m, uint32_t f);

/* Drop deleted elements, keeping order. map (may be NULL) receives the
 * old->new maps; free them with mesh_remap_free. */
int mesh_compact(mesh *m, mesh_remap *map, kiri_error *err);
void mesh_remap_free(mesh_remap *map);
int mesh_is_compact(const mesh *m);

/* Counts of live elements. */
static inline size_t mesh_n_vertices(const mesh *m) { return m->live_v; }
static inline size_t mesh_n_edges(const mesh *m) { return m->live_e; }
static inline size_t mesh_n_faces(const mesh *m) { return m->live_f; }
/* V - E + F over live elements. */
long mesh_euler(const mesh *m);

int mesh_vertex_is_boundary(const mesh *m, uint32_t v);
int mesh_edge_is_boundary(const mesh *m, uint32_t e);
size_t mesh_vertex_valence(const mesh *m, uint32_t v);
size_t mesh_face_degree(const mesh *m, uint32_t f);
/* Number of fans of faces meeting at v (2 or more at a hinge). */
size_t mesh_vertex_fans(const mesh *m, uint32_t v);

double mesh_edge_length(const mesh *m, uint32_t e);
double mesh_edge_rest_length(const mesh *m, uint32_t e);
/* Area of the (possibly non-planar) polygon: half the norm of its vector area. */
double mesh_face_area(const mesh *m, uint32_t f);
/* Signed area in the rest plane (positive when counter-clockwise). */
double mesh_face_rest_area(const mesh *m, uint32_t f);
double mesh_total_area(const mesh *m);
double mesh_total_rest_area(const mesh *m);
double mesh_mean_edge_rest_length(const mesh *m);

/* Bounding boxes of the live vertices; both 0 for an empty mesh. */
void mesh_bbox(const mesh *m, double lo[3], double hi[3]);
void mesh_rest_bbox(const mesh *m, double lo[2], double hi[2]);
/* Nearest live vertex to a point (MESH_NONE for an empty mesh). */
uint32_t mesh_nearest_vertex(const mesh *m, const double p[3]);
uint32_t mesh_nearest_rest_vertex(const mesh *m, const double p[2]);

/* Connected components through shared vertices (a hinged sheet is one).
 * comp (may be NULL) receives nv entries: the component of each vertex slot,
 * MESH_NONE for deleted ones. Returns the count; isolated vertices count. */
size_t mesh_components(const mesh *m, uint32_t *comp);
size_t mesh_count_components(const mesh *m); /* 0 on out of memory too */

/* Boundary loops; free with mesh_loops_free. */
int mesh_boundary_loops(const mesh *m, mesh_loops *out, kiri_error *err);
void mesh_loops_free(mesh_loops *l);
size_t mesh_count_boundary_loops(const mesh *m);

/* Check every invariant; KIRI_OK, or KIRI_ERR_TOPOLOGY with a message naming
 * the invariant and the element ("next/prev: halfedge 12 ..."). */
int mesh_validate(const mesh *m, kiri_error *err);

/* Debug builds (KIRI_DEBUG: `make DEBUG=1`, and `make check`): every edit
 * ends by asserting that the mesh is valid. MESH_DEBUG_CHECK runs every
 * mesh_validate check; it ends the edits that cost O(mesh) anyway
 * (combine, glue, cut_along, compact, map_apply). The O(1) and O(valence)
 * edits end with MESH_DEBUG_CHECK_AT(m, verts, n), which runs the full
 * check on a mesh of at most MESH_DEBUG_FULL_MAX halfedges and otherwise
 * checks the invariants around the n vertices the edit touched (their
 * cycles, halfedges and face loops), so that a walk of thousands of splits
 * on a large sheet stays linear. Other builds: nothing. */
#define MESH_DEBUG_FULL_MAX 8192
#ifdef KIRI_DEBUG
void mesh_debug_check(const mesh *m);
void mesh_debug_check_at(const mesh *m, const uint32_t *verts, size_t n);
#define MESH_DEBUG_CHECK(m) mesh_debug_check(m)
#define MESH_DEBUG_CHECK_AT(m, verts, n) mesh_debug_check_at((m), (verts), (n))
#else
#define MESH_DEBUG_CHECK(m) ((void)0)
#define MESH_DEBUG_CHECK_AT(m, verts, n) ((void)0)
#endif

/* Relink the boundary halfedges around vertex v so that its outgoing
 * halfedges form a single cycle through all its fans, and vhe[v] is a
 * boundary halfedge when v has one. out lists every outgoing halfedge of v
 * (he_to[opp(h)] == v for each), in any order, as the faces now stand; the
 * face loops (next/prev inside faces) must already be right. Edit operations
 * call it after changing the faces around v. Returns KIRI_OK, or
 * KIRI_ERR_TOPOLOGY when the halfedges at v are inconsistent. */
int mesh_relink_vertex(mesh *m, uint32_t v, const uint32_t *out, size_t n, kiri_error *err);
/* The same with caller scratch of 2 * n entries, so that it never allocates
 * (edits reserve everything before their first change). */
int mesh_relink_vertex_scratch(mesh *m, uint32_t v, const uint32_t *out, size_t n,
                               uint32_t *scratch, kiri_error *err);

#endif
