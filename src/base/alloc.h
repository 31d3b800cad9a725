/* alloc.h - the library's allocation wrappers: overflow-checked sizes,
 * geometric growth, a failure-injection hook for tests (in the spirit of
 * Lua's ltests.c failnext), and a huge-page path for the solver.
 *
 * Contract:
 * - kiri_malloc, kiri_calloc and kiri_realloc_array are malloc, calloc and
 *   realloc with the size checked: a count times a size that would wrap
 *   returns NULL (and is not counted as an allocation). A block from them
 *   is freed by kiri_free (or kiri_huge_free); any other free is a bug.
 * - A failure (NULL, or -1 from kiri_grow) allocates nothing and changes
 *   nothing: a block passed in to grow keeps its address and its bytes, and
 *   is still the caller's to free.
 * - kiri_huge_alloc's blocks are freed by kiri_huge_free only, and are
 *   never grown: kiri_realloc_array and kiri_free must not see them.
 * - Size 0 is a valid request: it returns a unique block (or NULL on failure).
 * - Thread safety: the allocation functions may be called from any thread;
 *   kiri_alloc_fail_after and kiri_alloc_count are for single-threaded
 *   tests (the count is not atomic). */
#ifndef KIRI_ALLOC_H
#define KIRI_ALLOC_H

#include <stddef.h>

void *kiri_malloc(size_t size);
/* Zeroed room for n elements of size bytes; NULL on overflow or failure. */
void *kiri_calloc(size_t n, size_t size);
/* realloc(p, n * size), NULL (p untouched) on overflow or failure. The
 * grown part is not zeroed. */
void *kiri_realloc_array(void *p, size_t n, size_t size);
/* Frees a block of kiri_malloc, kiri_calloc or kiri_realloc_array; NULL is
 * fine. */
void kiri_free(void *p);
/* A kiri_malloc'd copy of the string s; NULL when memory runs out. */
char *kiri_strdup(const char *s);

/* Make sure *p has room for `need` elements of `elem` bytes, growing the
 * capacity *cap geometrically. Returns 0, or -1 (nothing changed) when the
 * size would overflow or memory runs out. */
int kiri_grow(void **p, size_t *cap, size_t need, size_t elem);

/* The solver's few large arrays (the factor, its work stacks, the
 * iteration's vectors), which it touches once per analysis: this path gives
 * them memory in transparent huge pages. zero: the block is zeroed. Blocks
 * of 1 MB and more start on a 2 MB boundary; smaller ones share huge pages
 * and are 64-byte aligned. When no mapping can be had the block comes from
 * malloc (and under AddressSanitizer always does, so ASan sees it). NULL
 * on failure, injected ones included (one allocation per call), and for a
 * size no block can have (over PTRDIFF_MAX, not counted).
 * kiri_huge_free frees a block from kiri_huge_alloc or from kiri_malloc /
 * kiri_calloc / kiri_realloc_array (it tells them apart), so it can be
 * CHOLMOD's free hook; NULL is fine. Freed mappings are kept as spares for
 * the next blocks, up to a bound. */
void *kiri_huge_alloc(size_t size, int zero);
void kiri_huge_free(void *p);

/* n >= 0: the allocation after the next n succeed fails (0 = the very next).
 * n < 0: never fail (the default). Counts every kiri_malloc, kiri_calloc,
 * kiri_realloc_array and kiri_huge_alloc call. */
void kiri_alloc_fail_after(long n);
/* Allocations that succeeded or failed since the start (for tests). */
long kiri_alloc_count(void);

#endif
