/* test_mesh_gen.c - exact counts, areas, geometry and hinge structure of every generator,
 * parameter errors and out-of-memory behaviour. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "base/alloc.h"
#include "mesh/mesh.h"
#include "mesh/mesh_gen.h"

#include "fixtures.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>


#define TOL 1e-12

struct expect {
    size_t v, e, f, loops;
    long euler;
    double area;
    int flat;
};

static void check_valid(const mesh *m)
{
    kiri_error err;
    kiri_error_clear(&err);
    int rc = mesh_validate(m, &err);
    if (rc)
        fail_msg("mesh_validate: %s", err.message);
}

static void check_mesh(const mesh *m, struct expect x)
{
    check_valid(m);
    assert_int_equal(mesh_n_vertices(m), x.v);
    assert_int_equal(mesh_n_edges(m), x.e);
    assert_int_equal(mesh_n_faces(m), x.f);
    assert_int_equal(mesh_count_boundary_loops(m), x.loops);
    assert_int_equal(mesh_euler(m), x.euler);
    assert_true(fabs(mesh_total_area(m) - x.area) < 1e-9 * (1 + x.area));
    assert_true(fabs(mesh_total_rest_area(m) - x.area) < 1e-9 * (1 + x.area));
    for (uint32_t f = 0; f < m->nf; f++)
        assert_true(mesh_face_rest_area(m, f) > 0);
    if (x.flat)
        for (size_t v = 0; v < m->nv; v++) {
            assert_close_at(v, m->x[3 * v], m->rest[2 * v], TOL);
            assert_close_at(v, m->x[3 * v + 1], m->rest[2 * v + 1], TOL);
            assert_true(m->x[3 * v + 2] == 0.0);
        }
}

/* Number of vertices faces f and g have in common. */
static size_t shared_vertices(const mesh *m, uint32_t f, uint32_t g)
{
    size_t n = 0;
    MESH_FOR_FACE_HE(m, f, h)
    {
        MESH_FOR_FACE_HE(m, g, k)
        {
            if (m->he_to[h] == m->he_to[k])
                n++;
        }
    }
    return n;
}

/* Is there an edge whose ends are the vertices nearest p and q (rest plane)? */
static int has_edge_between(const mesh *m, const double p[2], const double q[2])
{
    uint32_t a = mesh_nearest_rest_vertex(m, p), b = mesh_nearest_rest_vertex(m, q);
    if (a == MESH_NONE || b == MESH_NONE)
        return 0;
    if (fabs(m->rest[2 * a] - p[0]) > 1e-9 || fabs(m->rest[2 * a + 1] - p[1]) > 1e-9 ||
        fabs(m->rest[2 * b] - q[0]) > 1e-9 || fabs(m->rest[2 * b + 1] - q[1]) > 1e-9)
        return 0;
    MESH_FOR_VERTEX_OUT(m, a, h)
    {
        if (m->he_to[h] == b)
            return 1;
    }
    return 0;
}

/* Does the edge set map onto itself under the map (u,v) -> mirror? */
static int edges_symmetric(const mesh *m, void (*mirror)(const double *, double *, double),
                           double size)
{
    for (uint32_t e = 0; e < mesh_edge_slots(m); e++) {
        uint32_t h = mesh_edge_he(e);
        const double *p = &m->rest[2 * mesh_he_from(m, h)], *q = &m->rest[2 * m->he_to[h]];
        double mp[2], mq[2];
        mirror(p, mp, size);
        mirror(q, mq, size);
        if (!has_edge_between(m, mp, mq))
            return 0;
    }
    return 1;
}

static void mirror_diag(const double *p, double *o, double s)
{
    (void)s;
    o[0] = p[1];
    o[1] = p[0];
}
static void mirror_anti(const double *p, double *o, double s)
{
    o[0] = s - p[1];
    o[1] = s - p[0];
}
static void mirror_x(const double *p, double *o, double s)
{
    o[0] = s - p[0];
    o[1] = p[1];
}
static void mirror_y(const double *p, double *o, double s)
{
    o[0] = p[0];
    o[1] = s - p[1];
}

