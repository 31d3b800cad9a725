/* mesh_edit.c - topology edits: split edge/face, cut, split/merge vertices,
 * combine, glue, and the general cut along a set of edges. */
#include "mesh/mesh_edit.h"

#include "base/alloc.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>


/* ---- small helpers ------------------------------------------------------- */

/* A growable list of halfedges (scratch). */
typedef struct hvec {
    uint32_t *a;
    size_t n, cap;
} hvec;

static int hvec_reserve(hvec *v, size_t need)
{
    return kiri_grow((void **)&v->a, &v->cap, need ? need : 1, sizeof *v->a);
}

static int hvec_push(hvec *v, uint32_t x)
{
    if (hvec_reserve(v, v->n + 1))
        return -1;
    v->a[v->n++] = x;
    return 0;
}

static void hvec_free(hvec *v)
{
    kiri_free(v->a);
    v->a = NULL;
    v->n = v->cap = 0;
}

static int bad_vertex(const mesh *m, uint32_t v) { return v >= m->nv || mesh_vertex_deleted(m, v); }
static int bad_edge(const mesh *m, uint32_t e) { return e >= m->nh / 2 || mesh_edge_deleted(m, e); }
static int bad_he(const mesh *m, uint32_t h) { return h >= m->nh || mesh_edge_deleted(m, h >> 1); }
static int bad_face(const mesh *m, uint32_t f) { return f >= m->nf || mesh_face_deleted(m, f); }

static int is_bnd(const mesh *m, uint32_t h) { return m->he_face[h] == MESH_NONE; }

/* Append every outgoing halfedge of v, in cycle order from vhe[v], to out. */
static int collect_out(const mesh *m, uint32_t v, hvec *out)
{
    if (m->vhe[v] == MESH_NONE)
        return 0;
    MESH_FOR_VERTEX_OUT(m, v, h)
    {
        if (hvec_push(out, h))
            return -1;
    }
    return 0;
}

/* The last halfedge of the fan that starts at outgoing halfedge s (whose
 * opposite is a boundary halfedge): walk h -> opp(prev(h)) through the faces
 * until the outgoing boundary halfedge. Reads only the face loops. */
static uint32_t fan_end(const mesh *m, uint32_t s)
{
    uint32_t h = s;
    while (!is_bnd(m, h))
        h = mesh_opp(m->he_prev[h]);
    return h;
}

/* Link the fans at v into one cycle with caller scratch (bin: 2n entries)
 * so that it cannot run out of memory in the middle of an edit. The edits
 * only call it on halfedges they made consistent, so it cannot fail. */
static void link_fans(mesh *m, uint32_t v, const uint32_t *out, size_t n, uint32_t *bin)
{
    int rc = mesh_relink_vertex_scratch(m, v, out, n, bin, NULL);
    assert(rc == KIRI_OK);
    (void)rc;
}

/* Give every fan at v its own vertex and link each fan's boundary. out lists
 * every outgoing halfedge of v (face loops right, every fan open: v has a
 * boundary gap). The fan ending at keep_end keeps v (the first fan found
 * when keep_end is MESH_NONE); the others get new vertices, appended in the
 * order their fans start in out, which the caller has reserved room for.
 * Returns the number of fans. */
static size_t open_fans(mesh *m, uint32_t v, const uint32_t *out, size_t n, uint32_t keep_end)
{
    double x[3], r[2];
    memcpy(x, m->x + 3 * (size_t)v, sizeof x);
    memcpy(r, m->rest + 2 * (size_t)v, sizeof r);
    uint32_t flags = m->vflags[v];
    size_t fans = 0;
    int kept = 0;
    for (size_t i = 0; i < n; i++) {
        uint32_t s = out[i];
        if (!is_bnd(m, mesh_opp(s)))
            continue;
        uint32_t t = fan_end(m, s);
        uint32_t w = v;
        fans++;
        if (kept || (keep_end != MESH_NONE && t != keep_end)) {
            w = mesh_add_vertex(m, x, r);
            m->vflags[w] = flags;
            for (uint32_t h = s;; h = mesh_opp(m->he_prev[h])) {
                m->he_to[mesh_opp(h)] = w;
                if (h == t)
                    break;
            }
        } else {
            kept = 1;
        }
        uint32_t ib = mesh_opp(s);
        mesh_he_link(m, ib, t);
        m->vhe[w] = t;
    }
    return fans;
}

/* ---- split edge / split face --------------------------------------------- */

