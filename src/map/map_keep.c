/* map_keep.c - walk mode keeps the drawing: a vertex at each drawn corner and
 * the vertices near a curve moved onto it, before the walk inserts the rest. */
#include "map/map.h"
#include "map/map_int.h"

#include "base/alloc.h"
#include "base/vec3.h"
#include "mesh/mesh_edit.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define KEEP_PI 3.14159265358979323846
#define KEEP_MAXDEG 64 /* faces of higher degree are never reshaped */

/* Face f's rest polygon with vertex v (if a corner) at p instead; the
 * corner count, 0 when f has more than KEEP_MAXDEG corners. */
static size_t face_poly(const mesh *m, uint32_t f, uint32_t v, const double p[2], double *xy)
{
    size_t k = 0;
    MESH_FOR_FACE_HE(m, f, h)
    {
        if (k == KEEP_MAXDEG)
            return 0;
        uint32_t c = m->he_to[h];
        const double *r = c == v ? p : &m->rest[2 * c];
        xy[2 * k] = r[0];
        xy[2 * k + 1] = r[1];
        k++;
    }
    return k;
}

/* The smallest interior angle of a polygon (radians), <= 0 when it is not
 * strictly convex and counter-clockwise; *area its signed area. */
static double poly_quality(const double *xy, size_t k, double *area)
{
    double mn = INFINITY, a = 0;
    for (size_t i = 0; i < k; i++) {
        const double *c = &xy[2 * i], *nx = &xy[2 * ((i + 1) % k)], *pv = &xy[2 * ((i + k - 1) % k)];
        double ux = nx[0] - c[0], uy = nx[1] - c[1], vx = pv[0] - c[0], vy = pv[1] - c[1];
        double th = atan2(cross2(ux, uy, vx, vy), ux * vx + uy * vy);
        if (!(ux || uy) || !(vx || vy))
            th = 0; /* a repeated corner */
        mn = th < mn ? th : mn;
        a += cross2(c[0], c[1], nx[0], nx[1]);
    }
    *area = 0.5 * a;
    return mn;
}

/* May v move? An original interior vertex with one fan, not on a curve
 * already (pinned, or an end of a tagged edge). */
static int movable(const map_walk *w, uint32_t v)
{
    const mesh *m = w->m;
    if (v >= w->nv_orig || mesh_vertex_deleted(m, v) || (v < w->cap_pin && w->pin[v]) ||
        m->vhe[v] == MESH_NONE)
        return 0;
    MESH_FOR_VERTEX_OUT(m, v, h)
    {
        if (m->he_face[h] == MESH_NONE || m->he_face[mesh_opp(h)] == MESH_NONE)
            return 0; /* on the boundary */
        uint32_t e = mesh_he_edge(h);
        if (e < w->cap_tags && w->tags[e])
            return 0;
    }
    return 1;
}

/* Would moving v to p keep every face round it convex, counter-clockwise
 * and clear of the sliver bounds (MAP_KEEP_MIN_ANGLE, MAP_KEEP_MIN_AREA of
 * the median face, or the face's own figures when they were below those
 * already)? */
static int move_ok(const map_walk *w, uint32_t v, const double p[2])
{
    const mesh *m = w->m;
    double xy[2 * KEEP_MAXDEG];
    const double amin = MAP_KEEP_MIN_ANGLE * KEEP_PI / 180, smin = MAP_KEEP_MIN_AREA * w->area_med;
    MESH_FOR_VERTEX_OUT(m, v, h)
    {
        uint32_t f = m->he_face[h];
        size_t k = face_poly(m, f, MESH_NONE, NULL, xy);
        if (!k)
            return 0;
        double s0, q0 = poly_quality(xy, k, &s0);
        face_poly(m, f, v, p, xy);
        double s1, q1 = poly_quality(xy, k, &s1);
        if (!(q1 > 0) || !(s1 > 0) || q1 < (q0 < amin ? q0 : amin) || s1 < (s0 < smin ? s0 : smin))
            return 0;
    }
    return 1;
}

/* The 3D point at rest position p in the star of v: barycentric in the fan
 * triangle (v, c_i, c_i+1) of a face round v that holds p best. */
