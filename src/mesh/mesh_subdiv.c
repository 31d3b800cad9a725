/* mesh_subdiv.c - Loop subdivision on plain triangle arrays, one round at a
 * time; the halfedge mesh is read once at the start and built once at the end.
 *
 * Sources (the formulas only):
 * - C. Loop, "Smooth Subdivision Surfaces Based on Triangles", MS thesis,
 *   University of Utah, 1987: the edge mask 3/8, 3/8, 1/8, 1/8 and the
 *   vertex weight b(n) = (5/8 - (3/8 + cos(2 pi / n) / 4)^2) / n.
 * - H. Hoppe et al., "Piecewise Smooth Surface Reconstruction", SIGGRAPH
 *   1994: boundary and crease edges take the midpoint, vertices on them
 *   1/8, 3/4, 1/8 (the cubic B-spline rule), corners stay put. Their
 *   special interior edge masks next to crease and corner vertices are left
 *   out: the plain Loop mask is used there. */
#include "mesh/mesh_subdiv.h"

#include "base/alloc.h"
#include "mesh/mesh_gen.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

/* One round's triangle mesh. Side i of triangle t runs from corner
 * tv[3t+i] to tv[3t+(i+1)%3] along edge te[3t+i]; edge e joins ev[2e] and
 * ev[2e+1]. Edges and te are left out of the last round (ne = 0). */
typedef struct sd_level {
    size_t nv, ne, nt;
    double *x, *rest;
    uint32_t *vflags;
    uint32_t *ev, *eflags;
    uint32_t *tv, *te, *tflags;
} sd_level;

static void sd_level_free(sd_level *l)
{
    kiri_free(l->x);
    kiri_free(l->rest);
    kiri_free(l->vflags);
    kiri_free(l->ev);
    kiri_free(l->eflags);
    kiri_free(l->tv);
    kiri_free(l->te);
    kiri_free(l->tflags);
    memset(l, 0, sizeof *l);
}

/* Room for nv vertices, nt triangles and, when with_edges, ne edges. */
static int sd_level_alloc(sd_level *l, size_t nv, size_t ne, size_t nt, int with_edges)
{
    memset(l, 0, sizeof *l);
    l->nv = nv;
    l->nt = nt;
    l->x = kiri_calloc(3 * nv + 1, sizeof(double));
    l->rest = kiri_calloc(2 * nv + 1, sizeof(double));
    l->vflags = kiri_malloc((nv + 1) * sizeof(uint32_t));
    l->tv = kiri_malloc((3 * nt + 1) * sizeof(uint32_t));
    l->tflags = kiri_malloc((nt + 1) * sizeof(uint32_t));
    int ok = l->x && l->rest && l->vflags && l->tv && l->tflags;
    if (with_edges) {
        l->ne = ne;
        l->ev = kiri_malloc((2 * ne + 1) * sizeof(uint32_t));
        l->eflags = kiri_malloc((ne + 1) * sizeof(uint32_t));
        l->te = kiri_malloc((3 * nt + 1) * sizeof(uint32_t));
        ok = ok && l->ev && l->eflags && l->te;
    }
    if (!ok) {
        sd_level_free(l);
        return -1;
    }
    return 0;
}

/* Triangles of the fan over the live faces, and the fan diagonals. */
static void sd_count(const mesh *in, size_t *nt, size_t *ndiag)
{
    *nt = *ndiag = 0;
    for (uint32_t f = 0; f < in->nf; f++)
        if (!mesh_face_deleted(in, f)) {
            size_t k = mesh_face_degree(in, f);
            *nt += k - 2;
            *ndiag += k - 3;
        }
}