/* ---------------------------------------------------------------------- */

static void test_quad(void **state)
{
    (void)state;
    static const long sizes[][2] = {{1, 1}, {3, 2}, {7, 1}, {10, 10}};
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        long w = sizes[i][0], h = sizes[i][1];
        mesh m;
        mesh_init(&m);
        assert_int_equal(mesh_gen_quad(&m, w, h, NULL), KIRI_OK);
        size_t V = (size_t)((w + 1) * (h + 1)), F = (size_t)(w * h);
        size_t E = (size_t)(w * (h + 1) + h * (w + 1));
        check_mesh(&m, (struct expect){V, E, F, 1, 1, (double)(w * h), 1});
        for (uint32_t f = 0; f < m.nf; f++)
            assert_int_equal(mesh_face_degree(&m, f), 4);
        double lo[3], hi[3];
        mesh_bbox(&m, lo, hi);
        assert_true(lo[0] == 0 && lo[1] == 0 && hi[0] == (double)w && hi[1] == (double)h);
        /* documented layout: vertex (i,j) is j*(W+1)+i */
        size_t v = 2 * (size_t)(w + 1) + 1;
        if (h >= 2 && w >= 1) {
            assert_true(m.x[3 * v] == 1.0 && m.x[3 * v + 1] == 2.0);
        }
        mesh_free(&m);
    }
}

static void test_hex(void **state)
{
    (void)state;
    for (long r = 0; r <= 5; r++) {
        mesh m;
        mesh_init(&m);
        assert_int_equal(mesh_gen_hex(&m, r, NULL), KIRI_OK);
        size_t V = r ? (size_t)(1 + 3 * r * (r + 1)) : 3, F = r ? (size_t)(6 * r * r) : 1;
        size_t E = r ? (size_t)(9 * r * r + 3 * r) : 3;
        check_mesh(&m, (struct expect){V, E, F, 1, 1, (double)F * sqrt(3.0) / 4.0, 1});
        /* every edge is a unit edge: the triangles are equilateral */
        for (uint32_t e = 0; e < mesh_edge_slots(&m); e++) {
            assert_close_at(e, mesh_edge_length(&m, e), 1.0, TOL);
            assert_close_at(e, mesh_edge_rest_length(&m, e), 1.0, TOL);
        }
        if (r) {
            /* centre at the origin; the six corners R away; ring 1 starts on +x */
            assert_true(m.x[0] == 0 && m.x[1] == 0);
            assert_true(fabs(m.x[3] - 1.0) < TOL && fabs(m.x[4]) < TOL);
            double lo[3], hi[3];
            mesh_bbox(&m, lo, hi);
            assert_true(fabs(hi[0] - (double)r) < TOL && fabs(lo[0] + (double)r) < TOL);
            assert_true(fabs(hi[1] - (double)r * sqrt(3.0) / 2) < TOL);
            /* the border ring has 6R vertices, all boundary; no interior one is */
            size_t nb = 0;
            for (uint32_t v = 0; v < m.nv; v++)
                nb += (size_t)mesh_vertex_is_boundary(&m, v);
            assert_int_equal(nb, (size_t)(6 * r));
            for (uint32_t v = 0; v < 1 + 3 * (uint32_t)r * ((uint32_t)r - 1); v++)
                assert_false(mesh_vertex_is_boundary(&m, v));
            /* ring k holds vertices 1+3k(k-1) .. 3k(k+1), k from the centre
             * (hexagonal distance), in counter-clockwise order */
            for (long k = 1; k <= r; k++) {
                size_t a = (size_t)(1 + 3 * k * (k - 1)), n = (size_t)(6 * k);
                for (size_t i = 0; i < n; i++) {
                    const double *p = &m.x[3 * (a + i)], *q = &m.x[3 * (a + (i + 1) % n)];
                    assert_true(p[0] * q[1] - p[1] * q[0] > 0);
                    double d = hypot(p[0], p[1]);
                    assert_true(d <= (double)k + TOL && d >= (double)k * sqrt(3.0) / 2 - TOL);
                }
            }
            /* faces ring by ring: ring k's 6(2k-1) faces touch ring k */
            size_t f = 0;
            for (long k = 1; k <= r; k++)
                for (long i = 0; i < 6 * (2 * k - 1); i++, f++) {
                    uint32_t vlo = (uint32_t)(1 + 3 * (k - 1) * (k - 2)) * (k > 1);
                    uint32_t vhi = (uint32_t)(3 * k * (k + 1));
                    MESH_FOR_FACE_HE(&m, f, hh)
                    {
                        uint32_t v = m.he_to[hh];
                        assert_true(v >= vlo && v <= vhi);
                    }
                }
        }
        mesh_free(&m);
    }
}

