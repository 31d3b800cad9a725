/* mesh.c - the index-based halfedge mesh: storage, building from faces,
 * queries, boundary linking at hinge vertices, compaction and validation. */
#include "mesh/mesh.h"

#include "base/alloc.h"
#include "base/vec3.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void mesh_init(mesh *m) { memset(m, 0, sizeof *m); }

void mesh_free(mesh *m)
{
    if (!m)
        return;
    kiri_free(m->x);
    kiri_free(m->rest);
    kiri_free(m->vflags);
    kiri_free(m->vhe);
    kiri_free(m->he_next);
    kiri_free(m->he_prev);
    kiri_free(m->he_to);
    kiri_free(m->he_face);
    kiri_free(m->eflags);
    kiri_free(m->fhe);
    kiri_free(m->fflags);
    mesh_init(m);
}

/* Grow every array of a group to at least `need` elements. A failure leaves
 * the capacity unchanged (arrays already grown are merely larger). */
static int grow_group(void **arrs[], const size_t elem[], size_t narr, size_t *cap, size_t need)
{
    if (need <= *cap)
        return 0;
    size_t ncap = *cap ? *cap : 16;
    while (ncap < need) {
        if (ncap > MESH_MAX_INDEX / 2) {
            ncap = need;
            break;
        }
        ncap *= 2;
    }
    for (size_t i = 0; i < narr; i++) {
        void *q = kiri_realloc_array(*arrs[i], ncap, elem[i]);
        if (!q)
            return -1;
        *arrs[i] = q;
    }
    *cap = ncap;
    return 0;
}

/* The attribute arrays of each element kind grow together, so that an
 * index valid in one is valid in all (the parallel arrays stay in step). */
static int reserve_v(mesh *m, size_t nv)
{
    void **a[] = {(void **)&m->x, (void **)&m->rest, (void **)&m->vflags, (void **)&m->vhe};
    const size_t e[] = {3 * sizeof(double), 2 * sizeof(double), sizeof(uint32_t), sizeof(uint32_t)};
    return grow_group(a, e, 4, &m->cap_v, nv);
}

static int reserve_h(mesh *m, size_t nh)
{
    void **a[] = {(void **)&m->he_next, (void **)&m->he_prev, (void **)&m->he_to, (void **)&m->he_face};
    const size_t e[] = {sizeof(uint32_t), sizeof(uint32_t), sizeof(uint32_t), sizeof(uint32_t)};
    size_t cap = m->cap_h;
    if (grow_group(a, e, 4, &cap, nh))
        return -1;
    /* eflags holds one entry per edge: half the halfedge capacity. */
    if (cap != m->cap_h) {
        void *q = kiri_realloc_array(m->eflags, cap / 2 + 1, sizeof(uint32_t));
        if (!q)
            return -1;
        m->eflags = q;
        m->cap_h = cap;
    }
    return 0;
}

static int reserve_f(mesh *m, size_t nf)
{
    void **a[] = {(void **)&m->fhe, (void **)&m->fflags};
    const size_t e[] = {sizeof(uint32_t), sizeof(uint32_t)};
    return grow_group(a, e, 2, &m->cap_f, nf);
}

int mesh_reserve(mesh *m, size_t nv, size_t ne, size_t nf)
{
    if (nv > MESH_MAX_INDEX || ne > MESH_MAX_INDEX / 2 || nf > MESH_MAX_INDEX)
        return KIRI_ERR_NOMEM;
    if (reserve_v(m, nv) || reserve_h(m, 2 * ne) || reserve_f(m, nf))
        return KIRI_ERR_NOMEM;
    return KIRI_OK;
}

uint32_t mesh_add_vertex(mesh *m, const double x[3], const double rest[2])
{
    if (m->nv >= MESH_MAX_INDEX || reserve_v(m, m->nv + 1))
        return MESH_NONE;
    size_t v = m->nv++;
    for (int k = 0; k < 3; k++)
        m->x[3 * v + k] = x ? x[k] : 0.0;
    m->rest[2 * v] = rest ? rest[0] : (x ? x[0] : 0.0);
    m->rest[2 * v + 1] = rest ? rest[1] : (x ? x[1] : 0.0);
    m->vflags[v] = 0;
    m->vhe[v] = MESH_NONE;
    m->live_v++;
    return (uint32_t)v;
}

/* An edge is its two halfedges 2e and 2e+1, added together: nh stays even. */
uint32_t mesh_add_edge(mesh *m)
{
    if (m->nh + 2 > MESH_MAX_INDEX || reserve_h(m, m->nh + 2))
        return MESH_NONE;
    size_t h = m->nh;
    m->nh += 2;
    for (size_t k = h; k < h + 2; k++)
        m->he_next[k] = m->he_prev[k] = m->he_to[k] = m->he_face[k] = MESH_NONE;
    m->eflags[h / 2] = 0;
    m->live_e++;
    return (uint32_t)h;
}

uint32_t mesh_add_face(mesh *m)
{
    if (m->nf >= MESH_MAX_INDEX || reserve_f(m, m->nf + 1))
        return MESH_NONE;
    size_t f = m->nf++;
    m->fhe[f] = MESH_NONE;
    m->fflags[f] = 0;
    m->live_f++;
    return (uint32_t)f;
}

void mesh_delete_vertex(mesh *m, uint32_t v)
{
    if (v < m->nv && !(m->vflags[v] & MESH_DELETED)) {
        m->vflags[v] |= MESH_DELETED;
        m->live_v--;
    }
}

void mesh_delete_edge(mesh *m, uint32_t e)
{
    if (e < m->nh / 2 && !(m->eflags[e] & MESH_DELETED)) {
        m->eflags[e] |= MESH_DELETED;
        m->live_e--;
    }
}

void mesh_delete_face(mesh *m, uint32_t f)
{
    if (f < m->nf && !(m->fflags[f] & MESH_DELETED)) {
        m->fflags[f] |= MESH_DELETED;
        m->live_f--;
    }
}

/* ---- boundary linking ---------------------------------------------------- */

/* The halfedges out of v fall into fans: maximal runs of faces joined
 * through interior edges, walked h -> opp(prev(h)). A fan is closed (v
 * interior) or open: it starts at an outgoing halfedge whose opposite is a
 * boundary halfedge (ib, coming into v) and ends at an outgoing boundary
 * halfedge (ob). Linking sets next(ib of fan j+1) = ob of fan j, so that
 * circulating from fan j's last halfedge ob, opp(prev(ob)) enters fan j+1:
 * that is what lets MESH_FOR_VERTEX_OUT visit every fan, hinges included.
 * It reads only the face loops (and writes only boundary next/prev and
 * vhe), so edits fix the face loops first and relink after. relink is
 * mesh_relink_vertex_scratch without the clearing of err. */
