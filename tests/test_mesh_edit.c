/* test_mesh_edit.c - splitting, cutting, merging, combining and gluing: exact
 * counts on hand-built meshes, random cuts on every generator, failure injection. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/alloc.h"
#include "fixtures.h"
#include "mesh/mesh.h"
#include "mesh/mesh_edit.h"
#include "mesh/mesh_gen.h"

#include <math.h>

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
#include <stdlib.h>
#include <string.h>

/* ---- helpers ------------------------------------------------------------- */

static void assert_valid(const mesh *m)
{
    kiri_error err = {0};
    if (mesh_validate(m, &err))
        fail_msg("mesh_validate: %s", err.message);
}

static void expect_counts(const mesh *m, size_t v, size_t e, size_t f, size_t b, size_t c)
{
    assert_valid(m);
    assert_int_equal(mesh_n_vertices(m), v);
    assert_int_equal(mesh_n_edges(m), e);
    assert_int_equal(mesh_n_faces(m), f);
    assert_int_equal(mesh_count_boundary_loops(m), b);
    assert_int_equal(mesh_count_components(m), c);
}

/* The cut-sheet Euler-Poincare relation: V - E + F = 2C - B. */
static void assert_euler(const mesh *m)
{
    long c = (long)mesh_count_components(m), b = (long)mesh_count_boundary_loops(m);
    assert_int_equal(mesh_euler(m), 2 * c - b);
}

/* Byte-for-byte equality of the contents (not the capacities). */
static void assert_same(const mesh *a, const mesh *b)
{
    assert_int_equal(a->nv, b->nv);
    assert_int_equal(a->nh, b->nh);
    assert_int_equal(a->nf, b->nf);
    assert_int_equal(a->live_v, b->live_v);
    assert_int_equal(a->live_e, b->live_e);
    assert_int_equal(a->live_f, b->live_f);
    assert_memory_equal(a->x, b->x, 3 * a->nv * sizeof(double));
    assert_memory_equal(a->rest, b->rest, 2 * a->nv * sizeof(double));
    assert_memory_equal(a->vflags, b->vflags, a->nv * sizeof(uint32_t));
    assert_memory_equal(a->vhe, b->vhe, a->nv * sizeof(uint32_t));
    assert_memory_equal(a->he_next, b->he_next, a->nh * sizeof(uint32_t));
    assert_memory_equal(a->he_prev, b->he_prev, a->nh * sizeof(uint32_t));
    assert_memory_equal(a->he_to, b->he_to, a->nh * sizeof(uint32_t));
    assert_memory_equal(a->he_face, b->he_face, a->nh * sizeof(uint32_t));
    assert_memory_equal(a->eflags, b->eflags, a->nh / 2 * sizeof(uint32_t));
    assert_memory_equal(a->fhe, b->fhe, a->nf * sizeof(uint32_t));
    assert_memory_equal(a->fflags, b->fflags, a->nf * sizeof(uint32_t));
}

static void copy_of(mesh *dst, const mesh *src)
{
    mesh_init(dst);
    assert_int_equal(mesh_copy(dst, src, NULL), KIRI_OK);
}

/* Every face's corner positions (3D and rest), in loop order from fhe. */
typedef struct corners {
    size_t nf;
    size_t *start;
    double *p; /* 5 numbers per corner: x y z rx ry */
} corners;

static void corners_record(const mesh *m, corners *c)
{
    size_t n = 0;
    for (size_t f = 0; f < m->nf; f++)
        if (!mesh_face_deleted(m, (uint32_t)f))
            n += mesh_face_degree(m, (uint32_t)f);
    c->nf = m->nf;
    c->start = calloc(m->nf + 1, sizeof *c->start);
    c->p = calloc(5 * n + 1, sizeof *c->p);
    assert_non_null(c->start);
    assert_non_null(c->p);
    size_t k = 0;
    for (size_t f = 0; f < m->nf; f++) {
        c->start[f] = k;
        if (mesh_face_deleted(m, (uint32_t)f))
            continue;
        MESH_FOR_FACE_HE(m, (uint32_t)f, h)
        {
            uint32_t v = m->he_to[h];
            memcpy(c->p + 5 * k, m->x + 3 * (size_t)v, 3 * sizeof(double));
            memcpy(c->p + 5 * k + 3, m->rest + 2 * (size_t)v, 2 * sizeof(double));
            k++;
        }
    }
    c->start[m->nf] = k;
}

static void corners_check(const mesh *m, const corners *c)
{
    assert_int_equal(m->nf, c->nf);
    for (size_t f = 0; f < m->nf; f++) {
        if (mesh_face_deleted(m, (uint32_t)f))
            continue;
        size_t k = c->start[f];
        MESH_FOR_FACE_HE(m, (uint32_t)f, h)
        {
            uint32_t v = m->he_to[h];
            assert_true(k < c->start[f + 1]);
            assert_memory_equal(c->p + 5 * k, m->x + 3 * (size_t)v, 3 * sizeof(double));
            assert_memory_equal(c->p + 5 * k + 3, m->rest + 2 * (size_t)v, 2 * sizeof(double));
            k++;
        }
        assert_int_equal(k, c->start[f + 1]);
    }
}

static void corners_free(corners *c)
{
    free(c->start);
    free(c->p);
}

/* The edge joining a and b, or MESH_NONE. */
static uint32_t find_edge(const mesh *m, uint32_t a, uint32_t b)
{
    MESH_FOR_VERTEX_OUT(m, a, h)
    {
        if (m->he_to[h] == b)
            return h >> 1;
    }
    return MESH_NONE;
}

/* Grid vertex (i,j) of an nx-wide quad grid. */
static uint32_t gv(int nx, int i, int j) { return (uint32_t)(j * (nx + 1) + i); }

/* Edges of a polyline of grid points (i0 j0 i1 j1 ...) on an nx-wide grid. */
static size_t grid_path(const mesh *m, int nx, const int *ij, size_t npts, uint32_t *edges)
{
    for (size_t k = 0; k + 1 < npts; k++) {
        uint32_t e = find_edge(m, gv(nx, ij[2 * k], ij[2 * k + 1]),
                               gv(nx, ij[2 * k + 2], ij[2 * k + 3]));
        assert_int_not_equal(e, MESH_NONE);
        edges[k] = e;
    }
    return npts - 1;
}

/* Cut and check what a cut must never change: faces, their corner
 * positions, the areas; and that the origin map points at same-place
 * vertices. */
static void cut_checked(mesh *m, const uint32_t *edges, size_t n, mesh_cut_result *res)
{
    corners c;
    corners_record(m, &c);
    double area = mesh_total_area(m), rarea = mesh_total_rest_area(m);
    size_t nf = mesh_n_faces(m), nv0 = m->nv;
    kiri_error err = {0};
    int rc = mesh_cut_along(m, edges, n, res, &err);
    if (rc)
        fail_msg("cut_along: %s", err.message);
    assert_valid(m);
    assert_int_equal(mesh_n_faces(m), nf);
    assert_near(mesh_total_area(m), area, 1e-9 * (1 + area));
    assert_near(mesh_total_rest_area(m), rarea, 1e-9 * (1 + fabs(rarea)));
    corners_check(m, &c);
    corners_free(&c);
    assert_int_equal(res->n_origin, m->nv);
    assert_int_equal(res->first_new, nv0);
    assert_int_equal(res->first_new + res->n_new, m->nv);
    for (size_t v = 0; v < m->nv; v++) {
        uint32_t o = res->origin[v];
        if (v < nv0)
            assert_int_equal(o, v);
        else
            assert_true(o < nv0);
        assert_memory_equal(m->x + 3 * v, m->x + 3 * (size_t)o, 3 * sizeof(double));
        assert_memory_equal(m->rest + 2 * v, m->rest + 2 * (size_t)o, 2 * sizeof(double));
    }
    for (size_t i = 0; i < res->n_cut; i++) {
        /* every vertex a cut touched has been opened: one fan each */
        for (uint32_t k = 0; k < 2; k++) {
            assert_int_equal(mesh_vertex_fans(m, m->he_to[2 * res->cut[i] + k]), 1);
            assert_int_equal(mesh_vertex_fans(m, m->he_to[2 * res->twin[i] + k]), 1);
        }
        assert_true(mesh_edge_is_boundary(m, res->cut[i]));
        assert_true(mesh_edge_is_boundary(m, res->twin[i]));
        assert_true(m->eflags[res->cut[i]] & MESH_EF_CUT);
        assert_true(m->eflags[res->twin[i]] & MESH_EF_CUT);
    }
}

