/* test_mesh.c - the halfedge core: building, hinges, queries, compaction,
 * validation of broken invariants and failure injection. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/alloc.h"
#include "mesh/mesh.h"
#include "mesh/mesh_edit.h"
#include "mesh/mesh_gen.h"
#include "mesh/mesh_obj.h"

#include <math.h>
#include <string.h>

/* cmocka 1.1's assert_float_equal compares in float; compare doubles, and
 * say the values and the tolerance on failure. */
#define assert_near(a, b, tol) check_near((double)(a), (double)(b), (double)(tol), __FILE__, __LINE__)
static void check_near(double a, double b, double tol, const char *file, int line)
{
    if (!(fabs(a - b) <= tol)) {
        print_error("%.17g and %.17g differ by %g, over the tolerance %g\n", a, b, fabs(a - b), tol);
        _fail(file, line);
    }
}

/* Build from a flat list of faces of equal degree. */
static int build(mesh *m, size_t nv, const double *x, size_t nf, size_t deg, const uint32_t *fv,
                 kiri_error *err)
{
    size_t start[64];
    assert_true(nf < 64);
    for (size_t i = 0; i <= nf; i++)
        start[i] = i * deg;
    mesh_init(m);
    return mesh_build(m, nv, x, NULL, nf, start, fv, err);
}

/* A 2x2 grid of unit quads: 9 vertices (i, j) at index 3j + i. */
static const uint32_t grid_2x2_faces[] = {0, 1, 4, 3, 1, 2, 5, 4, 3, 4, 7, 6, 4, 5, 8, 7};
static void grid_2x2(double x[27])
{
    for (int j = 0; j < 3; j++)
        for (int i = 0; i < 3; i++) {
            x[3 * (3 * j + i)] = i;
            x[3 * (3 * j + i) + 1] = j;
            x[3 * (3 * j + i) + 2] = 0;
        }
}

static void assert_valid(const mesh *m)
{
    kiri_error err = {0};
    int rc = mesh_validate(m, &err);
    if (rc)
        fail_msg("mesh_validate: %s", err.message);
}

static void test_single_triangle(void **state)
{
    (void)state;
    const double x[] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const uint32_t f[] = {0, 1, 2};
    mesh m;
    assert_int_equal(build(&m, 3, x, 1, 3, f, NULL), KIRI_OK);
    assert_valid(&m);
    assert_int_equal(mesh_n_vertices(&m), 3);
    assert_int_equal(mesh_n_edges(&m), 3);
    assert_int_equal(mesh_n_faces(&m), 1);
    assert_int_equal(mesh_euler(&m), 1);
    assert_int_equal(mesh_count_boundary_loops(&m), 1);
    assert_int_equal(mesh_count_components(&m), 1);
    assert_near(mesh_face_area(&m, 0), 0.5, 1e-15);
    assert_near(mesh_face_rest_area(&m, 0), 0.5, 1e-15);
    for (uint32_t v = 0; v < 3; v++) {
        assert_true(mesh_vertex_is_boundary(&m, v));
        assert_int_equal(mesh_vertex_valence(&m, v), 2);
        assert_int_equal(mesh_vertex_fans(&m, v), 1);
    }
    mesh_free(&m);
}

/* A 2x2 grid of quads: 9 vertices, 12 edges, 4 faces; the centre is interior. */
static void test_quad_grid(void **state)
{
    (void)state;
    double x[27];
    grid_2x2(x);
    const uint32_t *f = grid_2x2_faces;
    mesh m;
    assert_int_equal(build(&m, 9, x, 4, 4, f, NULL), KIRI_OK);
    assert_valid(&m);
    assert_int_equal(mesh_n_edges(&m), 12);
    assert_int_equal(mesh_euler(&m), 1);
    assert_false(mesh_vertex_is_boundary(&m, 4));
    assert_int_equal(mesh_vertex_valence(&m, 4), 4);
    assert_int_equal(mesh_face_degree(&m, 2), 4);
    assert_near(mesh_total_area(&m), 4.0, 1e-14);
    assert_near(mesh_mean_edge_rest_length(&m), 1.0, 1e-14);
    size_t nb = 0;
    for (uint32_t e = 0; e < mesh_n_edges(&m); e++)
        nb += mesh_edge_is_boundary(&m, e);
    assert_int_equal(nb, 8);
    mesh_loops l;
    assert_int_equal(mesh_boundary_loops(&m, &l, NULL), KIRI_OK);
    assert_int_equal(l.count, 1);
    assert_int_equal(l.start[1], 8);
    mesh_loops_free(&l);
    double lo[3], hi[3];
    mesh_bbox(&m, lo, hi);
    assert_near(lo[0], 0, 0);
    assert_near(hi[0], 2, 0);
    assert_near(hi[1], 2, 0);
    const double p[3] = {1.1, 0.9, 0.3};
    assert_int_equal(mesh_nearest_vertex(&m, p), 4);
    const double q[2] = {1.9, 2.2};
    assert_int_equal(mesh_nearest_rest_vertex(&m, q), 8);
    mesh_free(&m);
}