static int relink(mesh *m, uint32_t v, const uint32_t *out, size_t n, uint32_t *scratch, kiri_error *err)
{
    if (n == 0) {
        m->vhe[v] = MESH_NONE;
        return KIRI_OK;
    }
    size_t k = 0, kout = 0;
    for (size_t i = 0; i < n; i++) {
        if (m->he_face[out[i] ^ 1u] == MESH_NONE)
            k++;
        if (m->he_face[out[i]] == MESH_NONE)
            kout++;
    }
    if (k != kout)
        return kiri_fail(err, KIRI_ERR_TOPOLOGY, "vertex %u: %zu incoming but %zu outgoing boundary halfedges", v, k,
                              kout);
    if (k == 0) {
        /* An interior vertex: its faces must form one closed fan. */
        uint32_t h = out[0];
        size_t steps = 0;
        do {
            uint32_t p = m->he_prev[h];
            if (p == MESH_NONE || ++steps > n)
                break;
            h = p ^ 1u;
        } while (h != out[0]);
        if (steps != n || h != out[0])
            return kiri_fail(err, KIRI_ERR_TOPOLOGY, "vertex %u: its faces form separate closed fans (non-manifold "
                                  "vertex)",
                                  v);
        m->vhe[v] = out[0];
        return KIRI_OK;
    }
    uint32_t *b_in = scratch, *b_out = scratch + n;
    size_t j = 0, total = 0;
    for (size_t i = 0; i < n; i++) {
        uint32_t ib = out[i] ^ 1u;
        if (m->he_face[ib] != MESH_NONE)
            continue;
        /* Walk the fan that starts after the incoming boundary halfedge ib. */
        uint32_t h = out[i];
        size_t steps = 1;
        while (m->he_face[h] != MESH_NONE) {
            uint32_t p = m->he_prev[h];
            if (p == MESH_NONE || ++steps > n)
                return kiri_fail(err, KIRI_ERR_TOPOLOGY, "vertex %u: fan starting at halfedge %u does not end on the "
                                      "boundary",
                                      v, out[i]);
            h = p ^ 1u;
        }
        b_in[j] = ib;
        b_out[j] = h;
        j++;
        total += steps;
    }
    if (total != n)
        return kiri_fail(err, KIRI_ERR_TOPOLOGY, "vertex %u: fans cover %zu of its %zu halfedges", v, total, n);
    /* Chain the fans into one cycle: after fan j's last (boundary) halfedge
     * comes fan j+1, entered through its incoming boundary halfedge. */
    for (j = 0; j < k; j++) {
        uint32_t ib = b_in[(j + 1) % k], ob = b_out[j];
        mesh_he_link(m, ib, ob);
    }
    m->vhe[v] = b_out[0];
    return KIRI_OK;
}

/* relink with scratch of its own. */
static int relink_alloc(mesh *m, uint32_t v, const uint32_t *out, size_t n, kiri_error *err)
{
    uint32_t *scratch = kiri_malloc((n ? 2 * n : 1) * sizeof *scratch);
    if (!scratch)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory relinking vertex %u", v);
    int rc = relink(m, v, out, n, scratch, err);
    kiri_free(scratch);
    return rc;
}

int mesh_relink_vertex(mesh *m, uint32_t v, const uint32_t *out, size_t n, kiri_error *err)
{
    kiri_error_clear(err);
    return relink_alloc(m, v, out, n, err);
}

int mesh_relink_vertex_scratch(mesh *m, uint32_t v, const uint32_t *out, size_t n,
                               uint32_t *scratch, kiri_error *err)
{
    kiri_error_clear(err);
    return relink(m, v, out, n, scratch, err);
}

/* ---- building from a face list ------------------------------------------- */

/* mesh_build runs in the steps below, each a function of its own. Corners
 * are numbered 0 .. nc-1 in face order (corner c of the input is
 * face_verts[face_start[0] + c]); corner c is also the directed edge from
 * its vertex to the next corner of its face, and becomes one halfedge. */

struct corner {
    uint32_t lo, hi; /* the edge's vertices, sorted */
    uint32_t he;     /* index of the halfedge in face-corner order */
};

/* What the steps of mesh_build share. */
typedef struct build_ws {
    size_t nv, nf, nc;        /* vertices, faces, corners */
    const size_t *face_start; /* the input faces, CSR */
    const uint32_t *face_verts;
    struct corner *cs; /* the corners, grouped by edge (see build_sort_corners) */
    size_t *bucket;    /* nv + 1: cs[bucket[v] .. bucket[v+1]-1] have lo == v */
    uint32_t *cfrom;   /* nc: the vertex each corner starts at */
    uint32_t *che;     /* nc: the halfedge each corner became */
} build_ws;

static int corner_cmp(const void *a, const void *b)
{
    const struct corner *p = a, *q = b;
    if (p->hi != q->hi)
        return p->hi < q->hi ? -1 : 1;
    return p->he < q->he ? -1 : p->he > q->he;
}