static void star_point(const map_walk *w, uint32_t v, const double p[2], double out[3])
{
    const mesh *m = w->m;
    const double *a = &m->rest[2 * v];
    double best = -INFINITY;
    memcpy(out, &m->x[3 * v], 3 * sizeof *out);
    MESH_FOR_VERTEX_OUT(m, v, h)
    {
        /* the face of h: corners v, to(h), ..., round to v */
        for (uint32_t g = m->he_next[h]; m->he_to[g] != v; g = m->he_next[g]) {
            uint32_t bi = mesh_he_from(m, g), ci = m->he_to[g];
            const double *b = &m->rest[2 * bi], *c = &m->rest[2 * ci];
            double d = cross2(b[0] - a[0], b[1] - a[1], c[0] - a[0], c[1] - a[1]);
            if (!(fabs(d) > 0))
                continue;
            double l1 = cross2(p[0] - a[0], p[1] - a[1], c[0] - a[0], c[1] - a[1]) / d;
            double l2 = cross2(b[0] - a[0], b[1] - a[1], p[0] - a[0], p[1] - a[1]) / d;
            double l0 = 1 - l1 - l2;
            double mn = l0 < l1 ? (l0 < l2 ? l0 : l2) : (l1 < l2 ? l1 : l2);
            if (mn > best) {
                best = mn;
                for (int k = 0; k < 3; k++)
                    out[k] = l0 * m->x[3 * v + k] + l1 * m->x[3 * bi + k] + l2 * m->x[3 * ci + k];
            }
        }
    }
}

/* Put v at p in the rest plane (and at the matching point of the start
 * shape), and list its faces in the grid cells they now reach. */
static int place_vertex(map_walk *w, uint32_t v, const double p[2])
{
    mesh *m = w->m;
    double x[3];
    star_point(w, v, p, x);
    memcpy(&m->x[3 * v], x, sizeof x);
    m->rest[2 * v] = p[0];
    m->rest[2 * v + 1] = p[1];
    MESH_FOR_VERTEX_OUT(m, v, h)
    {
        if (map_grid_add_face(&w->grid, m, m->he_face[h]))
            return -1;
    }
    return 0;
}

/* Move v onto a curve at p (place_vertex), pin it there and count it. */
static int move_vertex(map_walk *w, uint32_t v, const double p[2])
{
    if (place_vertex(w, v, p))
        return -1;
    w->pin[v] = 1;
    w->relocated++;
    return 0;
}

/* A vertex near a point: index and distance. */
typedef struct cand {
    double d;
    uint32_t v;
    double p[2]; /* where it would go */
} cand;

typedef struct candvec {
    cand *a;
    size_t n, cap;
} candvec;

static int cand_push(candvec *cv, cand c)
{
    if (kiri_grow((void **)&cv->a, &cv->cap, cv->n + 1, sizeof *cv->a))
        return -1;
    cv->a[cv->n++] = c;
    return 0;
}

static int cmp_cand_d(const void *pa, const void *pb)
{
    const cand *a = pa, *b = pb;
    if (a->d != b->d)
        return a->d < b->d ? -1 : 1;
    return a->v < b->v ? -1 : a->v > b->v;
}

static int cmp_cand_v(const void *pa, const void *pb)
{
    const cand *a = pa, *b = pb;
    if (a->v != b->v)
        return a->v < b->v ? -1 : 1;
    return a->d < b->d ? -1 : a->d > b->d;
}

/* Append the vertices of faces near segment a-b within r of it (each once). */
static int near_segment(map_walk *w, const double a[2], const double b[2], double r, candvec *out)
{
    mesh *m = w->m;
    w->kfaces.n = 0;
    if (map_grid_segment_faces(&w->grid, a, b, r, &w->fs, &w->kfaces))
        return -1;
    map_stamp_next(&w->vs);
    for (size_t i = 0; i < w->kfaces.n; i++) {
        uint32_t f = w->kfaces.a[i];
        if (mesh_face_deleted(m, f))
            continue;
        MESH_FOR_FACE_HE(m, f, h)
        {
            uint32_t v = m->he_to[h];
            if (map_stamp_seen(&w->vs, v))
                continue;
            double u, d = map_seg_dist(&m->rest[2 * v], a, b, &u);
            if (d <= r &&
                cand_push(out, (cand){d, v, {a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])}}))
                return -1;
        }
    }
    return 0;
}

