/* test_patterns.c - every pattern in patterns/ applied to the meshes its comment
 * names: a valid mesh, the promised shape and component counts, cut lengths.
 * One cmocka test per case, named "pattern on generator", so one failure
 * hides no other. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "map/map.h"
#include "mesh/mesh.h"
#include "mesh/mesh_gen.h"
#include "svg/svg.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Run from the top of the tree (make test does). */
#define PATTERN_DIR "patterns"

typedef struct pcase {
    const char *file;   /* in patterns/ */
    const char *gen;    /* generator */
    long p[2];
    size_t np;
    size_t shapes;      /* as the file's comment says */
    size_t components;  /* after cutting */
    long loops;         /* boundary loops after cutting, -1: not checked */
    long edges_cut;     /* -1: not checked */
    int on_grid;        /* every cut runs along existing edges: no crossing */
} pcase;

static const pcase cases[] = {
    /* one slit along y = 10 from x = 6 to 14: 8 edges, a hole */
    {"central-slit.svg", "quad", {20, 20}, 2, 1, 1, 2, 8, 1},
    /* from the left border along y = 10 to x = 12: 12 edges, no hole */
    {"lateral-slit.svg", "quad", {20, 20}, 2, 1, 1, 1, 12, 1},
    {"square-garland.svg", "quad", {20, 20}, 2, 8, 1, 9, 160, 1},
    {"pinwheel.svg", "quad", {20, 20}, 2, 4, 1, 1, 32, 1},
    {"pinwheel.svg", "trisquare", {20, 0}, 1, 4, 1, 1, -1, 0},
    /* 20 + 9 interior slits make holes, the outer slits of even columns reach the edges */
    {"net-garland.svg", "quad", {40, 20}, 2, 47, 1, 30, 304, 1},
    /* a hole round each of the 9 x 9 interior corners */
    {"rotating-squares.svg", "quad", {40, 40}, 2, 99, 1, 82, 540, 1},
    {"christmas-tree.svg", "trisquare", {40, 0}, 1, 1, 1, 2, -1, 0},
    {"christmas-tree.svg", "quad", {40, 40}, 2, 1, 1, 2, -1, 0},
    {"basket.svg", "trisquare", {40, 0}, 1, 16, 1, 17, -1, 0},
    {"basket.svg", "quad", {40, 40}, 2, 16, 1, 17, -1, 0},
    {"lantern.svg", "quad", {24, 12}, 2, 11, 1, 12, -1, 0},
    {"lantern.svg", "tube", {24, 12}, 2, 11, 1, 12, -1, 0},
};
#define NCASES (sizeof cases / sizeof cases[0])

/* Length of the cut shapes of doc placed by t, in the rest plane. */
static double cut_shape_length(const svg_doc *doc, const double t[6])
{
    double s = 0;
    for (size_t k = 0; k < doc->nshapes; k++) {
        const svg_shape *sh = &doc->shapes[k];
        if (sh->mode != SVG_MODE_CUT && sh->mode != SVG_MODE_CLAMP)
            continue;
        size_t nseg = sh->closed ? sh->npts : sh->npts - 1;
        for (size_t i = 0; i < nseg; i++) {
            const double *a = &sh->pts[2 * i], *b = &sh->pts[2 * ((i + 1) % sh->npts)];
            double dx = b[0] - a[0], dy = b[1] - a[1];
            s += hypot(t[0] * dx + t[2] * dy, t[1] * dx + t[3] * dy);
        }
    }
    return s;
}

/* Rotating squares on quad 40 40: the sheet is 10 x 10 squares of 4 x 4
 * cells, and each pair of neighbouring squares must stay joined by exactly
 * one uncut edge (the hinge ligament): 2 * 10 * 9 = 180 such edges. */
static void check_rotating_squares(const mesh *m)
{
    size_t shared = 0;
    for (uint32_t e = 0; e < mesh_edge_slots(m); e++) {
        if (mesh_edge_deleted(m, e) || mesh_edge_is_boundary(m, e))
            continue;
        long sq[2];
        for (int k = 0; k < 2; k++) {
            uint32_t f = m->he_face[2 * e + k];
            double cx = 0, cy = 0;
            size_t n = 0;
            MESH_FOR_FACE_HE(m, f, h)
            {
                cx += m->rest[2 * m->he_to[h]];
                cy += m->rest[2 * m->he_to[h] + 1];
                n++;
            }
            sq[k] = (long)floor(cx / (double)n / 4.0) * 10 + (long)floor(cy / (double)n / 4.0);
        }
        shared += sq[0] != sq[1];
    }
    assert_int_equal(shared, 180);
}

