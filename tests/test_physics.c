/* test_physics.c - the mesh-to-solver bridge: materials, constraint counts,
 * side selection, and the physics a user would notice (a slit opens, rotating
 * squares grow sideways when pulled, an unanchored sheet stays put). */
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
#include "physics/physics.h"
#include "solver/solver.h"

#include <math.h>
#include <stdio.h>

/* assert_true(cond) for one element of a loop, where the check is not
 * fixtures.h's |got - want| <= tol (assert_near_i): a failure names the
 * condition and, through fmt, which element it was and its values. */
#define assert_at(cond, fmt, ...)                                                                  \
    do {                                                                                           \
        if (!(cond))                                                                               \
            fail_msg("%s fails at " fmt, #cond, __VA_ARGS__);                                      \
    } while (0)
#include <string.h>

/* physics_build on a scene of m made of the material named, holding fixed
 * and pulling handles by pull (NULL: none), the other fields defaults but
 * for the start ripple (perturb 0: these scenes start at rest, in plane;
 * test_default_ripple checks the default). The vertex arrays stay the
 * caller's: this scene is never given to physics_scene_free. */
static pd_solver *build(const mesh *m, const char *material, const uint32_t *fixed, size_t n_fixed,
                        const uint32_t *handles, size_t n_handles, const double pull[3],
                        pd_id *handle_ids, physics_counts *counts, kiri_error *err)
{
    physics_scene sc;
    physics_scene_init(&sc);
    sc.mesh = m;
    sc.material = physics_material_find(material);
    sc.perturb = 0;
    sc.fixed = (uint32_t *)fixed;
    sc.n_fixed = n_fixed;
    sc.handles = (uint32_t *)handles;
    sc.n_handles = n_handles;
    if (pull)
        memcpy(sc.pull, pull, sizeof sc.pull);
    return physics_build(&sc, handle_ids, counts, err);
}

static void solve_static(pd_solver *pd, pd_report *rep)
{
    pd_settings s;
    pd_settings_default(&s);
    kiri_error err = {0};
    if (pd_solve(pd, &s, rep, &err))
        fail_msg("pd_solve: %s", err.message);
}

static void test_materials(void **state)
{
    (void)state;
    size_t n;
    const physics_material *m = physics_materials(&n);
    assert_true(n >= 4);
    for (size_t i = 0; i < n; i++)
        assert_ptr_equal(physics_material_find(m[i].name), &m[i]);
    assert_null(physics_material_find("cardboard"));
    assert_non_null(physics_material_find("paper"));
}

static void test_counts_and_sides(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_quad(&m, 4, 3, NULL), KIRI_OK);
    uint32_t *left, *top;
    size_t nl, nt;
    assert_int_equal(physics_select_side(&m, "left", 1e-9, &left, &nl, NULL), KIRI_OK);
    assert_int_equal(physics_select_side(&m, "top", 1e-9, &top, &nt, NULL), KIRI_OK);
    assert_int_equal(nl, 4);
    assert_int_equal(nt, 5);
    for (size_t k = 0; k < nl; k++)
        assert_near_i(m.rest[2 * left[k]], 0.0, 0, k);
    /* A disc of radius 1 around an interior grid vertex: it and 4 neighbours. */
    uint32_t *disc;
    size_t nd;
    assert_int_equal(physics_select_disc(&m, 2, 1, 1, &disc, &nd, NULL), KIRI_OK);
    assert_int_equal(nd, 5);
    for (size_t k = 0; k < nd; k++)
        assert_at(hypot(m.rest[2 * disc[k]] - 2, m.rest[2 * disc[k] + 1] - 1) <= 1,
                  "disc[%zu] (vertex %u at %g, %g)", k, disc[k], m.rest[2 * disc[k]],
                  m.rest[2 * disc[k] + 1]);
    kiri_free(disc);
    kiri_error err = {0};
    assert_int_equal(physics_select_disc(&m, 2, 1, -1, &disc, &nd, &err), KIRI_ERR_INVALID);
    uint32_t *bad;
    size_t nb;
    assert_int_equal(physics_select_side(&m, "middle", 1e-9, &bad, &nb, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "middle"));

    physics_counts c;
    pd_solver *pd = build(&m, "paper", left, nl, top, nt, NULL, NULL, &c, &err);
    assert_non_null(pd);
    /* 4x3 quads: 31 edges, 12 faces = 24 fan triangles, 17 interior edges. */
    assert_int_equal(c.edges, 31);
    assert_int_equal(c.triangles, 24);
    assert_int_equal(c.bends, 17);
    assert_int_equal(c.fixed, 4);
    assert_int_equal(c.handles, 5);
    assert_int_equal(pd_constraint_count(pd), 31 + 24 + 17 + 4 + 5);
    /* Nothing moved: the rest shape is the solution, energy ~ 0. */
    pd_report rep;
    solve_static(pd, &rep);
    assert_true(rep.energy < 1e-12);
    pd_free(&pd);

    /* A mesh with deleted slots must be compacted first. */
    mesh_delete_face(&m, 0);
    assert_null(build(&m, "paper", NULL, 0, NULL, 0, NULL, NULL, NULL, &err));
    assert_int_equal(err.status, KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "compact"));
    kiri_free(left);
    kiri_free(top);
    mesh_free(&m);

    /* A sheet a nanometre across keeps every constraint: degeneracy is
     * judged relative to the sheet's size, not by an absolute area. */
    mesh_init(&m);
    assert_int_equal(mesh_gen_quad(&m, 4, 3, NULL), KIRI_OK);
    for (size_t i = 0; i < 2 * m.nv; i++)
        m.rest[i] *= 1e-9;
    for (size_t i = 0; i < 3 * m.nv; i++)
        m.x[i] *= 1e-9;
    pd = build(&m, "paper", NULL, 0, NULL, 0, NULL, NULL, &c, &err);
    assert_non_null(pd);
    assert_int_equal(c.triangles, 24);
    assert_int_equal(c.skipped, 0);
    pd_free(&pd);
    mesh_free(&m);
}

