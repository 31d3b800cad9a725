/* test_scene.c - the scene loader: every key and selector of format version 1
 * read into the description, the defaults, relative paths, and every error
 * class with its line, column, key path and did-you-mean; out of memory at
 * every allocation returns KIRI_ERR_NOMEM and leaks nothing. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "base/alloc.h"
#include "scene/scene.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SCENES "tests/scenes/"

static scene_desc *load_ok(const char *text)
{
    scene_desc *d = NULL;
    kiri_error err;
    int st = scene_load_string(text, strlen(text), SCENES "t.yaml", &d, &err);
    if (st)
        fail_msg("load failed: %d %ld:%ld %s", st, err.line, err.column, err.message);
    assert_int_equal(err.status, KIRI_OK);
    assert_non_null(d);
    return d;
}

/* The scene fails with status at line:column with exactly msg. */
static void expect_err(const char *text, int status, long line, long column, const char *msg)
{
    scene_desc *d = (scene_desc *)1;
    kiri_error err;
    int st = scene_load_string(text, strlen(text), "t.yaml", &d, &err);
    if (st != status || err.line != line || err.column != column || strcmp(err.message, msg))
        fail_msg("got %d %ld:%ld '%s'\nwant %d %ld:%ld '%s'", st, err.line, err.column,
                 err.message, status, line, column, msg);
    assert_int_equal(err.status, status);
    assert_string_equal(err.file, "t.yaml");
    assert_null(d);
}

#define MESH "mesh: {generate: [quad, 4, 4]}\n"

/* ---- every key of the example ---- */

static void test_example_file(void **state)
{
    (void)state;
    scene_desc *d = NULL;
    kiri_error err;
    assert_int_equal(scene_load(SCENES "example.yaml", &d, &err), KIRI_OK);
    assert_string_equal(d->name, SCENES "example.yaml");
    assert_int_equal(d->version, 1);
    assert_int_equal(d->nmeshes, 2);
    scene_mesh *a = &d->meshes[0], *b = &d->meshes[1];
    assert_string_equal(a->name, "a");
    assert_int_equal(a->source, SCENE_SRC_GENERATE);
    assert_string_equal(a->gen_kind, "quad");
    assert_int_equal(a->gen_nparams, 2);
    assert_int_equal(a->gen_params[0], 40);
    assert_int_equal(a->gen_params[1], 40);
    assert_null(a->obj);
    assert_int_equal(a->subdivide, 0);
    assert_true(a->rotate[2] == 90 && a->rotate[0] == 0 && a->scale == 1);
    assert_int_equal(a->npatterns, 1);
    assert_string_equal(a->patterns[0].file, SCENES "../scenes/cut.svg");
    assert_int_equal(a->patterns[0].loc.line, 9);
    assert_int_equal(a->patterns[0].loc.column, 9);
    assert_int_equal(a->patterns[0].mode, SVG_MODE_CUT);
    assert_true(a->patterns[0].has_fit && a->patterns[0].fit[2] == 40);
    assert_int_equal(a->patterns[0].ncolors, 2);
    assert_int_equal(a->patterns[0].colors[0].rgb, 0xff0000);
    assert_int_equal(a->patterns[0].colors[0].mode, SVG_MODE_FOLD);
    assert_int_equal(a->patterns[0].colors[1].rgb, 0x0000ff);
    assert_int_equal(a->patterns[0].colors[1].mode, SVG_MODE_CUT);
    assert_string_equal(b->name, "b");
    assert_int_equal(b->source, SCENE_SRC_OBJ);
    assert_null(b->gen_kind);
    assert_string_equal(b->obj, SCENES "sheet.obj");
    assert_true(b->translate[0] == 40);
    assert_int_equal(d->nglue, 1);
    assert_int_equal(d->glue[0].a.kind, SCENE_SEL_AND);
    assert_int_equal(d->glue[0].a.u.list.n, 2);
    assert_int_equal(d->glue[0].a.u.list.kids[0].kind, SCENE_SEL_SIDE);
    assert_int_equal(d->glue[0].a.u.list.kids[0].u.side, SCENE_SIDE_RIGHT);
    assert_int_equal(d->glue[0].a.u.list.kids[1].kind, SCENE_SEL_MESH);
    assert_int_equal(d->glue[0].a.u.list.kids[1].u.mesh, 0);
    assert_int_equal(d->glue[0].b.u.list.kids[1].u.mesh, 1);
    assert_string_equal(d->material, "paper");
    assert_int_equal(d->nconstraints, 3);
    assert_string_equal(d->constraints[0].name, "stretch");
    assert_int_equal(d->constraints[0].type, SCENE_C_EDGE_STRAIN);
    assert_true(d->constraints[0].weight == 10);
    assert_int_equal(d->constraints[0].on.kind, SCENE_SEL_ALL);
    assert_int_equal(d->constraints[1].type, SCENE_C_FIXED);
    assert_int_equal(d->constraints[1].on.u.side, SCENE_SIDE_LEFT);
    assert_int_equal(d->constraints[2].type, SCENE_C_HANDLE);
    assert_true(d->constraints[2].move[0] == 8 && !d->constraints[2].has_to);
    assert_true(d->gravity[2] == 0);
    assert_int_equal(d->solve.mode, SCENE_STATIC);
    assert_int_equal(d->solve.preset, SCENE_NORMAL);
    assert_int_equal(d->solve.accel, 1);
    assert_int_equal(d->nsteps, 2);
    assert_int_equal(d->steps[0].repeat, 5);
    assert_int_equal(d->steps[0].nmoves, 1);
    assert_int_equal(d->steps[0].moves[0].set, 2);
    assert_true(d->steps[0].moves[0].d[0] == 1.6);
    assert_int_equal(d->steps[1].repeat, 1);
    assert_int_equal(d->steps[1].nsets, 1);
    assert_int_equal(d->steps[1].sets[0].set, 0);
    assert_true(d->steps[1].sets[0].has_weight && d->steps[1].sets[0].weight == 20);
    assert_true(d->steps[1].sets[0].has_range && d->steps[1].sets[0].range[0] == 0.9);
    assert_string_equal(d->export_obj, SCENES "out/open.obj");
    assert_string_equal(d->export_layout, SCENES "out/layout.svg");
    scene_free(&d);
    assert_null(d);
    scene_free(&d);
    scene_free(NULL);
}