/* Which face a corner-order halfedge index belongs to (binary search). */
static size_t face_of_corner(const size_t *face_start, size_t nf, size_t c)
{
    size_t lo = 0, hi = nf;
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (face_start[mid] <= c)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

/* Reject what no mesh can hold: sizes past the index range, non-finite
 * coordinates, faces of fewer than 3 corners, corners out of range or
 * repeated. Sets b->nc. Touches no memory but the input's. */
static int build_check_input(build_ws *b, const double *x, const double *rest, kiri_error *err)
{
    size_t nv = b->nv, nf = b->nf;
    const size_t *face_start = b->face_start;
    const uint32_t *face_verts = b->face_verts;
    if (nv > MESH_MAX_INDEX || nf > MESH_MAX_INDEX)
        return kiri_fail(err, KIRI_ERR_RANGE, "mesh too large: %zu vertices, %zu faces", nv, nf);
    for (size_t i = 0; i < 3 * nv; i++)
        if (!isfinite(x[i]))
            return kiri_fail(err, KIRI_ERR_NUMERIC, "vertex %zu: coordinate is not a finite number", i / 3);
    if (rest)
        for (size_t i = 0; i < 2 * nv; i++)
            if (!isfinite(rest[i]))
                return kiri_fail(err, KIRI_ERR_NUMERIC, "vertex %zu: rest coordinate is not a finite number", i / 2);
    b->nc = nf ? face_start[nf] - face_start[0] : 0;
    for (size_t f = 0; f < nf; f++) {
        if (face_start[f + 1] < face_start[f] + 3)
            return kiri_fail(err, KIRI_ERR_TOPOLOGY, "face %zu has fewer than 3 corners", f);
        size_t a = face_start[f], e = face_start[f + 1];
        for (size_t i = a; i < e; i++) {
            if (face_verts[i] >= nv)
                return kiri_fail(err, KIRI_ERR_TOPOLOGY, "face %zu: vertex index %u out of range (%zu vertices)", f,
                                 face_verts[i], nv);
            /* A corner repeated in one face is degenerate (checked for small
             * faces exactly, for large ones between neighbours). */
            if (e - a <= 16) {
                for (size_t j = a; j < i; j++)
                    if (face_verts[j] == face_verts[i])
                        return kiri_fail(err, KIRI_ERR_TOPOLOGY, "face %zu uses vertex %u twice", f, face_verts[i]);
            } else if (face_verts[i] == face_verts[i + 1 < e ? i + 1 : a]) {
                return kiri_fail(err, KIRI_ERR_TOPOLOGY, "face %zu uses vertex %u twice", f, face_verts[i]);
            }
        }
    }
    if (b->nc > MESH_MAX_INDEX / 2)
        return kiri_fail(err, KIRI_ERR_RANGE, "mesh too large: %zu corners", b->nc);
    return KIRI_OK;
}

/* Bucket every directed corner edge by its smaller vertex (a counting sort
 * into b->cs, b->bucket), recording each corner's start vertex in b->cfrom.
 * Each bucket is sorted by the larger vertex later, in build_count_edges.
 * -1 on out of memory (b->cs etc. may then be partly allocated). */
static int build_sort_corners(build_ws *b)
{
    size_t nv = b->nv, nf = b->nf, nc = b->nc;
    const size_t *face_start = b->face_start;
    const uint32_t *face_verts = b->face_verts;
    b->cs = kiri_malloc((nc ? nc : 1) * sizeof *b->cs);
    b->bucket = kiri_calloc(nv + 1, sizeof *b->bucket);
    b->cfrom = kiri_malloc((nc ? nc : 1) * sizeof *b->cfrom);
    b->che = kiri_malloc((nc ? nc : 1) * sizeof *b->che);
    if (!b->cs || !b->bucket || !b->cfrom || !b->che)
        return -1;
    size_t *bucket = b->bucket;
    for (size_t f = 0; f < nf; f++) {
        size_t a = face_start[f], e = face_start[f + 1];
        for (size_t i = a; i < e; i++) {
            uint32_t u = face_verts[i], w = face_verts[i + 1 < e ? i + 1 : a];
            b->cfrom[i - face_start[0]] = u;
            bucket[(u < w ? u : w) + 1]++;
        }
    }
    for (size_t v = 0; v < nv; v++)
        bucket[v + 1] += bucket[v];
    size_t *fill = kiri_malloc((nv ? nv : 1) * sizeof *fill);
    if (!fill)
        return -1;
    memcpy(fill, bucket, nv * sizeof *fill);
    for (size_t f = 0; f < nf; f++) {
        size_t a = face_start[f], e = face_start[f + 1];
        for (size_t i = a; i < e; i++) {
            uint32_t u = face_verts[i], w = face_verts[i + 1 < e ? i + 1 : a];
            uint32_t lo = u < w ? u : w;
            struct corner *c = &b->cs[fill[lo]++];
            c->lo = lo;
            c->hi = u < w ? w : u;
            c->he = (uint32_t)(i - face_start[0]);
        }
    }
    kiri_free(fill);
    return 0;
}

/* Sort each bucket by the larger vertex, so that the corners of one edge
 * stand together (in corner order, by corner_cmp's tie-break), count the
 * edges into *ne, and reject an edge of three or more corners
 * (non-manifold) or two corners running the same way (inconsistent
 * orientation): a manifold, oriented edge has one corner or two opposite ones. */
static int build_count_edges(build_ws *b, size_t *ne, kiri_error *err)
{
    struct corner *cs = b->cs;
    const uint32_t *cfrom = b->cfrom;
    *ne = 0;
    for (size_t v = 0; v < b->nv; v++) {
        size_t a = b->bucket[v], e = b->bucket[v + 1];
        if (e - a > 1)
            qsort(cs + a, e - a, sizeof *cs, corner_cmp);
        for (size_t i = a; i < e;) {
            size_t j = i + 1;
            while (j < e && cs[j].hi == cs[i].hi)
                j++;
            if (j - i > 2) {
                size_t f = face_of_corner(b->face_start, b->nf, cs[i + 2].he + b->face_start[0]);
                return kiri_fail(err, KIRI_ERR_TOPOLOGY, "face %zu: edge %u-%u is shared by more than two faces "
                                 "(non-manifold edge)",
                                 f, cs[i].lo, cs[i].hi);
            }
            if (j - i == 2 && cfrom[cs[i].he] == cfrom[cs[i + 1].he]) {
                size_t f = face_of_corner(b->face_start, b->nf, cs[i + 1].he + b->face_start[0]);
                return kiri_fail(err, KIRI_ERR_TOPOLOGY, "face %zu: edge %u-%u runs the same way as in another face "
                                 "(inconsistent orientation)",
                                 f, cfrom[cs[i].he], cfrom[cs[i].he] == cs[i].lo ? cs[i].hi : cs[i].lo);
            }
            (*ne)++;
            i = j;
        }
    }
    return KIRI_OK;
}

/* Copy the vertices in: positions, rest positions (x and y of x when rest
 * is NULL), no flags, no halfedge yet. */
static void build_vertices(mesh *m, size_t nv, const double *x, const double *rest)
{
    m->nv = m->live_v = nv;
    for (size_t v = 0; v < nv; v++) {
        memcpy(&m->x[3 * v], &x[3 * v], 3 * sizeof(double));
        m->rest[2 * v] = rest ? rest[2 * v] : x[3 * v];
        m->rest[2 * v + 1] = rest ? rest[2 * v + 1] : x[3 * v + 1];
        m->vflags[v] = 0;
        m->vhe[v] = MESH_NONE;
    }
}

/* Number the edges in bucket order: edge e's even halfedge 2e is its first
 * corner (the lowest corner index), 2e+1 the other corner or, for a border
 * edge, a new boundary halfedge. Sets he_to and b->che; next, prev and
 * face stay MESH_NONE. */
static void build_edges(mesh *m, build_ws *b, size_t ne)
{
    const struct corner *cs = b->cs;
    m->nh = 2 * ne;
    m->live_e = ne;
    for (size_t h = 0; h < m->nh; h++)
        m->he_next[h] = m->he_prev[h] = m->he_to[h] = m->he_face[h] = MESH_NONE;
    for (size_t e = 0; e < ne; e++)
        m->eflags[e] = 0;
    size_t e = 0;
    for (size_t v = 0; v < b->nv; v++) {
        size_t a = b->bucket[v], end = b->bucket[v + 1];
        for (size_t i = a; i < end;) {
            size_t j = i + 1;
            while (j < end && cs[j].hi == cs[i].hi)
                j++;
            uint32_t u = b->cfrom[cs[i].he], w = u == cs[i].lo ? cs[i].hi : cs[i].lo;
            b->che[cs[i].he] = (uint32_t)(2 * e);
            m->he_to[2 * e] = w;
            m->he_to[2 * e + 1] = u;
            if (j - i == 2)
                b->che[cs[i + 1].he] = (uint32_t)(2 * e + 1);
            e++;
            i = j;
        }
    }
}

/* Close each face's loop through its corners' halfedges, in corner order;
 * fhe[f] is the halfedge of its first corner. */
static void build_faces(mesh *m, const build_ws *b)
{
    m->nf = m->live_f = b->nf;
    for (size_t f = 0; f < b->nf; f++) {
        size_t a = b->face_start[f] - b->face_start[0], e = b->face_start[f + 1] - b->face_start[0];
        m->fflags[f] = 0;
        m->fhe[f] = b->che[a];
        for (size_t i = a; i < e; i++) {
            uint32_t h = b->che[i], hn = b->che[i + 1 < e ? i + 1 : a];
            m->he_face[h] = (uint32_t)f;
            mesh_he_link(m, h, hn);
        }
    }
}

/* List every vertex's outgoing halfedges (a counting sort by from-vertex),
 * then link the boundary halfedges around each vertex (relink_alloc): this
 * closes the boundary loops and sets vhe. The face loops must be complete. */
static int build_link_vertices(mesh *m, size_t nv, kiri_error *err)
{
    int rc = KIRI_OK;
    size_t *ostart = kiri_calloc(nv + 1, sizeof *ostart);
    size_t *ofill = kiri_malloc((nv ? nv : 1) * sizeof *ofill);
    uint32_t *outl = kiri_malloc((m->nh ? m->nh : 1) * sizeof *outl);
    if (!ostart || !ofill || !outl) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory building a mesh of %zu vertices and %zu faces", nv,
                       m->nf);
        goto out;
    }
    for (size_t h = 0; h < m->nh; h++)
        ostart[m->he_to[h ^ 1] + 1]++;
    for (size_t v = 0; v < nv; v++)
        ostart[v + 1] += ostart[v];
    memcpy(ofill, ostart, nv * sizeof *ofill);
    for (size_t h = 0; h < m->nh; h++)
        outl[ofill[m->he_to[h ^ 1]]++] = (uint32_t)h;
    for (size_t v = 0; v < nv; v++) {
        rc = relink_alloc(m, (uint32_t)v, outl + ostart[v], ostart[v + 1] - ostart[v], err);
        if (rc)
            break;
    }