/* f is reflex at its corner c: split it from c to the corner that leaves
 * the two parts with the largest smallest angle. */
static int unfold_corner(map_walk *w, uint32_t f, uint32_t c, kiri_error *err)
{
    mesh *m = w->m;
    double xy[2 * KEEP_MAXDEG], s;
    size_t k = face_poly(m, f, MESH_NONE, NULL, xy);
    if (k < 4 || poly_quality(xy, k, &s) > 0)
        return KIRI_OK;
    uint32_t cs[KEEP_MAXDEG];
    size_t ic = 0, n = 0;
    MESH_FOR_FACE_HE(m, f, h)
    {
        if (m->he_to[h] == c)
            ic = n;
        cs[n++] = m->he_to[h];
    }
    double best = -INFINITY;
    uint32_t bv = MESH_NONE;
    for (size_t j = 2; j + 1 < k; j++) { /* the corner j steps on from c */
        double part[2 * KEEP_MAXDEG], s1, s2;
        size_t n1 = 0, n2 = 0;
        for (size_t i = 0; i <= j; i++, n1++)
            memcpy(&part[2 * n1], &xy[2 * ((ic + i) % k)], 2 * sizeof *xy);
        double q1 = poly_quality(part, n1, &s1);
        for (size_t i = j; i <= k; i++, n2++)
            memcpy(&part[2 * n2], &xy[2 * ((ic + i) % k)], 2 * sizeof *xy);
        double q2 = poly_quality(part, n2, &s2);
        double q = q1 < q2 ? q1 : q2;
        if (q > best) {
            best = q;
            bv = cs[(ic + j) % k];
        }
    }
    if (bv == MESH_NONE)
        return KIRI_OK;
    uint32_t ne, nf;
    int rc = mesh_split_face(m, f, c, bv, &ne, &nf, err);
    if (rc)
        return rc;
    if (map_walk_sync(w) || map_grid_add_face(&w->grid, m, nf))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
    return KIRI_OK;
}

/* Would poking face f at p make triangles clear of the sliver bounds? */
static int poke_ok(const map_walk *w, uint32_t f, const double p[2])
{
    const mesh *m = w->m;
    double xy[6], s;
    const double amin = MAP_KEEP_MIN_ANGLE * KEEP_PI / 180, smin = MAP_KEEP_MIN_AREA * w->area_med;
    MESH_FOR_FACE_HE(m, f, h)
    {
        const double *a = &m->rest[2 * mesh_he_from(m, h)], *b = &m->rest[2 * m->he_to[h]];
        double t[6] = {a[0], a[1], b[0], b[1], p[0], p[1]};
        memcpy(xy, t, sizeof t);
        if (poly_quality(xy, 3, &s) < amin || s < smin)
            return 0;
    }
    return 1;
}

/* Split edge e at parameter t and put the new vertex at p (within snap of
 * the edge); a face p dents is split at it (unfold_corner). *nv: the vertex. */
static int split_at(map_walk *w, uint32_t e, double t, const double p[2], uint32_t *nv,
                    kiri_error *err)
{
    mesh *m = w->m;
    uint32_t ne;
    uint8_t tag = w->tags[e];
    int rc = mesh_split_edge(m, e, t, nv, &ne, err);
    if (rc)
        return rc;
    if (map_walk_sync(w))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
    w->tags[ne] = tag;
    uint32_t fs[2] = {m->he_face[mesh_edge_he(e)], m->he_face[mesh_edge_he(e) + 1]};
    if (fs[0] == MESH_NONE || fs[1] == MESH_NONE)
        return KIRI_OK; /* on the border: the sheet's outline stays */
    m->rest[2 * *nv] = p[0];
    m->rest[2 * *nv + 1] = p[1];
    for (int k = 0; k < 2; k++)
        if (fs[k] != MESH_NONE) {
            if (map_grid_add_face(&w->grid, m, fs[k]))
                return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
            if ((rc = unfold_corner(w, fs[k], *nv, err)))
                return rc;
        }
    return KIRI_OK;
}

