/* test_map.c - placing patterns: walk through faces, vertices and along edges,
 * clamp staircases, folds, fix/handle selections, fit, errors leave the mesh alone. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/alloc.h"
#include "map/map.h"
#include "mesh/mesh.h"
#include "mesh/mesh_edit.h"
#include "mesh/mesh_gen.h"
#include "svg/svg.h"
#include "fixtures.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>


/* ---- helpers ------------------------------------------------------------- */

/* cmocka 1.1's assert_float_equal compares floats (and casts only its first
 * token): compare doubles instead. */
#define assert_near(a, b, eps) assert_near_at((double)(a), (double)(b), (eps), __FILE__, __LINE__)
static void assert_near_at(double a, double b, double eps, const char *file, int line)
{
    if (!(fabs(a - b) <= eps)) {
        print_error("%.17g != %.17g (tolerance %g)\n", a, b, eps);
        _fail(file, line);
    }
}

/* A hand-built document whose points are rest-plane coordinates (the tests
 * apply it with the identity transform). */
#define TD_MAX 16
typedef struct tdoc {
    svg_doc doc;
    svg_shape sh[TD_MAX];
    double pts[TD_MAX][2 * 64];
    char ids[TD_MAX][16];
} tdoc;

static void td_init(tdoc *d)
{
    memset(d, 0, sizeof *d);
    d->doc.shapes = d->sh;
    d->doc.vb_w = d->doc.vb_h = 1;
    d->doc.has_viewbox = 1;
}

/* Add a shape of n points (x0 y0 x1 y1 ...); id "s<k>", line 10 + k. */
static void td_add(tdoc *d, svg_mode mode, int closed, size_t n, const double *p)
{
    size_t k = d->doc.nshapes++;
    assert_true(k < TD_MAX && n <= 64);
    svg_shape *s = &d->sh[k];
    memcpy(d->pts[k], p, 2 * n * sizeof(double));
    snprintf(d->ids[k], sizeof d->ids[k], "s%zu", k);
    s->mode = mode;
    s->closed = closed;
    s->line = 10 + (long)k;
    s->id = d->ids[k];
    s->tag = "path";
    s->elem = k;
    s->npts = n;
    s->pts = d->pts[k];
}

static void td_seg(tdoc *d, svg_mode mode, double x0, double y0, double x1, double y1)
{
    double p[4] = {x0, y0, x1, y1};
    td_add(d, mode, 0, 2, p);
}

static map_options ident(void)
{
    map_options o = map_options_default();
    o.has_transform = 1;
    const double id[6] = {1, 0, 0, 1, 0, 0};
    memcpy(o.transform, id, sizeof id);
    return o;
}

static void assert_valid(const mesh *m)
{
    kiri_error err = {0};
    if (mesh_validate(m, &err))
        fail_msg("mesh_validate: %s", err.message);
}

static int apply1(mesh *m, const tdoc *d, const map_options *o, map_result *r, kiri_error *err)
{
    const svg_doc *docs[1] = {&d->doc};
    const char *names[1] = {"test.svg"};
    return map_apply(m, docs, names, 1, o, r, err);
}

static void apply_ok(mesh *m, const tdoc *d, const map_options *o, map_result *r)
{
    kiri_error err = {0};
    int rc = apply1(m, d, o, r, &err);
    if (rc)
        fail_msg("map_apply: %s:%ld: %s", err.file, err.line, err.message);
    assert_valid(m);
}

static void quad(mesh *m, long w, long h)
{
    mesh_init(m);
    assert_int_equal(mesh_gen_quad(m, w, h, NULL), KIRI_OK);
}

/* Distance from p to the polyline of shape s (closed: with its closing segment). */
static double dist_to_shape(const svg_shape *s, const double p[2])
{
    double best = INFINITY;
    size_t nseg = s->closed ? s->npts : s->npts - 1;
    for (size_t i = 0; i < nseg; i++) {
        const double *a = &s->pts[2 * i], *b = &s->pts[2 * ((i + 1) % s->npts)];
        double dx = b[0] - a[0], dy = b[1] - a[1], l2 = dx * dx + dy * dy;
        double t = l2 > 0 ? ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2 : 0;
        t = t < 0 ? 0 : t > 1 ? 1 : t;
        double d = hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy);
        if (d < best)
            best = d;
    }
    return best;
}

static double dist_to_doc(const tdoc *d, const double p[2])
{
    double best = INFINITY;
    for (size_t k = 0; k < d->doc.nshapes; k++) {
        double x = dist_to_shape(&d->sh[k], p);
        best = x < best ? x : best;
    }
    return best;
}

/* Every vertex from nv0 on (inserted) lies on the pattern; every edge with
 * MESH_EF_CUT whose ends are not both original vertices... every cut edge
 * has both ends and its midpoint on the pattern. */
static void assert_on_pattern(const mesh *m, const tdoc *d, size_t nv0, double tol)
{
    for (uint32_t v = (uint32_t)nv0; v < m->nv; v++) {
        if (mesh_vertex_deleted(m, v))
            continue;
        const double *q = &m->rest[2 * v];
        /* the cut's copies of original vertices sit where those are */
        uint32_t near = mesh_nearest_rest_vertex(m, q);
        if (near < nv0 && m->rest[2 * near] == q[0] && m->rest[2 * near + 1] == q[1])
            continue;
        if (!(dist_to_doc(d, q) < tol))
            fail_msg("inserted vertex %u (%g %g) off the pattern", v, q[0], q[1]);
    }
    for (uint32_t e = 0; e < mesh_edge_slots(m); e++) {
        if (mesh_edge_deleted(m, e) || !(m->eflags[e] & MESH_EF_CUT))
            continue;
        const double *a = &m->rest[2 * m->he_to[2 * e]], *b = &m->rest[2 * m->he_to[2 * e + 1]];
        double mid[2] = {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])};
        if (!(dist_to_doc(d, a) < tol && dist_to_doc(d, b) < tol && dist_to_doc(d, mid) < tol))
            fail_msg("cut edge %u (%g %g)-(%g %g) off the pattern", e, a[0], a[1], b[0], b[1]);
    }
}

static size_t count_eflag(const mesh *m, uint32_t flag)
{
    size_t n = 0;
    for (uint32_t e = 0; e < mesh_edge_slots(m); e++)
        if (!mesh_edge_deleted(m, e) && (m->eflags[e] & flag))
            n++;
    return n;
}

/* Snapshot for "unchanged" checks. */
typedef struct snap {
    size_t nv, ne, nf, live_v;
    double *rest, *x;
} snapshot;

