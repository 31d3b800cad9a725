/* test_subdiv.c - Loop subdivision: exact counts, the rounded square's corners
 * and area against the limit curve, flatness, a tube's radius, flags and
 * creases, quads, hinges, the face limit and out-of-memory behaviour. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "base/alloc.h"
#include "mesh/mesh.h"
#include "mesh/mesh_edit.h"
#include "mesh/mesh_gen.h"
#include "mesh/mesh_subdiv.h"

#include "fixtures.h"

#include <math.h>
#include <string.h>

static void check_valid(const mesh *m)
{
    kiri_error err;
    kiri_error_clear(&err);
    if (mesh_validate(m, &err))
        fail_msg("mesh_validate: %s", err.message);
    assert_true(mesh_is_compact(m));
}

/* Subdivide `in` levels times into the fresh mesh out, which must be valid. */
static void subdivide(const mesh *in, int levels, mesh *out)
{
    kiri_error err;
    mesh_init(out);
    int rc = mesh_subdivide_loop(in, levels, out, &err);
    if (rc)
        fail_msg("mesh_subdivide_loop(%d): %s", levels, err.message);
    check_valid(out);
}

static void check_counts(const mesh *m, size_t v, size_t e, size_t f)
{
    assert_int_equal(mesh_n_vertices(m), v);
    assert_int_equal(mesh_n_edges(m), e);
    assert_int_equal(mesh_n_faces(m), f);
    for (uint32_t i = 0; i < m->nf; i++)
        assert_int_equal(mesh_face_degree(m, i), 3);
}

/* The edge joining a and b, or MESH_NONE. */
static uint32_t find_edge(const mesh *m, uint32_t a, uint32_t b)
{
    MESH_FOR_VERTEX_OUT(m, a, h)
    {
        if (m->he_to[h] == b)
            return mesh_he_edge(h);
    }
    return MESH_NONE;
}

/* F x4 per level, V + E new vertices, E -> 2E + 3F; one boundary loop, a disk. */
static void test_counts(void **state)
{
    (void)state;
    mesh sq, hex, o;
    mesh_init(&sq);
    mesh_init(&hex);
    assert_int_equal(mesh_gen_trisquare(&sq, 2, NULL), KIRI_OK);
    assert_int_equal(mesh_gen_hex(&hex, 2, NULL), KIRI_OK);
    static const size_t want[2][3][3] = {
        {{9, 16, 8}, {25, 56, 32}, {81, 208, 128}},
        {{19, 42, 24}, {61, 156, 96}, {217, 600, 384}},
    };
    const mesh *in[2] = {&sq, &hex};
    for (int k = 0; k < 2; k++)
        for (int l = 0; l <= 2; l++) {
            subdivide(in[k], l, &o);
            check_counts(&o, want[k][l][0], want[k][l][1], want[k][l][2]);
            assert_int_equal(mesh_count_boundary_loops(&o), 1);
            assert_int_equal(mesh_euler(&o), 1);
            mesh_free(&o);
        }
    mesh_free(&sq);
    mesh_free(&hex);
}

/* The square's boundary is the closed cubic B-spline of its 8 boundary
 * vertices: a corner tends to the limit point (P- + 4 P + P+) / 6 =
 * (1/6, 1/6), by 1/4 of the rest per level; a side midpoint stays on the
 * side; the area falls from 4 to the limit curve's 11/3, the rest
 * quartering each level (exactly, for this symmetric sheet). */
