/* test_pipe_live.c - live changes take the shortest path through the stages
 * (DESIGN's table): the stage counters show that a weight change refactors
 * without redoing the cut or the analysis, that a pattern change redoes the
 * cut but not the mesh, that a handle move only iterates, and that a bad
 * pattern keeps the last good state until it is fixed. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "fixtures.h"
#include "pipeline/pipeline.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char dir[64], scene_path[128], pattern_path[128];

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (!f || fputs(text, f) < 0 || fclose(f))
        fail_msg("cannot write %s", path);
}

static const char *slit(double x0, double x1)
{
    static char buf[400];
    snprintf(buf, sizeof buf,
             "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 10 10\">\n"
             "<path d=\"M%g 5 L%g 5\" stroke=\"black\" fill=\"none\"/>\n</svg>\n",
             x0, x1);
    return buf;
}

/* The scene with its handle's move and the stretch weight as given. */
static const char *scene_text(double move, double weight, const char *fix_side, int n)
{
    static char buf[1200];
    snprintf(buf, sizeof buf,
             "meshes:\n"
             "  - {name: sheet, generate: [quad, %d, %d], size: [10, 10],\n"
             "     patterns: [{file: slit.svg}]}\n"
             "material: paper\n"
             "constraints:\n"
             "  - {name: stretch, type: edge-strain, weight: %g, range: [1, 1], on: all}\n"
             "  - {name: base, type: fixed, on: {side: %s}}\n"
             "  - {name: pull, type: handle, on: {side: right}, move: [%g, 0, 1]}\n"
             "solve: {preset: draft}\n",
             n, n, weight, fix_side, move);
    return buf;
}

static scene_desc *load(const char *text)
{
    write_text(scene_path, text);
    scene_desc *d = NULL;
    kiri_error err;
    if (scene_load(scene_path, &d, &err))
        fail_msg("scene: %s", err.message);
    return d;
}

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "/tmp/kiri_test_live_XXXXXX");
    if (!mkdtemp(dir))
        return -1;
    snprintf(scene_path, sizeof scene_path, "%s/s.yaml", dir);
    snprintf(pattern_path, sizeof pattern_path, "%s/slit.svg", dir);
    write_text(pattern_path, slit(3, 7));
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    unlink(scene_path);
    unlink(pattern_path);
    rmdir(dir);
    return 0;
}

static pipeline *started(void)
{
    write_text(pattern_path, slit(3, 7));
    pipeline *p = pipe_new(NULL);
    assert_non_null(p);
    kiri_error err;
    if (pipe_run_scene(p, load(scene_text(1, 1e4, "left", 10)), NULL, &err))
        fail_msg("run: %s", err.message);
    return p;
}

static int ran(const pipeline *p, pipe_stage s) { return (pipe_get_stats(p)->last >> s & 1) != 0; }

static size_t set_named(const pipeline *p, const char *name)
{
    for (size_t i = 0; i < pipe_nsets(p); i++)
        if (!strcmp(pipe_set_at(p, i)->name, name))
            return i;
    fail_msg("no set %s", name);
    return 0;
}

static void test_weight_change_refactors_only(void **state)
{
    (void)state;
    pipeline *p = started();
    long cuts = pipe_get_stats(p)->runs[PIPE_CUT], analyses = pipe_get_stats(p)->runs[PIPE_ANALYSE];
    kiri_error err;
    assert_int_equal(pipe_update(p, load(scene_text(1, 2e4, "left", 10)), NULL, 0, NULL, &err), 0);
    assert_true(ran(p, PIPE_FACTORIZE) && ran(p, PIPE_SOLVE));
    assert_false(ran(p, PIPE_MESH) || ran(p, PIPE_CUT) || ran(p, PIPE_ANALYSE));
    assert_int_equal(pipe_get_stats(p)->runs[PIPE_CUT], cuts);
    assert_int_equal(pipe_get_stats(p)->runs[PIPE_ANALYSE], analyses);
    assert_true(pipe_set_at(p, set_named(p, "stretch"))->weight == 2e4);
    /* the same through the front end's edit */
    assert_int_equal(pipe_set_weight(p, set_named(p, "stretch"), 4e4, &err), 0);
    assert_int_equal(pipe_solve(p, NULL, &err), 0);
    assert_true(ran(p, PIPE_FACTORIZE) && !ran(p, PIPE_ANALYSE) && !ran(p, PIPE_CUT));
    pipe_free(&p);
}