int mesh_split_edge(mesh *m, uint32_t e, double t, uint32_t *new_v, uint32_t *new_e,
                    kiri_error *err)
{
    kiri_error_clear(err);
    if (!m || bad_edge(m, e))
        return kiri_fail(err, KIRI_ERR_INVALID, "split_edge: edge %u is out of range or deleted", e);
    if (!(t >= 0.0 && t <= 1.0))
        return kiri_fail(err, KIRI_ERR_RANGE, "split_edge: parameter %g is not in [0, 1]", t);
    if (mesh_reserve(m, m->nv + 1, m->nh / 2 + 1, m->nf))
        return kiri_fail(err, KIRI_ERR_NOMEM, "split_edge: out of memory");
    uint32_t h0 = mesh_edge_he(e), h1 = h0 + 1;
    uint32_t a = m->he_to[h1], b = m->he_to[h0];
    double x[3], r[2];
    for (int k = 0; k < 3; k++)
        x[k] = (1.0 - t) * m->x[3 * (size_t)a + k] + t * m->x[3 * (size_t)b + k];
    for (int k = 0; k < 2; k++)
        r[k] = (1.0 - t) * m->rest[2 * (size_t)a + k] + t * m->rest[2 * (size_t)b + k];
    uint32_t w = mesh_add_vertex(m, x, r);
    uint32_t g0 = mesh_add_edge(m), g1 = g0 + 1;
    m->vflags[w] = m->vflags[a] & m->vflags[b] & ~(uint32_t)MESH_DELETED;
    m->eflags[g0 >> 1] = m->eflags[e];

    uint32_t n0 = m->he_next[h0], p1 = m->he_prev[h1];
    /* a -> w (h0), w -> b (g0) on the side of h0 */
    m->he_to[h0] = w;
    m->he_to[g0] = b;
    m->he_face[g0] = m->he_face[h0];
    mesh_he_link(m, h0, g0);
    mesh_he_link(m, g0, n0);
    /* b -> w (g1), w -> a (h1) on the side of h1 */
    m->he_to[g1] = w;
    m->he_face[g1] = m->he_face[h1];
    m->he_prev[g1] = p1;
    m->he_next[p1] = g1;
    mesh_he_link(m, g1, h1);

    if (m->vhe[b] == h1)
        m->vhe[b] = g1;
    m->vhe[w] = is_bnd(m, h1) ? h1 : g0;
    if (new_v)
        *new_v = w;
    if (new_e)
        *new_e = g0 >> 1;
#ifdef KIRI_DEBUG
    const uint32_t touched[3] = {a, b, w};
    MESH_DEBUG_CHECK_AT(m, touched, 3);
#endif
    return KIRI_OK;
}

int mesh_split_face(mesh *m, uint32_t f, uint32_t a, uint32_t b, uint32_t *new_e,
                    uint32_t *new_f, kiri_error *err)
{
    kiri_error_clear(err);
    if (!m || bad_face(m, f))
        return kiri_fail(err, KIRI_ERR_INVALID, "split_face: face %u is out of range or deleted", f);
    if (bad_vertex(m, a) || bad_vertex(m, b))
        return kiri_fail(err, KIRI_ERR_INVALID, "split_face: vertex %u is out of range or deleted",
                              bad_vertex(m, a) ? a : b);
    if (a == b)
        return kiri_fail(err, KIRI_ERR_INVALID, "split_face: both corners are vertex %u", a);
    uint32_t ha = MESH_NONE, hb = MESH_NONE;
    MESH_FOR_FACE_HE(m, f, h)
    {
        if (m->he_to[h] == a)
            ha = h;
        else if (m->he_to[h] == b)
            hb = h;
    }
    if (ha == MESH_NONE || hb == MESH_NONE)
        return kiri_fail(err, KIRI_ERR_INVALID, "split_face: vertex %u is not a corner of face %u",
                              ha == MESH_NONE ? a : b, f);
    uint32_t x = m->he_next[ha], y = m->he_next[hb];
    if (x == hb || y == ha)
        return kiri_fail(err, KIRI_ERR_INVALID, "split_face: corners %u and %u of face %u are adjacent", a, b, f);
    if (mesh_reserve(m, m->nv, m->nh / 2 + 1, m->nf + 1))
        return kiri_fail(err, KIRI_ERR_NOMEM, "split_face: out of memory");
    uint32_t g0 = mesh_add_edge(m), g1 = g0 + 1;
    uint32_t g = mesh_add_face(m);
    m->fflags[g] = m->fflags[f];
    m->he_to[g0] = b;
    m->he_to[g1] = a;
    /* f: a -> b (g0), then y ... ha */
    m->he_face[g0] = f;
    mesh_he_link(m, ha, g0);
    mesh_he_link(m, g0, y);
    /* g: x ... hb, then b -> a (g1) */
    mesh_he_link(m, hb, g1);
    mesh_he_link(m, g1, x);
    for (uint32_t h = x;; h = m->he_next[h]) {
        m->he_face[h] = g;
        if (h == g1)
            break;
    }
    m->fhe[f] = g0;
    m->fhe[g] = g1;
    if (new_e)
        *new_e = g0 >> 1;
    if (new_f)
        *new_f = g;
#ifdef KIRI_DEBUG
    const uint32_t touched[2] = {a, b};
    MESH_DEBUG_CHECK_AT(m, touched, 2);
#endif
    return KIRI_OK;
}

