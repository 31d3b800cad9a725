/* test_layout.c - the cut layout SVG: read back by kiri's SVG reader it gives the
 * cut length map_apply made, the sheet's perimeter, folds; same bytes twice; atomic. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "base/alloc.h"
#include "map/map.h"
#include "mesh/mesh.h"
#include "mesh/mesh_gen.h"
#include "mesh/mesh_layout.h"
#include "svg/svg.h"

#include "fixtures.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char tmpdir[64];

static int setup_dir(void **state)
{
    (void)state;
    return fixture_tmpdir(tmpdir, sizeof tmpdir, "layout");
}

static int teardown_dir(void **state)
{
    (void)state;
    fixture_rmdir(tmpdir);
    return 0;
}

static void path_in_dir(char *buf, size_t size, const char *name)
{
    snprintf(buf, size, "%s/%s", tmpdir, name);
}

static size_t files_in_dir(void)
{
    long n = fixture_count_files(tmpdir);
    assert_true(n >= 0);
    return (size_t)n;
}

static char *slurp(const char *path, size_t *len)
{
    char *text = fixture_read_file(path, len);
    assert_non_null(text);
    return text;
}

static void put_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static void assert_rel(double got, double want, double rel)
{
    if (!(fabs(got - want) <= rel * fabs(want)))
        fail_msg("%.17g, expected %.17g within %g relative", got, want, rel);
}

static void write_ok(const mesh *m, const char *path, const mesh_layout_options *o,
                     mesh_layout_stats *st)
{
    kiri_error err = {0};
    int rc = mesh_layout_write(m, path, o, st, &err);
    if (rc)
        fail_msg("mesh_layout_write: %s: %s", err.file, err.message);
}

/* What the SVG reader gives back, per mode. */
typedef struct readback {
    size_t shapes[SVG_MODE_COUNT], closed[SVG_MODE_COUNT];
    double length[SVG_MODE_COUNT];
    svg_doc *doc;
} readback;

static void read_back(const char *path, readback *rb)
{
    memset(rb, 0, sizeof *rb);
    kiri_error err = {0};
    int rc = svg_parse_file(path, NULL, &rb->doc, &err);
    if (rc)
        fail_msg("svg_parse_file: %s:%ld: %s", err.file, err.line, err.message);
    assert_int_equal(rb->doc->nwarnings_total, 0);
    for (size_t i = 0; i < rb->doc->nshapes; i++) {
        const svg_shape *s = &rb->doc->shapes[i];
        assert_true(s->explicit_mode);
        rb->shapes[s->mode]++;
        rb->closed[s->mode] += s->closed != 0;
        for (size_t k = 0; k + 1 < s->npts + (s->closed ? 1 : 0); k++) {
            const double *p = &s->pts[2 * k], *q = &s->pts[2 * ((k + 1) % s->npts)];
            rb->length[s->mode] += hypot(q[0] - p[0], q[1] - p[1]);
        }
    }
}

/* The inverse of the affine map t (SVG order a b c d e f). */
static void invert(const double t[6], double inv[6])
{
    double det = t[0] * t[3] - t[1] * t[2];
    inv[0] = t[3] / det;
    inv[1] = -t[1] / det;
    inv[2] = -t[2] / det;
    inv[3] = t[0] / det;
    inv[4] = -(inv[0] * t[4] + inv[2] * t[5]);
    inv[5] = -(inv[1] * t[4] + inv[3] * t[5]);
}

/* A 100 x 100 drawing: an open diagonal slit, a closed triangle, a fold. */
static const char pattern[] =
    "<svg xmlns='http://www.w3.org/2000/svg' width='100mm' height='100mm' viewBox='0 0 100 100'>\n"
    "<path data-kiri='cut' d='M 22 33 L 68 47' stroke='black' fill='none'/>\n"
    "<path data-kiri='cut' d='M 30 60 L 70 62 L 55 85 Z' stroke='black' fill='none'/>\n"
    "<path data-kiri='fold' d='M 12 12 L 88 18' stroke='blue' fill='none'/>\n"
    "</svg>\n";