/* Put a vertex at corner p (rest plane), the first of: the vertex already
 * there; a new vertex on the edge p lies on; a movable vertex within
 * MAP_KEEP_CURVE_R * L moved there; a new vertex poking the face (when its
 * triangles keep the sliver bounds); a movable vertex within
 * MAP_KEEP_CORNER_R * L moved there; a vertex within snap as it is; a new
 * vertex on the edge within snap of p (moved onto p); a poke. Nearest
 * vertices first. Nothing off the sheet. */
static int place_corner(map_walk *w, const double p[2], candvec *cv, kiri_error *err)
{
    mesh *m = w->m;
    int rc;
    uint32_t nv = MESH_NONE;
    uint32_t f0 = map_grid_face_at(&w->grid, m, p);
    if (f0 == MESH_NONE)
        return KIRI_OK;
    cv->n = 0;
    if (near_segment(w, p, p, MAP_KEEP_CORNER_R * w->L, cv))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
    if (cv->n > 1)
        qsort(cv->a, cv->n, sizeof *cv->a, cmp_cand_d);
    if (cv->n && cv->a[0].d <= w->eps) {
        w->pin[cv->a[0].v] = 1;
        return KIRI_OK;
    }
    /* the nearest edge of f0 */
    uint32_t be = MESH_NONE;
    double bd = INFINITY, bt = 0;
    MESH_FOR_FACE_HE(m, f0, h)
    {
        uint32_t e = mesh_he_edge(h);
        double t, d = map_seg_dist(p, &m->rest[2 * m->he_to[mesh_edge_he(e) + 1]],
                                   &m->rest[2 * m->he_to[mesh_edge_he(e)]], &t);
        if (d < bd) {
            bd = d;
            be = e;
            bt = t;
        }
    }
    double el = mesh_edge_rest_length(m, be);
    int on_edge = bt * el > w->snap && (1 - bt) * el > w->snap;
    /* a split within MAP_KEEP_NEAR of a vertex would leave a sliver: a
     * movable vertex that near goes to the corner instead */
    for (size_t i = 0; i < cv->n && cv->a[i].d <= MAP_KEEP_NEAR * w->L; i++) {
        uint32_t v = cv->a[i].v;
        if (movable(w, v) && move_ok(w, v, p)) {
            if (move_vertex(w, v, p))
                return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
            w->corners++;
            return KIRI_OK;
        }
    }
    if (on_edge && bd <= w->eps) {
        if ((rc = split_at(w, be, bt, p, &nv, err)))
            return rc;
        goto placed;
    }
    for (int pass = 0; pass < 2; pass++) {
        for (size_t i = 0; i < cv->n; i++) {
            uint32_t v = cv->a[i].v;
            if (pass == 0 && cv->a[i].d > MAP_KEEP_CURVE_R * w->L)
                break;
            if (movable(w, v) && move_ok(w, v, p)) {
                if (move_vertex(w, v, p))
                    return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
                w->corners++;
                return KIRI_OK;
            }
        }
        if (pass == 0 && poke_ok(w, f0, p))
            goto poke;
    }
    if (cv->n && cv->a[0].d <= w->snap) {
        w->pin[cv->a[0].v] = 1;
        return KIRI_OK;
    }
    if (on_edge && bd <= w->snap) {
        if ((rc = split_at(w, be, bt, p, &nv, err)))
            return rc;
        goto placed;
    }
poke:;
    size_t nf0 = m->nf;
    if ((rc = mesh_poke_face(m, f0, p, NULL, &nv, err)))
        return rc;
    if (map_walk_sync(w))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
    if (map_grid_add_face(&w->grid, m, f0))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
    for (size_t f = nf0; f < m->nf; f++)
        if (map_grid_add_face(&w->grid, m, (uint32_t)f))
            return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
placed:
    w->pin[nv] = 1;
    w->corners++;
    return KIRI_OK;
}

/* Mark in keep[] the points of the polyline (n points, pts[n] = pts[0] when
 * closed) that Douglas-Peucker keeps at tolerance tol between a and b. */
