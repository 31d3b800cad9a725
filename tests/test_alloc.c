/* test_alloc.c - the allocation wrappers: large blocks keep their contents
 * through growth and shrinking, come zeroed from calloc, mix with small
 * blocks, and overflowing sizes and injected failures return NULL with
 * nothing lost; the huge-page path (2 MB aligned outside the sanitizers)
 * zeroes, reuses its freed pages and holes, frees malloc's blocks too, and
 * takes injected failures the same way. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "base/alloc.h"

#include <stdio.h>
#include <string.h>

/* An assertion inside a loop: says which element failed. */
#define check_at(cond, ...)        \
    do {                           \
        if (!(cond))               \
            fail_msg(__VA_ARGS__); \
    } while (0)

/* Either allocation path, for the tests both must pass. */
typedef struct path {
    const char *name;
    void *(*alloc)(size_t size, int zero);
    void (*release)(void *p);
    int huge;
} path;

static void *general_alloc(size_t size, int zero) { return zero ? kiri_calloc(size, 1) : kiri_malloc(size); }

static const path general = {"kiri_malloc", general_alloc, kiri_free, 0};
static const path huge = {"kiri_huge_alloc", kiri_huge_alloc, kiri_huge_free, 1};

#if defined(__SANITIZE_ADDRESS__)
#define HUGE_MAPPED 0 /* (there the huge path is malloc's) */
#else
#define HUGE_MAPPED 1
#endif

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
            check_at(d[i] == 0.0, "round %d: d[%zu] = %g", round, i, d[i]);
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
        check_at(b[i] != NULL, "block %d", i);
        fill(b[i], sz[i], (unsigned)i);
    }
    for (int i = 0; i < K; i += 2) /* free half, out of order */
        kiri_free(b[i]), b[i] = NULL;
    for (int i = 1; i < K; i += 2)
        check_at(same(b[i], sz[i], (unsigned)i), "block %d lost its bytes", i);
    for (int i = 1; i < K; i += 2)
        kiri_free(b[i]);
}

/* Blocks of 16 KB to 1 MB, on either path: enough of them to fill several
 * of the huge path's shared chunks, freed out of order and cut again, keep
 * their bytes, come aligned (64 bytes from the huge path's chunks), zeroed
 * on request even where freed blocks were; a general one moves intact when
 * it grows. */
static void midsize_blocks(const path *a)
{
    enum { K = 60 };
    unsigned char *b[K];
    size_t sz[K];
    size_t align = a->huge && HUGE_MAPPED ? 64 : _Alignof(max_align_t);
    for (int round = 0; round < 3; round++) {
        for (int i = 0; i < K; i++) {
            sz[i] = ((size_t)16 << 10) + (size_t)((i * 7919 + round * 104729) % 700) * 1024 + (size_t)i;
            b[i] = a->alloc(sz[i], round == 1);
            check_at(b[i] != NULL, "%s: round %d block %d", a->name, round, i);
            check_at((uintptr_t)b[i] % align == 0, "%s: round %d block %d at %p", a->name, round, i, (void *)b[i]);
            if (round == 1)
                for (size_t q = 0; q < sz[i]; q += 509)
                    check_at(b[i][q] == 0, "%s: block %d byte %zu is %d", a->name, i, q, b[i][q]);
            fill(b[i], sz[i], (unsigned)(i + round));
        }
        for (int i = K - 1; i >= 0; i--) /* all but every fifth, from the end */
            if (i % 5)
                a->release(b[i]), b[i] = NULL;
        /* new blocks where the freed ones were: the survivors stay intact */
        unsigned char *c[K];
        for (int i = 0; i < K; i++) {
            c[i] = a->alloc(sz[i], 0);
            check_at(c[i] != NULL, "%s: round %d new block %d", a->name, round, i);
            fill(c[i], sz[i], 99);
        }
        for (int i = 0; i < K; i++)
            if (b[i])
                check_at(same(b[i], sz[i], (unsigned)(i + round)), "%s: round %d block %d lost its bytes", a->name, round, i);
        for (int i = 0; i < K; i++) {
            check_at(same(c[i], sz[i], 99), "%s: round %d new block %d lost its bytes", a->name, round, i);
            a->release(c[i]);
        }
        if (!a->huge) { /* grow one past a large size (huge blocks never grow) */
            int g = 5;
            unsigned char *q = kiri_realloc_array(b[g], (size_t)3 << 20, 1);
            assert_non_null(q);
            assert_true(same(q, sz[g], (unsigned)(g + round)));
            b[g] = q;
        }
        for (int i = 0; i < K; i++)
            a->release(b[i]);
    }
}

static void test_midsize_blocks(void **state)
{
    (void)state;
    midsize_blocks(&general);
    midsize_blocks(&huge);
}

/* In the huge path's shared chunks a block freed between live ones leaves
 * a hole the next fitting block takes (the chunk does not grow for it),
 * zeroed on request, and the neighbours keep their bytes; freed neighbours
 * join into one hole. The general path keeps the bytes the same way. */
