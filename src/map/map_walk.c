/* map_walk.c - walk mode: a polyline traced segment by segment through the
 * rest plane, inserting a vertex at each edge crossing and an edge across each face. */
#include "map/map.h"
#include "map/map_int.h"

#include "base/alloc.h"
#include "base/vec3.h"
#include "mesh/mesh_edit.h"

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
    if (m->nv > w->cap_pin) {
        size_t old = w->cap_pin;
        if (kiri_grow((void **)&w->pin, &w->cap_pin, m->nv, 1))
            return -1;
        memset(w->pin + old, 0, w->cap_pin - old);
    }
    if (map_stamp_reserve(&w->vs, m->nv) || map_stamp_reserve(&w->es, ne) ||
        map_stamp_reserve(&w->fs, m->nf))
        return -1;
    return 0;
}

static int cmp_double(const void *pa, const void *pb)
{
    double a = *(const double *)pa, b = *(const double *)pb;
    return a < b ? -1 : a > b ? 1 : 0;
}

/* The median rest area of m's live faces (0 for none). */
static int median_face_area(const mesh *m, double *med)
{
    *med = 0;
    double *a = kiri_malloc((m->nf ? m->nf : 1) * sizeof *a);
    if (!a)
        return -1;
    size_t n = 0;
    for (uint32_t f = 0; f < m->nf; f++)
        if (!mesh_face_deleted(m, f))
            a[n++] = mesh_face_rest_area(m, f);
    if (n) {
        qsort(a, n, sizeof *a, cmp_double);
        *med = n % 2 ? a[n / 2] : 0.5 * (a[n / 2 - 1] + a[n / 2]);
    }
    kiri_free(a);
    return 0;
}

int map_walk_init(map_walk *w, mesh *m, double snap)
{
    memset(w, 0, sizeof *w);
    w->m = m;
    w->nv_orig = m->nv;
    double L = mesh_mean_edge_rest_length(m);
    w->L = L > 0 ? L : 1.0;
    w->eps = 1e-9 * w->L;
    w->snap = snap > w->eps ? snap : w->eps;
    w->unresolved_min = INFINITY;
    if (median_face_area(m, &w->area_med))
        return -1;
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
    kiri_free(w->pin);
    map_vec_free(&w->kfaces);
    map_stamp_free(&w->fs);
    map_stamp_free(&w->vs);
    map_stamp_free(&w->es);
    map_vec_free(&w->faces);
    memset(w, 0, sizeof *w);
}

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
    /* keeping the drawing: a vertex within MAP_KEEP_VSNAP of the curve (one
     * that could not move onto it) is used rather than a split next to it */
    double vsnap = w->keep && MAP_KEEP_VSNAP * w->L > snap ? MAP_KEEP_VSNAP * w->L : snap;
    double near = w->keep ? MAP_KEEP_NEAR * w->L : 0;
    w->faces.n = 0;
    if (map_grid_segment_faces(&w->grid, p, q, vsnap + w->eps, &w->fs, &w->faces))
        return -1;
    map_stamp_next(&w->vs);
    map_stamp_next(&w->es);
    double dx = q[0] - p[0], dy = q[1] - p[1];
    double dl = hypot(dx, dy);
    hit best[2] = {{0, 0, MESH_NONE, MESH_NONE}, {0, 0, MESH_NONE, MESH_NONE}};
    double best_d[2] = {INFINITY, INFINITY};
    int best_in[2] = {-1, -1};
    for (size_t i = 0; i < w->faces.n; i++) {
        uint32_t f = w->faces.a[i];
        MESH_FOR_FACE_HE(m, f, h)
        {
            uint32_t v = m->he_to[h];
            if (!map_stamp_seen(&w->vs, v)) {
                double u;
                if (map_seg_dist(&m->rest[2 * v], p, q, &u) <= vsnap &&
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
                    (1 - t) * el > snap &&
                    !(t * el < near && map_seg_dist(a, p, q, NULL) <= vsnap) &&
                    !((1 - t) * el < near && map_seg_dist(b, p, q, NULL) <= vsnap)) {
                    u = u < 0 ? 0 : u > 1 ? 1 : u;
                    if (hit_push(eh, (hit){u, t, MESH_NONE, e}))
                        return -1;
                    continue;
                }
            }
            /* an end of the segment on (or within end_tol of) the edge's interior:
             * keep one edge for each end, the nearest of those bounding a face
             * that holds the end, else the nearest (the end is off the sheet):
             * coincident edges (a hinged sheet, an earlier cut) then pick the
             * side the curve is on */
            for (int end = 0; end < 2; end++) {
                const double *c = end ? q : p;
                double t, dist = map_seg_dist(c, a, b, &t);
                if (!(dist <= end_tol[end]) || t * el <= snap || (1 - t) * el <= snap)
                    continue;
                uint32_t f0 = m->he_face[mesh_edge_he(e)], f1 = m->he_face[mesh_edge_he(e) + 1];
                int in = (f0 != MESH_NONE && map_point_in_face(m, f0, c)) ||
                         (f1 != MESH_NONE && map_point_in_face(m, f1, c));
                if (in > best_in[end] || (in == best_in[end] && dist < best_d[end])) {
                    best_in[end] = in;
                    best_d[end] = dist;
                    best[end] = (hit){(double)end, t, MESH_NONE, e};
                }
            }
        }
    }
    for (int end = 0; end < 2; end++)
        if (best[end].e != MESH_NONE && hit_push(eh, best[end]))
            return -1;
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
                return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
            w->tags[ne] = w->tags[cur];
            w->crossings++;
            h.v = nv;
            if (hit_push(vh, h))
                return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
            cur = ne; /* 2ne runs from the new vertex to the old far end */
            t_lo = h.t;
            last_t = h.t;
        }
    }
    return KIRI_OK;
}