static int dp_mark(const double *pts, size_t a, size_t b, double tol, uint8_t *keep)
{
    size_t *st = kiri_malloc(2 * (b - a + 1) * sizeof *st), sn = 0;
    if (!st)
        return -1;
    st[sn++] = a;
    st[sn++] = b;
    while (sn) {
        size_t j = st[--sn], i = st[--sn];
        double dmax = -1;
        size_t im = i;
        for (size_t k = i + 1; k < j; k++) {
            double d = map_seg_dist(&pts[2 * k], &pts[2 * i], &pts[2 * j], NULL);
            if (d > dmax) {
                dmax = d;
                im = k;
            }
        }
        if (dmax > tol) {
            keep[im] = 1;
            st[sn++] = i;
            st[sn++] = im;
            st[sn++] = im;
            st[sn++] = j;
        }
    }
    kiri_free(st);
    return 0;
}

/* The turn at point i (radians, 0 straight on) between its neighbours. */
static double turn_at(const double *pts, size_t i, size_t ip, size_t in)
{
    const double *a = &pts[2 * ip], *b = &pts[2 * i], *c = &pts[2 * in];
    double ux = b[0] - a[0], uy = b[1] - a[1], vx = c[0] - b[0], vy = c[1] - b[1];
    return fabs(atan2(cross2(ux, uy, vx, vy), ux * vx + uy * vy));
}

/* The corners of the polyline, as indices into pts (*nk of them, in order):
 * its open ends, the points where it turns by more than MAP_KEEP_TURN
 * degrees, and those Douglas-Peucker keeps at MAP_KEEP_FLAT * L; then,
 * where two consecutive corners lie closer than MAP_KEEP_MIN_SEG * L, the
 * one that turns less is dropped (an end is never dropped for a turn) and
 * the piece between them counted as unresolved. */
