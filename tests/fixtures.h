/* fixtures.h - tiny hand-built meshes shared by the tests (pmp-library style),
 * and their random numbers. Each builder fills an empty mesh (mesh_init) and
 * returns a kiri_status. */
#ifndef KIRI_TEST_FIXTURES_H
#define KIRI_TEST_FIXTURES_H

#include "mesh/mesh.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>

/* assert_near_i(got, want, tol, i): |got - want| <= tol (NaN fails), for
 * the body of a loop; a failure names the expression, index i and both
 * values, where assert_true(fabs(got - want) < tol) says only "false".
 * Include <cmocka.h> first. */
#define assert_near_i(got, want, tol, i)                                                    \
    do {                                                                                    \
        double got_ = (double)(got), want_ = (double)(want), tol_ = (double)(tol);          \
        if (!(fabs(got_ - want_) <= tol_))                                                  \
            fail_msg("%s at index %zu: %.17g, expected %.17g within %g", #got, (size_t)(i), \
                     got_, want_, tol_);                                                    \
    } while (0)

/* In a loop over index i: |a - b| < tol (assert_close_at) or <= tol
 * (assert_within_at), else fail naming the index, both values and the
 * tolerance (a NaN fails both). Include <cmocka.h> first. */
#ifdef cmocka_unit_test
#define assert_close_at(i, a, b, tol) \
    fixture_check_close((size_t)(i), (double)(a), (double)(b), (double)(tol), 1, __FILE__, __LINE__)
#define assert_within_at(i, a, b, tol) \
    fixture_check_close((size_t)(i), (double)(a), (double)(b), (double)(tol), 0, __FILE__, __LINE__)
static inline void fixture_check_close(size_t i, double a, double b, double tol, int strict, const char *file,
                                       int line)
{
    double d = fabs(a - b);
    if (strict ? !(d < tol) : !(d <= tol)) {
        print_error("index %zu: %.17g and %.17g differ by %g, over the tolerance %g\n", i, a, b, d, tol);
        _fail(file, line);
    }
}
#endif

/* nx x ny unit quads over [0,nx] x [0,ny], z = 0, counter-clockwise.
 * Vertex (i,j) is j*(nx+1)+i, face (i,j) is j*nx+i. */
int fixture_quad_grid(mesh *m, int nx, int ny);

/* Two unit squares touching at one corner, a hinge: square A over
 * [0,1]^2, square B over [1,2]^2, each split into 4 triangles around its
 * centre. Vertices: 0..3 A's corners (0,0) (1,0) (1,1) (0,1), 4 A's centre,
 * 5..7 B's corners (2,1) (2,2) (1,2), 8 B's centre; vertex 2 is the hinge.
 * 9 vertices, 16 edges, 8 faces, 1 boundary loop, 1 component. */
int fixture_hinged_fans(mesh *m);

/* Scratch directories for tests that write files: fixture_tmpdir makes a
 * fresh /tmp/kiri_test_TAG_XXXXXX into buf (at least 64 bytes; 0, or -1
 * when it cannot), fixture_rmdir removes the files in it and then it (not
 * recursive), fixture_count_files counts its entries besides . and .. (-1
 * when it cannot be read). */
int fixture_tmpdir(char *buf, size_t size, const char *tag);
void fixture_rmdir(const char *dir);
long fixture_count_files(const char *dir);
/* The whole of the file at path, NUL-terminated (free), its length in *len;
 * NULL when it cannot be read. */
char *fixture_read_file(const char *path, size_t *len);

/* The next number in [0, 1) of the xorshift64 sequence (Marsaglia 2003,
 * "Xorshift RNGs") kept in *state: each test file seeds its own, so its
 * random cases replay the same. */
double fixture_urand(uint64_t *state);

#endif
