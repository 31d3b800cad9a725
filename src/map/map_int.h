/* map_int.h - internal to the pattern mapper (map*.c): the face grid of the
 * rest plane, visit stamps, small vectors, rest-plane geometry, the stages. */
#ifndef KIRI_MAP_INT_H
#define KIRI_MAP_INT_H

#include "base/error.h"
#include "mesh/mesh.h"

#include <stddef.h>
#include <stdint.h>

/* A growable array of uint32_t. */
typedef struct map_vec {
    uint32_t *a;
    size_t n, cap;
} map_vec;

int map_vec_push(map_vec *v, uint32_t x);
void map_vec_free(map_vec *v);

/* Visit marks without clearing: slot i is marked when s[i] == cur. */
typedef struct map_stamp {
    uint32_t *s;
    size_t cap;
    uint32_t cur;
} map_stamp;

/* Make room for n slots (new ones unmarked). 0 or -1 (out of memory). */
int map_stamp_reserve(map_stamp *st, size_t n);
/* Start a new round: every slot unmarked. */
void map_stamp_next(map_stamp *st);
/* Mark slot i; returns 1 when it was already marked this round. */
static inline int map_stamp_seen(map_stamp *st, uint32_t i)
{
    if (st->s[i] == st->cur)
        return 1;
    st->s[i] = st->cur;
    return 0;
}
void map_stamp_free(map_stamp *st);

/* Uniform grid over the rest plane; each cell lists the faces whose rest
 * bounding box overlaps it (a face split later may stay listed in cells its
 * halves no longer reach: lists are supersets). */
typedef struct map_grid {
    double x0, y0, cell;
    size_t nx, ny;
    uint32_t *head; /* nx * ny: first entry of each cell, MESH_NONE */
    struct map_gent {
        uint32_t next, face;
    } *ent; /* entry pool: the cells' linked lists */
    size_t n, cap;
} map_grid;

/* Build over m's live faces, about one face per cell. */
int map_grid_build(map_grid *g, const mesh *m);
/* List face f in the cells its rest bounding box overlaps. */
int map_grid_add_face(map_grid *g, const mesh *m, uint32_t f);
void map_grid_free(map_grid *g);

/* Append to out every face listed in a cell that the segment p-q, thickened
 * by r, passes through, each once (fs marks faces; it must have a slot per
 * face and is advanced to a new round here). */
int map_grid_segment_faces(const map_grid *g, const double p[2], const double q[2], double r,
                           map_stamp *fs, map_vec *out);
/* The live vertex of a face nearest to p (MESH_NONE when the mesh has no
 * faces). fs as above. */
uint32_t map_grid_nearest_vertex(const map_grid *g, const mesh *m, const double p[2],
                                 map_stamp *fs);
/* A face containing p (even-odd), MESH_NONE when p is outside every face. */
uint32_t map_grid_face_at(const map_grid *g, const mesh *m, const double p[2]);

/* Distance from p to segment a-b; *u (may be NULL) receives the parameter
 * of the nearest point, in [0, 1]. */
double map_seg_dist(const double p[2], const double a[2], const double b[2], double *u);
/* 1 when p lies inside face f's rest polygon (even-odd). */
int map_point_in_face(const mesh *m, uint32_t f, const double p[2]);
/* Distance from p to the outline of face f in the rest plane. */
double map_face_outline_dist(const mesh *m, uint32_t f, const double p[2]);

/* Clamp workspace, reused across polylines on one mesh. */
typedef struct map_clamp_ws {
    double *g;       /* cost from the leg's source */
    uint32_t *pred;  /* halfedge arriving at each vertex */
    map_stamp seen;  /* g and pred are valid this leg */
    map_stamp done;  /* settled this leg */
    map_stamp fs;    /* faces, for nearest-vertex queries */
    size_t cap_v;
    struct map_hent {
        double k;
        uint32_t v;
    } *heap; /* binary min-heap of (key, vertex) */
    size_t hn, hcap;
} map_clamp_ws;

void map_clamp_ws_free(map_clamp_ws *ws);
/* Clamp one polyline (see map_clamp_polyline), appending its edges to out.
 * On a leg with no path: KIRI_ERR_TOPOLOGY with message "leg K: ...". */
int map_clamp_run(map_clamp_ws *ws, const mesh *m, const map_grid *g, const double *pts,
                  size_t n, int closed, double weight, map_vec *out, kiri_error *err);

/* Walk state over the mesh being edited (map_walk.c). tags has one byte per
 * edge slot: MAP_TAG_CUT / MAP_TAG_FOLD. */
enum { MAP_TAG_CUT = 1, MAP_TAG_FOLD = 2 };

typedef struct map_walk {
    mesh *m;
    map_grid grid;
    double snap;      /* absolute, rest-plane units */
    double eps;       /* coincidence distance for grouping vertices */
    size_t nv_orig;   /* vertices before the walk: indices below were not inserted */
    uint8_t *tags;
    size_t cap_tags;
    map_stamp fs, vs, es;
    map_vec faces;    /* scratch */
    map_vec kfaces;   /* scratch of map_keep.c */
    int keep;         /* run map_keep_polyline first (map_options.keep) */
    uint8_t *pin;     /* per vertex slot: on a curve already, never moved again */
    size_t cap_pin;
    double L;         /* mean edge rest length of the mesh walked */
    double area_med;  /* median rest area of its faces (the sliver bound's unit) */
    /* counters */
    size_t crossings, snapped, face_splits, gaps;
    size_t relocated, corners; /* vertices moved onto a curve; vertices put at corners */
    size_t unresolved;         /* pieces of curves too short to resolve */
    double unresolved_len, unresolved_min;
} map_walk;

/* Walk mode's fidelity step (map_keep.c), run by map_walk_polyline before
 * the walk: put a vertex at each corner of the polyline (moving a nearby
 * vertex there, or poking the face), then move the vertices near the curve
 * onto it (map.h gives the rule and the tolerances). */
int map_keep_polyline(map_walk *w, const double *pts, size_t n, int closed, kiri_error *err);
/* After the walk of that polyline: the vertices near it on no curve with a
 * sliver next to them move off it to where their faces are best shaped. */
int map_keep_smooth(map_walk *w, const double *pts, size_t n, int closed, kiri_error *err);

int map_walk_init(map_walk *w, mesh *m, double snap);
void map_walk_free(map_walk *w);
/* Grow tags and stamps to the mesh's current slot counts (new tags 0). */
int map_walk_sync(map_walk *w);
/* Walk one polyline (rest-plane points) and tag the edges along it with tag;
 * *n_edges receives how many edges it tagged (counting repeats). */
int map_walk_polyline(map_walk *w, const double *pts, size_t n, int closed, uint8_t tag,
                      size_t *n_edges, kiri_error *err);

#endif