/* ---- poking a face ------------------------------------------------------- */

int mesh_poke_face(mesh *m, uint32_t f, const double rest[2], const double x[3], uint32_t *new_v,
                   kiri_error *err)
{
    kiri_error_clear(err);
    if (!m || bad_face(m, f))
        return kiri_fail(err, KIRI_ERR_INVALID, "poke_face: face %u is out of range or deleted", f);
    if (!rest || !(rest[0] == rest[0]) || !(rest[1] == rest[1]))
        return kiri_fail(err, KIRI_ERR_INVALID, "poke_face: the new vertex has no rest position");
    size_t k = mesh_face_degree(m, f);
    if (mesh_reserve(m, m->nv + 1, m->nh / 2 + k, m->nf + k - 1))
        return kiri_fail(err, KIRI_ERR_NOMEM, "poke_face: out of memory");
    hvec hs = {0};
    if (hvec_reserve(&hs, k))
        return kiri_fail(err, KIRI_ERR_NOMEM, "poke_face: out of memory");
    MESH_FOR_FACE_HE(m, f, h)
    {
        hs.a[hs.n++] = h;
    }
    double xv[3] = {0, 0, 0}, best = -INFINITY;
    if (x) {
        memcpy(xv, x, sizeof xv);
    } else {
        /* the 3D point of the fan triangle (v0, v_i, v_i+1) holding rest,
         * by barycentric coordinates; the one it is nearest to otherwise */
        const uint32_t v0 = mesh_he_from(m, hs.a[0]);
        for (size_t i = 1; i + 1 < k; i++) {
            uint32_t vi = mesh_he_from(m, hs.a[i]), vj = m->he_to[hs.a[i]];
            const double *a = &m->rest[2 * v0], *b = &m->rest[2 * vi], *c = &m->rest[2 * vj];
            double d = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            if (!(d != 0))
                continue;
            double l1 = ((rest[0] - a[0]) * (c[1] - a[1]) - (rest[1] - a[1]) * (c[0] - a[0])) / d;
            double l2 = ((b[0] - a[0]) * (rest[1] - a[1]) - (b[1] - a[1]) * (rest[0] - a[0])) / d;
            double l0 = 1 - l1 - l2;
            double mn = l0 < l1 ? (l0 < l2 ? l0 : l2) : (l1 < l2 ? l1 : l2);
            if (mn > best) {
                best = mn;
                for (int c3 = 0; c3 < 3; c3++)
                    xv[c3] = l0 * m->x[3 * v0 + c3] + l1 * m->x[3 * vi + c3] + l2 * m->x[3 * vj + c3];
            }
        }
    }
    if (!x && best == -INFINITY) { /* a degenerate face: its centroid */
        for (size_t i = 0; i < k; i++)
            for (int c3 = 0; c3 < 3; c3++)
                xv[c3] += m->x[3 * m->he_to[hs.a[i]] + c3] / (double)k;
    }
    uint32_t w = mesh_add_vertex(m, xv, rest);
    /* spoke i joins v_i (the from-vertex of hs[i]) and w: halfedge s + 2i
     * runs v_i -> w, s + 2i + 1 runs w -> v_i */
    uint32_t s = mesh_add_edge(m);
    for (size_t i = 1; i < k; i++)
        mesh_add_edge(m);
    for (size_t i = 0; i < k; i++) {
        uint32_t h = hs.a[i], vi = mesh_he_from(m, h);
        uint32_t in = s + 2 * (uint32_t)((i + 1) % k); /* v_i+1 -> w */
        uint32_t out = s + 2 * (uint32_t)i + 1;        /* w -> v_i */
        uint32_t t = i ? mesh_add_face(m) : f;
        m->fflags[t] = m->fflags[f];
        m->he_to[s + 2 * i] = w;
        m->he_to[out] = vi;
        mesh_he_link(m, h, in);
        mesh_he_link(m, in, out);
        mesh_he_link(m, out, h);
        m->he_face[h] = m->he_face[in] = m->he_face[out] = t;
        m->fhe[t] = h;
    }
    m->vhe[w] = s + 1;
    hvec_free(&hs);
    if (new_v)
        *new_v = w;
#ifdef KIRI_DEBUG
    MESH_DEBUG_CHECK_AT(m, &w, 1);
#endif
    return KIRI_OK;
}

/* ---- cutting one edge ---------------------------------------------------- */

/* The face-loop part of cutting interior edge e into e and the new edge
 * g0 >> 1 (already allocated): g1 = g0 + 1 replaces 2e+1 in its face; 2e+1
 * and g0 become boundary halfedges whose next/prev the caller links. */