static void test_defaults(void **state)
{
    (void)state;
    scene_desc *d = load_ok(MESH);
    assert_int_equal(d->version, SCENE_FORMAT_VERSION);
    assert_int_equal(d->nmeshes, 1);
    scene_mesh *m = &d->meshes[0];
    assert_string_equal(m->name, "mesh0");
    assert_int_equal(m->loc.line, 1);
    assert_int_equal(m->loc.column, 7);
    assert_int_equal(m->subdivide, 0);
    assert_false(m->has_size);
    assert_true(m->scale == 1 && m->translate[0] == 0 && m->rotate[1] == 0);
    assert_int_equal(m->npatterns, 0);
    assert_null(d->material);
    assert_int_equal(d->nglue + d->nconstraints + d->nsteps, 0);
    assert_true(d->gravity[0] == 0 && d->gravity[1] == 0 && d->gravity[2] == 0);
    assert_int_equal(d->solve.mode, SCENE_STATIC);
    assert_int_equal(d->solve.preset, SCENE_NORMAL);
    assert_int_equal(d->solve.accel, 1);
    assert_false(d->solve.has_steps || d->solve.has_dt || d->solve.has_damping ||
                 d->solve.has_max_iters || d->solve.has_tolerance);
    assert_null(d->export_obj);
    assert_null(d->export_layout);
    scene_free(&d);
}

static void test_mesh_default_names(void **state)
{
    (void)state;
    scene_desc *d = load_ok("meshes:\n"
                            "  - generate: [hex, 3]\n"
                            "  - {name: middle, generate: [tube, 8, 2]}\n"
                            "  - generate: [hinged-quad, 10, 10]\n");
    assert_int_equal(d->nmeshes, 3);
    assert_string_equal(d->meshes[0].name, "mesh0");
    assert_string_equal(d->meshes[0].gen_kind, "hex");
    assert_int_equal(d->meshes[0].gen_nparams, 1);
    assert_int_equal(d->meshes[0].gen_params[0], 3);
    assert_string_equal(d->meshes[1].name, "middle");
    assert_int_equal(d->meshes[1].gen_params[0], 8);
    assert_string_equal(d->meshes[2].name, "mesh2");
    assert_string_equal(d->meshes[2].gen_kind, "hinged-quad");
    scene_free(&d);
}

static void test_mesh_size_subdivide_place(void **state)
{
    (void)state;
    scene_desc *d = load_ok("mesh:\n"
                            "  generate: [trisquare, 6]\n"
                            "  size: [40, 20.5]\n"
                            "  subdivide: 2\n"
                            "  place: {translate: [1, 2, 3], rotate: [90, 0, -45], scale: 2.5}\n");
    scene_mesh *m = &d->meshes[0];
    assert_true(m->has_size && m->size[0] == 40 && m->size[1] == 20.5);
    assert_int_equal(m->subdivide, 2);
    assert_true(m->translate[0] == 1 && m->translate[1] == 2 && m->translate[2] == 3);
    assert_true(m->rotate[0] == 90 && m->rotate[2] == -45);
    assert_true(m->scale == 2.5);
    scene_free(&d);
}

static void test_pattern_keys(void **state)
{
    (void)state;
    scene_desc *d = load_ok("mesh:\n"
                            "  generate: [quad, 4, 4]\n"
                            "  patterns:\n"
                            "    - file: cut.svg\n"
                            "    - file: cut.svg\n"
                            "      mode: clamp\n"
                            "      colors: {black: fix, 'rgb(255,0,255)': handle, '#0f0': ignore,"
                            " red: outline}\n");
    scene_mesh *m = &d->meshes[0];
    assert_int_equal(m->npatterns, 2);
    assert_string_equal(m->patterns[0].file, SCENES "cut.svg");
    assert_int_equal(m->patterns[0].mode, SVG_MODE_CUT);
    assert_false(m->patterns[0].has_fit);
    assert_int_equal(m->patterns[0].ncolors, 0);
    assert_int_equal(m->patterns[1].mode, SVG_MODE_CLAMP);
    assert_int_equal(m->patterns[1].ncolors, 4);
    assert_int_equal(m->patterns[1].colors[0].rgb, 0);
    assert_int_equal(m->patterns[1].colors[0].mode, SVG_MODE_FIX);
    assert_int_equal(m->patterns[1].colors[1].rgb, 0xff00ff);
    assert_int_equal(m->patterns[1].colors[1].mode, SVG_MODE_HANDLE);
    assert_int_equal(m->patterns[1].colors[2].rgb, 0x00ff00);
    assert_int_equal(m->patterns[1].colors[2].mode, SVG_MODE_SKIP);
    assert_int_equal(m->patterns[1].colors[3].rgb, 0xff0000); /* issue 16's outline mode */
    assert_int_equal(m->patterns[1].colors[3].mode, SVG_MODE_OUTLINE);
    scene_free(&d);
}

static void test_paths_resolved(void **state)
{
    (void)state;
    const char *text = "mesh: {obj: sheet.obj}\n"
                       "export: {obj: /abs/out.obj, layout: ../x/l.svg}\n";
    scene_desc *d = load_ok(text);
    assert_string_equal(d->meshes[0].obj, SCENES "sheet.obj");
    assert_string_equal(d->export_obj, "/abs/out.obj");
    assert_string_equal(d->export_layout, SCENES "../x/l.svg");
    scene_free(&d);
    /* a name without a directory: paths stay as written (from the current one) */
    kiri_error err;
    text = "mesh: {obj: tests/scenes/sheet.obj}\n";
    assert_int_equal(scene_load_string(text, strlen(text), "bare.yaml", &d, &err), KIRI_OK);
    assert_string_equal(d->meshes[0].obj, "tests/scenes/sheet.obj");
    scene_free(&d);
}

static const char *const type_names[] = {"fixed", "handle", "edge-strain", "triangle-strain",
                                         "area", "bending", "rectangle", "parallelogram",
                                         "plane"};