/* Undo a cut: stitch every new vertex back onto its origin, then merge each
 * cut edge with its twin. */
static void uncut(mesh *m, const mesh_cut_result *res)
{
    kiri_error err = {0};
    for (size_t w = res->first_new; w < res->first_new + res->n_new; w++)
        if (mesh_merge_vertices(m, res->origin[w], (uint32_t)w, &err))
            fail_msg("merge_vertices %u %zu: %s", res->origin[w], w, err.message);
    assert_valid(m);
    for (size_t i = 0; i < res->n_cut; i++) {
        uint32_t kept = MESH_NONE;
        if (mesh_merge_edges(m, 2 * res->cut[i] + 1, 2 * res->twin[i], &kept, &err))
            fail_msg("merge_edges %u %u: %s", res->cut[i], res->twin[i], err.message);
        assert_int_equal(kept, res->cut[i]);
        assert_false(m->eflags[kept] & MESH_EF_CUT);
    }
    assert_valid(m);
}

static void grid(mesh *m, int nx, int ny)
{
    mesh_init(m);
    assert_int_equal(fixture_quad_grid(m, nx, ny), KIRI_OK);
}

/* ---- split edge / split face --------------------------------------------- */

static void test_split_edge(void **state)
{
    (void)state;
    mesh m;
    grid(&m, 2, 1); /* 6 vertices, 7 edges, 2 faces */
    double area = mesh_total_area(&m);
    uint32_t e = find_edge(&m, 1, 4); /* the interior edge x = 1 */
    uint32_t a = m.he_to[2 * e + 1], b = m.he_to[2 * e];
    m.vflags[1] = m.vflags[4] = MESH_VF_FIXED;
    m.eflags[e] = MESH_EF_CREASE;
    uint32_t w = 0, e2 = 0;
    assert_int_equal(mesh_split_edge(&m, e, 0.25, &w, &e2, NULL), KIRI_OK);
    expect_counts(&m, 7, 8, 2, 1, 1);
    assert_int_equal(m.eflags[e], MESH_EF_CREASE); /* both halves stay a crease */
    assert_int_equal(m.eflags[e2], MESH_EF_CREASE);
    assert_int_equal(w, 6);
    assert_int_equal(e2, 7);
    assert_int_equal(m.he_to[2 * e], w);
    assert_int_equal(m.he_to[2 * e2], b);
    assert_int_equal(m.he_to[2 * e2 + 1], w);
    assert_int_equal(m.he_to[2 * e + 1], a);
    for (int k = 0; k < 3; k++)
        assert_within_at(k, m.x[3 * w + k], 0.75 * m.x[3 * a + k] + 0.25 * m.x[3 * b + k], 1e-15);
    assert_near(m.rest[2 * w + 1], 0.75 * m.rest[2 * a + 1] + 0.25 * m.rest[2 * b + 1],
                       1e-15);
    assert_int_equal(m.vflags[w], MESH_VF_FIXED);
    assert_int_equal(mesh_face_degree(&m, 0), 5);
    assert_int_equal(mesh_face_degree(&m, 1), 5);
    assert_false(mesh_vertex_is_boundary(&m, w));
    assert_int_equal(mesh_vertex_valence(&m, w), 2);
    assert_near(mesh_total_area(&m), area, 1e-12);

    /* a boundary edge: the boundary side stays a boundary, one face grows */
    e = find_edge(&m, 0, 1);
    assert_int_equal(mesh_split_edge(&m, e, 0.5, &w, NULL, NULL), KIRI_OK);
    expect_counts(&m, 8, 9, 2, 1, 1);
    assert_true(mesh_vertex_is_boundary(&m, w));
    assert_int_equal(m.vflags[w], 0); /* only vertex 1 was fixed */
    assert_int_equal(mesh_face_degree(&m, 0), 6);
    assert_near(m.x[3 * w], 0.5, 1e-15);
    mesh_loops l;
    assert_int_equal(mesh_boundary_loops(&m, &l, NULL), KIRI_OK);
    assert_int_equal(l.start[1] - l.start[0], 7);
    mesh_loops_free(&l);

    /* t outside [0, 1] */
    mesh s;
    copy_of(&s, &m);
    kiri_error err = {0};
    assert_int_equal(mesh_split_edge(&m, 0, 1.5, NULL, NULL, &err), KIRI_ERR_RANGE);
    assert_non_null(strstr(err.message, "not in [0, 1]"));
    assert_int_equal(mesh_split_edge(&m, 0, NAN, NULL, NULL, NULL), KIRI_ERR_RANGE);
    assert_same(&m, &s);
    mesh_free(&s);
    mesh_free(&m);
}

/* Poking a face: a vertex inside it joined to every corner (map puts a
 * drawn corner that lies inside a face there). */
static void test_poke_face(void **state)
{
    (void)state;
    mesh m, s;
    grid(&m, 1, 1);
    copy_of(&s, &m);
    kiri_error err = {0};
    const double at[2] = {0.25, 0.5}, nan2[2] = {NAN, 0.5};
    assert_int_equal(mesh_poke_face(&m, 1, at, NULL, NULL, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "face 1"));
    assert_int_equal(mesh_poke_face(&m, 0, nan2, NULL, NULL, &err), KIRI_ERR_INVALID);
    assert_int_equal(mesh_poke_face(&m, 0, NULL, NULL, NULL, &err), KIRI_ERR_INVALID);
    assert_same(&m, &s);

    m.fflags[0] = 1u << 4;
    uint32_t fh = m.fhe[0], c[4], k = 0;
    MESH_FOR_FACE_HE(&m, 0, h) { c[k++] = mesh_he_from(&m, h); }
    uint32_t w = MESH_NONE;
    assert_int_equal(mesh_poke_face(&m, 0, at, NULL, &w, &err), KIRI_OK);
    assert_int_equal(w, 4);
    expect_counts(&m, 5, 8, 4, 1, 1);
    assert_int_equal(m.rest[2 * w], 0.25);
    assert_int_equal(m.rest[2 * w + 1], 0.5);
    /* the 3D point interpolated: the unit square lies flat, rest = (x, y) */
    for (int d = 0; d < 3; d++)
        assert_within_at(d, m.x[3 * w + d], d < 2 ? at[d] : 0.0, 1e-15);
    double area = 0;
    for (uint32_t f = 0; f < 4; f++) {
        assert_int_equal(mesh_face_degree(&m, f), 3);
        assert_int_equal(m.fflags[f], 1u << 4);
        area += mesh_face_rest_area(&m, f);
        int has_w = 0;
        MESH_FOR_FACE_HE(&m, f, h) { has_w |= m.he_to[h] == w; }
        assert_true(has_w);
    }
    assert_near(area, 1.0, 1e-15);
    /* face 0 keeps its fhe halfedge; spoke i joins corner i to w */
    assert_int_equal(m.fhe[0], fh);
    assert_int_equal(m.he_face[fh], 0);
    for (uint32_t i = 0; i < 4; i++) {
        assert_int_equal(m.he_to[2 * (4 + i)], w);
        assert_int_equal(m.he_to[2 * (4 + i) + 1], c[i]);
    }
    mesh_free(&m);
    mesh_free(&s);

    /* a given 3D point, an interior face of a 3 x 3 grid */
    grid(&m, 3, 3);
    const double at2[2] = {1.5, 1.25}, x[3] = {7, 8, 9};
    uint32_t f = 4; /* the middle square */
    assert_int_equal(mesh_poke_face(&m, f, at2, x, &w, NULL), KIRI_OK);
    expect_counts(&m, 17, 28, 12, 1, 1);
    assert_memory_equal(&m.x[3 * w], x, sizeof x);
    mesh_free(&m);
}