static void cut_loops(mesh *m, uint32_t e, uint32_t g0)
{
    uint32_t h0 = mesh_edge_he(e), h1 = h0 + 1, g1 = g0 + 1;
    uint32_t f1 = m->he_face[h1], p = m->he_prev[h1], n = m->he_next[h1];
    m->he_to[g0] = m->he_to[h0];
    m->he_to[g1] = m->he_to[h1];
    m->he_face[g1] = f1;
    m->he_face[g0] = MESH_NONE;
    m->he_face[h1] = MESH_NONE;
    mesh_he_link(m, p, g1);
    mesh_he_link(m, g1, n);
    if (m->fhe[f1] == h1)
        m->fhe[f1] = g1;
    m->he_next[h1] = m->he_prev[h1] = MESH_NONE;
    m->he_next[g0] = m->he_prev[g0] = MESH_NONE;
    m->eflags[e] |= MESH_EF_CUT;
    m->eflags[g0 >> 1] = m->eflags[e];
}

int mesh_cut_edge(mesh *m, uint32_t e, uint32_t *new_e, kiri_error *err)
{
    kiri_error_clear(err);
    int rc = KIRI_OK;
    hvec oa = {0}, ob = {0}, sc = {0};
    if (!m || bad_edge(m, e))
        return kiri_fail(err, KIRI_ERR_INVALID, "cut_edge: edge %u is out of range or deleted", e);
    uint32_t h0 = mesh_edge_he(e), h1 = h0 + 1;
    if (is_bnd(m, h0) || is_bnd(m, h1))
        return kiri_fail(err, KIRI_ERR_INVALID, "cut_edge: edge %u is already a boundary edge", e);
    uint32_t a = m->he_to[h1], b = m->he_to[h0];
    if (collect_out(m, a, &oa) || collect_out(m, b, &ob) || hvec_reserve(&oa, oa.n + 1) ||
        hvec_reserve(&ob, ob.n + 1) || hvec_reserve(&sc, 2 * (oa.n + ob.n + 2)) ||
        mesh_reserve(m, m->nv, m->nh / 2 + 1, m->nf)) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "cut_edge: out of memory");
        goto out;
    }
    uint32_t g0 = mesh_add_edge(m);
    cut_loops(m, e, g0);
    oa.a[oa.n++] = g0;     /* a -> b, boundary */
    ob.a[ob.n++] = g0 + 1; /* b -> a, in the face of old 2e+1 */
    link_fans(m, a, oa.a, oa.n, sc.a);
    link_fans(m, b, ob.a, ob.n, sc.a);
    if (new_e)
        *new_e = g0 >> 1;
#ifdef KIRI_DEBUG
    const uint32_t touched[2] = {a, b};
    MESH_DEBUG_CHECK_AT(m, touched, 2);
#endif
out:
    hvec_free(&oa);
    hvec_free(&ob);
    hvec_free(&sc);
    return rc;
}

/* ---- split and merge vertices -------------------------------------------- */

int mesh_split_vertex(mesh *m, uint32_t v, uint32_t *out, size_t out_cap, size_t *n_out,
                      kiri_error *err)
{
    kiri_error_clear(err);
    int rc = KIRI_OK;
    hvec o = {0};
    if (!m || bad_vertex(m, v))
        return kiri_fail(err, KIRI_ERR_INVALID, "split_vertex: vertex %u is out of range or deleted", v);
#ifdef KIRI_DEBUG
    const size_t nv_before = m->nv; /* the new vertices come after it */
#endif
    if (collect_out(m, v, &o)) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "split_vertex: out of memory");
        goto out;
    }
    size_t fans = 0;
    for (size_t i = 0; i < o.n; i++)
        fans += is_bnd(m, o.a[i]);
    if (fans == 0)
        fans = 1;
    if (out && out_cap < fans) {
        rc = kiri_fail(err, KIRI_ERR_RANGE, "split_vertex: vertex %u has %zu fans but out holds only %zu", v,
                            fans, out_cap);
        goto out;
    }
    if (fans > 1) {
        if (mesh_reserve(m, m->nv + fans - 1, m->nh / 2, m->nf)) {
            rc = kiri_fail(err, KIRI_ERR_NOMEM, "split_vertex: out of memory");
            goto out;
        }
        size_t first = m->nv;
        open_fans(m, v, o.a, o.n, m->vhe[v]);
        if (out)
            for (size_t i = 1; i < fans; i++)
                out[i] = (uint32_t)(first + i - 1);
    }
    if (out)
        out[0] = v;
    if (n_out)
        *n_out = fans;
#ifdef KIRI_DEBUG
    MESH_DEBUG_CHECK_AT(m, &v, 1);
    for (uint32_t w = (uint32_t)nv_before; w < m->nv; w++)
        MESH_DEBUG_CHECK_AT(m, &w, 1);
#endif
out:
    hvec_free(&o);
    return rc;
}