static void snap_take(snapshot *s, const mesh *m)
{
    s->nv = m->nv;
    s->ne = mesh_edge_slots(m);
    s->nf = m->nf;
    s->live_v = m->live_v;
    s->rest = malloc(2 * m->nv * sizeof(double));
    s->x = malloc(3 * m->nv * sizeof(double));
    memcpy(s->rest, m->rest, 2 * m->nv * sizeof(double));
    memcpy(s->x, m->x, 3 * m->nv * sizeof(double));
}

static void snap_check_free(snapshot *s, const mesh *m)
{
    assert_int_equal(m->nv, s->nv);
    assert_int_equal(mesh_edge_slots(m), s->ne);
    assert_int_equal(m->nf, s->nf);
    assert_int_equal(m->live_v, s->live_v);
    assert_memory_equal(m->rest, s->rest, 2 * s->nv * sizeof(double));
    assert_memory_equal(m->x, s->x, 3 * s->nv * sizeof(double));
    free(s->rest);
    free(s->x);
}

/* ---- walk ---------------------------------------------------------------- */

/* A horizontal slit from inside face (0,1) to inside face (3,1) of a 4x4
 * quad grid: it crosses x = 1, 2, 3; the pieces inside the end faces are
 * dropped, so the cut runs (1,1.5)-(3,1.5): 2 edges, an interior slit. */
static void test_walk_interior(void **state)
{
    (void)state;
    mesh m;
    quad(&m, 4, 4);
    size_t nv0 = m.nv;
    tdoc d;
    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, 0.5, 1.5, 3.5, 1.5);
    map_options o = ident();
    o.keep = 0; /* the walk before issue 16: test_cut_props.c covers keep */
    map_result r;
    map_result_init(&r);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.crossings, 3);
    assert_int_equal(r.snapped, 0);
    assert_int_equal(r.face_splits, 2);
    assert_int_equal(r.edges_cut, 2);
    assert_near(r.cut_length, 2.0, 1e-12);
    assert_int_equal(r.components, 1);
    assert_int_equal(r.gaps, 0);
    assert_int_equal(mesh_count_boundary_loops(&m), 2);
    /* 3 inserted + 1 copy of the middle one (the tips stay single) */
    assert_int_equal(mesh_n_vertices(&m), 25 + 3 + 1);
    assert_on_pattern(&m, &d, nv0, 1e-9);
    /* every face is still a polygon of >= 3 corners lying in the plane */
    for (uint32_t f = 0; f < m.nf; f++)
        assert_true(mesh_face_rest_area(&m, f) > 0.1);
    map_result_free(&r);
    mesh_free(&m);
}

/* The diagonal of a 4x4 quad grid runs through 5 vertices: no crossings,
 * each quad on it split corner to corner, the sheet cut in two. */
static void test_walk_through_vertices(void **state)
{
    (void)state;
    mesh m;
    quad(&m, 4, 4);
    tdoc d;
    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, 0, 0, 4, 4);
    map_options o = ident();
    map_result r;
    map_result_init(&r);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.crossings, 0);
    assert_int_equal(r.snapped, 5);
    assert_int_equal(r.face_splits, 4);
    assert_int_equal(r.edges_cut, 4);
    assert_near(r.cut_length, 4 * sqrt(2.0), 1e-12);
    assert_int_equal(r.components, 2);
    assert_int_equal(mesh_n_faces(&m), 20);
    assert_on_pattern(&m, &d, 25, 1e-9);
    map_result_free(&r);
    mesh_free(&m);
}

/* Along grid lines: a full line cuts the sheet in two, a partial one from
 * vertex to vertex is an interior slit; no vertex or face is added. */
static void test_walk_along_edges(void **state)
{
    (void)state;
    mesh m;
    quad(&m, 4, 4);
    tdoc d;
    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, 0, 2, 4, 2);
    map_options o = ident();
    o.keep = 0; /* the walk before issue 16: test_cut_props.c covers keep */
    map_result r;
    map_result_init(&r);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.crossings, 0);
    assert_int_equal(r.face_splits, 0);
    assert_int_equal(r.edges_cut, 4);
    assert_int_equal(r.components, 2);
    assert_int_equal(mesh_n_faces(&m), 16);
    assert_int_equal(mesh_n_vertices(&m), 30);
    mesh_free(&m);

    quad(&m, 4, 4);
    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, 1, 2, 3, 2);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.crossings, 0);
    assert_int_equal(r.edges_cut, 2);
    assert_int_equal(r.components, 1);
    assert_int_equal(mesh_count_boundary_loops(&m), 2);
    assert_int_equal(mesh_n_vertices(&m), 26); /* the middle vertex split */
    mesh_free(&m);

    /* starting in the middle of an edge and running along it */
    quad(&m, 4, 4);
    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, 0.5, 2, 3, 2);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.crossings, 1);
    assert_int_equal(r.edges_cut, 3);
    assert_near(r.cut_length, 2.5, 1e-12);
    assert_int_equal(r.components, 1);
    assert_on_pattern(&m, &d, 25, 1e-9);
    map_result_free(&r);
    mesh_free(&m);
}

/* From border to border across the faces: starts and ends on border edges
 * (vertices inserted there), cuts the sheet in two. */
static void test_walk_border_to_border(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_trisquare(&m, 4, NULL), KIRI_OK);
    size_t nv0 = m.nv;
    tdoc d;
    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, 0, 1.3, 4, 2.9);
    map_options o = ident();
    o.keep = 0; /* the walk before issue 16: test_cut_props.c covers keep */
    map_result r;
    map_result_init(&r);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.components, 2);
    assert_int_equal(r.gaps, 0);
    assert_true(r.crossings >= 6);
    assert_int_equal(r.edges_cut, r.crossings - 1 + r.snapped);
    assert_on_pattern(&m, &d, nv0, 1e-9);
    /* both pieces together keep the area */
    assert_near(mesh_total_rest_area(&m), 16.0, 1e-9);
    map_result_free(&r);
    mesh_free(&m);
}

/* Two slits crossing (an X) inside the sheet, the second crossing the
 * first's new edge: they meet at one inserted vertex; one hole. */
static void test_walk_crossing_cuts(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_trisquare(&m, 4, NULL), KIRI_OK);
    size_t nv0 = m.nv;
    tdoc d;
    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, 0.3, 2.5, 3.7, 2.6);
    td_seg(&d, SVG_MODE_CUT, 2.35, 0.15, 1.65, 3.85);
    map_options o = ident();
    map_result r;
    map_result_init(&r);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.components, 1);
    assert_int_equal(r.gaps, 0);
    assert_int_equal(mesh_count_boundary_loops(&m), 2);
    assert_on_pattern(&m, &d, nv0, 1e-9);
    map_result_free(&r);
    mesh_free(&m);
}