static void test_split_face(void **state)
{
    (void)state;
    mesh m;
    grid(&m, 1, 1);
    uint32_t e = 0, f = 0;
    mesh s;
    copy_of(&s, &m);
    kiri_error err = {0};
    assert_int_equal(mesh_split_face(&m, 0, 0, 1, NULL, NULL, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "adjacent"));
    assert_int_equal(mesh_split_face(&m, 0, 2, 2, NULL, NULL, &err), KIRI_ERR_INVALID);
    assert_same(&m, &s);

    m.fflags[0] = 1u << 4;
    assert_int_equal(mesh_split_face(&m, 0, 0, 3, &e, &f, NULL), KIRI_OK);
    expect_counts(&m, 4, 5, 2, 1, 1);
    assert_int_equal(m.fflags[f], 1u << 4);
    assert_int_equal(m.eflags[e], 0);
    assert_int_equal(e, 4);
    assert_int_equal(f, 1);
    assert_int_equal(m.he_to[2 * e], 3);
    assert_int_equal(m.he_face[2 * e], 0);
    assert_int_equal(m.he_face[2 * e + 1], 1);
    for (uint32_t g = 0; g < 2; g++) {
        assert_int_equal(mesh_face_degree(&m, g), 3);
        assert_within_at(g, mesh_face_rest_area(&m, g), 0.5, 1e-15);
    }
    /* face 0 keeps corners 3, 2, 0; vertex 1 is only in the new face */
    MESH_FOR_FACE_HE(&m, 0, h) { assert_int_not_equal(m.he_to[h], 1); }
    assert_int_equal(mesh_split_face(&m, 0, 1, 3, NULL, NULL, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "not a corner"));
    mesh_free(&s);
    mesh_free(&m);

    /* what map does: a segment across a square, edge crossing to edge crossing */
    grid(&m, 1, 1);
    uint32_t p = 0, q = 0;
    assert_int_equal(mesh_split_edge(&m, find_edge(&m, 0, 1), 0.5, &p, NULL, NULL), KIRI_OK);
    assert_int_equal(mesh_split_edge(&m, find_edge(&m, 2, 3), 0.5, &q, NULL, NULL), KIRI_OK);
    assert_int_equal(mesh_split_face(&m, 0, p, q, &e, &f, NULL), KIRI_OK);
    expect_counts(&m, 6, 7, 2, 1, 1);
    assert_near(mesh_face_rest_area(&m, 0), 0.5, 1e-15);
    assert_near(mesh_face_rest_area(&m, f), 0.5, 1e-15);
    assert_near(mesh_edge_rest_length(&m, e), 1.0, 1e-15);
    mesh_free(&m);
}

/* ---- cut edge, split vertex ---------------------------------------------- */

static void test_cut_edge_and_split_vertex(void **state)
{
    (void)state;
    mesh m;
    grid(&m, 3, 3); /* 16 vertices, 24 edges, 9 faces */
    uint32_t e = find_edge(&m, gv(3, 1, 1), gv(3, 2, 1)), e2 = 0;
    kiri_error err = {0};
    assert_int_equal(mesh_cut_edge(&m, e, &e2, NULL), KIRI_OK);
    expect_counts(&m, 16, 25, 9, 2, 1); /* a slit: a two-edge hole */
    assert_int_equal(e2, 24);
    assert_true(mesh_edge_is_boundary(&m, e) && mesh_edge_is_boundary(&m, e2));
    assert_true(m.eflags[e] & MESH_EF_CUT);
    assert_true(m.eflags[e2] & MESH_EF_CUT);
    assert_int_equal(mesh_vertex_fans(&m, gv(3, 1, 1)), 1);

    mesh s;
    copy_of(&s, &m);
    assert_int_equal(mesh_cut_edge(&m, e, NULL, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "already a boundary"));
    assert_same(&m, &s);
    mesh_free(&s);

    /* cut from the border vertex (0,1) to (1,1): both ends get a second fan */
    e = find_edge(&m, gv(3, 0, 1), gv(3, 1, 1));
    assert_int_equal(mesh_cut_edge(&m, e, NULL, NULL), KIRI_OK);
    assert_valid(&m);
    assert_int_equal(mesh_vertex_fans(&m, gv(3, 0, 1)), 2);
    assert_int_equal(mesh_vertex_fans(&m, gv(3, 1, 1)), 2);

    uint32_t out[4];
    size_t n = 0;
    copy_of(&s, &m);
    assert_int_equal(mesh_split_vertex(&m, gv(3, 0, 1), out, 1, &n, &err), KIRI_ERR_RANGE);
    assert_same(&m, &s);
    mesh_free(&s);
    assert_int_equal(mesh_split_vertex(&m, gv(3, 0, 1), out, 4, &n, NULL), KIRI_OK);
    assert_int_equal(n, 2);
    assert_int_equal(out[0], gv(3, 0, 1));
    assert_int_equal(out[1], 16);
    assert_memory_equal(m.x + 3 * 16, m.x + 3 * gv(3, 0, 1), 3 * sizeof(double));
    assert_int_equal(mesh_split_vertex(&m, gv(3, 1, 1), out, 4, &n, NULL), KIRI_OK);
    assert_int_equal(n, 2);
    /* one vertex with one fan: nothing to do */
    assert_int_equal(mesh_split_vertex(&m, gv(3, 2, 1), out, 4, &n, NULL), KIRI_OK);
    assert_int_equal(n, 1);
    expect_counts(&m, 18, 26, 9, 1, 1);
    assert_euler(&m);
    for (uint32_t v = 0; v < m.nv; v++)
        assert_int_equal(mesh_vertex_fans(&m, v), 1);
    mesh_free(&m);
}

/* ---- cut along ----------------------------------------------------------- */

/* Cut the grid polyline(s) on a fresh 4x4 grid (25 vertices, 40 edges, 16
 * faces) and check the counts; then undo the cut and check the originals. */
static void grid_case(const int *ij, size_t npts, size_t v, size_t e, size_t b, size_t c,
                      size_t n_new)
{
    mesh m;
    grid(&m, 4, 4);
    uint32_t edges[16];
    size_t n = grid_path(&m, 4, ij, npts, edges);
    mesh_cut_result res;
    mesh_cut_result_init(&res);
    cut_checked(&m, edges, n, &res);
    expect_counts(&m, v, e, 16, b, c);
    assert_euler(&m);
    assert_int_equal(res.n_new, n_new);
    assert_int_equal(res.n_cut, n);
    uncut(&m, &res);
    expect_counts(&m, 25, 40, 16, 1, 1);
    for (uint32_t w = 0; w < m.nv; w++)
        if (!mesh_vertex_deleted(&m, w))
            assert_int_equal(mesh_vertex_fans(&m, w), 1);
    mesh_cut_result_free(&res);
    mesh_free(&m);
}

static void test_cut_slit_inside(void **state)
{
    (void)state;
    const int p[] = {1, 2, 2, 2, 3, 2};
    grid_case(p, 3, 26, 42, 2, 1, 1); /* tips stay single, the middle opens */
    const int q[] = {1, 1, 1, 2};
    grid_case(q, 2, 25, 41, 2, 1, 0); /* one edge: two tips, nothing splits */
}

static void test_cut_to_border(void **state)
{
    (void)state;
    const int p[] = {0, 2, 1, 2, 2, 2};
    grid_case(p, 3, 27, 42, 1, 1, 2);
}

static void test_cut_border_to_border(void **state)
{
    (void)state;
    const int p[] = {0, 2, 1, 2, 2, 2, 3, 2, 4, 2};
    grid_case(p, 5, 30, 44, 2, 2, 5); /* the sheet falls in two */
    const int q[] = {2, 0, 2, 1, 2, 2, 3, 2, 3, 3, 3, 4}; /* a staircase */
    grid_case(q, 6, 31, 45, 2, 2, 6);
}