int mesh_merge_vertices(mesh *m, uint32_t a, uint32_t b, kiri_error *err)
{
    kiri_error_clear(err);
    int rc = KIRI_OK;
    hvec o = {0}, sc = {0};
    if (!m || bad_vertex(m, a) || bad_vertex(m, b))
        return kiri_fail(err, KIRI_ERR_INVALID, "merge_vertices: vertex %u is out of range or deleted",
                              (!m || bad_vertex(m, a)) ? a : b);
    if (a == b)
        return kiri_fail(err, KIRI_ERR_INVALID, "merge_vertices: cannot merge vertex %u with itself", a);
    if (!mesh_vertex_is_boundary(m, a) || !mesh_vertex_is_boundary(m, b))
        return kiri_fail(err, KIRI_ERR_INVALID, "merge_vertices: vertex %u is not on the boundary",
                              mesh_vertex_is_boundary(m, a) ? b : a);
    if (collect_out(m, a, &o)) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "merge_vertices: out of memory");
        goto out;
    }
    size_t na = o.n;
    for (size_t i = 0; i < na; i++) {
        uint32_t h = o.a[i];
        if (m->he_to[h] == b) {
            rc = kiri_fail(err, KIRI_ERR_INVALID, "merge_vertices: vertices %u and %u are joined by edge %u", a, b,
                                h >> 1);
            goto out;
        }
        uint32_t f = m->he_face[h];
        if (f == MESH_NONE)
            continue;
        MESH_FOR_FACE_HE(m, f, g)
        {
            if (m->he_to[g] == b) {
                rc = kiri_fail(err, KIRI_ERR_INVALID, "merge_vertices: vertices %u and %u are corners of one face "
                                    "(%u)",
                                    a, b, f);
                goto out;
            }
        }
    }
    if (collect_out(m, b, &o) || hvec_reserve(&sc, 2 * o.n)) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "merge_vertices: out of memory");
        goto out;
    }
    for (size_t i = na; i < o.n; i++)
        m->he_to[mesh_opp(o.a[i])] = a;
    link_fans(m, a, o.a, o.n, sc.a);
    m->vhe[b] = MESH_NONE;
    mesh_delete_vertex(m, b);
    MESH_DEBUG_CHECK_AT(m, &a, 1);
out:
    hvec_free(&o);
    hvec_free(&sc);
    return rc;
}

/* Number of outgoing boundary halfedges of v (its fans, when on the boundary). */
static size_t count_fans(const hvec *o, const mesh *m)
{
    size_t k = 0;
    for (size_t i = 0; i < o->n; i++)
        k += is_bnd(m, o->a[i]);
    return k;
}

int mesh_merge_edges(mesh *m, uint32_t ha, uint32_t hb, uint32_t *kept, kiri_error *err)
{
    kiri_error_clear(err);
    int rc = KIRI_OK;
    hvec ou = {0}, ow = {0}, sc = {0};
    if (!m || bad_he(m, ha) || bad_he(m, hb))
        return kiri_fail(err, KIRI_ERR_INVALID, "merge_edges: halfedge %u is out of range or deleted",
                              (!m || bad_he(m, ha)) ? ha : hb);
    if (!is_bnd(m, ha) || !is_bnd(m, hb))
        return kiri_fail(err, KIRI_ERR_INVALID, "merge_edges: halfedge %u is not a boundary halfedge",
                              is_bnd(m, ha) ? hb : ha);
    uint32_t u = mesh_he_from(m, ha), w = m->he_to[ha];
    if ((ha >> 1) == (hb >> 1) || mesh_he_from(m, hb) != w || m->he_to[hb] != u)
        return kiri_fail(err, KIRI_ERR_INVALID, "merge_edges: halfedges %u (%u -> %u) and %u (%u -> %u) do not join "
                              "the same vertices in opposite directions",
                              ha, u, w, hb, mesh_he_from(m, hb), m->he_to[hb]);
    uint32_t ga = mesh_opp(ha), gb = mesh_opp(hb);
    if (collect_out(m, u, &ou) || collect_out(m, w, &ow) ||
        hvec_reserve(&sc, 2 * (ou.n + ow.n))) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "merge_edges: out of memory");
        goto out;
    }
    /* Closing a fan onto itself at a vertex that has other fans would leave
     * a closed fan no boundary halfedge links to (a non-manifold vertex). At
     * u the fan ending at ha must not be the one starting at gb; at w the
     * fan ending at hb must not be the one starting at ga. */
    if ((fan_end(m, gb) == ha && count_fans(&ou, m) > 1) ||
        (fan_end(m, ga) == hb && count_fans(&ow, m) > 1)) {
        rc = kiri_fail(err, KIRI_ERR_TOPOLOGY, "merge_edges: merging would close a fan at hinge vertex %u",
                            fan_end(m, gb) == ha ? u : w);
        goto out;
    }
    /* ha replaces gb in its face */
    uint32_t fb = m->he_face[gb], p = m->he_prev[gb], n = m->he_next[gb];
    m->he_face[ha] = fb;
    mesh_he_link(m, p, ha);
    mesh_he_link(m, ha, n);
    if (m->fhe[fb] == gb)
        m->fhe[fb] = ha;
    uint32_t eb = hb >> 1;
    m->eflags[ha >> 1] = (m->eflags[ha >> 1] | (m->eflags[eb] & ~(uint32_t)MESH_DELETED)) &
                         ~(uint32_t)MESH_EF_CUT;
    for (uint32_t k = 2 * eb; k < 2 * eb + 2; k++)
        m->he_next[k] = m->he_prev[k] = m->he_face[k] = MESH_NONE;
    mesh_delete_edge(m, eb);
    /* drop the deleted halfedges from the vertex lists */
    size_t j = 0;
    for (size_t i = 0; i < ou.n; i++)
        if (ou.a[i] != gb)
            ou.a[j++] = ou.a[i];
    ou.n = j;
    j = 0;
    for (size_t i = 0; i < ow.n; i++)
        if (ow.a[i] != hb)
            ow.a[j++] = ow.a[i];
    ow.n = j;
    link_fans(m, u, ou.a, ou.n, sc.a);
    link_fans(m, w, ow.a, ow.n, sc.a);
    if (kept)
        *kept = ha >> 1;
