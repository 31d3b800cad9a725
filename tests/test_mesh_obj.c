/* test_mesh_obj.c - OBJ round trips of every generator, the reader's dialect,
 * every bad-input message with its line, atomic writes and out-of-memory paths. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "base/alloc.h"
#include "mesh/mesh.h"
#include "mesh/mesh_gen.h"
#include "mesh/mesh_obj.h"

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
    return fixture_tmpdir(tmpdir, sizeof tmpdir, "obj");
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

static void check_valid(const mesh *m)
{
    kiri_error err;
    if (mesh_validate(m, &err))
        fail_msg("mesh_validate: %s", err.message);
}

static int read_str(const char *text, mesh *m, mesh_obj_stats *st, kiri_error *err)
{
    mesh_init(m);
    kiri_error_clear(err);
    return mesh_obj_read_memory_stats(text, strlen(text), "t.obj", m, st, err);
}

/* ---------------------------------------------------------------------- */

static void test_round_trip_generators(void **state)
{
    (void)state;
    size_t n;
    const mesh_gen_info *t = mesh_gen_table(&n);
    static const long sizes[][2] = {{1, 1}, {4, 3}, {7, 5}};
    char path[256];
    path_in_dir(path, sizeof path, "rt.obj");
    for (size_t g = 0; g < n; g++)
        for (size_t s = 0; s < 3; s++) {
            long p[2] = {sizes[s][0] + (g == 4 ? 2 : 0), sizes[s][1]};
            mesh a, b;
            kiri_error err;
            mesh_init(&a);
            mesh_init(&b);
            assert_int_equal(mesh_gen_by_name(t[g].name, p, t[g].nparams, &a, &err), KIRI_OK);
            if (mesh_obj_write(&a, path, &err))
                fail_msg("write %s: %s", t[g].name, err.message);
            if (mesh_obj_read(path, &b, &err))
                fail_msg("read %s: %s:%ld: %s", t[g].name, err.file, err.line, err.message);
            check_valid(&b);
            assert_int_equal(mesh_n_vertices(&b), mesh_n_vertices(&a));
            assert_int_equal(mesh_n_edges(&b), mesh_n_edges(&a));
            assert_int_equal(mesh_n_faces(&b), mesh_n_faces(&a));
            assert_int_equal(mesh_count_boundary_loops(&b), mesh_count_boundary_loops(&a));
            assert_int_equal(mesh_count_components(&b), mesh_count_components(&a));
            assert_int_equal(mesh_euler(&b), mesh_euler(&a));
            for (size_t i = 0; i < 3 * a.nv; i++)
                assert_within_at(i, a.x[i], b.x[i], 1e-12);
            for (size_t i = 0; i < 2 * a.nv; i++)
                assert_within_at(i, a.rest[i], b.rest[i], 1e-12);
            /* one component each: the faces come back in order, same corners */
            for (uint32_t f = 0; f < a.nf; f++) {
                uint32_t ha = a.fhe[f], hb = b.fhe[f];
                while (b.he_to[hb] != a.he_to[ha])
                    hb = b.he_next[hb];
                MESH_FOR_FACE_HE(&a, f, h)
                {
                    assert_int_equal(a.he_to[h], b.he_to[hb]);
                    hb = b.he_next[hb];
                }
            }
            mesh_free(&a);
            mesh_free(&b);
        }
    /* no temporary file left behind */
    assert_int_equal(files_in_dir(), 1);
    unlink(path);
}

