/* mesh_gen.c - the sheet generators: quad, hex, trisquare, trirect, tube and hinged sheets.
 * Each lays out vertex and face arrays and hands them to mesh_build. */
#include "mesh/mesh_gen.h"

#include "base/alloc.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Vertex and face arrays being filled, sized exactly up front. */
typedef struct gen_buf {
    size_t nv, nf, nc;       /* capacities */
    size_t iv, jf, kc;       /* filled so far */
    double *x, *rest;        /* 3 and 2 per vertex */
    size_t *fs;              /* nf + 1 */
    uint32_t *fv;            /* nc */
} gen_buf;

static void gen_buf_free(gen_buf *b)
{
    kiri_free(b->x);
    kiri_free(b->rest);
    kiri_free(b->fs);
    kiri_free(b->fv);
    memset(b, 0, sizeof *b);
}

static int gen_buf_alloc(gen_buf *b, size_t nv, size_t nf, size_t nc, kiri_error *err)
{
    memset(b, 0, sizeof *b);
    b->nv = nv;
    b->nf = nf;
    b->nc = nc;
    b->x = kiri_calloc(nv ? 3 * nv : 1, sizeof *b->x);
    b->rest = kiri_calloc(nv ? 2 * nv : 1, sizeof *b->rest);
    b->fs = kiri_calloc(nf + 1, sizeof *b->fs);
    b->fv = kiri_calloc(nc ? nc : 1, sizeof *b->fv);
    if (!b->x || !b->rest || !b->fs || !b->fv) {
        gen_buf_free(b);
        return kiri_fail(err, KIRI_ERR_NOMEM, "out of memory generating %zu vertices and %zu faces", nv, nf);
    }
    return KIRI_OK;
}

/* Append a vertex at 3D point (x, y, z) with rest point (u, v). */
static void gen_vertex(gen_buf *b, double x, double y, double z, double u, double v)
{
    size_t i = b->iv++;
    b->x[3 * i] = x;
    b->x[3 * i + 1] = y;
    b->x[3 * i + 2] = z;
    b->rest[2 * i] = u;
    b->rest[2 * i + 1] = v;
}

static void gen_flat_vertex(gen_buf *b, double x, double y) { gen_vertex(b, x, y, 0.0, x, y); }

static void gen_face(gen_buf *b, size_t n, const uint32_t *v)
{
    b->fs[b->jf] = b->kc;
    for (size_t i = 0; i < n; i++)
        b->fv[b->kc++] = v[i];
    b->fs[++b->jf] = b->kc;
}

static void gen_tri(gen_buf *b, size_t p, size_t q, size_t r)
{
    uint32_t v[3] = {(uint32_t)p, (uint32_t)q, (uint32_t)r};
    gen_face(b, 3, v);
}

static int gen_build(gen_buf *b, mesh *out, kiri_error *err)
{
    /* The layouts below are exact; a mismatch is a bug in this file. */
    if (b->iv != b->nv || b->jf != b->nf || b->kc != b->nc)
        return kiri_fail(err, KIRI_ERR_INVALID, "internal: generator filled %zu/%zu vertices, %zu/%zu faces", b->iv,
                              b->nv, b->jf, b->nf);
    return mesh_build(out, b->nv, b->x, b->rest, b->nf, b->fs, b->fv, err);
}

/* Parameter checks: lo <= v <= MESH_GEN_MAX_PARAM. */
static int gen_check_param(const char *gen, const char *name, long v, long lo, kiri_error *err)
{
    if (v < lo)
        return kiri_fail(err, KIRI_ERR_RANGE, "%s: %s must be at least %ld (got %ld)",
                              gen, name, lo, v);
    if (v > MESH_GEN_MAX_PARAM)
        return kiri_fail(err, KIRI_ERR_RANGE, "%s: %s = %ld is too large (at most %ld)", gen, name, v,
                              (long)MESH_GEN_MAX_PARAM);
    return KIRI_OK;
}