static void test_constraint_types_and_defaults(void **state)
{
    (void)state;
    scene_desc *d = load_ok(MESH "constraints:\n"
                                 "  - {type: fixed, on: boundary}\n"
                                 "  - {type: handle, on: interior, to: [1, 2, 3]}\n"
                                 "  - {type: edge-strain}\n"
                                 "  - {type: triangle-strain, range: [0.9, 1.1], weight: 0}\n"
                                 "  - {type: area, range: [0.5, 2]}\n"
                                 "  - {type: bending, weight: 0.5}\n"
                                 "  - {type: rectangle, on: creases}\n"
                                 "  - {type: parallelogram}\n"
                                 "  - {type: plane, weight: 3}\n"
                                 "  - {type: handle, on: all}\n");
    assert_int_equal(d->nconstraints, 10);
    for (size_t i = 0; i < 9; i++) {
        char want[16];
        snprintf(want, sizeof want, "set%zu", i);
        assert_string_equal(d->constraints[i].name, want);
        assert_int_equal(d->constraints[i].type, (scene_ctype)i);
        assert_string_equal(scene_ctype_name(d->constraints[i].type), type_names[i]);
        assert_int_equal(d->constraints[i].loc.line, (long)i + 3);
        assert_int_equal(d->constraints[i].loc.column, 5);
    }
    const scene_constraint *k = d->constraints;
    assert_true(k[0].weight == 1e6 && k[1].weight == 100 && k[2].weight == 1);
    assert_true(k[3].weight == 0 && k[5].weight == 0.5 && k[8].weight == 3);
    assert_true(k[2].range[0] == 1 && k[2].range[1] == 1);
    assert_true(k[3].range[0] == 0.9 && k[3].range[1] == 1.1);
    assert_true(k[4].range[0] == 0.5 && k[4].range[1] == 2);
    assert_int_equal(k[0].on.kind, SCENE_SEL_BOUNDARY);
    assert_int_equal(k[1].on.kind, SCENE_SEL_INTERIOR);
    assert_true(k[1].has_to && k[1].to[0] == 1 && k[1].to[2] == 3);
    assert_int_equal(k[2].on.kind, SCENE_SEL_ALL);
    assert_int_equal(k[2].on.loc.line, 5);
    assert_int_equal(k[6].on.kind, SCENE_SEL_CREASES);
    assert_false(k[9].has_to);
    assert_true(k[9].move[0] == 0 && k[9].move[1] == 0 && k[9].move[2] == 0);
    assert_true(scene_ctype_has_range(SCENE_C_BENDING) && !scene_ctype_has_range(SCENE_C_PLANE));
    scene_free(&d);
}

static void test_forces(void **state)
{
    (void)state;
    scene_desc *d = load_ok(MESH "forces: {gravity: 9.81}\n");
    assert_true(d->gravity[0] == 0 && d->gravity[1] == 0 && d->gravity[2] == -9.81);
    scene_free(&d);
    d = load_ok(MESH "forces: {gravity: [0, -1, 0]}\n");
    assert_true(d->gravity[1] == -1 && d->gravity[2] == 0);
    scene_free(&d);
    d = load_ok(MESH "forces: {}\n");
    assert_true(d->gravity[2] == 0);
    scene_free(&d);
}

static void test_solve_keys(void **state)
{
    (void)state;
    scene_desc *d = load_ok(MESH "solve: {mode: dynamic, preset: exact, accel: off, steps: 50,\n"
                                 "        dt: 0.02, damping: 0.1, max_iters: 300, tolerance: 1e-6}\n");
    scene_solve *s = &d->solve;
    assert_int_equal(s->mode, SCENE_DYNAMIC);
    assert_int_equal(s->preset, SCENE_EXACT);
    assert_int_equal(s->accel, 0);
    assert_true(s->has_steps && s->steps == 50);
    assert_true(s->has_dt && s->dt == 0.02);
    assert_true(s->has_damping && s->damping == 0.1);
    assert_true(s->has_max_iters && s->max_iters == 300);
    assert_true(s->has_tolerance && s->tolerance == 1e-6);
    scene_free(&d);
    d = load_ok(MESH "solve: {preset: draft, accel: true}\n");
    assert_int_equal(d->solve.preset, SCENE_DRAFT);
    assert_int_equal(d->solve.accel, 1);
    scene_free(&d);
}

static void test_steps(void **state)
{
    (void)state;
    scene_desc *d = load_ok(MESH "constraints:\n"
                                 "  - {name: a, type: area}\n"
                                 "  - {name: h1, type: handle, on: all}\n"
                                 "  - {name: h2, type: handle, on: all, to: [0, 0, 1]}\n"
                                 "steps:\n"
                                 "  - repeat: 3\n"
                                 "    move: {h2: [0, 0, 1], h1: [1, 0, 0]}\n"
                                 "    set: {a: {range: [0.5, 0.9]}, h1: {weight: 7}}\n");
    assert_int_equal(d->nsteps, 1);
    scene_step *s = &d->steps[0];
    assert_int_equal(s->loc.line, 7);
    assert_int_equal(s->loc.column, 5);
    assert_int_equal(s->repeat, 3);
    assert_int_equal(s->nmoves, 2);
    assert_int_equal(s->moves[0].set, 2);
    assert_true(s->moves[0].d[2] == 1);
    assert_int_equal(s->moves[1].set, 1);
    assert_int_equal(s->moves[1].loc.line, 8);
    assert_int_equal(s->moves[1].loc.column, 27);
    assert_int_equal(s->nsets, 2);
    assert_int_equal(s->sets[0].set, 0);
    assert_true(!s->sets[0].has_weight && s->sets[0].has_range && s->sets[0].range[1] == 0.9);
    assert_int_equal(s->sets[1].set, 1);
    assert_true(s->sets[1].has_weight && s->sets[1].weight == 7 && !s->sets[1].has_range);
    scene_free(&d);
}

static void test_material_and_glue(void **state)
{
    (void)state;
    scene_desc *d = load_ok("meshes: [{name: p, generate: [quad, 2, 2]}, {name: q, generate: [quad, 2, 2]}]\n"
                            "material: cloth\n"
                            "glue:\n"
                            "  - [{mesh: p, side: top}, {mesh: q, side: bottom}]\n"
                            "  - [{side: right}, {side: left}]\n");
    assert_string_equal(d->material, "cloth");
    assert_int_equal(d->material_loc.line, 2);
    assert_int_equal(d->material_loc.column, 11);
    assert_int_equal(d->nglue, 2);
    assert_int_equal(d->glue[0].loc.line, 4);
    assert_int_equal(d->glue[0].a.u.list.kids[0].kind, SCENE_SEL_SIDE);
    assert_int_equal(d->glue[0].a.u.list.kids[0].u.side, SCENE_SIDE_TOP);
    assert_int_equal(d->glue[0].b.u.list.kids[1].u.mesh, 1);
    scene_free(&d);
}

/* ---- selectors ---- */