static void test_write_format(void **state)
{
    (void)state;
    /* two components given interleaved, plus an isolated vertex between
     * them that is then deleted: the writer renumbers and groups */
    static const double x[] = {0, 0, 0, 9, 9, 9, 1, 0, 0, 0, 1, 0, 5, 0, 0, 6, 0, 0, 5, 1, 0};
    static const size_t fs[] = {0, 3, 6};
    static const uint32_t fv[] = {4, 5, 6, 0, 2, 3};
    mesh m;
    kiri_error err;
    mesh_init(&m);
    assert_int_equal(mesh_build(&m, 7, x, NULL, 2, fs, fv, &err), KIRI_OK);
    mesh_delete_vertex(&m, 1);
    assert_int_equal(mesh_n_vertices(&m), 6);
    char path[256];
    path_in_dir(path, sizeof path, "fmt.obj");
    assert_int_equal(mesh_obj_write(&m, path, &err), KIRI_OK);
    size_t len;
    char *text = slurp(path, &len);
    static const char expect[] = "# kiri mesh: 6 vertices, 2 faces, 2 components\n"
                                 "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 0 0\nv 6 0 0\nv 5 1 0\n"
                                 "vt 0 0\nvt 1 0\nvt 0 1\nvt 5 0\nvt 6 0\nvt 5 1\n"
                                 "o component_0\nf 4/4 5/5 6/6\n"
                                 "o component_1\nf 1/1 2/2 3/3\n";
    assert_string_equal(text, expect);
    free(text);
    /* to a stream, the same text */
    FILE *f = tmpfile();
    assert_non_null(f);
    assert_int_equal(mesh_obj_write_stream(&m, f, "stream", &err), KIRI_OK);
    rewind(f);
    char sbuf[1024];
    size_t sl = fread(sbuf, 1, sizeof sbuf - 1, f);
    sbuf[sl] = '\0';
    assert_string_equal(sbuf, expect);
    fclose(f);
    mesh_free(&m);
    unlink(path);

    /* numbers come back bit for bit */
    mesh_init(&m);
    assert_int_equal(mesh_gen_hex(&m, 2, NULL), KIRI_OK);
    m.x[5] = 0.1 + 0.2;
    m.rest[3] = 1.0 / 3.0;
    m.x[7] = -1e-300;
    m.x[8] = -0.0;
    m.x[11] = 123456789012.0;
    m.rest[5] = -4.0;
    assert_int_equal(mesh_obj_write(&m, path, &err), KIRI_OK);
    mesh b;
    mesh_init(&b);
    assert_int_equal(mesh_obj_read(path, &b, &err), KIRI_OK);
    assert_memory_equal(m.x, b.x, 3 * m.nv * sizeof(double));
    assert_memory_equal(m.rest, b.rest, 2 * m.nv * sizeof(double));
    mesh_free(&m);
    mesh_free(&b);
    unlink(path);
}

static void test_write_atomic(void **state)
{
    (void)state;
    char path[256];
    path_in_dir(path, sizeof path, "keep.obj");
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs("old contents\n", f);
    fclose(f);
    chmod(path, 0600);
    mesh m;
    kiri_error err;
    mesh_init(&m);
    assert_int_equal(mesh_gen_quad(&m, 3, 3, NULL), KIRI_OK);
    /* a failure part way (here: memory) leaves the old file and no temporary */
    for (long k = 0; k < 3; k++) {
        kiri_alloc_fail_after(k);
        int rc = mesh_obj_write(&m, path, &err);
        kiri_alloc_fail_after(-1);
        if (rc == KIRI_OK)
            break;
        assert_int_equal(rc, KIRI_ERR_NOMEM);
        size_t len;
        char *text = slurp(path, &len);
        assert_string_equal(text, "old contents\n");
        free(text);
        assert_int_equal(files_in_dir(), 1);
    }
    /* a success replaces it and keeps its mode */
    assert_int_equal(mesh_obj_write(&m, path, &err), KIRI_OK);
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    assert_int_equal(st.st_mode & 0777, 0600);
    size_t len;
    char *text = slurp(path, &len);
    assert_non_null(strstr(text, "# kiri mesh: 16 vertices, 9 faces, 1 component\n"));
    free(text);
    assert_int_equal(files_in_dir(), 1);
    /* a directory that does not exist: an i/o error naming the path */
    char bad[300];
    snprintf(bad, sizeof bad, "%s/no/such/dir.obj", tmpdir);
    assert_int_equal(mesh_obj_write(&m, bad, &err), KIRI_ERR_IO);
    assert_string_equal(err.file, bad);
    assert_non_null(strstr(err.message, "No such file or directory"));
    /* renaming over a directory fails: the temporary goes away */
    char sub[300];
    snprintf(sub, sizeof sub, "%s/adir", tmpdir);
    assert_int_equal(mkdir(sub, 0755), 0);
    assert_int_equal(mesh_obj_write(&m, sub, &err), KIRI_ERR_IO);
    assert_non_null(strstr(err.message, "cannot replace the file"));
    assert_int_equal(files_in_dir(), 2);
    rmdir(sub);
    /* a full device */
    if (access("/dev/full", W_OK) == 0) {
        FILE *full = fopen("/dev/full", "w");
        assert_non_null(full);
        assert_int_equal(mesh_obj_write_stream(&m, full, "/dev/full", &err), KIRI_ERR_IO);
        assert_non_null(strstr(err.message, "No space left on device"));
        fclose(full);
    }
    mesh_free(&m);
    unlink(path);
}