static void test_handle_move_only_iterates(void **state)
{
    (void)state;
    pipeline *p = started();
    double z0 = 0;
    const mesh *m = pipe_sheet(p);
    for (size_t v = 0; v < m->nv; v++)
        z0 = fmax(z0, m->x[3 * v + 2]);
    kiri_error err;
    assert_int_equal(pipe_update(p, load(scene_text(1, 1e4, "left", 10)), NULL, 0, NULL, &err), 0);
    const double d[3] = {0, 0, 2};
    assert_int_equal(pipe_move_handle(p, set_named(p, "pull"), d, &err), 0);
    assert_int_equal(pipe_solve(p, NULL, &err), 0);
    assert_true(ran(p, PIPE_SOLVE));
    assert_false(ran(p, PIPE_FACTORIZE) || ran(p, PIPE_ANALYSE) || ran(p, PIPE_CUT));
    double z1 = 0;
    m = pipe_sheet(p);
    for (size_t v = 0; v < m->nv; v++)
        z1 = fmax(z1, m->x[3 * v + 2]);
    assert_true(z1 > z0 + 1); /* the pulled side went up with its target */
    /* a move written in the scene is the same kind of change */
    assert_int_equal(pipe_update(p, load(scene_text(2, 1e4, "left", 10)), NULL, 0, NULL, &err), 0);
    assert_true(ran(p, PIPE_SOLVE) && !ran(p, PIPE_FACTORIZE) && !ran(p, PIPE_ANALYSE));
    pipe_free(&p);
}

static void test_selector_change_rebuilds_constraints(void **state)
{
    (void)state;
    pipeline *p = started();
    kiri_error err;
    assert_int_equal(pipe_update(p, load(scene_text(1, 1e4, "bottom", 10)), NULL, 0, NULL, &err), 0);
    assert_true(ran(p, PIPE_SELECT) && ran(p, PIPE_CONSTRAINTS) && ran(p, PIPE_ANALYSE));
    assert_false(ran(p, PIPE_MESH) || ran(p, PIPE_CUT) || ran(p, PIPE_PATTERNS));
    pipe_free(&p);
}

static void test_pattern_change_recuts_not_remeshes(void **state)
{
    (void)state;
    pipeline *p = started();
    double len0 = pipe_mesh_at(p, 0)->cut_length;
    write_text(pattern_path, slit(2, 8));
    const char *changed[] = {pattern_path};
    kiri_error err;
    assert_int_equal(pipe_update(p, NULL, changed, 1, NULL, &err), 0);
    assert_true(ran(p, PIPE_PATTERNS) && ran(p, PIPE_CUT) && ran(p, PIPE_ANALYSE));
    assert_false(ran(p, PIPE_MESH));
    assert_true(fabs(pipe_mesh_at(p, 0)->cut_length - 1.5 * len0) < 1e-9 * len0);
    /* a mesh section change does regenerate */
    assert_int_equal(pipe_update(p, load(scene_text(1, 1e4, "left", 12)), NULL, 0, NULL, &err), 0);
    assert_true(ran(p, PIPE_MESH));
    pipe_free(&p);
}

static void test_bad_pattern_keeps_last_state(void **state)
{
    (void)state;
    pipeline *p = started();
    size_t nv = mesh_n_vertices(pipe_sheet(p));
    double e = pipe_report(p)->energy;
    write_text(pattern_path, "<svg xmlns=\"http://www.w3.org/2000/svg\"><path d=\"M 1 2 L\"");
    const char *changed[] = {pattern_path};
    kiri_error err;
    assert_int_not_equal(pipe_update(p, NULL, changed, 1, NULL, &err), 0);
    assert_non_null(strstr(err.file, "slit.svg"));
    assert_int_equal(mesh_n_vertices(pipe_sheet(p)), nv);
    assert_true(pipe_report(p)->energy == e);
    /* fixed, and saved again: it resumes */
    write_text(pattern_path, slit(2, 8));
    assert_int_equal(pipe_update(p, NULL, changed, 1, NULL, &err), 0);
    assert_true(mesh_n_vertices(pipe_sheet(p)) > nv);
    pipe_free(&p);
}

