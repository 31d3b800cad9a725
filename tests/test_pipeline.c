/* test_pipeline.c - a scene run through the pipeline, as pipeline.h's rules
 * say a user sees it: every selector's element counts per constraint type,
 * an empty selection as an error at its `on:`, glue (one component, the
 * vertex count, rest aligned, runs of different lengths refused), the
 * material's sets and a scene set replacing one, the stages each step runs,
 * the stage counters, and a failing run keeping the previous result. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "fixtures.h"
#include "pipeline/pipeline.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char tmpdir[64];
static char scene_name[128]; /* tmpdir/t.yaml: the patterns resolve next to it */

static void write_file(const char *name, const char *text)
{
    char path[256];
    snprintf(path, sizeof path, "%s/%s", tmpdir, name);
    FILE *f = fopen(path, "w");
    if (!f || fputs(text, f) < 0 || fclose(f))
        fail_msg("cannot write %s", path);
}

/* The small pattern drawings, on the viewBox 0 0 4 4 a 4 x 4 sheet fills
 * (SVG y down: v = 4 - y). */
static int setup_dir(void **state)
{
    (void)state;
    if (fixture_tmpdir(tmpdir, sizeof tmpdir, "pipeline"))
        return -1;
    snprintf(scene_name, sizeof scene_name, "%s/t.yaml", tmpdir);
    /* two fix columns with ids (u = 0 and u = 4), a handle square round (2, 2) */
    write_file("two.svg", "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 4 4\">\n"
                          "<rect id=\"L\" x=\"-0.5\" y=\"-0.5\" width=\"1\" height=\"5\" "
                          "fill=\"none\" stroke=\"lime\"/>\n"
                          "<rect id=\"R\" x=\"3.5\" y=\"-0.5\" width=\"1\" height=\"5\" "
                          "fill=\"none\" stroke=\"lime\"/>\n"
                          "<rect id=\"H\" x=\"1.5\" y=\"1.5\" width=\"1\" height=\"1\" "
                          "fill=\"none\" stroke=\"magenta\"/>\n</svg>\n");
    /* a fold along v = 2 */
    write_file("fold.svg", "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 4 4\">\n"
                           "<path d=\"M0 2 L4 2\" stroke=\"blue\" fill=\"none\"/>\n</svg>\n");
    /* a cut right across along v = 1: a bottom piece of 10 vertices, a top one of 20 */
    write_file("split.svg", "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 4 4\">\n"
                            "<path d=\"M0 3 L4 3\" stroke=\"red\" fill=\"none\"/>\n</svg>\n");
    return 0;
}

static int teardown_dir(void **state)
{
    (void)state;
    fixture_rmdir(tmpdir);
    return 0;
}

/* Load text as tmpdir/t.yaml and run it on p. */
static int run_text(pipeline *p, const char *text, const pipe_options *o, kiri_error *err)
{
    scene_desc *d = NULL;
    int rc = scene_load_string(text, strlen(text), scene_name, &d, err);
    if (rc)
        fail_msg("scene load failed: %ld:%ld %s", err->line, err->column, err->message);
    return pipe_run_scene(p, d, o, err);
}

static pipeline *run_ok_with(const char *text, const pipe_options *o)
{
    kiri_error err;
    pipeline *p = pipe_new(&err);
    assert_non_null(p);
    if (run_text(p, text, o, &err))
        fail_msg("run failed: %s:%ld:%ld: %s", err.file, err.line, err.column, err.message);
    return p;
}

static pipeline *run_ok(const char *text) { return run_ok_with(text, NULL); }

static const pipe_set_info *set_named(const pipeline *p, const char *name)
{
    for (size_t i = 0; i < pipe_nsets(p); i++)
        if (!strcmp(pipe_set_at(p, i)->name, name))
            return pipe_set_at(p, i);
    return NULL;
}

static void expect_elements(const pipeline *p, const char *name, size_t want)
{
    const pipe_set_info *s = set_named(p, name);
    if (!s)
        fail_msg("no set '%s'", name);
    if (s->elements != want)
        fail_msg("set '%s' (%s): %zu elements, expected %zu", name, physics_set_type_name(s->type),
                 s->elements, want);
}

/* The column an error at the `on:` of line `line` (1-based) of text names:
 * its selector's, the word's or (a map) its first key's. */
