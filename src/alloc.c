/* alloc.c - malloc wrappers with overflow checks and test failure injection.
 * Every allocation the library makes goes through here, CHOLMOD's too.
 *
 * Blocks of KIRI_BIG bytes and more are mapped directly and advised as
 * transparent huge pages: on this kind of virtual machine a first touch of
 * a 4 KB page costs about 12 us (46 MB of factor: 0.15 s, against 0.02 s in
 * 2 MB pages, measured with a scratch program), and the solver's arrays are
 * touched once per analysis. From 256 KB on (a point-sized array of a
 * 100k-point sheet is 400 KB) the rounding to whole 2 MB pages costs less
 * than the faults it saves: N=316 analysis 0.13 s -> 0.10 s, peak memory
 * 103 -> 119 MB (`kiri bench --n 316`). A small table remembers the mapped
 * blocks so that kiri_free and realloc know them.
 *
 * What stays with malloc is populated from 16 KB on (MADV_POPULATE_WRITE):
 * here a fresh 4 KB page then costs about 5 us at its first access instead
 * of 11 (the hypervisor still traps once per page; 2 MB pages cost 0.3 us
 * per 4 KB; scratch program, this machine). A malloc'd block that grows
 * past KIRI_BIG moves into a mapped one by a copy, not by glibc's mremap:
 * pages that mremap moved trap again at their next access, and the
 * constraint arrays are grown that way while a sheet is built, then read
 * by the analysis (N=100, 30k edges: the first scan 0.98 ms, 0.025 after
 * the copy). */
#include "alloc.h"

#include <malloc.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

/* Under AddressSanitizer every block stays with malloc, where ASan sees it. */
#if defined(__SANITIZE_ADDRESS__)
#define KIRI_BIG SIZE_MAX
#else
#define KIRI_BIG ((size_t)256 << 10)
#endif
#define KIRI_MID ((size_t)16 << 10) /* malloc's blocks from here on are populated */
#define BIG_SLOTS 1024
#define BIG_ALIGN ((size_t)2 << 20) /* a huge page: every mapped block starts on one */

typedef struct big_block {
    void *p;
    void *map;
    size_t len; /* of the mapping */
    size_t size; /* asked for */
} big_block;

static big_block big[BIG_SLOTS];
static atomic_int big_live;
static pthread_mutex_t big_lock = PTHREAD_MUTEX_INITIALIZER;

/* A mapped block of size bytes aligned to 2 MB (so that it can sit in huge
 * pages), zero-filled; NULL when mapping fails or the table is full (the
 * caller falls back to malloc). With populate, the pages are faulted in by
 * one call before returning: one trap for the block instead of one per page
 * (46 MB: 5 ms instead of 70 ms touched in huge pages, 166 ms in 4 KB ones;
 * scratch program, this machine). Growth leaves it off, so the spare
 * capacity of a growing array costs no memory. */
static void *big_alloc(size_t size, int populate)
{
    size_t align = BIG_ALIGN;
    if (size > SIZE_MAX - 2 * align)
        return NULL;
    size_t whole = (size + align - 1) & ~(align - 1); /* in whole huge pages */
    size_t len = whole + align;
    pthread_mutex_lock(&big_lock);
    int slot = -1;
    for (int i = 0; i < BIG_SLOTS && slot < 0; i++)
        if (!big[i].p)
            slot = i;
    void *p = NULL;
    if (slot >= 0) {
        void *m = mmap(NULL, len, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        if (m != MAP_FAILED) {
            p = (void *)(((uintptr_t)m + align - 1) & ~(uintptr_t)(align - 1));
#ifdef MADV_HUGEPAGE
            madvise(p, whole, MADV_HUGEPAGE);
#endif
#ifdef MADV_POPULATE_WRITE
            if (populate)
                madvise(p, whole, MADV_POPULATE_WRITE); /* (older kernels: EINVAL, harmless) */
#endif
            big[slot] = (big_block){p, m, len, size};
            atomic_fetch_add(&big_live, 1);
        }
    }
    pthread_mutex_unlock(&big_lock);
    return p;
}

/* The size of a mapped block p, or 0 (not one); with release, unmaps it. */
static size_t big_find(void *p, int release)
{
    /* a block that does not start on a huge page is malloc's: every small
     * free would otherwise lock and scan the table */
    if (!p || ((uintptr_t)p & (BIG_ALIGN - 1)) || atomic_load(&big_live) == 0)
        return 0;
    size_t size = 0;
    pthread_mutex_lock(&big_lock);
    for (int i = 0; i < BIG_SLOTS; i++)
        if (big[i].p == p) {
            size = big[i].size;
            if (release) {
                munmap(big[i].map, big[i].len);
                big[i] = (big_block){0};
                atomic_fetch_sub(&big_live, 1);
            }
            break;
        }
    pthread_mutex_unlock(&big_lock);
    return size;
}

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

/* Fault in a malloc'd block's whole pages with one call (see above). */
static void *populate(void *p, size_t size)
{
#if defined(MADV_POPULATE_WRITE) && !defined(__SANITIZE_ADDRESS__)
    if (p && size >= KIRI_MID) {
        uintptr_t a = ((uintptr_t)p + 4095) & ~(uintptr_t)4095, b = ((uintptr_t)p + size) & ~(uintptr_t)4095;
        if (b > a)
            madvise((void *)a, b - a, MADV_POPULATE_WRITE);
    }
#else
    (void)size;
#endif
    return p;
}

void *kiri_malloc(size_t size)
{
    if (should_fail())
        return NULL;
    void *p = size >= KIRI_BIG ? big_alloc(size, 1) : NULL;
    return p ? p : populate(malloc(size ? size : 1), size);
}

void *kiri_calloc(size_t n, size_t size)
{
    if (size && n > SIZE_MAX / size)
        return NULL;
    if (should_fail())
        return NULL;
    void *p = n * size >= KIRI_BIG ? big_alloc(n * size, 1) : NULL; /* mappings come zeroed */
    return p ? p : populate(calloc(n ? n : 1, size ? size : 1), n * size);
}

void *kiri_realloc_array(void *p, size_t n, size_t size)
{
    if (size && n > SIZE_MAX / size)
        return NULL;
    if (should_fail())
        return NULL;
    size_t bytes = n * size;
    size_t old = big_find(p, 0);
    if (!old && p && bytes >= KIRI_BIG)
        old = malloc_usable_size(p);
    if (old || (!p && bytes >= KIRI_BIG)) {
        void *q = bytes >= KIRI_BIG ? big_alloc(bytes, 0) : NULL;
        if (!q && !(q = malloc(bytes ? bytes : 1)))
            return NULL;
        if (p) {
            memcpy(q, p, old < bytes ? old : bytes);
            kiri_free(p);
        }
        return q;
    }
    return realloc(p, bytes ? bytes : 1);
}

void kiri_free(void *p)
{
    if (!big_find(p, 1))
        free(p);
}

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