static void test_cut_loop(void **state)
{
    (void)state;
    const int p[] = {1, 1, 2, 1, 3, 1, 3, 2, 3, 3, 2, 3, 1, 3, 1, 2, 1, 1};
    grid_case(p, 9, 33, 48, 3, 2, 8); /* a hole, and the piece that fell out */

    mesh m;
    grid(&m, 4, 4);
    uint32_t edges[8];
    size_t n = grid_path(&m, 4, p, 9, edges);
    mesh_cut_result res;
    mesh_cut_result_init(&res);
    cut_checked(&m, edges, n, &res);
    uint32_t comp[64];
    assert_int_equal(mesh_components(&m, comp), 2);
    size_t inside = 0;
    for (uint32_t f = 0; f < m.nf; f++)
        inside += comp[m.he_to[m.fhe[f]]] == comp[gv(4, 2, 2)];
    assert_int_equal(inside, 4);
    mesh_cut_result_free(&res);
    mesh_free(&m);
}

static void test_cut_crossings(void **state)
{
    (void)state;
    /* X: two slits crossing at (2,2), the centre opens into four */
    mesh m;
    grid(&m, 4, 4);
    const int h[] = {1, 2, 2, 2, 3, 2}, v[] = {2, 1, 2, 2, 2, 3};
    uint32_t edges[8];
    size_t n = grid_path(&m, 4, h, 3, edges);
    n += grid_path(&m, 4, v, 3, edges + n);
    mesh_cut_result res;
    mesh_cut_result_init(&res);
    m.vflags[gv(4, 2, 2)] = MESH_VF_FIXED | MESH_VF_SELECTED;
    cut_checked(&m, edges, n, &res);
    expect_counts(&m, 28, 44, 16, 2, 1);
    assert_euler(&m);
    assert_int_equal(res.n_new, 3);
    for (size_t w = res.first_new; w < m.nv; w++) {
        assert_int_equal(res.origin[w], gv(4, 2, 2));
        assert_int_equal(m.vflags[w], MESH_VF_FIXED | MESH_VF_SELECTED); /* selections carry */
    }
    uncut(&m, &res);
    expect_counts(&m, 25, 40, 16, 1, 1);
    mesh_cut_result_free(&res);
    mesh_free(&m);

    /* T: the stem ends on the bar */
    grid(&m, 4, 4);
    const int t[] = {2, 2, 2, 3};
    n = grid_path(&m, 4, h, 3, edges);
    n += grid_path(&m, 4, t, 2, edges + n);
    mesh_cut_result_init(&res);
    cut_checked(&m, edges, n, &res);
    expect_counts(&m, 27, 43, 16, 2, 1);
    assert_euler(&m);
    mesh_cut_result_free(&res);
    mesh_free(&m);
}

/* Cuts meeting at one vertex one after another, each cut through a vertex
 * that the cuts before have put on a boundary. */
static void test_cut_meeting_and_boundary_vertex(void **state)
{
    (void)state;
    mesh m;
    grid(&m, 4, 4);
    const int arms[4][4] = {{2, 2, 3, 2}, {2, 2, 2, 3}, {2, 2, 1, 2}, {2, 2, 2, 1}};
    uint32_t ae[4];
    for (int k = 0; k < 4; k++)
        grid_path(&m, 4, arms[k], 2, ae + k);
    const size_t vs[4] = {25, 26, 27, 28};
    mesh_cut_result res;
    mesh_cut_result_init(&res);
    for (int k = 0; k < 4; k++) {
        cut_checked(&m, ae + k, 1, &res);
        expect_counts(&m, vs[k], 41 + (size_t)k, 16, 2, 1);
        assert_euler(&m);
    }
    mesh_cut_result_free(&res);
    mesh_free(&m);

    /* a slit, then a cut across it through its opened middle vertex */
    grid(&m, 4, 4);
    const int h[] = {1, 2, 2, 2, 3, 2}, v[] = {2, 1, 2, 2, 2, 3};
    uint32_t he[2], ve[2];
    grid_path(&m, 4, h, 3, he);
    grid_path(&m, 4, v, 3, ve);
    mesh_cut_result_init(&res);
    cut_checked(&m, he, 2, &res);
    expect_counts(&m, 26, 42, 16, 2, 1);
    cut_checked(&m, ve, 2, &res);
    expect_counts(&m, 28, 44, 16, 2, 1);
    assert_euler(&m);
    mesh_cut_result_free(&res);
    mesh_free(&m);
}

static void test_cut_hinge(void **state)
{
    (void)state;
    mesh m;
    mesh_cut_result res;
    mesh_init(&m);
    assert_int_equal(fixture_hinged_fans(&m), KIRI_OK);
    expect_counts(&m, 9, 16, 8, 1, 1);
    assert_int_equal(mesh_vertex_fans(&m, 2), 2);
    /* through the hinge, centre to centre: the hinge opens into four */
    uint32_t edges[2] = {find_edge(&m, 4, 2), find_edge(&m, 2, 8)};
    mesh_cut_result_init(&res);
    cut_checked(&m, edges, 2, &res);
    expect_counts(&m, 12, 18, 8, 2, 2);
    assert_euler(&m);
    assert_int_equal(res.n_new, 3);
    uncut(&m, &res);
    expect_counts(&m, 9, 16, 8, 1, 1);
    assert_int_equal(mesh_vertex_fans(&m, 2), 2);
    mesh_cut_result_free(&res);
    mesh_free(&m);

    /* a cut that ends at the hinge from one side */
    mesh_init(&m);
    assert_int_equal(fixture_hinged_fans(&m), KIRI_OK);
    edges[0] = find_edge(&m, 4, 2);
    mesh_cut_result_init(&res);
    cut_checked(&m, edges, 1, &res);
    expect_counts(&m, 11, 17, 8, 2, 2);
    mesh_cut_result_free(&res);
    mesh_free(&m);

    /* a cut away from the hinge leaves it a hinge */
    mesh_init(&m);
    assert_int_equal(fixture_hinged_fans(&m), KIRI_OK);
    edges[0] = find_edge(&m, 4, 0);
    mesh_cut_result_init(&res);
    cut_checked(&m, edges, 1, &res);
    expect_counts(&m, 10, 17, 8, 1, 1);
    assert_int_equal(mesh_vertex_fans(&m, 2), 2);
    mesh_cut_result_free(&res);
    mesh_free(&m);
}

static void test_cut_ignored_and_empty(void **state)
{
    (void)state;
    mesh m, s;
    grid(&m, 4, 4);
    copy_of(&s, &m);
    mesh_cut_result res;
    mesh_cut_result_init(&res);
    /* empty set */
    cut_checked(&m, NULL, 0, &res);
    assert_same(&m, &s);
    assert_int_equal(res.n_cut, 0);
    assert_int_equal(res.n_new, 0);
    /* border edges only: ignored */
    uint32_t border[2] = {find_edge(&m, 0, 1), find_edge(&m, 1, 2)};
    cut_checked(&m, border, 2, &res);
    assert_same(&m, &s);
    assert_int_equal(res.n_ignored, 2);
    /* a slit listed twice, plus a border edge */
    const int p[] = {1, 2, 2, 2, 3, 2};
    uint32_t edges[5];
    grid_path(&m, 4, p, 3, edges);
    edges[2] = edges[1];
    edges[3] = edges[0];
    edges[4] = border[0];
    cut_checked(&m, edges, 5, &res);
    expect_counts(&m, 26, 42, 16, 2, 1);
    assert_int_equal(res.n_cut, 2);
    assert_int_equal(res.n_ignored, 1);
    /* cutting the same edges again: they are boundaries now */
    cut_checked(&m, edges, 5, &res);
    expect_counts(&m, 26, 42, 16, 2, 1);
    assert_int_equal(res.n_cut, 0);
    assert_int_equal(res.n_ignored, 3);
    mesh_cut_result_free(&res);
    mesh_free(&s);
    mesh_free(&m);
}

/* ---- merge, combine, glue ------------------------------------------------ */