static void test_switch_off_and_on(void **state)
{
    (void)state;
    pipeline *p = started();
    kiri_error err;
    size_t s = set_named(p, "base");
    assert_true(pipe_set_is_enabled(p, s));
    assert_int_equal(pipe_set_enabled(p, s, 0, &err), 0);
    assert_false(pipe_set_is_enabled(p, s));
    assert_int_equal(pipe_solve(p, NULL, &err), 0);
    assert_true(ran(p, PIPE_FACTORIZE) && !ran(p, PIPE_ANALYSE));
    assert_int_equal(pipe_set_enabled(p, s, 1, &err), 0);
    assert_true(pipe_set_is_enabled(p, s));
    assert_int_not_equal(pipe_set_weight(p, s, -1, &err), 0);
    assert_int_not_equal(pipe_set_range(p, s, 1, 1, &err), 0); /* fixed sets have none */
    pipe_free(&p);
}

static int cancel_at_once(void *data, const pipe_progress *pr)
{
    (void)data;
    assert_non_null(pipe_live_positions(pr->live));
    return 1;
}

static void test_cancel_and_files(void **state)
{
    (void)state;
    pipeline *p = started();
    assert_int_equal(pipe_nfiles(p), 2);
    assert_string_equal(pipe_file_at(p, 0), scene_path);
    assert_non_null(strstr(pipe_file_at(p, 1), "slit.svg"));
    pipe_options o;
    pipe_options_default(&o);
    o.progress = cancel_at_once;
    kiri_error err;
    assert_int_equal(pipe_restart(p, &o, &err), 0);
    assert_int_equal(pipe_report(p)->stop, PD_STOP_CANCELLED);
    atomic_int flag = 1;
    pipe_options_default(&o);
    o.cancel = &flag;
    assert_int_equal(pipe_solve(p, &o, &err), 0);
    assert_int_equal(pipe_report(p)->stop, PD_STOP_CANCELLED);
    pipe_free(&p);
}

/* forces.perturb: 0 keeps a sheet pulled in its plane flat; a ripple lets it leave. */
static void test_perturb(void **state)
{
    (void)state;
    double zmax[2];
    for (int k = 0; k < 2; k++) {
        char text[600];
        snprintf(text, sizeof text,
                 "mesh: {generate: [quad, 8, 8], size: [10, 10]}\n"
                 "material: paper\n"
                 "constraints:\n"
                 "  - {name: base, type: fixed, on: {side: left}}\n"
                 "  - {name: pull, type: handle, on: {side: right}, move: [-2, 0, 0]}\n"
                 "forces: {perturb: %g}\n",
                 k ? 0.01 : 0.0);
        pipeline *p = pipe_new(NULL);
        kiri_error err;
        if (pipe_run_scene(p, load(text), NULL, &err))
            fail_msg("run: %s", err.message);
        const mesh *m = pipe_sheet(p);
        zmax[k] = 0;
        for (size_t v = 0; v < m->nv; v++)
            zmax[k] = fmax(zmax[k], fabs(m->x[3 * v + 2]));
        pipe_free(&p);
    }
    assert_true(zmax[0] == 0);
    assert_true(zmax[1] > 1e-3);
    write_text(scene_path, "mesh: {generate: [quad, 2, 2]}\nforces: {perturb: -1}\n");
    scene_desc *d = NULL;
    kiri_error err;
    assert_int_not_equal(scene_load(scene_path, &d, &err), 0);
    assert_non_null(strstr(err.message, "perturb"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_weight_change_refactors_only),
        cmocka_unit_test(test_handle_move_only_iterates),
        cmocka_unit_test(test_selector_change_rebuilds_constraints),
        cmocka_unit_test(test_pattern_change_recuts_not_remeshes),
        cmocka_unit_test(test_bad_pattern_keeps_last_state),
        cmocka_unit_test(test_switch_off_and_on),
        cmocka_unit_test(test_cancel_and_files),
        cmocka_unit_test(test_perturb),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