/* Cut pattern into a 10 x 10 quad sheet; t receives the fit, r the result. */
static void cut_sheet(mesh *m, svg_doc **doc, double t[6], map_result *r)
{
    kiri_error err = {0};
    mesh_init(m);
    assert_int_equal(mesh_gen_quad(m, 10, 10, NULL), KIRI_OK);
    assert_int_equal(svg_parse_memory(pattern, strlen(pattern), "p.svg", NULL, doc, &err), KIRI_OK);
    assert_int_equal(map_fit(m, *doc, NULL, t, &err), KIRI_OK);
    map_result_init(r);
    const svg_doc *docs[1] = {*doc};
    int rc = map_apply(m, docs, NULL, 1, NULL, r, &err);
    if (rc)
        fail_msg("map_apply: %s", err.message);
    assert_true(r->edges_cut > 0);
    assert_true(r->creases > 0);
}

static void test_pattern_round_trip(void **state)
{
    (void)state;
    mesh m;
    svg_doc *doc = NULL;
    double t[6], inv[6];
    map_result r;
    cut_sheet(&m, &doc, t, &r);
    invert(t, inv);
    double scale = sqrt(fabs(t[0] * t[3] - t[1] * t[2])); /* rest units per user unit */

    mesh_layout_options o = mesh_layout_options_default();
    o.has_transform = 1;
    memcpy(o.transform, inv, sizeof inv);
    o.has_viewbox = 1;
    o.viewbox[0] = doc->vb_x;
    o.viewbox[1] = doc->vb_y;
    o.viewbox[2] = doc->vb_w;
    o.viewbox[3] = doc->vb_h;
    o.unit = "mm";
    char path[256];
    path_in_dir(path, sizeof path, "layout.svg");
    mesh_layout_stats st;
    write_ok(&m, path, &o, &st);

    /* stats: the slit one open path, the triangle one closed path */
    assert_int_equal(st.paths[MESH_LAYOUT_CUT], 2);
    assert_int_equal(st.closed[MESH_LAYOUT_CUT], 1);
    assert_int_equal(st.segments[MESH_LAYOUT_CUT], r.edges_cut);
    assert_rel(st.rest_length[MESH_LAYOUT_CUT], r.cut_length, 1e-12);
    assert_rel(st.length[MESH_LAYOUT_CUT], r.cut_length / scale, 1e-12);
    assert_int_equal(st.paths[MESH_LAYOUT_OUTLINE], 1);
    assert_int_equal(st.closed[MESH_LAYOUT_OUTLINE], 1);
    assert_rel(st.rest_length[MESH_LAYOUT_OUTLINE], 40, 1e-12);
    assert_true(st.paths[MESH_LAYOUT_FOLD] >= 1);
    assert_int_equal(st.segments[MESH_LAYOUT_FOLD], r.creases);
    assert_int_equal(st.open_outlines, 0);

    /* read back: the modes, the viewBox and size, the lengths */
    readback rb;
    read_back(path, &rb);
    assert_true(rb.doc->has_viewbox);
    assert_rel(rb.doc->vb_w, 100, 1e-12);
    assert_rel(rb.doc->vb_h, 100, 1e-12);
    assert_true(rb.doc->has_size);
    assert_rel(rb.doc->width_mm, 100, 1e-9);
    assert_int_equal(rb.shapes[SVG_MODE_CUT], 2);
    assert_int_equal(rb.closed[SVG_MODE_CUT], 1);
    assert_int_equal(rb.shapes[SVG_MODE_OUTLINE], 1);
    assert_int_equal(rb.closed[SVG_MODE_OUTLINE], 1);
    assert_int_equal(rb.shapes[SVG_MODE_FOLD], st.paths[MESH_LAYOUT_FOLD]);
    /* the cut length map_apply made, in the drawing's units */
    assert_rel(rb.length[SVG_MODE_CUT], r.cut_length / scale, 0.005);
    assert_rel(rb.length[SVG_MODE_CUT], st.length[MESH_LAYOUT_CUT], 1e-9);
    /* ... which is the drawn length: the slit and the triangle */
    double drawn = hypot(46, 14) + hypot(40, 2) + hypot(15, 23) + hypot(25, 25);
    assert_rel(rb.length[SVG_MODE_CUT], drawn, 0.005);
    assert_rel(rb.length[SVG_MODE_OUTLINE], 400, 1e-9);
    assert_rel(rb.length[SVG_MODE_FOLD], hypot(76, 6), 0.01);
    /* the slit lies where it was drawn */
    for (size_t i = 0; i < rb.doc->nshapes; i++) {
        const svg_shape *s = &rb.doc->shapes[i];
        if (s->mode != SVG_MODE_CUT || s->closed)
            continue;
        const double *a = &s->pts[0], *b = &s->pts[2 * (s->npts - 1)];
        if (a[0] > b[0]) {
            const double *c = a;
            a = b;
            b = c;
        }
        assert_true(hypot(a[0] - 22, a[1] - 33) < 0.5);
        assert_true(hypot(b[0] - 68, b[1] - 47) < 0.5);
    }
    svg_doc_free(&rb.doc);
    svg_doc_free(&doc);
    map_result_free(&r);
    mesh_free(&m);
}