static long on_column(const char *text, long line)
{
    const char *l = text;
    for (long k = 1; k < line; k++)
        l = strchr(l, '\n') + 1;
    const char *v = strstr(l, "on: ") + 4;
    return (long)(v - l) + 1 + (*v == '{');
}

/* The scene fails at line:column of the scene file, the message containing need. */
static void expect_fail(const char *text, long line, long column, const char *need)
{
    kiri_error err;
    pipeline *p = pipe_new(&err);
    assert_non_null(p);
    int rc = run_text(p, text, NULL, &err);
    if (!rc)
        fail_msg("the scene ran; expected an error at %ld:%ld", line, column);
    if (err.line != line || err.column != column || !strstr(err.message, need))
        fail_msg("got %s:%ld:%ld '%s'\nwant %ld:%ld containing '%s'", err.file, err.line,
                 err.column, err.message, line, column, need);
    assert_string_equal(err.file, scene_name);
    assert_null(pipe_obj_written(p));
    assert_null(pipe_scene(p));
    pipe_free(&p);
}

#define QUAD "  - {name: s, generate: [quad, 4, 4], size: [4, 4]"

/* ---- selectors: vertices (fixed), edges (edge-strain), faces (triangle-strain) ---- */

static void test_selectors_vertices(void **state)
{
    (void)state;
    pipeline *p = run_ok("meshes:\n" QUAD ", patterns: [{file: two.svg}]}\n"
                         "constraints:\n"
                         "  - {name: all, type: fixed, on: all}\n"
                         "  - {name: boundary, type: fixed, on: boundary}\n"
                         "  - {name: interior, type: fixed, on: interior}\n"
                         "  - {name: left, type: fixed, on: {side: left}}\n"
                         "  - {name: right, type: fixed, on: {side: right}}\n"
                         "  - {name: bottom, type: fixed, on: {side: bottom}}\n"
                         "  - {name: top, type: fixed, on: {side: top}}\n"
                         "  - {name: near, type: fixed, on: {near: [2, 2], radius: 1.01}}\n"
                         "  - {name: inside, type: fixed, on: {inside: [0, 0, 1, 1]}}\n"
                         "  - {name: polygon, type: fixed,\n"
                         "     on: {polygon: [[-0.5, -0.5], [2.6, -0.5], [-0.5, 2.6]]}}\n"
                         "  - {name: fix, type: fixed, on: {pattern: fix}}\n"
                         "  - {name: fixL, type: fixed, on: {pattern: fix, id: L}}\n"
                         "  - {name: fixR, type: fixed, on: {pattern: fix, id: R}}\n"
                         "  - {name: handle, type: handle, on: {pattern: handle}}\n"
                         "  - {name: handleH, type: handle, on: {pattern: handle, id: H}}\n"
                         "  - {name: mesh, type: fixed, on: {mesh: s}}\n"
                         "  - {name: and, type: fixed, on: {side: left, inside: [-1, -1, 1, 1.5]}}\n"
                         "  - {name: any, type: fixed, on: {any: [{side: left}, {side: right}]}}\n"
                         "  - {name: not, type: fixed, on: {not: boundary}}\n"
                         "  - {name: notnot, type: fixed, on: {not: {not: {side: top}}}}\n");
    assert_int_equal(mesh_n_vertices(pipe_sheet(p)), 25);
    expect_elements(p, "all", 25);
    expect_elements(p, "boundary", 16);
    expect_elements(p, "interior", 9);
    expect_elements(p, "left", 5);
    expect_elements(p, "right", 5);
    expect_elements(p, "bottom", 5);
    expect_elements(p, "top", 5);
    expect_elements(p, "near", 5);
    expect_elements(p, "inside", 4);
    expect_elements(p, "polygon", 6);
    expect_elements(p, "fix", 10);
    expect_elements(p, "fixL", 5);
    expect_elements(p, "fixR", 5);
    expect_elements(p, "handle", 1);
    expect_elements(p, "handleH", 1);
    expect_elements(p, "mesh", 25);
    expect_elements(p, "and", 2);
    expect_elements(p, "any", 10);
    expect_elements(p, "not", 9);
    expect_elements(p, "notnot", 5);
    /* the id picks the shapes of that element: L is the column u = 0 */
    const pipe_set_info *l = set_named(p, "fixL");
    assert_int_equal(l->type, PHYSICS_SET_FIXED);
    assert_int_equal(l->from_material, 0);
    assert_int_equal(pipe_n_fixed(p), 25);
    assert_int_equal(pipe_n_handles(p), 1);
    pipe_free(&p);
    assert_null(p);
}