/* A polyline crossing itself (a loop with a tail), with corners inside faces. */
static void test_walk_self_crossing(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_trisquare(&m, 6, NULL), KIRI_OK);
    tdoc d;
    td_init(&d);
    const double p[] = {0.7, 1.3, 4.6, 4.4, 4.4, 1.2, 1.1, 4.7};
    td_add(&d, SVG_MODE_CUT, 0, 4, p);
    map_options o = ident();
    map_result r;
    map_result_init(&r);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.gaps, 0);
    /* the closed triangle between the crossing and the corners falls out */
    assert_int_equal(r.components, 2);
    map_result_free(&r);
    mesh_free(&m);
}

/* Leaving through the bottom border and coming back: two slits from the
 * border, nothing outside the sheet, no gap reported. */
static void test_walk_leaves_and_reenters(void **state)
{
    (void)state;
    mesh m;
    quad(&m, 4, 4);
    tdoc d;
    td_init(&d);
    const double p[] = {1.5, 2.5, 1.5, -1, 2.5, -1, 2.5, 2.5};
    td_add(&d, SVG_MODE_CUT, 0, 4, p);
    map_options o = ident();
    o.keep = 0; /* the walk before issue 16: test_cut_props.c covers keep */
    map_result r;
    map_result_init(&r);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.crossings, 6);
    assert_int_equal(r.edges_cut, 4);
    assert_int_equal(r.components, 1);
    assert_int_equal(r.gaps, 0);
    assert_int_equal(mesh_count_boundary_loops(&m), 1);
    assert_on_pattern(&m, &d, 25, 1e-9);
    map_result_free(&r);
    mesh_free(&m);
}

/* A closed square loop through the faces cuts a piece out; its corners lie
 * inside faces and become chords. */
static void test_walk_closed_loop(void **state)
{
    (void)state;
    mesh m;
    quad(&m, 4, 4);
    tdoc d;
    td_init(&d);
    const double p[] = {0.5, 0.5, 2.5, 0.5, 2.5, 2.5, 0.5, 2.5};
    td_add(&d, SVG_MODE_CUT, 1, 4, p);
    map_options o = ident();
    o.keep = 0; /* the walk before issue 16: test_cut_props.c covers keep */
    map_result r;
    map_result_init(&r);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.crossings, 8);
    assert_int_equal(r.face_splits, 8);
    assert_int_equal(r.edges_cut, 8);
    assert_int_equal(r.components, 2);
    assert_int_equal(mesh_count_boundary_loops(&m), 3);
    mesh_free(&m);
    map_result_free(&r);
}

/* A line 0.02 above a grid line: snapped onto it with snap 0.05 (no new
 * vertex), crossing the vertical edges with snap 0.01. */
static void test_walk_snap(void **state)
{
    (void)state;
    mesh m;
    quad(&m, 4, 4);
    tdoc d;
    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, -0.5, 1.02, 4.5, 1.02);
    map_options o = ident();
    o.keep = 0; /* the walk before issue 16: test_cut_props.c covers keep */
    map_result r;
    map_result_init(&r);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.crossings, 0);
    assert_int_equal(r.snapped, 5);
    assert_int_equal(r.edges_cut, 4);
    assert_int_equal(r.components, 2);
    mesh_free(&m);

    quad(&m, 4, 4);
    o.snap = 0.01;
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.crossings, 5);
    assert_int_equal(r.snapped, 0);
    assert_int_equal(r.edges_cut, 4);
    assert_int_equal(r.components, 2);
    assert_on_pattern(&m, &d, 25, 1e-9);
    map_result_free(&r);
    mesh_free(&m);
}

/* Cutting an already cut sheet across its slit: the crossing inserts a
 * vertex on each lip and the new cut joins through them. */
static void test_walk_across_existing_cut(void **state)
{
    (void)state;
    mesh m;
    quad(&m, 4, 4);
    tdoc d;
    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, 0.5, 2, 3.5, 2.0);
    map_options o = ident();
    map_result r;
    map_result_init(&r);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.components, 1);
    /* now a vertical cut from the bottom border to the top one, crossing
     * the slit's lips inside the edge (2.5, 2) */
    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, 2.5, -1, 2.5, 5);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.gaps, 0);
    assert_int_equal(r.components, 2);
    map_result_free(&r);
    mesh_free(&m);
}

/* A hinged sheet: neighbouring squares' edges coincide but are separate
 * boundary edges. A line across a row of squares crosses each pair of
 * coincident edges at one point (two inserted vertices) and splits every
 * square it crosses; the rows above and below then hang on separate hinges. */
static void test_walk_hinged_sheet(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_hinged_quad(&m, 4, 4, NULL), KIRI_OK);
    size_t nv0 = m.nv;
    tdoc d;
    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, -1, 1.5, 5, 1.5);
    map_options o = ident();
    map_result r;
    map_result_init(&r);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.crossings, 8); /* 2 at the borders + 2 x 3 between squares */
    assert_int_equal(r.face_splits, 4);
    assert_int_equal(r.edges_cut, 4);
    assert_int_equal(r.gaps, 0);
    assert_int_equal(r.components, 2);
    assert_int_equal(mesh_n_faces(&m), 20);
    assert_on_pattern(&m, &d, nv0, 1e-9);
    map_result_free(&r);
    mesh_free(&m);
}

/* Triangles at 60 degrees (hex): a slanted slit through faces and a fold
 * along a row of edges. */
static void test_walk_hex(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_hex(&m, 5, NULL), KIRI_OK);
    size_t nv0 = m.nv;
    tdoc d;
    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, -2.5, -1.4433756729740643, 1.5, 2.0207259421636903);
    td_seg(&d, SVG_MODE_FOLD, -4, 0, 4, 0); /* along the row of edges through the centre */
    map_options o = ident();
    o.keep = 0; /* the walk before issue 16: test_cut_props.c covers keep */
    map_result r;
    map_result_init(&r);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.components, 1);
    assert_int_equal(r.gaps, 0);
    assert_int_equal(mesh_count_boundary_loops(&m), 2);
    /* the fold: 8 unit edges from -4 to 4, less the one the cut crosses (split) */
    assert_true(r.creases >= 8 && r.creases <= 9);
    assert_on_pattern(&m, &d, nv0, 1e-9);
    map_result_free(&r);
    mesh_free(&m);
}