out:
    kiri_free(ostart);
    kiri_free(ofill);
    kiri_free(outl);
    return rc;
}

int mesh_build(mesh *m, size_t nv, const double *x, const double *rest, size_t nf,
               const size_t *face_start, const uint32_t *face_verts, kiri_error *err)
{
    kiri_error_clear(err);
    int rc = KIRI_OK;
    build_ws b = {nv, nf, 0, face_start, face_verts, NULL, NULL, NULL, NULL};
    size_t ne = 0;

    if (m->nv || m->nh || m->nf)
        return kiri_fail(err, KIRI_ERR_INVALID, "mesh_build needs an empty mesh");
    if ((rc = build_check_input(&b, x, rest, err)))
        return rc;
    if (build_sort_corners(&b)) {
        rc = KIRI_ERR_NOMEM;
        goto nomem;
    }
    if ((rc = build_count_edges(&b, &ne, err)))
        goto out;
    if (mesh_reserve(m, nv, ne, nf)) {
        rc = KIRI_ERR_NOMEM;
        goto nomem;
    }
    /* From here on nothing can fail but the vertex linking's memory. */
    build_vertices(m, nv, x, rest);
    build_edges(m, &b, ne);
    build_faces(m, &b);
    rc = build_link_vertices(m, nv, err);
    goto out;

nomem:
    rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory building a mesh of %zu vertices and %zu faces", nv, nf);
out:
    kiri_free(b.cs);
    kiri_free(b.bucket);
    kiri_free(b.cfrom);
    kiri_free(b.che);
    if (rc)
        mesh_free(m);
    return rc;
}

int mesh_copy(mesh *dst, const mesh *src, kiri_error *err)
{
    kiri_error_clear(err);
    if (dst->nv || dst->nh || dst->nf)
        return kiri_fail(err, KIRI_ERR_INVALID, "mesh_copy needs an empty mesh");
    if (mesh_reserve(dst, src->nv, src->nh / 2, src->nf)) {
        mesh_free(dst);
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory copying a mesh");
    }
    memcpy(dst->x, src->x, 3 * src->nv * sizeof(double));
    memcpy(dst->rest, src->rest, 2 * src->nv * sizeof(double));
    memcpy(dst->vflags, src->vflags, src->nv * sizeof(uint32_t));
    memcpy(dst->vhe, src->vhe, src->nv * sizeof(uint32_t));
    memcpy(dst->he_next, src->he_next, src->nh * sizeof(uint32_t));
    memcpy(dst->he_prev, src->he_prev, src->nh * sizeof(uint32_t));
    memcpy(dst->he_to, src->he_to, src->nh * sizeof(uint32_t));
    memcpy(dst->he_face, src->he_face, src->nh * sizeof(uint32_t));
    memcpy(dst->eflags, src->eflags, src->nh / 2 * sizeof(uint32_t));
    memcpy(dst->fhe, src->fhe, src->nf * sizeof(uint32_t));
    memcpy(dst->fflags, src->fflags, src->nf * sizeof(uint32_t));
    dst->nv = src->nv;
    dst->nh = src->nh;
    dst->nf = src->nf;
    dst->live_v = src->live_v;
    dst->live_e = src->live_e;
    dst->live_f = src->live_f;
    return KIRI_OK;
}

/* ---- compaction ---------------------------------------------------------- */

/* Compaction renumbers in place: live elements keep their order, so an
 * element's new index is never above its old one and moving them in
 * ascending order never overwrites one not yet moved. An edge keeps its
 * two halfedges together (2e, 2e+1 -> 2e', 2e'+1), so h ^ 1 stays the
 * opposite. */

static uint32_t remap_he(const uint32_t *emap, uint32_t h)
{
    if (h == MESH_NONE)
        return MESH_NONE;
    uint32_t e = emap[h >> 1];
    return e == MESH_NONE ? MESH_NONE : (e << 1) | (h & 1u);
}