/* ---------------------------------------------------------------------- */

static void test_read_dialect(void **state)
{
    (void)state;
    static const char text[] =
        "# a comment\r\n"
        "mtllib thing.mtl\r\n"
        "o square\r\n"
        "\r\n"
        "v 0 0 0\r\n"
        "v 1 0 0 1.0\r\n"
        "v\t1 1 0   \r\n"
        "v 0 1 0 # trailing comment\r\n"
        "v 2 0 0\r\n"
        "v 2 1 0\r\n"
        "vn 0 0 1\r\n"
        "g group\r\n"
        "s off\r\n"
        "usemtl paper\r\n"
        "vt 0 0\r\nvt 1 0\r\nvt 1 1\r\nvt 0 1\r\nvt 2 0\r\nvt 2 1 0\r\n"
        "f 1/1/1 2/2/1 3/3/1 4/4/1\r\n"
        "frobnicate 1 2 3\r\n"
        "f -4//1 5//1 -1//1\r\n"
        "f 2 5 3\r\n"
        "l 1 2\n"
        "v 1 2 0\n"
        "   \n"
        "f 4/4 3/3 -1/-1"; /* no final newline */
    mesh m;
    mesh_obj_stats st;
    kiri_error err;
    if (read_str(text, &m, &st, &err))
        fail_msg("%s:%ld: %s", err.file, err.line, err.message);
    check_valid(&m);
    assert_int_equal(mesh_n_vertices(&m), 7);
    assert_int_equal(mesh_n_faces(&m), 4);
    assert_int_equal(mesh_face_degree(&m, 0), 4);
    assert_int_equal(mesh_face_degree(&m, 1), 3);
    assert_int_equal(mesh_count_components(&m), 1);
    assert_int_equal(st.lines, 28);
    assert_int_equal(st.vt, 6);
    assert_int_equal(st.rest_from_vt, 0); /* the v//vn corners have no vt */
    assert_true(m.x[3 * 2] == 1 && m.x[3 * 2 + 1] == 1 && m.x[3 * 3 + 1] == 1);
    assert_true(m.rest[2 * 5] == 2 && m.rest[2 * 5 + 1] == 1);
    /* the faces reference what the file says: face 1 is 3 5 6 (-4 of 6 is 3) */
    uint32_t h = m.fhe[1];
    while (m.he_to[h] != 2)
        h = m.he_next[h];
    assert_int_equal(m.he_to[m.he_next[h]], 4);
    assert_int_equal(m.he_to[m.he_next[m.he_next[h]]], 5);
    /* a unit square and three half squares */
    assert_true(fabs(mesh_total_area(&m) - 2.5) < 1e-12);
    assert_int_equal(st.ignored_lines, 8); /* mtllib o vn g s usemtl frobnicate l */
    mesh_free(&m);
}