/* Fold: the edges are inserted and marked, nothing is cut. */
static void test_fold_creases(void **state)
{
    (void)state;
    mesh m;
    quad(&m, 4, 4);
    tdoc d;
    td_init(&d);
    td_seg(&d, SVG_MODE_FOLD, 0, 2, 4, 2);
    map_options o = ident();
    o.keep = 0; /* the walk before issue 16: test_cut_props.c covers keep */
    map_result r;
    map_result_init(&r);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.creases, 4);
    assert_int_equal(r.edges_cut, 0);
    assert_int_equal(r.components, 1);
    assert_int_equal(count_eflag(&m, MESH_EF_CREASE), 4);
    assert_int_equal(mesh_count_boundary_loops(&m), 1);
    mesh_free(&m);

    mesh_init(&m);
    assert_int_equal(mesh_gen_trisquare(&m, 4, NULL), KIRI_OK);
    size_t nv0 = m.nv;
    td_init(&d);
    td_seg(&d, SVG_MODE_FOLD, 0, 0.7, 4, 3.1);
    td_seg(&d, SVG_MODE_CUT, 0.5, 3.5, 3.5, 0.5); /* a cut crossing the fold */
    apply_ok(&m, &d, &o, &r);
    assert_true(r.creases >= 4);
    assert_int_equal(count_eflag(&m, MESH_EF_CREASE), r.creases);
    assert_int_equal(r.components, 1);
    assert_int_equal(mesh_count_boundary_loops(&m), 2);
    assert_on_pattern(&m, &d, nv0, 1e-9);
    /* no crease edge is a cut edge */
    for (uint32_t e = 0; e < mesh_edge_slots(&m); e++)
        if (m.eflags[e] & MESH_EF_CREASE)
            assert_false(m.eflags[e] & MESH_EF_CUT);
    map_result_free(&r);
    mesh_free(&m);
}

/* Two curves that cross meet at a vertex on both (walk mode keeping the
 * drawing: a vertex the first curve moved onto itself slides along it to
 * the crossing, rather than the second curve snapping to it). */
static void test_crossing_curves_meet(void **state)
{
    (void)state;
    const double segs[3][8] = {{0, 0.7, 4, 3.1, 0.5, 3.5, 3.5, 0.5},
                               {0.3, 1.02, 3.7, 1.02, 1.03, 0.2, 1.03, 3.8},
                               {0.2, 0.2, 3.8, 3.75, 0.2, 3.8, 3.8, 0.3}};
    for (int k = 0; k < 3; k++) {
        mesh m;
        mesh_init(&m);
        assert_int_equal(mesh_gen_trisquare(&m, 4, NULL), KIRI_OK);
        size_t nv0 = m.nv;
        tdoc d;
        td_init(&d);
        const double *s = segs[k];
        td_seg(&d, SVG_MODE_FOLD, s[0], s[1], s[2], s[3]);
        td_seg(&d, SVG_MODE_CUT, s[4], s[5], s[6], s[7]);
        map_options o = ident();
        map_result r;
        map_result_init(&r);
        apply_ok(&m, &d, &o, &r);
        assert_on_pattern(&m, &d, nv0, 0.1); /* L = 1: the Hausdorff target */
        /* the crossing point of the two segments is a vertex */
        double ex = s[2] - s[0], ey = s[3] - s[1], fx = s[6] - s[4], fy = s[7] - s[5];
        double den = ex * fy - ey * fx;
        double t = ((s[4] - s[0]) * fy - (s[5] - s[1]) * fx) / den;
        double x[2] = {s[0] + t * ex, s[1] + t * ey};
        uint32_t v = mesh_nearest_rest_vertex(&m, x);
        double dv = hypot(m.rest[2 * v] - x[0], m.rest[2 * v + 1] - x[1]);
        if (!(dv < 1e-9))
            fail_msg("case %d: the crossing (%g %g) is %g from the nearest vertex", k, x[0], x[1],
                     dv);
        map_result_free(&r);
        mesh_free(&m);
    }
}

/* The outline mode crops the sheet: a quad sheet cropped to a drawn disc is
 * one component whose boundary lies within 0.1 L of the circle, with the
 * disc's area; a fix shape inside keeps its vertices (renumbered). */
static void test_outline_crop(void **state)
{
    (void)state;
    for (int keep = 0; keep < 2; keep++) {
        mesh m;
        quad(&m, 20, 20); /* L = 1 */
        tdoc d;
        td_init(&d);
        double p[128];
        const double R = 7.3, cx = 10.2, cy = 9.9;
        for (int i = 0; i < 64; i++) {
            p[2 * i] = cx + R * cos(2 * M_PI * i / 64);
            p[2 * i + 1] = cy + R * sin(2 * M_PI * i / 64);
        }
        td_add(&d, SVG_MODE_OUTLINE, 1, 64, p);
        const double fix[] = {9, 9, 11, 9, 11, 11, 9, 11};
        td_add(&d, SVG_MODE_FIX, 1, 4, fix);
        map_options o = ident();
        o.keep = keep;
        map_result r;
        map_result_init(&r);
        apply_ok(&m, &d, &o, &r);
        assert_int_equal(r.components, 1);
        assert_int_equal(mesh_count_components(&m), 1);
        assert_int_equal(mesh_count_boundary_loops(&m), 1);
        assert_int_equal(mesh_validate(&m, NULL), KIRI_OK);
        assert_true(mesh_is_compact(&m));
        for (uint32_t v = 0; v < m.nv; v++) {
            const double *q = &m.rest[2 * v];
            double rv = hypot(q[0] - cx, q[1] - cy);
            assert_true(rv < R + 0.1);
            if (mesh_vertex_is_boundary(&m, v) && !(fabs(rv - R) < 0.1))
                fail_msg("keep %d: boundary vertex %u (%g %g) is %g off the circle", keep, v,
                         q[0], q[1], fabs(rv - R));
        }
        double area = mesh_total_rest_area(&m), want = M_PI * R * R;
        if (!(fabs(area - want) < 0.02 * want))
            fail_msg("keep %d: area %g, the disc's %g", keep, area, want);
        assert_int_equal(r.n_fixed, 9); /* the 3 x 3 grid points in the square */
        for (size_t i = 0; i < r.n_fixed; i++) {
            assert_true(r.fixed[i] < m.nv);
            assert_true(m.vflags[r.fixed[i]] & MESH_VF_FIXED);
        }
        map_result_free(&r);
        mesh_free(&m);
    }
}