/* The compact, fan-triangulated round 0 of `in` (nt, ndiag from sd_count). */
static int sd_from_mesh(const mesh *in, size_t nt, size_t ndiag, sd_level *l)
{
    size_t ne = in->live_e + ndiag;
    uint32_t *vmap = kiri_malloc((in->nv + 1) * sizeof *vmap);
    uint32_t *emap = kiri_malloc((mesh_edge_slots(in) + 1) * sizeof *emap);
    int rc = -1;
    memset(l, 0, sizeof *l);
    if (!vmap || !emap || sd_level_alloc(l, in->live_v, ne, nt, 1))
        goto out;

    uint32_t n = 0;
    for (uint32_t v = 0; v < in->nv; v++) {
        vmap[v] = MESH_NONE;
        if (mesh_vertex_deleted(in, v))
            continue;
        memcpy(l->x + 3 * (size_t)n, in->x + 3 * (size_t)v, 3 * sizeof(double));
        memcpy(l->rest + 2 * (size_t)n, in->rest + 2 * (size_t)v, 2 * sizeof(double));
        l->vflags[n] = in->vflags[v];
        vmap[v] = n++;
    }
    uint32_t k = 0;
    for (uint32_t e = 0; e < mesh_edge_slots(in); e++) {
        emap[e] = MESH_NONE;
        if (mesh_edge_deleted(in, e))
            continue;
        l->ev[2 * (size_t)k] = vmap[in->he_to[2 * e + 1]];
        l->ev[2 * (size_t)k + 1] = vmap[in->he_to[2 * e]];
        l->eflags[k] = in->eflags[e];
        emap[e] = k++;
    }
    /* Face c0 c1 ... c(d-1) gives the triangles (c0, cj, cj+1), j = 1..d-2;
     * the diagonal c0 - cj+1 between triangles j and j+1 is a new edge. */
    size_t t = 0;
    for (uint32_t f = 0; f < in->nf; f++) {
        if (mesh_face_deleted(in, f))
            continue;
        uint32_t h0 = in->fhe[f], c0 = vmap[mesh_he_from(in, h0)];
        uint32_t side0 = emap[mesh_he_edge(h0)];
        for (uint32_t h = in->he_next[h0]; in->he_next[h] != h0; h = in->he_next[h], t++) {
            uint32_t hn = in->he_next[h], side2;
            if (in->he_next[hn] == h0) {
                side2 = emap[mesh_he_edge(hn)];
            } else {
                side2 = k++;
                l->ev[2 * (size_t)side2] = c0;
                l->ev[2 * (size_t)side2 + 1] = vmap[in->he_to[hn]];
                l->eflags[side2] = 0;
            }
            l->tv[3 * t] = c0;
            l->tv[3 * t + 1] = vmap[mesh_he_from(in, h)];
            l->tv[3 * t + 2] = vmap[in->he_to[h]];
            l->te[3 * t] = side0;
            l->te[3 * t + 1] = emap[mesh_he_edge(h)];
            l->te[3 * t + 2] = side2;
            l->tflags[t] = in->fflags[f] & ~(uint32_t)MESH_DELETED;
            side0 = side2;
        }
    }
    rc = 0;
out:
    kiri_free(vmap);
    kiri_free(emap);
    return rc;
}

/* Loop's vertex weight for valence n >= 1. */
static double sd_beta(size_t n)
{
    double c = 0.375 + 0.25 * cos(2.0 * M_PI / (double)n);
    return (0.625 - c * c) / (double)n;
}

/* Add s times vertex (or point) b's coordinates to the 5-vector acc. */
static void sd_add(double *acc, const sd_level *p, uint32_t b, double s)
{
    for (int i = 0; i < 3; i++)
        acc[i] += s * p->x[3 * (size_t)b + i];
    for (int i = 0; i < 2; i++)
        acc[3 + i] += s * p->rest[2 * (size_t)b + i];
}

static void sd_store(sd_level *c, size_t v, const double *acc)
{
    memcpy(c->x + 3 * v, acc, 3 * sizeof(double));
    memcpy(c->rest + 2 * v, acc + 3, 2 * sizeof(double));
}

/* One round: p into c (allocated here). with_edges: fill c's edges too (for
 * a further round). */