/* faces is computed from checked parameters, so it cannot wrap. */
static int gen_check_faces(const char *gen, const char *what, unsigned long long faces,
                           kiri_error *err)
{
    if (faces > (unsigned long long)MESH_GEN_MAX_FACES)
        return kiri_fail(err, KIRI_ERR_RANGE, "%s: %s gives %llu faces, more than the limit of %ld", gen, what,
                              faces, (long)MESH_GEN_MAX_FACES);
    return KIRI_OK;
}

/* ---- quad ---------------------------------------------------------------- */

static int gen_quad_layout(gen_buf *b, long w, long h, kiri_error *err)
{
    size_t W = (size_t)w, H = (size_t)h;
    int rc = gen_buf_alloc(b, (W + 1) * (H + 1), W * H, 4 * W * H, err);
    if (rc)
        return rc;
    for (size_t j = 0; j <= H; j++)
        for (size_t i = 0; i <= W; i++)
            gen_flat_vertex(b, (double)i, (double)j);
    for (size_t j = 0; j < H; j++)
        for (size_t i = 0; i < W; i++) {
            uint32_t a = (uint32_t)(j * (W + 1) + i);
            uint32_t v[4] = {a, a + 1, a + 1 + (uint32_t)(W + 1), a + (uint32_t)(W + 1)};
            gen_face(b, 4, v);
        }
    return KIRI_OK;
}

/* W, H >= 1, and a*W*H + b*H faces within the limit. */
static int gen_check_wh(const char *gen, long w, long h, unsigned long long a,
                        unsigned long long b, kiri_error *err)
{
    int rc = gen_check_param(gen, "W", w, 1, err);
    if (!rc)
        rc = gen_check_param(gen, "H", h, 1, err);
    if (!rc) {
        unsigned long long W = (unsigned long long)w, H = (unsigned long long)h;
        rc = gen_check_faces(gen, "W x H", a * W * H + b * H, err);
    }
    return rc;
}

int mesh_gen_quad(mesh *out, long w, long h, kiri_error *err)
{
    kiri_error_clear(err);
    gen_buf b;
    int rc = gen_check_wh("quad", w, h, 1, 0, err);
    if (rc)
        return rc;
    rc = gen_quad_layout(&b, w, h, err);
    if (rc)
        return rc;
    rc = gen_build(&b, out, err);
    gen_buf_free(&b);
    return rc;
}

/* ---- hex ----------------------------------------------------------------- */

/* Lattice coordinates (a, b) stand for the point a*(1,0) + b*(1/2, sqrt(3)/2).
 * The six corner directions, counter-clockwise from +x. */
static const int hex_dir[6][2] = {{1, 0}, {0, 1}, {-1, 1}, {-1, 0}, {0, -1}, {1, -1}};

/* Index of ring k's vertex t along side s (t may be k: the next side's first). */
static size_t hex_index(size_t k, size_t s, size_t t)
{
    if (k == 0)
        return 0;
    size_t start = 1 + 3 * k * (k - 1);
    return start + (s * k + t) % (6 * k);
}

/* Lay out hex R; when up is not NULL it receives one entry per face: 1 for
 * an upward triangle (a horizontal edge below the third corner), 0 else. */