/* The selector of the one constraint set in a scene with `on: SEL`. */
static scene_desc *load_on(const char *sel)
{
    char text[1024];
    snprintf(text, sizeof text,
             "meshes: [{name: sheet, generate: [quad, 2, 2]}, {name: other, generate: [hex, 1]}]\n"
             "constraints:\n"
             "  - {type: fixed, on: %s}\n",
             sel);
    return load_ok(text);
}

static void test_sel_words(void **state)
{
    (void)state;
    const char *words[] = {"all", "boundary", "interior", "creases"};
    scene_sel_kind kinds[] = {SCENE_SEL_ALL, SCENE_SEL_BOUNDARY, SCENE_SEL_INTERIOR,
                              SCENE_SEL_CREASES};
    for (int i = 0; i < 4; i++) {
        scene_desc *d = load_on(words[i]);
        assert_int_equal(d->constraints[0].on.kind, kinds[i]);
        assert_int_equal(d->constraints[0].on.loc.line, 3);
        assert_int_equal(d->constraints[0].on.loc.column, 23);
        scene_free(&d);
    }
}

static void test_sel_side(void **state)
{
    (void)state;
    const char *sides[] = {"left", "right", "bottom", "top"};
    for (int i = 0; i < 4; i++) {
        char sel[32];
        snprintf(sel, sizeof sel, "{side: %s}", sides[i]);
        scene_desc *d = load_on(sel);
        assert_int_equal(d->constraints[0].on.kind, SCENE_SEL_SIDE);
        assert_int_equal(d->constraints[0].on.u.side, (scene_side)i);
        scene_free(&d);
    }
}

static void test_sel_near(void **state)
{
    (void)state;
    scene_desc *d = load_on("{near: [1.5, -2], radius: 0.25}");
    const scene_sel *s = &d->constraints[0].on;
    assert_int_equal(s->kind, SCENE_SEL_NEAR);
    assert_true(s->u.near.u == 1.5 && s->u.near.v == -2 && s->u.near.radius == 0.25);
    scene_free(&d);
}

static void test_sel_inside(void **state)
{
    (void)state;
    scene_desc *d = load_on("{inside: [0, 1, 2, 3]}");
    const scene_sel *s = &d->constraints[0].on;
    assert_int_equal(s->kind, SCENE_SEL_INSIDE);
    assert_true(s->u.box[0] == 0 && s->u.box[1] == 1 && s->u.box[2] == 2 && s->u.box[3] == 3);
    scene_free(&d);
}

static void test_sel_polygon(void **state)
{
    (void)state;
    scene_desc *d = load_on("{polygon: [[0, 0], [4, 0], [4, 4], [0, 4.5]]}");
    const scene_sel *s = &d->constraints[0].on;
    assert_int_equal(s->kind, SCENE_SEL_POLYGON);
    assert_int_equal(s->u.polygon.npts, 4);
    assert_true(s->u.polygon.uv[2] == 4 && s->u.polygon.uv[7] == 4.5);
    scene_free(&d);
}

static void test_sel_pattern(void **state)
{
    (void)state;
    scene_desc *d = load_on("{pattern: fix}");
    assert_int_equal(d->constraints[0].on.kind, SCENE_SEL_PATTERN);
    assert_int_equal(d->constraints[0].on.u.pattern.mode, SVG_MODE_FIX);
    assert_null(d->constraints[0].on.u.pattern.id);
    scene_free(&d);
    d = load_on("{pattern: handle, id: corner}");
    assert_int_equal(d->constraints[0].on.u.pattern.mode, SVG_MODE_HANDLE);
    assert_string_equal(d->constraints[0].on.u.pattern.id, "corner");
    scene_free(&d);
}

static void test_sel_component_and_mesh(void **state)
{
    (void)state;
    scene_desc *d = load_on("{component: 3}");
    assert_int_equal(d->constraints[0].on.kind, SCENE_SEL_COMPONENT);
    assert_int_equal(d->constraints[0].on.u.component, 3);
    scene_free(&d);
    d = load_on("{mesh: other}");
    assert_int_equal(d->constraints[0].on.kind, SCENE_SEL_MESH);
    assert_int_equal(d->constraints[0].on.u.mesh, 1);
    scene_free(&d);
}

static void test_sel_intersection(void **state)
{
    (void)state;
    /* kids in the key table's order: side, near, ..., mesh */
    scene_desc *d = load_on("{mesh: sheet, near: [0, 0], radius: 1, side: top}");
    const scene_sel *s = &d->constraints[0].on;
    assert_int_equal(s->kind, SCENE_SEL_AND);
    assert_int_equal(s->loc.column, 23);
    assert_int_equal(s->u.list.n, 3);
    assert_int_equal(s->u.list.kids[0].kind, SCENE_SEL_SIDE);
    assert_int_equal(s->u.list.kids[0].loc.column, 62);
    assert_int_equal(s->u.list.kids[1].kind, SCENE_SEL_NEAR);
    assert_int_equal(s->u.list.kids[2].kind, SCENE_SEL_MESH);
    assert_int_equal(s->u.list.kids[2].u.mesh, 0);
    scene_free(&d);
}

static void test_sel_any_not(void **state)
{
    (void)state;
    scene_desc *d = load_on("{any: [{side: left}, {not: {any: [boundary, {component: 0}]}}]}");
    const scene_sel *s = &d->constraints[0].on;
    assert_int_equal(s->kind, SCENE_SEL_ANY);
    assert_int_equal(s->u.list.n, 2);
    assert_int_equal(s->u.list.kids[0].kind, SCENE_SEL_SIDE);
    const scene_sel *n = &s->u.list.kids[1];
    assert_int_equal(n->kind, SCENE_SEL_NOT);
    assert_int_equal(n->u.list.n, 1);
    assert_int_equal(n->u.list.kids[0].kind, SCENE_SEL_ANY);
    assert_int_equal(n->u.list.kids[0].u.list.kids[0].kind, SCENE_SEL_BOUNDARY);
    assert_int_equal(n->u.list.kids[0].u.list.kids[1].kind, SCENE_SEL_COMPONENT);
    scene_free(&d);
}

static void test_sel_alias_shared(void **state)
{
    (void)state;
    /* an anchored selector used twice is read twice */
    scene_desc *d = load_ok(MESH "constraints:\n"
                                 "  - {name: a, type: fixed, on: &edge {side: left}}\n"
                                 "  - {name: b, type: plane, on: *edge}\n");
    assert_int_equal(d->constraints[1].on.kind, SCENE_SEL_SIDE);
    assert_int_equal(d->constraints[1].on.u.side, SCENE_SIDE_LEFT);
    scene_free(&d);
}