/* The scene's selectors become vertex sets: each vertex once per set, in
 * selector order; the scene frees them. */
static void test_scene_select(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_quad(&m, 4, 3, NULL), KIRI_OK);
    physics_scene sc;
    physics_scene_init(&sc);
    assert_string_equal(sc.material->name, "paper");
    sc.mesh = &m;
    const physics_selector left = {"left", 0, 0, 0, ""}, disc = {"", 2, 1, 1, ""}, top = {"top", 0, 0, 0, ""};
    sc.fix_sel[sc.n_fix_sel++] = left;
    sc.fix_sel[sc.n_fix_sel++] = disc;
    sc.fix_sel[sc.n_fix_sel++] = left; /* again: nothing new */
    sc.handle_sel[sc.n_handle_sel++] = top;
    sc.handle_sel[sc.n_handle_sel++] = left; /* a vertex may be fixed and a handle */
    assert_int_equal(physics_scene_select(&sc, NULL), KIRI_OK);
    assert_int_equal(sc.n_fixed, 4 + 5);
    assert_int_equal(sc.n_handles, 5 + 3); /* the top-left corner once */
    for (size_t k = 0; k < 4; k++)
        assert_near_i(m.rest[2 * sc.fixed[k]], 0.0, 0, k);
    physics_counts c;
    pd_solver *pd = physics_build(&sc, NULL, &c, NULL);
    assert_non_null(pd);
    assert_int_equal(c.fixed, 9);
    assert_int_equal(c.handles, 8);
    pd_free(&pd);
    pd_settings set;
    sc.preset = PD_PRESET_DRAFT;
    sc.max_iters = 7;
    sc.accel = 0;
    physics_scene_settings(&sc, &set);
    assert_int_equal(set.max_iters, 7);
    assert_int_equal(set.accel, 0);
    physics_scene_free(&sc);
    assert_null(sc.fixed);
    assert_null(sc.handles);
    assert_int_equal(sc.n_fixed + sc.n_handles, 0);
    /* A bad selector leaves both sets empty. */
    snprintf(sc.handle_sel[0].side, sizeof sc.handle_sel[0].side, "middle");
    kiri_error err = {0};
    assert_int_equal(physics_scene_select(&sc, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "middle"));
    assert_null(sc.fixed);
    assert_int_equal(sc.n_fixed, 0);
    physics_scene_free(&sc);
    mesh_free(&m);
}