static int find_corners(map_walk *w, const double *pts, size_t n, int closed, size_t *ks,
                        size_t *nk)
{
    int rc = -1;
    *nk = 0;
    uint8_t *keep = kiri_calloc(n + 1, 1);
    double *turn = kiri_malloc((n + 1) * sizeof *turn);
    double *cum = kiri_malloc((n + 2) * sizeof *cum);
    double *loop = closed ? kiri_malloc(2 * (n + 1) * sizeof *loop) : NULL;
    if (!keep || !turn || !cum || (closed && !loop))
        goto out;
    const double *q = pts;
    size_t last = n - 1; /* index of the last point of q */
    if (closed) {
        memcpy(loop, pts, 2 * n * sizeof *loop);
        loop[2 * n] = pts[0];
        loop[2 * n + 1] = pts[1];
        q = loop;
        last = n;
    }
    cum[0] = 0;
    for (size_t i = 1; i <= last; i++)
        cum[i] = cum[i - 1] + hypot(q[2 * i] - q[2 * i - 2], q[2 * i + 1] - q[2 * i - 1]);
    if (!(cum[last] > 0)) {
        rc = 0;
        goto out;
    }
    /* the turn at each point, over its nearest distinct neighbours */
    for (size_t i = 0; i < n; i++) {
        turn[i] = closed ? 0 : INFINITY;
        size_t ip = i, in = i;
        int okp = 0, okn = 0;
        for (size_t s = 1; s < n && !okp; s++) {
            if (!closed && s > i)
                break;
            ip = (i + n - s) % n;
            okp = q[2 * ip] != q[2 * i] || q[2 * ip + 1] != q[2 * i + 1];
        }
        for (size_t s = 1; s < n && !okn; s++) {
            if (!closed && i + s >= n)
                break;
            in = (i + s) % n;
            okn = q[2 * in] != q[2 * i] || q[2 * in + 1] != q[2 * i + 1];
        }
        if (okp && okn)
            turn[i] = turn_at(q, i, ip, in);
        else if (closed)
            turn[i] = 0;
        if (turn[i] > MAP_KEEP_TURN * KEEP_PI / 180)
            keep[i] = 1;
    }
    if (closed) {
        /* anchor at the sharpest point and the one farthest from it */
        size_t a = 0;
        for (size_t i = 1; i < n; i++)
            a = turn[i] > turn[a] ? i : a;
        double *rot = kiri_malloc(2 * (n + 1) * sizeof *rot);
        uint8_t *rk = kiri_calloc(n + 1, 1);
        if (!rot || !rk) {
            kiri_free(rot);
            kiri_free(rk);
            goto out;
        }
        for (size_t i = 0; i <= n; i++) {
            rot[2 * i] = pts[2 * ((a + i) % n)];
            rot[2 * i + 1] = pts[2 * ((a + i) % n) + 1];
        }
        size_t far = 0;
        double fd = -1;
        for (size_t i = 1; i < n; i++) {
            double d = hypot(rot[2 * i] - rot[0], rot[2 * i + 1] - rot[1]);
            if (d > fd) {
                fd = d;
                far = i;
            }
        }
        rk[0] = rk[far] = rk[n] = 1;
        for (size_t i = 1; i < n; i++)
            rk[i] |= keep[(a + i) % n];
        /* Douglas-Peucker between consecutive corners found so far */
        int bad = 0;
        for (size_t i = 0, j; far > 0 && i < n && !bad; i = j) {
            for (j = i + 1; !rk[j]; j++)
                ;
            bad = dp_mark(rot, i, j, MAP_KEEP_FLAT * w->L, rk);
        }
        for (size_t i = 0; i < n; i++)
            keep[(a + i) % n] |= rk[i];
        kiri_free(rot);
        kiri_free(rk);
        if (bad)
            goto out;
    } else {
        keep[0] = keep[n - 1] = 1;
        for (size_t i = 0, j; i + 1 < n; i = j) {
            for (j = i + 1; !keep[j]; j++)
                ;
            if (dp_mark(q, i, j, MAP_KEEP_FLAT * w->L, keep))
                goto out;
        }
    }
    /* the corners in order, the short pieces between them dropped */
    const double dmin = MAP_KEEP_MIN_SEG * w->L;
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        if (!keep[i])
            continue;
        if (k > 0) {
            size_t j = ks[k - 1];
            if (q[2 * i] == q[2 * j] && q[2 * i + 1] == q[2 * j + 1])
                continue; /* a repeated point */
            double d = hypot(q[2 * i] - q[2 * j], q[2 * i + 1] - q[2 * j + 1]);
            if (d < dmin) {
                double piece = cum[i] - cum[j];
                w->unresolved++;
                w->unresolved_len += piece;
                w->unresolved_min = piece < w->unresolved_min ? piece : w->unresolved_min;
                if (turn[i] > turn[j] || (!closed && i == n - 1))
                    ks[k - 1] = i; /* i replaces j */
                continue;
            }
        }
        ks[k++] = i;
    }
    if (closed && k > 1) { /* the closing piece */
        size_t i = ks[0], j = ks[k - 1];
        double d = hypot(q[2 * i] - q[2 * j], q[2 * i + 1] - q[2 * j + 1]);
        if (d < dmin) {
            double piece = cum[last] - cum[j] + cum[i];
            w->unresolved++;
            w->unresolved_len += piece;
            w->unresolved_min = piece < w->unresolved_min ? piece : w->unresolved_min;
            if (turn[j] > turn[i])
                ks[0] = j;
            k--;
        }
    }
    /* a piece too small to keep two corners apart is no figure on this mesh */
    if (k < (closed ? 3u : 2u))
        k = 0;
    *nk = k;
    rc = 0;
out:
    kiri_free(keep);
    kiri_free(turn);
    kiri_free(cum);
    kiri_free(loop);
    return rc;
}

/* Where segment p-q crosses an edge an earlier curve tagged, and a vertex
 * of that edge lies within MAP_KEEP_VSNAP of the crossing (the walk would
 * snap to it, leaving the meeting point off one curve), slide the vertex
 * along the tagged edge to the crossing: it stays on the earlier curve
 * and lands on this one. Only when the faces round it stay convex and
 * clear of the sliver bounds (move_ok). */