static void test_selectors_edges_faces(void **state)
{
    (void)state;
    pipeline *p = run_ok("meshes:\n" QUAD ", patterns: [{file: two.svg}]}\n"
                         "constraints:\n"
                         "  - {name: hold, type: fixed, on: {side: left}}\n"
                         "  - {name: e-all, type: edge-strain, on: all}\n"
                         "  - {name: e-boundary, type: edge-strain, on: boundary}\n"
                         "  - {name: e-interior, type: edge-strain, on: interior}\n"
                         "  - {name: e-left, type: edge-strain, on: {side: left}}\n"
                         "  - {name: e-near, type: edge-strain, on: {near: [2, 2], radius: 1.01}}\n"
                         "  - {name: e-inside, type: edge-strain, on: {inside: [0, 0, 1, 1]}}\n"
                         "  - {name: e-polygon, type: edge-strain,\n"
                         "     on: {polygon: [[-0.5, -0.5], [2.6, -0.5], [-0.5, 2.6]]}}\n"
                         "  - {name: e-fix, type: edge-strain, on: {pattern: fix}}\n"
                         "  - {name: e-fixL, type: edge-strain, on: {pattern: fix, id: L}}\n"
                         "  - {name: e-mesh, type: edge-strain, on: {mesh: s}}\n"
                         "  - {name: e-any, type: edge-strain, on: {any: [{side: left}, {side: right}]}}\n"
                         "  - {name: e-and, type: edge-strain, on: {side: left, inside: [-1, -1, 1, 1.5]}}\n"
                         "  - {name: e-not, type: edge-strain, on: {not: boundary}}\n"
                         "  - {name: t-all, type: triangle-strain, on: all}\n"
                         "  - {name: t-boundary, type: triangle-strain, on: boundary}\n"
                         "  - {name: t-interior, type: triangle-strain, on: interior}\n"
                         "  - {name: t-near, type: triangle-strain, on: {near: [2, 2], radius: 1.5}}\n"
                         "  - {name: t-inside, type: triangle-strain, on: {inside: [0, 0, 1, 1]}}\n"
                         "  - {name: t-polygon, type: triangle-strain,\n"
                         "     on: {polygon: [[-0.5, -0.5], [2.6, -0.5], [-0.5, 2.6]]}}\n"
                         "  - {name: t-mesh, type: triangle-strain, on: {mesh: s}}\n"
                         "  - {name: t-any, type: triangle-strain,\n"
                         "     on: {any: [{inside: [0, 0, 1, 1]}, {inside: [3, 3, 4, 4]}]}}\n"
                         "  - {name: t-andnot, type: triangle-strain,\n"
                         "     on: {inside: [0, 0, 2, 2], not: {inside: [0, 0, 1, 1]}}}\n"
                         "  - {name: t-not, type: triangle-strain, on: {not: boundary}}\n");
    /* 4 x 4 unit quads: 40 edges, 16 of them on the boundary; 16 faces of 2 fan triangles */
    expect_elements(p, "e-all", 40);
    expect_elements(p, "e-boundary", 16);
    expect_elements(p, "e-interior", 24); /* interior takes the interior edges, not those between interior vertices (12) */
    expect_elements(p, "e-left", 4);
    expect_elements(p, "e-near", 4);
    expect_elements(p, "e-inside", 4);
    expect_elements(p, "e-polygon", 6);
    expect_elements(p, "e-fix", 8);
    expect_elements(p, "e-fixL", 4);
    expect_elements(p, "e-mesh", 40);
    expect_elements(p, "e-any", 8);
    expect_elements(p, "e-and", 1);
    expect_elements(p, "e-not", 24);
    expect_elements(p, "t-all", 32);
    expect_elements(p, "t-boundary", 24); /* the 12 faces with a boundary edge */
    expect_elements(p, "t-interior", 8);
    expect_elements(p, "t-near", 8);
    expect_elements(p, "t-inside", 2);
    expect_elements(p, "t-polygon", 2);
    expect_elements(p, "t-mesh", 32);
    expect_elements(p, "t-any", 4);
    /* element by element: the 4 faces of [0,2]^2 less the one of [0,1]^2 */
    expect_elements(p, "t-andnot", 6);
    expect_elements(p, "t-not", 8);
    pipe_free(&p);
}

