/* alloc.c - malloc wrappers with overflow checks and test failure injection,
 * and the huge-page path for the solver's few large arrays.
 *
 * The general path (kiri_malloc, kiri_calloc, kiri_realloc_array,
 * kiri_free, kiri_grow) is plain malloc: every module uses it, and a free
 * costs what free costs.
 *
 * The huge path (kiri_huge_alloc, kiri_huge_free) exists because the first
 * access to a fresh 4 KB page is a trap, far dearer on a virtual machine
 * than the same bytes inside a 2 MB transparent huge page, and the solver
 * touches its large arrays (the factor, its work stacks, the iteration's
 * vectors) once per analysis: where their memory comes from decides much
 * of an analysis's time. So that path hands out memory from mappings made
 * of whole huge pages, 2 MB aligned and advised MADV_HUGEPAGE (the kernel
 * may still refuse; nothing depends on it):
 * - a block of HUGE_OWN bytes or more has a mapping of its own, populated
 *   by one call when it is new (one trap for the block, not one per page);
 * - a smaller block is cut from a shared 2 MB chunk, so that the many
 *   point-sized arrays of an analysis share a few huge pages instead of
 *   each trapping once per 4 KB page or zeroing a huge page of its own;
 * - mappings freed lately are kept as spares for the next blocks, so a
 *   refactorization reuses the pages the previous one faulted in.
 * A small table of the mappings, local to this path, tells kiri_huge_free
 * its blocks from kiri_malloc's; only the solver pays for looking in it. */
#include "base/alloc.h"

#include <pthread.h>
#include <stddef.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

static long fail_after = -1;
static long alloc_count;

void kiri_alloc_fail_after(long n) { fail_after = n; }
long kiri_alloc_count(void) { return alloc_count; }

/* Counts one allocation; whether the failure hook says it fails. */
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

char *kiri_strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = kiri_malloc(n);
    if (d)
        memcpy(d, s, n);
    return d;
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

#if defined(__SANITIZE_ADDRESS__)

/* Under AddressSanitizer the huge path is malloc's, where ASan sees every
 * block (overruns, leaks, use after free). */
void *kiri_huge_alloc(size_t size, int zero)
{
    if (size > (size_t)PTRDIFF_MAX)
        return NULL;
    if (should_fail())
        return NULL;
    return zero ? calloc(1, size ? size : 1) : malloc(size ? size : 1);
}

void kiri_huge_free(void *p) { free(p); }

#else

#define HUGE_PAGE ((size_t)2 << 20) /* every mapping starts on one, and is made of whole ones */
#define HUGE_OWN ((size_t)1 << 20)  /* blocks from here on have a mapping of their own */
#define HUGE_HEAD ((size_t)64)      /* before each block of a shared chunk: its size */
#define HUGE_SLOTS 256              /* mappings in use at most; beyond, malloc */
#define HUGE_HOLES 32               /* freed stretches remembered per chunk (more wait for it to empty) */

typedef struct huge_hole {
    uint32_t off, len;
} huge_hole;

/* One mapping in use: a block of its own, or a shared chunk of one huge
 * page cut into blocks of HUGE_HEAD + a multiple of 64 bytes. */
typedef struct huge_map {
    char *p;      /* the mapping's start; NULL: slot unused */
    size_t len;   /* whole huge pages */
    int shared;   /* a chunk cut into blocks */
    long live;    /* blocks not freed */
    size_t used;  /* (shared) bytes cut so far */
    size_t hw;    /* bytes ever used: beyond them the mapping is still zero */
    int nholes;   /* (shared) freed stretches below used, by offset, none adjacent */
    huge_hole hole[HUGE_HOLES];
} huge_map;

/* Everything below is under huge_lock but huge_live, which lets
 * kiri_huge_free skip the lock while no mapping is in use. */
static huge_map mapping[HUGE_SLOTS];
static int map_top;       /* slots 0..map_top - 1 may be in use */
static int map_cur = -1;  /* the shared chunk new blocks are cut from */
static atomic_int huge_live;
static pthread_mutex_t huge_lock = PTHREAD_MUTEX_INITIALIZER;

/* Spare mappings, freed lately and kept for the next blocks: a spare larger
 * than what is asked for is split (the block takes its front, the rest
 * stays spare). When no spare is large enough they are all unmapped before
 * a new mapping is made, so spares never stand beside new memory. */
#define SPARE_SLOTS 8
#define SPARE_MAX ((size_t)1 << 30) /* bytes kept at most */

typedef struct huge_spare {
    char *p;
    size_t len; /* whole huge pages */
} huge_spare;