static void test_merge_vertices(void **state)
{
    (void)state;
    mesh a, b, m;
    grid(&a, 1, 1);
    grid(&b, 1, 1);
    const mesh *in[2] = {&a, &b};
    mesh_offsets off[2];
    mesh_init(&m);
    assert_int_equal(mesh_combine(in, 2, &m, off, NULL), KIRI_OK);
    expect_counts(&m, 8, 8, 2, 2, 2);
    assert_int_equal(off[1].v0, 4);
    assert_int_equal(off[1].e0, 4);
    assert_int_equal(off[1].f0, 1);
    /* corner (0,1) of the first square onto corner (0,0) of the second: a hinge */
    kiri_error err = {0};
    assert_int_equal(mesh_merge_vertices(&m, 2, 4, &err), KIRI_OK);
    expect_counts(&m, 7, 8, 2, 1, 1);
    assert_int_equal(mesh_vertex_fans(&m, 2), 2);
    assert_true(mesh_vertex_deleted(&m, 4));
    /* both fans touch at one point: the loop through it is one figure-eight */
    mesh_loops l;
    assert_int_equal(mesh_boundary_loops(&m, &l, NULL), KIRI_OK);
    assert_int_equal(l.start[1] - l.start[0], 8);
    mesh_loops_free(&l);

    mesh s;
    copy_of(&s, &m);
    assert_int_equal(mesh_merge_vertices(&m, 0, 1, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "joined by edge"));
    assert_int_equal(mesh_merge_vertices(&m, 0, 3, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "corners of one face"));
    assert_int_equal(mesh_merge_vertices(&m, 3, 3, &err), KIRI_ERR_INVALID);
    assert_same(&m, &s);
    mesh_free(&s);

    /* two vertices of one loop: the loop splits in two at the pinch */
    mesh strip;
    grid(&strip, 3, 1);
    assert_int_equal(mesh_merge_vertices(&strip, 0, 3, NULL), KIRI_OK);
    expect_counts(&strip, 7, 10, 3, 2, 1);
    assert_int_equal(mesh_vertex_fans(&strip, 0), 2);
    mesh_free(&strip);

    /* a hinge taken apart by split_vertex, and stitched back */
    mesh_init(&strip);
    assert_int_equal(fixture_hinged_fans(&strip), KIRI_OK);
    uint32_t parts[2];
    size_t np = 0;
    assert_int_equal(mesh_split_vertex(&strip, 2, parts, 2, &np, NULL), KIRI_OK);
    assert_int_equal(np, 2);
    expect_counts(&strip, 10, 16, 8, 2, 2);
    assert_int_equal(mesh_merge_vertices(&strip, parts[0], parts[1], NULL), KIRI_OK);
    expect_counts(&strip, 9, 16, 8, 1, 1);
    mesh_free(&strip);

    /* an interior vertex cannot be stitched */
    mesh g;
    grid(&g, 2, 2);
    assert_int_equal(mesh_merge_vertices(&g, 4, 0, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "not on the boundary"));
    mesh_free(&g);
    mesh_free(&a);
    mesh_free(&b);
    mesh_free(&m);
}

static void test_combine(void **state)
{
    (void)state;
    mesh a, b, m;
    grid(&a, 2, 1);
    mesh_init(&b);
    assert_int_equal(fixture_hinged_fans(&b), KIRI_OK);
    const mesh *in[3] = {&a, &b, &a};
    mesh_offsets off[3];
    mesh_init(&m);
    assert_int_equal(mesh_combine(in, 3, &m, off, NULL), KIRI_OK);
    expect_counts(&m, 21, 30, 12, 3, 3);
    assert_int_equal(off[2].v0, 15);
    assert_int_equal(off[2].e0, 23);
    assert_int_equal(off[2].f0, 10);
    for (uint32_t v = 0; v < b.nv; v++) {
        assert_memory_equal(m.x + 3 * (off[1].v0 + v), b.x + 3 * v, 3 * sizeof(double));
        assert_int_equal(mesh_vertex_fans(&m, (uint32_t)off[1].v0 + v), mesh_vertex_fans(&b, v));
    }
    assert_near(mesh_total_area(&m), 2 * mesh_total_area(&a) + mesh_total_area(&b),
                       1e-12);
    kiri_error err = {0};
    assert_int_equal(mesh_combine(in, 1, &m, NULL, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "must be empty"));

    /* deleted slots travel along, so the offsets stay exact */
    uint32_t hinge[2] = {2, (uint32_t)off[1].v0 + 0};
    assert_int_equal(mesh_merge_vertices(&m, hinge[0], hinge[1], NULL), KIRI_OK);
    mesh m2;
    const mesh *in2[2] = {&m, &a};
    mesh_init(&m2);
    assert_int_equal(mesh_combine(in2, 2, &m2, off, NULL), KIRI_OK);
    expect_counts(&m, 20, 30, 12, 2, 2); /* two loops joined at the new hinge */
    expect_counts(&m2, 20 + 6, 30 + 7, 12 + 2, 2 + 1, 2 + 1);
    assert_int_equal(off[1].v0, 21);
    assert_true(mesh_vertex_deleted(&m2, hinge[1]));
    mesh_free(&m2);
    mesh_free(&m);
    assert_int_equal(mesh_combine(in, 0, &m, NULL, NULL), KIRI_OK);
    assert_int_equal(mesh_n_vertices(&m), 0);
    mesh_free(&a);
    mesh_free(&b);
    mesh_free(&m);
}

static void gen(mesh *m, const char *name, long p0, long p1)
{
    long p[2] = {p0, p1};
    const mesh_gen_info *info = mesh_gen_find(name);
    assert_non_null(info);
    mesh_init(m);
    kiri_error err = {0};
    if (mesh_gen_by_name(name, p, info->nparams, m, &err))
        fail_msg("%s: %s", name, err.message);
}

static void test_glue_strips(void **state)
{
    (void)state;
    mesh a, b, m, s;
    gen(&a, "quad", 2, 3); /* 12 vertices, 17 edges, 6 faces */
    gen(&b, "quad", 2, 3);
    for (size_t v = 0; v < b.nv; v++) { /* b to the right of a */
        b.x[3 * v] += 2;
        b.rest[2 * v] += 2;
    }
    const mesh *in[2] = {&a, &b};
    mesh_offsets off[2];
    mesh_init(&m);
    assert_int_equal(mesh_combine(in, 2, &m, off, NULL), KIRI_OK);
    uint32_t pa[4], pb[4], pr[4];
    for (int j = 0; j < 4; j++) {
        pa[j] = (uint32_t)(j * 3 + 2);               /* right side of a, upwards */
        pb[j] = (uint32_t)(off[1].v0 + (size_t)j * 3); /* left side of b, upwards */
        pr[3 - j] = pb[j];
    }
    copy_of(&s, &m);
    kiri_error err = {0};
    assert_int_equal(mesh_glue(&m, pa, pr, 4, &err), KIRI_ERR_TOPOLOGY);
    assert_non_null(strstr(err.message, "reverse one path"));
    assert_same(&m, &s);
    pr[0] = 0;
    assert_int_equal(mesh_glue(&m, pa, pr, 4, &err), KIRI_ERR_TOPOLOGY);
    assert_non_null(strstr(err.message, "no boundary edge"));
    assert_same(&m, &s);
    mesh_free(&s);

    double area = mesh_total_area(&m);
    assert_int_equal(mesh_glue(&m, pa, pb, 4, &err), KIRI_OK);
    expect_counts(&m, 20, 31, 12, 1, 1); /* the same counts as quad 4 3 */
    assert_euler(&m);
    assert_near(mesh_total_area(&m), area, 1e-12);
    assert_near(mesh_total_rest_area(&m), 12.0, 1e-12);
    for (int j = 0; j < 4; j++) {
        assert_false(mesh_vertex_deleted(&m, pa[j]));
        assert_true(mesh_vertex_deleted(&m, pb[j]));
        assert_int_equal(mesh_vertex_fans(&m, pa[j]), 1);
    }
    assert_false(mesh_vertex_is_boundary(&m, pa[1]));
    assert_int_equal(mesh_compact(&m, NULL, NULL), KIRI_OK);
    expect_counts(&m, 20, 31, 12, 1, 1);
    mesh_free(&m);
    mesh_free(&a);
    mesh_free(&b);

    /* the tube's seam: glued, it is a closed cylinder with two rims */
    gen(&m, "tube", 6, 2);
    expect_counts(&m, 21, 44, 24, 1, 1);
    uint32_t c0[3], cn[3];
    for (int j = 0; j < 3; j++) {
        c0[j] = (uint32_t)(j * 7);
        cn[j] = (uint32_t)(j * 7 + 6);
    }
    assert_int_equal(mesh_glue(&m, c0, cn, 3, &err), KIRI_OK);
    expect_counts(&m, 18, 42, 24, 2, 1);
    assert_euler(&m);
    mesh_free(&m);
}