/* ---- errors ---- */

static void test_err_yaml_syntax(void **state)
{
    (void)state;
    expect_err("mesh: {generate: [quad, 4, 4]\n", KIRI_ERR_PARSE, 2, 1,
               "did not find expected ',' or '}' while parsing a flow mapping (line 1)");
}

static void test_err_empty_and_root(void **state)
{
    (void)state;
    expect_err("", KIRI_ERR_PARSE, 1, 1,
               "the scene is empty: it needs at least one mesh (meshes: or mesh:)");
    expect_err("# only a comment\n", KIRI_ERR_PARSE, 1, 1,
               "the scene is empty: it needs at least one mesh (meshes: or mesh:)");
    expect_err("- a\n- b\n", KIRI_ERR_PARSE, 1, 1,
               "expected a map of scene keys (meshes, constraints, ...), got a list");
    expect_err("material: paper\n", KIRI_ERR_PARSE, 1, 1,
               "missing meshes: a scene needs at least one mesh (meshes: or mesh:)");
    expect_err(MESH "---\n" MESH, KIRI_ERR_PARSE, 2, 1,
               "a scene is one YAML document; a second one starts here");
}

static void test_err_unknown_key(void **state)
{
    (void)state;
    expect_err("meshs:\n  - generate: [quad, 1, 1]\n", KIRI_ERR_PARSE, 1, 1,
               "unknown key 'meshs' (did you mean 'meshes'?)");
    expect_err(MESH "constraints:\n  - {type: area, wieght: 3}\n", KIRI_ERR_PARSE, 3, 18,
               "constraints[0]: unknown key 'wieght' (did you mean 'weight'?)");
    expect_err(MESH "solve: {tol: 1}\n", KIRI_ERR_PARSE, 2, 9,
               "solve: unknown key 'tol' (did you mean 'tolerance'?)");
    expect_err("mesh:\n  generate: [quad, 1, 1]\n  colour: red\n", KIRI_ERR_PARSE, 3, 3,
               "mesh: unknown key 'colour'");
    expect_err(MESH "forces: {gravity: 1, wind: 2}\n", KIRI_ERR_PARSE, 2, 22,
               "forces: unknown key 'wind'");
}

static void test_err_duplicate_key(void **state)
{
    (void)state;
    expect_err(MESH "material: paper\nmaterial: cloth\n", KIRI_ERR_PARSE, 3, 1,
               "duplicate key 'material' (first at line 2)");
}

static void test_err_wrong_type(void **state)
{
    (void)state;
    expect_err(MESH "constraints:\n"
                    "  - {type: area}\n"
                    "  - {type: area}\n"
                    "  - {type: plane, weight: heavy}\n",
               KIRI_ERR_PARSE, 5, 27, "constraints[2].weight: expected a number, got 'heavy'");
    expect_err(MESH "constraints:\n  - {type: area, weight: [1]}\n", KIRI_ERR_PARSE, 3, 26,
               "constraints[0].weight: expected a number, got a list");
    expect_err(MESH "constraints:\n  - {type: area, weight: \"3\"}\n", KIRI_ERR_PARSE, 3, 26,
               "constraints[0].weight: expected a number, got '3'");
    expect_err(MESH "constraints: {type: area}\n", KIRI_ERR_PARSE, 2, 14,
               "constraints: expected a list, got a map");
    expect_err("mesh:\n  generate: [quad, 4, 4]\n  place: {translate: [1, x, 0]}\n",
               KIRI_ERR_PARSE, 3, 26, "mesh.place.translate[1]: expected a number, got 'x'");
    expect_err("mesh:\n  generate: [quad, 4, 4]\n  place: {rotate: [1, 2]}\n", KIRI_ERR_PARSE, 3,
               19, "mesh.place.rotate: expected 3 numbers, got 2");
    expect_err("mesh: {generate: [quad, 4.5, 4]}\n", KIRI_ERR_PARSE, 1, 25,
               "mesh.generate[1]: expected a whole number, got '4.5'");
    expect_err("mesh:\n", KIRI_ERR_PARSE, 1, 6, "mesh: expected a map, got nothing");
    expect_err(MESH "constraints:\n  - {type: fixed, on: [left]}\n", KIRI_ERR_PARSE, 3, 23,
               "constraints[0].on: expected a selector (a word or a map), got a list; "
               "{any: [...]} joins several");
    expect_err(MESH "glue: [[left]]\n", KIRI_ERR_PARSE, 2, 8,
               "glue[0]: expected a pair [SELECTOR, SELECTOR], got 1 selectors");
    expect_err(MESH "forces: {gravity: .inf}\n", KIRI_ERR_PARSE, 2, 19,
               "forces.gravity: expected a number, got '.inf'");
}