static huge_spare spare[SPARE_SLOTS];

static void spare_drop_all(void)
{
    for (int i = 0; i < SPARE_SLOTS; i++)
        if (spare[i].p) {
            munmap(spare[i].p, spare[i].len);
            spare[i] = (huge_spare){0};
        }
}

static void spare_put(char *p, size_t len)
{
    size_t kept = 0;
    int slot = -1;
    for (int k = 0; k < SPARE_SLOTS; k++) {
        kept += spare[k].len;
        if (!spare[k].p && slot < 0)
            slot = k;
    }
    if (slot >= 0 && kept + len <= SPARE_MAX)
        spare[slot] = (huge_spare){p, len};
    else
        munmap(p, len);
}

/* len bytes (whole huge pages) 2 MB aligned, from a spare or a new mapping;
 * *fresh: whether they are still zero (a new mapping). NULL when mapping
 * fails. A new mapping's pages are faulted in by one call (kernels without
 * MADV_POPULATE_WRITE: EINVAL, harmless; they fault at first touch). */
static char *pages_get(size_t len, int *fresh)
{
    int best = -1; /* the smallest spare that holds it */
    for (int i = 0; i < SPARE_SLOTS; i++)
        if (spare[i].p && spare[i].len >= len && (best < 0 || spare[i].len < spare[best].len))
            best = i;
    if (best >= 0) {
        char *p = spare[best].p;
        if (spare[best].len > len)
            spare[best] = (huge_spare){p + len, spare[best].len - len};
        else
            spare[best] = (huge_spare){0};
        *fresh = 0;
        return p;
    }
    spare_drop_all();
    /* one huge page more than needed, then trimmed to the aligned part */
    char *m = mmap(NULL, len + HUGE_PAGE, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (m == MAP_FAILED)
        return NULL;
    char *p = (char *)(((uintptr_t)m + HUGE_PAGE - 1) & ~(uintptr_t)(HUGE_PAGE - 1));
    if (p > m)
        munmap(m, (size_t)(p - m));
    if (m + len + HUGE_PAGE > p + len)
        munmap(p + len, (size_t)(m + len + HUGE_PAGE - (p + len)));
#ifdef MADV_HUGEPAGE
    madvise(p, len, MADV_HUGEPAGE);
#endif
#ifdef MADV_POPULATE_WRITE
    madvise(p, len, MADV_POPULATE_WRITE);
#endif
    *fresh = 1;
    return p;
}

/* A free slot of the table for a new mapping of len bytes, or -1. */
static int map_new(size_t len, int shared)
{
    int slot = -1;
    for (int i = 0; i < HUGE_SLOTS && slot < 0; i++)
        if (!mapping[i].p)
            slot = i;
    if (slot < 0)
        return -1;
    int fresh;
    char *p = pages_get(len, &fresh);
    if (!p)
        return -1;
    mapping[slot] = (huge_map){.p = p, .len = len, .shared = shared, .hw = fresh ? 0 : len};
    if (slot >= map_top)
        map_top = slot + 1;
    atomic_fetch_add(&huge_live, 1);
    return slot;
}

/* Cut need bytes from the end of m's cut part: *off set; returns whether
 * they were never used (still zero). */
static int map_cut(huge_map *m, size_t need, size_t *off)
{
    *off = m->used;
    int fresh = m->used >= m->hw;
    m->used += need;
    m->hw = m->used > m->hw ? m->used : m->hw;
    return fresh;
}

/* Room for need bytes in a shared chunk with blocks in it, the current one
 * first: a freed stretch (first fit), or the uncut end. Returns the slot,
 * *off and *fresh set, or -1. */
static int map_room(size_t need, size_t *off, int *fresh)
{
    for (int k = -1; k < map_top; k++) {
        int c = k < 0 ? map_cur : k;
        if (c < 0 || (k >= 0 && c == map_cur) || !mapping[c].p || !mapping[c].shared)
            continue;
        huge_map *m = &mapping[c];
        for (int h = 0; h < m->nholes; h++)
            if (m->hole[h].len >= need) {
                *off = m->hole[h].off;
                *fresh = 0;
                m->hole[h].off += (uint32_t)need;
                m->hole[h].len -= (uint32_t)need;
                if (!m->hole[h].len) {
                    memmove(m->hole + h, m->hole + h + 1, (size_t)(m->nholes - h - 1) * sizeof *m->hole);
                    m->nholes--;
                }
                return c;
            }
        if (m->used + need <= m->len) {
            *fresh = map_cut(m, need, off);
            return c;
        }
    }
    return -1;
}

/* Give back the stretch off..off + len of chunk m: the top of the cut part
 * shrinks, or it becomes a hole, joined to its neighbours; with no room
 * left for it, it waits for the chunk to empty. */
static void map_hole_put(huge_map *m, size_t off, size_t len)
{
    int h = 0;
    while (h < m->nholes && m->hole[h].off < off)
        h++;
    int prev = h > 0 && m->hole[h - 1].off + m->hole[h - 1].len == off;
    int next = h < m->nholes && off + len == m->hole[h].off;
    if (prev) {
        m->hole[h - 1].len += (uint32_t)len;
        if (next) {
            m->hole[h - 1].len += m->hole[h].len;
            memmove(m->hole + h, m->hole + h + 1, (size_t)(m->nholes - h - 1) * sizeof *m->hole);
            m->nholes--;
        }
    } else if (next) {
        m->hole[h].off = (uint32_t)off;
        m->hole[h].len += (uint32_t)len;
    } else if (m->nholes < HUGE_HOLES) {
        memmove(m->hole + h + 1, m->hole + h, (size_t)(m->nholes - h) * sizeof *m->hole);
        m->hole[h] = (huge_hole){(uint32_t)off, (uint32_t)len};
        m->nholes++;
    }
    /* a hole that reaches the top lowers it */
    if (m->nholes && m->hole[m->nholes - 1].off + m->hole[m->nholes - 1].len == m->used)
        m->used = m->hole[--m->nholes].off;
}

/* The stretch a block of size bytes takes in a shared chunk: its header,
 * and 64-byte steps. */
static size_t shared_need(size_t size) { return HUGE_HEAD + ((size + 63) & ~(size_t)63); }

/* A block from the huge path, or NULL (the caller falls back to malloc). */
static void *huge_block(size_t size, int zero)
{
    char *p = NULL;
    int fresh = 1;
    pthread_mutex_lock(&huge_lock);
    if (size >= HUGE_OWN) {
        int c = map_new((size + HUGE_PAGE - 1) & ~(HUGE_PAGE - 1), 0);
        if (c >= 0) {
            mapping[c].live = 1;
            fresh = map_cut(&mapping[c], size, &(size_t){0});
            p = mapping[c].p;
        }
    } else {
        size_t need = shared_need(size), off;
        int c = map_room(need, &off, &fresh);
        if (c < 0 && (c = map_new(HUGE_PAGE, 1)) >= 0) {
            map_cur = c;
            fresh = map_cut(&mapping[c], need, &off);
        }
        if (c >= 0) {
            mapping[c].live++;
            p = mapping[c].p + off + HUGE_HEAD;
            memcpy(p - HUGE_HEAD, &size, sizeof size);
        }
    }
    pthread_mutex_unlock(&huge_lock);
    if (p && zero && !fresh)
        memset(p, 0, size);
    return p;
}

void *kiri_huge_alloc(size_t size, int zero)
{
    if (size > (size_t)PTRDIFF_MAX) /* no block can be this large */
        return NULL;
    if (should_fail())
        return NULL;
    void *p = huge_block(size, zero);
    if (p)
        return p;
    return zero ? calloc(1, size ? size : 1) : malloc(size ? size : 1);
}

void kiri_huge_free(void *p)
{
    if (!p)
        return;
    if (atomic_load(&huge_live) == 0) {
        free(p);
        return;
    }
    /* a block's mapping starts on the huge page the block starts in: its
     * own, or the shared chunk's; malloc's blocks are in none of them */
    char *base = (char *)((uintptr_t)p & ~(uintptr_t)(HUGE_PAGE - 1));
    pthread_mutex_lock(&huge_lock);
    int c = -1;
    for (int i = 0; i < map_top && c < 0; i++)
        if (mapping[i].p == base)
            c = i;
    if (c < 0) {
        pthread_mutex_unlock(&huge_lock);
        free(p);
        return;
    }
    huge_map *m = &mapping[c];
    if (m->shared && --m->live > 0) {
        size_t size;
        memcpy(&size, (char *)p - HUGE_HEAD, sizeof size);
        map_hole_put(m, (size_t)((char *)p - HUGE_HEAD - m->p), shared_need(size));
    } else if (m->shared && c == map_cur) {
        m->used = 0; /* empty: cut again from its start */
        m->nholes = 0;
    } else {
        spare_put(m->p, m->len);
        *m = (huge_map){0};
        atomic_fetch_sub(&huge_live, 1);
        while (map_top > 0 && !mapping[map_top - 1].p)
            map_top--;
    }
    pthread_mutex_unlock(&huge_lock);
}

#endif