int mesh_compact(mesh *m, mesh_remap *map, kiri_error *err)
{
    kiri_error_clear(err);
    size_t ne = m->nh / 2;
    uint32_t *vmap = kiri_malloc((m->nv ? m->nv : 1) * sizeof *vmap);
    uint32_t *emap = kiri_malloc((ne ? ne : 1) * sizeof *emap);
    uint32_t *fmap = kiri_malloc((m->nf ? m->nf : 1) * sizeof *fmap);
    if (map)
        memset(map, 0, sizeof *map);
    if (!vmap || !emap || !fmap) {
        kiri_free(vmap);
        kiri_free(emap);
        kiri_free(fmap);
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory compacting a mesh");
    }
    uint32_t n = 0;
    for (size_t v = 0; v < m->nv; v++)
        vmap[v] = (m->vflags[v] & MESH_DELETED) ? MESH_NONE : n++;
    n = 0;
    for (size_t e = 0; e < ne; e++)
        emap[e] = (m->eflags[e] & MESH_DELETED) ? MESH_NONE : n++;
    n = 0;
    for (size_t f = 0; f < m->nf; f++)
        fmap[f] = (m->fflags[f] & MESH_DELETED) ? MESH_NONE : n++;

    for (size_t v = 0; v < m->nv; v++) {
        uint32_t nvx = vmap[v];
        if (nvx == MESH_NONE)
            continue;
        memmove(&m->x[3 * nvx], &m->x[3 * v], 3 * sizeof(double));
        memmove(&m->rest[2 * nvx], &m->rest[2 * v], 2 * sizeof(double));
        m->vflags[nvx] = m->vflags[v];
        m->vhe[nvx] = remap_he(emap, m->vhe[v]);
    }
    for (size_t e = 0; e < ne; e++) {
        uint32_t ne2 = emap[e];
        if (ne2 == MESH_NONE)
            continue;
        m->eflags[ne2] = m->eflags[e];
        for (uint32_t s = 0; s < 2; s++) {
            size_t h = 2 * e + s, h2 = 2 * (size_t)ne2 + s;
            uint32_t to = m->he_to[h], fc = m->he_face[h];
            m->he_next[h2] = remap_he(emap, m->he_next[h]);
            m->he_prev[h2] = remap_he(emap, m->he_prev[h]);
            m->he_to[h2] = to == MESH_NONE ? MESH_NONE : vmap[to];
            m->he_face[h2] = fc == MESH_NONE ? MESH_NONE : fmap[fc];
        }
    }
    for (size_t f = 0; f < m->nf; f++) {
        uint32_t nf2 = fmap[f];
        if (nf2 == MESH_NONE)
            continue;
        m->fflags[nf2] = m->fflags[f];
        m->fhe[nf2] = remap_he(emap, m->fhe[f]);
    }
    if (map) {
        map->vmap = vmap;
        map->emap = emap;
        map->fmap = fmap;
        map->nv = m->nv;
        map->ne = ne;
        map->nf = m->nf;
    } else {
        kiri_free(vmap);
        kiri_free(emap);
        kiri_free(fmap);
    }
    m->nv = m->live_v;
    m->nh = 2 * m->live_e;
    m->nf = m->live_f;
    MESH_DEBUG_CHECK(m);
    return KIRI_OK;
}

void mesh_remap_free(mesh_remap *map)
{
    if (!map)
        return;
    kiri_free(map->vmap);
    kiri_free(map->emap);
    kiri_free(map->fmap);
    memset(map, 0, sizeof *map);
}

int mesh_is_compact(const mesh *m)
{
    return m->live_v == m->nv && 2 * m->live_e == m->nh && m->live_f == m->nf;
}

/* ---- queries ------------------------------------------------------------- */

long mesh_euler(const mesh *m) { return (long)m->live_v - (long)m->live_e + (long)m->live_f; }

int mesh_vertex_is_boundary(const mesh *m, uint32_t v)
{
    uint32_t h = m->vhe[v];
    return h == MESH_NONE || m->he_face[h] == MESH_NONE;
}

int mesh_edge_is_boundary(const mesh *m, uint32_t e)
{
    return m->he_face[2 * e] == MESH_NONE || m->he_face[2 * e + 1] == MESH_NONE;
}

size_t mesh_vertex_valence(const mesh *m, uint32_t v)
{
    size_t n = 0;
    MESH_FOR_VERTEX_OUT(m, v, h)
    {
        (void)h;
        n++;
    }
    return n;
}

size_t mesh_vertex_fans(const mesh *m, uint32_t v)
{
    size_t n = 0, faces = 0;
    MESH_FOR_VERTEX_OUT(m, v, h)
    {
        if (m->he_face[h] == MESH_NONE)
            n++;
        else
            faces++;
    }
    return n ? n : (faces ? 1 : 0);
}

size_t mesh_face_degree(const mesh *m, uint32_t f)
{
    size_t n = 0;
    MESH_FOR_FACE_HE(m, f, h)
    {
        (void)h;
        n++;
    }
    return n;
}

double mesh_edge_length(const mesh *m, uint32_t e)
{
    double d[3];
    sub3(&m->x[3 * m->he_to[2 * e]], &m->x[3 * m->he_to[2 * e + 1]], d);
    return norm3(d);
}

double mesh_edge_rest_length(const mesh *m, uint32_t e)
{
    const double *a = &m->rest[2 * m->he_to[2 * e]], *b = &m->rest[2 * m->he_to[2 * e + 1]];
    return hypot(a[0] - b[0], a[1] - b[1]);
}

double mesh_face_area(const mesh *m, uint32_t f)
{
    double s[3] = {0, 0, 0};
    const double *o = &m->x[3 * m->he_to[m->he_prev[m->fhe[f]]]];
    MESH_FOR_FACE_HE(m, f, h)
    {
        const double *a = &m->x[3 * mesh_he_from(m, h)], *b = &m->x[3 * m->he_to[h]];
        double p[3] = {a[0] - o[0], a[1] - o[1], a[2] - o[2]};
        double q[3] = {b[0] - o[0], b[1] - o[1], b[2] - o[2]};
        s[0] += p[1] * q[2] - p[2] * q[1];
        s[1] += p[2] * q[0] - p[0] * q[2];
        s[2] += p[0] * q[1] - p[1] * q[0];
    }
    return 0.5 * sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
}