static int gen_hex_layout(gen_buf *b, long r, unsigned char **up, kiri_error *err)
{
    size_t R = (size_t)r;
    size_t nv = R ? 1 + 3 * R * (R + 1) : 3, nf = R ? 6 * R * R : 1;
    long *lb = NULL; /* lattice b of each vertex */
    int rc = gen_buf_alloc(b, nv, nf, 3 * nf, err);
    if (rc)
        return rc;
    lb = kiri_malloc(nv * sizeof *lb);
    if (up)
        *up = kiri_malloc(nf);
    if (!lb || (up && !*up)) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory generating hex %ld", r);
        goto out;
    }
    const double s3 = sqrt(3.0) / 2.0;
    if (R == 0) {
        gen_flat_vertex(b, 0.0, 0.0);
        gen_flat_vertex(b, 1.0, 0.0);
        gen_flat_vertex(b, 0.5, s3);
        gen_tri(b, 0, 1, 2);
        if (up)
            (*up)[0] = 1;
        goto out;
    }
    gen_flat_vertex(b, 0.0, 0.0);
    lb[0] = 0;
    for (size_t k = 1; k <= R; k++)
        for (size_t s = 0; s < 6; s++)
            for (size_t t = 0; t < k; t++) {
                const int *c0 = hex_dir[s], *c1 = hex_dir[(s + 1) % 6];
                long la = (long)k * c0[0] + (long)t * (c1[0] - c0[0]);
                long lbb = (long)k * c0[1] + (long)t * (c1[1] - c0[1]);
                lb[b->iv] = lbb;
                gen_flat_vertex(b, (double)la + 0.5 * (double)lbb, s3 * (double)lbb);
            }
    /* Ring k: on each side, triangles with an edge on ring k (outward) and
     * between them triangles with an edge on ring k-1 (inward). */
    for (size_t k = 1; k <= R; k++)
        for (size_t s = 0; s < 6; s++)
            for (size_t t = 0; t < k; t++) {
                size_t o0 = hex_index(k, s, t), o1 = hex_index(k, s, t + 1);
                size_t i0 = hex_index(k - 1, s, t), i1 = hex_index(k - 1, s, t + 1);
                gen_tri(b, o0, o1, i0);
                if (t + 1 < k)
                    gen_tri(b, i0, o1, i1);
            }
    if (up)
        for (size_t f = 0; f < nf; f++) {
            /* An upward triangle is {p, p+e1, p+e2}: its lattice b values sum
             * to 1 mod 3; a downward one {p+e1, p+e2, p+e1+e2} to 2 mod 3. */
            long sum = 0;
            for (size_t c = b->fs[f]; c < b->fs[f + 1]; c++)
                sum += lb[b->fv[c]];
            (*up)[f] = (unsigned char)(((sum % 3) + 3) % 3 == 1);
        }
out:
    kiri_free(lb);
    if (rc) {
        gen_buf_free(b);
        if (up) {
            kiri_free(*up);
            *up = NULL;
        }
    }
    return rc;
}

static int gen_check_hex(const char *gen, long r, kiri_error *err)
{
    int rc = gen_check_param(gen, "R", r, 0, err);
    if (!rc)
        rc = gen_check_faces(gen, "R", 6ull * (unsigned long long)r * (unsigned long long)r, err);
    return rc;
}

int mesh_gen_hex(mesh *out, long r, kiri_error *err)
{
    kiri_error_clear(err);
    gen_buf b;
    int rc = gen_check_hex("hex", r, err);
    if (rc)
        return rc;
    rc = gen_hex_layout(&b, r, NULL, err);
    if (rc)
        return rc;
    rc = gen_build(&b, out, err);
    gen_buf_free(&b);
    return rc;
}

/* ---- trisquare ----------------------------------------------------------- */

int mesh_gen_trisquare(mesh *out, long n, kiri_error *err)
{
    kiri_error_clear(err);
    gen_buf b;
    int rc = gen_check_param("trisquare", "N", n, 1, err);
    if (!rc)
        rc = gen_check_faces("trisquare", "N", 2ull * (unsigned long long)n * (unsigned long long)n,
                             err);
    if (rc)
        return rc;
    size_t N = (size_t)n;
    rc = gen_buf_alloc(&b, (N + 1) * (N + 1), 2 * N * N, 6 * N * N, err);
    if (rc)
        return rc;
    for (size_t j = 0; j <= N; j++)
        for (size_t i = 0; i <= N; i++)
            gen_flat_vertex(&b, (double)i, (double)j);
    for (size_t j = 0; j < N; j++)
        for (size_t i = 0; i < N; i++) {
            size_t p = j * (N + 1) + i, q = p + 1, r = q + N + 1, s = p + N + 1;
            if ((i + j) % 2 == 0) { /* diagonal p-r */
                gen_tri(&b, p, q, r);
                gen_tri(&b, p, r, s);
            } else { /* diagonal q-s */
                gen_tri(&b, p, q, s);
                gen_tri(&b, q, r, s);
            }
        }
    rc = gen_build(&b, out, err);
    gen_buf_free(&b);
    return rc;
}