static int slide_crossings(map_walk *w, const double p[2], const double q[2])
{
    mesh *m = w->m;
    w->kfaces.n = 0;
    if (map_grid_segment_faces(&w->grid, p, q, w->eps, &w->fs, &w->kfaces))
        return -1;
    map_stamp_next(&w->es);
    double dx = q[0] - p[0], dy = q[1] - p[1], dl = hypot(dx, dy);
    for (size_t i = 0; i < w->kfaces.n; i++) {
        uint32_t f = w->kfaces.a[i];
        if (mesh_face_deleted(m, f))
            continue;
        MESH_FOR_FACE_HE(m, f, h)
        {
            uint32_t e = mesh_he_edge(h);
            if (e >= w->cap_tags || !w->tags[e] || map_stamp_seen(&w->es, e))
                continue;
            uint32_t va = mesh_he_from(m, mesh_edge_he(e)), vb = m->he_to[mesh_edge_he(e)];
            const double *a = &m->rest[2 * va], *b = &m->rest[2 * vb];
            double ex = b[0] - a[0], ey = b[1] - a[1], el = hypot(ex, ey);
            double den = cross2(dx, dy, ex, ey);
            if (!(el > 0) || !(fabs(den) > 1e-12 * dl * el))
                continue;
            double apx = a[0] - p[0], apy = a[1] - p[1];
            double u = cross2(apx, apy, ex, ey) / den, t = cross2(apx, apy, dx, dy) / den;
            if (u < 0 || u > 1 || t < 0 || t > 1)
                continue;
            double x[2] = {a[0] + t * ex, a[1] + t * ey};
            uint32_t v = t * el <= (1 - t) * el ? va : vb;
            double d = t * el <= (1 - t) * el ? t * el : (1 - t) * el;
            if (d <= w->eps || d > MAP_KEEP_VSNAP * w->L || v >= w->cap_pin ||
                mesh_vertex_is_boundary(m, v) || !move_ok(w, v, x))
                continue;
            if (move_vertex(w, v, x))
                return -1;
        }
    }
    return 0;
}

int map_keep_polyline(map_walk *w, const double *pts, size_t n, int closed, kiri_error *err)
{
    int rc = KIRI_OK;
    size_t *ks = NULL, nk = 0;
    candvec cv = {0};
    if (n < 2)
        return KIRI_OK;
    if (map_walk_sync(w))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
    ks = kiri_malloc(n * sizeof *ks);
    if (!ks || find_corners(w, pts, n, closed, ks, &nk))
        goto nomem;
    /* where it crosses an earlier curve, a vertex at the crossing */
    for (size_t k = 0; k < (closed ? n : n - 1); k++)
        if (slide_crossings(w, &pts[2 * k], &pts[2 * ((k + 1) % n)]))
            goto nomem;
    for (size_t i = 0; i < nk; i++) {
        const double *p = &pts[2 * ks[i]];
        /* an open end near the border is left to the walk, which moves it
         * onto the border */
        if (!closed && (i == 0 || i + 1 == nk)) {
            uint32_t f = map_grid_face_at(&w->grid, w->m, p);
            if (f != MESH_NONE && map_face_outline_dist(w->m, f, p) <= w->snap) {
                int bnd = 0;
                MESH_FOR_FACE_HE(w->m, f, h)
                {
                    const mesh *m = w->m;
                    if (m->he_face[mesh_opp(h)] == MESH_NONE &&
                        map_seg_dist(p, &m->rest[2 * mesh_he_from(m, h)], &m->rest[2 * m->he_to[h]],
                                     NULL) <= w->snap)
                        bnd = 1;
                }
                if (bnd)
                    continue;
            }
        }
        if ((rc = place_corner(w, p, &cv, err)))
            goto out;
    }
    /* the vertices near the curve, nearest first, onto their nearest point of it */
    cv.n = 0;
    size_t nseg = closed ? n : n - 1;
    for (size_t k = 0; k < nseg; k++)
        if (near_segment(w, &pts[2 * k], &pts[2 * ((k + 1) % n)], MAP_KEEP_CURVE_R * w->L, &cv))
            goto nomem;
    if (cv.n > 1)
        qsort(cv.a, cv.n, sizeof *cv.a, cmp_cand_v);
    size_t u = 0;
    for (size_t i = 0; i < cv.n; i++)
        if (u == 0 || cv.a[i].v != cv.a[u - 1].v)
            cv.a[u++] = cv.a[i];
    cv.n = u;
    if (cv.n > 1)
        qsort(cv.a, cv.n, sizeof *cv.a, cmp_cand_d);
    for (size_t i = 0; i < cv.n; i++) {
        uint32_t v = cv.a[i].v;
        if (cv.a[i].d <= w->eps || !movable(w, v) || !move_ok(w, v, cv.a[i].p))
            continue;
        if (move_vertex(w, v, cv.a[i].p))
            goto nomem;
    }
    goto out;
nomem:
    rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
out:
    kiri_free(ks);
    kiri_free(cv.a);
    return rc;
}