static void tag_edge(map_walk *w, uint32_t e, uint8_t tag, size_t *n_edges)
{
    if (e == MESH_NONE)
        return;
    w->tags[e] |= tag;
    (*n_edges)++;
}

/* mid strictly inside face f: the even-odd test alone may count a point on
 * the outline as inside, and a face split through such a point would be
 * degenerate. */
static int inside_face(const map_walk *w, uint32_t f, const double p[2])
{
    return f != MESH_NONE && map_point_in_face(w->m, f, p) &&
           map_face_outline_dist(w->m, f, p) > w->eps;
}

/* Join u to w by an edge inside the sheet: an existing edge, or a new one
 * across a face having both as corners and containing mid (a point of the
 * curve between them). 2 joined for sure (u == v, mid inside a face next to
 * the edge), 1 joined only because mid lies within snap of an existing edge
 * (nothing is changed then), 0 not (no such face), < 0 error; *edge: the
 * edge, MESH_NONE when u == v. */
static int join(map_walk *w, uint32_t u, uint32_t v, const double mid[2], int dry,
                uint8_t tag, size_t *n_edges, uint32_t *edge, kiri_error *err)
{
    mesh *m = w->m;
    *edge = MESH_NONE;
    if (u == v)
        return 2;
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
        *edge = mesh_he_edge(along);
        if (inside_face(w, f0, mid) || inside_face(w, f1, mid))
            return 2;
        if (map_seg_dist(mid, &m->rest[2 * u], &m->rest[2 * v], NULL) <= w->snap + w->eps)
            return 1;
        *edge = MESH_NONE;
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
        if (has && inside_face(w, f, mid)) {
            face = f;
            break;
        }
    }
    if (face == MESH_NONE)
        return 0;
    if (dry) /* only asked whether it would join */
        return 2;
    /* The curve may enter and leave the face on one straight side (a corner
     * of it inside the face): a chord would then run along that side and
     * leave a degenerate or sliver face. Follow the side instead when every
     * corner on it between u and v lies within snap of the chord. */
    for (int side = 0; side < 2; side++) {
        uint32_t a = side ? v : u, b = side ? u : v, h0 = MESH_NONE;
        MESH_FOR_FACE_HE(m, face, g)
        {
            if (mesh_he_from(m, g) == a) {
                h0 = g;
                break;
            }
        }
        int flat = 1;
        for (uint32_t g = h0; m->he_to[g] != b; g = m->he_next[g])
            if (map_seg_dist(&m->rest[2 * m->he_to[g]], &m->rest[2 * u], &m->rest[2 * v], NULL) >
                w->snap) {
                flat = 0;
                break;
            }
        if (flat) {
            for (uint32_t g = h0;; g = m->he_next[g]) {
                tag_edge(w, mesh_he_edge(g), tag, n_edges);
                if (m->he_to[g] == b)
                    break;
            }
            return 2;
        }
    }
    uint32_t ne, nf;
    int rc = mesh_split_face(m, face, u, v, &ne, &nf, err);
    if (rc)
        return rc;
    if (map_walk_sync(w) || map_grid_add_face(&w->grid, m, nf))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
    w->face_splits++;
    *edge = ne;
    return 2;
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