static void test_rounds_square(void **state)
{
    (void)state;
    mesh sq, o;
    mesh_init(&sq);
    assert_int_equal(mesh_gen_trisquare(&sq, 2, NULL), KIRI_OK);
    double prev = 4.0;
    for (int l = 1; l <= 4; l++) {
        subdivide(&sq, l, &o);
        double q = pow(0.25, l);
        /* vertex 0 is the corner (0,0), vertex 1 the side midpoint (1,0) */
        assert_near_i(o.rest[0], (1 - q) / 6, 1e-12, l);
        assert_near_i(o.rest[1], (1 - q) / 6, 1e-12, l);
        assert_near_i(o.rest[2], 1.0, 1e-12, l);
        assert_near_i(o.rest[3], 0.0, 1e-12, l);
        double a = mesh_total_rest_area(&o);
        assert_near_i(a, 11.0 / 3.0 + q / 3.0, 1e-9, l);
        assert_true(a < prev);
        prev = a;
        /* the convex hull holds everything; the boundary stays one loop */
        for (size_t v = 0; v < o.nv; v++)
            for (int i = 0; i < 2; i++) {
                assert_true(o.rest[2 * v + i] >= -1e-12);
                assert_true(o.rest[2 * v + i] <= 2 + 1e-12);
            }
        assert_int_equal(mesh_count_boundary_loops(&o), 1);
        mesh_free(&o);
    }
    /* level 3 and 4 agree to 0.2 % */
    mesh o3, o4;
    subdivide(&sq, 3, &o3);
    subdivide(&sq, 4, &o4);
    double a3 = mesh_total_rest_area(&o3), a4 = mesh_total_rest_area(&o4);
    assert_true(fabs(a3 - a4) < 2e-3 * a4);
    mesh_free(&o3);
    mesh_free(&o4);
    mesh_free(&sq);
}

/* A flat sheet stays flat, and its 3D positions follow the rest plane. */
static void test_flat_stays_flat(void **state)
{
    (void)state;
    mesh hex, o;
    mesh_init(&hex);
    assert_int_equal(mesh_gen_hex(&hex, 3, NULL), KIRI_OK);
    subdivide(&hex, 3, &o);
    for (size_t v = 0; v < o.nv; v++) {
        assert_true(o.x[3 * v + 2] == 0.0);
        assert_close_at(v, o.x[3 * v], o.rest[2 * v], 1e-12);
        assert_close_at(v, o.x[3 * v + 1], o.rest[2 * v + 1], 1e-12);
    }
    for (uint32_t f = 0; f < o.nf; f++)
        assert_true(mesh_face_rest_area(&o, f) > 0);
    mesh_free(&o);
    mesh_free(&hex);
}

/* A tube of 8 sides: the points stay inside the radius and lose less than
 * a tenth of it (a Loop surface lies inside its control polygon). */
static void test_tube_radius(void **state)
{
    (void)state;
    mesh tube, o;
    mesh_init(&tube);
    assert_int_equal(mesh_gen_tube(&tube, 8, 4, NULL), KIRI_OK);
    double r = 1.0 / (2.0 * sin(M_PI / 8.0));
    subdivide(&tube, 3, &o);
    /* 45 vertices, 108 edges, 64 faces; three levels: V += E, E = 2E + 3F */
    check_counts(&o, 45 + 108 + 408 + 1584, 2 * 1584 + 3 * 1024, 4096);
    assert_int_equal(mesh_euler(&o), 1);
    for (size_t v = 0; v < o.nv; v++) {
        double rv = hypot(o.x[3 * v], o.x[3 * v + 1]);
        assert_true(rv <= r * (1 + 1e-12));
        assert_true(rv >= 0.9 * r);
        assert_true(o.x[3 * v + 2] >= -1e-12 && o.x[3 * v + 2] <= 4 + 1e-12);
    }
    assert_int_equal(mesh_count_boundary_loops(&o), 1);
    mesh_free(&o);
    mesh_free(&tube);
}

/* Vertex flags: kept, and shared by an edge point. Edge flags: both halves.
 * A crease (the middle line y = 1 of the square) is a sharp curve: it stays
 * on its straight line. */
