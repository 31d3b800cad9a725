/* map_walk.c - walk mode: a polyline traced segment by segment through the
 * rest plane, inserting a vertex at each edge crossing and an edge across each face. */
#include "map_int.h"

#include "alloc.h"
#include "mesh_edit.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Where a segment meets the mesh: at vertex v, or across edge e at parameter
 * t (from the from-vertex of halfedge 2e) until the edge is split. u is the
 * parameter along the segment. */
typedef struct hit {
    double u, t;
    uint32_t v, e;
} hit;

typedef struct hitvec {
    hit *a;
    size_t n, cap;
} hitvec;

static int hit_push(hitvec *hv, hit h)
{
    if (kiri_grow((void **)&hv->a, &hv->cap, hv->n + 1, sizeof *hv->a))
        return -1;
    hv->a[hv->n++] = h;
    return 0;
}

int map_walk_sync(map_walk *w)
{
    mesh *m = w->m;
    size_t ne = mesh_edge_slots(m);
    if (ne > w->cap_tags) { /* geometric growth: edges come one split at a time */
        size_t old = w->cap_tags;
        if (kiri_grow((void **)&w->tags, &w->cap_tags, ne, 1))
            return -1;
        memset(w->tags + old, 0, w->cap_tags - old);
    }
    if (map_stamp_reserve(&w->vs, m->nv) || map_stamp_reserve(&w->es, ne) ||
        map_stamp_reserve(&w->fs, m->nf))
        return -1;
    return 0;
}

int map_walk_init(map_walk *w, mesh *m, double snap)
{
    memset(w, 0, sizeof *w);
    w->m = m;
    w->nv_orig = m->nv;
    double L = mesh_mean_edge_rest_length(m);
    w->eps = 1e-9 * (L > 0 ? L : 1.0);
    w->snap = snap > w->eps ? snap : w->eps;
    if (map_grid_build(&w->grid, m) || map_walk_sync(w)) {
        map_walk_free(w);
        return -1;
    }
    return 0;
}

void map_walk_free(map_walk *w)
{
    if (!w)
        return;
    map_grid_free(&w->grid);
    kiri_free(w->tags);
    map_stamp_free(&w->fs);
    map_stamp_free(&w->vs);
    map_stamp_free(&w->es);
    map_vec_free(&w->faces);
    memset(w, 0, sizeof *w);
}

static double cross2(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }

static int cmp_edge_hits(const void *pa, const void *pb)
{
    const hit *a = pa, *b = pb;
    if (a->e != b->e)
        return a->e < b->e ? -1 : 1;
    return a->t < b->t ? -1 : a->t > b->t ? 1 : 0;
}

static int cmp_u(const void *pa, const void *pb)
{
    const hit *a = pa, *b = pb;
    if (a->u != b->u)
        return a->u < b->u ? -1 : 1;
    return a->v < b->v ? -1 : a->v > b->v ? 1 : 0;
}

/* Collect the hits of segment p-q: vertices within snap of it, proper edge
 * crossings farther than snap from both ends of the edge, and the segment's
 * own ends when they lie on an edge's interior: within end_tol[0] (for p) or
 * end_tol[1] (for q) of it. The open ends of a polyline get the snap
 * distance (a cut drawn to end on the border reaches it), the corners
 * between segments only rounding room, so that inserted vertices stay on
 * the curve. */
static int segment_hits(map_walk *w, const double p[2], const double q[2],
                        const double end_tol[2], hitvec *vh, hitvec *eh)
{
    mesh *m = w->m;
    double snap = w->snap;
    w->faces.n = 0;
    if (map_grid_segment_faces(&w->grid, p, q, snap + w->eps, &w->fs, &w->faces))
        return -1;
    map_stamp_next(&w->vs);
    map_stamp_next(&w->es);
    double dx = q[0] - p[0], dy = q[1] - p[1];
    double dl = hypot(dx, dy);
    for (size_t i = 0; i < w->faces.n; i++) {
        uint32_t f = w->faces.a[i];
        MESH_FOR_FACE_HE(m, f, h)
        {
            uint32_t v = m->he_to[h];
            if (!map_stamp_seen(&w->vs, v)) {
                double u;
                if (map_seg_dist(&m->rest[2 * v], p, q, &u) <= snap &&
                    hit_push(vh, (hit){u, 0, v, MESH_NONE}))
                    return -1;
            }
            uint32_t e = mesh_he_edge(h);
            if (map_stamp_seen(&w->es, e))
                continue;
            const double *a = &m->rest[2 * mesh_he_from(m, mesh_edge_he(e))];
            const double *b = &m->rest[2 * m->he_to[mesh_edge_he(e)]];
            double ex = b[0] - a[0], ey = b[1] - a[1];
            double el = hypot(ex, ey);
            if (!(el > 0))
                continue;
            double den = cross2(dx, dy, ex, ey);
            if (fabs(den) > 1e-12 * dl * el) {
                double apx = a[0] - p[0], apy = a[1] - p[1];
                double u = cross2(apx, apy, ex, ey) / den;
                double t = cross2(apx, apy, dx, dy) / den;
                if (u >= -1e-12 && u <= 1 + 1e-12 && t > 0 && t < 1 && t * el > snap &&
                    (1 - t) * el > snap) {
                    u = u < 0 ? 0 : u > 1 ? 1 : u;
                    if (hit_push(eh, (hit){u, t, MESH_NONE, e}))
                        return -1;
                    continue;
                }
            }
            /* an end of the segment on (or within snap of) the edge's interior */
            for (int end = 0; end < 2; end++) {
                const double *c = end ? q : p;
                double t;
                if (map_seg_dist(c, a, b, &t) <= end_tol[end] && t * el > snap &&
                    (1 - t) * el > snap &&
                    hit_push(eh, (hit){(double)end, t, MESH_NONE, e}))
                    return -1;
            }
        }
    }
    return 0;
}