/* Join a vertex of group a to one of group b, as join: the first pair that
 * joins for sure, else the first that joins weakly (weak joins change
 * nothing, so trying on is safe). */
static int join_groups(map_walk *w, const group *a, const group *b, const double mid[2],
                       int dry, uint8_t tag, size_t *n_edges, uint32_t *edge, kiri_error *err)
{
    int best = 0;
    uint32_t best_e = MESH_NONE;
    for (size_t i = 0; i < a->n; i++)
        for (size_t j = 0; j < b->n; j++) {
            int r = join(w, a->v[i], b->v[j], mid, dry, tag, n_edges, edge, err);
            if (r < 0 || r == 2)
                return r;
            if (r == 1 && !best) {
                best = 1;
                best_e = *edge;
            }
        }
    *edge = best_e;
    return best;
}

/* A failed join counts as a gap when the curve between the two hits runs
 * inside a face, farther than snap from its outline. */
static void count_gap(map_walk *w, const double mid[2])
{
    uint32_t f = map_grid_face_at(&w->grid, w->m, mid);
    if (f != MESH_NONE && map_face_outline_dist(w->m, f, mid) > w->snap)
        w->gaps++;
}

/* 1 when two groups share a vertex: the same place. */
static int groups_meet(const group *a, const group *b)
{
    for (size_t i = 0; i < a->n; i++)
        for (size_t j = 0; j < b->n; j++)
            if (a->v[i] == b->v[j])
                return 1;
    return 0;
}

static double group_dist(const mesh *m, const group *a, const group *b)
{
    const double *p = &m->rest[2 * a->v[0]], *q = &m->rest[2 * b->v[0]];
    return hypot(p[0] - q[0], p[1] - q[1]);
}

/* The walk of one polyline: its points, and the chain of hits joined so far. */
typedef struct chain {
    map_walk *w;
    const double *pts, *cum; /* the points walked, cumulative arc lengths */
    size_t np;
    int closed;
    uint8_t tag;
    size_t *n_edges;
    group prev, prev2;  /* the chain's head and the one before it */
    int have_prev, have_prev2;
    int prev_weak;      /* the head was reached by a weak join */
    uint32_t pending;   /* edge into the head, tagged when the chain moves on */
    group alt;          /* after a failed join: the head before it */
    int have_alt;
    double alt_mid[2];  /* where that join failed */
    uint32_t first_v;
} chain;

/* Join group a to group b, testing the curve's point halfway between them. */
static int chain_join(chain *c, const group *a, const group *b, uint32_t *e, kiri_error *err)
{
    double mid[2];
    point_at(c->pts, c->cum, c->np, 0.5 * (a->s + b->s), mid);
    return join_groups(c->w, a, b, mid, 0, c->tag, c->n_edges, e, err);
}

/* Would a join to b? (2 for sure, 1 weakly, 0 not; nothing changes.) */
static int chain_could_join(chain *c, const group *a, const group *b)
{
    double mid[2];
    uint32_t e;
    size_t n = 0;
    point_at(c->pts, c->cum, c->np, 0.5 * (a->s + b->s), mid);
    return join_groups(c->w, a, b, mid, 1, c->tag, &n, &e, NULL);
}

/* Add gs[j], the next hit along the curve, to the chain (gs[j + 1] may be
 * swapped in first). Snapping and coincident edges (hinged sheets, earlier
 * cuts) can put a hit out of the curve's true order, or give a vertex the
 * curve only passes near, on a face it never enters. So:
 *  - after a failed join (alt: the head before it), g is first joined from
 *    alt, the failed hit being skipped;
 *  - a hit close by after g may come first (swap);
 *  - g may be reachable only from the hit before the head, when that lies
 *    within snap of the head or the head was reached weakly (the head was a
 *    spur: dropped, which is why the edge into the head is tagged only once
 *    the chain has moved on from it). */