/* Two triangles sharing only vertex 2 (a hinge), and three fans at one vertex. */
static void test_hinge_vertices(void **state)
{
    (void)state;
    const double x[] = {-1, -1, 0, 0, -1, 0, 0, 0, 0, 1, 0, 0, 1, 1, 0, -1, 1, 0, -2, 0, 0};
    const uint32_t bow[] = {0, 1, 2, 2, 3, 4};
    mesh m;
    assert_int_equal(build(&m, 5, x, 2, 3, bow, NULL), KIRI_OK);
    assert_valid(&m);
    assert_int_equal(mesh_n_edges(&m), 6);
    assert_int_equal(mesh_vertex_fans(&m, 2), 2);
    assert_int_equal(mesh_vertex_valence(&m, 2), 4);
    assert_int_equal(mesh_count_components(&m), 1);
    assert_int_equal(mesh_count_boundary_loops(&m), 1);
    mesh_free(&m);

    const uint32_t three[] = {0, 1, 2, 2, 3, 4, 2, 5, 6};
    assert_int_equal(build(&m, 7, x, 3, 3, three, NULL), KIRI_OK);
    assert_valid(&m);
    assert_int_equal(mesh_vertex_fans(&m, 2), 3);
    assert_int_equal(mesh_vertex_valence(&m, 2), 6);
    assert_int_equal(mesh_count_boundary_loops(&m), 1);
    assert_int_equal(mesh_euler(&m), 7 - 9 + 3);
    mesh_free(&m);
}

