/* alloc.c - malloc wrappers with overflow checks and test failure injection.
 * Every allocation the library makes goes through here, CHOLMOD's too.
 *
 * On this kind of virtual machine the first access to a fresh 4 KB page
 * traps to the hypervisor: about 11 us, or 5 us when the page was
 * populated beforehand (MADV_POPULATE_WRITE), against 0.3 us per 4 KB in
 * a 2 MB transparent huge page (scratch programs, this machine). The
 * solver's arrays are touched once per analysis, so where memory comes
 * from decides much of an analysis's time. Hence three paths:
 * - Fresh blocks of 1 MB and more are mapped on their own, 2 MB aligned
 *   and advised as huge pages (46 MB of factor: 0.15 s to touch in 4 KB
 *   pages, 0.02 s in 2 MB ones). A small table remembers them.
 * - Fresh blocks of 16 KB to 1 MB come from the arena below: 2 MB chunks
 *   in huge pages, cut one block after the other. N=100 sheet, first
 *   initialisation in a process: 9 -> 6 ms, peak memory 19.9 -> 20.1 MB
 *   (`kiri bench --n 100`); the analysis's 40-odd point-sized arrays had
 *   each trapped once per page, or zeroed a huge page of their own.
 * - Smaller blocks, every block while it grows, and the arena's overflow
 *   stay with malloc. A block growing past KIRI_BIG moves into a
 *   mapped one by a copy, not by glibc's mremap: pages that mremap moved
 *   trap again at their next access, and the constraint arrays grow that
 *   way while a sheet is built, then are read by the analysis (N=100, 30k
 *   edges: the first scan 0.98 ms, 0.025 after the copy). */
#include "base/alloc.h"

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
#define KIRI_MID ((size_t)16 << 10) /* fresh blocks from here on go to the arena */
#define ARENA_MAX ((size_t)1 << 20) /* and up to here; from here on each has its own mapping */
#define BIG_SLOTS 1024
#define BIG_ALIGN ((size_t)2 << 20) /* a huge page: every mapped block starts on one */

typedef struct big_block {
    void *p;     /* the mapping's start: every mapping is trimmed to its huge pages */
    size_t len;  /* of the mapping */
    size_t size; /* asked for */
} big_block;

static big_block big[BIG_SLOTS];
static atomic_int big_live;
static pthread_mutex_t big_lock = PTHREAD_MUTEX_INITIALIZER;

/* Mappings freed lately, kept for the next blocks: each fresh 2 MB page
 * costs 0.13 ms at its first touch here, and now and then several ms (the
 * host backing it), so the iterations' buffers that follow a
 * factorization, or a refactorization's stacks, reuse the memory its work
 * stacks left. Every mapping is trimmed to whole huge pages, so a spare
 * larger than a block is split: the block takes its front, the rest stays
 * spare. When no spare is large enough they are all unmapped before a new
 * mapping is made, so spares never stand beside new memory. */
#define BIG_CACHE 8
#define BIG_CACHE_MAX ((size_t)1 << 30)

typedef struct big_spare {
    char *p;
    size_t len; /* whole huge pages */
} big_spare;

static big_spare spare[BIG_CACHE];

/* (the caller holds big_lock) */
static void spare_drop_all(void)
{
    for (int i = 0; i < BIG_CACHE; i++)
        if (spare[i].p) {
            munmap(spare[i].p, spare[i].len);
            spare[i] = (big_spare){0};
        }
}

/* (the caller holds big_lock) */
static void spare_put(char *p, size_t len)
{
    size_t kept = 0;
    int slot = -1;
    for (int k = 0; k < BIG_CACHE; k++) {
        kept += spare[k].len;
        if (!spare[k].p && slot < 0)
            slot = k;
    }
    if (slot >= 0 && kept + len <= BIG_CACHE_MAX)
        spare[slot] = (big_spare){p, len};
    else
        munmap(p, len);
}

/* A mapped block of size bytes aligned to 2 MB (so that it can sit in huge
 * pages), from a spare or a new mapping; zero-filled with zero (a new
 * mapping always is); NULL when mapping fails or the table is full (the
 * caller falls back to malloc). With populate, a new mapping's pages are
 * faulted in by one call before returning: one trap for the block instead
 * of one per page (46 MB: 5 ms instead of 70 ms touched in huge pages, 166
 * ms in 4 KB ones; scratch program, this machine). Growth leaves it off, so
 * the spare capacity of a growing array costs no memory. */