/* Fix and handle regions, carried through the cut. */
static void test_fix_handle_selection(void **state)
{
    (void)state;
    mesh m;
    quad(&m, 4, 4);
    tdoc d;
    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, 0, 2, 3, 2);
    const double fix[] = {-0.2, -0.2, 0.2, -0.2, 0.2, 4.2, -0.2, 4.2};
    td_add(&d, SVG_MODE_FIX, 1, 4, fix);
    const double hd[] = {1.9, 1.9, 2.1, 1.9, 2.1, 2.1, 1.9, 2.1};
    td_add(&d, SVG_MODE_HANDLE, 1, 4, hd);
    map_options o = ident();
    map_result r;
    map_result_init(&r);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.components, 1);
    /* the left column: 5 vertices, (0,2) split in two */
    assert_int_equal(r.n_fixed, 6);
    for (size_t i = 0; i < r.n_fixed; i++) {
        assert_near(m.rest[2 * r.fixed[i]], 0.0, 1e-12);
        assert_true(m.vflags[r.fixed[i]] & MESH_VF_FIXED);
        if (i)
            assert_true(r.fixed[i] > r.fixed[i - 1]);
    }
    /* (2,2) lies on the slit: both copies */
    assert_int_equal(r.n_handles, 2);
    for (size_t i = 0; i < 2; i++) {
        assert_near(m.rest[2 * r.handles[i]], 2.0, 1e-12);
        assert_near(m.rest[2 * r.handles[i] + 1], 2.0, 1e-12);
        assert_true(m.vflags[r.handles[i]] & MESH_VF_HANDLE);
    }
    map_result_free(&r);
    mesh_free(&m);

    /* even-odd: a ring with a hole selects only the ring */
    quad(&m, 4, 4);
    td_init(&d);
    const double outer[] = {0.5, 0.5, 3.5, 0.5, 3.5, 3.5, 0.5, 3.5};
    const double inner[] = {1.5, 1.5, 2.5, 1.5, 2.5, 2.5, 1.5, 2.5};
    td_add(&d, SVG_MODE_FIX, 1, 4, outer);
    td_add(&d, SVG_MODE_FIX, 1, 4, inner);
    d.sh[1].elem = d.sh[0].elem; /* two subpaths of one element */
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.n_fixed, 8); /* the 3x3 block around the centre minus (2,2) */
    for (size_t i = 0; i < r.n_fixed; i++)
        assert_false(m.rest[2 * r.fixed[i]] == 2.0 && m.rest[2 * r.fixed[i] + 1] == 2.0);
    map_result_free(&r);
    mesh_free(&m);
}

/* Random polylines (open and closed, corners anywhere, leaving the sheet,
 * crossing each other) on every kind of sheet: the result validates, no
 * gap is left inside the sheet, and every inserted vertex lies on a curve
 * (or within snap of an open end, which may be moved onto an edge). */
static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static double rnd(void) { return fixture_urand(&rng_state); }

/* The shapes of a failing random case, for replaying it. */
static void dump_shapes(const tdoc *d)
{
    for (size_t k = 0; k < d->doc.nshapes; k++) {
        print_message("shape %zu mode %d closed %d:", k, d->sh[k].mode, d->sh[k].closed);
        for (size_t i = 0; i < d->sh[k].npts; i++)
            print_message(" %.17g %.17g", d->sh[k].pts[2 * i], d->sh[k].pts[2 * i + 1]);
        print_message("\n");
    }
}

static void test_walk_random(void **state)
{
    (void)state;
    static const struct {
        const char *gen;
        long p[2];
        size_t np;
    } sheets[] = {{"quad", {6, 5}, 2},      {"trisquare", {6, 0}, 1}, {"hex", {4, 0}, 1},
                  {"trirect", {6, 5}, 2},   {"hinged-quad", {5, 5}, 2},
                  {"hinged-hex", {3, 0}, 1}};
    size_t runs = 0, total_cross = 0;
    for (size_t g = 0; g < sizeof sheets / sizeof sheets[0]; g++)
        for (int trial = 0; trial < 200; trial++) {
            mesh m;
            mesh_init(&m);
            assert_int_equal(mesh_gen_by_name(sheets[g].gen, sheets[g].p, sheets[g].np, &m, NULL),
                             KIRI_OK);
            double lo[2], hi[2];
            mesh_rest_bbox(&m, lo, hi);
            size_t nv0 = m.nv;
            tdoc d;
            td_init(&d);
            int nshapes = 1 + (int)(rnd() * 3);
            for (int k = 0; k < nshapes; k++) {
                double p[2 * 6];
                size_t n = 2 + (size_t)(rnd() * 5);
                for (size_t i = 0; i < n; i++) {
                    p[2 * i] = lo[0] - 1 + rnd() * (hi[0] - lo[0] + 2);
                    p[2 * i + 1] = lo[1] - 1 + rnd() * (hi[1] - lo[1] + 2);
                }
                int closed = n >= 3 && rnd() < 0.3;
                td_add(&d, rnd() < 0.8 ? SVG_MODE_CUT : SVG_MODE_FOLD, closed, n, p);
            }
            map_options o = ident();
    o.keep = 0; /* the walk before issue 16: test_cut_props.c covers keep */
            map_result r;
            map_result_init(&r);
            kiri_error err = {0};
            double snap = o.snap * mesh_mean_edge_rest_length(&m);
            double area0 = mesh_total_rest_area(&m);
            int rc = apply1(&m, &d, &o, &r, &err);
            if (rc == KIRI_ERR_RANGE) { /* every curve missed: allowed, mesh unchanged */
                assert_int_equal(m.nv, nv0);
                mesh_free(&m);
                continue;
            }
            if (rc)
                fail_msg("%s trial %d: %s", sheets[g].gen, trial, err.message);
            assert_valid(&m);
            /* splitting and cutting move nothing: the faces tile the same area */
            assert_near(mesh_total_rest_area(&m), area0, 1e-9 * area0);
            for (uint32_t f = 0; f < m.nf; f++) /* no degenerate face */
                if (!mesh_face_deleted(&m, f) && !(mesh_face_rest_area(&m, f) > 1e-9)) {
                    dump_shapes(&d);
                    fail_msg("%s trial %d: face %u has rest area %g", sheets[g].gen, trial, f,
                             mesh_face_rest_area(&m, f));
                }
            if (r.gaps) {
                dump_shapes(&d);
                fail_msg("%s trial %d: %zu gaps", sheets[g].gen, trial, r.gaps);
            }
            for (uint32_t v = (uint32_t)nv0; v < m.nv; v++) {
                const double *q = &m.rest[2 * v];
                uint32_t near = mesh_nearest_rest_vertex(&m, q);
                if (near < nv0 && m.rest[2 * near] == q[0] && m.rest[2 * near + 1] == q[1])
                    continue;
                double dist = dist_to_doc(&d, q), end = INFINITY;
                for (size_t k = 0; k < d.doc.nshapes; k++)
                    for (size_t i = 0; !d.sh[k].closed && i < d.sh[k].npts;
                         i += d.sh[k].npts - 1)
                        end = fmin(end, hypot(d.sh[k].pts[2 * i] - q[0],
                                              d.sh[k].pts[2 * i + 1] - q[1]));
                if (!(dist < 1e-9 || (end <= snap + 1e-9 && dist <= snap + 1e-9))) {
                    dump_shapes(&d);
                    fail_msg("%s trial %d: vertex %u (%g %g) %g off the curves", sheets[g].gen,
                             trial, v, q[0], q[1], dist);
                }
            }
            total_cross += r.crossings;
            runs++;
            map_result_free(&r);
            mesh_free(&m);
        }
    assert_true(runs > 200);
    assert_true(total_cross > 1000);
}