static void test_no_cuts_only_outline(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_quad(&m, 4, 3, NULL), KIRI_OK);
    char path[256];
    path_in_dir(path, sizeof path, "plain.svg");
    mesh_layout_stats st;
    write_ok(&m, path, NULL, &st);
    assert_int_equal(st.paths[MESH_LAYOUT_OUTLINE], 1);
    assert_int_equal(st.closed[MESH_LAYOUT_OUTLINE], 1);
    assert_int_equal(st.segments[MESH_LAYOUT_OUTLINE], 14);
    assert_int_equal(st.paths[MESH_LAYOUT_CUT], 0);
    assert_int_equal(st.paths[MESH_LAYOUT_FOLD], 0);
    assert_rel(st.length[MESH_LAYOUT_OUTLINE], 14, 1e-12);

    size_t len;
    char *text = slurp(path, &len);
    assert_non_null(strstr(text, "viewBox=\"0 -3 4 3\""));
    assert_non_null(strstr(text, "width=\"4\" height=\"3\""));
    assert_null(strstr(text, "id=\"cuts\""));
    assert_null(strstr(text, "id=\"folds\""));
    free(text);

    readback rb;
    read_back(path, &rb);
    assert_int_equal(rb.doc->nshapes, 1);
    assert_int_equal(rb.shapes[SVG_MODE_OUTLINE], 1);
    assert_rel(rb.length[SVG_MODE_OUTLINE], 14, 1e-12);
    /* the rest plane's y up becomes SVG's y down: rest (4, 3) is at (4, -3) */
    const svg_shape *s = &rb.doc->shapes[0];
    int corner = 0;
    for (size_t i = 0; i < s->npts; i++)
        corner |= s->pts[2 * i] == 4 && s->pts[2 * i + 1] == -3;
    assert_true(corner);
    svg_doc_free(&rb.doc);

    /* a margin and a unit */
    mesh_layout_options o = mesh_layout_options_default();
    o.margin = 0.5;
    o.unit = "cm";
    write_ok(&m, path, &o, NULL);
    text = slurp(path, &len);
    assert_non_null(strstr(text, "viewBox=\"-0.5 -3.5 5 4\""));
    assert_non_null(strstr(text, "width=\"5cm\" height=\"4cm\""));
    free(text);
    mesh_free(&m);
}

static void test_same_bytes(void **state)
{
    (void)state;
    mesh m;
    svg_doc *doc = NULL;
    double t[6];
    map_result r;
    cut_sheet(&m, &doc, t, &r);
    char p1[256], p2[256], p3[256];
    path_in_dir(p1, sizeof p1, "a.svg");
    path_in_dir(p2, sizeof p2, "b.svg");
    path_in_dir(p3, sizeof p3, "c.svg");
    write_ok(&m, p1, NULL, NULL);
    write_ok(&m, p2, NULL, NULL);
    FILE *f = fopen(p3, "wb");
    assert_non_null(f);
    kiri_error err = {0};
    assert_int_equal(mesh_layout_write_stream(&m, f, "c.svg", NULL, NULL, &err), KIRI_OK);
    fclose(f);
    size_t n1, n2, n3;
    char *a = slurp(p1, &n1), *b = slurp(p2, &n2), *c = slurp(p3, &n3);
    assert_true(n1 > 0);
    assert_int_equal(n1, n2);
    assert_int_equal(n1, n3);
    assert_memory_equal(a, b, n1);
    assert_memory_equal(a, c, n1);
    free(a);
    free(b);
    free(c);
    svg_doc_free(&doc);
    map_result_free(&r);
    mesh_free(&m);
}