#ifdef KIRI_DEBUG
    const uint32_t touched[2] = {u, w};
    MESH_DEBUG_CHECK_AT(m, touched, 2);
#endif
out:
    hvec_free(&ou);
    hvec_free(&ow);
    hvec_free(&sc);
    return rc;
}

/* ---- combine and glue ---------------------------------------------------- */

static uint32_t shift(uint32_t i, size_t by) { return i == MESH_NONE ? i : (uint32_t)(i + by); }

int mesh_combine(const mesh *const *meshes, size_t n, mesh *out, mesh_offsets *offsets,
                 kiri_error *err)
{
    kiri_error_clear(err);
    if (!out || (n && !meshes))
        return kiri_fail(err, KIRI_ERR_INVALID, "combine: no meshes given");
    if (out->nv || out->nh || out->nf)
        return kiri_fail(err, KIRI_ERR_INVALID, "combine: the output mesh must be empty");
    size_t tv = 0, te = 0, tf = 0;
    for (size_t i = 0; i < n; i++) {
        const mesh *s = meshes[i];
        if (!s)
            return kiri_fail(err, KIRI_ERR_INVALID, "combine: mesh %zu is NULL",
                                  i);
        if (s->nv > MESH_MAX_INDEX - tv || s->nh / 2 > MESH_MAX_INDEX / 2 - te ||
            s->nf > MESH_MAX_INDEX - tf)
            return kiri_fail(err, KIRI_ERR_NOMEM, "combine: the combined mesh would be too large");
        tv += s->nv;
        te += s->nh / 2;
        tf += s->nf;
    }
    if (mesh_reserve(out, tv, te, tf)) {
        mesh_free(out);
        return kiri_fail(err, KIRI_ERR_NOMEM, "combine: out of memory");
    }
    size_t v0 = 0, e0 = 0, f0 = 0;
    for (size_t i = 0; i < n; i++) {
        const mesh *s = meshes[i];
        if (offsets) {
            offsets[i].v0 = v0;
            offsets[i].e0 = e0;
            offsets[i].f0 = f0;
        }
        if (s->nv) {
            memcpy(out->x + 3 * v0, s->x, 3 * s->nv * sizeof *s->x);
            memcpy(out->rest + 2 * v0, s->rest, 2 * s->nv * sizeof *s->rest);
            memcpy(out->vflags + v0, s->vflags, s->nv * sizeof *s->vflags);
        }
        for (size_t v = 0; v < s->nv; v++)
            out->vhe[v0 + v] = shift(s->vhe[v], 2 * e0);
        for (size_t h = 0; h < s->nh; h++) {
            out->he_next[2 * e0 + h] = shift(s->he_next[h], 2 * e0);
            out->he_prev[2 * e0 + h] = shift(s->he_prev[h], 2 * e0);
            out->he_to[2 * e0 + h] = shift(s->he_to[h], v0);
            out->he_face[2 * e0 + h] = shift(s->he_face[h], f0);
        }
        if (s->nh)
            memcpy(out->eflags + e0, s->eflags, s->nh / 2 * sizeof *s->eflags);
        for (size_t f = 0; f < s->nf; f++) {
            out->fhe[f0 + f] = shift(s->fhe[f], 2 * e0);
            out->fflags[f0 + f] = s->fflags[f];
        }
        out->live_v += s->live_v;
        out->live_e += s->live_e;
        out->live_f += s->live_f;
        v0 += s->nv;
        e0 += s->nh / 2;
        f0 += s->nf;
    }
    out->nv = tv;
    out->nh = 2 * te;
    out->nf = tf;
    MESH_DEBUG_CHECK(out);
    return KIRI_OK;
}

/* The boundary halfedge joining p and q (either direction): *dir = +1 when
 * it runs p -> q, -1 when q -> p. MESH_NONE when there is none. */