/* Sides are each mesh's own: b is 2 x 4, so its right side is u = 2. */
static void test_selectors_two_meshes(void **state)
{
    (void)state;
    pipeline *p = run_ok("meshes:\n" QUAD "}\n"
                         "  - {name: b, generate: [quad, 2, 4], size: [2, 4], place: {translate: [6, 0, 0]}}\n"
                         "constraints:\n"
                         "  - {name: left, type: fixed, on: {side: left}}\n"
                         "  - {name: right, type: fixed, on: {side: right}}\n"
                         "  - {name: bottom, type: fixed, on: {side: bottom}}\n"
                         "  - {name: top, type: fixed, on: {side: top}}\n"
                         "  - {name: b-right, type: fixed, on: {mesh: b, side: right}}\n"
                         "  - {name: s-top, type: fixed, on: {mesh: s, side: top}}\n"
                         "  - {name: b, type: fixed, on: {mesh: b}}\n"
                         "  - {name: c0, type: fixed, on: {component: 0}}\n"
                         "  - {name: c1, type: fixed, on: {component: 1}}\n"
                         "  - {name: e-b, type: edge-strain, on: {mesh: b}}\n"
                         "  - {name: t-b, type: triangle-strain, on: {mesh: b}}\n");
    assert_int_equal(pipe_nmeshes(p), 2);
    assert_int_equal(pipe_components(p), 2);
    assert_int_equal(mesh_n_vertices(pipe_sheet(p)), 25 + 15);
    expect_elements(p, "left", 10);
    expect_elements(p, "right", 10);
    expect_elements(p, "bottom", 8);
    expect_elements(p, "top", 8);
    expect_elements(p, "b-right", 5);
    expect_elements(p, "s-top", 5);
    expect_elements(p, "b", 15);
    expect_elements(p, "c0", 25); /* numbered by lowest vertex: s comes first */
    expect_elements(p, "c1", 15);
    expect_elements(p, "e-b", 22);
    expect_elements(p, "t-b", 16);
    assert_string_equal(pipe_mesh_at(p, 1)->name, "b");
    assert_int_equal(pipe_mesh_at(p, 1)->vertices, 15);
    assert_int_equal(pipe_mesh_at(p, 1)->faces, 8);
    pipe_free(&p);
}

static void test_selectors_creases_components(void **state)
{
    (void)state;
    pipeline *p = run_ok("meshes:\n" QUAD ", patterns: [{file: fold.svg}]}\n"
                         "material: paper\n"
                         "constraints:\n"
                         "  - {name: c, type: fixed, on: creases}\n"
                         "  - {name: e-c, type: edge-strain, on: creases}\n"
                         "  - {name: e-notc, type: edge-strain, on: {not: creases}}\n");
    assert_int_equal(pipe_n_creases(p), 4);
    expect_elements(p, "c", 5);
    expect_elements(p, "e-c", 4);
    expect_elements(p, "e-notc", 36);
    assert_int_equal(pipe_mesh_at(p, 0)->creases, 4);
    pipe_free(&p);

    p = run_ok("meshes:\n" QUAD ", patterns: [{file: split.svg}]}\n"
               "material: paper\n"
               "constraints:\n"
               "  - {name: c0, type: fixed, on: {component: 0}}\n"
               "  - {name: c1, type: fixed, on: {component: 1}}\n"
               "  - {name: t-c1, type: triangle-strain, on: {component: 1}}\n");
    assert_int_equal(pipe_components(p), 2);
    assert_int_equal(mesh_n_vertices(pipe_sheet(p)), 30);
    assert_int_equal(pipe_mesh_at(p, 0)->components, 2);
    assert_int_equal(pipe_mesh_at(p, 0)->edges_cut, 4);
    expect_elements(p, "c0", 10); /* vertex 0 is (0, 0): the bottom piece */
    expect_elements(p, "c1", 20);
    expect_elements(p, "t-c1", 24);
    pipe_free(&p);
}

/* ---- an empty selection ------------------------------------------------------ */

