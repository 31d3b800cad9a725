/* test_alloc.c - the one allocation path: large blocks (mapped in huge pages
 * outside the sanitizers) keep their contents through growth and shrinking,
 * come zeroed from calloc, mix with small blocks, and overflowing sizes and
 * injected failures return NULL with nothing lost. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/alloc.h"

#include <string.h>

static void fill(unsigned char *p, size_t n, unsigned seed)
{
    for (size_t i = 0; i < n; i++)
        p[i] = (unsigned char)(i * 131u + seed);
}

static int same(const unsigned char *p, size_t n, unsigned seed)
{
    for (size_t i = 0; i < n; i++)
        if (p[i] != (unsigned char)(i * 131u + seed))
            return 0;
    return 1;
}

static void test_large_blocks_keep_contents(void **state)
{
    (void)state;
    size_t big = (size_t)3 << 20, bigger = (size_t)7 << 20, small = 1000;
    unsigned char *p = kiri_malloc(big);
    assert_non_null(p);
    fill(p, big, 7);
    /* grow: the old bytes move with it */
    unsigned char *q = kiri_realloc_array(p, bigger, 1);
    assert_non_null(q);
    assert_true(same(q, big, 7));
    fill(q, bigger, 9);
    /* shrink below the large size: still the front bytes */
    unsigned char *r = kiri_realloc_array(q, small, 1);
    assert_non_null(r);
    assert_true(same(r, small, 9));
    /* and grow a small block into a large one */
    unsigned char *s = kiri_realloc_array(r, big, 1);
    assert_non_null(s);
    assert_true(same(s, small, 9));
    kiri_free(s);
    kiri_free(NULL);
}

static void test_large_calloc_is_zero(void **state)
{
    (void)state;
    for (int round = 0; round < 3; round++) {
        size_t n = ((size_t)5 << 20) / sizeof(double);
        double *d = kiri_calloc(n, sizeof *d);
        assert_non_null(d);
        for (size_t i = 0; i < n; i += 4093)
            assert_true(d[i] == 0.0);
        assert_true(d[n - 1] == 0.0);
        for (size_t i = 0; i < n; i++) /* dirty it, so reuse would show */
            d[i] = 1.0 + (double)i;
        kiri_free(d);
    }
}

static void test_many_blocks_interleaved(void **state)
{
    (void)state;
    enum { K = 40 };
    unsigned char *b[K];
    size_t sz[K];
    for (int i = 0; i < K; i++) {
        sz[i] = i % 3 == 0 ? ((size_t)2 << 20) + (size_t)i * 4096 : (size_t)(i + 1) * 777;
        b[i] = kiri_malloc(sz[i]);
        assert_non_null(b[i]);
        fill(b[i], sz[i], (unsigned)i);
    }
    for (int i = 0; i < K; i += 2) /* free half, out of order */
        kiri_free(b[i]), b[i] = NULL;
    for (int i = 1; i < K; i += 2)
        assert_true(same(b[i], sz[i], (unsigned)i));
    for (int i = 1; i < K; i += 2)
        kiri_free(b[i]);
}

/* Blocks of 16 KB to 1 MB come from the arena's shared chunks: enough of
 * them to fill several chunks, freed out of order and cut again, keep
 * their bytes, come 64-byte aligned, zeroed by calloc even where freed
 * blocks were, and move out intact when they grow. */