static void run_case(const pcase *c)
{
    char path[256];
    snprintf(path, sizeof path, "%s/%s", PATTERN_DIR, c->file);
    mesh m;
    mesh_init(&m);
    kiri_error err = {0};
    if (mesh_gen_by_name(c->gen, c->p, c->np, &m, &err))
        fail_msg("%s: %s", c->gen, err.message);
    svg_doc *doc = NULL;
    map_options o = map_options_default();
    if (map_read_svg(&m, path, NULL, &o, &doc, &err))
        fail_msg("%s:%ld: %s", err.file, err.line, err.message);
    if (doc->nshapes != c->shapes)
        fail_msg("%s: %zu shapes, the comment says %zu", c->file, doc->nshapes, c->shapes);
    double t[6];
    assert_int_equal(map_fit(&m, doc, &o, t, NULL), KIRI_OK);
    double want_len = cut_shape_length(doc, t);
    size_t nv0 = mesh_n_vertices(&m);
    double snap = o.snap * mesh_mean_edge_rest_length(&m); /* as map_apply takes it */

    const svg_doc *docs[1] = {doc};
    const char *names[1] = {path};
    map_result r;
    map_result_init(&r);
    if (map_apply(&m, docs, names, 1, &o, &r, &err))
        fail_msg("%s:%ld: %s", err.file, err.line, err.message);
    kiri_error verr = {0};
    if (mesh_validate(&m, &verr))
        fail_msg("%s on %s: invalid: %s", c->file, c->gen, verr.message);
    size_t loops = mesh_count_boundary_loops(&m);
    print_message("%-22s %-9s crossings %5zu snapped %4zu cut %5zu length %8.3f of %8.3f "
                  "components %zu loops %zu gaps %zu missed %zu\n",
                  c->file, c->gen, r.crossings, r.snapped, r.edges_cut, r.cut_length, want_len,
                  r.components, loops, r.gaps, r.missed);
    if (r.components != c->components)
        fail_msg("%s on %s: %zu components, the comment promises %zu", c->file, c->gen,
                 r.components, c->components);
    assert_int_equal(r.components, mesh_count_components(&m));
    if (c->loops >= 0 && loops != (size_t)c->loops)
        fail_msg("%s on %s: %zu boundary loops, expected %ld", c->file, c->gen, loops, c->loops);
    if (c->edges_cut >= 0)
        assert_int_equal(r.edges_cut, (size_t)c->edges_cut);
    assert_int_equal(r.gaps, 0);
    assert_int_equal(r.missed, 0);
    if (!strcmp(c->file, "rotating-squares.svg"))
        check_rotating_squares(&m);
    assert_true(r.edges_cut > 0);
    /* on the grid the cut is the pattern; off it, chords of the flattened
     * curves, less the pieces inside the end faces */
    double tol = c->on_grid ? 1e-9 : 0.06;
    if (c->on_grid)
        assert_int_equal(r.crossings, 0);
    if (!(fabs(r.cut_length - want_len) < tol * want_len))
        fail_msg("%s on %s: cut length %.12g, the pattern's %.12g, off by more than %g of it",
                 c->file, c->gen, r.cut_length, want_len, tol);
    /* every inserted vertex lies on a placed, flattened cut shape (the
     * others from nv0 on are the cut's copies of original vertices) */
    for (uint32_t v = (uint32_t)nv0; v < m.nv; v++) {
        const double *q = &m.rest[2 * v];
        uint32_t near = mesh_nearest_rest_vertex(&m, q);
        if (near < nv0 && m.rest[2 * near] == q[0] && m.rest[2 * near + 1] == q[1])
            continue;
        double best = INFINITY, end = INFINITY;
        for (size_t k = 0; k < doc->nshapes; k++) {
            const svg_shape *sh = &doc->shapes[k];
            for (size_t i = 0; i < sh->npts && !sh->closed; i += sh->npts - 1) {
                const double *a0 = &sh->pts[2 * i];
                double d = hypot(t[0] * a0[0] + t[2] * a0[1] + t[4] - q[0],
                                 t[1] * a0[0] + t[3] * a0[1] + t[5] - q[1]);
                end = d < end ? d : end;
            }
            size_t nseg = sh->closed ? sh->npts : sh->npts - 1;
            for (size_t i = 0; i < nseg; i++) {
                const double *a0 = &sh->pts[2 * i], *b0 = &sh->pts[2 * ((i + 1) % sh->npts)];
                double a[2] = {t[0] * a0[0] + t[2] * a0[1] + t[4], t[1] * a0[0] + t[3] * a0[1] + t[5]};
                double b[2] = {t[0] * b0[0] + t[2] * b0[1] + t[4], t[1] * b0[0] + t[3] * b0[1] + t[5]};
                double dx = b[0] - a[0], dy = b[1] - a[1], l2 = dx * dx + dy * dy;
                double u = l2 > 0 ? ((q[0] - a[0]) * dx + (q[1] - a[1]) * dy) / l2 : 0;
                u = u < 0 ? 0 : u > 1 ? 1 : u;
                double d = hypot(q[0] - a[0] - u * dx, q[1] - a[1] - u * dy);
                best = d < best ? d : best;
            }
        }
        /* an open end within snap of an edge is moved onto it (map.h) */
        if (!(best < 1e-9) && !(end <= snap + 1e-9 && best <= snap + 1e-9))
            fail_msg("%s on %s: inserted vertex %u (%g, %g) lies %g off the pattern", c->file,
                     c->gen, v, q[0], q[1], best);
    }
    map_result_free(&r);
    svg_doc_free(&doc);
    mesh_free(&m);
}