static void *big_alloc(size_t size, int populate, int zero)
{
    size_t align = BIG_ALIGN;
    if (size > SIZE_MAX - 2 * align)
        return NULL;
    size_t whole = (size + align - 1) & ~(align - 1); /* in whole huge pages */
    pthread_mutex_lock(&big_lock);
    int slot = -1;
    for (int i = 0; i < BIG_SLOTS && slot < 0; i++)
        if (!big[i].p)
            slot = i;
    char *p = NULL;
    int reused = 0;
    if (slot >= 0) {
        int best = -1; /* the smallest spare that holds it */
        for (int i = 0; i < BIG_CACHE; i++)
            if (spare[i].p && spare[i].len >= whole && (best < 0 || spare[i].len < spare[best].len))
                best = i;
        if (best >= 0) {
            p = spare[best].p;
            if (spare[best].len > whole)
                spare[best] = (big_spare){p + whole, spare[best].len - whole};
            else
                spare[best] = (big_spare){0};
            reused = 1;
        } else {
            spare_drop_all();
            char *m = mmap(NULL, whole + align, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
            if (m != MAP_FAILED) {
                p = (char *)(((uintptr_t)m + align - 1) & ~(uintptr_t)(align - 1));
                if (p > m)
                    munmap(m, (size_t)(p - m));
                if (m + whole + align > p + whole)
                    munmap(p + whole, (size_t)(m + whole + align - (p + whole)));
#ifdef MADV_HUGEPAGE
                madvise(p, whole, MADV_HUGEPAGE);
#endif
#ifdef MADV_POPULATE_WRITE
                if (populate)
                    madvise(p, whole, MADV_POPULATE_WRITE); /* (older kernels: EINVAL, harmless) */
#endif
            } else {
                p = NULL;
            }
        }
        if (p) {
            big[slot] = (big_block){p, whole, size};
            atomic_fetch_add(&big_live, 1);
        }
    }
    pthread_mutex_unlock(&big_lock);
    if (reused && zero)
        memset(p, 0, size);
    return p;
}

/* The size of a mapped block p, or 0 (not one); with release, frees it
 * (into the spares, or unmapped). */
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
                spare_put(big[i].p, big[i].len);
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

/* The arena: fresh blocks of KIRI_MID to ARENA_MAX bytes cut one after the
 * other from 2 MB chunks in huge pages, so that the many point-sized arrays
 * of an analysis (N=100: some 40 blocks of 16 KB to 700 KB, 4 MB in all)
 * share a few huge pages. A chunk counts its live blocks and is reused from its start when they are
 * all freed; space freed in a chunk that still has live blocks waits for
 * them. Growth (realloc) stays with malloc, whose blocks can grow in
 * place, so the arena only holds blocks of a fixed size. Each block is
 * preceded by a 64-byte header with its size, and stays 64-byte aligned. */
#define ARENA_CHUNK ((size_t)2 << 20)
#define ARENA_SLOTS 512 /* 1 GB at most; beyond, malloc */
#define ARENA_HASH 1024
#define ARENA_KEEP 2 /* empty chunks kept in memory; the others' pages go back */
#define ARENA_HEAD ((size_t)64)

#define ARENA_HOLES 32 /* freed stretches remembered per chunk (more wait for it to empty) */

typedef struct arena_hole {
    uint32_t off, len;
} arena_hole;

typedef struct arena_chunk {
    char *base;   /* NULL: slot unused */
    size_t used;  /* bytes cut so far */
    size_t hw;    /* bytes ever used: beyond them the chunk is still zero */
    long live;    /* blocks not freed */
    int nholes;   /* freed stretches below used, by offset, none adjacent */
    arena_hole hole[ARENA_HOLES];
} arena_chunk;

static arena_chunk arena[ARENA_SLOTS];
static int arena_cur = -1; /* the chunk blocks are cut from */
static int arena_top;      /* slots in use: 0..arena_top - 1 */
static pthread_mutex_t arena_lock = PTHREAD_MUTEX_INITIALIZER;
/* Chunks by address, so that kiri_free tells an arena block from malloc's
 * without the lock: open addressing on base >> 21, each entry the chunk's
 * base (2 MB aligned) plus its slot + 1. Chunks stay mapped for the life of
 * the process (their pages are handed back when they empty), so an entry
 * never goes stale. */
static atomic_uintptr_t arena_hash[ARENA_HASH];

static int arena_slot(const void *p)
{
    uintptr_t base = (uintptr_t)p & ~(uintptr_t)(ARENA_CHUNK - 1);
    for (unsigned h = (unsigned)(base >> 21) % ARENA_HASH;; h = (h + 1) % ARENA_HASH) {
        uintptr_t e = atomic_load_explicit(&arena_hash[h], memory_order_acquire);
        if (!e)
            return -1;
        if ((e & ~(uintptr_t)(ARENA_CHUNK - 1)) == base)
            return (int)(e & (ARENA_CHUNK - 1)) - 1;
    }
}

/* A chunk to cut from: an empty one, or a new mapping (the caller holds
 * the lock). */
static int arena_new_chunk(void)
{
    int slot = -1;
    for (int i = 0; i < ARENA_SLOTS && slot < 0; i++)
        if (!arena[i].base || (arena[i].live == 0 && i != arena_cur))
            slot = i;
    if (slot < 0)
        return -1;
    if (arena[slot].base) {
        arena[slot].used = 0;
        arena[slot].nholes = 0;
        return slot;
    }
    char *m = mmap(NULL, 2 * ARENA_CHUNK, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (m == MAP_FAILED)
        return -1;
    char *base = (char *)(((uintptr_t)m + ARENA_CHUNK - 1) & ~(uintptr_t)(ARENA_CHUNK - 1));
    if (base > m)
        munmap(m, (size_t)(base - m));
    munmap(base + ARENA_CHUNK, (size_t)(m + ARENA_CHUNK - base));
#ifdef MADV_HUGEPAGE
    madvise(base, ARENA_CHUNK, MADV_HUGEPAGE);
#endif
    arena[slot] = (arena_chunk){.base = base};
    if (slot >= arena_top)
        arena_top = slot + 1;
    unsigned h = (unsigned)((uintptr_t)base >> 21) % ARENA_HASH;
    while (atomic_load_explicit(&arena_hash[h], memory_order_relaxed))
        h = (h + 1) % ARENA_HASH;
    atomic_store_explicit(&arena_hash[h], (uintptr_t)base + (uintptr_t)slot + 1, memory_order_release);
    return slot;
}

/* Cut need bytes from the end of ch's cut part: *off set; returns whether
 * they were never used (still zero). */
static int arena_cut(arena_chunk *ch, size_t need, size_t *off)
{
    *off = ch->used;
    int fresh = ch->used >= ch->hw;
    ch->used += need;
    ch->hw = ch->used > ch->hw ? ch->used : ch->hw;
    return fresh;
}

/* Room for need bytes in a chunk with blocks in it, the current one
 * first: a freed stretch (first fit), or the uncut end. Returns the chunk,
 * *off and *fresh set, or -1 (the caller holds the lock). */
static int arena_room(size_t need, size_t *off, int *fresh)
{
    for (int k = -1; k < arena_top; k++) {
        int c = k < 0 ? arena_cur : k;
        if (c < 0 || (k >= 0 && c == arena_cur) || !arena[c].base || (arena[c].live == 0 && c != arena_cur))
            continue;
        arena_chunk *ch = &arena[c];
        for (int h = 0; h < ch->nholes; h++)
            if (ch->hole[h].len >= need) {
                *off = ch->hole[h].off;
                *fresh = 0;
                ch->hole[h].off += (uint32_t)need;
                ch->hole[h].len -= (uint32_t)need;
                if (!ch->hole[h].len) {
                    memmove(ch->hole + h, ch->hole + h + 1, (size_t)(ch->nholes - h - 1) * sizeof *ch->hole);
                    ch->nholes--;
                }
                return c;
            }
        if (ch->used + need <= ARENA_CHUNK) {
            *fresh = arena_cut(ch, need, off);
            return c;
        }
    }
    return -1;
}

/* Give back the stretch off..off + len of chunk ch (the caller holds the
 * lock): the top of the cut part shrinks, or it becomes a hole, joined to
 * its neighbours; with no room left for it, it waits for the chunk to
 * empty. */
static void arena_hole_put(arena_chunk *ch, size_t off, size_t len)
{
    int h = 0;
    while (h < ch->nholes && ch->hole[h].off < off)
        h++;
    int prev = h > 0 && ch->hole[h - 1].off + ch->hole[h - 1].len == off;
    int next = h < ch->nholes && off + len == ch->hole[h].off;
    if (prev) {
        ch->hole[h - 1].len += (uint32_t)len;
        if (next) {
            ch->hole[h - 1].len += ch->hole[h].len;
            memmove(ch->hole + h, ch->hole + h + 1, (size_t)(ch->nholes - h - 1) * sizeof *ch->hole);
            ch->nholes--;
        }
    } else if (next) {
        ch->hole[h].off = (uint32_t)off;
        ch->hole[h].len += (uint32_t)len;
    } else if (ch->nholes < ARENA_HOLES) {
        memmove(ch->hole + h + 1, ch->hole + h, (size_t)(ch->nholes - h) * sizeof *ch->hole);
        ch->hole[h] = (arena_hole){(uint32_t)off, (uint32_t)len};
        ch->nholes++;
    }
    /* a hole that reaches the top lowers it */
    if (ch->nholes && ch->hole[ch->nholes - 1].off + ch->hole[ch->nholes - 1].len == ch->used)
        ch->used = ch->hole[--ch->nholes].off;
}

/* The stretch a block of size bytes takes: its header, and 64-byte steps. */
static size_t arena_need(size_t size) { return ARENA_HEAD + ((size + 63) & ~(size_t)63); }

static void *arena_alloc(size_t size, int zero)
{
    size_t need = arena_need(size), off;
    int fresh;
    pthread_mutex_lock(&arena_lock);
    int c = arena_room(need, &off, &fresh);
    if (c < 0) {
        if ((c = arena_new_chunk()) < 0) {
            pthread_mutex_unlock(&arena_lock);
            return NULL;
        }
        arena_cur = c;
        fresh = arena_cut(&arena[c], need, &off);
    }
    arena[c].live++;
    char *p = arena[c].base + off + ARENA_HEAD;
    pthread_mutex_unlock(&arena_lock);
    memcpy(p - ARENA_HEAD, &size, sizeof size);
    if (zero && !fresh)
        memset(p, 0, size);
    return p;
}

/* The size of arena block p (at least 1), or 0 (not one); with release,
 * frees it. */
static size_t arena_find(void *p, int release)
{
    if (!p || ((uintptr_t)p & (ARENA_CHUNK - 1)) < ARENA_HEAD)
        return 0;
    int c = arena_slot(p);
    if (c < 0)
        return 0;
    size_t size;
    memcpy(&size, (char *)p - ARENA_HEAD, sizeof size);
    if (release) {
        pthread_mutex_lock(&arena_lock);
        if (--arena[c].live > 0) {
            size_t off = (size_t)((char *)p - ARENA_HEAD - arena[c].base);
            arena_hole_put(&arena[c], off, arena_need(size));
        } else {
            int kept = 0;
            for (int i = 0; i < arena_top; i++)
                kept += i != c && arena[i].base && arena[i].live == 0 && arena[i].hw;
            arena[c].used = 0;
            arena[c].nholes = 0;
            if (c != arena_cur && kept >= ARENA_KEEP) {
                madvise(arena[c].base, ARENA_CHUNK, MADV_DONTNEED); /* reads as zero again */
                arena[c].hw = 0;
            }
        }
        pthread_mutex_unlock(&arena_lock);
    }
    return size ? size : 1;
}

/* Where a fresh block of size bytes comes from: the arena, its own
 * mapping, or (NULL) malloc. */
static void *fresh_block(size_t size, int zero)
{
    if (KIRI_BIG == SIZE_MAX) /* AddressSanitizer: every block with malloc, where it sees them */
        return NULL;
    if (size >= ARENA_MAX)
        return big_alloc(size, 1, zero);
    return size >= KIRI_MID ? arena_alloc(size, zero) : NULL;
}

void *kiri_malloc(size_t size)
{
    if (should_fail())
        return NULL;
    void *p = fresh_block(size, 0);
    return p ? p : malloc(size ? size : 1);
}

void *kiri_calloc(size_t n, size_t size)
{
    if (size && n > SIZE_MAX / size)
        return NULL;
    if (should_fail())
        return NULL;
    void *p = fresh_block(n * size, 1); /* (mappings come zeroed) */
    return p ? p : calloc(n ? n : 1, size ? size : 1);
}

void *kiri_realloc_array(void *p, size_t n, size_t size)
{
    if (size && n > SIZE_MAX / size)
        return NULL;
    if (should_fail())
        return NULL;
    size_t bytes = n * size;
    size_t old = big_find(p, 0);
    if (!old)
        old = arena_find(p, 0); /* (moves out of the arena: to malloc, or mapped) */
    if (!old && p && bytes >= KIRI_BIG)
        old = malloc_usable_size(p);
    if (old || (!p && bytes >= KIRI_BIG)) {
        void *q = bytes >= KIRI_BIG ? big_alloc(bytes, 0, 0) : NULL;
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
    if (!big_find(p, 1) && !arena_find(p, 1))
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

/* (for now the general path already maps large blocks in huge pages) */
void *kiri_huge_alloc(size_t size, int zero) { return zero ? kiri_calloc(1, size) : kiri_malloc(size); }
void kiri_huge_free(void *p) { kiri_free(p); }