static void test_err_out_of_range(void **state)
{
    (void)state;
    expect_err(MESH "constraints:\n  - {type: area, weight: -1}\n", KIRI_ERR_RANGE, 3, 26,
               "constraints[0].weight: a weight must be >= 0, got -1");
    expect_err(MESH "constraints:\n  - {type: area, range: [1.2, 1]}\n", KIRI_ERR_RANGE, 3, 25,
               "constraints[0].range: [lo, hi] needs lo <= hi, got [1.2, 1]");
    expect_err(MESH "constraints:\n  - {type: area, range: [-1, 1]}\n", KIRI_ERR_RANGE, 3, 25,
               "constraints[0].range: [lo, hi] needs lo >= 0, got lo -1");
    expect_err(MESH "constraints:\n  - {name: h, type: handle, on: all}\n"
                    "steps:\n  - {repeat: 0, move: {h: [1, 0, 0]}}\n",
               KIRI_ERR_RANGE, 5, 14, "steps[0].repeat: must be at least 1, got 0");
    expect_err("mesh: {generate: [quad, 4, 4], subdivide: 9}\n", KIRI_ERR_RANGE, 1, 43,
               "mesh.subdivide: must be at most 8, got 9");
    expect_err("mesh: {generate: [quad, 4, 4], size: [1, 0]}\n", KIRI_ERR_RANGE, 1, 38,
               "mesh.size: a size must be > 0, got [1, 0]");
    expect_err("mesh: {generate: [quad, 4, 4], place: {scale: 0}}\n", KIRI_ERR_RANGE, 1, 47,
               "mesh.place.scale: must be > 0, got 0");
    expect_err(MESH "solve: {damping: 1.5}\n", KIRI_ERR_RANGE, 2, 18,
               "solve.damping: must be between 0 and 1, got 1.5");
    expect_err(MESH "solve: {dt: 0}\n", KIRI_ERR_RANGE, 2, 13, "solve.dt: must be > 0, got 0");
    expect_err(MESH "constraints:\n  - {type: fixed, on: {near: [0, 0], radius: -1}}\n",
               KIRI_ERR_RANGE, 3, 46, "constraints[0].on.radius: must be > 0, got -1");
    expect_err(MESH "constraints:\n  - {type: fixed, on: {inside: [2, 0, 1, 1]}}\n",
               KIRI_ERR_RANGE, 3, 32,
               "constraints[0].on.inside: expected [u0, v0, u1, v1] with u0 <= u1 and v0 <= v1");
    expect_err(MESH "constraints:\n  - {type: fixed, on: {polygon: [[0, 0], [1, 1]]}}\n",
               KIRI_ERR_RANGE, 3, 33, "constraints[0].on.polygon: expected at least 3 items, got 2");
    expect_err(MESH "constraints:\n  - {type: fixed, on: {component: -1}}\n", KIRI_ERR_RANGE, 3,
               35, "constraints[0].on.component: must be at least 0, got -1");
    expect_err("mesh:\n  generate: [quad, 4, 4]\n  patterns: [{file: tests/scenes/cut.svg, fit: [0, 0, 0, 1]}]\n",
               KIRI_ERR_RANGE, 3, 48,
               "mesh.patterns[0].fit: expected [u0, v0, u1, v1] with u0 < u1 and v0 < v1");
    expect_err("version: 2\n" MESH, KIRI_ERR_RANGE, 1, 10, "version: must be at most 1, got 2");
}

static void test_err_missing_value(void **state)
{
    (void)state;
    expect_err("mesh: {name: x}\n", KIRI_ERR_PARSE, 1, 7,
               "mesh: missing generate or obj: where the mesh comes from");
    expect_err("mesh: {generate: [quad, 1, 1], obj: a.obj}\n", KIRI_ERR_PARSE, 1, 32,
               "mesh: give generate or obj, not both");
    expect_err(MESH "mesh: {generate: [quad, 1, 1]}\n", KIRI_ERR_PARSE, 2, 1,
               "duplicate key 'mesh' (first at line 1)");
    expect_err(MESH "meshes: [{generate: [quad, 1, 1]}]\n", KIRI_ERR_PARSE, 1, 1,
               "give meshes: or mesh:, not both");
    expect_err(MESH "constraints:\n  - {name: x, weight: 1}\n", KIRI_ERR_PARSE, 3, 5,
               "constraints[0]: missing type (fixed, handle, edge-strain, triangle-strain, area, "
               "bending, rectangle, parallelogram or plane)");
    expect_err(MESH "constraints:\n  - {type: fixed}\n", KIRI_ERR_PARSE, 3, 5,
               "constraints[0]: missing on: which vertices the fixed set takes");
    expect_err("mesh:\n  generate: [quad, 4, 4]\n  patterns:\n    - mode: cut\n", KIRI_ERR_PARSE,
               4, 7, "mesh.patterns[0]: missing file: the SVG drawing of the pattern");
    expect_err(MESH "constraints:\n  - {type: fixed, on: {near: [1, 1]}}\n", KIRI_ERR_PARSE, 3,
               24, "constraints[0].on.near: near needs a radius: {near: [u, v], radius: r}");
    expect_err(MESH "constraints:\n  - {type: fixed, on: {radius: 1}}\n", KIRI_ERR_PARSE, 3, 24,
               "constraints[0].on: radius goes with near: {near: [u, v], radius: r}");
    expect_err(MESH "constraints:\n  - {type: fixed, on: {id: x}}\n", KIRI_ERR_PARSE, 3, 24,
               "constraints[0].on: id goes with pattern: {pattern: fix, id: NAME}");
    expect_err(MESH "constraints:\n  - {type: fixed, on: {}}\n", KIRI_ERR_PARSE, 3, 23,
               "constraints[0].on: an empty selector: give all, boundary, interior, creases or a "
               "key (side, near, inside, polygon, pattern, component, mesh, any, not)");
    expect_err(MESH "constraints:\n  - {name: h, type: handle, on: all}\nsteps:\n  - {repeat: 2}\n",
               KIRI_ERR_PARSE, 5, 5, "steps[0]: a step needs move or set");
    expect_err(MESH "constraints:\n  - {name: s, type: area}\nsteps:\n  - {set: {s: {}}}\n",
               KIRI_ERR_PARSE, 5, 15, "steps[0].set.s: give weight or range");
    expect_err("mesh: {generate: [quad, 4]}\n", KIRI_ERR_PARSE, 1, 18,
               "mesh.generate: quad takes 2 numbers (W H), got 1");
}

static void test_err_misplaced_value(void **state)
{
    (void)state;
    expect_err(MESH "constraints:\n  - {type: rectangle, range: [1, 1]}\n", KIRI_ERR_PARSE, 3,
               23, "constraints[0]: a rectangle set takes no range");
    expect_err(MESH "constraints:\n  - {type: area, move: [1, 0, 0]}\n", KIRI_ERR_PARSE, 3, 18,
               "constraints[0]: only a handle takes move (this set is area)");
    expect_err(MESH "constraints:\n  - {type: handle, on: all, move: [1, 0, 0], to: [0, 0, 0]}\n",
               KIRI_ERR_PARSE, 3, 46, "constraints[0]: give move or to, not both");
    expect_err(MESH "constraints:\n  - {name: p, type: plane}\nsteps:\n  - {set: {p: {range: [1, 1]}}}\n",
               KIRI_ERR_PARSE, 5, 16, "steps[0].set.p: a plane set takes no range");
}