static void test_trisquare(void **state)
{
    (void)state;
    for (long n = 1; n <= 6; n++) {
        mesh m;
        mesh_init(&m);
        assert_int_equal(mesh_gen_trisquare(&m, n, NULL), KIRI_OK);
        size_t V = (size_t)((n + 1) * (n + 1)), F = (size_t)(2 * n * n);
        size_t E = (size_t)(3 * n * n + 2 * n);
        check_mesh(&m, (struct expect){V, E, F, 1, 1, (double)(n * n), 1});
        /* right triangles with unit legs */
        for (uint32_t f = 0; f < m.nf; f++)
            assert_close_at(f, mesh_face_rest_area(&m, f), 0.5, TOL);
        assert_true(edges_symmetric(&m, mirror_diag, (double)n));
        assert_true(edges_symmetric(&m, mirror_anti, (double)n));
        /* mirror symmetric about both axes exactly when N is even */
        assert_int_equal(edges_symmetric(&m, mirror_x, (double)n), n % 2 == 0);
        assert_int_equal(edges_symmetric(&m, mirror_y, (double)n), n % 2 == 0);
        /* diagonals alternate: the vertex (1,1) joins 8 triangles when N >= 2 */
        if (n >= 2) {
            double p[2] = {1, 1};
            assert_int_equal(mesh_vertex_valence(&m, mesh_nearest_rest_vertex(&m, p)), 8);
        }
        mesh_free(&m);
    }
}

static void test_trirect(void **state)
{
    (void)state;
    static const long sizes[][2] = {{1, 1}, {3, 2}, {4, 5}, {1, 4}};
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        long w = sizes[i][0], h = sizes[i][1];
        mesh m;
        mesh_init(&m);
        assert_int_equal(mesh_gen_trirect(&m, w, h, NULL), KIRI_OK);
        size_t V = (size_t)((h + 1) * (w + 1) + (h + 1) / 2), F = (size_t)(h * (2 * w + 1));
        check_mesh(&m, (struct expect){V, V + F - 1, F, 1, 1, (double)(w * h), 1});
        double lo[3], hi[3];
        mesh_bbox(&m, lo, hi);
        assert_true(lo[0] == 0 && lo[1] == 0 && hi[0] == (double)w && hi[1] == (double)h);
        /* documented layout: row 0 is x = 0..W, row 1 starts 0, 1/2, 3/2 */
        size_t r1 = (size_t)w + 1;
        assert_true(m.x[3 * w] == (double)w && m.x[3 * w + 1] == 0);
        assert_true(m.x[3 * r1] == 0 && m.x[3 * r1 + 1] == 1);
        assert_true(m.x[3 * (r1 + 1)] == 0.5 && m.x[3 * (r1 + 1) + 1] == 1);
        assert_true(m.x[3 * (r1 + (size_t)w + 1)] == (double)w);
        /* full triangles are isosceles (base 1, height 1): area 1/2; the
         * two end triangles of each row are right halves: area 1/4 */
        size_t full = 0, half = 0;
        for (uint32_t f = 0; f < m.nf; f++) {
            double a = mesh_face_rest_area(&m, f);
            double len[3];
            int k = 0;
            MESH_FOR_FACE_HE(&m, f, hh) { len[k++] = mesh_edge_rest_length(&m, mesh_he_edge(hh)); }
            if (fabs(a - 0.5) < TOL) {
                full++;
                int iso = fabs(len[0] - len[1]) < TOL || fabs(len[1] - len[2]) < TOL ||
                          fabs(len[0] - len[2]) < TOL;
                assert_true(iso);
            } else {
                assert_true(fabs(a - 0.25) < TOL);
                half++;
            }
        }
        assert_int_equal(full, (size_t)(2 * w - 1) * (size_t)h);
        assert_int_equal(half, 2 * (size_t)h);
        mesh_free(&m);
    }
}