/* Split the crossed edges (hits sorted by edge then t; hits on one edge
 * closer than snap merged) and turn edge hits into vertex hits. */
static int split_hits(map_walk *w, hitvec *eh, hitvec *vh, kiri_error *err)
{
    mesh *m = w->m;
    if (eh->n > 1)
        qsort(eh->a, eh->n, sizeof *eh->a, cmp_edge_hits);
    size_t i = 0;
    while (i < eh->n) {
        uint32_t e = eh->a[i].e, cur = e;
        double el = mesh_edge_rest_length(m, e);
        double t_lo = 0, last_t = -1;
        for (; i < eh->n && eh->a[i].e == e; i++) {
            hit h = eh->a[i];
            if (last_t >= 0 && (h.t - last_t) * el <= w->snap)
                continue; /* the same point found twice */
            uint32_t nv, ne;
            int rc = mesh_split_edge(m, cur, (h.t - t_lo) / (1 - t_lo), &nv, &ne, err);
            if (rc)
                return rc;
            if (map_walk_sync(w))
                return kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0,
                                      "out of memory walking a curve");
            w->tags[ne] = w->tags[cur];
            w->crossings++;
            h.v = nv;
            if (hit_push(vh, h))
                return kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0,
                                      "out of memory walking a curve");
            cur = ne; /* 2ne runs from the new vertex to the old far end */
            t_lo = h.t;
            last_t = h.t;
        }
    }
    return KIRI_OK;
}

static void tag_edge(map_walk *w, uint32_t e, uint8_t tag, size_t *n_edges)
{
    w->tags[e] |= tag;
    (*n_edges)++;
}

/* Join u to w by an edge inside the sheet: an existing edge, or a new one
 * across a face having both as corners and containing mid (a point of the
 * curve between them). 1 joined, 0 not (no such face), < 0 error. */
static int join(map_walk *w, uint32_t u, uint32_t v, const double mid[2], uint8_t tag,
                size_t *n_edges, kiri_error *err)
{
    mesh *m = w->m;
    if (u == v)
        return 1;
    uint32_t along = MESH_NONE, face = MESH_NONE;
    MESH_FOR_VERTEX_OUT(m, u, h)
    {
        if (m->he_to[h] == v) {
            along = h;
            break;
        }
    }
    if (along != MESH_NONE) {
        uint32_t f0 = m->he_face[along], f1 = m->he_face[mesh_opp(along)];
        if (map_seg_dist(mid, &m->rest[2 * u], &m->rest[2 * v], NULL) <= w->snap + w->eps ||
            (f0 != MESH_NONE && map_point_in_face(m, f0, mid)) ||
            (f1 != MESH_NONE && map_point_in_face(m, f1, mid))) {
            tag_edge(w, mesh_he_edge(along), tag, n_edges);
            return 1;
        }
        return 0;
    }
    MESH_FOR_VERTEX_OUT(m, u, h)
    {
        uint32_t f = m->he_face[h];
        if (f == MESH_NONE)
            continue;
        int has = 0;
        MESH_FOR_FACE_HE(m, f, g)
        {
            if (m->he_to[g] == v) {
                has = 1;
                break;
            }
        }
        if (has &&
            (map_point_in_face(m, f, mid) || map_face_outline_dist(m, f, mid) <= w->snap)) {
            face = f;
            break;
        }
    }
    if (face == MESH_NONE)
        return 0;
    uint32_t ne, nf;
    int rc = mesh_split_face(m, face, u, v, &ne, &nf, err);
    if (rc)
        return rc;
    if (map_walk_sync(w) || map_grid_add_face(&w->grid, m, nf))
        return kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory walking a curve");
    w->face_splits++;
    tag_edge(w, ne, tag, n_edges);
    return 1;
}

/* A run of hits at one place: usually one vertex, several when the mesh has
 * coincident vertices (the two lips of an existing cut). */
typedef struct group {
    uint32_t v[8];
    size_t n;
    double s; /* arc length along the polyline */
} group;