static void test_err_unknown_name(void **state)
{
    (void)state;
    expect_err(MESH "constraints:\n  - {name: pull, type: handle, on: all}\n"
                    "steps:\n  - {move: {pul: [1, 0, 0]}}\n",
               KIRI_ERR_PARSE, 5, 13,
               "steps[0].move: no constraint set is called 'pul' (did you mean 'pull'?)");
    expect_err(MESH "constraints:\n  - {name: stretch, type: edge-strain}\n"
                    "steps:\n  - {move: {stretch: [1, 0, 0]}}\n",
               KIRI_ERR_PARSE, 5, 13,
               "steps[0].move: 'stretch' is an edge-strain set; only a handle moves");
    expect_err(MESH "steps:\n  - {set: {x: {weight: 1}}}\n", KIRI_ERR_PARSE, 3, 12,
               "steps[0].set: no constraint set is called 'x'");
    expect_err("meshes:\n  - {name: left, generate: [quad, 2, 2]}\n  - {name: right, generate: [quad, 2, 2]}\n"
               "glue:\n  - [{mesh: left}, {mesh: rihgt}]\n",
               KIRI_ERR_PARSE, 5, 27, "glue[0][1].mesh: no mesh is called 'rihgt' (did you mean 'right'?)");
    expect_err(MESH "constraints:\n  - {type: fixed, on: {mesh: sheet}}\n", KIRI_ERR_PARSE, 3, 30,
               "constraints[0].on.mesh: no mesh is called 'sheet'");
    expect_err(MESH "constraints:\n  - {type: fixed, on: boundry}\n", KIRI_ERR_PARSE, 3, 23,
               "constraints[0].on: unknown selector 'boundry' (did you mean 'boundary'?)");
    expect_err(MESH "constraints:\n  - {type: edge-strian}\n", KIRI_ERR_PARSE, 3, 12,
               "constraints[0].type: unknown constraint type 'edge-strian' (did you mean "
               "'edge-strain'?)");
    expect_err(MESH "constraints:\n  - {type: tri}\n", KIRI_ERR_PARSE, 3, 12,
               "constraints[0].type: unknown constraint type 'tri' (did you mean "
               "'triangle-strain'?)");
    expect_err(MESH "material: papr\n", KIRI_ERR_PARSE, 2, 11,
               "material: unknown material 'papr' (did you mean 'paper'?)");
    expect_err("mesh: {generate: [quadd, 4, 4]}\n", KIRI_ERR_PARSE, 1, 19,
               "mesh.generate[0]: unknown mesh kind 'quadd' (did you mean 'quad'?)");
    expect_err(MESH "solve: {mode: fast}\n", KIRI_ERR_PARSE, 2, 15,
               "solve.mode: unknown mode 'fast' (one of: static, dynamic)");
    expect_err(MESH "constraints:\n  - {type: fixed, on: {side: lft}}\n", KIRI_ERR_PARSE, 3, 30,
               "constraints[0].on.side: unknown side 'lft' (did you mean 'left'?)");
    expect_err("mesh:\n  generate: [quad, 4, 4]\n  patterns: [{file: tests/scenes/cut.svg, colors: {reed: cut}}]\n",
               KIRI_ERR_PARSE, 3, 52,
               "mesh.patterns[0].colors: 'reed' is not a colour (#rrggbb, #rgb, rgb(r,g,b) or a CSS name)");
}

static void test_err_duplicate_names(void **state)
{
    (void)state;
    expect_err("meshes:\n  - {name: mesh1, generate: [quad, 1, 1]}\n  - {generate: [quad, 1, 1]}\n",
               KIRI_ERR_PARSE, 3, 5, "meshes[1]: meshes[0] is called 'mesh1' already");
    expect_err(MESH "constraints:\n  - {name: a, type: area}\n  - {name: a, type: plane}\n",
               KIRI_ERR_PARSE, 4, 12, "constraints[1]: constraints[0] is called 'a' already");
    expect_err(MESH "constraints:\n  - {name: h, type: handle, on: all}\n"
                    "steps:\n  - {move: {h: [1, 0, 0], h: [0, 1, 0]}}\n",
               KIRI_ERR_PARSE, 5, 27, "steps[0].move: duplicate key 'h'");
}

static void test_err_missing_files(void **state)
{
    (void)state;
    scene_desc *d = (scene_desc *)1;
    kiri_error err;
    const char *text = "mesh:\n"
                       "  generate: [quad, 4, 4]\n"
                       "  patterns:\n"
                       "    - mode: cut\n"
                       "      file: nothere.svg\n";
    assert_int_equal(scene_load_string(text, strlen(text), SCENES "t.yaml", &d, &err),
                     KIRI_ERR_IO);
    assert_null(d);
    assert_string_equal(err.file, SCENES "t.yaml");
    assert_int_equal(err.line, 5);
    assert_int_equal(err.column, 7);
    assert_string_equal(err.message, "mesh.patterns[0].file: cannot read '" SCENES
                                     "nothere.svg': No such file or directory");
    text = "meshes:\n  - name: s\n    obj: missing.obj\n";
    assert_int_equal(scene_load_string(text, strlen(text), SCENES "t.yaml", &d, &err),
                     KIRI_ERR_IO);
    assert_int_equal(err.line, 3);
    assert_int_equal(err.column, 5);
    assert_string_equal(err.message, "meshes[0].obj: cannot read '" SCENES
                                     "missing.obj': No such file or directory");
    text = "mesh: {obj: .}\n";
    assert_int_equal(scene_load_string(text, strlen(text), SCENES "t.yaml", &d, &err),
                     KIRI_ERR_IO);
    assert_string_equal(err.message, "mesh.obj: '" SCENES ".' is not a file");
    assert_int_equal(scene_load(SCENES "no-such.yaml", &d, &err), KIRI_ERR_IO);
    assert_null(d);
    assert_string_equal(err.file, SCENES "no-such.yaml");
    assert_string_equal(err.message, "cannot open: No such file or directory");
}

static void test_err_nesting_and_aliases(void **state)
{
    (void)state;
    char text[4096];
    size_t at = (size_t)snprintf(text, sizeof text, MESH "constraints:\n  - {type: fixed, on: ");
    for (int i = 0; i < 40; i++)
        at += (size_t)snprintf(text + at, sizeof text - at, "{not: ");
    at += (size_t)snprintf(text + at, sizeof text - at, "all");
    for (int i = 0; i < 40; i++)
        at += (size_t)snprintf(text + at, sizeof text - at, "}");
    snprintf(text + at, sizeof text - at, "}\n");
    scene_desc *d = (scene_desc *)1;
    kiri_error err;
    assert_int_equal(scene_load_string(text, strlen(text), "t.yaml", &d, &err), KIRI_ERR_RANGE);
    assert_null(d);
    assert_non_null(strstr(err.message, "selectors nest more than 32 deep"));
    /* a selector that contains itself */
    const char *cycle = MESH "constraints:\n  - {type: fixed, on: &s {not: *s}}\n";
    int st = scene_load_string(cycle, strlen(cycle), "t.yaml", &d, &err);
    assert_int_not_equal(st, KIRI_OK);
    assert_int_equal(err.status, st);
    assert_null(d);
    /* a billion laughs */
    const char *laughs = "a: &a [x, x, x, x, x, x, x, x, x]\n"
                         "b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
                         "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\n"
                         "d: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c]\n"
                         "e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]\n"
                         MESH "constraints:\n  - {type: fixed, on: {any: [*e, *e, *e, *e]}}\n";
    assert_int_not_equal(scene_load_string(laughs, strlen(laughs), "t.yaml", &d, &err), KIRI_OK);
    assert_null(d);
}

