/* test_physics_sets.c - named constraint sets on chosen parts of a sheet:
 * what each type builds, that a material's sets are physics_build, that a
 * region's pull does not depend on the resolution, and the live changes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/alloc.h"
#include "fixtures.h"
#include "mesh/mesh.h"
#include "mesh/mesh_gen.h"
#include "physics/physics.h"
#include "physics/physics_measure.h"
#include "physics/physics_sets.h"
#include "solver/solver.h"

#include <math.h>
#include <string.h>

/* A vertex mask of m: 1 where lo <= rest u <= hi (and any v). */
static unsigned char *mask_u(const mesh *m, double lo, double hi)
{
    unsigned char *v = kiri_calloc(m->nv, 1);
    assert_non_null(v);
    for (size_t k = 0; k < m->nv; k++)
        v[k] = m->rest[2 * k] >= lo - 1e-12 && m->rest[2 * k] <= hi + 1e-12;
    return v;
}

static void solve(pd_solver *pd, pd_report *rep)
{
    pd_settings s;
    pd_settings_default(&s);
    kiri_error err = {0};
    if (pd_solve(pd, &s, rep, &err))
        fail_msg("pd_solve: %s", err.message);
}

/* A solver over m started at its own positions, and m's measures. */
static pd_solver *new_solver(const mesh *m, physics_measures *rm)
{
    kiri_error err = {0};
    if (physics_measures_init(rm, m, &err))
        fail_msg("physics_measures_init: %s", err.message);
    pd_solver *pd = physics_solver_new(m, m->x, &err);
    if (!pd)
        fail_msg("physics_solver_new: %s", err.message);
    return pd;
}

/* physics_set_add that must succeed; returns the number of terms. */
static size_t add_ok(pd_solver *pd, const mesh *m, const physics_measures *rm, const physics_set *s,
                     const physics_selection *sel, physics_set_built *b)
{
    kiri_error err = {0};
    if (physics_set_add(pd, m, rm, m->x, s, sel, b, &err))
        fail_msg("physics_set_add %s: %s", physics_set_type_name(s->type), err.message);
    assert_int_equal(b->type, s->type);
    return b->n;
}

/* The area-weighted mean of the built set's vertices at positions x. */
static void set_centroid(const physics_set_built *b, const physics_measures *rm, const double *x,
                         double c[3])
{
    c[0] = c[1] = c[2] = 0;
    for (size_t k = 0; k < b->nverts; k++)
        for (int a = 0; a < 3; a++)
            c[a] += rm->vertex[b->verts[k]] / b->area * x[3 * (size_t)b->verts[k] + a];
}

static void test_names(void **state)
{
    (void)state;
    const char *want[] = {"fixed", "handle", "edge-strain", "triangle-strain", "area",
                          "bending", "rectangle", "parallelogram", "plane"};
    for (int t = 0; t < PHYSICS_SET_COUNT; t++)
        assert_string_equal(physics_set_type_name((physics_set_type)t), want[t]);
    assert_true(physics_set_type_has_range(PHYSICS_SET_EDGE_STRAIN));
    assert_true(physics_set_type_has_range(PHYSICS_SET_BENDING));
    assert_false(physics_set_type_has_range(PHYSICS_SET_HANDLE));
    assert_false(physics_set_type_has_range(PHYSICS_SET_RECTANGLE));

    /* paper: stretch, strain, bend; rubber: strain, area, bend */
    physics_material_set ms[PHYSICS_MAX_MATERIAL_SETS];
    size_t n;
    physics_material_sets(physics_material_find("paper"), ms, &n);
    assert_int_equal(n, 3);
    assert_string_equal(ms[0].name, "stretch");
    assert_int_equal(ms[0].set.type, PHYSICS_SET_EDGE_STRAIN);
    assert_string_equal(ms[1].name, "strain");
    assert_string_equal(ms[2].name, "bend");
    assert_int_equal(ms[2].where, PHYSICS_ON_NOT_CREASE);
    physics_material_sets(physics_material_find("rubber"), ms, &n);
    assert_int_equal(n, 3);
    assert_string_equal(ms[0].name, "strain");
    assert_string_equal(ms[1].name, "area");
    assert_true(ms[1].set.lo == 0.9 && ms[1].set.hi == 1.1);
    physics_material custom = *physics_material_find("paper");
    custom.crease_w = 1;
    custom.rect_w = 5;
    physics_material_sets(&custom, ms, &n);
    assert_int_equal(n, 5);
    assert_string_equal(ms[3].name, "crease");
    assert_int_equal(ms[3].where, PHYSICS_ON_CREASES);
    assert_string_equal(ms[4].name, "rectangle");
    assert_true(ms[4].set.weight == 5);
}