static void test_empty_selection(void **state)
{
    (void)state;
    const char *far = "mesh: {generate: [quad, 4, 4], size: [4, 4]}\n"
                      "constraints:\n"
                      "  - {name: base, type: fixed, on: {side: left}}\n"
                      "  - {name: far, type: fixed, on: {inside: [10, 10, 11, 11]}}\n"
                      "export: {obj: never.obj}\n";
    expect_fail(far, 4, on_column(far, 4), "constraints[1] 'far'");
    /* vertices picked, but no face has every corner picked */
    const char *noface = "mesh: {generate: [quad, 4, 4], size: [4, 4]}\n"
                         "constraints:\n"
                         "  - {name: ts, type: triangle-strain,\n"
                         "     on: {side: left}}\n"
                         "export: {obj: never.obj}\n";
    expect_fail(noface, 4, on_column(noface, 4), "constraints[0] 'ts'");
    /* creases picks edges but no face; a sheet without folds has none at all */
    const char *nocrease = "mesh: {generate: [quad, 4, 4], size: [4, 4]}\n"
                           "material: paper\n"
                           "constraints:\n"
                           "  - {name: base, type: fixed, on: {side: left}}\n"
                           "  - {name: fold, type: bending, on: creases}\n";
    expect_fail(nocrease, 5, on_column(nocrease, 5), "constraints[1] 'fold'");
    char path[256];
    snprintf(path, sizeof path, "%s/never.obj", tmpdir);
    assert_int_equal(access(path, F_OK), -1);
}

/* ---- glue -------------------------------------------------------------------- */

static void test_glue_side_by_side(void **state)
{
    (void)state;
    pipeline *p = run_ok("meshes:\n"
                         "  - {name: a, generate: [quad, 4, 4], size: [4, 4]}\n"
                         "  - {name: b, generate: [quad, 4, 4], size: [4, 4], place: {translate: [4, 0, 0]}}\n"
                         "glue:\n"
                         "  - [{mesh: a, side: right}, {mesh: b, side: left}]\n"
                         "material: paper\n"
                         "constraints:\n"
                         "  - {name: base, type: fixed, on: {mesh: a, side: left}}\n"
                         "  - {name: pull, type: handle, on: {mesh: b, side: right}, move: [0, 0, 0.5]}\n"
                         "  - {name: seam, type: fixed, on: {mesh: a, any: [{mesh: b}]}}\n");
    const mesh *m = pipe_sheet(p);
    assert_int_equal(pipe_components(p), 1);
    assert_int_equal(mesh_n_vertices(m), 25 + 25 - 5);
    assert_int_equal(mesh_n_faces(m), 32);
    /* {mesh: NAME} includes the vertices glued onto it: a and b share the seam */
    expect_elements(p, "seam", 5);
    /* rest aligned: every edge (across the seam too) is a unit edge at rest */
    for (uint32_t e = 0; e < m->nh / 2; e++) {
        if (mesh_edge_deleted(m, e))
            continue;
        uint32_t u = m->he_to[2 * e], w = m->he_to[2 * e + 1];
        double len = hypot(m->rest[2 * u] - m->rest[2 * w], m->rest[2 * u + 1] - m->rest[2 * w + 1]);
        assert_near_i(len, 1, 1e-9, e);
    }
    /* and the solved sheet keeps them (paper) */
    assert_true(pipe_measure(p)->max_edge_error < 0.01);
    assert_int_equal(mesh_validate(m, NULL), KIRI_OK);
    pipe_free(&p);
}

static void test_glue_runs_differ(void **state)
{
    (void)state;
    expect_fail("meshes:\n"
                "  - {name: a, generate: [quad, 4, 4], size: [4, 4]}\n"
                "  - {name: b, generate: [quad, 4, 4], size: [4, 4]}\n"
                "glue:\n"
                "  - [{mesh: a, side: right}, {mesh: b, side: left, inside: [-1, -1, 1, 2.5]}]\n",
                5, 5, "glue[0]: the runs have 5 and 3 vertices");
}

/* Two sheets on each other, b flipped over (rotate 180 about x), glued along
 * both their left and their right borders: a lantern. The first run is an L
 * (left side and one bottom edge) so that it fixes which way b's rest plane
 * lies (see test_glue_lantern_straight_runs). */