/* ---- trirect ------------------------------------------------------------- */

int mesh_gen_trirect(mesh *out, long w, long h, kiri_error *err)
{
    kiri_error_clear(err);
    gen_buf b;
    int rc = gen_check_wh("trirect", w, h, 2, 1, err);
    if (rc)
        return rc;
    size_t W = (size_t)w, H = (size_t)h;
    size_t nf = H * (2 * W + 1);
    rc = gen_buf_alloc(&b, (H + 1) * (W + 1) + (H + 1) / 2, nf, 3 * nf, err);
    if (rc)
        return rc;
    size_t row_start = 0;
    for (size_t j = 0; j <= H; j++) {
        gen_flat_vertex(&b, 0.0, (double)j);
        if (j % 2)
            for (size_t k = 0; k < W; k++)
                gen_flat_vertex(&b, (double)k + 0.5, (double)j);
        else
            for (size_t k = 1; k < W; k++)
                gen_flat_vertex(&b, (double)k, (double)j);
        gen_flat_vertex(&b, (double)W, (double)j);
    }
    for (size_t j = 0; j < H; j++) {
        /* E: the even row line of the strip (W+1 vertices), O: the odd one
         * (W+2 vertices: 0, 1/2, 3/2, ..., W). */
        size_t lo = row_start, hi = row_start + (j % 2 ? W + 2 : W + 1);
        row_start = hi;
        if (j % 2 == 0) {
            size_t E = lo, O = hi;
            gen_tri(&b, E, O + 1, O);
            for (size_t k = 0; k < W; k++) {
                gen_tri(&b, E + k, E + k + 1, O + k + 1);
                if (k + 1 < W)
                    gen_tri(&b, E + k + 1, O + k + 2, O + k + 1);
            }
            gen_tri(&b, E + W, O + W + 1, O + W);
        } else {
            size_t O = lo, E = hi;
            gen_tri(&b, O, O + 1, E);
            for (size_t k = 0; k < W; k++) {
                gen_tri(&b, O + k + 1, E + k + 1, E + k);
                if (k + 1 < W)
                    gen_tri(&b, O + k + 1, O + k + 2, E + k + 1);
            }
            gen_tri(&b, O + W, O + W + 1, E + W);
        }
    }
    rc = gen_build(&b, out, err);
    gen_buf_free(&b);
    return rc;
}

/* ---- tube ---------------------------------------------------------------- */

int mesh_gen_tube(mesh *out, long n, long m, kiri_error *err)
{
    kiri_error_clear(err);
    gen_buf b;
    int rc = gen_check_param("tube", "N", n, 3, err);
    if (!rc)
        rc = gen_check_param("tube", "M", m, 1, err);
    if (!rc)
        rc = gen_check_faces("tube", "N x M", 2ull * (unsigned long long)n * (unsigned long long)m,
                             err);
    if (rc)
        return rc;
    size_t N = (size_t)n, M = (size_t)m;
    rc = gen_buf_alloc(&b, (N + 1) * (M + 1), 2 * N * M, 6 * N * M, err);
    if (rc)
        return rc;
    const double pi = 3.14159265358979323846;
    double radius = 0.5 / sin(pi / (double)N);
    for (size_t j = 0; j <= M; j++)
        for (size_t i = 0; i <= N; i++) {
            size_t ii = i == N ? 0 : i; /* the seam column repeats column 0 exactly */
            double a = 2.0 * pi * (double)ii / (double)N;
            gen_vertex(&b, radius * cos(a), radius * sin(a), (double)j, (double)i, (double)j);
        }
    for (size_t j = 0; j < M; j++)
        for (size_t i = 0; i < N; i++) {
            size_t p = j * (N + 1) + i, q = p + 1, r = q + N + 1, s = p + N + 1;
            gen_tri(&b, p, q, r);
            gen_tri(&b, p, r, s);
        }
    rc = gen_build(&b, out, err);
    gen_buf_free(&b);
    return rc;
}