static void test_err_record_cleared_on_success(void **state)
{
    (void)state;
    scene_desc *d;
    kiri_error err;
    assert_int_equal(scene_load_string("x: 1\n", 5, "t.yaml", &d, &err), KIRI_ERR_PARSE);
    assert_int_equal(err.status, KIRI_ERR_PARSE);
    assert_int_equal(scene_load_string(MESH, strlen(MESH), "t.yaml", &d, &err), KIRI_OK);
    assert_int_equal(err.status, KIRI_OK);
    assert_int_equal(err.line, 0);
    assert_string_equal(err.message, "");
    scene_free(&d);
    /* err NULL: the status alone */
    assert_int_equal(scene_load_string("x: 1\n", 5, "t.yaml", &d, NULL), KIRI_ERR_PARSE);
    assert_null(d);
    assert_int_equal(scene_load_string(MESH, strlen(MESH), NULL, &d, NULL), KIRI_OK);
    assert_string_equal(d->name, "scene");
    scene_free(&d);
}

static void test_not_nul_terminated(void **state)
{
    (void)state;
    char buf[64];
    memcpy(buf, MESH, strlen(MESH));
    memset(buf + strlen(MESH), 'x', sizeof buf - strlen(MESH));
    scene_desc *d;
    kiri_error err;
    assert_int_equal(scene_load_string(buf, strlen(MESH), "t.yaml", &d, &err), KIRI_OK);
    scene_free(&d);
}

/* The fuzzer's seeds are scenes that load (as if they sat in tests/scenes/,
 * where the fuzz target names its input), so it starts past the checks. */
static void test_corpus_seeds_load(void **state)
{
    (void)state;
    DIR *dir = opendir("tests/scene_corpus");
    assert_non_null(dir);
    struct dirent *e;
    int seen = 0;
    while ((e = readdir(dir))) {
        if (e->d_name[0] == '.')
            continue;
        char path[512], name[512], text[8192];
        snprintf(path, sizeof path, "tests/scene_corpus/%s", e->d_name);
        snprintf(name, sizeof name, SCENES "%s", e->d_name);
        FILE *f = fopen(path, "rb");
        assert_non_null(f);
        size_t len = fread(text, 1, sizeof text, f);
        fclose(f);
        scene_desc *d;
        kiri_error err;
        if (scene_load_string(text, len, name, &d, &err))
            fail_msg("%s:%ld:%ld: %s", path, err.line, err.column, err.message);
        scene_free(&d);
        seen++;
    }
    closedir(dir);
    assert_true(seen >= 4);
}

/* Every allocation of a load, failed in turn: NOMEM each time, never a leak
 * (the sanitized build checks the leaks), then success. */
static void test_alloc_failures(void **state)
{
    (void)state;
    const char *files[] = {SCENES "example.yaml", "tests/scene_corpus/selectors.yaml"};
    size_t sets[] = {3, 6};
    for (int f = 0; f < 2; f++) {
        int failed = 0;
        for (long n = 0;; n++) {
            scene_desc *d = (scene_desc *)1;
            kiri_error err;
            kiri_alloc_fail_after(n);
            int st = scene_load(files[f], &d, &err);
            kiri_alloc_fail_after(-1);
            if (st == KIRI_OK) {
                assert_int_equal(d->nconstraints, sets[f]);
                scene_free(&d);
                break;
            }
            if (st != KIRI_ERR_NOMEM || err.status != KIRI_ERR_NOMEM)
                fail_msg("%s n=%ld: status %d (%s), not out of memory", files[f], n, st,
                         err.message);
            assert_null(d);
            failed++;
            assert_true(n < 10000);
        }
        assert_true(failed > 20);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_example_file),
        cmocka_unit_test(test_defaults),
        cmocka_unit_test(test_mesh_default_names),
        cmocka_unit_test(test_mesh_size_subdivide_place),
        cmocka_unit_test(test_pattern_keys),
        cmocka_unit_test(test_paths_resolved),
        cmocka_unit_test(test_constraint_types_and_defaults),
        cmocka_unit_test(test_forces),
        cmocka_unit_test(test_solve_keys),
        cmocka_unit_test(test_steps),
        cmocka_unit_test(test_material_and_glue),
        cmocka_unit_test(test_sel_words),
        cmocka_unit_test(test_sel_side),
        cmocka_unit_test(test_sel_near),
        cmocka_unit_test(test_sel_inside),
        cmocka_unit_test(test_sel_polygon),
        cmocka_unit_test(test_sel_pattern),
        cmocka_unit_test(test_sel_component_and_mesh),
        cmocka_unit_test(test_sel_intersection),
        cmocka_unit_test(test_sel_any_not),
        cmocka_unit_test(test_sel_alias_shared),
        cmocka_unit_test(test_err_yaml_syntax),
        cmocka_unit_test(test_err_empty_and_root),
        cmocka_unit_test(test_err_unknown_key),
        cmocka_unit_test(test_err_duplicate_key),
        cmocka_unit_test(test_err_wrong_type),
        cmocka_unit_test(test_err_out_of_range),
        cmocka_unit_test(test_err_missing_value),
        cmocka_unit_test(test_err_misplaced_value),
        cmocka_unit_test(test_err_unknown_name),
        cmocka_unit_test(test_err_duplicate_names),
        cmocka_unit_test(test_err_missing_files),
        cmocka_unit_test(test_err_nesting_and_aliases),
        cmocka_unit_test(test_err_record_cleared_on_success),
        cmocka_unit_test(test_not_nul_terminated),
        cmocka_unit_test(test_corpus_seeds_load),
        cmocka_unit_test(test_alloc_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