/* Every type's terms on a 4 x 3 quad sheet and an 4 x 4 triangle one, over
 * everything and over the columns u <= 2. */
static void test_counts(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_quad(&m, 4, 3, NULL), KIRI_OK);
    physics_measures rm;
    pd_solver *pd = new_solver(&m, &rm);
    unsigned char *part = mask_u(&m, 0, 2);
    physics_selection all = {NULL, NULL, NULL}, left = {part, NULL, NULL};
    /* all: 20 vertices, 31 edges (17 interior), 12 quads = 24 fan triangles;
     * u <= 2: 12 vertices, 17 edges (10 interior), 6 quads */
    const struct {
        physics_set_type t;
        size_t all, left;
    } want[] = {
        {PHYSICS_SET_FIXED, 20, 12},       {PHYSICS_SET_HANDLE, 20, 12},
        {PHYSICS_SET_EDGE_STRAIN, 31, 17}, {PHYSICS_SET_TRIANGLE_STRAIN, 24, 12},
        {PHYSICS_SET_AREA, 24, 12},        {PHYSICS_SET_BENDING, 17, 10},
        {PHYSICS_SET_RECTANGLE, 12, 6},    {PHYSICS_SET_PARALLELOGRAM, 12, 6},
        {PHYSICS_SET_PLANE, 1, 1},
    };
    int before = pd_constraint_count(pd);
    size_t total = 0;
    for (size_t k = 0; k < sizeof want / sizeof want[0]; k++) {
        physics_set s = {want[k].t, 1, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
        physics_set_built b;
        assert_int_equal(add_ok(pd, &m, &rm, &s, &all, &b), want[k].all);
        total += b.n;
        if (want[k].t == PHYSICS_SET_PLANE)
            assert_int_equal(b.nverts, 20);
        if (want[k].t == PHYSICS_SET_FIXED || want[k].t == PHYSICS_SET_TRIANGLE_STRAIN ||
            want[k].t == PHYSICS_SET_RECTANGLE)
            assert_near_i(b.area, 12.0, 1e-12, k); /* the sheet's area either way */
        physics_set_built_free(&b);
        assert_int_equal(add_ok(pd, &m, &rm, &s, &left, &b), want[k].left);
        total += b.n;
        if (want[k].t == PHYSICS_SET_HANDLE || want[k].t == PHYSICS_SET_PLANE) {
            assert_int_equal(b.nverts, 12);
            for (size_t i = 1; i < b.nverts; i++)
                assert_true(b.verts[i - 1] < b.verts[i]);
        }
        physics_set_built_free(&b);
        assert_null(b.ids);
    }
    assert_int_equal((size_t)(pd_constraint_count(pd) - before), total);

    /* Explicit edge and face masks win over the vertex mask. */
    unsigned char *emask = kiri_calloc(m.nh / 2, 1), *fmask = kiri_calloc(m.nf, 1);
    emask[0] = emask[5] = 1;
    fmask[3] = 1;
    physics_selection ef = {part, emask, fmask};
    physics_set es = {PHYSICS_SET_EDGE_STRAIN, 1, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    physics_set ts = {PHYSICS_SET_TRIANGLE_STRAIN, 1, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    physics_set_built b;
    assert_int_equal(add_ok(pd, &m, &rm, &es, &ef, &b), 2);
    physics_set_built_free(&b);
    assert_int_equal(add_ok(pd, &m, &rm, &ts, &ef, &b), 2);
    assert_near_i(b.area, 1.0, 1e-12, 0);
    physics_set_built_free(&b);
    kiri_free(emask);
    kiri_free(fmask);

    /* Creases: a where mask picks them for "crease", leaves them out of "bend". */
    m.eflags[mesh_edge_slots(&m) / 2] |= MESH_EF_CREASE; /* one edge */
    unsigned char *cm = kiri_calloc(m.nh / 2, 1);
    physics_where_edges(&m, PHYSICS_ON_CREASES, cm);
    size_t ncr = 0;
    for (size_t e = 0; e < m.nh / 2; e++)
        ncr += cm[e];
    assert_int_equal(ncr, 1);
    physics_where_edges(&m, PHYSICS_ON_NOT_CREASE, cm);
    size_t nnc = 0;
    for (size_t e = 0; e < m.nh / 2; e++)
        nnc += cm[e];
    assert_int_equal(nnc, 30);
    kiri_free(cm);

    pd_free(&pd);
    physics_measures_free(&rm);
    kiri_free(part);
    mesh_free(&m);

    /* Triangles: trisquare 4 has 25 vertices, 32 faces, 56 edges (16 on the
     * boundary), no quads. */
    mesh_init(&m);
    assert_int_equal(mesh_gen_trisquare(&m, 4, NULL), KIRI_OK);
    pd = new_solver(&m, &rm);
    part = mask_u(&m, 0, 2);
    physics_selection half = {part, NULL, NULL};
    physics_set ts2 = {PHYSICS_SET_TRIANGLE_STRAIN, 1, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    physics_set bs = {PHYSICS_SET_BENDING, 1, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    assert_int_equal(add_ok(pd, &m, &rm, &ts2, NULL, &b), 32);
    physics_set_built_free(&b);
    assert_int_equal(add_ok(pd, &m, &rm, &ts2, &half, &b), 16);
    physics_set_built_free(&b);
    assert_int_equal(add_ok(pd, &m, &rm, &bs, NULL, &b), 40);
    physics_set_built_free(&b);
    pd_free(&pd);
    physics_measures_free(&rm);
    kiri_free(part);
    mesh_free(&m);
}

/* The material's sets plus a fixed and a handle set, added by hand, are
 * physics_build: the same energy after the same solve, and the same ids. */
static void test_matches_build(void **state)
{
    (void)state;
    const char *mats[] = {"paper", "cloth", "rubber", "shrink"};
    for (size_t q = 0; q < 4; q++) {
        mesh m;
        mesh_init(&m);
        assert_int_equal(q % 2 ? mesh_gen_trisquare(&m, 8, NULL) : mesh_gen_quad(&m, 10, 6, NULL),
                         KIRI_OK);
        double lo[2], hi[2];
        mesh_rest_bbox(&m, lo, hi);
        const physics_material *mat = physics_material_find(mats[q]);
        const double pull[3] = {2, 0.5, 1};
        kiri_error err = {0};

        physics_scene sc;
        physics_scene_init(&sc);
        sc.mesh = &m;
        sc.material = mat;
        sc.gravity = q == 2 ? 0.5 : 0;
        memcpy(sc.pull, pull, sizeof pull);
        sc.fix_sel[sc.n_fix_sel++] = (physics_selector){"left", 0, 0, 0, ""};
        sc.handle_sel[sc.n_handle_sel++] = (physics_selector){"right", 0, 0, 0, ""};
        assert_int_equal(physics_scene_select(&sc, &err), KIRI_OK);
        pd_id *hid = kiri_malloc(sc.n_handles * sizeof *hid);
        pd_solver *ref = physics_build(&sc, hid, NULL, &err);
        assert_non_null(ref);

        physics_measures rm;
        assert_int_equal(physics_measures_init(&rm, &m, &err), KIRI_OK);
        double *x0 = kiri_malloc(3 * m.nv * sizeof *x0);
        physics_start_shape(&m, sc.perturb, x0);
        pd_solver *pd = physics_solver_new(&m, x0, &err);
        assert_non_null(pd);
        physics_material_set ms[PHYSICS_MAX_MATERIAL_SETS];
        size_t n;
        physics_material_sets(mat, ms, &n);
        unsigned char *emask = kiri_malloc(m.nh / 2);
        for (size_t k = 0; k < n; k++) {
            physics_where_edges(&m, ms[k].where, emask);
            physics_selection sel = {NULL, emask, NULL};
            physics_set_built b;
            assert_int_equal(physics_set_add(pd, &m, &rm, m.x, &ms[k].set, &sel, &b, &err), KIRI_OK);
            physics_set_built_free(&b);
        }
        unsigned char *fixv = mask_u(&m, lo[0], lo[0]), *hv = mask_u(&m, hi[0], hi[0]);
        physics_set fs = {PHYSICS_SET_FIXED, PHYSICS_FIX_W, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
        physics_set hs = {PHYSICS_SET_HANDLE, PHYSICS_HANDLE_W, 1, 1, {pull[0], pull[1], pull[2]}, 0,
                          {0, 0, 0}};
        physics_selection fsel = {fixv, NULL, NULL}, hsel = {hv, NULL, NULL};
        physics_set_built fb, hb;
        add_ok(pd, &m, &rm, &fs, &fsel, &fb);
        add_ok(pd, &m, &rm, &hs, &hsel, &hb);
        assert_int_equal(hb.n, sc.n_handles);
        for (size_t k = 0; k < hb.n; k++)
            assert_int_equal(hb.ids[k], hid[k]);
        if (sc.gravity != 0) {
            const double g[3] = {0, 0, -sc.gravity};
            assert_int_equal(physics_add_masses(pd, &m, &rm, g, &err), KIRI_OK);
        }
        assert_int_equal(pd_constraint_count(pd), pd_constraint_count(ref));

        pd_report r1, r2;
        solve(ref, &r1);
        solve(pd, &r2);
        assert_true(r1.energy > 0);
        assert_within_at(q, r2.energy / r1.energy, 1.0, 1e-9);
        assert_int_equal(r1.iterations, r2.iterations);

        physics_set_built_free(&fb);
        physics_set_built_free(&hb);
        kiri_free(fixv);
        kiri_free(hv);
        kiri_free(emask);
        kiri_free(x0);
        kiri_free(hid);
        physics_measures_free(&rm);
        pd_free(&pd);
        pd_free(&ref);
        physics_scene_free(&sc);
        mesh_free(&m);
    }
}

/* The same regions (u <= 1 fixed, u >= 9 pulled by 3) of a 10 x 10 sheet
 * meshed 10 x 10 and 20 x 20: the handle set gets as far either way, since
 * a region's stiffness is its total, not its vertices'. */
static double handle_gap(long res)
{
    mesh m;
    mesh_init(&m);
    const long p[1] = {res};
    assert_int_equal(mesh_gen_sized("trisquare", p, 1, 10, 10, &m, NULL), KIRI_OK);
    physics_measures rm;
    pd_solver *pd = new_solver(&m, &rm);
    unsigned char *fv = mask_u(&m, 0, 1), *hv = mask_u(&m, 9, 10);
    physics_selection fsel = {fv, NULL, NULL}, hsel = {hv, NULL, NULL};
    physics_set st = {PHYSICS_SET_TRIANGLE_STRAIN, 1e2, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    physics_set fs = {PHYSICS_SET_FIXED, 1e6, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    physics_set hs = {PHYSICS_SET_HANDLE, 1e2, 1, 1, {3, 0, 0}, 0, {0, 0, 0}};
    physics_set_built sb, fb, hb;
    add_ok(pd, &m, &rm, &st, NULL, &sb);
    add_ok(pd, &m, &rm, &fs, &fsel, &fb);
    add_ok(pd, &m, &rm, &hs, &hsel, &hb);
    pd_report rep;
    solve(pd, &rep);
    double c[3];
    set_centroid(&hb, &rm, pd_positions(pd), c);
    /* how far the handle set's centroid is short of its target */
    double gap = hb.centroid[0] + 3 - c[0];
    physics_set_built_free(&sb);
    physics_set_built_free(&fb);
    physics_set_built_free(&hb);
    kiri_free(fv);
    kiri_free(hv);
    physics_measures_free(&rm);
    pd_free(&pd);
    mesh_free(&m);
    return gap;
}

static void test_resolution(void **state)
{
    (void)state;
    double g10 = handle_gap(10), g20 = handle_gap(20);
    /* the pull is resisted, neither ignored nor absorbed */
    assert_true(g10 > 0.3 && g10 < 2.7);
    assert_within_at(0, g20 / g10, 1.0, 0.03);
}

/* Live changes: a handle's move, its `to`, a weight of 0, a range. */
static void test_live(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_trisquare(&m, 10, NULL), KIRI_OK);
    physics_measures rm;
    kiri_error err = {0};

    /* Held by its right side only, paper follows the handle rigidly: the
     * free left side moves by the move. */
    pd_solver *pd = new_solver(&m, &rm);
    physics_material_set ms[PHYSICS_MAX_MATERIAL_SETS];
    size_t n;
    physics_material_sets(physics_material_find("paper"), ms, &n);
    physics_set_built mb[PHYSICS_MAX_MATERIAL_SETS];
    for (size_t k = 0; k < n; k++)
        add_ok(pd, &m, &rm, &ms[k].set, NULL, &mb[k]);
    unsigned char *hv = mask_u(&m, 10, 10), *lv = mask_u(&m, 0, 0);
    physics_selection hsel = {hv, NULL, NULL};
    physics_set hs = {PHYSICS_SET_HANDLE, 1e2, 1, 1, {1, 0, 0}, 0, {0, 0, 0}};
    physics_set_built hb;
    add_ok(pd, &m, &rm, &hs, &hsel, &hb);
    pd_report rep;
    solve(pd, &rep);
    const double d[3] = {0, 2, 3};
    assert_int_equal(physics_set_target(pd, &hb, d, 0, NULL, &err), KIRI_OK);
    solve(pd, &rep);
    const double *x = pd_positions(pd);
    for (size_t v = 0; v < m.nv; v++)
        if (lv[v]) {
            assert_near_i(x[3 * v] - m.x[3 * v], d[0], 1e-4, v);
            assert_near_i(x[3 * v + 1] - m.x[3 * v + 1], d[1], 1e-4, v);
            assert_near_i(x[3 * v + 2] - m.x[3 * v + 2], d[2], 1e-4, v);
        }
    /* to: the set's centroid goes there */
    const double to[3] = {-4, 1, 0.5};
    assert_int_equal(physics_set_target(pd, &hb, NULL, 1, to, &err), KIRI_OK);
    solve(pd, &rep);
    double c[3];
    set_centroid(&hb, &rm, pd_positions(pd), c);
    for (int a = 0; a < 3; a++)
        assert_near_i(c[a], to[a], 1e-4, a);
    /* only handles have targets; a non-finite move is refused */
    assert_int_equal(physics_set_target(pd, &mb[0], d, 0, NULL, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "edge-strain"));
    const double bad[3] = {NAN, 0, 0};
    assert_int_equal(physics_set_target(pd, &hb, bad, 0, NULL, &err), KIRI_ERR_RANGE);
    for (size_t k = 0; k < n; k++)
        physics_set_built_free(&mb[k]);
    physics_set_built_free(&hb);
    pd_free(&pd);
    physics_measures_free(&rm);

    /* Fixed on the left, pulled 3 to the right: stretch holds the sheet to
     * its length; a range up to 1.5 lets the edges give way, then a weight
     * of 0 too. */
    pd = new_solver(&m, &rm);
    unsigned char *fv = mask_u(&m, 0, 0);
    physics_selection fsel = {fv, NULL, NULL};
    physics_set es = {PHYSICS_SET_EDGE_STRAIN, 1e4, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    physics_set bs = {PHYSICS_SET_BENDING, 3e-3, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    physics_set fs = {PHYSICS_SET_FIXED, 1e6, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    hs.move[0] = 3;
    physics_set_built eb, bb, fb;
    add_ok(pd, &m, &rm, &es, NULL, &eb);
    add_ok(pd, &m, &rm, &bs, NULL, &bb);
    add_ok(pd, &m, &rm, &fs, &fsel, &fb);
    add_ok(pd, &m, &rm, &hs, &hsel, &hb);
    double targets[3 * 11];
    assert_int_equal(hb.n, 11);
    for (size_t k = 0; k < hb.n; k++)
        for (int a = 0; a < 3; a++)
            targets[3 * k + a] = hb.start[3 * k + a] + hs.move[a];
    physics_measure me;
    solve(pd, &rep);
    assert_int_equal(physics_measure_shape(&m, pd_positions(pd), hb.verts, hb.nverts, targets, 3, &me, &err),
                     KIRI_OK);
    assert_true(me.max_edge_error < 0.01);
    assert_true(me.handle_distance_rel > 0.9);
    assert_int_equal(physics_set_range(pd, &eb, 1, 1.5, &err), KIRI_OK);
    solve(pd, &rep);
    assert_false(rep.factorized); /* a range needs no refactoring */
    assert_int_equal(physics_measure_shape(&m, pd_positions(pd), hb.verts, hb.nverts, targets, 3, &me, &err),
                     KIRI_OK);
    assert_true(me.max_edge_error > 0.2 && me.max_edge_error < 0.5 + 1e-3);
    assert_true(me.handle_distance_rel < 0.05);
    assert_int_equal(physics_set_range(pd, &eb, 1, 1, &err), KIRI_OK);
    assert_int_equal(physics_set_weight(pd, &eb, 0, &err), KIRI_OK);
    solve(pd, &rep);
    assert_true(rep.factorized); /* a weight does */
    assert_int_equal(physics_measure_shape(&m, pd_positions(pd), hb.verts, hb.nverts, targets, 3, &me, &err),
                     KIRI_OK);
    assert_true(me.max_edge_error > 0.2);
    assert_true(me.handle_distance_rel < 0.05);
    /* and back: the sheet holds again */
    assert_int_equal(physics_set_weight(pd, &eb, 1e4, &err), KIRI_OK);
    solve(pd, &rep);
    assert_int_equal(physics_measure_shape(&m, pd_positions(pd), hb.verts, hb.nverts, targets, 3, &me, &err),
                     KIRI_OK);
    assert_true(me.max_edge_error < 0.01);
    /* what has no range, and what is out of range */
    assert_int_equal(physics_set_range(pd, &fb, 0, 1, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "fixed"));
    assert_int_equal(physics_set_range(pd, &eb, 2, 1, &err), KIRI_ERR_RANGE);
    assert_int_equal(physics_set_weight(pd, &eb, -1, &err), KIRI_ERR_RANGE);
    physics_set_built_free(&eb);
    physics_set_built_free(&bb);
    physics_set_built_free(&fb);
    physics_set_built_free(&hb);
    pd_free(&pd);
    physics_measures_free(&rm);
    kiri_free(hv);
    kiri_free(lv);
    kiri_free(fv);
    mesh_free(&m);
}

/* A selection that gives the type nothing is an error naming the type. */
static void test_empty(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_trisquare(&m, 3, NULL), KIRI_OK);
    physics_measures rm;
    pd_solver *pd = new_solver(&m, &rm);
    unsigned char *none = kiri_calloc(m.nv, 1), *two = kiri_calloc(m.nv, 1);
    two[0] = two[1] = 1;
    physics_selection empty = {none, NULL, NULL}, pair = {two, NULL, NULL};
    int before = pd_constraint_count(pd);
    for (int t = 0; t < PHYSICS_SET_COUNT; t++) {
        physics_set s = {(physics_set_type)t, 1, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
        physics_set_built b;
        kiri_error err = {0};
        assert_int_equal(physics_set_add(pd, &m, &rm, m.x, &s, &empty, &b, &err), KIRI_ERR_RANGE);
        assert_int_equal(err.status, KIRI_ERR_RANGE);
        const char *name = physics_set_type_name(s.type);
        if (strncmp(err.message, name, strlen(name)) || !strstr(err.message, "none"))
            fail_msg("%s: '%s'", name, err.message);
        assert_int_equal(b.n, 0);
        assert_null(b.ids);
    }
    /* one edge between the two vertices: enough for edge-strain, not bending
     * (a boundary edge), a plane or a rectangle (no quads at all) */
    physics_set_built b;
    kiri_error err = {0};
    physics_set es = {PHYSICS_SET_EDGE_STRAIN, 1, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    assert_int_equal(add_ok(pd, &m, &rm, &es, &pair, &b), 1);
    physics_set_built_free(&b);
    physics_set bs = {PHYSICS_SET_BENDING, 1, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    assert_int_equal(physics_set_add(pd, &m, &rm, m.x, &bs, &pair, &b, &err), KIRI_ERR_RANGE);
    assert_non_null(strstr(err.message, "interior edges"));
    physics_set ps = {PHYSICS_SET_PLANE, 1, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    assert_int_equal(physics_set_add(pd, &m, &rm, m.x, &ps, &pair, &b, &err), KIRI_ERR_RANGE);
    assert_string_equal(err.message, "plane needs at least 3 vertices; the selection has 2");
    physics_set rs = {PHYSICS_SET_RECTANGLE, 1, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    assert_int_equal(physics_set_add(pd, &m, &rm, m.x, &rs, NULL, &b, &err), KIRI_ERR_RANGE);
    assert_string_equal(err.message, "rectangle needs faces of four corners; the selection has none");
    es.type = PHYSICS_SET_EDGE_STRAIN;
    assert_int_equal(physics_set_add(pd, &m, &rm, m.x, &es, &empty, &b, &err), KIRI_ERR_RANGE);
    assert_string_equal(err.message, "edge-strain needs edges with both ends selected; the selection has none");
    /* bad descriptions */
    es.weight = -1;
    assert_int_equal(physics_set_add(pd, &m, &rm, m.x, &es, NULL, &b, &err), KIRI_ERR_RANGE);
    assert_non_null(strstr(err.message, "weight"));
    es.weight = 1, es.lo = 1.2, es.hi = 1.1;
    assert_int_equal(physics_set_add(pd, &m, &rm, m.x, &es, NULL, &b, &err), KIRI_ERR_RANGE);
    assert_non_null(strstr(err.message, "range"));
    assert_int_equal(pd_constraint_count(pd), before + 1);
    pd_free(&pd);
    physics_measures_free(&rm);
    kiri_free(none);
    kiri_free(two);
    mesh_free(&m);
}

/* A bumped sheet whose corners are held at z = 0: a plane set over every
 * vertex flattens it into their plane. */
static void test_plane_flattens(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_quad(&m, 8, 8, NULL), KIRI_OK);
    for (size_t v = 0; v < m.nv; v++)
        m.x[3 * v + 2] = 0.5 * sin(M_PI * m.rest[2 * v] / 8) * sin(M_PI * m.rest[2 * v + 1] / 8);
    physics_measures rm;
    pd_solver *pd = new_solver(&m, &rm);
    unsigned char *corners = kiri_calloc(m.nv, 1);
    corners[0] = corners[8] = corners[72] = corners[80] = 1;
    physics_selection csel = {corners, NULL, NULL};
    physics_set cloth = {PHYSICS_SET_TRIANGLE_STRAIN, 1e4, 0.95, 1.05, {0, 0, 0}, 0, {0, 0, 0}};
    physics_set fs = {PHYSICS_SET_FIXED, 1e6, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    physics_set ps = {PHYSICS_SET_PLANE, 0, 1, 1, {0, 0, 0}, 0, {0, 0, 0}};
    physics_set_built cb, fb, pb;
    add_ok(pd, &m, &rm, &cloth, NULL, &cb);
    add_ok(pd, &m, &rm, &fs, &csel, &fb);
    assert_int_equal(add_ok(pd, &m, &rm, &ps, NULL, &pb), 1);
    assert_int_equal(fb.n, 4);
    assert_true(fb.area > 0);
    /* the bump is within cloth's free 5%: with the plane at weight 0 it stays */
    pd_report rep;
    solve(pd, &rep);
    double zmax = 0;
    const double *x = pd_positions(pd);
    for (size_t v = 0; v < m.nv; v++)
        zmax = fmax(zmax, fabs(x[3 * v + 2]));
    assert_true(zmax > 0.3);
    kiri_error err = {0};
    assert_int_equal(physics_set_weight(pd, &pb, 1e4, &err), KIRI_OK);
    solve(pd, &rep);
    x = pd_positions(pd);
    zmax = 0;
    for (size_t v = 0; v < m.nv; v++)
        zmax = fmax(zmax, fabs(x[3 * v + 2]));
    assert_true(zmax < 1e-3);
    physics_set_built_free(&cb);
    physics_set_built_free(&fb);
    physics_set_built_free(&pb);
    kiri_free(corners);
    physics_measures_free(&rm);
    pd_free(&pd);
    mesh_free(&m);
}

/* The ripple physics_build starts from, its masses, and the checks. */
static void test_sheet(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_quad(&m, 4, 4, NULL), KIRI_OK);
    double *x = kiri_malloc(3 * m.nv * sizeof *x);
    physics_start_shape(&m, 0, x);
    assert_memory_equal(x, m.x, 3 * m.nv * sizeof *x);
    physics_start_shape(&m, 1e-2, x);
    double d = physics_sheet_size(&m), zmax = 0;
    for (size_t v = 0; v < m.nv; v++) {
        assert_near_i(x[3 * v], m.x[3 * v], 0, v);
        zmax = fmax(zmax, fabs(x[3 * v + 2]));
    }
    assert_true(zmax > 0 && zmax <= 1e-2 * d);
    m.x[5] = 1; /* not flat: no ripple */
    physics_start_shape(&m, 1e-2, x);
    assert_memory_equal(x, m.x, 3 * m.nv * sizeof *x);
    m.x[5] = 0;

    physics_measures rm;
    pd_solver *pd = new_solver(&m, &rm);
    double total = 0;
    for (size_t v = 0; v < m.nv; v++)
        total += rm.vertex[v];
    assert_near_i(total, 16.0, 1e-12, 0);
    kiri_error err = {0};
    const double g[3] = {0, 0, -1};
    assert_int_equal(physics_add_masses(pd, &m, &rm, g, &err), KIRI_OK);
    assert_int_equal(physics_add_masses(pd, &m, &rm, NULL, &err), KIRI_OK);
    pd_free(&pd);
    physics_measures_free(&rm);

    /* a mesh with deleted slots is refused */
    mesh_delete_face(&m, 0);
    assert_int_equal(physics_measures_init(&rm, &m, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "compact"));
    assert_null(physics_solver_new(&m, m.x, &err));
    assert_int_equal(err.status, KIRI_ERR_INVALID);
    physics_measures_free(&rm);
    physics_measures_free(NULL);
    physics_set_built_free(NULL);
    kiri_free(x);
    mesh_free(&m);
}

/* Out of memory anywhere in physics_set_add: an error, an empty result,
 * nothing leaked. */
static void test_nomem(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_trisquare(&m, 3, NULL), KIRI_OK);
    physics_measures rm;
    const physics_set_type types[] = {PHYSICS_SET_HANDLE, PHYSICS_SET_EDGE_STRAIN, PHYSICS_SET_PLANE};
    for (size_t t = 0; t < 3; t++) {
        int ok = 0;
        for (long n = 0; n < 200 && !ok; n++) {
            pd_solver *pd = new_solver(&m, &rm);
            physics_set s = {types[t], 1, 1, 1, {1, 0, 0}, 0, {0, 0, 0}};
            physics_set_built b;
            kiri_error err = {0};
            kiri_alloc_fail_after(n);
            int rc = physics_set_add(pd, &m, &rm, m.x, &s, NULL, &b, &err);
            kiri_alloc_fail_after(-1);
            if (rc == KIRI_OK) {
                ok = 1;
                assert_true(b.n > 0);
            } else {
                assert_int_equal(rc, KIRI_ERR_NOMEM);
                assert_int_equal(b.n, 0);
                assert_null(b.ids);
            }
            physics_set_built_free(&b);
            physics_measures_free(&rm);
            pd_free(&pd);
        }
        assert_true(ok);
    }
    mesh_free(&m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_names),          cmocka_unit_test(test_counts),
        cmocka_unit_test(test_matches_build),  cmocka_unit_test(test_resolution),
        cmocka_unit_test(test_live),           cmocka_unit_test(test_empty),
        cmocka_unit_test(test_plane_flattens), cmocka_unit_test(test_sheet),
        cmocka_unit_test(test_nomem),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