static void test_glue_lantern(void **state)
{
    (void)state;
    pipeline *p = run_ok("meshes:\n"
                         "  - {name: a, generate: [quad, 4, 4], size: [4, 4]}\n"
                         "  - {name: b, generate: [quad, 4, 4], size: [4, 4],\n"
                         "     place: {rotate: [180, 0, 0], translate: [0, 4, 0]}}\n"
                         "glue:\n"
                         "  - [{mesh: a, any: [{side: left}, {near: [1, 0], radius: 0.1}]},\n"
                         "     {mesh: b, any: [{side: left}, {near: [1, 4], radius: 0.1}]}]\n"
                         "  - [{mesh: a, side: right}, {mesh: b, side: right}]\n"
                         "material: paper\n"
                         "constraints:\n"
                         "  - {name: base, type: fixed, on: {mesh: a, near: [2, 2], radius: 0.1}}\n"
                         "  - {name: pull, type: handle, on: {mesh: b, near: [2, 2], radius: 0.1},\n"
                         "     move: [0, 0, -1]}\n");
    assert_int_equal(pipe_components(p), 1);
    assert_int_equal(mesh_n_vertices(pipe_sheet(p)), 50 - 6 - 5);
    assert_true(pipe_measure(p)->max_edge_error < 0.02);
    pipe_free(&p);
}

/* Straight runs alone fit a turn and a mirror equally: the flipped b of a
 * lantern glued by both sides is mirrored onto a (its 3D placement) only
 * because the alignment is fitted over both glue entries together. */
static void test_glue_lantern_straight_runs(void **state)
{
    (void)state;
    pipeline *p = run_ok("meshes:\n"
                         "  - {name: a, generate: [quad, 4, 4], size: [4, 4]}\n"
                         "  - {name: b, generate: [quad, 4, 4], size: [4, 4],\n"
                         "     place: {rotate: [180, 0, 0], translate: [0, 4, 0]}}\n"
                         "glue:\n"
                         "  - [{mesh: a, side: left}, {mesh: b, side: left}]\n"
                         "  - [{mesh: a, side: right}, {mesh: b, side: right}]\n"
                         "material: paper\n"
                         "constraints:\n"
                         "  - {name: base, type: fixed, on: {mesh: a, near: [2, 2], radius: 0.1}}\n");
    assert_int_equal(pipe_components(p), 1);
    assert_int_equal(mesh_n_vertices(pipe_sheet(p)), 40);
    pipe_free(&p);
}

/* ---- the material's sets ---------------------------------------------------- */

static void test_material_sets(void **state)
{
    (void)state;
    pipeline *p = run_ok("mesh: {generate: [quad, 4, 4], size: [4, 4]}\n"
                         "material: paper\n"
                         "constraints:\n"
                         "  - {name: base, type: fixed, on: {side: left}}\n");
    assert_string_equal(pipe_material_name(p), "paper");
    const pipe_set_info *st = set_named(p, "stretch"), *sn = set_named(p, "strain"),
                        *bd = set_named(p, "bend");
    assert_non_null(st);
    assert_non_null(sn);
    assert_non_null(bd);
    assert_null(set_named(p, "crease")); /* no creases: left out */
    assert_true(st->from_material && sn->from_material && bd->from_material);
    assert_int_equal(st->type, PHYSICS_SET_EDGE_STRAIN);
    assert_int_equal(sn->type, PHYSICS_SET_TRIANGLE_STRAIN);
    assert_int_equal(bd->type, PHYSICS_SET_BENDING);
    assert_int_equal(st->elements, 40);
    assert_int_equal(sn->elements, 32);
    assert_int_equal(bd->elements, 24);
    assert_int_equal(st->scene_index < 0, 1);
    assert_int_equal(set_named(p, "base")->scene_index, 0);
    assert_int_equal(pipe_nsets(p), 4);
    pipe_free(&p);

    /* a scene set of the same name replaces the material's */
    p = run_ok("mesh: {generate: [quad, 4, 4], size: [4, 4]}\n"
               "material: paper\n"
               "constraints:\n"
               "  - {name: base, type: fixed, on: {side: left}}\n"
               "  - {name: stretch, type: edge-strain, weight: 7, range: [0.9, 1.1], on: {side: bottom}}\n");
    size_t n = 0;
    for (size_t i = 0; i < pipe_nsets(p); i++)
        n += !strcmp(pipe_set_at(p, i)->name, "stretch");
    assert_int_equal(n, 1);
    st = set_named(p, "stretch");
    assert_true(st->weight == 7 && st->lo == 0.9 && st->hi == 1.1);
    assert_int_equal(st->from_material, 0);
    assert_int_equal(st->elements, 4);
    assert_int_equal(pipe_nsets(p), 4);
    assert_non_null(set_named(p, "strain"));
    pipe_free(&p);
}

