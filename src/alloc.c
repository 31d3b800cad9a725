/* alloc.c - malloc wrappers with overflow checks and test failure injection.
 * Every allocation the library makes goes through here. */
#include "alloc.h"

#include <stdint.h>
#include <stdlib.h>

static long fail_after = -1;
static long alloc_count;

void kiri_alloc_fail_after(long n) { fail_after = n; }
long kiri_alloc_count(void) { return alloc_count; }

static int should_fail(void)
{
    alloc_count++;
    if (fail_after < 0)
        return 0;
    if (fail_after == 0) {
        fail_after = -1;
        return 1;
    }
    fail_after--;
    return 0;
}

void *kiri_malloc(size_t size)
{
    if (should_fail())
        return NULL;
    return malloc(size ? size : 1);
}

void *kiri_calloc(size_t n, size_t size)
{
    if (size && n > SIZE_MAX / size)
        return NULL;
    if (should_fail())
        return NULL;
    return calloc(n ? n : 1, size ? size : 1);
}

void *kiri_realloc_array(void *p, size_t n, size_t size)
{
    if (size && n > SIZE_MAX / size)
        return NULL;
    if (should_fail())
        return NULL;
    size_t bytes = n * size;
    return realloc(p, bytes ? bytes : 1);
}

void kiri_free(void *p) { free(p); }

int kiri_grow(void **p, size_t *cap, size_t need, size_t elem)
{
    if (need <= *cap)
        return 0;
    size_t ncap = *cap ? *cap : 8;
    while (ncap < need) {
        if (ncap > SIZE_MAX / 2)
            return -1;
        ncap *= 2;
    }
    void *q = kiri_realloc_array(*p, ncap, elem);
    if (!q)
        return -1;
    *p = q;
    *cap = ncap;
    return 0;
}