/* ---- clamp --------------------------------------------------------------- */

static double path_length(const mesh *m, const uint32_t *e, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += mesh_edge_rest_length(m, e[i]);
    return s;
}

/* On a W x W quad grid the diagonal clamps to a staircase of length 2W
 * whose vertices all lie within one cell of the diagonal. */
static void test_clamp_staircase(void **state)
{
    (void)state;
    for (long W = 2; W <= 16; W *= 2) {
        mesh m;
        quad(&m, W, W);
        const double p[] = {0, 0, (double)W, (double)W};
        uint32_t *e = NULL;
        size_t n = 0;
        kiri_error err = {0};
        assert_int_equal(map_clamp_polyline(&m, p, 2, 0, 1.0, &e, &n, &err), KIRI_OK);
        assert_int_equal(n, 2 * W);
        assert_near(path_length(&m, e, n), 2.0 * (double)W, 1e-12);
        /* consecutive edges share a vertex, and every vertex hugs the diagonal */
        for (size_t i = 0; i < n; i++) {
            for (int k = 0; k < 2; k++) {
                const double *r = &m.rest[2 * m.he_to[2 * e[i] + k]];
                assert_within_at(i, r[0], r[1], 1.0 + 1e-12);
            }
            if (i) {
                uint32_t a0 = m.he_to[2 * e[i - 1]], a1 = m.he_to[2 * e[i - 1] + 1];
                uint32_t b0 = m.he_to[2 * e[i]], b1 = m.he_to[2 * e[i] + 1];
                assert_true(a0 == b0 || a0 == b1 || a1 == b0 || a1 == b1);
            }
        }
        kiri_free(e);

        /* through map_apply: no new vertex, the sheet cut in two */
        tdoc d;
        td_init(&d);
        td_seg(&d, SVG_MODE_CLAMP, 0, 0, (double)W, (double)W);
        map_options o = ident();
        map_result r;
        map_result_init(&r);
        apply_ok(&m, &d, &o, &r);
        assert_int_equal(r.crossings, 0);
        assert_int_equal(r.components, 2);
        assert_true(r.edges_cut >= (size_t)(2 * W - 2) && r.edges_cut <= (size_t)(2 * W));
        /* what clamping costs: the staircase's corners lie sqrt(1/2) L off
         * the diagonal */
        assert_near(r.clamp_deviation, sqrt(0.5), 1e-12);
        assert_int_equal(r.clamped, 1);
        map_result_free(&r);
        mesh_free(&m);

        /* along a row of edges the clamp is the drawing */
        quad(&m, W, W);
        td_init(&d);
        td_seg(&d, SVG_MODE_CLAMP, 0, 1, (double)W, 1);
        map_result_init(&r);
        apply_ok(&m, &d, &o, &r);
        assert_near(r.clamp_deviation, 0, 1e-12);
        map_result_free(&r);
        mesh_free(&m);
    }
}

/* On a triangle mesh a curve (a circle, as a 48-gon) clamps to a closed path
 * whose vertices stay within one edge length of the curve. */
static void test_clamp_triangles_near_curve(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_hex(&m, 8, NULL), KIRI_OK);
    tdoc d;
    td_init(&d);
    double p[96];
    for (int i = 0; i < 48; i++) {
        p[2 * i] = 4.3 * cos(2 * M_PI * i / 48) + 0.2;
        p[2 * i + 1] = 4.3 * sin(2 * M_PI * i / 48) - 0.1;
    }
    td_add(&d, SVG_MODE_CLAMP, 1, 48, p);
    uint32_t *e = NULL;
    size_t n = 0;
    assert_int_equal(map_clamp_polyline(&m, p, 48, 1, 1.0, &e, &n, NULL), KIRI_OK);
    assert_true(n > 20);
    for (size_t i = 0; i < n; i++)
        for (int k = 0; k < 2; k++)
            assert_true(dist_to_shape(&d.sh[0], &m.rest[2 * m.he_to[2 * e[i] + k]]) <= 1.0);
    kiri_free(e);

    map_options o = ident();
    map_result r;
    map_result_init(&r);
    size_t nv0 = mesh_n_vertices(&m);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.crossings, 0);
    assert_int_equal(r.components, 2); /* the disc inside falls out */
    assert_true(mesh_n_vertices(&m) > nv0);
    map_result_free(&r);
    mesh_free(&m);
}

/* Two squares apart: a clamp curve jumping from one to the other fails,
 * naming the shape and leg, and leaves the mesh alone. */
static void test_clamp_disconnected_leg(void **state)
{
    (void)state;
    mesh a, b, m;
    quad(&a, 2, 2);
    quad(&b, 2, 2);
    for (size_t v = 0; v < b.nv; v++) {
        b.rest[2 * v] += 5;
        b.x[3 * v] += 5;
    }
    const mesh *both[2] = {&a, &b};
    mesh_init(&m);
    assert_int_equal(mesh_combine(both, 2, &m, NULL, NULL), KIRI_OK);
    mesh_free(&a);
    mesh_free(&b);
    tdoc d;
    td_init(&d);
    const double p[] = {0.1, 1, 1.9, 1, 5.1, 1};
    td_add(&d, SVG_MODE_CLAMP, 0, 3, p);
    map_options o = ident();
    map_result r;
    map_result_init(&r);
    snapshot s;
    snap_take(&s, &m);
    kiri_error err = {0};
    assert_int_equal(apply1(&m, &d, &o, &r, &err), KIRI_ERR_TOPOLOGY);
    assert_string_equal(err.file, "test.svg");
    assert_int_equal(err.line, 10);
    assert_non_null(strstr(err.message, "clamp path 's0'"));
    assert_non_null(strstr(err.message, "leg 2"));
    snap_check_free(&s, &m);
    assert_valid(&m);
    mesh_free(&m);
}

/* ---- fit, errors ---------------------------------------------------------- */