static void test_tube(void **state)
{
    (void)state;
    static const long sizes[][2] = {{3, 1}, {6, 4}, {12, 3}};
    const double pi = 3.14159265358979323846;
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        long n = sizes[i][0], mm = sizes[i][1];
        mesh m;
        mesh_init(&m);
        assert_int_equal(mesh_gen_tube(&m, n, mm, NULL), KIRI_OK);
        size_t V = (size_t)((n + 1) * (mm + 1)), F = (size_t)(2 * n * mm);
        check_mesh(&m, (struct expect){V, V + F - 1, F, 1, 1, (double)(n * mm), 0});
        double radius = 0.5 / sin(pi / (double)n);
        for (size_t v = 0; v < m.nv; v++) {
            double rr = hypot(m.x[3 * v], m.x[3 * v + 1]);
            assert_close_at(v, rr, radius, 1e-9);
            assert_close_at(v, m.x[3 * v + 2], m.rest[2 * v + 1], TOL);
        }
        /* isometric unrolling: each edge as long in 3D as in the strip */
        for (uint32_t e = 0; e < mesh_edge_slots(&m); e++) {
            double l = mesh_edge_length(&m, e), r = mesh_edge_rest_length(&m, e);
            assert_close_at(e, l, r, 1e-9);
            /* hypotenuses all run the same way, up and to the right */
            if (fabs(r - sqrt(2.0)) < 1e-9) {
                uint32_t h = mesh_edge_he(e);
                const double *p = &m.rest[2 * mesh_he_from(&m, h)], *q = &m.rest[2 * m.he_to[h]];
                assert_close_at(e, fabs(q[0] - p[0]), 1, TOL);
                assert_true((q[0] - p[0]) * (q[1] - p[1]) > 0);
            }
        }
        for (uint32_t f = 0; f < m.nf; f++)
            assert_close_at(f, mesh_face_area(&m, f), mesh_face_rest_area(&m, f), 1e-9);
        /* the seam: column N sits exactly on column 0 */
        for (size_t j = 0; j <= (size_t)mm; j++) {
            size_t a = j * (size_t)(n + 1), b = a + (size_t)n;
            assert_memory_equal(&m.x[3 * a], &m.x[3 * b], 3 * sizeof(double));
            assert_true(m.rest[2 * b] == (double)n && m.rest[2 * a] == 0.0);
        }
        /* normals point outward: for the face (p,q,r) at column 0 */
        {
            double c[3] = {0, 0, 0}, nrm[3];
            const double *a = &m.x[3 * mesh_he_from(&m, m.fhe[0])], *b = &m.x[3 * m.he_to[m.fhe[0]]];
            const double *d = &m.x[3 * m.he_to[m.he_next[m.fhe[0]]]];
            double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
            double w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
            nrm[0] = u[1] * w[2] - u[2] * w[1];
            nrm[1] = u[2] * w[0] - u[0] * w[2];
            nrm[2] = u[0] * w[1] - u[1] * w[0];
            for (int k = 0; k < 3; k++)
                c[k] = (a[k] + b[k] + d[k]) / 3;
            assert_true(nrm[0] * c[0] + nrm[1] * c[1] > 0);
        }
        mesh_free(&m);
    }
}