static void test_read_vt(void **state)
{
    (void)state;
    mesh m;
    mesh_obj_stats st;
    kiri_error err;
    /* every corner with vt: rest from vt (a flat pattern for a bent sheet) */
    static const char a[] = "v 0 0 5\nv 1 0 6\nv 1 1 7\nv 0 1 8\n"
                            "vt 10 10\nvt 12 10\nvt 12 12\nvt 10 12\n"
                            "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";
    assert_int_equal(read_str(a, &m, &st, &err), KIRI_OK);
    assert_int_equal(st.rest_from_vt, 1);
    assert_int_equal(st.vt_seams, 0);
    assert_true(m.rest[0] == 10 && m.rest[2] == 12 && m.rest[5] == 12 && m.rest[7] == 12);
    assert_true(m.x[2] == 5);
    mesh_free(&m);
    /* vertex 1 seen with two texture points: the first wins, one seam */
    static const char c[] = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                            "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 7 7\nvt 0 0\n"
                            "f 1/1 2/2 3/3\nf 1/5 3/3 4/4\n";
    assert_int_equal(read_str(c, &m, &st, &err), KIRI_OK);
    assert_int_equal(st.rest_from_vt, 1);
    assert_int_equal(st.vt_seams, 1);
    assert_true(m.rest[0] == 0 && m.rest[1] == 0);
    mesh_free(&m);
    /* a different vt index with the same point is no seam */
    static const char d[] = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                            "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 7 7\nvt 0 0\n"
                            "f 1/1 2/2 3/3\nf 1/6 3/3 4/4\n";
    assert_int_equal(read_str(d, &m, &st, &err), KIRI_OK);
    assert_int_equal(st.vt_seams, 0);
    mesh_free(&m);
    /* one corner without vt: rest = (x, y) everywhere */
    static const char e[] = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 3 3 0\nvt 5 5\nvt 6 5\nvt 6 6\n"
                            "f 1/1 2/2 3/3\nf 1 3 4\n";
    assert_int_equal(read_str(e, &m, &st, &err), KIRI_OK);
    assert_int_equal(st.rest_from_vt, 0);
    assert_true(m.rest[0] == 0 && m.rest[2] == 1 && m.rest[6] == 3);
    mesh_free(&m);
    /* faces before vertices: positive indices may look ahead */
    static const char g[] = "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 9 9 9\n";
    assert_int_equal(read_str(g, &m, &st, &err), KIRI_OK);
    assert_int_equal(mesh_n_vertices(&m), 4);
    assert_int_equal(mesh_n_faces(&m), 1);
    check_valid(&m);
    mesh_free(&m);
    /* empty input: an empty mesh */
    assert_int_equal(read_str("", &m, &st, &err), KIRI_OK);
    assert_int_equal(mesh_n_vertices(&m), 0);
    mesh_free(&m);
}

struct bad_case {
    const char *text;
    int status;
    const char *formatted; /* kiri_error_format of the error */
};