static int chain_add(chain *c, group *gs, size_t j, size_t ng, kiri_error *err)
{
    map_walk *w = c->w;
    mesh *m = w->m;
    group g = gs[j];
    if (c->have_prev && groups_meet(&c->prev, &g)) {
        /* the same place again (a corner seen from both segments, or a
         * return): the chain goes on from here, with every vertex there (a
         * twin may have been inserted since) */
        for (size_t a = 0; a < g.n && c->prev.n < 8; a++) {
            size_t b = 0;
            while (b < c->prev.n && c->prev.v[b] != g.v[a])
                b++;
            if (b == c->prev.n)
                c->prev.v[c->prev.n++] = g.v[a];
        }
        c->prev.s = g.s;
        return KIRI_OK;
    }
    if (g.v[0] < w->nv_orig && !(c->closed && g.v[0] == c->first_v))
        w->snapped++; /* (a loop's return to its start is no new passage) */
    if (c->first_v == MESH_NONE)
        c->first_v = g.v[0];
    if (c->have_prev) {
        uint32_t e = MESH_NONE, ea = MESH_NONE;
        int r = 0, ra = 0, via_alt = 0;
        if (c->have_alt && (ra = chain_join(c, &c->alt, &g, &ea, err)) < 0)
            return ra;
        if (ra == 2) {
            via_alt = 1;
            c->prev = c->alt;
            r = ra;
            e = ea;
        } else {
            if ((r = chain_join(c, &c->prev, &g, &e, err)) < 0)
                return r;
            if (r == 0 && j + 1 < ng && group_dist(m, &g, &gs[j + 1]) <= 2 * w->snap) {
                if ((r = chain_join(c, &c->prev, &gs[j + 1], &e, err)) < 0)
                    return r;
                if (r > 0) { /* swap: g is visited right after */
                    group tmp = gs[j + 1];
                    gs[j + 1] = g;
                    g = tmp;
                }
            }
            if (r == 0 && ra == 1) {
                via_alt = 1;
                c->prev = c->alt;
                r = ra;
                e = ea;
            }
        }
        if (r == 0 && c->have_prev2 &&
            (c->prev_weak || group_dist(m, &c->prev2, &c->prev) <= 2 * w->snap)) {
            /* back from prev2 to g, unless the chain could not go on from g
             * while it could from the head when g is skipped */
            if (j + 1 < ng && chain_could_join(c, &c->prev2, &g) == 2 &&
                !chain_could_join(c, &g, &gs[j + 1]) &&
                chain_could_join(c, &c->prev, &gs[j + 1]) == 2)
                return KIRI_OK; /* g skipped: the head stays */
            if ((r = chain_join(c, &c->prev2, &g, &e, err)) < 0)
                return r;
            if (r == 2) {
                c->pending = MESH_NONE;
                c->prev = c->prev2;
            } else {
                r = 0; /* a weak join back is no better than skipping g */
            }
        }
        tag_edge(w, c->pending, c->tag, c->n_edges);
        c->pending = MESH_NONE;
        if (c->have_alt && !via_alt) /* the earlier failure stands */
            count_gap(w, c->alt_mid);
        c->have_alt = 0;
        c->prev_weak = r == 1;
        if (r > 0) {
            c->pending = e;
        } else {
            c->have_alt = 1;
            c->alt = c->prev;
            point_at(c->pts, c->cum, c->np, 0.5 * (c->prev.s + g.s), c->alt_mid);
        }
    }
    c->prev2 = c->prev;
    c->have_prev2 = c->have_prev;
    c->prev = g;
    c->have_prev = 1;
    return KIRI_OK;
}

/* A closed polyline is walked as an open one from a point where it meets the
 * mesh round to that point again, so that no join waits until the end (by
 * then later segments may have split the face it would cross). Fill pts
 * (n + 2 points) and set *found, or leave *found 0 when the loop meets no
 * edge and no vertex. */
static int closed_start(map_walk *w, const double *pts_in, size_t n, double *pts, int *found,
                        hitvec *vh, hitvec *eh)
{
    size_t ks = n;
    double us = 0;
    *found = 0;
    for (size_t k = 0; k < n && ks == n; k++) {
        const double *p = &pts_in[2 * k], *q = &pts_in[2 * ((k + 1) % n)];
        if (p[0] == q[0] && p[1] == q[1])
            continue;
        const double tol[2] = {w->eps, w->eps};
        vh->n = eh->n = 0;
        if (segment_hits(w, p, q, tol, vh, eh))
            return -1;
        double umin = INFINITY;
        for (size_t i = 0; i < vh->n; i++)
            umin = vh->a[i].u < umin ? vh->a[i].u : umin;
        for (size_t i = 0; i < eh->n; i++)
            umin = eh->a[i].u < umin ? eh->a[i].u : umin;
        if (umin <= 1) {
            ks = k;
            us = umin;
        }
    }
    if (ks == n)
        return 0;
    const double *p = &pts_in[2 * ks], *q = &pts_in[2 * ((ks + 1) % n)];
    pts[0] = pts[2 * (n + 1)] = p[0] + us * (q[0] - p[0]);
    pts[1] = pts[2 * (n + 1) + 1] = p[1] + us * (q[1] - p[1]);
    for (size_t i = 1; i <= n; i++) {
        pts[2 * i] = pts_in[2 * ((ks + i) % n)];
        pts[2 * i + 1] = pts_in[2 * ((ks + i) % n) + 1];
    }
    *found = 1;
    return 0;
}