static uint32_t boundary_between(const mesh *m, uint32_t p, uint32_t q, int *dir)
{
    if (m->vhe[p] == MESH_NONE)
        return MESH_NONE;
    MESH_FOR_VERTEX_OUT(m, p, h)
    {
        if (m->he_to[h] != q)
            continue;
        if (is_bnd(m, h)) {
            *dir = 1;
            return h;
        }
        if (is_bnd(m, mesh_opp(h))) {
            *dir = -1;
            return mesh_opp(h);
        }
    }
    return MESH_NONE;
}

int mesh_glue(mesh *m, const uint32_t *path_a, const uint32_t *path_b, size_t n,
              kiri_error *err)
{
    kiri_error_clear(err);
    int rc = KIRI_OK;
    uint32_t *hs = NULL;
    mesh tmp;
    mesh_init(&tmp);
    if (!m || !path_a || !path_b || n < 2)
        return kiri_fail(err, KIRI_ERR_INVALID, "glue: two paths of at least 2 vertices are needed");
    for (size_t i = 0; i < n; i++)
        if (bad_vertex(m, path_a[i]) || bad_vertex(m, path_b[i]))
            return kiri_fail(err, KIRI_ERR_INVALID, "glue: vertex %u (path %c, item %zu) is out of range or deleted",
                                  bad_vertex(m, path_a[i]) ? path_a[i] : path_b[i],
                                  bad_vertex(m, path_a[i]) ? 'a' : 'b', i);
    hs = kiri_malloc(2 * (n - 1) * sizeof *hs);
    if (!hs) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "glue: out of memory");
        goto out;
    }
    for (size_t i = 0; i + 1 < n; i++) {
        int da = 0, db = 0;
        uint32_t ha = boundary_between(m, path_a[i], path_a[i + 1], &da);
        uint32_t hb = boundary_between(m, path_b[i], path_b[i + 1], &db);
        if (ha == MESH_NONE || hb == MESH_NONE) {
            const uint32_t *p = ha == MESH_NONE ? path_a : path_b;
            rc = kiri_fail(err, KIRI_ERR_TOPOLOGY, "glue: path %c has no boundary edge between vertices %u and %u "
                                "(items %zu and %zu)",
                                ha == MESH_NONE ? 'a' : 'b', p[i], p[i + 1], i, i + 1);
            goto out;
        }
        if (da == db) {
            rc = kiri_fail(err, KIRI_ERR_TOPOLOGY, "glue: paths a and b run the same way along the boundary at items "
                                "%zu-%zu, so the glued mesh would not be consistently oriented; "
                                "reverse one path",
                                i, i + 1);
            goto out;
        }
        /* hs[2i] runs p -> q and hs[2i+1] q -> p once the vertices are merged */
        hs[2 * i] = da > 0 ? ha : hb;
        hs[2 * i + 1] = da > 0 ? hb : ha;
    }
    rc = mesh_copy(&tmp, m, err);
    if (rc)
        goto out;
    for (size_t i = 0; i < n; i++) {
        if (path_a[i] == path_b[i])
            continue;
        rc = mesh_merge_vertices(&tmp, path_a[i], path_b[i], err);
        if (rc)
            goto out;
    }
    for (size_t i = 0; i + 1 < n; i++) {
        rc = mesh_merge_edges(&tmp, hs[2 * i], hs[2 * i + 1], NULL, err);
        if (rc)
            goto out;
    }
    mesh_free(m);
    *m = tmp;
    mesh_init(&tmp);
    MESH_DEBUG_CHECK(m);
out:
    mesh_free(&tmp);
    kiri_free(hs);
    return rc;
}

/* ---- cut along a set of edges -------------------------------------------- */

void mesh_cut_result_init(mesh_cut_result *r) { memset(r, 0, sizeof *r); }

void mesh_cut_result_free(mesh_cut_result *r)
{
    if (!r)
        return;
    kiri_free(r->origin);
    kiri_free(r->cut);
    kiri_free(r->twin);
    mesh_cut_result_init(r);
}

static int cmp_u32(const void *a, const void *b)
{
    uint32_t p = *(const uint32_t *)a, q = *(const uint32_t *)b;
    return (p > q) - (p < q);
}

/* Sort and drop repeats; returns the new length. */
static size_t sort_unique(uint32_t *a, size_t n)
{
    if (n == 0)
        return 0;
    qsort(a, n, sizeof *a, cmp_u32);
    size_t j = 1;
    for (size_t i = 1; i < n; i++)
        if (a[i] != a[j - 1])
            a[j++] = a[i];
    return j;
}

/* Index of e in the sorted cut list, or MESH_NONE. */
static uint32_t cut_index(const uint32_t *cut, size_t k, uint32_t e)
{
    const uint32_t *p = bsearch(&e, cut, k, sizeof *cut, cmp_u32);
    return p ? (uint32_t)(p - cut) : MESH_NONE;
}