/* ---- steps and the stages they run ----------------------------------------- */

#define STEPS_SCENE                                                                     \
    "mesh: {generate: [quad, 4, 4], size: [4, 4], patterns: [{file: fold.svg}]}\n"       \
    "material: paper\n"                                                                 \
    "constraints:\n"                                                                    \
    "  - {name: pull, type: handle, on: all, move: [0.25, 0, 0]}\n"                     \
    "  - {name: st, type: edge-strain, weight: 5, on: all}\n"                           \
    "steps:\n"                                                                          \
    "  - {repeat: 2, move: {pull: [0.5, 0, 0]}}\n"                                      \
    "  - {set: {st: {weight: 20}}}\n"

static void test_steps_stages(void **state)
{
    (void)state;
    pipeline *p = run_ok(STEPS_SCENE);
    assert_int_equal(pipe_nsolves(p), 4);
    const unsigned an = 1u << PIPE_ANALYSE, fa = 1u << PIPE_FACTORIZE, so = 1u << PIPE_SOLVE;
    const pipe_solve_info *s0 = pipe_solve_at(p, 0);
    assert_int_equal(s0->step, 0);
    assert_true(s0->stages & an);
    assert_true(s0->stages & fa);
    assert_true(s0->stages & so);
    assert_true(s0->stages & (1u << PIPE_CUT));
    /* a move only iterates */
    for (size_t k = 1; k <= 2; k++) {
        const pipe_solve_info *s = pipe_solve_at(p, k);
        char buf[128];
        pipe_stages_text(s->stages, buf, sizeof buf);
        assert_int_equal(s->step, (long)k);
        assert_string_equal(buf, "solve");
    }
    /* a weight change refactors, without a new analysis */
    const pipe_solve_info *s3 = pipe_solve_at(p, 3);
    assert_true(s3->stages & fa);
    assert_false(s3->stages & an);
    assert_false(s3->stages & (1u << PIPE_CUT));
    assert_true(set_named(p, "st")->weight == 20);
    /* the moves add up: 0.25 + 2 x 0.5 */
    const pipe_set_info *pull = set_named(p, "pull");
    assert_true(fabs(pull->move[0] - 1.25) < 1e-12 && pull->move[1] == 0 && pull->move[2] == 0);
    /* every vertex held: the sheet went along, 1.25 to the right */
    const mesh *m = pipe_sheet(p);
    for (uint32_t v = 0; v < m->nv; v++)
        assert_near_i(m->x[3 * v] - m->rest[2 * v], 1.25, 1e-3, v);
    /* the counters: one cut (with its pattern), one analysis for all four solves */
    const pipe_stats *st = pipe_get_stats(p);
    assert_int_equal(st->runs[PIPE_MESH], 1);
    assert_int_equal(st->runs[PIPE_PATTERNS], 1);
    assert_int_equal(st->runs[PIPE_CUT], 1);
    assert_int_equal(st->runs[PIPE_ANALYSE], 1);
    assert_int_equal(st->runs[PIPE_SOLVE], 1);
    assert_int_equal(st->runs[PIPE_EXPORT], 0);
    assert_true(st->ms[PIPE_SOLVE] >= 0);
    pipe_free(&p);
}

static void test_steps_limited(void **state)
{
    (void)state;
    pipe_options o;
    pipe_options_default(&o);
    assert_int_equal(o.preset, -1);
    assert_int_equal(o.max_step_runs, -1);
    o.max_step_runs = 1;
    pipeline *p = run_ok_with(STEPS_SCENE, &o);
    assert_int_equal(pipe_nsolves(p), 2);
    assert_true(fabs(set_named(p, "pull")->move[0] - 0.75) < 1e-12);
    assert_true(set_named(p, "st")->weight == 5);
    pipe_free(&p);
    o.max_step_runs = 0;
    p = run_ok_with(STEPS_SCENE, &o);
    assert_int_equal(pipe_nsolves(p), 1);
    assert_true(fabs(set_named(p, "pull")->move[0] - 0.25) < 1e-12);
    pipe_free(&p);
}

/* ---- the counters across runs, and a failing run ---------------------------- */