static int sd_step(const sd_level *p, sd_level *c, int with_edges)
{
    size_t nv = p->nv, ne = p->ne, nt = p->nt;
    /* per edge: its faces; per vertex: valence, sharp edges, neighbour sums */
    uint8_t *nface = kiri_calloc(ne + 1, 1);
    uint32_t *val = kiri_calloc(2 * nv + 1, sizeof *val); /* valence, sharp count */
    double *sum = kiri_calloc(10 * nv + 1, sizeof *sum);  /* all, sharp: 5 each */
    int rc = -1;
    memset(c, 0, sizeof *c);
    if (!nface || !val || !sum || sd_level_alloc(c, nv + ne, 2 * ne + 3 * nt, 4 * nt, with_edges))
        goto out;

    for (size_t i = 0; i < 3 * nt; i++)
        if (nface[p->te[i]] < 2)
            nface[p->te[i]]++;
    for (size_t e = 0; e < ne; e++) {
        uint32_t a = p->ev[2 * e], b = p->ev[2 * e + 1];
        int sharp = nface[e] < 2 || (p->eflags[e] & MESH_EF_CREASE);
        nface[e] = (uint8_t)sharp; /* from here on: 1 for a sharp edge */
        val[2 * a]++;
        val[2 * b]++;
        sd_add(sum + 10 * (size_t)a, p, b, 1.0);
        sd_add(sum + 10 * (size_t)b, p, a, 1.0);
        if (sharp) {
            val[2 * a + 1]++;
            val[2 * b + 1]++;
            sd_add(sum + 10 * (size_t)a + 5, p, b, 1.0);
            sd_add(sum + 10 * (size_t)b + 5, p, a, 1.0);
        }
        /* the edge point: the ends now, the opposite corners below */
        double acc[5] = {0, 0, 0, 0, 0}, w = sharp ? 0.5 : 0.375;
        sd_add(acc, p, a, w);
        sd_add(acc, p, b, w);
        sd_store(c, nv + e, acc);
        c->vflags[nv + e] = p->vflags[a] & p->vflags[b];
    }
    for (size_t t = 0; t < nt; t++)
        for (int i = 0; i < 3; i++) {
            uint32_t e = p->te[3 * t + i];
            if (nface[e])
                continue;
            uint32_t opp = p->tv[3 * t + (i + 2) % 3];
            for (int j = 0; j < 3; j++)
                c->x[3 * (nv + e) + j] += 0.125 * p->x[3 * (size_t)opp + j];
            for (int j = 0; j < 2; j++)
                c->rest[2 * (nv + e) + j] += 0.125 * p->rest[2 * (size_t)opp + j];
        }
    for (size_t v = 0; v < nv; v++) {
        size_t n = val[2 * v], ns = val[2 * v + 1];
        double acc[5] = {0, 0, 0, 0, 0};
        if (n == 0 || ns > 2) {
            sd_add(acc, p, (uint32_t)v, 1.0);
        } else if (ns == 2) {
            sd_add(acc, p, (uint32_t)v, 0.75);
            for (int i = 0; i < 5; i++)
                acc[i] += 0.125 * sum[10 * v + 5 + i];
        } else {
            double b = sd_beta(n);
            sd_add(acc, p, (uint32_t)v, 1.0 - (double)n * b);
            for (int i = 0; i < 5; i++)
                acc[i] += b * sum[10 * v + i];
        }
        sd_store(c, v, acc);
        c->vflags[v] = p->vflags[v];
    }

    /* Triangle (a, b, c) with edge points ab, bc, ca becomes
     * (a, ab, ca), (ab, b, bc), (ca, bc, c) and the middle (ab, bc, ca).
     * Old edge e gives the halves 2e (from its first end) and 2e+1; the
     * three inner edges of triangle t are 2ne + 3t + 0, 1, 2. */
    for (size_t t = 0; t < nt; t++) {
        const uint32_t *tv = p->tv + 3 * t, *te = p->te + 3 * t;
        uint32_t a = tv[0], b = tv[1], cc = tv[2];
        uint32_t ab = (uint32_t)(nv + te[0]), bc = (uint32_t)(nv + te[1]), ca = (uint32_t)(nv + te[2]);
        const uint32_t tri[12] = {a, ab, ca, ab, b, bc, ca, bc, cc, ab, bc, ca};
        memcpy(c->tv + 12 * t, tri, sizeof tri);
        for (int i = 0; i < 4; i++)
            c->tflags[4 * t + i] = p->tflags[t];
        if (!with_edges)
            continue;
#define HALF(e, v) (2 * (e) + (p->ev[2 * (size_t)(e)] == (v) ? 0u : 1u))
        uint32_t i0 = (uint32_t)(2 * ne + 3 * t), i1 = i0 + 1, i2 = i0 + 2;
        const uint32_t sides[12] = {HALF(te[0], a), i0, HALF(te[2], a),
                                    HALF(te[0], b), HALF(te[1], b), i1,
                                    i2, HALF(te[1], cc), HALF(te[2], cc),
                                    i1, i2, i0};
#undef HALF
        memcpy(c->te + 12 * t, sides, sizeof sides);
        const uint32_t inner[6] = {ab, ca, ab, bc, bc, ca};
        memcpy(c->ev + 2 * (size_t)i0, inner, sizeof inner);
        c->eflags[i0] = c->eflags[i1] = c->eflags[i2] = 0;
    }
    if (with_edges)
        for (size_t e = 0; e < ne; e++) {
            uint32_t m = (uint32_t)(nv + e);
            c->ev[4 * e] = p->ev[2 * e];
            c->ev[4 * e + 1] = m;
            c->ev[4 * e + 2] = m;
            c->ev[4 * e + 3] = p->ev[2 * e + 1];
            c->eflags[2 * e] = c->eflags[2 * e + 1] = p->eflags[e];
        }
    rc = 0;
out:
    kiri_free(nface);
    kiri_free(val);
    kiri_free(sum);
    if (rc)
        sd_level_free(c);
    return rc;
}