static void test_fit(void **state)
{
    (void)state;
    mesh m;
    quad(&m, 4, 4);
    svg_doc doc;
    memset(&doc, 0, sizeof doc);
    doc.vb_x = 10;
    doc.vb_y = 20;
    doc.vb_w = 100;
    doc.vb_h = 50;
    double t[6];
    assert_int_equal(map_fit(&m, &doc, NULL, t, NULL), KIRI_OK);
    /* scale 0.04, centred vertically: user (10,20) -> (0,3), (110,70) -> (4,1) */
    assert_near(t[0] * 10 + t[2] * 20 + t[4], 0.0, 1e-12);
    assert_near(t[1] * 10 + t[3] * 20 + t[5], 3.0, 1e-12);
    assert_near(t[0] * 110 + t[2] * 70 + t[4], 4.0, 1e-12);
    assert_near(t[1] * 110 + t[3] * 70 + t[5], 1.0, 1e-12);
    doc.vb_w = doc.vb_h = 0;
    kiri_error err = {0};
    assert_int_equal(map_fit(&m, &doc, NULL, t, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "viewBox"));
    map_options o = map_options_default();
    o.has_transform = 1;
    memset(o.transform, 0, sizeof o.transform);
    assert_int_equal(map_fit(&m, &doc, &o, t, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "singular"));
    mesh_free(&m);
}

/* Bad input leaves the mesh unchanged: an open fix shape, a pattern off the
 * sheet, bad options; a cut shape earlier in the same apply is not kept. */
static void test_errors_leave_mesh_unchanged(void **state)
{
    (void)state;
    mesh m;
    quad(&m, 4, 4);
    map_options o = ident();
    map_result r;
    map_result_init(&r);
    snapshot s;
    kiri_error err = {0};

    tdoc d;
    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, 0, 1.5, 4, 1.5);
    const double open_fix[] = {0, 0, 1, 0, 1, 1};
    td_add(&d, SVG_MODE_FIX, 0, 3, open_fix);
    snap_take(&s, &m);
    assert_int_equal(apply1(&m, &d, &o, &r, &err), KIRI_ERR_INVALID);
    assert_int_equal(err.line, 11);
    assert_non_null(strstr(err.message, "not closed"));
    snap_check_free(&s, &m);

    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, 10, 10, 12, 13);
    td_seg(&d, SVG_MODE_FOLD, -1, -1, -3, 2);
    snap_take(&s, &m);
    assert_int_equal(apply1(&m, &d, &o, &r, &err), KIRI_ERR_RANGE);
    assert_string_equal(err.file, "test.svg");
    assert_non_null(strstr(err.message, "misses the sheet"));
    snap_check_free(&s, &m);

    /* one shape off the sheet among others is only counted */
    td_seg(&d, SVG_MODE_CUT, 1, 0, 1, 4);
    apply_ok(&m, &d, &o, &r);
    assert_int_equal(r.missed, 2);
    assert_int_equal(r.components, 2);
    mesh_free(&m);

    quad(&m, 4, 4);
    o.snap = -1;
    snap_take(&s, &m);
    assert_int_equal(apply1(&m, &d, &o, &r, &err), KIRI_ERR_RANGE);
    snap_check_free(&s, &m);
    assert_valid(&m);
    map_result_free(&r);
    mesh_free(&m);
}

/* Every allocation failure leaves the mesh unchanged and valid. */
static void test_alloc_failures(void **state)
{
    (void)state;
    tdoc d;
    td_init(&d);
    td_seg(&d, SVG_MODE_CUT, 0.3, 2.1, 3.7, 2.3);
    td_seg(&d, SVG_MODE_CLAMP, 2, 0, 2, 4);
    td_seg(&d, SVG_MODE_FOLD, 0.5, 0.5, 3.5, 1.5);
    const double fix[] = {-0.2, -0.2, 0.2, -0.2, 0.2, 4.2, -0.2, 4.2};
    td_add(&d, SVG_MODE_FIX, 1, 4, fix);
    map_options o = ident();
    int done = 0;
    for (long n = 0; n < 5000 && !done; n++) {
        mesh m;
        mesh_init(&m);
        assert_int_equal(mesh_gen_trisquare(&m, 4, NULL), KIRI_OK);
        snapshot s;
        snap_take(&s, &m);
        map_result r;
        map_result_init(&r);
        kiri_alloc_fail_after(n);
        int rc = apply1(&m, &d, &o, &r, NULL);
        kiri_alloc_fail_after(-1);
        if (rc == KIRI_OK) {
            done = 1;
            assert_valid(&m);
            assert_int_equal(r.components, 2);
            free(s.rest);
            free(s.x);
        } else {
            assert_int_equal(rc, KIRI_ERR_NOMEM);
            snap_check_free(&s, &m);
            assert_valid(&m);
        }
        map_result_free(&r);
        mesh_free(&m);
    }
    assert_true(done);
}

/* ---- through the SVG reader ---------------------------------------------- */

static void test_svg_fitted(void **state)
{
    (void)state;
    const char *text = "<svg xmlns='http://www.w3.org/2000/svg' viewBox='0 0 100 100'>\n"
                       "<path d='M 0 30 L 100 30' stroke='red'/>\n"
                       "<path d='M 50 0 L 50 30' stroke='blue'/>\n"
                       "</svg>\n";
    svg_doc *doc = NULL;
    kiri_error err = {0};
    assert_int_equal(svg_parse_memory(text, strlen(text), "t.svg", NULL, &doc, &err), KIRI_OK);
    mesh m;
    quad(&m, 10, 10);
    const svg_doc *docs[1] = {doc};
    map_result r;
    map_result_init(&r);
    assert_int_equal(map_apply(&m, docs, NULL, 1, NULL, &r, &err), KIRI_OK);
    assert_valid(&m);
    /* y = 30 in SVG (down) is y = 7 on the sheet (up) */
    assert_int_equal(r.crossings, 0);
    assert_int_equal(r.edges_cut, 10);
    assert_int_equal(r.components, 2);
    assert_int_equal(r.creases, 3); /* (5,10)-(5,7): 3 interior edges */
    for (uint32_t e = 0; e < mesh_edge_slots(&m); e++)
        if (m.eflags[e] & MESH_EF_CUT)
            for (int k = 0; k < 2; k++)
                assert_near(m.rest[2 * m.he_to[2 * e + k] + 1], 7.0, 1e-12);
    map_result_free(&r);
    svg_doc_free(&doc);
    mesh_free(&m);
}

/* map_read_svg flattens at tolerance * L on the sheet: a circle read for a
 * finer mesh gets more points, and stays within the tolerance of the true
 * circle in the rest plane. */