static void test_errors_leave_file(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_quad(&m, 3, 3, NULL), KIRI_OK);
    char path[256];
    path_in_dir(path, sizeof path, "keep.svg");
    const char *old = "<svg>the old file</svg>\n";
    put_file(path, old);
    size_t before = files_in_dir();
    kiri_error err = {0};

    /* every allocation failing in turn: out of memory, the file as it was */
    int done = 0;
    for (long k = 0; k < 1000 && !done; k++) {
        kiri_alloc_fail_after(k);
        int rc = mesh_layout_write(&m, path, NULL, NULL, &err);
        kiri_alloc_fail_after(-1);
        size_t len;
        char *text = slurp(path, &len);
        if (rc == KIRI_OK) {
            done = 1;
            assert_non_null(strstr(text, "data-kiri=\"outline\""));
        } else {
            assert_int_equal(rc, KIRI_ERR_NOMEM);
            assert_int_equal(err.status, KIRI_ERR_NOMEM);
            assert_string_equal(text, old);
        }
        free(text);
        assert_int_equal(files_in_dir(), before);
    }
    assert_true(done);
    put_file(path, old);

    /* bad options: nothing written */
    mesh_layout_options o = mesh_layout_options_default();
    o.has_transform = 1;
    double sing[6] = {1, 2, 2, 4, 0, 0};
    memcpy(o.transform, sing, sizeof sing);
    assert_int_equal(mesh_layout_write(&m, path, &o, NULL, &err), KIRI_ERR_INVALID);
    assert_non_null(strstr(err.message, "singular"));
    o = mesh_layout_options_default();
    o.unit = "furlong";
    assert_int_equal(mesh_layout_write(&m, path, &o, NULL, &err), KIRI_ERR_RANGE);
    assert_non_null(strstr(err.message, "furlong"));
    o = mesh_layout_options_default();
    o.has_viewbox = 1;
    assert_int_equal(mesh_layout_write(&m, path, &o, NULL, &err), KIRI_ERR_INVALID);
    o = mesh_layout_options_default();
    o.margin = NAN;
    assert_int_equal(mesh_layout_write(&m, path, &o, NULL, &err), KIRI_ERR_RANGE);
    mesh empty;
    mesh_init(&empty);
    assert_int_equal(mesh_layout_write(&empty, path, NULL, NULL, &err), KIRI_ERR_INVALID);
    size_t len;
    char *text = slurp(path, &len);
    assert_string_equal(text, old);
    free(text);
    assert_int_equal(files_in_dir(), before);

    /* an unwritable place: an I/O error naming the path */
    char bad[300];
    snprintf(bad, sizeof bad, "%s/no/such/dir.svg", tmpdir);
    assert_int_equal(mesh_layout_write(&m, bad, NULL, NULL, &err), KIRI_ERR_IO);
    assert_string_equal(err.file, bad);
    /* a directory in the way: renaming over it fails, it stays */
    char sub[300];
    snprintf(sub, sizeof sub, "%s/adir", tmpdir);
    assert_int_equal(mkdir(sub, 0777), 0);
    assert_int_equal(mesh_layout_write(&m, sub, NULL, NULL, &err), KIRI_ERR_IO);
    assert_int_equal(rmdir(sub), 0);
    assert_int_equal(files_in_dir(), before);
    mesh_free(&m);
}

/* hinged-quad 3 3: every edge is boundary; the border is the outline and
 * every edge between two squares (on both squares) one cut, chained straight
 * through the hinges into the four grid lines. */