/* ---- hinged sheets ------------------------------------------------------- */

/* One corner edge of the base tiling, keyed by its two vertices. */
struct gen_cedge {
    uint32_t lo, hi;
    size_t c; /* the corner the edge leaves from */
};

static int gen_cedge_cmp(const void *pa, const void *pb)
{
    const struct gen_cedge *a = pa, *b = pb;
    if (a->lo != b->lo)
        return a->lo < b->lo ? -1 : 1;
    if (a->hi != b->hi)
        return a->hi < b->hi ? -1 : 1;
    return a->c < b->c ? -1 : a->c > b->c;
}

static size_t gen_find(size_t *parent, size_t c)
{
    while (parent[c] != c) {
        parent[c] = parent[parent[c]];
        c = parent[c];
    }
    return c;
}

static size_t gen_next_corner(const gen_buf *b, const size_t *face_of, size_t c)
{
    size_t f = face_of[c];
    return c + 1 < b->fs[f + 1] ? c + 1 : b->fs[f];
}

/* Turn the base tiling into a hinged one: every face gets its own corner
 * vertices, then each interior edge glues exactly one of its ends back. A
 * face with plus[f] set hinges each edge at the edge's first corner in the
 * face's counter-clockwise order, the others at its second; neighbours must
 * differ in plus (a checkerboard), so each corner is glued at most once and
 * every vertex joins at most two faces. Face order is kept. */
static int gen_hinge(const gen_buf *base, const unsigned char *plus, gen_buf *out,
                     kiri_error *err)
{
    int rc = KIRI_OK;
    size_t nc = base->nc;
    struct gen_cedge *ce = kiri_calloc(nc ? nc : 1, sizeof *ce);
    size_t *parent = kiri_calloc(nc ? nc : 1, sizeof *parent);
    size_t *face_of = kiri_calloc(nc ? nc : 1, sizeof *face_of);
    uint32_t *newv = kiri_calloc(nc ? nc : 1, sizeof *newv);
    memset(out, 0, sizeof *out);
    if (!ce || !parent || !face_of || !newv) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory hinging a sheet");
        goto out;
    }
    for (size_t f = 0; f < base->nf; f++)
        for (size_t c = base->fs[f]; c < base->fs[f + 1]; c++)
            face_of[c] = f;
    for (size_t c = 0; c < nc; c++) {
        uint32_t u = base->fv[c], v = base->fv[gen_next_corner(base, face_of, c)];
        ce[c].lo = u < v ? u : v;
        ce[c].hi = u < v ? v : u;
        ce[c].c = c;
        parent[c] = c;
    }
    qsort(ce, nc, sizeof *ce, gen_cedge_cmp);
    size_t hinges = 0;
    for (size_t i = 0; i + 1 < nc; i++) {
        if (ce[i].lo != ce[i + 1].lo || ce[i].hi != ce[i + 1].hi)
            continue;
        size_t c1 = ce[i].c, c2 = ce[i + 1].c;
        size_t f1 = face_of[c1], f2 = face_of[c2];
        if (!plus[f1] == !plus[f2]) {
            rc = kiri_fail(err, KIRI_ERR_INVALID, "internal: neighbour faces %zu and %zu hinge the same way", f1, f2);
            goto out;
        }
        /* Edge a->b in f1 is b->a in f2: corner c1 and next(c2) sit at a,
         * next(c1) and c2 at b. */
        size_t p, q;
        if (plus[f1]) {
            p = c1;
            q = gen_next_corner(base, face_of, c2);
        } else {
            p = gen_next_corner(base, face_of, c1);
            q = c2;
        }
        parent[gen_find(parent, p)] = gen_find(parent, q);
        hinges++;
        i++;
    }
    rc = gen_buf_alloc(out, nc - hinges, base->nf, nc, err);
    if (rc)
        goto out;
    for (size_t c = 0; c < nc; c++)
        newv[c] = MESH_NONE;
    for (size_t c = 0; c < nc; c++) {
        size_t r = gen_find(parent, c);
        if (newv[r] == MESH_NONE) {
            if (out->iv >= out->nv) {
                rc = kiri_fail(err, KIRI_ERR_INVALID, "internal: hinging made too many vertices");
                goto out;
            }
            newv[r] = (uint32_t)out->iv;
            const double *x = &base->x[3 * base->fv[c]], *u = &base->rest[2 * base->fv[c]];
            gen_vertex(out, x[0], x[1], x[2], u[0], u[1]);
        }
        out->fv[c] = newv[r];
    }
    memcpy(out->fs, base->fs, (base->nf + 1) * sizeof *out->fs);
    out->jf = base->nf;
    out->kc = nc;