static void test_arena_blocks(void **state)
{
    (void)state;
    enum { K = 60 };
    unsigned char *b[K];
    size_t sz[K];
    for (int round = 0; round < 3; round++) {
        for (int i = 0; i < K; i++) {
            sz[i] = ((size_t)16 << 10) + (size_t)((i * 7919 + round * 104729) % 700) * 1024 + (size_t)i;
            b[i] = round == 1 ? kiri_calloc(sz[i], 1) : kiri_malloc(sz[i]);
            assert_non_null(b[i]);
            assert_int_equal((uintptr_t)b[i] % 64, 0);
            if (round == 1)
                for (size_t q = 0; q < sz[i]; q += 509)
                    assert_int_equal(b[i][q], 0);
            fill(b[i], sz[i], (unsigned)(i + round));
        }
        for (int i = K - 1; i >= 0; i--) /* all but every fifth, from the end */
            if (i % 5)
                kiri_free(b[i]), b[i] = NULL;
        /* new blocks where the freed ones were: the survivors stay intact */
        unsigned char *c[K];
        for (int i = 0; i < K; i++) {
            c[i] = kiri_malloc(sz[i]);
            assert_non_null(c[i]);
            fill(c[i], sz[i], 99);
        }
        for (int i = 0; i < K; i++)
            if (b[i])
                assert_true(same(b[i], sz[i], (unsigned)(i + round)));
        for (int i = 0; i < K; i++)
            assert_true(same(c[i], sz[i], 99)), kiri_free(c[i]);
        /* grow one out of the arena, past the mapped size */
        int g = 5;
        unsigned char *q = kiri_realloc_array(b[g], (size_t)3 << 20, 1);
        assert_non_null(q);
        assert_true(same(q, sz[g], (unsigned)(g + round)));
        b[g] = q;
        for (int i = 0; i < K; i++)
            kiri_free(b[i]);
    }
}

/* A block freed between live ones leaves a hole the next fitting block
 * takes (the arena does not grow for it), calloc's zeroes included, and
 * the neighbours keep their bytes; freed neighbours join into one hole. */
static void test_arena_reuses_holes(void **state)
{
    (void)state;
    size_t a = (size_t)100 << 10, b = (size_t)200 << 10;
    unsigned char *x = kiri_malloc(a), *y = kiri_malloc(b), *z = kiri_malloc(a);
    assert_non_null(x), assert_non_null(y), assert_non_null(z);
    fill(x, a, 1), fill(y, b, 2), fill(z, a, 3);
    kiri_free(y);
    unsigned char *w = kiri_calloc(b - 4096, 1);
#if !defined(__SANITIZE_ADDRESS__) /* (there every block is malloc's) */
    assert_ptr_equal(w, y);
#endif
    for (size_t q = 0; q < b - 4096; q += 97)
        assert_int_equal(w[q], 0);
    fill(w, b - 4096, 4);
    assert_true(same(x, a, 1)), assert_true(same(z, a, 3));
    /* x and w freed: one hole of both, taken whole by a block of their size */
    kiri_free(x), kiri_free(w);
    unsigned char *v = kiri_malloc(a + b - 64);
#if !defined(__SANITIZE_ADDRESS__)
    assert_ptr_equal(v, x);
#endif
    fill(v, a + b - 64, 5);
    assert_true(same(z, a, 3));
    kiri_free(v), kiri_free(z);
}

static void test_overflow_and_injected_failure(void **state)
{
    (void)state;
    assert_null(kiri_calloc(SIZE_MAX / 2, 4));
    unsigned char *p = kiri_malloc((size_t)3 << 20);
    assert_non_null(p);
    fill(p, (size_t)3 << 20, 3);
    assert_null(kiri_realloc_array(p, SIZE_MAX / 4, 8));
    kiri_alloc_fail_after(0);
    assert_null(kiri_realloc_array(p, (size_t)8 << 20, 1));
    kiri_alloc_fail_after(0);
    assert_null(kiri_malloc((size_t)4 << 20));
    kiri_alloc_fail_after(-1);
    assert_true(same(p, (size_t)3 << 20, 3)); /* a failed growth loses nothing */
    kiri_free(p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_large_blocks_keep_contents),
        cmocka_unit_test(test_large_calloc_is_zero),
        cmocka_unit_test(test_many_blocks_interleaved),
        cmocka_unit_test(test_arena_blocks),
        cmocka_unit_test(test_arena_reuses_holes),
        cmocka_unit_test(test_overflow_and_injected_failure),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