static void test_failing_run_keeps_previous(void **state)
{
    (void)state;
    kiri_error err;
    char obj[256];
    snprintf(obj, sizeof obj, "%s/keep.obj", tmpdir);
    pipeline *p = run_ok("meshes:\n" QUAD ", patterns: [{file: split.svg}]}\n"
                         "material: paper\n"
                         "constraints:\n"
                         "  - {name: base, type: fixed, on: {side: left}}\n"
                         "export: {obj: keep.obj}\n");
    assert_int_equal(pipe_export(p, NULL, &err), KIRI_OK);
    assert_string_equal(pipe_obj_written(p), obj);
    const pipe_stats *st = pipe_get_stats(p);
    assert_int_equal(st->runs[PIPE_CUT], 1);
    assert_int_equal(st->runs[PIPE_EXPORT], 1);
    size_t nv = mesh_n_vertices(pipe_sheet(p)), nf = mesh_n_faces(pipe_sheet(p));
    size_t nsets = pipe_nsets(p), comps = pipe_components(p);
    assert_int_equal(nv, 30);

    /* an empty selection after the cut: the run fails */
    const char *bad = "meshes:\n" QUAD "}\n"
                      "material: paper\n"
                      "constraints:\n"
                      "  - {name: base, type: fixed, on: {side: left}}\n"
                      "  - {name: none, type: handle, on: {near: [9, 9], radius: 0.5}}\n"
                      "export: {obj: keep.obj}\n";
    assert_int_not_equal(run_text(p, bad, NULL, &err), KIRI_OK);
    assert_int_equal(err.line, 6);
    assert_int_equal(mesh_n_vertices(pipe_sheet(p)), nv);
    assert_int_equal(mesh_n_faces(pipe_sheet(p)), nf);
    assert_int_equal(pipe_nsets(p), nsets);
    assert_int_equal(pipe_components(p), comps);
    assert_int_equal(pipe_scene(p)->meshes[0].npatterns, 1);
    assert_string_equal(pipe_obj_written(p), obj);
    assert_non_null(set_named(p, "base"));
    /* what the failed run cost is counted: a second cut */
    st = pipe_get_stats(p);
    assert_int_equal(st->runs[PIPE_CUT], 2);
    assert_int_equal(st->runs[PIPE_ANALYSE], 1);
    /* the kept result still exports */
    assert_int_equal(pipe_export(p, NULL, &err), KIRI_OK);

    /* and a good run replaces it */
    assert_int_equal(run_text(p, "meshes:\n" QUAD "}\n"
                                 "constraints:\n"
                                 "  - {name: base, type: fixed, on: all}\n",
                              NULL, &err),
                     KIRI_OK);
    assert_int_equal(mesh_n_vertices(pipe_sheet(p)), 25);
    assert_null(pipe_obj_written(p));
    assert_int_equal(pipe_get_stats(p)->runs[PIPE_ANALYSE], 2);
    pipe_free(&p);
    pipe_free(&p);
    pipe_free(NULL);
}

static void test_stage_names(void **state)
{
    (void)state;
    char buf[128];
    pipe_stages_text(0, buf, sizeof buf);
    assert_string_equal(buf, "none");
    pipe_stages_text(1u << PIPE_MESH | 1u << PIPE_CUT | 1u << PIPE_EXPORT, buf, sizeof buf);
    assert_string_equal(buf, "mesh,cut,export");
    assert_string_equal(pipe_stage_name(PIPE_FACTORIZE), "factorize");
    assert_string_equal(pipe_stage_name(PIPE_NSTAGES), "?");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_selectors_vertices),
        cmocka_unit_test(test_selectors_edges_faces),
        cmocka_unit_test(test_selectors_two_meshes),
        cmocka_unit_test(test_selectors_creases_components),
        cmocka_unit_test(test_empty_selection),
        cmocka_unit_test(test_glue_side_by_side),
        cmocka_unit_test(test_glue_runs_differ),
        cmocka_unit_test(test_glue_lantern),
        cmocka_unit_test(test_glue_lantern_straight_runs),
        cmocka_unit_test(test_material_sets),
        cmocka_unit_test(test_steps_stages),
        cmocka_unit_test(test_steps_limited),
        cmocka_unit_test(test_failing_run_keeps_previous),
        cmocka_unit_test(test_stage_names),
    };
    return cmocka_run_group_tests(tests, setup_dir, teardown_dir);
}