out:
    if (rc)
        gen_buf_free(out);
    kiri_free(ce);
    kiri_free(parent);
    kiri_free(face_of);
    kiri_free(newv);
    return rc;
}

int mesh_gen_hinged_quad(mesh *out, long w, long h, kiri_error *err)
{
    kiri_error_clear(err);
    gen_buf base, hb;
    unsigned char *plus = NULL;
    int rc = gen_check_wh("hinged-quad", w, h, 1, 0, err);
    if (rc)
        return rc;
    rc = gen_quad_layout(&base, w, h, err);
    if (rc)
        return rc;
    memset(&hb, 0, sizeof hb);
    plus = kiri_malloc(base.nf);
    if (!plus) {
        rc = kiri_fail(err, KIRI_ERR_NOMEM, "out of memory generating hinged-quad");
        goto out;
    }
    for (size_t j = 0; j < (size_t)h; j++)
        for (size_t i = 0; i < (size_t)w; i++)
            plus[j * (size_t)w + i] = (unsigned char)((i + j) % 2 == 0);
    rc = gen_hinge(&base, plus, &hb, err);
    if (!rc)
        rc = gen_build(&hb, out, err);
out:
    kiri_free(plus);
    gen_buf_free(&base);
    gen_buf_free(&hb);
    return rc;
}

int mesh_gen_hinged_hex(mesh *out, long r, kiri_error *err)
{
    kiri_error_clear(err);
    gen_buf base, hb;
    unsigned char *plus = NULL;
    int rc = gen_check_hex("hinged-hex", r, err);
    if (rc)
        return rc;
    rc = gen_hex_layout(&base, r, &plus, err);
    if (rc)
        return rc;
    rc = gen_hinge(&base, plus, &hb, err);
    if (!rc)
        rc = gen_build(&hb, out, err);
    kiri_free(plus);
    gen_buf_free(&base);
    gen_buf_free(&hb);
    return rc;
}

/* ---- the table ----------------------------------------------------------- */

typedef int (*gen_run_fn)(mesh *out, const long *p, kiri_error *err);

static int run_quad(mesh *o, const long *p, kiri_error *e) { return mesh_gen_quad(o, p[0], p[1], e); }
static int run_hex(mesh *o, const long *p, kiri_error *e) { return mesh_gen_hex(o, p[0], e); }
static int run_trisquare(mesh *o, const long *p, kiri_error *e) { return mesh_gen_trisquare(o, p[0], e); }
static int run_trirect(mesh *o, const long *p, kiri_error *e) { return mesh_gen_trirect(o, p[0], p[1], e); }
static int run_tube(mesh *o, const long *p, kiri_error *e) { return mesh_gen_tube(o, p[0], p[1], e); }
static int run_hinged_quad(mesh *o, const long *p, kiri_error *e) { return mesh_gen_hinged_quad(o, p[0], p[1], e); }
static int run_hinged_hex(mesh *o, const long *p, kiri_error *e) { return mesh_gen_hinged_hex(o, p[0], e); }