/* A slit along the middle row of a 10 x 10 grid, pulled open across it. */
static void test_slit_opens(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_quad(&m, 10, 10, NULL), KIRI_OK);
    uint32_t edges[16];
    size_t ne = 0;
    for (uint32_t e = 0; e < m.nh / 2; e++) {
        const double *a = &m.rest[2 * m.he_to[2 * e]], *b = &m.rest[2 * m.he_to[2 * e + 1]];
        if (a[1] == 5 && b[1] == 5 && fmin(a[0], b[0]) >= 3 && fmax(a[0], b[0]) <= 7)
            edges[ne++] = e;
    }
    assert_int_equal(ne, 4);
    mesh_cut_result cut;
    mesh_cut_result_init(&cut);
    assert_int_equal(mesh_cut_along(&m, edges, ne, &cut, NULL), KIRI_OK);
    assert_int_equal(cut.n_new, 3); /* the slit's inner vertices; the tips stay single */
    uint32_t *bottom, *top;
    size_t nb, nt;
    assert_int_equal(physics_select_side(&m, "bottom", 1e-9, &bottom, &nb, NULL), KIRI_OK);
    assert_int_equal(physics_select_side(&m, "top", 1e-9, &top, &nt, NULL), KIRI_OK);
    const double pull[3] = {0, 3, 0};
    kiri_error err = {0};
    pd_solver *pd = build(&m, "cloth", bottom, nb, top, nt, pull, NULL, NULL, &err);
    assert_non_null(pd);
    pd_report rep;
    solve_static(pd, &rep);
    assert_false(rep.regularised);
    const double *x = pd_positions(pd);
    /* The middle of the slit: its two copies move apart in y. */
    double gap = 0;
    for (size_t k = 0; k < cut.n_new; k++) {
        uint32_t v = (uint32_t)(cut.first_new + k), o = cut.origin[v];
        gap = fmax(gap, fabs(x[3 * (size_t)v + 1] - x[3 * (size_t)o + 1]));
    }
    /* Cloth holds its 5% stretch limit (issue 17: before, this 30% pull
     * stretched it and the gap passed 0.3): the slit opens only as far as
     * the sheet beside it may stretch, and the handles fall short. */
    assert_true(gap > 0.08);
    double top_y = 0;
    for (size_t k = 0; k < nt; k++)
        top_y = fmax(top_y, x[3 * (size_t)top[k] + 1]);
    assert_true(top_y > 10.2 && top_y < 10 * 1.05 + 0.1);
    /* The fixed side stays where it was. */
    for (size_t k = 0; k < nb; k++)
        assert_near_i(x[3 * (size_t)bottom[k] + 1], 0.0, 1e-2, k);
    for (size_t i = 0; i < 3 * m.nv; i++)
        assert_at(isfinite(x[i]), "x[%zu] (vertex %zu, axis %zu) = %g", i, i / 3, i % 3, x[i]);
    pd_free(&pd);
    mesh_cut_result_free(&cut);
    kiri_free(bottom);
    kiri_free(top);
    mesh_free(&m);
}

/* Rotating squares are auxetic: pulled in x, the sheet also grows in y. */
static void test_rotating_squares_auxetic(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_hinged_quad(&m, 6, 6, NULL), KIRI_OK);
    uint32_t *left, *right;
    size_t nl, nr;
    assert_int_equal(physics_select_side(&m, "left", 1e-9, &left, &nl, NULL), KIRI_OK);
    assert_int_equal(physics_select_side(&m, "right", 1e-9, &right, &nr, NULL), KIRI_OK);
    const double pull[3] = {1.5, 0, 0};
    pd_solver *pd = build(&m, "paper", left, nl, right, nr, pull, NULL, NULL, NULL);
    assert_non_null(pd);
    pd_report rep;
    solve_static(pd, &rep);
    const double *x = pd_positions(pd);
    double ylo = INFINITY, yhi = -INFINITY;
    for (size_t v = 0; v < m.nv; v++) {
        ylo = fmin(ylo, x[3 * v + 1]);
        yhi = fmax(yhi, x[3 * v + 1]);
    }
    /* Rest height 6; rotating squares open in both directions. */
    assert_true(yhi - ylo > 6.5);
    /* Paper squares stay squares: edges keep their length (the fixed and
     * pulled columns cannot turn, so the squares next to them give a little;
     * on average the sheet opens by rotation, not by stretch). */
    double sum = 0, worst = 0;
    for (uint32_t e = 0; e < m.nh / 2; e++) {
        const double *a = &x[3 * (size_t)m.he_to[2 * e]], *b = &x[3 * (size_t)m.he_to[2 * e + 1]];
        double l = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                        (a[2] - b[2]) * (a[2] - b[2]));
        sum += fabs(l - 1.0);
        worst = fmax(worst, fabs(l - 1.0));
    }
    print_message("auxetic: height %.3f, mean edge strain %.4f, worst %.4f\n", yhi - ylo,
                  sum / (double)(m.nh / 2), worst);
    assert_true(sum / (double)(m.nh / 2) < 0.04); /* a 25% stretch would need ~0.25 */
    assert_true(worst < 0.15);
    pd_free(&pd);
    kiri_free(left);
    kiri_free(right);
    mesh_free(&m);
}