double mesh_face_rest_area(const mesh *m, uint32_t f)
{
    double s = 0;
    const double *o = &m->rest[2 * m->he_to[m->he_prev[m->fhe[f]]]];
    MESH_FOR_FACE_HE(m, f, h)
    {
        const double *a = &m->rest[2 * mesh_he_from(m, h)], *b = &m->rest[2 * m->he_to[h]];
        s += (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    }
    return 0.5 * s;
}

double mesh_total_area(const mesh *m)
{
    double s = 0;
    for (uint32_t f = 0; f < m->nf; f++)
        if (!mesh_face_deleted(m, f))
            s += mesh_face_area(m, f);
    return s;
}

double mesh_total_rest_area(const mesh *m)
{
    double s = 0;
    for (uint32_t f = 0; f < m->nf; f++)
        if (!mesh_face_deleted(m, f))
            s += mesh_face_rest_area(m, f);
    return s;
}

double mesh_mean_edge_rest_length(const mesh *m)
{
    double s = 0;
    size_t n = 0;
    for (uint32_t e = 0; e < m->nh / 2; e++)
        if (!mesh_edge_deleted(m, e)) {
            s += mesh_edge_rest_length(m, e);
            n++;
        }
    return n ? s / (double)n : 0.0;
}

void mesh_bbox(const mesh *m, double lo[3], double hi[3])
{
    int any = 0;
    for (int k = 0; k < 3; k++)
        lo[k] = hi[k] = 0;
    for (size_t v = 0; v < m->nv; v++) {
        if (m->vflags[v] & MESH_DELETED)
            continue;
        for (int k = 0; k < 3; k++) {
            double c = m->x[3 * v + k];
            if (!any || c < lo[k])
                lo[k] = c;
            if (!any || c > hi[k])
                hi[k] = c;
        }
        any = 1;
    }
}

void mesh_rest_bbox(const mesh *m, double lo[2], double hi[2])
{
    int any = 0;
    lo[0] = lo[1] = hi[0] = hi[1] = 0;
    for (size_t v = 0; v < m->nv; v++) {
        if (m->vflags[v] & MESH_DELETED)
            continue;
        for (int k = 0; k < 2; k++) {
            double c = m->rest[2 * v + k];
            if (!any || c < lo[k])
                lo[k] = c;
            if (!any || c > hi[k])
                hi[k] = c;
        }
        any = 1;
    }
}

uint32_t mesh_nearest_vertex(const mesh *m, const double p[3])
{
    uint32_t best = MESH_NONE;
    double bd = INFINITY;
    for (size_t v = 0; v < m->nv; v++) {
        if (m->vflags[v] & MESH_DELETED)
            continue;
        const double *q = &m->x[3 * v];
        double d = (q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) +
                   (q[2] - p[2]) * (q[2] - p[2]);
        if (d < bd) {
            bd = d;
            best = (uint32_t)v;
        }
    }
    return best;
}

uint32_t mesh_nearest_rest_vertex(const mesh *m, const double p[2])
{
    uint32_t best = MESH_NONE;
    double bd = INFINITY;
    for (size_t v = 0; v < m->nv; v++) {
        if (m->vflags[v] & MESH_DELETED)
            continue;
        const double *q = &m->rest[2 * v];
        double d = (q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]);
        if (d < bd) {
            bd = d;
            best = (uint32_t)v;
        }
    }
    return best;
}

/* Union-find root with path halving. */
static uint32_t uf_find(uint32_t *parent, uint32_t a)
{
    while (parent[a] != a) {
        parent[a] = parent[parent[a]];
        a = parent[a];
    }
    return a;
}

/* Union-find over the live edges; a root is always the smallest vertex of
 * its set (unions hang the larger root under the smaller), so the ascending
 * scan below meets every root before the rest of its set, and components
 * are numbered in order of their smallest vertex. */
size_t mesh_components(const mesh *m, uint32_t *comp)
{
    uint32_t *parent = kiri_malloc((m->nv ? m->nv : 1) * sizeof *parent);
    if (!parent)
        return 0;
    for (size_t v = 0; v < m->nv; v++)
        parent[v] = (uint32_t)v;
    for (size_t e = 0; e < m->nh / 2; e++) {
        if (m->eflags[e] & MESH_DELETED)
            continue;
        uint32_t a = uf_find(parent, m->he_to[2 * e]), b = uf_find(parent, m->he_to[2 * e + 1]);
        if (a != b)
            parent[a < b ? b : a] = a < b ? a : b;
    }
    size_t n = 0;
    for (size_t v = 0; v < m->nv; v++) {
        if (m->vflags[v] & MESH_DELETED) {
            if (comp)
                comp[v] = MESH_NONE;
            continue;
        }
        uint32_t r = uf_find(parent, (uint32_t)v);
        if (r == v) {
            if (comp)
                comp[v] = (uint32_t)n;
            n++;
        } else if (comp) {
            comp[v] = comp[r];
        }
    }
    kiri_free(parent);
    return n;
}

size_t mesh_count_components(const mesh *m) { return mesh_components(m, NULL); }

/* Each loop starts at its lowest unvisited boundary halfedge and follows
 * next; a loop that runs into a face or revisits a halfedge is reported
 * (the mesh is then invalid). */
int mesh_boundary_loops(const mesh *m, mesh_loops *out, kiri_error *err)
{
    kiri_error_clear(err);
    int rc = KIRI_OK;
    memset(out, 0, sizeof *out);
    unsigned char *seen = kiri_calloc(m->nh ? m->nh : 1, 1);
    size_t nb = 0;
    if (!seen)
        goto nomem;
    for (size_t h = 0; h < m->nh; h++)
        if (!(m->eflags[h / 2] & MESH_DELETED) && m->he_face[h] == MESH_NONE)
            nb++;
    out->verts = kiri_malloc((nb ? nb : 1) * sizeof *out->verts);
    out->hes = kiri_malloc((nb ? nb : 1) * sizeof *out->hes);
    out->start = kiri_malloc((nb + 1) * sizeof *out->start);
    if (!out->verts || !out->hes || !out->start)
        goto nomem;
    size_t k = 0;
    out->start[0] = 0;
    for (size_t h0 = 0; h0 < m->nh; h0++) {
        if ((m->eflags[h0 / 2] & MESH_DELETED) || m->he_face[h0] != MESH_NONE || seen[h0])
            continue;
        uint32_t h = (uint32_t)h0;
        do {
            if (k >= nb || h == MESH_NONE || seen[h] || m->he_face[h] != MESH_NONE) {
                rc = kiri_fail(err, KIRI_ERR_TOPOLOGY, "boundary loop through halfedge %zu is not closed", h0);
                goto fail;
            }
            seen[h] = 1;
            out->verts[k] = mesh_he_from(m, h);
            out->hes[k] = h;
            k++;
            h = m->he_next[h];
        } while (h != h0);
        out->count++;
        out->start[out->count] = k;
    }
    kiri_free(seen);
    return KIRI_OK;
nomem:
    rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory listing boundary loops");
fail:
    kiri_free(seen);
    mesh_loops_free(out);
    return rc;
}

void mesh_loops_free(mesh_loops *l)
{
    if (!l)
        return;
    kiri_free(l->start);
    kiri_free(l->verts);
    kiri_free(l->hes);
    memset(l, 0, sizeof *l);
}

size_t mesh_count_boundary_loops(const mesh *m)
{
    mesh_loops l;
    if (mesh_boundary_loops(m, &l, NULL))
        return 0;
    size_t n = l.count;
    mesh_loops_free(&l);
    return n;
}

/* ---- validation ---------------------------------------------------------- */

/* Each step below checks one group of invariants and relies on the ones
 * before it: once validate_links passes, every index stored in a live
 * element is in range and names a live element, so the later steps index
 * freely. */

#define BAD(...) return kiri_fail(err, KIRI_ERR_TOPOLOGY, __VA_ARGS__)