/* The hinged sheet against the tiling it comes from (same face order). */
static void check_hinged(const mesh *hm, const mesh *base)
{
    assert_int_equal(mesh_n_faces(hm), mesh_n_faces(base));
    assert_int_equal(mesh_count_components(hm), 1);
    /* no two faces share an edge: every edge is a boundary edge */
    for (uint32_t e = 0; e < mesh_edge_slots(hm); e++)
        assert_true(mesh_edge_is_boundary(hm, e));
    /* same corners in the same places */
    for (uint32_t f = 0; f < hm->nf; f++) {
        uint32_t h = hm->fhe[f], k = base->fhe[f];
        /* the face loops may start at different corners: align on the first */
        const double *p0 = &hm->x[3 * hm->he_to[h]];
        size_t n = mesh_face_degree(base, f), s = 0;
        for (; s < n; s++, k = base->he_next[k])
            if (!memcmp(&base->x[3 * base->he_to[k]], p0, 3 * sizeof(double)))
                break;
        assert_true(s < n);
        for (size_t i = 0; i < n; i++, h = hm->he_next[h], k = base->he_next[k])
            assert_memory_equal(&hm->x[3 * hm->he_to[h]], &base->x[3 * base->he_to[k]],
                                3 * sizeof(double));
    }
    /* every vertex joins at most two faces (a vertex has at most 2 fans of
     * one face each, or is a corner of a single face) */
    for (uint32_t v = 0; v < hm->nv; v++) {
        size_t faces = 0;
        MESH_FOR_VERTEX_OUT(hm, v, h)
        {
            if (!mesh_he_is_boundary(hm, h))
                faces++;
        }
        assert_true(faces >= 1 && faces <= 2);
    }
    /* edge neighbours in the tiling share exactly one vertex; faces that
     * are not edge neighbours share none */
    size_t pairs = 0;
    for (uint32_t f = 0; f < base->nf; f++)
        for (uint32_t g = f + 1; g < base->nf; g++) {
            size_t sb = shared_vertices(base, f, g), sh = shared_vertices(hm, f, g);
            if (sb == 2) {
                assert_int_equal(sh, 1);
                pairs++;
            } else {
                assert_int_equal(sh, 0);
            }
        }
    /* one hinge vertex per interior edge of the tiling */
    size_t hinges = 0;
    for (uint32_t v = 0; v < hm->nv; v++)
        hinges += mesh_vertex_fans(hm, v) == 2;
    assert_int_equal(hinges, pairs);
    size_t interior = 0;
    for (uint32_t e = 0; e < mesh_edge_slots(base); e++)
        interior += !mesh_edge_is_boundary(base, e);
    assert_int_equal(pairs, interior);
}

static void test_hinged_quad(void **state)
{
    (void)state;
    static const long sizes[][2] = {{1, 1}, {2, 1}, {2, 3}, {5, 4}, {10, 10}};
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        long w = sizes[i][0], h = sizes[i][1];
        mesh m, base;
        mesh_init(&m);
        mesh_init(&base);
        assert_int_equal(mesh_gen_hinged_quad(&m, w, h, NULL), KIRI_OK);
        assert_int_equal(mesh_gen_quad(&base, w, h, NULL), KIRI_OK);
        size_t F = (size_t)(w * h), E = 4 * F, V = 4 * F - (size_t)(2 * w * h - w - h);
        size_t loops = (size_t)((w - 1) * (h - 1) + 1);
        check_mesh(&m, (struct expect){V, E, F, loops, (long)V - (long)E + (long)F,
                                        (double)(w * h), 1});
        check_hinged(&m, &base);
        if (w == 10 && h == 10) {
            assert_int_equal(mesh_n_vertices(&m), 220);
            assert_int_equal(mesh_n_edges(&m), 400);
            assert_int_equal(mesh_n_faces(&m), 100);
        }
        mesh_free(&m);
        mesh_free(&base);
    }
}