/* Nothing anchors the sheet: the solve says it regularised and stays finite. */
static void test_unanchored(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_hex(&m, 3, NULL), KIRI_OK);
    pd_solver *pd = build(&m, "rubber", NULL, 0, NULL, 0, NULL, NULL, NULL, NULL);
    assert_non_null(pd);
    pd_report rep;
    solve_static(pd, &rep);
    assert_true(rep.regularised);
    /* Already at rest: it says so at once instead of iterating on noise. */
    assert_int_equal(rep.stop, PD_STOP_CONVERGED);
    assert_true(rep.iterations < 10);
    const double *x = pd_positions(pd);
    for (size_t v = 0; v < m.nv; v++)
        for (int k = 0; k < 3; k++)
            assert_near_i(x[3 * v + k], m.x[3 * v + k], 1e-9, 3 * v + (size_t)k);
    pd_free(&pd);
    mesh_free(&m);
}

/* error.h's contract: a public entry point clears the record, so a reused
 * record that still says a call failed says KIRI_OK after one that works. */
static void stale(kiri_error *err)
{
    kiri_fail(err, KIRI_ERR_IO, "an earlier failure");
}

static void test_error_cleared_on_entry(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_quad(&m, 4, 3, NULL), KIRI_OK);
    kiri_error err;
    uint32_t *sel;
    size_t n;
    stale(&err);
    assert_int_equal(physics_select_side(&m, "left", 1e-9, &sel, &n, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    assert_string_equal(err.message, "");
    kiri_free(sel);
    stale(&err);
    assert_int_equal(physics_select_disc(&m, 2, 1, 1, &sel, &n, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    kiri_free(sel);
    physics_scene sc;
    physics_scene_init(&sc);
    sc.mesh = &m;
    const physics_selector left = {"left", 0, 0, 0, ""};
    sc.fix_sel[sc.n_fix_sel++] = left;
    stale(&err);
    assert_int_equal(physics_scene_select(&sc, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    stale(&err);
    pd_solver *pd = physics_build(&sc, NULL, NULL, &err);
    assert_non_null(pd);
    assert_int_equal(err.status, KIRI_OK);
    assert_string_equal(err.message, "");
    pd_free(&pd);
    physics_scene_free(&sc);
    mesh_free(&m);
}

/* A selector that picks nothing is an error naming it (its label, or a
 * description when the label is "") and the rest plane it missed. */
static void test_empty_selection(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_quad(&m, 20, 20, NULL), KIRI_OK);
    physics_scene sc;
    physics_scene_init(&sc);
    sc.mesh = &m;
    const physics_selector far = {"", 100, 100, 1, "--fix-disc 100 100 1"};
    const physics_selector left = {"left", 0, 0, 0, "--fix left"};
    sc.fix_sel[sc.n_fix_sel++] = left;
    sc.fix_sel[sc.n_fix_sel++] = far;
    kiri_error err = {0};
    assert_int_equal(physics_scene_select(&sc, &err), KIRI_ERR_RANGE);
    assert_string_equal(err.message, "--fix-disc 100 100 1 selects no vertex (the sheet's rest "
                                     "plane spans [0, 20] x [0, 20])");
    assert_null(sc.fixed);
    assert_int_equal(sc.n_fixed + sc.n_handles, 0);
    /* no label: a description that still reads well */
    sc.n_fix_sel = 0;
    const physics_selector far_handle = {"", 100, 100, 1, ""};
    sc.handle_sel[sc.n_handle_sel++] = far_handle;
    assert_int_equal(physics_scene_select(&sc, &err), KIRI_ERR_RANGE);
    assert_string_equal(err.message, "the handle disc of radius 1 around (100, 100) selects no "
                                     "vertex (the sheet's rest plane spans [0, 20] x [0, 20])");
    assert_null(sc.handles);
    /* a disc that touches one vertex is fine */
    sc.handle_sel[0].u = 20, sc.handle_sel[0].v = 20, sc.handle_sel[0].r = 0;
    assert_int_equal(physics_scene_select(&sc, &err), KIRI_OK);
    assert_int_equal(sc.n_handles, 1);
    physics_scene_free(&sc);
    mesh_free(&m);
}

/* A side's tolerance is relative to the sheet: a sheet 1e-12 across still
 * selects one row, not the whole sheet. */
static void test_side_tolerance_relative(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_quad(&m, 10, 10, NULL), KIRI_OK);
    for (size_t i = 0; i < 2 * m.nv; i++)
        m.rest[i] *= 1e-12;
    for (size_t i = 0; i < 3 * m.nv; i++)
        m.x[i] *= 1e-12;
    physics_scene sc;
    physics_scene_init(&sc);
    sc.mesh = &m;
    const physics_selector bottom = {"bottom", 0, 0, 0, ""};
    sc.fix_sel[sc.n_fix_sel++] = bottom;
    assert_int_equal(physics_scene_select(&sc, NULL), KIRI_OK);
    assert_int_equal(sc.n_fixed, 11);
    physics_scene_free(&sc);
    mesh_free(&m);
}

/* By default a flat start is lifted by a ripple of PHYSICS_PERTURB times
 * the sheet's size (the same shape at any scale); a start that is not flat
 * is left as it is; perturb 0 turns it off. */
static void test_default_ripple(void **state)
{
    (void)state;
    double zmax[2];
    for (int k = 0; k < 2; k++) {
        double s = k ? 1e3 : 1;
        mesh m;
        mesh_init(&m);
        assert_int_equal(mesh_gen_quad(&m, 8, 6, NULL), KIRI_OK);
        for (size_t i = 0; i < 2 * m.nv; i++)
            m.rest[i] *= s;
        for (size_t i = 0; i < 3 * m.nv; i++)
            m.x[i] *= s;
        physics_scene sc;
        physics_scene_init(&sc);
        assert_true(sc.perturb == PHYSICS_PERTURB);
        sc.mesh = &m;
        pd_solver *pd = physics_build(&sc, NULL, NULL, NULL);
        assert_non_null(pd);
        const double *x = pd_positions(pd);
        zmax[k] = 0;
        for (size_t v = 0; v < m.nv; v++)
            zmax[k] = fmax(zmax[k], fabs(x[3 * v + 2]));
        assert_true(zmax[k] > 0.3 * PHYSICS_PERTURB * 10 * s);
        assert_true(zmax[k] <= PHYSICS_PERTURB * 10 * s * (1 + 1e-12));
        pd_free(&pd);
        sc.perturb = 0;
        pd = physics_build(&sc, NULL, NULL, NULL);
        x = pd_positions(pd);
        for (size_t v = 0; v < m.nv; v++)
            assert_near_i(x[3 * v + 2], 0.0, 0, v);
        pd_free(&pd);
        /* not flat: no ripple */
        sc.perturb = PHYSICS_PERTURB;
        m.x[2] = 0.5 * s;
        pd = physics_build(&sc, NULL, NULL, NULL);
        x = pd_positions(pd);
        for (size_t v = 0; v < m.nv; v++)
            assert_near_i(x[3 * v + 2], m.x[3 * v + 2], 0, v);
        pd_free(&pd);
        mesh_free(&m);
    }
    assert_true(fabs(zmax[1] / zmax[0] - 1e3) < 1e-6);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_materials),
        cmocka_unit_test(test_counts_and_sides),
        cmocka_unit_test(test_scene_select),
        cmocka_unit_test(test_slit_opens),
        cmocka_unit_test(test_rotating_squares_auxetic),
        cmocka_unit_test(test_unanchored),
        cmocka_unit_test(test_error_cleared_on_entry),
        cmocka_unit_test(test_empty_selection),
        cmocka_unit_test(test_side_tolerance_relative),
        cmocka_unit_test(test_default_ripple),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