/* The vertices whose rest x is x0, by rest y (a straight side of a sheet). */
static size_t side(const mesh *m, double x0, uint32_t *out, size_t cap)
{
    size_t n = 0;
    for (uint32_t v = 0; v < m->nv; v++)
        if (fabs(m->rest[2 * v] - x0) < 1e-12) {
            assert_true(n < cap);
            size_t k = n++;
            while (k > 0 && m->rest[2 * out[k - 1] + 1] > m->rest[2 * v + 1]) {
                out[k] = out[k - 1];
                k--;
            }
            out[k] = v;
        }
    return n;
}

/* Two generated strips side by side, glued along the shared side, then cut
 * apart again along the seam. */
static void test_glue_generated(void **state)
{
    (void)state;
    static const struct {
        const char *name;
        long p0, p1;
        double w;
    } cases[] = {{"quad", 3, 4, 3}, {"trisquare", 4, 0, 4}, {"trirect", 3, 5, 3}};
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        mesh a, b, m;
        gen(&a, cases[c].name, cases[c].p0, cases[c].p1);
        copy_of(&b, &a); /* b sits to the right of a */
        for (size_t v = 0; v < b.nv; v++) {
            b.x[3 * v] += cases[c].w;
            b.rest[2 * v] += cases[c].w;
        }
        const mesh *in[2] = {&a, &b};
        mesh_offsets off[2];
        mesh_init(&m);
        assert_int_equal(mesh_combine(in, 2, &m, off, NULL), KIRI_OK);
        uint32_t pa[32], pb[32];
        size_t na = side(&a, cases[c].w, pa, 32), nb = side(&a, 0.0, pb, 32);
        assert_int_equal(na, nb);
        for (size_t i = 0; i < nb; i++)
            pb[i] += (uint32_t)off[1].v0;
        const size_t v0 = mesh_n_vertices(&a), e0 = mesh_n_edges(&a), f0 = mesh_n_faces(&a);
        kiri_error err = {0};
        if (mesh_glue(&m, pa, pb, na, &err))
            fail_msg("%s: glue: %s", cases[c].name, err.message);
        expect_counts(&m, 2 * v0 - na, 2 * e0 - (na - 1), 2 * f0, 1, 1);
        assert_euler(&m);
        assert_near(mesh_total_area(&m), 2 * mesh_total_area(&a), 1e-9);
        assert_near(mesh_total_rest_area(&m), 2 * mesh_total_rest_area(&a), 1e-9);
        uint32_t seam[32];
        for (size_t i = 0; i + 1 < na; i++) {
            seam[i] = find_edge(&m, pa[i], pa[i + 1]);
            assert_false(mesh_edge_is_boundary(&m, seam[i]));
        }
        mesh_cut_result res;
        mesh_cut_result_init(&res);
        cut_checked(&m, seam, na - 1, &res);
        expect_counts(&m, 2 * v0, 2 * e0, 2 * f0, 2, 2);
        mesh_cut_result_free(&res);
        mesh_free(&m);
        mesh_free(&a);
        mesh_free(&b);
    }
}

/* Closing the lips of a slit at a vertex that also carries another fan would
 * leave a closed fan that no boundary reaches: refused. */
static void test_merge_edges_refuses_closed_fan(void **state)
{
    (void)state;
    mesh a, b, m, s;
    grid(&a, 3, 3);
    grid(&b, 1, 1);
    const mesh *in[2] = {&a, &b};
    mesh_init(&m);
    assert_int_equal(mesh_combine(in, 2, &m, NULL, NULL), KIRI_OK);
    uint32_t e = find_edge(&m, 5, 6), e2 = 0;
    assert_int_equal(mesh_cut_edge(&m, e, &e2, NULL), KIRI_OK);
    assert_int_equal(mesh_merge_vertices(&m, 5, 16, NULL), KIRI_OK);
    assert_valid(&m);
    assert_int_equal(mesh_vertex_fans(&m, 5), 2);
    copy_of(&s, &m);
    kiri_error err = {0};
    assert_int_equal(mesh_merge_edges(&m, 2 * e + 1, 2 * e2, NULL, &err), KIRI_ERR_TOPOLOGY);
    assert_non_null(strstr(err.message, "close a fan"));
    assert_same(&m, &s);
    /* wrong pairs */
    assert_int_equal(mesh_merge_edges(&m, 2 * e, 2 * e2, NULL, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "not a boundary halfedge"));
    assert_int_equal(mesh_merge_edges(&m, 2 * e + 1, 2 * e + 1, NULL, &err), KIRI_ERR_INVALID);
    assert_same(&m, &s);
    /* without the extra fan the slit closes */
    mesh_free(&m);
    mesh_free(&s);
    grid(&m, 3, 3);
    assert_int_equal(mesh_cut_edge(&m, e, &e2, NULL), KIRI_OK);
    assert_int_equal(mesh_merge_edges(&m, 2 * e + 1, 2 * e2, NULL, NULL), KIRI_OK);
    expect_counts(&m, 16, 24, 9, 1, 1);
    assert_false(mesh_vertex_is_boundary(&m, 5));
    mesh_free(&a);
    mesh_free(&b);
    mesh_free(&m);
}

/* Of the copies of v, the one joined to u by an edge. */
static uint32_t copy_next_to(const mesh *m, const mesh_cut_result *r, uint32_t v, uint32_t u)
{
    for (size_t w = 0; w < m->nv; w++)
        if (r->origin[w] == v && find_edge(m, (uint32_t)w, u) != MESH_NONE)
            return (uint32_t)w;
    fail_msg("no copy of %u next to %u", v, u);
    return MESH_NONE;
}

/* Glue one mesh's own boundary: zip a cut to the border shut from its tip. */
static void test_glue_zip(void **state)
{
    (void)state;
    mesh m;
    grid(&m, 4, 4);
    const int p[] = {0, 2, 1, 2, 2, 2};
    uint32_t edges[2];
    grid_path(&m, 4, p, 3, edges);
    mesh_cut_result res;
    mesh_cut_result_init(&res);
    cut_checked(&m, edges, 2, &res);
    expect_counts(&m, 27, 42, 16, 1, 1);
    uint32_t tip = gv(4, 2, 2), mid = gv(4, 1, 2), end = gv(4, 0, 2);
    uint32_t pa[3], pb[3];
    pa[0] = pb[0] = tip;
    pa[1] = mid;
    pb[1] = MESH_NONE;
    for (size_t w = res.first_new; w < m.nv; w++)
        if (res.origin[w] == mid)
            pb[1] = (uint32_t)w; /* the one copy of mid */
    assert_int_not_equal(pb[1], MESH_NONE);
    pa[2] = copy_next_to(&m, &res, end, pa[1]);
    pb[2] = copy_next_to(&m, &res, end, pb[1]);
    kiri_error err = {0};
    if (mesh_glue(&m, pa, pb, 3, &err))
        fail_msg("glue: %s", err.message);
    expect_counts(&m, 25, 40, 16, 1, 1);
    assert_false(mesh_vertex_is_boundary(&m, tip));
    assert_false(mesh_vertex_is_boundary(&m, mid));
    assert_int_equal(mesh_vertex_fans(&m, pa[2]), 1);
    mesh_cut_result_free(&res);
    mesh_free(&m);
}

/* ---- bad indices --------------------------------------------------------- */