static void test_read_errors(void **state)
{
    (void)state;
    static const struct bad_case cases[] = {
        {"v 0 0 0\nv 1 2 x\n", KIRI_ERR_PARSE, "t.obj:2: malformed number 'x'"},
        {"v 0 0 0\n\nv 1.2.3 0 0\n", KIRI_ERR_PARSE, "t.obj:3: malformed number '1.2.3'"},
        {"v 1 2\n", KIRI_ERR_PARSE, "t.obj:1: a vertex needs 3 coordinates (x y z)"},
        {"# x\nv nan 0 0\n", KIRI_ERR_NUMERIC, "t.obj:2: coordinate 'nan' is not a finite number"},
        {"v 0 1e999 0\n", KIRI_ERR_NUMERIC, "t.obj:1: coordinate '1e999' is not a finite number"},
        {"v 0 0 0\r\nv 0 -inf 0\r\n", KIRI_ERR_NUMERIC,
         "t.obj:2: coordinate '-inf' is not a finite number"},
        {"vt\n", KIRI_ERR_PARSE, "t.obj:1: a texture point needs at least 1 coordinate (u [v [w]])"},
        {"vt 1 2 3 4\n", KIRI_ERR_PARSE, "t.obj:1: a texture point has at most 3 coordinates (u [v [w]])"},
        {"vt 0.5 q\n", KIRI_ERR_PARSE, "t.obj:1: malformed number 'q'"},
        {"v 0 0 0\nv 1 0 0\nf 1 2\n", KIRI_ERR_PARSE,
         "t.obj:3: a face needs at least 3 vertices (got 2)"},
        {"f\n", KIRI_ERR_PARSE, "t.obj:1: a face needs at least 3 vertices (got 0)"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", KIRI_ERR_PARSE,
         "t.obj:4: vertex index 9 out of range (3 vertices)"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 99999999999999\n", KIRI_ERR_PARSE,
         "t.obj:5: vertex index 99999999999999 out of range (3 vertices)"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", KIRI_ERR_PARSE,
         "t.obj:4: vertex index 0 is not valid (OBJ indices start at 1)"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 -2 -1\n", KIRI_ERR_PARSE,
         "t.obj:4: vertex index -4 out of range (3 defined so far)"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/x 2 3\n", KIRI_ERR_PARSE,
         "t.obj:4: malformed face corner '1/x'"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n", KIRI_ERR_PARSE,
         "t.obj:4: malformed face corner '1/1/1/1'"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1// 2 3\n", KIRI_ERR_PARSE,
         "t.obj:4: malformed face corner '1//'"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/ 2 3\n", KIRI_ERR_PARSE,
         "t.obj:4: malformed face corner '1/'"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf a b c\n", KIRI_ERR_PARSE,
         "t.obj:4: malformed face corner 'a'"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/5 2/1 3/1\n", KIRI_ERR_PARSE,
         "t.obj:5: texture index 5 out of range (1 texture points)"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/-2 2/1 3/1\n", KIRI_ERR_PARSE,
         "t.obj:5: texture index -2 out of range (1 defined so far)"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/0 2 3\n", KIRI_ERR_PARSE,
         "t.obj:4: texture index 0 is not valid (OBJ indices start at 1)"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n\nf 1 2 2\n", KIRI_ERR_TOPOLOGY,
         "t.obj:6: face uses vertex 2 twice"},
        /* three triangles on edge 1-2 (two above, one below) */
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 1 1 0\nf 1 2 3\nf 2 1 4\nf 1 2 5\n",
         KIRI_ERR_TOPOLOGY, "t.obj:8: edge 1-2 is shared by more than two faces (non-manifold edge)"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nf 1 2 3\n# flipped\nf 1 2 4\n", KIRI_ERR_TOPOLOGY,
         "t.obj:7: edge 1-2 runs the same way as in the face on line 5 (inconsistent orientation)"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        mesh m;
        kiri_error err;
        int rc = read_str(cases[i].text, &m, NULL, &err);
        char buf[1200];
        kiri_error_format(&err, buf, sizeof buf);
        if (rc != cases[i].status || strcmp(buf, cases[i].formatted))
            fail_msg("case %zu: got %d '%s', want %d '%s'", i, rc, buf, cases[i].status,
                     cases[i].formatted);
        assert_int_equal(err.status, cases[i].status);
        assert_int_equal(m.nv, 0);
        assert_int_equal(m.nf, 0);
        mesh_free(&m);
    }
    /* a NUL byte inside a number */
    {
        static const char nul[] = "v 0 0 0\nv 1 0\0 0\n";
        mesh m;
        kiri_error err;
        mesh_init(&m);
        assert_int_equal(mesh_obj_read_memory(nul, sizeof nul - 1, "n.obj", &m, &err),
                         KIRI_ERR_PARSE);
        assert_int_equal(err.line, 2);
        assert_string_equal(err.file, "n.obj");
        mesh_free(&m);
    }
    /* a file that is not there */
    {
        mesh m;
        kiri_error err;
        char path[256];
        path_in_dir(path, sizeof path, "missing.obj");
        mesh_init(&m);
        assert_int_equal(mesh_obj_read(path, &m, &err), KIRI_ERR_IO);
        assert_string_equal(err.file, path);
        assert_string_equal(err.message, "cannot open: No such file or directory");
        mesh_free(&m);
    }
}

/* Every allocation failure while reading gives KIRI_ERR_NOMEM, no mesh,
 * and no leak (ASan checks that under make check). */