static void test_hinged_hex(void **state)
{
    (void)state;
    for (long r = 0; r <= 4; r++) {
        mesh m, base;
        mesh_init(&m);
        mesh_init(&base);
        assert_int_equal(mesh_gen_hinged_hex(&m, r, NULL), KIRI_OK);
        assert_int_equal(mesh_gen_hex(&base, r, NULL), KIRI_OK);
        size_t F = r ? (size_t)(6 * r * r) : 1, E = 3 * F;
        size_t V = r ? (size_t)(9 * r * r + 3 * r) : 3;
        size_t loops = r ? (size_t)(2 + 3 * r * (r - 1)) : 1;
        check_mesh(&m, (struct expect){V, E, F, loops, (long)V - (long)E + (long)F,
                                        (double)F * sqrt(3.0) / 4.0, 1});
        check_hinged(&m, &base);
        if (r == 3) {
            assert_int_equal(mesh_n_faces(&m), 54);
            assert_int_equal(mesh_n_edges(&m), 162);
            assert_int_equal(mesh_n_vertices(&m), 90);
        }
        mesh_free(&m);
        mesh_free(&base);
    }
}

/* ---------------------------------------------------------------------- */

static void expect_range(int rc, mesh *m, const kiri_error *err, const char *needle)
{
    assert_int_equal(rc, KIRI_ERR_RANGE);
    assert_int_equal(err->status, KIRI_ERR_RANGE);
    if (!strstr(err->message, needle))
        fail_msg("message '%s' lacks '%s'", err->message, needle);
    assert_int_equal(m->nv, 0);
    assert_int_equal(m->nf, 0);
}

static void test_bad_params(void **state)
{
    (void)state;
    mesh m;
    kiri_error err;
    mesh_init(&m);
    expect_range(mesh_gen_quad(&m, 0, 3, &err), &m, &err, "quad: W must be at least 1 (got 0)");
    expect_range(mesh_gen_quad(&m, 3, -2, &err), &m, &err, "quad: H must be at least 1 (got -2)");
    expect_range(mesh_gen_quad(&m, 100000, 100000, &err), &m, &err, "more than the limit");
    expect_range(mesh_gen_quad(&m, 2, 2000000000L, &err), &m, &err, "H = 2000000000 is too large");
    expect_range(mesh_gen_quad(&m, 2, LONG_MAX, &err), &m, &err, "H =");
    expect_range(mesh_gen_hex(&m, -1, &err), &m, &err, "hex: R must be at least 0");
    expect_range(mesh_gen_hex(&m, 5000, &err), &m, &err, "hex: R gives 150000000 faces");
    expect_range(mesh_gen_hex(&m, LONG_MAX, &err), &m, &err, "too large");
    expect_range(mesh_gen_trisquare(&m, 0, &err), &m, &err, "trisquare: N must be at least 1");
    expect_range(mesh_gen_trisquare(&m, 10000, &err), &m, &err, "limit");
    expect_range(mesh_gen_trirect(&m, -5, 1, &err), &m, &err, "trirect: W must be at least 1");
    expect_range(mesh_gen_trirect(&m, 1, 0, &err), &m, &err, "trirect: H must be at least 1");
    expect_range(mesh_gen_trirect(&m, 10000, 10000, &err), &m, &err,
                 "trirect: W x H gives 200010000 faces, more than the limit of 20000000");
    expect_range(mesh_gen_tube(&m, 2, 5, &err), &m, &err, "tube: N must be at least 3 (got 2)");
    expect_range(mesh_gen_tube(&m, 5, 0, &err), &m, &err, "tube: M must be at least 1");
    expect_range(mesh_gen_tube(&m, LONG_MIN, 0, &err), &m, &err, "tube: N");
    expect_range(mesh_gen_hinged_quad(&m, 0, 0, &err), &m, &err, "hinged-quad: W");
    expect_range(mesh_gen_hinged_quad(&m, 20000, 20000, &err), &m, &err, "limit");
    expect_range(mesh_gen_hinged_hex(&m, -3, &err), &m, &err, "hinged-hex: R");
    mesh_free(&m);
}