static void test_closed_and_annulus(void **state)
{
    (void)state;
    const double t[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    const uint32_t tet[] = {0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2};
    mesh m;
    assert_int_equal(build(&m, 4, t, 4, 3, tet, NULL), KIRI_OK);
    assert_valid(&m);
    assert_int_equal(mesh_euler(&m), 2);
    assert_int_equal(mesh_count_boundary_loops(&m), 0);
    mesh_free(&m);

    /* A square ring of 8 quads around a hole: two boundary loops. */
    double x[48];
    const int ring[8][2] = {{0, 0}, {1, 0}, {2, 0}, {2, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}};
    for (int i = 0; i < 8; i++) {
        x[3 * i] = ring[i][0] * 1.5 - 1.5;
        x[3 * i + 1] = ring[i][1] * 1.5 - 1.5;
        x[3 * i + 2] = 0;
        x[3 * (8 + i)] = (ring[i][0] - 1) * 0.5;
        x[3 * (8 + i) + 1] = (ring[i][1] - 1) * 0.5;
        x[3 * (8 + i) + 2] = 0;
    }
    uint32_t f[32];
    for (uint32_t i = 0; i < 8; i++) {
        uint32_t j = (i + 1) % 8;
        f[4 * i] = i;
        f[4 * i + 1] = j;
        f[4 * i + 2] = 8 + j;
        f[4 * i + 3] = 8 + i;
    }
    assert_int_equal(build(&m, 16, x, 8, 4, f, NULL), KIRI_OK);
    assert_valid(&m);
    assert_int_equal(mesh_euler(&m), 0);
    assert_int_equal(mesh_count_boundary_loops(&m), 2);
    mesh_free(&m);
}

static void expect_error(size_t nv, const double *x, size_t nf, size_t deg, const uint32_t *fv,
                         int status, const char *text)
{
    kiri_error err = {0};
    mesh m;
    assert_int_equal(build(&m, nv, x, nf, deg, fv, &err), status);
    if (!strstr(err.message, text))
        fail_msg("expected '%s' in '%s'", text, err.message);
    assert_int_equal(m.nv, 0);
    assert_int_equal(m.nf, 0);
    assert_null(m.x);
}

static void test_build_rejects(void **state)
{
    (void)state;
    const double x[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 0, -1, 0};
    const uint32_t nonmanifold[] = {0, 1, 2, 1, 0, 3, 0, 1, 4};
    expect_error(5, x, 3, 3, nonmanifold, KIRI_ERR_TOPOLOGY, "non-manifold edge");
    const uint32_t flipped[] = {0, 1, 2, 0, 1, 3};
    expect_error(4, x, 2, 3, flipped, KIRI_ERR_TOPOLOGY, "inconsistent orientation");
    const uint32_t range[] = {0, 1, 7};
    expect_error(3, x, 1, 3, range, KIRI_ERR_TOPOLOGY, "out of range");
    const uint32_t twice[] = {0, 1, 1};
    expect_error(3, x, 1, 3, twice, KIRI_ERR_TOPOLOGY, "twice");
    const uint32_t two[] = {0, 1};
    expect_error(3, x, 1, 2, two, KIRI_ERR_TOPOLOGY, "fewer than 3");
    const double bad[] = {0, 0, 0, NAN, 0, 0, 0, 1, 0};
    const uint32_t tri[] = {0, 1, 2};
    expect_error(3, bad, 1, 3, tri, KIRI_ERR_NUMERIC, "vertex 1");
    /* Two tetrahedra sharing one vertex: two closed fans cannot be linked. */
    const double t[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, -1, 0, 0, 0, -1, 0, 0, 0, -1};
    const uint32_t tets[] = {0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2,
                             0, 4, 5, 0, 6, 4, 4, 6, 5, 0, 5, 6};
    expect_error(7, t, 8, 3, tets, KIRI_ERR_TOPOLOGY, "separate closed fans");
}

static void test_validate_names_invariant(void **state)
{
    (void)state;
    const double x[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    const uint32_t f[] = {0, 1, 2, 0, 2, 3};
    mesh m;
    kiri_error err = {0};
    assert_int_equal(build(&m, 4, x, 2, 3, f, NULL), KIRI_OK);
    assert_valid(&m);

    uint32_t save = m.he_next[0];
    m.he_next[0] = m.he_prev[0];
    assert_int_equal(mesh_validate(&m, &err), KIRI_ERR_TOPOLOGY);
    assert_non_null(strstr(err.message, "next/prev"));
    m.he_next[0] = save;
    assert_valid(&m);

    /* Point a boundary vertex at an interior halfedge. */
    uint32_t v = 0, hv = m.vhe[0], interior = MESH_NONE;
    MESH_FOR_VERTEX_OUT(&m, v, h)
    if (m.he_face[h] != MESH_NONE)
        interior = h;
    m.vhe[0] = interior;
    assert_int_equal(mesh_validate(&m, &err), KIRI_ERR_TOPOLOGY);
    assert_non_null(strstr(err.message, "boundary"));
    m.vhe[0] = hv;

    m.he_to[3] = 99;
    assert_int_equal(mesh_validate(&m, &err), KIRI_ERR_TOPOLOGY);
    assert_non_null(strstr(err.message, "dangling"));
    mesh_free(&m);
}

static void test_compact_and_copy(void **state)
{
    (void)state;
    /* Two separate triangles; delete the first entirely. */
    const double x[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 0, 0, 6, 0, 0, 5, 1, 0};
    const uint32_t f[] = {0, 1, 2, 3, 4, 5};
    mesh m, c;
    assert_int_equal(build(&m, 6, x, 2, 3, f, NULL), KIRI_OK);
    assert_int_equal(mesh_count_components(&m), 2);
    uint32_t comp[6];
    assert_int_equal(mesh_components(&m, comp), 2);
    assert_int_equal(comp[0], comp[2]);
    assert_int_not_equal(comp[0], comp[4]);
    mesh_init(&c);
    assert_int_equal(mesh_copy(&c, &m, NULL), KIRI_OK);
    assert_valid(&c);
    for (uint32_t v = 0; v < 3; v++)
        mesh_delete_vertex(&m, v);
    for (uint32_t e = 0; e < 6; e++)
        if (m.he_to[2 * e] < 3)
            mesh_delete_edge(&m, e);
    mesh_delete_face(&m, 0);
    assert_valid(&m);
    assert_false(mesh_is_compact(&m));
    mesh_remap map;
    assert_int_equal(mesh_compact(&m, &map, NULL), KIRI_OK);
    assert_true(mesh_is_compact(&m));
    assert_valid(&m);
    assert_int_equal(m.nv, 3);
    assert_int_equal(map.vmap[0], MESH_NONE);
    assert_int_equal(map.vmap[3], 0);
    assert_int_equal(map.fmap[1], 0);
    assert_near(m.x[0], 5.0, 0);
    assert_near(mesh_face_area(&m, 0), 0.5, 1e-15);
    mesh_remap_free(&map);
    mesh_free(&m);
    assert_int_equal(mesh_n_faces(&c), 2);
    mesh_free(&c);
}

static void test_add_elements(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    const double p[3] = {1, 2, 3};
    for (int i = 0; i < 100; i++)
        assert_int_equal(mesh_add_vertex(&m, p, NULL), (uint32_t)i);
    assert_near(m.rest[2 * 99 + 1], 2.0, 0);
    assert_int_equal(mesh_add_edge(&m), 0);
    assert_int_equal(mesh_add_edge(&m), 2);
    assert_int_equal(mesh_add_face(&m), 0);
    assert_int_equal(mesh_n_edges(&m), 2);
    kiri_alloc_fail_after(0);
    size_t cap = m.cap_v;
    uint32_t r = MESH_NONE;
    while (m.nv < cap)
        mesh_add_vertex(&m, p, NULL);
    kiri_alloc_fail_after(0);
    r = mesh_add_vertex(&m, p, NULL);
    kiri_alloc_fail_after(-1);
    assert_int_equal(r, MESH_NONE);
    assert_int_equal(m.nv, cap);
    mesh_free(&m);
}

static void test_build_out_of_memory(void **state)
{
    (void)state;
    double x[27];
    grid_2x2(x);
    const uint32_t *f = grid_2x2_faces;
    int ok = 0;
    for (long k = 0; k < 200 && !ok; k++) {
        mesh m;
        kiri_error err = {0};
        kiri_alloc_fail_after(k);
        int rc = build(&m, 9, x, 4, 4, f, &err);
        kiri_alloc_fail_after(-1);
        if (rc == KIRI_OK) {
            assert_valid(&m);
            ok = 1;
        } else {
            assert_int_equal(rc, KIRI_ERR_NOMEM);
            assert_null(m.x);
        }
        mesh_free(&m);
    }
    assert_true(ok);
}

/* A record filled by an earlier failure, to hand to a call that succeeds. */
static void stale_error(kiri_error *err)
{
    kiri_error_set(err, KIRI_ERR_TOPOLOGY, "old.obj", 7, 3, "an earlier failure");
}

/* The error contract (base/error.h): a public function clears err on entry,
 * so a reused record that held a failure reads KIRI_OK after a success. */
static void test_error_cleared_on_success(void **state)
{
    (void)state;
    double x[27];
    grid_2x2(x);
    mesh m, c;
    kiri_error err;
    stale_error(&err);
    assert_int_equal(build(&m, 9, x, 4, 4, grid_2x2_faces, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    assert_string_equal(err.message, "");
    assert_string_equal(err.file, "");

    stale_error(&err);
    assert_int_equal(mesh_validate(&m, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);

    mesh_init(&c);
    stale_error(&err);
    assert_int_equal(mesh_copy(&c, &m, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);

    mesh_loops l;
    stale_error(&err);
    assert_int_equal(mesh_boundary_loops(&m, &l, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    mesh_loops_free(&l);

    stale_error(&err);
    assert_int_equal(mesh_compact(&c, NULL, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);

    stale_error(&err);
    uint32_t out[8];
    size_t n = 0;
    MESH_FOR_VERTEX_OUT(&m, 4, h)
    {
        assert_true(n < 8);
        out[n++] = h;
    }
    assert_int_equal(mesh_relink_vertex(&m, 4, out, n, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    mesh_free(&c);

    /* the edits, the generators and the OBJ reader keep the same contract */
    stale_error(&err);
    assert_int_equal(mesh_split_edge(&m, 0, 0.5, NULL, NULL, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    uint32_t e4 = mesh_he_edge(m.vhe[4]);
    stale_error(&err);
    assert_int_equal(mesh_cut_along(&m, &e4, 1, NULL, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    mesh_free(&m);

    mesh_init(&m);
    stale_error(&err);
    assert_int_equal(mesh_gen_quad(&m, 2, 2, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    mesh_free(&m);

    static const char obj[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    mesh_init(&m);
    stale_error(&err);
    assert_int_equal(mesh_obj_read_memory(obj, sizeof obj - 1, "t.obj", &m, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    assert_string_equal(err.file, "");
    mesh_free(&m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_error_cleared_on_success),
        cmocka_unit_test(test_single_triangle),   cmocka_unit_test(test_quad_grid),
        cmocka_unit_test(test_hinge_vertices),    cmocka_unit_test(test_closed_and_annulus),
        cmocka_unit_test(test_build_rejects),     cmocka_unit_test(test_validate_names_invariant),
        cmocka_unit_test(test_compact_and_copy),  cmocka_unit_test(test_add_elements),
        cmocka_unit_test(test_build_out_of_memory),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