static void test_read_out_of_memory(void **state)
{
    (void)state;
    mesh g;
    kiri_error err;
    mesh_init(&g);
    assert_int_equal(mesh_gen_hinged_quad(&g, 3, 2, NULL), KIRI_OK);
    char path[256];
    path_in_dir(path, sizeof path, "oom.obj");
    assert_int_equal(mesh_obj_write(&g, path, &err), KIRI_OK);
    size_t len;
    char *text = slurp(path, &len);
    int done = 0;
    long failures = 0;
    for (long k = 0; k < 100000 && !done; k++) {
        mesh m;
        mesh_init(&m);
        kiri_alloc_fail_after(k);
        int rc = mesh_obj_read_memory(text, len, "oom.obj", &m, &err);
        kiri_alloc_fail_after(-1);
        if (rc == KIRI_OK) {
            check_valid(&m);
            assert_int_equal(mesh_n_vertices(&m), mesh_n_vertices(&g));
            done = 1;
        } else {
            assert_int_equal(rc, KIRI_ERR_NOMEM);
            assert_int_equal(m.nv, 0);
            assert_int_equal(m.nf, 0);
            failures++;
        }
        mesh_free(&m);
    }
    assert_true(done);
    assert_true(failures > 10);
    /* and while writing */
    done = 0;
    for (long k = 0; k < 1000 && !done; k++) {
        kiri_alloc_fail_after(k);
        int rc = mesh_obj_write(&g, path, &err);
        kiri_alloc_fail_after(-1);
        if (rc == KIRI_OK)
            done = 1;
        else
            assert_int_equal(rc, KIRI_ERR_NOMEM);
    }
    assert_true(done);
    free(text);
    unlink(path);
    mesh_free(&g);
}

/* The `# kiri:` block: what a pattern marked (fixed and handle vertices,
 * crease edges) comes back from a written file as the same flags. */