static void holes(const path *a)
{
    size_t s1 = (size_t)100 << 10, s2 = (size_t)200 << 10;
    unsigned char *x = a->alloc(s1, 0), *y = a->alloc(s2, 0), *z = a->alloc(s1, 0);
    assert_non_null(x), assert_non_null(y), assert_non_null(z);
    fill(x, s1, 1), fill(y, s2, 2), fill(z, s1, 3);
    a->release(y);
    unsigned char *w = a->alloc(s2 - 4096, 1);
    assert_non_null(w);
    if (a->huge && HUGE_MAPPED)
        assert_ptr_equal(w, y);
    for (size_t q = 0; q < s2 - 4096; q += 97)
        check_at(w[q] == 0, "%s: byte %zu is %d", a->name, q, w[q]);
    fill(w, s2 - 4096, 4);
    assert_true(same(x, s1, 1)), assert_true(same(z, s1, 3));
    /* x and w freed: one hole of both, taken whole by a block of their size */
    a->release(x), a->release(w);
    unsigned char *v = a->alloc(s1 + s2 - 64, 0);
    assert_non_null(v);
    if (a->huge && HUGE_MAPPED)
        assert_ptr_equal(v, x);
    fill(v, s1 + s2 - 64, 5);
    assert_true(same(z, s1, 3));
    a->release(v), a->release(z);
}