/* Build out from round c, whose parent round p gives the edge flags: an
 * edge from an old vertex (index < p->nv) to edge point p->nv + e is a half
 * of p's edge e; an edge between two edge points is an inner one. */
static int sd_to_mesh(const sd_level *c, const sd_level *p, mesh *out, kiri_error *err)
{
    size_t *start = kiri_malloc((c->nt + 1) * sizeof *start);
    if (!start)
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory subdividing a mesh");
    for (size_t t = 0; t <= c->nt; t++)
        start[t] = 3 * t;
    int rc = mesh_build(out, c->nv, c->x, c->rest, c->nt, start, c->tv, err);
    kiri_free(start);
    if (rc)
        return rc;
    memcpy(out->vflags, c->vflags, c->nv * sizeof(uint32_t));
    memcpy(out->fflags, c->tflags, c->nt * sizeof(uint32_t));
    for (size_t e = 0; e < mesh_edge_slots(out); e++) {
        uint32_t a = out->he_to[2 * e], b = out->he_to[2 * e + 1];
        uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
        out->eflags[e] = lo < p->nv ? p->eflags[hi - p->nv] : 0;
    }
    return KIRI_OK;
}

int mesh_subdivide_loop(const mesh *in, int levels, mesh *out, kiri_error *err)
{
    kiri_error_clear(err);
    if (!in || !out)
        return kiri_fail(err, KIRI_ERR_INVALID, "mesh_subdivide_loop: NULL mesh");
    if (out->nv || out->nh || out->nf)
        return kiri_fail(err, KIRI_ERR_INVALID, "mesh_subdivide_loop needs an empty output mesh");
    if (levels < 0)
        return kiri_fail(err, KIRI_ERR_RANGE, "subdivide: %d levels, need 0 or more", levels);

    /* The sizes of every round, before anything is allocated. */
    size_t nt0, ndiag;
    sd_count(in, &nt0, &ndiag);
    double v = (double)in->live_v, e = (double)(in->live_e + ndiag);
    double t = levels ? (double)nt0 : (double)in->live_f;
    for (int i = 0; i < levels && t <= (double)MESH_GEN_MAX_FACES; i++) {
        v += e;
        e = 2 * e + 3 * t;
        t *= 4;
    }
    if (t > (double)MESH_GEN_MAX_FACES)
        return kiri_fail(err, KIRI_ERR_RANGE,
                         "subdivide: %d levels of %zu faces would make more than %ld faces", levels,
                         in->live_f, (long)MESH_GEN_MAX_FACES);
    if (v > (double)MESH_MAX_INDEX || 2 * e > (double)MESH_MAX_INDEX)
        return kiri_fail(err, KIRI_ERR_RANGE, "subdivide: %d levels would make too many vertices or edges",
                         levels);

    if (levels == 0) {
        int rc = mesh_copy(out, in, err);
        if (!rc && (rc = mesh_compact(out, NULL, err)))
            mesh_free(out);
        return rc;
    }

    sd_level p, c;
    memset(&p, 0, sizeof p);
    memset(&c, 0, sizeof c);
    int rc = KIRI_ERR_NOMEM;
    if (sd_from_mesh(in, nt0, ndiag, &p))
        goto nomem;
    for (int i = 1; i <= levels; i++) {
        if (sd_step(&p, &c, i < levels))
            goto nomem;
        if (i < levels) {
            sd_level_free(&p);
            p = c;
            memset(&c, 0, sizeof c);
        }
    }
    rc = sd_to_mesh(&c, &p, out, err);
    goto out;
nomem:
    rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory subdividing a mesh of %zu faces %d times",
                   in->live_f, levels);
out:
    sd_level_free(&p);
    sd_level_free(&c);
    return rc;
}