/* The point at arc length s along the polyline (cum[k]: length up to point k). */
static void point_at(const double *pts, const double *cum, size_t npts, double s, double out[2])
{
    size_t lo = 0, hi = npts - 1; /* find k with cum[k] <= s < cum[k+1] */
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (cum[mid] <= s)
            lo = mid;
        else
            hi = mid;
    }
    double len = cum[lo + 1] - cum[lo];
    double t = len > 0 ? (s - cum[lo]) / len : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    const double *a = &pts[2 * lo], *b = &pts[2 * lo + 2];
    out[0] = a[0] + t * (b[0] - a[0]);
    out[1] = a[1] + t * (b[1] - a[1]);
}

/* Join every vertex pair between two groups until one pair joins. */
static int join_groups(map_walk *w, const group *a, const group *b, const double mid[2],
                       uint8_t tag, size_t *n_edges, kiri_error *err)
{
    for (size_t i = 0; i < a->n; i++)
        for (size_t j = 0; j < b->n; j++) {
            int r = join(w, a->v[i], b->v[j], mid, tag, n_edges, err);
            if (r)
                return r < 0 ? r : KIRI_OK;
        }
    if (map_grid_face_at(&w->grid, w->m, mid) != MESH_NONE)
        w->gaps++;
    return KIRI_OK;
}

int map_walk_polyline(map_walk *w, const double *pts_in, size_t n, int closed, uint8_t tag,
                      size_t *n_edges, kiri_error *err)
{
    int rc = KIRI_OK;
    mesh *m = w->m;
    hitvec vh = {0}, eh = {0};
    double *pts = NULL, *cum = NULL;
    *n_edges = 0;
    if (n < 2)
        return KIRI_OK;
    size_t np = closed ? n + 1 : n; /* a closed polyline repeats its first point */
    pts = kiri_malloc(2 * np * sizeof *pts);
    cum = kiri_malloc(np * sizeof *cum);
    if (!pts || !cum) {
        rc = kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory walking a curve");
        goto out;
    }
    memcpy(pts, pts_in, 2 * n * sizeof *pts);
    if (closed) {
        pts[2 * n] = pts_in[0];
        pts[2 * n + 1] = pts_in[1];
    }
    cum[0] = 0;
    for (size_t k = 1; k < np; k++)
        cum[k] = cum[k - 1] + hypot(pts[2 * k] - pts[2 * k - 2], pts[2 * k + 1] - pts[2 * k - 1]);
    double total = cum[np - 1];

    group prev = {{0}, 0, 0}, first = {{0}, 0, 0};
    int have_prev = 0;
    for (size_t k = 0; k + 1 < np; k++) {
        const double *p = &pts[2 * k], *q = &pts[2 * k + 2];
        double seglen = cum[k + 1] - cum[k];
        if (!(seglen > 0))
            continue;
        vh.n = eh.n = 0;
        double end_tol[2] = {!closed && k == 0 ? w->snap : w->eps,
                             !closed && k + 2 == np ? w->snap : w->eps};
        if (segment_hits(w, p, q, end_tol, &vh, &eh)) {
            rc = kiri_error_set(err, KIRI_ERR_NOMEM, NULL, 0, 0, "out of memory walking a curve");
            goto out;
        }
        if ((rc = split_hits(w, &eh, &vh, err)))
            goto out;
        if (vh.n > 1)
            qsort(vh.a, vh.n, sizeof *vh.a, cmp_u);
        size_t i = 0;
        while (i < vh.n) {
            group g = {{0}, 0, cum[k] + vh.a[i].u * seglen};
            const double *r0 = &m->rest[2 * vh.a[i].v];
            for (; i < vh.n; i++) {
                const double *r = &m->rest[2 * vh.a[i].v];
                if (g.n && (g.n == 8 || hypot(r[0] - r0[0], r[1] - r0[1]) > w->eps))
                    break;
                g.v[g.n++] = vh.a[i].v;
            }
            if (have_prev && prev.n == g.n && !memcmp(prev.v, g.v, g.n * sizeof g.v[0]))
                continue; /* the corner between two segments, seen from both */
            if (g.v[0] < w->nv_orig)
                w->snapped++;
            if (have_prev) {
                double mid[2];
                point_at(pts, cum, np, 0.5 * (prev.s + g.s), mid);
                if ((rc = join_groups(w, &prev, &g, mid, tag, n_edges, err)))
                    goto out;
            } else {
                first = g;
            }
            prev = g;
            have_prev = 1;
        }
    }
    if (closed && have_prev && !(prev.n == first.n && !memcmp(prev.v, first.v, prev.n * 4))) {
        double s = 0.5 * (prev.s + first.s + total), mid[2];
        if (s > total)
            s -= total;
        point_at(pts, cum, np, s, mid);
        if ((rc = join_groups(w, &prev, &first, mid, tag, n_edges, err)))
            goto out;
    }
out:
    kiri_free(vh.a);
    kiri_free(eh.a);
    kiri_free(pts);
    kiri_free(cum);
    return rc;
}