/* The table and the functions that run it, in step. */
static const mesh_gen_info gen_table[] = {
    {"quad", 2, "W H", "W x H unit squares (W, H >= 1)"},
    {"hex", 1, "R", "hexagon of unit triangles, R edges centre to corner (R = 0: one triangle)"},
    {"trisquare", 1, "N", "N x N unit cells split into right triangles, diagonals alternating"},
    {"trirect", 2, "W H", "W x H rectangle of isosceles triangles (base 1, height 1) in H rows"},
    {"tube", 2, "N M", "tube of N segments around (N >= 3) and M along, slit along its seam"},
    {"hinged-quad", 2, "W H", "W x H rotating squares joined only at hinge corners"},
    {"hinged-hex", 1, "R", "hex R of rotating triangles joined only at hinge corners"},
};
static const gen_run_fn gen_runs[] = {run_quad,  run_hex,         run_trisquare, run_trirect,
                                      run_tube, run_hinged_quad, run_hinged_hex};

#define GEN_COUNT (sizeof gen_table / sizeof gen_table[0])
_Static_assert(sizeof gen_runs / sizeof gen_runs[0] == GEN_COUNT, "gen_runs out of step");

const mesh_gen_info *mesh_gen_table(size_t *count)
{
    if (count)
        *count = GEN_COUNT;
    return gen_table;
}

static size_t gen_lookup(const char *name)
{
    if (name)
        for (size_t i = 0; i < GEN_COUNT; i++)
            if (!strcmp(gen_table[i].name, name))
                return i;
    return GEN_COUNT;
}

const mesh_gen_info *mesh_gen_find(const char *name)
{
    size_t i = gen_lookup(name);
    return i < GEN_COUNT ? &gen_table[i] : NULL;
}

int mesh_gen_by_name(const char *name, const long *params, size_t nparams, mesh *out,
                     kiri_error *err)
{
    kiri_error_clear(err);
    size_t i = gen_lookup(name);
    if (i == GEN_COUNT)
        return kiri_fail(err, KIRI_ERR_INVALID, "unknown generator '%s'",
                              name ? name : "(null)");
    const mesh_gen_info *g = &gen_table[i];
    if (nparams != g->nparams || (nparams && !params))
        return kiri_fail(err, KIRI_ERR_INVALID, "%s takes %zu parameter%s (%s), got %zu", g->name, g->nparams,
                              g->nparams == 1 ? "" : "s", g->params, nparams);
    return gen_runs[i](out, params, err);
}

/* Scale every vertex so that the rest bounding box spans sx x sy: rest u and
 * 3D x by sx / width, rest v and 3D y by sy / height (about the origin, so a
 * sheet over [0, W] x [0, H] ends over [0, sx] x [0, sy] and the hexagon
 * stays centred). The tube's 3D circle follows its rest u (its
 * circumference) and its axis z its rest v. */
static int gen_resize(mesh *m, int tube, double sx, double sy, kiri_error *err)
{
    double lo[2], hi[2];
    mesh_rest_bbox(m, lo, hi);
    double w = hi[0] - lo[0], h = hi[1] - lo[1];
    if (!(w > 0) || !(h > 0))
        return kiri_fail(err, KIRI_ERR_RANGE, "a sheet of extent %g x %g cannot be sized", w, h);
    double fu = sx / w, fv = sy / h;
    for (size_t v = 0; v < m->nv; v++) {
        m->rest[2 * v] *= fu;
        m->rest[2 * v + 1] *= fv;
        m->x[3 * v] *= fu;
        if (tube) {
            m->x[3 * v + 1] *= fu;
            m->x[3 * v + 2] *= fv;
        } else {
            m->x[3 * v + 1] *= fv;
        }
    }
    return KIRI_OK;
}

int mesh_gen_sized(const char *name, const long *params, size_t nparams, double sx, double sy,
                   mesh *out, kiri_error *err)
{
    kiri_error_clear(err);
    int natural = sx == 0 && sy == 0;
    if (!natural && !(isfinite(sx) && isfinite(sy) && sx > 0 && sy > 0))
        return kiri_fail(err, KIRI_ERR_RANGE, "size %g x %g: both must be finite and > 0", sx, sy);
    int rc = mesh_gen_by_name(name, params, nparams, out, err);
    if (rc || natural)
        return rc;
    rc = gen_resize(out, !strcmp(name, "tube"), sx, sy, err);
    if (rc)
        mesh_free(out);
    return rc;
}