/* One case; its pcase comes as the test's initial state. */
static void test_case(void **state)
{
    run_case(*state);
}

/* Every file in patterns/ has a case. */
static void test_every_pattern_covered(void **state)
{
    (void)state;
    DIR *d = opendir(PATTERN_DIR);
    if (!d)
        fail_msg("cannot open %s/ (run from the top of the tree)", PATTERN_DIR);
    size_t n = 0;
    struct dirent *de;
    while ((de = readdir(d))) {
        size_t len = strlen(de->d_name);
        if (len < 5 || strcmp(de->d_name + len - 4, ".svg"))
            continue;
        n++;
        int found = 0;
        for (size_t i = 0; i < NCASES; i++)
            found |= !strcmp(cases[i].file, de->d_name);
        if (!found)
            fail_msg("patterns/%s has no case in test_patterns.c", de->d_name);
    }
    closedir(d);
    assert_true(n >= 9);
}

/* A number after "Expected:" in text, followed by word (e.g. "16 shapes");
 * -1 when there is none. */
static long expected_figure(const char *text, const char *word)
{
    const char *p = strstr(text, "Expected:");
    while (p && *p && strncmp(p, "-->", 3)) {
        char *end;
        long v = strtol(p, &end, 10);
        if (end != p) {
            while (*end == ' ' || *end == '\n')
                end++;
            if (!strncmp(end, word, strlen(word)))
                return v;
            p = end;
        } else {
            p++;
        }
    }
    return -1;
}

/* Every pattern whose comment says "Expected: N shapes" parses to N shapes
 * (what kiri cut's shapes: line sums to), and its cases say the same N and
 * the components it promises. */
static void test_expected_comments(void **state)
{
    (void)state;
    DIR *d = opendir(PATTERN_DIR);
    if (!d)
        fail_msg("cannot open %s/ (run from the top of the tree)", PATTERN_DIR);
    size_t checked = 0;
    struct dirent *de;
    while ((de = readdir(d))) {
        size_t len = strlen(de->d_name);
        if (len < 5 || strcmp(de->d_name + len - 4, ".svg"))
            continue;
        char path[512], text[4096];
        snprintf(path, sizeof path, "%s/%s", PATTERN_DIR, de->d_name);
        FILE *f = fopen(path, "rb");
        if (!f)
            fail_msg("cannot open %s", path);
        size_t n = fread(text, 1, sizeof text - 1, f);
        fclose(f);
        text[n] = '\0';
        long shapes = expected_figure(text, "shape");
        long comps = expected_figure(text, "component");
        if (shapes < 0)
            continue;
        svg_doc *doc = NULL;
        kiri_error err;
        if (svg_parse_file(path, NULL, &doc, &err))
            fail_msg("%s:%ld:%ld: %s", err.file, err.line, err.column, err.message);
        if (doc->nshapes != (size_t)shapes)
            fail_msg("%s: %zu shapes, its comment expects %ld", path, doc->nshapes, shapes);
        assert_int_equal(doc->nwarnings_total, 0);
        svg_doc_free(&doc);
        for (size_t i = 0; i < NCASES; i++) {
            if (strcmp(cases[i].file, de->d_name))
                continue;
            if (cases[i].shapes != (size_t)shapes)
                fail_msg("%s: a case says %zu shapes, the comment %ld", path, cases[i].shapes, shapes);
            if (comps >= 0 && cases[i].components != (size_t)comps)
                fail_msg("%s: a case says %zu components, the comment %ld", path,
                         cases[i].components, comps);
        }
        checked++;
    }
    closedir(d);
    assert_true(checked >= 9);
}

int main(void)
{
    static char names[NCASES][64];
    struct CMUnitTest tests[NCASES + 2] = {cmocka_unit_test(test_every_pattern_covered),
                                           cmocka_unit_test(test_expected_comments)};
    for (size_t i = 0; i < NCASES; i++) {
        const pcase *c = &cases[i];
        if (c->np == 2)
            snprintf(names[i], sizeof names[i], "%s on %s %ld %ld", c->file, c->gen, c->p[0], c->p[1]);
        else
            snprintf(names[i], sizeof names[i], "%s on %s %ld", c->file, c->gen, c->p[0]);
        tests[i + 2] = (struct CMUnitTest){.name = names[i], .test_func = test_case,
                                           .initial_state = (void *)c};
    }
    return cmocka_run_group_tests(tests, NULL, NULL);
}