static void test_invalid_indices(void **state)
{
    (void)state;
    mesh a, m, s;
    grid(&a, 2, 2);
    const mesh *in[2] = {&a, &a};
    mesh_init(&m);
    assert_int_equal(mesh_combine(in, 2, &m, NULL, NULL), KIRI_OK);
    /* glue the right side of the first onto the left of the second: that
     * leaves deleted vertices (9, 12, 15) and deleted edges behind */
    const uint32_t pa[3] = {2, 5, 8}, pb[3] = {9, 12, 15};
    assert_int_equal(mesh_glue(&m, pa, pb, 3, NULL), KIRI_OK);
    assert_valid(&m);
    uint32_t dv = 12, de = MESH_NONE;
    for (uint32_t e = 0; e < m.nh / 2; e++)
        if (mesh_edge_deleted(&m, e))
            de = e;
    assert_int_not_equal(de, MESH_NONE);
    const uint32_t bigv = (uint32_t)m.nv, bige = (uint32_t)(m.nh / 2), bigf = (uint32_t)m.nf;
    copy_of(&s, &m);
    kiri_error err = {0};
    uint32_t out[4];
    size_t n;
    uint32_t face0 = 0;
#define BAD(call)                                                                                  \
    do {                                                                                           \
        err.message[0] = 0;                                                                        \
        assert_int_equal((call), KIRI_ERR_INVALID);                                                \
        assert_true(strstr(err.message, "out of range or deleted") != NULL);                       \
        assert_same(&m, &s);                                                                       \
    } while (0)
    BAD(mesh_split_edge(&m, bige, 0.5, NULL, NULL, &err));
    BAD(mesh_split_edge(&m, de, 0.5, NULL, NULL, &err));
    BAD(mesh_split_edge(&m, MESH_NONE, 0.5, NULL, NULL, &err));
    BAD(mesh_split_face(&m, bigf, 0, 4, NULL, NULL, &err));
    BAD(mesh_split_face(&m, face0, 0, bigv, NULL, NULL, &err));
    BAD(mesh_split_face(&m, 4, dv, 13, NULL, NULL, &err));
    BAD(mesh_cut_edge(&m, bige, NULL, &err));
    BAD(mesh_cut_edge(&m, de, NULL, &err));
    BAD(mesh_split_vertex(&m, bigv, out, 4, &n, &err));
    BAD(mesh_split_vertex(&m, dv, out, 4, &n, &err));
    BAD(mesh_merge_vertices(&m, 0, bigv, &err));
    BAD(mesh_merge_vertices(&m, dv, 0, &err));
    BAD(mesh_merge_edges(&m, 2 * bige, 1, NULL, &err));
    BAD(mesh_merge_edges(&m, 1, 2 * de, NULL, &err));
    uint32_t edges[3] = {0, bige, 1};
    mesh_cut_result res;
    mesh_cut_result_init(&res);
    BAD(mesh_cut_along(&m, edges, 3, &res, &err));
    edges[1] = de;
    BAD(mesh_cut_along(&m, edges, 3, &res, &err));
    uint32_t ga[2] = {0, 1}, gb[2] = {bigv, 3};
    BAD(mesh_glue(&m, ga, gb, 2, &err));
    gb[0] = dv;
    BAD(mesh_glue(&m, ga, gb, 2, &err));
#undef BAD
    assert_int_equal(mesh_cut_along(NULL, edges, 1, &res, &err), KIRI_ERR_INVALID);
    mesh_cut_result_free(&res);
    mesh_cut_result_free(NULL);
    assert_valid(&m);
    mesh_free(&s);
    mesh_free(&a);
    mesh_free(&m);
}

/* ---- failure injection --------------------------------------------------- */

/* Run op with the k-th allocation failing, for k = 0, 1, ... until it
 * succeeds: every failure must be KIRI_ERR_NOMEM with the mesh unchanged. */
typedef int (*edit_op)(mesh *m, void *ctx);

static void inject(mesh *m, edit_op op, void *ctx, int must_allocate)
{
    mesh s;
    copy_of(&s, m);
    int failures = 0;
    for (long k = 0;; k++) {
        kiri_alloc_fail_after(k);
        int rc = op(m, ctx);
        kiri_alloc_fail_after(-1);
        if (rc == KIRI_OK)
            break;
        assert_int_equal(rc, KIRI_ERR_NOMEM);
        assert_valid(m);
        assert_same(m, &s);
        failures++;
        assert_true(k < 1000);
    }
    assert_true(failures > 0 || !must_allocate);
    assert_valid(m);
    mesh_free(&s);
}

typedef struct cut_ctx {
    const uint32_t *edges;
    size_t n;
    mesh_cut_result *res;
} cut_ctx;

static int op_cut_along(mesh *m, void *ctx)
{
    cut_ctx *c = ctx;
    return mesh_cut_along(m, c->edges, c->n, c->res, NULL);
}

static int op_cut_edge(mesh *m, void *ctx) { return mesh_cut_edge(m, *(uint32_t *)ctx, NULL, NULL); }
static int op_split_edge(mesh *m, void *ctx)
{
    return mesh_split_edge(m, *(uint32_t *)ctx, 0.5, NULL, NULL, NULL);
}
static int op_split_face(mesh *m, void *ctx)
{
    (void)ctx;
    return mesh_split_face(m, 0, 0, gv(4, 1, 1), NULL, NULL, NULL);
}
static int op_split_vertex(mesh *m, void *ctx)
{
    return mesh_split_vertex(m, *(uint32_t *)ctx, NULL, 0, NULL, NULL);
}
static int op_merge_vertices(mesh *m, void *ctx)
{
    const uint32_t *ab = ctx;
    return mesh_merge_vertices(m, ab[0], ab[1], NULL);
}
static int op_merge_edges(mesh *m, void *ctx)
{
    const uint32_t *ab = ctx;
    return mesh_merge_edges(m, ab[0], ab[1], NULL, NULL);
}
static int op_glue(mesh *m, void *ctx)
{
    const uint32_t *p = ctx;
    return mesh_glue(m, p, p + 3, 3, NULL);
}

static void test_failure_injection(void **state)
{
    (void)state;
    mesh m;
    grid(&m, 4, 4);
    const int h[] = {0, 2, 1, 2, 2, 2, 3, 2}, v[] = {2, 1, 2, 2, 2, 3};
    uint32_t edges[8];
    size_t n = grid_path(&m, 4, h, 4, edges);
    n += grid_path(&m, 4, v, 3, edges + n);
    mesh_cut_result res;
    mesh_cut_result_init(&res);
    cut_ctx c = {edges, n, &res};
    inject(&m, op_cut_along, &c, 1);
    expect_counts(&m, 30, 45, 16, 1, 1);
    assert_euler(&m);
    mesh_cut_result_free(&res);
    mesh_free(&m);

    grid(&m, 4, 4);
    uint32_t e = find_edge(&m, gv(4, 0, 2), gv(4, 1, 2));
    c.edges = &e;
    c.n = 1;
    c.res = NULL; /* without a result record */
    inject(&m, op_cut_along, &c, 1);
    expect_counts(&m, 26, 41, 16, 1, 1);
    mesh_free(&m);

    grid(&m, 4, 4);
    e = find_edge(&m, gv(4, 1, 1), gv(4, 2, 1));
    inject(&m, op_split_edge, &e, 0);
    inject(&m, op_split_face, NULL, 0);
    e = find_edge(&m, gv(4, 0, 2), gv(4, 1, 2));
    inject(&m, op_cut_edge, &e, 1);
    uint32_t vv = gv(4, 0, 2);
    inject(&m, op_split_vertex, &vv, 1);
    assert_valid(&m);
    /* undo: stitch the copy back and close the incision */
    uint32_t ab[2] = {vv, (uint32_t)m.nv - 1};
    inject(&m, op_merge_vertices, ab, 1);
    uint32_t e2 = (uint32_t)(m.nh / 2 - 1);
    ab[0] = 2 * e + 1;
    ab[1] = 2 * e2;
    inject(&m, op_merge_edges, ab, 1);
    expect_counts(&m, 26, 42, 17, 1, 1);
    mesh_free(&m);

    mesh a, b;
    grid(&a, 2, 2);
    grid(&b, 2, 2);
    const mesh *in[2] = {&a, &b};
    mesh_init(&m);
    for (long k = 0;; k++) {
        kiri_alloc_fail_after(k);
        int rc = mesh_combine(in, 2, &m, NULL, NULL);
        kiri_alloc_fail_after(-1);
        if (rc == KIRI_OK)
            break;
        assert_int_equal(rc, KIRI_ERR_NOMEM);
        assert_int_equal(m.nv + m.nh + m.nf, 0);
    }
    const uint32_t p[6] = {2, 5, 8, 9, 12, 15};
    inject(&m, op_glue, (void *)p, 1);
    expect_counts(&m, 15, 22, 8, 1, 1);
    mesh_free(&a);
    mesh_free(&b);
    mesh_free(&m);
}