static void test_read_svg_tolerance(void **state)
{
    (void)state;
    char path[] = "/tmp/kiri_test_map_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    const char *text = "<svg xmlns='http://www.w3.org/2000/svg' viewBox='0 0 100 100'>"
                       "<circle cx='50' cy='50' r='40' stroke='red' fill='none'/></svg>\n";
    assert_int_equal(write(fd, text, strlen(text)), (ssize_t)strlen(text));
    close(fd);
    size_t npts[2];
    for (int k = 0; k < 2; k++) {
        mesh m;
        quad(&m, k ? 80 : 10, k ? 80 : 10);
        map_options o = map_options_default();
        svg_doc *doc = NULL;
        kiri_error err = {0};
        if (map_read_svg(&m, path, NULL, &o, &doc, &err))
            fail_msg("%s: %s", err.file, err.message);
        assert_int_equal(doc->nshapes, 1);
        npts[k] = doc->shapes[0].npts;
        double t[6];
        assert_int_equal(map_fit(&m, doc, &o, t, NULL), KIRI_OK);
        double scale = t[0], tol = o.tolerance * mesh_mean_edge_rest_length(&m);
        double R = 40 * scale, c = 50 * scale;
        const svg_shape *sh = &doc->shapes[0];
        for (size_t i = 0; i < sh->npts; i++) { /* points and chord midpoints */
            const double *a = &sh->pts[2 * i], *b = &sh->pts[2 * ((i + 1) % sh->npts)];
            double ma = hypot(a[0] * scale - c, a[1] * scale - c) - R;
            double mx = 0.5 * (a[0] + b[0]) * scale - c, my = 0.5 * (a[1] + b[1]) * scale - c;
            assert_within_at(i, ma, 0, tol + 1e-9);
            assert_within_at(i, hypot(mx, my), R, tol + 1e-9);
        }
        svg_doc_free(&doc);
        mesh_free(&m);
    }
    unlink(path);
    assert_true(npts[1] > npts[0]);
}

/* Many segments on a big mesh: a spiral of 4000 segments on 90k quads. */
static void test_walk_many_segments(void **state)
{
    (void)state;
    mesh m;
    quad(&m, 300, 300);
    size_t n = 4000;
    double *p = malloc(2 * n * sizeof *p);
    for (size_t i = 0; i < n; i++) {
        double a = 0.01 * (double)i, rr = 5 + 0.0355 * (double)i;
        p[2 * i] = 150 + rr * cos(a);
        p[2 * i + 1] = 150 + rr * sin(a);
    }
    svg_shape sh;
    memset(&sh, 0, sizeof sh);
    sh.mode = SVG_MODE_CUT;
    sh.npts = n;
    sh.pts = p;
    sh.tag = "path";
    svg_doc doc;
    memset(&doc, 0, sizeof doc);
    doc.nshapes = 1;
    doc.shapes = &sh;
    const svg_doc *docs[1] = {&doc};
    map_options o = ident();
    o.keep = 0; /* the walk before issue 16: test_cut_props.c covers keep */
    map_result r;
    map_result_init(&r);
    clock_t t0 = clock();
    kiri_error err = {0};
    assert_int_equal(map_apply(&m, docs, NULL, 1, &o, &r, &err), KIRI_OK);
    double secs = (double)(clock() - t0) / CLOCKS_PER_SEC;
    print_message("spiral: %zu segments, %zu crossings, %zu edges cut on 90000 quads: %.3f s\n",
                  n - 1, r.crossings, r.edges_cut, secs);
    assert_valid(&m);
    assert_int_equal(r.components, 1);
    assert_int_equal(r.gaps, 0);
    assert_true(r.crossings > 1000);
    /* ~0.1 s here, ~0.15 s under ASan: a per-segment scan of the mesh or a
     * per-split copy would take far longer */
    assert_true(secs < 5.0);
    free(p);
    map_result_free(&r);
    mesh_free(&m);
}

/* The error contract (base/error.h): a public function clears err on entry,
 * so a reused record that held a failure reads KIRI_OK after a success. */
static void test_error_cleared_on_success(void **state)
{
    (void)state;
    mesh m;
    quad(&m, 4, 4);
    kiri_error err;
    double t[6];
    tdoc d;
    td_init(&d);
    kiri_error_set(&err, KIRI_ERR_RANGE, "old.svg", 7, 3, "an earlier failure");
    assert_int_equal(map_fit(&m, &d.doc, NULL, t, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    assert_string_equal(err.file, "");

    td_seg(&d, SVG_MODE_CUT, 0.5, 2.5, 3.5, 2.5);
    map_options o = ident();
    map_result r;
    map_result_init(&r);
    kiri_error_set(&err, KIRI_ERR_RANGE, "old.svg", 7, 3, "an earlier failure");
    assert_int_equal(apply1(&m, &d, &o, &r, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    assert_string_equal(err.message, "");
    map_result_free(&r);

    const double p[4] = {0, 0, 4, 0};
    uint32_t *e = NULL;
    size_t n = 0;
    kiri_error_set(&err, KIRI_ERR_RANGE, "old.svg", 7, 3, "an earlier failure");
    assert_int_equal(map_clamp_polyline(&m, p, 2, 0, 1.0, &e, &n, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    assert_int_equal(n, 4);
    kiri_free(e);
    mesh_free(&m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_error_cleared_on_success),
        cmocka_unit_test(test_walk_interior),
        cmocka_unit_test(test_walk_through_vertices),
        cmocka_unit_test(test_walk_along_edges),
        cmocka_unit_test(test_walk_border_to_border),
        cmocka_unit_test(test_walk_crossing_cuts),
        cmocka_unit_test(test_walk_self_crossing),
        cmocka_unit_test(test_walk_leaves_and_reenters),
        cmocka_unit_test(test_walk_closed_loop),
        cmocka_unit_test(test_walk_snap),
        cmocka_unit_test(test_walk_across_existing_cut),
        cmocka_unit_test(test_walk_hinged_sheet),
        cmocka_unit_test(test_walk_hex),
        cmocka_unit_test(test_walk_random),
        cmocka_unit_test(test_fold_creases),
        cmocka_unit_test(test_crossing_curves_meet),
        cmocka_unit_test(test_outline_crop),
        cmocka_unit_test(test_fix_handle_selection),
        cmocka_unit_test(test_clamp_staircase),
        cmocka_unit_test(test_clamp_triangles_near_curve),
        cmocka_unit_test(test_clamp_disconnected_leg),
        cmocka_unit_test(test_fit),
        cmocka_unit_test(test_errors_leave_mesh_unchanged),
        cmocka_unit_test(test_alloc_failures),
        cmocka_unit_test(test_svg_fitted),
        cmocka_unit_test(test_read_svg_tolerance),
        cmocka_unit_test(test_walk_many_segments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