static void test_table(void **state)
{
    (void)state;
    size_t n = 0;
    const mesh_gen_info *t = mesh_gen_table(&n);
    assert_int_equal(n, 7);
    static const char *names[] = {"quad", "hex", "trisquare", "trirect", "tube", "hinged-quad",
                                  "hinged-hex"};
    for (size_t i = 0; i < n; i++) {
        assert_string_equal(t[i].name, names[i]);
        assert_ptr_equal(mesh_gen_find(names[i]), &t[i]);
        long p[2] = {3, 2};
        mesh a, b;
        mesh_init(&a);
        mesh_init(&b);
        assert_int_equal(mesh_gen_by_name(t[i].name, p, t[i].nparams, &a, NULL), KIRI_OK);
        check_valid(&a);
        /* the same as calling the generator directly */
        switch (i) {
        case 0: mesh_gen_quad(&b, 3, 2, NULL); break;
        case 1: mesh_gen_hex(&b, 3, NULL); break;
        case 2: mesh_gen_trisquare(&b, 3, NULL); break;
        case 3: mesh_gen_trirect(&b, 3, 2, NULL); break;
        case 4: mesh_gen_tube(&b, 3, 2, NULL); break;
        case 5: mesh_gen_hinged_quad(&b, 3, 2, NULL); break;
        default: mesh_gen_hinged_hex(&b, 3, NULL); break;
        }
        assert_int_equal(a.nv, b.nv);
        assert_int_equal(a.nf, b.nf);
        assert_memory_equal(a.x, b.x, 3 * a.nv * sizeof(double));
        mesh_free(&a);
        mesh_free(&b);
    }
    assert_null(mesh_gen_find("triangle"));
    kiri_error err;
    mesh m;
    mesh_init(&m);
    long p[3] = {1, 2, 3};
    assert_int_equal(mesh_gen_by_name("triangle", p, 1, &m, &err), KIRI_ERR_INVALID);
    assert_string_equal(err.message, "unknown generator 'triangle'");
    assert_int_equal(mesh_gen_by_name("quad", p, 3, &m, &err), KIRI_ERR_INVALID);
    assert_string_equal(err.message, "quad takes 2 parameters (W H), got 3");
    assert_int_equal(mesh_gen_by_name("hex", p, 0, &m, &err), KIRI_ERR_INVALID);
    assert_string_equal(err.message, "hex takes 1 parameter (R), got 0");
    assert_int_equal(mesh_gen_by_name("quad", p, 2, &m, &err), KIRI_OK);
    mesh_free(&m);
}

/* Every allocation failure along the way gives KIRI_ERR_NOMEM and an empty
 * mesh (ASan's leak check sees the rest). */
static void test_out_of_memory(void **state)
{
    (void)state;
    size_t n = 0;
    const mesh_gen_info *t = mesh_gen_table(&n);
    for (size_t i = 0; i < n; i++) {
        long p[2] = {4, 3};
        int done = 0;
        for (long k = 0; k < 10000 && !done; k++) {
            mesh m;
            kiri_error err;
            mesh_init(&m);
            kiri_alloc_fail_after(k);
            int rc = mesh_gen_by_name(t[i].name, p, t[i].nparams, &m, &err);
            kiri_alloc_fail_after(-1);
            if (rc == KIRI_OK) {
                check_valid(&m);
                done = 1;
            } else {
                assert_int_equal(rc, KIRI_ERR_NOMEM);
                assert_int_equal(err.status, KIRI_ERR_NOMEM);
                assert_int_equal(m.nv, 0);
                assert_int_equal(m.nf, 0);
                assert_int_equal(m.nh, 0);
            }
            mesh_free(&m);
        }
        assert_true(done);
    }
}

/* --size: the same mesh (same counts, same connectivity) at a physical size
 * independent of its resolution; sx = sy = 0 is exactly the natural mesh. */