static void test_kiri_block_round_trip(void **state)
{
    (void)state;
    mesh m, b;
    kiri_error err;
    mesh_obj_stats st;
    mesh_init(&m);
    mesh_init(&b);
    assert_int_equal(mesh_gen_quad(&m, 6, 4, NULL), KIRI_OK);
    /* 18 fixed (more than one line of 16), 3 handles, 2 creases */
    for (uint32_t v = 0; v < 18; v++)
        m.vflags[v] |= MESH_VF_FIXED;
    for (uint32_t v = 30; v < 33; v++)
        m.vflags[v] |= MESH_VF_HANDLE;
    m.vflags[31] |= MESH_VF_FIXED; /* both kinds at once */
    m.eflags[10] |= MESH_EF_CREASE;
    m.eflags[25] |= MESH_EF_CREASE;
    char path[256];
    path_in_dir(path, sizeof path, "marks.obj");
    assert_int_equal(mesh_obj_write(&m, path, &err), KIRI_OK);
    size_t len;
    char *text = slurp(path, &len);
    assert_non_null(strstr(text, "\n# kiri: fixed 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16\n"
                                 "# kiri: fixed 17 18 32\n# kiri: handle 31 32 33\n# kiri: crease "));
    free(text);
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    memset(&st, 0, sizeof st);
    assert_int_equal(mesh_obj_read_stream(f, path, &b, &st, &err), KIRI_OK);
    fclose(f);
    check_valid(&b);
    assert_int_equal(st.fixed, 19);
    assert_int_equal(st.handles, 3);
    assert_int_equal(st.creases, 2);
    /* the same sets, vertex by vertex and edge by edge (the edges' ends) */
    const uint32_t vbits = MESH_VF_FIXED | MESH_VF_HANDLE;
    for (uint32_t v = 0; v < m.nv; v++)
        if ((m.vflags[v] & vbits) != (b.vflags[v] & vbits))
            fail_msg("vertex %u: flags %#x, read back %#x", v, m.vflags[v] & vbits, b.vflags[v] & vbits);
    size_t found = 0;
    for (uint32_t e = 0; e < mesh_edge_slots(&b); e++) {
        if (!(b.eflags[e] & MESH_EF_CREASE))
            continue;
        uint32_t p0 = b.he_to[2 * e], p1 = b.he_to[2 * e + 1];
        for (uint32_t k = 0; k < mesh_edge_slots(&m); k++)
            if ((m.eflags[k] & MESH_EF_CREASE) &&
                ((m.he_to[2 * k] == p0 && m.he_to[2 * k + 1] == p1) ||
                 (m.he_to[2 * k] == p1 && m.he_to[2 * k + 1] == p0)))
                found++;
    }
    assert_int_equal(found, 2);
    mesh_free(&b);

    /* through a mesh with deleted slots: numbered as the file numbers them */
    mesh_free(&m);
    mesh_init(&m);
    static const double x[] = {0, 0, 0, 9, 9, 9, 1, 0, 0, 0, 1, 0, 1, 1, 0};
    static const size_t fs[] = {0, 3, 6};
    static const uint32_t fv[] = {0, 2, 3, 2, 4, 3};
    assert_int_equal(mesh_build(&m, 5, x, NULL, 2, fs, fv, &err), KIRI_OK);
    mesh_delete_vertex(&m, 1);
    m.vflags[4] |= MESH_VF_HANDLE;
    for (uint32_t e = 0; e < mesh_edge_slots(&m); e++)
        if (!mesh_edge_is_boundary(&m, e))
            m.eflags[e] |= MESH_EF_CREASE; /* the diagonal 2-3, file vertices 2 and 3 */
    f = tmpfile();
    assert_non_null(f);
    assert_int_equal(mesh_obj_write_stream(&m, f, "s", &err), KIRI_OK);
    rewind(f);
    char sbuf[1024];
    size_t sl = fread(sbuf, 1, sizeof sbuf - 1, f);
    sbuf[sl] = '\0';
    fclose(f);
    assert_non_null(strstr(sbuf, "\n# kiri: handle 4\n"));
    assert_true(strstr(sbuf, "\n# kiri: crease 2 3\n") || strstr(sbuf, "\n# kiri: crease 3 2\n"));
    assert_null(strstr(sbuf, "# kiri: fixed"));
    mesh_free(&m);

    /* a mesh with no marks: no block at all (gen's files stay as they were) */
    mesh_init(&m);
    assert_int_equal(mesh_gen_quad(&m, 2, 2, NULL), KIRI_OK);
    assert_int_equal(mesh_obj_write(&m, path, &err), KIRI_OK);
    text = slurp(path, &len);
    assert_null(strstr(text, "# kiri:"));
    free(text);
    mesh_free(&m);
    unlink(path);

    /* other readers' view: the block is comments; an indented block and one
     * above the faces read the same */
    static const char t[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
                            "  # kiri: crease 2 3\n# kiri: fixed 1\nf 1 2 3\nf 2 4 3\n"
                            "# kiri: handle 4 4\n# kiri mesh: not the block\n# kiri:fixed 2\n";
    assert_int_equal(read_str(t, &b, &st, &err), KIRI_OK);
    assert_int_equal(st.fixed, 2);
    assert_int_equal(st.handles, 1);
    assert_int_equal(st.creases, 1);
    assert_true(b.vflags[0] & MESH_VF_FIXED);
    assert_true(b.vflags[1] & MESH_VF_FIXED);
    assert_true(b.vflags[3] & MESH_VF_HANDLE);
    mesh_free(&b);
}

/* Malformed `# kiri:` lines and files that are not OBJs: file:line errors. */
static void test_kiri_block_errors(void **state)
{
    (void)state;
#define QUAD "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n"
    static const struct bad_case cases[] = {
        {QUAD "# kiri: fixed 1 x\n", KIRI_ERR_PARSE,
         "t.obj:7: malformed vertex number 'x' in a '# kiri:' line"},
        {QUAD "# kiri: handle 0\n", KIRI_ERR_PARSE,
         "t.obj:7: malformed vertex number '0' in a '# kiri:' line"},
        {QUAD "# kiri: fixed -1\n", KIRI_ERR_PARSE,
         "t.obj:7: malformed vertex number '-1' in a '# kiri:' line"},
        {QUAD "\n# kiri: fixed 1 2\n# kiri: fixed 9\n", KIRI_ERR_PARSE,
         "t.obj:9: vertex 9 of a '# kiri:' line is out of range (4 vertices)"},
        {QUAD "# kiri: pinned 1\n", KIRI_ERR_PARSE,
         "t.obj:7: '# kiri:' wants fixed, handle or crease, not 'pinned'"},
        {QUAD "# kiri:\n", KIRI_ERR_PARSE, "t.obj:7: '# kiri:' wants fixed, handle or crease, not ''"},
        {QUAD "# kiri: handle\n", KIRI_ERR_PARSE, "t.obj:7: '# kiri: handle' wants vertex numbers"},
        {QUAD "# kiri: crease 1 2 3\n", KIRI_ERR_PARSE,
         "t.obj:7: '# kiri: crease' wants pairs of vertex numbers (one pair per edge)"},
        {QUAD "# kiri: crease 2 3\n# kiri: crease 1 4\n", KIRI_ERR_PARSE,
         "t.obj:8: crease 1-4 of a '# kiri:' line is not an edge of the mesh"},
        {QUAD "# kiri: crease 2 2\n", KIRI_ERR_PARSE,
         "t.obj:7: crease 2-2 of a '# kiri:' line is not an edge of the mesh"},
        {QUAD "# kiri: crease 2 5\n", KIRI_ERR_PARSE,
         "t.obj:7: vertex 5 of a '# kiri:' line is out of range (4 vertices)"},
        /* not OBJ files at all */
        {"\x89PNG\r\n\x1a\n\x01\x02", KIRI_ERR_PARSE, "t.obj:1: not an OBJ file: a line starts with '\\x89PNG'"},
        {"PK\x03\x04 zip", KIRI_ERR_PARSE, "t.obj:1: not an OBJ file: a line starts with 'PK\\x03\\x04'"},
        {QUAD "\x7f" "ELF\n", KIRI_ERR_PARSE, "t.obj:7: not an OBJ file: a line starts with '\\x7fELF'"},
        {"# notes\n\nhello world\nmore text\n", KIRI_ERR_PARSE,
         "t.obj:3: not an OBJ file: 'hello' is no OBJ keyword, and no line is v, vt or f"},
    };
#undef QUAD
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        mesh m;
        kiri_error err;
        int rc = read_str(cases[i].text, &m, NULL, &err);
        char buf[1200];
        kiri_error_format(&err, buf, sizeof buf);
        if (rc != cases[i].status || strcmp(buf, cases[i].formatted))
            fail_msg("case %zu: got %d '%s', want %d '%s'", i, rc, buf, cases[i].status,
                     cases[i].formatted);
        assert_int_equal(m.nv, 0);
        assert_int_equal(m.nf, 0);
        mesh_free(&m);
    }
    /* still fine: o, g, usemtl and the like with no vertices (an empty
     * group file), a UTF-8 byte order mark before the first line */
    mesh m;
    kiri_error err;
    assert_int_equal(read_str("o empty\ng none\n", &m, NULL, &err), KIRI_OK);
    mesh_free(&m);
    assert_int_equal(read_str("\xef\xbb\xbfv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", &m, NULL, &err),
                     KIRI_OK);
    assert_int_equal(mesh_n_vertices(&m), 3);
    mesh_free(&m);
}

