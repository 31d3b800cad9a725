/* alloc.h - the one allocation path of the library, overflow-checked growth,
 * and a failure-injection hook for tests (in the spirit of Lua's ltests.c failnext). */
#ifndef KIRI_ALLOC_H
#define KIRI_ALLOC_H

#include <stddef.h>

void *kiri_malloc(size_t size);
void *kiri_calloc(size_t n, size_t size);
/* realloc(p, n * size), NULL (p untouched) on overflow or failure. */
void *kiri_realloc_array(void *p, size_t n, size_t size);
void kiri_free(void *p);

/* Make sure *p has room for `need` elements of `elem` bytes, growing the
 * capacity *cap geometrically. Returns 0, or -1 (nothing changed) when the
 * size would overflow or memory runs out. */
int kiri_grow(void **p, size_t *cap, size_t need, size_t elem);

/* The solver's few large arrays (the factor, its work stacks, the
 * iteration's vectors), which it touches once per analysis: the place to
 * give them huge pages. zero: the block is zeroed. kiri_huge_free frees a
 * block from kiri_huge_alloc or from kiri_malloc (it tells them apart), so
 * it can be CHOLMOD's free hook. Failure injection applies. */
void *kiri_huge_alloc(size_t size, int zero);
void kiri_huge_free(void *p);

/* n >= 0: the allocation after the next n succeed fails (0 = the very next).
 * n < 0: never fail (the default). */
void kiri_alloc_fail_after(long n);
/* Allocations that succeeded or failed since the start (for tests). */
long kiri_alloc_count(void);

#endif