static void test_holes_reused(void **state)
{
    (void)state;
    holes(&general);
    holes(&huge);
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

/* A count times a size that wraps to a small number is refused, not
 * allocated small, and is no allocation for the failure hook; kiri_grow
 * leaves the array and its capacity alone; the huge path refuses a size
 * no block can have. */
static void test_size_overflow(void **state)
{
    (void)state;
    long count = kiri_alloc_count();
    size_t wrap = SIZE_MAX / 8 + 2; /* * 8 wraps to 8 */
    assert_null(kiri_calloc(wrap, 8));
    assert_null(kiri_calloc(8, wrap));
    int *a = kiri_malloc(4 * sizeof *a);
    assert_non_null(a);
    a[3] = 42;
    assert_null(kiri_realloc_array(a, wrap, 8));
    size_t cap = 4;
    void *pa = a;
    assert_int_equal(kiri_grow(&pa, &cap, SIZE_MAX / 2 + 2, 1), -1);
    assert_int_equal(kiri_grow(&pa, &cap, SIZE_MAX / 4, 8), -1);
    assert_ptr_equal(pa, a);
    assert_int_equal(cap, 4);
    assert_int_equal(a[3], 42);
    assert_null(kiri_huge_alloc(SIZE_MAX, 0));
    assert_null(kiri_huge_alloc(SIZE_MAX - ((size_t)1 << 20), 1));
    assert_null(kiri_huge_alloc((size_t)PTRDIFF_MAX + 1, 0));
    assert_int_equal(kiri_alloc_count(), count + 1); /* the one kiri_malloc */
    kiri_free(a);
}

/* Huge blocks start on a 2 MB boundary (outside the sanitizers), come
 * zeroed on request even when they reuse a dirtied mapping, and hold every
 * byte they were asked for. */
static void test_huge_aligned_and_zeroed(void **state)
{
    (void)state;
    const size_t sizes[] = {(size_t)1 << 20, ((size_t)3 << 20) + 1, (size_t)5 << 20, (size_t)2 << 20};
    for (int round = 0; round < 3; round++)
        for (int k = 0; k < 4; k++) {
            size_t n = sizes[k];
            unsigned char *p = kiri_huge_alloc(n, 1);
            check_at(p != NULL, "round %d size %zu", round, n);
            if (HUGE_MAPPED)
                check_at((uintptr_t)p % ((size_t)2 << 20) == 0, "round %d size %zu at %p", round, n, (void *)p);
            for (size_t i = 0; i < n; i += 4093)
                check_at(p[i] == 0, "round %d size %zu: byte %zu is %d", round, n, i, p[i]);
            check_at(p[n - 1] == 0, "round %d size %zu: last byte is %d", round, n, p[n - 1]);
            fill(p, n, (unsigned)k); /* dirty it, so reuse would show */
            check_at(same(p, n, (unsigned)k), "round %d size %zu", round, n);
            kiri_huge_free(p);
        }
    /* not zeroed: still every byte writable */
    unsigned char *q = kiri_huge_alloc((size_t)3 << 20, 0);
    assert_non_null(q);
    fill(q, (size_t)3 << 20, 5);
    assert_true(same(q, (size_t)3 << 20, 5));
    kiri_huge_free(q);
}

/* A freed huge block's pages are kept for the next: the same size comes
 * back at the same place (a refactorization reuses its pages), and a
 * smaller one takes the front of a larger spare. */
static void test_huge_reuses_spares(void **state)
{
    (void)state;
    size_t n = (size_t)6 << 20;
    unsigned char *p = kiri_huge_alloc(n, 0);
    assert_non_null(p);
    fill(p, n, 1);
    kiri_huge_free(p);
    unsigned char *q = kiri_huge_alloc(n, 1);
    assert_non_null(q);
    if (HUGE_MAPPED)
        assert_ptr_equal(q, p);
    for (size_t i = 0; i < n; i += 4093)
        check_at(q[i] == 0, "byte %zu is %d", i, q[i]);
    kiri_huge_free(q);
    unsigned char *r = kiri_huge_alloc((size_t)3 << 20, 0), *s = kiri_huge_alloc((size_t)2 << 20, 1);
    assert_non_null(r), assert_non_null(s);
    if (HUGE_MAPPED) {
        assert_ptr_equal(r, p);
        assert_ptr_equal(s, p + ((size_t)4 << 20));
    }
    fill(r, (size_t)3 << 20, 2), fill(s, (size_t)2 << 20, 3);
    assert_true(same(r, (size_t)3 << 20, 2));
    kiri_huge_free(r), kiri_huge_free(s);
}

/* kiri_huge_free frees either kind, small and large, in any order, while
 * huge blocks of both sizes are live around them; NULL is fine. */
static void test_huge_free_either_kind(void **state)
{
    (void)state;
    enum { K = 24 };
    unsigned char *b[K];
    size_t sz[K];
    for (int i = 0; i < K; i++) {
        sz[i] = i % 4 == 0 ? ((size_t)1 << 20) + (size_t)i * 4096 : (size_t)(i + 1) * 5000;
        b[i] = i % 2 ? kiri_huge_alloc(sz[i], i % 3 == 0) : i % 3 ? kiri_malloc(sz[i]) : kiri_calloc(sz[i], 1);
        check_at(b[i] != NULL, "block %d", i);
        fill(b[i], sz[i], (unsigned)i);
    }
    unsigned char *g = kiri_realloc_array(NULL, 100, 1);
    assert_non_null(g);
    g = kiri_realloc_array(g, (size_t)3 << 20, 1);
    assert_non_null(g);
    for (int i = K - 1; i >= 0; i -= 3)
        kiri_huge_free(b[i]), b[i] = NULL;
    for (int i = 0; i < K; i++)
        if (b[i])
            check_at(same(b[i], sz[i], (unsigned)i), "block %d lost its bytes", i);
    kiri_huge_free(g);
    kiri_huge_free(NULL);
    for (int i = 0; i < K; i++)
        kiri_huge_free(b[i]);
    /* and with no huge block live at all */
    unsigned char *m = kiri_malloc(1000);
    assert_non_null(m);
    kiri_huge_free(m);
}

/* The failure hook counts each kiri_huge_alloc as one allocation, small or
 * large: the injected failure returns NULL, the next succeeds, and live
 * blocks keep their bytes. */
static void test_huge_injected_failure(void **state)
{
    (void)state;
    unsigned char *keep = kiri_huge_alloc((size_t)2 << 20, 0), *small = kiri_huge_alloc(5000, 0);
    assert_non_null(keep), assert_non_null(small);
    fill(keep, (size_t)2 << 20, 7), fill(small, 5000, 8);
    const size_t sizes[] = {(size_t)4 << 20, 300000, 0};
    for (int k = 0; k < 3; k++) {
        long count = kiri_alloc_count();
        kiri_alloc_fail_after(0);
        check_at(kiri_huge_alloc(sizes[k], k == 1) == NULL, "size %zu", sizes[k]);
        check_at(kiri_alloc_count() == count + 1, "size %zu: count %ld, not %ld", sizes[k], kiri_alloc_count(), count + 1);
        unsigned char *p = kiri_huge_alloc(sizes[k], 1);
        check_at(p != NULL, "size %zu after the failure", sizes[k]);
        kiri_huge_free(p);
        /* the second allocation from now fails, the first does not */
        kiri_alloc_fail_after(1);
        p = kiri_huge_alloc(sizes[k], 0);
        check_at(p != NULL, "size %zu before the failure", sizes[k]);
        check_at(kiri_huge_alloc(sizes[k], 0) == NULL, "size %zu second", sizes[k]);
        kiri_huge_free(p);
    }
    kiri_alloc_fail_after(-1);
    assert_true(same(keep, (size_t)2 << 20, 7));
    assert_true(same(small, 5000, 8));
    kiri_huge_free(keep), kiri_huge_free(small);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_large_blocks_keep_contents),
        cmocka_unit_test(test_large_calloc_is_zero),
        cmocka_unit_test(test_many_blocks_interleaved),
        cmocka_unit_test(test_midsize_blocks),
        cmocka_unit_test(test_holes_reused),
        cmocka_unit_test(test_overflow_and_injected_failure),
        cmocka_unit_test(test_size_overflow),
        cmocka_unit_test(test_huge_aligned_and_zeroed),
        cmocka_unit_test(test_huge_reuses_spares),
        cmocka_unit_test(test_huge_free_either_kind),
        cmocka_unit_test(test_huge_injected_failure),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