static void test_sized(void **state)
{
    (void)state;
    const long q[2] = {100, 50}, t[2] = {8, 4}, r[1] = {2};
    mesh a, b;
    mesh_init(&a);
    mesh_init(&b);
    assert_int_equal(mesh_gen_by_name("quad", q, 2, &a, NULL), KIRI_OK);
    assert_int_equal(mesh_gen_sized("quad", q, 2, 0, 0, &b, NULL), KIRI_OK);
    assert_int_equal(a.nv, b.nv);
    assert_memory_equal(a.rest, b.rest, 2 * a.nv * sizeof *a.rest);
    assert_memory_equal(a.x, b.x, 3 * a.nv * sizeof *a.x);
    mesh_free(&b);
    /* quad 100 50 over 40 x 20: cells of 0.4, still flat, x = (rest, 0) */
    assert_int_equal(mesh_gen_sized("quad", q, 2, 40, 20, &b, NULL), KIRI_OK);
    assert_int_equal(b.nv, a.nv);
    assert_int_equal(b.nf, a.nf);
    double lo[2], hi[2];
    mesh_rest_bbox(&b, lo, hi);
    assert_true(lo[0] == 0 && lo[1] == 0);
    assert_close_at(0, hi[0], 40, TOL);
    assert_close_at(1, hi[1], 20, TOL);
    assert_close_at(0, mesh_total_rest_area(&b), 800, 1e-9);
    for (size_t v = 0; v < b.nv; v++) {
        assert_close_at(v, b.x[3 * v], b.rest[2 * v], TOL);
        assert_close_at(v, b.x[3 * v + 1], b.rest[2 * v + 1], TOL);
        assert_true(b.x[3 * v + 2] == 0.0);
    }
    for (uint32_t e = 0; e < mesh_edge_slots(&b); e++)
        assert_close_at(e, mesh_edge_rest_length(&b, e), 0.4, TOL);
    assert_int_equal(mesh_validate(&b, NULL), KIRI_OK);
    mesh_free(&b);
    mesh_free(&a);
    /* the tube: circumference 16 (edges of 2 around), length 2 */
    assert_int_equal(mesh_gen_sized("tube", t, 2, 16, 2, &b, NULL), KIRI_OK);
    double lo3[3], hi3[3];
    mesh_bbox(&b, lo3, hi3);
    assert_close_at(2, hi3[2], 2, TOL);
    for (uint32_t e = 0; e < mesh_edge_slots(&b); e++) /* 3D edges match the rest edges */
        assert_close_at(e, mesh_edge_length(&b, e), mesh_edge_rest_length(&b, e), 1e-9);
    mesh_free(&b);
    /* the hexagon stays centred */
    assert_int_equal(mesh_gen_sized("hex", r, 1, 10, 5, &b, NULL), KIRI_OK);
    mesh_rest_bbox(&b, lo, hi);
    assert_close_at(0, lo[0], -5, TOL);
    assert_close_at(1, hi[1], 2.5, TOL);
    mesh_free(&b);
    /* bad sizes: a range error naming them, the mesh left empty */
    kiri_error err = {0};
    assert_int_equal(mesh_gen_sized("quad", q, 2, -1, 2, &b, &err), KIRI_ERR_RANGE);
    assert_non_null(strstr(err.message, "size"));
    assert_int_equal(b.nv, 0);
    assert_int_equal(mesh_gen_sized("quad", q, 2, 1, INFINITY, &b, &err), KIRI_ERR_RANGE);
    assert_int_equal(b.nv, 0);
    assert_int_equal(mesh_gen_sized("nope", q, 2, 1, 1, &b, &err), KIRI_ERR_INVALID);
    mesh_free(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_quad),        cmocka_unit_test(test_hex),
        cmocka_unit_test(test_trisquare),   cmocka_unit_test(test_trirect),
        cmocka_unit_test(test_tube),        cmocka_unit_test(test_hinged_quad),
        cmocka_unit_test(test_hinged_hex),  cmocka_unit_test(test_bad_params),
        cmocka_unit_test(test_table),       cmocka_unit_test(test_out_of_memory),
        cmocka_unit_test(test_sized),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