static void test_hinged_quad(void **state)
{
    (void)state;
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_hinged_quad(&m, 3, 3, NULL), KIRI_OK);
    char path[256];
    path_in_dir(path, sizeof path, "hinged.svg");
    mesh_layout_stats st;
    write_ok(&m, path, NULL, &st);
    assert_int_equal(st.paths[MESH_LAYOUT_OUTLINE], 1);
    assert_int_equal(st.closed[MESH_LAYOUT_OUTLINE], 1);
    assert_rel(st.rest_length[MESH_LAYOUT_OUTLINE], 12, 1e-12);
    assert_int_equal(st.segments[MESH_LAYOUT_CUT], 12);
    assert_rel(st.rest_length[MESH_LAYOUT_CUT], 12, 1e-12);
    assert_int_equal(st.paths[MESH_LAYOUT_CUT], 4);
    assert_int_equal(st.closed[MESH_LAYOUT_CUT], 0);
    assert_int_equal(st.paths[MESH_LAYOUT_FOLD], 0);

    readback rb;
    read_back(path, &rb);
    assert_int_equal(rb.shapes[SVG_MODE_CUT], 4);
    assert_int_equal(rb.shapes[SVG_MODE_OUTLINE], 1);
    assert_rel(rb.length[SVG_MODE_CUT], 12, 1e-12);
    /* each cut a straight grid line from border to border, 3 long */
    for (size_t i = 0; i < rb.doc->nshapes; i++) {
        const svg_shape *s = &rb.doc->shapes[i];
        if (s->mode != SVG_MODE_CUT)
            continue;
        assert_int_equal(s->npts, 4);
        const double *a = &s->pts[0], *b = &s->pts[6];
        assert_rel(hypot(b[0] - a[0], b[1] - a[1]), 3, 1e-12);
    }
    svg_doc_free(&rb.doc);
    mesh_free(&m);

    /* two squares touching at a corner: the outline passes the hinge twice
     * and is one closed path, 8 long */
    mesh_init(&m);
    assert_int_equal(fixture_hinged_fans(&m), KIRI_OK);
    write_ok(&m, path, NULL, &st);
    assert_int_equal(st.paths[MESH_LAYOUT_OUTLINE], 1);
    assert_int_equal(st.closed[MESH_LAYOUT_OUTLINE], 1);
    assert_rel(st.rest_length[MESH_LAYOUT_OUTLINE], 8, 1e-12);
    assert_int_equal(st.paths[MESH_LAYOUT_CUT], 0);
    read_back(path, &rb);
    assert_int_equal(rb.shapes[SVG_MODE_OUTLINE], 1);
    svg_doc_free(&rb.doc);
    mesh_free(&m);
}

/* Two slits crossing and a third making a T with one: straight through the
 * crossing, the T's bar whole. */
static void test_crossing_cuts(void **state)
{
    (void)state;
    const char *text = "<svg xmlns='http://www.w3.org/2000/svg' viewBox='0 0 10 10'>\n"
                       "<path data-kiri='cut' d='M 2 5 L 8 5'/>\n"
                       "<path data-kiri='cut' d='M 5 2 L 5 8'/>\n"
                       "<path data-kiri='cut' d='M 3 3 L 3 5'/>\n"
                       "</svg>\n";
    svg_doc *doc = NULL;
    kiri_error err = {0};
    mesh m;
    mesh_init(&m);
    assert_int_equal(mesh_gen_quad(&m, 10, 10, NULL), KIRI_OK);
    assert_int_equal(svg_parse_memory(text, strlen(text), "x.svg", NULL, &doc, &err), KIRI_OK);
    map_result r;
    map_result_init(&r);
    const svg_doc *docs[1] = {doc};
    assert_int_equal(map_apply(&m, docs, NULL, 1, NULL, &r, &err), KIRI_OK);
    char path[256];
    path_in_dir(path, sizeof path, "cross.svg");
    mesh_layout_stats st;
    write_ok(&m, path, NULL, &st);
    assert_int_equal(st.paths[MESH_LAYOUT_CUT], 3);
    assert_rel(st.rest_length[MESH_LAYOUT_CUT], 14, 1e-9);
    readback rb;
    read_back(path, &rb);
    int long_paths = 0;
    for (size_t i = 0; i < rb.doc->nshapes; i++) {
        const svg_shape *s = &rb.doc->shapes[i];
        if (s->mode != SVG_MODE_CUT)
            continue;
        const double *a = &s->pts[0], *b = &s->pts[2 * (s->npts - 1)];
        long_paths += fabs(hypot(b[0] - a[0], b[1] - a[1]) - 6) < 1e-9;
    }
    assert_int_equal(long_paths, 2);
    svg_doc_free(&rb.doc);
    svg_doc_free(&doc);
    map_result_free(&r);
    mesh_free(&m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pattern_round_trip),
        cmocka_unit_test(test_no_cuts_only_outline),
        cmocka_unit_test(test_same_bytes),
        cmocka_unit_test(test_errors_leave_file),
        cmocka_unit_test(test_hinged_quad),
        cmocka_unit_test(test_crossing_cuts),
    };
    return cmocka_run_group_tests(tests, setup_dir, teardown_dir);
}