/* The arrays exist for the counts, and the live counts match the marks. */
static int validate_arrays(const mesh *m, kiri_error *err)
{
    size_t ne = m->nh / 2;
    if (m->nh % 2)
        BAD("arrays: odd number of halfedges (%zu)", m->nh);
    if (m->nv > m->cap_v || m->nh > m->cap_h || m->nf > m->cap_f)
        BAD("arrays: element counts exceed the attribute array sizes");
    if ((m->nv && (!m->x || !m->rest || !m->vflags || !m->vhe)) ||
        (m->nh && (!m->he_next || !m->he_prev || !m->he_to || !m->he_face || !m->eflags)) ||
        (m->nf && (!m->fhe || !m->fflags)))
        BAD("arrays: an attribute array is missing");
    size_t lv = 0, le = 0, lf = 0;
    for (size_t v = 0; v < m->nv; v++)
        lv += !(m->vflags[v] & MESH_DELETED);
    for (size_t e = 0; e < ne; e++)
        le += !(m->eflags[e] & MESH_DELETED);
    for (size_t f = 0; f < m->nf; f++)
        lf += !(m->fflags[f] & MESH_DELETED);
    if (lv != m->live_v || le != m->live_e || lf != m->live_f)
        BAD("counts: live counts %zu/%zu/%zu do not match the deletion marks %zu/%zu/%zu", m->live_v,
            m->live_e, m->live_f, lv, le, lf);
    return KIRI_OK;
}

/* Every live vertex has finite 3D and rest coordinates. */
static int validate_positions(const mesh *m, kiri_error *err)
{
    for (size_t v = 0; v < m->nv; v++) {
        if (m->vflags[v] & MESH_DELETED)
            continue;
        for (int k = 0; k < 3; k++)
            if (!isfinite(m->x[3 * v + k]))
                BAD("positions: vertex %zu has a non-finite coordinate", v);
        if (!isfinite(m->rest[2 * v]) || !isfinite(m->rest[2 * v + 1]))
            BAD("positions: vertex %zu has a non-finite rest coordinate", v);
    }
    return KIRI_OK;
}

/* Every live halfedge points at live elements (to, next, prev, face) and
 * lives with its opposite; then next and prev are inverse, a halfedge
 * starts where its prev ends, next stays in the same face (or on the
 * boundary), no edge is a loop or faceless on both sides. Counts each
 * vertex's outgoing halfedges into outdeg. */
static int validate_links(const mesh *m, uint32_t *outdeg, kiri_error *err)
{
    for (size_t h = 0; h < m->nh; h++) {
        if (m->eflags[h / 2] & MESH_DELETED)
            continue;
        uint32_t to = m->he_to[h], nx = m->he_next[h], pv = m->he_prev[h], fc = m->he_face[h];
        if (to >= m->nv || (m->vflags[to] & MESH_DELETED))
            BAD("dangling: halfedge %zu points to %s vertex %u", h, to >= m->nv ? "no" : "deleted", to);
        if (nx >= m->nh || (m->eflags[nx / 2] & MESH_DELETED))
            BAD("dangling: halfedge %zu has an invalid next (%u)", h, nx);
        if (pv >= m->nh || (m->eflags[pv / 2] & MESH_DELETED))
            BAD("dangling: halfedge %zu has an invalid prev (%u)", h, pv);
        if (fc != MESH_NONE && (fc >= m->nf || (m->fflags[fc] & MESH_DELETED)))
            BAD("dangling: halfedge %zu is in %s face %u", h, fc >= m->nf ? "no" : "deleted", fc);
        if (m->eflags[(h ^ 1) / 2] & MESH_DELETED)
            BAD("opposite: halfedge %zu is live but its opposite is not", h);
    }
    /* Every index is in range from here on. */
    for (size_t h = 0; h < m->nh; h++) {
        if (m->eflags[h / 2] & MESH_DELETED)
            continue;
        uint32_t to = m->he_to[h], nx = m->he_next[h], pv = m->he_prev[h], fc = m->he_face[h];
        if (m->he_prev[nx] != h)
            BAD("next/prev: prev(next(%zu)) is %u, not %zu", h, m->he_prev[nx], h);
        if (m->he_next[pv] != h)
            BAD("next/prev: next(prev(%zu)) is %u, not %zu", h, m->he_next[pv], h);
        if (m->he_to[pv] != m->he_to[h ^ 1])
            BAD("next/prev: halfedge %zu starts at vertex %u but its prev ends at %u", h, m->he_to[h ^ 1],
                m->he_to[pv]);
        if (m->he_face[nx] != fc)
            BAD("face loops: halfedge %zu and its next lie in different faces", h);
        if (to == m->he_to[h ^ 1])
            BAD("opposite: edge %zu joins vertex %u to itself", h / 2, to);
        if (fc == MESH_NONE && m->he_face[h ^ 1] == MESH_NONE)
            BAD("opposite: edge %zu has no face on either side", h / 2);
        outdeg[m->he_to[h ^ 1]]++;
    }
    return KIRI_OK;
}

/* Each live face's halfedge is its own, its loop closes through at least 3
 * distinct corners, and every halfedge claiming a face is on that face's
 * loop. seen (one byte per halfedge) and stamp (one per vertex) are zeroed
 * scratch. Boundary loops need no check of their own: next/prev being
 * inverse makes every loop a cycle, and next keeps to the boundary. */
static int validate_faces(const mesh *m, unsigned char *seen, uint32_t *stamp, kiri_error *err)
{
    for (size_t f = 0; f < m->nf; f++) {
        if (m->fflags[f] & MESH_DELETED)
            continue;
        uint32_t h0 = m->fhe[f];
        if (h0 >= m->nh || (m->eflags[h0 / 2] & MESH_DELETED))
            BAD("dangling: face %zu has an invalid halfedge (%u)", f, h0);
        if (m->he_face[h0] != f)
            BAD("face loops: face %zu's halfedge %u belongs to face %u", f, h0, m->he_face[h0]);
        size_t n = 0;
        uint32_t h = h0;
        do {
            if (seen[h])
                BAD("face loops: face %zu's loop revisits halfedge %u without closing", f, h);
            seen[h] = 1;
            if (stamp[m->he_to[h]] == f + 1)
                BAD("face loops: face %zu visits vertex %u twice", f, m->he_to[h]);
            stamp[m->he_to[h]] = (uint32_t)(f + 1);
            h = m->he_next[h];
            n++;
        } while (h != h0 && n <= m->nh);
        if (h != h0)
            BAD("face loops: face %zu's loop does not close", f);
        if (n < 3)
            BAD("face loops: face %zu has only %zu corners", f, n);
    }
    for (size_t h = 0; h < m->nh; h++) {
        if (m->eflags[h / 2] & MESH_DELETED)
            continue;
        if (m->he_face[h] != MESH_NONE && !seen[h])
            BAD("face loops: halfedge %zu claims face %u but is not on its loop", h, m->he_face[h]);
    }
    return KIRI_OK;
}