/* The worst face round v with v at p (NULL: where it is), as a fraction of
 * the sliver bounds: min over the faces of min(angle / MAP_KEEP_MIN_ANGLE,
 * area / (MAP_KEEP_MIN_AREA * median)); <= 0 when a face would not be
 * convex and counter-clockwise. */
static double star_quality(const map_walk *w, uint32_t v, const double *p)
{
    const mesh *m = w->m;
    double xy[2 * KEEP_MAXDEG];
    const double amin = MAP_KEEP_MIN_ANGLE * KEEP_PI / 180, smin = MAP_KEEP_MIN_AREA * w->area_med;
    double worst = INFINITY;
    MESH_FOR_VERTEX_OUT(m, v, h)
    {
        uint32_t f = m->he_face[h];
        size_t k = face_poly(m, f, p ? v : MESH_NONE, p, xy);
        if (!k)
            return 0;
        double s, q = poly_quality(xy, k, &s);
        if (!(q > 0) || !(s > 0))
            return 0;
        q /= amin;
        s = smin > 0 ? s / smin : INFINITY;
        q = q < s ? q : s;
        worst = q < worst ? q : worst;
    }
    return worst;
}

/* The vertices near a walked curve that are on no curve and have a sliver
 * next to them (a face under the sliver bounds, say where the curve cut a
 * face's corner off) move off the curve to the position of their star's
 * best worst face (a few steps of a search over directions): the cut stays
 * where it is, its faces grow. */
int map_keep_smooth(map_walk *w, const double *pts, size_t n, int closed, kiri_error *err)
{
    mesh *m = w->m;
    candvec cv = {0};
    int rc = KIRI_OK;
    if (n < 2)
        return KIRI_OK;
    if (map_walk_sync(w))
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
    size_t nseg = closed ? n : n - 1;
    for (size_t k = 0; k < nseg; k++)
        if (near_segment(w, &pts[2 * k], &pts[2 * ((k + 1) % n)], MAP_KEEP_NEAR * w->L + w->L,
                         &cv))
            goto nomem;
    if (cv.n > 1)
        qsort(cv.a, cv.n, sizeof *cv.a, cmp_cand_v);
    for (size_t i = 0; i < cv.n; i++) {
        uint32_t v = cv.a[i].v;
        if ((i > 0 && cv.a[i - 1].v == v) || !movable(w, v))
            continue;
        double q0 = star_quality(w, v, NULL);
        if (!(q0 < 1))
            continue;
        double p0[2] = {m->rest[2 * v], m->rest[2 * v + 1]}, best[2] = {p0[0], p0[1]};
        double qb = q0;
        for (int it = 0; it < 3; it++) {
            double c[2] = {best[0], best[1]};
            for (int st = 1; st <= 4; st++)
                for (int d = 0; d < 16; d++) {
                    double a = d * (KEEP_PI / 8), r = 0.075 * st * w->L;
                    double p[2] = {c[0] + r * cos(a), c[1] + r * sin(a)};
                    if (hypot(p[0] - p0[0], p[1] - p0[1]) > MAP_KEEP_NEAR * w->L)
                        continue;
                    double q = star_quality(w, v, p);
                    if (q > qb) {
                        qb = q;
                        best[0] = p[0];
                        best[1] = p[1];
                    }
                }
        }
        if (qb > q0 && place_vertex(w, v, best))
            goto nomem;
    }
    goto out;
nomem:
    rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory walking a curve");
out:
    kiri_free(cv.a);
    return rc;
}
