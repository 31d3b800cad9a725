/* test_refine.c - the physics means the same at any resolution and in any
 * unit: one scene at three resolutions over one size, and one scene in mm, m
 * and km (issue 17). Resolutions are modest so that make test stays fast. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "mesh/mesh.h"
#include "mesh/mesh_gen.h"
#include "physics/physics.h"
#include "solver/solver.h"

#include "fixtures.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* A quad sheet of w x h cells over sx x sy. */
static void sheet(mesh *m, long w, long h, double sx, double sy)
{
    const long p[2] = {w, h};
    mesh_init(m);
    assert_int_equal(mesh_gen_sized("quad", p, 2, sx, sy, m, NULL), KIRI_OK);
}

/* Solve the scene on m (the selectors already in sc) with the preset; the
 * solver is the caller's. */
static pd_solver *solve(physics_scene *sc, pd_report *rep)
{
    kiri_error err = {0};
    if (physics_scene_select(sc, &err))
        fail_msg("select: %s", err.message);
    pd_solver *pd = physics_build(sc, NULL, NULL, &err);
    if (!pd)
        fail_msg("build: %s", err.message);
    pd_settings s;
    physics_scene_settings(sc, &s);
    if (pd_solve(pd, &s, rep, &err))
        fail_msg("solve: %s", err.message);
    return pd;
}

static void add_side(physics_selector *arr, size_t *n, const char *side)
{
    physics_selector sel;
    memset(&sel, 0, sizeof sel);
    snprintf(sel.side, sizeof sel.side, "%s", side);
    arr[(*n)++] = sel;
}

/* A paper strip 4 x 1 fixed at its left end and pulled 10% past its length
 * at its right end: paper does not stretch, the handle falls short. Its
 * length stays within 1% of 4 at 20 x 5, 40 x 10 and 80 x 20 cells. */
static void test_paper_strip(void **state)
{
    (void)state;
    double len[3];
    for (int r = 0; r < 3; r++) {
        long n = 5L << r;
        mesh m;
        sheet(&m, 4 * n, n, 4, 1);
        physics_scene sc;
        physics_scene_init(&sc);
        sc.mesh = &m;
        add_side(sc.fix_sel, &sc.n_fix_sel, "left");
        add_side(sc.handle_sel, &sc.n_handle_sel, "right");
        sc.pull[0] = 0.4;
        pd_report rep;
        pd_solver *pd = solve(&sc, &rep);
        assert_int_equal(rep.stop, PD_STOP_CONVERGED);
        const double *x = pd_positions(pd);
        double right = 0, left = 0;
        for (size_t k = 0; k < sc.n_handles; k++)
            right += x[3 * (size_t)sc.handles[k]] / (double)sc.n_handles;
        for (size_t k = 0; k < sc.n_fixed; k++)
            left += x[3 * (size_t)sc.fixed[k]] / (double)sc.n_fixed;
        len[r] = right - left;
        print_message("strip %ld x %ld: length %.6f, %d iterations\n", 4 * n, n, len[r],
                      rep.iterations);
        assert_true(len[r] >= 4 * (1 - 1e-3));
        assert_true(len[r] <= 4 * 1.01);
        pd_free(&pd);
        physics_scene_free(&sc);
        mesh_free(&m);
    }
    /* the same length at every resolution, well within the 1% */
    assert_true(fabs(len[2] - len[0]) < 1e-3 * 4);
}

/* A cloth square 10 x 10 held at its left and right sides and hanging under
 * gravity: it sags by the same depth (within 5%) at 10, 20 and 40 cells a
 * side, and its 5% stretch limit holds. */