static void test_flags_and_creases(void **state)
{
    (void)state;
    mesh sq, o;
    mesh_init(&sq);
    assert_int_equal(mesh_gen_trisquare(&sq, 2, NULL), KIRI_OK);
    /* vertices (0,0)=0 and (1,0)=1 fixed; vertex (2,0)=2 selected */
    sq.vflags[0] |= MESH_VF_FIXED;
    sq.vflags[1] |= MESH_VF_FIXED | MESH_VF_HANDLE;
    sq.vflags[2] |= MESH_VF_SELECTED;
    uint32_t c1 = find_edge(&sq, 3, 4), c2 = find_edge(&sq, 4, 5), cut = find_edge(&sq, 1, 2);
    assert_true(c1 != MESH_NONE && c2 != MESH_NONE && cut != MESH_NONE);
    sq.eflags[c1] |= MESH_EF_CREASE;
    sq.eflags[c2] |= MESH_EF_CREASE;
    sq.eflags[cut] |= MESH_EF_CUT;
    sq.fflags[5] = 1u << 3;
    for (int l = 1; l <= 3; l++) {
        subdivide(&sq, l, &o);
        assert_int_equal(o.vflags[0], MESH_VF_FIXED);
        assert_int_equal(o.vflags[1], MESH_VF_FIXED | MESH_VF_HANDLE);
        assert_int_equal(o.vflags[2], MESH_VF_SELECTED);
        /* the edge point of 0-1 lies at (1/2, 0), of 1-2 at (3/2, 0), at level 1 */
        double p01[2] = {0.5, 0}, p12[2] = {1.5, 0};
        uint32_t m01 = mesh_nearest_rest_vertex(&o, p01), m12 = mesh_nearest_rest_vertex(&o, p12);
        assert_near_i(o.rest[2 * m01], 0.5, l == 1 ? 1e-12 : 0.05, l); /* later it is smoothed */
        assert_int_equal(o.vflags[m01], MESH_VF_FIXED);
        assert_int_equal(o.vflags[m12], 0);
        size_t ncrease = 0, ncut = 0, nface = 0;
        for (uint32_t e = 0; e < mesh_edge_slots(&o); e++) {
            uint32_t a = o.he_to[2 * e], b = o.he_to[2 * e + 1];
            if (o.eflags[e] & MESH_EF_CREASE) {
                ncrease++;
                assert_false(mesh_edge_is_boundary(&o, e));
                assert_near_i(o.rest[2 * a + 1], 1.0, 1e-12, e);
                assert_near_i(o.rest[2 * b + 1], 1.0, 1e-12, e);
                assert_near_i(o.x[3 * a + 1], 1.0, 1e-12, e);
            }
            if (o.eflags[e] & MESH_EF_CUT) {
                ncut++;
                assert_true(mesh_edge_is_boundary(&o, e));
                /* along the bottom from (1,0) to the rounded corner at (2,0) */
                assert_true(o.rest[2 * a + 1] < 0.2 && o.rest[2 * b + 1] < 0.2);
                assert_true(o.rest[2 * a] >= 1 - 1e-12 && o.rest[2 * b] >= 1 - 1e-12);
            }
        }
        for (uint32_t f = 0; f < o.nf; f++) {
            if (o.fflags[f] != (1u << 3))
                continue;
            nface++;
            /* face 5 is a half of cell [0,1] x [1,2]: its children stay near it */
            double c[2] = {0, 0};
            MESH_FOR_FACE_HE(&o, f, h)
            {
                c[0] += o.rest[2 * o.he_to[h]] / 3;
                c[1] += o.rest[2 * o.he_to[h] + 1] / 3;
            }
            assert_true(c[0] > -0.2 && c[0] < 1.2 && c[1] > 0.8 && c[1] < 2.2);
        }
        assert_int_equal(ncrease, 2u << l);
        assert_int_equal(ncut, 1u << l);
        assert_int_equal(nface, (size_t)1 << (2 * l));
        /* the crease's ends on the boundary are where a crease meets the
         * border: they stay put */
        assert_near_i(o.rest[6], 0.0, 1e-15, l);
        assert_near_i(o.rest[7], 1.0, 1e-15, l);
        mesh_free(&o);
    }
    mesh_free(&sq);
}