/* Inputs that once broke the reader (or that a fuzzer likes) still give an
 * answer: replay tests/regress/obj/ when it exists. */
static void test_replay_corpus(void **state)
{
    (void)state;
    DIR *d = opendir("tests/regress/obj");
    if (!d)
        skip();
    struct dirent *e;
    size_t n = 0;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.')
            continue;
        char p[512];
        snprintf(p, sizeof p, "tests/regress/obj/%s", e->d_name);
        mesh m;
        kiri_error err;
        mesh_init(&m);
        int rc = mesh_obj_read(p, &m, &err);
        if (rc == KIRI_OK)
            check_valid(&m);
        else
            assert_true(err.message[0] != '\0');
        mesh_free(&m);
        n++;
    }
    closedir(d);
    assert_true(n > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip_generators),
        cmocka_unit_test(test_write_format),
        cmocka_unit_test(test_write_atomic),
        cmocka_unit_test(test_read_dialect),
        cmocka_unit_test(test_read_vt),
        cmocka_unit_test(test_read_errors),
        cmocka_unit_test(test_kiri_block_round_trip),
        cmocka_unit_test(test_kiri_block_errors),
        cmocka_unit_test(test_read_out_of_memory),
        cmocka_unit_test(test_replay_corpus),
    };
    return cmocka_run_group_tests(tests, setup_dir, teardown_dir);
}