int mesh_cut_along(mesh *m, const uint32_t *edges, size_t n, mesh_cut_result *res,
                   kiri_error *err)
{
    kiri_error_clear(err);
    int rc = KIRI_OK;
    uint32_t *cut = NULL, *verts = NULL, *list = NULL, *origin = NULL, *twin = NULL;
    size_t *start = NULL;
    if (!m || (n && !edges))
        return kiri_fail(err, KIRI_ERR_INVALID, "cut_along: no edge list");
    for (size_t i = 0; i < n; i++)
        if (bad_edge(m, edges[i]))
            return kiri_fail(err, KIRI_ERR_INVALID, "cut_along: edge %u (item %zu) is out of range or deleted",
                                  edges[i], i);
    size_t ne0 = m->nh / 2, nv0 = m->nv;
    cut = kiri_malloc((n ? n : 1) * sizeof *cut);
    if (!cut)
        goto nomem;
    if (n)
        memcpy(cut, edges, n * sizeof *cut);
    size_t nu = sort_unique(cut, n), k = 0;
    for (size_t i = 0; i < nu; i++) {
        uint32_t h = mesh_edge_he(cut[i]);
        if (!is_bnd(m, h) && !is_bnd(m, h + 1))
            cut[k++] = cut[i];
    }
    if (ne0 + k > MESH_MAX_INDEX / 2)
        goto nomem;

    /* The touched vertices, and for each its outgoing halfedges as they will
     * be after the cut: the current ones plus the copy of every cut edge. */
    size_t nt = 0, total = 0, nnew = 0;
    verts = kiri_malloc((k ? 2 * k : 1) * sizeof *verts);
    if (!verts)
        goto nomem;
    for (size_t j = 0; j < k; j++) {
        verts[2 * j] = m->he_to[2 * cut[j]];
        verts[2 * j + 1] = m->he_to[2 * cut[j] + 1];
    }
    nt = sort_unique(verts, 2 * k);
    start = kiri_malloc((nt + 1) * sizeof *start);
    if (!start)
        goto nomem;
    for (size_t t = 0; t < nt; t++) {
        size_t val = 0, ncut = 0, bout = 0;
        start[t] = total;
        MESH_FOR_VERTEX_OUT(m, verts[t], h)
        {
            val++;
            bout += is_bnd(m, h);
            ncut += cut_index(cut, k, h >> 1) != MESH_NONE;
        }
        total += val + ncut;
        nnew += bout + ncut - 1; /* ncut >= 1: at least one fan afterwards */
    }
    start[nt] = total;
    if (nv0 + nnew > MESH_MAX_INDEX)
        goto nomem;
    list = kiri_malloc((total ? total : 1) * sizeof *list);
    if (!list)
        goto nomem;
    for (size_t t = 0, i = 0; t < nt; t++) {
        MESH_FOR_VERTEX_OUT(m, verts[t], h)
        {
            list[i++] = h;
            uint32_t j = cut_index(cut, k, h >> 1);
            if (j != MESH_NONE)
                list[i++] = (uint32_t)(2 * (ne0 + j) + (h & 1u));
        }
    }
    if (res) {
        origin = kiri_malloc((nv0 + nnew ? nv0 + nnew : 1) * sizeof *origin);
        twin = kiri_malloc((k ? k : 1) * sizeof *twin);
        if (!origin || !twin)
            goto nomem;
    }
    if (mesh_reserve(m, nv0 + nnew, ne0 + k, m->nf))
        goto nomem;

    /* Everything is allocated: edit. */
    for (size_t j = 0; j < k; j++) {
        uint32_t g0 = mesh_add_edge(m);
        cut_loops(m, cut[j], g0);
        if (twin)
            twin[j] = g0 >> 1;
    }
    for (size_t t = 0; t < nt; t++) {
        size_t before = m->nv;
        open_fans(m, verts[t], list + start[t], start[t + 1] - start[t], MESH_NONE);
        if (origin)
            for (size_t w = before; w < m->nv; w++)
                origin[w] = verts[t];
    }
    if (res) {
        for (size_t v = 0; v < nv0; v++)
            origin[v] = (uint32_t)v;
        mesh_cut_result_free(res);
        res->origin = origin;
        res->n_origin = m->nv;
        res->first_new = nv0;
        res->n_new = m->nv - nv0;
        res->cut = cut;
        res->twin = twin;
        res->n_cut = k;
        res->n_ignored = nu - k;
        origin = twin = cut = NULL;
    }
    MESH_DEBUG_CHECK(m);
    goto out;
nomem:
    rc = kiri_fail(err, KIRI_ERR_NOMEM, "cut_along: out of memory");
out:
    kiri_free(cut);
    kiri_free(verts);
    kiri_free(start);
    kiri_free(list);
    kiri_free(origin);
    kiri_free(twin);
    return rc;
}