/* Quads are fan-triangulated: quad 2 2 has 4 faces, 12 edges, 4 diagonals. */
static void test_quads(void **state)
{
    (void)state;
    mesh q, o;
    mesh_init(&q);
    assert_int_equal(fixture_quad_grid(&q, 2, 2), KIRI_OK);
    subdivide(&q, 1, &o);
    check_counts(&o, 9 + 16, 2 * 16 + 3 * 8, 32);
    assert_int_equal(mesh_count_boundary_loops(&o), 1);
    mesh_free(&o);
    subdivide(&q, 0, &o); /* level 0 keeps the quads */
    assert_int_equal(mesh_n_faces(&o), 4);
    assert_int_equal(mesh_face_degree(&o, 0), 4);
    mesh_free(&o);
    mesh_free(&q);
}

/* A hinged sheet: every hinge keeps its two fans and its place; the sheet
 * stays one piece with the same holes. */
static void test_hinged(void **state)
{
    (void)state;
    mesh hq, o;
    mesh_init(&hq);
    assert_int_equal(mesh_gen_hinged_quad(&hq, 3, 3, NULL), KIRI_OK);
    size_t loops = mesh_count_boundary_loops(&hq), hinges = 0;
    for (uint32_t v = 0; v < hq.nv; v++)
        hinges += mesh_vertex_fans(&hq, v) >= 2;
    assert_int_equal(hinges, 12);
    for (int l = 1; l <= 2; l++) {
        subdivide(&hq, l, &o);
        if (l == 1)
            check_counts(&o, 24 + 36 + 9, 2 * 45 + 3 * 18, 72);
        assert_int_equal(mesh_count_components(&o), 1);
        assert_int_equal(mesh_count_boundary_loops(&o), loops);
        size_t h2 = 0;
        for (uint32_t v = 0; v < o.nv; v++)
            if (mesh_vertex_fans(&o, v) >= 2) {
                h2++;
                assert_true(v < hq.nv);
                assert_int_equal(mesh_vertex_fans(&o, v), mesh_vertex_fans(&hq, v));
                assert_true(o.rest[2 * v] == hq.rest[2 * v] && o.rest[2 * v + 1] == hq.rest[2 * v + 1]);
                assert_true(o.x[3 * v] == hq.x[3 * v] && o.x[3 * v + 1] == hq.x[3 * v + 1]);
            }
        assert_int_equal(h2, hinges);
        mesh_free(&o);
    }
    mesh_free(&hq);
}

/* Negative levels and too many faces: KIRI_ERR_RANGE, nothing allocated. */
static void test_limits(void **state)
{
    (void)state;
    mesh sq, o;
    kiri_error err;
    mesh_init(&sq);
    mesh_init(&o);
    assert_int_equal(mesh_gen_trisquare(&sq, 2, NULL), KIRI_OK);
    long before = kiri_alloc_count();
    assert_int_equal(mesh_subdivide_loop(&sq, -1, &o, &err), KIRI_ERR_RANGE);
    assert_int_equal(err.status, KIRI_ERR_RANGE);
    /* 8 triangles x 4^11 = 33.5 million faces */
    assert_int_equal(mesh_subdivide_loop(&sq, 11, &o, &err), KIRI_ERR_RANGE);
    assert_non_null(strstr(err.message, "more than 20000000 faces"));
    assert_int_equal(mesh_subdivide_loop(&sq, 1000000, &o, &err), KIRI_ERR_RANGE);
    assert_int_equal(kiri_alloc_count(), before);
    assert_int_equal(o.nv + o.nh + o.nf, 0);
    assert_null(o.x);
    assert_int_equal(mesh_subdivide_loop(NULL, 1, &o, &err), KIRI_ERR_INVALID);
    /* a non-empty out is refused and left alone */
    assert_int_equal(mesh_subdivide_loop(&sq, 1, &sq, &err), KIRI_ERR_INVALID);
    assert_int_equal(mesh_n_faces(&sq), 8);
    mesh_free(&sq);
}