int map_walk_polyline(map_walk *w, const double *pts_in, size_t n, int closed, uint8_t tag,
                      size_t *n_edges, kiri_error *err)
{
    int rc = KIRI_OK;
    mesh *m = w->m;
    hitvec vh = {0}, eh = {0};
    double *pts = NULL, *cum = NULL;
    group *gs = NULL; /* one segment's groups of hits */
    size_t ng = 0, gcap = 0;
    *n_edges = 0;
    if (n < 2)
        return KIRI_OK;
    if (w->keep && (rc = map_keep_polyline(w, pts_in, n, closed, err)))
        return rc;
    size_t np = closed ? n + 2 : n;
    pts = kiri_malloc(2 * np * sizeof *pts);
    cum = kiri_malloc(np * sizeof *cum);
    if (!pts || !cum)
        goto nomem;
    if (!closed) {
        memcpy(pts, pts_in, 2 * n * sizeof *pts);
    } else {
        int found;
        if (closed_start(w, pts_in, n, pts, &found, &vh, &eh))
            goto nomem;
        if (!found)
            goto out;
    }
    cum[0] = 0;
    for (size_t k = 1; k < np; k++)
        cum[k] = cum[k - 1] + hypot(pts[2 * k] - pts[2 * k - 2], pts[2 * k + 1] - pts[2 * k - 1]);
    chain c;
    memset(&c, 0, sizeof c);
    c.w = w;
    c.pts = pts;
    c.cum = cum;
    c.np = np;
    c.closed = closed;
    c.tag = tag;
    c.n_edges = n_edges;
    c.pending = MESH_NONE;
    c.first_v = MESH_NONE;
    for (size_t k = 0; k + 1 < np; k++) {
        const double *p = &pts[2 * k], *q = &pts[2 * k + 2];
        double seglen = cum[k + 1] - cum[k];
        if (!(seglen > 0))
            continue;
        vh.n = eh.n = 0;
        double end_tol[2] = {!closed && k == 0 ? w->snap : w->eps,
                             !closed && k + 2 == np ? w->snap : w->eps};
        if (segment_hits(w, p, q, end_tol, &vh, &eh))
            goto nomem;
        if ((rc = split_hits(w, &eh, &vh, err)))
            goto out;
        if (vh.n > 1)
            qsort(vh.a, vh.n, sizeof *vh.a, cmp_u);
        /* the segment's hits in order, coincident vertices grouped (they
         * need not be neighbours in the order: their parameters come from
         * different computations, a projection or an edge crossing) */
        ng = 0;
        for (size_t i = 0; i < vh.n; i++) {
            if (vh.a[i].v == MESH_NONE)
                continue; /* taken into an earlier group */
            if (kiri_grow((void **)&gs, &gcap, ng + 1, sizeof *gs))
                goto nomem;
            group *gg = &gs[ng++];
            gg->n = 0;
            gg->s = cum[k] + vh.a[i].u * seglen;
            const double *r0 = &m->rest[2 * vh.a[i].v];
            for (size_t i2 = i; i2 < vh.n && gg->n < 8; i2++) {
                if (vh.a[i2].v == MESH_NONE)
                    continue;
                const double *r = &m->rest[2 * vh.a[i2].v];
                if (i2 == i || hypot(r[0] - r0[0], r[1] - r0[1]) <= w->eps) {
                    gg->v[gg->n++] = vh.a[i2].v;
                    vh.a[i2].v = MESH_NONE;
                }
            }
        }
        for (size_t j = 0; j < ng; j++)
            if ((rc = chain_add(&c, gs, j, ng, err)))
                goto out;
    }
    tag_edge(w, c.pending, tag, n_edges);
    if (c.have_alt)
        count_gap(w, c.alt_mid);
    if (w->keep)
        rc = map_keep_smooth(w, pts_in, n, closed, err);
    goto out;
nomem:
    rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
out:
    kiri_free(gs);
    kiri_free(vh.a);
    kiri_free(eh.a);
    kiri_free(pts);
    kiri_free(cum);
    return rc;
}