/* ---- property test: random cuts on every generator ----------------------- */

static uint64_t rng = 0x9e3779b97f4a7c15ull;
static uint32_t rnd(uint32_t n)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (uint32_t)((rng >> 11) % n);
}

typedef struct elist {
    uint32_t a[4096];
    size_t n;
} elist;

static void add(elist *l, uint32_t e)
{
    if (l->n < sizeof l->a / sizeof l->a[0])
        l->a[l->n++] = e;
}

static uint32_t random_vertex(const mesh *m)
{
    for (;;) {
        uint32_t v = rnd((uint32_t)m->nv);
        if (!mesh_vertex_deleted(m, v) && m->vhe[v] != MESH_NONE)
            return v;
    }
}

static void random_walk(const mesh *m, elist *l)
{
    uint32_t v = random_vertex(m);
    uint32_t steps = 1 + rnd(rnd(4) ? 8 : 30);
    for (uint32_t s = 0; s < steps; s++) {
        uint32_t hs[64], k = 0;
        MESH_FOR_VERTEX_OUT(m, v, h)
        {
            if (k < 64)
                hs[k++] = h;
        }
        uint32_t h = hs[rnd(k)];
        add(l, h >> 1);
        v = m->he_to[h];
    }
}

static void random_scatter(const mesh *m, elist *l)
{
    uint32_t k = 1 + rnd(12);
    for (uint32_t i = 0; i < k; i++) {
        uint32_t e = rnd((uint32_t)(m->nh / 2));
        if (!mesh_edge_deleted(m, e))
            add(l, e);
    }
}

/* The ring of face edges round a vertex (not touching it): a closed loop
 * round an interior vertex. */
static void random_loop(const mesh *m, elist *l)
{
    uint32_t v = random_vertex(m);
    MESH_FOR_VERTEX_OUT(m, v, h)
    {
        uint32_t f = m->he_face[h];
        if (f == MESH_NONE)
            continue;
        MESH_FOR_FACE_HE(m, f, g)
        {
            if (m->he_to[g] != v && mesh_he_from(m, g) != v)
                add(l, g >> 1);
        }
    }
}

static void shuffle(elist *l)
{
    for (size_t i = l->n; i > 1; i--) {
        uint32_t j = rnd((uint32_t)i), t = l->a[i - 1];
        l->a[i - 1] = l->a[j];
        l->a[j] = t;
    }
}

/* Give every face of a hinged sheet an interior edge, so that cuts have
 * something to cut: quads get a diagonal, triangles a median. */
static void refine(mesh *m)
{
    size_t nf = m->nf;
    for (uint32_t f = 0; f < nf; f++) {
        uint32_t h = m->fhe[f];
        if (mesh_face_degree(m, f) == 3) {
            uint32_t w = 0, opp = m->he_to[m->he_next[h]];
            assert_int_equal(mesh_split_edge(m, h >> 1, 0.5, &w, NULL, NULL), KIRI_OK);
            assert_int_equal(mesh_split_face(m, f, w, opp, NULL, NULL, NULL), KIRI_OK);
        } else {
            uint32_t c0 = m->he_to[h], c2 = m->he_to[m->he_next[m->he_next[h]]];
            assert_int_equal(mesh_split_face(m, f, c0, c2, NULL, NULL, NULL), KIRI_OK);
        }
    }
    assert_valid(m);
}

static void test_random_cuts(void **state)
{
    (void)state;
    static const struct {
        const char *name;
        long p0, p1;
        int hinged;
    } cases[] = {
        {"quad", 3, 2, 0},        {"quad", 7, 6, 0},         {"hex", 1, 0, 0},
        {"hex", 4, 0, 0},         {"trisquare", 2, 0, 0},    {"trisquare", 6, 0, 0},
        {"trirect", 3, 2, 0},     {"trirect", 6, 5, 0},      {"tube", 4, 2, 0},
        {"tube", 8, 5, 0},        {"hinged-quad", 2, 2, 1},  {"hinged-quad", 5, 4, 1},
        {"hinged-hex", 1, 0, 1},  {"hinged-hex", 3, 0, 1},
    };
    static elist l;
    size_t total_cuts = 0, total_split = 0, total_pieces = 0, total_edges = 0;
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        for (int seq = 0; seq < 6; seq++) {
            mesh m;
            gen(&m, cases[c].name, cases[c].p0, cases[c].p1);
            if (cases[c].hinged)
                refine(&m);
            else
                assert_euler(&m);
            const size_t nf = mesh_n_faces(&m);
            const double area = mesh_total_area(&m);
            corners cr;
            corners_record(&m, &cr);
            mesh_cut_result res;
            mesh_cut_result_init(&res);
            for (int step = 0; step < 6; step++) {
                l.n = 0;
                int kind = (int)rnd(4);
                if (kind == 0 || kind == 3)
                    random_walk(&m, &l);
                if (kind == 1 || kind == 3)
                    random_scatter(&m, &l);
                if (kind == 2 || (kind == 3 && rnd(2)))
                    random_loop(&m, &l);
                shuffle(&l);
                mesh before;
                copy_of(&before, &m);
                const size_t bv = mesh_n_vertices(&m), be = mesh_n_edges(&m);
                const size_t bb = mesh_count_boundary_loops(&m), bc = mesh_count_components(&m);
                cut_checked(&m, l.a, l.n, &res);
                total_cuts++;
                total_split += res.n_new;
                total_edges += res.n_cut;
                assert_int_equal(mesh_n_faces(&m), nf);
                assert_near(mesh_total_area(&m), area, 1e-9 * area);
                corners_check(&m, &cr);
                assert_int_equal(mesh_n_edges(&m), be + res.n_cut);
                if (!cases[c].hinged) {
                    assert_euler(&m);
                    for (size_t w = 0; w < m.nv; w++)
                        if (!mesh_vertex_deleted(&m, (uint32_t)w))
                            assert_true(mesh_vertex_fans(&m, (uint32_t)w) <= 1);
                }
                total_pieces += mesh_count_components(&m) - bc;
                {
                    /* merge after cut restores the counts */
                    mesh back;
                    copy_of(&back, &m);
                    uncut(&back, &res);
                    assert_int_equal(mesh_n_vertices(&back), bv);
                    assert_int_equal(mesh_n_edges(&back), be);
                    assert_int_equal(mesh_n_faces(&back), nf);
                    assert_int_equal(mesh_count_boundary_loops(&back), bb);
                    assert_int_equal(mesh_count_components(&back), bc);
                    mesh_free(&back);
                }
                mesh_free(&before);
            }
            corners_free(&cr);
            mesh_cut_result_free(&res);
            mesh_free(&m);
        }
    }
    print_message("%zu cuts of %zu edges opened %zu vertices; %zu pieces fell off\n", total_cuts,
                  total_edges, total_split, total_pieces);
    assert_true(total_cuts >= 500);
    assert_true(total_split > 500); /* the sets did open vertices */
    assert_true(total_pieces > 20); /* and cut pieces out */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_split_edge),
        cmocka_unit_test(test_split_face),
        cmocka_unit_test(test_poke_face),
        cmocka_unit_test(test_cut_edge_and_split_vertex),
        cmocka_unit_test(test_cut_slit_inside),
        cmocka_unit_test(test_cut_to_border),
        cmocka_unit_test(test_cut_border_to_border),
        cmocka_unit_test(test_cut_loop),
        cmocka_unit_test(test_cut_crossings),
        cmocka_unit_test(test_cut_meeting_and_boundary_vertex),
        cmocka_unit_test(test_cut_hinge),
        cmocka_unit_test(test_cut_ignored_and_empty),
        cmocka_unit_test(test_merge_vertices),
        cmocka_unit_test(test_combine),
        cmocka_unit_test(test_glue_strips),
        cmocka_unit_test(test_glue_zip),
        cmocka_unit_test(test_glue_generated),
        cmocka_unit_test(test_merge_edges_refuses_closed_fan),
        cmocka_unit_test(test_invalid_indices),
        cmocka_unit_test(test_failure_injection),
        cmocka_unit_test(test_random_cuts),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