/* Every allocation failing in turn: KIRI_ERR_NOMEM, out empty, no leak. */
static void test_nomem(void **state)
{
    (void)state;
    mesh sq, o;
    kiri_error err;
    mesh_init(&sq);
    assert_int_equal(mesh_gen_trisquare(&sq, 2, NULL), KIRI_OK);
    for (int levels = 0; levels <= 2; levels++) {
        int done = 0;
        for (long n = 0; n < 200 && !done; n++) {
            mesh_init(&o);
            kiri_alloc_fail_after(n);
            int rc = mesh_subdivide_loop(&sq, levels, &o, &err);
            kiri_alloc_fail_after(-1);
            if (rc == KIRI_OK) {
                check_valid(&o);
                done = 1;
            } else {
                assert_int_equal(rc, KIRI_ERR_NOMEM);
                assert_int_equal(o.nv + o.nh + o.nf, 0);
            }
            mesh_free(&o);
        }
        assert_true(done);
    }
    mesh_free(&sq);
}

/* Level 0 is a compact copy, and deleted slots in the input are skipped: a
 * cut and un-cut square (one deleted edge slot) subdivides like a fresh one. */
static void test_copy_and_holes(void **state)
{
    (void)state;
    mesh sq;
    mesh_init(&sq);
    assert_int_equal(mesh_gen_trisquare(&sq, 2, NULL), KIRI_OK);
    uint32_t e = find_edge(&sq, 1, 4), e2;
    assert_true(e != MESH_NONE);
    assert_int_equal(mesh_cut_edge(&sq, e, &e2, NULL), KIRI_OK);
    assert_int_equal(mesh_merge_edges(&sq, 2 * e + 1, 2 * e2, NULL, NULL), KIRI_OK);
    kiri_error err;
    assert_int_equal(mesh_validate(&sq, &err), KIRI_OK);
    assert_false(mesh_is_compact(&sq));
    mesh fresh, a, b;
    mesh_init(&fresh);
    assert_int_equal(mesh_gen_trisquare(&fresh, 2, NULL), KIRI_OK);
    for (int l = 0; l <= 2; l++) {
        subdivide(&sq, l, &a);
        subdivide(&fresh, l, &b);
        assert_int_equal(mesh_n_vertices(&a), mesh_n_vertices(&b));
        assert_int_equal(mesh_n_edges(&a), mesh_n_edges(&b));
        assert_int_equal(mesh_n_faces(&a), mesh_n_faces(&b));
        assert_int_equal(a.nh, 2 * mesh_n_edges(&a));
        for (size_t v = 0; v < a.nv; v++) {
            assert_close_at(v, a.rest[2 * v], b.rest[2 * v], 1e-12);
            assert_close_at(v, a.rest[2 * v + 1], b.rest[2 * v + 1], 1e-12);
            assert_close_at(v, a.x[3 * v + 2], b.x[3 * v + 2], 1e-12);
        }
        for (uint32_t f = 0; f < a.nf; f++)
            assert_near_i(mesh_face_rest_area(&a, f), mesh_face_rest_area(&b, f), 1e-12, f);
        mesh_free(&a);
        mesh_free(&b);
    }
    mesh_free(&fresh);
    mesh_free(&sq);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_counts),       cmocka_unit_test(test_rounds_square),
        cmocka_unit_test(test_flat_stays_flat), cmocka_unit_test(test_tube_radius),
        cmocka_unit_test(test_flags_and_creases), cmocka_unit_test(test_quads),
        cmocka_unit_test(test_hinged),       cmocka_unit_test(test_limits),
        cmocka_unit_test(test_nomem),        cmocka_unit_test(test_copy_and_holes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