/* Each live vertex's halfedge leaves it, circulating from it visits all
 * outdeg[v] outgoing halfedges (the fans are linked into one cycle), and
 * a vertex on the boundary holds a boundary halfedge. */
static int validate_vertices(const mesh *m, const uint32_t *outdeg, kiri_error *err)
{
    for (size_t v = 0; v < m->nv; v++) {
        if (m->vflags[v] & MESH_DELETED)
            continue;
        uint32_t h0 = m->vhe[v];
        if (h0 == MESH_NONE) {
            if (outdeg[v])
                BAD("vertex: vertex %zu has no halfedge but %u edges leave it", v, outdeg[v]);
            continue;
        }
        if (h0 >= m->nh || (m->eflags[h0 / 2] & MESH_DELETED))
            BAD("dangling: vertex %zu has an invalid halfedge (%u)", v, h0);
        if (m->he_to[h0 ^ 1] != v)
            BAD("vertex: vertex %zu's halfedge %u does not leave it", v, h0);
        size_t n = 0, boundary = 0;
        uint32_t h = h0;
        do {
            if (m->he_face[h] == MESH_NONE)
                boundary++;
            h = m->he_prev[h] ^ 1u;
            n++;
        } while (h != h0 && n <= outdeg[v]);
        if (h != h0 || n != outdeg[v])
            BAD("vertex: circulating vertex %zu visits %zu of its %u outgoing halfedges "
                "(fans not linked into one cycle)",
                v, n, outdeg[v]);
        if (boundary && m->he_face[h0] != MESH_NONE)
            BAD("vertex: vertex %zu is on the boundary but its halfedge %u is not a boundary one", v, h0);
    }
    return KIRI_OK;
}

#undef BAD

/* The checks after validate_arrays, with zeroed scratch: outdeg and stamp
 * one per vertex slot, seen one byte per halfedge. */
static int validate_with(const mesh *m, uint32_t *outdeg, unsigned char *seen, uint32_t *stamp,
                         kiri_error *err)
{
    int rc;
    if ((rc = validate_positions(m, err)) || (rc = validate_links(m, outdeg, err)) ||
        (rc = validate_faces(m, seen, stamp, err)) || (rc = validate_vertices(m, outdeg, err)))
        return rc;
    return KIRI_OK;
}

int mesh_validate(const mesh *m, kiri_error *err)
{
    kiri_error_clear(err);
    int rc = validate_arrays(m, err);
    if (rc)
        return rc;
    uint32_t *outdeg = kiri_calloc(m->nv ? m->nv : 1, sizeof *outdeg);
    unsigned char *seen = kiri_calloc(m->nh ? m->nh : 1, 1);
    uint32_t *stamp = kiri_calloc(m->nv ? m->nv : 1, sizeof *stamp);
    if (!outdeg || !seen || !stamp)
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory validating a mesh");
    else
        rc = validate_with(m, outdeg, seen, stamp, err);
    kiri_free(outdeg);
    kiri_free(seen);
    kiri_free(stamp);
    return rc;
}

#ifdef KIRI_DEBUG
/* The scratch comes from libc, not kiri_calloc: the check must neither
 * consume nor be hit by the tests' failure injection, nor show in
 * kiri_alloc_count. When libc has no memory the check is skipped. */
static int debug_validate(const mesh *m, kiri_error *e)
{
    int rc = validate_arrays(m, e);
    if (rc)
        return rc;
    uint32_t *outdeg = calloc(m->nv ? m->nv : 1, sizeof *outdeg);
    unsigned char *seen = calloc(m->nh ? m->nh : 1, 1);
    uint32_t *stamp = calloc(m->nv ? m->nv : 1, sizeof *stamp);
    if (outdeg && seen && stamp)
        rc = validate_with(m, outdeg, seen, stamp, e);
    free(outdeg);
    free(seen);
    free(stamp);
    return rc;
}

void mesh_debug_check(const mesh *m)
{
    kiri_error e;
    kiri_error_clear(&e);
    int rc = debug_validate(m, &e);
    /* e.message names the broken invariant (read it in the debugger) */
    assert(rc == KIRI_OK && "mesh_debug_check: the edit left the mesh invalid");
    (void)rc;
}

/* A halfedge index that names a live halfedge. */
static int debug_live_he(const mesh *m, uint32_t h) { return h < m->nh && !(m->eflags[h / 2] & MESH_DELETED); }

/* The invariants of mesh_validate that involve vertex v: its outgoing
 * halfedges form one cycle that leaves v, starts at a boundary halfedge
 * when v has one, and each of them and of their faces' loops is linked
 * both ways, in range, and closes within its face. */
static int debug_local_vertex(const mesh *m, uint32_t v)
{
    if (v >= m->nv || (m->vflags[v] & MESH_DELETED))
        return 0; /* a deleted vertex (merged away) has nothing to check */
    uint32_t h0 = m->vhe[v];
    if (h0 == MESH_NONE)
        return 0;
    size_t n = 0, boundary = 0;
    uint32_t h = h0;
    do {
        if (!debug_live_he(m, h) || m->he_to[h ^ 1u] != v || !debug_live_he(m, m->he_prev[h]) ||
            !debug_live_he(m, m->he_next[h]) || m->he_next[m->he_prev[h]] != h ||
            m->he_prev[m->he_next[h]] != h || m->he_to[h] >= m->nv || m->he_to[h] == v)
            return -1;
        uint32_t f = m->he_face[h];
        if (f == MESH_NONE) {
            boundary++;
            if (m->he_face[h ^ 1u] == MESH_NONE)
                return -1;
        } else {
            if (f >= m->nf || (m->fflags[f] & MESH_DELETED) || m->he_face[m->fhe[f]] != f)
                return -1;
            size_t k = 0;
            uint32_t g = h;
            do {
                if (!debug_live_he(m, g) || m->he_face[g] != f || m->he_prev[m->he_next[g]] != g)
                    return -1;
                g = m->he_next[g];
            } while (g != h && ++k <= m->nh);
            if (g != h || k < 2)
                return -1;
        }
        h = m->he_prev[h] ^ 1u;
    } while (h != h0 && ++n <= m->nh);
    if (h != h0 || (boundary && m->he_face[h0] != MESH_NONE))
        return -1;
    return 0;
}

void mesh_debug_check_at(const mesh *m, const uint32_t *verts, size_t n)
{
    int rc = 0;
    if (m->nh <= MESH_DEBUG_FULL_MAX) {
        mesh_debug_check(m);
        return;
    }
    for (size_t i = 0; i < n && !rc; i++)
        rc = debug_local_vertex(m, verts[i]);
    assert(rc == 0 && "mesh_debug_check_at: the edit left the mesh invalid near its vertices");
    (void)rc;
}
#endif