static void test_cloth_sag(void **state)
{
    (void)state;
    double sag[3];
    for (int r = 0; r < 3; r++) {
        long n = 10L << r;
        mesh m;
        sheet(&m, n, n, 10, 10);
        physics_scene sc;
        physics_scene_init(&sc);
        sc.mesh = &m;
        sc.material = physics_material_find("cloth");
        sc.gravity = 10;
        add_side(sc.fix_sel, &sc.n_fix_sel, "left");
        add_side(sc.fix_sel, &sc.n_fix_sel, "right");
        pd_report rep;
        pd_solver *pd = solve(&sc, &rep);
        assert_int_equal(rep.stop, PD_STOP_CONVERGED);
        const double *x = pd_positions(pd);
        sag[r] = 0;
        for (size_t v = 0; v < m.nv; v++)
            sag[r] = fmax(sag[r], -x[3 * v + 2]);
        /* the stretch limit: no edge over 5% (and a little for the
         * penalty's give under this load) */
        double worst = 0;
        for (uint32_t e = 0; e < mesh_edge_slots(&m); e++) {
            const double *a = &x[3 * (size_t)m.he_to[2 * e]], *b = &x[3 * (size_t)m.he_to[2 * e + 1]];
            double l = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                            (a[2] - b[2]) * (a[2] - b[2]));
            worst = fmax(worst, l / mesh_edge_rest_length(&m, e) - 1);
        }
        print_message("cloth %ld x %ld: sag %.5f, worst stretch %.4f, %d iterations\n", n, n, sag[r],
                      worst, rep.iterations);
        assert_true(sag[r] > 1 && sag[r] < 2);
        assert_true(worst < 0.055);
        pd_free(&pd);
        physics_scene_free(&sc);
        mesh_free(&m);
    }
    for (int r = 1; r < 3; r++)
        assert_true(fabs(sag[r] / sag[0] - 1) < 0.05);
}

/* The same sheet in mm, m and km (rest and start positions and pull scaled
 * by 1e-3, 1 and 1e3) gives one shape up to the scale, to 1e-6 of the
 * sheet's size: a 12 x 12 paper sheet held at the bottom, its top pulled
 * down and out of plane (so it bends). Every weight and tolerance is
 * relative, so the three solves take the same steps. */
static void test_units(void **state)
{
    (void)state;
    const double scale[3] = {1e-3, 1, 1e3};
    double *shape[3] = {NULL, NULL, NULL};
    size_t nv = 0;
    for (int u = 0; u < 3; u++) {
        double s = scale[u];
        mesh m;
        sheet(&m, 12, 12, 12 * s, 12 * s);
        nv = m.nv;
        physics_scene sc;
        physics_scene_init(&sc);
        sc.mesh = &m;
        add_side(sc.fix_sel, &sc.n_fix_sel, "bottom");
        add_side(sc.handle_sel, &sc.n_handle_sel, "top");
        sc.pull[1] = -3 * s;
        sc.pull[2] = 2 * s;
        pd_report rep;
        pd_solver *pd = solve(&sc, &rep);
        print_message("units x%g: %d iterations, energy %.9g, stop %s\n", s, rep.iterations,
                      rep.energy, pd_stop_name(rep.stop));
        assert_int_equal(rep.stop, PD_STOP_CONVERGED);
        shape[u] = test_malloc(3 * nv * sizeof(double));
        const double *x = pd_positions(pd);
        for (size_t i = 0; i < 3 * nv; i++)
            shape[u][i] = x[i] / s;
        pd_free(&pd);
        physics_scene_free(&sc);
        mesh_free(&m);
    }
    double worst = 0;
    for (int u = 0; u < 3; u += 2)
        for (size_t i = 0; i < 3 * nv; i++)
            worst = fmax(worst, fabs(shape[u][i] - shape[1][i]));
    print_message("units: largest difference %.3g of a 12-unit sheet\n", worst);
    assert_true(worst < 1e-6 * 12);
    for (int u = 0; u < 3; u++)
        test_free(shape[u]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_paper_strip),
        cmocka_unit_test(test_cloth_sag),
        cmocka_unit_test(test_units),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
